"""Paper D scenarios: adaptive admittance control of a 2-DOF exoskeleton with a simulated human.

`huang-li-yang-admittance-exoskeleton.txt`, §IV, in simulation: the ``exoskeleton-2dof``
arm (shoulder ``q1``, elbow ``q2``, sagittal plane) runs the paper's gains at the paper's
**25 Hz control loop** (``dt_control = 0.04`` s, command held) while the plant integrates
at 1 kHz (RK4 substeps). A simulated subject (:class:`~forcelab.environments.HumanArm`)
holds the end effector and pulls toward an intended back-and-forth motion that differs
from the robot's ``x_d`` in amplitude and phase, shifts mid-run, and braces (stiffens) for
about 10 s mid-run. A wrist force sensor with noise measures the interaction.

Scenarios
---------
- ``huang/subject-1..3``: the method as published (our reading, ``docs/huang.md``).
- ``huang/subject-1..3-improved``: two additions, each for a measured failure
  (``docs/huang.md``):

  * the stiffness observer is given an excitation the human does not cause (a ±0.015 rad
    joint dither at 2.3/2.9 Hz added to ``x_d``) and band-selected (2nd-order high-pass at
    1.0 Hz) — because, as published, the observer sees only motion the human's own force
    produced and cannot identify the human's stiffness (it drifts 75–89 % low).
    Small-perturbation identification of arm stiffness is the standard method (Perreault
    et al. 2004);
  * the DOB's learnt ``Y(x1, x2, x2, 0) Ŵ_d`` is kept in ``τ`` and ``Ŵ_d`` starts at (and
    leaks toward) the nominal model's parameters — because, as published, law (30) moves
    gravity out of ``f̂`` into ``Ŵ_d``, which (27) never uses, and law (29) with the
    paper's ``Γ, θ`` cannot learn it, so the tracking error drifts instead of converging.
- ``huang/ablation-plain-tracking``: improved variant, no reference adaptation (tracks x_d).
- ``huang/ablation-no-dob``: improved variant, disturbance observer off (``f̂ = 0``).
- ``huang/ablation-published-tracking``: improved observer, laws (27)–(30) as published.
- ``huang/ablation-no-nominal-init``: improved, but ``Ŵ_d(0) = 0`` (the start-up sag).
- ``huang/constraint`` and ``huang/constraint-improved``: Subject 1 with a task whose
  intended motion crosses ``k_c`` (:func:`constraint_task`), so that the position
  constraint acts; :data:`UNCONSTRAINED` is the same run without it.

Chosen, not given by the paper: all inertial data (``robot.*``: exoskeleton plus arm,
shoulder ``M11 ≈ 0.92``, elbow ``M22 ≈ 0.25`` kg m²), the subjects (``environment.*``), the
task (``task.*``), ``L``, ``α``, ``σ̂(0)``, the observer's damping, ``k_c``, ``k_d``, the
noise levels and the joint disturbance ``f_dis`` (0.5 N m at 1 rad/s).

Controller section: ``controller.*`` is the controller's own gains dataclass,
:class:`~forcelab.controllers.adaptive_admittance.AdmittanceGains` (the probe dither, too,
is built by the controller from it).

Sampled-loop check (SPEC): the builder refuses a configuration whose velocity loop
``K2_i T_s / M_ii`` (``M`` at the task centre) is not well below 2 (we require < 1), and
records the ratios in ``meta["sampled_loop"]``; the scenario arm gives 0.14 and 0.33. It
also refuses a sampled position loop ``ω_n T_s ≥ 0.75`` (``sampled_position_loop``; the
scenario arm: 0.38, 0.64), because we measured ``K2 T_s/M`` alone to be insufficient: an
elbow of 0.17 kg m² (ratio 0.49, ``ω_n T_s`` 0.78) diverges within 10 s. The
foundation's thin-rod ``exoskeleton-2dof`` (``M22 = 0.068`` kg m², ratio 1.23) diverges at
25 Hz within 0.2 s (measured, ``docs/huang.md``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from forcelab import robots
from forcelab.config import NONNEG, POSITIVE, TIME_OR_NEVER, param, section
from forcelab.controllers.adaptive_admittance import AdaptiveAdmittance, AdmittanceGains
from forcelab.environments.human import Subject, subjects
from forcelab.faults import Faults
from forcelab.references import Sine, TrajectoryReference
from forcelab.safety import Safety
from forcelab.scenario import Scenario, Setup, index
from forcelab.sections import (NominalConfig, PlantConfig, SensorsConfig, make_plant,
                               make_sensors, nominal_robot)
from forcelab.validation import positive

CENTER = (-1.2, 0.9)


@dataclass(frozen=True)
class HuangSimConfig:
    duration: float = param(40.0, "s", "simulated time", check=POSITIVE)
    dt_control: float = param(0.04, "s", "control period (the paper: 25 Hz); command held",
                              check=POSITIVE)
    plant_dt: float = param(0.001, "s", "plant RK4 step; dt_control must be a multiple of it",
                            check=POSITIVE)


@dataclass(frozen=True)
class ExoRobotConfig:
    lengths: tuple = param((0.30, 0.32), "m", "upper arm, forearm (exoskeleton + human)",
                           check=POSITIVE)
    masses: tuple = param((3.0, 2.0), "kg", "segment masses (exoskeleton + human arm)",
                          check=POSITIVE)
    inertia: tuple = param((0.3, 0.2), "kg m^2", "link inertia about the centre of mass "
                           "(exoskeleton links, motors and gearboxes, human arm); chosen",
                           check=NONNEG)


@dataclass(frozen=True)
class HumanConfig:
    stiffness: float = param(250.0, "N/m", "relaxed endpoint stiffness K_h", check=POSITIVE)
    stiffness_braced: float = param(400.0, "N/m", "stiffness while the subject braces",
                                    check=POSITIVE)
    t_stiffen: float = param(14.0, "s", "bracing starts (2 s ramp)", check=TIME_OR_NEVER)
    t_relax: float = param(24.0, "s", "bracing ends (inf: stays braced)", check=TIME_OR_NEVER)
    damping: float = param(8.0, "N s/m", "endpoint damping D_h", check=NONNEG)
    amplitude: tuple = param((0.40, 0.46), "rad", "intended joint amplitudes")
    phase: tuple = param((0.25, 0.20), "rad", "intended phase lead over x_d")
    period: float = param(8.0, "s", "back-and-forth period (the robot's x_d uses it too)",
                          check=POSITIVE)
    shift: tuple = param((0.08, -0.06), "rad", "change of intended posture")
    t_shift: float = param(9.0, "s", "time of the change of intention (2 s ramp)",
                           check=TIME_OR_NEVER)


@dataclass(frozen=True)
class ExoTaskConfig:
    center: tuple = param(CENTER, "rad", "centre of the motion (q1 from +x, arm hanging = -pi/2)")
    amplitude: tuple = param((0.33, 0.38), "rad", "amplitude of the robot's desired x_d")


@dataclass(frozen=True)
class HuangConfig:
    sim: HuangSimConfig = section(HuangSimConfig)
    robot: ExoRobotConfig = section(ExoRobotConfig)
    environment: HumanConfig = section(HumanConfig)
    sensors: SensorsConfig = field(default_factory=lambda: SensorsConfig(
        encoder_noise_std=2e-4, velocity_noise_std=5e-3, force_noise_std=0.5))
    plant: PlantConfig = field(default_factory=lambda: PlantConfig(
        disturbance_amplitude=0.5, disturbance_omega=1.0))
    task: ExoTaskConfig = section(ExoTaskConfig)
    controller: AdmittanceGains = section(AdmittanceGains)
    nominal: NominalConfig = section(NominalConfig)
    faults: Faults = section(Faults)
    safety: Safety = section(Safety)


def human_config(s: Subject) -> HumanConfig:
    return HumanConfig(s.stiffness, s.stiffness_braced, s.t_stiffen, s.t_relax, s.damping,
                       s.amplitude, s.phase, s.period, s.shift, s.t_shift)


def subject_of(cfg: HumanConfig) -> Subject:
    """The simulated subject a ``HumanConfig`` section describes."""
    return Subject("subject", 0, 0.0, cfg.stiffness, cfg.stiffness_braced, cfg.t_stiffen,
                   cfg.t_relax, cfg.damping, cfg.amplitude, cfg.phase, cfg.period, cfg.shift,
                   cfg.t_shift)


def substeps(sim: HuangSimConfig) -> int:
    """Plant steps per control period; ``ValueError`` unless ``dt_control`` is a multiple."""
    dt = positive(sim.dt_control, "sim.dt_control [s]")
    h = positive(sim.plant_dt, "sim.plant_dt [s]")
    n = dt / h
    if n < 1 or abs(n - round(n)) > 1e-6:
        raise ValueError(f"sim.dt_control = {dt} s is not a multiple of the plant step "
                         f"sim.plant_dt = {h} s (ratio {n:.6g})")
    return int(round(n))


def _robot(cfg):
    r = cfg.robot
    return robots.get("exoskeleton-2dof", lengths=r.lengths, masses=r.masses, inertia=r.inertia)


def sampled_loop_ratios(robot, cfg) -> np.ndarray:
    """``K2_i T_s / M_ii`` at the task centre (the velocity loop of the sampled system)."""
    M = robot.mass_matrix(np.asarray(cfg.task.center, float))
    return np.asarray(cfg.controller.K2, float) * cfg.sim.dt_control / np.diag(M)


def sampled_position_loop(robot, cfg) -> np.ndarray:
    """``ω_n,i T_s`` with ``ω_n,i² = (1 + K1_i K2_i)/M_ii``: the backstepping law (27) is a PD
    with stiffness ``1 + K1 K2`` and damping ``K2`` on each joint."""
    M = robot.mass_matrix(np.asarray(cfg.task.center, float))
    g = cfg.controller
    kp = 1.0 + np.asarray(g.K1, float) * np.asarray(g.K2, float)
    return cfg.sim.dt_control * np.sqrt(kp / np.diag(M))


#: Measured stability boundary of the 25 Hz loop with the paper's gains and our subjects:
#: elbow ω_n T_s = 0.70 runs, 0.78 diverges (``docs/huang.md``).
MAX_POSITION_LOOP = 0.75


def build(cfg: HuangConfig, plant_kind: str) -> Setup:
    n_sub = substeps(cfg.sim)
    positive(cfg.sim.duration, "sim.duration [s]")
    robot = _robot(cfg)
    controller = AdaptiveAdmittance(nominal_robot(robot, cfg.nominal), cfg.controller)
    ratios = sampled_loop_ratios(robot, cfg)
    if np.any(ratios >= 1.0):
        raise ValueError(f"sampled velocity loop K2*Ts/M_ii = {np.round(ratios, 3).tolist()} "
                         "is not well below 2 (limit here: 1): at this control period the "
                         "arm is too light for the gains (SPEC, Paper D)")
    wts = sampled_position_loop(robot, cfg)
    if np.any(wts >= MAX_POSITION_LOOP):
        raise ValueError(f"sampled position loop omega_n*Ts = {np.round(wts, 3).tolist()} must "
                         f"stay below {MAX_POSITION_LOOP} (measured boundary): the arm is too "
                         "light for K1, K2 at this control period")
    # The controller's own period-dependent checks (the observer's band-selection cutoff
    # below Nyquist) run in reset(dt); simulate resets it again before the run.
    controller.reset(cfg.sim.dt_control)
    center = np.asarray(cfg.task.center, float)
    subject = subject_of(cfg.environment)
    human = subject.arm(_robot(cfg), center)          # own model copy for the intention
    w = 2.0 * math.pi / subject.period
    ref = TrajectoryReference(joint=[Sine(c, a, w) for c, a in zip(center, cfg.task.amplitude)])
    plant = make_plant(plant_kind, robot, human, cfg.plant)
    # No task-space position or force is commanded (the reference is joint-space and is
    # reshaped online): the generic task-error summary has nothing to grade, and reports
    # NaN rather than a misleading 0. The Paper D metrics are in forcelab.studies.huang.report.
    meta = {"motion_axes": None, "force_axes": [], "sampled_loop": ratios.tolist(),
            "sampled_position_loop": wts.tolist(),
            "k_c": list(cfg.controller.k_c)}
    return Setup(plant, controller, ref, cfg.sim.duration, cfg.sim.dt_control,
                 n_sub, make_sensors(cfg.sensors), q0=center.copy(), meta=meta)


def _with(cfg, **controller):
    return dataclasses.replace(cfg, controller=dataclasses.replace(cfg.controller, **controller))


#: The identifiable stiffness observer (dither + band selection).
OBSERVER_FIX = {"probe_amplitude": 0.015, "probe_frequencies": (2.3, 2.9), "highpass_hz": 1.0}
#: Convergent tracking: the DOB's learnt C x2 + G stays in tau, from a nominal start.
TRACKING_FIX = {"dob_parameters_in_tau": True, "dob_nominal_init": True}
IMPROVED = {**OBSERVER_FIX, **TRACKING_FIX}

#: Constraint task: centre of the motion and amplitude of ``x_d`` (rad).
CONSTRAINT_CENTER = (-1.5, 0.9)
CONSTRAINT_AMPLITUDE = (0.6, 0.38)


def constraint_task(cfg: HuangConfig) -> HuangConfig:
    """``cfg`` with a task that drives the shoulder past ``k_c``, and nothing else changed.

    Why: on the subjects' task ``|q1|`` stays about 0.4 rad inside ``k_c = 2.0`` rad, so the
    position constraint (`huang-li-yang-admittance-exoskeleton.txt`, §II: ``|x_1,i| <
    k_c,i``; Assumption 1: ``|x_r,i| ≤ k_d,i < k_c,i``) never acts. Here ``x_d`` swings the
    shoulder about ``q1 = −1.5`` rad (near hanging) with amplitude 0.6 rad, to −2.1 rad,
    0.1 rad past ``k_c``; the subject intends 1.21× that amplitude (Subject 1's ratio,
    0.40/0.33), to −2.23 rad. The elbow, the gains, ``k_c``, ``k_d`` and the subject's
    impedance are the subjects' (the sampled-loop checks give the same ratios: ``M``
    depends on ``q2`` only). What keeps ``q1`` inside is the method's own mechanism: the
    shaped reference (13) held inside ``k_d`` (Assumption 1) and a bounded tracking error
    (Theorem 2); :data:`UNCONSTRAINED` lifts ``k_c, k_d`` above the motion to show the
    crossing it prevents. Measured (seed 0, ``docs/huang.md``, "The constraint task"):
    smallest margin 0.096 rad as published, 0.076 rad improved, the reference held at
    ``k_d`` for 10.7 / 9.9 s; unconstrained, ``|q1|`` passes 2.0 rad by 0.171 / 0.152 rad.
    """
    env = cfg.environment
    ratio = env.amplitude[0] / cfg.task.amplitude[0]
    human = dataclasses.replace(env, amplitude=(ratio * CONSTRAINT_AMPLITUDE[0],
                                                env.amplitude[1]))
    task = ExoTaskConfig(center=CONSTRAINT_CENTER, amplitude=CONSTRAINT_AMPLITUDE)
    return dataclasses.replace(cfg, task=task, environment=human)


#: Overrides that take the constraint out of play: ``k_c, k_d`` above any motion of the
#: constraint task (the reference is never held), for the comparison run.
UNCONSTRAINED = {"controller.k_c": (3.0, 3.0), "controller.k_d": (2.9, 2.9)}


def _registry():
    subject_cfgs = [human_config(s) for s in subjects()]
    out = []
    for i, (s, env) in enumerate(zip(subjects(), subject_cfgs), start=1):
        cfg = HuangConfig(environment=env)
        out.append(Scenario(f"huang/subject-{i}", f"Paper D as published, {s.name} ({s.age} y, "
                            f"{s.mass} kg), 25 Hz loop", cfg, build))
        out.append(Scenario(f"huang/subject-{i}-improved",
                            "Paper D improved: identifiable stiffness observer (dither + band "
                            "selection), DOB's learnt dynamics kept in tau from a nominal start, "
                            f"{s.name}", _with(cfg, **IMPROVED), build))
    base = _with(HuangConfig(environment=subject_cfgs[0]), **IMPROVED)
    out += [
        Scenario("huang/ablation-plain-tracking",
                 "Paper D ablation: no reference adaptation, the exoskeleton tracks x_d "
                 "(Subject 1, improved observer)", _with(base, adapt_reference=False), build),
        Scenario("huang/ablation-no-dob",
                 "Paper D ablation: disturbance observer off (Subject 1, improved observer)",
                 _with(base, use_dob=False), build),
        Scenario("huang/ablation-published-tracking",
                 "Paper D ablation: improved observer, tracking laws (27)-(30) as published "
                 "(Subject 1)", _with(base, dob_parameters_in_tau=False,
                                      dob_nominal_init=False), build),
        Scenario("huang/ablation-no-nominal-init",
                 "Paper D ablation: improved, but W_d(0) = 0 (Subject 1)",
                 _with(base, dob_nominal_init=False), build),
    ]
    task = constraint_task(HuangConfig(environment=subject_cfgs[0]))
    out += [
        Scenario("huang/constraint", "Paper D as published, Subject 1, task driving the "
                 "shoulder 0.1 rad past k_c (x_d to -2.1 rad): the constraint acts", task, build),
        Scenario("huang/constraint-improved", "Paper D improved, Subject 1, task driving the "
                 "shoulder 0.1 rad past k_c", _with(task, **IMPROVED), build),
    ]
    return index(*out)


SCENARIOS = _registry()
