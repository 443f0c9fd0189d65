"""Adaptive admittance control of a robotic exoskeleton, Paper D (Huang, Li & Yang).

`huang-li-yang-admittance-exoskeleton.txt`, §III. One control tick (period ``Δt``):

1. Interaction: the wrist sensor measures ``f`` (force of the robot on the human, task
   frame); the human's force on the robot is ``F_x = −f`` and its joint torque
   ``τ_e = Jᵀ F_x`` (the paper's ``F_x = J^-T τ_e``).
2. Stiffness observer, Eqs. (7)–(12) (:class:`~forcelab.estimators.StiffnessObserver`), in
   the task frame on ``y = x − x_d``, giving the human's endpoint stiffness ``σ̂`` [N/m];
   its joint-space image ``K_P = diag(Jᵀ σ̂ J)`` is the admittance stiffness (§III-A, "K_P
   is got by the stiffness observer"), ``K_D = √2 √K_P``.
3. Reference shaping, Eqs. (13)–(18) (:class:`~forcelab.references.ReferenceAdaptation`),
   then the Bézier fit of Eqs. (21)–(22) (:class:`~forcelab.references.BezierFit`):
   ``x_r*, ẋ_r*, ẍ_r*``.
4. Backstepping, Eqs. (23)–(27): ``z1 = x1 − x_r*``, ``α1 = ẋ_r* − K1 z1``, ``z2 = x2 − α1``,
   ``α̇1 = ẍ_r* − K1 (x2 − ẋ_r*)``, and

       τ = −z1 − K2 z2 + Y(Z) Ŵ + f̂ − τ_e                                   (27)

   with ``Z = [x1, x2, α1, α̇1]``, ``Y`` the arm's regressor (Property 3, Eq. 31) and ``f̂``
   the disturbance observer (28) (:class:`~forcelab.estimators.DisturbanceObserver`).
5. Updating law (29), per joint ``i`` with σ-modification:
   ``Ŵ̇_i = −Γ_i (Y_i(Z)ᵀ z2_i + θ_i Ŵ_i)``; the sign makes ``z2ᵀ Y W̃`` cancel in
   ``V̇2*`` (Eq. 66, ``W̃ = Ŵ − W*``). Forward Euler at ``Δt``.
6. Position constraints ``|x1,i| < k_c,i``: checked every tick on the measured angles and
   logged (``diag/constraint_margin`` = ``min_i (k_c,i − |q_i|)``, ``diag/violations`` =
   running count of ticks with a violation). The method guarantees them only through
   Assumption 1 (``|x_r,i| ≤ k_d,i < k_c,i``, enforced by the adaptation) and bounded
   errors (Theorem 2); the controller adds no barrier.

Switches for the ablations: ``adapt_reference=False`` tracks ``x_d`` itself (``x_r* = x_d``,
plain tracking: no admittance); ``use_dob=False`` sets ``f̂ = 0``. ``probe`` (our addition,
see :mod:`forcelab.studies.huang.scenarios`) adds a small known dither to the desired trajectory
so the stiffness observer has an excitation the human does not cause.

Tracking switches (our addition, used by the ``-improved`` scenarios; off = as published).
As published the tracking error does not converge: law (29) with ``Γ = 0.01``, ``θ = 0.5``
learns almost nothing in a run (the leak time ``1/(Γθ)`` is 200 s and σ-modification
holds ``Ŵ`` near 0), so gravity is carried only by the DOB's ``f̂``, and law (30) then
moves it out of ``f̂`` into ``Ŵ_d``, which (27) does not use (``docs/huang.md``).

- ``dob_parameters_in_tau=True``: ``τ`` also gets ``Y(x1, x2, x2, 0) Ŵ_d``, the
  ``C x2 + G`` that law (30) moved out of ``f̂`` into ``Ŵ_d``; the control then uses the
  DOB's whole estimate ``f̂ + Y Ŵ_d`` of ``f_dis + C x2 + G``, which the split made by law
  (30) does not change, so what the DOB has learnt stays in the control.
- ``dob_nominal_init=True`` (needs the former): ``Ŵ_d(0)`` is the nominal model's base
  parameters (``planar_2r_parameters(robot)``) and law (30)'s σ-modification pulls toward
  them (``θ_d (Ŵ_d − Ŵ_d(0))``) instead of toward 0: the nominal ``C x2 + G`` is in ``τ``
  from the first tick, so the arm does not sag onto the subject at ``t = 0``.
  Not the same as starting ``Ŵ`` of law (29) at the nominal model: that adds the inertial
  feed-forward ``M α̇1 ∋ −M K1 q̇``, a velocity gain ``K1 T_s = 0.98`` per sample on top of
  ``K2``, and the 25 Hz loop diverges within 0.3 s (measured, Subject 1).
"""

