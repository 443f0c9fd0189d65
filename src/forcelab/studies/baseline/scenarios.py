"""Baseline scenarios: the textbook interaction controllers on the planar wall task.

Task (:mod:`forcelab.tasks.wall`): the ``planar-2dof`` arm presses on a compliant wall
``x = offset`` (normal +x) with ``f_d = 1 + sin t`` N while tracking ``y_d = 0.5 sin t`` m
along the wall, for 10 s. These are the comparison baselines for the papers' methods, on the
same task.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forcelab.config import param, section
from forcelab.controllers import CartesianImpedance, ParallelForcePosition
from forcelab.scenario import Scenario, Setup, index
from forcelab.sections import make_plant, make_sensors
from forcelab.tasks.wall import FORCE_AXES, MOTION_AXES, WallScenarioConfig, wall_task


@dataclass(frozen=True)
class ImpedanceGains:
    stiffness_normal: float = param(100.0, "N/m", "impedance stiffness along the wall normal")
    stiffness_tangent: float = param(2000.0, "N/m", "impedance stiffness along the wall")
    damping_normal: float = param(60.0, "N s/m", "")
    damping_tangent: float = param(90.0, "N s/m", "")


@dataclass(frozen=True)
class ParallelGains:
    kp_normal: float = param(100.0, "N/m", "position gain along the normal")
    kp_tangent: float = param(2000.0, "N/m", "position gain along the wall")
    kd_normal: float = param(60.0, "N s/m", "")
    kd_tangent: float = param(90.0, "N s/m", "")
    kf: float = param(0.5, "", "proportional force gain")
    ki: float = param(30.0, "1/s", "integral force gain")


@dataclass(frozen=True)
class ImpedanceWallConfig(WallScenarioConfig):
    controller: ImpedanceGains = section(ImpedanceGains)


@dataclass(frozen=True)
class ParallelWallConfig(WallScenarioConfig):
    controller: ParallelGains = section(ParallelGains)


def _wall_setup(cfg, plant_kind, controller_fn) -> Setup:
    robot, wall, ref, q0 = wall_task(cfg)
    return Setup(make_plant(plant_kind, robot, wall, cfg.plant),
                 controller_fn(robot, cfg.controller), ref, cfg.sim.duration,
                 cfg.sim.dt_control, cfg.sim.substeps, make_sensors(cfg.sensors), q0=q0,
                 meta={"motion_axes": MOTION_AXES, "force_axes": FORCE_AXES})


def _impedance(robot, g: ImpedanceGains):
    return CartesianImpedance(robot, np.diag([g.stiffness_normal, g.stiffness_tangent]),
                              np.diag([g.damping_normal, g.damping_tangent]))


def _parallel(robot, g: ParallelGains):
    return ParallelForcePosition(robot, np.diag([g.kp_normal, g.kp_tangent]),
                                 np.diag([g.kd_normal, g.kd_tangent]), np.diag([g.kf, 0.0]),
                                 np.diag([g.ki, 0.0]))


SCENARIOS = index(
    Scenario("baseline/impedance-wall",
             "Hogan impedance with force feed-forward, planar-2dof against a wall",
             ImpedanceWallConfig(), lambda c, p: _wall_setup(c, p, _impedance)),
    Scenario("baseline/parallel-force-wall",
             "parallel force/position (PI force + PD position), planar-2dof against a wall",
             ParallelWallConfig(), lambda c, p: _wall_setup(c, p, _parallel)),
)
