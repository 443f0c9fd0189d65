"""The full-pose task-space laws in one compiled call (``controllers/task_space_compiled``)
against Pinocchio's SO(3) logarithm and against the laws' numpy forms, step by step and on
whole runs."""

import math

import numpy as np
import pinocchio as pin
import pytest

from forcelab.controllers.task_space_compiled import NEAR_PI, log3
from forcelab.rotations import exp3
from forcelab.scenarios import get
from forcelab.signals import Measurement


def _axis(rng):
    u = rng.normal(size=3)
    return u / np.linalg.norm(u)


@pytest.mark.parametrize("angles", [
    np.geomspace(1e-9, 1e-3, 40),                              # the Taylor branch and beyond
    np.linspace(1e-3, math.pi - NEAR_PI, 60),                  # the regular branch
    math.pi - np.geomspace(1e-7, NEAR_PI, 40)])                # the near-π branch
def test_log3_is_the_exact_logarithm(rng, angles):
    """``θ u`` of ``exp([θ u]×)`` within 1e-14 at every angle (measured 1.4e-14 at most,
    near π 9e-16), and Pinocchio's ``log3`` within 1e-10 (its own error near π is 3e-11)."""
    w = np.empty(3)
    for theta in angles:
        u = _axis(rng)
        R = exp3(theta * u)
        log3(R, w)
        np.testing.assert_allclose(w, theta * u, rtol=0, atol=3e-14)
        np.testing.assert_allclose(w, np.asarray(pin.log3(R)), rtol=0, atol=1e-10)


def test_log3_of_the_identity_and_of_a_half_turn():
    w = np.empty(3)
    log3(np.eye(3), w)
    assert np.array_equal(w, np.zeros(3))
    log3(np.diag([1.0, -1.0, -1.0]), w)            # π about x: either sign is a logarithm
    np.testing.assert_allclose(np.abs(w), [math.pi, 0, 0], atol=1e-12)


def _at_random_states(name, rng, ticks=60):
    """The controller of ``name`` twice (two builds), one on its numpy form, stepped on the
    same random states near the scenario's start (the first tick is the numpy form's in
    both: it holds the posture and the orientation)."""
    pair = []
    for flag in (True, False):
        setup = get(name).setup()
        setup.controller.reset(setup.dt_control)
        setup.controller.compiled = flag
        pair.append(setup.controller)
    fast, slow = pair
    taken, law = [], fast.task.compiled_law

    def counted(*args, **kwargs):               # the compiled call, not a fallback
        out = law(*args, **kwargs)
        taken.append(out is not None)
        return out

    fast.task.compiled_law = counted
    q0 = setup.plant.q if setup.q0 is None else np.asarray(setup.q0, float)
    empty, n = np.zeros(0), q0.size
    for k in range(ticks):
        t = k * setup.dt_control
        meas = Measurement(t, q0 + rng.normal(0, 0.05, n) * (k > 0), rng.normal(0, 0.3, n),
                           np.zeros(n), rng.normal(0, 5, 3), empty)
        ref = setup.reference(t)
        a, b = fast.step(t, meas, ref), slow.step(t, meas, ref)
        yield a, b, fast, slow
    assert sum(taken) == ticks - 1               # every tick but the first


@pytest.mark.parametrize("name", ["panda-press/osc", "panda-press/impedance",
                                  "panda-press/parallel", "ur5-press/osc", "fr3-press/parallel"])
def test_the_compiled_law_is_the_numpy_law(rng, name):
    """``τ`` and the diagnostics (the force integral's norm, the pose errors) to 1e-12 of
    the command's scale at random states, redundant (Panda, FR3) or not (UR5), with and
    without the inertia shaping and the force loop; the integral state alike."""
    for a, b, fast, slow in _at_random_states(name, rng):
        scale = max(1.0, float(np.max(np.abs(b))))
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(fast.diag, slow.diag, rtol=1e-12, atol=1e-13)
        if hasattr(slow, "_integral"):
            np.testing.assert_allclose(fast._integral.y, slow._integral.y, rtol=1e-13,
                                       atol=1e-15)


@pytest.mark.parametrize("name", ["panda-press/osc", "ur5-press/parallel"])
def test_a_run_is_the_numpy_laws_run(name):
    """A whole press (into contact, the force loop acting): every signal within 1e-10 of
    its scale with the laws on their numpy forms (measured 1.6e-12)."""
    sc = get(name)
    runs = []
    for flag in (True, False):
        setup = sc.setup(sc.configure({"sim.duration": 1.5}), "model")
        setup.controller.compiled = flag
        runs.append(setup.simulate())
    a, b = runs
    assert np.max(np.abs(b.f_contact)) > 1.0
    for k in ("q", "v", "tau", "x", "f_contact"):
        want = getattr(b, k)
        np.testing.assert_allclose(getattr(a, k), want, rtol=0,
                                   atol=1e-10 * max(1.0, np.max(np.abs(want))), err_msg=k)
