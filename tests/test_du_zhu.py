"""Paper A (Du & Zhu): estimators, Method 1/2 controllers, observer baseline, scenarios and the
paper's claims, graded on the plant's true signals."""

import numpy as np
import pytest

import forcelab
from forcelab import robots
from forcelab.approximators import RBFNetwork
from forcelab.controllers.decentralized_hybrid import (DecentralizedHybridRBF, HybridGains,
                                                       HybridRBFGains, HybridSubsystem)
from forcelab.controllers.impedance_fuzzy import (ImpedanceFuzzyForce, ImpedanceFuzzyGains,
                                                  OuterLoopGains)
from forcelab.estimators import (FuzzyForceSoftSensor, JointTorqueObserver, MomentumObserver,
                                 RBFForceSoftSensor)
from forcelab.report.claims import judge
from forcelab.report.conditions import RunCache
from forcelab.studies.du_zhu.report import CLAIMS, COLUMNS, errors, transition_rows
from forcelab.studies.du_zhu.scenarios import SCENARIOS
from forcelab import scenarios as registry
from forcelab.studies.du_zhu.scenarios import scenario_name
from forcelab.signals import Measurement, Reference
from claim_pins import assert_pinned

ARMS = ("2dof", "3dof")


# ------------------------------------------------------------------ bad inputs
@pytest.mark.parametrize("kw", [dict(eta_w=0.0), dict(eta_w=-1.0), dict(eta_c=-0.1),
                                dict(eta_b=-1.0), dict(eta_teacher=-1.0),
                                dict(centres=np.zeros((5, 2))), dict(widths=0.0)])
def test_rbf_soft_sensor_rejects_bad_input(kw):
    with pytest.raises(ValueError):
        RBFForceSoftSensor(**kw)


@pytest.mark.parametrize("kw", [dict(eta=0.0), dict(eta=-2.0), dict(eta_teacher=-1.0)])
def test_fuzzy_soft_sensor_rejects_bad_rates(kw):
    with pytest.raises(ValueError, match="rate"):
        FuzzyForceSoftSensor(**kw)


def test_wrong_dimension_h_network_is_rejected():
    with pytest.raises(ValueError, match="2 inputs"):
        HybridSubsystem("motion", HybridGains(), h_network=RBFNetwork(3, 5))
    with pytest.raises(ValueError, match="force"):
        HybridSubsystem("motion", HybridGains(), soft_sensor=RBFForceSoftSensor())


@pytest.mark.parametrize("gains", [HybridRBFGains(m=0.0), HybridRBFGains(eta_h=-1.0),
                                   HybridRBFGains(k_f=-0.1)])
def test_method1_rejects_bad_gains(gains):
    with pytest.raises(ValueError):
        DecentralizedHybridRBF(robots.get("planar-2dof"), gains, force_axes=[0])


@pytest.mark.parametrize("gains", [ImpedanceFuzzyGains(eta_g=0.0), ImpedanceFuzzyGains(m_d=-1.0),
                                   ImpedanceFuzzyGains(outer=OuterLoopGains(alpha=1.0)),
                                   ImpedanceFuzzyGains(outer=OuterLoopGains(rate=0.0))])
def test_method2_rejects_bad_gains(gains):
    with pytest.raises(ValueError):
        ImpedanceFuzzyForce(robots.get("planar-2dof"), gains, force_axes=[0])


def test_observers_need_a_square_jacobian():
    r = robots.get("config-b")  # 2 joints, 3 task rows
    with pytest.raises(ValueError, match="square"):
        JointTorqueObserver(r)
    with pytest.raises(ValueError, match="square"):
        MomentumObserver(r)
    with pytest.raises(ValueError, match="bandwidth"):
        JointTorqueObserver(robots.get("planar-2dof"), bandwidth=0.0)


@pytest.mark.parametrize("name, overrides", [
    ("du-zhu/method1-2dof", {"environment.offset": 2.5}),
    ("du-zhu/method2-3dof", {"robot.lengths": (0.5, 0.5)}),
    ("du-zhu/observer-3dof", {"task.radius": 2.0})])
def test_unreachable_reference_is_rejected(name, overrides):
    with pytest.raises(ValueError, match="workspace"):
        registry.build(name, overrides)


