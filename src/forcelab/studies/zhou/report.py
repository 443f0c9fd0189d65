"""Paper B reproduction: Figs. 3 and 6–11, the LMI certificate and its verification.

Every error below is computed from the plant's *true* signals (``q``, ``f_contact``, the true
link torque); estimates are only plotted next to them.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from forcelab.metrics import roughness
from forcelab.report.claims import FAILS, IMPROVED, Claim, at_most, below, write_claims
from forcelab.report.conditions import Key, RunCache, write_conditions
from forcelab.report.departures import write_departures
from forcelab.report.figures import draw_bound, new_figure, save_figure
from forcelab.report.tables import markdown_table, write_table
from forcelab.scenario import Group
from forcelab.sim.simulate import SimulationDiverged
from forcelab.studies.zhou import departures
from forcelab.studies.zhou.designs import certified
from forcelab.studies.zhou.problem import (ZHOU_PRINTED_GAINS, section5_perturbation,
                                           zhou_augmented_plant, zhou_paper_plant)
from forcelab.studies.zhou.scenarios import SCENARIOS, ZhouAConfig, make_drive
from forcelab.synthesis import verify_dof
from forcelab.transmissions.harmonic_drive import torsion

#: The paper's claimed force-error bound [N] (§5).
PAPER_FORCE_BOUND = 0.01

RUNS = ("zhou/config-a", "zhou/config-b", "zhou/config-a-improved",
             "zhou/config-b-improved", "zhou/config-a-force-improved",
             "zhou/config-b-force-improved", "zhou/config-a-hybrid", "zhou/config-b-hybrid",
             "zhou/config-a-printed-gains")


# ------------------------------------------------------------------ signals
def joint_reference(reference, t):
    """``q_d(t)`` samples, shape (len(t), nq)."""
    return np.array([reference(tt).q for tt in t])


def equivalent_torques(result, constraint):
    """True and desired equivalent joint torques ``J_φᵀλ``, ``J_φᵀλ_d`` (our sign)."""
    J = np.array([constraint.jacobian(q)[0] for q in result.q])
    return J * result.f_contact[:, :1], J * result.f_des[:, :1]


def torque_estimation_error(result) -> np.ndarray:
    """RMS per joint of the controller's Eq. (14) estimate ``τ̂_f`` (``diag/tau_fe_est<i>``,
    made at each tick from the encoders and the command held over the last interval) against
    the *true* link torque ``tau_joint`` at the same tick [N m]."""
    est = np.column_stack([result[f"diag/tau_fe_est{i + 1}"] for i in range(result.q.shape[1])])
    return np.sqrt(np.mean((est - result.tau_joint) ** 2, 0))


def _late(r, window: float = 2.0):
    return r.t >= r.t[-1] - window


def force_error_late(r, cfg) -> float:
    """``max |λ − λ_d|`` over the last 2 s [N] (true constraint force)."""
    return float(np.abs(r.f_contact - r.f_des)[_late(r)].max())


def joint_error_late(r, cfg) -> float:
    """``max |q − q_d|`` over the last 2 s, both joints [rad] (true joint angles)."""
    return float(np.abs(r.q - r.q_des)[_late(r)].max())


#: Headline runs for the three-condition table (paper: < 0.01 N force error).
KEYS = tuple(Key(name, {"max |λ−λd| last 2 s": (force_error_late, "N", "< 0.01"),
                        "max |q−qd| last 2 s": (joint_error_late, "rad", "")})
             for name in ("zhou/config-a-hybrid", "zhou/config-b-hybrid",
                          "zhou/config-b-force-improved", "zhou/config-b-improved"))


DOC = "docs/zhou.md#7-measured-results-10-s-forcelab-reproduce-zhou-true-signals-last-2-s"
FAITHFUL = ("zhou/config-a", "zhou/config-b")
HYBRID = ("zhou/config-a-hybrid", "zhou/config-b-hybrid")


def _per_config(fn):
    """``{"a": fn(r_a), "b": fn(r_b)}`` of the runs of configurations a and b."""
    return lambda results: {c: fn(r, None) for c, r in zip("ab", results)}


def tau_eq_decay(r, cfg=None) -> float:
    """``max |J_φᵀ(λ − λ_d)|`` over the last 2 s over its maximum in the first second (true
    constraint force; the constraint of the run's own scenario)."""
    env = SCENARIOS[r.meta["scenario"]].setup().plant.environment
    tau_eq, tau_d = equivalent_torques(r, env)
    err = np.abs(tau_eq - tau_d).max(1)
    return float(err[_late(r)].max() / err[r.t <= 1.0].max())


def effort_roughness(r, cfg=None) -> float:
    """:func:`~forcelab.metrics.roughness` of the command after the first second."""
    late = r.t >= 1.0
    return roughness(r.t[late], r.tau[late])


def _one_controller(results) -> dict:
    """Whether the two configurations ran with the same controller and synthesis sections,
    and the worst of their joint errors over the last 2 s [rad] (a diverged run never gets
    here: it does not hold)."""
    ca, cb = (r.meta["config"] for r in results)
    return {"same controller and synthesis": all(ca[k] == cb[k] for k in ("controller",
                                                                          "synthesis")),
            "worst max |q − q_d|, last 2 s": max(joint_error_late(r, None) for r in results)}


def _serves_both(value: dict) -> bool:
    return value["same controller and synthesis"] and value["worst max |q − q_d|, last 2 s"] <= 0.1


#: Paper B's claims (SPEC.md, docs/zhou.md §7), judged on true signals; the improved
#: variant is the hybrid (ours, docs/zhou.md §6).
CLAIMS = (
    Claim("B-positions", "Positions track and overlap the desired ones (our reading: max "
          "|q − q_d| over the last 2 s within 0.01 rad)", "overlap", "rad", FAITHFUL,
          _per_config(joint_error_late), at_most(0.01), improved=HYBRID, doc=DOC,
          expected=FAILS),
    Claim("B-torque-error", "The equivalent joint-torque error converges to zero (our "
          "reading: its last-2-s max within 1 % of its first-second max)", "→ 0",
          "ratio", FAITHFUL, _per_config(tau_eq_decay), at_most(0.01), improved=HYBRID,
          doc=DOC, expected=IMPROVED),
    Claim("B-force", "The force error converges below 0.01 N (max |λ − λ_d|, last 2 s)",
          f"< {PAPER_FORCE_BOUND}", "N", FAITHFUL, _per_config(force_error_late),
          below(PAPER_FORCE_BOUND),
          improved=HYBRID, doc=DOC, expected=IMPROVED),
    Claim("B-smooth", "Control effort is smooth (our reading: roughness, total variation "
          "over that of its 25 ms average, below 1.1 after 1 s)", "smooth", "ratio",
          FAITHFUL, _per_config(effort_roughness), below(1.1), improved=HYBRID, doc=DOC,
          expected=IMPROVED),
    Claim("B-one-controller", "One controller serves both configurations without retuning "
          "(our reading: the same controller and synthesis track both, max |q − q_d| over the "
          "last 2 s within 0.1 rad)", "yes", "rad", FAITHFUL, _one_controller, _serves_both,
          improved=HYBRID, doc=DOC,
          expected=IMPROVED),
)


def run_metrics(name, overrides=None, seed=0, window=2.0, plant: str = "model"):
    """Run one scenario; returns ``(result or partial, setup, metrics dict)`` from true
    signals."""
    sc = SCENARIOS[name]
    setup = sc.setup(sc.configure(overrides), plant)
    t0 = time.perf_counter()
    try:
        res, diverged = sc.run(overrides, plant, seed=seed), None
    except SimulationDiverged as exc:
        res, diverged = exc.result, exc.t
    wall = time.perf_counter() - t0
    e = res.q - joint_reference(setup.reference, res.t)
    tau_eq, tau_d = equivalent_torques(res, setup.plant.environment)
    fe = res.f_contact[:, 0] - res.f_des[:, 0]
    late = res.t >= res.t[-1] - window
    m = {"scenario": name, "diverged_at": diverged, "t_end": float(res.t[-1]),
         "e_max_late": np.abs(e[late]).max(0), "e_rms": np.sqrt(np.mean(e**2, 0)),
         "f_err_max_late": float(np.abs(fe[late]).max()),
         "f_err_mean_late": float(np.mean(fe[late])),
         "f_err_rms": float(np.sqrt(np.mean(fe**2))),
         "tau_eq_err_max_late": np.abs(tau_eq - tau_d)[late].max(0),
         "tau_eq_err_max_early": np.abs(tau_eq - tau_d)[res.t <= 1.0].max(0),
         "f_est_err_rms": float(np.sqrt(np.mean((res.f_est[:, 0] - res.f_contact[:, 0])**2))),
         "u_max": float(np.abs(res.tau).max()), "wall_s": wall}
    return res, setup, m


# ------------------------------------------------------------------ figures
def plot_torsion_curve(drive, path, tau_max=60.0):
    """The model's torque–torsion curve (Eqs. 9, 12, 13), to compare with Fig. 3's shape."""
    tau = np.linspace(-tau_max, tau_max, 801)
    fig, ax = new_figure(figsize=(6, 4.5))
    for tg, lab in ((+tau_max / drive.ratio, "loading branch (τ_g > 0)"),
                    (-tau_max / drive.ratio, "unloading branch (τ_g < 0)")):
        ax.plot(1e3 * torsion(tau, np.full_like(tau, tg), *drive.params), tau, label=lab)
    ax.plot(1e3 * torsion(tau, tau / drive.ratio, *drive.params), tau, "k--", lw=0.8,
            label="τ_g = τ_f/δ")
    ax.axhline(0, color="grey", lw=0.5)
    ax.set_xlabel("torsion Δθ [mrad] (link side)")
    ax.set_ylabel("flexspline torque τ_f [N m]")
    ax.set_title(f"harmonic-drive model: zero-torque band Ψ = {1e3 * drive.hysteresis_width:.2f}"
                 " mrad, stiffening with |τ_f|")
    ax.legend(fontsize=8)
    save_figure(fig, path)


def plot_config(res, setup, label, fig_nums, out_dir):
    """Figs. 6–8 (configuration a) or 9–11 (b): position, equivalent torque, force."""
    t = res.t
    qd = joint_reference(setup.reference, t)
    tau_eq, tau_d = equivalent_torques(res, setup.plant.environment)
    tau_est = np.column_stack([res[f"diag/tau_eq_est{i + 1}"] for i in range(2)])
    paths = []
    panels = [
        ("position", [(res.q, "q true"), (qd, "q desired", "--")], res.q - qd,
         "joint angle [rad]", "position error [rad]"),
        ("equivalent_torque", [(tau_eq, "J_φᵀλ true"), (tau_d, "J_φᵀλ_d", "--"),
                               (tau_est, "Eq. (15) estimate", ":")], tau_eq - tau_d,
         "equivalent joint torque [N m]", "equivalent torque error [N m]"),
        ("force", [(res.f_contact, "λ true"), (res.f_des, "λ_d", "--"),
                   (res.f_est, "estimate", ":")], res.f_contact - res.f_des,
         "constraint force [N]", "force error [N]"),
    ]
    for num, (stem, curves, err, yl0, yl1) in zip(fig_nums, panels):
        force = stem == "force"
        fig, ax = new_figure(3 if force else 2, 1, figsize=(7, 8 if force else 6))
        ax[1].sharex(ax[0])
        for c in curves:
            style = c[2] if len(c) > 2 else "-"
            for j in range(c[0].shape[1]):
                ax[0].plot(t, c[0][:, j], style, label=f"{c[1]} [{j + 1}]")
        ax[1].plot(t, err, label=[f"error [{j + 1}]" for j in range(err.shape[1])])
        ax[0].set_ylabel(yl0)
        ax[1].set_ylabel(yl1)
        ax[-1].set_xlabel("time [s]")
        if force:      # the claim's window, where the paper's bound can be seen
            late = _late(res)
            ax[2].plot(t[late], err[late], label="error [1], last 2 s")
            draw_bound(ax[2], PAPER_FORCE_BOUND, f"paper: |λ − λ_d| < {PAPER_FORCE_BOUND} N",
                       symmetric=True)
            ax[2].set_ylabel(yl1)
        ax[0].legend(fontsize=7, loc="upper right")
        name = f"fig{num}_{stem}_{label.replace(' ', '_')}.png"
        paths.append(save_figure(fig, Path(out_dir) / name, f"Fig. {num} — {label}"))
    return paths


# ------------------------------------------------------------------ LMI tables
def lmi_rows():
    """Our stored certificate (re-verified here) and the printed gains through
    :func:`verify_dof`."""
    s = ZhouAConfig().synthesis
    res = certified(s.leak, s.disk_centre, s.disk_radius)
    pert = section5_perturbation()
    rows = []
    v = res.verification
    rows.append(["ours on our plant", res.gamma, v.nominal_norm, v.nominal_norm_scipy,
                 v.worst_norm, v.worst_radius, v.max_spectral_abscissa, v.n_checked,
                 v.n_failed_eig, v.n_failed_norm, v.passed])
    for lab, plant in (("printed on our plant", zhou_augmented_plant(s.leak)),
                       ("printed on Eq. (21) as printed", zhou_paper_plant())):
        v = verify_dof(plant, ZHOU_PRINTED_GAINS, pert, 1.0, res.region)
        rows.append([lab, 1.0, v.nominal_norm, v.nominal_norm_scipy, v.worst_norm,
                     v.worst_radius, v.max_spectral_abscissa, v.n_checked, v.n_failed_eig,
                     v.n_failed_norm, v.passed])
    return res, rows


LMI_HEADER = ["gains / plant", "γ", "nominal ‖T‖∞", "scipy sweep", "worst sampled ‖T‖∞",
              "worst |λ−q|/r", "max Re λ", "loops checked", "eig failures", "norm failures",
              "passed"]


def reproduce(out_dir, progress=None, plant: str = "model") -> str:
    """Write Figs. 3, 6–11, the metric and LMI tables; return the Markdown summary."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_departures(out, departures.DOC, departures.DEPARTURES)
    plot_torsion_curve(make_drive(ZhouAConfig().drive), out / "fig3_torque_torsion_model.png")
    res_lmi, rows = lmi_rows()
    write_table(out / "zhou_lmi", LMI_HEADER, rows)
    mrows = []
    figs = {"zhou/config-a": (6, 7, 8), "zhou/config-b": (9, 10, 11),
            "zhou/config-a-improved": (6, 7, 8), "zhou/config-b-improved": (9, 10, 11),
            "zhou/config-a-force-improved": (6, 7, 8),
            "zhou/config-b-force-improved": (9, 10, 11),
            "zhou/config-a-hybrid": (6, 7, 8), "zhou/config-b-hybrid": (9, 10, 11),
            "zhou/config-a-printed-gains": (6, 7, 8)}
    known = {}
    for name in RUNS:
        res, setup, m = run_metrics(name, plant=plant)
        if m["diverged_at"] is None:
            known[name, plant] = res
        res.save(out / name.replace("/", "_"))
        plot_config(res, setup, name.split("/")[1], figs[name], out)
        rms_tau = torque_estimation_error(res.until(3.0))
        mrows.append([name, "no" if m["diverged_at"] is None else f"at {m['diverged_at']:.2f} s",
                      *m["e_max_late"], m["f_err_max_late"], m["f_err_mean_late"],
                      *m["tau_eq_err_max_late"], m["f_est_err_rms"], *rms_tau, m["u_max"],
                      m["wall_s"]])
    header = ["scenario", "diverged", "max|e1| last 2 s [rad]", "max|e2| last 2 s [rad]",
              "max|λ−λd| last 2 s [N]", "mean(λ−λd) last 2 s [N]", "max|τeq err1| last 2 s",
              "max|τeq err2| last 2 s", "RMS f_est−λ [N]", "RMS τ̂_f−τ_f joint 1 (3 s) [N m]",
              "RMS τ̂_f−τ_f joint 2 (3 s) [N m]", "max|u| [N m]", "wall [s]"]
    write_table(out / "zhou_metrics", header, mrows)
    runs = RunCache(SCENARIOS, progress, known)
    cond_md = write_conditions(out, KEYS, runs, plant)
    claims_md = write_claims(out, CLAIMS, runs, plant)
    return ("### Paper B (Zhou, Dong & Li)\n\n"
            f"LMI: certified γ = {res_lmi.gamma:.4g} for d = matched disturbance → z = [e, ė] "
            f"(disk D({res_lmi.region.centre}, {res_lmi.region.radius})); paper: γ = 1.0.\n\n"
            + markdown_table(LMI_HEADER, rows) + "\n\n" + markdown_table(header, mrows)
            + "\n### Four conditions (true signals)\n\n"
            + cond_md
            + "\n### The paper's claims (true signals)\n\n" + claims_md + "\n")


GROUP = Group("zhou", "Paper B: Figs. 6–11 on both configurations, LMI γ and verification, "
              "printed gains, torque-estimate RMS", reproduce, CLAIMS, cost=2.44)
