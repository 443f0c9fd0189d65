"""Gaussian radial-basis-function network with adaptable weights, centres and widths.

``ξ_j(z) = exp(−‖z − c_j‖² / b_j²)``, ``y = Wᵀ ξ(z)``: Paper A, Appendix I
(`du-zhu-soft-sensor-force-position.txt`), also used by Paper B, Eqs. (22)–(30). We read
Appendix I's width "vector" ``b_j`` as one scalar width per hidden node (the printed formula
divides a squared norm by ``b_j²``).

The network holds its parameters as arrays; adaptive laws (in the estimators and
controllers) compute their time derivatives and call :meth:`RBFNetwork.integrate`.
"""

from __future__ import annotations

import numpy as np

from forcelab.validation import as_array, as_vector, count, positive, positive_vector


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
                  min_width: float = 1e-3) -> None:
        """One explicit-Euler step of the adaptive laws (widths kept above ``min_width``)."""
        if d_weights is not None:
            self.weights += dt * np.reshape(d_weights, self.weights.shape)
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
