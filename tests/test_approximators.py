"""Shared approximators: analytic RBF derivatives vs finite differences, fuzzy normalisation,
the gradient adaptive laws, and input validation."""

import numpy as np
import pytest

from forcelab.adaptive_laws import fuzzy_gradient_step, rbf_gradient_step
from forcelab.approximators import (APPENDIX_II_CENTRES, APPENDIX_II_SPREAD, FuzzyBasis,
                                    RBFBank, RBFNetwork)


@pytest.fixture
def net(rng):
    return RBFNetwork(3, 5, 2, centres=rng.uniform(-1, 1, (5, 3)),
                      widths=rng.uniform(0.5, 1.5, 5), weights=rng.normal(size=(5, 2)))


def test_rbf_dxi_dc_matches_finite_differences(net, rng):
    z = rng.uniform(-1, 1, 3)
    analytic = net.dbasis_dcentres(z)
    h = 1e-6
    for j in range(net.m):
        for i in range(net.n):
            c = net.centres.copy()
            c[j, i] += h
            up = np.exp(-np.sum((z - c[j]) ** 2) / net.widths[j] ** 2)
            c[j, i] -= 2 * h
            dn = np.exp(-np.sum((z - c[j]) ** 2) / net.widths[j] ** 2)
            assert analytic[j, i] == pytest.approx((up - dn) / (2 * h), abs=1e-8)


def test_rbf_dxi_db_matches_finite_differences(net, rng):
    z = rng.uniform(-1, 1, 3)
    analytic = net.dbasis_dwidths(z)
    h = 1e-6
    for j in range(net.m):
        b0 = net.widths.copy()
        net.widths = b0.copy()
        net.widths[j] += h
        up = net.basis(z)[j]
        net.widths[j] -= 2 * h
        dn = net.basis(z)[j]
        net.widths = b0
        assert analytic[j] == pytest.approx((up - dn) / (2 * h), abs=1e-8)


def test_rbf_basis_is_gaussian(net):
    z = np.array([0.1, -0.2, 0.3])
    expect = np.exp(-np.sum((z - net.centres) ** 2, axis=1) / net.widths**2)
    np.testing.assert_allclose(net.basis(z), expect)
    np.testing.assert_allclose(net(z), net.weights.T @ expect)


def test_rbf_gradient_step_descends_a_supervised_error(rng):
    """With e = ŷ − target, the Eq. (6)-form law is gradient descent on ½e² for W, c and b."""
    net = RBFNetwork(2, 5, 1, centres=rng.uniform(-1, 1, (5, 2)), widths=1.0,
                     weights=rng.normal(size=(5, 1)))
    z, target = np.array([0.3, -0.4]), 2.0
    e0 = abs(net(z)[0] - target)
    for _ in range(50):
        rbf_gradient_step(net, z, net(z) - target, 1e-2, eta_w=1.0, eta_c=1.0, eta_b=1.0)
    assert abs(net(z)[0] - target) < 0.5 * e0


def test_rbf_centre_and_width_laws_follow_output_gradient(rng):
    """One step of the c/b laws equals −η e ∂ŷ/∂c, −η e ∂ŷ/∂b (finite differences of ŷ)."""
    net = RBFNetwork(2, 4, 1, centres=rng.uniform(-1, 1, (4, 2)), widths=0.8,
                     weights=rng.normal(size=(4, 1)))
    z, e, dt, h = np.array([0.2, 0.1]), 0.7, 1e-3, 1e-6
    c0, b0 = net.centres.copy(), net.widths.copy()
    grad_c = np.zeros_like(c0)
    for j in range(4):
        for i in range(2):
            net.centres = c0.copy()
            net.centres[j, i] += h
            up = net(z)[0]
            net.centres[j, i] -= 2 * h
            grad_c[j, i] = (up - net(z)[0]) / (2 * h)
    net.centres = c0.copy()
    rbf_gradient_step(net, z, e, dt, eta_w=0.0 + 1e-300, eta_c=2.0, eta_b=0.0)
    np.testing.assert_allclose(net.centres - c0, -dt * 2.0 * e * grad_c, atol=1e-10)
    np.testing.assert_allclose(net.widths, b0)


def test_fuzzy_basis_is_normalised_and_positive(rng):
    fb = FuzzyBasis(3)
    assert fb.n_rules == 7**3
    for _ in range(20):
        xi = fb.basis(rng.uniform(-3, 3, 3))
        assert xi.sum() == pytest.approx(1.0, abs=1e-12)
        assert np.all(xi > 0)


