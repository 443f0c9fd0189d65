"""Generalized-momentum contact-force observer (full nominal model)."""

from __future__ import annotations

import numpy as np

from forcelab.estimators.contact_observer import ContactTorqueObserver
from forcelab.validation import positive_vector


class MomentumObserver(ContactTorqueObserver):
    """``τ̂_c`` from the generalized momentum ``p = M(q) q̇``, then ``F̂_c = J^{-T} τ̂_c``.

    For ``M q̈ + C q̇ + G = τ − τ_c`` (Paper A, Eq. (1)) and ``Ṁ = C + Cᵀ``,
    ``ṗ = τ + Cᵀ q̇ − G − τ_c``. The observer::

        τ̂_c = L (p(0) − p + ∫₀ᵗ (τ + Cᵀ q̇ − G − τ̂_c) dt)

    gives ``τ̂̇_c = L (τ_c − τ̂_c)`` with no acceleration (De Luca & Mattone, ICRA 2003). Unlike
    :class:`~forcelab.estimators.JointTorqueObserver` it uses the whole nominal ``M(q)``, so
    the inertial coupling between joints does not enter its error. Integrated by explicit
    Euler at the control rate. It is the measurable force signal that teaches the
    soft sensors of Paper A's improved variants (``docs/du-zhu.md``).

    Parameters
    ----------
    robot : RobotModel
        Nominal model; square task Jacobian.
    bandwidth : float or (nq,)
        ``L`` [1/s], > 0.
    """

    def __init__(self, robot, bandwidth=20.0):
        super().__init__(robot)
        self.L = positive_vector(bandwidth, robot.nq, "momentum observer bandwidth L [1/s]")
        self.reset()

    def reset(self, q0=None, v0=None) -> None:
        n = self.robot.nq
        self._tau = np.zeros(n)
        self.tau_c = np.zeros(n)
        self.f_est = np.zeros(self.robot.task_dim)
        self._w = np.zeros(n)
        self.ready = q0 is not None
        if self.ready:
            v0 = np.zeros(n) if v0 is None else np.asarray(v0, float)
            self._p0 = self.robot.mass_matrix(np.asarray(q0, float)) @ v0

    #: The update in one compiled call (False: the numpy form below, its reference).
    compiled = True

    def update(self, q, v, tau, dt: float, J=None) -> np.ndarray:
        r = self.robot
        if self.compiled:      # momentum_compiled.momentum_update: equal to rounding
            tau_c = np.empty(r.nq)
            _kernel()(self._w, np.asarray(tau, float), r.coriolis_matrix(q, v), v,
                      r.gravity(q), self.tau_c, dt, self.L, self._p0,
                      r.mass_matrix_upper(q), tau_c)
            self.tau_c = tau_c
            return self._to_task(q, J)
        self._w += dt * (tau + r.coriolis_matrix(q, v).T @ v - r.gravity(q) - self.tau_c)
        self.tau_c = self.L * (self._p0 - r.mass_matrix(q) @ v + self._w)
        return self._to_task(q, J)


_update = None  # forcelab.estimators.momentum_compiled.momentum_update, on first use


def _kernel():
    global _update
    if _update is None:
        from forcelab.estimators.momentum_compiled import momentum_update as _update
    return _update
