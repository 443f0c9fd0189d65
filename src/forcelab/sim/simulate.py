"""The closed-loop, sample-and-hold simulator."""

from __future__ import annotations

import functools
import time
import warnings

import numpy as np

from forcelab.faults import SafeStop
from forcelab.references.trajectory import TickReference
from forcelab.sensors import Sensors
from forcelab.sim.checks import contact_substeps, record
from forcelab.sim.result import SimResult
from forcelab.sim.stages import HOOKS, Run, Stage, default_stages, hooks, with_faults
from forcelab.sim.stages import (LimitWarning, SimulationDiverged,  # noqa: F401 (re-exported)
                                 summarize_violations)
from forcelab.stability.check import StabilityWarning, UnstableGains, check_mode, pre_run
from forcelab.validation import positive

#: The longest run :func:`simulate` accepts (its log holds about 30 floats a tick).
MAX_TICKS = 1e8

_DERIVATIVES = {"x": ("xd", "xdd"), "f": ("fd", "fdd"), "q": ("qd", "qdd")}


def check_reference(ref, sizes: dict) -> None:
    """``ValueError`` unless every signal of ``ref`` that is given is a finite vector of the
    task's size (``sizes``: ``{"x": task dim, "f": force dim, "q": joints}``), derivatives
    included, so a wrong reference fails before the first tick, by name."""
    for base, size in sizes.items():
        for name in (base, *_DERIVATIVES[base]):
            value = getattr(ref, name)
            if value is None:
                continue
            arr = np.asarray(value)
            if arr.shape != (size,):
                raise ValueError(f"the reference's {name} has shape {arr.shape}; this task "
                                 f"needs ({size},)")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"the reference's {name} is not finite at t = 0: "
                                 f"{arr.tolist()}")


def compiled_plan(run, stages, substeps, rng):
    """``(route, reason)``: the run's compiled route
    (:func:`~forcelab.sim.compiled_run.plan`'s ``Plan`` or ``Ticks``) and why it is not the
    whole run in one kernel (``None`` where it is), or ``(None, why neither)``."""
    from forcelab.sim.compiled_run import plan       # numba: imported with the first run
    found = plan(run, {h: hooks(stages, h) for h in (*HOOKS, "close")}, substeps, rng)
    return (None, found) if isinstance(found, str) else (found, found.reason)


def check_stages(stages, max_speed, safety) -> None:
    """``TypeError`` unless ``stages`` holds :class:`~forcelab.sim.stages.Stage` instances;
    ``ValueError`` when ``max_speed`` or ``safety`` is given with them (only the default
    stages use those: they would be ignored)."""
    if max_speed != 200.0 or safety is not None:
        raise ValueError("simulate: stages= replaces the default stages, so max_speed= and "
                         "safety= would be ignored; pass them to "
                         "default_stages(max_speed, safety) instead")
    for i, s in enumerate(stages):
        if not isinstance(s, Stage):
            raise TypeError(f"simulate: stages[{i}] = {s!r} is not a Stage instance "
                             "(forcelab.sim.stages.Stage)")


