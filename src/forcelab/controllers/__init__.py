"""Controllers: one module per method, named after it; each takes one gains dataclass."""

from forcelab.controllers.adaptive_admittance import AdaptiveAdmittance, AdmittanceGains
from forcelab.controllers.base import Controller
from forcelab.controllers.decentralized_hybrid import (DecentralizedHybridRBF,
                                                       DecentralizedHybridRBFImproved,
                                                       HybridRBFGains, HybridRBFImprovedGains)
from forcelab.controllers.impedance import CartesianImpedance, ImpedanceGains
from forcelab.controllers.impedance_fuzzy import (ImpedanceFuzzyForce,
                                                  ImpedanceFuzzyForceImproved,
                                                  ImpedanceFuzzyGains,
                                                  ImpedanceFuzzyImprovedGains)
from forcelab.controllers.joint_pd import JointPDFeedforward, JointPDGains, JointPDGravity
from forcelab.controllers.operational_space import OperationalSpaceControl
from forcelab.controllers.task_space import GainWarning, ModalForceGains, ModalGains
from forcelab.controllers.observer_hybrid import DecentralizedHybridObserver, HybridObserverGains
from forcelab.controllers.parallel_force import ParallelForceGains, ParallelForcePosition
from forcelab.controllers.robust_hybrid import RobustHybridMotionForce

__all__ = ["Controller", "JointPDGravity", "JointPDFeedforward", "JointPDGains", "CartesianImpedance",
           "ImpedanceGains", "ParallelForcePosition", "ParallelForceGains",
           "DecentralizedHybridRBF", "DecentralizedHybridRBFImproved", "HybridRBFGains",
           "HybridRBFImprovedGains", "DecentralizedHybridObserver", "HybridObserverGains",
           "ImpedanceFuzzyForce", "ImpedanceFuzzyForceImproved", "ImpedanceFuzzyGains",
           "ImpedanceFuzzyImprovedGains", "RobustHybridMotionForce", "AdaptiveAdmittance",
           "AdmittanceGains", "OperationalSpaceControl", "ModalGains", "ModalForceGains",
           "GainWarning"]
