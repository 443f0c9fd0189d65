"""What one scenario is: a named, configurable closed-loop experiment; and a reproduce group.

A :class:`Scenario` pairs a default configuration (a frozen dataclass of sections, see
:mod:`forcelab.config`) with a builder ``(cfg, plant_kind) -> Setup``. The studies in
:mod:`forcelab.studies` define them; the catalog :mod:`forcelab.scenarios` finds them by name.
Nothing here knows a paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np

from forcelab.config import apply_overrides, flatten, to_dict, validate
from forcelab.faults import Faults
from forcelab.identified import identified_setup
from forcelab.safety import Safety
from forcelab.sections import PLANTS, told_stiffness
from forcelab.sim.simulate import interrupts_kept, simulate
from forcelab.stability.check import pre_run
from forcelab.stability.core import Contact
from forcelab.validation import choice


@dataclass
class Setup:
    """Everything :func:`forcelab.simulate` needs, built from a scenario's configuration.

    ``faults`` (a :class:`~forcelab.faults.Faults`, ``None``: none), ``safety`` (a
    :class:`~forcelab.safety.Safety`, ``None``: the defaults of the plant's arm) and
    ``max_speed`` (the divergence bound [rad/s]) are attached by :meth:`Scenario.setup`
    from the configuration's ``faults``, ``safety`` and ``sim`` sections; ``contact`` (a
    :class:`~forcelab.stability.Contact`, the environment the pre-run stability check is
    told about) from its ``environment`` section (:func:`told_contact`); ``stability``
    (``"warn"``, ``"strict"`` or ``False``) and ``compiled`` (the whole-run kernel where the
    run allows it) are :func:`forcelab.simulate`'s.
    """

    plant: Any
    controller: Any
    reference: Callable
    duration: float
    dt_control: float
    substeps: int = 1
    sensors: Any = None
    q0: Any = None
    v0: Any = None
    meta: dict = field(default_factory=dict)
    faults: Any = None
    safety: Any = None
    max_speed: float = 200.0
    contact: Any = None
    stability: Any = "warn"
    compiled: bool = True

    def simulate(self, seed: int = 0, progress=None, meta: dict | None = None):
        """Run this closed loop once with :func:`forcelab.simulate` (same arguments), under
        its ``faults`` and ``safety``."""
        return simulate(self.plant, self.controller, self.reference, self.duration,
                        self.dt_control, self.substeps, seed=seed, sensors=self.sensors,
                        q0=self.q0, v0=self.v0, progress=progress,
                        meta={**self.meta, **(meta or {})}, faults=self.faults,
                        safety=self.safety, max_speed=self.max_speed,
                        stability=self.stability, contact=self.contact,
                        compiled=self.compiled)

    def check_stability(self):
        """The pre-run stability check's :class:`~forcelab.stability.check.Finding` for this
        closed loop, as :func:`forcelab.simulate` makes it before the first tick: the
        controller linearised at the start configuration (``q0``, else the plant's present
        one) against the told ``contact``, with ``dt_control`` and the faults' command
        delay. Reads, never changes, the controller and the plant."""
        q = self.q0 if self.q0 is not None else self.plant.observe(np.zeros(self.plant.nq)).q
        ref0 = self.reference(0.0)
        delay = int(getattr(self.faults, "delay_ticks", 0) or 0) if self.faults else 0
        return pre_run(self.controller, q, self.dt_control, self.contact, ref0.f, delay)


@dataclass(frozen=True)
class Scenario:
    """A named experiment: a default configuration and a builder ``(cfg, plant) -> Setup``."""

    name: str
    summary: str
    config: Any
    build: Callable
    plants: tuple = PLANTS

    def configure(self, overrides: dict | None = None):
        """The default configuration with dotted-key ``overrides`` applied (validated)."""
        return apply_overrides(self.config, overrides)

    def setup(self, cfg=None, plant: str = "model") -> Setup:
        """The closed loop built from ``cfg`` (default: the scenario's own configuration),
        after every field is checked against its declared range (:func:`validate`), on the
        identified model where ``nominal.source = "identified"``
        (:func:`~forcelab.identified.identified_setup`), with the configuration's ``faults``
        and ``safety`` attached (``ValueError`` where a fault
        does not apply)."""
        choice(plant, self.plants, "plant")
        cfg = validate(self.config if cfg is None else cfg)
        try:
            with np.errstate(over="raise", invalid="raise", divide="raise"):
                setup = identified_setup(self.build, cfg, plant, self.name)
        except (FloatingPointError, OverflowError, ZeroDivisionError) as exc:
            changed = ", ".join(f"{k} = {v!r}" for k, v in changed_values(self.config, cfg))
            raise ValueError(f"{self.name}: no finite closed loop can be built ({exc}) with "
                             f"{changed or 'the default configuration'}") from None
        faults = getattr(cfg, "faults", None)
        if faults is not None:
            setup.faults = faults if isinstance(faults, Faults) else Faults.from_config(faults)
            try:
                setup.faults.check(setup.plant)
            except ValueError as exc:
                raise ValueError(f"{self.name}: {exc}") from None
        safety = getattr(cfg, "safety", None)
        if safety is not None:
            setup.safety = safety if isinstance(safety, Safety) else Safety.from_config(safety)
        sim = getattr(cfg, "sim", None)
        setup.max_speed = getattr(sim, "max_speed", setup.max_speed)
        if setup.contact is None:
            setup.contact = told_contact(cfg)
        return setup

    @interrupts_kept
    def run(self, overrides: dict | None = None, plant: str = "model", seed: int = 0,
            progress=None, stability="warn"):
        """Configure (overrides applied once), build and simulate; a :class:`SimResult`.
        ``stability`` is :func:`forcelab.simulate`'s (the pre-run check: ``"warn"``,
        ``"strict"`` or ``False``).

        Raises ``ValueError`` for an unknown plant or override key (and, under
        ``stability="strict"``, :class:`~forcelab.stability.check.UnstableGains` for gains
        the check finds unstable or short of margin), and
        :class:`~forcelab.SimulationDiverged` (with the partial result) if the run diverges,
        :class:`~forcelab.SafeStop` (likewise) if injected faults stop it.
        """
        cfg = self.configure(overrides)
        setup = self.setup(cfg, plant)
        setup.stability = stability
        return setup.simulate(seed, progress, {"scenario": self.name, "plant": plant,
                                               "config": to_dict(cfg)})


def told_contact(cfg) -> Contact | None:
    """The contact a scenario's configuration describes, as the controller is told it: the
    ``environment`` section's ``stiffness`` [N/m] (× ``nominal.stiffness_scale`` where the
    section has one, :func:`~forcelab.sections.told_stiffness`) and ``damping`` [N s/m];
    ``None`` where the section states no stiffness (a rigid constraint, a human arm, free
    space). Read from the configuration, never from the plant."""
    env = getattr(cfg, "environment", None)
    k = getattr(env, "stiffness", None)
    if isinstance(k, bool) or not isinstance(k, (int, float)) or not 0 < k < math.inf:
        return None
    d = getattr(env, "damping", 0.0)
    ok = isinstance(d, (int, float)) and not isinstance(d, bool) and 0 <= d < math.inf
    nominal = getattr(cfg, "nominal", None)
    told = told_stiffness(k, nominal) if hasattr(nominal, "stiffness_scale") else float(k)
    return Contact(told, float(d) if ok else 0.0) if 0 < told < math.inf else None


def changed_values(default, cfg) -> list[tuple[str, Any]]:
    """``[(key, value)]`` of the fields of ``cfg`` that differ from ``default``'s."""
    base = {p.key: p.value for p in flatten(default)}
    return [(p.key, p.value) for p in flatten(cfg) if base.get(p.key, p.value) != p.value]


