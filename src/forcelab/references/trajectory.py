"""Task-space and joint-space reference trajectories."""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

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

    def table(self, times) -> "Table":
        """The reference at each of ``times`` (a float array), a row a time: the floats
        ``self(t)`` gives, bit for bit (each signal's ``sample3``: its values and
        derivatives, as its calls give them), far cheaper than a call a time; ``None``
        for a part not given (:class:`TickReference` gives the :class:`Reference` of a row)."""
        times = np.asarray(times, dtype=float)

        def rows(signals, second=True):
            if signals is None:
                return None, None, None
            cols = [s.sample3(times) if second else s.sample(times) for s in signals]
            return tuple(np.ascontiguousarray(np.column_stack([c[i] for c in cols]))
                         if i < len(cols[0]) else None for i in (0, 1, 2))

        x, xd, xdd = rows(self.position)
        q, qd, qdd = rows(self.joint)
        return Table(x, xd, xdd, rows(self.force, False)[0], q, qd, qdd, self.orientation)


class Table(NamedTuple):
    """:meth:`TrajectoryReference.table`: ``x, ẋ, ẍ, f, q, q̇, q̈`` (T, ·) at the sampled
    times, ``None`` where the reference has no such part, the constant orientation ``R`` (or
    ``None``), and the force's rates ``ḟ, f̈`` where the reference gives them (a hybrid
    task's, :meth:`forcelab.controllers.robust_hybrid.HybridTask.table`)."""

    x: np.ndarray | None
    xd: np.ndarray | None
    xdd: np.ndarray | None
    f: np.ndarray | None
    q: np.ndarray | None
    qd: np.ndarray | None
    qdd: np.ndarray | None
    R: np.ndarray | None = None
    fd: np.ndarray | None = None
    fdd: np.ndarray | None = None


def tabulated(reference, times) -> Table | None:
    """``reference``'s :class:`Table` at ``times``, or ``None`` where it has none: a
    :class:`TrajectoryReference`, or a reference whose class declares ``TABULATED = True``
    and whose ``table(times)`` gives one (the floats its calls give, bit for bit; ``None``
    where it cannot, e.g. for a subclass that may change what a call gives). A reference
    that declares nothing is called a tick at a time, whatever its attributes."""
    if type(reference) is TrajectoryReference:
        return reference.table(times)
    if getattr(type(reference), "TABULATED", False) is True:
        return reference.table(times)
    return None


#: The longest run whose reference :class:`TickReference` tabulates (about 60 floats a tick
#: for a planar task; a longer run evaluates it a tick at a time).
TABLE_TICKS = 2_000_000


class TickReference:
    """``reference`` at the ticks ``k`` of a run (``t = k dt``, ``n`` ticks): rows of its
    :func:`tabulated` table where it has one (the floats ``reference(t)`` gives, split
    into row views once, so a tick costs one :class:`Reference`: about 1 µs against 4–25 µs
    a call), else ``reference(t)``, ``ref0`` (its value at 0) at the first tick.
    ``table``: the :class:`Table`, or ``None``."""

    def __init__(self, reference, n: int, dt: float, ref0):
        self.reference, self.ref0, self.table = reference, ref0, None
        if n <= TABLE_TICKS:
            self.table = table = tabulated(reference, np.arange(n) * dt)
        if self.table is not None:
            parts = (table.x, table.xd, table.xdd, table.f, table.q, table.qd, table.qdd,
                     table.fd, table.fdd)
            self._rows = [[None] * n if a is None else list(a) for a in parts]

    def __call__(self, k: int, t: float) -> Reference:
        if self.table is None:
            return self.ref0 if k == 0 else self.reference(t)
        r = self._rows
        return Reference(r[0][k], r[1][k], r[2][k], r[3][k], r[4][k], r[5][k], r[6][k],
                         r[7][k], r[8][k], self.table.R)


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


#: Checks that passed, by :func:`_reach_key` (every scenario build checks its reference: a
#: sweep's or a test suite's builds of one task repeat the same 50 inverse kinematics).
_REACHABLE: dict = {}


def _frozen(value) -> bool:
    """``value`` cannot change: a number, or a frozen dataclass (a signal) of such values
    (a tuple of them, a :class:`~forcelab.references.signals.Sum`'s terms, included)."""
    if isinstance(value, (int, float, str)):
        return True
    if isinstance(value, tuple):
        return all(map(_frozen, value))
    params = getattr(type(value), "__dataclass_params__", None)
    return (params is not None and params.frozen
            and all(_frozen(getattr(value, f.name)) for f in dataclasses.fields(value)))


def _reach_key(robot, reference, duration, samples, q0, axes):
    """What a check's outcome depends on, or ``None`` where it cannot be told: the arm's
    kinematics and limits (its forward kinematics and Jacobian at three fixed
    configurations, which any change of a joint's placement, axis or type moves, and the
    limits, as bytes), the reference's position signals (frozen dataclasses: equal
    signals give equal keys), the duration, the samples, the start and the axes."""
    if (type(reference) is not TrajectoryReference or not hasattr(robot, "kinematics")
            or reference.position is None or not all(map(_frozen, reference.position))):
        return None
    probes = np.linspace(-0.9, 1.1, 3 * robot.nq).reshape(3, robot.nq)
    shape = b"".join(np.concatenate([x.ravel(), J.ravel()]).tobytes()
                     for x, J in map(robot.kinematics, probes))
    limits = np.concatenate([robot.limits.lower, robot.limits.upper]).tobytes()
    start = None if q0 is None else np.asarray(q0, float).tobytes()
    return (shape, limits, reference.position, float(duration), int(samples), start,
            None if axes is None else tuple(axes))


def check_reachable(robot, reference, duration: float, samples: int = 50, q0=None,
                    axes=None) -> None:
    """Raise ``ValueError`` if the position reference leaves the workspace within ``duration``.

    ``axes`` restricts the check to the motion-controlled axes: a force-controlled axis's
    position value is replaced by the current solution's (``None``: check every axis).
    A check that passed is remembered (:func:`_reach_key`), so the same arm and reference
    are checked once a process.
    """
    key = _reach_key(robot, reference, duration, samples, q0, axes)
    if key is not None and key in _REACHABLE:
        return
    _check_reachable(robot, reference, duration, samples, q0, axes)
    if key is not None:
        if len(_REACHABLE) > 1024:
            _REACHABLE.clear()
        _REACHABLE[key] = True


def _check_reachable(robot, reference, duration, samples, q0, axes) -> None:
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
