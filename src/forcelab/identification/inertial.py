"""The arm's inertial parameters from joint torques: the linear regression of rigid-body
dynamics (issue 26, part 3; no paper of the four identifies its arm).

The inverse dynamics are linear in each link's ten inertial parameters (mass, first moment
``m c``, rotational inertia about the joint's origin, Pinocchio's
``Inertia.toDynamicParameters`` order) and in the joints' viscous and Coulomb friction::

    τ = Y(q, q̇, q̈) θ + diag(q̇) b + diag(sign q̇) f_c                       (1)

``Y`` is Pinocchio's joint-torque regressor (``computeJointTorqueRegressor``; Atkeson, An &
Hollerbach, IJRR 5(3), 1986). Stacked over samples, (1) is a least-squares problem, but not
every parameter moves the torques: a link's inertia about an axis its joint cannot turn, the
parameters of the first link's that gravity and its axis cannot see, sums that only appear
together. Those columns are linear combinations of others (Gautier & Khalil, IEEE T-RA 6(3),
1990, base parameters).

**Our reading** (``docs/identification.md``): the identified columns are a subset, the
*base columns*, chosen by a QR decomposition with column pivoting of the stacked regressor
(rank by ``rtol`` against its largest singular value, after each column is scaled to unit
norm); every other parameter keeps its *told* value (the controller's nominal model) and is
reported as not identified, and the base columns absorb what the others contribute. So the
identified model reproduces the torques of every trajectory the excitation spans, and its
parameters outside the base set are what the user already had, never a guess. Standard
errors are ordinary least squares's, ``σ̂² (Y_bᵀ Y_b)⁻¹`` with ``σ̂²`` the residual's variance
over ``N − p_b`` degrees of freedom.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg

from forcelab.robots.model import RobotModel

#: Pinocchio's order of a link's ten parameters (about the joint's origin, in its frame).
LINK_PARAMETERS = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


def parameter_names(robot, friction: bool = True) -> tuple[str, ...]:
    """``(link i's ten parameters for each joint, then b_i and fc_i for each joint)``."""
    m = robot.model
    names = [f"{m.names[j]}.{p}" for j in range(1, m.njoints) for p in LINK_PARAMETERS]
    if friction:
        names += [f"{m.names[j]}.b" for j in range(1, m.njoints)]
        names += [f"{m.names[j]}.fc" for j in range(1, m.njoints)]
    return tuple(names)


def parameters(robot, friction=None) -> np.ndarray:
    """The parameter vector of ``robot``'s model (and of a
    :class:`~forcelab.plants.JointFriction`, or zeros where ``friction`` is ``None``;
    ``friction=False``: no friction entries)."""
    m = robot.model
    theta = [np.asarray(m.inertias[j].toDynamicParameters(), float) for j in range(1, m.njoints)]
    if friction is not False:
        b, fc = ((friction.viscous, friction.coulomb) if friction is not None else (0.0, 0.0))
        theta += [np.full(robot.nq, float(b)), np.full(robot.nq, float(fc))]
    return np.concatenate(theta)


def regressor(robot, q, v, a, friction: bool = True) -> np.ndarray:
    """``(nq, 10 nq [+ 2 nq])``: Eq. (1)'s matrix at one sample (``sign 0 = 0``)."""
    m = robot.model
    Y = pin.computeJointTorqueRegressor(m, m.createData(), np.asarray(q, float),
                                        np.asarray(v, float), np.asarray(a, float))
    if not friction:
        return np.array(Y)
    v = np.asarray(v, float)
    return np.hstack([Y, np.diag(v), np.diag(np.sign(v))])


def stacked(robot, Q, V, A, friction: bool = True) -> np.ndarray:
    """Eq. (1)'s matrices of the samples ``Q, V, A`` (T, nq) stacked: (T nq, p), sample by
    sample (rows ``k nq .. k nq + nq − 1`` are sample ``k``'s joints)."""
    Q, V, A = (np.atleast_2d(np.asarray(x, float)) for x in (Q, V, A))
    if not (Q.shape == V.shape == A.shape and Q.shape[1] == robot.nq):
        raise ValueError(f"q, v and a must be (T, {robot.nq}) arrays of one shape, got "
                         f"{Q.shape}, {V.shape} and {A.shape}")
    m = robot.model
    data = m.createData()
    Ys = [np.array(pin.computeJointTorqueRegressor(m, data, q, v, a)) for q, v, a in zip(Q, V, A)]
    Y = np.vstack(Ys)
    if not friction:
        return Y
    n, T = robot.nq, Q.shape[0]
    F = np.zeros((T * n, 2 * n))
    rows = np.arange(T * n)
    F[rows, rows % n] = V.ravel()
    F[rows, n + rows % n] = np.sign(V.ravel())
    return np.hstack([Y, F])


def base_columns(Y: np.ndarray, rtol: float = 1e-9) -> np.ndarray:
    """The indices (ascending) of a largest set of linearly independent columns of ``Y``:
    QR with column pivoting of ``Y`` with each column scaled to unit norm, rank where
    ``|R_ii|`` falls below ``rtol · |R_00|``. A column whose norm is below ``rtol`` times the
    largest is zero (rounding: a parameter the torques cannot see but through the last bits
    of the regressor), never chosen."""
    norms = np.linalg.norm(Y, axis=0)
    live = np.flatnonzero(norms > rtol * norms.max()) if norms.size else norms.astype(int)
    if live.size == 0:
        return live
    _, R, piv = scipy.linalg.qr(Y[:, live] / norms[live], mode="economic", pivoting=True)
    d = np.abs(np.diag(R))
    rank = int(np.sum(d > rtol * d[0]))
    return np.sort(live[piv[:rank]])


def rotor_torques(robot, A) -> np.ndarray:
    """``diag(I_a) q̈`` of the samples ``A`` (T, nq) stacked as :func:`stacked`'s rows: the
    torques of the drives' reflected rotor inertia (Pinocchio's ``armature``). Our reading:
    it is a drive's datasheet value (rotor inertia × gear ratio²), told, not identified: it
    adds to the diagonal of ``M`` only and the regressor has no column for it, so Eq. (1) is
    fitted on the torques less it (zero on an arm without one)."""
    rotor = np.asarray(robot.model.armature, float)
    return (np.atleast_2d(np.asarray(A, float)) * rotor).reshape(-1)


def problem(robot, Q, V, A, tau, told, friction: bool = True):
    """``(Y, τ, θ_told)`` of Eq. (1) for a fit: the stacked regressor, the torques as one
    vector (less the told rotor inertia's, :func:`rotor_torques`) and the told parameters, checked (``ValueError`` for shapes that do not match or
    a sample that is not finite)."""
    Y = stacked(robot, Q, V, A, friction)
    tau = np.asarray(tau, float).reshape(-1)
    if tau.shape[0] == Y.shape[0]:
        tau = tau - rotor_torques(robot, A)
    told = np.asarray(told, float)
    if tau.shape[0] != Y.shape[0] or told.shape != (Y.shape[1],):
        raise ValueError(f"tau must be (T, {robot.nq}) like q and told ({Y.shape[1]},), got "
                         f"{np.shape(tau)} and {told.shape}")
    if not (np.all(np.isfinite(Y)) and np.all(np.isfinite(tau))):
        raise ValueError("the identification samples are not all finite")
    return Y, tau, told


@dataclass(frozen=True)
class InertialFit:
    """Eq. (1) fitted: ``theta`` (every parameter: identified where ``identified``, told
    elsewhere), ``stderr`` (0 where not identified), ``names``, the scaled base regressor's
    ``condition`` number, the residual's RMS [N m] and the samples' count."""

    theta: np.ndarray
    stderr: np.ndarray
    identified: np.ndarray
    names: tuple
    condition: float
    residual_rms: float
    samples: int

    def not_identified(self) -> tuple[str, ...]:
        """The parameters the data could not move: they keep their told values."""
        return tuple(n for n, ok in zip(self.names, self.identified) if not ok)


def fit(robot, Q, V, A, tau, told: np.ndarray, friction: bool = True,
        rtol: float = 1e-9) -> InertialFit:
    """Least squares of Eq. (1) on the samples ``Q, V, A`` and the measured torques ``tau``
    (T, nq), the parameters outside the base columns fixed at ``told``
    (:func:`parameters` of the controller's nominal model). ``ValueError`` for shapes that
    do not match or a non-finite sample."""
    Y, tau, told = problem(robot, Q, V, A, tau, told, friction)
    base = base_columns(Y, rtol)
    other = np.setdiff1d(np.arange(Y.shape[1]), base)
    theta, stderr, identified, r, cond = base_least_squares(Y, tau - Y[:, other] @ told[other],
                                                            base, told)
    return InertialFit(theta, stderr, identified, parameter_names(robot, friction), cond,
                       float(np.sqrt(np.mean(r * r))), int(np.atleast_2d(Q).shape[0]))


def base_least_squares(Y, y, base, fill):
    """``y ≈ Y[:, base] x`` by least squares on the columns scaled to unit norm:
    ``(θ, stderr, identified, residual, condition)``, ``θ`` the solution at ``base`` and
    ``fill`` elsewhere, its OLS standard errors (``σ̂² (Y_bᵀ Y_b)⁻¹``, ``σ̂²`` over
    ``N − p_b`` degrees of freedom; 0 elsewhere), the mask of ``base``, the residual and
    the scaled columns' condition number (Eqs. 1 and 4 of the identification modules)."""
    Yb = Y[:, base]
    scale = np.linalg.norm(Yb, axis=0)
    Ys = Yb / scale
    sol, *_ = np.linalg.lstsq(Ys, y, rcond=None)
    theta = np.array(fill, float)
    theta[base] = sol / scale
    r = y - Yb @ theta[base]
    sigma2 = float(r @ r) / max(Y.shape[0] - base.size, 1)
    cov = sigma2 * np.linalg.inv(Ys.T @ Ys) / np.outer(scale, scale)
    stderr = np.zeros_like(theta)
    stderr[base] = np.sqrt(np.maximum(np.diag(cov), 0.0))
    identified = np.zeros(theta.shape, bool)
    identified[base] = True
    sv = np.linalg.svd(Ys, compute_uv=False)
    return theta, stderr, identified, r, float(sv[0] / sv[-1])


def with_parameters(robot, theta: np.ndarray):
    """A copy of ``robot`` whose links carry the first ``10 nq`` entries of ``theta`` (an
    identified model for a controller: its geometry, limits and frames are ``robot``'s).
    ``ValueError`` where a link's mass is not > 0 (Pinocchio would accept it)."""
    model = copy.deepcopy(robot.model)
    for j in range(1, model.njoints):
        p = np.asarray(theta[10 * (j - 1): 10 * j], float)
        if not p[0] > 0.0:
            raise ValueError(f"link {model.names[j]!r}: identified mass {p[0]:.4g} kg is not "
                             "> 0")
        model.inertias[j] = pin.Inertia.FromDynamicParameters(p)
    return RobotModel(model, robot.ee_frame, robot.R_TW, robot.p_WT,
                      f"{robot.name} (identified)")
