"""The stages of :func:`forcelab.simulate`'s loop: what watches a run besides the log.

:func:`~forcelab.simulate` keeps the zero-order-hold schedule (observe, measure, command,
log, step) and the log; everything else that acts on a run is a :class:`Stage`, an object
with a few hook methods the loop calls at fixed points of each tick:

=======================  ================================================================
``start(run)``           once, before the first tick (the :class:`Run` gives the plant, the
                         controller, the log, the meta); may raise ``ValueError``
``ticking(k, t)``        tick ``k ≥ 1`` begins, before the plant is observed (tick 0's state
                         was read before the stages started)
``observed(k, t, y)``    tick ``k`` at ``t``: the plant's true signals ``y`` (a ``Truth``)
                         were read, before the sensors see them
``measure(k, t, y,       the measurement the controller gets, in place of
rng)``                   ``run.sensors.measure(y, rng)``; at most one stage measures; a
                         ``SafeStop`` it raises gets the partial result from the loop
``command(k, t, u)``     the controller's command; returns the command to log and apply
``logged(k, t, y, u)``   the tick's row is in the log; raise here to stop the run (build
                         the partial result with ``run.partial(rows)``)
``stepping(k, t, u,      before the plant steps over the period: returns what it is stepped
dt)``                    with, ``(u, dt)``; that ``u`` is also what the next tick's
                         ``observe`` holds (not after the last row)
``stepped(k, t)``        the plant was stepped over ``[t, t + dt]`` (not after the last row)
``close()``              once, however the run ended (the loop's ``finally``): put back what
                         ``start`` changed
``finish(result)``       once, on the finished :class:`~forcelab.sim.result.SimResult`
=======================  ================================================================

A hook a stage does not override costs nothing: the loop calls only the overridden ones
(and a stage may set one to ``None`` in ``start`` when it finds nothing to do, as
:class:`SafetyGuard` does without limits). :func:`default_stages` builds the stages of
today's :func:`~forcelab.simulate` arguments, in their order: :class:`LimitLog`,
:class:`ContactChecks`, :class:`SafetyGuard`, :class:`Divergence`.
:class:`FaultInjection` (:mod:`forcelab.faults`) is the stage ``simulate(..., faults=)``
puts first: it moves the wall (``ticking``), measures through the faulty sensors and driver
(``measure``), logs and applies the delayed, saturated command and the jittered period
(``logged``, ``stepping``), and puts the wall back (``close``).

A user stage, e.g. one that logs a signal and stops a run once the arm touches::

    class StopOnTouch(Stage):
        def start(self, run):
            self.gap = run.column("gap", 1)           # a (T, 1) log column, zeros
            self.run = run
        def logged(self, k, t, truth, u):
            self.gap[k] = 0.3 - truth.x[0]
            if truth.f_contact[0] > 1.0:
                raise SafeStop(f"touched at t = {t:.3f} s", self.run.partial(k + 1), t)

    simulate(plant, ctl, ref, 1.0, stages=[*default_stages(), StopOnTouch()])
"""

from __future__ import annotations

import dataclasses
import time
import warnings

import numpy as np

from forcelab.faults import Faults, SafeStop
from forcelab.safety import Safety, environment_reach
from forcelab.sensors import CHANNELS
from forcelab.sim.checks import force_direction, no_contact, record, warn
from forcelab.sim.result import SimResult
from forcelab.validation import all_finite

#: The per-tick hooks, in the order the loop calls them within a tick.
HOOKS = ("ticking", "observed", "measure", "command", "logged", "stepping", "stepped")


class LimitWarning(UserWarning):
    """The run violated a joint's declared position, velocity or effort limit
    (``result.meta["limit_violations"]`` lists each)."""


class SimulationDiverged(RuntimeError):
    """The plant state became non-finite or too fast. ``.result`` holds the partial log."""

    def __init__(self, message: str, result: SimResult, t: float):
        super().__init__(message)
        self.result = result
        self.t = t


