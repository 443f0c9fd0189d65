"""Parameter sweeps over a scenario: in-process by default, on a dask cluster when it grows.

Each point runs :func:`forcelab.run` with one combination of overrides and one seed, and
returns the :func:`forcelab.metrics.summary` of its true signals (a small dict), so a sweep
ships numbers, not whole logs, between workers.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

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
    except SimulationDiverged as exc:
        return SweepPoint(overrides, seed, None, str(exc))


def sweep(name: str, grid: dict, seeds=(0,), client=None, progress=None) -> list[SweepPoint]:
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

    Returns
    -------
    list of SweepPoint
        Diverged points carry ``metrics=None`` and the divergence message.
    """
    points = [(p, int(s)) for p in grid_points(grid) for s in seeds]
    for p, _ in points[:1]:
        config(name, p)  # unknown keys and bad values fail here, before any work
    if client is None:
        out = []
        for k, (p, s) in enumerate(points):
            out.append(_run_point(name, p, s))
            if progress is not None:
                progress(k + 1, len(points))
        return out
    own = client == "dask"
    if own:
        from dask.distributed import Client, LocalCluster

        client = Client(LocalCluster(processes=True, threads_per_worker=1))
    try:
        futures = client.map(_run_point, [name] * len(points), [p for p, _ in points],
                             [s for _, s in points], pure=False)
        return client.gather(futures)
    finally:
        if own:
            client.close()