@dataclass(frozen=True)
class Group:
    """A reproduce group: ``reproduce(out_dir, progress, plant) -> markdown summary``.

    ``claims``: the :class:`~forcelab.report.claims.Claim` objects its report judges, so that a
    group that fails before judging them still lists them, as not measured. ``cost``: the
    group's reproduce time in minutes on the 2-core development machine (measured
    2026-12-22, ``docs/performance.md``; only their order matters): a parallel reproduce
    starts the costliest groups first, so that the longest is not the last to start; it
    changes nothing of what is written."""

    name: str
    summary: str
    reproduce: Callable
    claims: tuple = ()
    cost: float = 1.0


#: The mild condition (the first round's realistic one): the controller's masses are all
#: 10 % low, it is told the environment 25 % stiffer and the drive 5 % stiffer than true;
#: encoders 1e-5 rad and the wrist sensor 0.05 N of noise.
MILD = {"nominal.mass_scale": 1.0 / 1.1, "nominal.stiffness_scale": 1.0 / 0.8,
        "nominal.drive_scale": 1.0 / 1.05}
MILD_NOISE = {"sensors.encoder_noise_std": 1e-5, "sensors.force_noise_std": 0.05}

#: The realistic condition: what a real cell gets wrong. The controller's model: the mild
#: condition's errors, plus each link's mass off by 5 % (one standard deviation, seeded) and
#: its centre of mass by 5 mm per axis; the surface or constraint 2 mm deeper than it is
#: (along the push direction). The sensors: an F/T bias of 0.1 N on every axis (a sensor
#: zeroed some minutes ago). The plant: joint friction that no controller models
#: (0.02 N m s/rad viscous, 0.05 N m Coulomb). Noise (never lowered): encoders (link and
#: motor side) 1e-5 rad; the velocity 0.014 rad/s, that of a drive differencing those
#: encoders at 1 kHz (√2 · 1e-5 / 1e-3; differencing at the control period itself is
#: ``sensors.velocity_from_encoders``, which at Paper D's 25 Hz adds a 20 ms lag); wrist
#: sensor 0.05 N; joint-torque sensors 0.02 N m. Where a key is not in a scenario's
#: configuration it does not apply.
REALISTIC = {**MILD, "nominal.mass_spread": 0.05, "nominal.com_offset": 0.005,
             "nominal.surface_offset": 0.002, "sensors.force_bias": 0.1,
             "plant.viscous_friction": 0.02, "plant.coulomb_friction": 0.05}
