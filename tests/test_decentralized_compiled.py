"""Paper A's subsystems in one compiled call a tick (``controllers/decentralized_compiled``)
against their Python forms: the same commands, sliding variables, estimates and adapted
parameters, bit for bit, tick after tick, in every mode a method builds."""

import copy
import math

import numpy as np
import pytest

from forcelab.controllers.decentralized_hybrid import (HybridGains, HybridSubsystem,
                                                       RBFSensorGains)
from forcelab.controllers.impedance_fuzzy import ImpedanceSubsystem, TargetImpedanceGains
from forcelab.estimators import FuzzyForceSoftSensor
from forcelab.scenarios import get


def _twins(sub):
    """The subsystem and a deep copy of it on its Python form."""
    slow = copy.deepcopy(sub)
    slow.compiled = False
    return sub, slow


def _state(sub):
    """Every array and float a subsystem's tick writes."""
    nets = [sub.h] if isinstance(sub, HybridSubsystem) else [sub.M, sub.G, sub.C, sub.Ff,
                                                              sub.Z]
    arrays = []
    for n in nets:
        arrays += [a for a in (getattr(n, k, None) for k in ("weights", "centres", "widths",
                                                             "theta", "xi")) if a is not None]
    s = sub.sensor
    if s is not None:
        b = getattr(s, "net", None) or s.basis
        arrays += [a for a in (getattr(b, k, None) for k in ("weights", "centres", "widths",
                                                             "theta")) if a is not None]
        arrays += [s._xi, s._z, np.array([s.value])]
    lags = [sub._int.y] if isinstance(sub, HybridSubsystem) else [sub._mu.y, sub._p.y]
    sig = sub.s if isinstance(sub, HybridSubsystem) else sub.sigma
    return arrays + lags + [np.array([sig, sub.F, sub.f_hat])]


def _drive(fast, slow, rng, ticks=300, f_ext=False, teacher=False, midway=None):
    """Both subsystems on the same random inputs; assert equal after every tick
    (``midway(sub)`` applied to both half-way: a change the kernel's cached arrays see)."""
    for k in range(ticks):
        if midway is not None and k == ticks // 2:
            midway(fast), midway(slow)
        x, xdot = rng.normal(0.5, 0.05), rng.normal(0, 0.2)
        refs = rng.normal(0.5, 0.05), rng.normal(0, 0.1)
        f_d, f_u = rng.normal(5, 2), rng.normal(5, 5)
        extra = dict(f_ext=rng.normal(4, 1) if f_ext else None,
                     f_teacher=rng.normal(5, 1) if teacher and k % 3 else None)
        if isinstance(fast, HybridSubsystem):
            args = (1e-3, x, xdot, *refs, f_d, f_u)
        else:
            args = (1e-3, x, xdot, *refs, rng.normal(0, 1), f_d, f_u)
        a, b = fast.step(*args, **extra), slow.step(*args, **extra)
        assert a == b or (math.isnan(a) and math.isnan(b)), k
        for u, v in zip(_state(fast), _state(slow)):
            np.testing.assert_array_equal(u, v, err_msg=f"tick {k}")


@pytest.mark.parametrize("mode, sensor, eps, bound", [
    ("force", True, 0.0, None), ("force", True, 0.01, 2.0), ("force", False, 0.0, 0.5),
    ("motion", False, 0.0, None), ("motion", False, 0.02, None)])
def test_method1_subsystem_is_its_python_form(rng, mode, sensor, eps, bound):
    """Method 1 (Eqs. 5–6): the soft sensor's estimate and law, or an outside estimate, the
    integral's clamp, ``sign`` and its boundary layer; the teacher's supervised term
    (``-improved``) included."""
    gains = HybridGains(eps=eps)
    sub = HybridSubsystem(mode, gains, RBFSensorGains().sensor(400.0) if sensor else None)
    sub.bound_force_integral(bound)
    fast, slow = _twins(sub)
    _drive(fast, slow, rng, f_ext=mode == "force" and not sensor, teacher=sensor,
           midway=lambda s: s.bound_force_integral(0.05))       # a tighter clamp, mid-run


@pytest.mark.parametrize("mode, sensor, eps", [("force", True, 0.0), ("force", True, 0.05),
                                               ("force", False, 0.0), ("motion", False, 0.0)])
def test_method2_subsystem_is_its_python_form(rng, mode, sensor, eps):
    """Method 2 (Eqs. 9–13): the five fuzzy systems and their laws, the fuzzy soft sensor and
    Eq. (13-e) with its teacher, the two ZOH lags."""
    sub = ImpedanceSubsystem(mode, TargetImpedanceGains(eps=eps),
                             FuzzyForceSoftSensor(50.0, eta_teacher=400.0) if sensor else None)
    fast, slow = _twins(sub)
    _drive(fast, slow, rng, teacher=sensor)


@pytest.mark.parametrize("name", ["du-zhu/method1-2dof-improved", "du-zhu/method2-2dof",
                                  "du-zhu/observer-2dof"])
def test_a_run_is_the_python_forms_run(name):
    """A whole run (1 s, into contact) gives the same signals and diagnostics bitwise with
    the subsystems on their Python forms."""
    sc = get(name)
    runs = []
    for flag in (True, False):
        setup = sc.setup(sc.configure({"sim.duration": 1.0}), "model")
        for sub in setup.controller.subsystems:
            sub.compiled = flag
        runs.append(setup.simulate())
    a, b = runs
    assert np.max(np.abs(a.f_contact)) > 1.0                  # it reached the wall
    for k in ("q", "v", "tau", "f_est", "x"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k), err_msg=k)
    for k in a.diag_names:
        np.testing.assert_array_equal(a.diag(k), b.diag(k), err_msg=k)
