"""The controllers' fast forms (issue 25) against the equations as written, on random inputs:
the same values to rounding (their bitwise twins are checked in their modules' tests)."""

import numpy as np
import pytest

from forcelab.controllers.nonfragile_hinf import tangent_split


def _split_as_written(u_pos, M_e, h_e, J, jdv, force):
    """``u = (I − A) u_pos + A h_e − J_φᵀ Λ J̇_φq̇ + J_φᵀ f`` with ``A = J_φᵀ Λ J_φ M_e⁻¹``,
    ``Λ = (J_φ M_e⁻¹ J_φᵀ)⁻¹`` (``NonFragileHinfHybrid``'s docstring, ``docs/zhou.md`` §7)."""
    Mi = np.linalg.inv(M_e)
    Lam = np.linalg.inv(J @ Mi @ J.T)
    A = J.T @ Lam @ J @ Mi
    return (np.eye(len(u_pos)) - A) @ u_pos + A @ h_e - J.T @ (Lam @ jdv) + J.T @ force


@pytest.mark.parametrize("nq, m", [(2, 1), (3, 1), (3, 2), (4, 2)])
def test_tangent_split_is_the_written_law(rng, nq, m):
    for _ in range(100):
        X = rng.normal(size=(nq, nq))
        M_e = X @ X.T + 0.5 * np.eye(nq)
        J = rng.normal(size=(m, nq))
        args = (rng.normal(size=nq) * 10, M_e, rng.normal(size=nq) * 10, J,
                rng.normal(size=m), rng.normal(size=m) * 20)
        u, ref = tangent_split(*args), _split_as_written(*args)
        np.testing.assert_allclose(u, ref, rtol=0, atol=1e-14 * (1 + np.abs(ref).max())
                                   * np.linalg.cond(M_e) * np.linalg.cond(J @ J.T))
        # (normalised error measured: <= 2e-15 on 8,000 draws)
        # J_φ M_e⁻¹ (I − A) = 0: the joint loop's u_pos does not press on the constraint
        du = tangent_split(args[0] + rng.normal(size=nq), *args[1:]) - u
        np.testing.assert_allclose(J @ np.linalg.solve(M_e, du), 0, atol=1e-10)


def test_robust_hybrid_regressor_is_the_written_cartesian_law(rng):
    """``f θ = H u + C_x v + G_x`` column by column, ``H, C_x, G_x`` of each mass group from
    :func:`cartesian_terms` (Paper C, Eq. 4.12 with Eq. 2.1's Cartesian terms)."""
    from forcelab.controllers.robust_hybrid import cartesian_terms
    from forcelab.scenarios import get

    sc = get("robust-hybrid/sat")
    ctrl = sc.setup(sc.config, "model").controller
    reg = ctrl.regressor
    for _ in range(50):
        q = np.array([rng.uniform(-np.pi, np.pi), rng.uniform(0.3, 2.8) * rng.choice([-1, 1])])
        terms = reg.terms(q, rng.normal(size=2))
        u0, u1, v0, v1 = (rng.normal(size=2) * 5 for _ in range(4))
        f = ctrl.regressor_matrix(terms, u0, u1, v0, v1)
        Ms, Cs, gs, J, Jd = terms
        for i in range(2):
            H, Cx, Gx = cartesian_terms(Ms[i], Cs[i], gs[i], J, Jd)
            ref = np.column_stack([H @ u0 + Cx @ v0 + Gx, H @ u1 + Cx @ v1])
            scale = np.abs(ref).max() * np.linalg.cond(J) ** 3   # measured: <= 5.4e-16 of it
            np.testing.assert_allclose(f[:, 2 * i:2 * i + 2], ref, rtol=0, atol=2e-15 * scale)


def test_sat_is_the_clipped_ratio(rng):
    from forcelab.robust_terms import sat

    x = np.concatenate([rng.normal(size=200) * 3, [0.0, -0.0, np.inf, -np.inf]])
    np.testing.assert_array_equal(sat(x, 0.7), np.clip(x / 0.7, -1.0, 1.0))
    assert np.isnan(sat(np.array([np.nan]), 1.0)[0])
