"""Joint limits on both plants (stops, effort saturation, velocity logging, the violation log
in ``meta["limit_violations"]``) and the true end-effector orientation ``Truth.quat``."""

import warnings

import numpy as np
import pytest

from forcelab import robots
from forcelab.controllers.base import Controller
from forcelab.plants import ModelPlant, MujocoPlant
from forcelab.plants.joint_stops import STOP_BAND
from forcelab.plants.limits import LimitMonitor
from forcelab.plants.model_plant import STOP_OMEGA_H
from forcelab.rotations import to_quaternion
from forcelab.signals import Reference
from forcelab.sim import simulate
from forcelab.sim.simulate import LimitWarning
from forcelab.transmissions import HarmonicDrive
from arm_limits import with_limits

PANDA = robots.get("panda")
PLANTS = {"model": ModelPlant, "mujoco": MujocoPlant}
J4 = 3                                # panda_joint4: upper limit -0.0698 rad


class Push(Controller):
    """Gravity compensation on its own copy of the arm plus a constant joint torque."""

    def __init__(self, robot, push):
        super().__init__()
        self.robot = robot.copy()
        self.push = np.asarray(push, float)

    def step(self, t, meas, ref):
        return self.robot.gravity(meas.q) + self.push


class Const(Controller):
    """A constant command."""

    def __init__(self, u):
        super().__init__()
        self.u = np.asarray(u, float)

    def step(self, t, meas, ref):
        return self.u


def run(plant, push, q0, v0=None, duration=1.0, robot=PANDA, const=False):
    """``simulate`` the push (``const``: the command ``push`` itself); the result and the
    LimitWarnings it issued. The safety layer is off: these tests drive joints past their
    limits on purpose to test the plant's own stops and record (its velocity stop is
    tested in ``test_safety.py``)."""
    ctl = Const(push) if const else Push(robot, push)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = simulate(plant, ctl, lambda t: Reference(), duration, q0=q0, v0=v0,
                       safety=False)
    return res, [w for w in caught if issubclass(w.category, LimitWarning)]


def records(res, kind):
    return {r["joint"]: r for r in res.meta["limit_violations"] if r["kind"] == kind}


def start():
    q0 = PANDA.neutral()
    q0[J4] = -0.5
    return q0


# ------------------------------------------------------------------ position stops
@pytest.mark.parametrize("kind", PLANTS)
def test_a_joint_driven_into_its_limit_stops_there_and_is_logged(kind):
    push = np.zeros(7)
    push[J4] = 30.0                   # toward the upper limit, on top of gravity compensation
    res, caught = run(PLANTS[kind](PANDA), push, start())
    excess = res.q[:, J4] - PANDA.limits.upper[J4]
    # measured: worst 0.0145 (model) / 0.0121 (MuJoCo) rad at the impact (11 rad/s);
    # pressed by 30 N m it settles 1.05e-3 (model) / 8.7e-6 (MuJoCo) rad beyond, at rest
    assert excess.max() < 0.03
    assert excess[-1] < (2.5e-3 if kind == "model" else 2e-5)
    assert abs(res.v[-1, J4]) < 1e-4
    rec = records(res, "position")
    assert list(rec) == [J4]
    r = rec[J4]
    assert r["name"] == "panda_joint4" and r["unit"] == "rad"
    assert 1 <= r["episodes"] <= 2                 # measured 2: one rebound off the impact
    assert r["limit"] == pytest.approx(PANDA.limits.upper[J4])
    assert r["worst"] == pytest.approx(excess.max(), rel=1e-12)
    hit = np.flatnonzero(excess > 0)
    assert r["ticks"] == hit.size and r["first_t"] == pytest.approx(res.t[hit[0]])
    assert r["last_t"] == pytest.approx(res.t[-1])
    # the per-tick signal: the signed excess beyond the range, 0 inside
    assert np.array_equal(res.signals["limit/position"][:, J4], np.maximum(excess, 0.0))
    assert not np.any(np.delete(res.signals["limit/position"], J4, axis=1))
    assert len(caught) == 1 and "panda_joint4" in str(caught[0].message)


