"""The fault matrix: scenarios run under each fault of :mod:`forcelab.faults`, and what
happened to each: it survived (with its true-signal metrics beside the fault-free run's),
stopped safely (:class:`~forcelab.SafeStop`, with the reason), diverged
(:class:`~forcelab.SimulationDiverged`, with the time), or the fault does not apply (why).

    rows = fault_matrix(["baseline/impedance-wall", "zhou/config-a-improved"], duration=1.0)
    write_fault_matrix(rows, "out/faults")     # faults.csv, faults.md
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from forcelab.faults import SafeStop
from forcelab.metrics import summary
from forcelab.report.tables import markdown_table, write_records
from forcelab.scenarios import get
from forcelab.sensors import CHANNELS
from forcelab.sim.simulate import SimulationDiverged


@dataclass(frozen=True)
class Relative:
    """A fault magnitude relative to the fault-free run: ``fraction`` × the peak ``|signal|``
    over its second half (the steady part, past the start-up transient). So one matrix
    saturates every scenario comparably, whatever its torques and forces."""

    signal: str
    fraction: float

    def __call__(self, free) -> float:
        x = np.abs(np.asarray(free[self.signal], float))
        x = x[len(x) // 2:]
        return float(self.fraction * np.max(x)) if x.size else 0.0

    def __str__(self) -> str:
        return f"{self.fraction:g} × peak |{self.signal}|"


#: The faults of the default matrix, at representative magnitudes: ``label -> {field: value}``
#: (``faults.<field>`` keys; a :class:`Relative` value is computed from the fault-free run).
DEFAULT_FAULTS: dict[str, dict] = {
    "dropout 20 ms": {"dropout_burst": 0.02},
    "NaN 1 %": {"nan_rate": 0.01},
    "stuck 100 ms": {"stuck_sensor": 0.1},
    "delay 2 ticks": {"delay_ticks": 2},
    "jitter 20 %": {"jitter": 0.2},
    "torque limit 80 %": {"torque_limit": Relative("tau", 0.8)},
    "F/T saturation 80 %": {"force_saturation": Relative("f_contact", 0.8)},
    "contact loss 50 ms": {"contact_loss": 0.05},
}

#: One scenario per controller of forcelab, each paper's faithful method and its improved
#: variant: the default of ``forcelab faults``.
EVERY_CONTROLLER = (
    "baseline/impedance-wall", "baseline/parallel-force-wall",
    "du-zhu/method1-2dof", "du-zhu/method1-2dof-improved", "du-zhu/method2-2dof",
    "du-zhu/method2-2dof-improved", "du-zhu/observer-2dof",
    "zhou/config-a", "zhou/config-a-force-improved", "zhou/config-a-hybrid",
    "robust-hybrid/sign", "robust-hybrid/sat",
    "huang/subject-1", "huang/subject-1-improved",
)

#: The sensor channels each sensor fault acts on (a note says when the controller reads none).
_FAULT_CHANNELS = {"dropout_burst": CHANNELS, "nan_rate": CHANNELS,
                   "stuck_sensor": ("joint_torque", "force"), "force_saturation": ("force",)}

OUTCOMES = ("survived", "stopped", "diverged", "not applicable")


@dataclass
class FaultRow:
    """What one scenario did under one fault. Metrics are of true signals (``metrics.summary``:
    force RMS error [N], motion RMS error [m] or, for joint-space tasks, [rad]), NaN where the
    run did not survive or the task has none; ``*_free`` are the fault-free run's."""

    scenario: str
    controller: str
    fault: str
    setting: str
    outcome: str
    t: float
    rms_force: float
    rms_force_free: float
    rms_motion: float
    rms_motion_free: float
    command_finite: bool
    detail: str


def _motion(m: dict) -> float:
    return m.get("rms_position", m.get("rms_joint", math.nan))


def _command_finite(res) -> bool:
    return all(bool(np.all(np.isfinite(res[k]))) for k in ("tau", "tau_applied")
               if k in res.signals)


def _run(scenario, overrides: dict, plant: str, seed: int):
    """``(outcome, t, result, detail, controller)`` of one run (``controller``: ``None``
    where the set-up was refused)."""
    try:
        setup = scenario.setup(scenario.configure(overrides), plant)
    except ValueError as exc:
        return "not applicable", math.nan, None, str(exc), None
    try:
        return "survived", math.nan, setup.simulate(seed), "", setup.controller
    except SafeStop as exc:
        return "stopped", exc.t, exc.result, str(exc), setup.controller
    except SimulationDiverged as exc:
        return "diverged", exc.t, exc.result, str(exc), setup.controller


