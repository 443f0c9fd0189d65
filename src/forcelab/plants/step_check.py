"""Whether a plant's integration step resolves its contact: check, refuse, or substep.

A compliant wall of stiffness ``K`` and damping ``c`` pressed by an arm whose effective mass
along the wall's normal is ``m_eff`` is an oscillator ``m_eff δ̈ + c δ̇ + K δ = f``. Its
eigenvalues ``λ`` (``|λ| = ω = √(K/m_eff)`` while underdamped, up to ``c/m_eff`` when
overdamped) must be resolved by the plant's step ``h``: RK4 is *stable* on an undamped
oscillator only for ``ω h < 2√2 ≈ 2.83`` (on a real eigenvalue, ``|λ| h < 2.79``); beyond, the
contact's energy grows each step and the arm is thrown off the wall (the issue's 5e9 N/m
wall: 17 cm off at 26 m/s). Well before that the contact is inaccurate: at ``ω h = 1``
RK4 takes 1.4 % of the oscillation's amplitude per step, 9 % per period, a numerical damper
the wall does not have (the 5e7 N/m wall: a 210 N spike, then 0.04 N held against 1.5 N
desired). This module asks ``|λ|max h ≤`` :data:`OMEGA_H` = 0.5, where RK4 loses 1e-4 of
the amplitude per step (0.14 % per period) and errs by 0.05 % in frequency: the plant's
physics, not the integrator's, decides the run.

``m_eff = 1 / (nᵀ J M⁻¹ Jᵀ n)`` is taken from the **plant's true model** at the start pose
(this checks the plant's physics, not a controller): ``J`` the task Jacobian, ``M`` the
joint-space inertia, ``n`` the wall's normal. At a pose singular along ``n`` the arm has
no normal mode (``m_eff = ∞``). The check is made at the start pose only: an arm that
starts near a singularity and leaves it is checked where its contact mode is slowest. A stiffness schedule is checked at its
largest stiffness. A wall with Coulomb friction (``SpringWall.friction`` ``μ > 0``, the
model plant's regularised law) adds the friction's viscous slope below its slip velocity
``v_s``, ``μ N / v_s``, acting on the smallest tangential mass ``m_t = 1 / λmax(P J M⁻¹ Jᵀ P)``
(``P = I − n nᵀ``): a real eigenvalue ``−μ N/(v_s m_t)`` checked against the same bound, at
the normal force ``N`` the caller states (:func:`forcelab.sim.checks.normal_force_bound`:
twice the run's largest desired force along the normal).

MuJoCo (``MujocoPlant``) is checked the same way at its own step (``dt/n``, :meth:`~forcelab.
plants.mujoco_plant.MujocoPlant.check_step`): the calibrated contact is a spring of ``K``
in newtons on the same ``m_eff``, and MuJoCo's guideline, a ``solref`` time constant at
least twice the timestep, is the same bound (``ω h ≤ 0.5`` ⇔ ``1/ω ≥ 2 h``); the calibrated
contact's direct ``solref`` bypasses MuJoCo's own clamp (``refsafe``), hence the silent
failure. The native contact and the friction rows are checked on their stated time
constants (``timeconst ≥ 2 h``).

``substeps = 0`` asks for the smallest number of substeps that passes (:func:`resolve`);
any other count is checked as given and refused with :class:`StiffContactError`, a
``ValueError`` (the CLI's exit 2, "bad input"), that gives the numbers and the count that
would resolve it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: The accuracy bound on ``|λ|max h`` (RK4 is stable to 2√2 on an oscillator; see above).
OMEGA_H = 0.5
#: The most substeps ``substeps = 0`` picks (beyond: refused, the wall is unphysically stiff
#: for any affordable step).
MAX_SUBSTEPS = 10_000


class StiffContactError(ValueError):
    """The contact is too stiff (or its friction too steep) for the plant's step.

    ``substeps``: the count that would resolve it (``sim.substeps``); ``ratio``: the worst
    ``|λ| h`` found."""

    def __init__(self, message: str, substeps: int, ratio: float):
        super().__init__(message)
        self.substeps = substeps
        self.ratio = ratio


@dataclass(frozen=True)
class ContactModes:
    """The contact's modes at a pose: masses [kg], stiffness [N/m], damping [N s/m], rates
    [1/s]. ``friction_rate`` is 0 without friction (or without a stated normal force)."""

    m_eff: float
    stiffness: float
    damping: float
    omega: float
    damping_rate: float
    normal_rate: float
    m_tangent: float = math.inf
    friction_rate: float = 0.0

    @property
    def rate(self) -> float:
        """``|λ|max`` [1/s]: the fastest mode the step must resolve."""
        return max(self.normal_rate, self.friction_rate)


def oscillator_rate(m: float, k: float, c: float) -> float:
    """``max |λ|`` [1/s] of ``m s² + c s + k = 0``: ``√(k/m)`` underdamped, the fast real
    root ``(c + √(c² − 4 k m)) / (2 m)`` overdamped."""
    disc = c * c - 4.0 * k * m
    if disc <= 0.0:
        return math.sqrt(k / m)
    return (c + math.sqrt(disc)) / (2.0 * m)


def wall_modes(robot, wall, q, normal_force: float | None = None) -> ContactModes:
    """The :class:`ContactModes` of the compliant ``wall`` (a ``SpringWall``) pressed by
    ``robot`` (the plant's **true** model) at joint angles ``q``; ``normal_force`` [N] (a
    float, or a callable giving it, called only where the wall has friction) sizes the
    friction's mode (``None``: not checked)."""
    _, J = robot.kinematics(np.asarray(q, float))
    M = robot.mass_matrix(np.asarray(q, float))
    inv = J @ np.linalg.solve(M, J.T)            # J M⁻¹ Jᵀ: the task-space inverse inertia
    n = np.asarray(wall.normal, float)
    along = float(n @ inv @ n)
    m_eff = 1.0 / along if along > 0.0 else math.inf      # a singular pose: no normal mode
    k = max([wall.stiffness, *(s for _, s in getattr(wall, "stiffness_steps", ()))])
    c = float(wall.damping)
    modes = {"m_eff": m_eff, "stiffness": k, "damping": c, "omega": math.sqrt(k / m_eff),
             "damping_rate": c / m_eff,
             "normal_rate": oscillator_rate(m_eff, k, c) if along > 0.0 else 0.0}
    mu = float(getattr(wall, "friction", 0.0))
    if mu > 0.0 and callable(normal_force):
        normal_force = normal_force()
    if mu > 0.0 and normal_force:
        P = np.eye(n.size) - np.outer(n, n)
        top = float(np.linalg.eigvalsh(P @ inv @ P)[-1])
        m_t = 1.0 / top if top > 0.0 else math.inf
        modes.update(m_tangent=m_t,
                     friction_rate=mu * float(normal_force) / (wall.slip_velocity * m_t))
    return ContactModes(**modes)


