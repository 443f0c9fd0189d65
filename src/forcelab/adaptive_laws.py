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

from forcelab.approximators.rbf import MIN_WIDTH

_k = None  # forcelab.approximators.compiled (numba), imported on the first compiled step


def _kernels():
    global _k
    import forcelab.approximators.compiled as _k
    return _k


def rbf_gradient_step(net, z: np.ndarray, e, dt: float, eta_w: float, eta_c: float = 0.0,
                      eta_b: float = 0.0, xi: np.ndarray | None = None) -> float | None:
    """Paper A, Eq. (6-a…f): ``Ŵ̇ = −η_w ξ eᵀ``, ``ĉ̇_j = −η_c (Ŵ e)_j ∂ξ_j/∂c_j``,
    ``b̂̇_j = −η_b (Ŵ e)_j ∂ξ_j/∂b_j``.

    ``net`` is an :class:`~forcelab.approximators.RBFNetwork`; ``e`` has one entry per output;
    ``xi`` is ``ξ(z)`` at the current parameters (``None``: formed here).

    One output and a float ``e`` (every Paper A law) take one compiled call that forms ``ξ``
    (when not given), the three derivatives and the Euler step in place
    (:func:`~forcelab.approximators.compiled.rbf_gradient_step`; the numpy form below to
    rounding, ``tests/test_approximators.py``) and return the output ``Ŵ[:, 0]ᵀξ`` before the
    step (``ŷ`` of the tick, with ``ξ`` left in ``net.xi`` when formed here). Otherwise the
    numpy form, returning ``None``.
    """
    if net.p == 1 and isinstance(e, (float, int)) and z.shape == (net.n,):
        return (_k or _kernels()).rbf_gradient_step(
            z, net.centres, net.widths, net.weights, net.xi if xi is None else xi, float(e),
            dt, eta_w, eta_c, eta_b, MIN_WIDTH, xi is None)
    xi = net.basis(z) if xi is None else xi
    e = np.atleast_1d(np.asarray(e, float))
    g = net.weights @ e  # (m,): the sensitivity of e·ŷ to node j's activation
    dc = -eta_c * g[:, None] * net.dbasis_dcentres(z, xi) if eta_c else None
    db = -eta_b * g * net.dbasis_dwidths(z, xi) if eta_b else None
    net.integrate(dt, -eta_w * np.outer(xi, e), dc, db)


def fuzzy_gradient_step(basis, xi: np.ndarray, e: float, dt: float, eta: float,
                        regressor: float = 1.0) -> None:
    """Paper A, Eq. (13-a…f): ``θ̂̇ = −η σ ξ r`` (``r`` = ``ẍ_eq``, ``ẋ_eq`` or 1).

    ``basis`` is a :class:`~forcelab.approximators.FuzzyBasis`, ``xi`` its basis at the
    current input (computed once per tick by the caller). One output: one compiled call,
    ``θ̂_l += dt (c ξ_l)`` with ``c = −η e r`` (:func:`~forcelab.approximators.compiled.
    fuzzy_step`: the numpy form's operations, bitwise); otherwise
    ``basis.integrate(dt, c ξ)``.
    """
    c = -eta * e * regressor
    if basis.p == 1:
        (_k or _kernels()).fuzzy_step(basis.theta, xi, float(c), dt)
    else:
        basis.integrate(dt, c * xi)


#: ``ε`` of the normalised supervised laws' ``η_T / (ξᵀξ + ε)``.
NORMALISED_EPS = 1e-3


def normalised_rate(eta: float, xi: np.ndarray) -> float:
    """``η / (ξᵀξ + ε)``, the rate of a normalised-gradient (supervised) law, with ``ξᵀξ``
    summed in index order (:func:`~forcelab.approximators.compiled.sum_squares`, the float
    the compiled subsystems form)."""
    return eta / ((_k or _kernels()).sum_squares(xi) + NORMALISED_EPS)
