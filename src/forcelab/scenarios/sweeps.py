"""Parameter sweeps over a scenario: in-process by default, on a dask cluster when it grows.

Each point runs :func:`forcelab.run` with one combination of overrides and one seed, and
returns the :func:`sweep_metrics` of its true signals (a small dict), so a sweep ships
numbers, not whole logs, between workers. Given a folder, each finished point is also
written there at once, atomically, so an interrupted sweep keeps whole files of what it finished.

What both kinds of sweep share lives here: the point metrics and their units, the cluster
(:func:`open_client`: serial, an embedded ``LocalCluster``, or a scheduler by address) and
the loop that runs points on it (:func:`run_points`). The Monte Carlo sweep is
:mod:`forcelab.scenarios.montecarlo`.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import os
import socket
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from forcelab.faults import SafeStop
from forcelab.files import atomic_write_text, jsonable
from forcelab.metrics import axes, summary, task_errors
from forcelab.scenarios.catalog import config, run
from forcelab.sim.simulate import SimulationDiverged
from forcelab.stability.check import UnstableGains

#: The unit of every metric :func:`sweep_metrics` returns (tables print it in the header).
METRIC_UNITS = {"iae_position": "m s", "rms_position": "m", "iae_joint": "rad s",
                "rms_joint": "rad", "iae_force": "N s", "rms_force": "N",
                "chattering": "N m/s", "steady_position": "m", "steady_force": "N",
                "overshoot_force": "N"}
#: The final fraction of a run over which the steady-state errors are averaged.
STEADY_FRACTION = 0.2


def steady_state_error(t, e, fraction: float = STEADY_FRACTION) -> float:
    """Mean of ``|e|`` (the Euclidean norm per sample of a vector error) over the last
    ``fraction`` of the run ``t`` (at least one sample), in ``e``'s unit."""
    t = np.asarray(t, float)
    e = np.asarray(e, float)
    a = np.abs(e) if e.ndim == 1 else np.linalg.norm(e, axis=1)
    keep = t >= t[-1] - fraction * (t[-1] - t[0]) - 1e-12
    return float(np.mean(a[keep]))


def overshoot(f, f_des) -> float:
    """How far the force ever went past the desired one in its own direction:
    ``max(0, max_t,i (f_i − f_des,i) sign f_des,i)`` over the samples and axes where a
    force is asked for (``f_des ≠ 0``); 0 where none is. In the force's unit."""
    f = np.asarray(f, float).reshape(len(f), -1)
    f_des = np.asarray(f_des, float).reshape(len(f_des), -1)
    asked = np.isfinite(f_des) & (f_des != 0.0)
    if not asked.any():
        return 0.0
    excess = (f - f_des) * np.sign(f_des)
    return float(max(0.0, np.max(excess[asked])))


def sweep_metrics(result) -> dict:
    """:func:`forcelab.metrics.summary` of the true signals, plus the steady-state errors
    (``steady_position`` [m], ``steady_force`` [N]: mean error magnitude over the last
    :data:`STEADY_FRACTION` of the run) and ``overshoot_force`` [N] (:func:`overshoot`), each
    where the run has that error. Units: :data:`METRIC_UNITS`."""
    out = summary(result)
    e_x, e_f = task_errors(result)
    if e_x.shape[1] and np.all(np.isfinite(e_x)):
        out["steady_position"] = steady_state_error(result.t, e_x)
    if e_f.shape[1] and np.all(np.isfinite(e_f)):
        out["steady_force"] = steady_state_error(result.t, e_f)
        fa = axes(result)[1]
        out["overshoot_force"] = overshoot(result.f_contact[:, fa], result.f_des[:, fa])
    return out


def with_unit(key: str, unit: str) -> str:
    """A table header: ``key [unit]``, or ``key`` alone for a dimensionless quantity."""
    return f"{key} [{unit}]" if unit else key


# ---- the cluster ----------------------------------------------------------------------

SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")


def check_address(address: str) -> tuple[str, int]:
    """``(host, port)`` of a scheduler address ``scheme://host:port``; ``ValueError``
    naming the address otherwise."""
    scheme, sep, rest = str(address).partition("://")
    host, colon, port = rest.rpartition(":")
    if not sep or scheme not in SCHEMES or not colon or not host or not port.isdigit() \
            or not 0 < int(port) < 65536:
        raise ValueError(f"scheduler address {address!r}: expected scheme://host:port with "
                         f"scheme one of {', '.join(SCHEMES)} (e.g. tcp://10.0.0.5:8786)")
    return host.strip("[]"), int(port)


