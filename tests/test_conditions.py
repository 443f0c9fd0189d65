"""Claims under a mismatch no doc names, and on MuJoCo under the realistic condition.

The realistic condition's values are written in the docs; nothing is tuned to them. Here a
different mismatch (masses +6 % in the controller's model, K̂_e −10 %, drive compliance
±2–3 %) must leave each claim standing, or move the error exactly where the model error
says it should. MuJoCo runs are graded on MuJoCo's own contact forces.
"""

import numpy as np
import pytest

import forcelab
from forcelab.metrics import rms, task_errors
from forcelab.studies.du_zhu.report import errors
from forcelab.studies.huang.report import metrics as huang_metrics
from forcelab.studies.robust_hybrid.report import PAPER_BOUND_F, PAPER_BOUND_X, run_metrics

pytestmark = pytest.mark.slow
UNNAMED = {"nominal.mass_scale": 1.06}


def late_mean_force_error(res, window=2.0):
    late = res.t >= res.t[-1] - window
    return float(np.mean((res.f_contact - res.f_des)[late]))


@pytest.mark.parametrize("plant", ["model", "mujoco"])
def test_sensorless_force_error_sits_at_the_drive_calibration_floor(plant):
    """Paper B's hybrid estimate inverts the drive law: a compliance the controller believes
    2 % too high reads the torque 2 % low, so λ settles |Δ|·λ_d = 0.12 N above λ_d
    (measured +0.130 N on both plants; the exact model gives 8e-5 N)."""
    res = forcelab.run("zhou/config-b-hybrid", {"nominal.drive_scale": 1.02}, plant=plant)
    assert late_mean_force_error(res) == pytest.approx(0.02 * 6.0, rel=0.25)


def test_paper_c_bounds_hold_under_an_unnamed_mismatch_and_not_under_the_realistic_one():
    """The sat law keeps §V's bounds under a model error alone; the realistic condition (an
    F/T bias, unmodelled friction and per-link errors on top) breaks the force bound on both
    plants (measured 0.758 N model, 0.853 N MuJoCo, against 0.56 N) while the motion stays
    inside its own (0.0242 m against 0.028 m)."""
    # k̂_e = 0.72 × true: §V's own 0.8 less 10 %
    res = forcelab.run("robust-hybrid/sat", {**UNNAMED, "nominal.stiffness_scale": 0.72})
    m = run_metrics(res)                       # measured 4.5e-3 m, 0.089 N
    assert 3e-3 < m["final_ex"] < 6e-3 and 0.06 < m["final_ef"] < 0.12
    for plant in ("model", "mujoco"):
        m = run_metrics(forcelab.run("robust-hybrid/sat-realistic", plant=plant))
        assert 0.02 < m["final_ex"] < PAPER_BOUND_X, plant
        assert PAPER_BOUND_F < m["final_ef"] < 1.2, plant


def test_paper_a_improved_estimate_degrades_with_the_model_error():
    """The momentum-residual teacher uses the nominal M, C, G: a 6 % mass error leaves a
    0.19 N RMS force error (exact model: 0.0085 N); under the realistic condition 1.02 N,
    and MuJoCo's calibrated wall agrees with the model plant (1.04 N)."""
    e = errors(forcelab.run("du-zhu/method1-2dof-improved", UNNAMED))
    assert 0.15 < e["rms_force_after_1s"] < 0.24                # measured 0.192 N
    model = errors(forcelab.run("du-zhu/method1-2dof-improved-realistic"))
    mj = errors(forcelab.run("du-zhu/method1-2dof-improved-realistic", plant="mujoco"))
    assert 0.8 < model["rms_force_after_1s"] < 1.25
    assert mj["rms_force_after_1s"] == pytest.approx(model["rms_force_after_1s"], rel=0.05)


def test_paper_d_improved_on_mujoco_under_the_realistic_condition():
    sc = forcelab.scenarios.get("huang/subject-1-improved-realistic")
    m = huang_metrics(sc.run(None, "mujoco"), sc.config)
    assert 0.007 < m["final_error"] < 0.012         # measured 0.0093 rad
    assert m["rms_force_last5"] < 0.85 * m["rms_force_first5"]      # measured 0.774
    assert 0.02 < m["stiffness_rel_err_last5"] < 0.05               # measured 0.036


def test_parallel_force_control_on_mujoco_under_the_realistic_condition():
    """The 0.1 N F/T bias is tracked as force: the true force settles 0.1 N low, and where
    f_d = 1 + sin t nears zero the loop asks for a negative force and leaves the wall
    (measured 0.270 N RMS on MuJoCo, 0.265 N on the model plant; 0.0062 N exact)."""
    res = forcelab.run("baseline/parallel-force-wall-realistic", plant="mujoco")
    assert 0.18 < rms(task_errors(res)[1], res.t, 1.0) < 0.36
