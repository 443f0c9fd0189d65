"""What the task-space controllers share on an n-joint arm: the pose error, the
dynamically consistent null space, gains given as natural frequency and damping ratio, and a
check that a gain set is stable on the arm it is given to.

Which rows are controlled (:class:`PoseTask`):

- a planar task, or a spatial one on an arm of fewer than six joints: the end-effector
  position only (the arm has no spare freedom for its orientation);
- a spatial task on an arm of six or more joints: the full pose, position and orientation,
  with the orientation error taken on SO(3) (:func:`forcelab.rotations.orientation_error`);
- the position loop's damping acts on ``ẋ_d − ẋ`` (``"tracking"``, the default of every
  task-space law here: it follows a moving reference without a lag) or on ``−ẋ`` alone
  (``"velocity"``: Chiaverini & Sciavicco's regulation form for a constant ``x_d``, which
  lags a moving one by about ``2ζ v/ω_n``), the same on every arm (:data:`DAMPING_FORMS`);
- whatever freedom is left (``nq`` above the controlled rows: the Panda's elbow) is held at a
  posture through the dynamically consistent null-space projector
  ``Nᵀ = I − Jᵀ J̄ᵀ``, ``J̄ = M⁻¹ Jᵀ Λ`` (Khatib, IEEE J. Robot. Autom. 3(1), 1987, Eq. (54)):
  a posture torque through it produces no task-space acceleration, so it never disturbs the
  contact. ``Λ`` is inverted with a damping ``μ²`` (damped least squares), so the projector
  stays bounded near a singularity.

Nothing here knows a paper.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from forcelab.config import NONNEG, POSITIVE, param
from forcelab.rotations import orientation_error
from forcelab.small_linalg import lapack_inv, lapack_solve
from forcelab.validation import as_vector, choice, finite, positive

#: Damping ``μ`` of the task-space inertia's inverse near singularities [(m/s²)/N]: far
#: below the smallest ``(J M⁻¹ Jᵀ)`` eigenvalue of an arm away from its singularities
#: (about 0.1–1 for the Panda and the UR5), so it changes nothing there.
SINGULAR_DAMPING = 1e-3


#: The position loop's two damping forms (``damping_form`` of :class:`ModalGains` and of
#: :class:`~forcelab.controllers.impedance.ImpedanceGains`): ``"tracking"`` damps the
#: velocity error ``ẋ_d − ẋ`` (and an operational-space law feeds ``ẍ_d`` forward): the
#: law that follows a moving reference; ``"velocity"`` damps the velocity ``−ẋ`` alone (no
#: reference derivative is used): Chiaverini & Sciavicco's regulation form (IEEE Trans.
#: Robot. Autom. 9(4), 1993, the PD of the parallel law, for a constant ``x_d``), which on a
#: moving reference lags it by about ``2ζ v / ω_n``.
DAMPING_FORMS = ("tracking", "velocity")


def tracks(form: str) -> bool:
    """True for the ``"tracking"`` damping form, False for ``"velocity"``; any other value is
    refused with a ``ValueError`` naming ``damping_form`` and the valid choices."""
    return choice(form, DAMPING_FORMS, "damping_form") == "tracking"


_kernels = None  # forcelab.controllers.task_space_compiled (numba), imported on first use


def _compiled_kernels():
    global _kernels
    if _kernels is None:
        import forcelab.controllers.task_space_compiled as _kernels
    return _kernels


class GainWarning(UserWarning):
    """A gain set that the sampled closed loop cannot keep stable on this arm."""


@dataclass(frozen=True)
class ModalGains:
    """Task-space motion gains as natural frequency and damping ratio, the form that carries
    from one arm to another: the stiffness and damping in newtons follow from the arm's
    task-space inertia ``Λ(q)`` (``K = Λ ω_n²``, ``D = 2 ζ ω_n Λ``), as in robosuite's OSC.
    Defaults: a 10 Hz-class, critically damped pose and a soft, damped posture, the damping
    on the velocity error (:data:`DAMPING_FORMS`)."""

    natural_frequency: tuple = param((12.0, 12.0, 12.0), "rad/s",
                                     "translational natural frequency per task axis",
                                     check=POSITIVE)
    damping_ratio: tuple = param((1.0, 1.0, 1.0), "", "translational damping ratio per task "
                                 "axis", check=POSITIVE)
    rotation_frequency: float = param(15.0, "rad/s", "orientation natural frequency (arms "
                                      "of six or more joints)", check=POSITIVE)
    rotation_damping_ratio: float = param(1.0, "", "orientation damping ratio",
                                          check=POSITIVE)
    posture_frequency: float = param(4.0, "rad/s", "null-space posture natural frequency "
                                     "(redundant arms)", check=POSITIVE)
    posture_damping_ratio: float = param(1.0, "", "null-space posture damping ratio",
                                         check=POSITIVE)
    damping_form: str = param("tracking", "", "position-loop damping: 'tracking' on ẋ_d − ẋ "
                              "(ẍ_d fed forward) or 'velocity' on −ẋ alone (Chiaverini & "
                              "Sciavicco's regulation form, for a constant x_d)")


@dataclass(frozen=True)
class ModalForceGains(ModalGains):
    """:class:`ModalGains` plus the PI force loop of a parallel force/position law along the
    force axes (the force loop acts on forces: it is not scaled by ``Λ``)."""

    force_kp: tuple = param((0.0, 0.0, 0.5), "", "proportional force gain K_F per task axis",
                            check=NONNEG)
    force_ki: tuple = param((0.0, 0.0, 20.0), "1/s", "integral force gain K_I per task axis",
                            check=NONNEG)


class PoseTask:
    """The controlled rows of an arm's end effector and their errors (see the module).

    Parameters
    ----------
    robot : RobotModel
        The controller's nominal model.
    posture : (nq,) array_like, optional
        The null-space posture; default: the joint angles at the first tick of a run.
    tracking : bool
        The rate error's translational rows: ``ẋ_d − ẋ`` (True, the ``"tracking"`` form) or
        ``−ẋ`` (False, ``"velocity"``; :data:`DAMPING_FORMS`).

    Call :meth:`reset` at every run; :meth:`errors` at every tick.
    """

    def __init__(self, robot, posture=None, tracking: bool = True):
        self.robot = robot
        self.tracking = bool(tracking)
        self.full_pose = robot.spatial and robot.nq >= 6
        self.rows = 6 if self.full_pose else robot.task_dim
        self.redundant = robot.nq > self.rows
        self.posture_given = None if posture is None else as_vector(posture, robot.nq,
                                                                    "posture")
        self._zeros3, self._zeros33 = np.zeros(3), np.zeros((3, 3))
        self._inf3, self._norm = np.full(3, np.inf), np.zeros(1)
        self.reset()

    def reset(self) -> None:
        """Forget the held posture and orientation (taken again at the next first tick)."""
        self.posture = self.posture_given
        self.R_hold = None

    def errors(self, q, v, ref):
        """``(J, e, ė)``: the controlled rows' Jacobian (rows × nq) and the pose error
        ``e = [x_d − x; −e_o]`` and its rate ``ė = [ẋ_d − ẋ; −ω]`` (the desired angular
        velocity is zero: the orientation is regulated; ``ẋ_d`` is taken as zero in the
        ``"velocity"`` form), the same rows on a planar and on a spatial arm. The desired
        orientation is ``ref.R``, else the one held at the first tick."""
        r = self.robot
        if self.posture is None:
            self.posture = np.array(q, float)
        xd = 0.0 if ref.xd is None or not self.tracking else ref.xd
        if not self.full_pose:
            x, J = r.kinematics(q)
            return J, ref.x - x, xd - J @ v
        x, R, J = r.pose(q)
        if ref.R is not None:
            R_d = ref.R
        else:
            if self.R_hold is None:
                self.R_hold = R.copy()
            R_d = self.R_hold
        twist = J @ v
        e = np.concatenate([ref.x - x, -orientation_error(R, R_d)])
        return J, e, np.concatenate([xd - twist[:3], -twist[3:]])

    def compiled_law(self, q, v, ref, K, D, *, shaped, K0, D0, scaled, ctrl=None,
                     pi=False, f_m=None):
        """``(τ, e)`` of a full-pose law in one compiled call
        (:func:`~forcelab.controllers.task_space_compiled.pose_law`, equal to the numpy
        forms to rounding), or ``None`` where it does not apply (not a full pose, a
        reference without a position or with a force of other rows, the first tick: the
        numpy form takes it, holding the posture and the orientation).

        ``K, D`` (6, 6): the pose gains; ``shaped``: ``F = Λ(K e + D ė)``; ``K0, D0`` (nq,)
        the posture gains, times ``diag M`` where ``scaled``; the task force is ``ref.f``,
        or with ``pi`` the PI loop of ``ctrl`` on the measured force ``f_m`` (its ``Kf``,
        ``Ki``, ``_integral``, as :func:`~forcelab.controllers.parallel_force.pi_force`:
        ``diag[0]`` and ``f_est`` set)."""
        if (not self.full_pose or self.posture is None or ref.x is None
                or (ref.R is None and self.R_hold is None)
                or (ref.f is not None and ref.f.shape != (3,)) or (pi and ref.f is None)):
            return None
        k = _compiled_kernels()
        Jw, pWE, RWE, Mu, G = self.robot.world_terms(q)
        z3 = self._zeros3
        tracking = self.tracking and ref.xd is not None
        feed = shaped and self.tracking and ref.xdd is not None
        nf = 0 if ref.f is None else 3
        elapsed, integ, lim, Kf, Ki = 0.0, z3, z3, self._zeros33, self._zeros33
        if pi:
            elapsed, integral = ctrl._elapsed(), ctrl._integral
            integ, Kf, Ki = integral.y, ctrl.Kf, ctrl.Ki
            lim = self._inf3 if integral.limit is None else integral.limit
        tau, e = np.empty(self.robot.nq), np.empty(6)
        ok = k.pose_law(Jw, pWE, RWE, self.robot.R_TW, self.robot.p_WT, Mu, G, q, v, ref.x,
                        ref.xd if tracking else z3, ref.xdd if feed else z3,
                        self.R_hold if ref.R is None else ref.R,
                        z3 if ref.f is None else ref.f, f_m if pi else z3, K, D,
                        shaped, tracking, feed, nf, pi, Kf, Ki, integ, lim, elapsed,
                        self.redundant, self.posture, K0, D0, scaled,
                        SINGULAR_DAMPING ** 2, tau, e, self._norm)
        if not ok:
            raise np.linalg.LinAlgError("the nominal mass matrix is not positive definite")
        if pi:
            ctrl.diag[0], ctrl.f_est = self._norm[0], f_m
        return tau, e

    def inertia(self, q, J, M=None):
        """``(Λ, M, M⁻¹Jᵀ)``: the task-space inertia of the controlled rows,
        ``(J M⁻¹ Jᵀ + μ² I)⁻¹`` (damped near singularities), the joint-space inertia it came
        from, and ``M⁻¹ Jᵀ`` (one solve, reused by the null-space projector)."""
        M = self.robot.mass_matrix(q) if M is None else M
        # np.linalg.solve and .inv bitwise (their LAPACK routine, dgesv), without the
        # wrappers' cost (about 30 µs a tick on the Panda)
        MiJt = lapack_solve(M, J.T)
        inv = J @ MiJt                                 # Λ⁻¹ = J M⁻¹ Jᵀ (Khatib, Eq. 26)
        inv.flat[::inv.shape[0] + 1] += SINGULAR_DAMPING ** 2   # + μ² I, on the diagonal
        return lapack_inv(0.5 * (inv + inv.T)), M, MiJt

    def null_space(self, q, v, J, stiffness, damping, inertia=None):
        """``Nᵀ τ₀``: the posture torque ``τ₀ = K₀ (q_n − q) − D₀ q̇`` through the dynamically
        consistent projector (zero on an arm with no spare freedom). ``stiffness`` and
        ``damping`` are per joint [N m/rad, N m s/rad] (a scalar or an (nq,) array);
        ``inertia`` is :meth:`inertia`'s result at this ``q`` if the caller has it."""
        if not self.redundant:
            return 0.0
        Lam, _, MiJt = self.inertia(q, J) if inertia is None else inertia
        tau0 = stiffness * (self.posture - q) - damping * v
        Jbar = MiJt @ Lam                              # dynamically consistent inverse
        return tau0 - J.T @ (Jbar.T @ tau0)


