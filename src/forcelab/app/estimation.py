"""Sensorless force-estimation benchmark: every estimator against the TRUE contact force.

Each estimator is scored against the plant's true ``f_contact`` on common tasks, under the
exact model and under the realistic condition (:data:`forcelab.scenario.REALISTIC`,
:data:`~forcelab.scenario.REALISTIC_NOISE`: the ``<scenario>-realistic`` twins). Two routes:

* **passive** — the task's closed loop runs with one fixed controller; each estimator is fed,
  as a passive observer, the measurement stream that controller sees at each tick (``q``,
  ``v``, joint-torque sensor, wrist F/T, motor-side encoders) and the command it applies
  (:class:`ObservedController`). Each is built from its own NOMINAL model (the run's
  ``nominal`` section: its own robot, drive and constraint objects, never the plant's).
  The wrist F/T sensor, the momentum observer, the joint-torque observer and the
  harmonic-drive torsion estimator take this route.
* **controller log** — the soft sensors of Paper A learn from their controller's sliding
  variable, and Paper B's Eq. (15) estimate uses its controller's RBF subsystem model: they
  exist only inside a closed loop. They are scored from that controller's own ``f_est`` log
  in the scenario that runs it on the same task (against that run's own true force).

Scores (:func:`score`): RMS error, bias (mean error), delay (lag of the best normalised
cross-correlation, estimate behind truth positive), RMS error in the impact window (the first
0.2 s after the true force first exceeds 0.01 N) and RMS error after it.

``estimator_benchmark(...) -> rows``; ``write_estimator_table(out_dir, rows)`` writes
``estimators.csv`` / ``.md`` and one figure per task. See ``docs/estimation.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from collections.abc import Callable

import numpy as np

from forcelab.controllers.nonfragile_hinf import constraint_multiplier
from forcelab.estimators import HarmonicDriveTorqueEstimator, JointTorqueObserver, MomentumObserver
from forcelab.sim.simulate import SimulationDiverged

#: The conditions: the scenario itself, or its ``-realistic`` twin.
CONDITIONS = ("exact", "realistic")
#: True force above which a contact has begun [N]; the impact window after it [s].
ONSET_THRESHOLD = 0.01
IMPACT_WINDOW = 0.2
#: Largest lag the delay search considers [s].
MAX_LAG = 0.2
#: Bandwidth of the two contact observers [1/s] (Paper A's docs compare at equal bandwidth).
OBSERVER_BANDWIDTH = 400.0


# ----------------------------------------------------------------------------- scoring
def _pair(est, truth) -> tuple[np.ndarray, np.ndarray]:
    est, truth = np.asarray(est, float).ravel(), np.asarray(truth, float).ravel()
    if est.shape != truth.shape:
        raise ValueError(f"estimate and truth must have the same length, got {est.size} and "
                         f"{truth.size}")
    return est, truth


def rms_error(est, truth) -> float:
    """``sqrt(mean((est − truth)²))`` [units of the signals]; NaN for an empty window."""
    est, truth = _pair(est, truth)
    return float(np.sqrt(np.mean((est - truth) ** 2))) if est.size else math.nan


def bias(est, truth) -> float:
    """Mean error ``mean(est − truth)``; NaN for an empty window."""
    est, truth = _pair(est, truth)
    return float(np.mean(est - truth)) if est.size else math.nan


def xcorr_delay(est, truth, dt: float, max_lag: float = MAX_LAG) -> float:
    """The delay [s] of ``est`` behind ``truth``: the lag ``L`` (a whole number of samples,
    ``|L| ≤ max_lag``) that maximises the normalised (Pearson) cross-correlation of
    ``est[k]`` with ``truth[k − L]`` over their overlap. Positive: the estimate lags. Ties go
    to the smallest ``|L|``. NaN where either signal does not vary (no correlation to find).
    Resolution ``dt``."""
    est, truth = _pair(est, truth)
    n = est.size
    m = min(int(round(max_lag / dt)), n - 2)
    best, best_lag = -math.inf, math.nan
    for lag in sorted(range(-m, m + 1), key=abs):
        a, b = (est[lag:], truth[:n - lag]) if lag >= 0 else (est[:n + lag], truth[-lag:])
        a, b = a - a.mean(), b - b.mean()
        den = math.sqrt(float(a @ a) * float(b @ b))
        if not den > 1e-300:
            continue
        c = float(a @ b) / den
        if c > best + 1e-12:
            best, best_lag = c, lag
    return best_lag * dt


def contact_onset(t, f, threshold: float = ONSET_THRESHOLD) -> float:
    """The first time [s] at which ``|f|`` exceeds ``threshold``; NaN if it never does."""
    idx = np.flatnonzero(np.abs(np.asarray(f, float)) > threshold)
    return float(np.asarray(t)[idx[0]]) if idx.size else math.nan


def impact_error(t, est, truth, onset: float, window: float = IMPACT_WINDOW) -> float:
    """RMS error over ``[onset, onset + window)``; NaN where there is no onset."""
    t = np.asarray(t, float)
    if not math.isfinite(onset):
        return math.nan
    sel = (t >= onset - 1e-12) & (t < onset + window - 1e-12)
    est, truth = _pair(est, truth)
    return rms_error(est[sel], truth[sel])


def score(t, est, truth, dt: float) -> dict:
    """Every score of one estimate: ``rms``, ``bias``, ``delay`` [s], ``impact`` (RMS in the
    impact window), ``after`` (RMS after it) and ``onset`` [s]. A non-finite estimate scores
    NaN everywhere but ``onset``."""
    t = np.asarray(t, float)
    est, truth = _pair(est, truth)
    onset = contact_onset(t, truth)
    if not np.all(np.isfinite(est)):
        return dict(rms=math.nan, bias=math.nan, delay=math.nan, impact=math.nan,
                    after=math.nan, onset=onset)
    after = (t >= onset + IMPACT_WINDOW - 1e-12 if math.isfinite(onset)
             else np.zeros(t.size, bool))
    return dict(rms=rms_error(est, truth), bias=bias(est, truth),
                delay=xcorr_delay(est, truth, dt), impact=impact_error(t, est, truth, onset),
                after=rms_error(est[after], truth[after]), onset=onset)


# ----------------------------------------------------------------- passive estimators
@dataclass
class Models:
    """What a passive estimator may be built from: the run's NOMINAL models, fresh objects."""

    robot: object
    drive: object = None
    constraint: object = None


