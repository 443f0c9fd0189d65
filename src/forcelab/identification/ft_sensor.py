"""A wrist force/torque sensor's bias and the tool it carries, from static poses
(issue 26, part 1).

At rest, a six-axis sensor reads the tool's weight and its own offsets, in the sensor
frame ``S``, with ``g`` the gravity vector in ``S`` (``R_SWᵀ g_W``, from the arm's
kinematics)::

    F = m g + b_F
    T = c × (m g) + b_T = −[g]× (m c) + b_T                                    (3)

linear in ``θ = (m, m c, b_F, b_T)`` (ten unknowns: Atkeson, An & Hollerbach's "load
identification" at rest, IJRR 5(3), 1986, without the inertial terms). Stacking poses
whose gravity directions span space makes it well posed: :func:`choose_poses` picks them
from candidates greedily for the stacked matrix's condition number, which :func:`fit_tool`
reports with the parameters' standard errors (two-stage weighted least squares: the force
and torque channels' noise levels, which differ by orders, each from its own residuals). :func:`compensate` removes the tool's weight
and the bias from a reading: what a controller should see of a contact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin


def tool_regressor(g) -> np.ndarray:
    """Eq. (3)'s (6, 10) matrix at the gravity vector ``g`` (sensor frame) [m/s²]."""
    g = np.asarray(g, float)
    A = np.zeros((6, 10))
    A[:3, 0] = g
    A[3:, 1:4] = -pin.skew(g)
    A[:3, 4:7] = np.eye(3)
    A[3:, 7:10] = np.eye(3)
    return A


@dataclass(frozen=True)
class ToolFit:
    """Eq. (3) fitted: ``mass`` [kg], ``com`` [m] (sensor frame), ``force_bias`` [N],
    ``torque_bias`` [N m], their standard errors (``stderr``, in ``θ``'s order), the stacked
    matrix's ``condition`` number and the residual's RMS."""

    mass: float
    com: np.ndarray
    force_bias: np.ndarray
    torque_bias: np.ndarray
    stderr: np.ndarray
    condition: float
    residual_rms: float


def fit_tool(gravity, wrenches) -> ToolFit:
    """Least squares of Eq. (3) over the poses: ``gravity`` (P, 3) in the sensor frame and
    the wrenches ``[F, T]`` (P, 6) read there. ``ValueError`` for fewer than three poses,
    shapes that do not match, or gravity directions that leave the problem singular (the
    condition number is then infinite: name more varied poses)."""
    G = np.atleast_2d(np.asarray(gravity, float))
    W = np.atleast_2d(np.asarray(wrenches, float))
    if G.shape[1:] != (3,) or W.shape != (G.shape[0], 6) or G.shape[0] < 3:
        raise ValueError(f"fit_tool needs gravity (P, 3) and wrenches (P, 6), P >= 3 poses; "
                         f"got {G.shape} and {W.shape}")
    A = np.vstack([tool_regressor(g) for g in G])
    cond = np.linalg.cond(A)
    if not np.isfinite(cond) or cond > 1e12:
        raise ValueError(f"the poses' gravity directions leave the tool's parameters "
                         f"undetermined (condition number {cond:.3g}): vary the sensor's "
                         "orientation about two axes")
    y = W.reshape(-1)
    theta, *_ = np.linalg.lstsq(A, y, rcond=None)
    # A sensor's force and torque noise differ by orders (N against N m): each channel's
    # variance from its own residuals (the force rows fix m and b_F, 4 unknowns; the torque
    # rows m c and b_T, 6), then the fit weighted by them (two-stage weighted least squares)
    force = np.tile(np.r_[np.ones(3, bool), np.zeros(3, bool)], G.shape[0])
    r = y - A @ theta
    P = G.shape[0]
    var_f = float(r[force] @ r[force]) / max(3 * P - 4, 1)
    var_t = float(r[~force] @ r[~force]) / max(3 * P - 6, 1)
    if var_f > 0.0 and var_t > 0.0:          # exact readings: nothing to weigh
        w = np.where(force, 1.0, np.sqrt(var_f / var_t))     # relative: units of N
        theta, *_ = np.linalg.lstsq(A * w[:, None], y * w, rcond=None)
        r = y - A @ theta
    else:
        w = np.ones_like(y)
    Aw = A * w[:, None]
    cov = var_f * np.linalg.inv(Aw.T @ Aw)
    m = float(theta[0])
    com = theta[1:4] / m if m != 0.0 else np.full(3, np.nan)
    return ToolFit(m, com, theta[4:7], theta[7:10], np.sqrt(np.maximum(np.diag(cov), 0.0)),
                   float(cond), float(np.sqrt(np.mean(r * r))))


def compensate(wrench, g, tool: ToolFit) -> np.ndarray:
    """A reading ``[F, T]`` (sensor frame) less the tool's weight at gravity ``g`` and the
    bias: the wrench of what the tool touches."""
    g = np.asarray(g, float)
    weight = tool.mass * g
    return np.asarray(wrench, float) - np.concatenate(
        [weight + tool.force_bias, np.cross(tool.com, weight) + tool.torque_bias])


def choose_poses(gravity_candidates, count: int) -> np.ndarray:
    """The indices of ``count`` of the candidate gravity vectors (sensor frame, (C, 3)),
    chosen greedily: each next the one that most lowers the stacked matrix's condition
    number (the first pair by its best partner). ``ValueError`` for ``count`` < 3 or more
    than the candidates."""
    G = np.atleast_2d(np.asarray(gravity_candidates, float))
    if not 3 <= int(count) <= G.shape[0]:
        raise ValueError(f"choose_poses: count must be 3..{G.shape[0]} (the candidates), got "
                         f"{count}")
    blocks = [tool_regressor(g) for g in G]

    def cond(idx):
        return np.linalg.cond(np.vstack([blocks[i] for i in idx]))

    chosen = [0]
    while len(chosen) < count:
        rest = [i for i in range(G.shape[0]) if i not in chosen]
        chosen.append(min(rest, key=lambda i: cond(chosen + [i])))
    return np.array(chosen)


class ToolCompensation:
    """A wrist sensor's force reading as the force the tool exerts on what it touches, in the
    world (task) frame: the sensor suite's ``stage`` (:class:`~forcelab.sensors.Sensors`),
    so that any controller reading ``meas.f`` gets the contact alone.

    ``f̂ = m̂ g − R(q) (F − b̂_F)``, Eq. (3)'s force rows inverted for a reading with a contact
    (:class:`~forcelab.sensors.WristSensor`'s model), with ``R(q)`` the sensor's orientation
    from ``robot``'s kinematics at the encoders' ``q`` (the controller's own model, never the
    plant's) and ``m̂``, ``b̂_F`` the tool's mass and the force bias (``from_fit``: a
    :class:`ToolFit`'s; the defaults, zero: the reading only turned into the world frame,
    what a cell that never identified its tool has).
    """

    def __init__(self, robot, mass: float = 0.0, force_bias=(0.0, 0.0, 0.0),
                 gravity=(0.0, 0.0, -9.81)):
        self.robot = robot
        self.weight = float(mass) * np.asarray(gravity, float)
        self.force_bias = np.asarray(force_bias, float).reshape(3)

    @classmethod
    def from_fit(cls, robot, fit: ToolFit, gravity=(0.0, 0.0, -9.81)) -> "ToolCompensation":
        return cls(robot, fit.mass, fit.force_bias, gravity)

    def __call__(self, q, F) -> np.ndarray:
        R = self.robot.pose(q)[1]
        return self.weight - R @ (np.asarray(F, float) - self.force_bias)
