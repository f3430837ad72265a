"""Running a back-end on a convex model, and finding which constraint family makes it infeasible."""

from __future__ import annotations

import contextlib
import warnings

import cvxpy as cp

from .._errors import InfeasibleError, SolverError
from ..backends import quiet_stdout

__all__ = ["run", "diagnose_infeasible"]


def run(problem: cp.Problem, name: str, opts: dict, verbose: bool) -> str:
    """Solve ``problem`` with back-end ``name``; its status, or a SolverError for a back-end that failed."""
    try:
        # Back-ends that print from C (HiGHS' banner) must not reach stdout (--json); verbose asks for it.
        with warnings.catch_warnings(), (contextlib.nullcontext() if verbose else quiet_stdout()):
            # cvxpy warns by itself on inaccurate statuses; we raise our own class instead.
            warnings.simplefilter("ignore")
            problem.solve(solver=name, verbose=verbose, **opts)
    except cp.error.SolverError as exc:
        raise SolverError(
            f"{name} stopped without a solution and without a status (cvxpy: {' '.join(str(exc).split())});"
            " this happens when the back-end's own factorisation fails on badly scaled or nearly degenerate"
            " data: try solver 'CLARABEL', 'ECOS' or 'SCS' (--solver), or check the scenario's timings and magnitudes",
            solver=name, status=cp.SOLVER_ERROR) from exc
    except (TypeError, ValueError) as exc:  # e.g. an unknown solver option
        raise SolverError(f"{name} rejected the problem or its options: {exc}", solver=name,
                          status=None) from exc
    except ArithmeticError as exc:  # raised inside a back-end interface on degenerate data
        raise SolverError(f"{name} failed on the problem data ({type(exc).__name__}: {exc}); try another"
                          " back-end", solver=name, status=cp.SOLVER_ERROR) from exc
    return problem.status


def diagnose_infeasible(model, name: str, opts: dict, status: str) -> InfeasibleError:
    """Drop one constraint family at a time and see which removal restores feasibility."""
    obj = model.problem.objective
    eq_only = cp.Problem(obj, [model.equality])
    if run(eq_only, name, opts, False) in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        culprits = ["targeting constraints (B dv = s_c − A s0)"]
    else:
        culprits = []
        for fam in model.families:
            if not model.families[fam]:
                continue
            rest = [c for f, cs in model.families.items() if f != fam for c in cs]
            relaxed = cp.Problem(obj, [model.equality] + rest)
            if run(relaxed, name, opts, False) in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
                culprits.append(fam)
    active = [f for f, cs in model.families.items() if cs]
    if culprits:
        what = "dropping " + " or ".join(repr(c) for c in culprits) + " alone restores feasibility"
        fix = "relax or remove that constraint set"
    else:
        what = (
            "no single constraint set is to blame; the combination of "
            + ", ".join(repr(f) for f in active) + " is infeasible together"
        )
        fix = "relax several of them"
    err = InfeasibleError(
        f"the convex targeting problem is infeasible as far as {name} can tell (status {status!r}): "
        f"{what}; {fix}",
        solver=name,
        status=status,
    )
    err.culprits = culprits
    return err
