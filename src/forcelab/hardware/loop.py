"""The hardware loop: a forcelab controller drives a torque-controlled arm at 1 kHz.

:func:`run` is :func:`forcelab.simulate`'s counterpart on a robot (``docs/hardware.md``):

1. connect (an IP: :class:`~forcelab.hardware.link.FrankaLink`; or any link object, such as
   :class:`~forcelab.hardware.fake.PlantLink`) and read the state;
2. check the model agreement (:mod:`forcelab.hardware.agreement`) and the joint limits;
3. start from where the robot is: a ``q0`` farther than ``start_tolerance`` from the robot's
   pose is reached first by a slow minimum-jerk joint motion (peak ``limits.start_speed``,
   joint PD scaled by the nominal ``M``'s diagonal), or refused with the distance
   (``start="refuse"``); the reference is then anchored at the actual start (its position
   shifted and its orientation turned by the difference between the robot's pose and the
   reference's at ``t = 0``); the controller's and the force source's first ticks run once
   on the robot's sample, nothing sent, and both are reset (:func:`_warm`: a compiled
   kernel's first call loads its code, which the 1 kHz loop has no time for);
4. per tick: read the state into the controller's :class:`~forcelab.signals.Measurement`
   (``q``, ``q̇``, the measured joint torques, the force from the :class:`ForceSource`),
   check the :class:`~forcelab.hardware.limits.Monitor`'s limits, call the controller,
   remove the nominal gravity the robot adds itself, limit the rate and the efforts, write
   the torques; time the tick;
5. a stop (any limit, an exception from the controller or from libfranka, Ctrl-C) brakes the
   arm (joint damping until it is still, at most :data:`BRAKE_TIME`), finishes the motion
   and raises :class:`~forcelab.faults.SafeStop` with ``.cause``, ``.t`` and the partial
   ``.result``.

The result is a :class:`~forcelab.sim.SimResult` with :func:`forcelab.simulate`'s signals:
``t`` (the robot's clock from the task's start), ``q``, ``v``, ``tau`` (the controller's
command, gravity included, as in simulation), ``tau_joint`` (measured), ``x`` (the robot's
``O_T_EE``), ``quat``, ``x_des``, ``f_des``, ``q_des``, ``f_contact`` (**measured**: the
force source's reading; on a robot there are no true signals, ``meta["f_contact_source"]``
says which), ``f_est`` and ``diag/*``; plus ``tau_sent`` (what was written), ``compute_s``
(each tick's compute time) and ``success_rate``. ``meta["timing"]`` holds the compute time's
median, p99 and max, the missed deadlines, the longest run of them, the robot periods longer
than one tick, and the control-command success rate.
"""

from __future__ import annotations

import math
import time
import numpy as np

from forcelab.faults import SafeStop
from forcelab.hardware.agreement import Tolerances, check as check_agreement
from forcelab.hardware.force import ForceSource
from forcelab.hardware.limits import HardwareLimits, Monitor
from forcelab.rotations import to_quaternion
from forcelab.signals import Measurement, Reference
from forcelab.sim.result import SimResult

DT = 1e-3
#: A start pose this close to the robot's [rad, per joint] needs no move.
START_TOLERANCE = 0.01
#: Farther than this [rad] the move to the start is refused even with ``start="move"``.
MAX_START_DISTANCE = 1.5
#: The longest brake after a stop [s], and the joint speed [rad/s] that counts as still.
BRAKE_TIME, STILL = 0.5, 0.01
#: The start move's joint PD, as a natural frequency [rad/s] and damping ratio on M's diagonal.
MOVE_OMEGA, MOVE_ZETA = 25.0, 1.0


class StartPoseError(ValueError):
    """The robot is not at the start pose and the run may not move it there."""


class Anchored:
    """``reference`` moved to the robot's actual start: positions shifted by ``dx``, the
    orientation turned by ``dR`` (``R(t) ← dR R(t)``)."""

    def __init__(self, reference, dx, dR):
        self.reference, self.dx, self.dR = reference, np.asarray(dx, float), dR

    def __call__(self, t: float) -> Reference:
        r = self.reference(t)
        return r._replace(x=None if r.x is None else r.x + self.dx,
                          R=None if r.R is None else self.dR @ r.R)


