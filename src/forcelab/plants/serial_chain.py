"""The model plant's step as compiled code: a revolute serial chain, free, on a spring wall,
held by a human or by Paper B's rigid constraints, with rigid joints or Paper B's drive.

:class:`~forcelab.plants.ModelPlant` integrates ``M(q) a + C(q, v) v + G(q) = u − Jᵀ f`` in
RK4 substeps; on the Pinocchio path each RK4 stage is four Python calls into Pinocchio and
numpy (frame Jacobian, the wall's force, ``Jᵀ f``, ``aba``, 9–11 µs a stage on the 2-link arm).
Here the same equations are numba kernels over the arm's parameters, read once from the
Pinocchio model (:func:`chain_parameters`): the joint placements, axes and link inertias,
the end-effector frame, the task rows and gravity. The kernels are

- :func:`_kinematics`: the end-effector position in the task frame ``x = R_TW (p_WE − p_WT)``
  and its translational Jacobian ``J`` (Pinocchio's ``LOCAL_WORLD_ALIGNED`` rows);
- :func:`_aba`: Featherstone's articulated-body algorithm in the joints' local frames
  (R. Featherstone, *Rigid Body Dynamics Algorithms*, 2008, Table 7.1; the algorithm
  ``pin.aba`` runs), ``a = M⁻¹ (τ − C v − G)``;
- :func:`_wall_force`: :class:`~forcelab.environments.SpringWall`'s law, ``f = max(0, K_e δ +
  D δ̇) n`` while ``δ = nᵀx − offset > 0``, its stiffness schedule, and the regularised
  Coulomb friction ``μ N v_t / max(‖v_t‖, v_s)`` where ``μ > 0``
  (:func:`~forcelab.environments.wall.coulomb`);
- joint friction ``τ_f = b v + f_c tanh(v / v_s)`` (:class:`~forcelab.plants.JointFriction`);
- Paper B's harmonic drive (:func:`_link_torque`, `zhou-dong-li-nonfragile-hinf-torque-sensorless.txt`,
  Eqs. 12–14): the flexspline torque from torsion with the wave-generator term and the
  ``_TAN_CAP`` clip, the torsion damping, and the motor equation for the drive's states
  ``θ_m, ω_m`` (:func:`drive_parameters`, :class:`~forcelab.transmissions.HarmonicDrive`);
- Paper B's rigid constraints (:func:`_constrained`, Eq. 69 and §5): the KKT system of
  :meth:`~forcelab.environments.HolonomicConstraint.solve` with ``M(q)`` and ``C v + G`` by
  the recursive Newton–Euler algorithm (:func:`_rnea`), the closed forms' ``φ``, ``J_φ``,
  ``J̇_φ v`` (:func:`_constraint_rows`) and Gaussian elimination with partial pivoting, as
  LAPACK's ``dgesv`` (:func:`_solve`);
- :func:`_rk4`: ``substeps`` classical RK4 steps with the command held, the same stage
  arithmetic, in the same order, as ``ModelPlant._rk4``.

The results equal the Pinocchio path's to rounding (a different order of the same sums:
~1e-15 relative; ``tests/test_compiled_plant.py`` checks 1e-12 on the catalog's arms, the
Panda and the UR5; Paper B's plant, drive and constraints, to ~1e-15, and a whole 1 s
zhou/config-a run to 4e-13 of each signal's scale). What the kernels cover is stated by
:func:`unsupported` (revolute joints in a chain, with their armature, rigid joints or a harmonic
drive, no disturbance or a sinusoidal one, free space, a
:class:`~forcelab.environments.SpringWall`, a :class:`~forcelab.environments.HumanArm` or
one of Paper B's constraints); the plant takes its Pinocchio path for anything else, and for
a step near a joint limit (the joint stops).

Paper B's plant (``zhou/*``: the drive on both joints, the arm held on the plane of
configuration a or the cylinder of b, 2 RK4 substeps a 1 ms tick) took about 1,000 µs a
plant step on the Pinocchio path (≈ 64× ``mj_step``), the KKT solve's Python calls
(``crba``, ``nonLinearEffects``, the constraint's closures, ``np.linalg.solve``) at every
stage; in the kernel zhou/config-a's step is 22 µs (≈ 1.3× ``mj_step``) and
zhou/config-a-hybrid's (1 substep) 307 → 10.5 µs (``forcelab bench``, medians of three
alternated runs on the 2-core VM; ``docs/performance.md``, "Paper B's plant in the kernel").

Paper D's plant (``huang-li-yang-admittance-exoskeleton.txt``, §IV: the exoskeleton held by a
subject, ``f_dis`` on the joints, 40 RK4 substeps a 25 Hz tick): the disturbance
``d(t) = A sin(ω t + φ)`` is a closed form in :func:`_derivative`; the human's law
``F = K_h(t) (x − x_h(t)) + D_h (ẋ − ẋ_h(t))`` (:meth:`HumanArm.force`) has a side that
depends on time only. Its Python objects (the stiffness schedule, the intention's joint
signals) are evaluated at the tick's ``2 substeps + 1`` stage times (:func:`stage_times`,
:func:`human_rows`: exact, not re-implemented) and passed in as rows; a
:class:`~forcelab.environments.human.JointSpaceIntention`'s hand path ``fk(q_h)``,
``J(q_h) q̇_h`` is mapped in compiled code on its own arm (:func:`_intention_rows`).

``cache=True``: numba compiles once per machine and environment (about 10 s on the 2-core
development machine; Paper B's signatures, the drive and the constraint, 26 s more: 17 s the
step's, 9 s ``observe``'s, from a fresh ``NUMBA_CACHE_DIR`` under load) and loads the cached
machine code afterwards (0.3 s; ``docs/performance.md``).
This module imports numba; :class:`~forcelab.plants.ModelPlant` imports it when the first
plant is built, not when forcelab is.
"""

from __future__ import annotations

import numba
import numpy as np

from forcelab.environments.base import FreeSpace
from forcelab.environments.constraint import HolonomicConstraint
from forcelab.environments.human import HumanArm, JointSpaceIntention
from forcelab.environments.wall import SpringWall
from forcelab.environments.zhou_constraints import CONFIG_A_PLANE, CONFIG_B_CYLINDER
from forcelab.plants.friction import SinusoidalDisturbance
from forcelab.transmissions.harmonic_drive import _TAN_CAP, HarmonicDrive
from forcelab.transmissions.rigid import RigidTransmission

#: The packed chain's header: ``n, k (task rows), ee joint (0-based), gx, gy, gz``, and the
#: joint friction ``τ_f = b v + f_c tanh(v / v_s)``: ``b, f_c, v_s`` (0, 0, 1 without).
_HEAD = 9
#: Per joint: placement rotation (9, row-major), translation (3), axis (3), spatial inertia
#: (36, row-major, ``[linear; angular]`` ordering as Pinocchio's), armature (1: the drive's
#: reflected rotor inertia, added to ``M``'s diagonal as Pinocchio's ``crba``, ``rnea`` and
#: ``aba`` add it).
_JOINT = 52
_ALIGNED = {"JointModelRX": (1.0, 0.0, 0.0), "JointModelRY": (0.0, 1.0, 0.0),
            "JointModelRZ": (0.0, 0.0, 1.0)}


def _revolute_axis(joint):
    """The unit axis of a revolute joint model in its own frame, else ``None``."""
    name = joint.shortname()
    if name in _ALIGNED:
        return np.array(_ALIGNED[name])
    if name == "JointModelRevoluteUnaligned":
        return np.array(joint.extract().axis, float)
    return None


