"""The arm's inertial parameters from joint torques (forcelab.identification.inertial,
issue 26): Eq. (1) against Pinocchio's inverse dynamics, the base columns, and the fit's
recovery on noise-free and noisy torques."""

import numpy as np
import pytest

from forcelab import robots
from forcelab.identification import (base_columns, fit, parameter_names, parameters,
                                     regressor, stacked, with_parameters)
from forcelab.plants import JointFriction


def _samples(robot, T, seed):
    """T random states within the joint limits (finite ones; else ±π), speeds ±2 rad/s,
    accelerations ±10 rad/s² (none exactly zero: every Coulomb column is exercised)."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.limits.lower, robot.limits.upper
    lo, hi = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)
    Q = rng.uniform(lo, hi, (T, robot.nq))
    V = rng.uniform(0.1, 2.0, (T, robot.nq)) * rng.choice([-1.0, 1.0], (T, robot.nq))
    A = rng.uniform(-10.0, 10.0, (T, robot.nq))
    return Q, V, A


def _torques(robot, friction, Q, V, A):
    """The true torques: Pinocchio's RNEA plus the friction's viscous and (sign) Coulomb."""
    return np.array([robot.inverse_dynamics(q, v, a) + friction.viscous * v
                     + friction.coulomb * np.sign(v) for q, v, a in zip(Q, V, A)])


def _off_by_a_fifth(robot):
    """``(friction, θ_true, θ_told)``: joint friction 0.2 N m s/rad and 0.5 N m, and a told
    model with every parameter 20 % off (up for every third, down for the others)."""
    friction = JointFriction(viscous=0.2, coulomb=0.5)
    true = parameters(robot, friction)
    return friction, true, true * np.where(np.arange(true.size) % 3 == 0, 1.2, 0.8)


@pytest.mark.parametrize("arm", ["planar-2dof", "reconfigurable-3dof", "panda", "ur5"])
def test_the_regressor_times_the_parameters_is_the_inverse_dynamics(arm):
    robot = robots.get(arm)
    friction = JointFriction(viscous=0.3, coulomb=0.7)
    theta = parameters(robot, friction)
    assert theta.shape == (12 * robot.nq,) == (len(parameter_names(robot)),)
    for q, v, a in zip(*_samples(robot, 5, 1)):
        tau = robot.inverse_dynamics(q, v, a) + 0.3 * v + 0.7 * np.sign(v)
        np.testing.assert_allclose(regressor(robot, q, v, a) @ theta, tau, rtol=1e-12,
                                   atol=1e-10)


def test_stacked_rows_are_each_samples_regressor_and_bad_shapes_are_refused():
    robot = robots.get("planar-2dof")
    Q, V, A = _samples(robot, 4, 2)
    Y = stacked(robot, Q, V, A)
    for k in range(4):
        np.testing.assert_array_equal(Y[2 * k: 2 * k + 2], regressor(robot, Q[k], V[k], A[k]))
    with pytest.raises(ValueError, match=r"\(T, 2\) arrays of one shape"):
        stacked(robot, Q, V[:3], A)


def test_base_columns_drop_what_the_torques_cannot_see():
    """The planar arm turns about z only: no x/y rotational inertia, no z first moment and
    no z-offset products move a torque; the first link's mass and its x/y first moment
    neither (its joint is fixed in the world), and a column that duplicates another is
    dropped. The base set has the regressor's rank."""
    robot = robots.get("planar-2dof")
    Y = stacked(robot, *_samples(robot, 50, 3))
    base = base_columns(Y)
    assert base.size == np.linalg.matrix_rank(Y) == 10     # 6 inertial, 4 friction
    names = {parameter_names(robot)[i] for i in base}
    assert not any(n.endswith((".Ixx", ".Iyy", ".Ixy", ".Ixz", ".Iyz", ".mcz")) for n in names)
    assert "joint1.m" not in names                 # the first link's mass moves no torque
    assert {"joint1.b", "joint2.b", "joint1.fc", "joint2.fc", "joint2.Izz"} <= names
    duplicated = np.hstack([Y, Y[:, base[:1]]])    # a copy of a chosen column is not chosen
    np.testing.assert_array_equal(base_columns(duplicated), base)
    np.testing.assert_array_equal(base_columns(np.zeros((4, 3))), [])


