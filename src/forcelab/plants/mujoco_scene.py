"""Building the MuJoCo model of a plant: a :class:`RobotModel` and its scene as MJCF.

The arm itself is :func:`forcelab.robots.mjcf.to_mjcf` (the true Pinocchio model exported
body by body); this module adds what the environment and the actuation put around it,
without stepping anything:

- a :class:`~forcelab.environments.SpringWall` is a world plane ``wall`` and a tool sphere
  ``ee_ball`` at the ``ee`` site (their law is set after compiling:
  :mod:`forcelab.plants.mujoco_contact`);
- a :class:`~forcelab.environments.HolonomicConstraint` on a :class:`PlaneSurface` is a
  light carriage sliding in the plane, the ``ee`` site connected to it by an equality; on a
  :class:`JointLock`, a joint equality; both at MuJoCo's stiffest stable setting
  (``timeconst = 2 h``, impedance :data:`RIGID_IMPEDANCE`) or, on the native contact,
  MuJoCo's default softness;
- one motor per joint, clamped to the effort bound (``ctrlrange``) where saturated, or a
  harmonic drive's rotors and their motors (:mod:`forcelab.plants.mujoco_drive`);
- joint damping and dry friction, and the joint ranges where the limits are enforced.

:func:`environment_kind` names how an environment is modelled (``free``, ``wall``,
``plane``, ``lock``, ``applied``); :func:`scene_mjcf` returns the text.
"""

from __future__ import annotations

import math

import numpy as np

from forcelab.environments.base import CompliantEnvironment, FreeSpace
from forcelab.environments.constraint import JointLock, PlaneSurface
from forcelab.environments.wall import SpringWall
from forcelab.robots.mjcf import to_mjcf

#: Impedance of the rigid constraints (MuJoCo's stiffest).
RIGID_IMPEDANCE = 0.99
#: Mass of the carriage that carries a plane constraint [kg]: light against the arm.
CARRIAGE_MASS = 1e-3


def _fmt(values) -> str:
    return " ".join(f"{float(v):.12g}" for v in np.ravel(values))


def _quat_z_to(n) -> str:
    """Quaternion rotating +z onto the unit vector ``n`` (MJCF ``w x y z``)."""
    n = np.asarray(n, float) / np.linalg.norm(n)
    z = np.array([0.0, 0.0, 1.0])
    c = float(z @ n)
    if c < -1 + 1e-12:
        return "0 1 0 0"
    axis = np.cross(z, n)
    w = 1.0 + c
    return _fmt(np.array([w, *axis]) / math.sqrt(w * w + axis @ axis))


def environment_kind(env) -> str:
    """How the MuJoCo plant models ``env``: ``"plane"`` or ``"lock"`` (a rigid constraint's
    geometry), ``"wall"``, ``"free"``, ``"applied"`` (another compliant environment);
    ``ValueError`` for one it cannot model."""
    if env.kind == "constraint":
        geom = getattr(env, "geometry", None)
        if isinstance(geom, PlaneSurface):
            return "plane"
        if isinstance(geom, JointLock):
            return "lock"
        raise ValueError(f"the MuJoCo plant needs the geometry of constraint {env.name!r} "
                         "(HolonomicConstraint(..., geometry=PlaneSurface/JointLock))")
    if isinstance(env, SpringWall):
        return "wall"
    if isinstance(env, FreeSpace):
        return "free"
    if isinstance(env, CompliantEnvironment):
        return "applied"
    raise ValueError(f"the MuJoCo plant cannot model the environment {type(env).__name__}")


def plane_xml(robot, normal_task, offset: float, radius: float, mu: float) -> str:
    """A world plane whose solid side is ``nᵀx > offset`` (task frame), set back by the
    end-effector sphere's ``radius`` [m]; MuJoCo friction ``mu`` (0: ``condim 1``)."""
    r = robot
    n_w = r.R_TW.T @ np.asarray(normal_task, float)
    n_w = n_w / np.linalg.norm(n_w)
    point = r.p_WT + n_w * (offset + radius)
    return (f'    <geom name="wall" type="plane" size="0 0 1" '
            f'pos="{_fmt(point)}" quat="{_quat_z_to(-n_w)}" '
            f'condim="{3 if mu > 0 else 1}" friction="{mu:.12g} 0 0"/>')


