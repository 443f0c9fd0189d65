"""Paper A's reproduction: Figs. 3, 4, 6, 7, Tables 1 and 2, estimation errors, transition.

Every error is computed from the plant's true signals (``metrics.task_errors``); the force
estimates are graded against the true ``f_contact``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from forcelab.metrics import iae, max_abs, rms, task_errors
from forcelab.report.claims import (
    FAILS,
    HOLDS,
    IMPROVED,
    Claim,
    above,
    at_most,
    below,
    increasing,
    write_claims,
)
from forcelab.report.conditions import Key, RunCache, write_conditions
from forcelab.report.departures import write_departures
from forcelab.report.figures import method_colour, new_figure, plot_run, save_figure
from forcelab.report.identification import HEADER as ID_HEADER, Entry, identification_row
from forcelab.report.tables import markdown_table, write_table
from forcelab.scenario import Group
from forcelab.sim.simulate import SimulationDiverged
from forcelab.studies.du_zhu import departures
from forcelab.studies.du_zhu.scenarios import SCENARIOS, scenario_name

# Table 1 of the paper (2-DOF); the metric is not stated. Table 2 (3-DOF) is empty there.
PAPER_TABLE1 = {"position": {"method1": 0.8932, "method2": 0.6271, "observer": 1.5214},
                "force": {"method1": 1.5543, "method2": 0.3946, "observer": 5.5298}}
COLUMNS = ("method1", "method2", "observer", "method1-improved", "method2-improved")
LABELS = {"method1": "Method 1", "method2": "Method 2", "observer": "Reference [15]",
          "method1-improved": "Method 1 improved", "method2-improved": "Method 2 improved"}
FIGS = {"fig3": ("2dof", "method1"), "fig4": ("3dof", "method1"),
        "fig6": ("2dof", "method2"), "fig7": ("3dof", "method2")}


def errors(result, t_to: float = 10.0) -> dict:
    """IAE over ``[0, t_to]`` and RMS of the true position/force errors and of ``f̂ − f``."""
    t = result.t
    e_x, e_f = task_errors(result)
    fa = result.meta["force_axes"]
    e_est = result.f_est[:, fa] - result.f_contact[:, fa]
    late = t >= 1.0
    return {"iae_position": iae(t, e_x, 0.0, t_to), "rms_position": rms(e_x),
            "iae_force": iae(t, e_f, 0.0, t_to), "rms_force": rms(e_f),
            "rms_position_after_1s": rms(e_x[late]), "rms_force_after_1s": rms(e_f[late]),
            "max_position_after_1s": max_abs(e_x[late]), "max_force_after_1s": max_abs(e_f[late]),
            "rms_estimate": rms(e_est), "rms_estimate_after_1s": rms(e_est[late]),
            "max_estimate_after_1s": max_abs(e_est[late])}


def _err(key: str):
    return lambda r, cfg: errors(r)[key]


#: Headline runs for the three-condition table: the force-informed estimates (the faithful
#: soft sensors do not estimate the force under any condition, see docs/du-zhu.md).
KEYS = tuple(Key(scenario_name(m, arm), {
    "RMS force error after 1 s": (_err("rms_force_after_1s"), "N", ""),
    "RMS estimate error after 1 s": (_err("rms_estimate_after_1s"), "N", "")})
    for arm in ("2dof", "3dof") for m in ("observer", "method1-improved", "method2-improved"))


DOC = "docs/du-zhu.md#the-claims"
TRANSITION = "du-zhu/transition-2dof"


def _ranked(key: str, labels=("Method 2", "Method 1", "Ref. [15]")):
    """``{label: errors(r)[key]}`` of runs given in the claimed order, best first."""
    return lambda results: {lab: errors(r)[key] for lab, r in zip(labels, results)}


def _ordering_claim(arm: str, quantity: str, unit: str) -> Claim:
    table = "Table 1" if arm == "2dof" else "Table 2 (empty in the paper; Table 1's order)"
    return Claim(
        f"A-order-{quantity}-{arm}",
        f"{table}, {arm}: {quantity} error Method 2 < Method 1 < Ref. [15] (IAE 0-10 s, "
        "our reading of the unstated metric)",
        "M2 0.6271 < M1 0.8932 < [15] 1.5214" if (arm, quantity) == ("2dof", "position")
        else "M2 0.3946 < M1 1.5543 < [15] 5.5298" if arm == "2dof" else "M2 < M1 < [15]",
        f"{unit} s", tuple(scenario_name(m, arm) for m in ("method2", "method1", "observer")),
        _ranked(f"iae_{quantity}"), increasing,
        improved=tuple(scenario_name(m, arm)
                       for m in ("method2-improved", "method1-improved", "observer")),
        doc=DOC, expected=FAILS)


def _observer_start_ratio(results) -> dict:
    """RMS of the observer's true estimation error over 0–0.5 s over its RMS after 1 s."""
    out = {}
    for arm, r in zip(("2-DOF", "3-DOF"), results):
        fa = r.meta["force_axes"]
        e = (r.f_est[:, fa] - r.f_contact[:, fa])[:, 0]
        out[arm] = rms(e[r.t <= 0.5]) / rms(e[r.t >= 1.0])
    return out


