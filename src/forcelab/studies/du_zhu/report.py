"""Paper A's reproduction: Figs. 3, 4, 6, 7, Tables 1 and 2, estimation errors, transition.

Every error is computed from the plant's true signals (``metrics.task_errors``); the force
estimates are graded against the true ``f_contact``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from forcelab.metrics import iae, max_abs, rms, task_errors
from forcelab.report.conditions import HEADER as CONDITIONS_HEADER
from forcelab.report.conditions import Key, conditions_table
from forcelab.report.figures import new_figure, plot_run, save_figure
from forcelab.report.tables import markdown_table, write_table
from forcelab.scenario import Group
from forcelab.sim.simulate import SimulationDiverged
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
                holds = v[0] < v[1] < v[2]
                out.append([arm, quantity, metric, " < ".join(LABELS[m] for m in triple),
                            "holds" if holds else "does not hold"] + v)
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
            ax[i].plot(t, results[(arm, m)].x[:, j], lw=1, label=LABELS[m])
        ax[i].set_ylabel(f"{names[j]} [m]")
    fj = force[0]
    a = ax[len(motion)]
    a.plot(t, r0.f_des[:, fj], "k--", lw=1, label="desired")
    for m, _ in runs:
        a.plot(t, results[(arm, m)].f_contact[:, fj], lw=1, label=f"{LABELS[m]} (true)")
    a.set_ylabel(f"f_{names[fj]} true [N]")
    a.set_ylim(-0.5, 5.0)
    b = ax[len(motion) + 1]
    for m, _ in runs:
        r = results[(arm, m)]
        b.plot(t, r.f_est[:, fj] - r.f_contact[:, fj], lw=1, label=LABELS[m])
    b.set_ylabel("f_est − f_true [N]")
    b.set_ylim(-5.0, 5.0)
    b.set_xlabel("time [s]")
    return save_figure(fig, path, title)


def transition_rows(progress=None, plant: str = "model") -> list:
    """Free space → wall: first-contact time, peak force, overshoot over ``f_d``."""
    rows = []
    for m in COLUMNS:
        r = SCENARIOS["du-zhu/transition-2dof"].run({"transition.method": m}, plant,
                                                    progress=progress)
        f, fd, t = r.f_contact[:, 0], r.f_des[:, 0], r.t
        hit = np.nonzero(f > 0)[0]
        if hit.size == 0:
            rows.append([LABELS[m], "no contact", float("nan"), float("nan"), float("nan")])
            continue
        k0 = hit[0]
        win = slice(k0, min(k0 + 500, f.size))  # 0.5 s after first contact
        rows.append([LABELS[m], float(t[k0]), float(f[win].max()),
                     float((f[win] - fd[win]).max()), float(rms(f[k0:] - fd[k0:]))])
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


def reproduce(out_dir, progress=None, plant: str = "model") -> str:
    out = Path(out_dir)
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
    tr_rows = transition_rows(progress, plant)
    write_table(out / "transition", tr_header, tr_rows)
    md.append("### free space → contact (transition-2dof)\n\n" + markdown_table(tr_header, tr_rows))
    bw_header = ["arm", "observer l [1/s]", "IAE force [N s]", "RMS force [N]",
                 "RMS f_est−f after 1 s [N]", "run"]
    bw_rows = observer_bandwidth_rows(progress=progress, plant=plant)
    write_table(out / "observer_bandwidth", bw_header, bw_rows)
    md.append("### baseline observer gain sensitivity\n\n" + markdown_table(bw_header, bw_rows))
    known = {(scenario_name(m, arm), plant): r for (arm, m), r in results.items()}
    cond = conditions_table(KEYS, SCENARIOS, progress, plant, known)
    write_table(out / "conditions", CONDITIONS_HEADER, cond)
    md.append("### three conditions (true signals)\n\n" + markdown_table(CONDITIONS_HEADER, cond))
    return "\n".join(md)


GROUP = Group("du-zhu", "Paper A: soft-sensor hybrid and impedance control, Tables 1-2", reproduce)
