"""Paper B's per-joint controller tick as one compiled kernel (numba, ``cache=True``).

`zhou-dong-li-nonfragile-hinf-torque-sensorless.txt`: :func:`joint_loop` is
:meth:`~forcelab.controllers.nonfragile_hinf.NonFragileHinfDecentralized._joint_loop_numpy`
(the encoder differentiation filter, Eq. 14's torsion torque, Eq. 39's output feedback and
ZOH state update, the RBF approximators of Eqs. 22–30, Eq. 15's ``τ̂_eq`` and the adaptive
laws of Eqs. 35–38) fused into one loop over the joints, and :func:`torque_from_torsion_into`
is Eq. (14) alone (the hybrid's force estimate). On the 2–3 joint arms of the paper the numpy
form pays some forty array calls of 1–5 µs each for a few hundred flops; here one call.

The arithmetic is the numpy form's, operation for operation and in the same order, except
the sums of the matrix products and of the RBF exponents (a loop here, BLAS or einsum
there) and ``exp``/``tan`` (LLVM's libm calls, numpy's own loops there): equal to rounding
(``tests/test_nonfragile_hinf_compiled.py``: 1e-12 relative on random inputs).

This module imports numba; the controller imports it in :meth:`reset`, not when forcelab is
imported. First compile from a fresh ``NUMBA_CACHE_DIR``: ``docs/performance.md``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

#: Layout of :func:`joint_loop`'s ``consts``: the filter pole, the period, the drive (Eq. 14),
#: the adaptation gains η_g and λ (Eqs. 36, 38), ĝ's lower bound, the σ2 leak, ĝ's input
#: scale.
CONSTS = ("vel_a", "dt", "ratio", "a_f", "L_fo", "a_g", "L_go", "tan_cap", "eta_g", "lam",
          "g_min", "leak", "scale_g")


@numba.njit(cache=True)
def _sign(x):
    """``np.sign`` of a float (0 at 0, NaN at NaN)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return x if math.isnan(x) else 0.0


@numba.njit(cache=True)
def _tau_f(dth, tau_g, ratio, a_f, L_fo, a_g, L_go, cap):
    """Eq. (14) for one joint: ``τ_f = tan(a_f L_fo [Δθ + Δθ_g(τ_g)/δ])/a_f`` with Eq. (12)'s
    ``Δθ_g = sign(τ_g)(1 − e^{−a_g|τ_g|})/(a_g L_go)``, the argument clipped at ``±cap``
    (:func:`~forcelab.transmissions.harmonic_drive.torque_from_torsion`, same order of
    operations)."""
    wg = _sign(tau_g) * (1.0 - math.exp(-a_g * abs(tau_g))) / (a_g * L_go)
    arg = a_f * L_fo * (dth + wg / ratio)
    if arg < -cap:
        arg = -cap
    elif arg > cap:
        arg = cap
    return math.tan(arg) / a_f


@numba.njit(cache=True)
def torque_from_torsion_into(out, dth, tau_g, ratio, a_f, L_fo, a_g, L_go, cap):
    """Eq. (14) per joint into ``out``: the torsions ``dth``, the wave-generator torques
    ``tau_g`` (arrays of one length)."""
    for i in range(dth.shape[0]):
        out[i] = _tau_f(dth[i], tau_g[i], ratio, a_f, L_fo, a_g, L_go, cap)
    return out


