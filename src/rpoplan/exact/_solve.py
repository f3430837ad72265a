"""Exact MM_CW_TGT targeting: the square solve of Dannemiller eq. (8)."""

from __future__ import annotations

import numpy as np

from ..assembly import MAX_CONDITION, Controllability, LinearSystem, assemble, require_controllable
from .._errors import NotSquareError, ScenarioError
from ..safety import assess
from ..plans import Plan, check_plan, make_plan
from ..scenario import Scenario

__all__ = ["solve_exact", "as_system", "check_square"]


def as_system(obj) -> LinearSystem:
    if isinstance(obj, LinearSystem):
        return obj
    if isinstance(obj, Scenario):
        return assemble(obj)
    raise TypeError(f"expected a Scenario or LinearSystem, got {type(obj).__name__}")


def check_square(system: LinearSystem, max_condition: float) -> Controllability:
    n, m = system.shape
    if n == 0:
        raise ScenarioError("the scenario has no constraints; add [[constraint]] tables", field="constraint")
    if m == 0:
        raise ScenarioError("the scenario has no burns; add [[burn]] tables", field="burn")
    if n != m:
        raise NotSquareError(n, m)
    return require_controllable(system, max_condition=max_condition)


def solve_exact(scenario, *, max_condition: float = MAX_CONDITION) -> Plan:
    """Solve a square MM_CW_TGT system exactly (Dannemiller eq. 8).

    ``dv = B⁻¹ (s_c − A s0)``, computed by an LU solve (never an explicit inverse).

    Parameters
    ----------
    scenario : Scenario or LinearSystem
    max_condition : float
        Largest accepted physical condition number κ of B, judged on B
        nondimensionalised with ω (:func:`rpoplan.assembly.physical_condition`),
        not on the row-normalised B.

    Returns
    -------
    plan : Plan
        ``method="exact"``; Δv in the scenario's length unit per second, each
        constraint re-checked by propagation; ``info`` holds
        ``condition_number`` (κ), ``max_relative_residual``, ``linearity`` (the
        largest excursion ratio of :func:`rpoplan.plans.linearity`) and, when the
        scenario has them, ``inequality_violation`` (caps and bounds) and
        ``path`` (a tuple of :class:`~rpoplan.plans.PathCheck`).

    Raises
    ------
    ScenarioError
        No constraints or no burns.
    NotSquareError
        The numbers of constraints and burn components differ.
    UncontrollableError
        κ > ``max_condition`` or a burn component affects nothing; the error
        names the constraints that cannot be met together and the idle components.
    PlanCheckError
        The plan misses a constraint beyond the backward-error tolerance or
        leaves the linear model's region.
    InequalityError
        The plan breaks a burn cap, a component bound or a path constraint
        (the exact method cannot enforce them).

    Warns
    -----
    IllConditionedWarning
        κ above :data:`rpoplan.assembly.WARN_CONDITION`.
    LinearityWarning
        The trajectory approaches the linear model's limits.
    """
    system = as_system(scenario)
    diag = check_square(system, max_condition)
    dv = np.linalg.solve(system.B, system.rhs())
    plan = make_plan(system, dv, "exact", info={"condition_number": diag.condition_number})
    checked = check_plan(plan)
    plan.info["max_relative_residual"] = checked["max_relative_residual"]
    plan.info["linearity"] = checked["linearity"]["ratio"]
    _check_inequalities(plan)
    assess(plan)  # keep-out zones and passive safety, when the scenario has them: reported, not enforced
    return plan


_CONVEX_HINT = ("the exact method solves the equality system only and cannot enforce it: use --method min-fuel"
                " (or min-fuel-l1, min-energy), i.e. rpoplan.solve(scenario, method='min-fuel')")


def _check_inequalities(plan: Plan) -> None:
    """The exact plan against the scenario's caps, bounds and path constraints: a violation is an error."""
    sc = plan.scenario
    caps = any(b.max_dv is not None or b.bounds for b in sc.burns)
    paths = sc.extensions.get("path", ())
    if not caps and not paths:
        return
    from ..plans import InequalityError, check_burn_limits, check_paths  # only a scenario with limits needs them

    if caps:
        plan.info["inequality_violation"] = check_burn_limits(plan, method_hint=_CONVEX_HINT)
    if paths:
        checks = check_paths(plan, paths)
        plan.info["path"] = tuple(checks)
        bad = [c for c in checks if not c.ok]
        if bad:
            c = max(bad, key=lambda c: c.worst / c.scale)
            raise InequalityError(
                f"the exact plan breaks path constraint {c.label} by {c.worst:.4g} {sc.length_unit} at"
                f" t = {c.time:.6g} s ({c.worst / c.scale:.1e} of its scale); {_CONVEX_HINT}")


