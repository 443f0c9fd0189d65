"""Controllers: one module per method, named after it."""

from forcelab.controllers.base import Controller
from forcelab.controllers.impedance import CartesianImpedance
from forcelab.controllers.joint_pd import JointPDGravity
from forcelab.controllers.parallel_force import ParallelForcePosition

__all__ = ["Controller", "JointPDGravity", "CartesianImpedance", "ParallelForcePosition"]
from forcelab.controllers.adaptive_admittance import AdaptiveAdmittance  # noqa: E402

__all__ += ["AdaptiveAdmittance"]
