"""The true plant on MuJoCo: an independent physics engine with its own contact model.

Built from the same description as the true :class:`~forcelab.robots.RobotModel` (its
Pinocchio model exported by :func:`forcelab.robots.mjcf.to_mjcf`), it runs the same
controllers under zero-order hold and reports the same :class:`~forcelab.signals.Truth`
signals as :class:`~forcelab.plants.ModelPlant`:

- **compliant walls** (:class:`~forcelab.environments.SpringWall`) are MuJoCo contacts between
  a small sphere at the end effector and a plane. Their ``solref`` is MuJoCo's direct
  ``(−stiffness, −damping)`` format, which is an *acceleration* per metre, calibrated so that
  the static contact force is ``K_e δ`` and the damping ``D δ̇`` in newtons (see
  :func:`contact_solref`); the contact itself is frictionless (``condim 1``), and a friction
  ``μ > 0`` is the model plant's regularised Coulomb law (:func:`~forcelab.environments.wall.
  coulomb`) on MuJoCo's own normal force, applied at the tool every physics step (MuJoCo's
  friction rows under the calibrated ``solref`` do not give Coulomb friction:
  ``docs/mujoco.md``, "Friction on the calibrated wall");
  With a :class:`NativeContact` (``plant="mujoco-native"``) the wall is instead MuJoCo's
  own soft contact at a stated ``solref``/``solimp`` (not solved for ``K_e``), with
  friction on elliptic cones and the tool's stated radius (see ``docs/mujoco.md``);
- **rigid constraints** (:class:`~forcelab.environments.HolonomicConstraint` with a
  ``geometry``) are MuJoCo equality constraints, bilateral like ``φ(q) = 0``: a plane
  (:class:`PlaneSurface`) connects the end-effector site to a light carriage that slides in
  the plane; a :class:`JointLock` is a joint equality. Both at MuJoCo's stiffest stable
  setting (``timeconst = 2 h``); the multiplier is recovered from MuJoCo's generalized
  constraint force on the arm's joints;
- **other compliant environments** (the human arm of Paper D) apply their force, evaluated
  from MuJoCo's end-effector state, to the end effector at every physics step;
- **harmonic drives**: each motor rotor is its own hinge joint (inertia ``J_m``, damping
  ``b_m``, actuated with ``u/δ``), coupled to its link by the same Eqs. (7)–(14) law as
  :class:`~forcelab.transmissions.HarmonicDrive`, applied as a torque pair at every physics
  step and integrated by MuJoCo (semi-implicit Euler);
- joint limits are MuJoCo joint ranges (``enforce_limits``), their constraint made as stiff
  as the rigid constraints (``timeconst = 2 h``); MuJoCo's soft limits still let a joint
  penetrate slightly, and each violation is recorded (:class:`LimitMonitor`, as on the model
  plant); the effort limits are the actuators' ``ctrlrange`` (``saturate_effort``); viscous
  and dry joint friction are MuJoCo's joint ``damping`` and ``frictionloss``; a payload is
  part of the exported inertia; the joint disturbance is an applied torque;
- ``Truth.quat`` of a spatial arm is read from MuJoCo's own frame of the ``ee`` site (which
  ``to_mjcf`` orients as the end-effector frame).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from forcelab.environments.base import CompliantEnvironment, Environment, FreeSpace
from forcelab.environments.constraint import JointLock, PlaneSurface
from forcelab.environments.wall import SLIP_VELOCITY, SpringWall, coulomb
from forcelab.plants.friction import JointFriction
from forcelab.plants.limits import LimitMonitor, _flag
from forcelab.plants.step_check import describe, only_walls, resolve, wall_modes
from forcelab.robots.mjcf import to_mjcf
from forcelab.robots.model import RobotModel
from forcelab.rotations import to_quaternion
from forcelab.signals import Truth
from forcelab.transmissions.harmonic_drive import HarmonicDrive
from forcelab.transmissions.rigid import RigidTransmission, Transmission
from forcelab.validation import as_vector, positive

#: Radius of the end-effector contact sphere [m]; the plane is set back by it, so contact
#: starts when the end-effector *point* reaches the wall, as on the model plant.
EE_RADIUS = 0.005
#: Constant impedance ``d`` of the calibrated compliant contacts (small: the contact behaves
#: as the spring–damper; its added inertia is ``d/(1 − d)`` of the body's inverse weight).
WALL_IMPEDANCE = 0.01
#: Impedance of the rigid constraints (MuJoCo's stiffest).
RIGID_IMPEDANCE = 0.99
#: Mass of the carriage that carries a plane constraint [kg]: light against the arm.
CARRIAGE_MASS = 1e-3


#: MuJoCo's default ``solref`` in its standard form ``(timeconst [s], dampratio [-])`` and
#: default ``solimp`` ``(d0, d_width, width [m], midpoint, power)``: the native contact's law.
NATIVE_TIMECONST, NATIVE_DAMPRATIO = 0.02, 1.0
NATIVE_SOLIMP = (0.9, 0.95, 0.001, 0.5, 2.0)
#: Coulomb friction of the native contact (``condim 3``, elliptic cone): a dry tool on a
#: machined surface (stated, not measured).
NATIVE_FRICTION = 0.5
#: Radius [m] of the native contact's tool sphere, per arm: the Panda's finger collision
#: capsules (``panda_collision.urdf``, 0.015 m); the UR5's ``ee_link`` collision box of 1 cm
#: (half its side); every other arm a point tool of :data:`EE_RADIUS`.
TOOL_RADIUS = {"panda": 0.015, "ur5": 0.005}
#: Per-arm time constants [s] where MuJoCo's default gives a contact more than 10× stiffer
#: than the arm's task's surface: the smallest of the 1-2-5 series (0.02, 0.05, 0.1, …) that
#: brings it within 10× (the planar 2-dof wall, 5 kN/m: 15.7× at 0.02 s, 2.6× at 0.05 s;
#: Paper C's 1 kN/m wall: 135× at 0.02 s, 22× at 0.05 s, 6.0× at 0.1 s; docs/mujoco.md).
ARM_TIMECONST = {"planar-2dof": 0.05, "vertical-2link-point-mass": 0.1}


def native_timeconst(arm: str, timeconst: float = 0.0) -> float:
    """The native contact's time constant [s] on ``arm``: ``timeconst`` where stated (> 0),
    else the arm's :data:`ARM_TIMECONST`, else MuJoCo's default :data:`NATIVE_TIMECONST`."""
    if timeconst > 0:
        return float(timeconst)
    return ARM_TIMECONST.get(arm, NATIVE_TIMECONST)


@dataclass(frozen=True)
class NativeContact:
    """MuJoCo's own soft contact for walls (``plant="mujoco-native"``), every number stated.

    ``timeconst`` [s] and ``dampratio`` [-]: the standard ``solref``; ``solimp``: MuJoCo's
    impedance ``d(r)`` (rising from 0.9 to 0.95 over the first 1 mm of penetration);
    ``friction``: ``μ`` on an elliptic cone, ``condim 3``; ``radius`` [m]: the tool sphere
    (``None``: :data:`TOOL_RADIUS` of the arm, else :data:`EE_RADIUS`). Rigid constraints
    get MuJoCo's default equality softness (``solref`` 0.02 s, 1; ``solimp`` 0.9, 0.95,
    0.001) instead of the stiffest setting (MuJoCo documentation, "Solver parameters").
    """

    timeconst: float = NATIVE_TIMECONST
    dampratio: float = NATIVE_DAMPRATIO
    solimp: tuple = field(default=NATIVE_SOLIMP)
    friction: float = NATIVE_FRICTION
    radius: float | None = None

    def __post_init__(self):
        positive(self.timeconst, "native contact timeconst [s]")
        positive(self.dampratio, "native contact dampratio")
        positive(self.friction, "native contact friction coefficient", allow_zero=True)
        if self.radius is not None:
            positive(self.radius, "native tool radius [m]")
        if len(self.solimp) != 5:
            raise ValueError(f"native solimp needs 5 numbers, not {self.solimp!r}")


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


def contact_solref(stiffness: float, damping: float, invweight: float,
                   impedance: float = WALL_IMPEDANCE) -> tuple[float, float]:
    """Direct ``solref`` for a contact of ``stiffness`` [N/m] and ``damping`` [N s/m].

    MuJoCo's soft contact in the direct format gives, at constant impedance ``d`` and with
    ``Â`` the contact row's approximate inverse inertia (``efc_diagApprox``: the body's
    translational ``invweight0``), ``f = −(k' r + b' ṙ)/((1 − d) Â) − d/((1 − d) Â) r̈``
    (``R f = a_ref − a₁``, ``R = (1−d)Â/d``, ``k = k'/d``, ``b = b'/d``). Setting
    ``k' = K_e (1 − d) Â`` and ``b' = D (1 − d) Â`` gives ``f = K_e δ + D δ̇`` plus a small
    added inertia ``d/((1−d)Â)``; in statics the force is exactly ``K_e δ``.
    """
    s = (1.0 - impedance) * invweight
    return -stiffness * s, -damping * s


def _wall_force(m, d, ball: int, f6: np.ndarray | None = None) -> np.ndarray:
    """World force [N] of the contacts of geom ``ball`` on the geoms it touches (on the
    wall: minus the force on the ball); ``f6``: a (6,) scratch buffer (the plant's, so that
    the per-tick read allocates none)."""
    f_w = np.zeros(3)
    f6 = np.zeros(6) if f6 is None else f6
    for i in range(d.ncon):
        c = d.contact[i]
        if ball not in (c.geom1, c.geom2):
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        on_geom2 = c.frame.reshape(3, 3).T @ f6[:3]       # normal: geom1 → geom2
        f_w += on_geom2 if c.geom1 == ball else -on_geom2
    return f_w


#: Force levels of the identification press, as fractions of the task's force level.
PRESS_LEVELS = (0.25, 0.5, 0.75, 1.0)
#: Settling time of each press level [s] and the joint damping that makes it quasi-static
#: [1/s, × the joint's diagonal inertia].
PRESS_SETTLE, PRESS_DAMPING = 1.5, 50.0


def press_curve(model, q, normal_w, force: float, levels=PRESS_LEVELS):
    """``(penetration [m], force [N])`` per level of a quasi-static press of the tool into
    the wall, on a copy of ``model`` (gravity, joint friction off; the joints damped): the
    wall is placed touching the tool at ``q``, the tool pushed by ``level × force`` [N]
    along ``normal_w`` (world, into the wall) until it settles; penetration is the tool's
    displacement along ``normal_w``, force the contact's normal force on the wall."""
    m = copy.deepcopy(model)
    m.opt.gravity[:] = 0.0
    d = mujoco.MjData(m)
    nq = len(q)
    d.qpos[:nq] = q
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    m.dof_damping[:nq] = PRESS_DAMPING * np.diag(M)[:nq]
    m.dof_frictionloss[:] = 0.0
    site, ball, wall = m.site("ee").id, m.geom("ee_ball").id, m.geom("wall").id
    n = np.asarray(normal_w, float) / np.linalg.norm(normal_w)
    x0 = d.site_xpos[site].copy()
    m.geom_pos[wall] = x0 + n * m.geom_size[ball, 0]
    jac = np.zeros((3, m.nv))
    depth, push = [], []
    for level in levels:
        for _ in range(max(1, round(PRESS_SETTLE / m.opt.timestep))):
            mujoco.mj_jacSite(m, d, jac, None, site)
            d.qfrc_applied[:] = jac.T @ (n * level * force)
            mujoco.mj_step(m, d)
        mujoco.mj_forward(m, d)
        depth.append(float(n @ (d.site_xpos[site] - x0)))
        push.append(float(n @ _wall_force(m, d, ball)))
    return np.array(depth), np.array(push)


