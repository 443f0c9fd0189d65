"""Paper C: robust hybrid motion/force control (`robust-hybrid-motion-force.txt`).

Every error below is computed from the plant's TRUE tip position and contact force, in the
compliance frame (``HybridTask.errors``), never from the controller's own signals.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import forcelab
from forcelab import robots
from forcelab.controllers import RobustHybridMotionForce
from forcelab.controllers.robust_hybrid import (
    REFERENCE_FIELDS,
    ComplianceFrame,
    HybridTask,
    PointMass2LinkRegressor,
    RobustHybridGains,
    cartesian_terms,
)
from forcelab.environments.base import CompliantEnvironment
from forcelab.metrics import roughness
from forcelab.plants import ModelPlant
from forcelab.references import Cosine, Sine
from forcelab.signals import Measurement, Reference
from forcelab.studies.robust_hybrid.report import (
    PAPER_BOUND_F,
    PAPER_BOUND_X,
    compliance_errors,
    run_metrics,
)
from forcelab.studies.robust_hybrid.scenarios import RobustHybridConfig, make_controller

SHORT = {"sim.duration": 8.0}        # transient (2 s) + two reference periods
THETA_PAPER = np.array([4.0, 0.004, 2.0, 0.002])


def _task(angle=0.0):
    return HybridTask(ComplianceFrame(angle), [0.0, Cosine(0.5, 0.2, math.pi / 2)],
                      [Cosine(1.0, 0.5, math.pi / 2), 0.0], [0.0, 1.0], surface=[1.0, 0.0],
                      stiffness=1000.0)


def _controller(frame=None, selection=(0.0, 1.0), **gains):
    """The §V controller (sat, ε = 0.05) with some gains replaced."""
    return RobustHybridMotionForce(PointMass2LinkRegressor(),
                                   dataclasses.replace(RobustHybridGains(), **gains),
                                   frame=frame or ComplianceFrame(0.0), selection=selection)


# ----------------------------------------------------------------------------- regressor
@pytest.mark.parametrize("angle", [0.0, Sine(0.3, 0.4, 1.3)])
def test_regressor_reproduces_cartesian_dynamics_for_true_theta(angle):
    """f(·)θ = H u + C v + G (Eq. 4.12) at random states, H, C, G from Pinocchio."""
    rng = np.random.default_rng(3)
    masses, ke = (4.0, 2.0), 1000.0
    robot = robots.get("vertical-2link-point-mass", masses=masses)
    task = _task(angle)
    ctrl = _controller(task.frame)
    reg = ctrl.regressor
    theta = np.array([masses[0], masses[0] / ke, masses[1], masses[1] / ke])
    for _ in range(20):
        q = np.array([rng.uniform(-np.pi, np.pi), rng.uniform(0.3, 2.8) * rng.choice([-1, 1])])
        qd = rng.normal(size=2)
        for z in (ctrl._zm, ctrl._z0, ctrl._z1):
            z.y = rng.normal(size=2)
        x, J = robot.fk(q), robot.jacobian(q)
        F = rng.normal(size=2) * 3
        t = rng.uniform(0, 10)
        u0, u1, v0, v1, _ = ctrl.regressor_signals(t, x, J @ qd, F, task(t))
        f = ctrl.regressor_matrix(reg.terms(q, qd), u0, u1, v0, v1)
        H, Cx, Gx = cartesian_terms(robot.mass_matrix(q), robot.coriolis_matrix(q, qd),
                                    robot.gravity(q), J, _jdot(robot, q, qd))
        u, v = u0 + u1 / ke, v0 + v1 / ke
        # measured worst |difference| 8.1e-9 (values up to 1.2e3; J̇ by differences)
        np.testing.assert_allclose(f @ theta, H @ u + Cx @ v + Gx, rtol=0.0, atol=1.6e-8)
        # the hand-derived kinematics agree with Pinocchio too
        np.testing.assert_allclose(reg.fk(q), x, atol=1e-12)
        np.testing.assert_allclose(reg.terms(q, qd)[3], J, atol=1e-12)


def _jdot(robot, q, qd, h=1e-6):
    """J̇ by central differences along the motion (independent of the hand derivation)."""
    return (robot.jacobian(q + h * qd) - robot.jacobian(q - h * qd)) / (2 * h)


def test_cartesian_terms_keep_skew_symmetry():
    """Property 1: zᵀ(Ḣ − 2C_x)z = 0 for the hand-derived per-mass terms."""
    rng = np.random.default_rng(5)
    reg, h = PointMass2LinkRegressor(), 1e-6
    for _ in range(10):
        q, qd, z = np.array([rng.uniform(-3, 3), rng.uniform(0.4, 2.7)]), rng.normal(size=2), \
            rng.normal(size=2)

        def HC(qq, qd=qd):
            Ms, Cs, gs, J, Jd = reg.terms(qq, qd)
            return cartesian_terms(4.0 * Ms[0] + 2.0 * Ms[1], 4.0 * Cs[0] + 2.0 * Cs[1],
                                   4.0 * gs[0] + 2.0 * gs[1], J, Jd)
        Hd = (HC(q + h * qd)[0] - HC(q - h * qd)[0]) / (2 * h)
        assert abs(z @ (Hd - 2 * HC(q)[1]) @ z) < 1e-8 * (1 + abs(z @ Hd @ z))  # measured 4e-9


# ------------------------------------------------------------------- reference and period
def _moving_task():
    return _task(Sine(0.6, 0.4, math.pi / 4))


def test_reference_derivatives_are_analytic():
    """HybridTask's base-frame ẋ, ẍ, Ḟ, F̈ are the time derivatives of x, ẋ, F, Ḟ (R(t) moving)."""
    task, h = _moving_task(), 1e-5
    for t in (0.3, 1.7, 4.2):
        r, rp, rm = task(t), task(t + h), task(t - h)
        for a, da in (("x", "xd"), ("xd", "xdd"), ("f", "fd"), ("fd", "fdd")):
            num = (getattr(rp, a) - getattr(rm, a)) / (2 * h)
            np.testing.assert_allclose(getattr(r, da), num, rtol=0, atol=1e-6, err_msg=da)


