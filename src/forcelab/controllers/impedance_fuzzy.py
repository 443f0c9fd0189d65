"""Method 2 of Paper A: decentralized impedance inner loop / force outer loop with fuzzy
prediction and an adaptive-fuzzy force soft sensor (`du-zhu-soft-sensor-force-position.txt`,
§3.2, Eqs. (9)–(13))."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from forcelab.adaptive_laws import NORMALISED_EPS, fuzzy_gradient_step
from forcelab.approximators import APPENDIX_II_CENTRES, FuzzyBasis
from forcelab.config import NONNEG, POSITIVE, UNIT_OPEN, param, section
from forcelab.controllers.decentralized import (DecentralizedTaskController, MomentumTaught,
                                                TeacherGains)
from forcelab.controllers.decentralized import kernels as _compiled
from forcelab.estimators import FuzzyForceSoftSensor
from forcelab.filters import FirstOrderLag
from forcelab.robust_terms import switch
from forcelab.validation import choice, count, finite, positive, positive_fields


@dataclass(frozen=True)
class TargetImpedanceGains:
    """Gains of one Method-2 subsystem, Eqs. (9)–(13) (chosen; the paper gives none).

    The target impedance ``m_d, b_d, k_d`` of Eq. (10) gives the filter constants
    ``η = 1/m_d``, ``k = b_d/m_d``, ``λ = k_d/m_d``.

    ``m_d = 2`` kg (``ω_n = 20`` rad/s, ``ζ = 1``): the term ``M̂ ẍ_eq`` of Eq. (12-a) feeds
    the force error back with gain ``M̂/m_d``; with ``m_d`` below the arm's apparent mass
    (≈ 1.2 kg along the 3-DOF normal) and a lagging estimate the stiff contact oscillates
    (measured with ``m_d = 1``: a 0–7 N contact limit cycle on the 5000 N/m surface).
    """

    m_d: float = param(2.0, "kg", "target inertia, Eq. (10)", check=POSITIVE)
    b_d: float = param(80.0, "N s/m", "target damping, Eq. (10)", check=POSITIVE)
    k_d: float = param(800.0, "N/m", "target stiffness, Eq. (10)", check=POSITIVE)
    m: float = param(100.0, "N s/m", "m_j of Eq. (12-a)", check=POSITIVE)
    d_m: float = param(0.02, "", "bound d_m of Eq. (12-b)", check=NONNEG)
    d_c: float = param(0.02, "", "bound d_c of Eq. (12-b)", check=NONNEG)
    d_g: float = param(0.1, "N", "bound d_g of Eq. (12-b)", check=NONNEG)
    d_f: float = param(0.05, "N", "bound d_f of Eq. (12-b)", check=NONNEG)
    d_z: float = param(0.05, "N", "bound d_z of Eq. (12-b)", check=NONNEG)
    d_fc: float = param(0.1, "N", "bound d_fc of Eq. (12-b)", check=NONNEG)
    k_a: float = param(0.1, "", "k_ja of Eq. (12-c)", check=NONNEG)
    eta_m: float = param(20.0, "", "eta_j1 of Eq. (13)", check=POSITIVE)
    eta_c: float = param(20.0, "", "eta_j2 of Eq. (13)", check=POSITIVE)
    eta_g: float = param(400.0, "", "eta_j3 of Eq. (13)", check=POSITIVE)
    eta_z: float = param(100.0, "", "eta_j4 of Eq. (13)", check=POSITIVE)
    eta_f: float = param(100.0, "", "eta_j6 of Eq. (13)", check=POSITIVE)
    eps: float = param(0.0, "m/s", "boundary layer of sign (0: the paper's sign)", check=NONNEG)

    def validate(self) -> "TargetImpedanceGains":
        positive_fields(self, ("m_d", "b_d", "k_d", "m", "eta_m", "eta_c", "eta_g", "eta_z",
                               "eta_f"), "Method-2 gain")
        positive_fields(self, ("d_m", "d_c", "d_g", "d_f", "d_z", "d_fc", "k_a", "eps"),
                        "Method-2 gain", allow_zero=True)
        return self


@dataclass(frozen=True)
class OuterLoopGains:
    """§3.2.1's fuzzy-prediction outer loop and our ``F_p → x_r`` step (chosen)."""

    alpha: float = param(0.9, "", "softness coefficient alpha in [0, 1)", check=UNIT_OPEN)
    horizon: int = param(5, "", "prediction step i")
    beta: float = param(1.0, "", "correction coefficient beta_i", check=NONNEG)
    rate: float = param(20.0, "1/s", "omega of x_r-dot = rho omega (F_d - F_p)/k_d", check=POSITIVE)
    rho_min: float = param(0.5, "", "fuzzy scaling factor rho at small force error", check=POSITIVE)
    rho_max: float = param(1.5, "", "fuzzy scaling factor rho at large force error", check=POSITIVE)
    force_scale: float = param(2.0, "N", "force error mapped to the top membership centre",
                               check=POSITIVE)

    def validate(self) -> "OuterLoopGains":
        if not 0.0 <= finite(self.alpha, "softness coefficient alpha") < 1.0:
            raise ValueError(f"softness coefficient alpha must be in [0, 1), got {self.alpha}")
        count(self.horizon, "prediction horizon")
        positive(self.beta, "correction coefficient beta", allow_zero=True)
        positive(self.rate, "outer-loop rate")
        positive(self.rho_min, "rho_min")
        positive(self.rho_max, "rho_max")
        positive(self.force_scale, "outer-loop force_scale")
        if self.rho_max < self.rho_min:
            raise ValueError(f"rho_max ({self.rho_max}) must be >= rho_min ({self.rho_min})")
        return self