class PassiveEstimator:
    """An estimator fed the controller's measurement stream: :meth:`observe` at each tick
    (before the controller's step: it uses the command of the last :meth:`record`), then
    :meth:`record` with the command the controller applies over the next interval. Returns
    a vector in the frame and size of ``f_contact``."""

    def reset(self, dt: float) -> None:
        self.dt = dt

    def observe(self, meas, dt: float) -> np.ndarray:
        raise NotImplementedError

    def record(self, tau) -> None:
        pass


class WristSensor(PassiveEstimator):
    """The wrist F/T sensor (``Measurement.f``): the reference."""

    def observe(self, meas, dt):
        return meas.f


class ContactObserverEstimator(PassiveEstimator):
    """A :class:`~forcelab.estimators.MomentumObserver` or
    :class:`~forcelab.estimators.JointTorqueObserver` driven by the applied command."""

    def __init__(self, observer):
        self.obs = observer

    def reset(self, dt):
        super().reset(dt)
        self.obs.reset()          # initialised at the first observe (q0, v0 measured)

    def observe(self, meas, dt):
        return self.obs.observe(meas.q, meas.v, dt)

    def record(self, tau):
        self.obs.record(tau)


class TorsionEstimator(PassiveEstimator):
    """Paper B's contact force from harmonic-drive torsion, no torque sensor.

    ``τ̂_link`` = Eq. (14) (:class:`~forcelab.estimators.HarmonicDriveTorqueEstimator`: motor
    encoder / δ − link encoder, ``τ_g = u/δ`` with the held command) plus the torsional damping
    ``d_f Δθ̇`` (a 2nd-order backward difference); Eq. (15) in the rigid-constraint reading of
    :class:`~forcelab.controllers.nonfragile_hinf.NonFragileHinfHybrid` (``estimate=
    "constrained"``): ``λ̂ = Λ_l (J M⁻¹(τ̂_link − b(q, q̇)) + J̇ q̇)``, ``q̇`` by the same
    difference of the link encoder. Nominal drive, nominal ``M``, ``b``, the known constraint.
    """

    def __init__(self, robot, drive, constraint):
        self.robot, self.constraint = robot, constraint
        self.torque = HarmonicDriveTorqueEstimator(drive)
        self.ratio, self.df = drive.ratio, drive.df

    def reset(self, dt):
        super().reset(dt)
        self._hist = None
        self._u = np.zeros(self.robot.nq)

    def observe(self, meas, dt):
        q, th = meas.q, meas.aux
        dth = th / self.ratio - q
        if self._hist is None:
            self._hist = [(q, dth)] * 2
        (q1, d1), (q2, d2) = self._hist
        self._hist = [(q, dth), (q1, d1)]
        h = self.dt
        v = (3 * q - 4 * q1 + q2) / (2 * h)
        tau = (self.torque.joint_torque(q, th, self._u)
               + self.df * (3 * dth - 4 * d1 + d2) / (2 * h))
        r, c = self.robot, self.constraint
        J = np.atleast_2d(c.jacobian(q))
        return constraint_multiplier(r.mass_matrix(q), r.bias(q, v), J, c.jdot_v(q, v), tau)

    def record(self, tau):
        self._u = np.array(tau, float)


