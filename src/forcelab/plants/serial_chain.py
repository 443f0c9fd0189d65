"""The model plant's step as compiled code: a revolute serial chain, free or on a spring wall.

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
- :func:`_rk4`: ``substeps`` classical RK4 steps with the command held, the same stage
  arithmetic, in the same order, as ``ModelPlant._rk4``.

The results equal the Pinocchio path's to rounding (a different order of the same sums:
~1e-15 relative; ``tests/test_compiled_plant.py`` checks 1e-12 on the catalog's arms, the
Panda and the UR5). What the kernels cover is stated by :func:`unsupported` (revolute joints
in a chain, no armature, rigid joints, no disturbance or a sinusoidal one, free space, a
:class:`~forcelab.environments.SpringWall` or a :class:`~forcelab.environments.HumanArm`);
the plant takes its Pinocchio path for anything else, and for a step near a joint limit
(the joint stops).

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
development machine) and loads the cached machine code afterwards (``docs/performance.md``).
This module imports numba; :class:`~forcelab.plants.ModelPlant` imports it when the first
plant is built, not when forcelab is.
"""

from __future__ import annotations

import numba
import numpy as np

from forcelab.environments.base import FreeSpace
from forcelab.environments.human import HumanArm, JointSpaceIntention
from forcelab.environments.wall import SpringWall
from forcelab.plants.friction import SinusoidalDisturbance

#: The packed chain's header: ``n, k (task rows), ee joint (0-based), gx, gy, gz``, and the
#: joint friction ``τ_f = b v + f_c tanh(v / v_s)``: ``b, f_c, v_s`` (0, 0, 1 without).
_HEAD = 9
#: Per joint: placement rotation (9, row-major), translation (3), axis (3), spatial inertia
#: (36, row-major, ``[linear; angular]`` ordering as Pinocchio's).
_JOINT = 51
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


def unsupported(robot, environment, transmission_rigid: bool, disturbance,
                constraint: bool):
    """Why the compiled step does not cover this plant (a short phrase), else ``None``.

    Covered: a revolute serial chain (no armature, end effector on a moving joint), rigid
    joints, with or without joint friction; free space, a :class:`SpringWall` or a
    :class:`~forcelab.environments.HumanArm` (Paper D's subject: its time-only side, the
    intention and stiffness schedule, is evaluated by its own Python objects at the RK4
    stage times and passed in, :func:`human_rows`); no disturbance or a
    :class:`~forcelab.plants.friction.SinusoidalDisturbance` (Paper D's ``f_dis``, a closed
    form of ``t``). Not covered (the Pinocchio path): a drive, a rigid constraint, any other
    disturbance or environment (subclasses included: their law may differ)."""
    m = robot.model
    if not transmission_rigid:
        return "a compliant transmission (drive)"
    if constraint:
        return "a rigid constraint"
    if disturbance is not None and type(disturbance) is not SinusoidalDisturbance:
        return f"the disturbance torque {type(disturbance).__name__}"
    if type(environment) not in (FreeSpace, SpringWall, HumanArm):
        return f"the environment {type(environment).__name__}"
    if m.nq != m.nv:
        return "a joint whose configuration is not its velocity"
    for i in range(1, m.njoints):
        if m.parents[i] != i - 1:
            return "a branched kinematic tree"
        if _revolute_axis(m.joints[i]) is None:
            return f"joint {m.names[i]!r} ({m.joints[i].shortname()}), not revolute"
    if np.any(np.asarray(m.armature)):
        return "joint armature"
    if m.frames[robot.ee_id].parentJoint == 0:
        return "an end effector fixed to the base"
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
                _revolute_axis(m.joints[i]), np.asarray(m.inertias[i].matrix(), float).ravel()]
    out += [np.asarray(frame.placement.rotation, float).ravel(),
            np.asarray(frame.placement.translation, float), robot.R_TW.ravel(), robot.p_WT]
    return np.ascontiguousarray(np.concatenate(out), dtype=float)


