"""Paper A scenarios (Du & Zhu, `du-zhu-soft-sensor-force-position.txt`, §3.1.2, §3.2.3, §3.3).

2-DOF (Fig. 2a): the ``planar-2dof`` arm presses on a compliant wall ``x = 1.2`` m (normal
+x) with ``f_d = 1 + sin t`` N along X and tracks ``y_d = 0.5 sin t`` m along Y, 10 s.
3-DOF (Fig. 2b): the ``reconfigurable-3dof`` arm presses on a horizontal compliant surface
(world ``z = 0``, i.e. task ``z = 0``; the task z axis points down into it) with
``f_d = 1 + sin t`` N along Z and tracks the circle ``x_d = sin t``, ``y_d = cos t``. The
circle of radius 1 m on the floor is 1.118 m from the shoulder (reach 1.6 m): reachable with
the default 0.5 m column, checked at build time.

Every scenario starts at rest on the surface (``transition-2dof``: ``start_gap`` in front of
it), logs the true ``f_contact`` and the estimate ``f_est``, and grades on true signals.
Wall stiffness, masses, lengths and every gain are chosen (the paper gives none); they are
listed by ``forcelab describe du-zhu/<name>`` and in ``docs/du-zhu.md``.
"""

from __future__ import annotations

from dataclasses import dataclass


from forcelab.config import NONNEG, param, section
from forcelab.controllers.decentralized_hybrid import (DecentralizedHybridRBF,
                                                       DecentralizedHybridRBFImproved,
                                                       HybridRBFGains, HybridRBFImprovedGains)
from forcelab.controllers.impedance_fuzzy import (ImpedanceFuzzyForce,
                                                  ImpedanceFuzzyForceImproved,
                                                  ImpedanceFuzzyGains,
                                                  ImpedanceFuzzyImprovedGains)
from forcelab.controllers.observer_hybrid import DecentralizedHybridObserver, HybridObserverGains
from forcelab.faults import Faults
from forcelab.references import Sine
from forcelab.safety import Safety
from forcelab.scenario import Scenario, Setup, index
from forcelab.sections import (PlantConfig, SensorsConfig, SimConfig, SurfaceNominal,
                               make_plant, make_sensors, nominal_robot)
from forcelab.tasks.surface import FORCE_AXES as SURFACE_FORCE_AXES
from forcelab.tasks.surface import MOTION_AXES as SURFACE_MOTION_AXES
from forcelab.tasks.surface import Reconf3Config, SurfaceConfig, surface_task
from forcelab.tasks.wall import FORCE_AXES, MOTION_AXES, WallScenarioConfig, wall_task
from forcelab.validation import choice

METHODS = ("method1", "method2", "observer", "method1-improved", "method2-improved")


# ----------------------------------------------------------------------------- config
@dataclass(frozen=True)
class CircleTaskConfig:
    force_offset: float = param(1.0, "N", "f_d = offset + amplitude sin(omega t) along z")
    force_amplitude: float = param(1.0, "N", "")
    force_omega: float = param(1.0, "rad/s", "", check=NONNEG)
    radius: float = param(1.0, "m", "x_d = radius sin(omega t), y_d = radius cos(omega t)",
                          check=NONNEG)
    omega: float = param(1.0, "rad/s", "", check=NONNEG)


@dataclass(frozen=True)
class StartConfig:
    start_gap: float = param(0.0, "m", "initial distance in front of the surface (0: on it)",
                             check=NONNEG)


@dataclass(frozen=True)
class Arm2Config(WallScenarioConfig):
    """The baseline wall task (same arm, wall and references), plus the start gap."""

    start: StartConfig = section(StartConfig)


@dataclass(frozen=True)
class Arm3Config:
    sim: SimConfig = section(SimConfig)
    robot: Reconf3Config = section(Reconf3Config)
    environment: SurfaceConfig = section(SurfaceConfig)
    sensors: SensorsConfig = section(SensorsConfig)
    plant: PlantConfig = section(PlantConfig)
    task: CircleTaskConfig = section(CircleTaskConfig)
    start: StartConfig = section(StartConfig)
    nominal: SurfaceNominal = section(SurfaceNominal)
    faults: Faults = section(Faults)
    safety: Safety = section(Safety)


# The arm's sections, then the method's gains as its `controller` section.
@dataclass(frozen=True)
class Method1Arm2(Arm2Config):
    controller: HybridRBFGains = section(HybridRBFGains)


@dataclass(frozen=True)
class Method1ImprovedArm2(Arm2Config):
    controller: HybridRBFImprovedGains = section(HybridRBFImprovedGains)


@dataclass(frozen=True)
class Method2Arm2(Arm2Config):
    controller: ImpedanceFuzzyGains = section(ImpedanceFuzzyGains)


@dataclass(frozen=True)
class Method2ImprovedArm2(Arm2Config):
    controller: ImpedanceFuzzyImprovedGains = section(ImpedanceFuzzyImprovedGains)


@dataclass(frozen=True)
class ObserverArm2(Arm2Config):
    controller: HybridObserverGains = section(HybridObserverGains)


@dataclass(frozen=True)
class Method1Arm3(Arm3Config):
    controller: HybridRBFGains = section(HybridRBFGains)