class ObservedController:
    """A controller with passive estimators attached: the same commands, ``f_est`` and
    ``diag`` as the controller, plus ``diag/est_<name>_<j>`` for each estimator ``name`` and
    force component ``j`` (what :func:`forcelab.simulate` logs)."""

    def __init__(self, controller, estimators: dict, f_dim: int):
        self.inner, self.estimators, self.f_dim = controller, dict(estimators), int(f_dim)
        self.diag_names = tuple(controller.diag_names) + tuple(
            f"est_{_key(n)}_{j}" for n in self.estimators for j in range(self.f_dim))
        self.channels, self.max_stale = controller.channels, controller.max_stale
        self.diag = np.zeros(len(self.diag_names))
        self._est = np.zeros(len(self.estimators) * self.f_dim)

    @property
    def f_est(self):
        return self.inner.f_est

    def reset(self, dt):
        self.inner.reset(dt)
        self.dt, self._ticked = dt, False
        for e in self.estimators.values():
            e.reset(dt)

    def step(self, t, meas, ref):
        dt = self.dt if self._ticked else 0.0
        self._ticked = True
        k = self.f_dim
        for i, e in enumerate(self.estimators.values()):
            self._est[i * k:(i + 1) * k] = e.observe(meas, dt)
        u = self.inner.step(t, meas, ref)
        for e in self.estimators.values():
            e.record(u)
        self.diag = np.concatenate([self.inner.diag, self._est])
        return u


def _key(name: str) -> str:
    return name.replace("-", "_")


# --------------------------------------------------------------------- the registry
@dataclass(frozen=True)
class Estimator:
    """One benchmarked estimator: ``build(models)`` (passive route) or ``None`` (scored from
    a controller's ``f_est`` log, the scenario named by each task), what it needs (the task
    features it requires: ``rigid``, ``square-jacobian``, ``wrist-ft``, ``drive``,
    ``constraint``) and why each is needed."""

    name: str
    label: str
    needs: str
    requires: dict = field(default_factory=dict)
    build: Callable | None = None

    @property
    def passive(self) -> bool:
        return self.build is not None


