"""Command-line interface (thin: it parses arguments and calls the library).

Exit status (:data:`EXIT_CODES`, also in ``forcelab --help`` and the README): 0 done; 1 an
unexpected error (a bug); 2 bad input (a usage error or a value the library refuses); 3 a
simulation diverged (its partial result is saved); 4 a controller stopped safely
(``SafeStop``, e.g. a sensor silent too long under a fault; its partial result is saved); 5 a
computation failed: an LMI synthesis or its solver found no verified design
(:data:`FAILED_COMPUTATIONS`: ``SynthesisError``, ``SolverFailure``, ``ValueError``
subclasses that are not bad input, from any command), or ``reproduce`` could not compute
some groups (whatever their reason: each is one line naming it and why, while every other
group, ``summary.md`` and the page are written); 130 interrupted.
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
from rich.table import Table

try:  # typer >= 0.22 carries its own click, whose usage errors derive from TyperException
    from typer import TyperException as UsageLikeError
except ImportError:  # older typer runs on click itself
    from click import ClickException as UsageLikeError

PROG = "forcelab"
#: What reading a user's values may raise: each means bad input (exit 2), not a bug; except
#: a failed computation (:func:`_failed_computations`), which is a ``ValueError`` too.
BAD_INPUT = (ValueError, TypeError, ArithmeticError)
#: The exit statuses, for ``forcelab --help`` and the README (tests/test_readme.py checks).
EXIT_CODES = {0: "done", 1: "unexpected error (a bug; FORCELAB_TRACEBACK=1 shows where)",
              2: "bad input", 3: "a simulation diverged (partial result saved)",
              4: "stopped safely (partial result saved)",
              5: "a computation failed (LMI synthesis or solver; reproduce: some groups)",
              130: "interrupted"}
FAILED = 5
#: The exceptions that mean a failed computation (exit 5), by module and class name: an
#: LMI synthesis that found no verified design, its SDP solver routes all failing.
FAILED_COMPUTATIONS = (("forcelab.synthesis.nonfragile_hinf", "SynthesisError"),
                       ("forcelab.synthesis.solvers", "SolverFailure"))

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="forcelab: force/position control of robot manipulators.",
                  epilog="Exit status: " + "; ".join(f"{k} {v}" for k, v in EXIT_CODES.items())
                  + ". Every error is one line on stderr.")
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


def _compile_notice(stream=None):
    """On a terminal, say once when numba starts compiling forcelab's kernels (a fresh
    machine or environment: 30–60 s before a first run, cached afterwards), so that the
    first run's silence is explained; nothing where stderr is not a terminal (a pipe, a
    test, a log keeps its lines as they were). Returns the listener (``stream``: where it
    writes, for a test), or ``None`` when none is installed."""
    if stream is None and not sys.stderr.isatty():
        return None
    from numba.core import event       # the first simulate imports numba anyway

    class Notice(event.Listener):
        said = False

        def on_start(self, ev):
            d = (ev.data or {}).get("dispatcher")
            module = getattr(getattr(d, "py_func", None), "__module__", "") or ""
            if not self.said and module.startswith("forcelab."):
                self.said = True
                print(f"{PROG}: compiling the numba kernels for this machine (once: 30-60 s; "
                      "cached afterwards)", file=stream or sys.stderr, flush=True)

        def on_end(self, ev):
            pass

    notice = Notice()
    event.register("numba:compile", notice)
    return notice


@contextlib.contextmanager
def _run_warnings(seen: list):
    """Collect into ``seen`` the warnings forcelab issues in this process (its own classes:
    :class:`~forcelab.sim.checks.ContactWarning`, ...), for :func:`_show_warnings` to print
    as one line each instead of Python's two-line format; a forked worker process, whose
    list the CLI never sees, prints each as its line at once. Other warnings show as usual."""
    from forcelab.controllers.task_space import GainWarning
    from forcelab.sim.checks import ContactWarning
    from forcelab.sim.simulate import LimitWarning
    from forcelab.stability.check import StabilityWarning

    pid = os.getpid()
    with warnings.catch_warnings():
        for category in (ContactWarning, GainWarning, LimitWarning, StabilityWarning):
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


def _failed_computation(exc: BaseException) -> bool:
    """Whether ``exc`` is a failed computation (:data:`FAILED_COMPUTATIONS`), looked up among
    the modules already imported (one that is not cannot have raised it)."""
    for module, name in FAILED_COMPUTATIONS:
        cls = getattr(sys.modules.get(module), name, None)
        if cls is not None and isinstance(exc, cls):
            return True
    return False


def _fail(what, code: int = 2, note: str = "") -> NoReturn:
    """Report ``what`` (an exception or a message) and ``note`` after it as one error line
    and exit with ``code``;
    a failed computation (an LMI synthesis, its solver) exits 5 whatever the caller's code,
    its line saying so (``computation failed: ...``), since it is a ``ValueError`` that
    every command's bad-input handler would otherwise report as bad input."""
    note = f" {note}" if note else ""
    if isinstance(what, BaseException) and _failed_computation(what):
        _say(f"error: computation failed: {type(what).__name__}: {_text(what)}{note}")
        raise typer.Exit(FAILED)
    _say("error: " + (_text(what) if isinstance(what, BaseException) else what) + note)
    raise typer.Exit(code)


def _numbered(path: Path):
    """``path``, then ``path-2``, ``path-3``, ... (the candidates for a fresh name)."""
    for n in range(1, 100_000):
        yield path if n == 1 else path.with_name(f"{path.name}-{n}")
    raise FileExistsError(f"{path}: no free numbered name beside it")


def _claim(folder: Path) -> bool:
    """Create ``folder`` with an exclusive ``mkdir`` (two runs at once never both get it);
    True if it is now ours: newly made, or already there and empty."""
    try:
        folder.mkdir(parents=True)
        return True
    except FileExistsError:
        return folder.is_dir() and not any(folder.iterdir())


def fresh_folder(path: Path) -> Path:
    """``path`` if it is absent or an empty folder, else the first of ``path-2``, ``path-3``,
    ... that is: an earlier result is never overwritten. The folder is created."""
    return next(c for c in _numbered(Path(path)) if _claim(c))


