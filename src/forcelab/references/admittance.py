"""Reference-trajectory shaping by admittance adaptation, Paper D Eqs. (13)–(18).

`huang-li-yang-admittance-exoskeleton.txt`, §III-A, applied in **joint space** (the paper's
``x`` in (5)–(6) is "the position of the exoskeleton joint" and ``x_r`` feeds
``z1 = x1 − x_r*`` with ``x1 = q``)::

    x_r(t + Δt) = x_r(t) − L z(t)                          (13)
    z  = (ẋ − ẋ_d) + Λ (x − x_d) − f_e                     (14)
    ḟ_e + Γ f_e = K_F F                                    (18)
    K_D = Γ + Λ,  K_P = Λ̇ + Γ Λ                            (17)

so that ``z ≡ 0`` realises the target admittance (6),
``(ẍ − ẍ_d) + K_D (ẋ − ẋ_d) + K_P (x − x_d) = K_F F`` with inertia ``I`` (``K_F = I``).
The interaction ``F`` here is the joint torque of the human, ``τ_e = Jᵀ F_x``.

Our reading of the gains: ``K_P`` comes from the stiffness observer (updated by (11)) and
the paper sets ``K_D = √2 √K_P``. That damping (ζ ≈ 0.71) gives (6) complex roots, so no
real ``Γ, Λ`` satisfy (17) with it: we keep ``K_P`` and use the nearest realisable split,
``Γ = Λ = √K_P`` (critically damped, ``K_D = 2√K_P``), with ``Λ̇`` neglected between ticks
(``K_P`` varies slowly). The paper's ``K_D`` is reported alongside. ``f_e`` is filtered
ZOH-exactly; ``x_r`` is held inside ``|x_r,i| ≤ k_d,i`` (Assumption 1).
"""

from __future__ import annotations

import numpy as np

from forcelab.validation import count, positive, positive_vector


class ReferenceAdaptation:
    """The discrete reference update (13) with ``z`` of (14) and the filtered force (18).

    Parameters
    ----------
    nq : int
    dt : float or None
        ``Δt`` [s], the control period; ``None``: given later to :meth:`reset` (needed
        before :meth:`update`; a controller passes its control period there).
    learning_gain : array_like
        ``L`` (diagonal, > 0) [s]: per tick, ``x_r`` moves by ``−L z``.
    bound : array_like
        ``k_d`` (> 0) [rad]: Assumption 1, ``|x_r,i| ≤ k_d,i``.
    force_gain : array_like
        ``K_F = M⁻¹`` of the target admittance; ``1`` (inertia ``I``) in the paper.
    """

    def __init__(self, nq: int, dt: float | None, learning_gain, bound, force_gain=1.0):
        self.nq = nq = count(nq, "reference adaptation nq (joints)")
        self.L = positive_vector(learning_gain, nq, "reference adaptation learning_gain L [s]")
        self.bound = positive_vector(bound, nq, "reference bound k_d [rad]")
        self.KF = positive_vector(force_gain, nq, "admittance force_gain K_F")
        self.dt = None
        self.reset(None, dt)

    def reset(self, x0=None, dt: float | None = None) -> None:
        """``x_r(t0) = x_d(t0)`` (``x0``; ``None``: 0); zero filtered force. With ``dt`` [s],
        first (re)set the period ``Δt`` (``None`` keeps the current one)."""
        if dt is not None:
            self.dt = positive(dt, "reference adaptation period dt [s]")
        x0 = np.zeros(self.nq) if x0 is None else np.asarray(x0, float)
        self.x_r = np.clip(x0, -self.bound, self.bound)
        self.f_e = np.zeros(self.nq)
        self.z = np.zeros(self.nq)

    @staticmethod
    def split(K_P):
        """``(Γ, Λ, K_D_paper)`` for a stiffness ``K_P`` (see the module note)."""
        root = np.sqrt(K_P)
        return root, root, np.sqrt(2.0) * root

    def update(self, x, xd, x_d, xd_d, force, K_P) -> np.ndarray:
        """One tick: returns ``x_r(t + Δt)`` [rad]."""
        Gam, Lam, _ = self.split(K_P)
        self.z = (xd - xd_d) + Lam * (x - x_d) - self.f_e
        self.x_r = np.clip(self.x_r - self.L * self.z, -self.bound, self.bound)
        a = np.exp(-Gam * self.dt)
        self.f_e = a * self.f_e + (1.0 - a) * self.KF * force / Gam
        return self.x_r
