"""The loop's stages (``forcelab.sim.stages``), each alone: what it adds to a run, and that
leaving it out leaves the rest of the run as it was; the default stages are today's loop,
bitwise; a user stage logs a signal and stops a run. A stage of its own keeps a run on the
Python loop: where a test compares such a run bitwise with one without it, both are on
that loop (``compiled=False``; the compiled routes agree with it to rounding,
``tests/test_compiled_run.py``)."""

import warnings

import numpy as np
import pytest

import forcelab
from forcelab import SafeStop, SimulationDiverged, robots, simulate
from forcelab.controllers import ParallelForceGains, ParallelForcePosition
from forcelab.controllers.base import Controller
from forcelab.environments import SpringWall
from forcelab.faults import RETRACTION, Faults
from forcelab.plants import ModelPlant
from forcelab.references import Constant, Sine, TrajectoryReference
from forcelab.safety import Safety
from forcelab.signals import Reference
from forcelab.sim import checks
from forcelab.sim.stages import (ContactChecks, Divergence, FaultInjection, LimitLog, LimitWarning,
                                 SafetyGuard, Stage, default_stages, hooks)

PLANAR = robots.get("planar-2dof")
PANDA = robots.get("panda")
OFFSET = 1.2                               # the planar wall task's wall, x = 1.2 m, normal +x


def wall_task(offset=OFFSET, duration=0.5, plant=None, **kw):
    """The planar wall task by hand (``tests/test_results.py``'s): a force loop pressing
    a wall at ``offset`` [m] (or the given ``plant``'s); ``kw`` goes to ``simulate``."""
    ref = TrajectoryReference(position=[Constant(OFFSET), Sine(0.0, 0.5, 1.0)],
                              force=[Sine(1.0, 1.0, 1.0), 0.0])
    q0 = PLANAR.inverse_kinematics(np.array([OFFSET, 0.0]), np.array([-0.5, 1.5]))
    ctl = ParallelForcePosition(PLANAR.copy(), ParallelForceGains())
    plant = plant or ModelPlant(PLANAR, SpringWall((1.0, 0.0), offset, 5000.0))
    with warnings.catch_warnings(record=True) as issued:
        warnings.simplefilter("always")
        res = simulate(plant, ctl, ref, duration, q0=q0, **kw)
    return res, [w.category for w in issued]


def same(a, b, skip=()):
    assert set(a.signals) - set(skip) == set(b.signals) - set(skip)
    for key in a.signals:
        if key not in skip:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)


class Unstable(Controller):
    def step(self, t, meas, ref):
        return 50.0 * meas.v            # positive velocity feedback: the speed grows


class NaNAt(Controller):
    """Zero torque, then a NaN command from tick ``k``."""

    def __init__(self, k):
        super().__init__()
        self.k, self.ticks = k, 0

    def step(self, t, meas, ref):
        self.ticks += 1
        return np.full(2, np.nan) if self.ticks > self.k else np.zeros(2)


def free(ctl, duration, **kw):
    return simulate(ModelPlant(PLANAR), ctl, TrajectoryReference(), duration, q0=[0.1, 0.2],
                    v0=[0.1, 0.0], **kw)


# ------------------------------------------------------------------ the loop's defaults
def test_the_default_stages_are_the_loop_without_stages_bitwise():
    a, wa = wall_task(duration=0.3)
    b, wb = wall_task(duration=0.3, stages=default_stages())
    same(a, b)
    assert wa == wb
    assert {k: v for k, v in a.meta.items() if k != "wall_time_s"} == \
        {k: v for k, v in b.meta.items() if k != "wall_time_s"}


def test_hooks_are_only_the_overridden_ones_and_none_drops_one():
    class Logs(Stage):
        def logged(self, k, t, truth, u):
            pass

    s, quiet = Logs(), Logs()
    quiet.logged = None
    assert hooks([s, quiet, Stage()], "logged") == [s.logged]
    assert hooks([s], "command") == [] and hooks([s], "observed") == []


