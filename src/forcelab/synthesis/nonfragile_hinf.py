"""Non-fragile H∞ dynamic output feedback with a disk pole region, by LMIs (cvxpy + Clarabel).

Paper B (`zhou-dong-li-nonfragile-hinf-torque-sensorless.txt`), Eqs. (21), (39)–(56); the
printed LMI (49) is garbled, the derivation we implement is in ``docs/zhou.md``. In short:

1. *Nominal synthesis* (Gahinet–Chilali / Scherer change of variables): with
   ``P = [[Y, N], [Nᵀ, ·]]``, ``P⁻¹ = [[X, M], [Mᵀ, ·]]``, ``M Nᵀ = I − XY``, the bounded-real
   and disk-region LMIs become linear in ``X, Y, Â, B̂, Ĉ, D̂``; the controller is recovered by
   Eqs. (53)–(56).
2. *Non-fragility*: the additive gain perturbations ``ΔA_c = L_a F_a M_a`` etc. (Eqs. 40–41)
   make the closed-loop matrix ``A_cl + Σ_k H_k F_k E_k``; Lemma 1 (Eq. 44) bounds each term
   by ``ε_k⁻¹ P H_k H_kᵀ P + ε_k E_kᵀ E_k`` and a Schur complement (Lemma 2) makes the robust
   bounded-real and robust disk conditions LMIs. After the change of variables the terms
   ``N L_a``, ``N L_b`` and ``M_a Mᵀ``, ``M_c Mᵀ`` are bilinear, so step 2 alternates two
   convex problems: robust *analysis* (``P, ε`` free, gains fixed) and robust *synthesis*
   (gains, ``ε`` free, ``P`` fixed), each non-increasing the certified ``γ``.
3. The final certificate is the robust analysis LMI; :func:`verify_dof` then checks the gains
   independently (eigenvalues and H∞ norms of sampled perturbed loops). Gains that fail are
   never returned.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Callable, NamedTuple

import numpy as np

from forcelab.synthesis.hinf_norm import hinf_norm, hinf_norm_below
from forcelab.synthesis.solvers import SolverFailure, solve


def _mat(v, name) -> np.ndarray:
    a = np.array(v, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a finite 2-D matrix, got shape {a.shape}")
    return a


class SynthesisError(ValueError):
    """The LMI was infeasible, the solver failed, or the gains failed verification."""


# ------------------------------------------------------------------ problem data
@dataclass(frozen=True)
class PlantMatrices:
    """``ẋ = A x + B v + B_w w``, ``y = C_y x``, ``z = C_z x + D_zw w`` (one subsystem)."""

    A: np.ndarray
    B: np.ndarray
    Bw: np.ndarray
    Cy: np.ndarray
    Cz: np.ndarray
    Dzw: np.ndarray | None = None
    name: str = ""

    def __post_init__(self):
        A = _mat(self.A, "A")
        n = A.shape[0]
        if A.shape != (n, n):
            raise ValueError(f"A must be square, got {A.shape}")
        B, Bw, Cy, Cz = (_mat(getattr(self, k), k) for k in ("B", "Bw", "Cy", "Cz"))
        for k, m, ax in (("B", B, 0), ("Bw", Bw, 0), ("Cy", Cy, 1), ("Cz", Cz, 1)):
            if m.shape[ax] != n:
                raise ValueError(f"{k} has shape {m.shape}: its {'rows' if ax == 0 else 'columns'}"
                                 f" must match A ({n})")
        D = np.zeros((Cz.shape[0], Bw.shape[1])) if self.Dzw is None else _mat(self.Dzw, "Dzw")
        if D.shape != (Cz.shape[0], Bw.shape[1]):
            raise ValueError(f"Dzw must have shape {(Cz.shape[0], Bw.shape[1])}, got {D.shape}")
        for k, v in (("A", A), ("B", B), ("Bw", Bw), ("Cy", Cy), ("Cz", Cz), ("Dzw", D)):
            object.__setattr__(self, k, v)

    @property
    def n(self) -> int:
        return self.A.shape[0]

    @property
    def sizes(self) -> tuple:
        """``(n, m_u, p_y)``: states, control inputs, measurements."""
        return self.n, self.B.shape[1], self.Cy.shape[0]


@dataclass(frozen=True)
class GainPerturbation:
    """Additive controller-gain perturbations, Eq. (40): ``ΔA_c = L_a F_a M_a`` etc., ``FᵀF ≤ I``."""

    La: np.ndarray
    Ma: np.ndarray
    Lb: np.ndarray
    Mb: np.ndarray
    Lc: np.ndarray
    Mc: np.ndarray
    Ld: np.ndarray
    Md: np.ndarray

    def __post_init__(self):
        for k in ("La", "Ma", "Lb", "Mb", "Lc", "Mc", "Ld", "Md"):
            object.__setattr__(self, k, _mat(getattr(self, k), k))

    def pairs(self):
        """``(L, M)`` of ``A_c, B_c, C_c, D_c`` in that order."""
        return ((self.La, self.Ma), (self.Lb, self.Mb), (self.Lc, self.Mc), (self.Ld, self.Md))

    def f_shapes(self):
        """Shapes of ``F_a, F_b, F_c, F_d``."""
        return [(L.shape[1], M.shape[0]) for L, M in self.pairs()]

    def check(self, n: int, m: int, p: int) -> None:
        want = ((n, n), (n, p), (m, n), (m, p))
        for (L, M), (r, c), k in zip(self.pairs(), want, "abcd"):
            if L.shape[0] != r or M.shape[1] != c or L.shape[1] != M.shape[0]:
                raise ValueError(f"perturbation L_{k} {L.shape}, M_{k} {M.shape} do not make a "
                                 f"{r}x{c} gain perturbation with a square F")

    @classmethod
    def none(cls, n: int, m: int, p: int) -> "GainPerturbation":
        """No perturbation (zero ``L``)."""
        z = np.zeros
        return cls(z((n, 1)), z((1, n)), z((n, 1)), z((1, p)), z((m, 1)), z((1, n)), z((m, 1)),
                   z((1, p)))


@dataclass(frozen=True)
class DiskRegion:
    """Pole region ``D(q, r) = {s : |s − centre| < radius}``; Paper B's ``q`` is the centre."""

    centre: float
    radius: float

    def __post_init__(self):
        if not np.isfinite(self.centre) or not np.isfinite(self.radius) or self.radius <= 0:
            raise ValueError(f"disk region needs a finite centre and radius > 0, got "
                             f"centre={self.centre}, radius={self.radius}")
        if self.centre + self.radius > 0:
            raise ValueError(f"disk D(q={self.centre}, r={self.radius}) reaches the right half "
                             "plane: centre + radius must be <= 0 for stability")

    def contains(self, eigs, tol: float = 0.0) -> bool:
        return bool(np.all(np.abs(np.asarray(eigs) - self.centre) < self.radius * (1 + tol)))