@dataclass(frozen=True)
class FuzzySensorGains:
    """The fuzzy force soft sensor of Eq. (13-e)."""

    eta: float = param(50.0, "", "eta_j5, Eq. (13-e)", check=POSITIVE)


@dataclass(frozen=True)
class ImpedanceFuzzyGains(TargetImpedanceGains):
    """Method 2: the subsystem gains, the outer loop's and the soft sensor's."""

    outer: OuterLoopGains = section(OuterLoopGains)
    soft_sensor: FuzzySensorGains = section(FuzzySensorGains)


@dataclass(frozen=True)
class ImpedanceFuzzyImprovedGains(ImpedanceFuzzyGains):
    """Method 2 improved: plus the momentum-residual teacher of the soft sensor."""

    teacher: TeacherGains = section(TeacherGains)


class FuzzyPredictionOuterLoop:
    """The force outer loop of §3.2.1: it produces the inner loop's reference ``x_r``.

    Paper steps, at sample ``k`` with prediction step ``i``:

    1. softened reference ``F_d(k+i) = αⁱ F̂_c + (1 − αⁱ) F_d``;
    2. prediction model ``b_d ẋ + k_d (x − x_r) = F_d − F_c``:
       ``F_c(k+i) = F_d(k+i) − b_d ẋ(k) − k_d [x(k) − x_r(k)]``;
    3. corrected prediction ``F_p(k+i) = F_c(k+i) + β_i [F̂_c − F_c(k)]``, where ``F_c(k)``
       is step 2 at ``i = 0`` (``F_d(k) = F̂_c``).

    Our design of the step the paper leaves open (its "fuzzy adjusting scaling factor"):
    the prediction model says a reference offset ``Δx_r`` changes the contact force by
    ``k_d Δx_r``, so the reference moves towards the force the prediction misses,
    ``ẋ_r = ρ ω (F_d − F_p) / k_d``, an integral force loop acting through ``x_r``. The
    scaling factor ``ρ`` is a fixed (non-adaptive) fuzzy system on ``|F_d − F̂_c|``: the
    Appendix II memberships over ``|e|/force_scale·2`` with consequents rising linearly from
    ``rho_min`` (small error: gentle, no overshoot at contact) to ``rho_max``. With
    ``β = 1``, ``F_d − F_p = αⁱ (F_d − F̂_c)``.
    """

    def __init__(self, gains: OuterLoopGains, k_d: float, b_d: float):
        self.g = gains.validate()
        self.k_d, self.b_d = k_d, b_d
        self.a_i = gains.alpha ** gains.horizon
        n_rules = len(APPENDIX_II_CENTRES)
        self.rho = FuzzyBasis(1, theta0=np.linspace(gains.rho_min, gains.rho_max, n_rules))
        self._z = np.zeros(1)
        self.x_r = 0.0
        self.xd_r = 0.0
        self.f_p = 0.0
        self._swing = None            # anti-windup bound of |x_r − x_r0| [m]
        self._x_r0 = 0.0

    def bound_force_integral(self, bound: float | None) -> None:
        """Anti-windup of the outer loop's force integral: ``x_r`` moves the contact force
        by ``k_d Δx_r`` (the prediction model), so ``|x_r − x_r0| ≤ bound / k_d`` keeps its
        term within ``±bound`` [N] (``None``: unbounded). The same clamping as
        :class:`~forcelab.filters.Integrator`'s, on this scalar state around its start."""
        self._swing = None if bound is None else bound / self.k_d

    def reset(self, x_r0: float) -> None:
        self.x_r, self.xd_r, self.f_p = float(x_r0), 0.0, 0.0
        self._x_r0 = self.x_r

    def step(self, dt: float, x: float, xdot: float, f_hat: float, f_d: float) -> float:
        g = self.g
        f_soft = self.a_i * f_hat + (1.0 - self.a_i) * f_d
        impedance = self.b_d * xdot + self.k_d * (x - self.x_r)
        f_c_ki = f_soft - impedance
        f_c_k = f_hat - impedance
        self.f_p = f_c_ki + g.beta * (f_hat - f_c_k)
        self._z[0] = 2.0 * abs(f_d - f_hat) / g.force_scale
        rho = self.rho.evaluate(self._z)
        self.xd_r = rho * g.rate * (f_d - self.f_p) / self.k_d
        self.x_r += dt * self.xd_r
        if self._swing is not None:
            self.x_r = min(max(self.x_r, self._x_r0 - self._swing), self._x_r0 + self._swing)
        return self.x_r


