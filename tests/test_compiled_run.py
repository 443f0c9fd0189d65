"""The whole-run kernel (:mod:`forcelab.sim.compiled_run`) against the Python loop: the same
runs to rounding, the same stops, limits and warnings (a flagged run is the Python loop's),
and the route refused wherever a part has no compiled form."""

import warnings

import numpy as np
import pytest

import forcelab
from forcelab import robots
from forcelab.controllers import impedance_compiled
from forcelab.controllers.impedance import CartesianImpedance, ImpedanceGains
from forcelab.environments import SpringWall
from forcelab.plants import ModelPlant
from forcelab.references import TrajectoryReference
from forcelab.references.signals import Ramp, Sine
from forcelab.sensors import Channel, Sensors
from forcelab.signals import Measurement
from forcelab.sim import simulate
from forcelab.sim.simulate import LimitWarning, SimulationDiverged
from arm_limits import with_limits


def build(name="baseline/impedance-wall", duration=1.0, **overrides):
    return forcelab.scenarios.build(name, {"sim.duration": duration, **overrides})


def both(b, **kw):
    """The run of setup-maker ``b`` on the compiled and on the Python loop (a fresh build
    each: nothing carries over)."""
    out = {}
    for compiled in (True, False):
        s = b()
        args = dict(duration=s.duration, dt_control=s.dt_control, substeps=s.substeps,
                    q0=s.q0, v0=s.v0, sensors=s.sensors, stability=False,
                    faults=getattr(s, "faults", None)) | kw
        out[compiled] = simulate(s.plant, s.controller, s.reference, compiled=compiled,
                                 **args)
    return out[True], out[False]


def diverged_both(make):
    """The :class:`SimulationDiverged` of setup-maker ``make``'s run on the compiled and on
    the Python loop (a fresh build each)."""
    errors = []
    for compiled in (True, False):
        s = make()
        with pytest.raises(SimulationDiverged) as exc, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            simulate(s.plant, s.controller, s.reference, s.duration, q0=s.q0,
                     stability=False, compiled=compiled)
        errors.append(exc.value)
    return errors


def assert_close(a, b, rtol=1e-11):
    """Every logged signal of ``a`` equals ``b``'s to ``rtol`` of its own scale (NaN where
    ``b`` has NaN); the same columns."""
    assert set(a.signals) == set(b.signals)
    for name, x in a.signals.items():
        y = b.signals[name]
        assert x.shape == y.shape, name
        assert np.array_equal(np.isnan(x), np.isnan(y)), name
        scale = max(np.nanmax(np.abs(y), initial=0.0), 1e-300)
        assert np.nanmax(np.abs(x - y), initial=0.0) <= rtol * scale, name


def test_the_compiled_loop_runs_the_python_loops_run_to_rounding():
    fast, slow = both(lambda: build(duration=2.0))
    assert fast.meta["loop"] == "compiled" and slow.meta["loop"] == "python"
    assert "loop_reason" not in fast.meta and slow.meta["loop_reason"] == "compiled=False"
    # measured: 1e-15 of each signal's scale (the law's sums in another order)
    assert_close(fast, slow)
    assert fast.meta["limit_violations"] == slow.meta["limit_violations"] == []


@pytest.mark.parametrize("form", ["tracking", "velocity"])
def test_a_moving_reference_a_force_and_either_damping_form_agree(form):
    """A sliding, oscillating reference with a force feed-forward on a stiffer wall, the
    controller's own masses 20 % off the plant's (the kernel uses the nominal model)."""
    arm = robots.get("planar-2dof")
    model = arm.scaled(1.2)

    def make():
        class S:
            pass
        s = S()
        s.plant = ModelPlant(arm, SpringWall((1.0, 0.0), 1.2, 20000.0, 5.0, friction=0.3))
        s.controller = CartesianImpedance(model, ImpedanceGains(
            stiffness=(150.0, 1500.0), damping=(50.0, 80.0), damping_form=form))
        s.reference = TrajectoryReference(position=[1.2, Sine(0.3, 0.1, 3.0)],
                                          force=[Ramp(1.0, 2.0), 0.0])
        s.duration, s.dt_control, s.substeps = 1.5, 1e-3, 0
        s.q0, s.v0, s.sensors = [0.4, 1.2], None, Sensors()
        return s

    fast, slow = both(make)
    assert fast.meta["loop"] == "compiled"
    assert np.nanmax(fast.signals["f_contact"]) > 1.0          # it did press the wall
    assert_close(fast, slow)


