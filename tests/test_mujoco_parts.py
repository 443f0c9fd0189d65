"""The parts :class:`MujocoPlant` is given (``plants/mujoco_scene.py``, ``mujoco_contact.py``,
``mujoco_drive.py``, ``mujoco_applied.py``), each against an independent route: the
drive's own law, the Pinocchio Jacobian, the closed-form calibration, and bad inputs."""

import mujoco
import numpy as np
import pytest

from forcelab import robots
from forcelab.environments import SpringWall
from forcelab.environments.base import FreeSpace
from forcelab.plants.mujoco_contact import (WALL_IMPEDANCE, NativeContact, contact_solref,
                                            tool_radius)
from forcelab.plants.mujoco_plant import MujocoPlant
from forcelab.plants.mujoco_scene import environment_kind, scene_mjcf
from forcelab.scenarios import catalog
from forcelab.transmissions import HarmonicDrive


def test_the_scene_is_the_compiled_model_of_the_plant():
    """The plant's model is :func:`scene_mjcf` compiled: same bodies, joints, geoms and
    actuators (the calibrated wall adds its plane and tool sphere to the arm of to_mjcf)."""
    r = robots.get("planar-2dof")
    wall = SpringWall((1.0, 0.0), 1.2, 5000.0)
    plant = MujocoPlant(r, wall)
    m = mujoco.MjModel.from_xml_string(scene_mjcf(
        r, wall, "wall", radius=tool_radius(None, r.name), mu=0.0, rigid_dt=1e-3,
        effort_bound=plant.monitor.effort_bound))
    assert (m.nbody, m.njnt, m.ngeom, m.nu) == (plant.model.nbody, plant.model.njnt,
                                                plant.model.ngeom, plant.model.nu)
    assert m.geom("wall").id >= 0 and m.geom("ee_ball").id >= 0
    free = mujoco.MjModel.from_xml_string(scene_mjcf(
        r, FreeSpace(), "free", radius=0.005, mu=0.0, rigid_dt=1e-3,
        effort_bound=np.full(r.nq, np.inf)))
    assert free.ngeom < m.ngeom and not free.actuator_ctrllimited.any()


def test_the_calibration_is_contact_solref_on_the_tool_bodys_inverse_weight():
    r = robots.get("planar-2dof")
    plant = MujocoPlant(r, SpringWall((1.0, 0.0), 1.2, 5000.0, damping=20.0))
    m = plant.model
    ball = m.geom("ee_ball").id
    expected = contact_solref(5000.0, 20.0, float(m.body_invweight0[m.geom_bodyid[ball], 0]))
    for g in (ball, m.geom("wall").id):
        np.testing.assert_array_equal(m.geom_solref[g], expected)
        np.testing.assert_array_equal(m.geom_solimp[g, :2], (WALL_IMPEDANCE, WALL_IMPEDANCE))
    assert expected[0] < 0 and expected[1] < 0          # MuJoCo's direct format


def test_tool_radius_and_bad_inputs():
    assert tool_radius(None, "panda") == 0.005              # the calibrated wall: a point tool
    assert tool_radius(NativeContact(), "panda") == 0.015
    assert tool_radius(NativeContact(radius=0.02), "panda") == 0.02
    with pytest.raises(ValueError, match="native tool radius"):
        NativeContact(radius=-1.0)

    class Odd:
        kind, name = "odd", "odd"
    with pytest.raises(ValueError, match="cannot model the environment Odd"):
        environment_kind(Odd())


def test_rotor_coupling_applies_the_drives_law_as_a_torque_pair():
    """Each rotor gets ``−τ/δ`` of the torque ``τ`` its link gets, ``τ`` the drive's own
    :meth:`HarmonicDrive.link_torque` on MuJoCo's state; the command is ``u/δ``."""
    r = robots.get("planar-2dof")
    drive = HarmonicDrive()
    plant = MujocoPlant(r, transmission=drive)
    q0 = r.neutral()
    plant.reset(q0)
    plant.step(r.gravity(q0) + 0.5, 1e-3)         # off the static preload: τ ≠ gravity
    d, rot, n = plant.data, plant.rotors, r.nq
    u = np.array([0.3, -0.2])
    d.qfrc_applied[:] = 0.0
    rot.apply(d, u)
    tau = drive.link_torque(d.qpos[:n], d.qvel[:n], rot.state(d), u)
    np.testing.assert_array_equal(d.qfrc_applied[:n], tau)
    np.testing.assert_allclose(d.qfrc_applied[rot.rotor_v], -tau / drive.ratio, rtol=1e-15)
    np.testing.assert_array_equal(d.ctrl, u / drive.ratio)
    assert np.abs(tau).max() > 1e-3
    # the compiled pair's link torque is the one the observation reads; a command of the
    # wrong size is refused by name (the kernel does not check bounds)
    np.testing.assert_array_equal(rot.link_torque(d, u), tau)
    with pytest.raises(ValueError, match=r"command u must have shape \(2,\)"):
        rot.apply(d, np.zeros(3))