def test_every_scenario_accepts_the_common_overrides():
    keys = {"sim.duration", "sim.dt_control", "environment.stiffness",
            "sensors.force_noise_std", "plant.payload_mass"}
    names = [n for n in registry.names() if n.startswith("du-zhu/")]
    assert len(names) == 22        # 11 and their realistic twins
    for n in names:
        assert keys <= {p.key for p in registry.describe(n)}, n


# ------------------------------------------------------------------ observers
@pytest.mark.parametrize("cls", [JointTorqueObserver, MomentumObserver])
def test_observer_recovers_a_static_contact_force(cls):
    """At rest with τ = G + Jᵀf the contact torque is Jᵀf: both observers converge to f."""
    r = robots.get("planar-2dof")
    q = r.inverse_kinematics(np.array([1.2, 0.1]), np.array([-0.5, 1.5]))
    f = np.array([1.5, -0.4])
    tau = r.gravity(q) + r.jacobian(q).T @ f
    obs = cls(r, 50.0)
    obs.reset(q, np.zeros(2))
    for _ in range(400):
        est = obs.update(q, np.zeros(2), tau, 1e-3)
    np.testing.assert_allclose(est, f, atol=1e-6)


@pytest.mark.parametrize("arm", ["planar-2dof", "reconfigurable-3dof"])
def test_the_compiled_momentum_update_is_the_numpy_form(rng, arm):
    """``MomentumObserver.update`` in one compiled call (``estimators/momentum_compiled``)
    against its numpy form: ``τ̂_c`` and the integral within 1e-12 of their scale over 500
    random ticks (the products' sums in another order)."""
    r = robots.get(arm)
    q0 = r.neutral() + 0.3
    fast, slow = MomentumObserver(r, 80.0), MomentumObserver(r, 80.0)
    slow.compiled = False
    for obs in (fast, slow):
        obs.reset(q0, np.full(r.nq, 0.2))
    for _ in range(500):
        q, v = q0 + rng.normal(0, 0.2, r.nq), rng.normal(0, 1.0, r.nq)
        tau = rng.normal(0, 20.0, r.nq)
        a, b = fast.update(q, v, tau, 1e-3), slow.update(q, v, tau, 1e-3)
        for x, y in ((a, b), (fast.tau_c, slow.tau_c), (fast._w, slow._w)):
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-12 * max(1.0, np.abs(y).max()))


def test_momentum_observer_sees_no_force_in_free_motion():
    """Free-space motion under an arbitrary torque: the full-model residual stays ≈ 0."""
    from forcelab.plants import ModelPlant

    r = robots.get("planar-2dof")
    plant = ModelPlant(r)
    q0 = np.array([-0.5, 1.5])
    plant.reset(q0)
    obs = MomentumObserver(r, 100.0)
    obs.reset(q0, np.zeros(2))
    worst = 0.0
    for k in range(1000):
        tau = r.gravity(plant.q) + np.array([2.0 * np.sin(3e-3 * k), np.cos(5e-3 * k)])
        plant.step(tau, 1e-3, 2)
        worst = max(worst, np.abs(obs.update(plant.q, plant.v, tau, 1e-3)).max())
    assert worst < 0.05


# ------------------------------------------------------------ decentralization
def _meas(q, v, tau):
    return Measurement(0.0, q, v, tau, np.zeros(2), np.zeros(0))


@pytest.mark.parametrize("make", [lambda r: DecentralizedHybridRBF(r, force_axes=[0]),
                                  lambda r: ImpedanceFuzzyForce(r, force_axes=[0])])
def test_changing_another_directions_signals_leaves_a_subsystem_command_unchanged(make):
    """Two controllers see the same arm state; only the Y reference differs. The X (force)
    subsystem's command must be identical, tick after tick; the Y command must differ."""
    r = robots.get("planar-2dof")
    a, b = make(r), make(r)
    a.reset(1e-3)
    b.reset(1e-3)
    assert len(a.subsystems) == 2 and a.subsystems[0] is not a.subsystems[1]
    q, v = np.array([-0.6, 1.6]), np.array([0.1, -0.2])
    for k in range(50):
        t = 1e-3 * k
        m = _meas(q + 0.01 * np.sin(t), v, np.array([1.0, 0.5]))
        ra = Reference(np.array([1.2, 0.1]), np.zeros(2), np.zeros(2), np.array([1.0, 0.0]))
        rb = Reference(np.array([1.2, -0.3]), np.array([0.0, 0.4]), np.array([0.0, 2.0]),
                       np.array([1.0, 0.0]))
        a.step(t, m, ra)
        b.step(t, m, rb)
        assert a.F[0] == b.F[0]
    assert a.F[1] != b.F[1]


