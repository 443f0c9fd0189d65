"""Physics that is right or refused (issue 23, item 3): a wall's contact against the plant's
step (forcelab.plants.step_check), and Coulomb friction that follows μ on both plants."""

import warnings

import numpy as np
import pytest

from forcelab import robots
from forcelab.environments import SpringWall
from forcelab.plants import ModelPlant
from forcelab.plants.step_check import StiffContactError, oscillator_rate, wall_modes
from forcelab.scenarios import catalog

WALL = "baseline/impedance-wall"


def _run(overrides, plant="model"):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return catalog.get(WALL).run({"sim.duration": 0.5, **overrides}, plant=plant)


# The walls: m_eff = 0.4787 kg at the start pose, h = 1 ms: ω h = 102 (5e9 N/m, thrown
# off the wall on main) and 10.2 (5e7 N/m, 0.04 N held against 1.5 N desired on main).
@pytest.mark.parametrize("plant", ["model", "mujoco"])
@pytest.mark.parametrize("stiffness, omega_h, need", [(5e9, "102", 205), (5e7, "10.2", 21)])
def test_a_wall_too_stiff_for_the_step_is_refused_with_the_numbers(plant, stiffness, omega_h,
                                                                   need):
    with pytest.raises(StiffContactError, match=rf"ω h = {omega_h}\b") as err:
        _run({"environment.stiffness": stiffness}, plant)
    assert isinstance(err.value, ValueError)            # the CLI's exit 2 (bad input)
    assert err.value.substeps == need
    assert f"sim.substeps = {need} resolves it" in str(err.value)
    assert "m_eff = 0.4787 kg" in str(err.value)


def test_the_cli_refuses_the_stiff_wall_in_one_line(tmp_path):
    from typer.testing import CliRunner

    from forcelab.cli import app

    out = CliRunner().invoke(app, ["run", WALL, "--set", "environment.stiffness=5e9", "--set",
                                   "sim.duration=0.5", "--out", str(tmp_path / "r")])
    assert out.exit_code == 2
    assert "ω h = 102" in out.output and "sim.substeps = 205" in out.output


@pytest.mark.parametrize("plant", ["model", "mujoco"])
def test_auto_substeps_give_the_stiff_wall_a_physical_result(plant):
    """``sim.substeps = 0`` on a 5e7 N/m wall (lightly damped, ζ ≈ 0.05) picks 21 substeps
    and holds the force the impedance law holds on a resolved 5e5 N/m wall: measured 1.8561
    against 1.8566 N (model), peak 50.8 N; main gave 0.04 N held after a 210 N spike."""
    stiff = _run({"environment.stiffness": 5e7, "environment.damping": 500.0,
                  "sim.substeps": 0, "sim.duration": 1.0}, plant)
    soft = _run({"environment.stiffness": 5e5, "sim.substeps": 3, "sim.duration": 1.0}, plant)
    assert stiff.meta["substeps"] == 21
    late = stiff.signals["t"] > 0.6
    f_stiff = stiff.signals["f_contact"][late, 0].mean()
    f_soft = soft.signals["f_contact"][late, 0].mean()
    assert f_stiff == pytest.approx(f_soft, rel=0.01)
    assert f_stiff == pytest.approx(stiff.signals["f_des"][late, 0].mean(), rel=0.2)
    assert stiff.signals["f_contact"][:, 0].max() < 100.0


@pytest.mark.parametrize("name", catalog.names())
def test_every_shipped_scenario_passes_the_step_check(name):
    """Build only: each plant's check at the scenario's own step and start pose (the worst
    shipped wall: du-zhu/transition-2dof, |λ| h = 0.103, five times inside the bound)."""
    sc = catalog.get(name)
    for plant in sc.plants:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            s = sc.setup(None, plant)
        q = s.q0 if s.q0 is not None else s.plant.q
        assert s.plant.check_step(s.dt_control, s.substeps, None, q) == s.substeps, plant
        if isinstance(s.plant.environment, SpringWall):
            m = wall_modes(s.plant.robot, s.plant.environment, q)
            assert m.rate * s.dt_control / s.substeps < 0.25     # worst 0.103


