"""The compiled model plant (plants/serial_chain.py) against the Pinocchio plant: the kinematics,
ABA, derivative, RK4 step and observation to 1e-12 on free motion, on a wall (with and without
its friction, with a stiffness schedule, retracted), with joint friction; Paper D's plant (the
exoskeleton held by a simulated subject, :class:`HumanArm`, with and without the sinusoidal
joint disturbance, 40 substeps a tick); energy on free motion; and the explicit dispatch:
every feature the kernels do not cover takes the Pinocchio path."""

import numpy as np
import pinocchio as pin
import pytest

from forcelab import robots
from forcelab.environments import FreeSpace, HolonomicConstraint, SpringWall
from forcelab.environments.human import HumanArm, subjects
from forcelab.plants import JointFriction, ModelPlant
from forcelab.plants.friction import SinusoidalDisturbance
from forcelab.robots import JointModule, LinkModule, assemble
from forcelab.transmissions.harmonic_drive import HarmonicDrive

ARMS = ["planar-2dof", "config-b", "reconfigurable-3dof", "exoskeleton-2dof",
        "vertical-2link-point-mass", "panda", "ur5", "fr3"]   # fr3: with its armature
TOL = 1e-12


def arm(name):
    return getattr(robots, name)() if name in ("panda", "ur5") else robots.get(name)


@pytest.fixture(scope="module")
def arms():
    return {name: arm(name) for name in ARMS}


def close(a, b, tol=TOL):
    """Relative to the reference's scale, absolute at unit scale."""
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return False
    if not b.size:
        return True
    return float(np.max(np.abs(a - b))) <= tol * max(1.0, float(np.max(np.abs(b))))


def start(r, rng):
    q = np.clip(r.neutral() + rng.uniform(-0.3, 0.3, r.nq), r.limits.lower + 0.05,
                r.limits.upper - 0.05)
    return q, rng.uniform(-0.5, 0.5, r.nq)


def wall_through(r, q, depth=1e-3, friction=0.0, steps=()):
    """A wall whose surface the end effector at ``q`` is ``depth`` [m] inside, oblique."""
    k = r.task_dim
    n = np.linspace(1.0, 0.4, k)
    n /= np.linalg.norm(n)
    return SpringWall(n, float(n @ r.fk(q)) - depth, 2e4, 30.0, friction=friction,
                      stiffness_steps=steps)


def pair(r, env, **kw):
    """The same plant twice, compiled and on Pinocchio (each its own environment copy)."""
    import copy
    a = ModelPlant(r, env, **kw)
    b = ModelPlant(r, copy.deepcopy(env), compiled=False, **kw)
    assert a.compiled is not None, a.compiled_reason
    assert b.compiled is None and b.compiled_reason == "compiled=False"
    return a, b


@pytest.mark.parametrize("name", ARMS)
def test_kinematics_and_aba_equal_pinocchio(arms, name):
    r = arms[name]
    c = ModelPlant(r).compiled
    rng = np.random.default_rng(1)
    for _ in range(5):
        q, v = start(r, rng)
        tau = rng.uniform(-5, 5, r.nq)
        x, J = c.kinematics(q)
        x0, J0 = r.kinematics(q)
        assert close(x, x0) and close(J, J0)
        assert close(c.aba(q, v, tau), pin.aba(r.model, r.data, q, v, tau))


@pytest.mark.parametrize("name", ARMS)
@pytest.mark.parametrize("case", ["free", "wall", "wall-friction", "wall-steps",
                                  "joint-friction"])
