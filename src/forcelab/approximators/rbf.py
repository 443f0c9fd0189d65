"""Gaussian radial-basis-function network with adaptable weights, centres and widths.

``ξ_j(z) = exp(−‖z − c_j‖² / b_j²)``, ``y = Wᵀ ξ(z)``: Paper A, Appendix I
(`du-zhu-soft-sensor-force-position.txt`), also used by Paper B, Eqs. (22)–(30). We read
Appendix I's width "vector" ``b_j`` as one scalar width per hidden node (the printed formula
divides a squared norm by ``b_j²``).

The network holds its parameters as arrays; adaptive laws (in the estimators and
controllers) compute their time derivatives and call :meth:`RBFNetwork.integrate`.
:meth:`RBFNetwork.evaluate` is the fused form of :meth:`~RBFNetwork.basis` and the first
output for one call a tick (:mod:`forcelab.approximators.compiled`).
"""

from __future__ import annotations

import numpy as np

from forcelab.validation import as_array, as_vector, count, positive, positive_vector

#: The floor of the adapted widths ``b_j`` (:meth:`RBFNetwork.integrate`, Eq. (6-d)'s step).
MIN_WIDTH = 1e-3
_k = None  # forcelab.approximators.compiled, imported (numba) when the first network is built


def _kernels():
    global _k
    import forcelab.approximators.compiled as _k
    return _k


def gaussian_basis(z: np.ndarray, centres: np.ndarray, widths: np.ndarray) -> np.ndarray:
    """``ξ_j = exp(−‖z − c_j‖² / b_j²)`` for each hidden node ``j``, shape (m,)."""
    d = z[None, :] - centres
    return np.exp(-np.einsum("ij,ij->i", d, d) / widths**2)


class RBFNetwork:
    """An RBF network ``R^n → R^p`` with ``m`` Gaussian hidden nodes.

    Parameters
    ----------
    n_inputs, n_hidden, n_outputs : int
    centres : (m, n) array_like, optional
        Default: ``m`` points spread evenly on ``[−1, 1]`` along every input.
    widths : float or (m,) array_like
        ``b_j`` > 0.
    weights : (m, p) array_like, optional
        Default: zeros.
    """

    def __init__(self, n_inputs: int, n_hidden: int, n_outputs: int = 1, centres=None,
                 widths=1.0, weights=None):
        self.n = count(n_inputs, "RBF network n_inputs")
        self.m = count(n_hidden, "RBF network n_hidden (hidden nodes)")
        self.p = count(n_outputs, "RBF network n_outputs")
        if centres is None:
            centres = np.repeat(np.linspace(-1, 1, self.m)[:, None], self.n, axis=1)
        c = as_array(centres, "RBF centres")
        if c.shape != (self.m, self.n):
            raise ValueError(f"RBF centres must have shape ({self.m}, {self.n}), got {c.shape}")
        b = positive_vector(widths, self.m, "RBF widths")
        W = np.zeros((self.m, self.p)) if weights is None else as_array(weights, "RBF weights")
        if W.shape != (self.m, self.p):
            raise ValueError(f"RBF weights must have shape ({self.m}, {self.p}), got {W.shape}")
        self._init = (c.copy(), b.copy(), W.copy())
        self.xi = np.zeros(self.m)  # ξ of the last evaluate / fused gradient step
        _k or _kernels()
        self.reset()

    def reset(self) -> None:
        """Restore the initial parameters."""
        c, b, W = self._init
        self.centres, self.widths, self.weights = c.copy(), b.copy(), W.copy()

    def _check(self, z):
        if z.shape != (self.n,):
            raise ValueError(f"RBF input must have shape ({self.n},), got {z.shape}")

    def basis(self, z: np.ndarray) -> np.ndarray:
        """Hidden-layer output ``ξ(z)``, shape (m,)."""
        return gaussian_basis(z, self.centres, self.widths)

    def __call__(self, z: np.ndarray) -> np.ndarray:
        """Network output ``Wᵀ ξ(z)``, shape (p,)."""
        return self.weights.T @ self.basis(z)

    def evaluate(self, z: np.ndarray, xi: np.ndarray | None = None) -> float:
        """The first output ``Ŵ[:, 0]ᵀ ξ(z)`` as a float, with ``ξ(z)`` (Appendix I) written
        into ``xi`` (float (m,), default :attr:`xi`): :meth:`basis` and :meth:`__call__` in
        one compiled call (:func:`~forcelab.approximators.compiled.gaussian_output`; equal to
        them to rounding). ``z``: float (n,)."""
        if z.shape != (self.n,):
            self._check(z)
        return _k.gaussian_output(z, self.centres, self.widths, self.weights,
                                  self.xi if xi is None else xi)

    def dbasis_dcentres(self, z: np.ndarray, xi: np.ndarray | None = None) -> np.ndarray:
        """``∂ξ_j/∂c_j = 2 ξ_j (z − c_j)/b_j²``, shape (m, n) (row j: node j's centre)."""
        xi = self.basis(z) if xi is None else xi
        return 2.0 * (xi / self.widths**2)[:, None] * (z[None, :] - self.centres)

    def dbasis_dwidths(self, z: np.ndarray, xi: np.ndarray | None = None) -> np.ndarray:
        """``∂ξ_j/∂b_j = 2 ξ_j ‖z − c_j‖²/b_j³``, shape (m,)."""
        xi = self.basis(z) if xi is None else xi
        d = z[None, :] - self.centres
        return 2.0 * xi * np.einsum("ij,ij->i", d, d) / self.widths**3

    def integrate(self, dt: float, d_weights=None, d_centres=None, d_widths=None,
                  min_width: float = MIN_WIDTH) -> None:
        """One explicit-Euler step of the adaptive laws (widths kept above ``min_width``)."""
        if d_weights is not None:
            W = self.weights
            W += dt * (d_weights if np.shape(d_weights) == W.shape
                       else np.reshape(d_weights, W.shape))
        if d_centres is not None:
            self.centres += dt * d_centres
        if d_widths is not None:
            self.widths = np.maximum(self.widths + dt * d_widths, min_width)

    @classmethod
    def grid(cls, lows, highs, per_axis: int, n_outputs: int = 1, width_scale: float = 1.0):
        """Centres on a regular grid over the box ``[lows, highs]``, widths = grid spacing."""
        lows = as_vector(lows, None, "RBF grid lows")
        highs = as_vector(highs, None, "RBF grid highs")
        if highs.size != lows.size:
            raise ValueError(f"RBF grid lows and highs need one entry per input each, got "
                             f"{lows.size} and {highs.size}")
        per_axis = count(per_axis, "RBF grid per_axis")
        width_scale = positive(width_scale, "RBF grid width_scale")
        axes = [np.linspace(lo, hi, per_axis) for lo, hi in zip(lows, highs)]
        c = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, lows.size)
        spacing = np.max((highs - lows) / max(per_axis - 1, 1))
        return cls(lows.size, c.shape[0], n_outputs, c, width_scale * max(spacing, 1e-6))


