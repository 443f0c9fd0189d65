"""Command-line interface (thin: it parses arguments and calls the library).

Exit status: 0 done; 1 an unexpected error (a bug); 2 bad input (a usage error or a value the
library refuses); 3 a simulation diverged (its partial result is saved); 4 a controller stopped
safely (``SafeStop``, e.g. a sensor silent too long under a fault; its partial result is
saved); 130 interrupted.
Every error is one line on stderr, ``forcelab: error: ...``, so scripts can read it;
``FORCELAB_TRACEBACK=1`` re-raises an unexpected error with its traceback. A run's warnings
(:mod:`forcelab.sim.checks`: a mis-signed or unreachable wall; any warning forcelab issues)
are one yellow line each, ``forcelab: warning: ...``, after the run and before its results
or its error line; they never change the exit status.
"""

from __future__ import annotations

import ast
import contextlib
import os
import sys
import warnings
from pathlib import Path
from typing import NoReturn

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

try:  # typer >= 0.22 carries its own click, whose usage errors derive from TyperException
    from typer import TyperException as UsageLikeError
except ImportError:  # older typer runs on click itself
    from click import ClickException as UsageLikeError

PROG = "forcelab"
#: What reading a user's values may raise: each means bad input (exit 2), not a bug.
BAD_INPUT = (ValueError, TypeError, ArithmeticError)

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="forcelab: force/position control of robot manipulators.")
console = Console()
err = Console(stderr=True)  # progress bars only: errors bypass rich, which wraps long lines


def _say(message) -> None:
    """``message`` as exactly one line on stderr, however long or multi-line it is."""
    print(f"{PROG}: {' '.join(str(message).split())}", file=sys.stderr, flush=True)


def _warning(message) -> None:
    """``message`` as one ``warning:`` line on stderr, yellow on a terminal."""
    line = f"{PROG}: warning: {' '.join(str(message).split())}"
    if sys.stderr.isatty() and not os.environ.get("NO_COLOR"):
        line = f"\033[33m{line}\033[0m"
    print(line, file=sys.stderr, flush=True)


@contextlib.contextmanager
def _run_warnings(seen: list):
    """Collect into ``seen`` the warnings forcelab issues in this process (its own classes:
    :class:`~forcelab.sim.checks.ContactWarning`, ...), for :func:`_show_warnings` to print
    as one line each instead of Python's two-line format; a forked worker process, whose
    list the CLI never sees, prints each as its line at once. Other warnings show as usual."""
    from forcelab.controllers.task_space import GainWarning
    from forcelab.sim.checks import ContactWarning
    from forcelab.sim.simulate import LimitWarning

    pid = os.getpid()
    with warnings.catch_warnings():
        for category in (ContactWarning, GainWarning, LimitWarning):
            warnings.simplefilter("always", category)
        shown = warnings.showwarning

        def show(message, category, filename, lineno, file=None, line=None):
            if not category.__module__.startswith("forcelab"):
                return shown(message, category, filename, lineno, file, line)
            if os.getpid() != pid:
                return _warning(message)
            if str(message) not in seen:
                seen.append(str(message))
            return None

        warnings.showwarning = show
        yield


def _show_warnings(seen, *results) -> None:
    """Print each warning once: those in ``result.meta["warnings"]`` of ``results`` (partial
    results included), then the collected ones not among them."""
    done: list[str] = []
    for r in results:
        for m in (getattr(r, "meta", None) or {}).get("warnings", []):
            if m not in done:
                done.append(m)
    for m in done + [m for m in seen if m not in done]:
        _warning(m)


def _text(exc: BaseException) -> str:
    return str(exc) or type(exc).__name__


def _fail(what, code: int = 2) -> NoReturn:
    """Report ``what`` (an exception or a message) as one error line and exit with ``code``."""
    _say("error: " + (_text(what) if isinstance(what, BaseException) else what))
    raise typer.Exit(code)


