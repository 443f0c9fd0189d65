"""RobotModel against independent routes: closed-form 2R formulas and MuJoCo."""

import mujoco
import numpy as np
import pytest

from closed_form import dynamics
from forcelab import robots
from forcelab.robots import JointModule, LinkModule, assemble
from forcelab.robots.mjcf import mujoco_model


@pytest.fixture(scope="module")
def arm():
    return robots.get("planar-2dof", lengths=(1.0, 0.7), masses=(1.3, 0.8))


def test_matches_closed_form_2link(arm, rng):
    for _ in range(50):
        q, v = rng.uniform(-np.pi, np.pi, 2), rng.normal(0, 2, 2)
        M, C, G, x, J, Jdv = dynamics(q, v, (1.0, 0.7), (1.3, 0.8))
        np.testing.assert_allclose(arm.mass_matrix(q), M, atol=1e-9)
        np.testing.assert_allclose(arm.coriolis_matrix(q, v), C, atol=1e-9)
        np.testing.assert_allclose(arm.gravity(q), G, atol=1e-9)
        np.testing.assert_allclose(arm.bias(q, v), C @ v + G, atol=1e-9)
        np.testing.assert_allclose(arm.fk(q), x, atol=1e-9)
        np.testing.assert_allclose(arm.jacobian(q), J, atol=1e-9)
        np.testing.assert_allclose(arm.jacobian_dot_v(q, v), Jdv, atol=1e-9)


@pytest.mark.parametrize("name", robots.names())
def test_mdot_minus_2c_is_skew(name, rng):
    r = robots.get(name)
    for _ in range(10):
        q, v = rng.uniform(-1.5, 1.5, r.nq), rng.normal(0, 1, r.nq)
        h = 1e-6
        Mdot = (r.mass_matrix(q + h * v) - r.mass_matrix(q - h * v)) / (2 * h)
        N = Mdot - 2 * r.coriolis_matrix(q, v)
        assert np.abs(N + N.T).max() < 1e-6
        assert np.abs(N).max() > 1e-3 or np.abs(v).max() < 1e-3  # non-trivial check


@pytest.mark.parametrize("name", robots.names())
def test_matches_mujoco(name, rng):
    r = robots.get(name)
    m = mujoco_model(r)
    d = mujoco.MjData(m)
    for _ in range(5):
        q, v = rng.uniform(-1, 1, r.nq), rng.normal(0, 1, r.nq)
        d.qpos[:], d.qvel[:] = q, v
        mujoco.mj_forward(m, d)
        M = np.zeros((r.nq, r.nq))
        mujoco.mj_fullM(m, d, M)
        np.testing.assert_allclose(r.mass_matrix(q), M, atol=1e-7)
        np.testing.assert_allclose(r.bias(q, v), d.qfrc_bias, atol=1e-7)
        np.testing.assert_allclose(r.fk(q), r.R_TW @ d.site_xpos[m.site("ee").id], atol=1e-10)


def test_forward_and_inverse_dynamics_agree(rng):
    r = robots.panda()
    q, v, a = rng.uniform(-1, 1, 7), rng.normal(0, 1, 7), rng.normal(0, 1, 7)
    tau = r.inverse_dynamics(q, v, a)
    np.testing.assert_allclose(r.forward_dynamics(q, v, tau), a, atol=1e-8)
    np.testing.assert_allclose(r.mass_matrix(q) @ a + r.bias(q, v), tau, atol=1e-8)
    np.testing.assert_allclose(r.forward_dynamics(q, v, tau - 1.0, np.ones(7)), a, atol=1e-8)


def test_panda_from_example_robot_data():
    r = robots.panda()
    assert (r.nq, r.task_dim) == (7, 3)
    q = np.array([0, -0.785, 0, -2.356, 0, 1.571, 0.785])
    M = r.mass_matrix(q)
    assert np.all(np.linalg.eigvalsh(M) > 0)
    assert 0.3 < r.fk(q)[0] < 0.4 and 0.4 < r.fk(q)[2] < 0.6  # ready pose, hand ~0.31 m ahead
    loaded = robots.RobotModel.from_urdf(
        robots.example_robots.robots_dir() / "panda_description/urdf/panda.urdf", "panda_hand")
    assert loaded.nq == 9  # with the two fingers


def test_payload_adds_mass_at_end_effector():
    r = robots.get("planar-2dof")
    heavy = r.with_payload(0.5)
    q = np.array([0.0, 0.0])
    # a point mass at distance 2 m from joint 1 and 1 m from joint 2
    np.testing.assert_allclose(heavy.mass_matrix(q) - r.mass_matrix(q),
                               0.5 * np.array([[4.0, 2.0], [2.0, 1.0]]), atol=1e-12)
    assert r.mass_matrix(q)[0, 0] == pytest.approx(robots.get("planar-2dof").mass_matrix(q)[0, 0])


def test_inverse_kinematics_round_trip(rng):
    r = robots.get("reconfigurable-3dof")
    for _ in range(10):
        q = rng.uniform(-0.8, 0.8, 3)
        x = r.fk(q)
        np.testing.assert_allclose(r.fk(r.inverse_kinematics(x)), x, atol=1e-8)
    with pytest.raises(ValueError, match="outside the workspace"):
        r.inverse_kinematics([5.0, 0.0, 0.0])