REALISTIC_NOISE = {**MILD_NOISE, "sensors.motor_encoder_noise_std": 1e-5,
                   "sensors.velocity_noise_std": 0.014, "sensors.torque_noise_std": 0.02}
#: The named levels of :func:`realistic_overrides`.
LEVELS = {"mild": (MILD, MILD_NOISE), "realistic": (REALISTIC, REALISTIC_NOISE)}


def realistic_overrides(config, level: str = "realistic") -> dict:
    """The overrides of ``level`` (:data:`LEVELS`: ``"realistic"``, ``"mild"``) that
    ``config`` has keys for (noise: never lowered)."""
    fixed, noise = LEVELS[choice(level, tuple(LEVELS), "condition level")]
    values = {p.key: p.value for p in flatten(config)}
    out = {k: v for k, v in fixed.items() if k in values}
    out |= {k: max(v, values[k]) for k, v in noise.items() if k in values}
    return out


def realistic(scenario: Scenario) -> Scenario:
    """The ``<name>-realistic`` twin of a scenario: the same task and controller under the
    realistic condition (:func:`realistic_overrides`)."""
    over = realistic_overrides(scenario.config)
    desc = ", ".join(f"{k.split('.')[-1]} {v:.4g}" for k, v in over.items())
    return replace(scenario, name=f"{scenario.name}-realistic",
                   summary=f"{scenario.summary} — realistic condition ({desc})",
                   config=scenario.configure(over))


def index(*scenarios: Scenario, with_realistic: bool = True) -> dict[str, Scenario]:
    """``{name: scenario}`` with each scenario's realistic twin (:func:`realistic`) after it,
    refusing a name given twice."""
    out: dict[str, Scenario] = {}
    twins = [realistic(sc) for sc in scenarios] if with_realistic else []
    for sc in (*scenarios, *twins):
        if sc.name in out:
            raise ValueError(f"scenario {sc.name!r} defined twice")
        out[sc.name] = sc
    return out
