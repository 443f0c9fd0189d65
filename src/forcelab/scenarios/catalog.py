"""The catalog: every runnable pair by one name, and the reproduce groups.

Two kinds of entry, one namespace (:func:`get` resolves any of them):

- a paper's scenario: each package of :mod:`forcelab.studies` has a ``scenarios`` module with
  ``SCENARIOS`` (``{name: Scenario}``) and a ``report`` module with ``GROUP`` (its reproduce
  group); :func:`names` lists these (what the regression golden pins);
- a common task × controller of :mod:`forcelab.comparison` that the comparison supports,
  ``"<task>/<controller>"`` (:func:`pair_names`), built on first lookup.

A pair that is bitwise the same run as a paper's scenario is that scenario: its name is an
alias (:data:`ALIASES`; it and :data:`TWIN` live in the light :mod:`forcelab.scenarios.index`,
whose generated table lists every name here for ``forcelab list`` without building the
catalog). The catalog imports the studies and the comparison registry on first use:
scenarios when a name is looked up, reports (figures, matplotlib) only when a group is asked
for, so importing it costs no study, controller or plant (:mod:`forcelab.scenario` loads with
the first study). Studies and the comparison never import the catalog, so the dependency runs
one way.

Every pair and alias also has its realistic twin by the papers' naming rule,
``"<task>/<controller>-realistic"`` (:func:`forcelab.scenario.realistic`, the nominal-model
mismatch, sensor bias and noise and unmodelled joint friction of the realistic condition),
built on first lookup like the pair and not listed name by name (:func:`twin_names`). An
alias's twin is its target's twin. An alias carries the pair's keys
(:func:`_with_pair_keys`): ``--set nominal.stiffness_scale=…`` works on
``wall-slide-2dof/impedance`` as on any unaliased pair.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import json
import os
import pkgutil
import time
from pathlib import Path
from typing import TYPE_CHECKING

from forcelab.config import flatten
from forcelab.files import atomic_write_all, text_writer
from forcelab.provenance import one_line, provenance
from forcelab.scenarios.index import ALIASES, TWIN
from forcelab.validation import choice, unknown

if TYPE_CHECKING:  # what a scenario is (it imports the controllers): loaded with the studies
    from forcelab.scenario import Group, Scenario

_SCENARIOS: dict[str, Scenario] = {}
_PAIRS: dict[str, tuple[str, str]] = {}
_PAIR_SCENARIOS: dict[str, Scenario] = {}
_ALIAS_SCENARIOS: dict[str, Scenario] = {}
_TWINS: dict[str, Scenario] = {}
_GROUPS: dict[str, Group] = {}
_GROUP_STUDY: dict[str, str] = {}
#: The record of a reproduce's failed groups, beside its ``summary.md`` (read by the page).
FAILURES = "failures.json"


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


def _load_pairs() -> dict[str, tuple[str, str]]:
    """``{"<task>/<controller>": (task, controller)}`` of every pair the comparison supports,
    in the comparison's table order; aliased ones, and those named like a study's scenario,
    left out (:func:`get` gives the scenario)."""
    if not _PAIRS:
        from forcelab import comparison

        scenarios = _load_scenarios()
        found = {}
        for task in comparison.task_names():
            for c in comparison.controller_names():
                name = f"{task}/{c}"
                # a pair named like a study's scenario (panda-press/impedance) is that
                # scenario, the same run (tests/test_scenarios.py checks it bit for bit)
                if (comparison.supported(task, c) is None and name not in ALIASES
                        and name not in scenarios):
                    found[name] = (task, c)
        _PAIRS.update(found)
    return _PAIRS


def names() -> list[str]:
    """The papers' scenario names, sorted (each with its reproduce group and golden entry);
    :func:`pair_names` lists the comparison's pairs, :func:`all_names` both."""
    return list(_load_scenarios())


def pair_names() -> list[str]:
    """Every supported common task × controller, ``"<task>/<controller>"``, in the
    comparison's table order (aliased pairs left out: :data:`ALIASES`)."""
    return list(_load_pairs())