def test_derivative_and_step_equal_pinocchio(arms, name, case):
    r = arms[name]
    rng = np.random.default_rng(2)
    q, v = start(r, rng)
    env = {"free": lambda: FreeSpace(),
           "wall": lambda: wall_through(r, q),
           "wall-friction": lambda: wall_through(r, q, friction=0.4),
           "wall-steps": lambda: wall_through(r, q, steps=[(0.0005, 4e4), (0.001, 1e4)]),
           "joint-friction": lambda: wall_through(r, q)}[case]()
    kw = {"friction": JointFriction(0.3, 0.8, 0.05)} if case == "joint-friction" else {}
    a, b = pair(r, env, **kw)
    for p in (a, b):
        p.reset(q, v)
    u = r.gravity(q) + rng.uniform(-2, 2, r.nq)
    y = a.y.copy()
    for t in (0.0, 0.0007, 0.002):
        assert close(a.compiled.derivative(t, y, u), (b._fast or b.derivative)(t, y, u))
    if case != "free":              # the start is in contact: the wall's force is in it
        assert np.any(b.environment.force(0.0, *_x_xd(r, y)))
    for _ in range(20):
        a.step(u, 1e-3, 2)
        b.step(u, 1e-3, 2)
    assert a.t == b.t
    assert close(a.y, b.y, 1e-11), np.max(np.abs(a.y - b.y))
    u = u + 1.0
    ta, tb = a.observe(u), b.observe(u)
    for key in ("x", "xd", "f_contact", "tau_joint", "quat"):
        assert close(getattr(ta, key), getattr(tb, key), 1e-11), key
    assert ta.quat.shape == ((4,) if r.spatial else (0,))


@pytest.mark.parametrize("disturbance", [None, SinusoidalDisturbance(0.5, 1.0, 0.3)],
                         ids=["human", "human-disturbance"])
def test_paper_d_plant_equals_pinocchio(arms, disturbance):
    """Paper D's plant: the exoskeleton held by Subject 1 (intention, stiffness schedule
    across its bracing at 14 s, damping), f_dis as huang's scenarios set it; 25 Hz ticks of
    40 RK4 substeps (1 kHz) from 13.9 s, so the ticks cross the stiffening ramp.
    Measured: derivative 6e-14 of its scale, state after 25 ticks 1.4e-14."""
    import copy
    r = arms["exoskeleton-2dof"]
    c = np.array([-1.2, 1.0])
    human = subjects()[0].arm(robots.get("exoskeleton-2dof"), c)
    a = ModelPlant(r, human, disturbance=disturbance)
    b = ModelPlant(r, copy.deepcopy(human), disturbance=disturbance, compiled=False)
    assert a.compiled is not None, a.compiled_reason
    assert a.compiled._hchain is not None           # the intention mapped in compiled code
    for p in (a, b):
        p.reset(c, [0.2, -0.3], t0=13.9)
    u = r.gravity(c) + 0.5
    for t in (13.9, 14.5, 30.0):
        assert close(a.compiled.derivative(t, a.y, u), (b._fast or b.derivative)(t, a.y, u))
    assert np.any(b.environment.force(13.9, *_x_xd(r, a.y)))
    for _ in range(25):
        a.step(u, 0.04, 40)
        b.step(u, 0.04, 40)
    assert a.t == b.t
    assert close(a.y, b.y, 1e-11), np.max(np.abs(a.y - b.y))
    assert not close(a.y[:2], c, 1e-3)              # it moved: the check compares motion
    ta, tb = a.observe(u), b.observe(u)
    for key in ("x", "xd", "f_contact", "tau_joint"):
        assert close(getattr(ta, key), getattr(tb, key), 1e-11), key


def test_the_human_rows_are_the_stage_times_of_the_rk4():
    """Rows 2i, 2i+1, 2i+2 are substep i's start, middle and end, by the kernel's own float
    operations (the end equals the next start bit for bit)."""
    from forcelab.plants.serial_chain import stage_times
    t, h = 13.96, 0.04 / 40
    times = stage_times(t, h, 40)
    assert len(times) == 81
    for _ in range(40):
        assert times[0] == t and times[1] == t + 0.5 * h and times[2] == t + h
        times, t = times[2:], t + h


def test_the_intention_mapped_in_the_kernel_equals_its_own_kinematics():
    """Paper D's joint-space intention: the kernel's ``fk(q_h)``, ``J(q_h) q̇_h`` against the
    intention's own (Pinocchio) call, at times across the shift and the bracing."""
    from forcelab.plants.serial_chain import human_rows, intention_chain, scratch_size
    human = subjects()[1].arm(robots.get("exoskeleton-2dof"), np.array([-1.2, 1.0]))
    chain = intention_chain(human, 2)
    assert chain is not None
    times = list(np.linspace(0.0, 30.0, 61))
    fast = human_rows(human, times, chain, np.zeros(scratch_size(2, 2)))
    slow = human_rows(human, times)
    assert fast.shape == slow.shape == (61, 5)
    assert close(fast, slow) and np.ptp(slow[:, 0]) > 100.0     # K_h(t) braces: 320 -> 510


