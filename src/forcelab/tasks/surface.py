"""The surface-circle task: trace a circle on a compliant plane at a constant force.

Paper A's 3-DOF geometry (`du-zhu-soft-sensor-force-position.txt`, Fig. 2b; the
``du-zhu/*-3dof`` scenarios): the ``reconfigurable-3dof`` arm (base yaw, shoulder, elbow on
a 0.5 m column) presses on the horizontal compliant surface world ``z = 0`` (task ``z = 0``,
the task z axis points down into it) with a constant ``f_d = 2`` N along task z while its
tool traces ``x_d = r sin ωt``, ``y_d = r cos ωt`` (r = 1 m, ω = 1 rad/s). It starts at rest
on the surface at the circle's first point. Motion axes: task x, y (0, 1); force axis: z (2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forcelab import robots
from forcelab.config import NONNEG, POSITIVE, param, section
from forcelab.environments import SpringWall
from forcelab.faults import Faults
from forcelab.references import Constant, Cosine, Sine, TrajectoryReference, check_reachable
from forcelab.safety import Safety
from forcelab.sections import (PlantConfig, SensorsConfig, SimConfig, SurfaceNominal,
                               believed_offset)

MOTION_AXES, FORCE_AXES = [0, 1], [2]
#: IK seed: facing task +y (yaw −π/2), shoulder up, elbow bent, forearm down.
Q_SEED = (-np.pi / 2, -0.33, 1.59)


@dataclass(frozen=True)
class Reconf3Config:
    base_height: float = param(0.5, "m", "vertical base column (shoulder height)", check=NONNEG)
    yaw_limit: float = param(12.0, "rad", "base-yaw joint limit (the 10 s circle turns 10 rad)",
                             check=POSITIVE)
    lengths: tuple = param((0.8, 0.8), "m", "upper arm and forearm", check=POSITIVE)
    masses: tuple = param((2.0, 1.0, 1.0), "kg", "column, upper arm, forearm", check=POSITIVE)


@dataclass(frozen=True)
class SurfaceConfig:
    offset: float = param(0.0, "m", "surface position along task z (task z = -world z)")
    stiffness: float = param(5000.0, "N/m", "surface stiffness K_e", check=POSITIVE)
    damping: float = param(0.0, "N s/m", "surface damping", check=NONNEG)


@dataclass(frozen=True)
class SurfaceCircleTaskConfig:
    force: float = param(2.0, "N", "constant normal force f_d along task z", check=POSITIVE)
    radius: float = param(1.0, "m", "x_d = radius sin(omega t), y_d = radius cos(omega t)",
                          check=NONNEG)
    omega: float = param(1.0, "rad/s", "", check=NONNEG)


@dataclass(frozen=True)
class SurfaceScenarioConfig:
    """Every section of the surface-circle task but the controller's."""

    sim: SimConfig = section(SimConfig)
    robot: Reconf3Config = section(Reconf3Config)
    environment: SurfaceConfig = section(SurfaceConfig)
    sensors: SensorsConfig = section(SensorsConfig)
    plant: PlantConfig = section(PlantConfig)
    task: SurfaceCircleTaskConfig = section(SurfaceCircleTaskConfig)
    nominal: SurfaceNominal = section(SurfaceNominal)
    faults: Faults = section(Faults)
    safety: Safety = section(Safety)


def surface_task(cfg, force=None, start_gap: float = 0.0):
    """``(robot, surface, reference, q0)`` of the circle on the surface; the desired normal
    force is the signal ``force`` (default: ``cfg.task.force``, constant) and the arm starts
    ``start_gap`` [m] above the surface. ``cfg`` needs the ``robot``, ``environment``,
    ``task`` (``radius``, ``omega``) and ``sim`` sections (Paper A's 3-DOF scenarios share
    it with their own force profile). ``ValueError`` if the circle leaves the workspace
    within ``sim.duration``."""
    r = cfg.robot
    robot = robots.get("reconfigurable-3dof", base_height=r.base_height, lengths=r.lengths,
                       masses=r.masses, yaw_limit=r.yaw_limit)
    e, t = cfg.environment, cfg.task
    surface = SpringWall((0.0, 0.0, 1.0), e.offset, e.stiffness, e.damping)
    ref = TrajectoryReference(
        position=[Sine(0.0, t.radius, t.omega), Cosine(0.0, t.radius, t.omega),
                  Constant(believed_offset(e.offset, cfg.nominal))],
        force=[0.0, 0.0, t.force if force is None else force])
    seed = np.array(Q_SEED)
    check_reachable(robot, ref, cfg.sim.duration, q0=seed)
    x0 = np.array(ref(0.0).x, dtype=float)
    x0[2] = e.offset - start_gap   # the true surface: the reference holds the believed one
    return robot, surface, ref, robot.inverse_kinematics(x0, seed)
