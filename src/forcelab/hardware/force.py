"""Where the hardware loop's force measurement comes from (``Measurement.f``, the force the
robot exerts on the environment, base frame, [N]).

- ``"robot"``: the robot's own estimate of the external wrench, ``O_F_ext_hat_K`` (libfranka:
  the wrench the environment exerts on the robot's stiffness frame, base-frame axes), turned
  into the force the robot exerts: ``f = ROBOT_WRENCH_SIGN · O_F_ext[:3]``. Zero on franky-sim,
  which does not simulate the estimate;
- ``"ft"``: an external F/T sensor, a callable ``sample -> (3,)`` force the robot exerts, base
  frame (its driver, bias and frame are the caller's);
- ``"observer"``: forcelab's generalized-momentum observer
  (:class:`~forcelab.estimators.MomentumObserver`, De Luca & Mattone 2003) on the *nominal*
  model, fed the measured ``q, q̇`` and the full command (gravity included: the robot adds
  the gravity forcelab removes, so their sum is the controller's ``τ``). The only source
  that works on the simulator, and the sensorless route forcelab's estimation benchmark
  grades. On a 7-joint arm the task Jacobian is 3×7: ``τ̂_c`` is mapped to the force whose
  ``Jᵀ f`` fits it in least squares, ``f = (J Jᵀ)⁻¹ J τ̂_c``, instead of the square
  ``J⁻ᵀ τ̂_c`` of :class:`~forcelab.estimators.contact_observer.ContactTorqueObserver`.
  It reads joint friction and any model error as contact force;
- ``"none"``: zeros (a controller that reads no force).
"""

from __future__ import annotations

import numpy as np

from forcelab.estimators.momentum_observer import MomentumObserver
from forcelab.validation import positive_vector

SOURCES = ("robot", "ft", "observer", "none")
#: ``O_F_ext_hat_K`` is the wrench *on* the robot; forcelab's ``f`` is the force it exerts.
ROBOT_WRENCH_SIGN = -1.0


class RedundantMomentumObserver(MomentumObserver):
    """:class:`MomentumObserver`'s law unchanged, for an arm with more joints than task rows:
    the task force is the least-squares fit ``(J Jᵀ)⁻¹ J τ̂_c`` (module docstring)."""

    def __init__(self, robot, bandwidth=20.0):     # the square-Jacobian check does not apply
        self.robot = robot
        self._tau = np.zeros(robot.nq)
        self.ready = False
        self.L = positive_vector(bandwidth, robot.nq, "momentum observer bandwidth L [1/s]")
        self.reset()

    def _to_task(self, q, J=None) -> np.ndarray:
        J = self.robot.jacobian(q) if J is None else J
        self.f_est = np.linalg.solve(J @ J.T, J @ self.tau_c)
        return self.f_est


class ForceSource:
    """The force measurement of one run from ``source`` (:data:`SOURCES`) on the nominal
    ``robot``; ``ft`` for ``"ft"``; ``bandwidth`` [1/s] the observer's."""

    def __init__(self, source: str, robot, ft=None, bandwidth: float = 30.0):
        if source not in SOURCES:
            raise ValueError(f"force source {source!r}: expected one of {list(SOURCES)}")
        if source == "ft" and not callable(ft):
            raise ValueError("force source 'ft' needs ft=, a callable sample -> (3,) force [N]")
        self.source, self.ft, self.robot = source, ft, robot
        self.observer = RedundantMomentumObserver(robot, bandwidth) if source == "observer" \
            else None
        self._zero = np.zeros(robot.task_dim)

    def reset(self) -> None:
        if self.observer is not None:
            self.observer.reset()

    def read(self, sample, dt: float) -> np.ndarray:
        """The force at this tick (the observer's from the command :meth:`record` last gave)."""
        if self.source == "robot":
            return ROBOT_WRENCH_SIGN * sample.O_F_ext[:3]
        if self.source == "ft":
            return np.asarray(self.ft(sample), float)
        if self.source == "observer":
            return self.observer.observe(sample.q, sample.dq, dt).copy()
        return self._zero

    def record(self, tau) -> None:
        """The full command (gravity included) applied over the next period."""
        if self.observer is not None:
            self.observer.record(tau)
