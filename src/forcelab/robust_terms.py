"""Switching (robust) terms shared by the sliding-mode style controllers.

Paper A, Eq. (5) (``sign(s)``), Paper C, Eq. (4.13) (``sign``) and Eq. (4.21)
(``sat(·/ε)``, the boundary-layer replacement that removes chattering).
"""

from __future__ import annotations

import numpy as np


def sign(x):
    """``sign(x)`` with ``sign(0) = 0``."""
    return np.sign(x)


def sat(x, eps: float):
    """``sat(x/ε)``: ``x/ε`` clipped to [−1, 1] (``ε > 0``)."""
    # np.clip's values, without its dispatch (a third of a tick's cost on a 2-vector)
    return np.minimum(np.maximum(np.asarray(x, float) / eps, -1.0), 1.0)


def switch(x, eps: float = 0.0):
    """``sign(x)`` if ``eps == 0``, else ``sat(x/eps)``. A float ``x`` (Paper A's scalar
    sliding variables) takes the same values in floats, NaN propagated, without numpy's
    per-call cost; arrays go to :func:`sign` / :func:`sat`."""
    if isinstance(x, float):        # np.float64 too
        if eps == 0.0:
            return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else x * 0.0)
        v = x / eps
        return -1.0 if v < -1.0 else (1.0 if v > 1.0 else v)
    return sign(x) if eps == 0.0 else sat(x, eps)
