"""The sampled closed loop of a :class:`~forcelab.stability.core.LinearCore` against a told
:class:`~forcelab.stability.core.Contact`, as discrete-time matrices.

**The plant** (continuous, the controlled rows' deviations ``e`` from the equilibrium)::

    Λ ë = u − S (K_e e + D_e ė),      S = n nᵀ on the translational rows

with ``n`` the contact normal: a Kelvin–Voigt contact that stays closed (the linearisation
holds while the tool is pressed; a contact that opens is outside it). Its state ``s = [e,
ė]`` is discretised exactly under the zero-order hold of the control period ``T`` (``expm``
of the augmented system, as ``scipy.signal.cont2discrete(method="zoh")`` does).

**The controller** at tick ``k`` (the measured force ``f_m = n c``, ``c = K_e nᵀe + D_e
nᵀė`` the contact force's magnitude, sampled)::

    φ_k = a φ_{k−1} + (1 − a) n c_k          the force filter, a = exp(−T / τ_f) (τ_f = 0: φ_k = n c_k)
    z_k = z_{k−1} − T φ_k                    the force integral (rectangular rule, as
                                             forcelab.filters.Integrator)
    u_k = −K e_k − D ė_k + P (−K_F φ_k + K_I z_k)
    s_{k+1} = Φ s_k + Γ u_{k−d}              the command ``d`` ticks late (d = 0: held at once)

(``P`` puts the force loop on the translational rows). The state of the loop is ``X_k =
[s_k, z_{k−1}, φ_{k−1}, u_{k−1}, …, u_{k−d}]``, without the integrals no gain reads (an
axis with ``K_I = 0``; every axis in free space, where the force loop is open: a pole at 1
that moves nothing).

**The force loop, broken** at the force measurement (:func:`force_loop`): input ``c_in``
(what the controller believes the contact force is), output ``c_out = C s_k`` (what it is);
closing it, ``c_in = c_out``, gives :func:`closed_loop`'s matrix. A gain ``g`` on the
measurement is a gain ``g`` on ``K_F`` and ``K_I`` together: the force loop's gain margin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from forcelab.stability.core import Contact, LinearCore, unit


@dataclass(frozen=True)
class SampledLoop:
    """The broken force loop ``X_{k+1} = A X_k + B c_in``, ``c_out = C X_k`` (no
    feedthrough), and the layout of ``X``: its first ``rows`` entries are the position
    deviations ``e`` of the controlled rows."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    rows: int
    dt: float

    @property
    def closed(self) -> np.ndarray:
        """The closed loop's matrix ``A + B C`` (``c_in = c_out``)."""
        return self.A + self.B @ self.C


#: The latest discretisations (:func:`zoh`), by their matrices' bytes: a check evaluates
#: the same plant under many gains (the margins' scans), and ``expm`` costs more than the
#: rest of a loop's build.
_ZOH_CACHE: dict = {}
_ZOH_KEEP = 16


def zoh(A, B, dt: float):
    """``(Φ, Γ)``: ``ẋ = A x + B u`` sampled with the input held over ``dt`` (exact;
    copies of a cached result for the same ``A``, ``B``, ``dt``)."""
    key = (A.shape, B.shape, A.tobytes(), B.tobytes(), float(dt))
    hit = _ZOH_CACHE.get(key)
    if hit is None:
        n, m = A.shape[0], B.shape[1]
        aug = np.zeros((n + m, n + m))
        aug[:n, :n], aug[:n, n:] = A * dt, B * dt
        E = expm(aug)
        hit = (E[:n, :n], E[:n, n:])
        if len(_ZOH_CACHE) >= _ZOH_KEEP:
            _ZOH_CACHE.pop(next(iter(_ZOH_CACHE)))
        _ZOH_CACHE[key] = hit
    return hit[0].copy(), hit[1].copy()