def unsupported(robot, environment, transmission, disturbance, constraint: bool):
    """Why the compiled step does not cover this plant (a short phrase), else ``None``.

    Covered: a revolute serial chain (armature included, end effector on a moving joint), rigid
    joints or a :class:`~forcelab.transmissions.HarmonicDrive` per joint (Paper B's drive),
    with or without joint friction; free space, a :class:`SpringWall`, a
    :class:`~forcelab.environments.HumanArm` (Paper D's subject: its time-only side, the
    intention and stiffness schedule, is evaluated by its own Python objects at the RK4
    stage times and passed in, :func:`human_rows`) or a rigid constraint whose functions
    are a closed form the kernel has (Paper B's two surfaces,
    :mod:`forcelab.environments.zhou_constraints`,
    :meth:`~forcelab.environments.HolonomicConstraint.closed_form_of`); no disturbance or a
    :class:`~forcelab.plants.friction.SinusoidalDisturbance` (Paper D's ``f_dis``, a closed
    form of ``t``). Not covered (the Pinocchio path): another transmission, a constraint
    without such a closed form, any other disturbance or environment (subclasses included:
    their law may differ)."""
    m = robot.model
    if type(transmission) not in (RigidTransmission, HarmonicDrive):
        return f"the transmission {type(transmission).__name__}"
    if constraint:
        if type(environment) is not HolonomicConstraint:
            return f"the rigid constraint {type(environment).__name__}"
        form = environment.closed_form_of()
        if form is None or form[0] not in _FORMS:
            return "a rigid constraint without a closed form the kernel has"
    elif type(environment) not in (FreeSpace, SpringWall, HumanArm):
        return f"the environment {type(environment).__name__}"
    if disturbance is not None and type(disturbance) is not SinusoidalDisturbance:
        return f"the disturbance torque {type(disturbance).__name__}"
    if m.nq != m.nv:
        return "a joint whose configuration is not its velocity"
    for i in range(1, m.njoints):
        if m.parents[i] != i - 1:
            return "a branched kinematic tree"
        if _revolute_axis(m.joints[i]) is None:
            return f"joint {m.names[i]!r} ({m.joints[i].shortname()}), not revolute"
    if m.frames[robot.ee_id].parentJoint == 0:
        return "an end effector fixed to the base"
    if constraint and m.nv != 2:
        return f"the constraint {form[0]} on an arm of {m.nv} joints (its law has 2)"
    return None


def chain_parameters(robot, friction=None) -> np.ndarray:
    """The arm packed into one float vector, the kernels' only description of it: header
    ``(n, k, ee joint, g, b, f_c, v_s)`` (``friction``: a
    :class:`~forcelab.plants.JointFriction` or ``None``), per joint its placement in the parent, axis and spatial inertia,
    then the end-effector frame's placement in its joint, ``R_TW`` (k, 3) and ``p_WT``."""
    m = robot.model
    n, k = m.nv, robot.task_dim
    frame = m.frames[robot.ee_id]
    b, fc, vs = ((friction.viscous, friction.coulomb, friction.smoothing) if friction is not None
                 else (0.0, 0.0, 1.0))
    out = [np.array([n, k, frame.parentJoint - 1, *np.asarray(m.gravity.linear, float), b, fc,
                     vs])]
    for i in range(1, m.njoints):
        P = m.jointPlacements[i]
        out += [np.asarray(P.rotation, float).ravel(), np.asarray(P.translation, float),
                _revolute_axis(m.joints[i]), np.asarray(m.inertias[i].matrix(), float).ravel(),
                np.asarray(m.armature, float)[m.joints[i].idx_v:m.joints[i].idx_v + 1]]
    out += [np.asarray(frame.placement.rotation, float).ravel(),
            np.asarray(frame.placement.translation, float), robot.R_TW.ravel(), robot.p_WT]
    return np.ascontiguousarray(np.concatenate(out), dtype=float)


def environment_parameters(environment, k: int) -> np.ndarray:
    """The environment packed for :func:`_wall_force`: ``kind`` (0 free space, 1 wall),
    stiffness, damping, μ, v_s, the number of stiffness steps ``s``, ``normal`` (k), then the
    ``s`` step times and the ``s`` stiffnesses. The offset is passed at each step (a wall
    retracts, the ``contact_loss`` fault). A :class:`HumanArm`: ``kind`` 2 and its damping
    ``D_h`` (its time-dependent side comes in the rows of :func:`human_rows`). A rigid
    constraint with a closed form: ``kind`` 3, the Baumgarte ``α``, ``β²`` (as
    :meth:`HolonomicConstraint.solve` forms it), the form's number (:data:`_FORMS`), the
    rows ``m`` and the form's parameters (:func:`_constraint_rows`)."""
    if isinstance(environment, HolonomicConstraint):
        form, params = environment.closed_form_of()
        head = [3.0, environment.alpha, environment.beta**2, _FORMS[form], 1.0, *params]
        return np.concatenate([np.array(head, float), np.zeros(max(0, 6 + k - len(head)))])
    if isinstance(environment, HumanArm):
        return np.concatenate([[2.0, environment.damping], np.zeros(4 + k)])
    if isinstance(environment, SpringWall):
        steps = environment.stiffness_steps
        return np.array([1.0, environment.stiffness, environment.damping,
                         environment.friction, environment.slip_velocity, len(steps),
                         *environment.normal, *[s[0] for s in steps], *[s[1] for s in steps]],
                        dtype=float)
    return np.concatenate([np.zeros(6), np.zeros(k)])


#: The constraints' closed forms the kernel has, by :meth:`declare_closed_form` name
#: (:func:`_constraint_rows`): Paper B's plane of configuration a, cylinder of b.
_FORMS = {CONFIG_A_PLANE: 1.0, CONFIG_B_CYLINDER: 2.0}


def drive_parameters(transmission) -> np.ndarray:
    """The transmission packed for :func:`_link_torque`: ``kind`` (0 rigid, 1 harmonic
    drive), then the drive's ``δ, a_f, L_fo, a_g, L_go, J_m, b_m, d_f`` and the clip
    ``_TAN_CAP`` of Eq. (14)'s argument (:class:`HarmonicDrive`)."""
    if isinstance(transmission, HarmonicDrive):
        d = transmission
        return np.array([1.0, d.ratio, d.a_f, d.L_fo, d.a_g, d.L_go, d.Jm, d.bm, d.df,
                         _TAN_CAP], float)
    return np.zeros(10)


def disturbance_parameters(disturbance) -> np.ndarray:
    """``(amplitude, ω, phase)`` of a :class:`SinusoidalDisturbance` (zeros: none)."""
    if disturbance is None:
        return np.zeros(3)
    return np.array([disturbance.amplitude, disturbance.omega, disturbance.phase], float)


def stage_times(t: float, h: float, substeps: int) -> list:
    """The ``2 substeps + 1`` distinct times at which :func:`_rk4` evaluates the derivative,
    formed by the same float operations (``t``, ``t + 0.5 h``, ``t + h``, then ``t += h``):
    row ``2 i`` is substep ``i``'s start, ``2 i + 1`` its middle (stages 2 and 3)."""
    out = []
    for _ in range(substeps):
        out += [t, t + 0.5 * h]
        t += h
    out.append(t)
    return out


