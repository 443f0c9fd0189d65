"""The catalog's names without building it: a light index, so that ``forcelab list`` and a
name check cost no study, controller, plant, Pinocchio, SciPy or matplotlib import.

Why: the catalog finds its entries by importing every study's ``scenarios`` module (which
imports the controllers, SciPy and Pinocchio) and, for the reproduce groups, every report
(matplotlib); that cost 1.5 s of every CLI call (issue 25) for what is a fixed list of names.

What is here: :data:`ALIASES` and :data:`TWIN` (hand-written, the catalog's own: it imports
them from here), and the generated table :mod:`forcelab.scenarios.index_table`: the papers'
scenarios with their one-line summaries, the comparison's pairs, each task's controllers and
the reproduce groups, as :mod:`forcelab.scenarios.catalog` builds them.
``python -m forcelab.scenarios.make_index --write`` regenerates the table from the built
catalog (after a study or the comparison adds, renames or re-describes an entry), ``--check``
says whether it is current; ``tests/test_catalog_index.py`` fails while it differs from what
the catalog builds (names, order and summaries), so the two cannot drift apart. This module
imports nothing of forcelab but :mod:`forcelab.validation` (for an unknown name's error).

Functions: :func:`scenarios` (``{name: summary}``), :func:`pair_names`, :func:`all_names`,
:func:`twin_names`, :func:`task_controllers`, :func:`groups` (each as the catalog's function
of that name returns it) and :func:`check` (a name the catalog accepts, else the catalog's
own one-line error).
"""

from __future__ import annotations

from pathlib import Path

#: The suffix of a realistic twin's name (the studies' :func:`forcelab.scenario.index` rule).
TWIN = "-realistic"
#: Comparison pairs that are bitwise the same run as a paper's scenario: the pair's name is
#: kept (``forcelab compare`` rows and docs/comparison.md use it) and runs the scenario, which
#: the golden, the claims and the reproduce group already pin (tests/test_scenarios.py checks
#: the pair's own build against it, bit for bit).
#: Measured: each pair's default 10-s run and its target's have every signal bit for bit equal
#: (constrained-plane/hinf and zhou/config-a both diverge at t = 3.953 s, the same way).
ALIASES: dict[str, str] = {
    "wall-slide-2dof/impedance": "baseline/impedance-wall",
    "wall-slide-2dof/parallel-force": "baseline/parallel-force-wall",
    "wall-slide-2dof/hybrid-rbf": "du-zhu/method1-2dof",
    "wall-slide-2dof/hybrid-rbf-improved": "du-zhu/method1-2dof-improved",
    "wall-slide-2dof/hybrid-observer": "du-zhu/observer-2dof",
    "wall-slide-2dof/impedance-fuzzy": "du-zhu/method2-2dof",
    "wall-slide-2dof/impedance-fuzzy-improved": "du-zhu/method2-2dof-improved",
    "constrained-plane/hinf": "zhou/config-a",
    "constrained-plane/hinf-improved": "zhou/config-a-improved",
    "constrained-plane/hinf-hybrid": "zhou/config-a-hybrid",
    "panda-press/parallel-force": "panda-press/parallel",
    "ur5-press/parallel-force": "ur5-press/parallel",
}
#: The generated table's file, beside this module.
TABLE = Path(__file__).with_name("index_table.py")


def _table() -> dict:
    from forcelab.scenarios import index_table

    return index_table.INDEX


def scenarios() -> dict[str, str]:
    """``{name: summary}`` of the papers' scenarios, sorted by name (the catalog's
    :func:`~forcelab.scenarios.catalog.names` and each one's ``Scenario.summary``)."""
    return dict(_table()["scenarios"])


def names() -> list[str]:
    """The papers' scenario names, sorted (:func:`forcelab.scenarios.catalog.names`)."""
    return list(_table()["scenarios"])


def pair_names() -> list[str]:
    """Every supported, unaliased ``"<task>/<controller>"`` in the comparison's table order
    (:func:`forcelab.scenarios.catalog.pair_names`)."""
    return list(_table()["pairs"])


def all_names() -> list[str]:
    """Scenarios, pairs, then aliases (:func:`forcelab.scenarios.catalog.all_names`)."""
    return [*names(), *pair_names(), *ALIASES]


def twin_names() -> list[str]:
    """The pairs' and aliases' realistic twins (:func:`forcelab.scenarios.catalog.twin_names`)."""
    return [f"{n}{TWIN}" for n in (*pair_names(), *ALIASES)]


def task_controllers() -> dict[str, list[str]]:
    """``{task: controllers that support it}``, tasks and controllers in the comparison's
    table order, aliased pairs included (:func:`forcelab.scenarios.catalog.task_controllers`
    of each of :func:`forcelab.comparison.task_names`)."""
    return {t: list(cs) for t, cs in _table()["task_controllers"].items()}


def groups() -> list[str]:
    """The reproduce groups' names, sorted (the keys of
    :func:`forcelab.scenarios.catalog.groups`)."""
    return list(_table()["groups"])


def check(name: str) -> str:
    """``name`` if the catalog's :func:`~forcelab.scenarios.catalog.get` accepts it (a
    scenario, a pair, an alias or a pair's or alias's twin), else the ``ValueError`` that
    ``get`` raises for it (the same candidates in the same order: the same message)."""
    known = [*names(), *pair_names(), *ALIASES, *twin_names()]
    if name not in known:
        from forcelab.validation import unknown

        raise unknown("scenario", name, known)
    return name
