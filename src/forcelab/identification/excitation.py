"""An exciting trajectory for the inertial fit: a finite Fourier series per joint, its
coefficients chosen for the regressor's condition number within the joints' limits
(issue 26, part 3; Swevers, Ganseman, Tükel, De Schutter & Van Brussel, IEEE T-RA 13(5),
1997).

Joint ``i`` follows, with ``ω = 2π / period`` and ``L`` harmonics::

    q_i(t) = c_i + Σ_l  a_il/(ω l) sin(ω l t) − b_il/(ω l) cos(ω l t)            (2)

periodic, so the samples of whole periods can be averaged and the accelerations are known in
closed form. The design chooses ``a, b`` (and ``c``, so that ``q(0)`` is the start) to
minimise the condition number of the stacked, column-scaled base regressor at ``samples``
points of a period (:mod:`forcelab.identification.inertial`), subject to, at those points,
the position limits shrunk by ``margin``, the velocity limits times ``speed`` and the effort
limits times ``effort`` of the told model's torques; and ``q̇(0) = q̈(0) = 0``, so the motion
starts from rest. SciPy's SLSQP from a seeded start: the same design on every machine to
the optimiser's tolerance, not bit for bit. Its result is then put exactly at rest and,
where it ends past a limit, shrunk towards the start until it is inside.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from forcelab.identification.inertial import base_columns, stacked


@dataclass(frozen=True)
class FourierExcitation:
    """Eq. (2): ``centre`` (nq,), ``a``, ``b`` (nq, L), ``omega`` [rad/s]."""

    centre: np.ndarray
    a: np.ndarray
    b: np.ndarray
    omega: float

    @property
    def period(self) -> float:
        return 2.0 * np.pi / self.omega

    def __call__(self, t):
        """``(q, q̇, q̈)`` at the times ``t`` (an array: each (len(t), nq); a float: (nq,))."""
        t = np.asarray(t, float)
        scalar = t.ndim == 0
        t = np.atleast_1d(t)
        L = self.a.shape[1]
        wl = self.omega * np.arange(1, L + 1)                 # (L,)
        s, c = np.sin(np.outer(t, wl)), np.cos(np.outer(t, wl))   # (T, L)
        q = self.centre + s @ (self.a / wl).T - c @ (self.b / wl).T
        qd = c @ self.a.T + s @ self.b.T
        qdd = -s @ (self.a * wl).T + c @ (self.b * wl).T
        return (q[0], qd[0], qdd[0]) if scalar else (q, qd, qdd)


def _unpack(x, n, L, start, omega):
    a, b = x[: n * L].reshape(n, L), x[n * L:].reshape(n, L)
    centre = start + (b / (omega * np.arange(1, L + 1))).sum(axis=1)   # q(0) = start
    return FourierExcitation(centre, a, b, omega)


def _finite(limit, fallback):
    limit = np.asarray(limit, float)
    return np.where(np.isfinite(limit) & (limit > 0), limit, fallback)


def design_excitation(robot, start, harmonics: int = 4, period: float = 8.0,
                      samples: int = 60, margin: float = 0.1, speed: float = 0.5,
                      effort: float = 0.8, seed: int = 0, iterations: int = 60,
                      friction: bool = True) -> FourierExcitation:
    """The excitation of the module's docstring for ``robot`` (the controller's told model:
    its limits and its torques) from the joint angles ``start``. ``ValueError`` if
    ``start`` is not inside the shrunk limits or the optimiser ends outside the limits."""
    n, L = robot.nq, int(harmonics)
    start = np.asarray(start, float)
    lo, hi = joint_box(robot, margin)
    if start.shape != (n,) or np.any(start < lo) or np.any(start > hi):
        raise ValueError(f"the excitation's start {np.round(start, 4).tolist()} rad must lie "
                         f"inside the joint limits shrunk by {margin} rad")
    vmax = speed * _finite(robot.limits.velocity, 2.0)
    umax = effort * _finite(robot.limits.effort, np.inf)
    omega = 2.0 * np.pi / float(period)
    t = np.linspace(0.0, period, samples, endpoint=False)

    def motion(x):
        return _unpack(x, n, L, start, omega)(t)

    base = _structural_base(robot, friction, seed)

    def cost(x):
        q, qd, qdd = motion(x)
        Yb = stacked(robot, q, qd, qdd, friction)[:, base]
        return float(np.log(condition(Yb)))

    def inside(x):
        q, qd, qdd = motion(x)
        tau = np.array([robot.inverse_dynamics(*s) for s in zip(q, qd, qdd)])
        parts = [(q - lo).ravel(), (hi - q).ravel(), (vmax - np.abs(qd)).ravel()]
        if np.all(np.isfinite(umax)):
            parts.append((umax - np.abs(tau)).ravel() / np.max(umax))
        return np.concatenate(parts)

    def at_rest(x):                               # q̇(0) = Σ a = 0, q̈(0) = Σ ω l b = 0
        a, b = x[: n * L].reshape(n, L), x[n * L:].reshape(n, L)
        return np.concatenate([a.sum(axis=1), (b * np.arange(1, L + 1)).sum(axis=1)])

    rng = np.random.default_rng(seed)
    x0 = rng.uniform(-1.0, 1.0, 2 * n * L) * 0.05 * np.tile(np.repeat(vmax, L), 2) / L
    x0[: n * L] -= np.repeat(x0[: n * L].reshape(n, L).mean(axis=1), L)   # Σ a = 0
    res = minimize(cost, x0, method="SLSQP", options={"maxiter": int(iterations)},
                   constraints=[{"type": "ineq", "fun": inside},
                                {"type": "eq", "fun": at_rest}])
    x = _rest(res.x, n, L)       # at rest exactly (SLSQP meets it to its tolerance)
    for _ in range(60):          # an iterate past a limit: shrunk towards the start until in
        if np.min(inside(x)) >= 0.0:
            return _unpack(x, n, L, start, omega)
        x = 0.9 * x              # the rest conditions are linear: a scaled x keeps them
    raise ValueError(f"no excitation for {robot.name!r} inside its limits from "
                     f"{np.round(start, 4).tolist()} ({res.message})")


def condition(Yb: np.ndarray) -> float:
    """The condition number of ``Yb`` with each column scaled to unit norm."""
    sv = np.linalg.svd(Yb / np.linalg.norm(Yb, axis=0), compute_uv=False)
    return float(sv[0] / sv[-1])


def joint_box(robot, margin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """``(lower, upper)``: the position limits shrunk by ``margin`` [rad], ±π for a joint
    without one."""
    lo, hi = robot.limits.lower + margin, robot.limits.upper - margin
    return np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)


def _structural_base(robot, friction, seed) -> np.ndarray:
    """The base columns at 200 random states: the columns that are independent for a
    generic motion (a property of the arm, not of one trajectory)."""
    rng = np.random.default_rng(seed)
    lo, hi = joint_box(robot)
    size = (200, robot.nq)
    Y = stacked(robot, rng.uniform(lo, hi, size), rng.uniform(-1.0, 1.0, size),
                rng.uniform(-1.0, 1.0, size), friction)
    return base_columns(Y)


def _rest(x, n, L):
    """``x`` with ``Σ_l a_il = 0`` and ``Σ_l l b_il = 0`` restored (the start at rest)."""
    a, b = x[: n * L].reshape(n, L).copy(), x[n * L:].reshape(n, L).copy()
    a -= a.mean(axis=1, keepdims=True)
    w = np.arange(1, L + 1)
    b -= np.outer((b * w).sum(axis=1) / (w @ w), w)
    return np.concatenate([a.ravel(), b.ravel()])
