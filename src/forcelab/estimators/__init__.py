"""Estimators: force soft sensors and observers, one module each."""

from forcelab.estimators.disturbance_observer import DisturbanceObserver  # noqa: F401
from forcelab.estimators.stiffness_observer import (SecondOrderHighPass,  # noqa: F401
                                                    StiffnessObserver)