def _kept_note(wanted: Path, got: Path, what: str) -> str:
    return "" if wanted == got else f"; {wanted} holds an earlier {what}, kept as it was"


def _diverged(exc, directory: Path, seen=()) -> NoReturn:
    """A :class:`SimulationDiverged` (exit 3) or :class:`SafeStop` (exit 4): the partial
    result saved in ``directory`` (a numbered one beside it where that holds an earlier
    result: :func:`fresh_folder`), its warnings, and one line naming it."""
    from forcelab import SafeStop

    _show_warnings(seen, exc.result)
    d = exc.result.save(fresh_folder(directory))
    stopped = isinstance(exc, SafeStop)
    _fail(f"{'stopped safely: ' if stopped else ''}{exc}; partial result saved in {d}",
          4 if stopped else 3)


class _Bar:
    """A rich progress bar driven by the simulator's ``progress(k, n)`` callback."""

    def __init__(self, progress):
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


def _progress():
    """The progress display of a command that runs something (rich.progress is imported
    here, not at start-up: ``--help`` and ``list`` never need it)."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                    TimeElapsedColumn(), console=err, transient=True, disable=not err.is_terminal)


def _batch(label: str, work):
    """``work(progress)`` under one progress bar (``progress(k, n, label)``), its warnings
    printed after, one line each: the library's refusal of a value is a one-line error
    (exit 2), Ctrl-C exits 130 with nothing saved. Returns what ``work`` returned."""
    seen: list[str] = []
    try:
        with _progress() as prog, _run_warnings(seen):
            bar = _Bar(prog)
            bar.start(label)
            out = work(lambda k, n, _label: bar(k, n))
    except ValueError as exc:
        _fail(exc)
    except KeyboardInterrupt:
        _fail("interrupted; nothing saved", 130)
    _show_warnings(seen)
    return out


@app.command("list")
def list_() -> None:
    """List the catalog: the papers' scenarios, the comparison's task × controller pairs
    (each runs by name too, and as its -realistic twin), the aliases and the reproduce
    groups."""
    # the light index (the catalog's names and summaries, tests/test_catalog_index.py keeps it
    # current): building the catalog to list it cost 1-2.5 s of imports (issue 25)
    from forcelab.scenarios import index

    table = Table("scenario", "summary")
    for name, summary in index.scenarios().items():
        table.add_row(name, summary)
    console.print(table)
    table = Table("comparison task", "controllers that support it (run as TASK/CONTROLLER)")
    for task, controllers in index.task_controllers().items():
        table.add_row(task, ", ".join(controllers))
    console.print(table)
    console.print("aliases: " + ", ".join(f"{a} = {t}" for a, t in index.ALIASES.items()))
    console.print("realistic twins: every pair and alias also runs as TASK/CONTROLLER-realistic "
                  "(the realistic condition, docs/conditions.md; an alias's twin is its "
                  "target's), as every scenario above has its -realistic twin")
    console.print("reproduce groups: " + ", ".join(index.groups()))


@app.command()
def describe(name: str) -> None:
    """List a scenario's parameters with their defaults and units."""
    from forcelab.scenarios import index

    try:
        index.check(name)   # an unknown name is refused before the catalog is built
        from forcelab import scenarios

        params = scenarios.describe(name)
    except ValueError as exc:
        _fail(exc)
    table = Table(title=name)
    table.add_column("key", no_wrap=True)           # a key is never cut (it is what one types)
    table.add_column("default", overflow="fold")
    table.add_column("unit", no_wrap=True)
    table.add_column("description", overflow="fold")
    for p in params:
        table.add_row(p.key, repr(p.value), p.unit, p.doc)
    console.print(table)


@app.command()
def run(name: str,
        set_: list[str] | None = typer.Option(None, "--set", help="override key=value"),
        plant: str = typer.Option("model", help="true plant: model (RK4 on the rigid-body "
                                  "model), mujoco (calibrated wall) or mujoco-native (MuJoCo's "
                                  "own contact)"),
        out: Path = typer.Option(Path("forcelab-out/runs"), help="output folder"),
        seed: int = typer.Option(0, min=0, help="noise seed"),
        plot: bool = typer.Option(False, "--plot", help="write the standard figure"),
        strict: bool = typer.Option(False, "--strict", help="refuse gains whose linearised "
                                    "loop is unstable or short of margin (docs/stability.md) "
                                    "instead of warning"),
        robot: str | None = typer.Option(None, "--robot", help="run on a real robot at this "
                                         "IP address (Franka FR3 through pylibfranka; "
                                         "docs/hardware.md) instead of a plant"),
        dry_run: bool = typer.Option(False, "--dry-run", help="with --robot: check the "
                                     "connection, model agreement, limits and gains; no motion"),
        force: str = typer.Option("robot", help="with --robot: force source, robot (its "
                                  "wrench estimate), observer (forcelab's momentum observer) "
                                  "or none"),
        start: str = typer.Option("move", help="with --robot: move to the scenario's start "
                                  "pose (slowly) or refuse"),
        realtime: str = typer.Option("enforce", help="with --robot: libfranka's real-time "
                                     "check, enforce (a real robot) or ignore (a simulator)")
        ) -> None:
    """Run one scenario; save NPZ, CSV and MAT results (and a figure with --plot).

    With --robot the scenario's controller, nominal model, reference and start pose drive
    the robot at that address (its log saved the same way; --dry-run checks only)."""
    _compile_notice()
    from forcelab import SafeStop, SimulationDiverged, scenarios
    from forcelab.config import parse_assignments
    from forcelab.metrics import summary

    try:
        overrides = parse_assignments(set_)
        scenarios.config(name, overrides)  # refuse bad values here, before any work
    except BAD_INPUT as exc:
        _fail(exc)
    if dry_run and robot is None:
        _fail("--dry-run needs --robot (the dry run checks a robot)")
    if robot is not None:
        _run_on_robot(name, overrides, robot, dry_run, force, start, realtime, out, plot)
        return
    seen: list[str] = []
    try:
        with _progress() as prog, _run_warnings(seen):
            bar = _Bar(prog)
            bar.start(name)
            result = scenarios.run(name, overrides, plant=plant, seed=seed, progress=bar,
                                   stability="strict" if strict else "warn")
    except ValueError as exc:  # the library's refusal of a parameter it checks at build time
        _fail(exc)
    except (SimulationDiverged, SafeStop) as exc:
        _diverged(exc, out / (name.replace("/", "_") + "-partial"), seen)
    except KeyboardInterrupt:
        _fail("interrupted; nothing saved", 130)
    _show_warnings(seen, result)
    wanted = out / name.replace("/", "_")
    d = result.save(fresh_folder(wanted))
    if plot:
        result.plot(d / "run.png")
    from forcelab.scenarios.sweeps import METRIC_UNITS

    table = Table("metric", "value", "unit", title=f"{name} (true signals)")
    for k, v in summary(result).items():
        table.add_row(k, f"{v:.5g}", METRIC_UNITS.get(k, ""))
    console.print(table)
    console.print(f"saved in {d} ({result.meta['wall_time_s']:.2f} s wall)"
                  + _kept_note(wanted, d, "run"), soft_wrap=True, highlight=False)


