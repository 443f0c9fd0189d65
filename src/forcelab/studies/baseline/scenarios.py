"""Baseline scenarios: the textbook interaction controllers on the planar wall task.

Task (:mod:`forcelab.tasks.wall`): the ``planar-2dof`` arm presses on a compliant wall
``x = offset`` (normal +x) with ``f_d = 1 + sin t`` N while tracking ``y_d = 0.5 sin t`` m
along the wall, for 10 s. These are the comparison baselines for the papers' methods, on the
same task.
"""

from __future__ import annotations

from dataclasses import dataclass

from forcelab.config import section
from forcelab.controllers.impedance import CartesianImpedance, ImpedanceGains
from forcelab.controllers.parallel_force import ParallelForceGains, ParallelForcePosition
from forcelab.scenario import Scenario, Setup, index
from forcelab.sections import make_plant, make_sensors, nominal_robot
from forcelab.tasks.wall import FORCE_AXES, MOTION_AXES, WallScenarioConfig, wall_task


@dataclass(frozen=True)
class ImpedanceWallConfig(WallScenarioConfig):
    controller: ImpedanceGains = section(ImpedanceGains)


@dataclass(frozen=True)
class ParallelWallConfig(WallScenarioConfig):
    controller: ParallelForceGains = section(ParallelForceGains)


def _wall_setup(cfg, plant_kind, controller_cls) -> Setup:
    robot, wall, ref, q0 = wall_task(cfg)
    return Setup(make_plant(plant_kind, robot, wall, cfg.plant),
                 controller_cls(nominal_robot(robot, cfg.nominal), cfg.controller), ref,
                 cfg.sim.duration,
                 cfg.sim.dt_control, cfg.sim.substeps, make_sensors(cfg.sensors), q0=q0,
                 meta={"motion_axes": MOTION_AXES, "force_axes": FORCE_AXES})


SCENARIOS = index(
    Scenario("baseline/impedance-wall",
             "Hogan impedance with force feed-forward, planar-2dof against a wall",
             ImpedanceWallConfig(), lambda c, p: _wall_setup(c, p, CartesianImpedance)),
    Scenario("baseline/parallel-force-wall",
             "parallel force/position (PI force + PD position), planar-2dof against a wall",
             ParallelWallConfig(), lambda c, p: _wall_setup(c, p, ParallelForcePosition)),
)
