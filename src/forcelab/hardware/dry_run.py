"""The hardware loop's dry run: everything :func:`forcelab.hardware.run` checks, without moving.

Connects, reads the state, checks the model agreement, the joint limits at the robot's pose
and at ``q0``, the distance to ``q0`` and the start move it would take, the reference's reach
(:func:`forcelab.safety.reference_reach` on the nominal model), and the controller's first
command on the current state with the anchored reference (finite, inside the efforts once
the robot's gravity is removed, the gain warnings it gives on the nominal model). It never
starts a motion.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from forcelab.hardware.agreement import ModelMismatch, Tolerances, check as check_agreement
from forcelab.hardware.force import ForceSource
from forcelab.hardware.limits import HardwareLimits, Monitor
from forcelab.hardware.loop import (DT, MAX_START_DISTANCE, START_TOLERANCE, _limits, anchor,
                                    connect, start_distance)
from forcelab.faults import SafeStop
from forcelab.safety import reference_reach
from forcelab.signals import Measurement


@dataclass
class DryRun:
    """What the dry run found: ``ok`` and one line per check (``problems``: the failures)."""

    lines: list = field(default_factory=list)
    problems: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems

    def add(self, line: str, problem: bool = False) -> None:
        self.lines.append(("FAIL " if problem else "ok   ") + line)
        if problem:
            self.problems.append(line)


def dry_run(controller, reference, robot, duration: float = 10.0, *, model, q0=None,
            start: str = "move", force: str = "robot", ft=None,
            limits: HardwareLimits | dict | None = None,
            tolerances: Tolerances = Tolerances(),
            realtime: str = "enforce") -> DryRun:
    """The checks of :func:`forcelab.hardware.run` (same arguments), no motion; with
    ``force="robot"`` a wrench estimate that reads exactly zero is a problem (franky-sim does
    not simulate it: the controller's force loop would push without feedback)."""
    limits = _limits(limits)
    source = ForceSource(force, model, ft)
    report = DryRun()
    link = connect(robot, realtime)
    try:
        sample = link.read()
        report.add(f"connected: robot clock {sample.time:.3f} s, control command success rate "
                   f"{sample.success_rate:.3g}")
        if force == "robot" and not np.any(sample.O_F_ext):
            report.add("the robot's wrench estimate O_F_ext_hat_K reads exactly zero (a "
                       "simulator that does not estimate it?): use force='observer' or an "
                       "F/T sensor", problem=True)
        elif force != "none":
            f = source.read(sample, 0.0)
            report.add(f"force source {force!r}: {np.round(f, 3).tolist()} N at rest")
        try:
            a = check_agreement(model, sample, link.vendor_model(), tolerances)
            for line in a.lines():
                report.add(line)
        except ModelMismatch as exc:
            report.add(str(exc), problem=True)
        monitor = Monitor(limits, model, DT)
        q0 = sample.q.copy() if q0 is None else np.asarray(q0, float)
        for q, what in ((sample.q, "the robot's pose"), (q0, "the start pose q0")):
            try:
                monitor.check_pose(q, f"at {what}")
                lim = model.limits
                margin = np.minimum(q - lim.lower, lim.upper - q)
                report.add(f"joint limits at {what}: smallest margin {margin.min():.3f} rad "
                           f"(joint {int(margin.argmin())}), needed {limits.joint_margin:g}")
            except SafeStop as exc:
                report.add(str(exc), problem=True)
        dist, joint = start_distance(sample.q, q0)
        if dist <= START_TOLERANCE:
            report.add(f"at the start pose ({dist:.4f} rad)")
        elif start == "refuse" or dist > MAX_START_DISTANCE:
            report.add(f"the robot is {dist:.4f} rad (joint {joint}) from q0: the run would "
                       "refuse to start", problem=True)
        else:
            T = max(1.0, 1.875 * dist / limits.start_speed)
            report.add(f"start move: {dist:.4f} rad (joint {joint}) at peak "
                       f"{limits.start_speed:g} rad/s, about {T + 0.3:.1f} s")
        ref = anchor(reference, model, q0)
        try:
            reference_reach(model, ref, duration)
            report.add(f"reference inside the arm's reach over {duration:g} s (anchored "
                       f"by {np.round(ref.dx, 4).tolist()} m)")
        except ValueError as exc:
            report.add(str(exc), problem=True)
        ref = anchor(reference, model, sample.q)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            controller.reset(DT)
            meas = Measurement(0.0, sample.q, sample.dq, sample.tau_J, np.zeros(3), np.zeros(0))
            u = np.asarray(controller.step(0.0, meas, ref(0.0)), float)
        for w in caught:
            report.add(f"{w.category.__name__}: {w.message}", problem=True)
        if u.shape != (model.nq,) or not np.all(np.isfinite(u)):
            report.add(f"the controller's first command is not a finite ({model.nq},) "
                       f"vector: {u!r}", problem=True)
        else:
            sent = u - model.gravity(sample.q)
            over = np.abs(sent) > model.limits.effort
            report.add(f"first command (gravity removed): max |tau| {np.abs(sent).max():.3g} "
                       f"N m" + (f", past the effort of joint(s) {np.flatnonzero(over).tolist()}"
                                 if over.any() else ", inside the efforts"), problem=over.any())
        report.add(f"limits: force cap {limits.force_cap:g} N, joint speed "
                   f"{limits.joint_speed:g} x datasheet, tool speed {limits.cartesian_speed:g} "
                   f"m/s, joint margin {limits.joint_margin:g} rad, torque rate "
                   f"{limits.torque_rate:g} N m/s, workspace {list(limits.workspace) or 'none'}"
                   f", compute budget {1e3 * limits.budget:g} ms x {limits.misses} misses")
        return report
    finally:
        link.close()