def sampled_spectral_radius(Lam, K, D, dt: float, environment_stiffness=None) -> float:
    """Spectral radius of the sampled closed loop ``Λ ë = −K e − D ė (− K_e e)`` under a
    zero-order hold of period ``dt`` (the controller acts on the sample, the environment
    continuously): below 1 the linearised loop is stable at this pose.

    ``environment_stiffness`` is an optional (k, k) stiffness of a contact acting on the
    same coordinates. The plant ``[e, ė]`` is discretised exactly (``expm`` of the augmented
    system), so the check holds for any ``dt``, not only for ``dt`` small against ``1/ω_n``.
    """
    k = Lam.shape[0]
    Li = np.linalg.inv(Lam)
    Ke = np.zeros((k, k)) if environment_stiffness is None else np.asarray(
        environment_stiffness, float)
    A = np.block([[np.zeros((k, k)), np.eye(k)], [-Li @ Ke, np.zeros((k, k))]])
    B = np.vstack([np.zeros((k, k)), Li])
    aug = np.zeros((3 * k, 3 * k))
    aug[:2 * k, :2 * k], aug[:2 * k, 2 * k:] = A * dt, B * dt
    E = expm(aug)
    Phi, Gam = E[:2 * k, :2 * k], E[:2 * k, 2 * k:]
    closed = Phi - Gam @ np.hstack([K, D])
    return float(np.max(np.abs(np.linalg.eigvals(closed))))


