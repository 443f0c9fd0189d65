"""The check :func:`forcelab.simulate` makes before the first tick: is the linearised loop
stable, with margin, at the start configuration against the told contact?

:func:`pre_run` linearises the controller at the start configuration
(``controller.linear_core(q)``, from its nominal model: the check never sees the plant's
objects), closes the sampled loop against the told :class:`~forcelab.stability.core.Contact`
(its normal along the reference's desired force at ``t = 0`` where it does not say; free
space without a contact), and in free space too, as it is before contact (without the
force loop, which is open there), with the run's control period and command delay
(:mod:`forcelab.stability.linearise`), and returns a :class:`Finding`: the
:class:`~forcelab.stability.margins.Margins` and, where the loop is unstable or below a
stated margin, a one-paragraph message naming the axis and the margin and suggesting a
setting that has it:

- unstable (``ρ ≥ 1``) with the position loop to blame, or its position margin (the factor
  on ``K`` and ``D``) below :data:`~forcelab.stability.margins.MIN_GAIN_MARGIN`: the
  damping-ratio-1 setting of ``ModalGains`` at this ``Λ`` (each axis at its own natural
  frequency ``√(K_ii/Λ_ii)``, lowered until its position margin is 2), as stiffness and
  damping;
- the force loop's gain margin below :data:`~forcelab.stability.margins.MIN_GAIN_MARGIN`, its
  integral margin (the factor on ``K_I`` alone) below the same, or its phase margin below
  :data:`~forcelab.stability.margins.MIN_PHASE_MARGIN`: the ``force_ki`` that has the
  margin (half the largest stable one), or both force gains scaled where ``K_F`` alone is
  too high.

A controller without a linear core (``Controller.linear_core`` returns ``None``: the
papers' adaptive and sliding-mode laws) is skipped, and the finding says so. The check
reads, never changes, the controller (``linear_core`` evaluates the nominal model only), so
a run is bitwise the same with it on or off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from forcelab.stability.core import Contact, LinearCore, unit
from forcelab.stability.linearise import force_loop
from forcelab.stability.margins import (MIN_GAIN_MARGIN, MIN_PHASE_MARGIN, UNSTABLE, Margins,
                                        analyse, largest_stable_force_ki, position_margin,
                                        spectral_radius)

#: ``simulate(stability=...)``: warn (the default), raise, or no check.
MODES = ("warn", "strict", False)


class StabilityWarning(UserWarning):
    """A gain set whose linearised loop at the start is unstable or short of margin."""


class UnstableGains(ValueError):
    """``stability="strict"``: the linearised loop is unstable or short of margin."""


@dataclass(frozen=True)
class Finding:
    """What :func:`pre_run` found: ``margins`` (``None`` where skipped), ``message`` (the
    warning, ``None`` where the loop has its margins), ``skipped`` (why not checked),
    ``integral_margin`` (the factor on ``K_I`` alone before instability, ``None`` without
    an integral)."""

    margins: Margins | None
    message: str | None = None
    skipped: str | None = None
    integral_margin: float | None = None

    @property
    def verdict(self) -> str:
        """``"stable"``, ``"short of margin"`` (warned, stable), ``"unstable"`` or ``"not
        checked"`` (no linear core)."""
        if self.margins is None:
            return "not checked"
        if not self.margins.stable:
            return "unstable"
        return "short of margin" if self.message else "stable"

    @property
    def margin_db(self) -> float:
        """One number for a table or a map [dB]: ``20 log10`` of the smallest of the
        position, gain and integral margins; for an unstable loop (every factor below 1:
        the factor its gains must shrink by), of the largest (the easier remedy), so below
        0 dB; NaN where not checked."""
        m = self.margins
        if m is None:
            return math.nan
        factors = [m.position_margin] + [v for v in (m.gain_margin, self.integral_margin)
                                         if v is not None]
        pick = min(factors) if m.stable else max(factors)
        return 20.0 * math.log10(max(pick, 1e-6))

    def summary(self) -> dict:
        """The finding as plain numbers (a table's row, a JSON record)."""
        m = self.margins
        if m is None:
            return {"checked": False, "reason": self.skipped, "verdict": self.verdict,
                    "margin_db": self.margin_db}
        return {"checked": True, "spectral_radius": m.spectral_radius, "axis": m.axis,
                "position_margin": m.position_margin, "gain_margin": m.gain_margin,
                "integral_margin": self.integral_margin, "phase_margin": m.phase_margin,
                "force_axis": m.force_axis, "verdict": self.verdict,
                "margin_db": self.margin_db, "warning": self.message}