def test_the_contact_modes_are_the_oscillators():
    assert oscillator_rate(2.0, 800.0, 0.0) == pytest.approx(20.0)
    assert oscillator_rate(1.0, 1.0, 2.0) == pytest.approx(1.0)          # critical
    assert oscillator_rate(1.0, 1.0, 1e4) == pytest.approx(1e4, rel=1e-6)  # c/m overdamped
    r = robots.get("planar-2dof")
    q = r.inverse_kinematics(np.array([1.2, 0.0]), np.array([-0.5, 1.5]))
    wall = SpringWall((1.0, 0.0), 1.2, 5000.0, damping=30.0)
    m = wall_modes(r, wall, q)
    J = r.kinematics(q)[1]
    lam = np.linalg.inv(J @ np.linalg.solve(r.mass_matrix(q), J.T))
    assert m.m_eff == pytest.approx(1.0 / np.linalg.inv(lam)[0, 0])
    assert m.omega == pytest.approx(np.sqrt(5000.0 / m.m_eff))
    assert m.damping_rate == pytest.approx(30.0 / m.m_eff)


def _slide(plant, r, speed, N=15.0, dt=1e-3, substeps=1, T=0.6):
    """A Cartesian PD slides the tool along the wall x = 1.2 at ``speed`` [m/s] pressing
    ``N`` [N]; the true normal and tangential forces, mean over the last third."""
    plant.reset(r.inverse_kinematics(np.array([1.2, 0.0]), np.array([-0.5, 1.5])))
    u, rows = np.zeros(2), []
    for k in range(round(T / dt)):
        tr = plant.observe(u)
        x, J = r.kinematics(tr.q)
        xd = J @ tr.v
        F = np.array([N - 40.0 * xd[0], 4000.0 * (speed * k * dt - x[1]) + 200.0 * (speed - xd[1])])
        u = J.T @ F + r.gravity(tr.q)
        plant.step(u, dt, substeps)
        rows.append((k * dt, *tr.f_contact, xd[1]))
    a = np.array(rows)
    late = a[a[:, 0] > 2 * T / 3]
    return late[:, 1].mean(), late[:, 2].mean(), late[:, 3].mean()


@pytest.mark.parametrize("plant", ["model", "mujoco"])
@pytest.mark.parametrize("mu", [0.5, 1.0])
@pytest.mark.parametrize("speed", [0.02, 0.1])
def test_sliding_friction_is_mu_times_the_normal_force(plant, mu, speed):
    """Coulomb: sliding at 2 and 10 cm/s under 15 N, the tangential force is μ N (main on
    MuJoCo: 0.50 / 2.51 N for either μ, Coulomb 7.5 / 15 N; the model plant had none).
    Measured within 1e-4 of μ N on both plants; the substeps are the check's (10, 20)."""
    r = robots.get("planar-2dof")
    wall = SpringWall((1.0, 0.0), 1.2, 5000.0, friction=mu, slip_velocity=5e-3)
    if plant == "model":
        p = ModelPlant(r, wall)
    else:
        from forcelab.plants.mujoco_plant import MujocoPlant

        p = MujocoPlant(r, SpringWall((1.0, 0.0), 1.2, 5000.0, slip_velocity=5e-3),
                        contact_friction=mu)
    p.reset(r.inverse_kinematics(np.array([1.2, 0.0]), np.array([-0.5, 1.5])))
    substeps = p.check_step(1e-3, 0, 30.0)
    assert substeps == (10 if mu == 0.5 else 20)
    fn, ft, v = _slide(p, r, speed, substeps=substeps)
    assert v == pytest.approx(speed, rel=0.01)
    assert fn == pytest.approx(15.0, rel=1e-3)
    assert ft == pytest.approx(mu * fn, rel=1e-3)        # along the sliding: it holds the tool


