"""Run the comparison matrix and write its table and overlay figures.

:func:`compare` runs each (task, controller, plant) asked for and returns one
:class:`ComparisonRow` per triple, supported or not: the metrics from the plant's TRUE
signals (:mod:`forcelab.metrics`) and the run's verdict (:func:`forcelab.verdicts.judge`:
status ``"ok"``, ``"degraded: …"`` or ``"unsafe: …"`` naming what a person would see:
overshoot, windup, contact losses, lag, limit violations), or ``"not supported: <reason>"``,
``"diverged at t = … s"``, ``"stopped: …"`` (a safe stop) or ``"failed: …"`` (the pair could
not be built with these values). A divergence is a row, never an exception.
:func:`write_comparison` writes ``comparison.csv``/``.md`` (units in the headers) and
``overlay-<task>.png``; :func:`ranked_summary` the console's ranking per task.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from forcelab import metrics
from forcelab.comparison.registry import get_task, position_unit, scenario, supported
from forcelab.config import to_dict
from forcelab.faults import SafeStop
from forcelab.report.tables import write_table
from forcelab.sections import PLANTS
from forcelab.sim.simulate import SimulationDiverged
from forcelab.validation import unknown
from forcelab.verdicts import DEFAULT, STATUSES, Criteria, criteria_text, judge

#: Column headers of the table, units in brackets, in :class:`ComparisonRow`'s field order.
HEADER = ("task", "controller", "plant", "status", "verdict", "position on",
          "position IAE [unit s]",
          "position RMS [unit]", "force IAE [N s]", "force RMS [N]",
          "final force error [N]", "peak impact force [N]", "contact losses",
          "control effort [N^2 m^2 s]", "chattering [N m/s]", "wall-clock [s]", "warnings",
          "force overshoot [%]", "peak force [N]", "motion RMS / tolerance",
          "predicted stability", "predicted margin [dB]")
#: The share of the run at its end over which the final force error is averaged.
FINAL_SHARE = 0.2


@dataclass
class Trace:
    """What the overlay figure draws of one run (true signals)."""

    t: np.ndarray
    force: np.ndarray          # normal force along f_d [N]
    force_des: np.ndarray
    position_error: np.ndarray  # |e_x| (or |e_q|) [m or rad]


@dataclass
class ComparisonRow:
    """One (task, controller, plant). ``status`` is the verdict's one-line text for a run
    that finished (``"ok"``, ``"degraded: 41 contact losses"``, ``"unsafe: …"``), else why it
    did not; ``verdict`` the status word alone (``ok``/``degraded``/``unsafe``, or
    ``not supported``/``diverged``/``stopped``/``failed``); ``overshoot`` [%], ``peak_force``
    [N] and ``lag`` (motion RMS over the task's tolerance) the verdict's numbers;
    ``stability`` and ``margin`` [dB] the pre-run check's prediction at the start (``stable``,
    ``short of margin``, ``unstable`` or ``not checked``: a law without a linear core;
    :func:`predicted`, ``docs/stability.md``)."""

    task: str
    controller: str
    plant: str
    status: str
    verdict: str = ""
    position_on: str = ""
    iae_position: float = math.nan
    rms_position: float = math.nan
    iae_force: float = math.nan
    rms_force: float = math.nan
    final_force_error: float = math.nan
    peak_impact_force: float = math.nan
    contact_losses: int | float = math.nan
    control_effort: float = math.nan
    chattering: float = math.nan
    wall_clock: float = math.nan
    warnings: str = ""
    overshoot: float = math.nan
    peak_force: float = math.nan
    lag: float = math.nan
    stability: str = ""
    margin: float = math.nan
    trace: Trace | None = field(default=None, repr=False, compare=False)

    @property
    def ok(self) -> bool:
        """The run finished and its verdict is ok."""
        return self.status == "ok"

    @property
    def ran(self) -> bool:
        """The run finished (ok, degraded or unsafe): it has metrics."""
        return self.verdict in STATUSES

    def cells(self) -> tuple:
        return (self.task, self.controller, self.plant, self.status, self.verdict,
                self.position_on, self.iae_position, self.rms_position, self.iae_force,
                self.rms_force, self.final_force_error, self.peak_impact_force,
                self.contact_losses, self.control_effort, self.chattering, self.wall_clock,
                self.warnings, self.overshoot, self.peak_force, self.lag, self.stability,
                self.margin)


def _names(asked, known, what) -> list[str]:
    if asked is None:
        return list(known)
    if isinstance(asked, str):
        asked = [asked]
    asked = list(asked)
    for name in asked:
        if name not in known:
            raise unknown(what, name, known)
    return asked


def _position_error(result, task):
    if task.joint_space:
        return result.q - result.signals["q_des"]
    return metrics.task_errors(result)[0]


def row_metrics(result, task) -> tuple[dict, Trace]:
    """The table's metrics of one run, from its true signals (``task``: a comparison task or
    an :class:`Axes`, for its joint-space flag and force axes)."""
    t = result.t
    e_x = _position_error(result, task)
    _, e_f = metrics.task_errors(result)
    fa = list(task.force_axes)
    f_n = metrics.normal_force(result.f_contact[:, fa], result.f_des[:, fa])
    out = {"control_effort": metrics.control_effort(t, result.tau),
           "chattering": metrics.chattering_index(t, result.tau),
           "peak_impact_force": metrics.peak_impact_force(t, f_n),
           "contact_losses": metrics.contact_losses(f_n)}
    if e_x.shape[1] and np.all(np.isfinite(e_x)):
        out |= {"iae_position": metrics.iae(t, e_x), "rms_position": metrics.rms(e_x)}
    if e_f.shape[1] and np.all(np.isfinite(e_f)):
        out |= {"iae_force": metrics.iae(t, e_f), "rms_force": metrics.rms(e_f),
                "final_force_error": metrics.steady_state_error(
                    t, e_f, FINAL_SHARE * (t[-1] - t[0]))}
    f_d = metrics.normal_force(result.f_des[:, fa], result.f_des[:, fa])
    step = max(1, len(t) // 2000)
    trace = Trace(t[::step].copy(), f_n[::step].copy(), f_d[::step].copy(),
                  np.linalg.norm(np.atleast_2d(e_x.T).T, axis=1)[::step].copy()
                  if e_x.shape[1] else np.zeros(len(t[::step])))
    return out, trace


@dataclass(frozen=True)
class Axes:
    """What a row's metrics read of its run: joint-space motion or not, and the task axes
    (a comparison :class:`~forcelab.comparison.registry.Task` has the same attributes)."""

    joint_space: bool
    motion_axes: tuple
    force_axes: tuple


def run_axes(result) -> Axes:
    """The :class:`Axes` of a run that no comparison task describes (a paper's own
    scenario): its reference's (``result.meta``, :func:`forcelab.metrics.axes`), in joint
    space where its meta says it tracks joints (Paper B's ``joint_tracking``)."""
    ma, fa = metrics.axes(result)
    return Axes(bool(result.meta.get("joint_tracking", False)), tuple(ma), tuple(fa))


def axes_unit(axes) -> str:
    """:func:`~forcelab.comparison.registry.position_unit` of an :class:`Axes`."""
    if axes.joint_space:
        return "joints [rad]"
    return "task " + ", ".join("xyz"[j] for j in axes.motion_axes) + " [m]"


def predicted(setup) -> tuple[str, float]:
    """``(verdict, margin [dB])`` of the pre-run check of ``setup``
    (:meth:`~forcelab.scenario.Setup.check_stability`: ``Finding.verdict``,
    ``Finding.margin_db``, ``docs/stability.md``)."""
    f = setup.check_stability()
    return f.verdict, f.margin_db


def run_one(task: str, controller: str, plant: str, duration: float | None = None,
            overrides: dict | None = None, seed: int = 0,
            criteria: Criteria = DEFAULT, stability="warn") -> ComparisonRow:
    """One row: run ``controller`` on ``task`` on ``plant`` (``duration`` [s]: the task's
    own if ``None``; ``overrides``: dotted keys of the pair's scenario), judged with
    ``criteria``; ``stability`` the pre-run check's mode (``"strict"``: a pair it refuses
    is a failed row naming why)."""
    reason = supported(task, controller, plant)
    if reason is not None:
        return ComparisonRow(task, controller, plant, f"not supported: {reason}",
                             "not supported")
    return run_scenario(scenario(task, controller), task, controller, plant, duration,
                        overrides, seed, criteria, get_task(task), stability)


def run_scenario(sc, task: str, controller: str, plant: str, duration: float | None = None,
                 overrides: dict | None = None, seed: int = 0, criteria: Criteria = DEFAULT,
                 axes=None, stability="warn") -> ComparisonRow:
    """One row of any scenario ``sc`` (a pair's, a catalog entry's), labelled ``task`` and
    ``controller`` in the table: run on ``plant`` (a plant ``sc`` does not run on is a
    "not supported" row) with ``overrides`` and ``duration`` [s] (``None``: its own), judged
    with ``criteria``; its metrics on ``axes`` (a comparison task, an :class:`Axes`;
    ``None``: the run's own, :func:`run_axes`); its predicted stability (:func:`predicted`)
    from the same closed loop, checked before it runs under ``stability``."""
    if plant not in sc.plants:
        return ComparisonRow(task, controller, plant,
                             f"not supported: {sc.name} runs on {', '.join(sc.plants)} only",
                             "not supported")
    over = dict(overrides or {})
    if duration is not None:
        over.setdefault("sim.duration", float(duration))
    row = ComparisonRow(task, controller, plant, "ok",
                        position_on=axes_unit(axes) if axes is not None else "")
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            # Scenario.run's three steps, the setup kept for its prediction
            cfg = sc.configure(over)
            setup = sc.setup(cfg, plant)
            row.stability, row.margin = predicted(setup)
            setup.stability = stability
            result = setup.simulate(seed, None, {"scenario": sc.name, "plant": plant,
                                                 "config": to_dict(cfg)})
        except SimulationDiverged as exc:
            row.status, row.verdict = f"diverged at t = {exc.t:.3f} s", "diverged"
            result = None
        except SafeStop as exc:
            cause = getattr(exc, "cause", None)
            row.status = f"stopped{f' ({cause})' if cause else ''}: {exc}"
            row.verdict, result = "stopped", None
        except (ValueError, FloatingPointError, np.linalg.LinAlgError) as exc:
            row.status, row.verdict = f"failed: {exc}", "failed"
            result = None
    row.wall_clock = time.perf_counter() - start
    kinds = sorted({w.category.__name__ for w in caught
                    if w.category.__name__.endswith("Warning")})
    row.warnings = ", ".join(kinds)
    if result is not None:
        if axes is None:
            axes = run_axes(result)
            row.position_on = axes_unit(axes)
        values, row.trace = row_metrics(result, axes)
        for k, v in values.items():
            setattr(row, k, v)
        v = judge(result, criteria)
        row.status, row.verdict = v.text(), v.status
        row.overshoot = 100.0 * v.numbers["overshoot"]
        row.peak_force, row.lag = v.numbers["peak_force"], v.numbers["lag"]
    return row


def compare(tasks=None, controllers=None, plants=("model",), duration: float | None = None,
            progress: Callable | None = None, *, overrides: dict | None = None,
            seed: int = 0, criteria: Criteria = DEFAULT,
            stability="warn") -> list[ComparisonRow]:
    """One :class:`ComparisonRow` for every (task, controller, plant) asked (``None``: all
    tasks, all controllers; ``plants``: any of ``"model"``, ``"mujoco"``, ``"mujoco-native"``), in
    that order.

    ``duration`` [s] replaces every task's own; ``overrides`` maps a controller name (or
    ``"task/controller"``) to dotted-key overrides of its scenario. ``progress(k, n,
    label)`` is called after each row. Names are checked before anything runs
    (``ValueError`` naming the unknown one). Each finished run is judged with ``criteria``
    (:mod:`forcelab.verdicts`). ``stability``: the pre-run check's mode for every run.
    """
    from forcelab.comparison.registry import CONTROLLERS, TASKS

    tasks = _names(tasks, TASKS, "comparison task")
    controllers = _names(controllers, CONTROLLERS, "comparison controller")
    plants = _names(plants, PLANTS, "plant")
    overrides = dict(overrides or {})
    for key in overrides:
        c = key.rpartition("/")[2]
        if c not in CONTROLLERS:
            raise unknown("comparison controller (in overrides)", key, CONTROLLERS)
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration!r}: expected a finite number > 0 [s]")
    combos = [(t, c, p) for t in tasks for c in controllers for p in plants]
    rows = []
    for k, (t, c, p) in enumerate(combos, start=1):
        over = {**overrides.get(c, {}), **overrides.get(f"{t}/{c}", {})}
        rows.append(run_one(t, c, p, duration, over, seed, criteria, stability))
        if progress is not None:
            progress(k, len(combos), f"{t}/{c} on {p}: {rows[-1].status}")
    return rows


