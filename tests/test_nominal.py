"""Nominal is not true: the controller's models are its own objects, built from the
``nominal`` section; every scenario has a realistic twin."""

import numpy as np
import pytest

import forcelab
from forcelab import robots, scenarios
from forcelab.controllers.base import Controller
from forcelab.controllers.robust_hybrid import HybridTask
from forcelab.environments import SpringWall
from forcelab.environments.constraint import HolonomicConstraint
from forcelab.scenario import MILD, REALISTIC, realistic_overrides
from forcelab.sections import link_errors


def test_scaled_model_scales_mass_matrix_and_gravity_only():
    r = robots.get("reconfigurable-3dof")
    s = r.scaled(1.2)
    q, v = np.array([0.3, -0.4, 1.1]), np.array([0.5, -0.2, 0.7])
    np.testing.assert_allclose(s.mass_matrix(q), 1.2 * r.mass_matrix(q), rtol=1e-12)
    np.testing.assert_allclose(s.bias(q, v), 1.2 * r.bias(q, v), rtol=1e-12)
    np.testing.assert_array_equal(s.fk(q), r.fk(q))
    assert s.model is not r.model and s.data is not r.data
    with pytest.raises(ValueError, match="mass scale"):
        r.scaled(0.0)


class Replay(Controller):
    """Open loop: the recorded command of tick k."""

    def __init__(self, tau):
        super().__init__()
        self.tau = tau

    def step(self, t, meas, ref):
        k = int(round(t / self.dt))
        return self.tau[k]


def test_mass_scale_changes_the_controller_model_and_not_the_plant():
    name, over = "baseline/parallel-force-wall", {"sim.duration": 0.3}
    exact = scenarios.build(name, over)
    off = scenarios.build(name, {**over, "nominal.mass_scale": 1.2})
    q = exact.q0
    assert off.controller.robot.mass_matrix(q)[0, 0] == pytest.approx(
        1.2 * exact.controller.robot.mass_matrix(q)[0, 0], rel=1e-12)
    assert off.controller.robot is not off.plant.robot
    np.testing.assert_array_equal(off.plant.robot.mass_matrix(q), exact.plant.robot.mass_matrix(q))
    # The closed loop with the wrong model, replayed open loop on the exact scenario's plant:
    # the same plant, so the same trajectory, bit for bit.
    closed = off.simulate()
    replay = forcelab.simulate(exact.plant, Replay(closed.tau), exact.reference, 0.3,
                               exact.dt_control, exact.substeps, q0=exact.q0)
    np.testing.assert_array_equal(replay.q, closed.q)
    np.testing.assert_array_equal(replay.f_contact, closed.f_contact)
    assert not np.array_equal(closed.tau, forcelab.run(name, over).tau)   # the model mattered


@pytest.mark.parametrize("name", [n for n in scenarios.names() if not n.endswith("-realistic")])
def test_every_scenario_has_a_realistic_twin_with_the_stated_values(name):
    base, twin = scenarios.get(name), scenarios.get(name + "-realistic")
    over = realistic_overrides(base.config)
    assert over["nominal.mass_scale"] == REALISTIC["nominal.mass_scale"]
    assert over["sensors.encoder_noise_std"] >= 1e-5
    assert over["nominal.mass_spread"] == 0.05 and over["sensors.force_bias"] == 0.1
    assert over["sensors.velocity_noise_std"] >= 0.014 and over["plant.coulomb_friction"] == 0.05
    assert realistic_overrides(base.config, "mild")["nominal.mass_scale"] == \
        MILD["nominal.mass_scale"]
    for p_base, p_twin in zip(scenarios.describe(name), scenarios.describe(twin.name)):
        assert p_base.key == p_twin.key
        if p_base.key in over:
            assert p_twin.value == over[p_base.key]
        else:
            assert p_twin.value == p_base.value, p_base.key


@pytest.mark.parametrize("name", [n for n in scenarios.names()
                                  if n.startswith("robust-hybrid/")])
