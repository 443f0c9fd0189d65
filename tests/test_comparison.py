"""The comparison (issue 14): common tasks × every controller × both plants."""

import csv

import numpy as np
import pytest

from forcelab import comparison
from forcelab.comparison import (compare, controller_names, scenario, supported, task_names,
                                 write_comparison)
from forcelab.environments import SpringWall
from forcelab.scenario import realistic

SHORT = 0.15
#: One controller that runs on each task (its reference controller).
REFERENCE = {"wall-slide-2dof": "impedance", "free-to-contact-2dof": "parallel-force",
             "surface-circle-3dof": "impedance", "constrained-plane": "joint-pd",
             "panda-press": "osc", "ur5-press": "impedance",
             "stiffness-step-2dof": "hybrid-observer"}


def test_the_registry_names_every_task_of_the_issue_and_every_controller():
    assert set(task_names()) == set(REFERENCE)
    assert {"impedance", "parallel-force", "osc", "joint-pd", "hybrid-rbf",
            "hybrid-rbf-improved", "hybrid-observer", "impedance-fuzzy",
            "impedance-fuzzy-improved", "robust-hybrid", "hinf", "hinf-improved",
            "hinf-hybrid", "adaptive-admittance"} == set(controller_names())


@pytest.mark.filterwarnings("ignore:no contact in the whole run")   # 0.15 s from 5 cm away
@pytest.mark.parametrize("task", list(REFERENCE))
def test_each_task_runs_with_its_reference_controller_on_every_plant_it_supports(task):
    sc = scenario(task, REFERENCE[task])
    assert sc.name == f"{task}/{REFERENCE[task]}"
    for plant in comparison.TASKS[task].plants:
        res = sc.run({"sim.duration": SHORT}, plant, 0)
        assert res.t[-1] == pytest.approx(SHORT, abs=2e-3)
        assert np.all(np.isfinite(res.f_contact)) and np.all(np.isfinite(res.q))


def test_every_pair_is_supported_or_has_a_reason_and_every_controller_runs_somewhere():
    for c in controller_names():
        reasons = [supported(t, c) for t in task_names()]
        assert all(r is None or (isinstance(r, str) and r) for r in reasons)
        if c != "adaptive-admittance":
            assert None in reasons, c
    assert supported("ur5-press", "robust-hybrid").startswith("2-link regressor only")
    assert "wrist F/T sensor" in supported("constrained-plane", "parallel-force")
    assert "rigid constraint" in supported("wall-slide-2dof", "hinf")
    assert "human partner" in supported("wall-slide-2dof", "adaptive-admittance")
    assert supported("stiffness-step-2dof", "impedance", "mujoco") is None
    with pytest.raises(ValueError, match="robust-hybrid does not run on ur5-press: 2-link"):
        scenario("ur5-press", "robust-hybrid")


def test_the_table_has_a_row_for_every_triple_asked_supported_or_not(tmp_path):
    tasks, ctls, plants = ["wall-slide-2dof", "stiffness-step-2dof"], ["osc", "hinf"], \
        ["model", "mujoco"]
    rows = compare(tasks, ctls, plants, duration=SHORT)
    assert [(r.task, r.controller, r.plant) for r in rows] == [
        (t, c, p) for t in tasks for c in ctls for p in plants]
    status = {(r.task, r.controller, r.plant): r.status for r in rows}
    # finished and judged (over 0.15 s the start-up transient may make them degraded)
    ran = {k for k, r in zip(status, rows) if r.ran}
    assert {("wall-slide-2dof", "osc", "model"), ("wall-slide-2dof", "osc", "mujoco"),
            ("stiffness-step-2dof", "osc", "mujoco")} <= ran
    assert status[("wall-slide-2dof", "hinf", "model")].startswith("not supported: needs")
    ok = [r for r in rows if r.ran]
    assert all(np.isfinite(r.rms_force) and np.isfinite(r.iae_position) for r in ok)
    paths = write_comparison(tmp_path, rows)
    names = {p.name for p in paths}
    assert {"comparison.csv", "comparison.md", "overlay-wall-slide-2dof.png",
            "overlay-stiffness-step-2dof.png"} <= names
    with open(tmp_path / "comparison.csv") as fh:
        table = list(csv.reader(fh))
    assert len(table) == 1 + len(rows)
    assert "force RMS [N]" in table[0] and "peak impact force [N]" in table[0]


def test_a_diverging_controller_is_a_row_not_an_exception():
    rows = compare(["wall-slide-2dof"], ["impedance"], ["model"], duration=SHORT,
                   overrides={"impedance": {"controller.stiffness": (1e9, 1e9)}})
    assert rows[0].status.startswith("diverged at t = ")
    assert np.isnan(rows[0].rms_force)


