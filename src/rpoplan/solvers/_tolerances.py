"""Agreement tolerances per back-end — the one place they live.

A back-end *agrees* with the reference when, at its returned point,

* the relative objective error |J − J_ref| / |J_ref| ≤ ``objective``,
* the largest unit-free constraint residual (each row's residual over the
  Cauchy–Schwarz bound ‖B_i‖‖x‖ + |rhs_i| of what the row can see; see
  :meth:`Formulation.relative_residuals`) ≤ ``residual``,
* the relative solution distance ‖x − x_ref‖ / ‖x_ref‖ ≤ ``distance``,

each plus the reference's own known error (the glideslope QP's
discretisation error, :attr:`Reference.objective_allowance`).

Interior-point and active-set back-ends converge quadratically or finitely:
they get :data:`DEFAULT_TOLERANCE`.  First-order (ADMM / proximal) methods
converge linearly to their stopping tolerances, which is why they get
tightened settings (:data:`rpoplan.backends.SOLVER_OPTIONS`, in the registry
of back-end facts) *and* looser tolerances here; each such entry says why.
Measured values: docs/solvers.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Tolerance", "DEFAULT_TOLERANCE", "TOLERANCES", "NON_UNIQUE_CLASSES", "tolerance_for"]


@dataclass(frozen=True)
class Tolerance:
    """Relative objective error, relative residual and relative solution distance accepted."""

    objective: float
    residual: float
    distance: float
    why: str = ""


#: Interior-point (CLARABEL, ECOS, CVXOPT, PIQP) and active-set / simplex
#: (DAQP, quadprog, HiGHS) back-ends at their default settings: they stop at
#: ~1e-8 relative gap and feasibility *on their own equilibrated data*; on
#: ours that is ≤ 3e-7 relative residual (Clarabel, approach-cone row of the
#: bounded problem), so 1e-6 leaves a margin of three.
DEFAULT_TOLERANCE = Tolerance(1e-6, 1e-6, 1e-4, "interior-point / active-set: converged to ~1e-8 on its own scaling")

# name (lower case) → Tolerance; (name, problem class) overrides it for one class.
TOLERANCES: dict = {
    # SCS: ADMM on the homogeneous self-dual embedding, linear convergence;
    # with eps 1e-8 it still leaves ~6e-6 relative on the approach-cone row
    # of the bounded problem (27 725 iterations).
    "scs": Tolerance(1e-5, 1e-5, 1e-3, "first-order (ADMM), linear convergence to eps"),
    # OSQP: ADMM; polishing (an equality-constrained KKT solve on the active
    # set) normally makes it exact, but when polishing fails the ADMM point is
    # only eps-accurate.
    "osqp": Tolerance(1e-5, 1e-5, 1e-3, "first-order (ADMM); exact only when polishing succeeds"),
    # QPALM: proximal augmented Lagrangian with inexact inner solves.
    "qpalm": Tolerance(1e-5, 1e-5, 1e-3, "first-order (proximal ALM), converges to eps"),
    # ProxQP: proximal augmented Lagrangian (primal-dual), converges to eps_abs
    # in its scaled problem.
    "proxqp": Tolerance(1e-5, 1e-5, 1e-3, "proximal ALM, converges to eps_abs"),
}

#: Problem classes whose optimum need not be unique: an LP's optimal set is a
#: face, and a simplex method (HiGHS, GLPK, SciPy) returns a vertex of it while
#: an interior-point method returns a point inside (measured: 3.6e-3 apart at
#: the same objective to 1e-12 on the over-actuated ℓ1 problem).  The
#: solution distance is reported but not tested for these classes.
NON_UNIQUE_CLASSES = frozenset({"LP"})


def tolerance_for(name: str, problem_class: str | None = None) -> Tolerance:
    """The tolerance of back-end ``name`` (any case) for ``problem_class``.

    Parameters
    ----------
    name : str
        Back-end name, any case.
    problem_class : {"LP", "QP", "SOCP"}, optional
        Selects a (name, class) entry of :data:`TOLERANCES` when there is one.

    Returns
    -------
    tolerance : Tolerance
        The back-end's entry of :data:`TOLERANCES`, else :data:`DEFAULT_TOLERANCE`;
        for a class in :data:`NON_UNIQUE_CLASSES` the distance is ``inf`` (not tested).
    """
    n = name.lower()
    if problem_class is not None and (n, problem_class) in TOLERANCES:
        tol = TOLERANCES[(n, problem_class)]
    else:
        tol = TOLERANCES.get(n, DEFAULT_TOLERANCE)
    if problem_class in NON_UNIQUE_CLASSES:
        tol = Tolerance(tol.objective, tol.residual, math.inf, tol.why + "; distance not tested (LP optima are faces)")
    return tol
