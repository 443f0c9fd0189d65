"""The controller interface every method implements, and its contract."""

from __future__ import annotations

import numpy as np

from forcelab.signals import Measurement, Reference
from forcelab.validation import positive


class Controller:
    """A discrete-time controller run at the control rate. Every method keeps this contract.

    **Construction** ``Method(model, gains, *, keyword...)`` takes, in this order,

    - ``robot`` (or ``regressor``): the *nominal* model, built from the controller's own
      parameters, never the plant's objects;
    - ``gains``: one frozen gains dataclass, which doubles as the scenario's ``controller``
      config section (its fields are the dotted keys ``controller.<field>``);
    - keyword-only (after ``*``), what else the method needs: the structure of the task that
      is not a gain (force axes, selection matrix, compliance frame, constraint, posture)
      and further nominal parts (a drive). A call in another order fails with ``TypeError``.

    ``docs/architecture.md`` ("Controller constructors") tables every signature;
    ``tests/test_controllers_api.py`` checks the convention on every subclass.

    Everything is validated there (``ValueError`` naming what was expected); there is no
    second set-up step.

    **reset(dt)** is called by :func:`forcelab.simulate` before every run with the control
    period ``dt`` [s]. It re-initialises all state. A method designed for one period (a
    zero-order-hold discretisation, a sampled-loop bound) computes or checks it here.

    **step(t, meas, ref) -> τ** is one tick at time ``t`` [s]: it sees the sensors'
    :class:`~forcelab.signals.Measurement` (never the plant's truth) and takes every desired
    signal from ``ref`` (:class:`~forcelab.signals.Reference`); it returns the joint command
    [N m] held until the next tick. It builds no dicts, strings or config objects.

    Attributes
    ----------
    diag_names : tuple of str
        Names of the diagnostic signals, logged as ``diag/<name>``. Declared once per class:
        a class attribute, or a property of the class where the names depend on sizes given
        at construction (one per joint or per task axis).
    diag : ndarray
        Their values after the latest :meth:`step`, shape ``(len(diag_names),)``.
    f_est : ndarray or None
        The controller's latest contact-force estimate, same frame as ``f_contact``.
    dt : float or None
        The control period of the current run (``None`` before :meth:`reset`).
    channels : tuple of str
        The sensor channels the method reads (``forcelab.sensors.CHANNELS`` names),
        declared once per class. Under injected faults the sensor driver holds a missing or
        non-finite sample (flagged in ``Measurement.stale``); the controller runs on held
        samples of these channels for at most ``max_stale`` [s], then the loop stops it
        with :class:`~forcelab.SafeStop`. A channel not listed may stay silent.
    max_stale : float
        [s] How long the method may run open-loop on held samples: 50 ms, a few periods of
        the fastest loop, well below the time a wall contact or a human's motion changes.

    **Stopping.** ``step`` may itself raise :class:`~forcelab.SafeStop` with a clear reason;
    the loop attaches the partial result. It never returns a non-finite command (the loop
    would stop with :class:`~forcelab.SimulationDiverged`).
    """

    diag_names: tuple = ()
    channels: tuple = ("encoder", "velocity")
    max_stale: float = 0.05

    def __init__(self):
        self.dt = None
        self.diag = np.zeros(len(self.diag_names))
        self.f_est = None
        self._ticked = False

    def reset(self, dt: float) -> None:
        """Re-initialise the internal state for a new run at control period ``dt`` [s]."""
        self.dt = positive(dt, "control period dt [s]")
        self.diag = np.zeros(len(self.diag_names))
        self._ticked = False

    def _elapsed(self) -> float:
        """Time since the previous tick [s]: 0 at the first tick after :meth:`reset`, then
        ``dt`` (the period, exactly: not a difference of sample times)."""
        if self._ticked:
            return self.dt
        self._ticked = True
        return 0.0

    def step(self, t: float, meas: Measurement, ref: Reference) -> np.ndarray:
        """The joint command ``τ`` [N m] to hold until the next tick."""
        raise NotImplementedError

    def bound_force_integrals(self, bound: float | None) -> None:
        """Anti-windup: clamp every integral of a force error this law keeps so that its
        term in the command stays within ``±bound`` [N] per axis (``None``: unbounded).
        The safety layer calls it before each run (``safety.force_integral``, see
        :mod:`forcelab.safety`); the clamp is :class:`~forcelab.filters.Integrator`'s. A
        law without a force integral ignores it (this default)."""

    def linear_core(self, q):
        """The law linearised at the configuration ``q`` from its *nominal* model, a
        :class:`~forcelab.stability.core.LinearCore` (task-space inertia, position-loop
        gains, force loop), which the pre-run stability check
        (:mod:`forcelab.stability`) analyses; ``None`` (this default) for a law without one
        (the check then skips it and says so). It reads, never changes, the controller's
        state."""
        return None