@pytest.mark.parametrize("angle", [0.0, math.pi / 6, Sine(0.6, 0.4, math.pi / 4)])
def test_controller_takes_the_compliance_frame_signals_from_ref(angle):
    """x_cd = Rᵀx, ẋ_cd = Ṙᵀx + Rᵀẋ, ẍ_cd = R̈ᵀx + 2Ṙᵀẋ + Rᵀẍ (F likewise) give back the
    task's own compliance-frame signals on the axes the law uses: S for x, S' for F.
    For R = I bit for bit."""
    task = _task(angle)
    ctrl = _controller(task.frame)
    m_ax, f_ax = [1], [0]
    for t in (0.0, 0.9, 3.3):
        got = ctrl.desired(task(t), *task.frame.at(t))
        want = task.desired(t)
        for k in range(3):
            np.testing.assert_allclose(got[k][m_ax], want[k][m_ax], rtol=0, atol=1e-13)
            np.testing.assert_allclose(got[k + 3][f_ax], want[k + 3][f_ax], rtol=0, atol=1e-13)
            if angle == 0.0:
                assert got[k][m_ax] == want[k][m_ax] and got[k + 3][f_ax] == want[k + 3][f_ax]


def _meas(t, q=(-0.7, 2.0), v=(0.1, -0.2), f=(1.2, 0.0)):
    return Measurement(t, np.array(q), np.array(v), np.zeros(2), np.array(f), np.zeros(0))


def test_step_honours_ref():
    """The command follows the reference it is given, not a task held by the controller."""
    task = _task()
    other = HybridTask(ComplianceFrame(0.0), [0.0, Cosine(0.45, 0.2, math.pi / 2)],
                       [Cosine(1.5, 0.5, math.pi / 2), 0.0], [0.0, 1.0], surface=[1.0, 0.0],
                       stiffness=1000.0)
    taus = []
    for ref in (task(0.5), task(0.5), other(0.5)):
        ctrl = _controller()
        ctrl.reset(1e-3)
        taus.append(ctrl.step(0.5, _meas(0.5), ref))
    np.testing.assert_array_equal(taus[0], taus[1])
    assert np.max(np.abs(taus[2] - taus[0])) > 1.0


def test_step_needs_every_reference_field():
    ctrl = _controller()
    ctrl.reset(1e-3)
    full = _task()(0.0)
    with pytest.raises(ValueError, match=r"needs ref\.fd, ref\.fdd"):
        ctrl.step(0.0, _meas(0.0), full._replace(fd=None, fdd=None))
    with pytest.raises(ValueError, match=r"needs ref\.xdd"):
        ctrl.step(0.0, _meas(0.0), Reference(x=full.x, xd=full.xd, f=full.f, fd=full.fd,
                                             fdd=full.fdd))