@dataclass(frozen=True)
class DOFGains:
    """``ẋ_c = A_c x_c + B_c y``, ``v = C_c x_c + D_c y`` (Eq. 39)."""

    Ac: np.ndarray
    Bc: np.ndarray
    Cc: np.ndarray
    Dc: np.ndarray

    def __post_init__(self):
        for k in ("Ac", "Bc", "Cc", "Dc"):
            a = _mat(getattr(self, k), k)
            a.setflags(write=False)
            object.__setattr__(self, k, a)

    def perturbed(self, pert: GainPerturbation, Fa, Fb, Fc, Fd) -> "DOFGains":
        """``A_c + L_a F_a M_a`` etc."""
        d = [L @ np.atleast_2d(F) @ M for (L, M), F in zip(pert.pairs(), (Fa, Fb, Fc, Fd))]
        return DOFGains(self.Ac + d[0], self.Bc + d[1], self.Cc + d[2], self.Dc + d[3])


@dataclass(frozen=True)
class DOFSynthesis:
    """A verified non-fragile H∞ DOF controller and its LMI certificate."""

    gains: DOFGains
    X: np.ndarray
    Y: np.ndarray
    M: np.ndarray
    N: np.ndarray
    gamma: float
    status: str
    eps_hinf: tuple
    eps_disk: tuple
    region: DiskRegion
    gamma_history: tuple
    P: np.ndarray | None = field(repr=False, default=None)
    routes: tuple = ()
    settings: dict = field(default_factory=dict)
    verification: "Verification" = field(repr=False, default=None)

    @property
    def certificate(self) -> tuple | None:
        """``(P, ε, δ)`` of the robust LMIs (Lemma 1 + Schur) at ``γ``, or None."""
        return None if self.P is None else (self.P, self.eps_hinf, self.eps_disk)

    @classmethod
    def from_certificate(cls, gains: DOFGains, P, gamma, eps_hinf, eps_disk, region, **kw):
        """The synthesis result from its gains and certificate (``X, M`` from ``P⁻¹``)."""
        P = np.array(P, dtype=float)
        n = P.shape[0] - gains.Ac.shape[0]
        Q = np.linalg.inv(P)
        return cls(gains, Q[:n, :n], P[:n, :n], Q[:n, n:], P[:n, n:], float(gamma),
                   kw.pop("status", ""), tuple(eps_hinf), tuple(eps_disk), region,
                   tuple(kw.pop("gamma_history", ())), P=P, **kw)