def _diverged(exc, directory: Path, seen=()) -> NoReturn:
    """A :class:`SimulationDiverged` (exit 3) or :class:`SafeStop` (exit 4): the partial
    result saved in ``directory``, its warnings, and one line naming it."""
    from forcelab import SafeStop

    _show_warnings(seen, exc.result)
    d = exc.result.save(directory)
    stopped = isinstance(exc, SafeStop)
    _fail(f"{'stopped safely: ' if stopped else ''}{exc}; partial result saved in {d}",
          4 if stopped else 3)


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
        set_: list[str] | None = typer.Option(None, "--set", help="override key=value"),
        plant: str = typer.Option("model", help="true plant: model (RK4 on the rigid-body model) or mujoco"),
        out: Path = typer.Option(Path("forcelab-out/runs"), help="output folder"),
        seed: int = typer.Option(0, min=0, help="noise seed"),
        plot: bool = typer.Option(False, "--plot", help="write the standard figure")) -> None:
    """Run one scenario; save NPZ, CSV and MAT results (and a figure with --plot)."""
    from forcelab import SafeStop, SimulationDiverged, scenarios
    from forcelab.config import parse_assignments
    from forcelab.metrics import summary

    try:
        overrides = parse_assignments(set_)
        scenarios.config(name, overrides)  # refuse bad values here, before any work
    except BAD_INPUT as exc:
        _fail(exc)
    seen: list[str] = []
    try:
        with _progress() as prog, _run_warnings(seen):
            bar = _Bar(prog)
            bar.start(name)
            result = scenarios.run(name, overrides, plant=plant, seed=seed, progress=bar)
    except ValueError as exc:  # the library's refusal of a parameter it checks at build time
        _fail(exc)
    except (SimulationDiverged, SafeStop) as exc:
        _diverged(exc, out / (name.replace("/", "_") + "-partial"), seen)
    except KeyboardInterrupt:
        _fail("interrupted; nothing saved", 130)
    _show_warnings(seen, result)
    d = result.save(out / name.replace("/", "_"))
    if plot:
        result.plot(d / "run.png")
    table = Table("metric", "value", title=f"{name} (true signals)")
    for k, v in summary(result).items():
        table.add_row(k, f"{v:.5g}")
    console.print(table)
    console.print(f"saved in {d} ({result.meta['wall_time_s']:.2f} s wall)")


@app.command()
def reproduce(group: str | None = typer.Argument(None, help="group (default: all)"),
              plant: str = typer.Option("model", help="true plant: model or mujoco"),
              out: Path | None = typer.Option(
                  None, help="output folder (default: forcelab-out, or forcelab-out/mujoco)"),
              workers: int | None = typer.Option(
                  None, min=1, help="groups run in parallel processes (default: one per core)")
              ) -> None:
    """Reproduce the papers' simulations: figures, tables and summary.md."""
    out = out or (Path("forcelab-out") / "mujoco" if plant == "mujoco" else Path("forcelab-out"))
    from forcelab import SafeStop, SimulationDiverged, scenarios

    seen: list[str] = []
    try:
        with _progress() as prog, _run_warnings(seen):
            bar = _Bar(prog)
            path = scenarios.reproduce(
                group, out, progress=bar, plant=plant, workers=workers,
                announce=lambda g: err.print(f"reproducing {g.name}: {g.summary}", highlight=False))
    except ValueError as exc:
        _fail(exc)
    except (SimulationDiverged, SafeStop) as exc:
        _diverged(exc, out / "diverged-partial", seen)
    _show_warnings(seen)
    console.print(f"wrote {path / 'summary.md'}")


def _parse_grid(items) -> dict:
    """``["k=1,2", "m=a"]`` → ``{"k": [1, 2], "m": ["a"]}``; text that is not a Python literal
    stays text, for the configuration to coerce or refuse by name."""
    spec = {}
    for item in items:
        if "=" not in item:
            raise ValueError(f"expected key=v1,v2,..., got {item!r}")
        key, vals = item.split("=", 1)
        spec[key.strip()] = [_literal(v.strip()) for v in vals.split(",")]
    return spec


