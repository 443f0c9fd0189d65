"""Cartesian impedance control (Hogan, 1985), on planar and n-joint spatial arms."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from forcelab.config import POSITIVE, param
from forcelab.controllers.base import Controller
from forcelab.controllers.task_space import (ModalGains, PoseTask, rotation_gains,
                                             scaled_posture, tracks, warn_if_unstable)
from forcelab.stability.core import LinearCore
from forcelab.validation import positive, positive_definite, positive_vector


@dataclass(frozen=True)
class ImpedanceGains:
    """Diagonal task-space impedance, one entry per task axis (defaults: the planar wall task,
    normal x then tangent y), and the orientation and posture gains an arm of six or more
    joints uses (ignored by a planar or non-redundant arm). ``damping_form`` says what the
    damping acts on, on every arm (:data:`~forcelab.controllers.task_space.DAMPING_FORMS`):
    ``"tracking"`` (default) ``D (ẋ_d − ẋ)``, ``"velocity"`` ``−D ẋ``."""

    stiffness: tuple = param((100.0, 2000.0), "N/m", "impedance stiffness K per task axis",
                             check=POSITIVE)
    damping: tuple = param((60.0, 90.0), "N s/m", "impedance damping D per task axis",
                           check=POSITIVE)
    rotational_stiffness: float = param(20.0, "N m/rad", "orientation stiffness (arms of six "
                                        "or more joints)", check=POSITIVE)
    rotational_damping: float = param(2.0, "N m s/rad", "orientation damping", check=POSITIVE)
    posture_stiffness: float = param(10.0, "N m/rad", "null-space posture stiffness per joint "
                                     "(redundant arms)", check=POSITIVE)
    posture_damping: float = param(2.0, "N m s/rad", "null-space posture damping per joint",
                                   check=POSITIVE)
    damping_form: str = param("tracking", "", "position-loop damping: 'tracking' D (ẋ_d − ẋ) "
                              "or 'velocity' −D ẋ (Chiaverini & Sciavicco's regulation form, "
                              "for a constant x_d)")

    @classmethod
    def from_modal(cls, robot, q, modal: ModalGains = ModalGains()) -> "ImpedanceGains":
        """The fixed gains that give ``modal``'s natural frequencies and damping ratios to
        ``robot`` at the pose ``q``: ``K_i = Λ_ii ω_i²``, ``D_i = 2 ζ_i ω_i Λ_ii`` from the
        diagonal of the task-space inertia ``Λ(q)`` (its off-diagonal terms are not
        represented by diagonal gains); the orientation from the rotational block of the
        pose inertia, the posture per joint from ``M(q)``'s diagonal, and ``modal``'s
        ``damping_form``. The way to carry one gain setting from one arm to another for a
        fixed-gain law."""
        task = PoseTask(robot)
        q = np.asarray(q, float)
        k = robot.task_dim
        if task.full_pose:
            J = robot.pose(q)[2]
        else:
            J = robot.jacobian(q)
        Lam, M, _ = task.inertia(q, J)
        lam = np.diag(Lam)[:k]
        w = np.broadcast_to(np.asarray(modal.natural_frequency, float), (k,))
        z = np.broadcast_to(np.asarray(modal.damping_ratio, float), (k,))
        base = cls()
        kr, dr = (rotation_gains(Lam, modal.rotation_frequency, modal.rotation_damping_ratio)
                  if task.full_pose else (base.rotational_stiffness, base.rotational_damping))
        kp, dp = scaled_posture(M, modal.posture_frequency, modal.posture_damping_ratio)
        return replace(base, stiffness=tuple(lam * w * w), damping=tuple(2.0 * z * w * lam),
                       rotational_stiffness=kr, rotational_damping=dr,
                       posture_stiffness=tuple(kp), posture_damping=tuple(dp),
                       damping_form=modal.damping_form)


class CartesianImpedance(Controller):
    """Stiffness/damping impedance with gravity compensation and force feed-forward.

    ``τ = Jᵀ [K (x_d − x) + D (ẋ_d − ẋ) + f_d] + G(q)``

    (``damping_form="velocity"``: ``−D ẋ`` in place of ``D (ẋ_d − ẋ)``, the regulation form
    for a constant ``x_d``; the default ``"tracking"`` follows a moving reference without
    the lag ``≈ D v / K`` of the other. The same form on every arm, planar or spatial.)

    With the desired position on the wall surface, the contact force settles at
    ``f = f_d K_e / (K_e + K_n)`` along the wall normal (``K_n`` the impedance stiffness
    there), so a soft normal stiffness tracks the force and a stiff tangential one the
    position. No force is measured.

    On a spatial arm of six or more joints the law acts on the full pose
    (:class:`~forcelab.controllers.task_space.PoseTask`): ``J`` is the 6-row Jacobian and the
    wrench adds ``−K_r e_o − D_r ω``, the orientation error ``e_o`` the axis-angle of
    ``R_dᵀ R`` (in the task frame; ``R_d = ref.R``, else the orientation at the first tick).
    On a redundant arm the posture torque ``K₀ (q_n − q) − D₀ q̇`` is added through the
    dynamically consistent null-space projector (Khatib 1987), as in franka_ros's
    ``cartesian_impedance_example_controller``. ``G`` is the nominal model's. At the first
    tick a :class:`~forcelab.controllers.task_space.GainWarning` says if ``K, D`` are not
    stable on this arm at its start (sampled at the run's ``dt``).

    Parameters
    ----------
    robot : RobotModel
        Nominal model (``J``, ``G``, ``M`` for the null space).
    gains : ImpedanceGains
        ``K`` [N/m] and ``D`` [N s/m], diagonal, positive (:meth:`ImpedanceGains.from_modal`
        derives them from natural frequency and damping ratio on a given arm), and the
        damping form (``"tracking"`` or ``"velocity"``).
    posture : (nq,) array_like, optional
        Null-space posture ``q_n``; default: the joint angles at the first tick.

    References
    ----------
    N. Hogan, "Impedance control: an approach to manipulation", ASME J. Dyn. Sys. Meas.
    Control, 107(1), 1985. O. Khatib, "A unified approach for motion and force control of
    robot manipulators: the operational space formulation", IEEE J. Robot. Autom. 3(1),
    1987 (null space, Eq. (54)).
    """

    def __init__(self, robot, gains: ImpedanceGains = ImpedanceGains(), *, posture=None):
        self.tracking = tracks(gains.damping_form)
        self.task = PoseTask(robot, posture, self.tracking)   # before the base: diag_names
        super().__init__()
        k = robot.task_dim
        self.robot = robot
        self.K = positive_definite(gains.stiffness, k, "impedance stiffness K")
        self.D = positive_definite(gains.damping, k, "impedance damping D")
        self.K6, self.D6 = _pose_matrices(self.task, self.K, self.D, gains)
        self.K0 = positive_vector(gains.posture_stiffness, robot.nq, "posture_stiffness")
        self.D0 = positive_vector(gains.posture_damping, robot.nq, "posture_damping")
        self._checked = False
        self.compiled = True   # the full pose in one kernel call (False: the numpy form)

    @property
    def diag_names(self) -> tuple:
        return POSE_DIAG if self.task.full_pose else ()

    def reset(self, dt):
        super().reset(dt)
        self.task.reset()
        self._checked = False

    def step(self, t, meas, ref):
        # One code path on every arm: PoseTask gives the position rows alone on a planar or
        # non-redundant arm (then K6, D6 are K, D and there is no null space).
        q, v = meas.q, meas.v
        if self.compiled and self._checked:    # a full pose: one compiled call (rounding)
            kf = self._force_gains()[0]
            fast = self.task.compiled_law(q, v, ref, self.K6, self.D6, shaped=False,
                                          K0=self.K0, D0=self.D0, scaled=False, ctrl=self,
                                          pi=kf is not None, f_m=meas.f)
            if fast is not None:
                pose_diagnostics(self, fast[1], q, first=self._pose_diag_first)
                return fast[0]
        J, e, ed = self.task.errors(q, v, ref)
        if not self._checked:
            self._check_gains(q, J)
        F = self.K6 @ e + self.D6 @ ed
        f = self._task_force(meas, ref)
        if f is not None:
            F[:f.shape[0]] += f
        tau = J.T @ F + self.robot.gravity(q)
        if self.task.redundant:
            tau = tau + self.task.null_space(q, v, J, self.K0, self.D0)
        pose_diagnostics(self, e, q, first=self._pose_diag_first)
        return tau

    #: Where :data:`POSE_DIAG` starts in ``diag`` (after a subclass's own diagnostics).
    _pose_diag_first = 0

    def _task_force(self, meas, ref):
        """The force added to the translational rows (planar and full-pose law alike):
        Hogan's feed-forward ``f_d``."""
        return ref.f

    def linear_core(self, q):
        """:class:`~forcelab.stability.core.LinearCore` at ``q``: ``Λ(q)`` of the controlled
        rows from the nominal model (:meth:`PoseTask.inertia`), ``K``, ``D`` of the pose
        (``K6``, ``D6``) and the force loop of :meth:`_force_gains` (none here: the law
        measures no force)."""
        q = np.asarray(q, float)
        J = self.robot.pose(q)[2] if self.task.full_pose else self.robot.kinematics(q)[1]
        kf, ki = self._force_gains()
        return LinearCore(type(self).__name__, self.task.inertia(q, J)[0], self.K6, self.D6,
                          kf, ki)

    def _force_gains(self):
        """``(K_F, K_I)`` of a force loop on the measured force, ``(None, None)`` here."""
        return None, None

    def _check_gains(self, q, J):
        self._checked = True
        Lam = self.task.inertia(q, J)[0]
        warn_if_unstable(type(self).__name__, self.robot, Lam, self.K6, self.D6, self.dt)


#: Diagnostics of the full-pose laws: the true-model-free orientation error and the
#: posture's distance from ``q_n`` (both from the controller's own kinematics).
POSE_DIAG = ("orientation_error", "posture_error")


def pose_diagnostics(ctrl, e, q, first: int = 0) -> None:
    """Fill ``ctrl.diag[first:first + 2]`` with :data:`POSE_DIAG` (the angle of ``e_o``
    [rad], ``‖q_n − q‖`` [rad])."""
    if ctrl.task.full_pose:
        eo, dq = e[3:], ctrl.task.posture - q       # ‖·‖ as np.linalg.norm: √(xᵀx)
        ctrl.diag[first] = math.sqrt(eo @ eo)
        ctrl.diag[first + 1] = math.sqrt(dq @ dq)


def _pose_matrices(task, K, D, gains):
    """The controlled rows' stiffness and damping: ``K, D`` on the position rows and
    ``K_r I, D_r I`` on the orientation rows of a full-pose task."""
    kr = positive(gains.rotational_stiffness, "rotational_stiffness [N m/rad]")
    dr = positive(gains.rotational_damping, "rotational_damping [N m s/rad]")
    if not task.full_pose:          # checked all the same: a planar arm ignores them
        return K, D
    z, eye = np.zeros((3, 3)), np.eye(3)
    return np.block([[K, z], [z, kr * eye]]), np.block([[D, z], [z, dr * eye]])

