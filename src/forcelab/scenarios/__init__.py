"""The catalog: every study's scenarios, every supported comparison pair and the reproduce
groups, by name.

``names()`` (the papers' scenarios), ``pair_names()`` (``"<task>/<controller>"``),
``all_names()``, ``twin_names()`` (``<pair>-realistic``), ``task_controllers(task)``,
``pair_of(name)``, ``get(name)`` (any of them, an alias or a twin), ``describe(name)``,
``config(name, overrides)``, ``build(name, overrides)``, ``run(name, overrides)``, ``groups()``, ``reproduce(group, dir)``
and ``sweep(name, grid)``. What a scenario *is* lives in :mod:`forcelab.scenario`.

Loaded lazily (PEP 562), as :mod:`forcelab` is: importing this package, or its light name
index :mod:`forcelab.scenarios.index` (what ``forcelab list`` reads), imports neither the
catalog nor a study; the first use of a name below imports the module that defines it.
"""

from __future__ import annotations

import importlib

#: Public names: name -> the module that defines it.
_SOURCES = {
    **dict.fromkeys(("Scenario", "Setup", "Group"), "forcelab.scenario"),
    **dict.fromkeys(("ALIASES", "names", "pair_names", "all_names", "task_controllers",
                     "twin_names", "pair_of", "get", "describe", "config", "build", "run",
                     "reproduce", "groups"), "forcelab.scenarios.catalog"),
    **dict.fromkeys(("sweep", "SweepPoint"), "forcelab.scenarios.sweeps"),
}
#: Submodules, importable as attributes (``forcelab.scenarios.catalog``).
_SUBMODULES = ("catalog", "index", "index_table", "montecarlo", "sweeps")

__all__ = ["Scenario", "Setup", "Group", "ALIASES", "names", "pair_names", "all_names",
           "task_controllers", "twin_names", "pair_of", "get", "describe", "config", "build", "run", "reproduce",
           "groups", "sweep", "SweepPoint"]


def __getattr__(name: str):
    if name in _SOURCES:
        value = getattr(importlib.import_module(_SOURCES[name]), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value  # later lookups skip __getattr__
    return value


def __dir__():
    return sorted([*globals(), *__all__])
