"""A run as compiled calls: the plant, the law and the loop's checks in numba kernels.

:func:`forcelab.simulate`'s Python loop spends about 55 µs of a 2-link tick outside the
plant's compiled step (``docs/performance.md``): the observation, the sensors, the reference,
the law's numpy calls, the stages' hooks and the log's row copies, no piece above 13 µs.
:func:`plan` gives one of two compiled routes where a run's parts allow it.

:class:`Plan` (``meta["loop"] == "compiled"``) runs the whole schedule (observe, measure,
law, log, RK4 step with the command held) in blocks of ticks inside one kernel
(:func:`_loop`) where every part has a compiled form:

- the plant: a :class:`~forcelab.plants.ModelPlant` on its compiled chain
  (:mod:`forcelab.plants.serial_chain`'s ``_observe_out`` and ``_rk4``, the kernels its own
  ``observe`` and ``step`` call), rigid joints, free space or a spring wall, planar;
- the law: one whose module gives a compiled form on the controller's own nominal model
  (:func:`forcelab.controllers.impedance_compiled.compiled_law`; never the plant's objects);
- the reference: a :class:`~forcelab.references.TrajectoryReference`, tabulated at the
  ticks' times by its signals' ``sample`` (the floats ``reference(t)`` gives, bit for bit);
- the sensors: bias and white noise per channel (drawn from the run's generator a block at
  a time, in the order the channels draw it tick by tick), the encoders' differenced
  velocity; no dropout, no driver stage;
- the stages: the default ones, and a :class:`~forcelab.sim.stages.FaultInjection` that
  only delays the command. The kernel raises a flag where any stage, or the plant's limit
  watch, would act: a non-finite state or command, a joint speed past the divergence
  bound, a joint near or past a declared position or velocity limit (the plant's stop
  scan, :meth:`~forcelab.plants.joint_stops.JointStops.scan`) or a command past an effort
  limit. A flagged run is run again from its start by the Python loop (the kernel touched
  neither the plant, the controller nor the generator's state), so a stop, a warning, a
  limit's record or a partial result is exactly what the Python loop makes.

:class:`Ticks` (``"compiled plant"``) keeps a law without a compiled form in Python: each
tick one kernel call (:func:`_tick`: the step over the last period, the sample, the same
checks, the plant's log rows), then the sensors and the controller's ``step``; a flagged
tick is handed to the Python loop at that tick (:class:`Resume`). It also takes a spatial
arm, a drive, joint friction, a rigid constraint and the safety guard's check of each row
(called in Python), but no fault.

Anything else, or ``simulate(compiled=False)``, is the Python loop. The results equal the
Python loop's to rounding (the law's sums in another order; :class:`Ticks` bitwise:
``tests/test_compiled_run.py``).
"""

from __future__ import annotations

import copy
import math
from typing import NamedTuple

import numba
import numpy as np

from forcelab.controllers.impedance_compiled import (compiled_law, law, law_reason, scratch,
                                                     store)
from forcelab.faults import SafeStop
from forcelab.plants.joint_stops import STOP_BAND, JointStops
from forcelab.plants.serial_chain import _observe_out, _rk4
from forcelab.references.trajectory import TABLE_TICKS, TickReference, TrajectoryReference
from forcelab.signals import Truth
from forcelab.validation import all_finite

_jit = numba.njit(cache=True, nogil=True)

#: The sources this module's kernels compile in (their digests): numba's cache sees only
#: this file's own stamp, so a change there must change this file too
#: (``tests/test_architecture.py`` checks them; the failure gives the new values).
KERNEL_SOURCES = {
    "forcelab.controllers.impedance_compiled": "eec35e71c0b1",
    "forcelab.plants.joint_stops": "0c1337ec16fc",
    "forcelab.plants.serial_chain": "1ec45ed50ba2",
}


