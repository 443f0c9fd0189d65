"""Estimators: force soft sensors and observers, one module each."""

from forcelab.estimators.disturbance_observer import DisturbanceObserver
from forcelab.estimators.fuzzy_soft_sensor import FuzzyForceSoftSensor
from forcelab.estimators.harmonic_drive_torque import (FreeSpaceTorqueTable,
                                                      HarmonicDriveTorqueEstimator)
from forcelab.estimators.joint_torque_observer import JointTorqueObserver
from forcelab.estimators.momentum_observer import MomentumObserver
from forcelab.estimators.rbf_soft_sensor import RBFForceSoftSensor
from forcelab.estimators.stiffness_observer import SecondOrderHighPass, StiffnessObserver

__all__ = ["RBFForceSoftSensor", "FuzzyForceSoftSensor", "JointTorqueObserver",
           "MomentumObserver", "DisturbanceObserver", "SecondOrderHighPass", "StiffnessObserver",
           "HarmonicDriveTorqueEstimator", "FreeSpaceTorqueTable"]
