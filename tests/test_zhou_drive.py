"""Paper B §2: harmonic-drive model, its integration, the torsion torque estimator, constraints."""

import numpy as np
import pytest

from forcelab import robots
from forcelab.environments import config_a_plane, config_b_cylinder
from forcelab.environments.constraint import HolonomicConstraint
from forcelab.estimators import HarmonicDriveTorqueEstimator
from forcelab.plants import ModelPlant
from forcelab.transmissions import HarmonicDrive
from forcelab.transmissions.harmonic_drive import (
    fs_torsion,
    torque_from_torsion,
    torsion,
    wg_torsion,
)

DRIVE = HarmonicDrive()


def test_eq14_inverts_eq13():
    tau = np.linspace(-80, 80, 161)
    for tg in (-0.5, -1e-3, 0.0, 2e-3, 0.4):
        dth = torsion(tau, tg, *DRIVE.params)
        np.testing.assert_allclose(torque_from_torsion(dth, tg, *DRIVE.params), tau, atol=1e-8)


def test_flexspline_local_stiffness_is_eq7():
    tau = np.array([-50.0, -10.0, 0.0, 20.0, 60.0])
    h = 1e-4
    L_num = 2 * h / (fs_torsion(tau + h, DRIVE.a_f, DRIVE.L_fo) - fs_torsion(tau - h, DRIVE.a_f,
                                                                             DRIVE.L_fo))
    np.testing.assert_allclose(L_num, DRIVE.L_fo * (1 + (DRIVE.a_f * tau) ** 2), rtol=1e-6)


def test_wave_generator_stiffness_is_eq10_and_fig3_band():
    tg = np.array([0.01, 0.1, 0.3])
    h = 1e-7
    L_num = 2 * h / (wg_torsion(tg + h, DRIVE.a_g, DRIVE.L_go) - wg_torsion(tg - h, DRIVE.a_g,
                                                                            DRIVE.L_go))
    np.testing.assert_allclose(L_num, DRIVE.L_go * np.exp(DRIVE.a_g * tg), rtol=1e-5)
    # Fig. 3: at zero output torque the torsion spans ±Ψ/2 with the sign of the input torque.
    big = 10.0
    band = torsion(0.0, -big, *DRIVE.params) - torsion(0.0, big, *DRIVE.params)
    assert band == pytest.approx(DRIVE.hysteresis_width, rel=1e-9)


def test_bad_drive_parameters_raise():
    with pytest.raises(ValueError, match="ratio"):
        HarmonicDrive(ratio=0.0)
    with pytest.raises(ValueError, match="L_fo"):
        HarmonicDrive(L_fo=-1.0)
    with pytest.raises(ValueError, match="HarmonicDrive"):
        HarmonicDriveTorqueEstimator(object())


def _free_run(substeps, T=0.3):
    robot = robots.get("config-a")
    plant = ModelPlant(robot, transmission=HarmonicDrive())
    plant.reset(np.array([0.3, 0.5]))
    dt = 1e-3
    for k in range(int(T / dt)):
        t = k * dt
        u = robot.gravity(plant.q) + np.array([8.0 * np.sin(7 * t), -5.0 * np.cos(11 * t)])
        plant.step(u, dt, substeps)
    return plant.y.copy()


def test_integration_converges_at_rk4_order():
    ref = _free_run(32)
    errs = [np.max(np.abs(_free_run(s) - ref)[:4]) for s in (1, 2, 4)]
    assert errs[0] < 6e-8                       # one RK4 step per ms: measured 3.1e-8
    assert errs[0] / errs[1] > 12 and errs[1] / errs[2] > 12   # ~2^4 per halving (30, 21)


def _paper_torsion(tau_f, tau_g, d):
    """Eq. (13) from Eqs. (9) and (12), written out here (not the model's functions):
    ``Δθ = arctan(a_f τ_f)/(a_f L_fo) − sign(τ_g)(1 − e^{−a_g|τ_g|})/(a_g L_go δ)``."""
    return (np.arctan(d.a_f * tau_f) / (d.a_f * d.L_fo)
            - np.sign(tau_g) * (1 - np.exp(-d.a_g * np.abs(tau_g))) / (d.a_g * d.L_go * d.ratio))


def test_estimator_reads_the_static_torque_of_the_integrated_drive():
    """The links clamped (``φ = q − q*``, ``J_φ = I``), a constant command ``u``, the drive
    started unloaded and integrated until it rests. At rest the motor equation gives
    ``τ_f = u`` and the link statics ``τ_f = G(q) + λ`` (the plant's multiplier); the torsion
    the encoders read must be Eq. (13) written out from the paper, and Eq. (14) on those
    encoder readings must return ``u``."""
    robot = robots.get("config-a")
    q_star = np.array([0.2, -0.4])
    clamp = HolonomicConstraint(lambda q: q - q_star, lambda q: np.eye(2),
                                lambda q, v: np.zeros(2), name="clamp")
    plant = ModelPlant(robot, clamp, transmission=HarmonicDrive())
    u = np.array([12.0, -3.0])
    plant.reset(q_star, tau0=np.zeros(2))         # zero torsion: far from the equilibrium
    for _ in range(300):                          # 0.3 s: the ~50 Hz drive mode decays e^-30
        plant.step(u, 1e-3, 2)
    truth = plant.observe(u)
    assert np.max(np.abs(plant.y[2 * robot.nq:][2:])) < 1e-9        # motor at rest
    dth = truth.aux / DRIVE.ratio - truth.q
    np.testing.assert_allclose(dth, _paper_torsion(u, u / DRIVE.ratio, DRIVE), rtol=1e-9)
    tau_hat = HarmonicDriveTorqueEstimator(DRIVE).joint_torque(truth.q, truth.aux, u)
    np.testing.assert_allclose(tau_hat, u, atol=1e-9)
    np.testing.assert_allclose(tau_hat, robot.gravity(truth.q) + truth.f_contact, atol=1e-9)
    est = HarmonicDriveTorqueEstimator(DRIVE)
    np.testing.assert_allclose(est.constraint_torque([5.0, 1.0], [2.0, 3.0]), [3.0, -2.0])


def test_config_a_constraint_is_the_end_effector_plane():
    robot = robots.get("config-a")
    c = config_a_plane()
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, v = rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 2)
        assert c.phi(q)[0] == pytest.approx(robot.fk(q)[0] - 1.0, abs=1e-12)
        J_fd = np.array([(c.phi(q + h) - c.phi(q - h))[0] / 2e-6 for h in 1e-6 * np.eye(2)])
        np.testing.assert_allclose(c.jacobian(q)[0], J_fd, atol=1e-7)
        jd = (c.jacobian(q + 1e-6 * v) - c.jacobian(q - 1e-6 * v)) @ v / 2e-6
        np.testing.assert_allclose(c.jdot_v(q, v), jd, atol=1e-6)


def test_config_b_constraint_is_the_cylinder():
    robot = robots.get("config-b")
    c = config_b_cylinder()
    q, v = np.array([0.7, 1.1]), np.array([-0.5, 2.0])
    assert c.phi(q)[0] == pytest.approx(np.hypot(*robot.fk(q)[:2]) - 1.5, abs=1e-12)
    np.testing.assert_allclose(c.jacobian(q), [[0.0, -np.sin(1.1)]])
    jd = (c.jacobian(q + 1e-6 * v) - c.jacobian(q - 1e-6 * v)) @ v / 2e-6
    np.testing.assert_allclose(c.jdot_v(q, v), jd, atol=1e-6)