@pytest.mark.parametrize("arm", ["panda", "ur5"])
def test_base_columns_have_the_rank_of_the_scaled_regressor(arm):
    """On the 7- and 6-joint arms the base set's size is the rank of the column-scaled
    regressor, a column that is zero but for rounding (1e-15 against 1e2) left out."""
    robot = robots.get(arm)
    Y = stacked(robot, *_samples(robot, 60, 3))
    norms = np.linalg.norm(Y, axis=0)
    live = norms > 1e-9 * norms.max()
    assert base_columns(Y).size == np.linalg.matrix_rank(Y[:, live] / norms[live], tol=1e-9)


@pytest.mark.parametrize("arm", ["planar-2dof", "panda"])
def test_noise_free_torques_give_back_the_base_parameters(arm):
    """From a told model 20 % off (masses, first moments, inertias), noise-free torques: the
    identified model predicts the true torques of new samples to 1e-6 relative (so each
    identified base combination is the true one) and what is not identified keeps the told
    value."""
    robot = robots.get(arm)
    friction, true, told = _off_by_a_fifth(robot)
    Q, V, A = _samples(robot, 80, 4)
    result = fit(robot, Q, V, A, _torques(robot, friction, Q, V, A), told)
    Qn, Vn, An = _samples(robot, 20, 5)
    want = _torques(robot, friction, Qn, Vn, An).ravel()
    got = stacked(robot, Qn, Vn, An) @ result.theta
    assert np.max(np.abs(got - want)) <= 1e-6 * np.max(np.abs(want))
    np.testing.assert_array_equal(result.theta[~result.identified], told[~result.identified])
    assert result.residual_rms < 1e-9 * np.max(np.abs(want))
    assert result.not_identified() and result.condition > 1.0


def test_noisy_torques_stay_within_their_standard_errors():
    """Torques with N(0, 0.05²) N m noise on the 2-DOF arm: over 40 seeds each base
    parameter's error is within 2 of its standard errors about 95 % of the time (checked
    at 85 %: a wrong σ̂ or covariance would miss by far)."""
    robot = robots.get("planar-2dof")
    friction = JointFriction(viscous=0.2, coulomb=0.5)
    true = parameters(robot, friction)
    Q, V, A = _samples(robot, 200, 6)
    clean = _torques(robot, friction, Q, V, A)
    exact = fit(robot, Q, V, A, clean, true)            # the base values the data define
    inside = []
    for seed in range(40):
        noisy = clean + np.random.default_rng(100 + seed).normal(0.0, 0.05, clean.shape)
        r = fit(robot, Q, V, A, noisy, true)
        ok = r.identified
        inside.append(np.abs(r.theta[ok] - exact.theta[ok]) <= 2.0 * r.stderr[ok])
    assert np.mean(inside) >= 0.85


def test_an_identified_model_is_a_robot_with_those_links():
    robot = robots.get("planar-2dof")
    theta = parameters(robot, False) * 1.5
    out = with_parameters(robot, theta)
    np.testing.assert_allclose(parameters(out, False), theta, rtol=1e-12)
    q = np.array([0.3, 0.4])
    np.testing.assert_allclose(out.fk(q), robot.fk(q), rtol=0, atol=0)
    bad = theta.copy()
    bad[10] = -1.0
    with pytest.raises(ValueError, match=r"identified mass -1 kg is not > 0"):
        with_parameters(robot, bad)


@pytest.mark.parametrize("arm", ["planar-2dof", "panda"])
def test_the_consistent_fit_is_a_body_where_least_squares_is_not(arm):
    """Torques with 0.5 N m of noise, a told model 20 % off: plain least squares (the base
    columns, the others told) gives links no body has; the LMI fit gives every link a
    positive semidefinite pseudo-inertia, a mass > 0 and non-negative friction, and fits
    the torques as well (its residual within 1 % of least squares')."""
    from forcelab.identification import consistent_fit, is_physical, pseudo_inertia

    robot = robots.get(arm)
    friction, true, told = _off_by_a_fifth(robot)
    Q, V, A = _samples(robot, 100, 4)
    tau = _torques(robot, friction, Q, V, A)
    tau = tau + np.random.default_rng(1).normal(0.0, 0.5, tau.shape)
    plain = fit(robot, Q, V, A, tau, told)
    assert not is_physical(plain.theta, robot.nq)
    got = consistent_fit(robot, Q, V, A, tau, told)
    for i in range(robot.nq):
        J = pseudo_inertia(got.theta[10 * i: 10 * i + 10])
        assert np.linalg.eigvalsh(J)[0] >= -1e-7 * np.abs(J).max() and J[3, 3] > 0.0
    assert np.all(got.theta[10 * robot.nq:] >= -1e-9)
    assert got.residual_rms <= 1.01 * plain.residual_rms
    assert pseudo_inertia(true[:10]).shape == (4, 4) and is_physical(true, robot.nq)


