"""Modules of a reconfigurable manipulator, and their assembly into a :class:`RobotModel`.

A reconfigurable arm is a chain ``joint, link, joint, link, ...``. A :class:`JointModule`
gives the axis (in the frame of the previous link's distal end) and the limits; a
:class:`LinkModule` gives the vector to the next joint (or to the end effector), the mass,
the centre of mass and the rotational inertia about the centre of mass, all expressed in the
frame of the joint that carries it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from forcelab.robots.model import RobotModel
from forcelab.validation import as_matrix, as_vector, finite, positive

_AXES = {"x": np.array([1.0, 0, 0]), "y": np.array([0, 1.0, 0]), "z": np.array([0, 0, 1.0])}


@dataclass(frozen=True)
class JointModule:
    """A revolute (or prismatic) joint module.

    Attributes
    ----------
    axis : str or (3,) array
        Joint axis in the parent frame: ``"x"``, ``"y"``, ``"z"`` or a unit vector.
    lower, upper : float
        Position limits [rad] (or [m] when ``prismatic``); ``−inf`` / ``+inf``: not declared.
    velocity_limit : float
        [rad/s]; ``inf`` (the default): not declared (the papers give none).
    effort_limit : float
        [N m]; ``inf`` (the default): not declared. A plant saturates a declared effort.
    prismatic : bool
        A prismatic joint instead of a revolute one.
    """

    axis: str | tuple = "z"
    lower: float = -np.pi
    upper: float = np.pi
    velocity_limit: float = np.inf
    effort_limit: float = np.inf
    prismatic: bool = False
    name: str = ""

    def __post_init__(self):
        label = f"joint module {self.name}".rstrip()
        self.axis_vector()
        lower, upper = (self._limit(self.lower, f"{label} lower limit", -np.inf),
                        self._limit(self.upper, f"{label} upper limit", np.inf))
        if not lower < upper:
            raise ValueError(f"{label}: lower limit {lower} must be below upper {upper}")
        for key in ("velocity_limit", "effort_limit"):     # > 0, inf: undeclared
            value = getattr(self, key)
            if value != np.inf:
                positive(value, f"{label} {key} [{'rad/s' if 'vel' in key else 'N m'}] "
                         "(inf: not declared)")

    @staticmethod
    def _limit(value, name: str, open_end: float) -> float:
        """A finite limit, or ``open_end`` (−inf for a lower, +inf for an upper one): not
        declared."""
        return open_end if value == open_end else finite(value, name)

    def axis_vector(self) -> np.ndarray:
        if isinstance(self.axis, str):
            if self.axis not in _AXES:
                raise ValueError(f"joint axis must be one of x, y, z or a vector, got {self.axis!r}")
            return _AXES[self.axis]
        if self.axis is None or np.ndim(self.axis) == 0:
            raise ValueError(f"joint axis must be one of x, y, z or a vector, got {self.axis!r}")
        a = as_vector(self.axis, 3, "joint axis")
        n = np.linalg.norm(a)
        if n == 0:
            raise ValueError("joint axis must be non-zero")
        return a / n


@dataclass(frozen=True)
class LinkModule:
    """A rigid link module carried by the preceding joint.

    Attributes
    ----------
    length : float or (3,) array
        Vector from this joint to the next joint [m]; a float means ``(length, 0, 0)``.
    mass : float
        [kg].
    com : (3,) array or None
        Centre of mass in the joint frame [m]; default: the middle of the link.
    inertia : float, (3,) or (3, 3) array or None
        Rotational inertia about the centre of mass [kg m^2]; default: a thin rod
        ``m L² / 12`` about the two axes normal to the link.
    """

    length: float | tuple = 1.0
    mass: float = 1.0
    com: tuple | None = None
    inertia: float | tuple | None = None
    name: str = ""

    def __post_init__(self):
        self.spatial_inertia()          # checks length, mass, com and inertia

    def vector(self) -> np.ndarray:
        if np.isscalar(self.length) and not isinstance(self.length, str):
            return np.array([finite(self.length, "link length"), 0.0, 0.0])
        return as_vector(self.length, 3, "link length vector")

    def spatial_inertia(self) -> pin.Inertia:
        m = positive(self.mass, "link mass", allow_zero=True)
        r = self.vector()
        com = 0.5 * r if self.com is None else as_vector(self.com, 3, "link com")
        if self.inertia is None:
            L = np.linalg.norm(r)
            u = r / L if L > 0 else np.array([1.0, 0, 0])
            inertia = m * L**2 / 12.0 * (np.eye(3) - np.outer(u, u))
        else:
            inertia = as_matrix(self.inertia, (3, 3), "link inertia")
        if np.linalg.eigvalsh(0.5 * (inertia + inertia.T)).min() < -1e-12:
            raise ValueError("link inertia must be positive semidefinite")
        return pin.Inertia(m, com, inertia)


def assemble(modules, gravity=(0.0, -9.81, 0.0), base_translation=(0, 0, 0), base_rotation=None,
             task_rows=None, task_origin=(0, 0, 0), name: str = "assembled",
             point_masses=None) -> RobotModel:
    """Assemble joint and link modules into a :class:`RobotModel`.

    Parameters
    ----------
    modules : sequence
        Alternating ``JointModule, LinkModule, ...``, starting with a joint. The end
        effector (frame ``"ee"``) is at the distal end of the last link.
    gravity : (3,) array_like
        Gravity in the world frame [m/s^2].
    base_translation, base_rotation
        Pose of the first joint in the world.
    task_rows, task_origin
        Task frame; see :class:`RobotModel`.
    point_masses : sequence of float, optional
        Extra point masses [kg] at the distal end of each link (e.g. Paper C's arm).
    """
    modules = list(modules)
    if not modules or len(modules) % 2:
        raise ValueError("modules must alternate JointModule, LinkModule, ... (even length >= 2)")
    for i, mod in enumerate(modules):
        want = JointModule if i % 2 == 0 else LinkModule
        if not isinstance(mod, want):
            raise ValueError(f"module {i} must be a {want.__name__}, got {type(mod).__name__}")
    n = len(modules) // 2
    point_masses = [0.0] * n if point_masses is None else list(point_masses)
    if len(point_masses) != n:
        raise ValueError(f"point_masses must have {n} entries, got {len(point_masses)}")

    model = pin.Model()
    model.name = name
    R0 = np.eye(3) if base_rotation is None else as_matrix(base_rotation, (3, 3), "base_rotation")
    placement = pin.SE3(R0, as_vector(base_translation, 3, "base_translation"))
    parent = 0
    for k in range(n):
        joint, link = modules[2 * k], modules[2 * k + 1]
        axis = joint.axis_vector()
        jmodel = pin.JointModelPrismaticUnaligned(axis) if joint.prismatic \
            else pin.JointModelRevoluteUnaligned(axis)
        jname = joint.name or f"joint{k + 1}"
        if joint.lower >= joint.upper:
            raise ValueError(f"{jname}: lower limit {joint.lower} must be below upper {joint.upper}")
        parent = model.addJoint(parent, jmodel, placement, jname,
                                np.array([joint.effort_limit]), np.array([joint.velocity_limit]),
                                np.array([joint.lower]), np.array([joint.upper]))
        inertia = link.spatial_inertia()
        m_pt = positive(point_masses[k], "point mass", allow_zero=True)
        if m_pt:
            inertia = inertia + pin.Inertia(m_pt, link.vector(), np.zeros((3, 3)))
        model.appendBodyToJoint(parent, inertia, pin.SE3.Identity())
        placement = pin.SE3(np.eye(3), link.vector())
    model.addFrame(pin.Frame("ee", parent, 0, placement, pin.FrameType.OP_FRAME))
    model.gravity = pin.Motion(as_vector(gravity, 3, "gravity"), np.zeros(3))
    return RobotModel(model, "ee", task_rows, task_origin, name=name)
