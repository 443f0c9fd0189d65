"""Scalar reference signals with analytic first and second derivatives."""

from __future__ import annotations

import math
from dataclasses import dataclass


class Signal:
    """A scalar function of time with derivatives: ``value``, ``d1``, ``d2``."""

    def value(self, t: float) -> float:
        raise NotImplementedError

    def d1(self, t: float) -> float:
        raise NotImplementedError

    def d2(self, t: float) -> float:
        raise NotImplementedError

    def __add__(self, other: "Signal") -> "Signal":
        return Sum((self, as_signal(other)))


@dataclass(frozen=True)
class Constant(Signal):
    c: float = 0.0

    def value(self, t):
        return self.c

    def d1(self, t):
        return 0.0

    def d2(self, t):
        return 0.0


@dataclass(frozen=True)
class Sine(Signal):
    """``offset + amplitude · sin(ω t + phase)``; a cosine is ``phase = π/2``."""

    offset: float = 0.0
    amplitude: float = 1.0
    omega: float = 1.0
    phase: float = 0.0

    def value(self, t):
        return self.offset + self.amplitude * math.sin(self.omega * t + self.phase)

    def d1(self, t):
        return self.amplitude * self.omega * math.cos(self.omega * t + self.phase)

    def d2(self, t):
        return -self.amplitude * self.omega**2 * math.sin(self.omega * t + self.phase)


def Cosine(offset=0.0, amplitude=1.0, omega=1.0, phase=0.0) -> Sine:
    """``offset + amplitude · cos(ω t + phase)``."""
    return Sine(offset, amplitude, omega, phase + math.pi / 2)


@dataclass(frozen=True)
class Sum(Signal):
    terms: tuple

    def value(self, t):
        return sum(s.value(t) for s in self.terms)

    def d1(self, t):
        return sum(s.d1(t) for s in self.terms)

    def d2(self, t):
        return sum(s.d2(t) for s in self.terms)


@dataclass(frozen=True)
class Ramp(Signal):
    """``start + rate·t``, the smooth step-in of an approach."""

    start: float = 0.0
    rate: float = 0.0

    def value(self, t):
        return self.start + self.rate * t

    def d1(self, t):
        return self.rate

    def d2(self, t):
        return 0.0


def as_signal(s) -> Signal:
    """A number becomes a :class:`Constant`; a :class:`Signal` passes through."""
    if isinstance(s, Signal):
        return s
    try:
        return Constant(float(s))
    except (TypeError, ValueError):
        raise ValueError(f"expected a Signal or a number, got {s!r}") from None