# ------------------------------------------------------------------ closed loop
def closed_loop(plant: PlantMatrices, g: DOFGains):
    """``(A_cl, B_cl, C_cl, D_cl)`` of plant + controller, state ``[x, x_c]``."""
    A, B, Bw, Cy, Cz, D = plant.A, plant.B, plant.Bw, plant.Cy, plant.Cz, plant.Dzw
    nc = g.Ac.shape[0]
    Acl = np.block([[A + B @ g.Dc @ Cy, B @ g.Cc], [g.Bc @ Cy, g.Ac]])
    Bcl = np.vstack([Bw, np.zeros((nc, Bw.shape[1]))])
    Ccl = np.hstack([Cz, np.zeros((Cz.shape[0], nc))])
    return Acl, Bcl, Ccl, D


def uncertainty_blocks(plant: PlantMatrices, pert: GainPerturbation, nc: int):
    """``[(H_k, E_k)]`` with ``ΔA_cl = Σ H_k F_k E_k`` for ``k = a, b, c, d``."""
    n, B, Cy = plant.n, plant.B, plant.Cy
    (La, Ma), (Lb, Mb), (Lc, Mc), (Ld, Md) = pert.pairs()
    zx = lambda r: np.zeros((r, n))  # noqa: E731
    zc = lambda r: np.zeros((r, nc))  # noqa: E731
    return [
        (np.vstack([zx(La.shape[1]).T, La]), np.hstack([zx(Ma.shape[0]), Ma])),
        (np.vstack([zx(Lb.shape[1]).T, Lb]), np.hstack([Mb @ Cy, zc(Mb.shape[0])])),
        (np.vstack([B @ Lc, zc(Lc.shape[1]).T]), np.hstack([zx(Mc.shape[0]), Mc])),
        (np.vstack([B @ Ld, zc(Ld.shape[1]).T]), np.hstack([Md @ Cy, zc(Md.shape[0])])),
    ]


# ------------------------------------------------------------------ LMIs
_MARGIN = 1e-7
#: ``X − Y⁻¹ ⪰ s I`` in the nominal step (normalised coordinates, where ``X, Y`` are O(1)).
_SEPARATION = 0.1


def _sym(S):
    import cvxpy as cp

    return (S + S.T) / 2 if isinstance(S, cp.Expression) else (S + S.T) / 2


class _Ops(NamedTuple):
    """How to assemble a block matrix: with numpy (numbers) or cvxpy (expressions)."""

    bmat: Callable
    hstack: Callable
    diag: Callable         # a diagonal matrix from a list of vectors


_NUMPY = _Ops(np.block, np.hstack, lambda parts: np.diag(np.concatenate(parts)))


def _cvxpy_ops() -> _Ops:
    import cvxpy as cp

    return _Ops(cp.bmat, cp.hstack, lambda parts: cp.diag(cp.hstack(parts)))


def _robust_matrices(PA, P, Bcl_P, Ccl, D, gamma, blocks, PH, eps, dels, region, ops: _Ops):
    """The robust bounded-real and disk matrices (Lemma 1 + Schur), each ``≺ 0`` for the
    certificate to hold; numbers or cvxpy expressions alike (``ops``)."""
    n2 = P.shape[0]
    nw, nz = D.shape[1], D.shape[0]
    EtE = sum(e * (E.T @ E) for e, (_, E) in zip(eps, blocks))
    DtE = sum(d * (E.T @ E) for d, (_, E) in zip(dels, blocks))
    PHs = ops.hstack(PH)
    k = PHs.shape[1]
    epsI = ops.diag([e * np.ones(H.shape[1]) for e, (H, _) in zip(eps, blocks)])
    delI = ops.diag([d * np.ones(H.shape[1]) for d, (H, _) in zip(dels, blocks)])
    Z = np.zeros
    brl = ops.bmat([
        [PA + PA.T + EtE, Bcl_P, Ccl.T, PHs],
        [Bcl_P.T, -gamma * np.eye(nw), D.T, Z((nw, k))],
        [Ccl, D, -gamma * np.eye(nz), Z((nz, k))],
        [PHs.T, Z((k, nw)), Z((k, nz)), -epsI]])
    c, r = region.centre, region.radius
    PAc = PA - c * P
    disk = ops.bmat([
        [-r * P + DtE, PAc.T, Z((n2, k))],
        [PAc, -r * P, PHs],
        [Z((k, n2)), PHs.T, -delI]])
    return brl, disk


