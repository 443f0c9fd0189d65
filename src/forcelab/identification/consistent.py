"""The physically consistent fit of the arm's inertial parameters (issue 26, part 3).

Ordinary least squares of Eq. (1) (:mod:`forcelab.identification.inertial`) can return a
link that no body has: a negative mass, or an inertia that no distribution of positive mass
gives, once the torques are noisy or a parameter is weakly excited. A body's ten parameters
are physical exactly when its *pseudo-inertia* is positive semidefinite (Wensing, Kim &
Slotine, IEEE RA-L 3(1), 2018, Theorem 1)::

    J(θ_i) = [[½ tr(Ī) 𝟙 − Ī,  h ],          Ī: rotational inertia about the joint's origin
              [      hᵀ,        m ]]  ⪰ 0,    h = m c: first moment, m: mass

an LMI in ``θ_i``. The fit here minimises the torque residual of Eq. (1) over *every*
parameter (not only the base columns) subject to ``J(θ_i) ⪰ 0``, ``m_i ≥ m_min`` and
non-negative friction, plus a small pull towards the told model (``weight``, both terms
relative: the residual to ``‖τ‖²``, the pull to ``‖θ_told‖²``), which picks, among the parameter vectors that fit equally, the one
nearest to what the user told: the directions the torques cannot see end at the told values
wherever those are consistent, as in the unconstrained fit. Solved with cvxpy by the
portable solver routes of :mod:`forcelab.synthesis.solvers` (Clarabel first).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forcelab.identification.inertial import parameter_names, problem

#: The lightest mass the fit may give a link [kg] (a massless link makes ``M(q)`` singular).
MIN_MASS = 1e-4


def pseudo_inertia(p) -> np.ndarray:
    """``J(θ_i)``, (4, 4), of one link's ten parameters in Pinocchio's order (``m, mc_x,
    mc_y, mc_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz``, about the joint's origin)."""
    p = np.asarray(p, float)
    m, h = p[0], p[1:4]
    I = np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
    J = np.empty((4, 4))
    J[:3, :3] = 0.5 * np.trace(I) * np.eye(3) - I
    J[:3, 3] = J[3, :3] = h
    J[3, 3] = m
    return J


def is_physical(theta, n_links: int, tol: float = 1e-9) -> bool:
    """Every link's pseudo-inertia positive semidefinite (to ``tol`` of its scale) and its
    mass > 0."""
    for i in range(n_links):
        p = np.asarray(theta[10 * i: 10 * i + 10], float)
        J = pseudo_inertia(p)
        if not p[0] > 0.0 or np.linalg.eigvalsh(J)[0] < -tol * max(1.0, np.abs(J).max()):
            return False
    return True


@dataclass(frozen=True)
class ConsistentFit:
    """The constrained fit: ``theta`` (every parameter), ``names``, the residual's RMS [N m],
    the samples' count and the solver route that solved it."""

    theta: np.ndarray
    names: tuple
    residual_rms: float
    samples: int
    solver: str


def consistent_fit(robot, Q, V, A, tau, told, friction: bool = True,
                   weight: float = 1e-6) -> ConsistentFit:
    """The fit of the module's docstring on the samples ``Q, V, A`` and torques ``tau``
    (T, nq), ``told`` the controller's model (:func:`~forcelab.identification.parameters`).
    ``SolverFailure`` (:mod:`forcelab.synthesis.solvers`) if no route solves it."""
    import cvxpy as cp

    from forcelab.synthesis.solvers import solve

    Y, tau, told = problem(robot, Q, V, A, tau, told, friction)
    theta = cp.Variable(Y.shape[1])
    size = float(np.linalg.norm(tau)) or 1.0
    pull = float(np.linalg.norm(told)) or 1.0
    cost = (cp.sum_squares(Y @ theta - tau) / size**2
            + weight * cp.sum_squares(theta - told) / pull**2)
    cons = []
    n = robot.nq
    for i in range(n):
        p = theta[10 * i: 10 * i + 10]
        I = cp.bmat([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
        h = cp.reshape(p[1:4], (3, 1), order="F")
        J = cp.bmat([[0.5 * cp.trace(I) * np.eye(3) - I, h],
                     [h.T, cp.reshape(p[0], (1, 1), order="F")]])
        cons += [0.5 * (J + J.T) >> 0, p[0] >= MIN_MASS]
    if friction:
        cons.append(theta[10 * n:] >= 0.0)
    prob = cp.Problem(cp.Minimize(cost), cons)
    _, route = solve(prob, "physically consistent inertial fit")
    out = np.asarray(theta.value, float)
    r = Y @ out - tau
    return ConsistentFit(out, parameter_names(robot, friction), float(np.sqrt(np.mean(r * r))),
                         int(np.atleast_2d(Q).shape[0]), route.label)
