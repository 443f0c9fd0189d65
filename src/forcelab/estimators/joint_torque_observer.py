"""Nonlinear joint-torque (disturbance) observer of Paper A's reference [15], Appendix III."""

from __future__ import annotations

import numpy as np

from forcelab.estimators.contact_observer import ContactTorqueObserver
from forcelab.filters import FirstOrderLag
from forcelab.validation import positive_vector


class JointTorqueObserver(ContactTorqueObserver):
    """Per-joint observer of the contact torque ``τ_c``, then ``F̂_c = J^{-T} τ̂_c``.

    Paper: `du-zhu-soft-sensor-force-position.txt`, Appendix III, Eqs. (14)–(19). Joint
    ``i`` is the subsystem ``M_i0 q̈_i + n_i0 + h_i + τ_ci = τ_i`` (Eq. (16)) with nominal
    inertia ``M_i0`` and nominal ``n_i0 = (C_0 q̇ + G_0)_i``. The observer
    ``τ̂̇_c = l (τ_c − τ̂_c)`` needs ``q̈``; the auxiliary variable of Eq. (18),
    ``d = τ̂_c + b`` with ``b = l M_i0 q̇_i``, removes it::

        ḋ = −l d + l (τ − n_0 + b),     τ̂_c = d − b.

    Our reading: the printed Eq. (19) feeds ``τ_c`` into its own estimate and carries the
    opposite sign convention; we implement the standard nonlinear disturbance observer
    (Chen et al., IEEE T-IE 47(4), 2000) driven by the *commanded* torque ``τ`` of the last
    interval, with ``ĥ_i = 0`` (reference [15]'s estimate of ``h_i`` is not given). So the
    observer's error is the inertial coupling it cannot see: ``(M(q) − M_0) q̈`` plus its
    own first-order lag ``1/(1 + s/l)``. ``M_i0`` is the diagonal of the nominal ``M(q₀)``
    (chosen, constant, so that ``ḃ = l M_i0 q̈_i`` exactly). The ``d`` update is ZOH-exact
    (:class:`~forcelab.filters.FirstOrderLag`).

    Parameters
    ----------
    robot : RobotModel
        Nominal model (``C``, ``G``, ``M(q₀)`` diagonal, ``J``). Square task Jacobian.
    bandwidth : float or (nq,)
        ``l_i = 1/(a_i M_i0)`` [1/s], > 0.
    """

    def __init__(self, robot, bandwidth=20.0):
        super().__init__(robot)
        self.l = positive_vector(bandwidth, robot.nq, "observer bandwidth l [1/s]")
        self._lag = FirstOrderLag(self.l, robot.nq)
        self.m0 = np.ones(robot.nq)
        self.tau_c = np.zeros(robot.nq)
        self.f_est = np.zeros(robot.task_dim)

    def reset(self, q0=None, v0=None) -> None:
        """Fix ``M_0 = diag M(q₀)`` and start from ``τ̂_c = 0`` (no ``q0``: wait for
        :meth:`observe`)."""
        self._tau = np.zeros(self.robot.nq)
        self.ready = q0 is not None
        if q0 is None:
            return
        q0 = np.asarray(q0, float)
        v0 = np.zeros_like(q0) if v0 is None else np.asarray(v0, float)
        self.m0 = np.diag(self.robot.mass_matrix(q0)).copy()
        self._lag.reset(self.l * self.m0 * v0)  # d(0) = b(0): τ̂_c(0) = 0
        self.tau_c = np.zeros(self.robot.nq)
        self.f_est = np.zeros(self.robot.task_dim)

    def update(self, q, v, tau, dt: float, J=None) -> np.ndarray:
        """Advance by ``dt`` with the torque ``τ`` applied over it; returns ``F̂_c``."""
        r = self.robot
        b = self.l * self.m0 * v
        n0 = r.bias(q, v)
        self._lag.step(tau - n0 + b, dt)
        self.tau_c = self._lag.y - b
        return self._to_task(q, J)
