"""The hostile-constructor corpus: every public component built directly from Python.

For every public class of ``forcelab.robots``, ``environments``, ``controllers``,
``estimators``, ``plants``, ``transmissions``, ``approximators``, ``references`` (and
``forcelab.sensors.Channel``), :data:`SPECS` gives one set of valid arguments. Each numeric
argument (and every numeric field of a controller's gains dataclass, nested sections
included) is then replaced by each hostile value of :data:`HOSTILE`: ``nan``, ``inf``,
``-inf``, an array with a NaN entry, an array of the wrong length or shape, a string and
``None``. Every case must raise a ``ValueError`` whose message names the argument (the
field name, or the alias listed for it), or be accepted where the value is legal (the
``legal`` set of the argument). No other exception may escape and no warning may be
raised. Everything is checked at construction; nothing is simulated.
"""

from __future__ import annotations

import dataclasses
import math
import re
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

from forcelab import (
    approximators,
    controllers,
    environments,
    estimators,
    plants,
    references,
    robots,
    transmissions,
)
from forcelab.approximators import APPENDIX_II_CENTRES, APPENDIX_II_SPREAD
from forcelab.controllers.nonfragile_hinf import (
    DOFDesign,
    NonFragileHinfDecentralized,
    NonFragileHinfGains,
    NonFragileHinfHybrid,
    NonFragileHinfHybridGains,
)
from forcelab.controllers.robust_hybrid import (
    ComplianceFrame,
    HybridTask,
    PointMass2LinkRegressor,
    RobustHybridGains,
)
from forcelab.references import Constant
from forcelab.robots.regressors import planar_2r_regressor
from forcelab.sensors import Channel, WristSensor
from forcelab.studies.zhou.problem import ZHOU_PRINTED_GAINS

HOSTILE = ("nan", "inf", "-inf", "nan-entry", "wrong-shape", "string", "None")

R2 = robots.get("planar-2dof")           # nq = task_dim = 2
EXO = robots.get("exoskeleton-2dof")
CFG_A = robots.get("config-a")


def hostile(valid, label):
    """The hostile value ``label`` for an argument whose valid value is ``valid``."""
    if label == "nan":
        return math.nan
    if label == "inf":
        return math.inf
    if label == "-inf":
        return -math.inf
    if label == "string":
        return "abc"
    if label == "None":
        return None
    arr = np.asarray(valid, dtype=float)
    if label == "nan-entry":
        if arr.ndim == 0:
            return [float(arr), math.nan]
        bad = arr.copy()
        bad.flat[0] = math.nan
        return bad
    if label == "wrong-shape":
        if arr.ndim == 0:                # 3 values: neither a scalar nor one per joint/axis
            return [float(arr)] * 3
        if arr.ndim == 1:
            return np.append(arr, arr[-1])
        return np.vstack([arr, arr[-1:]])
    raise AssertionError(label)


def is_numeric(v) -> bool:
    if isinstance(v, (bool, str)) or v is None:
        return False
    if isinstance(v, (int, float, np.ndarray)):
        return True
    return isinstance(v, (tuple, list)) and len(v) > 0 and all(
        isinstance(x, (int, float)) and not isinstance(x, bool) for x in np.ravel(v))


@dataclass
class Spec:
    """One public constructor, its valid keyword arguments and what is legal.

    ``build(**kwargs)`` constructs it. A key ``"gains.k_p"`` replaces a (nested) field of
    the dataclass under ``gains``; numeric fields of the dataclasses named in ``expand`` are
    enumerated automatically. ``legal[arg]``: the hostile labels that are legal values of
    ``arg``; ``alias[arg]``: another word the message may use to name it; ``skip``: arguments
    not to vary (not numeric, or covered elsewhere).
    """

    label: str
    build: Callable[..., Any]
    kwargs: dict
    expand: tuple = ()
    legal: dict = field(default_factory=dict)
    alias: dict = field(default_factory=dict)
    skip: tuple = ()

    def arguments(self):
        out = {}
        for key, value in self.kwargs.items():
            if key in self.expand:
                for name, v in _fields(value, key):
                    out[name] = v
            elif key not in self.skip and is_numeric(value):
                out[key] = value
        return {k: v for k, v in out.items() if k not in self.skip}