def contact_transient(r) -> dict:
    """First contact [s], peak force in the 0.5 s after it, its overshoot over ``f_d`` and
    the RMS force error after contact [N] (true force; NaN without contact)."""
    f, fd, t = r.f_contact[:, 0], r.f_des[:, 0], r.t
    hit = np.nonzero(f > 0)[0]
    if hit.size == 0:
        return dict.fromkeys(("t_contact", "peak", "overshoot", "rms_after", "f_d"), float("nan"))
    k0 = hit[0]
    win = slice(k0, min(k0 + round(0.5 / (t[1] - t[0])), f.size))
    return {"t_contact": float(t[k0]), "peak": float(f[win].max()),
            "overshoot": float((f[win] - fd[win]).max()), "rms_after": float(rms(f[k0:] - fd[k0:])),
            "f_d": float(np.abs(fd[win]).max())}


def _transition(method: str):
    return (TRANSITION, {"transition.method": method})


def _peak_over_fd(results) -> float:
    c = contact_transient(results[0])
    return c["peak"] / c["f_d"]


def _overshoot_over_fd(results) -> float:
    c = contact_transient(results[0])
    return c["overshoot"] / c["f_d"]


_METHODS = tuple((m, arm) for arm in ("2dof", "3dof") for m in ("method1", "method2"))


def _per_method(fn):
    """``{"M1 2dof": fn(errors), ...}`` of Methods 1 and 2 on both arms, in ``_METHODS``."""
    return lambda results: {f"M{m[-1]} {arm}": fn(errors(r))
                            for (m, arm), r in zip(_METHODS, results)}


#: Paper A's claims (SPEC.md, docs/du-zhu.md "The claims"), judged on true signals.
CLAIMS = (
    _ordering_claim("2dof", "position", "m"), _ordering_claim("2dof", "force", "N"),
    _ordering_claim("3dof", "position", "m"), _ordering_claim("3dof", "force", "N"),
    Claim("A-position-tracking", "Methods 1 and 2 track the position: bounded and shrinking "
          "(our reading: the RMS error after 1 s below the RMS over 0–10 s)", "bounded, → 0",
          "after 1 s / 0–10 s", tuple(scenario_name(m, arm) for m, arm in _METHODS),
          _per_method(lambda e: e["rms_position_after_1s"] / e["rms_position"]), below(1.0),
          improved=tuple(scenario_name(m + "-improved", arm) for m, arm in _METHODS), doc=DOC,
          expected=IMPROVED),
    Claim("A-force-tracking", "Methods 1 and 2 regulate the contact force (our reading: RMS "
          "of the true force error after 1 s below 0.5 N, a quarter of f_d's 2 N peak)",
          "regulated", "N", tuple(scenario_name(m, arm) for m, arm in _METHODS),
          _per_method(lambda e: e["rms_force_after_1s"]), below(0.5),
          improved=tuple(scenario_name(m + "-improved", arm) for m, arm in _METHODS), doc=DOC,
          expected=IMPROVED),
    Claim("A-observer-start", "The observer's force-estimation error is large in the first "
          "0.5 s (our reading: its RMS there is over twice its RMS after 1 s)", "large",
          "ratio", (scenario_name("observer", "2dof"), scenario_name("observer", "3dof")),
          _observer_start_ratio, above(2.0), doc=DOC),
    Claim("A-impact-method1", "Method 1 causes an impact force on the free-space → contact "
          "transition (§3.1.2; our reading: its peak in the first 0.5 s of contact exceeds "
          "twice f_d)", "impact", "peak / f_d", (_transition("method1"),), _peak_over_fd,
          above(2.0), doc=DOC),
    Claim("A-smooth-method2", "Method 2 makes the transition smoothly (§3.2.3; our reading: "
          "overshoot over f_d within half of f_d)", "smooth", "overshoot / f_d",
          (_transition("method2"),), _overshoot_over_fd, at_most(0.5),
          improved=(_transition("method2-improved"),), doc=DOC, expected=IMPROVED),
)


