"""The Franka Research 3 (FR3) arm with its Franka Hand, as libfranka describes it by default.

The kinematics and link inertias are ``data/fr3/fr3.urdf`` (Franka Robotics'
``franka_description``, Apache-2.0, shipped with its ``NOTICE`` and ``LICENSE``; the same
file franky-sim serves as the robot's model). On top of it, what a real FR3 with a Franka
Hand reports by default (libfranka's ``RobotState``: ``m_ee``, ``F_x_Cee``, ``I_ee``,
``F_T_EE``):

- the hand as a rigid load on the flange (``link8``): 0.73 kg at (−0.01, 0, 0.03) m, inertia
  diag(0.001, 0.0025, 0.0017) kg m², added to link 7;
- the end-effector frame ``fr3_hand_tcp``: 0.1034 m along the flange's z, turned −45° about
  it, the frame of ``O_T_EE`` (so that forcelab's forward kinematics can be checked against
  the robot's, :mod:`forcelab.hardware.agreement`);
- the datasheet's joint position limits (Franka's "Limits for Franka Research 3":
  ``q_min``/``q_max``), which are inside the URDF's; speeds 2.62 / 5.26 / 4.18 rad/s and
  efforts 87 / 12 N m are the URDF's, the datasheet's too.

- the joints' reflected rotor inertia (``armature``): 0.195 kg m² on joints 1–4, 0.074 on
  5–7, the values MuJoCo Menagerie identified for its FR3 (``fr3.xml``, the model franky-sim
  simulates). Without it the wrist is a 2 g m² body about the tool axis and the pose gains
  that a task-space inertia gives the other axes make a 1 kHz loop unstable there (measured:
  sampled-loop spectral radius 2.79 for ``fr3-press/parallel``); on the real arm the rotors
  are there.

The torque-rate limit (1000 N m/s per joint) is not a Pinocchio field: :data:`TORQUE_RATE`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from forcelab.robots.model import RobotModel

DATA = Path(__file__).parent / "data" / "fr3"
#: Datasheet joint position limits [rad] (Franka's "Limits for Franka Research 3").
Q_MIN = (-2.7437, -1.7837, -2.9007, -3.0421, -2.8065, 0.5445, -3.0159)
Q_MAX = (2.7437, 1.7837, 2.9007, -0.1518, 2.8065, 4.5169, 3.0159)
#: Datasheet torque-rate limit [N m/s] per joint.
TORQUE_RATE = 1000.0
#: Datasheet Cartesian speed limits: translation [m/s], rotation [rad/s].
CARTESIAN_SPEED = (3.0, 2.5)
#: The Franka Hand as libfranka's default end effector: mass [kg], centre of mass in the
#: flange frame [m], inertia about it [kg m²], TCP offset along the flange's z [m], TCP yaw.
HAND_MASS = 0.73
HAND_COM = (-0.01, 0.0, 0.03)
HAND_INERTIA = (0.001, 0.0025, 0.0017)
#: Reflected rotor inertia per joint [kg m²] (MuJoCo Menagerie's FR3).
ARMATURE = (0.195, 0.195, 0.195, 0.195, 0.074, 0.074, 0.074)
TCP_OFFSET = 0.1034
TCP_YAW = -np.pi / 4
EE_FRAME = "fr3_hand_tcp"


def fr3() -> RobotModel:
    """The FR3 (7 joints) with its hand as a load, end effector ``fr3_hand_tcp`` (``O_T_EE``'s
    frame). Task frame: world x, y, z."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(DATA / "fr3.urdf"))
    flange = model.frames[model.getFrameId("link8")]
    hand = pin.Inertia(HAND_MASS, np.array(HAND_COM), np.diag(HAND_INERTIA))
    model.inertias[flange.parentJoint] += flange.placement.act(hand)
    tcp = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, TCP_YAW), np.array([0.0, 0.0, TCP_OFFSET]))
    model.addFrame(pin.Frame(EE_FRAME, flange.parentJoint, model.getFrameId("link8"),
                             flange.placement * tcp, pin.FrameType.OP_FRAME))
    model.lowerPositionLimit = np.array(Q_MIN)
    model.upperPositionLimit = np.array(Q_MAX)
    model.armature = np.array(ARMATURE)
    model.name = "fr3"
    return RobotModel(model, EE_FRAME, np.eye(3), name="fr3")
