"""Harmonic-drive rotors on MuJoCo: each motor rotor its own hinge joint, coupled to its link.

:class:`~forcelab.plants.mujoco_plant.MujocoPlant` models a
:class:`~forcelab.transmissions.HarmonicDrive` as one rotor hinge per joint (inertia ``J_m``,
damping ``b_m``, on a body of the world, actuated with ``u/δ``), coupled to its link by the
drive's own Eqs. (7)–(14) law (:meth:`HarmonicDrive.link_torque`), applied as a torque pair
at every physics step and integrated by MuJoCo (semi-implicit Euler). :class:`RotorCoupling`
is that part: the rotors' MJCF, their state in MuJoCo's ``qpos``/``qvel``, and the pair.

The pair is computed at every physics step (ten a 1 ms tick at Paper B's 0.1 ms step), so it
is one compiled call (:func:`_coupling`): the model plant's own kernel of the drive's law,
:func:`forcelab.plants.serial_chain._link_torque` (:meth:`HarmonicDrive.link_torque`'s
operations in its order), on the state read from ``qpos``/``qvel``, and the writes into
``ctrl`` and ``qfrc_applied``. In numpy the same step cost about 25 µs of Python calls.
"""

from __future__ import annotations

import numba
import numpy as np

from forcelab.plants.serial_chain import _link_torque, drive_parameters
from forcelab.transmissions.harmonic_drive import HarmonicDrive

_jit = numba.njit(cache=True, nogil=True)

#: The sources this module's kernels compile in (their digests): numba's cache sees only
#: this file's own stamp, so a change there must change this file too
#: (``tests/test_architecture.py`` checks them; the failure gives the new values).
KERNEL_SOURCES = {
    "forcelab.plants.serial_chain": "1ec45ed50ba2",
}


@_jit
def _coupling(T, qpos, qvel, rq, rv, u, y, tl, apply, ctrl, qfrc):
    """The drive's link torque into ``tl`` at MuJoCo's state (``y`` scratch, ``4n``: the
    state ``[q, v, θ_m, ω_m]`` of :func:`_link_torque`); with ``apply``, the motor command
    ``ctrl = u/δ`` and the pair ``qfrc[:n] += τ``, ``qfrc[rv] −= τ/δ``, as
    :meth:`RotorCoupling.apply` states them."""
    n = u.shape[0]
    for i in range(n):
        y[i] = qpos[i]
        y[n + i] = qvel[i]
        y[2 * n + i] = qpos[rq[i]]
        y[3 * n + i] = qvel[rv[i]]
    _link_torque(T, y, u, n, tl)
    if apply:
        delta = T[1]
        for i in range(n):
            ctrl[i] = u[i] / delta
            qfrc[i] += tl[i]
            qfrc[rv[i]] -= tl[i] / delta


class RotorCoupling:
    """The rotor joints of ``drive`` on an ``nq``-joint arm in MuJoCo (see the module)."""

    def __init__(self, drive: HarmonicDrive, nq: int):
        self.drive = drive
        self.nq = nq
        self.rotor_q = np.array([], np.int64)
        self.rotor_v = np.array([], np.int64)
        self._T = drive_parameters(drive)
        self._y, self._tau = np.empty(4 * nq), np.empty(nq)
        self._data = self._views = None

    def bodies_xml(self) -> list[str]:
        """One rotor body per joint on the world (far below the arm: they touch nothing)."""
        d = self.drive
        return [f'    <body name="rotor{i}" pos="0 0 {-10.0 - i:.1f}">'
                f'<joint name="rotor{i}" type="hinge" axis="0 0 1" '
                f'damping="{d.bm:.12g}"/><inertial pos="0 0 0" mass="1e-3" '
                f'diaginertia="{d.Jm:.12g} {d.Jm:.12g} {d.Jm:.12g}"/></body>'
                for i in range(self.nq)]

    def motors_xml(self, ctrl) -> list[str]:
        """The rotors' motors; ``ctrl(i, scale)`` gives joint ``i``'s ``ctrlrange`` text at
        ``scale`` × its effort bound (here ``1/δ``: the same bound on the output side)."""
        return [f'    <motor joint="rotor{i}" gear="1"{ctrl(i, 1.0 / self.drive.ratio)}/>'
                for i in range(self.nq)]

    def bind(self, model) -> None:
        """Find the rotors' ``qpos``/``qvel`` addresses in the compiled ``model``."""
        m = model
        self.rotor_q = np.array([m.jnt_qposadr[m.joint(f"rotor{i}").id]
                                 for i in range(self.nq)], np.int64)
        self.rotor_v = np.array([m.jnt_dofadr[m.joint(f"rotor{i}").id]
                                 for i in range(self.nq)], np.int64)
        if m.nu != self.nq:      # ctrl holds the rotors' motors only
            raise ValueError(f"the MuJoCo model has {m.nu} actuators; the drive's coupling "
                             f"expects one motor per rotor ({self.nq})")

    def state(self, data) -> np.ndarray:
        """Harmonic-drive states ``[θ_m, ω_m]`` (motor side), as the transmission defines."""
        return np.concatenate([data.qpos[self.rotor_q], data.qvel[self.rotor_v]])

    def set_state(self, data, q0, v0, tau0) -> None:
        """The drive's static initial state at ``(q0, v0)`` carrying ``tau0`` [N m]."""
        z = self.drive.initial_state(q0, v0, tau0)
        n = self.nq
        data.qpos[self.rotor_q], data.qvel[self.rotor_v] = z[:n], z[n:]

    def link_torque(self, data, u) -> np.ndarray:
        """The torque the drive transmits to the links [N m] under command ``u``
        (:meth:`HarmonicDrive.link_torque` at MuJoCo's state; a new array)."""
        self._couple(data, u, False)
        return self._tau.copy()

    def apply(self, data, u) -> None:
        """The motor command ``u/δ`` and the coupling pair (links ``+τ``, rotors ``−τ/δ``);
        ``data.qfrc_applied`` is expected zeroed by the caller."""
        self._couple(data, u, True)

    def _couple(self, data, u, apply: bool) -> None:
        if type(u) is not np.ndarray or u.dtype != np.float64 or u.shape != (self.nq,):
            u = np.ascontiguousarray(u, dtype=float)
            if u.shape != (self.nq,):
                raise ValueError(f"command u must have shape ({self.nq},), got {u.shape}")
        if data is not self._data:     # MjData's arrays never move: their views, kept
            self._data = data
            self._views = (data.qpos, data.qvel, data.ctrl, data.qfrc_applied)
        qpos, qvel, ctrl, qfrc = self._views
        _coupling(self._T, qpos, qvel, self.rotor_q, self.rotor_v, u, self._y, self._tau,
                  apply, ctrl, qfrc)
