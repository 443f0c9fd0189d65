"""Decentralised position/force control by non-fragile H∞ dynamic output feedback, Paper B.

`zhou-dong-li-nonfragile-hinf-torque-sensorless.txt`, §4, Eqs. (22)–(39); our reading of the
garbled equations is in ``docs/zhou.md``.

- :class:`NonFragileHinfGains`, :class:`NonFragileHinfHybridGains`: the controllers' gains,
  also the scenarios' ``controller`` config section.
- :class:`DOFDesign`: what the LMI synthesis gives the controller (``A_c..D_c``, ``Y, N``,
  the leak and the Eq. 40 perturbation).
- :class:`NonFragileHinfDecentralized`: the paper's controller; :class:`NonFragileHinfHybrid`:
  ours, its joint loop on the constraint's tangent with a force loop along ``J_φᵀ``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from forcelab.approximators import RBFBank
from forcelab.config import NONNEG, POSITIVE, param
from forcelab.controllers.base import Controller
from forcelab.estimators import HarmonicDriveTorqueEstimator
from forcelab.filters import Integrator
from forcelab.robots.model import RobotModel
from forcelab.small_linalg import solve_spd
from forcelab.synthesis.nonfragile_hinf import DOFGains, DOFSynthesis, GainPerturbation
from forcelab.transmissions.harmonic_drive import _TAN_CAP, HarmonicDrive, torque_from_torsion
from forcelab.validation import as_array, choice, count, finite, positive, positive_fields

#: :mod:`forcelab.controllers.nonfragile_hinf_compiled` once a controller is reset (a module
#: global, not an attribute: the controllers pickle).
_compiled = None


def _load_compiled():
    """Import the compiled kernels (numba) on first use, not with forcelab."""
    global _compiled
    if _compiled is None:
        from forcelab.controllers import nonfragile_hinf_compiled
        _compiled = nonfragile_hinf_compiled
    return _compiled


@dataclass(frozen=True)
class NonFragileHinfGains:
    """Gains of :class:`NonFragileHinfDecentralized`; also a scenario's ``controller`` config
    section (dotted keys ``controller.<field>``).

    The adaptation gains default to §5's values; ``g0``, ``g_min``, the RBF grids and the
    differentiation filter are ours (the paper gives none). ``force_gain = 0`` is the paper's
    controller (no force feedback).
    """

    eta_f: float = param(0.002, "", "Eq. (35) gain (§5)", check=NONNEG)
    eta_g: float = param(0.002, "", "Eq. (36) gain (§5)", check=NONNEG)
    eta_h: float = param(500.0, "", "Eq. (37) gain (§5)", check=NONNEG)
    lam: float = param(0.002, "", "Eq. (38) gain (§5)", check=NONNEG)
    g0: tuple = param((0.5, 2.0), "1/(kg m^2)", "nominal ĝ per joint module (chosen; the "
                      "paper's ĝ has no offset)", check=POSITIVE)
    g_min: float = param(0.1, "1/(kg m^2)", "lower bound of ĝ (projection, ours)", check=POSITIVE)
    rbf_per_axis: int = param(5, "", "RBF grid nodes per input")
    q_range: float = param(2.0, "rad", "input scale of the f̂, ĝ grids in q (chosen)",
                           check=POSITIVE)
    v_range: float = param(6.0, "rad/s", "input scale of the f̂ grid in q̇ (chosen)",
                           check=POSITIVE)
    e_range: float = param(0.05, "rad", "input scale of the ĥ grid in e (chosen)", check=POSITIVE)
    ed_range: float = param(0.5, "rad/s", "input scale of the ĥ grid in ė (chosen)", check=POSITIVE)
    velocity_bandwidth: float = param(300.0, "rad/s", "encoder differentiation filter",
                                      check=POSITIVE)
    force_gain: float = param(0.0, "1/s", "k_F of the improved force loop u += J_φᵀζ (ours; "
                              "0: the paper's controller, no force feedback)", check=NONNEG)


@dataclass(frozen=True)
class NonFragileHinfHybridGains(NonFragileHinfGains):
    """Gains of :class:`NonFragileHinfHybrid`: the parent's, a force loop that must be on,
    and the reading of Eq. (15) for the force estimate."""

    force_gain: float = param(100.0, "1/s", "k_F of the hybrid force loop along J_φᵀ (ours, "
                              "> 0)", check=POSITIVE)
    estimate: str = param("constrained", "", "λ̂ from torsion and the rigid 'constrained' "
                          "relation (no q̈), or 'inverse-dynamics' (measured q̈)")


@dataclass(frozen=True, eq=False)
class DOFDesign:
    """What the LMI synthesis (§4, Eqs. 40–56) hands the controller: designed, not tuned.

    Parameters
    ----------
    gains : DOFGains
        Nominal ``A_c, B_c, C_c, D_c`` of Eq. (39), acting on ``y = [σ1, σ2, e, ė]``.
    Y, N : (4, 4), (4, nc) arrays
        Blocks of the certificate ``P = [[Y, N], [Nᵀ, ·]]``, used by the adaptive laws.
    leak : float
        ``σ2`` leak [1/s] of the synthesis plant (:func:`~forcelab.studies.zhou.
        problem.zhou_augmented_plant`); the controller integrates ``σ2`` with the same leak.
    perturbation : GainPerturbation, optional
        ``L, M`` of Eq. (40); the loop runs ``A_c + L_a F M_a`` etc. with ``F = F·I``.
    perturbation_F : float
        That ``F`` (§5 simulates ``F = I``: 1).
    """

    gains: DOFGains
    Y: np.ndarray
    N: np.ndarray
    leak: float
    perturbation: GainPerturbation | None = None
    perturbation_F: float = 1.0

    def __post_init__(self):
        g = self.gains
        if not isinstance(g, DOFGains):
            raise ValueError(f"gains must be a DOFGains, got {type(g).__name__}")
        nc = g.Ac.shape[0]
        if g.Bc.shape != (nc, 4) or g.Dc.shape != (1, 4) or g.Cc.shape != (1, nc):
            raise ValueError("the DOF gains must act on the 4-dim output [σ1, σ2, e, ė] and give "
                             f"one command; got Bc {g.Bc.shape}, Cc {g.Cc.shape}, "
                             f"Dc {g.Dc.shape}")
        Y, N = as_array(self.Y, "certificate block Y"), as_array(self.N, "certificate block N")
        if Y.shape != (4, 4) or N.shape != (4, nc):
            raise ValueError(f"Y must be 4x4 and N 4x{nc}, got {Y.shape}, {N.shape}")
        object.__setattr__(self, "Y", Y)
        object.__setattr__(self, "N", N)
        object.__setattr__(self, "leak", positive(self.leak, "σ2 leak [1/s]"))
        if self.perturbation is not None and not isinstance(self.perturbation, GainPerturbation):
            raise ValueError("perturbation must be a GainPerturbation or None")
        object.__setattr__(self, "perturbation_F", finite(self.perturbation_F, "perturbation_F"))

    @classmethod
    def from_synthesis(cls, syn: DOFSynthesis, leak: float,
                       perturbation: GainPerturbation | None = None, perturbation_F: float = 1.0,
                       gains: DOFGains | None = None) -> DOFDesign:
        """The design of a :func:`~forcelab.synthesis.nonfragile_hinf_dof` result (``leak``
        that of its plant); ``gains`` replaces its ``A_c..D_c`` (e.g. the printed ones)."""
        if not isinstance(syn, DOFSynthesis):
            raise ValueError(f"syn must be a DOFSynthesis, got {type(syn).__name__}")
        return cls(syn.gains if gains is None else gains, syn.Y, syn.N, leak, perturbation,
                   perturbation_F)

    def loop_gains(self) -> DOFGains:
        """``A_Δ, B_Δ, C_Δ, D_Δ`` of Eq. (39): the nominal gains with ``F = F·I`` of Eq. (40)."""
        if self.perturbation is None:
            return self.gains
        F = self.perturbation_F * np.eye(1)
        return self.gains.perturbed(self.perturbation, F, F, F, F)


class NonFragileHinfDecentralized(Controller):
    """Per-joint non-fragile H∞ dynamic output feedback with RBF compensation, no torque sensor.

    For each joint ``i`` (one *subsystem*, Eq. 20, ``q̈_i = f_i + g_i(u_i + τ_ci) + h_i``):

    * Measurements: link encoder ``q_i`` (``meas.q``), motor encoder ``θ_m,i`` (``meas.aux``)
      and the previous motor command. The velocity is a filtered backward difference of the
      link encoder (no velocity sensor), the acceleration (for Eq. 15 only) another.
    * Augmented output ``y_i = [σ1, σ2, e, ė]``, ``e = q_i − q_id``, ``σ̇1 = −e``,
      ``σ̇2 = −leak·σ2 − ė`` (Eq. 21 in error coordinates, made stabilisable, see
      :func:`forcelab.studies.zhou.problem.zhou_augmented_plant`).
    * Eq. (39): ``ẋ_c = A_Δ x_c + B_Δ y``, ``v = C_Δ x_c + D_Δ y`` with
      ``A_Δ = A_c + L_a F M_a`` etc. (§5 simulates ``F = I``: ``DOFDesign.perturbation_F = 1``) and

      ``u_i = (q̈_id + v − f̂_i − ĥ_i − ω̂_i)/ĝ_i + τ_di``,  ``τ_d = J_φ(q)ᵀ λ_d``.

      Our reading of the garbled (39): the bracket holds ``f̂, ĥ, ω̂`` and the output feedback;
      the constraint-torque term is the *desired* one, so that ``e_τ = τ_c − τ_d`` (Eq. 42)
      enters through ``B`` as the disturbance of Eq. (43). We add ``q̈_id`` because the
      output feedback acts on tracking errors (the paper's acts on absolute outputs plus
      ``R y_d``).
    * Eqs. (22)–(30): ``f̂_i = Ŵ_fᵀΦ_f(q_i, q̇_i)``, ``ĝ_i = g0 + Ŵ_gᵀΦ_g(q_i)`` (kept
      ``≥ g_min``; the nominal ``g0`` is ours: the paper's ``ĝ`` starts from its weights and
      is divided by), ``ĥ_i = Ŵ_hᵀΦ_h(e_i, ė_i)`` (the paper's argument ``x_ie``; we use its
      tracking part), all with the shared :class:`~forcelab.approximators.RBFNetwork`.
    * Eqs. (35)–(38), with ``s_i = Bᵀ(Y ξ_i + N x_c)`` (``B = e₄``; the paper's
      "``YB x_i − NB x_ic``", signs from ``V = x_ieᵀ P x_ie``, ``P = [[Y, N], [Nᵀ, ·]]``):
      ``Ŵ̇_f = η_f s Φ_f``, ``Ŵ̇_g = η_g s Φ_g (u − τ̂_eq)``, ``Ŵ̇_h = η_h s Φ_h``,
      ``ω̂̇ = λ s``. ``u − τ̂_eq`` is the paper's ``u + τ_c`` in our sign, with the
      *estimated* constraint torque (Assumption 4).
    * Eqs. (13)–(15): ``τ̂_eq = τ̂_fe − τ̂_fo`` (our sign ``J_φᵀλ``), ``τ̂_fe`` from the
      torsion (:class:`~forcelab.estimators.HarmonicDriveTorqueEstimator`), ``τ̂_fo,i =
      (q̈_i − f̂_i − ĥ_i)/ĝ_i`` the free-space torque of the approximated subsystem model for
      the measured motion. ``f_est = (J_φ J_φᵀ)⁻¹ J_φ τ̂_eq``.

    The constraint (Assumption 2: known) and the nominal robot and drive are the
    controller's own objects, given at construction; the same gains and the same synthesis
    build it for both configurations. :meth:`reset` discretises Eq. (39) for the period.

    Parameters
    ----------
    robot : RobotModel
        The nominal arm; the decentralised loop uses only its size ``nq`` (one subsystem per
        joint, no model).
    gains : NonFragileHinfGains
        Adaptation gains ``η_f, η_g, η_h, λ`` (Eqs. 35–38), ``g0`` (scalar or one per joint,
        ``≥ g_min > 0``), the RBF grids, the differentiation filter and ``force_gain``
        ``k_F`` [1/s] of the *improved* force loop (0: the paper's controller, no force
        feedback): ``u += J_φᵀ ζ``, ``ζ̇ = k_F (λ_d − f_est)``. Not in the paper: its design
        treats ``e_τ`` as a disturbance only, which leaves a force error (``docs/zhou.md``).
    drive : HarmonicDrive, keyword-only
        Nominal drive parameters for the torque estimator (Eq. 14).
    design : DOFDesign, keyword-only
        The synthesised ``A_c..D_c``, ``Y, N``, the ``σ2`` leak and the Eq. (40)
        perturbation run in the loop.
    constraint : HolonomicConstraint, keyword-only
        The controller's own copy of the task constraint (``jacobian(q) -> (m, nq)``).
    free_space_torque : callable ``t -> (nq,)``, optional, keyword-only
        ``τ_fo`` of Eq. (15), e.g. a :class:`~forcelab.estimators.FreeSpaceTorqueTable`
        recorded in free space (the paper's literal reading). Default: the approximated
        subsystem model.
    """

    channels = ("encoder", "aux")

    def __init__(self, robot: RobotModel, gains: NonFragileHinfGains, *, drive: HarmonicDrive,
                 design: DOFDesign, constraint, free_space_torque=None):
        if not isinstance(robot, RobotModel):
            raise ValueError(f"robot must be the nominal RobotModel, got {type(robot).__name__}")
        if not isinstance(drive, HarmonicDrive):
            raise ValueError(f"drive must be the nominal HarmonicDrive, got {type(drive).__name__}")
        if not isinstance(gains, NonFragileHinfGains):
            raise ValueError(f"gains must be a NonFragileHinfGains, got {type(gains).__name__}")
        if not isinstance(design, DOFDesign):
            raise ValueError(f"design must be a DOFDesign, got {type(design).__name__}")
        if not callable(getattr(constraint, "jacobian", None)):
            raise ValueError("constraint must have a jacobian(q) -> J_phi (m, nq), got "
                             f"{type(constraint).__name__}")
        nq = robot.nq
        J = np.atleast_2d(constraint.jacobian(robot.neutral()))
        if J.ndim != 2 or J.shape[1] != nq:
            raise ValueError(f"constraint Jacobian has shape {J.shape}, robot nq={nq}")
        positive_fields(gains, ("eta_f", "eta_g", "eta_h", "lam", "force_gain"),
                        "NonFragileHinfGains", allow_zero=True)
        positive_fields(gains, ("velocity_bandwidth", "q_range", "v_range", "e_range",
                                "ed_range"), "NonFragileHinfGains")
        count(gains.rbf_per_axis, "NonFragileHinfGains rbf_per_axis")
        g0 = as_array(gains.g0, "NonFragileHinfGains g0")
        if g0.size not in (1, nq):
            raise ValueError(f"g0 needs 1 or nq={nq} entries, got {g0.tolist()}")
        g0 = np.broadcast_to(g0.reshape(-1), (nq,)).copy()
        finite(gains.g_min, "NonFragileHinfGains g_min")
        if not (0 < gains.g_min and np.all(g0 >= gains.g_min)):
            raise ValueError(f"need 0 < g_min <= g0, got g_min={gains.g_min}, g0={g0.tolist()}")
        if free_space_torque is not None and not callable(free_space_torque):
            raise ValueError("free_space_torque must be a callable t -> (nq,) torques")
        self.robot, self.drive, self.gains, self.design = robot, drive, gains, design
        self.constraint = constraint
        self.free_space_torque = free_space_torque
        self.nq = nq
        dof = design.loop_gains()               # Eq. (39) with the Eq. (40) perturbation
        self.nc = dof.Ac.shape[0]
        self._dof = dof
        self._Cc, self._Dc = dof.Cc[0], dof.Dc[0]
        self._sY, self._sN = design.Y[3].copy(), design.N[3].copy()   # s = e₄ᵀ(Y ξ + N x_c)
        self.eta = (float(gains.eta_f), float(gains.eta_g), float(gains.eta_h), float(gains.lam))
        self.g0, self.g_min, self.leak = g0, float(gains.g_min), design.leak
        self.force_gain = float(gains.force_gain)
        self._zeta_bound = None       # anti-windup of ζ [N] (bound_force_integrals)
        self.estimator = HarmonicDriveTorqueEstimator(drive)
        self._scale_f = np.array([gains.q_range, gains.v_range], float)
        self._scale_h = np.array([gains.e_range, gains.ed_range], float)
        self._scale_g = np.array([gains.q_range], float)
        # one network per joint and role, held as banks: f̂ of joint i is row i of net_fh, ĥ
        # row nq + i (the same 2-input grid), ĝ row i of net_g
        mk = lambda k, dim: RBFBank.grid(k, -np.ones(dim), np.ones(dim), gains.rbf_per_axis)
        self.net_fh, self.net_g = mk(2 * nq, 2), mk(nq, 1)
        self._Z_scale = np.repeat(np.vstack([self._scale_f, self._scale_h]), nq, axis=0)
        self._eta_fh = np.repeat([float(gains.eta_f), float(gains.eta_h)], nq)
        super().__init__()

    @property
    def diag_names(self) -> tuple:
        """``s``, ``ĝ``, ``ω̂``, ``τ̂_fe``, ``τ̂_eq``, ``τ_d`` per joint (``s1, s2, …``)."""
        return tuple(f"{k}{i + 1}" for k in ("s", "g_hat", "w_hat", "tau_fe_est", "tau_eq_est",
                                             "tau_d") for i in range(self.nq))

    def reset(self, dt) -> None:
        super().reset(dt)
        # ZOH discretisation of the controller state equation (exact for y held over dt) and
        # the encoder filter pole, both for this period.
        # The ZOH matrices are kept per period (the gains are fixed at construction): the
        # (nc+4)² ``expm`` costs about 10 ms, more than the rest of a run's set-up.
        nc, g = self.nc, self._dof
        zoh = self.__dict__.setdefault("_zoh", {})
        if self.dt not in zoh:
            big = np.zeros((nc + 4, nc + 4))
            big[:nc, :nc], big[:nc, nc:] = g.Ac, g.Bc
            E = expm(big * self.dt)
            zoh[self.dt] = (E[:nc, :nc], E[:nc, nc:])
        self._Phi, self._Gam = zoh[self.dt]
        # [v, s, x_c⁺] = x_c K_x + y K_y per joint (rows): Eq. (39) and s of Eqs. (35)–(38)
        self._Kx = np.column_stack([self._Cc, self._sN, self._Phi.T])
        self._Ky = np.column_stack([self._Dc, self._sY, self._Gam.T])
        self._vel_a = np.exp(-self.gains.velocity_bandwidth * self.dt)
        n = self.nq
        self.xc = np.zeros((n, self.nc))
        self.sig = np.zeros((n, 2))
        self._Y = np.empty((n, 4))             # the joints' y = [σ1, σ2, e, ė], one per row
        self._Z, self._s2 = np.empty((2 * n, 2)), np.empty(2 * n)
        self.w_hat = np.zeros(n)
        for net in (self.net_fh, self.net_g):
            net.reset()
        self.q_prev = None
        self.vel = np.zeros(n)
        self.acc = np.zeros(n)
        self.u_prev = np.zeros(n)
        self.f_est = None
        self.tau_fe = np.zeros(n)
        self.zeta = None
        # The compiled tick (numba, imported here: not when forcelab is) and its constants.
        _load_compiled()
        eta = self.eta
        self._consts = np.array([self._vel_a, self.dt, *self.estimator.params, _TAN_CAP,
                                 eta[1], eta[3], self.g_min, self.leak, self._scale_g[0]], float)
        self._q_prev_buf = np.zeros(n)
        self._no_rec = np.zeros(n)
        self._diag_rows = None
        # Paper B's two constraints by their declared closed form, compiled (the constraint's
        # own functions otherwise: any other constraint, or one whose functions changed)
        form = getattr(self.constraint, "closed_form_of", lambda: None)()
        self._constraint_form, self._zeros_v = None, np.zeros(n)
        if form is not None and form[0] in _compiled.CONSTRAINT_KINDS and n == 2:
            self._constraint_form = (_compiled.CONSTRAINT_KINDS[form[0]],
                                     np.array(form[1], float))

    def bound_force_integrals(self, bound):
        """Anti-windup of the force loop's ``ζ = k_F ∫(λ_d − λ̂) dt`` [N] (the force term of
        ``u += J_φᵀ ζ``): ``|ζ| ≤ bound`` per constraint, :class:`~forcelab.filters.Integrator`'s
        clamp (``None``: unbounded)."""
        self._zeta_bound = bound
        if getattr(self, "_zeta", None) is not None:
            self._zeta.set_limit(bound)

    def _start_zeta(self, size: int) -> np.ndarray:
        """The force integral ``ζ`` at 0. It integrates ``λ_d − λ̂`` with the step
        ``dt·k_F`` (``ζ + (dt k_F)(λ_d − λ̂)``, the same floating-point operations as the
        unclamped update)."""
        self._zeta = Integrator(size, self._zeta_bound)
        return self._zeta.y

    def _estimate_velocity(self, q):
        if self.q_prev is None:
            self.q_prev = q.copy()
        a = self._vel_a
        v_new = a * self.vel + (1 - a) * (q - self.q_prev) / self.dt
        self.acc = a * self.acc + (1 - a) * (v_new - self.vel) / self.dt
        self.vel = v_new
        self.q_prev = q.copy()
        return self.vel

    def _constraint_jacobian(self, meas):
        form = self._constraint_form
        if form is not None:                       # compiled: see _constraint_terms
            return _compiled.constraint_terms(form[0], form[1], meas.q, self._zeros_v)[0]
        return np.atleast_2d(self.constraint.jacobian(meas.q))

    def _constraint_terms(self, q, v):
        """``J_φ(q)`` (m, nq) and ``J̇_φ v`` (m,) of the controller's own constraint: Paper B's
        plane and cylinder by the compiled closed form
        (:func:`~forcelab.controllers.nonfragile_hinf_compiled.constraint_terms`, the
        operations of ``environments/zhou_constraints.py``'s functions), any other by its
        functions."""
        form = self._constraint_form
        if form is not None:
            return _compiled.constraint_terms(form[0], form[1], q, v)
        return np.atleast_2d(self.constraint.jacobian(q)), self.constraint.jdot_v(q, v)

    def _joint_loop(self, t, meas, ref, tau_d):
        """Eqs. (13)–(15), (22)–(39) per joint: the command ``u`` and ``τ̂_eq`` (Eq. 15), by
        the compiled kernel :func:`~forcelab.controllers.nonfragile_hinf_compiled.joint_loop`
        (one call a tick; :meth:`_joint_loop_numpy` is the same law in numpy, equal to
        rounding: ``tests/test_nonfragile_hinf_compiled.py``)."""
        rec = None if self.free_space_torque is None else self.free_space_torque(t)
        first = self.q_prev is None
        fh, g = self.net_fh, self.net_g
        out = _compiled.joint_loop(
            meas.q, meas.aux, self.u_prev, ref.q, ref.qd, ref.qdd, tau_d,
            self._no_rec if rec is None else np.asarray(rec, float), rec is not None, first,
            self._q_prev_buf, self.vel, self.acc, self.xc, self.sig, self.w_hat,
            fh.weights, fh.centres, fh.widths, g.weights, g.centres, g.widths,
            self._Kx, self._Ky, self._Z_scale, self._eta_fh, self.g0, self._consts)
        self.q_prev = self._q_prev_buf
        self.tau_fe = out[3]
        self._diag_rows = out[:6]                  # s, ĝ, ω̂, τ̂_fe, τ̂_eq, τ_d: the diag
        self._diag_joint = (out[0], out[1], out[3], out[4], out[5])
        return out[6], out[4]

    def _joint_loop_numpy(self, t, meas, ref, tau_d):
        """Eqs. (13)–(15), (22)–(39) per joint: the command ``u`` and ``τ̂_eq`` (Eq. 15); the
        numpy form of :meth:`_joint_loop` (kept as its reference).

        Each joint is its own subsystem, computed for all joints at once: joint ``i`` is row
        ``i`` of ``y`` (Eq. 39's input), of ``x_c`` and of the RBF banks (its own networks,
        Eqs. 22–30, adapted with its own ``s_i``, Eqs. 35–38)."""
        q = meas.q
        qd = self._estimate_velocity(q)
        tau_fe = self.estimator.joint_torque(q, meas.aux, self.u_prev)   # Eq. (14)
        tau_fo_rec = None if self.free_space_torque is None else self.free_space_torque(t)
        _, eta_g, _, lam = self.eta                  # η_f, η_h: per bank row, self._eta_fh
        dt = self.dt
        # y_i = [σ1, σ2, e, ė] as row i of Y (Eq. 21 in error coordinates)
        Y = self._Y
        Y[:, :2] = self.sig
        e = np.subtract(q, ref.q, out=Y[:, 2])
        ed = np.subtract(qd, ref.qd, out=Y[:, 3])
        # The linear maps of (x_c, y), one product for every joint: Eq. (39)'s output
        # v = C_Δ x_c + D_Δ y, the adaptive laws' s = e₄ᵀ(Y ξ + N x_c) (Eqs. 35–38) and the
        # ZOH state update x_c⁺ = Φ x_c + Γ y (columns 0, 1 and 2: of the product).
        lin = self.xc @ self._Kx + Y @ self._Ky
        v, s_all = lin[:, 0], lin[:, 1]
        # RBF inputs scaled to the grids: rows 0..n-1 (q_i, q̇_i) of f̂, rows n..2n-1 (e_i, ė_i)
        # of ĥ (one bank: the two grids are the same); ĝ's q_i
        n = self.nq
        Z = self._Z
        Z[:n, 0], Z[:n, 1], Z[n:, 0], Z[n:, 1] = q, qd, e, ed
        Z /= self._Z_scale
        Zg = q[:, None] / self._scale_g
        # Eqs. (22)–(30): f̂_i = Ŵ_fᵀΦ_f(q_i, q̇_i), ĝ_i = g0 + Ŵ_gᵀΦ_g(q_i),
        # ĥ_i = Ŵ_hᵀΦ_h(e_i, ė_i), joint i's networks being rows of the banks
        Pfh, Pg = self.net_fh.basis(Z), self.net_g.basis(Zg)
        fh_hat = self.net_fh.outputs(Pfh)[:, 0]
        f_hat, h_hat = fh_hat[:n], fh_hat[n:]
        g_hat = np.maximum(self.g0 + self.net_g.outputs(Pg)[:, 0], self.g_min)
        u = (ref.qdd + v - f_hat - h_hat - self.w_hat) / g_hat + tau_d
        # Eq. (15) with the approximated subsystem model for the free-space torque.
        tau_fo = (self.acc - f_hat - h_hat) / g_hat if tau_fo_rec is None else tau_fo_rec
        tau_eq = tau_fe - tau_fo
        # Adaptive laws (35)–(37), explicit Euler: Ŵ̇_f = η_f s Φ_f, Ŵ̇_h = η_h s Φ_h (rows of
        # the f̂/ĥ bank, η per row), Ŵ̇_g = η_g s Φ_g (u − τ̂_eq), every joint with its own s_i
        s2 = self._s2
        s2[:n] = s2[n:] = s_all
        self.net_fh.integrate(dt, (self._eta_fh * s2)[:, None] * Pfh)
        self.net_g.integrate(dt, eta_g * s_all[:, None] * Pg * (self.u_prev - tau_eq)[:, None])
        self.w_hat += dt * lam * s_all             # Eq. (38)
        # Controller and integrator states (ZOH / Euler).
        self.xc = lin[:, 2:]
        self.sig[:, 0] += dt * (-e)
        self.sig[:, 1] += dt * (-self.leak * self.sig[:, 1] - ed)
        self.tau_fe = tau_fe
        self._diag_rows = None
        self._diag_joint = (s_all, g_hat, tau_fe, tau_eq, tau_d)
        return u, tau_eq

    def step(self, t, meas, ref):
        J = self._constraint_jacobian(meas)
        lam_d = np.zeros(J.shape[0]) if ref.f is None else ref.f
        u, tau_eq = self._joint_loop(t, meas, ref, J.T @ lam_d)
        # (J_φ J_φᵀ)⁻¹ J_φ τ̂_eq, Cholesky, compiled (numpy: solve_spd(J @ J.T, J @ tau_eq))
        self.f_est = _checked(_compiled.projected_force(J, tau_eq), "f_est")
        if self.force_gain:
            if self.zeta is None:
                self.zeta = self._start_zeta(J.shape[0])
            u = u + J.T @ self.zeta
            self.zeta = self._zeta.step(lam_d - self.f_est, self.dt * self.force_gain)
        self.u_prev = u
        self._publish_diag()
        return u

    def _publish_diag(self):
        if self._diag_rows is not None:            # the compiled tick's rows, in diag order
            self.diag = self._diag_rows.reshape(-1)
            return
        s_all, g_all, tau_fe, tau_eq, tau_d = self._diag_joint
        self.diag = np.concatenate([s_all, g_all, self.w_hat, tau_fe, tau_eq, tau_d])


def _checked(result, what):
    """The value of a compiled solve, or ``numpy.linalg.LinAlgError`` where a matrix that
    must be positive definite is not (``solve_spd``'s error)."""
    x, info = result
    if info:
        raise np.linalg.LinAlgError(f"{what}: matrix not positive definite (leading minor "
                                    f"{info})")
    return x


def _f64(a):
    return np.asarray(a, dtype=float)


def constraint_multiplier(M, b, J, jdv, tau):
    """The rigid constraint's multiplier ``λ = Λ_l (J M⁻¹(τ − b) + J̇ q̇)``, ``Λ_l⁻¹ = J M⁻¹ Jᵀ``
    (from ``J q̈ + J̇ q̇ = 0`` with ``M q̈ = τ − b − Jᵀλ``): the constrained reading of Paper B's
    Eq. (15) (``zhou-dong-li-nonfragile-hinf-torque-sensorless.txt``), by two Cholesky solves and no inverse. Shared by
    :class:`NonFragileHinfHybrid` and the estimation harness's torsion estimator, so both give
    the same bits. Compiled (:func:`~forcelab.controllers.nonfragile_hinf_compiled.
    constraint_multiplier`, one call in place of a dozen numpy ones);
    :func:`_constraint_multiplier_numpy` is the same law in numpy, equal to rounding."""
    return _checked(_load_compiled().constraint_multiplier(
        _f64(M), _f64(b), np.atleast_2d(_f64(J)), _f64(jdv), _f64(tau)), "constraint_multiplier")


def _constraint_multiplier_numpy(M, b, J, jdv, tau):
    """:func:`constraint_multiplier` in numpy (the reference of the compiled form)."""
    MiJt = solve_spd(M, J.T)                           # M⁻¹J_φᵀ
    return solve_spd(J @ MiJt, MiJt.T @ (tau - b) + jdv)


def tangent_split(u_pos, M_e, h_e, J, jdv, force):
    """The hybrid split of :class:`NonFragileHinfHybrid` (ours, ``docs/zhou.md`` §7):

    ``u = (I − A) u_pos + A h_e − J_φᵀ Λ J̇_φq̇ + J_φᵀ f``, ``A = J_φᵀ Λ J_φ M_e⁻¹``,
    ``Λ = (J_φ M_e⁻¹ J_φᵀ)⁻¹``, ``f = λ_d + ζ``.

    Computed as ``u = u_pos + J_φᵀ (Λ [(M_e⁻¹J_φᵀ)ᵀ(h_e − u_pos) − J̇_φq̇] + f)``: the three
    ``Λ``-terms together, one Cholesky solve with ``Λ⁻¹`` and one with ``M_e`` (``M_e``
    symmetric), no inverse; equal to the form above to rounding
    (``tests/test_lean_controllers.py``). Compiled
    (:func:`~forcelab.controllers.nonfragile_hinf_compiled.tangent_split`);
    :func:`_tangent_split_numpy` is the same law in numpy."""
    return _checked(_load_compiled().tangent_split(
        _f64(u_pos), _f64(M_e), _f64(h_e), np.atleast_2d(_f64(J)), _f64(jdv), _f64(force)),
        "tangent_split")


def _tangent_split_numpy(u_pos, M_e, h_e, J, jdv, force):
    """:func:`tangent_split` in numpy (the reference of the compiled form)."""
    MiJt = solve_spd(M_e, J.T)                     # M_e⁻¹J_φᵀ
    lam_terms = solve_spd(J @ MiJt, MiJt.T @ (h_e - u_pos) - jdv)
    return u_pos + J.T @ (lam_terms + force)


class NonFragileHinfHybrid(NonFragileHinfDecentralized):
    """Ours: Paper B's joint loop on the constraint's tangent, a force loop along ``J_φᵀ``.

    Why (``docs/zhou.md`` §7): in rigid contact ``λ − λ_d`` *is* the normal component of the
    joint loop's command and of the model residual, and Paper B's design (Eq. 43) only
    attenuates ``e_τ``; a force integral added on top (``-force-improved``) must fight the
    whole joint loop along the normal through an estimate that is only as good as ``τ_fo``.
    Here the two are split, as in hybrid position/force control:

    * Joint loop: the parent's Eqs. (22)–(39) with ``τ_d = 0``, giving ``u_pos``.
    * Split with the rigid equivalent of the harmonic-drive arm, ``M_e = M(q) + δ²J_m I``,
      ``h_e = b(q, q̇) + δ²b_m q̇`` (nominal link model and drive data, as known as the
      constraint, Assumption 2): ``A = J_φᵀ Λ J_φ M_e⁻¹``, ``Λ = (J_φ M_e⁻¹ J_φᵀ)⁻¹``,

      ``u = (I − A) u_pos + A h_e − J_φᵀ Λ J̇_φq̇ + J_φᵀ (λ_d + ζ)``.

      ``J_φ M_e⁻¹ (I − A) = 0``: the joint loop moves the arm along the surface and no longer
      presses on it; with the rigid model ``λ = λ_d + ζ`` (the KKT multiplier of the plant).
    * Force estimate (Eqs. 13–15, no torque sensor): ``τ̂_link`` from the torsion, Eq. (14)
      with ``τ_g = u/δ``, plus the torsional damping ``d_f Δθ̇`` that Eq. (14) omits (``Δθ̇`` a
      backward difference of the two encoders). Eq. (15)'s free-space torque, two readings:

      - ``estimate="constrained"`` (default): the constraint is rigid and known
        (Assumption 2), so ``J q̈ + J̇ q̇ = 0`` and ``M q̈ = τ_link − b − Jᵀλ`` give
        ``λ̂ = Λ_l (J M⁻¹(τ̂_link − b(q, q̇)) + J̇ q̇)``, ``Λ_l = (J M⁻¹ Jᵀ)⁻¹`` (link inertia):
        no acceleration, the current sample ``t_k⁻``, ``q̇`` by a 2nd-order backward
        difference.
      - ``estimate="inverse-dynamics"``: ``τ_fo = M(q) q̈ + b(q, q̇)`` of the *measured*
        motion, ``q̇, q̈`` central differences (any contact; refers to ``t − dt``, ``τ_f``
        averaged with the same hat kernel), ``λ̂ = (JJᵀ)⁻¹J(τ̂_link − τ_fo)``. It returns the
        mean of λ over two samples, which differs from the sampled λ by the within-sample
        jump the wave-generator compliance gives each command step (``docs/zhou.md``).

      Both are exact up to O(dt²) for the nominal model; a payload or friction the model
      lacks biases them.
    * ``ζ̇ = k_F (λ_d − λ̂)`` removes what the rigid split leaves (drive dynamics, Baumgarte
      terms, model error).

    Paper: `zhou-dong-li-nonfragile-hinf-torque-sensorless.txt` (the joint loop, Eqs. 13–15
    and the constraint); the split, the estimate and ``ζ`` are ours. Run it at 2 kHz
    (``zhou/config-*-hybrid``): the force loop must reject what the 1 kHz held command leaves.

    Arguments as in :class:`NonFragileHinfDecentralized` (``robot``: the nominal link model
    ``M(q)``, ``b(q, q̇)``; keyword-only ``drive``, ``design``, ``constraint``, which also
    gives ``jdot_v(q, v) = J̇_φ v``; no ``free_space_torque``), with ``gains`` a
    :class:`NonFragileHinfHybridGains`: ``force_gain`` is ``k_F`` [1/s] (> 0; the
    loop destabilises the ≈ 75 Hz drive mode at ≈ 250 /s with the default estimate);
    ``estimate`` is ``"constrained"`` or ``"inverse-dynamics"`` (above). The same gains and
    synthesis build it for both configurations.
    """

    def __init__(self, robot: RobotModel, gains: NonFragileHinfHybridGains, *,
                 drive: HarmonicDrive, design: DOFDesign, constraint):
        if not isinstance(gains, NonFragileHinfHybridGains):
            raise ValueError("gains must be a NonFragileHinfHybridGains, got "
                             f"{type(gains).__name__}")
        if not callable(getattr(constraint, "jdot_v", None)):
            raise ValueError("constraint must have a jdot_v(q, v) -> J̇_phi v, got "
                             f"{type(constraint).__name__}")
        super().__init__(robot, gains, drive=drive, design=design, constraint=constraint)
        self.estimate_mode = choice(gains.estimate, ("constrained", "inverse-dynamics"),
                                    "force estimate")
        if not self.force_gain > 0:
            raise ValueError("NonFragileHinfHybrid needs force_gain k_F > 0 [1/s]")
        d = drive
        self._ratio, self._drive_params = d.ratio, d.params
        self._B = d.ratio ** 2 * d.Jm
        self._D = d.ratio ** 2 * d.bm
        self._df = d.df
        self._BI = self._B * np.eye(self.nq)
        self._zeros = np.zeros(self.nq)

    def reset(self, dt) -> None:
        super().reset(dt)
        self._hist = None            # (q, Δθ, u) of the last two samples
        self._n_hist = 0
        self._sample_consts = np.array([*self._drive_params, _TAN_CAP, self._df, self.dt], float)

    def _tau_f(self, q, dth, u):
        """Eq. (14): flexspline torque from the link-side torsion and the held command."""
        return torque_from_torsion(dth, u / self._ratio, *self._drive_params)

    def _force_estimate(self, q, theta_m):
        """``λ̂`` from the encoders and the command (Eqs. 13–15, our two readings)."""
        if self.estimate_mode == "constrained":
            return self._constrained_estimate(q, theta_m)
        dt = self.dt
        dth = theta_m / self._ratio - q
        if self._hist is None:
            self._hist = [(q, dth, self.u_prev)] * 2
        self._n_hist += 1
        (q1, d1, u1), (q2, d2, _) = self._hist      # samples k-1, k-2; u_j held before t_j
        self._hist = [(q, dth, self.u_prev), (q1, d1, u1)]
        r = self.robot
        self._v_now = (3 * q - 4 * q1 + q2) / (2 * dt)
        # Inverse dynamics at t_{k-1}: q̈ by the central 2nd difference is the hat-kernel mean
        # of q̈ over [t_{k-2}, t_k]; take the same mean of τ_f (τ_g switching with u).
        tau_f = ((self._tau_f(q2, d2, u1) + self._tau_f(q, dth, self.u_prev)) / 6
                 + (self._tau_f(q1, d1, u1) + self._tau_f(q1, d1, self.u_prev)) / 3)
        tau_link = tau_f + self._df * (dth - d2) / (2 * dt)
        v = (q - q2) / (2 * dt)
        a = (q - 2 * q1 + q2) / dt ** 2
        J = np.atleast_2d(self.constraint.jacobian(q1))
        tau_c = tau_link - r.mass_matrix(q1) @ a - r.bias(q1, v)
        return solve_spd(J @ J.T, J @ tau_c)

    def _constrained_estimate(self, q, theta_m):
        """``λ̂`` of the rigid constraint at ``t_k⁻`` (command ``u_{k-1}``), no acceleration
        needed: ``J q̈ + J̇ q̇ = 0`` with ``M q̈ = τ_link − b − Jᵀλ``  ⇒  ``λ = Λ(J M⁻¹(τ_link −
        b) + J̇ q̇)`` (the ``"constrained"`` reading of Eq. 15)."""
        first = self._hist is None
        q1, d1, u1 = q, q, self.u_prev          # (placeholders before the first sample)
        q2, d2 = q, q
        if not first:
            (q1, d1, u1), (q2, d2, _) = self._hist  # samples k-1, k-2; u_j held before t_j
        # Δθ = θ_m/δ − q, q̇_k = (3q − 4q_{k−1} + q_{k−2})/(2dt) and τ_link = τ_f(Δθ, u/δ)
        # (Eq. 14) + d_f (3Δθ − 4Δθ_{k−1} + Δθ_{k−2})/(2dt): one compiled call
        # (nonfragile_hinf_compiled.constrained_sample, the numpy form's operations)
        dth, vk, tau_k = _compiled.constrained_sample(q, theta_m, self.u_prev, q1, d1, q2, d2,
                                                      first, self._sample_consts)
        if first:
            q1, d1 = q, dth
        self._n_hist += 1
        self._hist = [(q, dth, self.u_prev), (q1, d1, u1)]
        self._v_now = vk
        # M(q), b(q, q̇_k), J_φ(q), J̇_φq̇_k are those of the split in :meth:`step` (same q,
        # same velocity): computed once here and kept for it (one model pass a tick).
        r = self.robot
        J, jdv = self._constraint_terms(q, vk)
        M, b = r.mass_matrix(q), r.bias(q, vk)
        self._model_now = (J, M, b, jdv)
        return _checked(_compiled.constraint_multiplier(M, b, J, jdv, tau_k),
                        "constraint_multiplier")

    def step(self, t, meas, ref):
        q = meas.q
        self._model_now = None
        self.f_est = self._force_estimate(q, meas.aux)
        u_pos, _ = self._joint_loop(t, meas, ref, self._zeros)
        v = self._v_now
        r = self.robot
        if self._model_now is None:                # the inverse-dynamics estimate: at q_{k-1}
            J = self._constraint_jacobian(meas)
            M, b, jdv = r.mass_matrix(q), r.bias(q, v), self.constraint.jdot_v(q, v)
        else:
            J, M, b, jdv = self._model_now
        lam_d = np.zeros(J.shape[0]) if ref.f is None else ref.f
        if self.zeta is None:
            self.zeta = self._start_zeta(J.shape[0])
        rows = self._diag_rows
        if rows is not None:
            # M_e = M(q) + δ²J_m I, h_e = b(q, q̇) + δ²b_m q̇, the split (tangent_split) and the
            # diag's τ̂_eq = J_φᵀλ̂, τ_d = J_φᵀλ_d: one compiled call (the same operations)
            u = _checked(_compiled.hybrid_split(u_pos, M, self._B, b, self._D, v, J, jdv, lam_d,
                                                self.zeta, self.f_est, rows), "tangent_split")
            self._diag_joint = (rows[0], rows[1], rows[3], rows[4], rows[5])
        else:
            # M_e = M(q) + δ²J_m I, h_e = b(q, q̇) + δ²b_m q̇: the rigid equivalent of the
            # drive arm
            u = tangent_split(u_pos, M + self._BI, b + self._D * v, J, jdv, lam_d + self.zeta)
            s_all, g_all, tau_fe, _, _ = self._diag_joint    # log this variant's τ̂_eq, τ_d
            self._diag_joint = (s_all, g_all, tau_fe, J.T @ self.f_est, J.T @ lam_d)
        if self._n_hist > 2:           # the differences need two past samples
            self.zeta = self._zeta.step(lam_d - self.f_est, self.dt * self.force_gain)
        self.u_prev = u
        self._publish_diag()
        return u
