"""The catalog: every study's scenarios and reproduce groups, found by name.

Each package of :mod:`forcelab.studies` has a ``scenarios`` module with ``SCENARIOS``
(``{name: Scenario}``) and a ``report`` module with ``GROUP`` (its reproduce group). The
catalog imports them on first use: scenarios when a name is looked up, reports (figures,
matplotlib) only when a group is asked for. Studies never import the catalog, so the
dependency runs one way.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import os
import pkgutil
from pathlib import Path

from forcelab.config import flatten
from forcelab.files import atomic_write_text
from forcelab.scenario import Group, Scenario
from forcelab.sections import PLANTS
from forcelab.validation import choice

_SCENARIOS: dict[str, Scenario] = {}
_GROUPS: dict[str, Group] = {}
_GROUP_STUDY: dict[str, str] = {}


def _studies() -> list[str]:
    import forcelab.studies as pkg

    return sorted(m.name for m in pkgutil.iter_modules(pkg.__path__) if m.ispkg)


def _load_scenarios() -> dict[str, Scenario]:
    if not _SCENARIOS:
        found: dict[str, Scenario] = {}
        for study in _studies():
            mod = importlib.import_module(f"forcelab.studies.{study}.scenarios")
            for name, sc in mod.SCENARIOS.items():
                if name in found:
                    raise ValueError(f"scenario {name!r} defined by two studies")
                found[name] = sc
        _SCENARIOS.update(sorted(found.items()))
    return _SCENARIOS


def _load_groups() -> dict[str, Group]:
    if not _GROUPS:
        groups = [(importlib.import_module(f"forcelab.studies.{s}.report").GROUP, s)
                  for s in _studies()]
        _GROUPS.update(sorted((g.name, g) for g, _ in groups))
        _GROUP_STUDY.update((g.name, s) for g, s in groups)
    return _GROUPS


def names() -> list[str]:
    """All scenario names, sorted."""
    return list(_load_scenarios())


def get(name: str) -> Scenario:
    """The scenario called ``name``; ``ValueError`` with close matches otherwise."""
    scenarios = _load_scenarios()
    return scenarios[choice(name, scenarios, "scenario")]


def groups() -> dict[str, Group]:
    """The reproduce groups by name (one per study)."""
    return dict(_load_groups())


def describe(name: str) -> list:
    """Every parameter of a scenario: dotted key, default, unit and description."""
    return flatten(get(name).config)


def config(name: str, overrides: dict | None = None):
    """The scenario's configuration with ``overrides`` applied."""
    return get(name).configure(overrides)


def build(name: str, overrides: dict | None = None, plant: str = "model"):
    """The scenario's :class:`~forcelab.scenario.Setup` with ``overrides`` applied."""
    sc = get(name)
    return sc.setup(sc.configure(overrides), plant)


def run(name: str, overrides: dict | None = None, plant: str = "model", seed: int = 0,
        progress=None):
    """Build and simulate a scenario; returns a :class:`~forcelab.SimResult`.

    Raises ``ValueError`` for an unknown scenario, plant or override key, and
    :class:`~forcelab.SimulationDiverged` (with the partial result) if the run diverges,
    :class:`~forcelab.SafeStop` (likewise) if injected faults stop it.
    """
    return get(name).run(overrides, plant, seed, progress)


def _group_scenarios(group: str) -> dict[str, Scenario]:
    """The ``SCENARIOS`` dict of the study whose report is ``group`` (the object the report
    reads its scenarios from); none for a group no study defines."""
    _load_groups()
    study = _GROUP_STUDY.get(group)
    if study is None:
        return {}
    return importlib.import_module(f"forcelab.studies.{study}.scenarios").SCENARIOS


def group_overrides(group: str | None, overrides: dict | None) -> dict[str, dict]:
    """``{group: {scenario: overrides}}``: each override for every scenario of the group (of
    every group, for ``None``) that has its key, checked against each one's ranges.

    ``ValueError`` for an unknown group, a key no scenario of the selected groups has, or a
    value a scenario refuses (naming it)."""
    all_groups = groups()
    if group is not None:
        choice(group, all_groups, "reproduce group")
    names = [group] if group else list(all_groups)
    overrides = dict(overrides or {})
    out: dict[str, dict] = {g: {} for g in names}
    used: set[str] = set()
    for g in names if overrides else ():
        for name, sc in _group_scenarios(g).items():
            have = {p.key for p in flatten(sc.config)}
            mine = {k: v for k, v in overrides.items() if k in have}
            if mine:
                try:
                    sc.configure(mine)
                except ValueError as exc:
                    raise ValueError(f"{name}: {exc}") from None
                out[g][name] = mine
                used |= set(mine)
    for k in overrides:
        if k not in used:
            where = f"group {group!r}" if group else "any group"
            raise ValueError(f"no scenario of {where} has the parameter {k!r} "
                             f"(forcelab describe SCENARIO lists a scenario's parameters)")
    return out


