"""Chiaverini & Sciavicco's PI force loop as a compiled kernel (numba), for the compiled
laws that close it: the planar impedance/parallel law of the whole-run kernel
(:mod:`~forcelab.controllers.impedance_compiled`) and the full-pose task-space laws
(:mod:`~forcelab.controllers.task_space_compiled`). The numpy form,
:func:`forcelab.controllers.parallel_force.pi_force`, stays the reference (S. Chiaverini,
L. Sciavicco, IEEE Trans. Robot. Autom. 9(4), 1993: ``f_d + K_F e_f + K_I ∫e_f``).

``cache=True``: compiled once per machine and environment.
"""

from __future__ import annotations

import math

import numba

_jit = numba.njit(cache=True, nogil=True)


@_jit
def pi_force_rows(fr, fm, Kf, Ki, integ, lim, elapsed, nf, ef, F, norm):
    """Chiaverini & Sciavicco's PI force loop on the first ``nf`` rows of the task force
    ``F``, :func:`~forcelab.controllers.parallel_force.pi_force`'s arithmetic: ``e_f = f_r −
    f_m`` into ``ef``, the integral ``integ`` advanced by ``elapsed · e_f`` in place and
    clamped to ``±lim`` (:class:`~forcelab.filters.Integrator`'s clamp: ``np.clip``'s values,
    NaN passes), ``norm[0] = ‖∫e_f‖``, ``F += (f_r + K_F e_f) + K_I ∫e_f``."""
    for r in range(nf):
        ef[r] = fr[r] - fm[r]
        y = integ[r] + elapsed * ef[r]
        if y > lim[r]:
            y = lim[r]
        elif y < -lim[r]:
            y = -lim[r]
        integ[r] = y
    acc = 0.0
    for r in range(nf):
        acc += integ[r] * integ[r]
    norm[0] = math.sqrt(acc)
    for r in range(nf):
        a, b = 0.0, 0.0
        for c in range(nf):
            a += Kf[r, c] * ef[c]
            b += Ki[r, c] * integ[c]
        F[r] += (fr[r] + a) + b
