"""Simulator, results I/O, metrics and sensors."""

import numpy as np
import pytest
from scipy.io import loadmat

import forcelab
from forcelab import SimResult, SimulationDiverged, metrics, robots, simulate
from forcelab.controllers import JointPDGains, JointPDGravity
from forcelab.controllers.base import Controller
from forcelab.plants import ModelPlant
from forcelab.references import TrajectoryReference
from forcelab.sensors import Channel, Sensors


def noisy_run(seed):
    return forcelab.run("baseline/parallel-force-wall", {"sim.duration": 0.5,
                        "sensors.force_noise_std": 0.2, "sensors.encoder_noise_std": 1e-4,
                        "sensors.dropout": 0.05}, seed=seed)


def test_same_seed_is_bitwise_identical_and_another_seed_differs():
    a, b, c = noisy_run(3), noisy_run(3), noisy_run(4)
    for key in a.signals:
        np.testing.assert_array_equal(a[key], b[key])
    assert not np.array_equal(a.tau, c.tau)


def test_standard_signals_are_logged_at_the_control_rate():
    r = forcelab.run("baseline/impedance-wall", {"sim.duration": 0.2, "sim.dt_control": 0.002})
    assert len(r) == 101
    np.testing.assert_allclose(np.diff(r.t), 0.002)
    for name in ("t", "q", "v", "tau", "tau_joint", "x", "x_des", "f_contact", "f_des", "f_est"):
        assert r[name].shape[0] == 101
    assert r.meta["scenario"] == "baseline/impedance-wall"
    assert r.meta["config"]["sim"]["dt_control"] == 0.002


class Unstable(Controller):
    diag_names = ("gain",)

    def step(self, t, meas, ref):
        self.diag[0] = 50.0
        return 50.0 * meas.v  # positive velocity feedback: energy grows without bound


def test_divergence_raises_with_time_signal_and_partial_result():
    r = robots.get("planar-2dof")
    with pytest.raises(SimulationDiverged, match=r"diverged at t = .* s: joint speed") as exc:
        simulate(ModelPlant(r), Unstable(), TrajectoryReference(), 10.0, q0=[0.1, 0.2],
                 v0=[0.1, 0.0])
    part = exc.value.result
    assert 0 < len(part) < 10001
    assert part.t[-1] == pytest.approx(exc.value.t)
    assert np.all(part.diag("gain") == 50.0)


class ClockAndPeriod(Controller):
    """Zero torque; records each tick's ``t``, the measured ``meas.t`` and ``reset``'s ``dt``."""

    def reset(self, dt):
        super().reset(dt)
        self.periods = getattr(self, "periods", []) + [dt]
        self.ticks = []

    def step(self, t, meas, ref):
        self.ticks.append((t, meas.t))
        return np.zeros(2)


def test_every_run_restarts_the_clock_and_receives_its_period():
    plant, ctrl = ModelPlant(robots.get("planar-2dof")), ClockAndPeriod()
    simulate(plant, ctrl, TrajectoryReference(), 0.05, 0.01, q0=[-1.5, 0.0])
    first = list(ctrl.ticks)
    simulate(plant, ctrl, TrajectoryReference(), 0.05, 0.005)   # q0=None: continue the state
    assert ctrl.periods == [0.01, 0.005]
    for ticks in (first, ctrl.ticks):
        t, t_plant = np.array(ticks).T
        assert t[0] == 0.0
        np.testing.assert_allclose(t_plant, t, atol=1e-12)    # plant time = log time


