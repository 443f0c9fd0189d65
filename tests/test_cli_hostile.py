"""Hostile invocations of the real entry point, ``python -m forcelab``, each in a subprocess.

Bad input exits 2 with exactly one line on stderr and never a traceback; an unexpected error
exits 1 naming its type; a divergence exits 3 with its partial result saved; a failed LMI
synthesis exits 5; Ctrl-C exits 130 and keeps the points a sweep finished, in one line even
on a dask cluster. The invocations run in parallel, once per module.
"""

import json
import os
import re
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

S = "baseline/impedance-wall"
SHORT = ["--set", "sim.duration=0.05"]  # every run that gets as far as simulating stays short

#: id -> the arguments after ``forcelab``; every one is bad input (exit 2).
BAD = {
    "unknown-scenario": ["run", "nope", *SHORT],
    "unknown-key": ["run", S, "--set", "nope=1"],
    "empty-key": ["run", S, "--set", "=1"],
    "nan": ["run", S, "--set", "sim.dt_control=nan"],
    "inf": ["run", S, "--set", "sim.dt_control=inf"],
    "negative": ["run", S, "--set", "sim.dt_control=-1", *SHORT],
    "text-for-number": ["run", S, "--set", "sim.dt_control=abc"],
    "empty-value": ["run", S, "--set", "sim.dt_control="],
    "missing-equals": ["run", S, "--set", "sim.dt_control"],
    "overflowing-literal": ["run", S, "--set", "environment.stiffness=1e400"],
    "complex": ["run", S, "--set", "environment.stiffness=1j"],
    "none": ["run", S, "--set", "environment.stiffness=None"],
    "code-injection": ["run", S, "--set", "sim.duration=__import__('os')"],
    "unbalanced-brackets": ["run", S, "--set", "sim.duration=" + "(" * 200],
    "newline-in-value": ["run", S, "--set", "sim.duration=0.05\nsecond line"],
    "negative-duration": ["run", S, "--set", "sim.duration=-1"],
    "huge-duration": ["run", S, "--set", "sim.duration=1e300"],
    "fractional-integer": ["run", S, "--set", "sim.substeps=1.5", *SHORT],
    "negative-integer": ["run", S, "--set", "sim.substeps=-1", *SHORT],
    "probability-above-one": ["run", S, "--set", "sensors.dropout=2", *SHORT],
    "too-many-lengths": ["run", S, "--set", "robot.lengths=1,1,1", *SHORT],
    "tuple-wrong-length": ["run", S, "--set", "controller.stiffness=(1,2,3)", *SHORT],
    "unknown-plant": ["run", S, "--plant", "nope", *SHORT],
    "seed-not-integer": ["run", S, "--seed", "abc", *SHORT],
    "seed-negative": ["run", S, "--seed", "-1", *SHORT],
    "non-ascii-key": ["run", S, "--set", "é☃\u2028ß=1"],
    "non-utf8-scenario": [b"run", b"\xff\xfe-junk"],
    "very-long-key": ["run", S, "--set", "k" * 5000 + "=1"],
    "unknown-option": ["--foo"],
    "unknown-run-option": ["run", S, "--frobnicate", *SHORT],
    "missing-argument": ["run"],
    "unknown-command": ["frobnicate"],
    "extra-argument": ["list", "extra"],
    "describe-unknown": ["describe", "nope"],
    "reproduce-unknown-group": ["reproduce", "nope"],
    "reproduce-unknown-plant": ["reproduce", "--plant", "nope"],
    "sweep-nan": ["sweep", S, "--grid", "sim.duration=0.05,nan"],
    "sweep-bad-later-value": ["sweep", S, "--grid", "sim.duration=0.05,0.05,-1"],
    "sweep-unknown-key": ["sweep", S, "--grid", "nope=1,2"],
    "sweep-missing-equals": ["sweep", S, "--grid", "sim.duration"],
    "sweep-empty-value": ["sweep", S, "--grid", "sim.duration="],
    "sweep-lone-minus": ["sweep", S, "--grid", "sim.duration=-"],
    "sweep-zero-seeds": ["sweep", S, "--grid", "sim.duration=0.05", "--seeds", "0"],
    "sweep-seeds-not-integer": ["sweep", S, "--grid", "sim.duration=0.05", "--seeds", "x"],
    "sweep-missing-grid": ["sweep", S],
    "sweep-grid-key-twice": ["sweep", S, "--grid", "sim.duration=0.05",
                             "--grid", "sim.duration=0.1"],
    "sweep-negative-samples": ["sweep", S, "--samples", "-1"],
    "sweep-unknown-controller": ["sweep", "wall-slide-2dof", "--controllers", "nope",
                                 "--samples", "2"],
    "sweep-bad-scheduler": ["sweep", S, "--samples", "2", "--scheduler", "tcp://127.0.0.1:1"],
    "sweep-grid-and-samples": ["sweep", S, "--samples", "2", "--grid", "sim.duration=0.05"],
    "sweep-unknown-set-key": ["sweep", S, "--samples", "2", "--set", "nope=1"],
    "reproduce-unknown-key": ["reproduce", "baseline", "--set", "nope=1"],
    "faults-unknown-scenario": ["faults", "nope"],
    "synthesize-out-in-no-folder": ["synthesize", "zhou", "--out", "no/such/folder/x.json"],
    "faults-negative-duration": ["faults", S, "--duration", "-1"],
    "faults-unknown-plant": ["faults", S, "--plant", "nope"],
}

