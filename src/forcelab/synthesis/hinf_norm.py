"""H∞ norm of a stable continuous-time state-space system by Hamiltonian bisection.

``‖G‖∞ < γ`` (``A`` Hurwitz, ``σ_max(D) < γ``) iff the Hamiltonian

``H = [[A + B R⁻¹ DᵀC, B R⁻¹ Bᵀ], [−Cᵀ(I + D R⁻¹ Dᵀ) C, −(A + B R⁻¹ DᵀC)ᵀ]]``,
``R = γ² I − DᵀD``, has no eigenvalue on the imaginary axis (Boyd, Balakrishnan & Kabamba
1989). Independent of any LMI.
"""

from __future__ import annotations

import numpy as np

_IMAG_TOL = 1e-8


def hinf_norm_below(A, B, C, D, gamma: float) -> bool:
    """True if ``‖C(sI − A)⁻¹B + D‖∞ < γ`` (``A`` must be Hurwitz)."""
    if np.max(np.linalg.eigvals(A).real) >= 0:
        return False
    if np.linalg.norm(D, 2) >= gamma:
        return False
    R = gamma**2 * np.eye(D.shape[1]) - D.T @ D
    Ri = np.linalg.inv(R)
    Ah = A + B @ Ri @ D.T @ C
    H = np.block([[Ah, B @ Ri @ B.T],
                  [-C.T @ (np.eye(D.shape[0]) + D @ Ri @ D.T) @ C, -Ah.T]])
    ev = np.linalg.eigvals(H)
    scale = max(1.0, np.max(np.abs(ev)))
    return not np.any(np.abs(ev.real) < _IMAG_TOL * scale)


def hinf_norm(A, B, C, D, rtol: float = 1e-7) -> float:
    """``‖G‖∞`` by bisection on :func:`hinf_norm_below`; ``inf`` if ``A`` is not Hurwitz."""
    A, B, C, D = (np.atleast_2d(np.asarray(x, float)) for x in (A, B, C, D))
    ev = np.linalg.eigvals(A)
    # a pole on the axis to rounding (an uncontrollable integrator) is not Hurwitz either
    if np.max(ev.real) >= -1e-12 * max(1.0, np.max(np.abs(ev))):
        return float("inf")
    # Lower bound: σ_max at DC, at ∞ (D) and at the modal frequencies.
    lo = np.linalg.norm(D, 2)
    for w in np.concatenate([[0.0], np.abs(ev.imag), np.abs(ev)]):
        G = C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B) + D
        lo = max(lo, np.linalg.norm(G, 2))
    hi = max(2.0 * lo, 1e-12)
    while not hinf_norm_below(A, B, C, D, hi):
        hi *= 2.0
        if hi > 1e150:              # a loop at the edge of stability: the peak is unbounded
            return float("inf")
    lo = max(lo, 0.0)
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if hinf_norm_below(A, B, C, D, mid):
            hi = mid
        else:
            lo = mid
    return float(hi)