ESTIMATORS = {e.name: e for e in (
    Estimator("wrist-ft", "wrist F/T sensor (reference)",
              "a wrist force/torque sensor (Measurement.f)",
              {"wrist-ft": "needs a wrist F/T sensor"},
              lambda m: WristSensor()),
    Estimator("momentum", "momentum observer",
              "nominal M, C, G; q, v; the applied command as link torque; square task Jacobian",
              {"rigid": "integrates the command as link torque: needs a rigid transmission "
                        "(on a harmonic drive the link torque is the flexspline's, behind a "
                        "compliance and the reflected rotor inertia)",
               "square-jacobian": "maps τ̂_c through J^-T: needs a square task Jacobian"},
              lambda m: ContactObserverEstimator(MomentumObserver(m.robot, OBSERVER_BANDWIDTH))),
    Estimator("joint-torque-observer", "joint-torque observer (Paper A, [15])",
              "nominal diag M(q0), C, G; q, v; the applied command; square task Jacobian",
              {"rigid": "integrates the command as link torque: needs a rigid transmission",
               "square-jacobian": "maps τ̂_c through J^-T: needs a square task Jacobian"},
              lambda m: ContactObserverEstimator(JointTorqueObserver(m.robot,
                                                                     OBSERVER_BANDWIDTH))),
    Estimator("torsion", "harmonic-drive torsion (Paper B, Eqs. 14-15)",
              "motor- and link-side encoders, the command, nominal drive, nominal M and b, "
              "the known rigid constraint",
              {"drive": "needs a harmonic drive (motor-side encoders): this task's arm has a "
                        "rigid transmission",
               "constraint": "its Eq. (15) reading needs a known rigid constraint"},
              lambda m: TorsionEstimator(m.robot, m.drive, m.constraint)),
    Estimator("rbf-soft-sensor", "RBF soft sensor (Paper A, Method 1, faithful Eq. 6)",
              "lives in Method 1's controller: adapted from its sliding variable s"),
    Estimator("rbf-soft-sensor-taught", "RBF soft sensor taught by the momentum residual "
              "(Method 1 improved)", "lives in Method 1 improved: s and a momentum teacher"),
    Estimator("fuzzy-soft-sensor", "fuzzy soft sensor (Paper A, Method 2, faithful Eq. 13-e)",
              "lives in Method 2's controller: adapted from its sliding variable σ"),
    Estimator("fuzzy-soft-sensor-taught", "fuzzy soft sensor taught by the momentum residual "
              "(Method 2 improved)", "lives in Method 2 improved: σ and a momentum teacher"),
    Estimator("torsion-eq15-rbf", "torsion with Eq. (15)'s τ_fo from the RBF subsystem model "
              "(Paper B's own controller)",
              "lives in Paper B's decentralised controller (its RBF model gives τ_fo)"),
)}


@dataclass(frozen=True)
class Task:
    """A benchmark task: the catalog scenario of its fixed-controller loop (``scenario`` with
    ``overrides``; the realistic condition runs its ``-realistic`` twin), the features it
    provides, how its nominal models are built from a run's config (``models``), and the
    scenarios of the controller-log estimators that run on it (``logs``: name ->
    ``(scenario, overrides)``; any other controller-log estimator gets ``no_log``)."""

    name: str
    summary: str
    controller: str
    scenario: str
    overrides: tuple
    provides: frozenset
    models: Callable
    logs: dict
    no_log: dict


def _wall_models(cfg) -> Models:
    from forcelab.sections import nominal_robot
    from forcelab.tasks.wall import wall_task

    robot, _, _, _ = wall_task(cfg, cfg.start.start_gap)     # a fresh arm from the config
    return Models(nominal_robot(robot, cfg.nominal))


def _drive_models(cfg) -> Models:
    from forcelab.sections import nominal_robot
    from forcelab.studies.zhou.scenarios import make_drive, task_a

    robot, constraint, _, _ = task_a(cfg)                     # fresh arm and constraint
    return Models(nominal_robot(robot, cfg.nominal), make_drive(cfg.drive,
                                                                cfg.nominal.drive_scale),
                  constraint)


_NO_PAPER_A = ("lives inside Paper A's controllers (compliant wall, joint-torque sensor, rigid "
               "transmission); no scenario runs them on Paper B's harmonic-drive arm")
