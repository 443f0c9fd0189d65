"""Simulation: the sample-and-hold loop and its result."""

from forcelab.sim.result import SimResult
from forcelab.sim.simulate import SimulationDiverged, simulate

__all__ = ["simulate", "SimResult", "SimulationDiverged"]
