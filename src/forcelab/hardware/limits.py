"""The hardware loop's safety limits and the per-tick monitor that enforces them.

What a person expects before trusting a robot with a controller (issue 27); every stop is a
:class:`~forcelab.faults.SafeStop` whose ``cause`` names it, and the loop then brakes,
finishes the motion and keeps the partial log (:func:`forcelab.hardware.run`):

==================  ========================================================================
cause               what trips it (defaults: :class:`HardwareLimits`)
==================  ========================================================================
``force_cap``       the measured contact force ``‖f‖`` above ``force_cap`` [N] (the
                    force source's reading: the robot's estimate, the F/T sensor or the
                    observer)
``joint_velocity``  a joint faster than ``joint_speed`` × its datasheet limit
``cartesian_speed`` the tool point faster than ``cartesian_speed`` [m/s] (nominal ``J q̇``)
``workspace``       the tool point (the robot's ``O_T_EE``) out of the ``workspace`` box
``joint_limit``     a joint closer than ``joint_margin`` [rad] to a datasheet limit (the
                    robot's pose and ``q0`` are checked before anything moves; every
                    check but the force cap acts during the move to the start too)
``deadline``        ``misses`` consecutive ticks whose compute time (state read → torque
                    written) exceeded ``budget`` [s]
``controller``      the controller raised (its exception named)
``libfranka``       the robot link raised (a reflex, a lost connection: libfranka's message)
``interrupt``       Ctrl-C
``error``           forcelab's own code raised mid-motion (a bug: named, the arm still
                    stopped)
==================  ========================================================================

The torque rate is limited, never stopped: each joint's command changes by at most
``torque_rate`` [N m/s] × the period (the FR3's 1000 N m/s, like libfranka's ``limitRate``),
and the command is clipped to the datasheet efforts. The force cap, joint speed, workspace
and rate limit are :class:`forcelab.safety.Guard`'s, the simulator's safety layer, here
reading the robot's signals instead of a plant's true ones.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from forcelab.config import NONNEG, POSITIVE, param, validate
from forcelab.faults import SafeStop
from forcelab.robots.franka import TORQUE_RATE
from forcelab.safety import Guard, _box


@dataclass(frozen=True)
class HardwareLimits:
    """The hardware loop's limits (``inf`` or ``()``: none; see the module's table)."""

    force_cap: float = param(40.0, "N", "stop when the measured contact force |f| exceeds "
                             "this (inf: none)", check=POSITIVE)
    joint_speed: float = param(0.5, "", "stop when a joint is faster than this x its "
                               "datasheet speed limit", check=POSITIVE)
    cartesian_speed: float = param(0.5, "m/s", "stop when the tool point is faster than this",
                                   check=POSITIVE)
    workspace: tuple = param((), "m", "box the tool point (O_T_EE) must stay in: (x_lo, y_lo, "
                             "z_lo, x_hi, y_hi, z_hi) in the base frame; (): none")
    joint_margin: float = param(0.05, "rad", "stop when a joint comes this close to a "
                                "datasheet limit", check=NONNEG)
    torque_rate: float = param(TORQUE_RATE, "N m/s", "limit each joint command's rate of "
                               "change to this (the FR3's 1000 N m/s)", check=POSITIVE)
    budget: float = param(8e-4, "s", "compute-time budget of one tick (state read to torque "
                          "written), of the 1 ms period", check=POSITIVE)
    misses: int = param(5, "", "stop after this many consecutive ticks over budget")
    start_speed: float = param(0.2, "rad/s", "peak joint speed of the move to the start pose",
                               check=POSITIVE)

    def __post_init__(self):
        validate(self, "limits.")
        object.__setattr__(self, "workspace", tuple(float(v) for v in self.workspace))
        if self.workspace:
            _box(self.workspace, 3)

    def replace(self, **changes) -> HardwareLimits:
        return dataclasses.replace(self, **changes)


class _Signals(NamedTuple):     # what Guard.check reads, from the robot's signals
    f_contact: np.ndarray
    v: np.ndarray
    x: np.ndarray


class Monitor:
    """One run's checks of :class:`HardwareLimits` on ``robot`` (the nominal model: its
    datasheet limits and Jacobian); :meth:`check` on each tick's state before the controller
    runs, :meth:`limit` on its command, :meth:`timed` on the tick's compute time."""

    def __init__(self, limits: HardwareLimits, robot, dt: float):
        self.limits, self.robot, self.dt = limits, robot, dt
        lim = robot.limits
        names = [robot.model.names[i] for i in range(1, robot.model.njoints)]
        velocity = [(i, limits.joint_speed * v, names[i]) for i, v in enumerate(lim.velocity)
                    if math.isfinite(v)]
        box = _box(limits.workspace, 3) if limits.workspace else None
        self.guard = Guard(limits.force_cap, velocity, limits.torque_rate * dt, box)
        self.lower = lim.lower + limits.joint_margin
        self.upper = lim.upper - limits.joint_margin
        self.effort = lim.effort
        self.names = names
        self.missed = 0           # ticks over budget
        self.run_of_misses = 0    # consecutive, now
        self.worst_run = 0

    def check_pose(self, q, what: str = "at the start") -> None:
        """``SafeStop`` (cause ``joint_limit``) when ``q`` is inside a limit's margin."""
        bad = np.flatnonzero((q < self.lower) | (q > self.upper))
        if bad.size:
            i = int(bad[0])
            lo, hi = self.robot.limits.lower[i], self.robot.limits.upper[i]
            raise SafeStop(f"safety: joint {i} ({self.names[i]}) at {q[i]:.4f} rad is within "
                           f"{self.limits.joint_margin:g} rad of its limit [{lo:.4f}, "
                           f"{hi:.4f}] {what}", cause="joint_limit")

    def check(self, t: float, q, dq, x, f) -> None:
        """The state's checks at ``t`` (see the module's table)."""
        self.check_pose(q, f"at t = {t:.3f} s")
        self.guard.check(t, _Signals(f, dq, x))
        v = self.robot.pose(q)[2][:3] @ dq
        s = float(math.sqrt(v @ v))
        if s > self.limits.cartesian_speed:
            raise SafeStop(f"safety: tool point at {s:.4g} m/s > cap "
                           f"{self.limits.cartesian_speed:.4g} m/s at t = {t:.3f} s",
                           cause="cartesian_speed")

    def limit(self, tau: np.ndarray) -> np.ndarray:
        """The command rate-limited and clipped to the efforts."""
        return np.clip(self.guard.limit(tau), -self.effort, self.effort)

    def timed(self, t: float, seconds: float) -> None:
        """Count a tick's compute time; ``SafeStop`` (cause ``deadline``) at ``misses``
        consecutive ticks over ``budget``."""
        if seconds <= self.limits.budget:
            self.run_of_misses = 0
            return
        self.missed += 1
        self.run_of_misses += 1
        self.worst_run = max(self.worst_run, self.run_of_misses)
        if self.run_of_misses >= self.limits.misses:
            raise SafeStop(f"safety: {self.run_of_misses} consecutive ticks over the compute "
                           f"budget {1e3 * self.limits.budget:.3g} ms (last "
                           f"{1e3 * seconds:.3g} ms) at t = {t:.3f} s", cause="deadline")
