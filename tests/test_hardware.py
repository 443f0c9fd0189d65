"""The hardware loop (``forcelab.hardware``) driven through a fake robot: a forcelab plant
behind the robot link's interface (``hardware.fake.PlantLink``), no libfranka needed.

What runs against the real protocol (franky-sim) is in ``tests/test_hardware_sim.py``.
Bounds are about twice what is measured (values in the comments).
"""

import signal

import numpy as np
import pytest

from forcelab import SafeStop, robots, scenarios
from forcelab.hardware import HardwareLimits, ModelMismatch, StartPoseError, dry_run, run
from forcelab.hardware.agreement import measure
from forcelab.hardware.fake import PlantLink
from forcelab.hardware.force import RedundantMomentumObserver
from forcelab.hardware.loop import anchor
from forcelab.metrics import summary
from forcelab.sim.result import SimResult
from forcelab.tasks.press import press_metrics
from provoke import Provoke


def _setup(name="fr3-press/osc"):
    return scenarios.build(name)


def _link(s, q0=None, **kw):
    return PlantLink(s.plant, q0=s.q0 if q0 is None else q0, **kw)


def test_press_through_the_loop_matches_the_simulation():
    """The loop on the model plant with the robot's wrench estimate (the plant's contact
    force) holds the press as the simulator does: measured 0.006 % worst force error, 0.15°."""
    s = _setup()
    r = run(s.controller, s.reference, _link(s), 3.0, model=s.controller.robot, q0=s.q0,
            force="robot", limits=HardwareLimits(budget=0.05, misses=100))
    m = press_metrics(r, robots.get("fr3"))
    assert m["force_error_pct"] < 0.1 and m["orientation_drift_deg"] < 0.3, m
    assert r.meta["force_source"] == "robot" and r.meta["hardware"]
    t = r.meta["timing"]
    assert t["ticks"] == 3001 and t["compute_median_ms"] > 0 and t["success_rate_min"] == 1.0
    assert t["compute_p99_ms"] >= t["compute_median_ms"] and t["compute_max_ms"] >= t[
        "compute_p99_ms"]
    # the command written excludes the nominal gravity the robot adds
    q = r.q[100]
    np.testing.assert_allclose(r.signals["tau_sent"][100],
                               r.tau[100] - s.controller.robot.gravity(q), atol=1e-9)


def test_result_scores_saves_and_plots_like_a_simulated_one(tmp_path):
    s = _setup()
    r = run(s.controller, s.reference, _link(s), 0.5, model=s.controller.robot, q0=s.q0,
            limits=HardwareLimits(budget=0.05, misses=100), meta=s.meta)
    m = summary(r)      # the scenario's axes: position on x, y, force on z
    sim = summary(scenarios.run("fr3-press/osc", {"sim.duration": 0.5}))
    for key in ("rms_position", "rms_force", "iae_force"):   # measured within 0.1 %
        assert m[key] == pytest.approx(sim[key], rel=0.02), (key, m, sim)
    d = r.save(tmp_path / "run")
    back = SimResult.load(d)
    np.testing.assert_array_equal(back.f_contact, r.f_contact)
    assert back.meta["timing"]["ticks"] == r.meta["timing"]["ticks"]
    r.plot(tmp_path / "run.png")
    assert (tmp_path / "run.png").stat().st_size > 10_000


def test_observer_force_source_on_a_redundant_arm():
    """The momentum observer's least-squares force on the 7-joint arm, on the model plant:
    measured 0.6 % worst error of the true force (the plant's) over the last second."""
    s = _setup()
    link = _link(s, wrench=False)
    r = run(s.controller, s.reference, link, 3.0, model=s.controller.robot, q0=s.q0,
            force="observer", limits=HardwareLimits(budget=0.05, misses=100))
    true = -link.plant.observe(np.zeros(7)).f_contact[2]
    assert abs(true - 10.0) < 0.3, true
    assert np.abs(r.f_contact[-1000:, 2] + 10.0).max() < 0.5
    with pytest.raises(ValueError, match="bandwidth"):
        RedundantMomentumObserver(s.controller.robot, bandwidth=-1.0)


def test_the_compiled_kernels_are_loaded_before_the_motion(monkeypatch):
    """The loop runs the controller's and the observer's first ticks before the robot moves
    (``loop._warm``), then resets both: the first motion tick already finds the kernels of
    the compiled law and of the observer loaded (a first call inside the 1 kHz loop held the
    last command 0.2 s on franky-sim's FR3 and pressed 100 N into the table), and the run is
    the one without the warm-up, bit for bit."""
    from forcelab.controllers import task_space_compiled
    from forcelab.estimators import momentum_compiled
    from forcelab.hardware import loop
    runs, calls, law = [], [], task_space_compiled.pose_law
    monkeypatch.setattr(task_space_compiled, "pose_law", lambda *a: calls.append(1) or law(*a))
    for warm in (True, False):
        s = _setup()
        if not warm:
            monkeypatch.setattr(loop, "_warm", lambda *a: 0.0)
        runs.append(run(s.controller, s.reference, _link(s, wrench=False), 0.05,
                        model=s.controller.robot, q0=s.q0, force="observer",
                        limits=HardwareLimits(budget=0.05, misses=100)))
        if warm:
            assert runs[0].meta["warm_s"] > 0 and len(calls) == 2 + 50   # 2 warm-up ticks
            assert momentum_compiled.momentum_update.signatures
    for k in ("q", "tau", "f_contact"):
        np.testing.assert_array_equal(getattr(runs[0], k), getattr(runs[1], k))