def all_names() -> list[str]:
    """Every name :func:`get` accepts but the pairs' realistic twins (:func:`twin_names`):
    scenarios, pairs, then aliases."""
    return [*names(), *pair_names(), *ALIASES]


def task_controllers(task: str) -> list[str]:
    """The controllers that support the comparison task ``task``, in table order (aliased
    pairs included); ``ValueError`` naming close matches for an unknown task."""
    from forcelab import comparison

    choice(task, comparison.task_names(), "task")
    return [c for c in comparison.controller_names() if comparison.supported(task, c) is None]


def twin_names() -> list[str]:
    """The realistic twins of the pairs and aliases, ``"<task>/<controller>-realistic"``
    (:func:`get` builds each on first lookup; the papers' own twins are in :func:`names`)."""
    return [f"{n}{TWIN}" for n in (*pair_names(), *ALIASES)]


def _with_pair_keys(target: Scenario, pair: Scenario) -> Scenario:
    """``target`` with every section of its configuration that the pair's same section
    extends (the pair's section class a subclass of the target's: ``ContactNominal`` over
    ``SurfaceNominal``) replaced by the pair's class, holding the target's values and the
    added keys at the pair's class defaults; the target's name, builder and other keys.

    Why: an alias runs its target, whose configuration lacks keys the comparison gives every
    pair (``nominal.stiffness_scale``), so ``--set`` refused on an alias a key the unaliased
    pairs take. The added keys are at their neutral defaults, and the target's builder never
    reads a key its own sections do not declare, so the run is the target's bit for bit at
    any value (tests/test_catalog_names.py); so is the pair's, whose controllers on these
    tasks ignore them too (docs/comparison.md)."""
    changes = {}
    for f in dataclasses.fields(target.config):
        mine, theirs = getattr(target.config, f.name), getattr(pair.config, f.name, None)
        if (dataclasses.is_dataclass(mine) and dataclasses.is_dataclass(theirs)
                and type(theirs) is not type(mine) and isinstance(theirs, type(mine))):
            changes[f.name] = type(theirs)(**{g.name: getattr(mine, g.name)
                                              for g in dataclasses.fields(mine) if g.init})
    if not changes:
        return target
    return dataclasses.replace(target, config=dataclasses.replace(target.config, **changes))


def _alias(name: str) -> Scenario:
    """The alias ``name``: its target with the pair's keys (:func:`_with_pair_keys`)."""
    if name not in _ALIAS_SCENARIOS:
        from forcelab import comparison

        _ALIAS_SCENARIOS[name] = _with_pair_keys(_load_scenarios()[ALIASES[name]],
                                                 comparison.scenario(*name.split("/")))
    return _ALIAS_SCENARIOS[name]


def _pair(name: str) -> Scenario | None:
    """The pair or alias ``name`` (``None``: neither)."""
    if name in ALIASES:
        return _alias(name)
    pairs = _load_pairs()
    if name not in pairs:
        return None
    if name not in _PAIR_SCENARIOS:
        from forcelab import comparison

        _PAIR_SCENARIOS[name] = comparison.scenario(*pairs[name])
    return _PAIR_SCENARIOS[name]


def get(name: str) -> Scenario:
    """The entry called ``name`` (a scenario, a comparison pair, an alias, or the realistic
    twin ``<pair or alias>-realistic``); ``ValueError`` with close matches otherwise."""
    scenarios = _load_scenarios()
    if name in scenarios:
        return scenarios[name]
    found = _pair(name)
    if found is not None:
        return found
    if name.endswith(TWIN) and name not in _TWINS:
        base = _pair(name[:-len(TWIN)])
        if base is not None:
            from forcelab.scenario import realistic

            # an alias's twin is its target's twin (named so, as its base is: the target's
            # configuration, plus the pair's keys at the realistic condition's values)
            _TWINS[name] = realistic(base)
    if name in _TWINS:
        return _TWINS[name]
    raise unknown("scenario", name, [*scenarios, *_load_pairs(), *ALIASES, *twin_names()])