def test_paper_c_is_told_its_stiffness_as_a_ratio_of_the_true_one(name):
    """``nominal.stiffness_scale`` is k̂_e / true K_e, read back from the built objects: §V's
    0.8 (800 against 1000 N/m) exactly, 1.25 in the realistic twin (true −20 %)."""
    setup = scenarios.build(name)
    theta0 = np.asarray(setup.controller.theta0)
    k_hat = theta0[0::2] / theta0[1::2]
    told = 1.25 if name.endswith("-realistic") else 0.8
    np.testing.assert_allclose(k_hat, told * setup.plant.environment.stiffness, rtol=1e-12)


def _link_masses(robot) -> np.ndarray:
    return np.array([I.mass for I in list(robot.model.inertias)[1:]])


def _surface_error(setup) -> float | None:
    """Where the controller is told the surface is, minus where the plant's is, along the push
    direction; read back from the built reference and the plant's environment."""
    env, ref = setup.plant.environment, setup.reference
    if isinstance(ref, HybridTask):
        return float(ref.surface[0] - env.offset)
    if isinstance(env, HolonomicConstraint) and ref.joint is not None:
        return float(env.phi(ref(0.0).q)[0])     # Paper B: phi(q_d) = believed − true
    if isinstance(env, SpringWall) and ref.position is not None:
        return float(env.normal @ ref(0.0).x - env.offset)
    return None


@pytest.mark.parametrize("name", scenarios.names())
def test_the_built_objects_differ_from_the_plant_by_exactly_the_nominal_keys(name):
    """Read back from the built controller and reference, not from the config: each link's
    mass is the plant's × the seeded per-link factor (``mass_scale`` included) with its centre
    of mass moved by the seeded offset, and the surface the controller is told is
    ``surface_offset`` deeper than the plant's (Paper C's k̂_e: the test above)."""
    setup, cfg = scenarios.build(name), scenarios.get(name).config
    n = cfg.nominal
    model = getattr(setup.controller, "robot", None)
    if model is not None and hasattr(model, "model"):
        true = setup.plant.robot
        factors, offsets = link_errors(n, len(_link_masses(true)))
        np.testing.assert_allclose(_link_masses(model), factors * _link_masses(true),
                                   rtol=1e-12)
        levers = [I.lever - J.lever for I, J in zip(list(model.model.inertias)[1:],
                                                      list(true.model.inertias)[1:])]
        np.testing.assert_allclose(levers, offsets, atol=1e-15)
    elif hasattr(setup.controller, "theta0"):      # Paper C: θ₀'s masses × the factors
        masses = np.asarray(cfg.controller.theta0)[0::2]
        np.testing.assert_allclose(np.asarray(setup.controller.theta0)[0::2],
                                   masses * link_errors(n, 2)[0], rtol=1e-12)
    else:
        pytest.fail(f"{name}: the controller's model cannot be read back")
    err = _surface_error(setup)
    if hasattr(n, "surface_offset"):
        assert err == pytest.approx(n.surface_offset, abs=1e-9), name
    else:
        assert err is None, f"{name} has a surface but its nominal section no surface_offset"
    if name.endswith("-realistic") and hasattr(n, "surface_offset"):
        assert n.surface_offset == REALISTIC["nominal.surface_offset"]


def test_per_link_errors_are_seeded_and_refused_when_malformed():
    r = robots.get("planar-2dof")
    a = r.perturbed([1.1, 0.9], [[0.01, 0, 0], [0, 0.02, 0]])
    b = r.perturbed([1.1, 0.9], [[0.01, 0, 0], [0, 0.02, 0]])
    q = np.array([0.3, 0.5])
    np.testing.assert_array_equal(a.mass_matrix(q), b.mass_matrix(q))
    assert not np.allclose(a.mass_matrix(q), r.mass_matrix(q))
    with pytest.raises(ValueError, match="2 mass factors"):
        r.perturbed([1.1], [[0, 0, 0]])
    with pytest.raises(ValueError, match="finite and > 0"):
        r.perturbed([1.1, -0.1], [[0, 0, 0], [0, 0, 0]])
    with pytest.raises(ValueError, match="nominal.seed"):
        scenarios.build("baseline/impedance-wall", {"nominal.seed": -1})
