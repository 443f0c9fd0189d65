"""Checks that catch a mis-described environment: warnings, not errors (and, one error, the
plant's step against its contact, :func:`contact_substeps`).

A wall given with the wrong sign of its normal, or placed where the arm never reaches, still
simulates; it just never makes the contact the task is about. :func:`force_direction` looks
at the desired force before the run, :func:`no_contact` at the run's log after it. Each
returns a message or ``None``; :func:`warn` issues a message as a :class:`ContactWarning` and
:func:`record` keeps it in ``result.meta["warnings"]`` (a list of strings; the CLI prints
each as one ``warning:`` line). Only :class:`~forcelab.environments.SpringWall` is judged;
other environments give ``None``.
"""

from __future__ import annotations

import warnings

import numpy as np

from forcelab.environments.wall import SpringWall

#: A closest approach within this [m] counts as reaching the wall: an arm that starts on
#: the surface and has not pressed yet (a short run) is no mis-placed wall.
REACH = 1e-3
#: Relative tolerance of the sign test of ``f_dᵀ n`` (a desired force at right angles to
#: the normal within it counts as "not along the normal").
TOLERANCE = 1e-9


class ContactWarning(UserWarning):
    """The environment and the desired force do not fit: no contact, or the wrong side."""


def _vec(a) -> str:
    return "(" + ", ".join(f"{float(v):.4g}" for v in np.asarray(a).ravel()) + ")"


def force_direction(environment, reference0) -> str | None:
    """A message when the desired force cannot be exerted on ``environment``, else ``None``.

    ``reference0`` is the reference at the start (a :class:`~forcelab.signals.Reference`);
    its ``f`` is in the frame of ``f_contact``, the force the robot exerts on the wall, so a
    wall can only take ``f = λ n`` with ``λ ≥ 0``. The message names ``n`` when ``f_dᵀ n``
    is negative (``f_d`` pulls away from the surface) or zero while ``f_d`` is not (``f_d``
    lies along the surface).
    """
    if not isinstance(environment, SpringWall):
        return None
    f = getattr(reference0, "f", None)
    if f is None:
        return None
    f = np.asarray(f, float)
    n = environment.normal
    if f.shape != n.shape or not np.all(np.isfinite(f)):
        return None
    size = float(np.linalg.norm(f))
    if size == 0.0:
        return None
    along = float(f @ n)
    if along > TOLERANCE * size:
        return None
    how = ("pushes away from the surface" if along < -TOLERANCE * size
           else "lies along the surface, not along its normal")
    return (f"f_d = {_vec(f)} N {how}: the wall can only be pushed along its normal "
            f"n = {_vec(n)} (f_d·n = {along:.4g} N); check the sign of f_d or of the wall "
            "normal (SpringWall.normal points into the wall; "
            "SpringWall.from_point_normal takes the outward one)")


def no_contact(result, environment, reach: float = REACH) -> str | None:
    """A message when a run against a compliant wall, asked for a force, never reached it.

    Fires when ``environment`` is a :class:`~forcelab.environments.SpringWall`, the logged
    desired force ``f_des`` is finite and non-zero somewhere, the *true* ``f_contact`` is
    zero in every row, and the closest approach ``offset − max nᵀx`` exceeds ``reach`` [m]
    (an arm that starts on the surface and has not pressed yet does not count); it names
    the wall and that distance. Meant for a finished run (a partial one may stop early).
    """
    if not isinstance(environment, SpringWall) or len(result) == 0:
        return None
    f_des = np.asarray(result.f_des, float)
    if not np.any(np.isfinite(f_des) & (f_des != 0.0)):
        return None
    if np.any(np.asarray(result.f_contact) != 0.0):
        return None
    n = environment.normal
    x = np.asarray(result.x, float)
    if x.ndim != 2 or x.shape[1] != n.shape[0]:
        return None
    gap = environment.offset - float(np.max(x @ n))
    if not gap > reach:
        return None
    return (f"no contact in the whole run: the wall at offset {environment.offset:.4g} m "
            f"along n = {_vec(n)} was never reached (closest approach {gap:.4g} m); check "
            "the wall's offset and normal")


def warn(message: str | None, stacklevel: int = 3) -> str | None:
    """Issue ``message`` (if any) as a :class:`ContactWarning` and return it.

    ``stacklevel=3`` names the caller of the function that calls this one (the user's call
    of :func:`forcelab.simulate`), not forcelab's internals.
    """
    if message:
        warnings.warn(message, ContactWarning, stacklevel=stacklevel)
    return message


def record(result, messages) -> list[str]:
    """Append the messages that are not ``None`` to ``meta["warnings"]`` of ``result`` (a
    :class:`~forcelab.sim.result.SimResult`, or a meta ``dict`` itself), once each; returns
    that list (a new one: a list shared with another meta is not changed). Without a
    message the meta is left as it was (no empty list)."""
    meta = result if isinstance(result, dict) else result.meta
    new = [str(m) for m in messages if m]
    if not new:
        return list(meta.get("warnings", []))
    out = list(meta.get("warnings", []))     # a copy: a caller's meta is never changed
    out += [m for k, m in enumerate(new) if m not in out and m not in new[:k]]
    meta["warnings"] = out
    return out


#: The normal force a frictional wall's check assumes, as a multiple of the run's largest
#: desired force along its normal (an impact or an overshoot presses harder than asked).
FORCE_MARGIN = 2.0


def normal_force_bound(reference, environment, duration: float, samples: int = 201):
    """``FORCE_MARGIN`` × the largest desired force along the wall's normal ``f_d·n`` [N]
    over ``samples`` times of the run, or ``None`` (no desired force: a frictional wall's
    tangential mode is then not checked)."""
    n = getattr(environment, "normal", None)
    if n is None:
        return None
    peak = 0.0
    for t in np.linspace(0.0, duration, samples):
        f = getattr(reference(float(t)), "f", None)
        if f is not None and np.shape(f) == np.shape(n):
            peak = max(peak, float(np.asarray(f, float) @ n))
    return FORCE_MARGIN * peak if peak > 0.0 else None


def contact_substeps(plant, dt: float, substeps: int, reference, duration: float) -> int:
    """The substeps the run uses: ``plant.check_step`` (a plant that has one: ``ModelPlant``,
    ``MujocoPlant``) on its contact at the current state, ``substeps`` as given when it
    passes, chosen when it is 0; a ``StiffContactError`` (a ``ValueError``) when the step
    cannot resolve the contact (:mod:`forcelab.plants.step_check`). A plant without the
    method gets ``substeps`` (0 is refused: nothing can choose it)."""
    check = getattr(plant, "check_step", None)
    if check is None:
        if not substeps:
            raise ValueError("sim.substeps = 0 (as many as the contact needs) needs a plant "
                             f"with check_step; {type(plant).__name__} has none")
        return substeps
    env = getattr(plant, "environment", None)
    return check(dt, substeps, lambda: normal_force_bound(reference, env, duration))
