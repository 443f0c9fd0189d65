"""Does forcelab's model of the arm agree with the robot's? Checked at connection.

A controller is only as good as its nominal model, and a wrong one spoils model-based force
estimates (franka_ros #404): before anything moves, :func:`check` compares, at the robot's
current pose,

- forcelab's forward kinematics of the end effector against the robot's ``O_T_EE``
  (position [m] and orientation [rad]);
- its joint-space inertia ``M(q)`` against the robot's ``load_model().mass`` (the largest
  entry of the difference, relative to the largest entry of the robot's). The robot's model
  has no rotor inertia (measured on franky-sim, which serves libfranka the same URDF: the
  two agree to 2.6e-9 kg m² off the diagonal and differ by exactly the ``armature`` on it),
  so the comparison is of ``M − diag(armature)``;
- its gravity torques ``G(q)`` against ``load_model().gravity`` [N m], where the robot
  reports a gravity vector (franky-sim reports none: skipped, and said so).

A difference beyond the :class:`Tolerances` raises :class:`ModelMismatch` with the numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forcelab.rotations import log3


class ModelMismatch(ValueError):
    """forcelab's model of the arm and the robot's disagree beyond the tolerances."""


@dataclass(frozen=True)
class Tolerances:
    position: float = 2e-3      # m
    orientation: float = 0.01   # rad
    mass: float = 0.05          # relative to the largest entry of the robot's M
    gravity: float = 1.0        # N m


@dataclass(frozen=True)
class Agreement:
    """The measured differences (``gravity`` is ``None`` where not compared)."""

    position: float
    orientation: float
    mass: float
    gravity: float | None

    def lines(self) -> list[str]:
        g = ("not compared (the robot reports no gravity vector)" if self.gravity is None
             else f"{self.gravity:.3g} N m")
        return [f"forward kinematics vs O_T_EE: {1e3 * self.position:.3g} mm, "
                f"{np.degrees(self.orientation):.3g} deg",
                f"mass matrix vs the robot's (rotor inertia excluded): {100 * self.mass:.3g} %",
                f"gravity torques vs the robot's: {g}"]


def measure(robot, sample, vendor) -> Agreement:
    """The differences between ``robot`` (forcelab's nominal model) and the robot's own
    kinematics (``sample.O_T_EE``) and model (``vendor``) at ``sample.q``."""
    q = sample.q
    x, R, _ = robot.pose(q)
    T = sample.O_T_EE
    dp = float(np.linalg.norm(x - T[:3, 3]))
    dr = float(np.linalg.norm(log3(T[:3, :3].T @ R)))
    M = robot.mass_matrix(q) - np.diag(np.asarray(robot.model.armature, float))
    Mv = vendor.mass(sample)
    dm = float(np.abs(M - Mv).max() / np.abs(Mv).max())
    Gv = vendor.gravity(sample)
    dg = None if Gv is None else float(np.abs(robot.gravity(q) - Gv).max())
    return Agreement(dp, dr, dm, dg)


def check(robot, sample, vendor, tol: Tolerances = Tolerances()) -> Agreement:
    """:func:`measure`, then :class:`ModelMismatch` naming each difference past ``tol``."""
    a = measure(robot, sample, vendor)
    bad = []
    if a.position > tol.position:
        bad.append(f"end-effector position off by {1e3 * a.position:.3g} mm > "
                   f"{1e3 * tol.position:.3g} mm")
    if a.orientation > tol.orientation:
        bad.append(f"orientation off by {np.degrees(a.orientation):.3g} deg > "
                   f"{np.degrees(tol.orientation):.3g} deg")
    if a.mass > tol.mass:
        bad.append(f"mass matrix off by {100 * a.mass:.3g} % > {100 * tol.mass:.3g} %")
    if a.gravity is not None and a.gravity > tol.gravity:
        bad.append(f"gravity torques off by {a.gravity:.3g} N m > {tol.gravity:.3g} N m")
    if bad:
        raise ModelMismatch(f"{robot.name!r} does not agree with the robot at q = "
                            f"{np.round(sample.q, 4).tolist()}: " + "; ".join(bad))
    return a
