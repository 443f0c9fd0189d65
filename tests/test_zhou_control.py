"""Paper B §5 claims, checked on the plant's TRUE signals (joint angles, λ, link torque)."""

import numpy as np
import pytest

from forcelab.controllers.nonfragile_hinf import NonFragileHinfDecentralized
from forcelab.scenarios import build, run
from forcelab.sim.simulate import SimulationDiverged
from forcelab.studies.zhou.report import (
    equivalent_torques,
    joint_reference,
    torque_estimation_error,
)
from forcelab.studies.zhou.scenarios import ZhouAImprovedConfig, ZhouBImprovedConfig
from zhou_runs import DUR, assert_same_controller_for_both, run_both
from zhou_runs import late_max as _late

pytestmark = pytest.mark.slow


def _gravity_bias_b(cfg):
    """Configuration b's unadapted load: link 2's gravity torque ``m2 g (l2/2) cos q2`` [N m]
    at ``q2 = arccos((r − l1)/l2)`` (joint 2 never moves, so its ``s`` is 0 and nothing adapts
    to it), and the force error it makes over the lever ``l2 sin q2`` [N]."""
    (l1, l2), m2 = cfg.robot.lengths, cfg.robot.masses[1]
    q2 = np.arccos((cfg.task.radius - l1) / l2)
    tau = m2 * 9.81 * l2 / 2 * np.cos(q2)
    return tau, tau / (l2 * np.sin(q2))


@pytest.fixture(scope="module")
def shared_runs():
    """The same gains dataclass and the same synthesis build the controller of both
    configurations (the constraint, known by Assumption 2, is the only difference)."""
    ca, cb = ZhouAImprovedConfig(), ZhouBImprovedConfig()
    assert (ca.controller, ca.synthesis, ca.drive, ca.sim) == (cb.controller, cb.synthesis,
                                                              cb.drive, cb.sim)
    return run_both("zhou/config-a-improved", "zhou/config-b-improved")


def test_one_controller_tracks_both_configurations(shared_runs):
    out = shared_runs
    assert_same_controller_for_both(out, NonFragileHinfDecentralized)
    res, setup = out["a"]
    e = res.q - joint_reference(setup.reference, res.t)
    # Measured: 0.0329 / 0.0520 rad on a 1.41 rad, 0.5 Hz trajectory (Figs. 6 "overlap" is not
    # met), the same to 1e-12 on SkylakeX, Haswell and Sandybridge.
    assert np.all((0.9 * np.array([0.0329, 0.0520]) < _late(res, e))
                  & (_late(res, e) < 1.1 * np.array([0.0329, 0.0520]))), _late(res, e)
    res, setup = out["b"]
    e = res.q - joint_reference(setup.reference, res.t)
    assert 0.0052 < _late(res, e)[0] < 0.0064         # measured 0.00581 rad
    assert _late(res, e)[1] < 1e-6                    # q2 held by the cylinder (measured 0.0)


def test_force_error_measured_bounds(shared_runs):
    """The paper's < 0.01 N does not hold; the measured errors and their cause (docs/zhou.md)."""
    out = shared_runs
    res, _ = out["b"]
    fe = res.f_contact - res.f_des
    # Configuration b: the peak is the link-2 gravity torque (m2 g l2/2 cos q2 = 2.45 N m)
    # over the lever l2 sin q2 = 2.83 N (measured 2.8319 N), reached where the yaw speed, and
    # with it the centrifugal load that makes the oscillating part, vanishes.
    assert _late(res, fe)[0] == pytest.approx(_gravity_bias_b(ZhouBImprovedConfig())[1],
                                              rel=1e-3)
    res, _ = out["a"]
    fe = res.f_contact - res.f_des
    # Configuration a: measured 55.9 N (6 s run; 58 N over 10 s), the normal component of the
    # joint loop's tracking torque and model residual, which nothing in the design regulates.
    assert 50.3 < _late(res, fe)[0] < 61.5            # measured 55.890 N on all three kernels
    assert np.all(np.isfinite(fe))


