"""The scenario catalog: every study's scenarios and reproduce groups, by name.

``names()``, ``get(name)``, ``describe(name)``, ``config(name, overrides)``,
``build(name, overrides)``, ``run(name, overrides)``, ``groups()``, ``reproduce(group, dir)``
and ``sweep(name, grid)``. What a scenario *is* lives in :mod:`forcelab.scenario`.
"""

from forcelab.scenario import Group, Scenario, Setup
from forcelab.scenarios.catalog import build, config, describe, get, groups, names, reproduce, run
from forcelab.scenarios.sweeps import SweepPoint, sweep

__all__ = ["Scenario", "Setup", "Group", "names", "get", "describe", "config", "build", "run",
           "reproduce", "groups", "sweep", "SweepPoint"]
