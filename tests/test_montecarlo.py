"""Monte Carlo sweeps (``forcelab sweep A,B --samples N``): the same numbers serially and on a
cluster, a resumed sweep byte-identical to an uninterrupted one, divergences counted,
statistics right, earlier results never overwritten, ``reproduce --set``, and bad input
refused in one line with exit 2."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from forcelab.cli import main
from forcelab.scenarios import catalog
from forcelab.scenarios import montecarlo as mc
from forcelab.scenarios.sweeps import open_client, overshoot, steady_state_error
from forcelab.verdicts import STATUSES

NAMES = ["baseline/impedance-wall", "baseline/parallel-force-wall"]
SHORT = {"sim.duration": 0.3}
N = 8


def _files(folder: Path) -> dict:
    return {str(p.relative_to(folder)): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _cli(capsys, *args) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as info:
        main([str(a) for a in args])
    cap = capsys.readouterr()
    return info.value.code, cap.out, cap.err


def _one_error_line(err: str) -> str:
    lines = [ln for ln in err.split("\n") if ln and not ln.startswith("forcelab: warning:")]
    assert len(lines) == 1 and lines[0].startswith("forcelab: error: "), err
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture(scope="module")
def serial(tmp_path_factory) -> tuple[Path, mc.MonteCarlo]:
    out = tmp_path_factory.mktemp("mc") / "serial"
    result = mc.montecarlo(NAMES, N, seed=3, fixed=SHORT, out=out)
    mc.write_report(result, out)
    return out, result


def test_samples_depend_on_seed_and_index_only():
    cfg = catalog.config(NAMES[1], SHORT)
    a = [mc.sample_overrides(3, k, cfg) for k in range(4)]
    assert a == [mc.sample_overrides(3, k, cfg) for k in (0, 1, 2, 3)]
    assert a[0] != a[1] and mc.sample_overrides(4, 0, cfg) != a[0]
    values, _ = mc.draw(3, 0)
    assert a[0][0]["environment.stiffness"] == pytest.approx(
        5000.0 * values["environment.stiffness"])
    # the same conditions whatever else is in the sweep, and in whatever order
    both = mc.plan(mc.entries(NAMES, SHORT), 3, 3)
    alone = mc.plan(mc.entries(NAMES[1:], SHORT), 3, 3)
    assert [p.overrides for p in both if p.name == NAMES[1]] == [p.overrides for p in alone]
    assert [p.index for p in both] == list(range(6))
    # a --set key is held fixed, not sampled
    fixed = mc.entries(NAMES[:1], {**SHORT, "nominal.mass_scale": 0.9})
    assert "nominal.mass_scale" not in mc.plan(fixed, 1, 3)[0].overrides
    for d in mc.DISTRIBUTIONS:
        for k in range(50):
            v = mc.draw(7, k)[0][d.key]
            lo, hi = (10 ** d.lo, 10 ** d.hi) if d.kind == "log-factor" else (d.lo, d.hi)
            assert lo <= v <= hi, (d.key, v)


def test_a_cluster_gives_the_serial_numbers_and_files(serial, tmp_path):
    out, result = serial
    assert [p.index for p in result.points] == list(range(2 * N))
    assert all(p.outcome in STATUSES and p.verdict and p.metrics["rms_force"] > 0
               for p in result.points)
    import logging
    import signal

    import distributed  # noqa: F401 (its import configures its loggers: read them after)

    level = logging.getLogger("distributed").level
    handler = signal.getsignal(signal.SIGINT)
    with open_client(workers=2) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        assert signal.getsignal(signal.SIGINT) is handler   # ignored only while it started
        remote = mc.montecarlo(NAMES, N, seed=3, fixed=SHORT, client=client,
                               out=tmp_path / "cluster")
    # silenced for its close only: this process's dask logging is as it was
    assert logging.getLogger("distributed").level == level
    mc.write_report(remote, tmp_path / "cluster")
    assert [p.metrics for p in remote.points] == [p.metrics for p in result.points]
    assert _files(tmp_path / "cluster") == _files(out)
    rec = json.loads((out / "points" / "00003.json").read_text())
    assert rec["scenario"] == NAMES[1] and rec["sample"] == 1 and rec["seed"] == 3
    assert set(rec["overrides"]) == {d.key for d in mc.DISTRIBUTIONS}
    assert "wall_time" not in json.dumps(rec) and rec["fixed"] == {"sim.duration": 0.3}


def test_an_interrupted_sweep_resumed_writes_the_same_bytes(serial, tmp_path, capsys,
                                                            monkeypatch):
    out, _ = serial
    part = tmp_path / "part"

    def stop_after_5(k, n):
        if k == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        mc.montecarlo(NAMES, N, seed=3, fixed=SHORT, out=part, progress=stop_after_5)
    kept = sorted(p.name for p in (part / "points").iterdir())
    assert kept == [f"{k:05d}.json" for k in range(5)]
    ran = []
    real = mc._run
    monkeypatch.setattr(mc, "_run", lambda *a: ran.append(a) or real(*a))
    code, stdout, err = _cli(capsys, "sweep", ",".join(NAMES), "--samples", N, "--seed", 3,
                             "--set", "sim.duration=0.3", "--workers", 1, "--out", part,
                             "--resume")
    assert code == 0, err
    assert len(ran) == 2 * N - 5                       # only the missing points ran
    assert _files(part) == _files(out)                 # points, tables and figure
    assert "median" in stdout and "failure rate [%]" in stdout
    # a resume of another sweep in that folder is refused
    code, _, err = _cli(capsys, "sweep", ",".join(NAMES), "--samples", N, "--seed", 4,
                        "--set", "sim.duration=0.3", "--workers", 1, "--out", part, "--resume")
    assert code == 2 and "another sweep" in _one_error_line(err)


def test_a_divergence_is_counted_not_raised(tmp_path, capsys):
    code, _, err = _cli(capsys, "sweep", ",".join(NAMES), "--samples", 2, "--workers", 1,
                             "--set", "sim.duration=0.3", "--set", "controller.force_ki=1e6,0",
                             "--out", tmp_path / "div", "--no-plot")
    assert code == 0, err
    rows = (tmp_path / "div" / "summary.md").read_text()
    assert "| baseline/parallel-force-wall | 2 | 2 | 0 | 0 | 0 | 100 | 0 |" in rows
    assert "| baseline/impedance-wall | 2 | 0 | 0 | " in rows         # none diverged
    rec = json.loads((tmp_path / "div" / "points" / "00001.json").read_text())
    assert rec["outcome"] == "diverged" and rec["metrics"] is None and "diverged" in rec["error"]
    assert "controller.force_ki" not in json.loads(
        (tmp_path / "div" / "points" / "00000.json").read_text())["fixed"]


def test_summary_statistics_on_a_hand_computed_case():
    pts = [mc.Point(k, k, "a", 0, {}, "ok", {"rms_force": float(k + 1)}) for k in range(10)]
    pts += [mc.Point(10, 10, "a", 0, {}, "diverged", None, "boom"),
            mc.Point(11, 11, "a", 0, {}, "stopped", None, "silent"),
            mc.Point(12, 0, "b", 0, {}, "ok", {"rms_force": 2.0, "overshoot_force": 0.5}),
            mc.Point(13, 1, "b", 0, {}, "ok", {"rms_force": 4.0})]
    result = mc.MonteCarlo(["a", "b"], 0, 12, {"a": {}, "b": {}}, {"a": [], "b": []}, pts)
    rates, st = mc.summarize(result)
    assert rates[0] == ("a", 12, 1, 1, 0, 0, pytest.approx(100 * 2 / 12), 0.0)
    assert rates[1] == ("b", 2, 0, 0, 0, 0, 0.0, 0.0)
    # an unsafe run is a failure, a degraded one is counted apart; both keep their metrics
    judged = pts[:2] + [mc.Point(2, 2, "a", 0, {}, "unsafe", {"rms_force": 3.0}, None, "u"),
                        mc.Point(3, 3, "a", 0, {}, "degraded", {"rms_force": 4.0}, None, "d")]
    j_rates, j_st = mc.summarize(mc.MonteCarlo(["a"], 0, 4, {"a": {}}, {"a": []}, judged))
    assert j_rates[0] == ("a", 4, 0, 0, 1, 1, 25.0, 25.0)
    assert next(s for s in j_st if s.metric == "rms_force").n == 4
    by = {(s.name, s.metric): s for s in st}
    a = by["a", "rms_force"]                # 1..10: median 5.5, p90 1 + 0.9·9 = 9.1, worst 10
    assert (a.n, a.median, a.p90, a.worst, a.unit) == (10, 5.5, pytest.approx(9.1), 10.0, "N")
    b = by["b", "rms_force"]                # 2, 4: median 3, p90 2 + 0.9·2 = 3.8
    assert (b.median, b.p90, b.worst) == (3.0, pytest.approx(3.8), 4.0)
    assert by["b", "overshoot_force"].n == 1 and math.isnan(by["a", "overshoot_force"].median)
    # the two sweep metrics on hand-made signals
    t = np.linspace(0.0, 1.0, 11)
    assert steady_state_error(t, np.where(t > 0.85, 2.0, 9.0)) == pytest.approx(
        (9.0 + 2.0 * 2) / 3)                # the last 20 %: t = 0.8, 0.9, 1.0
    f_des = np.ones((11, 1))
    assert overshoot(f_des * 1.5, f_des) == pytest.approx(0.5)
    assert overshoot(f_des * 0.5, f_des) == 0.0 and overshoot(f_des, 0 * f_des) == 0.0
    assert overshoot(-1.5 * f_des, -f_des) == pytest.approx(0.5)   # pushing the other way


def test_no_earlier_result_is_overwritten(tmp_path, capsys):
    args = ["run", NAMES[0], "--set", "sim.duration=0.05", "--out", tmp_path / "runs"]
    assert _cli(capsys, *args)[0] == 0
    code, stdout, _ = _cli(capsys, *args)
    assert code == 0 and "baseline_impedance-wall-2" in stdout and "kept as it was" in stdout
    assert (tmp_path / "runs" / "baseline_impedance-wall" / "result.npz").is_file()
    assert (tmp_path / "runs" / "baseline_impedance-wall-2" / "result.npz").is_file()
    sweep = ["sweep", NAMES[0], "--samples", 1, "--workers", 1, "--set", "sim.duration=0.05",
             "--no-plot", "--out", tmp_path / "mc"]
    assert _cli(capsys, *sweep)[0] == 0
    first = _files(tmp_path / "mc")
    code, stdout, _ = _cli(capsys, *sweep)
    assert code == 0 and "mc-2" in stdout and _files(tmp_path / "mc") == first
    grid = ["sweep", NAMES[0], "--grid", "sim.duration=0.05", "--out", tmp_path / "g",
            "--no-plot"]
    assert _cli(capsys, *grid)[0] == 0
    code, stdout, _ = _cli(capsys, *grid)
    assert code == 0 and (tmp_path / "g" / "baseline_impedance-wall-2.csv").is_file()
    assert (tmp_path / "g" / "baseline_impedance-wall.csv").is_file()
    with pytest.raises(ValueError, match="already holds a sweep"):
        mc.montecarlo(NAMES[:1], 1, fixed={"sim.duration": 0.05}, out=tmp_path / "mc")


def test_grid_sweep_with_fixed_overrides_units_and_figure(tmp_path, capsys):
    code, _, err = _cli(capsys, "sweep", NAMES[1], "--grid", "environment.stiffness=2e3,8e3",
                             "--set", "sim.duration=0.3", "--out", tmp_path)
    assert code == 0, err
    head = (tmp_path / "baseline_parallel-force-wall.csv").read_text().splitlines()[0]
    assert head.startswith("environment.stiffness [N/m],seed,")
    assert "rms_force [N]" in head and "steady_force [N]" in head and "overshoot_force [N]" in head
    assert "Fixed: sim.duration [s] = 0.3" in (tmp_path / "baseline_parallel-force-wall.md").read_text()
    assert (tmp_path / "baseline_parallel-force-wall.png").stat().st_size > 0
    pts = sorted((tmp_path / "baseline_parallel-force-wall-points").glob("point-*.json"))
    assert [json.loads(p.read_text())["fixed"] for p in pts] == [{"sim.duration": 0.3}] * 2


def test_reproduce_takes_overrides(tmp_path, capsys):
    code, _, err = _cli(capsys, "reproduce", "baseline", "--set", "sim.duration=1.5",
                        "--workers", 1, "--out", tmp_path)
    assert code == 0, err
    from forcelab import SimResult

    res = SimResult.load(tmp_path / "baseline" / "baseline_impedance-wall")
    assert res.t[-1] == pytest.approx(1.5, abs=2e-3)
    assert "With overrides `sim.duration = 1.5`" in (tmp_path / "summary.md").read_text()
    assert catalog.get(NAMES[0]).config.sim.duration == 10.0      # put back afterwards
    per = catalog.group_overrides(None, {"task.force_offset": 2.0})
    assert NAMES[0] in per["baseline"] and per["baseline"][NAMES[0]] == {"task.force_offset": 2.0}
    assert not all(per.values())                   # groups without the key get none
    code, _, err = _cli(capsys, "reproduce", "baseline", "--set", "nope.key=1", "--out", tmp_path)
    assert code == 2 and "no scenario of group 'baseline' has the parameter 'nope.key'" in \
        _one_error_line(err)


@pytest.mark.parametrize("args, says", [
    (["--samples", -1], "--samples"),
    (["--samples", 0], "--samples"),
    (["--samples", 2, "--controllers", "no-such-controller"], "controller"),
    (["--samples", 2, "--scheduler", "nonsense"], "scheduler address"),
    (["--samples", 2, "--scheduler", "tcp://127.0.0.1:1"], "no dask scheduler"),
    (["--samples", 2, "--set", "nope=1"], "nope"),
    (["--samples", 2, "--set", "sim.duration=-1"], "sim.duration"),
    (["--samples", 2, "--seed", -3], "--seed"),
    (["--samples", 2, "--grid", "sim.duration=1"], "not both"),
    (["--samples", 2, "--resume"], "holds no sweep points"),
    (["--grid", "sim.duration=0.1", "--resume"], "--resume"),
])
def test_bad_input_is_one_line_and_exit_2(args, says, tmp_path, capsys):
    name = "wall-slide-2dof" if "--controllers" in args else ",".join(NAMES)
    code, _, err = _cli(capsys, "sweep", name, *args, "--workers", 1, "--out", tmp_path / "x")
    assert code == 2, err
    assert says in _one_error_line(err)
    assert not (tmp_path / "x" / "points").exists() or "--resume" not in args


def test_an_unknown_scenario_is_refused(capsys):
    code, _, err = _cli(capsys, "sweep", "baseline/nope,baseline/impedance-wall", "--samples", 2)
    assert code == 2 and "baseline/nope" in _one_error_line(err)


def test_an_overshooting_rollout_is_counted_unsafe_with_its_verdict(tmp_path, monkeypatch):
    """The planar OSC hits the wall of free-to-contact-2dof at 45 N on a 5 N task (809 %
    overshoot, measured): every rollout is unsafe, the failure rate says so, the point file
    and the tables carry the verdict, and the figure's labels count it."""
    items = mc.comparison_scenarios("free-to-contact-2dof", ["osc", "impedance"])
    out = tmp_path / "mc"
    result = mc.montecarlo(items, 2, seed=1, fixed={"sim.duration": 0.6}, out=out)
    osc = [p for p in result.points if p.name.endswith("/osc")]
    assert [p.outcome for p in osc] == ["unsafe", "unsafe"]
    assert all(p.verdict.startswith("unsafe: ") and "overshoot" in p.verdict and p.metrics
               for p in osc), [p.verdict for p in osc]
    rates = {r[0]: r for r in mc.summarize(result)[0]}
    name = osc[0].name
    assert rates[name][4] == 2 and rates[name][6] == 100.0
    rec = json.loads(mc.point_file(out, osc[0].index).read_text())
    assert rec["outcome"] == "unsafe" and rec["verdict"] == osc[0].verdict
    paths = mc.write_report(result, out, plot_it=False)
    assert "| unsafe | degraded | failure rate [%] | degraded rate [%] |" in \
        paths["summary.md"].read_text()
    header = paths["summary.csv"].read_text().split("\n")[0]
    assert header.startswith("scenario,runs,diverged,stopped,unsafe,degraded,failure_rate [%]")
    again = mc.montecarlo(items, 2, seed=1, fixed={"sim.duration": 0.6}, out=out, resume=True)
    assert [p.verdict for p in again.points] == [p.verdict for p in result.points]
    import forcelab.sim.plot as splot

    seen = []
    monkeypatch.setattr(splot, "save_figure", lambda fig, path, title=None: seen.append(fig))
    mc.plot(result, tmp_path / "x.png")
    labels = [t.get_text() for t in seen[0].axes[0].get_xticklabels()]
    assert labels[0] == "osc\n(100 % failed, 0 % degraded)", labels


def test_a_task_without_controllers_sweeps_every_controller_that_supports_it(tmp_path, capsys):
    """``forcelab sweep TASK --samples N`` (issue 24): every supported controller, named on
    one line before the work; a point file per controller and sample."""
    from forcelab import comparison

    want = [c for c in comparison.controller_names()
            if comparison.supported("wall-slide-2dof", c) is None]
    code, _, err = _cli(capsys, "sweep", "wall-slide-2dof", "--samples", 2, "--set",
                        "sim.duration=0.2", "--workers", 1, "--no-plot", "--out", tmp_path / "s")
    assert code == 0, err
    line = [ln for ln in err.splitlines() if "every controller that supports it" in ln]
    assert line == [f"forcelab: wall-slide-2dof: every controller that supports it "
                    f"({len(want)}): {', '.join(want)}"], err
    assert len(want) >= 5 and "osc" in want and "hinf" not in want
    recs = [json.loads(p.read_text()) for p in (tmp_path / "s" / "points").glob("*.json")]
    assert sorted({r["scenario"] for r in recs}) == sorted(f"wall-slide-2dof/{c}" for c in want)
    assert len(recs) == 2 * len(want)
