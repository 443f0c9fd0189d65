"""Harmonic-drive rotors on MuJoCo: each motor rotor its own hinge joint, coupled to its link.

:class:`~forcelab.plants.mujoco_plant.MujocoPlant` models a
:class:`~forcelab.transmissions.HarmonicDrive` as one rotor hinge per joint (inertia ``J_m``,
damping ``b_m``, on a body of the world, actuated with ``u/δ``), coupled to its link by the
drive's own Eqs. (7)–(14) law (:meth:`HarmonicDrive.link_torque`), applied as a torque pair
at every physics step and integrated by MuJoCo (semi-implicit Euler). :class:`RotorCoupling`
is that part: the rotors' MJCF, their state in MuJoCo's ``qpos``/``qvel``, and the pair.
"""

from __future__ import annotations

import numpy as np

from forcelab.transmissions.harmonic_drive import HarmonicDrive


class RotorCoupling:
    """The rotor joints of ``drive`` on an ``nq``-joint arm in MuJoCo (see the module)."""

    def __init__(self, drive: HarmonicDrive, nq: int):
        self.drive = drive
        self.nq = nq
        self.rotor_q = np.array([], int)
        self.rotor_v = np.array([], int)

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
                                 for i in range(self.nq)], int)
        self.rotor_v = np.array([m.jnt_dofadr[m.joint(f"rotor{i}").id]
                                 for i in range(self.nq)], int)

    def state(self, data) -> np.ndarray:
        """Harmonic-drive states ``[θ_m, ω_m]`` (motor side), as the transmission defines."""
        return np.concatenate([data.qpos[self.rotor_q], data.qvel[self.rotor_v]])

    def set_state(self, data, q0, v0, tau0) -> None:
        """The drive's static initial state at ``(q0, v0)`` carrying ``tau0`` [N m]."""
        z = self.drive.initial_state(q0, v0, tau0)
        n = self.nq
        data.qpos[self.rotor_q], data.qvel[self.rotor_v] = z[:n], z[n:]

    def link_torque(self, data, u) -> np.ndarray:
        """The torque the drive transmits to the links [N m] under command ``u``."""
        n = self.nq
        return self.drive.link_torque(data.qpos[:n], data.qvel[:n], self.state(data), u)

    def apply(self, data, u) -> None:
        """The motor command ``u/δ`` and the coupling pair (links ``+τ``, rotors ``−τ/δ``);
        ``data.qfrc_applied`` is expected zeroed by the caller."""
        n = self.nq
        tau = self.link_torque(data, u)
        data.ctrl[:] = u / self.drive.ratio
        data.qfrc_applied[:n] += tau
        data.qfrc_applied[self.rotor_v] -= tau / self.drive.ratio
