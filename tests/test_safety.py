"""The safety layer (forcelab.safety, issue 23 item 1): the force cap stops a wound-up force
loop, anti-windup bounds it, joint speeds stop at the arm's declared limits naming the joint,
references out of reach are refused at build time, every limit holds on the logged true
signals to within one tick, and a guard that never trips changes nothing (bitwise)."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import forcelab
from forcelab import SafeStop, robots, simulate
from forcelab.environments import SpringWall
from forcelab.filters import Integrator
from forcelab.plants import ModelPlant
from forcelab.references import Constant, TrajectoryReference
from forcelab.safety import FORCE_CAP_FACTOR, FORCE_CAP_FLOOR, Safety, reach_ball
from forcelab.sim.checks import ContactWarning

WINDUP = {"faults.force_saturation": 8.0, "sim.duration": 5.0}


def setup(name, **over):
    sc = forcelab.scenarios.get(name)
    return sc.setup(sc.configure(over))


def force(res):
    return np.linalg.norm(res.f_contact, axis=1)


# ------------------------------------------------------------------ windup
def test_wound_up_force_loop_stops_at_the_force_cap_on_the_true_force():
    # On main this run presses 31 N at 0.5 s, 90 N at 2 s, 206 N at 5 s, without a stop.
    with pytest.raises(SafeStop, match=r"safety: contact force .* N > cap 80 N") as stop:
        forcelab.run("ur5-press/osc", WINDUP)
    exc = stop.value
    assert exc.cause == "force_cap"
    assert 1.0 < exc.t < 3.0                   # measured 1.750 s (MuJoCo 1.751 s)
    f = force(exc.result)
    cap = FORCE_CAP_FACTOR * 10.0
    assert exc.result.t[-1] == pytest.approx(exc.t)
    assert f[:-1].max() <= cap < f[-1] < cap * 1.02     # only the stop's own tick is over


def test_anti_windup_holds_the_true_force_within_three_times_the_target():
    res = forcelab.run("ur5-press/osc", {**WINDUP, "safety.force_integral": 10.0,
                                         "safety.force_cap": math.inf})
    f = -res.f_contact[:, 2]
    assert f.max() < 3.0 * 10.0                # measured 20.7 N (10 N asked, 8 N sensed)
    assert res.meta["safety"]["force_integral"] == 10.0
    wound = forcelab.run("ur5-press/osc", {**WINDUP, "safety.force_integral": math.inf,
                                           "safety.force_cap": math.inf})
    assert -wound.f_contact[-1, 2] > 150.0     # measured 206.9 N: the unbounded integral


# ------------------------------------------------------------------ joint velocity
def test_ur5_started_from_zeros_stops_at_its_velocity_limit_naming_the_joint():
    s = setup("ur5-press/osc", **{"sim.duration": 0.5})
    plant = ModelPlant(robots.get("ur5"))          # free space: the arm rushes to READY
    with pytest.raises(SafeStop, match=r"safety: joint 2 \(elbow_joint\) at 3\.\d+ rad/s > "
                                       r"limit 3\.15 rad/s at t = 0\.01\d s") as stop:
        simulate(plant, s.controller, s.reference, 0.5, q0=np.zeros(6))
    exc = stop.value
    assert exc.cause == "joint_velocity" and exc.t < 0.05       # measured 0.013 s
    v = np.abs(exc.result.v)
    assert v[:-1, 2].max() <= 3.15 < v[-1, 2] < 3.15 * 1.1
    with warnings.catch_warnings():                 # off: the arm reaches 13 rad/s in 0.1 s
        warnings.simplefilter("ignore")
        free = simulate(plant, s.controller, s.reference, 0.1, q0=np.zeros(6), safety=False)
    assert np.abs(free.v).max() > 2 * 3.2


def test_table_three_metres_below_the_tool_is_refused_at_build_time():
    with pytest.raises(ValueError, match=r"safety: the reference leaves the reach of 'ur5' "
                                         r"at t = 0\.000 s: .* 2\.70\d m from its base"):
        forcelab.run("ur5-press/osc", {"environment.gap": 3.0, "sim.duration": 1.0})


def test_a_hand_built_unreachable_reference_is_refused_with_the_numbers():
    s = setup("ur5-press/osc", **{"sim.duration": 0.5})
    ref = TrajectoryReference(position=[Constant(2.0), Constant(0.0), Constant(0.5)],
                              force=[0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"x_d = \[2\.0, 0\.0, 0\.5\] m is 2\.04\d m from its "
                                         r"base \[0\.0, 0\.0, 0\.0892\] m, beyond its reach "
                                         r"1\.2\d m"):
        simulate(ModelPlant(robots.get("ur5")), s.controller, ref, 0.5,
                 q0=np.array(robots.example_robots.READY["ur5"]))
    # a papers' arm, which declares no limits, is checked too
    planar = robots.get("planar-2dof")
    _, radius = reach_ball(planar)
    far = TrajectoryReference(position=[Constant(3 * radius), Constant(0.0)])
    w = setup("baseline/impedance-wall", **{"sim.duration": 0.1})
    with pytest.raises(ValueError, match="beyond its reach"):
        simulate(ModelPlant(planar), w.controller, far, 0.1)


def test_a_reference_that_leaves_the_reach_late_is_refused_at_the_first_sample_beyond():
    """The check samples a :class:`TrajectoryReference` in one vectorised pass
    (``table``): the time it names is the first of the 201 samples a call-a-time scan
    finds beyond the reach."""
    from forcelab.references.signals import Ramp
    from forcelab.safety import REACH_SLACK, SAMPLES, reference_reach
    planar = robots.get("planar-2dof")
    centre, radius = reach_ball(planar)
    ref = TrajectoryReference(position=[Ramp(0.5 * radius, radius), Constant(0.0)])
    times = np.linspace(0.0, 1.0, SAMPLES)
    first = next(t for t in times
                 if np.linalg.norm(ref(float(t)).x - centre) > radius * (1 + REACH_SLACK))
    assert 0.4 < first < 0.6
    with pytest.raises(ValueError, match=rf"at t = {first:.3f} s"):
        reference_reach(planar, ref, 1.0)
    reference_reach(planar, ref, 0.9 * first)        # within the reach until then


def test_a_wall_beyond_reach_warns_before_the_run():
    planar = robots.get("planar-2dof")
    centre, radius = reach_ball(planar)
    wall = SpringWall(np.array([1.0, 0.0]), centre[0] + 2 * radius, 5000.0)
    w = setup("baseline/impedance-wall", **{"sim.duration": 0.05})
    x0 = planar.fk(w.q0)
    ref = TrajectoryReference(position=[Constant(x0[0]), Constant(x0[1])], force=[1.0, 0.0])
    with pytest.warns(ContactWarning) as caught:
        res = simulate(ModelPlant(planar, wall), w.controller, ref, 0.05, q0=w.q0)
    said = [str(c.message) for c in caught]
    assert said[0].startswith("safety: the wall at offset") and "beyond the reach 2 m" in said[0]
    assert said[1].startswith("no contact in the whole run")      # and after the run
    assert res.meta["warnings"] == said


# ------------------------------------------------------------------ every limit, one tick
@settings(max_examples=6, deadline=None, derandomize=True)
@given(name=st.sampled_from(["ur5-press/osc", "panda-press/parallel",
                             "baseline/parallel-force-wall"]),
       cap=st.floats(10.2, 25.0), rate=st.floats(20.0, 500.0), scale=st.floats(0.02, 0.3),
       margin=st.floats(0.01, 0.08), seed=st.integers(0, 3))
def test_no_logged_sample_exceeds_a_set_limit_by_more_than_one_tick(name, cap, rate, scale,
                                                                    margin, seed):
    s = setup(name, **{"sim.duration": 0.4, "sensors.force_noise_std": 0.05})
    x0 = s.plant.robot.fk(s.plant.q if s.q0 is None else s.q0)
    box = tuple(x0 - margin) + tuple(x0 + margin)
    s.safety = Safety(force_cap=cap, torque_rate=rate, velocity_scale=scale, workspace=box)
    try:
        res = s.simulate(seed=seed)
    except SafeStop as exc:
        assert exc.cause in ("force_cap", "joint_velocity", "workspace"), exc
        res = exc.result
    n, dt = len(res), res.meta["dt_control"]
    # torque rate: a limiter, exact at every tick
    dtau = np.abs(np.diff(res.tau, axis=0))
    assert np.all(dtau <= rate * dt * (1 + 1e-9) + 1e-12)

    def within_one_tick(signal, limit):
        """Every row inside; the last (the stop's tick) over by at most one tick's change."""
        over = signal - limit
        assert np.all(over[:-1] <= 1e-12)
        step = np.max(np.abs(np.diff(signal)), initial=0.0) if n > 1 else 0.0
        assert over[-1] <= step + 1e-12

    within_one_tick(force(res), cap)
    for i, vmax in s.plant.monitor.velocity:
        within_one_tick(np.abs(res.v[:, i]), scale * vmax)
    lo, hi = np.array(box[:len(x0)]), np.array(box[len(x0):])
    for j in range(len(x0)):
        within_one_tick(res.x[:, j] - hi[j], 0.0)
        within_one_tick(lo[j] - res.x[:, j], 0.0)


def test_the_torque_rate_limit_bounds_every_command_step():
    free = forcelab.run("ur5-press/osc", {"sim.duration": 1.0})
    assert np.abs(np.diff(free.tau, axis=0)).max() > 0.3       # measured 0.350 N m a tick
    res = forcelab.run("ur5-press/osc", {"sim.duration": 1.0, "safety.torque_rate": 200.0})
    assert np.abs(np.diff(res.tau, axis=0)).max() <= 200.0 * 1e-3 * (1 + 1e-9)
    assert res.meta["safety"]["rate_limited_ticks"] > 10                 # measured 43
    assert force(res).max() < 2 * 10.0                                    # still presses


def test_every_force_integral_of_the_papers_laws_is_bounded_when_asked():
    # Paper A Method 2: the outer loop's x_r within bound / k_d of its start
    over = {"sim.duration": 1.0}
    free = forcelab.run("du-zhu/method2-2dof", over)
    s = setup("du-zhu/method2-2dof", **over, **{"safety.force_integral": 2.0})
    res = s.simulate()
    k_d = s.controller.outer[0].k_d
    assert res.meta["safety"]["force_integral"] == 2.0
    swing = np.abs(res["diag/x_r_0"] - res["diag/x_r_0"][0]).max()
    assert swing <= 2.0 / k_d * (1 + 1e-12)                  # 2.5 mm
    assert np.abs(free["diag/x_r_0"] - free["diag/x_r_0"][0]).max() > 5 * 2.0 / k_d  # 22 mm
    # Paper A Method 1: gamma * integral through -m s
    s = setup("du-zhu/method1-2dof", **over, **{"safety.force_integral": 2.0})
    s.simulate()
    sub = next(x for x in s.controller.subsystems if x.force)
    assert sub._int.limit[0] == pytest.approx(2.0 / (sub.g.m * sub.g.gamma))
    assert abs(sub._int.y[0]) <= sub._int.limit[0]
    # Paper B's force loop: |zeta| <= bound [N]
    s = setup("zhou/config-a-hybrid", **{"sim.duration": 0.3, "safety.force_integral": 0.005})
    s.simulate()
    assert np.all(np.abs(s.controller.zeta) <= 0.005)
    assert np.any(np.abs(s.controller.zeta) == 0.005)       # it binds (free: 0.023 N)
    s.safety = Safety(enabled=False)                         # off: the bound goes
    s.simulate()
    assert s.controller._zeta.limit is None and np.abs(s.controller.zeta).max() > 0.02


# ------------------------------------------------------------------ inactive: bitwise
def test_the_default_guard_leaves_a_shipped_scenario_bitwise_unchanged():
    on = forcelab.run("ur5-press/parallel", {"sim.duration": 1.0})
    off = forcelab.run("ur5-press/parallel", {"sim.duration": 1.0, "safety.enabled": False})
    assert on.meta["safety"]["force_cap"] == FORCE_CAP_FACTOR * 10.0
    assert on.meta["safety"]["velocity_limits"]["elbow_joint"] == 3.15
    assert "safety" not in off.meta
    assert sorted(on.signals) == sorted(off.signals)
    for k in on.signals:
        np.testing.assert_array_equal(on[k], off[k], err_msg=k)
    # a papers' arm declares no limits: no guard unless a limit is set
    assert "safety" not in forcelab.run("baseline/impedance-wall", {"sim.duration": 0.1}).meta
    capped = forcelab.run("baseline/impedance-wall", {"sim.duration": 0.1,
                                                      "safety.force_cap": 500.0})
    assert capped.meta["safety"]["force_cap"] == 500.0
    assert FORCE_CAP_FLOOR == 20.0


def test_bad_safety_values_are_refused_by_name():
    with pytest.raises(ValueError, match=r"safety.force_cap = -1.0"):
        Safety(force_cap=-1.0)
    with pytest.raises(ValueError, match=r"safety.velocity_scale"):
        forcelab.scenarios.get("ur5-press/osc").configure({"safety.velocity_scale": -2})
    s = setup("ur5-press/osc", **{"sim.duration": 0.1})
    s.safety = Safety(workspace=(0.0, 1.0))
    with pytest.raises(ValueError, match=r"safety.workspace = \(0.0, 1.0\): expected 6 values"):
        s.simulate()
    s.safety = Safety(workspace=(0, 0, 0, 1, 1, -1))
    with pytest.raises(ValueError, match="each lower bound must be below"):
        s.simulate()


# ------------------------------------------------------------------ anti-windup unit
def test_clamped_integrator_saturates_per_channel_and_unwinds_at_once():
    it = Integrator(3, limit=[1.0, 2.0, math.inf])
    for _ in range(50):
        it.step([1.0, -1.0, 1.0], 0.1)
    np.testing.assert_array_equal(it.y, [1.0, -2.0, it.y[2]])
    assert it.y[2] == pytest.approx(5.0)
    assert it.clamped.tolist() == [True, True, False]
    it.step([-1.0, 1.0, 0.0], 0.1)              # the error changes sign: unwinds at once
    np.testing.assert_allclose(it.y[:2], [0.9, -1.9])
    assert not it.clamped[:2].any()
    with pytest.raises(ValueError, match="integrator limit must be > 0"):
        Integrator(2, limit=[1.0, 0.0])
    with pytest.raises(ValueError, match="integrator limit must be > 0"):
        Integrator(2, limit=[1.0, 2.0, 3.0])


def test_an_inactive_bound_is_bitwise_the_plain_integrator():
    rng = np.random.default_rng(3)
    u = rng.standard_normal((500, 2))
    plain, never, inf = Integrator(2), Integrator(2, limit=1e9), Integrator(2)
    inf.set_limit(math.inf)
    assert inf.limit is None
    y = np.zeros(2)
    for row in u:
        y = y + 1e-3 * row
        for it in (plain, never, inf):
            it.step(row, 1e-3)
    for it in (plain, never, inf):
        np.testing.assert_array_equal(it.y, y)
