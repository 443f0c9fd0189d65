"""Performance metrics of logged signals. Errors are always computed from true signals.

All functions take a time vector ``t`` (T,) [s] where needed and an error ``e`` of shape (T,)
or (T, k); vector errors are reduced by the Euclidean norm per sample unless stated.
"""

from __future__ import annotations

import numpy as np


def _norm(e) -> np.ndarray:
    e = np.asarray(e, float)
    return np.abs(e) if e.ndim == 1 else np.linalg.norm(e, axis=1)


def _window(t, mask_from: float | None, mask_to: float | None = None):
    t = np.asarray(t, float)
    lo = t[0] if mask_from is None else mask_from
    hi = t[-1] if mask_to is None else mask_to
    return (t >= lo - 1e-12) & (t <= hi + 1e-12)


def iae(t, e, t_from: float | None = None, t_to: float | None = None) -> float:
    """Integral of the absolute error, ``∫ |e| dt`` (trapezoidal) [unit·s]."""
    m = _window(t, t_from, t_to)
    return float(np.trapezoid(_norm(e)[m], np.asarray(t)[m]))


def rms(e, t=None, t_from: float | None = None) -> float:
    """Root mean square of ``|e|`` (over samples at or after ``t_from`` if given)."""
    a = _norm(e)
    if t is not None and t_from is not None:
        a = a[_window(t, t_from)]
    return float(np.sqrt(np.mean(a**2)))


def max_abs(e) -> float:
    """Largest ``|e|``."""
    return float(np.max(_norm(e)))


def final_window_max(t, e, window: float) -> float:
    """Largest ``|e|`` over the last ``window`` seconds (the ultimate bound)."""
    t = np.asarray(t, float)
    return float(np.max(_norm(e)[t >= t[-1] - window - 1e-12]))


def control_effort(t, tau) -> float:
    """``∫ ‖τ‖² dt`` [N² m² s]."""
    return float(np.trapezoid(_norm(tau) ** 2, np.asarray(t, float)))


def chattering_index(t, tau) -> float:
    """Total variation of the command per second, ``Σ_k ‖τ_k − τ_{k−1}‖₁ / T`` [N m/s].

    A smooth command at a fixed rate has an index close to ``∫‖τ̇‖₁ dt / T``; a switching
    command adds twice its switching amplitude at every sign change.
    """
    tau = np.asarray(tau, float)
    tau = tau[:, None] if tau.ndim == 1 else tau
    t = np.asarray(t, float)
    T = t[-1] - t[0]
    return float(np.sum(np.abs(np.diff(tau, axis=0))) / T) if T > 0 else 0.0


def roughness(t, tau, window: float = 0.025) -> float:
    """Chattering measure independent of scale: the total variation of ``τ``
    (:func:`chattering_index`) over that of its ``window``-long moving average; about 1 for
    a smooth command, far above 1 for a switching one."""
    t, tau = np.asarray(t, float), np.asarray(tau, float)
    tau = tau[:, None] if tau.ndim == 1 else tau
    n = max(1, round(window / (t[1] - t[0])))
    kern = np.ones(n) / n
    smooth = np.column_stack([np.convolve(tau[:, j], kern, mode="valid")
                              for j in range(tau.shape[1])])
    return chattering_index(t, tau) / chattering_index(t[: len(smooth)], smooth)


def settle_time(t, e, band: float) -> float:
    """First time after which ``|e|`` stays within ``band`` (``inf`` if never)."""
    a = _norm(e)
    outside = np.nonzero(a > band)[0]
    t = np.asarray(t, float)
    if outside.size == 0:
        return float(t[0])
    i = outside[-1] + 1
    return float(t[i]) if i < t.size else float("inf")


def axes(result) -> tuple[list[int], list[int]]:
    """``(motion_axes, force_axes)`` of a run: ``result.meta``'s where given (not ``None``),
    else inferred from the logged reference.

    Inferred, the force axes are the columns of ``f_des`` that are finite and non-zero in some
    row (a force is asked for there), and the motion axes the columns of ``x_des`` that are
    finite in every row and are not force axes (the position a force axis logs is not
    tracked). Force axes count as task axes only where ``f_des`` has as many columns as
    ``x_des``; a constraint's multipliers do not. So a hand-built run without a scenario's
    meta still has its force error and force panels.
    """
    meta = result.meta
    fa = meta.get("force_axes")
    if fa is None:
        f_des = np.asarray(result.f_des, float)
        fa = [j for j in range(f_des.shape[1])
              if np.any(np.isfinite(f_des[:, j]) & (f_des[:, j] != 0.0))]
    ma = meta.get("motion_axes")
    if ma is None:
        x_des = np.asarray(result.x_des, float)
        skip = set(fa) if result.f_des.shape[1] == x_des.shape[1] else set()
        ma = [j for j in range(x_des.shape[1])
              if j not in skip and np.all(np.isfinite(x_des[:, j]))]
    return [int(j) for j in ma], [int(j) for j in fa]


