"""Regressor-based disturbance observer of Paper D, Eq. (28) with ``Y_d`` of Eq. (32), law (30).

`huang-li-yang-admittance-exoskeleton.txt`, §III-B. The plant is Eq. (1),
``M q̈ + C q̇ + G + f_dis = τ + τ_e``. Our reading of Eq. (28)::

    f̂  = ẑ − K_d x2
    ẑ̇  = −K_d ẑ + K_d (Y_d(Z_d) Ŵ_d + K_d x2)

The OCR prints ``f̂̇ = ẑ + K_d x2`` and ``… − K_d x2``: the dot on ``f̂`` is spurious (ẑ is
the observer's auxiliary state, as in the standard nonlinear disturbance observer), and
the two signs of ``K_d x2`` are flipped together, chosen so that with ``M = I`` and
``Y_d Ŵ_d = τ + τ_e − C x2 − G`` one gets ``f̂̇ = K_d (f_dis − f̂)``: ``f̂ → f_dis`` and
``+f̂`` in the control (27) cancels it. With ``M ≠ I`` the observer lumps
``f_dis + (M − I) q̈`` and whatever of ``C x2 + G`` ``Ŵ_d`` has not learnt.

Eq. (32): ``Y_d(Z_d) W_d* = τ + τ_e − C(x1, x2) x2 − G(x1) − ε_d``, ``Z_d = [τ, x1, x2]``.
The applied torques enter with their known unit coefficient; the unknown part is linear
in the arm's base parameters, ``C x2 + G = Y(x1, x2, x2, 0) W``, so
``Y_d Ŵ_d = (τ + τ_e) − Y(x1, x2, x2, 0) Ŵ_d`` and the regressor of ``Ŵ_d`` is
``Y_d = −Y(x1, x2, x2, 0)``.

Update law (30), per joint ``i`` (its own parameter vector ``Ŵ_di``, σ-modification)::

    Ŵ̇_di = −Γ_di (Y_diᵀ f̂_i + θ_di Ŵ_di)

which moves ``Y Ŵ_d`` toward the torque the observer still attributes to ``f_dis``.
Sampled at the control rate: ``ẑ`` with a zero-order-hold-exact lag (input held over the
tick), ``Ŵ_d`` with forward Euler.
"""

from __future__ import annotations

import numpy as np

from forcelab.validation import positive, positive_vector


class DisturbanceObserver:
    """``f̂`` of Eq. (28) with the regressor ``Y_d`` of Eq. (32) and the update law (30).

    Parameters
    ----------
    regressor : callable ``(q, v, zeta, zetad, out) -> (n, m)``
        ``Y`` with ``Y W = M ζ̇ + C ζ + G`` (e.g. :func:`forcelab.robots.regressors.planar_2r_regressor`).
    n_params : int
        ``m``, the length of each joint's ``Ŵ_di``.
    nq : int
    gain : array_like
        ``K_d`` (diagonal, > 0) [1/s].
    gamma, theta : array_like
        ``Γ_di`` (> 0) and ``θ_di`` (> 0), one per joint.
    dt : float
        Control period [s].
    """

    def __init__(self, regressor, n_params: int, nq: int, gain, gamma, theta, dt: float):
        self.regressor = regressor
        self.nq, self.m = int(nq), int(n_params)
        self.Kd = positive_vector(gain, nq, "disturbance observer gain K_d")
        self.gamma = positive_vector(gamma, nq, "observer adaptation gains Gamma_d")
        self.theta = positive_vector(theta, nq, "observer sigma-modification theta_d")
        self.dt = positive(dt, "disturbance observer sample time [s]")
        self._a = np.exp(-self.Kd * self.dt)
        self._Y = np.empty((nq, n_params))
        self._zero = np.zeros(nq)
        self.reset()

    def reset(self) -> None:
        self.W = np.zeros((self.nq, self.m))
        self.z = None
        self.f_hat = np.zeros(self.nq)

    def estimate(self, v) -> np.ndarray:
        """``f̂ = ẑ − K_d x2`` at the current sample [N m]."""
        if self.z is None:          # start from f̂(0) = 0
            self.z = self.Kd * v
        self.f_hat = self.z - self.Kd * v
        return self.f_hat

    def advance(self, q, v, tau, tau_e) -> None:
        """Integrate ``ẑ`` and ``Ŵ_d`` over the coming tick, ``τ`` and ``τ_e`` held."""
        Yd = -self.regressor(q, v, v, self._zero, self._Y)
        ydw = tau + tau_e + np.einsum("ij,ij->i", Yd, self.W)
        self.z = self._a * self.z + (1.0 - self._a) * (ydw + self.Kd * v)
        self.W -= self.dt * self.gamma[:, None] * (Yd * self.f_hat[:, None]
                                                   + self.theta[:, None] * self.W)
