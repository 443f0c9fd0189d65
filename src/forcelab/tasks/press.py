"""The table press on a real arm: press a compliant table at 10 N while sliding along it.

A Panda or a UR5 (``example-robot-data``) or an FR3 (``franka_description``,
:mod:`forcelab.robots.franka`) starts in its tool-down ``READY`` pose with the tool point on the
table's surface. It presses down with ``f_d = 10`` N (the force it exerts on the
table points along −z) while sliding ``0.1`` m back and forth along world x
(``x_d = x₀ + 0.05 sin(ω t)``), holding its start orientation (``ref.R``) and, on the Panda,
its elbow posture in the null space (the Panda's and the FR3's). Motion axes: task x, y (0, 1); force axis: z (2).

The table is a Kelvin–Voigt plane (:class:`~forcelab.environments.SpringWall`), 20 kN/m: a
padded bench top or a compliant fixture, soft enough for a Jacobian-transpose law without
a force sensor to hold the force within ten per cent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from forcelab import robots
from forcelab.config import NONNEG, POSITIVE, param, section
from forcelab.environments import SpringWall
from forcelab.faults import Faults
from forcelab.metrics import rms
from forcelab.references import Constant, Sine, TrajectoryReference
from forcelab.robots.example_robots import READY
from forcelab.rotations import angle_between, quaternion_angles
from forcelab.safety import Safety
from forcelab.sections import PlantConfig, SimConfig, SurfaceNominal, WristSensorsConfig

MOTION_AXES, FORCE_AXES = [0, 1], [2]
#: The arms this task runs on.
ARMS = ("panda", "ur5", "fr3")


@dataclass(frozen=True)
class PressSimConfig(SimConfig):
    duration: float = param(10.0, "s", "simulated time", check=POSITIVE)


@dataclass(frozen=True)
class TableConfig:
    stiffness: float = param(2.0e4, "N/m", "table stiffness K_e", check=POSITIVE)
    damping: float = param(50.0, "N s/m", "table damping", check=NONNEG)
    gap: float = param(0.0, "m", "height of the tool point above the table at the start "
                       "(0: touching)")


@dataclass(frozen=True)
class PressTaskConfig:
    force: float = param(10.0, "N", "normal force to hold (pressing down)", check=POSITIVE)
    stroke: float = param(0.1, "m", "back-and-forth sliding stroke along x (peak to peak)",
                          check=NONNEG)
    period: float = param(4.0, "s", "period of the sliding motion", check=POSITIVE)


@dataclass(frozen=True)
class PressScenarioConfig:
    """Every section of the press task but the controller's."""

    sim: PressSimConfig = section(PressSimConfig)
    environment: TableConfig = section(TableConfig)
    sensors: WristSensorsConfig = section(WristSensorsConfig)
    plant: PlantConfig = section(PlantConfig)
    task: PressTaskConfig = section(PressTaskConfig)
    nominal: SurfaceNominal = section(SurfaceNominal)
    faults: Faults = section(Faults)
    safety: Safety = section(Safety)


def press_task(arm: str, cfg: PressScenarioConfig):
    """``(robot, table, reference, q0)`` of the press task on ``arm`` (``"panda"``/``"ur5"``/``"fr3"``)."""
    robot = robots.get(arm)
    q0 = np.array(READY[arm])
    x0, R0, _ = robot.pose(q0)
    e, t = cfg.environment, cfg.task
    surface = x0[2] - e.gap
    table = SpringWall.from_point_normal((x0[0], x0[1], surface), (0.0, 0.0, 1.0),
                                         e.stiffness, e.damping)
    ref = TrajectoryReference(
        position=[Sine(x0[0], 0.5 * t.stroke, 2.0 * math.pi / t.period), Constant(x0[1]),
                  Constant(surface - cfg.nominal.surface_offset)],   # pushing along −z
        force=[0.0, 0.0, -t.force], orientation=R0)
    return robot, table, ref, q0


def press_metrics(result, robot, window: float = 1.0) -> dict:
    """The press task's success measures, from the run's true signals.

    ``robot`` is the *true* arm (for its joint limits and its Jacobian's null space):

    - ``force_mean``, ``force_min``, ``force_max`` [N]: the normal force the tool exerts on
      the table over the last ``window`` seconds (``−f_contact_z``);
    - ``force_error_pct`` [%]: the largest deviation from ``f_d`` there, in per cent;
    - ``orientation_drift_deg`` [°]: the largest angle of the tool from its start
      orientation over the whole run (from the plant's ``quat`` signal where it has one,
      else from ``q`` through the true kinematics);
    - ``joint_margin`` [rad] and ``joint_margin_joint``: the smallest distance of any joint
      from its nearer limit over the run, and which joint;
    - ``null_space_speed`` [rad/s]: the largest joint speed in the Jacobian's null space,
      ``‖(I − J⁺J) q̇‖``, over the last ``window`` (zero for an arm with no spare joint):
      whether the self-motion has come to rest;
    - ``rms_slide`` [m]: the RMS position error along the sliding axis over the run.
    """
    t = result.t
    last = t >= t[-1] - window
    f = -result.f_contact[:, 2]
    f_d = -result.f_des[last, 2]
    quat = result.signals.get("quat")
    if quat is not None and quat.size:
        drift = quaternion_angles(quat)
    else:
        R0 = robot.pose(result.q[0])[1]
        drift = np.array([angle_between(R0, robot.pose(q)[1]) for q in result.q[::10]])
    lim = robot.limits
    margins = np.minimum(result.q - lim.lower, lim.upper - result.q).min(axis=0)
    null = 0.0
    for q, v in zip(result.q[last][::50], result.v[last][::50]):
        J = robot.pose(q)[2]
        null = max(null, float(np.linalg.norm(v - np.linalg.pinv(J) @ (J @ v))))
    return {"force_mean": float(f[last].mean()), "force_min": float(f[last].min()),
            "force_max": float(f[last].max()),
            "force_error_pct": float(100 * np.max(np.abs(f[last] - f_d) / np.abs(f_d))),
            "orientation_drift_deg": float(np.degrees(drift.max())),
            "joint_margin": float(margins.min()), "joint_margin_joint": int(margins.argmin()),
            "null_space_speed": null,
            "rms_slide": rms(result.x[:, 0] - result.x_des[:, 0])}