def anchor(reference, robot, q):
    """``reference`` anchored at the pose ``robot`` has at ``q`` (see :class:`Anchored`)."""
    r0 = reference(0.0)
    x, R, _ = robot.pose(q)
    dx = np.zeros(3) if r0.x is None else x - np.asarray(r0.x, float)
    dR = np.eye(3) if r0.R is None else R @ np.asarray(r0.R, float).T
    return Anchored(reference, dx, dR)


def connect(robot, realtime: str = "enforce"):
    """A link: ``robot`` itself where it is one (has ``start``), else a
    :class:`~forcelab.hardware.link.FrankaLink` to the address ``robot``."""
    if hasattr(robot, "start") and hasattr(robot, "read"):
        return robot
    if not isinstance(robot, str) or not robot:
        raise ValueError(f"robot = {robot!r}: expected the robot's IP address or a link object")
    from forcelab.hardware.link import FrankaLink

    return FrankaLink(robot, realtime)


def _limits(limits) -> HardwareLimits:
    if limits is None:
        return HardwareLimits()
    if isinstance(limits, dict):
        return HardwareLimits(**limits)
    if not isinstance(limits, HardwareLimits):
        raise TypeError(f"limits = {limits!r}: expected a HardwareLimits or a dict of its fields")
    return limits


def start_distance(q, q0) -> tuple[float, int]:
    """The largest joint distance [rad] between ``q`` and ``q0``, and its joint."""
    d = np.abs(np.asarray(q, float) - np.asarray(q0, float))
    return float(d.max()), int(d.argmax())


def run(controller, reference, robot, duration: float = 10.0, *, model, q0=None,
        start: str = "move", force: str = "robot", ft=None, limits=None,
        tolerances: Tolerances = Tolerances(), realtime: str = "enforce",
        observer_bandwidth: float = 30.0, meta: dict | None = None) -> SimResult:
    """Run ``controller`` on the robot for ``duration`` [s] and return its log.

    Parameters
    ----------
    controller : Controller
        Built on its nominal model, never on the simulator's or the robot's objects.
    reference : callable ``t -> Reference``
        Anchored at the actual start (module docstring, step 3).
    robot : str or link
        The robot's IP address (``pylibfranka``) or a link object
        (:mod:`forcelab.hardware.link`).
    model : RobotModel
        The nominal model of the arm (``robots.get("fr3")``, or the controller's own): the
        gravity removed, the limits, the agreement check, the observer.
    q0 : (7,) array_like, optional
        The start pose (a scenario's ``q0``); ``None``: where the robot is.
    start : ``"move"`` or ``"refuse"``
        What to do when the robot is farther than :data:`START_TOLERANCE` from ``q0``.
    force : ``"robot"``, ``"ft"``, ``"observer"`` or ``"none"``
        The force source (:mod:`forcelab.hardware.force`); ``ft``: the F/T sensor's callable.
    limits : HardwareLimits or dict, optional
        The safety limits (:mod:`forcelab.hardware.limits`).
    realtime : ``"enforce"`` or ``"ignore"``
        libfranka's real-time requirement (an IP only): ``"enforce"`` on a real robot.

    Raises
    ------
    SafeStop
        A limit, an exception or Ctrl-C ended the motion: ``.cause``, ``.t``, ``.result``.
    ModelMismatch, StartPoseError, ValueError
        Before anything moved.
    """
    limits = _limits(limits)
    if start not in ("move", "refuse"):
        raise ValueError(f"start = {start!r}: expected 'move' or 'refuse'")
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration!r}: expected a finite number > 0 [s]")
    source = ForceSource(force, model, ft, observer_bandwidth)
    link = connect(robot, realtime)
    try:
        sample = link.read()
        agree = check_agreement(model, sample, link.vendor_model(), tolerances)
        monitor = Monitor(limits, model, DT)
        monitor.check_pose(sample.q)
        q0 = sample.q.copy() if q0 is None else np.asarray(q0, float)
        dist, joint = start_distance(sample.q, q0)
        if dist > START_TOLERANCE and (start == "refuse" or dist > MAX_START_DISTANCE):
            raise StartPoseError(f"the robot is {dist:.4f} rad (joint {joint}) from the start "
                                 f"pose q0 = {np.round(q0, 4).tolist()}"
                                 + ("" if start == "refuse" else
                                    f", farther than the {MAX_START_DISTANCE} rad a start "
                                    "move may cover")
                                 + "; move it there first" + ("" if start == "move" else
                                                              " or use start='move'"))
        monitor.check_pose(q0, "at the start pose q0")
        warm = _warm(controller, anchor(reference, model, sample.q), source, sample)
        return _drive(link, controller, reference, model, duration, q0, dist, source, monitor,
                      dict(meta or {}, agreement=agree.__dict__, force_source=force,
                           warm_s=warm))
    finally:
        link.close()


