"""Paper C: robust hybrid motion/force control (`robust-hybrid-motion-force.txt`).

Every error below is computed from the plant's TRUE tip position and contact force, in the
compliance frame (``HybridTask.errors``), never from the controller's own signals.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import forcelab
from forcelab import robots
from forcelab.controllers import RobustHybridMotionForce
from forcelab.controllers.robust_hybrid import (
    ComplianceFrame,
    HybridTask,
    PointMass2LinkRegressor,
    cartesian_terms,
)
from forcelab.environments.base import CompliantEnvironment
from forcelab.metrics import chattering_index
from forcelab.plants import ModelPlant
from forcelab.references import Cosine, Sine
from forcelab.studies.robust_hybrid.report import (
    PAPER_BOUND_F,
    PAPER_BOUND_X,
    compliance_errors,
    run_metrics,
)
from forcelab.studies.robust_hybrid.scenarios import RHGains, RobustHybridConfig, make_controller

SHORT = {"sim.duration": 8.0}        # transient (2 s) + two reference periods
THETA_PAPER = np.array([4.0, 0.004, 2.0, 0.002])


def _task(angle=0.0):
    return HybridTask(ComplianceFrame(angle), [0.0, Cosine(0.5, 0.2, math.pi / 2)],
                      [Cosine(1.0, 0.5, math.pi / 2), 0.0], [0.0, 1.0], surface=[1.0, 0.0],
                      stiffness=1000.0)


def _controller(**kw):
    args = {"regressor": PointMass2LinkRegressor(), "task": _task(),
            "theta0": [3.0, 0.00375, 1.0, 0.00125], "K": [1.2, 0.001, 1.2, 0.001], "Mm": 1.0,
            "Bm": 10.0, "Km": 25.0, "Mf": 1.0, "Bf": 10.0, "Kf": 250.0, "lam": 30.0,
            "variant": "sat", "eps": 0.05}
    args.update(kw)
    return RobustHybridMotionForce(**args)


def _roughness(t, tau, window=0.025):
    """Total variation of ``τ`` over that of its ``window`` moving average (1 = smooth)."""
    n = max(1, round(window / (t[1] - t[0])))
    kern = np.ones(n) / n
    smooth = np.column_stack([np.convolve(tau[:, j], kern, mode="valid") for j in range(2)])
    return chattering_index(t, tau) / chattering_index(t[: len(smooth)], smooth)


# ----------------------------------------------------------------------------- regressor
@pytest.mark.parametrize("angle", [0.0, Sine(0.3, 0.4, 1.3)])
def test_regressor_reproduces_cartesian_dynamics_for_true_theta(angle):
    """f(·)θ = H u + C v + G (Eq. 4.12) at random states, H, C, G from Pinocchio."""
    rng = np.random.default_rng(3)
    masses, ke = (4.0, 2.0), 1000.0
    robot = robots.get("vertical-2link-point-mass", masses=masses)
    ctrl = _controller(task=_task(angle))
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
        u0, u1, v0, v1, _ = ctrl.regressor_signals(t, x, J @ qd, F)
        f = ctrl.regressor_matrix(reg.terms(q, qd), u0, u1, v0, v1)
        H, Cx, Gx = cartesian_terms(robot.mass_matrix(q), robot.coriolis_matrix(q, qd),
                                    robot.gravity(q), J, _jdot(robot, q, qd))
        u, v = u0 + u1 / ke, v0 + v1 / ke
        np.testing.assert_allclose(f @ theta, H @ u + Cx @ v + Gx, rtol=1e-7, atol=1e-7)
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
        assert abs(z @ (Hd - 2 * HC(q)[1]) @ z) < 1e-6 * (1 + abs(z @ Hd @ z))


# --------------------------------------------------------------------------- bad input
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
    with pytest.raises(ValueError, match="lambda"):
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
    # ≥ 10× below the initial errors (0.02 m, 1.5 N) after the transient
    assert sign["max_ex"] < 2e-3 and sign["max_ef"] < 0.1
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
    assert m["sign"]["chattering"] >= 10 * m["sat"]["chattering"]
    assert m["sign_1khz"]["chattering"] >= 10 * m["sat"]["chattering"]
    sat, sign = res["sat"], res["sign"]
    assert _roughness(sat.t[sat.t >= 2.0], sat.tau[sat.t >= 2.0]) < 1.1
    assert _roughness(sign.t[sign.t >= 2.0], sign.tau[sign.t >= 2.0]) > 100


@pytest.mark.slow
def test_sat_within_paper_bounds_after_transient(runs):
    res, m = runs
    assert m["sat"]["max_ex"] <= PAPER_BOUND_X
    assert m["sat"]["max_ef"] <= PAPER_BOUND_F
    _, ex, ef = compliance_errors(res["sat"])
    assert abs(ex[0]) == pytest.approx(0.02) and abs(ef[0]) == pytest.approx(1.5)  # real transient


@pytest.mark.slow
@pytest.mark.parametrize("masses, ke", [((4.1, 2.1), 1100.0), ((2.2, 0.5), 650.0),
                                        ((2.0, 0.3), 600.0)])
def test_sat_robust_within_K(masses, ke):
    """True θ differs from θ₀ by less than K (not the paper's θ): sat bounds still hold."""
    cfg = RobustHybridConfig()
    theta = np.array([masses[0], masses[0] / ke, masses[1], masses[1] / ke])
    assert np.all(np.abs(np.array(cfg.controller.theta0) - theta) <= cfg.controller.K)
    assert not np.allclose(theta, THETA_PAPER)
    r = forcelab.run("robust-hybrid/sat", SHORT | {"robot.masses": masses,
                                                    "environment.stiffness": ke})
    m = run_metrics(r)
    assert m["max_ex"] <= PAPER_BOUND_X and m["max_ef"] <= PAPER_BOUND_F
    assert _roughness(r.t[r.t >= 2], r.tau[r.t >= 2]) < 1.1


@pytest.mark.slow
def test_sat_force_bound_fails_near_the_edge_of_K():
    """Honest: m1 = 2, m2 = 0.6 kg, k_e = 700 N/m is inside K (θ̃₂ is 89 % of K₂), yet the
    force error's ultimate bound is ≈ 0.64 N > 0.56 N (docs/robust-hybrid.md). The motion
    bound holds, the torques stay smooth and the force error stays bounded."""
    cfg = RobustHybridConfig()
    theta = np.array([2.0, 2.0 / 700, 0.6, 0.6 / 700])
    assert np.all(np.abs(np.array(cfg.controller.theta0) - theta) <= cfg.controller.K)
    r = forcelab.run("robust-hybrid/sat", SHORT | {"robot.masses": (2.0, 0.6),
                                                    "environment.stiffness": 700.0})
    m = run_metrics(r)
    assert m["max_ex"] <= PAPER_BOUND_X
    assert PAPER_BOUND_F < m["max_ef"] < 1.0
    assert _roughness(r.t[r.t >= 2], r.tau[r.t >= 2]) < 1.1


@pytest.mark.slow
def test_rotated_wall_sat():
    r = forcelab.run("robust-hybrid/rotated-wall", SHORT | {"environment.offset": 1.1})
    assert r.meta["wall_angle_deg"] == 30.0
    m = run_metrics(r)
    assert m["max_ex"] <= PAPER_BOUND_X and m["max_ef"] <= PAPER_BOUND_F
    # the tip really presses along the tilted normal: the contact force is ⟂ to the wall
    n = np.array([math.cos(math.pi / 6), math.sin(math.pi / 6)])
    f = r.f_contact[r.t >= 2.0]
    np.testing.assert_allclose(f, np.outer(f @ n, n), atol=1e-9)
    assert np.all(f @ n > 0.1)                              # never loses contact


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
    ctrl = make_controller(cfg or RobustHybridConfig(), task, "sat")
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
    assert np.all(r.f_contact[r.t >= 2.0] @ np.ones(2) != 0.0)      # stays in contact
    _, ex_frozen, _ = _ring_run(FrozenDerivatives)
    assert np.max(np.abs(ex_frozen)) > 10 * np.max(np.abs(ex))


@pytest.mark.slow
def test_exact_parameters_give_the_error_model():
    """θ₀ = θ and K = 0: the error model H(η̇ + λη) + Cη = 0 (Eq. 4.17) makes η → 0, so both
    target dynamics hold and the errors vanish, even with a time-varying R(t)."""
    cfg = RobustHybridConfig(controller=RHGains(theta0=tuple(THETA_PAPER), K=(0.0,) * 4))
    _, ex, ef = _ring_run(ComplianceFrame, cfg=cfg, duration=6.0)
    assert np.max(np.abs(ex)) < 1e-4 and np.max(np.abs(ef)) < 0.02


@pytest.mark.parametrize("name", ["robust-hybrid/sign", "robust-hybrid/sat",
                                  "robust-hybrid/rotated-wall"])
def test_scenarios_accept_the_required_override_keys(name):
    keys = {p.key for p in forcelab.scenarios.describe(name)}
    assert {"sim.duration", "sim.dt_control", "environment.stiffness", "environment.offset",
            "robot.masses", "sensors.force_noise_std", "plant.payload_mass"} <= keys
    setup = forcelab.scenarios.build(name, {"environment.offset": 1.05, "robot.masses": (3, 1),
                                            "plant.payload_mass": 0.1})
    assert setup.plant.environment.offset == 1.05
    assert setup.plant.robot.mass_matrix(setup.q0)[1, 1] == pytest.approx(1.1)  # m2 + payload
