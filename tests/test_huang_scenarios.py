"""Paper D scenarios at 25 Hz: the paper's claims checked on TRUE signals (``docs/huang.md``).

One module-scoped run per scenario, shared by every test. Bands are stated per test; they
are the measured behaviour with margin, not tuned pass marks (see docs for the numbers).
"""

import numpy as np
import pytest

import forcelab
from forcelab.scenarios import build, config
from forcelab.report.claims import judge
from forcelab.report.conditions import RunCache
from forcelab.studies.huang.report import CLAIMS, metrics
from forcelab.studies.huang.scenarios import SCENARIOS, UNCONSTRAINED
from claim_pins import assert_pinned

pytestmark = pytest.mark.slow

PUBLISHED = ("huang/subject-1", "huang/subject-2", "huang/subject-3")
IMPROVED = tuple(n + "-improved" for n in PUBLISHED)
ABLATIONS = ("huang/ablation-plain-tracking", "huang/ablation-no-dob",
             "huang/ablation-published-tracking")
CONSTRAINT = ("huang/constraint", "huang/constraint-improved")


@pytest.fixture(scope="module")
def runs():
    out = {}
    for name in PUBLISHED + IMPROVED + ABLATIONS:
        res = forcelab.run(name)
        out[name] = (res, metrics(res, config(name)))
    return out


@pytest.fixture(scope="module")
def constraint_runs():
    """The constraint task as built (``k_c = 2``) and with :data:`UNCONSTRAINED` overrides."""
    return {(name, off): forcelab.run(name, UNCONSTRAINED if off else {})
            for name in CONSTRAINT for off in (False, True)}


@pytest.mark.parametrize("claim", CLAIMS, ids=lambda c: c.id)
def test_paper_claim_has_its_documented_verdict(claim, runs, constraint_runs):
    """The page's verdict (forcelab.report.claims.judge, exact model) on the module's runs
    (the report's default runs) is the documented one (docs/huang.md); D-constraints is
    judged on the constraint task (measured: holds, margin 0.096 rad)."""
    known = {(n, "model"): r for n, (r, _) in runs.items()}
    known |= {(n, "model"): r for (n, off), r in constraint_runs.items() if not off}
    cache = RunCache(SCENARIOS, known=known)
    out = judge(claim, cache)
    assert out.verdict == claim.expected, out.measured
    assert_pinned(claim, out)     # and its measured values, within ×2 (tests/claim_pins.py)


def test_runs_are_25hz_with_1khz_plant(runs):
    for name, (res, _) in runs.items():
        assert res.meta["dt_control"] == 0.04 and res.meta["substeps"] == 40, name
        assert res.t[-1] == pytest.approx(config(name).sim.duration)
        # the scenario arm (the builder refuses K2 Ts/M_ii >= 1 and omega_n Ts >= 0.75)
        np.testing.assert_allclose(res.meta["sampled_loop"], [0.144, 0.334], atol=2e-3)
        np.testing.assert_allclose(res.meta["sampled_position_loop"], [0.378, 0.645],
                                   atol=2e-3)


@pytest.mark.parametrize("name", PUBLISHED + ("huang/ablation-published-tracking",))
def test_published_tracking_error_bounded_but_not_convergent(runs, name):
    """Honest measured behaviour of laws (27)–(30) as published: e = q_true − x_r* is
    ultimately bounded (Theorem 2) but settles into a ≈ 0.1 rad band instead of going to
    zero: ≈ 0.17 rad in the first 2 s (the arm sags), ≤ 0.10 rad after 5 s, RMS ≈ 0.05–0.06
    rad throughout, growing again late in the run as law (30) drains gravity out of f̂."""
    m = runs[name][1]
    assert np.isfinite(m["max_error"]) and m["max_error"] < 0.25
    assert m["max_error_after5"] < 0.13
    assert m["max_error_last10"] < 0.75 * m["max_error_first2"]
    assert 0.035 < m["rms_error_last10"] < 0.08           # a band, not convergence
    assert m["rms_error_last10"] > m["rms_error_10to20"]   # drifts up, not down


@pytest.mark.parametrize("k", [1, 2, 3])
def test_improved_tracking_error_converges(runs, k):
    """Improved (DOB's learnt C x2 + G kept in τ, nominal start): the error keeps falling and
    ends far below the published variant's (measured last-10-s RMS ≈ 0.01 rad vs 0.055–0.06;
    max error 0.063/0.083/0.106 rad vs 0.173/0.187/0.199)."""
    imp = runs[f"huang/subject-{k}-improved"][1]
    pub = runs[f"huang/subject-{k}"][1]
    assert imp["max_error"] < 0.15 and imp["max_error_after5"] < 0.05
    assert imp["max_error"] < 0.65 * pub["max_error"]       # measured 0.37, 0.44, 0.53
    assert imp["rms_error_last10"] < 0.3 * pub["rms_error_last10"]
    assert imp["rms_error_last10"] < 0.95 * imp["rms_error_10to20"] < imp["rms_error_first5"]


