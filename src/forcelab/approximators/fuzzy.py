"""Fuzzy basis functions (Wang's universal approximator): Gaussian memberships, product
inference and centre-average defuzzification.

Paper A, §3.2 and Appendix II (`du-zhu-soft-sensor-force-position.txt`): seven Gaussian
memberships ``μ_k(x) = exp(−(x − c_k)² / 0.2831)`` with centres
``c ∈ {−2, −4/3, −2/3, 0, 2/3, 4/3, 2}`` on each input (the printed exponent is garbled;
we read it as 2). The rule base is the full grid of memberships, so with centre-average
defuzzification the basis ``ξ_l = Π_i μ_{l_i}(x_i) / Σ_l Π_i μ_{l_i}(x_i)`` is normalised
(``Σ ξ = 1``), and ``y = θᵀ ξ(x)``.

:meth:`FuzzyBasis.basis` and :meth:`FuzzyBasis.evaluate` are one compiled call each
(:func:`~forcelab.approximators.compiled.fuzzy_basis`); :meth:`FuzzyBasis.memberships` and
:func:`basis_numpy` are the same formula in numpy (equal to rounding).
"""

from __future__ import annotations

from functools import reduce

import numpy as np

from forcelab.validation import as_array, as_vector, count, positive

APPENDIX_II_CENTRES = (-2.0, -4.0 / 3.0, -2.0 / 3.0, 0.0, 2.0 / 3.0, 4.0 / 3.0, 2.0)
APPENDIX_II_SPREAD = 0.2831  # the denominator of Appendix II: exp(-(x-c)^2 / 0.2831)
_k = None  # forcelab.approximators.compiled, imported (numba) when the first basis is built


def _kernels():
    global _k
    import forcelab.approximators.compiled as _k
    return _k


def _outer(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.outer(a, b).ravel()`` for vectors: the same products, without its wrapper."""
    return (a[:, None] * b[None, :]).ravel()


class FuzzyBasis:
    """Normalised fuzzy basis over ``n_inputs`` inputs.

    Parameters
    ----------
    n_inputs : int
    centres : sequence of float
        Membership centres, shared by every input (default: Appendix II).
    spread : float
        Denominator ``s`` of ``exp(−(x − c)²/s)`` (default 0.2831, Appendix II).
    n_outputs : int
        Outputs of ``θᵀ ξ``; ``θ`` has shape (n_rules, n_outputs).
    """

    def __init__(self, n_inputs: int, centres=APPENDIX_II_CENTRES, spread=APPENDIX_II_SPREAD,
                 n_outputs: int = 1, theta0=None):
        self.n = count(n_inputs, "FuzzyBasis n_inputs")
        self.centres = as_vector(centres, None, "fuzzy membership centres")
        if self.centres.size < 2:
            raise ValueError("fuzzy membership centres must be a vector of >= 2 values")
        self.spread = positive(spread, "fuzzy membership spread")
        self._centre_row = self.centres[None, :]
        self._lo, self._hi = self.centres[0], self.centres[-1]
        self.n_rules = self.centres.size ** self.n
        self.p = count(n_outputs, "FuzzyBasis n_outputs")
        if theta0 is None:
            self._theta0 = np.zeros((self.n_rules, self.p))
        else:
            theta0 = as_array(theta0, "FuzzyBasis theta0")
            if theta0.size != self.n_rules * self.p:
                raise ValueError(f"FuzzyBasis theta0 needs {self.n_rules}x{self.p} values (the "
                                 f"rules of {self.centres.size} centres on {self.n} inputs x "
                                 f"outputs), got shape {theta0.shape}")
            self._theta0 = theta0.reshape(self.n_rules, self.p)
        self.xi = np.zeros(self.n_rules)  # ξ of the last evaluate
        _k or _kernels()
        self.reset()

    def reset(self) -> None:
        self.theta = self._theta0.copy()

    def memberships(self, x: np.ndarray) -> np.ndarray:
        """``μ_k(x_i)``, shape (n_inputs, n_memberships)."""
        if x.shape != (self.n,):
            raise ValueError(f"fuzzy input must have shape ({self.n},), got {x.shape}")
        return np.exp(-((x[:, None] - self._centre_row) ** 2) / self.spread)

    def basis(self, x: np.ndarray) -> np.ndarray:
        """Normalised rule firing strengths ``ξ(x)``, shape (n_rules,), summing to 1 (a new
        array).

        The grid product normalises factor by factor: ``Σ_l Π_i μ = Π_i Σ_k μ_k(x_i)``.
        Inputs far outside the centres are clipped to the outermost centre so the basis
        never degenerates to 0/0. One compiled call (:func:`basis_numpy` in numpy).
        """
        if x.shape != (self.n,):
            self.memberships(x)  # raises
        out = np.empty(self.n_rules)
        _k.fuzzy_basis(x, self.centres, self.spread, self.theta, out)
        return out

    def evaluate(self, x: np.ndarray, xi: np.ndarray | None = None) -> float:
        """The first output ``θ[:, 0]ᵀ ξ(x)`` as a float, with ``ξ(x)`` written into ``xi``
        (float (n_rules,), default :attr:`xi`): :meth:`basis` and the output in one
        compiled call."""
        if x.shape != (self.n,):
            self.memberships(x)  # raises
        return _k.fuzzy_basis(x, self.centres, self.spread, self.theta,
                              self.xi if xi is None else xi)

    def output(self, xi: np.ndarray) -> float:
        """``θ[:, 0]ᵀ ξ`` for a basis ``xi`` formed by :meth:`basis` or :meth:`evaluate` (of
        this basis or one of the same rules), as a float (one compiled call)."""
        return _k.dot_first(self.theta, xi)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self.theta.T @ self.basis(x)

    def integrate(self, dt: float, d_theta) -> None:
        """One explicit-Euler step of an adaptive law ``θ̇``."""
        self.theta += dt * d_theta.reshape(self.theta.shape)


def basis_numpy(fb: FuzzyBasis, x: np.ndarray) -> np.ndarray:
    """:meth:`FuzzyBasis.basis` in numpy: the clipped inputs' memberships, normalised per
    input, and their ``kron`` product (Appendix II; the reference of the compiled form)."""
    x = np.minimum(np.maximum(x, fb._lo), fb._hi)
    mu = fb.memberships(x)
    mu = mu / mu.sum(axis=1, keepdims=True)
    return reduce(_outer, mu)