@pytest.mark.parametrize("overrides", [{}, {
    "sensors.force_noise_std": 0.05, "sensors.force_bias": 0.2,
    "sensors.encoder_noise_std": 1e-5, "faults.delay_ticks": 1}], ids=["ideal", "noisy"])
def test_the_parallel_force_law_in_the_kernel_is_the_python_loops(overrides):
    """Chiaverini & Sciavicco's PI force loop on the measured (noisy, biased) wrist force:
    the same run, the same measured force logged as ``f_est``, the same ``‖∫e_f‖``, and the
    controller's integral left where its own steps leave it."""
    runs, integrals = [], []
    for compiled in (True, False):
        s = build("baseline/parallel-force-wall", 1.0, **overrides)
        runs.append(simulate(s.plant, s.controller, s.reference, 1.0, q0=s.q0, seed=4,
                             sensors=s.sensors, faults=s.faults, stability=False,
                             compiled=compiled))
        integrals.append((s.controller._integral.y.copy(), s.controller.f_est.copy()))
    fast, slow = runs
    assert fast.meta["loop"] == "compiled" and slow.meta["loop"] == "python"
    assert np.abs(fast.signals["diag/force_integral_norm"]).max() > 1e-3
    # measured: 8e-13 of each signal's scale
    assert_close(fast, slow)
    np.testing.assert_allclose(integrals[0][0], integrals[1][0], rtol=1e-11, atol=1e-15)
    np.testing.assert_array_equal(integrals[0][1], fast.signals["f_est"][-1])


def test_the_force_integrals_bound_holds_in_the_kernel():
    """The safety layer's anti-windup bound (``safety.force_integral``, the integral's clamp
    ``|K_I ∫e_f| ≤ 0.5 N``) acts in the kernel as in :class:`~forcelab.filters.Integrator`."""
    runs = []
    for compiled in (True, False):
        s = build("baseline/parallel-force-wall", 1.0)
        runs.append(simulate(s.plant, s.controller, s.reference, 1.0, q0=s.q0,
                             stability=False, safety=forcelab.Safety(force_integral=0.5),
                             compiled=compiled))
    fast, slow = runs
    bound = 0.5 / 30.0                           # K_I = 30 1/s on the normal
    norm = fast.signals["diag/force_integral_norm"]
    assert fast.meta["loop"] == "compiled" and norm.max() == pytest.approx(bound, rel=1e-12)
    assert_close(fast, slow)


@pytest.mark.parametrize("overrides", [
    {"sensors.encoder_noise_std": 2e-5, "sensors.force_noise_std": 0.1,
     "sensors.force_bias": 0.2, "sensors.velocity_noise_std": 1e-3, "faults.delay_ticks": 2},
    {"sensors.encoder_noise_std": 1e-5, "sensors.velocity_from_encoders": True,
     "sensors.torque_noise_std": 0.05, "faults.delay_ticks": 1},
], ids=["noise-bias-delay", "differenced-delay"])
def test_noisy_sensors_and_a_command_delay_draw_the_python_loops_noise(overrides):
    """The Monte Carlo's conditions: the kernel draws the sensors' noise from the run's
    generator a block at a time in the order the channels draw it tick by tick, so the
    controller sees the same samples; the delayed command is logged as applied."""
    fast, slow = both(lambda: build("wall-slide-2dof/impedance", 1.0, **overrides), seed=7)
    assert fast.meta["loop"] == "compiled"
    assert "tau_applied" in fast.signals and fast.meta["faults"] == slow.meta["faults"]
    d = overrides["faults.delay_ticks"]
    np.testing.assert_array_equal(fast.signals["tau_applied"][d:], fast.tau[:-d])
    assert_close(fast, slow)
    other = both(lambda: build("wall-slide-2dof/impedance", 1.0, **overrides), seed=8)[0]
    assert np.abs(other.tau - fast.tau).max() > 1e-6        # the seed does reach the noise


