"""Verdicts (``forcelab.verdicts``): each criterion on synthetic runs whose true signals are
known, a clean run judged ok, bad criteria refused by name; and on shipped runs (issue 23,
item 2): the bouncing planar OSC on the stiffness step and the UR5 press that winds up on a
saturated sensor are never ok, the torque-limit fault cell reports the motion ratio."""

import math
import warnings

import numpy as np
import pytest

from forcelab.sim.result import SimResult
from forcelab.verdicts import Criteria, criteria_text, errors, judge, worst

DT = 1e-3
T = np.arange(0.0, 2.0 + DT / 2, DT)


def run(force=None, f_d=10.0, x=None, x_des=None, violations=(), q_des=None):
    """A one-force-axis, one-motion-axis run: column 0 pressed at ``f_d`` [N], column 1
    tracks ``x_des`` [m] (default a 0.1 m sine)."""
    n = T.size
    force = np.full(n, f_d) if force is None else np.asarray(force, float)
    x_des = 0.1 * np.sin(2 * np.pi * T) if x_des is None else x_des
    x = x_des if x is None else x
    sig = {"t": T, "q": np.zeros((n, 2)), "tau": np.zeros((n, 2)),
           "x": np.column_stack([np.zeros(n), x]),
           "x_des": np.column_stack([np.zeros(n), x_des]),
           "f_contact": np.column_stack([force, np.zeros(n)]),
           "f_des": np.column_stack([np.full(n, f_d), np.zeros(n)])}
    if q_des is not None:
        sig["q_des"] = q_des
    return SimResult(sig, {"force_axes": [0], "motion_axes": [1],
                           "limit_violations": list(violations)})


def names(v) -> list[str]:
    return [f.criterion for f in v.findings]


def test_a_clean_run_is_ok_with_its_numbers():
    noise = 0.2 * np.sin(2 * np.pi * 7 * T)                   # 2 % of f_d, never lost
    v = judge(run(10.0 + noise, x=0.1 * np.sin(2 * np.pi * T) + 1e-3))
    assert v.status == "ok" and v.ok and v.findings == () and v.text() == "ok"
    n = v.numbers
    assert n["f_ref"] == 10.0 and n["peak_force"] == pytest.approx(10.2, abs=1e-3)
    assert n["overshoot"] == pytest.approx(0.02, abs=1e-3) and n["contact_losses"] == 0
    assert n["rms_motion"] == pytest.approx(1e-3) and n["limit_violations"] == 0
    assert n["tolerance"] == pytest.approx(0.1 * 0.1 / math.sqrt(2), rel=1e-3)  # 10 % of RMS


def test_a_run_that_never_touches_is_degraded():
    """Issue 23 review: free-to-contact-2dof/robust-hybrid at 2 s never reached the wall and
    read "ok" (its force error is the whole target; no other criterion fires)."""
    v = judge(run(np.zeros_like(T)))
    assert v.status == "degraded" and names(v) == ["no contact"]
    assert v.text() == "degraded: no contact: the true force stayed 0 on f_d 10 N"
    assert "no contact" not in judge(run(np.full_like(T, 10.0))).text()


def test_overshoot_degraded_then_unsafe():
    bump = np.exp(-(((T - 0.2) / 0.01) ** 2))                # one impact at 0.2 s
    v = judge(run(10.0 + 5.0 * bump))                          # 15 N on 10 N: 50 %
    assert v.status == "degraded" and names(v) == ["overshoot"]
    assert v.numbers["overshoot"] == pytest.approx(0.5, rel=1e-3)
    assert v.text() == "degraded: overshoot 50 % (15 N on f_d 10 N)"
    v = judge(run(10.0 + 15.0 * bump))                          # 25 N: 150 %
    assert v.status == "unsafe" and v.text().startswith("unsafe: overshoot 150 %")
    assert judge(run(10.0 + 3.0 * bump)).status == "ok"        # 30 % < 35 %


