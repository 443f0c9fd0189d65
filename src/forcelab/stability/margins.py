"""Poles, spectral radius and the force loop's margins of a sampled task-space loop.

:func:`analyse` takes a :class:`~forcelab.stability.core.LinearCore`, a told
:class:`~forcelab.stability.core.Contact` (or free space), the control period and the
command delay, and returns a :class:`Margins`:

- the discrete closed loop's poles and spectral radius ``ρ`` (stable when ``ρ < 1``), and
  the axis the slowest-decaying (or growing) pole moves most;
- the force loop's **gain margin**: the factor on ``K_F`` and ``K_I`` together at which the
  loop first loses stability (the loop broken at the force measurement,
  :func:`~forcelab.stability.linearise.force_loop`; found on the closed loop's spectral
  radius by a scan and bisection, so it holds for a loop with several crossings too); below
  1 when the loop is unstable as given (the factor that would stabilise it);
- the **position margin**: the factor on the position loop's ``K`` and ``D`` together at
  which it loses stability (every law has one; the only margin of a law without a force
  loop);
- the force loop's **phase margin** [deg]: ``180° + ∠L`` where the return ratio ``L = −C (zI − A)⁻¹ B``
  crosses ``|L| = 1`` on the unit circle (the smallest over the crossings; ``inf`` where
  ``|L|`` never reaches 1), the phase a delay or filter may add before the loop
  oscillates; ``None`` where the broken loop is itself unstable (the position loop with
  the contact is), which the spectral radius already says.

:func:`stable_limit` bisects any scalar parameter for the largest value with ``ρ < 1``
(the issue's "predicted largest stable ``force_ki``").
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from forcelab.stability.core import Contact, LinearCore
from forcelab.stability.linearise import SampledLoop, force_loop

#: The force loop's gain margin below this is warned about (6 dB: the force gains may
#: double, or the told stiffness be off by 2×, before the loop oscillates).
MIN_GAIN_MARGIN = 2.0
#: ... and a phase margin below this [deg].
MIN_PHASE_MARGIN = 30.0
#: The spectral radius the scans call unstable (1 less a rounding slack: a pole on the
#: unit circle, as a pure integrator's, is not a loss of stability here).
UNSTABLE = 1.0 - 1e-9
#: The largest force-gain factor the gain-margin scan looks at.
MAX_FACTOR = 1e4


@dataclass(frozen=True)
class Margins:
    """What :func:`analyse` found (see the module)."""

    name: str
    poles: np.ndarray
    spectral_radius: float
    axis: str
    gain_margin: float | None
    phase_margin: float | None
    position_margin: float
    force_axis: str | None
    crossover: float | None
    contact: Contact | None
    dt: float
    delay_ticks: int

    @property
    def stable(self) -> bool:
        return self.spectral_radius < UNSTABLE

    @property
    def gain_margin_db(self) -> float | None:
        gm = self.gain_margin
        return None if gm is None else (math.inf if gm == math.inf else
                                        20.0 * math.log10(max(gm, 1e-300)))

    def short(self) -> str:
        """One line: ``ρ``, the position margin, and the force loop's margins where it has
        one."""
        s = f"rho = {self.spectral_radius:.4f}, position margin {_num(self.position_margin)}"
        if self.gain_margin is not None:
            s += f", force-loop gain margin {_num(self.gain_margin)}"
            if self.phase_margin is not None:
                s += f", phase margin {_num(self.phase_margin)} deg"
        return s


def _num(v) -> str:
    return "inf" if v == math.inf else f"{v:.3g}"


def spectral_radius(M) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(M)))) if M.size else 0.0


def worst_axis(loop: SampledLoop, core: LinearCore) -> str:
    """The controlled row the closed loop's largest-modulus pole moves most: its
    eigenvector's largest component among the position deviations, each weighted by
    ``√Λ_ii`` (so that metres and radians compare as kinetic energy does: a light wrist
    row's large angle does not outweigh the heavy row that carries the mode)."""
    w, V = np.linalg.eig(loop.closed)
    i = int(np.argmax(np.abs(w)))
    weight = np.sqrt(np.abs(np.diag(core.inertia)))
    return core.axes[int(np.argmax(np.abs(V[:loop.rows, i]) * weight))]


def gain_margin(loop: SampledLoop) -> float:
    """The force-measurement gain factor at which the closed loop first becomes unstable
    (``inf`` if none up to :data:`MAX_FACTOR`); for a loop unstable at 1, the largest
    factor below 1 that is stable (0 if none)."""
    BC = loop.B @ loop.C
    return factor_margin(lambda g: spectral_radius(loop.A + g * BC))


def position_margin(core: LinearCore, contact: Contact | None, dt: float,
                    delay_ticks: int = 0) -> float:
    """:func:`factor_margin` of the position loop: the factor on ``K`` and ``D`` together
    (the force loop as given) at which the sampled loop first loses stability. The closed
    loop is affine in that factor (``u`` is linear in ``K``, ``D``): two loops give all."""
    one = force_loop(core, contact, dt, delay_ticks).closed
    two = force_loop(replace(core, stiffness=2.0 * core.stiffness,
                             damping=2.0 * core.damping), contact, dt, delay_ticks).closed
    slope = two - one
    return factor_margin(lambda g: spectral_radius(one + (g - 1.0) * slope))


def factor_margin(rho: Callable[[float], float]) -> float:
    """For ``rho(g)``, the spectral radius with some gains scaled by ``g``: the smallest
    ``g > 1`` with ``rho ≥ 1`` (``inf`` if none up to :data:`MAX_FACTOR`), by a geometric
    scan and bisection; where ``rho(1) ≥ 1``, the largest ``g < 1`` that is stable (0 if
    none down to 1e-4)."""
    if rho(1.0) < UNSTABLE:
        grid = np.geomspace(1.0, MAX_FACTOR, 41)
        ok = 1.0
        for g in grid[1:]:
            if not rho(g) < UNSTABLE:
                return _bisect(rho, ok, g, 1e-3)
            ok = g
        return math.inf
    grid = np.geomspace(1.0, 1e-4, 41)
    bad = 1.0
    for g in grid[1:]:
        if rho(g) < UNSTABLE:
            return _bisect(rho, g, bad, 1e-3)
        bad = g
    return 0.0


def _bisect(rho: Callable[[float], float], ok: float, bad: float, rel: float = 1e-4):
    """The boundary between a stable ``ok`` and an unstable ``bad`` (geometric bisection)."""
    while abs(bad / ok - 1.0) > rel:
        mid = math.sqrt(ok * bad)
        if rho(mid) < UNSTABLE:
            ok = mid
        else:
            bad = mid
    return ok


def phase_margin(loop: SampledLoop, points: int = 2000) -> tuple[float, float | None]:
    """``(phase margin [deg], crossover [rad/s])`` of the return ratio ``L(e^{jωT}) =
    −C (e^{jωT} I − A)⁻¹ B`` on ``ω ∈ (0, π/T)``: the smallest ``180° + ∠L`` (wrapped to
    ``(−180°, 180°]``) where ``|L|`` crosses 1; ``(inf, None)`` where it never does."""
    T = loop.dt
    w = np.geomspace(1e-3, math.pi / T * 0.9999, points)
    z = np.exp(1j * w * T)
    N = loop.A.shape[0]
    lam, V = np.linalg.eig(loop.A)
    # C (zI − A)⁻¹ B through the eigendecomposition (A is diagonalisable here but for
    # rounding; fall back to solves where V is ill-conditioned)
    if np.linalg.cond(V) < 1e8:
        cv = loop.C @ V
        vb = np.linalg.solve(V, loop.B)
        H = ((cv[0][None, :] * vb[:, 0][None, :]) / (z[:, None] - lam[None, :])).sum(axis=1)
    else:
        H = np.array([(loop.C @ np.linalg.solve(zi * np.eye(N) - loop.A, loop.B))[0, 0]
                      for zi in z])
    L = -H
    mag = np.abs(L)
    cross = np.nonzero(np.diff(np.sign(mag - 1.0)))[0]
    if not cross.size:
        return math.inf, None
    best, where = math.inf, None
    for i in cross:
        # interpolate the crossing in log |L|
        a, b = math.log(mag[i]), math.log(mag[i + 1])
        f = a / (a - b) if a != b else 0.0
        wc = w[i] * (w[i + 1] / w[i]) ** f
        Lc = -(loop.C @ np.linalg.solve(np.exp(1j * wc * T) * np.eye(N) - loop.A,
                                        loop.B))[0, 0]
        pm = 180.0 + math.degrees(math.atan2(Lc.imag, Lc.real))
        pm = (pm + 180.0) % 360.0 - 180.0
        if abs(pm) < abs(best):
            best, where = pm, wc
    return best, where


def analyse(core: LinearCore, contact: Contact | None, dt: float,
            delay_ticks: int = 0) -> Margins:
    """The :class:`Margins` of ``core`` against ``contact`` (normal set; ``None``: free
    space) at the control period ``dt`` [s] with the command ``delay_ticks`` late."""
    loop = force_loop(core, contact, dt, delay_ticks)
    poles = np.linalg.eigvals(loop.closed)
    rho = float(np.max(np.abs(poles)))
    gm = pm = wc = force_axis = None
    if core.force_loop and contact is not None:
        gm = gain_margin(loop)
        # the phase margin of a loop unstable when broken (the position loop alone is) says
        # nothing: none then
        if spectral_radius(loop.A) <= 1.0 + 1e-9:
            pm, wc = phase_margin(loop)
        force_axis = core.axes[int(np.argmax(np.abs(contact.normal)))]
    return Margins(core.name, poles, rho, worst_axis(loop, core), gm, pm,
                   position_margin(core, contact, dt, delay_ticks), force_axis, wc, contact,
                   float(dt), int(delay_ticks))


def stable_limit(rho: Callable[[float], float], lo: float, hi: float,
                 rel: float = 1e-4) -> float:
    """The largest value in ``[lo, hi]`` with ``rho(value) < 1``, by geometric bisection,
    for a ``rho`` stable at ``lo`` (``ValueError`` otherwise) and, for a finite answer,
    unstable at ``hi`` (returns ``hi`` where it is still stable)."""
    if not rho(lo) < UNSTABLE:
        raise ValueError(f"stable_limit: unstable at the lower end {lo!r} (rho = "
                         f"{rho(lo):.4g})")
    if rho(hi) < UNSTABLE:
        return float(hi)
    return float(_bisect(rho, lo, hi, rel))


def largest_stable_force_ki(core: LinearCore, contact: Contact, dt: float, axis: int,
                            delay_ticks: int = 0, hi: float = 1e6) -> float:
    """The largest ``K_I`` [1/s] on translational row ``axis`` (the others as given) with a
    stable sampled loop: :func:`stable_limit` over ``core.force_ki[axis, axis]``."""
    # the closed loop is affine in K_I (u is linear in it): two loops give every other,
    # with the integral's state kept in both (K_I = 1 and 2)
    def closed(ki):
        Ki = core.force_ki.copy()
        Ki[axis, axis] = ki
        return force_loop(replace(core, force_ki=Ki), contact, dt, delay_ticks).closed

    one, two = closed(1.0), closed(2.0)
    slope = two - one

    def rho(ki):
        return spectral_radius(one + (ki - 1.0) * slope)

    return stable_limit(rho, 1e-2, hi, rel=1e-3)