def robot_limits(cfg):
    """The hardware loop's limits (:class:`forcelab.hardware.HardwareLimits`, its defaults)
    with what the scenario's ``safety`` section sets: ``safety.force_cap`` (a finite value
    > 0), ``safety.workspace``, ``safety.torque_rate`` (> 0), so ``--set safety.force_cap=25``
    caps the robot's force as it caps the simulated one."""
    from forcelab.hardware import HardwareLimits

    safety, changes = getattr(cfg, "safety", None), {}
    if safety is not None:
        if 0.0 < safety.force_cap < float("inf"):
            changes["force_cap"] = safety.force_cap
        if safety.workspace:
            changes["workspace"] = safety.workspace
        if safety.torque_rate > 0.0:
            changes["torque_rate"] = safety.torque_rate
    return HardwareLimits(**changes)


def _run_on_robot(name, overrides, robot, dry, force, start, realtime, out, plot) -> None:
    """``forcelab run NAME --robot IP``: :func:`forcelab.hardware.run` (or ``dry_run``) with
    the scenario's controller, nominal model, reference and ``q0``; the log saved as a
    simulated run's, a stop's partial log beside it (exit 4)."""
    from forcelab import SafeStop, scenarios
    from forcelab.hardware import dry_run, run

    try:
        s = scenarios.build(name, overrides)
    except ValueError as exc:
        _fail(exc)
    model = getattr(s.controller, "robot", None)
    if model is None or not str(getattr(model, "name", "")).startswith("fr3"):
        _fail(f"{name}: its controller's model is not the FR3; --robot drives an FR3 "
              "(fr3-press/*)")
    kw = dict(model=model, q0=s.q0, start=start, realtime=realtime,
              limits=robot_limits(scenarios.config(name, overrides)))
    try:
        if dry:
            report = dry_run(s.controller, s.reference, robot, s.duration, force=force, **kw)
            for line in report.lines:
                console.print(line, highlight=False, soft_wrap=True)
            if not report.ok:
                _fail(f"dry run: {len(report.problems)} problem(s); nothing moved")
            console.print("dry run: every check passed; nothing moved", highlight=False)
            return
        result = run(s.controller, s.reference, robot, s.duration, force=force,
                     meta=dict(s.meta, scenario=name), **kw)
    except SafeStop as exc:
        if exc.result is None:
            _fail(f"stopped safely: {exc}; nothing logged", 4)
        _diverged(exc, out / (name.replace("/", "_") + "-robot-partial"))
    except (ValueError, ImportError) as exc:     # refused before any motion
        _fail(exc)
    except KeyboardInterrupt:
        _fail("interrupted before the motion; nothing saved", 130)
    except Exception as exc:
        if type(exc).__module__.split(".")[0] != "pylibfranka":
            raise
        _fail(f"robot at {robot}: {type(exc).__name__}: {_text(exc)}")
    wanted = out / (name.replace("/", "_") + "-robot")
    d = result.save(fresh_folder(wanted))
    if plot:
        result.plot(d / "run.png")
    t = result.meta["timing"]
    console.print(f"{name} on {robot}: {t['ticks']} ticks, compute median "
                  f"{t['compute_median_ms']:.3f} ms, p99 {t['compute_p99_ms']:.3f} ms, max "
                  f"{t['compute_max_ms']:.3f} ms, {t['missed_deadlines']} over the "
                  f"{t['budget_ms']:g} ms budget, success rate >= {t['success_rate_min']:.3g}; "
                  f"saved in {d}" + _kept_note(wanted, d, "run"), highlight=False,
                  soft_wrap=True)


@app.command()
def reproduce(group: str | None = typer.Argument(None, help="group (default: all)"),
              plant: str = typer.Option(
                  "model", help="true plant: model (every condition), mujoco or mujoco-native "
                                "(that condition's column only)"),
              out: Path | None = typer.Option(
                  None, help="output folder (default: forcelab-out, or forcelab-out/<plant>)"),
              workers: int | None = typer.Option(
                  None, min=1, help="groups run in parallel processes (default: one per core)"),
              set_: list[str] | None = typer.Option(
                  None, "--set", help="override key=value in every scenario of the group(s) "
                                      "that has the key")
              ) -> None:
    """Reproduce the papers' simulations: figures, tables and summary.md.

    --set applies to every scenario of the group (or of all groups) that has the key; a key
    none of them has is refused before any work. A group that fails does not stop the
    others: each failed group is one error line, the page lists it, and the exit status is 5.
    """
    _compile_notice()
    out = out or (Path("forcelab-out") / plant if plant != "model" else Path("forcelab-out"))
    from forcelab import scenarios
    from forcelab.config import parse_assignments
    from forcelab.scenarios.catalog import ReproduceFailed, check_group_overrides

    try:
        overrides = parse_assignments(set_)
        check_group_overrides(group, overrides)
    except BAD_INPUT as exc:
        _fail(exc)
    seen: list[str] = []
    failed: dict[str, str] = {}
    try:
        with _progress() as prog, _run_warnings(seen):
            bar = _Bar(prog)
            path = scenarios.reproduce(
                group, out, progress=bar, plant=plant, workers=workers, overrides=overrides,
                announce=lambda g: err.print(f"reproducing {g.name}: {g.summary}", highlight=False))
    except ReproduceFailed as exc:   # the other groups are written: so is the page, below
        path, failed = exc.out, exc.failures
    except ValueError as exc:
        _fail(exc)
    except KeyboardInterrupt:
        _fail("interrupted; summary.md and the page not written", 130)
    _show_warnings(seen)
    from forcelab.report.html import tally, write_index

    try:
        page, counted = write_index(path), tally(path, None if group is None else [group])
    except ValueError as exc:    # a file in the folder the page cannot read: named, and
        page, counted = exc, ""  # no bad input (that was refused before any work)
    console.print(f"wrote {path / 'summary.md'}"
                  + ("" if isinstance(page, ValueError) else f" and {page}"))
    if counted:   # the groups of this reproduce, as the page counts them
        console.print(counted, highlight=False, soft_wrap=True)
    for name, why in failed.items():
        _say(f"error: group {name} failed: {why}")
    if isinstance(page, ValueError):
        _fail(f"the page could not be written: {_text(page)}", FAILED)
    if failed:
        _fail(f"{len(failed)} reproduce group(s) failed ({', '.join(failed)}); the others "
              f"are written in {path}", FAILED)