def test_the_consistent_fit_of_exact_torques_predicts_new_torques():
    """Noise-free torques, a told model 20 % off: the consistent fit predicts the torques of
    new samples to 1e-4 of their scale (what the torques define; the directions they cannot
    see are held only by the weak pull towards the told model) and is physical."""
    from forcelab.identification import consistent_fit, is_physical

    robot = robots.get("planar-2dof")
    friction, true, told = _off_by_a_fifth(robot)
    Q, V, A = _samples(robot, 60, 7)
    got = consistent_fit(robot, Q, V, A, _torques(robot, friction, Q, V, A), told)
    Qn, Vn, An = _samples(robot, 20, 8)
    want = _torques(robot, friction, Qn, Vn, An).ravel()
    assert np.max(np.abs(stacked(robot, Qn, Vn, An) @ got.theta - want)) <= (
        1e-4 * np.max(np.abs(want)))
    assert is_physical(got.theta, robot.nq, 1e-6)


@pytest.mark.parametrize("arm, iterations, worst", [("planar-2dof", 40, 8.0), ("ur5", 4, 25.0),
                                                   ("panda", 2, 130.0)])
def test_the_excitation_starts_at_rest_and_keeps_every_limit(arm, iterations, worst):
    """Eq. (2) designed from a start: ``q(0)`` is the start, ``q̇(0) = q̈(0) = 0``; over a
    whole period sampled 10× finer than the design, the joints stay inside their position
    limits, their speeds within half their velocity limits (with 5 % for the samples in
    between) and the told torques within their effort limits; the base regressor's condition
    number is what the optimiser reached in ``iterations`` (measured 4.1, 11 and 64; the
    Panda's random start is 2e4), and Eq. (2)'s derivatives are the finite differences of
    its positions."""
    from forcelab.identification.excitation import (_structural_base, condition,
                                                    design_excitation)

    robot = robots.get(arm)
    lo, hi = robot.limits.lower, robot.limits.upper
    start = np.clip(robot.neutral(), lo + 0.2, hi - 0.2)
    e = design_excitation(robot, start, iterations=iterations)
    q, qd, qdd = e(np.linspace(0.0, e.period, 600))
    np.testing.assert_allclose(q[0], start, atol=1e-12)
    assert np.max(np.abs(qd[0])) < 1e-12 and np.max(np.abs(qdd[0])) < 1e-12
    assert np.all(q >= lo) and np.all(q <= hi)
    vmax = np.where(np.isfinite(robot.limits.velocity), robot.limits.velocity, 2.0)
    assert np.all(np.abs(qd) <= 0.5 * 1.05 * vmax)
    umax = robot.limits.effort
    if np.all(np.isfinite(umax) & (umax > 0)):
        tau = np.array([robot.inverse_dynamics(*s) for s in zip(q, qd, qdd)])
        assert np.all(np.abs(tau) <= umax)
    base = _structural_base(robot, True, 0)
    assert condition(stacked(robot, q, qd, qdd)[:, base]) < worst
    h = 1e-5
    qp, qdp, _ = e(np.array([1.0 + h]))
    qm, qdm, _ = e(np.array([1.0 - h]))
    _, qd1, qdd1 = e(1.0)
    np.testing.assert_allclose((qp[0] - qm[0]) / (2 * h), qd1, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose((qdp[0] - qdm[0]) / (2 * h), qdd1, rtol=1e-6, atol=1e-7)


def test_an_excitation_from_outside_the_limits_is_refused():
    from forcelab.identification.excitation import design_excitation

    robot = robots.get("ur5")
    with pytest.raises(ValueError, match="must lie inside the joint limits shrunk by 0.1 rad"):
        design_excitation(robot, robot.limits.upper)


def _gravity_in_sensor(count, seed):
    """Gravity (−9.81 ẑ in the world) in ``count`` random sensor orientations."""
    from scipy.spatial.transform import Rotation

    R = Rotation.random(count, random_state=seed).as_matrix()
    return np.einsum("kji,j->ki", R, np.array([0.0, 0.0, -9.81]))   # R_SWᵀ g_W


def _readings(G, mass, com, bf, bt):
    return np.array([np.concatenate([mass * g + bf, np.cross(com, mass * g) + bt]) for g in G])


def test_the_tool_and_the_bias_come_back_from_exact_static_readings():
    """Eq. (3) on 8 chosen poses of 40 random orientations: the mass, centre of mass and
    both biases to 1e-9; the compensated reading of a pose with a contact wrench is that
    wrench."""
    from forcelab.identification.ft_sensor import (choose_poses, compensate, fit_tool,
                                                   tool_regressor)

    cands = _gravity_in_sensor(40, 1)
    pick = choose_poses(cands, 8)
    assert len(set(pick.tolist())) == 8
    mass, com = 1.3, np.array([0.01, -0.02, 0.05])
    bf, bt = np.array([0.4, -0.3, 1.2]), np.array([0.05, 0.02, -0.04])
    tool = fit_tool(cands[pick], _readings(cands[pick], mass, com, bf, bt))
    assert abs(tool.mass - mass) < 1e-9
    np.testing.assert_allclose(tool.com, com, atol=1e-9)
    np.testing.assert_allclose(tool.force_bias, bf, atol=1e-9)
    np.testing.assert_allclose(tool.torque_bias, bt, atol=1e-9)
    contact = np.array([0.0, 0.0, 10.0, 0.1, -0.2, 0.0])
    g = cands[3]
    reading = _readings([g], mass, com, bf, bt)[0] + contact
    np.testing.assert_allclose(compensate(reading, g, tool), contact, atol=1e-9)
    first = np.linalg.cond(np.vstack([tool_regressor(g) for g in cands[:8]]))
    assert tool.condition < first           # the chosen poses beat the first eight


def test_noisy_static_readings_give_the_tool_within_its_standard_errors():
    """0.05 N and 0.005 N m of noise on each of 10 chosen poses: over 40 seeds the mass is
    within 2 standard errors about 95 % of the time (checked at 85 %) and within 2 % of a
    1 kg tool; the centre of mass within 5 mm."""
    from forcelab.identification.ft_sensor import choose_poses, fit_tool

    cands = _gravity_in_sensor(40, 2)
    G = cands[choose_poses(cands, 10)]
    com = np.array([0.0, 0.0, 0.05])
    clean = _readings(G, 1.0, com, np.zeros(3), np.zeros(3))
    inside, worst_m, worst_c = [], 0.0, 0.0
    for seed in range(40):
        rng = np.random.default_rng(seed)
        noise = np.hstack([rng.normal(0.0, 0.05, (len(G), 3)),
                           rng.normal(0.0, 0.005, (len(G), 3))])
        tool = fit_tool(G, clean + noise)
        inside.append(abs(tool.mass - 1.0) <= 2.0 * tool.stderr[0])
        worst_m = max(worst_m, abs(tool.mass - 1.0))
        worst_c = max(worst_c, float(np.linalg.norm(tool.com - com)))
    assert np.mean(inside) >= 0.85
    assert worst_m < 0.02 and worst_c < 0.005


def test_poses_that_only_turn_about_gravity_are_refused():
    from forcelab.identification.ft_sensor import choose_poses, fit_tool

    G = np.tile([0.0, 0.0, -9.81], (5, 1))
    with pytest.raises(ValueError, match="vary the sensor's orientation about two axes"):
        fit_tool(G, np.zeros((5, 6)))
    with pytest.raises(ValueError, match=r"P >= 3 poses"):
        fit_tool(G[:2], np.zeros((2, 6)))
    with pytest.raises(ValueError, match=r"count must be 3..5"):
        choose_poses(G, 6)


def test_the_measurement_log_keeps_what_the_controller_saw_and_changes_nothing():
    """``MeasurementLog`` records the sensors' samples (here the encoders' noise: their
    difference from the true angles has the channel's spread) and the run is bitwise the
    run without it (both on the Python loop: a stage of its own keeps a run off the compiled
    loop, which agrees with it to rounding, ``tests/test_compiled_run.py``)."""
    import forcelab
    from forcelab.sim import simulate
    from forcelab.sim.stages import MeasurementLog, default_stages

    def run(extra):
        b = forcelab.scenarios.build("baseline/impedance-wall",
                                     {"sim.duration": 0.5, "sensors.encoder_noise_std": 1e-4})
        return simulate(b.plant, b.controller, b.reference, b.duration, b.dt_control,
                        b.substeps, sensors=b.sensors, q0=b.q0, v0=b.v0,
                        stages=[*default_stages(b.max_speed, b.safety), *extra],
                        compiled=False)

    plain, logged = run([]), run([MeasurementLog()])
    for key, value in plain.signals.items():
        np.testing.assert_array_equal(value, logged.signals[key])
    err = logged.signals["meas/q"] - logged.signals["q"]
    assert 0.8e-4 < np.std(err) < 1.2e-4
    assert logged.signals["meas/f"].shape == logged.signals["f_contact"].shape


def test_joint_rates_of_a_sampled_sine_are_its_derivatives():
    from forcelab.identification.experiment import joint_rates

    t = np.arange(0.0, 6.0, 1e-3)
    q = np.stack([np.sin(2.0 * t), 0.5 * np.cos(3.0 * t)], axis=1)
    _, qd, qdd = joint_rates(t, q, cutoff=10.0)
    mid = slice(500, -500)
    np.testing.assert_allclose(qd[mid, 0], 2.0 * np.cos(2.0 * t[mid]), atol=1e-4)
    np.testing.assert_allclose(qdd[mid, 1], -4.5 * np.cos(3.0 * t[mid]), atol=2e-3)


def test_the_arm_identified_from_its_own_run_predicts_its_torques():
    """The 2-DOF arm with joint friction, told masses 20 % low: three periods of the
    excitation on the model plant, read through 1e-5 rad encoders and 0.02 N m of drive
    noise on the command. The identified model's torques along the excitation are within
    1 % of the true torques' RMS (measured 0.07 %; the told model's 20 %), and the friction
    comes back within 25 % (measured 5-18 %)."""
    from forcelab.identification import design_excitation
    from forcelab.identification.experiment import record, samples
    from forcelab.plants import ModelPlant
    from forcelab.sensors import Channel, Sensors

    true_arm, told_arm = robots.get("planar-2dof"), robots.get("planar-2dof").scaled(0.8)
    friction = JointFriction(viscous=0.2, coulomb=0.5)
    e = design_excitation(told_arm, [0.3, 0.9], period=6.0)
    rec = record(ModelPlant(true_arm, friction=friction), told_arm, e,
                 Sensors(encoder=Channel(noise_std=1e-5)), periods=3, torque_noise_std=0.02)
    got = fit(told_arm, *samples(rec, cutoff=5.0), parameters(told_arm, None))
    q, qd, qdd = e(np.linspace(0.7, 5.3, 200))
    Y = stacked(true_arm, q, qd, qdd)
    want = Y @ parameters(true_arm, friction)
    rms = np.sqrt(np.mean(want**2))
    assert np.sqrt(np.mean((Y @ got.theta - want) ** 2)) < 0.01 * rms
    assert np.sqrt(np.mean((Y @ parameters(told_arm, None) - want) ** 2)) > 0.1 * rms
    np.testing.assert_allclose(got.theta[-4:], [0.2, 0.2, 0.5, 0.5], rtol=0.25)


def _with_load(arm, mass, com, inertia):
    """``arm`` carrying a body of ``mass`` at ``com`` (end-effector frame) with rotational
    inertia ``inertia`` about its centre: the true plant's arm."""
    import copy

    import pinocchio as pin

    from forcelab.robots.model import RobotModel

    model = copy.deepcopy(arm.model)
    frame = model.frames[arm.ee_id]
    load = pin.Inertia(mass, np.asarray(com, float), np.asarray(inertia, float))
    model.inertias[frame.parentJoint] = model.inertias[frame.parentJoint] + frame.placement.act(load)
    return RobotModel(model, arm.ee_frame, arm.R_TW, arm.p_WT, arm.name + "+load")


def test_the_frame_map_is_pinocchios_placement_of_an_inertia():
    import pinocchio as pin

    from forcelab.identification.payload import frame_map

    M = pin.SE3(pin.utils.rotate("z", 0.3) @ pin.utils.rotate("x", -0.5),
                np.array([0.1, -0.2, 0.3]))
    body = pin.Inertia(1.3, np.array([0.01, 0.02, 0.05]), np.diag([0.01, 0.02, 0.03]))
    np.testing.assert_allclose(frame_map(M) @ body.toDynamicParameters(),
                               M.act(body).toDynamicParameters(), atol=1e-14)


def test_a_load_comes_back_from_exact_torques():
    """A 1.3 kg load off-centre on the Panda, exact torques at 150 random states: mass,
    centre of mass and inertia about the centre to 1e-8."""
    from forcelab.identification.payload import fit_load

    arm = robots.get("panda")
    inertia = np.array([[3e-3, 2e-4, 0.0], [2e-4, 2e-3, 1e-4], [0.0, 1e-4, 1e-3]])
    true = _with_load(arm, 1.3, [0.02, -0.01, 0.06], inertia)
    Q, V, A = _samples(arm, 150, 9)
    tau = np.array([true.inverse_dynamics(q, v, a) for q, v, a in zip(Q, V, A)])
    got = fit_load(arm, Q, V, A, tau, friction=False)
    assert abs(got.mass - 1.3) < 1e-8 and got.identified.all()
    np.testing.assert_allclose(got.com, [0.02, -0.01, 0.06], atol=1e-8)
    np.testing.assert_allclose(got.inertia, inertia, atol=1e-8)


def test_a_payload_is_identified_from_the_arms_own_run():
    """A 1 kg load 5 cm out on the Panda's flange, joint friction the controller does not
    know (0.02 N m s/rad, 0.05 N m), 1e-5 rad encoders and 0.02 N m of drive noise: two
    periods of an excitation on the model plant give the mass within 2 % and the centre of
    mass within 5 mm (measured 0.04 % and 0.3 mm), and the Coulomb friction within 20 %."""
    from forcelab.identification import design_excitation
    from forcelab.identification.experiment import record, samples
    from forcelab.identification.payload import fit_load
    from forcelab.plants import ModelPlant
    from forcelab.sensors import Channel, Sensors

    arm = robots.get("panda")
    true = _with_load(arm, 1.0, [0.0, 0.0, 0.05], np.diag([2e-3, 2e-3, 1e-3]))
    start = np.clip(arm.neutral(), arm.limits.lower + 0.2, arm.limits.upper - 0.2)
    e = design_excitation(arm, start, iterations=2)
    rec = record(ModelPlant(true, friction=JointFriction(0.02, 0.05)), arm, e,
                 Sensors(encoder=Channel(noise_std=1e-5)), periods=2, torque_noise_std=0.02)
    got = fit_load(arm, *samples(rec, cutoff=5.0, min_speed=0.02))
    assert abs(got.mass - 1.0) < 0.02
    assert np.linalg.norm(got.com - [0.0, 0.0, 0.05]) < 0.005
    np.testing.assert_allclose(got.friction[arm.nq:], 0.05, rtol=0.2)


def test_forcelab_identify_writes_the_parameters_and_beats_the_told_model(tmp_path):
    """``forcelab identify`` on the realistic wall scenario (its controller told masses 10 %
    low and per-link errors, joint friction it does not model, the realistic sensors): exit
    0, ``identified.json`` with every parameter, its standard error and told value, the
    validation period's torque error of the identified model under a tenth of the told one
    (measured 0.004 against 0.67 N m), and the figure."""
    import json

    from forcelab.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(["identify", "baseline/impedance-wall-realistic", "--out", str(tmp_path)])
    assert exit_.value.code == 0
    folder = tmp_path / "baseline_impedance-wall-realistic"
    record = json.loads((folder / "identified.json").read_text())
    names = {p["name"] for p in record["parameters"]}
    assert {"joint2.m", "joint1.b", "joint2.fc"} <= names
    v = record["validation"]
    assert v["rms_identified"] < 0.1 * v["rms_told"]
    assert (folder / "torques.png").stat().st_size > 10_000


def test_identify_refuses_a_controller_without_an_arm_model():
    from forcelab.app.identify import identify

    with pytest.raises(ValueError, match="has no arm model to identify"):
        identify("robust-hybrid/sat")


def test_a_scenario_runs_its_controller_on_an_identified_model_file(tmp_path):
    """``--set nominal.model_file=identified.json``: the controller's links carry the file's
    parameters, the plant keeps the true arm; a missing file, a file that is not one and a
    file of another arm are refused by the key's name."""
    import json

    import forcelab
    from forcelab.identification import parameter_names

    name = "baseline/impedance-wall"
    told = forcelab.scenarios.build(name).controller.robot
    values = parameters(told, None) * np.where(np.arange(12 * told.nq) < 10 * told.nq, 1.1, 1.0)
    path = tmp_path / "identified.json"
    path.write_text(json.dumps({"parameters": [
        {"name": n, "value": float(v)} for n, v in zip(parameter_names(told), values)]}))
    b = forcelab.scenarios.build(name, {"nominal.model_file": str(path)})
    np.testing.assert_allclose(parameters(b.controller.robot, False), values[:10 * told.nq],
                               rtol=1e-12)
    np.testing.assert_allclose(parameters(b.plant.robot, False), parameters(told, False),
                               rtol=1e-12)
    (tmp_path / "junk.json").write_text("{")
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"parameters": [{"name": "panda_joint1.m", "value": 1.0}]}))
    for bad, match in ((tmp_path / "none.json", "no such file"),
                       (tmp_path / "junk.json", "not an identified.json"),
                       (other, "are not those of")):
        with pytest.raises(ValueError, match=rf"nominal.model_file = .*{match}"):
            forcelab.scenarios.build(name, {"nominal.model_file": str(bad)})


