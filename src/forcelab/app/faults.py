"""The fault matrix: scenarios run under each fault of :mod:`forcelab.faults`, and what
happened to each: it ran to the end and is judged ok, degraded or unsafe
(:func:`forcelab.verdicts.judge`: overshoot, windup, contact losses, lag, limit violations,
and its force and motion RMS errors against the fault-free run's), stopped safely
(:class:`~forcelab.SafeStop`, with the reason and its ``cause`` where the stop names one),
diverged (:class:`~forcelab.SimulationDiverged`, with the time), or the fault does not apply
(why). The fault-free run has its own verdict (``FaultRow.free_verdict``, the matrix's
first column), so a cell's findings can be told from the scenario's own.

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
from forcelab.verdicts import DEFAULT, STATUSES, Criteria, errors, judge, num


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

#: A run that finished is judged ``ok`` / ``degraded`` / ``unsafe`` (:data:`STATUSES`).
OUTCOMES = (*STATUSES, "stopped", "diverged", "not applicable")


@dataclass
class FaultRow:
    """What one scenario did under one fault. Metrics are of true signals (``metrics.summary``:
    force RMS error [N], motion RMS error [m] or, for joint-space tasks, [rad]), NaN where the
    run did not finish or the task has none; ``*_free`` are the fault-free run's.
    ``verdict`` is the one-line :meth:`~forcelab.verdicts.Verdict.text` of a finished run
    (``"unsafe: windup, 197 N at the end = 19.7× f_d, …"``), ``free_verdict`` the fault-free
    run's; ``force_ratio`` / ``motion_ratio`` the RMS errors over the fault-free run's; ``peak_force``
    [N], ``overshoot`` [1 of f_d], ``contact_losses`` and ``limit_violations`` the verdict's
    numbers; ``cause`` a safe stop's ``SafeStop.cause`` (``""`` when it names none)."""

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
    verdict: str = ""
    free_verdict: str = ""
    force_ratio: float = math.nan
    motion_ratio: float = math.nan
    peak_force: float = math.nan
    overshoot: float = math.nan
    contact_losses: float = math.nan
    limit_violations: float = math.nan
    cause: str = ""


def _motion(m: dict) -> float:
    return m.get("rms_position", m.get("rms_joint", math.nan))


def _command_finite(res) -> bool:
    return all(bool(np.all(np.isfinite(res[k]))) for k in ("tau", "tau_applied")
               if k in res.signals)


_RAN = "ran"


def _run(scenario, overrides: dict, plant: str, seed: int):
    """``(outcome, t, result, detail, controller)`` of one run (``outcome`` ``"ran"`` for a
    run that finished, to be judged; ``controller``: ``None`` where the set-up was refused);
    a safe stop's ``detail`` starts with its ``cause`` in brackets where it names one."""
    try:
        setup = scenario.setup(scenario.configure(overrides), plant)
    except ValueError as exc:
        return "not applicable", math.nan, None, str(exc), None
    try:
        return _RAN, math.nan, setup.simulate(seed), "", setup.controller
    except SafeStop as exc:
        cause = getattr(exc, "cause", None)
        return ("stopped", exc.t, exc.result, f"[{cause}] {exc}" if cause else str(exc),
                setup.controller)
    except SimulationDiverged as exc:
        return "diverged", exc.t, exc.result, str(exc), setup.controller