def _x_xd(r, y):
    x, J = r.kinematics(y[:r.nq])
    return x, J @ y[r.nq:]


def test_a_retracted_wall_is_seen_by_the_kernel(arms):
    r = arms["planar-2dof"]
    q = np.array([0.3, 1.2])
    a, b = pair(r, wall_through(r, q, depth=2e-3))
    for p in (a, b):
        p.reset(q)
        p.retract(0.01)                 # out of contact now
    y, u = a.y.copy(), np.zeros(2)
    assert close(a.compiled.derivative(0.0, y, u), b._fast(0.0, y, u))
    assert not np.any(b.environment.force(0.0, *_x_xd(r, y)))
    a.retract(0.0)
    assert not close(a.compiled.derivative(0.0, y, u), b._fast(0.0, y, u))


@pytest.mark.parametrize("name", ["planar-2dof", "panda"])
def test_free_motion_without_gravity_conserves_energy(name):
    r = arm(name)
    r.model.gravity.linear = np.zeros(3)
    a, b = pair(r, FreeSpace(), enforce_limits=False)     # no stop takes energy out
    q = r.neutral()
    v = np.linspace(0.8, -0.6, r.nq)
    drift = {}
    for p in (a, b):
        p.reset(q, v)
        e0 = p.energy()
        worst = 0.0
        for _ in range(1000):                   # 1 s at 1 kHz
            p.step(np.zeros(r.nq), 1e-3)
            worst = max(worst, abs(p.energy() - e0))
        drift[p.compiled is not None] = worst / e0
    # measured: 5.7e-14 (planar-2dof), 6.1e-14 (panda) of the energy, both paths alike
    assert drift[True] < 1.5e-13, drift
    assert drift[True] <= 2.0 * drift[False] + 1e-14, drift


def _prismatic():
    return assemble([JointModule("x", prismatic=True, lower=-5, upper=5), LinkModule(0.0, 1.0),
                     JointModule("z"), LinkModule(0.5, 1.0)], gravity=(0, -9.81, 0))


def _replaced_phi():
    """Paper B's plane whose φ was replaced after it declared its closed form: no longer
    the form the kernel evaluates."""
    from forcelab.environments import config_a_plane
    env = config_a_plane(1.0, 1.0, 1.0)
    env.phi_fn = lambda q: np.array([np.cos(q[0]) + np.cos(q[0] + q[1]) - 1.1])
    return env


UNSUPPORTED = {
    "subclassed drive": (lambda r: {"transmission": type("MyDrive", (HarmonicDrive,), {})()},
                         "MyDrive"),
    "constraint": (lambda r: {"environment": HolonomicConstraint(
        lambda q: np.array([q[1] - 0.9]), lambda q: np.array([[0.0, 1.0]]))},
                   "constraint without a closed form"),
    "constraint's function replaced": (lambda r: {"environment": _replaced_phi()},
                                       "constraint without a closed form"),
    "subclassed constraint": (lambda r: {"environment": type(
        "MyConstraint", (HolonomicConstraint,), {})(
        lambda q: np.array([q[1] - 0.9]), lambda q: np.array([[0.0, 1.0]])).declare_closed_form(
        "zhou-config-b-cylinder", (1.0, 1.0, 1.5))}, "MyConstraint"),
    "other disturbance": (lambda r: {"disturbance": lambda t, nq: np.full(nq, 0.1)},
                          "disturbance torque function"),
    "subclassed disturbance": (lambda r: {"disturbance": type(
        "MyDisturbance", (SinusoidalDisturbance,), {})(amplitude=1.0)}, "MyDisturbance"),
    "subclassed human": (lambda r: {"environment": type("MyHuman", (HumanArm,), {})(
        lambda t: (np.zeros(2), np.zeros(2)), 300.0, 10.0)}, "MyHuman"),
    "subclassed wall": (lambda r: {"environment": type("MyWall", (SpringWall,), {})(
        [1.0, 0.0], 5.0, 1e3)}, "MyWall"),
    "prismatic": (None, "not revolute"),
    "off": (lambda r: {"compiled": False}, "compiled=False"),
}


