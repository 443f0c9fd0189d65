"""Joint friction and disturbance torques of the true plant."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forcelab.validation import finite, positive


@dataclass(frozen=True)
class JointFriction:
    """Viscous plus smoothed Coulomb friction, ``τ_f = b v + f_c tanh(v / v_s)`` [N m].

    ``v_s`` [rad/s] smooths the Coulomb step so the ODE stays Lipschitz for RK4.
    """

    viscous: float = 0.0
    coulomb: float = 0.0
    smoothing: float = 0.01

    def __post_init__(self):
        positive(self.viscous, "viscous friction [N m s/rad]", allow_zero=True)
        positive(self.coulomb, "Coulomb friction [N m]", allow_zero=True)
        positive(self.smoothing, "friction smoothing velocity [rad/s]")

    def __call__(self, v: np.ndarray) -> np.ndarray:
        return self.viscous * v + self.coulomb * np.tanh(v / self.smoothing)

    @property
    def active(self) -> bool:
        return bool(self.viscous or self.coulomb)


@dataclass(frozen=True)
class SinusoidalDisturbance:
    """``d(t) = amplitude · sin(ω t + phase)`` on every joint [N m], acting on the links."""

    amplitude: float = 0.0
    omega: float = 1.0
    phase: float = 0.0

    def __post_init__(self):
        finite(self.amplitude, "disturbance amplitude [N m]")
        finite(self.omega, "disturbance omega [rad/s]")
        finite(self.phase, "disturbance phase [rad]")

    def __call__(self, t: float, nq: int) -> np.ndarray:
        return np.full(nq, self.amplitude * np.sin(self.omega * t + self.phase))

    @property
    def active(self) -> bool:
        return bool(self.amplitude)
