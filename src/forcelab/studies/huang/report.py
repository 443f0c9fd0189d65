"""Paper D (``huang``) metrics, figures (Figs. 4–15) and tables, all from true signals."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import numpy as np

from forcelab.environments.human import subjects
from forcelab.report.claims import IMPROVED, Claim, above, below, write_claims
from forcelab.report.conditions import Key, RunCache, write_conditions
from forcelab.report.departures import write_departures
from forcelab.report.figures import new_figure, save_figure
from forcelab.report.tables import markdown_table, write_table
from forcelab.scenario import Group
from forcelab.studies.huang import departures
from forcelab.studies.huang.scenarios import SCENARIOS, human_config, subject_of

SUBJECT_SCENARIOS = ("huang/subject-1", "huang/subject-2", "huang/subject-3")
ABLATIONS = ("huang/ablation-plain-tracking", "huang/ablation-no-dob",
             "huang/ablation-published-tracking", "huang/ablation-no-nominal-init")
#: The task whose intended motion crosses k_c (scenarios.constraint_task), as published.
CONSTRAINT_SCENARIOS = ("huang/constraint",)


def true_stiffness(cfg, t) -> np.ndarray:
    """The subject's true ``K_h(t)`` [N/m] from the scenario configuration."""
    k = subject_of(cfg.environment).stiffness_schedule()
    return np.array([k.value(ti) for ti in np.atleast_1d(t)])


def shaped_reference(result) -> np.ndarray:
    """The shaped (and Bézier-fitted) reference ``x_r*`` the controller tracked, (T, 2)."""
    return np.c_[result["diag/x_r1"], result["diag/x_r2"]]


def _rms(a, mask):
    return float(np.sqrt(np.mean(np.sum(np.atleast_2d(a.T).T[mask] ** 2, axis=-1))))


def metrics(result, cfg) -> dict:
    """Interaction force, tracking, stiffness and constraint figures of one run.

    ``e = q_true − x_r*`` (true joint angles against the shaped reference); the force is
    the true ``f_contact``; the stiffness error compares ``σ̂`` with the true ``K_h(t)``.
    """
    t = result.t
    T = t[-1]
    f = result.f_contact
    e = result.q - shaped_reference(result)
    first, last = t < 5.0, t > T - 5.0
    k_true = true_stiffness(cfg, t)
    sig = result["diag/sigma_hat"]
    rel = np.abs(sig - k_true) / k_true
    env = cfg.environment
    braced = (t > env.t_stiffen + 4.0) & (t < env.t_relax)
    k_c = np.asarray(cfg.controller.k_c)
    margin = np.min(k_c - np.abs(result.q), axis=1)
    return {
        "rms_force_first5": _rms(f, first), "rms_force_last5": _rms(f, last),
        "rms_force_1to5": _rms(f, (t >= 1.0) & (t < 5.0)),
        "peak_force_first1": float(np.max(np.linalg.norm(f[t < 1.0], axis=1))),
        "rms_error_first5": _rms(e, first), "rms_error_last10": _rms(e, t > T - 10.0),
        "rms_error_10to20": _rms(e, (t >= 10.0) & (t < 20.0)),
        "max_error_after5": float(np.max(np.linalg.norm(e[t >= 5.0], axis=1))),
        "max_error": float(np.max(np.linalg.norm(e, axis=1))),
        "max_error_first2": float(np.max(np.linalg.norm(e[t < 2.0], axis=1))),
        "max_error_last10": float(np.max(np.linalg.norm(e[t > T - 10.0], axis=1))),
        "final_error": _rms(e, last),
        "stiffness_rel_err_last5": float(np.mean(rel[last])),
        "stiffness_rel_err_braced": float(np.mean(rel[braced])) if braced.any() else np.nan,
        "stiffness_last5": float(np.mean(sig[last])), "stiffness_true_last5": float(np.mean(k_true[last])),
        "stiffness_braced": float(np.mean(sig[braced])) if braced.any() else np.nan,
        "stiffness_true_braced": float(np.mean(k_true[braced])) if braced.any() else np.nan,
        "violations": int(np.sum(margin <= 0.0)), "min_margin": float(np.min(margin)),
        "wall_s": float(result.meta.get("wall_time_s", np.nan)),
    }


