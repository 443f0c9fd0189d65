"""Configuration sections and builders shared by scenarios: simulation, sensors, plant, wall."""

from __future__ import annotations

from dataclasses import dataclass

from forcelab.config import NONNEG, POSITIVE, UNIT_OPEN, param
from forcelab.plants import JointFriction, ModelPlant, SinusoidalDisturbance
from forcelab.sensors import Channel, Sensors
from forcelab.validation import choice

#: The true plants a scenario can run on.
PLANTS = ("model", "mujoco")


@dataclass(frozen=True)
class SimConfig:
    duration: float = param(10.0, "s", "simulated time", check=POSITIVE)
    dt_control: float = param(1e-3, "s", "control period (command held in between)", check=POSITIVE)
    substeps: int = param(1, "", "RK4 plant steps per control period")


@dataclass(frozen=True)
class SensorsConfig:
    encoder_noise_std: float = param(0.0, "rad", "encoder noise, standard deviation", check=NONNEG)
    velocity_noise_std: float = param(0.0, "rad/s", "velocity estimate noise", check=NONNEG)
    torque_noise_std: float = param(0.0, "N m", "joint-torque sensor noise", check=NONNEG)
    force_noise_std: float = param(0.0, "N", "wrist force/torque sensor noise", check=NONNEG)
    force_bias: float = param(0.0, "N", "wrist force/torque sensor bias")
    dropout: float = param(0.0, "", "probability that a sample is dropped (held)", check=UNIT_OPEN)


@dataclass(frozen=True)
class PlantConfig:
    payload_mass: float = param(0.0, "kg", "point mass at the end effector, true plant only",
                                check=NONNEG)
    viscous_friction: float = param(0.0, "N m s/rad", "viscous joint friction, true plant only",
                                    check=NONNEG)
    coulomb_friction: float = param(0.0, "N m", "Coulomb joint friction, true plant only",
                                    check=NONNEG)
    disturbance_amplitude: float = param(0.0, "N m", "sinusoidal joint disturbance amplitude")
    disturbance_omega: float = param(1.0, "rad/s", "sinusoidal joint disturbance frequency",
                                     check=NONNEG)
    contact_friction: float = param(0.0, "", "Coulomb friction of wall contacts (MuJoCo plant "
                                    "only; the model plant's walls are frictionless)", check=NONNEG)
    joint_stops: bool = param(True, "", "stop the joints at their position limits (False: "
                              "log the violations only)")
    saturate_effort: bool = param(True, "", "clip the command at the arm's declared effort "
                                  "limits (False: log them only)")


@dataclass(frozen=True)
class WallConfig:
    offset: float = param(1.2, "m", "wall position along its normal")
    stiffness: float = param(5000.0, "N/m", "wall stiffness K_e", check=POSITIVE)
    damping: float = param(0.0, "N s/m", "wall damping", check=NONNEG)


def make_sensors(cfg: SensorsConfig, motor_encoder_noise_std: float | None = None) -> Sensors:
    """The sensor suite of ``cfg``; an arm with motor-side encoders (a compliant drive) gives
    their noise, and they drop out like the others."""
    d = cfg.dropout
    aux = Channel() if motor_encoder_noise_std is None else Channel(motor_encoder_noise_std,
                                                                      0.0, d)
    return Sensors(encoder=Channel(cfg.encoder_noise_std, 0.0, d),
                   velocity=Channel(cfg.velocity_noise_std, 0.0, d),
                   joint_torque=Channel(cfg.torque_noise_std, 0.0, d),
                   force=Channel(cfg.force_noise_std, cfg.force_bias, d), aux=aux)


def make_plant(kind: str, robot, environment, cfg: PlantConfig, transmission=None):
    """The true plant: ``"model"`` (:class:`ModelPlant`, RK4 on the rigid-body model) or
    ``"mujoco"`` (:class:`MujocoPlant`, the same description on MuJoCo)."""
    choice(kind, PLANTS, "plant")
    friction = JointFriction(cfg.viscous_friction, cfg.coulomb_friction)
    dist = SinusoidalDisturbance(cfg.disturbance_amplitude, cfg.disturbance_omega)
    if kind == "mujoco":
        from forcelab.plants.mujoco_plant import MujocoPlant   # mujoco loads on first use

        return MujocoPlant(robot, environment, transmission=transmission, friction=friction,
                           disturbance=dist, payload_mass=cfg.payload_mass,
                           contact_friction=cfg.contact_friction,
                           enforce_limits=cfg.joint_stops, saturate_effort=cfg.saturate_effort)
    return ModelPlant(robot, environment, transmission=transmission, friction=friction,
                      disturbance=dist, payload_mass=cfg.payload_mass,
                      enforce_limits=cfg.joint_stops, saturate_effort=cfg.saturate_effort)


@dataclass(frozen=True)
class NominalConfig:
    """What the controller is told, relative to the true plant (1: exact, the papers' setting).

    The ``robot.*``, ``environment.*`` and ``drive.*`` sections describe the true plant; the
    controller's models are built from those values times these factors.
    """

    mass_scale: float = param(1.0, "", "masses and inertias of the controller's model / true",
                              check=POSITIVE)


def nominal_robot(robot, nominal: NominalConfig):
    """The controller's own :class:`~forcelab.robots.RobotModel`: a copy of the true arm with
    its masses and inertias scaled by ``nominal.mass_scale`` (never the plant's object)."""
    return robot.scaled(nominal.mass_scale)