def test_fuzzy_basis_matches_centre_average_formula():
    fb = FuzzyBasis(2)
    x = np.array([0.4, -1.1])
    c = np.array(APPENDIX_II_CENTRES)
    mu = [np.exp(-((xi - c) ** 2) / APPENDIX_II_SPREAD) for xi in x]
    w = np.array([a * b for a in mu[0] for b in mu[1]])
    np.testing.assert_allclose(fb.basis(x), w / w.sum(), rtol=1e-12)


def test_appendix_ii_defaults():
    np.testing.assert_allclose(APPENDIX_II_CENTRES, [-2, -4 / 3, -2 / 3, 0, 2 / 3, 4 / 3, 2])
    assert APPENDIX_II_SPREAD == 0.2831


def test_fuzzy_reproduces_a_constant_exactly():
    """Normalisation: θ = const·1 gives ŷ = const everywhere (partition of unity)."""
    fb = FuzzyBasis(2, theta0=np.full(49, 3.5))
    for x in ([0.0, 0.0], [1.9, -0.7], [5.0, -5.0]):
        assert fb(np.array(x))[0] == pytest.approx(3.5)


def test_fuzzy_gradient_step_sign():
    fb = FuzzyBasis(1)
    x = np.array([0.5])
    xi = fb.basis(x)
    fuzzy_gradient_step(fb, xi, 2.0, 0.1, eta=1.0, regressor=3.0)
    np.testing.assert_allclose(fb.theta[:, 0], -0.1 * 2.0 * 3.0 * xi)


@pytest.mark.parametrize("kwargs", [dict(n_inputs=0, n_hidden=5), dict(n_inputs=3, n_hidden=0),
                                    dict(n_inputs=3, n_hidden=5, centres=np.zeros((5, 2))),
                                    dict(n_inputs=3, n_hidden=5, widths=0.0),
                                    dict(n_inputs=3, n_hidden=5, weights=np.zeros((4, 1)))])
def test_rbf_rejects_bad_dimensions(kwargs):
    with pytest.raises(ValueError):
        RBFNetwork(**kwargs)


def test_wrong_input_dimension_is_rejected():
    with pytest.raises(ValueError, match="shape"):
        FuzzyBasis(3).memberships(np.zeros(2))
    with pytest.raises(ValueError):
        FuzzyBasis(0)
    with pytest.raises(ValueError):
        FuzzyBasis(2, spread=-1.0)


def _scalar_loop(sign: float, steps: int = 4000, dt: float = 1e-3):
    """``M ẍ = F − d`` with ``F = ĥ(|x|, s) − m s``, ``s = ẋ + λx``, law ``Ŵ̇ = sign·η s ξ``."""
    net = RBFNetwork(2, 5, 1, widths=1.0)
    M, d, m, lam, eta = 1.0, 5.0, 5.0, 5.0, 200.0
    x = v = 0.0
    for _ in range(steps):
        s = v + lam * x
        z = np.array([abs(x), s])
        F = net(z)[0] - m * s
        rbf_gradient_step(net, z, -sign * s, dt, eta, 0.5, 0.5)
        v += dt * (F - d) / M
        x += dt * v
        if abs(x) > 1e3:
            break
    return x, net(np.array([abs(x), v + lam * x]))[0]


def test_adaptive_law_sign_minus_eta_s_xi_is_the_stable_one():
    """Paper A, Eq. (6): the printed ``+η s ξ`` makes V̇ indefinite; ``−η s ξ`` learns the
    unknown force (ĥ → d) and drives the error to zero."""
    x, h = _scalar_loop(sign=-1.0)
    assert abs(x) < 2e-3 and h == pytest.approx(5.0, abs=0.1)
    x_plus, h_plus = _scalar_loop(sign=+1.0)
    assert abs(x_plus) > 100 * abs(x)


def _general_rbf_step(net, z, e, dt, eta_w, eta_c, eta_b, xi):
    """Eq. (6-a, c, d) as written: ``Ŵ̇ = −η_w ξ eᵀ``, ``ĉ̇_j = −η_c (Ŵe)_j ∂ξ_j/∂c_j``,
    ``b̂̇_j = −η_b (Ŵe)_j ∂ξ_j/∂b_j`` with the network's own derivatives."""
    e = np.atleast_1d(e)
    g = net.weights @ e
    net.integrate(dt, -eta_w * np.outer(xi, e),
                  -eta_c * g[:, None] * net.dbasis_dcentres(z, xi) if eta_c else None,
                  -eta_b * g * net.dbasis_dwidths(z, xi) if eta_b else None)