def fault_matrix(scenarios: Sequence, faults: Mapping[str, dict] = DEFAULT_FAULTS,
                 duration: float | None = None, plant: str = "model",
                 progress: Callable | None = None, seed: int = 0,
                 criteria: Criteria = DEFAULT) -> list[FaultRow]:
    """Run each scenario fault-free and then under each fault; one :class:`FaultRow` per
    scenario × fault, in that order. Each run that finishes is judged
    (:func:`forcelab.verdicts.judge` with ``criteria``, against the fault-free run).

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
        m_free = summary(free) if outcome == _RAN else {}
        judged = (judge(free, criteria).text() if outcome == _RAN
                  else f"{outcome} at {_t(free)}")
        ref = errors(free) if outcome == _RAN else None
        for label, setting in faults.items():
            row = _fault_row(sc, label, setting, base, free, m_free, ctrl, plant, seed,
                             criteria, ref)
            row.free_verdict = judged
            rows.append(row)
            done += 1
            if progress is not None:
                progress(done, total, f"{sc.name} · {label}")
    return rows


def _t(res) -> str:
    t = res.t if res is not None and len(res) else ()
    return f"{t[-1]:.3g} s" if len(t) else "?"


def _fault_row(sc, label, setting, base, free, m_free, ctrl, plant, seed, criteria,
               ref) -> FaultRow:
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
    m = summary(res) if outcome == _RAN else {}
    cause = detail[1:detail.index("]")] if outcome == "stopped" and detail.startswith("[") \
        else ""
    row = FaultRow(sc.name, name, label, text, outcome, t, m.get("rms_force", nan),
                   m_free.get("rms_force", nan), _motion(m), _motion(m_free),
                   res is None or _command_finite(res), "; ".join([*notes, detail][-2:]
                                                                  if detail else notes),
                   cause=cause)
    if outcome == _RAN:
        v = judge(res, criteria, free=ref)
        n = v.numbers
        row.outcome, row.verdict = v.status, v.text()
        row.force_ratio, row.motion_ratio = n.get("force_ratio", nan), n.get("motion_ratio", nan)
        row.peak_force, row.overshoot = n["peak_force"], n["overshoot"]
        row.contact_losses, row.limit_violations = n["contact_losses"], n["limit_violations"]
    return row


def _ratios(row: FaultRow) -> str:
    """The force and motion ratios the verdict's text does not name already."""
    text = row.verdict or ""
    parts = [f"{k} ×{num(v)}" for k, v, named in (("F", row.force_ratio, "force ×"),
                                                  ("x", row.motion_ratio, "motion ×"))
             if math.isfinite(v) and named not in text]
    return f" ({', '.join(parts)})" if parts else ""


def cell(row: FaultRow) -> str:
    """A matrix cell: the verdict of a finished run (``"ok"``, ``"degraded: motion ×72"``,
    ``"unsafe: windup, …"``) with its force and motion RMS errors as multiples of the
    fault-free run's (``F ×…, x ×…``, each unless the verdict names it); ``"stopped at t"``
    (with the safety layer's cause where it names one), ``"diverged at t"`` or ``"n/a"``."""
    if row.outcome in STATUSES:
        return (row.verdict or row.outcome) + _ratios(row)
    if row.outcome == "not applicable":
        return "n/a"
    cause = f" ({row.cause})" if row.cause else ""
    return f"{row.outcome}{cause} at {row.t:.3g} s"


def matrix_markdown(rows: Sequence[FaultRow]) -> str:
    """The compact grid: one line per scenario, its fault-free run's verdict, then one column
    per fault (:func:`cell`: the verdict with the force and motion errors as multiples of the
    fault-free run's)."""
    faults = list(dict.fromkeys(r.fault for r in rows))
    grid: dict[str, dict[str, str]] = {}
    free: dict[str, str] = {}
    for r in rows:
        grid.setdefault(r.scenario, {})[r.fault] = cell(r)
        free.setdefault(r.scenario, r.free_verdict)
    return markdown_table(["scenario", "fault-free", *faults],
                          [[s, free[s], *(cells.get(f, "") for f in faults)]
                           for s, cells in grid.items()])


def write_fault_matrix(rows: Sequence[FaultRow], stem) -> tuple[Path, Path]:
    """Write ``<stem>.csv`` (every field of every row) and ``<stem>.md`` (the grid, then the
    rows); returns both paths."""
    return write_records(stem, rows, preamble="## Fault matrix\n\n" + matrix_markdown(rows) + "\n## Runs\n\n")