def test_tracking_fix_alone_makes_it_converge(runs):
    """Same improved observer, only the tracking laws differ: isolates the fix."""
    imp = runs["huang/subject-1-improved"][1]
    pub = runs["huang/ablation-published-tracking"][1]
    assert imp["rms_error_last10"] < 0.3 * pub["rms_error_last10"]
    assert imp["rms_error_first5"] < 0.7 * pub["rms_error_first5"]


@pytest.mark.parametrize("k", [1, 2, 3])
def test_nominal_start_reduces_the_start_up_peak(runs, k):
    """At t = 0 the subject already pulls (her intention leads x_d: |f(0)| ≈ 23 N for Subject
    1); the published start (f̂ = Ŵ = 0) lets the arm sag on top of that. Measured peak over
    the first second: 35/55/76 N published, 26/45/64 N improved."""
    imp = runs[f"huang/subject-{k}-improved"][1]
    pub = runs[f"huang/subject-{k}"][1]
    assert imp["peak_force_first1"] < 0.9 * pub["peak_force_first1"]


@pytest.mark.parametrize("name", IMPROVED)
def test_improved_stiffness_estimate_converges_and_follows_bracing(runs, name):
    """Band: mean |σ̂ − K_h|/K_h over the last 5 s < 10 % (measured 4.8/3.4/1.8 %; seeds 1, 2:
    8 %, 4 %); braced plateau within 15 % (measured 7.8/5.4/2.7 % low)."""
    m = runs[name][1]
    assert m["stiffness_rel_err_last5"] < 0.10
    assert abs(m["stiffness_braced"] / m["stiffness_true_braced"] - 1.0) < 0.15
    # it follows the change both ways: up while braced, back down after
    assert m["stiffness_braced"] > 1.3 * m["stiffness_last5"]


@pytest.mark.parametrize("name", PUBLISHED)
def test_published_observer_does_not_identify_the_human(runs, name):
    """Honest measured behaviour: as published, σ̂ drifts far below the true stiffness."""
    m = runs[name][1]
    assert m["stiffness_last5"] < 0.5 * m["stiffness_true_last5"]
    assert m["stiffness_braced"] < 0.6 * m["stiffness_true_braced"]


@pytest.mark.parametrize("name", PUBLISHED + IMPROVED)
def test_interaction_force_decreases(runs, name):
    """RMS |f_true| over the last 5 s vs the first 5 s. Published: < 0.6 (its collapsing
    σ̂ makes the robot very compliant; measured 0.23–0.53). Improved: < 0.92 (measured
    0.76–0.89 over seeds 0–2; Subject 3 at 0.87–0.89 is below, but not *clearly* below)."""
    m = runs[name][1]
    limit = 0.6 if name in PUBLISHED else 0.92
    assert m["rms_force_last5"] < limit * m["rms_force_first5"]


@pytest.mark.parametrize("name", PUBLISHED + IMPROVED)
def test_force_decrease_without_the_start_up_transient(runs, name):
    """Honest measured behaviour: the first second holds a start-up transient (the subject's
    intention leads x_d at t = 0, and as published the arm also sags: peaks of 34–76 N
    published, 26–64 N improved). Against 1–5 s the published variant still decreases
    (measured 0.50–0.85, its σ̂ collapses); the improved one does not clearly decrease
    (0.91, 0.98, 1.18): its 0–5 s decrease is mostly the start-up transient."""
    m = runs[name][1]
    # peak over RMS 1-5 s, measured: 4.2/6.4/7.0 published, 2.2/2.8/3.5 improved
    assert m["peak_force_first1"] > (3.0 if name in PUBLISHED else 1.5) * m["rms_force_1to5"]
    ratio = m["rms_force_last5"] / m["rms_force_1to5"]
    if name in PUBLISHED:
        assert ratio < 0.9
    else:
        assert ratio > 0.85


def test_admittance_beats_plain_tracking(runs):
    adm = runs["huang/subject-1-improved"][1]
    plain = runs["huang/ablation-plain-tracking"][1]
    assert adm["rms_force_last5"] < 0.75 * plain["rms_force_last5"]      # measured 0.68
    assert adm["rms_force_first5"] < 0.8 * plain["rms_force_first5"]     # measured 0.73


