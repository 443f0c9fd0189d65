"""The controller interface every method implements."""

from __future__ import annotations

import numpy as np

from forcelab.signals import Measurement, Reference


class Controller:
    """A discrete-time controller run at the control rate.

    Subclasses implement :meth:`reset` and :meth:`step`. State lives on the instance and is
    re-initialised by :meth:`reset`; gains are frozen at construction (validated there).

    Attributes
    ----------
    diag_names : tuple of str
        Names of the diagnostic signals, logged as ``diag/<name>``.
    diag : ndarray
        Their values after the latest :meth:`step`, shape ``(len(diag_names),)``.
    f_est : ndarray or None
        The controller's latest contact-force estimate, same frame as ``f_contact``.
    """

    diag_names: tuple = ()

    def __init__(self):
        self.diag = np.zeros(len(self.diag_names))
        self.f_est = None

    def reset(self) -> None:
        """Re-initialise the internal state for a new run."""
        self.diag = np.zeros(len(self.diag_names))

    def step(self, t: float, meas: Measurement, ref: Reference) -> np.ndarray:
        """The joint command ``τ`` [N m] to hold until the next tick."""
        raise NotImplementedError
