"""Parallel force/position control (Chiaverini & Sciavicco, 1993)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forcelab.config import NONNEG, POSITIVE, param
from forcelab.controllers.base import Controller
from forcelab.filters import Integrator
from forcelab.validation import positive_definite


@dataclass(frozen=True)
class ParallelForceGains:
    """Diagonal gains, one entry per task axis (defaults: the planar wall task, normal x then
    tangent y; the force loop acts along the normal only)."""

    stiffness: tuple = param((100.0, 2000.0), "N/m", "position gain K_p per task axis",
                             check=POSITIVE)
    damping: tuple = param((60.0, 90.0), "N s/m", "damping K_d per task axis", check=POSITIVE)
    force_p: tuple = param((0.5, 0.0), "", "proportional force gain K_F per task axis",
                           check=NONNEG)
    force_i: tuple = param((30.0, 0.0), "1/s", "integral force gain K_I per task axis",
                           check=NONNEG)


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
        Nominal model (``J``, ``G``).
    gains : ParallelForceGains
        Position stiffness [N/m] and damping [N s/m] (positive), proportional [-] and
        integral [1/s] force gains (non-negative), diagonal.

    References
    ----------
    S. Chiaverini, L. Sciavicco, "The parallel approach to force/position control of robotic
    manipulators", IEEE Trans. Robot. Autom., 9(4), 1993.
    """

    channels = ("encoder", "velocity", "force")
    diag_names = ("force_integral_norm",)

    def __init__(self, robot, gains: ParallelForceGains = ParallelForceGains()):
        super().__init__()
        k = robot.task_dim
        self.robot = robot
        self.Kp = positive_definite(gains.stiffness, k, "position gain (stiffness) K_p")
        self.Kd = positive_definite(gains.damping, k, "damping gain K_d")
        self.Kf = positive_definite(gains.force_p, k, "force gain force_p (K_F)", semi=True)
        self.Ki = positive_definite(gains.force_i, k, "force integral gain force_i (K_I)",
                                    semi=True)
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