def _fields(dc, prefix):
    for f in dataclasses.fields(dc):
        v = getattr(dc, f.name)
        if dataclasses.is_dataclass(v):
            yield from _fields(v, f"{prefix}.{f.name}")
        elif is_numeric(v):
            yield f"{prefix}.{f.name}", v


def _replace(dc, path, value):
    head, _, rest = path.partition(".")
    return dataclasses.replace(dc, **{head: _replace(getattr(dc, head), rest, value)
                                      if rest else value})


def construct(spec: Spec, key=None, value=None):
    kwargs = dict(spec.kwargs)
    if key is not None:
        head, _, rest = key.partition(".")
        kwargs[head] = _replace(kwargs[head], rest, value) if rest else value
    return spec.build(**kwargs)


# ------------------------------------------------------------------------------ the table
def _rbf_centres(m, n):
    return np.repeat(np.linspace(-1.0, 1.0, m)[:, None], n, axis=1)


_DESIGN = DOFDesign(ZHOU_PRINTED_GAINS, np.eye(4), np.eye(4), 1.0)
NEVER = ("inf",)           # a time that never comes
OPTIONAL = ("None",)

SPECS = [
    # ---------------------------------------------------------------------- robots
    Spec("RobotModel", robots.RobotModel,
         {"model": R2.model, "ee_frame": "ee", "task_rows": np.eye(3)[:2], "task_origin": (0.0, 0.0, 0.0)},
         legal={"task_rows": OPTIONAL, "task_origin": OPTIONAL}),
    Spec("JointLimits", robots.JointLimits,
         {"lower": np.array([-1.0, -1.0]), "upper": np.array([1.0, 1.0]),
              "velocity": np.array([10.0, 10.0]), "effort": np.array([200.0, 200.0])}),
    Spec("JointModule", robots.JointModule,
         {"axis": (0.0, 0.0, 1.0), "lower": -1.0, "upper": 1.0, "velocity_limit": 10.0, "effort_limit": 200.0},
         # inf: a limit the arm does not declare (the papers' modules)
         legal={"velocity_limit": NEVER, "effort_limit": NEVER, "lower": ("-inf",),
                "upper": NEVER}),
    Spec("LinkModule", robots.LinkModule,
         {"length": (1.0, 0.0, 0.0), "mass": 1.0, "com": (0.5, 0.0, 0.0),
              "inertia": np.diag([0.01, 0.08, 0.08])},
         legal={"com": OPTIONAL, "inertia": OPTIONAL}),
    *[Spec(f"robots.get({name!r})", lambda _n=name, **kw: robots.get(_n, **kw),
           {k: (tuple(v) if isinstance(v, (tuple, list)) else v)
            for k, v in robots.parameters(name).items()},
           legal={"inertia": OPTIONAL})
      for name in robots.names()],
    # ---------------------------------------------------------------- environments
    Spec("Environment", environments.Environment, {}),
    Spec("CompliantEnvironment", environments.CompliantEnvironment, {}),
    Spec("FreeSpace", environments.FreeSpace, {"dim": 2}, legal={"dim": OPTIONAL}),
    Spec("SpringWall", environments.SpringWall,
         {"normal": (1.0, 0.0), "offset": 1.0, "stiffness": 1000.0, "damping": 5.0},
         # the wall does not know the robot: check(robot) refuses a normal of another size
         legal={"normal": ("wrong-shape",)}),
    Spec("HolonomicConstraint", environments.HolonomicConstraint,
         {"phi": lambda q: np.array([q[0] - 0.5]), "alpha": 20.0, "beta": 20.0}),
    Spec("HolonomicConstraint.plane",
         lambda **kw: environments.HolonomicConstraint.plane(R2, **kw),
         {"normal": (1.0, 0.0), "offset": 1.0, "alpha": 20.0, "beta": 20.0}),
    Spec("PlaneSurface", environments.PlaneSurface, {"normal": (1.0, 0.0), "offset": 1.0},
         legal={"normal": ("wrong-shape",)}),
    Spec("JointLock", environments.JointLock, {"joint": 1, "value": 0.5}),
    Spec("config_a_plane", environments.config_a_plane,
         {"l1": 1.0, "l2": 1.0, "offset": 1.0, "alpha": 20.0, "beta": 20.0}),
    Spec("config_b_cylinder", environments.config_b_cylinder,
         {"l1": 1.0, "l2": 1.0, "radius": 1.5, "alpha": 20.0, "beta": 20.0}),
    Spec("HumanArm", environments.HumanArm,
         {"intention": environments.JointSpaceIntention(EXO, (-1.2, 0.9)), "stiffness": 300.0,
              "damping": 10.0}),
    Spec("JointSpaceIntention", environments.JointSpaceIntention,
         {"robot": EXO, "signals": (-1.2, 0.9)}),
    Spec("SmoothStep", environments.SmoothStep, {"v0": 0.0, "v1": 1.0, "t0": 2.0, "ramp": 2.0},
         legal={"t0": NEVER}),
    Spec("Subject", environments.Subject,
         {"name": "s", "age": 24, "mass": 54.5, "stiffness": 250.0, "stiffness_braced": 400.0,
              "t_stiffen": 14.0, "t_relax": 24.0, "damping": 8.0, "amplitude": (0.40, 0.46),
              "phase": (0.25, 0.20), "period": 8.0, "shift": (0.08, -0.06), "t_shift": 9.0, "ramp": 2.0},
         # t_stiffen = inf is legal only with t_relax = inf (t_relax must come after it)
         legal={"t_relax": NEVER, "t_shift": NEVER}),
    # ----------------------------------------------------------------- controllers
    Spec("Controller", controllers.Controller, {}),
    Spec("JointPDGravity", controllers.JointPDGravity,
         {"robot": R2, "gains": controllers.JointPDGains(stiffness=(100.0, 100.0), damping=(20.0, 20.0))},
         expand=("gains",)),
    Spec("JointPDFeedforward", controllers.JointPDFeedforward,
         {"robot": R2, "gains": controllers.JointPDGains(stiffness=(100.0, 100.0), damping=(20.0, 20.0))},
         expand=("gains",)),
    Spec("CartesianImpedance", controllers.CartesianImpedance,
         {"robot": R2, "gains": controllers.ImpedanceGains()}, expand=("gains",)),
    Spec("ParallelForcePosition", controllers.ParallelForcePosition,
         {"robot": R2, "gains": controllers.ParallelForceGains()}, expand=("gains",)),
    Spec("OperationalSpaceControl", controllers.OperationalSpaceControl,
         {"robot": R2, "gains": controllers.ModalForceGains(
             natural_frequency=(12.0, 12.0), damping_ratio=(1.0, 1.0), force_kp=(0.5, 0.0),
             force_ki=(20.0, 0.0))}, expand=("gains",)),
    Spec("DecentralizedHybridRBF", controllers.DecentralizedHybridRBF,
         {"robot": R2, "force_axes": (0,), "gains": controllers.HybridRBFGains()}, expand=("gains",)),
    Spec("DecentralizedHybridRBFImproved", controllers.DecentralizedHybridRBFImproved,
         {"robot": R2, "force_axes": (0,), "gains": controllers.HybridRBFImprovedGains()},
         expand=("gains",)),
    Spec("DecentralizedHybridObserver", controllers.DecentralizedHybridObserver,
         {"robot": R2, "force_axes": (0,), "gains": controllers.HybridObserverGains()},
         expand=("gains",)),
    Spec("ImpedanceFuzzyForce", controllers.ImpedanceFuzzyForce,
         {"robot": R2, "force_axes": (0,), "gains": controllers.ImpedanceFuzzyGains()},
         expand=("gains",)),
    Spec("ImpedanceFuzzyForceImproved", controllers.ImpedanceFuzzyForceImproved,
         {"robot": R2, "force_axes": (0,), "gains": controllers.ImpedanceFuzzyImprovedGains()},
         expand=("gains",)),
    Spec("RobustHybridMotionForce", controllers.RobustHybridMotionForce,
         {"regressor": PointMass2LinkRegressor(), "gains": RobustHybridGains(),
              "frame": ComplianceFrame(0.0), "selection": (0.0, 1.0)},
         expand=("gains",)),
    Spec("ComplianceFrame", ComplianceFrame, {"angle": 0.3}),
    Spec("HybridTask", HybridTask,
         {"frame": ComplianceFrame(0.0), "position": (1.0, 0.5), "force": (0.0, 10.0),
              "selection": (0.0, 1.0), "surface": (0.0, 1.0), "stiffness": 800.0}),
    Spec("PointMass2LinkRegressor", PointMass2LinkRegressor,
         {"lengths": (1.0, 1.0), "gravity": 9.81}),
    Spec("AdaptiveAdmittance", controllers.AdaptiveAdmittance,
         {"robot": EXO, "gains": controllers.AdmittanceGains(probe_amplitude=0.01,
                                                           highpass_hz=0.5)},
         expand=("gains",)),
    Spec("NonFragileHinfDecentralized", NonFragileHinfDecentralized,
         {"robot": CFG_A, "drive": transmissions.HarmonicDrive(), "gains": NonFragileHinfGains(),
              "design": _DESIGN, "constraint": environments.config_a_plane()},
         expand=("gains",)),
    Spec("NonFragileHinfHybrid", NonFragileHinfHybrid,
         {"robot": CFG_A, "drive": transmissions.HarmonicDrive(),
              "gains": NonFragileHinfHybridGains(), "design": _DESIGN,
              "constraint": environments.config_a_plane()},
         expand=("gains",)),
    Spec("DOFDesign", DOFDesign,
         {"gains": ZHOU_PRINTED_GAINS, "Y": np.eye(4), "N": np.eye(4), "leak": 1.0,
              "perturbation_F": 1.0}),
    # ------------------------------------------------------------------ estimators
    Spec("RBFForceSoftSensor", estimators.RBFForceSoftSensor,
         {"n_hidden": 5, "centres": _rbf_centres(5, 3), "widths": (1.0,) * 5, "eta_w": 50.0,
              "eta_c": 0.5, "eta_b": 0.5, "eta_teacher": 10.0},
         legal={"centres": OPTIONAL}),
    Spec("FuzzyForceSoftSensor", estimators.FuzzyForceSoftSensor,
         {"eta": 50.0, "centres": APPENDIX_II_CENTRES, "spread": APPENDIX_II_SPREAD, "eta_teacher": 10.0},
         legal={"centres": ("wrong-shape",)}),     # any number (>= 2) of centres
    Spec("JointTorqueObserver", estimators.JointTorqueObserver,
         {"robot": R2, "bandwidth": (20.0, 30.0)}),
    Spec("MomentumObserver", estimators.MomentumObserver, {"robot": R2, "bandwidth": (20.0, 30.0)}),
    Spec("DisturbanceObserver", estimators.DisturbanceObserver,
         {"regressor": planar_2r_regressor, "n_params": 5, "nq": 2, "gain": (1.2, 1.8),
              "gamma": (0.04, 0.04), "theta": (0.1, 0.1), "dt": 0.04, "W0": np.ones((2, 5))},
         legal={"dt": OPTIONAL, "W0": OPTIONAL}),
    Spec("SecondOrderHighPass", estimators.SecondOrderHighPass,
         {"cutoff_hz": 1.0, "dt": 0.04, "size": 2}),
    Spec("StiffnessObserver", estimators.StiffnessObserver,
         {"alpha": 10.0, "dt": 0.04, "size": 2, "sigma0": 1000.0, "inertia": 0.5, "damping": 10.0,
              "sigma_min": 1.0, "sigma_max": 1e4, "highpass_hz": 1.0},
         legal={"dt": OPTIONAL, "highpass_hz": OPTIONAL}),
    Spec("HarmonicDriveTorqueEstimator", estimators.HarmonicDriveTorqueEstimator,
         {"drive": transmissions.HarmonicDrive()}),
    Spec("FreeSpaceTorqueTable", estimators.FreeSpaceTorqueTable,
         {"t": (0.0, 1.0, 2.0), "tau": np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])}),
    # ---------------------------------------------------------------------- plants
    Spec("ModelPlant", plants.ModelPlant, {"robot": R2, "payload_mass": 0.5}),
    Spec("MujocoPlant", lambda **kw: plants.MujocoPlant(**kw),
         {"robot": R2, "payload_mass": 0.5, "contact_friction": 0.1, "physics_dt": 1e-3},
         legal={"physics_dt": OPTIONAL}),
    Spec("JointFriction", plants.JointFriction, {"viscous": 0.1, "coulomb": 0.2, "smoothing": 0.01}),
    Spec("SinusoidalDisturbance", plants.SinusoidalDisturbance,
         {"amplitude": 1.0, "omega": 2.0, "phase": 0.1}),
    # --------------------------------------------------------------- transmissions
    Spec("Transmission", transmissions.Transmission, {}),
    Spec("RigidTransmission", transmissions.RigidTransmission, {}),
    Spec("HarmonicDrive", transmissions.HarmonicDrive,
         {"ratio": 100.0, "motor_inertia": 1e-5, "motor_damping": 1e-4, "L_fo": 1e4, "a_f": 0.02,
              "L_go": 5.0, "a_g": 10.0, "torsion_damping": 20.0}),
    # --------------------------------------------------------------- approximators
    Spec("RBFNetwork", approximators.RBFNetwork,
         {"n_inputs": 2, "n_hidden": 3, "n_outputs": 1, "centres": _rbf_centres(3, 2),
              "widths": (1.0, 1.0, 1.0), "weights": np.zeros((3, 1))},
         legal={"centres": OPTIONAL, "weights": OPTIONAL}),
    Spec("RBFNetwork.grid", approximators.RBFNetwork.grid,
         {"lows": (-1.0, -1.0), "highs": (1.0, 1.0), "per_axis": 3, "n_outputs": 1, "width_scale": 1.0}),
    Spec("RBFBank", approximators.RBFBank,
         {"nets": (approximators.RBFNetwork.grid((-1.0, -1.0), (1.0, 1.0), 3),) * 2}),
    Spec("RBFBank.grid", approximators.RBFBank.grid,
         {"k": 2, "lows": (-1.0, -1.0), "highs": (1.0, 1.0), "per_axis": 3, "n_outputs": 1,
              "width_scale": 1.0}),
    Spec("FuzzyBasis", approximators.FuzzyBasis,
         {"n_inputs": 1, "centres": APPENDIX_II_CENTRES, "spread": APPENDIX_II_SPREAD, "n_outputs": 1,
              "theta0": np.zeros((7, 1))},
         legal={"theta0": OPTIONAL}),          # 8 centres do not match theta0's 7 rules
    # ------------------------------------------------------------------ references
    Spec("Signal", references.Signal, {}),
    Spec("Constant", references.Constant, {"c": 1.0}),
    Spec("Sine", references.Sine, {"offset": 0.1, "amplitude": 0.2, "omega": 3.0, "phase": 0.4}),
    Spec("Cosine", references.Cosine, {"offset": 0.1, "amplitude": 0.2, "omega": 3.0, "phase": 0.4}),
    Spec("Ramp", references.Ramp, {"start": 0.1, "rate": 0.2}),
    Spec("Sum", references.Sum, {"terms": (Constant(1.0), Constant(2.0))}),
    Spec("TrajectoryReference", references.TrajectoryReference,
         {"position": (0.1, 0.2), "force": (1.0, 0.0), "joint": (0.3, 0.4)},
         # no robot here: simulate() checks the sizes against the task
         legal={"position": ("wrong-shape", "None"), "force": ("wrong-shape", "None"),
                "joint": ("wrong-shape", "None")}),
    Spec("ReferenceAdaptation", references.ReferenceAdaptation,
         {"nq": 2, "dt": 0.04, "learning_gain": (0.02, 0.02), "bound": (1.9, 1.9), "force_gain": (1.0, 1.0)},
         legal={"dt": OPTIONAL}),
    Spec("BezierFit", references.BezierFit, {"size": 2, "dt": 0.04}, legal={"dt": OPTIONAL}),
    # --------------------------------------------------------------------- sensors
    Spec("sensors.Channel", Channel, {"noise_std": 0.01, "bias": 0.1, "dropout": 0.1}),
    Spec("sensors.WristSensor", WristSensor, {"noise_std": 0.01, "bias": 0.1, "dropout": 0.1,
                                              "tool_mass": 1.0, "tool_com": (0.0, 0.0, 0.05),
                                              "tip": (0.0, 0.0, 0.1)}),
]