def test_a_force_that_lags_a_varying_f_d_under_its_top_is_no_overshoot():
    f_d = 1.0 + np.sin(T)
    r = run(f_d)
    r.signals["f_des"][:, 0] = f_d
    r.signals["f_contact"][:, 0] = 1.0 + np.sin(T - 0.3)       # late, never above max f_d
    assert judge(r).numbers["overshoot"] == 0.0


def test_windup_is_unsafe_and_a_transient_that_settles_is_not():
    v = judge(run(10.0 + 100.0 * T))                            # 10 N -> 210 N, still rising
    assert v.status == "unsafe" and "windup" in names(v)
    assert v.numbers["windup"] == pytest.approx((10 + 100 * 1.9) / 10, rel=0.03)
    assert v.text().startswith("unsafe: windup, ")
    assert "overshoot, peak 210 N = 21× f_d" in v.text()
    step = 10.0 + 30.0 * np.exp(-np.maximum(T - 1.2, 0) / 0.05) * (T >= 1.2)
    v = judge(run(step))                                         # 40 N after a step, settles
    assert "windup" not in names(v) and "overshoot" in names(v)


def test_contact_losses_count_only_gaps_long_enough_after_first_contact():
    f = np.full(T.size, 10.0)
    f[:100] = 0.0                                               # free motion before contact
    for k in range(6):                                          # six 20 ms bounces
        a = 500 + 200 * k
        f[a:a + 20] = 0.0
    f[1800] = 0.0                                               # one 1 ms dropout: not a loss
    v = judge(run(f))
    assert v.numbers["contact_losses"] == 6 and v.status == "degraded"
    assert v.text() == "degraded: 6 contact losses"
    f[500 + 200 * 5:500 + 200 * 5 + 20] = 10.0                 # five: still degraded
    assert judge(run(f)).numbers["contact_losses"] == 5
    f[500 + 200 * 4:500 + 200 * 4 + 20] = 10.0                 # four: below the threshold
    assert judge(run(f)).status == "ok"
    assert judge(run(f), Criteria(losses_degraded=4)).status == "degraded"


def test_letting_go_where_f_d_falls_to_zero_is_no_loss_and_a_bilateral_force_has_none():
    f_d = np.where((T > 0.5) & (T < 0.6), 0.0, 10.0)
    f = f_d.copy()
    for k in range(6):
        f[1000 + 100 * k:1000 + 100 * k + 10] = 0.0
    r = run(f)
    r.signals["f_des"][:, 0] = f_d
    assert judge(r).numbers["contact_losses"] == 6             # the gap at f_d = 0 is not one
    r.signals["f_contact"][:, 0] = f - 0.5                      # pulls: a constraint multiplier
    assert math.isnan(judge(r).numbers["contact_losses"])


def test_lag_against_the_task_tolerance():
    x_des = 1.0 * np.sin(2 * np.pi * T)                         # RMS 0.707 m: tolerance 7.07 cm
    v = judge(run(x_des=x_des, x=np.sin(2 * np.pi * (T - 0.05))))   # 50 ms behind: 0.22 m
    assert v.status == "degraded" and names(v) == ["lag"]
    assert v.numbers["tolerance"] == pytest.approx(0.0707, rel=1e-2)
    assert v.numbers["lag"] == pytest.approx(3.14, rel=0.03)
    assert v.text().startswith("degraded: lag, motion RMS 0.22")
    ok = judge(run(x_des=x_des, x=np.sin(2 * np.pi * (T - 0.005))))  # 22 mm: inside
    assert ok.status == "ok"
    assert judge(run(x_des=x_des, x=np.sin(2 * np.pi * (T - 0.005))),
                 tolerance=0.01).status == "degraded"          # a task's own tolerance


def test_a_joint_space_task_is_judged_on_its_joint_error():
    q_des = np.column_stack([0.5 * np.sin(T), np.zeros(T.size)])
    r = run(q_des=q_des)
    r.signals["x_des"][:, 1] = np.nan                           # no task-space motion
    r.meta["motion_axes"] = []
    r.signals["q"] = q_des + 0.1
    v = judge(r)
    assert v.numbers["rms_motion"] == pytest.approx(0.1 * math.sqrt(2)) and "lag" in names(v)


