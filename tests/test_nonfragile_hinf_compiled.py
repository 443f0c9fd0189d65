"""Paper B's compiled controller tick (``controllers/nonfragile_hinf_compiled.py``, issue 25)
against the numpy forms it replaces, on random inputs: the same values to rounding."""

import copy

import numpy as np
import pytest

from forcelab.signals import Measurement, Reference
from forcelab.transmissions.harmonic_drive import _TAN_CAP, HarmonicDrive, torque_from_torsion

RTOL = 1e-12


def _close(a, b, what):
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = max(1.0, float(np.abs(b).max()))
    np.testing.assert_allclose(a, b, rtol=0, atol=RTOL * scale, err_msg=what)


def _controller(name):
    """The scenario's controller, reset for its control period."""
    from forcelab.scenarios import get

    sc = get(name)
    setup = sc.setup(sc.config, "model")
    setup.controller.reset(setup.dt_control)
    return setup.controller


def _random_tick(rng, n, t, scale):
    q = rng.uniform(-1.5, 1.5, n)
    meas = Measurement(t, q, np.zeros(n), np.zeros(n), np.zeros(1),
                       100.0 * (q + rng.normal(size=n) * 1e-3 * scale))
    ref = Reference(q=q + rng.normal(size=n) * 0.02 * scale,
                    qd=rng.normal(size=n) * scale, qdd=rng.normal(size=n) * 5 * scale)
    return meas, ref


@pytest.mark.parametrize("name", ["zhou/config-a", "zhou/config-b-improved",
                                  "zhou/config-a-hybrid"])
def test_joint_loop_kernel_is_the_numpy_loop(rng, name):
    """Eqs. (13)–(15), (22)–(39) (``zhou-dong-li-nonfragile-hinf-torque-sensorless.txt``):
    command, ``τ̂_eq``, diagnostics and every state (filter, ``x_c``, ``σ``, ``ω̂``, the RBF
    weights) of the kernel equal the numpy form's over 200 ticks of random inputs; the
    adaptive gains are raised ×1e3 so that the weights move far from zero."""
    a = _controller(name)
    a.eta = tuple(e * 1e3 for e in a.eta)
    a._eta_fh = a._eta_fh * 1e3
    a.reset(1e-3)
    b = copy.deepcopy(a)
    n = a.nq
    for k in range(200):
        meas, ref = _random_tick(rng, n, k * 1e-3, 1.0 + 9.0 * (k % 2))
        tau_d = rng.normal(size=n) * 3
        u_a, eq_a = a._joint_loop(meas.t, meas, ref, tau_d)
        u_b, eq_b = b._joint_loop_numpy(meas.t, meas, ref, tau_d)
        _close(u_a, u_b, f"u, tick {k}")
        _close(eq_a, eq_b, f"tau_eq, tick {k}")
        for x, y, what in zip(a._diag_joint, b._diag_joint, ("s", "g_hat", "tau_fe", "tau_eq",
                                                              "tau_d")):
            _close(x, y, f"{what}, tick {k}")
        for attr in ("vel", "acc", "q_prev", "xc", "sig", "w_hat", "tau_fe"):
            _close(getattr(a, attr), getattr(b, attr), f"{attr}, tick {k}")
        for net in ("net_fh", "net_g"):
            _close(getattr(a, net).weights, getattr(b, net).weights, f"{net}, tick {k}")
        a._publish_diag(), b._publish_diag()
        _close(a.diag, b.diag, f"diag, tick {k}")
        # the commands the next tick's Eq. (14) and Eq. (36) see
        a.u_prev, b.u_prev = u_a, u_b.copy()
    assert np.abs(a.net_fh.weights).max() > 1e-6 and np.abs(a.net_g.weights).max() > 1e-6


def test_joint_loop_kernel_uses_the_recorded_free_space_torque(rng):
    """Eq. (15) read literally: ``τ_fo`` from a recording replaces the model's."""
    a = _controller("zhou/config-a")
    table = lambda t: np.array([np.sin(t), 2 * np.cos(3 * t)])
    a.free_space_torque = table
    a.reset(1e-3)
    b = copy.deepcopy(a)
    for k in range(20):
        meas, ref = _random_tick(rng, 2, 0.01 * k, 1.0)
        tau_d = rng.normal(size=2)
        _, eq_a = a._joint_loop(meas.t, meas, ref, tau_d)
        _, eq_b = b._joint_loop_numpy(meas.t, meas, ref, tau_d)
        _close(eq_a, eq_b, f"tau_eq, tick {k}")
        _close(eq_a, a.tau_fe - table(meas.t), "tau_eq = tau_fe - recorded tau_fo")