class ImpedanceSubsystem:
    """The local impedance controller of task direction ``j``: Eqs. (9)–(13).

    Errors ``e_p = x − x_ref`` (``x_ref = x_d`` in a motion direction, the outer loop's
    ``x_r`` in a force direction) and ``e_f = F̂_c − F_d`` (0 in a motion direction: the
    force terms vanish there). Filters ``μ̇ + kμ = η e_f``, ``ṗ + kp = λ e_p`` (ZOH-exact
    :class:`~forcelab.filters.FirstOrderLag`), ``σ = ė_p + p + μ``, ``ẋ_eq = ẋ_ref − p − μ``,
    ``ẍ_eq = ẍ_ref − ṗ − μ̇``. Control law Eq. (12-a)::

        F = F̂_c + Ĉ ẋ_eq + Ĝ + F̂_f + Ẑ + M̂ ẍ_eq − m σ + u_c + u_a

    with ``u_c`` Eq. (12-b) and ``u_a = −k_a |F⁻ − F_u| sign σ`` Eq. (12-c) (previous
    command ``F⁻``). Fuzzy systems (Appendix II memberships, normalised): ``M̂(x)``, ``Ĝ(x)``
    on 1 input; ``Ĉ(x, ẋ)``, ``F̂_f(x, ẋ)``, ``Ẑ(x, ẋ)`` on 2. Our readings: ``F̂_f``'s input
    ``t`` and ``Ẑ``'s inputs ``(X, Ẋ, Ẍ)`` (other directions' signals and accelerations,
    which would break decentralization and need ``ẍ``) are replaced by the local ``(x, ẋ)``.
    Adaptive laws Eq. (13) with the sign that makes ``V̇ ≤ −m σ²``:
    ``θ̂̇_m = −η₁ σ ξ_m ẍ_eq``, ``θ̂̇_c = −η₂ σ ξ_c ẋ_eq``, ``θ̂̇_{g,z,f} = −η σ ξ``, and the soft
    sensor's Eq. (13-e).
    """

    def __init__(self, mode: str, gains: TargetImpedanceGains, soft_sensor=None):
        self.mode = choice(mode, ("force", "motion"), "subsystem mode")
        self.force = self.mode == "force"
        if soft_sensor is not None and not self.force:
            raise ValueError("a force soft sensor belongs to a force-controlled direction only")
        self.g = g = gains.validate()
        self.sensor = soft_sensor
        self.eta, self.k, self.lam = 1.0 / g.m_d, g.b_d / g.m_d, g.k_d / g.m_d
        self._mu = FirstOrderLag(self.k, 1)
        self._p = FirstOrderLag(self.k, 1)
        self.M, self.G = FuzzyBasis(1), FuzzyBasis(1)
        self.C, self.Ff, self.Z = FuzzyBasis(2), FuzzyBasis(2), FuzzyBasis(2)
        self._z1, self._z2 = np.zeros(1), np.zeros(2)
        self.compiled = True      # one kernel a tick (False: the Python form, its reference)
        self._none = (np.zeros(0), np.zeros((0, 1)), np.zeros(0), np.zeros(0))  # no sensor
        self.reset()

    def reset(self) -> None:
        for a in (self._mu, self._p, self.M, self.G, self.C, self.Ff, self.Z):
            a.reset()
        if self.sensor is not None:
            self.sensor.reset()
        self.sigma = self.F = self.f_hat = 0.0
        self._args = self._c_dt = None   # the kernel's arrays and constants: formed again

    def step(self, dt, x, xdot, x_ref, xd_ref, xdd_ref, f_d, f_u, f_ext=None,
             f_teacher=None) -> float:
        """One tick; returns the direction's ``F``. Without an ``f_ext`` (Method 2's own
        soft sensor, or none) one compiled call
        (:func:`~forcelab.controllers.decentralized_compiled.subsystem_step`), bitwise
        the Python form below."""
        if self.compiled and f_ext is None:
            return self._step_compiled(dt, x, xdot, x_ref, xd_ref, xdd_ref, f_d, f_u,
                                       f_teacher)
        self._args = None        # the lags' states become new arrays below
        g = self.g
        e_p = x - x_ref
        if self.force:
            if self.sensor is not None:
                self.f_hat = self.sensor.estimate(e_p, xdot, abs(self.sigma))
            else:
                self.f_hat = 0.0 if f_ext is None else float(f_ext)
            e_f = self.f_hat - f_d
        else:
            e_f = 0.0
        mu, p = self._mu.y[0], self._p.y[0]
        mu_dot, p_dot = self.eta * e_f - self.k * mu, self.lam * e_p - self.k * p
        sigma = (xdot - xd_ref) + p + mu
        xd_eq, xdd_eq = xd_ref - p - mu, xdd_ref - p_dot - mu_dot
        z1, z2 = self._z1, self._z2
        z1[0], z2[0], z2[1] = x, x, xdot
        # the same memberships for M, G (ξ1) and for C, F_f, Z (ξ2): one compiled call each
        xi1, xi2 = self.M.xi, self.C.xi
        m_hat, c_hat = self.M.evaluate(z1), self.C.evaluate(z2)
        g_hat = self.G.output(xi1)
        ff_z = self.Ff.output(xi2) + self.Z.output(xi2)
        sw = switch(sigma, g.eps)
        u_c = -(g.d_m * abs(xdd_eq) + g.d_c * abs(xd_eq) + g.d_g + g.d_f + g.d_z + g.d_fc) * sw
        F = float(self.f_hat + c_hat * xd_eq + g_hat + ff_z + m_hat * xdd_eq - g.m * sigma
                  + u_c - g.k_a * abs(self.F - f_u) * sw)
        fuzzy_gradient_step(self.M, xi1, sigma, dt, g.eta_m, xdd_eq)
        fuzzy_gradient_step(self.C, xi2, sigma, dt, g.eta_c, xd_eq)
        fuzzy_gradient_step(self.G, xi1, sigma, dt, g.eta_g)
        fuzzy_gradient_step(self.Z, xi2, sigma, dt, g.eta_z)
        fuzzy_gradient_step(self.Ff, xi2, sigma, dt, g.eta_f)
        if self.sensor is not None:
            self.sensor.adapt(sigma, dt, f_teacher)
        self._mu.step_scalar(self.eta * e_f / self.k, dt)
        self._p.step_scalar(self.lam * e_p / self.k, dt)
        self.sigma, self.F = sigma, F
        return F

    def _constants(self, dt) -> np.ndarray:
        """:data:`~forcelab.controllers.decentralized_compiled.CONSTS` for period ``dt``
        (formed again when it changes)."""
        if dt != self._c_dt:
            g, s = self.g, self.sensor
            values = dict(
                (n, getattr(g, n)) for n in ("m", "d_m", "d_c", "d_g", "d_f", "d_z", "d_fc",
                                             "k_a", "eta_m", "eta_c", "eta_g", "eta_z",
                                             "eta_f", "eps"))
            values.update(eta=self.eta, k=self.k, lam=self.lam, a_mu=self._mu.factor(dt),
                          a_p=self._p.factor(dt), spread1=self.M.spread,
                          spread2=self.C.spread,
                          sensor_spread=0.0 if s is None else s.basis.spread,
                          sensor_eta=0.0 if s is None else s.eta,
                          sensor_eta_teacher=0.0 if s is None else s.eta_teacher,
                          normalised_eps=NORMALISED_EPS)
            self._c = np.array([values[n] for n in _compiled().CONSTS], float)
            self._c_dt = dt
        return self._c

    def _kernel_args(self, dt) -> tuple:
        """The kernel's arguments after ``σ⁻, F⁻``: the flags, constants and the arrays it
        reads and adapts in place (the same arrays until a reset)."""
        s = self.sensor
        sc, st, sxi, sz = self._none if s is None else (s.basis.centres, s.basis.theta,
                                                        s._xi, s._z)
        return (self.force, s is not None, self._constants(dt), self._mu.y, self._p.y,
                self.M.centres, self.C.centres, self.M.theta, self.G.theta, self.C.theta,
                self.Ff.theta, self.Z.theta, self.M.xi, self.C.xi, sc, st, sxi, sz)

    def _step_compiled(self, dt, x, xdot, x_ref, xd_ref, xdd_ref, f_d, f_u, f_teacher):
        if self._args is None or dt != self._c_dt:
            self._args = self._kernel_args(dt)
        F, sigma, f_hat = _compiled().subsystem_step(
            dt, x, xdot, x_ref, xd_ref, xdd_ref, f_d, f_u,
            math.nan if f_teacher is None else float(f_teacher), self.sigma, self.F,
            *self._args)
        if self.sensor is not None:
            self.sensor.value = f_hat
        self.f_hat, self.sigma, self.F = f_hat, sigma, F
        return F


