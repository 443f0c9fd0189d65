"""Real arms: full-pose interaction control on the Panda (7 joints) and the UR5 (6 joints).

Every claim is checked on the plant's true signals (``f_contact``, ``q``, ``quat``); bounds
are about twice what is measured (the measured values are in the comments).
"""

import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import forcelab
from closed_form import dynamics
from forcelab import robots
from forcelab.controllers import (CartesianImpedance, GainWarning, ImpedanceGains, ModalGains,
                                  OperationalSpaceControl, ParallelForceGains,
                                  ParallelForcePosition)
from forcelab.controllers.task_space import PoseTask, sampled_spectral_radius
from forcelab.references import TrajectoryReference
from forcelab.rotations import angle_between, exp3, orientation_error, quaternion_angles
from forcelab.sections import PlantConfig, make_plant
from forcelab.tasks.press import PressScenarioConfig, press_metrics, press_task

DURATION = 4.0
#: Worst force error over the last second [%] per controller: measured 3.7 / 2.7
#: (impedance: no force sensor, f = f_d K_e / (K_e + K_n)), 0.16 / 0.01 (parallel),
#: 0.005 / 0.002 (OSC with the force loop) on the Panda / UR5.
FORCE_ERROR_PCT = {"impedance": 7.5, "parallel": 0.4, "osc": 0.02}


@pytest.fixture(scope="module")
def press_runs():
    return {(arm, c): forcelab.run(f"{arm}-press/{c}", {"sim.duration": DURATION})
            for arm in ("panda", "ur5") for c in ("impedance", "parallel", "osc")}


@pytest.mark.parametrize("arm", ["panda", "ur5"])
@pytest.mark.parametrize("controller", ["impedance", "parallel", "osc"])
def test_press_holds_force_pose_and_limits(press_runs, arm, controller):
    r = press_runs[arm, controller]
    robot = robots.get(arm)
    m = press_metrics(r, robot)
    assert m["force_error_pct"] < min(10.0, FORCE_ERROR_PCT[controller]), m
    assert m["orientation_drift_deg"] < 2.0, m          # measured ≤ 1.28° (Panda impedance)
    # inside the limits with room to spare: measured 0.63 rad (Panda q4), 1.46 rad (UR5 q3)
    assert m["joint_margin"] > {"panda": 0.3, "ur5": 0.7}[arm], m
    assert robot.within_limits(r.q.min(axis=0)) or np.all(r.q >= robot.limits.lower)
    # the self-motion is at rest: measured 2.4e-4 rad/s (Panda), none on the UR5
    assert m["null_space_speed"] < 5e-4, m
    assert np.all(r.diag("orientation_error") < np.radians(2.0))


def test_same_classes_and_gain_settings_on_both_arms():
    for c in ("impedance", "parallel", "osc"):
        p, u = forcelab.scenarios.get(f"panda-press/{c}"), forcelab.scenarios.get(f"ur5-press/{c}")
        assert p.config == u.config
        cp = p.setup().controller
        cu = u.setup().controller
        assert type(cp) is type(cu)
    # the fixed-gain laws' newtons differ because the arms' inertias do
    gp = forcelab.scenarios.get("panda-press/impedance").setup().controller.K
    gu = forcelab.scenarios.get("ur5-press/impedance").setup().controller.K
    assert not np.allclose(gp, gu)


@pytest.mark.parametrize("arm", ["panda", "ur5"])
def test_press_on_mujoco(arm):
    r = forcelab.run(f"{arm}-press/osc", {"sim.duration": 3.0}, plant="mujoco")
    m = press_metrics(r, robots.get(arm))
    assert m["force_error_pct"] < 0.05 and m["orientation_drift_deg"] < 0.5, m


def test_press_realistic_twin_holds_force():
    r = forcelab.run("panda-press/parallel-realistic", {"sim.duration": DURATION})
    assert press_metrics(r, robots.get("panda"))["force_error_pct"] < 10.0


# ------------------------------------------------------------------ task-space inertia
def test_task_space_inertia_matches_closed_form_2link(rng):
    arm = robots.get("planar-2dof")
    for _ in range(20):
        q = np.array([rng.uniform(-1.5, 1.5), rng.uniform(0.3, 2.5)])   # away from q2 = 0
        M, _, _, _, J, _ = dynamics(q, np.zeros(2))
        expected = np.linalg.inv(J @ np.linalg.inv(M) @ J.T)
        np.testing.assert_allclose(arm.task_space_inertia(q), expected, rtol=1e-9)