def test_filters_integrate_over_the_control_period():
    """The filters advance by reset's dt (nothing at the first tick), not by differences of
    t: with a constant frame, jittered tick times give the same commands bit for bit."""
    task, dt = _task(), 1e-3
    runs = []
    for jitter in (0.0, 3e-4):
        ctrl = _controller()
        ctrl.reset(dt)
        taus = []
        for k in range(30):
            t = k * dt
            ts = t + (jitter * (-1) ** k if k else 0.0)
            taus.append(ctrl.step(ts, _meas(ts, q=(-0.7 + 0.01 * k, 2.0)), task(t)))
        runs.append(np.array(taus))
    np.testing.assert_array_equal(runs[0], runs[1])
    # and reset restarts them: the same run twice gives the same commands
    ctrl = _controller()
    for _ in range(2):
        ctrl.reset(dt)
        again = np.array([ctrl.step(k * dt, _meas(k * dt, q=(-0.7 + 0.01 * k, 2.0)), task(k * dt))
                          for k in range(30)])
        np.testing.assert_array_equal(again, runs[0])


@pytest.mark.parametrize("angle", [0.0, 0.4, Sine(0.6, 0.4, math.pi / 4)])
def test_planar_reference_matches_the_numpy_form(angle):
    """``HybridTask`` on a planar frame (floats) = its numpy form (Eq. 3.1 inverted), every
    field, 1e-12 relative, force and position on both axes (a constant and a cosine)."""
    rng = np.random.default_rng(2)
    task = HybridTask(ComplianceFrame(angle), [0.2, Cosine(0.5, 0.2, math.pi / 2)],
                      [Cosine(1.0, 0.5, math.pi / 2), 0.3], [0.0, 1.0], surface=[1.0, 0.2],
                      stiffness=1000.0)
    for t in rng.uniform(0, 10, 100):
        fast, slow = task(t), task.reference_numpy(t)
        for name in REFERENCE_FIELDS:
            want = getattr(slow, name)
            np.testing.assert_allclose(getattr(fast, name), want, rtol=0,
                                       atol=1e-12 * max(1.0, np.max(np.abs(want))))
        assert fast.q is None and slow.q is None


@pytest.mark.parametrize("angle", [0.0, Sine(0.6, 0.4, math.pi / 4)])
def test_the_table_is_the_calls_bit_for_bit(angle):
    """``HybridTask.table`` (what a run's ticks read, ``TickReference``) gives the floats a
    call a time gives, every field at every one of 3,000 ticks, on a frame that rotates
    (Ṙ, R̈ ≠ 0) and with a cosine on a motion and a force axis; a subclass, whose calls
    may differ, has none."""
    task = HybridTask(ComplianceFrame(angle), [0.2, Cosine(0.5, 0.2, math.pi / 2)],
                      [Cosine(1.0, 0.5, math.pi / 2), 0.3], [0.0, 1.0], surface=[1.0, 0.2],
                      stiffness=1000.0)
    times = np.arange(3000) * 1e-3
    table = task.table(times)
    for name in REFERENCE_FIELDS:
        want = np.array([getattr(task(t), name) for t in times])
        np.testing.assert_array_equal(getattr(table, name), want, err_msg=name)
    assert table.q is None and table.R is None
    assert type("Mine", (HybridTask,), {})(ComplianceFrame(angle), [0.0, 0.0], [0.0, 0.0],
                                           [0.0, 1.0]).table(times) is None


