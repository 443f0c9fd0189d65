"""The transmission interface, and the rigid joint."""

from __future__ import annotations

import numpy as np


class Transmission:
    """Maps the actuator command ``u`` to the torque on the links.

    A transmission may carry its own states ``z`` (e.g. motor angle and speed of a
    harmonic drive); the plant integrates them with the links in one RK4 step.

    Attributes
    ----------
    n_states : int
        Length of ``z`` for a robot with ``nq`` joints (set by :meth:`bind`).
    """

    n_states = 0

    def bind(self, nq: int) -> None:
        """Size the transmission for ``nq`` joints."""
        self.nq = nq

    def initial_state(self, q0: np.ndarray, v0: np.ndarray, tau0: np.ndarray) -> np.ndarray:
        """Transmission state consistent with the link state and static torque ``tau0``."""
        return np.zeros(0)

    def link_torque(self, q, v, z, u) -> np.ndarray:
        """Torque the transmission applies to the links [N m]."""
        raise NotImplementedError

    def derivative(self, q, v, z, u, tau_link) -> np.ndarray:
        """``ż``."""
        return np.zeros(0)

    def aux(self, q, v, z) -> np.ndarray:
        """Extra encoder signals the transmission exposes (motor-side angles)."""
        return np.zeros(0)


class RigidTransmission(Transmission):
    """Ideal rigid joint: the link torque is the command."""

    def link_torque(self, q, v, z, u):
        return u
