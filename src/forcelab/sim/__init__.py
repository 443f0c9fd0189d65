"""Simulation: the sample-and-hold loop, its stages and its result."""

from forcelab.sim.checks import ContactWarning
from forcelab.sim.result import SimResult
from forcelab.sim.simulate import LimitWarning, SimulationDiverged, simulate
from forcelab.sim.stages import Stage, default_stages

__all__ = ["ContactWarning", "LimitWarning", "SimResult", "SimulationDiverged", "Stage",
           "default_stages", "simulate"]
