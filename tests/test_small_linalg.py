"""The tiny-matrix solves of the controllers (``forcelab.small_linalg``) against LAPACK."""

import numpy as np
import pytest

from forcelab.small_linalg import inv_spd, lapack_inv, lapack_solve, solve, solve_spd


@pytest.mark.parametrize("n", [1, 2, 3, 7])
def test_solves_match_numpy_to_rounding(rng, n):
    for _ in range(200):
        A = rng.normal(size=(n, n))
        S = A @ A.T + 0.05 * np.eye(n)
        for B in (rng.normal(size=n), rng.normal(size=(n, 3))):
            for f, M in ((solve, A), (solve_spd, S)):
                x, ref = f(M, B), np.linalg.solve(M, B)
                assert x.shape == ref.shape
                tol = 1e-13 * np.linalg.cond(M) * (1 + np.abs(ref).max())
                np.testing.assert_allclose(x, ref, rtol=0, atol=tol)
        np.testing.assert_allclose(inv_spd(S), np.linalg.inv(S), rtol=0,
                                   atol=1e-13 * np.linalg.cond(S) * np.abs(np.linalg.inv(S)).max())


def test_two_by_two_solve_pivots():
    A = np.array([[1e-18, 1.0], [1.0, 1.0]])     # no pivoting would lose x entirely
    np.testing.assert_allclose(solve(A, np.array([1.0, 2.0])), np.linalg.solve(A, [1.0, 2.0]),
                               rtol=1e-15)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_singular_or_indefinite_is_refused(n):
    with pytest.raises(np.linalg.LinAlgError):
        solve(np.zeros((n, n)), np.ones(n))
    with pytest.raises(np.linalg.LinAlgError):
        solve_spd(-np.eye(n), np.ones(n))
    if n <= 2:
        with pytest.raises(np.linalg.LinAlgError):
            inv_spd(-np.eye(n))


@pytest.mark.parametrize("n", [2, 3, 6, 7])
def test_lapack_forms_are_bitwise_numpy(rng, n):
    """What keeps the task-space laws' results unchanged: the same dgesv as numpy's."""
    for _ in range(100):
        A = rng.normal(size=(n, n))
        for B in (rng.normal(size=n), rng.normal(size=(n, 6)), np.asfortranarray(rng.normal(size=(n, 6)))):
            x = lapack_solve(A, B)
            np.testing.assert_array_equal(x, np.linalg.solve(A, B))
            assert x.flags.c_contiguous        # the layout too: later products take one path
        np.testing.assert_array_equal(lapack_inv(A), np.linalg.inv(A))
        if n > 2:
            np.testing.assert_array_equal(solve(A, A.T[:, :3]), np.linalg.solve(A, A.T[:, :3]))
    with pytest.raises(np.linalg.LinAlgError):
        lapack_solve(np.zeros((n, n)), np.ones(n))
