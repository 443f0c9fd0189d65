"""Simulation: the sample-and-hold loop and its result."""

from forcelab.sim.result import SimResult
from forcelab.sim.checks import ContactWarning
from forcelab.sim.simulate import LimitWarning, SimulationDiverged, simulate

__all__ = ["simulate", "SimResult", "SimulationDiverged", "LimitWarning", "ContactWarning"]
