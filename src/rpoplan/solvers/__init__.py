"""Cross-validation: one rpoplan formulation posed for every installed back-end, each against a reference.

"Which solver can I trust for this problem, and how far apart are they?"

* :func:`available_backends` — the conic back-ends cvxpy can reach and the QP
  back-ends qpsolvers can reach here (``pip install 'rpoplan[solvers]'`` adds
  the open-source set).
* :func:`formulate` — an rpoplan problem (exact-as-equality, least-fuel SOCP,
  its ℓ1 LP and energy QP variants, the glideslope QP) as a
  :class:`Formulation` that can hand its data to either interface.
* :func:`solve_formulation` — solve it with one named back-end; a
  :class:`BackendResult` with status, objective, primal and dual solution,
  iterations and wall time, and self-checks.
* :func:`cross_validate` — every applicable back-end against the reference
  (exact solve, closed form, or tightly solved Clarabel), with the tolerances
  of :data:`TOLERANCES`.  Also ``rpoplan compare PROBLEM.toml``.

Importing this package does not import cvxpy or qpsolvers; they are loaded
when a back-end list is first asked for or a problem is built.  See
docs/solvers.md.
"""

from __future__ import annotations

from ._compare import Comparison, ComparisonRow, applicable_backends, cross_validate, solve_formulation
from ._formulate import default_method, formulate
from ._formulation import FORMULATION_OF_METHOD, KINDS, REFERENCE_OPTIONS, Formulation, Reference
from ..backends import (
    FIRST_ORDER,
    INSTALL_HINTS,
    PD_ONLY,
    PROBLEM_CLASSES,
    SOLVER_OPTIONS,
    Backend,
    available_backends,
    available_solvers,
    conic_backends,
    get_backend,
    qp_backends,
    solver_options,
)
from ._result import SOLVED, STATUSES, BackendResult
from ._tolerances import DEFAULT_TOLERANCE, NON_UNIQUE_CLASSES, TOLERANCES, Tolerance, tolerance_for

__all__ = [
    "Backend",
    "BackendResult",
    "Comparison",
    "ComparisonRow",
    "DEFAULT_TOLERANCE",
    "FIRST_ORDER",
    "INSTALL_HINTS",
    "PD_ONLY",
    "Formulation",
    "KINDS",
    "FORMULATION_OF_METHOD",
    "NON_UNIQUE_CLASSES",
    "PROBLEM_CLASSES",
    "REFERENCE_OPTIONS",
    "Reference",
    "SOLVED",
    "SOLVER_OPTIONS",
    "STATUSES",
    "TOLERANCES",
    "Tolerance",
    "applicable_backends",
    "available_backends",
    "available_solvers",
    "conic_backends",
    "cross_validate",
    "default_method",
    "formulate",
    "get_backend",
    "qp_backends",
    "solve_formulation",
    "solver_options",
    "tolerance_for",
]
