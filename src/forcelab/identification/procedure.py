"""The identification procedure: an arm's inertial parameters and joint friction from its own
run, as a cell would take them before a task (issue 26, parts 3–5).

:func:`identify_arm`: the excitation is designed on the controller's *told* model
(:mod:`~forcelab.identification.excitation`), run on the true plant moved into free space
(:func:`free_space`: a table or a wall in the excitation's way would put its forces into the
torques) through the run's own sensors (:mod:`~forcelab.identification.experiment`: what a
recorder keeps, never the true signals); Eq. (1) is fitted on every period but the last
(:func:`~forcelab.identification.inertial.fit`: base columns, the others told), and the
last period validates it: the torques the identified and the told model predict there
against the measured ones. :func:`record_of` is the ``identified.json`` that
``forcelab identify`` writes and ``nominal.model_file`` reads. The identified values are
never read from the plant's objects.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forcelab.identification.excitation import design_excitation
from forcelab.identification.experiment import record, selected
from forcelab.identification.ft_sensor import ToolFit, choose_poses, fit_tool
from forcelab.identification.inertial import fit, parameters, rotor_torques, stacked


@dataclass(frozen=True)
class Identified:
    """What :func:`identify_arm` found: the :class:`~forcelab.identification.InertialFit`,
    the told parameters (their friction entries zero: no controller models friction), the
    validation period's torque RMS errors [N m] of the identified and the told model
    (``rms_identified``, ``rms_told``) against the measured torques' RMS (``rms_torque``),
    and the validation period's ``(t, measured, identified, told)`` torques."""

    label: str
    fit: object
    told: np.ndarray
    rms_identified: float
    rms_told: float
    rms_torque: float
    validation: tuple


def told_robot(controller):
    """The controller's own arm model; ``ValueError`` where it has none (a regressor-based
    law, Paper C's)."""
    robot = getattr(controller, "robot", None)
    if robot is None or not hasattr(robot, "inverse_dynamics"):
        raise ValueError(f"{type(controller).__name__} has no arm model to identify "
                         "(its nominal model is a regressor)")
    return robot


def free_space(plant):
    """``plant`` with its environment moved away: the same arm, transmission, friction and
    disturbance in a new plant object. The model plant, and the MuJoCo plant with rigid
    joints and its contact calibrated (the harmonic drive's rotors are refused by name)."""
    from forcelab.plants import ModelPlant

    if type(plant) is ModelPlant:
        return ModelPlant(plant.robot, transmission=plant.transmission,
                          friction=plant.friction, disturbance=plant.disturbance)
    if type(plant).__name__ == "MujocoPlant":
        from forcelab.plants.mujoco_plant import MujocoPlant

        if plant.rotors is not None or plant.native is not None:
            raise ValueError("identify on MuJoCo: rigid joints and the calibrated contact "
                             "only (this plant has harmonic-drive rotors or native contact)")
        return MujocoPlant(plant.robot, None, transmission=plant.transmission,
                           friction=plant.friction, disturbance=plant.disturbance,
                           physics_dt=plant.physics_dt, enforce_limits=plant.enforce_limits,
                           saturate_effort=plant.saturate_effort)
    raise ValueError(f"identify runs on the model or the MuJoCo plant, not "
                     f"{type(plant).__name__}")


def start_pose(told, q0) -> np.ndarray:
    """Where the excitation starts: ``q0`` (default: the model's neutral pose) kept 0.2 rad
    inside every finite joint limit."""
    lo, hi = told.limits.lower, told.limits.upper
    start = np.asarray(q0 if q0 is not None else told.neutral(), float)
    return np.clip(start, np.where(np.isfinite(lo), lo + 0.2, -np.inf),
                   np.where(np.isfinite(hi), hi - 0.2, np.inf))


