"""Scenario registry, configuration overrides, baseline scenarios and the CLI."""

import numpy as np
import pytest
from typer.testing import CliRunner

import forcelab
from forcelab import metrics, scenarios
from forcelab.cli import app
from forcelab.config import apply_overrides, parse_assignments

REQUIRED_KEYS = ("sim.duration", "sim.dt_control", "environment.stiffness",
                 "sensors.force_noise_std", "plant.payload_mass")


def test_registry_lists_and_describes():
    assert {"baseline/impedance-wall", "baseline/parallel-force-wall"} <= set(scenarios.names())
    params = {p.key: p for p in scenarios.describe("baseline/impedance-wall")}
    assert params["environment.stiffness"].unit == "N/m"
    assert params["sim.duration"].value == 10.0
    assert "baseline" in scenarios.groups()


@pytest.mark.parametrize("name", scenarios.names())
def test_contact_scenarios_accept_the_common_keys(name):
    keys = {p.key for p in scenarios.describe(name)}
    required = set(REQUIRED_KEYS)
    if any(k.startswith("constraint.") for k in keys):  # rigid constraints have no stiffness
        required.discard("environment.stiffness")
    assert required <= keys, required - keys


def test_overrides_are_typed_and_validated():
    cfg = scenarios.config("baseline/impedance-wall", {"environment.stiffness": "2500",
                                                       "robot.masses": "(2, 1)",
                                                       "sim.substeps": "2"})
    assert cfg.environment.stiffness == 2500.0 and cfg.robot.masses == (2.0, 1.0)
    assert cfg.sim.substeps == 2
    with pytest.raises(ValueError, match="unknown parameter 'environment.stifness'"):
        scenarios.config("baseline/impedance-wall", {"environment.stifness": 1})
    with pytest.raises(ValueError, match="sim.substeps = 1.5: expected an integer >= 0"):
        scenarios.config("baseline/impedance-wall", {"sim.substeps": "1.5"})
    with pytest.raises(ValueError, match="cannot read"):
        scenarios.config("baseline/impedance-wall", {"environment.stiffness": "stiff"})
    assert parse_assignments(["a.b=1", "c = x=y"]) == {"a.b": "1", "c": "x=y"}
    with pytest.raises(ValueError, match="key=value"):
        parse_assignments(["oops"])
    assert apply_overrides(cfg, None) is cfg


@pytest.mark.parametrize("name, key, close", [
    ("baseline/impedance-wall", "environment.stifness", "environment.stiffness"),
    ("zhou/config-a-hybrid", "drive.L_f0", "drive.L_fo"),
    ("du-zhu/method2-3dof-improved", "controller.teacher.bandwith",
     "controller.teacher.bandwidth"),
])
def test_unknown_key_names_close_matches_briefly(name, key, close):
    with pytest.raises(ValueError) as exc:
        scenarios.config(name, {key: 1})
    msg = str(exc.value)
    assert msg.startswith(f"unknown parameter {key!r}; did you mean {close}")
    assert len(msg) <= 300 and msg.count(",") <= 4, msg


@pytest.mark.parametrize("overrides, match", [
    ({"environment.stiffness": -10}, r"environment.stiffness = -10.0: expected a finite "
                                     r"number > 0 \[N/m\]"),
    ({"robot.masses": (-1.0, 1.0)}, r"robot.masses = \(-1.0, 1.0\): expected"),
    ({"task.y_amplitude": 3.0}, "leaves the workspace"),
    ({"plant.payload_mass": -0.1}, "payload_mass"),
    ({"controller.stiffness": (-1.0, 2000.0)}, "controller.stiffness"),
])
def test_bad_scenario_inputs_are_rejected_clearly(overrides, match):
    with pytest.raises(ValueError, match=match):
        forcelab.run("baseline/impedance-wall", overrides)


def test_run_applies_the_overrides_once(monkeypatch):
    import forcelab.scenario as scenario_module

    calls = []
    real = scenario_module.apply_overrides
    monkeypatch.setattr(scenario_module, "apply_overrides",
                        lambda cfg, ov: calls.append(ov) or real(cfg, ov))
    forcelab.run("baseline/impedance-wall", {"sim.duration": 0.01})
    assert calls == [{"sim.duration": 0.01}]