def test_task_space_inertia_is_spd_on_the_panda(rng):
    arm = robots.get("panda")
    for _ in range(20):
        q = rng.uniform(arm.limits.lower, arm.limits.upper)
        for J in (None, arm.pose(q)[2]):
            L = arm.task_space_inertia(q, J)
            np.testing.assert_allclose(L, L.T, atol=1e-12 * np.abs(L).max())
            assert np.linalg.eigvalsh(L).min() > 0


def test_task_space_inertia_refuses_a_singularity():
    with pytest.raises(ValueError, match="singular"):
        robots.get("planar-2dof").task_space_inertia(np.array([0.3, 0.0]))


# ------------------------------------------------------------------ SO(3) error
def test_orientation_error_is_the_axis_angle_of_rd_t_r(rng):
    for _ in range(200):
        R_d = Rotation.random(random_state=rng.integers(1 << 31)).as_matrix()
        R = Rotation.random(random_state=rng.integers(1 << 31)).as_matrix()
        np.testing.assert_allclose(orientation_error(R_d, R_d), 0.0, atol=1e-12)
        e = orientation_error(R, R_d)
        expected = R @ Rotation.from_matrix(R_d.T @ R).as_rotvec()   # independent route
        np.testing.assert_allclose(e, expected, atol=1e-8)
        assert np.linalg.norm(e) == pytest.approx(angle_between(R_d, R), abs=1e-8)


def test_orientation_error_drives_back_to_the_reference():
    """A small error about a world axis is that axis times the angle (so −K e_o turns the
    tool back)."""
    R_d = exp3([0.2, -0.4, 0.1])
    R = exp3([0.0, 0.0, 0.05]) @ R_d                     # 0.05 rad about world z
    np.testing.assert_allclose(orientation_error(R, R_d), [0.0, 0.0, 0.05], atol=1e-12)


def test_reference_orientation_must_be_a_rotation():
    with pytest.raises(ValueError, match="rotation matrix"):
        TrajectoryReference(position=[0, 0, 0], orientation=np.diag([1.0, 1.0, -1.0]))


# ------------------------------------------------------------------ gains across arms
def test_from_modal_gives_the_natural_frequency_on_each_arm():
    for arm in ("panda", "ur5"):
        robot = robots.get(arm)
        q0 = press_task(arm, PressScenarioConfig())[3]
        g = ImpedanceGains.from_modal(robot, q0, ModalGains(natural_frequency=(10.0, 10.0, 10.0)))
        Lam = PoseTask(robot).inertia(q0, robot.pose(q0)[2])[0]
        np.testing.assert_allclose(np.array(g.stiffness) / np.diag(Lam)[:3], 100.0)