class Run:
    """One run as its stages see it: ``plant``, ``controller``, ``reference``, ``sensors``,
    ``duration`` and ``dt`` [s], ``n`` (rows of the log), ``seed``, ``environment`` (the
    plant's, or ``None``), ``truth`` and ``ref0`` (the true signals and the reference at
    t = 0), ``logs`` (name → (n, …)
    array), ``meta`` (the result's meta, being built), ``warnings`` (messages a stage's
    ``start`` found; the loop records them in ``meta["warnings"]``) and ``annotate`` (callables
    ``meta -> None`` applied to every result, partial ones included)."""

    def __init__(self, plant, controller, reference, sensors, duration, dt, n, seed, truth,
                 ref0, logs, meta):
        self.plant, self.controller, self.reference = plant, controller, reference
        self.sensors, self.duration, self.dt, self.n, self.seed = sensors, duration, dt, n, seed
        self.environment = getattr(plant, "environment", None)  # a bare plant may have none
        self.truth, self.ref0, self.logs, self.meta = truth, ref0, logs, meta
        self.warnings: list = []
        self.annotate: list = []
        self.diag = np.empty((n, 0))
        self.diag_names: tuple = ()
        self.t_wall = time.perf_counter()

    def column(self, name: str, width: int | None) -> np.ndarray:
        """A new log column ``name`` of zeros, (n, ``width``), or (n,) for ``width=None``
        (``ValueError`` if taken)."""
        if name in self.logs:
            raise ValueError(f"log column {name!r} already exists")
        col = self.logs[name] = np.zeros(self.n if width is None else (self.n, int(width)))
        return col

    def partial(self, rows: int) -> SimResult:
        """The result of the first ``rows`` rows of the log (a stop's partial result)."""
        signals = {k: v[:rows].copy() for k, v in self.logs.items()}
        for j, name in enumerate(self.diag_names):
            signals[f"diag/{name}"] = self.diag[:rows, j].copy()
        meta = dict(self.meta, wall_time_s=time.perf_counter() - self.t_wall,
                    diag_names=list(self.diag_names))
        for note in self.annotate:
            note(meta)
        return SimResult(signals, meta)