def _literal(text: str):
    if text[:1] not in tuple("0123456789-.(["):
        return text
    try:
        return ast.literal_eval(text)
    except (ValueError, TypeError, SyntaxError, MemoryError, RecursionError):
        return text


def _sweep_table(stem: Path, spec: dict, points: list) -> Path:
    from forcelab.report.tables import write_table

    keys = sorted({k for p in points if p.metrics for k in p.metrics})
    header = list(spec) + ["seed"] + keys + ["error"]
    rows = [[p.overrides[k] for k in spec] + [p.seed] +
            [p.metrics.get(k, float("nan")) if p.metrics else float("nan") for k in keys] +
            [p.error or ""] for p in points]
    return write_table(stem, header, rows)[0]


@app.command()
def sweep(name: str,
          grid: list[str] = typer.Option(..., "--grid", help="key=v1,v2,... (repeatable)"),
          seeds: int = typer.Option(1, min=1, help="number of seeds per point (0..n-1)"),
          dask: bool = typer.Option(False, "--dask", help="run on a local dask cluster"),
          out: Path = typer.Option(Path("forcelab-out/sweeps"), help="output folder")) -> None:
    """Sweep a scenario over a parameter grid; write a CSV/Markdown table of true-signal metrics.

    Each point is also saved in OUT/NAME-points/ as it finishes, so an interrupted sweep keeps
    what it finished.
    """
    from forcelab import scenarios
    from forcelab.scenarios.sweeps import grid_points
    from forcelab.scenarios.sweeps import sweep as run_sweep

    try:
        spec = _parse_grid(grid)
        combos = grid_points(spec)
        for p in combos:  # every point's values, not only the first's, before any work
            scenarios.config(name, p)
    except BAD_INPUT as exc:
        _fail(exc)
    stem = out / name.replace("/", "_")
    points_dir = stem.with_name(stem.name + "-points")
    for old in points_dir.glob("point-*.json"):  # a previous sweep's points would mix in
        old.unlink()
    if dask:  # else the workers log several lines each when Ctrl-C cancels their tasks
        os.environ.setdefault("DASK_LOGGING__DISTRIBUTED", "error")

    def kept() -> str:
        n = len(list(points_dir.glob("point-*.json")))
        return f"kept {n} of {len(combos) * seeds} sweep points in {points_dir}"

    seen: list[str] = []
    try:
        with _progress() as prog, _run_warnings(seen):
            bar = _Bar(prog)
            bar.start(f"sweep {name}")
            points = run_sweep(name, spec, range(seeds), client="dask" if dask else None,
                               progress=bar, out=points_dir)
    except KeyboardInterrupt:
        _fail(f"interrupted; {kept()}", 130)
    except ValueError as exc:  # a value the library checks only when it builds a point
        _fail(f"{_text(exc)} ({kept()})")
    _show_warnings(seen)
    csv_path = _sweep_table(stem, spec, points)
    # as written: a unit such as "[s]" in an error is no rich markup, a wrapped row no table
    console.print(csv_path.with_suffix(".md").read_text(), markup=False, highlight=False,
                  soft_wrap=True)
    console.print(f"saved {csv_path}")
    diverged = sum(1 for p in points if p.error)
    if diverged:
        _fail(f"{diverged} of {len(points)} sweep points diverged; see the error column of "
              f"{csv_path}", 3)


