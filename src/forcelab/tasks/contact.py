"""Two variants of the planar wall task (:mod:`forcelab.tasks.wall`) for the comparison.

- **free space to contact**: the ``planar-2dof`` arm starts ``start.start_gap`` (5 cm) in
  front of the wall ``x = offset`` (normal +x), at rest, and is asked to settle at a constant
  ``f_d = 5`` N while holding ``y_d = 0``: the impact and the settling of the force loop.
- **stiffness step**: the wall-slide task (``f_d = 1 + sin t`` N, ``y_d = 0.5 sin t`` m)
  on a wall whose stiffness jumps ``step.factor`` (10×) at ``step.fraction`` of the run
  (:class:`~forcelab.environments.SpringWall`'s ``stiffness_steps``): the robustness of a
  force loop to an environment it was not tuned for.

Motion axis: task y (1); force axis: task x (0), as the wall task.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from forcelab.config import NONNEG, POSITIVE, UNIT_OPEN, param, section
from forcelab.environments import SpringWall
from forcelab.sections import SimConfig
from forcelab.tasks.wall import (FORCE_AXES, MOTION_AXES, WallScenarioConfig, WallTaskConfig,
                                 wall_task)

__all__ = ["FORCE_AXES", "MOTION_AXES", "StartConfig", "ContactTaskConfig", "ContactSimConfig",
           "StiffnessStepConfig", "FreeToContactScenarioConfig", "StiffnessStepScenarioConfig",
           "free_to_contact_task", "stiffness_step_task"]


@dataclass(frozen=True)
class StartConfig:
    start_gap: float = param(0.0, "m", "initial distance in front of the wall (0: on it)",
                             check=NONNEG)


@dataclass(frozen=True)
class ContactTaskConfig(WallTaskConfig):
    force_offset: float = param(5.0, "N", "f_d = offset + amplitude sin(omega t)")
    force_amplitude: float = param(0.0, "N", "")
    y_amplitude: float = param(0.0, "m", "y_d = amplitude sin(omega t) (0: hold y = 0)")


@dataclass(frozen=True)
class ContactSimConfig(SimConfig):
    duration: float = param(5.0, "s", "simulated time", check=POSITIVE)


@dataclass(frozen=True)
class FreeToContactScenarioConfig(WallScenarioConfig):
    """The wall task's sections with a constant 5 N target, starting 5 cm away."""

    sim: ContactSimConfig = section(ContactSimConfig)
    task: ContactTaskConfig = section(ContactTaskConfig)
    start: StartConfig = field(default_factory=lambda: StartConfig(start_gap=0.05))


@dataclass(frozen=True)
class StiffnessStepConfig:
    fraction: float = param(0.5, "", "the step comes at this fraction of sim.duration",
                            check=UNIT_OPEN)
    factor: float = param(10.0, "", "K_e after the step / K_e before", check=POSITIVE)


@dataclass(frozen=True)
class StiffnessStepScenarioConfig(WallScenarioConfig):
    """The wall task's sections with the stiffness step."""

    start: StartConfig = section(StartConfig)
    step: StiffnessStepConfig = section(StiffnessStepConfig)


def free_to_contact_task(cfg: FreeToContactScenarioConfig):
    """``(robot, wall, reference, q0)``: the wall task, ``start.start_gap`` in front of it."""
    return wall_task(cfg, cfg.start.start_gap)


def step_time(cfg: StiffnessStepScenarioConfig) -> float:
    """When the wall's stiffness jumps [s]."""
    return cfg.step.fraction * cfg.sim.duration


def stiffness_step_task(cfg: StiffnessStepScenarioConfig):
    """``(robot, wall, reference, q0)``: the wall task on a wall whose ``K_e`` becomes
    ``step.factor × environment.stiffness`` at :func:`step_time`."""
    robot, wall, ref, q0 = wall_task(cfg, cfg.start.start_gap)
    e = cfg.environment
    wall = SpringWall(wall.normal, wall.offset, e.stiffness, e.damping,
                      stiffness_steps=((step_time(cfg), e.stiffness * cfg.step.factor),))
    return robot, wall, ref, q0