@numba.njit(cache=True)
def joint_loop(q, theta_m, u_prev, q_ref, qd_ref, qdd_ref, tau_d, tau_fo_rec, use_rec,
               first, q_prev, vel, acc, xc, sig, w_hat, W_fh, C_fh, B_fh, W_g, C_g, B_g,
               Kx, Ky, Z_scale, eta_fh, g0, consts):
    """One tick of Paper B's joint loop, all joints (row ``i`` = joint ``i``'s subsystem).

    Updates in place the filter ``q_prev, vel, acc``, the controller state ``xc`` (n, nc),
    the integrators ``sig`` (n, 2), ``ω̂`` ``w_hat`` and the RBF weights ``W_fh`` (2n, m, 1:
    f̂ rows 0..n−1, ĥ rows n..2n−1; centres ``C_fh`` (2n, m, 2), widths ``B_fh`` (2n, m))
    and ``W_g`` (n, m_g, 1; ``C_g`` (n, m_g, 1), ``B_g`` (n, m_g)). Returns a (7, n) array,
    rows ``s``, ``ĝ``, ``ω̂`` (updated), ``τ̂_fe``, ``τ̂_eq``, ``τ_d`` (the controller's
    ``diag`` in its order) and the command ``u``. ``consts`` as :data:`CONSTS`;
    ``first``: no previous sample (the filter starts at ``q``); ``use_rec``: Eq. (15)'s
    ``τ_fo`` is ``tau_fo_rec`` (a recorded free-space torque) instead of the model's."""
    (vel_a, dt, ratio, a_f, L_fo, a_g, L_go, cap, eta_g, lam, g_min, leak,
     scale_g) = (consts[0], consts[1], consts[2], consts[3], consts[4], consts[5], consts[6],
                 consts[7], consts[8], consts[9], consts[10], consts[11], consts[12])
    n = q.shape[0]
    if (theta_m.shape[0] != n or u_prev.shape[0] != n or q_ref.shape[0] != n
            or qd_ref.shape[0] != n or qdd_ref.shape[0] != n or tau_d.shape[0] != n
            or tau_fo_rec.shape[0] != n or vel.shape[0] != n or xc.shape[0] != n
            or W_fh.shape[0] != 2 * n or W_g.shape[0] != n or g0.shape[0] != n):
        raise ValueError("Paper B's joint loop: q, the motor angles, the command, the "
                         "reference's q, qd, qdd and tau_d need one entry per joint")
    nc = xc.shape[1]
    nk = Kx.shape[1]
    m_fh = W_fh.shape[1]
    m_g = W_g.shape[1]
    out = np.empty((7, n))
    lin = np.empty(nk)
    y = np.empty(4)
    xi_f = np.empty(m_fh)
    xi_h = np.empty(m_fh)
    xi_g = np.empty(m_g)
    for i in range(n):
        qi = q[i]
        # encoder differentiation filter (_estimate_velocity): q̇ and q̈ by filtered
        # backward differences
        qp = qi if first else q_prev[i]
        v_new = vel_a * vel[i] + (1 - vel_a) * (qi - qp) / dt
        acc[i] = vel_a * acc[i] + (1 - vel_a) * (v_new - vel[i]) / dt
        vel[i] = v_new
        q_prev[i] = qi
        qdi = v_new
        # Eq. (14): τ̂_fe from the torsion θ_m/δ − q and τ_g = u/δ
        tau_fe = _tau_f(theta_m[i] / ratio - qi, u_prev[i] / ratio, ratio, a_f, L_fo, a_g,
                        L_go, cap)
        # y_i = [σ1, σ2, e, ė] (Eq. 21 in error coordinates)
        e = qi - q_ref[i]
        ed = qdi - qd_ref[i]
        y[0], y[1], y[2], y[3] = sig[i, 0], sig[i, 1], e, ed
        # [v, s, x_c⁺] = x_c K_x + y K_y: Eq. (39)'s v = C_Δ x_c + D_Δ y, s = e₄ᵀ(Y ξ + N x_c)
        # of Eqs. (35)–(38), the ZOH update x_c⁺ = Φ x_c + Γ y
        for j in range(nk):
            acc_j = 0.0
            for k in range(nc):
                acc_j += xc[i, k] * Kx[k, j]
            acc_y = 0.0
            for k in range(4):
                acc_y += y[k] * Ky[k, j]
            lin[j] = acc_j + acc_y
        v, s = lin[0], lin[1]
        # Eqs. (22)–(30): f̂ = Ŵ_fᵀΦ_f(q, q̇), ĥ = Ŵ_hᵀΦ_h(e, ė), ĝ = g0 + Ŵ_gᵀΦ_g(q), the
        # inputs scaled to the grids, ξ_j = exp(−‖z − c_j‖²/b_j²)
        zf0, zf1 = qi / Z_scale[i, 0], qdi / Z_scale[i, 1]
        zh0, zh1 = e / Z_scale[n + i, 0], ed / Z_scale[n + i, 1]
        zg = qi / scale_g
        f_hat = 0.0
        h_hat = 0.0
        for j in range(m_fh):
            d0, d1 = zf0 - C_fh[i, j, 0], zf1 - C_fh[i, j, 1]
            b = B_fh[i, j]
            xi_f[j] = math.exp(-(d0 * d0 + d1 * d1) / b**2)
            f_hat += W_fh[i, j, 0] * xi_f[j]
            d0, d1 = zh0 - C_fh[n + i, j, 0], zh1 - C_fh[n + i, j, 1]
            b = B_fh[n + i, j]
            xi_h[j] = math.exp(-(d0 * d0 + d1 * d1) / b**2)
            h_hat += W_fh[n + i, j, 0] * xi_h[j]
        g_out = 0.0
        for j in range(m_g):
            d0 = zg - C_g[i, j, 0]
            xi_g[j] = math.exp(-(d0 * d0) / B_g[i, j]**2)
            g_out += W_g[i, j, 0] * xi_g[j]
        g_hat = g0[i] + g_out
        if g_hat < g_min:  # noqa: PLR1730 (np.maximum's NaN passes, as here)
            g_hat = g_min
        # Eq. (39): u = (q̈_d + v − f̂ − ĥ − ω̂)/ĝ + τ_d
        u = (qdd_ref[i] + v - f_hat - h_hat - w_hat[i]) / g_hat + tau_d[i]
        # Eq. (15): τ̂_eq = τ̂_fe − τ̂_fo, τ̂_fo = (q̈ − f̂ − ĥ)/ĝ (or the recorded one)
        tau_fo = tau_fo_rec[i] if use_rec else (acc[i] - f_hat - h_hat) / g_hat
        tau_eq = tau_fe - tau_fo
        # Eqs. (35)–(37), explicit Euler: Ŵ̇_f = η_f s Φ_f, Ŵ̇_h = η_h s Φ_h,
        # Ŵ̇_g = η_g s Φ_g (u − τ̂_eq) with the previous command
        cf, ch = eta_fh[i] * s, eta_fh[n + i] * s
        for j in range(m_fh):
            W_fh[i, j, 0] += dt * (cf * xi_f[j])
            W_fh[n + i, j, 0] += dt * (ch * xi_h[j])
        du = u_prev[i] - tau_eq
        for j in range(m_g):
            W_g[i, j, 0] += dt * (eta_g * s * xi_g[j] * du)
        w_hat[i] += dt * lam * s                           # Eq. (38)
        for k in range(nc):
            xc[i, k] = lin[2 + k]
        sig[i, 0] += dt * (-e)
        sig[i, 1] += dt * (-leak * sig[i, 1] - ed)
        out[0, i], out[1, i], out[2, i], out[3, i] = s, g_hat, w_hat[i], tau_fe
        out[4, i], out[5, i], out[6, i] = tau_eq, tau_d[i], u
    return out


