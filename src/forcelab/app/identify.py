"""``forcelab identify``: a scenario's arm identified on its own true plant (issue 26).

The scenario is built as it runs (its true plant, its sensors: the ``-realistic`` twin's are
a real cell's), and its plant moved into free space (:func:`free_space`); the excitation (:mod:`forcelab.identification.excitation`) is designed on
the controller's told model and run on that plant (:mod:`~forcelab.identification.experiment`,
the recorder's view only); Eq. (1) is fitted on every period but the last
(:func:`~forcelab.identification.inertial.fit`: base columns, the others told), and the last
period validates it: the torques the identified model and the told one predict there
against the measured ones. Written: ``identified.json`` (the parameters, their standard
errors, which were identified, the told values, the validation errors) and
``torques.png``. The identified values are never read from the plant's objects.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from forcelab.files import atomic_write_text
from forcelab.identification import design_excitation, fit, parameters, stacked
from forcelab.identification.experiment import record, selected
from forcelab.scenarios import catalog


@dataclass(frozen=True)
class Identified:
    """What ``identify`` found: the :class:`~forcelab.identification.InertialFit`, the told
    parameters (its friction entries zero: no controller models friction), and the validation period's torque RMS errors [N m] of the identified and
    the told model (``rms_identified``, ``rms_told``) against the measured torques' RMS
    (``rms_torque``)."""

    scenario: str
    fit: object
    told: np.ndarray
    rms_identified: float
    rms_told: float
    rms_torque: float
    validation: tuple


def told_robot(setup):
    """The controller's own arm model; ``ValueError`` where the scenario's controller has
    none (a regressor-based law, Paper C's)."""
    robot = getattr(setup.controller, "robot", None)
    if robot is None or not hasattr(robot, "inverse_dynamics"):
        raise ValueError(f"{type(setup.controller).__name__} has no arm model to identify "
                         "(its nominal model is a regressor)")
    return robot


def free_space(plant):
    """The scenario's true plant with its environment moved away (an identification runs
    in free space: a table or a wall in the excitation's way would put its forces into the
    torques): the same arm, transmission, friction and disturbance, a new plant object. The
    model plant only."""
    from forcelab.plants import ModelPlant

    if type(plant) is not ModelPlant:
        raise ValueError(f"identify runs on the model plant, not {type(plant).__name__}")
    return ModelPlant(plant.robot, transmission=plant.transmission, friction=plant.friction,
                      disturbance=plant.disturbance)


def identify(name: str, overrides: dict | None = None, periods: int = 3,
             period: float = 8.0, iterations: int = 10, cutoff: float = 5.0,
             torque_noise_std: float = 0.02, seed: int = 0) -> Identified:
    """Identify scenario ``name``'s arm (see the module); ``periods`` ≥ 2."""
    if int(periods) < 2:
        raise ValueError(f"identify needs at least 2 periods (fit, then validate), got {periods}")
    setup = catalog.get(name).setup(catalog.get(name).configure(overrides or {}), "model")
    told = told_robot(setup)
    lo, hi = told.limits.lower, told.limits.upper
    start = np.asarray(setup.q0 if setup.q0 is not None else told.neutral(), float)
    start = np.clip(start, np.where(np.isfinite(lo), lo + 0.2, -np.inf),
                    np.where(np.isfinite(hi), hi - 0.2, np.inf))
    e = design_excitation(told, start, period=period, iterations=iterations, seed=seed)
    rec = record(free_space(setup.plant), told, e, setup.sensors, periods=int(periods),
                 torque_noise_std=torque_noise_std, seed=seed)
    rows, Q, V, A, tau = selected(rec, cutoff)
    times = rec.t[rows]
    fit_rows = times < rec.t[0] + (int(periods) - 1) * e.period   # the last period validates
    told_theta = parameters(told, None)
    result = fit(told, Q[fit_rows], V[fit_rows], A[fit_rows], tau[fit_rows], told_theta)
    Yv = stacked(told, Q[~fit_rows], V[~fit_rows], A[~fit_rows])
    measured = tau[~fit_rows].reshape(-1)
    pred_id, pred_told = Yv @ result.theta, Yv @ told_theta
    rms = lambda a: float(np.sqrt(np.mean(a * a)))  # noqa: E731
    return Identified(name, result, told_theta, rms(pred_id - measured),
                      rms(pred_told - measured), rms(measured),
                      (times[~fit_rows], tau[~fit_rows], pred_id.reshape(-1, told.nq),
                       pred_told.reshape(-1, told.nq)))


def write(found: Identified, out_dir) -> list[Path]:
    """``identified.json`` and ``torques.png`` in ``out_dir``; their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    f = found.fit
    record_ = {"scenario": found.scenario,
               "parameters": [{"name": n, "value": float(v), "stderr": float(s),
                               "identified": bool(i), "told": float(t)}
                              for n, v, s, i, t in zip(f.names, f.theta, f.stderr,
                                                       f.identified, found.told)],
               "condition": f.condition, "samples": f.samples,
               "validation": {"rms_identified": found.rms_identified,
                              "rms_told": found.rms_told, "rms_torque": found.rms_torque}}
    js = out / "identified.json"
    atomic_write_text(js, json.dumps(record_, indent=2) + "\n")
    return [js, _plot(found, out / "torques.png")]


def _plot(found: Identified, path: Path) -> Path:
    from forcelab.sim.plot import new_figure

    t, tau, pred, told = found.validation
    n = tau.shape[1]
    fig, axes = new_figure(n, 1, figsize=(8, 1.6 * n + 1), sharex=True, squeeze=False)
    for j, ax in enumerate(axes[:, 0]):
        ax.plot(t, tau[:, j], ".", ms=2, color="0.4", label="measured")
        ax.plot(t, pred[:, j], ".", ms=2, color="C0", label="identified")
        ax.plot(t, told[:, j], ".", ms=2, color="C3", label="told", alpha=0.6)
        ax.set_ylabel(f"τ{j + 1} [N m]")
    axes[0, 0].legend(loc="upper right", fontsize=7, ncol=3)
    axes[-1, 0].set_xlabel("t [s] (the validation period)")
    fig.suptitle(f"{found.scenario}: torques of the validation period (RMS error identified "
                 f"{found.rms_identified:.3g}, told {found.rms_told:.3g} N m)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path
