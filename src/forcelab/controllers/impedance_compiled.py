"""The planar Cartesian impedance law (and its parallel force loop) as one compiled call
(numba), for the whole-run kernel.

:class:`~forcelab.controllers.impedance.CartesianImpedance` on a planar or non-redundant
arm computes, per tick, ``τ = Jᵀ [K (x_d − x) + D (ẋ_d − J q̇) + f_d] + G(q)`` (Hogan 1985;
``ẋ_d`` taken as zero in the ``"velocity"`` damping form) from its nominal model's
kinematics and gravity, about a dozen numpy and Pinocchio calls on 2-vectors;
:class:`~forcelab.controllers.parallel_force.ParallelForcePosition` adds Chiaverini &
Sciavicco's PI loop on the measured force to the task force. :func:`law` is
that sum in one kernel, on the nominal arm's packed parameters
(:func:`~forcelab.plants.serial_chain.chain_parameters` of the controller's own model, never
the plant's): the kinematics of :func:`~forcelab.plants.serial_chain._kinematics` (Pinocchio's
frame Jacobian, world-aligned, in the task frame) and ``G(q)`` by the recursive Newton–Euler
algorithm at rest (:func:`~forcelab.plants.serial_chain._rnea`, what
``pin.computeGeneralizedGravity`` runs). The numpy form stays the reference
(``tests/test_compiled_run.py`` checks the two against each other on whole runs); only the
order of the short sums differs, in the last bits.

:func:`law_reason` says why the kernel does not cover a controller (then
:mod:`forcelab.sim.compiled_run` calls its Python ``step``), :func:`compiled_law` gives the
kernel's parameters for one it covers.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from forcelab.controllers.parallel_force_compiled import pi_force_rows
from forcelab.environments.base import FreeSpace
from forcelab.plants.serial_chain import (_forward, _rnea, chain_parameters, forward_scratch,
                                          unsupported)
from forcelab.transmissions.rigid import RigidTransmission

_jit = numba.njit(cache=True, nogil=True)

#: The sources this module's kernels compile in (their digests): numba's cache sees only
#: this file's own stamp, so a change there must change this file too
#: (``tests/test_architecture.py`` checks them; the failure gives the new values).
KERNEL_SOURCES = {
    "forcelab.controllers.parallel_force_compiled": "fc4bf34c3a4c",
    "forcelab.plants.serial_chain": "1ec45ed50ba2",
}


def scratch(n: int, k: int) -> np.ndarray:
    """The work memory :func:`law` needs for ``n`` joints and ``k`` task rows: the
    kinematics' (:func:`~forcelab.plants.serial_chain.forward_scratch`), ``x``, ``J``, the
    errors and the task force, gravity's and :func:`_rnea`'s ``18 n + 12``."""
    return np.zeros(forward_scratch(n) + k + k * n + 3 * k + 2 * n + 18 * n + 12)


@_jit
def law(P, K, D, tracking, q, v, xr, xdr, fr, nf, pi, Kf, Ki, fm, integ, lim, elapsed, norm,
        tau, S):
    """``τ`` (n,) into ``tau``: ``Jᵀ [K (x_r − x) + D (ẋ_r − J v) + f] + G(q)`` on the
    nominal arm ``P``, ``ẋ_r`` read only where ``tracking``, ``f`` on the first ``nf`` rows
    (none: ``nf = 0``): Hogan's feed-forward ``f_r``, or with ``pi`` Chiaverini &
    Sciavicco's force loop ``f_r + K_F e_f + K_I ∫e_f`` on the measured ``fm``
    (:func:`~forcelab.controllers.parallel_force.pi_force`: ``e_f = f_r − fm``, the integral
    ``integ`` advanced in place by ``elapsed · e_f`` and clamped to ``±lim``, as
    :class:`~forcelab.filters.Integrator`; ``norm[0] = ‖∫e_f‖``). ``S``: :func:`scratch`."""
    n, k = int(P[0]), int(P[1])
    o = forward_scratch(n)
    x = S[o: o + k]
    J = S[o + k: o + k + k * n].reshape(k, n)
    o += k + k * n
    e, ed, F = S[o: o + k], S[o + k: o + 2 * k], S[o + 2 * k: o + 3 * k]
    o += 3 * k
    zero = S[o: o + n]
    G = S[o + n: o + 2 * n]
    W = S[o + 2 * n:]
    R, p = _forward(P, q, x, J, S)
    for r in range(k):
        e[r] = xr[r] - x[r]
        acc = 0.0
        for j in range(n):
            acc += J[r, j] * v[j]
        ed[r] = (xdr[r] - acc) if tracking else (0.0 - acc)
    for r in range(k):
        a, b = 0.0, 0.0
        for c in range(k):
            a += K[r, c] * e[c]
            b += D[r, c] * ed[c]
        F[r] = a + b
    if pi:
        pi_force_rows(fr, fm, Kf, Ki, integ, lim, elapsed, nf, e, F, norm)   # e is free now
    else:
        for r in range(nf):
            F[r] += fr[r]
    for j in range(n):
        zero[j] = 0.0
    _rnea(P, R, p, zero, zero, 1.0, G, W)        # G(q): Newton–Euler at rest
    for j in range(n):
        acc = 0.0
        for r in range(k):
            acc += J[r, j] * F[r]
        tau[j] = acc + G[j]


def law_reason(ctrl):
    """Why :func:`law` does not cover ``ctrl`` (a phrase), else ``None``: only
    :class:`CartesianImpedance` and :class:`ParallelForcePosition` themselves (a subclass's
    task force differs) on an arm without orientation rows or null space, whose nominal
    model the packed chain covers."""
    from forcelab.controllers.impedance import CartesianImpedance
    from forcelab.controllers.parallel_force import ParallelForcePosition
    if type(ctrl) not in (CartesianImpedance, ParallelForcePosition):
        return f"the controller {type(ctrl).__name__}"
    if ctrl.task.full_pose or ctrl.task.redundant:
        return "a full-pose or redundant impedance task"
    reason = unsupported(ctrl.robot, FreeSpace(), RigidTransmission(), None, False)
    return None if reason is None else f"the controller's model: {reason}"


class Law(NamedTuple):
    """:func:`law`'s parameters for one controller: the nominal arm ``P``, ``K, D``, the
    damping form, and the force loop (``pi``; ``Kf, Ki``, the integral's start ``integ``
    and bound ``lim``, ``inf`` for none; zeros without one)."""

    P: np.ndarray
    K: np.ndarray
    D: np.ndarray
    tracking: bool
    pi: bool
    Kf: np.ndarray
    Ki: np.ndarray
    integ: np.ndarray
    lim: np.ndarray


def compiled_law(ctrl, meas, ref0) -> Law:
    """:class:`Law` of ``ctrl`` (one :func:`law_reason` covers), after the first tick's
    Python side as :meth:`CartesianImpedance.step` does it (the posture held, the gain check
    with its warning) at the first measurement ``meas`` and the reference ``ref0``."""
    J = ctrl.task.errors(meas.q, meas.v, ref0)[0]
    if not ctrl._checked:
        ctrl._check_gains(meas.q, J)
    k = ctrl.robot.task_dim
    integral = getattr(ctrl, "_integral", None)
    pi = integral is not None
    zero = np.zeros((k, k))
    lim = (np.full(k, np.inf) if not pi or integral.limit is None
           else np.asarray(integral.limit, float).copy())
    return Law(chain_parameters(ctrl.robot), np.ascontiguousarray(ctrl.K6, dtype=float),
               np.ascontiguousarray(ctrl.D6, dtype=float), bool(ctrl.tracking), pi,
               np.ascontiguousarray(ctrl.Kf if pi else zero, dtype=float),
               np.ascontiguousarray(ctrl.Ki if pi else zero, dtype=float),
               integral.y.copy() if pi else np.zeros(k), lim)


def store(ctrl, law_args: Law, fm, norm) -> None:
    """Leave ``ctrl`` as its own steps would have at the end of a run: the force loop's
    integral, the last measured force and diagnostics (the parallel law), ticked."""
    if law_args.pi:
        ctrl._integral.y = law_args.integ.copy()
        ctrl._ticked = True
        ctrl.f_est = fm.copy()
        ctrl.diag[0] = norm[0]


__all__ = ["Law", "compiled_law", "law", "law_reason", "scratch", "store"]