_NO_PAPER_B = ("lives inside Paper B's controller, which needs harmonic drives and a rigid "
               "constraint")
_WALL_LOGS_NO = {"torsion-eq15-rbf": _NO_PAPER_B}

TASKS = {t.name: t for t in (
    Task("wall-slide", "planar-2dof presses f_d = 1 + sin t N on the wall x = 1.2 m "
         "(K_e = 5000 N/m) while sliding y_d = 0.5 sin t; starts on the wall",
         "Paper A's observer baseline (DecentralizedHybridObserver, l = 400 /s)",
         "du-zhu/observer-2dof", (), frozenset({"rigid", "square-jacobian", "wrist-ft"}),
         _wall_models,
         {"rbf-soft-sensor": ("du-zhu/method1-2dof", ()),
          "rbf-soft-sensor-taught": ("du-zhu/method1-2dof-improved", ()),
          "fuzzy-soft-sensor": ("du-zhu/method2-2dof", ()),
          "fuzzy-soft-sensor-taught": ("du-zhu/method2-2dof-improved", ())},
         _WALL_LOGS_NO),
    Task("wall-approach", "the same task from 5 cm in front of the wall: free space, impact, "
         "contact (tasks/wall.py wall_task(cfg, start_gap=0.05))",
         "Paper A's observer baseline (DecentralizedHybridObserver, l = 400 /s)",
         "du-zhu/transition-2dof", (("transition.method", "observer"),),
         frozenset({"rigid", "square-jacobian", "wrist-ft"}), _wall_models,
         {"rbf-soft-sensor": ("du-zhu/transition-2dof", (("transition.method", "method1"),)),
          "rbf-soft-sensor-taught": ("du-zhu/transition-2dof",
                                     (("transition.method", "method1-improved"),)),
          "fuzzy-soft-sensor": ("du-zhu/transition-2dof", (("transition.method", "method2"),)),
          "fuzzy-soft-sensor-taught": ("du-zhu/transition-2dof",
                                       (("transition.method", "method2-improved"),))},
         _WALL_LOGS_NO),
    Task("drive-plane", "Paper B configuration a: harmonic-drive planar arm on the rigid plane "
         "x = 1 m, λ_d = 10 N, q1d = cos πt + sin πt (2 kHz)",
         "Paper B hybrid (NonFragileHinfHybrid, constrained torsion estimate)",
         "zhou/config-a-hybrid", (), frozenset({"drive", "constraint", "wrist-ft",
                                                "square-jacobian"}), _drive_models,
         {"torsion-eq15-rbf": ("zhou/config-a-improved", ())},
         {n: _NO_PAPER_A for n in ("rbf-soft-sensor", "rbf-soft-sensor-taught",
                                   "fuzzy-soft-sensor", "fuzzy-soft-sensor-taught")}),
)}


def unsupported(task: str | Task, estimator: str | Estimator) -> str:
    """Why ``estimator`` cannot be scored on ``task`` ("" where it can)."""
    task = TASKS[task] if isinstance(task, str) else task
    est = ESTIMATORS[estimator] if isinstance(estimator, str) else estimator
    if est.passive:
        missing = [why for need, why in est.requires.items() if need not in task.provides]
        return "; ".join(missing)
    if est.name in task.logs:
        return ""
    return task.no_log.get(est.name, "no scenario runs its controller on this task")


# ----------------------------------------------------------------------- the benchmark
@dataclass
class EstimatorRow:
    """One (task, condition, estimator, force axis) score. Errors are ``estimate − true
    f_contact`` [N]; ``delay_ms`` positive: the estimate lags. Unsupported or failed:
    ``supported`` False, scores NaN, ``reason`` says why."""

    task: str
    condition: str
    estimator: str
    route: str
    scenario: str
    axis: int
    supported: bool
    rms_error_N: float = math.nan
    bias_N: float = math.nan
    delay_ms: float = math.nan
    impact_rms_N: float = math.nan
    rms_after_impact_N: float = math.nan
    contact_onset_s: float = math.nan
    reason: str = ""
    #: ``(t, estimate, truth)`` of the scored run (for the figures; not a table column).
    trace: tuple | None = field(default=None, repr=False, compare=False)


