"""Per-tick cost of every controller's closed loop, against MuJoCo's mj_step on the same arm.

The same measurement as ``forcelab bench`` (``forcelab.app.bench``): medians over
repeated blocks (the machines are noisy) and ratios against ``mj_step`` measured in the same
run. Run on demand, never in CI:

    python benchmarks/bench_step.py [SCENARIO ...] [--repeats 7] [--ticks 500]
"""

from __future__ import annotations

import argparse

from forcelab.app.bench import BenchRow, bench
from forcelab.app.faults import EVERY_CONTROLLER
from forcelab.report.tables import markdown_table, records


def main(names, repeats: int = 7, ticks: int = 500) -> list[BenchRow]:
    rows = bench(names or EVERY_CONTROLLER, ticks, repeats)
    print(markdown_table(*records(rows)))
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--ticks", type=int, default=500)
    a = ap.parse_args()
    main(a.names, a.repeats, a.ticks)