#: Controller ticks run before the motion (:func:`_warm`): the task-space laws take their
#: compiled path from their second tick.
WARM_TICKS = 3


def _warm(controller, reference, source, sample) -> float:
    """The controller's and the force source's first ticks, run on the robot's current
    sample before the motion starts (nothing sent), then both reset: the first call of a
    compiled kernel loads its code from numba's cache (or compiles it: 0.05–5 s), which
    inside the 1 kHz loop would hold the last command that long (measured on franky-sim's
    FR3 before this warm-up: the first compiled tick stalled 0.2 s and the arm pressed
    100 N into the table). ``reference``: anchored as the motion's is (the same array types:
    numba compiles one version per type, a read-only array's included). Returns the seconds
    it took (``meta["warm_s"]``)."""
    t0 = time.perf_counter()
    ref = reference(0.0)
    controller.reset(DT)
    source.reset()
    for k in range(WARM_TICKS):
        f = source.read(sample, DT if k else 0.0)
        u = controller.step(k * DT, Measurement(k * DT, sample.q, sample.dq, sample.tau_J, f,
                                                np.zeros(0)), ref)
        source.record(np.asarray(u, float))
    controller.reset(DT)
    source.reset()
    return time.perf_counter() - t0


class _Tick:
    """The per-tick state the loop and its stop share."""

    def __init__(self):
        self.k = 0
        self.t = 0.0


class _LinkError(Exception):
    """An exception from the robot link (libfranka's), carried past the loop's own."""


class _Session:
    """The torque session with libfranka's order kept: every write follows a read (a read
    after a read first writes a zero command, one period of gravity only; a finish after a
    write first reads). What the link raises comes out as :class:`_LinkError`."""

    def __init__(self, ctrl):
        self.ctrl, self.pending = ctrl, False
        self.last = None

    def read(self):
        try:
            if self.pending:
                self.ctrl.write(np.zeros(7))
            self.last = self.ctrl.read()
        except Exception as exc:
            raise _LinkError(exc) from exc
        self.pending = True
        return self.last

    def write(self, tau) -> None:
        try:
            self.ctrl.write(tau)
        except Exception as exc:
            raise _LinkError(exc) from exc
        self.pending = False

    def finish(self) -> None:
        try:
            if not self.pending:
                self.read()
            self.ctrl.finish()
        finally:
            self.pending = False
            self.ctrl = self.last = None    # nothing of the session outlives the motion


