"""The papers' arms, by name.

Values that a paper does not give are *chosen* here; each builder's docstring says which.
Every keyword of a builder can be overridden: ``get("planar-2dof", masses=(2.0, 1.0))``.
"""

from __future__ import annotations

import inspect

import numpy as np

from forcelab.robots.example_robots import panda, ur5
from forcelab.robots.franka import fr3
from forcelab.robots.model import RobotModel
from forcelab.robots.modules import JointModule, LinkModule, assemble
from forcelab.validation import as_vector, choice, finite, positive

G = 9.81


def _sized(value, n: int, key: str, robot: str) -> np.ndarray:
    """One finite entry per link: ``ValueError`` naming ``key`` for another count (never
    silently truncated or broadcast)."""
    if np.ndim(value) == 0 and value is not None and not isinstance(value, str):
        raise ValueError(f"{robot} {key} needs {n} values (one per link), got {value!r}")
    return as_vector(value, n, f"{robot} {key}")


def _planar(lengths, masses, point_masses=None, gravity=(0.0, -G, 0.0), inertia=None,
            com=None, limits=(-np.inf, np.inf), name="planar", effort=np.inf, n=2):
    lengths = _sized(lengths, n, "lengths", name)
    masses = _sized(masses, n, "masses", name)
    if point_masses is not None:
        point_masses = _sized(point_masses, n, "masses", name)
    if inertia is not None:
        inertia = _sized(inertia, n, "inertia", name)
        if np.any(inertia < 0):
            raise ValueError(f"{name} inertia must be >= 0, got {inertia.tolist()}")
    limits = as_vector(limits, 2, f"{name} limits", finite=False)   # ±inf: not declared
    if not limits[0] < limits[1]:
        raise ValueError(f"{name} limits must be (lower, upper) with lower < upper (−inf / "
                         f"+inf: not declared), got {limits.tolist()}")
    gravity = as_vector(gravity, 3, f"{name} gravity")
    modules = []
    for i, (L, m) in enumerate(zip(lengths, masses)):
        modules.append(JointModule("z", limits[0], limits[1], effort_limit=effort))
        modules.append(LinkModule(L, m, None if com is None else (com[i], 0, 0),
                                  None if inertia is None else np.diag([inertia[i]] * 3)))
    return assemble(modules, gravity=gravity, name=name, point_masses=point_masses)


def planar_2dof(lengths=(1.0, 1.0), masses=(1.0, 1.0), gravity=(0.0, -G, 0.0)) -> RobotModel:
    """Paper A, Fig. 2(a): a 2-DOF planar reconfigurable arm in the vertical x–y plane.

    Chosen (not given in `du-zhu-soft-sensor-force-position.txt`): unit link lengths [m],
    1 kg uniform rods (centre of mass mid-link), gravity −y. Task frame: world x, y.
    """
    return _planar(lengths, masses, gravity=gravity, name="planar-2dof")


def reconfigurable_3dof(base_height=0.5, lengths=(0.8, 0.8), masses=(2.0, 1.0, 1.0),
                        gravity=(0.0, 0.0, -G), yaw_limit=np.pi) -> RobotModel:
    """Paper A, Fig. 2(b): a 3-DOF reconfigurable arm (base yaw, shoulder and elbow pitch).

    Chosen (not given): a 0.5 m vertical base column, 0.8 m upper arm and forearm, masses
    2/1/1 kg. The task frame ``T`` has its z axis normal to the horizontal constraint surface
    and pointing *into* it (downwards), so a positive ``f_z`` presses on the surface:
    ``R_TW = diag(1, −1, −1)``. ``yaw_limit`` [rad] bounds the base joint symmetrically
    (a continuous base joint, as Paper A's circle ``x_d = sin t, y_d = cos t`` over 10 s
    needs, takes a larger value).
    """
    name = "reconfigurable-3dof"
    base_height = finite(base_height, f"{name} base_height [m]")
    lengths = _sized(lengths, 2, "lengths", name)
    masses = _sized(masses, 3, "masses", name)
    yaw_limit = positive(yaw_limit, f"{name} yaw_limit [rad]")
    gravity = as_vector(gravity, 3, f"{name} gravity")
    modules = [
        JointModule("z", -yaw_limit, yaw_limit), LinkModule((0, 0, base_height), masses[0]),
        JointModule("y", -np.pi, np.pi), LinkModule(lengths[0], masses[1]),
        JointModule("y", -np.pi, np.pi), LinkModule(lengths[1], masses[2]),
    ]
    return assemble(modules, gravity=gravity, task_rows=np.diag([1.0, -1.0, -1.0]),
                    name="reconfigurable-3dof")


