"""The safety layer: stated limits that stop a run, or bound its command, in every loop.

:class:`Safety` states the limits (a frozen dataclass, and a scenario's ``safety`` config
section: ``safety.<field>``); :meth:`Safety.start` makes the per-run :class:`Guard` that
:func:`forcelab.simulate` calls each tick. What each limit does:

=====================  =================================================================
force cap              a true contact force ``‖f‖`` above ``force_cap`` [N] stops the run
                       (:class:`~forcelab.faults.SafeStop`, cause ``"force_cap"``)
anti-windup            every force integral the controller keeps is clamped so that its
                       term in the command stays within ``±force_integral`` [N] per axis
                       (``Controller.bound_force_integrals``, scheme: clamping in
                       :class:`~forcelab.filters.Integrator`)
joint velocity         a joint's true speed above ``velocity_scale`` × its declared limit
                       stops the run (cause ``"joint_velocity"``), naming the joint
workspace              the true tool point leaving the ``workspace`` box stops the run
                       (cause ``"workspace"``)
torque rate            the command's change per tick is limited to ``torque_rate · dt``
                       per joint (a rate limiter, like libfranka's ``limitRate``; it bounds
                       the command, it never stops)
reach                  at build time, a reference whose position leaves the arm's reach
                       ball is refused (``ValueError`` with the numbers), and a wall the
                       arm cannot reach gives a warning (:func:`reference_reach`,
                       :func:`environment_reach`)
=====================  =================================================================

**Defaults.** ``simulate(..., safety=None)`` uses ``Safety()``: on an arm that declares
velocity limits (the plant's :class:`~forcelab.plants.limits.LimitMonitor`: the Panda, the
UR5) the velocity stop at the declared limits, the force cap
``max(FORCE_CAP_FACTOR · peak ‖f_d‖, FORCE_CAP_FLOOR)`` (8 × the reference's peak desired
force, at least 20 N; for ``f_d`` = 10 N the shipped press tasks peak at 16 N on the model
plant, 20 N under the realistic condition and 42.3 N on MuJoCo's own contact, at t = 0) and the anti-windup bound equal to the force
cap; no torque-rate limit and no workspace box. On an arm that declares no limits (the
papers' arms) only what is set explicitly acts, and the reach check. ``safety=False``: off.

**What reads what.** In simulation the guard reads the plant's *true* signals
(``Truth.f_contact``, ``.v``, ``.x``): it stands for the robot's own protective layer,
which watches its own joint sensors and force limits independently of the controller's
(possibly faulty, saturated or stale) sensors. A stop keeps the partial result
(``SafeStop.result``, ``.t``), the offending tick's row included, and names its cause in
one line and in ``SafeStop.cause``.

**Cost.** A guard that never trips changes nothing (bitwise); per tick it costs the
sum of squares of the contact force and one comparison per joint with a declared speed
limit (on Python floats: no numpy call on the path), and, when set, the box's and the
rate limiter's comparisons (a clip only on a tick it cuts); measured in ``docs/safety.md``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from forcelab.config import NONNEG, Range, param, validate
from forcelab.environments.wall import SpringWall
from forcelab.faults import SafeStop

#: The default force cap is this multiple of the reference's peak desired force ...
FORCE_CAP_FACTOR = 8.0
#: ... and never below this [N] (a task that asks for no force still has a cap).
FORCE_CAP_FLOOR = 20.0
#: The reference is sampled at this many instants over the run (peak force, reach).
SAMPLES = 201
#: Relative slack of the reach test (a reference exactly at full stretch is reachable).
REACH_SLACK = 1e-9
_CAP = Range(0.0, finite=False)


@dataclass(frozen=True)
class Safety:
    """The limits of the safety layer (a scenario's ``safety`` section). 0 means "the
    default" for ``force_cap`` and ``force_integral`` and "none" for ``torque_rate``;
    ``inf`` means none for the first two."""

    enabled: bool = param(True, "", "run the safety layer (on an arm that declares velocity "
                          "limits with the defaults below; elsewhere the limits set here)")
    force_cap: float = param(0.0, "N", "stop when the true contact force |f| exceeds this (0: "
                             "max(8 x peak |f_d|, 20 N) on an arm that declares limits, none "
                             "elsewhere; inf: none)", check=_CAP)
    force_integral: float = param(0.0, "N", "anti-windup: each force integral's term in the "
                                  "command is clamped to +- this per axis (0: the force cap; "
                                  "inf: unbounded)", check=_CAP)
    velocity_scale: float = param(1.0, "", "stop when a joint's true speed exceeds this x its "
                                  "declared velocity limit (0: no velocity stop)", check=NONNEG)
    torque_rate: float = param(0.0, "N m/s", "limit each joint command's rate of change to "
                               "this (0: none)", check=NONNEG)
    workspace: tuple = param((), "m", "box the true tool point x must stay in: (low_1, ..., "
                             "low_k, high_1, ..., high_k) in the log's x coordinates; (): none")

    def __post_init__(self):
        validate(self, "safety.")
        object.__setattr__(self, "workspace", tuple(float(v) for v in self.workspace))

    @classmethod
    def from_config(cls, cfg) -> Safety:
        """From any dataclass with these fields (a scenario's ``safety`` section)."""
        return cls(**dataclasses.asdict(cfg))

    def start(self, plant, controller, reference, duration: float, dt: float) -> Guard | None:
        """The per-run guard of these limits on ``plant`` (``None`` where none acts; the
        controller's force integrals stay unbounded, as :func:`forcelab.simulate` starts
        every run). Raises ``ValueError`` for a reference out of the arm's reach or a
        workspace box of the wrong size."""
        if not self.enabled:
            return None
        robot = getattr(plant, "robot", None)
        if robot is not None:
            reference_reach(robot, reference, duration)
        monitor = getattr(plant, "monitor", None)
        declared = monitor is not None and bool(monitor.velocity)
        cap = self.force_cap
        if cap == 0.0:
            cap = (max(FORCE_CAP_FACTOR * _peak_force(reference, duration), FORCE_CAP_FLOOR)
                   if declared else math.inf)
        integral = cap if self.force_integral == 0.0 else self.force_integral
        bound = getattr(controller, "bound_force_integrals", None)
        bounded = bound is not None and math.isfinite(integral)
        if bounded:
            bound(integral)
        velocity = []
        if self.velocity_scale and monitor is not None:
            velocity = [(i, self.velocity_scale * vmax, monitor.names[i])
                        for i, vmax in monitor.velocity]
        box = None
        if self.workspace:
            if robot is not None:
                k = robot.task_dim
            else:                        # a bare plant: the size of the reference's x
                x0 = reference(0.0).x
                if x0 is None:
                    raise ValueError("safety.workspace needs the task's size: a plant with a "
                                     "robot, or a reference with a position x")
                k = len(x0)
            box = _box(self.workspace, k)
        guard = Guard(cap, velocity, self.torque_rate * dt if self.torque_rate else None, box)
        guard.meta = {"force_cap": None if math.isinf(cap) else cap,
                      "force_integral": None if math.isinf(integral) else integral,
                      "velocity_limits": {n: v for _, v, n in velocity},
                      "torque_rate": self.torque_rate or None,
                      "workspace": list(self.workspace) or None}
        return guard if guard.active or bounded else None


def _box(workspace: tuple, k: int) -> tuple[np.ndarray, np.ndarray]:
    if len(workspace) != 2 * k:
        raise ValueError(f"safety.workspace = {workspace!r}: expected {2 * k} values (the "
                         f"{k} lower bounds, then the {k} upper bounds) [m]")
    lo, hi = np.array(workspace[:k]), np.array(workspace[k:])
    if np.any(lo >= hi):
        raise ValueError(f"safety.workspace = {workspace!r}: each lower bound must be below "
                         "its upper bound")
    return lo, hi


class Guard:
    """One run's safety limits: :func:`forcelab.simulate` calls :meth:`limit` on each
    command (torque rate) and :meth:`check` on each tick's true state, after the tick's row
    is logged. Both work on Python floats (``tolist``): at these sizes that is cheaper than
    any numpy call, and nothing is allocated while every limit holds."""

    def __init__(self, force_cap: float, velocity: list, rate_step: float | None, box):
        self.force_cap = force_cap
        self._f2 = force_cap * force_cap
        self.velocity = velocity                  # [(joint, limit, name)]
        self.rate_step = rate_step
        self.box = box
        self._box = None if box is None else list(zip(range(len(box[0])), box[0].tolist(),
                                                      box[1].tolist()))
        self.rate_limited = 0                     # ticks whose command the rate limit cut
        self._u_prev = None
        self.meta: dict = {}

    @property
    def active(self) -> bool:
        """Whether any per-tick check or limit acts (:meth:`check`, :meth:`limit`)."""
        return (math.isfinite(self.force_cap) or bool(self.velocity)
                or self.rate_step is not None or self.box is not None)

    def limit(self, u: np.ndarray) -> np.ndarray:
        """``u`` with its change from the previous command cut to ``±torque_rate · dt`` per
        joint (the first command of a run passes: a gravity-loaded arm starts on its
        holding torque, not on zero)."""
        if self.rate_step is None:
            return u
        ul, prev = u.tolist(), self._u_prev
        if prev is not None:
            d = self.rate_step
            for a, b in zip(ul, prev):
                if a - b > d or b - a > d:
                    p = np.array(prev)
                    u = np.clip(u, p - d, p + d)
                    ul = u.tolist()
                    self.rate_limited += 1
                    break
        self._u_prev = ul
        return u

    def check(self, t: float, truth) -> None:
        """:class:`~forcelab.faults.SafeStop` (with its ``cause``) when the true state at
        ``t`` breaks a limit."""
        f2 = 0.0
        for a in truth.f_contact.tolist():
            f2 += a * a
        if f2 > self._f2:
            raise SafeStop(f"safety: contact force {math.sqrt(f2):.5g} N > cap "
                           f"{self.force_cap:.4g} N at t = {t:.3f} s", cause="force_cap")
        if self.velocity:
            vl = truth.v.tolist()
            for i, vmax, name in self.velocity:
                s = vl[i]
                if s > vmax or s < -vmax:
                    raise SafeStop(f"safety: joint {i} ({name}) at {abs(s):.4g} rad/s > "
                                   f"limit {vmax:.4g} rad/s at t = {t:.3f} s",
                                   cause="joint_velocity")
        if self._box is not None:
            xl = truth.x.tolist()
            for j, lo, hi in self._box:
                if xl[j] < lo or xl[j] > hi:
                    raise SafeStop(f"safety: tool point x[{j}] = {xl[j]:.4g} m leaves the "
                                   f"workspace [{lo:.4g}, {hi:.4g}] m at t = {t:.3f} s",
                                   cause="workspace")


# ------------------------------------------------------------------ reach
def reach_ball(robot) -> tuple[np.ndarray, float] | None:
    """``(centre, radius)``: every tool point the arm can take lies within ``radius`` [m] of
    ``centre`` (its first joint's origin, in the task frame, where ``x`` is logged): the sum
    of the joint-to-joint distances along the chain to the tool frame, plus each prismatic
    joint's largest travel. A necessary condition only (a point inside may still be out of
    the joints' ranges). ``None`` where a prismatic joint has no finite travel."""
    m = robot.model
    frame = m.frames[robot.ee_id]
    j = int(frame.parentJoint if hasattr(frame, "parentJoint") else frame.parent)
    radius = float(np.linalg.norm(frame.placement.translation))
    lo, hi = robot.limits.lower, robot.limits.upper
    first = j
    while j > 0:
        short = m.joints[j].shortname()
        if "Prismatic" in short or short.startswith("JointModelP"):
            idx = m.joints[j].idx_q
            travel = max(abs(lo[idx]), abs(hi[idx]))
            if not math.isfinite(travel):
                return None
            radius += travel
        if m.parents[j] > 0:
            radius += float(np.linalg.norm(m.jointPlacements[j].translation))
        first, j = j, m.parents[j]
    if first == 0:
        return None
    origin = np.zeros(3)
    p = m.jointPlacements[first].translation        # the first joint's origin is fixed
    origin[:] = p
    centre = robot.R_TW @ (origin - robot.p_WT)
    return centre, radius


def reference_reach(robot, reference, duration: float, samples: int = SAMPLES) -> None:
    """``ValueError`` (with the time, ``x_d``, its distance and the reach) where the
    position reference leaves the arm's reach ball (:func:`reach_ball`) within
    ``duration``; works for any reference (hand-built or the catalog's)."""
    ball = reach_ball(robot)
    if ball is None:
        return
    centre, radius = ball
    times = np.linspace(0.0, duration, samples)
    table = _table(reference, times)
    if table is not None:               # the same samples, one vectorised pass to the first out
        if table.x is None or table.x.shape[1:] != centre.shape:
            return
        far = np.flatnonzero(np.linalg.norm(table.x - centre, axis=1)
                             > radius * (1.0 + REACH_SLACK) * (1.0 - 1e-12))
        times = times[far]              # the candidates, rechecked below one by one
    for t in times:
        x = reference(float(t)).x
        if x is None or np.shape(x) != centre.shape:
            return
        d = float(np.linalg.norm(np.asarray(x, float) - centre))
        if d > radius * (1.0 + REACH_SLACK):
            raise ValueError(f"safety: the reference leaves the reach of {robot.name!r} at "
                             f"t = {t:.3f} s: x_d = {np.round(x, 4).tolist()} m is {d:.4g} m "
                             f"from its base {np.round(centre, 4).tolist()} m, beyond its "
                             f"reach {radius:.4g} m")


def environment_reach(robot, environment) -> str | None:
    """A message where ``environment`` (a :class:`~forcelab.environments.SpringWall`) lies
    beyond the arm's reach ball, so no contact can ever be made; else ``None``."""
    if robot is None or not isinstance(environment, SpringWall):
        return None
    ball = reach_ball(robot)
    if ball is None or ball[0].shape != environment.normal.shape:
        return None
    centre, radius = ball
    gap = environment.offset - float(environment.normal @ centre) - radius
    if gap <= 0.0:
        return None
    return (f"safety: the wall at offset {environment.offset:.4g} m along n = "
            f"{np.round(environment.normal, 4).tolist()} is {gap:.4g} m beyond the reach "
            f"{radius:.4g} m of {robot.name!r}: no contact is possible")


def _table(reference, times):
    """The reference's exact samples at ``times``, vectorised, where it has a table
    (:func:`forcelab.references.trajectory.tabulated`, as the run's ticks read it), else
    ``None`` (sampled a call a time)."""
    from forcelab.references.trajectory import tabulated
    return tabulated(reference, times)


def _peak_force(reference, duration: float, samples: int = SAMPLES) -> float:
    """The largest ``‖f_d(t)‖`` [N] of ``reference`` over the run (0 without a force)."""
    times = np.linspace(0.0, duration, samples)
    table = _table(reference, times)
    if table is not None:
        return 0.0 if table.f is None else max(   # from 0, as the scan: the scalar norm
            0.0, *(float(np.linalg.norm(f)) for f in table.f))
    peak = 0.0
    for t in times:
        f = reference(float(t)).f
        if f is not None:
            peak = max(peak, float(np.linalg.norm(f)))
    return peak
