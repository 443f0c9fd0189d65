"""Reference trajectories: signals with analytic derivatives, task/joint trajectories."""

from forcelab.references.signals import Constant, Cosine, Ramp, Signal, Sine, Sum, as_signal
from forcelab.references.trajectory import TrajectoryReference, check_reachable

__all__ = ["Signal", "Constant", "Sine", "Cosine", "Sum", "Ramp", "as_signal",
           "TrajectoryReference", "check_reachable"]
from forcelab.references.admittance import ReferenceAdaptation  # noqa: E402, I001
from forcelab.references.bezier import BezierFit  # noqa: E402

__all__ += ["ReferenceAdaptation", "BezierFit"]
