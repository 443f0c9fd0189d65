"""The Franka Research 3 (``robots.get("fr3")``) and its table press ``fr3-press/*``.

Bounds are about twice what is measured (values in the comments, 4 s runs at seed 0).
"""

import numpy as np
import pytest

import forcelab
from forcelab import robots
from forcelab.robots import franka as fr3_module
from forcelab.robots.example_robots import READY
from forcelab.tasks.press import press_metrics


@pytest.fixture(scope="module")
def arm():
    return robots.get("fr3")


def test_datasheet_limits_and_shipped_licence(arm):
    lim = arm.limits
    np.testing.assert_array_equal(lim.lower, fr3_module.Q_MIN)
    np.testing.assert_array_equal(lim.upper, fr3_module.Q_MAX)
    np.testing.assert_array_equal(lim.velocity, [2.62] * 4 + [5.26, 4.18, 5.26])
    np.testing.assert_array_equal(lim.effort, [87.0] * 4 + [12.0] * 3)
    assert arm.nq == 7 and arm.ee_frame == "fr3_hand_tcp"
    for name in ("fr3.urdf", "NOTICE", "LICENSE"):
        assert (fr3_module.DATA / name).is_file()
    assert "Apache License" in (fr3_module.DATA / "LICENSE").read_text()


def test_tcp_is_libfrankas_default_end_effector(arm):
    """At READY the tool points straight down, 0.1034 m below the flange, turned −45° about
    the flange's z (libfranka's ``F_T_EE`` with a Franka Hand)."""
    q = np.array(READY["fr3"])
    x, R, _ = arm.pose(q)
    np.testing.assert_allclose(R[:, 2], [0, 0, -1], atol=1e-5)
    model, data = arm.model, arm.data
    import pinocchio as pin
    pin.framesForwardKinematics(model, data, q)
    flange = data.oMf[model.getFrameId("link8")]
    rel = flange.inverse() * data.oMf[arm.ee_id]
    np.testing.assert_allclose(rel.translation, [0, 0, 0.1034], atol=1e-12)
    np.testing.assert_allclose(np.degrees(np.arctan2(rel.rotation[1, 0], rel.rotation[0, 0])),
                               -45.0, atol=1e-9)
    # measured: the TCP 0.307 m in front of the base, 0.487 m up
    np.testing.assert_allclose(x, [0.3069, 0.0, 0.4869], atol=1e-3)


def test_hand_and_rotors_are_in_the_dynamics(arm):
    """The hand (0.73 kg) is carried by link 7 and the reflected rotor inertia is on the
    diagonal of ``M``: MuJoCo's export of the arm has the same ``M`` (armature included)."""
    import mujoco

    from forcelab.robots.mjcf import mujoco_model, to_mjcf
    total = sum(i.mass for i in arm.model.inertias)
    np.testing.assert_allclose(total, 17.8914 + 0.73, atol=1e-3)
    q = np.array(READY["fr3"]) + 0.1
    m = mujoco_model(arm)
    d = mujoco.MjData(m)
    d.qpos[:] = q
    mujoco.mj_forward(m, d)
    M = np.zeros((7, 7))
    mujoco.mj_fullM(m, d, M)
    np.testing.assert_allclose(M, arm.mass_matrix(q), rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(np.diag(arm.mass_matrix(q))[6], 0.074 + 0.0017, atol=2e-3)
    assert "armature" in to_mjcf(arm)
    assert "armature" not in to_mjcf(robots.get("panda"))   # no rotor inertia: nothing written


@pytest.mark.parametrize("controller", ["impedance", "parallel", "osc"])
@pytest.mark.parametrize("plant", ["model", "mujoco"])
def test_fr3_press_holds_force_pose_and_limits(arm, controller, plant):
    r = forcelab.run(f"fr3-press/{controller}", {"sim.duration": 4.0}, plant=plant)
    m = press_metrics(r, arm)
    # measured, worst force error over the last 1 s: impedance 7.6 % (no force sensor),
    # parallel 0.23 %, osc 0.003 %; drift 0.69 / 0.68 / 0.15°; margin 0.60 rad (q4)
    assert m["force_error_pct"] < {"impedance": 10.0, "parallel": 0.5, "osc": 0.01}[controller], m
    assert m["orientation_drift_deg"] < {"osc": 0.3}.get(controller, 1.4), m
    assert m["joint_margin"] > 0.3, m
    assert m["null_space_speed"] < 1e-3, m
