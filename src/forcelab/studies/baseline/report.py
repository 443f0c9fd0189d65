"""The baseline's reproduce group: both controllers' runs, figures and metrics table."""

from __future__ import annotations

from forcelab.report.runs import run_and_report
from forcelab.report.tables import markdown_table, write_table
from forcelab.scenario import Group
from forcelab.studies.baseline.scenarios import SCENARIOS

HEADER = ["scenario", "IAE pos [m s]", "RMS pos [m]", "IAE force [N s]", "RMS force [N]",
          "chattering [N m/s]", "wall [s]"]


def reproduce(out_dir, progress=None, plant: str = "model") -> str:
    rows = [run_and_report(sc, out_dir, progress, plant=plant) for sc in SCENARIOS.values()]
    write_table(out_dir / "baseline_metrics", HEADER, rows)
    return markdown_table(HEADER, rows)


GROUP = Group("baseline", "textbook impedance and parallel force control on the wall task",
              reproduce)
