"""One entry point for every targeting method: ``solve(scenario, method)``."""

from __future__ import annotations

from ._errors import ScenarioError
from ._methods import check_method
from .exact import solve_exact
from .plans import Plan
from .scenario import Scenario, load_scenario

__all__ = ["solve"]


def solve(scenario, method: str = "exact", **options) -> Plan:
    """Plan the burns of a scenario.

    Parameters
    ----------
    scenario : Scenario or str or os.PathLike
        A scenario or the path of a TOML scenario file.
    method : {"exact", "min-fuel", "min-fuel-l1", "min-energy"}
        ``exact``: the square solve of Dannemiller eq. (8).  The others go
        through :mod:`rpoplan.convex` (cvxpy): ``min-fuel`` minimises Σ‖Δv‖₂,
        ``min-fuel-l1`` Σ‖Δv‖₁, ``min-energy`` Σ‖Δv‖₂² (on a square system its
        only feasible point is the exact solve).
    **options
        Passed to the method (e.g. ``solver="CLARABEL"``); the exact method
        takes ``max_condition`` only.

    Returns
    -------
    plan : Plan
        Δv of each burn in the scenario's length unit per second, every
        constraint re-checked by propagation (:func:`rpoplan.solve_exact` or
        :func:`rpoplan.convex.solve_convex`).

    Raises
    ------
    ScenarioError
        Unknown method, an option the exact method does not take, or an
        invalid scenario file.
    RpoplanError
        Whatever the method raises (e.g. :class:`NotSquareError`,
        :class:`UncontrollableError`, :class:`SolverError`).
    """
    check_method(method)
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    if method == "exact":
        unknown = sorted(set(options) - {"max_condition"})
        if unknown:
            raise ScenarioError(
                f"option(s) {', '.join(unknown)} have no effect with the exact method (it takes max_condition only);"
                " choose a convex method, e.g. method='min-fuel', to use a solver", field=unknown[0])
        return solve_exact(scenario, **options)
    from . import convex

    return convex.solve_convex(scenario, method=method, **options)