def _twin_networks(rng, n):
    """Two equal random 5-node networks of ``n`` inputs, their arguments, an input ``z``, a
    scalar ``e`` and Eq. (6)'s rates ``(η_w, η_c, η_b)`` (η_c, η_b zero or not)."""
    args = dict(centres=rng.normal(size=(5, n)), widths=rng.uniform(0.5, 2.0, 5),
                weights=rng.normal(size=(5, 1)))
    fast, slow = RBFNetwork(n, 5, 1, **args), RBFNetwork(n, 5, 1, **args)
    z, e = rng.normal(size=n), float(rng.normal())
    eta = (rng.uniform(1, 50), rng.choice([0.0, 0.5]), rng.choice([0.0, 0.7]))
    return fast, slow, args, z, e, eta


@pytest.mark.parametrize("n", [1, 2, 3])
def test_rbf_gradient_step_fast_scalar_form_is_bitwise_the_law_as_written(rng, n):
    for _ in range(50):
        fast, slow, args, z, e, eta = _twin_networks(rng, n)
        xi = fast.basis(z)
        rbf_gradient_step(fast, z, e, 1e-3, *eta, xi=xi)
        _general_rbf_step(slow, z, e, 1e-3, *eta, xi)
        for a, b in ((fast.weights, slow.weights), (fast.centres, slow.centres),
                     (fast.widths, slow.widths)):
            np.testing.assert_array_equal(a, b)
        assert not np.array_equal(fast.weights, args["weights"])    # the step moved them


def test_rbf_bank_matches_separate_networks(rng):
    nets = [RBFNetwork(2, 7, 1, centres=rng.normal(size=(7, 2)), widths=rng.uniform(0.5, 2, 7),
                       weights=rng.normal(size=(7, 1))) for _ in range(3)]
    bank = RBFBank(nets)
    Z = rng.normal(size=(3, 2))
    xi = bank.basis(Z)
    for i, net in enumerate(nets):
        np.testing.assert_allclose(xi[i], net.basis(Z[i]), rtol=1e-14, atol=0)
        np.testing.assert_allclose(bank.outputs(xi)[i], net(Z[i]), rtol=1e-12, atol=1e-15)
    dW = rng.normal(size=(3, 7))
    bank.integrate(1e-2, dW)
    for i, net in enumerate(nets):
        net.integrate(1e-2, d_weights=dW[i])
        np.testing.assert_array_equal(bank.weights[i], net.weights)
    bank.reset()
    np.testing.assert_array_equal(bank.weights[1], nets[1]._init[2])
    with pytest.raises(ValueError, match="share"):
        RBFBank([nets[0], RBFNetwork(3, 7, 1)])


# ------------------------------------------------- the compiled forms against the numpy ones
@pytest.mark.parametrize("n, m", [(1, 3), (2, 5), (3, 5), (3, 9)])
def test_rbf_evaluate_matches_basis_and_output(rng, n, m):
    """``evaluate`` (one compiled call) = ``basis`` and ``Wᵀξ`` (numpy), 1e-12 relative."""
    for _ in range(50):
        net = RBFNetwork(n, m, 1, centres=rng.normal(size=(m, n)),
                         widths=rng.uniform(0.3, 2.0, m), weights=rng.normal(size=(m, 1)))
        z = rng.normal(size=n)
        y = net.evaluate(z)
        assert isinstance(y, float)
        np.testing.assert_allclose(net.xi, net.basis(z), rtol=1e-12, atol=0)
        assert y == pytest.approx(float(net(z)[0]), rel=1e-12, abs=1e-300)
        xi = np.empty(m)
        assert net.evaluate(z, xi) == y and np.array_equal(xi, net.xi)
    with pytest.raises(ValueError, match="shape"):
        net.evaluate(np.zeros(n + 1))


