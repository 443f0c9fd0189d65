"""The comparison by catalog names: ``forcelab compare NAME ...`` (issue 24, one catalog).

:func:`compare` runs the task × controller grid of :func:`forcelab.comparison.compare` and
any catalog entries named (:func:`forcelab.scenarios.get`: a pair, an alias, a paper's
scenario, a realistic twin) into the same rows, so one table, one overlay per group and
one ranking hold both. Where a named run lands (:func:`entry`):

- a pair, an alias, or a paper scenario that a pair runs (an alias's target, a scenario named
  like a pair): its comparison task's group, as its controller (``zhou/config-a`` is the
  row ``constrained-plane``/``hinf``, the run ``constrained-plane/hinf`` is an alias of);
- the realistic twin of one of these: the same group, as ``<controller>-realistic``;
- a paper scenario that no pair runs: a group named after its study (``du-zhu``), as the
  rest of its name (``transition-2dof``), its metrics on its own reference's axes.

The row runs the named entry itself (``get(name)``), judged and measured as the grid's rows
(true signals, :mod:`forcelab.verdicts`). It lives above the catalog because the comparison
package sits below it (``docs/architecture.md``).
"""

from __future__ import annotations

from collections.abc import Callable

from forcelab.comparison import run as cmp
from forcelab.comparison.registry import CONTROLLERS, TASKS, get_task, supported
from forcelab.scenarios import catalog
from forcelab.sections import PLANTS
from forcelab.validation import unknown
from forcelab.verdicts import DEFAULT, Criteria


def entry(name: str) -> tuple[str, str, object]:
    """``(group, controller label, axes)`` of the catalog name ``name`` in the comparison's
    table (see the module docstring; ``axes``: the comparison task, or ``None`` for a paper
    scenario's own). ``ValueError`` (the catalog's, with close matches) for an unknown name."""
    pair = catalog.pair_of(name)
    if pair is not None:
        task, c, twin = pair
        return task, f"{c}{catalog.TWIN}" if twin else c, get_task(task)
    study, _, rest = name.partition("/")
    return study, rest or name, None


def compare(names=(), tasks=None, controllers=None, plants=("model",),
            duration: float | None = None, progress: Callable | None = None, *,
            overrides: dict | None = None, common: dict | None = None, seed: int = 0,
            criteria: Criteria = DEFAULT, stability="warn") -> list[cmp.ComparisonRow]:
    """The comparison's rows: the grid of ``tasks`` × ``controllers`` (as
    :func:`forcelab.comparison.compare`; with ``names`` and neither given, no grid) and one
    row per catalog name of ``names`` per plant, each in its group (:func:`entry`); the rows
    grouped by task in the order the groups first appear. A named pair that the grid already
    has is not run twice.

    ``overrides`` maps a controller, a ``"task/controller"`` or a catalog name of ``names`` to
    dotted-key overrides; ``common`` (``forcelab compare --set``) are dotted-key overrides
    for every run whose configuration has the key (:func:`spread`). Every name is checked
    before anything runs (``ValueError`` naming the unknown one, with close matches).
    ``stability``: the pre-run check's mode for every run (``"strict"``: a refused one is
    a failed row)."""
    names = [names] if isinstance(names, str) else list(names or ())
    tasks = [tasks] if isinstance(tasks, str) else tasks
    controllers = [controllers] if isinstance(controllers, str) else controllers
    for n in names:
        catalog.get(n)
    plants = tuple([plants] if isinstance(plants, str) else plants)
    for p in plants:
        if p not in PLANTS:
            raise unknown("plant", p, PLANTS)
    overrides = dict(overrides or {})
    grid = names == [] or tasks is not None or controllers is not None
    placed = [(n, *entry(n)) for n in names]
    if grid:
        cells = {(t, c) for t in (tasks or TASKS) for c in (controllers or CONTROLLERS)}
        placed = [e for e in placed if (e[1], e[2]) not in cells]
    for key in overrides:
        if key not in names and key.rpartition("/")[2] not in CONTROLLERS:
            raise unknown("comparison controller or named entry (in overrides)", key,
                          [*CONTROLLERS, *names])
    if common:
        runs = ([(f"{t}/{c}", cmp.scenario(t, c)) for t in (tasks or TASKS)
                 for c in (controllers or CONTROLLERS) if supported(t, c) is None]
                if grid else [])
        runs += [(n, catalog.get(n)) for n, *_ in placed]
        for key, over in spread(common, runs).items():
            overrides[key] = {**over, **overrides.get(key, {})}
    grid_over = {k: v for k, v in overrides.items() if k.rpartition("/")[2] in CONTROLLERS}
    total = ((len(tasks or TASKS) * len(controllers or CONTROLLERS) if grid else 0)
             + len(placed)) * len(plants)
    done = [0]

    def tick(k, n, label):
        done[0] += 1
        if progress is not None:
            progress(done[0], total, label)

    rows = (cmp.compare(tasks, controllers, plants, duration, tick, overrides=grid_over,
                        seed=seed, criteria=criteria, stability=stability) if grid else [])
    for name, group, label, axes in placed:
        sc = catalog.get(name)
        over = {**overrides.get(label.removesuffix(catalog.TWIN), {}),
                **overrides.get(f"{group}/{label}", {}), **overrides.get(name, {})}
        for p in plants:
            reason = (supported(group, label.removesuffix(catalog.TWIN), p)
                      if axes is not None else None)
            row = (cmp.ComparisonRow(group, label, p, f"not supported: {reason}",
                                     "not supported") if reason is not None else
                   cmp.run_scenario(sc, group, label, p, duration, over, seed, criteria, axes,
                                    stability))
            rows.append(row)
            tick(0, 0, f"{name} on {p}: {row.status}")
    order = list(dict.fromkeys(r.task for r in rows))
    return sorted(rows, key=lambda r: order.index(r.task))


def spread(common: dict, runs) -> dict[str, dict]:
    """``{run key: overrides}``: each override of ``common`` for every ``(key, scenario)`` of
    ``runs`` whose configuration has its key, checked against each one's ranges;
    ``ValueError`` for a key no run has, or a value a run refuses (naming it)."""
    out, used = {}, set()
    for key, sc in runs:
        mine = catalog.overrides_it_has(key, sc, common)
        if mine:
            out[key] = mine
            used |= set(mine)
    for k in common:
        if k not in used:
            raise ValueError(f"no run of this comparison has the parameter {k!r} (forcelab "
                             "describe NAME lists a run's parameters)")
    return out


__all__ = ["compare", "entry", "spread"]