def run_all(progress=None, overrides=None, plant: str = "model") -> dict:
    """``{(arm, method): SimResult}`` for both arms and every method."""
    return {(arm, m): SCENARIOS[scenario_name(m, arm)].run(overrides, plant, progress=progress)
            for arm in ("2dof", "3dof") for m in COLUMNS}


def table_rows(results, arm: str) -> list:
    rows = []
    errs = {m: errors(results[(arm, m)]) for m in COLUMNS}
    for quantity, unit in (("position", "m"), ("force", "N")):
        for metric, label in (("iae", f"IAE 0-10 s [{unit} s]"), ("rms", f"RMS [{unit}]")):
            row = [quantity, label] + [errs[m][f"{metric}_{quantity}"] for m in COLUMNS]
            paper = PAPER_TABLE1[quantity] if arm == "2dof" else {}
            row += [paper.get(m, "n/a") for m in ("method1", "method2", "observer")]
            rows.append(row)
    return rows


def _ordering(results, arm) -> list:
    """The claimed ordering, on IAE over 0–10 s and on the RMS after the first second."""
    out = []
    for quantity in ("position", "force"):
        for triple in (("method2", "method1", "observer"),
                       ("method2-improved", "method1-improved", "observer")):
            for metric, key in (("IAE 0-10 s", f"iae_{quantity}"),
                                ("RMS after 1 s", f"rms_{quantity}_after_1s")):
                v = [errors(results[(arm, m)])[key] for m in triple]
                verdict = HOLDS if increasing(dict(zip(triple, v))) else FAILS
                out.append([arm, quantity, metric, " < ".join(LABELS[m] for m in triple),
                            verdict] + v)
    return out


def figure(results, arm, method, path, title) -> Path:
    """Force and position tracking: soft sensor (faithful, improved) vs observer."""
    runs = [(method, "-"), (method + "-improved", "-"), ("observer", "-")]
    r0 = results[(arm, method)]
    motion, force = r0.meta["motion_axes"], r0.meta["force_axes"]
    names = "xyz"
    fig, ax = new_figure(len(motion) + 2, 1, figsize=(8, 3 + 2.2 * (len(motion) + 2)),
                         sharex=True)
    t = r0.t
    for i, j in enumerate(motion):
        ax[i].plot(t, r0.x_des[:, j], "k--", lw=1, label="desired")
        for m, _ in runs:
            ax[i].plot(t, results[(arm, m)].x[:, j], lw=1, label=LABELS[m],
                       color=method_colour(m))
        ax[i].set_ylabel(f"{names[j]} [m]")
    fj = force[0]
    a = ax[len(motion)]
    a.plot(t, r0.f_des[:, fj], "k--", lw=1, label="desired")
    for m, _ in runs:
        a.plot(t, results[(arm, m)].f_contact[:, fj], lw=1, label=f"{LABELS[m]} (true)",
               color=method_colour(m))
    a.set_ylabel(f"f_{names[fj]} true [N]")
    a.set_ylim(-0.5, 5.0)
    b = ax[len(motion) + 1]
    for m, _ in runs:
        r = results[(arm, m)]
        b.plot(t, r.f_est[:, fj] - r.f_contact[:, fj], lw=1, label=LABELS[m],
               color=method_colour(m))
    b.set_ylabel("f_est − f_true [N]")
    b.set_ylim(-5.0, 5.0)
    b.set_xlabel("time [s]")
    return save_figure(fig, path, title)


def transition_rows(runs: RunCache, plant: str = "model") -> list:
    """Free space → wall: first-contact time, peak force, overshoot over ``f_d``."""
    rows = []
    for m in COLUMNS:
        c = contact_transient(runs(_transition(m), plant))
        if c["t_contact"] != c["t_contact"]:
            rows.append([LABELS[m], "no contact", float("nan"), float("nan"), float("nan")])
            continue
        rows.append([LABELS[m], c["t_contact"], c["peak"], c["overshoot"], c["rms_after"]])
    return rows


def observer_bandwidth_rows(bandwidths=(20.0, 50.0, 400.0), progress=None,
                           plant: str = "model") -> list:
    """Sensitivity of the baseline to its gain ``l``: a diverging run is reported as such."""
    rows = []
    for arm in ("2dof", "3dof"):
        for bw in bandwidths:
            try:
                e = errors(SCENARIOS[f"du-zhu/observer-{arm}"].run(
                    {"controller.bandwidth": bw}, plant, progress=progress))
                rows.append([arm, bw, e["iae_force"], e["rms_force"], e["rms_estimate_after_1s"],
                             "completed"])
            except SimulationDiverged as exc:
                rows.append([arm, bw, float("nan"), float("nan"), float("nan"),
                             f"diverged at t = {exc.t:.2f} s"])
    return rows


