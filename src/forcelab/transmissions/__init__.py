"""Transmissions between actuator command and link torque."""

from forcelab.transmissions.rigid import RigidTransmission, Transmission

__all__ = ["Transmission", "RigidTransmission"]