#: id -> (arguments, expected exit status) for the other outcomes, run in the same pool.
OTHER = {
    "ok": (["run", S, *SHORT, "--out", "ok"], 0),
    "help": (["--help"], 0),
    "run-help": (["run", "--help"], 0),
    "bare": ([], 0),
    # a control period far too long for the wall makes the run diverge within 0.1 s
    # 50 Hz: the sampled impedance loop is unstable; sim.substeps = 0 resolves the wall's
    # contact at that period (without it the step check refuses the run, exit 2)
    "diverge-run": (["run", S, "--set", "sim.dt_control=0.02", "--set", "sim.substeps=0",
                     "--set", "sim.duration=0.2", "--out", "div"], 3),
    "diverge-sweep": (["sweep", S, "--grid", "sim.dt_control=0.001,0.02",
                       "--grid", "sim.substeps=0", "--grid", "sim.duration=0.2",
                       "--out", "divsweep"], 3),
    # a 100 ms sensor dropout: every controller stops safely past its 50 ms, exit 4
    "safe-stop": (["run", S, "--set", "faults.dropout_burst=0.1", "--set", "sim.duration=0.4",
                   "--out", "stop"], 4),
    "faults": (["faults", S, "--duration", "0.2", "--out", "matrix"], 0),
    # an output folder that is a file: not a refused value but an OSError, so exit 1
    "out-is-a-file": (["run", S, *SHORT, "--out", "a-file"], 1),
}


def _env() -> dict:
    env = dict(os.environ, MPLBACKEND="Agg", COLUMNS="40")  # narrow: rich would wrap errors
    env.pop("FORCELAB_TRACEBACK", None)
    return env


def _forcelab(args, cwd, **kw):
    return subprocess.run([sys.executable, "-m", "forcelab", *args], cwd=cwd, env=_env(),
                          capture_output=True, timeout=120, check=False, **kw)


@pytest.fixture(scope="module")
def work(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("hostile")
    (d / "a-file").write_text("not a folder")
    return d


@pytest.fixture(scope="module")
def results(work) -> dict:
    """Every invocation of BAD and OTHER, run in parallel; id -> CompletedProcess (bytes)."""
    cases = {k: a for k, a in BAD.items()} | {k: a for k, (a, _) in OTHER.items()}
    with ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 2)) as pool:
        futures = {k: pool.submit(_forcelab, a, work) for k, a in cases.items()}
        return {k: f.result() for k, f in futures.items()}


def _one_error_line(proc, warns: bool = False) -> str:
    """The single stderr error line of ``proc``, after checking that it is one and no
    traceback; ``warns``: one-line ``forcelab: warning:`` lines may come before it."""
    err = proc.stderr.decode("utf-8", "backslashreplace")
    out = proc.stdout.decode("utf-8", "backslashreplace")
    assert "Traceback" not in err + out, err
    if warns:
        lines = err.split("\n")
        assert all(w.startswith("forcelab: warning: ") for w in lines[:-2]), err
        err = lines[-2] + "\n"
    # split on "\n" only: str.splitlines would also split on characters a terminal shows inline
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith("forcelab: error: ") and err.strip() != "forcelab: error:", err
    return err.strip()