def test_bad_names_are_refused_with_a_clear_message():
    with pytest.raises(ValueError, match="unknown comparison task 'wall'"):
        compare(["wall"], ["impedance"])
    with pytest.raises(ValueError, match="unknown comparison controller 'impedence'.*impedance"):
        compare(["wall-slide-2dof"], ["impedence"])
    with pytest.raises(ValueError, match="unknown plant 'bullet'"):
        compare(["wall-slide-2dof"], ["impedance"], ["bullet"])
    with pytest.raises(ValueError, match="unknown comparison controller"):
        scenario("wall-slide-2dof", "pid")
    with pytest.raises(ValueError, match="unknown comparison task"):
        supported("wall-slide", "impedance")


def test_the_realistic_twin_and_overrides_work_through_the_scenario():
    sc = realistic(scenario("wall-slide-2dof", "robust-hybrid"))
    assert sc.name == "wall-slide-2dof/robust-hybrid-realistic"
    cfg = sc.configure()
    assert cfg.nominal.mass_scale == pytest.approx(1 / 1.1)
    assert cfg.nominal.stiffness_scale == pytest.approx(1 / 0.8)
    assert cfg.sensors.force_noise_std == 0.05
    res = sc.run({"sim.duration": SHORT}, "model", 1)
    assert np.all(np.isfinite(res.tau))


def test_the_stiffness_step_multiplies_the_true_contact_stiffness_at_the_step_time():
    sc = scenario("stiffness-step-2dof", "impedance")
    res = sc.run({"sim.duration": 1.0}, "model", 0)        # step at 0.5 s, wall damping 0
    cfg = sc.configure({"sim.duration": 1.0})
    depth = res.x[:, 0] - cfg.environment.offset
    inside = depth > 1e-5
    k = np.full(len(res.t), np.nan)
    k[inside] = res.f_contact[inside, 0] / depth[inside]
    before = inside & (res.t < 0.5 - 1e-9)
    after = inside & (res.t >= 0.5)
    assert before.any() and after.any()
    np.testing.assert_allclose(k[before], 5000.0, rtol=1e-9)
    np.testing.assert_allclose(k[after], 50000.0, rtol=1e-9)


def test_the_mujoco_plant_follows_the_stiffness_step():
    """MuJoCo recalibrates its contact at the step: the force-per-depth of its own solver's
    contact force is 5 kN/m before and 50 kN/m after (medians measured 5022 and 50101; its
    soft contact adds some dynamics, so the median within 2 %)."""
    sc = scenario("stiffness-step-2dof", "impedance")
    res = sc.run({"sim.duration": 1.0}, "mujoco", 0)
    depth = res.x[:, 0] - sc.configure({}).environment.offset
    inside = depth > 1e-5
    k, t = res.f_contact[inside, 0] / depth[inside], res.t[inside]
    assert np.median(k[t < 0.5]) == pytest.approx(5000.0, rel=0.02)
    assert np.median(k[t >= 0.5]) == pytest.approx(50000.0, rel=0.02)


def test_a_wall_without_a_schedule_is_the_constant_wall_and_a_schedule_is_checked():
    x, xd = np.array([1.21, 0.3]), np.array([0.1, 0.0])
    a = SpringWall((1.0, 0.0), 1.2, 5000.0, 3.0)
    b = SpringWall((1.0, 0.0), 1.2, 5000.0, 3.0, stiffness_steps=((2.0, 1e4), (3.0, 2e4)))
    assert a.force(5.0, x, xd)[0] == 5000.0 * (1.21 - 1.2) + 3.0 * 0.1
    assert b.force(1.0, x, xd)[0] == a.force(1.0, x, xd)[0]
    assert [b.stiffness_at(t) for t in (0.0, 2.0, 2.5, 3.0)] == [5000.0, 1e4, 1e4, 2e4]
    with pytest.raises(ValueError, match="time order"):
        SpringWall((1.0, 0.0), 1.2, 5000.0, stiffness_steps=((3.0, 1e4), (2.0, 2e4)))
    with pytest.raises(ValueError, match="K_e"):
        SpringWall((1.0, 0.0), 1.2, 5000.0, stiffness_steps=((3.0, -1.0),))


