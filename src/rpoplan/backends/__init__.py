"""Numerical back-ends: the one registry of their facts, and silencing their chatter.

Below the methods, which call the back-ends: the convex methods resolve a
cvxpy back-end here (:func:`resolve_cvxpy_solver`), the glideslope QP and the
cross-validation (:mod:`rpoplan.solvers`) solve QPs through :func:`solve_qp`.
Importing this package imports neither cvxpy nor qpsolvers.
"""

from ._qp import QPSolution, solve_qp
from ._quiet import quiet_stdout
from ._registry import (
    ACCURATE_QP_OPTIONS,
    ACCURATE_QP_SOLVERS,
    DEFAULT_SOLVER,
    FIRST_ORDER,
    INSTALL_HINTS,
    PD_ONLY,
    PROBLEM_CLASSES,
    SOLVER_OPTIONS,
    STATUS_MESSAGES,
    Backend,
    accepts_cones,
    accurate_qp_options,
    accurate_qp_solvers,
    available_backends,
    available_solvers,
    conic_backends,
    get_backend,
    installed_solvers,
    qp_backends,
    resolve_cvxpy_solver,
    solver_options,
)

__all__ = [
    "ACCURATE_QP_OPTIONS", "ACCURATE_QP_SOLVERS", "SOLVER_OPTIONS", "accurate_qp_options", "accurate_qp_solvers",
    "solver_options",
    "Backend", "DEFAULT_SOLVER", "FIRST_ORDER", "INSTALL_HINTS", "PD_ONLY", "PROBLEM_CLASSES", "QPSolution",
    "STATUS_MESSAGES", "accepts_cones", "available_backends", "available_solvers", "conic_backends", "get_backend",
    "installed_solvers", "qp_backends", "quiet_stdout", "resolve_cvxpy_solver", "solve_qp",
]