def test_save_and_load_round_trip(tmp_path):
    r = forcelab.run("baseline/parallel-force-wall", {"sim.duration": 0.1})
    d = r.save(tmp_path / "run")
    back = SimResult.load(d)
    assert set(back.signals) == set(r.signals)
    for key in r.signals:
        np.testing.assert_array_equal(back[key], r[key])
    assert back.meta["scenario"] == r.meta["scenario"]
    mat = loadmat(d / "result.mat")
    np.testing.assert_allclose(mat["q_1"].ravel(), r.q[:, 1])
    np.testing.assert_allclose(mat["signals_f_contact"], r.f_contact)
    header = (d / "result.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["t", "q_0", "q_1"] and "diag_force_integral_norm" in header
    csv = np.loadtxt(d / "result.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(csv[:, 0], r.t)
    with pytest.raises(ValueError, match="no saved result"):
        SimResult.load(tmp_path / "missing")


def test_metrics_on_known_signals():
    t = np.linspace(0, 2 * np.pi, 20001)
    assert metrics.iae(t, np.full_like(t, -2.0)) == pytest.approx(4 * np.pi)
    assert metrics.rms(np.sin(t)) == pytest.approx(1 / np.sqrt(2), rel=1e-3)
    assert metrics.max_abs(np.stack([3 * np.ones_like(t), 4 * np.ones_like(t)], 1)) == 5.0
    assert metrics.final_window_max(t, np.exp(-t), 1.0) == pytest.approx(np.exp(-(2 * np.pi - 1)),
                                                                         rel=1e-3)
    square = np.sign(np.sin(10 * t))  # 20 switches of size 2 in 2π s
    assert metrics.chattering_index(t, square) == pytest.approx(2 * 20 / (2 * np.pi), rel=0.05)
    assert metrics.chattering_index(t, np.sin(t)) == pytest.approx(4 / (2 * np.pi), rel=1e-3)
    assert metrics.control_effort(t, np.ones_like(t)) == pytest.approx(2 * np.pi)
    assert metrics.settle_time(t, np.exp(-t), 0.1) == pytest.approx(np.log(10), abs=1e-3)


def test_sensor_channel_noise_bias_and_dropout(rng):
    ch = Channel(noise_std=0.1, bias=1.0, dropout=0.5)
    x = np.zeros(3)
    ys = np.array([ch(x, rng) for _ in range(4000)])
    assert ys.mean() == pytest.approx(1.0, abs=0.01)
    assert ys.std() == pytest.approx(0.1, rel=0.1)
    held = np.mean(np.all(ys[1:] == ys[:-1], axis=1))
    assert held == pytest.approx(0.5, abs=0.05)
    with pytest.raises(ValueError, match="dropout probability"):
        Channel(dropout=1.0)
    with pytest.raises(ValueError, match="noise_std"):
        Channel(noise_std=-1)


def test_velocity_from_encoder_differences(rng):
    """``Sensors.differentiate``: the velocity estimate is the backward difference of the
    encoder samples (zero at the first), so the encoder noise reaches it ×√2/dt."""
    from forcelab.signals import Truth
    dt, sigma = 1e-3, 1e-5
    sensors = Sensors(encoder=Channel(sigma), differentiate=True)
    z = np.zeros(2)
    meas = [sensors.measure(Truth(k * dt, np.array([0.5 * k * dt, 1.0]), np.array([0.5, 0.0]),
                                  z, z, z, z, z), rng) for k in range(4001)]
    q, v = np.array([m.q for m in meas]), np.array([m.v for m in meas])
    np.testing.assert_array_equal(v[0], 0.0)
    np.testing.assert_allclose(v[1:], np.diff(q, axis=0) / dt, rtol=1e-9, atol=1e-12)
    assert np.mean(v[1:, 0]) == pytest.approx(0.5, abs=1e-3)
    assert np.std(v[1:, 1]) == pytest.approx(np.sqrt(2) * sigma / dt, rel=0.1)   # 0.0141
    sensors.reset()
    after = sensors.measure(Truth(0.0, z + 3.0, z, z, z, z, z, z), rng)
    assert not after.v.any()                            # a reset forgets the last sample


def test_joint_pd_regulates_in_free_space():
    r = robots.get("planar-2dof")
    res = simulate(ModelPlant(r), JointPDGravity(r, JointPDGains(200.0, 30.0)),
                   TrajectoryReference(joint=[0.5, -0.3]), 3.0, q0=[0.0, 0.0],
                   sensors=Sensors())
    np.testing.assert_allclose(res.q[-1], [0.5, -0.3], atol=1e-3)


@pytest.mark.parametrize("kw, match", [
    ({"duration": -1.0}, "sim.duration"), ({"dt_control": 0.0}, "sim.dt_control"),
    ({"substeps": -1}, "substeps"), ({"substeps": 1.5}, "substeps"),
])
def test_simulate_rejects_bad_timing(kw, match):
    r = robots.get("planar-2dof")
    args = dict(duration=1.0, dt_control=1e-3, substeps=1) | kw
    with pytest.raises(ValueError, match=match):
        simulate(ModelPlant(r), JointPDGravity(r, JointPDGains(1, 1)), TrajectoryReference(joint=[0, 0]),
                 **args)


@pytest.mark.parametrize("cause", [KeyboardInterrupt, ValueError])
def test_ctrl_c_inside_a_compiled_kernel_is_an_interrupt(cause):
    """Ctrl-C that lands while a numba kernel boxes its result surfaces as a ``SystemError``
    ("returned a result with an exception set") caused by the ``KeyboardInterrupt``; the loop
    raises it as the interrupt it is (the CLI's exit 130), and any other ``SystemError``
    unchanged."""
    import forcelab
    from forcelab.sim import simulate

    b = forcelab.scenarios.build("baseline/impedance-wall", {"sim.duration": 0.1})
    real, calls = b.plant.step, []

    def step(u, dt, substeps):
        calls.append(1)
        if len(calls) == 20:
            try:
                raise cause
            except cause as exc:
                raise SystemError("returned a result with an exception set") from exc
        return real(u, dt, substeps)

    b.plant.step = step
    with pytest.raises(KeyboardInterrupt if cause is KeyboardInterrupt else SystemError):
        simulate(b.plant, b.controller, b.reference, 0.1, q0=b.q0)


def test_ctrl_c_in_a_kernel_before_the_loop_or_in_a_build_is_an_interrupt(monkeypatch):
    """The same interrupt landing in the plant's first observation (before the loop: CI once
    saw ``forcelab sweep`` exit 1 with "SystemError: CPUDispatcher(_observe_out) returned
    a result with an exception set" instead of 130), or while a scenario is built
    (``Scenario.run``), is the interrupt too."""
    import forcelab
    from forcelab.scenarios import catalog
    from forcelab.sim import simulate

    def interrupted(*args, **kwargs):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise SystemError("returned a result with an exception set") from exc

    b = forcelab.scenarios.build("baseline/impedance-wall", {"sim.duration": 0.1})
    b.plant.observe = interrupted
    with pytest.raises(KeyboardInterrupt):
        simulate(b.plant, b.controller, b.reference, 0.1, q0=b.q0)
    scenario = catalog.get("baseline/impedance-wall")
    monkeypatch.setattr(type(scenario), "setup", interrupted)
    with pytest.raises(KeyboardInterrupt):
        scenario.run({"sim.duration": 0.1})


@pytest.mark.parametrize("name", ["zhou/config-a-hybrid", "baseline/impedance-wall",
                                  "du-zhu/method1-2dof"])
def test_a_reference_table_is_its_calls_bit_for_bit(name):
    """``TrajectoryReference.table`` (what a run's ticks read) gives every field a call a
    time gives, at 3,000 ticks: joint references with Paper B's elbow signal (its values and
    derivatives from one evaluation, ``sample3``), positions, forces."""
    from forcelab.scenarios import get
    ref = get(name).setup().reference
    times = np.arange(3000) * 1e-3
    table = ref.table(times)
    for field in ("x", "xd", "xdd", "f", "q", "qd", "qdd"):
        rows = [getattr(ref(t), field) for t in times]
        if rows[0] is None:
            assert getattr(table, field) is None, field
        else:
            np.testing.assert_array_equal(getattr(table, field), np.array(rows), err_msg=field)


def test_a_reference_with_a_table_attribute_of_its_own_is_called_a_tick_at_a_time():
    """Only a ``TrajectoryReference`` or a class declaring ``TABULATED = True`` is
    tabulated: a user's reference whose ``table`` means something else is called as
    before."""
    from forcelab.references.trajectory import TickReference, tabulated
    base = TrajectoryReference([0.5, 0.1])

    class Lookup:
        table = np.zeros((3, 2))                      # its own data, not the protocol

        def table_at(self, t):
            return base(t)

        def __call__(self, t):
            return base(t)
    assert tabulated(Lookup(), np.arange(3) * 1e-3) is None
    refs = TickReference(Lookup(), 3, 1e-3, base(0.0))
    assert refs.table is None and np.array_equal(refs(2, 2e-3).x, base(2e-3).x)
