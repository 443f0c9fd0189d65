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

import numpy as np

from forcelab import robots
from forcelab.config import param, section
from forcelab.controllers.decentralized_hybrid import (DecentralizedHybridRBF,
                                                       DecentralizedHybridRBFImproved,
                                                       HybridGains)
from forcelab.controllers.impedance_fuzzy import (ImpedanceFuzzyForce,
                                                  ImpedanceFuzzyForceImproved,
                                                  ImpedanceGains, OuterLoopGains)
from forcelab.controllers.observer_hybrid import DecentralizedHybridObserver
from forcelab.environments import SpringWall
from forcelab.references import Constant, Cosine, Sine, TrajectoryReference, check_reachable
from forcelab.scenario import Scenario, Setup, index
from forcelab.sections import PlantConfig, SensorsConfig, SimConfig, make_plant, make_sensors
from forcelab.tasks.wall import FORCE_AXES, MOTION_AXES, WallScenarioConfig, wall_task
from forcelab.validation import choice

METHODS = ("method1", "method2", "observer", "method1-improved", "method2-improved")


# ----------------------------------------------------------------------------- config
@dataclass(frozen=True)
class Reconf3Config:
    base_height: float = param(0.5, "m", "vertical base column (shoulder height)")
    yaw_limit: float = param(12.0, "rad", "base-yaw joint limit (the 10 s circle turns 10 rad)")
    lengths: tuple = param((0.8, 0.8), "m", "upper arm and forearm")
    masses: tuple = param((2.0, 1.0, 1.0), "kg", "column, upper arm, forearm")


@dataclass(frozen=True)
class SurfaceConfig:
    offset: float = param(0.0, "m", "surface position along task z (task z = -world z)")
    stiffness: float = param(5000.0, "N/m", "surface stiffness K_e")
    damping: float = param(0.0, "N s/m", "surface damping")


@dataclass(frozen=True)
class CircleTaskConfig:
    force_offset: float = param(1.0, "N", "f_d = offset + amplitude sin(omega t) along z")
    force_amplitude: float = param(1.0, "N", "")
    force_omega: float = param(1.0, "rad/s", "")
    radius: float = param(1.0, "m", "x_d = radius sin(omega t), y_d = radius cos(omega t)")
    omega: float = param(1.0, "rad/s", "")


@dataclass(frozen=True)
class StartConfig:
    start_gap: float = param(0.0, "m", "initial distance in front of the surface (0: on it)")


@dataclass(frozen=True)
class RBFSensorConfig:
    n_hidden: int = param(5, "", "hidden nodes (Appendix I)")
    width: float = param(1.0, "", "initial Gaussian width b_j")
    eta_w: float = param(50.0, "", "eta_j1, Eq. (6-a)")
    eta_c: float = param(0.5, "", "eta_j3, Eq. (6-c)")
    eta_b: float = param(0.5, "", "eta_j4, Eq. (6-d)")


@dataclass(frozen=True)
class FuzzySensorConfig:
    eta: float = param(50.0, "", "eta_j5, Eq. (13-e)")


@dataclass(frozen=True)
class ObserverConfig:
    bandwidth: float = param(400.0, "1/s", "l_i = 1/(a_i M_i0) of Appendix III (= teacher L)")


@dataclass(frozen=True)
class TeacherConfig:
    eta_teacher: float = param(400.0, "1/s", "bandwidth of the supervised soft-sensor term")
    bandwidth: float = param(400.0, "1/s", "momentum-residual bandwidth L")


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


# Each method's own sections, added after the arm's.
@dataclass(frozen=True)
class Method1Sections:
    controller: HybridGains = section(HybridGains)
    soft_sensor: RBFSensorConfig = section(RBFSensorConfig)


@dataclass(frozen=True)
class Method1ImprovedSections(Method1Sections):
    teacher: TeacherConfig = section(TeacherConfig)


@dataclass(frozen=True)
class Method2Sections:
    controller: ImpedanceGains = section(ImpedanceGains)
    outer: OuterLoopGains = section(OuterLoopGains)
    soft_sensor: FuzzySensorConfig = section(FuzzySensorConfig)


@dataclass(frozen=True)
class Method2ImprovedSections(Method2Sections):
    teacher: TeacherConfig = section(TeacherConfig)


@dataclass(frozen=True)
class ObserverSections:
    controller: HybridGains = section(HybridGains)
    observer: ObserverConfig = section(ObserverConfig)


@dataclass(frozen=True)
class Method1Arm2(Method1Sections, Arm2Config):
    """Method 1 on the 2-DOF wall."""


@dataclass(frozen=True)
class Method1ImprovedArm2(Method1ImprovedSections, Arm2Config):
    """Method 1 improved on the 2-DOF wall."""


@dataclass(frozen=True)
class Method2Arm2(Method2Sections, Arm2Config):
    """Method 2 on the 2-DOF wall."""


@dataclass(frozen=True)
class Method2ImprovedArm2(Method2ImprovedSections, Arm2Config):
    """Method 2 improved on the 2-DOF wall."""


@dataclass(frozen=True)
class ObserverArm2(ObserverSections, Arm2Config):
    """The observer baseline on the 2-DOF wall."""


@dataclass(frozen=True)
class Method1Arm3(Method1Sections, Arm3Config):
    """Method 1 on the 3-DOF surface."""


@dataclass(frozen=True)
class Method1ImprovedArm3(Method1ImprovedSections, Arm3Config):
    """Method 1 improved on the 3-DOF surface."""


@dataclass(frozen=True)
class Method2Arm3(Method2Sections, Arm3Config):
    """Method 2 on the 3-DOF surface."""


