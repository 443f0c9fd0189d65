"""The robot side of the hardware loop, kept thin: what :func:`forcelab.hardware.run` needs
from a torque-controlled arm, and its implementation on a Franka FR3 through ``pylibfranka``.

A *link* is any object with

- ``read() -> RobotSample``: one state, outside any motion (for the checks before moving);
- ``vendor_model()``: the robot's own dynamics model, an object with ``mass(sample)``
  (7×7) and ``gravity(sample)`` (7,) or ``None`` where the gravity vector is not reported;
- ``start() -> control``: the real-time torque session, an object with
  ``read() -> (RobotSample, period [s])`` (blocks until the robot's next 1 kHz state),
  ``write(tau)`` (the torque command, **without gravity**: the robot adds its own) and
  ``finish()`` (ends the motion; the robot then holds where it is);
- ``close()``.

:class:`FrankaLink` is the FR3's; :class:`forcelab.hardware.fake.PlantLink` drives a
forcelab plant the same way (unit tests, rehearsals). Nothing above this module imports
``pylibfranka``.
"""

from __future__ import annotations

import os
from typing import NamedTuple

import numpy as np


class RobotSample(NamedTuple):
    """One state of the robot (libfranka's ``RobotState``, the fields the loop reads)."""

    time: float              # robot clock [s]
    q: np.ndarray            # (7,) joint angles [rad]
    dq: np.ndarray           # (7,) joint speeds [rad/s]
    tau_J: np.ndarray        # (7,) measured link-side joint torques [N m] (gravity included)
    O_T_EE: np.ndarray       # (4, 4) end-effector pose in the base frame (robot's kinematics)
    O_F_ext: np.ndarray      # (6,) the robot's estimate of the external wrench on it [N, N m]
    success_rate: float      # control_command_success_rate (1: no command lost)
    gravity_vector: np.ndarray   # (3,) the base's gravity acceleration the robot reports


def _pose(flat) -> np.ndarray:
    return np.asarray(flat, float).reshape(4, 4, order="F")       # libfranka: column-major


def _sample(s) -> RobotSample:
    t = s.time
    t = t.to_sec() if hasattr(t, "to_sec") else float(t)
    return RobotSample(t, np.asarray(s.q, float), np.asarray(s.dq, float),
                       np.asarray(s.tau_J, float), _pose(s.O_T_EE),
                       np.asarray(s.O_F_ext_hat_K, float),
                       float(s.control_command_success_rate),
                       np.asarray(getattr(s, "O_ddP_O", (0.0, 0.0, 0.0)), float))


class _FrankaModel:
    """libfranka's model on a sample (it reads the raw state the sample came from)."""

    def __init__(self, model, link):
        self._model, self._link = model, link

    def mass(self, sample) -> np.ndarray:
        return np.asarray(self._model.mass(self._link._raw), float).reshape(7, 7, order="F")

    def gravity(self, sample) -> np.ndarray | None:
        if not np.any(sample.gravity_vector):
            return None          # no gravity vector reported (franky-sim): nothing to compare
        return np.asarray(self._model.gravity(self._link._raw), float)


class _FrankaControl:
    def __init__(self, ctrl, link):
        import pylibfranka

        self._ctrl, self._link, self._Torques = ctrl, link, pylibfranka.Torques

    def read(self):
        state, period = self._ctrl.readOnce()
        self._link._raw = state
        return _sample(state), period.to_sec()

    def write(self, tau) -> None:
        self._ctrl.writeOnce(self._Torques([float(v) for v in tau]))

    def finish(self) -> None:
        done = self._Torques([0.0] * 7)
        done.motion_finished = True
        try:
            self._ctrl.writeOnce(done)
        finally:
            self._ctrl = None     # the motion's handle holds the connection: let it go


class FrankaLink:
    """A Franka FR3 at ``ip`` through ``pylibfranka`` (the ``franka`` extra).

    ``realtime``: ``"enforce"`` (libfranka's default: refuses a kernel without real-time
    scheduling; what a real robot needs, with a PREEMPT_RT kernel) or ``"ignore"`` (any
    kernel: the simulator, a dry run). Raises ``ImportError`` without ``pylibfranka`` and
    libfranka's own exception (``NetworkException``, ...) when it cannot connect.

    libfranka's ``Robot`` puts the calling thread on ``SCHED_FIFO`` at the highest priority
    where it may (under either setting; measured with pylibfranka 0.21.3) and leaves it
    there after the connection ends: :meth:`close` puts back the thread's own scheduling, so
    that what the process does afterwards (a worker pool it forks, whose spinning BLAS
    threads would otherwise never yield) runs as before the robot was connected.
    """

    def __init__(self, ip: str, realtime: str = "enforce"):
        try:
            import pylibfranka
        except ImportError as exc:
            raise ImportError("pylibfranka is not installed: pip install forcelab[franka]") \
                from exc
        if realtime not in ("enforce", "ignore"):
            raise ValueError(f"realtime = {realtime!r}: expected 'enforce' or 'ignore'")
        cfg = (pylibfranka.RealtimeConfig.kEnforce if realtime == "enforce"
               else pylibfranka.RealtimeConfig.kIgnore)
        self.ip = ip
        self._scheduling = _scheduling()
        try:
            self._robot = pylibfranka.Robot(ip, cfg)
        except BaseException:
            _restore(self._scheduling)
            raise
        self._raw = None

    def read(self) -> RobotSample:
        self._raw = self._robot.read_once()
        return _sample(self._raw)

    def vendor_model(self):
        return _FrankaModel(self._robot.load_model(), self)

    def start(self):
        return _FrankaControl(self._robot.start_torque_control(), self)

    def close(self) -> None:
        """Drop the connection (a stop's traceback may outlive this object: it must not
        keep the robot, which serves one client at a time), and put back the thread's
        scheduling."""
        self._robot = self._raw = None
        _restore(self._scheduling)


def _scheduling():
    """The calling thread's scheduling policy and priority (``None`` where the OS has no
    ``sched_getscheduler``)."""
    if not hasattr(os, "sched_getscheduler"):
        return None
    return os.sched_getscheduler(0), os.sched_getparam(0).sched_priority


def _restore(saved) -> None:
    """Put the calling thread back on ``saved`` (:func:`_scheduling`) where it has moved.
    Lowering a thread's own priority is always permitted; a failure leaves it as it is."""
    if saved is None or _scheduling() == saved:
        return
    try:
        os.sched_setscheduler(0, saved[0], os.sched_param(saved[1]))
    except OSError:
        pass
