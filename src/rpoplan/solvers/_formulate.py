"""The formulation of a scenario for a method (the factory of the cross-validation)."""

from __future__ import annotations



from .._errors import ScenarioError, suggest
from ..scenario import Scenario, load_scenario

from ._dv import DvFormulation
from ._formulation import FORMULATION_OF_METHOD, Formulation
from ._glideslope import GlideslopeFormulation

__all__ = ["formulate", "default_method"]


def default_method(scenario: Scenario) -> str:
    """``glideslope`` with a [glideslope] table, ``exact`` for a square scenario, else ``min-fuel``.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    method : {"glideslope", "exact", "min-fuel"}
        ``exact`` when there is no [grid] and as many burn components as
        (at least one) constraints.
    """
    if "glideslope" in scenario.extensions:
        return "glideslope"
    if "grid" not in scenario.extensions and scenario.constraints and scenario.n_components == len(scenario.constraints):
        return "exact"
    return "min-fuel"


def formulate(scenario, method: str | None = None, *, steps: int | None = None) -> Formulation:
    """The formulation of a scenario for a method.

    Parameters
    ----------
    scenario : Scenario or str or os.PathLike
    method : {"exact", "min-fuel", "min-fuel-l1", "min-energy", "glideslope"}, optional
        Default: :func:`default_method`.
    steps : int, optional
        Glideslope QP steps N (default: the scenario's ``qp_steps``).

    Returns
    -------
    formulation : Formulation
        A ``DvFormulation`` (variable: the burn components, in the scenario's
        length unit per second) or a ``GlideslopeFormulation`` (the discretised
        QP, SI units), with its problem class and the interfaces that can pose it.

    Raises
    ------
    ScenarioError
        Unknown method, a method the scenario cannot take (``exact`` on a
        non-square system, ``glideslope`` without a [glideslope] table), or
        the errors of :func:`rpoplan.convex.build_model`.
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    if method is None:
        method = default_method(scenario)
    if method not in FORMULATION_OF_METHOD:
        raise ScenarioError(
            f"unknown method {method!r}{suggest(str(method), FORMULATION_OF_METHOD)}; choose one of {', '.join(FORMULATION_OF_METHOD)}",
            field="method",
        )
    kind = FORMULATION_OF_METHOD[method]
    if kind == "glideslope-qp":
        gp = scenario.extensions.get("glideslope")
        if gp is None:
            raise ScenarioError(
                "method 'glideslope' needs a [glideslope] table in the scenario; choose exact, min-fuel, "
                "min-fuel-l1 or min-energy",
                field="method",
                source=scenario.source,
            )
        n = gp.qp_steps if steps is None else steps
        return GlideslopeFormulation(gp, n, name=scenario.name)
    if "glideslope" in scenario.extensions and not scenario.burns:
        raise ScenarioError(
            f"method {method!r} needs burns and constraints, but this scenario only has a [glideslope] table; "
            "use method 'glideslope' (--method glideslope)",
            field="method",
            source=scenario.source,
        )
    return DvFormulation(scenario, kind)