class RBFBank:
    """``k`` independent :class:`RBFNetwork` s of one shape, each evaluated at its own input.

    Row ``i`` of every array is network ``i``: centres ``(k, m, n)``, widths ``(k, m)``,
    weights ``(k, m, p)``. One call evaluates all ``k`` networks (``ξ_ij = exp(−‖z_i −
    c_ij‖²/b_ij²)``, Appendix I of Paper A, as :func:`gaussian_basis`), so a decentralised
    controller with one network per joint (Paper B, Eqs. 22–30) pays numpy's per-call cost
    once per tick, not once per joint. Same values as ``k`` separate networks
    (``tests/test_approximators.py``).

    Parameters
    ----------
    nets : sequence of RBFNetwork
        The networks (their current parameters, one shape), copied into the bank; the bank's
        :meth:`reset` restores these.
    """

    def __init__(self, nets):
        nets = list(nets)
        if not nets or not all(isinstance(n, RBFNetwork) for n in nets):
            raise ValueError("RBFBank: nets must be a non-empty sequence of RBFNetwork, got "
                             f"{nets!r:.80}")
        shape = (nets[0].n, nets[0].m, nets[0].p)
        if any((n.n, n.m, n.p) != shape for n in nets):
            raise ValueError("RBFBank: the nets must share (n_inputs, n_hidden, n_outputs), got "
                             f"{sorted({(n.n, n.m, n.p) for n in nets})}")
        self.k = len(nets)
        self.n, self.m, self.p = shape
        self._init = (np.stack([n.centres for n in nets]), np.stack([n.widths for n in nets]),
                      np.stack([n.weights for n in nets]))
        self.reset()

    @classmethod
    def grid(cls, k: int, lows, highs, per_axis: int, n_outputs: int = 1,
             width_scale: float = 1.0) -> RBFBank:
        """``k`` copies of :meth:`RBFNetwork.grid` (zero weights)."""
        net = RBFNetwork.grid(lows, highs, per_axis, n_outputs, width_scale)
        return cls([net] * count(k, "RBF bank size k"))

    def reset(self) -> None:
        """Restore the initial parameters."""
        c, b, W = self._init
        self.centres, self.widths, self.weights = c.copy(), b.copy(), W.copy()

    def basis(self, Z: np.ndarray) -> np.ndarray:
        """``ξ`` of every network at its input ``Z[i]``: ``Z`` (k, n) → (k, m)."""
        d = Z[:, None, :] - self.centres
        return np.exp(-np.einsum("kij,kij->ki", d, d) / self.widths**2)

    def outputs(self, xi: np.ndarray) -> np.ndarray:
        """``Ŵ_iᵀ ξ_i`` of every network from its basis ``xi`` (k, m) → (k, p)."""
        return np.einsum("kmp,km->kp", self.weights, xi)

    def integrate(self, dt: float, d_weights) -> None:
        """One explicit-Euler step of the weight laws, ``d_weights`` (k, m, p) or, with one
        output, (k, m)."""
        self.weights += dt * np.reshape(d_weights, self.weights.shape)