def intention_chain(human, k: int):
    """The packed arm (:func:`chain_parameters`) of a :class:`HumanArm`'s
    :class:`~forcelab.environments.human.JointSpaceIntention` where the kernels cover that
    arm (its own copy of the robot, Paper D's case), else ``None``: then
    :func:`human_rows` maps the intended joints through the kinematics in compiled code,
    ``x_h = fk(q_h)``, ``ẋ_h = J(q_h) q̇_h`` (to rounding, as the plant's own kinematics)."""
    intention = human.intention
    if type(intention) is not JointSpaceIntention or intention.robot.task_dim != k:
        return None
    if unsupported(intention.robot, FreeSpace(), RigidTransmission(), None, False) is not None:
        return None
    return chain_parameters(intention.robot)


def human_rows(human, times, chain=None, scratch=None) -> np.ndarray:
    """``(len(times), 1 + 2k)``: ``K_h(t), x_h(t), ẋ_h(t)`` of a :class:`HumanArm` at each
    time, evaluated by its own objects (``human.stiffness``, ``human.intention``: exact, the
    signals are not re-implemented). The human's side depends on ``t`` only, which is what
    lets it be formed before the kernel runs the tick's RK4. With ``chain``
    (:func:`intention_chain`) the intention's joint signals are evaluated here (its
    ``joints(t)``, each signal at every time at once: :meth:`Signal.sample`, bit for bit its
    ``value`` and ``d1``) and mapped to the hand by :func:`_intention_rows` (``scratch``: of
    :func:`scratch_size` for that arm)."""
    if chain is not None:     # JointSpaceIntention.joints(t) at every time, signal by signal
        signals, times = human.intention.signals, np.asarray(times, float)
        n = len(signals)
        rows = np.empty((len(times), 1 + 2 * n))
        rows[:, 0] = human.stiffness.sample(times)[0]
        for i, sig in enumerate(signals):
            rows[:, 1 + i], rows[:, 1 + n + i] = sig.sample(times)
        return _intention_rows(chain, rows, scratch)
    rows = []
    for t in times:
        x_h, xd_h = human.intention(t)
        rows.append(np.concatenate([[human.stiffness.value(t)], x_h, xd_h]))
    return np.ascontiguousarray(rows, dtype=float)


_jit = numba.njit(cache=True, nogil=True)

#: The sources this module's kernels compile in (their digests): numba's cache sees only
#: this file's own stamp, so a change there must change this file too
#: (``tests/test_architecture.py`` checks them; the failure gives the new values).
KERNEL_SOURCES = {
    "forcelab.transmissions.harmonic_drive": "06fcab739c0d",
}

@_jit
def _rot(axis, q, R):
    """Rodrigues: ``R = cos q I + sin q [a]× + (1 − cos q) a aᵀ`` (Pinocchio's revolute)."""
    c, s = np.cos(q), np.sin(q)
    t = 1.0 - c
    x, y, z = axis[0], axis[1], axis[2]
    R[0, 0] = c + t * x * x
    R[0, 1] = t * x * y - s * z
    R[0, 2] = t * x * z + s * y
    R[1, 0] = t * x * y + s * z
    R[1, 1] = c + t * y * y
    R[1, 2] = t * y * z - s * x
    R[2, 0] = t * x * z - s * y
    R[2, 1] = t * y * z + s * x
    R[2, 2] = c + t * z * z

@_jit
def _local(P, q, R, p, Rq):
    """Each joint's placement in its parent at ``q``: ``R[i], p[i]`` (child → parent)."""
    n = int(P[0])
    for i in range(n):
        o = _HEAD + i * _JOINT
        Rj = P[o: o + 9].reshape(3, 3)
        _rot(P[o + 12: o + 15], q[i], Rq)
        for a in range(3):
            for b in range(3):
                R[i, a, b] = Rj[a, 0] * Rq[0, b] + Rj[a, 1] * Rq[1, b] + Rj[a, 2] * Rq[2, b]
            p[i, a] = P[o + 9 + a]

@_jit
def _kinematics(P, R, p, x, J, oR, op, Jw, pe):
    """``x`` (k,) and ``J`` (k, n): the end effector's task position and translational
    Jacobian (world-aligned, then rotated by ``R_TW``), from the joints' placements ``R, p``
    (:func:`_local`); ``oR, op, Jw, pe``: scratch."""
    n, k, ee = int(P[0]), int(P[1]), int(P[2])
    for i in range(n):
        for a in range(3):
            if i == 0:
                op[i, a] = p[i, a]
                for b in range(3):
                    oR[i, a, b] = R[i, a, b]
            else:
                op[i, a] = (oR[i - 1, a, 0] * p[i, 0] + oR[i - 1, a, 1] * p[i, 1]
                            + oR[i - 1, a, 2] * p[i, 2]) + op[i - 1, a]
                for b in range(3):
                    oR[i, a, b] = (oR[i - 1, a, 0] * R[i, 0, b] + oR[i - 1, a, 1] * R[i, 1, b]
                                   + oR[i - 1, a, 2] * R[i, 2, b])
    o = _HEAD + n * _JOINT
    pf = P[o + 9: o + 12]
    for a in range(3):
        pe[a] = (oR[ee, a, 0] * pf[0] + oR[ee, a, 1] * pf[1] + oR[ee, a, 2] * pf[2]) + op[ee, a]
    RT = P[o + 12: o + 12 + 3 * k].reshape(k, 3)
    pT = P[o + 12 + 3 * k: o + 15 + 3 * k]
    for a in range(3):
        for j in range(n):
            Jw[a, j] = 0.0
    for j in range(ee + 1):
        oj = _HEAD + j * _JOINT
        ax = P[oj + 12: oj + 15]
        w0 = oR[j, 0, 0] * ax[0] + oR[j, 0, 1] * ax[1] + oR[j, 0, 2] * ax[2]
        w1 = oR[j, 1, 0] * ax[0] + oR[j, 1, 1] * ax[1] + oR[j, 1, 2] * ax[2]
        w2 = oR[j, 2, 0] * ax[0] + oR[j, 2, 1] * ax[1] + oR[j, 2, 2] * ax[2]
        r0, r1, r2 = pe[0] - op[j, 0], pe[1] - op[j, 1], pe[2] - op[j, 2]
        Jw[0, j] = w1 * r2 - w2 * r1
        Jw[1, j] = w2 * r0 - w0 * r2
        Jw[2, j] = w0 * r1 - w1 * r0
    for r in range(k):
        x[r] = (RT[r, 0] * (pe[0] - pT[0]) + RT[r, 1] * (pe[1] - pT[1])
                + RT[r, 2] * (pe[2] - pT[2]))
        for j in range(n):
            J[r, j] = RT[r, 0] * Jw[0, j] + RT[r, 1] * Jw[1, j] + RT[r, 2] * Jw[2, j]

@_jit
def _act_inv(R, p, m, out):
    """A motion ``m = (v, ω)`` of the parent frame expressed in the child's:
    ``(Rᵀ (v − p × ω), Rᵀ ω)``."""
    w0, w1, w2 = m[3], m[4], m[5]
    l0 = m[0] - (p[1] * w2 - p[2] * w1)
    l1 = m[1] - (p[2] * w0 - p[0] * w2)
    l2 = m[2] - (p[0] * w1 - p[1] * w0)
    for a in range(3):
        out[a] = R[0, a] * l0 + R[1, a] * l1 + R[2, a] * l2
        out[3 + a] = R[0, a] * w0 + R[1, a] * w1 + R[2, a] * w2

