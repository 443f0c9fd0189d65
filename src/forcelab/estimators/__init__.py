"""Estimators: force soft sensors and observers, one module each."""

from forcelab.estimators.disturbance_observer import DisturbanceObserver
from forcelab.estimators.stiffness_observer import SecondOrderHighPass, StiffnessObserver

__all__ = ["DisturbanceObserver", "SecondOrderHighPass", "StiffnessObserver"]
