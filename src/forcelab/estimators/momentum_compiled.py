"""The generalized-momentum observer's update as one compiled call (numba).

:meth:`~forcelab.estimators.MomentumObserver.update` is eight numpy calls on ``nq``-vectors
and two matrix products per tick, about 10 µs of dispatch for some 30 flops on the 2-link
arms (Paper A's improved variants call it every tick). :func:`momentum_update` is the same
update in one loop from Pinocchio's results on the observer's nominal model (``C(q, q̇)``,
``G(q)``, ``M(q)``'s upper triangle): the products summed in index order, equal to the numpy
form (BLAS's order) to rounding (``tests/test_estimation.py``).

``cache=True``: compiled once per machine and environment; the observer imports this module
at its first compiled update.
"""

from __future__ import annotations

import numba

_jit = numba.njit(cache=True, nogil=True)


@_jit
def momentum_update(w, tau, C, v, G, tau_c, dt, L, p0, Mu, out):
    """De Luca & Mattone's observer, one explicit-Euler step: ``w += dt (τ + Cᵀ q̇ − G −
    τ̂_c)`` in place, then ``τ̂_c = L (p(0) − M q̇ + w)`` into ``out`` (``Mu``: ``M``'s upper
    triangle is read)."""
    n = v.shape[0]
    for i in range(n):
        a = 0.0
        for j in range(n):
            a += C[j, i] * v[j]
        w[i] += dt * (tau[i] + a - G[i] - tau_c[i])
    for i in range(n):
        a = 0.0
        for j in range(n):
            a += (Mu[i, j] if i <= j else Mu[j, i]) * v[j]
        out[i] = L[i] * (p0[i] - a + w[i])
