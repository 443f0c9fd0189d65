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
plain tracking: no admittance); ``use_dob=False`` sets ``f̂ = 0``. The probe (our addition,
``probe_amplitude > 0``, see :mod:`forcelab.studies.huang.scenarios`) adds a small known
:class:`Dither` to the desired trajectory so the stiffness observer has an excitation the
human does not cause; ``highpass_hz > 0`` band-selects the observer's signals.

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

Control period: ``Δt`` is not a gain. :meth:`AdaptiveAdmittance.reset` receives it (from
:func:`forcelab.simulate`) and sets up everything that depends on it there: the DOB's
ZOH-exact lag and its Euler step (28, 30), the stiffness observer's sampled law and its
band-selection filters (7–12), the reference update (13)–(18), the Bézier fit (21)–(22)
and the Euler step of law (29). The sampled-loop limits of the 25 Hz loop
(``K2 T_s / M_ii < 1``, ``ω_n T_s < 0.75``) need ``M`` at the task's working point, which
the controller is not given: the scenario builder checks them
(:mod:`forcelab.studies.huang.scenarios`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forcelab.config import NONNEG, POSITIVE, param
from forcelab.controllers.base import Controller
from forcelab.estimators import DisturbanceObserver, StiffnessObserver
from forcelab.references import BezierFit, ReferenceAdaptation
from forcelab.robots.regressors import N_PARAMS_PLANAR_2R, planar_2r_parameters, planar_2r_regressor
from forcelab.validation import positive, positive_vector


@dataclass(frozen=True)
class AdmittanceGains:
    """Gains and switches of :class:`AdaptiveAdmittance`; also the scenarios' ``controller``
    section (dotted keys ``controller.<field>``). Paper values where the paper gives them
    (§IV), otherwise chosen (``docs/huang.md``)."""

    K1: tuple = param((24.5, 30.6), "1/s", "backstepping gain K1, Eqs. (23)-(27) (paper)",
                      check=POSITIVE)
    K2: tuple = param((3.3, 2.1), "N m s/rad", "backstepping gain K2, Eq. (27) (paper)",
                      check=POSITIVE)
    Kd: tuple = param((1.2, 1.8), "1/s", "disturbance observer gain K_d, Eq. (28) (paper)",
                      check=POSITIVE)
    gamma: float = param(0.01, "", "Gamma_i, update law (29) (paper)", check=POSITIVE)
    gamma_d: float = param(0.04, "", "Gamma_di, update law (30) (paper)", check=POSITIVE)
    theta: float = param(0.5, "", "sigma-modification theta_i, law (29) (paper)", check=POSITIVE)
    theta_d: float = param(0.1, "", "sigma-modification theta_di, law (30) (paper)", check=POSITIVE)
    learning_gain: float = param(0.02, "s", "L of Eq. (13); chosen (L/dt well below 1)",
                                 check=POSITIVE)
    alpha: float = param(10.0, "1/m", "stiffness observer gain, Eq. (11); chosen", check=POSITIVE)
    sigma0: float = param(1000.0, "N/m", "initial stiffness estimate (a stiff, safe start)",
                          check=POSITIVE)
    observer_damping: float = param(10.0, "N s/m", "damping of the observer's force model, "
                                    "Eq. (7); chosen", check=NONNEG)
    k_c: tuple = param((2.0, 2.0), "rad", "position constraints |q_i| < k_c,i", check=POSITIVE)
    k_d: tuple = param((1.9, 1.9), "rad", "reference bound |x_r,i| <= k_d,i (Assumption 1)",
                       check=POSITIVE)
    adapt_reference: bool = param(True, "", "False: plain tracking of x_d (ablation)")
    use_dob: bool = param(True, "", "False: disturbance observer off (ablation)")
    probe_amplitude: float = param(0.0, "rad", "joint dither for the observer (0: faithful)",
                                   check=NONNEG)
    probe_frequencies: tuple = param((3.7, 4.3), "Hz", "dither frequency per joint", check=POSITIVE)
    highpass_hz: float = param(0.0, "Hz", "observer band selection (0: faithful)", check=NONNEG)
    dob_parameters_in_tau: bool = param(False, "", "tau also gets the DOB's learnt "
                                        "Y(x1,x2,x2,0) W_d (False: faithful, Eq. 27)")
    dob_nominal_init: bool = param(False, "", "W_d starts at and leaks toward the nominal "
                                   "model's parameters (False: faithful, W_d(0) = 0)")


class Dither:
    """Known joint dither ``p_i = a sin(2π f_i t)`` with its derivatives (the probe; our
    addition, not in the paper)."""

    def __init__(self, amplitude: float, freqs, size: int | None = None):
        self.a = positive(amplitude, "controller.probe_amplitude [rad]")
        self.w = 2.0 * np.pi * positive_vector(freqs, size, "controller.probe_frequencies [Hz]")

    def __call__(self, t):
        s, c = np.sin(self.w * t), np.cos(self.w * t)
        return self.a * s, self.a * self.w * c, -self.a * self.w**2 * s


class AdaptiveAdmittance(Controller):
    """Paper D's adaptive admittance controller (Eqs. 7–30) for a planar 2-joint exoskeleton.

    Parameters
    ----------
    robot : RobotModel
        Nominal model: used for kinematics (``fk``, ``J``) and, with ``dob_nominal_init``,
        for ``Ŵ_d(0)``; the dynamics are learnt.
    gains : AdmittanceGains
        ``K1, K2`` backstepping gains (diagonal, > 0; paper ``diag[24.5, 30.6]``,
        ``diag[3.3, 2.1]``); ``Kd`` DOB gain (> 0; paper ``diag[1.2, 1.8]``); ``gamma``,
        ``gamma_d`` = ``Γ_i, Γ_di`` (> 0; paper 0.01, 0.04); ``theta``, ``theta_d`` =
        σ-modification ``θ_i, θ_di`` (> 0; paper 0.5, 0.1); ``learning_gain`` = ``L`` of
        Eq. (13) [s]; ``alpha`` [1/m], ``sigma0`` [N/m] and ``observer_damping`` [N s/m] of the
        stiffness observer; ``k_c``, ``k_d`` [rad] with ``k_d < k_c`` (Assumption 1); the
        ablation switches ``adapt_reference``, ``use_dob``; our additions
        ``probe_amplitude`` / ``probe_frequencies`` (the :class:`Dither`, 0: off),
        ``highpass_hz`` (observer band selection, 0: off), ``dob_parameters_in_tau`` (add
        the DOB's learnt ``Y(x1, x2, x2, 0) Ŵ_d`` to ``τ``; False: Eq. 27) and
        ``dob_nominal_init`` (start ``Ŵ_d`` at the nominal model's parameters and leak
        toward them; needs ``dob_parameters_in_tau``; False: ``Ŵ_d(0) = 0``, as published).

    The control period ``Δt`` (the paper: 0.04 s, 25 Hz) is given to :meth:`reset`. The
    reference must give ``q`` (``qd``, ``qdd``: 0 where absent).
    """

    channels = ("encoder", "velocity", "force")
    diag_names = ("x_r1", "x_r2", "z1_1", "z1_2", "sigma_hat", "K_P1", "K_P2", "K_D1", "K_D2",
                  "f_hat1", "f_hat2", "tau_e1", "tau_e2", "constraint_margin", "violations",
                  "W_norm")

    def __init__(self, robot, gains: AdmittanceGains):
        super().__init__()
        if robot.nq != 2:
            raise ValueError(f"AdaptiveAdmittance implements the 2-joint exoskeleton; got nq = "
                             f"{robot.nq}")
        if not isinstance(gains, AdmittanceGains):   # ValueError: the contract's error
            raise ValueError(  # noqa: TRY004
                f"AdaptiveAdmittance takes an AdmittanceGains, got {type(gains).__name__}")
        g = gains
        n, m = 2, N_PARAMS_PLANAR_2R
        self.robot, self.nq, self.gains = robot, n, g
        self.K1 = positive_vector(g.K1, n, "backstepping gain K1")
        self.K2 = positive_vector(g.K2, n, "backstepping gain K2")
        self.gamma = positive_vector(g.gamma, n, "adaptation gains Gamma")
        self.theta = positive_vector(g.theta, n, "sigma-modification theta")
        self.k_c = positive_vector(g.k_c, n, "position constraint k_c [rad]")
        k_d = positive_vector(g.k_d, n, "reference bound k_d [rad]")
        if np.any(k_d >= self.k_c):
            raise ValueError(f"Assumption 1 needs k_d < k_c; got k_d = {k_d.tolist()}, "
                             f"k_c = {self.k_c.tolist()}")
        self.adapt_reference, self.use_dob = bool(g.adapt_reference), bool(g.use_dob)
        self.dob_parameters_in_tau = bool(g.dob_parameters_in_tau)
        self.dob_nominal_init = bool(g.dob_nominal_init)
        if self.dob_nominal_init and not self.dob_parameters_in_tau:
            raise ValueError("dob_nominal_init needs dob_parameters_in_tau: otherwise the "
                             "nominal C x2 + G sits in W_d, which the control law never uses")
        probe = positive(g.probe_amplitude, "controller.probe_amplitude [rad]", allow_zero=True)
        positive_vector(g.probe_frequencies, n, "controller.probe_frequencies [Hz]")
        self.probe = Dither(probe, g.probe_frequencies, n) if probe > 0 else None
        hp = positive(g.highpass_hz, "controller.highpass_hz [Hz]", allow_zero=True)
        # What the observers check again, named here by the gains' own fields:
        positive_vector(g.Kd, n, "disturbance observer gain Kd")
        positive_vector(g.gamma_d, n, "adaptation gains gamma_d")
        positive_vector(g.theta_d, n, "sigma-modification theta_d")
        positive(g.sigma0, "initial stiffness estimate sigma0 [N/m]")
        positive(g.observer_damping, "stiffness observer_damping [N s/m]", allow_zero=True)
        Wd0 = np.tile(planar_2r_parameters(robot), (n, 1)) if self.dob_nominal_init else None
        # The period-dependent parts are built without a period; reset(dt) gives it.
        self.dob = DisturbanceObserver(planar_2r_regressor, m, n, g.Kd, g.gamma_d, g.theta_d,
                                       None, W0=Wd0, leak_to_prior=self.dob_nominal_init)
        self.observer = StiffnessObserver(g.alpha, None, robot.task_dim, g.sigma0,
                                          damping=g.observer_damping,
                                          highpass_hz=hp if hp > 0 else None)
        self.adaptation = ReferenceAdaptation(n, None, g.learning_gain, k_d)
        self.bezier = BezierFit(n)
        self.W0 = np.zeros((n, m))                      # Ŵ(0) = 0: dynamics unknown
        self._Y = np.empty((n, m))
        self._zero = np.zeros(n)

    def reset(self, dt) -> None:
        """New run at control period ``dt`` [s]: sets up the DOB (28, 30), the stiffness
        observer (7–12, its filters), the reference update (13–18) and the Bézier fit
        (21–22) for ``dt``, and re-initialises ``Ŵ = 0`` and every state."""
        super().reset(dt)
        self.dob.reset(self.dt)
        self.observer.reset(self.dt)    # ValueError if highpass_hz is not below Nyquist
        self.adaptation.reset(None, self.dt)
        self.bezier.reset(None, None, self.dt)
        self.W = self.W0.copy()
        self._started = False
        self._violations = 0

    def _shaped_reference(self, t, q, v, q_d, qd_d, qdd_d, tau_e, K_P):
        if self.probe is not None:                     # x_d + the known dither
            p, pd, pdd = self.probe(t)
            q_d, qd_d, qdd_d = q_d + p, qd_d + pd, qdd_d + pdd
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
        q_d = ref.q                                    # x_d, ẋ_d, ẍ_d from the reference
        if q_d is None:
            raise ValueError("AdaptiveAdmittance needs a joint reference (Reference.q)")
        qd_d = self._zero if ref.qd is None else ref.qd
        qdd_d = self._zero if ref.qdd is None else ref.qdd
        J = self.robot.jacobian(q)
        tau_e = -(J.T @ meas.f)                        # human's torque on the joints
        y = self.robot.fk(q) - self.robot.fk(q_d)      # task-frame deviation from x_d
        yd = J @ v - self.robot.jacobian(q_d) @ qd_d
        sigma = self.observer.update(y, meas.f, yd)
        K_P = sigma * np.einsum("ij,ij->j", J, J)      # diag(Jᵀ σ̂ J)
        x_r, xd_r, xdd_r = self._shaped_reference(t, q, v, q_d, qd_d, qdd_d, tau_e, K_P)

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