def test_assembly_and_names():
    assert set(robots.names()) == {"planar-2dof", "reconfigurable-3dof", "config-a", "config-b",
                                   "vertical-2link-point-mass", "exoskeleton-2dof", "panda", "ur5",
                                   "fr3"}
    assert robots.get("panda").nq == 7 and robots.get("ur5").nq == 6
    r = robots.get("vertical-2link-point-mass")
    q = np.zeros(2)
    # point masses 4 kg at 1 m and 2 kg at 2 m: M11 = 4 + 2*4, G1 = (4*1 + 2*2) g
    assert r.mass_matrix(q)[0, 0] == pytest.approx(12.0)
    assert r.gravity(q)[0] == pytest.approx(8 * 9.81)
    arm = assemble([JointModule("x", prismatic=True, lower=-1, upper=1), LinkModule(0.0, 2.0)],
                   gravity=(0, 0, 0), task_rows=[[1.0, 0, 0]])
    assert arm.mass_matrix(np.zeros(1))[0, 0] == pytest.approx(2.0)


@pytest.mark.parametrize("call, match", [
    (lambda: robots.get("nope"), "unknown robot 'nope' \\(9 are known\\)"),
    (lambda: robots.get("planar-2dof", colour="red"), "unknown parameter 'colour'"),
    (lambda: robots.get("planar-2dof", masses=(-1.0, 1.0)), "link mass must be >= 0"),
    (lambda: assemble([LinkModule()]), "alternate"),
    (lambda: assemble([JointModule("w"), LinkModule()]), "joint axis must be one of"),
    (lambda: assemble([JointModule(lower=1, upper=0), LinkModule()]), "lower limit"),
    (lambda: robots.RobotModel.from_urdf("/nonexistent.urdf", "ee"), "URDF file not found"),
    (lambda: robots.get("planar-2dof").check_state(np.zeros(3)), r"q must have shape \(2,\)"),
    (lambda: robots.get("planar-2dof").with_payload(-1.0), "payload mass must be >= 0"),
])
def test_bad_input_is_rejected_clearly(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def _urdf(tmp_path, mass2):
    """A 2-joint planar URDF whose second link has mass ``mass2`` [kg] (0: massless) and no
    rotational inertia; the first link is a 1 kg rod."""
    text = f"""<?xml version="1.0"?>
<robot name="tiny">
  <link name="base"/>
  <link name="link1">
    <inertial><origin xyz="0.5 0 0"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="link2">
    <inertial><origin xyz="0.5 0 0"/><mass value="{mass2}"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="2" effort="10"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="2" effort="10"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="link2"/><child link="tip"/>
    <origin xyz="1 0 0"/></joint>
</robot>
"""
    path = tmp_path / "tiny.urdf"
    path.write_text(text)
    return path


def test_a_urdf_with_a_massless_end_link_is_refused_naming_the_link(tmp_path):
    """Joint ``j2`` moves only the massless ``link2``: ``M(q)`` has a zero row at every ``q``
    (it used to load, give NaN forward dynamics and a ``LinAlgError`` from any ``M⁻¹``)."""
    with pytest.raises(ValueError) as err:
        robots.RobotModel.from_urdf(_urdf(tmp_path, 0.0), "tip")
    msg = str(err.value)
    assert "\n" not in msg and "'link2'" in msg and "'j2'" in msg and "no mass" in msg
    arm = robots.RobotModel.from_urdf(_urdf(tmp_path, 0.5), "tip")   # 0.5 kg: a regular arm
    assert np.linalg.eigvalsh(arm.mass_matrix(np.array([0.3, 0.5]))).min() > 0


def test_a_massless_link_with_mass_beyond_it_is_a_regular_arm():
    """A massless middle link is physical (the joint still moves the mass past it): only a
    joint with nothing of mass beyond it is refused, also when assembled from modules."""
    arm = assemble([JointModule("z"), LinkModule(1.0, 0.0, inertia=np.zeros((3, 3))),
                    JointModule("z"), LinkModule(1.0, 1.0)], gravity=(0, 0, 0))
    assert np.linalg.eigvalsh(arm.mass_matrix(np.array([0.2, 0.7]))).min() > 0
    with pytest.raises(ValueError, match="joint 'joint2'.* has no mass or inertia"):
        assemble([JointModule("z"), LinkModule(1.0, 1.0),
                  JointModule("z"), LinkModule(1.0, 0.0, inertia=np.zeros((3, 3)))],
                 gravity=(0, 0, 0))


@pytest.mark.parametrize("name", ["planar-2dof", "panda"])
def test_a_deep_copy_computes_as_the_original(name):
    """``copy.deepcopy`` of a model (or of a controller holding one) reads its own Pinocchio
    data: the same kinematics, pose and dynamics as the original, and independent of it (a
    plain deep copy once kept the placement of the original's data: zeros)."""
    import copy
    r = robots.panda() if name == "panda" else robots.get(name)
    c = copy.deepcopy(r)
    q = r.neutral() + 0.3
    for a, b in zip(r.kinematics(q), c.kinematics(q)):
        np.testing.assert_array_equal(a, b)
    if r.spatial:
        for a, b in zip(r.pose(q), c.pose(q)):
            np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(r.mass_matrix(q), c.mass_matrix(q))
    before = r._ee_placement.translation.copy()
    c.kinematics(q + 0.5)                  # the copy's data moves, the original's does not
    np.testing.assert_array_equal(r._ee_placement.translation, before)
    assert not np.array_equal(c._ee_placement.translation, before)
    assert c.data is not r.data and c._ee_placement is not r._ee_placement