def test_there_are_at_least_30_hostile_invocations():
    assert len(BAD) >= 30


#: Bad input the library may still accept (exit 0) until its config-field validation lands.
@pytest.mark.parametrize("case", BAD)
def test_bad_input_is_one_line_and_exit_2(results, case):
    proc = results[case]
    assert proc.returncode == 2, (case, proc.returncode, proc.stderr)
    _one_error_line(proc)


def test_a_multiline_value_is_still_one_line(results):
    line = _one_error_line(results["newline-in-value"])
    assert "sim.duration" in line


@pytest.mark.parametrize("case", ["ok", "help", "run-help", "bare"])
def test_good_invocations_exit_0_without_stderr(results, case):
    proc = results[case]
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == b""
    if case != "ok":
        assert b"Usage" in proc.stdout


def test_an_unexpected_error_names_its_type_and_exits_1(results):
    proc = results["out-is-a-file"]
    assert proc.returncode == 1, proc.stderr
    assert re.search(r"error: \w+Error: ", _one_error_line(proc))


def test_a_diverging_run_exits_3_and_saves_the_partial_result(results, work):
    proc = results["diverge-run"]
    assert proc.returncode == OTHER["diverge-run"][1], proc.stderr
    assert "diverged" in _one_error_line(proc, warns=True)
    # the absurd gain was flagged before the run: the sampled loop is unstable on this arm
    assert b"warning: CartesianImpedance: the gains are unstable" in proc.stderr
    assert (work / "div" / "baseline_impedance-wall-partial" / "result.npz").stat().st_size > 0


def test_a_safe_stop_exits_4_and_saves_the_partial_result(results, work):
    proc = results["safe-stop"]
    assert proc.returncode == 4, proc.stderr
    line = _one_error_line(proc)
    assert "stopped safely" in line and "silent for" in line
    assert (work / "stop" / "baseline_impedance-wall-partial" / "result.npz").stat().st_size > 0


def test_the_fault_matrix_command_writes_one_row_per_fault(results, work):
    proc = results["faults"]
    assert proc.returncode == 0, proc.stderr
    rows = (work / "matrix" / "faults.csv").read_text().splitlines()
    assert len(rows) == 1 + 8 and all(S in r for r in rows[1:])
    assert "## Fault matrix" in (work / "matrix" / "faults.md").read_text()


def test_a_sweep_with_a_diverging_point_exits_3_and_keeps_every_point(results, work):
    proc = results["diverge-sweep"]
    assert proc.returncode == 3, proc.stderr
    assert "1 of 2 sweep points diverged" in _one_error_line(proc, warns=True)
    table = (work / "divsweep" / "baseline_impedance-wall.csv").read_text().splitlines()
    assert len(table) == 3 and "diverged" in table[2]
    points = sorted((work / "divsweep" / "baseline_impedance-wall-points").glob("point-*.json"))
    assert [json.loads(p.read_text())["error"] is None for p in points] == [True, False]


