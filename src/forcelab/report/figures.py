"""Standard figures of one run: position tracking and error, force tracking and error, torques.

The code lives in :mod:`forcelab.sim.plot`, a reusable part (so :meth:`SimResult.plot` needs
no report); the report's names are kept here for the studies.
"""

from __future__ import annotations

from forcelab.sim.plot import (
                               PANELS,
                               draw_bound,
                               method_colour,
                               new_figure,
                               plot_run,
                               run_figure,
                               save_figure,
                               style_figure,
)

__all__ = ["PANELS", "draw_bound", "method_colour", "new_figure", "plot_run", "run_figure",
           "save_figure", "style_figure"]