def test_nominal_source_identified_gives_the_controller_the_identified_arm():
    """``nominal.source = "identified"``: the controller's model comes from the identification
    on the true plant (its torques at random states within 5 % of the told model's error
    against the true arm; measured 0.3 %), the plant keeps its own arm, and the run's meta
    carries the validation errors; with a ``model_file`` as well, or an unknown source, it
    is refused by the key's name."""
    import forcelab

    name = "baseline/impedance-wall-realistic"
    told = forcelab.scenarios.build(name)
    b = forcelab.scenarios.build(name, {"nominal.source": "identified"})
    rng = np.random.default_rng(3)
    states = rng.uniform(-2, 2, (20, 3, 2))
    err = lambda robot: np.sqrt(np.mean([(robot.inverse_dynamics(*s) - b.plant.robot.  # noqa: E731
                                          inverse_dynamics(*s)) ** 2 for s in states]))
    assert err(b.controller.robot) < 0.05 * err(told.controller.robot)
    np.testing.assert_array_equal(parameters(b.plant.robot, False),
                                  parameters(told.plant.robot, False))
    meta = b.meta["identification"]
    assert meta["rms_identified"] < 0.1 * meta["rms_told"]
    with pytest.raises(ValueError, match="nominal.source = 'identified'.*model_file"):
        forcelab.scenarios.build(name, {"nominal.source": "identified",
                                        "nominal.model_file": "x.json"})
    with pytest.raises(ValueError, match="nominal.source"):
        forcelab.scenarios.build(name, {"nominal.source": "guessed"})