@_jit
def _quiet(y, n, lo, hi, vmax, band_rate):
    """:meth:`JointStops.scan`'s ``0``: every joint farther than ``2|v| dt + STOP_BAND``
    from its position limits and inside its velocity limit (``±inf``: none)."""
    for i in range(n):
        x, s = y[i], y[n + i]
        if x > hi[i] or x < lo[i] or s > vmax[i] or s < -vmax[i]:
            return False
        m = abs(s) * band_rate + STOP_BAND
        if x - lo[i] < m or hi[i] - x < m:
            return False
    return True


@_jit
def _measure(y, nq, t, f, Z, i, noise, bias, col, differentiate, prev, qm, vm, fm):
    """The encoders' ``q̃``, the velocity estimate ``ṽ`` and the wrist's ``f̃`` (of the true
    ``f``) into ``qm, vm, fm``: each channel
    ``(x + b) + σ z`` (:meth:`Channel.__call__`: the bias, then ``normal(0, σ)``; ``z`` row
    ``i`` of the block ``Z`` from column ``col[c]``, ``-1``: no noise, no draw), the
    velocity from the true ``v`` or, ``differentiate``, the encoders' backward difference
    (zero at the first sample; ``prev = [t, q̃]`` of the last one, ``t = NaN`` before)."""
    for j in range(nq):
        z = (0.0 + noise[0] * Z[i, col[0] + j]) if col[0] >= 0 else 0.0
        qm[j] = (y[j] + bias[0]) + z
    first = not (t > prev[0])
    for j in range(nq):
        if not differentiate:
            base = y[nq + j]
        elif first:
            base = 0.0
        else:
            base = (qm[j] - prev[1 + j]) / (t - prev[0])
        z = (0.0 + noise[1] * Z[i, col[1] + j]) if col[1] >= 0 else 0.0
        vm[j] = (base + bias[1]) + z
    if differentiate:
        prev[0] = t
        for j in range(nq):
            prev[1 + j] = qm[j]
    for j in range(fm.shape[0]):                 # the wrist's channel, on the true force
        z = (0.0 + noise[3] * Z[i, col[3] + j]) if col[3] >= 0 else 0.0
        fm[j] = (f[j] + bias[3]) + z


@_jit
def _loop(k0, k1, n, h, substeps, y, clock, u, PC, E, T, offset, Dist, H, W, PN, K, D,
          tracking, pi, Kf, Ki, integ, lim, dt, nf, S, X, XD, FR, Z, noise, bias, col,
          differentiate, prev, delay, lo, hi, vmax, eff, watch, band_rate, speed2, log_q,
          log_v, log_tau, log_x, log_f, log_tj, log_applied, log_fe, log_dg):
    """Ticks ``k0 … k1 − 1`` of an ``n``-tick run from the plant state ``y`` at plant time
    ``clock[0]`` under the held command ``u`` (all three advanced in place; ``Z``: the
    block's noise draws, a row a tick): ``-1``, or the tick at which a check flagged the run
    (its row not written). ``delay > 0``: the plant gets the command of ``delay`` ticks ago
    (the first one before that), logged in ``log_applied``; a force loop (``pi``) logs the
    measured force in ``log_fe`` and ``‖∫e_f‖`` in ``log_dg``."""
    nq = int(PC[0])
    tau = np.empty(nq)
    qm, vm, fm = np.empty(nq), np.empty(nq), np.empty(log_f.shape[1])
    norm = np.zeros(1)
    for k in range(k0, k1):
        for i in range(y.shape[0]):
            if not math.isfinite(y[i]):
                return k
        if watch and not _quiet(y, nq, lo, hi, vmax, band_rate):
            return k
        x, xd, f, RE, tl, ok = _observe_out(PC, E, T, offset, clock[0], y, u, W, Dist)
        _measure(y, nq, clock[0], f, Z, k - k0, noise, bias, col, differentiate, prev, qm,
                 vm, fm)
        law(PN, K, D, tracking, qm, vm, X[k], XD[k], FR[k], nf, pi, Kf, Ki, fm, integ, lim,
            0.0 if k == 0 else dt, norm, tau, S)
        s2 = 0.0
        for j in range(nq):
            s2 += y[nq + j] * y[nq + j]
            if not math.isfinite(tau[j]) or abs(tau[j]) > eff[j]:
                return k
        if s2 > speed2:
            return k
        for j in range(nq):
            log_q[k, j] = y[j]
            log_v[k, j] = y[nq + j]
            log_tau[k, j] = tau[j]
            log_tj[k, j] = tl[j]
        for r in range(x.shape[0]):
            log_x[k, r] = x[r]
        for r in range(f.shape[0]):
            log_f[k, r] = f[r]
        if pi:
            for r in range(fm.shape[0]):
                log_fe[k, r] = fm[r]
            log_dg[k, 0] = norm[0]
        if delay:
            for j in range(nq):
                log_applied[k, j] = log_tau[max(k - delay, 0), j]
        if k < n - 1:
            applied = log_applied[k] if delay else tau
            y1, t1, ok = _rk4(PC, E, T, offset, y, clock[0], applied, h, substeps, W, Dist, H)
            y[:] = y1
            clock[0] = t1
            u[:] = applied
    return -1


