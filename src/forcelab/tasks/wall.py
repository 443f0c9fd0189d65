"""The planar wall task: press on a compliant wall while sliding along it.

The ``planar-2dof`` arm presses on the wall ``x = offset`` (normal +x) with
``f_d = 1 + sin t`` N while tracking ``y_d = 0.5 sin t`` m along it (Paper A's 2-DOF task,
`du-zhu-soft-sensor-force-position.txt`, §3.1.2; also the baseline controllers' task).
Motion axis: task y (1); force axis: task x (0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forcelab import robots
from forcelab.config import NONNEG, POSITIVE, param, section
from forcelab.environments import SpringWall
from forcelab.faults import Faults
from forcelab.references import Constant, Sine, TrajectoryReference, check_reachable
from forcelab.safety import Safety
from forcelab.sections import (PlantConfig, SensorsConfig, SimConfig, SurfaceNominal,
                               WallConfig, believed_offset)

MOTION_AXES, FORCE_AXES = [1], [0]
#: IK seed: elbow bent, the arm reaching toward +x.
Q_SEED = (-0.5, 1.5)


@dataclass(frozen=True)
class WallTaskConfig:
    force_offset: float = param(1.0, "N", "f_d = offset + amplitude sin(omega t)")
    force_amplitude: float = param(1.0, "N", "")
    force_omega: float = param(1.0, "rad/s", "", check=NONNEG)
    y_amplitude: float = param(0.5, "m", "y_d = amplitude sin(omega t)")
    y_omega: float = param(1.0, "rad/s", "", check=NONNEG)


@dataclass(frozen=True)
class Planar2Config:
    lengths: tuple = param((1.0, 1.0), "m", "link lengths", check=POSITIVE)
    masses: tuple = param((1.0, 1.0), "kg", "link masses (uniform rods)", check=POSITIVE)


@dataclass(frozen=True)
class WallScenarioConfig:
    """Every section of the wall task but the controller's."""

    sim: SimConfig = section(SimConfig)
    robot: Planar2Config = section(Planar2Config)
    environment: WallConfig = section(WallConfig)
    sensors: SensorsConfig = section(SensorsConfig)
    plant: PlantConfig = section(PlantConfig)
    task: WallTaskConfig = section(WallTaskConfig)
    nominal: SurfaceNominal = section(SurfaceNominal)
    faults: Faults = section(Faults)
    safety: Safety = section(Safety)


def wall_task(cfg: WallScenarioConfig, start_gap: float = 0.0):
    """``(robot, wall, reference, q0)``; the arm starts ``start_gap`` [m] in front of the wall.
    The reference holds the wall where the controller believes it is
    (``nominal.surface_offset``); the wall and the start are where they are.

    Raises ``ValueError`` if the reference leaves the workspace within ``sim.duration``.
    """
    robot = robots.get("planar-2dof", lengths=cfg.robot.lengths, masses=cfg.robot.masses)
    e = cfg.environment
    wall = SpringWall((1.0, 0.0), e.offset, e.stiffness, e.damping)
    t = cfg.task
    ref = TrajectoryReference(
        position=[Constant(believed_offset(e.offset, cfg.nominal)),
                  Sine(0.0, t.y_amplitude, t.y_omega)],
        force=[Sine(t.force_offset, t.force_amplitude, t.force_omega), 0.0])
    check_reachable(robot, ref, cfg.sim.duration, q0=np.array(Q_SEED))
    x0 = np.array([e.offset - start_gap, ref(0.0).x[1]])
    return robot, wall, ref, robot.inverse_kinematics(x0, np.array(Q_SEED))
