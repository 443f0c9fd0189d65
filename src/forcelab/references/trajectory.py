"""Task-space and joint-space reference trajectories."""

from __future__ import annotations

import numpy as np

from forcelab.references.signals import Constant, as_signals
from forcelab.signals import Reference
from forcelab.validation import as_matrix


class _Axes:
    """One group of per-axis signals, evaluated with their first two derivatives. A group of
    constants is evaluated once (read-only arrays: a consumer that wrote into a reference
    would corrupt the next tick's); otherwise one array a tick holds the three rows (the
    values, then the first and the second derivatives: the same floats as one array each)."""

    def __init__(self, signals):
        self._fns = ([s.value for s in signals], [s.d1 for s in signals],
                     [s.d2 for s in signals])
        self._all = [f for fns in self._fns for f in fns]
        self._shape = (3, len(signals))
        self.fixed = None
        if all(isinstance(s, Constant) for s in signals):
            self.fixed = tuple(self._frozen(fns) for fns in self._fns)

    @staticmethod
    def _frozen(fns):
        a = np.array([f(0.0) for f in fns])
        a.flags.writeable = False
        return a

    def values(self, t):
        """The signals' values at ``t`` (no derivatives)."""
        if self.fixed is not None:
            return self.fixed[0]
        return np.array([f(t) for f in self._fns[0]])

    def __call__(self, t):
        """``(values, first derivatives, second derivatives)`` at ``t``."""
        if self.fixed is not None:
            return self.fixed
        rows = np.array([f(t) for f in self._all]).reshape(self._shape)
        return rows[0], rows[1], rows[2]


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
    orientation : (3, 3) array_like, optional
        A constant desired end-effector orientation in the task frame (a rotation matrix).
    """

    def __init__(self, position=None, force=None, joint=None, orientation=None):
        conv = (lambda seq, name: None if seq is None else as_signals(seq, name))
        self.position = conv(position, "reference position")
        self.force = conv(force, "reference force")
        self.joint = conv(joint, "reference joint")
        axes = (lambda seq: None if seq is None else _Axes(seq))
        self._p, self._f, self._j = axes(self.position), axes(self.force), axes(self.joint)
        self.orientation = None if orientation is None else _rotation(orientation)

    def __call__(self, t: float) -> Reference:
        x, xd, xdd = _NONE if self._p is None else self._p(t)
        q, qd, qdd = _NONE if self._j is None else self._j(t)
        f = None if self._f is None else self._f.values(t)
        if self.orientation is None:
            return Reference(x, xd, xdd, f, q, qd, qdd)
        return Reference(x, xd, xdd, f, q, qd, qdd, R=self.orientation)


_NONE = (None, None, None)


def _rotation(R) -> np.ndarray:
    """A read-only copy of the rotation matrix ``R``; ``ValueError`` if it is not one."""
    R = as_matrix(R, (3, 3), "reference orientation")
    if not (np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0):
        raise ValueError(f"reference orientation must be a rotation matrix (RᵀR = I, det R = "
                         f"+1), got {np.round(R, 6).tolist()}")
    R = R.copy()
    R.flags.writeable = False
    return R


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