def pair_of(name: str) -> tuple[str, str, bool] | None:
    """``(task, controller, realistic)`` of the comparison pair that the catalog name
    ``name`` runs (a pair, an alias, a paper scenario that is an alias's target or named like
    a pair, or the realistic twin of one), ``None`` for a paper scenario that is no pair.
    ``ValueError`` for an unknown name."""
    get(name)
    from forcelab import comparison

    targets = {t: a for a, t in ALIASES.items()}
    twin = name.endswith(TWIN)          # a paper's twins follow the same rule
    base = name[:-len(TWIN)] if twin else name
    task, _, c = targets.get(base, base).partition("/")
    if (task in comparison.TASKS and c in comparison.CONTROLLERS
            and comparison.supported(task, c) is None):
        return task, c, twin
    return None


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
        progress=None, stability="warn"):
    """Build and simulate a scenario; returns a :class:`~forcelab.SimResult`.
    ``stability``: the pre-run check's mode (:func:`forcelab.simulate`).

    Raises ``ValueError`` for an unknown scenario, plant or override key (and under
    ``stability="strict"`` for gains the check refuses), and
    :class:`~forcelab.SimulationDiverged` (with the partial result) if the run diverges,
    :class:`~forcelab.SafeStop` (likewise) if injected faults stop it.
    """
    return get(name).run(overrides, plant, seed, progress, stability)


def _group_scenarios(group: str) -> dict[str, Scenario]:
    """The ``SCENARIOS`` dict of the study whose report is ``group`` (the object the report
    reads its scenarios from); none for a group no study defines."""
    _load_groups()
    study = _GROUP_STUDY.get(group)
    if study is None:
        return {}
    return importlib.import_module(f"forcelab.studies.{study}.scenarios").SCENARIOS


def overrides_it_has(name: str, sc: Scenario, overrides: dict) -> dict:
    """The overrides of ``overrides`` whose key the scenario ``sc`` has, checked against its
    ranges (``ValueError`` prefixed with ``name`` for a value it refuses); ``{}`` if none.
    What a group's reproduce and a comparison's ``--set`` give each of their runs."""
    have = {p.key for p in flatten(sc.config)}
    mine = {k: v for k, v in overrides.items() if k in have}
    if mine:
        try:
            sc.configure(mine)
        except ValueError as exc:
            raise ValueError(f"{name}: {exc}") from None
    return mine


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
            mine = overrides_it_has(name, sc, overrides)
            if mine:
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