def test_a_diverging_run_stops_as_the_python_loop_stops_it():
    """The kernel flags the divergence; the Python loop reruns the run and stops it with its
    own message and partial result."""
    def make():
        s = build(duration=1.0)
        s.controller = CartesianImpedance(s.controller.robot, ImpedanceGains(
            stiffness=(1e7, 1e7), damping=(1.0, 1.0)))
        return s

    errors = diverged_both(make)
    assert str(errors[0]) == str(errors[1])
    assert errors[0].result.meta["loop"] == "python"
    assert errors[0].result.meta["loop_reason"].startswith("a check flagged tick")
    assert errors[0].result.meta["loop_reason"].endswith("ran it again from the start")
    assert_close(errors[0].result, errors[1].result, rtol=0.0)


def test_a_run_into_a_joint_limit_is_the_python_loops_with_its_record():
    s = build(duration=1.0)
    q = simulate(s.plant, s.controller, s.reference, 1.0, q0=s.q0, stability=False).q
    lo, hi = q[:, 0].min(), q[:, 0].max()

    def make():
        b = build(duration=1.0)
        arm = with_limits(b.plant.robot, lower=[-3.0, -3.0], upper=[0.5 * (lo + hi), 3.0])
        b.plant = ModelPlant(arm, b.plant.environment)
        return b

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LimitWarning)
        fast, slow = both(make)
    assert fast.meta["loop"] == "python"
    assert fast.meta["limit_violations"] and (
        fast.meta["limit_violations"] == slow.meta["limit_violations"])
    assert_close(fast, slow, rtol=0.0)


def test_progress_is_reported_as_the_python_loop_reports_it():
    calls = {}
    for compiled in (True, False):
        s = build(duration=0.5)
        seen = calls[compiled] = []
        simulate(s.plant, s.controller, s.reference, 0.5, q0=s.q0, stability=False,
                 compiled=compiled, progress=lambda k, n: seen.append((k, n)))
    assert calls[True] == calls[False] and calls[True][-1] == (501, 501)


def test_the_plant_is_left_where_the_python_loop_leaves_it():
    """A second run from the plant's current state (no ``q0``) continues the first."""
    ends = []
    for compiled in (True, False):
        s = build(duration=0.3)
        simulate(s.plant, s.controller, s.reference, 0.3, q0=s.q0, stability=False,
                 compiled=compiled)
        ends.append((s.plant.y.copy(), s.plant.t))
        again = simulate(s.plant, s.controller, s.reference, 0.1, stability=False,
                         compiled=compiled)
        ends.append(again.q[0])
    np.testing.assert_allclose(ends[0][0], ends[2][0], rtol=1e-12, atol=1e-14)
    assert ends[0][1] == ends[2][1]
    np.testing.assert_allclose(ends[1], ends[3], rtol=1e-12)


#: What ``meta["loop_reason"]`` names for each change.
WHY = {"dropout": "a sensor with dropout or of its own law (a wrist sensor)",
       "controller": "the controller Sub", "stage": "the stage Count's logged hook",
       "wrapped": "the plant's step replaced on the instance",
       "fault": "the fault torque_limit"}


@pytest.mark.parametrize("change, loop", [
    ("dropout", "compiled plant"), ("controller", "compiled plant"), ("stage", "python"),
    ("wrapped", "python"), ("fault", "python")])
def test_what_the_kernels_do_not_cover_runs_on_the_python_loop(change, loop):
    """A law or sensors without a compiled form keep the compiled plant (their Python code
    called each tick); a stage of its own, a wrapped plant or a fault other than the delay
    keep the Python loop."""
    from forcelab.sim.stages import Stage, default_stages
    s = build(duration=0.2)
    kw = {}
    if change == "dropout":
        kw["sensors"] = Sensors(encoder=Channel(noise_std=1e-6, dropout=0.01))
    elif change == "fault":
        kw["faults"] = forcelab.Faults(delay_ticks=1, torque_limit=50.0)
    elif change == "controller":
        class Sub(CartesianImpedance):
            pass
        s.controller = Sub(s.controller.robot)
    elif change == "stage":
        class Count(Stage):
            def logged(self, k, t, truth, u):
                pass
        kw["stages"] = [*default_stages(), Count()]
    else:
        real = s.plant.step
        s.plant.step = lambda u, dt, substeps: real(u, dt, substeps)
    res = simulate(s.plant, s.controller, s.reference, 0.2, q0=s.q0, stability=False, **kw)
    assert res.meta["loop"] == loop
    assert res.meta["loop_reason"] == WHY[change]