def test_start_move_then_anchored_reference():
    """A start 0.2 rad away is reached by the slow move; the reference is anchored there."""
    s = _setup()
    start = np.array(s.q0) + np.array([0.2, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0])
    link = _link(s, q0=start)
    r = run(s.controller, s.reference, link, 0.2, model=s.controller.robot, q0=s.q0,
            force="robot", limits=HardwareLimits(budget=0.05, misses=100))
    assert np.abs(r.q[0] - s.q0).max() < 0.01
    # 0.2 rad at 0.2 rad/s peak: T = 1.875 s, + 0.3 s settling
    assert 2.1 < r.meta["start_move_s"] < 2.3
    assert np.abs(r.meta["anchor_dx"]).max() < 5e-3
    with pytest.raises(SafeStop, match="leaves the workspace") as info:   # checked moving too
        run(s.controller, s.reference, _link(s, q0=start), 0.2, model=s.controller.robot,
            q0=s.q0, limits=HardwareLimits(workspace=(0, -1, 0, 0.3, 1, 1)))
    assert info.value.cause == "workspace" and info.value.result is None   # nothing logged
    with pytest.raises(StartPoseError, match=r"0\.2000 rad \(joint 0\)"):
        run(s.controller, s.reference, _link(s, q0=start), 0.2, model=s.controller.robot,
            q0=s.q0, start="refuse")


def test_anchor_moves_position_and_orientation():
    s = _setup()
    model = s.controller.robot
    q = np.array(s.q0) + 0.05
    a = anchor(s.reference, model, q)
    x, R, _ = model.pose(q)
    np.testing.assert_allclose(a(0.0).x, x, atol=1e-12)
    np.testing.assert_allclose(a(0.0).R, R, atol=1e-12)
    np.testing.assert_allclose(a(1.0).x - a(0.0).x, s.reference(1.0).x - s.reference(0.0).x,
                               atol=1e-12)


@pytest.mark.parametrize("case", ["force_cap", "workspace", "deadline", "controller",
                                  "interrupt", "joint_velocity", "cartesian_speed"])
def test_each_stop_names_its_cause_keeps_the_log_and_leaves_the_arm_still(case):
    import time

    s = _setup()
    model = s.controller.robot
    x0 = model.pose(s.q0)[0]
    lim = dict(budget=0.05, misses=100)
    controller = s.controller
    if case == "force_cap":
        lim["force_cap"] = 5.0
    elif case == "workspace":          # the slide goes 5 cm along +x: a box 2 cm wide
        lim["workspace"] = (x0[0] - 0.02, -1, 0, x0[0] + 0.02, 1, 1)
    elif case == "deadline":
        lim.update(budget=0.002, misses=3)
        controller = Provoke(controller, lambda k: time.sleep(0.01) if k >= 200 else None)
    elif case == "controller":
        def boom(k):
            if k == 300:
                raise RuntimeError("provoked")
        controller = Provoke(controller, boom)
    elif case == "interrupt":
        controller = Provoke(controller,
                             lambda k: signal.raise_signal(signal.SIGINT) if k == 250 else None)
    elif case == "joint_velocity":
        lim["joint_speed"] = 0.002          # 0.5 % of 2.62 rad/s: the slide exceeds it
    elif case == "cartesian_speed":
        lim["cartesian_speed"] = 0.02       # the slide peaks at 0.079 m/s
    link = _link(s)
    with pytest.raises(SafeStop) as info:
        run(controller, s.reference, link, 4.0, model=model, q0=s.q0, force="robot",
            limits=HardwareLimits(**lim))
    stop = info.value
    assert stop.cause == case, str(stop)
    r = stop.result
    assert r is not None and 0 < r.t.size < 4001 and np.all(np.isfinite(r.q))
    assert r.meta["stop_cause"] == case and str(stop) == r.meta["stop_message"]
    assert r.t[-1] <= stop.t + 1e-9
    assert np.abs(link.plant.observe(np.zeros(7)).v).max() < 0.01   # braked: still


def test_libfranka_exception_ends_cleanly():
    s = _setup()
    link = _link(s)

    orig = link.start

    def start():
        ctrl = orig()
        write = ctrl.write

        def failing(tau):
            if link.time > 0.3:
                raise RuntimeError("libfranka: communication_constraints_violation")
            write(tau)
        ctrl.write = failing
        return ctrl
    link.start = start
    with pytest.raises(SafeStop) as info:
        run(s.controller, s.reference, link, 2.0, model=s.controller.robot, q0=s.q0,
            force="robot", limits=HardwareLimits(budget=0.05, misses=100))
    assert info.value.cause == "libfranka"
    assert "communication_constraints_violation" in str(info.value)
    assert 250 < info.value.result.t.size < 400