def config_a(lengths=(1.0, 1.0), masses=(1.0, 1.0), gravity=(0.0, -G, 0.0)) -> RobotModel:
    """Paper B, Fig. 4(a), configuration a: a planar 2R arm (relative joint angles).

    `zhou-dong-li-nonfragile-hinf-torque-sensorless.txt` gives ``l1 = l2 = 1`` m; masses
    (1 kg rods) and the vertical plane are chosen. The paper's ``φ`` reads ``q2`` as an
    absolute link angle; the constraint module converts (see ``docs/zhou.md``).
    """
    return _planar(lengths, masses, gravity=gravity, name="config-a")


def config_b(lengths=(1.0, 1.0), masses=(1.0, 1.0), gravity=(0.0, 0.0, -G)) -> RobotModel:
    """Paper B, Fig. 4(b), configuration b: joint 1 yaw (z), joint 2 pitch (y).

    Link 1 is horizontal, so the end effector's distance from the yaw axis is
    ``l1 + l2 cos q2``, which makes ``φ = l1 + l2 cos q2 − 1.5`` a cylinder of radius 1.5 m.
    ``l1 = l2 = 1`` m as in the paper; masses chosen. Task frame: world x, y, z.
    """
    lengths = _sized(lengths, 2, "lengths", "config-b")
    masses = _sized(masses, 2, "masses", "config-b")
    gravity = as_vector(gravity, 3, "config-b gravity")
    modules = [JointModule("z"), LinkModule(lengths[0], masses[0]),
               JointModule("y"), LinkModule(lengths[1], masses[1])]
    return assemble(modules, gravity=gravity, task_rows=np.eye(3), name="config-b")


def vertical_2link_point_mass(masses=(4.0, 2.0), lengths=(1.0, 1.0)) -> RobotModel:
    """Paper C, §V: two massless unit links with point masses ``m1 = 4``, ``m2 = 2`` kg at
    their distal ends, in the vertical plane, gravity −y, base at the origin, angles from +x,
    ``q2`` relative (`robust-hybrid-motion-force.txt`)."""
    masses = _sized(masses, 2, "masses", "vertical-2link-point-mass")
    return _planar(lengths, (0.0, 0.0), point_masses=masses, name="vertical-2link-point-mass")


def exoskeleton_2dof(lengths=(0.30, 0.32), masses=(3.0, 2.0), gravity=(0.0, -G, 0.0),
                     limits=(-2.6, 2.6), inertia=None) -> RobotModel:
    """Paper D: a 2-DOF upper-limb exoskeleton, shoulder ``q1`` and elbow ``q2``, sagittal plane.

    Chosen (`huang-li-yang-admittance-exoskeleton.txt` gives no inertial data): segment
    lengths 0.30/0.32 m and masses 3.0/2.0 kg for exoskeleton plus human arm (anthropometric
    upper arm ≈ 2.7 % and forearm+hand ≈ 2.2 % of a 55–62 kg body, plus the robot's links),
    giving a shoulder inertia of about 0.3–0.5 kg m², which the 25 Hz loop needs (SPEC).
    ``inertia`` (per link, about the centre of mass [kg m²]; default: thin rods) lets a
    scenario add the exoskeleton's own link and drive inertia while keeping the arm a rigid
    planar 2R body (so the 5-parameter regressor of Paper D stays exact). Measured: with the
    paper's gains at 25 Hz the thin-rod default (elbow ``M22 ≈ 0.07`` kg m²) diverges; the
    ``huang`` scenarios use ``inertia=(0.3, 0.2)`` (``docs/huang.md``).
    """
    return _planar(lengths, masses, gravity=gravity, limits=limits, inertia=inertia,
                   name="exoskeleton-2dof")


_BUILDERS = {
    "planar-2dof": planar_2dof,
    "reconfigurable-3dof": reconfigurable_3dof,
    "config-a": config_a,
    "config-b": config_b,
    "vertical-2link-point-mass": vertical_2link_point_mass,
    "exoskeleton-2dof": exoskeleton_2dof,
    "panda": panda,       # real arms, from example-robot-data
    "ur5": ur5,
    "fr3": fr3,           # Franka Research 3, franka_description (robots/data/fr3)
}


def names() -> list[str]:
    """Names of the arms: the papers' and the real ones (``panda``, ``ur5``, ``fr3``)."""
    return sorted(_BUILDERS)


def parameters(name: str) -> dict:
    """The overridable keywords of an arm and their defaults."""
    choice(name, _BUILDERS, "robot")
    sig = inspect.signature(_BUILDERS[name])
    return {k: p.default for k, p in sig.parameters.items()}


def get(name: str, **overrides) -> RobotModel:
    """Build an arm by name; keywords override a paper arm's chosen parameters (a real arm
    takes none)."""
    choice(name, _BUILDERS, "robot")
    valid = parameters(name)
    for key in overrides:
        if key not in valid:
            raise ValueError(f"unknown parameter {key!r} for robot {name!r}; valid: {sorted(valid)}")
    return _BUILDERS[name](**overrides)