@dataclass(frozen=True)
class Method2ImprovedArm3(Method2ImprovedSections, Arm3Config):
    """Method 2 improved on the 3-DOF surface."""


@dataclass(frozen=True)
class ObserverArm3(ObserverSections, Arm3Config):
    """The observer baseline on the 3-DOF surface."""


CONFIGS = {
    ("2dof", "method1"): Method1Arm2, ("2dof", "method1-improved"): Method1ImprovedArm2,
    ("2dof", "method2"): Method2Arm2, ("2dof", "method2-improved"): Method2ImprovedArm2,
    ("2dof", "observer"): ObserverArm2,
    ("3dof", "method1"): Method1Arm3, ("3dof", "method1-improved"): Method1ImprovedArm3,
    ("3dof", "method2"): Method2Arm3, ("3dof", "method2-improved"): Method2ImprovedArm3,
    ("3dof", "observer"): ObserverArm3,
}


@dataclass(frozen=True)
class TransitionMethod:
    method: str = param("method1", "", f"controller: one of {', '.join(METHODS)}")


@dataclass(frozen=True)
class TransitionConfig(Arm2Config):
    transition: TransitionMethod = section(TransitionMethod)
    method1: HybridGains = section(HybridGains)
    method2: ImpedanceGains = section(ImpedanceGains)
    outer: OuterLoopGains = section(OuterLoopGains)
    rbf: RBFSensorConfig = section(RBFSensorConfig)
    fuzzy: FuzzySensorConfig = section(FuzzySensorConfig)
    observer: ObserverConfig = section(ObserverConfig)
    teacher: TeacherConfig = section(TeacherConfig)


# ------------------------------------------------------------------------ builders
def _controller(method, robot, force_axes, ctrl, sensor=None, outer=None, observer=None,
                teacher=None):
    if method.startswith("method1"):
        kw = dict(n_hidden=sensor.n_hidden, widths=sensor.width, eta_w=sensor.eta_w,
                  eta_c=sensor.eta_c, eta_b=sensor.eta_b)
        if method == "method1":
            return DecentralizedHybridRBF(robot, force_axes, ctrl, kw)
        return DecentralizedHybridRBFImproved(robot, force_axes, ctrl, kw, teacher.eta_teacher,
                                              teacher.bandwidth)
    if method.startswith("method2"):
        kw = dict(eta=sensor.eta)
        if method == "method2":
            return ImpedanceFuzzyForce(robot, force_axes, ctrl, outer, kw)
        return ImpedanceFuzzyForceImproved(robot, force_axes, ctrl, outer, kw,
                                           teacher.eta_teacher, teacher.bandwidth)
    return DecentralizedHybridObserver(robot, force_axes, ctrl, observer.bandwidth)


def _controller_from(cfg, method, robot, force_axes):
    return _controller(method, robot, force_axes, cfg.controller,
                       getattr(cfg, "soft_sensor", None), getattr(cfg, "outer", None),
                       getattr(cfg, "observer", None), getattr(cfg, "teacher", None))


def _arm2(cfg):
    robot, wall, ref, q0 = wall_task(cfg, cfg.start.start_gap)
    return robot, wall, ref, q0, MOTION_AXES, FORCE_AXES


def _arm3(cfg):
    r = cfg.robot
    robot = robots.get("reconfigurable-3dof", base_height=r.base_height, lengths=r.lengths,
                       masses=r.masses, yaw_limit=r.yaw_limit)
    env = SpringWall((0.0, 0.0, 1.0), cfg.environment.offset, cfg.environment.stiffness,
                     cfg.environment.damping)
    t = cfg.task
    ref = TrajectoryReference(
        position=[Sine(0.0, t.radius, t.omega), Cosine(0.0, t.radius, t.omega),
                  Constant(cfg.environment.offset)],
        force=[0.0, 0.0, Sine(t.force_offset, t.force_amplitude, t.force_omega)])
    # task y = -world y: facing task +y is yaw -pi/2; shoulder up, elbow bent, forearm down
    seed = np.array([-np.pi / 2, -0.33, 1.59])
    check_reachable(robot, ref, cfg.sim.duration, q0=seed)
    x0 = ref(0.0).x - np.array([0.0, 0.0, cfg.start.start_gap])
    q0 = robot.inverse_kinematics(x0, seed)
    return robot, env, ref, q0, [0, 1], [2]


def _setup(cfg, plant_kind, arm, method) -> Setup:
    robot, env, ref, q0, motion, force = arm(cfg)
    ctl = _controller_from(cfg, method, robot, force)
    return Setup(make_plant(plant_kind, robot, env, cfg.plant), ctl, ref, cfg.sim.duration,
                 cfg.sim.dt_control, cfg.sim.substeps, make_sensors(cfg.sensors), q0=q0,
                 meta={"motion_axes": motion, "force_axes": force, "method": method})


def _transition_setup(cfg, plant_kind) -> Setup:
    method = choice(cfg.transition.method, METHODS, "transition method")
    robot, env, ref, q0, motion, force = _arm2(cfg)
    ctl = _controller(method, robot, force, cfg.method2 if method.startswith("method2")
                      else cfg.method1, cfg.fuzzy if method.startswith("method2") else cfg.rbf,
                      cfg.outer, cfg.observer, cfg.teacher)
    return Setup(make_plant(plant_kind, robot, env, cfg.plant), ctl, ref, cfg.sim.duration,
                 cfg.sim.dt_control, cfg.sim.substeps, make_sensors(cfg.sensors), q0=q0,
                 meta={"motion_axes": motion, "force_axes": force, "method": method})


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
