"""Environments the end effector interacts with: compliant walls, rigid constraints, humans."""

from forcelab.environments.base import CompliantEnvironment, Environment, FreeSpace
from forcelab.environments.constraint import HolonomicConstraint
from forcelab.environments.wall import SpringWall

__all__ = ["Environment", "CompliantEnvironment", "FreeSpace", "SpringWall",
           "HolonomicConstraint"]
from forcelab.environments.human import (HumanArm, JointSpaceIntention, SmoothStep,  # noqa: E402
                                         Subject, subjects)

__all__ += ["HumanArm", "JointSpaceIntention", "SmoothStep", "Subject", "subjects"]
