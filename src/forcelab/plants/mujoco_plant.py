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

This module steps and observes; the jobs that are not stepping are parts the plant is given:
the MJCF of the arm in its scene (:mod:`forcelab.plants.mujoco_scene`, built from the
parts), and, passed in by the caller or else today's built by :func:`mujoco_parts` from the
plant's other arguments, the wall's contact law (``contact=``,
:mod:`forcelab.plants.mujoco_contact`), the harmonic drive's rotors (``rotors=``,
:mod:`forcelab.plants.mujoco_drive`) and a force applied at the end effector (``applied=``,
:mod:`forcelab.plants.mujoco_applied`: the force of an environment MuJoCo has no model of,
or a user's own). Each part's interface, what the plant calls on it and when, is in
:mod:`forcelab.plants.parts`; a part without it is refused at construction. Their public
names are re-exported here.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from forcelab.environments.base import Environment, FreeSpace
from forcelab.environments.wall import SLIP_VELOCITY, SpringWall, coulomb
from forcelab.plants.friction import JointFriction
from forcelab.plants.limits import LimitMonitor, _flag
from forcelab.plants.mujoco_applied import AppliedForce
from forcelab.plants.mujoco_contact import (ARM_TIMECONST, EE_RADIUS, NATIVE_DAMPRATIO,
                                            NATIVE_FRICTION, NATIVE_SOLIMP, NATIVE_TIMECONST,
                                            TOOL_RADIUS, WALL_IMPEDANCE, CalibratedContact,
                                            NativeContact, contact_solref, fitted_stiffness,
                                            native_timeconst, press_curve, wall_force)
from forcelab.plants.mujoco_drive import RotorCoupling
from forcelab.plants.mujoco_scene import (CARRIAGE_MASS, RIGID_IMPEDANCE, environment_kind,
                                          scene_mjcf)
from forcelab.plants.parts import APPLIED, CONTACT, ROTORS, require
from forcelab.plants.step_check import describe, only_walls, resolve, wall_modes
from forcelab.robots.model import RobotModel
from forcelab.rotations import to_quaternion
from forcelab.signals import Truth
from forcelab.transmissions.harmonic_drive import HarmonicDrive
from forcelab.transmissions.rigid import RigidTransmission, Transmission
from forcelab.validation import as_vector, positive

#: MuJoCo's constraint types as plain ints: an array compared with the enum itself costs
#: about 10 µs (the enum is converted element by element), with its int well under 1 µs.
_FRICTION_DOF = int(mujoco.mjtConstraint.mjCNSTR_FRICTION_DOF)
_LIMIT_JOINT = int(mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT)

#: The plant, and the names of its parts it re-exports (they were defined here before the
#: split by job; ``sections.make_plant`` and the tests import them from this module).
__all__ = ["ARM_TIMECONST", "CARRIAGE_MASS", "EE_RADIUS", "NATIVE_DAMPRATIO", "NATIVE_FRICTION",
           "NATIVE_SOLIMP", "NATIVE_TIMECONST", "RIGID_IMPEDANCE", "TOOL_RADIUS",
           "WALL_IMPEDANCE", "AppliedForce", "CalibratedContact", "MujocoPlant",
           "NativeContact", "RotorCoupling", "contact_solref", "fitted_stiffness",
           "mujoco_parts", "native_timeconst", "press_curve"]


def mujoco_parts(robot: RobotModel, environment: Environment | None = None,
                 transmission: Transmission | None = None,
                 native: NativeContact | None = None) -> dict:
    """Today's parts of a :class:`MujocoPlant` on ``robot`` in ``environment``, by the
    plant's keyword: ``contact`` (``native``, else the :class:`CalibratedContact`),
    ``rotors`` (a :class:`RotorCoupling` of a :class:`HarmonicDrive` ``transmission``, else
    ``None``) and ``applied`` (an :class:`AppliedForce` of an environment MuJoCo has no
    model of, else ``None``). What the plant builds for each part it is not given; a user
    who changes one part takes these, replaces it and passes them all."""
    env = environment if environment is not None else FreeSpace()
    drive = transmission if isinstance(transmission, HarmonicDrive) else None
    return {"contact": native if native is not None else CalibratedContact(),
            "rotors": RotorCoupling(drive, robot.nq) if drive is not None else None,
            "applied": AppliedForce(env) if environment_kind(env) == "applied" else None}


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
        The same as ``contact=native``.

    The parts (keyword only; each not given is :func:`mujoco_parts`'s, built from the
    arguments above; interfaces in :mod:`forcelab.plants.parts`, checked here):

    contact : CalibratedContact or NativeContact or own, optional
        The wall's contact law (:data:`~forcelab.plants.parts.CONTACT`). A contact other
        than a :class:`NativeContact` is checked by :meth:`check_step` as the calibrated
        spring on the arm's effective mass.
    rotors : RotorCoupling or own, optional
        A drive's rotors (:data:`~forcelab.plants.parts.ROTORS`); its ``drive`` is the
        plant's transmission (``transmission`` may be left out, or must be that drive).
    applied : AppliedForce or own, optional
        A force applied every physics step (:data:`~forcelab.plants.parts.APPLIED`): where
        the environment is one MuJoCo has no model of, it replaces the environment's force
        (and needs ``force(t)``, reported as ``Truth.f_contact``); elsewhere it is a load
        added to the scene (a push), not a contact force.
    """

    def __init__(self, robot: RobotModel, environment: Environment | None = None,
                 transmission: Transmission | None = None, friction: JointFriction | None = None,
                 disturbance=None, payload_mass: float = 0.0, contact_friction: float = 0.0,
                 physics_dt: float | None = None, enforce_limits: bool = True,
                 saturate_effort: bool = True, native: NativeContact | None = None, *,
                 contact=None, rotors=None, applied=None):
        positive(payload_mass, "payload_mass [kg]", allow_zero=True)
        self.enforce_limits = _flag(enforce_limits, "enforce_limits")
        self.saturate_effort = _flag(saturate_effort, "saturate_effort")
        self.robot = robot.with_payload(payload_mass)
        self.environment = environment if environment is not None else FreeSpace()
        self.environment.check(self.robot)
        if native is not None and contact is not None:
            raise ValueError("MujocoPlant: give the contact law as native= or contact=, not both")
        if rotors is not None:
            require(rotors, "rotors", ROTORS)
            if transmission is not None and transmission is not rotors.drive:
                raise ValueError(f"MujocoPlant: rotors= couples its own drive "
                                 f"{type(rotors.drive).__name__}; transmission= "
                                 f"{type(transmission).__name__} is another (leave it out)")
            transmission = rotors.drive
        self.transmission = transmission or RigidTransmission()
        self.transmission.bind(robot.nq)
        self.drive = self.transmission if isinstance(self.transmission, HarmonicDrive) else None
        if rotors is not None:
            self.drive = rotors.drive
        elif not isinstance(self.transmission, (RigidTransmission, HarmonicDrive)):
            raise ValueError(f"the MuJoCo plant models rigid joints and harmonic drives, not "
                             f"{type(self.transmission).__name__}")
        built = mujoco_parts(self.robot, self.environment, self.transmission, native)
        #: The wall's contact law (:data:`~forcelab.plants.parts.CONTACT`).
        self.contact = require(contact if contact is not None else built["contact"],
                               "contact", CONTACT)
        native = self.contact if isinstance(self.contact, NativeContact) else None
        self.friction = friction if friction is not None and friction.active else None
        self.disturbance = disturbance if disturbance is not None and getattr(
            disturbance, "active", True) else None
        self.mu = positive(contact_friction, "contact_friction coefficient", allow_zero=True)
        if not self.mu and isinstance(self.environment, SpringWall):
            self.mu = self.environment.friction
        self._slip = getattr(self.environment, "slip_velocity", SLIP_VELOCITY)
        self.native = native
        own_mu = getattr(self.contact, "friction", None)   # MuJoCo's own: None, frictionless
        if own_mu is not None:
            self.mu = own_mu
        self._radius = self.contact.tool_radius(self.robot.name)
        default_dt = 1e-4 if self.drive is not None else None
        self.physics_dt = (default_dt if physics_dt is None
                           else positive(physics_dt, "MuJoCo physics_dt [s]"))
        self.nq = robot.nq
        self.monitor = LimitMonitor(self.robot)
        self._effort = bool(self.monitor.effort)
        self._spatial = self.robot.spatial
        self._kind = environment_kind(self.environment)
        #: The calibrated wall's friction is applied by the plant (MuJoCo's contact: none).
        self._coulomb = self._kind == "wall" and own_mu is None and self.mu > 0
        self._mj_mu = self.mu if own_mu is not None else 0.0     # MuJoCo's own friction
        #: The harmonic drive's rotor joints (``None``: rigid joints).
        self.rotors = rotors if rotors is not None else built["rotors"]
        bound = self.monitor.effort_bound if self.saturate_effort else np.full(self.nq, np.inf)
        self.model = mujoco.MjModel.from_xml_string(scene_mjcf(
            self.robot, self.environment, self._kind, radius=self._radius, mu=self._mj_mu,
            rigid_dt=self.contact.rigid_dt(self.physics_dt),
            effort_bound=bound, rotors=self.rotors, friction=self.friction,
            enforce_limits=self.enforce_limits, timestep=1e-3))
        self.contact.prepare(self.model)
        self._set_contact_stiffness()
        #: A wall whose stiffness follows a schedule is recalibrated as it steps.
        self._scheduled = bool(getattr(self.environment, "stiffness_steps", ()))
        self.data = mujoco.MjData(self.model)
        self._applied_data = None
        m = self.model
        if self.rotors is not None:
            self.rotors.bind(m)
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
        #: The force applied at the end effector every physics step: a compliant environment
        #: MuJoCo has no model of, or a user's own part (``None``: none).
        self.applied = applied if applied is not None else built["applied"]
        if self.applied is not None:
            require(self.applied, "applied",
                    APPLIED + (("force",) if self._kind == "applied" else ()))
            self.applied.bind(self)
        #: An applied part's optional ``prepare(times)``: told a tick's physics-step times
        #: before they are stepped (``None``: it has none).
        self._prepare = getattr(self.applied, "prepare", None)

    # ------------------------------------------------------------------ model
    @property
    def identifies_contact(self) -> bool:
        """Whether the controller is told this plant's :meth:`identified_stiffness` (the
        native contact of a wall)."""
        return self.native is not None and self._kind == "wall"

    def _set_contact_stiffness(self, stiffness: float | None = None):
        """The contact part's law on the wall at ``stiffness`` [N/m] (default: the wall's own,
        at build time): the calibrated direct solref
        (:func:`~forcelab.plants.mujoco_contact.calibrate_wall`) or the native contact's
        stated law (:func:`~forcelab.plants.mujoco_contact.set_native`)."""
        if self._kind != "wall":
            return
        env = self.environment
        k = env.stiffness if stiffness is None else stiffness
        self._stiffness_now = k
        self.contact.set_stiffness(self.model, env, k)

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
        return self.rotors.state(self.data)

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
            self.rotors.set_state(self.data, q0, v0, tau0)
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
    def ee_state(self):
        """End-effector position and velocity in the task frame, and the world Jacobian
        ``(x, ẋ, J_w)``, from MuJoCo's current kinematics (what an applied part reads)."""
        d, r = self.data, self.robot
        mujoco.mj_jacSite(self.model, d, self._jac, None, self._site)
        Jw = self._jac[:, : self.nq]
        x = r.R_TW @ (d.site_xpos[self._site] - r.p_WT)
        return x, r.R_TW @ (Jw @ self.v), Jw

    def _link_torque(self, u) -> np.ndarray:
        if self.drive is None:
            return u
        return self.rotors.link_torque(self.data, u)

    def _apply(self, u) -> None:
        """Actuation and applied forces for the current instant (held over one step)."""
        d, n = self.data, self.nq
        if d is not self._applied_data:  # MjData's arrays never move: the view, kept
            self._applied_data, self._qfrc_applied = d, d.qfrc_applied
        self._qfrc_applied.fill(0.0)
        if self.drive is None:
            d.ctrl[:] = u
        else:
            self.rotors.apply(d, u)
        if self.disturbance is not None:
            d.qfrc_applied[:n] -= self.disturbance(self.t, n)
        if self._coulomb:                # the wall's friction, at the current velocity
            mujoco.mj_kinematics(self.model, d)
            mujoco.mj_comPos(self.model, d)
            _, xd, Jw = self.ee_state()
            d.qfrc_applied[:n] -= Jw.T @ (self.robot.R_TW.T @ self._friction(xd))
        if self.applied is not None:     # positions after the last step: refreshed first
            self.applied.apply(self.model, d, self.t)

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
        return self._rows_force(lambda t: (t != _FRICTION_DOF) & (t != _LIMIT_JOINT))

    def _joint_friction(self) -> np.ndarray:
        """MuJoCo's joint friction torque on the links: damping and dry friction [N m]."""
        if not self._dry:
            return -self.data.qfrc_passive[: self.nq]
        dry = self._rows_force(lambda t: t == _FRICTION_DOF)
        return -(self.data.qfrc_passive[: self.nq] + dry)

    def _friction(self, xd, f_wall=None) -> np.ndarray:
        """The calibrated wall's Coulomb friction [N] (task frame, the robot's force on the
        wall) at the tool velocity ``xd``: :func:`~forcelab.environments.wall.coulomb` on the
        normal force of MuJoCo's last solve (``f_wall``, task frame, else read now)."""
        if f_wall is None:
            f_wall = self.robot.R_TW @ wall_force(self.model, self.data, self._ball, self._f6)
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
            return self.applied.force(self.t)
        if kind == "wall":
            f = r.R_TW @ wall_force(self.model, self.data, self._ball, self._f6)
            if self._coulomb:
                f = f + self._friction(self.ee_state()[1], f)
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
        if self._prepare is not None:    # the applied environment's time-only side, at once
            times, t = [], self.t
            for _ in range(n):           # the clock's own float steps, as below
                times.append(t)
                t += dt / n
            self._prepare(times)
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
        x, xd, _ = self.ee_state()
        tau = self._link_torque(u) - self._joint_friction()
        aux = self._z()[: self.nq].copy() if self.drive is not None else np.zeros(0)
        quat = np.zeros(0)
        if self._spatial:
            R_WE = self.data.site_xmat[self._site].reshape(3, 3)
            quat = to_quaternion(self.robot.R_TW @ R_WE)
        q, v = self.q.copy(), self.v.copy()
        self.monitor.observe(self.t, q, v)
        return Truth(self.t, q, v, x, xd, self._contact_force(), tau, aux, quat)
