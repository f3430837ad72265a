"""Back-end selection and cvxpy status handling for the convex methods.

cvxpy's own names are used for the back-ends (``CLARABEL``, ``ECOS``, ``SCS``,
``OSQP``, …); the user may write them in any case.  Every status other than
``optimal`` becomes an rpoplan error that carries the status, except
``optimal_inaccurate``, which is an :class:`AccuracyWarning` and a flag in the
plan (``plan.info["inaccurate"]``).
"""

from __future__ import annotations

import warnings

import cvxpy as cp

from .._errors import SolverError, SolverNotFound

__all__ = ["AccuracyWarning", "DEFAULT_SOLVER", "resolve_solver", "installed_solvers", "STATUS_MESSAGES"]

#: Interior-point SOCP/QP back-end used unless another is named.
DEFAULT_SOLVER = "CLARABEL"

#: Back-ends that accept only quadratic programs (no second-order cones).
QP_ONLY = frozenset({"OSQP"})

#: What each non-optimal cvxpy status means for the user, and what to do.
STATUS_MESSAGES = {
    cp.OPTIMAL_INACCURATE: "the back-end stopped at a solution of reduced accuracy; "
    "try another solver (--solver CLARABEL) or tighter solver options",
    cp.INFEASIBLE: "the back-end found the problem infeasible",
    cp.INFEASIBLE_INACCURATE: "the back-end found the problem infeasible (to reduced accuracy)",
    cp.UNBOUNDED: "the back-end found the problem unbounded; this should not happen for a "
    "fuel or energy objective: report it as a bug with the scenario",
    cp.UNBOUNDED_INACCURATE: "the back-end found the problem unbounded (to reduced accuracy)",
    cp.USER_LIMIT: "the back-end stopped at an iteration or time limit; raise max_iter in solver_options",
    cp.SOLVER_ERROR: "the back-end failed; try another solver (CLARABEL, ECOS, SCS)",
}


class AccuracyWarning(UserWarning):
    """A convex back-end returned ``optimal_inaccurate``, or the polished
    equality residual is above the requested tolerance."""


_INSTALLED: tuple[str, ...] | None = None


def installed_solvers() -> list[str]:
    """cvxpy back-ends installed in this environment (cvxpy's names).

    Cached after the first call: cvxpy probes every back-end by importing it
    (~2 ms), which a re-solve should not pay each time.
    """
    global _INSTALLED
    if _INSTALLED is None:
        _INSTALLED = tuple(sorted(cp.installed_solvers()))
    return list(_INSTALLED)


def resolve_solver(name: str | None, *, quadratic_only: bool) -> str:
    """Map a user's solver name to cvxpy's, checking it is installed and suitable.

    Parameters
    ----------
    name : str or None
        Back-end name in any case; ``None`` gives :data:`DEFAULT_SOLVER`.
    quadratic_only : bool
        True when the problem has no second-order cone (a QP or LP), so a
        QP-only back-end such as OSQP may be used.

    Raises
    ------
    SolverNotFound
        The name is unknown or not installed; the message lists the installed ones.
    SolverError
        A QP-only back-end was asked for a problem with cones.
    """
    if name is None:
        name = DEFAULT_SOLVER
    if not isinstance(name, str):
        raise SolverNotFound(repr(name), installed_solvers())
    key = name.strip().upper()
    avail = installed_solvers()
    if key not in avail:
        raise SolverNotFound(name, avail)
    if key in QP_ONLY and not quadratic_only:
        raise SolverError(
            f"{key} solves quadratic programs only, but this problem has second-order cones "
            "(the min-fuel objective Σ‖Δv‖₂, a max_dv or an approach cone); use --method min-energy "
            "or cvxpy without max_dv/cone constraints, or choose CLARABEL, ECOS or SCS",
            solver=key,
            status=None,
        )
    return key


def warn_inaccurate(what: str) -> None:
    """Emit an :class:`AccuracyWarning` pointing at the caller's caller."""
    warnings.warn(what, AccuracyWarning, stacklevel=4)