@_jit
def _joint_velocity(R, p, V, i, ax, wq, tmp):
    """``V[i] = X_i V[i−1] + S_i q̇_i`` (zero velocity before the first joint): the motion
    recursion's step, which ABA and RNEA share; ``tmp``: scratch (6,)."""
    if i > 0:
        _act_inv(R[i], p[i], V[i - 1], tmp)
        for a in range(6):
            V[i, a] = tmp[a]
    else:
        for a in range(6):
            V[i, a] = 0.0
    V[i, 3] += ax[0] * wq
    V[i, 4] += ax[1] * wq
    V[i, 5] += ax[2] * wq

@_jit
def _aba(P, R, p, v, tau, qdd, W):
    """``qdd = M⁻¹ (τ − C v − G)``: the articulated-body algorithm (Featherstone 2008,
    Table 7.1) in each joint's frame, spatial vectors ``[linear; angular]``, from the joints'
    placements ``R, p`` (:func:`_local`); ``W``: scratch, ``62 n + 132`` floats."""
    n = int(P[0])
    V = W[0: 6 * n].reshape(n, 6)
    C = W[6 * n: 12 * n].reshape(n, 6)
    IA = W[12 * n: 48 * n].reshape(n, 6, 6)
    PA = W[48 * n: 54 * n].reshape(n, 6)
    U = W[54 * n: 60 * n].reshape(n, 6)
    D = W[60 * n: 61 * n]
    uu = W[61 * n: 62 * n]
    o = 62 * n
    tmp = W[o: o + 6]
    h = W[o + 6: o + 12]
    Ia = W[o + 12: o + 48].reshape(6, 6)
    pa = W[o + 48: o + 54]
    X = W[o + 54: o + 90].reshape(6, 6)
    XI = W[o + 90: o + 126].reshape(6, 6)
    A = W[o + 126: o + 132]
    for a in range(6):
        for b in range(6):
            X[a, b] = 0.0
    for i in range(n):
        o = _HEAD + i * _JOINT
        ax = P[o + 12: o + 15]
        I = P[o + 15: o + 51].reshape(6, 6)
        _joint_velocity(R, p, V, i, ax, v[i], tmp)
        wq = v[i]
        # c = v × (S q̇): S q̇ = (0, a q̇)
        s0, s1, s2 = ax[0] * wq, ax[1] * wq, ax[2] * wq
        vl0, vl1, vl2, w0, w1, w2 = V[i, 0], V[i, 1], V[i, 2], V[i, 3], V[i, 4], V[i, 5]
        C[i, 0] = vl1 * s2 - vl2 * s1
        C[i, 1] = vl2 * s0 - vl0 * s2
        C[i, 2] = vl0 * s1 - vl1 * s0
        C[i, 3] = w1 * s2 - w2 * s1
        C[i, 4] = w2 * s0 - w0 * s2
        C[i, 5] = w0 * s1 - w1 * s0
        for a in range(6):
            acc = 0.0
            for b in range(6):
                IA[i, a, b] = I[a, b]
                acc += I[a, b] * V[i, b]
            h[a] = acc
        # p = v ×* (I v): (ω × h_lin, ω × h_ang + v × h_lin)
        PA[i, 0] = w1 * h[2] - w2 * h[1]
        PA[i, 1] = w2 * h[0] - w0 * h[2]
        PA[i, 2] = w0 * h[1] - w1 * h[0]
        PA[i, 3] = (w1 * h[5] - w2 * h[4]) + (vl1 * h[2] - vl2 * h[1])
        PA[i, 4] = (w2 * h[3] - w0 * h[5]) + (vl2 * h[0] - vl0 * h[2])
        PA[i, 5] = (w0 * h[4] - w1 * h[3]) + (vl0 * h[1] - vl1 * h[0])
    for i in range(n - 1, -1, -1):
        o = _HEAD + i * _JOINT
        ax = P[o + 12: o + 15]
        for a in range(6):
            U[i, a] = IA[i, a, 3] * ax[0] + IA[i, a, 4] * ax[1] + IA[i, a, 5] * ax[2]
        D[i] = ax[0] * U[i, 3] + ax[1] * U[i, 4] + ax[2] * U[i, 5] + P[o + 51]  # + armature
        uu[i] = tau[i] - (ax[0] * PA[i, 3] + ax[1] * PA[i, 4] + ax[2] * PA[i, 5])
        if i == 0:
            continue
        Dinv = 1.0 / D[i]
        for a in range(6):
            for b in range(6):
                Ia[a, b] = IA[i, a, b] - U[i, a] * U[i, b] * Dinv
        for a in range(6):
            acc = 0.0
            for b in range(6):
                acc += Ia[a, b] * C[i, b]
            pa[a] = PA[i, a] + acc + U[i, a] * (uu[i] * Dinv)
        # X: the parent's motions in this joint's frame, [[Rᵀ, −Rᵀ[p]×], [0, Rᵀ]]
        Ri, pi = R[i], p[i]
        for a in range(3):
            for b in range(3):
                X[a, b] = Ri[b, a]
                X[3 + a, 3 + b] = Ri[b, a]
            # −Rᵀ [p]×, column b: −Rᵀ (e_b × p)... row a: −(Rᵀ[p]×)[a, :]
            r0, r1, r2 = Ri[0, a], Ri[1, a], Ri[2, a]
            X[a, 3] = -(r1 * pi[2] - r2 * pi[1])
            X[a, 4] = -(r2 * pi[0] - r0 * pi[2])
            X[a, 5] = -(r0 * pi[1] - r1 * pi[0])
        # parent += Xᵀ Ia X, Xᵀ pa
        for a in range(6):
            for b in range(6):
                acc = 0.0
                for c in range(6):
                    acc += Ia[a, c] * X[c, b]
                XI[a, b] = acc
        for a in range(6):
            for b in range(6):
                acc = 0.0
                for c in range(6):
                    acc += X[c, a] * XI[c, b]
                IA[i - 1, a, b] += acc
            acc = 0.0
            for c in range(6):
                acc += X[c, a] * pa[c]
            PA[i - 1, a] += acc
    g = P[3:6]
    A[0], A[1], A[2], A[3], A[4], A[5] = -g[0], -g[1], -g[2], 0.0, 0.0, 0.0
    for i in range(n):
        o = _HEAD + i * _JOINT
        ax = P[o + 12: o + 15]
        _act_inv(R[i], p[i], A, tmp)
        for a in range(6):
            tmp[a] += C[i, a]
        acc = 0.0
        for a in range(6):
            acc += U[i, a] * tmp[a]
        qdd[i] = (uu[i] - acc) / D[i]
        for a in range(6):
            A[a] = tmp[a]
        A[3] += ax[0] * qdd[i]
        A[4] += ax[1] * qdd[i]
        A[5] += ax[2] * qdd[i]

@_jit
def _wall_force(E, offset, t, x, xd, f, vt):
    """:meth:`SpringWall.force` into ``f`` (zeros in free space or out of contact); ``vt``:
    scratch (k,)."""
    k = x.shape[0]
    for r in range(k):
        f[r] = 0.0
    if E[0] != 1.0:
        return False
    nrm = E[6: 6 + k]
    depth = 0.0
    for r in range(k):
        depth += nrm[r] * x[r]
    depth = depth - offset
    if depth <= 0.0:
        return False
    K = E[1]
    s = int(E[5])
    for i in range(s):
        if t >= E[6 + k + i]:
            K = E[6 + k + s + i]
    ndot = 0.0
    for r in range(k):
        ndot += nrm[r] * xd[r]
    mag = K * depth + E[2] * ndot
    if not mag > 0.0:
        return False
    if E[3] == 0.0:
        for r in range(k):
            f[r] = nrm[r] * mag
        return True
    sp = 0.0
    for r in range(k):
        vt[r] = xd[r] - nrm[r] * ndot
        sp += vt[r] * vt[r]
    sp = np.sqrt(sp)
    scale = E[3] * mag / max(sp, E[4])
    for r in range(k):
        f[r] = nrm[r] * mag + scale * vt[r]
    return True

