"""Run a scenario, save its result and standard figure, and return its metrics row."""

from __future__ import annotations

from pathlib import Path

from forcelab.metrics import summary
from forcelab.report.figures import plot_run


def run_and_report(scenario, out_dir, progress=None, overrides=None, seed: int = 0,
                   plant: str = "model") -> list:
    """Run a :class:`~forcelab.scenario.Scenario`; write ``<out>/<name>/`` (NPZ, CSV, MAT,
    PNG); return its metrics row."""
    result = scenario.run(overrides, plant, seed=seed, progress=progress)
    d = Path(out_dir) / scenario.name.replace("/", "_")
    result.save(d)
    plot_run(result, d / "run.png")
    m = summary(result)
    nan = float("nan")
    return [scenario.name, m.get("iae_position", nan), m.get("rms_position", nan),
            m.get("iae_force", nan), m.get("rms_force", nan), m["chattering"],
            result.meta["wall_time_s"]]
