"""Paper C's metrics (compliance-frame errors from true signals), Figs. 3–6 and its table."""

from __future__ import annotations

import numpy as np

from forcelab.metrics import chattering_index, final_window_max, rms, roughness
from forcelab.report.claims import Claim, above, at_most, below, write_claims
from forcelab.report.conditions import Key, RunCache, write_conditions
from forcelab.report.departures import write_departures
from forcelab.report.figures import draw_bound, method_colour, new_figure, plot_run, save_figure
from forcelab.report.tables import markdown_table, write_table
from forcelab.scenario import Group
from forcelab.studies.robust_hybrid import departures
from forcelab.studies.robust_hybrid.scenarios import PAPER_CONFIG, SCENARIOS, make_task

#: The paper's ultimate bounds for the sat variant (§V, from Eq. 4.30).
PAPER_BOUND_X = 0.028   # m
PAPER_BOUND_F = 0.56    # N


# ------------------------------------------------------------------------------- metrics
def compliance_errors(result, cfg=None):
    """True ``(t, e_xc2, e_fc1)`` of a run, in its compliance frame (paper's sign)."""
    cfg = cfg or _config_of(result)
    task = make_task(cfg)
    ex, ef = task.errors(result.t, result.x, result.f_contact)
    return result.t, ex[:, 0], ef[:, 0]


def _config_of(result):
    flat = {}

    def walk(d, prefix):
        for k, v in d.items():
            if isinstance(v, dict):
                walk(v, f"{prefix}{k}.")
            else:
                flat[f"{prefix}{k}"] = tuple(v) if isinstance(v, list) else v
    walk(result.meta["config"], "")
    return SCENARIOS[result.meta["scenario"]].configure(flat)


def run_metrics(result) -> dict:
    """Max errors after the transient and over the final window, RMS after the transient,
    chattering index of ``τ``: all from the true tip position and contact force."""
    t, ex, ef = compliance_errors(result)
    after = t >= result.meta["transient"] - 1e-12
    win = result.meta["final_window"]
    return {"max_ex": float(np.max(np.abs(ex[after]))), "max_ef": float(np.max(np.abs(ef[after]))),
            "final_ex": final_window_max(t, ex, win), "final_ef": final_window_max(t, ef, win),
            "rms_ex": rms(ex, t, result.meta["transient"]),
            "rms_ef": rms(ef, t, result.meta["transient"]),
            "chattering": chattering_index(t, result.tau),
            "wall_s": result.meta["wall_time_s"]}


# ------------------------------------------------------------------------------ reproduce
#: (label, scenario, overrides) of the reproduce table; the 1 kHz sign row is shown on purpose.
_RUNS = (("sign", "robust-hybrid/sign", None),
         ("sign @ 1 kHz", "robust-hybrid/sign", {"sim.dt_control": 1e-3, "sim.substeps": 2}),
         ("sat", "robust-hybrid/sat", None),
         ("rotated wall (sat, 30 deg)", "robust-hybrid/rotated-wall", None))


def _plot_errors(path, t, ex, ef, title, variant):
    """Fig. 3: the force and motion errors of one variant, with the paper's sat bounds."""
    fig, ax = new_figure(2, 1, figsize=(7, 5), sharex=True)
    ax[0].plot(t, ef, color=method_colour(variant), label=f"e_fc1 ({variant})")
    draw_bound(ax[0], PAPER_BOUND_F, f"paper's sat bound ±{PAPER_BOUND_F} N", symmetric=True)
    ax[0].set_ylabel("force error e_fc1 [N]")
    ax[1].plot(t, ex, color=method_colour(variant), label=f"e_xc2 ({variant})")
    draw_bound(ax[1], PAPER_BOUND_X, f"paper's sat bound ±{PAPER_BOUND_X} m", symmetric=True)
    ax[1].set_ylabel("motion error e_xc2 [m]")
    ax[1].set_xlabel("time [s]")
    save_figure(fig, path, title)


def _plot_torques(path, result, title):
    fig, ax = new_figure(2, 1, figsize=(7, 5), sharex=True)
    for j in range(2):
        ax[j].plot(result.t, result.tau[:, j], lw=0.6)
        ax[j].set_ylabel(f"tau_{j + 1} [N m]")
    ax[1].set_xlabel("time [s]")
    save_figure(fig, path, title)


def _plot_modules(path, runs):
    fig, ax = new_figure(figsize=(6, 5))
    for label, (t, ex, ef) in runs:
        ax.plot(np.abs(ex), np.abs(ef), lw=0.8, label=label, color=method_colour(label))
    draw_bound(ax, PAPER_BOUND_X, None, axis="x")
    draw_bound(ax, PAPER_BOUND_F, f"paper's bounds {PAPER_BOUND_X} m, {PAPER_BOUND_F} N")
    ax.set_xlim(0.0, 1.1 * PAPER_BOUND_X)
    ax.set_ylim(0.0, 1.6)
    ax.set_xlabel("|e_xc2| [m]")
    ax.set_ylabel("|e_fc1| [N]")
    ax.legend(fontsize=8)
    save_figure(fig, path, "Fig. 6: force-error module vs motion-error module")


def _final(key: str):
    return lambda r, cfg: run_metrics(r)[key]


