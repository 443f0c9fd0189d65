"""Harmonic-drive joint: motor inertia, gear ratio and the nonlinear torsional compliance.

Paper B (`zhou-dong-li-nonfragile-hinf-torque-sensorless.txt`), §2, Eqs. (5)–(14).
"""

from __future__ import annotations

import numpy as np

from forcelab.transmissions.rigid import Transmission
from forcelab.validation import positive

# The flexspline law tan(a_f L_fo Δθ_f)/a_f has a pole at a_f L_fo Δθ_f = π/2 (infinite
# torque). The argument is capped just below it so that an overshooting integrator step
# cannot return inf; the cap (≈ 6.3/a_f N m) is far above any torque of the scenarios.
_TAN_CAP = 0.45 * np.pi


def wg_torsion(tau_g, a_g: float, L_go: float) -> np.ndarray:
    """Wave-generator torsion, Eq. (12): ``sign(τ_g)(1 − e^{−a_g|τ_g|})/(a_g L_go)``."""
    tau_g = np.asarray(tau_g, float)
    return np.sign(tau_g) * (1.0 - np.exp(-a_g * np.abs(tau_g))) / (a_g * L_go)


def fs_torsion(tau_f, a_f: float, L_fo: float) -> np.ndarray:
    """Flexspline torsion, Eq. (9): ``arctan(a_f τ_f)/(a_f L_fo)``."""
    return np.arctan(a_f * np.asarray(tau_f, float)) / (a_f * L_fo)


def torsion(tau_f, tau_g, ratio: float, a_f: float, L_fo: float, a_g: float,
            L_go: float) -> np.ndarray:
    """Total link-side torsion, Eq. (13): ``Δθ = Δθ_f(τ_f) − Δθ_g(τ_g)/δ`` (θ_err = 0)."""
    return fs_torsion(tau_f, a_f, L_fo) - wg_torsion(tau_g, a_g, L_go) / ratio


def torque_from_torsion(dtheta, tau_g, ratio: float, a_f: float, L_fo: float, a_g: float,
                        L_go: float) -> np.ndarray:
    """Inverse of Eq. (13), Eq. (14): ``τ_f = tan(a_f L_fo [Δθ + Δθ_g(τ_g)/δ])/a_f``."""
    arg = a_f * L_fo * (np.asarray(dtheta, float) + wg_torsion(tau_g, a_g, L_go) / ratio)
    return np.tan(np.clip(arg, -_TAN_CAP, _TAN_CAP)) / a_f


