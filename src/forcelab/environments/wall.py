"""A compliant, unilateral plane (wall or surface) in the task frame."""

from __future__ import annotations

import copy

import numpy as np

from forcelab.environments.base import CompliantEnvironment
from forcelab.validation import as_array, as_vector, finite, positive

#: Default slip velocity ``v_s`` [m/s] of the regularised Coulomb friction: below it the
#: friction is viscous (``μ N v_t / v_s``), above it Coulomb's ``μ N`` (1 mm/s: small against
#: the centimetres per second the tasks slide at; its slope ``μ N / v_s`` must be resolved by
#: the plant's step, :mod:`forcelab.plants.step_check`).
SLIP_VELOCITY = 1e-3


class SpringWall(CompliantEnvironment):
    """Kelvin–Voigt wall: ``f = max(0, K_e δ + D δ̇) n`` while ``δ = nᵀx − offset > 0``,
    with an optional regularised Coulomb friction along the surface.

    Parameters
    ----------
    normal : (k,) array_like
        Unit direction in the task frame pointing *into* the wall: the direction in which
        the robot pushes. Normalised here. To give the surface's outward normal (toward the
        robot) and a point on it instead, use :meth:`from_point_normal`.
    offset : float
        Wall position along ``normal`` [m]: contact begins at ``nᵀx = offset``.
    stiffness : float
        ``K_e`` [N/m], > 0.
    damping : float
        ``D`` [N s/m], ≥ 0. The force is clipped at zero so the wall never pulls (unilateral).
    stiffness_steps : sequence of (time, stiffness), optional
        A stiffness schedule: from ``time`` [s] on (plant time), ``K_e`` is ``stiffness``
        [N/m] (the last step at or before ``t`` holds; before the first, ``stiffness``).
        Empty (the default): ``K_e`` is constant and :meth:`force` is exactly the constant
        wall's. :attr:`stiffness` stays the initial value (what a plant calibrates from at
        build time; :meth:`stiffness_at` gives the value at ``t``).

    Notes
    -----
    ``f_contact`` is the force the robot exerts on the wall, a task-frame vector along
    ``normal``; the wall pushes back with ``−f``. Paper A's compliant wall and Paper C's
    environment ``F_c = K_e (x_c − x_ec)``, Eq. (3.2), are this model with ``D = 0``.
    """

    def __init__(self, normal, offset: float, stiffness: float, damping: float = 0.0,
                 stiffness_steps=(), friction: float = 0.0,
                 slip_velocity: float = SLIP_VELOCITY):
        n = as_vector(normal, None, "wall normal")
        norm = np.linalg.norm(n)
        if norm == 0:
            raise ValueError("wall normal must be non-zero")
        self.normal = n / norm
        self.offset = finite(offset, "wall offset [m]")
        self.stiffness = positive(stiffness, "wall stiffness K_e [N/m]")
        self.damping = positive(damping, "wall damping [N s/m]", allow_zero=True)
        self._zero = np.zeros_like(self.normal)
        steps = []
        for i, step in enumerate(stiffness_steps or ()):
            if len(step) != 2:
                raise ValueError(f"stiffness step {i} must be (time, stiffness), got {step!r}")
            steps.append((finite(step[0], f"stiffness step {i} time [s]"),
                          positive(step[1], f"stiffness step {i} K_e [N/m]")))
        if any(b[0] < a[0] for a, b in zip(steps, steps[1:])):
            raise ValueError(f"stiffness steps must be in time order, got {steps}")
        self.stiffness_steps = tuple(steps)
        self.friction = positive(friction, "wall friction coefficient μ", allow_zero=True)
        self.slip_velocity = positive(slip_velocity, "wall friction slip velocity v_s [m/s]")

    def stiffness_at(self, t: float) -> float:
        """``K_e`` [N/m] at plant time ``t`` [s] under :attr:`stiffness_steps`."""
        k = self.stiffness
        for t_i, k_i in self.stiffness_steps:
            if t >= t_i:
                k = k_i
        return k

    @classmethod
    def from_point_normal(cls, point, outward_normal, stiffness: float, damping: float = 0.0,
                          friction: float = 0.0,
                          slip_velocity: float = SLIP_VELOCITY) -> SpringWall:
        """The wall through ``point`` whose surface faces the robot along ``outward_normal``.

        The natural description of a table or a wall: a point on its surface and the normal
        pointing *out of* it, toward the robot (a table at height ``h``: ``point = (0, 0, h)``,
        ``outward_normal = (0, 0, 1)``; contact below ``h``, ``f_contact`` along ``−z``).
        The wall's own :attr:`normal` is the opposite, ``−outward_normal / ‖outward_normal‖``,
        and ``offset = normalᵀ point``.

        Raises ``ValueError`` for a non-finite or zero normal, a non-finite point, or a point
        whose length is not the normal's.
        """
        m = as_vector(outward_normal, None, "wall outward normal")
        p = as_array(point, "wall point")
        if p.shape != m.shape:
            raise ValueError(f"wall point has shape {p.shape} but its outward normal has "
                             f"shape {m.shape}: give both in the same task frame")
        scale = np.max(np.abs(m)) if m.size else 0.0
        if scale == 0.0:
            raise ValueError(f"wall outward normal must be non-zero, got {m.tolist()}")
        n = 0.0 - m / scale             # not -(m / scale): no negative zeros
        n /= np.linalg.norm(n)
        with np.errstate(over="ignore", invalid="ignore"):
            offset = float(n @ p)
        return cls(n, finite(offset, "wall offset nᵀ point [m]"), stiffness, damping,
                   friction=friction, slip_velocity=slip_velocity)

    @property
    def outward_normal(self) -> np.ndarray:
        """Unit normal pointing out of the wall, toward the robot (``−normal``)."""
        return 0.0 - self.normal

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
        k = self.stiffness_at(t) if self.stiffness_steps else self.stiffness
        mag = k * depth + self.damping * (self.normal @ xd)
        if not mag > 0.0:              # (a NaN too, as before friction existed)
            return self._zero
        if not self.friction:
            return self.normal * mag
        return self.normal * mag + self.friction_force(mag, xd)

    def friction_force(self, normal_force: float, xd):
        """The tangential force [N] the robot exerts on the surface at normal force ``N``
        [N] and end-effector velocity ``xd`` [m/s] (task frame): :func:`coulomb` with this
        wall's ``μ`` and ``v_s``."""
        return coulomb(self.friction, normal_force, self.normal, xd, self.slip_velocity)

    def with_friction(self, friction: float, slip_velocity: float | None = None) -> SpringWall:
        """A copy of this wall with Coulomb coefficient ``friction`` (and ``slip_velocity``
        [m/s], default this wall's): what ``plant.contact_friction`` builds."""
        new = copy.copy(self)
        new.friction = positive(friction, "wall friction coefficient μ", allow_zero=True)
        if slip_velocity is not None:
            new.slip_velocity = positive(slip_velocity, "wall friction slip velocity v_s [m/s]")
        return new


def coulomb(mu: float, normal_force: float, normal, xd, slip_velocity: float) -> np.ndarray:
    """Regularised Coulomb friction ``f_t = μ N v_t / max(‖v_t‖, v_s)`` [N], ``v_t = (I − n
    nᵀ) ẋ`` the sliding velocity along the surface of unit normal ``n``: ``μ N`` along the
    sliding direction above the slip velocity ``v_s`` [m/s], a viscous ``μ N v_t / v_s``
    below (the force the robot exerts on the surface; the surface holds it back by ``−f_t``)."""
    xd = np.asarray(xd, float)
    v_t = xd - normal * float(normal @ xd)
    speed = float(np.sqrt(v_t @ v_t))
    return (mu * normal_force / max(speed, slip_velocity)) * v_t
