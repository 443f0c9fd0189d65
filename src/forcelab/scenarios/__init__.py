"""The catalog: every study's scenarios, every supported comparison pair and the reproduce
groups, by name.

``names()`` (the papers' scenarios), ``pair_names()`` (``"<task>/<controller>"``),
``all_names()``, ``twin_names()`` (``<pair>-realistic``), ``task_controllers(task)``,
``pair_of(name)``, ``get(name)`` (any of them, an alias or a twin), ``describe(name)``,
``config(name, overrides)``, ``build(name, overrides)``, ``run(name, overrides)``, ``groups()``, ``reproduce(group, dir)``
and ``sweep(name, grid)``. What a scenario *is* lives in :mod:`forcelab.scenario`.
"""

from forcelab.scenario import Group, Scenario, Setup
from forcelab.scenarios.catalog import (ALIASES, all_names, build, config, describe, get, groups,
                                        names, pair_names, pair_of, reproduce, run,
                                        task_controllers, twin_names)
from forcelab.scenarios.sweeps import SweepPoint, sweep

__all__ = ["Scenario", "Setup", "Group", "ALIASES", "names", "pair_names", "all_names",
           "task_controllers", "twin_names", "pair_of", "get", "describe", "config", "build", "run", "reproduce",
           "groups", "sweep", "SweepPoint"]
