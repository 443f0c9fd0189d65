"""Stability before the run (issue 28): a task-space law linearised at a configuration
(:mod:`~forcelab.stability.core`), its sampled closed loop against a told contact
(:mod:`~forcelab.stability.linearise`), the poles, spectral radius and force-loop margins
(:mod:`~forcelab.stability.margins`) and the pre-run check ``simulate`` makes
(:mod:`~forcelab.stability.check`). ``docs/stability.md``."""

from forcelab.stability.core import Contact, LinearCore
from forcelab.stability.margins import Margins, analyse, stable_limit

__all__ = ["Contact", "LinearCore", "Margins", "analyse", "stable_limit"]