def test_the_law_kernel_is_the_controllers_law_on_its_own_nominal_model():
    """:func:`impedance_compiled.law` at random states equals ``CartesianImpedance.step``
    (its numpy form), on a nominal model whose masses differ from any plant's."""
    arm = robots.get("planar-2dof").with_payload(0.7)       # the controller's own model
    ctl = CartesianImpedance(arm, ImpedanceGains(stiffness=(300.0, 900.0),
                                                 damping=(40.0, 70.0)))
    ctl.reset(1e-3)
    rng = np.random.default_rng(3)
    ref = TrajectoryReference(position=[1.1, 0.2], force=[3.0, 0.0])
    r0 = ref(0.0)
    L = impedance_compiled.compiled_law(
        ctl, Measurement(0.0, np.array([0.3, 1.0]), np.zeros(2), np.zeros(2), np.zeros(2),
                         np.zeros(0)), r0)
    assert not L.pi
    S = impedance_compiled.scratch(2, 2)
    tau, norm = np.empty(2), np.zeros(1)
    for _ in range(20):
        q, v = rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 2)
        want = ctl.step(0.0, Measurement(0.0, q, v, np.zeros(2), np.zeros(2), np.zeros(0)),
                        r0)
        impedance_compiled.law(L.P, L.K, L.D, L.tracking, q, v, r0.x, r0.xd, r0.f, 2, L.pi,
                               L.Kf, L.Ki, np.zeros(2), L.integ, L.lim, 0.0, norm, tau, S)
        np.testing.assert_allclose(tau, want, rtol=1e-12, atol=1e-12)


def test_compiled_must_be_a_bool():
    s = build(duration=0.1)
    with pytest.raises(ValueError, match="compiled must be True or False"):
        simulate(s.plant, s.controller, s.reference, 0.1, compiled="yes")


# ------------------------------------------------------------------ the compiled plant
@pytest.mark.parametrize("name", [
    "du-zhu/method1-2dof", "du-zhu/method2-2dof-improved-realistic",
    "zhou/config-a", "zhou/config-a-hybrid", "robust-hybrid/sign", "du-zhu/observer-2dof"])
def test_a_python_law_on_the_compiled_plant_runs_the_python_loops_run(name):
    """Papers A-C's laws (force estimates, diagnostics, a harmonic drive's motor encoders,
    joint friction and noisy differenced sensors, Paper B's rigid constraint) each tick on
    the compiled plant: the Python loop's run to rounding (measured: bitwise)."""
    fast, slow = both(lambda: build(name, 0.6))
    assert fast.meta["loop"] == "compiled plant" and "python_from" not in fast.meta
    assert_close(fast, slow, rtol=1e-12)


def test_a_reference_that_is_a_function_is_called_each_tick():
    from forcelab.signals import Reference

    def make():
        s = build("baseline/parallel-force-wall", 0.3)
        table = s.reference                 # a function, not a TrajectoryReference
        s.reference = lambda t: Reference(*table(t)[:7])
        return s

    fast, slow = both(make)
    assert fast.meta["loop"] == "compiled plant"
    assert_close(fast, slow, rtol=0.0)


def test_a_divergence_on_the_compiled_plant_is_handed_to_the_python_loop_at_its_tick():
    class Parallel(forcelab.controllers.ParallelForcePosition):
        """The parallel law as a subclass: no fast form (its task force could differ)."""

    def make():
        s = build("baseline/parallel-force-wall", 1.0)
        s.controller = Parallel(s.controller.robot, forcelab.controllers.ParallelForceGains(
            stiffness=(1e7, 1e7), damping=(1.0, 1.0)))
        return s

    errors = diverged_both(make)
    assert str(errors[0]) == str(errors[1])
    meta = errors[0].result.meta
    assert meta["loop"] == "compiled plant" and meta["python_from"] > 1
    assert_close(errors[0].result, errors[1].result, rtol=0.0)


