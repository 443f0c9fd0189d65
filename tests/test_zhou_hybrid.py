"""Paper B, our hybrid variant (``zhou/config-*-hybrid``): the force claim on TRUE λ."""

import numpy as np
import pytest

from forcelab.studies.zhou.report import joint_reference
from forcelab.studies.zhou.scenarios import ZhouAHybridConfig, ZhouBHybridConfig, make_controller
from zhou_runs import LATE, run_both
from zhou_runs import late_max as _late

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def hybrid_runs():
    """ONE hybrid controller object, one parameter set, both configurations."""
    ca, cb = ZhouAHybridConfig(), ZhouBHybridConfig()
    assert (ca.controller, ca.synthesis, ca.drive, ca.sim, ca.hybrid) == (
        cb.controller, cb.synthesis, cb.drive, cb.sim, cb.hybrid)
    ctrl = make_controller(ca, force_gain=ca.hybrid.force_gain, hybrid=True,
                           estimate=ca.hybrid.estimate)
    return ctrl, run_both(ctrl, ca, cb)


def test_true_force_error_below_paper_bound_on_both(hybrid_runs):
    """The paper's < 0.01 N, on f_contact (the plant's multiplier), last 2 s."""
    ctrl, out = hybrid_runs
    assert out["a"][1].controller is ctrl and out["b"][1].controller is ctrl
    fa = _late(out["a"][0], out["a"][0].f_contact - out["a"][0].f_des)[0]
    fb = _late(out["b"][0], out["b"][0].f_contact - out["b"][0].f_des)[0]
    print(f"hybrid force error a {fa:.3g} N, b {fb:.3g} N")
    assert fa < 0.01, fa
    assert fb < 3e-4, fb


def test_force_estimate_tracks_true_multiplier(hybrid_runs):
    """λ̂ from torsion + link inverse dynamics against the plant's λ (not against itself)."""
    _, out = hybrid_runs
    for label, bound in (("a", 2e-3), ("b", 2e-4)):
        res = out[label][0]
        err = _late(res, res.f_est - res.f_contact)[0]
        print(f"hybrid estimate error {label} {err:.3g} N")
        assert 0 < err < bound, (label, err)


def test_hybrid_positions_track(hybrid_runs):
    """The tangential joint loop is Paper B's: config a stays at 0.03–0.06 rad (as improved)."""
    _, out = hybrid_runs
    res, setup = out["a"]
    e = _late(res, res.q - joint_reference(setup.reference, res.t))
    assert np.all(e < [0.05, 0.08]), e
    res, setup = out["b"]
    e = _late(res, res.q - joint_reference(setup.reference, res.t))
    assert e[0] < 0.01 and e[1] < 1e-6, e


def test_hybrid_bad_inputs():
    from forcelab import robots
    from forcelab.environments import config_a_plane

    cfg = ZhouAHybridConfig()
    with pytest.raises(ValueError, match="force_gain"):
        make_controller(cfg, force_gain=0.0, hybrid=True)
    c = make_controller(cfg, force_gain=100.0, hybrid=True)
    with pytest.raises(ValueError, match="estimate"):
        make_controller(cfg, force_gain=100.0, hybrid=True, estimate="magic")
    with pytest.raises(ValueError, match="set_task"):
        c.step(0.0, None, None)
    env = config_a_plane()
    with pytest.raises(ValueError, match="jdot_v"):
        c.set_task(env.jacobian, None, robots.get("config-a"))
    with pytest.raises(ValueError, match="nq"):
        c.set_task(env.jacobian, env.jdot_v, robots.get("reconfigurable-3dof"))


def test_inverse_dynamics_estimate_variant_is_worse_but_bounded():
    """The general reading of Eq. (15) (measured q̈) measures the two-sample mean of λ, not
    the sampled λ: measured ≈ 0.007 N of estimate error and ≈ 0.0095 N of force error on a."""
    from forcelab.scenarios import run

    res = run("zhou/config-a-hybrid", {"sim.duration": 4.0, "hybrid.estimate": "inverse-dynamics"})
    w = res.t >= res.t[-1] - LATE
    est = np.abs(res.f_est - res.f_contact)[w].max()
    fe = np.abs(res.f_contact - res.f_des)[w].max()
    assert 0.002 < est < 0.01 and fe < 0.012, (est, fe)
