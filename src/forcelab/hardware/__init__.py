"""Real hardware: forcelab's controllers on a torque-controlled arm (the Franka FR3 through
``pylibfranka``), with the same logs, metrics and report as in simulation
(``docs/hardware.md``).

- :func:`run` (``loop.py``): the 1 kHz loop, returning a :class:`~forcelab.sim.SimResult`;
- :func:`dry_run` (``dry_run.py``): every check, no motion;
- :class:`HardwareLimits` (``limits.py``): the safety stops and limits;
- ``agreement.py``: forcelab's model against the robot's; ``force.py``: the force sources;
- ``link.py``: the thin robot interface and its ``pylibfranka`` implementation;
  ``fake.py``: a forcelab plant behind it; ``simulator.py``: franky-sim in its own process.

``pylibfranka`` and ``franky-sim`` (the ``franka`` extra) are imported only where used.
"""

from forcelab.hardware.agreement import ModelMismatch, Tolerances
from forcelab.hardware.dry_run import DryRun, dry_run
from forcelab.hardware.limits import HardwareLimits
from forcelab.hardware.loop import StartPoseError, run

__all__ = ["run", "dry_run", "DryRun", "HardwareLimits", "ModelMismatch", "Tolerances",
           "StartPoseError"]
