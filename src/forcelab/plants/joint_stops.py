"""The model plant's joint stops: a stiff, critically damped spring at each position limit.

:class:`~forcelab.plants.ModelPlant` integrates the arm with RK4; a joint beyond a declared
position limit feels ``τ_stop = −(k (q − q_lim) + d q̇)`` (only while it pushes the joint
back), with ``k = m ω²``, ``d = 2 ζ m ω``, ``ω = STOP_OMEGA_H / h`` and ``m`` the joint's
effective inertia ``1/(M⁻¹)_ii`` at the start of the run (``docs/limits.md``).
:class:`JointStops` is that part (``ModelPlant(stops=...)``, interface :data:`forcelab.plants.parts.STOPS`):
the gains per step, the torque, and the once-per-step scan that decides whether a step needs
the stops at every RK4 stage (Python on floats: cheaper than numpy calls at these sizes).
Its ``omega_h`` and ``damping`` are stated when it is made; the arm it guards is the
plant's, taken when the plant binds it.
"""

from __future__ import annotations

import numpy as np

from forcelab.validation import positive

#: ``ω h`` of the model plant's joint stops: their undamped frequency ``ω`` times the plant
#: step ``h``. RK4 is stable to ``|λ h| ≈ 2.8``; 0.5 keeps a stop stable with margin (several
#: stops at once, an inertia a few times below its start value) and still stiff: a joint
#: driven into its stop at its effort limit settles ``τ h² / (0.25 m)`` beyond it.
STOP_OMEGA_H = 0.5
#: Damping ratio of the joint stops (critical: no bounce off the stop).
STOP_DAMPING = 1.0
#: A joint closer to its limit than ``2 |v| dt`` plus this [rad or m] at the start of a
#: step is integrated with its stop evaluated at every RK4 stage (else the cheap path).
STOP_BAND = 1e-2


class JointStops:
    """Joint stops of undamped frequency ``omega_h / h`` and damping ratio ``damping`` (the
    defaults :data:`STOP_OMEGA_H`, :data:`STOP_DAMPING`) at a plant's position limits, and
    the scan of every declared limit; :meth:`bind` gives them the plant's arm."""

    def __init__(self, omega_h: float = STOP_OMEGA_H, damping: float = STOP_DAMPING):
        self.omega_h = float(positive(omega_h, "joint stops omega_h"))
        self.damping = float(positive(damping, "joint stops damping ratio", allow_zero=True))

    def bind(self, plant) -> None:
        """Guard ``plant``'s arm: stops at the position limits of its ``monitor`` (a
        :class:`~forcelab.plants.limits.LimitMonitor`) where ``plant.enforce_limits`` (else
        none: ``stops`` empty), the scan of every declared limit either way."""
        robot, monitor = plant.robot, plant.monitor
        stops = monitor.position if plant.enforce_limits else []
        self.robot = robot
        self.nq = robot.nq
        self.stops = stops
        self._gains: list = []        # (joint, lower, upper, k, d) for the step _h
        self._h = None
        self._m = None                # effective inertias at the start
        # (q index, v index, lower, upper, velocity bound), ±inf where a joint has no limit
        bounds = {i: [-np.inf, np.inf, np.inf] for i in range(self.nq)}
        for i, lo, hi in monitor.position:
            bounds[i][:2] = lo, hi
        for i, vmax in monitor.velocity:
            bounds[i][2] = vmax
        watched = {i for i, *_ in monitor.position} | {i for i, _ in monitor.velocity}
        self._scanned = [(i, self.nq + i, *bounds[i]) for i in sorted(watched)]
        #: Whether any limit is declared (else a step is never scanned).
        self.watch = bool(self._scanned)

    def gains(self, h: float, q) -> np.ndarray:
        """``(nq, 2)`` stiffness [N m/rad] and damping [N m s/rad] of the stops for the RK4
        step ``h`` [s] (0 where a joint has no stop); ``q``: the state whose inertias size
        them, if not sized yet."""
        h = positive(h, "plant step h [s]")
        self.size(h, q)
        out = np.zeros((self.nq, 2))
        for i, _, _, k, d in self._gains:
            out[i] = k, d
        return out

    def size(self, h: float | None, q) -> None:
        """Stop gains for the step ``h`` (``None``: only take the inertias ``m_i`` at ``q``
        now, clipped into the limits)."""
        if self._m is None:
            q = np.clip(q, self.robot.limits.lower, self.robot.limits.upper)
            self._m = 1.0 / np.diag(np.linalg.inv(self.robot.mass_matrix(q)))
        if h is None or h == self._h:
            return
        w = self.omega_h / h
        m = self._m
        self._gains = [(i, lo, hi, float(m[i] * w * w), float(2 * self.damping * m[i] * w))
                       for i, lo, hi in self.stops]
        self._h = h

    def scan(self, y: np.ndarray, dt: float) -> int:
        """0 (*quiet*): every joint farther than ``2|v| dt + STOP_BAND`` from its position
        limits and inside its velocity limit; 2: a joint beyond a position limit; 1:
        otherwise."""
        yl = y.tolist()
        status, w = 0, 2.0 * dt
        for i, j, lo, hi, vmax in self._scanned:
            x, s = yl[i], yl[j]
            if x > hi or x < lo:
                return 2
            if status == 0:
                if s > vmax or s < -vmax:
                    status = 1
                    continue
                m = (s if s > 0.0 else -s) * w + STOP_BAND
                if x - lo < m or hi - x < m:
                    status = 1
        return status

    def torque(self, q: np.ndarray, v: np.ndarray):
        """``τ_stop`` (nq,) at ``(q, v)``, or ``None`` when no joint is beyond its limit."""
        tau = None
        ql = q.tolist()
        for i, lo, hi, k, d in self._gains:
            x = ql[i]
            if x > hi:
                f = k * (x - hi) + d * float(v[i])
                if f > 0.0:
                    tau = np.zeros(self.nq) if tau is None else tau
                    tau[i] = -f
            elif x < lo:
                f = k * (lo - x) - d * float(v[i])
                if f > 0.0:
                    tau = np.zeros(self.nq) if tau is None else tau
                    tau[i] = f
        return tau

    def restart(self, q) -> None:
        """A new start at ``q``: the stops are sized afresh (their inertias taken at ``q``
        where any stop is enforced, the gains at the next step)."""
        self._m, self._h = None, None
        if self.stops:
            self.size(None, q)