# ---------------------------------------------------------------- the wrist sensor and its tool

READY_PANDA = (0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398)


def _panda_truth(q, f):
    from forcelab.plants import ModelPlant
    from forcelab.robots import get

    plant = ModelPlant(get("panda"))
    plant.reset(q, np.zeros(7))
    return plant.observe(np.zeros(7))._replace(f_contact=np.asarray(f, float))


def test_the_tool_compensation_inverts_the_wrist_sensor_exactly():
    """A :class:`WristSensor` reading (tool 1.2 kg off-centre, bias on every axis, no noise)
    passed through :class:`ToolCompensation` with the tool and bias known is the contact
    force again (1e-12), at any pose; with nothing known (``frame``) it is off by the weight
    and the bias turned into the world."""
    from forcelab.identification import ToolCompensation
    from forcelab.robots import get
    from forcelab.sensors import WristSensor

    robot, rng = get("panda"), np.random.default_rng(0)
    sensor = WristSensor(bias=0.3, tool_mass=1.2, tool_com=(0.01, -0.02, 0.06))
    known = ToolCompensation(robot, 1.2, (0.3, 0.3, 0.3))
    for _ in range(5):
        q = np.array(READY_PANDA) + rng.uniform(-0.5, 0.5, 7)
        f = rng.normal(0, 10, 3)
        F = sensor.read(_panda_truth(q, f), rng)
        np.testing.assert_allclose(known(q, F), f, atol=1e-12)
        off = ToolCompensation(robot)(q, F) - f
        R = robot.pose(q)[1]
        np.testing.assert_allclose(off, -1.2 * np.array([0, 0, -9.81]) - R @ [0.3, 0.3, 0.3],
                                   atol=1e-12)