@_jit
def _human_force(E, H, s, x, xd, f):
    """:meth:`HumanArm.force`, ``K_h (x − x_h) + D_h (ẋ − ẋ_h)`` (the robot's force on the
    human), with ``K_h, x_h, ẋ_h`` row ``s`` of ``H`` (:func:`human_rows`)."""
    k = x.shape[0]
    for r in range(k):
        f[r] = H[s, 0] * (x[r] - H[s, 1 + r]) + E[1] * (xd[r] - H[s, 1 + k + r])

@_jit
def _link_torque(T, y, u, n, tl):
    """``τ_link`` into ``tl`` (n,): the command for rigid joints (``T[0] == 0``); for a
    :class:`HarmonicDrive` (Paper B, `zhou-dong-li-nonfragile-hinf-torque-sensorless.txt`)
    Eq. (14)'s flexspline torque at the torsion ``Δθ = θ_m/δ − q`` under the wave-generator
    torque ``τ_g = u/δ``, with Eq. (12)'s term ``Δθ_g = sign(τ_g)(1 − e^{−a_g|τ_g|})/(a_g
    L_go)`` and the clip ``±_TAN_CAP`` of the tangent's argument, plus the torsion damping
    ``d_f (ω_m/δ − v)``: :meth:`HarmonicDrive.link_torque`, the same operations in the same
    order. ``y = [q, v, θ_m, ω_m]``."""
    if T[0] == 0.0:
        for i in range(n):
            tl[i] = u[i]
        return
    delta, af, Lfo, ag, Lgo, df, cap = T[1], T[2], T[3], T[4], T[5], T[8], T[9]
    for i in range(n):
        tg = u[i] / delta
        sg = 1.0 if tg > 0.0 else (-1.0 if tg < 0.0 else 0.0)
        wg = sg * (1.0 - np.exp(-ag * abs(tg))) / (ag * Lgo)
        arg = af * Lfo * ((y[2 * n + i] / delta - y[i]) + wg / delta)
        arg = min(max(arg, -cap), cap)
        tl[i] = np.tan(arg) / af + df * (y[3 * n + i] / delta - y[n + i])

@_jit
def _rnea(P, R, p, v, qdd, gravity, tau, W):
    """``τ = M(q) q̈ + C(q, v) v + G(q)`` (``gravity`` 1.0; 0.0: without ``G``): the
    recursive Newton–Euler algorithm (Featherstone 2008, Table 5.1) in each joint's frame,
    spatial vectors ``[linear; angular]``, the motion and force recursions of :func:`_aba`;
    ``W``: scratch, ``18 n + 12`` floats."""
    n = int(P[0])
    V = W[0: 6 * n].reshape(n, 6)
    A = W[6 * n: 12 * n].reshape(n, 6)
    F = W[12 * n: 18 * n].reshape(n, 6)
    tmp = W[18 * n: 18 * n + 6]
    h = W[18 * n + 6: 18 * n + 12]
    g = P[3:6]
    for i in range(n):
        o = _HEAD + i * _JOINT
        ax = P[o + 12: o + 15]
        I = P[o + 15: o + 51].reshape(6, 6)
        _joint_velocity(R, p, V, i, ax, v[i], tmp)
        if i > 0:
            _act_inv(R[i], p[i], A[i - 1], tmp)
        else:
            for a in range(6):
                h[a] = 0.0
            h[0], h[1], h[2] = -gravity * g[0], -gravity * g[1], -gravity * g[2]
            _act_inv(R[i], p[i], h, tmp)
        wq = v[i]
        s0, s1, s2 = ax[0] * wq, ax[1] * wq, ax[2] * wq
        vl0, vl1, vl2, w0, w1, w2 = V[i, 0], V[i, 1], V[i, 2], V[i, 3], V[i, 4], V[i, 5]
        A[i, 0] = tmp[0] + (vl1 * s2 - vl2 * s1)
        A[i, 1] = tmp[1] + (vl2 * s0 - vl0 * s2)
        A[i, 2] = tmp[2] + (vl0 * s1 - vl1 * s0)
        A[i, 3] = tmp[3] + (w1 * s2 - w2 * s1) + ax[0] * qdd[i]
        A[i, 4] = tmp[4] + (w2 * s0 - w0 * s2) + ax[1] * qdd[i]
        A[i, 5] = tmp[5] + (w0 * s1 - w1 * s0) + ax[2] * qdd[i]
        for a in range(6):
            acc = 0.0
            acc2 = 0.0
            for b in range(6):
                acc += I[a, b] * V[i, b]
                acc2 += I[a, b] * A[i, b]
            h[a] = acc
            F[i, a] = acc2
        # f = I a + v ×* (I v)
        F[i, 0] += w1 * h[2] - w2 * h[1]
        F[i, 1] += w2 * h[0] - w0 * h[2]
        F[i, 2] += w0 * h[1] - w1 * h[0]
        F[i, 3] += (w1 * h[5] - w2 * h[4]) + (vl1 * h[2] - vl2 * h[1])
        F[i, 4] += (w2 * h[3] - w0 * h[5]) + (vl2 * h[0] - vl0 * h[2])
        F[i, 5] += (w0 * h[4] - w1 * h[3]) + (vl0 * h[1] - vl1 * h[0])
    for i in range(n - 1, -1, -1):
        o = _HEAD + i * _JOINT
        ax = P[o + 12: o + 15]
        tau[i] = ax[0] * F[i, 3] + ax[1] * F[i, 4] + ax[2] * F[i, 5] + P[o + 51] * qdd[i]
        if i == 0:
            continue
        # the parent's force += Xᵀ f = (R f_lin, p × (R f_lin) + R f_ang)
        Ri, pi = R[i], p[i]
        for a in range(3):
            tmp[a] = Ri[a, 0] * F[i, 0] + Ri[a, 1] * F[i, 1] + Ri[a, 2] * F[i, 2]
            tmp[3 + a] = Ri[a, 0] * F[i, 3] + Ri[a, 1] * F[i, 4] + Ri[a, 2] * F[i, 5]
        F[i - 1, 0] += tmp[0]
        F[i - 1, 1] += tmp[1]
        F[i - 1, 2] += tmp[2]
        F[i - 1, 3] += tmp[3] + (pi[1] * tmp[2] - pi[2] * tmp[1])
        F[i - 1, 4] += tmp[4] + (pi[2] * tmp[0] - pi[0] * tmp[2])
        F[i - 1, 5] += tmp[5] + (pi[0] * tmp[1] - pi[1] * tmp[0])

@_jit
def _constraint_rows(E, q, v, Jc, phi, jdv):
    """``J_φ`` (1, 2), ``φ`` and ``J̇_φ v`` of Paper B's closed forms
    (`zhou-dong-li-nonfragile-hinf-torque-sensorless.txt`, Eq. 69 and §5), the operations of
    :mod:`forcelab.environments.zhou_constraints`' functions in their order: form 1,
    configuration a's plane ``φ = l1 cos q1 + l2 cos(q1 + q2) − offset``; form 2,
    configuration b's cylinder ``φ = l1 + l2 cos q2 − radius``; ``E[5:8] = l1, l2`` and the
    offset or radius."""
    l1, l2, c = E[5], E[6], E[7]
    if E[3] == 1.0:
        s1, s12 = np.sin(q[0]), np.sin(q[0] + q[1])
        Jc[0, 0] = -l1 * s1 - l2 * s12
        Jc[0, 1] = -l2 * s12
        phi[0] = l1 * np.cos(q[0]) + l2 * np.cos(q[0] + q[1]) - c
        w12 = v[0] + v[1]
        jdv[0] = -l1 * np.cos(q[0]) * v[0] ** 2 - l2 * np.cos(q[0] + q[1]) * w12 ** 2
    else:
        Jc[0, 0] = 0.0
        Jc[0, 1] = -l2 * np.sin(q[1])
        phi[0] = l1 + l2 * np.cos(q[1]) - c
        jdv[0] = -l2 * np.cos(q[1]) * v[1] ** 2

