"""Solves with the tiny matrices of the controllers, without numpy's per-call cost.

A 2×2 ``np.linalg.solve`` costs 5–10 µs of dispatch for a dozen flops; the controllers make
several per tick (Paper B's split ``Λ = (J_φ M_e⁻¹ J_φᵀ)⁻¹``, the task-space laws' ``Λ``).
Here the 1×1 and 2×2 cases are closed forms in plain floats (a Cholesky factorisation for
the symmetric positive-definite ones, the numerically stable route for them; pivoted
elimination for the general ones), larger ones call LAPACK directly through SciPy's thin
wrappers (``dposv``: Cholesky factor and solve in one call; ``dgesv``: what
``np.linalg.solve`` calls), 5–8× cheaper than numpy's checked wrappers on a 7×7. Same results
as ``np.linalg.solve`` / ``np.linalg.inv`` up to rounding; ``solve`` above 2×2 is
``np.linalg.solve``'s LAPACK routine itself (``tests/test_small_linalg.py``).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg.lapack import dgesv, dposv


def solve_spd(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A⁻¹ B`` for a symmetric positive-definite ``A`` (n, n), ``B`` (n,) or (n, k).

    n ≤ 2: Cholesky ``A = L Lᵀ`` in floats; otherwise LAPACK's ``potrf``/``potrs``. A matrix
    that is not positive definite raises ``numpy.linalg.LinAlgError`` (as LAPACK's does)."""
    n = A.shape[0]
    if n == 1:
        a = float(A[0, 0])
        if not a > 0:
            raise np.linalg.LinAlgError(f"matrix not positive definite: {a!r}")
        return B / a
    if n == 2:
        a, b, d = float(A[0, 0]), float(A[1, 0]), float(A[1, 1])
        if not a > 0:
            raise np.linalg.LinAlgError(f"matrix not positive definite: leading entry {a!r}")
        l11 = math.sqrt(a)
        l21 = b / l11
        r = d - l21 * l21
        if not r > 0:
            raise np.linalg.LinAlgError("matrix not positive definite (2x2 Schur complement "
                                        f"{r!r})")
        l22 = math.sqrt(r)
        out = np.empty(B.shape)
        if B.ndim == 1:
            y0 = B[0] / l11
            x1 = (B[1] - l21 * y0) / l22 / l22
            out[0], out[1] = (y0 - l21 * x1) / l11, x1
            return out
        for k in range(B.shape[1]):
            y0 = B[0, k] / l11
            x1 = (B[1, k] - l21 * y0) / l22 / l22
            out[0, k], out[1, k] = (y0 - l21 * x1) / l11, x1
        return out
    _, x, info = dposv(A, B)
    if info:
        raise np.linalg.LinAlgError(f"matrix not positive definite (LAPACK dposv info {info})"
                                    if info > 0 else f"dposv: bad argument {-info}")
    return x


def solve(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A⁻¹ B`` for a general square ``A`` (n, n), ``B`` (n,) or (n, k): ``np.linalg.solve``.

    n ≤ 2: Gaussian elimination with partial pivoting in floats (LAPACK's ``getrf``/``getrs``
    route, without its call cost); otherwise ``np.linalg.solve``. A singular ``A`` raises
    ``numpy.linalg.LinAlgError``."""
    n = A.shape[0]
    if n == 1:
        a = float(A[0, 0])
        if a == 0.0:
            raise np.linalg.LinAlgError("Singular matrix")
        return B / a
    if n != 2:
        return lapack_solve(A, B)
    (a, b), (c, d) = A.tolist()
    swap = abs(c) > abs(a)
    if swap:                                   # pivot: the larger first-column entry on top
        a, b, c, d = c, d, a, b
    if a == 0.0:
        raise np.linalg.LinAlgError("Singular matrix")
    m = c / a
    r = d - m * b
    if r == 0.0 or not math.isfinite(r):
        raise np.linalg.LinAlgError("Singular matrix")
    if B.ndim == 1:                            # a vector (the hot path): in floats
        b0, b1 = B.tolist()
        if swap:
            b0, b1 = b1, b0
        x1 = (b1 - m * b0) / r
        return np.array(((b0 - b * x1) / a, x1))
    out = np.empty(B.shape)
    cols = ((slice(None),) if B.ndim == 1 else
            tuple((slice(None), k) for k in range(B.shape[1])))
    for col in cols:
        bk = B[col]
        b0, b1 = (float(bk[1]), float(bk[0])) if swap else (float(bk[0]), float(bk[1]))
        x1 = (b1 - m * b0) / r
        o = out[col]
        o[0], o[1] = (b0 - b * x1) / a, x1
    return out


def lapack_solve(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``np.linalg.solve(A, B)``, bitwise (the same LAPACK ``dgesv``), without its wrapper's
    checks: for the task-space laws' 6×6 and 7×7 systems, whose results stay unchanged."""
    _, _, x, info = dgesv(A, B)
    if info:
        raise np.linalg.LinAlgError("Singular matrix" if info > 0
                                    else f"dgesv: bad argument {-info}")
    # C order, as numpy returns it: a later product then takes the same BLAS path
    return x if x.ndim == 1 else np.ascontiguousarray(x)


def lapack_inv(A: np.ndarray) -> np.ndarray:
    """``np.linalg.inv(A)``, bitwise: numpy's inverse is ``dgesv`` on the identity, as here."""
    return lapack_solve(A, np.eye(A.shape[0]))


def inv_spd(A: np.ndarray) -> np.ndarray:
    """``A⁻¹`` of a symmetric positive-definite ``A``: closed form for n ≤ 2, else
    :func:`solve_spd` of the identity (a Cholesky solve, not a general inverse)."""
    n = A.shape[0]
    if n == 1:
        a = float(A[0, 0])
        if not a > 0:
            raise np.linalg.LinAlgError(f"matrix not positive definite: {a!r}")
        return np.array([[1.0 / a]])
    if n == 2:
        a, b, d = float(A[0, 0]), float(A[1, 0]), float(A[1, 1])
        det = a * d - b * b
        if not (a > 0 and det > 0):
            raise np.linalg.LinAlgError(f"matrix not positive definite (det {det!r})")
        return np.array([[d / det, -b / det], [-b / det, a / det]])
    return solve_spd(A, np.eye(n))
