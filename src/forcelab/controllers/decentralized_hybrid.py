"""Method 1 of Paper A: decentralized hybrid force/position control with an adaptive-RBF
force soft sensor (`du-zhu-soft-sensor-force-position.txt`, §3.1, Eqs. (4)–(6))."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from forcelab.adaptive_laws import NORMALISED_EPS, rbf_gradient_step
from forcelab.approximators import RBFNetwork
from forcelab.approximators.rbf import MIN_WIDTH
from forcelab.config import NONNEG, POSITIVE, param, section
from forcelab.controllers.decentralized import (DecentralizedTaskController, MomentumTaught,
                                                TeacherGains)
from forcelab.controllers.decentralized import kernels as _compiled
from forcelab.estimators import RBFForceSoftSensor
from forcelab.filters import Integrator
from forcelab.robust_terms import switch
from forcelab.validation import choice, positive, positive_fields


@dataclass(frozen=True)
class HybridGains:
    """Gains of one Method-1 subsystem, Eqs. (5)–(6) (all chosen: the paper gives none)."""

    k_p: float = param(20.0, "1/s", "position P gain of x_r-dot", check=POSITIVE)
    lam: float = param(100.0, "1/s^2", "position I gain of x_r-dot", check=POSITIVE)
    k_f: float = param(0.02, "m/(N s)", "force P gain", check=POSITIVE)
    gamma: float = param(0.5, "m/(N s^2)", "force I gain", check=POSITIVE)
    m: float = param(100.0, "N s/m", "m_j of Eq. (5-a)", check=POSITIVE)
    e_f: float = param(0.2, "N", "bound E_1f of Eq. (5-b)", check=NONNEG)
    e_h: float = param(0.2, "N", "bound E_1h of Eq. (5-b)", check=NONNEG)
    k_tau: float = param(0.1, "", "k_j-tau of Eq. (5-c)", check=NONNEG)
    eta_h: float = param(200.0, "", "eta_j2 of Eq. (6-b)", check=POSITIVE)
    eta_hc: float = param(0.5, "", "eta_j5 of Eq. (6-e)", check=NONNEG)
    eta_hb: float = param(0.5, "", "eta_j6 of Eq. (6-f)", check=NONNEG)
    eps: float = param(0.0, "m/s", "boundary layer of sign (0: the paper's sign)", check=NONNEG)

    def validate(self) -> "HybridGains":
        positive_fields(self, ("k_p", "lam", "k_f", "gamma", "m"), "Method-1 gain")
        positive_fields(self, ("e_f", "e_h", "k_tau", "eta_hc", "eta_hb", "eps"), "Method-1 gain",
                        allow_zero=True)
        positive(self.eta_h, "Method-1 learning rate eta_h")
        return self


@dataclass(frozen=True)
class RBFSensorGains:
    """The RBF force soft sensor of Appendix I and Eq. (6-a, c, d) (chosen values)."""

    n_hidden: int = param(5, "", "hidden nodes (Appendix I)")
    width: float = param(1.0, "", "initial Gaussian width b_j", check=POSITIVE)
    eta_w: float = param(50.0, "", "eta_j1, Eq. (6-a)", check=POSITIVE)
    eta_c: float = param(0.5, "", "eta_j3, Eq. (6-c)", check=NONNEG)
    eta_b: float = param(0.5, "", "eta_j4, Eq. (6-d)", check=NONNEG)

    def sensor(self, eta_teacher: float = 0.0) -> RBFForceSoftSensor:
        positive(self.width, "soft-sensor initial Gaussian width")
        return RBFForceSoftSensor(self.n_hidden, widths=self.width, eta_w=self.eta_w,
                                  eta_c=self.eta_c, eta_b=self.eta_b, eta_teacher=eta_teacher)


@dataclass(frozen=True)
class HybridRBFGains(HybridGains):
    """Method 1: the subsystem gains and the soft sensor's."""

    soft_sensor: RBFSensorGains = section(RBFSensorGains)


@dataclass(frozen=True)
class HybridRBFImprovedGains(HybridRBFGains):
    """Method 1 improved: plus the momentum-residual teacher of the soft sensor."""

    teacher: TeacherGains = section(TeacherGains)