def test_model_agreement_refuses_a_wrong_model():
    s = _setup()
    link = _link(s)
    sample = link.read()
    a = measure(s.controller.robot, sample, link.vendor_model())
    assert a.position < 1e-12 and a.mass < 1e-12 and a.gravity < 1e-9
    wrong = robots.get("fr3").scaled(1.3)
    with pytest.raises(ModelMismatch, match=r"mass matrix off by 30 %.*gravity torques off"):
        run(s.controller, s.reference, _link(s), 0.1, model=wrong, q0=s.q0)
    with pytest.raises(ModelMismatch, match="end-effector position off by"):
        run(s.controller, s.reference, _link(s), 0.1, model=robots.get("panda"), q0=s.q0)


def test_dry_run_checks_without_moving():
    s = _setup()
    start = np.array(s.q0) + 0.1
    link = _link(s, q0=start)
    rep = dry_run(s.controller, s.reference, link, 10.0, model=s.controller.robot, q0=s.q0,
                  force="ft", ft=lambda sample: np.array([0.0, 0.0, -0.5]))
    text = "\n".join(rep.lines)
    assert rep.ok, text
    assert "start move: 0.1000 rad" in text and "mass matrix" in text and "force cap" in text
    assert "force source 'ft': [0.0, 0.0, -0.5] N at rest" in text
    assert link.time == 0.0 and not link.sent                 # nothing was commanded
    np.testing.assert_allclose(link.read().q, start)
    bad = dry_run(s.controller, s.reference, _link(s, q0=start), model=s.controller.robot,
                  q0=s.q0, start="refuse")
    assert not bad.ok and any("refuse to start" in p for p in bad.problems)
    # the fake reports the plant's contact as the robot's estimate: zero while only touching
    assert any("reads exactly zero" in p for p in bad.problems)


@pytest.mark.parametrize("kw, message", [
    (dict(force="magic"), "force source 'magic'"),
    (dict(force="ft"), "needs ft="),
    (dict(start="jump"), "start = 'jump'"),
    (dict(limits=dict(force_cap=-1.0)), "limits.force_cap = -1"),
    (dict(limits=dict(workspace=(0, 0, 0, 1, 1))), "expected 6 values"),
    (dict(limits=dict(misses=0)), "limits.misses = 0"),
])
def test_bad_arguments_are_refused_by_name(kw, message):
    s = _setup()
    with pytest.raises(ValueError, match=message):
        run(s.controller, s.reference, _link(s), 1.0, model=s.controller.robot, q0=s.q0, **kw)


def test_robot_must_be_an_address_or_a_link():
    s = _setup()
    with pytest.raises(ValueError, match="IP address or a link object"):
        run(s.controller, s.reference, 42, 1.0, model=s.controller.robot)


def test_cli_robot_options_are_checked_before_any_work():
    import subprocess
    import sys

    p = subprocess.run([sys.executable, "-m", "forcelab", "run", "fr3-press/osc", "--dry-run"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "--dry-run needs --robot" in p.stderr
    p = subprocess.run([sys.executable, "-m", "forcelab", "run", "panda-press/osc", "--robot",
                        "127.0.0.1", "--dry-run"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "is not the FR3" in p.stderr, p.stderr


def test_the_scenarios_safety_section_sets_the_robots_limits():
    from forcelab.cli import robot_limits

    cfg = scenarios.config("fr3-press/osc", {"safety.force_cap": 25.0,
                                             "safety.workspace": (0, -1, 0, 1, 1, 1)})
    lim = robot_limits(cfg)
    assert lim.force_cap == 25.0 and lim.workspace == (0, -1, 0, 1, 1, 1)
    assert lim.torque_rate == 1000.0          # the FR3's, where the scenario sets none
    assert robot_limits(scenarios.config("fr3-press/osc")) == HardwareLimits()


def test_a_failure_of_forcelabs_own_code_mid_motion_still_stops_the_arm():
    """An F/T callable that fails after 0.3 s: cause ``error``, the log kept, the arm still
    (only what the link itself raises is ``libfranka``)."""
    s = _setup()
    link = _link(s)

    def ft(sample):
        if sample.time > 0.3:
            raise OSError("F/T sensor unplugged")
        return np.array([0.0, 0.0, -10.0])
    with pytest.raises(SafeStop, match="forcelab: OSError: F/T sensor unplugged") as info:
        run(s.controller, s.reference, link, 2.0, model=s.controller.robot, q0=s.q0,
            force="ft", ft=ft, limits=HardwareLimits(budget=0.05, misses=100))
    assert info.value.cause == "error" and 290 < info.value.result.t.size < 310
    assert np.abs(link.plant.observe(np.zeros(7)).v).max() < 0.01