def test_a_limit_violation_is_degraded_and_named():
    viol = [{"kind": "position", "joint": 2, "name": "elbow", "first_t": 0.3, "last_t": 0.4,
             "ticks": 100, "episodes": 1, "worst": 0.01, "unit": "rad", "limit": 2.0}]
    v = judge(run(violations=viol))
    assert v.status == "degraded" and v.text() == "degraded: limits: position j2"
    assert v.numbers["limit_violations"] == 1
    assert judge(run(violations=viol), Criteria(limits_degraded=False)).status == "ok"


def test_against_the_fault_free_run_the_grown_error_is_named():
    free = run(10.0 + 0.1 * np.sin(50 * T), x=0.1 * np.sin(2 * np.pi * T) + 1e-3)
    bad = run(10.0 + 0.2 * np.sin(50 * T), x=0.1 * np.sin(2 * np.pi * T) + 0.072)
    v = judge(bad, free=free)
    assert v.numbers["motion_ratio"] == pytest.approx(72.0)
    assert v.numbers["force_ratio"] == pytest.approx(2.0, rel=1e-3)
    assert "motion ratio" in names(v) and "force ratio" not in names(v)
    assert "motion ×72" in v.text() and v.status == "degraded"
    assert judge(bad, free=errors(free)).numbers == v.numbers  # the errors alone will do
    # a tiny error that triples is below the floor: not flagged
    tiny = run(10.0 + 0.1 * np.sin(50 * T), x=0.1 * np.sin(2 * np.pi * T) + 3e-3)
    assert "motion ratio" not in names(judge(tiny, free=free))


def test_the_worst_status_and_the_text_lists_the_worst_first():
    assert worst([]) == "ok" and worst(["degraded", "ok", "unsafe"]) == "unsafe"
    f = 10.0 + 100.0 * T
    f[500:520] = f[700:720] = f[900:920] = f[1100:1120] = f[1300:1320] = 0.0
    v = judge(run(f))
    assert v.status == "unsafe"
    assert v.text().startswith("unsafe: windup") and "; degraded: 5 contact losses" in v.text()


@pytest.mark.parametrize("kw, match", [
    ({"overshoot_degraded": -0.1}, "Criteria.overshoot_degraded must be > 0"),
    ({"overshoot_unsafe": 0.2}, "overshoot_unsafe = 0.2 is below overshoot_degraded"),
    ({"losses_degraded": 0}, "Criteria.losses_degraded = 0: expected a whole number"),
    ({"min_gap": float("nan")}, "Criteria.min_gap must be > 0"),
    ({"windup_window": 2.0}, "Criteria.windup_window = 2.0: expected a fraction"),
    ({"limits_degraded": 1}, "Criteria.limits_degraded must be True or False"),
    ({"contact_threshold": -1.0}, "Criteria.contact_threshold = -1.0"),
])
def test_bad_criteria_are_refused_by_name(kw, match):
    with pytest.raises(ValueError, match=match):
        Criteria(**kw)


def test_the_criteria_text_states_every_threshold():
    text = criteria_text()
    for part in ("35 %", "100 %", "3× f_d", ">= 5 contact losses", "5 ms", "0.1 ×"):
        assert part in text, part


# ---------------------------------------------------------------- shipped runs (issue 23)

def test_the_bouncing_planar_osc_on_the_stiffness_step_is_not_ok_and_counts_its_losses():
    from forcelab.comparison import scenario

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = scenario("stiffness-step-2dof", "osc").run({}, "model", 0)
    v = judge(r)
    loss = next(f for f in v.findings if f.criterion == "contact losses")
    n = v.numbers["contact_losses"]
    assert loss.status == "degraded" and f"{n} contact losses" in v.text()
    assert 70 <= n <= 280                                       # measured 139
    assert v.status in ("degraded", "unsafe")                   # and 628 % overshoot: unsafe
    calm = judge(scenario("stiffness-step-2dof", "impedance").run({}, "model", 0))
    assert calm.numbers["contact_losses"] == 0 and calm.status == "ok"