#: The order of the ranking: a finished run by its verdict, then the runs that did not finish.
RANK = (*STATUSES, "stopped", "failed", "diverged")


def _rank_key(r: ComparisonRow):
    err = r.rms_force if math.isfinite(r.rms_force) else r.rms_position
    return (RANK.index(r.verdict) if r.verdict in RANK else len(RANK),
            err if math.isfinite(err) else math.inf)


def ranked_summary(rows, criteria: Criteria = DEFAULT) -> str:
    """The console's summary: per task (and plant), its controllers best first, by verdict
    (ok, degraded, unsafe, then stopped, failed, diverged) then by the true force RMS error
    (the position RMS where the task has no force), each with its verdict's text; the pairs
    that cannot run are counted, not listed. Ends with the criteria used."""
    lines = []
    for task in dict.fromkeys(r.task for r in rows):
        for plant in dict.fromkeys(r.plant for r in rows if r.task == task):
            here = [r for r in rows if r.task == task and r.plant == plant]
            mine = sorted((r for r in here if r.verdict != "not supported"), key=_rank_key)
            counts = {s: sum(r.verdict == s for r in mine) for s in RANK}
            counts["not supported"] = len(here) - len(mine)
            head = ", ".join(f"{n} {s}" for s, n in counts.items() if n)
            lines.append(f"{task} on {plant} ({head}):")
            for k, r in enumerate(mine, start=1):
                err = (f"force RMS {r.rms_force:.3g} N" if math.isfinite(r.rms_force) else
                       f"position RMS {r.rms_position:.3g} {r.position_on}"
                       if math.isfinite(r.rms_position) else "")
                lines.append(f"  {k}. {r.controller:<26} {r.status}"
                             + (f"  [{err}]" if err else ""))
    lines.append(f"ranked by verdict, then true force RMS error (position RMS where the task "
                 f"has no force). Criteria: {criteria_text(criteria)}.")
    return "\n".join(lines) + "\n"