def environment_parameters(environment, k: int) -> np.ndarray:
    """The environment packed for :func:`_wall_force`: ``kind`` (0 free space, 1 wall),
    stiffness, damping, μ, v_s, the number of stiffness steps ``s``, ``normal`` (k), then the
    ``s`` step times and the ``s`` stiffnesses. The offset is passed at each step (a wall
    retracts, the ``contact_loss`` fault). A :class:`HumanArm`: ``kind`` 2 and its damping
    ``D_h`` (its time-dependent side comes in the rows of :func:`human_rows`)."""
    if isinstance(environment, HumanArm):
        return np.concatenate([[2.0, environment.damping], np.zeros(4 + k)])
    if isinstance(environment, SpringWall):
        steps = environment.stiffness_steps
        return np.array([1.0, environment.stiffness, environment.damping,
                         environment.friction, environment.slip_velocity, len(steps),
                         *environment.normal, *[s[0] for s in steps], *[s[1] for s in steps]],
                        dtype=float)
    return np.concatenate([np.zeros(6), np.zeros(k)])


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
    if unsupported(intention.robot, FreeSpace(), True, None, False) is not None:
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
        if i > 0:
            _act_inv(R[i], p[i], V[i - 1], tmp)
            for a in range(6):
                V[i, a] = tmp[a]
        else:
            for a in range(6):
                V[i, a] = 0.0
        wq = v[i]
        V[i, 3] += ax[0] * wq
        V[i, 4] += ax[1] * wq
        V[i, 5] += ax[2] * wq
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
        D[i] = ax[0] * U[i, 3] + ax[1] * U[i, 4] + ax[2] * U[i, 5]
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
def _derivative(P, E, offset, t, y, u, dy, W, D, H, s):
    """``ẏ = [v, M⁻¹(u − τ_f(v) − d(t) − Jᵀ f − C v − G)]`` (the Pinocchio path's
    ``_wall_derivative``, and ``derivative`` with joint friction and the disturbance
    ``d(t) = D[0] sin(D[1] t + D[2])``, :class:`SinusoidalDisturbance`); ``H, s``: the
    human's rows and this stage's row (:func:`human_rows`; unused otherwise);
    ``W``: scratch of :func:`scratch_size`."""
    n, k = int(P[0]), int(P[1])
    q, v = y[:n], y[n:]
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
    _local(P, q, R, p, Rq)
    if P[6] != 0.0 or P[7] != 0.0:       # u − τ_f(v), as ModelPlant._accel forms it
        for i in range(n):
            tau[i] = u[i] - (P[6] * v[i] + P[7] * np.tanh(v[i] / P[8]))
    else:
        for i in range(n):
            tau[i] = u[i]
    if D[0] != 0.0:                      # − d(t), as ModelPlant._accel subtracts it
        d = D[0] * np.sin(D[1] * t + D[2])
        for i in range(n):
            tau[i] = tau[i] - d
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
    for i in range(n):
        dy[i] = v[i]
    _aba(P, R, p, v, tau, dy[n:], W[o:])

