"""Issue 24 item 1, the rest: ``compare`` by catalog names, the pairs' realistic twins by
name, and aliases that carry the comparison pairs' keys. Runs are 0.2 s (each costs seconds
on a loaded 2-core machine)."""

import csv
import pickle

import numpy as np
import pytest
from typer.testing import CliRunner

from forcelab import scenarios
from forcelab.cli import app
from forcelab.config import flatten
from forcelab.scenario import REALISTIC

runner = CliRunner()
SHORT = {"sim.duration": 0.2}


def _keys(sc) -> dict:
    return {p.key: p.value for p in flatten(sc.config)}


def _same_signals(a, b):
    assert sorted(a.signals) == sorted(b.signals)
    for k in a.signals:
        assert np.array_equal(a[k], b[k], equal_nan=True), k


# ------------------------------------------------------------------ compare by name
def test_cli_compare_takes_catalog_names_into_one_table(tmp_path):
    res = runner.invoke(app, ["compare", "wall-slide-2dof/impedance", "zhou/config-a",
                              "--duration", "0.2", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    with open(tmp_path / "comparison.csv") as fh:
        rows = list(csv.DictReader(fh))
    # the alias lands in its task's group; Paper B's scenario is the pair an alias names
    assert [(r["task"], r["controller"]) for r in rows] == [
        ("wall-slide-2dof", "impedance"), ("constrained-plane", "hinf")]
    assert all(r["verdict"] in ("ok", "degraded", "unsafe") for r in rows)
    assert rows[1]["position on"] == "joints [rad]"
    assert (tmp_path / "overlay-constrained-plane.png").stat().st_size > 0
    assert "wall-slide-2dof on model" in res.output and "constrained-plane on model" in res.output


def test_cli_compare_refuses_an_unknown_name_in_one_line(tmp_path):
    res = runner.invoke(app, ["compare", "wall-slide-2dof/impedence", "--out", str(tmp_path)])
    assert res.exit_code == 2
    assert "unknown scenario 'wall-slide-2dof/impedence'" in res.output
    assert "did you mean" in res.output and "wall-slide-2dof/impedance" in res.output
    assert not (tmp_path / "comparison.csv").exists()
    res = runner.invoke(app, ["compare", "zhou/config-a", "--estimators"])
    assert res.exit_code == 2 and "--estimators" in res.output
    res = runner.invoke(app, ["compare", "zhou/config-a", "--tasks", "wall-slide",
                              "--out", str(tmp_path)])
    assert res.exit_code == 2 and "unknown task 'wall-slide'" in res.output


def test_a_named_run_is_the_grids_row_and_a_paper_scenario_gets_its_studys_group():
    from forcelab.app.compare import compare

    rows = compare(["du-zhu/transition-2dof", "wall-slide-2dof/impedance"],
                   tasks=["wall-slide-2dof"], controllers=["impedance"], duration=0.2)
    # the named pair is the grid's own row (not run twice); the paper scenario that no
    # pair runs forms the group of its study, measured on its reference's axes
    assert [(r.task, r.controller) for r in rows] == [("wall-slide-2dof", "impedance"),
                                                       ("du-zhu", "transition-2dof")]
    paper = rows[1]
    assert paper.ran and paper.position_on == "task y [m]" and np.isfinite(paper.rms_force)
    with pytest.raises(ValueError, match="unknown scenario 'nope'"):
        compare(["nope"])


def test_an_alias_by_name_and_its_pair_in_the_grid_give_the_same_row():
    from forcelab.app.compare import compare

    named = compare(["wall-slide-2dof/hybrid-observer"], duration=0.2)[0]
    grid = compare(tasks=["wall-slide-2dof"], controllers=["hybrid-observer"], duration=0.2)[0]
    for k in ("rms_force", "rms_position", "iae_force", "control_effort", "chattering"):
        assert getattr(named, k) == getattr(grid, k), k


# ------------------------------------------------------------------ realistic twins
def test_every_pair_and_alias_has_a_realistic_twin_by_name():
    twins = scenarios.twin_names()
    assert len(twins) == len(scenarios.pair_names()) + len(scenarios.ALIASES)
    sc = scenarios.get("free-to-contact-2dof/osc-realistic")
    assert sc.name == "free-to-contact-2dof/osc-realistic" and sc is scenarios.get(sc.name)
    assert "realistic condition" in sc.summary
    # an alias's twin is its target's twin: its name and every key of the target's twin
    twin = scenarios.get("wall-slide-2dof/impedance-realistic")
    target = scenarios.get("baseline/impedance-wall-realistic")
    assert twin.name == target.name
    mine, theirs = _keys(twin), _keys(target)
    assert {k: mine[k] for k in theirs} == theirs
    assert set(mine) - set(theirs) == {"nominal.stiffness_scale"}
    _same_signals(twin.run(SHORT), target.run(SHORT))
    with pytest.raises(ValueError, match="did you mean .*wall-slide-2dof/impedance-realistic"):
        scenarios.get("wall-slide-2dof/impedance-realstic")


def test_a_pairs_twin_differs_from_its_pair_in_the_realistic_conditions_keys_only():
    """The twin's controller is built from the mismatched nominal model (masses 10 % low
    and spread, centres of mass off), the plant from the true one."""
    pair, twin = (scenarios.get(n) for n in ("wall-slide-2dof/osc",
                                             "wall-slide-2dof/osc-realistic"))
    a, b = _keys(pair), _keys(twin)
    assert set(a) == set(b)
    changed = {k for k in a if a[k] != b[k]}
    assert changed and changed <= set(REALISTIC) | {
        "sensors.encoder_noise_std", "sensors.force_noise_std",
        "sensors.motor_encoder_noise_std", "sensors.velocity_noise_std",
        "sensors.torque_noise_std"}
    assert b["nominal.mass_scale"] == pytest.approx(1 / 1.1)
    exact, real = pair.setup(), twin.setup()
    m_true = [float(I.mass) for I in list(exact.plant.robot.model.inertias)[1:]]
    assert [float(I.mass) for I in list(real.plant.robot.model.inertias)[1:]] == m_true
    m_exact = [float(I.mass) for I in list(exact.controller.robot.model.inertias)[1:]]
    m_real = [float(I.mass) for I in list(real.controller.robot.model.inertias)[1:]]
    assert m_exact == m_true
    ratio = np.array(m_real) / np.array(m_true)
    # 1/1.1 with a 5 % per-link spread (seeded): within 3 sigma, and not the exact model
    assert np.all(np.abs(ratio - 1 / 1.1) < 3 * 0.05 / 1.1) and np.all(ratio < 1.0)


def test_a_twin_runs_through_run_sweep_and_faults_by_name(tmp_path):
    res = runner.invoke(app, ["run", "free-to-contact-2dof/osc-realistic", "--set",
                              "sim.duration=0.2", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "free-to-contact-2dof_osc-realistic" / "result.npz").is_file()
    res = runner.invoke(app, ["sweep", "wall-slide-2dof/impedance-realistic", "--grid",
                              "nominal.stiffness_scale=1,1.2", "--set", "sim.duration=0.2",
                              "--no-plot", "--out", str(tmp_path / "sw")])
    assert res.exit_code == 0, res.output
    from forcelab.app.faults import fault_matrix

    rows = fault_matrix(["free-to-contact-2dof/osc-realistic"],
                        {"NaN 1 %": {"nan_rate": 0.01}}, duration=0.2)
    assert {r.scenario for r in rows} == {"free-to-contact-2dof/osc-realistic"}


# ------------------------------------------------------------------ aliases carry the keys
def test_an_alias_has_every_key_of_its_pair_and_of_its_target():
    from forcelab import comparison

    for alias, target in scenarios.ALIASES.items():
        mine = _keys(scenarios.get(alias))
        pair = _keys(comparison.scenario(*alias.split("/")))
        assert set(pair) | set(_keys(scenarios.get(target))) == set(mine), alias
    sc = scenarios.get("wall-slide-2dof/impedance")
    assert pickle.loads(pickle.dumps(sc.config)) == sc.config      # named classes only


def test_set_stiffness_scale_works_on_an_alias_as_on_its_pair(tmp_path):
    """``nominal.stiffness_scale`` was refused on an alias; the impedance law is told no
    stiffness, so 1.2 changes neither run, and both stay the target's, bit for bit."""
    from forcelab import comparison

    over = {**SHORT, "nominal.stiffness_scale": 1.2}
    alias = scenarios.run("wall-slide-2dof/impedance", over)
    pair = comparison.scenario("wall-slide-2dof", "impedance").run(over)
    target = scenarios.run("baseline/impedance-wall", SHORT)
    _same_signals(alias, target)
    _same_signals(pair, target)
    assert alias.meta["config"]["nominal"]["stiffness_scale"] == 1.2
    res = runner.invoke(app, ["run", "wall-slide-2dof/impedance", "--set", "sim.duration=0.2",
                              "--set", "nominal.stiffness_scale=1.2", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    # a pair whose controller is told the stiffness (Paper C's k_e hat) does change
    base = scenarios.run("wall-slide-2dof/robust-hybrid", SHORT)
    told = scenarios.run("wall-slide-2dof/robust-hybrid", over)
    assert not np.array_equal(base.tau, told.tau)


def test_compare_set_reaches_every_run_that_has_the_key_and_refuses_one_none_has():
    from forcelab.app.compare import compare

    names = ["wall-slide-2dof/impedance", "wall-slide-2dof/robust-hybrid"]
    base = compare(names, duration=0.2)
    told = compare(names, duration=0.2, common={"nominal.stiffness_scale": 1.2})
    # the alias's impedance law is told no stiffness: the same row; Paper C's k_e hat moves
    assert told[0].rms_force == base[0].rms_force and told[0].chattering == base[0].chattering
    assert told[1].chattering != base[1].chattering
    res = runner.invoke(app, ["compare", "zhou/config-a", "--set", "nominal.stiffness_scale=1.2",
                              "--duration", "0.2"])
    assert res.exit_code == 2
    assert "no run of this comparison has the parameter 'nominal.stiffness_scale'" in res.output
