"""Key results under four conditions: the exact model, the realistic mismatch, MuJoCo with
the calibrated wall, MuJoCo's own contact.

A study names its headline runs as :class:`Key`s (a scenario and metrics of its true
signals); :func:`conditions_table` runs each under

1. the exact model (the paper's setting: nominal = true, model plant);
2. the realistic condition (the scenario's ``-realistic`` twin, model plant);
3. the realistic condition on the MuJoCo plant (``"mujoco"``: an independent integrator
   and constraint solver, its wall calibrated so that the static force is ``K_e δ``);
4. the realistic condition on MuJoCo's own contact (``"mujoco-native"``: its soft-contact
   law at a stated ``solref``/``solimp``, friction on; the controller told the stiffness an
   identification press measures; ``docs/mujoco.md``),

and returns one row per metric, so a result that holds only with the exact model shows it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from forcelab.sim.simulate import SimulationDiverged

#: (column, scenario-name suffix, plant)
CONDITIONS = (("exact model", "", "model"), ("realistic", "-realistic", "model"),
              ("realistic, MuJoCo", "-realistic", "mujoco"),
              ("realistic, MuJoCo contact", "-realistic", "mujoco-native"))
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


def spec(run) -> tuple[str, dict]:
    """``(name, overrides)`` of a run spec: a scenario name, or ``(name, {key: value})``."""
    return (run, {}) if isinstance(run, str) else (run[0], dict(run[1]))


def with_suffix(run, suffix: str):
    """The same run spec on the scenario ``name + suffix`` (its ``-realistic`` twin)."""
    name, over = spec(run)
    return name + suffix if not over else (name + suffix, over)


class RunCache:
    """Each ``(run spec, plant)`` run once, so that the conditions table and the claims
    (:mod:`forcelab.report.claims`) share their runs; a spec is a scenario name (its default
    configuration) or ``(name, overrides)``. A run that diverged is remembered and raises
    again. ``known`` seeds results the report already has, keyed ``(spec, plant)``."""

    def __init__(self, scenarios: dict, progress=None, known: dict | None = None):
        self.scenarios, self.progress = scenarios, progress
        self._done = {self._key(r, p): v for (r, p), v in (known or {}).items()}

    @staticmethod
    def _key(run, plant):
        name, over = spec(run)
        return name, tuple(sorted(over.items())), plant

    def has(self, run) -> bool:
        return spec(run)[0] in self.scenarios

    def __call__(self, run, plant: str = "model"):
        key = self._key(run, plant)
        if key not in self._done:
            name, over = spec(run)
            try:
                self._done[key] = self.scenarios[name].run(over or None, plant,
                                                            progress=self.progress)
            except SimulationDiverged as exc:
                self._done[key] = exc
        done = self._done[key]
        if isinstance(done, SimulationDiverged):
            raise done
        return done


def conditions_table(keys, runs: RunCache, plant: str = "model") -> list:
    """Rows ``[scenario, metric, unit, paper, exact, realistic, realistic MuJoCo, realistic
    MuJoCo contact]`` (:data:`CONDITIONS`).

    ``runs`` is a :class:`RunCache` over the study's ``SCENARIOS`` (shared with its claims
    table, and seeded with the runs the report already has); ``plant`` is the plant the
    report runs on: ``"model"`` fills every condition, another plant only its own
    (``reproduce --plant mujoco`` writes the MuJoCo column, ``--plant mujoco-native`` the
    MuJoCo-contact column).
    """
    scenarios = runs.scenarios
    rows = []
    for key in keys:
        results = []
        for _, suffix, kind in CONDITIONS:
            if plant != "model" and kind != plant:
                results.append(None)
                continue
            name = key.scenario + suffix
            try:
                results.append((runs(name, kind), scenarios[name].config, None))
            except SimulationDiverged as exc:
                results.append((exc.result, scenarios[name].config, exc.t))
        for label, (fn, unit, paper) in key.metrics.items():
            rows.append([key.scenario, label, unit, paper,
                         *("" if r is None else _value(r, fn) for r in results)])
    return rows


def write_conditions(out_dir, keys, runs: RunCache, plant: str = "model") -> str:
    """:func:`conditions_table`, written to ``out_dir/conditions.csv`` and ``.md``; returns
    the Markdown table."""
    from pathlib import Path

    from forcelab.report.tables import markdown_table, write_table

    rows = conditions_table(keys, runs, plant)
    write_table(Path(out_dir) / "conditions", HEADER, rows)
    return markdown_table(HEADER, rows)