class HybridSubsystem:
    """The local controller of task direction ``j``, Eq. (5), and its adaptive laws, Eq. (6).

    It reads only its own direction's signals — ``x_j, ẋ_j``, the references ``x_dj, ẋ_dj,
    F_dj`` — and the joint-torque sensor mapped to its direction, ``F_uj``. Hybrid split: in
    a *motion* direction the force terms vanish (``F̂_cj = 0``, no ``e_f``) and
    ``s = ė_p + k_p e_p + λ∫e_p``; in a *force* direction the position terms vanish and
    ``s = ẋ + k_f e_f + γ∫e_f`` with ``e_f = F̂_cj − F_dj`` (``ẋ_jr = −k_f e_f − γ∫e_f``,
    the desired position along the normal being a constant surface point). Then::

        F_j = F̂_cj + ĥ_j(|e_p|, s) − m s − (E_1f + E_1h) sign(s) − k_τ |F_j⁻ − F_uj| sign(s)

    where ``F_j⁻`` is the previous sample's command (it breaks the algebraic loop of Eq.
    (5-c)). ``ĥ_j = Ŵ_hᵀ ξ_h(|e_p|, s)`` is an RBF network (2 inputs) adapted by Eq. (6-b, e,
    f) with the sign ``−η s`` (see :mod:`forcelab.adaptive_laws`). In a force direction
    ``F̂_cj`` comes from the soft sensor (Method 1) or from outside (the observer baseline).

    Parameters
    ----------
    mode : {"force", "motion"}
    gains : HybridGains
    soft_sensor : RBFForceSoftSensor or None
        Force directions only; ``None`` when the estimate is supplied to :meth:`step`.
    h_network : RBFNetwork
        2 inputs, 1 output.
    """

    def __init__(self, mode: str, gains: HybridGains, soft_sensor=None, h_network=None):
        self.mode = choice(mode, ("force", "motion"), "subsystem mode")
        self.g = gains.validate()
        self.force = self.mode == "force"
        if soft_sensor is not None and not self.force:
            raise ValueError("a force soft sensor belongs to a force-controlled direction only")
        self.sensor = soft_sensor
        self.h = h_network if h_network is not None else RBFNetwork(2, 5, 1, widths=1.0)
        if (self.h.n, self.h.p) != (2, 1):
            raise ValueError(f"ĥ network must map 2 inputs (|e_p|, s) to 1 output, got "
                             f"{self.h.n} -> {self.h.p}")
        self._int = Integrator(1)
        self._zh = np.zeros(2)
        self.compiled = True      # one kernel a tick (False: the Python form, its reference)
        self.reset()

    def bound_force_integral(self, bound: float | None) -> None:
        """Anti-windup of a force direction: ``γ∫e_f`` enters ``F_j`` through ``−m s``, so
        ``|∫e_f| ≤ bound / (m γ)`` keeps its term within ``±bound`` [N] (the clamp of
        :class:`~forcelab.filters.Integrator`). A motion direction's ``∫e_p`` is not a
        force integral: left unbounded."""
        if self.force:
            self._int.set_limit(None if bound is None else bound / (self.g.m * self.g.gamma))
            self._args = None        # the kernel's copy of the bound

    def reset(self) -> None:
        self._int.reset()
        self.h.reset()
        if self.sensor is not None:
            self.sensor.reset()
        self.s = 0.0
        self.F = 0.0
        self.f_hat = 0.0
        self._args = self._c = None   # the kernel's arrays and constants: formed again

    def step(self, dt: float, x: float, xdot: float, x_d: float, xdot_d: float, f_d: float,
             f_u: float, f_ext: float | None = None, f_teacher: float | None = None) -> float:
        """The task-space command ``F_j`` [N] of this direction: one compiled call
        (:func:`~forcelab.controllers.decentralized_compiled.hybrid_step`), bitwise the
        Python form below."""
        if self.compiled:
            return self._step_compiled(dt, x, xdot, x_d, xdot_d, f_d, f_u, f_ext, f_teacher)
        self._args = None        # the integral's state becomes a new array below
        g = self.g
        e_p = x - x_d
        if self.force:
            if self.sensor is not None:
                self.f_hat = self.sensor.estimate(e_p, xdot, abs(self.s))
            else:
                self.f_hat = 0.0 if f_ext is None else float(f_ext)
            e_f = self.f_hat - f_d
            s = xdot + g.k_f * e_f + g.gamma * self._int.step_scalar(e_f, dt)
        else:
            s = (xdot - xdot_d) + g.k_p * e_p + g.lam * self._int.step_scalar(e_p, dt)
        z = self._zh
        z[0], z[1] = abs(e_p), s
        # ĥ = Ŵ_hᵀξ_h(z) before the step, and Eq. (6-b, e, f)'s step: one compiled call
        h_hat = rbf_gradient_step(self.h, z, float(s), dt, g.eta_h, g.eta_hc, g.eta_hb)
        sw = switch(s, g.eps)
        F = (self.f_hat + h_hat - g.m * s - (g.e_f + g.e_h) * sw
             - g.k_tau * abs(self.F - f_u) * sw)
        if self.sensor is not None:
            self.sensor.adapt(s, dt, f_teacher)
        self.s, self.F = s, F
        return F

    def _constants(self) -> np.ndarray:
        """:data:`~forcelab.controllers.decentralized_compiled.HYBRID_CONSTS`."""
        if self._c is None:
            g, sn = self.g, self.sensor
            values = {n: getattr(g, n) for n in ("k_p", "lam", "k_f", "gamma", "m", "e_f",
                                                   "e_h", "k_tau", "eta_h", "eta_hc",
                                                   "eta_hb", "eps")}
            values.update(min_width=MIN_WIDTH, normalised_eps=NORMALISED_EPS,
                          **{f"sensor_{n}": 0.0 if sn is None else getattr(sn, n)
                             for n in ("eta_w", "eta_c", "eta_b", "eta_teacher")})
            self._c = np.array([values[n] for n in _compiled().HYBRID_CONSTS], float)
        return self._c

    def _kernel_args(self) -> tuple:
        """The kernel's arguments after ``f_ext``: the constants, the integral and its bound,
        and the networks' arrays it reads and adapts in place (the same until a reset)."""
        sn, h, lim = self.sensor, self.h, self._int.limit
        net = h if sn is None else sn.net              # (unused arrays without a sensor)
        return (self._constants(), self._int.y, math.inf if lim is None else float(lim[0]),
                self._zh, h.centres, h.widths, h.weights, h.xi,
                self._zh if sn is None else sn._z, net.centres, net.widths, net.weights,
                h.xi if sn is None else sn._xi)

    def _step_compiled(self, dt, x, xdot, x_d, xdot_d, f_d, f_u, f_ext, f_teacher):
        if self._args is None:
            self._args = self._kernel_args()
        sn = self.sensor
        F, s, f_hat = _compiled().hybrid_step(
            dt, x, xdot, x_d, xdot_d, f_d, f_u,
            math.nan if f_teacher is None else float(f_teacher), self.s, self.F, self.force,
            sn is not None, 0.0 if f_ext is None else float(f_ext), *self._args)
        if sn is not None:
            sn.value = f_hat
        if self.force:
            self.f_hat = f_hat
        self.s, self.F = s, F
        return F