@_jit
def _solve(K, b):
    """``b ← K⁻¹ b`` in place by Gaussian elimination with partial pivoting, LAPACK's
    ``dgesv`` (``np.linalg.solve``): row interchanges to the column's largest magnitude,
    the multipliers by the pivot's reciprocal, then the triangular solves column by column.
    ``False`` (``b`` undefined) where a pivot is exactly zero, where ``dgesv`` reports a
    singular matrix."""
    N = b.shape[0]
    for c in range(N):
        piv, big = c, abs(K[c, c])
        for r in range(c + 1, N):
            if abs(K[r, c]) > big:
                piv, big = r, abs(K[r, c])
        if big == 0.0:
            return False
        if piv != c:
            for j in range(N):
                K[c, j], K[piv, j] = K[piv, j], K[c, j]
            b[c], b[piv] = b[piv], b[c]
        rp = 1.0 / K[c, c]
        for r in range(c + 1, N):
            K[r, c] *= rp
        for j in range(c + 1, N):
            for r in range(c + 1, N):
                K[r, j] -= K[r, c] * K[c, j]
    for j in range(N):                   # L y = b, L unit lower
        for r in range(j + 1, N):
            b[r] -= b[j] * K[r, j]
    for j in range(N - 1, -1, -1):       # U x = y
        b[j] /= K[j, j]
        for r in range(j):
            b[r] -= b[j] * K[r, j]
    return True

@_jit
def _constrained(P, E, R, p, q, v, rhs, qdd, lam, W):
    """The rigid constraint's KKT system, :meth:`HolonomicConstraint.solve` as
    ``ModelPlant._accel`` calls it: ``M = M(q)`` (columns by :func:`_rnea` at ``q̈ = e_j``
    without gravity and velocity, the upper triangle mirrored as ``RobotModel.mass_matrix``
    mirrors ``crba``'s), ``b = C v + G`` (:func:`_rnea` at ``q̈ = 0``, Pinocchio's
    ``nonLinearEffects``), ``γ = −J̇_φ v − 2α J_φ v − β² φ`` and ``[[M, J_φᵀ], [J_φ, 0]]
    [q̈; λ] = [rhs − b; γ]`` (:func:`_solve`). ``False`` where the system is singular."""
    n, m = int(P[0]), int(E[4])
    N = n + m
    K = W[0: N * N].reshape(N, N)
    b = W[N * N: N * N + N]
    Jc = W[N * N + N: N * N + N + m * n].reshape(m, n)
    o = N * N + N + m * n
    phi = W[o: o + m]
    jdv = W[o + m: o + 2 * m]
    e = W[o + 2 * m: o + 2 * m + n]
    z = W[o + 2 * m + n: o + 2 * m + 2 * n]
    col = W[o + 2 * m + 2 * n: o + 2 * m + 3 * n]
    Wr = W[o + 2 * m + 3 * n:]
    for i in range(n):
        z[i] = 0.0
        e[i] = 0.0
    for j in range(n):
        e[j] = 1.0
        _rnea(P, R, p, z, e, 0.0, col, Wr)
        e[j] = 0.0
        for i in range(j + 1):            # the upper triangle, mirrored
            K[i, j] = col[i]
            K[j, i] = col[i]
    _rnea(P, R, p, v, z, 1.0, col, Wr)
    for i in range(n):
        b[i] = rhs[i] - col[i]
    _constraint_rows(E, q, v, Jc, phi, jdv)
    two_alpha, beta2 = 2.0 * E[1], E[2]
    for r in range(m):
        jv = 0.0
        for j in range(n):
            jv += Jc[r, j] * v[j]
        b[n + r] = -jdv[r] - two_alpha * jv - beta2 * phi[r]
        for j in range(n):
            K[n + r, j] = Jc[r, j]
            K[j, n + r] = Jc[r, j]
        for c in range(m):
            K[n + r, n + c] = 0.0
    if not _solve(K, b):
        return False
    for i in range(n):
        qdd[i] = b[i]
    for r in range(m):
        lam[r] = b[n + r]
    return True

@_jit
def _derivative(P, E, T, offset, t, y, u, dy, W, D, H, s):
    """``ẏ = [v, M⁻¹(τ_link − τ_f(v) − d(t) − Jᵀ f − C v − G), ż]`` (the Pinocchio path's
    ``_wall_derivative``, and ``derivative`` with joint friction and the disturbance
    ``d(t) = D[0] sin(D[1] t + D[2])``, :class:`SinusoidalDisturbance`); ``H, s``: the
    human's rows and this stage's row (:func:`human_rows`; unused otherwise). ``T``: the
    transmission (:func:`drive_parameters`): ``τ_link = u`` for rigid joints, else the
    harmonic drive's (:func:`_link_torque`) and its states' ``ż = [ω_m, (u/δ − b_m ω_m −
    τ_link/δ)/J_m]`` (:meth:`HarmonicDrive.derivative`). A rigid constraint (``E[0] == 3``)
    replaces ``Jᵀ f`` and the ABA by the KKT solve (:func:`_constrained`; its multiplier
    ``λ`` is left in ``W``'s last ``m`` floats). ``W``: scratch of :func:`scratch_size`;
    ``False`` where the constraint's system is singular."""
    n, k = int(P[0]), int(P[1])
    q, v = y[:n], y[n: 2 * n]
    R = W[0: 9 * n].reshape(n, 3, 3)
    p = W[9 * n: 12 * n].reshape(n, 3)
    tau = W[12 * n: 13 * n]
    o = 13 * n
    Rq = W[o: o + 9].reshape(3, 3)
    x = W[o + 9: o + 9 + k]
    xd = W[o + 9 + k: o + 9 + 2 * k]
    f = W[o + 9 + 2 * k: o + 9 + 3 * k]
    vt = W[o + 9 + 3 * k: o + 9 + 4 * k]
    J = W[o + 9 + 4 * k: o + 9 + 4 * k + k * n].reshape(k, n)
    o = o + 9 + 4 * k + k * n
    tl = W[o: o + n]
    o += n
    _local(P, q, R, p, Rq)
    _link_torque(T, y, u, n, tl)
    if P[6] != 0.0 or P[7] != 0.0:       # τ_link − τ_f(v), as ModelPlant._accel forms it
        for i in range(n):
            tau[i] = tl[i] - (P[6] * v[i] + P[7] * np.tanh(v[i] / P[8]))
    else:
        for i in range(n):
            tau[i] = tl[i]
    if D[0] != 0.0:                      # − d(t), as ModelPlant._accel subtracts it
        d = D[0] * np.sin(D[1] * t + D[2])
        for i in range(n):
            tau[i] = tau[i] - d
    for i in range(n):
        dy[i] = v[i]
    if T[0] != 0.0:                      # HarmonicDrive.derivative
        Jm, bm, delta = T[6], T[7], T[1]
        for i in range(n):
            wm = y[3 * n + i]
            dy[2 * n + i] = wm
            dy[3 * n + i] = (u[i] / delta - bm * wm - tl[i] / delta) / Jm
    if E[0] == 3.0:
        mrows = int(E[4])
        return _constrained(P, E, R, p, q, v, tau, dy[n: 2 * n],
                            W[W.shape[0] - mrows:], W[o: W.shape[0] - mrows])
    if E[0] != 0.0:
        _kinematics(P, R, p, x, J, W[o: o + 9 * n].reshape(n, 3, 3),
                    W[o + 9 * n: o + 12 * n].reshape(n, 3),
                    W[o + 12 * n: o + 15 * n].reshape(3, n), W[o + 15 * n: o + 15 * n + 3])
        for r in range(k):
            acc = 0.0
            for j in range(n):
                acc += J[r, j] * v[j]
            xd[r] = acc
        if E[0] == 2.0:
            _human_force(E, H, s, x, xd, f)
            contact = True
        else:
            contact = _wall_force(E, offset, t, x, xd, f, vt)
        if contact:
            for j in range(n):
                acc = 0.0
                for r in range(k):
                    acc += J[r, j] * f[r]
                tau[j] = tau[j] - acc
    _aba(P, R, p, v, tau, dy[n: 2 * n], W[o:])
    return True