@pytest.mark.parametrize("feature", sorted(UNSUPPORTED))
def test_each_unsupported_feature_takes_the_pinocchio_path(arms, feature, monkeypatch):
    build, reason = UNSUPPORTED[feature]
    r = _prismatic() if build is None else arms["planar-2dof"]
    kw = {} if build is None else build(r)
    plant = ModelPlant(r, **kw)
    assert plant.compiled is None and reason in plant.compiled_reason, plant.compiled_reason
    calls = []
    rk4 = ModelPlant._rk4
    monkeypatch.setattr(plant, "_rk4", lambda *a: calls.append(1) or rk4(*a))
    q0 = np.array([0.1, 0.9])
    plant.reset(q0)
    plant.step(plant.robot.gravity(plant.q), 1e-3)
    assert calls == [1]


def test_a_closed_form_constraint_on_another_arm_is_not_the_kernels(arms):
    from forcelab.environments import config_a_plane
    from forcelab.plants.serial_chain import unsupported
    r = arms["reconfigurable-3dof"]
    why = unsupported(r, config_a_plane(), HarmonicDrive(), None, True)
    assert why is not None and "3 joints" in why
    assert unsupported(arms["config-b"], config_a_plane(), HarmonicDrive(), None, True) is None


def test_the_supported_plant_takes_the_kernel_and_a_step_near_a_limit_pinocchio(arms,
                                                                                 monkeypatch):
    r = arms["exoskeleton-2dof"]                 # it declares position limits
    plant = ModelPlant(r, FreeSpace())
    assert plant.compiled is not None and plant.compiled_reason is None
    calls = []
    rk4 = ModelPlant._rk4
    monkeypatch.setattr(plant, "_rk4", lambda f, *a: calls.append(f.__name__) or rk4(f, *a))
    mid = 0.5 * (r.limits.lower + r.limits.upper)
    plant.reset(mid)
    plant.step(r.gravity(mid), 1e-3)
    assert calls == []                           # the kernel
    near = mid.copy()
    near[0] = r.limits.upper[0] - 1e-3
    plant.reset(near)
    plant.step(r.gravity(near), 1e-3)
    assert calls == ["_wall_derivative_stops"]   # the stops' Pinocchio path


@pytest.mark.parametrize("kw", [{"disturbance": SinusoidalDisturbance(amplitude=1.0)},
                                {"environment": HumanArm(lambda t: (np.zeros(2), np.zeros(2)),
                                                         300.0, 10.0)}],
                         ids=["sinusoidal-disturbance", "human"])
def test_paper_d_features_take_the_kernel(arms, kw, monkeypatch):
    plant = ModelPlant(arms["planar-2dof"], **kw)
    assert plant.compiled is not None and plant.compiled_reason is None
    monkeypatch.setattr(plant, "_rk4", lambda *a: pytest.fail("took the Pinocchio path"))
    plant.reset([0.1, 0.9])
    plant.step(plant.robot.gravity(plant.q), 1e-3, 4)


def test_a_command_of_the_wrong_length_is_refused(arms):
    plant = ModelPlant(arms["planar-2dof"])
    plant.reset([0.3, 1.2])
    with pytest.raises(ValueError, match=r"command u must have shape \(2,\)"):
        plant.step(np.zeros(3), 1e-3)
    plant.step([0.0, 0.0], 1e-3)                 # a list is taken as the array it spells


def test_compiled_must_be_a_bool(arms):
    with pytest.raises(ValueError, match="compiled must be True or False"):
        ModelPlant(arms["planar-2dof"], compiled="yes")


# ---------------------------------------------------------------- Paper B's plant
def _drive_pair(r, env, **kw):
    """The same plant with a harmonic drive per joint, compiled and on Pinocchio."""
    return pair(r, env, transmission=HarmonicDrive(), **kw)


def close_blocks(a, b, n, tol=TOL):
    """:func:`close` on each block of ``n`` (``q, v, θ_m, ω_m`` or their rates), each to its
    own scale: the motor's rates (~1e4) do not hide an error in the links'."""
    return all(close(a[i: i + n], b[i: i + n], tol) for i in range(0, len(b), n))


