"""Solving an LMI problem by more than one route: Clarabel with its settings, then SCS, then any
further SDP solver installed.

An interior-point solve of a degenerate LMI (an optimum on the boundary of the cone) can stall
on one machine and not on another: the KKT factorisation's last bits follow the BLAS kernel.
A route that fails (the solver raises or returns no solution) hands the problem to the next;
an infeasible or unbounded status is an answer, not a failure, and ends the search. No route's
result is trusted as such: the caller verifies every result independently.
"""

from __future__ import annotations

from dataclasses import dataclass, field


class SolverFailure(ValueError):
    """Every route failed, or one returned infeasible/unbounded; the message names each try."""


@dataclass(frozen=True)
class Route:
    """One way to solve: a cvxpy solver name and its settings."""

    solver: str
    settings: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        opts = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                         for k, v in self.settings.items())
        return f"{self.solver}({opts})" if opts else self.solver


#: Clarabel at its defaults, then with looser gaps (it stalls at its default 1e-8 gap on some
#: degenerate LMIs), then SCS, a first-order method with other failure modes.
DEFAULT_ROUTES = (
    Route("CLARABEL"),
    Route("CLARABEL", {"tol_gap_abs": 1e-6, "tol_gap_rel": 1e-6, "tol_feas": 1e-7}),
    Route("CLARABEL", {"tol_gap_abs": 1e-5, "tol_gap_rel": 1e-5, "tol_feas": 1e-6}),
    Route("SCS", {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iters": 20_000}),
)

#: SDP solvers tried after the defaults when a user has them installed.
OPTIONAL_SDP_SOLVERS = ("MOSEK", "COPT", "CVXOPT", "SDPA")


def routes() -> tuple[Route, ...]:
    """:data:`DEFAULT_ROUTES` plus every optional SDP solver cvxpy finds installed."""
    import cvxpy as cp

    have = set(cp.installed_solvers())
    return DEFAULT_ROUTES + tuple(Route(s) for s in OPTIONAL_SDP_SOLVERS if s in have)


def solve(problem, what: str, tries: tuple[Route, ...] | None = None) -> tuple[str, Route]:
    """Solve ``problem`` by the first route that gives a solution: ``(status, route)``.

    Raises :class:`SolverFailure` naming ``what`` and each route's outcome when none does,
    or at once on an infeasible or unbounded status.
    """
    import cvxpy as cp

    outcomes = []
    for route in routes() if tries is None else tries:
        try:
            problem.solve(solver=route.solver, **route.settings)
        except (cp.error.SolverError, ValueError) as exc:
            outcomes.append(f"{route.label}: {type(exc).__name__}")
            continue
        if problem.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
            if _finite(problem):
                return problem.status, route
            outcomes.append(f"{route.label}: status {problem.status} with a non-finite solution")
            continue
        if problem.status in (cp.INFEASIBLE, cp.UNBOUNDED):
            raise SolverFailure(f"{what}: LMI {problem.status} ({route.label})")
        outcomes.append(f"{route.label}: status {problem.status}")
    raise SolverFailure(f"{what}: no solver route succeeded ({'; '.join(outcomes)})")


def _finite(problem) -> bool:
    import numpy as np

    return all(v.value is not None and np.all(np.isfinite(v.value))
               for v in problem.variables())