@app.command()
def report(directory: Path = typer.Argument(..., help="a folder reproduce wrote")) -> None:
    """Rebuild DIRECTORY/index.html (and DIRECTORY/claims.csv) from what is already there,
    rerunning nothing: every paper's claims with their verdicts, then each group's
    departures from its paper, tables and figures. See docs/report.md."""
    from forcelab.report.html import tally, write_index

    try:
        console.print(f"wrote {write_index(directory)}")
        counted = tally(directory)
    except ValueError as exc:
        _fail(exc)
    if counted:
        console.print(counted, highlight=False, soft_wrap=True)


def _parse_grid(items) -> dict:
    """``["k=1,2", "m=a"]`` → ``{"k": [1, 2], "m": ["a"]}``; text that is not a Python literal
    stays text, for the configuration to coerce or refuse by name."""
    spec = {}
    for item in items:
        if "=" not in item:
            raise ValueError(f"expected key=v1,v2,..., got {item!r}")
        key, vals = item.split("=", 1)
        if key.strip() in spec:   # else the later --grid would silently replace the earlier
            raise ValueError(f"--grid {key.strip()}: given twice (give its values once, "
                             "key=v1,v2,...)")
        spec[key.strip()] = [_literal(v.strip()) for v in vals.split(",")]
    return spec


def _literal(text: str):
    if text[:1] not in tuple("0123456789-.(["):
        return text
    try:
        return ast.literal_eval(text)
    except (ValueError, TypeError, SyntaxError, MemoryError, RecursionError):
        return text


def _top_level(item: str) -> str:
    """``key=(1,2),(3,4)`` with the commas inside brackets replaced by ``\x00`` in the
    values, so that :func:`_parse_grid` splits only between values (a tuple-valued key
    such as ``controller.force_ki``); put back by :func:`_untuple`."""
    depth, out = 0, []
    for ch in item:
        depth += ch in "([" and 1 or 0
        depth -= ch in ")]" and 1 or 0
        out.append("\x00" if ch == "," and depth > 0 else ch)
    return "".join(out)


def _untuple(spec: dict) -> dict:
    return {k: [_literal(v.replace("\x00", ",")) if isinstance(v, str) else v for v in vals]
            for k, vals in spec.items()}


def _sweep_table(stem: Path, spec: dict, points: list, units: dict) -> Path:
    from forcelab.report.tables import write_table
    from forcelab.scenarios.sweeps import METRIC_UNITS, with_unit

    keys = sorted({k for p in points if p.metrics for k in p.metrics})
    header = ([with_unit(k, units.get(k, "")) for k in spec] + ["seed"]
              + [with_unit(k, METRIC_UNITS.get(k, "")) for k in keys] + ["error"])
    rows = [[p.overrides[k] for k in spec] + [p.seed] +
            [p.metrics.get(k, float("nan")) if p.metrics else float("nan") for k in keys] +
            [p.error or ""] for p in points]
    fixed = points[0].fixed if points else {}
    pre = ("Fixed: " + ", ".join(f"{with_unit(k, units.get(k, ''))} = {v!r}"
                                 for k, v in fixed.items()) + "\n\n") if fixed else ""
    return write_table(stem, header, rows, preamble=pre)[0]


def _fresh_stem(stem: Path) -> Path:
    """``stem`` if neither its table nor its points folder holds an earlier sweep, else the
    first free ``stem-2``, ``stem-3``, ...; its points folder is claimed."""
    return next(c for c in _numbered(stem)
                if not (c.with_suffix(".csv").exists() or c.with_suffix(".md").exists())
                and _claim(c.with_name(c.name + "-points")))


def _split(text: str | None) -> list[str]:
    return [t.strip() for t in (text or "").split(",") if t.strip()]


