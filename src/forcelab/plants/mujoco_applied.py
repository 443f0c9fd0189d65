"""A compliant environment MuJoCo has no model of, applied as a force at the end effector.

Any :class:`~forcelab.environments.base.CompliantEnvironment` other than a wall (a human
arm's impedance, for one) is evaluated from MuJoCo's end-effector state and applied to the
arm's joints as ``−Jᵀ f`` at every physics step (``f``: the robot's force on the
environment, task frame), the same law on both MuJoCo plants (``plant="mujoco"`` and
``"mujoco-native"``). :class:`AppliedForce` is that part of
:class:`~forcelab.plants.mujoco_plant.MujocoPlant`.
"""

from __future__ import annotations

import mujoco
import numpy as np


class AppliedForce:
    """``environment``'s force applied at the end effector (see the module): the applied
    part (:data:`forcelab.plants.parts.APPLIED`) of a plant whose environment MuJoCo has no
    model of. :meth:`bind` takes the plant's ``ee_state()``: the end effector's task-frame
    position, velocity and world Jacobian ``(x, ẋ, J_w)`` from MuJoCo's current
    kinematics."""

    def __init__(self, environment):
        self.environment = environment

    def bind(self, plant) -> None:
        """Keep what the force needs of ``plant``: its task frame, ``nq`` and ``ee_state``."""
        self.R_TW = plant.robot.R_TW
        self.nq = plant.nq
        self._ee_state = plant.ee_state

    def prepare(self, times) -> None:
        """The plant's physics-step times of the coming tick: an environment whose
        time-only side can be evaluated at once (``prepare(times)``, as
        :meth:`~forcelab.environments.HumanArm.prepare`) is told them."""
        prepare = getattr(self.environment, "prepare", None)
        if prepare is not None:
            prepare(times)

    def force(self, t: float) -> np.ndarray:
        """The robot's force on the environment [N] (task frame) at the current state."""
        x, xd, _ = self._ee_state()
        return np.array(self.environment.force(t, x, xd), float)

    def apply(self, model, data, t: float) -> None:
        """Add ``−J_wᵀ R_TWᵀ f`` to ``data.qfrc_applied`` (positions after the last step:
        MuJoCo's kinematics refreshed first)."""
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        x, xd, Jw = self._ee_state()
        f = self.environment.force(t, x, xd)      # the robot's force on the human
        data.qfrc_applied[: self.nq] -= Jw.T @ (self.R_TW.T @ f)
