"""Joint-torque estimation from harmonic-drive torsion, Paper B §2, Eqs. (13)–(15)."""

from __future__ import annotations

import numpy as np

from forcelab.transmissions.harmonic_drive import HarmonicDrive, torque_from_torsion
from forcelab.validation import as_array, as_vector


class HarmonicDriveTorqueEstimator:
    """Joint torque from the two encoders and the motor command; constraint torque by (15).

    `zhou-dong-li-nonfragile-hinf-torque-sensorless.txt`, Eq. (14):
    ``τ̂_f = tan(a_f L_fo [Δθ + Δθ_g(τ_g)/δ])/a_f`` with the measured torsion
    ``Δθ = θ_m/δ − q`` (motor-side encoder over the ratio, minus the link-side encoder) and the
    wave-generator torque ``τ_g`` replaced by the motor torque command ``u/δ``.

    Eq. (15): the constraint torque is the total joint torque in contact minus the joint torque
    the same motion needs in free space, ``τ_c = τ_fe − τ_fo``. The paper obtains ``τ_fo`` from
    Eq. (14) "in free space" (:class:`FreeSpaceTorqueTable`); by default
    :class:`~forcelab.controllers.nonfragile_hinf.NonFragileHinfDecentralized` takes it from
    its approximated subsystem model, Eqs. 22–30: ``τ_fo,i = (q̈_i − f̂_i − ĥ_i)/ĝ_i``.
    Our sign: the result is ``J_φᵀ λ``, the torque the joints spend pressing on the constraint
    (λ = force on the environment, ``f_contact``); Paper B's ``τ_c = J_φᵀ f`` is the torque the
    environment exerts, i.e. ``−J_φᵀ λ``.

    Parameters
    ----------
    drive : HarmonicDrive
        The *nominal* drive parameters (δ, a_f, L_fo, a_g, L_go) the estimator believes.
    """

    def __init__(self, drive: HarmonicDrive):
        if not isinstance(drive, HarmonicDrive):
            raise ValueError("HarmonicDriveTorqueEstimator needs a HarmonicDrive "
                             f"(its nominal parameters), got {type(drive).__name__}")
        self.params = drive.params
        self.ratio = drive.ratio

    def joint_torque(self, q_link, theta_motor, u_cmd) -> np.ndarray:
        """``τ̂_f`` [N m], Eq. (14), from encoder angles [rad] and the output-side command."""
        dtheta = np.asarray(theta_motor, float) / self.ratio - np.asarray(q_link, float)
        return torque_from_torsion(dtheta, np.asarray(u_cmd, float) / self.ratio, *self.params)

    @staticmethod
    def constraint_torque(tau_contact, tau_free) -> np.ndarray:
        """Eq. (15): ``τ_fe − τ_fo`` (our sign: ``J_φᵀ λ``, see the class docstring)."""
        return np.asarray(tau_contact, float) - np.asarray(tau_free, float)


class FreeSpaceTorqueTable:
    """``τ_fo(t)`` recorded in a free-space run of the same motion: Eq. (15) read literally.

    Paper B: "``τ_fio`` … directly obtained from formula (14) under the condition of free
    space". The recorded Eq. (14) estimates (one column per joint) are interpolated in time;
    each joint only uses its own column, so the scheme stays decentralised.
    """

    def __init__(self, t, tau):
        t = as_vector(t, None, "free-space torque table times t")
        tau = np.atleast_2d(as_array(tau, "free-space torque record tau (did the run diverge?)"))
        if tau.ndim != 2 or tau.shape[0] != t.size or t.size < 2 or np.any(np.diff(t) <= 0):
            raise ValueError("FreeSpaceTorqueTable needs increasing times t and one torque row "
                             f"tau per time, got t {t.shape}, tau {tau.shape}")
        self.t, self.tau = t, tau
        # each joint's column contiguous once: ``np.interp`` copies a strided column of
        # ``tau`` at every call (14.7 -> 3.5 µs a call on a 10 s record, the same floats)
        self._cols = tuple(np.ascontiguousarray(col) for col in tau.T)

    def __call__(self, t: float) -> np.ndarray:
        return np.array([np.interp(t, self.t, col) for col in self._cols])