class ImpedanceFuzzyForce(DecentralizedTaskController):
    """Method 2 of Paper A (§3.2): one :class:`ImpedanceSubsystem` per task direction and, for
    each force direction, a :class:`FuzzyPredictionOuterLoop` that sets its ``x_r``;
    ``τ = Jᵀ F``.

    Each subsystem reads only its own direction's ``x_j, ẋ_j``, references and
    ``F_uj = (J^{-T} τ_joint)_j``. The force direction's soft sensor is a
    :class:`~forcelab.estimators.FuzzyForceSoftSensor` (Eq. (13-e)).

    Parameters
    ----------
    robot : RobotModel
        Nominal model (``fk``, ``J`` only: the method is model-free).
    gains : ImpedanceFuzzyGains
        The subsystems' gains, the outer loop's (``gains.outer``) and the soft sensor's
        (``gains.soft_sensor``).
    force_axes : sequence of int, keyword-only
        Force-controlled task directions (each gets a soft sensor and an outer loop that
        sets its ``x_r``); the others are motion-controlled.
    """

    method = "Method 2"
    diag_per_axis = ("sigma", "f_hat", "x_r")

    def __init__(self, robot, gains: ImpedanceFuzzyGains = ImpedanceFuzzyGains(), *,
                 force_axes):
        super().__init__(robot, gains, force_axes=force_axes)

    def _subsystems(self, gains, force_axes):
        eta_t = self._eta_teacher(gains)
        self.outer = {j: FuzzyPredictionOuterLoop(gains.outer, gains.k_d, gains.b_d)
                      for j in force_axes}
        return [ImpedanceSubsystem("force" if j in force_axes else "motion", gains,
                                   FuzzyForceSoftSensor(gains.soft_sensor.eta, eta_teacher=eta_t)
                                   if j in force_axes else None)
                for j in range(self.robot.task_dim)]

    def bound_force_integrals(self, bound):
        """Every force direction's outer-loop ``x_r`` within ``±bound / k_d`` of its start
        (:meth:`FuzzyPredictionOuterLoop.bound_force_integral`)."""
        for loop in self.outer.values():
            loop.bound_force_integral(bound)

    def step(self, t, meas, ref):
        first = not self._ticked
        sig = self._signals(t, meas, ref)
        x, xdot, f_t = sig.x, sig.xdot, sig.f_teacher
        for j, sub in enumerate(self.subsystems):
            x_ref, v_ref, a_ref = ref.x[j], sig.xd_ref[j], sig.xdd_ref[j]
            if sub.force:
                loop = self.outer[j]
                if first:
                    loop.reset(x[j])  # start the reference where the arm is
                x_ref, v_ref, a_ref = loop.x_r, loop.xd_r, 0.0
            self.F[j] = sub.step(sig.dt, x[j], xdot[j], x_ref, v_ref, a_ref, sig.f_ref[j],
                                 sig.f_u[j], None, None if f_t is None else f_t[j])
            if sub.force:
                self.outer[j].step(sig.dt, x[j], xdot[j], sub.f_hat, sig.f_ref[j])
            self.f_est[j] = sub.f_hat
            self.diag[3 * j:3 * j + 3] = sub.sigma, sub.f_hat, x_ref
        return self._command(sig.J)