@contextlib.contextmanager
def open_client(scheduler: str | None = None, workers: int | None = None, timeout=10.0):
    """Where points run: yields ``None`` (serial, in this process) or a dask ``Client``.

    ``scheduler`` (``tcp://host:port``) connects to an existing cluster; an address that is
    malformed or where no scheduler answers within ``timeout`` seconds is a ``ValueError``.
    Otherwise ``workers == 1`` runs serially and any other count (``None``: one per core)
    starts an embedded ``LocalCluster`` on this machine (processes, one thread each),
    closed on exit. Its workers ignore SIGINT (a terminal's Ctrl-C reaches every process of
    its group: this one stops the work and closes them) and close without a log line; a
    Ctrl-C during the cluster's start (a few seconds) is ignored with them.
    """
    if scheduler is not None:
        host, port = check_address(scheduler)
        try:  # a quick probe: a refused port fails at once, not after dask's retries
            socket.create_connection((host, port), timeout=timeout).close()
        except OSError as exc:
            raise ValueError(f"no dask scheduler reachable at {scheduler} "
                             f"({exc.strerror or exc})") from None
        from dask.distributed import Client

        try:
            client = Client(scheduler, timeout=f"{timeout}s")
        except (OSError, TimeoutError) as exc:
            raise ValueError(f"no dask scheduler answered at {scheduler} ({exc})") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = (os.cpu_count() or 1) if workers is None else int(workers)
    if n < 1:
        raise ValueError(f"workers = {n}: expected at least 1")
    if n == 1:
        yield None
        return
    from dask.distributed import Client, LocalCluster

    # dashboard on a free port: dashboard_address=None means dask's default :8787, which warns
    # (one more stderr line) when another cluster on the machine holds it
    with _sigint_ignored():   # the workers start ignoring Ctrl-C: it is this process's alone
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0")
    levels: dict = {}
    try:
        with cluster, Client(cluster) as client:
            try:
                yield client
            finally:
                levels = _quiet_shutdown(client)
    finally:
        _set_levels(levels)     # this process's loggers as they were, once it is closed


_DASK_LOGGERS = ("distributed", "tornado", "asyncio")


def _set_levels(levels: dict) -> dict:
    """Set the loggers ``{name: level}`` in this process; returns their previous levels."""
    import logging

    before = {name: logging.getLogger(name).level for name in levels}
    for name, level in levels.items():
        logging.getLogger(name).setLevel(level)
    return before


def _quiet_logs() -> dict:
    """dask's loggers (and those of tornado and asyncio under it) silenced in this process;
    returns their previous levels."""
    import logging

    return _set_levels(dict.fromkeys(_DASK_LOGGERS, logging.CRITICAL + 1))


def _quiet_shutdown(client) -> dict:
    """Before an embedded cluster closes: its workers' loggers and this process's (where its
    scheduler and nannies run) silenced, so that closing after a Ctrl-C, with tasks still
    running, logs nothing (a worker's heartbeat to a scheduler already gone is an ERROR
    with a 25-line traceback); what the work itself raised reached the caller already.
    Returns this process's previous levels."""
    with contextlib.suppress(Exception):
        client.run(_quiet_logs, on_error="ignore")
    return _quiet_logs()


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored while inside (in the main thread; elsewhere nothing changes), so that
    the processes started inside inherit it ignored: a terminal's Ctrl-C goes to the whole
    foreground process group, and each dask worker process would otherwise die of its own
    ``KeyboardInterrupt`` with some 30 lines of traceback while this process, which gets it
    too, cancels the tasks and closes the cluster. A nanny that restarts a worker later
    starts it with this process's handler again (a worker that died is rare, a Ctrl-C
    during that restart rarer)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def run_points(fn: Callable, args: list[tuple], client=None,
               done: Callable | None = None) -> list:
    """``[fn(*a) for a in args]``, serially (``client=None``) or on a dask ``Client``;
    ``done(k, result)`` is called in this process as each finishes (in completion order on
    a cluster), so a caller can save it at once. Results come back in ``args``' order."""
    out = [None] * len(args)
    if client is None:
        for k, a in enumerate(args):
            out[k] = fn(*a)
            if done is not None:
                done(k, out[k])
        return out
    from dask.distributed import as_completed

    futures = [client.submit(fn, *a, pure=False) for a in args]
    index = {f.key: k for k, f in enumerate(futures)}
    try:
        for fut, res in as_completed(futures, with_results=True):
            k = index[fut.key]
            out[k] = res
            if done is not None:
                done(k, res)
    finally:
        client.cancel([f for f in futures if not f.done()])
    return out


@dataclass(frozen=True)
class SweepPoint:
    overrides: dict
    seed: int
    metrics: dict | None
    error: str | None = None
    fixed: dict = field(default_factory=dict)


def grid_points(grid: dict) -> list[dict]:
    """The Cartesian product of ``{key: [values...]}`` as a list of override dicts."""
    if not grid:
        return [{}]
    keys = list(grid)
    for k in keys:
        if not isinstance(grid[k], (list, tuple)) or not grid[k]:
            raise ValueError(f"sweep values for {k!r} must be a non-empty list")
    return [dict(zip(keys, combo)) for combo in itertools.product(*(grid[k] for k in keys))]


