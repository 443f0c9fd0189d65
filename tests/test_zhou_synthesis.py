"""Paper B §4: non-fragile H∞ DOF synthesis by LMI, and its independent verification."""

import numpy as np
import pytest

from forcelab.studies.zhou.problem import (ZHOU_PRINTED_GAINS, section5_perturbation,
                                           zhou_augmented_plant, zhou_paper_plant)
from forcelab.synthesis import (DiskRegion, DOFGains, GainPerturbation, PlantMatrices,
                                SynthesisError, closed_loop, hinf_norm, nonfragile_hinf_dof,
                                verify_dof)
from forcelab.synthesis.nonfragile_hinf import change_of_variables, recover_gains

PERT = section5_perturbation()
REGION = DiskRegion(-12.0, 10.0)
VERIFY_TOL = 1e-6      # relative tolerance on γ and on the disk radius


@pytest.fixture(scope="module")
def syn():
    from forcelab.studies.zhou.designs import certified   # the stored §5 design, re-verified

    return certified(1.0, REGION.centre, REGION.radius)


def test_synthesis_is_verified(syn):
    v = syn.verification
    assert syn.status.split(";")[0] in ("optimal", "optimal_inaccurate")
    assert v.passed and v.n_checked >= 1017 and v.tol == VERIFY_TOL
    assert v.n_failed_eig == 0 and v.n_failed_norm == 0
    assert v.worst_norm <= syn.gamma * (1 + VERIFY_TOL)
    assert v.worst_radius < 1.0
    # Golden (ours): certified level and the measured nominal norm, with the channel
    # w (matched disturbance) -> z = [e, ė].
    assert 0.0667 < syn.gamma < 0.0815           # the stored design: γ = 0.07413
    assert v.nominal_norm == pytest.approx(v.nominal_norm_scipy, rel=1e-3)
    assert v.nominal_norm < syn.gamma


def test_independent_recheck_of_vertices(syn):
    """Re-derive a vertex loop by hand (no verify_dof) and check eigenvalues and norm."""
    plant = zhou_augmented_plant(1.0)
    g = syn.gains
    F = -1.0
    gp = DOFGains(g.Ac + F * PERT.La @ PERT.Ma, g.Bc + F * PERT.Lb @ PERT.Mb,
                  g.Cc + F * PERT.Lc @ PERT.Mc, g.Dc + F * PERT.Ld @ PERT.Md)
    A, B, C, D = closed_loop(plant, gp)
    assert REGION.contains(np.linalg.eigvals(A))
    assert hinf_norm(A, B, C, D) <= syn.gamma


def test_lyapunov_factors_and_eqs_53_56(syn):
    n = 4
    np.testing.assert_allclose(syn.M @ syn.N.T, np.eye(n) - syn.X @ syn.Y, atol=1e-8)
    plant = zhou_augmented_plant(1.0)
    hats = change_of_variables(plant, syn.gains, syn.X, syn.Y, syn.M, syn.N)
    back = recover_gains(plant, syn.X, syn.Y, syn.M, syn.N, *hats)
    for k in ("Ac", "Bc", "Cc", "Dc"):
        np.testing.assert_allclose(getattr(back, k), getattr(syn.gains, k), rtol=1e-6,
                                   atol=1e-6 * np.abs(getattr(syn.gains, k)).max())
    # P = Π₂ Π₁⁻¹ (Π₁ = [[X, I], [Mᵀ, 0]], Π₂ = [[I, Y], [0, Nᵀ]]) is the Lyapunov matrix.
    I, Z = np.eye(n), np.zeros((n, n))
    P = np.block([[I, syn.Y], [Z, syn.N.T]]) @ np.linalg.inv(np.block([[syn.X, I], [syn.M.T, Z]]))
    np.testing.assert_allclose(P, P.T, atol=1e-6 * np.abs(P).max())
    assert np.all(np.linalg.eigvalsh((P + P.T) / 2) > 0)
    np.testing.assert_allclose(P[:n, :n], syn.Y, atol=1e-8 * np.abs(P).max())


