"""Paper B's rigid task constraints for configurations a and b, with analytic Jacobians.

`zhou-dong-li-nonfragile-hinf-torque-sensorless.txt`, Eq. (69) and §5. Sign convention: the
foundation's :class:`HolonomicConstraint` logs ``f_contact = λ``, the force the robot exerts
on the constraint along ``∇φ``; the plant applies ``−J_φᵀ λ``. Paper B writes
``τ_c = J_φᵀ f`` (Eq. 18) for the torque *on* the robot, so ``f_paper = −λ``; the desired
forces ``f_d = 10 N`` and ``6 N`` are read as the force pressed on the surface, ``λ_d``.
"""

from __future__ import annotations

import numpy as np

from forcelab.environments.constraint import HolonomicConstraint, JointLock, PlaneSurface
from forcelab.validation import finite, positive

#: The closed forms' names (:meth:`HolonomicConstraint.declare_closed_form`): the compiled
#: plant (:mod:`forcelab.plants.serial_chain`) evaluates these two constraints' formulas,
#: the same operations as the functions below, by these names.
CONFIG_A_PLANE = "zhou-config-a-plane"
CONFIG_B_CYLINDER = "zhou-config-b-cylinder"


def config_a_plane(l1: float = 1.0, l2: float = 1.0, offset: float = 1.0,
                   **kw) -> HolonomicConstraint:
    """Configuration a, Eq. (69): the end effector on the plane ``x = offset``.

    The paper writes ``φ = l1 cos q1 + l2 cos q2 − 1`` with ``q2`` the *absolute* angle of
    link 2 (that is what makes Eq. 71 consistent). The ``config-a`` robot uses *relative*
    joint angles (``q2_abs = q1 + q2``), so in its coordinates
    ``φ = l1 cos q1 + l2 cos(q1 + q2) − offset``, exactly ``x_ee − offset``: the end effector
    polishes the vertical plane ``x = offset`` (normal +x).
    """
    positive(l1, "l1 [m]"), positive(l2, "l2 [m]")
    offset = finite(offset, "plane offset [m]")

    def phi(q):
        return np.array([l1 * np.cos(q[0]) + l2 * np.cos(q[0] + q[1]) - offset])

    def jac(q):
        s1, s12 = np.sin(q[0]), np.sin(q[0] + q[1])
        return np.array([[-l1 * s1 - l2 * s12, -l2 * s12]])

    def jdv(q, v):
        w12 = v[0] + v[1]
        return np.array([-l1 * np.cos(q[0]) * v[0] ** 2 - l2 * np.cos(q[0] + q[1]) * w12 ** 2])

    return HolonomicConstraint(phi, jac, jdv, name="zhou-config-a-plane",
                               geometry=PlaneSurface((1.0, 0.0), float(offset)),
                               **kw).declare_closed_form(CONFIG_A_PLANE, (l1, l2, offset))


def config_b_cylinder(l1: float = 1.0, l2: float = 1.0, radius: float = 1.5,
                      **kw) -> HolonomicConstraint:
    """Configuration b (§5): ``φ = l1 + l2 cos q2 − radius``, a cylinder about the yaw axis.

    Joint 1 yaws, joint 2 pitches (``config-b`` robot); ``l1 + l2 cos q2`` is the end
    effector's distance from the yaw axis, so ``∇φ`` points radially outwards.
    """
    positive(l1, "l1 [m]"), positive(l2, "l2 [m]"), positive(radius, "radius [m]")

    def phi(q):
        return np.array([l1 + l2 * np.cos(q[1]) - radius])

    def jac(q):
        return np.array([[0.0, -l2 * np.sin(q[1])]])

    def jdv(q, v):
        return np.array([-l2 * np.cos(q[1]) * v[1] ** 2])

    if not abs(radius - l1) < l2:
        raise ValueError(f"the cylinder r = {radius} m is out of reach of l1 = {l1}, l2 = {l2} m")
    # φ = 0 ⇔ q2 = ±arccos((r − l1)/l2): the arm keeps the elbow-up root.
    lock = JointLock(1, float(np.arccos((radius - l1) / l2)))
    return HolonomicConstraint(phi, jac, jdv, name="zhou-config-b-cylinder", geometry=lock,
                               **kw).declare_closed_form(CONFIG_B_CYLINDER, (l1, l2, radius))