#: Layout of :func:`constrained_sample`'s ``consts``: the drive (Eq. 14), the argument's clip,
#: the torsional damping d_f and the period.
SAMPLE_CONSTS = ("ratio", "a_f", "L_fo", "a_g", "L_go", "tan_cap", "df", "dt")


@numba.njit(cache=True)
def constrained_sample(q, theta_m, u_prev, q1, d1, q2, d2, first, consts):
    """The hybrid's sample at ``t_k⁻`` (``NonFragileHinfHybrid._force_estimate``, the
    constrained reading), a (3, n) array: rows the torsion ``Δθ = θ_m/δ − q``, ``q̇_k =
    (3q − 4q_{k−1} + q_{k−2})/(2dt)`` and ``τ̂_link = τ_f(Δθ, u/δ) + d_f (3Δθ − 4Δθ_{k−1} +
    Δθ_{k−2})/(2dt)`` (Eq. 14 plus the torsional damping, 2nd-order backward differences;
    ``q1, d1, q2, d2``: the past samples' ``q`` and ``Δθ``; ``first``: there are none, the
    current sample stands for both). ``consts`` as :data:`SAMPLE_CONSTS`."""
    ratio, a_f, L_fo, a_g, L_go, cap, df, dt = (consts[0], consts[1], consts[2], consts[3],
                                                consts[4], consts[5], consts[6], consts[7])
    n = q.shape[0]
    if (theta_m.shape[0] != n or u_prev.shape[0] != n or q1.shape[0] != n
            or d1.shape[0] != n or q2.shape[0] != n or d2.shape[0] != n):
        raise ValueError("constrained_sample: q, the motor angles, the command and the past "
                         "samples need one entry per joint")
    out = np.empty((3, n))
    for i in range(n):
        dth = theta_m[i] / ratio - q[i]
        qa, qb, da, db = (q[i], q[i], dth, dth) if first else (q1[i], q2[i], d1[i], d2[i])
        out[0, i] = dth
        out[1, i] = (3 * q[i] - 4 * qa + qb) / (2 * dt)
        out[2, i] = (_tau_f(dth, u_prev[i] / ratio, ratio, a_f, L_fo, a_g, L_go, cap)
                     + df * (3 * dth - 4 * da + db) / (2 * dt))
    return out