@app.command()
def faults(names: list[str] | None = typer.Argument(
               None, help="scenarios (default: one per controller of forcelab)"),
           duration: float = typer.Option(2.0, help="each run's sim.duration [s]"),
           plant: str = typer.Option("model", help="true plant: model or mujoco"),
           seed: int = typer.Option(0, min=0, help="noise and fault seed"),
           out: Path = typer.Option(Path("forcelab-out/faults"), help="output folder")) -> None:
    """Run each scenario fault-free and under every fault; write the fault matrix.

    faults.csv and faults.md say, for each scenario × fault, whether it survived (with its
    true-signal errors beside the fault-free run's), stopped safely, diverged, or the fault
    does not apply.
    """
    from forcelab import scenarios
    from forcelab.report.faults import EVERY_CONTROLLER, fault_matrix, matrix_markdown
    from forcelab.report.faults import write_fault_matrix
    from forcelab.sections import PLANTS
    from forcelab.validation import choice

    names = list(names or EVERY_CONTROLLER)
    try:
        choice(plant, PLANTS, "plant")
        for name in names:  # every name and the duration, before any work
            scenarios.config(name, {"sim.duration": duration})
    except BAD_INPUT as exc:
        _fail(exc)
    seen: list[str] = []
    try:
        with _progress() as prog, _run_warnings(seen):
            bar = _Bar(prog)
            bar.start("fault matrix")
            rows = fault_matrix(names, duration=duration, plant=plant, seed=seed,
                                progress=lambda k, n, label: bar(k, n))
    except ValueError as exc:
        _fail(exc)
    except KeyboardInterrupt:
        _fail("interrupted; nothing saved", 130)
    _show_warnings(seen)
    csv_path, _ = write_fault_matrix(rows, out / "faults")
    console.print(matrix_markdown(rows), markup=False, highlight=False, soft_wrap=True)
    console.print(f"saved {csv_path} and {csv_path.with_suffix('.md')}")


@app.command()
def bench(names: list[str] | None = typer.Argument(
              None, help="scenarios (default: one per controller of forcelab)"),
          ticks: int = typer.Option(500, min=10, help="ticks per timed block"),
          repeats: int = typer.Option(7, min=1, help="timed blocks (the median is reported)"),
          reproduce_: bool = typer.Option(False, "--reproduce",
                                          help="also time every reproduce group"),
          out: Path = typer.Option(Path("forcelab-out/bench"), help="output folder")) -> None:
    """Time each controller's step, each plant's step and each closed-loop tick, as
    multiples of MuJoCo's mj_step on the same arm measured in the same run."""
    from forcelab import scenarios
    from forcelab.report.bench import bench_reproduce
    from forcelab.report.bench import bench as run_bench
    from forcelab.report.faults import EVERY_CONTROLLER
    from forcelab.report.tables import write_records, write_table

    names = list(names or EVERY_CONTROLLER)
    try:
        for name in names:
            scenarios.get(name)
    except BAD_INPUT as exc:
        _fail(exc)
    with _progress() as prog:
        bar = _Bar(prog)
        bar.start("bench")
        rows = run_bench(names, ticks, repeats, progress=bar)
        times = bench_reproduce(scenarios.groups(), out / "reproduce") if reproduce_ else {}
    csv_path, md_path = write_records(out / "bench", rows)
    console.print(md_path.read_text(), markup=False, highlight=False, soft_wrap=True)
    if times:
        write_table(out / "reproduce", ["group", "wall_s"], list(times.items()))
        console.print(" ".join(f"{g} {t:.1f} s" for g, t in times.items())
                      + f"; total {sum(times.values()):.1f} s")
    console.print(f"saved {csv_path}")


def main(argv: list[str] | None = None) -> None:
    """The console entry point: every way the app can fail becomes one stderr line and a status."""
    args = sys.argv[1:] if argv is None else list(argv)
    code = 0
    try:
        # standalone_mode=False: usage errors come back as exceptions, not as click's boxed panel;
        # a bare "forcelab" shows the help, as --help does
        code = app(args=args or ["--help"], prog_name=PROG, standalone_mode=False)
    except UsageLikeError as exc:  # unknown option or command, missing argument, bad option value
        _say(f"error: {exc.format_message() or type(exc).__name__}")
        code = getattr(exc, "exit_code", 2)
    except typer.Abort:
        _say("error: aborted")
        code = 1
    except KeyboardInterrupt:  # before a command starts (typer turns one inside into 130)
        _say("interrupted")
        code = 130
    except Exception as exc:  # a bug, not bad input: named, but without the traceback
        if os.environ.get("FORCELAB_TRACEBACK"):
            raise
        _say(f"error: {type(exc).__name__}: {_text(exc)} (FORCELAB_TRACEBACK=1 shows where)")
        code = 1
    sys.exit(code if isinstance(code, int) else 0)


if __name__ == "__main__":
    main()