@app.command()
def sweep(name: str = typer.Argument(
              ..., help="scenario (--grid), or with --samples: catalog names a,b,... or a "
                        "comparison task (every controller that supports it, or --controllers)"),
          grid: list[str] | None = typer.Option(None, "--grid",
                                                help="key=v1,v2,... (repeatable)"),
          set_: list[str] | None = typer.Option(None, "--set",
                                                help="fixed override key=value (repeatable)"),
          samples: int | None = typer.Option(
              None, min=1, help="Monte Carlo: random conditions per controller"),
          controllers: str | None = typer.Option(
              None, help="Monte Carlo: controllers a,b,... of the task NAME "
                         "(default: every controller that supports it)"),
          seed: int = typer.Option(0, min=0, help="Monte Carlo: the sweep's seed"),
          seeds: int = typer.Option(1, min=1, help="grid: number of seeds per point (0..n-1)"),
          scheduler: str | None = typer.Option(
              None, help="run on an existing dask cluster: tcp://HOST:PORT"),
          workers: int | None = typer.Option(
              None, min=1, help="local worker processes (1: serial in this process; default: "
                                "one per core for --samples, serial for --grid)"),
          dask: bool = typer.Option(False, "--dask", help="grid: run on a local dask cluster"),
          resume: bool = typer.Option(False, "--resume",
                                      help="Monte Carlo: run only the points OUT lacks"),
          plot: bool = typer.Option(True, "--plot/--no-plot", help="write the figure"),
          out: Path | None = typer.Option(
              None, help="grid: output folder (default forcelab-out/sweeps); Monte Carlo: the "
                         "sweep's folder (default forcelab-out/sweeps/NAME-montecarlo)"),
          strict: bool = typer.Option(
              False, "--strict", help="grid: do not run a point whose linearised loop is "
                                      "unstable or short of margin (its error says why)")) -> None:
    """Sweep a scenario over a grid (--grid), or controllers over random conditions (--samples).

    Grid: a CSV/Markdown table of true-signal metrics (units in the header) and a figure;
    each point is also saved in OUT/NAME-points/ as it finishes. Monte Carlo: per controller
    the median, 90th percentile and worst of each metric, the failure rate (diverged, stopped
    or judged unsafe) and the degraded rate (docs/verdicts.md); each point in
    OUT/points/<index>.json as it finishes, so --resume continues an interrupted sweep. A
    folder holding an earlier sweep is never overwritten: a numbered one beside it is used
    (and named), except with --resume. See docs/sweeps.md.
    """
    _compile_notice()
    if samples is None:
        if not grid:
            _fail("give --grid key=v1,v2,... (a grid sweep) or --samples N (Monte Carlo)")
        if controllers or resume:
            _fail(f"{'--controllers' if controllers else '--resume'} applies to Monte Carlo "
                  "sweeps (--samples N), not to --grid")
        _grid_sweep(name, grid, set_, seeds, dask, scheduler, workers, plot, out,
                    "strict" if strict else "warn")
    else:
        if grid:
            _fail("give either --grid (a grid sweep) or --samples (Monte Carlo), not both")
        if strict:
            _fail("--strict applies to grid sweeps (--grid), not to --samples")
        _montecarlo(name, controllers, set_, samples, seed, scheduler, workers, resume, plot,
                    out)


def _refresh_page(folder: Path) -> None:
    """Rebuild the report page of the reproduce folder that ``folder`` lies in (up to two
    levels above it), so that compare and sweep results show on it; nothing if none."""
    from forcelab.report.html import write_index

    for parent in list(Path(folder).resolve().parents)[:2]:
        if (parent / "index.html").is_file():
            console.print(f"updated {write_index(parent)}", highlight=False)
            return


def _cluster_env(local: bool) -> None:
    """An embedded cluster's processes log only what is critical (the environment can say
    otherwise: ``DASK_LOGGING__DISTRIBUTED=info``): else each worker logs several lines when
    Ctrl-C cancels its tasks, and a point the library refuses at build time is logged as a
    ~20-line "Compute Failed" ERROR with its traceback before the CLI's one line for it
    (the exception itself reaches the CLI through the client)."""
    if local:
        os.environ.setdefault("DASK_LOGGING__DISTRIBUTED", "critical")


def _grid_sweep(name, grid, set_, seeds, dask, scheduler, workers, plot, out,
                stability="warn") -> None:
    from forcelab import scenarios
    from forcelab.config import flatten, parse_assignments
    from forcelab.scenarios.sweeps import check_address, grid_points, open_client, plot_grid
    from forcelab.scenarios.sweeps import sweep as run_sweep

    try:
        spec = _untuple(_parse_grid([_top_level(item) for item in grid]))
        fixed = parse_assignments(set_)
        both = [k for k in fixed if k in spec]
        if both:
            raise ValueError(f"{both[0]!r} is given both in --set and in --grid")
        combos = grid_points(spec)
        for p in combos:  # every point's values, not only the first's, before any work
            scenarios.config(name, {**fixed, **p})
        held = {p.key: p.value for p in flatten(scenarios.config(name, fixed))}
        fixed = {k: held[k] for k in fixed}   # as the configuration holds them: 0.3, not "0.3"
        if scheduler is not None:
            check_address(scheduler)
    except BAD_INPUT as exc:
        _fail(exc)
    units = {p.key: p.unit for p in scenarios.describe(name)}
    wanted = (out or Path("forcelab-out/sweeps")) / name.replace("/", "_")
    stem = _fresh_stem(wanted)
    points_dir = stem.with_name(stem.name + "-points")
    n_workers = workers if workers is not None else (None if dask else 1)
    _cluster_env(n_workers != 1 and scheduler is None)

    def kept() -> str:
        n = len(list(points_dir.glob("point-*.json")))
        return f"kept {n} of {len(combos) * seeds} sweep points in {points_dir}"

    seen: list[str] = []
    try:
        with open_client(scheduler, n_workers) as client, _progress() as prog, \
                _run_warnings(seen):
            bar = _Bar(prog)
            bar.start(f"sweep {name}")
            points = run_sweep(name, spec, range(seeds), client=client, progress=bar,
                               out=points_dir, fixed=fixed, stability=stability)
    except KeyboardInterrupt:
        _fail(f"interrupted; {kept()}", 130)
    except ValueError as exc:  # a value the library checks only when it builds a point
        _fail(exc, note=f"({kept()})")
    _show_warnings(seen)
    csv_path = _sweep_table(stem, spec, points, units)
    if plot:
        plot_grid(points, spec, stem.with_suffix(".png"), f"sweep {name}", units)
    # as written: a unit such as "[s]" in an error is no rich markup, a wrapped row no table
    console.print(csv_path.with_suffix(".md").read_text(), markup=False, highlight=False,
                  soft_wrap=True)
    console.print(f"saved {csv_path}" + _kept_note(wanted, stem, "sweep"), soft_wrap=True,
                  highlight=False)
    _refresh_page(stem.parent)
    refused = sum(1 for p in points if p.error and p.error.startswith("refused: "))
    diverged = sum(1 for p in points if p.error) - refused
    if diverged or refused:
        what = " and ".join(w for n, w in ((diverged, f"{diverged} of {len(points)} sweep "
                                                      "points diverged"),
                                           (refused, f"{refused} of {len(points)} were "
                                                     "refused as unstable (--strict)")) if n)
        _fail(f"{what}; see the error column of {csv_path}", 3)


