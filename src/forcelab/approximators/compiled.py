"""Compiled kernels of the approximators' bases and of their gradient laws (numba).

Paper A's controllers (`du-zhu-soft-sensor-force-position.txt`) run, per task direction and
per tick, an RBF network of 5 nodes on 2–3 inputs and fuzzy bases of 7–343 rules. As numpy
calls these are a dozen calls of 0.5–1.5 µs each on arrays of 2–25 entries, where each
call's overhead exceeds its arithmetic. Each kernel here is one call that does the whole
formula in one loop:

- :func:`gaussian_output`: Appendix I, ``ξ_j = exp(−‖z − c_j‖²/b_j²)`` into a buffer and
  ``ŷ = Σ_j Ŵ_j0 ξ_j``;
- :func:`rbf_gradient_step`: Eq. (6-a, c, d) (and (6-b, e, f), the same law on ``ĥ``) for
  one output and a scalar error ``e``: ``Ŵ̇_j = −η_w ξ_j e``, ``ĉ̇_j = −η_c (Ŵ_j e) ∂ξ_j/∂c_j``
  with ``∂ξ_j/∂c_j = 2ξ_j(z − c_j)/b_j²``, ``b̂̇_j = −η_b (Ŵ_j e) ∂ξ_j/∂b_j`` with
  ``∂ξ_j/∂b_j = 2ξ_j‖z − c_j‖²/b_j³``, and the explicit-Euler step in place (widths kept
  above ``min_width``), optionally forming ``ξ`` first (Appendix I) and returning ``ŷ``;
- :func:`fuzzy_basis`: Appendix II, the memberships ``μ_k(x_i) = exp(−(x_i − c_k)²/s)`` of
  the clipped inputs, normalised per input, and their grid product ``ξ_l = Π_i μ̄_{l_i}``;
- :func:`fuzzy_step`: Eq. (13-a…f)'s Euler step ``θ̂_l += dt (c ξ_l)`` with ``c = −η σ r``.

Every derivative is evaluated from the parameters before the step: row ``j`` of the RBF
kernel reads all of node ``j``'s old parameters before it writes any, and nodes are
independent. The arithmetic is the numpy forms' (:mod:`forcelab.approximators.rbf`,
:mod:`forcelab.approximators.fuzzy`, :mod:`forcelab.adaptive_laws`) in the same order; only
the sums (a loop, not einsum's or BLAS's order) and ``exp`` (libm, not numpy's SIMD) may
differ in the last bits (``tests/test_approximators.py``: 1e-12 relative on random inputs).

``cache=True``: compiled once per machine and environment, then loaded from numba's cache
(``docs/performance.md``, "Paper A's and C's laws"). The approximators import this module
when the first network or basis is built, not when forcelab is.
"""

from __future__ import annotations

import numba
import numpy as np

_jit = numba.njit(cache=True, nogil=True)


@_jit
def gaussian_output(z, centres, widths, weights, xi):
    """Appendix I: ``ξ_j = exp(−‖z − c_j‖²/b_j²)`` written into ``xi`` (m,); returns
    ``Σ_j Ŵ_j0 ξ_j`` (the first output)."""
    m, n = centres.shape
    y = 0.0
    for j in range(m):
        ss = 0.0
        for i in range(n):
            d = z[i] - centres[j, i]
            ss += d * d
        b = widths[j]
        xi[j] = np.exp(-ss / (b * b))
        y += weights[j, 0] * xi[j]
    return y


@_jit
def rbf_gradient_step(z, centres, widths, weights, xi, e, dt, eta_w, eta_c, eta_b, min_width,
                      form_xi):
    """Eq. (6-a, c, d) for one output, scalar ``e``: one explicit-Euler step in place.

    With ``form_xi`` the basis ``ξ(z)`` of Appendix I is first written into ``xi`` from the
    current parameters; otherwise ``xi`` is the caller's (formed at the same parameters).
    Returns ``Σ_j Ŵ_j0 ξ_j`` before the step.
    """
    m, n = centres.shape
    y = 0.0
    for j in range(m):
        b = widths[j]
        if form_xi:
            ss = 0.0
            for i in range(n):
                d = z[i] - centres[j, i]
                ss += d * d
            xi[j] = np.exp(-ss / (b * b))
        w = weights[j, 0]
        y += w * xi[j]
        g = w * e                                            # (Ŵ e)_j
        weights[j, 0] = w + dt * (-eta_w * (xi[j] * e))      # Eq. (6-a): −η_w ξ eᵀ
        if eta_c != 0.0 or eta_b != 0.0:
            kc = 2.0 * (xi[j] / (b * b))
            ss = 0.0
            for i in range(n):
                d = z[i] - centres[j, i]
                ss += d * d
                if eta_c != 0.0:                             # Eq. (6-c): 2ξ_j(z − c_j)/b_j²
                    centres[j, i] += dt * (((-eta_c) * g) * (kc * d))
            if eta_b != 0.0:                                 # Eq. (6-d): 2ξ_j‖z − c_j‖²/b_j³
                db = ((-eta_b) * g) * (2.0 * xi[j] * ss / b ** 3.0)
                bn = b + dt * db                             # np.maximum's: NaN stays NaN
                widths[j] = min_width if bn < min_width else bn
    return y


@_jit
def fuzzy_basis(x, centres, spread, theta, out):
    """Appendix II: the normalised grid basis ``ξ`` (K**n,) of the inputs ``x`` (n,) clipped
    to ``[c_0, c_{K−1}]``, written into ``out``; row-major over the inputs (input 0 slowest),
    as ``kron`` orders it. Returns ``Σ_l θ_l0 ξ_l`` (the first output)."""
    n, K = x.size, centres.size
    lo, hi = centres[0], centres[K - 1]
    mu = np.empty(K)
    size = 1
    for i in range(n):
        xc = x[i]                  # clipped as np.minimum(np.maximum(x, lo), hi): NaN stays
        if xc < lo:
            xc = lo
        elif xc > hi:
            xc = hi
        s = 0.0
        for k in range(K):
            d = xc - centres[k]
            mu[k] = np.exp(-(d * d) / spread)
            s += mu[k]
        for k in range(K):
            mu[k] = mu[k] / s
        if i == 0:
            for k in range(K):
                out[k] = mu[k]
        else:                      # out[l K + k] = out[l] μ_k, backwards: in place
            for l in range(size - 1, -1, -1):
                p = out[l]
                for k in range(K - 1, -1, -1):
                    out[l * K + k] = p * mu[k]
        size *= K
    y = 0.0
    for l in range(size):
        y += theta[l, 0] * out[l]
    return y


@_jit
def fuzzy_step(theta, xi, c, dt):
    """Eq. (13)'s explicit-Euler step in place: ``θ̂_l0 += dt (c ξ_l)``, ``c = −η σ r``."""
    for l in range(xi.size):
        theta[l, 0] += dt * (c * xi[l])


@_jit
def dot_first(theta, xi):
    """``Σ_l θ_l0 ξ_l``: the first output ``θ[:, 0]ᵀ ξ``."""
    y = 0.0
    for l in range(xi.size):
        y += theta[l, 0] * xi[l]
    return y


@_jit
def sum_squares(x):
    """``Σ_l x_l²`` summed in index order (the normalised laws' ``ξᵀξ``: the same float in
    every kernel and on every machine, where a BLAS dot product's order is its kernel's)."""
    s = 0.0
    for v in x:
        s += v * v
    return s