@_jit
def _quaternion(R, out):
    """:func:`forcelab.rotations.to_quaternion` of ``R`` (3, 3) into ``out``, ``(w, x, y, z)``
    with ``w ≥ 0``: Eigen's conversion (what ``pin.Quaternion(R)`` runs: Shepperd's method,
    the trace's branch or the largest diagonal's), the same operations, bit for bit."""
    t = R[0, 0] + (R[1, 1] + R[2, 2])        # Eigen's trace sums it so
    if t > 0.0:
        t = math.sqrt(t + 1.0)
        w = 0.5 * t
        t = 0.5 / t
        c = ((R[2, 1] - R[1, 2]) * t, (R[0, 2] - R[2, 0]) * t, (R[1, 0] - R[0, 1]) * t)
    else:
        i = 0
        if R[1, 1] > R[0, 0]:
            i = 1
        if R[2, 2] > R[i, i]:
            i = 2
        j, m = (i + 1) % 3, (i + 2) % 3
        t = math.sqrt(R[i, i] - R[j, j] - R[m, m] + 1.0)
        v = np.empty(3)
        v[i] = 0.5 * t
        t = 0.5 / t
        w = (R[m, j] - R[j, m]) * t
        v[j] = (R[j, i] + R[i, j]) * t
        v[m] = (R[m, i] + R[i, m]) * t
        c = (v[0], v[1], v[2])
    sign = -1.0 if w < 0.0 else 1.0
    out[0], out[1], out[2], out[3] = sign * w, sign * c[0], sign * c[1], sign * c[2]


@_jit
def _tick(k, h, substeps, y, clock, u, PC, E, T, offset, Dist, H, W, lo, hi, vmax, watch,
          band_rate, speed2, log_q, log_v, log_x, log_f, log_tj, xd, RE, log_quat):
    """Tick ``k`` of a run whose law is Python's (:class:`Ticks`): for ``k > 0`` the plant
    stepped over the last period under the held ``u`` (``y``, ``clock[0]`` advanced in
    place), then its true signals at tick ``k`` in the log's rows (``ẋ`` in ``xd``, the end
    effector's orientation in the task frame ``R_TE`` in ``RE``, its quaternion in
    ``log_quat``'s row where that has one per tick: a spatial arm's).
    Returns 0; 1 where a check flags the tick (a non-finite state, a joint near or past a
    declared limit, a joint speed past the divergence bound; the row not written); 2 or 3
    where the rigid constraint's KKT system is singular in the step or at the sample."""
    if k > 0:
        y1, t1, ok = _rk4(PC, E, T, offset, y, clock[0], u, h, substeps, W, Dist, H)
        if not ok:
            return 2
        y[:] = y1
        clock[0] = t1
    nq = int(PC[0])
    s2 = 0.0
    for i in range(y.shape[0]):
        if not math.isfinite(y[i]):
            return 1
    for j in range(nq):
        s2 += y[nq + j] * y[nq + j]
    if s2 > speed2 or (watch and not _quiet(y, nq, lo, hi, vmax, band_rate)):
        return 1
    x, xdot, f, R_TE, tl, ok = _observe_out(PC, E, T, offset, clock[0], y, u, W, Dist)
    if not ok:
        return 3
    for r in range(R_TE.shape[0]):
        for c in range(3):
            RE[r, c] = R_TE[r, c]
    for j in range(nq):
        log_q[k, j] = y[j]
        log_v[k, j] = y[nq + j]
        log_tj[k, j] = tl[j]
    for r in range(x.shape[0]):
        log_x[k, r] = x[r]
        xd[r] = xdot[r]
    for r in range(f.shape[0]):
        log_f[k, r] = f[r]
    if log_quat.shape[0] > k:
        _quaternion(RE, log_quat[k])
    return 0