@pytest.mark.skipif(os.name != "posix", reason="SIGINT to a child process needs POSIX")
def test_ctrl_c_exits_130_and_keeps_the_finished_sweep_points(tmp_path):
    points = tmp_path / "baseline_impedance-wall-points"
    # 40 points of 3 s simulated each: many seconds of work, interrupted after the first point.
    # A shell that started pytest in the background ignores SIGINT, and so would the child:
    # restore the default (preexec_fn is safe here, the pool's threads are gone)
    proc = subprocess.Popen(
        [sys.executable, "-m", "forcelab", "sweep", S, "--grid",
         "sim.duration=" + ",".join(["3"] * 40), "--out", str(tmp_path)],
        env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # noqa: PLW1509
    deadline = time.monotonic() + 60
    while not list(points.glob("point-*.json")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no sweep point was written within 60 s"
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    done = subprocess.CompletedProcess(proc.args, proc.wait(60), *proc.communicate(timeout=60))
    assert done.returncode == 130, done.stderr
    line = _one_error_line(done)
    kept = sorted(points.glob("point-*.json"))
    assert f"kept {len(kept)} of 40 sweep points in" in line and 1 <= len(kept) < 40
    for p in kept:  # whole files, each one a finished point
        assert json.loads(p.read_text())["metrics"]["rms_force"] > 0


@pytest.mark.skipif(os.name != "posix", reason="a process group and SIGINT need POSIX")
def test_ctrl_c_on_a_dask_sweep_is_one_line_and_leaves_no_worker(tmp_path):
    """A terminal's Ctrl-C signals the whole foreground process group: the CLI and every
    worker of its embedded ``LocalCluster``. The workers ignore it (they used to print two
    ~30-line ``KeyboardInterrupt`` tracebacks, then a heartbeat ERROR): stderr is the one
    ``interrupted`` line, the exit 130, and the cluster's processes are gone after it."""
    points = tmp_path / "points"
    # 40 Monte Carlo points of 1 s simulated on 2 workers: some tens of seconds of work
    proc = subprocess.Popen(
        [sys.executable, "-m", "forcelab", "sweep", S, "--samples", "40", "--workers", "2",
         "--set", "sim.duration=1", "--no-plot", "--out", str(tmp_path)],
        env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        preexec_fn=lambda: (os.setsid(),  # noqa: PLW1509 (its own group, as a terminal's job)
                            signal.signal(signal.SIGINT, signal.SIG_DFL)))
    deadline = time.monotonic() + 45
    while not list(points.glob("*.json")):          # the cluster is up and working
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no sweep point was written within 45 s"
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)               # what Ctrl-C in a terminal sends
    done = subprocess.CompletedProcess(proc.args, proc.wait(30), *proc.communicate(timeout=30))
    assert done.returncode == 130, done.stderr
    line = _one_error_line(done)
    assert line.startswith("forcelab: error: interrupted; kept ") and "--resume" in line
    end = time.monotonic() + 10
    while time.monotonic() < end:                    # the workers close with the cluster
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        os.killpg(proc.pid, signal.SIGKILL)
        pytest.fail("the cluster's worker processes outlived the CLI by 10 s")


def test_a_failed_synthesis_is_a_failed_computation_exit_5_not_bad_input(tmp_path):
    """Paper B's pole disk moved far left and shrunk: every value is in range, but the LMI
    has no solution (measured: infeasible on all six shrink/regularisation tries, 3 s). A
    ``SynthesisError`` is a ``ValueError``, which ``run`` reported as bad input (exit 2)."""
    proc = _forcelab(["run", "zhou/config-a", "--set", "synthesis.disk_centre=-1000",
                      "--set", "synthesis.disk_radius=0.5", *SHORT, "--out", "r"], tmp_path)
    assert proc.returncode == 5, proc.stderr
    line = _one_error_line(proc)
    assert line.startswith("forcelab: error: computation failed: SynthesisError: ")
    assert "infeasible" in line and not (tmp_path / "r").exists()


def test_a_point_refused_on_a_dask_worker_is_one_line_exit_2(tmp_path):
    """A value that passes the configuration but that the library refuses when it builds the
    point (a wall 1e300 m away: the reference leaves the workspace) raises on a worker of the
    embedded cluster: the CLI's one line, without the worker's ~20-line "Compute Failed"
    ERROR and traceback before it."""
    proc = _forcelab(["sweep", S, "--grid", "environment.offset=1.2,1e300", *SHORT, "--dask",
                      "--workers", "2", "--no-plot", "--out", "sw"], tmp_path)
    assert proc.returncode == 2, proc.stderr
    line = _one_error_line(proc)
    assert "leaves the workspace" in line and "sweep points in" in line


def test_the_first_compile_is_announced_once_on_a_terminal_only():
    """A fresh machine's first run compiles forcelab's kernels (30–60 s of silence): on a
    terminal the CLI says so once, at the first compile of a forcelab function (not of
    another package's); where stderr is not a terminal it installs nothing, so piped runs
    and the tests above keep a clean stderr."""
    import io

    import numba
    from numba.core import event

    from forcelab.cli import _compile_notice
    assert _compile_notice() is None               # pytest's stderr is not a terminal
    out = io.StringIO()
    notice = _compile_notice(out)
    try:
        def other(x):
            return x + 1

        def probe(x):
            return x + 2

        def probe2(x):
            return x + 3
        probe.__module__ = probe2.__module__ = "forcelab.probe"
        numba.njit(other)(1)
        assert out.getvalue() == ""
        numba.njit(probe)(1)
        numba.njit(probe2)(1)
        assert out.getvalue().count("compiling the numba kernels") == 1, out.getvalue()
    finally:
        event.unregister("numba:compile", notice)
