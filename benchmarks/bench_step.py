"""Per-tick cost of the closed loop on ``baseline/impedance-wall``, against MuJoCo's mj_step.

Reports medians over repeated blocks (the machines are noisy), and ratios against
``mj_step`` on the same 2-link arm measured in the same run. Run on demand:

    python benchmarks/bench_step.py [--repeats 15] [--ticks 2000]
"""

from __future__ import annotations

import argparse
import statistics
import time

import mujoco
import numpy as np

import forcelab
from forcelab import scenarios
from forcelab.robots.mjcf import mujoco_model


def _median_us(fn, ticks: int, repeats: int) -> float:
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(ticks):
            fn()
        samples.append((time.perf_counter() - t0) / ticks * 1e6)
    return statistics.median(samples)


def main(repeats: int = 15, ticks: int = 2000) -> dict:
    setup = scenarios.build("baseline/impedance-wall")
    plant, ctl, ref = setup.plant, setup.controller, setup.reference
    plant.reset(setup.q0)
    ctl.reset(setup.dt_control)
    sensors = setup.sensors
    rng = np.random.default_rng(0)
    u = np.zeros(plant.nq)
    truth = plant.observe(u)
    meas = sensors.measure(truth, rng)
    r = ref(0.0)
    dt = setup.dt_control

    plant_us = _median_us(lambda: plant.step(u, dt, setup.substeps), ticks, repeats)
    plant.reset(setup.q0)
    ctl_us = _median_us(lambda: ctl.step(0.0, meas, r), ticks, repeats)
    obs_us = _median_us(lambda: sensors.measure(plant.observe(u), rng), ticks, repeats)

    m = mujoco_model(plant.robot, timestep=dt)
    d = mujoco.MjData(m)
    d.qpos[:] = setup.q0
    mj_us = _median_us(lambda: mujoco.mj_step(m, d), ticks, repeats)

    mj_setup = scenarios.build("baseline/impedance-wall", plant="mujoco")
    mplant = mj_setup.plant
    mplant.reset(setup.q0)
    mj_plant_us = _median_us(lambda: mplant.step(u, dt, setup.substeps), ticks, repeats)
    mj_obs_us = _median_us(lambda: sensors.measure(mplant.observe(u), rng), ticks, repeats)

    t0 = time.perf_counter()
    forcelab.run("baseline/impedance-wall")
    scenario_s = time.perf_counter() - t0

    tick = plant_us + ctl_us + obs_us
    out = {"plant_step_us": plant_us, "controller_step_us": ctl_us, "observe_measure_us": obs_us,
           "closed_loop_tick_us": tick, "mj_step_us": mj_us,
           "plant_over_mj_step": plant_us / mj_us, "tick_over_mj_step": tick / mj_us,
           "mujoco_plant_step_us": mj_plant_us, "mujoco_observe_measure_us": mj_obs_us,
           "mujoco_tick_over_mj_step": (mj_plant_us + ctl_us + mj_obs_us) / mj_us,
           "scenario_10s_at_1kHz_s": scenario_s}
    print(f"median over {repeats} blocks of {ticks} ticks (baseline/impedance-wall, RK4, "
          f"{setup.substeps} substep):")
    for k, v in out.items():
        print(f"  {k:26s} {v:10.2f}")
    print(f"targets: tick <= 100 us -> {'met' if tick <= 100 else 'MISSED'}; "
          f"10 s scenario <= 2 s -> {'met' if scenario_s <= 2 else 'MISSED'}")
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--ticks", type=int, default=2000)
    a = ap.parse_args()
    main(a.repeats, a.ticks)
