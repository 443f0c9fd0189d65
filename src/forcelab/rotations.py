"""Rotations on SO(3): the logarithm, orientation errors, quaternions.

The orientation error of an impedance law is taken from the rotation itself, never from
Euler angles (which are singular and frame-dependent): the axis-angle vector of
``R_dᵀ R`` (the body-frame error, Siciliano et al., *Robotics*, Springer 2009, §3.7.3),
rotated into the task frame where the torque acts. Nothing here knows a robot.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin


def log3(R: np.ndarray) -> np.ndarray:
    """Axis-angle vector ``θ u`` of the rotation ``R`` (``θ ∈ [0, π]``), Pinocchio's SO(3)
    logarithm (exact near 0 and π)."""
    return np.asarray(pin.log3(np.asarray(R, float)), float)


def exp3(w) -> np.ndarray:
    """The rotation ``exp([w]×)`` of the axis-angle vector ``w`` [rad]."""
    return np.asarray(pin.exp3(np.asarray(w, float)), float)


def orientation_error(R: np.ndarray, R_d: np.ndarray) -> np.ndarray:
    """``e_o = R log(R_dᵀ R)`` (3,) [rad], the error of ``R`` from the desired ``R_d`` as an
    axis-angle vector in the frame both are given in (zero at the reference; its body-frame
    form ``log(R_dᵀ R)`` is rotated by ``R`` so that ``−K e_o`` is a torque in that frame).
    Its norm is the angle between them."""
    return R @ log3(R_d.T @ R)


def angle_between(R1: np.ndarray, R2: np.ndarray) -> float:
    """The angle [rad] of the rotation taking ``R1`` to ``R2``."""
    c = 0.5 * (float(np.trace(R1.T @ R2)) - 1.0)
    return math.acos(max(-1.0, min(1.0, c)))


def to_quaternion(R: np.ndarray) -> np.ndarray:
    """Unit quaternion ``(w, x, y, z)`` of ``R``, ``w ≥ 0``."""
    q = pin.Quaternion(np.asarray(R, float))
    out = np.array([q.w, q.x, q.y, q.z])
    return out if out[0] >= 0 else -out


def from_quaternion(quat) -> np.ndarray:
    """The rotation matrix of the unit quaternion ``(w, x, y, z)`` (normalised first)."""
    w, x, y, z = np.asarray(quat, float) / math.sqrt(float(np.dot(quat, quat)))
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def quaternion_angles(quats: np.ndarray, reference=None) -> np.ndarray:
    """Angle [rad] of each row of ``quats`` (T, 4) from ``reference`` (default: the first
    row): ``2 acos |⟨q_ref, q⟩|``, the orientation drift of a logged run."""
    quats = np.asarray(quats, float)
    ref = quats[0] if reference is None else np.asarray(reference, float)
    dots = np.abs(quats @ ref) / (np.linalg.norm(quats, axis=1) * np.linalg.norm(ref))
    return 2.0 * np.arccos(np.clip(dots, -1.0, 1.0))
