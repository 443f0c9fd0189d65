"""The MuJoCo plant against the model plant and closed forms: the same description, an
independent engine (its own integrator, contact model and constraint solver)."""

import math

import numpy as np
import pytest

import forcelab
from forcelab import robots
from forcelab.environments import SpringWall, config_a_plane, config_b_cylinder
from forcelab.plants import JointFriction, ModelPlant
from forcelab.plants.mujoco_plant import MujocoPlant
from forcelab.transmissions import HarmonicDrive


def replay(plant, q0, commands, dt=1e-3, substeps=1):
    """Open loop: the same command sequence on a plant; ``(q, f_contact, aux)`` per tick."""
    plant.reset(q0)
    out = []
    for u in commands:
        tr = plant.observe(u)
        out.append((tr.q, tr.f_contact, tr.aux))
        plant.step(u, dt, substeps)
    return [np.array(c) for c in zip(*out)]


def wobble(robot, q0, n=1000, amplitude=0.3, dt=1e-3):
    """Gravity at ``q0`` plus a sinusoid per joint, for ``n`` ticks."""
    g = robot.gravity(q0)
    return [g + amplitude * np.sin(3 * k * dt + np.arange(robot.nq)) for k in range(n)]


# Measured over 1 s (RK4 on both, 1 ms): 3.6e-13, 1.7e-9, 2.4e-10 rad; bounds 100x that.
@pytest.mark.parametrize("name, tol", [("planar-2dof", 1e-10), ("reconfigurable-3dof", 2e-7),
                                       ("vertical-2link-point-mass", 3e-8)])
def test_free_motion_matches_the_model_plant(name, tol):
    r = robots.get(name)
    q0, u = r.neutral(), wobble(r, r.neutral())
    a, b = replay(ModelPlant(r), q0, u)[0], replay(MujocoPlant(r), q0, u)[0]
    assert np.abs(a - a[0]).max() > 0.2                 # it really moves
    assert np.abs(a - b).max() < tol


def test_viscous_friction_is_mujocos_joint_damping():
    r = robots.get("planar-2dof")
    q0, u = r.neutral(), wobble(r, r.neutral())
    fr = JointFriction(viscous=0.5)
    a = replay(ModelPlant(r, friction=fr), q0, u)[0]
    b = replay(MujocoPlant(r, friction=fr), q0, u)[0]
    assert np.abs(a - b).max() < 1e-10                  # measured 1.1e-13


@pytest.mark.parametrize("stiffness", [1000.0, 10000.0])
def test_static_press_force_is_stiffness_times_penetration(stiffness):
    """A Cartesian PD presses 5 N into a wall: MuJoCo's contact force, read from the solver,
    equals K_e × penetration (measured to 1e-9 relative; the issue asks 5 %)."""
    r = robots.get("planar-2dof")
    plant = MujocoPlant(r, SpringWall((1.0, 0.0), 1.2, stiffness))
    plant.reset(r.inverse_kinematics(np.array([1.19, 0.2]), np.array([-0.5, 1.5])))
    u = np.zeros(2)
    for _ in range(3000):
        tr = plant.observe(u)
        x, J = r.kinematics(tr.q)
        F = np.array([5.0, 2000.0 * (0.2 - x[1])]) - 40.0 * (J @ tr.v)
        u = J.T @ F + r.gravity(tr.q)
        plant.step(u, 1e-3)
    tr = plant.observe(u)
    depth = tr.x[0] - 1.2
    assert depth > 0
    assert tr.f_contact[0] == pytest.approx(stiffness * depth, rel=1e-6)
    assert tr.f_contact[0] == pytest.approx(5.0, rel=1e-6)
    assert abs(tr.f_contact[1]) < 1e-9                  # frictionless: no tangential force


def test_harmonic_drive_matches_the_model_plant():
    """Same law (Eqs. 7–14), MuJoCo's semi-implicit Euler at 0.1 ms against RK4 at 0.5 ms:
    measured 3.4e-5 rad on the link angle and 1.0e-6 rad (0.1 %) on the torsion over 1 s."""
    r = robots.get("config-a")
    q0 = np.array([1.0, 0.5])
    u = wobble(r, q0, amplitude=2.0)
    a = replay(ModelPlant(r, transmission=HarmonicDrive()), q0, u, substeps=2)
    b = replay(MujocoPlant(r, transmission=HarmonicDrive()), q0, u, substeps=2)
    torsion_a, torsion_b = a[2] / 100.0 - a[0], b[2] / 100.0 - b[0]
    assert np.abs(a[0] - b[0]).max() < 1e-4
    assert np.abs(torsion_a - torsion_b).max() < 3e-6
    assert np.abs(torsion_a).max() > 5e-4               # the spring really twists


def test_joint_lock_carries_the_cylinders_force():
    """Configuration b's cylinder is a MuJoCo joint equality (q2 held): λ from MuJoCo's
    generalized constraint force, against the model plant's KKT multiplier (measured
    9.7e-3 N on a 1.15 N peak; q within 1.2e-7 rad)."""
    r = robots.get("config-b")
    q0 = np.array([1.0, math.pi / 3])
    u = wobble(r, q0, amplitude=1.0)
    a = replay(ModelPlant(r, config_b_cylinder()), q0, u)
    b = replay(MujocoPlant(r, config_b_cylinder()), q0, u)
    assert np.abs(a[0] - b[0]).max() < 3e-7
    assert np.abs(a[1] - b[1]).max() < 0.02


