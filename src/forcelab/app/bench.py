"""``forcelab bench``: what a tick costs, as multiples of MuJoCo's ``mj_step`` on the same arm.

The machines are noisy, so every figure is a median over repeated blocks, and every ratio is
against ``mj_step`` measured in the same process, on the arm of the same scenario (its links,
joints and time step; no contact). The medians are the thread's CPU time
(``time.thread_time``): on a loaded machine a preempted process accrues none, so the
ratios hold there too (every figure here is single-threaded: numpy's BLAS sees 2×2 to 7×7
arrays). The controller's tail (``controller_step_p99_us``) is wall time, call by call: what
a real-time loop sees. Timed here, never in the test suite.

    rows = bench(["baseline/impedance-wall"], ticks=500, repeats=7)
    write_records("out/bench", rows)
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from forcelab.scenarios import get


@dataclass
class BenchRow:
    """One scenario's costs [µs] and ratios to ``mj_step`` (``*_x``)."""

    scenario: str
    controller: str
    mj_step_us: float
    controller_step_us: float
    controller_step_p99_us: float
    plant_step_us: float
    tick_us: float
    tick_x: float
    loop: str
    python_tick_us: float
    python_tick_x: float
    run_tick_us: float
    run_tick_x: float
    mujoco_plant_step_us: float
    mujoco_tick_us: float
    mujoco_tick_x: float


def _median_us(fn: Callable, ticks: int, repeats: int) -> float:
    """Median over ``repeats`` blocks of the mean CPU time of ``fn()`` in a block of ``ticks``."""
    samples = []
    clock = time.thread_time                # CPU time: preemption does not count
    for _ in range(repeats):
        t0 = clock()
        for _ in range(ticks):
            fn()
        samples.append((clock() - t0) / ticks * 1e6)
    return statistics.median(samples)


def _each_us(fn: Callable, calls: int) -> np.ndarray:
    """The cost of each of ``calls`` calls [µs] (for tail latencies)."""
    out = np.empty(calls)
    clock = time.perf_counter_ns
    for i in range(calls):
        t0 = clock()
        fn()
        out[i] = (clock() - t0) * 1e-3
    return out


def _plant_us(plant, u, setup, ticks: int, repeats: int) -> float:
    """The plant's step under the command ``u`` held (the bench holds the arm's own gravity
    at the start: at rest, the step a run takes), each block from the run's start; a zero
    command dropped an arm into its joint stops within a block, which timed the stops'
    Pinocchio path on the Panda and the UR5 (74–98 µs) instead of the compiled step.
    Median."""
    q0 = np.array(setup.q0 if setup.q0 is not None else plant.q, dtype=float)
    v0 = None if setup.v0 is None else np.array(setup.v0, dtype=float)
    samples = []
    for _ in range(repeats):
        plant.reset(q0, v0)
        samples.append(_median_us(lambda: plant.step(u, setup.dt_control, setup.substeps),
                                  ticks, 1))
    plant.reset(q0, v0)
    return statistics.median(samples)


def _mj_step_us(setup, ticks: int, repeats: int) -> float:
    """``mj_step`` of the scenario's bare arm at its plant step (no contact, no drive)."""
    import mujoco

    from forcelab.robots.mjcf import mujoco_model

    robot = setup.plant.robot
    m = mujoco_model(robot, timestep=setup.dt_control / setup.substeps)
    d = mujoco.MjData(m)
    q0 = setup.q0 if setup.q0 is not None else robot.neutral()
    d.qpos[: robot.nq] = q0
    return _median_us(lambda: mujoco.mj_step(m, d), ticks, repeats) * setup.substeps


def _loop_us(setup, ticks: int, repeats: int, compiled: bool = True) -> tuple[float, str]:
    """A closed-loop tick of ``simulate`` (sensors, controller, log, plant), median, and
    the loop that ran it (``meta["loop"]``: ``compiled`` where the whole-run kernel covers
    the run, :mod:`forcelab.sim.compiled_run`; ``compiled=False``: the Python loop). The
    pre-run stability check is a cost per run, not per tick (3 ms on the 2-link arms, 6 µs
    a tick of a 500-tick block): it is left out here and counted in :func:`_run_us`."""
    short = replace(setup, duration=(ticks - 1) * setup.dt_control, stability=False,
                    compiled=compiled)
    loop = short.simulate().meta["loop"]           # also the kernels' first load
    return _median_us(short.simulate, 1, repeats) / ticks, loop


def _run_us(name: str, ticks: int, repeats: int, dt: float) -> float:
    """``forcelab.run`` of ``ticks`` ticks, set-up included, per tick, median."""
    sc = get(name)
    return _median_us(lambda: sc.run({"sim.duration": (ticks - 1) * dt}), 1, repeats) / ticks


def bench_one(name: str, ticks: int = 500, repeats: int = 7) -> BenchRow:
    """Every figure of :class:`BenchRow` for one scenario."""
    sc = get(name)
    setup = sc.setup(sc.config, "model")
    plant, ctl = setup.plant, setup.controller
    if setup.q0 is not None:
        plant.reset(setup.q0, setup.v0)
    ctl.reset(setup.dt_control)
    u = np.zeros(plant.nq)
    truth = plant.observe(u)
    meas = setup.sensors.measure(truth, np.random.default_rng(0))
    ref = setup.reference(0.0)
    each = _each_us(lambda: ctl.step(0.0, meas, ref), ticks * repeats)
    hold = plant.robot.gravity(truth.q)      # the arm held at rest: away from its stops
    plant_us = _plant_us(plant, hold, setup, ticks, repeats)
    mj = _mj_step_us(setup, ticks, repeats)
    tick, loop = _loop_us(setup, ticks, repeats)
    python_tick = _loop_us(setup, ticks, repeats, compiled=False)[0]
    run = _run_us(name, ticks, max(3, repeats // 2), setup.dt_control)
    mj_plant, mj_tick = _mujoco(sc, hold, ticks, repeats)
    return BenchRow(name, type(ctl).__name__, mj, float(np.median(each)),
                    float(np.percentile(each, 99)), plant_us, tick, tick / mj, loop,
                    python_tick, python_tick / mj, run, run / mj, mj_plant, mj_tick,
                    mj_tick / mj)


def _mujoco(sc, hold, ticks: int, repeats: int) -> tuple[float, float]:
    """The MuJoCo plant's step (under the command ``hold``, as :func:`_plant_us`) and
    closed-loop tick [µs]."""
    setup = sc.setup(sc.config, "mujoco")
    if setup.q0 is not None:
        setup.plant.reset(setup.q0, setup.v0)
    step = _plant_us(setup.plant, hold, setup, ticks, repeats)
    return step, _loop_us(setup, ticks, repeats)[0]


def bench(names: Sequence[str], ticks: int = 500, repeats: int = 7,
          progress: Callable | None = None) -> list[BenchRow]:
    """:func:`bench_one` of each scenario; ``progress(k, n)`` after each."""
    rows = []
    for k, name in enumerate(names):
        rows.append(bench_one(name, ticks, repeats))
        if progress is not None:
            progress(k + 1, len(names))
    return rows


def bench_reproduce(groups: Sequence[str], out_dir, progress=None) -> dict[str, float]:
    """Wall time [s] of ``forcelab reproduce GROUP`` for each group, run here in turn."""
    from forcelab.scenarios import reproduce

    times = {}
    for g in groups:
        t0 = time.perf_counter()
        reproduce(g, out_dir, progress=progress)
        times[g] = time.perf_counter() - t0
    return times
