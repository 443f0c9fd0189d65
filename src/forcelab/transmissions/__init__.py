"""Transmissions between actuator command and link torque."""

from forcelab.transmissions.harmonic_drive import HarmonicDrive
from forcelab.transmissions.rigid import RigidTransmission, Transmission

__all__ = ["Transmission", "RigidTransmission", "HarmonicDrive"]
