"""Closed-form dynamics of a planar 2R arm with uniform rods, written out by hand.

Independent of Pinocchio: the textbook expressions (Spong, Hutchinson & Vidyasagar, Robot
Modeling and Control, §7.4), gravity along −y, link i of length l_i, mass m_i, centre of
mass at l_i/2 and inertia m_i l_i²/12 about it.
"""

import numpy as np

g = 9.81


def dynamics(q, v, l=(1.0, 1.0), m=(1.0, 1.0)):
    l1, l2 = l
    m1, m2 = m
    lc1, lc2 = l1 / 2, l2 / 2
    I1, I2 = m1 * l1**2 / 12, m2 * l2**2 / 12
    c1, s1, c2, s2 = np.cos(q[0]), np.sin(q[0]), np.cos(q[1]), np.sin(q[1])
    c12, s12 = np.cos(q[0] + q[1]), np.sin(q[0] + q[1])
    M = np.array([
        [I1 + m1 * lc1**2 + I2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2),
         I2 + m2 * (lc2**2 + l1 * lc2 * c2)],
        [I2 + m2 * (lc2**2 + l1 * lc2 * c2), I2 + m2 * lc2**2]])
    h = m2 * l1 * lc2 * s2
    C = np.array([[-h * v[1], -h * (v[0] + v[1])], [h * v[0], 0.0]])
    G = np.array([(m1 * lc1 + m2 * l1) * g * c1 + m2 * lc2 * g * c12, m2 * lc2 * g * c12])
    x = np.array([l1 * c1 + l2 * c12, l1 * s1 + l2 * s12])
    J = np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])
    w12 = v[0] + v[1]
    Jdv = np.array([-l1 * c1 * v[0]**2 - l2 * c12 * w12**2, -l1 * s1 * v[0]**2 - l2 * s12 * w12**2])
    return M, C, G, x, J, Jdv
