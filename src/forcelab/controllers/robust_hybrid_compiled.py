"""Paper C's control law on a planar task as one compiled call (numba).

:class:`~forcelab.controllers.robust_hybrid.RobustHybridMotionForce` forms, per tick, the
compliance-frame signals, the filters' inputs, the base-frame ``u, v, η``, the regressor
``f(·)`` and the robust term (`robust-hybrid-motion-force.txt`, Eqs. 3.1, 4.1–4.13, 4.21):
about a hundred numpy calls on 2-vectors and 2×2 matrices, each costing more in dispatch
than in arithmetic. :func:`hybrid_law` is the same sequence of operations in one loop-free
kernel for a task of dimension 2 (the controller keeps its numpy form for any other
dimension, and as the reference: ``tests/test_robust_hybrid.py`` checks them against each
other at 1e-12 relative). The arithmetic is the numpy form's in the same order; only the
2-term sums of the 2×2 products (BLAS may fuse them) differ in the last bits.

``cache=True``: compiled once per machine and environment (``docs/performance.md``, "Paper
A's and C's laws"); the controller imports this module when it is built.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from forcelab.robust_terms_compiled import switch

_jit = numba.njit(cache=True, nogil=True)

#: The sources this module's kernels compile in (their digests): numba's cache sees only
#: this file's own stamp, so a change there must change this file too
#: (``tests/test_architecture.py`` checks them; the failure gives the new values).
KERNEL_SOURCES = {
    "forcelab.robust_terms_compiled": "019d07471488",
}


@_jit
def _mv(A, v0, v1):
    """``A v`` of a 2×2 ``A``."""
    return A[0, 0] * v0 + A[0, 1] * v1, A[1, 0] * v0 + A[1, 1] * v1


@_jit
def _mtv(A, v0, v1):
    """``Aᵀ v`` of a 2×2 ``A``."""
    return A[0, 0] * v0 + A[1, 0] * v1, A[0, 1] * v0 + A[1, 1] * v1


@_jit
def _in_frame(R, Rd, Rdd, v, vd, vdd):
    """Eq. (3.1) for one base-frame signal and its rates: ``(c, ċ, c̈)``, each a pair,
    ``c = Rᵀv``, ``ċ = Ṙᵀv + Rᵀv̇``, ``c̈ = R̈ᵀv + 2Ṙᵀv̇ + Rᵀv̈``."""
    a0, a1 = _mtv(R, v[0], v[1])
    c = (a0, a1)
    a0, a1 = _mtv(Rd, v[0], v[1])
    b0, b1 = _mtv(R, vd[0], vd[1])
    cd = (a0 + b0, a1 + b1)
    a0, a1 = _mtv(Rdd, v[0], v[1])
    b0, b1 = _mtv(Rd, vd[0], vd[1])
    c0, c1 = _mtv(R, vdd[0], vdd[1])
    return c, cd, (a0 + 2.0 * b0 + c0, a1 + 2.0 * b1 + c1)


@_jit
def _solve2(a, b, c, d, B, out):
    """``[[a, b], [c, d]]⁻¹ B`` for ``B`` (2, k) into ``out``: partial pivoting, the
    arithmetic of :func:`forcelab.small_linalg.solve`. Returns False if singular."""
    swap = abs(c) > abs(a)
    if swap:
        a, b, c, d = c, d, a, b
    if a == 0.0:
        return False
    m = c / a
    r = d - m * b
    if r == 0.0 or not math.isfinite(r):
        return False
    for k in range(B.shape[1]):
        b0, b1 = (B[1, k], B[0, k]) if swap else (B[0, k], B[1, k])
        x1 = (b1 - m * b0) / r
        out[0, k], out[1, k] = (b0 - b * x1) / a, x1
    return True


@_jit
def hybrid_law(x, xd, F, R, Rd, Rdd, rx, rxd, rxdd, rf, rfd, rfdd, ym, y0, y1, fl, Ms, Cs, gs,
               J, Jd, s, sp, G4, theta0, K, lam, ke, eps, use_sat, w, tau, diag):
    """One tick of Eq. (4.13) (``use_sat`` False) or Eq. (4.21) on a planar task.

    Inputs as :meth:`RobustHybridMotionForce.step` forms them: the end-effector ``x, ẋ``,
    the measured force ``F``, the frame ``R, Ṙ, R̈`` (Eq. 3.1), the base-frame reference
    ``ref.x … ref.fdd``, the filter states ``z_m, z_0, z_1`` and their bandwidths ``fl``
    (3, 2), the regressor's per-group ``M_i, C_i, g_i`` stacked ((g, 2, 2), (g, 2, 2),
    (g, 2)) and ``J, J̇``, the diagonals of
    ``S, S'``, ``G4`` = ``[M_m⁻¹B_m, M_m⁻¹K_m, M_f⁻¹B_f, M_f⁻¹K_f]``, ``θ₀``, ``K``, ``λ``,
    ``k̂_e``, ``ε``. Writes the filters' next inputs ``w`` (3, 2), ``τ = Jᵀ F_cmd`` and the
    diagnostics ``(‖η‖, ‖f K sw‖, #saturated)``. Returns False if ``J`` is singular.
    """
    # compliance-frame desired signals, Eq. (3.1): x_c = Rᵀx, ẋ_c = Ṙᵀx + Rᵀẋ, ...
    xcd, xcd_d, xcd_dd = _in_frame(R, Rd, Rdd, rx, rxd, rxdd)
    fcd, fcd_d, fcd_dd = _in_frame(R, Rd, Rdd, rf, rfd, rfdd)
    # the loop's compliance-frame signals and the filters' inputs (Eqs. 4.4–4.11)
    xc = _mtv(R, x[0], x[1])
    a0, a1 = _mtv(Rd, x[0], x[1])
    b0, b1 = _mtv(R, xd[0], xd[1])
    xc_d = (a0 + b0, a1 + b1)
    Fc = _mtv(R, F[0], F[1])
    e = (s[0] * (xcd[0] - xc[0]), s[1] * (xcd[1] - xc[1]))
    ed = (s[0] * (xcd_d[0] - xc_d[0]), s[1] * (xcd_d[1] - xc_d[1]))
    ef = (sp[0] * (fcd[0] - Fc[0]), sp[1] * (fcd[1] - Fc[1]))
    a0, a1 = _mv(G4[0], ed[0], ed[1])
    b0, b1 = _mv(G4[1], e[0], e[1])
    w[0, 0] = s[0] * (a0 + b0 - lam * ed[0]) / lam
    w[0, 1] = s[1] * (a1 + b1 - lam * ed[1]) / lam
    sx0, sx1 = sp[0] * xc_d[0], sp[1] * xc_d[1]
    a0, a1 = _mv(G4[2], sx0, sx1)
    w[1, 0] = -sp[0] * (a0 - lam * sx0) / lam
    w[1, 1] = -sp[1] * (a1 - lam * sx1) / lam
    a0, a1 = _mv(G4[2], sp[0] * fcd_d[0], sp[1] * fcd_d[1])
    b0, b1 = _mv(G4[3], ef[0], ef[1])
    w[2, 0] = sp[0] * (a0 + b0 - lam * fcd_d[0]) / lam
    w[2, 1] = sp[1] * (a1 + b1 - lam * fcd_d[1]) / lam
    vc0, vc1, uc0, uc1 = np.empty(2), np.empty(2), np.empty(2), np.empty(2)
    for i in range(2):
        zm_d = fl[0, i] * (w[0, i] - ym[i])                  # FirstOrderLag.derivative
        z0_d = fl[1, i] * (w[1, i] - y0[i])
        z1_d = fl[2, i] * (w[2, i] - y1[i])
        vc0[i] = s[i] * (xcd_d[i] + ym[i]) + sp[i] * y0[i]
        vc1[i] = sp[i] * (fcd_d[i] + y1[i])
        vc0_d = s[i] * (xcd_dd[i] + zm_d) + sp[i] * z0_d
        vc1_d = sp[i] * (fcd_dd[i] + z1_d)
        uc0[i] = vc0_d - lam * (xc_d[i] - vc0[i])
        uc1[i] = vc1_d + lam * vc1[i]
    # base frame, Eq. (4.1): u = u0 + u1/k_e, v = v0 + v1/k_e, η
    ec0 = (xc_d[0] - vc0[0], xc_d[1] - vc0[1])
    UV = np.empty((2, 4))
    a0, a1 = _mv(R, uc0[0], uc0[1])
    p0, p1 = _mtv(Rdd, x[0], x[1])
    b0, b1 = _mv(R, p0, p1)
    p0, p1 = _mtv(Rd, xd[0], xd[1])
    c0, c1 = _mv(R, p0, p1)
    d0, d1 = _mv(Rd, ec0[0], ec0[1])
    UV[0, 0], UV[1, 0] = a0 - b0 - 2.0 * c0 - d0, a1 - b1 - 2.0 * c1 - d1
    a0, a1 = _mv(R, uc1[0], uc1[1])
    b0, b1 = _mv(Rd, vc1[0], vc1[1])
    UV[0, 1], UV[1, 1] = a0 + b0, a1 + b1
    a0, a1 = _mv(R, ec0[0], ec0[1])
    UV[0, 2], UV[1, 2] = xd[0] - a0, xd[1] - a1
    UV[0, 3], UV[1, 3] = _mv(R, vc1[0], vc1[1])
    eta = _mv(R, ec0[0] - vc1[0] / ke, ec0[1] - vc1[1] / ke)
    # Eq. (4.12): f θ = H u + C_x v + G_x = J⁻ᵀ(M (J⁻¹u − J⁻¹J̇J⁻¹v) + C J⁻¹v + g)
    ab = np.empty((2, 4))
    if not _solve2(J[0, 0], J[0, 1], J[1, 0], J[1, 1], UV, ab):
        return False
    Jb = np.empty((2, 2))
    for i in range(2):
        for k in range(2):
            Jb[i, k] = Jd[i, 0] * ab[0, 2 + k] + Jd[i, 1] * ab[1, 2 + k]
    sJb = np.empty((2, 2))
    if not _solve2(J[0, 0], J[0, 1], J[1, 0], J[1, 1], Jb, sJb):
        return False
    m = theta0.size
    r = np.empty((2, m))
    for g in range(m // 2):
        M, C, gv = Ms[g], Cs[g], gs[g]
        for i in range(2):
            for k in range(2):
                p0, p1 = ab[0, k] - sJb[0, k], ab[1, k] - sJb[1, k]
                r[i, 2 * g + k] = ((M[i, 0] * p0 + M[i, 1] * p1)
                                   + (C[i, 0] * ab[0, 2 + k] + C[i, 1] * ab[1, 2 + k]))
            r[i, 2 * g] += gv[i]
    f = np.empty((2, m))
    if not _solve2(J[0, 0], J[1, 0], J[0, 1], J[1, 1], r, f):
        return False
    # Eq. (4.13) / (4.21): F_cmd = f θ₀ − f K sw + F, sw = sign(fᵀη) or sat(fᵀη/ε)
    ft0 = ft1 = rb0 = rb1 = 0.0
    n_sat = 0
    for k in range(m):
        sk = f[0, k] * eta[0] + f[1, k] * eta[1]
        sw = switch(sk, eps if use_sat else 0.0)
        if abs(sw) >= 1.0:
            n_sat += 1
        ks = K[k] * sw
        rb0 += f[0, k] * ks
        rb1 += f[1, k] * ks
        ft0 += f[0, k] * theta0[k]
        ft1 += f[1, k] * theta0[k]
    F0, F1 = ft0 - rb0 + F[0], ft1 - rb1 + F[1]
    tau[0], tau[1] = _mtv(J, F0, F1)
    diag[0] = math.sqrt(eta[0] * eta[0] + eta[1] * eta[1])
    diag[1] = math.sqrt(rb0 * rb0 + rb1 * rb1)
    diag[2] = n_sat
    return True


@_jit
def point_mass_terms(q, qd, l1, l2, g, a):
    """:meth:`~forcelab.controllers.robust_hybrid.PointMass2LinkRegressor.terms` into ``a``
    (28,): ``M_1, M_2, C_1, C_2`` (2, 2) each, ``g_1, g_2``, ``J``, ``J̇`` row-major, the
    point-mass arm's per-mass dynamics (§V; ``docs/robust-hybrid.md``), for the regressor's
    own ``terms`` and :func:`hybrid_tick` alike."""
    c1, s1 = math.cos(q[0]), math.sin(q[0])
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    c12, s12 = math.cos(q[0] + q[1]), math.sin(q[0] + q[1])
    w1, w12 = qd[0], qd[0] + qd[1]
    h = -l1 * l2 * s2
    m12 = l2 * l2 + l1 * l2 * c2
    a[0], a[1], a[2], a[3] = l1 * l1, 0.0, 0.0, 0.0                           # M1
    a[4], a[5], a[6], a[7] = l1 * l1 + l2 * l2 + 2 * l1 * l2 * c2, m12, m12, l2 * l2  # M2
    a[8], a[9], a[10], a[11] = 0.0, 0.0, 0.0, 0.0                             # C1
    a[12], a[13], a[14], a[15] = h * qd[1], h * w12, h * -qd[0], h * 0.0      # C2
    a[16], a[17] = g * l1 * c1, 0.0                                           # g1
    a[18], a[19] = g * (l1 * c1 + l2 * c12), g * l2 * c12                     # g2
    a[20], a[21] = -l1 * s1 - l2 * s12, -l2 * s12                             # J
    a[22], a[23] = l1 * c1 + l2 * c12, l2 * c12
    a[24], a[25] = -l1 * c1 * w1 - l2 * c12 * w12, -l2 * c12 * w12            # J̇
    a[26], a[27] = -l1 * s1 * w1 - l2 * s12 * w12, -l2 * s12 * w12


@_jit
def hybrid_tick(q, qd, F, a, ad, add, h, A, l1, l2, grav, rx, rxd, rxdd, rf, rfd, rfdd, ym, y0,
                y1, fl, s, sp, G4, theta0, K, lam, ke, eps, use_sat, w, tau, diag):
    """A whole tick of :meth:`RobustHybridMotionForce.step` on the two-link point-mass arm
    in a :class:`ComplianceFrame`: the filters advanced over ``h`` with last tick's inputs
    ``w`` held (``y ← A y + (1 − A) w``, ``A = e^{−λh}`` per filter and channel; nothing at
    ``h = 0``), the frame ``R, Ṙ, R̈`` at the angle ``(α, α̇, α̈)`` (Eq. 3.1, as
    ``ComplianceFrame.at``), the regressor's per-mass ``M_i, C_i, g_i``, ``J``, ``J̇`` and the
    tip ``x``, ``ẋ = J q̇`` (``PointMass2LinkRegressor.terms`` and ``fk``, lengths ``l1, l2``,
    gravity ``grav``), then :func:`hybrid_law`. Returns its flag (False: ``J`` singular)."""
    if h != 0.0:
        for i, y in enumerate((ym, y0, y1)):
            for c in range(2):
                y[c] = A[i, c] * y[c] + (1.0 - A[i, c]) * w[i, c]
    co, si = math.cos(a), math.sin(a)
    ad2 = ad * ad
    R = np.array(((co, -si), (si, co)))
    Rd = np.array(((ad * -si, ad * -co), (ad * co, ad * -si)))
    Rdd = np.array(((add * -si - ad2 * co, add * -co - ad2 * -si),
                    (add * co - ad2 * si, add * -si - ad2 * co)))
    T = np.empty(28)
    point_mass_terms(q, qd, l1, l2, grav, T)
    Ms, Cs, gs = T[:8].reshape(2, 2, 2), T[8:16].reshape(2, 2, 2), T[16:20].reshape(2, 2)
    J, Jd = T[20:24].reshape(2, 2), T[24:28].reshape(2, 2)
    c1, s1 = math.cos(q[0]), math.sin(q[0])
    c12, s12 = math.cos(q[0] + q[1]), math.sin(q[0] + q[1])
    x = np.array((l1 * c1 + l2 * c12, l1 * s1 + l2 * s12))
    xd = np.array((J[0, 0] * qd[0] + J[0, 1] * qd[1], J[1, 0] * qd[0] + J[1, 1] * qd[1]))
    return hybrid_law(x, xd, F, R, Rd, Rdd, rx, rxd, rxdd, rf, rfd, rfdd, ym, y0, y1, fl, Ms,
                      Cs, gs, J, Jd, s, sp, G4, theta0, K, lam, ke, eps, use_sat, w, tau, diag)