COLUMNS = ("task", "condition", "estimator", "route", "scenario", "axis", "rms_error_N",
           "bias_N", "delay_ms", "impact_rms_N", "rms_after_impact_N", "contact_onset_s",
           "reason")


def _scenario_run(name, overrides, condition, duration, seed, estimators=None, models=None):
    """Configure and build a catalog scenario (its ``-realistic`` twin in that condition),
    attach the passive ``estimators`` (name -> :class:`Estimator`, each built by its
    ``build`` from its own ``models(cfg)``: fresh nominal objects from the run's config),
    simulate. Returns ``(result, error)``: a diverged run gives its partial result."""
    from forcelab.config import to_dict
    from forcelab.scenarios import get

    sc = get(name if condition == "exact" else f"{name}-realistic")
    over = dict(overrides)
    if duration is not None:
        over["sim.duration"] = float(duration)
    cfg = sc.configure(over)
    setup = sc.setup(cfg)
    if estimators:
        f_ref = setup.reference(0.0).f
        f_dim = len(f_ref) if f_ref is not None else setup.plant.nq
        built = {n: e.build(models(cfg)) for n, e in estimators.items()}
        setup.controller = ObservedController(setup.controller, built, f_dim)
    meta = {"scenario": sc.name, "plant": "model", "config": to_dict(cfg)}
    try:
        return setup.simulate(seed, None, meta), ""
    except SimulationDiverged as exc:
        return exc.result, f"the closed loop diverged at t = {exc.t:.3f} s"


def _rows_from(task, condition, est_names, route_of, scenario, result, error, from_log):
    rows = []
    axes = result.meta.get("force_axes") or [0]
    for name in est_names:
        for j in axes:
            base = dict(task=task.name, condition=condition, estimator=name,
                        route=route_of(name), scenario=scenario, axis=int(j))
            if error:
                rows.append(EstimatorRow(**base, supported=False, reason=error))
                continue
            est = (result.f_est[:, j] if from_log
                   else result[f"diag/est_{_key(name)}_{j}"])
            truth = result.f_contact[:, j]
            s = score(result.t, est, truth, result.meta["dt_control"])
            rows.append(EstimatorRow(
                **base, supported=True, rms_error_N=s["rms"], bias_N=s["bias"],
                delay_ms=1e3 * s["delay"], impact_rms_N=s["impact"],
                rms_after_impact_N=s["after"], contact_onset_s=s["onset"],
                reason="" if np.all(np.isfinite(est)) else "non-finite estimate",
                trace=(result.t.copy(), np.asarray(est, float).copy(), truth.copy())))
    return rows