def test_the_lower_limit_stops_too_and_a_joint_leaving_its_stop_is_not_held():
    push = np.zeros(7)
    push[J4] = -30.0                  # toward the lower limit -3.0718
    q0 = start()
    q0[J4] = -2.9
    plant = ModelPlant(PANDA)
    res, _ = run(plant, push, q0, duration=0.5)
    excess = PANDA.limits.lower[J4] - res.q[:, J4]
    assert excess.max() < 0.03 and excess[-1] < 2.5e-3
    assert res.signals["limit/position"][-1, J4] == pytest.approx(-excess[-1])
    res, _ = run(plant, -push, None, duration=0.2)       # pushed back: it leaves at once
    assert res.q[-1, J4] > PANDA.limits.lower[J4] + 0.05
    assert records(res, "position")[J4]["ticks"] < 20


def test_stop_gains_follow_the_start_inertia_and_the_step():
    plant = ModelPlant(PANDA)
    q0 = start()
    plant.reset(q0)
    m = 1.0 / np.diag(np.linalg.inv(PANDA.mass_matrix(q0)))
    for h in (1e-3, 2.5e-4):
        kd = plant.stop_gains(h)
        assert np.allclose(np.sqrt(kd[:, 0] / m) * h, STOP_OMEGA_H, rtol=1e-12)
        assert np.allclose(kd[:, 1], 2.0 * np.sqrt(kd[:, 0] * m), rtol=1e-12)
    with pytest.raises(ValueError, match="plant step h"):
        plant.stop_gains(0.0)


def test_infinite_or_huge_ranges_mean_no_stop_and_nothing_logged():
    r = robots.get("planar-2dof")
    for lo, hi in ((-np.inf, np.inf), (-1e7, 1e7)):
        free = with_limits(r, lower=[lo, lo], upper=[hi, hi])
        assert LimitMonitor(free).position == []
        plant = ModelPlant(free)
        plant.reset([0.3, -0.4], [1.0, -0.5])
        widest = 0.0
        for _ in range(2000):                   # swings 0.28 rad past -π (t = 1.21..1.62 s)
            plant.observe(np.zeros(2))
            plant.step(np.zeros(2), 1e-3)
            widest = max(widest, abs(plant.q[0]))
        assert widest > np.pi + 0.2
        assert plant.limit_violations() == []
        assert not plant.stop_gains(1e-3).any()


def test_a_run_inside_the_limits_is_bitwise_unchanged_and_logs_nothing():
    q0 = start()
    push = np.zeros(7)
    push[0] = 0.5
    with_stops, caught = run(ModelPlant(PANDA), push, q0, duration=0.3)
    without, _ = run(ModelPlant(PANDA, enforce_limits=False), push, q0, duration=0.3)
    assert np.array_equal(with_stops.q, without.q) and np.array_equal(with_stops.v, without.v)
    assert with_stops.meta["limit_violations"] == [] and not caught
    assert not [k for k in with_stops.signals if k.startswith("limit/")]


def test_enforce_limits_off_lets_the_joint_through_but_still_logs_it():
    push = np.zeros(7)
    push[J4] = 30.0
    res, _ = run(ModelPlant(PANDA, enforce_limits=False), push, start(), duration=0.3)
    assert res.q[-1, J4] - PANDA.limits.upper[J4] > 0.5
    assert records(res, "position")[J4]["worst"] > 0.5


# ------------------------------------------------------------------ effort
@pytest.mark.parametrize("kind", PLANTS)
def test_effort_saturation_clips_the_command_and_is_logged(kind):
    j, bound = 6, PANDA.limits.effort[6]          # panda_joint7: 12 N m
    q0 = start()
    g = PANDA.gravity(q0)                         # within the limits at q0
    over, at = g.copy(), g.copy()
    over[j], at[j] = 20.0, bound
    cls = PLANTS[kind]
    clipped, caught = run(cls(PANDA, saturate_effort=True), over, q0, duration=0.03,
                          const=True)
    exact, _ = run(cls(PANDA, saturate_effort=True), at, q0, duration=0.03, const=True)
    assert np.array_equal(clipped.q, exact.q) and np.array_equal(clipped.v, exact.v)
    assert records(exact, "effort") == {}
    free, _ = run(cls(PANDA, saturate_effort=False), over, q0, duration=0.03,
                  const=True)                                        # logged, not clipped
    assert abs(free.q[-1, j] - q0[j]) > 1.5 * abs(clipped.q[-1, j] - q0[j])   # 20/12
    np.testing.assert_allclose(clipped.tau_joint[1:, j], bound, rtol=1e-12)
    r = records(clipped, "effort")[j]
    assert r["saturated"] is True and r["unit"] == "N m" and r["limit"] == bound
    assert r["ticks"] == len(clipped) - 1 and r["first_t"] == 0.0       # one per command
    assert r["worst"] == pytest.approx(8.0)
    excess = clipped.signals["limit/effort"]
    assert np.all(excess[:-1, j] == 8.0) and not np.any(np.delete(excess, j, axis=1))
    assert records(free, "effort")[j]["saturated"] is False
    assert any("effort of joint 6" in str(w.message) for w in caught)


