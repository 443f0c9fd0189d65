"""Paper B, our hybrid variant (``zhou/config-*-hybrid``): the force claim on TRUE λ."""

import dataclasses

import numpy as np
import pytest

from forcelab.controllers.nonfragile_hinf import NonFragileHinfHybrid
from forcelab.studies.zhou.report import joint_reference
from forcelab.studies.zhou.scenarios import (
    AdaptiveImproved,
    HybridImproved,
    ZhouAHybridConfig,
    ZhouBHybridConfig,
    make_controller,
    task_a,
)
from zhou_runs import LATE, assert_same_controller_for_both, run_both
from zhou_runs import late_max as _late

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def hybrid_runs():
    """The same hybrid gains and the same synthesis build the controller of both
    configurations."""
    ca, cb = ZhouAHybridConfig(), ZhouBHybridConfig()
    assert (ca.controller, ca.synthesis, ca.drive, ca.sim) == (cb.controller, cb.synthesis,
                                                              cb.drive, cb.sim)
    return run_both("zhou/config-a-hybrid", "zhou/config-b-hybrid")


def test_hybrid_joint_loop_has_the_improved_adaptation_gains():
    for k in ("eta_f", "eta_g", "eta_h", "lam"):
        assert getattr(HybridImproved(), k) == getattr(AdaptiveImproved(), k), k


def test_true_force_error_below_paper_bound_on_both(hybrid_runs):
    """The paper's < 0.01 N, on f_contact (the plant's multiplier), last 2 s. Measured (6 s):
    a 0.0088 N, b 8.1e-5 N."""
    out = hybrid_runs
    assert_same_controller_for_both(out, NonFragileHinfHybrid)
    fa = _late(out["a"][0], out["a"][0].f_contact - out["a"][0].f_des)[0]
    fb = _late(out["b"][0], out["b"][0].f_contact - out["b"][0].f_des)[0]
    print(f"hybrid force error a {fa:.3g} N, b {fb:.3g} N")
    assert fa < 0.01, fa
    assert fb < 1.6e-4, fb


def test_force_estimate_tracks_true_multiplier(hybrid_runs):
    """λ̂ from torsion + link inverse dynamics against the plant's λ (not against itself).
    Measured (last 2 s): a 5.3e-4 N, b 2.0e-5 N."""
    for label, lo, hi in (("a", 2.5e-4, 1e-3), ("b", 1e-5, 4e-5)):
        res = hybrid_runs[label][0]
        err = _late(res, res.f_est - res.f_contact)[0]
        print(f"hybrid estimate error {label} {err:.3g} N")
        assert lo < err < hi, (label, err)


def test_hybrid_positions_track(hybrid_runs):
    """The tangential joint loop is Paper B's: config a stays at 0.03–0.05 rad (as improved)."""
    res, setup = hybrid_runs["a"]
    e = _late(res, res.q - joint_reference(setup.reference, res.t))
    assert np.all(e < [0.05, 0.08]), e
    res, setup = hybrid_runs["b"]
    e = _late(res, res.q - joint_reference(setup.reference, res.t))
    assert e[0] < 0.01 and e[1] < 1e-6, e


def test_hybrid_bad_inputs():
    from forcelab import robots
    from forcelab.controllers.nonfragile_hinf import NonFragileHinfGains
    from forcelab.environments import config_a_plane

    cfg = ZhouAHybridConfig()

    def with_gains(**kw):
        return dataclasses.replace(cfg, controller=dataclasses.replace(cfg.controller, **kw))

    with pytest.raises(ValueError, match="force_gain"):
        make_controller(with_gains(force_gain=0.0), task_a)
    with pytest.raises(ValueError, match="estimate"):
        make_controller(with_gains(estimate="magic"), task_a)
    c = make_controller(cfg, task_a)
    robot, drive, plane = robots.get("config-a"), c.drive, config_a_plane()
    with pytest.raises(ValueError, match="NonFragileHinfHybridGains"):
        NonFragileHinfHybrid(robot, NonFragileHinfGains(), drive=drive, design=c.design,
                             constraint=plane)

    class NoJdot:
        jacobian = staticmethod(plane.jacobian)

    with pytest.raises(ValueError, match="jdot_v"):
        NonFragileHinfHybrid(robot, cfg.controller, drive=drive, design=c.design,
                             constraint=NoJdot())
    with pytest.raises(ValueError, match="nq"):
        NonFragileHinfHybrid(robots.get("reconfigurable-3dof"), cfg.controller, drive=drive,
                             design=c.design, constraint=plane)


def test_inverse_dynamics_estimate_variant_is_worse_but_bounded():
    """The general reading of Eq. (15) (measured q̈) measures the two-sample mean of λ, not
    the sampled λ: measured 0.0066 N of estimate error and 0.0095 N of force error on a."""
    from forcelab.scenarios import run

    res = run("zhou/config-a-hybrid", {"sim.duration": 4.0,
                                       "controller.estimate": "inverse-dynamics"})
    w = res.t >= res.t[-1] - LATE
    est = np.abs(res.f_est - res.f_contact)[w].max()
    fe = np.abs(res.f_contact - res.f_des)[w].max()
    assert 0.004 < est < 0.01 and fe < 0.012, (est, fe)
