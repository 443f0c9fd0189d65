"""Operational-space impedance (Khatib, 1987): the task's dynamics shaped by ``Λ(q)``, with an
optional parallel force loop; gains as natural frequency and damping ratio."""

from __future__ import annotations

import numpy as np

from forcelab.controllers.base import Controller
from forcelab.controllers.impedance import POSE_DIAG, pose_diagnostics
from forcelab.controllers.parallel_force import integral_bound, pi_force
from forcelab.controllers.task_space import ModalForceGains, ModalGains, PoseTask, tracks
from forcelab.filters import Integrator
from forcelab.stability.core import LinearCore
from forcelab.validation import positive, positive_definite, positive_vector


class OperationalSpaceControl(Controller):
    """Inertia-shaped pose impedance, as robosuite's OSC and franka_ros's Cartesian
    impedance example are, plus Chiaverini & Sciavicco's PI force loop where it has gains.

    ``F = Λ(q) [ẍ_d + Ω² e + 2ZΩ ė] + f_d + K_F (f_d − f_m) + K_I ∫(f_d − f_m) dt``,
    ``τ = Jᵀ F + G(q) + Nᵀ diag(M) (ω₀² (q_n − q) − 2ζ₀ω₀ q̇)``

    with ``e, ė`` the pose error of :class:`~forcelab.controllers.task_space.PoseTask`
    (position, and orientation on SO(3) on an arm of six or more joints), ``Ω, Z`` the
    per-axis natural frequencies and damping ratios (:class:`ModalGains`), ``Λ(q)`` the
    damped task-space inertia ``(J M⁻¹ Jᵀ + μ² I)⁻¹`` (Khatib 1987, Eq. (26)) and ``Nᵀ`` the
    dynamically consistent null-space projector (Eq. (54)). Because the gains multiply
    ``Λ(q)``, each axis behaves as a mass–spring–damper of frequency ``ω_n`` on any arm,
    whatever its inertia: one gain setting carries from a 2-link arm to a Panda or a UR5.
    In contact the normal stiffness is ``Λ_nn ω_n²``, so the force settles at
    ``f_d K_e / (K_e + Λ_nn ω_n²)`` without the force loop and at ``f_d`` with it. The
    Coriolis term of the task-space dynamics is omitted (``μ`` of Eq. (26)), as robosuite
    does: it is second order in the slow motions of an interaction task.

    ``gains.damping_form`` is ``"tracking"`` by default (``ė = ẋ_d − ẋ`` and ``ẍ_d`` fed
    forward, as above); ``"velocity"`` regulates (``ė = −ẋ``, no ``ẍ_d``: Chiaverini &
    Sciavicco's form for a constant ``x_d``), the same on every arm.

    Parameters
    ----------
    robot : RobotModel
        Nominal model (``J``, ``M``, ``G``).
    gains : ModalGains or ModalForceGains
        Natural frequency [rad/s] and damping ratio per axis, orientation and posture, the
        damping form; with :class:`ModalForceGains`, the force loop (reads the wrist force
        sensor).
    posture : (nq,) array_like, optional
        Null-space posture ``q_n``; default: the joint angles at the first tick.

    References
    ----------
    O. Khatib, "A unified approach for motion and force control of robot manipulators: the
    operational space formulation", IEEE J. Robot. Autom. 3(1), 1987.
    """

    def __init__(self, robot, gains: ModalGains = ModalForceGains(), *, posture=None):
        self.tracking = tracks(gains.damping_form)
        self.task = PoseTask(robot, posture, self.tracking)   # before the base: diag_names
        kf = ki = None
        if isinstance(gains, ModalForceGains):
            k = robot.task_dim
            kf = positive_definite(gains.force_kp, k, "force gain force_kp", semi=True)
            ki = positive_definite(gains.force_ki, k, "force gain force_ki", semi=True)
        self.force_loop = kf is not None and bool(np.any(kf) or np.any(ki))
        super().__init__()
        self.robot = robot
        k, rows = robot.task_dim, self.task.rows
        w = positive_vector(gains.natural_frequency, k, "natural_frequency")
        z = positive_vector(gains.damping_ratio, k, "damping_ratio")
        wr = positive(gains.rotation_frequency, "rotation_frequency [rad/s]")
        zr = positive(gains.rotation_damping_ratio, "rotation_damping_ratio")
        w0 = positive(gains.posture_frequency, "posture_frequency [rad/s]")
        z0 = positive(gains.posture_damping_ratio, "posture_damping_ratio")
        if self.task.full_pose:
            w = np.concatenate([w, np.full(3, wr)])
            z = np.concatenate([z, np.full(3, zr)])
        self.Kw = positive_definite(w * w, rows, "natural frequency squared")
        self.Dw = positive_definite(2.0 * z * w, rows, "2 ζ ω_n")
        self.k0, self.d0 = w0 * w0, 2.0 * z0 * w0
        self._k0v, self._d0v = np.full(robot.nq, self.k0), np.full(robot.nq, self.d0)
        self.compiled = True   # the full pose in one kernel call (False: the numpy form)
        if self.force_loop:
            self.Kf, self.Ki, self._integral = kf, ki, Integrator(k)

    @property
    def channels(self) -> tuple:
        return ("encoder", "velocity") + (("force",) if self.force_loop else ())

    @property
    def diag_names(self) -> tuple:
        return (("force_integral_norm",) if self.force_loop else ()) + (
            POSE_DIAG if self.task.full_pose else ())

    def reset(self, dt):
        super().reset(dt)
        self.task.reset()
        if self.force_loop:
            self._integral.reset()

    def bound_force_integrals(self, bound):
        """Clamp the force loop's ``∫e_f`` so that ``|K_I ∫e_f| ≤ bound`` [N] per axis."""
        if self.force_loop:
            self._integral.set_limit(integral_bound(bound, self.Ki))

    def linear_core(self, q):
        """:class:`~forcelab.stability.core.LinearCore` at ``q``: ``Λ(q)`` from the nominal
        model, the position loop ``K = Λ Ω²``, ``D = 2 Λ Z Ω`` it makes there, and the PI
        force loop where it has one."""
        q = np.asarray(q, float)
        J = self.robot.pose(q)[2] if self.task.full_pose else self.robot.kinematics(q)[1]
        Lam = self.task.inertia(q, J)[0]
        kf, ki = (self.Kf, self.Ki) if self.force_loop else (None, None)
        return LinearCore(type(self).__name__, Lam, Lam @ self.Kw, Lam @ self.Dw, kf, ki,
                          modal=True)

    def step(self, t, meas, ref):
        """The law above; on a full pose after the first tick one compiled call
        (:meth:`~forcelab.controllers.task_space.PoseTask.compiled_law`, equal to this numpy
        form to rounding)."""
        q, v, task = meas.q, meas.v, self.task
        pi = self.force_loop and ref.f is not None
        fast = task.compiled_law(q, v, ref, self.Kw, self.Dw, shaped=True, K0=self._k0v,
                                 D0=self._d0v, scaled=True, ctrl=self, pi=pi,
                                 f_m=meas.f) if self.compiled else None
        if fast is not None:
            pose_diagnostics(self, fast[1], q, first=int(self.force_loop))
            return fast[0]
        J, e, ed = task.errors(q, v, ref)
        inertia = task.inertia(q, J)
        Lam, M = inertia[0], inertia[1]
        a = self.Kw @ e + self.Dw @ ed
        if ref.xdd is not None and self.tracking:
            a[:ref.xdd.shape[0]] += ref.xdd
        F = Lam @ a
        if ref.f is not None:
            F[:ref.f.shape[0]] += pi_force(self, meas, ref) if self.force_loop else ref.f
        tau = J.T @ F + self.robot.gravity(q)
        if task.redundant:     # the posture mode ω₀ on every joint, light or heavy
            m = np.diag(M)
            tau = tau + task.null_space(q, v, J, self.k0 * m, self.d0 * m, inertia)
        pose_diagnostics(self, e, q, first=int(self.force_loop))
        return tau