def _drive(link, controller, reference, model, duration, q0, dist, source, monitor, meta):
    ctrl = _Session(link.start())
    finished = False
    tick = _Tick()
    logs = None
    try:
        sample, _ = ctrl.read()
        moved = 0.0
        if dist > START_TOLERANCE:
            moved, sample = _move(ctrl, sample, model, q0, monitor)
        ref_fn = anchor(reference, model, sample.q)
        meta.update(start_move_s=moved, start_distance=dist,
                    anchor_dx=ref_fn.dx.tolist())
        controller.reset(DT)
        source.reset()
        n = int(round(duration / DT)) + 1
        logs, _, diag = _logs(n, model, controller, reference)
        t0 = sample.time
        meta["robot_time_start"] = t0
        period = DT
        nan3 = np.full(3, np.nan)
        nanq = np.full(model.nq, np.nan)
        slow = 0
        for k in range(n):
            tick.k = k
            if k:
                sample, period = ctrl.read()
                if period > 1.5 * DT:
                    slow += 1
            tc = time.perf_counter()
            t = tick.t = k * DT
            q, dq = sample.q, sample.dq
            f = source.read(sample, DT if k else 0.0)
            x = sample.O_T_EE[:3, 3]
            ref = ref_fn(t)
            logs["t"][k] = sample.time - t0
            logs["q"][k], logs["v"][k], logs["tau_joint"][k] = q, dq, sample.tau_J
            logs["x"][k], logs["quat"][k] = x, to_quaternion(sample.O_T_EE[:3, :3])
            logs["f_contact"][k] = f
            logs["x_des"][k] = nan3 if ref.x is None else ref.x
            logs["f_des"][k] = nan3 if ref.f is None else ref.f
            logs["q_des"][k] = nanq if ref.q is None else ref.q
            logs["success_rate"][k] = sample.success_rate
            logs["rows"] = k + 1
            monitor.check(t, q, dq, x, f)
            meas = Measurement(t, q, dq, sample.tau_J, f, np.zeros(0))
            try:
                u = np.asarray(controller.step(t, meas, ref), float)
            except SafeStop:
                raise
            except Exception as exc:
                raise SafeStop(f"controller: {type(exc).__name__}: {exc}",
                               cause="controller") from exc
            if u.shape != (model.nq,) or not np.all(np.isfinite(u)):
                raise SafeStop(f"controller: command {np.round(u, 4).tolist()} is not a finite "
                               f"({model.nq},) vector at t = {t:.3f} s", cause="controller")
            g = model.gravity(q)
            sent = monitor.limit(u - g)
            source.record(sent + g)
            logs["tau"][k], logs["tau_sent"][k] = u, sent
            f_est = controller.f_est
            logs["f_est"][k] = nan3 if f_est is None else f_est
            if diag is not None:
                diag[k] = controller.diag
            spent = time.perf_counter() - tc
            logs["compute_s"][k] = spent
            monitor.timed(t, spent)
            if k < n - 1:
                ctrl.write(sent)
        meta["slow_periods"] = slow
        finished = True
        _finish(ctrl)
        return _result(logs, logs["rows"], meta, monitor, controller)
    except KeyboardInterrupt:
        stop = SafeStop(f"interrupted (Ctrl-C) at t = {tick.t:.3f} s", cause="interrupt")
        _stop(ctrl, model, stop, tick, logs, monitor, controller, meta, link_ok=True)
        raise stop from None
    except SafeStop as stop:
        _stop(ctrl, model, stop, tick, logs, monitor, controller, meta, link_ok=True)
        raise
    except _LinkError as err:
        if finished:
            raise err.__cause__ from None
        # an exception from the link (libfranka: a reflex, a lost connection)
        exc = err.__cause__
        stop = SafeStop(f"libfranka: {type(exc).__name__}: {exc}", cause="libfranka")
        _stop(ctrl, model, stop, tick, logs, monitor, controller, meta, link_ok=False)
        raise stop from exc
    except Exception as exc:
        if finished:
            raise
        # forcelab's own failure mid-motion: the arm is still stopped cleanly
        stop = SafeStop(f"forcelab: {type(exc).__name__}: {exc}", cause="error")
        _stop(ctrl, model, stop, tick, logs, monitor, controller, meta, link_ok=True)
        raise stop from exc


def _logs(n, model, controller, reference):
    nq = model.nq
    logs = {name: np.full((n, w), np.nan) for name, w in
            (("q", nq), ("v", nq), ("tau", nq), ("tau_joint", nq), ("tau_sent", nq),
             ("x", 3), ("x_des", 3), ("f_contact", 3), ("f_des", 3), ("f_est", 3),
             ("q_des", nq), ("quat", 4))}
    logs["t"] = np.full(n, np.nan)
    logs["compute_s"] = np.full(n, np.nan)
    logs["success_rate"] = np.full(n, np.nan)
    logs["rows"] = 0
    names = tuple(controller.diag_names)
    diag = logs["_diag"] = np.full((n, len(names)), np.nan) if names else None
    return logs, names, diag


