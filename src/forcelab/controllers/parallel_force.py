"""Parallel force/position control (Chiaverini & Sciavicco, 1993)."""

from __future__ import annotations

import numpy as np

from forcelab.controllers.base import Controller
from forcelab.filters import Integrator
from forcelab.validation import positive_definite


class ParallelForcePosition(Controller):
    """PD on position in parallel with PI on the measured wrist force.

    ``F = K_p (x_d − x) − K_d ẋ + f_d + K_F (f_d − f_m) + K_I ∫(f_d − f_m) dt``,
    ``τ = Jᵀ F + G(q)``.

    The force integral dominates the position loop along the constrained direction, so the
    measured force converges to ``f_d`` on a stiff wall while the position is tracked along
    the free directions (the "parallel" property).

    Parameters
    ----------
    robot : RobotModel
    kp, kd : (k, k) array_like or scalar/diagonal
        Position stiffness [N/m] and damping [N s/m].
    kf, ki : (k, k) array_like or scalar/diagonal
        Proportional [-] and integral [1/s] force gains, positive semidefinite.

    References
    ----------
    S. Chiaverini, L. Sciavicco, "The parallel approach to force/position control of robotic
    manipulators", IEEE Trans. Robot. Autom., 9(4), 1993.
    """

    diag_names = ("force_integral_norm",)

    def __init__(self, robot, kp, kd, kf, ki):
        super().__init__()
        k = robot.task_dim
        self.robot = robot
        self.Kp = positive_definite(kp, k, "position gain kp")
        self.Kd = positive_definite(kd, k, "damping gain kd")
        self.Kf = positive_definite(kf, k, "force gain kf", semi=True)
        self.Ki = positive_definite(ki, k, "force integral gain ki", semi=True)
        self._integral = Integrator(k)

    def reset(self, dt):
        super().reset(dt)
        self._integral.reset()

    def step(self, t, meas, ref):
        r = self.robot
        x, J = r.kinematics(meas.q)
        ef = ref.f - meas.f
        integral = self._integral.step(ef, self._elapsed())
        F = (self.Kp @ (ref.x - x) - self.Kd @ (J @ meas.v) + ref.f + self.Kf @ ef
             + self.Ki @ integral)
        self.diag[0] = np.linalg.norm(integral)
        self.f_est = meas.f
        return J.T @ F + r.gravity(meas.q)
