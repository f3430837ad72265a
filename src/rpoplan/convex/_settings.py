"""The convex methods' settings: tolerances, Clarabel options, re-solve strategies (one home)."""

from __future__ import annotations

from .._methods import CONVEX_METHODS  # re-exported: the convex modules and rpoplan.convex read it here

__all__ = ["CONVEX_METHODS", "DEFAULT_TOL", "REDUCED_SETTINGS", "RESOLVE_SETTINGS", "MAX_PATH_ROUNDS",
           "RESOLVE_STRATEGIES"]

#: Relative equality residual accepted after polishing (|B dv − rhs|_i over
#: ‖B_i‖‖dv‖ + |rhs_i|, see :meth:`ConvexModel.relative_residual`).
DEFAULT_TOL = 1e-6

#: Clarabel settings of the reduced (active-set) problems on a burn-time grid,
#: before the user's solver_options (without a grid, the direct path keeps
#: Clarabel's defaults, as a full solve does).  Gap and feasibility 1e-10 instead of the default 1e-8: the
#: certificate reads the dual to 1e-7, and along the objective's flat
#: directions (a burn shared by adjacent grid times) the primal is fixed only
#: to ~√gap; a tight gap costs ~2 iterations on a problem of a few dozen burns.
REDUCED_SETTINGS = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}

#: Clarabel settings of every active-set re-solve.  Iterative refinement of
#: the KKT solves halves the time of these small problems and is not needed:
#: "Solved" still means Clarabel's residual and gap tolerances were met, the
#: certificate is checked on the returned point, and the polish step projects
#: it onto the equality set.
RESOLVE_SETTINGS = {"iterative_refinement_enable": False}

#: Rounds of added epochs before a path constraint that still breaks between them is an error.
MAX_PATH_ROUNDS = 20

#: Accepted values of ``ConvexModel.resolve(strategy=…)``.
RESOLVE_STRATEGIES = ("auto", "active-set", "full")