def fault_matrix(scenarios: Sequence, faults: Mapping[str, dict] = DEFAULT_FAULTS,
                 duration: float | None = None, plant: str = "model",
                 progress: Callable | None = None, seed: int = 0) -> list[FaultRow]:
    """Run each scenario fault-free and then under each fault; one :class:`FaultRow` per
    scenario × fault, in that order.

    Parameters
    ----------
    scenarios : sequence of str or Scenario
        Catalog names (``forcelab.scenarios.names()``) or :class:`~forcelab.scenario.Scenario`.
    faults : mapping ``label -> {field: value}``
        The ``faults.<field>`` settings of each column (default :data:`DEFAULT_FAULTS`); a
        :class:`Relative` value is computed from the scenario's fault-free run.
    duration : float, optional
        [s] Every run's ``sim.duration`` (default: each scenario's own).
    plant : ``"model"`` or ``"mujoco"``
    progress : callable ``(k, n, label) -> None``, optional
        Called after each run (``n`` = scenarios × (faults + 1)), ``label`` naming it.
    seed : int
        The sensor-noise and fault seed of every run.

    Only ``ValueError`` (a fault that does not apply), :class:`~forcelab.SafeStop` and
    :class:`~forcelab.SimulationDiverged` are outcomes; any other exception propagates (a bug).
    """
    base = {} if duration is None else {"sim.duration": float(duration)}
    total, done = len(scenarios) * (len(faults) + 1), 0
    rows = []
    for sc in scenarios:
        sc = get(sc) if isinstance(sc, str) else sc
        outcome, _, free, detail, ctrl = _run(sc, base, plant, seed)
        done += 1
        if progress is not None:
            progress(done, total, f"{sc.name} · fault-free")
        if ctrl is None:               # the scenario itself cannot be built: not a fault's doing
            raise ValueError(f"{sc.name}: {detail}")
        m_free = summary(free) if outcome == "survived" else {}
        for label, setting in faults.items():
            rows.append(_fault_row(sc, label, setting, base, free, m_free, ctrl, plant, seed))
            done += 1
            if progress is not None:
                progress(done, total, f"{sc.name} · {label}")
    return rows


def _fault_row(sc, label, setting, base, free, m_free, ctrl, plant, seed) -> FaultRow:
    nan = math.nan
    name, channels = type(ctrl).__name__, tuple(getattr(ctrl, "channels", CHANNELS))
    values, notes = {}, []
    for key, value in setting.items():
        if isinstance(value, Relative):
            value = value(free) if len(free) else 0.0
            if not value > 0:
                return FaultRow(sc.name, name, label, f"{key} = 0", "not applicable", nan, nan,
                                m_free.get("rms_force", nan), nan, _motion(m_free), True,
                                f"{setting[key]} is 0 in the fault-free run")
        values[key] = value
        used = _FAULT_CHANNELS.get(key)
        if used is not None and not set(used) & set(channels):
            notes.append(f"{'/'.join(used)} not read by the controller")
    text = ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                     for k, v in values.items())
    over = base | {f"faults.{k}": v for k, v in values.items()}
    outcome, t, res, detail, _ = _run(sc, over, plant, seed)
    m = summary(res) if outcome == "survived" else {}
    return FaultRow(sc.name, name, label, text, outcome, t, m.get("rms_force", nan),
                    m_free.get("rms_force", nan), _motion(m), _motion(m_free),
                    res is None or _command_finite(res), "; ".join([*notes, detail][-2:]
                                                                   if detail else notes))


def _worsening(row: FaultRow) -> float:
    """The true force RMS error (the motion error where the task has no force) under the
    fault, as a multiple of the fault-free run's."""
    for err, free in ((row.rms_force, row.rms_force_free), (row.rms_motion, row.rms_motion_free)):
        if math.isfinite(err) and math.isfinite(free) and free > 0:
            return err / free
    return math.nan


def _cell(row: FaultRow) -> str:
    if row.outcome == "survived":
        ratio = _worsening(row)
        return "survived" if not math.isfinite(ratio) else f"survived ×{ratio:.3g}"
    if row.outcome == "not applicable":
        return "n/a"
    return f"{row.outcome} at {row.t:.3g} s"


def matrix_markdown(rows: Sequence[FaultRow]) -> str:
    """The compact grid: one line per scenario, one column per fault; a survivor's cell gives
    its true force error (motion error without a force task) as a multiple of the fault-free
    run's RMS."""
    faults = list(dict.fromkeys(r.fault for r in rows))
    grid: dict[str, dict[str, str]] = {}
    for r in rows:
        grid.setdefault(r.scenario, {})[r.fault] = _cell(r)
    return markdown_table(["scenario", *faults],
                          [[s, *(cells.get(f, "") for f in faults)] for s, cells in grid.items()])


def write_fault_matrix(rows: Sequence[FaultRow], stem) -> tuple[Path, Path]:
    """Write ``<stem>.csv`` (every field of every row) and ``<stem>.md`` (the grid, then the
    rows); returns both paths."""
    return write_records(stem, rows, preamble="## Fault matrix\n\n" + matrix_markdown(rows) + "\n## Runs\n\n")