def test_torsion_torque_kernel_is_eq_14(rng):
    """:func:`torque_from_torsion_into` is ``torque_from_torsion`` (Eq. 14, with Eq. 12's
    wave-generator term and the argument's clip), zero and saturated torsions included."""
    from forcelab.controllers.nonfragile_hinf_compiled import torque_from_torsion_into

    d = HarmonicDrive()
    for scale in (1e-6, 1e-3, 1e-2, 1.0):
        dth = rng.normal(size=64) * scale
        tg = rng.normal(size=64) * 100 * scale
        dth[:3], tg[:3] = 0.0, (0.0, 0.0, 1.0)
        ref = torque_from_torsion(dth, tg, *d.params)
        out = torque_from_torsion_into(np.empty(64), dth, tg, *d.params, _TAN_CAP)
        np.testing.assert_allclose(out, ref, rtol=RTOL, atol=0)


@pytest.mark.parametrize("name", ["zhou/config-a-force-improved", "zhou/config-b-hybrid",
                                  "zhou/config-a-hybrid-realistic"])
def test_step_is_the_numpy_step(rng, monkeypatch, name):
    """Whole ticks (Eq. 15's ``f_est``, the force loop, the hybrid split and its force
    estimate): the controller with the kernels against the same controller with the numpy
    joint loop, multiplier and split, 300 ticks of encoder samples near a smooth motion."""
    from forcelab.controllers import nonfragile_hinf as nfh

    a = _controller(name)
    b = copy.deepcopy(a)
    b._joint_loop = b._joint_loop_numpy
    n, dt = a.nq, a.dt
    numpy_forms = {"constraint_multiplier": nfh._constraint_multiplier_numpy,
                   "tangent_split": nfh._tangent_split_numpy}
    compiled = {k: getattr(nfh, k) for k in numpy_forms}
    for k in range(300):
        t = k * dt
        q = np.array([1.0 + 0.3 * np.sin(3 * t), 0.5 * np.cos(2 * t)])[:n]
        q = q + rng.normal(size=n) * 1e-5
        meas = Measurement(t, q, np.zeros(n), np.zeros(n), np.zeros(1),
                           100.0 * (q + 2e-3 * np.sin(t + np.arange(n))))
        ref = Reference(q=q + 0.01, qd=np.full(n, 0.2), qdd=np.full(n, -0.5),
                        f=np.array([5.0 + t]))
        ua = a.step(t, meas, ref)
        for key, fn in numpy_forms.items():
            monkeypatch.setattr(nfh, key, fn)
        ub = b.step(t, meas, ref)
        for key, fn in compiled.items():
            monkeypatch.setattr(nfh, key, fn)
        _close(ua, ub, f"u, tick {k}")
        _close(a.f_est, b.f_est, f"f_est, tick {k}")
        _close(a.diag, b.diag, f"diag, tick {k}")
    assert np.abs(a.f_est).max() > 1e-3


@pytest.mark.parametrize("nq, m", [(2, 1), (3, 1), (3, 2), (4, 2), (7, 3)])
def test_multiplier_and_split_kernels_are_the_numpy_forms(rng, nq, m):
    """The constrained reading of Eq. (15) (``λ = Λ_l (J M⁻¹(τ − b) + J̇ q̇)``) and the
    hybrid split, compiled, against their numpy forms (``solve_spd``) on random SPD ``M``;
    a matrix that is not positive definite raises ``LinAlgError`` as ``solve_spd`` does."""
    from forcelab.controllers import nonfragile_hinf as nfh

    for _ in range(200):
        X = rng.normal(size=(nq, nq))
        M = X @ X.T + 0.5 * np.eye(nq)
        J = rng.normal(size=(m, nq))
        b, tau, u_pos, h = (rng.normal(size=nq) * 10 for _ in range(4))
        jdv, f = rng.normal(size=m), rng.normal(size=m) * 20
        cond = np.linalg.cond(M) * np.linalg.cond(J @ J.T)
        for fast, ref in ((nfh.constraint_multiplier(M, b, J, jdv, tau),
                           nfh._constraint_multiplier_numpy(M, b, J, jdv, tau)),
                          (nfh.tangent_split(u_pos, M, h, J, jdv, f),
                           nfh._tangent_split_numpy(u_pos, M, h, J, jdv, f))):
            np.testing.assert_allclose(fast, ref, rtol=0,
                                       atol=1e-14 * cond * (1 + np.abs(ref).max()))
        from forcelab.controllers.nonfragile_hinf_compiled import projected_force
        from forcelab.small_linalg import solve_spd

        f_ref = solve_spd(J @ J.T, J @ tau)
        np.testing.assert_allclose(projected_force(J, tau)[0], f_ref, rtol=0,
                                   atol=1e-14 * np.linalg.cond(J @ J.T)
                                   * (1 + np.abs(f_ref).max()))
    if nq == 2:      # solve_spd's closed forms: the same operations, the same bits
        assert np.array_equal(nfh.constraint_multiplier(M, b, J, jdv, tau),
                              nfh._constraint_multiplier_numpy(M, b, J, jdv, tau))
    with pytest.raises(np.linalg.LinAlgError, match="not positive definite"):
        nfh.constraint_multiplier(-M, b, J, jdv, tau)


