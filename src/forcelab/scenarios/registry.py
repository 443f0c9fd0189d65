"""The scenario registry: named, configurable closed-loop experiments, and reproduce groups."""

from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from forcelab.config import apply_overrides, flatten, to_dict
from forcelab.validation import choice

PLANTS = ("model",)


@dataclass
class Setup:
    """Everything :func:`forcelab.simulate` needs, built from a scenario's configuration."""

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


@dataclass(frozen=True)
class Scenario:
    """A named experiment: a default configuration and a builder ``(cfg, plant) -> Setup``."""

    name: str
    summary: str
    config: Any
    build: Callable
    plants: tuple = PLANTS


@dataclass(frozen=True)
class Group:
    """A reproduce group: ``reproduce(out_dir, progress) -> markdown summary``."""

    name: str
    summary: str
    reproduce: Callable


_SCENARIOS: dict[str, Scenario] = {}
_GROUPS: dict[str, Group] = {}
_loaded = False


def register(scenario: Scenario) -> Scenario:
    if scenario.name in _SCENARIOS:
        raise ValueError(f"scenario {scenario.name!r} registered twice")
    _SCENARIOS[scenario.name] = scenario
    return scenario


def register_group(group: Group) -> Group:
    if group.name in _GROUPS:
        raise ValueError(f"reproduce group {group.name!r} registered twice")
    _GROUPS[group.name] = group
    return group


def _load():
    """Import every module of ``forcelab.scenarios`` once, so each registers itself."""
    global _loaded
    if _loaded:
        return
    _loaded = True
    import forcelab.scenarios as pkg

    for mod in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda m: m.name):
        if mod.name not in ("registry", "common"):
            importlib.import_module(f"forcelab.scenarios.{mod.name}")


def names() -> list[str]:
    """All registered scenario names."""
    _load()
    return sorted(_SCENARIOS)


def get(name: str) -> Scenario:
    _load()
    choice(name, _SCENARIOS, "scenario")
    return _SCENARIOS[name]


def groups() -> dict[str, Group]:
    _load()
    return dict(sorted(_GROUPS.items()))


def describe(name: str) -> list:
    """Every parameter of a scenario: dotted key, default, unit and description."""
    return flatten(get(name).config)


def config(name: str, overrides: dict | None = None):
    """The scenario's configuration with ``overrides`` applied."""
    return apply_overrides(get(name).config, overrides)


def build(name: str, overrides: dict | None = None, plant: str = "model") -> Setup:
    sc = get(name)
    choice(plant, sc.plants, "plant")
    return sc.build(config(name, overrides), plant)


def run(name: str, overrides: dict | None = None, plant: str = "model", seed: int = 0,
        progress=None):
    """Build and simulate a scenario; returns a :class:`~forcelab.SimResult`.

    Raises ``ValueError`` for an unknown scenario, plant or override key, and
    :class:`~forcelab.SimulationDiverged` (with the partial result) if the run diverges.
    """
    from forcelab.sim.simulate import simulate

    setup = build(name, overrides, plant)
    cfg = config(name, overrides)
    meta = {"scenario": name, "plant": plant, "config": to_dict(cfg), **setup.meta}
    return simulate(setup.plant, setup.controller, setup.reference, setup.duration,
                    setup.dt_control, setup.substeps, seed=seed, sensors=setup.sensors,
                    q0=setup.q0, v0=setup.v0, progress=progress, meta=meta)


def reproduce(group: str | None, out_dir, progress=None, announce=None) -> Path:
    """Run one reproduce group (or all) and write ``summary.md`` into ``out_dir``.

    ``announce(group)`` is called as each group starts (the CLI prints a line).
    """
    all_groups = groups()
    if group is not None:
        choice(group, all_groups, "reproduce group")
    selected = [all_groups[group]] if group else list(all_groups.values())
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    parts = ["# forcelab reproduction summary\n"]
    for g in selected:
        if announce is not None:
            announce(g)
        gdir = out / g.name
        gdir.mkdir(parents=True, exist_ok=True)
        parts.append(f"## {g.name}: {g.summary}\n")
        parts.append(g.reproduce(gdir, progress))
    (out / "summary.md").write_text("\n".join(parts))
    return out