def test_equivalent_torque_error_bounded_not_zero(shared_runs):
    res, setup = shared_runs["b"]
    tau_eq, tau_d = equivalent_torques(res, setup.plant.environment)
    err = _late(res, tau_eq - tau_d)
    assert err[0] < 1e-9                 # joint 1 is tangent to the cylinder: J_φ[0] = 0
    # joint 2: the unadapted gravity torque above (measured 2.4525 N m)
    assert err[1] == pytest.approx(_gravity_bias_b(ZhouBImprovedConfig())[0], rel=1e-3)


def test_torque_estimate_rms_bounded():
    """RMS of Eq. (14)'s ``τ̂_f`` against the true link torque, 2 s, per joint. The error is the
    torsional damping ``d_f Δθ̇`` that Eq. (14) does not model. Measured (the same to 1e-12 on
    SkylakeX, Haswell and Sandybridge): b 0.1565 / 0.0515 N m, a 1.967 / 0.919 N m; ±10 %."""
    for name, measured in (("zhou/config-b-improved", [0.1565, 0.0515]),
                           ("zhou/config-a-improved", [1.967, 0.919])):
        rms = torque_estimation_error(run(name, {"sim.duration": 2.0}))
        assert np.all((0.9 * np.array(measured) < rms) & (rms < 1.1 * np.array(measured))), \
            (name, rms)


def test_faithful_section5_gains_configuration_b_tracks():
    res = run("zhou/config-b", {"sim.duration": 4.0})
    e = res.q - joint_reference(build("zhou/config-b").reference, res.t)
    assert 0.0066 < _late(res, e)[0] < 0.0081      # measured 0.00735 rad


def test_faithful_section5_gains_configuration_a_diverges():
    """§5's η_h = 500 on our certificate's s: configuration a leaves its track and blows up.

    Whether it trips the generic 200 rad/s bound is chaotic (5.13 s SkylakeX, 5.22 s Haswell,
    6.18 s Sandybridge on an Intel machine; never within 10 s on an AMD EPYC); the growth
    before it is not: max |q − q_d| is 0.36 rad over the first 3 s and 1.04 rad over 3–4 s
    on every kernel, and Paper B's 20 rad/s bound (``sim.max_speed``) trips at 3.95 s
    (measured under Haswell and Sandybridge alike)."""
    with pytest.raises(SimulationDiverged) as info:
        run("zhou/config-a", {"sim.duration": 8.0})
    assert 3.8 < info.value.t < 4.1                                # measured 3.953 s
    r = info.value.result
    err = np.abs(r.q - r.q_des).max(axis=1)
    assert 0.32 < err[r.t < 3.0].max() < 0.40                      # measured 0.3604 rad
    assert 0.94 < err[(r.t >= 3.0) & (r.t < 4.0)].max() < 1.15     # measured 1.0416 rad


def test_printed_gains_diverge_immediately():
    with pytest.raises(SimulationDiverged) as info:
        run("zhou/config-a-printed-gains", {"sim.duration": 1.0})
    assert 0.003 <= info.value.t <= 0.008          # measured 0.005 s (20 rad/s bound)