def _step_both(a, b, y, u, nq):
    """20 steps of 2 RK4 substeps of both plants from ``y`` under ``u``: the same clock, the
    states within 1e-11 of each block's scale."""
    for p in (a, b):
        p.y = y.copy()
    for _ in range(20):
        a.step(u, 1e-3, 2)
        b.step(u, 1e-3, 2)
    assert a.t == b.t
    assert close_blocks(a.y, b.y, nq, 1e-11), np.abs(a.y - b.y)


def _drive_state(p, rng):
    """A state off the drive's equilibrium: torsion and motor speeds perturbed, so that
    Eq. (14)'s spring, Eq. (12)'s term and the torsion damping all act."""
    n = p.nq
    y = p.y.copy()
    y[2 * n: 3 * n] += p.transmission.ratio * rng.uniform(-2e-3, 2e-3, n)
    y[3 * n:] += rng.uniform(-20.0, 20.0, n)
    return y


@pytest.mark.parametrize("name", ["planar-2dof", "config-b", "panda"])
@pytest.mark.parametrize("case", ["free", "wall", "wall-friction"])
def test_the_harmonic_drive_in_the_kernel_equals_pinocchio(arms, name, case):
    """Paper B's drive (zhou-dong-li-nonfragile-hinf-torque-sensorless.txt, Eqs. 12-14: the
    flexspline torque from torsion, the wave-generator term, the torsion damping, the motor
    equation) on free motion and a wall, with joint friction on the frictional wall.
    Measured (each block of q, v, θ_m, ω_m to its own scale): derivative 2.9e-16, 20 steps
    3.4e-15, observation 3.6e-16."""
    r = arms[name]
    rng = np.random.default_rng(3)
    q, v = start(r, rng)
    env = {"free": lambda: FreeSpace(), "wall": lambda: wall_through(r, q),
           "wall-friction": lambda: wall_through(r, q, friction=0.4)}[case]()
    kw = {"friction": JointFriction(0.3, 0.8, 0.05)} if case == "wall-friction" else {}
    a, b = _drive_pair(r, env, **kw)
    u = r.gravity(q) + rng.uniform(-2, 2, r.nq)
    for p in (a, b):
        p.reset(q, v, tau0=u)
    y = _drive_state(a, rng)
    for t in (0.0, 0.0007):
        da, db = a.compiled.derivative(t, y, u), b.derivative(t, y, u)
        assert close_blocks(da, db, r.nq), np.abs(da - db)
    assert np.ptp(b.transmission.link_torque(y[:r.nq], y[r.nq:2 * r.nq], y[2 * r.nq:], u)
                  - u) > 1.0                  # the drive's torque is not the command
    _step_both(a, b, y, u, r.nq)
    u = u + 1.0
    ta, tb = a.observe(u), b.observe(u)
    for key in ("x", "xd", "f_contact", "tau_joint", "aux", "quat"):
        assert close(getattr(ta, key), getattr(tb, key), 1e-11), key


def _zhou(config, **kw):
    """Paper B's arm of configuration a or b, its constraint and a start on it."""
    from forcelab.environments import config_a_plane, config_b_cylinder
    if config == "a":
        r, env = robots.get("config-a"), config_a_plane(1.0, 1.0, 1.0, **kw)
        q = np.array([1.0, np.arccos(1.0 - np.cos(1.0)) - 1.0])    # x = cos q1 + cos q12 = 1
    else:
        r, env = robots.get("config-b"), config_b_cylinder(1.0, 1.0, 1.5, **kw)
        q = np.array([1.0, np.pi / 3])
    assert abs(env.phi(q)[0]) < 1e-12
    return r, env, q