# ------------------------------------------------------------------ divergence
def test_divergence_stops_at_its_speed_bound_and_without_it_the_run_goes_on():
    with pytest.raises(SimulationDiverged, match="exceeds the bound 5.0 rad/s") as slow:
        free(Unstable(), 2.0, stages=[Divergence(max_speed=5.0)])
    with pytest.raises(SimulationDiverged, match="exceeds the bound 200.0 rad/s") as fast:
        free(Unstable(), 2.0, stages=[Divergence()])
    assert 0 < slow.value.t < fast.value.t
    assert np.abs(slow.value.result.v[-1]).max() > 5.0        # the offending row is kept
    res = free(Unstable(), slow.value.t + 0.01, stages=[])   # no Divergence: no stop
    assert np.abs(res.v).max() > 5.0


def test_divergence_keeps_a_non_finite_command_out_of_the_log():
    with pytest.raises(SimulationDiverged, match="command is not finite") as stop:
        free(NaNAt(5), 1.0, stages=[Divergence()])
    assert len(stop.value.result) == 5 and np.all(np.isfinite(stop.value.result.tau))


# ------------------------------------------------------------------ limits
class Push(Controller):
    """Gravity compensation on its own copy of the arm plus a constant joint torque."""

    def __init__(self, push):
        super().__init__()
        self.robot, self.push = PANDA.copy(), np.asarray(push, float)

    def step(self, t, meas, ref):
        return self.robot.gravity(meas.q) + self.push


def pushed(stages):
    push = np.zeros(7)
    push[3] = 20.0                         # panda_joint4 into its upper limit -0.0698 rad
    q0 = PANDA.neutral().copy()
    q0[3] = -0.3
    with warnings.catch_warnings(record=True) as issued:
        warnings.simplefilter("always")
        res = simulate(ModelPlant(PANDA), Push(push), lambda t: Reference(), 0.5, q0=q0,
                       stages=stages)
    return res, [w for w in issued if issubclass(w.category, LimitWarning)]


def test_limit_log_logs_and_reports_what_the_monitor_found_and_only_that():
    res, warned = pushed([LimitLog()])
    pos = res["limit/position"][:, 3]
    assert pos.max() > 0 and np.count_nonzero(res["limit/position"][:, [0, 1, 2, 4, 5, 6]]) == 0
    kinds = {(r["kind"], r["joint"]) for r in res.meta["limit_violations"]}
    assert ("position", 3) in kinds
    assert len(warned) == 1 and "position of joint 3" in str(warned[0].message)
    bare, none = pushed([])
    same(res, bare, skip=[k for k in res.signals if k.startswith("limit/")])
    assert none == [] and "limit_violations" not in bare.meta
    assert not any(k.startswith("limit/") for k in bare.signals)


# ------------------------------------------------------------------ contact checks
def test_contact_checks_warn_of_a_wall_out_of_reach_and_only_they():
    res, issued = wall_task(offset=2.5, stages=[ContactChecks()])
    assert np.all(res.f_contact == 0.0)
    assert checks.ContactWarning in issued
    assert res.meta["warnings"][0].startswith("no contact in the whole run")
    bare, quiet = wall_task(offset=2.5, stages=[])
    same(res, bare)
    assert checks.ContactWarning not in quiet and "warnings" not in bare.meta


# ------------------------------------------------------------------ safety
def test_safety_guard_stops_at_its_force_cap_and_without_it_the_run_goes_on():
    cap = Safety(force_cap=1.5)
    with pytest.raises(SafeStop, match="contact force .* N > cap 1.5 N") as stop:
        wall_task(stages=[SafetyGuard(cap)])
    exc = stop.value
    assert exc.cause == "force_cap" and 0 < exc.t < 0.5
    f = np.linalg.norm(exc.result.f_contact, axis=1)
    assert f[:-1].max() <= 1.5 < f[-1]                  # only the stop's own tick is over
    assert exc.result.meta["safety"]["force_cap"] == 1.5
    bare, _ = wall_task(stages=[])
    assert np.linalg.norm(bare.f_contact, axis=1).max() > 1.5
    assert "safety" not in bare.meta      # (the guard also bounds the force integral at
    # the cap, so the guarded run's force loop differs from the bare one's before the stop)