@pytest.mark.parametrize("variant, eps", [("sat", 0.05), ("sat", 30.0), ("sign", 0.05)])
@pytest.mark.parametrize("angle", [0.0, Sine(0.6, 0.4, math.pi / 4)])
def test_compiled_law_matches_the_numpy_law(variant, eps, angle):
    """The planar task's compiled step (``robust_hybrid_compiled.hybrid_law``) = the numpy
    sequence of ``step`` (Eqs. 3.1, 4.1–4.13, 4.21) at random states, over 40 ticks so the
    filters' inputs are compared too: τ, the diagnostics and the filter states, 1e-12
    relative (to the largest entry)."""
    rng = np.random.default_rng(11)
    task = _task(angle)
    fast, slow = (_controller(task.frame, variant=variant, eps=eps) for _ in range(2))
    assert fast.compiled
    slow.compiled = False
    for c in (fast, slow):
        c.reset(1e-3)
    n_sat = set()
    for k in range(40):
        t = k * 1e-3 + rng.uniform(0, 5) * (k == 0)
        meas = _meas(t, q=(rng.uniform(-np.pi, np.pi), rng.uniform(0.3, 2.8)),
                     v=rng.normal(size=2), f=rng.normal(size=2) * 5)
        ref = task(t)
        a, b = fast.step(t, meas, ref), slow.step(t, meas, ref)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.max(np.abs(b)))
        np.testing.assert_allclose(fast.diag, slow.diag, rtol=1e-12, atol=0)
        for zf, zs in ((fast._zm, slow._zm), (fast._z0, slow._z0), (fast._z1, slow._z1)):
            np.testing.assert_allclose(zf.y, zs.y, rtol=0, atol=1e-12 * max(1.0, *abs(zs.y)))
        n_sat.add(int(slow.diag[2]))
    if eps > 1.0:                                   # inside the boundary layer as well
        assert min(n_sat) < 4


def test_compiled_law_reports_a_singular_jacobian():
    ctrl = _controller()
    ctrl.reset(1e-3)
    with pytest.raises(np.linalg.LinAlgError, match="Singular"):
        ctrl.step(0.0, _meas(0.0, q=(0.3, 0.0)), _task()(0.0))


# --------------------------------------------------------------------------- bad input
def test_gains_must_be_the_dataclass():
    with pytest.raises(ValueError, match="gains must be a RobustHybridGains"):
        RobustHybridMotionForce(PointMass2LinkRegressor(), {"lam": 30.0},
                                frame=ComplianceFrame(0.0), selection=[0.0, 1.0])
    with pytest.raises(ValueError, match="diagonal matrix of 0s and 1s"):
        _controller(selection=[0.5, 1.0])


@pytest.mark.parametrize("S", [[0.5, 1.0], [[0.0, 1.0], [1.0, 0.0]], [[1.0, 0.2], [0.0, 0.0]]])
def test_bad_selection_matrix(S):
    with pytest.raises(ValueError, match="diagonal matrix of 0s and 1s"):
        HybridTask(ComplianceFrame(0.0), [0.0, 0.0], [0.0, 0.0], S)


@pytest.mark.parametrize("name", ["Mm", "Bm", "Km", "Mf", "Bf", "Kf"])
@pytest.mark.parametrize("value", [0.0, -1.0, [[1.0, 0.0], [0.0, -2.0]], [[1.0, 2.0], [2.0, 1.0]]])
def test_non_positive_definite_target_gains(name, value):
    with pytest.raises(ValueError, match=f"{name} must be positive definite"):
        _controller(**{name: value})


@pytest.mark.parametrize("eps", [0.0, -0.1])
def test_eps_must_be_positive(eps):
    with pytest.raises(ValueError, match="boundary layer eps"):
        _controller(eps=eps)
    with pytest.raises(ValueError, match="needs a boundary layer"):
        _controller(eps=None)


@pytest.mark.parametrize("K", [[1.0, 1.0, 1.0], [1.0] * 5, [[1.0, 0.0], [0.0, 1.0]]])
def test_K_wrong_length(K):
    with pytest.raises(ValueError, match=r"robust gain K must have shape \(4,\)"):
        _controller(K=K)


def test_other_bad_inputs():
    with pytest.raises(ValueError, match="robust gain K must be >= 0"):
        _controller(K=[1.0, -1e-3, 1.0, 1e-3])
    with pytest.raises(ValueError, match="different stiffnesses"):
        _controller(theta0=[3.0, 0.003, 1.0, 0.00125])
    with pytest.raises(ValueError, match="lam"):
        _controller(lam=0.0)
    with pytest.raises(ValueError, match="unknown robust-term variant"):
        _controller(variant="tanh")
    with pytest.raises(ValueError, match="unknown parameter"):
        forcelab.run("robust-hybrid/sat", {"controller.k": 1.0})


# ------------------------------------------------------------------------- simulations
@pytest.fixture(scope="module")
def runs():
    """The paper's runs (8 s): sign at 5 kHz and 1 kHz, sat at 1 kHz."""
    out = {"sign": forcelab.run("robust-hybrid/sign", SHORT),
           "sign_1khz": forcelab.run("robust-hybrid/sign", SHORT | {"sim.dt_control": 1e-3,
                                                                     "sim.substeps": 2}),
           "sat": forcelab.run("robust-hybrid/sat", SHORT)}
    return out, {k: run_metrics(r) for k, r in out.items()}


