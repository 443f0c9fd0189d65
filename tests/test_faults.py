"""Fault injection (forcelab.faults): each fault does what it says on the true signals, the
sensor driver holds and flags what it cannot deliver, the controllers stop safely past their
max_stale, runs stay reproducible, and faults off change nothing."""

import math

import numpy as np
import pytest

import forcelab
from forcelab import SafeStop, SimulationDiverged, robots, simulate
from forcelab.controllers.base import Controller
from forcelab.environments import HolonomicConstraint
from forcelab.faults import RETRACTION, Faults
from forcelab.plants import ModelPlant
from forcelab.references import TrajectoryReference
from forcelab.app.faults import OUTCOMES, fault_matrix, matrix_markdown, write_fault_matrix
from forcelab.sensors import SensorDriver
from forcelab.verdicts import STATUSES

WALL = "baseline/parallel-force-wall"      # reads encoders, velocity and the wrist F/T


def setup(name=WALL, plant="model", **over):
    sc = forcelab.scenarios.get(name)
    return sc.setup(sc.configure({"sim.duration": 0.5, **over}), plant)


def spy(s):
    """Record every Measurement the controller of setup ``s`` receives."""
    seen, step = [], s.controller.step

    def recording(t, meas, ref):
        seen.append(meas)
        return step(t, meas, ref)

    s.controller.step = recording
    return seen


def window(res, start_fraction=0.5, length=0.0):
    """Tick indices of a one-off fault starting at ``start_fraction`` of the run."""
    dt = res.meta["dt_control"]
    k0 = int(np.ceil(start_fraction * (len(res) - 1) - 1e-9))
    return np.arange(k0, k0 + int(np.ceil(length / dt - 1e-9)))


def assert_same(a, b):
    assert sorted(a.signals) == sorted(b.signals)
    for k in a.signals:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


# ------------------------------------------------------------------ off, reproducible
def test_faults_off_is_identical_to_no_faults_argument():
    a = setup()
    a.faults = None
    ref = a.simulate(seed=2)
    b = setup(**{"faults.at": 0.2})                  # a section with only `at` set: off
    assert not b.faults.active
    assert_same(ref, b.simulate(seed=2))
    s = setup()
    c = simulate(s.plant, s.controller, s.reference, s.duration, s.dt_control, s.substeps,
                 seed=2, sensors=s.sensors, q0=s.q0, faults=Faults())
    assert_same(ref, c)
    assert "faults" not in c.meta


def test_same_seed_same_fault_is_bitwise_identical_and_seeds_differ():
    over = {"faults.nan_rate": 0.05, "faults.jitter": 0.2, "faults.dropout_burst": 0.01}
    a, b, c = (setup(**over).simulate(seed=s) for s in (3, 3, 4))
    assert_same(a, b)
    assert not np.array_equal(a["stale/force"], c["stale/force"])
    assert not np.array_equal(a.t, c.t)


def test_fault_randomness_leaves_the_sensor_noise_alone():
    noisy = {"sensors.force_noise_std": 0.1}
    free = setup(**noisy).simulate(seed=1)
    faulty = setup(**noisy, **{"faults.delay_ticks": 1, "faults.jitter": 0.1}).simulate(seed=1)
    assert not np.allclose(free.f_contact, faulty.f_contact)
    # f_est is this controller's measured force: the same noise draws on another truth
    np.testing.assert_allclose(faulty.f_est - faulty.f_contact, free.f_est - free.f_contact,
                               atol=1e-12)


def test_faults_are_validated():
    for bad in ({"nan_rate": 1.5}, {"jitter": 1.0}, {"delay_ticks": 1.5},
                {"torque_limit": -1.0}, {"dropout_burst": float("nan")}, {"at": 2.0}):
        with pytest.raises(ValueError, match="faults."):
            Faults(**bad)
    with pytest.raises(ValueError, match="faults.nan_rate"):
        forcelab.scenarios.get(WALL).configure({"faults.nan_rate": 2.0})
    assert Faults(delay_ticks=2.0).delay_ticks == 2 and not Faults().active


# ------------------------------------------------------------------ command path and clock
def test_delay_shifts_the_applied_command_by_k_ticks():
    res = setup(**{"faults.delay_ticks": 3}).simulate()
    np.testing.assert_array_equal(res.tau_applied[3:], res.tau[:-3])
    np.testing.assert_array_equal(res.tau_applied[:3], np.repeat(res.tau[:1], 3, axis=0))


def test_torque_limit_bounds_the_applied_and_the_true_torque():
    lim = 8.0
    res = setup(**{"faults.torque_limit": lim}).simulate()
    assert np.abs(res.tau).max() > lim                       # the controller asked for more
    assert np.abs(res.tau_applied).max() <= lim
    assert np.abs(res.tau_joint).max() <= lim + 1e-9         # true link torque (rigid joints)


def test_jitter_varies_the_true_period_and_the_controller_keeps_its_clock():
    j, res = 0.2, setup(**{"faults.jitter": 0.2}).simulate()
    dt = res.meta["dt_control"]
    periods = np.diff(res.t)
    assert periods.min() >= dt * (1 - j) - 1e-12 and periods.max() <= dt * (1 + j) + 1e-12
    assert periods.std() > 0.05 * dt
    np.testing.assert_array_equal(res.t_control, np.arange(len(res)) * dt)


