"""Decentralised position/force control by non-fragile H∞ dynamic output feedback, Paper B.

`zhou-dong-li-nonfragile-hinf-torque-sensorless.txt`, §4, Eqs. (22)–(39); our reading of the
garbled equations is in ``docs/zhou.md``.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from forcelab.approximators import RBFNetwork
from forcelab.controllers.base import Controller
from forcelab.estimators import HarmonicDriveTorqueEstimator
from forcelab.synthesis.nonfragile_hinf import DOFGains, GainPerturbation
from forcelab.transmissions.harmonic_drive import torque_from_torsion
from forcelab.validation import positive


class NonFragileHinfDecentralized(Controller):
    """Per-joint non-fragile H∞ dynamic output feedback with RBF compensation, no torque sensor.

    For each joint ``i`` (one *subsystem*, Eq. 20, ``q̈_i = f_i + g_i(u_i + τ_ci) + h_i``):

    * Measurements: link encoder ``q_i`` (``meas.q``), motor encoder ``θ_m,i`` (``meas.aux``)
      and the previous motor command. The velocity is a filtered backward difference of the
      link encoder (no velocity sensor), the acceleration (for Eq. 15 only) another.
    * Augmented output ``y_i = [σ1, σ2, e, ė]``, ``e = q_i − q_id``, ``σ̇1 = −e``,
      ``σ̇2 = −leak·σ2 − ė`` (Eq. 21 in error coordinates, made stabilisable, see
      :func:`forcelab.synthesis.zhou_augmented_plant`).
    * Eq. (39): ``ẋ_c = A_Δ x_c + B_Δ y``, ``v = C_Δ x_c + D_Δ y`` with
      ``A_Δ = A_c + L_a F M_a`` etc. (§5 simulates ``F = I``: ``perturbation_F = 1``) and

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

    The constraint (Assumption 2: known) is bound per task with :meth:`set_constraint`, so
    one object with one parameter set serves both configurations.

    Parameters
    ----------
    gains : DOFGains
        Nominal ``A_c, B_c, C_c, D_c`` (from :func:`~forcelab.synthesis.nonfragile_hinf_dof`).
    Y, N : (4, 4) arrays
        LMI variables used by the adaptive laws.
    drive : HarmonicDrive
        Nominal drive parameters for the torque estimator.
    dt : float
        Control period [s].
    perturbation : GainPerturbation, optional
        ``L, M`` of Eq. (40); applied with ``F = perturbation_F·I``.
    eta_f, eta_g, eta_h, lam : float
        Adaptation gains (§5: 0.002, 0.002, 500, 0.002).
    g0 : float or (nq,) array
        Nominal ``ĝ`` per joint [1/(kg m²)] (chosen: the inverse of a module's nominal
        inertia, the same for every configuration).
    g_min : float
        Lower bound of ``ĝ`` (projection).
    leak : float
        ``σ2`` leak [1/s]; must match the synthesis plant.
    q_range, v_range, e_range, ed_range : float
        Input scales of the RBF grids [rad], [rad/s] (inputs are divided by them).
    rbf_per_axis : int
        Grid nodes per input axis.
    velocity_bandwidth : float
        [rad/s] of the encoder differentiation filters.
    force_gain : float
        ``k_F`` [1/s] of the *improved* force loop (0: the paper's controller, no force
        feedback). ``u += J_φᵀ ζ``, ``ζ̇ = k_F (λ_d − f_est)``. Not in the paper: its design
        treats ``e_τ`` as a disturbance only, which leaves a force error (``docs/zhou.md``).
    free_space_torque : callable ``t -> (nq,)``, optional
        ``τ_fo`` of Eq. (15), e.g. a :class:`~forcelab.estimators.FreeSpaceTorqueTable`
        recorded in free space (the paper's literal reading). Default: the approximated
        subsystem model.
    """

    def __init__(self, gains: DOFGains, Y, N, drive, dt: float,
                 perturbation: GainPerturbation | None = None, perturbation_F: float = 1.0,
                 eta_f=0.002, eta_g=0.002, eta_h=500.0, lam=0.002, g0=1.0, g_min=0.1,
                 leak=1.0, q_range=2.0, v_range=6.0, e_range=0.05, ed_range=0.5,
                 rbf_per_axis=5, velocity_bandwidth=300.0, nq=2, force_gain=0.0,
                 free_space_torque=None):
        if not isinstance(gains, DOFGains):
            raise ValueError("gains must be a DOFGains")
        nc = gains.Ac.shape[0]
        if gains.Bc.shape != (nc, 4) or gains.Dc.shape != (1, 4) or gains.Cc.shape != (1, nc):
            raise ValueError("the DOF gains must act on the 4-dim output [σ1, σ2, e, ė] and give "
                             f"one command; got Bc {gains.Bc.shape}, Cc {gains.Cc.shape}, "
                             f"Dc {gains.Dc.shape}")
        Y, N = np.asarray(Y, float), np.asarray(N, float)
        if Y.shape != (4, 4) or N.shape != (4, nc):
            raise ValueError(f"Y must be 4x4 and N 4x{nc}, got {Y.shape}, {N.shape}")
        self.dt = positive(dt, "control period dt [s]")
        for name, val in (("eta_f", eta_f), ("eta_g", eta_g), ("eta_h", eta_h), ("lam", lam),
                          ("leak", leak), ("velocity_bandwidth", velocity_bandwidth)):
            positive(val, name, allow_zero=name.startswith(("eta", "lam")))
        g0 = np.broadcast_to(np.asarray(g0, float), (nq,)).copy()
        if not (0 < g_min and np.all(g0 >= g_min)):
            raise ValueError(f"need 0 < g_min <= g0, got g_min={g_min}, g0={g0.tolist()}")
        if perturbation is not None:
            F = perturbation_F
            gains = gains.perturbed(perturbation, F * np.eye(1), F * np.eye(1), F * np.eye(1),
                                    F * np.eye(1))
        self.gains = gains
        # ZOH discretisation of the controller state equation (exact for y held over dt).
        big = np.zeros((nc + 4, nc + 4))
        big[:nc, :nc], big[:nc, nc:] = gains.Ac, gains.Bc
        E = expm(big * self.dt)
        self._Phi, self._Gam = E[:nc, :nc], E[:nc, nc:]
        self._Cc, self._Dc = gains.Cc[0], gains.Dc[0]
        self._sY, self._sN = Y[3].copy(), N[3].copy()      # s = e₄ᵀ(Y ξ + N x_c)
        self.eta = (float(eta_f), float(eta_g), float(eta_h), float(lam))
        self.g0, self.g_min, self.leak = g0, float(g_min), float(leak)
        self.estimator = HarmonicDriveTorqueEstimator(drive)
        self.nq, self.nc = int(nq), nc
        self._scale_f = np.array([q_range, v_range], float)
        self._scale_h = np.array([e_range, ed_range], float)
        self._scale_g = np.array([q_range], float)
        mk = lambda dim: [RBFNetwork.grid(-np.ones(dim), np.ones(dim), rbf_per_axis)  # noqa
                          for _ in range(self.nq)]
        self.net_f, self.net_g, self.net_h = mk(2), mk(1), mk(2)
        self._vel_a = np.exp(-velocity_bandwidth * self.dt)
        self.force_gain = positive(force_gain, "force_gain k_F [1/s]", allow_zero=True)
        if free_space_torque is not None and not callable(free_space_torque):
            raise ValueError("free_space_torque must be a callable t -> (nq,) torques")
        self.free_space_torque = free_space_torque
        self._jac = None
        self.diag_names = tuple(f"{k}{i + 1}" for k in ("s", "g_hat", "w_hat", "tau_fe_est",
                                                        "tau_eq_est", "tau_d")
                                for i in range(self.nq))
        super().__init__()
        self.reset(dt)

    def set_constraint(self, jacobian) -> None:
        """Bind the task's constraint Jacobian ``q -> J_φ (m, nq)`` (Assumption 2)."""
        if not callable(jacobian):
            raise ValueError("jacobian must be a callable q -> J_phi")
        self._jac = jacobian

    def reset(self, dt) -> None:
        super().reset(dt)
        n = self.nq
        self.xc = np.zeros((n, self.nc))
        self.sig = np.zeros((n, 2))
        self.w_hat = np.zeros(n)
        for net in self.net_f + self.net_g + self.net_h:
            net.reset()
        self.q_prev = None
        self.vel = np.zeros(n)
        self.acc = np.zeros(n)
        self.u_prev = np.zeros(n)
        self.f_est = None
        self.tau_fe = np.zeros(n)
        self.zeta = None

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
        if self._jac is None:
            raise ValueError(f"{type(self).__name__}: call set_constraint(jacobian) first")
        return np.atleast_2d(self._jac(meas.q))

    def _joint_loop(self, t, meas, ref, tau_d):
        """Eqs. (13)–(15), (22)–(39) per joint: the command ``u`` and ``τ̂_eq`` (Eq. 15)."""
        q = meas.q
        qd = self._estimate_velocity(q)
        tau_fe = self.estimator.joint_torque(q, meas.aux, self.u_prev)
        tau_fo_rec = None if self.free_space_torque is None else self.free_space_torque(t)
        eta_f, eta_g, eta_h, lam = self.eta
        dt = self.dt
        u = np.empty(self.nq)
        tau_eq = np.empty(self.nq)
        s_all = np.empty(self.nq)
        g_all = np.empty(self.nq)
        for i in range(self.nq):
            e, ed = q[i] - ref.q[i], qd[i] - ref.qd[i]
            y = np.array([self.sig[i, 0], self.sig[i, 1], e, ed])
            xc = self.xc[i]
            v = self._Cc @ xc + self._Dc @ y
            zf = np.array([q[i], qd[i]]) / self._scale_f
            zg = q[i:i + 1] / self._scale_g
            zh = np.array([e, ed]) / self._scale_h
            pf, pg, ph = self.net_f[i].basis(zf), self.net_g[i].basis(zg), self.net_h[i].basis(zh)
            f_hat = self.net_f[i].weights[:, 0] @ pf
            g_hat = max(self.g0[i] + self.net_g[i].weights[:, 0] @ pg, self.g_min)
            h_hat = self.net_h[i].weights[:, 0] @ ph
            u[i] = (ref.qdd[i] + v - f_hat - h_hat - self.w_hat[i]) / g_hat + tau_d[i]
            # Eq. (15) with the approximated subsystem model for the free-space torque.
            tau_fo = ((self.acc[i] - f_hat - h_hat) / g_hat if tau_fo_rec is None
                      else tau_fo_rec[i])
            tau_eq[i] = tau_fe[i] - tau_fo
            s = self._sY @ y + self._sN @ xc
            # Adaptive laws (35)–(38), explicit Euler at the control rate.
            self.net_f[i].integrate(dt, d_weights=eta_f * s * pf)
            self.net_g[i].integrate(dt, d_weights=eta_g * s * pg * (self.u_prev[i] - tau_eq[i]))
            self.net_h[i].integrate(dt, d_weights=eta_h * s * ph)
            self.w_hat[i] += dt * lam * s
            # Controller and integrator states (ZOH / Euler).
            self.xc[i] = self._Phi @ xc + self._Gam @ y
            self.sig[i, 0] += dt * (-e)
            self.sig[i, 1] += dt * (-self.leak * self.sig[i, 1] - ed)
            s_all[i], g_all[i] = s, g_hat
        self.tau_fe = tau_fe
        self._diag_joint = (s_all, g_all, tau_fe, tau_eq, tau_d)
        return u, tau_eq

    def step(self, t, meas, ref):
        J = self._constraint_jacobian(meas)
        lam_d = np.zeros(J.shape[0]) if ref.f is None else ref.f
        u, tau_eq = self._joint_loop(t, meas, ref, J.T @ lam_d)
        JJt = J @ J.T
        self.f_est = np.linalg.solve(JJt, J @ tau_eq)
        if self.force_gain:
            if self.zeta is None:
                self.zeta = np.zeros(J.shape[0])
            u = u + J.T @ self.zeta
            self.zeta = self.zeta + self.dt * self.force_gain * (lam_d - self.f_est)
        self.u_prev = u
        self._publish_diag()
        return u

    def _publish_diag(self):
        s_all, g_all, tau_fe, tau_eq, tau_d = self._diag_joint
        self.diag = np.concatenate([s_all, g_all, self.w_hat, tau_fe, tau_eq, tau_d])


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

    Bind the task with :meth:`set_task` (constraint Jacobian, ``J̇_φq̇``, nominal robot);
    one object with one parameter set serves both configurations. Other parameters as in
    :class:`NonFragileHinfDecentralized`; ``force_gain`` is ``k_F`` [1/s] (> 0; the loop
    destabilises the ≈ 75 Hz drive mode at ≈ 250 /s with the default estimate);
    ``estimate`` is ``"constrained"`` or ``"inverse-dynamics"`` (above).
    """

    def __init__(self, gains, Y, N, drive, dt, *args, force_gain=100.0,
                 estimate="constrained", **kw):
        super().__init__(gains, Y, N, drive, dt, *args, force_gain=force_gain, **kw)
        if estimate not in ("inverse-dynamics", "constrained"):
            raise ValueError(f"estimate must be 'inverse-dynamics' or 'constrained', got {estimate!r}")
        self.estimate_mode = estimate
        if not self.force_gain > 0:
            raise ValueError("NonFragileHinfHybrid needs force_gain k_F > 0 [1/s]")
        d = drive
        self._ratio, self._drive_params = d.ratio, d.params
        self._B = d.ratio ** 2 * d.Jm
        self._D = d.ratio ** 2 * d.bm
        self._df = d.df
        self._robot = None
        self._jdv = None

    def set_task(self, jacobian, jdot_v, robot) -> None:
        """Bind ``q -> J_φ``, ``(q, v) -> J̇_φ v`` and the nominal ``RobotModel`` of one task."""
        self.set_constraint(jacobian)
        if not callable(jdot_v) or not hasattr(robot, "mass_matrix"):
            raise ValueError("set_task needs a callable jdot_v(q, v) and a RobotModel")
        if robot.nq != self.nq:
            raise ValueError(f"robot has nq={robot.nq}, controller nq={self.nq}")
        self._jdv, self._robot = jdot_v, robot

    def reset(self, dt) -> None:
        super().reset(dt)
        self._hist = None            # (q, Δθ, u) of the last two samples
        self._n_hist = 0

    def _tau_f(self, q, dth, u):
        """Eq. (14): flexspline torque from the link-side torsion and the held command."""
        return torque_from_torsion(dth, u / self._ratio, *self._drive_params)

    def _force_estimate(self, q, theta_m):
        """``λ̂`` from the encoders and the command (Eqs. 13–15, our two readings)."""
        dt = self.dt
        dth = theta_m / self._ratio - q
        if self._hist is None:
            self._hist = [(q, dth, self.u_prev)] * 2
        self._n_hist += 1
        (q1, d1, u1), (q2, d2, _) = self._hist      # samples k-1, k-2; u_j held before t_j
        self._hist = [(q, dth, self.u_prev), (q1, d1, u1)]
        # Current velocity (split and constrained estimate): 2nd-order backward difference.
        self._v_now = (3 * q - 4 * q1 + q2) / (2 * dt)
        r = self._robot
        if self.estimate_mode == "constrained":
            # λ of the rigid constraint at t_k⁻ (command u_{k-1}), no acceleration needed:
            # J q̈ + J̇ q̇ = 0 with M q̈ = τ_link − b − Jᵀλ  ⇒  λ = Λ(J M⁻¹(τ_link − b) + J̇ q̇).
            vk = self._v_now
            tau_k = (self._tau_f(q, dth, self.u_prev)
                     + self._df * (3 * dth - 4 * d1 + d2) / (2 * dt))
            J = np.atleast_2d(self._jac(q))
            MiJt = np.linalg.solve(r.mass_matrix(q), J.T)
            rhs = MiJt.T @ (tau_k - r.bias(q, vk)) + self._jdv(q, vk)
            return np.linalg.solve(J @ MiJt, rhs)
        # Inverse dynamics at t_{k-1}: q̈ by the central 2nd difference is the hat-kernel mean
        # of q̈ over [t_{k-2}, t_k]; take the same mean of τ_f (τ_g switching with u).
        tau_f = ((self._tau_f(q2, d2, u1) + self._tau_f(q, dth, self.u_prev)) / 6
                 + (self._tau_f(q1, d1, u1) + self._tau_f(q1, d1, self.u_prev)) / 3)
        tau_link = tau_f + self._df * (dth - d2) / (2 * dt)
        v = (q - q2) / (2 * dt)
        a = (q - 2 * q1 + q2) / dt ** 2
        J = np.atleast_2d(self._jac(q1))
        tau_c = tau_link - r.mass_matrix(q1) @ a - r.bias(q1, v)
        return np.linalg.solve(J @ J.T, J @ tau_c)

    def step(self, t, meas, ref):
        if self._robot is None:
            raise ValueError("NonFragileHinfHybrid: call set_task(jacobian, jdot_v, robot) first")
        q = meas.q
        J = self._constraint_jacobian(meas)
        lam_d = np.zeros(J.shape[0]) if ref.f is None else ref.f
        self.f_est = self._force_estimate(q, meas.aux)
        u_pos, _ = self._joint_loop(t, meas, ref, np.zeros(self.nq))
        v = self._v_now
        r = self._robot
        Me = r.mass_matrix(q) + self._B * np.eye(self.nq)
        h = r.bias(q, v) + self._D * v
        MiJt = np.linalg.solve(Me, J.T)
        Lam = np.linalg.inv(J @ MiJt)
        A = J.T @ Lam @ MiJt.T                     # J_φᵀ Λ J_φ M_e⁻¹ (M_e symmetric)
        if self.zeta is None:
            self.zeta = np.zeros(J.shape[0])
        u = (u_pos - A @ u_pos + A @ h - J.T @ (Lam @ self._jdv(q, v))
             + J.T @ (lam_d + self.zeta))
        if self._n_hist > 2:           # the differences need two past samples
            self.zeta = self.zeta + self.dt * self.force_gain * (lam_d - self.f_est)
        self.u_prev = u
        s_all, g_all, tau_fe, _, _ = self._diag_joint      # log this variant's τ̂_eq, τ_d
        self._diag_joint = (s_all, g_all, tau_fe, J.T @ self.f_est, J.T @ lam_d)
        self._publish_diag()
        return u
