"""Paper B's synthesis problem as data: the plant, the perturbation set and the printed gains.

`zhou-dong-li-nonfragile-hinf-torque-sensorless.txt`: Eq. (21) (our stabilisable reading and
the print), §5's gain-perturbation set (Eq. 40) and the controller gains printed in §5. They
live in the study, not in :mod:`forcelab.synthesis`, which is the paper-free LMI machinery
(``PlantMatrices``, ``GainPerturbation``, ``nonfragile_hinf_dof``, ``verify_dof``) these feed.
"""

from __future__ import annotations

import numpy as np

from forcelab.synthesis import DOFGains, GainPerturbation, PlantMatrices


def zhou_augmented_plant(leak: float = 1.0) -> PlantMatrices:
    """Our stabilisable reading of Eq. (21), in tracking-error coordinates.

    State ``ξ = [σ1, σ2, e, ė]``, ``e = q_i − q_id``: ``σ̇1 = −e`` (the paper's
    ``ė_t = y_d − y``, first row), ``σ̇2 = −leak·σ2 − ė`` (second row, made *leaky*: with
    ``leak = 0`` it is the paper's integral of the velocity error, and ``σ2 + e`` is then an
    uncontrollable integrator, so no controller can stabilise Eq. 21), ``ë = v + w`` after the
    feedback linearisation of Eq. (39). Measured ``y = ξ`` (``C = I``, as in Eq. 21). The H∞
    channel: ``w`` a matched disturbance [rad/s²] (approximation and constraint-torque errors,
    the paper's ``B e_τ`` path) to ``z = [e, ė]`` — the paper's ``ė_t`` without the reference
    feed-through ``E = [0 I]``, which would force ``γ ≥ 1`` (SPEC).
    """
    if leak <= 0:
        raise ValueError(f"leak must be > 0 (leak = 0 is the unstabilisable Eq. 21), got {leak}")
    A = np.array([[0, 0, -1, 0], [0, -leak, 0, -1], [0, 0, 0, 1], [0, 0, 0, 0]], float)
    B = np.array([[0], [0], [0], [1.0]])
    Cz = np.array([[0, 0, 1, 0], [0, 0, 0, 1.0]])
    return PlantMatrices(A, B, B.copy(), np.eye(4), Cz, name=f"zhou-augmented(leak={leak})")


def zhou_paper_plant() -> PlantMatrices:
    """Eq. (21) as printed, absolute coordinates ``x̄ = [e_t (2), q, q̇]``, channel of Eq. (63).

    ``d = [e_τ, y_d (2)]`` enters by ``[B_i R_i]``; ``z = ė_t = y_d − C x`` (``E = [0 I]``, so
    ``‖T_zd‖∞ ≥ 1``). Not stabilisable (see :func:`zhou_augmented_plant`); used to test the
    printed gains as the paper states them.
    """
    A = np.array([[0, 0, -1, 0], [0, 0, 0, -1], [0, 0, 0, 1], [0, 0, 0, 0]], float)
    B = np.array([[0], [0], [0], [1.0]])
    Bw = np.array([[0, 1, 0], [0, 0, 1], [0, 0, 0], [1.0, 0, 0]])
    Cz = np.array([[0, 0, -1, 0], [0, 0, 0, -1.0]])
    Dzw = np.array([[0, 1, 0], [0, 0, 1.0]])
    return PlantMatrices(A, B, Bw, np.eye(4), Cz, Dzw, name="zhou-eq21-as-printed")


def section5_perturbation() -> GainPerturbation:
    """§5: ``L_a = L_b = [0.3, 0.5, 0.1, −0.2]ᵀ``, ``M_a = M_b = [0.2, 0.4, −0.1, 0.3]``
    (the print says ``M_a = M_c``; ``M_c`` is given again below, so we read ``M_b``),
    ``L_c = L_d = 0.1``, ``M_c = M_d = [0.2, 0.6, 0.3, 0.5]``."""
    L = np.array([[0.3], [0.5], [0.1], [-0.2]])
    Mab = np.array([[0.2, 0.4, -0.1, 0.3]])
    Mcd = np.array([[0.2, 0.6, 0.3, 0.5]])
    return GainPerturbation(L, Mab, L.copy(), Mab.copy(), np.array([[0.1]]), Mcd,
                            np.array([[0.1]]), Mcd.copy())


ZHOU_PRINTED_GAINS = DOFGains(
    Ac=[[-10.3049, -18.5541, -1.0296, -9.5123], [-0.4121, -1.3049, 0, 0],
        [-0.3600, 0, -9.7638, -1.4081], [-0.4759, 0, -1.7485, -9.4442]],
    Bc=[[-2.4495, 3.4799, 1.7963, 3.8811], [3.8811, -2.4495, -1.7963, 3.8819],
        [1.0297, -1.0297, -1.5868, -0.5360], [3.1680, 0.1650, -4.9985, -8.7807]],
    Cc=[[-0.6980, 0.6980, -0.5111, -0.1360]],
    Dc=[[2.0889, 2.0889, -1.6513, -365.30]])
"""The gains printed in §5 (both joints), for comparison only."""
