"""What the stability check is given: a controller's linear core at one configuration, and
the contact it is told about.

A task-space law of the form ``τ = Jᵀ F + G(q)`` (plus a dynamically consistent null-space
term) makes the controlled rows behave, to first order about an equilibrium and with the
gravity and the ``J̇ q̇`` terms cancelled or neglected, as ``Λ(q) ẍ = F`` with ``Λ`` the
task-space inertia of the rows (Khatib, IEEE J. Robot. Autom. 3(1), 1987, Eq. (26)). Its
linear core is then ``Λ``, the position loop's stiffness ``K`` and damping ``D`` (``F =
−K e − D ė`` about the equilibrium) and, where it has one, a PI loop on the measured force
(``F += −K_F f_m + K_I ∫(−f_m)``, deviations). :class:`LinearCore` holds exactly that, built
by the controller from its *nominal* model (``Controller.linear_core``); :class:`Contact` is
the environment a run is told about (a Kelvin–Voigt spring–damper along a normal), never
the plant's object. Nothing here knows a paper or a controller class.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forcelab.validation import positive

#: Names of the controlled rows of a planar (2), spatial-position (3) and full-pose (6) task.
AXIS_NAMES = {2: ("x", "y"), 3: ("x", "y", "z"), 6: ("x", "y", "z", "rx", "ry", "rz")}


@dataclass(frozen=True)
class LinearCore:
    """A task-space law linearised at one configuration (see the module).

    Attributes
    ----------
    name : str
        The controller's name (for messages).
    inertia : (r, r) ndarray
        ``Λ(q)`` of the ``r`` controlled rows [kg, kg m, kg m²], from the nominal model.
    stiffness, damping : (r, r) ndarray
        The position loop's ``K`` [N/m, N m/rad] and ``D`` [N s/m, N m s/rad] on those rows
        (an operational-space law: ``Λ Ω²`` and ``2 Λ Z Ω``).
    force_kp, force_ki : (k, k) ndarray or None
        The PI force loop on the ``k`` translational rows (the first ``k`` of the ``r``),
        ``K_F`` [-] and ``K_I`` [1/s]; ``None`` without a force loop (no force sensor).
    force_lag : float
        Time constant [s] of a first-order filter on the measured force the law applies
        (0: none).
    modal : bool
        The law's gains follow ``Λ(q)`` (an operational-space law): the suggestion of a
        better setting is then given as natural frequency and damping ratio only.
    """

    name: str
    inertia: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    force_kp: np.ndarray | None = None
    force_ki: np.ndarray | None = None
    force_lag: float = 0.0
    modal: bool = False

    def __post_init__(self):
        r = np.asarray(self.inertia).shape[0]
        for key in ("inertia", "stiffness", "damping"):
            a = np.asarray(getattr(self, key), float)
            if a.shape != (r, r) or not np.all(np.isfinite(a)):
                raise ValueError(f"LinearCore.{key}: expected a finite ({r}, {r}) matrix, "
                                 f"got shape {a.shape}")
            object.__setattr__(self, key, a)
        if r not in AXIS_NAMES:
            raise ValueError(f"LinearCore: {r} controlled rows; expected 2, 3 or 6")
        if (self.force_kp is None) != (self.force_ki is None):
            raise ValueError("LinearCore: force_kp and force_ki are given together or not at "
                             "all")
        if self.force_kp is not None:
            k = self.task_dim
            for key in ("force_kp", "force_ki"):
                a = np.asarray(getattr(self, key), float)
                if a.shape != (k, k) or not np.all(np.isfinite(a)):
                    raise ValueError(f"LinearCore.{key}: expected a finite ({k}, {k}) "
                                     f"matrix, got shape {a.shape}")
                object.__setattr__(self, key, a)
        if not (np.isfinite(self.force_lag) and self.force_lag >= 0.0):
            raise ValueError(f"LinearCore.force_lag = {self.force_lag!r}: expected a finite "
                             "time constant >= 0 [s]")

    @property
    def rows(self) -> int:
        return self.inertia.shape[0]

    @property
    def task_dim(self) -> int:
        """The translational rows (2 on a planar task, else 3)."""
        return 2 if self.rows == 2 else 3

    @property
    def axes(self) -> tuple:
        return AXIS_NAMES[self.rows]

    @property
    def force_loop(self) -> bool:
        return self.force_kp is not None and bool(np.any(self.force_kp) or
                                                  np.any(self.force_ki))


@dataclass(frozen=True)
class Contact:
    """The environment the check is told about: a Kelvin–Voigt contact of ``stiffness``
    [N/m] and ``damping`` [N s/m] along ``normal`` (a task-frame direction of the force the
    robot exerts on it; ``None``: along the reference's desired force at ``t = 0``). Built
    from a scenario's configuration (the stiffness the controller is told), never from the
    plant's environment object."""

    stiffness: float
    damping: float = 0.0
    normal: tuple | None = None

    def __post_init__(self):
        object.__setattr__(self, "stiffness", positive(self.stiffness,
                                                       "contact stiffness [N/m]"))
        d = float(self.damping)
        if not (np.isfinite(d) and d >= 0.0):
            raise ValueError(f"contact damping = {self.damping!r}: expected a finite number "
                             ">= 0 [N s/m]")
        object.__setattr__(self, "damping", d)
        if self.normal is not None:
            object.__setattr__(self, "normal", tuple(unit(self.normal, "contact normal")))

    def along(self, normal) -> Contact:
        """This contact with its normal set (``normal`` a task-frame direction)."""
        return Contact(self.stiffness, self.damping, tuple(unit(normal, "contact normal")))


def unit(v, what: str) -> np.ndarray:
    """``v / ‖v‖`` as a float array; ``ValueError`` naming ``what`` for a zero or non-finite
    vector."""
    v = np.asarray(v, float).ravel()
    n = float(np.linalg.norm(v))
    if not (np.isfinite(n) and n > 0.0):
        raise ValueError(f"{what} = {v.tolist()}: expected a finite, non-zero direction")
    return v / n