def _robust_lmis(PA, P, Bcl_P, Ccl, D, gamma, blocks, PH, eps, dels, region):
    """Robust bounded-real and disk LMIs (Lemma 1 + Schur), all terms given as expressions."""
    brl, disk = _robust_matrices(PA, P, Bcl_P, Ccl, D, gamma, blocks, PH, eps, dels, region,
                                 _cvxpy_ops())
    return [_sym(brl) << -_MARGIN * np.eye(brl.shape[0]),
            _sym(disk) << -_MARGIN * np.eye(disk.shape[0])]


def _solve(prob, what: str, log: list) -> str:
    """One LMI solve by :func:`forcelab.synthesis.solvers.solve`; the route is appended to
    ``log``. Every result is re-checked by the robust analysis LMI and then by
    :func:`verify_dof`, so a loose solve cannot pass unverified."""
    try:
        status, route = solve(prob, what)
    except SolverFailure as exc:
        raise SynthesisError(str(exc)) from None
    log.append(route.label)
    return status


def _nominal_synthesis(plant, region, gain_bound, log, separation=_SEPARATION, gamma_fix=None,
                       reg=0.0):
    """Step 1: Gahinet–Chilali change of variables; returns gains recovered by (53)–(56).

    ``[[X − sI, I], [I, Y]] ⪰ 0`` (``X − Y⁻¹ ⪰ sI``, ``s = separation``) keeps ``N = I − XY``
    away from singular: at the γ-optimum the plain problem drives ``X → Y⁻¹``, the gains
    recovered through ``N⁻¹`` then blow up and depend on the solver's last bits (the cause of
    the kernel-dependent designs and failures, ``docs/zhou.md``).
    """
    import cvxpy as cp

    n, m, p = plant.sizes
    A, B, Bw, Cy, Cz, D = plant.A, plant.B, plant.Bw, plant.Cy, plant.Cz, plant.Dzw
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    Ah, Bh = cp.Variable((n, n)), cp.Variable((n, p))
    Ch, Dh = cp.Variable((m, n)), cp.Variable((m, p))
    g = cp.Variable(nonneg=True)
    I = np.eye(n)
    Acal = cp.bmat([[A @ X + B @ Ch, A + B @ Dh @ Cy], [Ah, Y @ A + Bh @ Cy]])
    Pcal = cp.bmat([[X, I], [I, Y]])
    Bcal = cp.vstack([Bw, Y @ Bw])
    Ccal = cp.hstack([Cz @ X, Cz])
    nw, nz = D.shape[1], D.shape[0]
    brl = cp.bmat([[Acal + Acal.T, Bcal, Ccal.T], [Bcal.T, -g * np.eye(nw), D.T],
                   [Ccal, D, -g * np.eye(nz)]])
    c, r = region.centre, region.radius
    Ac_ = Acal - c * Pcal
    disk = cp.bmat([[-r * Pcal, Ac_.T], [Ac_, -r * Pcal]])
    Psep = cp.bmat([[X - separation * I, I], [I, Y]])
    cons = [_sym(Psep) >> 0,
            _sym(brl) << -_MARGIN * np.eye(brl.shape[0]),
            _sym(disk) << -_MARGIN * np.eye(2 * n * 2)]
    cons += [cp.abs(V) <= gain_bound for V in (Ah, Bh, Ch, Dh)]
    if gamma_fix is None:
        obj = cp.Minimize(g + reg * (cp.trace(X) + cp.trace(Y)))
    else:
        cons.append(g <= gamma_fix)
        obj = cp.Minimize(cp.trace(X) + cp.trace(Y))
    _solve(cp.Problem(obj, cons), "nominal DOF synthesis (change of variables)", log)
    Xv, Yv = X.value, Y.value
    M = np.eye(n)
    N = (np.eye(n) - Xv @ Yv).T          # M Nᵀ = I − XY with M = I
    return recover_gains(plant, Xv, Yv, M, N, Ah.value, Bh.value, Ch.value, Dh.value)


def recover_gains(plant, X, Y, M, N, Ah, Bh, Ch, Dh) -> DOFGains:
    """Eqs. (53)–(56): controller gains from the change-of-variables matrices."""
    A, B, Cy = plant.A, plant.B, plant.Cy
    Dc = Dh
    MinvT = np.linalg.inv(M).T
    Ninv = np.linalg.inv(N)
    Cc = (Ch - Dc @ Cy @ X) @ MinvT
    Bc = Ninv @ (Bh - Y @ B @ Dc)
    Ac = Ninv @ (Ah - Y @ (A + B @ Dc @ Cy) @ X - N @ Bc @ Cy @ X - Y @ B @ Cc @ M.T) @ MinvT
    return DOFGains(Ac, Bc, Cc, Dc)


