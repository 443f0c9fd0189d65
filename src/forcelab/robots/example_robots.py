"""Real robot models shipped by the ``example-robot-data`` package (no download at run time)."""

from __future__ import annotations

import sys
from pathlib import Path

from forcelab.robots.model import RobotModel

_REL = Path("cmeel.prefix") / "share" / "example-robot-data" / "robots"


def robots_dir() -> Path:
    """Folder of ``example-robot-data``'s robot descriptions in this environment."""
    for entry in sys.path:
        cand = Path(entry) / _REL
        if cand.is_dir():
            return cand
    raise ValueError("example-robot-data is not installed (pip install example-robot-data)")


#: Joint configurations with the tool pointing straight down, elbow up: the usual start of a
#: table task (Franka's ``ready`` pose; the UR5's "home, tool down").
READY = {
    "panda": (0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398),
    "ur5": (0.0, -1.570796, 1.570796, -1.570796, -1.570796, 0.0),
    "fr3": (0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398),   # Franka's, as the Panda's
}


def panda() -> RobotModel:
    """The Franka Emika Panda arm (7 joints, fingers locked out), end effector ``panda_hand``.

    Loaded from ``example-robot-data``'s URDF (its joint position, velocity and effort
    limits are Franka's datasheet values); the two finger joints are removed so that the
    model is the 7-DOF arm. Task frame: world x, y, z.
    """
    import pinocchio as pin
    import numpy as np

    urdf = robots_dir() / "panda_description" / "urdf" / "panda.urdf"
    full = pin.buildModelFromUrdf(str(urdf))
    fingers = [full.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")
               if full.existJointName(n)]
    model = pin.buildReducedModel(full, fingers, pin.neutral(full)) if fingers else full
    return RobotModel(model, "panda_hand", np.eye(3), name="panda")


def ur5() -> RobotModel:
    """The Universal Robots UR5 (6 joints), end effector ``tool0`` (the flange).

    Loaded from ``example-robot-data``'s ``ur5_robot.urdf``: joint ranges ±2π (the elbow
    ±π), efforts 150 / 28 N m, speeds 3.15–3.2 rad/s. Task frame: world x, y, z.
    """
    import numpy as np
    import pinocchio as pin

    urdf = robots_dir() / "ur_description" / "urdf" / "ur5_robot.urdf"
    return RobotModel(pin.buildModelFromUrdf(str(urdf)), "tool0", np.eye(3), name="ur5")
