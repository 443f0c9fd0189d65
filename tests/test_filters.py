"""Shared filters and robust terms: exactness, frequency response, bad input."""

import numpy as np
import pytest

from forcelab.filters import FirstOrderLag, Integrator, SecondOrderHighPass
from forcelab.robust_terms import sat, sign, switch


def test_first_order_lag_is_exact_under_zero_order_hold():
    lag = FirstOrderLag(5.0, 1)
    for _ in range(10):
        lag.step(np.array([2.0]), 0.01)
    assert lag.y[0] == pytest.approx(2.0 * (1 - np.exp(-5.0 * 0.1)), rel=1e-12)
    coarse = FirstOrderLag(5.0, 1)
    coarse.step(np.array([2.0]), 0.1)  # one long step gives the same value
    assert coarse.y[0] == pytest.approx(lag.y[0], rel=1e-12)
    with pytest.raises(ValueError, match="bandwidth must be > 0"):
        FirstOrderLag(0.0, 1)


def test_integrator_clamps():
    it = Integrator(2, limit=1.0)
    for _ in range(100):
        it.step([1.0, -0.001], 0.1)
    np.testing.assert_allclose(it.y, [1.0, -0.01])


def test_second_order_high_pass_rejects_dc_and_passes_fast_signals():
    dt, fc = 0.01, 1.0
    hp = SecondOrderHighPass(fc, dt, 1)
    t = np.arange(0, 20, dt)
    def gain(f):
        hp.reset()
        y = np.array([hp.step(np.array([np.sin(2 * np.pi * f * tk) + 3.0]))[0] for tk in t])
        return np.abs(y[t > 10]).max()
    assert gain(0.05) < 0.01          # 1/20 of the cutoff: -52 dB ideal
    assert gain(fc) == pytest.approx(1 / np.sqrt(2), rel=0.03)  # Butterworth: -3 dB at fc
    assert gain(10.0) == pytest.approx(1.0, rel=0.02)
    with pytest.raises(ValueError, match="Nyquist"):
        SecondOrderHighPass(60.0, dt, 1)


def test_robust_terms():
    x = np.array([-2.0, -0.01, 0.0, 0.01, 2.0])
    np.testing.assert_array_equal(sign(x), [-1, -1, 0, 1, 1])
    np.testing.assert_allclose(sat(x, 0.1), [-1, -0.1, 0, 0.1, 1])
    np.testing.assert_array_equal(switch(x, 0.0), sign(x))
    np.testing.assert_allclose(switch(x, 0.1), sat(x, 0.1))


@pytest.mark.parametrize("eps", [0.0, 0.1])
def test_switch_of_a_float_is_the_array_form(eps):
    """The float path of ``switch`` = the numpy one, value for value (NaN and ±0 included)."""
    xs = [-2.0, -0.1, -0.05, -0.0, 0.0, 1e-300, 0.05, 0.1, 2.0, float("inf"), float("nan")]
    for x in xs:
        got, want = switch(x, eps), (sign if eps == 0.0 else lambda v: sat(v, eps))(np.array([x]))[0]
        assert type(got) is float
        assert (np.isnan(got) and np.isnan(want)) or got == want, (x, got, want)


@pytest.mark.parametrize("limit", [None, 0.05])
def test_scalar_steps_are_bitwise_the_array_steps(limit):
    """``step_scalar`` (floats, one channel) = ``step`` on a 1-vector, bitwise, the clamp and
    a change of period included; NaN propagates through the clamp as through ``clip``."""
    rng = np.random.default_rng(5)
    lag_f, lag_a = FirstOrderLag(37.0, 1), FirstOrderLag(37.0, 1)
    int_f, int_a = Integrator(1, limit), Integrator(1, limit)
    for k in range(200):
        u, dt = float(rng.normal() * 10), (1e-3 if k < 100 else 2.5e-3)
        assert lag_f.step_scalar(u, dt) == lag_a.step(np.array([u]), dt)[0]
        assert int_f.step_scalar(u, dt) == int_a.step(u, dt)[0]
        np.testing.assert_array_equal(lag_f.y, lag_a.y)
        np.testing.assert_array_equal(int_f.y, int_a.y)
    if limit is not None:
        assert abs(int_f.y[0]) <= limit and int_f.clamped[0] == int_a.clamped[0]
    assert np.isnan(int_f.step_scalar(float("nan"), 1e-3))
    assert np.isnan(int_a.step(float("nan"), 1e-3)[0])
