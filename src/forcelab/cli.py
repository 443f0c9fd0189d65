"""Command-line interface (thin: it parses arguments and calls the library)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import List, Optional

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="forcelab: force/position control of robot manipulators.")
console = Console()
err = Console(stderr=True)


def _fail(exc: Exception) -> None:
    err.print(f"[red]error:[/red] {exc}", highlight=False, soft_wrap=True)
    raise typer.Exit(2)


class _Bar:
    """A rich progress bar driven by the simulator's ``progress(k, n)`` callback."""

    def __init__(self, progress: Progress):
        self.p, self.task, self.label = progress, None, ""

    def start(self, label: str):
        self.label = label
        if self.task is not None:
            self.p.remove_task(self.task)
        self.task = self.p.add_task(label, total=1)

    def __call__(self, k: int, n: int):
        if self.task is None:
            self.start("simulating")
        self.p.update(self.task, completed=k, total=n)


def _progress() -> Progress:
    return Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                    TimeElapsedColumn(), console=err, transient=True, disable=not err.is_terminal)


@app.command("list")
def list_() -> None:
    """List the scenarios and reproduce groups."""
    from forcelab import scenarios

    table = Table("scenario", "summary")
    for name in scenarios.names():
        table.add_row(name, scenarios.get(name).summary)
    console.print(table)
    console.print("reproduce groups: " + ", ".join(scenarios.groups()))


@app.command()
def describe(name: str) -> None:
    """List a scenario's parameters with their defaults and units."""
    from forcelab import scenarios

    try:
        params = scenarios.describe(name)
    except ValueError as exc:
        _fail(exc)
    table = Table("key", "default", "unit", "description", title=name)
    for p in params:
        table.add_row(p.key, repr(p.value), p.unit, p.doc)
    console.print(table)


@app.command()
def run(name: str,
        set_: Optional[List[str]] = typer.Option(None, "--set", help="override key=value"),
        plant: str = typer.Option("model", help="true plant: model (RK4 on the rigid-body model) or mujoco"),
        out: Path = typer.Option(Path("forcelab-out/runs"), help="output folder"),
        seed: int = typer.Option(0, help="noise seed"),
        plot: bool = typer.Option(False, "--plot", help="write the standard figure")) -> None:
    """Run one scenario; save NPZ, CSV and MAT results (and a figure with --plot)."""
    from forcelab import SimulationDiverged, scenarios
    from forcelab.config import parse_assignments
    from forcelab.metrics import summary

    try:
        overrides = parse_assignments(set_)
        with _progress() as prog:
            bar = _Bar(prog)
            bar.start(name)
            result = scenarios.run(name, overrides, plant=plant, seed=seed, progress=bar)
    except ValueError as exc:
        _fail(exc)
    except SimulationDiverged as exc:
        d = exc.result.save(out / (name.replace("/", "_") + "-partial"))
        err.print(f"[red]error:[/red] {exc}; partial result saved in {d}")
        raise typer.Exit(3)
    d = result.save(out / name.replace("/", "_"))
    if plot:
        from forcelab.report.figures import plot_run

        plot_run(result, d / "run.png")
    table = Table("metric", "value", title=f"{name} (true signals)")
    for k, v in summary(result).items():
        table.add_row(k, f"{v:.5g}")
    console.print(table)
    console.print(f"saved in {d} ({result.meta['wall_time_s']:.2f} s wall)")


@app.command()
def reproduce(group: Optional[str] = typer.Argument(None, help="group (default: all)"),
              plant: str = typer.Option("model", help="true plant: model or mujoco"),
              out: Optional[Path] = typer.Option(
                  None, help="output folder (default: forcelab-out, or forcelab-out/mujoco)")
              ) -> None:
    """Reproduce the papers' simulations: figures, tables and summary.md."""
    out = out or (Path("forcelab-out") / "mujoco" if plant == "mujoco" else Path("forcelab-out"))
    from forcelab import scenarios

    try:
        with _progress() as prog:
            bar = _Bar(prog)
            path = scenarios.reproduce(
                group, out, progress=bar, plant=plant,
                announce=lambda g: err.print(f"reproducing {g.name}: {g.summary}", highlight=False))
    except ValueError as exc:
        _fail(exc)
    console.print(f"wrote {path / 'summary.md'}")


@app.command()
def sweep(name: str,
          grid: List[str] = typer.Option(..., "--grid", help="key=v1,v2,... (repeatable)"),
          seeds: int = typer.Option(1, help="number of seeds per point (0..n-1)"),
          dask: bool = typer.Option(False, "--dask", help="run on a local dask cluster"),
          out: Path = typer.Option(Path("forcelab-out/sweeps"), help="output folder")) -> None:
    """Sweep a scenario over a parameter grid; write a CSV/Markdown table of true-signal metrics."""
    import ast

    from forcelab.report.tables import write_table
    from forcelab.scenarios.sweeps import sweep as run_sweep

    try:
        spec = {}
        for item in grid:
            if "=" not in item:
                raise ValueError(f"expected key=v1,v2,..., got {item!r}")
            key, vals = item.split("=", 1)
            spec[key.strip()] = [ast.literal_eval(v) if v.strip()[:1] in "0123456789-.(["
                                 else v.strip() for v in vals.split(",")]
        with _progress() as prog:
            bar = _Bar(prog)
            bar.start(f"sweep {name}")
            points = run_sweep(name, spec, range(seeds), client="dask" if dask else None,
                               progress=bar)
    except ValueError as exc:
        _fail(exc)
    keys = sorted({k for p in points if p.metrics for k in p.metrics})
    header = list(spec) + ["seed"] + keys + ["error"]
    rows = [[p.overrides[k] for k in spec] + [p.seed] +
            [p.metrics.get(k, float("nan")) if p.metrics else float("nan") for k in keys] +
            [p.error or ""] for p in points]
    out.mkdir(parents=True, exist_ok=True)
    csv_path, md_path = write_table(out / name.replace("/", "_"), header, rows)
    console.print(md_path.read_text())
    console.print(f"saved {csv_path}")


def main() -> None:
    try:
        app()
    except KeyboardInterrupt:
        sys.exit(130)


if __name__ == "__main__":
    main()