def interrupts_kept(fn):
    """``fn`` with a Ctrl-C that lands while a compiled kernel boxes its result (numba calls
    Python there) raised as the ``KeyboardInterrupt`` it is: CPython reports it as a
    ``SystemError`` ("returned a result with an exception set") whose cause is the
    interrupt, wherever the kernel was called (the loop, or a plant observed before it)."""
    @functools.wraps(fn)
    def kept(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except SystemError as exc:
            if isinstance(exc.__cause__ or exc.__context__, KeyboardInterrupt):
                raise KeyboardInterrupt from exc
            raise
    return kept


@interrupts_kept
def simulate(plant, controller, reference, duration: float, dt_control: float = 1e-3,
             substeps: int = 1, seed: int = 0, sensors: Sensors | None = None, q0=None, v0=None,
             max_speed: float = 200.0, progress=None, meta: dict | None = None,
             faults=None, safety=None, stages=None, stability="warn",
             contact=None, compiled: bool = True) -> SimResult:
    """Run ``controller`` on ``plant`` for ``duration`` seconds, sample-and-hold.

    At each control tick ``k`` (time ``t_k = k·dt_control``): the plant's true signals are
    logged, the sensors measure them, the controller computes the command, and the plant
    integrates ``substeps`` RK4 steps with that command held for ``dt_control``. The checks
    around that schedule (limits, contact, safety, divergence) are its ``stages``.

    Parameters
    ----------
    plant : ModelPlant (or any object with ``reset``, ``observe``, ``step``)
    controller : Controller
    reference : callable ``t -> Reference``
    duration, dt_control : float
        [s]. ``duration`` is rounded to a whole number of control periods.
    substeps : int
        RK4 steps per control period; 0: as many as the plant's contact needs. Either way
        the plant's ``check_step`` refuses a step that does not resolve its wall's contact
        (``StiffContactError``, :mod:`forcelab.plants.step_check`).
    seed : int
        Seeds the sensor noise; the same seed gives bitwise-identical results.
    sensors : Sensors, optional
        Default: ideal sensors.
    q0, v0 : array_like, optional
        Initial state; default: the plant's current state. Either way the plant's clock
        restarts at 0, with the log: time-dependent disturbances and environments see the
        run's own time.
    max_speed : float
        A joint speed above this [rad/s] counts as divergence.
    progress : callable ``(k, n) -> None``, optional
        Called every 1 % of the run (the CLI hooks a progress bar here).
    faults : forcelab.faults.Faults (or a scenario's ``faults`` section), optional
        Faults injected into the loop (see :mod:`forcelab.faults`): any on adds the stage
        :class:`~forcelab.sim.stages.FaultInjection` first, to the default stages or to
        ``stages`` (``ValueError`` if ``stages`` holds one already). ``None`` or all off:
        the run is bitwise what it is without them. On, the log adds ``tau_applied`` (what
        the plant received), ``stale/<channel>`` (1 where the driver held the sample) and,
        under ``jitter``, ``t_control`` (the controller's clock; ``t`` is the true time).
    safety : forcelab.safety.Safety (or a scenario's ``safety`` section), None or False
        The safety layer (:mod:`forcelab.safety`, ``docs/safety.md``). ``None``: the default
        limits derived from the plant's arm (``Safety()``: on an arm that declares velocity
        limits, a stop at them and a force cap; the reach check everywhere); ``False``: off.
        It reads the plant's true signals (the robot's own protective layer) and stops with
        :class:`SafeStop` naming its ``cause``; a guard that never trips changes nothing.
        Where it acts, ``meta["safety"]`` lists the limits used.
    stages : list of forcelab.sim.stages.Stage, optional
        What acts on the run besides the schedule and the log (:mod:`forcelab.sim.stages`,
        ``docs/architecture.md``): objects whose hooks ``start(run)``, ``ticking(k, t)``,
        ``observed(k, t, truth)``, ``measure(k, t, truth, rng) -> Measurement`` (one stage
        at most), ``command(k, t, u) -> u``, ``logged(k, t, truth, u)``, ``stepping(k, t,
        u, dt) -> (u, dt)``, ``stepped(k, t)``, ``close()`` (in a ``finally``) and
        ``finish(result)`` the loop calls (only those a stage overrides). ``None``:
        ``default_stages(max_speed, safety)`` (limit log, contact checks, safety guard,
        divergence: what ``max_speed`` and ``safety`` say, as before the stages). A list
        replaces them, so ``max_speed`` and ``safety`` are then unused; to add a stage::

            class LogGap(Stage):                    # logs the gap to a wall at x = 1.2 m
                def start(self, run):
                    self.gap = run.column("gap", 1)
                def logged(self, k, t, truth, u):
                    self.gap[k] = 1.2 - truth.x[0]

            simulate(plant, ctl, ref, 1.0, stages=[*default_stages(), LogGap()])

        A stage stops the run by raising (``SafeStop`` or ``SimulationDiverged`` with
        ``run.partial(rows)`` as its result).
    stability : "warn", "strict" or False
        The pre-run stability check (:mod:`forcelab.stability.check`, ``docs/stability.md``):
        before the first tick the controller is linearised at the start configuration
        (``controller.linear_core``, its nominal model) and its sampled loop closed against
        ``contact`` with this ``dt_control`` and the faults' command delay; a loop that is
        unstable or short of margin gives a :class:`~forcelab.stability.check.StabilityWarning`
        (``"warn"``, the default; kept in ``meta["warnings"]``) or raises
        :class:`~forcelab.stability.check.UnstableGains` before the first tick
        (``"strict"``); ``False``: no check. It reads, never changes: the run is bitwise the
        same either way. A controller without a linear core is skipped.
    contact : forcelab.stability.Contact, optional
        The environment the check is told about (stiffness and damping from the
        scenario's configuration, never the plant's object; normal along the reference's
        ``f`` at ``t = 0`` unless given); ``None``: the loop is checked in free space.
    compiled : bool
        Run the whole loop as compiled calls where every part of the run has a compiled
        form (:mod:`forcelab.sim.compiled_run`: the model plant's chain, a law with a fast
        form, a tabulated reference, sensors with bias and noise but no dropout, the default
        stages and a command delay, nothing else);
        a run whose kernel flags a stop, a limit or a divergence is run again by the Python
        loop, so the outcome is the Python loop's. A law without a fast form runs on the
        compiled plant (one kernel call a tick: the step, the sample, the checks, the
        plant's log rows; the sensors and the law in Python), a flagged tick handed to the
        Python loop there. The results agree to rounding; ``meta["loop"]`` says which loop
        ran (``"compiled"``, ``"compiled plant"`` or ``"python"``), ``meta["loop_reason"]``
        why not the whole run in one kernel (the first part it does not cover) and
        ``meta["python_from"]`` the tick the Python loop took over at, where it did. ``False``:
        the Python loop always.

    Limits and orientation: a plant that watches its arm's limits (its ``monitor``, a
    :class:`~forcelab.plants.limits.LimitMonitor`, as ``ModelPlant`` and
    ``MujocoPlant`` keep) gives ``meta["limit_violations"]``, a list of dicts (kind ``position`` / ``velocity`` /
    ``effort``, joint, name, first and last time, ticks, episodes, worst excess, unit, limit;
    empty when none), and a run with any issues one :class:`LimitWarning`; from the first
    tick with a violation the log adds ``limit/position``, ``limit/velocity`` (at each tick's
    state) or ``limit/effort`` (the tick's command) (T, nq): the signed excess beyond the
    limit, 0 inside. A spatial arm's ``Truth.quat`` is logged as ``quat`` (T, 4).

    Raises
    ------
    SimulationDiverged
        With the time, the offending signal, and the partial result attached. A non-finite
        plant state is caught at the sample, before the sensors and the controller see it; a
        non-finite command is neither applied nor logged (the partial result ends before it).
    SafeStop
        The controller, or the fault injection's stale-sample policy
        (``Controller.max_stale`` for the channels in ``Controller.channels``), or the
        safety layer (``.cause`` set) stopped the run; partial result attached.
    ValueError
        A fault that does not apply to this plant (``contact_loss`` on a rigid constraint);
        a reference out of the arm's reach; under ``stability="strict"``, a loop unstable or
        short of margin (:class:`~forcelab.stability.check.UnstableGains`).
    """
    stability = check_mode(stability)
    if not isinstance(compiled, bool):
        raise ValueError(f"simulate: compiled must be True or False, got {compiled!r}")
    if stages is not None:
        check_stages(stages, max_speed, safety)
    duration = positive(duration, "sim.duration [s]")
    dt = positive(dt_control, "sim.dt_control [s]")
    if int(substeps) != substeps or substeps < 0:
        raise ValueError(f"sim.substeps must be a whole number ≥ 0 (0: as many as the "
                         f"contact needs), got {substeps}")
    substeps = int(substeps)
    sensors = sensors or Sensors()
    rng = np.random.default_rng(seed)
    if q0 is not None:
        plant.reset(q0, v0)
    else:
        plant.restart_clock()
    substeps = contact_substeps(plant, dt, substeps, reference, duration)   # at the start pose
    sensors.reset()
    controller.reset(dt)
    if duration / dt > MAX_TICKS:
        raise ValueError(f"sim.duration / sim.dt_control = {duration / dt:.3g} control ticks; "
                         f"at most {MAX_TICKS:.0e} fit in memory")
    n = int(round(duration / dt)) + 1

    nq = plant.nq
    u = np.zeros(nq)
    truth = plant.observe(u)
    ref0 = reference(0.0)
    k_dim, f_dim = truth.x.shape[0], truth.f_contact.shape[0]
    check_reference(ref0, {"x": k_dim, "f": f_dim, "q": nq})
    gains_warning = None
    if stability:                 # before any stage starts: nothing has run yet
        delay = int(getattr(faults, "delay_ticks", 0) or 0) if faults is not None else 0
        finding = pre_run(controller, truth.q, dt, contact, ref0.f, delay)
        if finding.message is not None:
            if stability == "strict":
                raise UnstableGains(finding.message)
            gains_warning = finding.message
            warnings.warn(finding.message, StabilityWarning, stacklevel=2)
    logs = {
        "t": np.empty(n), "q": np.empty((n, nq)), "v": np.empty((n, nq)),
        "tau": np.empty((n, nq)), "x": np.empty((n, k_dim)), "x_des": np.empty((n, k_dim)),
        "f_contact": np.empty((n, f_dim)), "f_des": np.empty((n, f_dim)),
        "f_est": np.empty((n, f_dim)), "q_des": np.empty((n, nq)),
        "tau_joint": np.empty((n, nq)),
    }
    if truth.aux.size:
        logs["aux"] = np.empty((n, truth.aux.size))
    quat0 = getattr(truth, "quat", None)
    log_quat = None
    if quat0 is not None and quat0.size:
        log_quat = logs["quat"] = np.empty((n, quat0.size))
    meta = dict(meta or {})
    meta.update(seed=seed, dt_control=dt, substeps=substeps, controller=type(controller).__name__)
    run = Run(plant, controller, reference, sensors, duration, dt, n, seed, truth, ref0, logs,
              meta)
    stages = with_faults(default_stages(max_speed, safety) if stages is None else list(stages),
                         faults)
    bound = getattr(controller, "bound_force_integrals", None)
    if bound is not None:        # every run starts unbounded; a SafetyGuard may bound them
        bound(None)
    for stage in stages:
        stage.start(run)
    record(meta, run.warnings + [gains_warning])
    truth = run.truth                # a stage's start may read tick 0 again (FaultInjection)
    diag_names = run.diag_names = tuple(controller.diag_names)
    diag = run.diag = np.empty((n, len(diag_names)))
    log_diag = len(diag_names) > 0          # an empty row's copy is not free
    (on_ticking, on_observed, measures, on_command, on_logged, on_stepping,
     on_stepped) = (hooks(stages, h) for h in HOOKS)
    on_close = hooks(stages, "close")
    measure = measures[0] if measures else None
    nan_x, nan_f, nan_q = np.full(k_dim, np.nan), np.full(f_dim, np.nan), np.full(nq, np.nan)
    every = max(1, n // 100)
    run.t_wall = time.perf_counter()

    # the log's columns as locals: a dict lookup per signal per tick costs more than the copy
    log_t, log_q, log_v, log_tau = logs["t"], logs["q"], logs["v"], logs["tau"]
    log_tj, log_x, log_f = logs["tau_joint"], logs["x"], logs["f_contact"]
    log_xd, log_fd, log_qd, log_fe = logs["x_des"], logs["f_des"], logs["q_des"], logs["f_est"]
    log_aux = logs.get("aux")
    try:
        if len(measures) > 1:
            raise ValueError(f"simulate: at most one stage may measure; {len(measures)} do "
                             f"({', '.join(type(m.__self__).__name__ for m in measures)})")
        start, given = 0, None
        fast, why = compiled_plan(run, stages, substeps, rng) if compiled else (
            None, "compiled=False")
        meta["loop"] = "python" if fast is None else fast.loop
        if fast is not None:           # where it hands over, the Python loop goes on
            start, u, given = fast.run(rng, progress)
            why = fast.reason
            if start == 0:
                meta["loop"] = "python"
            elif start < n:
                meta["python_from"] = start
        if why is not None:
            meta["loop_reason"] = why
        if start < n:                                     # its table, where it has one
            refs = TickReference(reference, n, dt, ref0)
        for k in range(start, n):
            t = k * dt
            if k:
                for hook in on_ticking:     # before the plant is observed (contact loss)
                    hook(k, t)
                truth = plant.observe(u)
            for hook in on_observed:        # a non-finite state is caught here (Divergence)
                hook(k, t, truth)
            ref = refs(k, t)
            if given is not None:           # the handing-over tick's law has already run
                u, given = given, None
            else:
                try:
                    meas = (sensors.measure(truth, rng) if measure is None
                            else measure(k, t, truth, rng))
                    u = np.asarray(controller.step(t, meas, ref), dtype=float)
                except SafeStop as exc:
                    exc.result, exc.t = run.partial(k), t
                    raise
            for hook in on_command:
                u = hook(k, t, u)

            log_t[k] = t
            log_q[k], log_v[k], log_tau[k] = truth.q, truth.v, u
            log_tj[k] = truth.tau_joint
            log_x[k], log_f[k] = truth.x, truth.f_contact
            log_xd[k] = nan_x if ref.x is None else ref.x
            log_fd[k] = nan_f if ref.f is None else ref.f
            log_qd[k] = nan_q if ref.q is None else ref.q
            f_est = controller.f_est
            log_fe[k] = nan_f if f_est is None else f_est
            if log_aux is not None:
                log_aux[k] = truth.aux
            if log_quat is not None:
                log_quat[k] = truth.quat
            if log_diag:
                diag[k] = controller.diag

            for hook in on_logged:          # faults' row first; safety, divergence may stop
                hook(k, t, truth, u)
            if k < n - 1:
                h = dt
                for hook in on_stepping:    # the applied command and the true period
                    u, h = hook(k, t, u, h)
                plant.step(u, h, substeps)
                for hook in on_stepped:
                    hook(k, t)
            if progress is not None and k % every == 0:
                progress(k, n)
    finally:
        for hook in on_close:
            hook()
    if progress is not None:
        progress(n, n)
    result = run.partial(n)
    for stage in stages:
        if stage.finish is not None:
            stage.finish(result)
    return result