def test_the_wall_friction_law_is_regularised_coulomb():
    wall = SpringWall((1.0, 0.0), 1.0, 1000.0, friction=0.4, slip_velocity=1e-3)
    x = np.array([1.01, 0.0])                            # 10 N normal
    f = wall.force(0.0, x, np.array([0.0, 0.05]))
    assert f == pytest.approx([10.0, 4.0])               # μ N along the sliding
    f = wall.force(0.0, x, np.array([0.0, -5e-4]))
    assert f == pytest.approx([10.0, -2.0])              # viscous below v_s: μ N v / v_s
    plain = SpringWall((1.0, 0.0), 1.0, 1000.0)
    assert plain.force(0.0, x, np.array([0.0, 0.05])).tolist() == (plain.normal * (1000.0 * (
        plain.normal @ x - 1.0))).tolist()                # frictionless: bitwise the normal law
    assert wall.force(0.0, np.array([0.99, 0.0]), np.array([0.0, 0.05])).tolist() == [0.0, 0.0]
    with pytest.raises(ValueError, match="friction coefficient"):
        SpringWall((1.0, 0.0), 1.0, 1000.0, friction=-0.1)
    with pytest.raises(ValueError, match="slip velocity"):
        SpringWall((1.0, 0.0), 1.0, 1000.0, friction=0.1, slip_velocity=0.0)


@pytest.mark.parametrize("plant", ["model", "mujoco"])
def test_one_key_gives_friction_on_both_plants(plant):
    """plant.contact_friction = 0.5 on the baseline wall task (its tool slides along the
    wall): |f_t| / f_n = 0.5 while sliding, on either plant (the check picks 7 substeps)."""
    res = _run({"plant.contact_friction": 0.5, "sim.substeps": 0, "sim.duration": 2.0}, plant)
    assert res.meta["substeps"] == 7
    f = res.signals["f_contact"]
    xd = np.gradient(res.signals["x"][:, 1], res.signals["t"])
    sliding = (f[:, 0] > 0.2) & (np.abs(xd) > 0.01)
    assert sliding.sum() > 1000
    assert np.median(np.abs(f[sliding, 1]) / f[sliding, 0]) == pytest.approx(0.5, rel=1e-3)
    assert np.all(np.sign(f[sliding, 1]) == np.sign(xd[sliding]))
    with pytest.raises(StiffContactError, match="friction's slope"):
        _run({"plant.contact_friction": 0.5}, plant)


def test_contact_friction_on_a_constraint_is_refused():
    with pytest.raises(ValueError, match="plant.contact_friction = 0.3: only a wall"):
        catalog.get("zhou/config-a").run({"plant.contact_friction": 0.3,
                                                  "sim.duration": 0.01})


def test_auto_substeps_are_refused_where_no_wall_is_checked():
    from forcelab import simulate
    from forcelab.controllers import JointPDGains, JointPDGravity
    from forcelab.references import TrajectoryReference
    from forcelab.transmissions import HarmonicDrive

    r = robots.get("planar-2dof")
    ctrl, ref = JointPDGravity(r, JointPDGains(1, 1)), TrajectoryReference(joint=[0, 0])
    with pytest.raises(ValueError, match="sim.substeps = 0 picks .* is a FreeSpace, not a wall"):
        simulate(ModelPlant(r), ctrl, ref, 0.01, substeps=0, q0=[0.0, 0.0])
    drive = ModelPlant(r, SpringWall((1.0, 0.0), 1.2, 5000.0), transmission=HarmonicDrive())
    drive.reset(r.inverse_kinematics(np.array([1.19, 0.0]), np.array([-0.5, 1.5])))
    with pytest.raises(ValueError, match="compliant drive"):
        drive.check_step(1e-3, 0)
    assert drive.check_step(1e-3, 2) == 2                 # a given count is still checked