#: The identification table's rows (``docs/identification.md``): the methods whose soft
#: sensor learns from a model (the improved variants' momentum-observer teacher), told every
#: mass 10 % low, against their run on the model identified on the true plant.
IDENTIFIED = ("du-zhu/method1-2dof-improved", "du-zhu/method2-2dof-improved")
TOLD_10 = {"nominal.mass_scale": 1.0 / 1.1}


def _force_iae(result) -> float:
    e_f = task_errors(result)[1]
    return iae(result.t, e_f)


def reproduce(out_dir, progress=None, plant: str = "model") -> str:
    out = Path(out_dir)
    write_departures(out, departures.DOC, departures.DEPARTURES)
    results = run_all(progress, plant=plant)
    for (arm, m), r in results.items():
        d = out / f"{m}-{arm}"
        r.save(d)
        plot_run(r, d / "run.png")
    for fig, (arm, m) in FIGS.items():
        figure(results, arm, m, out / f"{fig}.png",
               f"{fig}: {LABELS[m]} vs the observer, {arm} (true force solid)")
    header = ["error", "metric"] + [LABELS[m] for m in COLUMNS] + [
        "paper Method 1", "paper Method 2", "paper Reference [15]"]
    md = []
    for arm, stem in (("2dof", "table1"), ("3dof", "table2")):
        rows = table_rows(results, arm)
        write_table(out / stem, header, rows)
        md.append(f"### {stem} ({arm})\n\n" + markdown_table(header, rows))
    est_header = ["arm", "estimator", "RMS f_est−f [N]", "RMS after 1 s [N]",
                  "max after 1 s [N]", "RMS force error after 1 s [N]",
                  "max force error after 1 s [N]", "max position error after 1 s [m]"]
    est_rows = []
    for arm in ("2dof", "3dof"):
        for m in COLUMNS:
            e = errors(results[(arm, m)])
            est_rows.append([arm, LABELS[m], e["rms_estimate"], e["rms_estimate_after_1s"],
                             e["max_estimate_after_1s"], e["rms_force_after_1s"],
                             e["max_force_after_1s"], e["max_position_after_1s"]])
    write_table(out / "estimation_error", est_header, est_rows)
    md.append("### force-estimation error (true signals)\n\n" + markdown_table(est_header, est_rows))
    ord_header = ["arm", "error", "metric", "claimed ordering", "measured", "a", "b", "c"]
    ord_rows = _ordering(results, "2dof") + _ordering(results, "3dof")
    write_table(out / "ordering", ord_header, ord_rows)
    md.append("### Table 1 ordering on true signals\n\n" + markdown_table(ord_header, ord_rows))
    tr_header = ["method", "first contact [s]", "peak force 0.5 s [N]",
                 "max overshoot over f_d [N]", "RMS force error after contact [N]"]
    runs = RunCache(SCENARIOS, progress,
                    {(scenario_name(m, arm), plant): r for (arm, m), r in results.items()})
    tr_rows = transition_rows(runs, plant)
    write_table(out / "transition", tr_header, tr_rows)
    md.append("### free space → contact (transition-2dof)\n\n" + markdown_table(tr_header, tr_rows))
    bw_header = ["arm", "observer l [1/s]", "IAE force [N s]", "RMS force [N]",
                 "RMS f_est−f after 1 s [N]", "run"]
    bw_rows = observer_bandwidth_rows(progress=progress, plant=plant)
    write_table(out / "observer_bandwidth", bw_header, bw_rows)
    md.append("### baseline observer gain sensitivity\n\n" + markdown_table(bw_header, bw_rows))
    id_rows = [identification_row(Entry(SCENARIOS[n], TOLD_10, {"nominal.mass_scale": 1.0},
                                        _force_iae, "force IAE [N s]"), plant, progress)
               for n in IDENTIFIED]
    write_table(out / "identification", ID_HEADER, id_rows)
    md.append("### told masses 10 % low: told, identified and exact model (true signals)\n\n"
              + markdown_table(ID_HEADER, id_rows))
    md.append("### Four conditions (true signals)\n\n"
              + write_conditions(out, KEYS, runs, plant))
    md.append("### the paper's claims (true signals)\n\n" + write_claims(out, CLAIMS, runs, plant))
    return "\n".join(md)


GROUP = Group("du-zhu", "Paper A: soft-sensor hybrid and impedance control, Tables 1-2", reproduce,
              CLAIMS, cost=1.93)
