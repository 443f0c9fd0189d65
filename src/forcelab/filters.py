"""Discrete-time filters and integrators for controller states, run at the control rate.

Each is exact for a signal held constant over the control period (zero-order hold), so the
result does not depend on the sample time beyond the hold itself.
"""

from __future__ import annotations

import numpy as np

from forcelab.validation import positive


class FirstOrderLag:
    """``ẏ = λ (u − y)``, i.e. ``y = λ/(s + λ) u``, per channel; ZOH-exact update."""

    def __init__(self, bandwidth, size: int, y0=None):
        lam = np.asarray(bandwidth, float) * np.ones(size)
        if np.any(lam <= 0):
            raise ValueError(f"filter bandwidth must be > 0, got {bandwidth}")
        self.lam, self.size = lam, size
        self._y0 = np.zeros(size) if y0 is None else np.asarray(y0, float).copy()
        self.reset()

    def reset(self, y0=None) -> None:
        self.y = (self._y0 if y0 is None else np.asarray(y0, float)).copy()

    def derivative(self, u) -> np.ndarray:
        """``ẏ`` at the current state for input ``u``."""
        return self.lam * (u - self.y)

    def step(self, u, dt: float) -> np.ndarray:
        a = np.exp(-self.lam * dt)
        self.y = a * self.y + (1.0 - a) * u
        return self.y


class Integrator:
    """``y = ∫ u dt`` (rectangular rule at the control rate), with optional clamp."""

    def __init__(self, size: int, limit: float | None = None):
        self.size = size
        self.limit = None if limit is None else positive(limit, "integrator limit")
        self.reset()

    def reset(self) -> None:
        self.y = np.zeros(self.size)

    def step(self, u, dt: float) -> np.ndarray:
        self.y = self.y + dt * np.asarray(u, float)
        if self.limit is not None:
            self.y = np.clip(self.y, -self.limit, self.limit)
        return self.y