def force_loop(core: LinearCore, contact: Contact | None, dt: float,
               delay_ticks: int = 0) -> SampledLoop:
    """The sampled loop of ``core`` against ``contact`` (``None``: free space) at the
    control period ``dt`` [s] with the command ``delay_ticks`` late (see the module).
    ``contact.normal`` must be set (a direction of the translational rows)."""
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"control period dt = {dt!r}: expected a finite number > 0 [s]")
    d = int(delay_ticks)
    if d != delay_ticks or d < 0:
        raise ValueError(f"delay_ticks = {delay_ticks!r}: expected a whole number >= 0")
    r, k = core.rows, core.task_dim
    Li = np.linalg.inv(core.inertia)
    n = np.zeros(k)
    S = np.zeros((r, r))
    ke = de = 0.0
    if contact is not None:
        if contact.normal is None:
            raise ValueError("force_loop: the contact's normal is not set (Contact.along)")
        n = unit(contact.normal, "contact normal")
        if n.shape != (k,):
            raise ValueError(f"contact normal {n.tolist()}: expected {k} components (the "
                             "translational rows)")
        S[:k, :k] = np.outer(n, n)
        ke, de = contact.stiffness, contact.damping
    Z, I = np.zeros((r, r)), np.eye(r)
    Ac = np.block([[Z, I], [-Li @ (ke * S), -Li @ (de * S)]])
    Bc = np.vstack([Z, Li])
    Phi, Gam = zoh(Ac, Bc, dt)
    Cs = np.zeros((1, 2 * r))                      # c = K_e nᵀ e + D_e nᵀ ė
    Cs[0, :k], Cs[0, r:r + k] = ke * n, de * n

    fl = core.force_loop and contact is not None
    kf = core.force_kp if fl else np.zeros((k, k))
    ki = core.force_ki if fl else np.zeros((k, k))
    a = math.exp(-dt / core.force_lag) if core.force_lag > 0 else 0.0
    ns, nz, nphi, nu = 2 * r, k, k, d * r
    N = ns + nz + nphi + nu
    iz, iphi, iu = ns, ns + nz, ns + nz + nphi
    # φ_k = a φ_{k−1} + (1 − a) n c_in: as rows over X and over c_in
    phi_X = np.zeros((k, N))
    phi_X[:, iphi:iphi + k] = a * np.eye(k)
    phi_c = ((1.0 - a) * n).reshape(k, 1)
    # z_k = z_{k−1} − T φ_k
    z_X = -dt * phi_X
    z_X[:, iz:iz + k] += np.eye(k)
    z_c = -dt * phi_c
    # u_k = −[K D] s_k + P (−K_F φ_k + K_I z_k)
    P = np.zeros((r, k))
    P[:k, :k] = np.eye(k)
    u_X = P @ (-kf @ phi_X + ki @ z_X)
    u_X[:, :ns] -= np.hstack([core.stiffness, core.damping])
    u_c = P @ (-kf @ phi_c + ki @ z_c)

    A = np.zeros((N, N))
    B = np.zeros((N, 1))
    if d == 0:                                     # s_{k+1} = Φ s_k + Γ u_k
        A[:ns] = Gam @ u_X
        A[:ns, :ns] += Phi
        B[:ns] = Gam @ u_c
    else:                                          # s_{k+1} = Φ s_k + Γ u_{k−d}
        A[:ns, :ns] = Phi
        A[:ns, iu + (d - 1) * r:iu + d * r] = Gam
        A[iu:iu + r] = u_X                         # the buffer: u_k first, then shifted
        B[iu:iu + r] = u_c
        for j in range(1, d):
            A[iu + j * r:iu + (j + 1) * r, iu + (j - 1) * r:iu + j * r] = np.eye(r)
    A[iz:iz + k], B[iz:iz + k] = z_X, z_c
    A[iphi:iphi + k], B[iphi:iphi + k] = phi_X, phi_c
    C = np.zeros((1, N))
    C[:, :ns] = Cs
    # an integral no gain reads (an axis with K_I = 0, or every axis in free space, where
    # the force loop is open) is a pole at 1 that moves nothing: left out
    keep = np.ones(N, bool)
    keep[iz:iz + k] = np.any(ki != 0.0, axis=0)
    A, B, C = A[np.ix_(keep, keep)], B[keep], C[:, keep]
    return SampledLoop(A, B, C, r, float(dt))


def closed_loop(core: LinearCore, contact: Contact | None, dt: float,
                delay_ticks: int = 0) -> np.ndarray:
    """The discrete closed loop's matrix (:func:`force_loop`, closed)."""
    return force_loop(core, contact, dt, delay_ticks).closed