@pytest.mark.slow
def test_sign_converges_well_below_sat(runs):
    _, m = runs
    sign, sat = m["sign"], m["sat"]
    # after the transient: measured 0.69 mm / 0.0205 N (initial errors 0.02 m, 1.5 N)
    assert sign["max_ex"] < 1.4e-3 and sign["max_ef"] < 0.04
    assert sign["final_ex"] < 0.3 * sat["final_ex"]
    assert sign["final_ef"] < 0.3 * sat["final_ef"]


@pytest.mark.slow
def test_sign_residual_shrinks_with_the_control_period(runs):
    """Honest behaviour: at 1 kHz the sign law leaves a ~3 mm bias (discrete switching);
    five times faster, the bias is at least three times smaller (→ 0 as dt → 0)."""
    _, m = runs
    assert m["sign_1khz"]["final_ex"] > 3 * m["sign"]["final_ex"]
    assert m["sign_1khz"]["final_ef"] > 3 * m["sign"]["final_ef"]


@pytest.mark.slow
def test_sign_chatters_sat_does_not(runs):
    res, m = runs
    # measured ratios 6 200 (5 kHz) and 1 390 (1 kHz)
    assert m["sign"]["chattering"] >= 3000 * m["sat"]["chattering"]
    assert m["sign_1khz"]["chattering"] >= 700 * m["sat"]["chattering"]
    sat, sign = res["sat"], res["sign"]
    assert roughness(sat.t[sat.t >= 2.0], sat.tau[sat.t >= 2.0]) < 1.1
    assert roughness(sign.t[sign.t >= 2.0], sign.tau[sign.t >= 2.0]) > 100   # measured 124


@pytest.mark.slow
def test_sat_within_paper_bounds_after_transient(runs):
    res, m = runs
    assert m["sat"]["max_ex"] <= PAPER_BOUND_X
    assert m["sat"]["max_ef"] <= PAPER_BOUND_F
    # and well inside them: measured 5.1 mm / 0.126 N
    assert m["sat"]["max_ex"] < 0.01 and m["sat"]["max_ef"] < 0.25
    _, ex, ef = compliance_errors(res["sat"])
    assert abs(ex[0]) == pytest.approx(0.02) and abs(ef[0]) == pytest.approx(1.5)  # real transient


@pytest.mark.slow
@pytest.mark.parametrize("masses, ke, ex_max, ef_max", [
    ((4.1, 2.1), 1100.0, 0.011, 0.27),      # measured 5.6 mm, 0.135 N
    ((2.2, 0.5), 650.0, 0.007, PAPER_BOUND_F),   # 3.4 mm, 0.361 N
    ((2.0, 0.3), 600.0, 0.009, PAPER_BOUND_F)])  # 4.5 mm, 0.390 N
def test_sat_robust_within_K(masses, ke, ex_max, ef_max):
    """True θ differs from θ₀ by less than K (not the paper's θ): sat bounds still hold
    (and the errors stay within about 2× of the measured ones)."""
    cfg = RobustHybridConfig()
    theta = np.array([masses[0], masses[0] / ke, masses[1], masses[1] / ke])
    assert np.all(np.abs(np.array(cfg.controller.theta0) - theta) <= cfg.controller.K)
    assert not np.allclose(theta, THETA_PAPER)
    r = forcelab.run("robust-hybrid/sat", SHORT | {"robot.masses": masses,
                                                    "environment.stiffness": ke,
                                                    "nominal.stiffness_scale": 800.0 / ke})
    m = run_metrics(r)
    assert m["max_ex"] <= PAPER_BOUND_X and m["max_ef"] <= PAPER_BOUND_F
    assert m["max_ex"] < ex_max and m["max_ef"] <= ef_max
    assert roughness(r.t[r.t >= 2], r.tau[r.t >= 2]) < 1.1