def only_walls(substeps: int, environment, rigid: bool) -> int:
    """``substeps`` for a plant whose contact this module does not check (not a wall); 0 is
    refused there, and on a compliant drive (whose own modes are not checked here), rather
    than silently taken as 1."""
    if substeps:
        return substeps
    what = (f"the environment is a {type(environment).__name__}, not a wall" if rigid
            else "the arm has a compliant drive, whose modes this check does not cover")
    raise ValueError(f"sim.substeps = 0 picks the substeps a wall's contact needs, but {what}: "
                     "give sim.substeps (≥ 1)")


def substeps_for(rate: float, period: float, bound: float = OMEGA_H) -> int:
    """The fewest substeps of ``period`` [s] that keep ``rate × h ≤ bound``."""
    return max(1, math.ceil(rate * period / bound * (1.0 - 1e-12)))


def describe(modes: ContactModes, h: float) -> str:
    """The numbers of a refusal: ``K``, ``m_eff``, ``ω``, ``c/m_eff``, their products with
    ``h`` and, with friction, the friction's rate."""
    text = (f"K = {modes.stiffness:.4g} N/m on m_eff = {modes.m_eff:.4g} kg along the wall's "
            f"normal at the start pose gives ω = {modes.omega:.4g} rad/s (ω h = "
            f"{modes.omega * h:.3g}), damping rate c/m_eff = {modes.damping_rate:.4g} 1/s "
            f"(c h / m_eff = {modes.damping_rate * h:.3g})")
    if modes.friction_rate:
        text += (f"; the friction's slope μ N / v_s on the tangential mass m_t = "
                 f"{modes.m_tangent:.4g} kg gives {modes.friction_rate:.4g} 1/s "
                 f"(× h = {modes.friction_rate * h:.3g})")
    return text


def resolve(rate_of, period: float, substeps: int, what: str, *, stiffest: str,
            bound: float = OMEGA_H) -> int:
    """The substeps to use: ``substeps`` itself when ``rate_of(substeps) × h`` passes (``h``
    the step that count gives, ``rate_of(s) -> (|λ|max [1/s], h [s], numbers)``), the
    smallest passing count when ``substeps == 0``; else :class:`StiffContactError` naming
    ``what`` (the contact) and ``stiffest`` (how to soften it), with the numbers."""
    if substeps:
        rate, h, numbers = rate_of(substeps)
        if rate * h <= bound:
            return substeps
        need = _smallest(rate_of, period, bound, substeps)
        raise StiffContactError(
            f"{what} is too stiff for the plant's step h = {h:.4g} s (sim.dt_control = "
            f"{period:.4g} s / sim.substeps = {substeps}): {numbers}; |λ| h = {rate * h:.3g} "
            f"> {bound} (RK4 is stable only to ω h < 2√2 ≈ 2.83 and accurate to {bound}); "
            f"sim.substeps = {need} resolves it (or sim.substeps = 0: as many as the "
            f"contact needs), or {stiffest}", need, rate * h)
    need = _smallest(rate_of, period, bound, 1)
    if need > MAX_SUBSTEPS:
        rate, h, numbers = rate_of(1)
        raise StiffContactError(
            f"{what} would need {need} substeps per control period (sim.substeps = 0 picks "
            f"at most {MAX_SUBSTEPS}): {numbers} at h = {h:.4g} s; {stiffest}", need, rate * h)
    return need


def _smallest(rate_of, period, bound, start) -> int:
    """The smallest substep count ≥ 1 passing ``bound`` (a first guess from the rate at
    ``start``, then upward: a plant's step need not be ``period / substeps`` exactly)."""
    rate, h, _ = rate_of(start)
    s = max(1, substeps_for(rate, period, bound))
    for _ in range(64):
        r, h, _ = rate_of(s)
        if r * h <= bound or s > MAX_SUBSTEPS:
            return s
        s += 1
    return s
