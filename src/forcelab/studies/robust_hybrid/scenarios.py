"""Paper C scenarios: robust hybrid motion/force control of the vertical two-link arm (§V).

`robust-hybrid-motion-force.txt`, §V: point masses ``m1 = 4``, ``m2 = 2`` kg on unit links,
wall of stiffness ``K_e = 1000`` N/m (placed at ``x_e = 1.0`` m, our choice), ``S =
diag(0, 1)`` (x force-controlled, y motion-controlled), ``x_cd2 = 0.5 + 0.2 cos(πt/2)`` m,
``F_cd1 = 1 + 0.5 cos(πt/2)`` N, ``θ₀ = [3, 0.00375, 1, 0.00125]`` against the true
``[4, 0.004, 2, 0.002]``, target dynamics ``(1, 10, 25)`` and ``(1, 10, 250)``, ``λ = 30``.

- ``robust-hybrid/sign``: Eq. (4.13), ``sign`` robust term (``controller.variant = "sign"``).
- ``robust-hybrid/sat``: Eq. (4.21), ``sat(·/ε)`` (``controller.variant = "sat"``).
- ``robust-hybrid/rotated-wall``: the sat law on a wall tilted by 30° (constant ``R ≠ I``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from forcelab import robots
from forcelab.config import NONNEG, POSITIVE, param, section
from forcelab.controllers.robust_hybrid import (
    ComplianceFrame,
    HybridTask,
    PointMass2LinkRegressor,
    RobustHybridGains,
    RobustHybridMotionForce,
)
from forcelab.environments import SpringWall
from forcelab.faults import Faults
from forcelab.references import Cosine
from forcelab.safety import Safety
from forcelab.scenario import Scenario, Setup, index
from forcelab.sections import (
    ContactNominal,
    PlantConfig,
    SensorsConfig,
    SimConfig,
    WallConfig,
    believed_offset,
    link_errors,
    make_plant,
    make_sensors,
    measured_stiffness,
    told_stiffness,
)


@dataclass(frozen=True)
class RHSimConfig(SimConfig):
    duration: float = param(12.0, "s", "simulated time (three periods of the references)",
                            check=POSITIVE)
    dt_control: float = param(1e-3, "s", "control period (command held in between)", check=POSITIVE)
    substeps: int = param(2, "", "RK4 plant steps per control period")


@dataclass(frozen=True)
class ArmConfig:
    masses: tuple = param((4.0, 2.0), "kg", "TRUE point masses m1 (elbow), m2 (tip)",
                          check=POSITIVE)
    lengths: tuple = param((1.0, 1.0), "m", "link lengths (known to the controller)",
                           check=POSITIVE)


@dataclass(frozen=True)
class RHWallConfig(WallConfig):
    offset: float = param(1.0, "m", "wall position x_e along its normal")
    stiffness: float = param(1000.0, "N/m", "TRUE wall stiffness K_e", check=POSITIVE)
    damping: float = param(0.0, "N s/m", "wall damping (0: the paper's static spring)",
                           check=NONNEG)
    angle: float = param(0.0, "deg", "wall normal's angle from +x (R = rotation by it)")


@dataclass(frozen=True)
class RHTaskConfig:
    y_offset: float = param(0.5, "m", "x_cd2 = offset + amplitude cos(omega t)")
    y_amplitude: float = param(0.2, "m", "")
    y_omega: float = param(math.pi / 2, "rad/s", "", check=NONNEG)
    force_offset: float = param(1.0, "N", "F_cd1 = offset + amplitude cos(omega t)")
    force_amplitude: float = param(0.5, "N", "")
    force_omega: float = param(math.pi / 2, "rad/s", "", check=NONNEG)
    initial_motion_error: float = param(0.02, "m", "x_cd2(0) − x_c2(0) (chosen)")
    initial_penetration: float = param(0.0, "m", "x_c1(0) − x_e: 0 = touching, no force")
    transient: float = param(2.0, "s", "errors after this are 'after the transient'", check=NONNEG)
    final_window: float = param(4.0, "s", "final window (one reference period) for max errors",
                                check=POSITIVE)


@dataclass(frozen=True)
class RHNominal(ContactNominal):
    """Paper C's controller is told θ₀ = [m̂1, m̂1/k̂_e, m̂2, m̂2/k̂_e]: the masses of the
    ``controller.theta0`` section × ``mass_scale``, and ``k̂_e = stiffness_scale ×
    environment.stiffness`` (k̂_e / true K_e, as in every other study). The default 0.8 is
    §V's own model error: θ₀'s 800 N/m against the true 1000 N/m."""

    mass_scale: float = param(1.0, "", "θ₀'s masses m1, m2 × this (1: the paper's θ₀)",
                              check=POSITIVE)
    stiffness_scale: float = param(0.8, "", "k̂_e the controller is told / true K_e (0.8: "
                                   "§V's 800 N/m against 1000)", check=POSITIVE)


@dataclass(frozen=True)
class RobustHybridConfig:
    sim: RHSimConfig = section(RHSimConfig)
    robot: ArmConfig = section(ArmConfig)
    environment: RHWallConfig = section(RHWallConfig)
    sensors: SensorsConfig = section(SensorsConfig)
    plant: PlantConfig = section(PlantConfig)
    task: RHTaskConfig = section(RHTaskConfig)
    controller: RobustHybridGains = section(RobustHybridGains)
    nominal: RHNominal = section(RHNominal)
    faults: Faults = section(Faults)
    safety: Safety = section(Safety)


def make_task(cfg, frame=None) -> HybridTask:
    """The §V task in the compliance frame (rotated by ``environment.angle`` by default)."""
    tk, env = cfg.task, cfg.environment
    frame = frame or ComplianceFrame(math.radians(env.angle))
    return HybridTask(frame,
                      position=[0.0, Cosine(tk.y_offset, tk.y_amplitude, tk.y_omega)],
                      force=[Cosine(tk.force_offset, tk.force_amplitude, tk.force_omega), 0.0],
                      selection=[0.0, 1.0],
                      surface=[believed_offset(env.offset, cfg.nominal), 0.0],
                      stiffness=env.stiffness)


def told_theta0(theta0, nominal, stiffness: float, measured: float | None = None) -> tuple:
    """``θ₀ = [m̂1, m̂1/k̂_e, m̂2, m̂2/k̂_e]`` (§III's parameter vector) that the controller is
    told: the masses of ``theta0`` with the ``nominal`` section's per-link factors
    (:func:`~forcelab.sections.link_errors`, ``mass_scale`` included) and ``k̂_e`` =
    :func:`~forcelab.sections.told_stiffness` of the true ``stiffness`` (the ``measured``
    one where a press measured it)."""
    masses = np.asarray(theta0, dtype=float)[0::2] * link_errors(nominal, 2)[0]
    k_hat = told_stiffness(stiffness, nominal, measured)
    return tuple(np.column_stack([masses, masses / k_hat]).ravel())


def make_controller(cfg, task, measured: float | None = None) -> RobustHybridMotionForce:
    """The controller of ``cfg.controller`` (variant included) for ``task``'s frame and ``S``;
    its nominal model is the regressor with the known link lengths and ``θ₀ = [m̂1, m̂1/k̂_e,
    m̂2, m̂2/k̂_e]`` of the ``nominal`` section (:class:`RHNominal`; the ``m/k̂_e`` entries of
    ``controller.theta0`` are replaced by it; ``measured``: the stiffness a press measured)."""
    theta0 = told_theta0(cfg.controller.theta0, cfg.nominal, cfg.environment.stiffness,
                         measured)
    gains = dataclasses.replace(cfg.controller, theta0=theta0)
    return RobustHybridMotionForce(PointMass2LinkRegressor(cfg.robot.lengths), gains,
                                   frame=task.frame, selection=task.S)


def initial_configuration(robot, task, cfg):
    """``q0`` placing the tip at ``x_c(0) = [x_e + δ₀, x_cd2(0) − Δ₀]`` (elbow up)."""
    tk = cfg.task
    xcd = task.desired(0.0)[0]
    xc0 = np.array([cfg.environment.offset + tk.initial_penetration,
                    xcd[1] - tk.initial_motion_error])
    R = task.frame.at(0.0)[0]
    return robot.inverse_kinematics(R @ xc0, np.array([-0.3, 1.6]))


def _setup(cfg, plant_kind) -> Setup:
    robot = robots.get("vertical-2link-point-mass", masses=cfg.robot.masses,
                       lengths=cfg.robot.lengths)
    task = make_task(cfg)
    a = math.radians(cfg.environment.angle)
    env = SpringWall((math.cos(a), math.sin(a)), cfg.environment.offset,
                     cfg.environment.stiffness, cfg.environment.damping)
    q0 = initial_configuration(robot, task, cfg)
    plant = make_plant(plant_kind, robot, env, cfg.plant)
    peak = cfg.task.force_offset + abs(cfg.task.force_amplitude)
    return Setup(plant, make_controller(cfg, task, measured_stiffness(plant, q0, peak)),
                 task, cfg.sim.duration, cfg.sim.dt_control, cfg.sim.substeps,
                 make_sensors(cfg.sensors), q0=q0,
                 meta={"motion_axes": [1], "force_axes": [0], "variant": cfg.controller.variant,
                       "wall_angle_deg": cfg.environment.angle,
                       "transient": cfg.task.transient,
                       "final_window": cfg.task.final_window})


PAPER_CONFIG = RobustHybridConfig()
#: The sign law's residual error scales with the control period (discrete-time switching):
#: the sign scenario runs at 5 kHz (docs/robust-hybrid.md shows the 1 kHz run as well).
_SIGN = RobustHybridConfig(sim=RHSimConfig(dt_control=2e-4, substeps=1),
                           controller=RobustHybridGains(variant="sign"))
SCENARIOS = index(
    Scenario("robust-hybrid/sign", "Paper C §V, Eq. (4.13): robust hybrid control, sign",
             _SIGN, _setup),
    Scenario("robust-hybrid/sat", "Paper C §V, Eq. (4.21): robust hybrid control, sat",
             PAPER_CONFIG, _setup),
    Scenario("robust-hybrid/rotated-wall",
             "Paper C, sat law on a wall tilted by 30 deg (constant R != I)",
             RobustHybridConfig(environment=RHWallConfig(angle=30.0)), _setup),
)
