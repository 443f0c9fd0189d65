"""One tick of a Paper A subsystem as one compiled call (numba).

Paper A's subsystems (`du-zhu-soft-sensor-force-position.txt`) make, per direction and per
tick, a handful of compiled calls each (the approximators' bases and adaptive steps, the
soft sensors') and a few dozen float operations between them: their cost is the calls'
dispatch, 10–25 µs a direction. Each kernel here is one subsystem's tick in one call:

- :func:`hybrid_step`: Method 1's :meth:`~forcelab.controllers.decentralized_hybrid.
  HybridSubsystem.step`, Eqs. (5)–(6) (the sliding variable with its integral, ``ĥ`` and
  Eq. (6-b, e, f), the RBF soft sensor's estimate and Eq. (6-a, c, d));
- :func:`subsystem_step`: Method 2's :meth:`~forcelab.controllers.impedance_fuzzy.
  ImpedanceSubsystem.step`, Eqs. (9)–(13) (the five fuzzy systems and their laws, the fuzzy
  soft sensor's estimate and Eq. (13-e), the two ZOH lags).

They call the same kernels of :mod:`forcelab.approximators.compiled` on the same arrays,
with the floats in the same order, so their results are the Python forms' bit for bit
(``tests/test_decentralized_compiled.py``), the soft sensors' supervised term (the
``-improved`` variants' teacher, ``teacher``: NaN for none) included: its ``ξᵀξ`` is
:func:`~forcelab.approximators.compiled.sum_squares` in both forms
(:func:`forcelab.adaptive_laws.normalised_rate`).

``cache=True``: compiled once per machine and environment; a subsystem imports this module
at its first compiled step.
"""

from __future__ import annotations

import numba
import numpy as np

from forcelab.approximators.compiled import (dot_first, fuzzy_basis, fuzzy_step,
                                             gaussian_output, rbf_gradient_step, sum_squares)
from forcelab.robust_terms_compiled import switch

_jit = numba.njit(cache=True, nogil=True)

#: The sources this module's kernels compile in (their digests): numba's cache sees only
#: this file's own stamp, so a change there must change this file too
#: (``tests/test_architecture.py`` checks them; the failure gives the new values).
KERNEL_SOURCES = {
    "forcelab.approximators.compiled": "bf66c4f010a7",
    "forcelab.robust_terms_compiled": "019d07471488",
}

#: The order of :func:`hybrid_step`'s ``c``: the gains of Eqs. (5)–(6), the RBF networks'
#: smallest width and the soft sensor's rates of Eq. (6-a, c, d).
HYBRID_CONSTS = ("k_p", "lam", "k_f", "gamma", "m", "e_f", "e_h", "k_tau", "eta_h", "eta_hc",
                 "eta_hb", "eps", "min_width", "sensor_eta_w", "sensor_eta_c", "sensor_eta_b",
                 "sensor_eta_teacher", "normalised_eps")

#: The order of :func:`subsystem_step`'s ``c``: the gains of Eqs. (12)–(13), the
#: filter constants ``η, k, λ`` of Eq. (10), the lags' ZOH factors ``e^{−k dt}`` and the
#: fuzzy systems' and the soft sensor's membership spreads and rates.
CONSTS = ("m", "d_m", "d_c", "d_g", "d_f", "d_z", "d_fc", "k_a", "eta_m", "eta_c", "eta_g",
          "eta_z", "eta_f", "eps", "eta", "k", "lam", "a_mu", "a_p", "spread1", "spread2",
          "sensor_spread", "sensor_eta", "sensor_eta_teacher", "normalised_eps")


