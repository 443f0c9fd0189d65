"""The wall's contact on MuJoCo: its calibration, its native law, its force and its press.

A :class:`~forcelab.environments.SpringWall` on :class:`~forcelab.plants.mujoco_plant.
MujocoPlant` is a MuJoCo contact between the tool sphere ``ee_ball`` and the plane ``wall``
(built by :mod:`forcelab.plants.mujoco_scene`). This module is what that contact *is*,
apart from the stepping: the calibrated direct ``solref`` that makes MuJoCo's soft contact
the spring–damper ``K_e δ + D δ̇`` (:func:`contact_solref`, :func:`calibrate_wall`), or
MuJoCo's own stated law (:class:`NativeContact`, :func:`set_native`); the contact force read
back from MuJoCo (:func:`wall_force`); and the quasi-static press a user identifies the
native contact's stiffness with (:func:`press_curve`, :func:`fitted_stiffness`).
:class:`CalibratedContact` and :class:`NativeContact` are the two contact parts a plant is
given (``MujocoPlant(contact=...)``, interface :data:`forcelab.plants.parts.CONTACT`).
``docs/mujoco.md`` gives the numbers.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from forcelab.validation import positive

#: Constant impedance ``d`` of the calibrated compliant contacts (small: the contact behaves
#: as the spring–damper; its added inertia is ``d/(1 − d)`` of the body's inverse weight).
WALL_IMPEDANCE = 0.01
#: Radius of the end-effector contact sphere [m]; the plane is set back by it, so contact
#: starts when the end-effector *point* reaches the wall, as on the model plant.
EE_RADIUS = 0.005

#: MuJoCo's default ``solref`` in its standard form ``(timeconst [s], dampratio [-])`` and
#: default ``solimp`` ``(d0, d_width, width [m], midpoint, power)``: the native contact's law.
NATIVE_TIMECONST, NATIVE_DAMPRATIO = 0.02, 1.0
NATIVE_SOLIMP = (0.9, 0.95, 0.001, 0.5, 2.0)
#: Coulomb friction of the native contact (``condim 3``, elliptic cone): a dry tool on a
#: machined surface (stated, not measured).
NATIVE_FRICTION = 0.5
#: Radius [m] of the native contact's tool sphere, per arm: the Panda's finger collision
#: capsules (``panda_collision.urdf``, 0.015 m); the UR5's ``ee_link`` collision box of 1 cm
#: (half its side); every other arm a point tool of :data:`EE_RADIUS`.
TOOL_RADIUS = {"panda": 0.015, "ur5": 0.005, "fr3": 0.015}
#: Per-arm time constants [s] where MuJoCo's default gives a contact more than 10× stiffer
#: than the arm's task's surface: the smallest of the 1-2-5 series (0.02, 0.05, 0.1, …) that
#: brings it within 10× (the planar 2-dof wall, 5 kN/m: 15.7× at 0.02 s, 2.6× at 0.05 s;
#: Paper C's 1 kN/m wall: 135× at 0.02 s, 22× at 0.05 s, 6.0× at 0.1 s; docs/mujoco.md).
ARM_TIMECONST = {"planar-2dof": 0.05, "vertical-2link-point-mass": 0.1}


def native_timeconst(arm: str, timeconst: float = 0.0) -> float:
    """The native contact's time constant [s] on ``arm``: ``timeconst`` where stated (> 0),
    else the arm's :data:`ARM_TIMECONST`, else MuJoCo's default :data:`NATIVE_TIMECONST`."""
    if timeconst > 0:
        return float(timeconst)
    return ARM_TIMECONST.get(arm, NATIVE_TIMECONST)


@dataclass(frozen=True)
class NativeContact:
    """MuJoCo's own soft contact for walls (``plant="mujoco-native"``), every number stated.

    ``timeconst`` [s] and ``dampratio`` [-]: the standard ``solref``; ``solimp``: MuJoCo's
    impedance ``d(r)`` (rising from 0.9 to 0.95 over the first 1 mm of penetration);
    ``friction``: ``μ`` on an elliptic cone, ``condim 3``; ``radius`` [m]: the tool sphere
    (``None``: :data:`TOOL_RADIUS` of the arm, else :data:`EE_RADIUS`). Rigid constraints
    get MuJoCo's default equality softness (``solref`` 0.02 s, 1; ``solimp`` 0.9, 0.95,
    0.001) instead of the stiffest setting (MuJoCo documentation, "Solver parameters").
    """

    timeconst: float = NATIVE_TIMECONST
    dampratio: float = NATIVE_DAMPRATIO
    solimp: tuple = field(default=NATIVE_SOLIMP)
    friction: float = NATIVE_FRICTION
    radius: float | None = None

    def __post_init__(self):
        positive(self.timeconst, "native contact timeconst [s]")
        positive(self.dampratio, "native contact dampratio")
        positive(self.friction, "native contact friction coefficient", allow_zero=True)
        if self.radius is not None:
            positive(self.radius, "native tool radius [m]")
        if len(self.solimp) != 5:
            raise ValueError(f"native solimp needs 5 numbers, not {self.solimp!r}")

    # The contact part's interface (forcelab.plants.parts.CONTACT), as the plant calls it.
    def tool_radius(self, arm: str) -> float:
        """The tool sphere's radius [m] on ``arm`` (:func:`tool_radius`)."""
        return tool_radius(self, arm)

    def rigid_dt(self, physics_dt: float | None) -> float | None:
        """``None``: rigid constraints keep MuJoCo's default equality softness."""
        return None

    def prepare(self, model) -> None:
        """Friction on elliptic cones (``condim 3``)."""
        model.opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC

    def set_stiffness(self, model, wall, stiffness: float) -> None:
        """The stated law on ``wall`` at ``stiffness`` [N/m] (:func:`set_native`, the
        factor ``stiffness / wall.stiffness`` of a schedule's step)."""
        set_native(model, self, stiffness / wall.stiffness)