def estimator_benchmark(tasks=None, estimators=None, conditions=CONDITIONS, duration=None,
                        progress=None, seed: int = 0) -> list[EstimatorRow]:
    """Score every estimator against the true ``f_contact`` on every task and condition.

    Parameters
    ----------
    tasks : sequence of str, optional
        Names of :data:`TASKS` (default all: ``wall-slide``, ``wall-approach``,
        ``drive-plane``).
    estimators : sequence of str, optional
        Names of :data:`ESTIMATORS` (default all).
    conditions : sequence of {"exact", "realistic"}
    duration : float, optional
        [s] Every run's ``sim.duration`` (default: each scenario's own, 10 s).
    progress : callable ``(k, n, label) -> None``, optional
        Called after each closed-loop run.
    seed : int
        Sensor-noise seed of every run (the same seed gives the same rows).

    Returns a list of :class:`EstimatorRow`, in task, condition, estimator order; an
    estimator that cannot run on a task gives a row with ``supported=False`` and the reason.
    """
    from forcelab.validation import unknown

    task_names = list(TASKS) if tasks is None else list(tasks)
    est_names = list(ESTIMATORS) if estimators is None else list(estimators)
    for n in task_names:
        if n not in TASKS:
            raise unknown("estimation task", n, TASKS)
    for n in est_names:
        if n not in ESTIMATORS:
            raise unknown("estimator", n, ESTIMATORS)
    for c in conditions:
        if c not in CONDITIONS:
            raise unknown("condition", c, CONDITIONS)
    if duration is not None and not (isinstance(duration, (int, float)) and duration > 0
                                     and math.isfinite(duration)):
        raise ValueError(f"duration must be a finite number of seconds > 0, got {duration!r}")

    plan = []      # (task, condition, kind, payload)
    for tn in task_names:
        task = TASKS[tn]
        for cond in conditions:
            passive = [n for n in est_names if ESTIMATORS[n].passive and not unsupported(task, n)]
            if passive:
                plan.append((task, cond, "passive", passive))
            for n in est_names:
                if not ESTIMATORS[n].passive and not unsupported(task, n):
                    plan.append((task, cond, "log", n))
    rows: dict = {}
    for k, (task, cond, kind, payload) in enumerate(plan):
        if kind == "passive":
            ests = {n: ESTIMATORS[n] for n in payload}
            res, err = _scenario_run(task.scenario, task.overrides, cond, duration, seed, ests,
                                     task.models)
            name = _condition_name(task.scenario, cond)
            for r in _rows_from(task, cond, payload, lambda n: "passive", name, res, err,
                                False):
                rows.setdefault((task.name, cond, r.estimator), []).append(r)
            label = f"{task.name} · {cond} · passive ({', '.join(payload)})"
        else:
            scen, over = task.logs[payload]
            res, err = _scenario_run(scen, over, cond, duration, seed)
            name = _condition_name(scen, cond, over)
            for r in _rows_from(task, cond, [payload], lambda n: "controller log", name, res,
                                err, True):
                rows.setdefault((task.name, cond, r.estimator), []).append(r)
            label = f"{task.name} · {cond} · {payload}"
        if progress is not None:
            progress(k + 1, len(plan), label)
    out = []
    for tn in task_names:
        task = TASKS[tn]
        for cond in conditions:
            for n in est_names:
                why = unsupported(task, n)
                if why:
                    out.append(EstimatorRow(tn, cond, n, _route(n), "", -1, False, reason=why))
                else:
                    out.extend(rows.get((tn, cond, n), []))
    return out


def _route(name: str) -> str:
    return "passive" if ESTIMATORS[name].passive else "controller log"


def _condition_name(scenario, cond, overrides=()) -> str:
    name = scenario if cond == "exact" else f"{scenario}-realistic"
    return name + "".join(f" {k}={v}" for k, v in overrides)


# ---------------------------------------------------------------------------- output
def _cell(v):
    if isinstance(v, float):
        return "" if math.isnan(v) else v
    return v


def write_estimator_table(out_dir, rows, figures: bool = True) -> list[Path]:
    """Write ``estimators.csv`` and ``estimators.md`` (one row per task, condition,
    estimator; units in the column names; unsupported pairs with their reason) and, with
    ``figures``, ``estimation_<task>.png`` for every task: the true force and every estimate
    over time, one panel per condition and route. Returns the paths written."""
    from forcelab.report.tables import write_table

    out = Path(out_dir)
    table = [tuple(_cell(getattr(r, c)) for c in COLUMNS) for r in rows]
    preamble = ("# Force-estimation benchmark\n\nEvery error is `estimate − true f_contact` "
                "of the plant [N]; `delay_ms`: lag of the best normalised cross-correlation "
                "(estimate behind truth positive, resolution one control period); "
                f"`impact_rms_N`: RMS error in the first {IMPACT_WINDOW:g} s after the true "
                f"force first exceeds {ONSET_THRESHOLD:g} N (`contact_onset_s`); "
                "`rms_after_impact_N`: after that window. Route `passive`: fed the fixed "
                "controller's measurement stream; `controller log`: the `f_est` of the "
                "controller that holds the estimator, in its own run (`scenario`).\n\n")
    paths = list(write_table(out / "estimators", COLUMNS, table, preamble))
    if figures:
        for tn in dict.fromkeys(r.task for r in rows):
            p = estimation_figure(out / f"estimation_{tn}.png", [r for r in rows if r.task == tn])
            if p is not None:
                paths.append(p)
    return paths