def plot_subject(result, cfg, path, title) -> Path:
    """Figs. 4–7 (and 8–11, 12–15) for one subject: tracking, error, stiffness, force."""
    t = result.t
    xr = shaped_reference(result)
    sub = subject_of(cfg.environment)
    qh = np.array([[s.value(ti) for s in sub.intention_signals(cfg.task.center)] for ti in t])
    w = 2 * np.pi / sub.period
    qd = np.array(cfg.task.center) + np.outer(np.sin(w * t), cfg.task.amplitude)
    fig, ax = new_figure(5, 1, figsize=(8, 13), sharex=True)
    for j, a in enumerate(ax[:2]):
        a.plot(t, result.q[:, j], label=f"q{j + 1} true")
        a.plot(t, xr[:, j], "--", label="x_r* (shaped)")
        a.plot(t, qd[:, j], ":", label="x_d (robot)")
        a.plot(t, qh[:, j], "-.", alpha=0.6, label="human intention")
        a.set_ylabel(f"q{j + 1} [rad]")
    ax[2].plot(t, result.q - xr)
    ax[2].set_ylabel("q − x_r* [rad]")
    ax[2].legend(["e1", "e2"], fontsize=7)
    ax[3].plot(t, result["diag/sigma_hat"], label="estimate σ̂")
    ax[3].plot(t, true_stiffness(cfg, t), "--", label="true K_h")
    ax[3].set_ylabel("stiffness [N/m]")
    ax[4].plot(t, np.linalg.norm(result.f_contact, axis=1), label="|f| true")
    ax[4].set_ylabel("interaction force [N]")
    ax[4].set_xlabel("time [s]")
    return save_figure(fig, path, title, dpi=100)


HEADER = ["scenario", "RMS |f| 0-5 s [N]", "RMS |f| last 5 s [N]", "ratio",
          "peak |f| 0-1 s [N]", "RMS |f| 1-5 s [N]", "ratio to 1-5 s",
          "RMS e 0-5 s [rad]", "RMS e 10-20 s [rad]", "RMS e last 10 s [rad]", "final e (RMS last 5 s) [rad]",
          "max e after 5 s [rad]", "σ̂/K_h braced", "σ̂/K_h last 5 s",
          "rel. stiffness err last 5 s", "violations", "min margin [rad]", "wall [s]"]


def row(name, m) -> list:
    return [name, m["rms_force_first5"], m["rms_force_last5"],
            m["rms_force_last5"] / m["rms_force_first5"], m["peak_force_first1"],
            m["rms_force_1to5"], m["rms_force_last5"] / m["rms_force_1to5"], m["rms_error_first5"],
            m["rms_error_10to20"], m["rms_error_last10"], m["final_error"], m["max_error_after5"],
            f"{m['stiffness_braced']:.0f}/{m['stiffness_true_braced']:.0f}",
            f"{m['stiffness_last5']:.0f}/{m['stiffness_true_last5']:.0f}",
            m["stiffness_rel_err_last5"], m["violations"], m["min_margin"], m["wall_s"]]


def _m(key: str):
    return lambda r, cfg: metrics(r, cfg)[key]


def _force_ratio(r, cfg) -> float:
    m = metrics(r, cfg)
    return m["rms_force_last5"] / m["rms_force_first5"]


#: Headline runs for the three-condition table.
KEYS = tuple(Key(name, {
    "RMS |f| last 5 s / first 5 s": (_force_ratio, "", "decreases"),
    "final tracking error (RMS last 5 s)": (_m("final_error"), "rad", "converges"),
    "stiffness relative error, last 5 s": (_m("stiffness_rel_err_last5"), "", "converges")})
    for name in ("huang/subject-1", "huang/subject-1-improved"))


DOC = "docs/huang.md#results-measured-seed-0-all-errors-from-true-signals"
IMPROVED_SUBJECTS = tuple(n + "-improved" for n in SUBJECT_SCENARIOS)


def _per_subject(fn):
    """``{"S1": fn(metrics of subject 1), ...}`` over the three subjects' runs."""
    return lambda results: {f"S{k}": fn(metrics(r, SCENARIOS[r.meta["scenario"]].config))
                            for k, r in enumerate(results, 1)}


def _min_margin(results) -> float:
    """``min_t min_i (k_c,i − |q_true,i|)`` of the one run (the constraint task)."""
    (r,) = results
    return metrics(r, SCENARIOS[r.meta["scenario"]].config)["min_margin"]