def test_subsystem_depends_only_on_its_arguments():
    """A subsystem is a pure function of its own direction's signals (plus F_u)."""
    s1, s2 = (HybridSubsystem("force", HybridGains(), RBFForceSoftSensor()) for _ in range(2))
    for k in range(20):
        args = (1e-3, 1.2 + 1e-4 * k, 0.01, 1.2, 0.0, 1.0 + 0.1 * k, 0.3)
        assert s1.step(*args) == s2.step(*args)


# ------------------------------------------------------------ scenario claims
@pytest.fixture(scope="module")
def runs():
    out = {}
    for arm in ARMS:
        for m in COLUMNS:
            out[(arm, m)] = forcelab.run(scenario_name(m, arm))
    return out


@pytest.fixture(scope="module")
def claim_runs(runs):
    """The report's run cache, seeded with the module's runs (the same default runs)."""
    return RunCache(SCENARIOS, known={(scenario_name(m, arm), "model"): r
                                      for (arm, m), r in runs.items()})


@pytest.mark.slow
@pytest.mark.parametrize("claim", CLAIMS, ids=lambda c: c.id)
def test_paper_claim_has_its_documented_verdict(claim, claim_runs):
    """The page's verdict (forcelab.report.claims.judge, exact model) is the documented one
    (docs/du-zhu.md, "The claims")."""
    out = judge(claim, claim_runs)
    assert out.verdict == claim.expected, out.measured
    assert_pinned(claim, out)     # and its measured values, within ×2 (tests/claim_pins.py)


@pytest.fixture(scope="module")
def errs(runs):
    return {k: errors(r) for k, r in runs.items()}


@pytest.mark.slow
def test_scenarios_log_true_force_and_estimate(runs):
    for (arm, m), r in runs.items():
        fa = r.meta["force_axes"]
        assert r.t[-1] == pytest.approx(10.0)
        assert np.all(np.isfinite(r.f_est[:, fa])) and np.all(np.isfinite(r.f_contact))
        assert r.f_contact[:, fa].max() > 0.5, (arm, m)  # the arm does press on the surface


#: Measured max |e_x| after 1 s [m] (true tip position; docs/du-zhu.md). Each test bound is
#: twice the measured value.
MAX_POSITION_AFTER_1S = {
    "2dof": {"method1": 0.048, "method2": 0.0028, "observer": 2.4e-4,
             "method1-improved": 2.4e-4, "method2-improved": 0.0028},
    "3dof": {"method1": 1.6e-4, "method2": 1.0e-3, "observer": 1.6e-4,
             "method1-improved": 1.6e-4, "method2-improved": 1.0e-3},
}


@pytest.mark.slow
@pytest.mark.parametrize("arm", ARMS)
def test_position_errors_are_bounded_and_shrink_after_one_second(errs, arm):
    for m in COLUMNS:
        e = errs[(arm, m)]
        assert e["max_position_after_1s"] < 2 * MAX_POSITION_AFTER_1S[arm][m], m
        if (arm, m) == ("2dof", "method1"):
            # honest: the faithful Method 1 leaves the wall (its force loop regulates F̂, not
            # f) and the free arm's Y error then grows: bounded, but it does not shrink
            assert e["rms_position_after_1s"] > e["rms_position"]
        else:
            assert e["rms_position_after_1s"] <= e["rms_position"] + 1e-12, m