def _montecarlo(name, controllers, set_, samples, seed, scheduler, workers, resume, plot,
                out) -> None:
    import time

    from forcelab.comparison import task_names
    from forcelab.config import parse_assignments
    from forcelab.scenarios import montecarlo as mc
    from forcelab.scenarios import task_controllers
    from forcelab.scenarios.sweeps import check_address, open_client

    try:
        fixed = parse_assignments(set_)
        if controllers is None and name in task_names():
            chosen = task_controllers(name)
            _say(f"{name}: every controller that supports it ({len(chosen)}): "
                 + ", ".join(chosen))
            items = mc.comparison_scenarios(name, chosen)
        elif controllers is not None:
            chosen = _split(controllers)
            if not chosen:
                raise ValueError("--controllers: expected a,b,... (at least one name)")
            items = mc.comparison_scenarios(name, chosen)
        else:
            items = _split(name)
            if not items:
                raise ValueError("expected a scenario name, or a,b,...")
        ents = mc.entries(items, fixed)
        todo = mc.plan(ents, samples, seed)
        for p in todo:          # every sample's values, before any work
            e = next(x for x in ents if x.name == p.name)
            e.scenario.configure({**e.fixed, **p.overrides})
        if scheduler is not None:
            check_address(scheduler)
    except BAD_INPUT as exc:
        _fail(exc)
    wanted = out or Path("forcelab-out/sweeps") / (
        name.replace("/", "_").replace(",", "+") + "-montecarlo")
    if resume:
        folder = wanted
        if not (folder / "points").is_dir():
            _fail(f"--resume: {folder} holds no sweep points to continue (run without "
                  "--resume to start one)")
    else:
        folder = fresh_folder(wanted)
    items = [(e.scenario, e.ref) for e in ents]
    _cluster_env(workers != 1 and scheduler is None)

    def kept() -> str:
        n = len(list((folder / "points").glob("*.json")))
        return (f"kept {n} of {len(todo)} sweep points in {folder / 'points'}; "
                f"--out {folder} --resume continues")

    seen: list[str] = []
    t0 = time.perf_counter()
    try:
        with open_client(scheduler, workers) as client, _progress() as prog, \
                _run_warnings(seen):
            bar = _Bar(prog)
            bar.start(f"Monte Carlo {name}")
            n_workers = 1 if client is None else len(client.scheduler_info()["workers"])
            result = mc.montecarlo(items, samples, seed, fixed, client=client, out=folder,
                                   resume=resume, progress=bar)
    except KeyboardInterrupt:
        _fail(f"interrupted; {kept()}", 130)
    except ValueError as exc:
        _fail(exc, note=f"({kept()})")
    wall = time.perf_counter() - t0
    _show_warnings(seen)
    paths = mc.write_report(result, folder, plot_it=plot)
    console.print(paths["summary.md"].read_text(), markup=False, highlight=False,
                  soft_wrap=True)
    console.print(f"saved {folder} ({len(todo)} points, {wall:.1f} s wall on {n_workers} "
                  f"worker{'s' if n_workers != 1 else ''})" + _kept_note(wanted, folder, "sweep"),
                  soft_wrap=True, highlight=False)
    _refresh_page(folder)


@app.command()
def faults(names: list[str] | None = typer.Argument(
               None, help="scenarios (default: one per controller of forcelab)"),
           duration: float = typer.Option(2.0, help="each run's sim.duration [s]"),
           plant: str = typer.Option("model", help="true plant: model, mujoco or mujoco-native"),
           seed: int = typer.Option(0, min=0, help="noise and fault seed"),
           out: Path = typer.Option(Path("forcelab-out/faults"), help="output folder")) -> None:
    """Run each scenario fault-free and under every fault; write the fault matrix.

    faults.csv and faults.md say, for each scenario × fault, whether the run finished ok,
    degraded or unsafe (overshoot, windup, contact losses, lag, limit violations, and its
    force and motion errors against the fault-free run's; docs/verdicts.md), stopped safely,
    diverged, or the fault does not apply.
    """
    _compile_notice()
    from forcelab import scenarios
    from forcelab.app.faults import (
        EVERY_CONTROLLER,
        fault_matrix,
        matrix_markdown,
        write_fault_matrix,
    )
    from forcelab.sections import PLANTS
    from forcelab.validation import choice

    names = list(names or EVERY_CONTROLLER)
    try:
        choice(plant, PLANTS, "plant")
        for name in names:  # every name and the duration, before any work
            scenarios.config(name, {"sim.duration": duration})
    except BAD_INPUT as exc:
        _fail(exc)
    rows = _batch("fault matrix", lambda progress: fault_matrix(
        names, duration=duration, plant=plant, seed=seed, progress=progress))
    csv_path, _ = write_fault_matrix(rows, out / "faults")
    console.print(matrix_markdown(rows), markup=False, highlight=False, soft_wrap=True)
    console.print(f"saved {csv_path} and {csv_path.with_suffix('.md')}")