def test_applied_force_is_minus_jacobian_transpose_of_the_environments_force():
    """The human arm's force on MuJoCo is ``−Jᵀ f`` with ``J`` Pinocchio's task Jacobian
    (an independent route to MuJoCo's site Jacobian). Measured: f = (−13.9, 170.6) N,
    −Jᵀ f = (−74.05, −23.93) N m, equal to the last bit (0.0); the bound is a rounding margin."""
    plant = catalog.get("huang/subject-1").setup(None, "mujoco").plant
    r = plant.robot
    q = r.neutral() + 0.1
    plant.reset(q)
    plant.data.qvel[: r.nq] = 0.05
    f = plant.applied.force(plant.t)
    plant.data.qfrc_applied[:] = 0.0
    plant.applied.apply(plant.model, plant.data, plant.t)
    expected = -r.jacobian(q).T @ f
    assert np.abs(f).max() > 10.0 and np.abs(expected).max() > 10.0   # a real force
    np.testing.assert_allclose(plant.data.qfrc_applied[: r.nq], expected, rtol=1e-9, atol=1e-9)


# ---------------------------------------------------------------- the parts passed in
class ConstantPush:
    """A user's applied part: a constant task-frame force ``f`` [N] on the end effector
    (the interface of :data:`forcelab.plants.parts.APPLIED`)."""

    def __init__(self, f):
        self.f = np.asarray(f, float)

    def bind(self, plant):
        self.plant = plant

    def apply(self, model, data, t):
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        _, _, Jw = self.plant.ee_state()
        data.qfrc_applied[: self.plant.nq] += Jw.T @ (self.plant.robot.R_TW.T @ self.f)


def test_a_users_applied_part_moves_the_arm_as_predicted():
    """A constant push ``F`` on a gravity-compensated arm at rest accelerates it by
    ``M(q)⁻¹ J(q)ᵀ F`` (the Pinocchio model's, an independent route): the joint velocity
    after 5 ms matches ``a t`` (measured: within 0.1 %, the change of ``M`` and ``J`` over
    the 5 ms; bound 0.2 %), and without the part the arm stays put (3e-17 rad/s)."""
    r = robots.get("planar-2dof")
    q0, F, t = np.array([0.3, 0.8]), np.array([3.0, -2.0]), 5e-3
    a = np.linalg.solve(r.mass_matrix(q0), r.jacobian(q0).T @ F)
    moved = []
    for part in (ConstantPush(F), None):
        plant = MujocoPlant(r, applied=part)
        plant.reset(q0)
        for _ in range(5):
            plant.step(r.gravity(q0), 1e-3)
        moved.append(plant.v.copy())
    np.testing.assert_allclose(moved[0], a * t, rtol=2e-3)
    assert np.abs(moved[0]).min() > 1e-3 and np.abs(moved[1]).max() < 1e-3 * np.abs(a * t).min()


def test_the_default_parts_given_by_hand_are_todays_run_bitwise():
    """``mujoco_parts`` is what the plant builds for every part not given: passing them
    explicitly (the calibrated wall; the drive's rotors; the native contact as
    ``contact=``) gives the same run, bitwise."""
    from forcelab.plants.mujoco_plant import mujoco_parts
    r = robots.get("planar-2dof")
    wall = SpringWall((1.0, 0.0), 1.2, 5000.0)
    q0 = r.inverse_kinematics([1.199, 0.6], q0=[0.4, 1.2])     # 1 mm from the wall
    u = r.gravity(q0) + r.jacobian(q0).T @ [20.0, 0.0]            # pressing it
    touched = []
    for kw in ({"environment": wall}, {"transmission": HarmonicDrive()},
               {"environment": wall, "native": NativeContact()}):
        runs = []
        for given in (False, True):
            parts = mujoco_parts(r, **kw) if given else {}
            # given: the rotors carry the drive, the contact part is the native contact
            rest = {k: v for k, v in kw.items() if k == "environment"} if given else kw
            plant = MujocoPlant(r, **rest, **parts)
            plant.reset(q0)
            for _ in range(50):
                plant.step(u, 1e-3)
            runs.append(np.concatenate([plant.y, plant.observe(u).f_contact]))
        np.testing.assert_array_equal(runs[0], runs[1])
        touched.append(runs[1][-2])
    # both walls are pressed (measured 2.26 N calibrated, 19.8 N native: the laws differ)
    assert touched[0] > 1.0 and touched[2] > 2 * touched[0] and touched[1] == 0.0


def test_a_part_without_the_interface_is_refused_at_construction():
    r = robots.get("planar-2dof")

    class NoApply:
        def bind(self, plant):
            pass
    with pytest.raises(TypeError, match=r"applied=NoApply: .* lacks apply"):
        MujocoPlant(r, applied=NoApply())
    with pytest.raises(TypeError, match=r"contact=object: .* lacks tool_radius"):
        MujocoPlant(r, SpringWall((1.0, 0.0), 1.2, 5000.0), contact=object())
    with pytest.raises(TypeError, match=r"rotors=str: .* lacks bodies_xml"):
        MujocoPlant(r, rotors="drive")
    with pytest.raises(ValueError, match="native= or contact="):
        MujocoPlant(r, native=NativeContact(), contact=NativeContact())
    from forcelab.plants.mujoco_drive import RotorCoupling
    with pytest.raises(ValueError, match="rotors= couples its own drive"):
        MujocoPlant(r, transmission=HarmonicDrive(), rotors=RotorCoupling(HarmonicDrive(), 2))
    human = catalog.get("huang/subject-1").setup(None, "mujoco").plant    # needs force(t)
    with pytest.raises(TypeError, match=r"applied=ConstantPush: .* lacks force"):
        MujocoPlant(human.robot, human.environment, applied=ConstantPush(np.zeros(2)))
