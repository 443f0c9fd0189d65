"""Scenario registry. Each module of this package registers its scenarios on import."""

from forcelab.scenarios.registry import (Group, Scenario, Setup, build, config, describe, get,
                                         groups, names, register, register_group, reproduce, run)

__all__ = ["Scenario", "Setup", "Group", "names", "get", "describe", "config", "build", "run",
           "reproduce", "groups", "register", "register_group"]
