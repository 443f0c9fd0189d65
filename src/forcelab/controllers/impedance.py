"""Cartesian impedance control (Hogan, 1985)."""

from __future__ import annotations

from dataclasses import dataclass

from forcelab.config import POSITIVE, param
from forcelab.controllers.base import Controller
from forcelab.validation import positive_definite


@dataclass(frozen=True)
class ImpedanceGains:
    """Diagonal task-space impedance, one entry per task axis (defaults: the planar wall task,
    normal x then tangent y)."""

    stiffness: tuple = param((100.0, 2000.0), "N/m", "impedance stiffness K per task axis",
                             check=POSITIVE)
    damping: tuple = param((60.0, 90.0), "N s/m", "impedance damping D per task axis",
                           check=POSITIVE)


class CartesianImpedance(Controller):
    """Stiffness/damping impedance with gravity compensation and force feed-forward.

    ``τ = Jᵀ [K (x_d − x) + D (ẋ_d − ẋ) + f_d] + G(q)``

    With the desired position on the wall surface, the contact force settles at
    ``f = f_d K_e / (K_e + K_n)`` along the wall normal (``K_n`` the impedance stiffness
    there), so a soft normal stiffness tracks the force and a stiff tangential one the
    position. No force is measured.

    Parameters
    ----------
    robot : RobotModel
        Nominal model (``J``, ``G``).
    gains : ImpedanceGains
        ``K`` [N/m] and ``D`` [N s/m], diagonal, positive.

    References
    ----------
    N. Hogan, "Impedance control: an approach to manipulation", ASME J. Dyn. Sys. Meas.
    Control, 107(1), 1985.
    """

    def __init__(self, robot, gains: ImpedanceGains = ImpedanceGains()):
        super().__init__()
        k = robot.task_dim
        self.robot = robot
        self.K = positive_definite(gains.stiffness, k, "impedance stiffness K")
        self.D = positive_definite(gains.damping, k, "impedance damping D")

    def step(self, t, meas, ref):
        r = self.robot
        x, J = r.kinematics(meas.q)
        e = ref.x - x
        ed = (0.0 if ref.xd is None else ref.xd) - J @ meas.v
        F = self.K @ e + self.D @ ed
        if ref.f is not None:
            F = F + ref.f
        return J.T @ F + r.gravity(meas.q)
