"""The decentralized task-space structure shared by Paper A's controllers.

Paper A (`du-zhu-soft-sensor-force-position.txt`, §2, Eq. (3)) splits the task space into
one subsystem per direction ``j``. The composition here only maps signals: ``x = fk(q)``,
``ẋ = J q̇`` and ``F_u = J^{-T} τ_joint`` (Eqs. (5-c), (12-c): the task-space image of the
joint-torque sensors) are split per direction, each local subsystem computes its own
``F_j`` from its own components, and ``τ = Jᵀ F``. Observers that integrate the applied
command (the joint-torque observer, the momentum residual) are told ``τ`` after each tick.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from forcelab.config import POSITIVE, param
from forcelab.controllers.base import Controller
from forcelab.estimators import MomentumObserver
from forcelab.small_linalg import solve
from forcelab.validation import indices, positive


_kernels = None  # forcelab.controllers.decentralized_compiled (numba), imported on first use


def kernels():
    """:mod:`forcelab.controllers.decentralized_compiled`, the subsystems' compiled ticks
    (numba is imported at the first compiled step, not when forcelab is)."""
    global _kernels
    if _kernels is None:
        import forcelab.controllers.decentralized_compiled as _kernels
    return _kernels


class TaskSignals(NamedTuple):
    """One tick's task-space signals, split per direction by the subsystems."""

    dt: float
    J: np.ndarray
    x: np.ndarray
    xdot: np.ndarray
    f_u: np.ndarray        # F_u = J^{-T} τ_joint, Eqs. (5-c), (12-c)
    f_teacher: np.ndarray | None
    xd_ref: np.ndarray
    xdd_ref: np.ndarray
    f_ref: np.ndarray


class DecentralizedTaskController(Controller):
    """One local subsystem per task direction, composed: ``τ = Jᵀ F``.

    Subclasses build the subsystems from the gains in :meth:`_subsystems` (objects with
    ``force: bool``, ``reset()``, ``f_hat``), declare ``diag_per_axis`` (the names logged
    for each direction ``j`` as ``<name>_<j>``) and implement ``step`` with
    :meth:`_signals` and :meth:`_command`.

    The constructor follows the controllers' convention (``docs/architecture.md``,
    "Controller constructors"): the nominal model, one gains dataclass, then the task's
    structure by keyword. The per-direction subsystems are *not* the gains: they are
    stateful objects (networks, integrators, soft sensors) that :meth:`reset` re-initialises,
    built here from the one frozen gains dataclass that is also the scenario's
    ``controller`` section (every direction of Paper A's methods shares its gains, §2).

    Parameters
    ----------
    robot : RobotModel
        Nominal model; the task Jacobian must be square (``F_u = J^{-T} τ_joint``).
    gains : frozen dataclass
        The method's gains, handed to :meth:`_subsystems` (kept as ``self.gains``).
    force_axes : sequence of int, keyword-only
        Force-controlled task directions (the others are motion-controlled); the
        subsystems' modes must agree.
    """

    channels = ("encoder", "velocity", "joint_torque")
    method = "this method"
    diag_per_axis: tuple = ()

    def __init__(self, robot, gains, *, force_axes):
        k = robot.task_dim
        if robot.nq != k:
            raise ValueError(f"{self.method} maps F_u = J^-T τ_joint and needs a square "
                             f"Jacobian; {robot.name!r} has task_dim={k}, nq={robot.nq}")
        self.robot, self.gains = robot, gains
        self.force_axes = indices(force_axes, k, "force_axes (task directions)")
        self.subsystems = tuple(self._subsystems(gains, self.force_axes))
        if len(self.subsystems) != k:
            raise ValueError(f"need one subsystem per task direction ({k}), "
                             f"got {len(self.subsystems)}")
        for j, sub in enumerate(self.subsystems):
            if sub.force != (j in self.force_axes):
                raise ValueError(f"subsystem {j} is in {sub.mode!r} mode but force_axes is "
                                 f"{list(self.force_axes)}")
        self.observers = tuple(getattr(self, "observers", ()))
        super().__init__()

    def _subsystems(self, gains, force_axes) -> list:
        """One subsystem per task direction (``self.robot.task_dim``), in ``"force"`` mode
        along ``force_axes`` and ``"motion"`` mode elsewhere, built from ``gains``."""
        raise NotImplementedError

    @property
    def diag_names(self) -> tuple:
        """``<name>_<j>`` for every direction ``j`` and every name of ``diag_per_axis``."""
        return tuple(f"{n}_{j}" for j in range(self.robot.task_dim) for n in self.diag_per_axis)

    def reset(self, dt) -> None:
        super().reset(dt)
        for obs in self.observers:
            obs.reset()
        for sub in self.subsystems:
            sub.reset()
        self.F = np.zeros(self.robot.task_dim)
        self.f_est = np.zeros(self.robot.task_dim)
        self._zeros = np.zeros(self.robot.task_dim)
        self._zeros.flags.writeable = False

    def _eta_teacher(self, gains) -> float:
        """The supervised rate of the soft sensors (0: the faithful laws)."""
        return 0.0

    def _teacher(self, t, meas, J, dt):
        """Per-direction supervised targets for the soft sensors (``None``: the faithful
        laws, which learn from the sliding variable only)."""
        return None

    def _signals(self, t, meas, ref) -> TaskSignals:
        dt = self._elapsed()
        x, J = self.robot.kinematics(meas.q)
        zeros = self._zeros                     # read-only: an absent reference signal
        return TaskSignals(dt, J, x, J @ meas.v, solve(J.T, meas.tau_joint),
                           self._teacher(t, meas, J, dt),
                           zeros if ref.xd is None else ref.xd,
                           zeros if ref.xdd is None else ref.xdd,
                           zeros if ref.f is None else ref.f)

    def _command(self, J) -> np.ndarray:
        tau = J.T @ self.F
        for obs in self.observers:  # they integrate the command actually applied
            obs.record(tau)
        return tau


@dataclass(frozen=True)
class TeacherGains:
    """The teacher of the ``-improved`` soft sensors (ours, not in Paper A)."""

    eta_teacher: float = param(400.0, "1/s", "bandwidth of the supervised soft-sensor term",
                               check=POSITIVE)
    bandwidth: float = param(400.0, "1/s", "momentum-residual bandwidth L", check=POSITIVE)


class MomentumTaught:
    """Mixin of the ``-improved`` variants: the soft sensors are taught by the
    generalized-momentum residual (:class:`~forcelab.estimators.MomentumObserver`), a
    measurable force signal; see the variants' docstrings for why."""

    def _init_teacher(self, robot, gains: TeacherGains) -> None:
        self._eta_t = positive(gains.eta_teacher, "soft-sensor teacher rate eta_teacher")
        self.teacher = MomentumObserver(robot, gains.bandwidth)
        self.observers = (self.teacher,)

    def _eta_teacher(self, gains) -> float:
        return self._eta_t

    def _teacher(self, t, meas, J, dt):
        return self.teacher.observe(meas.q, meas.v, dt, J)