@pytest.mark.slow
@pytest.mark.parametrize("arm", ARMS)
def test_force_errors_shrink_with_a_force_informed_estimate(errs, arm):
    """Observer baseline and improved variants: the true force error is bounded after 1 s
    (bounds: twice the measured RMS [N], 2-DOF / 3-DOF)."""
    measured = {"observer": (0.113, 0.0105), "method1-improved": (0.0085, 0.0049),
                "method2-improved": (0.017, 0.039)}
    for m, values in measured.items():
        e = errs[(arm, m)]
        assert e["rms_force_after_1s"] < 2 * values[ARMS.index(arm)], m
        assert e["rms_force_after_1s"] < e["rms_force"], m


@pytest.mark.slow
@pytest.mark.parametrize("arm", ARMS)
def test_faithful_soft_sensors_do_not_track_the_true_force(errs, arm):
    """Honest measured behaviour: Eq. (6)/(13-e) learn from s/σ, not force. The faithful
    estimates are off by tens of newtons and the true force is not regulated. Bounds ±20 %
    around the measured RMS after 1 s (the same to 6 digits on SkylakeX, Haswell and
    Sandybridge)."""
    measured = {  # (estimate error, force error) [N]
        ("2dof", "method1"): (27.03, 28.41), ("2dof", "method2"): (55.21, 55.62),
        ("3dof", "method1"): (20.08, 20.09), ("3dof", "method2"): (76.69, 77.14)}
    for m in ("method1", "method2"):
        e = errs[(arm, m)]
        est, force = measured[(arm, m)]
        assert 0.8 * est < e["rms_estimate_after_1s"] < 1.2 * est, (m, e)
        assert 0.8 * force < e["rms_force_after_1s"] < 1.2 * force, (m, e)


@pytest.mark.slow
@pytest.mark.parametrize("arm", ARMS)
def test_improved_soft_sensors_converge_to_the_true_force(errs, arm):
    for m in ("method1-improved", "method2-improved"):   # measured 3.5-5.2 mN
        assert errs[(arm, m)]["rms_estimate_after_1s"] < 0.01, m
        assert (errs[(arm, m)]["rms_estimate_after_1s"]
                < 0.5 * errs[(arm, "observer")]["rms_estimate_after_1s"]), m


@pytest.mark.slow
@pytest.mark.parametrize("arm", ARMS)
def test_table1_ordering_as_measured(errs, arm):
    """Claimed: Method 2 < Method 1 < observer, in position and in force. Measured on true
    signals (see docs/du-zhu.md): the faithful methods reverse it in force (observer <
    Method 1 < Method 2); with the improved soft sensors Method 1 < Method 2 in force over
    0-10 s, Method 1 beats the observer once the start-up transient is over, and Method 2
    (no integral action in its motion loop) is the worst in position."""
    e = {m: errs[(arm, m)] for m in COLUMNS}
    f = {m: e[m]["iae_force"] for m in COLUMNS}
    assert f["observer"] < f["method1"] < f["method2"]
    assert f["method1-improved"] < f["method2-improved"]
    assert e["method1-improved"]["rms_force_after_1s"] < e["observer"]["rms_force_after_1s"]
    p = {m: e[m]["iae_position"] for m in COLUMNS}
    assert p["method2-improved"] > 2 * p["method1-improved"]
    assert p["method2"] > 2 * p["observer"]


@pytest.mark.slow
def test_observer_error_is_largest_at_the_start(runs):
    for arm in ARMS:
        r = runs[(arm, "observer")]
        fa = r.meta["force_axes"]
        e = np.abs(r.f_est[:, fa] - r.f_contact[:, fa])[:, 0]
        early, late = e[r.t <= 0.5], e[r.t >= 1.0]
        assert np.sqrt(np.mean(early**2)) > 4 * np.sqrt(np.mean(late**2))


@pytest.mark.slow
def test_transition_impact_method1_vs_smooth_method2(claim_runs):
    rows = {row[0]: row for row in transition_rows(claim_runs)}
    peak = {k: v[2] for k, v in rows.items()}
    assert peak["Method 1"] > 10.0  # §3.1.2: an impact force on contact
    assert peak["Method 2 improved"] < 0.5 * peak["Method 1 improved"]  # §3.2.3 smooth
    assert peak["Method 2 improved"] < 5.0


def test_transition_rejects_an_unknown_method():
    with pytest.raises(ValueError, match="transition method"):
        registry.build("du-zhu/transition-2dof", {"transition.method": "method3"})
