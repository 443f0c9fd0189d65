"""Scalar reference signals with analytic first and second derivatives."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from forcelab.validation import finite


class Signal:
    """A scalar function of time with derivatives: ``value``, ``d1``, ``d2``.

    The dataclass signals check at construction that their parameters are finite numbers.
    """

    def __post_init__(self):
        for f in fields(self):
            finite(getattr(self, f.name), f"{type(self).__name__} signal {f.name}")

    def value(self, t: float) -> float:
        raise NotImplementedError

    def d1(self, t: float) -> float:
        raise NotImplementedError

    def d2(self, t: float) -> float:
        raise NotImplementedError

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(value, d1)`` at each of ``times`` (a float array): the floats :meth:`value` and
        :meth:`d1` give one time at a time, bit for bit (the signals below form the same
        operations elementwise, the sines by ``math``, as their scalar forms do)."""
        return (np.array([self.value(t) for t in times.tolist()]),
                np.array([self.d1(t) for t in times.tolist()]))

    def sample3(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(value, d1, d2)`` at each of ``times``: :meth:`sample` and :meth:`d2` a time at
        a time, bit for bit (a signal whose three share one evaluation gives them at once)."""
        value, d1 = self.sample(times)
        return value, d1, np.array([self.d2(t) for t in times.tolist()])

    def __add__(self, other: "Signal") -> "Signal":
        return Sum((self, as_signal(other)))


@dataclass(frozen=True)
class Constant(Signal):
    c: float = 0.0

    def value(self, t):
        return self.c

    def d1(self, t):
        return 0.0

    def sample(self, times):
        return np.full(times.shape, float(self.c)), np.zeros(times.shape)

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

    def sample(self, times):
        arg = (self.omega * times + self.phase).tolist()
        sin = np.array([math.sin(a) for a in arg])
        cos = np.array([math.cos(a) for a in arg])
        return self.offset + self.amplitude * sin, (self.amplitude * self.omega) * cos


def Cosine(offset=0.0, amplitude=1.0, omega=1.0, phase=0.0) -> Sine:
    """``offset + amplitude · cos(ω t + phase)``."""
    return Sine(offset, amplitude, omega, finite(phase, "Cosine signal phase") + math.pi / 2)


@dataclass(frozen=True)
class Sum(Signal):
    terms: tuple

    def __post_init__(self):
        if not (isinstance(self.terms, (tuple, list)) and self.terms
                and all(isinstance(s, Signal) for s in self.terms)):
            raise ValueError(f"Sum signal terms must be a non-empty tuple of Signals, got "
                             f"{self.terms!r}"[:300])

    def value(self, t):
        return sum(s.value(t) for s in self.terms)

    def d1(self, t):
        return sum(s.d1(t) for s in self.terms)

    def d2(self, t):
        return sum(s.d2(t) for s in self.terms)

    def sample(self, times):
        value, d1 = np.zeros(times.shape), np.zeros(times.shape)   # sum() starts at 0
        for s in self.terms:
            v, d = s.sample(times)
            value, d1 = value + v, d1 + d
        return value, d1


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

    def sample(self, times):
        return self.start + self.rate * times, np.full(times.shape, float(self.rate))


def as_signal(s, name: str = "signal") -> Signal:
    """A finite number becomes a :class:`Constant`; a :class:`Signal` passes through;
    anything else is refused by ``name``."""
    if isinstance(s, Signal):
        return s
    if isinstance(s, (str, bytes, bool)) or s is None:
        raise ValueError(f"{name} must be a Signal or a finite number, got {s!r}")
    try:
        return Constant(finite(s, name))
    except ValueError:
        raise ValueError(f"{name} must be a Signal or a finite number, got {s!r}"[:300]) from None


def as_signals(seq, name: str, size: int | None = None) -> tuple:
    """A tuple of :func:`as_signal` results (one per axis), refused by ``name`` if it is not a
    sequence, has an entry that is not a signal or a finite number, or (with ``size``) has
    another length."""
    if isinstance(seq, (str, bytes, Signal)) or not hasattr(seq, "__len__") \
            or getattr(seq, "ndim", 1) != 1:
        raise ValueError(f"{name} must be a sequence of Signals or numbers, got {seq!r}"[:300])
    if size is not None and len(seq) != size:
        raise ValueError(f"{name} needs {size} signals (one per axis), got {len(seq)}")
    return tuple(as_signal(s, f"{name}[{i}]") for i, s in enumerate(seq))
