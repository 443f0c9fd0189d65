"""Rigid, bilateral holonomic constraints ``φ(q) = 0``, solved as Lagrange multipliers."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from forcelab.environments.base import Environment
from forcelab.validation import as_vector, count, finite, positive

_FD_STEP = 1e-6


@dataclass(frozen=True)
class PlaneSurface:
    """What ``φ`` is, for a physics engine: the end effector on the task-frame plane
    ``nᵀx = offset``, pressed along ``n`` (``φ = nᵀx − offset``, ``|n| = 1``)."""

    normal: tuple
    offset: float

    def __post_init__(self):
        n = as_vector(self.normal, None, "plane normal")
        if not np.linalg.norm(n) > 0:
            raise ValueError("plane normal must be non-zero")
        finite(self.offset, "plane offset [m]")


@dataclass(frozen=True)
class JointLock:
    """What ``φ`` is, for a physics engine: joint ``joint`` held at ``value`` [rad]."""

    joint: int
    value: float

    def __post_init__(self):
        count(self.joint, "locked joint index", minimum=0)
        finite(self.value, "locked joint value [rad]")


class HolonomicConstraint(Environment):
    """A bilateral rigid constraint ``φ(q) = 0`` with Baumgarte stabilisation.

    The plant solves the KKT system

    ``[[M, J_φᵀ], [J_φ, 0]] [a; λ] = [τ − C v − G; −J̇_φ v − 2α φ̇ − β² φ]``

    so that the constraint applies ``−J_φᵀ λ`` to the robot and ``λ`` is the force the robot
    exerts on the constraint, positive along ``∇φ`` (the logged ``f_contact``). With ``φ`` a
    distance [m], ``λ`` is in newtons. Paper B, Eqs. (16)–(18), writes the same dynamics as
    ``M q̈ + C q̇ + G = u + τ_c`` with ``τ_c = J_φᵀ f``, i.e. ``f = −λ`` in our sign.

    Parameters
    ----------
    phi : callable ``q -> (m,)``
        Constraint function.
    jacobian : callable ``q -> (m, nq)``, optional
        ``∂φ/∂q``; central finite differences of ``phi`` if omitted.
    jdot_v : callable ``(q, v) -> (m,)``, optional
        ``J̇_φ(q, v) v``; finite differences of ``jacobian`` along ``v`` if omitted.
    alpha, beta : float
        Baumgarte gains [1/s]: constraint drift obeys ``φ̈ + 2α φ̇ + β² φ = 0``.
    geometry : PlaneSurface or JointLock, optional
        The same constraint as a shape another engine can build (the MuJoCo plant needs it).
    """

    kind = "constraint"
    no_retraction = "a rigid bilateral constraint holds the end effector on it"
    #: ``(form, params, (phi, jacobian, jdot_v))`` where the constraint's functions are a
    #: closed form a compiled plant knows by name (:meth:`declare_closed_form`), else ``None``.
    closed_form = None

    def __init__(self, phi: Callable, jacobian: Callable | None = None,
                 jdot_v: Callable | None = None, alpha: float = 20.0, beta: float = 20.0,
                 name: str = "constraint", geometry=None):
        if not callable(phi):
            raise ValueError("phi must be a callable q -> constraint values")
        self.phi_fn = phi
        self.jac_fn = jacobian
        self.jdv_fn = jdot_v
        self.alpha = positive(alpha, "Baumgarte alpha", allow_zero=True)
        self.beta = positive(beta, "Baumgarte beta", allow_zero=True)
        self.name = name
        if geometry is not None and not isinstance(geometry, (PlaneSurface, JointLock)):
            raise ValueError("geometry must be a PlaneSurface or a JointLock")
        self.geometry = geometry

    def force_dim(self, robot) -> int:
        return int(np.atleast_1d(self.phi_fn(robot.neutral())).shape[0])

    def declare_closed_form(self, form: str, params) -> HolonomicConstraint:
        """Record that ``φ``, ``J_φ`` and ``J̇_φ v`` are the closed form ``form`` with
        ``params`` (floats), so that :mod:`forcelab.plants.serial_chain` can evaluate the
        same formulas in compiled code. The record names the three functions it describes:
        a constraint whose functions are later replaced is no longer that form
        (:meth:`closed_form_of`). Returns ``self``."""
        self.closed_form = (str(form), tuple(float(p) for p in params),
                            (self.phi_fn, self.jac_fn, self.jdv_fn))
        return self

    def closed_form_of(self):
        """``(form, params)`` where the constraint still has the functions its
        :meth:`declare_closed_form` described, else ``None``."""
        form = self.closed_form
        if form is None or any(a is not b for a, b in zip(
                form[2], (self.phi_fn, self.jac_fn, self.jdv_fn))):
            return None
        return form[0], form[1]

    def phi(self, q) -> np.ndarray:
        return np.atleast_1d(np.asarray(self.phi_fn(q), float))

    def jacobian(self, q) -> np.ndarray:
        if self.jac_fn is not None:
            return np.atleast_2d(np.asarray(self.jac_fn(q), float))
        n = q.shape[0]
        cols = []
        for i in range(n):
            dq = np.zeros(n)
            dq[i] = _FD_STEP
            cols.append((self.phi(q + dq) - self.phi(q - dq)) / (2 * _FD_STEP))
        return np.column_stack(cols)

    def jdot_v(self, q, v) -> np.ndarray:
        if self.jdv_fn is not None:
            return np.atleast_1d(np.asarray(self.jdv_fn(q, v), float))
        h = _FD_STEP
        return (self.jacobian(q + h * v) - self.jacobian(q - h * v)) @ v / (2 * h)

    def solve(self, M, rhs_tau, q, v):
        """Accelerations and multipliers of the KKT system; see the class docstring."""
        J = self.jacobian(q)
        phi = self.phi(q)
        m = J.shape[0]
        gamma = -self.jdot_v(q, v) - 2.0 * self.alpha * (J @ v) - self.beta**2 * phi
        n = M.shape[0]
        K = np.zeros((n + m, n + m))          # [[M, Jᵀ], [J, 0]], without np.block's checks
        K[:n, :n], K[:n, n:], K[n:, :n] = M, J.T, J
        sol = np.linalg.solve(K, np.concatenate([rhs_tau, gamma]))
        return sol[:-m], sol[-m:]

    @classmethod
    def plane(cls, robot, normal, offset: float, **kw) -> "HolonomicConstraint":
        """End effector held on the task-frame plane ``nᵀx = offset`` (rigid, bilateral)."""
        n = as_vector(normal, robot.task_dim, "plane normal")
        if not np.linalg.norm(n) > 0:
            raise ValueError("plane normal must be non-zero")
        n = n / np.linalg.norm(n)
        offset = finite(offset, "plane offset [m]")
        return cls(lambda q: np.array([n @ robot.fk(q) - offset]),
                   lambda q: (n @ robot.jacobian(q))[None, :],
                   lambda q, v: np.array([n @ robot.jacobian_dot_v(q, v)]), name="plane",
                   geometry=PlaneSurface(tuple(n), float(offset)), **kw)
