"""What the contact-torque observers of Paper A share: the command they integrate and the
mapping of ``τ̂_c`` to the task space."""

from __future__ import annotations

import numpy as np

from forcelab.small_linalg import solve


class ContactTorqueObserver:
    """Base of observers of ``τ_c`` in ``M q̈ + C q̇ + G = τ − τ_c`` (Paper A, Eq. (1)),
    reported as ``F̂_c = J^{-T} τ̂_c``.

    The controller calls :meth:`observe` at each tick and :meth:`record` with the command it
    applies over the next interval; subclasses implement ``reset(q0, v0)`` and
    ``update(q, v, tau, dt)``.
    """

    def __init__(self, robot):
        if robot.task_dim != robot.nq:
            raise ValueError(f"{type(self).__name__} maps τ̂_c through J^-T and needs a square "
                             f"Jacobian; {robot.name!r} has task_dim={robot.task_dim}, "
                             f"nq={robot.nq}")
        self.robot = robot
        self._tau = np.zeros(robot.nq)
        self.ready = False

    def record(self, tau) -> None:
        """Remember the command ``τ`` that will be applied over the next interval."""
        self._tau = np.array(tau, float)

    def observe(self, q, v, dt: float, J=None) -> np.ndarray:
        """Inside a controller loop: initialise at the first call, then :meth:`update` with
        the last :meth:`record`-ed command. Returns ``F̂_c``. ``J``: the task Jacobian at
        ``q`` where the caller has it (the same matrix; saves the model's call)."""
        if not self.ready:
            self.reset(q, v)
        elif dt > 0.0:
            self.update(q, v, self._tau, dt, J)
        return self.f_est

    def _to_task(self, q, J=None) -> np.ndarray:
        # small_linalg.solve: a 2x2 in floats, LAPACK's dgesv above (np.linalg.solve's own)
        self.f_est = solve((self.robot.jacobian(q) if J is None else J).T, self.tau_c)
        return self.f_est