@pytest.mark.slow
def test_sat_force_bound_fails_near_the_edge_of_K():
    """Honest: m1 = 2, m2 = 0.6 kg, k_e = 700 N/m is inside K (θ̃₂ is 89 % of K₂), yet the
    force error's ultimate bound is ≈ 0.64 N > 0.56 N (docs/robust-hybrid.md). The motion
    bound holds, the torques stay smooth and the force error stays bounded."""
    cfg = RobustHybridConfig()
    theta = np.array([2.0, 2.0 / 700, 0.6, 0.6 / 700])
    assert np.all(np.abs(np.array(cfg.controller.theta0) - theta) <= cfg.controller.K)
    r = forcelab.run("robust-hybrid/sat", SHORT | {"robot.masses": (2.0, 0.6),
                                                    "environment.stiffness": 700.0,
                                                    "nominal.stiffness_scale": 800.0 / 700.0})
    m = run_metrics(r)
    assert m["max_ex"] < 0.007                              # measured 3.6 mm
    assert PAPER_BOUND_F < m["max_ef"] < 0.77               # measured 0.6408 N
    assert roughness(r.t[r.t >= 2], r.tau[r.t >= 2]) < 1.1


@pytest.mark.slow
def test_rotated_wall_sat():
    r = forcelab.run("robust-hybrid/rotated-wall", SHORT | {"environment.offset": 1.1})
    assert r.meta["wall_angle_deg"] == 30.0
    m = run_metrics(r)
    assert m["max_ex"] <= PAPER_BOUND_X and m["max_ef"] <= PAPER_BOUND_F
    assert m["max_ex"] < 0.009 and m["max_ef"] < 0.45       # measured 4.7 mm / 0.242 N
    # the tip really presses along the tilted normal: the contact force is ⟂ to the wall
    n = np.array([math.cos(math.pi / 6), math.sin(math.pi / 6)])
    f = r.f_contact[r.t >= 2.0]
    np.testing.assert_allclose(f, np.outer(f @ n, n), atol=1e-12)     # measured 1.1e-16
    assert np.all(f @ n > 0.13)                # never loses contact (measured min 0.26 N)


class RingWall(CompliantEnvironment):
    """A compliant circular wall of radius ``rho`` around the base; the tip pushes outwards."""

    def __init__(self, rho, stiffness):
        self.rho, self.k = rho, stiffness

    def force(self, t, x, xd):
        r = float(np.hypot(*x))
        return self.k * (r - self.rho) * x / r if r > self.rho else np.zeros(2)


class FrozenDerivatives(ComplianceFrame):
    """The same R(t) but claiming Ṙ = R̈ = 0: shows that the controller really uses them."""

    def at(self, t):
        R = super().at(t)[0]
        return R, np.zeros((2, 2)), np.zeros((2, 2))


def _ring_run(frame_cls, rho=1.2, ke=1000.0, cfg=None, duration=8.0):
    frame = frame_cls(Sine(0.6, 0.4, math.pi / 4))         # contact point sweeps 0.2..1.0 rad
    task = HybridTask(frame, [0.0, 0.0], [Cosine(1.0, 0.5, math.pi / 2), 0.0], [0.0, 1.0],
                      surface=[rho, 0.0], stiffness=ke)
    robot = robots.get("vertical-2link-point-mass", masses=(4.0, 2.0))
    ctrl = make_controller(cfg or RobustHybridConfig(), task)
    q0 = robot.inverse_kinematics(frame.at(0.0)[0] @ np.array([rho, -0.02]),
                                  np.array([-0.3, 1.6]))
    r = forcelab.simulate(ModelPlant(robot, RingWall(rho, ke)), ctrl, task, duration, 1e-3, 2,
                          q0=q0)
    ex, ef = task.errors(r.t, r.x, r.f_contact)
    return r, ex[r.t >= 2.0], ef[r.t >= 2.0]


@pytest.mark.slow
def test_time_varying_compliance_frame_on_a_ring():
    """R(t) rotates with the planned contact point on a circular wall (Ṙ, R̈ ≠ 0)."""
    r, ex, ef = _ring_run(ComplianceFrame)
    tip_speed = np.linalg.norm(np.diff(r.x, axis=0), axis=1).max() / 1e-3
    assert tip_speed > 0.3                                  # the frame really moves
    assert np.max(np.abs(ex)) <= PAPER_BOUND_X and np.max(np.abs(ef)) <= PAPER_BOUND_F
    assert np.max(np.abs(ex)) < 0.009                       # measured 4.3 mm (0.341 N)
    assert np.all(r.f_contact[r.t >= 2.0] @ np.ones(2) != 0.0)      # stays in contact
    _, ex_frozen, _ = _ring_run(FrozenDerivatives)
    assert np.max(np.abs(ex_frozen)) > 17 * np.max(np.abs(ex))     # measured 34×


