"""A paper's claims, judged on the plant's true signals: the one judgement that the report
page shows and the tests assert.

A :class:`Claim` names the runs it needs (scenario names), a ``measure`` of their true
signals and a ``holds`` test of that measure; optionally the runs of the named improved
variant, judged by the same measure. :func:`judge` gives ``"holds"``, ``"holds for the
improved variant"`` or ``"does not hold"``; :func:`claims_table` judges every claim under
the four conditions of :mod:`forcelab.report.conditions` (a condition whose runs have no
``-realistic`` twin is left empty, not guessed); a group that failed before judging lists its
claims as :data:`NOT_MEASURED` (:func:`unmeasured_table`), and :func:`tally` counts all four
states. ``forcelab reproduce`` writes the table to
``claims.csv``, the page (:mod:`forcelab.report.html`) reads it back, and each paper's
tests assert ``judge(claim, ...).verdict == claim.expected``, so the page and the tests can
never disagree. Nothing here knows a paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable

from forcelab.report.conditions import CONDITIONS, RunCache, spec, with_suffix
from forcelab.sim.simulate import SimulationDiverged

HOLDS, IMPROVED, FAILS = "holds", "holds for the improved variant", "does not hold"
VERDICTS = (HOLDS, IMPROVED, FAILS)
#: A claim whose runs were never made (its group failed): no verdict, and never one of
#: :data:`VERDICTS` (which :func:`judge` gives); the tables and the tally show it as such.
NOT_MEASURED = "not measured"
#: Every state a claims table's verdict column may hold, in the tally's order.
STATES = (*VERDICTS, NOT_MEASURED)
HEADER = ["id", "claim", "paper", "unit", "doc",
          *(f"{label}: {part}" for label, _, _ in CONDITIONS for part in ("measured", "verdict"))]


@dataclass(frozen=True)
class Claim:
    """One claim of a paper.

    ``measure(results) -> value`` takes the :class:`~forcelab.sim.result.SimResult` of each
    of ``runs`` (in order; a run is a scenario name or ``(name, overrides)``) and returns a
    float, a bool or a ``{label: value}``, from true signals only; ``holds(value) -> bool``
    is the claim. ``improved`` lists the improved variant's runs in the same roles (judged
    only when the faithful runs fail). ``paper`` is the paper's value or wording, ``doc``
    the page of ``docs/`` that explains the measurement, and ``expected`` the verdict under
    the exact model that the docs report (the tests assert it).
    """

    id: str
    statement: str
    paper: str
    unit: str
    runs: tuple
    measure: Callable[[list], Any]
    holds: Callable[[Any], bool]
    improved: tuple = ()
    doc: str = ""
    expected: str = HOLDS

    def __post_init__(self):
        if self.expected not in VERDICTS:
            raise ValueError(f"claim {self.id}: expected must be one of {VERDICTS}, "
                             f"not {self.expected!r}")
        if self.expected == IMPROVED and not self.improved:
            raise ValueError(f"claim {self.id}: expects the improved variant but names none")


@dataclass(frozen=True)
class Outcome:
    """A claim judged under one condition: the measured values (as text) of the faithful
    and (where judged) improved runs, and the verdict. ``values`` holds the same numbers as
    floats, keyed ``"faithful"`` / ``"faithful: <label>"`` (``"improved…"`` likewise; a bool
    is 1 or 0; a diverged run gives ``"faithful: diverged at [s]"``), for pinning them."""

    faithful: str
    improved: str
    verdict: str
    values: dict = field(default_factory=dict)

    @property
    def measured(self) -> str:
        return self.faithful + (f"; improved: {self.improved}" if self.improved else "")


def show(value) -> str:
    """A measured value as the table prints it."""
    if isinstance(value, dict):
        return ", ".join(f"{k} {show(v)}" for k, v in value.items())
    if isinstance(value, bool):
        return "yes" if value else "no"
    return f"{float(value):.4g}"


def _measure(claim: Claim, names, run, role: str) -> tuple[str, bool, dict]:
    results = []
    for name in names:
        try:
            results.append(run(name))
        except SimulationDiverged as exc:
            return (f"{spec(name)[0]} diverged at {exc.t:.2f} s", False,
                    {f"{role}: diverged at [s]": float(exc.t)})
    value = claim.measure(results)
    ok = not any(math.isnan(v) for v in _values(value)) and bool(claim.holds(value))
    items = value.items() if isinstance(value, dict) else [(None, value)]
    return show(value), ok, {role if k is None else f"{role}: {k}": float(v) for k, v in items}


def judge(claim: Claim, run: Callable[[str], Any]) -> Outcome:
    """Judge ``claim`` on the results ``run(name)`` gives (it may raise
    :class:`SimulationDiverged`: a diverged run does not hold)."""
    faithful, ok, values = _measure(claim, claim.runs, run, "faithful")
    if ok:
        return Outcome(faithful, "", HOLDS, values)
    if not claim.improved:
        return Outcome(faithful, "", FAILS, values)
    improved, ok, more = _measure(claim, claim.improved, run, "improved")
    return Outcome(faithful, improved, IMPROVED if ok else FAILS, values | more)


def claims_table(claims, runs: RunCache, plant: str = "model") -> list[list]:
    """One row per claim (:data:`HEADER`): measured value and verdict under each condition.
    ``plant="model"`` fills every condition; another plant only its own column. A condition
    is left empty where a run has no twin for it."""
    rows = []
    for claim in claims:
        row = [claim.id, claim.statement, claim.paper, claim.unit, claim.doc]
        for variant, kind in _judged(claim, runs.has, plant):
            if variant is None:
                row += ["", ""]
                continue
            out = judge(variant, lambda r, kind=kind: runs(r, kind))
            row += [out.measured, out.verdict]
        rows.append(row)
    return rows


def _judged(claim: Claim, has: Callable[[Any], bool], plant: str):
    """Per condition: ``(claim on that condition's runs, plant)``, or ``(None, plant)`` where
    it is not judged (another plant's column; a run without the condition's twin)."""
    for _, suffix, kind in CONDITIONS:
        variant = replace(claim, runs=tuple(with_suffix(r, suffix) for r in claim.runs),
                          improved=tuple(with_suffix(r, suffix) for r in claim.improved))
        ok = ((plant == "model" or kind == plant)
              and all(has(r) for r in (*variant.runs, *variant.improved)))
        yield (variant if ok else None), kind


def unmeasured_table(claims, has: Callable[[Any], bool], plant: str = "model") -> list[list]:
    """The rows :func:`claims_table` would give, with nothing run: :data:`NOT_MEASURED` in
    each condition it would judge (``has(run)``: the scenario exists), for a group that
    failed before it judged its claims, so that the page and the tally still list them."""
    rows = []
    for claim in claims:
        row = [claim.id, claim.statement, claim.paper, claim.unit, claim.doc]
        for variant, _ in _judged(claim, has, plant):
            row += ["", ""] if variant is None else ["", NOT_MEASURED]
        rows.append(row)
    return rows


def tally(verdicts) -> dict[str, int]:
    """``{state: count}`` over :data:`STATES` of the verdicts given (empty ones skipped)."""
    got = [v for v in verdicts if v]
    unknown = sorted({v for v in got if v not in STATES})
    if unknown:
        raise ValueError(f"not a claim verdict: {unknown[0]!r} (expected one of {STATES})")
    return {s: got.count(s) for s in STATES}


def tally_line(counts: dict[str, int]) -> str:
    """``"42 claims: 30 hold, 5 hold for the improved variant, 4 do not hold, 3 not
    measured"``, from :func:`tally`: every state, zeros included, so that a script reads
    the line the same way every time."""
    words = {HOLDS: "hold", IMPROVED: "hold for the improved variant", FAILS: "do not hold",
             NOT_MEASURED: "not measured"}
    parts = [f"{counts.get(s, 0)} {words[s]}" for s in STATES]
    n = sum(counts.values())
    return f"{n} claim{'s' if n != 1 else ''}: " + ", ".join(parts)


# ------------------------------------------------------------------ common judgements
def _values(value) -> list[float]:
    return [float(v) for v in (value.values() if isinstance(value, dict) else [value])]


def below(bound: float) -> Callable[[Any], bool]:
    """Every measured value (a float or a dict's values) strictly below ``bound``."""
    return lambda value: all(v < bound for v in _values(value))


def at_most(bound: float) -> Callable[[Any], bool]:
    """Every measured value at most ``bound``."""
    return lambda value: all(v <= bound for v in _values(value))


def above(bound: float) -> Callable[[Any], bool]:
    """Every measured value strictly above ``bound``."""
    return lambda value: all(v > bound for v in _values(value))


def increasing(value: dict) -> bool:
    """The dict's values strictly increase in its order (a claimed ranking, best first)."""
    v = _values(value)
    return all(a < b for a, b in zip(v, v[1:]))


def write_claims(out_dir, claims, runs: RunCache, plant: str = "model") -> str:
    """Judge ``claims`` (:func:`claims_table`), write ``out_dir/claims.csv`` and ``.md``
    (what the report page reads), and return the Markdown table."""
    from forcelab.report.tables import markdown_table, write_table

    rows = claims_table(claims, runs, plant)
    write_table(Path(out_dir) / "claims", HEADER, rows)
    return markdown_table(HEADER, rows)


def write_unmeasured(out_dir, claims, has: Callable[[Any], bool], plant: str = "model") -> None:
    """:func:`unmeasured_table` written where :func:`write_claims` writes (``claims.csv``
    and ``.md``), replacing an earlier run's verdicts that the failed run did not renew."""
    from forcelab.report.tables import write_table

    write_table(Path(out_dir) / "claims", HEADER, unmeasured_table(claims, has, plant))
