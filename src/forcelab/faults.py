"""Faults of a real robot cell, injected into the closed loop, and the safe stop.

:class:`Faults` says which faults a run suffers (every field 0: none, the default; then
:func:`forcelab.simulate` runs exactly as without it, bitwise). Where each acts:

========================  ===========================================================
sensors (raw samples)     ``force_saturation`` clips the wrist F/T per component;
                          ``stuck_sensor`` repeats the wrist F/T and joint-torque
                          samples (undetectable: not flagged); ``nan_rate`` makes a
                          channel's sample NaN; ``dropout_burst`` delivers nothing on
                          every channel
driver                    :class:`~forcelab.sensors.SensorDriver`: a missing or
                          non-finite sample is replaced by the last valid one and
                          flagged in ``Measurement.stale``
loop policy               a channel the controller uses (``Controller.channels``) held
                          longer than ``Controller.max_stale`` stops the run:
                          :class:`SafeStop`
command path              ``delay_ticks`` (before the first command arrives, the plant
                          holds the first command: zeros would drop a gravity-loaded arm,
                          which is not what a delay tests); then ``torque_limit`` clips
                          (logged as ``tau_applied``)
clock                     ``jitter``: each period lasts ``dt (1 + jitter u)``,
                          ``u ~ U[−1, 1]``; the controller still uses ``dt``; the log's
                          ``t`` is the true time, ``t_control`` the controller's
environment               ``contact_loss``: the surface retracts by :data:`RETRACTION`
                          along its outward normal, then returns (``plant.retract``;
                          ``ValueError`` where the environment cannot retract)
========================  ===========================================================

The one-off faults (``dropout_burst``, ``stuck_sensor``, ``contact_loss``) start at the
first tick at or after ``at`` × the run's duration and last ``ceil(length / dt)`` ticks. The
first tick's samples are always delivered: a driver starts the loop on valid samples. Fault
randomness has its own generators (seeded ``[seed, 1]`` for samples, ``[seed, 2]`` for the
clock), never the sensors', so the sensor noise is the same as in the fault-free run.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from forcelab.config import NATURAL, NONNEG, PROBABILITY, UNIT_OPEN, param, validate
from forcelab.sensors import CHANNELS, LABELS, SensorDriver
from forcelab.validation import positive

#: How far the surface retracts under ``contact_loss`` [m].
RETRACTION = 0.02

_FORCE, _TORQUE = CHANNELS.index("force"), CHANNELS.index("joint_torque")


class SafeStop(RuntimeError):
    """A controller or the loop stopped the run safely, for the reason in the message.

    Like :class:`~forcelab.SimulationDiverged`, ``.result`` holds the partial log (the ticks
    that ran) and ``.t`` the time of the stop [s]; a controller raising it from ``step``
    leaves both to the loop. ``.cause`` says which safety limit stopped it (the safety
    layer, :mod:`forcelab.safety`, sets ``"force_cap"``, ``"joint_velocity"`` or
    ``"workspace"``); ``None`` for a controller's or the stale-sample policy's stop.
    """

    def __init__(self, message: str, result=None, t: float | None = None,
                 cause: str | None = None):
        super().__init__(message)
        self.result = result
        self.t = t
        self.cause = cause


@dataclass(frozen=True)
class Faults:
    """The faults of one run (0: off), and a scenario's ``faults`` config section: each
    field's unit, meaning and legal range are declared once, here (``faults.<field>``).
    The one-off faults (``dropout_burst``, ``stuck_sensor``, ``contact_loss``) begin at
    ``at`` × the run's duration; the others last the whole run. Torque limit ``|τ| <=
    torque_limit`` [N m] and F/T saturation ``±force_saturation`` [N] per component; under
    ``jitter`` each control period lasts ``dt (1 + jitter u)``, ``u ~ U[−1, 1]``.
    """

    at: float = param(0.5, "", "start of the one-off faults, as a fraction of the run",
                      check=PROBABILITY)
    dropout_burst: float = param(0.0, "s", "every sensor delivers nothing for this long, once",
                                 check=NONNEG)
    nan_rate: float = param(0.0, "", "probability that a measurement sample is non-finite",
                            check=PROBABILITY)
    stuck_sensor: float = param(0.0, "s", "the wrist and joint-torque sensors freeze this long",
                                check=NONNEG)
    delay_ticks: int = param(0, "", "the command reaches the plant this many ticks late",
                             check=NATURAL)
    jitter: float = param(0.0, "", "the control period varies by up to this fraction",
                          check=UNIT_OPEN)
    torque_limit: float = param(0.0, "N m", "actuator saturation |tau| <= this (0: none)",
                                check=NONNEG)
    force_saturation: float = param(0.0, "N", "the F/T sensor clips at this (0: none)",
                                    check=NONNEG)
    contact_loss: float = param(0.0, "s", "the surface retracts by 2 cm for this long, once",
                                check=NONNEG)

    def __post_init__(self):
        if isinstance(self.delay_ticks, np.integer):
            object.__setattr__(self, "delay_ticks", int(self.delay_ticks))
        validate(self, "faults.")                  # the declared ranges, also when built here
        object.__setattr__(self, "delay_ticks", int(self.delay_ticks))

    @classmethod
    def from_config(cls, cfg) -> Faults:
        """From any dataclass with these fields (a scenario's ``faults`` section)."""
        return cls(**dataclasses.asdict(cfg))

    @property
    def active(self) -> bool:
        """Whether any fault is on (``at`` alone is not a fault)."""
        return any(getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "at")

    def check(self, plant) -> None:
        """``ValueError`` where a fault does not apply to ``plant`` (``contact_loss`` on an
        environment that cannot retract: a rigid constraint, a human arm, free space)."""
        if self.contact_loss:
            retract = getattr(plant, "retract", None)
            if retract is None:
                raise ValueError(f"contact_loss does not apply to {type(plant).__name__}: "
                                 "it cannot move its environment")
            retract(0.0)          # a no-op where it applies, the ValueError where it does not

    def start(self, plant, sensors, controller, dt: float, n: int, seed) -> Injection:
        """The per-run state of these faults (the stage
        :class:`~forcelab.sim.stages.FaultInjection` calls this in its ``start``)."""
        self.check(plant)
        return Injection(self, plant, sensors, controller, dt, n, seed)


def _ticks(length: float, dt: float) -> int:
    return math.ceil(length / dt - 1e-9) if length > 0 else 0


class Injection:
    """One run's faults: the stage :class:`~forcelab.sim.stages.FaultInjection` calls
    :meth:`tick`, :meth:`measure`, :meth:`command` and :meth:`period` every tick, and
    :meth:`close` at the end (whatever ended it)."""

    def __init__(self, faults: Faults, plant, sensors, controller, dt: float, n: int, seed):
        f = self.faults = faults
        self.plant, self.sensors, self.dt = plant, sensors, dt
        self.driver = SensorDriver()
        base = [] if seed is None else [int(seed)]
        self._sample_rng = np.random.default_rng([*base, 1])
        self._clock_rng = np.random.default_rng([*base, 2])
        k0 = math.ceil(f.at * (n - 1) - 1e-9)
        b0 = max(k0, 1)            # the first tick is always delivered
        self.burst = range(b0, b0 + _ticks(f.dropout_burst, dt))
        self.stuck = range(k0, k0 + _ticks(f.stuck_sensor, dt))
        self.loss = range(k0, k0 + _ticks(f.contact_loss, dt))
        self._stuck = None
        self._retracted = False
        d = f.delay_ticks
        self._buffer = np.zeros((d + 1, plant.nq)) if d else None
        self.t_true = 0.0
        self.name = type(controller).__name__
        channels = tuple(getattr(controller, "channels", CHANNELS))
        unknown = [c for c in channels if c not in CHANNELS]
        if unknown:
            raise ValueError(f"{self.name}.channels names {unknown}; channels are {CHANNELS}")
        self._watch = [CHANNELS.index(c) for c in channels]
        self.max_stale = positive(getattr(controller, "max_stale", 0.05),
                                  f"{self.name}.max_stale [s]", allow_zero=True)
        self._max_ticks = math.floor(self.max_stale / dt + 1e-9)
        self._age = [0] * len(CHANNELS)

    # ------------------------------------------------------------------ environment
    def tick(self, k: int) -> None:
        """Start of tick ``k`` (before the plant is observed): contact loss on or off."""
        if self.loss:
            if k == self.loss.start:
                self.plant.retract(RETRACTION)
                self._retracted = True
            elif k == self.loss.stop and self._retracted:
                self.plant.retract(0.0)
                self._retracted = False

    def close(self) -> None:
        """Put the surface back if the run ended during a contact loss."""
        if self._retracted:
            self.plant.retract(0.0)
            self._retracted = False

    # ------------------------------------------------------------------ sensors
    def measure(self, truth, rng, k: int):
        """The measurement the controller sees at tick ``k``. Raises :class:`SafeStop` when
        a channel the controller uses has been held longer than its ``max_stale``."""
        f = self.faults
        s = self.sensors.samples(truth, rng)
        if f.force_saturation:
            s[_FORCE] = np.clip(s[_FORCE], -f.force_saturation, f.force_saturation)
        if k in self.stuck:
            if k == self.stuck.start:
                self._stuck = (s[_TORQUE], s[_FORCE])
            else:
                s[_TORQUE], s[_FORCE] = self._stuck
        if f.nan_rate and k:
            hit = self._sample_rng.random(len(s)) < f.nan_rate
            for i in np.flatnonzero(hit):
                if s[i].size:
                    s[i] = np.full(s[i].shape, np.nan)
        if k in self.burst:
            s = [None if y.size else y for y in s]
        try:
            meas = self.driver.deliver(truth.t, s)
        except ValueError as exc:
            raise SafeStop(f"{self.name}: {exc}") from None
        stale = meas.stale
        for i in self._watch:
            if CHANNELS[i] not in stale:
                self._age[i] = 0
                continue
            self._age[i] += 1
            if self._age[i] > self._max_ticks:
                raise SafeStop(f"{self.name}: {LABELS[CHANNELS[i]]} silent for "
                               f"{self._age[i] * self.dt * 1e3:.0f} ms > "
                               f"{self.max_stale * 1e3:.0f} ms")
        return meas

    # ------------------------------------------------------------------ command, clock
    def command(self, u: np.ndarray, k: int) -> np.ndarray:
        """What reaches the plant at tick ``k`` for the command ``u``: delayed, saturated."""
        f = self.faults
        if self._buffer is not None:
            d = f.delay_ticks
            self._buffer[k % (d + 1)] = u
            u = self._buffer[(k - d) % (d + 1) if k >= d else 0].copy()
        if f.torque_limit:
            u = np.clip(u, -f.torque_limit, f.torque_limit)
        return u

    def period(self, k: int) -> float:
        """The true length of control period ``k`` [s] (under jitter, advances
        ``t_true``, the true time of the next tick)."""
        dt = self.dt
        if self.faults.jitter:
            dt = dt * (1.0 + self.faults.jitter * (2.0 * self._clock_rng.random() - 1.0))
            self.t_true += dt
        return dt
