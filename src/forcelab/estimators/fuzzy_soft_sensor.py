"""Adaptive-fuzzy contact-force soft sensor of Paper A, §3.2.2 and Appendix II."""

from __future__ import annotations

import numpy as np

from forcelab.adaptive_laws import fuzzy_gradient_step, normalised_rate
from forcelab.approximators import APPENDIX_II_CENTRES, APPENDIX_II_SPREAD, FuzzyBasis
from forcelab.validation import positive


class FuzzyForceSoftSensor:
    """``F̂_c = θ̂_fcᵀ ξ_fc(|e_p|, ẋ, |σ|)`` for one task direction, adapted by Eq. (13-e).

    Paper: `du-zhu-soft-sensor-force-position.txt`, §3.2.2 (the fuzzy representation of
    ``F̂_cj(x_j, ẋ_j, |σ_j|)``), Appendix II (seven Gaussian memberships per input,
    ``exp(−(x − c)²/0.2831)``, centre-average defuzzification, so the basis is normalised)
    and Eq. (13-e). Our reading:

    * the position input is the absolute position error ``|e_p|``, as for the RBF sensor of
      Appendix I (the paper writes ``x_j``);
    * sign: ``θ̂̇_fc = −η₅ σ ξ_fc`` (printed ``+``; the minus makes ``V̇ ≤ −m σ²``);
    * ``|σ|`` of the previous sample enters the input (``σ`` depends on ``F̂_c``);
    * like Eq. (6), Eq. (13-e) is driven by ``σ`` alone, not by any force signal;
      ``eta_teacher > 0`` adds the supervised, normalised-gradient term of the improved
      variant, ``θ̂̇ −= η_T (F̂_c − F_T) ξ / (ξᵀξ + ε)`` (see
      :class:`~forcelab.estimators.RBFForceSoftSensor`).

    Parameters
    ----------
    eta : float
        ``η_j5`` of Eq. (13-e), > 0.
    centres, spread : Appendix II by default.
    eta_teacher : float
        Bandwidth of the optional supervised term [1/s] (≥ 0, < 2/dt; 0 = faithful).
    """

    n_inputs = 3

    def __init__(self, eta: float = 50.0, centres=APPENDIX_II_CENTRES,
                 spread=APPENDIX_II_SPREAD, eta_teacher: float = 0.0):
        self.eta = positive(eta, "fuzzy soft-sensor learning rate eta")
        self.eta_teacher = positive(eta_teacher, "fuzzy soft-sensor teacher rate eta_teacher",
                                    allow_zero=True)
        self.basis = FuzzyBasis(self.n_inputs, centres, spread)
        self.reset()

    def reset(self) -> None:
        self.basis.reset()
        self._z = np.zeros(self.n_inputs)
        self._xi = self.basis.basis(self._z)
        self.value = 0.0

    def estimate(self, e_p: float, xdot: float, sigma_abs: float) -> float:
        z = self._z
        z[0], z[1], z[2] = abs(e_p), xdot, sigma_abs
        self.value = self.basis.evaluate(z, self._xi)   # ξ into self._xi, θᵀξ (one call)
        return self.value

    def adapt(self, sigma: float, dt: float, teacher: float | None = None) -> None:
        """One step of Eq. (13-e) at the inputs of the last :meth:`estimate`."""
        fuzzy_gradient_step(self.basis, self._xi, sigma, dt, self.eta)
        self.teach(dt, teacher)

    def teach(self, dt: float, teacher: float | None) -> None:
        """The supervised term alone (``eta_teacher > 0`` and a ``teacher`` given), at the
        inputs and estimate of the last :meth:`estimate`."""
        if self.eta_teacher and teacher is not None:
            rate = normalised_rate(self.eta_teacher, self._xi)
            fuzzy_gradient_step(self.basis, self._xi, self.value - teacher, dt, rate)
