"""An unknown load at the flange from joint torques (issue 26, part 2).

With the arm's own model known (told, or identified), what the torques show beyond it is
the load's: ten parameters of a body rigidly fixed to the end-effector frame ``E``, in
that frame (mass, first moment ``m c_E``, rotational inertia about ``E``'s origin), plus
the joints' friction where it is not known::

    τ − τ_arm(q, q̇, q̈) = Y_n(q, q̇, q̈) X_E θ_load [+ diag(q̇) b + diag(sign q̇) f_c]       (4)

``Y_n`` are the regressor's columns of the body the frame ``E`` is fixed to (Pinocchio's
joint-torque regressor, parameters about that joint's origin), and ``X_E`` the linear map
of a body's parameters from ``E`` to that joint's frame (the parallel-axis theorem in
parameter form: :func:`frame_map`, exact). The load's parameters that the motion cannot show
(with few joints after the flange's parent, some inertia components) keep the told value
(zero: no load), as in :func:`~forcelab.identification.inertial.fit`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from forcelab.identification.inertial import (base_columns, base_least_squares, parameters,
                                              rotor_torques, stacked)


def frame_map(placement: pin.SE3) -> np.ndarray:
    """``X`` (10, 10): the dynamic parameters of a body in the frame ``placement`` (child in
    parent) to the same body's in the parent frame, ``θ_parent = X θ_child``. The map is
    linear, so its columns are the differences of two transformed inertias."""
    base = pin.Inertia(1.0, np.zeros(3), np.eye(3))
    f0 = placement.act(base).toDynamicParameters()
    X = np.empty((10, 10))
    for k in range(10):
        p = base.toDynamicParameters().copy()
        p[k] += 1.0
        X[:, k] = placement.act(pin.Inertia.FromDynamicParameters(p)).toDynamicParameters() - f0
    return X


def load_columns(robot, Y) -> np.ndarray:
    """Eq. (4)'s load columns, (T nq, 10), from the stacked regressor ``Y`` of ``robot``
    (:func:`~forcelab.identification.inertial.stacked`): the regressor of a body fixed to
    the end-effector frame, its parameters in that frame."""
    frame = robot.model.frames[robot.ee_id]
    j = frame.parentJoint
    return Y[:, 10 * (j - 1): 10 * j] @ frame_map(frame.placement)


@dataclass(frozen=True)
class LoadFit:
    """Eq. (4) fitted: the load's ``mass`` [kg], centre of mass ``com`` [m] and rotational
    inertia about it ``inertia`` (3, 3) [kg m²], in the end-effector frame; ``theta`` its
    ten parameters, ``stderr`` theirs, ``identified`` which of the ten the motion showed,
    the friction fitted (``friction``: ``b`` then ``f_c`` per joint, or ``None``)."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray
    theta: np.ndarray
    stderr: np.ndarray
    identified: np.ndarray
    friction: np.ndarray | None


def fit_load(robot, Q, V, A, tau, friction: bool = True, rtol: float = 1e-9) -> LoadFit:
    """Least squares of Eq. (4): ``robot`` is the arm's model without the load (its own
    torques are subtracted), ``tau`` the measured torques (T, nq)."""
    n = robot.nq
    Y = stacked(robot, Q, V, A, friction)          # the arm's columns, then its friction
    arm = Y[:, :10 * n] @ parameters(robot, False)  # the arm's own torques, Eq. (1)
    cols = load_columns(robot, Y)
    if friction:
        cols = np.hstack([cols, Y[:, 10 * n:]])
    y = np.asarray(tau, float).reshape(-1) - arm - rotor_torques(robot, A)
    base = base_columns(cols, rtol)
    theta, stderr, identified, _, _ = base_least_squares(cols, y, base, np.zeros(cols.shape[1]))
    p = theta[:10]
    m = float(p[0])
    com = p[1:4] / m if m > 0.0 else np.full(3, np.nan)
    I_E = np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
    inertia = I_E + m * pin.skew(com) @ pin.skew(com) if m > 0.0 else I_E   # about the centre
    return LoadFit(m, com, inertia, p, stderr[:10], identified[:10],
                   theta[10:] if friction else None)
