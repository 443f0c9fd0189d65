"""Linear-in-parameters regressors ``Y(q, q̇, ζ, ζ̇) W = M(q) ζ̇ + C(q, q̇) ζ + G(q)``.

Property 3 of `huang-li-yang-admittance-exoskeleton.txt` (Eq. 2, used in Eqs. 27, 31, 32).
For a planar two-revolute-joint arm in a vertical plane (angles from the world +x axis,
``q2`` relative, gravity −y), the base parameters are

    a1 = I1 + I2 + m1 lc1² + m2 (l1² + lc2²),  a2 = m2 l1 lc2,  a3 = I2 + m2 lc2²,
    a4 = g (m1 lc1 + m2 l1),                    a5 = g m2 lc2,

(``I_i`` about the centre of mass, axis normal to the plane), so that
``M11 = a1 + 2 a2 cos q2``, ``M12 = a3 + a2 cos q2``, ``M22 = a3``, the Christoffel ``C``
is built from ``h = −a2 sin q2``, and ``G = [a4 c1 + a5 c12, a5 c12]``.
"""

from __future__ import annotations

import math

import numpy as np

N_PARAMS_PLANAR_2R = 5


def planar_2r_regressor(q, v, zeta, zetad, out=None) -> np.ndarray:
    """``Y`` of shape (2, 5) with ``Y W = M ζ̇ + C(q, v) ζ + G`` (Christoffel ``C``)."""
    Y = np.empty((2, N_PARAMS_PLANAR_2R)) if out is None else out
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
    Y[0, 0] = zetad[0]
    Y[0, 1] = (2.0 * zetad[0] + zetad[1]) * c2 - s2 * (v[1] * zeta[0] + (v[0] + v[1]) * zeta[1])
    Y[0, 2] = zetad[1]
    Y[0, 3] = c1
    Y[0, 4] = c12
    Y[1, 0] = 0.0
    Y[1, 1] = zetad[0] * c2 + s2 * v[0] * zeta[0]
    Y[1, 2] = zetad[0] + zetad[1]
    Y[1, 3] = 0.0
    Y[1, 4] = c12
    return Y


def planar_2r_parameters(robot) -> np.ndarray:
    """The true base parameters ``W`` of a planar 2R :class:`RobotModel`, identified exactly.

    ``Y`` is linear in ``W``, so ``W`` is the least-squares solution over a few random
    states of ``Y W = inverse_dynamics``-style torques computed by the model itself
    (``M ζ̇ + C ζ + G``); the residual is at round-off level when the model is a planar 2R
    arm, which ``tests/test_huang_regressor.py`` checks.
    """
    if robot.nq != 2:
        raise ValueError(f"planar_2r_parameters needs a 2-joint arm, got nq = {robot.nq}")
    rng = np.random.default_rng(12345)
    rows, rhs = [], []
    for _ in range(12):
        q, v, z, zd = (rng.uniform(-2, 2, 2) for _ in range(4))
        rows.append(planar_2r_regressor(q, v, z, zd))
        rhs.append(robot.mass_matrix(q) @ zd + robot.coriolis_matrix(q, v) @ z + robot.gravity(q))
    W, *_ = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)
    return W
