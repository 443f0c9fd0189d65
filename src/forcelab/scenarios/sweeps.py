"""Parameter sweeps over a scenario: in-process by default, on a dask cluster when it grows.

Each point runs :func:`forcelab.run` with one combination of overrides and one seed, and
returns the :func:`forcelab.metrics.summary` of its true signals (a small dict), so a sweep
ships numbers, not whole logs, between workers. Given a folder, each finished point is also
written there at once, atomically, so an interrupted sweep keeps whole files of what it finished.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import asdict, dataclass
from pathlib import Path

from forcelab.faults import SafeStop
from forcelab.files import atomic_write_text, jsonable
from forcelab.metrics import summary
from forcelab.scenarios.catalog import config, run
from forcelab.sim.simulate import SimulationDiverged


@dataclass(frozen=True)
class SweepPoint:
    overrides: dict
    seed: int
    metrics: dict | None
    error: str | None = None


def grid_points(grid: dict) -> list[dict]:
    """The Cartesian product of ``{key: [values...]}`` as a list of override dicts."""
    if not grid:
        return [{}]
    keys = list(grid)
    for k in keys:
        if not isinstance(grid[k], (list, tuple)) or not grid[k]:
            raise ValueError(f"sweep values for {k!r} must be a non-empty list")
    return [dict(zip(keys, combo)) for combo in itertools.product(*(grid[k] for k in keys))]


def _run_point(name: str, overrides: dict, seed: int) -> SweepPoint:
    try:
        return SweepPoint(overrides, seed, summary(run(name, overrides, seed=seed)))
    except (SimulationDiverged, SafeStop) as exc:      # a point's outcome, not an error
        return SweepPoint(overrides, seed, None, str(exc))


def point_path(out, k: int) -> Path:
    """The file of the ``k``-th point (0-based, in the order :func:`sweep` returns them)."""
    return Path(out) / f"point-{k:05d}.json"


def _write_point(out, name: str, k: int, point: SweepPoint) -> None:
    text = json.dumps({"scenario": name, "index": k, **asdict(point)}, indent=2,
                      default=jsonable)
    atomic_write_text(point_path(out, k), text)


def sweep(name: str, grid: dict, seeds=(0,), client=None, progress=None,
          out=None) -> list[SweepPoint]:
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
        overrides, seed, metrics, error) as soon as it finishes, atomically.

    Returns
    -------
    list of SweepPoint
        Diverged points carry ``metrics=None`` and the divergence message.
    """
    points = [(p, int(s)) for p in grid_points(grid) for s in seeds]
    for p, _ in points[:1]:
        config(name, p)  # unknown keys and bad values fail here, before any work
    if out is not None:
        Path(out).mkdir(parents=True, exist_ok=True)
    if client is None:
        done = []
        for k, (p, s) in enumerate(points):
            done.append(_run_point(name, p, s))
            if out is not None:
                _write_point(out, name, k, done[-1])
            if progress is not None:
                progress(k + 1, len(points))
        return done
    own = client == "dask"
    if own:
        from dask.distributed import Client, LocalCluster

        client = Client(LocalCluster(processes=True, threads_per_worker=1))
    try:
        futures = client.map(_run_point, [name] * len(points), [p for p, _ in points],
                             [s for _, s in points], pure=False)
        if out is None:
            return client.gather(futures)
        from dask.distributed import as_completed

        index = {f.key: k for k, f in enumerate(futures)}
        done = [None] * len(points)
        for fut, point in as_completed(futures, with_results=True):
            done[index[fut.key]] = point
            _write_point(out, name, index[fut.key], point)
        return done
    finally:
        if own:
            client.close()