@numba.njit(cache=True)
def spd_solve(A, B):
    """``A⁻¹ B`` for a symmetric positive-definite ``A`` (n, n) and ``B`` (n, k) by Cholesky
    ``A = L Lᵀ`` from ``A``'s lower triangle; ``n = 1``: ``B/a``. The same operations as
    :func:`forcelab.small_linalg.solve_spd`'s closed forms for ``n ≤ 2`` (LAPACK's
    ``potrf/potrs`` above, equal to rounding). Returns ``(X, info)``, ``info = 0`` or the
    order of the leading minor that is not positive definite."""
    n, k = B.shape
    X = np.empty((n, k))
    if n == 1:
        a = A[0, 0]
        if not a > 0.0:
            return X, 1
        for c in range(k):
            X[0, c] = B[0, c] / a
        return X, 0
    L = np.zeros((n, n))
    for j in range(n):
        s = A[j, j]
        for p in range(j):
            s -= L[j, p] * L[j, p]
        if not s > 0.0:
            return X, j + 1
        L[j, j] = math.sqrt(s)
        for i in range(j + 1, n):
            r = A[i, j]
            for p in range(j):
                r -= L[i, p] * L[j, p]
            L[i, j] = r / L[j, j]
    y = np.empty(n)
    for c in range(k):
        for i in range(n):
            s = B[i, c]
            for p in range(i):
                s -= L[i, p] * y[p]
            y[i] = s / L[i, i]
        for i in range(n - 1, -1, -1):
            s = y[i]
            for p in range(i + 1, n):
                s -= L[p, i] * X[p, c]
            X[i, c] = s / L[i, i]
    return X, 0


@numba.njit(cache=True)
def _lambda_terms(M, J, r, sgn, add):
    """``(J M⁻¹Jᵀ)⁻¹ ((M⁻¹Jᵀ)ᵀ r + sgn·add)`` by two Cholesky solves (no inverse): the shared
    core of :func:`constraint_multiplier` and :func:`tangent_split`. Returns
    ``(x, info)``."""
    n, m = J.shape[1], J.shape[0]
    if M.shape[0] != n or M.shape[1] != n or r.shape[0] != n or add.shape[0] != m:
        raise ValueError("Paper B's constraint solve: M must be (nq, nq), the torques (nq,) "
                         "and J_phi_dot v (m,) for J_phi (m, nq)")
    MiJt, info = spd_solve(M, J.T.copy())               # M⁻¹J_φᵀ (n, m)
    if info:
        return np.empty(m), info
    S = np.empty((m, m))                                # J_φ M⁻¹ J_φᵀ
    rhs = np.empty((m, 1))
    for a in range(m):
        for b in range(m):
            acc = 0.0
            for i in range(n):
                acc += J[a, i] * MiJt[i, b]
            S[a, b] = acc
        acc = 0.0
        for i in range(n):
            acc += MiJt[i, a] * r[i]
        rhs[a, 0] = acc + sgn * add[a]
    x, info = spd_solve(S, rhs)
    return x[:, 0], info


@numba.njit(cache=True)
def constraint_multiplier(M, b, J, jdv, tau):
    """``λ = Λ_l (J M⁻¹(τ − b) + J̇ q̇)``, ``Λ_l⁻¹ = J M⁻¹ Jᵀ`` (the constrained reading of
    Paper B's Eq. 15); ``(λ, info)``."""
    n = b.shape[0]
    if tau.shape[0] != n:
        raise ValueError("constraint_multiplier: tau and b need one entry per joint")
    r = np.empty(n)
    for i in range(n):
        r[i] = tau[i] - b[i]
    return _lambda_terms(M, J, r, 1.0, jdv)


@numba.njit(cache=True)
def tangent_split(u_pos, M_e, h_e, J, jdv, force):
    """The hybrid split ``u = u_pos + J_φᵀ (Λ [(M_e⁻¹J_φᵀ)ᵀ(h_e − u_pos) − J̇_φq̇] + f)``,
    ``Λ = (J_φ M_e⁻¹ J_φᵀ)⁻¹`` (ours, ``docs/zhou.md`` §7); ``(u, info)``."""
    n, m = J.shape[1], J.shape[0]
    if h_e.shape[0] != n or u_pos.shape[0] != n or force.shape[0] != m:
        raise ValueError("tangent_split: u_pos, h_e need one entry per joint and f one per "
                         "constraint")
    r = np.empty(n)
    for i in range(n):
        r[i] = h_e[i] - u_pos[i]
    lam, info = _lambda_terms(M_e, J, r, -1.0, jdv)
    u = np.empty(n)
    for i in range(n):
        acc = 0.0
        for a in range(m):
            acc += J[a, i] * (lam[a] + force[a])
        u[i] = u_pos[i] + acc
    return u, info