def test_the_contact_metrics_read_a_bounce():
    from forcelab import metrics

    t = np.linspace(0.0, 1.0, 11)
    f = np.array([0, 0, 3, 9, 0, 0, 4, 5, 5, 5, 5], float)
    assert metrics.contact_losses(f) == 1
    assert metrics.peak_impact_force(t, f, window=0.15) == 9.0
    assert np.isnan(metrics.peak_impact_force(t, np.zeros(11)))
    assert metrics.overshoot(f, 5.0) == pytest.approx(0.8)
    assert metrics.steady_state_error(t, f - 5.0, 0.3) == 0.0
    table = np.column_stack([np.zeros(11), -f, np.zeros(11)])
    np.testing.assert_array_equal(metrics.normal_force(table, np.tile([0, -10.0, 0], (11, 1))), f)


# ------------------------------------------------------------------ the CLI
def test_cli_compare_writes_one_row_per_pair_and_says_why(tmp_path):
    from typer.testing import CliRunner

    from forcelab.cli import app

    res = CliRunner().invoke(app, ["compare", "--tasks", "wall-slide-2dof", "--controllers",
                                   "impedance,joint-pd", "--duration", "0.2", "--out",
                                   str(tmp_path)])
    assert res.exit_code == 0, res.output
    rows = (tmp_path / "comparison.csv").read_text().splitlines()
    assert len(rows) == 1 + 2
    # 0.2 s: the arm has not reached the wall yet, and the verdict says so
    assert "degraded: no contact" in rows[1]
    assert "not supported: needs a joint-space reference" in rows[2]
    assert (tmp_path / "overlay-wall-slide-2dof.png").stat().st_size > 0


def test_cli_compare_estimators_and_bad_input(tmp_path):
    from typer.testing import CliRunner

    from forcelab.cli import app

    runner = CliRunner()
    res = runner.invoke(app, ["compare", "--estimators", "--tasks", "wall-slide",
                              "--estimator-names", "wrist-ft", "--duration", "0.2",
                              "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert "wrist-ft" in (tmp_path / "estimators.csv").read_text()
    for bad in (["--plant", "nope"], ["--tasks", "nope"], ["--controllers", "nope"],
                ["--duration", "-1"], ["--estimator-names", "wrist-ft"],
                ["--estimators", "--controllers", "osc"]):
        res = runner.invoke(app, ["compare", *bad, "--out", str(tmp_path / "x")])
        assert res.exit_code == 2, (bad, res.output)


# ------------------------------------------------------------------ verdicts (issue 23)

def test_a_finished_row_carries_its_verdict_and_parallel_force_lag_is_seen(tmp_path):
    """Under Chiaverini & Sciavicco's regulation form (``damping_form = "velocity"``, the
    law the planar arms ran before issue 23) ParallelForcePosition lags the 1 m circle by
    0.164 m RMS (measured; impedance 7.5 mm): its row is degraded naming the lag, never ok;
    the impedance row has no lag."""
    rows = compare(["surface-circle-3dof"], ["parallel-force", "impedance"],
                   overrides={"parallel-force": {"controller.damping_form": "velocity"}})
    pf, imp = rows
    assert pf.verdict == "degraded" and not pf.ok and pf.ran
    assert "lag, motion RMS" in pf.status and 1.3 < pf.lag < 6.0
    assert "lag" not in imp.status and imp.lag < 0.3 and imp.ran
    write_comparison(tmp_path, rows)
    with open(tmp_path / "comparison.csv") as fh:
        table = list(csv.DictReader(fh))
    assert [r["verdict"] for r in table] == [pf.verdict, imp.verdict]
    assert table[0]["status"] == pf.status and "force overshoot [%]" in table[0]


def test_compare_prints_a_ranked_summary_per_task_naming_the_criteria(tmp_path):
    from typer.testing import CliRunner

    from forcelab.cli import app

    res = CliRunner().invoke(app, ["compare", "--tasks", "stiffness-step-2dof", "--controllers",
                                   "impedance,osc,hinf", "--out", str(tmp_path / "c")])
    assert res.exit_code == 0, res.output
    lines = res.output.splitlines()
    head = next(i for i, ln in enumerate(lines) if ln.startswith("stiffness-step-2dof on model"))
    assert "1 ok" in lines[head] and "1 not supported" in lines[head]
    first, second = lines[head + 1], lines[head + 2]
    assert first.lstrip().startswith("1. impedance") and " ok " in first + " "
    assert second.lstrip().startswith("2. osc") and "contact losses" in second
    assert "hinf" not in lines[head + 3]                       # cannot run: counted only
    crit = next(ln for ln in lines if ln.startswith("ranked by verdict"))
    for word in ("overshoot", "windup", "contact losses", "tolerance", "joint-limit"):
        assert word in crit, word