def carriage_xml(robot, plane: PlaneSurface) -> str:
    """A light body sliding freely in the plane ``nᵀx = offset`` (task frame): the end
    effector, connected to it, is held on the plane in both directions."""
    r = robot
    n_w = r.R_TW.T @ np.asarray(plane.normal, float)
    n_w = n_w / np.linalg.norm(n_w)
    t1 = np.cross(n_w, [0.0, 0.0, 1.0] if abs(n_w[2]) < 0.9 else [1.0, 0.0, 0.0])
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n_w, t1)
    p = r.p_WT + n_w * plane.offset
    return (f'    <body name="carriage" pos="{_fmt(p)}">'
            f'<joint name="carriage_t1" type="slide" axis="{_fmt(t1)}"/>'
            f'<joint name="carriage_t2" type="slide" axis="{_fmt(t2)}"/>'
            f'<inertial pos="0 0 0" mass="{CARRIAGE_MASS}" diaginertia="1e-6 1e-6 1e-6"/>'
            '<site name="carriage"/></body>')


def scene_mjcf(robot, environment, kind: str, *, radius: float, mu: float,
               rigid_dt: float | None, effort_bound, rotors=None, friction=None,
               enforce_limits: bool = True, timestep: float = 1e-3) -> str:
    """MJCF of ``robot`` in its scene (see the module).

    ``kind``: :func:`environment_kind` of ``environment``; ``radius`` [m] and ``mu``: the
    tool sphere and MuJoCo's own contact friction (0: none, ``condim 1``); ``rigid_dt``
    [s]: the step the rigid constraints are made stiffest for (``timeconst = 2 rigid_dt``;
    ``None``: MuJoCo's default softness); ``effort_bound`` (nq,): each motor's
    ``ctrlrange`` (``inf``: unclamped); ``rotors``: a
    :class:`~forcelab.plants.mujoco_drive.RotorCoupling` (Euler, else RK4); ``friction``: a
    :class:`~forcelab.plants.friction.JointFriction` (joint ``damping``, ``frictionloss``)."""
    env = environment
    names = [robot.model.names[i] for i in range(1, robot.model.njoints)]
    world, extra, ee_geom = [], [], ""
    rigid = "" if rigid_dt is None else (f'solref="{2 * rigid_dt:.6g} 1" '
                                         f'solimp="{RIGID_IMPEDANCE} {RIGID_IMPEDANCE} 0.001"')
    if kind == "wall":
        ee_geom = (f'<geom name="ee_ball" type="sphere" size="{radius:.12g}" '
                   'pos="{pos}" '
                   f'condim="{3 if mu > 0 else 1}" '
                   f'friction="{mu:.12g} 0 0"/>')
        world.append(plane_xml(robot, env.normal, env.offset, radius, mu))
    if kind == "plane":
        world.append(carriage_xml(robot, env.geometry))
        extra.append(f'  <equality><connect site1="ee" site2="carriage" {rigid}/>'
                     '</equality>')
    if kind == "lock":
        lock = env.geometry
        extra.append(f'  <equality><joint joint1="{names[lock.joint]}" '
                     f'polycoef="{lock.value:.15g} 0 0 0 0" {rigid}/></equality>')
    bound = np.asarray(effort_bound, float)

    def ctrl(i, scale=1.0):           # MuJoCo's own clamp of the command
        if not np.isfinite(bound[i]):
            return ""
        e = bound[i] * scale
        return f' ctrllimited="true" ctrlrange="{-e:.17g} {e:.17g}"'

    motors = [f'    <motor joint="{n}" gear="1"{ctrl(i)}/>' for i, n in enumerate(names)]
    if rotors is not None:   # rotors on the world: the drive law couples them to the links
        world.extend(rotors.bodies_xml())
        motors = rotors.motors_xml(ctrl)
    extra.append("  <actuator>\n" + "\n".join(motors) + "\n  </actuator>")
    fr = friction
    integrator = "Euler" if rotors is not None else "RK4"
    return to_mjcf(robot, timestep, integrator, limits=enforce_limits,
                   damping=None if fr is None else fr.viscous,
                   frictionloss=None if fr is None else fr.coulomb,
                   ee_geom=ee_geom, world="\n".join(world), extra="\n".join(extra),
                   motors=False)