@pytest.mark.parametrize("kind", PLANTS)
def test_effort_saturation_through_a_harmonic_drive_bounds_the_output_side_command(kind):
    r = with_limits(robots.get("planar-2dof"), effort=[200.0, 200.0])   # 200 N m declared
    q0 = np.array([0.3, 0.6])
    g = r.gravity(q0)
    over, at = np.array([300.0, g[1]]), np.array([200.0, g[1]])
    cls = PLANTS[kind]
    res, _ = run(cls(r, transmission=HarmonicDrive(), saturate_effort=True), over, q0,
                 duration=0.02, robot=r, const=True)
    exact, _ = run(cls(r, transmission=HarmonicDrive(), saturate_effort=True), at, q0,
                   duration=0.02, robot=r, const=True)
    assert np.array_equal(res.q, exact.q) and np.array_equal(res.aux, exact.aux)
    assert records(res, "effort")[0]["saturated"] is True
    if kind == "mujoco":               # MuJoCo's own clamp: the rotor's motor at ±effort/δ
        plant = cls(r, transmission=HarmonicDrive(), saturate_effort=True)
        m, ratio = plant.model, plant.drive.ratio
        for i in range(2):
            a = m.actuator(i).id
            assert m.actuator_ctrllimited[a]
            assert m.actuator_ctrlrange[a].tolist() == [-200.0 / ratio, 200.0 / ratio]


def test_effort_zero_or_inf_means_unlimited():
    r = robots.get("planar-2dof")
    for e in (0.0, np.inf):
        free = with_limits(r, effort=[e, e])
        assert LimitMonitor(free).effort == []
        plant = ModelPlant(free, saturate_effort=True)
        plant.reset([0.3, 0.6])
        plant.step(np.array([1e4, 0.0]), 1e-3)
        assert plant.command_excess is None and plant.limit_violations() == []


# ------------------------------------------------------------------ velocity
@pytest.mark.parametrize("kind", PLANTS)
def test_a_velocity_above_its_limit_is_logged_not_clipped(kind):
    v0 = np.zeros(7)
    v0[0] = 3.0                                   # panda_joint1: 2.175 rad/s
    res, caught = run(PLANTS[kind](PANDA), np.zeros(7), start(), v0=v0, duration=0.05)
    assert res.v[0, 0] == 3.0                     # no clipping
    r = records(res, "velocity")[0]
    assert r["unit"] == "rad/s" and r["limit"] == pytest.approx(2.175) and r["first_t"] == 0.0
    assert r["worst"] == pytest.approx(np.abs(res.v[:, 0]).max() - 2.175)
    assert res.signals["limit/velocity"][0, 0] == pytest.approx(3.0 - 2.175)
    assert "limit/position" not in res.signals and caught


# ------------------------------------------------------------------ orientation
def test_quat_on_the_model_plant_is_the_pinocchio_pose_and_mujoco_matches_it():
    rng = np.random.default_rng(7)
    mp, mj = ModelPlant(PANDA), MujocoPlant(PANDA)
    for _ in range(10):
        q = rng.uniform(PANDA.limits.lower, PANDA.limits.upper)
        mp.reset(q)
        mj.reset(q)
        a, b = mp.observe(np.zeros(7)), mj.observe(np.zeros(7))
        _, R, _ = PANDA.pose(q)
        # the compiled plant's observe forms R_TE in its own order: equal to rounding
        assert np.abs(a.quat - to_quaternion(R)).max() < 1e-14
        assert a.quat.shape == (4,) and abs(np.linalg.norm(b.quat) - 1) < 1e-12
        assert np.abs(a.quat - b.quat).max() < 1e-9          # measured 2.5e-14