def write_comparison(out_dir, rows, preamble: str = "") -> list[Path]:
    """Write ``comparison.csv`` and ``comparison.md`` (one row per triple, units in the
    headers) and ``overlay-<task>.png`` for each task with a run, into ``out_dir``;
    returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = list(rows)
    paths = list(write_table(out / "comparison", HEADER, [r.cells() for r in rows],
                             preamble=preamble))
    for task in dict.fromkeys(r.task for r in rows):
        runs = [r for r in rows if r.task == task and r.trace is not None]
        if runs:
            paths.append(overlay_figure(out / f"overlay-{task}.png", task, runs))
    return paths


def _unit(task: str, rows) -> str:
    """The position unit of a task's rows (a group of paper scenarios: its first run's)."""
    from forcelab.comparison.registry import TASKS

    if task in TASKS:
        return position_unit(task)
    return next((r.position_on for r in rows if r.position_on), "")


def overlay_figure(path, task: str, rows) -> Path:
    """True normal force (with ``f_d``) and position-error norm of every run of ``task``: one
    colour per controller, solid on the model plant and dashed on MuJoCo, the legend beside
    the panels; the force axis spans the runs' 1st–99th percentiles (and ``f_d``), so one
    controller's impact spike does not flatten the others (the table has the peaks)."""
    import numpy as np

    from forcelab.sim.plot import method_colour, new_figure, save_figure

    fig, ax = new_figure(2, 1, figsize=(10, 6), sharex=True)
    styles = {"model": "-", "mujoco": "--", "mujoco-native": ":"}
    drawn_ref, forces = False, []
    for r in rows:
        tr = r.trace
        colour = method_colour(r.controller)
        ls = styles.get(r.plant, "-")
        first = sum(1 for x in rows[:rows.index(r)] if x.controller == r.controller) == 0
        label = r.controller if first else None
        ax[0].plot(tr.t, tr.force, ls, color=colour, lw=1, label=label)
        ax[1].plot(tr.t, tr.position_error, ls, color=colour, lw=1)
        forces.append(np.asarray(tr.force)[np.isfinite(tr.force)])
        if not drawn_ref:
            ax[0].plot(tr.t, tr.force_des, "k:", lw=1.5, label="f_d")
            forces.append(np.asarray(tr.force_des)[np.isfinite(tr.force_des)])
            drawn_ref = True
    values = np.concatenate(forces) if forces else np.zeros(1)
    if values.size:
        lo, hi = np.percentile(values, [1, 99])
        pad = 0.1 * max(hi - lo, 1e-3)
        ax[0].set_ylim(lo - pad, hi + pad)
    if len({r.plant for r in rows}) > 1:
        ax[0].plot([], [], "k-", lw=1, label="model plant")
        ax[0].plot([], [], "k--", lw=1, label="MuJoCo plant")
    ax[0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    unit = _unit(task, rows)
    ax[0].set_ylabel("true normal force [N]")
    ax[1].set_ylabel(f"|position error| ({unit})")
    ax[1].set_title("each controller in its colour of the legend above", fontsize=8)
    ax[1].set_xlabel("t [s]")
    return save_figure(fig, path, title=f"{task}: every controller (true signals)")


__all__ = ["HEADER", "Axes", "ComparisonRow", "Trace", "compare", "run_one", "run_scenario",
           "run_axes", "row_metrics",
           "ranked_summary", "write_comparison", "overlay_figure"]