def test_unstable_gains_warn_and_are_unstable(rng):
    """A damping too heavy for the UR5's light wrist is refused by the sampled-loop check,
    and the run really is unstable: without effort limits it diverges; with the UR5's (28 N m
    on the wrist) it chatters against them (measured: joint 6 saturated in 1,765 of 2,000
    ticks, the tool 27° off). The scenario's own gains raise no warning."""
    robot, table, ref, q0 = press_task("ur5", PressScenarioConfig())
    bad = ParallelForceGains(stiffness=(2000.0, 2000.0, 100.0), damping=(90.0, 90.0, 60.0),
                             force_kp=(0, 0, 0.5), force_ki=(0, 0, 30.0),
                             rotational_damping=60.0)

    def run(saturate, safety=None):
        plant = make_plant("model", robot, table, PlantConfig(saturate_effort=saturate))
        return forcelab.simulate(plant, ParallelForcePosition(robot.scaled(1.0), bad), ref,
                                 2.0, q0=q0, safety=safety)

    with pytest.warns(GainWarning, match="unstable on 'ur5'"):
        with pytest.raises(forcelab.SimulationDiverged):
            run(False, safety=False)
    with pytest.warns(GainWarning):           # the safety layer stops it first (at 35 ms)
        with pytest.raises(forcelab.SafeStop, match=r"joint 5 \(wrist_3_joint\)"):
            run(False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = run(True)
    kinds = {type(w.message).__name__: str(w.message) for w in caught}
    assert "unstable on 'ur5'" in kinds["GainWarning"]
    assert "wrist_3_joint" in kinds["LimitWarning"] and "clipped" in kinds["LimitWarning"]
    wrist = [v for v in r.meta["limit_violations"] if v["kind"] == "effort" and v["joint"] == 5]
    assert wrist and wrist[0]["ticks"] > 0.5 * len(r)
    assert np.degrees(quaternion_angles(r.quat)).max() > 10.0
    with warnings.catch_warnings():
        warnings.simplefilter("error", GainWarning)
        forcelab.run("ur5-press/parallel", {"sim.duration": 0.05})
        forcelab.run("baseline/parallel-force-wall", {"sim.duration": 0.05})


def test_sampled_spectral_radius_matches_the_scalar_closed_form():
    """One axis, ``m ë = −k e − d ė`` under ZOH at ``dt``. With ``k = 0`` the sampled loop
    is ``v⁺ = (1 − d dt/m) v`` beside the position's integrator, so the radius is
    ``max(1, |1 − d dt/m|)`` exactly; a light stiffness makes the moderate case stable."""
    m, dt, one = 2.0, 1e-3, np.eye(1)
    for d in (500.0, 3000.0, 5000.0):
        rho = sampled_spectral_radius(one * m, one * 0.0, one * d, dt)
        assert rho == pytest.approx(max(1.0, abs(1 - d * dt / m)), rel=1e-9)
    assert sampled_spectral_radius(one * m, one * 100.0, one * 20.0, dt) < 1
    assert sampled_spectral_radius(one * m, one * 100.0, one * 5000.0, dt) > 1


def test_planar_arm_keeps_its_two_row_law():
    """The planar wall task keeps its 2-row law: no pose, no posture, no new diagnostics."""
    c = CartesianImpedance(robots.get("planar-2dof"))
    assert not c.task.full_pose and not c.task.redundant and c.diag_names == ()
    o = OperationalSpaceControl(robots.get("panda"))
    assert o.task.full_pose and o.task.redundant and "orientation_error" in o.diag_names


@pytest.mark.parametrize("q5", [0.0, 1e-4])
def test_osc_stays_bounded_at_the_ur5_wrist_singularity(q5):
    """At ``q5 = 0`` the UR5's wrist axes align (the 6-row Jacobian loses rank). The damped
    ``Λ`` keeps the torque for a 1 cm position error what it is at the regular READY pose
    (measured 6.155 N m beyond gravity at both): no blow-up at, or next to, the singularity."""
    from forcelab.robots.example_robots import READY
    from forcelab.signals import Measurement, Reference

    arm = robots.get("ur5")

    def torque(q):
        x, R, _ = arm.pose(q)
        c = OperationalSpaceControl(arm)
        c.reset(1e-3)
        meas = Measurement(0.0, q, np.zeros(6), np.zeros(6), np.zeros(3), np.zeros(0))
        ref = Reference(x=x + np.array([0.01, 0.0, 0.0]), xd=np.zeros(3), f=np.zeros(3), R=R)
        return np.linalg.norm(c.step(0.0, meas, ref) - arm.gravity(q))

    regular = np.array(READY["ur5"])
    singular = regular.copy()
    singular[4] = q5
    assert np.linalg.svd(arm.pose(singular)[2], compute_uv=False).min() < 1e-3
    assert np.isfinite(torque(singular))
    assert torque(singular) == pytest.approx(torque(regular), rel=0.05)


@pytest.mark.parametrize("q", [[np.pi, 0.0], [0.0, 0.0]], ids=["roundoff", "exact-zero"])
def test_task_space_inertia_refuses_a_one_row_task_at_its_singularity(q):
    """``x`` alone on the 2-link arm at ``q = (π, 0)``: ``J = [−2.4e-16, −1.2e-16]`` by
    roundoff. A 1×1 ``J M⁻¹ Jᵀ`` has an eigenvalue ratio of 1 whatever it is, so the ratio
    test used to pass and ``Λ`` came out as 1.9e31 kg; the arm's own scale (its
    translational world Jacobian) refuses it now. Away from it, ``Λ`` is the reciprocal of
    ``J M⁻¹ Jᵀ``."""
    arm = robots.get("planar-2dof")
    x_only = robots.RobotModel(arm.model, arm.ee_frame, [[1.0, 0.0, 0.0]], name="x-only")
    with pytest.raises(ValueError, match=r"singular at q = .*kinematic singularity"):
        x_only.task_space_inertia(np.array(q))
    q = np.array([0.3, 0.9])
    J = x_only.jacobian(q)
    inv = (J @ np.linalg.solve(x_only.mass_matrix(q), J.T))[0, 0]
    assert x_only.task_space_inertia(q)[0, 0] == pytest.approx(1.0 / inv, rel=1e-12)


def test_task_space_inertia_refuses_more_task_rows_than_joints():
    """The 2-joint config-b arm has a spatial (3-row) task: ``J M⁻¹ Jᵀ`` is 3×3 of rank 2
    at every ``q``, and so is the 6-row pose's."""
    arm = robots.get("config-b")
    q = np.array([0.3, 0.5])
    for J in (None, arm.pose(q)[2]):
        with pytest.raises(ValueError, match=r"of \d task rows is singular on 'config-b', "
                                             r"which has 2 joints"):
            arm.task_space_inertia(q, J)
