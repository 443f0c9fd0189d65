"""One position loop per task-space law, on every arm (issue 23, item 4).

``damping_form`` (:data:`forcelab.controllers.task_space.DAMPING_FORMS`) picks what the
position loop damps: ``"tracking"`` (default) ``D (ẋ_d − ẋ)``, ``"velocity"`` ``−D ẋ``
(Chiaverini & Sciavicco's regulation form). Each test checks one tick's command against the
law written out, on the planar 2-link arm and on the 7-joint Panda, and the comparison task
where the lag of the regulation form showed.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from forcelab import robots
from forcelab.comparison.run import run_one
from forcelab.controllers import (CartesianImpedance, ImpedanceGains, ModalForceGains,
                                  ModalGains, OperationalSpaceControl, ParallelForceGains,
                                  ParallelForcePosition)
from forcelab.signals import Measurement, Reference

PLANAR = robots.get("planar-2dof")
PANDA = robots.panda()
Q_PLANAR = np.array([0.4, 1.2])
Q_PANDA = np.array([0.1, -0.6, 0.05, -2.2, 0.03, 1.6, 0.7])


def _tick(ctrl, robot, q, xd, xdd=None):
    """One command at ``q`` moving at ``q̇``, with a 1 cm position error, a moving
    reference ``ẋ_d`` and a 2 N force error (the force integral is 0 at the first tick)."""
    rng = np.random.default_rng(3)
    v = rng.normal(0.0, 0.3, robot.nq)
    k = robot.task_dim
    x = robot.fk(q)
    R = robot.pose(q)[1] if robot.spatial else None
    f_d = np.zeros(k)
    f_d[0] = 5.0
    meas = Measurement(0.0, q, v, np.zeros(robot.nq), f_d - 2.0 * np.eye(k)[0], np.zeros(0))
    ref = Reference(x=x + 0.01 * np.ones(k), xd=xd, xdd=xdd, f=f_d, R=R)
    ctrl.reset(1e-3)
    return ctrl.step(0.0, meas, ref), meas, ref


def _parallel_gains(robot, q, form):
    if robot.spatial:
        return ParallelForceGains.from_modal(robot, q, ModalForceGains(damping_form=form))
    return ParallelForceGains(damping_form=form)


def test_the_planar_parallel_law_is_the_impedance_position_loop_plus_the_force_loop():
    """On the planar arm, one tick of each form is the law written out:
    ``Jᵀ [K_p e + K_d (ẋ_d − ẋ) + f_d + K_F e_f] + G`` (tracking) and the same with
    ``−K_d ẋ`` (velocity, the 1993 paper's)."""
    q, xd = Q_PLANAR, np.array([0.0, 0.4])
    x, J = PLANAR.kinematics(q)
    for form, ref_rate in (("tracking", xd), ("velocity", np.zeros(2))):
        g = ParallelForceGains(damping_form=form)
        tau, meas, ref = _tick(ParallelForcePosition(PLANAR, g), PLANAR, q, xd)
        K, D, Kf = np.diag(g.stiffness), np.diag(g.damping), np.diag(g.force_kp)
        F = K @ (ref.x - x) + D @ (ref_rate - J @ meas.v) + ref.f + Kf @ (ref.f - meas.f)
        np.testing.assert_allclose(tau, J.T @ F + PLANAR.gravity(q), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("robot, q", [(PLANAR, Q_PLANAR), (PANDA, Q_PANDA)],
                         ids=["planar-2dof", "panda"])
def test_the_two_forms_differ_by_the_damped_reference_velocity_on_every_arm(robot, q):
    """Tracking minus velocity is ``Jᵀ [D ẋ_d; 0]`` for the impedance and the parallel law
    (the posture and orientation terms do not see ``ẋ_d``), and ``Jᵀ Λ [2ζω ẋ_d + ẍ_d; 0]``
    for the operational-space law: one position loop, planar or 7-joint."""
    k = robot.task_dim
    xd, xdd = 0.3 * np.ones(k), 0.5 * np.ones(k)
    J = robot.pose(q)[2] if robot.nq >= 6 else robot.jacobian(q)
    rate = np.zeros(J.shape[0])
    rate[:k] = xd
    laws = {
        "impedance": lambda form: CartesianImpedance(
            robot, ImpedanceGains.from_modal(robot, q, ModalGains(damping_form=form))
            if robot.spatial else ImpedanceGains(damping_form=form)),
        "parallel": lambda form: ParallelForcePosition(robot, _parallel_gains(robot, q, form)),
    }
    for name, make in laws.items():
        track, vel = make("tracking"), make("velocity")
        D = track.D6
        diff = _tick(track, robot, q, xd)[0] - _tick(vel, robot, q, xd)[0]
        np.testing.assert_allclose(diff, J.T @ (D @ rate), rtol=1e-9, atol=1e-9,
                                   err_msg=name)
        assert np.linalg.norm(diff) > 0.1, name        # the reference velocity is used
    modal = ModalForceGains(natural_frequency=(12.0,) * k, damping_ratio=(1.0,) * k,
                            force_kp=(0.5,) + (0.0,) * (k - 1),
                            force_ki=(20.0,) + (0.0,) * (k - 1))
    track = OperationalSpaceControl(robot, modal)
    vel = OperationalSpaceControl(robot, dataclasses.replace(modal, damping_form="velocity"))
    acc = np.zeros(J.shape[0])
    acc[:k] = 2.0 * 12.0 * xd + xdd
    Lam = track.task.inertia(q, J)[0]
    diff = _tick(track, robot, q, xd, xdd)[0] - _tick(vel, robot, q, xd, xdd)[0]
    np.testing.assert_allclose(diff, J.T @ (Lam @ acc), rtol=1e-9, atol=1e-9)


def test_a_velocity_reference_is_ignored_by_the_velocity_form_only():
    """With ``ẋ_d = 0`` the two forms give the same command, bit for bit (a constant
    ``x_d``: the regulation form is the tracking form there)."""
    for robot, q in ((PLANAR, Q_PLANAR), (PANDA, Q_PANDA)):
        zero = np.zeros(robot.task_dim)
        a = _tick(ParallelForcePosition(robot, _parallel_gains(robot, q, "tracking")), robot,
                  q, zero)[0]
        b = _tick(ParallelForcePosition(robot, _parallel_gains(robot, q, "velocity")), robot,
                  q, zero)[0]
        assert np.array_equal(a, b), robot.name


@pytest.mark.parametrize("make", [
    lambda: ParallelForcePosition(PLANAR, ParallelForceGains(damping_form="lagging")),
    lambda: CartesianImpedance(PLANAR, ImpedanceGains(damping_form="lagging")),
    lambda: OperationalSpaceControl(PANDA, ModalGains(damping_form="lagging")),
    lambda: ParallelForcePosition(PANDA, ParallelForceGains.from_modal(
        PANDA, Q_PANDA, ModalForceGains(damping_form="lagging"))),
], ids=["parallel", "impedance", "osc", "parallel-from-modal"])
def test_an_unknown_damping_form_is_refused_by_name(make):
    with pytest.raises(ValueError, match=r"unknown damping_form 'lagging'; valid choices: "
                                         r"tracking, velocity"):
        make()


def test_parallel_tracks_the_surface_circle_as_well_as_impedance():
    """``surface-circle-3dof`` (2 s, model plant): the parallel law's position RMS is the
    impedance law's (measured 0.010075 m each), not the 0.159 m of the regulation form,
    which lags the moving circle by about ``2ζ v/ω_n``."""
    imp = run_one("surface-circle-3dof", "impedance", "model", duration=2.0)
    par = run_one("surface-circle-3dof", "parallel-force", "model", duration=2.0)
    reg = run_one("surface-circle-3dof", "parallel-force", "model", duration=2.0,
                  overrides={"controller.damping_form": "velocity"})
    assert imp.ran and par.ran and reg.ran, (imp.status, par.status, reg.status)
    assert imp.rms_position / 2 < par.rms_position < 2 * imp.rms_position
    assert par.rms_position < 0.02                          # measured 0.0101 m
    assert 0.08 < reg.rms_position < 0.32                   # measured 0.159 m
    assert par.rms_force < 0.5                              # measured 0.246 N