def test_unknown_scenario_and_plant():
    with pytest.raises(ValueError, match=r"unknown scenario 'nope' \(\d+ are known\)"):
        forcelab.run("nope")
    with pytest.raises(ValueError, match="did you mean baseline/impedance-wall"):
        forcelab.run("baseline/impedence-wall")
    with pytest.raises(ValueError, match="unknown plant 'gazebo'"):
        forcelab.run("baseline/impedance-wall", plant="gazebo")


@pytest.fixture(scope="module")
def baselines():
    return {n: forcelab.run(n) for n in ("baseline/impedance-wall", "baseline/parallel-force-wall")}


#: Measured (the same to 1e-15 on SkylakeX, Haswell and Sandybridge): RMS position error
#: after 1 s [m] and max force error over the last 5 s [N] on the true signals. The parallel
#: law's position loop is the impedance law's since issue 23 (damping on ẋ_d − ẋ; it damped
#: −ẋ and lagged y_d = 0.5 sin t by 0.01587 m RMS).
BASELINE_ERRORS = {"baseline/impedance-wall": (1.854e-4, 0.5143),
                   "baseline/parallel-force-wall": (1.854e-4, 0.01251)}


def test_baselines_track_force_and_position_on_true_signals(baselines):
    for name, res in baselines.items():
        e_x, e_f = metrics.task_errors(res)
        ex, ef = BASELINE_ERRORS[name]
        assert 0.8 * ex < metrics.rms(e_x, res.t, 1.0) < 1.25 * ex, name
        assert 0.8 * ef < metrics.final_window_max(res.t, e_f, 5.0) < 1.25 * ef, name
        assert np.all(res.f_contact[:, 0] >= 0)
    # the force integral of the parallel scheme removes the impedance's steady force error
    imp, par = baselines["baseline/impedance-wall"], baselines["baseline/parallel-force-wall"]
    rms_imp = metrics.rms(metrics.task_errors(imp)[1], imp.t, 1.0)
    rms_par = metrics.rms(metrics.task_errors(par)[1], par.t, 1.0)
    assert rms_par < 0.09 * rms_imp         # measured 0.0062 / 0.1416 N = 0.044


def test_impedance_force_matches_series_stiffness_prediction(baselines):
    # f = f_d K_e / (K_e + K_n) at quasi-static equilibrium (see CartesianImpedance), while in
    # firm contact; near f_d = 0 (t ≈ 3π/2) the arm's own dynamics lift it off the wall.
    res = baselines["baseline/impedance-wall"]
    ratio = 5000.0 / (5000.0 + 100.0)
    firm = (res.t > 2.0) & (res.f_des[:, 0] > 0.6)
    np.testing.assert_allclose(res.f_contact[firm, 0], ratio * res.f_des[firm, 0], atol=0.25)
    assert np.any(res.f_contact[res.t > 2.0, 0] == 0.0)  # the lift-off is real, and logged


def test_payload_override_reaches_only_the_true_plant():
    setup = scenarios.build("baseline/impedance-wall", {"plant.payload_mass": 0.5})
    q = np.zeros(2)
    assert setup.plant.robot.mass_matrix(q)[0, 0] > setup.controller.robot.mass_matrix(q)[0, 0]


runner = CliRunner()


def test_cli_list_describe_and_errors():
    res = runner.invoke(app, ["list"])
    assert res.exit_code == 0 and "baseline/impedance-wall" in res.output
    res = runner.invoke(app, ["describe", "baseline/impedance-wall"])
    assert res.exit_code == 0 and "environment.stiffness" in res.output
    for args in (["describe", "nope"], ["run", "nope"],
                 ["run", "baseline/impedance-wall", "--set", "bogus.key=1"],
                 ["run", "baseline/impedance-wall", "--set", "environment.stiffness=-1"],
                 ["reproduce", "nope"]):
        res = runner.invoke(app, args)
        assert res.exit_code == 2, args
        assert "error:" in res.output and "Traceback" not in res.output


def test_cli_run_writes_results_and_figure(tmp_path):
    res = runner.invoke(app, ["run", "baseline/impedance-wall", "--set", "sim.duration=0.3",
                              "--out", str(tmp_path), "--plot"])
    assert res.exit_code == 0, res.output
    d = tmp_path / "baseline_impedance-wall"
    for f in ("result.npz", "result.csv", "result.mat", "meta.json", "run.png"):
        assert (d / f).stat().st_size > 0


