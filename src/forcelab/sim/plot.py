"""The standard figure of one run, and the figure helpers every report shares.

Figures are :class:`~matplotlib.figure.Figure` objects on their own Agg canvas: no pyplot, so
the user's backend and pyplot's figure list are left alone and nothing needs closing.
matplotlib is imported inside the functions, so ``import forcelab`` (and running a scenario)
never loads it. A reusable part: :meth:`forcelab.SimResult.plot` draws with it, and
:mod:`forcelab.report.figures` re-exports it.
"""

from __future__ import annotations

import zlib
from pathlib import Path

import numpy as np

from forcelab.metrics import axes, task_errors


def new_figure(nrows: int = 1, ncols: int = 1, figsize=(7, 5), **subplots):
    """``(fig, axes)``: a :class:`~matplotlib.figure.Figure` on its own Agg canvas.

    ``subplots`` go to :meth:`Figure.subplots` (``sharex=True``, ...).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, **subplots)


#: One colour per method in every figure, keyed by the comparison registry's controller
#: names (:data:`forcelab.comparison.registry.CONTROLLERS`); :data:`_ALIASES` maps the
#: names the papers' figures use onto them.
METHOD_COLOURS = {
    "impedance": "#1f77b4", "parallel-force": "#ff7f0e", "osc": "#2ca02c",
    "joint-pd": "#7f7f7f", "hybrid-rbf": "#d62728", "hybrid-rbf-improved": "#ff9896",
    "hybrid-observer": "#9467bd", "impedance-fuzzy": "#8c564b",
    "impedance-fuzzy-improved": "#c49c94", "robust-hybrid": "#17becf", "sign": "#1a237e",
    "sign-1khz": "#6b6ecf", "hinf": "#e377c2", "hinf-improved": "#f7b6d2",
    "hinf-force-improved": "#ad494a", "hinf-hybrid": "#bcbd22",
    "adaptive-admittance": "#393b79", "adaptive-admittance-improved": "#637939",
}
_ALIASES = {
    "parallel": "parallel-force", "method 1": "hybrid-rbf", "method1": "hybrid-rbf",
    "method 1 improved": "hybrid-rbf-improved", "method1-improved": "hybrid-rbf-improved",
    "method 2": "impedance-fuzzy", "method2": "impedance-fuzzy",
    "method 2 improved": "impedance-fuzzy-improved",
    "method2-improved": "impedance-fuzzy-improved", "reference [15]": "hybrid-observer",
    "ref. [15]": "hybrid-observer", "observer": "hybrid-observer", "sat": "robust-hybrid",
    "sign @ 1 khz": "sign-1khz", "config-a": "hinf", "config-b": "hinf",
    "config-a-improved": "hinf-improved", "config-b-improved": "hinf-improved",
    "config-a-force-improved": "hinf-force-improved",
    "config-b-force-improved": "hinf-force-improved", "config-a-hybrid": "hinf-hybrid",
    "config-b-hybrid": "hinf-hybrid", "published": "adaptive-admittance",
    "improved": "adaptive-admittance-improved",
}
#: Colours for names outside the table (estimators, user controllers): picked by a stable
#: hash of the name, so a name keeps its colour from figure to figure and run to run.
_SPARE = ("#aec7e8", "#ffbb78", "#98df8a", "#c5b0d5", "#dbdb8d", "#9edae5", "#843c39",
          "#e7ba52", "#5254a3", "#8ca252", "#bd9e39", "#a55194")


def method_colour(name: str) -> str:
    """The colour of a method (a controller, variant or estimator) in every figure."""
    key = name.strip().lower()
    key = _ALIASES.get(key, key)
    if key in METHOD_COLOURS:
        return METHOD_COLOURS[key]
    return _SPARE[zlib.crc32(key.encode("utf-8")) % len(_SPARE)]


def draw_bound(ax, value: float, label: str | None, axis: str = "y", symmetric: bool = False):
    """A paper's bound on a panel: a dashed black line at ``value`` (and at ``-value`` when
    ``symmetric``), labelled once for the legend."""
    line = ax.axhline if axis == "y" else ax.axvline
    line(value, ls="--", c="k", lw=0.9, label=label)
    if symmetric:
        line(-value, ls="--", c="k", lw=0.9)


def style_figure(fig, title: str | None = None):
    """Grid every panel, add a legend to each panel with labelled lines that has none, title
    (if given) and lay out: one style for every figure. Returns ``fig``."""
    for a in fig.axes:
        a.grid(alpha=0.3)
        if a.get_legend() is None and a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7, loc="upper right")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def save_figure(fig, path, title: str | None = None, dpi: int = 110) -> Path:
    """:func:`style_figure`, then write ``path``."""
    style_figure(fig, title)
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    return path


#: The y labels of :func:`run_figure`'s panels, top to bottom (the drift panel only with a
#: ``quat`` signal), so that tests and callers can find a panel by name.
PANELS = ("position [m]", "position error [m]", "force [N]", "force error [N]",
          "joint torque [N m]", "orientation drift [deg]")


def run_figure(result, title: str | None = None):
    """The standard figure of a run: position and desired position on the motion axes and
    their error; true, desired and (where the controller has one) estimated force on the
    force axes and their error; the joint torques; and, when the run logs an end-effector
    orientation ``quat`` (T, 4) (w, x, y, z), its drift from the first sample [deg].

    True signals are solid, references dashed, estimates dotted. The axes come from
    :func:`forcelab.metrics.axes` (the scenario's, or inferred from the reference), so a
    hand-built run draws its force panels too. Returns the styled, unsaved figure.
    """
    t = result.t
    ma, fa = axes(result)
    e_x, e_f = task_errors(result)
    quat = result.signals.get("quat")
    drift = quat is not None and quat.ndim == 2 and quat.shape[1] == 4 and len(quat) > 0
    n = 6 if drift else 5
    fig, ax = new_figure(n, 1, figsize=(8, 2.4 * n), sharex=True)
    q_des = result.signals.get("q_des")
    joint = not ma and q_des is not None and np.isfinite(q_des).all() and q_des.size > 0
    labels = list(PANELS)
    if joint:         # a joint-space reference: the motion panels show the joints instead
        labels[:2] = ["joint angle [rad]", "joint error [rad]"]
        for j in range(q_des.shape[1]):
            ax[0].plot(t, result.q[:, j], label=f"q[{j}] true")
            ax[0].plot(t, q_des[:, j], "--", label=f"q[{j}] desired")
        ax[1].plot(t, result.q - q_des, label=[f"e_q[{j}]" for j in range(q_des.shape[1])])
    for j in ma:
        ax[0].plot(t, result.x[:, j], label=f"x[{j}] true")
        ax[0].plot(t, result.x_des[:, j], "--", label=f"x[{j}] desired")
    if e_x.shape[1]:
        ax[1].plot(t, e_x, label=[f"e_x[{j}]" for j in ma])
    for j in fa:
        ax[2].plot(t, result.f_contact[:, j], label=f"f[{j}] true")
        ax[2].plot(t, result.f_des[:, j], "--", label=f"f[{j}] desired")
        if np.isfinite(result.f_est[:, j]).any():
            ax[2].plot(t, result.f_est[:, j], ":", label=f"f[{j}] estimated")
    if e_f.shape[1]:
        ax[3].plot(t, e_f, label=[f"e_f[{j}]" for j in fa])
    for a, what, given in ((ax[0], "motion", ma or joint), (ax[2], "force", fa)):
        if not given:
            a.text(0.5, 0.5, f"no {what} axis", transform=a.transAxes, ha="center",
                   va="center", color="0.5")
    ax[4].plot(t, result.tau, label=[f"tau[{j}]" for j in range(result.tau.shape[1])])
    if drift:
        from forcelab.rotations import quaternion_angles

        ax[5].plot(t, np.degrees(quaternion_angles(quat)), label="angle from start")
    for a, label in zip(ax, labels):
        a.set_ylabel(label)
    ax[-1].set_xlabel("time [s]")
    return style_figure(fig, result.meta.get("scenario", "") if title is None else title)


def plot_run(result, path, title: str | None = None) -> Path:
    """Write :func:`run_figure` of ``result`` to ``path``."""
    fig = run_figure(result, title)
    path = Path(path)
    fig.savefig(path, dpi=110)
    return path