def fitted_stiffness(depth, force) -> float:
    """Least-squares slope [N/m] of ``force`` against ``depth`` (with an intercept: the
    contact's onset is not known to the one who presses)."""
    return float(np.polyfit(depth, force, 1)[0])


class MujocoPlant:
    """The true plant integrated by MuJoCo (same interface as :class:`ModelPlant`).

    Parameters
    ----------
    robot : RobotModel
        The true arm (a payload is added to a copy).
    environment : Environment, optional
        ``FreeSpace``, ``SpringWall``, a ``HolonomicConstraint`` with a ``geometry``, or any
        other compliant environment (applied as a force at the end effector).
    transmission : Transmission, optional
        Rigid (default) or :class:`~forcelab.transmissions.HarmonicDrive`.
    friction : JointFriction, optional
        Viscous → joint ``damping``; Coulomb → ``frictionloss`` (MuJoCo's dry friction, not
        the model plant's smoothed ``tanh``).
    disturbance : callable ``(t, nq) -> (nq,)``, optional
    payload_mass : float
        Point mass at the end effector [kg].
    contact_friction : float
        Coulomb friction ``μ`` of a calibrated wall (0: the wall's own
        ``SpringWall.friction``, itself 0 by default: frictionless). Applied as the
        regularised Coulomb law of the model plant's wall, ``μ N v_t / max(‖v_t‖, v_s)``
        with ``N`` MuJoCo's normal force of its last solve and ``v_s`` the wall's
        ``slip_velocity``: sliding at ``v_t > v_s`` is resisted by ``μ N`` (measured within
        1e-4 at 2 and 10 cm/s, ``tests/test_step_check.py``).
    physics_dt : float, optional
        Upper bound of MuJoCo's step [s]; default: the plant step ``dt/substeps`` (with a
        harmonic drive, 1e-4 s: the explicit coupling needs it).
    enforce_limits : bool
        The position limits as MuJoCo joint ranges (default ``True``).
    saturate_effort : bool
        The declared effort limits as the actuators' ``ctrlrange`` (default ``True``, as on
        the model plant): the command is clipped to ``±effort`` (with a harmonic drive the rotor's
        motor to ``±effort/δ``, the same bound on the output-side command).
    native : NativeContact, optional
        MuJoCo's own contact law instead of the calibrated wall (its ``friction`` replaces
        ``contact_friction``), and MuJoCo's default softness for rigid constraints; the
        human arm's applied force is the same either way (MuJoCo has no model of it).
    """

    def __init__(self, robot: RobotModel, environment: Environment | None = None,
                 transmission: Transmission | None = None, friction: JointFriction | None = None,
                 disturbance=None, payload_mass: float = 0.0, contact_friction: float = 0.0,
                 physics_dt: float | None = None, enforce_limits: bool = True,
                 saturate_effort: bool = True, native: NativeContact | None = None):
        positive(payload_mass, "payload_mass [kg]", allow_zero=True)
        self.enforce_limits = _flag(enforce_limits, "enforce_limits")
        self.saturate_effort = _flag(saturate_effort, "saturate_effort")
        self.robot = robot.with_payload(payload_mass)
        self.environment = environment if environment is not None else FreeSpace()
        self.environment.check(self.robot)
        self.transmission = transmission or RigidTransmission()
        self.transmission.bind(robot.nq)
        self.drive = self.transmission if isinstance(self.transmission, HarmonicDrive) else None
        if not isinstance(self.transmission, (RigidTransmission, HarmonicDrive)):
            raise ValueError(f"the MuJoCo plant models rigid joints and harmonic drives, not "
                             f"{type(self.transmission).__name__}")
        self.friction = friction if friction is not None and friction.active else None
        self.disturbance = disturbance if disturbance is not None and getattr(
            disturbance, "active", True) else None
        self.mu = positive(contact_friction, "contact_friction coefficient", allow_zero=True)
        if not self.mu and isinstance(self.environment, SpringWall):
            self.mu = self.environment.friction
        self._slip = getattr(self.environment, "slip_velocity", SLIP_VELOCITY)
        self.native = native
        if native is not None:
            self.mu = native.friction
        self._radius = self._tool_radius()
        default_dt = 1e-4 if self.drive is not None else None
        self.physics_dt = (default_dt if physics_dt is None
                           else positive(physics_dt, "MuJoCo physics_dt [s]"))
        self.nq = robot.nq
        self.monitor = LimitMonitor(self.robot)
        self._effort = bool(self.monitor.effort)
        self._spatial = self.robot.spatial
        self._kind = self._environment_kind()
        #: The calibrated wall's friction is applied by the plant (MuJoCo's contact: none).
        self._coulomb = self._kind == "wall" and native is None and self.mu > 0
        self._mj_mu = self.mu if native is not None else 0.0     # MuJoCo's own friction
        self.model = mujoco.MjModel.from_xml_string(self._mjcf(1e-3))
        if native is not None:
            self.model.opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        self._set_contact_stiffness()
        #: A wall whose stiffness follows a schedule is recalibrated as it steps.
        self._scheduled = bool(getattr(self.environment, "stiffness_steps", ()))
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._rotor_q = np.array([m.jnt_qposadr[m.joint(f"rotor{i}").id]
                                  for i in range(self.nq)] if self.drive else [], int)
        self._rotor_v = np.array([m.jnt_dofadr[m.joint(f"rotor{i}").id]
                                  for i in range(self.nq)] if self.drive else [], int)
        self._site = self.model.site("ee").id
        self._ee_body = self.model.site_bodyid[self._site]
        self._jac = np.zeros((3, self.model.nv))
        self._f6 = np.zeros(6)
        self._identified: dict = {}     # identified_stiffness, per (q, force)
        self._force_dim = self.environment.force_dim(self.robot)
        self._dry = bool(np.any(m.dof_frictionloss > 0))   # else no dry-friction rows exist
        self._ball = m.geom("ee_ball").id if self._kind == "wall" else -1
        self._limited = np.array([m.joint(n).id for n in self.monitor.names
                                  if m.jnt_limited[m.joint(n).id]], int)
        self._limit_h = None
        self.t = 0.0

    # ------------------------------------------------------------------ model
    def _tool_radius(self) -> float:
        """The end-effector sphere's radius [m]: :data:`EE_RADIUS` on the calibrated wall; on
        the native contact the stated radius, else the arm's :data:`TOOL_RADIUS`."""
        if self.native is None:
            return EE_RADIUS
        if self.native.radius is not None:
            return self.native.radius
        return TOOL_RADIUS.get(self.robot.name, EE_RADIUS)

    @property
    def identifies_contact(self) -> bool:
        """Whether the controller is told this plant's :meth:`identified_stiffness` (the
        native contact of a wall)."""
        return self.native is not None and self._kind == "wall"

    def _environment_kind(self) -> str:
        env = self.environment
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

    def _plane_xml(self, normal_task, offset: float) -> str:
        """A world plane whose solid side is ``nᵀx > offset`` (task frame), set back by the
        end-effector sphere's radius."""
        r = self.robot
        n_w = r.R_TW.T @ np.asarray(normal_task, float)
        n_w = n_w / np.linalg.norm(n_w)
        point = r.p_WT + n_w * (offset + self._radius)
        return (f'    <geom name="wall" type="plane" size="0 0 1" '
                f'pos="{_fmt(point)}" quat="{_quat_z_to(-n_w)}" '
                f'condim="{3 if self._mj_mu > 0 else 1}" friction="{self._mj_mu:.12g} 0 0"/>')

    def _carriage_xml(self, plane: PlaneSurface) -> str:
        """A light body sliding freely in the plane ``nᵀx = offset`` (task frame): the end
        effector, connected to it, is held on the plane in both directions."""
        r = self.robot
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

    def _mjcf(self, timestep: float) -> str:
        nq, kind, env = self.nq, self._kind, self.environment
        names = [self.robot.model.names[i] for i in range(1, self.robot.model.njoints)]
        world, extra, ee_geom = [], [], ""
        rigid = f'solref="{2 * (self.physics_dt or 1e-3):.6g} 1" ' \
                f'solimp="{RIGID_IMPEDANCE} {RIGID_IMPEDANCE} 0.001"'
        if self.native is not None:
            rigid = ""                  # MuJoCo's default constraint softness
        if kind == "wall":
            ee_geom = (f'<geom name="ee_ball" type="sphere" size="{self._radius:.12g}" '
                       'pos="{pos}" '
                       f'condim="{3 if self._mj_mu > 0 else 1}" '
                       f'friction="{self._mj_mu:.12g} 0 0"/>')
            world.append(self._plane_xml(env.normal, env.offset))
        if kind == "plane":
            world.append(self._carriage_xml(env.geometry))
            extra.append(f'  <equality><connect site1="ee" site2="carriage" {rigid}/>'
                         '</equality>')
        if kind == "lock":
            lock = env.geometry
            extra.append(f'  <equality><joint joint1="{names[lock.joint]}" '
                         f'polycoef="{lock.value:.15g} 0 0 0 0" {rigid}/></equality>')
        bound = self.monitor.effort_bound if self.saturate_effort else np.full(nq, np.inf)

        def ctrl(i, scale=1.0):           # MuJoCo's own clamp of the command
            if not np.isfinite(bound[i]):
                return ""
            e = bound[i] * scale
            return f' ctrllimited="true" ctrlrange="{-e:.17g} {e:.17g}"'

        motors = [f'    <motor joint="{n}" gear="1"{ctrl(i)}/>' for i, n in enumerate(names)]
        if self.drive is not None:
            d = self.drive
            for i in range(nq):   # rotors on the world: the drive law couples them to the links
                world.append(f'    <body name="rotor{i}" pos="0 0 {-10.0 - i:.1f}">'
                             f'<joint name="rotor{i}" type="hinge" axis="0 0 1" '
                             f'damping="{d.bm:.12g}"/><inertial pos="0 0 0" mass="1e-3" '
                             f'diaginertia="{d.Jm:.12g} {d.Jm:.12g} {d.Jm:.12g}"/></body>')
            motors = [f'    <motor joint="rotor{i}" gear="1"{ctrl(i, 1.0 / d.ratio)}/>'
                      for i in range(nq)]
        extra.append("  <actuator>\n" + "\n".join(motors) + "\n  </actuator>")
        fr = self.friction
        integrator = "Euler" if self.drive is not None else "RK4"
        return to_mjcf(self.robot, timestep, integrator, limits=self.enforce_limits,
                       damping=None if fr is None else fr.viscous,
                       frictionloss=None if fr is None else fr.coulomb,
                       ee_geom=ee_geom, world="\n".join(world), extra="\n".join(extra),
                       motors=False)

    def _set_contact_stiffness(self, stiffness: float | None = None):
        """Calibrate the wall's direct solref with the end-effector body's inverse weight, at
        ``stiffness`` [N/m] (default: the wall's own, at build time); on the native contact,
        set its stated law instead (:meth:`_set_native`)."""
        if self._kind != "wall":
            return
        m = self.model
        g = m.geom("wall").id
        body = m.geom_bodyid[m.geom("ee_ball").id]
        invweight = float(m.body_invweight0[body, 0])
        env = self.environment
        k = env.stiffness if stiffness is None else stiffness
        self._stiffness_now = k
        if self.native is not None:
            self._set_native(k / env.stiffness)
            return
        vals = contact_solref(k, env.damping, invweight)
        m.geom_solref[g] = vals
        m.geom_solref[m.geom("ee_ball").id] = vals
        m.geom_solimp[g, :3] = m.geom_solimp[m.geom("ee_ball").id, :3] = (
            WALL_IMPEDANCE, WALL_IMPEDANCE, 0.001)

    def _set_native(self, factor: float = 1.0) -> None:
        """The native contact's stated ``solref`` (standard form) and ``solimp`` on the wall
        and the tool. A wall whose stiffness schedule steps by ``factor`` gets the time
        constant ``timeconst/√factor`` (MuJoCo's stiffness is ``∝ 1/timeconst²`` at a given
        impedance): the same stated law on a surface ``factor`` times as stiff."""
        m, c = self.model, self.native
        tc = c.timeconst / math.sqrt(factor)
        for g in (m.geom("wall").id, m.geom("ee_ball").id):
            m.geom_solref[g] = (tc, c.dampratio)
            m.geom_solimp[g] = c.solimp

    def identified_stiffness(self, q, force: float) -> float:
        """The wall's stiffness [N/m] as a user measures it: :func:`press_curve` at the
        configuration ``q`` and the task's force level ``force`` [N] (on a copy of the
        model), its :func:`fitted_stiffness`; cached per ``(q, force)``. Only where
        :attr:`identifies_contact`."""
        if not self.identifies_contact:
            raise ValueError("only the native contact of a wall is identified by a press")
        q = as_vector(q, self.nq, "press configuration q")
        key = (tuple(q.tolist()), float(positive(force, "press force level [N]")))
        if key not in self._identified:
            n_w = self.robot.R_TW.T @ np.asarray(self.environment.normal, float)
            self._identified[key] = fitted_stiffness(*press_curve(self.model, q, n_w, key[1]))
        return self._identified[key]

    def _follow_stiffness(self) -> None:
        """Recalibrate the contact where the wall's stiffness schedule has stepped (a wall
        with ``stiffness_steps``; MuJoCo reads the solref at every step)."""
        k = self.environment.stiffness_at(self.t)
        if k != self._stiffness_now:
            self._set_contact_stiffness(k)

    def retract(self, distance: float) -> None:
        """Move the wall plane ``distance`` [m] away from the robot along its normal (0: back
        to its built position, exactly), the ``contact_loss`` fault; ``ValueError`` where
        the environment cannot retract (a rigid constraint, the human arm, free space)."""
        self.environment.retract(distance)      # raises where it does not apply
        g = self.model.geom("wall").id
        home = self.__dict__.setdefault("_wall_home", self.model.geom_pos[g].copy())
        n_w = self.robot.R_TW.T @ self.environment.normal
        self.model.geom_pos[g] = home + (distance / np.linalg.norm(n_w)) * n_w if distance \
            else home

    def _mujoco_step(self, dt: float, substeps: int) -> float:
        """MuJoCo's timestep [s] for a control period ``dt`` in ``substeps`` (as :meth:`step`)."""
        h = dt / substeps
        return dt / (substeps if self.physics_dt is None else substeps * max(
            1, math.ceil(h / self.physics_dt - 1e-9)))

    def check_step(self, dt: float, substeps: int, normal_force=None, q=None) -> int:
        """The substeps per control period ``dt`` [s] whose MuJoCo timestep ``h`` resolves the
        wall's contact: ``substeps`` when it passes, the fewest that pass when ``substeps ==
        0``, else :class:`~forcelab.plants.step_check.StiffContactError` with the numbers.

        The calibrated contact is a spring of ``K_e`` [N/m] on the arm's effective mass
        along the normal (this plant's true model at ``q``, default the current state), so
        its modes are checked as on the model plant (``|λ|max h ≤ 0.5``); MuJoCo's own
        guideline, a ``solref`` time constant of at least ``2 h``, is the same bound, and
        the direct ``solref`` of the calibration escapes MuJoCo's clamp of it (``refsafe``).
        The native contact is checked on its stated time constant (the stiffest step of a
        schedule: ``timeconst/√factor``). The calibrated wall's friction (the plant's
        regularised law) is checked as on the model plant, its slope ``μ N / v_s`` at
        ``normal_force`` [N] (or a callable). Only walls are checked (other environments:
        ``substeps`` as given; 0 is refused there, and with a harmonic drive)."""
        env = self.environment
        if self._kind != "wall" or not (self.drive is None or substeps):
            return only_walls(substeps, env, self.drive is None)
        if self.native is not None:
            top = max([env.stiffness, *(k for _, k in env.stiffness_steps)])
            tc = self.native.timeconst / math.sqrt(top / env.stiffness)

            def rate_of(s):
                h = self._mujoco_step(dt, s)
                return 1.0 / tc, h, (f"the native contact's time constant {tc:.4g} s "
                                     f"(plant.native_timeconst) is {tc / h:.3g} MuJoCo "
                                     "timesteps; MuJoCo asks at least 2")
            return resolve(rate_of, dt, substeps, "the wall's native MuJoCo contact",
                           stiffest="a longer plant.native_timeconst")
        if self._coulomb:
            env = env.with_friction(self.mu, self._slip)
        modes = wall_modes(self.robot, env, self.q if q is None else q, normal_force)

        def rate_of(s):
            h = self._mujoco_step(dt, s)
            return modes.rate, h, describe(modes, h) + " (MuJoCo's timestep)"
        return resolve(rate_of, dt, substeps, "the wall's calibrated contact on MuJoCo",
                       stiffest="a softer wall (environment.stiffness, environment.damping)")

    # ------------------------------------------------------------------ state
    @property
    def q(self) -> np.ndarray:
        return self.data.qpos[: self.nq]

    @property
    def v(self) -> np.ndarray:
        return self.data.qvel[: self.nq]

    @property
    def y(self) -> np.ndarray:
        """The whole state ``[qpos, qvel]`` (links, then rotors)."""
        return np.concatenate([self.data.qpos, self.data.qvel])

    def _z(self) -> np.ndarray:
        """Harmonic-drive states ``[θ_m, ω_m]`` (motor side), as the transmission defines."""
        return np.concatenate([self.data.qpos[self._rotor_q], self.data.qvel[self._rotor_v]])

    def reset(self, q0, v0=None, t0: float = 0.0, tau0=None) -> None:
        """Set the initial state. ``tau0`` pre-loads a harmonic drive statically."""
        q0 = as_vector(q0, self.nq, "initial joint angles q0")
        v0 = np.zeros(self.nq) if v0 is None else as_vector(v0, self.nq, "initial velocity v0")
        if not self.robot.within_limits(q0):
            raise ValueError(f"initial q0 {q0.tolist()} violates the joint limits "
                             f"[{self.robot.limits.lower.tolist()}, "
                             f"{self.robot.limits.upper.tolist()}]")
        mujoco.mj_resetData(self.model, self.data)
        n = self.nq
        self.data.qpos[:n], self.data.qvel[:n] = q0, v0
        if self.drive is not None:
            tau0 = self.robot.gravity(q0) if tau0 is None else as_vector(tau0, n, "tau0")
            z = self.drive.initial_state(q0, v0, tau0)
            self.data.qpos[self._rotor_q], self.data.qvel[self._rotor_v] = z[:n], z[n:]
        if self._kind == "plane":
            self._place_carriage()
        self.t = float(t0)
        self.monitor.clear()
        mujoco.mj_forward(self.model, self.data)

    def _place_carriage(self) -> None:
        """Start the carriage under the end effector, moving with it (no initial violation)."""
        m, d = self.model, self.data
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_jacSite(m, d, self._jac, None, self._site)
        vel = self._jac @ d.qvel
        for name in ("carriage_t1", "carriage_t2"):
            j = m.joint(name).id
            axis, origin = m.jnt_axis[j], m.body_pos[m.jnt_bodyid[j]]
            d.qpos[m.jnt_qposadr[j]] = axis @ (d.site_xpos[self._site] - origin)
            d.qvel[m.jnt_dofadr[j]] = axis @ vel

    def restart_clock(self, t0: float = 0.0) -> None:
        """Keep the state, set the plant's time to ``t0`` [s] (a new run from here)."""
        self.t = float(t0)
        self.monitor.clear()

    # ------------------------------------------------------------------ limits
    def limit_violations(self) -> list[dict]:
        """The run's limit violations (see :class:`~forcelab.plants.limits.LimitMonitor`)."""
        return self.monitor.report()

    @property
    def limit_excess(self):
        """``None`` when the last observed state is inside every limit, else the signed
        ``(position, velocity)`` excesses (nq,)."""
        return self.monitor.excess

    @property
    def command_excess(self):
        """``None`` when the last command was inside the effort limits, else ``u − clip(u)``."""
        return self.monitor.command_excess

    def _stiffen_limits(self, h: float) -> None:
        """Joint-limit constraints at MuJoCo's stiffest stable setting for the step ``h``
        (``timeconst = 2 h``, impedance 0.99, as the rigid constraints): the default
        (0.02 s, 0.9–0.95) lets a joint pressed by its effort sink far into its limit."""
        if h == self._limit_h or not self._limited.size:
            return
        m = self.model
        m.jnt_solref[self._limited] = (2.0 * h, 1.0)
        m.jnt_solimp[self._limited, :3] = (RIGID_IMPEDANCE, RIGID_IMPEDANCE, 0.001)
        self._limit_h = h

    # ------------------------------------------------------------------ forces
    def _ee_state(self):
        """End-effector position and velocity in the task frame, and the world Jacobian."""
        d, r = self.data, self.robot
        mujoco.mj_jacSite(self.model, d, self._jac, None, self._site)
        Jw = self._jac[:, : self.nq]
        x = r.R_TW @ (d.site_xpos[self._site] - r.p_WT)
        return x, r.R_TW @ (Jw @ self.v), Jw

    def _link_torque(self, u) -> np.ndarray:
        if self.drive is None:
            return u
        return self.drive.link_torque(self.q, self.v, self._z(), u)

    def _apply(self, u) -> None:
        """Actuation and applied forces for the current instant (held over one step)."""
        d, n = self.data, self.nq
        d.qfrc_applied[:] = 0.0
        if self.drive is None:
            d.ctrl[:] = u
        else:
            tau = self._link_torque(u)
            d.ctrl[:] = u / self.drive.ratio
            d.qfrc_applied[:n] += tau
            d.qfrc_applied[self._rotor_v] -= tau / self.drive.ratio
        if self.disturbance is not None:
            d.qfrc_applied[:n] -= self.disturbance(self.t, n)
        if self._coulomb:                # the wall's friction, at the current velocity
            mujoco.mj_kinematics(self.model, d)
            mujoco.mj_comPos(self.model, d)
            _, xd, Jw = self._ee_state()
            d.qfrc_applied[:n] -= Jw.T @ (self.robot.R_TW.T @ self._friction(xd))
        if self._kind == "applied":      # positions after the last step: refresh first
            mujoco.mj_kinematics(self.model, d)
            mujoco.mj_comPos(self.model, d)
            x, xd, Jw = self._ee_state()
            f = self.environment.force(self.t, x, xd)      # the robot's force on the human
            d.qfrc_applied[:n] -= Jw.T @ (self.robot.R_TW.T @ f)

    def _rows_force(self, keep) -> np.ndarray:
        """Generalized force on the arm's joints of the constraint rows ``keep(efc_type)``."""
        d, n = self.data, self.nq
        rows = np.flatnonzero(keep(d.efc_type))
        if rows.size == 0:
            return np.zeros(n)
        J = d.efc_J.reshape(d.nefc, self.model.nv)[rows, :n]
        return J.T @ d.efc_force[rows]

    def _constraint_force(self) -> np.ndarray:
        """Generalized force of the contact and equality rows on the arm's joints."""
        c = mujoco.mjtConstraint
        return self._rows_force(lambda t: (t != c.mjCNSTR_FRICTION_DOF)
                                & (t != c.mjCNSTR_LIMIT_JOINT))

    def _joint_friction(self) -> np.ndarray:
        """MuJoCo's joint friction torque on the links: damping and dry friction [N m]."""
        if not self._dry:
            return -self.data.qfrc_passive[: self.nq]
        dry = self._rows_force(lambda t: t == mujoco.mjtConstraint.mjCNSTR_FRICTION_DOF)
        return -(self.data.qfrc_passive[: self.nq] + dry)

    def _friction(self, xd, f_wall=None) -> np.ndarray:
        """The calibrated wall's Coulomb friction [N] (task frame, the robot's force on the
        wall) at the tool velocity ``xd``: :func:`~forcelab.environments.wall.coulomb` on the
        normal force of MuJoCo's last solve (``f_wall``, task frame, else read now)."""
        if f_wall is None:
            f_wall = self.robot.R_TW @ _wall_force(self.model, self.data, self._ball, self._f6)
        n = self.environment.normal
        N = float(n @ f_wall)
        if N <= 0.0:
            return np.zeros_like(n)
        return coulomb(self.mu, N, n, xd, self._slip)

    def _contact_force(self) -> np.ndarray:
        """``f_contact``: the force the robot exerts on its environment (model-plant sign)."""
        kind, r = self._kind, self.robot
        if kind == "free":
            return np.zeros(self._force_dim)
        if kind == "applied":
            x, xd, _ = self._ee_state()
            return np.array(self.environment.force(self.t, x, xd), float)
        if kind == "wall":
            f = r.R_TW @ _wall_force(self.model, self.data, self._ball, self._f6)
            if self._coulomb:
                f = f + self._friction(self._ee_state()[1], f)
            return f
        # rigid constraint: −J_φᵀ λ is what the environment applies to the joints
        J = np.atleast_2d(self.environment.jacobian(self.q))
        return -np.linalg.solve(J @ J.T, J @ self._constraint_force())

    # ------------------------------------------------------------------ loop
    def step(self, u: np.ndarray, dt: float, substeps: int = 1) -> None:
        """Advance by ``dt`` [s], the command ``u`` held, in MuJoCo steps of at most
        ``physics_dt`` (default ``dt/substeps``); applied forces are held over each step."""
        if self._effort:
            u = self.monitor.command(self.t, u, self.saturate_effort)
        h = dt / substeps
        n = substeps if self.physics_dt is None else substeps * max(
            1, math.ceil(h / self.physics_dt - 1e-9))
        self.model.opt.timestep = dt / n
        self._stiffen_limits(dt / n)
        for _ in range(n):
            if self._scheduled:
                self._follow_stiffness()
            self._apply(u)
            mujoco.mj_step(self.model, self.data)
            self.t += dt / n

    def observe(self, u: np.ndarray) -> Truth:
        """True signals now, the constraint and contact forces solved under command ``u``
        (clipped where ``saturate_effort``); the state is checked against the limits, and a
        spatial arm's ``quat`` read from the ``ee`` site's frame."""
        if self._scheduled:
            self._follow_stiffness()
        if self.saturate_effort and self._effort:
            u = self.monitor.clip(u)
        self._apply(u)
        mujoco.mj_forward(self.model, self.data)
        x, xd, _ = self._ee_state()
        tau = self._link_torque(u) - self._joint_friction()
        aux = self._z()[: self.nq].copy() if self.drive is not None else np.zeros(0)
        quat = np.zeros(0)
        if self._spatial:
            R_WE = self.data.site_xmat[self._site].reshape(3, 3)
            quat = to_quaternion(self.robot.R_TW @ R_WE)
        q, v = self.q.copy(), self.v.copy()
        self.monitor.observe(self.t, q, v)
        return Truth(self.t, q, v, x, xd, self._contact_force(), tau, aux, quat)