@dataclass(frozen=True)
class CalibratedContact:
    """The calibrated wall (``plant="mujoco"``, the default contact part): MuJoCo's soft
    contact made the spring–damper ``K_e δ + D δ̇`` of the wall (:func:`calibrate_wall`),
    frictionless in MuJoCo (``friction = None``: the plant applies the wall's regularised
    Coulomb law), a point tool of :data:`EE_RADIUS`, rigid constraints at MuJoCo's stiffest
    stable setting for the physics step (``timeconst = 2 h``, ``h`` = ``physics_dt``, else
    1 ms)."""

    friction = None          # not a field: MuJoCo's contact is frictionless

    def tool_radius(self, arm: str) -> float:
        """:data:`EE_RADIUS` on every arm: contact starts when the end-effector point does."""
        return EE_RADIUS

    def rigid_dt(self, physics_dt: float | None) -> float:
        """The step the rigid constraints are stiffened for [s]."""
        return physics_dt or 1e-3

    def prepare(self, model) -> None:
        """Nothing: MuJoCo's default pyramidal cone (no friction rows, ``condim 1``)."""

    def set_stiffness(self, model, wall, stiffness: float) -> None:
        """The direct ``solref`` of ``stiffness`` [N/m] and the wall's damping
        (:func:`calibrate_wall`)."""
        calibrate_wall(model, stiffness, wall.damping)


def tool_radius(native: NativeContact | None, arm: str) -> float:
    """The end-effector sphere's radius [m]: :data:`EE_RADIUS` on the calibrated wall
    (``native`` ``None``); on the native contact the stated radius, else the arm's
    :data:`TOOL_RADIUS`."""
    if native is None:
        return EE_RADIUS
    if native.radius is not None:
        return native.radius
    return TOOL_RADIUS.get(arm, EE_RADIUS)


def contact_solref(stiffness: float, damping: float, invweight: float,
                   impedance: float = WALL_IMPEDANCE) -> tuple[float, float]:
    """Direct ``solref`` for a contact of ``stiffness`` [N/m] and ``damping`` [N s/m].

    MuJoCo's soft contact in the direct format gives, at constant impedance ``d`` and with
    ``Â`` the contact row's approximate inverse inertia (``efc_diagApprox``: the body's
    translational ``invweight0``), ``f = −(k' r + b' ṙ)/((1 − d) Â) − d/((1 − d) Â) r̈``
    (``R f = a_ref − a₁``, ``R = (1−d)Â/d``, ``k = k'/d``, ``b = b'/d``). Setting
    ``k' = K_e (1 − d) Â`` and ``b' = D (1 − d) Â`` gives ``f = K_e δ + D δ̇`` plus a small
    added inertia ``d/((1−d)Â)``; in statics the force is exactly ``K_e δ``.
    """
    s = (1.0 - impedance) * invweight
    return -stiffness * s, -damping * s