class Stage:
    """A part of the loop a run can have or leave out; every hook is a no-op here (see the
    module's table for when each is called)."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"

    def start(self, run: Run) -> None:
        pass

    def ticking(self, k: int, t: float) -> None:
        pass

    def observed(self, k: int, t: float, truth) -> None:
        pass

    def measure(self, k: int, t: float, truth, rng):
        return None

    def command(self, k: int, t: float, u: np.ndarray) -> np.ndarray:
        return u

    def logged(self, k: int, t: float, truth, u: np.ndarray) -> None:
        pass

    def stepping(self, k: int, t: float, u: np.ndarray, dt: float) -> tuple:
        return u, dt

    def stepped(self, k: int, t: float) -> None:
        pass

    def close(self) -> None:
        pass

    def finish(self, result: SimResult) -> None:
        pass


def hooks(stages, name: str) -> list:
    """The bound ``name`` hooks of the ``stages`` that override it (and did not set it to
    ``None``), in order: what the loop calls."""
    base = getattr(Stage, name)
    out = []
    for s in stages:
        fn = getattr(s, name, None)
        if fn is not None and getattr(fn, "__func__", None) is not base:
            out.append(fn)
    return out


# ------------------------------------------------------------------ divergence
def square_norm(a: np.ndarray) -> float:
    """``aᵀa`` of a short vector, on its floats (cheaper than a numpy call at this size)."""
    s = 0.0
    for x in a.ravel().tolist():
        s += x * x
    return s


class Divergence(Stage):
    """Stops a run whose plant state is not finite (at the sample, before any sensor sees
    it; the partial result ends before that tick), whose command is not finite (never
    logged nor applied) or whose joint speed exceeds ``max_speed`` [rad/s] (the tick's row
    kept): :class:`SimulationDiverged`."""

    def __init__(self, max_speed: float = 200.0):
        self.max_speed = float(max_speed)
        self._speed2 = self.max_speed * self.max_speed

    def __repr__(self) -> str:
        return f"Divergence(max_speed={self.max_speed})"

    def start(self, run: Run) -> None:
        self.run, self.plant = run, run.plant

    def observed(self, k: int, t: float, truth) -> None:
        if not all_finite(self.plant.y):
            raise SimulationDiverged(f"simulation diverged at t = {t:.4f} s: the plant "
                                     "state is not finite", self.run.partial(k), t)

    def logged(self, k: int, t: float, truth, u: np.ndarray) -> None:
        v = truth.v
        if not all_finite(u) or square_norm(v) > self._speed2:
            problem = self.problem(u)
            if problem:          # a non-finite command never enters the log or the plant
                rows = k + 1 if np.all(np.isfinite(u)) else k
                raise SimulationDiverged(f"simulation diverged at t = {t:.4f} s: {problem}",
                                         self.run.partial(rows), t)

    def problem(self, u: np.ndarray) -> str:
        """What diverged (the command, else the plant's fastest joint), or ``""``."""
        if not np.all(np.isfinite(u)):
            return f"the controller's command is not finite (tau = {u.tolist()})"
        speed = np.max(np.abs(self.plant.v))
        if speed > self.max_speed:
            return f"joint speed {speed:.1f} rad/s exceeds the bound {self.max_speed} rad/s"
        return ""


# ------------------------------------------------------------------ limits
def summarize_violations(violations: list[dict], most: int = 4) -> str:
    """One line naming the violations of ``meta["limit_violations"]`` (at most ``most``)."""
    parts = []
    for r in violations[:most]:
        unit = r["unit"]
        parts.append(f"{r['kind']} of joint {r['joint']} ({r['name']}) past its limit "
                     f"{r['limit']:.4g} {unit} by up to {r['worst']:.3g} {unit} for "
                     f"{r['ticks']} ticks (t = {r['first_t']:.3f}..{r['last_t']:.3f} s)"
                     + (", command clipped" if r.get("saturated") else ""))
    more = len(violations) - most
    return "; ".join(parts) + (f"; and {more} more" if more > 0 else "")


class LimitLog(Stage):
    """Logs what the plant's :class:`~forcelab.plants.limits.LimitMonitor` (its
    ``monitor``) found: from the first tick with a violation ``limit/position``,
    ``limit/velocity`` (each tick's state) or ``limit/effort`` (the tick's command), the
    signed excess (n, nq); every result's ``meta["limit_violations"]``; at the end one
    :class:`LimitWarning`. A plant without a monitor: nothing (every hook dropped)."""

    def start(self, run: Run) -> None:
        self.monitor = monitor = getattr(run.plant, "monitor", None)
        if monitor is None:
            self.logged = self.stepped = self.finish = None
            return
        self.logs, self.n = run.logs, run.n
        run.annotate.append(self._report)

    def _report(self, meta: dict) -> None:
        meta["limit_violations"] = self.monitor.report()

    def logged(self, k: int, t: float, truth, u: np.ndarray) -> None:
        if self.monitor.excess is not None:
            pos, vel = self.monitor.excess
            self._excess("limit/position", k, pos)
            self._excess("limit/velocity", k, vel)

    def stepped(self, k: int, t: float) -> None:
        if self.monitor.command_excess is not None:
            self._excess("limit/effort", k, self.monitor.command_excess)

    def _excess(self, name, k, row) -> None:
        """Write ``row`` at tick ``k`` of ``logs[name]``, made (zeros) on first use."""
        col = self.logs.get(name)
        if col is None:
            if not row.any():
                return
            col = self.logs[name] = np.zeros((self.n, row.shape[0]))
        col[k] = row

    def finish(self, result: SimResult) -> None:
        violations = result.meta.get("limit_violations")
        if violations:
            warnings.warn(f"{len(violations)} joint limit violation(s): "
                          f"{summarize_violations(violations)}", LimitWarning, stacklevel=3)


# ------------------------------------------------------------------ contact checks
class ContactChecks(Stage):
    """The mis-described-environment warnings of :mod:`forcelab.sim.checks`: before the run
    a desired force the wall cannot take (:func:`~forcelab.sim.checks.force_direction`),
    after it a wall never reached (:func:`~forcelab.sim.checks.no_contact`), each a
    ``ContactWarning`` kept in ``meta["warnings"]``. Nothing per tick."""

    def start(self, run: Run) -> None:
        self.environment = run.environment
        run.warnings.append(warn(force_direction(run.environment, run.ref0),
                                 stacklevel=4))

    def finish(self, result: SimResult) -> None:
        record(result, [warn(no_contact(result, self.environment), stacklevel=4)])


# ------------------------------------------------------------------ safety
class SafetyGuard(Stage):
    """The safety layer (:mod:`forcelab.safety`, ``docs/safety.md``) as a stage: at the
    start it bounds the controller's force integrals, checks the reference's and the
    environment's reach (``ContactWarning``) and sets ``meta["safety"]``; per tick it cuts
    the command's rate (``command``) and checks the true state after the row is logged
    (``logged``: :class:`~forcelab.faults.SafeStop` with its ``cause``, the offending row
    kept). ``safety``: a :class:`~forcelab.safety.Safety` or a scenario's section, ``None``
    for the defaults, ``False`` for off (the integrals unbounded, nothing checked)."""

    def __init__(self, safety=None):
        if safety not in (None, False) and not isinstance(safety, Safety):
            safety = Safety.from_config(safety)            # a scenario's safety section
        self.safety = safety
        self.guard = None

    def __repr__(self) -> str:
        return f"SafetyGuard({self.safety!r})"

    def start(self, run: Run) -> None:
        self.run = run
        if self.safety is False:     # the integrals stay as simulate starts them: unbounded
            self.guard = None
        else:
            self.guard = (self.safety or Safety()).start(run.plant, run.controller,
                                                         run.reference, run.duration, run.dt)
            run.warnings.append(warn(environment_reach(getattr(run.plant, "robot", None),
                                                       run.environment), stacklevel=4))
        guard = self.guard
        if guard is not None:
            run.meta["safety"] = guard.meta
        if guard is None or not guard.active:        # it only bounded the integrals
            self.logged = None
        if guard is None or guard.rate_step is None:
            self.command = self.finish = None

    def command(self, k: int, t: float, u: np.ndarray) -> np.ndarray:
        return self.guard.limit(u)

    def logged(self, k: int, t: float, truth, u: np.ndarray) -> None:
        try:
            self.guard.check(t, truth)
        except SafeStop as exc:     # the offending tick's row is kept
            exc.result, exc.t = self.run.partial(k + 1), t
            raise

    def finish(self, result: SimResult) -> None:
        result.meta["safety"]["rate_limited_ticks"] = self.guard.rate_limited

# ------------------------------------------------------------------ measurements
class MeasurementLog(Stage):
    """Logs what the controller was given: ``meas/q``, ``meas/v``, ``meas/tau_joint`` and
    ``meas/f`` (the sensors' samples, noise, bias and dropout included), for what reads a
    run as a real cell's recorder would (identification: never the true signals). It
    measures through the run's sensors, as the loop does without it, with the same random
    draws, so the run is bitwise the one without it; it cannot be combined with another
    measuring stage (``FaultInjection`` with faults on)."""

    def start(self, run: Run) -> None:
        self.sensors = run.sensors
        t = run.truth
        self.cols = [run.column(f"meas/{name}", size) for name, size in
                     (("q", t.q.size), ("v", t.v.size), ("tau_joint", t.tau_joint.size),
                      ("f", t.f_contact.size))]

    def measure(self, k: int, t: float, truth, rng):
        meas = self.sensors.measure(truth, rng)
        for col, value in zip(self.cols, (meas.q, meas.v, meas.tau_joint, meas.f)):
            col[k] = value
        return meas


# ------------------------------------------------------------------ fault injection
class FaultInjection(Stage):
    """The faults of a real cell (:class:`~forcelab.faults.Faults`, :mod:`forcelab.faults`,
    ``docs/architecture.md``) as a stage: the per-run :class:`~forcelab.faults.Injection`
    retracts and returns the wall (``ticking``; a loss that starts at tick 0 retracts in
    ``start`` and reads tick 0's true signals again), measures through the faulty samples
    and the :class:`~forcelab.sensors.SensorDriver` (``measure``; ``SafeStop`` past the
    controller's ``max_stale``), and applies the delayed, saturated command over the
    jittered period (``logged``, ``stepping``); ``close`` puts the wall back however the run
    ended. The log adds ``tau_applied`` (what the plant received), ``stale/<channel>`` (1
    where the driver held the sample) and, under ``jitter``, ``t_control`` (the controller's
    clock; ``t`` becomes the true time); ``meta["faults"]`` the fields. Faults all off: no
    hook, nothing logged (the run is bitwise the fault-free one). ``faults``: a
    :class:`~forcelab.faults.Faults` or a scenario's ``faults`` section. Put it first (as
    :func:`forcelab.simulate` does): its ``logged`` hook completes the row before a later
    stage may stop the run."""

    def __init__(self, faults):
        self.faults = faults if isinstance(faults, Faults) else Faults.from_config(faults)

    def __repr__(self) -> str:
        return f"FaultInjection({self.faults!r})"

    def start(self, run: Run) -> None:
        f = self.faults
        if not f.active:
            self.ticking = self.measure = self.logged = self.stepping = self.close = None
            return
        plant, n = run.plant, run.n
        inj = self.inj = f.start(plant, run.sensors, run.controller, run.dt, n, run.seed)
        if inj.loss and inj.loss.start == 0:       # the wall is away from the first sample
            inj.tick(0)
            run.truth = plant.observe(np.zeros(plant.nq))
        run.meta["faults"] = dataclasses.asdict(f)
        truth = run.truth
        self.applied_log = run.column("tau_applied", plant.nq)
        sizes = (truth.q.size, truth.v.size, truth.tau_joint.size, truth.f_contact.size,
                 truth.aux.size)
        self.stale = {c: run.column(f"stale/{c}", None) for c, size in zip(CHANNELS, sizes)
                      if size}
        self.log_t = run.logs["t"]
        self.t_control = run.column("t_control", None) if f.jitter else None

    def ticking(self, k: int, t: float) -> None:
        self.inj.tick(k)

    def measure(self, k: int, t: float, truth, rng):
        meas = self.inj.measure(truth, rng, k)
        for c in meas.stale:
            self.stale[c][k] = 1.0
        return meas

    def logged(self, k: int, t: float, truth, u: np.ndarray) -> None:
        if self.t_control is not None:           # the log's t is the true time
            self.log_t[k], self.t_control[k] = self.inj.t_true, t
        self.applied = self.applied_log[k] = self.inj.command(u, k)   # what reaches the plant

    def stepping(self, k: int, t: float, u: np.ndarray, dt: float) -> tuple:
        return self.applied, self.inj.period(k)

    def close(self) -> None:
        self.inj.close()


def with_faults(stages: list, faults) -> list:
    """``stages`` with :class:`FaultInjection` of ``faults`` first, where any fault is on
    (``faults``: ``None``, a :class:`~forcelab.faults.Faults` or a scenario's section);
    ``ValueError`` if ``stages`` already holds one (the faults would be injected twice)."""
    if faults is None:
        return stages
    stage = FaultInjection(faults)
    if not stage.faults.active:
        return stages
    if any(isinstance(s, FaultInjection) for s in stages):
        raise ValueError("simulate: faults= given and stages= already holds a FaultInjection; "
                         "give the faults once")
    return [stage, *stages]


def default_stages(max_speed: float = 200.0, safety=None) -> list[Stage]:
    """The stages :func:`forcelab.simulate` runs when given none, from its ``max_speed``
    and ``safety`` arguments (same meaning): limits, contact checks, safety, divergence."""
    return [LimitLog(), ContactChecks(), SafetyGuard(safety), Divergence(max_speed)]