def _limits(plant):
    """``(lo, hi, vmax, eff, watch)`` of the plant's scanned limits (``±inf``: none)."""
    n = plant.nq
    lo, hi, vmax = np.full(n, -np.inf), np.full(n, np.inf), np.full(n, np.inf)
    for i, _, a, b, s in plant.stops._scanned:
        lo[i], hi[i], vmax[i] = a, b, s
    eff = plant.monitor.effort_bound if plant._effort else np.full(n, np.inf)
    return lo, hi, vmax, np.ascontiguousarray(eff, dtype=float), bool(plant.stops.watch)


def _plant_reason(plant, law_in_kernel: bool):
    """Why the kernel does not cover ``plant`` (a phrase), else ``None``: a model plant on
    its compiled chain, without a human, its methods not replaced, its own joint stops;
    besides, for a law in the kernel (:class:`Plan`), planar, rigid joints without friction
    on a wall or in free space (a :class:`Ticks` run also takes a spatial arm, a drive,
    joint friction and a rigid constraint: their signals are read in Python)."""
    from forcelab.environments.base import FreeSpace
    from forcelab.environments.human import HumanArm
    from forcelab.environments.wall import SpringWall
    from forcelab.plants.model_plant import ModelPlant
    if type(plant) is not ModelPlant:
        return f"the plant {type(plant).__name__}"
    if plant.compiled is None:
        return f"the plant's Pinocchio path ({plant.compiled_reason})"
    if isinstance(plant.environment, HumanArm):
        return "a human (its rows per RK4 stage are Python's)"
    if law_in_kernel and plant._spatial:
        return "a spatial task"
    replaced = [m for m in ("observe", "step") if m in vars(plant)]
    if replaced:                       # a wrapper (a test's, a user's) must see every call
        return f"the plant's {replaced[0]} replaced on the instance"
    if type(plant.stops) is not JointStops:
        return f"the joint stops {type(plant.stops).__name__}"
    if law_in_kernel and type(plant.environment) not in (FreeSpace, SpringWall):
        return f"the environment {type(plant.environment).__name__}"
    if law_in_kernel and (not plant._no_aux or plant.friction is not None):
        return "a drive or joint friction"
    return None


def _reference_table(reference, times):
    """``(X, XD, F, Q)`` of a :class:`TrajectoryReference` at ``times``
    (:meth:`~forcelab.references.TrajectoryReference.table`; ``F``, ``Q``: ``None`` where
    not given; their sizes are the task's: :func:`~forcelab.sim.simulate.check_reference`
    checked them at ``t = 0``), or a reason string."""
    if type(reference) is not TrajectoryReference or reference.position is None:
        return "a reference other than a TrajectoryReference with a position"
    if times.size > TABLE_TICKS:
        return f"a run of more than {TABLE_TICKS} ticks (its reference is not tabulated)"
    table = reference.table(times)
    return table.x, table.xd, table.f, table.q


#: The stages whose per-tick hooks the kernel's flags stand for, by hook
#: (:class:`FaultInjection` only with a command delay and no other fault: :func:`_delay`).
_COVERED = {"ticking": ("FaultInjection",), "observed": ("Divergence",),
            "measure": ("FaultInjection",), "logged": ("FaultInjection", "LimitLog",
                                                        "Divergence"),
            "stepping": ("FaultInjection",), "stepped": ("LimitLog",),
            "close": ("FaultInjection",)}
