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
tick), ``Ŵ_d`` with forward Euler. The sample time is given at construction or later to
:meth:`DisturbanceObserver.reset` (a controller passes its control period there).

Consequence (measured, ``docs/huang.md``): with ``Ŵ_d(0) = 0`` the observer first puts the
whole ``C x2 + G`` into ``f̂`` (which (27) uses), then law (30) moves it into ``Y_d Ŵ_d``,
which (27) does not use: the gravity compensation drains out of ``τ`` over tens of seconds.
This is the paper's structure (its proof, Eq. 67, has ``f̂ → f_dis`` once ``W̃_d = 0``),
not a sign slip. For the ``-improved`` variant (our addition) :meth:`model_torque` returns
``Y(x1, x2, x2, 0) Ŵ_d``, the DOB's learnt ``C x2 + G``, so the controller can keep it in
``τ`` (then ``f̂ + Y Ŵ_d`` is the DOB's whole estimate of ``f_dis + C x2 + G``, whatever
law (30) does to the split); ``W0`` starts ``Ŵ_d`` at the nominal model's parameters and
``leak_to_prior`` makes the σ-modification pull toward ``W0`` instead of 0.
"""

from __future__ import annotations

import numpy as np

from forcelab.validation import as_array, count, positive, positive_vector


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
    dt : float or None
        Control period [s]; ``None``: given later to :meth:`reset` (needed before a tick).
    W0 : array_like, optional
        ``Ŵ_d(0)`` (rows per joint), default 0 (faithful).
    leak_to_prior : bool
        σ-modification ``θ_d (Ŵ_d − W0)`` instead of ``θ_d Ŵ_d`` (our addition; False: Eq. 30).
    """

    def __init__(self, regressor, n_params: int, nq: int, gain, gamma, theta,
                 dt: float | None = None, W0=None, leak_to_prior: bool = False):
        self.regressor = regressor
        if not callable(regressor):   # ValueError: the contract's error
            raise ValueError(  # noqa: TRY004
                f"the disturbance observer's regressor must be a callable "
                f"(q, v, zeta, zetad, out) -> Y, got {type(regressor).__name__}")
        self.nq = nq = count(nq, "disturbance observer nq (joints)")
        self.m = n_params = count(n_params, "disturbance observer n_params")
        self.Kd = positive_vector(gain, nq, "disturbance observer gain K_d")
        self.gamma = positive_vector(gamma, nq, "observer adaptation gains gamma (Γ_d)")
        self.theta = positive_vector(theta, nq, "observer sigma-modification theta (θ_d)")
        self.W0 = np.zeros((nq, n_params)) if W0 is None else _matrix(W0, nq, n_params)
        self._prior = self.W0 if leak_to_prior else np.zeros((nq, n_params))
        self._Ym = np.empty((nq, n_params))
        self._Y = np.empty((nq, n_params))
        self._zero = np.zeros(nq)
        self.dt = self._a = None
        self.reset(dt)

    def reset(self, dt: float | None = None) -> None:
        """Re-initialise ``ẑ``, ``f̂`` and ``Ŵ_d = W0``; with ``dt`` [s], first (re)set the
        sample time and the lag it gives (``None`` keeps the current one)."""
        if dt is not None:
            self.dt = positive(dt, "disturbance observer sample time dt [s]")
            self._a = np.exp(-self.Kd * self.dt)
        self.W = self.W0.copy()
        self.z = None
        self.f_hat = np.zeros(self.nq)

    def estimate(self, v) -> np.ndarray:
        """``f̂ = ẑ − K_d x2`` at the current sample [N m]."""
        if self.z is None:          # start from f̂(0) = 0
            if self.dt is None:
                raise RuntimeError("DisturbanceObserver has no sample time: pass dt to reset()")
            self.z = self.Kd * v
        self.f_hat = self.z - self.Kd * v
        return self.f_hat

    def advance(self, q, v, tau, tau_e) -> None:
        """Integrate ``ẑ`` and ``Ŵ_d`` over the coming tick, ``τ`` and ``τ_e`` held."""
        Yd = -self.regressor(q, v, v, self._zero, self._Y)
        ydw = tau + tau_e + np.einsum("ij,ij->i", Yd, self.W)
        self.z = self._a * self.z + (1.0 - self._a) * (ydw + self.Kd * v)
        self.W -= self.dt * self.gamma[:, None] * (Yd * self.f_hat[:, None]
                                                   + self.theta[:, None] * (self.W - self._prior))

    def model_torque(self, q, v) -> np.ndarray:
        """``Y(x1, x2, x2, 0) Ŵ_d``: the DOB's learnt ``C x2 + G`` [N m] (our addition; the
        published control law (27) does not use it)."""
        Y = self.regressor(q, v, v, self._zero, self._Ym)
        return np.einsum("ij,ij->i", Y, self.W)


def _matrix(W, n, m) -> np.ndarray:
    W = as_array(W, "disturbance observer initial parameters W0")
    if W.size != n * m:
        raise ValueError(f"disturbance observer initial parameters W0 need {n}x{m} values, got "
                         f"shape {W.shape}")
    return W.reshape(n, m)
