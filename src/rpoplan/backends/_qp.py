"""One uniform QP call, qpsolvers-style: ``min ½xᵀPx + qᵀx  s.t.  Ax = b, lb ≤ x ≤ ub``.

Every qpsolvers back-end, and cvxpy (with Clarabel) as one more, through the
same signature; the back-end's own status is mapped to an honest normalised
one (a found solution whose status says "inaccurate", or a status this module
does not know, is ``optimal_inaccurate``, never ``optimal``).  It never raises
for a back-end failure: the :class:`QPSolution` says what happened.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from ._quiet import quiet_stdout

__all__ = ["QPSolution", "solve_qp", "DENSE_MAX_VARIABLES", "normalise_status"]


@dataclass(eq=False)
class QPSolution:
    """What one back-end returned.

    Attributes
    ----------
    x, y : ndarray or None
        Primal solution and equality multipliers (qpsolvers' convention).
    status : str
        ``optimal``, ``optimal_inaccurate``, ``infeasible``, ``unbounded``,
        ``user_limit``, ``failed`` or ``skipped``.
    raw_status : str or None
        The back-end's own.
    iterations : int or None
    time_s : float
        Wall time of the call.
    error : str or None
        Why there is no (optimal) solution.
    extras : dict
        Back-end specific (warnings issued, solve time without setup, …).
    """

    x: np.ndarray | None = None
    y: np.ndarray | None = None
    status: str = "failed"
    raw_status: str | None = None
    iterations: int | None = None
    time_s: float = 0.0
    error: str | None = None
    extras: dict = field(default_factory=dict)

    @property
    def optimal(self) -> bool:
        return self.status == "optimal"


#: Largest QP handed to a dense back-end.  Their work grows as n³, so the bundled glideslope
#: scenarios' QP (3002 variables at qp_steps = 1000) would leave `rpoplan compare` waiting on
#: cvxpy's DAQP, CVXOPT and ProxQP; above the limit they are skipped with the reason.
DENSE_MAX_VARIABLES = 2000


def _raw_status(extras: dict) -> str | None:
    for key in ("status", "infostring"):
        if key in extras:
            return str(extras[key])
    info = extras.get("info")
    if info is not None:
        for attr in ("status", "status_val"):
            if hasattr(info, attr):
                return str(getattr(info, attr))
    return None


def _iterations(extras: dict) -> int | None:
    for key in ("iter", "iterations", "num_iters"):
        v = extras.get(key)
        if v is not None:
            try:
                return int(np.max(v))  # quadprog gives an array (iterations, deletions)
            except (TypeError, ValueError):
                pass
    info = extras.get("info")
    if info is not None:
        for attr in ("iter", "iterations"):
            if hasattr(info, attr):
                try:
                    return int(getattr(info, attr))
                except (TypeError, ValueError):
                    pass
    return None


#: Words of a back-end's own status that mean a solve to reduced accuracy (Clarabel
#: "AlmostSolved", OSQP "solved inaccurate", ECOS "Close to optimal", …).
_INACCURATE_WORDS = ("almost", "inaccurate", "reduced", "low_accuracy", "close to", "soft")
#: Words that mean a converged optimum ("Solved", "PROXQP_SOLVED", "optimal", ECOS "Optimal solution found").
_OPTIMAL_WORDS = ("solved", "optimal", "success", "converged")


def normalise_status(found: bool, raw: str | None) -> str:
    """Normalised status from qpsolvers' ``Solution.found`` and the back-end's own status.

    ``optimal`` needs both: found, and a raw status that says solved/optimal (or none
    reported, e.g. HiGHS, DAQP, quadprog, whose ``found`` is their only status).  A
    found solution whose raw status says it is inaccurate, or is a status this
    mapping does not know, is ``optimal_inaccurate`` — never ``optimal``.
    """
    low = (raw or "").lower()
    if found:
        if any(w in low for w in _INACCURATE_WORDS):
            return "optimal_inaccurate"
        if raw is None or any(w in low for w in _OPTIMAL_WORDS):
            return "optimal"
        return "optimal_inaccurate"
    if "infeas" in low:
        return "infeasible"
    if "unbound" in low:
        return "unbounded"
    if ("max" in low and "iter" in low) or "time" in low and "limit" in low:
        return "user_limit"
    return "failed"


def solve_qp(P, q, A, b, lb=None, ub=None, *, solver: str, options: dict | None = None, factor=None) -> QPSolution:
    """Solve a QP with one back-end.

    Parameters
    ----------
    P, A : scipy.sparse matrix or ndarray
    q, b : ndarray
    lb, ub : ndarray, optional
    solver : str
        A qpsolvers back-end name (lower case), or ``"cvxpy"``: cvxpy with
        Clarabel, the objective posed as ½‖F x‖² with ``factor`` F (FᵀF = P).
    options : dict, optional
        Back-end settings.
    factor : sparse matrix, optional
        For ``"cvxpy"``; default ``psd_wrap(P)`` through ``quad_form``.

    Returns
    -------
    QPSolution
    """
    t0 = time.perf_counter()
    if solver == "cvxpy":
        return _solve_cvxpy(P, q, A, b, lb, ub, options, factor, t0)
    import qpsolvers
    import scipy.sparse as sp

    res = QPSolution()
    n = int(P.shape[0])
    if solver not in qpsolvers.sparse_solvers:
        if n > DENSE_MAX_VARIABLES:
            res.status = "skipped"
            res.error = (f"{solver} takes dense matrices only; {n} variables exceed the limit of"
                         f" {DENSE_MAX_VARIABLES} (its O(n³) work would take minutes)")
            return res
        dense = lambda M: M.toarray() if sp.issparse(M) else M  # noqa: E731
        P, A = dense(P), dense(A)
    else:
        P, A = sp.csc_matrix(P), sp.csc_matrix(A)
    problem = qpsolvers.Problem(P, q, A=A, b=b, lb=lb, ub=ub)
    try:
        with warnings.catch_warnings(record=True) as caught, quiet_stdout():
            warnings.simplefilter("always")
            sol = qpsolvers.solve_problem(problem, solver=solver, **(options or {}))
    except Exception as exc:  # noqa: BLE001 - inside the back-end, e.g. quadprog's "constraints are inconsistent"
        res.time_s = time.perf_counter() - t0
        res.error = f"{type(exc).__name__}: {exc}".strip()
        return res
    res.time_s = time.perf_counter() - t0
    if caught:
        res.extras["warnings"] = [str(w.message) for w in caught]
    extras = sol.extras or {}
    res.raw_status = _raw_status(extras)
    res.iterations = _iterations(extras)
    if extras.get("solve_time") is not None:
        res.extras["solve_time"] = float(extras["solve_time"])
    found = bool(sol.found) and sol.x is not None and bool(np.all(np.isfinite(sol.x)))
    res.status = normalise_status(found, res.raw_status)
    if res.status == "optimal_inaccurate":
        res.error = f"{solver} reports status {res.raw_status!r}: a solve to reduced accuracy, not optimal"
    if not found:
        res.error = f"{solver} found no solution" + (f" (status {res.raw_status})" if res.raw_status else "")
        return res
    res.x = np.asarray(sol.x, dtype=float)
    res.y = None if sol.y is None else np.asarray(sol.y, dtype=float)
    return res


def _solve_cvxpy(P, q, A, b, lb, ub, options, factor, t0) -> QPSolution:
    import cvxpy as cp

    res = QPSolution()
    n = int(P.shape[0])
    x = cp.Variable(n)
    quad = 0.5 * cp.sum_squares(factor @ x) if factor is not None else 0.5 * cp.quad_form(x, cp.psd_wrap(P))
    cons = [A @ x == b]
    if lb is not None:
        cons.append(x >= lb)
    if ub is not None:
        cons.append(x <= ub)
    prob = cp.Problem(cp.Minimize(quad + q @ x), cons)
    try:
        with warnings.catch_warnings(), quiet_stdout():
            warnings.simplefilter("ignore")
            prob.solve(solver=cp.CLARABEL, **(options or {}))
    except cp.error.SolverError as exc:
        res.time_s = time.perf_counter() - t0
        res.error = f"cvxpy/Clarabel failed: {exc}"
        return res
    res.time_s = time.perf_counter() - t0
    res.raw_status = str(prob.status)
    res.status = {"optimal": "optimal", "optimal_inaccurate": "optimal_inaccurate", "infeasible": "infeasible",
                  "unbounded": "unbounded", "user_limit": "user_limit"}.get(res.raw_status, "failed")
    if prob.solver_stats is not None and prob.solver_stats.num_iters is not None:
        res.iterations = int(prob.solver_stats.num_iters)
    if x.value is not None and res.status in ("optimal", "optimal_inaccurate"):
        res.x = np.asarray(x.value, dtype=float)
        dv = cons[0].dual_value
        res.y = None if dv is None else np.asarray(dv, dtype=float)
    else:
        res.error = f"cvxpy returned status {res.raw_status!r}"
    return res