@_jit
def subsystem_step(dt, x, xdot, x_ref, xd_ref, xdd_ref, f_d, f_u, teacher, sigma_prev, F_prev,
                   force, sensed, c, mu, p, centres1, centres2, theta_m, theta_g, theta_c,
                   theta_f, theta_z, xi1, xi2, s_centres, s_theta, s_xi, s_z):
    """One tick of Eqs. (9)–(13) for one direction; returns ``(F, σ, F̂_c)``.

    ``force``: a force direction (``e_f = F̂_c − F_d``; else 0); ``sensed``: it has a soft
    sensor (``F̂_c`` its estimate at ``(|e_p|, ẋ, |σ⁻|)``; else 0). ``c``: the constants in
    :data:`CONSTS`' order; ``mu``, ``p``: the lags' states (1,), advanced in place; the
    fuzzy systems' ``θ`` (rules, 1) adapted in place, ``ξ₁``, ``ξ₂`` and the sensor's ``ξ``,
    ``z`` written."""
    e_p = x - x_ref
    f_hat = 0.0
    e_f = 0.0
    if force:
        if sensed:
            s_z[0], s_z[1], s_z[2] = abs(e_p), xdot, abs(sigma_prev)
            f_hat = fuzzy_basis(s_z, s_centres, c[21], s_theta, s_xi)
        e_f = f_hat - f_d
    eta, k, lam = c[14], c[15], c[16]
    m0, p0 = mu[0], p[0]
    mu_dot, p_dot = eta * e_f - k * m0, lam * e_p - k * p0
    sigma = (xdot - xd_ref) + p0 + m0
    xd_eq, xdd_eq = xd_ref - p0 - m0, xdd_ref - p_dot - mu_dot
    z1, z2 = np.empty(1), np.empty(2)
    z1[0], z2[0], z2[1] = x, x, xdot
    m_hat = fuzzy_basis(z1, centres1, c[19], theta_m, xi1)
    c_hat = fuzzy_basis(z2, centres2, c[20], theta_c, xi2)
    g_hat = dot_first(theta_g, xi1)
    ff_z = dot_first(theta_f, xi2) + dot_first(theta_z, xi2)
    sw = switch(sigma, c[13])
    u_c = -(c[1] * abs(xdd_eq) + c[2] * abs(xd_eq) + c[3] + c[4] + c[5] + c[6]) * sw
    F = (f_hat + c_hat * xd_eq + g_hat + ff_z + m_hat * xdd_eq - c[0] * sigma + u_c
         - c[7] * abs(F_prev - f_u) * sw)
    fuzzy_step(theta_m, xi1, -c[8] * sigma * xdd_eq, dt)       # fuzzy_gradient_step's c
    fuzzy_step(theta_c, xi2, -c[9] * sigma * xd_eq, dt)
    fuzzy_step(theta_g, xi1, -c[10] * sigma * 1.0, dt)
    fuzzy_step(theta_z, xi2, -c[11] * sigma * 1.0, dt)
    fuzzy_step(theta_f, xi2, -c[12] * sigma * 1.0, dt)
    if sensed:
        fuzzy_step(s_theta, s_xi, -c[22] * sigma * 1.0, dt)   # Eq. (13-e)
        if c[23] != 0.0 and teacher == teacher:              # the supervised term
            rate = c[23] / (sum_squares(s_xi) + c[24])
            fuzzy_step(s_theta, s_xi, -rate * (f_hat - teacher) * 1.0, dt)
    a = c[17]                                                # FirstOrderLag.step_scalar
    mu[0] = a * m0 + (1.0 - a) * (eta * e_f / k)
    a = c[18]
    p[0] = a * p0 + (1.0 - a) * (lam * e_p / k)
    return F, sigma, f_hat


@_jit
def _integral(y, u, dt, lim):
    """:meth:`forcelab.filters.Integrator.step_scalar` in place on ``y`` (1,): ``y + dt u``
    clamped to ``±lim`` (``inf``: no bound), NaN kept."""
    v = y[0] + dt * u
    if v == v:
        m = -lim if -lim > v else v          # Python's max(v, −lim), then min(·, lim)
        v = lim if lim < m else m
    y[0] = v
    return v


@_jit
def hybrid_step(dt, x, xdot, x_d, xdot_d, f_d, f_u, teacher, s_prev, F_prev, force, sensed,
                f_ext, c, integ, lim, zh, h_c, h_w, h_W, h_xi, s_z, s_c, s_w, s_W, s_xi):
    """One tick of Eqs. (5)–(6) for one direction; returns ``(F, s, F̂_c)``.

    ``force``: a force direction (``e_f = F̂_c − F_d``, ``s = ẋ + k_f e_f + γ∫e_f``; else
    ``s = ė_p + k_p e_p + λ∫e_p``); ``sensed``: ``F̂_c`` is the soft sensor's estimate at
    ``(|e_p|, ẋ, |s⁻|)``, else ``f_ext``. ``c``: :data:`HYBRID_CONSTS`; ``integ`` (1,) the
    integral, clamped to ``±lim``; ``ĥ``'s network ``(h_c, h_w, h_W, h_xi)`` and the
    sensor's ``(s_c, s_w, s_W, s_xi)`` adapted in place, ``zh``, ``s_z`` written."""
    e_p = x - x_d
    f_hat = 0.0
    if force:
        if sensed:
            s_z[0], s_z[1], s_z[2] = abs(e_p), xdot, abs(s_prev)
            f_hat = gaussian_output(s_z, s_c, s_w, s_W, s_xi)
        else:
            f_hat = f_ext
        e_f = f_hat - f_d
        s = xdot + c[2] * e_f + c[3] * _integral(integ, e_f, dt, lim)
    else:
        s = (xdot - xdot_d) + c[0] * e_p + c[1] * _integral(integ, e_p, dt, lim)
    zh[0], zh[1] = abs(e_p), s
    h_hat = rbf_gradient_step(zh, h_c, h_w, h_W, h_xi, s, dt, c[8], c[9], c[10], c[12], True)
    sw = switch(s, c[11])
    F = f_hat + h_hat - c[4] * s - (c[5] + c[6]) * sw - c[7] * abs(F_prev - f_u) * sw
    if sensed:                                     # Eq. (6-a, c, d) at the estimate's ξ
        rbf_gradient_step(s_z, s_c, s_w, s_W, s_xi, s, dt, c[13], c[14], c[15], c[12], False)
        if c[16] != 0.0 and teacher == teacher:       # the supervised term
            rate = c[16] / (sum_squares(s_xi) + c[17])
            rbf_gradient_step(s_z, s_c, s_w, s_W, s_xi, f_hat - teacher, dt, rate, 0.0, 0.0,
                              c[12], False)
    return F, s, f_hat