@pytest.mark.slow
def test_exact_parameters_give_the_error_model():
    """θ₀ = θ and K = 0: the error model H(η̇ + λη) + Cη = 0 (Eq. 4.17) makes η → 0, so both
    target dynamics hold and the errors vanish, even with a time-varying R(t)."""
    cfg = RobustHybridConfig(controller=RobustHybridGains(theta0=tuple(THETA_PAPER),
                                                          K=(0.0,) * 4))
    _, ex, ef = _ring_run(ComplianceFrame, cfg=cfg, duration=6.0)
    assert np.max(np.abs(ex)) < 6e-5 and np.max(np.abs(ef)) < 0.012   # measured 3.2e-5, 0.0061


@pytest.mark.parametrize("name", ["robust-hybrid/sign", "robust-hybrid/sat",
                                  "robust-hybrid/rotated-wall"])
def test_scenarios_accept_the_required_override_keys(name):
    keys = {p.key for p in forcelab.scenarios.describe(name)}
    assert {"sim.duration", "sim.dt_control", "environment.stiffness", "environment.offset",
            "robot.masses", "sensors.force_noise_std", "plant.payload_mass",
            "controller.variant", "controller.eps", "controller.K", "controller.theta0"} <= keys
    setup = forcelab.scenarios.build(name, {"environment.offset": 1.05, "robot.masses": (3, 1),
                                            "plant.payload_mass": 0.1})
    assert setup.plant.environment.offset == 1.05
    assert setup.plant.robot.mass_matrix(setup.q0)[1, 1] == pytest.approx(1.1)  # m2 + payload


@pytest.mark.parametrize("name, variant", [("robust-hybrid/sign", "sign"),
                                           ("robust-hybrid/sat", "sat"),
                                           ("robust-hybrid/rotated-wall", "sat")])
def test_variant_is_a_controller_key(name, variant):
    setup = forcelab.scenarios.build(name)
    assert setup.controller.variant == variant and setup.meta["variant"] == variant
    assert setup.controller.gains == forcelab.scenarios.get(name).config.controller
    # the nominal section gives θ₀ = [m̂1, m̂1/k̂_e, m̂2, m̂2/k̂_e]: masses × mass_scale,
    # k̂_e = stiffness_scale × the true K_e (default 0.8: §V's 800 N/m against 1000)
    np.testing.assert_allclose(setup.controller.theta0, [3.0, 3.0 / 800, 1.0, 1.0 / 800],
                               rtol=1e-15)
    off = forcelab.scenarios.build(name, {"nominal.mass_scale": 1.1,
                                          "nominal.stiffness_scale": 1.25,
                                          "environment.stiffness": 2000.0}).controller
    np.testing.assert_allclose(off.theta0, [3.3, 3.3 / 2500, 1.1, 1.1 / 2500], rtol=1e-15)
    other = "sat" if variant == "sign" else "sign"
    assert forcelab.scenarios.build(name, {"controller.variant": other}).controller.variant == other


@pytest.mark.parametrize("name", ["robust-hybrid/sign", "robust-hybrid/sat"])
def test_the_whole_tick_kernel_runs_the_numpy_laws_run(name):
    """On the point-mass arm in a ComplianceFrame the whole tick is one kernel call
    (``robust_hybrid_compiled.hybrid_tick``: the filters' advance, the frame, the regressor,
    the law): a whole run within 1e-11 of each signal's scale of the numpy form's (measured
    4e-13, the sign law's switching included); a subclassed frame keeps the per-step form."""
    from forcelab.scenarios import get
    sc = get(name)
    runs = []
    for flag in (True, False):
        setup = sc.setup(sc.configure({"sim.duration": 2.0}), "model")
        setup.controller.compiled = flag
        assert setup.controller._whole_tick is flag
        runs.append(setup.simulate())
    a, b = runs
    assert np.max(np.abs(b.f_contact)) > 1.0
    for k in ("q", "v", "tau", "f_contact"):
        want = getattr(b, k)
        np.testing.assert_allclose(getattr(a, k), want, rtol=0,
                                   atol=1e-11 * np.max(np.abs(want)), err_msg=k)
    frame = type("MyFrame", (ComplianceFrame,), {})(0.0)
    assert not make_controller(RobustHybridConfig(), HybridTask(
        frame, [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]))._whole_tick