def test_dob_reduces_early_tracking_error(runs):
    dob = runs["huang/subject-1-improved"][1]
    off = runs["huang/ablation-no-dob"][1]
    assert dob["rms_error_first5"] < 0.4 * off["rms_error_first5"]   # measured 0.21
    assert dob["max_error_after5"] < 0.4 * off["max_error_after5"]   # measured 0.19


def test_constraints_never_violated(runs):
    for name, (res, m) in runs.items():
        k_c = np.asarray(config(name).controller.k_c)
        assert np.all(np.abs(res.q) < k_c), name            # true joint angles
        assert m["violations"] == 0 and res["diag/violations"][-1] == 0
        assert m["min_margin"] > 0.2, name                  # measured 0.38-0.45 rad


@pytest.mark.parametrize("name", CONSTRAINT)
def test_constraint_task_drives_the_shoulder_past_k_c(name):
    """The task, not the law, is what differs: x_d and the intention cross k_c; the gains,
    k_c and k_d are the subjects'."""
    cfg, sub = config(name), config("huang/subject-1")
    k_c = cfg.controller.k_c[0]
    assert cfg.task.center[0] - cfg.task.amplitude[0] < -k_c - 0.05          # x_d: -2.1 rad
    assert cfg.task.center[0] - cfg.environment.amplitude[0] < -k_c - 0.2    # intent: -2.23
    assert cfg.controller.k_c == sub.controller.k_c and cfg.controller.k_d == sub.controller.k_d
    assert cfg.controller.K1 == sub.controller.K1 and cfg.controller.K2 == sub.controller.K2


#: Measured (seed 0): smallest margin to k_c with the constraint [rad], time the shaped
#: reference is held at k_d [s]; without it (UNCONSTRAINED) how far and how long |q1| is
#: past k_c [rad, s].
CONSTRAINT_MEASURED = {"huang/constraint": (0.0956, 10.7, 0.171, 8.1),
                       "huang/constraint-improved": (0.0764, 9.9, 0.152, 8.4)}


@pytest.mark.parametrize("name", CONSTRAINT)
def test_constraint_acts_and_holds_on_true_angles(constraint_runs, name):
    """With the constraint the true shoulder comes within 0.1 rad of k_c and stays inside,
    the reference held at k_d for about 10 s; with k_c, k_d lifted above the motion the
    same run crosses k_c by 0.15-0.17 rad for about 8 s. Bounds within 2x of the measured."""
    margin, held, past, t_past = CONSTRAINT_MEASURED[name]
    res, free = constraint_runs[name, False], constraint_runs[name, True]
    k_c, k_d = np.asarray(config(name).controller.k_c), np.asarray(config(name).controller.k_d)
    m = np.min(k_c - np.abs(res.q))                                  # true joint angles
    assert margin / 2 < m < 2 * margin
    assert res["diag/violations"][-1] == 0
    at_bound = np.abs(res["diag/x_r1"]) >= k_d[0] - 1e-9
    assert held / 2 < np.sum(at_bound) * res.meta["dt_control"] < 2 * held
    over = np.abs(free.q[:, 0]) - k_c[0]                             # against the same k_c
    assert past / 2 < np.max(over) < 2 * past
    assert t_past / 2 < np.sum(over > 0) * free.meta["dt_control"] < 2 * t_past
    np.testing.assert_allclose(res.meta["sampled_loop"], [0.144, 0.334], atol=2e-3)


@pytest.mark.parametrize("override, match", [
    ({"sim.dt_control": 0.0415}, "not a multiple"),
    ({"sim.plant_dt": 0.003}, "not a multiple"),
    ({"controller.K1": (0.0, 30.6)}, "K1"),
    ({"controller.K2": (3.3, -1.0)}, "K2"),
    ({"controller.gamma": 0.0}, "controller.gamma"),
    ({"environment.stiffness": -50.0}, "stiffness"),
    ({"environment.stiffness_braced": 0.0}, "stiffness"),
    ({"robot.inertia": (0.001, 0.001)}, "well below 2"),
    ({"robot.inertia": (0.2, 0.12)}, "position loop"),
    ({"controller.highpass_hz": 13.0}, "Nyquist"),              # checked by reset(dt)
    ({"controller.probe_amplitude": -0.01}, "probe_amplitude"),
    ({"controller.k_d": (2.1, 1.9)}, "Assumption 1"),
])
def test_bad_inputs_are_refused(override, match):
    with pytest.raises(ValueError, match=match):
        build("huang/subject-1", override)


def test_required_override_keys_exist():
    for key, value in {"sim.duration": 5.0, "sim.dt_control": 0.02,
                       "environment.stiffness": 300.0, "sensors.force_noise_std": 0.2,
                       "plant.payload_mass": 0.5}.items():
        build("huang/subject-2", {key: value})