def test_controller_bad_inputs():
    import dataclasses

    from scipy.linalg import expm

    from forcelab import robots
    from forcelab.controllers.nonfragile_hinf import DOFDesign, NonFragileHinfGains
    from forcelab.environments import config_a_plane
    from forcelab.studies.zhou.problem import ZHOU_PRINTED_GAINS
    from forcelab.transmissions import HarmonicDrive

    robot, drive, plane = robots.get("config-a"), HarmonicDrive(), config_a_plane()
    design = DOFDesign(ZHOU_PRINTED_GAINS, np.eye(4), np.eye(4), 1.0)
    gains = NonFragileHinfGains()
    with pytest.raises(ValueError, match="Y must be"):
        DOFDesign(ZHOU_PRINTED_GAINS, np.eye(3), np.eye(4), 1.0)
    with pytest.raises(ValueError, match="leak"):
        DOFDesign(ZHOU_PRINTED_GAINS, np.eye(4), np.eye(4), 0.0)
    kw = {"drive": drive, "design": design, "constraint": plane}
    with pytest.raises(ValueError, match="g_min"):
        NonFragileHinfDecentralized(robot, NonFragileHinfGains(g0=(0.0,)), **kw)
    with pytest.raises(ValueError, match="eta_h"):
        NonFragileHinfDecentralized(robot, NonFragileHinfGains(eta_h=-1.0), **kw)
    with pytest.raises(ValueError, match="NonFragileHinfGains"):
        NonFragileHinfDecentralized(robot, dataclasses.asdict(gains), **kw)
    with pytest.raises(ValueError, match="HarmonicDrive"):
        NonFragileHinfDecentralized(robot, gains, **(kw | {"drive": None}))
    with pytest.raises(ValueError, match="jacobian"):
        NonFragileHinfDecentralized(robot, gains, **(kw | {"constraint": plane.jacobian}))
    with pytest.raises(ValueError, match="nq=3"):
        NonFragileHinfDecentralized(robots.get("reconfigurable-3dof"), gains, **kw)
    with pytest.raises(TypeError):  # the old positional order fails loudly
        NonFragileHinfDecentralized(robot, drive, gains, design, plane)
    c = NonFragileHinfDecentralized(robot, gains, **kw)
    assert isinstance(vars(NonFragileHinfDecentralized)["diag_names"], property)
    assert len(c.diag_names) == 6 * robot.nq and c.diag_names[:2] == ("s1", "s2")
    with pytest.raises(ValueError, match="dt"):
        c.reset(0.0)
    # reset(dt) discretises Eq. (39) for the period it is given (ZOH: Φ = e^{A_Δ dt}).
    A = design.loop_gains().Ac
    for dt in (1e-3, 5e-4):
        c.reset(dt)
        np.testing.assert_allclose(c._Phi, expm(A * dt), rtol=1e-12)


def test_controller_section_is_the_gains_dataclass():
    """The ``controller`` section is the gains the controller is built from: its dotted keys
    reach it, and the plant's objects never do."""
    from forcelab import scenarios
    from forcelab.controllers.nonfragile_hinf import NonFragileHinfGains, NonFragileHinfHybridGains

    for name in scenarios.names():
        if name.startswith("zhou/"):
            cfg = scenarios.config(name)
            assert isinstance(cfg.controller, NonFragileHinfGains), name
            keys = {p.key for p in scenarios.describe(name)}
            assert {"controller.eta_h", "controller.force_gain", "synthesis.leak"} <= keys
            assert ("controller.estimate" in keys) == isinstance(cfg.controller,
                                                                  NonFragileHinfHybridGains)
    setup = build("zhou/config-b", {"controller.eta_h": "0.05", "controller.g0": "(0.4, 1.5)"})
    c = setup.controller
    assert c.gains.eta_h == 0.05 and c.eta[2] == 0.05 and c.g0.tolist() == [0.4, 1.5]
    assert c.robot is not setup.plant.robot and c.constraint is not setup.plant.environment


def test_force_improved_variant_reduces_the_force_error(shared_runs):
    """Ours, not the paper's: a force loop on the Eq. (15) estimate with τ_fo recorded in free
    space. Measured (6 s, last 2 s): b 0.051 N, a 6.1 N — still above 0.01 N — against the
    ``-improved`` loop's 2.83 N and 55.9 N without it."""
    for label, name, lo, hi in (("b", "zhou/config-b-force-improved", 0.046, 0.056),  # 0.0511
                                ("a", "zhou/config-a-force-improved", 5.5, 6.7)):     # 6.116
        res = run(name, {"sim.duration": DUR})
        err = _late(res, res.f_contact - res.f_des)[0]
        base, _ = shared_runs[label]
        assert lo < err < hi, (name, err)
        assert err < 0.2 * _late(base, base.f_contact - base.f_des)[0]


def test_free_space_table_bad_input():
    from forcelab.estimators import FreeSpaceTorqueTable

    with pytest.raises(ValueError, match="increasing"):
        FreeSpaceTorqueTable([0.0, 0.0], [[1.0], [2.0]])
    with pytest.raises(ValueError, match="finite"):
        FreeSpaceTorqueTable([0.0, 1.0], [[1.0], [np.nan]])
    tab = FreeSpaceTorqueTable([0.0, 1.0], [[0.0, 2.0], [1.0, 4.0]])
    np.testing.assert_allclose(tab(0.5), [0.5, 3.0])
