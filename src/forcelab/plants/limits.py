"""What an arm's declared limits are and the record of their violations, kept by both plants.

:class:`LimitMonitor` watches position, velocity and effort at every control tick and keeps
one record per (kind, joint): ``docs/limits.md``.
"""

from __future__ import annotations

import math

import numpy as np

from forcelab.robots.model import RobotModel

#: A position range this wide (or an infinite bound) is no limit: no stop, nothing logged
#: (the ±1e6-style ranges of unlimited joints; the same rule as ``to_mjcf(limits=True)``).
UNLIMITED_RANGE = 1e6
_EMPTY = np.zeros(0)
_KINDS = ("position", "velocity", "effort")


def _flag(value, name: str) -> bool:
    """``value`` if it is a bool, else a ``ValueError`` naming ``name``."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return bool(value)


class LimitMonitor:
    """Watches an arm's declared limits at every control tick and records each violation.

    A plant owns one and calls :meth:`observe` with each tick's true state and :meth:`command`
    with each tick's command. Which limits count (``robot.limits``):

    - **position**: joints with both bounds finite and a range narrower than
      :data:`UNLIMITED_RANGE`;
    - **velocity** and **effort**: finite and > 0 (0, like inf, means "not declared").

    A violation is kept per (kind, joint) over the run: its first and last time, the number of
    control ticks it lasted, the number of separate episodes and the worst excess beyond the
    limit, with its unit (:meth:`report`, JSON-friendly). :attr:`excess` is ``None`` at a tick
    with no position or velocity violation, else ``(position, velocity)`` (nq,) signed
    excesses (0 inside); :attr:`command_excess` the same for the last command.
    """

    def __init__(self, robot: RobotModel):
        L, m = robot.limits, robot.model
        self.nq = robot.nq
        self.names = [m.names[i] for i in range(1, m.njoints)]
        prismatic = ["Prismatic" in m.joints[i].shortname() or
                     m.joints[i].shortname().startswith("JointModelP")
                     for i in range(1, m.njoints)]
        self.units = {"position": ["m" if p else "rad" for p in prismatic],
                      "velocity": ["m/s" if p else "rad/s" for p in prismatic],
                      "effort": ["N" if p else "N m" for p in prismatic]}
        lo, hi = L.lower, L.upper
        self.position = [(i, float(lo[i]), float(hi[i])) for i in range(self.nq)
                         if np.isfinite(lo[i]) and np.isfinite(hi[i])
                         and hi[i] - lo[i] < UNLIMITED_RANGE]
        self.velocity = [(i, float(L.velocity[i])) for i in range(self.nq)
                         if np.isfinite(L.velocity[i]) and L.velocity[i] > 0]
        self.effort = [(i, float(L.effort[i])) for i in range(self.nq)
                       if np.isfinite(L.effort[i]) and L.effort[i] > 0]
        eff = np.full(self.nq, np.inf)
        for i, e in self.effort:
            eff[i] = e
        self.effort_bound = eff            # ±inf where no effort is declared
        self.clear()

    def clear(self) -> None:
        """Forget every record (a new run)."""
        self._records: dict = {}
        self._open: set = set()            # (kind, joint) violating at the previous tick
        self._open_cmd: set = set()
        self.excess = None
        self.command_excess = None

    # ------------------------------------------------------------- per tick
    def observe(self, t: float, q: np.ndarray, v: np.ndarray) -> None:
        """Check the true state at a control tick (pure Python on floats: no numpy call and
        no allocation while every joint is inside its limits)."""
        hits = None
        if self.position:
            ql = q.tolist()
            for i, lo, hi in self.position:
                x = ql[i]
                if x > hi:
                    hits = hits or []
                    hits.append(("position", i, x - hi, hi))
                elif x < lo:
                    hits = hits or []
                    hits.append(("position", i, x - lo, lo))
        if self.velocity:
            vl = v.tolist()
            for i, vmax in self.velocity:
                s = vl[i]
                if s > vmax or s < -vmax:
                    hits = hits or []
                    hits.append(("velocity", i, s - math.copysign(vmax, s), vmax))
        if hits is None:
            self.quiet()
            return
        pos, vel = np.zeros(self.nq), np.zeros(self.nq)
        for kind, i, e, _ in hits:
            (pos if kind == "position" else vel)[i] = e
        self.excess = (pos, vel)
        self._open = self._record(t, hits, self._open)

    def quiet(self) -> None:
        """A tick the plant knows to be inside every position and velocity limit."""
        self.excess = None
        if self._open:
            self._open = set()

    def command(self, t: float, u: np.ndarray, saturate: bool) -> np.ndarray:
        """Check the command of a control tick against the effort limits; return it clipped
        to them where ``saturate`` (else unchanged). No allocation while it is inside."""
        hits = None
        ul = u.tolist()
        for i, e in self.effort:
            s = ul[i]
            if s > e or s < -e:
                hits = hits or []
                hits.append(("effort", i, s - math.copysign(e, s), e))
        if hits is None:
            self.command_excess = None
            if self._open_cmd:
                self._open_cmd = set()
            return u
        clipped = np.clip(u, -self.effort_bound, self.effort_bound)
        self.command_excess = u - clipped
        self._open_cmd = self._record(t, hits, self._open_cmd, saturate)
        return clipped if saturate else u

    def clip(self, u: np.ndarray) -> np.ndarray:
        """``u`` clipped to the effort limits, recording nothing (``u`` itself if inside)."""
        ul = u.tolist()
        for i, e in self.effort:
            if ul[i] > e or ul[i] < -e:
                return np.clip(u, -self.effort_bound, self.effort_bound)
        return u

    def _record(self, t, hits, was_open, saturated=None) -> set:
        now = set()
        for kind, i, e, limit in hits:
            key = (kind, i)
            now.add(key)
            r = self._records.get(key)
            if r is None:
                r = self._records[key] = {
                    "kind": kind, "joint": i, "name": self.names[i], "first_t": float(t),
                    "last_t": float(t), "ticks": 0, "episodes": 0, "worst": 0.0,
                    "unit": self.units[kind][i], "limit": limit}
                if saturated is not None:
                    r["saturated"] = bool(saturated)
            r["last_t"] = float(t)
            r["ticks"] += 1
            if key not in was_open:
                r["episodes"] += 1
            if abs(e) > r["worst"]:
                r["worst"], r["limit"] = abs(e), limit
        return now

    # ------------------------------------------------------------- summary
    def report(self) -> list[dict]:
        """Every violation of the run: a list of dicts (kind, joint, name, first_t, last_t
        [s], ticks, episodes, worst excess, its unit, the limit it exceeded; ``saturated``
        for effort: whether the plant clipped the command), by kind then joint."""
        keys = sorted(self._records, key=lambda k: (_KINDS.index(k[0]), k[1]))
        return [dict(self._records[k]) for k in keys]
