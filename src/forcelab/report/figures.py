"""Standard figures of one run: position tracking and error, force tracking and error, torques."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from forcelab.metrics import task_errors


def new_figure(nrows: int = 1, ncols: int = 1, figsize=(7, 5), **subplots):
    """``(fig, axes)``: a :class:`~matplotlib.figure.Figure` on its own Agg canvas.

    No pyplot: the user's backend and pyplot's figure list are left alone, and nothing needs
    closing. ``subplots`` go to :meth:`Figure.subplots` (``sharex=True``, ...).
    """
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, **subplots)


def save_figure(fig, path, title: str | None = None, dpi: int = 110) -> Path:
    """Grid every panel, add a legend to each panel with labelled lines that has none, title
    (if given), lay out and write ``path``: one style for every figure."""
    for a in fig.axes:
        a.grid(alpha=0.3)
        if a.get_legend() is None and a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7, loc="upper right")
    if title is not None:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    return path


def plot_run(result, path, title: str | None = None) -> Path:
    """A 5-panel figure of a run (true signals solid, references dashed, estimates dotted)."""
    t = result.t
    ma = result.meta.get("motion_axes") or list(range(result.x.shape[1]))
    fa = result.meta.get("force_axes") or []
    e_x, e_f = task_errors(result)
    fig, ax = new_figure(5, 1, figsize=(8, 12), sharex=True)
    for j in ma:
        ax[0].plot(t, result.x[:, j], label=f"x[{j}] true")
        ax[0].plot(t, result.x_des[:, j], "--", label=f"x[{j}] desired")
    ax[0].set_ylabel("position [m]")
    ax[1].plot(t, e_x)
    ax[1].set_ylabel("position error [m]")
    for j in fa:
        ax[2].plot(t, result.f_contact[:, j], label=f"f[{j}] true")
        ax[2].plot(t, result.f_des[:, j], "--", label=f"f[{j}] desired")
        if np.isfinite(result.f_est[:, j]).any():
            ax[2].plot(t, result.f_est[:, j], ":", label=f"f[{j}] estimated")
    ax[2].set_ylabel("force [N]")
    if e_f.shape[1]:
        ax[3].plot(t, e_f)
    ax[3].set_ylabel("force error [N]")
    ax[4].plot(t, result.tau)
    ax[4].set_ylabel("joint torque [N m]")
    ax[4].set_xlabel("time [s]")
    return save_figure(fig, path, title or result.meta.get("scenario", ""))
