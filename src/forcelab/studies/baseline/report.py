"""The baseline's reproduce group: both controllers' runs, figures and metrics table."""

from __future__ import annotations

from forcelab.metrics import rms, task_errors
from forcelab.report.conditions import Key, RunCache, write_conditions
from forcelab.report.runs import run_and_report
from forcelab.report.tables import markdown_table, write_table
from forcelab.scenario import Group
from forcelab.studies.baseline.scenarios import SCENARIOS

HEADER = ["scenario", "IAE pos [m s]", "RMS pos [m]", "IAE force [N s]", "RMS force [N]",
          "chattering [N m/s]", "wall [s]"]


def _rms_after(index: int):
    """RMS of the true task error (0: position [m], 1: force [N]) after the first second."""
    return lambda r, cfg: rms(task_errors(r)[index], r.t, 1.0)


#: Headline runs for the three-condition table.
KEYS = tuple(Key(name, {"RMS force error after 1 s": (_rms_after(1), "N", ""),
                        "RMS position error after 1 s": (_rms_after(0), "m", "")})
             for name in ("baseline/impedance-wall", "baseline/parallel-force-wall"))


def reproduce(out_dir, progress=None, plant: str = "model") -> str:
    names = [n for n in SCENARIOS if not n.endswith("-realistic")]
    rows = [run_and_report(SCENARIOS[n], out_dir, progress, plant=plant) for n in names]
    write_table(out_dir / "baseline_metrics", HEADER, rows)
    return (markdown_table(HEADER, rows) + "\n### Four conditions (true signals)\n\n"
            + write_conditions(out_dir, KEYS, RunCache(SCENARIOS, progress), plant))


GROUP = Group("baseline", "textbook impedance and parallel force control on the wall task",
              reproduce, cost=0.2)