def test_constrained_sample_kernel_is_the_numpy_differences(rng):
    """``q̇_k`` and ``τ̂_link`` of the hybrid's constrained estimate (Eq. 14 plus ``d_f Δθ̇``,
    2nd-order backward differences) against the numpy expressions they replace."""
    from forcelab.controllers.nonfragile_hinf_compiled import constrained_sample

    d = HarmonicDrive()
    dt = 5e-4
    for _ in range(100):
        q, q1, q2 = (rng.normal(size=3) for _ in range(3))
        dth, d1, d2 = (rng.normal(size=3) * 1e-3 for _ in range(3))
        u = rng.normal(size=3) * 50
        theta = d.ratio * (q + dth)
        consts = np.array([*d.params, _TAN_CAP, d.df, dt])
        dth = theta / d.ratio - q
        for first in (False, True):
            got = constrained_sample(q, theta, u, q1, d1, q2, d2, first, consts)
            _close(got[0], dth, "torsion")
            if first:     # the current sample stands for the two past ones
                _close(got[1:], constrained_sample(q, theta, u, q, dth, q, dth, False, consts)[1:],
                       "first sample")
        _, v, tau = constrained_sample(q, theta, u, q1, d1, q2, d2, False, consts)
        _close(v, (3 * q - 4 * q1 + q2) / (2 * dt), "velocity")
        _close(tau, torque_from_torsion(dth, u / d.ratio, *d.params)
               + d.df * (3 * dth - 4 * d1 + d2) / (2 * dt), "link torque")


def test_free_space_torque_table_is_the_strided_interpolation(rng):
    """Eq. (15)'s recorded ``τ_fo(t)`` from contiguous columns: bit for bit ``np.interp`` on
    the record's columns, inside, at the nodes and beyond both ends."""
    from forcelab.estimators import FreeSpaceTorqueTable

    t = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, 2001))
    tau = rng.normal(size=(t.size, 3))
    table = FreeSpaceTorqueTable(t, tau)
    for x in [*rng.uniform(t[0] - 0.1, t[-1] + 0.1, 500), *t[::97], t[0], t[-1]]:
        ref = np.array([np.interp(x, t, col) for col in tau.T])
        assert np.array_equal(table(x), ref), x


@pytest.mark.parametrize("name", ["zhou/config-a-hybrid", "zhou/config-b-hybrid"])
def test_constraint_terms_kernel_is_the_constraints_functions(rng, name):
    """Paper B's plane and cylinder by their declared closed form, compiled, against the
    controller's own constraint's ``jacobian`` and ``jdot_v``; a constraint whose functions
    were replaced is evaluated by its functions."""
    from forcelab.controllers.nonfragile_hinf_compiled import CONSTRAINT_KINDS

    c = _controller(name)
    assert c._constraint_form is not None and c._constraint_form[0] in CONSTRAINT_KINDS.values()
    for _ in range(200):
        q, v = rng.uniform(-np.pi, np.pi, 2), rng.normal(size=2) * 5
        J, jdv = c._constraint_terms(q, v)
        _close(J, c.constraint.jacobian(q), "J_phi")
        _close(jdv, c.constraint.jdot_v(q, v), "Jdot_phi v")
        meas = Measurement(0.0, q, v, v, np.zeros(1), q)
        _close(c._constraint_jacobian(meas), c.constraint.jacobian(q), "J_phi (step)")
    c.constraint = copy.copy(c.constraint)          # (not the scenario's object)
    c.constraint.jac_fn = lambda q: np.array([[1.0, 2.0]])
    c.reset(c.dt)
    assert c._constraint_form is None
    np.testing.assert_array_equal(c._constraint_terms(q, v)[0], [[1.0, 2.0]])


def test_the_kernels_refuse_inputs_of_the_wrong_size(rng):
    """A per-joint input of the wrong length is a one-line ``ValueError`` (no indexing past
    an array's end), as numpy's broadcasting error was."""
    from forcelab.controllers import nonfragile_hinf as nfh

    c = _controller("zhou/config-a")
    meas, ref = _random_tick(rng, 2, 0.0, 1.0)
    bad = Measurement(0.0, meas.q, meas.v, meas.tau_joint, meas.f, meas.aux[:1])
    with pytest.raises(ValueError, match="one entry per joint"):
        c._joint_loop(0.0, bad, ref, np.zeros(2))
    with pytest.raises(ValueError, match="one entry per joint"):
        c._joint_loop(0.0, meas, ref._replace(qdd=np.zeros(3)), np.zeros(2))
    M, J = np.eye(2), np.ones((1, 2))
    with pytest.raises(ValueError, match="constraint_multiplier"):
        nfh.constraint_multiplier(M, np.zeros(2), J, np.zeros(1), np.zeros(3))
    with pytest.raises(ValueError, match="tangent_split"):
        nfh.tangent_split(np.zeros(3), M, np.zeros(2), J, np.zeros(1), np.zeros(1))
    with pytest.raises(ValueError, match="constraint solve"):
        nfh.constraint_multiplier(np.eye(3), np.zeros(2), J, np.zeros(1), np.zeros(2))