def check_group_overrides(group: str | None, overrides: dict | None) -> None:
    """Refuse, before any work, what :func:`group_overrides` refuses."""
    group_overrides(group, overrides)


@contextlib.contextmanager
def _overridden(group: str, per_scenario: dict):
    """The group's scenarios, while inside, configured with their overrides (entries of the
    study's ``SCENARIOS`` replaced, and put back on exit): the report's runs, tables and
    figures see them; a report's own per-run overrides still apply on top."""
    if not per_scenario:
        yield
        return
    table = _group_scenarios(group)
    saved = {n: table[n] for n in per_scenario}
    try:
        for n, over in per_scenario.items():
            table[n] = dataclasses.replace(saved[n], config=saved[n].configure(over))
        yield
    finally:
        table.update(saved)


def reproduce(group: str | None, out_dir, progress=None, announce=None,
              plant: str = "model", workers: int | None = None,
              overrides: dict | None = None) -> Path:
    """Run one reproduce group (or all) on ``plant`` and write ``summary.md`` into ``out_dir``.

    ``announce(group)`` is called as each group starts (the CLI prints a line). With several
    groups and ``workers`` > 1 (default: one per core, at most one per group) the groups run
    in parallel processes; each writes only its own folder and the summary keeps the groups'
    order, so the output is the serial run's. ``progress(k, n)`` then counts finished groups.
    ``overrides`` (dotted keys) apply to every scenario of the group(s) that has the key
    (:func:`group_overrides`, which refuses a key none has) and are named in ``summary.md``.
    """
    choice(plant, PLANTS, "plant")
    all_groups = groups()
    if group is not None:
        choice(group, all_groups, "reproduce group")
    per_group = group_overrides(group, overrides)
    selected = [all_groups[group]] if group else list(all_groups.values())
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for g in selected:
        (out / g.name).mkdir(parents=True, exist_ok=True)
    workers = min(len(selected), os.cpu_count() or 1) if workers is None else int(workers)
    if workers > 1 and len(selected) > 1:
        texts = _reproduce_parallel(selected, out, progress, announce, plant, workers,
                                    per_group)
    else:
        texts = []
        for g in selected:
            if announce is not None:
                announce(g)
            with _overridden(g.name, per_group[g.name]):
                texts.append(g.reproduce(out / g.name, progress, plant))
    parts = [f"# forcelab reproduction summary ({plant} plant)\n"]
    if overrides:
        parts.append("With overrides " + ", ".join(f"`{k} = {v}`" for k, v in overrides.items())
                     + " in every scenario that has the key.\n")
    for g, text in zip(selected, texts):
        parts += [f"## {g.name}: {g.summary}\n", text]
    atomic_write_text(out / "summary.md", "\n".join(parts))
    return out


def _reproduce_group(name: str, gdir: Path, plant: str, per_scenario=None) -> str:
    """One group's report, in a worker process (found again by name: groups hold lambdas)."""
    with _overridden(name, per_scenario or {}):
        return groups()[name].reproduce(gdir, None, plant)


def _reproduce_parallel(selected, out: Path, progress, announce, plant, workers,
                        per_group=None) -> list[str]:
    """Every group of ``selected`` in a process pool; their texts in the order given."""
    from concurrent.futures import ProcessPoolExecutor, as_completed

    texts: dict[str, str] = {}
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {}
        for g in selected:
            if announce is not None:
                announce(g)
            futures[pool.submit(_reproduce_group, g.name, out / g.name, plant,
                                (per_group or {}).get(g.name, {}))] = g.name
        for k, fut in enumerate(as_completed(futures)):
            texts[futures[fut]] = fut.result()       # a group's exception propagates here
            if progress is not None:
                progress(k + 1, len(selected))
    return [texts[g.name] for g in selected]