def check_mode(mode):
    """``mode`` if it is one of :data:`MODES`; ``ValueError`` naming them otherwise."""
    if mode is True:
        return "warn"
    if mode is None or mode is False:
        return False
    if mode not in ("warn", "strict"):
        raise ValueError(f"stability = {mode!r}: expected 'warn', 'strict' or False")
    return mode


def oriented(contact: Contact | None, f_desired, task_dim: int) -> Contact | None:
    """``contact`` with its normal set: its own, else along ``f_desired`` (the reference's
    desired force at ``t = 0``); ``None`` (free space) where neither says where it is."""
    if contact is None or contact.normal is not None:
        return contact
    if f_desired is None:
        return None
    f = np.asarray(f_desired, float).ravel()[:task_dim]
    if f.shape != (task_dim,) or not np.any(f) or not np.all(np.isfinite(f)):
        return None
    return contact.along(unit(f, "desired force"))


def pre_run(controller, q, dt: float, contact: Contact | None = None, f_desired=None,
            delay_ticks: int = 0) -> Finding:
    """The :class:`Finding` of ``controller`` at the configuration ``q`` (see the module):
    ``contact`` the told environment (normal, if not given, along ``f_desired``), ``dt``
    the control period [s], ``delay_ticks`` the command's delay."""
    linear_core = getattr(controller, "linear_core", None)
    core = linear_core(q) if linear_core is not None else None
    name = type(controller).__name__
    if core is None:
        return Finding(None, skipped=f"{name} has no linear core (not a task-space law of "
                                     "the form τ = Jᵀ F + G)")
    contact = oriented(contact, f_desired, core.task_dim)
    m = analyse(core, contact, dt, delay_ticks)
    free = None
    if contact is not None:      # and before contact: the same law in free space
        fm = analyse(replace(core, force_kp=None, force_ki=None), None, dt, delay_ticks)
        free = message(core, fm, None, None, dt, delay_ticks)
    im = None
    if m.gain_margin is not None and m.force_axis is not None:
        ax = core.axes.index(m.force_axis)
        ki = float(core.force_ki[ax, ax])
        if ki > 0 and m.stable:
            im = largest_stable_force_ki(core, contact, dt, ax, delay_ticks,
                                         hi=ki * 1e4) / ki
    text = message(core, m, im, contact, dt, delay_ticks)
    if free is not None:
        text = free if text is None else f"{text} And before contact: {free}"
    return Finding(m, text, integral_margin=im)


def _where(core: LinearCore, contact, dt, delay_ticks) -> str:
    told = ("in free space" if contact is None else
            f"against the told contact (K_e = {contact.stiffness:g} N/m, D_e = "
            f"{contact.damping:g} N s/m)")
    lam = np.diag(core.inertia)
    return (f"at the start configuration {told}, dt = {dt:g} s"
            + (f", command {delay_ticks} tick(s) late" if delay_ticks else "")
            + f"; task-space inertia diag(Λ) = ({', '.join(f'{v:.3g}' for v in lam)})")


