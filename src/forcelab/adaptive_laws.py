"""Gradient adaptive laws of the approximators, shared by every adaptive controller/estimator.

All are of the Lyapunov-derived form ``θ̂̇ = −η · e · ∂ŷ/∂θ`` where ``e`` is the signal the
law is driven by (a sliding variable ``s``, or an estimation error for a supervised law) and
``ŷ`` the approximator's output. With ``θ̃ = θ − θ̂`` and a closed loop
``M ṡ + C s = −m s − ỹ + …`` the term ``−s θ̃ᵀ ∂ŷ/∂θ`` in ``V̇`` is cancelled exactly by this
sign, so ``V̇ ≤ −m s²`` (Paper A, Eq. (6) and Eq. (13); the printed laws carry a ``+``, which
does not give ``V̇ ≤ 0`` with the paper's own ``V``: see ``docs/du-zhu.md``).

Each law is integrated at the control rate by explicit Euler through the approximator's
``integrate``; every derivative is evaluated before any parameter moves.
"""

from __future__ import annotations

import numpy as np


def rbf_gradient_step(net, z: np.ndarray, e, dt: float, eta_w: float, eta_c: float = 0.0,
                      eta_b: float = 0.0, xi: np.ndarray | None = None) -> None:
    """Paper A, Eq. (6-a…f): ``Ŵ̇ = −η_w ξ eᵀ``, ``ĉ̇_j = −η_c (Ŵ e)_j ∂ξ_j/∂c_j``,
    ``b̂̇_j = −η_b (Ŵ e)_j ∂ξ_j/∂b_j``.

    ``net`` is an :class:`~forcelab.approximators.RBFNetwork`; ``e`` has one entry per output.
    """
    xi = net.basis(z) if xi is None else xi
    if isinstance(e, (float, int)) and net.p == 1:
        _rbf_gradient_step_scalar(net, z, float(e), dt, eta_w, eta_c, eta_b, xi)
        return
    e = np.atleast_1d(np.asarray(e, float))
    g = net.weights @ e  # (m,): the sensitivity of e·ŷ to node j's activation
    dc = -eta_c * g[:, None] * net.dbasis_dcentres(z, xi) if eta_c else None
    db = -eta_b * g * net.dbasis_dwidths(z, xi) if eta_b else None
    net.integrate(dt, -eta_w * np.outer(xi, e), dc, db)


def _rbf_gradient_step_scalar(net, z, e: float, dt, eta_w, eta_c, eta_b, xi) -> None:
    """:func:`rbf_gradient_step` for one output and a scalar ``e``: the same floating-point
    operations on the same values (bitwise equal), with ``z − c_j`` formed once for both
    derivatives and no ``outer``/``atleast_1d`` calls (``tests/test_approximators.py``)."""
    g = net.weights[:, 0] * e                          # (Ŵ e)_j
    d_w = (-eta_w * (xi * e))[:, None]                 # Eq. (6-a): −η_w ξ eᵀ
    dc = db = None
    if eta_c or eta_b:
        d = z - net.centres                            # z − c_j, row j
        b2 = net.widths**2
        if eta_c:                                      # Eq. (6-c): ∂ξ_j/∂c_j = 2ξ_j(z − c_j)/b_j²
            dc = ((-eta_c) * g)[:, None] * ((2.0 * (xi / b2))[:, None] * d)
        if eta_b:                                      # Eq. (6-d): ∂ξ_j/∂b_j = 2ξ_j‖z − c_j‖²/b_j³
            db = ((-eta_b) * g) * (2.0 * xi * np.einsum("ij,ij->i", d, d) / net.widths**3)
    net.integrate(dt, d_w, dc, db)


def fuzzy_gradient_step(basis, xi: np.ndarray, e: float, dt: float, eta: float,
                        regressor: float = 1.0) -> None:
    """Paper A, Eq. (13-a…f): ``θ̂̇ = −η σ ξ r`` (``r`` = ``ẍ_eq``, ``ẋ_eq`` or 1).

    ``basis`` is a :class:`~forcelab.approximators.FuzzyBasis`, ``xi`` its basis at the
    current input (computed once per tick by the caller).
    """
    basis.integrate(dt, (-eta * e * regressor) * xi)
