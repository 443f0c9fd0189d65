"""What the Paper B claim tests share: one controller object run on both configurations."""

import numpy as np

from forcelab.studies.zhou.scenarios import _setup, task_a, task_b
from forcelab.sim.simulate import simulate

DUR = 6.0        # run length [s]
LATE = 2.0       # final window [s]


def late_max(res, x):
    """``max |x|`` over the final window, per column."""
    return np.abs(x[res.t >= res.t[-1] - LATE]).max(0)


def run_both(ctrl, cfg_a, cfg_b, duration=DUR):
    """``{"a": (result, setup), "b": (result, setup)}``, the same ``ctrl`` in both."""
    out = {}
    for label, cfg, task in (("a", cfg_a, task_a), ("b", cfg_b, task_b)):
        setup = _setup(cfg, "model", task, controller=ctrl)
        res = simulate(setup.plant, setup.controller, setup.reference, duration,
                       setup.dt_control, setup.substeps, sensors=setup.sensors, q0=setup.q0)
        out[label] = (res, setup)
    return out
