"""A paper's claims, judged on the plant's true signals: the one judgement that the report
page shows and the tests assert.

A :class:`Claim` names the runs it needs (scenario names), a ``measure`` of their true
signals and a ``holds`` test of that measure; optionally the runs of the named improved
variant, judged by the same measure. :func:`judge` gives ``"holds"``, ``"holds for the
improved variant"`` or ``"does not hold"``; :func:`claims_table` judges every claim under
the four conditions of :mod:`forcelab.report.conditions` (a condition whose runs have no
``-realistic`` twin is left empty, not guessed). ``forcelab reproduce`` writes the table to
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
        for _, suffix, kind in CONDITIONS:
            variant = replace(claim, runs=tuple(with_suffix(r, suffix) for r in claim.runs),
                              improved=tuple(with_suffix(r, suffix) for r in claim.improved))
            if ((plant != "model" and kind != plant)
                    or not all(runs.has(r) for r in (*variant.runs, *variant.improved))):
                row += ["", ""]
                continue
            out = judge(variant, lambda r, kind=kind: runs(r, kind))
            row += [out.measured, out.verdict]
        rows.append(row)
    return rows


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