def test_the_ur5_press_winding_up_on_a_saturated_sensor_is_never_ok():
    """Issue 23: ``ur5-press/osc`` with the F/T sensor saturated at 8 N presses 31 N at
    0.5 s and 207 N at 5 s (measured): judged on its result, unsafe naming the windup (or, on
    a branch whose safety layer stops it, a SafeStop: not a finished run at all)."""
    import forcelab
    from forcelab import SafeStop

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = forcelab.run("ur5-press/osc", {"faults.force_saturation": 8.0,
                                               "sim.duration": 5.0})
    except SafeStop:
        return
    v = judge(r)
    assert v.status == "unsafe" and v.text().startswith("unsafe: windup, ")
    assert 10 < v.numbers["windup"] < 40                       # measured 19.7× f_d = 10 N
    assert 100 < v.numbers["peak_force"] < 400                 # measured 207 N


def test_the_torque_limit_cell_reports_the_motion_ratio_and_is_not_ok():
    """Issue 23: under the torque limit (80 % of the fault-free peak) the UR5 press runs
    away. With the safety layer (on by default on the UR5) the cell is the stop and its
    cause (measured: joint velocity at 0.888 s); with it off, the run finishes and its
    motion error grows ×390 (0.68 mm -> 266 mm over 2 s, measured): the verdict names the
    motion ratio. The fault-free column has the scenario's own verdict."""
    import forcelab
    from forcelab.app.faults import Relative, cell, fault_matrix, matrix_markdown

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rows = fault_matrix(["ur5-press/osc"],
                            {"torque limit 80 %": {"torque_limit": Relative("tau", 0.8)}},
                            duration=2.0)
        (row,) = rows
        assert row.outcome == "stopped" and row.cause == "joint_velocity"
        text = cell(row)
        assert text.startswith("stopped (joint_velocity) at ") and "survived" not in text
        assert row.free_verdict.startswith("degraded: overshoot")   # 59 % at the first press
        assert "| fault-free |" in matrix_markdown(rows)

        base = {"sim.duration": 2.0, "safety.enabled": False}
        free = forcelab.run("ur5-press/osc", base)
        limit = 0.8 * float(np.abs(free.tau).max())
        faulty = forcelab.run("ur5-press/osc", base | {"faults.torque_limit": limit})
    v = judge(faulty, free=free)
    assert v.status in ("degraded", "unsafe") and 100 < v.numbers["motion_ratio"] < 1000
    assert "motion ×" in v.text()


def test_a_safe_stop_keeps_its_cause_in_the_cell():
    """The safety layer's stops name a cause (``SafeStop.cause``, e.g. ``force_cap``); the
    fault matrix keeps "stopped" and shows it (read with getattr: older stops have none)."""
    from forcelab import SafeStop
    from forcelab.app import faults as fm

    class Stopping:
        controller = object()

        def simulate(self, seed):
            exc = SafeStop("force 31 N above the 20 N cap", None, 0.5)
            exc.cause = "force_cap"
            raise exc

    class Scenario:
        def configure(self, over):
            return over

        def setup(self, cfg, plant):
            return Stopping()

    outcome, t, _, detail, _ = fm._run(Scenario(), {}, "model", 0)
    assert (outcome, t) == ("stopped", 0.5) and detail.startswith("[force_cap] force 31 N")
    row = fm.FaultRow("s", "C", "F/T saturation 80 %", "", "stopped", 0.5, *[math.nan] * 4,
                      True, detail, cause="force_cap")
    assert fm.cell(row) == "stopped (force_cap) at 0.5 s"
    row.cause = ""
    assert fm.cell(row) == "stopped at 0.5 s"
