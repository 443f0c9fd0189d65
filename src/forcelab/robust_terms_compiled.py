"""The switching term of :mod:`forcelab.robust_terms` as a compiled kernel (numba), for the
compiled sliding-mode laws (Paper A's subsystems, Paper C's robust term): one definition of
``sign`` and ``sat(·/ε)`` in every kernel, as the Python laws share ``robust_terms``.

``cache=True``: compiled once per machine and environment; imported by the kernels that
use it, never by ``forcelab`` itself.
"""

from __future__ import annotations

import numba

_jit = numba.njit(cache=True, nogil=True)


@_jit
def switch(x, eps):
    """:func:`forcelab.robust_terms.switch` of a float: ``sign(x)`` for ``eps == 0`` (NaN
    kept, ``x·0`` at 0), else ``sat(x/eps)``."""
    if eps == 0.0:
        return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else x * 0.0)
    v = x / eps
    return -1.0 if v < -1.0 else (1.0 if v > 1.0 else v)
