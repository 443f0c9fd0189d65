"""Table-press scenarios on the Panda, the UR5 and the FR3 (:mod:`forcelab.tasks.press`).

One gain setting, given as natural frequency and damping ratio (:class:`ModalGains`), for
every controller and every arm:

- ``<arm>-press/impedance``: :class:`CartesianImpedance` (fixed gains from the setting at the
  start pose, :meth:`ImpedanceGains.from_modal`), no force sensor;
- ``<arm>-press/parallel``: :class:`ParallelForcePosition`, likewise, with the PI force loop
  on the wrist force sensor;
- ``<arm>-press/osc``: :class:`OperationalSpaceControl`, the gains shaped by ``Λ(q)`` at
  every tick, with the same force loop.
"""

from __future__ import annotations

from dataclasses import dataclass

from forcelab.config import section
from forcelab.controllers.impedance import CartesianImpedance, ImpedanceGains
from forcelab.controllers.operational_space import OperationalSpaceControl
from forcelab.controllers.parallel_force import ParallelForceGains, ParallelForcePosition
from forcelab.controllers.task_space import ModalForceGains, ModalGains
from forcelab.scenario import Scenario, Setup, index
from forcelab.sections import make_plant, make_sensors, nominal_robot
from forcelab.tasks.press import ARMS, FORCE_AXES, MOTION_AXES, PressScenarioConfig, press_task


@dataclass(frozen=True)
class PressImpedanceConfig(PressScenarioConfig):
    controller: ModalGains = section(ModalGains)


@dataclass(frozen=True)
class PressForceConfig(PressScenarioConfig):
    controller: ModalForceGains = section(ModalForceGains)


def _impedance(nominal, q0, modal):
    return CartesianImpedance(nominal, ImpedanceGains.from_modal(nominal, q0, modal))


def _parallel(nominal, q0, modal):
    return ParallelForcePosition(nominal, ParallelForceGains.from_modal(nominal, q0, modal))


def _osc(nominal, q0, modal):
    return OperationalSpaceControl(nominal, modal)


def _setup(arm, make, cfg, plant_kind) -> Setup:
    robot, table, ref, q0 = press_task(arm, cfg)
    nominal = nominal_robot(robot, cfg.nominal)     # told the arm without the tool it carries
    true = (robot.with_payload(cfg.sensors.tool_mass, (0.0, 0.0, cfg.sensors.tool_com))
            if cfg.sensors.tool_mass else robot)
    return Setup(make_plant(plant_kind, true, table, cfg.plant), make(nominal, q0,
                                                                        cfg.controller),
                 ref, cfg.sim.duration, cfg.sim.dt_control, cfg.sim.substeps,
                 make_sensors(cfg.sensors), q0=q0,
                 meta={"motion_axes": MOTION_AXES, "force_axes": FORCE_AXES, "arm": arm})


_CONTROLLERS = (
    ("impedance", "Cartesian impedance, full pose + null-space posture, no force sensor",
     PressImpedanceConfig, _impedance),
    ("parallel", "parallel force/position (PI force + full-pose PD)", PressForceConfig,
     _parallel),
    ("osc", "operational-space control shaped by Λ(q), with the PI force loop",
     PressForceConfig, _osc),
)

SCENARIOS = index(*(
    Scenario(f"{arm}-press/{key}", f"{summary}: {arm} presses a table at 10 N while sliding",
             config(), lambda c, p, _a=arm, _m=make: _setup(_a, _m, c, p))
    for arm in ARMS for key, summary, config, make in _CONTROLLERS))