def test_a_command_past_its_effort_limit_is_the_python_loops_record():
    """The plant clips and records a command past a declared effort limit: the tick is
    handed over with its command (the law does not run twice). Paper C's elbow torque
    (0.29 N m at the first tick) passes 1 N m at the third (measured)."""
    def make():
        b = build("robust-hybrid/sign", 1.0)
        arm = with_limits(b.plant.robot, effort=[np.inf, 1.0])
        b.plant = ModelPlant(arm, b.plant.environment)
        return b

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LimitWarning)
        fast, slow = both(make)
    assert fast.meta["loop"] == "compiled plant" and fast.meta["python_from"] == 2
    records = fast.meta["limit_violations"]
    assert [r["kind"] for r in records] == ["effort"] and records == slow.meta[
        "limit_violations"]
    assert_close(fast, slow, rtol=0.0)


def test_a_safe_stop_from_the_law_keeps_the_rows_before_it():
    from forcelab.faults import SafeStop

    class StopAt(forcelab.controllers.ParallelForcePosition):
        def step(self, t, meas, ref):
            if t >= 0.25:
                raise SafeStop("stopped by the law")
            return super().step(t, meas, ref)

    stops = []
    for compiled in (True, False):
        s = build("baseline/parallel-force-wall", 0.5)
        ctl = StopAt(s.controller.robot)
        with pytest.raises(SafeStop) as exc, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            simulate(s.plant, ctl, s.reference, 0.5, q0=s.q0, stability=False,
                     compiled=compiled)
        stops.append(exc.value)
    assert stops[0].t == stops[1].t == 0.25
    assert stops[0].result.meta["loop"] == "compiled plant"
    assert_close(stops[0].result, stops[1].result, rtol=0.0)


@pytest.mark.parametrize("name", ["panda-press/osc", "ur5-press/impedance"])
def test_a_spatial_arm_on_the_compiled_plant_runs_the_python_loops_run(name):
    """The real arms (their orientation logged as ``quat``, the safety guard's check of
    every row called as the loop calls it) on the compiled plant: bitwise the Python
    loop's run."""
    fast, slow = both(lambda: build(name, 0.4))
    assert fast.meta["loop"] == "compiled plant" and "quat" in fast.signals
    assert fast.meta["loop_reason"] == "a spatial task"
    assert_close(fast, slow, rtol=0.0)


def test_the_safety_guards_stop_on_the_compiled_plant_is_the_python_loops():
    """A force cap below the press's 10 N: the guard stops the run at the same tick, with
    the same cause and the same rows, whichever loop ran it."""
    stops = []
    for compiled in (True, False):
        s = build("panda-press/impedance", 1.0)
        with pytest.raises(forcelab.SafeStop) as exc, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            simulate(s.plant, s.controller, s.reference, 1.0, q0=s.q0, v0=s.v0,
                     sensors=s.sensors, stability=False, compiled=compiled,
                     safety=forcelab.Safety(force_cap=2.0))
        stops.append(exc.value)
    fast, slow = stops
    assert fast.cause == slow.cause and fast.t == slow.t and str(fast) == str(slow)
    assert fast.result.meta["loop"] == "compiled plant"
    assert_close(fast.result, slow.result, rtol=0.0)


def test_the_kernels_quaternion_is_to_quaternion_bit_for_bit(rng):
    """The compiled plant's tick logs a spatial arm's quaternion (Eigen's conversion, which
    ``pin.Quaternion`` runs) as ``to_quaternion`` gives it, bit for bit: 4,000 rotations,
    half within 0.5 rad of a half turn (the largest-diagonal branch), and the half turns."""
    import math

    from forcelab.rotations import exp3, to_quaternion
    from forcelab.sim.compiled_run import _quaternion
    out, rotations = np.empty(4), [np.diag(d) for d in ([1.0, -1, -1], [-1.0, 1, -1],
                                                        [-1.0, -1, 1], [1.0, 1, 1])]
    for k in range(4000):
        u = rng.normal(size=3)
        theta = rng.uniform(0, math.pi) if k % 2 else math.pi - 10 ** rng.uniform(-9, -0.3)
        rotations.append(exp3(theta * u / np.linalg.norm(u)))
    for R in rotations:
        _quaternion(R, out)
        assert np.array_equal(out, to_quaternion(R)), R
