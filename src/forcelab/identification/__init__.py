"""Identification of what a controller's model needs from measurements (issue 26): the arm's
inertial parameters and joint friction (:mod:`forcelab.identification.inertial`), fitted
physically consistent (:mod:`forcelab.identification.consistent`), from an exciting
trajectory (:mod:`forcelab.identification.excitation`); a wrist sensor's bias and tool from
static poses (:mod:`forcelab.identification.ft_sensor`); a load at the flange
(:mod:`forcelab.identification.payload`); the experiment that records them
(:mod:`forcelab.identification.experiment`)."""

from forcelab.identification.consistent import (ConsistentFit, consistent_fit, is_physical,
                                                pseudo_inertia)
from forcelab.identification.excitation import FourierExcitation, design_excitation
from forcelab.identification.ft_sensor import (ToolCompensation, ToolFit, choose_poses,
                                               compensate, fit_tool)
from forcelab.identification.inertial import (InertialFit, base_columns, fit, parameter_names,
                                              parameters, regressor, stacked, with_parameters)
from forcelab.identification.payload import LoadFit, fit_load

__all__ = ["ConsistentFit", "FourierExcitation", "InertialFit", "LoadFit", "ToolCompensation",
           "ToolFit",
           "base_columns", "choose_poses", "compensate", "consistent_fit", "design_excitation",
           "fit", "fit_load", "fit_tool", "is_physical", "parameter_names", "parameters",
           "pseudo_inertia", "regressor", "stacked", "with_parameters"]
