"""The comparison's registry: common tasks (:data:`TASKS`), controller adapters
(:data:`CONTROLLERS`), and the :class:`~forcelab.scenario.Scenario` of one pair.

A task says what it offers (its *capabilities*: a compliant contact, a wrist F/T sensor, a
rigid constraint, harmonic drives, a 2-link planar arm, …); an adapter says what its
controller needs and how it is built from the task's NOMINAL model
(:func:`forcelab.sections.nominal_robot`, its own object, never the plant's) and its own
gains dataclass (the scenario's ``controller`` section). :func:`supported` is the set
difference, worded; :func:`scenario` the full scenario, named ``"<task>/<controller>"``,
with the config sections every scenario has (so :func:`forcelab.scenario.realistic` gives
its ``-realistic`` twin and ``Scenario.run(overrides, plant, seed)`` works).

These pairs are not registered in the scenario catalog (the regression golden would grow
by their product); :func:`scenario` builds one on demand.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from forcelab.config import section
from forcelab.controllers.adaptive_admittance import AdaptiveAdmittance, AdmittanceGains
from forcelab.controllers.decentralized_hybrid import (DecentralizedHybridRBF,
                                                       DecentralizedHybridRBFImproved,
                                                       HybridRBFGains, HybridRBFImprovedGains)
from forcelab.controllers.impedance import CartesianImpedance, ImpedanceGains
from forcelab.controllers.impedance_fuzzy import (ImpedanceFuzzyForce,
                                                  ImpedanceFuzzyForceImproved,
                                                  ImpedanceFuzzyGains,
                                                  ImpedanceFuzzyImprovedGains)
from forcelab.controllers.joint_pd import JointPDGains, JointPDGravity
from forcelab.controllers.nonfragile_hinf import (NonFragileHinfDecentralized,
                                                  NonFragileHinfGains, NonFragileHinfHybrid)
from forcelab.controllers.observer_hybrid import DecentralizedHybridObserver, HybridObserverGains
from forcelab.controllers.operational_space import OperationalSpaceControl
from forcelab.controllers.parallel_force import ParallelForceGains, ParallelForcePosition
from forcelab.controllers.robust_hybrid import (ComplianceFrame, HybridTask,
                                                PointMass2LinkRegressor, RobustHybridGains,
                                                RobustHybridMotionForce)
from forcelab.controllers.task_space import ModalForceGains, ModalGains
from forcelab.scenario import Scenario, Setup
from forcelab.sections import (PLANTS, ContactNominal, NominalConfig, believed_offset,
                               make_plant, make_sensors, measured_stiffness, nominal_robot,
                               peak_force)
from forcelab.studies.robust_hybrid.scenarios import told_theta0
from forcelab.studies.zhou import scenarios as zhou
from forcelab.tasks import contact, press, surface, wall
from forcelab.validation import unknown

# ------------------------------------------------------------------ capabilities
#: What a task can offer, and the words of a controller's need when a task lacks it.
CAPABILITIES = {
    "compliant contact": "needs a compliant contact with a task-frame contact force "
                         "(this task has a rigid constraint)",
    "task-space reference": "needs a task-space reference (x_d, f_d)",
    "wrist F/T sensor": "needs a wrist F/T sensor (a task-frame force measurement)",
    "joint torque sensors": "needs joint torque sensors",
    "non-redundant position task": "needs a non-redundant position task (as many joints as "
                                   "task axes, no orientation rows)",
    "2-link planar regressor": "2-link regressor only (Paper C's point-mass 2-link arm "
                               "against a compliant wall)",
    "spatial arm": "needs a spatial arm",
    "joint-space reference": "needs a joint-space reference (q_d)",
    "rigid constraint": "needs a rigid constraint phi(q) = 0 (Paper B's joint-space design)",
    "harmonic drive": "needs harmonic drives with motor-side encoders (Paper B's estimator)",
    "human partner": "needs a human partner (Paper D's exoskeleton admittance complies with "
                     "a human's force; it has no desired-force input)",
}


# ------------------------------------------------------------------ config sections
@dataclass(frozen=True)
class _CompareSections:
    """What a common task adds to its task's configuration: the comparison's nominal section
    and a controller section (the adapter fills it)."""

    nominal: ContactNominal = section(ContactNominal)
    controller: Any = None


@dataclass(frozen=True)
class WallSlideConfig(_CompareSections, wall.WallScenarioConfig):
    pass


@dataclass(frozen=True)
class FreeToContactConfig(_CompareSections, contact.FreeToContactScenarioConfig):
    pass


@dataclass(frozen=True)
class StiffnessStepConfig(_CompareSections, contact.StiffnessStepScenarioConfig):
    pass


@dataclass(frozen=True)
class SurfaceCircleConfig(_CompareSections, surface.SurfaceScenarioConfig):
    pass


@dataclass(frozen=True)
class PressConfig(_CompareSections, press.PressScenarioConfig):
    pass


@dataclass(frozen=True)
class PlaneConfig(zhou.ZhouAConfig):
    """Paper B's configuration a (``zhou/config-a``'s sections: arm, drives, constraint,
    synthesis, task), any controller."""

    controller: Any = None


# ------------------------------------------------------------------ tasks
@dataclass
class TaskSetup:
    """One task built from a configuration: the TRUE robot, environment, transmission (the
    plant's own objects), the reference, the start and the sensors."""

    robot: Any
    environment: Any
    reference: Any
    q0: np.ndarray
    sensors: Any
    transmission: Any = None
    meta: dict = field(default_factory=dict)
    #: The contact stiffness [N/m] an identification press measured on the plant (a number;
    #: ``None`` where the plant's contact is the stated spring), filled by the builder.
    measured_stiffness: float | None = None


@dataclass(frozen=True)
class Task:
    """A common task: its robot, default configuration (every section but the controller's),
    builder ``cfg -> TaskSetup``, task axes and capabilities.

    ``family`` groups the tasks a controller is built the same way for (``"wall2"``: the
    planar-2dof wall tasks, ``"surface3"``, ``"arm"``: the real arms, ``"plane"``: Paper B's
    rigid plane). ``plants``: the true plants it runs on; ``plant_notes``: why not the others.
    """

    name: str
    summary: str
    robot: str
    family: str
    config: Any
    build: Callable
    motion_axes: tuple
    force_axes: tuple
    capabilities: frozenset
    plants: tuple = PLANTS
    plant_notes: dict = field(default_factory=dict)
    joint_space: bool = False

    @property
    def duration(self) -> float:
        """The default simulated time [s]."""
        return self.config.sim.duration

    def setup(self, cfg=None) -> TaskSetup:
        return self.build(self.config if cfg is None else cfg)


def _wall_family(fn):
    def build(cfg):
        robot, env, ref, q0 = fn(cfg)
        return TaskSetup(robot, env, ref, q0, make_sensors(cfg.sensors))
    return build


def _press(arm):
    def build(cfg):
        robot, env, ref, q0 = press.press_task(arm, cfg)
        return TaskSetup(robot, env, ref, q0, make_sensors(cfg.sensors), meta={"arm": arm})
    return build


def _plane(cfg):
    robot, env, ref, q0 = zhou.task_a(cfg)
    return TaskSetup(robot, env, ref, q0, zhou.make_zhou_sensors(cfg.sensors),
                     transmission=zhou.make_drive(cfg.drive), meta={"joint_tracking": True})


_PLANAR = frozenset({"compliant contact", "task-space reference", "wrist F/T sensor",
                     "joint torque sensors", "non-redundant position task",
                     "2-link planar regressor"})
_ARM = frozenset({"compliant contact", "task-space reference", "wrist F/T sensor",
                  "joint torque sensors", "spatial arm"})

TASKS: dict[str, Task] = {t.name: t for t in (
    Task("wall-slide-2dof", "planar-2dof presses f_d = 1 + sin t N on a 5 kN/m wall while "
         "sliding y_d = 0.5 sin t m along it", "planar-2dof", "wall2", WallSlideConfig(),
         _wall_family(wall.wall_task), (1,), (0,), _PLANAR),
    Task("free-to-contact-2dof", "planar-2dof approaches the wall from 5 cm away and "
         "settles at 5 N (y held)", "planar-2dof", "wall2", FreeToContactConfig(),
         _wall_family(contact.free_to_contact_task), (1,), (0,), _PLANAR),
    Task("surface-circle-3dof", "reconfigurable-3dof traces a 1 m circle on a 5 kN/m plane "
         "at 2 N", "reconfigurable-3dof", "surface3", SurfaceCircleConfig(),
         _wall_family(surface.surface_task), (0, 1), (2,), _PLANAR - {"2-link planar regressor"}),
    Task("constrained-plane", "Paper B configuration a: harmonic-drive 2-link arm on the "
         "rigid plane x = 1, joint-space motion, 10 N", "config-a", "plane", PlaneConfig(),
         _plane, (), (0,), frozenset({"rigid constraint", "harmonic drive",
                                      "joint-space reference"}), joint_space=True),
    Task("panda-press", "Panda presses a 20 kN/m table at 10 N while sliding 0.1 m",
         "panda", "arm", PressConfig(), _press("panda"), (0, 1), (2,), _ARM),
    Task("ur5-press", "UR5 presses a 20 kN/m table at 10 N while sliding 0.1 m", "ur5",
         "arm", PressConfig(), _press("ur5"), (0, 1), (2,), _ARM),
    Task("stiffness-step-2dof", "the wall-slide task; the wall's stiffness jumps 10x at "
         "half the run", "planar-2dof", "wall2", StiffnessStepConfig(),
         _wall_family(contact.stiffness_step_task), (1,), (0,), _PLANAR),
)}


# ------------------------------------------------------------------ controllers
@dataclass(frozen=True)
class ControllerAdapter:
    """How one controller class runs on a task: what it ``needs`` (capabilities), its gains
    section for a task (``gains(task)``), and ``make(task, setup, cfg) -> Controller`` from
    the task's nominal model and ``cfg.controller``. ``reference(task, setup, cfg)``: the
    reference it reads where not the task's own; ``sim(task)``: a sim section it needs."""

    name: str
    summary: str
    cls: type
    source: str
    needs: frozenset
    gains: Callable
    make: Callable
    reference: Callable | None = None
    sim: Callable | None = None
    families: tuple = ("wall2", "surface3", "arm", "plane")


def _nominal(setup, cfg):
    return nominal_robot(setup.robot, cfg.nominal)


def _planar(task) -> bool:
    return task.family == "wall2"


# generic task-space laws: the baseline's gains on the planar wall, ModalGains elsewhere
_OSC_2D = ModalForceGains(natural_frequency=(12.0, 12.0), damping_ratio=(1.0, 1.0),
                          force_kp=(0.5, 0.0), force_ki=(20.0, 0.0))


def _impedance(task, s, cfg):
    nom = _nominal(s, cfg)
    g = cfg.controller
    if isinstance(g, ModalGains):
        g = ImpedanceGains.from_modal(nom, s.q0, g)
    return CartesianImpedance(nom, g)


def _parallel(task, s, cfg):
    nom = _nominal(s, cfg)
    g = cfg.controller
    if isinstance(g, ModalForceGains):
        g = ParallelForceGains.from_modal(nom, s.q0, g)
    return ParallelForcePosition(nom, g)


def _paper_a(cls):
    return lambda task, s, cfg: cls(_nominal(s, cfg), cfg.controller,
                                    force_axes=list(task.force_axes))


def _point_masses(nominal) -> tuple[float, float]:
    """Point masses at the elbow and the tip with the same gravity torques as the nominal
    arm's uniform rods (``m2/2`` at the tip, ``m1/2 + m2/2`` at the elbow)."""
    m1, m2 = (float(I.mass) for I in list(nominal.model.inertias)[1:3])
    return 0.5 * (m1 + m2), 0.5 * m2


def _robust_gains(task):
    """Paper C's gains for this task: ``θ₀`` from the task's own arm and wall, and the
    uncertainty bounds ``K`` at the paper's *relative* size (§V: ``K_i / θ₀_i`` of 0.4,
    0.27, 1.2, 0.8). The paper's absolute ``K`` belong to its 4 kg / 2 kg arm on an 800 N/m
    wall: on the 1 kg rods and a 5 kN/m wall its ``m/k̂_e`` bound would be five times the
    parameter itself, and the sat term then dominates the law (measured: no contact, 1.6 N
    RMS force error, chattering 2.8e4 N m/s; with the relative bounds 0.24 N and 450)."""
    cfg = task.config
    nom = nominal_robot(task.setup(cfg).robot, NominalConfig())
    m1, m2 = _point_masses(nom)
    k = cfg.environment.stiffness
    theta0 = np.array([m1, m1 / k, m2, m2 / k])
    paper = RobustHybridGains()
    relative = np.asarray(paper.K) / np.asarray(paper.theta0)
    return RobustHybridGains(theta0=tuple(theta0), K=tuple(theta0 * relative))


def _robust(task, s, cfg):
    """Paper C on the planar wall: its point-mass regressor with the known link lengths;
    ``θ₀`` from the section, told through the ``nominal`` section as in Paper C's own
    scenarios (:func:`~forcelab.studies.robust_hybrid.scenarios.told_theta0`), the measured
    stiffness where a press measured it)."""
    gains = dataclasses.replace(cfg.controller, theta0=told_theta0(
        cfg.controller.theta0, cfg.nominal, cfg.environment.stiffness, s.measured_stiffness))
    return RobustHybridMotionForce(PointMass2LinkRegressor(cfg.robot.lengths), gains,
                                   frame=ComplianceFrame(0.0), selection=[0.0, 1.0])


def _robust_reference(task, s, cfg):
    """The task's reference as Paper C's :class:`HybridTask` (it needs ``ḟ_d``, ``f̈_d``)."""
    ref = s.reference
    return HybridTask(ComplianceFrame(0.0), position=ref.position, force=ref.force,
                      selection=[0.0, 1.0],
                      surface=[believed_offset(s.environment.offset, cfg.nominal), 0.0],
                      stiffness=cfg.environment.stiffness)


def _hinf(task, s, cfg):
    return zhou.make_controller(cfg, zhou.task_a)


_A = frozenset({"compliant contact", "task-space reference", "joint torque sensors",
                "non-redundant position task"})
_B = frozenset({"rigid constraint", "harmonic drive", "joint-space reference"})

CONTROLLERS: dict[str, ControllerAdapter] = {c.name: c for c in (
    ControllerAdapter(
        "impedance", "Hogan impedance with force feed-forward, no force sensor",
        CartesianImpedance, "baseline", frozenset({"compliant contact",
                                                   "task-space reference"}),
        lambda t: ImpedanceGains() if _planar(t) else ModalGains(), _impedance),
    ControllerAdapter(
        "parallel-force", "parallel force/position: PI force on the wrist F/T + PD position",
        ParallelForcePosition, "baseline",
        frozenset({"compliant contact", "task-space reference", "wrist F/T sensor"}),
        lambda t: ParallelForceGains() if _planar(t) else ModalForceGains(), _parallel),
    ControllerAdapter(
        "osc", "Khatib operational-space control shaped by Lambda(q), PI force loop",
        OperationalSpaceControl, "baseline",
        frozenset({"compliant contact", "task-space reference", "wrist F/T sensor"}),
        lambda t: _OSC_2D if _planar(t) else ModalForceGains(),
        lambda t, s, cfg: OperationalSpaceControl(_nominal(s, cfg), cfg.controller)),
    ControllerAdapter(
        "joint-pd", "joint PD + gravity compensation (motion only, no force input)",
        JointPDGravity, "baseline", frozenset({"joint-space reference"}),
        lambda t: JointPDGains(), lambda t, s, cfg: JointPDGravity(_nominal(s, cfg),
                                                                    cfg.controller)),
    ControllerAdapter(
        "hybrid-rbf", "Paper A Method 1: decentralized hybrid, adaptive-RBF force soft sensor",
        DecentralizedHybridRBF, "Paper A", _A, lambda t: HybridRBFGains(),
        _paper_a(DecentralizedHybridRBF)),
    ControllerAdapter(
        "hybrid-rbf-improved", "Paper A Method 1, soft sensor also taught by the momentum "
        "residual", DecentralizedHybridRBFImproved, "Paper A", _A,
        lambda t: HybridRBFImprovedGains(), _paper_a(DecentralizedHybridRBFImproved)),
    ControllerAdapter(
        "hybrid-observer", "Paper A's baseline [15]: Method 1's structure on the joint-torque "
        "observer", DecentralizedHybridObserver, "Paper A", _A,
        lambda t: HybridObserverGains(), _paper_a(DecentralizedHybridObserver)),
    ControllerAdapter(
        "impedance-fuzzy", "Paper A Method 2: impedance inner / fuzzy-prediction force outer "
        "loop", ImpedanceFuzzyForce, "Paper A", _A, lambda t: ImpedanceFuzzyGains(),
        _paper_a(ImpedanceFuzzyForce)),
    ControllerAdapter(
        "impedance-fuzzy-improved", "Paper A Method 2, soft sensor also taught by the "
        "momentum residual", ImpedanceFuzzyForceImproved, "Paper A", _A,
        lambda t: ImpedanceFuzzyImprovedGains(), _paper_a(ImpedanceFuzzyForceImproved)),
    ControllerAdapter(
        "robust-hybrid", "Paper C: robust hybrid motion/force, sat law, point-mass regressor",
        RobustHybridMotionForce, "Paper C",
        frozenset({"compliant contact", "task-space reference", "wrist F/T sensor",
                   "2-link planar regressor"}),
        _robust_gains, _robust, reference=_robust_reference),
    ControllerAdapter(
        "hinf", "Paper B: non-fragile H-infinity DOF + RBF, the paper's adaptation gains",
        NonFragileHinfDecentralized, "Paper B", _B, lambda t: NonFragileHinfGains(), _hinf),
    ControllerAdapter(
        "hinf-improved", "Paper B, adaptation gains rescaled to our LMI certificate",
        NonFragileHinfDecentralized, "Paper B", _B, lambda t: zhou.AdaptiveImproved(), _hinf),
    ControllerAdapter(
        "hinf-hybrid", "Paper B's improved joint loop on the tangent + force loop along "
        "J_phi^T on the torsion estimate (2 kHz)", NonFragileHinfHybrid, "Paper B", _B,
        lambda t: zhou.HybridImproved(), _hinf, sim=lambda t: zhou.HybridSimConfig()),
    ControllerAdapter(
        "adaptive-admittance", "Paper D: adaptive admittance of a 2-DOF exoskeleton",
        AdaptiveAdmittance, "Paper D", frozenset({"human partner"}),
        lambda t: AdmittanceGains(),
        lambda t, s, cfg: AdaptiveAdmittance(_nominal(s, cfg), cfg.controller)),
)}


# ------------------------------------------------------------------ the public API
def task_names() -> list[str]:
    """The common tasks, in table order."""
    return list(TASKS)


def controller_names() -> list[str]:
    """The controllers, in table order."""
    return list(CONTROLLERS)


def get_task(name: str) -> Task:
    if name not in TASKS:
        raise unknown("comparison task", name, TASKS)
    return TASKS[name]


def get_controller(name: str) -> ControllerAdapter:
    if name not in CONTROLLERS:
        raise unknown("comparison controller", name, CONTROLLERS)
    return CONTROLLERS[name]


def supported(task: str, controller: str, plant: str | None = None) -> str | None:
    """``None`` if ``controller`` runs on ``task`` (on ``plant``, if given), else the reason
    (``"needs a wrist F/T sensor"``, ``"2-link regressor only …"``, ``"model plant only:
    …"``). ``ValueError`` for an unknown task, controller or plant name."""
    t, c = get_task(task), get_controller(controller)
    if plant is not None:
        if plant not in PLANTS:
            raise unknown("plant", plant, PLANTS)
        if plant not in t.plants:
            return t.plant_notes.get(plant, f"{task} runs on {', '.join(t.plants)} only")
    missing = [k for k in CAPABILITIES if k in c.needs and k not in t.capabilities]
    if missing:
        return "; ".join(CAPABILITIES[k] for k in missing)
    return None


def _build(task: Task, adapter: ControllerAdapter, name: str, cfg, plant_kind: str) -> Setup:
    s = task.setup(cfg)
    plant = make_plant(plant_kind, s.robot, s.environment, cfg.plant,
                       transmission=s.transmission)
    s = dataclasses.replace(s, measured_stiffness=measured_stiffness(
        plant, s.q0, lambda: peak_force(s.reference, cfg.sim.duration)))
    ctl = adapter.make(task, s, cfg)
    ref = adapter.reference(task, s, cfg) if adapter.reference is not None else s.reference
    meta = {"motion_axes": list(task.motion_axes), "force_axes": list(task.force_axes),
            "task": task.name, "controller": adapter.name, **s.meta}
    if isinstance(ctl, NonFragileHinfDecentralized):
        syn = zhou.certified(cfg.synthesis.leak, cfg.synthesis.disk_centre,
                             cfg.synthesis.disk_radius)
        meta |= {"synthesis_status": syn.status, "synthesis_gamma": syn.gamma,
                 "synthesis_verification": syn.verification.summary()}
    return Setup(plant, ctl, ref, cfg.sim.duration, cfg.sim.dt_control, cfg.sim.substeps,
                 s.sensors, q0=s.q0, meta=meta)


def scenario(task: str, controller: str) -> Scenario:
    """The scenario ``"<task>/<controller>"``: the task's configuration sections with the
    controller's gains dataclass as its ``controller`` section (and the sim section it
    needs, Paper B's hybrid law: 2 kHz). Its ``-realistic`` twin is
    ``forcelab.scenario.realistic(scenario(task, controller))``.

    ``ValueError`` naming the unknown name, or what the task lacks for the controller.
    """
    t, c = get_task(task), get_controller(controller)
    reason = supported(task, controller)
    if reason is not None:
        raise ValueError(f"{controller} does not run on {task}: {reason}")
    cfg = dataclasses.replace(t.config, controller=c.gains(t))
    if c.sim is not None:
        cfg = dataclasses.replace(cfg, sim=c.sim(t))
    name = f"{task}/{controller}"
    summary = f"{c.summary} — on {t.name}: {t.summary}"
    return Scenario(name, summary, cfg,
                    lambda cfg, plant, _t=t, _c=c, _n=name: _build(_t, _c, _n, cfg, plant),
                    plants=t.plants)


def position_unit(task: str) -> str:
    """What the position error of ``task`` is measured on: ``"task y [m]"``, ``"joints
    [rad]"``."""
    t = get_task(task)
    if t.joint_space:
        return "joints [rad]"
    return "task " + ", ".join("xyz"[j] for j in t.motion_axes) + " [m]"


__all__ = ["CAPABILITIES", "TASKS", "CONTROLLERS", "Task", "TaskSetup", "ControllerAdapter",
           "task_names", "controller_names", "supported", "scenario", "position_unit"]
