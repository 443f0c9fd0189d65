"""Controllers: one module per method, named after it."""

from forcelab.controllers.adaptive_admittance import AdaptiveAdmittance
from forcelab.controllers.base import Controller
from forcelab.controllers.impedance import CartesianImpedance
from forcelab.controllers.joint_pd import JointPDGravity
from forcelab.controllers.parallel_force import ParallelForcePosition
from forcelab.controllers.robust_hybrid import RobustHybridMotionForce

__all__ = ["Controller", "JointPDGravity", "CartesianImpedance", "ParallelForcePosition",
           "RobustHybridMotionForce", "AdaptiveAdmittance"]
