"""Standard figures of one run: position tracking and error, force tracking and error, torques."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from forcelab.metrics import task_errors  # noqa: E402


def save_figure(fig, path, title: str | None = None, dpi: int = 110) -> Path:
    """Title (if given), lay out, write ``path`` and release the figure."""
    if title is not None:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def plot_run(result, path, title: str | None = None) -> Path:
    """A 5-panel figure of a run (true signals solid, references dashed, estimates dotted)."""
    t = result.t
    ma = result.meta.get("motion_axes") or list(range(result.x.shape[1]))
    fa = result.meta.get("force_axes") or []
    e_x, e_f = task_errors(result)
    fig, ax = plt.subplots(5, 1, figsize=(8, 12), sharex=True)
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
    for a in ax:
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7, loc="upper right")
    return save_figure(fig, path, title or result.meta.get("scenario", ""))
