"""The per-tick records exchanged between plant, sensors, controller and simulator.

They are ``NamedTuple``s of numpy arrays: cheap to build on the hot path, immutable, and
self-describing. Frames and units: joint vectors in rad, rad/s, N m; task vectors in the
robot's task frame, m, m/s, N.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Truth(NamedTuple):
    """The plant's true state and signals at one instant (never shown to a controller)."""

    t: float
    q: np.ndarray          # (nq,) link-side joint angles [rad]
    v: np.ndarray          # (nq,) joint velocities [rad/s]
    x: np.ndarray          # (k,) end-effector position, task frame [m]
    xd: np.ndarray         # (k,) end-effector velocity, task frame [m/s]
    f_contact: np.ndarray  # (m,) force the robot exerts on the environment [N]
    tau_joint: np.ndarray  # (nq,) torque transmitted to the links [N m]
    aux: np.ndarray        # transmission signals, e.g. motor-side angles; empty if rigid
    #: End-effector orientation in the task frame, unit quaternion (w, x, y, z), for a
    #: spatial task (``task_dim == 3``); empty for a planar one.
    quat: np.ndarray = np.zeros(0)


class Measurement(NamedTuple):
    """What the sensors report to the controller at one control tick."""

    t: float
    q: np.ndarray          # encoders [rad]
    v: np.ndarray          # velocity estimate [rad/s]
    tau_joint: np.ndarray  # joint-torque sensors [N m]
    f: np.ndarray          # wrist force/torque sensor, task frame [N]
    aux: np.ndarray        # transmission-side encoders (e.g. motor angles) [rad]
    #: Channels (``forcelab.sensors.CHANNELS`` names) whose sample this tick is a held one:
    #: the driver got nothing or a non-finite value (only when faults are injected).
    stale: tuple = ()


class Reference(NamedTuple):
    """Desired signals at one instant. Fields a task does not use are ``None``."""

    x: np.ndarray | None = None     # task position [m]
    xd: np.ndarray | None = None    # task velocity [m/s]
    xdd: np.ndarray | None = None   # task acceleration [m/s^2]
    f: np.ndarray | None = None     # desired contact force, same frame as f_contact [N]
    q: np.ndarray | None = None     # joint position [rad]
    qd: np.ndarray | None = None
    qdd: np.ndarray | None = None
    fd: np.ndarray | None = None    # desired force rate, same frame as f [N/s]
    fdd: np.ndarray | None = None   # its derivative, same frame as f [N/s^2]
    R: np.ndarray | None = None     # end-effector orientation, task frame (3, 3) rotation
