"""A simulated human holding the end effector: an endpoint impedance toward an intended motion.

Paper D (`huang-li-yang-admittance-exoskeleton.txt`, §IV) had three subjects move the
exoskeleton's end effector "back and forth at their own intention". We model each subject's
arm as a task-space (endpoint) spring–damper pulling the hand toward the subject's intended
hand path ``x_h(t)``::

    F_h = K_h(t) (x_h(t) − x) + D_h (ẋ_h(t) − ẋ)          (force of the human ON the robot)
    f_contact = −F_h                                          (force of the robot ON the human)

The interaction acts in **task space** (at the hand, where the paper's force sensor sits);
the plant applies ``−Jᵀ f_contact = Jᵀ F_h = τ_e`` to the joints, the paper's
``F_x = J^-T τ_e`` read backwards. The arm's own inertia is lumped into the exoskeleton's
links (see the ``huang`` scenarios), so the endpoint model has no mass term.

Impedance ranges used (values of the order reported in the biomechanics literature; we
cite orders of magnitude, not a particular table):

- endpoint stiffness of the relaxed-to-moderately-cocontracted human arm in the horizontal
  or sagittal plane: a few hundred N/m, roughly 100–1000 N/m, with stiffening under
  co-contraction or voluntary force (Mussa-Ivaldi, Hogan & Bizzi, J. Neurosci. 5(10),
  1985; Perreault, Kirsch & Crago, Exp. Brain Res. 157, 2004, who also show stiffness
  rising with voluntary force);
- endpoint viscosity of order 5–30 N s/m (Tsuji, Morasso, Goto & Ito, Biol. Cybern. 72,
  1995; Perreault et al. 2004).

We use an *isotropic* stiffness ``K_h(t) I`` (the measured stiffness ellipses are
anisotropic by a factor 2–4; the scalar stiffness observer of Eqs. 7–12 estimates the
stiffness along the direction of motion, so an isotropic arm is the case it can match).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from forcelab.environments.base import CompliantEnvironment
from forcelab.references.signals import Constant, Signal, Sine, Sum, as_signal, as_signals
from forcelab.validation import as_vector, count, finite, positive


@dataclass(frozen=True)
class SmoothStep(Signal):
    """``v0 + (v1 − v0) s((t − t0)/ramp)``, ``s(u) = 3u² − 2u³`` on [0, 1]: a C¹ step.

    Used for a change of intention (an offset that shifts) and for a subject stiffening the
    arm partway through the run.
    """

    v0: float
    v1: float
    t0: float = math.inf
    ramp: float = 2.0

    def __post_init__(self):
        finite(self.v0, "smooth-step v0")
        finite(self.v1, "smooth-step v1")
        finite(self.t0, "smooth-step t0 [s] (inf: never)", allow_inf=True)
        positive(self.ramp, "smooth-step ramp duration [s]")

    def _s(self, t):
        u = (t - self.t0) / self.ramp
        if u <= 0.0:
            return 0.0, 0.0, 0.0
        if u >= 1.0:
            return 1.0, 0.0, 0.0
        r = self.ramp
        return u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u) / r, (6.0 - 12.0 * u) / r**2

    def value(self, t):
        return self.v0 + (self.v1 - self.v0) * self._s(t)[0]

    def d1(self, t):
        return (self.v1 - self.v0) * self._s(t)[1]

    def d2(self, t):
        return (self.v1 - self.v0) * self._s(t)[2]

    def sample(self, times):
        u = (times - self.t0) / self.ramp
        inside = (u > 0.0) & (u < 1.0)
        ui, r = u[inside], self.ramp
        s, ds = (u >= 1.0).astype(float), np.zeros(times.shape)
        s[inside] = ui * ui * (3.0 - 2.0 * ui)
        ds[inside] = 6.0 * ui * (1.0 - ui) / r
        return self.v0 + (self.v1 - self.v0) * s, (self.v1 - self.v0) * ds


class HumanArm(CompliantEnvironment):
    """A human arm holding the end effector: impedance ``K_h(t)``, ``D_h`` toward ``x_h(t)``.

    Parameters
    ----------
    intention : callable ``t -> (x_h, xd_h)``
        The subject's intended hand position and velocity, task frame [m, m/s].
    stiffness : float or Signal
        ``K_h(t)`` [N/m], isotropic; must stay > 0.
    damping : float
        ``D_h`` [N s/m], ≥ 0.

    Notes
    -----
    ``force`` returns the force the robot exerts on the human, ``K_h (x − x_h) + D_h (ẋ −
    ẋ_h)`` (the environment convention of :mod:`forcelab.environments`).
    """

    no_retraction = "the human holds the end effector; there is no surface to retract"

    def __init__(self, intention, stiffness, damping: float):
        if not callable(intention):
            raise ValueError("intention must be a callable t -> (x_h, xd_h)")
        if not isinstance(stiffness, Signal):
            positive(stiffness, "human stiffness K_h [N/m]")
        self.stiffness = as_signal(stiffness)
        k_min = min(self.stiffness.value(t) for t in np.arange(0.0, 600.0, 0.1))
        if not k_min > 0.0:
            raise ValueError(f"human stiffness K_h(t) must stay > 0 N/m; it reaches {k_min:.4g}")
        self.damping = positive(damping, "human damping D_h [N s/m]", allow_zero=True)
        self.intention = intention
        self._t = None                   # the time of the memo below
        self._rows: dict = {}            # prepare()'s times: (K_h, (x_h, ẋ_h))

    def check(self, robot) -> None:
        x_h, _ = self.intention(0.0)
        if np.asarray(x_h).shape != (robot.task_dim,):
            raise ValueError(f"the intention has {np.asarray(x_h).shape} components but the "
                             f"robot's task space has {robot.task_dim}")

    def stiffness_at(self, t: float) -> float:
        """True ``K_h(t)`` [N/m]."""
        return self.stiffness.value(t)

    def prepare(self, times) -> None:
        """Evaluate the time-only side, ``K_h(t)``, ``x_h(t)``, ``ẋ_h(t)``, at each of
        ``times`` at once (the MuJoCo plant's physics steps of a tick): each signal over all
        the times (:meth:`~forcelab.references.signals.Signal.sample`), the intention's
        hand path by its ``at_times`` where it has one. :meth:`force` at one of them reads
        it: the same floats it would compute."""
        times = np.asarray(times, float)
        k = self.stiffness.sample(times)[0].tolist()
        at = getattr(self.intention, "at_times", None)
        hand = at(times) if at is not None else [self.intention(t) for t in times.tolist()]
        self._rows = dict(zip(times.tolist(), zip(k, hand)))

    def force(self, t, x, xd):
        if t != self._t:    # the human's side depends on t only: RK4's stages share times
            row = self._rows.get(t)
            if row is None:
                self._t, (self._x_h, self._xd_h) = t, self.intention(t)
                self._k = self.stiffness.value(t)
            else:
                self._t, (self._k, (self._x_h, self._xd_h)) = t, row
        return self._k * (x - self._x_h) + self.damping * (xd - self._xd_h)


class JointSpaceIntention:
    """An intended hand path given as joint-angle signals, mapped through the arm's kinematics.

    ``x_h = fk(q_h(t))``, ``ẋ_h = J(q_h) q̇_h``: the subject intends a posture sequence;
    expressing it in joints keeps it inside the workspace. Uses its own copy of the robot
    (own Pinocchio data), so it never disturbs the plant's computations.
    """

    def __init__(self, robot, signals):
        self.robot = robot
        self.signals = as_signals(signals, "intention signals", robot.nq)

    def joints(self, t):
        return (np.array([s.value(t) for s in self.signals]),
                np.array([s.d1(t) for s in self.signals]))

    def __call__(self, t):
        q, qd = self.joints(t)
        return self.robot.fk(q), self.robot.jacobian(q) @ qd

    def at_times(self, times) -> list:
        """``[(x_h, ẋ_h)]`` at each of ``times``: :meth:`__call__`'s floats, its joint
        signals evaluated over all the times at once."""
        cols = [s.sample(times) for s in self.signals]
        q = np.array([c[0] for c in cols]).T.copy()
        qd = np.array([c[1] for c in cols]).T.copy()
        fk, jac = self.robot.fk, self.robot.jacobian
        return [(fk(a), jac(a) @ b) for a, b in zip(q, qd)]


@dataclass(frozen=True)
class Subject:
    """One simulated subject: the paper's Table 1 facts plus chosen arm impedance and intention.

    Stiffness [N/m]: ``stiffness`` (relaxed), rising to ``stiffness_braced`` from
    ``t_stiffen`` and back from ``t_relax`` (each over ``ramp`` s; ``t_relax = inf``: the
    subject stays braced). ``damping`` [N s/m]. Intention, per joint:
    ``q_h,i(t) = c_i + shift_i s(t − t_shift) + amplitude_i sin(ω t + phase_i)`` around the
    task's centre ``c``, ``ω = 2π/period``, ``s`` a 2-s smooth step: a change of intention
    at ``t_shift``. All chosen; the paper gives none of them.
    """

    name: str
    age: int
    mass: float
    stiffness: float
    stiffness_braced: float
    t_stiffen: float
    t_relax: float
    damping: float
    amplitude: tuple
    phase: tuple
    period: float
    shift: tuple
    t_shift: float
    ramp: float = 2.0

    def __post_init__(self):
        count(self.age, f"{self.name}: age", minimum=0)
        positive(self.mass, f"{self.name}: body mass [kg]", allow_zero=True)
        positive(self.stiffness, f"{self.name}: stiffness [N/m]")
        positive(self.stiffness_braced, f"{self.name}: stiffness_braced [N/m]")
        positive(self.damping, f"{self.name}: damping [N s/m]", allow_zero=True)
        positive(self.period, f"{self.name}: intention period [s]")
        positive(self.ramp, f"{self.name}: stiffening ramp [s]")
        for key in ("t_stiffen", "t_relax", "t_shift"):
            t = finite(getattr(self, key), f"{self.name}: {key} [s] (inf: never)", allow_inf=True)
            if t < 0:
                raise ValueError(f"{self.name}: {key} must be >= 0 s, got {t}")
        n = len(as_vector(self.amplitude, None, f"{self.name}: amplitude [rad]"))
        for key in ("phase", "shift"):
            as_vector(getattr(self, key), n, f"{self.name}: {key} [rad] (one per amplitude)")
        if not self.t_relax > self.t_stiffen:
            raise ValueError(f"{self.name}: t_relax ({self.t_relax}) must come after "
                             f"t_stiffen ({self.t_stiffen})")

    def stiffness_schedule(self) -> Signal:
        """``K_h(t)`` [N/m]: relaxed, braced from ``t_stiffen``, relaxed again from ``t_relax``."""
        dk = self.stiffness_braced - self.stiffness
        return Sum((Constant(self.stiffness), SmoothStep(0.0, dk, self.t_stiffen, self.ramp),
                    SmoothStep(0.0, -dk, self.t_relax, self.ramp)))

    def intention_signals(self, center) -> tuple:
        """Joint-space intended motion around ``center`` [rad], with the mid-run shift."""
        w = 2.0 * math.pi / self.period
        as_vector(center, len(self.amplitude), f"{self.name}: intention center [rad]")
        return tuple(SmoothStep(c, c + d, self.t_shift, 2.0) + Sine(0.0, a, w, p)
                     for c, d, a, p in zip(center, self.shift, self.amplitude, self.phase))

    def arm(self, robot, center) -> HumanArm:
        """This subject's :class:`HumanArm` on ``robot`` (intention around ``center``)."""
        return HumanArm(JointSpaceIntention(robot, self.intention_signals(center)),
                        self.stiffness_schedule(), self.damping)


def subjects() -> list[Subject]:
    """Three subjects standing in for the paper's Subjects 1–3 (Table 1: ages 24/23/22,
    54.5/56.5/62.1 kg).

    Chosen parameters, within the ranges cited in the module docstring: relaxed endpoint
    stiffness 250/320/400 N/m (heavier subject, stiffer arm), bracing mid-run to 1.6×
    (co-contraction) for about 10 s, damping 8/11/14 N s/m; intended joint amplitudes
    1.15–1.3× the robot's with phase leads of 0.2–0.4 rad, back-and-forth periods of 8/9/10 s,
    and a shift of the intended posture (±0.06–0.1 rad) mid-run.
    """
    return [
        Subject("Subject 1", 24, 54.5, 250.0, 400.0, 14.0, 24.0, 8.0, (0.40, 0.46),
                (0.25, 0.20), 8.0, (0.08, -0.06), 9.0),
        Subject("Subject 2", 23, 56.5, 320.0, 510.0, 13.0, 23.0, 11.0, (0.42, 0.48),
                (0.35, 0.30), 9.0, (-0.06, 0.08), 8.0),
        Subject("Subject 3", 22, 62.1, 400.0, 640.0, 15.0, 25.0, 14.0, (0.44, 0.50),
                (0.40, 0.35), 10.0, (0.10, 0.06), 10.0),
    ]
