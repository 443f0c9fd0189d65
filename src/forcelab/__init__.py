"""forcelab: force/position (interaction) control of robot manipulators.

Four papers' robots, environments, estimators and controllers behind one API; see
``docs/architecture.md``. The top level re-exports only the entry points.
"""

from forcelab.scenarios.registry import run
from forcelab.sim import SimResult, SimulationDiverged, simulate, sweep
from forcelab import scenarios

__all__ = ["run", "simulate", "sweep", "SimResult", "SimulationDiverged", "scenarios"]
__version__ = "0.1.0"
