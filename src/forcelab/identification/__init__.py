"""Identification of what a controller's model needs from measurements (issue 26): the arm's
inertial parameters and joint friction (:mod:`forcelab.identification.inertial`)."""

from forcelab.identification.inertial import (InertialFit, base_columns, fit, parameter_names,
                                              parameters, regressor, stacked, with_parameters)

__all__ = ["InertialFit", "base_columns", "fit", "parameter_names", "parameters", "regressor",
           "stacked", "with_parameters"]
