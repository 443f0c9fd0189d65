"""Robot models: Pinocchio-backed :class:`RobotModel`, modules, and the papers' arms."""

from forcelab.robots.configurations import get, names, parameters
from forcelab.robots.example_robots import panda, ur5
from forcelab.robots.franka import fr3
from forcelab.robots.model import JointLimits, RobotModel
from forcelab.robots.modules import JointModule, LinkModule, assemble

__all__ = ["RobotModel", "JointLimits", "JointModule", "LinkModule", "assemble", "get", "names",
           "parameters", "panda", "ur5", "fr3"]