class ReproduceFailed(RuntimeError):
    """Some reproduce groups failed; every other group's report, ``summary.md``,
    ``provenance.json`` and ``failures.json`` are written all the same.

    ``out`` is the output folder (what :func:`reproduce` returns when nothing fails),
    ``failures`` ``{group: one-line reason}`` in the groups' order."""

    def __init__(self, out, failures: dict[str, str]):
        self.out, self.failures = Path(out), dict(failures)
        super().__init__(f"{len(self.failures)} reproduce group(s) failed, the others are "
                         f"written in {self.out}: "
                         + "; ".join(f"{g}: {r}" for g, r in self.failures.items()))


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

    A group that fails (any exception) does not stop the others: ``summary.md`` gets a
    section with its one-line reason, ``failures.json`` lists it (for the page), the claims
    its ``Group`` lists that it did not judge in this run go into its ``claims.csv`` as not
    measured (:func:`_mark_unmeasured`; ``summary.md`` and the page count them), and
    :class:`ReproduceFailed` is raised once everything is written. ``provenance.json`` (and
    the end of ``summary.md``) records where the output was made
    (:func:`forcelab.provenance.provenance`). Ctrl-C stops at once.
    """
    from forcelab.sections import PLANTS

    started = time.time()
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
        outcomes = _reproduce_parallel(selected, out, progress, announce, plant, workers,
                                       per_group)
    else:
        outcomes = []
        for g in selected:
            if announce is not None:
                announce(g)
            outcomes.append(_reproduce_group(g.name, out / g.name, plant, per_group[g.name],
                                             g, progress))
    failures = {g.name: why for g, (_, why) in zip(selected, outcomes) if why is not None}
    unmeasured = {g.name: _mark_unmeasured(g, out / g.name, plant, started)
                  for g in selected if g.name in failures}
    _write_summary(out, plant, overrides, selected, outcomes, failures, unmeasured)
    if failures:
        raise ReproduceFailed(out, failures)
    return out


def _mark_unmeasured(group: Group, gdir: Path, plant: str, started: float) -> list[str]:
    """A failed group's claims that this reproduce did not judge, written to its
    ``claims.csv`` as not measured (:func:`~forcelab.report.claims.write_unmeasured`, which
    replaces an earlier run's verdicts); their ids. A ``claims.csv`` the group wrote in this
    reproduce (modified since ``started``) holds verdicts it did judge, and is kept."""
    from forcelab.report.claims import write_unmeasured
    from forcelab.report.conditions import spec

    claims = tuple(getattr(group, "claims", ()) or ())
    path = gdir / "claims.csv"
    if not claims or (path.is_file() and path.stat().st_mtime >= started):
        return []
    known = _load_scenarios()
    write_unmeasured(gdir, claims, lambda run: spec(run)[0] in known, plant)
    return [c.id for c in claims]


def _write_summary(out: Path, plant, overrides, selected, outcomes, failures,
                   unmeasured=None) -> None:
    """``summary.md`` (a section per group, a failed one with its reason and the claims it
    left not measured; the claims' tally; provenance at the end), ``provenance.json`` and,
    where a group failed, ``failures.json`` (each failed group, its reason and the ids of
    its claims not measured), written together; a ``failures.json`` of an earlier reproduce
    into the same folder is removed."""
    unmeasured = unmeasured or {}
    prov = provenance()
    parts = [f"# forcelab reproduction summary ({plant} plant)\n"]
    if overrides:
        parts.append("With overrides " + ", ".join(f"`{k} = {v}`" for k, v in overrides.items())
                     + " in every scenario that has the key.\n")
    if failures:
        parts.append(f"**{len(failures)} of {len(selected)} groups failed** "
                     f"({', '.join(failures)}); their sections say why.\n")
    counted = _claims_tally(out, [g.name for g in selected])
    if counted:
        parts.append(f"Claims: {counted}.\n")
    for g, (text, why) in zip(selected, outcomes):
        parts.append(f"## {g.name}: {g.summary}\n")
        missed = unmeasured.get(g.name) or []
        parts.append(text if why is None else
                     f"**Failed**: {why}\n\nThis group's report is missing or incomplete; the "
                     "other groups are not affected."
                     + (f" Its {len(missed)} claims are not measured ({', '.join(missed)})."
                        if missed else "") + "\n")
    parts += ["## Provenance\n", one_line(prov) + "\n"]
    files = [(out / "provenance.json", text_writer(json.dumps(prov, indent=2) + "\n"))]
    if failures:
        record = {"failed": [{"group": g, "reason": r, "not_measured": unmeasured.get(g, [])}
                             for g, r in failures.items()]}
        files.append((out / FAILURES, text_writer(json.dumps(record, indent=2) + "\n")))
    atomic_write_all(files + [(out / "summary.md", text_writer("\n".join(parts)))])
    if not failures:
        (out / FAILURES).unlink(missing_ok=True)


def _claims_tally(out: Path, names) -> str:
    """The tally line of the claims in the ``claims.csv`` of the groups ``names`` (as the
    page counts them: :func:`forcelab.report.html.tally`); empty where none has one."""
    from forcelab.report.html import tally

    try:
        return tally(out, names)
    except ValueError as exc:    # a damaged claims.csv: the summary still gets written
        return f"not counted ({exc})"


def failure_reason(exc: BaseException) -> str:
    """``"SynthesisError: first line of the message"``: one line naming what failed."""
    lines = str(exc).strip().splitlines()
    return type(exc).__name__ + (f": {lines[0].strip()}" if lines else "")


def _failure(exc: Exception, gdir: Path) -> str:
    """A failed group's reason; the partial result of a run that diverged or stopped safely
    is kept in the group's folder (``partial/``), as ``forcelab run`` keeps it."""
    why = failure_reason(exc)
    result = getattr(exc, "result", None)
    if hasattr(result, "save"):
        try:
            why += f" (partial result saved in {result.save(gdir / 'partial')})"
        except Exception as save_exc:   # the reason still gets out
            why += f" (its partial result could not be saved: {failure_reason(save_exc)})"
    return why


def _reproduce_group(name: str, gdir: Path, plant: str, per_scenario=None, group=None,
                     progress=None) -> tuple[str | None, str | None]:
    """One group's report: ``(summary text, None)``, or ``(None, reason)`` where it raised.

    In a worker process the group is found again by name (groups hold lambdas). Any
    ``Exception`` is the group's failure, caught here so that it never has to cross the
    process boundary (a diverged run's exception carries its result); ``KeyboardInterrupt``
    is not one, so Ctrl-C still stops everything."""
    try:
        with _overridden(name, per_scenario or {}):
            g = groups()[name] if group is None else group
            return g.reproduce(gdir, progress, plant), None
    except Exception as exc:     # whatever it is, it is this group's failure and only its
        return None, _failure(exc, gdir)


def _reproduce_parallel(selected, out: Path, progress, announce, plant, workers,
                        per_group=None) -> list[tuple[str | None, str | None]]:
    """Every group of ``selected`` in a process pool, the costliest first (``Group.cost``);
    their outcomes in the order given.

    A worker that dies (``BrokenProcessPool``) fails the groups it leaves unfinished. On
    Ctrl-C (or any other ``BaseException``) the queued groups are cancelled and the workers
    stopped before it propagates, instead of waiting for the running groups to finish."""
    from concurrent.futures import ProcessPoolExecutor

    outcomes: dict[str, tuple] = {}
    pool = ProcessPoolExecutor(max_workers=workers)
    try:
        futures = {}
        for g in sorted(selected, key=lambda g: -g.cost):   # the longest first
            if announce is not None:
                announce(g)
            futures[pool.submit(_reproduce_group, g.name, out / g.name, plant,
                                (per_group or {}).get(g.name, {}))] = g.name
        for k, fut in enumerate(_completed(futures)):
            try:
                outcomes[futures[fut]] = fut.result()
            except Exception as exc:            # the pool's own failure, not the group's
                outcomes[futures[fut]] = (None, failure_reason(exc))
            if progress is not None:
                progress(k + 1, len(selected))
    except BaseException:
        _stop(pool)
        raise
    pool.shutdown()
    return [outcomes[g.name] for g in selected]


def _completed(futures, poll: float = 0.2):
    """``futures`` as they finish, like ``concurrent.futures.as_completed``, but never blocked
    for more than ``poll`` seconds: a Ctrl-C that the kernel delivers to another of this
    process's threads (a BLAS or a library thread; the signal is the process's) only sets
    Python's flag, which the main thread acts on at its next bytecode, and a wait without a
    timeout has none until a group finishes. Measured in CI: the interrupt then waited out a
    group's whole minute."""
    from concurrent.futures import FIRST_COMPLETED, wait

    pending = set(futures)
    while pending:
        done, pending = wait(pending, timeout=poll, return_when=FIRST_COMPLETED)
        yield from done


def _stop(pool) -> None:
    """Cancel ``pool``'s queued work and end its workers now (Python >= 3.14 has
    ``terminate_workers``; before it, the processes are taken before ``shutdown`` forgets
    them and ended one by one)."""
    if hasattr(pool, "terminate_workers"):
        pool.terminate_workers()
        return
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        proc.terminate()
    for proc in procs:
        proc.join(5)
