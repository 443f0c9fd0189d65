"""Simulation: the sample-and-hold loop and its result."""

from forcelab.sim.checks import ContactWarning
from forcelab.sim.result import SimResult
from forcelab.sim.simulate import LimitWarning, SimulationDiverged, simulate

__all__ = ["ContactWarning", "LimitWarning", "SimResult", "SimulationDiverged", "simulate"]