#: The faults the kernel has: the command delay alone.
_DELAY_ONLY = ("dropout_burst", "nan_rate", "stuck_sensor", "jitter", "torque_limit",
               "force_saturation", "contact_loss")


#: What :class:`Ticks` also takes: the safety guard's check of the true state after each
#: row (called in Python, as the loop calls it).
_CALLED = {"logged": ("SafetyGuard",)}


def _stages_reason(hook_lists: dict, called: dict | None = None):
    """Why the stages' per-tick hooks are neither the kernel's flags nor (``called``) hooks
    the route calls itself (a phrase), else ``None``."""
    called = called or {}
    for name, fns in hook_lists.items():
        allowed = _COVERED.get(name, ()) + called.get(name, ())
        for fn in fns:
            owner = type(getattr(fn, "__self__", fn)).__name__
            if owner not in allowed:
                return f"the stage {owner}'s {name} hook"
    return None


def _guards(hook_lists: dict) -> list:
    """The safety guard's ``logged`` hooks among the run's (what :class:`Ticks` calls)."""
    return [fn for fn in hook_lists.get("logged", ())
            if type(fn.__self__).__name__ in _CALLED["logged"]]


def _delay(hook_lists: dict):
    """The command delay [ticks] of the run's :class:`FaultInjection` (0: none), or a reason
    where it injects another fault."""
    stages = {type(fn.__self__).__name__: fn.__self__ for fns in hook_lists.values()
              for fn in fns}
    stage = stages.get("FaultInjection")
    if stage is None:
        return 0
    faults = stage.faults
    other = [name for name in _DELAY_ONLY if getattr(faults, name)]
    return f"the fault {other[0]}" if other else int(faults.delay_ticks)


def _sensors(sensors, sizes):
    """``(noise, bias, col, differentiate, draws)`` of the sensors for :func:`_measure`:
    per channel (:data:`~forcelab.sensors.CHANNELS` order) its σ, its bias and the first
    column of its draws in a tick's row (``-1``: no draw), and the draws a tick makes; or a
    reason string (dropout, a driver stage, a wrist sensor, another ``Sensors``)."""
    from forcelab.sensors import Channel, Sensors
    chans = (sensors.encoder, sensors.velocity, sensors.joint_torque, sensors.force,
             sensors.aux)
    if type(sensors) is not Sensors or sensors.stage is not None:
        return "sensors with a driver stage or of their own type"
    if any(type(c) is not Channel or c.dropout for c in chans):
        return "a sensor with dropout or of its own law (a wrist sensor)"
    noise = np.array([float(c.noise_std) for c in chans])
    bias = np.array([float(c.bias) for c in chans])
    col, at = np.full(5, -1, dtype=np.int64), 0
    for i, (c, size) in enumerate(zip(chans, sizes)):
        if c.noise_std and size:
            col[i], at = at, at + size
    return noise, bias, col, bool(sensors.differentiate), at


class Resume(NamedTuple):
    """Where :func:`forcelab.simulate`'s Python loop takes a run over: at tick ``k`` (``n``:
    the run is done), the plant holding ``u`` (the last command applied), and ``given``,
    the command tick ``k``'s law already gave (``None``: the loop computes it)."""

    k: int
    u: np.ndarray
    given: np.ndarray | None = None


def _chain_args(chain) -> tuple:
    """The compiled chain's arrays in the kernels' order: arm, environment, drive, wall
    offset, disturbance, human rows (a placeholder), scratch."""
    return (chain.chain, chain.env, chain.drive, chain._offset(), chain.disturbance,
            chain._no_rows, chain.scratch)