def estimation_figure(path, rows) -> Path | None:
    """One task's figure: per condition, the passive estimates over the fixed loop's true
    force (left) and each controller-log estimate over its own run's true force (right,
    truth dashed in the estimate's colour). The y range follows the true force (±50 %),
    so a runaway estimate leaves the panel. ``None`` where no row has a trace."""
    from forcelab.sim.plot import method_colour, new_figure, save_figure

    rows = [r for r in rows if r.trace is not None]
    if not rows:
        return None
    conds = list(dict.fromkeys(r.condition for r in rows))
    fig, ax = new_figure(len(conds), 2, figsize=(12, 3.6 * len(conds)), squeeze=False)
    for i, cond in enumerate(conds):
        for col, route in enumerate(("passive", "controller log")):
            a = ax[i][col]
            sel = [r for r in rows if r.condition == cond and r.route == route]
            lo, hi = math.inf, -math.inf
            for m, r in enumerate(sel):
                t, est, truth = r.trace
                lo, hi = min(lo, truth.min()), max(hi, truth.max())
                if route == "passive":
                    if m == 0:
                        a.plot(t, truth, "k", lw=2.0, label="true f_contact")
                    a.plot(t, est, lw=0.9, label=f"{r.estimator} (RMS {r.rms_error_N:.3g} N)",
                           color=method_colour(r.estimator))
                else:
                    colour = method_colour(r.estimator)
                    a.plot(t, est, lw=0.9, label=f"{r.estimator} (RMS {r.rms_error_N:.3g} N)",
                           color=colour)
                    a.plot(t, truth, "--", lw=1.2, color=colour)
            if sel:
                pad = max(0.5 * (hi - lo), 0.5)
                a.set_ylim(lo - pad, hi + pad)
            a.set_title(f"{cond} · {route}" + (" (dashed: each run's true force)"
                                               if route != "passive" else ""), fontsize=9)
            a.set_xlabel("t [s]")
            a.set_ylabel(f"force axis {sel[0].axis if sel else 0} [N]")
    return save_figure(fig, path, title=f"force estimates vs the true contact force: "
                                        f"{rows[0].task}")


def summary_table(rows, conditions=CONDITIONS) -> tuple[list[str], list[tuple]]:
    """``(header, rows)``: one line per (task, estimator), RMS / bias / delay / impact per
    condition side by side (the Markdown of ``docs/estimation.md``)."""
    header = ["task", "estimator", "route"]
    for c in conditions:
        header += [f"{c} RMS [N]", f"{c} bias [N]", f"{c} delay [ms]", f"{c} impact RMS [N]"]
    by = {}
    for r in rows:
        by.setdefault((r.task, r.estimator), {})[r.condition] = r
    out = []
    for (task, est), per in by.items():
        first = next(iter(per.values()))
        line = [task, est, first.route]
        if not first.supported and first.axis < 0:
            out.append(tuple(line + [f"n/a: {first.reason}"] + [""] * (4 * len(conditions) - 1)))
            continue
        for c in conditions:
            r = per.get(c)
            if r is None or not r.supported:
                line += [("failed: " + r.reason) if r else "", "", "", ""]
            else:
                line += [r.rms_error_N, r.bias_N, r.delay_ms, r.impact_rms_N]
        out.append(tuple(_cell(v) for v in line))
    return header, out


__all__ = ["estimator_benchmark", "write_estimator_table", "estimation_figure", "summary_table",
           "rms_error", "bias", "xcorr_delay", "contact_onset", "impact_error", "score",
           "unsupported", "ObservedController", "PassiveEstimator", "WristSensor",
           "ContactObserverEstimator", "TorsionEstimator", "EstimatorRow", "Estimator", "Task",
           "TASKS", "ESTIMATORS", "CONDITIONS"]