def _result(logs, rows, meta, monitor, controller) -> SimResult:
    signals = {k: v[:rows].copy() for k, v in logs.items() if k not in ("rows", "_diag")}
    diag_names, diag = tuple(controller.diag_names), logs["_diag"]
    for j, name in enumerate(diag_names):
        signals[f"diag/{name}"] = diag[:rows, j].copy()
    c = signals["compute_s"]
    c = c[np.isfinite(c)]
    sr = signals["success_rate"]
    meta = dict(meta, dt_control=DT, controller=type(controller).__name__,
                diag_names=list(diag_names), hardware=True,
                timing={"ticks": int(rows),
                        "compute_median_ms": float(1e3 * np.median(c)) if c.size else None,
                        "compute_p99_ms": float(1e3 * np.percentile(c, 99)) if c.size else None,
                        "compute_max_ms": float(1e3 * c.max()) if c.size else None,
                        "budget_ms": 1e3 * monitor.limits.budget,
                        "missed_deadlines": monitor.missed,
                        "longest_miss_run": monitor.worst_run,
                        "consecutive_misses_allowed": monitor.limits.misses,
                        "slow_periods": meta.get("slow_periods"),
                        "success_rate_min": float(np.nanmin(sr)) if sr.size else None,
                        "success_rate_last": float(sr[-1]) if sr.size else None},
                limits={k: getattr(monitor.limits, k) for k in
                        ("force_cap", "joint_speed", "cartesian_speed", "workspace",
                         "joint_margin", "torque_rate", "budget", "misses")},
                rate_limited_ticks=monitor.guard.rate_limited)
    return SimResult(signals, meta)


def _finish(ctrl) -> None:
    if ctrl.ctrl is None:
        return
    try:
        ctrl.finish()
    except Exception:     # the motion may already be over (libfranka ended it)
        pass


def _brake(ctrl, model) -> float:
    """Joint damping until every joint is slower than :data:`STILL`; the time it took."""
    t = 0.0
    sample = ctrl.last[0] if ctrl.pending else ctrl.read()[0]
    while t < BRAKE_TIME and np.abs(sample.dq).max() >= STILL:
        d = 2.0 * MOVE_OMEGA * np.diag(model.mass_matrix(sample.q))
        ctrl.write(np.clip(-d * sample.dq, -model.limits.effort, model.limits.effort))
        sample, period = ctrl.read()
        t += period
    return t


def _stop(ctrl, model, stop, tick, logs, monitor, controller, meta, link_ok) -> None:
    """Brake, finish the motion and attach the partial log to ``stop``."""
    braked = None
    if link_ok:
        try:
            braked = _brake(ctrl, model)
        except Exception as exc:     # the link failed while braking: say so, keep the log
            meta["brake_error"] = f"{type(exc).__name__}: {exc}"
    _finish(ctrl)
    stop.t = tick.t if stop.t is None else stop.t
    if logs is not None:
        meta = dict(meta, stop_cause=stop.cause, stop_message=str(stop), brake_s=braked)
        stop.result = _result(logs, logs["rows"], meta, monitor, controller)


def _move(ctrl, sample, model, q0, monitor):
    """A minimum-jerk joint motion from ``sample``'s pose to ``q0`` at peak speed
    ``limits.start_speed``, joint PD on the nominal ``M``'s diagonal (gravity is the
    robot's), then 0.3 s to settle; the time it took [s] and the last sample. ``SafeStop``
    where the monitor's limits trip on the way (all but the force cap: no force is read
    while moving; the times in its messages are the move's)."""
    qa = sample.q.copy()
    no_force = np.zeros(3)
    dq = q0 - qa
    T = max(1.0, 1.875 * float(np.abs(dq).max()) / monitor.limits.start_speed)
    t = 0.0
    while True:
        s = min(t / T, 1.0)
        p = s ** 3 * (10 - 15 * s + 6 * s * s)
        pd = (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / T if t < T else 0.0
        q_d, v_d = qa + p * dq, pd * dq
        m = np.diag(model.mass_matrix(sample.q))
        tau = m * (MOVE_OMEGA ** 2 * (q_d - sample.q) + 2 * MOVE_ZETA * MOVE_OMEGA
                   * (v_d - sample.dq))
        monitor.check(t, sample.q, sample.dq, sample.O_T_EE[:3, 3], no_force)
        ctrl.write(np.clip(tau, -model.limits.effort, model.limits.effort))
        sample, period = ctrl.read()
        t += period
        if t >= T + 0.3:
            break
    return t, sample
