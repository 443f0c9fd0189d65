"""Joint-space PD control with gravity compensation."""

from __future__ import annotations

from dataclasses import dataclass

from forcelab.config import NONNEG, param
from forcelab.controllers.base import Controller
from forcelab.validation import positive_vector


@dataclass(frozen=True)
class JointPDGains:
    """Diagonal joint gains; a scalar applies to every joint."""

    stiffness: tuple | float = param(100.0, "N m/rad", "joint stiffness K_p", check=NONNEG)
    damping: tuple | float = param(20.0, "N m s/rad", "joint damping K_d", check=NONNEG)


class JointPDGravity(Controller):
    """``τ = K_p (q_d − q) + K_d (q̇_d − q̇) + G(q)`` (Takegaki & Arimoto, 1981).

    Parameters
    ----------
    robot : RobotModel
        Nominal model used for ``G(q)``.
    gains : JointPDGains
        Diagonal gains [N m/rad], [N m s/rad], > 0.

    The reference must provide ``q`` (and optionally ``qd``).
    """

    def __init__(self, robot, gains: JointPDGains = JointPDGains()):
        super().__init__()
        self.robot = robot
        self.kp = positive_vector(gains.stiffness, robot.nq, "joint stiffness K_p")
        self.kd = positive_vector(gains.damping, robot.nq, "joint damping K_d")

    def step(self, t, meas, ref):
        if ref.q is None:
            raise ValueError("JointPDGravity needs a joint reference (Reference.q)")
        qd = 0.0 if ref.qd is None else ref.qd
        return self.kp * (ref.q - meas.q) + self.kd * (qd - meas.v) + self.robot.gravity(meas.q)


class JointPDFeedforward(JointPDGravity):
    """``τ = M(q_d) q̈_d + C(q_d, q̇_d) q̇_d + G(q_d) + K_p (q_d − q) + K_d (q̇_d − q̇)``: the
    PD of :class:`JointPDGravity` around the reference's inverse dynamics on the nominal
    model (computed-torque feedforward; Craig, *Introduction to Robotics*, 3rd ed., §10.6),
    for tracking a fast joint trajectory (an identification experiment's excitation). The
    reference must provide ``q``, ``qd`` and ``qdd``."""

    def step(self, t, meas, ref):
        if ref.q is None or ref.qd is None or ref.qdd is None:
            raise ValueError("JointPDFeedforward needs a joint reference with q, qd and qdd")
        return (self.robot.inverse_dynamics(ref.q, ref.qd, ref.qdd)
                + self.kp * (ref.q - meas.q) + self.kd * (ref.qd - meas.v))
