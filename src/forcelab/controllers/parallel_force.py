"""Parallel force/position control (Chiaverini & Sciavicco, 1993), planar and n-joint."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from forcelab.config import NONNEG, param
from forcelab.controllers.impedance import POSE_DIAG, CartesianImpedance, ImpedanceGains
from forcelab.controllers.task_space import ModalForceGains
from forcelab.filters import Integrator
from forcelab.validation import positive_definite


@dataclass(frozen=True)
class ParallelForceGains(ImpedanceGains):
    """:class:`~forcelab.controllers.impedance.ImpedanceGains` (the position loop:
    ``stiffness`` is ``K_p``, ``damping`` ``K_d``) plus the PI force loop, one entry per task
    axis (defaults: the planar wall task, normal x then tangent y; the force loop acts along
    the normal only). ``damping_form`` (inherited) is ``"tracking"`` by default, the same as
    the impedance law's; ``"velocity"`` gives Chiaverini & Sciavicco's own ``−K_d ẋ``."""

    force_kp: tuple = param((0.5, 0.0), "", "proportional force gain K_F per task axis",
                            check=NONNEG)
    force_ki: tuple = param((30.0, 0.0), "1/s", "integral force gain K_I per task axis",
                            check=NONNEG)

    @classmethod
    def from_modal(cls, robot, q, modal: ModalForceGains = ModalForceGains()):
        """:meth:`ImpedanceGains.from_modal` for the position loop, ``modal``'s force gains
        (forces need no inertia scaling)."""
        gains = super().from_modal(robot, q, modal)
        return replace(gains, force_kp=tuple(modal.force_kp), force_ki=tuple(modal.force_ki))


class ParallelForcePosition(CartesianImpedance):
    """PD on position in parallel with PI on the measured wrist force.

    ``F = K_p (x_d − x) + K_d (ẋ_d − ẋ) + f_d + K_F (f_d − f_m) + K_I ∫(f_d − f_m) dt``,
    ``τ = Jᵀ F + G(q)``.

    The force integral dominates the position loop along the constrained direction, so the
    measured force converges to ``f_d`` on a stiff wall while the position is tracked along
    the free directions (the "parallel" property).

    The position loop is :class:`~forcelab.controllers.impedance.CartesianImpedance`'s on
    every arm, and the force loop adds to its translational rows: on a planar or
    non-redundant arm the position rows; on a spatial arm of six or more joints, or a
    redundant one, the full-pose law (orientation on SO(3), posture in the null space).
    Its damping acts on ``ẋ_d − ẋ`` by default (``damping_form="tracking"``), the law that
    follows a moving reference. Chiaverini & Sciavicco's paper (IEEE Trans. Robot. Autom.
    9(4), 1993, the parallel control law with a constant ``x_d``) damps ``−K_d ẋ``:
    ``damping_form="velocity"`` gives that form, on every arm; on a moving reference it
    lags by about ``2ζ v / ω_n`` (measured on the comparison's ``surface-circle-3dof``, 2 s:
    0.159 m position RMS against 0.0101 m for the tracking form, the impedance law's).

    Parameters
    ----------
    robot : RobotModel
        Nominal model (``J``, ``G``).
    gains : ParallelForceGains
        Position stiffness [N/m] and damping [N s/m] (positive), proportional [-] and
        integral [1/s] force gains (non-negative), diagonal; the damping form.
    posture : (nq,) array_like, optional
        Null-space posture (redundant arms); default: the joint angles at the first tick.

    References
    ----------
    S. Chiaverini, L. Sciavicco, "The parallel approach to force/position control of robotic
    manipulators", IEEE Trans. Robot. Autom., 9(4), 1993.
    """

    channels = ("encoder", "velocity", "force")

    def __init__(self, robot, gains: ParallelForceGains = ParallelForceGains(), *,
                 posture=None):
        super().__init__(robot, gains, posture=posture)
        k = robot.task_dim
        self.Kp, self.Kd = self.K, self.D
        self.Kf = positive_definite(gains.force_kp, k, "force gain force_kp (K_F)", semi=True)
        self.Ki = positive_definite(gains.force_ki, k, "force integral gain force_ki (K_I)",
                                    semi=True)
        self._integral = Integrator(k)

    @property
    def diag_names(self) -> tuple:
        return ("force_integral_norm",) + (POSE_DIAG if self.task.full_pose else ())

    def reset(self, dt):
        super().reset(dt)
        self._integral.reset()

    _pose_diag_first = 1            # after force_integral_norm

    def bound_force_integrals(self, bound):
        """Clamp ``∫e_f`` so that ``|K_I ∫e_f| ≤ bound`` [N] per axis (:func:`integral_bound`)."""
        self._integral.set_limit(integral_bound(bound, self.Ki))

    def _force_gains(self):
        """The PI force loop's ``(K_F, K_I)`` (for :meth:`linear_core`)."""
        return self.Kf, self.Ki

    def _task_force(self, meas, ref):
        """The force loop, :func:`pi_force`, on the translational rows."""
        return pi_force(self, meas, ref)


def integral_bound(bound: float | None, Ki: np.ndarray):
    """The clamp of ``∫e_f`` [N s] per axis that keeps the term ``K_I ∫e_f`` within
    ``±bound`` [N] (``inf`` on an axis with ``K_I = 0``: nothing to bound); ``None`` for
    ``None``."""
    if bound is None:
        return None
    ki = np.abs(np.diag(Ki))
    with np.errstate(divide="ignore"):
        return np.where(ki > 0, bound / np.where(ki > 0, ki, 1.0), np.inf)


def pi_force(ctrl, meas, ref):
    """Chiaverini & Sciavicco's force loop, ``f_d + K_F e_f + K_I ∫e_f`` with ``e_f = f_d −
    f_m`` the measured wrist-force error, for a controller holding ``Kf``, ``Ki`` and an
    ``Integrator`` ``_integral``; logs ``‖∫e_f‖`` as ``diag[0]`` and the measured force as
    ``f_est`` (the parallel and the operational-space laws share it)."""
    ef = ref.f - meas.f
    integral = ctrl._integral.step(ef, ctrl._elapsed())
    ctrl.diag[0] = math.sqrt(integral @ integral)      # ‖∫e_f‖ (np.linalg.norm's √(xᵀx))
    ctrl.f_est = meas.f
    return ref.f + ctrl.Kf @ ef + ctrl.Ki @ integral
