"""Adaptive-RBF contact-force soft sensor of Paper A, §3.1 and Appendix I."""

from __future__ import annotations

import numpy as np

from forcelab.adaptive_laws import normalised_rate, rbf_gradient_step
from forcelab.approximators import RBFNetwork
from forcelab.validation import positive


class RBFForceSoftSensor:
    """``F̂_c = Ŵ_fcᵀ ξ_fc(|e_p|, ẋ, |s|)`` for one task direction, adapted by Eq. (6-a, c, d).

    Paper: `du-zhu-soft-sensor-force-position.txt`, Appendix I (3 inputs, 5 Gaussian hidden
    nodes, 1 output; the position input is "the absolute value of the difference between the
    position component and its desired value") and Eq. (6-a, c, d) for weights, centres and
    widths. Our reading:

    * sign: ``Ŵ̇ = −η₁ s ξ``, ``ĉ̇ = −η₃ s Ŵ ∂ξ/∂ĉ``, ``b̂̇ = −η₄ s Ŵ ∂ξ/∂b̂`` (printed with
      ``+``; the minus is the one that cancels ``−s W̃ᵀξ`` in the proof's ``V̇``);
    * ``|s|`` enters the input while ``s`` itself depends on ``F̂_c`` through ``e_f``: the
      input uses the previous sample's ``|s|`` to break the algebraic loop;
    * the law is driven by the sliding variable ``s`` only. Nothing in it compares ``F̂_c``
      with the true force, so ``F̂_c`` is a feed-forward term that makes ``s → 0``, not a
      force measurement. ``eta_teacher > 0`` adds a supervised, normalised-gradient term
      ``Ŵ̇ −= η_T (F̂_c − F_T) ξ / (ξᵀξ + ε)`` towards a measurable force signal ``F_T`` (the
      improved variant; ``0`` is the paper's law). The normalisation makes ``η_T`` the
      tracking bandwidth [1/s] whatever the spread of the basis.

    Parameters
    ----------
    n_hidden : int
        Hidden nodes (Appendix I: 5).
    centres : (n_hidden, 3) array_like, optional
        Initial centres over ``(|e_p|, ẋ, |s|)``; default evenly on ``[−1, 1]`` (chosen).
    widths : float or (n_hidden,)
        Initial widths ``b_j`` (chosen).
    eta_w, eta_c, eta_b : float
        ``η_j1`` (> 0), ``η_j3``, ``η_j4`` (≥ 0) of Eq. (6).
    eta_teacher : float
        Bandwidth of the optional supervised term [1/s] (≥ 0, < 2/dt; 0 = faithful).
    """

    n_inputs = 3

    def __init__(self, n_hidden: int = 5, centres=None, widths=1.0, eta_w: float = 50.0,
                 eta_c: float = 0.5, eta_b: float = 0.5, eta_teacher: float = 0.0):
        self.eta_w = positive(eta_w, "soft-sensor weight learning rate eta_w")
        self.eta_c = positive(eta_c, "soft-sensor centre learning rate eta_c", allow_zero=True)
        self.eta_b = positive(eta_b, "soft-sensor width learning rate eta_b", allow_zero=True)
        self.eta_teacher = positive(eta_teacher, "soft-sensor teacher rate eta_teacher",
                                    allow_zero=True)
        self.net = RBFNetwork(self.n_inputs, n_hidden, 1, centres, widths)
        self.reset()

    def reset(self) -> None:
        self.net.reset()
        self._z = np.zeros(self.n_inputs)
        self._xi = self.net.basis(self._z)
        self.value = 0.0

    def estimate(self, e_p: float, xdot: float, s_abs: float) -> float:
        """``F̂_c`` at the inputs ``(|e_p|, ẋ, |s|)``; caches ``ξ`` for :meth:`adapt`."""
        z = self._z
        z[0], z[1], z[2] = abs(e_p), xdot, s_abs
        self.value = self.net.evaluate(z, self._xi)     # ξ into self._xi, Ŵᵀξ (one call)
        return self.value

    def adapt(self, s: float, dt: float, teacher: float | None = None) -> None:
        """One step of Eq. (6-a, c, d) at the inputs of the last :meth:`estimate`."""
        rbf_gradient_step(self.net, self._z, s, dt, self.eta_w, self.eta_c, self.eta_b,
                          self._xi)
        self.teach(dt, teacher)

    def teach(self, dt: float, teacher: float | None) -> None:
        """The supervised term alone (``eta_teacher > 0`` and a ``teacher`` given), at the
        inputs and estimate of the last :meth:`estimate`."""
        if self.eta_teacher and teacher is not None:
            rate = normalised_rate(self.eta_teacher, self._xi)
            rbf_gradient_step(self.net, self._z, self.value - teacher, dt, rate, xi=self._xi)
