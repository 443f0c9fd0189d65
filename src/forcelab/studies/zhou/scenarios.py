"""Paper B scenarios: harmonic-drive arms on rigid constraints, non-fragile H∞ DOF control.

`zhou-dong-li-nonfragile-hinf-torque-sensorless.txt`, §5. Given by the paper: ``l1 = l2 = 1``
m, ``q(0) = [1, 1]``, ``q̇(0) = 0``, the perturbation structure ``L, M`` with ``F = I``,
``η_f = η_g = 0.002``, ``η_h = 500``, ``λ = 0.002``, the trajectories and forces of Eqs.
(69)–(75). Chosen (named in the config): masses, drive parameters, the disk region, the
leak of ``σ2``, RBF grids, ``g0``, the Baumgarte gains, the duration (10 s) and rates.

The ``controller`` section is the controller's gains dataclass (``NonFragileHinfGains`` or a
subclass; a ``NonFragileHinfHybridGains`` builds the hybrid variant). The controller gets its
own nominal robot, drive and constraint, built from the same config values as the plant's.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from forcelab import robots
from forcelab.config import NEGATIVE, NONNEG, POSITIVE, param, section
from forcelab.controllers.nonfragile_hinf import (
    DOFDesign,
    NonFragileHinfDecentralized,
    NonFragileHinfGains,
    NonFragileHinfHybrid,
    NonFragileHinfHybridGains,
)
from forcelab.environments import FreeSpace, config_a_plane, config_b_cylinder
from forcelab.estimators import FreeSpaceTorqueTable
from forcelab.faults import Faults
from forcelab.references import Constant, Sine, TrajectoryReference
from forcelab.references.signals import Signal
from forcelab.safety import Safety
from forcelab.scenario import Scenario, Setup, index
from forcelab.sections import (PlantConfig, SensorsConfig, SimConfig, SurfaceNominal,
                               make_plant, make_sensors, nominal_robot)
from forcelab.sensors import Sensors
from forcelab.sim.simulate import SimulationDiverged, simulate
from forcelab.studies.zhou.designs import certified
from forcelab.studies.zhou.problem import ZHOU_PRINTED_GAINS, section5_perturbation
from forcelab.transmissions import HarmonicDrive


# ------------------------------------------------------------------ configuration
@dataclass(frozen=True)
class ZhouSimConfig(SimConfig):
    """Paper B's runs. The divergence bound is 20 rad/s, not the generic 200: about three
    times the fastest joint of a run that tracks (6.33 rad/s, configuration a's start, whose
    initial velocity error is π rad/s; configuration b 1.99 rad/s). The faithful §V gains on
    configuration a leave their task (|q − q_d| 0.36 rad over the first 3 s, 1.04 rad over
    3–4 s, on every kernel) and then whirl, and whether the whirl crosses 200 rad/s within
    10 s hangs on the CPU (5.13 s SkylakeX, 5.22 s Haswell, 6.18 s Sandybridge on an Intel
    machine; never, peaking at 91–134 rad/s, under Haswell or Sandybridge on an AMD EPYC). It
    crosses 20 rad/s at 3.95 s on both kernels of the latter (issue 23, portable results)."""

    duration: float = param(10.0, "s", "simulated time (chosen; the paper's plots are not legible)",
                            check=POSITIVE)
    dt_control: float = param(1e-3, "s", "control period", check=POSITIVE)
    substeps: int = param(2, "", "RK4 plant steps per control period (stiff drive)")
    max_speed: float = param(20.0, "rad/s", "a joint speed above this ends the run as "
                             "diverged (see the class docstring)", check=POSITIVE)


@dataclass(frozen=True)
class HybridSimConfig(ZhouSimConfig):
    """2 kHz: the wave-generator compliance passes a command step straight to the link torque,
    so each held command leaves a within-sample sawtooth in λ ∝ the step (``docs/zhou.md``)."""

    dt_control: float = param(5e-4, "s", "control period (2 kHz, see the class docstring)",
                              check=POSITIVE)
    substeps: int = param(1, "", "RK4 plant steps per control period (h = 0.5 ms as before)")


@dataclass(frozen=True)
class ArmConfig:
    lengths: tuple = param((1.0, 1.0), "m", "link lengths l1, l2 (§5)", check=POSITIVE)
    masses: tuple = param((1.0, 1.0), "kg", "link masses, uniform rods (chosen)", check=POSITIVE)


@dataclass(frozen=True)
class DriveConfig:
    ratio: float = param(100.0, "", "gear ratio δ (chosen)", check=POSITIVE)
    motor_inertia: float = param(1e-5, "kg m^2", "motor inertia, motor side (chosen)",
                                 check=POSITIVE)
    motor_damping: float = param(1e-4, "N m s/rad", "motor viscous damping (chosen)", check=NONNEG)
    L_fo: float = param(1e4, "N m/rad", "flexspline stiffness at zero torque (chosen)",
                        check=POSITIVE)
    a_f: float = param(0.02, "1/(N m)", "flexspline stiffening, Eq. (7) (chosen)", check=POSITIVE)
    L_go: float = param(5.0, "N m/rad", "wave-generator stiffness, motor side, Eq. (10) (chosen)",
                        check=POSITIVE)
    a_g: float = param(10.0, "1/(N m)", "wave-generator stiffening (chosen)", check=POSITIVE)
    torsion_damping: float = param(20.0, "N m s/rad", "structural damping of the torsion (chosen)",
                                   check=NONNEG)


@dataclass(frozen=True)
class ZhouSensorsConfig(SensorsConfig):
    motor_encoder_noise_std: float = param(0.0, "rad", "motor-side encoder noise (motor side)",
                                           check=NONNEG)


@dataclass(frozen=True)
class ConstraintConfig:
    baumgarte_alpha: float = param(20.0, "1/s", "constraint stabilisation (plant)", check=NONNEG)
    baumgarte_beta: float = param(20.0, "1/s", "", check=NONNEG)


@dataclass(frozen=True)
class SynthesisConfig:
    disk_centre: float = param(-12.0, "1/s", "pole disk D(q, r) centre q (chosen)", check=NEGATIVE)
    disk_radius: float = param(10.0, "1/s", "pole disk radius r (chosen)", check=POSITIVE)
    leak: float = param(1.0, "1/s", "leak of σ2 that makes Eq. (21) stabilisable (ours)",
                        check=POSITIVE)
    perturbation_F: float = param(1.0, "", "F_a = F_b = F_c = F_d = F·I in the loop (§5: I)",
                                  check=NONNEG)


@dataclass(frozen=True)
class AdaptiveImproved(NonFragileHinfGains):
    """Adaptation gains rescaled to our certificate's ``s = e₄ᵀ(Y ξ + N x_c)``.

    §5's ``η_h = 500`` is relative to the paper's (unprinted) ``Y, N``; with ours it moves
    ``ĥ`` by ~500 rad/s² per second and configuration a diverges (see ``docs/zhou.md``).
    """

    eta_f: float = param(0.2, "", "Eq. (35) gain (rescaled, ours)", check=NONNEG)
    eta_g: float = param(2e-4, "", "Eq. (36) gain (rescaled, ours)", check=NONNEG)
    eta_h: float = param(0.05, "", "Eq. (37) gain (rescaled, ours)", check=NONNEG)
    lam: float = param(0.2, "", "Eq. (38) gain (rescaled, ours)", check=NONNEG)


@dataclass(frozen=True)
class ForceImproved(AdaptiveImproved):
    """:class:`AdaptiveImproved` with the force loop on the Eq. (15) estimate (ours)."""

    force_gain: float = param(100.0, "1/s", "k_F of the improved force loop (ours, not in paper)",
                              check=NONNEG)


@dataclass(frozen=True)
class HybridImproved(NonFragileHinfHybridGains):
    """The hybrid controller's gains with :class:`AdaptiveImproved`'s adaptation gains (the
    same values: its joint loop is ``-improved``'s)."""

    eta_f: float = param(0.2, "", "Eq. (35) gain (rescaled, ours)", check=NONNEG)
    eta_g: float = param(2e-4, "", "Eq. (36) gain (rescaled, ours)", check=NONNEG)
    eta_h: float = param(0.05, "", "Eq. (37) gain (rescaled, ours)", check=NONNEG)
    lam: float = param(0.2, "", "Eq. (38) gain (rescaled, ours)", check=NONNEG)


@dataclass(frozen=True)
class ForceLoopConfig:
    calibration: bool = param(True, "", "τ_fo of Eq. (15) from a free-space run of the same "
                              "motion (else the RBF subsystem model)")


@dataclass(frozen=True)
class TaskA:
    f_d: float = param(10.0, "N", "desired force on the plane, Eq. (72)")
    offset: float = param(1.0, "m", "plane x = offset, Eq. (69)")


@dataclass(frozen=True)
class TaskB:
    f_d: float = param(6.0, "N", "desired force on the cylinder, Eq. (75)")
    radius: float = param(1.5, "m", "cylinder radius (§5)", check=POSITIVE)


@dataclass(frozen=True)
class ZhouNominal(SurfaceNominal):
    """Paper B's controller and estimator are told the arm (:class:`NominalConfig`'s keys),
    the constraint (``surface_offset``: where it believes the plane or cylinder is, see
    :func:`believed`) and the drive: its compliances ``1/L_fo``, ``1/L_go`` ×
    ``drive_scale`` (1: exact)."""

    drive_scale: float = param(1.0, "", "flexspline and wave-generator compliance of the "
                               "controller's drive model / true", check=POSITIVE)


@dataclass(frozen=True)
class _ZhouBase:
    sim: ZhouSimConfig = section(ZhouSimConfig)
    robot: ArmConfig = section(ArmConfig)
    drive: DriveConfig = section(DriveConfig)
    sensors: ZhouSensorsConfig = section(ZhouSensorsConfig)
    plant: PlantConfig = section(PlantConfig)
    constraint: ConstraintConfig = section(ConstraintConfig)
    synthesis: SynthesisConfig = section(SynthesisConfig)
    controller: NonFragileHinfGains = section(NonFragileHinfGains)
    nominal: ZhouNominal = section(ZhouNominal)
    faults: Faults = section(Faults)
    safety: Safety = section(Safety)


@dataclass(frozen=True)
class ZhouAConfig(_ZhouBase):
    task: TaskA = section(TaskA)


@dataclass(frozen=True)
class ZhouBConfig(_ZhouBase):
    task: TaskB = section(TaskB)


@dataclass(frozen=True)
class ZhouAImprovedConfig(ZhouAConfig):
    controller: AdaptiveImproved = section(AdaptiveImproved)


@dataclass(frozen=True)
class ZhouBImprovedConfig(ZhouBConfig):
    controller: AdaptiveImproved = section(AdaptiveImproved)


@dataclass(frozen=True)
class ZhouAForceConfig(ZhouAImprovedConfig):
    controller: ForceImproved = section(ForceImproved)
    force: ForceLoopConfig = section(ForceLoopConfig)


@dataclass(frozen=True)
class ZhouBForceConfig(ZhouBImprovedConfig):
    controller: ForceImproved = section(ForceImproved)
    force: ForceLoopConfig = section(ForceLoopConfig)


@dataclass(frozen=True)
class ZhouAHybridConfig(ZhouAImprovedConfig):
    sim: HybridSimConfig = section(HybridSimConfig)
    controller: HybridImproved = section(HybridImproved)


@dataclass(frozen=True)
class ZhouBHybridConfig(ZhouBImprovedConfig):
    sim: HybridSimConfig = section(HybridSimConfig)
    controller: HybridImproved = section(HybridImproved)


# ------------------------------------------------------------------ references
class ConfigAElbow(Signal):
    """Eq. (71) in relative angles: ``q2d = arccos((offset − l1 cos q1d)/l2) − q1d``."""

    def __init__(self, q1: Signal, l1: float, l2: float, offset: float):
        self.q1, self.l1, self.l2, self.c = q1, l1, l2, offset
        self._last = (None, None)

    def _eval(self, t):
        """``(u, u̇, ü, q1d, q̇1d, q̈1d)`` at ``t``, ``u = (offset − l1 cos q1d)/l2``; the last
        time's kept: a reference tick asks ``value``, ``d1``, ``d2`` at one ``t`` (one
        evaluation, not three; the same floats)."""
        t_last, out = self._last
        if t_last is not None and t == t_last:
            return out
        q, qd, qdd = self.q1.value(t), self.q1.d1(t), self.q1.d2(t)
        u = (self.c - self.l1 * math.cos(q)) / self.l2
        ud = self.l1 * math.sin(q) * qd / self.l2
        udd = self.l1 * (math.cos(q) * qd**2 + math.sin(q) * qdd) / self.l2
        out = (u, ud, udd, q, qd, qdd)
        self._last = (t, out)
        return out

    def _u(self, t):
        return self._eval(t)[:3]

    def value(self, t):
        u, _, _, q, _, _ = self._eval(t)
        return math.acos(u) - q

    def d1(self, t):
        u, ud, _, _, qd, _ = self._eval(t)
        return -ud / math.sqrt(1 - u * u) - qd

    def d2(self, t):
        u, ud, udd, _, _, qdd = self._eval(t)
        w = 1 - u * u
        return -udd / math.sqrt(w) - u * ud**2 / w**1.5 - qdd

    def sample3(self, times):
        """``value``, ``d1``, ``d2`` at each of ``times`` from one evaluation a time (the
        same floats as the three calls)."""
        out = np.empty((3, times.size))
        for i, t in enumerate(times.tolist()):
            out[0, i], out[1, i], out[2, i] = self.value(t), self.d1(t), self.d2(t)
        return out[0], out[1], out[2]

    def sample(self, times):
        return self.sample3(times)[:2]


# ------------------------------------------------------------------ builders
def make_drive(cfg: DriveConfig, compliance_scale: float = 1.0) -> HarmonicDrive:
    """The drive of ``cfg``; ``compliance_scale`` multiplies its flexspline and wave-generator
    compliances ``1/L_fo``, ``1/L_go`` (a nominal drive that is off by that factor)."""
    return HarmonicDrive(cfg.ratio, cfg.motor_inertia, cfg.motor_damping,
                         cfg.L_fo / compliance_scale, cfg.a_f, cfg.L_go / compliance_scale,
                         cfg.a_g, cfg.torsion_damping)


@lru_cache(maxsize=8)
def design(synthesis: SynthesisConfig, printed_gains: bool = False) -> DOFDesign:
    """The controller's :class:`DOFDesign` from the stored, re-verified design of its
    parameters (:func:`~forcelab.studies.zhou.designs.certified`; ``printed_gains``: the §5
    printed ``A_c..D_c`` with our ``Y, N``), with §5's perturbation run at ``F·I``."""
    s = synthesis
    res = certified(s.leak, s.disk_centre, s.disk_radius)
    return DOFDesign.from_synthesis(res, s.leak, section5_perturbation(),
                                    s.perturbation_F, ZHOU_PRINTED_GAINS if printed_gains else None)


def make_controller(cfg, task, printed_gains: bool = False,
                    free_space_torque=None) -> NonFragileHinfDecentralized:
    """The controller of ``cfg``: gains = its ``controller`` section (a
    :class:`NonFragileHinfHybridGains` builds the hybrid variant), the cached design of its
    ``synthesis`` section, and its own nominal robot, drive and constraint, built by ``task``
    and :func:`make_drive` from the config values and the ``nominal`` section (fresh objects,
    never the plant's; the constraint geometry is known, Assumption 2)."""
    robot, constraint, _, _ = task(believed(cfg))
    robot = nominal_robot(robot, cfg.nominal)
    drive = make_drive(cfg.drive, cfg.nominal.drive_scale)
    dof = design(cfg.synthesis, printed_gains)
    if isinstance(cfg.controller, NonFragileHinfHybridGains):
        if free_space_torque is not None:
            raise ValueError("the hybrid controller estimates λ without a free-space record")
        return NonFragileHinfHybrid(robot, cfg.controller, drive=drive, design=dof,
                                    constraint=constraint)
    return NonFragileHinfDecentralized(robot, cfg.controller, drive=drive, design=dof,
                                       constraint=constraint, free_space_torque=free_space_torque)


def make_zhou_sensors(cfg: ZhouSensorsConfig) -> Sensors:
    return make_sensors(cfg, cfg.motor_encoder_noise_std)


def task_a(cfg):
    """Robot, constraint, reference and q0 of configuration a."""
    l1, l2 = cfg.robot.lengths
    robot = robots.get("config-a", lengths=cfg.robot.lengths, masses=cfg.robot.masses)
    env = config_a_plane(l1, l2, cfg.task.offset, alpha=cfg.constraint.baumgarte_alpha,
                         beta=cfg.constraint.baumgarte_beta)
    q1 = Sine(0.0, math.sqrt(2.0), math.pi, math.pi / 4)        # cos πt + sin πt, Eq. (70)
    elbow = ConfigAElbow(q1, l1, l2, cfg.task.offset)
    if any(abs(elbow._u(t)[0]) >= 1.0 for t in np.linspace(0.0, 2.0, 201)):   # one period
        raise ValueError(f"task.offset = {cfg.task.offset!r} m: the arm (lengths {l1:g}, "
                         f"{l2:g} m) cannot follow q1d of Eq. (70) on the plane x = offset")
    ref = TrajectoryReference(joint=[q1, elbow],
                              force=[cfg.task.f_d])
    # q(0) = [1, 1] is off the plane; keep q1(0) = 1 and put q2 on it (= q2d(0)).
    q0 = np.array([1.0, elbow.value(0.0)])
    return robot, env, ref, q0


def task_b(cfg):
    """Robot, constraint, reference and q0 of configuration b."""
    l1, l2 = cfg.robot.lengths
    robot = robots.get("config-b", lengths=cfg.robot.lengths, masses=cfg.robot.masses)
    env = config_b_cylinder(l1, l2, cfg.task.radius, alpha=cfg.constraint.baumgarte_alpha,
                            beta=cfg.constraint.baumgarte_beta)
    q2d = math.acos((cfg.task.radius - l1) / l2)               # π/3 for the paper's numbers
    ref = TrajectoryReference(joint=[Sine(0.0, 1.0, 2.0, math.pi / 2), Constant(q2d)],
                              force=[cfg.task.f_d])
    return robot, env, ref, np.array([1.0, q2d])                # q2(0) = 1 projected to π/3


def believed(cfg):
    """``cfg`` with the constraint where the controller believes it is: the plane's
    ``task.offset`` (configuration a) or the cylinder's ``task.radius`` (b) plus
    ``nominal.surface_offset``. The controller's constraint and the joint reference it is
    given (Eq. 71, planned on the plane it knows) come from this; the plant from ``cfg``."""
    shift = cfg.nominal.surface_offset
    if not shift:
        return cfg
    key = "offset" if hasattr(cfg.task, "offset") else "radius"
    task = dataclasses.replace(cfg.task, **{key: getattr(cfg.task, key) + shift})
    return dataclasses.replace(cfg, task=task)


def _setup(cfg, plant_kind, task, printed=False, free_space_torque=None) -> Setup:
    robot, env, _, q0 = task(cfg)
    ref = task(believed(cfg))[2]
    plant = make_plant(plant_kind, robot, env, cfg.plant, transmission=make_drive(cfg.drive))
    ctrl = make_controller(cfg, task, printed, free_space_torque)
    syn = certified(cfg.synthesis.leak, cfg.synthesis.disk_centre, cfg.synthesis.disk_radius)
    return Setup(plant, ctrl, ref, cfg.sim.duration, cfg.sim.dt_control, cfg.sim.substeps,
                 make_zhou_sensors(cfg.sensors), q0=q0,
                 meta={"motion_axes": [], "force_axes": [0], "joint_tracking": True,
                       # the design's solver status and its check on this machine
                       "synthesis_status": syn.status, "synthesis_gamma": syn.gamma,
                       "synthesis_verification": syn.verification.summary()})


def free_space_torque(cfg, task, plant_kind: str = "model"):
    """Eq. (15) read literally: run the same controller and motion without the constraint
    (and without force feed-forward or force loop) on the same kind of true plant, and record
    its Eq. (14) joint-torque estimates (a calibration run of the real arm in free space)."""
    robot, _env, _, q0 = task(cfg)
    ref = task(believed(cfg))[2]
    plant = make_plant(plant_kind, robot, FreeSpace(), cfg.plant, transmission=make_drive(cfg.drive))
    free = dataclasses.replace(cfg, controller=dataclasses.replace(cfg.controller, force_gain=0.0))
    ctrl = make_controller(free, task)
    free_ref = TrajectoryReference(joint=list(ref.joint))
    res = simulate(plant, ctrl, free_ref, cfg.sim.duration, cfg.sim.dt_control,
                   cfg.sim.substeps, sensors=make_zhou_sensors(cfg.sensors), q0=q0)
    return FreeSpaceTorqueTable(res.t, np.column_stack(
        [res[f"diag/tau_fe_est{i + 1}"] for i in range(robot.nq)]))


class RecordedOnFirstUse:
    """``t -> τ_fo(t)`` from :func:`free_space_torque`, recorded at the first call, so that a
    build never simulates; a calibration run that diverges is a ``ValueError`` about it."""

    def __init__(self, cfg, task, plant_kind: str):
        self._args, self._table = (cfg, task, plant_kind), None

    def __call__(self, t: float):
        if self._table is None:
            try:
                self._table = free_space_torque(*self._args)
            except SimulationDiverged as exc:
                raise ValueError(f"the free-space calibration run of τ_fo (Eq. 15) diverged: "
                                 f"{exc}; set force.calibration=false or change the gains"
                                 ) from None
        return self._table(t)


def _force_setup(cfg, plant_kind, task) -> Setup:
    table = RecordedOnFirstUse(cfg, task, plant_kind) if cfg.force.calibration else None
    return _setup(cfg, plant_kind, task, free_space_torque=table)


SCENARIOS = index(
    Scenario("zhou/config-a", "Paper B §5 configuration a: polishing the plane x = 1, "
             "harmonic drives, non-fragile H∞ DOF + RBF, f_d = 10 N", ZhouAConfig(),
             lambda c, p: _setup(c, p, task_a)),
    Scenario("zhou/config-b", "Paper B §5 configuration b: on a cylinder r = 1.5 m, "
             "same controller and parameters, f_d = 6 N", ZhouBConfig(),
             lambda c, p: _setup(c, p, task_b)),
    Scenario("zhou/config-a-printed-gains", "configuration a with the paper's printed "
             "A_c, B_c, C_c, D_c instead of ours", ZhouAConfig(),
             lambda c, p: _setup(c, p, task_a, printed=True)),
    Scenario("zhou/config-a-improved", "configuration a, adaptation gains rescaled to our "
             "LMI certificate (same controller and parameters as config-b-improved)",
             ZhouAImprovedConfig(), lambda c, p: _setup(c, p, task_a)),
    Scenario("zhou/config-b-improved", "configuration b, adaptation gains rescaled to our "
             "LMI certificate", ZhouBImprovedConfig(), lambda c, p: _setup(c, p, task_b)),
    Scenario("zhou/config-a-force-improved", "config-a-improved plus a force loop on the "
             "Eq. (15) estimate with τ_fo recorded in free space (ours)", ZhouAForceConfig(),
             lambda c, p: _force_setup(c, p, task_a)),
    Scenario("zhou/config-b-force-improved", "config-b-improved plus the same force loop",
             ZhouBForceConfig(), lambda c, p: _force_setup(c, p, task_b)),
    Scenario("zhou/config-a-hybrid", "config-a-improved's joint loop on the plane's "
             "tangent, a force loop along J_φᵀ on the torsion estimate (ours)",
             ZhouAHybridConfig(), lambda c, p: _setup(c, p, task_a)),
    Scenario("zhou/config-b-hybrid", "the same hybrid controller and parameters on the "
             "cylinder", ZhouBHybridConfig(), lambda c, p: _setup(c, p, task_b)),
)


def design_parameters() -> list[tuple]:
    """Every ``(leak, disk_centre, disk_radius)`` a scenario builds: the stored designs."""
    return sorted({(s.config.synthesis.leak, s.config.synthesis.disk_centre,
                    s.config.synthesis.disk_radius) for s in SCENARIOS.values()})