def task_errors(result, motion_axes=None, force_axes=None):
    """True position and force errors of a run, on its motion- and force-controlled axes.

    ``e_x = x − x_des`` on ``motion_axes`` and ``e_f = f_contact − f_des`` on ``force_axes``
    (defaults: :func:`axes`, from ``result.meta`` or inferred from the reference). Both come
    from the plant's *true* signals.
    """
    ma, fa = axes(result)
    ma = ma if motion_axes is None else list(motion_axes)
    fa = fa if force_axes is None else list(force_axes)
    e_x = result.x[:, ma] - result.x_des[:, ma]
    e_f = result.f_contact[:, fa] - result.f_des[:, fa]
    return e_x, e_f


def summary(result, t_from: float = 0.0) -> dict:
    """IAE and RMS of the true task-position, joint-position and force errors (each where the
    reference defines it), and the chattering index."""
    t = result.t
    e_x, e_f = task_errors(result)
    out = {}
    if e_x.shape[1] and np.all(np.isfinite(e_x)):
        out |= {"iae_position": iae(t, e_x, t_from), "rms_position": rms(e_x, t, t_from)}
    q_des = result.signals.get("q_des")
    if q_des is not None and np.all(np.isfinite(q_des)):
        e_q = result.q - q_des
        out |= {"iae_joint": iae(t, e_q, t_from), "rms_joint": rms(e_q, t, t_from)}
    if e_f.shape[1] and np.all(np.isfinite(e_f)):
        out |= {"iae_force": iae(t, e_f, t_from), "rms_force": rms(e_f, t, t_from)}
    out["chattering"] = chattering_index(t, result.tau)
    return out


def normal_force(f_contact, f_des) -> np.ndarray:
    """The contact force along the desired force's direction (T,) [N]: ``f_contact`` (T, k)
    projected on the unit direction of the first non-zero row of ``f_des`` (T, k) (the
    push), so that pressing is positive whatever the frame (a table pressed along −z: −f_z).
    With no non-zero ``f_des``, the norm of ``f_contact``."""
    f = np.atleast_2d(np.asarray(f_contact, float).T).T
    d = np.atleast_2d(np.asarray(f_des, float).T).T
    if f.shape[1] == 0:
        return np.zeros(f.shape[0])
    rows = np.nonzero(np.all(np.isfinite(d), axis=1) & np.any(d != 0.0, axis=1))[0]
    if rows.size == 0 or d.shape[1] != f.shape[1]:
        return np.linalg.norm(f, axis=1)
    n = d[rows[0]] / np.linalg.norm(d[rows[0]])
    return f @ n


def contact_mask(f_normal, threshold: float = 1e-6) -> np.ndarray:
    """Samples in contact: a normal force above ``threshold`` [N]."""
    return np.asarray(f_normal, float) > threshold


def peak_impact_force(t, f_normal, window: float = 0.5, threshold: float = 1e-6) -> float:
    """Largest normal force within ``window`` [s] of the first contact [N] (the impact; for
    a run that starts in contact, its start-up transient); NaN if contact is never made."""
    t = np.asarray(t, float)
    f = np.asarray(f_normal, float)
    on = np.nonzero(contact_mask(f, threshold))[0]
    if on.size == 0:
        return float("nan")
    t0 = t[on[0]]
    return float(np.max(f[(t >= t0 - 1e-12) & (t <= t0 + window + 1e-12)]))


def contact_losses(f_normal, threshold: float = 1e-6) -> int:
    """How many times contact is lost after it is first made: transitions from a normal
    force above ``threshold`` [N] to one at or below it (a bounce counts once)."""
    on = contact_mask(f_normal, threshold)
    return int(np.count_nonzero(on[:-1] & ~on[1:]))


def steady_state_error(t, e, window: float) -> float:
    """Mean ``|e|`` over the last ``window`` seconds."""
    t = np.asarray(t, float)
    return float(np.mean(_norm(e)[t >= t[-1] - window - 1e-12]))


def overshoot(y, target: float) -> float:
    """Largest excursion of ``y`` past a constant ``target``, relative to ``|target|``
    (0 if it never passes; ``target`` ≠ 0), for a step toward ``target`` from below."""
    y = np.asarray(y, float)
    if target == 0:
        raise ValueError("overshoot needs a non-zero target")
    s = np.sign(target)
    return float(max(0.0, np.max(s * (y - target))) / abs(target))