def test_hinf_norm_known_systems():
    a = 3.0
    assert hinf_norm([[-a]], [[1.0]], [[1.0]], [[0.0]]) == pytest.approx(1 / a, rel=1e-6)
    wn, z = 5.0, 0.1     # resonant peak 1/(2ζ√(1−ζ²)) of wn²/(s²+2ζwn s+wn²)
    A = [[0, 1], [-wn**2, -2 * z * wn]]
    peak = hinf_norm(A, [[0], [wn**2]], [[1, 0]], [[0]])
    assert peak == pytest.approx(1 / (2 * z * np.sqrt(1 - z**2)), rel=1e-6)
    assert hinf_norm([[0.5]], [[1]], [[1]], [[0]]) == np.inf


def test_printed_gains_fail_verification():
    # unstable closed loop: measured max Re λ = +0.02940 (augmented), +0.03455 (paper's)
    # on SkylakeX, Haswell and Sandybridge; ±20 %
    for plant, abscissa in ((zhou_augmented_plant(1.0), 0.02940), (zhou_paper_plant(), 0.03455)):
        v = verify_dof(plant, ZHOU_PRINTED_GAINS, PERT, 1.0, REGION, n_samples=50)
        assert not v.passed
        assert 0.8 * abscissa < v.max_spectral_abscissa < 1.2 * abscissa
        assert np.isinf(v.nominal_norm)


def test_paper_eq21_is_not_stabilisable():
    p = zhou_paper_plant()
    K = np.hstack([np.linalg.matrix_power(p.A, k) @ p.B for k in range(4)])
    assert np.linalg.matrix_rank(K) == 3
    q = zhou_augmented_plant(1.0)
    K = np.hstack([np.linalg.matrix_power(q.A, k) @ q.B for k in range(4)])
    assert np.linalg.matrix_rank(K) == 4


def test_paper_channel_has_gamma_at_least_one():
    # E = [0 I]: the reference reaches ė_t directly, so ‖T‖∞ ≥ σ_max(D) = 1 (SPEC warning).
    assert np.linalg.norm(zhou_paper_plant().Dzw, 2) == pytest.approx(1.0)


def test_infeasible_gamma_raises_with_status():
    with pytest.raises(SynthesisError, match="certified level|infeasible|status"):
        nonfragile_hinf_dof(zhou_augmented_plant(1.0), PERT, 1e-4, REGION, iterations=1,
                            n_samples=10)


def test_unstabilisable_plant_raises():
    with pytest.raises(SynthesisError, match="status|infeasible|no solver route succeeded|failed verification"):
        nonfragile_hinf_dof(zhou_paper_plant(), PERT, None, REGION, iterations=1,
                            n_samples=10)


def test_bad_inputs():
    with pytest.raises(ValueError, match="right half"):
        DiskRegion(-1.0, 2.0)
    with pytest.raises(ValueError, match="radius"):
        DiskRegion(-1.0, 0.0)
    with pytest.raises(ValueError, match="leak"):
        zhou_augmented_plant(0.0)
    with pytest.raises(ValueError, match="rows|columns"):
        PlantMatrices(np.eye(2), np.ones((3, 1)), np.ones((2, 1)), np.eye(2), np.eye(2))
    bad = GainPerturbation(np.ones((3, 1)), np.ones((1, 4)), PERT.Lb, PERT.Mb, PERT.Lc,
                           PERT.Mc, PERT.Ld, PERT.Md)
    with pytest.raises(ValueError, match="perturbation"):
        nonfragile_hinf_dof(zhou_augmented_plant(1.0), bad, None, REGION)
    with pytest.raises(ValueError, match="gamma"):
        nonfragile_hinf_dof(zhou_augmented_plant(1.0), PERT, -1.0, REGION)


def test_solver_warnings_are_recorded_in_the_status_not_printed():
    """The §5 LMIs make cvxpy warn "Solution may be inaccurate" (measured); the warning
    reaches neither the user's terminal nor a warnings filter, only the status."""
    import warnings

    from forcelab.studies.zhou.problem import zhou_augmented_plant
    from forcelab.synthesis import nonfragile_hinf_dof

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = nonfragile_hinf_dof(zhou_augmented_plant(1.0), section5_perturbation(),
                                  None, REGION, n_samples=50)
    assert res.status.startswith("optimal")
    assert "solver warnings: Solution may be inaccurate" in res.status