class DecentralizedHybrid(DecentralizedTaskController):
    """Method 1's composition: one :class:`HybridSubsystem` per task direction, ``τ = Jᵀ F``
    (see :mod:`forcelab.controllers.decentralized`). Subclasses supply the force estimate of
    the force directions: their own soft sensors (:meth:`_soft_sensor`) or an estimate from
    outside (:meth:`_external_estimates`); this class has neither (``F̂_cj = 0``).

    Parameters
    ----------
    robot : RobotModel
        Nominal model (only ``fk`` and ``J`` are used: Method 1 is model-free).
    gains : HybridGains
        The gains every direction's subsystem shares, Eqs. (5)–(6).
    force_axes : sequence of int, keyword-only
        Force-controlled task directions; the others are motion-controlled.
    """

    method = "Method 1"
    diag_per_axis = ("s", "f_hat")

    def __init__(self, robot, gains: HybridGains = HybridGains(), *, force_axes):
        super().__init__(robot, gains, force_axes=force_axes)

    def _soft_sensor(self, gains):
        """A factory of a force direction's soft sensor (``None``, this default: no own
        sensor; the force estimate comes from :meth:`_external_estimates`)."""

    def _subsystems(self, gains, force_axes):
        return make_subsystems(self.robot.task_dim, force_axes, gains,
                               self._soft_sensor(gains))

    def _external_estimates(self, t, meas, J, dt):
        """Per-direction force estimates supplied from outside (``None``: own soft sensors)."""
        return None

    def bound_force_integrals(self, bound):
        """Every force direction's ``γ∫e_f`` term within ``±bound`` [N]
        (:meth:`HybridSubsystem.bound_force_integral`)."""
        for sub in self.subsystems:
            sub.bound_force_integral(bound)

    def step(self, t, meas, ref):
        sig = self._signals(t, meas, ref)
        f_ext = self._external_estimates(t, meas, sig.J, sig.dt)
        f_t = sig.f_teacher
        for j, sub in enumerate(self.subsystems):
            self.F[j] = sub.step(sig.dt, sig.x[j], sig.xdot[j], ref.x[j], sig.xd_ref[j],
                                 sig.f_ref[j], sig.f_u[j], None if f_ext is None else f_ext[j],
                                 None if f_t is None else f_t[j])
            self.f_est[j] = sub.f_hat
            self.diag[2 * j], self.diag[2 * j + 1] = sub.s, sub.f_hat
        return self._command(sig.J)