def identify_arm(plant, told, sensors=None, q0=None, *, periods: int = 3,
                 period: float = 8.0, iterations: int = 10, cutoff: float = 5.0,
                 torque_noise_std: float = 0.02, seed: int = 0, label: str = "") -> Identified:
    """Identify ``plant``'s arm as ``told`` parameterises it (see the module); ``periods``
    ≥ 2 (fit, then validate)."""
    if int(periods) < 2:
        raise ValueError(f"identify needs at least 2 periods (fit, then validate), got {periods}")
    e = design_excitation(told, start_pose(told, q0), period=period, iterations=iterations,
                          seed=seed)
    rec = record(free_space(plant), told, e, sensors, periods=int(periods),
                 torque_noise_std=torque_noise_std, seed=seed)
    rows, Q, V, A, tau = selected(rec, cutoff)
    times = rec.t[rows]
    fitting = times < rec.t[0] + (int(periods) - 1) * e.period   # the last period validates
    told_theta = parameters(told, None)
    result = fit(told, Q[fitting], V[fitting], A[fitting], tau[fitting], told_theta)
    Yv = stacked(told, Q[~fitting], V[~fitting], A[~fitting])
    measured = tau[~fitting].reshape(-1)
    rotor = rotor_torques(told, A[~fitting])
    pred_id, pred_told = Yv @ result.theta + rotor, Yv @ told_theta + rotor
    return Identified(label, result, told_theta, _rms(pred_id - measured),
                      _rms(pred_told - measured), _rms(measured),
                      (times[~fitting], tau[~fitting], pred_id.reshape(-1, told.nq),
                       pred_told.reshape(-1, told.nq)))


def _rms(a) -> float:
    return float(np.sqrt(np.mean(a * a)))


def record_of(found: Identified) -> dict:
    """The ``identified.json`` record of ``found``: every parameter with its value, standard
    error, whether it was identified and its told value; the condition number, the number
    of samples, the validation errors."""
    f = found.fit
    return {"scenario": found.label,
            "parameters": [{"name": n, "value": float(v), "stderr": float(s),
                            "identified": bool(i), "told": float(t)}
                           for n, v, s, i, t in zip(f.names, f.theta, f.stderr,
                                                    f.identified, found.told)],
            "condition": f.condition, "samples": f.samples,
            "validation": {"rms_identified": found.rms_identified,
                           "rms_told": found.rms_told, "rms_torque": found.rms_torque}}


def wrist_poses(told, q0, count: int, rng) -> np.ndarray:
    """``count`` joint configurations (rows) that turn the wrist: ``q0`` with its last three
    joints drawn uniformly inside their limits (0.2 rad in), the others kept."""
    lo, hi = told.limits.lower[-3:], told.limits.upper[-3:]
    lo = np.where(np.isfinite(lo), lo + 0.2, -np.pi)
    hi = np.where(np.isfinite(hi), hi - 0.2, np.pi)
    Q = np.tile(np.asarray(q0, float), (int(count), 1))
    Q[:, -3:] = rng.uniform(lo, hi, (int(count), 3))
    return Q


def identify_tool(plant, sensor, told, q0, *, poses: int = 8, candidates: int = 40,
                  seed: int = 0) -> ToolFit:
    """A wrist sensor's tool and bias from static poses (Eq. 3 of
    :mod:`~forcelab.identification.ft_sensor`): ``candidates`` wrist configurations
    (:func:`wrist_poses`), of which :func:`~forcelab.identification.choose_poses` keeps
    ``poses`` for the condition number on the gravity directions ``told``'s kinematics give;
    at each the arm rests in free space (:func:`free_space`) and ``sensor``
    (:class:`~forcelab.sensors.WristSensor`) reads its wrench. The fit's ``condition``
    reports how well the poses pose it."""
    rng = np.random.default_rng([seed, 2])
    Q = wrist_poses(told, q0, candidates, rng)
    G = np.array([told.pose(q)[1].T @ np.array([0.0, 0.0, -9.81]) for q in Q])
    keep = choose_poses(G, poses)
    free = free_space(plant)
    wrenches = []
    for q in Q[keep]:
        free.reset(q, np.zeros_like(q))
        wrenches.append(sensor.wrench(free.observe(np.zeros_like(q)), rng))
    return fit_tool(G[keep], np.array(wrenches))