def message(core: LinearCore, m: Margins, integral_margin, contact, dt,
            delay_ticks) -> str | None:
    """The warning for ``m`` (``None`` where the loop is stable with its margins)."""
    short = []
    if not m.stable:
        free = replace(core, force_kp=None, force_ki=None)
        if m.force_axis is not None and _rho(free, contact, dt, delay_ticks) < UNSTABLE:
            short.append(f"the force loop along {m.force_axis} makes the linearised loop "
                         f"unstable (spectral radius {m.spectral_radius:.4f} >= 1; "
                         f"without it {_rho(free, contact, dt, delay_ticks):.4f})")
        else:
            short.append(f"the linearised loop is unstable on axis {m.axis} (spectral "
                         f"radius {m.spectral_radius:.4f} >= 1)")
    else:
        if m.position_margin < MIN_GAIN_MARGIN:
            short.append(f"the position loop's K and D may grow only "
                         f"{m.position_margin:.3g}× before it is unstable (< "
                         f"{MIN_GAIN_MARGIN:g})")
    if m.stable and m.gain_margin is not None:
        if m.gain_margin < MIN_GAIN_MARGIN:
            short.append(f"the force loop along {m.force_axis} has a gain margin of "
                         f"{m.gain_margin:.3g} (K_F and K_I together; < {MIN_GAIN_MARGIN:g})")
        if integral_margin is not None and integral_margin < MIN_GAIN_MARGIN:
            short.append(f"its integral gain force_ki may grow only {integral_margin:.3g}× "
                         f"(< {MIN_GAIN_MARGIN:g})")
        if m.phase_margin is not None and m.phase_margin < MIN_PHASE_MARGIN:
            short.append(f"the force loop along {m.force_axis} has a phase margin of "
                         f"{m.phase_margin:.3g} deg (< {MIN_PHASE_MARGIN:g} deg)")
    if not short:
        return None
    return (f"{core.name}: {'; '.join(short)} {_where(core, contact, dt, delay_ticks)}. "
            f"{suggest(core, m, contact, dt, delay_ticks)}")


def _rho(core, contact, dt, delay_ticks) -> float:
    return spectral_radius(force_loop(core, contact, dt, delay_ticks).closed)


def suggest(core: LinearCore, m: Margins, contact, dt, delay_ticks) -> str:
    """A setting with the margin (see the module)."""
    free = replace(core, force_kp=None, force_ki=None)
    if _rho(free, contact, dt, delay_ticks) >= UNSTABLE or (
            m.stable and m.position_margin < MIN_GAIN_MARGIN) or m.gain_margin is None:
        return _modal(core, contact, dt, delay_ticks)
    k = core.task_dim
    ax = core.axes.index(m.force_axis) if m.force_axis in core.axes[:k] else 0
    ki = float(core.force_ki[ax, ax])
    limit = largest_stable_force_ki(core, contact, dt, ax, delay_ticks, hi=max(ki, 1.0) * 1e4)
    if _rho(replace(core, force_ki=np.zeros((k, k))), contact, dt, delay_ticks) >= UNSTABLE:
        g = m.gain_margin or 0.0
        return (f"Even force_ki = 0 is unstable: force_kp is too high; scale force_kp and "
                f"force_ki by {g / MIN_GAIN_MARGIN:.3g} (a gain margin of "
                f"{MIN_GAIN_MARGIN:g}).")
    return (f"Suggested: force_ki <= {limit / MIN_GAIN_MARGIN:.3g} 1/s on axis "
            f"{core.axes[ax]} (half the largest stable {limit:.3g}; given {ki:.3g}).")


def _modal(core: LinearCore, contact, dt, delay_ticks) -> str:
    """The damping-ratio-1 ``ModalGains`` setting at this ``Λ``, lowered until its position
    margin is :data:`~forcelab.stability.margins.MIN_GAIN_MARGIN`."""
    lam = np.diag(core.inertia)
    w = np.sqrt(np.maximum(np.diag(core.stiffness), 1e-12) / lam)
    for _ in range(40):
        K, D = np.diag(lam * w * w), np.diag(2.0 * w * lam)
        c = replace(core, stiffness=K, damping=D)
        if position_margin(c, contact, dt, delay_ticks) >= MIN_GAIN_MARGIN:
            break
        w = w * 0.7
    else:
        return "No damping-ratio-1 setting is stable here: lower the control period."
    k = core.task_dim
    fmt = ", ".join
    s = (f"Suggested: ModalGains(natural_frequency=({fmt(f'{v:.3g}' for v in w[:k])}), "
         f"damping_ratio=1) at this Λ")
    if core.modal:
        return s + "."
    return (s + f", i.e. stiffness = ({fmt(f'{v:.4g}' for v in np.diag(K)[:k])}) N/m, "
            f"damping = ({fmt(f'{v:.4g}' for v in np.diag(D)[:k])}) N s/m"
            + (f", rotational damping {np.diag(D)[3:].min():.3g} N m s/rad"
               if core.rows == 6 else "")
            + " (ImpedanceGains.from_modal gives it).")
