"""Online stiffness observer of Paper D, Eqs. (7)–(12), sampled.

`huang-li-yang-admittance-exoskeleton.txt`, §III-A. With ``y = x − x_d`` and the force
model ``f = m ÿ + d ẏ + h(y, u)`` (Eq. 7), the stiffness is ``σ = ∂h/∂y`` (Eq. 8) and

    ḟ   = m y⃛ + d ÿ + σ ẏ + h_u u̇                 (Eq. 9)
    f̂̇  = m y⃛ + d ÿ + σ̂ ẏ                          (Eq. 10)
    σ̂̇  = α f̃̇ᵀ sgn(ẏ),   f̃̇ = ḟ − f̂̇,   sgn(t) = t/‖t‖ (0 at t = 0)   (Eqs. 11–12)

Our reading of the OCR: in (9)–(10) every derivative order was lost by one (``ÿ`` for
``y⃛``, ``ẏ`` for ``ÿ``), as differentiating (7) shows. Eq. (11) prints ``α f̂ sgn(ẏ)``
next to "with f̃̇ = f̂̇ − ḟ": we drive σ̂ by the *derivative* error (SPEC), signed
``ḟ − f̂̇`` so that ``σ̃̇ = −α ‖ẏ‖ σ̃`` (neglecting ``h_u u̇``): the estimate contracts to
``σ`` whenever the end effector moves, at rate ``α‖ẏ‖``. ``σ̂`` is a scalar and ``y, f``
vectors: ``sgn`` is the unit direction of motion, so σ̂ is the stiffness along it.

Sampled form (one update per control tick, ``Δ`` = change over the tick)::

    σ̂ ← σ̂ + α (Δf − m Δÿ − d Δẏ − σ̂ Δy)ᵀ Δy/‖Δy‖

which is the exact integral of the law over a tick when ``sgn(ẏ)`` is constant on it.
``σ̂`` is kept in ``[sigma_min, sigma_max]`` (projection), so the ``K_P`` and
``K_D = √2 √K_P`` built from it stay defined.

Optional band selection (``highpass_hz``, our addition, off in the faithful variant): the
same second-order high-pass filter is applied to ``y`` and ``f`` before the update. A
linear filter keeps ``f = σ y + …`` true for the filtered signals, and removes the slow
part of the motion, which the human *causes* (the robot yields to the force) and which
therefore carries no information on σ (see ``docs/huang.md``).
"""

from __future__ import annotations

import numpy as np

from forcelab.filters import SecondOrderHighPass
from forcelab.validation import count, positive


class StiffnessObserver:
    """Scalar stiffness ``σ̂`` from force and motion, Paper D Eqs. (7)–(12) (sampled).

    Parameters
    ----------
    alpha : float
        Adaptation gain ``α`` [1/m] (> 0). Per tick the error contracts by ``α‖Δy‖``;
        where that would exceed 1 (a large step), the gain is capped at ``1/‖Δy‖`` (the
        one-step least-squares update) so the sampled law cannot overshoot.
    dt : float or None
        Sample time [s]; ``None``: given later to :meth:`reset` (needed before
        :meth:`update`; a controller passes its control period there).
    size : int
        Dimension of ``y`` and ``f``.
    sigma0 : float
        Initial estimate [N/m] (> 0).
    inertia, damping : float
        ``m`` [kg] and ``d`` [N s/m] of the force model (7), ≥ 0. The paper uses the
        admittance model's ``M = I`` and ``K_D``; for an endpoint with no mass of its own
        (our :class:`~forcelab.environments.HumanArm`) ``m = 0`` is the matching choice.
    sigma_min, sigma_max : float
        Projection bounds [N/m].
    highpass_hz : float or None
        Cutoff of the band selection (our addition; ``None``: the faithful observer). It
        must be below the Nyquist frequency ``0.5/dt``, checked when the sample time is set.
    """

    def __init__(self, alpha: float, dt: float | None, size: int, sigma0: float,
                 inertia: float = 0.0, damping: float = 0.0, sigma_min: float = 1.0,
                 sigma_max: float = 1e4, highpass_hz: float | None = None):
        self.alpha = positive(alpha, "stiffness observer gain alpha [1/m]")
        self.sigma0 = positive(sigma0, "initial stiffness estimate sigma0 [N/m]")
        self.m = positive(inertia, "stiffness observer model inertia [kg]", allow_zero=True)
        self.d = positive(damping, "stiffness observer model damping [N s/m]", allow_zero=True)
        self.sigma_min = positive(sigma_min, "sigma_min [N/m]")
        self.sigma_max = positive(sigma_max, "sigma_max [N/m]")
        if not self.sigma_min <= self.sigma0 <= self.sigma_max:
            raise ValueError(f"initial stiffness {sigma0} N/m outside [{sigma_min}, {sigma_max}]")
        self.size = count(size, "stiffness observer size")
        self.highpass_hz = (None if highpass_hz is None
                            else positive(highpass_hz, "stiffness observer highpass_hz [Hz]"))
        self.dt, self._hp = None, None
        self.reset(dt)

    def reset(self, dt: float | None = None) -> None:
        """Re-initialise ``σ̂ = sigma0`` and the filters; with ``dt`` [s], first (re)set the
        sample time and build the band-selection filters for it (``None`` keeps the current
        one)."""
        if dt is not None:
            self.dt = positive(dt, "stiffness observer sample time dt [s]")
            if self.highpass_hz is not None:
                self._hp = tuple(SecondOrderHighPass(self.highpass_hz, self.dt, self.size)
                                 for _ in range(3))
        self.sigma = self.sigma0
        self._prev = None
        if self._hp is not None:
            for f in self._hp:
                f.reset()

    def update(self, y, f, yd=None) -> float:
        """One tick with ``y`` [m], the measured force ``f`` [N] and, if available, the
        measured ``ẏ`` [m/s]; returns ``σ̂``.

        Without ``yd`` the velocity is the backward difference of ``y``. At a 25 Hz rate that
        lags by half a sample, and the damping term ``d ẏ`` then leaks into the stiffness
        (by about ``d ω sin(ω Δt/2)``): pass the measured velocity where there is one.
        """
        if self._hp is not None:
            y, f = self._hp[0].step(y), self._hp[1].step(f)
            if yd is not None:
                yd = self._hp[2].step(yd)
        if self._prev is None:  # first sample: nothing to difference yet
            if self.dt is None:
                raise RuntimeError("StiffnessObserver has no sample time: pass dt to reset()")
            yd = np.zeros(self.size) if yd is None else yd
            self._prev = (y.copy(), f.copy(), np.array(yd, float), np.zeros(self.size))
            return self.sigma
        y0, f0, yd0, ydd0 = self._prev
        dy = y - y0
        yd = dy / self.dt if yd is None else np.array(yd, float)
        ydd = (yd - yd0) / self.dt
        n = float(np.linalg.norm(dy))
        if n > 0.0:
            innov = (f - f0) - self.m * (ydd - ydd0) - self.d * (yd - yd0) - self.sigma * dy
            step = min(self.alpha, 1.0 / n) * float(innov @ dy) / n
            self.sigma = min(max(self.sigma + step, self.sigma_min), self.sigma_max)
        self._prev = (y.copy(), f.copy(), yd, ydd)
        return self.sigma
