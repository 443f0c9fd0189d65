"""Rigid-body model of a manipulator, backed by Pinocchio.

Frames (Drake-style monogram):
- ``W``: world frame of the Pinocchio model.
- ``T``: task frame, ``p_T = R_TW (p_W - p_WT)``. Only the rows of ``R_TW`` that the task uses
  are kept (2 for a planar arm, 3 for a spatial one), so ``fk`` and ``jacobian`` return
  task-dimension vectors and matrices.
- ``E``: end-effector frame (a Pinocchio operational frame).

Units: SI, radians. All joint vectors have length ``nq``.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from forcelab.validation import as_array, as_vector, check_finite

#: A task Jacobian is singular when the condition number of its mass-weighted form
#: ``J L⁻ᵀ`` (``M = L Lᵀ``) exceeds 1e6 against the arm's own scale (``J M⁻¹ Jᵀ``'s eigenvalues
#: spanning more than 1e12): a kinematic singularity, where ``Λ`` would be ``1/ε``.
_SINGULAR_CONDITION = 1e6

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class JointLimits:
    """Joint limits, each of shape (nq,): position [rad], velocity [rad/s], effort [N m]."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray

    def __post_init__(self):
        arrays = {name: as_vector(getattr(self, name), None, f"joint limits {name}", finite=False)
                  for name in ("lower", "upper", "velocity", "effort")}
        sizes = {name: a.shape[0] for name, a in arrays.items()}
        if len(set(sizes.values())) != 1:
            raise ValueError(f"joint limits lower, upper, velocity and effort need one entry per "
                             f"joint each, got {sizes}")
        lower = arrays["lower"]
        if np.any(lower == np.inf) or np.any(arrays["upper"] == -np.inf):
            raise ValueError(f"joint limits lower {lower.tolist()} / upper "
                             f"{arrays['upper'].tolist()} must not be +inf / -inf")
        for name in ("velocity", "effort"):
            if np.any(arrays[name] < 0):
                raise ValueError(f"joint limits {name} must be >= 0, got {arrays[name].tolist()}")
        for name, arr in arrays.items():
            object.__setattr__(self, name, arr)


def _massless_body(model: pin.Model):
    """The name of the first link that a joint moves with nothing of mass beyond it (no mass
    and no rotational inertia on the joint's body nor on any body further out), else
    ``None``. Such a joint has a zero row and column in ``M(q)`` at every ``q``: ``M`` is
    singular, the forward dynamics NaN and every ``M⁻¹`` a ``LinAlgError``."""
    for j in range(1, model.njoints):
        bodies = [model.inertias[i] for i in model.subtrees[j]]
        if all(I.mass <= 0.0 and not np.any(I.inertia) for I in bodies):
            links = [f.name for f in model.frames
                     if f.type == pin.FrameType.BODY and f.parentJoint == j]
            return (f"link {links[0]!r} (moved by joint {model.names[j]!r})" if links
                    else f"the body of joint {model.names[j]!r}")
    return None


def _axis_selection(rows: np.ndarray):
    """``(indices, signs or None)`` when each row of ``rows`` is a signed world axis (then
    ``rows @ p`` is ``signs * p[indices]`` exactly: products by 1, −1 and 0), else ``None``."""
    nonzero = rows != 0.0
    if not (np.all(nonzero.sum(axis=1) == 1) and np.all(np.abs(rows[nonzero]) == 1.0)):
        return None
    idx = np.argmax(nonzero, axis=1)
    sign = rows[np.arange(rows.shape[0]), idx]
    if np.array_equal(idx, np.arange(idx.size)):
        idx = slice(0, idx.size)               # a leading block: slicing beats fancy indexing
    return idx, (None if np.all(sign == 1.0) else sign.copy())


