"""The hardware loop through ``pylibfranka`` against franky-sim (a MuJoCo FR3 speaking
libfranka's network protocol on 127.0.0.1), started and stopped here in its own process.

The grading signal is the contact force MuJoCo computes **on the server side** (a post-step
callback, sent back through a pipe), never what the client measures. franky-sim gives no
wrench estimate (``O_F_ext_hat_K`` reads zero), so the force source is forcelab's momentum
observer on the nominal model: the issue's 15 % claim. The server's per-step force
saw-tooths (it drops to zero on about 20 % of the steps while pressing, also with a plain
Jacobian-transpose push in-process and without joint friction: MuJoCo's contact, not the
loop), so the force is graded as its 50 ms moving mean. On this loaded 2-core machine the
simulator runs slower than wall-clock 1 kHz: runs are short and no wall-clock timing is
asserted; the compute-time budget is set loose (20 ms) for the press runs.

Skipped, with the reason, where the ``franka`` extra (pylibfranka, franky-sim) is absent;
``.ci/run`` installs it.
"""

import signal
import time

import numpy as np
import pytest

pytest.importorskip("pylibfranka", reason="the franka extra is not installed "
                    "(pip install forcelab[franka]): pylibfranka missing")
pytest.importorskip("franky_sim", reason="the franka extra is not installed "
                    "(pip install forcelab[franka]): franky-sim missing")

from forcelab import SafeStop, robots, scenarios
from forcelab.hardware import HardwareLimits, dry_run, run
from forcelab.hardware.link import FrankaLink
from forcelab.hardware.simulator import FrankySim, Table
from forcelab.metrics import summary
from forcelab.tasks.press import press_metrics
from provoke import Provoke

pytestmark = pytest.mark.timeout(180)    # a hung connection fails, it does not stall CI

#: The press tool: a sphere on the TCP (the hand's pads would touch one corner at a time).
TOOL = 0.015
LOOSE = dict(budget=0.02, misses=100)


@pytest.fixture(scope="module")
def sim():
    s = scenarios.build("fr3-press/osc")
    x0 = s.controller.robot.pose(s.q0)[0]
    with FrankySim(q0=s.q0, tool=TOOL, table=Table(top=x0[2] - TOOL)) as server:
        yield server


def _press(sim, name, duration=5.0, **kw):
    s = scenarios.build(name)
    sim.clear()
    r = run(s.controller, s.reference, sim.ip, duration, model=s.controller.robot, q0=s.q0,
            force="observer", realtime="ignore", meta=s.meta, **kw)
    return s, r, sim.contact()


def _server_force_last_second(r, contact, window=50):
    """The normal force on the table [N], 50 ms moving mean, over the run's last second.
    The server's record starts at the test's ``clear()``, just before the connection; the
    robot's clock starts at the connection (a few ms later, so the window is a few ms early)."""
    t, f, _ = contact
    fz = -f[:, 2]
    mean = np.convolve(fz, np.ones(window) / window, mode="same")
    end = t[0] + r.meta["robot_time_start"] + r.t[-1]
    last = (t > end - 1.0 + window * 5e-4) & (t <= end - window * 5e-4)
    return fz[(t > end - 1.0) & (t <= end)], mean[last]


def _still(sim):
    time.sleep(0.2)
    link = FrankaLink(sim.ip, "ignore")
    try:
        return float(np.abs(link.read().dq).max())
    finally:
        link.close()


@pytest.mark.parametrize("name", ["fr3-press/osc", "fr3-press/parallel"])
def test_press_and_slide_on_franky_sim_with_the_observer(sim, name):
    """The same controller objects and gains as ``fr3-press``, through pylibfranka: measured
    (5 s, last 1 s, 50 ms mean of the server's force) worst error 9.5–10.9 % over six runs
    (osc and parallel), mean 10.34–10.37 N; drift 0.57–0.62° / 1.07°; joint margin 0.61 rad.
    The bound is the issue's 15 % for the observer."""
    s, r, contact = _press(sim, name, limits=HardwareLimits(**LOOSE))
    raw, mean = _server_force_last_second(r, contact)
    assert raw.size > 900 and mean.size > 800
    err = 100 * np.abs(mean - 10.0).max() / 10.0
    assert err < 15.0, (err, mean.min(), mean.max())
    m = press_metrics(r, robots.get("fr3"))        # drift and joints from the robot's state
    assert m["orientation_drift_deg"] < 2.0, m
    assert m["joint_margin"] > 0.3, m
    assert np.all(r.q >= s.controller.robot.limits.lower)
    assert np.all(r.q <= s.controller.robot.limits.upper)
    t = r.meta["timing"]
    assert t["ticks"] == 5001 and t["success_rate_min"] == 1.0 and t["compute_median_ms"] > 0
    assert np.isfinite(summary(r)["rms_force"])          # it scores like a simulated run


