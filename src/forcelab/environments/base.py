"""What the plant asks of an environment.

Two kinds exist, because they enter the dynamics differently:

- a *compliant* environment returns a contact force from the end-effector state; the plant
  adds ``−Jᵀ f`` to the joint torques (:class:`CompliantEnvironment`);
- a *constraint* is solved at the acceleration level with the arm's dynamics, as a Lagrange
  multiplier (:class:`forcelab.environments.HolonomicConstraint`).

Sign convention for every environment: ``f_contact`` is the force the robot exerts **on**
the environment. For a compliant environment it is a task-frame vector [N]; for a
constraint it is one multiplier per constraint row, positive along ``∇φ``.
"""

from __future__ import annotations

import numpy as np

from forcelab.validation import count


class Environment:
    """Base class. ``kind`` is ``"compliant"`` or ``"constraint"``."""

    kind = "compliant"
    #: Why the ``contact_loss`` fault cannot move this environment (:meth:`retract` says it).
    no_retraction = "it has no surface that can move away from the robot"

    def force_dim(self, robot) -> int:
        """Length of the ``f_contact`` vector this environment reports."""
        return robot.task_dim

    def check(self, robot) -> None:
        """Validate against a robot (dimensions); raise ``ValueError`` on mismatch."""

    def retract(self, distance: float) -> None:
        """Move the contact surface ``distance`` [m] away from the robot along its outward
        normal (0: back home), the ``contact_loss`` fault. Here: ``ValueError``, because
        this environment has no such surface (only a compliant wall retracts)."""
        name = getattr(self, "name", None)
        what = type(self).__name__ + (f" {name!r}" if isinstance(name, str) else "")
        raise ValueError(f"contact_loss does not apply to {what}: {self.no_retraction}")


class CompliantEnvironment(Environment):
    """An environment whose force depends on the end-effector state (and time)."""

    kind = "compliant"

    def force(self, t: float, x: np.ndarray, xd: np.ndarray) -> np.ndarray:
        """Force the robot exerts on the environment, task frame [N]."""
        raise NotImplementedError


class FreeSpace(CompliantEnvironment):
    """No contact: the force is always zero."""

    no_retraction = "free space has no surface"

    def __init__(self, dim: int | None = None):
        self._zero = None if dim is None else np.zeros(count(dim, "free-space force dim"))

    def force(self, t, x, xd):
        if self._zero is None or self._zero.shape != x.shape:
            self._zero = np.zeros_like(x)
        return self._zero