@app.command()
def compare(entries: list[str] | None = typer.Argument(
                None, metavar="NAME", help="catalog names to compare (a pair TASK/"
                "CONTROLLER, an alias, a paper's scenario, a -realistic twin); with none, "
                "the task x controller grid"),
            tasks: str | None = typer.Option(
                None, help="comma-separated tasks (default: every task; with NAMEs: none)"),
            controllers: str | None = typer.Option(
                None, help="comma-separated controllers (default: every controller; with "
                           "NAMEs: none)"),
            plant: str = typer.Option("model", help="true plant: model, mujoco, mujoco-native, "
                                                    "both (model and mujoco) or all three"),
            duration: float | None = typer.Option(
                None, help="each run's sim.duration [s] (default: the task's)"),
            set_: list[str] | None = typer.Option(
                None, "--set", help="override key=value for every run that has the key "
                                    "(repeatable; refused if none has it)"),
            estimators: bool = typer.Option(
                False, "--estimators", help="score the force estimators instead"),
            estimator_names: str | None = typer.Option(
                None, "--estimator-names", help="with --estimators: comma-separated "
                "estimators (default: every estimator)"),
            out: Path = typer.Option(Path("forcelab-out/compare"), help="output folder"),
            strict: bool = typer.Option(False, "--strict", help="refuse (a failed row) a run "
                                        "whose linearised loop is unstable or short of "
                                        "margin, instead of warning")) -> None:
    """Every controller on the common tasks (or, with --estimators, every force estimator
    against the true contact force); write one table (CSV, Markdown) and one plot per task.

    A pair that cannot run is a row saying why ("needs a wrist F/T sensor"); a diverged run
    is a row saying when. A run that finishes is judged ok, degraded or unsafe (overshoot,
    windup, contact losses, lag, limit violations; docs/verdicts.md), and the console shows
    each task's controllers ranked by verdict, then force error, with the criteria. Every
    error figure is from the plant's true signals.

    NAMEs (any catalog name, `forcelab list`) join the same table: a pair or an alias in its
    task's group, a -realistic twin there as CONTROLLER-realistic, a paper scenario that is
    no pair in a group named after its study. With --tasks/--controllers too, the grid's rows
    come first in each group (docs/comparison.md).
    """
    _compile_notice()
    names = (lambda text: None if text is None else _split(text))
    entries = list(entries or ())
    if estimators:
        if entries:
            _fail("catalog NAMEs do not apply to --estimators (use --tasks, --estimator-names)")
        if controllers is not None or set_:
            _fail(f"{'--controllers' if controllers is not None else '--set'} does not apply "
                  "to --estimators (use --estimator-names)")
        return _compare_estimators(names(tasks), names(estimator_names), plant, duration, out)
    if estimator_names is not None:
        _fail("--estimator-names needs --estimators")
    from forcelab.app.compare import compare as run_compare
    from forcelab.comparison import controller_names, task_names, write_comparison
    from forcelab.comparison.run import ranked_summary
    from forcelab.scenarios import get
    from forcelab.validation import choice, unknown

    try:
        from forcelab.sections import PLANTS

        plants = {**{p: (p,) for p in PLANTS}, "both": ("model", "mujoco"),
                  "all": PLANTS}[choice(plant, (*PLANTS, "both", "all"), "plant")]
        for given, valid, what in ((names(tasks), task_names(), "task"),
                                   (names(controllers), controller_names(), "controller")):
            for n in given or ():
                if n not in valid:
                    raise unknown(what, n, valid)
        if duration is not None and not duration > 0:
            raise ValueError(f"--duration must be > 0 s, got {duration}")
        for n in entries:
            get(n)
        from forcelab.config import parse_assignments

        # a key no run has, or a value one refuses: refused by run_compare before any run
        common = parse_assignments(set_ or [])
    except BAD_INPUT as exc:
        _fail(exc)
    rows = _batch("compare", lambda progress: run_compare(
        entries, names(tasks), names(controllers), plants, duration=duration,
        progress=progress, common=common, stability="strict" if strict else "warn"))
    paths = write_comparison(out, rows)
    console.print(ranked_summary(rows), markup=False, highlight=False, soft_wrap=True)
    console.print(f"saved {', '.join(str(p) for p in paths)}")
    _refresh_page(out)


def _compare_estimators(tasks, estimators, plant, duration, out) -> None:
    """``forcelab compare --estimators``: the force-estimation benchmark (model plant)."""
    from forcelab.app.estimation import (estimator_benchmark, summary_table,
                                                write_estimator_table)
    from forcelab.report.tables import markdown_table

    if plant != "model":
        _fail("--estimators runs on the model plant only (--plant model)")
    rows = _batch("force estimators", lambda progress: estimator_benchmark(
        tasks, estimators, duration=duration, progress=progress))
    paths = write_estimator_table(out, rows)
    console.print(markdown_table(*summary_table(rows)), markup=False, highlight=False,
                  soft_wrap=True)
    console.print(f"saved {', '.join(str(p) for p in paths)}")
    _refresh_page(out)


#: Studies whose controllers are synthesised: name -> (designs module, scenarios module).
SYNTHESIZED = {"zhou": ("forcelab.studies.zhou.designs", "forcelab.studies.zhou.scenarios")}


@app.command()
def synthesize(study: str = typer.Argument(..., help="study: zhou (Paper B's LMI designs)"),
               write: bool = typer.Option(
                   False, "--write", help="rewrite the study's stored design file (for a "
                   "commit that says why)"),
               out: Path | None = typer.Option(
                   None, help="write the fresh records to this JSON file instead")) -> None:
    """Synthesise a study's designs from scratch on this machine (Paper B: the non-fragile H∞
    DOF LMIs of §4, every parameter set a scenario builds), verify each independently and
    print it beside the stored design that the scenarios load.
    """
    import importlib

    from forcelab.synthesis import SynthesisError
    from forcelab.validation import choice

    try:
        choice(study, SYNTHESIZED, "study")
        if out is not None and (out.is_dir() or not out.parent.is_dir()):
            raise ValueError(f"--out {out}: expected a file in an existing folder (refused "
                             "before the synthesis, not after it)")
    except ValueError as exc:
        _fail(exc)
    designs, scen = (importlib.import_module(m) for m in SYNTHESIZED[study])
    params = scen.design_parameters()
    records = []
    try:
        for leak, centre, radius in params:
            err.print(f"synthesising leak={leak:g}, disk D({centre:g}, {radius:g}) ...",
                      highlight=False)
            syn = designs.synthesise(leak, centre, radius)
            records.append(designs.record(leak, centre, radius, syn))
            stored = designs.certified(leak, centre, radius)
            console.print(f"leak={leak:g}, D({centre:g}, {radius:g}): fresh γ = {syn.gamma:.6g} "
                          f"by {', '.join(syn.routes)}; stored γ = {stored.gamma:.6g}\n  "
                          f"{syn.verification.summary()}", highlight=False, soft_wrap=True)
    except SynthesisError as exc:
        _fail(exc, FAILED)
    if write or out is not None:
        target = designs.write_designs(records, designs.DESIGN_FILE if write else out)
        console.print(f"wrote {target}", highlight=False)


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
    _compile_notice()
    from forcelab import scenarios
    from forcelab.app.bench import bench as run_bench
    from forcelab.app.bench import bench_reproduce
    from forcelab.app.faults import EVERY_CONTROLLER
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