@numba.njit(cache=True)
def hybrid_split(u_pos, M, B, b, D, v, J, jdv, lam_d, zeta, f_est, diag_rows):
    """:class:`~forcelab.controllers.nonfragile_hinf.NonFragileHinfHybrid`'s command after its
    joint loop: :func:`tangent_split` with the drive arm's rigid equivalent ``M_e = M + B I``,
    ``h_e = b + D q̇`` (``B = δ²J_m``, ``D = δ²b_m``) and ``f = λ_d + ζ``; where ``diag_rows``
    has rows (the joint loop's, :func:`joint_loop`), rows 4 and 5 become this variant's
    ``τ̂_eq = J_φᵀλ̂`` and ``τ_d = J_φᵀλ_d``. Returns ``(u, info)``."""
    n, m = J.shape[1], J.shape[0]
    if (M.shape[0] != n or M.shape[1] != n or b.shape[0] != n or v.shape[0] != n
            or lam_d.shape[0] != m or zeta.shape[0] != m or f_est.shape[0] != m
            or (diag_rows.shape[0] > 5 and diag_rows.shape[1] != n)):
        raise ValueError("hybrid_split: M (nq, nq), b, v (nq,), lambda_d, zeta, f_est (m,) "
                         "for J_phi (m, nq)")
    M_e = np.empty((n, n))
    h_e = np.empty(n)
    for i in range(n):
        for j in range(n):
            M_e[i, j] = M[i, j] + B if i == j else M[i, j] + 0.0
        h_e[i] = b[i] + D * v[i]
    force = np.empty(m)
    for a in range(m):
        force[a] = lam_d[a] + zeta[a]
    u, info = tangent_split(u_pos, M_e, h_e, J, jdv, force)
    if diag_rows.shape[0] > 5:
        for i in range(n):
            te = 0.0
            td = 0.0
            for a in range(m):
                te += J[a, i] * f_est[a]
                td += J[a, i] * lam_d[a]
            diag_rows[4, i] = te
            diag_rows[5, i] = td
    return u, info


@numba.njit(cache=True)
def projected_force(J, tau):
    """``f_est = (J_φ J_φᵀ)⁻¹ J_φ τ̂_eq`` (the decentralised controller's force from Eq. 15's
    ``τ̂_eq``) by a Cholesky solve; ``(f, info)``."""
    m, n = J.shape
    if tau.shape[0] != n:
        raise ValueError("projected_force: tau needs one entry per column of J_phi")
    S = np.empty((m, m))
    rhs = np.empty((m, 1))
    for a in range(m):
        for b in range(m):
            acc = 0.0
            for i in range(n):
                acc += J[a, i] * J[b, i]
            S[a, b] = acc
        acc = 0.0
        for i in range(n):
            acc += J[a, i] * tau[i]
        rhs[a, 0] = acc
    x, info = spd_solve(S, rhs)
    return x[:, 0], info


#: The closed-form constraints :func:`constraint_terms` evaluates, by the names of
#: ``environments/zhou_constraints.py``'s ``declare_closed_form``: kind 1, 2.
CONSTRAINT_KINDS = {"zhou-config-a-plane": 1, "zhou-config-b-cylinder": 2}


@numba.njit(cache=True)
def constraint_terms(kind, params, q, v):
    """``J_φ(q)`` (1, 2) and ``J̇_φ(q, v) v`` (1,) of Paper B's two constraints, the
    operations of ``zhou_constraints``' functions: kind 1, the plane of configuration a,
    ``φ = l1 cos q1 + l2 cos(q1 + q2) − offset``; kind 2, the cylinder of configuration b,
    ``φ = l1 + l2 cos q2 − radius`` (``params = (l1, l2, offset or radius)``)."""
    if q.shape[0] != 2 or v.shape[0] != 2:
        raise ValueError("constraint_terms: Paper B's constraints need q and v of 2 joints")
    l1, l2 = params[0], params[1]
    J = np.empty((1, 2))
    jdv = np.empty(1)
    if kind == 1:
        s1, s12 = math.sin(q[0]), math.sin(q[0] + q[1])
        J[0, 0], J[0, 1] = -l1 * s1 - l2 * s12, -l2 * s12
        w12 = v[0] + v[1]
        jdv[0] = -l1 * math.cos(q[0]) * v[0] ** 2 - l2 * math.cos(q[0] + q[1]) * w12 ** 2
    else:
        J[0, 0], J[0, 1] = 0.0, -l2 * math.sin(q[1])
        jdv[0] = -l2 * math.cos(q[1]) * v[1] ** 2
    return J, jdv