#: Public classes that are not built by a spec, and why.
NOT_BUILT = {"GainWarning": "a warning category, raised by the task-space controllers"}

#: Cases known to fail, owned elsewhere: ``(label, argument): reason``.
KNOWN: dict = {}   # (label, argument) -> why a hostile value is still accepted


def _exported():
    """Every public class of the component packages (gains dataclasses are built through
    their controllers)."""
    mods = (robots, environments, controllers, estimators, plants, transmissions, approximators,
            references)
    return {name for mod in mods for name in mod.__all__
            if isinstance(getattr(mod, name), type) and not name.endswith("Gains")}


def test_every_public_class_has_a_spec():
    built = {s.label.split(".")[0] for s in SPECS}
    missing = _exported() - built - set(NOT_BUILT)
    assert not missing, f"no spec for {sorted(missing)}"


def _token_in(message: str, key: str, spec: Spec) -> bool:
    """Does ``message`` name the argument ``key`` (its last dotted part, or its alias) as a
    word of its own (case-insensitive)?"""
    tokens = [key.split(".")[-1], *([spec.alias[key]] if key in spec.alias else [])]
    return any(re.search(rf"(?<![\w]){re.escape(t)}(?![\w])", message, re.IGNORECASE)
               for t in tokens)


def run_spec(spec: Spec):
    """Failures of one spec: ``[(argument, label, what happened)]``, and the case count."""
    failures, n = [], 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        construct(spec)                                  # the valid arguments build
        for key, valid in spec.arguments().items():
            legal = spec.legal.get(key, ())
            for label in HOSTILE:
                n += 1
                value = hostile(valid, label)
                try:
                    construct(spec, key, value)
                except ValueError as exc:
                    msg = str(exc)
                    if label in legal:
                        failures.append((key, label, f"legal value refused: {msg}"))
                    elif not _token_in(msg, key, spec):
                        failures.append((key, label, f"message does not name it: {msg}"))
                    elif len(msg) > 400 or "\n" in msg:
                        failures.append((key, label, f"message not one short line: {msg!r}"))
                except Exception as exc:                  # noqa: BLE001 - the point of the test
                    failures.append((key, label, f"{type(exc).__name__}: {str(exc)[:160]}"))
                else:
                    if label not in legal:
                        failures.append((key, label, "accepted"))
    return failures, n


