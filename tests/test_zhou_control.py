"""Paper B §5 claims, checked on the plant's TRUE signals (joint angles, λ, link torque)."""

import numpy as np
import pytest

from forcelab.studies.zhou.report import (equivalent_torques, joint_reference,
                                          torque_estimation_error)
from forcelab.scenarios import build, run
from forcelab.studies.zhou.scenarios import ZhouAImprovedConfig, ZhouBImprovedConfig, make_controller
from forcelab.sim.simulate import SimulationDiverged
from zhou_runs import DUR, run_both
from zhou_runs import late_max as _late

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def shared_runs():
    """ONE controller object, built once with one parameter set, runs both configurations."""
    ca = ZhouAImprovedConfig()
    cb = ZhouBImprovedConfig()
    assert (ca.controller, ca.synthesis, ca.drive, ca.sim) == (cb.controller, cb.synthesis,
                                                              cb.drive, cb.sim)
    ctrl = make_controller(ca)
    return ctrl, run_both(ctrl, ca, cb)


def test_one_controller_tracks_both_configurations(shared_runs):
    ctrl, out = shared_runs
    assert out["a"][1].controller is ctrl and out["b"][1].controller is ctrl
    res, setup = out["a"]
    e = res.q - joint_reference(setup.reference, res.t)
    # Measured: ~0.03 / 0.05 rad on a 1.41 rad, 0.5 Hz trajectory (Figs. 6 "overlap" is not met).
    assert np.all(_late(res, e) < [0.06, 0.08])
    res, setup = out["b"]
    e = res.q - joint_reference(setup.reference, res.t)
    assert _late(res, e)[0] < 0.01 and _late(res, e)[1] < 1e-6   # q2 held by the cylinder


def test_force_error_measured_bounds(shared_runs):
    """The paper's < 0.01 N does not hold; the measured bounds and their cause (docs/zhou.md)."""
    _, out = shared_runs
    res, _ = out["b"]
    fe = res.f_contact - res.f_des
    late = _late(res, fe)[0]
    # Configuration b: bounded by ≈ 2.83 N = link-2 gravity torque (m2 g l2/2 cos q2 = 2.45 N m)
    # over the lever l2 sin q2 (joint 2 never moves, so nothing adapts to it), plus the
    # centrifugal load of the yaw motion.
    assert 0.01 < late < 3.5
    res, _ = out["a"]
    fe = res.f_contact - res.f_des
    assert 0.01 < _late(res, fe)[0] < 100.0
    assert np.all(np.isfinite(fe))


def test_equivalent_torque_error_bounded_not_zero(shared_runs):
    _, out = shared_runs
    res, setup = out["b"]
    tau_eq, tau_d = equivalent_torques(res, setup.plant.environment)
    err = _late(res, tau_eq - tau_d)
    assert err[0] < 1e-9                 # joint 1 is tangent to the cylinder: J_φ[0] = 0
    assert 0.01 < err[1] < 3.0           # joint 2: the gravity bias above, times the lever


def test_torque_estimate_rms_bounded():
    for name, bound in (("zhou/config-b-improved", 0.3), ("zhou/config-a-improved", 3.0)):
        rms = torque_estimation_error(run(name, {"sim.duration": 2.0}))
        assert np.all(rms < bound), (name, rms)
        assert np.all(rms > 0)          # the torsional damping is invisible to Eq. (14)


def test_faithful_section5_gains_configuration_b_tracks():
    res = run("zhou/config-b", {"sim.duration": 4.0})
    e = res.q - joint_reference(build("zhou/config-b").reference, res.t)
    assert _late(res, e)[0] < 0.01


def test_faithful_section5_gains_configuration_a_diverges():
    """§5's η_h = 500 on our certificate's s: configuration a blows up (measured ≈ 5.1 s)."""
    with pytest.raises(SimulationDiverged) as info:
        run("zhou/config-a", {"sim.duration": DUR})
    assert 3.0 < info.value.t < DUR


def test_printed_gains_diverge_immediately():
    with pytest.raises(SimulationDiverged) as info:
        run("zhou/config-a-printed-gains", {"sim.duration": 1.0})
    assert info.value.t < 0.1


def test_controller_bad_inputs():
    from forcelab.controllers.nonfragile_hinf import NonFragileHinfDecentralized
    from forcelab.synthesis import ZHOU_PRINTED_GAINS
    from forcelab.transmissions import HarmonicDrive

    Y = N = np.eye(4)
    with pytest.raises(ValueError, match="g_min"):
        NonFragileHinfDecentralized(ZHOU_PRINTED_GAINS, Y, N, HarmonicDrive(), 1e-3, g0=0.0)
    with pytest.raises(ValueError, match="Y must be"):
        NonFragileHinfDecentralized(ZHOU_PRINTED_GAINS, np.eye(3), N, HarmonicDrive(), 1e-3)
    with pytest.raises(ValueError, match="dt"):
        NonFragileHinfDecentralized(ZHOU_PRINTED_GAINS, Y, N, HarmonicDrive(), 0.0)
    c = NonFragileHinfDecentralized(ZHOU_PRINTED_GAINS, Y, N, HarmonicDrive(), 1e-3)
    with pytest.raises(ValueError, match="set_constraint"):
        c.step(0.0, None, None)


def test_force_improved_variant_reduces_the_force_error():
    """Ours, not the paper's: a force loop on the Eq. (15) estimate with τ_fo recorded in free
    space. Measured (10 s): config b ≈ 0.05 N, config a ≈ 5 N — still above 0.01 N."""
    for name, bound in (("zhou/config-b-force-improved", 0.1),
                        ("zhou/config-a-force-improved", 7.0)):
        res = run(name, {"sim.duration": DUR})
        fe = res.f_contact - res.f_des
        assert 0.01 < _late(res, fe)[0] < bound, (name, _late(res, fe))


def test_free_space_table_bad_input():
    from forcelab.estimators import FreeSpaceTorqueTable

    with pytest.raises(ValueError, match="increasing"):
        FreeSpaceTorqueTable([0.0, 0.0], [[1.0], [2.0]])
    with pytest.raises(ValueError, match="finite"):
        FreeSpaceTorqueTable([0.0, 1.0], [[1.0], [np.nan]])
    tab = FreeSpaceTorqueTable([0.0, 1.0], [[0.0, 2.0], [1.0, 4.0]])
    np.testing.assert_allclose(tab(0.5), [0.5, 3.0])
