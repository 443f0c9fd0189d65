"""What the Paper B claim tests share: two scenarios' own setups, run for the same time."""

import numpy as np

from forcelab.scenarios import build

DUR = 6.0        # run length [s]
LATE = 2.0       # final window [s]


def late_max(res, x):
    """``max |x|`` over the final window, per column."""
    return np.abs(x[res.t >= res.t[-1] - LATE]).max(0)


def run_both(name_a, name_b, duration=DUR):
    """``{"a": (result, setup), "b": (result, setup)}`` of two scenarios (configurations a
    and b), each with the controller its own scenario builds."""
    out = {}
    for label, name in (("a", name_a), ("b", name_b)):
        setup = build(name, {"sim.duration": duration})
        out[label] = (setup.simulate(), setup)
    return out


def assert_same_controller_for_both(out, cls):
    """The same gains dataclass and the same synthesis build both controllers; each has its
    own nominal robot, drive and constraint, not the plant's."""
    ca, cb = out["a"][1].controller, out["b"][1].controller
    assert type(ca) is type(cb) is cls
    assert ca is not cb and ca.gains == cb.gains and ca.design is cb.design
    for _, setup in out.values():
        c, plant = setup.controller, setup.plant
        assert c.robot is not plant.robot and c.drive is not plant.transmission
        assert c.constraint is not plant.environment
