"""Baseline scenarios: the textbook interaction controllers on Paper A's 2-DOF arm.

Task: the ``planar-2dof`` arm presses on a compliant wall ``x = offset`` (normal +x) with
``f_d = 1 + sin t`` N while tracking ``y_d = 0.5 sin t`` m along the wall, for 10 s.
These are the comparison baselines for the papers' methods, on the same task.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forcelab import robots
from forcelab.config import param, section
from forcelab.controllers import CartesianImpedance, ParallelForcePosition
from forcelab.environments import SpringWall
from forcelab.references import Constant, Sine, TrajectoryReference, check_reachable
from forcelab.scenarios.common import (PlantConfig, SensorsConfig, SimConfig, WallConfig,
                                       make_plant, make_sensors)
from forcelab.scenarios.registry import Group, Scenario, Setup, register, register_group


@dataclass(frozen=True)
class WallTaskConfig:
    force_offset: float = param(1.0, "N", "f_d = offset + amplitude sin(omega t)")
    force_amplitude: float = param(1.0, "N", "")
    force_omega: float = param(1.0, "rad/s", "")
    y_amplitude: float = param(0.5, "m", "y_d = amplitude sin(omega t)")
    y_omega: float = param(1.0, "rad/s", "")


@dataclass(frozen=True)
class Planar2Config:
    lengths: tuple = param((1.0, 1.0), "m", "link lengths")
    masses: tuple = param((1.0, 1.0), "kg", "link masses (uniform rods)")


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
class WallScenarioConfig:
    """The wall task of the baseline scenarios (and of Paper A's 2-DOF arm): every section but
    the controller gains."""

    sim: SimConfig = section(SimConfig)
    robot: Planar2Config = section(Planar2Config)
    environment: WallConfig = section(WallConfig)
    sensors: SensorsConfig = section(SensorsConfig)
    plant: PlantConfig = section(PlantConfig)
    task: WallTaskConfig = section(WallTaskConfig)


@dataclass(frozen=True)
class ImpedanceWallConfig(WallScenarioConfig):
    controller: ImpedanceGains = section(ImpedanceGains)


@dataclass(frozen=True)
class ParallelWallConfig(WallScenarioConfig):
    controller: ParallelGains = section(ParallelGains)


def _wall_setup(cfg, plant_kind, controller_fn) -> Setup:
    robot = robots.get("planar-2dof", lengths=cfg.robot.lengths, masses=cfg.robot.masses)
    env = SpringWall((1.0, 0.0), cfg.environment.offset, cfg.environment.stiffness,
                     cfg.environment.damping)
    task = cfg.task
    ref = TrajectoryReference(
        position=[Constant(cfg.environment.offset), Sine(0.0, task.y_amplitude, task.y_omega)],
        force=[Sine(task.force_offset, task.force_amplitude, task.force_omega), 0.0])
    check_reachable(robot, ref, cfg.sim.duration)
    q0 = robot.inverse_kinematics(ref(0.0).x, np.array([-0.5, 1.5]))
    return Setup(make_plant(plant_kind, robot, env, cfg.plant), controller_fn(robot, cfg.controller),
                 ref, cfg.sim.duration, cfg.sim.dt_control, cfg.sim.substeps,
                 make_sensors(cfg.sensors), q0=q0, meta={"motion_axes": [1], "force_axes": [0]})


def _impedance(robot, g: ImpedanceGains):
    return CartesianImpedance(robot, np.diag([g.stiffness_normal, g.stiffness_tangent]),
                              np.diag([g.damping_normal, g.damping_tangent]))


def _parallel(robot, g: ParallelGains):
    return ParallelForcePosition(robot, np.diag([g.kp_normal, g.kp_tangent]),
                                 np.diag([g.kd_normal, g.kd_tangent]), np.diag([g.kf, 0.0]),
                                 np.diag([g.ki, 0.0]))


register(Scenario("baseline/impedance-wall",
                  "Hogan impedance with force feed-forward, planar-2dof against a wall",
                  ImpedanceWallConfig(), lambda c, p: _wall_setup(c, p, _impedance)))
register(Scenario("baseline/parallel-force-wall",
                  "parallel force/position (PI force + PD position), planar-2dof against a wall",
                  ParallelWallConfig(), lambda c, p: _wall_setup(c, p, _parallel)))


def _reproduce(out_dir, progress=None) -> str:
    from forcelab.report.runs import run_and_report

    rows = [run_and_report(name, out_dir, progress) for name in
            ("baseline/impedance-wall", "baseline/parallel-force-wall")]
    from forcelab.report.tables import markdown_table, write_table

    header = ["scenario", "IAE pos [m s]", "RMS pos [m]", "IAE force [N s]", "RMS force [N]",
              "chattering [N m/s]", "wall [s]"]
    write_table(out_dir / "baseline_metrics", header, rows)
    return markdown_table(header, rows)


register_group(Group("baseline", "textbook impedance and parallel force control on the wall task",
                     _reproduce))