class ImpedanceFuzzyForceImproved(MomentumTaught, ImpedanceFuzzyForce):
    """Method 2 with a fuzzy soft sensor that learns the *force* (``du-zhu/method2-*-improved``).

    Why: Eq. (13-e) adapts ``F̂_c`` from ``σ`` alone, so ``F̂_c`` is one more feed-forward
    term and the outer loop of §3.2.1 integrates ``x_r`` until ``F̂_c = F_d`` whatever the
    real force (measured in ``docs/du-zhu.md``: the faithful Method 2 drives ``x_r`` into the
    wall). This variant keeps Eqs. (9)–(13) and adds to the soft sensor the supervised law
    ``θ̂̇ −= η_T (F̂_c − F_T) ξ/(ξᵀξ + ε)``, ``F_T`` the generalized-momentum residual
    (:class:`~forcelab.estimators.MomentumObserver`), as
    :class:`~forcelab.controllers.decentralized_hybrid.DecentralizedHybridRBFImproved` does.

    Parameters
    ----------
    robot : RobotModel
        As :class:`ImpedanceFuzzyForce`; also the nominal ``M(q)``, ``C``, ``g`` of the
        momentum residual.
    gains : ImpedanceFuzzyImprovedGains
        Plus ``gains.teacher`` (``eta_teacher`` ``η_T`` and the residual's ``bandwidth``
        ``L`` [1/s]).
    force_axes : sequence of int, keyword-only
        As :class:`ImpedanceFuzzyForce`.
    """

    def __init__(self, robot, gains: ImpedanceFuzzyImprovedGains = ImpedanceFuzzyImprovedGains(),
                 *, force_axes):
        self._init_teacher(robot, gains.teacher)
        super().__init__(robot, gains, force_axes=force_axes)