def test_simulate_logs_quat_for_spatial_arms_only():
    res, _ = run(ModelPlant(PANDA), np.zeros(7), start(), duration=0.01)
    assert res.signals["quat"].shape == (len(res), 4)
    _, R, _ = PANDA.pose(res.q[-1])
    assert np.allclose(res.signals["quat"][-1], to_quaternion(R), atol=1e-12)
    r = robots.get("planar-2dof")
    for cls in PLANTS.values():
        plant = cls(r)
        plant.reset([0.3, 0.6])
        assert plant.observe(np.zeros(2)).quat.size == 0
        res, _ = run(plant, np.zeros(2), None, duration=0.01, robot=r)
        assert "quat" not in res.signals


# ------------------------------------------------------------------ inputs
@pytest.mark.parametrize("kind", PLANTS)
@pytest.mark.parametrize("arg", ["enforce_limits", "saturate_effort"])
@pytest.mark.parametrize("bad", [1, "yes", None, np.nan])
def test_limit_flags_refuse_what_is_not_a_bool(kind, arg, bad):
    with pytest.raises(ValueError, match=f"{arg} must be True or False"):
        PLANTS[kind](robots.get("planar-2dof"), **{arg: bad})


def test_violations_are_json_friendly_and_cleared_by_every_run():
    import json

    push = np.zeros(7)
    push[J4] = 30.0
    plant = ModelPlant(PANDA)
    res, _ = run(plant, push, start(), duration=0.2)
    text = json.dumps(res.meta["limit_violations"])
    assert json.loads(text) == res.meta["limit_violations"]
    assert issubclass(LimitWarning, UserWarning)
    res, _ = run(plant, np.zeros(7), start(), duration=0.05)     # a new run, inside
    assert res.meta["limit_violations"] == []


# ------------------------------------------------------------------ the stops as a part
def test_joint_stops_push_back_only_beyond_a_limit():
    """:class:`JointStops` on the Panda: no torque inside the range, ``−(k p + d ṗ)`` beyond
    the upper limit of joint 4 (only while it pushes back), and the scan's three states."""
    plant = ModelPlant(PANDA)
    plant.reset(start())
    stops, h = plant.stops, 1e-3
    k, d = plant.stop_gains(h)[J4]
    q, v = start(), np.zeros(7)
    assert stops.torque(q, v) is None and stops.scan(np.concatenate([q, v]), h) == 0
    q[J4] = PANDA.limits.upper[J4] + 1e-3
    tau = stops.torque(q, v)
    assert tau[J4] == pytest.approx(-k * 1e-3, rel=1e-12) and np.count_nonzero(tau) == 1
    v[J4] = -2.0 * k * 1e-3 / d                         # leaving faster than the spring
    assert stops.torque(q, v) is None                   # pushes, never pulls
    assert stops.scan(np.concatenate([q, v]), h) == 2
    q[J4] = PANDA.limits.upper[J4] - 0.5 * STOP_BAND    # inside, within the band
    assert stops.scan(np.concatenate([q, np.zeros(7)]), h) == 1


def test_the_stops_are_a_part_the_model_plant_is_given():
    """``ModelPlant(stops=JointStops(omega_h, damping))``: stops at half today's ``ω h``
    are a quarter as stiff and half as damped (``k = m ω²``, ``d = 2 ζ m ω``), and joint 4,
    pushed past its limit by 30 N m, settles four times as deep (``τ/k``; measured 1.055e-3
    and 4.220e-3 rad after 0.3 s, ratio 3.9999); a part without the interface
    is refused at construction, naming what it lacks."""
    from forcelab.plants.joint_stops import JointStops
    h = 1e-3
    today, soft = ModelPlant(PANDA), ModelPlant(PANDA, stops=JointStops(STOP_OMEGA_H / 2))
    for p in (today, soft):
        p.reset(start())
    k0, d0 = today.stop_gains(h)[J4]
    k1, d1 = soft.stop_gains(h)[J4]
    assert k1 == pytest.approx(k0 / 4, rel=1e-12) and d1 == pytest.approx(d0 / 2, rel=1e-12)
    push = np.zeros(7)
    push[J4] = 30.0
    depth = [run(ModelPlant(PANDA, stops=s), push, start(), duration=0.3)[0].q[-1, J4]
             - PANDA.limits.upper[J4] for s in (JointStops(), JointStops(STOP_OMEGA_H / 2))]
    assert depth[0] > 5e-4 and depth[1] == pytest.approx(4 * depth[0], rel=1e-3)
    with pytest.raises(TypeError, match=r"stops=object: .* lacks bind, restart"):
        ModelPlant(PANDA, stops=object())
    with pytest.raises(ValueError, match="omega_h"):
        JointStops(-1.0)
