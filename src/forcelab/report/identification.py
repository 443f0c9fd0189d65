"""A study's identification table (issue 26): a scenario's measure with the told model, with
the model identified on the true plant before the run (``nominal.source = "identified"``,
:mod:`forcelab.identified`) and with the exact model (the most an identification can give:
what is left is the condition's other errors), on the plant asked; the identification's own
validation error, its torque error against the true arm at random states, and its time.

Every figure is the plant's true signal's; the true arm is read only to score the model.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from forcelab.sim.simulate import SimulationDiverged

HEADER = ["scenario", "plant", "measure", "told", "identified", "exact model",
          "identified / exact", "validation torque RMS identified / told [N m]",
          "torque error vs true arm, identified / told [%]", "identification [s]"]


@dataclass(frozen=True)
class Entry:
    """One row: ``scenario`` (a :class:`~forcelab.scenario.Scenario`) run with ``told``
    overrides, then identified, then with ``exact`` overrides on top of ``told``;
    ``measure(result) -> float`` and its ``label``."""

    scenario: object
    told: dict
    exact: dict
    measure: Callable
    label: str


def torque_error(model, true, rng, n: int = 50) -> float:
    """RMS of ``model``'s inverse dynamics against ``true``'s at ``n`` random states inside
    the joint limits (speeds ±1 rad/s, accelerations ±2 rad/s²), in % of the true torques'
    RMS: the identification's error against the true parameters, where it acts."""
    lo = np.where(np.isfinite(true.limits.lower), true.limits.lower, -np.pi)
    hi = np.where(np.isfinite(true.limits.upper), true.limits.upper, np.pi)
    diff, ref = [], []
    for _ in range(n):
        q, v, a = rng.uniform(lo, hi), rng.uniform(-1, 1, true.nq), rng.uniform(-2, 2, true.nq)
        tau = true.inverse_dynamics(q, v, a)
        diff.append(model.inverse_dynamics(q, v, a) - tau)
        ref.append(tau)
    return float(100 * np.sqrt(np.mean(np.square(diff)) / np.mean(np.square(ref))))


def identification_row(e: Entry, plant: str = "model", progress=None) -> list:
    """:data:`HEADER`'s row of ``e`` (a diverged run: its time in its cell)."""
    sc = e.scenario
    start = time.perf_counter()
    ident = sc.setup(sc.configure({**e.told, "nominal.source": "identified"}), plant)
    seconds = time.perf_counter() - start
    told = sc.setup(sc.configure(e.told), plant)
    exact = sc.setup(sc.configure({**e.told, **e.exact}), plant)
    values = []
    for setup in (told, ident, exact):
        try:
            values.append(e.measure(setup.simulate(progress=progress, meta={
                "scenario": sc.name, "plant": plant})))
        except SimulationDiverged as exc:
            values.append(f"diverged at {exc.t:.2f} s")
    v = ident.meta["identification"]
    rng = np.random.default_rng(0)
    err = [torque_error(s.controller.robot, ident.plant.robot, rng) for s in (ident, told)]
    ratio = values[1] / values[2] if all(isinstance(x, float) for x in values[1:]) else "–"
    return [sc.name, plant, e.label, *values, ratio,
            f"{v['rms_identified']:.3g} / {v['rms_told']:.3g}", f"{err[0]:.3g} / {err[1]:.3g}",
            seconds]