def _run_point(name: str, overrides: dict, seed: int, fixed: dict | None = None,
               stability="warn") -> SweepPoint:
    fixed = dict(fixed or {})
    try:
        result = run(name, {**fixed, **overrides}, seed=seed, stability=stability)
        return SweepPoint(overrides, seed, sweep_metrics(result), fixed=fixed)
    except (SimulationDiverged, SafeStop) as exc:      # a point's outcome, not an error
        return SweepPoint(overrides, seed, None, str(exc), fixed=fixed)
    except UnstableGains as exc:                        # stability="strict": not run
        return SweepPoint(overrides, seed, None, f"refused: {exc}", fixed=fixed)


def point_path(out, k: int) -> Path:
    """The file of the ``k``-th point (0-based, in the order :func:`sweep` returns them)."""
    return Path(out) / f"point-{k:05d}.json"


def _write_point(out, name: str, k: int, point: SweepPoint) -> None:
    text = json.dumps({"scenario": name, "index": k, **asdict(point)}, indent=2,
                      default=jsonable)
    atomic_write_text(point_path(out, k), text)


def sweep(name: str, grid: dict, seeds=(0,), client=None, progress=None,
          out=None, fixed: dict | None = None, stability="warn") -> list[SweepPoint]:
    """Run ``name`` at every point of ``grid`` × ``seeds``.

    Parameters
    ----------
    name : str
        Scenario name.
    grid : dict
        ``{dotted_key: [values, ...]}``; validated on the first point before anything runs.
    seeds : sequence of int
    client : dask.distributed.Client or "dask", optional
        ``None`` runs in this process (the local default). ``"dask"`` starts a
        ``LocalCluster`` on this machine; a ``Client`` uses an existing cluster.
    progress : callable ``(k, n)``, optional
    out : path, optional
        A folder; each point is written to :func:`point_path` (JSON: scenario, index,
        overrides, seed, metrics, error, fixed) as soon as it finishes, atomically.
    fixed : dict, optional
        Overrides every point shares (a grid key wins over a fixed one).
    stability : "warn", "strict" or False
        The pre-run stability check of every point (:func:`forcelab.simulate`);
        ``"strict"``: a point it refuses is not run, its error ``"refused: ..."``.

    Returns
    -------
    list of SweepPoint
        Metrics: :func:`sweep_metrics`. Diverged points carry ``metrics=None`` and the
        divergence message.
    """
    fixed = dict(fixed or {})
    points = [(p, int(s)) for p in grid_points(grid) for s in seeds]
    for p, _ in points[:1]:
        config(name, {**fixed, **p})  # unknown keys and bad values fail here, before any work
    if out is not None:
        Path(out).mkdir(parents=True, exist_ok=True)
    finished = 0

    def done(k, point):
        nonlocal finished
        finished += 1
        if out is not None:
            _write_point(out, name, k, point)
        if progress is not None:
            progress(finished, len(points))

    args = [(name, p, s, fixed, stability) for p, s in points]
    if client == "dask":
        with open_client() as own:
            return run_points(_run_point, args, own, done)
    return run_points(_run_point, args, client, done)


def plot_grid(points: list[SweepPoint], spec: dict, path, title: str | None = None,
              units: dict | None = None):
    """One panel per metric: its value at each point against the first grid key (its
    values where they are numbers, else the point's index; ``units`` maps a key to its unit
    for the axis label), one marker per point; a diverged point is left out. Returns the
    path written."""
    from forcelab.sim.plot import new_figure, save_figure

    keys = sorted({k for p in points if p.metrics for k in p.metrics})
    first = next(iter(spec), None)
    xs = [p.overrides.get(first) if first else None for p in points]
    numeric = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in xs)
    if not numeric:
        xs = list(range(len(points)))
    ncols = min(3, max(1, len(keys)))
    nrows = max(1, -(-len(keys) // ncols))
    fig, axs = new_figure(nrows, ncols, figsize=(4.2 * ncols, 3.0 * nrows), squeeze=False)
    for a, key in zip(axs.flat, keys):
        pts = [(x, p.metrics[key]) for x, p in zip(xs, points) if p.metrics and key in p.metrics]
        a.plot([x for x, _ in pts], [v for _, v in pts], "o")
        a.set_ylabel(with_unit(key, METRIC_UNITS.get(key, "")), fontsize=8)
        a.set_xlabel(with_unit(first, (units or {}).get(first, "")) if numeric and first
                     else "point", fontsize=8)
        pos = [x for x, _ in pts]
        if numeric and pos and min(pos) > 0 and max(pos) > 10 * min(pos):
            a.set_xscale("log")
    for a in list(axs.flat)[len(keys):]:
        a.set_visible(False)
    return save_figure(fig, path, title)
