"""Convex targeting with cvxpy: least fuel, ℓ1 fuel, minimum energy, burn-time grids.

The MM_CW_TGT equality system of Dannemiller (2011), eq. (7), becomes the
equality constraint of a DPP cvxpy problem whose only Parameters are the
initial state and the constraint values, so a plan re-solves for a new
initial state without recompiling.  See docs/convex.md.

Public API
----------
solve_convex(scenario, method="min-fuel", *, solver=None, ...) -> Plan
build_model(scenario, method) -> ConvexModel
ConvexModel            the problem, variables, parameters; solve/resolve/extended
AccuracyWarning        "optimal_inaccurate" or an equality residual above tolerance
primer_vector, lawden_check, PrimerHistory
expand_grid, GridSpec, PathConstraint, position_maps
installed_solvers, DEFAULT_SOLVER, CONVEX_METHODS

The scenario-table parsers (``rpoplan.scenario``) do not import
cvxpy, so reading a scenario with ``[grid]`` or ``[[path]]`` stays light;
everything else is loaded on first access.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_getattr

_EXPORTS = {
    "solve_convex": "._build",
    "build_model": "._build",
    "ConvexModel": "._model",
    "CONVEX_METHODS": "._settings",
    "DEFAULT_TOL": "._settings",
    "AccuracyWarning": "._status",
    "installed_solvers": "..backends",
    "DEFAULT_SOLVER": "..backends",
    "primer_vector": "._primer",
    "lawden_check": "._primer",
    "PrimerHistory": "._primer",
    "expand_grid": "._grid",
    "GridSpec": "..scenario",
    "PathConstraint": "..scenario",
    "position_maps": "..assembly",
}

__all__ = sorted(_EXPORTS)

if TYPE_CHECKING:  # pragma: no cover
    from ._build import build_model, solve_convex
    from ._model import ConvexModel
    from ._settings import CONVEX_METHODS, DEFAULT_TOL
    from ._grid import expand_grid
    from ..assembly import position_maps
    from ._primer import PrimerHistory, lawden_check, primer_vector
    from ..scenario import GridSpec, PathConstraint
    from ..backends import DEFAULT_SOLVER, installed_solvers
    from ._status import AccuracyWarning


# PEP 562: cvxpy is imported when a solver-side name is first used.
__getattr__ = lazy_getattr(__name__, _EXPORTS)


def __dir__():
    return __all__
