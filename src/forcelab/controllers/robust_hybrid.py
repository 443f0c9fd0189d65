"""Robust hybrid motion/force control (Paper C, `robust-hybrid-motion-force.txt`, §IV).

Three pieces:

- :class:`ComplianceFrame`: the compliance (constraint) frame ``R(t)`` with ``Ṙ`` and ``R̈``,
  Eq. (3.1); ``x = R x_c``, so ``x_c = Rᵀ x`` and ``F_c = Rᵀ F``.
- :class:`HybridTask`: the desired motion ``x_cd`` and force ``F_cd`` in the compliance
  frame (with analytic derivatives); called at ``t`` it gives the base-frame
  :class:`Reference` (``x, ẋ, ẍ, F, Ḟ, F̈``) that the controller reads.
- :class:`PointMass2LinkRegressor`: the hand-derived dynamics of the vertical two-link arm
  with point masses at the distal ends, split per mass (§V, Fig. 2).
- :class:`RobustHybridGains`: the controller's gains (θ₀, K, variant, ε, λ, target
  dynamics), also the scenarios' ``controller`` config section.
- :class:`RobustHybridMotionForce`: Eqs. (4.1)–(4.13) with ``sign`` or Eq. (4.21) with
  ``sat``.

Our reading of the garbled equations is in ``docs/robust-hybrid.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from forcelab import robust_terms
from forcelab.config import NONNEG, POSITIVE, param
from forcelab.controllers.base import Controller
from forcelab.filters import FirstOrderLag
from forcelab.references.signals import as_signal, as_signals
from forcelab.references.trajectory import Table
from forcelab.signals import Reference
from forcelab.small_linalg import solve
from forcelab.validation import (
    as_vector,
    choice,
    positive,
    positive_definite,
    positive_vector,
    selection_matrix,
)

GRAVITY = 9.81


# ----------------------------------------------------------------------------- frame and task
class ComplianceFrame:
    """A planar compliance frame rotated by ``α(t)`` from the base frame, Eq. (3.1).

    ``R(t) = [[cos α, −sin α], [sin α, cos α]]``: its columns are the compliance axes in the
    base frame, ``x = R x_c``. The paper's §V matrix with ``α = 0`` is ``R = I``.

    Parameters
    ----------
    angle : float or Signal
        ``α`` [rad]; a :class:`~forcelab.references.signals.Signal` gives a time-varying
        frame with analytic ``α̇``, ``α̈``.
    """

    dim = 2

    def __init__(self, angle=0.0):
        self.angle = as_signal(angle, "compliance-frame angle [rad]")

    def at(self, t: float):
        """``(R, Ṙ, R̈)`` at time ``t``."""
        a, ad, add = self.angle.value(t), self.angle.d1(t), self.angle.d2(t)
        c, s = math.cos(a), math.sin(a)
        # R, Ṙ = α̇ ∂R/∂α with ∂R/∂α = [[−s, −c], [c, −s]], R̈ = α̈ ∂R/∂α − α̇² R (∂²R/∂α² =
        # −R), entry by entry in floats: three views of one array
        ad2 = ad * ad
        m = np.array((c, -s, s, c,
                      ad * -s, ad * -c, ad * c, ad * -s,
                      add * -s - ad2 * c, add * -c - ad2 * -s, add * c - ad2 * s,
                      add * -s - ad2 * c), float).reshape(3, 2, 2)
        return m[0], m[1], m[2]


class HybridTask:
    """Desired motion and force in the compliance frame, and the base-frame reference.

    Parameters
    ----------
    frame : ComplianceFrame
    position : sequence of Signal or float
        ``x_cd`` per compliance axis [m]; used on the motion axes (``S = 1``) only.
    force : sequence of Signal or float
        ``F_cd`` per compliance axis [N]; used on the force axes (``S' = 1``) only.
    selection : (n,) or (n, n)
        ``S``, diagonal 0/1; 1 = motion-controlled.
    surface : float or sequence
        Compliance-frame position of the contact surface ``x_ec`` [m].
    stiffness : float
        ``k_e`` [N/m]. With ``surface`` it places the *logged* position reference on the
        force axes, ``x_des = x_ec + F_cd / k_e``; the controller never uses either.
    """

    #: Its :meth:`table` gives what its calls give (``references.trajectory.tabulated``).
    TABULATED = True

    def __init__(self, frame, position, force, selection, surface=0.0, stiffness=1.0):
        n = frame.dim
        self.frame = frame
        self.S = selection_matrix(selection, n, "selection matrix S")
        self.Sp = np.eye(n) - self.S
        # S and I − S are diagonal 0/1: S @ v is s * v exactly (products by 0 and 1)
        self._s, self._sp = np.diag(self.S).copy(), np.diag(self.Sp).copy()
        self.position = as_signals(position, "task position x_cd", n)
        self.force = as_signals(force, "task force F_cd", n)
        self.surface = as_vector(surface, n, "surface position x_ec")
        self.stiffness = positive(stiffness, "logging stiffness k_e [N/m]")
        self.n = n
        if n == 2:      # the floats of the planar form (_planar)
            self._s2, self._sp2 = tuple(self._s.tolist()), tuple(self._sp.tolist())
            self._surface2 = tuple(self.surface.tolist())

    def desired(self, t: float):
        """``(x_cd, ẋ_cd, ẍ_cd, F_cd, Ḟ_cd, F̈_cd)`` in the compliance frame."""
        p, f = self.position, self.force
        return (np.array([s.value(t) for s in p]), np.array([s.d1(t) for s in p]),
                np.array([s.d2(t) for s in p]), np.array([s.value(t) for s in f]),
                np.array([s.d1(t) for s in f]), np.array([s.d2(t) for s in f]))

    def __call__(self, t: float) -> Reference:
        """The base-frame :class:`Reference` the controller reads (and the simulator logs).

        ``x = R x_c`` with ``x_c = S x_cd + S'(x_ec + F_cd/k_e)`` (the force axes carry the
        position that the desired force implies; the controller never uses it),
        ``ẋ = R ẋ_c + Ṙ x_c``, ``ẍ = R ẍ_c + 2Ṙ ẋ_c + R̈ x_c``; ``F = R S' F_cd``,
        ``Ḟ = R S' Ḟ_cd + Ṙ S' F_cd``, ``F̈ = R S' F̈_cd + 2Ṙ S' Ḟ_cd + R̈ S' F_cd`` (Eq. 3.1
        inverted, with the analytic derivatives of the signals and of ``R(t)``). A planar
        frame takes :meth:`_planar`, the same formulas in floats (equal to rounding).
        """
        return self._planar(t) if self.n == 2 else self.reference_numpy(t)

    def reference_numpy(self, t: float) -> Reference:
        """:meth:`__call__` in numpy, for any frame dimension (the planar form's reference)."""
        xcd, xcd_d, xcd_dd, fcd, fcd_d, fcd_dd = self.desired(t)
        R, Rd, Rdd = self.frame.at(t)
        S, Sp, ke = self._s, self._sp, self.stiffness
        xc = S * xcd + Sp * (self.surface + fcd / ke)
        xc_d = S * xcd_d + Sp * (fcd_d / ke)
        xc_dd = S * xcd_dd + Sp * (fcd_dd / ke)
        fc, fc_d, fc_dd = Sp * fcd, Sp * fcd_d, Sp * fcd_dd
        return Reference(x=R @ xc, xd=R @ xc_d + Rd @ xc,
                         xdd=R @ xc_dd + 2.0 * (Rd @ xc_d) + Rdd @ xc,
                         f=R @ fc, fd=R @ fc_d + Rd @ fc,
                         fdd=R @ fc_dd + 2.0 * (Rd @ fc_d) + Rdd @ fc)

    def _planar(self, t: float) -> Reference:
        """:meth:`__call__` for a planar frame in floats: the same formulas entry by entry (a
        2×2 product's two terms summed left to right), the six fields views of one array;
        numpy's per-call cost exceeds a 2-vector's arithmetic."""
        (p0, p1), (f0, f1) = self.position, self.force
        R, Rd, Rdd = (m.tolist() for m in self.frame.at(t))
        (s0, s1), (q0, q1), ke = self._s2, self._sp2, self.stiffness
        e0, e1 = self._surface2
        a0, a1 = f0.value(t), f1.value(t)
        b0, b1 = f0.d1(t), f1.d1(t)
        c0, c1 = f0.d2(t), f1.d2(t)
        xc = (s0 * p0.value(t) + q0 * (e0 + a0 / ke), s1 * p1.value(t) + q1 * (e1 + a1 / ke))
        xc_d = (s0 * p0.d1(t) + q0 * (b0 / ke), s1 * p1.d1(t) + q1 * (b1 / ke))
        xc_dd = (s0 * p0.d2(t) + q0 * (c0 / ke), s1 * p1.d2(t) + q1 * (c1 / ke))
        fc, fc_d, fc_dd = (q0 * a0, q1 * a1), (q0 * b0, q1 * b1), (q0 * c0, q1 * c1)
        a = np.array(_in_base((R, Rd, Rdd), (xc, xc_d, xc_dd), (fc, fc_d, fc_dd)), float)
        return Reference(x=a[0], xd=a[1], xdd=a[2], f=a[3], fd=a[4], fdd=a[5])

    def table(self, times) -> Table | None:
        """:meth:`__call__` at each of ``times`` as a :class:`~forcelab.references.trajectory.
        Table` (``x, ẋ, ẍ, f, ḟ, f̈``), the floats of :meth:`_planar` bit for bit: the same
        formulas elementwise, each signal's ``sample3`` (bitwise its ``value``, ``d1``,
        ``d2``), the frame's sines by ``math``. ``None`` but for a planar :class:`ComplianceFrame` on this very class (a
        subclass, or another frame, may give other values than these formulas)."""
        if type(self) is not HybridTask or type(self.frame) is not ComplianceFrame:
            return None
        times = np.asarray(times, dtype=float)
        a, ad, add = self.frame.angle.sample3(times)
        c = np.array([math.cos(v) for v in a.tolist()])
        s = np.array([math.sin(v) for v in a.tolist()])
        ad2 = ad * ad            # ComplianceFrame.at's entries, array by array
        R = ((c, -s), (s, c))
        Rd = ((ad * -s, ad * -c), (ad * c, ad * -s))
        Rdd = ((add * -s - ad2 * c, add * -c - ad2 * -s),
               (add * c - ad2 * s, add * -s - ad2 * c))
        (p0, p1), (f0, f1) = ((s.sample3(times) for s in signals)
                              for signals in (self.position, self.force))
        (s0, s1), (q0, q1), ke = self._s2, self._sp2, self.stiffness
        e0, e1 = self._surface2
        xc = (s0 * p0[0] + q0 * (e0 + f0[0] / ke), s1 * p1[0] + q1 * (e1 + f1[0] / ke))
        xc_d = (s0 * p0[1] + q0 * (f0[1] / ke), s1 * p1[1] + q1 * (f1[1] / ke))
        xc_dd = (s0 * p0[2] + q0 * (f0[2] / ke), s1 * p1[2] + q1 * (f1[2] / ke))
        fc, fc_d, fc_dd = ((q0 * f0[i], q1 * f1[i]) for i in range(3))
        x, xd, xdd, f, fd, fdd = (np.ascontiguousarray(np.column_stack(o)) for o in _in_base(
            (R, Rd, Rdd), (xc, xc_d, xc_dd), (fc, fc_d, fc_dd)))
        return Table(x, xd, xdd, f, None, None, None, fd=fd, fdd=fdd)

    def errors(self, t, x, f):
        """True compliance-frame errors ``e_xc = S(x_cd − x_c)``, ``e_fc = S'(F_cd − F_c)``.

        ``t`` (T,), ``x`` and ``f`` (T, n) are the plant's true end-effector position and
        contact force. Returns the motion-axis columns of ``e_xc`` and the force-axis
        columns of ``e_fc``, shapes (T, #motion) and (T, #force) (paper's sign: desired −
        actual).
        """
        m_ax = np.flatnonzero(np.diag(self.S))
        f_ax = np.flatnonzero(np.diag(self.Sp))
        ex, ef = np.empty((len(t), m_ax.size)), np.empty((len(t), f_ax.size))
        times = np.asarray(t, float)
        # the desired signals and the frame's angle at every time at once (Signal.sample:
        # the floats of desired() and at(), bit for bit); R row by row as at() forms it
        xcd = np.stack([s.sample(times)[0] for s in self.position], axis=1)
        fcd = np.stack([s.sample(times)[0] for s in self.force], axis=1)
        planar = type(self.frame) is ComplianceFrame   # at() in its own floats
        angle = self.frame.angle.sample(times)[0].tolist() if planar else None
        for k in range(len(times)):
            if planar:
                c, s = math.cos(angle[k]), math.sin(angle[k])
                R = np.array(((c, -s), (s, c)))
            else:
                R = self.frame.at(times[k])[0]
            ex[k] = (xcd[k] - R.T @ x[k])[m_ax]
            ef[k] = (fcd[k] - R.T @ f[k])[f_ax]
        return ex, ef


def _in_base(frame, position, force):
    """Eq. (3.1) inverted for a planar frame, entry by entry (a 2×2 product's two terms
    summed left to right): ``(x, ẋ, ẍ, F, Ḟ, F̈)`` in the base frame, each a pair, from the
    frame's ``(R, Ṙ, R̈)`` (nested pairs) and the compliance-frame signals ``(y, ẏ, ÿ)`` of
    the position and of the force: ``R y``, ``R ẏ + Ṙ y``, ``R ÿ + 2Ṙ ẏ + R̈ y``. Floats or
    arrays alike (a call's floats, a table's columns: the same operations)."""
    R, Rd, Rdd = frame

    def mv(A, v):
        return A[0][0] * v[0] + A[0][1] * v[1], A[1][0] * v[0] + A[1][1] * v[1]

    out = []
    for y, y_d, y_dd in (position, force):
        u, ud, udd = mv(R, y), mv(R, y_d), mv(R, y_dd)
        w, wd, w2 = mv(Rd, y), mv(Rd, y_d), mv(Rdd, y)
        out += [u, (ud[0] + w[0], ud[1] + w[1]),
                (udd[0] + 2.0 * wd[0] + w2[0], udd[1] + 2.0 * wd[1] + w2[1])]
    return out


def _incomplete(ref) -> bool:
    """A field the compiled forms read (``ref.x … ref.fdd``) is ``None`` (then
    :meth:`RobustHybridMotionForce.desired` raises the error naming it)."""
    return (ref.x is None or ref.xd is None or ref.xdd is None or ref.f is None
            or ref.fd is None or ref.fdd is None)


_kernels = None  # forcelab.controllers.robust_hybrid_compiled (numba), on first use


def _compiled():
    global _kernels
    if _kernels is None:
        import forcelab.controllers.robust_hybrid_compiled as _kernels
    return _kernels


# ------------------------------------------------------------------------------- regressor
class PointMass2LinkRegressor:
    """Joint-space dynamics of the two-link arm with point masses, split per mass (§V).

    Massless links of lengths ``l1, l2``, point masses ``m1`` at the elbow and ``m2`` at the
    tip, vertical plane with gravity −y, ``q1`` absolute from +x, ``q2`` relative. Derived by
    hand (Lagrange; ``docs/robust-hybrid.md``)::

        M = m1 [[l1², 0], [0, 0]] + m2 [[l1² + l2² + 2 l1 l2 c2, l2² + l1 l2 c2],
                                         [l2² + l1 l2 c2,       l2²]]
        C = m2 h [[q̇2, q̇1 + q̇2], [−q̇1, 0]],  h = −l1 l2 s2     (Christoffel form)
        g = m1 [g l1 c1, 0] + m2 [g (l1 c1 + l2 c12), g l2 c12]

    so ``M = Σ m_i M_i``, ``C = Σ m_i C_i``, ``g = Σ m_i g_i``. ``J`` and ``J̇`` are the
    (parameter-free) end-effector Jacobian and its derivative.
    """

    n_groups = 2

    def __init__(self, lengths=(1.0, 1.0), gravity: float = GRAVITY):
        self.l1, self.l2 = positive_vector(lengths, 2, "link lengths [m]")
        self.g = positive(gravity, "gravity [m/s^2]", allow_zero=True)

    def terms(self, q, qd):
        """``(Ms, Cs, gs, J, J̇)``: the per-mass matrices stacked, ``Ms[i]`` and ``Cs[i]``
        (2, 2), ``gs[i]`` (2,), and the Jacobian pair (views of one array)."""
        # one array of every entry, the matrices views of it (one allocation, not eight),
        # filled by the kernel the whole-tick kernel calls too (one formula)
        a = np.empty(28)
        _compiled().point_mass_terms(np.asarray(q, float), np.asarray(qd, float), self.l1,
                                     self.l2, self.g, a)
        return (a[:8].reshape(2, 2, 2), a[8:16].reshape(2, 2, 2), a[16:20].reshape(2, 2),
                a[20:24].reshape(2, 2), a[24:28].reshape(2, 2))

    def fk(self, q) -> np.ndarray:
        """Tip position ``[l1 c1 + l2 c12, l1 s1 + l2 s12]`` [m]."""
        a, b = q[0], q[0] + q[1]
        return np.array([self.l1 * math.cos(a) + self.l2 * math.cos(b),
                         self.l1 * math.sin(a) + self.l2 * math.sin(b)])


def cartesian_terms(M, C, g, J, Jd):
    """Cartesian ``(H, C_x, G_x)`` of Eq. (2.1) from joint-space ``M, C, g``.

    ``H = J⁻ᵀ M J⁻¹``, ``C_x = J⁻ᵀ (C − M J⁻¹ J̇) J⁻¹``, ``G_x = J⁻ᵀ g`` (``J`` square and
    non-singular), which keeps ``Ḣ − 2 C_x`` skew-symmetric when ``Ṁ − 2C`` is.
    """
    Ji = np.linalg.inv(J)
    JiT = Ji.T
    return JiT @ M @ Ji, JiT @ (C - M @ Ji @ Jd) @ Ji, JiT @ g


# ------------------------------------------------------------------------------ controller
@dataclass(frozen=True)
class RobustHybridGains:
    """Gains of :class:`RobustHybridMotionForce` (Paper C, §IV–V); also a scenario's
    ``controller`` config section (dotted keys ``controller.<field>``).

    The defaults are the paper's §V values, except ``K`` and ``eps``, which the paper leaves
    to the designer (our choices, ``docs/robust-hybrid.md`` §2 and §4). The target-dynamics
    gains may also be ``(n,)`` diagonals or ``(n, n)`` matrices when built in code; they must
    be positive definite.
    """

    theta0: tuple = param((3.0, 0.00375, 1.0, 0.00125), "kg, kg m/N",
                          "nominal θ₀ = [m1, m1/k_e, m2, m2/k_e] (k̂_e = 800 N/m)", check=POSITIVE)
    K: tuple = param((1.2, 0.001, 1.2, 0.001), "kg, kg m/N",
                     "robust gains K_i ≥ |θ₀,i − θ_i| (Eq. 4.19); paper |θ̃| = "
                     "[1, 2.5e-4, 1, 7.5e-4]",
                     check=NONNEG)
    variant: str = param("sat", "", "robust term: 'sign' (Eq. 4.13) or 'sat' (Eq. 4.21)")
    eps: float = param(0.05, "N m/s", "sat boundary layer ε (Eq. 4.21; unused by sign)",
                       check=POSITIVE)
    lam: float = param(30.0, "1/s", "filter bandwidth λ", check=POSITIVE)
    Mm: float = param(1.0, "", "motion target inertia", check=POSITIVE)
    Bm: float = param(10.0, "1/s", "motion target damping", check=POSITIVE)
    Km: float = param(25.0, "1/s^2", "motion target stiffness", check=POSITIVE)
    Mf: float = param(1.0, "", "force target inertia", check=POSITIVE)
    Bf: float = param(10.0, "1/s", "force target damping", check=POSITIVE)
    Kf: float = param(250.0, "1/s^2", "force target stiffness", check=POSITIVE)


#: The :class:`Reference` fields the controller reads, base frame (``HybridTask`` fills them).
REFERENCE_FIELDS = ("x", "xd", "xdd", "f", "fd", "fdd")


class RobustHybridMotionForce(Controller):
    """Robust hybrid motion/force control, Paper C (`robust-hybrid-motion-force.txt`),
    Eqs. (4.1)–(4.13) (``sign``) and (4.21) (``sat``).

    Our reading (``docs/robust-hybrid.md``), in the compliance frame ``R(t)`` with
    ``x_c = Rᵀx``, ``ẋ_c = Ṙᵀx + Rᵀẋ``, ``F_c = RᵀF`` (Eq. 3.1):

    - desired signals: every one comes from ``ref`` (base frame: ``x, ẋ, ẍ`` and ``F, Ḟ,
      F̈`` = ``ref.x, xd, xdd, f, fd, fdd``) and is taken to the compliance frame with the
      same Eq. (3.1): ``x_cd = Rᵀx_d``, ``ẋ_cd = Ṙᵀx_d + Rᵀẋ_d``,
      ``ẍ_cd = R̈ᵀx_d + 2Ṙᵀẋ_d + Rᵀẍ_d``, and ``F_cd, Ḟ_cd, F̈_cd`` likewise (our reading:
      the paper states the desired signals in the compliance frame; the simulator hands the
      controller a base-frame :class:`~forcelab.signals.Reference`, so the frame's own
      ``R, Ṙ, R̈`` convert them back). Only the motion axes of ``x_cd`` (``S``) and the force
      axes of ``F_cd`` (``S'``) enter the law, so whatever ``ref.x`` holds on the force axes
      (``HybridTask`` puts ``x_ec + F_cd/k_e`` there, for logging) is never used;
    - motion axes (``S``), ``e_xc = S(x_cd − x_c)``: ``v_mc = ẋ_cd + z_m`` with
      ``z_m = 1/(r+λ) [M_m⁻¹(B_m ė_xc + K_m e_xc) − λ ė_xc]``, so that
      ``η_mc = −1/(r+λ) M_m⁻¹ (M_m ë + B_m ė + K_m e)`` (Eqs. 4.4, 4.5 with "l" read as 1);
    - force axes (``S'``), ``e_fc = S'(F_cd − F_c)`` with ``ė_fc = Ḟ_cd − K̂_e ẋ_c``
      (Remark 2, Eq. 4.9, using the *estimated* ``K̂_e`` of ``θ₀``):
      ``v_fc = K_e⁻¹ Ḟ_cd + 1/(r+λ) K_e⁻¹ [M_f⁻¹(B_f ė_fc + K_f e_fc) − λ ė_fc]``
      (Eqs. 4.6–4.8, 4.11), so ``η_fc = −1/(r+λ) K_e⁻¹ M_f⁻¹ (M_f ë_f + B_f ė_f + K_f e_f)``;
    - ``u_c = v̇_c − λ η_c``, ``η_c = ẋ_c − v_c``: ``v̇_c`` is computed analytically from the
      filter states (no acceleration or force derivative is measured);
    - the filters ``1/(r+λ)`` are integrated exactly (zero-order hold of their inputs) over
      the control period ``dt`` given to :meth:`reset` (none at the first tick);
    - base frame: ``η = R η_c``, ``v = ẋ − η``,
      ``u = R u_c − R R̈ᵀ x − 2 R Ṙᵀ ẋ − Ṙ η_c`` (Eq. 4.1; the OCR's ``R̈ η_c`` read as
      ``Ṙ η_c``), which gives ``ẍ − u = η̇ + λη`` exactly;
    - ``f(·) θ = H u + C v + G`` (Eq. 4.12), linear in ``θ = [m1, m1/k_e, m2, m2/k_e]``:
      every filter is split into a part independent of ``k_e`` and a part multiplied by
      ``1/k_e``, and ``H, C, G`` are linear in the masses;
    - ``Jᵀ``-mapped command (Eq. 4.13 / 4.21)::

          F_cmd = f θ₀ − f K sign(fᵀη) + F         (variant "sign")
          F_cmd = f θ₀ − f K sat(fᵀη / ε) + F      (variant "sat"),   τ = Jᵀ F_cmd

      With ``K_i ≥ |θ₀,i − θ_i|``, ``V = ½ηᵀHη`` gives ``V̇ ≤ −λ ηᵀHη`` (Eq. 4.19).

    The controller can only form ``η`` with ``θ₀``'s ``k̂_e = θ₀,1/θ₀,2``; the proof's ``η``
    uses the true ``k_e`` (they differ on the force axes by ``(1/k_e − 1/k̂_e) v_c1``). The
    paper does not address this; we use the computable one.

    Parameters
    ----------
    regressor : PointMass2LinkRegressor
        The nominal model: or any object with ``n_groups``, ``terms(q, q̇)`` (per group
        ``M_i, C_i, g_i``, stacked or as sequences, then ``J, J̇``) and ``fk(q)``
        for an arm whose ``M, C, g`` are linear in ``n_groups`` parameters (θ then has two
        entries per group).
    gains : RobustHybridGains
        ``θ₀`` (all > 0, one consistent ``k̂_e``), ``K ≥ 0`` (Eq. 4.13, in the units of θ),
        the variant (``"sign"`` or ``"sat"``), ``ε > 0`` (``"sat"`` only, Eq. 4.21),
        ``λ > 0`` [1/s] and the positive-definite target dynamics ``M_m, B_m, K_m, M_f,
        B_f, K_f`` (Eqs. 4.4–4.7).
    frame : ComplianceFrame, keyword-only
        ``R(t)`` with ``Ṙ``, ``R̈`` (Eq. 3.1); any object with ``dim`` and ``at(t)``.
    selection : (n,) or (n, n), keyword-only
        ``S``, diagonal 0/1; 1 = motion-controlled (``S' = I − S`` force-controlled).

    ``step`` reads ``ref.x, xd, xdd, f, fd, fdd`` (base frame, as :class:`HybridTask` fills
    them) and raises ``ValueError`` if one is ``None``.
    """

    channels = ("encoder", "velocity", "force")
    diag_names = ("eta_norm", "robust_norm", "n_saturated")

    def __init__(self, regressor, gains: RobustHybridGains, *, frame, selection):
        super().__init__()
        if not isinstance(gains, RobustHybridGains):
            raise ValueError(f"gains must be a RobustHybridGains, got {type(gains).__name__}")
        if not (hasattr(frame, "at") and hasattr(frame, "dim")):
            raise ValueError("frame must be a ComplianceFrame (an object with dim and at(t)), "
                             f"got {type(frame).__name__}")
        n, m = int(frame.dim), 2 * regressor.n_groups
        self.regressor, self.frame, self.gains, self.n, self.m = regressor, frame, gains, n, m
        self.S = selection_matrix(selection, n, "selection matrix S")
        self.Sp = np.eye(n) - self.S
        # S and I − S are diagonal 0/1: S @ v is s * v exactly (products by 0 and 1)
        self._s, self._sp = np.diag(self.S).copy(), np.diag(self.Sp).copy()
        self.theta0 = positive_vector(gains.theta0, m, "theta0 (nominal parameters)")
        ke = self.theta0[0::2] / self.theta0[1::2]
        if not np.allclose(ke, ke[0], rtol=1e-9):
            raise ValueError(f"theta0 implies different stiffnesses m_i/(m_i/k_e) = {ke}; "
                             "they must agree")
        self.ke_hat = float(ke[0])
        self.K = positive_vector(gains.K, m, "robust gain K", allow_zero=True)
        target = {name: positive_definite(getattr(gains, name), n, f"target-dynamics gain {name}")
                  for name in ("Mm", "Bm", "Km", "Mf", "Bf", "Kf")}
        self.Mmi_Bm = np.linalg.solve(target["Mm"], target["Bm"])
        self.Mmi_Km = np.linalg.solve(target["Mm"], target["Km"])
        self.Mfi_Bf = np.linalg.solve(target["Mf"], target["Bf"])
        self.Mfi_Kf = np.linalg.solve(target["Mf"], target["Kf"])
        self.lam = positive(gains.lam, "filter bandwidth lam (λ) [1/s]")
        self.variant = choice(gains.variant, ("sign", "sat"), "robust-term variant")
        if self.variant == "sat":
            if gains.eps is None:
                raise ValueError("the sat variant needs a boundary layer eps > 0")
            self.eps = positive(gains.eps, "boundary layer eps")
        else:
            self.eps = 0.0
        # Filter states: z_m (motion), z0 / z1 (force, k_e-free and 1/k_e parts).
        self._zm = FirstOrderLag(self.lam, n)
        self._z0 = FirstOrderLag(self.lam, n)
        self._z1 = FirstOrderLag(self.lam, n)
        self._w = (np.zeros(n),) * 3
        # a planar task: the whole law in one compiled call (robust_hybrid_compiled.py)
        self.compiled = n == 2
        if self.compiled:
            import forcelab.controllers.robust_hybrid_compiled as compiled  # numba
            self._law = compiled.hybrid_law
            self._G4 = np.stack([self.Mmi_Bm, self.Mmi_Km, self.Mfi_Bf, self.Mfi_Kf])
            self._fl = np.stack([self._zm.lam, self._z0.lam, self._z1.lam])
            self._wbuf = np.zeros((3, n))
            self._wrows = (self._wbuf[0], self._wbuf[1], self._wbuf[2])
            self._kernels, self._A, self._A_h = compiled, np.zeros((3, n)), None
        # ... and the whole tick (filters, frame, regressor) on the point-mass arm in a
        # planar ComplianceFrame, the classes whose formulas the kernel has
        self._tick_kernel = (self.compiled and type(regressor) is PointMass2LinkRegressor
                             and type(frame) is ComplianceFrame)

    @property
    def _whole_tick(self) -> bool:
        return self.compiled and self._tick_kernel

    def reset(self, dt) -> None:
        super().reset(dt)
        for z in (self._zm, self._z0, self._z1):
            z.reset()
        self._w = (np.zeros(self.n),) * 3

    # ----------------------------------------------------------------- loop signals
    @staticmethod
    def desired(ref, R, Rd, Rdd):
        """Compliance-frame ``(x_cd, ẋ_cd, ẍ_cd, F_cd, Ḟ_cd, F̈_cd)`` from the base-frame
        ``ref`` and ``(R, Ṙ, R̈)`` (Eq. 3.1: ``x_c = Rᵀx``, ``ẋ_c = Ṙᵀx + Rᵀẋ``,
        ``ẍ_c = R̈ᵀx + 2Ṙᵀẋ + Rᵀẍ``; ``F`` likewise)."""
        x, xd, xdd, f, fd, fdd = ref.x, ref.xd, ref.xdd, ref.f, ref.fd, ref.fdd
        if x is None or xd is None or xdd is None or f is None or fd is None or fdd is None:
            missing = [k for k in REFERENCE_FIELDS if getattr(ref, k) is None]
            raise ValueError(f"RobustHybridMotionForce needs ref.{', ref.'.join(missing)} "
                             "(base-frame desired position, velocity, acceleration, force and "
                             "its two derivatives, as HybridTask fills them); got None")
        RT, RdT, RddT = R.T, Rd.T, Rdd.T
        return (RT @ x, RdT @ x + RT @ xd, RddT @ x + 2.0 * (RdT @ xd) + RT @ xdd,
                RT @ f, RdT @ f + RT @ fd, RddT @ f + 2.0 * (RdT @ fd) + RT @ fdd)

    def _loop_signals(self, x, xd, F, R, Rd, des):
        """Compliance-frame ``(ẋ_c, v_c0, v_c1, u_c0, u_c1)`` and the filter inputs."""
        S, Sp, lam = self._s, self._sp, self.lam          # diagonal S, I − S (see __init__)
        xcd, xcd_d, xcd_dd, fcd, fcd_d, fcd_dd = des
        xc, xc_d, Fc = R.T @ x, Rd.T @ x + R.T @ xd, R.T @ F
        e, ed = S * (xcd - xc), S * (xcd_d - xc_d)
        ef = Sp * (fcd - Fc)
        # filter inputs divided by λ, because FirstOrderLag is λ/(r+λ)
        wm = S * (self.Mmi_Bm @ ed + self.Mmi_Km @ e - lam * ed) / lam
        w0 = -Sp * (self.Mfi_Bf @ (Sp * xc_d) - lam * (Sp * xc_d)) / lam
        w1 = Sp * (self.Mfi_Bf @ (Sp * fcd_d) + self.Mfi_Kf @ ef - lam * fcd_d) / lam
        zm_d, z0_d, z1_d = (self._zm.derivative(wm), self._z0.derivative(w0),
                            self._z1.derivative(w1))
        vc0 = S * (xcd_d + self._zm.y) + Sp * self._z0.y
        vc1 = Sp * (fcd_d + self._z1.y)
        vc0_d = S * (xcd_dd + zm_d) + Sp * z0_d
        vc1_d = Sp * (fcd_dd + z1_d)
        uc0 = vc0_d - lam * (xc_d - vc0)
        uc1 = vc1_d + lam * vc1
        return (xc_d, vc0, vc1, uc0, uc1), (wm, w0, w1)

    def regressor_signals(self, t, x, xd, F, ref):
        """Base-frame ``(u0, u1, v0, v1, η̂)``: ``u = u0 + u1/k_e``, ``v = v0 + v1/k_e``, at the
        current filter states (nothing is advanced)."""
        R, Rd, Rdd = self.frame.at(t)
        sig, _ = self._loop_signals(x, xd, F, R, Rd, self.desired(ref, R, Rd, Rdd))
        return self._base_frame(x, xd, R, Rd, Rdd, *sig)

    def _base_frame(self, x, xd, R, Rd, Rdd, xc_d, vc0, vc1, uc0, uc1):
        eta_c0 = xc_d - vc0                       # η_c = η_c0 − v_c1 / k_e
        u0 = R @ uc0 - R @ (Rdd.T @ x) - 2.0 * R @ (Rd.T @ xd) - Rd @ eta_c0
        u1 = R @ uc1 + Rd @ vc1
        v0 = xd - R @ eta_c0
        v1 = R @ vc1
        eta = R @ (eta_c0 - vc1 / self.ke_hat)
        return u0, u1, v0, v1, eta

    def regressor_matrix(self, terms, u0, u1, v0, v1):
        """``f(·)`` (n, m) with ``f θ = H (u0 + u1/k_e) + C (v0 + v1/k_e) + G``, Eq. (4.12).

        ``terms`` is ``regressor.terms(q, q̇)``; the Cartesian ``H, C_x, G_x`` of
        :func:`cartesian_terms` are applied without forming them.
        """
        Ms, Cs, gs, J, Jd = terms
        # H u + C_x v + G_x = J⁻ᵀ (M (J⁻¹u − J⁻¹J̇ J⁻¹v) + C J⁻¹v + g) for the columns
        # (u, v) = (u0, v0) with g and (u1, v1) without, every mass group at once: three
        # solves with J (no inverse), the ones of (a, b) = J⁻¹[u0 u1 | v0 v1] shared.
        ab = solve(J, np.column_stack((u0, u1, v0, v1)))
        b = ab[:, 2:]
        p = ab[:, :2] - solve(J, Jd @ b)               # J⁻¹u − J⁻¹J̇ J⁻¹v
        r = np.empty((self.n, self.m))
        for i, (M, C, g) in enumerate(zip(Ms, Cs, gs)):
            r[:, 2 * i:2 * i + 2] = M @ p + C @ b
            r[:, 2 * i] += g
        return solve(J.T, r)

    def step(self, t, meas, ref):
        """``τ = Jᵀ F_cmd`` (Eq. 4.13 / 4.21), with every desired signal from ``ref``.

        A planar task (``frame.dim == 2``) runs the sequence below in one compiled call
        (:func:`~forcelab.controllers.robust_hybrid_compiled.hybrid_law`, equal to it to
        rounding: ``tests/test_robust_hybrid.py``)."""
        if self._whole_tick:
            return self._tick_compiled(t, meas, ref)
        self._advance()
        q, qd, F = meas.q, meas.v, meas.f
        terms = self.regressor.terms(q, qd)
        J = terms[3]
        x, xd = self.regressor.fk(q), J @ qd
        R, Rd, Rdd = self.frame.at(t)
        if self.compiled:
            return self._step_compiled(x, xd, F, R, Rd, Rdd, ref, terms)
        sig, self._w = self._loop_signals(x, xd, F, R, Rd, self.desired(ref, R, Rd, Rdd))
        u0, u1, v0, v1, eta = self._base_frame(x, xd, R, Rd, Rdd, *sig)
        f = self.regressor_matrix(terms, u0, u1, v0, v1)
        s = f.T @ eta
        sw = robust_terms.sign(s) if self.variant == "sign" else robust_terms.sat(s, self.eps)
        robust = f @ (self.K * sw)
        F_cmd = f @ self.theta0 - robust + F
        self.diag[:] = (math.sqrt(eta @ eta), math.sqrt(robust @ robust),   # ‖·‖ (√(xᵀx))
                        np.count_nonzero(np.abs(sw) >= 1.0))
        self.f_est = F
        return J.T @ F_cmd

    def _step_compiled(self, x, xd, F, R, Rd, Rdd, ref, terms):
        """:meth:`step`'s law for a planar task, one call to the kernel."""
        if _incomplete(ref):
            self.desired(ref, R, Rd, Rdd)  # raises, naming the missing fields
        Ms, Cs, gs, J, Jd = terms
        tau = np.empty(2)
        ok = self._law(x, xd, F, R, Rd, Rdd, ref.x, ref.xd, ref.xdd, ref.f, ref.fd, ref.fdd,
                       self._zm.y, self._z0.y, self._z1.y, self._fl, np.asarray(Ms, float),
                       np.asarray(Cs, float), np.asarray(gs, float), J, Jd, self._s, self._sp,
                       self._G4, self.theta0, self.K,
                       self.lam, self.ke_hat, self.eps, self.variant == "sat", self._wbuf, tau,
                       self.diag)
        if not ok:
            raise np.linalg.LinAlgError("Singular matrix")
        self._w = self._wrows
        self.f_est = F
        return tau

    def _tick_compiled(self, t, meas, ref):
        """:meth:`step` as one kernel call on the point-mass arm in a
        :class:`ComplianceFrame` (:func:`~forcelab.controllers.robust_hybrid_compiled.
        hybrid_tick`: the filters' advance, the frame, the regressor and the law)."""
        if _incomplete(ref):
            self.desired(ref, *self.frame.at(t))  # raises, naming the missing fields
        h, angle, reg = self._elapsed(), self.frame.angle, self.regressor
        if h and h != self._A_h:                  # e^{−λh} of each filter, numpy's exp
            self._A = np.stack([np.exp(-z.lam * h) for z in (self._zm, self._z0, self._z1)])
            self._A_h = h
        tau = np.empty(2)
        ok = self._kernels.hybrid_tick(
            meas.q, meas.v, meas.f, angle.value(t), angle.d1(t), angle.d2(t), h, self._A,
            reg.l1, reg.l2, reg.g, ref.x, ref.xd, ref.xdd, ref.f, ref.fd, ref.fdd, self._zm.y,
            self._z0.y, self._z1.y, self._fl, self._s, self._sp, self._G4, self.theta0, self.K,
            self.lam, self.ke_hat, self.eps, self.variant == "sat", self._wbuf, tau, self.diag)
        if not ok:
            raise np.linalg.LinAlgError("Singular matrix")
        self._w = self._wrows
        self.f_est = meas.f
        return tau

    def _advance(self):
        """Integrate the filters over the control period with the last inputs held (ZOH):
        nothing at the first tick after :meth:`reset`, then exactly ``dt``."""
        h = self._elapsed()
        if h:
            for z, w in zip((self._zm, self._z0, self._z1), self._w):
                z.step(w, h)