class Plan:
    """One run packed for :func:`_loop`: built by :func:`plan`, run by :meth:`run`."""

    loop = "compiled"
    reason = None

    def __init__(self, run, law_args, S, tables, substeps, speed2, sensing, delay):
        plant = run.plant
        self.run_, self.n = run, run.n
        self.plant_args = _chain_args(plant.compiled)
        self.law = law_args
        self.S = S
        self.X, self.XD, self.F, self.Q = tables
        self.nf = 0 if self.F is None else self.F.shape[1]
        self.FR = self.F if self.F is not None else np.zeros((run.n, 1))
        self.h, self.substeps = run.dt / substeps, substeps
        *self.sensing, self.draws = sensing
        self.delay = delay
        self.applied = run.logs["tau_applied"] if delay else np.zeros((1, plant.nq))
        lo, hi, vmax, eff, watch = _limits(plant)
        self.checks = (lo, hi, vmax, eff, watch, 2.0 * run.dt, speed2)

    def run(self, rng, progress=None) -> Resume:
        """Run the whole log in blocks of 1 % (``progress`` called after each as the
        Python loop calls it; the sensors' noise drawn from ``rng`` a block at a time, in
        the order the channels draw it tick by tick): ``Resume(n, u)``, or ``Resume(0, 0)``
        where a check flagged the run (nothing changed, ``rng`` put back: the Python loop
        runs it from the start)."""
        run, n = self.run_, self.n
        plant, logs = run.plant, run.logs
        y, clock, u = plant.y.copy(), np.array([plant.t]), np.zeros(plant.nq)
        prev = np.full(1 + plant.nq, np.nan)          # no sample yet
        L = self.law
        integ = L.integ.copy()                        # the controller's own: only at the end
        state = rng.bit_generator.state
        every = max(1, n // 100)
        diag = run.diag if L.pi else np.zeros((1, 1))
        cols = (logs["q"], logs["v"], logs["tau"], logs["x"], logs["f_contact"],
                logs["tau_joint"], self.applied, logs["f_est"], diag)
        for k0 in range(0, n, every):
            k1 = min(n, k0 + every)
            Z = rng.standard_normal((k1 - k0, self.draws))
            flagged = _loop(k0, k1, n, self.h, self.substeps, y, clock, u, *self.plant_args,
                            L.P, L.K, L.D, L.tracking, L.pi, L.Kf, L.Ki, integ, L.lim, run.dt,
                            self.nf, self.S, self.X, self.XD, self.FR, Z, *self.sensing, prev,
                            self.delay, *self.checks, *cols)
            if flagged >= 0:
                rng.bit_generator.state = state
                self.reason = _handed_reason(flagged, "the Python loop ran it again from "
                                                      "the start")
                return Resume(0, np.zeros(plant.nq))
            if progress is not None:
                progress(k0, n)
        self._finish(y, clock[0])
        store(run.controller, L._replace(integ=integ), logs["f_est"][n - 1],
              diag[n - 1] if L.pi else None)
        return Resume(n, u)

    def _finish(self, y, t) -> None:
        """The log's reference columns and the plant's state, as the Python loop leaves
        them."""
        run, n = self.run_, self.n
        logs = run.logs
        logs["t"][:] = np.arange(n) * run.dt
        logs["x_des"][:] = self.X
        logs["f_des"][:] = np.nan
        if self.F is not None:
            logs["f_des"][:, : self.nf] = self.F
        logs["q_des"][:] = np.nan if self.Q is None else self.Q
        if not self.law.pi:                          # the impedance law measures no force
            logs["f_est"][:] = np.nan
        plant = run.plant
        plant.y, plant.t, plant._quiet_y = y, t, None
        plant.monitor.quiet()


class Ticks:
    """A run whose law stays Python's on a compiled plant: each tick one kernel call
    (:func:`_tick`: the step over the last period, the sample, the default stages' checks,
    the plant's rows of the log), then the sensors and the controller's ``step`` as the
    Python loop calls them, the reference from its table where it is a
    :class:`~forcelab.references.TrajectoryReference`. A flagged tick (or a command that
    is not finite or past an effort limit) is handed to the Python loop there, with the
    plant's state, so the stages act on it as they would have. ``loop``: ``meta["loop"]``'s
    name of this route; ``reason``: why the law is not in the kernel."""

    loop = "compiled plant"

    def __init__(self, run, substeps, speed2, reason: str, guards=()):
        plant = run.plant
        self.run_, self.reason, self.guards = run, reason, list(guards)
        self.plant_args = _chain_args(plant.compiled)
        self.h, self.substeps = run.dt / substeps, substeps
        lo, hi, vmax, eff, watch = _limits(plant)
        self.eff = None if not plant._effort else eff
        self.checks = (lo, hi, vmax, watch, 2.0 * run.dt, speed2)

    def _handed(self, k, u, given=None) -> Resume:
        if k == 0:                     # the whole run is the Python loop's: say why
            self.reason = _handed_reason(0, "the Python loop ran it")
        return Resume(k, u, given)

    def run(self, rng, progress=None) -> Resume:
        """Run the ticks until done or handed over; the plant is left where the Python loop
        would have it at that point."""
        run = self.run_
        plant, controller, sensors, logs, n, dt = (run.plant, run.controller, run.sensors,
                                                   run.logs, run.n, run.dt)
        nq = plant.nq
        y, clock, u = plant.y.copy(), np.array([plant.t]), np.zeros(nq)
        refs = TickReference(run.reference, n, dt, run.ref0)
        guards = self.guards                   # a guard's stop keeps the rows up to it:
        per_tick = refs.table is None or bool(guards)   # else the reference at the end
        cols = (logs["q"], logs["v"], logs["x"], logs["f_contact"], logs["tau_joint"])
        log_q, log_v, log_x, log_f, log_tj = cols
        log_t, log_tau, log_fe, diag = logs["t"], logs["tau"], logs["f_est"], run.diag
        log_diag = diag.shape[1] > 0
        log_xd, log_fd, log_qd = logs["x_des"], logs["f_des"], logs["q_des"]
        log_aux = logs.get("aux")
        nan_x, nan_f = np.full(log_x.shape[1], np.nan), np.full(log_f.shape[1], np.nan)
        nan_q = np.full(nq, np.nan)
        xd = np.empty(log_x.shape[1])
        RE = np.zeros((log_x.shape[1], 3))
        log_quat = logs.get("quat")            # a spatial arm's orientation, as observe's
        quats = np.zeros((0, 4)) if log_quat is None else log_quat
        aux = plant.transmission.aux if not plant._no_aux else None
        friction, empty = plant.friction, np.zeros(0)
        every = max(1, n // 100)
        k = 0
        try:
            for k in range(n):
                t = k * dt
                flag = _tick(k, self.h, self.substeps, y, clock, u, *self.plant_args,
                             *self.checks, *cols, xd, RE, quats)
                if flag:
                    if flag > 1:
                        raise plant.compiled._singular()
                    return self._handed(k, u)
                q, v = log_q[k], log_v[k]
                if friction is not None:
                    log_tj[k] -= friction(v)
                quat = empty if log_quat is None else log_quat[k]   # the kernel's
                truth = Truth(clock[0], q, v, log_x[k], xd, log_f[k], log_tj[k],
                              empty if aux is None else aux(q, v, y[2 * nq:]), quat)
                ref = refs(k, t)
                try:
                    c = np.asarray(controller.step(t, sensors.measure(truth, rng), ref),
                                   dtype=float)
                except SafeStop as exc:
                    _log_references(refs, logs, k)
                    exc.result, exc.t = run.partial(k), t
                    raise
                if not all_finite(c) or (self.eff is not None and np.any(np.abs(c) > self.eff)):
                    return self._handed(k, u, c)
                log_t[k] = t
                if per_tick:
                    log_xd[k] = nan_x if ref.x is None else ref.x
                    log_fd[k] = nan_f if ref.f is None else ref.f
                    log_qd[k] = nan_q if ref.q is None else ref.q
                if log_aux is not None:
                    log_aux[k] = truth.aux
                log_tau[k] = c
                f_est = controller.f_est
                log_fe[k] = nan_f if f_est is None else f_est
                if log_diag:
                    diag[k] = controller.diag
                for hook in guards:            # may stop the run, the row kept
                    hook(k, t, truth, c)
                u = c
                if progress is not None and k % every == 0:
                    progress(k, n)
            k = n
            return Resume(n, u)
        finally:               # the rows before k are the compiled route's (the loop's after)
            _log_references(refs, logs, k)
            plant.y, plant.t, plant._quiet_y = y, clock[0], None
            if k > 0:          # ticks 1 … k − 1 were quiet; tick 0's record is observe's own
                plant.monitor.quiet()


def _handed_reason(k: int, then: str) -> str:
    """``meta["loop_reason"]`` of a run a check handed to the Python loop."""
    return (f"a check flagged tick {k} (a divergence, a joint near its limit, an effort "
            f"past it): {then}")


def _log_references(refs, logs, k: int) -> None:
    """``x_des``, ``f_des``, ``q_des`` of ticks ``0 … k − 1`` from ``refs``' table (NaN
    where not given), as the Python loop writes them tick by tick; nothing without one."""
    table = refs.table
    if table is None:
        return
    for name, a in (("x_des", table.x), ("f_des", table.f), ("q_des", table.q)):
        logs[name][:k] = np.nan if a is None else a[:k]


def _first_measurement(run, rng):
    """What the sensors will deliver at the first tick, drawn from a copy of ``rng`` by a
    copy of the sensors (neither of the run's changes)."""
    peek = np.random.Generator(type(rng.bit_generator)())
    peek.bit_generator.state = rng.bit_generator.state
    return copy.deepcopy(run.sensors).measure(run.truth, peek)


def plan(run, hook_lists: dict, substeps: int, rng):
    """A :class:`Plan` of ``run`` (a :class:`~forcelab.sim.stages.Run` whose stages have
    started; ``hook_lists``: hook name → the stages' bound hooks; ``rng``: the run's
    generator, read, not drawn from) where its law has a compiled form, else a
    :class:`Ticks` where its plant and stages are covered, else a string saying why
    neither. Reasons are checked before the controller's first-tick work (its gain check
    at the first measurement) is done, so a refused plan changes nothing."""
    plant, controller, truth = run.plant, run.controller, run.truth
    reason = _plant_reason(plant, False) or _stages_reason(hook_lists, _CALLED)
    if reason:
        return reason
    div = [fn.__self__ for fn in hook_lists.get("logged", ())
           if type(fn.__self__).__name__ == "Divergence"]
    speed2 = div[0].max_speed ** 2 if div else np.inf
    times = np.arange(run.n) * run.dt
    full = _full_reason(run, hook_lists, times)
    if isinstance(full, str):
        delay = _delay(hook_lists)
        if isinstance(delay, str):                # a fault neither route has
            return delay
        if delay:
            return f"{full}, with a command delay (only the whole-run kernel has it)"
        return Ticks(run, substeps, speed2, full, _guards(hook_lists))
    delay, sensing, tables = full
    law_args = compiled_law(controller, _first_measurement(run, rng), run.ref0)
    S = scratch(controller.robot.nq, controller.robot.task_dim)
    return Plan(run, law_args, S, tables, substeps, speed2, sensing, delay)


def _full_reason(run, hook_lists, times):
    """``(delay, sensing, tables)`` for a :class:`Plan`, or why the law's kernel does not
    take this run (before the law itself is asked)."""
    plant, controller, truth = run.plant, run.controller, run.truth
    reason = _plant_reason(plant, True) or _stages_reason(hook_lists)
    if reason:
        return reason
    delay = _delay(hook_lists)
    sensing = _sensors(run.sensors, (truth.q.size, truth.v.size, truth.tau_joint.size,
                                     truth.f_contact.size, truth.aux.size))
    for found in (delay, sensing):
        if isinstance(found, str):
            return found
    if "step" in vars(controller):
        return "the controller's step replaced on the instance"
    tables = _reference_table(run.reference, times)
    if isinstance(tables, str):
        return tables
    reason = law_reason(controller)
    if reason is None and hasattr(controller, "_integral") and (
            tables[2] is None or tables[2].shape[1] != truth.x.size):
        reason = "a force loop without a desired force on every task axis"
    return reason or (delay, sensing, tables)


__all__ = ["Plan", "Resume", "Ticks", "plan"]