@_jit
def _rk4(P, E, offset, y0, t, u, h, substeps, W, D, H):
    """``substeps`` RK4 steps of ``h`` from ``(t, y0)``, ``u`` held: ``(y, t)``, the
    stages as ``ModelPlant._rk4`` forms them; ``D``: the disturbance, ``H``: the human's
    rows at :func:`stage_times` (substep ``i``'s stages use rows ``2i, 2i+1, 2i+1, 2i+2``);
    ``W``: scratch of :func:`scratch_size`."""
    m = y0.shape[0]
    y = y0.copy()
    k1, k2, k3, k4 = W[0: m], W[m: 2 * m], W[2 * m: 3 * m], W[3 * m: 4 * m]
    ys = W[4 * m: 5 * m]
    W = W[5 * m:]
    for j in range(substeps):
        _derivative(P, E, offset, t, y, u, k1, W, D, H, 2 * j)
        for i in range(m):
            ys[i] = y[i] + 0.5 * h * k1[i]
        _derivative(P, E, offset, t + 0.5 * h, ys, u, k2, W, D, H, 2 * j + 1)
        for i in range(m):
            ys[i] = y[i] + 0.5 * h * k2[i]
        _derivative(P, E, offset, t + 0.5 * h, ys, u, k3, W, D, H, 2 * j + 1)
        for i in range(m):
            ys[i] = y[i] + h * k3[i]
        _derivative(P, E, offset, t + h, ys, u, k4, W, D, H, 2 * j + 2)
        for i in range(m):
            y[i] = y[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        t += h
    return y, t

@_jit
def _intention_rows(P, Hq, W):
    """Rows ``(K_h, q_h, q̇_h)`` to ``(K_h, x_h, ẋ_h)``: ``x_h = fk(q_h)``, ``ẋ_h = J(q_h) q̇_h``
    on the intention's arm ``P`` (:meth:`JointSpaceIntention.__call__`)."""
    n, k = int(P[0]), int(P[1])
    out = np.empty((Hq.shape[0], 1 + 2 * k))
    x = np.empty(k)
    J = np.empty((k, n))
    R = W[0: 9 * n].reshape(n, 3, 3)
    p = W[9 * n: 12 * n].reshape(n, 3)
    o = 12 * n
    Rq = W[o: o + 9].reshape(3, 3)
    o += 9
    oR = W[o: o + 9 * n].reshape(n, 3, 3)
    op = W[o + 9 * n: o + 12 * n].reshape(n, 3)
    Jw = W[o + 12 * n: o + 15 * n].reshape(3, n)
    pe = W[o + 15 * n: o + 15 * n + 3]
    for s in range(Hq.shape[0]):
        _local(P, Hq[s, 1: 1 + n], R, p, Rq)
        _kinematics(P, R, p, x, J, oR, op, Jw, pe)
        out[s, 0] = Hq[s, 0]
        for r in range(k):
            out[s, 1 + r] = x[r]
            acc = 0.0
            for j in range(n):
                acc += J[r, j] * Hq[s, 1 + n + j]
            out[s, 1 + k + r] = acc
    return out

@_jit
def _derivative_out(P, E, offset, t, y, u, W, D, H):
    dy = np.empty(y.shape[0])
    _derivative(P, E, offset, t, y, u, dy, W, D, H, 0)
    return dy


@_jit
def _kinematics_out(P, q, W):
    n, k = int(P[0]), int(P[1])
    x = np.empty(k)
    J = np.empty((k, n))
    R = W[0: 9 * n].reshape(n, 3, 3)
    p = W[9 * n: 12 * n].reshape(n, 3)
    o = 12 * n
    _local(P, q, R, p, W[o: o + 9].reshape(3, 3))
    o += 9
    _kinematics(P, R, p, x, J, W[o: o + 9 * n].reshape(n, 3, 3),
                W[o + 9 * n: o + 12 * n].reshape(n, 3), W[o + 12 * n: o + 15 * n].reshape(3, n),
                W[o + 15 * n: o + 15 * n + 3])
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
def _observe_out(P, E, offset, t, y, W):
    """``(x, ẋ, f, R_TE)`` at the state ``y``: what ``ModelPlant.observe`` reads of the arm
    and a compliant environment (``R_TE``, the end effector's orientation in the task
    frame, meaningful for a spatial task only)."""
    n, k, ee = int(P[0]), int(P[1]), int(P[2])
    q, v = y[:n], y[n:2 * n]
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
    return x, xd, f, RE


def scratch_size(n: int, k: int) -> int:
    """Floats of scratch the kernels need for ``n`` joints and ``k`` task rows: the RK4
    stages (``5 · 2n``), :func:`_derivative`'s placements, torques and contact quantities,
    the kinematics' and :func:`_aba`'s work arrays (``62 n + 132``)."""
    return 10 * n + 13 * n + 9 + 4 * k + k * n + 15 * n + 3 + 62 * n + 132 + k


class CompiledChain:
    """One plant's compiled step: the arm and environment packed, the kernels bound.

    :meth:`rk4` is what :meth:`ModelPlant.step` calls in place of its Pinocchio RK4;
    :meth:`derivative`, :meth:`kinematics` and :meth:`aba` expose the kernels for the checks
    against Pinocchio."""

    def __init__(self, robot, environment, friction=None, disturbance=None):
        self.chain = chain_parameters(robot, friction)
        self.environment = environment
        self.env = environment_parameters(environment, robot.task_dim)
        self.disturbance = disturbance_parameters(disturbance)
        self._wall = isinstance(environment, SpringWall)
        self._human = isinstance(environment, HumanArm)
        #: No human: a placeholder row the kernels never read.
        self._no_rows = np.zeros((1, 1 + 2 * robot.task_dim))
        #: A joint-space intention's arm, mapped to the hand in compiled code (or ``None``).
        self._hchain = intention_chain(environment, robot.task_dim) if self._human else None
        self._hscratch = (None if self._hchain is None else
                          np.zeros(scratch_size(int(self._hchain[0]), robot.task_dim)))
        self._nu, self._ny = (robot.nq,), (2 * robot.nq,)
        #: The kernels' work memory, allocated once (they allocate only the new state).
        self.scratch = np.zeros(scratch_size(robot.nq, robot.task_dim))

    def _offset(self) -> float:
        return self.environment.offset if self._wall else 0.0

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
        return _rk4(self.chain, self.env, self.environment.offset if self._wall else 0.0,
                    y, t, u, h, substeps, self.scratch, self.disturbance, H)

    def observe(self, t, y):
        """``(x, ẋ, f, R_TE)`` at plant time ``t`` and state ``y`` (:func:`_observe_out`;
        a human's force by its own :meth:`HumanArm.force`, as the Pinocchio path)."""
        x, xd, f, R = _observe_out(self.chain, self.env, self._offset(), float(t), y,
                                   self.scratch)
        if self._human:
            f = self.environment.force(t, x, xd)
        return x, xd, f, R

    def derivative(self, t, y, u) -> np.ndarray:
        t = float(t)
        H = (human_rows(self.environment, [t], self._hchain, self._hscratch) if self._human
             else self._no_rows)
        return _derivative_out(self.chain, self.env, self._offset(), t,
                               np.ascontiguousarray(y, float), np.ascontiguousarray(u, float),
                               self.scratch, self.disturbance, H)

    def kinematics(self, q):
        return _kinematics_out(self.chain, np.ascontiguousarray(q, float), self.scratch)

    def aba(self, q, v, tau) -> np.ndarray:
        return _aba_out(self.chain, np.ascontiguousarray(q, float),
                        np.ascontiguousarray(v, float), np.ascontiguousarray(tau, float),
                        self.scratch)


def compiled_chain(robot, environment, friction=None, disturbance=None):
    """A :class:`CompiledChain` for this arm, environment, joint friction and disturbance
    (the caller has checked :func:`unsupported`)."""
    return CompiledChain(robot, environment, friction, disturbance)


__all__ = ["CompiledChain", "chain_parameters", "compiled_chain", "disturbance_parameters",
           "environment_parameters", "human_rows", "intention_chain", "scratch_size",
           "stage_times",
           "unsupported"]
