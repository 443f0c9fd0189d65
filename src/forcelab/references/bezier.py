"""Online cubic Bézier fitting of a discrete reference, Paper D Eqs. (21)–(22).

`huang-li-yang-admittance-exoskeleton.txt`, §III-B: the adaptation (13) yields discrete
points ``x_r(t_k)``; a cubic Bézier curve with 4 control points, Eq. (22)::

    x_p(u) = A0 (1−u)³ + 3 A1 u (1−u)² + 3 A2 u² (1−u) + A3 u³ = a0 + a1 u + a2 u² + a3 u³

gives a continuous ``x_r*`` with continuous first and second derivatives. The paper does
not say how the control points come from the discrete points. Our choice: each sampling
interval ``[t_k, t_{k+1}]`` is one Bézier segment whose control points are those of the
uniform cubic B-spline through the discrete points ``P_{k−1} … P_{k+2}``::

    A0 = (P_{k−1} + 4 P_k + P_{k+1})/6,  A1 = (2 P_k + P_{k+1})/3,
    A2 = (P_k + 2 P_{k+1})/3,            A3 = (P_k + 4 P_{k+1} + P_{k+2})/6

so consecutive segments join with equal value, slope and curvature (C²), as the paper
asks. ``u = (t − t_k)/Δt``; ``d/dt = (1/Δt) d/du``. At the knot ``t_k`` (where a 25 Hz
controller samples it) the value and both derivatives need only ``P_{k−1}, P_k, P_{k+1}``,
the last of which (13) has just produced: the fit is causal at the sampling instants.
"""

from __future__ import annotations

import numpy as np

from forcelab.validation import count, positive


def bezier_coefficients(A) -> np.ndarray:
    """Power-basis coefficients ``a0..a3`` of Eq. (22) from control points ``A0..A3`` (rows)."""
    A0, A1, A2, A3 = A
    return np.array([A0, 3.0 * (A1 - A0), 3.0 * (A0 - 2.0 * A1 + A2),
                     A3 - A0 + 3.0 * (A1 - A2)])


def bspline_control_points(P) -> np.ndarray:
    """Bézier control points ``A0..A3`` of the uniform cubic B-spline segment on ``P0..P3``."""
    P0, P1, P2, P3 = P
    return np.array([(P0 + 4.0 * P1 + P2) / 6.0, (2.0 * P1 + P2) / 3.0,
                     (P1 + 2.0 * P2) / 3.0, (P1 + 4.0 * P2 + P3) / 6.0])


def evaluate(a, u: float, dt: float):
    """Value and first two time derivatives of ``a0 + a1 u + a2 u² + a3 u³`` at ``u``."""
    a0, a1, a2, a3 = a
    x = a0 + u * (a1 + u * (a2 + u * a3))
    xd = (a1 + u * (2.0 * a2 + 3.0 * u * a3)) / dt
    xdd = (2.0 * a2 + 6.0 * u * a3) / dt**2
    return x, xd, xdd


class BezierFit:
    """Streams discrete points and returns ``(x_r*, ẋ_r*, ẍ_r*)`` at the latest knot.

    Parameters
    ----------
    size : int
        Dimension of the points.
    dt : float or None
        Spacing of the discrete points [s]; ``None``: given later to :meth:`reset` (needed
        before :meth:`push`; a controller passes its control period there).
    """

    def __init__(self, size: int, dt: float | None = None):
        self.size = count(size, "Bezier fit size")
        self.dt = None
        self.reset(None, None, dt)

    def reset(self, p_prev=None, p0=None, dt: float | None = None) -> None:
        """Start from two points: ``x_r(t_{−1})`` and ``x_r(t_0)`` (``None``: 0). With ``dt``
        [s], first (re)set the point spacing (``None`` keeps the current one)."""
        if dt is not None:
            self.dt = positive(dt, "Bezier fit point spacing dt [s]")
        zero = np.zeros(self.size)
        self._P = [zero if p_prev is None else np.asarray(p_prev, float).copy(),
                   zero.copy() if p0 is None else np.asarray(p0, float).copy()]

    def push(self, p):
        """Add ``x_r(t_{k+1})``; returns value, velocity and acceleration at ``t_k``."""
        P_km1, P_k = self._P
        p = np.asarray(p, float)
        # P_{k+2} does not affect the segment at u = 0; repeat P_{k+1} as a placeholder.
        a = bezier_coefficients(bspline_control_points((P_km1, P_k, p, p)))
        self._P = [P_k, p.copy()]
        return evaluate(a, 0.0, self.dt)