@dataclass(frozen=True)
class Method1ImprovedArm3(Arm3Config):
    controller: HybridRBFImprovedGains = section(HybridRBFImprovedGains)


@dataclass(frozen=True)
class Method2Arm3(Arm3Config):
    controller: ImpedanceFuzzyGains = section(ImpedanceFuzzyGains)


@dataclass(frozen=True)
class Method2ImprovedArm3(Arm3Config):
    controller: ImpedanceFuzzyImprovedGains = section(ImpedanceFuzzyImprovedGains)


@dataclass(frozen=True)
class ObserverArm3(Arm3Config):
    controller: HybridObserverGains = section(HybridObserverGains)


CONFIGS = {
    ("2dof", "method1"): Method1Arm2, ("2dof", "method1-improved"): Method1ImprovedArm2,
    ("2dof", "method2"): Method2Arm2, ("2dof", "method2-improved"): Method2ImprovedArm2,
    ("2dof", "observer"): ObserverArm2,
    ("3dof", "method1"): Method1Arm3, ("3dof", "method1-improved"): Method1ImprovedArm3,
    ("3dof", "method2"): Method2Arm3, ("3dof", "method2-improved"): Method2ImprovedArm3,
    ("3dof", "observer"): ObserverArm3,
}

#: Each method's controller class (its gains dataclass is the `controller` section).
CONTROLLERS = {
    "method1": DecentralizedHybridRBF, "method1-improved": DecentralizedHybridRBFImproved,
    "method2": ImpedanceFuzzyForce, "method2-improved": ImpedanceFuzzyForceImproved,
    "observer": DecentralizedHybridObserver,
}


@dataclass(frozen=True)
class TransitionMethod:
    method: str = param("method1", "", f"controller: one of {', '.join(METHODS)}")


@dataclass(frozen=True)
class TransitionConfig(Arm2Config):
    """One section per method (its gains); ``transition.method`` picks the one that runs."""

    transition: TransitionMethod = section(TransitionMethod)
    method1: HybridRBFGains = section(HybridRBFGains)
    method1_improved: HybridRBFImprovedGains = section(HybridRBFImprovedGains)
    method2: ImpedanceFuzzyGains = section(ImpedanceFuzzyGains)
    method2_improved: ImpedanceFuzzyImprovedGains = section(ImpedanceFuzzyImprovedGains)
    observer: HybridObserverGains = section(HybridObserverGains)


# ------------------------------------------------------------------------ builders
def _arm2(cfg):
    robot, wall, ref, q0 = wall_task(cfg, cfg.start.start_gap)
    return robot, wall, ref, q0, MOTION_AXES, FORCE_AXES


def _arm3(cfg):
    t = cfg.task
    robot, env, ref, q0 = surface_task(
        cfg, Sine(t.force_offset, t.force_amplitude, t.force_omega), cfg.start.start_gap)
    return robot, env, ref, q0, SURFACE_MOTION_AXES, SURFACE_FORCE_AXES


def _setup(cfg, plant_kind, arm, method, gains=None) -> Setup:
    robot, env, ref, q0, motion, force = arm(cfg)
    ctl = CONTROLLERS[method](nominal_robot(robot, cfg.nominal),
                              cfg.controller if gains is None else gains, force_axes=force)
    return Setup(make_plant(plant_kind, robot, env, cfg.plant), ctl, ref, cfg.sim.duration,
                 cfg.sim.dt_control, cfg.sim.substeps, make_sensors(cfg.sensors), q0=q0,
                 meta={"motion_axes": motion, "force_axes": force, "method": method})


def _transition_setup(cfg, plant_kind) -> Setup:
    method = choice(cfg.transition.method, METHODS, "transition method")
    return _setup(cfg, plant_kind, _arm2, method, getattr(cfg, method.replace("-", "_")))


_SUMMARY = {
    "method1": "Method 1: decentralized hybrid force/position, adaptive-RBF force soft sensor",
    "method2": "Method 2: impedance inner / fuzzy-prediction force outer loop, fuzzy soft sensor",
    "observer": "baseline [15]: Method 1's structure driven by the joint-torque observer",
    "method1-improved": "Method 1 with the soft sensor also taught by the momentum residual",
    "method2-improved": "Method 2 with the soft sensor also taught by the momentum residual",
}
_ARMS = {"2dof": (_arm2, "planar-2dof vs a compliant wall"),
         "3dof": (_arm3, "reconfigurable-3dof on a compliant surface")}


def scenario_name(method: str, arm: str) -> str:
    head, _, tail = method.partition("-")
    return f"du-zhu/{head}-{arm}" + (f"-{tail}" if tail else "")


SCENARIOS = index(
    *(Scenario(scenario_name(method, arm_key), f"{_SUMMARY[method]}; {what}",
               CONFIGS[(arm_key, method)](), lambda c, p, a=arm, m=method: _setup(c, p, a, m))
      for arm_key, (arm, what) in _ARMS.items() for method in METHODS),
    Scenario("du-zhu/transition-2dof",
             "free space to contact: planar-2dof starts 5 cm in front of the wall "
             "(transition.method picks the controller)",
             TransitionConfig(start=StartConfig(start_gap=0.05)), _transition_setup),
)