# ------------------------------------------------------------------ sensors
def test_force_saturation_clips_the_measured_not_the_true_force():
    sat, s = 1.0, setup(**{"faults.force_saturation": 1.0})
    seen = spy(s)
    res = s.simulate()
    assert max(np.abs(m.f).max() for m in seen) <= sat
    assert np.abs(res.f_contact).max() > 1.5 * sat


def test_stuck_sensor_repeats_the_force_and_torque_samples_unflagged():
    s = setup(**{"faults.stuck_sensor": 0.05, "sensors.force_noise_std": 0.01})
    seen = spy(s)
    res = s.simulate()
    w = window(res, 0.5, 0.05)
    for name in ("f", "tau_joint"):
        values = np.array([getattr(seen[k], name) for k in w])
        assert np.all(values == values[0]), name
    assert not np.all(res.f_contact[w] == res.f_contact[w[0]])     # the truth moved on
    assert all(not seen[k].stale for k in w)
    after = np.array([seen[k].f for k in range(w[-1] + 1, w[-1] + 4)])
    assert not np.all(after == after[0])                            # free again


def test_dropout_burst_holds_and_flags_every_channel_and_the_loop_survives_it():
    s = setup(**{"faults.dropout_burst": 0.02})
    seen = spy(s)
    res = s.simulate()
    w = window(res, 0.5, 0.02)
    for k in w:
        assert set(seen[k].stale) == {"encoder", "velocity", "joint_torque", "force"}
        np.testing.assert_array_equal(seen[k].q, seen[w[0] - 1].q)     # the last valid one
    assert res["stale/force"].sum() == len(w)
    assert all(np.isfinite(m.q).all() and np.isfinite(m.f).all() for m in seen)
    assert np.all(np.isfinite(res.tau))


def test_nan_samples_never_reach_the_controller():
    s = setup(**{"faults.nan_rate": 0.05})
    seen = spy(s)
    res = s.simulate()
    assert sum(bool(m.stale) for m in seen) > 20
    for m in seen:
        for x in (m.q, m.v, m.tau_joint, m.f):
            assert np.isfinite(x).all()
    assert np.all(np.isfinite(res.tau)) and np.all(np.isfinite(res.f_est))


def test_a_dropout_longer_than_max_stale_stops_safely_with_the_partial_result():
    s = setup(**{"faults.dropout_burst": 0.1})
    with pytest.raises(SafeStop, match=r"ParallelForcePosition: .* silent for 51 ms > 50 ms") \
            as info:
        s.simulate()
    part, t = info.value.result, info.value.t
    assert t == pytest.approx(0.249 + 0.051, abs=1e-9)   # last valid sample at 0.249 s
    assert len(part) == round(t / 1e-3) and np.all(np.isfinite(part.tau))
    assert part["stale/encoder"][-1] == 1.0
    assert isinstance(info.value, RuntimeError) and forcelab.SafeStop is SafeStop


def test_the_driver_holds_a_non_finite_true_sample_and_refuses_a_first_one():
    d = SensorDriver()
    ok = [np.ones(2), np.zeros(2), np.ones(2), np.ones(2), np.zeros(0)]
    d.deliver(0.0, list(ok))
    m = d.deliver(0.001, [np.ones(2), np.zeros(2), np.array([np.inf, 1.0]), None, np.zeros(0)])
    assert m.stale == ("joint_torque", "force")
    np.testing.assert_array_equal(m.tau_joint, ok[2])
    with pytest.raises(ValueError, match="no valid sample"):
        SensorDriver().deliver(0.0, [np.full(2, np.nan), *ok[1:]])


class Recording(Controller):
    """Gravity-free PD on the joints; records every input."""

    def reset(self, dt):
        super().reset(dt)
        self.inputs = []

    def step(self, t, meas, ref):
        self.inputs.append(meas)
        if t >= getattr(self, "stop_at", np.inf):
            raise SafeStop("Recording: asked to stop")
        return -5.0 * meas.v


def test_a_non_finite_plant_state_never_reaches_the_controller():
    r = robots.get("planar-2dof")
    ctrl = Recording()
    bad = ModelPlant(r, disturbance=lambda t, n: np.full(n, np.nan) if t > 0.01 else np.zeros(n))
    with pytest.raises(SimulationDiverged, match="plant state is not finite"):
        simulate(bad, ctrl, TrajectoryReference(), 0.1, q0=[0.1, 0.2])
    assert all(np.isfinite(m.q).all() and np.isfinite(m.v).all() for m in ctrl.inputs)


def test_a_controller_may_stop_safely_and_the_loop_attaches_the_result():
    ctrl = Recording()
    ctrl.stop_at = 0.02
    with pytest.raises(SafeStop, match="asked to stop") as info:
        simulate(ModelPlant(robots.get("planar-2dof")), ctrl, TrajectoryReference(), 0.1,
                 q0=[0.1, 0.2])
    assert info.value.t == pytest.approx(0.02) and len(info.value.result) == 20


