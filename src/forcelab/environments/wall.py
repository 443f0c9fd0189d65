"""A compliant, unilateral plane (wall or surface) in the task frame."""

from __future__ import annotations

import numpy as np

from forcelab.environments.base import CompliantEnvironment
from forcelab.validation import as_vector, finite, positive


class SpringWall(CompliantEnvironment):
    """Kelvin–Voigt wall: ``f = max(0, K_e δ + D δ̇) n`` while ``δ = nᵀx − offset > 0``.

    Parameters
    ----------
    normal : (k,) array_like
        Unit direction in the task frame pointing *into* the wall: the direction in which
        the robot pushes. Normalised here.
    offset : float
        Wall position along ``normal`` [m]: contact begins at ``nᵀx = offset``.
    stiffness : float
        ``K_e`` [N/m], > 0.
    damping : float
        ``D`` [N s/m], ≥ 0. The force is clipped at zero so the wall never pulls (unilateral).

    Notes
    -----
    ``f_contact`` is the force the robot exerts on the wall, a task-frame vector along
    ``normal``; the wall pushes back with ``−f``. Paper A's compliant wall and Paper C's
    environment ``F_c = K_e (x_c − x_ec)``, Eq. (3.2), are this model with ``D = 0``.
    """

    def __init__(self, normal, offset: float, stiffness: float, damping: float = 0.0):
        n = as_vector(normal, None, "wall normal")
        norm = np.linalg.norm(n)
        if norm == 0:
            raise ValueError("wall normal must be non-zero")
        self.normal = n / norm
        self.offset = finite(offset, "wall offset [m]")
        self.stiffness = positive(stiffness, "wall stiffness K_e [N/m]")
        self.damping = positive(damping, "wall damping [N s/m]", allow_zero=True)
        self._zero = np.zeros_like(self.normal)

    def check(self, robot) -> None:
        if self.normal.shape[0] != robot.task_dim:
            raise ValueError(f"wall normal has {self.normal.shape[0]} components but the robot's "
                             f"task space has {robot.task_dim}")

    def retract(self, distance: float) -> None:
        """Move the wall ``distance`` [m] away from the robot along ``normal`` (0: back to
        where it was built, exactly), the ``contact_loss`` fault."""
        home = self.__dict__.setdefault("_home_offset", self.offset)
        self.offset = home + float(distance) if distance else home

    def penetration(self, x) -> float:
        """``δ = nᵀx − offset`` [m]; positive inside the wall."""
        return float(self.normal @ x) - self.offset

    def force(self, t, x, xd):
        depth = self.normal @ x - self.offset
        if depth <= 0.0:
            return self._zero
        mag = self.stiffness * depth + self.damping * (self.normal @ xd)
        return self.normal * mag if mag > 0.0 else self._zero