def test_reproduce_baseline_writes_summary(tmp_path):
    # the files and the summary's rows are the point, not the runs' length: 2 s of each run
    # (its metrics start at 1 s; 10 s by default)
    # (the README's `forcelab reproduce baseline`, tests/test_readme.py, runs it in full)
    res = runner.invoke(app, ["reproduce", "baseline", "--set", "sim.duration=2",
                              "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    text = (tmp_path / "summary.md").read_text()
    assert "baseline/impedance-wall" in text and "RMS force" in text
    assert (tmp_path / "baseline" / "baseline_metrics.csv").is_file()
    assert (tmp_path / "baseline" / "baseline_impedance-wall" / "run.png").is_file()


def test_sweep_locally_and_on_dask_agree(tmp_path):
    grid = {"environment.stiffness": [2000.0, 8000.0], "sim.duration": [0.3]}
    local = forcelab.sweep("baseline/parallel-force-wall", grid)
    assert [p.overrides["environment.stiffness"] for p in local] == [2000.0, 8000.0]
    assert all(p.metrics["rms_force"] > 0 for p in local)
    assert local[0].metrics["rms_force"] != local[1].metrics["rms_force"]
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=":0") as cluster, \
            Client(cluster) as client:
        remote = forcelab.sweep("baseline/parallel-force-wall", grid, client=client)
    for a, b in zip(local, remote):
        assert a.metrics == b.metrics
    with pytest.raises(ValueError, match="unknown parameter"):
        forcelab.sweep("baseline/parallel-force-wall", {"nope": [1]})
    res = runner.invoke(app, ["sweep", "baseline/parallel-force-wall", "--grid",
                              "environment.stiffness=3000,6000", "--grid", "sim.duration=0.2",
                              "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "baseline_parallel-force-wall.csv").read_text().count("\n") == 3


# ------------------------------------------------------------------ one catalog (issue 24)
def test_every_supported_comparison_pair_has_one_name_in_the_catalog():
    from forcelab import comparison

    every = scenarios.all_names()
    assert len(every) == len(set(every))                 # one name, one entry
    pairs = set(scenarios.pair_names())
    for task in comparison.task_names():
        supported = scenarios.task_controllers(task)
        assert supported, task
        for c in comparison.controller_names():
            name = f"{task}/{c}"
            if c in supported:
                assert name in pairs or name in scenarios.ALIASES or name in scenarios.names()
            else:
                assert name not in every
    sc = scenarios.get("free-to-contact-2dof/osc")
    assert sc.name == "free-to-contact-2dof/osc" and sc is scenarios.get(sc.name)  # cached
    for alias, target in scenarios.ALIASES.items():
        # the target itself, with the pair's keys added (test_catalog_names.py)
        mine, theirs = scenarios.get(alias), scenarios.get(target)
        assert target in scenarios.names() and mine.name == target
        assert mine.build is theirs.build and mine is scenarios.get(alias)


def _same_signals(a, b):
    assert sorted(a.signals) == sorted(b.signals)
    for k in a.signals:
        assert np.array_equal(a[k], b[k], equal_nan=True), k


@pytest.mark.parametrize("alias", sorted(scenarios.ALIASES))
def test_an_alias_is_bitwise_its_target_and_the_comparison_pair_it_names(alias):
    """The comparison still builds the pair itself (``comparison.scenario``): that run must
    stay the target's, bit for bit, or the alias would hide a different run."""
    from forcelab import comparison

    from forcelab.config import flatten

    pair = comparison.scenario(*alias.split("/"))
    mine = {p.key: p.value for p in flatten(pair.config)}
    # the target's own keys (the alias adds the pair's: tests/test_catalog_names.py)
    theirs = {p.key: p.value for p in flatten(scenarios.get(scenarios.ALIASES[alias]).config)}
    # the same configuration: shared keys equal, and the pair adds only the comparison's
    # stiffness belief at 1 (exact, what the target's controller is told); a pair with a
    # stiffness step, say, adds step.* and is not an alias
    assert {k: repr(v) for k, v in mine.items() if k in theirs} == {
        k: repr(v) for k, v in theirs.items() if k in mine}
    assert {k: mine[k] for k in set(mine) - set(theirs)} in ({}, {"nominal.stiffness_scale": 1.0})
    short = {"sim.duration": 0.3}
    target = scenarios.run(scenarios.ALIASES[alias], short)
    _same_signals(scenarios.run(alias, short), target)
    _same_signals(pair.run(short), target)


def _pairs_named_like_scenarios() -> list[str]:
    from forcelab import comparison

    return [f"{t}/{c}" for t in comparison.task_names() for c in scenarios.task_controllers(t)
            if f"{t}/{c}" in scenarios.names()]


def test_some_pairs_are_named_like_their_scenario():
    assert {"panda-press/impedance", "ur5-press/osc"} <= set(_pairs_named_like_scenarios())


@pytest.mark.parametrize("name", _pairs_named_like_scenarios())
def test_a_pair_named_like_a_scenario_is_that_scenario_bitwise(name):
    from forcelab import comparison

    short = {"sim.duration": 0.2}
    _same_signals(comparison.scenario(*name.split("/")).run(short), scenarios.run(name, short))


def test_an_unknown_name_suggests_scenarios_and_pairs_alike():
    with pytest.raises(ValueError, match="did you mean .*free-to-contact-2dof/osc"):
        scenarios.get("free-to-contact-2dof/oss")
    with pytest.raises(ValueError, match=r"^unknown scenario 'nope' \(\d+ are known\)$"):
        scenarios.get("nope")
    res = runner.invoke(app, ["run", "wall-slide-2dof/impedence"])
    assert res.exit_code == 2 and "unknown scenario" in res.output
    assert "did you mean" in res.output and "wall-slide-2dof/impedance" in res.output


def test_cli_runs_and_describes_a_comparison_pair_by_name(tmp_path):
    for name in ("wall-slide-2dof/impedance", "free-to-contact-2dof/osc"):
        res = runner.invoke(app, ["run", name, "--set", "sim.duration=0.2",
                                  "--out", str(tmp_path)])
        assert res.exit_code == 0, res.output
    assert (tmp_path / "free-to-contact-2dof_osc" / "result.npz").stat().st_size > 0
    res = runner.invoke(app, ["describe", "free-to-contact-2dof/osc"])
    assert res.exit_code == 0 and "nominal.stiffness_scale" in res.output
    res = runner.invoke(app, ["list"])
    assert res.exit_code == 0 and "constrained-plane" in res.output and "aliases:" in res.output


def test_a_remembered_reach_check_still_refuses_another_arm_or_a_mutable_signal():
    """``check_reachable`` remembers a check that passed (every build of a task repeats it):
    the same reference on a shorter arm, and a wider one on the same arm, are checked
    again and refused, and a signal that can change (not a frozen dataclass) is never remembered."""
    from forcelab import robots
    from forcelab.references.signals import Constant, Signal, Sine
    from forcelab.references.trajectory import (_REACHABLE, TrajectoryReference,
                                                check_reachable)

    ref = TrajectoryReference(position=[Constant(1.2), Sine(0.0, 0.3, 2.0)])
    arm = robots.get("planar-2dof", lengths=(1.0, 1.0))
    q0 = np.array([0.3, 0.9])
    check_reachable(arm, ref, 2.0, q0=q0)
    check_reachable(arm, ref, 2.0, q0=q0)                 # remembered: no new entry
    n = len(_REACHABLE)
    with pytest.raises(ValueError, match="leaves the workspace"):
        check_reachable(robots.get("planar-2dof", lengths=(0.6, 0.6)), ref, 2.0, q0=q0)
    with pytest.raises(ValueError, match="leaves the workspace"):
        check_reachable(robots.get("planar-2dof", lengths=(1.0, 1.0)),
                        TrajectoryReference(position=[Constant(1.2), Sine(0.0, 3.0, 2.0)]),
                        2.0, q0=q0)

    class Moving(Signal):                                  # mutable: never remembered
        def __init__(self, c):
            self.c = c

        def value(self, t):
            return self.c

        def d1(self, t):
            return 0.0

        def d2(self, t):
            return 0.0

    far = Moving(0.0)
    moving = TrajectoryReference(position=[Constant(1.2), far])
    check_reachable(arm, moving, 2.0, q0=q0)
    far.c = 5.0
    with pytest.raises(ValueError, match="leaves the workspace"):
        check_reachable(arm, moving, 2.0, q0=q0)
    assert len(_REACHABLE) == n
