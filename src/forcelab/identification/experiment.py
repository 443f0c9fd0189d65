"""The identification experiment: the excitation run on a plant, read as a real cell's
recorder reads it (issue 26, part 3).

The arm tracks the excitation (Eq. 2, :mod:`forcelab.identification.excitation`) under a
joint PD around the excitation's inverse dynamics on the *told* model
(:class:`~forcelab.controllers.JointPDFeedforward`; by default each joint a critically
damped 30 rad/s mode of the smallest inertia it shows at the start, ``1/(M⁻¹)_ii``, the
others free: gains on ``M_ii`` made the Panda's light wrist unstable at 1 kHz), sampled by the run's sensors; what
comes back is what a recorder has: the encoders' angles, the commanded torques (a motor
current model: the command plus the drive's own noise, ``torque_noise_std``), the sample
times. Never the plant's true signals. The rates that Eq. (1) needs come from the measured
angles by a zero-phase low-pass filter and central differences (:func:`joint_rates`), the
classic offline route (the filter's lag would bias the fit; forward-backward filtering has
none), and the torques pass the same filter (parallel filtering: Eq. (1) is linear in the
torques and, through the rates, nearly so in the motion). Samples slower than ``min_speed`` on a joint are left out of the fit: there the
plant's smoothed Coulomb friction is not ``sign q̇``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import butter, filtfilt

from forcelab.controllers.joint_pd import JointPDFeedforward, JointPDGains
from forcelab.signals import Reference
from forcelab.sim.simulate import simulate
from forcelab.sim.stages import MeasurementLog, default_stages


@dataclass(frozen=True)
class Recording:
    """What the recorder kept: ``t`` (T,), the measured angles ``q`` and the commanded
    torques ``tau`` (T, nq)."""

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray


def record(plant, told, excitation, sensors=None, periods: int = 2, dt: float = 1e-3,
           gains: JointPDGains | None = None, torque_noise_std: float = 0.0,
           seed: int = 0) -> Recording:
    """Run ``excitation`` for ``periods`` periods on ``plant`` (from its start, at rest)
    under a joint PD with inverse-dynamics feedforward on ``told`` (``gains``, default: see the
    module) and the ``sensors``, and keep what a recorder has (see the module)."""
    q0 = excitation(0.0)[0]

    def reference(t):
        q, qd, qdd = excitation(t)
        return Reference(q=q, qd=qd, qdd=qdd)

    if gains is None:             # each joint a critically damped 30 rad/s mode at the start,
        m = 1.0 / np.diag(np.linalg.inv(told.mass_matrix(q0)))   # on its smallest inertia
        gains = JointPDGains(tuple(m * 30.0**2), tuple(2.0 * m * 30.0))
    ctl = JointPDFeedforward(told, gains)
    result = simulate(plant, ctl, reference, periods * excitation.period, dt, seed=seed,
                      sensors=sensors, q0=q0, stages=[*default_stages(), MeasurementLog()])
    tau = result.signals["tau"]
    if torque_noise_std:
        tau = tau + np.random.default_rng([seed, 1]).normal(0.0, torque_noise_std, tau.shape)
    return Recording(result.signals["t"], result.signals["meas/q"], tau)


def low_pass(t, x, cutoff: float) -> np.ndarray:
    """``x`` (T, ...) low-passed at ``cutoff`` [Hz] forward and backward (4th-order
    Butterworth, ``filtfilt``: no lag)."""
    dt = float(np.median(np.diff(np.asarray(t, float))))
    b, a = butter(4, cutoff * 2.0 * dt)
    return filtfilt(b, a, np.asarray(x, float), axis=0)


def joint_rates(t, q, cutoff: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(q̂, q̂̇, q̂̈)``: the angles :func:`low_pass`'d and their central differences."""
    dt = float(np.median(np.diff(np.asarray(t, float))))
    qf = low_pass(t, q, cutoff)
    qd = np.gradient(qf, dt, axis=0)
    return qf, qd, np.gradient(qd, dt, axis=0)


def sample_rows(rec: Recording, V, min_speed: float = 0.05, trim: float = 0.5,
                stride: int = 10) -> np.ndarray:
    """The rows of ``rec`` a fit uses: every ``stride``-th sample, without the first and last
    ``trim`` seconds (the filter's ends) and without samples where a joint of the rates
    ``V`` is slower than ``min_speed`` [rad/s]."""
    keep = (rec.t >= rec.t[0] + trim) & (rec.t <= rec.t[-1] - trim)
    keep &= np.all(np.abs(V) >= min_speed, axis=1)
    return np.flatnonzero(keep)[::stride]


def samples(rec: Recording, cutoff: float, min_speed: float = 0.05, trim: float = 0.5,
            stride: int = 10):
    """``(Q, V, A, tau)`` for Eq. (1)'s fit: the filtered angles and their rates
    (:func:`joint_rates`) and the torques through the same filter (what the angles' filter
    takes out of the motion, the feedback's answer to the sensors' noise, is taken out of
    the torques too: Eq. (1) is linear, so it holds between the filtered signals), at
    :func:`sample_rows`; :func:`selected` gives the rows too."""
    return selected(rec, cutoff, min_speed, trim, stride)[1:]


def selected(rec: Recording, cutoff: float, min_speed: float = 0.05, trim: float = 0.5,
             stride: int = 10):
    """``(rows, Q, V, A, tau)``: :func:`samples` and the rows of ``rec`` they are at."""
    Q, V, A = joint_rates(rec.t, rec.q, cutoff)
    idx = sample_rows(rec, V, min_speed, trim, stride)
    return idx, Q[idx], V[idx], A[idx], low_pass(rec.t, rec.tau, cutoff)[idx]
