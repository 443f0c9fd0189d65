"""Paper D components: regressor, human arm, observers, reference shaping, Bézier fit."""

import dataclasses

import numpy as np
import pytest

from forcelab import robots
from forcelab.config import flatten
from forcelab.controllers.adaptive_admittance import AdaptiveAdmittance, AdmittanceGains, Dither
from forcelab.environments import HumanArm, SmoothStep, Subject, subjects
from forcelab.estimators import DisturbanceObserver, StiffnessObserver
from forcelab.references import BezierFit, ReferenceAdaptation
from forcelab.references.bezier import bezier_coefficients, bspline_control_points, evaluate
from forcelab.robots.regressors import planar_2r_parameters, planar_2r_regressor


@pytest.mark.parametrize("inertia", [None, (0.3, 0.2)])
def test_regressor_matches_robot_model(inertia):
    robot = robots.get("exoskeleton-2dof", inertia=inertia)
    W = planar_2r_parameters(robot)
    rng = np.random.default_rng(7)
    for _ in range(20):
        q, v, a1, a1d = (rng.uniform(-2.5, 2.5, 2) for _ in range(4))
        rhs = robot.mass_matrix(q) @ a1d + robot.coriolis_matrix(q, v) @ a1 + robot.gravity(q)
        np.testing.assert_allclose(planar_2r_regressor(q, v, a1, a1d) @ W, rhs, atol=1e-10)
    # the identified parameters are the physical ones: a4 = g (m1 lc1 + m2 l1)
    assert W[3] == pytest.approx(9.81 * (3.0 * 0.15 + 2.0 * 0.30), rel=1e-9)


def test_human_arm_force_sign_and_schedule():
    robot = robots.get("exoskeleton-2dof")
    x_h = np.array([0.1, -0.4])
    arm = HumanArm(lambda t: (x_h, np.zeros(2)), SmoothStep(300.0, 500.0, 1.0, 2.0), 10.0)
    x = x_h + np.array([0.01, 0.0])
    # the robot displaced +x from the intention pushes ON the human along +x
    np.testing.assert_allclose(arm.force(0.0, x, np.zeros(2)), [3.0, 0.0])
    assert arm.stiffness_at(0.5) == 300.0 and arm.stiffness_at(3.5) == 500.0
    assert 300.0 < arm.stiffness_at(2.0) < 500.0
    arm.check(robot)


def test_subjects_distinct_and_in_cited_ranges():
    subs = subjects()
    assert [s.age for s in subs] == [24, 23, 22]
    assert [s.mass for s in subs] == [54.5, 56.5, 62.1]
    assert len({(s.stiffness, s.damping, s.period) for s in subs}) == 3
    for s in subs:
        assert 100.0 <= s.stiffness < s.stiffness_braced <= 1000.0
        assert 5.0 <= s.damping <= 30.0
        k = s.stiffness_schedule()
        assert k.value(0.0) == s.stiffness
        assert k.value(0.5 * (s.t_stiffen + s.t_relax) + 1.0) == pytest.approx(s.stiffness_braced)
        assert k.value(s.t_relax + 3.0) == pytest.approx(s.stiffness)


def test_negative_subject_stiffness_is_refused():
    s = subjects()[0]
    with pytest.raises(ValueError, match="stiffness"):
        Subject("bad", 30, 60.0, -5.0, 400.0, 10.0, 20.0, 8.0, (0.4, 0.4), (0, 0), 8.0,
                (0, 0), 5.0)
    with pytest.raises(ValueError, match="stiffness"):
        HumanArm(s.arm(robots.get("exoskeleton-2dof"), (-1.2, 0.9)).intention, -200.0, 5.0)
    with pytest.raises(ValueError, match="stay > 0"):
        HumanArm(lambda t: (np.zeros(2), np.zeros(2)), SmoothStep(300.0, -100.0, 1.0), 5.0)