@pytest.mark.parametrize("n", [1, 2, 3])
def test_rbf_gradient_step_forming_xi_matches_the_numpy_law(rng, n):
    """``xi=None``: the kernel forms ξ (Appendix I), returns ``Ŵᵀξ`` before the step and steps
    W, c, b as Eq. (6) written in numpy, 1e-12 relative."""
    for _ in range(50):
        fast, slow, args, z, e, eta = _twin_networks(rng, n)
        y_before = float(slow(z)[0])
        y = rbf_gradient_step(fast, z, e, 1e-2, *eta)
        assert y == pytest.approx(y_before, rel=1e-12)
        np.testing.assert_allclose(fast.xi, slow.basis(z), rtol=1e-12, atol=0)
        _general_rbf_step(slow, z, e, 1e-2, *eta, slow.basis(z))
        for a, b in ((fast.weights, slow.weights), (fast.centres, slow.centres),
                     (fast.widths, slow.widths)):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-300)
        assert not np.allclose(fast.weights, args["weights"], rtol=1e-6, atol=0)


def test_rbf_gradient_step_keeps_the_width_floor():
    """Eq. (6-d)'s Euler step keeps ``b_j ≥ MIN_WIDTH`` in the compiled form as in numpy."""
    from forcelab.approximators.rbf import MIN_WIDTH
    net = RBFNetwork(2, 3, 1, centres=np.full((3, 2), 0.5), widths=0.01,
                     weights=np.ones((3, 1)))
    rbf_gradient_step(net, np.array([0.5, 0.52]), 1.0, 1.0, 1.0, 0.0, 1e6)
    np.testing.assert_array_equal(net.widths, MIN_WIDTH)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_fuzzy_compiled_basis_matches_numpy(rng, n):
    """``basis``/``evaluate``/``output`` (compiled) = the numpy formula (memberships,
    per-input normalisation, kron), inputs inside and outside the centres, 1e-12 relative."""
    from forcelab.approximators.fuzzy import basis_numpy
    fb = FuzzyBasis(n, theta0=rng.normal(size=7**n))
    for _ in range(50):
        x = rng.uniform(-3.0, 3.0, n)
        ref = basis_numpy(fb, x)
        np.testing.assert_allclose(fb.basis(x), ref, rtol=1e-12, atol=0)
        y = fb.evaluate(x)
        np.testing.assert_allclose(fb.xi, ref, rtol=1e-12, atol=0)
        assert y == pytest.approx(float(fb.theta[:, 0] @ ref), rel=1e-12, abs=1e-14)
        assert fb.output(fb.xi) == pytest.approx(y, rel=1e-12, abs=1e-14)
    with pytest.raises(ValueError, match="shape"):
        fb.basis(np.zeros(n + 1))
    with pytest.raises(ValueError, match="shape"):
        fb.evaluate(np.zeros(n + 1))


def test_fuzzy_gradient_step_compiled_is_bitwise_the_numpy_step(rng):
    """Eq. (13)'s compiled step ``θ += dt (c ξ)`` is the numpy ``integrate`` bitwise."""
    fast, slow = FuzzyBasis(2, theta0=rng.normal(size=49)), FuzzyBasis(2, theta0=rng.normal(size=49))
    slow.theta = fast.theta.copy()
    for _ in range(20):
        xi = fast.basis(rng.uniform(-2, 2, 2))
        e, r, eta = rng.normal(), rng.normal(), rng.uniform(1, 400)
        fuzzy_gradient_step(fast, xi, e, 1e-3, eta, r)
        slow.integrate(1e-3, (-eta * e * r) * xi)
    np.testing.assert_array_equal(fast.theta, slow.theta)
    assert not np.array_equal(fast.theta, fast._theta0)


def test_compiled_forms_propagate_nan_as_numpy_does():
    """A NaN input gives a NaN basis and NaN parameters in the kernels as in numpy (the
    clip and the width floor do not hide it)."""
    fb = FuzzyBasis(2)
    assert np.all(np.isnan(fb.basis(np.array([np.nan, 0.1]))))
    from forcelab.approximators.fuzzy import basis_numpy
    assert np.all(np.isnan(basis_numpy(fb, np.array([np.nan, 0.1]))))
    net = RBFNetwork(2, 3, 1, weights=np.ones((3, 1)))
    assert np.isnan(net.evaluate(np.array([np.nan, 0.0])))
    rbf_gradient_step(net, np.array([0.1, 0.2]), float("nan"), 1e-3, 1.0, 0.5, 0.5)
    assert np.all(np.isnan(net.widths)) and np.all(np.isnan(net.weights))