class RobotModel:
    """A fixed-base serial manipulator with revolute or prismatic joints.

    Parameters
    ----------
    model : pinocchio.Model
        Kinematic and inertial model. Its ``gravity`` field is used.
    ee_frame : str
        Name of the end-effector frame in ``model``.
    task_rows : (k, 3) array_like, optional
        Rows of the rotation ``R_TW`` from world to task frame kept by the task.
        Default: the world x and y rows (a planar task).
    task_origin : (3,) array_like, optional
        Origin of the task frame in the world, ``p_WT`` [m].
    name : str, optional
        Human-readable name.

    Notes
    -----
    ``coriolis_matrix`` uses Pinocchio's ``computeCoriolisMatrix``, which is the Christoffel
    form, so that ``Ṁ − 2C`` is skew-symmetric.

    A model with a joint that moves nothing of mass (a URDF link without ``<inertial>``, or
    with mass 0, at the end of the chain) is refused with a ``ValueError`` naming the link:
    its ``M(q)`` would be singular at every ``q``.
    """

    def __init__(self, model: pin.Model, ee_frame: str, task_rows=None, task_origin=None,
                 name: str = ""):
        if not model.existFrame(ee_frame):
            frames = [f.name for f in model.frames]
            raise ValueError(f"end-effector frame {ee_frame!r} not in model; frames: {frames}")
        massless = _massless_body(model)
        if massless is not None:
            raise ValueError(f"{name or model.name!r}: {massless} has no mass or inertia, nor "
                             "has anything beyond it, so the joint-space inertia M(q) is "
                             "singular; give it an <inertial> with a mass > 0")
        self.model = model
        self.data = model.createData()
        self.ee_frame = ee_frame
        self.ee_id = model.getFrameId(ee_frame)
        rows = np.eye(3)[:2] if task_rows is None else np.atleast_2d(as_array(task_rows,
                                                                              "task_rows"))
        if rows.ndim != 2 or rows.shape[1] != 3 or rows.shape[0] not in (1, 2, 3):
            raise ValueError(f"task_rows must have shape (k, 3) with k in 1..3, got {rows.shape}")
        if not np.allclose(rows @ rows.T, np.eye(rows.shape[0]), atol=1e-9):
            raise ValueError("task_rows must be orthonormal rows of a rotation matrix")
        self.R_TW = rows
        self.p_WT = np.zeros(3) if task_origin is None else as_vector(task_origin, 3, "task_origin")
        self.name = name or model.name
        self._axes = None if np.any(self.p_WT) else _axis_selection(rows)
        self._ee_placement = self.data.oMf[self.ee_id]   # a reference into Data, kept current
        self._zero = np.zeros(model.nv)
        self._lower = np.tril(np.ones((model.nv, model.nv), bool), -1)   # strictly lower
        self.limits = JointLimits(
            lower=np.array(model.lowerPositionLimit, float),
            upper=np.array(model.upperPositionLimit, float),
            velocity=np.array(model.velocityLimit, float),
            effort=np.array(model.effortLimit, float),
        )

    # ------------------------------------------------------------------ sizes
    @property
    def nq(self) -> int:
        """Number of joints (configuration and velocity have the same size here)."""
        return self.model.nv

    @property
    def task_dim(self) -> int:
        """Dimension of the task-space position ``x``."""
        return self.R_TW.shape[0]

    # ------------------------------------------------------------- dynamics
    # Every entry point hands its arrays to Pinocchio unchecked (the hot path); when Pinocchio
    # refuses one, _bad_input names it (a ``try`` costs nothing until it raises).
    def _bad_input(self, error, **arrays) -> Exception:
        """A ``ValueError`` naming the first of ``arrays`` that is not a numeric numpy vector
        of the right length (``x``: task_dim, the others: nq); ``error`` if they all are."""
        for name, a in arrays.items():
            want = self.task_dim if name == "x" else self.nq
            if not (isinstance(a, np.ndarray) and a.shape == (want,) and a.dtype.kind in "fiu"):
                got = (f"shape {a.shape}" if isinstance(a, np.ndarray) and a.dtype.kind in "fiu"
                       else repr(a) if len(repr(a)) <= 60 else type(a).__name__)
                return ValueError(f"{name} must be a numpy float array of shape ({want},) for "
                                  f"{self.name!r}, got {got}")
        return error

    # Pinocchio's algorithms return new arrays, not views of Data: nothing below copies them.
    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space inertia ``M(q)`` [kg m^2], symmetric, shape (nq, nq)."""
        M = self.mass_matrix_upper(q)
        np.copyto(M, M.T, where=self._lower)    # crba fills the upper triangle only
        return M

    def mass_matrix_upper(self, q) -> np.ndarray:
        """``M(q)`` with only its upper triangle filled (``crba``'s own result), for a
        compiled caller that reads that triangle (the lower one is not ``M``'s)."""
        try:
            return pin.crba(self.model, self.data, q)
        except (TypeError, ValueError) as e:
            raise self._bad_input(e, q=q) from None

    def coriolis_matrix(self, q, v) -> np.ndarray:
        """Coriolis/centrifugal matrix ``C(q, v)`` in Christoffel form, shape (nq, nq)."""
        try:
            return pin.computeCoriolisMatrix(self.model, self.data, q, v)
        except (TypeError, ValueError) as e:
            raise self._bad_input(e, q=q, v=v) from None

    def gravity(self, q) -> np.ndarray:
        """Gravity torque ``G(q)`` [N m], shape (nq,)."""
        try:
            return pin.computeGeneralizedGravity(self.model, self.data, q)
        except (TypeError, ValueError) as e:
            raise self._bad_input(e, q=q) from None

    def bias(self, q, v) -> np.ndarray:
        """``C(q, v) v + G(q)`` [N m], shape (nq,)."""
        try:
            return pin.nonLinearEffects(self.model, self.data, q, v)
        except (TypeError, ValueError) as e:
            raise self._bad_input(e, q=q, v=v) from None

    def forward_dynamics(self, q, v, tau, tau_ext=None) -> np.ndarray:
        """Joint acceleration from ``M a + C v + G = tau + tau_ext`` [rad/s^2]."""
        try:
            u = tau if tau_ext is None else tau + tau_ext
            return pin.aba(self.model, self.data, q, v, u)
        except (TypeError, ValueError) as e:
            extra = {} if tau_ext is None else {"tau_ext": tau_ext}
            raise self._bad_input(e, q=q, v=v, tau=tau, **extra) from None

    def inverse_dynamics(self, q, v, a) -> np.ndarray:
        """``M a + C v + G`` [N m] (recursive Newton-Euler)."""
        try:
            return pin.rnea(self.model, self.data, q, v, a)
        except (TypeError, ValueError) as e:
            raise self._bad_input(e, q=q, v=v, a=a) from None

    def kinetic_energy(self, q, v) -> float:
        """``½ vᵀ M v`` [J]."""
        try:
            return float(pin.computeKineticEnergy(self.model, self.data, q, v))
        except (TypeError, ValueError) as e:
            raise self._bad_input(e, q=q, v=v) from None

    def potential_energy(self, q) -> float:
        """Gravitational potential energy [J], zero at the world origin height."""
        try:
            return float(pin.computePotentialEnergy(self.model, self.data, q))
        except (TypeError, ValueError) as e:
            raise self._bad_input(e, q=q) from None

    # ------------------------------------------------------------ kinematics
    def fk(self, q) -> np.ndarray:
        """End-effector position in the task frame, ``p_TE`` [m], shape (task_dim,)."""
        try:
            pin.forwardKinematics(self.model, self.data, q)
        except (TypeError, ValueError) as e:
            raise self._bad_input(e, q=q) from None
        p_WE = pin.updateFramePlacement(self.model, self.data, self.ee_id).translation
        return self.R_TW @ (p_WE - self.p_WT)

    def jacobian(self, q) -> np.ndarray:
        """Task-frame translational Jacobian ``J(q)``, ``ẋ = J v``, shape (task_dim, nq)."""
        try:
            J = pin.computeFrameJacobian(self.model, self.data, q, self.ee_id, _LWA)
        except (TypeError, ValueError) as e:
            raise self._bad_input(e, q=q) from None
        return self.R_TW @ J.reshape(6, -1)[:3]  # eigenpy returns a 6x1 matrix as a vector

    def kinematics(self, q) -> tuple[np.ndarray, np.ndarray]:
        """``(fk(q), jacobian(q))`` from one kinematics pass (the hot-path form)."""
        try:
            J = pin.computeFrameJacobian(self.model, self.data, q, self.ee_id, _LWA)
        except (TypeError, ValueError) as e:
            raise self._bad_input(e, q=q) from None
        J6, sel = J.reshape(6, -1), self._axes
        if sel is not None:         # R_TW picks (and flips) world axes: the same numbers, faster
            idx, sign = sel
            t = self._ee_placement.translation       # a view of Data: copied by the indexing
            if sign is None:
                return (t[idx].copy(), J6[idx]) if isinstance(idx, slice) else (t[idx], J6[idx])
            return t[idx] * sign, J6[idx] * sign[:, None]
        x = self.R_TW @ (self.data.oMf[self.ee_id].translation - self.p_WT)
        return x, self.R_TW @ J6[:3]

    @property
    def spatial(self) -> bool:
        """True when the task frame is a full rotation of the world (``task_dim == 3``): the
        end effector then has an orientation in it (:meth:`pose`)."""
        return self.task_dim == 3

    def pose(self, q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(x, R, J6)`` from one kinematics pass, for a spatial task: the position ``p_TE``
        [m], the orientation ``R_TE`` (3, 3) and the (6, nq) Jacobian ``[J_v; J_ω]`` of the
        end effector's linear and angular velocity, both in the task frame.

        ``ValueError`` for a planar task (its end effector has no orientation in it)."""
        if not self.spatial:
            raise ValueError(f"{self.name!r} has a {self.task_dim}-D task frame: a pose needs "
                             "a spatial task (task_rows of shape (3, 3))")
        try:
            J = pin.computeFrameJacobian(self.model, self.data, q, self.ee_id, _LWA)
        except (TypeError, ValueError) as e:
            raise self._bad_input(e, q=q) from None
        M, R_TW = self._ee_placement, self.R_TW
        J6 = J.reshape(6, -1)
        Jt = np.empty_like(J6)                 # [R_TW J_v; R_TW J_ω], each block in place
        np.matmul(R_TW, J6[:3], out=Jt[:3])
        np.matmul(R_TW, J6[3:], out=Jt[3:])
        return R_TW @ (M.translation - self.p_WT), R_TW @ M.rotation, Jt

    def world_terms(self, q) -> tuple:
        """``(J_W, p_WE, R_WE, M_u, G)``: Pinocchio's own results at ``q`` for a compiled law
        (:mod:`forcelab.controllers.task_space_compiled`): the end effector's (6, nq)
        world-aligned frame Jacobian, its position and orientation in the world, ``M(q)``
        with only its upper triangle filled (``crba``'s) and ``G(q)``, one pass each and
        nothing rearranged (:meth:`pose`'s task-frame rows cost more than the passes)."""
        try:
            J = pin.computeFrameJacobian(self.model, self.data, q, self.ee_id, _LWA)
        except (TypeError, ValueError) as e:
            raise self._bad_input(e, q=q) from None
        placement = self._ee_placement
        return (J, placement.translation, placement.rotation, self.mass_matrix_upper(q),
                self.gravity(q))

    def task_space_inertia(self, q, J=None) -> np.ndarray:
        """Operational-space inertia ``Λ(q) = (J M⁻¹ Jᵀ)⁻¹`` [kg (or kg m² for rotation
        rows)] of the task Jacobian ``J`` (default: the translational one, :meth:`jacobian`;
        pass ``pose(q)[2]`` for the full pose). Symmetric positive definite away from
        singularities (Khatib, IEEE J. Robot. Autom. 3(1), 1987, Eq. (26)); computed from the
        SVD ``U Σ Vᵀ`` of the mass-weighted Jacobian ``L⁻¹ Jᵀ`` (``M = L Lᵀ``) as
        ``V Σ⁻² Vᵀ``, no explicit inverse of ``M`` or of ``J M⁻¹ Jᵀ``.

        ``ValueError`` at a singularity: when ``σ_min ≤ σ_ref / 1e6``
        (:data:`_SINGULAR_CONDITION`; ``J M⁻¹ Jᵀ``'s eigenvalues spanning more than 1e12),
        ``σ_ref`` the larger of ``σ_max`` and that of the arm's mass-weighted translational
        world Jacobian. The arm's scale is needed because a ratio within ``J`` alone misses a
        task of one row (its ratio is always 1: ``x`` alone on a 2-link arm at ``q = (π, 0)``
        gave ``Λ ≈ 2e31`` kg) and any ``J`` whose rows all vanish together.

        (The controllers' :class:`~forcelab.controllers.task_space.PoseTask` has its own,
        damped, inverse: it must stay bounded at a singularity, not refuse it.)"""
        if J is None:
            J = self.jacobian(q)
        else:
            J = np.asarray(J, float)
            if J.ndim != 2 or J.shape[1] != self.nq:
                raise ValueError(f"J must have shape (k, {self.nq}), got {np.shape(J)}")
        try:
            L = np.linalg.cholesky(self.mass_matrix(q))
            A = np.linalg.solve(L, np.vstack([J, self._world_jacobian(q)]).T)
        except np.linalg.LinAlgError:
            raise ValueError(f"task_space_inertia: M(q) of {self.name!r} is not positive "
                             f"definite at q = {np.round(q, 4).tolist()}") from None
        k = J.shape[0]
        if k > self.nq:             # more task rows than joints: rank k is out of reach
            raise ValueError(f"task_space_inertia: J M⁻¹ Jᵀ of {k} task rows is singular on "
                             f"{self.name!r}, which has {self.nq} joints")
        _, sigma, Vt = np.linalg.svd(A[:, :k], full_matrices=False)
        scale = max(sigma[0], np.linalg.norm(A[:, k:], 2))
        if not sigma[-1] > scale / _SINGULAR_CONDITION:
            raise ValueError(f"task_space_inertia: J M⁻¹ Jᵀ is singular at q = "
                             f"{np.round(q, 4).tolist()} (a kinematic singularity: mass-"
                             f"weighted J's singular values {sigma[-1]:.3g} .. {scale:.3g}, "
                             f"ratio beyond {_SINGULAR_CONDITION:g})")
        Vs = Vt.T / sigma
        return Vs @ Vs.T

    def _world_jacobian(self, q) -> np.ndarray:
        """The end effector's translational Jacobian in the world frame, (3, nq)."""
        J = pin.computeFrameJacobian(self.model, self.data, q, self.ee_id, _LWA)
        return J.reshape(6, -1)[:3]

    def jacobian_dot_v(self, q, v) -> np.ndarray:
        """``J̇(q, v) v`` [m/s^2]: the end-effector classical acceleration at zero joint accel."""
        try:
            pin.forwardKinematics(self.model, self.data, q, v, self._zero)
        except (TypeError, ValueError) as e:
            raise self._bad_input(e, q=q, v=v) from None
        acc = pin.getFrameClassicalAcceleration(self.model, self.data, self.ee_id, _LWA)
        return self.R_TW @ acc.linear

    def task_velocity(self, q, v) -> np.ndarray:
        """End-effector velocity in the task frame, ``ẋ = J(q) v`` [m/s]."""
        if np.shape(v) != (self.nq,):
            raise self._bad_input(None, v=v)
        return self.jacobian(q) @ v

    def inverse_kinematics(self, x, q0=None, tol=1e-10, max_iter=200) -> np.ndarray:
        """Joint angles placing the end effector at task position ``x`` (damped least squares).

        Raises
        ------
        ValueError
            If ``x`` is not reachable from ``q0`` within the joint limits.
        """
        x = as_vector(x, self.task_dim, "x")
        q = self.neutral() if q0 is None else as_vector(q0, self.nq, "q0").copy()
        for _ in range(max_iter):
            e = x - self.fk(q)
            if e @ e < tol**2:
                if self.within_limits(q):
                    return q
                break
            J = self.jacobian(q)
            dq = J.T @ np.linalg.solve(J @ J.T + 1e-6 * np.eye(self.task_dim), e)
            step = np.linalg.norm(dq)
            q = q + (dq if step < 0.3 else dq * (0.3 / step))  # trust region near singularities
        raise ValueError(
            f"task position {np.round(x, 4).tolist()} m is outside the workspace of {self.name!r} "
            f"(inverse kinematics did not converge within the joint limits)")

    def neutral(self) -> np.ndarray:
        """A configuration away from the usual singularities: every joint bent."""
        q = np.full(self.nq, 0.8)
        q[0] = 0.2
        return np.clip(q, self.limits.lower, self.limits.upper)

    def within_limits(self, q) -> bool:
        """True if ``q`` respects the position limits."""
        if np.shape(q) != (self.nq,):
            raise self._bad_input(None, q=q)
        return bool(np.all(q >= self.limits.lower - 1e-12) and np.all(q <= self.limits.upper + 1e-12))

    # -------------------------------------------------------------- variants
    def __deepcopy__(self, memo) -> "RobotModel":
        """Every attribute deep-copied, and the end effector's placement re-bound to the
        copy's own ``Data`` (a plain deep copy left it on a detached copy of the original's
        placement: the copy's ``kinematics`` and ``pose`` then read zeros)."""
        new = type(self).__new__(type(self))
        memo[id(self)] = new
        for key, value in self.__dict__.items():
            if key != "_ee_placement":
                setattr(new, key, copy.deepcopy(value, memo))
        new._ee_placement = new.data.oMf[new.ee_id]
        return new

    def copy(self) -> "RobotModel":
        """An independent copy: its own Pinocchio ``Model`` and ``Data``."""
        return RobotModel(copy.deepcopy(self.model), self.ee_frame, self.R_TW, self.p_WT,
                          self.name)

    def scaled(self, mass_scale: float) -> "RobotModel":
        """A copy whose every link mass and inertia is ``mass_scale`` times this one's (the
        geometry, centres of mass and limits unchanged): a nominal model that is off by a
        known factor. ``mass_scale = 1`` gives an exact, independent copy."""
        if not (np.isfinite(mass_scale) and mass_scale > 0):
            raise ValueError(f"mass scale must be a finite number > 0, got {mass_scale!r}")
        model = copy.deepcopy(self.model)
        if mass_scale != 1.0:
            for i, I in enumerate(model.inertias):
                model.inertias[i] = pin.Inertia(I.mass * mass_scale, I.lever.copy(),
                                                I.inertia * mass_scale)
        name = self.name if mass_scale == 1.0 else f"{self.name} (masses x{mass_scale:g})"
        return RobotModel(model, self.ee_frame, self.R_TW, self.p_WT, name)

    def perturbed(self, mass_factors, com_offsets) -> "RobotModel":
        """A copy whose link ``i`` (joint ``i + 1``'s body) has ``mass_factors[i]`` × its mass
        and rotational inertia and its centre of mass moved by ``com_offsets[i]`` [m] (in the
        link's frame): a nominal model with per-link errors. The geometry and limits stay."""
        n = len(self.model.inertias) - 1
        factors = np.asarray(mass_factors, dtype=float).reshape(-1)
        offsets = np.asarray(com_offsets, dtype=float).reshape(-1, 3)
        if factors.shape != (n,) or offsets.shape != (n, 3):
            raise ValueError(f"{self.name}: per-link errors need {n} mass factors and {n}×3 "
                             f"centre-of-mass offsets, got {factors.shape} and {offsets.shape}")
        if not (np.all(np.isfinite(factors)) and np.all(factors > 0)
                and np.all(np.isfinite(offsets))):
            raise ValueError(f"{self.name}: mass factors must be finite and > 0 and offsets "
                             f"finite, got {factors} and {offsets.tolist()}")
        model = copy.deepcopy(self.model)
        for i, (f, dc) in enumerate(zip(factors, offsets), start=1):
            I = model.inertias[i]
            model.inertias[i] = pin.Inertia(I.mass * f, I.lever + dc, I.inertia * f)
        return RobotModel(model, self.ee_frame, self.R_TW, self.p_WT,
                          f"{self.name} (per-link errors)")

    def with_payload(self, mass: float, offset=(0.0, 0.0, 0.0)) -> "RobotModel":
        """A copy carrying a point mass [kg] at ``offset`` [m] from the end effector, in its
        frame (for the *true* plant only: a payload, or the tool a wrist sensor carries).

        Always a new object with its own Pinocchio ``Data``, also for ``mass = 0``, so a plant
        built from it never shares scratch memory with a controller's model.
        """
        if not mass >= 0:
            raise ValueError(f"payload mass must be >= 0 kg, got {mass}")
        if mass == 0:
            return self.copy()
        model = copy.deepcopy(self.model)
        frame = model.frames[self.ee_id]
        at = frame.placement.translation + frame.placement.rotation @ np.asarray(offset, float)
        point = pin.Inertia(float(mass), at, np.zeros((3, 3)))
        model.inertias[frame.parentJoint] = model.inertias[frame.parentJoint] + point
        return RobotModel(model, self.ee_frame, self.R_TW, self.p_WT, self.name + "+payload")

    @classmethod
    def from_urdf(cls, path, ee_frame: str, task_rows=None, task_origin=None) -> "RobotModel":
        """Load a fixed-base manipulator from a URDF file.

        Parameters
        ----------
        path : str or Path
            URDF file. Meshes are not loaded (kinematics and inertia only).
        ee_frame : str
            Name of the end-effector frame or link.
        task_rows : (k, 3) array_like, optional
            Task rows of ``R_TW``; default: all three world axes.
        """
        from pathlib import Path

        path = Path(path)
        if not path.is_file():
            raise ValueError(f"URDF file not found: {path}")
        model = pin.buildModelFromUrdf(str(path))
        return cls(model, ee_frame, np.eye(3) if task_rows is None else task_rows, task_origin,
                   name=path.stem)

    def check_state(self, q, v=None):
        """Validate shapes and finiteness of a joint state; raises ``ValueError``."""
        q = as_vector(q, self.nq, "q")
        check_finite(q, "q")
        if v is not None:
            v = as_vector(v, self.nq, "v")
            check_finite(v, "v")
        return q, v

    def __repr__(self) -> str:
        return f"RobotModel({self.name!r}, nq={self.nq}, task_dim={self.task_dim})"
