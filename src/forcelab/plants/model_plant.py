"""The model plant: rigid-body arm + transmission + environment + friction and disturbances."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from forcelab.environments.base import Environment, FreeSpace
from forcelab.plants.friction import JointFriction
from forcelab.robots.model import RobotModel
from forcelab.signals import Truth
from forcelab.transmissions.rigid import RigidTransmission, Transmission
from forcelab.validation import as_vector, positive


class ModelPlant:
    """The *true* plant, integrated in fixed RK4 substeps with the command held.

    Dynamics (joint space)::

        M(q) a + C(q, v) v + G(q) + τ_f(v) + d(t) = τ_link − Jᵀ f        (compliant)
        M(q) a + C(q, v) v + G(q) + τ_f(v) + d(t) = τ_link − J_φᵀ λ,  φ(q) = 0  (constraint)

    where ``τ_link`` comes from the transmission (the command itself for a rigid joint), ``f``
    is the force the robot exerts on a compliant environment and ``λ`` the multiplier of a
    rigid constraint (see :mod:`forcelab.environments`).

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
    """

    def __init__(self, robot: RobotModel, environment: Environment | None = None,
                 transmission: Transmission | None = None, friction: JointFriction | None = None,
                 disturbance=None, payload_mass: float = 0.0):
        positive(payload_mass, "payload_mass [kg]", allow_zero=True)
        self.robot = robot.with_payload(payload_mass)      # always a copy: its own Data
        self.environment = environment if environment is not None else FreeSpace()
        self.environment.check(self.robot)
        self.transmission = transmission or RigidTransmission()
        self.transmission.bind(robot.nq)
        self.friction = friction if friction is not None and friction.active else None
        self.disturbance = disturbance if disturbance is not None and getattr(
            disturbance, "active", True) else None
        self.nq = robot.nq
        self._constraint = self.environment.kind == "constraint"
        plain = (isinstance(self.transmission, RigidTransmission) and not self._constraint
                 and self.friction is None and self.disturbance is None)
        self._fast = self._wall_derivative if plain else None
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

    def restart_clock(self, t0: float = 0.0) -> None:
        """Keep the state, set the plant's time to ``t0`` [s] (a new run from here)."""
        self.t = float(t0)

    def retract(self, distance: float) -> None:
        """Move the environment's surface ``distance`` [m] away from the robot (0: back), the
        ``contact_loss`` fault; ``ValueError`` where the environment cannot retract."""
        self.environment.retract(distance)

    # ------------------------------------------------------------- dynamics
    def _accel(self, t, q, v, tau_link):
        """Joint acceleration and contact force at one instant."""
        rhs = tau_link
        if self.friction is not None:
            rhs = rhs - self.friction(v)
        if self.disturbance is not None:
            rhs = rhs - self.disturbance(t, self.nq)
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

    def derivative(self, t: float, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``ẏ`` of the full state ``y = [q, v, z]`` under the held command ``u``."""
        n = self.nq
        q, v, z = y[:n], y[n: 2 * n], y[2 * n:]
        tau_link = self.transmission.link_torque(q, v, z, u)
        a, _ = self._accel(t, q, v, tau_link)
        if z.size:
            return np.concatenate([v, a, self.transmission.derivative(q, v, z, u, tau_link)])
        return np.concatenate([v, a])

    def step(self, u: np.ndarray, dt: float, substeps: int = 1) -> None:
        """Advance by ``dt`` [s] in ``substeps`` RK4 steps, the command ``u`` held."""
        h = dt / substeps
        y, t = self.y, self.t
        f = self._fast or self.derivative
        for _ in range(substeps):
            k1 = f(t, y, u)
            k2 = f(t + 0.5 * h, y + 0.5 * h * k1, u)
            k3 = f(t + 0.5 * h, y + 0.5 * h * k2, u)
            k4 = f(t + h, y + h * k3, u)
            y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            t += h
        self.y, self.t = y, t

    # ------------------------------------------------------------ outputs
    def observe(self, u: np.ndarray) -> Truth:
        """True signals now, with the contact force evaluated under command ``u``.

        For a rigid constraint the multiplier depends on the command; the simulator passes the
        command held over the interval that just ended, so the logged ``f_contact`` is the
        value just before the command changes (what a wrist sensor reads at the sample).
        """
        n = self.nq
        q, v, z = self.y[:n], self.y[n: 2 * n], self.y[2 * n:]
        x, J = self.robot.kinematics(q)
        xd = J @ v
        tau_link = self.transmission.link_torque(q, v, z, u)
        if self._constraint:  # the multiplier depends on the command: solve the dynamics
            f = self._accel(self.t, q, v, tau_link)[1]
        else:
            f = self.environment.force(self.t, x, xd)
        tau_joint = tau_link - (self.friction(v) if self.friction is not None else 0.0)
        return Truth(self.t, q.copy(), v.copy(), x, xd, np.array(f, dtype=float), tau_joint,
                     self.transmission.aux(q, v, z))

    def energy(self) -> float:
        """Kinetic plus gravitational potential energy of the links [J]."""
        return self.robot.kinetic_energy(self.q, self.v) + self.robot.potential_energy(self.q)