@_jit
def _rk4(P, E, T, offset, y0, t, u, h, substeps, W, D, H):
    """``substeps`` RK4 steps of ``h`` from ``(t, y0)``, ``u`` held: ``(y, t, ok)``, the
    stages as ``ModelPlant._rk4`` forms them; ``D``: the disturbance, ``H``: the human's
    rows at :func:`stage_times` (substep ``i``'s stages use rows ``2i, 2i+1, 2i+1, 2i+2``);
    ``W``: scratch of :func:`scratch_size`; ``ok`` false where a constraint's KKT system was
    singular (the step stops there)."""
    m = y0.shape[0]
    y = y0.copy()
    k1, k2, k3, k4 = W[0: m], W[m: 2 * m], W[2 * m: 3 * m], W[3 * m: 4 * m]
    ys = W[4 * m: 5 * m]
    W = W[5 * m:]
    for j in range(substeps):
        if not _derivative(P, E, T, offset, t, y, u, k1, W, D, H, 2 * j):
            return y, t, False
        for i in range(m):
            ys[i] = y[i] + 0.5 * h * k1[i]
        if not _derivative(P, E, T, offset, t + 0.5 * h, ys, u, k2, W, D, H, 2 * j + 1):
            return y, t, False
        for i in range(m):
            ys[i] = y[i] + 0.5 * h * k2[i]
        if not _derivative(P, E, T, offset, t + 0.5 * h, ys, u, k3, W, D, H, 2 * j + 1):
            return y, t, False
        for i in range(m):
            ys[i] = y[i] + h * k3[i]
        if not _derivative(P, E, T, offset, t + h, ys, u, k4, W, D, H, 2 * j + 2):
            return y, t, False
        for i in range(m):
            y[i] = y[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        t += h
    return y, t, True

@_jit
def _forward(P, q, x, J, W):
    """``x``, ``J`` at ``q`` (:func:`_local`, then :func:`_kinematics`) with their work arrays
    in ``W``'s first ``27 n + 12`` floats (:func:`forward_scratch`); returns the joints'
    placements ``(R, p)``, views of ``W``, for what follows (gravity, dynamics)."""
    n = int(P[0])
    R = W[0: 9 * n].reshape(n, 3, 3)
    p = W[9 * n: 12 * n].reshape(n, 3)
    o = 12 * n
    _local(P, q, R, p, W[o: o + 9].reshape(3, 3))
    o += 9
    _kinematics(P, R, p, x, J, W[o: o + 9 * n].reshape(n, 3, 3),
                W[o + 9 * n: o + 12 * n].reshape(n, 3), W[o + 12 * n: o + 15 * n].reshape(3, n),
                W[o + 15 * n: o + 15 * n + 3])
    return R, p


@_jit
def forward_scratch(n):
    """The floats :func:`_forward` uses at the start of its scratch, for ``n`` joints."""
    return 27 * n + 12


@_jit
def _intention_rows(P, Hq, W):
    """Rows ``(K_h, q_h, q̇_h)`` to ``(K_h, x_h, ẋ_h)``: ``x_h = fk(q_h)``, ``ẋ_h = J(q_h) q̇_h``
    on the intention's arm ``P`` (:meth:`JointSpaceIntention.__call__`)."""
    n, k = int(P[0]), int(P[1])
    out = np.empty((Hq.shape[0], 1 + 2 * k))
    x = np.empty(k)
    J = np.empty((k, n))
    for s in range(Hq.shape[0]):
        _forward(P, Hq[s, 1: 1 + n], x, J, W)
        out[s, 0] = Hq[s, 0]
        for r in range(k):
            out[s, 1 + r] = x[r]
            acc = 0.0
            for j in range(n):
                acc += J[r, j] * Hq[s, 1 + n + j]
            out[s, 1 + k + r] = acc
    return out

@_jit
def _derivative_out(P, E, T, offset, t, y, u, W, D, H):
    dy = np.empty(y.shape[0])
    ok = _derivative(P, E, T, offset, t, y, u, dy, W, D, H, 0)
    return dy, ok


@_jit
def _kinematics_out(P, q, W):
    n, k = int(P[0]), int(P[1])
    x = np.empty(k)
    J = np.empty((k, n))
    _forward(P, q, x, J, W)
    return x, J


@_jit
def _aba_out(P, q, v, tau, W):
    n = int(P[0])
    qdd = np.empty(n)
    R = W[0: 9 * n].reshape(n, 3, 3)
    p = W[9 * n: 12 * n].reshape(n, 3)
    o = 12 * n
    _local(P, q, R, p, W[o: o + 9].reshape(3, 3))
    _aba(P, R, p, v, tau, qdd, W[o + 9:])
    return qdd


@_jit
def _observe_out(P, E, T, offset, t, y, u, W, D):
    """``(x, ẋ, f, R_TE, τ_link, ok)`` at the state ``y`` under the command ``u``: what
    ``ModelPlant.observe`` reads of the arm, the transmission (:func:`_link_torque`) and the
    environment (``R_TE``, the end effector's orientation in the task frame, meaningful for
    a spatial task only). For a rigid constraint ``f`` is its multiplier ``λ`` (m,), which
    depends on the command: :func:`_derivative`'s KKT solve at ``(t, y, u)``, as the
    Pinocchio path's ``_accel``; ``ok`` false where that system is singular."""
    n, k, ee = int(P[0]), int(P[1]), int(P[2])
    q, v = y[:n], y[n:2 * n]
    tl = np.empty(n)
    _link_torque(T, y, u, n, tl)
    ok = True
    lam = np.empty(0)
    if E[0] == 3.0:
        m = int(E[4])
        ok = _derivative(P, E, T, offset, t, y, u, np.empty(y.shape[0]), W, D,
                         np.zeros((1, 1)), 0)
        lam = W[W.shape[0] - m:].copy()
    x = np.empty(k)
    xd = np.empty(k)
    f = np.empty(k)
    J = np.empty((k, n))
    R = W[0: 9 * n].reshape(n, 3, 3)
    p = W[9 * n: 12 * n].reshape(n, 3)
    o = 12 * n
    _local(P, q, R, p, W[o: o + 9].reshape(3, 3))
    o += 9
    oR = W[o: o + 9 * n].reshape(n, 3, 3)
    _kinematics(P, R, p, x, J, oR, W[o + 9 * n: o + 12 * n].reshape(n, 3),
                W[o + 12 * n: o + 15 * n].reshape(3, n), W[o + 15 * n: o + 15 * n + 3])
    for r in range(k):
        acc = 0.0
        for j in range(n):
            acc += J[r, j] * v[j]
        xd[r] = acc
    _wall_force(E, offset, t, x, xd, f, W[o + 15 * n + 3: o + 15 * n + 3 + k])
    c = _HEAD + n * _JOINT
    Rf = P[c: c + 9].reshape(3, 3)
    RT = P[c + 12: c + 12 + 3 * k].reshape(k, 3)
    RE = np.empty((k, 3))
    for r in range(k):
        for b in range(3):
            acc = 0.0
            for a in range(3):
                acc += RT[r, a] * (oR[ee, a, 0] * Rf[0, b] + oR[ee, a, 1] * Rf[1, b]
                                   + oR[ee, a, 2] * Rf[2, b])
            RE[r, b] = acc
    if E[0] == 3.0:
        return x, xd, lam, RE, tl, ok
    return x, xd, f, RE, tl, ok


def scratch_size(n: int, k: int, m: int = 0, nz: int = 0) -> int:
    """Floats of scratch the kernels need for ``n`` joints, ``k`` task rows, ``m`` rows of a
    rigid constraint and ``nz`` transmission states: the RK4 stages (``5 (2n + nz)``),
    :func:`_derivative`'s placements, torques, link torques and contact quantities, the
    kinematics' and :func:`_aba`'s work arrays (``62 n + 132``), and for a constraint the
    KKT system's (:func:`_constrained`, :func:`_rnea`) and the multiplier's."""
    extra = 0
    if m:
        N = n + m
        extra = N * N + N + m * n + 2 * m + 3 * n + 18 * n + 12 + m
    return (5 * (2 * n + nz) + 13 * n + 9 + 4 * k + k * n + n + 15 * n + 3 + 62 * n + 132 + k
            + extra)


class CompiledChain:
    """One plant's compiled step: the arm, transmission and environment packed, the kernels
    bound.

    :meth:`rk4` is what :meth:`ModelPlant.step` calls in place of its Pinocchio RK4;
    :meth:`derivative`, :meth:`kinematics` and :meth:`aba` expose the kernels for the checks
    against Pinocchio. ``transmission``: a :class:`RigidTransmission` (``None``, the
    default) or a bound :class:`HarmonicDrive`; ``environment`` may be a rigid constraint
    with a closed form (:func:`unsupported`)."""

    def __init__(self, robot, environment, friction=None, disturbance=None,
                 transmission=None):
        self.chain = chain_parameters(robot, friction)
        self.environment = environment
        self.env = environment_parameters(environment, robot.task_dim)
        self.drive = drive_parameters(transmission)
        self.disturbance = disturbance_parameters(disturbance)
        self._wall = isinstance(environment, SpringWall)
        self._human = isinstance(environment, HumanArm)
        self._constraint = isinstance(environment, HolonomicConstraint)
        #: No human: a placeholder row the kernels never read.
        self._no_rows = np.zeros((1, 1 + 2 * robot.task_dim))
        #: A joint-space intention's arm, mapped to the hand in compiled code (or ``None``).
        self._hchain = intention_chain(environment, robot.task_dim) if self._human else None
        self._hscratch = (None if self._hchain is None else
                          np.zeros(scratch_size(int(self._hchain[0]), robot.task_dim)))
        nz = 2 * robot.nq if self.drive[0] else 0
        self._nu, self._ny = (robot.nq,), (2 * robot.nq + nz,)
        m = int(self.env[4]) if self._constraint else 0
        #: The kernels' work memory, allocated once (they allocate only the new state).
        self.scratch = np.zeros(scratch_size(robot.nq, robot.task_dim, m, nz))

    def _offset(self) -> float:
        return self.environment.offset if self._wall else 0.0

    @staticmethod
    def _singular():
        """What ``np.linalg.solve`` raises on the Pinocchio path for the same system."""
        return np.linalg.LinAlgError("Singular matrix: the rigid constraint's KKT system "
                                     "[[M, J_phi^T], [J_phi, 0]] (J_phi has lost rank)")

    def rk4(self, y, t, u, h, substeps):
        """``(y, t)`` after ``substeps`` RK4 steps of ``h`` [s] under the held ``u``."""
        if type(u) is not np.ndarray or u.dtype != np.float64 or not u.flags.c_contiguous:
            u = np.ascontiguousarray(u, dtype=float)
        if y.dtype != np.float64 or not y.flags.c_contiguous:
            y = np.ascontiguousarray(y, dtype=float)
        if u.shape != self._nu or y.shape != self._ny:   # the kernels do not check bounds
            raise ValueError(f"command u must have shape {self._nu} and state y shape "
                             f"{self._ny}, got {u.shape} and {y.shape}")
        H = (human_rows(self.environment, stage_times(t, h, substeps), self._hchain,
                        self._hscratch) if self._human else self._no_rows)
        y, t, ok = _rk4(self.chain, self.env, self.drive,
                        self.environment.offset if self._wall else 0.0,
                        y, t, u, h, substeps, self.scratch, self.disturbance, H)
        if not ok:
            raise self._singular()
        return y, t

    def observe(self, t, y, u):
        """``(x, ẋ, f, R_TE, τ_link)`` at plant time ``t``, state ``y`` and command ``u``
        (:func:`_observe_out`; a human's force by its own :meth:`HumanArm.force`, as the
        Pinocchio path; a constraint's multiplier ``λ`` as ``f``)."""
        u = np.ascontiguousarray(u, dtype=float)
        if u.shape != self._nu:
            raise ValueError(f"command u must have shape {self._nu}, got {u.shape}")
        x, xd, f, R, tl, ok = _observe_out(self.chain, self.env, self.drive, self._offset(),
                                           float(t), y, u, self.scratch, self.disturbance)
        if not ok:
            raise self._singular()
        if self._human:
            f = self.environment.force(t, x, xd)
        return x, xd, f, R, tl

    def derivative(self, t, y, u) -> np.ndarray:
        t = float(t)
        H = (human_rows(self.environment, [t], self._hchain, self._hscratch) if self._human
             else self._no_rows)
        dy, ok = _derivative_out(self.chain, self.env, self.drive, self._offset(), t,
                                 np.ascontiguousarray(y, float),
                                 np.ascontiguousarray(u, float), self.scratch,
                                 self.disturbance, H)
        if not ok:
            raise self._singular()
        return dy

    def kinematics(self, q):
        return _kinematics_out(self.chain, np.ascontiguousarray(q, float), self.scratch)

    def aba(self, q, v, tau) -> np.ndarray:
        return _aba_out(self.chain, np.ascontiguousarray(q, float),
                        np.ascontiguousarray(v, float), np.ascontiguousarray(tau, float),
                        self.scratch)


def compiled_chain(robot, environment, friction=None, disturbance=None, transmission=None):
    """A :class:`CompiledChain` for this arm, environment, joint friction, disturbance and
    transmission (the caller has checked :func:`unsupported`)."""
    return CompiledChain(robot, environment, friction, disturbance, transmission)


__all__ = ["CompiledChain", "chain_parameters", "compiled_chain", "disturbance_parameters",
           "drive_parameters", "environment_parameters", "forward_scratch", "human_rows",
           "intention_chain", "scratch_size", "stage_times", "unsupported"]