def warn_if_unstable(name: str, robot, Lam, K, D, dt: float) -> float:
    """Issue a :class:`GainWarning` when ``K``, ``D`` [N/m, N s/m] are not stable on ``robot``
    at this pose (task-space inertia ``Λ``, sampled at ``dt``); return the spectral radius."""
    rho = sampled_spectral_radius(Lam, K, D, dt)
    if not rho < 1.0:
        w = np.linalg.eigvalsh(0.5 * (Lam + Lam.T))
        warnings.warn(
            f"{name}: the gains are unstable on {robot.name!r} at its start (sampled loop "
            f"spectral radius {rho:.3g} >= 1 at dt = {dt:g} s; task-space inertia "
            f"{w.min():.3g}..{w.max():.3g} kg): give them as natural frequency and damping "
            "ratio (ModalGains, or ImpedanceGains.from_modal) for this arm",
            GainWarning, stacklevel=3)
    return rho


def scaled_posture(M, frequency: float, damping_ratio: float):
    """Per-joint posture stiffness and damping ``(M_ii ω², 2 ζ ω M_ii)`` [N m/rad,
    N m s/rad] from the joint-space inertia's diagonal: a posture mode of about ``ω`` on
    every joint, light joints (the wrist) as well as heavy ones."""
    m = np.diag(M).copy()
    positive(frequency, "posture frequency [rad/s]")
    finite(damping_ratio, "posture damping ratio")
    return m * frequency ** 2, 2.0 * damping_ratio * frequency * m


def rotation_gains(Lam6, frequency: float, damping_ratio: float):
    """Scalar rotational stiffness and damping ``(λ_r ω², 2 ζ ω λ_r)`` [N m/rad,
    N m s/rad] from the mean of the rotational diagonal ``λ_r`` of a 6×6 pose inertia."""
    lam = float(np.mean(np.diag(Lam6)[3:]))
    return lam * frequency ** 2, 2.0 * damping_ratio * frequency * lam