@pytest.mark.parametrize("config", ["a", "b"])
@pytest.mark.parametrize("case", ["drive", "drive-friction", "rigid"])
def test_the_rigid_constraint_in_the_kernel_equals_pinocchio(config, case):
    """Paper B's constraints (Eq. 69 and §5) solved in the kernel as ModelPlant._accel solves
    them (M, C v + G, the KKT system with Baumgarte's terms), with and without the drive;
    observe's multiplier under a new command. Measured (per block, to its scale): derivative
    1.4e-15, 20 steps 2.2e-16, observation (λ included) 4.0e-16."""
    r, env, q = _zhou(config)
    kw = {"friction": JointFriction(0.02, 0.05, 0.01)} if case == "drive-friction" else {}
    if case != "rigid":
        kw["transmission"] = HarmonicDrive()
    a, b = pair(r, env, **kw)
    rng = np.random.default_rng(4)
    u = r.gravity(q) + rng.uniform(-5, 5, r.nq)
    for p in (a, b):
        p.reset(q, [0.4, -0.3], tau0=u)
    y = _drive_state(a, rng) if case != "rigid" else a.y.copy()
    y[: r.nq] += 1e-3                          # off the surface: Baumgarte's φ term acts
    for t in (0.0, 0.5):
        da, db = a.compiled.derivative(t, y, u), b.derivative(t, y, u)
        assert close_blocks(da, db, r.nq), np.abs(da - db)
    _step_both(a, b, y, u, r.nq)
    ta, tb = a.observe(u + 3.0), b.observe(u + 3.0)
    for key in ("x", "xd", "f_contact", "tau_joint", "aux"):
        assert close(getattr(ta, key), getattr(tb, key), 1e-11), key
    assert ta.f_contact.shape == (1,) and abs(tb.f_contact[0]) > 0.1
    assert not close(a.observe(u).f_contact, ta.f_contact, 1e-3)   # λ follows the command


def test_a_constraint_multiplier_beyond_a_stop_takes_the_pinocchio_path():
    """observe's λ includes the joint stops' torque where a joint is beyond its limit (the
    Pinocchio path's _accel with the stops); the kernel has no stops, so that observation
    is not its."""
    r, env, q = _zhou("b")
    a, b = pair(r, env, transmission=HarmonicDrive())
    beyond = np.array([1.0, r.limits.upper[1] + 0.02])
    for p in (a, b):
        p.reset(q)
        p.stops.size(5e-4, q)
        p.y = np.concatenate([beyond, [0.0, 0.5], a.y[4:]])
    u = np.array([1.0, -2.0])
    ta, tb = a.observe(u), b.observe(u)
    assert close(ta.f_contact, tb.f_contact, 1e-12)
    kernel = a.compiled.observe(a.t, a.y, u)[2]
    assert not close(kernel, tb.f_contact, 1e-3)    # the stop's torque moved λ


def test_a_singular_constraint_raises_as_on_pinocchio():
    """config-b's cylinder at q2 = 0: ``J_φ = 0``, the KKT matrix is singular; both paths
    raise numpy's LinAlgError."""
    r, env, q = _zhou("b")
    a, b = pair(r, env, transmission=HarmonicDrive())
    for p in (a, b):
        p.reset(q)
    y = a.y.copy()
    y[1] = 0.0
    with pytest.raises(np.linalg.LinAlgError):
        b.derivative(0.0, y, np.zeros(2))
    with pytest.raises(np.linalg.LinAlgError, match="Singular matrix"):
        a.compiled.derivative(0.0, y, np.zeros(2))
    a.y = y
    with pytest.raises(np.linalg.LinAlgError, match="Singular matrix"):
        a.step(np.zeros(2), 1e-3)


def test_zhou_config_a_run_compiled_equals_pinocchio():
    """A whole 1 s zhou/config-a run (the drive, the plane, Paper B's controller and
    estimator in the loop, 1,001 ticks of 2 substeps): every logged signal compiled vs the
    Pinocchio path (``plant.compiled = None``). Measured: 4.1e-13 of each signal's scale
    (f_contact), every signal within 1e-9."""
    from forcelab.scenarios import catalog
    runs = {}
    for compiled in (True, False):
        s = catalog.build("zhou/config-a", {"sim.duration": 1.0})
        assert s.plant.compiled is not None, s.plant.compiled_reason
        if not compiled:
            s.plant.compiled = None
        runs[compiled] = s.simulate()
    a, b = runs[True].signals, runs[False].signals
    assert sorted(a) == sorted(b) and len(b["t"]) == 1001
    for key, ref in b.items():           # NaN where a signal is not defined (x_des)
        got, ref = np.asarray(a[key], float), np.asarray(ref, float)
        assert np.array_equal(np.isnan(got), np.isnan(ref)), key
        assert close(np.nan_to_num(got), np.nan_to_num(ref), 1e-9), key
    assert np.ptp(b["f_contact"]) > 1.0