def change_of_variables(plant, g: DOFGains, X, Y, M, N):
    """``(Â, B̂, Ĉ, D̂)`` of given gains (the map Eqs. 53–56 invert)."""
    A, B, Cy = plant.A, plant.B, plant.Cy
    Dh = g.Dc
    Ch = g.Dc @ Cy @ X + g.Cc @ M.T
    Bh = Y @ B @ g.Dc + N @ g.Bc
    Ah = Y @ (A + B @ g.Dc @ Cy) @ X + N @ g.Bc @ Cy @ X + Y @ B @ g.Cc @ M.T + N @ g.Ac @ M.T
    return Ah, Bh, Ch, Dh


def _robust_analysis(plant, pert, g: DOFGains, region, log):
    """Step 2: fixed gains; ``P, ε, δ, γ`` free. Returns ``(γ, P, ε, δ, status)``."""
    import cvxpy as cp

    Acl, Bcl, Ccl, D = closed_loop(plant, g)
    blocks = uncertainty_blocks(plant, pert, g.Ac.shape[0])
    n2 = Acl.shape[0]
    P = cp.Variable((n2, n2), symmetric=True)
    eps = cp.Variable(4, pos=True)
    dels = cp.Variable(4, pos=True)
    gam = cp.Variable(nonneg=True)
    cons = [P >> _MARGIN * np.eye(n2)]
    cons += _robust_lmis(P @ Acl, P, P @ Bcl, Ccl, D, gam, blocks, [P @ H for H, _ in blocks],
                         [eps[i] for i in range(4)], [dels[i] for i in range(4)], region)
    status = _solve(cp.Problem(cp.Minimize(gam), cons), "robust analysis (Lemma 1 + Schur)", log)
    return float(gam.value), _sym(P.value), eps.value.copy(), dels.value.copy(), status


def _robust_synthesis(plant, pert, P, region, nc, gain_bound, log):
    """Step 3: fixed ``P``; gains, ``ε, δ, γ`` free (affine in the gains)."""
    import cvxpy as cp

    n, m, p = plant.sizes
    A, B, Bw, Cy, Cz, D = plant.A, plant.B, plant.Bw, plant.Cy, plant.Cz, plant.Dzw
    Ac, Bc = cp.Variable((nc, nc)), cp.Variable((nc, p))
    Cc, Dc = cp.Variable((m, nc)), cp.Variable((m, p))
    Acl = cp.bmat([[A + B @ Dc @ Cy, B @ Cc], [Bc @ Cy, Ac]])
    Bcl = np.vstack([Bw, np.zeros((nc, Bw.shape[1]))])
    Ccl = np.hstack([Cz, np.zeros((Cz.shape[0], nc))])
    blocks = uncertainty_blocks(plant, pert, nc)
    eps = cp.Variable(4, pos=True)
    dels = cp.Variable(4, pos=True)
    gam = cp.Variable(nonneg=True)
    cons = _robust_lmis(P @ Acl, P, P @ Bcl, Ccl, D, gam, blocks, [P @ H for H, _ in blocks],
                        [eps[i] for i in range(4)], [dels[i] for i in range(4)], region)
    cons += [cp.abs(V) <= gain_bound for V in (Ac, Bc, Cc, Dc)]
    _solve(cp.Problem(cp.Minimize(gam), cons), "robust synthesis (fixed P)", log)
    return DOFGains(Ac.value, Bc.value, Cc.value, Dc.value)


