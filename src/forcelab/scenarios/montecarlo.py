"""Monte Carlo sweeps: each controller of a task under many random, plausible conditions.

Sample ``k`` of a sweep with seed ``s`` draws its conditions from
``numpy.random.default_rng([s, k])`` (:func:`draw`), always every quantity of
:data:`DISTRIBUTIONS` in their order, then keeps the keys a scenario's configuration has. So
the conditions of a sample depend on ``(s, k)`` only: not on who runs it, where, in which
order, or which other controllers are in the sweep, and every controller of a sweep meets the
same conditions (common random numbers: a difference between two controllers is theirs, not
the luck of the draw). The draw also gives the run's noise seed.

A point is one (sample, scenario): index ``k * len(scenarios) + j``, so a longer sweep with
the same scenarios keeps the points of a shorter one. Each finished point is written at once
to ``out/points/<index>.json`` (:func:`point_file`: conditions, seeds, true-signal metrics,
outcome and verdict; no wall time, so a rerun writes the same bytes); ``resume=True`` runs
only the points whose files are missing. A run that finishes is judged
(:func:`forcelab.verdicts.judge`: overshoot, windup, contact losses, lag, limit violations),
so its outcome is ``ok``, ``degraded`` or ``unsafe``; one that diverged or stopped safely is
an outcome too, counted, never an exception. :func:`summarize` gives per scenario the
median, 90th percentile and worst of each metric over the runs that finished, the failure
rate (diverged, stopped or unsafe) and the degraded rate; :func:`write_report` writes the
tables and :func:`plot` the distributions.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from forcelab.config import flatten
from forcelab.faults import SafeStop
from forcelab.files import atomic_write_all, atomic_write_text, jsonable, text_writer
from forcelab.scenario import Scenario
from forcelab.scenarios import catalog
from forcelab.scenarios.sweeps import METRIC_UNITS, run_points, sweep_metrics, with_unit
from forcelab.sim.simulate import SimulationDiverged
from forcelab.stability.check import StabilityWarning
from forcelab.validation import choice
from forcelab.verdicts import STATUSES, judge


@dataclass(frozen=True)
class Distribution:
    """How one configuration key is drawn: ``kind`` is ``uniform`` (on ``[lo, hi]``),
    ``log-factor`` (the scenario's own value times ``10**U[lo, hi]``: log-uniform) or
    ``integer`` (uniform on ``lo..hi``)."""

    key: str
    kind: str
    lo: float
    hi: float
    unit: str
    why: str

    def text(self) -> str:
        if self.kind == "log-factor":
            return (f"log-uniform, the scenario's value × [10^{self.lo:g}, 10^{self.hi:g}] "
                    f"(×[{10 ** self.lo:.4g}, {10 ** self.hi:.4g}])")
        if self.kind == "integer":
            return f"uniform integer {int(self.lo)}..{int(self.hi)}"
        return f"uniform [{self.lo:g}, {self.hi:g}]"


#: What a sample varies, in draw order (never reorder: it would change every sample).
DISTRIBUTIONS = (
    Distribution("nominal.mass_scale", "uniform", 0.7, 1.3, "",
                 "the controller's masses and inertias / the true ones (±30 %)"),
    Distribution("plant.payload_mass", "uniform", 0.0, 1.0, "kg",
                 "an unmodelled payload at the end effector (true plant only)"),
    Distribution("environment.stiffness", "log-factor", -0.5, 0.5, "N/m",
                 "the environment's stiffness over a decade around the scenario's"),
    Distribution("sensors.force_noise_std", "uniform", 0.0, 0.1, "N",
                 "wrist force/torque noise (up to twice the realistic 0.05 N)"),
    Distribution("sensors.force_bias", "uniform", -0.2, 0.2, "N",
                 "wrist force/torque bias"),
    Distribution("sensors.encoder_noise_std", "uniform", 0.0, 2e-5, "rad",
                 "encoder noise (up to twice the realistic 1e-5 rad)"),
    Distribution("faults.delay_ticks", "integer", 0, 2, "",
                 "control periods between the command and the plant"),
)
#: A point's outcomes: a finished run's verdict (:data:`~forcelab.verdicts.STATUSES`), or why
#: it did not finish.
OUTCOMES = (*STATUSES, "diverged", "stopped")
#: The outcomes that count as a failure of the run in the failure rate.
FAILED = ("unsafe", "diverged", "stopped")


def draw(seed: int, k: int) -> tuple[dict, int]:
    """``({key: value or factor}, run_seed)`` of sample ``k``: every :data:`DISTRIBUTIONS`
    entry drawn from ``default_rng([seed, k])`` in order (a ``log-factor`` entry gives the
    factor), then the run's noise seed."""
    rng = np.random.default_rng([int(seed), int(k)])
    out = {}
    for d in DISTRIBUTIONS:
        if d.kind == "integer":
            out[d.key] = int(rng.integers(int(d.lo), int(d.hi) + 1))
        elif d.kind == "log-factor":
            out[d.key] = float(10.0 ** rng.uniform(d.lo, d.hi))
        else:
            out[d.key] = float(rng.uniform(d.lo, d.hi))
    return out, int(rng.integers(0, 2**31 - 1))


def sampled_keys(cfg, fixed=()) -> list[str]:
    """The keys of :data:`DISTRIBUTIONS` that configuration ``cfg`` has and ``fixed`` does
    not hold fixed."""
    have = {p.key for p in flatten(cfg)}
    return [d.key for d in DISTRIBUTIONS if d.key in have and d.key not in fixed]


def sample_overrides(seed: int, k: int, cfg, fixed=()) -> tuple[dict, int]:
    """``(overrides, run_seed)`` of sample ``k`` for a scenario configured as ``cfg`` (its
    fixed overrides applied): the :func:`sampled_keys` only, a log-factor times ``cfg``'s
    own value."""
    values, run_seed = draw(seed, k)
    base = {p.key: p.value for p in flatten(cfg)}
    kinds = {d.key: d.kind for d in DISTRIBUTIONS}
    out = {}
    for key in sampled_keys(cfg, fixed):
        out[key] = base[key] * values[key] if kinds[key] == "log-factor" else values[key]
    return out, run_seed


# ---- which scenarios ---------------------------------------------------------------------

@dataclass(frozen=True)
class Entry:
    """A scenario of the sweep: its name, how a worker finds it again (``ref``: a catalog
    name, ``("comparison", task, controller)``, or the :class:`Scenario` itself), and the
    fixed overrides that apply to it (values as its configuration holds them)."""

    name: str
    ref: Any
    scenario: Scenario
    fixed: dict


def _find(ref) -> Scenario:
    if isinstance(ref, Scenario):
        return ref
    if isinstance(ref, tuple):
        from forcelab import comparison

        return comparison.scenario(ref[1], ref[2])
    return catalog.get(ref)


def comparison_scenarios(task: str, controllers) -> list[tuple]:
    """``[(scenario, ref)]`` of ``task`` under each controller, from
    :func:`forcelab.comparison.scenario`; ``ValueError`` for an unknown task or controller,
    a pair the comparison does not support, or an installation without the module."""
    try:
        from forcelab import comparison
    except ImportError as exc:
        if getattr(exc, "name", "") not in ("forcelab.comparison", None):
            raise
        raise ValueError("--controllers needs forcelab.comparison, which this installation "
                         "lacks; name catalog scenarios instead (forcelab sweep "
                         "baseline/impedance-wall,baseline/parallel-force-wall "
                         "--samples N)") from None
    choice(task, comparison.task_names(), "task")
    out = []
    for c in controllers:
        choice(c, comparison.controller_names(), "controller")
        why = comparison.supported(task, c)
        if why:
            raise ValueError(f"{task}/{c}: {why}")
        out.append((comparison.scenario(task, c), ("comparison", task, c)))
    return out


def entries(scenarios, fixed: dict | None = None) -> list[Entry]:
    """The sweep's :class:`Entry` list from scenarios (:class:`Scenario` objects, catalog
    names, or ``(scenario, ref)`` pairs). Each fixed override applies to every scenario
    that has its key; a key none has, or a value one refuses, is a ``ValueError``."""
    fixed = dict(fixed or {})
    out, names = [], set()
    for item in scenarios:
        if isinstance(item, tuple):
            sc, ref = item
        elif isinstance(item, Scenario):
            sc = item
            try:
                ref = sc.name if catalog.get(sc.name) is sc else sc
            except ValueError:
                ref = sc
        else:
            sc, ref = catalog.get(item), item
        if sc.name in names:
            raise ValueError(f"scenario {sc.name!r} given twice")
        names.add(sc.name)
        have = {p.key for p in flatten(sc.config)}
        mine = {k: v for k, v in fixed.items() if k in have}
        cfg = sc.configure(mine)                     # bad values fail here, by name
        values = {p.key: p.value for p in flatten(cfg)}
        out.append(Entry(sc.name, ref, sc, {k: values[k] for k in mine}))
    if not out:
        raise ValueError("a Monte Carlo sweep needs at least one scenario")
    unused = [k for k in fixed if not any(k in e.fixed for e in out)]
    if unused:
        raise ValueError(f"no scenario of the sweep has the parameter {unused[0]!r} "
                         f"({', '.join(e.name for e in out)})")
    return out


# ---- points --------------------------------------------------------------------------------

@dataclass(frozen=True)
class Plan:
    """One point: sample ``sample`` of scenario ``name`` (``index`` in the sweep)."""

    index: int
    sample: int
    name: str
    run_seed: int
    overrides: dict


def plan(ents: list[Entry], samples: int, seed: int) -> list[Plan]:
    """Every point of the sweep, in index order (sample-major)."""
    out = []
    cfgs = [e.scenario.configure(e.fixed) for e in ents]
    for k in range(samples):
        for j, (e, cfg) in enumerate(zip(ents, cfgs)):
            over, run_seed = sample_overrides(seed, k, cfg, e.fixed)
            out.append(Plan(k * len(ents) + j, k, e.name, run_seed, over))
    return out


def _run(ref, fixed: dict, overrides: dict, run_seed: int) -> tuple:
    """A point, wherever it runs: ``(outcome, metrics, error, verdict)``: a finished run's
    outcome is its verdict's status and ``verdict`` its one-line text. The pre-run
    stability check's warning is not shown for a point (a random condition whose loop is
    short of margin is what the verdicts measure; on a dask worker it would print in
    Python's two-line form); the run is bitwise the same either way."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", StabilityWarning)
            result = _find(ref).run({**fixed, **overrides}, seed=run_seed)
    except SafeStop as exc:
        cause = getattr(exc, "cause", None)
        return "stopped", None, f"[{cause}] {exc}" if cause else str(exc), None
    except SimulationDiverged as exc:
        return "diverged", None, str(exc), None
    v = judge(result)
    return v.status, sweep_metrics(result), None, v.text()


def point_file(out, index: int) -> Path:
    """``out/points/<index>.json`` (zero-padded to five digits, so they list in order)."""
    return Path(out) / "points" / f"{index:05d}.json"


def _record(p: Plan, seed: int, fixed: dict, outcome=None, metrics=None, error=None,
            verdict=None) -> dict:
    rec = {"index": p.index, "scenario": p.name, "sample": p.sample, "seed": int(seed),
           "run_seed": p.run_seed, "fixed": fixed, "overrides": p.overrides}
    if outcome is not None:
        rec |= {"outcome": outcome, "error": error, "metrics": metrics, "verdict": verdict}
    return json.loads(json.dumps(rec, default=jsonable))   # as a file would hold it


def _text(rec: dict) -> str:
    return json.dumps(rec, indent=2, default=jsonable) + "\n"


@dataclass(frozen=True)
class Point:
    """A finished point: its plan, what happened (:data:`OUTCOMES`), its true-signal metrics
    (:func:`~forcelab.scenarios.sweeps.sweep_metrics`; ``None`` for a run that diverged or
    stopped) and, for a run that finished, its verdict's one-line text
    (``"degraded: overshoot 59 % (15.9 N on f_d 10 N)"``)."""

    index: int
    sample: int
    name: str
    run_seed: int
    overrides: dict
    outcome: str
    metrics: dict | None
    error: str | None = None
    verdict: str | None = None


@dataclass(frozen=True)
class MonteCarlo:
    """A sweep's result: the scenario names in order, its seed and size, the fixed
    overrides per scenario, the keys sampled per scenario, and every point."""

    names: list
    seed: int
    samples: int
    fixed: dict
    sampled: dict
    points: list


def _load(path: Path, expected: dict) -> dict:
    try:
        rec = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: not a readable sweep point ({exc}); delete it to rerun "
                         "that point") from None
    head = {k: rec.get(k) for k in expected}
    if head != expected or rec.get("outcome") not in OUTCOMES:
        raise ValueError(f"{path} is not this sweep's point {expected['index']} (scenario, "
                         "sample, seed or conditions differ): resume only with the same "
                         "scenarios, seed and --set values, or use another folder")
    return rec


def _manifest(ents, samples, seed) -> dict:
    return {"kind": "forcelab Monte Carlo sweep", "scenarios": [e.name for e in ents],
            "seed": int(seed), "samples": int(samples),
            "fixed": {e.name: e.fixed for e in ents},
            "distributions": [{"key": d.key, "distribution": d.text(), "unit": d.unit}
                              for d in DISTRIBUTIONS]}


def montecarlo(scenarios, samples: int, seed: int = 0, fixed: dict | None = None,
               client=None, out=None, resume: bool = False,
               progress: Callable | None = None) -> MonteCarlo:
    """Run each scenario under ``samples`` random conditions (:data:`DISTRIBUTIONS`).

    Parameters
    ----------
    scenarios : sequence
        :class:`Scenario` objects, catalog names, or ``(scenario, ref)`` pairs
        (:func:`comparison_scenarios`).
    samples : int
        Samples per scenario (>= 1).
    seed : int
        Sample ``k``'s conditions and noise seed come from ``default_rng([seed, k])``.
    fixed : dict, optional
        Overrides held fixed for every scenario that has the key; a fixed key is not sampled.
    client : dask.distributed.Client, optional
        ``None`` runs in this process (:func:`~forcelab.scenarios.sweeps.open_client` makes
        one).
    out : path, optional
        Folder: ``sweep.json`` (what the sweep is) and ``points/<index>.json`` as each point
        finishes. A folder that already holds points is refused unless ``resume``.
    resume : bool
        Run only the points whose files are missing (the others are read back and checked to
        be this sweep's).
    progress : callable ``(k, n)``, optional
        Finished points of all, counting those read back.
    """
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise ValueError(f"samples = {samples!r}: expected a whole number >= 1")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed = {seed!r}: expected a whole number >= 0")
    ents = entries(scenarios, fixed)
    by_name = {e.name: e for e in ents}
    todo = plan(ents, int(samples), int(seed))
    for p in todo:                     # every sample's values, before any work
        by_name[p.name].scenario.configure({**by_name[p.name].fixed, **p.overrides})
    records: dict[int, dict] = {}
    if out is not None:
        out = Path(out)
        pdir = out / "points"
        if not resume and pdir.is_dir() and any(pdir.glob("*.json")):
            raise ValueError(f"{out} already holds a sweep's points: resume it, or choose "
                             "another folder")
        manifest = _manifest(ents, samples, seed)
        mpath = out / "sweep.json"
        if resume and mpath.is_file():
            try:
                old = json.loads(mpath.read_text())
            except ValueError:
                old = {}
            if any(old.get(k) != manifest[k] for k in ("scenarios", "seed", "fixed")):
                raise ValueError(f"{out} holds another sweep (scenarios, seed or --set values "
                                 "differ): resume only the same sweep, or use another folder")
        pdir.mkdir(parents=True, exist_ok=True)
        atomic_write_text(mpath, _text(json.loads(json.dumps(manifest, default=jsonable))))
        for p in todo:
            f = point_file(out, p.index)
            if f.is_file():
                records[p.index] = _load(f, _record(p, seed, by_name[p.name].fixed))
    pending = [p for p in todo if p.index not in records]
    n_done = len(records)
    if progress is not None and n_done:
        progress(n_done, len(todo))

    def done(i, res):
        nonlocal n_done
        p = pending[i]
        rec = _record(p, seed, by_name[p.name].fixed, *res)
        records[p.index] = rec
        if out is not None:
            atomic_write_text(point_file(out, p.index), _text(rec))
        n_done += 1
        if progress is not None:
            progress(n_done, len(todo))

    args = [(by_name[p.name].ref, by_name[p.name].fixed, p.overrides, p.run_seed)
            for p in pending]
    run_points(_run, args, client, done)
    points = [Point(p.index, p.sample, p.name, p.run_seed, records[p.index]["overrides"],
                    records[p.index]["outcome"], records[p.index]["metrics"],
                    records[p.index]["error"], records[p.index].get("verdict"))
              for p in todo]
    sampled = {e.name: sampled_keys(e.scenario.configure(e.fixed), e.fixed) for e in ents}
    return MonteCarlo([e.name for e in ents], int(seed), int(samples),
                      {e.name: e.fixed for e in ents}, sampled, points)


# ---- statistics, tables, figure ------------------------------------------------------------

@dataclass(frozen=True)
class Stat:
    """One metric of one scenario over its finished runs (``n``: how many have it)."""

    name: str
    metric: str
    unit: str
    n: int
    median: float
    p90: float
    worst: float


def stats(values) -> tuple[float, float, float]:
    """``(median, 90th percentile, worst)`` of ``values``: numpy's linear-interpolation
    percentile (``numpy.percentile``'s default), worst the largest (every metric is an error
    or a cost, smaller is better); NaN each for no values."""
    v = np.asarray([x for x in values if x is not None], float)
    if v.size == 0:
        return math.nan, math.nan, math.nan
    return float(np.median(v)), float(np.percentile(v, 90)), float(np.max(v))


def metric_names(points) -> list[str]:
    """The metrics any point has, in :data:`METRIC_UNITS` order, unknown ones after."""
    have = {k for p in points if p.metrics for k in p.metrics}
    return [k for k in METRIC_UNITS if k in have] + sorted(have - set(METRIC_UNITS))


def summarize(mc: MonteCarlo) -> tuple[list[tuple], list[Stat]]:
    """``(rates, stats)``: per scenario ``(name, runs, diverged, stopped, unsafe, degraded,
    failure rate, degraded rate)`` where the failure rate [%] counts the diverged, stopped
    and unsafe runs (:data:`FAILED`) and the degraded rate [%] the degraded ones, and one
    :class:`Stat` per scenario and metric over its finished runs (ok, degraded or unsafe)."""
    rates, out = [], []
    keys = metric_names(mc.points)
    for name in mc.names:
        mine = [p for p in mc.points if p.name == name]
        n = {o: sum(p.outcome == o for p in mine) for o in OUTCOMES}
        failed = sum(n[o] for o in FAILED)
        rates.append((name, len(mine), n["diverged"], n["stopped"], n["unsafe"],
                      n["degraded"], 100.0 * failed / len(mine),
                      100.0 * n["degraded"] / len(mine)))
        for key in keys:
            vals = [p.metrics[key] for p in mine if p.metrics and key in p.metrics]
            out.append(Stat(name, key, METRIC_UNITS.get(key, ""), len(vals), *stats(vals)))
    return rates, out


RATE_HEADER = ["scenario", "runs", "diverged", "stopped safely", "unsafe", "degraded",
               "failure rate [%]", "degraded rate [%]"]
STAT_HEADER = ["scenario", "metric", "unit", "n", "median", "p90", "worst"]


def preamble(mc: MonteCarlo) -> str:
    """The Markdown that states what was sampled, how, and with which seed."""
    lines = [(f"# Monte Carlo sweep: {len(mc.names)} scenario(s) × {mc.samples} samples, "
              f"seed {mc.seed}\n"),
             (f"Sample k draws its conditions and noise seed from "
              f"`numpy.random.default_rng([{mc.seed}, k])` (every scenario meets the same "
              "conditions). Metrics are from true signals; median and p90 are numpy's "
              "(linear interpolation); worst is the largest. A run that finished is judged "
              "ok, degraded or unsafe (forcelab.verdicts: overshoot, windup, contact "
              "losses, lag, limit violations; docs/verdicts.md). A run that diverged, "
              "stopped safely or is unsafe counts as a failure; one that diverged or "
              "stopped has no metrics.\n"),
             "| key | distribution | unit | what |", "|---|---|---|---|"]
    lines += [f"| {d.key} | {d.text()} | {d.unit} | {d.why} |" for d in DISTRIBUTIONS]
    lines.append("")
    for name in mc.names:
        s = ", ".join(mc.sampled[name]) or "none"
        f = ", ".join(f"{k} = {v!r}" for k, v in mc.fixed[name].items())
        lines.append(f"- `{name}` samples: {s}" + (f"; fixed: {f}" if f else ""))
    return "\n".join(lines) + "\n\n"


def write_report(mc: MonteCarlo, out, plot_it: bool = True) -> dict[str, Path]:
    """``summary.md``/``summary.csv`` (failure rates and the statistics), ``samples.md``/
    ``samples.csv`` (one row per point) and, with ``plot_it``, ``montecarlo.png`` in ``out``.
    Nothing in them depends on when or where the sweep ran."""
    from forcelab.report.tables import markdown_table

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rates, st = summarize(mc)
    stat_rows = [[s.name, s.metric, s.unit, s.n, s.median, s.p90, s.worst] for s in st]
    keys = metric_names(mc.points)
    sampled = [d for d in DISTRIBUTIONS if any(d.key in v for v in mc.sampled.values())]
    s_head = (["index", "scenario", "sample", "run_seed"]
              + [with_unit(d.key, d.unit) for d in sampled] + ["outcome"]
              + [with_unit(k, METRIC_UNITS.get(k, "")) for k in keys] + ["error", "verdict"])
    s_rows = [[p.index, p.name, p.sample, p.run_seed]
              + [p.overrides.get(d.key, "") for d in sampled] + [p.outcome]
              + [(p.metrics or {}).get(k, "") for k in keys] + [p.error or "", p.verdict or ""]
              for p in mc.points]
    summary_md = (preamble(mc) + "## Failures\n\n" + markdown_table(RATE_HEADER, rates)
                  + "\n## Metrics over the runs that finished (ok, degraded or unsafe)\n\n"
                  + markdown_table(STAT_HEADER, stat_rows))
    rate_of = {r[0]: list(r) for r in rates}
    csv_rows = [rate_of[s.name] + row[1:] for s, row in zip(st, stat_rows)]
    csv_rows += [rate_of[n] + [""] * 6 for n in mc.names if not any(s.name == n for s in st)]
    files = {"summary.csv": _csv(["scenario", "runs", "diverged", "stopped", "unsafe",
                                  "degraded", "failure_rate [%]", "degraded_rate [%]",
                                  "metric", "unit", "n", "median", "p90", "worst"], csv_rows),
             "summary.md": summary_md,
             "samples.csv": _csv(s_head, s_rows),
             "samples.md": preamble(mc) + markdown_table(s_head, s_rows)}
    atomic_write_all([(out / k, text_writer(v)) for k, v in files.items()])
    paths = {k: out / k for k in files}
    if plot_it:
        paths["montecarlo.png"] = plot(mc, out / "montecarlo.png")
    return paths


def _csv(header, rows) -> str:
    import csv
    import io

    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def plot(mc: MonteCarlo, path, title: str | None = None) -> Path:
    """Box plots: one panel per metric, one box per scenario (its finished runs; whiskers
    1.5 IQR, the other runs as points) in its method's colour, the failure rate (diverged,
    stopped or unsafe) and the degraded rate in each label."""
    from forcelab.sim.plot import method_colour, new_figure, save_figure

    keys = metric_names(mc.points)
    rates = {r[0]: (r[6], r[7]) for r in summarize(mc)[0]}
    ncols = min(3, max(1, len(keys)))
    nrows = max(1, -(-len(keys) // ncols))
    fig, axs = new_figure(nrows, ncols, figsize=(4.4 * ncols, 3.2 * nrows), squeeze=False)
    labels = [f"{n.rsplit('/', 1)[-1]}\n({rates[n][0]:.0f} % failed, "
              f"{rates[n][1]:.0f} % degraded)" for n in mc.names]
    for a, key in zip(axs.flat, keys):
        data = [[p.metrics[key] for p in mc.points
                 if p.name == n and p.metrics and key in p.metrics] for n in mc.names]
        boxes = a.boxplot([d if d else [math.nan] for d in data], tick_labels=labels,
                          patch_artist=True)
        for box, n in zip(boxes["boxes"], mc.names):
            box.set(facecolor=method_colour(n.rsplit("/", 1)[-1]), alpha=0.6)
        a.set_ylabel(with_unit(key, METRIC_UNITS.get(key, "")), fontsize=8)
        a.tick_params(axis="x", labelsize=7)
        v = [x for d in data for x in d]
        if v and min(v) > 0 and max(v) > 30 * min(v):
            a.set_yscale("log")
    for a in list(axs.flat)[len(keys):]:
        a.set_visible(False)
    return save_figure(fig, path, title or f"Monte Carlo: {mc.samples} samples, "
                                           f"seed {mc.seed}")