def wall_force(m, d, ball: int, f6: np.ndarray | None = None) -> np.ndarray:
    """World force [N] of the contacts of geom ``ball`` on the geoms it touches (on the
    wall: minus the force on the ball); ``f6``: a (6,) scratch buffer (the plant's, so that
    the per-tick read allocates none)."""
    f_w = np.zeros(3)
    n = d.ncon
    if n == 0:
        return f_w
    f6 = np.zeros(6) if f6 is None else f6
    con = d.contact               # the contacts' fields as arrays (one view each, not a
    geom1, geom2, frames = con.geom1, con.geom2, con.frame   # wrapper per contact)
    for i in range(n):
        g1 = geom1[i]
        if ball != g1 and ball != geom2[i]:
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        on_geom2 = frames[i].reshape(3, 3).T @ f6[:3]     # normal: geom1 → geom2
        f_w += on_geom2 if g1 == ball else -on_geom2
    return f_w


#: Force levels of the identification press, as fractions of the task's force level.
PRESS_LEVELS = (0.25, 0.5, 0.75, 1.0)
#: Settling time of each press level [s] and the joint damping that makes it quasi-static
#: [1/s, × the joint's diagonal inertia].
PRESS_SETTLE, PRESS_DAMPING = 1.5, 50.0


def press_curve(model, q, normal_w, force: float, levels=PRESS_LEVELS):
    """``(penetration [m], force [N])`` per level of a quasi-static press of the tool into
    the wall, on a copy of ``model`` (gravity, joint friction off; the joints damped): the
    wall is placed touching the tool at ``q``, the tool pushed by ``level × force`` [N]
    along ``normal_w`` (world, into the wall) until it settles; penetration is the tool's
    displacement along ``normal_w``, force the contact's normal force on the wall."""
    m = copy.deepcopy(model)
    m.opt.gravity[:] = 0.0
    d = mujoco.MjData(m)
    nq = len(q)
    d.qpos[:nq] = q
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    m.dof_damping[:nq] = PRESS_DAMPING * np.diag(M)[:nq]
    m.dof_frictionloss[:] = 0.0
    site, ball, wall = m.site("ee").id, m.geom("ee_ball").id, m.geom("wall").id
    n = np.asarray(normal_w, float) / np.linalg.norm(normal_w)
    x0 = d.site_xpos[site].copy()
    m.geom_pos[wall] = x0 + n * m.geom_size[ball, 0]
    jac = np.zeros((3, m.nv))
    depth, push = [], []
    for level in levels:
        for _ in range(max(1, round(PRESS_SETTLE / m.opt.timestep))):
            mujoco.mj_jacSite(m, d, jac, None, site)
            d.qfrc_applied[:] = jac.T @ (n * level * force)
            mujoco.mj_step(m, d)
        mujoco.mj_forward(m, d)
        depth.append(float(n @ (d.site_xpos[site] - x0)))
        push.append(float(n @ wall_force(m, d, ball)))
    return np.array(depth), np.array(push)


def fitted_stiffness(depth, force) -> float:
    """Least-squares slope [N/m] of ``force`` against ``depth`` (with an intercept: the
    contact's onset is not known to the one who presses)."""
    return float(np.polyfit(depth, force, 1)[0])




def calibrate_wall(model, stiffness: float, damping: float) -> None:
    """Set the calibrated wall's direct ``solref`` (:func:`contact_solref`, with the tool
    body's translational inverse weight) and its constant impedance on both geoms
    (``wall``, ``ee_ball``) of ``model``: the contact is ``stiffness`` [N/m] and
    ``damping`` [N s/m]."""
    m = model
    g = m.geom("wall").id
    body = m.geom_bodyid[m.geom("ee_ball").id]
    invweight = float(m.body_invweight0[body, 0])
    vals = contact_solref(stiffness, damping, invweight)
    m.geom_solref[g] = vals
    m.geom_solref[m.geom("ee_ball").id] = vals
    m.geom_solimp[g, :3] = m.geom_solimp[m.geom("ee_ball").id, :3] = (
        WALL_IMPEDANCE, WALL_IMPEDANCE, 0.001)


def set_native(model, contact: NativeContact, factor: float = 1.0) -> None:
    """The native contact's stated ``solref`` (standard form) and ``solimp`` on the wall
    and the tool of ``model``. A wall whose stiffness schedule steps by ``factor`` gets the
    time constant ``timeconst/√factor`` (MuJoCo's stiffness is ``∝ 1/timeconst²`` at a
    given impedance): the same stated law on a surface ``factor`` times as stiff."""
    m, c = model, contact
    tc = c.timeconst / math.sqrt(factor)
    for g in (m.geom("wall").id, m.geom("ee_ball").id):
        m.geom_solref[g] = (tc, c.dampratio)
        m.geom_solimp[g] = c.solimp