# ------------------------------------------------------------------ contact loss
@pytest.mark.parametrize("plant", ["model", "mujoco"])
def test_contact_loss_retracts_the_wall_then_contact_returns(plant):
    s = setup("baseline/impedance-wall", plant, **{"sim.duration": 1.0,
                                                   "faults.contact_loss": 0.05})
    offset = s.plant.environment.offset
    home = s.plant.model.geom_pos.copy() if plant == "mujoco" else None
    res = s.simulate()
    w = window(res, 0.5, 0.05)
    f = res.f_contact[:, 0]
    assert f[w[0] - 1] > 0.5                       # in contact before
    assert np.all(f[w] == 0.0)                     # the wall is 2 cm away: no contact
    assert f[w[-1] + 1: w[-1] + 100].max() > 0.5 and f[-1] > 0.5   # it returns
    assert s.plant.environment.offset == offset    # put back exactly
    if home is not None:
        np.testing.assert_array_equal(s.plant.model.geom_pos, home)
    assert RETRACTION == 0.02


def test_contact_loss_does_not_apply_to_a_rigid_constraint_or_a_human():
    c = HolonomicConstraint(lambda q: np.array([q[0] - 0.3]), name="lock")
    with pytest.raises(ValueError, match="contact_loss does not apply to HolonomicConstraint"):
        Faults(contact_loss=0.05).check(ModelPlant(robots.get("planar-2dof"), c))
    with pytest.raises(ValueError, match="huang/subject-1: contact_loss does not apply to Human"):
        setup("huang/subject-1", **{"faults.contact_loss": 0.05})


# ------------------------------------------------------------------ the fault matrix
MATRIX = {"baseline/impedance-wall": 0.5, "baseline/parallel-force-wall": 0.5,
          "du-zhu/method1-2dof": 0.5, "zhou/config-a-improved": 0.3,
          "robust-hybrid/sat": 0.5, "huang/subject-1": 1.0}


@pytest.mark.parametrize("name", MATRIX)
def test_fault_matrix_every_outcome_is_safe_and_no_command_is_non_finite(name, tmp_path):
    rows = fault_matrix([name], duration=MATRIX[name])
    assert len(rows) == 8
    for r in rows:
        assert r.outcome in OUTCOMES and r.command_finite, r
        if r.outcome == "not applicable":
            assert "does not apply" in r.detail or "is 0" in r.detail, r
        if r.outcome in ("stopped", "diverged"):
            assert np.isfinite(r.t) and r.detail
    loss = next(r for r in rows if r.fault.startswith("contact loss"))
    assert (loss.outcome == "not applicable") == name.startswith(("zhou", "huang"))
    if name.startswith("baseline"):                 # every run finishes, and is judged
        assert all(r.outcome in STATUSES and r.verdict and r.free_verdict for r in rows)
        assert all(math.isfinite(r.force_ratio) for r in rows)
    assert "survived" not in matrix_markdown(rows)
    csv, md = write_fault_matrix(rows, tmp_path / "faults")
    assert csv.read_text().count("\n") == 9 and name in matrix_markdown(rows)
    assert md.read_text().startswith("## Fault matrix")


def test_a_sweep_records_a_safe_stop_as_the_point_outcome():
    points = forcelab.sweep(WALL, {"sim.duration": [0.4], "faults.dropout_burst": [0.0, 0.1]})
    assert points[0].error is None and points[0].metrics
    assert points[1].metrics is None and "silent for 51 ms > 50 ms" in points[1].error


def test_a_run_that_diverges_under_faults_logs_its_last_row_whole():
    """The partial result of a diverged faulty run ends with a complete row: the applied
    command of the tick that diverged is logged too (it was once left unwritten)."""
    sc = forcelab.scenarios.get("huang/subject-1")
    with pytest.raises(SimulationDiverged) as info:
        sc.run({"faults.delay_ticks": 2, "faults.jitter": 0.1, "sim.duration": 2.0})
    res = info.value.result
    assert len(res) > 2
    for key in ("tau", "tau_applied", "t", "t_control"):
        assert np.all(np.isfinite(res[key])), key
    np.testing.assert_array_equal(res["tau_applied"][-1], res["tau"][-3])   # 2 ticks late
    assert res["t_control"][-1] == (len(res) - 1) * 0.04


def test_a_comparison_pair_and_an_alias_run_in_the_fault_matrix_by_name():
    """One catalog (issue 24): the fault matrix takes a ``<task>/<controller>`` name; the
    planar OSC overshoots the free-to-contact wall (809 %, measured), so it reads unsafe."""
    rows = fault_matrix(["free-to-contact-2dof/osc", "wall-slide-2dof/impedance"],
                        {"NaN 1 %": {"nan_rate": 0.01}}, duration=0.2)
    by = {r.scenario: r for r in rows}
    assert set(by) == {"free-to-contact-2dof/osc", "baseline/impedance-wall"}
    assert by["free-to-contact-2dof/osc"].outcome == "unsafe"
    assert by["baseline/impedance-wall"].outcome in OUTCOMES