def test_the_tool_and_bias_come_back_from_static_poses():
    """``identify_tool`` on the Panda's free-space plant: exact readings give the tool's mass,
    centre of mass and both biases to 1e-9; with 0.05 N of noise the mass within 2 % and the
    centre of mass within 5 mm, and the condition number reported."""
    from forcelab.identification.procedure import identify_tool
    from forcelab.plants import ModelPlant
    from forcelab.robots import get
    from forcelab.sensors import TORQUE_PER_FORCE, WristSensor

    robot = get("panda")
    q0 = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    com = (0.01, -0.02, 0.05)
    exact = identify_tool(ModelPlant(robot.with_payload(1.0, com)),
                          WristSensor(bias=0.1, tool_mass=1.0, tool_com=com), robot, q0)
    np.testing.assert_allclose([exact.mass, *exact.com, *exact.force_bias, *exact.torque_bias],
                               [1.0, *com, 0.1, 0.1, 0.1, *[0.1 * TORQUE_PER_FORCE] * 3],
                               atol=1e-9)
    assert 1.0 < exact.condition < 100.0
    noisy = identify_tool(ModelPlant(robot), WristSensor(0.05, 0.1, tool_mass=1.0,
                                                         tool_com=com), robot, q0, seed=1)
    assert abs(noisy.mass - 1.0) < 0.02 and np.linalg.norm(noisy.com - com) < 5e-3