CONSTRAINT_DOC = "docs/huang.md#the-constraint-task"

#: Paper D's claims (SPEC.md, docs/huang.md "Results"), judged on true signals for the three
#: subjects; the improved variant is ours (docs/huang.md "Departures").
CLAIMS = (
    Claim("D-tracking", "The tracking error is bounded and convergent (our reading: bounded "
          "by 0.25 rad, and its RMS over the last 10 s below that over 10–20 s)",
          "bounded, → 0", "last 10 s / 10–20 s", SUBJECT_SCENARIOS,
          _per_subject(lambda m: m["rms_error_last10"] / m["rms_error_10to20"]
                       if m["max_error"] < 0.25 else float("inf")),
          below(1.0), improved=IMPROVED_SUBJECTS, doc=DOC, expected=IMPROVED),
    Claim("D-stiffness", "The stiffness estimate converges to the subject's stiffness within "
          "a band (our reading: mean |σ̂ − K_h|/K_h over the last 5 s below 10 %)", "within a band",
          "relative", SUBJECT_SCENARIOS, _per_subject(lambda m: m["stiffness_rel_err_last5"]),
          below(0.10), improved=IMPROVED_SUBJECTS, doc=DOC, expected=IMPROVED),
    Claim("D-force-decreases", "The interaction force decreases over time as the robot "
          "complies (RMS |f| over the last 5 s below that over the first 5 s)", "decreases",
          "last 5 s / first 5 s", SUBJECT_SCENARIOS,
          _per_subject(lambda m: m["rms_force_last5"] / m["rms_force_first5"]), below(1.0),
          improved=IMPROVED_SUBJECTS, doc=DOC),
    Claim("D-constraints", "The position constraints hold (smallest margin of the true joint "
          "angles to k_c over the run, on huang/constraint: x_d reaches 0.1 rad and the "
          "subject's intention 0.23 rad past k_c = 2 rad)", "> 0", "rad", CONSTRAINT_SCENARIOS,
          _min_margin, above(0.0), improved=tuple(n + "-improved" for n in CONSTRAINT_SCENARIOS),
          doc=CONSTRAINT_DOC),
)


def reproduce(out_dir, progress=None, plant: str = "model") -> str:
    """Run the subjects (published and improved) and the ablations; write figures, tables."""
    out_dir = Path(out_dir)
    write_departures(out_dir, departures.DOC, departures.DEPARTURES)
    names = [n for s in SUBJECT_SCENARIOS + CONSTRAINT_SCENARIOS for n in (s, s + "-improved")]
    rows, abl, known = [], [], {}
    for name in names:
        sc = SCENARIOS[name]
        cfg, res = sc.config, sc.run(None, plant, progress=progress)
        known[name, plant] = res
        res.save(out_dir / name.replace("/", "_"))
        plot_subject(res, cfg, out_dir / f"{name.replace('/', '_')}.png", name)
        rows.append(row(name, metrics(res, cfg)))
    for base in ABLATIONS:
        for k in (1, 2, 3):
            over = {} if k == 1 else {f"environment.{f}": v for f, v in
                                      _human_overrides(k).items()}
            sc = SCENARIOS[base]
            cfg, res = sc.configure(over), sc.run(over, plant, progress=progress)
            label = f"{base} (subject {k})"
            abl.append(row(label, metrics(res, cfg)))
    write_table(out_dir / "huang_subjects", HEADER, rows)
    write_table(out_dir / "huang_ablations", HEADER, abl)
    runs = RunCache(SCENARIOS, progress, known)
    cond_md = write_conditions(out_dir, KEYS, runs, plant)
    claims_md = write_claims(out_dir, CLAIMS, runs, plant)
    return ("### Subjects and the constraint task (published method and improved variant)\n\n"
            + markdown_table(HEADER, rows) + "\n### Ablations\n\n" + markdown_table(HEADER, abl)
            + "\n### Four conditions (true signals)\n\n"
            + cond_md
            + "\n### The paper's claims (true signals)\n\n" + claims_md)


def _human_overrides(k: int) -> dict:
    return asdict(human_config(subjects()[k - 1]))


GROUP = Group("huang", "adaptive admittance control of a 2-DOF exoskeleton with simulated "
              "subjects at 25 Hz (Paper D)", reproduce, CLAIMS, cost=0.98)
