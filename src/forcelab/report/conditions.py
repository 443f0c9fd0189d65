"""Key results under three conditions: the exact model, the realistic mismatch, MuJoCo.

A study names its headline runs as :class:`Key`s (a scenario and metrics of its true
signals); :func:`conditions_table` runs each under

1. the exact model (the paper's setting: nominal = true, model plant);
2. the realistic condition (the scenario's ``-realistic`` twin, model plant);
3. the realistic condition on the MuJoCo plant (an independent engine and contact model),

and returns one row per metric, so a result that holds only with the exact model shows it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Callable

from forcelab.sim.simulate import SimulationDiverged

#: (column, scenario-name suffix, plant)
CONDITIONS = (("exact model", "", "model"), ("realistic", "-realistic", "model"),
              ("realistic, MuJoCo", "-realistic", "mujoco"))
HEADER = ["scenario", "metric", "unit", "paper", *(c[0] for c in CONDITIONS)]


@dataclass(frozen=True)
class Key:
    """A headline run: ``metrics`` maps a label to ``(fn(result, cfg) -> float, unit,
    paper's value or claim)``, each computed from the run's true signals."""

    scenario: str
    metrics: dict


def _value(run, fn: Callable):
    result, cfg, diverged = run
    if diverged is not None:
        return f"diverged at {diverged:.2f} s"
    return float(fn(result, cfg))


def conditions_table(keys, scenarios: dict, progress=None, plant: str = "model",
                     known: dict | None = None) -> list:
    """Rows ``[scenario, metric, unit, paper, exact, realistic, realistic MuJoCo]``.

    ``scenarios`` is the study's ``SCENARIOS``; ``plant`` is the plant the report runs on:
    ``"model"`` fills every condition, another plant only its own (``reproduce --plant
    mujoco`` writes the MuJoCo column). ``known`` maps ``(name, plant)`` to a result the
    report already has of ``scenarios[name].run(None, plant)``, which is not run again.
    """
    known = known or {}
    rows = []
    for key in keys:
        runs = []
        for _, suffix, kind in CONDITIONS:
            if plant != "model" and kind != plant:
                runs.append(None)
                continue
            name = key.scenario + suffix
            sc = scenarios[name]
            if (name, kind) in known:
                runs.append((known[name, kind], sc.config, None))
                continue
            try:
                runs.append((sc.run(None, kind, progress=progress), sc.config, None))
            except SimulationDiverged as exc:
                runs.append((exc.result, sc.config, exc.t))
        for label, (fn, unit, paper) in key.metrics.items():
            rows.append([key.scenario, label, unit, paper,
                         *("" if r is None else _value(r, fn) for r in runs)])
    return rows


_BOUND = re.compile(r"^\s*(<=|≤|<|>=|≥|>)\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)")
_OPS = {"<": float.__lt__, "<=": float.__le__, "≤": float.__le__, ">": float.__gt__,
        ">=": float.__ge__, "≥": float.__ge__}


def bound(paper: str):
    """``(comparator, value)`` of a claim's bound as a :class:`Key` metric states it
    (``"< 0.01"``, ``"≤ 10 % (our target)"``, ``"<= 0.56 (sat)"``), or ``None`` where the
    claim is qualitative (``"converges"``) or absent."""
    m = _BOUND.match(str(paper))
    return None if m is None else (m.group(1), float(m.group(2)))


def verdict(paper: str, measured) -> str:
    """``"holds"`` / ``"does not hold"`` for a measured value against the claim's bound
    (:func:`bound`); ``""`` where there is no bound or nothing was measured. A run that
    diverged (a text such as ``"diverged at 0.02 s"``) does not hold. The one judgement
    the report page and the tests share."""
    b = bound(paper)
    if b is None or measured is None or measured == "":
        return ""
    try:
        value = float(measured)
    except (TypeError, ValueError):
        return "does not hold"
    if value != value:                      # NaN: not measured
        return ""
    return "holds" if _OPS[b[0]](value, b[1]) else "does not hold"