#: Headline runs for the three-condition table (the paper's sat bounds, Eq. 4.30).
KEYS = tuple(Key(name, {
    "final-window max |e_xc2|": (_final("final_ex"), "m", f"<= {PAPER_BOUND_X} (sat)"),
    "final-window max |e_fc1|": (_final("final_ef"), "N", f"<= {PAPER_BOUND_F} (sat)")})
    for name in ("robust-hybrid/sat", "robust-hybrid/sign", "robust-hybrid/rotated-wall"))


DOC = "docs/robust-hybrid.md#3-results-true-tip-position-and-contact-force-compliance-frame"


def _sign_residual(results) -> dict:
    """The sign run's errors after the transient, as fractions of the paper's sat bounds."""
    m = run_metrics(results[0])
    return {"motion": m["max_ex"] / PAPER_BOUND_X, "force": m["max_ef"] / PAPER_BOUND_F}


def _roughness_after_transient(results) -> float:
    r = results[0]
    after = r.t >= r.meta["transient"]
    return roughness(r.t[after], r.tau[after])


def _after_transient(key: str):
    return lambda results: run_metrics(results[0])[key]


#: Paper C's claims (SPEC.md, docs/robust-hybrid.md §3), judged on true signals after the
#: transient, in the compliance frame.
CLAIMS = (
    Claim("C-sign-converges", "With sign, the motion and force errors converge to zero (our "
          "reading: within a tenth of the sat bounds after the transient, at 5 kHz)", "→ 0",
          "× sat bound", ("robust-hybrid/sign",), _sign_residual, below(0.1), doc=DOC),
    Claim("C-sign-chatters", "… while the sign torques chatter (our reading: roughness, total "
          "variation over that of its 25 ms average, above 10)", "chatter", "ratio",
          ("robust-hybrid/sign",), _roughness_after_transient, above(10.0), doc=DOC),
    Claim("C-sat-smooth", "With sat there is no chattering (roughness below 1.1)", "smooth",
          "ratio", ("robust-hybrid/sat",), _roughness_after_transient, below(1.1), doc=DOC),
    Claim("C-sat-motion-bound", "With sat, |e_mc| stays ultimately bounded by 0.028 m (Eq. "
          "4.30; max after the transient)", f"≤ {PAPER_BOUND_X}", "m", ("robust-hybrid/sat",),
          _after_transient("max_ex"), at_most(PAPER_BOUND_X), doc=DOC),
    Claim("C-sat-force-bound", "With sat, |e_fc| stays ultimately bounded by 0.56 N (Eq. "
          "4.30; max after the transient)", f"≤ {PAPER_BOUND_F}", "N", ("robust-hybrid/sat",),
          _after_transient("max_ef"), at_most(PAPER_BOUND_F), doc=DOC),
)


def reproduce(out_dir, progress=None, plant: str = "model") -> str:
    """Figs. 3–6 and the metrics table of the sign, 1 kHz sign, sat and rotated-wall runs."""
    write_departures(out_dir, departures.DOC, departures.DEPARTURES)
    rows, errs, torques, known = [], {}, {}, {}
    for label, name, overrides in _RUNS:
        result = SCENARIOS[name].run(overrides, plant, progress=progress)
        torques[label] = result
        if overrides is None:
            known[name, plant] = result
        d = out_dir / label.split(" (")[0].replace(" ", "_").replace("@", "at")
        result.save(d)
        plot_run(result, d / "run.png", title=f"{name} ({label})")
        errs[label] = compliance_errors(result)
        m = run_metrics(result)
        rows.append([label, result.meta["dt_control"] * 1e3, m["final_ex"], m["final_ef"],
                     m["max_ex"], m["max_ef"], m["rms_ex"], m["rms_ef"], m["chattering"],
                     m["wall_s"]])
    for v in ("sign", "sat"):
        _plot_errors(out_dir / f"fig3_errors_{v}.png", *errs[v],
                     f"Fig. 3: force and motion errors, {v} (true signals)", v)
    _plot_torques(out_dir / "fig4_torques_sign.png", torques["sign"], "Fig. 4: torques, sign")
    _plot_torques(out_dir / "fig5_torques_sat.png", torques["sat"], "Fig. 5: torques, sat")
    _plot_modules(out_dir / "fig6_error_modules.png",
                  [(k, errs[k]) for k in ("sat", "sign")])
    header = ["run", "dt [ms]", "final-window max abs e_xc2 [m]", "final-window max abs e_fc1 [N]",
              "max abs e_xc2 after transient [m]", "max abs e_fc1 after transient [N]",
              "RMS e_xc2 [m]", "RMS e_fc1 [N]", "chattering [N m/s]", "wall [s]"]
    write_table(out_dir / "robust_hybrid_metrics", header, rows)
    runs = RunCache(SCENARIOS, progress, known)
    cond_md = write_conditions(out_dir, KEYS, runs, plant)
    claims_md = write_claims(out_dir, CLAIMS, runs, plant)
    return (markdown_table(header, rows) + "\n### Four conditions (true signals)\n\n"
            + cond_md
            + "\n### The paper's claims (true signals)\n\n" + claims_md
            + f"\nPaper's ultimate bounds (sat): |e_xc2| <= {PAPER_BOUND_X} m, "
              f"|e_fc1| <= {PAPER_BOUND_F} N. 'After transient': t >= "
              f"{PAPER_CONFIG.task.transient} s; final window: the last "
              f"{PAPER_CONFIG.task.final_window} s. True contact force and tip position.\n")


GROUP = Group("robust-hybrid", "Paper C: robust hybrid motion/force control, Figs. 3-6",
              reproduce, CLAIMS, cost=1.05)
