"""Verdicts on a run: ok, degraded or unsafe, judged by what a person watching it would see.

One error figure (an RMS, or its ratio to a fault-free run) hides what matters most at a
contact: a press that winds up to many times its force, a surface that bounces, a motion
that lags far behind its reference, a joint past its limit. :func:`judge` looks at each of
them in the run's TRUE signals (``f_contact``, ``f_des``, ``x``, ``x_des``, ``q``,
``q_des``, ``meta["limit_violations"]``) and returns a :class:`Verdict`: a status, one
one-line :class:`Finding` per criterion that fired, and every number it measured. The
thresholds are one frozen :class:`Criteria` (units and meaning stated per field); the fault
matrix (``app/faults.py``), ``compare`` (``comparison/run.py``) and the Monte Carlo
(``scenarios/montecarlo.py``) share them. ``docs/verdicts.md`` says how the defaults were
chosen from the shipped runs and which shipped runs they rate degraded or unsafe.

    v = judge(result)                     # Verdict(status='degraded', findings=(...), ...)
    v.text()                              # 'degraded: 139 contact losses'
    judge(faulty, free=fault_free)        # adds force/motion ratios against the free run

Nothing here knows a paper, a scenario or the catalog.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from forcelab.metrics import axes, normal_force, rms, task_errors
from forcelab.validation import positive

#: The statuses, best first.
STATUSES = ("ok", "degraded", "unsafe")


@dataclass(frozen=True)
class Criteria:
    """The thresholds of :func:`judge`. Force figures are relative to the task's force
    ``f_ref`` = the largest ``|f_d|`` along the push over the run [N]; motion figures to the
    task's tolerance (:meth:`tolerance`).

    Attributes
    ----------
    overshoot_degraded, overshoot_unsafe : float
        [1] How far the peak true normal force goes past the task's force, ``(max |f_n| −
        f_ref) / f_ref`` (an impact, a start-up transient, a bounce): above 0.35 (35 %)
        degraded, above 1.0 (100 %, twice the task's force) unsafe. Against the largest
        ``f_d`` rather than ``f_d(t)``: a force that lags a varying ``f_d = 1 + sin t``
        while staying under its top is a tracking error (the RMS figures), not pressing
        harder than asked.
    windup_multiple : float
        [1] Mean ``|f_n|`` (true normal force) over the last ``windup_window`` of the run
        above this multiple of ``f_ref``: unsafe, "windup" (a force integral running away on a
        saturated or lost force signal keeps pressing harder). Over the end of the run, not
        its peak: a transient after a step or an impact that settles back is overshoot.
    windup_window : float
        [1] The final share of the run over which the windup force is averaged.
    contact_threshold : float
        [N] A normal force at or below it is out of contact.
    contact_fraction : float
        [1] A loss counts only where the desired force at its start is at least this
        fraction of ``f_ref``: letting go where ``f_d`` falls to 0 is what was asked.
    min_gap : float
        [s] A loss of contact counts only once the gap lasts this long: a single noisy
        sample at the edge of contact is not a bounce.
    losses_degraded : int
        Losses of contact after the first contact (each at least ``min_gap`` long) from
        which a run is degraded.
    lag_fraction : float
        [1] The task's motion tolerance as a fraction of its reference's own motion (RMS
        about its mean), never below ``lag_floor``; a true motion RMS error above the
        tolerance is degraded ("lag").
    lag_floor : float
        [m, or rad for a joint-space task] The smallest tolerance.
    ratio_degraded : float
        [1] Against a fault-free run (``judge(..., free=...)``): the force or motion RMS
        error grown past this multiple is degraded ("motion ×72"), when the growth also
        exceeds ``ratio_floor_force`` × ``f_ref`` (force) or ``lag_floor`` (motion), so a
        tiny error that doubles is not flagged.
    ratio_floor_force : float
        [1] See ``ratio_degraded``.
    limits_degraded : bool
        A recorded joint-limit violation (``meta["limit_violations"]``) makes the run
        degraded.
    """

    overshoot_degraded: float = 0.35
    overshoot_unsafe: float = 1.0
    windup_multiple: float = 3.0
    windup_window: float = 0.1
    contact_threshold: float = 1e-6
    contact_fraction: float = 0.2
    min_gap: float = 0.005
    losses_degraded: int = 5
    lag_fraction: float = 0.1
    lag_floor: float = 0.005
    ratio_degraded: float = 3.0
    ratio_floor_force: float = 0.05
    limits_degraded: bool = True

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "limits_degraded":
                if not isinstance(v, bool):
                    raise ValueError(f"Criteria.limits_degraded must be True or False, got {v!r}")
            elif f.name == "losses_degraded":
                if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                    raise ValueError(f"Criteria.losses_degraded = {v!r}: expected a whole "
                                     "number >= 1")
            elif f.name == "contact_threshold":
                if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                    raise ValueError(f"Criteria.contact_threshold = {v!r}: expected a finite "
                                     "number >= 0 [N]")
            else:
                positive(v, f"Criteria.{f.name}")
        for name in ("windup_window", "contact_fraction"):
            if getattr(self, name) > 1:
                raise ValueError(f"Criteria.{name} = {getattr(self, name)!r}: expected a "
                                 "fraction in (0, 1]")
        if self.overshoot_unsafe < self.overshoot_degraded:
            raise ValueError(f"Criteria.overshoot_unsafe = {self.overshoot_unsafe!r} is below "
                             f"overshoot_degraded = {self.overshoot_degraded!r}")

    def tolerance(self, reference_motion_rms: float) -> float:
        """The motion tolerance of a task whose reference moves ``reference_motion_rms`` (RMS
        about its mean) [m or rad]."""
        r = reference_motion_rms if math.isfinite(reference_motion_rms) else 0.0
        return max(self.lag_fraction * r, self.lag_floor)


#: The thresholds the fault matrix, ``compare`` and the Monte Carlo use.
DEFAULT = Criteria()


@dataclass(frozen=True)
class Finding:
    """One criterion that fired: its name (``overshoot``, ``windup``, ``contact losses``,
    ``lag``, ``limits``, ``force ratio``, ``motion ratio``), the status it gives, and a
    one-line text with the number (``"windup, 197 N at the end = 19.7× f_d"``)."""

    criterion: str
    status: str
    text: str


@dataclass(frozen=True)
class Verdict:
    """``status`` (:data:`STATUSES`: the worst of the findings, ``"ok"`` without any), the
    :class:`Finding`\\ s, and ``numbers``: every quantity measured (NaN where the run has no
    such signal): ``f_ref`` [N], ``peak_force`` [N], ``overshoot`` [1], ``windup`` [1] (mean
    force over the run's end / ``f_ref``), ``contact_losses``, ``rms_motion`` [m or rad],
    ``tolerance`` [m or rad], ``lag`` [1], ``limit_violations``, and with a fault-free run
    ``force_ratio``, ``motion_ratio`` [1]."""

    status: str
    findings: tuple = ()
    numbers: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def text(self) -> str:
        """``"ok"``, or the status and the findings of that status first, then the milder
        ones: ``"unsafe: overshoot 628 % (14.6 N on f_d 2 N); degraded: 139 contact
        losses"``."""
        if not self.findings:
            return self.status
        parts = []
        for s in reversed(STATUSES[1:]):
            mine = [f.text for f in self.findings if f.status == s]
            if mine:
                parts.append(f"{s}: {', '.join(mine)}")
        return "; ".join(parts)


def num(x: float) -> str:
    """``x`` to three significant figures without an exponent below a million and without
    trailing zeros (``3520``, ``0.266``, ``15``), for the one-line findings."""
    if not math.isfinite(x) or x == 0 or abs(x) >= 1e6 or abs(x) < 1e-3:
        return f"{x:.3g}"
    text = f"{x:.{max(0, 2 - math.floor(math.log10(abs(x))))}f}"
    return text.rstrip("0").rstrip(".") if "." in text else text


def worst(statuses) -> str:
    """The worst of some :data:`STATUSES` (``"ok"`` for none)."""
    return max(statuses, key=STATUSES.index, default="ok")


def _motion_error(result):
    """``(e, e_ref, unit)``: the true motion error on the task's motion axes (the joint error
    of a joint-space task) and the reference it follows; ``(None, None, "")`` for none."""
    e_x, _ = task_errors(result)
    if e_x.shape[1] and np.all(np.isfinite(e_x)):
        ma = axes(result)[0]
        return e_x, np.asarray(result.x_des, float)[:, ma], "m"
    q_des = result.signals.get("q_des")
    if q_des is not None and np.all(np.isfinite(q_des)):
        return result.q - q_des, np.asarray(q_des, float), "rad"
    return None, None, ""


def _gaps(t, on, min_gap: float, wanted=None) -> int:
    """Losses of contact after the first contact lasting at least ``min_gap`` [s] (a gap
    still open at the end counts once it is that long), where ``wanted`` (bool (T,), if
    given) holds at the sample the gap starts."""
    idx = np.nonzero(on)[0]
    if idx.size == 0:
        return 0
    on = on[idx[0]:]
    t = np.asarray(t, float)[idx[0]:]
    wanted = None if wanted is None else np.asarray(wanted)[idx[0]:]
    starts = np.nonzero(on[:-1] & ~on[1:])[0] + 1            # first sample off
    ends = np.nonzero(~on[:-1] & on[1:])[0] + 1              # first sample back on
    n = 0
    for s in starts:
        if wanted is not None and not wanted[s]:
            continue
        later = ends[ends > s]
        t_end = t[later[0]] if later.size else t[-1] + (t[-1] - t[-2] if t.size > 1 else 0.0)
        n += (t_end - t[s]) >= min_gap - 1e-12
    return int(n)


def _force_numbers(result, c: Criteria) -> dict:
    _, fa = axes(result)
    nan = math.nan
    out = {"f_ref": nan, "peak_force": nan, "overshoot": nan, "windup": nan,
           "contact_losses": nan}
    if not fa:
        return out
    f = np.asarray(result.f_contact, float)[:, fa]
    d = np.asarray(result.f_des, float)[:, fa]
    f_n, f_d = normal_force(f, d), normal_force(d, d)
    keep = np.isfinite(f_n) & np.isfinite(f_d)
    if not np.any(keep) or not np.any(f_d[keep] != 0):
        return out
    t = np.asarray(result.t, float)
    f_ref = float(np.max(np.abs(f_d[keep])))
    end = keep & (t >= t[-1] - c.windup_window * (t[-1] - t[0]) - 1e-12)
    mag = np.abs(f_n)                      # a bilateral constraint pulls as hard as it pushes
    peak = float(np.max(mag[keep]))
    out |= {"f_ref": f_ref, "peak_force": peak, "overshoot": max(0.0, peak - f_ref) / f_ref,
            "windup": float(np.mean(mag[end])) / f_ref if np.any(end) else nan}
    # a unilateral contact never pulls: a normal force that goes negative is a bilateral
    # constraint's multiplier (or a hand's force), which cannot be lost
    if np.min(f_n[keep]) >= -c.contact_threshold:
        out["contact_losses"] = _gaps(t[keep], f_n[keep] > c.contact_threshold, c.min_gap,
                                      f_d[keep] >= c.contact_fraction * f_ref)
    return out


def _ratio(err, free) -> float:
    return err / free if math.isfinite(err) and math.isfinite(free) and free > 0 else math.nan


def errors(result) -> tuple[float, float]:
    """``(force RMS error [N], motion RMS error [m or rad])`` of a run's true signals, NaN
    where it has none (the figures the fault-free ratios compare)."""
    _, e_f = task_errors(result)
    e_m, _, _ = _motion_error(result)
    f = rms(e_f) if e_f.shape[1] and np.all(np.isfinite(e_f)) else math.nan
    return f, (rms(e_m) if e_m is not None else math.nan)


def judge(result, criteria: Criteria = DEFAULT, *, free=None,
          tolerance: float | None = None) -> Verdict:
    """The :class:`Verdict` of one finished run, from its true signals.

    Parameters
    ----------
    result : SimResult
        The run (``f_contact``, ``f_des``, ``x``, ``x_des``, ``q_des``; ``meta``'s axes and
        ``limit_violations`` where present).
    criteria : Criteria
        The thresholds (default :data:`DEFAULT`).
    free : SimResult or tuple, optional
        The same task's fault-free run (or its :func:`errors`): adds ``force_ratio`` and
        ``motion_ratio`` and the findings of an error grown past ``criteria.ratio_degraded``.
    tolerance : float, optional
        [m or rad] The task's motion tolerance; default :meth:`Criteria.tolerance` of the
        reference's own motion.
    """
    c = criteria
    nums = _force_numbers(result, c)
    found: list[Finding] = []
    f_ref = nums["f_ref"]
    if math.isfinite(nums["windup"]) and nums["windup"] > c.windup_multiple:
        found.append(Finding("windup", "unsafe",
                             f"windup, {num(nums['windup'] * f_ref)} N at the end = "
                             f"{num(nums['windup'])}× f_d"))
    if f_ref > 0 and not nums["peak_force"] > 0:      # asked for a force, never touched
        found.append(Finding("no contact", "degraded",
                             f"no contact: the true force stayed 0 on f_d {num(f_ref)} N"))
    ov = nums["overshoot"]
    if math.isfinite(ov) and ov > c.overshoot_degraded:
        peak = nums["peak_force"]
        what = (f"overshoot {num(100 * ov)} % ({num(peak)} N on f_d {num(f_ref)} N)" if ov < 9
                else f"overshoot, peak {num(peak)} N = {num(peak / f_ref)}× f_d")
        found.append(Finding("overshoot", "unsafe" if ov > c.overshoot_unsafe else "degraded",
                             what))
    n = nums["contact_losses"]
    if math.isfinite(n) and n >= c.losses_degraded:
        found.append(Finding("contact losses", "degraded", f"{int(n)} contact losses"))
    e_m, ref, unit = _motion_error(result)
    nums |= {"rms_motion": math.nan, "tolerance": math.nan, "lag": math.nan}
    if e_m is not None:
        spread = ref - np.mean(ref, axis=0)
        tol = c.tolerance(rms(spread)) if tolerance is None else float(tolerance)
        err = rms(e_m)
        nums |= {"rms_motion": err, "tolerance": tol, "lag": err / tol}
        if err > tol:
            found.append(Finding("lag", "degraded", f"lag, motion RMS {num(err)} {unit} = "
                                                    f"{num(err / tol)}× tolerance {num(tol)}"))
    viol = list(result.meta.get("limit_violations") or ())
    nums["limit_violations"] = len(viol)
    if viol and c.limits_degraded:
        kinds = ", ".join(dict.fromkeys(f"{v['kind']} j{v['joint']}" for v in viol))
        found.append(Finding("limits", "degraded", f"limits: {kinds}"))
    if free is not None:
        f_free, m_free = free if isinstance(free, tuple) else errors(free)
        f_err, m_err = errors(result)
        rf, rm = _ratio(f_err, f_free), _ratio(m_err, m_free)
        nums |= {"force_ratio": rf, "motion_ratio": rm}
        floor_f = c.ratio_floor_force * f_ref if math.isfinite(f_ref) else 0.0
        if math.isfinite(rf) and rf > c.ratio_degraded and f_err - f_free > floor_f:
            found.append(Finding("force ratio", "degraded", f"force ×{num(rf)}"))
        if math.isfinite(rm) and rm > c.ratio_degraded and m_err - m_free > c.lag_floor:
            found.append(Finding("motion ratio", "degraded", f"motion ×{num(rm)}"))
    return Verdict(worst(f.status for f in found), tuple(found), nums)


def criteria_text(c: Criteria = DEFAULT) -> str:
    """One line naming the criteria and their thresholds (for a console summary)."""
    return (f"overshoot (peak force past f_d) > {100 * c.overshoot_degraded:g} % degraded, "
            f"> {100 * c.overshoot_unsafe:g} % unsafe; windup (mean force over the last "
            f"{100 * c.windup_window:g} % of the run > {c.windup_multiple:g}× f_d) unsafe; "
            f">= {c.losses_degraded} contact losses of >= {1e3 * c.min_gap:g} ms after first "
            f"contact degraded; motion RMS > "
            f"tolerance (max({c.lag_fraction:g} × reference motion RMS, {c.lag_floor:g})) "
            "degraded; any joint-limit violation degraded; no contact while f_d > 0 "
            "degraded")


__all__ = ["DEFAULT", "STATUSES", "Criteria", "Finding", "Verdict", "criteria_text", "errors",
           "judge", "num", "worst"]