@pytest.mark.parametrize("spec", SPECS, ids=[s.label for s in SPECS])
def test_hostile_arguments_are_refused_by_name(spec):
    failures, _ = run_spec(spec)
    failures = [f for f in failures if (spec.label, f[0]) not in KNOWN]
    assert not failures, f"{spec.label}:\n" + "\n".join(
        f"  {k} = <{lab}>: {what}" for k, lab, what in failures)


def test_known_gaps_are_still_open():
    """A gap listed in :data:`KNOWN` that has been closed must leave the list."""
    for label, key in KNOWN:
        spec = next(s for s in SPECS if s.label == label)
        failures, _ = run_spec(spec)
        assert any(f[0] == key for f in failures), \
            f"{label} {key} now refuses hostile values: remove it from KNOWN"


def test_joint_limits_admit_infinite_bounds_never_nan():
    inf = math.inf
    lim = robots.JointLimits([-inf, -1.0], [inf, 1.0], [inf, 10.0], [inf, 200.0])
    assert lim.upper[0] == inf
    with pytest.raises(ValueError, match="lower"):
        robots.JointLimits([math.nan, -1.0], [1.0, 1.0], [1.0, 1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="one entry per joint"):
        robots.JointLimits([-1.0, -1.0], [1.0], [1.0, 1.0], [1.0, 1.0])


def test_corpus_size():
    n = sum(len(s.arguments()) * len(HOSTILE) for s in SPECS)
    assert len(SPECS) >= 60 and n >= 1000, (len(SPECS), n)


# --------------------------------------------------------------------------- robots.get
N_JOINTS = {"planar-2dof": 2, "reconfigurable-3dof": 3, "config-a": 2, "config-b": 2,
            "vertical-2link-point-mass": 2, "exoskeleton-2dof": 2, "panda": 7, "ur5": 6, "fr3": 7}


@pytest.mark.parametrize("name", robots.names())
def test_robot_sizes_are_refused_by_name_not_truncated(name):
    n = N_JOINTS[name]
    assert robots.get(name).nq == n
    params = robots.parameters(name)
    for key in ("lengths", "masses", "inertia"):
        if key not in params:
            continue
        size = len(params[key]) if params[key] is not None else n
        for wrong in (size + 1, size - 1):
            with pytest.raises(ValueError, match=key):
                robots.get(name, **{key: (1.0,) * wrong})
    with pytest.raises(ValueError, match="lenghts"):
        robots.get(name, lenghts=(1.0, 1.0))
    with pytest.raises(ValueError, match="robot"):
        robots.get("no-such-arm")


def test_planar_2dof_with_three_lengths_is_refused():
    with pytest.raises(ValueError, match=r"lengths.*\(2,\)"):
        robots.get("planar-2dof", lengths=(1.0, 1.0, 1.0))


# ------------------------------------------------------------------ RobotModel entry points
Q_METHODS = ("fk", "jacobian", "kinematics", "mass_matrix", "gravity", "potential_energy",
             "within_limits")
QV_METHODS = ("coriolis_matrix", "bias", "jacobian_dot_v", "task_velocity", "kinetic_energy")


@pytest.mark.parametrize("bad", [np.zeros(3), np.zeros(1), np.zeros((2, 2)), "abc", None],
                         ids=["len3", "len1", "2x2", "string", "None"])
def test_robot_model_refuses_a_wrong_q_by_name(bad):
    r = robots.get("planar-2dof")
    ok = np.array([0.1, 0.2])
    for meth in Q_METHODS:
        with pytest.raises(ValueError, match=r"\bq\b"):
            getattr(r, meth)(bad)
    for meth in QV_METHODS:
        with pytest.raises(ValueError, match=r"\bq\b"):
            getattr(r, meth)(bad, ok)
        with pytest.raises(ValueError, match=r"\bv\b"):
            getattr(r, meth)(ok, bad)
    for args, name in (((bad, ok, ok), "q"), ((ok, bad, ok), "v"), ((ok, ok, bad), "a")):
        with pytest.raises(ValueError, match=rf"\b{name}\b"):
            r.inverse_dynamics(*args)
    for args, name in (((bad, ok, ok), "q"), ((ok, bad, ok), "v"), ((ok, ok, bad), "tau")):
        with pytest.raises(ValueError, match=rf"\b{name}\b"):
            r.forward_dynamics(*args)
    with pytest.raises(ValueError, match="x"):
        r.inverse_kinematics(bad)
    if bad is not None:
        with pytest.raises(ValueError, match="q0"):
            r.inverse_kinematics([1.0, 1.0], bad)


def test_robot_model_entry_points_still_take_lists_and_arrays():
    r = robots.get("planar-2dof")
    q = np.array([0.3, 0.5])
    np.testing.assert_array_equal(r.fk(q), r.fk(q.copy()))
    _x, J = r.kinematics(q)
    np.testing.assert_array_equal(J, r.jacobian(q))
    assert r.within_limits(q)
