"""Discrete-time filters and integrators for controller states, run at the control rate.

``FirstOrderLag`` and ``Integrator`` are exact for a signal held constant over the control
period (zero-order hold), so the result does not depend on the sample time beyond the hold
itself. ``SecondOrderHighPass`` is a bilinear-transform design (used by Paper D's
stiffness observer for band selection).
"""

from __future__ import annotations

import math

import numpy as np

from forcelab.validation import count, positive


class FirstOrderLag:
    """``ẏ = λ (u − y)``, i.e. ``y = λ/(s + λ) u``, per channel; ZOH-exact update."""

    def __init__(self, bandwidth, size: int, y0=None):
        lam = np.asarray(bandwidth, float) * np.ones(size)
        if np.any(lam <= 0):
            raise ValueError(f"filter bandwidth must be > 0, got {bandwidth}")
        self.lam, self.size = lam, size
        self._a_dt = self._a_lam = None          # the cached ZOH factor's period and bandwidth
        self._y0 = np.zeros(size) if y0 is None else np.asarray(y0, float).copy()
        self.reset()

    def reset(self, y0=None) -> None:
        self.y = (self._y0 if y0 is None else np.asarray(y0, float)).copy()

    def derivative(self, u) -> np.ndarray:
        """``ẏ`` at the current state for input ``u``."""
        return self.lam * (u - self.y)

    def step(self, u, dt: float) -> np.ndarray:
        if dt != self._a_dt or self.lam is not self._a_lam:   # e^{−λ dt}, once per period
            self._a, self._a_dt, self._a_lam = np.exp(-self.lam * dt), dt, self.lam
            self._a0 = float(self._a[0])
        a = self._a
        self.y = a * self.y + (1.0 - a) * u
        return self.y

    def factor(self, dt: float) -> float:
        """The first channel's ZOH factor ``e^{−λ dt}`` (numpy's ``exp``, cached per
        period): what :meth:`step_scalar` weighs the state by, for a compiled caller that
        does the same update."""
        if dt != self._a_dt or self.lam is not self._a_lam:
            self._a, self._a_dt, self._a_lam = np.exp(-self.lam * dt), dt, self.lam
            self._a0 = float(self._a[0])
        return self._a0

    def step_scalar(self, u: float, dt: float) -> float:
        """:meth:`step` of a one-channel lag for a float input, in floats: the same
        arithmetic on the same values (bitwise), without numpy's per-call cost on a
        1-vector. Returns the new state (also in :attr:`y`, a new 1-vector)."""
        a = self.factor(dt)
        y = a * float(self.y[0]) + (1.0 - a) * u
        self.y = np.array([y])
        return y


class Integrator:
    """``y = ∫ u dt`` (rectangular rule at the control rate), with an optional anti-windup
    bound.

    **Anti-windup scheme: clamping** (integrator-state saturation, the clipped form of
    conditional integration): each step ``y ← clip(y + dt·u, −L, L)`` per channel, so a
    state held at its bound by an error that keeps its sign accumulates nothing beyond it,
    and unwinds at the first tick the error changes sign (no excess stored to unwind, as a
    plain integrator would have). ``limit`` ``L`` is a scalar or one value per channel,
    ``> 0``; ``inf`` leaves a channel unbounded. ``None`` (the default) or every channel
    ``inf``: no clamp at all, bitwise the plain integrator; a bound the state never reaches
    leaves it bitwise unchanged too (``clip`` returns its input's values). The controllers
    that keep a force integral set it through :meth:`set_limit` (the safety layer,
    :mod:`forcelab.safety`, does, from ``safety.force_integral``).
    """

    def __init__(self, size: int, limit=None):
        self.size = size
        self.set_limit(limit)
        self.reset()

    def set_limit(self, limit) -> None:
        """Bound each channel's state to ``±limit`` (scalar or per channel, ``> 0``, ``inf``:
        unbounded; ``None``: no bound). The state is not touched until the next step."""
        if limit is None:
            self.limit = None
            return
        arr = np.asarray(limit, float)
        if arr.ndim == 0:
            arr = np.full(self.size, float(arr))
        if arr.shape != (self.size,) or np.any(np.isnan(arr)) or np.any(arr <= 0):
            raise ValueError(f"integrator limit must be > 0 per channel (inf: unbounded), "
                             f"{self.size} channel(s), got {limit!r}")
        self.limit = None if np.all(np.isinf(arr)) else arr
        self._neg_limit = None if self.limit is None else -arr

    def reset(self) -> None:
        self.y = np.zeros(self.size)

    def step(self, u, dt: float) -> np.ndarray:
        self.y = self.y + dt * np.asarray(u, float)
        if self.limit is not None:     # np.clip(y, −L, L)'s values, without its dispatch
            self.y = np.minimum(np.maximum(self.y, self._neg_limit), self.limit)
        return self.y

    def step_scalar(self, u: float, dt: float) -> float:
        """:meth:`step` of a one-channel integrator for a float input, in floats (bitwise the
        same values, ``clip``'s NaN included). Returns the new state (also in :attr:`y`)."""
        y = float(self.y[0]) + dt * u
        if self.limit is not None:
            lim = float(self.limit[0])
            y = min(max(y, -lim), lim) if y == y else y
        self.y = np.array([y])
        return y

    @property
    def clamped(self) -> np.ndarray:
        """Per channel, whether the state sits at its bound (all ``False`` without one)."""
        if self.limit is None:
            return np.zeros(self.size, bool)
        return np.abs(self.y) >= self.limit


class SecondOrderHighPass:
    """Butterworth high-pass, 2nd order, bilinear transform at sample time ``dt``, per channel."""

    def __init__(self, cutoff_hz: float, dt: float, size: int):
        positive(cutoff_hz, "high-pass cutoff_hz [Hz]")
        positive(dt, "high-pass sample time dt [s]")
        size = count(size, "high-pass size (channels)")
        if cutoff_hz >= 0.5 / dt:
            raise ValueError(f"high-pass cutoff {cutoff_hz} Hz must be below the Nyquist "
                             f"frequency {0.5 / dt} Hz")
        k = math.tan(math.pi * cutoff_hz * dt)
        q = math.sqrt(2.0)
        norm = 1.0 / (1.0 + q * k + k * k)
        self.b = np.array([1.0, -2.0, 1.0]) * norm
        self.a = np.array([2.0 * (k * k - 1.0) * norm, (1.0 - q * k + k * k) * norm])
        self.size = size
        self.reset()

    def reset(self, u0=None):
        u0 = np.zeros(self.size) if u0 is None else np.asarray(u0, float)
        self.u1, self.u2 = u0.copy(), u0.copy()
        self.y1, self.y2 = np.zeros(self.size), np.zeros(self.size)

    def step(self, u) -> np.ndarray:
        b, a = self.b, self.a
        y = b[0] * u + b[1] * self.u1 + b[2] * self.u2 - a[0] * self.y1 - a[1] * self.y2
        self.u2, self.u1 = self.u1, np.array(u, float)
        self.y2, self.y1 = self.y1, y
        return y
