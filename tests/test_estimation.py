"""The force-estimation benchmark (forcelab.app.estimation): its scores on synthetic
signals with known answers, the passive harness against the controllers' own estimates, and
the measured behaviour of the estimators (true f_contact, exact and realistic conditions)."""

import math

import numpy as np
import pytest

from forcelab.app import estimation as est
from forcelab.app.estimation import (ESTIMATORS, TASKS, bias, contact_onset,
                                            estimator_benchmark, impact_error, rms_error,
                                            score, unsupported, write_estimator_table,
                                            xcorr_delay)

DT = 1e-3


# ----------------------------------------------------------------- scoring functions
def _signal(n=3000, seed=3):
    """A band-limited random signal (so its autocorrelation has one sharp peak)."""
    rng = np.random.default_rng(seed)
    x = np.convolve(rng.normal(size=n + 50), np.ones(25) / 25, mode="same")[:n]
    return x + 2.0


@pytest.mark.parametrize("delay", [0, 1, 7, 40])
def test_a_delayed_copy_gives_its_delay(delay):
    truth = _signal()
    delayed = np.concatenate([np.full(delay, truth[0]), truth[:truth.size - delay]])
    assert xcorr_delay(delayed, truth, DT) == pytest.approx(delay * DT, abs=1e-15)
    # an estimate ahead of the truth gives a negative delay
    assert xcorr_delay(truth, delayed, DT) == pytest.approx(-delay * DT, abs=1e-15)


def test_delay_of_a_lagged_sine_and_of_a_scaled_offset_copy():
    t = np.arange(0, 10, DT)
    truth = 1 + np.sin(t)
    assert xcorr_delay(1 + np.sin(t - 0.025), truth, DT) == pytest.approx(0.025, abs=DT)
    # gain and offset do not move the correlation peak
    assert xcorr_delay(3.0 * truth + 5.0, truth, DT) == 0.0
    assert math.isnan(xcorr_delay(np.ones_like(t), truth, DT))     # nothing to correlate


def test_a_constant_offset_gives_its_bias_and_rms():
    truth = _signal()
    assert bias(truth + 0.3, truth) == pytest.approx(0.3)
    assert rms_error(truth + 0.3, truth) == pytest.approx(0.3)
    assert rms_error(truth, truth) == 0.0 and bias(truth, truth) == 0.0
    # zero-mean error: no bias, RMS of the error
    err = np.where(np.arange(truth.size) % 2, 0.2, -0.2)
    assert bias(truth + err, truth) == pytest.approx(0.0, abs=1e-12)
    assert rms_error(truth + err, truth) == pytest.approx(0.2)
    with pytest.raises(ValueError, match="same length"):
        rms_error(truth[:-1], truth)


def test_contact_onset_and_impact_window():
    t = np.arange(0, 2, DT)
    truth = np.where(t >= 0.5, 3.0, 0.0)
    onset = contact_onset(t, truth)
    assert onset == pytest.approx(0.5)
    # an error only inside [onset, onset + 0.2): the impact error sees all of it
    err = np.where((t >= 0.5) & (t < 0.7), 1.0, 0.0)
    assert impact_error(t, truth + err, truth, onset) == pytest.approx(1.0)
    s = score(t, truth + err, truth, DT)
    assert s["impact"] == pytest.approx(1.0) and s["after"] == 0.0
    assert s["rms"] == pytest.approx(math.sqrt(0.2 / 2.0))
    assert math.isnan(contact_onset(t, np.zeros_like(t)))
    assert math.isnan(score(t, np.full_like(t, np.nan), truth, DT)["rms"])


# ------------------------------------------------------------------------ the harness
@pytest.fixture(scope="module")
def wall_rows():
    """wall-slide, both conditions, the passive estimators: one 2 s run each."""
    return estimator_benchmark(tasks=["wall-slide"],
                               estimators=["wrist-ft", "momentum", "joint-torque-observer",
                                           "torsion"], duration=2.0)


def _row(rows, condition, name):
    (r,) = [r for r in rows if r.condition == condition and r.estimator == name]
    return r


def test_the_wrist_sensor_is_exact_in_the_exact_condition(wall_rows):
    r = _row(wall_rows, "exact", "wrist-ft")
    assert r.supported and r.route == "passive"
    assert r.rms_error_N == 0.0 and r.bias_N == 0.0 and r.delay_ms == 0.0
    # realistic: its 0.1 N bias and 0.05 N noise (RMS √(0.1² + 0.05²) = 0.112 N), no lag
    r = _row(wall_rows, "realistic", "wrist-ft")
    assert r.rms_error_N == pytest.approx(np.hypot(0.1, 0.05), rel=0.1) and r.delay_ms == 0.0
    assert abs(r.bias_N) == pytest.approx(0.1, rel=0.1)


