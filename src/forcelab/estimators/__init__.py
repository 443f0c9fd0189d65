"""Estimators: force soft sensors and observers, one module each."""

from forcelab.estimators.harmonic_drive_torque import HarmonicDriveTorqueEstimator

__all__ = ["HarmonicDriveTorqueEstimator"]