def test_safety_guard_off_and_the_torque_rate_limit():
    off, _ = wall_task(duration=0.2, stages=[SafetyGuard(False)])
    bare, _ = wall_task(duration=0.2, stages=[])
    same(off, bare)
    step = 5.0                                          # [N m / s]
    cut, _ = wall_task(duration=0.2, stages=[SafetyGuard(Safety(torque_rate=step))])
    du = np.abs(np.diff(cut.tau, axis=0))
    assert du.max() <= step * 1e-3 * (1 + 1e-9)
    assert cut.meta["safety"]["rate_limited_ticks"] > 0
    assert np.abs(np.diff(bare.tau, axis=0)).max() > step * 1e-3


# ------------------------------------------------------------------ fault injection
class Retracts(ModelPlant):
    """The planar wall plant, recording each ``retract`` (tick time, distance)."""

    def __init__(self, offset=OFFSET):
        super().__init__(PLANAR, SpringWall((1.0, 0.0), offset, 5000.0))
        self.calls = []

    def retract(self, distance):
        self.calls.append((round(self.t, 9), distance))
        super().retract(distance)


def test_fault_injection_off_adds_nothing_and_on_it_is_what_faults_gives():
    bare, _ = wall_task(duration=0.2, stages=[])
    off, _ = wall_task(duration=0.2, stages=[FaultInjection(Faults(at=0.3))])
    same(bare, off)
    assert "faults" not in off.meta
    f = Faults(delay_ticks=2, torque_limit=3.0)
    staged, _ = wall_task(duration=0.2, stages=[FaultInjection(f)])
    given, _ = wall_task(duration=0.2, stages=[], faults=f)
    same(staged, given)
    applied = staged["tau_applied"]
    np.testing.assert_array_equal(applied[2:], np.clip(staged.tau[:-2], -3.0, 3.0))
    np.testing.assert_array_equal(applied[:2], np.clip([staged.tau[0]] * 2, -3.0, 3.0))
    assert staged.meta["faults"]["delay_ticks"] == 2
    assert {k for k in staged.signals if k.startswith("stale/")} == \
        {"stale/encoder", "stale/velocity", "stale/joint_torque", "stale/force"}
    assert not np.array_equal(staged.q, bare.q)          # the plant got the applied command


def test_fault_injection_retracts_the_wall_in_its_window_and_puts_it_back_on_a_stop():
    plant = Retracts()
    res, _ = wall_task(duration=0.5, plant=plant,
                       stages=[FaultInjection(Faults(contact_loss=0.05, at=0.4))])
    assert plant.calls == [(0.0, 0.0), (0.2, RETRACTION), (0.25, 0.0)]
    assert np.all(res.f_contact[200:250, 0] == 0.0) and res.f_contact[199, 0] > 0.5

    class StopAt(Stage):                     # stops the run inside the contact loss
        def start(self, run):
            self.run = run

        def logged(self, k, t, truth, u):
            if k == 220:
                raise SafeStop("stop", self.run.partial(k + 1), t)

    plant = Retracts()
    with pytest.raises(SafeStop):
        wall_task(duration=0.5, plant=plant,
                  stages=[FaultInjection(Faults(contact_loss=0.05, at=0.4)), StopAt()])
    assert plant.calls[-1] == (0.22, 0.0) and plant.environment.offset == OFFSET


def test_fault_injection_from_tick_0_reads_the_first_sample_with_the_wall_away():
    pressed = OFFSET - 0.01                  # the arm starts 1 cm into the wall
    bare, _ = wall_task(pressed, duration=0.1, stages=[])
    assert bare.f_contact[0, 0] == pytest.approx(50.0)
    away, _ = wall_task(pressed, duration=0.3,
                        stages=[FaultInjection(Faults(contact_loss=0.05, at=0.0))])
    assert np.all(away.f_contact[:50, 0] == 0.0) and away.f_contact[50:, 0].max() > 1.0