def test_the_momentum_observer_converges_on_the_exact_model(wall_rows):
    r = _row(wall_rows, "exact", "momentum")
    # measured 0.0023 N after the impact window, 0.14 N in it, lag 2 ms at L = 400 /s
    assert r.rms_after_impact_N < 0.005
    assert r.impact_rms_N < 0.3
    assert 0.0 < r.delay_ms <= 5.0
    assert abs(r.bias_N) < 0.01


def test_realistic_is_worse_than_exact_for_the_model_based_observers(wall_rows):
    for name in ("momentum", "joint-torque-observer"):
        exact, real = _row(wall_rows, "exact", name), _row(wall_rows, "realistic", name)
        # measured (2 s): momentum 0.044 -> 0.30 N, joint-torque observer 0.16 -> 0.31 N
        assert real.rms_error_N > 1.5 * exact.rms_error_N, name
        assert real.rms_after_impact_N > 3 * exact.rms_after_impact_N, name
        # the 10 % mass error reads part of the gravity torque as contact force
        assert real.bias_N > 0.2, name


def test_unsupported_pairs_give_a_reason(wall_rows):
    r = _row(wall_rows, "exact", "torsion")
    assert not r.supported and "harmonic drive" in r.reason and math.isnan(r.rms_error_N)
    assert "rigid transmission" in unsupported("drive-plane", "momentum")
    assert "rigid transmission" in unsupported("drive-plane", "joint-torque-observer")
    assert "Paper A" in unsupported("drive-plane", "rbf-soft-sensor")
    assert "harmonic drives" in unsupported("wall-approach", "torsion-eq15-rbf")
    assert unsupported("wall-slide", "momentum") == ""
    assert unsupported("drive-plane", "torsion") == ""
    for task in TASKS:          # every pair is either scorable or says why not
        for name in ESTIMATORS:
            why = unsupported(task, name)
            assert why == "" or len(why) > 20


def test_the_passive_stream_is_the_controllers_own():
    """The harness feeds each estimator what the controller sees: the passive joint-torque
    observer reproduces the observer baseline's own f_est, and the passive torsion estimator
    the hybrid's (both bitwise), in both conditions."""
    for task, name in (("wall-slide", "joint-torque-observer"), ("drive-plane", "torsion")):
        t = TASKS[task]
        for cond in ("exact", "realistic"):
            res, err = est._scenario_run(t.scenario, t.overrides, cond, 0.3, 0,
                                         {name: ESTIMATORS[name]}, t.models)
            assert not err
            passive = res[f"diag/est_{name.replace('-', '_')}_0"]
            np.testing.assert_array_equal(passive, res.f_est[:, 0])


def test_results_are_deterministic_for_a_seed_and_tables_are_written(tmp_path):
    kw = dict(tasks=["wall-approach"], estimators=["wrist-ft", "momentum", "rbf-soft-sensor-taught",
                                                   "torsion"], conditions=("realistic",),
              duration=0.8)
    calls = []
    a = estimator_benchmark(**kw, progress=lambda k, n, label: calls.append((k, n)))
    b = estimator_benchmark(**kw)
    assert calls[-1][0] == calls[-1][1] == 2          # one passive run, one controller log
    for x, y in zip(a, b, strict=True):                # NaN == NaN for the unscored cells
        np.testing.assert_equal([getattr(x, c) for c in est.COLUMNS],
                                [getattr(y, c) for c in est.COLUMNS])
        if x.trace is not None:
            np.testing.assert_array_equal(x.trace[1], y.trace[1])
    c = estimator_benchmark(**kw, seed=1)             # another noise draw differs
    assert _row(c, "realistic", "wrist-ft").rms_error_N != _row(a, "realistic",
                                                                "wrist-ft").rms_error_N
    taught = _row(a, "realistic", "rbf-soft-sensor-taught")
    assert taught.route == "controller log" and "transition.method=method1-improved" in \
        taught.scenario
    paths = write_estimator_table(tmp_path, a)
    names = {p.name for p in paths}
    assert {"estimators.csv", "estimators.md", "estimation_wall-approach.png"} <= names
    md = (tmp_path / "estimators.md").read_text()
    assert "rms_error_N" in md and "delay_ms" in md and "harmonic drive" in md
    header, lines = est.summary_table(a, conditions=("realistic",))
    assert header[:4] == ["task", "estimator", "route", "realistic RMS [N]"]
    assert any(str(line[3]).startswith("n/a: needs a harmonic drive") for line in lines)


def test_bad_names_are_refused():
    with pytest.raises(ValueError, match="unknown estimator 'momentun'"):
        estimator_benchmark(estimators=["momentun"])
    with pytest.raises(ValueError, match="unknown estimation task"):
        estimator_benchmark(tasks=["wall"])
    with pytest.raises(ValueError, match="unknown condition"):
        estimator_benchmark(conditions=("mujoco",))
    with pytest.raises(ValueError, match="duration"):
        estimator_benchmark(duration=-1.0)
