"""``forcelab stability NAME --grid KEY=v1,... --grid KEY2=...``: the predicted stability of
a scenario over one or two of its parameters, with the simulated outcome of each cell.

Each cell (one combination of the grid's values, with the fixed ``--set`` overrides) is
built once: its pre-run check (:meth:`forcelab.scenario.Setup.check_stability`, the
controller's linearised loop at the start configuration against the told contact,
``docs/stability.md``) gives the prediction; then the same closed loop is simulated, the
check off (the outcome is what is asked), and the run's true signals say what happened
(:func:`outcome`). Cells run as the sweeps' points do (:func:`forcelab.scenarios.sweeps.
run_points`: serially, or on a dask cluster), and each returns a small dict.

Written: ``<stem>.csv`` and ``.md`` (one row a cell: the grid's values, the spectral radius,
the force loop's gain, integral and phase margins, the plotted margin, the predicted
verdict, the simulated outcome, the warning) and ``<stem>.png``, the heat map of the
predicted margin (``Finding.margin_db``: the smallest of the position, gain and integral
margins, in dB) with each cell's outcome drawn on it.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from forcelab.faults import SafeStop
from forcelab.scenarios.catalog import config, get
from forcelab.scenarios.sweeps import grid_points, run_points
from forcelab.sim.simulate import SimulationDiverged
from forcelab.stability.margins import MIN_GAIN_MARGIN

#: The simulated outcomes, in the order of their markers' legend.
OUTCOMES = ("settled", "oscillating", "lost contact", "diverged")
#: "oscillating": the force error over the last quarter of the run still reaches this
#: fraction of the largest desired force (a settled loop's is a few per cent, measured on
#: the shipped press and wall tasks: 0.3–4 %).
OSCILLATING = 0.2
#: "lost contact" is looked for after this fraction of the run (a task that starts a few mm
#: from its surface reaches it in its first tenth).
SETTLE = 0.1


def outcome(result) -> str:
    """What a finished run did, from its true signals: ``"lost contact"`` where the contact
    force along a desired force's axis is zero at a tick past :data:`SETTLE` of the run
    while a force is asked there; ``"oscillating"`` where the force error over the last
    quarter still reaches :data:`OSCILLATING` × the largest desired force (or, with no
    force asked, the position error's last-quarter peak exceeds its first-quarter one);
    else ``"settled"``."""
    t = result.t
    f, fd = result.f_contact, result.f_des
    asked = np.isfinite(fd) & (fd != 0.0)
    later = t >= t[0] + SETTLE * (t[-1] - t[0])
    if asked.any():
        axes = np.nonzero(asked.any(axis=0))[0]
        for a in axes:
            on = asked[:, a] & later
            if np.any(f[on, a] * np.sign(fd[on, a]) <= 0.0):
                return "lost contact"
        last = t >= t[-1] - 0.25 * (t[-1] - t[0])
        e = np.abs(np.where(asked, f - fd, 0.0))[last].max()
        return "oscillating" if e >= OSCILLATING * np.abs(fd[asked]).max() else "settled"
    e = np.linalg.norm(np.nan_to_num(result.x - result.x_des), axis=1)
    quarter = max(1, len(t) // 4)
    return "oscillating" if e[-quarter:].max() > e[:quarter].max() else "settled"


@dataclass(frozen=True)
class Cell:
    """One cell: its overrides, the check's summary (``Finding.summary``), the plotted
    margin [dB], and the simulated outcome (with the stop's message where it stopped)."""

    overrides: dict
    prediction: dict
    margin_db: float
    outcome: str
    note: str = ""

    @property
    def predicted(self) -> str:
        """The check's verdict (``Finding.verdict``)."""
        return self.prediction["verdict"]


def run_cell(name: str, overrides: dict, plant: str = "model") -> Cell:
    """Build ``name`` with ``overrides``, check it, simulate it (check off) and judge it."""
    sc = get(name)
    cfg = sc.configure(overrides)
    setup = sc.setup(cfg, plant)
    finding = setup.check_stability()
    summary = finding.summary()
    setup.stability = False
    note = ""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = setup.simulate(0, None, {"scenario": name, "plant": plant})
        what = outcome(result)
    except (SimulationDiverged, SafeStop) as exc:
        what, note = "diverged", " ".join(str(exc).split())
    return Cell(dict(overrides), summary, finding.margin_db, what, note)


def stability_map(name: str, grid: dict, fixed: dict | None = None, client=None,
                  progress=None, plant: str = "model") -> list[Cell]:
    """Every cell of ``grid`` (``{key: [values]}``, one or two keys) for ``name`` with the
    ``fixed`` overrides, in the grid's order (the first key slowest); ``client``: ``None``
    (serial) or a dask ``Client`` (:func:`~forcelab.scenarios.sweeps.open_client`). Every
    cell's configuration is checked before any runs."""
    if not 1 <= len(grid) <= 2:
        raise ValueError(f"stability map: give one or two --grid keys, got {len(grid)}")
    fixed = dict(fixed or {})
    cells = [{**fixed, **p} for p in grid_points(grid)]
    for c in cells:
        config(name, c)
    finished = 0

    def done(k, cell):
        nonlocal finished
        finished += 1
        if progress is not None:
            progress(finished, len(cells))

    out = run_points(run_cell, [(name, c, plant) for c in cells], client, done)
    keys = list(grid)
    return [Cell({k: c.overrides[k] for k in keys}, c.prediction, c.margin_db, c.outcome,
                 c.note) for c in out]


HEADER = ("spectral_radius", "position_margin", "gain_margin", "integral_margin",
          "phase_margin [deg]", "margin [dB]", "predicted", "simulated", "warning")


def rows(cells: list[Cell], keys) -> list[list]:
    """The table's rows (the grid's values, then :data:`HEADER`)."""
    def num(v):
        return math.nan if v is None else v

    out = []
    for c in cells:
        p = c.prediction
        out.append([c.overrides[k] for k in keys] + [
            num(p.get("spectral_radius")), num(p.get("position_margin")),
            num(p.get("gain_margin")),
            num(p.get("integral_margin")), num(p.get("phase_margin")), c.margin_db,
            c.predicted, c.outcome + (f" ({c.note})" if c.note else ""),
            p.get("warning") or p.get("reason") or ""])
    return out


_MARKERS = {"settled": ("o", "white"), "oscillating": ("s", "gold"),
            "lost contact": ("v", "orange"), "diverged": ("X", "red")}


def plot_map(cells: list[Cell], grid: dict, path, title: str = "") -> None:
    """The heat map of the predicted margin [dB] over the grid (one key: a strip), the
    predicted boundary (0 dB) outlined, each cell's simulated outcome as a marker."""
    from forcelab.sim.plot import new_figure

    keys = list(grid)
    xs = list(grid[keys[0]])
    ys = list(grid[keys[1]]) if len(keys) > 1 else [None]
    Z = np.full((len(ys), len(xs)), np.nan)
    for k, c in enumerate(cells):
        i, j = (k % len(ys), k // len(ys))
        Z[i, j] = c.margin_db
    fig, ax = new_figure(figsize=(1.2 * len(xs) + 3.5, 0.9 * len(ys) + 2.5))
    finite = Z[np.isfinite(Z)]
    lim = max(6.0, float(np.max(np.abs(finite)))) if finite.size else 6.0
    im = ax.imshow(np.clip(Z, -lim, lim), origin="lower", cmap="RdYlGn", vmin=-lim, vmax=lim,
                   aspect="auto")
    fig.colorbar(im, ax=ax, label="predicted margin [dB] (< 0: unstable)")
    if finite.size and np.nanmin(Z) < 0 < np.nanmax(Z) and min(Z.shape) > 1:
        ax.contour(np.arange(len(xs)), np.arange(len(ys)), Z, levels=[0.0], colors="k",
                   linewidths=1.5)
    seen = set()
    for k, c in enumerate(cells):
        i, j = (k % len(ys), k // len(ys))
        m, col = _MARKERS[c.outcome]
        ax.scatter([j], [i], marker=m, s=120, c=col, edgecolors="k",
                   label=None if c.outcome in seen else c.outcome)
        seen.add(c.outcome)
        if np.isfinite(c.margin_db):
            ax.annotate(f"{c.margin_db:.1f}", (j, i), textcoords="offset points",
                        xytext=(0, -16), ha="center", fontsize=7)
    ax.set_xticks(range(len(xs)), [str(v) for v in xs])
    ax.set_xlabel(keys[0])
    if len(keys) > 1:
        ax.set_yticks(range(len(ys)), [str(v) for v in ys])
        ax.set_ylabel(keys[1])
    else:
        ax.set_yticks([])
    ax.legend(loc="upper left", bbox_to_anchor=(1.25, 1.0), fontsize=8, title="simulated")
    ax.set_title(title or "predicted margin and simulated outcome", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def write_map(stem, cells: list[Cell], grid: dict, fixed: dict | None = None,
              title: str = "", plot: bool = True):
    """``stem.csv``, ``stem.md`` and (``plot``) ``stem.png``; returns their paths."""
    from pathlib import Path

    from forcelab.report.tables import write_table

    keys = list(grid)
    pre = (f"Margins at the start configuration, simulated outcome from true signals; "
           f"warned below a gain or integral margin of {MIN_GAIN_MARGIN:g} "
           f"(docs/stability.md)." + (" Fixed: " + ", ".join(
               f"{k} = {v!r}" for k, v in fixed.items()) if fixed else "") + "\n\n")
    paths = list(write_table(stem, [*keys, *HEADER], rows(cells, keys), preamble=pre))
    if plot:
        png = Path(stem).with_suffix(".png")
        plot_map(cells, grid, png, title)
        paths.append(png)
    return paths
