"""Measurement models: encoders, joint-torque sensors and a wrist force/torque sensor.

Each channel adds a constant bias and white Gaussian noise and, with a given probability
per sample, drops out (the last good sample is held, as a real fieldbus driver does). All
randomness comes from the ``numpy.random.Generator`` the simulator seeds, so a seed gives
bitwise-identical runs.

:class:`SensorDriver` is the fieldbus driver between the channels and a controller, used
when faults are injected (:mod:`forcelab.faults`): it checks every sample, and a missing or
non-finite one is replaced by the channel's last valid sample and flagged in
``Measurement.stale``. Without faults the loop reads :meth:`Sensors.measure` directly (no
per-tick check: a non-finite true state stops the loop before it reaches the sensors).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forcelab.rotations import from_quaternion
from forcelab.signals import Measurement, Truth
from forcelab.validation import all_finite, as_vector, finite, positive

#: Gravity in the world (task) frame of the spatial arms [m/s²].
GRAVITY = np.array([0.0, 0.0, -9.81])
#: A six-axis sensor's torque noise and bias per unit of its force noise and bias [m]: the
#: ratio of an ATI Mini45's torque to force resolution (1/752 N m against 1/16 N).
TORQUE_PER_FORCE = 0.02

#: The channels of a :class:`Sensors` suite, in :class:`~forcelab.signals.Measurement` order.
CHANNELS = ("encoder", "velocity", "joint_torque", "force", "aux")
#: What each channel is, for messages.
LABELS = {"encoder": "encoders", "velocity": "velocity estimate",
          "joint_torque": "joint-torque sensors", "force": "wrist force sensor",
          "aux": "motor encoders"}


@dataclass
class Channel:
    """One noisy channel: ``y = x + bias + N(0, noise_std²)``, held on dropout."""

    noise_std: float = 0.0
    bias: float = 0.0
    dropout: float = 0.0

    def __post_init__(self):
        self.noise_std = positive(self.noise_std, "sensor noise_std", allow_zero=True)
        self.bias = finite(self.bias, "sensor bias")
        self.dropout = finite(self.dropout, "sensor dropout")
        if not 0.0 <= self.dropout < 1.0:
            raise ValueError(f"sensor dropout probability must be in [0, 1), got {self.dropout}")
        self._last = None

    def reset(self):
        self._last = None

    def __call__(self, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        if self.dropout and self._last is not None and rng.random() < self.dropout:
            return self._last
        y = x + self.bias if self.bias else x.copy()
        if self.noise_std:
            y = y + rng.normal(0.0, self.noise_std, x.shape)
        self._last = y
        return y


@dataclass
class WristSensor(Channel):
    """A six-axis force/torque sensor at the flange carrying a tool, read in its own frame
    ``S`` (the end effector's; ``R`` its orientation in the world, ``truth.quat``).

    It reads what the tool side exerts on it: the tool's weight and the reaction of what
    the tool touches, plus offsets that stay in ``S`` (a sensor zeroed some time ago)::

        F = Rᵀ (m g − f) + b_F,    T = c × Rᵀ m g − r × Rᵀ f + b_T

    with ``f`` the force the robot exerts on the environment (``truth.f_contact``), ``m`` and
    ``c`` the tool's mass [kg] and centre of mass (``S``) [m], ``r`` (``tip``) where the
    contact acts, and ``b_F = bias``, ``b_T = TORQUE_PER_FORCE · bias`` on every axis; white
    noise ``noise_std`` on ``F`` and ``TORQUE_PER_FORCE · noise_std`` on ``T``. The tool's
    own acceleration is left out (a slow tool; the press slides at 0.08 m/s). In the loop
    it is the force channel and delivers ``F`` (dropout held as any channel);
    :meth:`wrench` gives ``[F, T]``, what a static identification reads
    (:func:`~forcelab.identification.procedure.identify_tool`). A controller sees the
    reading through the suite's ``stage`` (:class:`~forcelab.identification.ToolCompensation`):
    turned into the world frame, with the weight and bias that stage knows removed.
    """

    tool_mass: float = 0.0
    tool_com: tuple = (0.0, 0.0, 0.0)
    tip: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        super().__post_init__()
        self.tool_mass = positive(self.tool_mass, "tool_mass [kg]", allow_zero=True)
        self.tool_com = as_vector(self.tool_com, 3, "tool_com [m]")
        self.tip = as_vector(self.tip, 3, "tip [m]")

    def _loads(self, truth: Truth):
        if not truth.quat.size:
            raise ValueError("a wrist sensor in its own frame needs a spatial arm (the "
                             "truth's orientation); this plant is planar")
        Rt = from_quaternion(truth.quat).T
        return Rt @ (self.tool_mass * GRAVITY), Rt @ truth.f_contact

    def read(self, truth: Truth, rng: np.random.Generator) -> np.ndarray:
        """The force ``F`` (3,) of one sample (the loop's force channel)."""
        weight, f = self._loads(truth)
        return self(weight - f, rng)

    def wrench(self, truth: Truth, rng: np.random.Generator) -> np.ndarray:
        """``[F, T]`` (6,) of one sample, no dropout."""
        weight, f = self._loads(truth)
        F = weight - f + self.bias + rng.normal(0.0, self.noise_std, 3)
        T = (np.cross(self.tool_com, weight) - np.cross(self.tip, f)
             + TORQUE_PER_FORCE * (self.bias + rng.normal(0.0, self.noise_std, 3)))
        return np.concatenate([F, T])


@dataclass
class Sensors:
    """The sensor suite of one robot.

    Attributes
    ----------
    encoder, velocity, joint_torque, force, aux : Channel
        Link encoders [rad], velocity estimate [rad/s], joint-torque sensors [N m], wrist
        force/torque sensor (task frame) [N], transmission-side encoders [rad].
    stage : callable, optional
        ``stage(q, F) -> f``: what the cell's driver makes of the force channel's sample
        before the controller sees it, from the encoders' ``q`` (a
        :class:`~forcelab.identification.ToolCompensation` for a :class:`WristSensor`: the
        reading in the world frame with the tool's weight and the bias removed). Built from
        the controller's own model and what was identified, never from the plant.
    differentiate : bool
        ``True``: the velocity estimate is the backward difference of the encoder samples,
        ``(q̃_k − q̃_{k−1}) / (t_k − t_{k−1})`` (zero at the first sample), as a drive without
        a tachometer gives it, so the encoder noise reaches it divided by the period; the
        velocity channel's own noise and dropout then act on that. ``False``: the true
        velocity through the velocity channel.
    """

    encoder: Channel = None
    velocity: Channel = None
    joint_torque: Channel = None
    force: Channel = None
    aux: Channel = None
    differentiate: bool = False
    stage: object = None

    def __post_init__(self):
        for name in ("encoder", "velocity", "joint_torque", "force", "aux"):
            if getattr(self, name) is None:
                setattr(self, name, Channel())
        self._previous = None       # (t, encoder sample) for the differenced velocity
        self._exact = False         # known at reset (a channel may be changed until then)

    @classmethod
    def ideal(cls) -> "Sensors":
        return cls()

    def reset(self):
        chans = (self.encoder, self.velocity, self.joint_torque, self.force, self.aux)
        for ch in chans:
            ch.reset()
        self._previous = None
        #: Every channel exact (no bias, noise or dropout) and no differencing: a sample is
        #: a copy of the true signal, with no random draw (what the channels would give).
        self._exact = (not self.differentiate and self.stage is None
                       and type(self).samples is Sensors.samples
                       and all(type(ch) is Channel and not (ch.bias or ch.noise_std or ch.dropout)
                               for ch in chans))

    def _velocity(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        if not self.differentiate:
            return v
        prev, self._previous = self._previous, (t, q)
        if prev is None or t <= prev[0]:
            return np.zeros_like(q)
        return (q - prev[1]) / (t - prev[0])

    def measure(self, truth: Truth, rng: np.random.Generator) -> Measurement:
        if self._exact:
            return Measurement(truth.t, truth.q.copy(), truth.v.copy(), truth.tau_joint.copy(),
                               truth.f_contact.copy(), truth.aux.copy())
        return Measurement(truth.t, *self.samples(truth, rng))

    def samples(self, truth: Truth, rng: np.random.Generator) -> list:
        """The raw samples of every channel, in :data:`CHANNELS` order: what :meth:`measure`
        delivers, with the same random draws (so injected faults leave the noise unchanged)."""
        q = self.encoder(truth.q, rng)
        v = self.velocity(self._velocity(truth.t, q, truth.v), rng)
        tau = self.joint_torque(truth.tau_joint, rng)
        f = (self.force.read(truth, rng) if isinstance(self.force, WristSensor)
             else self.force(truth.f_contact, rng))
        if self.stage is not None:
            f = self.stage(q, f)
        return [q, v, tau, f, self.aux(truth.aux, rng)]


class SensorDriver:
    """The driver between the channels and the controller, as a fieldbus driver behaves.

    :meth:`deliver` takes one raw sample per channel (``None``: nothing arrived) and checks
    each: a missing or non-finite sample is replaced by that channel's last valid sample and
    the channel is named in ``Measurement.stale``. So a non-finite value, injected or true,
    never reaches a controller; how long a controller may run on held samples is its own
    policy (``Controller.max_stale``, enforced by the loop).
    """

    def __init__(self):
        self._valid = [None] * len(CHANNELS)

    def reset(self) -> None:
        self._valid = [None] * len(CHANNELS)

    def deliver(self, t: float, samples: list) -> Measurement:
        """The measurement of one tick from ``samples`` (modified in place).

        Raises ``ValueError`` where a channel has never delivered a valid sample (nothing to
        hold: the loop cannot start on it).
        """
        stale = []
        for i, y in enumerate(samples):
            if y is not None and (y.size == 0 or all_finite(y)):
                self._valid[i] = y
                continue
            if self._valid[i] is None:
                raise ValueError(f"the {LABELS[CHANNELS[i]]} delivered no valid sample "
                                 f"by t = {t:.4g} s: nothing to hold")
            samples[i] = self._valid[i]
            stale.append(CHANNELS[i])
        return Measurement(t, *samples, stale=tuple(stale))