class HarmonicDrive(Transmission):
    """A harmonic drive per joint, Paper B §2 (`zhou-dong-li-nonfragile-hinf-torque-sensorless.txt`).

    States ``z = [θ_m (nq), ω_m (nq)]``: motor (wave-generator plug) angle and speed, motor
    side. The command ``u`` is the *output-side* torque the controller asks for (Paper B's
    ``u`` in Eq. 17); the motor applies ``τ_m = u/δ``, which is also the wave-generator torque
    ``τ_g`` (the paper's "τ_g approximated by the motor torque command"; here exact, so the
    estimator's only errors come from the torsional damping, encoder noise and the model).

    Our sign: link-side torsion ``Δθ = θ_m/δ − q`` (motor ahead of the link ⇒ positive torque
    on the link). Eq. (13) then reads ``Δθ = Δθ_f(τ_f) − Δθ_g(τ_g)/δ`` with the flexspline
    stiffness ``L_fk = L_fo(1 + (a_f τ_f)²)`` (Eq. 7) and the wave-generator stiffness
    ``L_gk = L_go e^{a_g|τ_g|}`` (Eq. 10); Eq. (14) inverts it. The WG term shifts the
    torque–torsion curve by up to ``±Ψ/2 = ±1/(a_g L_go δ)`` with the sign of the input
    torque: the hysteresis-like offset of Fig. 3.

    Dynamics::

        τ_link = τ_f(Δθ, τ_g) + d_f Δθ̇                 (Eq. 14 plus structural damping)
        J_m ω̇_m = u/δ − b_m ω_m − τ_link/δ

    Parameters (chosen, not given in the paper; a ~10⁴ N m/rad, ratio-100 drive)
    ----------
    ratio : float
        ``δ`` (100).
    motor_inertia : float
        ``J_m`` [kg m²], motor side (1e-5: 0.1 kg m² reflected to the link).
    motor_damping : float
        ``b_m`` [N m s/rad], motor side.
    L_fo : float
        Flexspline stiffness at zero torque [N m/rad], link side (1e4).
    a_f : float
        Flexspline stiffening [1/(N m)].
    L_go : float
        Wave-generator stiffness at zero torque [N m/rad], motor side.
    a_g : float
        Wave-generator stiffening [1/(N m)], motor side.
    torsion_damping : float
        ``d_f`` [N m s/rad] on the torsion rate, link side (not in the paper's static model;
        it damps the ~75 Hz joint mode, ζ ≈ 0.3; with 5 the non-collocated Paper B loop
        destabilises that mode, see ``docs/zhou.md``).
    """

    def __init__(self, ratio=100.0, motor_inertia=1e-5, motor_damping=1e-4, L_fo=1e4,
                 a_f=0.02, L_go=5.0, a_g=10.0, torsion_damping=20.0):
        self.ratio = positive(ratio, "harmonic drive ratio δ")
        self.Jm = positive(motor_inertia, "harmonic drive motor_inertia J_m [kg m^2]")
        self.bm = positive(motor_damping, "harmonic drive motor_damping b_m [N m s/rad]",
                           allow_zero=True)
        self.L_fo = positive(L_fo, "flexspline stiffness L_fo [N m/rad]")
        self.a_f = positive(a_f, "flexspline stiffening a_f [1/(N m)]")
        self.L_go = positive(L_go, "wave-generator stiffness L_go [N m/rad]")
        self.a_g = positive(a_g, "wave-generator stiffening a_g [1/(N m)]")
        self.df = positive(torsion_damping, "harmonic drive torsion_damping d_f [N m s/rad]",
                           allow_zero=True)

    @property
    def params(self) -> tuple:
        """``(δ, a_f, L_fo, a_g, L_go)``, the arguments of the Eq. (13)/(14) functions."""
        return self.ratio, self.a_f, self.L_fo, self.a_g, self.L_go

    @property
    def hysteresis_width(self) -> float:
        """``Ψ = 2/(a_g L_go δ)`` [rad], link side: the zero-torque torsion band of Fig. 3."""
        return 2.0 / (self.a_g * self.L_go * self.ratio)

    def bind(self, nq: int) -> None:
        self.nq = nq
        self.n_states = 2 * nq

    def initial_state(self, q0, v0, tau0):
        """Motor angle pre-loaded so the spring carries ``tau0`` under the command ``tau0``."""
        dth = torsion(tau0, tau0 / self.ratio, *self.params)
        return np.concatenate([self.ratio * (q0 + dth), self.ratio * v0])

    def spring_torque(self, q, theta_m, u) -> np.ndarray:
        """Static flexspline torque, Eq. (14), at torsion ``θ_m/δ − q`` under command ``u``."""
        return torque_from_torsion(theta_m / self.ratio - q, u / self.ratio, *self.params)

    def link_torque(self, q, v, z, u):
        n = z.size // 2
        tau = self.spring_torque(q, z[:n], u)
        return tau + self.df * (z[n:] / self.ratio - v)

    def derivative(self, q, v, z, u, tau_link):
        n = z.size // 2
        wm = z[n:]
        dwm = (u / self.ratio - self.bm * wm - tau_link / self.ratio) / self.Jm
        return np.concatenate([wm, dwm])

    def aux(self, q, v, z):
        """Motor-side encoder angles ``θ_m`` [rad] (motor side, before the gear)."""
        return z[: z.size // 2].copy()
