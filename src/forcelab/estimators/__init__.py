"""Estimators: force soft sensors and observers, one module each."""

from forcelab.estimators.harmonic_drive_torque import (FreeSpaceTorqueTable,
                                                      HarmonicDriveTorqueEstimator)

__all__ = ["HarmonicDriveTorqueEstimator", "FreeSpaceTorqueTable"]