def nonfragile_hinf_dof(plant_matrices: PlantMatrices, perturbation: GainPerturbation,
                        gamma: float | None, region: DiskRegion, iterations: int = 10,
                        gain_bound: float = 1e3, n_samples: int = 1000, seed: int = 0,
                        nominal_shrink: float = 1.0, regularisation: float = 1e-2) -> DOFSynthesis:
    """Synthesise and verify a non-fragile H∞ dynamic-output-feedback controller.

    Parameters
    ----------
    plant_matrices : PlantMatrices
        The augmented subsystem, e.g. :func:`forcelab.studies.zhou.problem.zhou_augmented_plant`.
    perturbation : GainPerturbation
        ``L_k, M_k`` of Eq. (40).
    gamma : float or None
        Required H∞ level; ``None`` minimises it. The result's ``gamma`` is the *certified*
        level (robust analysis LMI), which must be ``<= gamma``.
    region : DiskRegion
        ``D(q, r)`` for the closed-loop eigenvalues (every perturbation included).
    iterations : int
        Analysis/synthesis alternations after the nominal start (stops early on no progress).
    gain_bound : float
        Bound on every entry of the LMI variables ``Â..D̂`` and the gains (keeps them finite).
    n_samples, seed
        Random perturbations checked by :func:`verify_dof`.

    Raises
    ------
    SynthesisError
        With the solver status when an LMI is infeasible or the solver fails, when the
        certified ``γ`` exceeds the requested one, or when verification fails.

    Warnings the LMI solves raise (cvxpy's "Solution may be inaccurate") are caught and
    appended to the result's ``status``, never printed: every result is verified
    independently afterwards.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = _nonfragile_hinf_dof(plant_matrices, perturbation, gamma, region, iterations,
                                   gain_bound, n_samples, seed, nominal_shrink, regularisation)
    notes = sorted({str(w.message).split(".")[0] for w in caught})
    if notes:
        object.__setattr__(res, "status", res.status + "; solver warnings: " + "; ".join(notes))
    return res


def _nonfragile_hinf_dof(plant_matrices, perturbation, gamma, region, iterations, gain_bound,
                         n_samples, seed, nominal_shrink, regularisation) -> DOFSynthesis:
    """The synthesis itself (see :func:`nonfragile_hinf_dof`)."""
    if not isinstance(plant_matrices, PlantMatrices):
        raise ValueError("plant_matrices must be a PlantMatrices")
    if not isinstance(region, DiskRegion):
        raise ValueError("region must be a DiskRegion")
    if gamma is not None and not (np.isfinite(gamma) and gamma > 0):
        raise ValueError(f"gamma must be > 0 or None, got {gamma}")
    n, m, p = plant_matrices.sizes
    perturbation.check(n, m, p)
    omega = abs(region.centre) if region.centre != 0 else region.radius
    plant_s, pert_s, region_s, S, W = _normalise(plant_matrices, perturbation, region, omega)
    attempts = [(nominal_shrink, regularisation)] + [a for a in _FALLBACKS
                                                      if a != (nominal_shrink, regularisation)]
    errors = []
    for shrink, reg in attempts:
        log: list[str] = []
        try:
            best = _alternate(plant_s, pert_s, region_s, shrink, reg, iterations, gain_bound, log)
        except SynthesisError as exc:
            errors.append(f"(shrink={shrink}, reg={reg}): {exc}")
            continue
        gam, P, eps, dels, status, g, history = best
        if gamma is not None and gam > gamma:
            errors.append(f"(shrink={shrink}, reg={reg}): certified level {gam:.6g} > {gamma}")
            continue
        break
    else:
        raise SynthesisError("non-fragile H∞ DOF synthesis failed"
                             + (f" for gamma = {gamma}" if gamma is not None else "")
                             + "; attempts: " + "; ".join(errors))

    settings = {"nominal_shrink": shrink, "regularisation": reg, "separation": _SEPARATION,
                "iterations": iterations, "gain_bound": gain_bound, "margin": _MARGIN}
    res = DOFSynthesis.from_certificate(
        _denormalise(g, omega, W), S @ P @ S / omega, gam, eps, dels, region, status=status,
        gamma_history=history, routes=tuple(dict.fromkeys(log)), settings=settings)
    ver = verify_dof(plant_matrices, res.gains, perturbation, gam if gamma is None else gamma,
                     region, n_samples=n_samples, seed=seed, certificate=res.certificate)
    if not ver.passed:
        raise SynthesisError(f"synthesised gains failed verification: {ver.summary()}")
    object.__setattr__(res, "verification", ver)
    return res


# Nominal-start settings tried in turn when Clarabel stalls on the degenerate nominal LMI.
_FALLBACKS = ((1.0, 1e-2), (0.9, 1e-2), (1.0, 1e-3), (0.9, 1e-3), (1.0, 1e-1), (0.8, 1e-1))


def _alternate(plant_s, pert_s, region_s, shrink, reg, iterations, gain_bound, log):
    """Nominal start, then robust analysis / robust synthesis alternation; the best certificate
    (``P`` in the normalised coordinates). The solver routes used are appended to ``log``."""
    n = plant_s.n
    g = _nominal_synthesis(plant_s, DiskRegion(region_s.centre, shrink * region_s.radius),
                           gain_bound, log, reg=reg)
    best, history = None, []
    for it in range(iterations + 1):
        try:
            gam, P, eps, dels, status = _robust_analysis(plant_s, pert_s, g, region_s, log)
        except SynthesisError:
            if best is None:
                raise
            break
        history.append(gam)
        if best is None or gam < best[0]:
            best = (gam, P, eps, dels, status, g)
        if it == iterations or (len(history) > 1 and history[-2] - gam < 1e-3 * gam):
            break
        try:
            g = _robust_synthesis(plant_s, pert_s, P, region_s, n, gain_bound, log)
        except SynthesisError:
            break
    return best + (tuple(history),)


def _normalise(plant, pert, region, omega):
    """Time scale ``τ = ω t``, state scaling ``x = T x̃``, output scaling ``y = W ỹ`` (exact).

    Only for the solver's conditioning: ``T_i = ω^{−d_i−1}`` with ``d_i`` the number of
    integrations from the input to state ``i`` and ``W`` the row norms of ``C_y T``. Gains map
    back by :func:`_denormalise`; ``L_a, L_b`` scale by ``1/ω``, ``M_b, M_d`` by ``W``.
    Returns the normalised data, ``S = diag(T⁻¹, I)`` and ``W``.
    """
    n = plant.n
    d = np.full(n, n, float)
    K = plant.B.copy()
    for j in range(n):
        hit = (np.abs(K).sum(axis=1) > 1e-12) & (d == n)
        d[hit] = j
        K = plant.A @ K
    T = np.diag(omega ** (-d - 1))
    Ti = np.diag(omega ** (d + 1))
    W = np.linalg.norm(plant.Cy @ T, axis=1)
    W = np.where(W > 0, W, 1.0)
    ps = PlantMatrices(Ti @ plant.A @ T / omega, Ti @ plant.B / omega, Ti @ plant.Bw / omega,
                       (plant.Cy @ T) / W[:, None], plant.Cz @ T, plant.Dzw,
                       plant.name + " (normalised)")
    qs = GainPerturbation(pert.La / omega, pert.Ma, pert.Lb / omega, pert.Mb * W, pert.Lc,
                          pert.Mc, pert.Ld, pert.Md * W)
    S = np.block([[Ti, np.zeros((n, n))], [np.zeros((n, n)), np.eye(n)]])
    return ps, qs, DiskRegion(region.centre / omega, region.radius / omega), S, W


def _denormalise(g: DOFGains, omega, W) -> DOFGains:
    return DOFGains(omega * g.Ac, omega * g.Bc / W, g.Cc, g.Dc / W)


# ------------------------------------------------------------------ verification
@dataclass(frozen=True)
class Verification:
    """What :func:`verify_dof` measured."""

    passed: bool
    gamma: float
    region: DiskRegion
    nominal_norm: float
    nominal_norm_scipy: float
    vertex_norms: tuple
    worst_norm: float
    worst_radius: float
    n_checked: int
    n_failed_eig: int
    n_failed_norm: int
    tol: float
    max_spectral_abscissa: float
    certificate_margin: float | None = None

    def summary(self) -> str:
        return (f"passed={self.passed}: γ={self.gamma:.5g}, nominal ‖T‖∞={self.nominal_norm:.5g} "
                f"(scipy sweep {self.nominal_norm_scipy:.5g}), worst sampled ‖T‖∞="
                f"{self.worst_norm:.5g}, worst |λ−q|/r={self.worst_radius:.4f}, "
                f"max Re λ={self.max_spectral_abscissa:.4g}, eig failures "
                f"{self.n_failed_eig}/{self.n_checked}, norm failures "
                f"{self.n_failed_norm}/{self.n_checked}"
                + ("" if self.certificate_margin is None else
                   f", certificate LMIs' largest scaled eigenvalue {self.certificate_margin:.3g}"
                   " (must be < 0)"))


def _random_contraction(rng, shape):
    """A random matrix with spectral norm ≤ 1 (uniform norm in [0, 1])."""
    F = rng.normal(size=shape)
    return F / np.linalg.norm(F, 2) * rng.uniform(0.0, 1.0)


def certificate_margin(plant: PlantMatrices, gains: DOFGains, perturbation: GainPerturbation,
                       gamma: float, region: DiskRegion, certificate) -> float:
    """The largest eigenvalue of the robust LMIs evaluated at a stored certificate ``(P, ε, δ)``.

    Lemma 1 + Schur (Eq. 44): if the robust bounded-real and robust disk matrices are negative
    definite at ``(P, ε, δ, γ)``, every perturbation ``‖F_k‖ ≤ 1`` keeps the poles in the
    disk and ``‖T_zw‖∞ < γ``: a proof, where the sampling of :func:`verify_dof` is evidence.
    No solver: each matrix is assembled in floating point and scaled by its diagonal
    (``D M D`` with ``D = |diag M|^{-1/2}``, a congruence, so definiteness is unchanged and the
    eigenvalue is relative to O(1) entries, not to the raw spread of ``P``). Negative: holds.
    """
    P, eps, dels = (np.asarray(c, dtype=float) for c in certificate)
    Acl, Bcl, Ccl, D = closed_loop(plant, gains)
    blocks = uncertainty_blocks(plant, perturbation, gains.Ac.shape[0])
    brl, disk = _robust_matrices(P @ Acl, P, P @ Bcl, Ccl, D, gamma, blocks,
                                 [P @ H for H, _ in blocks], eps, dels, region, _NUMPY)
    return max(_scaled_max_eig(brl), _scaled_max_eig(disk), _scaled_max_eig(-P))


def _scaled_max_eig(M) -> float:
    M = (M + M.T) / 2
    d = np.abs(np.diag(M))
    d = 1.0 / np.sqrt(np.where(d > 0, d, 1.0))
    return float(np.linalg.eigvalsh(d[:, None] * M * d[None, :])[-1])


def verify_dof(plant: PlantMatrices, gains: DOFGains, perturbation: GainPerturbation,
               gamma: float, region: DiskRegion, n_samples: int = 1000, seed: int = 0,
               tol: float = 1e-6, certificate=None) -> Verification:
    """Check gains independently of the LMI derivation.

    For the nominal gains, the 16 vertices ``F_k = ±I`` and ``n_samples`` random ``F_k`` with
    ``‖F_k‖ ≤ 1``: every closed-loop eigenvalue lies in ``region`` and the closed-loop H∞
    norm from ``w`` to ``z`` is ``≤ γ(1 + tol)`` (Hamiltonian test; the nominal and vertex
    norms are computed by Hamiltonian bisection, the nominal one cross-checked against a
    dense ``scipy.signal`` frequency sweep). With ``certificate = (P, ε, δ)`` the robust LMIs
    must also hold at it (:func:`certificate_margin` < 0).
    """
    rng = np.random.default_rng(seed)
    shapes = perturbation.f_shapes()
    cases = [[np.zeros(s) for s in shapes]]
    for signs in np.ndindex(*(2,) * 4):
        cases.append([(1.0 if b else -1.0) * np.eye(*s) for b, s in zip(signs, shapes)])
    n_vert = len(cases) - 1
    cases += [[_random_contraction(rng, s) for s in shapes] for _ in range(n_samples)]
    fail_eig = fail_norm = 0
    worst_r, worst_norm, max_re = 0.0, 0.0, -np.inf
    norms = []
    for j, Fs in enumerate(cases):
        g = gains.perturbed(perturbation, *Fs)
        Acl, Bcl, Ccl, D = closed_loop(plant, g)
        eig = np.linalg.eigvals(Acl)
        max_re = max(max_re, float(np.max(eig.real)))
        rad = float(np.max(np.abs(eig - region.centre)) / region.radius)
        worst_r = max(worst_r, rad)
        if rad >= 1.0 + tol:
            fail_eig += 1
        if np.max(eig.real) >= 0:
            fail_norm += 1
            worst_norm = np.inf
            norms.append(np.inf)
            continue
        if j <= n_vert:
            nrm = hinf_norm(Acl, Bcl, Ccl, D)
            norms.append(nrm)
            worst_norm = max(worst_norm, nrm)
            if nrm > gamma * (1 + tol):
                fail_norm += 1
        elif not hinf_norm_below(Acl, Bcl, Ccl, D, gamma * (1 + tol)):
            fail_norm += 1
            worst_norm = max(worst_norm, hinf_norm(Acl, Bcl, Ccl, D))
    Acl, Bcl, Ccl, D = closed_loop(plant, gains)
    scipy_norm = _scipy_sweep_norm(Acl, Bcl, Ccl, D) if np.isfinite(norms[0]) else np.inf
    margin = None if certificate is None else certificate_margin(
        plant, gains, perturbation, gamma, region, certificate)
    passed = fail_eig == 0 and fail_norm == 0 and (margin is None or margin < 0)
    return Verification(passed, float(gamma), region, norms[0], scipy_norm, tuple(norms[1:]),
                        float(worst_norm), worst_r, len(cases), fail_eig, fail_norm, tol, max_re,
                        margin)


def _scipy_sweep_norm(A, B, C, D, n_freq: int = 4000) -> float:
    """``max_ω σ_max(G(jω))`` from ``scipy.signal.ss2tf`` + ``freqs`` on a log grid."""
    from scipy import signal

    eig = np.abs(np.linalg.eigvals(A))
    lo, hi = max(eig.min(), 1e-3) / 1e3, max(eig.max(), 1.0) * 1e3
    w = np.concatenate([[0.0], np.logspace(np.log10(lo), np.log10(hi), n_freq)])
    G = np.zeros((w.size, C.shape[0], B.shape[1]), complex)
    for j in range(B.shape[1]):
        num, den = signal.ss2tf(A, B, C, D, input=j)
        for i in range(C.shape[0]):
            G[:, i, j] = signal.freqs(num[i], den, worN=w)[1]
    return float(max(np.linalg.norm(Gk, 2) for Gk in G))

