"""Environments the end effector interacts with: compliant walls, rigid constraints, humans."""

from forcelab.environments.base import CompliantEnvironment, Environment, FreeSpace
from forcelab.environments.constraint import HolonomicConstraint, JointLock, PlaneSurface
from forcelab.environments.human import HumanArm, JointSpaceIntention, SmoothStep, Subject, subjects
from forcelab.environments.wall import SpringWall
from forcelab.environments.zhou_constraints import config_a_plane, config_b_cylinder

__all__ = ["Environment", "CompliantEnvironment", "FreeSpace", "SpringWall",
           "HolonomicConstraint", "PlaneSurface", "JointLock", "config_a_plane",
           "config_b_cylinder", "HumanArm", "JointSpaceIntention", "SmoothStep", "Subject",
           "subjects"]
