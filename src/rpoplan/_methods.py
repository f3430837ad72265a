"""The targeting methods, by name: the one list the command line, the sweep and the library share.

``exact`` is the square solve of Dannemiller eq. (8); the others are the
convex methods with their objective (Σ‖Δv‖₂, Σ‖Δv‖₁, Σ‖Δv‖₂²).
"""

from __future__ import annotations

from ._errors import ScenarioError, suggest

__all__ = ["METHODS", "CONVEX_METHODS", "NORM_KINDS", "check_method"]

#: Convex method → its objective kind: ``l2`` Σ‖Δv_k‖₂ (SOCP), ``l1`` Σ‖Δv_k‖₁ (LP), ``energy`` Σ‖Δv_k‖₂² (QP).
CONVEX_METHODS = {"min-fuel": "l2", "min-fuel-l1": "l1", "min-energy": "energy"}

#: The objective kinds that are a sum of per-burn norms (a fuel): the active-set re-solve, the primer vector and
#: Lawden's conditions apply to them, and their value is a speed.
NORM_KINDS = ("l2", "l1")

#: Every targeting method.
METHODS = ("exact", *CONVEX_METHODS)

# Names that once were methods, and what they are now.
_RETIRED = {
    "cvxpy": "it is 'min-energy' (Σ‖Δv‖², whose only feasible point on a square system is the exact solve); the"
             " cvxpy formulation itself is rpoplan.convex.build_model(scenario, 'min-energy')",
}


def check_method(method, allowed=METHODS, field: str = "method") -> str:
    """Return ``method`` if it is one of ``allowed``, else raise naming the valid ones (and a retired name's successor)."""
    if isinstance(method, str) and method in allowed:
        return method
    why = f"; the method {method!r} was retired: {_RETIRED[method]}" if method in _RETIRED else ""
    raise ScenarioError(
        f"unknown method {method!r}{suggest(str(method), allowed)}; choose one of {', '.join(allowed)}{why}",
        field=field,
    )
