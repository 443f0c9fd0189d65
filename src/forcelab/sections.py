"""Configuration sections and builders shared by scenarios: simulation, sensors, plant, wall."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forcelab.config import NATURAL, NONNEG, POSITIVE, UNIT_OPEN, param
from forcelab.environments.wall import SLIP_VELOCITY, SpringWall
from forcelab.plants import JointFriction, ModelPlant, SinusoidalDisturbance
from forcelab.sensors import Channel, Sensors, WristSensor
from forcelab.validation import choice

#: The true plants a scenario can run on: the rigid-body model, MuJoCo with the calibrated
#: wall, MuJoCo with its own contact law (docs/mujoco.md).
PLANTS = ("model", "mujoco", "mujoco-native")


@dataclass(frozen=True)
class SimConfig:
    duration: float = param(10.0, "s", "simulated time", check=POSITIVE)
    dt_control: float = param(1e-3, "s", "control period (command held in between)", check=POSITIVE)
    substeps: int = param(1, "", "RK4 plant steps per control period (0: as many as the "
                          "wall's contact needs, docs/results.md)", check=NATURAL)
    max_speed: float = param(200.0, "rad/s", "a joint speed above this ends the run as "
                             "diverged (SimulationDiverged)", check=POSITIVE)


@dataclass(frozen=True)
class SensorsConfig:
    encoder_noise_std: float = param(0.0, "rad", "encoder noise, standard deviation", check=NONNEG)
    velocity_noise_std: float = param(0.0, "rad/s", "velocity estimate noise", check=NONNEG)
    torque_noise_std: float = param(0.0, "N m", "joint-torque sensor noise", check=NONNEG)
    force_noise_std: float = param(0.0, "N", "wrist force/torque sensor noise", check=NONNEG)
    force_bias: float = param(0.0, "N", "wrist force/torque sensor bias")
    dropout: float = param(0.0, "", "probability that a sample is dropped (held)", check=UNIT_OPEN)
    velocity_from_encoders: bool = param(False, "", "velocity estimate = backward difference "
                                         "of the encoder samples (True) or the true velocity "
                                         "plus velocity_noise_std (False)")


#: What ``sensors.tool_compensation`` may say.
TOOL_COMPENSATION = ("identified", "frame")


@dataclass(frozen=True)
class WristSensorsConfig(SensorsConfig):
    """The sensors of a spatial arm whose wrist sensor carries a tool (``tool_mass`` > 0:
    a :class:`~forcelab.sensors.WristSensor`, read in its own frame, its bias there)."""

    tool_mass: float = param(0.0, "kg", "mass of the tool the wrist sensor carries (0: the "
                             "sensor reads the contact alone, in the task frame)", check=NONNEG)
    tool_com: float = param(0.05, "m", "the tool's centre of mass along the sensor's z axis")
    tool_compensation: str = param("identified", "", "what the driver removes from the wrist "
                                   "sensor's reading: 'identified' (tool and bias from static "
                                   "poses before the run) or 'frame' (nothing: the reading "
                                   "only turned into the task frame)")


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
    contact_friction: float = param(0.0, "", "Coulomb friction μ of wall contacts, the same "
                                    "regularised law on the model and mujoco plants (0: "
                                    "frictionless, the default on both; mujoco-native: "
                                    "native_friction instead)", check=NONNEG)
    contact_slip_velocity: float = param(SLIP_VELOCITY, "m/s", "slip velocity v_s of the "
                                         "wall friction: viscous below, μ N above (its slope "
                                         "μ N / v_s is checked against the step)",
                                         check=POSITIVE)
    joint_stops: bool = param(True, "", "stop the joints at their position limits (False: "
                              "log the violations only)")
    saturate_effort: bool = param(True, "", "clip the command at the arm's declared effort "
                                  "limits (False: log them only)")
    native_timeconst: float = param(0.0, "s", "time constant of MuJoCo's own contact law, "
                                    "solref standard form (mujoco-native plant only; 0: "
                                    "MuJoCo's default 0.02 s, or the arm's stated value, "
                                    "docs/mujoco.md)", check=NONNEG)
    native_dampratio: float = param(1.0, "", "damping ratio of MuJoCo's own contact law "
                                    "(mujoco-native plant only; MuJoCo's default)", check=POSITIVE)
    native_friction: float = param(0.5, "", "Coulomb friction of MuJoCo's own contact, elliptic "
                                   "cone, condim 3 (mujoco-native plant only)", check=NONNEG)


@dataclass(frozen=True)
class WallConfig:
    offset: float = param(1.2, "m", "wall position along its normal")
    stiffness: float = param(5000.0, "N/m", "wall stiffness K_e", check=POSITIVE)
    damping: float = param(0.0, "N s/m", "wall damping", check=NONNEG)


def make_sensors(cfg: SensorsConfig, motor_encoder_noise_std: float | None = None) -> Sensors:
    """The sensor suite of ``cfg``; an arm with motor-side encoders (a compliant drive) gives
    their noise, and they drop out like the others. A wrist sensor carrying a tool
    (:class:`WristSensorsConfig`'s ``tool_mass`` > 0) is a :class:`WristSensor`; its
    ``stage`` is set when the scenario is built (:mod:`forcelab.identified`)."""
    d = cfg.dropout
    aux = Channel() if motor_encoder_noise_std is None else Channel(motor_encoder_noise_std,
                                                                      0.0, d)
    tool = getattr(cfg, "tool_mass", 0.0)
    force = (WristSensor(cfg.force_noise_std, cfg.force_bias, d, tool_mass=tool,
                         tool_com=(0.0, 0.0, cfg.tool_com)) if tool
             else Channel(cfg.force_noise_std, cfg.force_bias, d))
    return Sensors(encoder=Channel(cfg.encoder_noise_std, 0.0, d),
                   velocity=Channel(cfg.velocity_noise_std, 0.0, d),
                   joint_torque=Channel(cfg.torque_noise_std, 0.0, d),
                   force=force, aux=aux, differentiate=cfg.velocity_from_encoders)


def make_plant(kind: str, robot, environment, cfg: PlantConfig, transmission=None):
    """The true plant: ``"model"`` (:class:`ModelPlant`, RK4 on the rigid-body model),
    ``"mujoco"`` (:class:`MujocoPlant`, the same description on MuJoCo, the wall calibrated
    to ``K_e``) or ``"mujoco-native"`` (MuJoCo's own contact law at the ``native_*`` keys,
    :class:`~forcelab.plants.mujoco_plant.NativeContact`).

    ``cfg.contact_friction`` μ > 0 gives the wall (a :class:`SpringWall`, refused otherwise)
    the regularised Coulomb friction of :meth:`SpringWall.with_friction` on the model and
    mujoco plants alike (the plant gets the frictional copy); 0 (the default) leaves the
    wall as built, frictionless on both. The native contact keeps ``native_friction``."""
    choice(kind, PLANTS, "plant")
    if cfg.contact_friction:
        if not isinstance(environment, SpringWall):
            raise ValueError(f"plant.contact_friction = {cfg.contact_friction}: only a wall "
                             f"(SpringWall) has contact friction, this scenario's environment "
                             f"is a {type(environment).__name__}")
        if kind != "mujoco-native":
            environment = environment.with_friction(cfg.contact_friction,
                                                    cfg.contact_slip_velocity)
    friction = JointFriction(cfg.viscous_friction, cfg.coulomb_friction)
    dist = SinusoidalDisturbance(cfg.disturbance_amplitude, cfg.disturbance_omega)
    if kind in ("mujoco", "mujoco-native"):
        from forcelab.plants.mujoco_plant import (MujocoPlant, NativeContact,  # loads mujoco
                                                  native_timeconst)

        native = None if kind == "mujoco" else NativeContact(
            native_timeconst(robot.name, cfg.native_timeconst), cfg.native_dampratio,
            friction=cfg.native_friction)
        return MujocoPlant(robot, environment, transmission=transmission, friction=friction,
                           disturbance=dist, payload_mass=cfg.payload_mass,
                           native=native,
                           enforce_limits=cfg.joint_stops, saturate_effort=cfg.saturate_effort)
    return ModelPlant(robot, environment, transmission=transmission, friction=friction,
                      disturbance=dist, payload_mass=cfg.payload_mass,
                      enforce_limits=cfg.joint_stops, saturate_effort=cfg.saturate_effort)


@dataclass(frozen=True)
class NominalConfig:
    """What the controller is told about the arm, relative to the true plant (the defaults:
    exact, the papers' setting). Every study's ``nominal`` section extends this one; the keys
    and which studies have them are tabled in ``docs/conditions.md``.

    The ``robot.*``, ``environment.*`` and ``drive.*`` sections describe the true plant; the
    controller's models are built from those values and these keys (:func:`nominal_robot`).
    """

    mass_scale: float = param(1.0, "", "masses and inertias of the controller's model / true",
                              check=POSITIVE)
    mass_spread: float = param(0.0, "", "per-link relative mass error, standard deviation "
                               "(seeded by nominal.seed; on top of mass_scale)", check=NONNEG)
    com_offset: float = param(0.0, "m", "per-link centre-of-mass error, standard deviation "
                              "per axis (seeded by nominal.seed)", check=NONNEG)
    seed: int = param(0, "", "seed of the per-link errors (the same seed, the same model)",
                      check=NATURAL)
    model_file: str = param("", "", "an identified.json of forcelab identify: the controller's "
                            "links carry its parameters (empty: the told model)")
    source: str = param("told", "", "'told': the model these keys describe; 'identified': "
                        "identified on the true plant before the run (forcelab identify), "
                        "its parameters in the controller's links")


@dataclass(frozen=True)
class SurfaceNominal(NominalConfig):
    """A task with a surface or constraint: also where the controller believes it is."""

    surface_offset: float = param(0.0, "m", "where the controller believes the surface or "
                                  "constraint is, minus where it is, along its normal")


@dataclass(frozen=True)
class ContactNominal(SurfaceNominal):
    """A compliant contact: also the stiffness the controller is told."""

    stiffness_scale: float = param(1.0, "", "environment stiffness the controller is told / "
                                   "true (Paper C's k_e hat)", check=POSITIVE)


#: Per-link mass factors are kept inside [1 − CLIP, 1 + CLIP] (a draw never flips a mass).
MASS_SPREAD_CLIP = 0.5


def link_errors(nominal: NominalConfig, n_links: int) -> tuple[np.ndarray, np.ndarray]:
    """``(mass_factors, com_offsets)`` of ``n_links`` links: the controller's mass of link
    ``i`` is ``mass_factors[i]`` × the true one and its centre of mass is ``com_offsets[i]``
    [m] (link frame) off. Drawn from ``nominal.seed`` (both draws always made, so that one
    key never changes the other's values); exact when ``mass_spread = com_offset = 0``."""
    rng = np.random.default_rng(nominal.seed)
    z_mass, z_com = rng.standard_normal(n_links), rng.standard_normal((n_links, 3))
    spread = np.clip(nominal.mass_spread * z_mass, -MASS_SPREAD_CLIP, MASS_SPREAD_CLIP)
    return nominal.mass_scale * (1.0 + spread), nominal.com_offset * z_com


def nominal_robot(robot, nominal: NominalConfig):
    """The controller's own :class:`~forcelab.robots.RobotModel` (never the plant's object):
    a copy of the true arm with its masses and inertias scaled by ``nominal.mass_scale``
    and, where the section says so, each link's mass and centre of mass off by
    :func:`link_errors`; with ``model_file``, those links' parameters replaced by the
    identified ones (:func:`identified_model`)."""
    if not (nominal.mass_spread or nominal.com_offset):
        told = robot.scaled(nominal.mass_scale)
    else:
        factors, offsets = link_errors(nominal, len(robot.model.inertias) - 1)
        told = robot.perturbed(factors, offsets)
    return identified_model(told, nominal.model_file) if nominal.model_file else told


def identified_model(told, path: str):
    """``told`` with its links' parameters from ``path``, an ``identified.json`` of
    ``forcelab identify`` (the identified values, the others as that run was told); a
    ``ValueError`` naming ``nominal.model_file`` where the file is missing, is not one, or
    holds another arm's parameters."""
    import json
    from pathlib import Path

    from forcelab.identification import parameter_names, with_parameters

    key = f"nominal.model_file = {path!r}"
    try:
        record = json.loads(Path(path).read_text())
        values = {p["name"]: float(p["value"]) for p in record["parameters"]}
    except FileNotFoundError:
        raise ValueError(f"{key}: no such file") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{key}: not an identified.json of forcelab identify "
                         f"({type(exc).__name__})") from None
    links = parameter_names(told, friction=False)
    missing = [n for n in links if n not in values]
    if missing:
        raise ValueError(f"{key}: its parameters are not those of {told.name!r} (no "
                         f"{missing[0]!r})")
    return with_parameters(told, [values[n] for n in links])


def believed_offset(offset: float, nominal) -> float:
    """Where the controller believes a surface at ``offset`` along its normal is (the
    section's ``surface_offset``; a section without one: exactly there)."""
    return offset + getattr(nominal, "surface_offset", 0.0)


def told_stiffness(stiffness: float, nominal, measured: float | None = None) -> float:
    """The environment stiffness the controller is told: ``stiffness_scale`` × true, or,
    where a press measured it (``measured`` [N/m], :func:`measured_stiffness`: MuJoCo's
    own contact, whose stiffness no setting states), the measured value itself: the
    identification replaces the guess (docs/mujoco.md)."""
    return nominal.stiffness_scale * stiffness if measured is None else float(measured)


def measured_stiffness(plant, q, force) -> float | None:
    """What a user measures by pressing the tool into the surface at ``q`` and ``force``
    [N] (a float, or a callable giving it, called only where a press is made), by
    ``plant.identified_stiffness`` (a number, from a copy of the plant's model), where the
    plant's contact is not a stated spring; else ``None``."""
    if not getattr(plant, "identifies_contact", False):
        return None
    return plant.identified_stiffness(q, force() if callable(force) else force)


def peak_force(reference, duration: float, samples: int = 201) -> float:
    """The largest desired contact force ``‖f_d(t)‖`` [N] of ``reference`` over the run
    (the level of the identification press)."""
    return max(float(np.linalg.norm(reference(t).f))
               for t in np.linspace(0.0, duration, samples))
