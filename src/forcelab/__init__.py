"""forcelab: force/position (interaction) control of robot manipulators.

Four papers' robots, environments, estimators and controllers behind one API; see
``docs/architecture.md``. Everything is loaded lazily (PEP 562), so ``import forcelab`` is
cheap and ``forcelab.robots``, ``forcelab.controllers``, ... import on first use.

Entry points: :func:`run` (a scenario by name), :func:`simulate` (any plant, controller and
reference), :func:`sweep`, :func:`reproduce`, :class:`SimResult`,
:class:`SimulationDiverged`, :class:`SafeStop`, :class:`ReproduceFailed` (some reproduce
groups failed, the others written), :class:`Faults` (fault injection) and :class:`Safety`
(the safety layer's limits, ``docs/safety.md``).
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

#: Public subpackages and modules, importable as attributes of ``forcelab``.
SUBMODULES = ("adaptive_laws", "approximators", "config", "controllers", "environments",
              "estimators", "faults", "filters", "hardware", "metrics", "plants", "provenance",
              "references", "report", "robots", "robust_terms", "safety", "scenario",
              "scenarios", "sections", "sensors", "signals", "sim", "stability", "studies",
              "synthesis", "tasks", "transmissions", "validation")

#: Entry points: name -> (module, attribute).
ENTRY_POINTS = {
    "run": ("forcelab.scenarios.catalog", "run"),
    "reproduce": ("forcelab.scenarios.catalog", "reproduce"),
    "sweep": ("forcelab.scenarios.sweeps", "sweep"),
    "simulate": ("forcelab.sim.simulate", "simulate"),
    "SimResult": ("forcelab.sim.result", "SimResult"),
    "SimulationDiverged": ("forcelab.sim.simulate", "SimulationDiverged"),
    "SafeStop": ("forcelab.faults", "SafeStop"),
    "ReproduceFailed": ("forcelab.scenarios.catalog", "ReproduceFailed"),
    "Faults": ("forcelab.faults", "Faults"),
    "Safety": ("forcelab.safety", "Safety"),
}

__all__ = [*ENTRY_POINTS, *SUBMODULES]


def __getattr__(name: str):
    if name in ENTRY_POINTS:
        module, attr = ENTRY_POINTS[name]
        value = getattr(importlib.import_module(module), attr)
    elif name in SUBMODULES:
        value = importlib.import_module(f"forcelab.{name}")
    else:
        raise AttributeError(f"module 'forcelab' has no attribute {name!r}")
    globals()[name] = value  # later lookups skip __getattr__
    return value


def __dir__():
    return sorted([*globals(), *__all__])