def test_plane_equality_carries_the_planes_force():
    """Configuration a's plane is a bilateral MuJoCo equality (the end effector connected to
    a carriage sliding in the plane, timeconst 2 ms): pushing 10 N into it, open loop, MuJoCo's
    λ after 0.1 s is within 0.2 % of the model plant's 10 N (measured 10.008 N; the soft
    equality yields 0.4 mm, after which the open-loop arm drifts along the plane)."""
    r = robots.get("config-a")
    q1 = 1.0
    q0 = np.array([q1, math.acos(1 - math.cos(q1)) - q1])
    u = [r.gravity(q0) + r.jacobian(q0).T @ np.array([10.0, 0.0])] * 101
    a = replay(ModelPlant(r, config_a_plane()), q0, u)
    b = replay(MujocoPlant(r, config_a_plane()), q0, u)
    assert a[1][-1, 0] == pytest.approx(10.0, rel=1e-6)
    assert b[1][-1, 0] == pytest.approx(10.0, rel=2e-3)
    assert abs(b[2].size) == 0                          # rigid joints: no motor encoders


def test_joint_limits_are_felt():
    r = robots.get("exoskeleton-2dof")           # limits ±2.6 rad
    plant = MujocoPlant(r)
    plant.reset(np.array([-1.2, 2.0]))
    for _ in range(2000):
        plant.step(np.array([0.0, 5.0]) + r.gravity(plant.q), 1e-3)
    assert 2.5 < plant.q[1] < 2.6 + 0.02


def test_a_constraint_without_geometry_is_refused():
    from forcelab.environments import HolonomicConstraint

    c = HolonomicConstraint(lambda q: np.array([q[0] - 0.3]))
    with pytest.raises(ValueError, match="needs the geometry"):
        MujocoPlant(robots.get("planar-2dof"), c)


#: One scenario per family (exact model), run for ``AGREE_T`` on both plants under the same
#: controller: ``(max |q_model − q_mujoco| over the run [rad], max |f_model − f_mujoco| after
#: ``SETTLE`` [N], min |f| over the last 0.1 s on the model plant [N])``, measured (the same
#: to 3 digits on SkylakeX, Haswell and Sandybridge). The test allows twice each difference
#: and asks MuJoCo's contact force to stay above half the model's.
AGREE_T, SETTLE = 0.5, 0.1
AGREEMENT = {
    # planar wall; the tracking damping's D ẋ_d(0) = 45 N start kick (issue 23) moved it
    # from (1.85e-05, 0.0531, 1.402)
    "baseline/parallel-force-wall": (4.32e-05, 0.145, 1.400),
    "baseline/impedance-wall": (4.57e-06, 0.0260, 1.428),
    "du-zhu/method1-2dof-improved": (3.36e-05, 0.156, 1.446),      # Paper A, 2-DOF
    "du-zhu/observer-3dof": (6.77e-05, 0.280, 1.144),              # 3-DOF surface
    "panda-press/osc": (2.34e-05, 0.152, 9.981),                   # spatial presses
    "ur5-press/parallel": (2.79e-05, 0.153, 9.986),
    "zhou/config-b-improved": (5.21e-06, 2.63e-4, 4.536),          # Paper B, joint lock
    "zhou/config-a-improved": (2.32e-04, 0.0100, 12.57),           # Paper B, plane
    "robust-hybrid/sat": (1.65e-05, 0.0187, 1.170),                # Paper C
    "huang/subject-1": (2.04e-04, 0.0340, 12.73),                  # Paper D, human arm
}


@pytest.mark.parametrize("name", sorted(AGREEMENT))
def test_mujoco_agrees_with_the_model_plant_in_closed_loop(name):
    """The same scenario, controller and reference on both plants: the true joint trajectory
    and contact force agree within twice the measured difference, and the arm is in contact
    (a non-zero force) at the end on both."""
    dq, df, f_min = AGREEMENT[name]
    a = forcelab.run(name, {"sim.duration": AGREE_T}, plant="model")
    b = forcelab.run(name, {"sim.duration": AGREE_T}, plant="mujoco")
    assert a.meta["plant"] == "model" and b.meta["plant"] == "mujoco"
    np.testing.assert_array_equal(a.t, b.t)
    assert a.t[-1] > AGREE_T - 0.05                     # Paper D's loop runs at 25 Hz
    settled, late = a.t >= SETTLE, a.t >= AGREE_T - 0.1
    assert np.abs(a.q - b.q).max() < 2 * dq
    assert np.abs(a.f_contact[settled] - b.f_contact[settled]).max() < 2 * df
    for r in (a, b):
        assert np.linalg.norm(r.f_contact[late], axis=1).min() > 0.5 * f_min, r.meta["plant"]


@pytest.mark.parametrize("name", [n for n in forcelab.scenarios.names()
                                  if not n.endswith("-realistic") and n not in AGREEMENT])
def test_every_other_scenario_builds_on_mujoco(name):
    """The rest build their MuJoCo plant (≈0.1 s each); their runs are their families'."""
    from forcelab.plants.mujoco_plant import MujocoPlant

    assert isinstance(forcelab.scenarios.build(name, plant="mujoco").plant, MujocoPlant)