from __future__ import annotations

import numpy as np

from forcelab.controllers.base import Controller
from forcelab.estimators import DisturbanceObserver, StiffnessObserver
from forcelab.references import BezierFit, ReferenceAdaptation
from forcelab.robots.regressors import N_PARAMS_PLANAR_2R, planar_2r_parameters, planar_2r_regressor
from forcelab.validation import positive, positive_vector


class AdaptiveAdmittance(Controller):
    """Paper D's adaptive admittance controller (Eqs. 7–30) for a planar 2-joint exoskeleton.

    Parameters
    ----------
    robot : RobotModel
        Nominal model: used only for kinematics (``fk``, ``J``); the dynamics are learnt.
    dt : float
        Control period ``Δt`` [s] (the paper: 0.04 s, 25 Hz).
    K1, K2 : array_like
        Backstepping gains (diagonal, > 0). Paper: ``diag[24.5, 30.6]``, ``diag[3.3, 2.1]``.
    Kd : array_like
        Disturbance-observer gain (> 0). Paper: ``diag[1.2, 1.8]``.
    gamma, gamma_d : array_like
        ``Γ_i``, ``Γ_di`` (> 0), one scalar per joint. Paper: 0.01, 0.04.
    theta, theta_d : array_like
        σ-modification ``θ_i``, ``θ_di`` (> 0). Paper: 0.5, 0.1.
    learning_gain : array_like
        ``L`` of Eq. (13) [s] (> 0). Chosen (not given).
    alpha, sigma0 : float
        Stiffness observer gain [1/m] and initial estimate [N/m]. Chosen.
    observer_damping : float
        Damping ``d`` of the observer's force model [N s/m] (≥ 0). Chosen.
    k_c, k_d : array_like
        Constraint ``|q_i| < k_c,i`` and reference bound ``k_d,i < k_c,i`` [rad].
    highpass_hz : float or None
        Band selection of the stiffness observer (None: faithful).
    probe : callable ``t -> (p, ṗ, p̈)`` or None
        Joint-space dither added to ``x_d`` (None: faithful).
    adapt_reference, use_dob : bool
        Ablation switches.
    dob_parameters_in_tau : bool
        Add the DOB's learnt ``Y(x1, x2, x2, 0) Ŵ_d`` to ``τ`` (our addition; False: Eq. 27).
    dob_nominal_init : bool
        Start ``Ŵ_d`` at the nominal model's parameters and leak toward them (our addition;
        needs ``dob_parameters_in_tau``; False: ``Ŵ_d(0) = 0``, as published).
    """

    diag_names = ("x_r1", "x_r2", "z1_1", "z1_2", "sigma_hat", "K_P1", "K_P2", "K_D1", "K_D2",
                  "f_hat1", "f_hat2", "tau_e1", "tau_e2", "constraint_margin", "violations",
                  "W_norm")

    def __init__(self, robot, dt, K1, K2, Kd, gamma, gamma_d, theta, theta_d, learning_gain,
                 alpha, sigma0, observer_damping, k_c, k_d, highpass_hz=None, probe=None,
                 adapt_reference=True, use_dob=True, dob_parameters_in_tau=False,
                 dob_nominal_init=False):
        super().__init__()
        if robot.nq != 2:
            raise ValueError(f"AdaptiveAdmittance implements the 2-joint exoskeleton; got nq = "
                             f"{robot.nq}")
        n, m = 2, N_PARAMS_PLANAR_2R
        self.robot, self.nq = robot, n
        self.dt = positive(dt, "control period dt [s]")
        self.K1 = positive_vector(K1, n, "backstepping gain K1")
        self.K2 = positive_vector(K2, n, "backstepping gain K2")
        self.gamma = positive_vector(gamma, n, "adaptation gains Gamma")
        self.theta = positive_vector(theta, n, "sigma-modification theta")
        self.k_c = positive_vector(k_c, n, "position constraint k_c [rad]")
        k_d = positive_vector(k_d, n, "reference bound k_d [rad]")
        if np.any(k_d >= self.k_c):
            raise ValueError(f"Assumption 1 needs k_d < k_c; got k_d = {k_d.tolist()}, "
                             f"k_c = {self.k_c.tolist()}")
        self.adapt_reference, self.use_dob, self.probe = bool(adapt_reference), bool(use_dob), probe
        self.dob_parameters_in_tau = bool(dob_parameters_in_tau)
        self.dob_nominal_init = bool(dob_nominal_init)
        if self.dob_nominal_init and not self.dob_parameters_in_tau:
            raise ValueError("dob_nominal_init needs dob_parameters_in_tau: otherwise the "
                             "nominal C x2 + G sits in W_d, which the control law never uses")
        Wd0 = np.tile(planar_2r_parameters(robot), (n, 1)) if self.dob_nominal_init else None
        self.dob = DisturbanceObserver(planar_2r_regressor, m, n, Kd, gamma_d, theta_d, dt,
                                       W0=Wd0, leak_to_prior=self.dob_nominal_init)
        self.observer = StiffnessObserver(alpha, dt, robot.task_dim, sigma0,
                                          damping=observer_damping, highpass_hz=highpass_hz)
        self.adaptation = ReferenceAdaptation(n, dt, learning_gain, k_d)
        self.bezier = BezierFit(n, dt)
        self.W0 = np.zeros((n, m))                      # Ŵ(0) = 0: dynamics unknown
        self._Y = np.empty((n, m))
        self._zero = np.zeros(n)
        self.reset(dt)

    def reset(self, dt) -> None:
        super().reset(dt)
        self.W = self.W0.copy()
        self.dob.reset()
        self.observer.reset()
        self._started = False
        self._violations = 0

    def _desired(self, t, ref):
        q_d, qd_d, qdd_d = ref.q, ref.qd, ref.qdd
        if self.probe is not None:
            p, pd, pdd = self.probe(t)
            q_d, qd_d, qdd_d = q_d + p, qd_d + pd, qdd_d + pdd
        return q_d, qd_d, qdd_d

    def _shaped_reference(self, t, q, v, ref, tau_e, K_P):
        q_d, qd_d, qdd_d = self._desired(t, ref)
        if not self.adapt_reference:
            return q_d, qd_d, qdd_d
        if not self._started:
            self.adaptation.reset(q_d)
            self.bezier.reset(q_d - self.dt * qd_d, q_d)
            self._started = True
        x_next = self.adaptation.update(q, v, q_d, qd_d, tau_e, K_P)
        return self.bezier.push(x_next)

    def step(self, t, meas, ref):
        q, v = meas.q, meas.v
        J = self.robot.jacobian(q)
        tau_e = -(J.T @ meas.f)                        # human's torque on the joints
        y = self.robot.fk(q) - self.robot.fk(ref.q)    # task-frame deviation from x_d
        yd = J @ v - self.robot.jacobian(ref.q) @ ref.qd
        sigma = self.observer.update(y, meas.f, yd)
        K_P = sigma * np.einsum("ij,ij->j", J, J)      # diag(Jᵀ σ̂ J)
        x_r, xd_r, xdd_r = self._shaped_reference(t, q, v, ref, tau_e, K_P)

        z1 = q - x_r
        alpha1 = xd_r - self.K1 * z1
        alpha1_d = xdd_r - self.K1 * (v - xd_r)
        z2 = v - alpha1
        Y = planar_2r_regressor(q, v, alpha1, alpha1_d, self._Y)
        f_hat = self.dob.estimate(v) if self.use_dob else self._zero
        tau = -z1 - self.K2 * z2 + np.einsum("ij,ij->i", Y, self.W) + f_hat - tau_e
        if self.use_dob and self.dob_parameters_in_tau:
            tau = tau + self.dob.model_torque(q, v)

        self.W -= self.dt * self.gamma[:, None] * (Y * z2[:, None] + self.theta[:, None] * self.W)
        if self.use_dob:
            self.dob.advance(q, v, tau, tau_e)
        margin = float(np.min(self.k_c - np.abs(q)))
        self._violations += margin <= 0.0
        self.diag = np.array([x_r[0], x_r[1], z1[0], z1[1], sigma, K_P[0], K_P[1],
                              np.sqrt(2.0 * K_P[0]), np.sqrt(2.0 * K_P[1]), f_hat[0], f_hat[1],
                              tau_e[0], tau_e[1], margin, float(self._violations),
                              float(np.linalg.norm(self.W))])
        return tau