def _sleepy(k):
    if k >= 200:
        time.sleep(0.02)


def _boom(k):
    if k == 300:
        raise RuntimeError("provoked")


def _interrupt(k):
    if k == 250:
        signal.raise_signal(signal.SIGINT)


@pytest.mark.parametrize("cause", ["force_cap", "workspace", "deadline", "controller",
                                   "interrupt"])
def test_each_stop_on_franky_sim(sim, cause):
    """A provoked cause ends the motion, keeps the log, names the cause; the arm is still."""
    s = scenarios.build("fr3-press/osc")
    x0 = s.controller.robot.pose(s.q0)[0]
    lim, controller = dict(LOOSE), s.controller
    if cause == "force_cap":
        lim["force_cap"] = 5.0                        # below the 10 N target
    elif cause == "workspace":
        lim["workspace"] = (x0[0] - 0.5, -1.0, 0.0, x0[0] + 0.01, 1.0, 1.0)   # the slide: +5 cm
    elif cause == "deadline":
        lim.update(budget=0.005, misses=3)
        controller = Provoke(controller, _sleepy)
    elif cause == "controller":
        controller = Provoke(controller, _boom)
    else:
        controller = Provoke(controller, _interrupt)
    with pytest.raises(SafeStop) as info:
        run(controller, s.reference, sim.ip, 3.0, model=s.controller.robot, q0=s.q0,
            force="observer", realtime="ignore", limits=HardwareLimits(**lim))
    stop = info.value
    assert stop.cause == cause, str(stop)
    r = stop.result
    assert r is not None and 10 < r.t.size < 3001 and np.all(np.isfinite(r.q))
    assert r.meta["stop_cause"] == cause
    assert _still(sim) < 0.02


def test_dry_run_on_franky_sim(sim):
    s = scenarios.build("fr3-press/osc")
    rep = dry_run(s.controller, s.reference, sim.ip, model=s.controller.robot, q0=s.q0,
                  force="observer", realtime="ignore")
    text = "\n".join(rep.lines)
    assert rep.ok, text
    # the robot's estimate is not simulated: the dry run says so, for force="robot"
    bad = dry_run(s.controller, s.reference, sim.ip, model=s.controller.robot, q0=s.q0,
                  force="robot", realtime="ignore")
    assert not bad.ok and "reads exactly zero" in bad.problems[0]
    # franky-sim's kinematics and mass matrix are the same URDF's: measured 0 mm, 2.6e-9
    assert "gravity torques vs the robot's: not compared" in text


def test_cli_runs_a_scenario_on_the_robot(sim, tmp_path):
    """``forcelab run fr3-press/osc --robot IP``: the dry run, then a 1 s run saved like a
    simulated one (measured: 1001 ticks, compute median 0.39 ms)."""
    import subprocess
    import sys

    from forcelab.sim.result import SimResult

    base = [sys.executable, "-m", "forcelab", "run", "fr3-press/osc", "--robot", sim.ip,
            "--realtime", "ignore"]
    p = subprocess.run([*base, "--dry-run", "--force", "observer"], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0 and "every check passed; nothing moved" in p.stdout, p.stderr
    p = subprocess.run([*base, "--force", "observer", "--set", "sim.duration=1.0", "--out",
                        str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and "1001 ticks" in p.stdout, (p.stdout, p.stderr)
    r = SimResult.load(tmp_path / "fr3-press_osc-robot")
    assert r.t.size == 1001 and r.meta["scenario"] == "fr3-press/osc"


def test_the_connection_leaves_the_threads_scheduling_as_it_found_it(sim):
    """libfranka's ``Robot`` puts the calling thread on SCHED_FIFO at priority 99 and leaves it
    there (measured: policy 0 → 1); a worker pool forked afterwards then spun forever in
    its BLAS threads (CI hung in ``tests/test_reproduce_parallel.py`` after this file).
    ``close`` puts the thread back, and a forked pool's work then finishes."""
    import os
    from concurrent.futures import ProcessPoolExecutor

    before = os.sched_getscheduler(0), os.sched_getparam(0).sched_priority
    link = FrankaLink(sim.ip, "ignore")
    try:
        during = os.sched_getscheduler(0)
        link.read()
    finally:
        link.close()
    assert (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority) == before
    if during == before[0]:
        pytest.skip("libfranka could not raise this thread's priority here (not root)")
    with ProcessPoolExecutor(2) as pool:       # what test_reproduce_parallel does
        done = [pool.submit(_inverse_in_child) for _ in range(2)]
        assert all(f.result(timeout=60) for f in done)


def _inverse_in_child() -> bool:
    from scipy.linalg import expm

    return bool(np.isfinite(expm(0.1 * np.eye(6) + 0.01)).all())