def make_subsystems(task_dim, force_axes, gains: HybridGains, sensor_factory=None,
                    h_widths=1.0):
    """Subsystems for every direction; ``sensor_factory()`` builds a force direction's sensor."""
    subs = []
    for j in range(task_dim):
        force = j in force_axes
        sensor = sensor_factory() if (force and sensor_factory is not None) else None
        subs.append(HybridSubsystem("force" if force else "motion", gains, sensor,
                                    RBFNetwork(2, 5, 1, widths=h_widths)))
    return subs


class DecentralizedHybridRBF(DecentralizedHybrid):
    """Method 1 of Paper A (§3.1, Eqs. (4)–(6)): each force direction's ``F̂_cj`` is an
    :class:`~forcelab.estimators.RBFForceSoftSensor` (Appendix I), adapted from ``s_j``.

    Parameters
    ----------
    robot : RobotModel
        Nominal model (only ``fk`` and ``J`` are used: Method 1 is model-free).
    gains : HybridRBFGains
        The subsystems' gains and the soft sensor's (``gains.soft_sensor``).
    force_axes : sequence of int, keyword-only
        Force-controlled task directions; the others are motion-controlled.
    """

    def __init__(self, robot, gains: HybridRBFGains = HybridRBFGains(), *, force_axes):
        super().__init__(robot, gains, force_axes=force_axes)

    def _soft_sensor(self, gains):
        return lambda: gains.soft_sensor.sensor(self._eta_teacher(gains))

class DecentralizedHybridRBFImproved(MomentumTaught, DecentralizedHybridRBF):
    """Method 1 with a soft sensor that learns the *force* (``du-zhu/method1-*-improved``).

    Why: Eq. (6-a, c, d) adapt ``F̂_c`` from ``s`` alone. ``F̂_c`` and ``ĥ`` then share one
    error signal and only their sum is determined, so ``F̂_c`` converges to whatever makes
    ``s → 0`` and the force loop regulates ``F̂_c``, not the contact force (measured in
    ``docs/du-zhu.md``: the faithful Method 1 loses contact). This variant keeps every term of
    Eqs. (5)–(6) and adds to the soft sensor the supervised law
    ``Ŵ̇ −= η_T (F̂_c − F_T) ξ/(ξᵀξ + ε)`` (normalised gradient of ``½(F̂_c − F_T)²``), where
    ``F_T`` is the generalized-momentum residual of the joint-torque-controlled arm,
    :class:`~forcelab.estimators.MomentumObserver` (nominal model, commanded torque, no
    acceleration). The RBF network thus becomes a soft sensor of the contact force, taught by
    a measurable signal, as the paper intends it to be.

    Parameters
    ----------
    robot : RobotModel
        As :class:`DecentralizedHybridRBF`; also the nominal ``M(q)``, ``C``, ``g`` of the
        momentum residual.
    gains : HybridRBFImprovedGains
        Plus ``gains.teacher``: ``eta_teacher`` (``η_T`` > 0, the tracking bandwidth of the
        supervised term [1/s]) and ``bandwidth`` (``L`` of the momentum residual [1/s]).
    force_axes : sequence of int, keyword-only
        As :class:`DecentralizedHybridRBF`.
    """

    def __init__(self, robot, gains: HybridRBFImprovedGains = HybridRBFImprovedGains(), *,
                 force_axes):
        self._init_teacher(robot, gains.teacher)
        super().__init__(robot, gains, force_axes=force_axes)