def test_a_press_with_a_tool_holds_its_force_only_when_the_tool_is_identified():
    """``panda-press/parallel-realistic`` with a 1 kg tool on the wrist sensor: with the tool
    and bias identified before the run, the worst force error over the last second is as
    without a tool (measured 3.9 % against 5.5 %); with the reading only turned into the task
    frame the tool's weight doubles the force (measured 103 %). A planar arm's wrist sensor
    and an unknown compensation are refused by name."""
    import forcelab
    from forcelab.robots import get
    from forcelab.tasks.press import press_metrics

    def error(**over):
        r = forcelab.run("panda-press/parallel-realistic",
                         {"sim.duration": 4.0, **{f"sensors.{k}": v for k, v in over.items()}})
        return press_metrics(r, get("panda"))["force_error_pct"]

    bare, identified = error(), error(tool_mass=1.0)
    assert identified < 2.0 * bare and identified < 10.0, (bare, identified)
    assert error(tool_mass=1.0, tool_compensation="frame") > 80.0
    with pytest.raises(ValueError, match="sensors.tool_compensation"):
        forcelab.scenarios.build("panda-press/parallel", {"sensors.tool_mass": 1.0,
                                                           "sensors.tool_compensation": "x"})
    from forcelab.sensors import WristSensor

    truth = _panda_truth(READY_PANDA, np.zeros(3))._replace(quat=np.zeros(0))
    with pytest.raises(ValueError, match="spatial arm"):
        WristSensor(tool_mass=1.0).read(truth, np.random.default_rng(0))


def test_an_arm_with_rotor_inertia_is_identified_with_its_armature_told():
    """The FR3's drives' reflected rotor inertia (``armature``) adds to ``M``'s diagonal and
    has no regressor column: told, its torques are taken out before the fit, and the
    identified model predicts new samples' exact torques to 1e-9 relative (measured 5e-16)."""
    from forcelab.identification.inertial import rotor_torques
    from forcelab.robots import get

    robot, rng = get("fr3"), np.random.default_rng(0)
    assert np.any(robot.model.armature > 0)

    def samples(n):
        S = (rng.uniform(robot.limits.lower, robot.limits.upper, (n, 7)),
             rng.normal(size=(n, 7)), rng.normal(size=(n, 7)))
        return S, np.array([robot.inverse_dynamics(*s) for s in zip(*S)])

    (Q, V, A), tau = samples(150)
    found = fit(robot, Q, V, A, tau, parameters(robot.scaled(0.8), None))
    (Q, V, A), tau = samples(20)
    pred = stacked(robot, Q, V, A) @ found.theta + rotor_torques(robot, A)
    assert np.abs(pred - tau.reshape(-1)).max() < 1e-9 * np.abs(tau).max()