@app.command()
def identify(name: str,
             set_: list[str] | None = typer.Option(None, "--set", help="override key=value"),
             periods: int = typer.Option(3, min=2, help="excitation periods (the last "
                                         "validates the fit)"),
             iterations: int = typer.Option(10, min=1, help="excitation design iterations"),
             seed: int = typer.Option(0, min=0, help="design and noise seed"),
             plant: str = typer.Option("model", help="the true plant identified: model or "
                                       "mujoco (rigid joints)"),
             out: Path = typer.Option(Path("forcelab-out/identify"), help="output folder")
             ) -> None:
    """Identify a scenario's arm on its own true plant (in free space, with the scenario's
    sensors): inertial parameters and joint friction with their standard errors, written to
    identified.json, and the validation period's torques (torques.png). Reuse it with
    --set nominal.model_file=.../identified.json, or identify before each run with
    --set nominal.source=identified."""
    _compile_notice()
    from forcelab import scenarios
    from forcelab.app.identify import identify as run_identify
    from forcelab.app.identify import write
    from forcelab.config import parse_assignments

    try:
        overrides = parse_assignments(set_)
        scenarios.config(name, overrides)
        with console.status(f"identifying {name}"):
            found = run_identify(name, overrides, periods=periods, iterations=iterations,
                                 seed=seed, plant=plant)
    except BAD_INPUT as exc:
        _fail(exc)
    f = found.fit
    table = Table(title=f"{name}: identified (base columns; the others keep the told value)")
    for col in ("parameter", "value", "std. error", "told"):
        table.add_column(col, no_wrap=col == "parameter")
    for n, v, e, ok, t in zip(f.names, f.theta, f.stderr, f.identified, found.told):
        if ok:
            table.add_row(n, f"{v:.5g}", f"{e:.2g}", f"{t:.5g}")
    console.print(table)
    console.print(f"condition number {f.condition:.3g}; {f.samples} samples; validation "
                  f"torque RMS error {found.rms_identified:.3g} N m identified, "
                  f"{found.rms_told:.3g} N m told (torques {found.rms_torque:.3g} N m RMS)")
    paths = write(found, out / name.replace("/", "_"))
    console.print("saved " + " and ".join(str(p) for p in paths))


@app.command()
def stability(name: str = typer.Argument(..., help="scenario (any catalog name)"),
              grid: list[str] | None = typer.Option(
                  None, "--grid", help="key=v1,v2,... (one or two; e.g. environment."
                  "stiffness, a controller gain, faults.delay_ticks, sim.dt_control)"),
              set_: list[str] | None = typer.Option(None, "--set",
                                                    help="fixed override key=value"),
              plant: str = typer.Option("model", help="true plant of the simulated cells"),
              scheduler: str | None = typer.Option(
                  None, help="run the cells on an existing dask cluster: tcp://HOST:PORT"),
              workers: int | None = typer.Option(
                  None, min=1, help="local worker processes (1: serial; default: serial, "
                                    "or one per core with --dask)"),
              dask: bool = typer.Option(False, "--dask", help="run on a local dask cluster"),
              plot: bool = typer.Option(True, "--plot/--no-plot", help="write the heat map"),
              out: Path = typer.Option(Path("forcelab-out/stability"),
                                       help="output folder")) -> None:
    """A stability map: the predicted margin of NAME's linearised loop over one or two
    parameters (a heat map, the predicted boundary at 0 dB outlined) with each cell's
    simulated outcome (settled, oscillating, lost contact, diverged) drawn on it; the
    table beside it as CSV and Markdown. Cells run like a sweep's points (serially, or on
    dask). See docs/stability.md."""
    _compile_notice()
    from forcelab.app.stability_map import stability_map, write_map
    from forcelab.config import flatten, parse_assignments
    from forcelab.scenarios.catalog import config, get
    from forcelab.scenarios.sweeps import check_address, open_client

    try:
        if not grid:
            raise ValueError("give --grid key=v1,v2,... (one or two)")
        spec = _untuple(_parse_grid([_top_level(item) for item in grid]))
        fixed = parse_assignments(set_)
        both = [k for k in fixed if k in spec]
        if both:
            raise ValueError(f"{both[0]!r} is given both in --set and in --grid")
        if plant not in get(name).plants:
            raise ValueError(f"plant {plant!r}: {name} runs on {', '.join(get(name).plants)}")
        held = {p.key: p.value for p in flatten(config(name, fixed))}
        fixed = {k: held[k] for k in fixed}  # as the configuration holds them: 2.0, not "2"
        if scheduler is not None:
            check_address(scheduler)
    except BAD_INPUT as exc:
        _fail(exc)
    n_workers = workers if workers is not None else (None if dask else 1)
    _cluster_env(n_workers != 1 and scheduler is None)
    seen: list[str] = []
    try:
        with open_client(scheduler, n_workers) as client, _progress() as prog, \
                _run_warnings(seen):
            bar = _Bar(prog)
            bar.start(f"stability {name}")
            cells = stability_map(name, spec, fixed, client, bar, plant)
    except KeyboardInterrupt:
        _fail("interrupted; nothing saved", 130)
    except ValueError as exc:
        _fail(exc)
    _show_warnings(seen)
    folder = fresh_folder(out / name.replace("/", "_"))
    paths = write_map(folder / "stability", cells, spec, fixed, title=name, plot=plot)
    console.print(paths[1].read_text(), markup=False, highlight=False, soft_wrap=True)
    console.print("saved " + ", ".join(str(p) for p in paths), soft_wrap=True,
                  highlight=False)


def main(argv: list[str] | None = None) -> None:
    """The console entry point: every way the app can fail becomes one stderr line and a status."""
    args = sys.argv[1:] if argv is None else list(argv)
    code = 0
    try:
        # standalone_mode=False: usage errors come back as exceptions, not as click's boxed panel;
        # a bare "forcelab" shows the help, as --help does. A bare "forcelab list" (no option
        # to parse) is answered directly: typer coerces its absent --help flag through
        # pydantic, whose import cost 0.13 s of the 0.43 s the listing took (issue 25)
        code = (list_() if args == ["list"] else
                app(args=args or ["--help"], prog_name=PROG, standalone_mode=False))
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
        if _failed_computation(exc):   # where no handler named it: no bug either
            _say(f"error: computation failed: {type(exc).__name__}: {_text(exc)}")
            sys.exit(FAILED)
        _say(f"error: {type(exc).__name__}: {_text(exc)} (FORCELAB_TRACEBACK=1 shows where)")
        code = 1
    sys.exit(code if isinstance(code, int) else 0)


if __name__ == "__main__":
    main()
