"""Task-space and joint-space reference trajectories."""

from __future__ import annotations

import numpy as np

from forcelab.references.signals import as_signals
from forcelab.signals import Reference


def _stack(signals, t, order):
    if signals is None:
        return None
    if order == 0:
        return np.array([s.value(t) for s in signals])
    if order == 1:
        return np.array([s.d1(t) for s in signals])
    return np.array([s.d2(t) for s in signals])


class TrajectoryReference:
    """A reference made of per-axis :class:`~forcelab.references.signals.Signal`s.

    Parameters
    ----------
    position : sequence of Signal or float, optional
        Task-frame position per axis [m].
    force : sequence of Signal or float, optional
        Desired contact force per component, same frame as ``f_contact`` [N].
    joint : sequence of Signal or float, optional
        Joint positions [rad].
    """

    def __init__(self, position=None, force=None, joint=None):
        conv = (lambda seq, name: None if seq is None else as_signals(seq, name))
        self.position = conv(position, "reference position")
        self.force = conv(force, "reference force")
        self.joint = conv(joint, "reference joint")

    def __call__(self, t: float) -> Reference:
        p, j = self.position, self.joint
        return Reference(_stack(p, t, 0), _stack(p, t, 1), _stack(p, t, 2),
                         _stack(self.force, t, 0), _stack(j, t, 0), _stack(j, t, 1),
                         _stack(j, t, 2))


def check_reachable(robot, reference, duration: float, samples: int = 50, q0=None,
                    axes=None) -> None:
    """Raise ``ValueError`` if the position reference leaves the workspace within ``duration``.

    ``axes`` restricts the check to the motion-controlled axes: a force-controlled axis's
    position value is replaced by the current solution's (``None``: check every axis).
    """
    q = robot.neutral() if q0 is None else np.asarray(q0, float)
    for t in np.linspace(0.0, duration, samples):
        try:
            x = reference(t).x
        except (OverflowError, FloatingPointError):
            x = np.array([np.inf])
        if x is None:
            return
        if not np.all(np.isfinite(x)):
            raise ValueError(f"the position reference is not finite at t = {t:.3f} s "
                             f"(x_des = {x.tolist()} m): check the task's amplitudes and "
                             "frequencies")
        if axes is not None:
            xf = robot.fk(q)
            x = np.where(np.isin(np.arange(x.size), axes), x, xf)
        try:
            with np.errstate(over="raise", invalid="raise"):
                q = robot.inverse_kinematics(x, q)
        except (ValueError, FloatingPointError):
            raise ValueError(f"the reference leaves the workspace of {robot.name!r} at "
                             f"t = {t:.3f} s (x_des = {np.round(x, 4).tolist()} m)") from None
