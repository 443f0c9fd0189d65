"""What the limit tests share: an arm that declares other limits."""

import copy

import numpy as np

from forcelab.robots.model import RobotModel


def with_limits(robot, **arrays):
    """A copy of ``robot`` whose Pinocchio model declares other limits."""
    model = copy.deepcopy(robot.model)
    for name, attr in (("lower", "lowerPositionLimit"), ("upper", "upperPositionLimit"),
                       ("velocity", "velocityLimit"), ("effort", "effortLimit")):
        if name in arrays:
            setattr(model, attr, np.asarray(arrays[name], float))
    return RobotModel(model, robot.ee_frame, robot.R_TW, robot.p_WT, robot.name)
