"""The model plant: rigid-body arm + transmission + environment + friction and disturbances,
with joint stops at the arm's position limits (``docs/limits.md``)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from forcelab.environments.base import Environment, FreeSpace
from forcelab.environments.wall import SpringWall
from forcelab.plants.friction import JointFriction
from forcelab.plants.joint_stops import STOP_BAND, STOP_DAMPING, STOP_OMEGA_H, JointStops
from forcelab.plants.limits import _EMPTY, LimitMonitor, _flag
from forcelab.plants.parts import STOPS, require
from forcelab.plants.step_check import describe, only_walls, resolve, wall_modes
from forcelab.robots.model import RobotModel
from forcelab.rotations import to_quaternion
from forcelab.signals import Truth
from forcelab.transmissions.rigid import RigidTransmission, Transmission
from forcelab.validation import as_vector, positive

#: The plant, and the stops' constants it re-exports (defined here before the stops were
#: their own module, ``tests/test_limits.py`` imports them from here).
__all__ = ["STOP_BAND", "STOP_DAMPING", "STOP_OMEGA_H", "ModelPlant"]


class ModelPlant:
    """The *true* plant, integrated in fixed RK4 substeps with the command held.

    Dynamics (joint space)::

        M(q) a + C(q, v) v + G(q) + τ_f(v) + d(t) = τ_link + τ_stop − Jᵀ f        (compliant)
        M(q) a + C(q, v) v + G(q) + τ_f(v) + d(t) = τ_link + τ_stop − J_φᵀ λ,  φ(q) = 0

    where ``τ_link`` comes from the transmission (the command itself for a rigid joint), ``f``
    is the force the robot exerts on a compliant environment and ``λ`` the multiplier of a
    rigid constraint (see :mod:`forcelab.environments`).

    **Joint stops** (``enforce_limits``): ``τ_stop`` is a one-sided spring–damper on each
    joint with position limits, acting only while the joint is beyond one: with ``p > 0`` the
    penetration and ``ṗ`` its rate, ``τ_stop = ∓max(0, k p + d ṗ)`` (it only pushes back, so a
    joint leaving its stop is not held). Inside the range it is exactly zero: a run that
    stays inside is bitwise what it was without stops. ``k_i = m_i ω²`` and ``d_i = 2 ζ m_i ω``
    with ``ω = STOP_OMEGA_H / h`` (``h`` the RK4 step), ``ζ = STOP_DAMPING`` and ``m_i = 1 /
    (M⁻¹)_ii`` at the start (``reset``): the inertia joint ``i`` shows with the others free,
    the smallest it can show, so the stop's mode stays at ``ω h ≈ 0.5``, well inside RK4's
    stability region, and the stop is as stiff as the step allows (a joint pressed by its
    full effort ``τ`` settles ``τ/k`` beyond it: 1e-4 to 1e-2 rad for the catalog's arms at
    ``h = 1 ms``, 0.027 on the exoskeleton's light distal joint). Far from every limit the
    step takes its usual path (one scan of the state per step, :meth:`JointStops.scan`).

    **Effort** (``saturate_effort``): the command is clipped to ``±robot.limits.effort``
    where that is finite and > 0 (MuJoCo's ``ctrlrange``). With a harmonic drive the command
    is the output-side torque ``u = δ τ_m``: clipping it bounds the motor torque to
    ``effort/δ``, the link-side equivalent; the flexspline's torque may still exceed it in a
    transient. Off by default: Paper B's config-A runs command up to 511 N m against the arm
    modules' default 200 N m within 2 s, and the golden pins them unsaturated
    (``docs/limits.md``).

    Every violation of a position, velocity or effort limit is recorded whether enforced or
    not (:class:`LimitMonitor`; :meth:`limit_violations`); velocity limits are only logged.

    **Contact and step**: a wall's force (with its Coulomb friction where
    ``SpringWall.friction > 0``: the tangential part of ``f``) enters as ``−Jᵀ f``;
    :meth:`check_step` refuses a step that does not resolve the wall's contact mode (or
    picks the substeps, ``substeps = 0``), :mod:`forcelab.plants.step_check`.

    Parameters
    ----------
    robot : RobotModel
        The arm. ``payload_mass`` is added to *this* model only: controllers keep their own
        nominal model.
    environment : Environment, optional
        Default: free space.
    transmission : Transmission, optional
        Default: rigid joints.
    friction : JointFriction, optional
    disturbance : callable ``(t, nq) -> (nq,)``, optional
    payload_mass : float
        Point mass at the end effector [kg], true plant only.
    enforce_limits : bool
        Joint stops at the position limits (default ``True``).
    saturate_effort : bool
        Clip the command to the declared effort limits (default ``True``; an arm that
        declares none, as the papers' arms, is not clipped).
    stops : JointStops or own, keyword only
        The joint stops part (:data:`~forcelab.plants.parts.STOPS`, checked here; bound to
        this plant, which gives it the arm and ``enforce_limits``). Default: today's,
        ``JointStops()``.
    compiled : bool, keyword only
        Step with the compiled kernels of :mod:`forcelab.plants.serial_chain` where they
        cover the plant (default ``True``): the same equations, equal to rounding (~1e-15),
        about 10× faster. They cover a revolute serial chain with rigid joints or a
        :class:`~forcelab.transmissions.HarmonicDrive` (Paper B's drive), with or without
        joint friction, with or without a :class:`SinusoidalDisturbance`, in free space, on a
        :class:`SpringWall` (with its friction and stiffness schedule), held by a
        :class:`~forcelab.environments.HumanArm` (Paper D's plant) or by one of Paper B's rigid
        constraints (a closed form the kernel has,
        :meth:`~forcelab.environments.HolonomicConstraint.closed_form_of`); anything else
        (another transmission or constraint, another disturbance or environment) and any
        step near a joint limit take the Pinocchio path, as does every step with
        ``compiled=False``. :attr:`compiled` is the kernel's binding or ``None``,
        :attr:`compiled_reason` why not.
    """

    def __init__(self, robot: RobotModel, environment: Environment | None = None,
                 transmission: Transmission | None = None, friction: JointFriction | None = None,
                 disturbance=None, payload_mass: float = 0.0, enforce_limits: bool = True,
                 saturate_effort: bool = True, *, stops=None, compiled: bool = True):
        positive(payload_mass, "payload_mass [kg]", allow_zero=True)
        compiled = _flag(compiled, "compiled")
        self.enforce_limits = _flag(enforce_limits, "enforce_limits")
        self.saturate_effort = _flag(saturate_effort, "saturate_effort")
        self.robot = robot.with_payload(payload_mass)      # always a copy: its own Data
        self.environment = environment if environment is not None else FreeSpace()
        self.environment.check(self.robot)
        self.transmission = transmission or RigidTransmission()
        self.transmission.bind(robot.nq)
        #: No transmission signals (the base class's empty ``aux``): the Truth shares one.
        self._no_aux = type(self.transmission).aux is Transmission.aux
        self.friction = friction if friction is not None and friction.active else None
        self.disturbance = disturbance if disturbance is not None and getattr(
            disturbance, "active", True) else None
        self.nq = robot.nq
        self._constraint = self.environment.kind == "constraint"
        plain = (isinstance(self.transmission, RigidTransmission) and not self._constraint
                 and self.friction is None and self.disturbance is None)
        self._fast = self._wall_derivative if plain else None
        self._fast_stops = self._wall_derivative_stops if plain else self._derivative_stops
        #: The compiled RK4 step (:class:`~forcelab.plants.serial_chain.CompiledChain`) or
        #: ``None``; :attr:`compiled_reason` says why not (``None`` when compiled).
        self.compiled, self.compiled_reason = None, "compiled=False"
        if compiled:
            from forcelab.plants.serial_chain import CompiledChain, unsupported  # numba
            self.compiled_reason = unsupported(self.robot, self.environment, self.transmission,
                                               self.disturbance, self._constraint)
            if self.compiled_reason is None:
                self.compiled = CompiledChain(self.robot, self.environment, self.friction,
                                              self.disturbance, self.transmission)
        self.monitor = LimitMonitor(self.robot)
        #: The joint stops and the per-step limit scan (:mod:`forcelab.plants.joint_stops`).
        self.stops = require(stops if stops is not None else JointStops(), "stops", STOPS)
        self.stops.bind(self)
        self._stops = self.stops.stops      # the enforced ones (empty: the scan only)
        self._watch = self.stops.watch
        self._quiet_y = None               # the state known to be inside every limit
        self._effort = bool(self.monitor.effort)
        self._spatial = self.robot.spatial
        self.t = 0.0
        self.y = np.zeros(2 * self.nq + self.transmission.n_states)

    # ---------------------------------------------------------------- state
    @property
    def q(self) -> np.ndarray:
        return self.y[: self.nq]

    @property
    def v(self) -> np.ndarray:
        return self.y[self.nq: 2 * self.nq]

    def reset(self, q0, v0=None, t0: float = 0.0, tau0=None) -> None:
        """Set the initial state. ``tau0`` pre-loads a compliant transmission statically."""
        q0 = as_vector(q0, self.nq, "initial joint angles q0")
        v0 = np.zeros(self.nq) if v0 is None else as_vector(v0, self.nq, "initial velocity v0")
        if not self.robot.within_limits(q0):
            raise ValueError(f"initial q0 {q0.tolist()} violates the joint limits "
                             f"[{self.robot.limits.lower.tolist()}, {self.robot.limits.upper.tolist()}]")
        tau0 = self.robot.gravity(q0) if tau0 is None else as_vector(tau0, self.nq, "tau0")
        z0 = self.transmission.initial_state(q0, v0, tau0)
        self.y = np.concatenate([q0, v0, z0])
        self.t = float(t0)
        self.stops.restart(q0)                           # stops sized at this start
        self.monitor.clear()

    def restart_clock(self, t0: float = 0.0) -> None:
        """Keep the state, set the plant's time to ``t0`` [s] (a new run from here)."""
        self.t = float(t0)
        self.monitor.clear()

    def retract(self, distance: float) -> None:
        """Move the environment's surface ``distance`` [m] away from the robot (0: back), the
        ``contact_loss`` fault; ``ValueError`` where the environment cannot retract."""
        self.environment.retract(distance)

    # --------------------------------------------------------------- limits
    def limit_violations(self) -> list[dict]:
        """The run's limit violations (see :meth:`LimitMonitor.report`)."""
        return self.monitor.report()

    @property
    def limit_excess(self):
        """``None`` when the last observed state is inside every limit, else the signed
        ``(position, velocity)`` excesses (nq,) [rad, rad/s]."""
        return self.monitor.excess

    @property
    def command_excess(self):
        """``None`` when the last command was inside the effort limits, else ``u − clip(u)``
        (nq,) [N m]."""
        return self.monitor.command_excess

    def check_step(self, dt: float, substeps: int, normal_force=None, q=None) -> int:
        """The RK4 substeps per control period ``dt`` [s] that resolve the wall's contact:
        ``substeps`` when it passes, the fewest that pass when ``substeps == 0``, else
        :class:`~forcelab.plants.step_check.StiffContactError` with the numbers
        (:mod:`forcelab.plants.step_check`: ``|λ|max h ≤ 0.5`` on the contact's modes, from
        this plant's true model at ``q``, default the current state). ``normal_force`` [N]
        (or a callable) sizes a frictional wall's tangential mode. Environments other than a
        :class:`SpringWall` are not checked (``substeps`` as given; 0 is refused there, and
        with a compliant drive, whose modes are not checked)."""
        env = self.environment
        rigid = isinstance(self.transmission, RigidTransmission)
        if not isinstance(env, SpringWall) or not (rigid or substeps):
            return only_walls(substeps, env, rigid)
        modes = wall_modes(self.robot, env, self.q if q is None else q, normal_force)
        softer = "a softer wall (environment.stiffness, environment.damping)"
        if modes.friction_rate:
            softer += " or a larger slip velocity (plant.contact_slip_velocity)"
        return resolve(lambda s: (modes.rate, dt / s, describe(modes, dt / s)), dt, substeps,
                       "the wall's contact on the model plant", stiffest=softer)

    def stop_gains(self, h: float) -> np.ndarray:
        """``(nq, 2)`` stiffness [N m/rad] and damping [N m s/rad] of the joint stops for the
        RK4 step ``h`` [s] (0 where a joint has no stop; :meth:`JointStops.gains`)."""
        return self.stops.gains(h, self.q)

    # ------------------------------------------------------------- dynamics
    def _accel(self, t, q, v, tau_link, stops: bool = False):
        """Joint acceleration and contact force at one instant."""
        rhs = tau_link
        if self.friction is not None:
            rhs = rhs - self.friction(v)
        if self.disturbance is not None:
            rhs = rhs - self.disturbance(t, self.nq)
        if stops:
            s = self.stops.torque(q, v)
            if s is not None:
                rhs = rhs + s
        env = self.environment
        if self._constraint:
            M = self.robot.mass_matrix(q)
            a, lam = env.solve(M, rhs - self.robot.bias(q, v), q, v)
            return a, lam
        x, J = self.robot.kinematics(q)
        f = env.force(t, x, J @ v)
        return self.robot.forward_dynamics(q, v, rhs - J.T @ f), f

    def _wall_derivative(self, t: float, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        """:meth:`derivative` for rigid joints on a compliant environment without friction
        or disturbance (the common case), the same operations in the same order, inlined."""
        n, r = self.nq, self.robot
        q, v = y[:n], y[n:]
        x, J = r.kinematics(q)
        f = self.environment.force(t, x, J @ v)
        return np.concatenate([v, pin.aba(r.model, r.data, q, v, u - J.T @ f)])

    def _wall_derivative_stops(self, t: float, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        """:meth:`_wall_derivative` with the joint stops (a step near a limit)."""
        n, r = self.nq, self.robot
        q, v = y[:n], y[n:]
        x, J = r.kinematics(q)
        f = self.environment.force(t, x, J @ v)
        rhs = u - J.T @ f
        s = self.stops.torque(q, v)
        if s is not None:
            rhs = rhs + s
        return np.concatenate([v, pin.aba(r.model, r.data, q, v, rhs)])

    def derivative(self, t: float, y: np.ndarray, u: np.ndarray,
                   stops: bool = False) -> np.ndarray:
        """``ẏ`` of the full state ``y = [q, v, z]`` under the held command ``u`` (with the
        joint stops where ``stops``; they act on the links, not on the transmission)."""
        n = self.nq
        q, v, z = y[:n], y[n: 2 * n], y[2 * n:]
        tau_link = self.transmission.link_torque(q, v, z, u)
        a, _ = self._accel(t, q, v, tau_link, stops)
        if z.size:
            return np.concatenate([v, a, self.transmission.derivative(q, v, z, u, tau_link)])
        return np.concatenate([v, a])

    def _derivative_stops(self, t: float, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        return self.derivative(t, y, u, True)

    @staticmethod
    def _rk4(f, y, t, u, h, substeps):
        """``substeps`` RK4 steps (the compiled path, ``serial_chain._rk4``, forms the same
        stages in the same order)."""
        for _ in range(substeps):
            k1 = f(t, y, u)
            k2 = f(t + 0.5 * h, y + 0.5 * h * k1, u)
            k3 = f(t + 0.5 * h, y + 0.5 * h * k2, u)
            k4 = f(t + h, y + h * k3, u)
            y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            t += h
        return y, t

    def step(self, u: np.ndarray, dt: float, substeps: int = 1) -> None:
        """Advance by ``dt`` [s] in ``substeps`` RK4 steps, the command ``u`` held (clipped to
        the effort limits where ``saturate_effort``; a command beyond them is recorded).

        The state is scanned once per step (:meth:`JointStops.scan`); a step starting near or beyond
        a limit evaluates the stops at every stage, and a step that ends beyond a limit it
        started far from is redone with them."""
        if self._effort:
            u = self.monitor.command(self.t, u, self.saturate_effort)
        h = dt / substeps
        y0 = self.y
        near = 0 if y0 is self._quiet_y or not self._watch else self.stops.scan(y0, dt)
        if near and self._stops:
            self.stops.size(h, self.q)
            y, t = self._rk4(self._fast_stops, y0, self.t, u, h, substeps)
        elif self.compiled is not None:
            y, t = self.compiled.rk4(y0, self.t, u, h, substeps)
        else:
            y, t = self._rk4(self._fast or self.derivative, y0, self.t, u, h, substeps)
        if self._watch:
            after = self.stops.scan(y, dt)
            if after == 2 and not near and self._stops:   # crossed a limit within the step
                self.stops.size(h, self.q)
                y, t = self._rk4(self._fast_stops, y0, self.t, u, h, substeps)
                after = self.stops.scan(y, dt)
            self._quiet_y = y if after == 0 else None
        self.y, self.t = y, t

    # ------------------------------------------------------------ outputs
    def observe(self, u: np.ndarray) -> Truth:
        """True signals now, with the contact force evaluated under command ``u``.

        For a rigid constraint the multiplier depends on the command; the simulator passes the
        command held over the interval that just ended, so the logged ``f_contact`` is the
        value just before the command changes (what a wrist sensor reads at the sample).
        The state is checked against the limits (a control tick of :class:`LimitMonitor`);
        ``quat`` is the end effector's orientation in the task frame (spatial arms only).
        """
        n = self.nq
        y = self.y.copy()          # the Truth's q and v: views of one copy of the state
        q, v, z = y[:n], y[n: 2 * n], y[2 * n:]
        if self.saturate_effort and self._effort:
            u = self.monitor.clip(u)
        if self.compiled is not None and (not self._constraint or not self._stops
                                          or self.y is self._quiet_y
                                          or self.stops.torque(q, v) is None):
            # one kernel call: the same kinematics, drive and wall law or constraint solve
            # (a constraint's multiplier with a joint beyond its stop: the Pinocchio path)
            x, xd, f, R_TE, tau_link = self.compiled.observe(self.t, self.y, u)
            quat = to_quaternion(R_TE) if self._spatial else _EMPTY
        else:
            x, J = self.robot.kinematics(q)
            quat = _EMPTY
            if self._spatial:     # the kinematics pass has just placed the end-effector frame
                r = self.robot
                quat = to_quaternion(r.R_TW @ r.data.oMf[r.ee_id].rotation)
            xd = J @ v
            tau_link = self.transmission.link_torque(q, v, z, u)
            if self._constraint:  # the multiplier depends on the command: solve the dynamics
                f = self._accel(self.t, q, v, tau_link, bool(self._stops))[1]
            else:
                f = self.environment.force(self.t, x, xd)
            f = np.array(f, dtype=float)   # the kernel's is its own already
        tau_joint = tau_link - (self.friction(v) if self.friction is not None else 0.0)
        return self._truth(q, v, x, xd, f, tau_joint, z, quat)

    def _truth(self, q, v, x, xd, f, tau_joint, z, quat) -> Truth:
        """The tick's :class:`Truth` (``q``, ``v`` and ``f`` the plant's own copies), once
        the state is checked against the limits."""
        if self.y is self._quiet_y:        # the last step's scan found nothing to log
            self.monitor.quiet()
        else:
            self.monitor.observe(self.t, q, v)
        aux = _EMPTY if self._no_aux else self.transmission.aux(q, v, z)
        return Truth(self.t, q, v, x, xd, f, tau_joint, aux, quat)

    def energy(self) -> float:
        """Kinetic plus gravitational potential energy of the links [J]."""
        return self.robot.kinetic_energy(self.q, self.v) + self.robot.potential_energy(self.q)