def test_fault_injection_measures_and_its_jitter_logs_both_clocks():
    res, _ = wall_task(duration=0.2, stages=[FaultInjection(Faults(jitter=0.2,
                                                                   dropout_burst=0.01))])
    np.testing.assert_array_equal(res["t_control"], np.arange(201) * 1e-3)
    dt_true = np.diff(res.t)
    assert 0.8e-3 <= dt_true.min() < 0.95e-3 and 1.05e-3 < dt_true.max() <= 1.2e-3
    held = np.flatnonzero(res["stale/force"])
    np.testing.assert_array_equal(held, np.arange(100, 110))


def test_faults_given_twice_or_two_measuring_stages_are_refused():
    f = Faults(nan_rate=0.1)
    with pytest.raises(ValueError, match="already holds a FaultInjection"):
        wall_task(duration=0.01, stages=[FaultInjection(f)], faults=f)

    class Ideal(Stage):                      # measures as the loop would without a stage
        def start(self, run):
            self.sensors = run.sensors

        def measure(self, k, t, truth, rng):
            return self.sensors.measure(truth, rng)

    alone, _ = wall_task(duration=0.05, stages=[Ideal()])
    bare, _ = wall_task(duration=0.05, stages=[], compiled=False)   # bitwise: the same loop
    same(alone, bare)
    with pytest.raises(ValueError, match=r"at most one stage may measure; 2 do "
                                         r"\(FaultInjection, Ideal\)"):
        wall_task(duration=0.01, stages=[FaultInjection(f), Ideal()])


# ------------------------------------------------------------------ a user stage
class StopOnTouch(Stage):
    """The docs' example: logs the gap to the wall, stops once the arm presses 1 N."""

    def start(self, run):
        self.run, self.gap = run, run.column("gap", 1)

    def logged(self, k, t, truth, u):
        self.gap[k] = OFFSET - truth.x[0]
        if truth.f_contact[0] > 1.0:
            raise SafeStop(f"touched at t = {t:.3f} s", self.run.partial(k + 1), t)


def test_a_user_stage_logs_a_signal_and_stops_the_run():
    with pytest.raises(SafeStop, match="touched at") as stop:
        wall_task(stages=[*default_stages(), StopOnTouch()])
    part = stop.value.result
    np.testing.assert_array_equal(part["gap"][:, 0], OFFSET - part.x[:, 0])
    assert part.f_contact[-1, 0] > 1.0 >= part.f_contact[:-1, 0].max()
    full, _ = wall_task(compiled=False)      # the loop the user stage keeps the run on
    same(part, type(full)({k: v[:len(part)] for k, v in full.signals.items()}, full.meta),
         skip=["gap"])


def test_a_log_column_cannot_take_a_used_name():
    class Clash(Stage):
        def start(self, run):
            run.column("tau", 2)

    with pytest.raises(ValueError, match="log column 'tau' already exists"):
        wall_task(duration=0.01, stages=[Clash()])


def test_a_scenario_run_is_unchanged_by_passing_its_default_stages():
    sc = forcelab.scenarios.get("baseline/impedance-wall")
    s = sc.setup(sc.configure({"sim.duration": 0.2}), "model")
    a = s.simulate()
    s = sc.setup(sc.configure({"sim.duration": 0.2}), "model")
    b = simulate(s.plant, s.controller, s.reference, s.duration, s.dt_control, s.substeps,
                 sensors=s.sensors, q0=s.q0, v0=s.v0, faults=s.faults,
                 stages=default_stages(s.max_speed, s.safety))
    same(a, b)


def test_stages_given_with_what_only_the_defaults_use_or_not_stages_are_refused():
    with pytest.raises(ValueError, match=r"max_speed= and safety= would be ignored"):
        wall_task(duration=0.01, stages=[], max_speed=5.0)
    with pytest.raises(ValueError, match=r"max_speed= and safety= would be ignored"):
        wall_task(duration=0.01, stages=[Divergence()], safety=False)
    with pytest.raises(TypeError, match=r"stages\[1\] = .*Divergence.* is not a Stage"):
        wall_task(duration=0.01, stages=[LimitLog(), Divergence])
