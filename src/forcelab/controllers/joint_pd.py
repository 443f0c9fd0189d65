"""Joint-space PD control with gravity compensation."""

from __future__ import annotations

from forcelab.controllers.base import Controller
from forcelab.validation import positive_vector


class JointPDGravity(Controller):
    """``τ = K_p (q_d − q) + K_d (q̇_d − q̇) + G(q)`` (Takegaki & Arimoto, 1981).

    Parameters
    ----------
    robot : RobotModel
        Nominal model used for ``G(q)``.
    kp, kd : float or (nq,) array
        Diagonal gains [N m/rad], [N m s/rad], > 0.

    The reference must provide ``q`` (and optionally ``qd``).
    """

    def __init__(self, robot, kp, kd):
        super().__init__()
        self.robot = robot
        self.kp = positive_vector(kp, robot.nq, "kp")
        self.kd = positive_vector(kd, robot.nq, "kd")

    def step(self, t, meas, ref):
        if ref.q is None:
            raise ValueError("JointPDGravity needs a joint reference (Reference.q)")
        qd = 0.0 if ref.qd is None else ref.qd
        return self.kp * (ref.q - meas.q) + self.kd * (qd - meas.v) + self.robot.gravity(meas.q)