def _excite(observer, K_of_t, D, n=1500, dt=0.04, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    w1, w2 = 2 * np.pi * 0.7, 2 * np.pi * 1.1
    y = np.c_[0.02 * np.sin(w1 * t), 0.015 * np.sin(w2 * t + 1.0)]
    yd = np.c_[0.02 * w1 * np.cos(w1 * t), 0.015 * w2 * np.cos(w2 * t + 1.0)]
    out = np.empty(n)
    for k in range(n):
        f = K_of_t(t[k]) * y[k] + D * yd[k] + noise * rng.standard_normal(2)
        out[k] = observer.update(y[k], f, yd[k])
    return t, out


def test_stiffness_observer_converges_and_tracks_a_change():
    obs = StiffnessObserver(alpha=20.0, dt=0.04, size=2, sigma0=800.0, damping=10.0)
    K = SmoothStep(300.0, 500.0, 30.0, 2.0)
    t, s = _excite(obs, K.value, 10.0, noise=0.2)
    assert abs(np.mean(s[(t > 24) & (t < 30)]) - 300.0) < 0.002 * 300.0   # measured 0.05 %
    assert abs(np.mean(s[t > 50]) - 500.0) < 0.012 * 500.0                # measured 0.53 %


def test_stiffness_observer_sgn_zero_and_bounds():
    obs = StiffnessObserver(alpha=20.0, dt=0.04, size=2, sigma0=300.0)
    for _ in range(5):                       # no motion: sgn(0) = 0, no update (Eq. 12)
        assert obs.update(np.zeros(2), np.array([5.0, 1.0])) == 300.0
    for bad in (dict(alpha=0.0), dict(sigma0=-1.0), dict(damping=-1.0), dict(highpass_hz=30.0)):
        kw = dict(alpha=1.0, dt=0.04, size=2, sigma0=300.0) | bad
        with pytest.raises(ValueError):
            StiffnessObserver(**kw)


def test_disturbance_observer_recovers_disturbance_with_unit_inertia():
    """Eq. (28) with M = I, no C, G: q̈ = τ + τ_e − f_dis gives f̂ → f_dis (our sign reading)."""
    zero_Y = lambda q, v, z, zd, out: np.zeros((2, 5))
    dt = 0.04
    dob = DisturbanceObserver(zero_Y, 5, 2, (1.2, 1.8), 0.04, 0.1, dt)
    d = np.array([1.5, -0.7])
    q, v = np.zeros(2), np.zeros(2)
    for k in range(400):
        f_hat = dob.estimate(v)
        tau = -5.0 * q - 3.0 * v + np.array([np.sin(0.5 * k * dt), 0.3])
        tau_e = np.array([0.2, -0.1])
        dob.advance(q, v, tau, tau_e)
        for _ in range(40):                  # the "plant", held command
            a = tau + tau_e - d
            q, v = q + dt / 40 * v, v + dt / 40 * a
    np.testing.assert_allclose(f_hat, d, atol=2e-3)         # measured 9.4e-4, 3e-13


def _static_dob(W0=None, leak=False, steps=2500):
    """The DOB on the real arm held still by τ = G + f_dis − τ_e (exact: q̈ = 0, q̇ = 0)."""
    robot = robots.get("exoskeleton-2dof", inertia=(0.3, 0.2))
    dob = DisturbanceObserver(planar_2r_regressor, 5, 2, (1.2, 1.8), 0.04, 0.1, 0.04,
                              W0=W0, leak_to_prior=leak)
    q, v, d, tau_e = np.array([-1.2, 0.9]), np.zeros(2), np.array([0.5, -0.3]), np.array([0.4, 0.1])
    G = robot.gravity(q)
    f_hats = []
    for _ in range(steps):
        f_hats.append(dob.estimate(v).copy())
        dob.advance(q, v, G + d - tau_e, tau_e)
    return robot, dob, np.array(f_hats), G + d, q, v


def test_law_30_drains_gravity_out_of_f_hat():
    """The measured cause of the published tracking drift: f̂ first carries G + f_dis, then law
    (30) moves the gravity into Ŵ_d (unused by Eq. 27). f̂ + Y Ŵ_d, which the improved
    variant puts in τ, stays the whole G + f_dis."""
    _, dob, f_hats, total, q, v = _static_dob()
    peak = np.max(np.abs(f_hats), axis=0)
    np.testing.assert_allclose(peak, np.abs(total), rtol=0.12)  # f̂ first holds G + f_dis
    assert np.all(np.abs(f_hats[-1]) < 0.2 * peak)              # drained by t = 100 s
    np.testing.assert_allclose(f_hats[-1] + dob.model_torque(q, v), total, atol=5e-3)
    # measured: peak 0.91, 0.94 of |G + f_dis|; last 0.10, 0.12 of peak; sum off by 2.6e-3


def test_nominal_start_puts_the_model_in_the_dob_parameters():
    """Ŵ_d(0) = nominal parameters: Y Ŵ_d = G from the first tick, and f̂ never holds more
    than f_dis (law 30 absorbs even that here: at a fixed q, Y's gravity columns can
    represent any constant)."""
    robot = robots.get("exoskeleton-2dof", inertia=(0.3, 0.2))
    W0 = np.tile(planar_2r_parameters(robot), (2, 1))
    d = np.array([0.5, -0.3])
    np.testing.assert_allclose(DisturbanceObserver(planar_2r_regressor, 5, 2, 1.2, 0.04, 0.1,
                                                   0.04, W0=W0).model_torque(
        np.array([-1.2, 0.9]), np.zeros(2)), robot.gravity(np.array([-1.2, 0.9])), atol=1e-9)
    _, dob, f_hats, total, q, v = _static_dob(W0=W0, leak=True)
    np.testing.assert_allclose(dob.model_torque(q, v) + f_hats[-1], total, atol=4e-4)
    assert np.all(np.max(np.abs(f_hats), axis=0) < np.abs(d))   # never carries G
    # measured: sum off by 1.8e-4; max |f̂| 0.46, 0.28 N m against |f_dis| 0.5, 0.3


def test_second_order_highpass_is_a_shared_filter():
    import forcelab.estimators as est
    from forcelab.filters import SecondOrderHighPass

    assert est.SecondOrderHighPass is SecondOrderHighPass
    dt, hp = 0.04, SecondOrderHighPass(1.0, 0.04, 1)
    t = np.arange(0, 20, dt)
    u = 3.0 + np.sin(2 * np.pi * 5.0 * t)                 # DC + 5 Hz
    y = np.array([hp.step(np.array([ui]))[0] for ui in u])
    assert abs(np.mean(y[-100:])) < 1e-9                   # DC removed (measured 3e-16)
    assert abs(np.std(y[-100:]) * np.sqrt(2) - 1.0) < 1e-3  # 5 Hz passes (measured 0.9995)
    with pytest.raises(ValueError, match="Nyquist"):
        SecondOrderHighPass(13.0, 0.04, 1)


def test_reference_adaptation_realises_the_static_admittance():
    """With perfect tracking and a constant torque, x_r → x_d + K_F F / K_P (Eqs. 13–18)."""
    ad = ReferenceAdaptation(2, 0.04, 0.02, bound=2.0)
    x_d = np.array([-1.2, 0.9])
    ad.reset(x_d)
    F, K_P = np.array([4.0, -2.0]), np.array([80.0, 40.0])
    for _ in range(2000):
        x = ad.x_r.copy()
        ad.update(x, np.zeros(2), x_d, np.zeros(2), F, K_P)
    np.testing.assert_allclose(ad.x_r - x_d, F / K_P, rtol=1e-9)   # measured 1e-14
    G, L, KD = ReferenceAdaptation.split(K_P)
    np.testing.assert_allclose(G * L, K_P)
    np.testing.assert_allclose(KD, np.sqrt(2.0) * np.sqrt(K_P))


def test_reference_adaptation_respects_assumption_1():
    ad = ReferenceAdaptation(2, 0.04, 0.02, bound=(1.5, 1.5))
    ad.reset(np.array([1.4, 0.0]))
    for _ in range(500):
        ad.update(ad.x_r, np.zeros(2), np.array([1.4, 0.0]), np.zeros(2),
                  np.array([500.0, 0.0]), np.array([10.0, 10.0]))
        assert np.all(np.abs(ad.x_r) <= 1.5)
    assert ad.x_r[0] == 1.5                  # the force does push it onto the bound


def test_bezier_eq22_and_c2_continuity():
    rng = np.random.default_rng(3)
    P = rng.normal(size=(8, 2))
    dt = 0.04
    for k in range(1, 4):                    # consecutive segments join with C²
        a = bezier_coefficients(bspline_control_points(P[k - 1:k + 3]))
        b = bezier_coefficients(bspline_control_points(P[k:k + 4]))
        for ea, eb in zip(evaluate(a, 1.0, dt), evaluate(b, 0.0, dt)):
            np.testing.assert_allclose(ea, eb, atol=1e-9)
    A = bspline_control_points(P[:4])
    a = bezier_coefficients(A)
    for u in (0.0, 0.3, 0.8, 1.0):           # power basis of Eq. (22) = Bernstein form
        bern = (A[0] * (1 - u) ** 3 + 3 * A[1] * u * (1 - u) ** 2 + 3 * A[2] * u ** 2 * (1 - u)
                + A[3] * u ** 3)
        np.testing.assert_allclose(evaluate(a, u, dt)[0], bern, atol=1e-12)


def test_bezier_fit_exact_derivatives_of_a_quadratic():
    dt = 0.04
    p = lambda t: np.array([1.0 + 2.0 * t - 3.0 * t * t, 0.5 * t * t])
    fit = BezierFit(2, dt)
    fit.reset(p(-dt), p(0.0))
    for k in range(10):
        _, xd, xdd = fit.push(p((k + 1) * dt))
        t = k * dt
        np.testing.assert_allclose(xd, [2.0 - 6.0 * t, t], atol=1e-10)
        np.testing.assert_allclose(xdd, [-6.0, 1.0], atol=1e-9)


def _controller(robot=None, **kw):
    robot = robots.get("exoskeleton-2dof", inertia=(0.3, 0.2)) if robot is None else robot
    return AdaptiveAdmittance(robot, dataclasses.replace(AdmittanceGains(sigma0=500.0), **kw))


@pytest.mark.parametrize("bad", [dict(K1=(0.0, 30.6)), dict(K2=(3.3, -2.1)), dict(Kd=0.0),
                                 dict(gamma=0.0), dict(theta_d=-0.1), dict(learning_gain=0.0),
                                 dict(alpha=-1.0), dict(k_d=(2.0, 1.9)), dict(sigma0=2e4),
                                 dict(probe_amplitude=-0.01), dict(highpass_hz=-1.0),
                                 dict(probe_amplitude=0.01, probe_frequencies=(2.3, 0.0))])
def test_controller_rejects_bad_gains(bad):
    with pytest.raises(ValueError):
        _controller(**bad)


def test_controller_period_is_given_to_reset():
    """The contract: one gains dataclass, no dt at construction; reset(dt) sets up every
    period-dependent part (and refuses a bad period, or a cutoff above its Nyquist)."""
    ctrl = _controller(highpass_hz=1.0, probe_amplitude=0.015, probe_frequencies=(2.3, 2.9))
    assert ctrl.dt is None and ctrl.dob.dt is None and ctrl.observer.dt is None
    assert isinstance(ctrl.probe, Dither)
    ctrl.reset(0.04)
    assert ctrl.dt == ctrl.dob.dt == ctrl.observer.dt == ctrl.adaptation.dt == ctrl.bezier.dt
    np.testing.assert_allclose(ctrl.dob._a, np.exp(-np.array([1.2, 1.8]) * 0.04))
    ctrl.reset(0.01)                                   # a new run at another period
    assert ctrl.observer.dt == ctrl.bezier.dt == 0.01
    np.testing.assert_allclose(ctrl.dob._a, np.exp(-np.array([1.2, 1.8]) * 0.01))
    with pytest.raises(ValueError, match="period"):
        ctrl.reset(0.0)
    with pytest.raises(ValueError, match="Nyquist"):
        _controller(highpass_hz=13.0).reset(0.04)
    _controller(highpass_hz=13.0).reset(0.02)


def test_controller_runs_the_same_after_reset():
    """Two runs from reset(dt) give the same commands (all state re-initialised)."""
    from forcelab.signals import Measurement, Reference

    ctrl = _controller(probe_amplitude=0.015, highpass_hz=1.0, dob_parameters_in_tau=True,
                       dob_nominal_init=True)
    q0 = np.array([-1.2, 0.9])

    def run():
        ctrl.reset(0.04)
        out = []
        for k in range(20):
            t = 0.04 * k
            q = q0 + 0.01 * np.sin([t, 2 * t])
            meas = Measurement(t=t, q=q, v=np.array([0.01, 0.02]) * np.cos([t, 2 * t]),
                               tau_joint=np.zeros(2), f=np.array([1.0, -0.5]) * (1 + t),
                               aux=np.zeros(2))
            ref = Reference(q=q0, qd=np.zeros(2), qdd=np.zeros(2))
            out.append(ctrl.step(t, meas, ref))
        return np.array(out)

    np.testing.assert_array_equal(run(), run())


def test_gains_are_the_controller_section():
    from forcelab.studies.huang import scenarios

    cfg = scenarios.HuangConfig()
    assert type(cfg.controller) is AdmittanceGains
    assert scenarios.AdmittanceGains is AdmittanceGains
    keys = {p.key for p in flatten(cfg) if p.key.startswith("controller.")}
    assert keys == {f"controller.{f.name}" for f in dataclasses.fields(AdmittanceGains)}
    assert all(p.doc for p in flatten(cfg.controller))


def test_dither_values_and_derivatives():
    d = Dither(0.015, (2.3, 2.9))
    t, h = 0.37, 1e-6
    p, pd, pdd = d(t)
    np.testing.assert_allclose(p, 0.015 * np.sin(2 * np.pi * np.array([2.3, 2.9]) * t))
    np.testing.assert_allclose(pd, (d(t + h)[0] - d(t - h)[0]) / (2 * h), rtol=1e-6)
    np.testing.assert_allclose(pdd, (d(t + h)[1] - d(t - h)[1]) / (2 * h), rtol=1e-6)


def test_nominal_dob_start_needs_it_in_tau():
    with pytest.raises(ValueError, match="dob_parameters_in_tau"):
        _controller(dob_nominal_init=True)
    _controller(dob_nominal_init=True, dob_parameters_in_tau=True)


def test_controller_rejects_other_arms():
    with pytest.raises(ValueError, match="2-joint"):
        _controller(robot=robots.get("reconfigurable-3dof"))


def test_signal_samples_are_their_scalar_values_bit_for_bit():
    """``Signal.sample`` (the compiled plant's human rows at every RK4 stage time at once)
    gives each time the floats of ``value`` and ``d1``, the signs of zeros included: the
    subjects' stiffness schedules and intentions (sums of smooth steps and sines), a ramp
    and the base class's loop (a signal that does not override it)."""
    from forcelab.references.signals import Constant, Ramp, Signal, Sine

    class Square(Signal):                       # the base class's sample: a loop
        def value(self, t):
            return t * t

        def d1(self, t):
            return 2.0 * t

    rng = np.random.default_rng(3)
    times = np.concatenate([rng.uniform(0.0, 40.0, 2000), [0.0, 9.0, 11.0, 14.0, 24.0, 26.0]])
    signals = [Sine(0.3, -2.0, 7.0, 1.0), Constant(-0.0), Ramp(0.1, 0.5), Square(),
               SmoothStep(1.0, 2.0), SmoothStep(-1.0, 1.0, 3.0, 0.5) + Sine(0.0, 1.0, 2.0)]
    for s in subjects():
        signals += [s.stiffness_schedule(), *s.intention_signals([0.1, -0.2])]
    for sig in signals:
        value, d1 = sig.sample(times)
        want_v = np.array([sig.value(t) for t in times])
        want_d = np.array([sig.d1(t) for t in times])
        for got, want in ((value, want_v), (d1, want_d)):
            assert np.array_equal(got, want), sig
            assert np.array_equal(np.signbit(got), np.signbit(want)), sig


def test_a_prepared_human_gives_the_forces_it_computes_itself():
    """``HumanArm.prepare(times)`` (the MuJoCo plant's physics steps of a tick, told at once)
    changes no force: at each prepared time, and at a time it was not told, ``force`` gives
    the floats of a human that was never prepared."""
    robot = robots.get("exoskeleton-2dof")
    s = subjects()[0]
    told, fresh = s.arm(robot.copy(), [0.3, 0.6]), s.arm(robot.copy(), [0.3, 0.6])
    times, t = [], 13.9                       # across the bracing ramp
    for _ in range(40):
        times.append(t)
        t += 2.5e-4
    told.prepare(times)
    x, xd = np.array([0.5, 0.4]), np.array([0.1, -0.2])
    for t in [*times, 20.0]:
        assert np.array_equal(told.force(t, x, xd), fresh.force(t, x, xd))
