"""The full-pose task-space laws' arithmetic as one compiled call (numba).

On an arm of six or more joints, :class:`~forcelab.controllers.impedance.CartesianImpedance`,
:class:`~forcelab.controllers.parallel_force.ParallelForcePosition` and
:class:`~forcelab.controllers.operational_space.OperationalSpaceControl` spend 75–140 µs a
tick, of which Pinocchio's own passes (the frame Jacobian, ``crba``, gravity) are about
3.5 µs: the rest is some sixty numpy calls on 3-vectors to 7×7 matrices (the task-frame
rotation, the pose error, ``Λ(q)``, the null-space projector, the force loop). :func:`pose_law`
is that arithmetic in one call, from Pinocchio's results on the controller's own nominal
model (the world-aligned frame Jacobian, the end effector's placement, ``M(q)``'s upper
triangle, ``G(q)``):

- the pose error of :meth:`~forcelab.controllers.task_space.PoseTask.errors`: ``e = [x_d −
  x; −R log(R_dᵀ R)]``, ``ė = [ẋ_d − J_v q̇; −J_ω q̇]`` in the task frame (:func:`log3`, the
  SO(3) logarithm);
- the task force ``F = S (K e + D ė (+ ẍ_d)) (+ f)`` with ``S = Λ(q)`` (Khatib's
  operational-space law, Eq. (26): ``Λ = (J M⁻¹ Jᵀ + μ² I)⁻¹``) or ``S = I`` (Hogan's
  impedance), ``f`` Hogan's feed-forward ``f_d`` or Chiaverini & Sciavicco's PI loop ``f_d +
  K_F e_f + K_I ∫e_f`` (the integral clamped as :class:`~forcelab.filters.Integrator`);
- ``τ = Jᵀ F + G(q) + Nᵀ τ₀`` with the dynamically consistent null space (Khatib, Eq. (54))
  and the posture torque ``τ₀ = K₀ (q_n − q) − D₀ q̇`` (``K₀, D₀`` per joint, or scaled by
  ``diag M``).

The solves are Cholesky factorisations of ``M`` and of ``J M⁻¹ Jᵀ + μ² I`` (both symmetric
positive definite), written out here: the same floats on every machine, where LAPACK's
``dgesv`` (the numpy forms') may differ by kernel in the last bits. The numpy forms stay the
reference, equal to rounding (``tests/test_task_space_compiled.py``).

``cache=True``: compiled once per machine and environment; the laws import this module on
their first compiled step.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from forcelab.controllers.parallel_force_compiled import pi_force_rows

_jit = numba.njit(cache=True, nogil=True)

#: The sources this module's kernels compile in (their digests): numba's cache sees only
#: this file's own stamp, so a change there must change this file too
#: (``tests/test_architecture.py`` checks them; the failure gives the new values).
KERNEL_SOURCES = {
    "forcelab.controllers.parallel_force_compiled": "fc4bf34c3a4c",
}

#: Where the logarithm takes its axis from the symmetric part (within this of π [rad]).
NEAR_PI = 1e-2


@_jit
def log3(R, w):
    """``θ u`` of the rotation ``R`` into ``w`` (3,), ``θ ∈ [0, π]``: the SO(3) logarithm,
    within 1e-14 of the exact ``θ u`` at every angle (Pinocchio's ``log3``: within 1e-12,
    3e-11 near π; ``tests/test_task_space_compiled.py``).
    ``θ = atan2(sin θ, cos θ)`` with ``sin θ = ‖vee(R − Rᵀ)‖/2``, ``cos θ = (tr R − 1)/2``
    (well conditioned at every angle, where ``acos`` is not near π); away from π ``w = θ/(2
    sin θ) vee(R − Rᵀ)`` (``1 + θ²/6`` for ``θ/sin θ`` near 0); near π the axis from the
    symmetric part ``(R + Rᵀ)/2 − cos θ I = (1 − cos θ) u uᵀ``: its largest diagonal entry
    gives ``|u_b|`` (the sign of ``vee(R − Rᵀ)_b``), the column ``b`` the others."""
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    v0, v1, v2 = R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]
    s = 0.5 * math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    theta = math.atan2(s, c)
    if theta < math.pi - NEAR_PI:
        t = theta / s if theta > 1e-4 else 1.0 + theta * theta / 6.0
        w[0], w[1], w[2] = 0.5 * t * v0, 0.5 * t * v1, 0.5 * t * v2
        return
    b = 0
    for i in range(1, 3):
        if R[i, i] > R[b, b]:
            b = i
    one_c = 1.0 - c
    d = (R[b, b] - c) / one_c
    ub = math.sqrt(d) if d > 0.0 else 0.0
    if (v0, v1, v2)[b] < 0.0:
        ub = -ub
    for i in range(3):
        w[i] = theta * (ub if i == b else (R[i, b] + R[b, i]) / (2.0 * one_c * ub))


@_jit
def _cholesky(A, L):
    """``A = L Lᵀ`` of the symmetric ``A`` (its upper triangle read) into ``L`` (lower);
    False where ``A`` is not positive definite."""
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        L[j, j] = math.sqrt(s)
        for i in range(j + 1, n):
            s = A[j, i]                          # the upper triangle: A[i, j] = A[j, i]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / L[j, j]
    return True


@_jit
def _chol_solve(L, B):
    """``(L Lᵀ)⁻¹ B`` in place on ``B`` (n, m)."""
    n, m = B.shape
    for c in range(m):
        for i in range(n):
            s = B[i, c]
            for k in range(i):
                s -= L[i, k] * B[k, c]
            B[i, c] = s / L[i, i]
        for i in range(n - 1, -1, -1):
            s = B[i, c]
            for k in range(i + 1, n):
                s -= L[k, i] * B[k, c]
            B[i, c] = s / L[i, i]


@_jit
def _mm(A, B, out):
    """``A B`` into ``out``, each entry summed in index order."""
    for r in range(A.shape[0]):
        for c in range(B.shape[1]):
            a = 0.0
            for k in range(A.shape[1]):
                a += A[r, k] * B[k, c]
            out[r, c] = a


@_jit
def _mtm(A, B, out):
    """``Aᵀ B`` into ``out``, each entry summed in index order."""
    for r in range(A.shape[1]):
        for c in range(B.shape[1]):
            a = 0.0
            for k in range(A.shape[0]):
                a += A[k, r] * B[k, c]
            out[r, c] = a


@_jit
def _mv(A, x, out):
    """``A x`` into ``out``, each entry summed in index order."""
    for r in range(A.shape[0]):
        a = 0.0
        for c in range(A.shape[1]):
            a += A[r, c] * x[c]
        out[r] = a


@_jit
def _mtv(A, x, out):
    """``Aᵀ x`` into ``out``, each entry summed in index order."""
    for c in range(A.shape[1]):
        a = 0.0
        for r in range(A.shape[0]):
            a += A[r, c] * x[r]
        out[c] = a


@_jit
def pose_law(Jw, pWE, RWE, RTW, pWT, Mu, G, q, v, xr, xdr, xdd, Rd, fr, fm, K, D, shaped,
             tracking, feed, nf, pi, Kf, Ki, integ, lim, elapsed, redundant, qn, K0, D0,
             scaled, mu2, tau, e, norm):
    """``τ`` (n,) of a full-pose law into ``tau``, its pose error into ``e`` (6,); False
    where ``M`` (``Mu``: its upper triangle is read) is not positive definite.

    ``Jw`` (6, n), ``pWE``, ``RWE``: Pinocchio's world-aligned frame Jacobian and the end
    effector's placement; ``RTW``, ``pWT``: the task frame. ``xr, xdr, xdd``: the reference
    (``xdr`` read where ``tracking``, ``xdd`` added to ``K e + D ė`` where ``feed``);
    ``Rd``: the desired orientation. ``shaped``: ``F = Λ (K e + D ė)`` (else ``K e + D
    ė``); ``nf`` > 0: the task force on the first ``nf`` rows, ``fr`` or, with ``pi``, the
    PI loop on the measured ``fm`` (``integ`` advanced by ``elapsed · e_f`` in place,
    clamped to ``±lim``, ``norm[0] = ‖∫e_f‖``). ``redundant``: plus ``Nᵀ τ₀``, ``τ₀ = K₀
    (q_n − q) − D₀ q̇``, ``K₀, D₀`` times ``diag M`` where ``scaled``."""
    n = q.shape[0]
    J = np.empty((6, n))
    for r in range(3):
        for j in range(n):
            a, b = 0.0, 0.0
            for c in range(3):
                a += RTW[r, c] * Jw[c, j]
                b += RTW[r, c] * Jw[3 + c, j]
            J[r, j], J[3 + r, j] = a, b
    R, E = np.empty((3, 3)), np.empty((3, 3))
    _mm(RTW, RWE, R)                                   # R_TE
    _mtm(Rd, R, E)                                     # R_dᵀ R
    w, x, Rw = np.empty(3), np.empty(3), np.empty(3)
    log3(E, w)
    _mv(RTW, pWE - pWT, x)
    _mv(R, w, Rw)
    twist, ed = np.empty(6), np.empty(6)
    _mv(J, v, twist)
    for r in range(3):
        e[r], e[3 + r] = xr[r] - x[r], -Rw[r]
        ed[r], ed[3 + r] = (xdr[r] if tracking else 0.0) - twist[r], -twist[3 + r]
    acc = np.empty(6)
    for r in range(6):
        a = 0.0
        for c in range(6):
            a += K[r, c] * e[c] + D[r, c] * ed[c]
        acc[r] = a + (xdd[r] if feed and r < 3 else 0.0)
    Lam = np.empty((6, 6))
    MiJt = np.empty((n, 6))
    if shaped or redundant:
        L = np.zeros((n, n))
        if not _cholesky(Mu, L):
            return False
        MiJt[:, :] = J.T
        _chol_solve(L, MiJt)                           # M⁻¹ Jᵀ
        A = np.empty((6, 6))
        _mm(J, MiJt, A)                                # J M⁻¹ Jᵀ
        for r in range(6):
            for c in range(6):
                Lam[r, c] = 0.5 * (A[r, c] + A[c, r]) + (mu2 if r == c else 0.0)
        L6 = np.zeros((6, 6))
        if not _cholesky(Lam, L6):
            return False
        Lam[:, :] = np.eye(6)
        _chol_solve(L6, Lam)                           # Λ = (J M⁻¹ Jᵀ + μ² I)⁻¹
    F = np.empty(6)
    if shaped:
        _mv(Lam, acc, F)
    else:
        F[:] = acc
    if nf > 0 and pi:
        pi_force_rows(fr, fm, Kf, Ki, integ, lim, elapsed, nf, np.empty(nf), F, norm)
    elif nf > 0:
        for r in range(nf):
            F[r] += fr[r]
    _mtv(J, F, tau)
    for j in range(n):
        tau[j] += G[j]
    if redundant:                                      # + Nᵀτ₀ = τ₀ − Jᵀ Λ (M⁻¹Jᵀ)ᵀ τ₀
        t0, y, z, Jz = np.empty(n), np.empty(6), np.empty(6), np.empty(n)
        for j in range(n):
            m = Mu[j, j] if scaled else 1.0
            t0[j] = (K0[j] * m) * (qn[j] - q[j]) - (D0[j] * m) * v[j]
        _mtv(MiJt, t0, y)
        _mv(Lam, y, z)                                 # J̄ᵀ τ₀, once
        _mtv(J, z, Jz)
        for j in range(n):
            tau[j] += t0[j] - Jz[j]
    return True
