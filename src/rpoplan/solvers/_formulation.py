"""rpoplan's formulations as small objects that hand each back-end interface its data.

A :class:`Formulation` knows its ``kind``, its ``problem_class`` (LP, QP or
SOCP), how to build the problem for cvxpy (:meth:`Formulation.cvxpy_problem`)
and, where it is a QP with only equalities and bounds, for qpsolvers
(:meth:`Formulation.qp_problem`); how to evaluate its objective and its
constraint residuals at any point in the scenario's units; and its reference
solution (:meth:`Formulation.reference`).

Kinds
-----
``exact-equality``
    ``B dv = rhs`` on a square system (Dannemiller eq. 7).  Its only feasible
    point is the exact solve (eq. 8); posed as min Σ‖Δv_k‖₂² subject to the
    equality (the ``min-energy`` model of :mod:`rpoplan.convex` on a square
    system).  Reference:
    :func:`rpoplan.solve_exact`.
``min-fuel`` (SOCP), ``min-fuel-l1`` (LP), ``min-energy`` (QP)
    The convex methods of :mod:`rpoplan.convex`, built by
    :func:`rpoplan.convex.build_model`.  A ``max_dv`` cap or an approach cone
    makes any of them an SOCP.  Reference: Clarabel through cvxpy with tight
    tolerances (:data:`~rpoplan.solvers.REFERENCE_OPTIONS`).
``glideslope-qp``
    The discretised glideslope QP of :func:`rpoplan.glideslope.build_qp`.
    Reference: the closed-form optimum (Zanetti & Clark, eq. 47).  The
    discrete optimum differs from it by the O(h²) discretisation error, which
    is measured by a direct sparse solve of the QP's KKT system (no
    optimisation back-end) and allowed for in the agreement test.

The QP data for qpsolvers uses the convex layer's scaling idea (unit-norm
equality rows, a variable of order one): ``y = dv / v_ref``,
``v_ref = ‖B_n⁺ r_n‖₂``; minimise ``yᵀy`` subject to ``B_n y = r_n / v_ref``.
Everything reported is unscaled.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .._methods import CONVEX_METHODS

__all__ = ["Formulation", "Reference", "CvxpyProblem", "QPData", "FORMULATION_OF_METHOD", "KINDS", "REFERENCE_OPTIONS"]

#: User-facing method name → kind (``rpoplan compare --method``): the targeting methods of
#: :data:`rpoplan._methods.METHODS` (a convex method's kind is its name) and the glideslope QP.
FORMULATION_OF_METHOD = {"exact": "exact-equality", **{m: m for m in CONVEX_METHODS}, "glideslope": "glideslope-qp"}

KINDS = tuple(FORMULATION_OF_METHOD.values())

# kind → rpoplan.convex method: the square system is posed as min-energy (module docstring)
_CONVEX_METHOD = {"exact-equality": "min-energy", **{m: m for m in CONVEX_METHODS}}

#: Tight Clarabel settings of the reference solve (via cvxpy).  1e-11 is
#: what Clarabel reaches on these problems without stopping "AlmostSolved".
REFERENCE_OPTIONS = {
    "tol_gap_abs": 1e-11,
    "tol_gap_rel": 1e-11,
    "tol_feas": 1e-11,
    "tol_ktratio": 1e-9,
    "max_iter": 500,
}


@dataclass(frozen=True, eq=False)
class Reference:
    """The solution every back-end is compared with.

    Attributes
    ----------
    label : str
        What it is, e.g. ``"exact solve (Dannemiller eq. 8)"``.
    objective : float or None
        In the formulation's units.
    x : ndarray or None
        In the formulation's variable (see :attr:`BackendResult.x`).
    ok : bool
        False when the reference itself could not be computed (e.g. an
        infeasible problem); ``error`` says why and no row can agree.
    error : str or None
    objective_allowance, distance_allowance : float
        Known difference between the reference and the exact optimum of the
        formulation (the glideslope QP's discretisation error, relative);
        added to every back-end's tolerance.
    time_s : float
    """

    label: str
    objective: float | None
    x: np.ndarray | None
    ok: bool = True
    error: str | None = None
    objective_allowance: float = 0.0
    distance_allowance: float = 0.0
    time_s: float = 0.0
    extras: dict | None = None


@dataclass(eq=False)
class CvxpyProblem:
    """A cvxpy problem with the accessors the cvxpy back-end family needs.

    Attributes
    ----------
    problem : cvxpy.Problem
    get_x : callable () -> ndarray or None
        The solution in the formulation's variable after a solve.
    equality : cvxpy.Constraint or None
        The equality whose multipliers are reported.
    dual_from : callable (ndarray) -> ndarray
        cvxpy's multiplier of ``equality`` → :attr:`BackendResult.duals`.
    """

    problem: Any
    get_x: Callable[[], Any]
    equality: Any = None
    dual_from: Callable[[np.ndarray], np.ndarray] = lambda nu: nu


@dataclass(eq=False)
class QPData:
    """``min ½ zᵀPz + qᵀz  s.t.  A z = b, lb ≤ z ≤ ub`` for qpsolvers (sparse csc).

    ``x_from(z)`` maps the QP variable to the formulation's variable and
    ``dual_from(y)`` qpsolvers' equality multipliers to :attr:`BackendResult.duals`.
    """

    P: Any
    q: np.ndarray
    A: Any
    b: np.ndarray
    lb: np.ndarray | None = None
    ub: np.ndarray | None = None
    x_from: Callable[[np.ndarray], np.ndarray] = lambda z: z
    dual_from: Callable[[np.ndarray], np.ndarray] = lambda y: y

    @property
    def n(self) -> int:
        return int(self.P.shape[0])


class Formulation:
    """Base class: one rpoplan problem, posed for any back-end interface.

    Attributes
    ----------
    kind : str
        One of :data:`KINDS`.
    problem_class : {"LP", "QP", "SOCP"}
    method : str
        The user-facing method (a key of :data:`FORMULATION_OF_METHOD`).
    name : str
        Scenario name.
    interfaces : tuple of str
        Interfaces that can pose it: ``"cvxpy"`` and/or ``"qpsolvers"``.
    objective_unit : str
    strictly_convex : bool
        P positive definite (quadprog-like back-ends need it).
    """

    kind: str
    problem_class: str
    method: str
    name: str
    interfaces: tuple[str, ...]
    objective_unit: str
    #: True when the QP's P is positive definite (not only semidefinite).
    strictly_convex: bool = False

    # -- to be provided by subclasses ------------------------------------
    def cvxpy_problem(self) -> CvxpyProblem:  # pragma: no cover - abstract
        """The problem posed for the cvxpy back-ends.

        Returns
        -------
        problem : CvxpyProblem
            The cvxpy problem with its solution and multiplier accessors.
        """
        raise NotImplementedError

    def qp_problem(self) -> QPData:  # pragma: no cover - abstract
        """The problem posed for qpsolvers (``"qpsolvers"`` in :attr:`interfaces`).

        Returns
        -------
        data : QPData
            The sparse QP with the maps from its variable and multipliers to the formulation's.
        """
        raise NotImplementedError

    def objective(self, x) -> float:  # pragma: no cover - abstract
        """The objective at a solution, recomputed from it.

        Parameters
        ----------
        x : array_like
            A solution in the formulation's variable (see :attr:`BackendResult.x`).

        Returns
        -------
        value : float
            The objective, in :attr:`objective_unit`.
        """
        raise NotImplementedError

    def residuals(self, x) -> tuple[np.ndarray, tuple[str, ...], tuple[str, ...]]:  # pragma: no cover
        """(values, row labels, row units): equality residuals and inequality violations.

        Parameters
        ----------
        x : array_like
            A solution in the formulation's variable.

        Returns
        -------
        values : ndarray
            Equality residuals (signed) and inequality violations (> 0 where broken), each in its row's unit.
        labels, units : tuple of str
            Each row's label and unit.
        """
        raise NotImplementedError

    def relative_residuals(self, x) -> np.ndarray:  # pragma: no cover - abstract
        """The residuals of a solution, each relative to what its row can see.

        Parameters
        ----------
        x : array_like
            A solution in the formulation's variable.

        Returns
        -------
        residuals : ndarray
            |residual_i| over the Cauchy–Schwarz bound of row i, dimensionless.
        """
        raise NotImplementedError

    def distance(self, x, ref: Reference) -> float:  # pragma: no cover - abstract
        """The distance of a solution from the reference's.

        Parameters
        ----------
        x : array_like
            A solution in the formulation's variable.
        ref : Reference
            The reference it is measured against.

        Returns
        -------
        distance : float
            Relative, dimensionless: ‖x − x_ref‖ / ‖x_ref‖ (glideslope: the control's largest error over its
            largest value).
        """
        raise NotImplementedError

    def _reference(self) -> Reference:  # pragma: no cover - abstract
        raise NotImplementedError

    # -- shared -----------------------------------------------------------
    @property
    def n_variables(self) -> int:  # pragma: no cover - abstract
        raise NotImplementedError

    def reference(self) -> Reference:
        """The reference solution (computed once).

        Returns
        -------
        reference : Reference
            The solution every back-end is compared with, with its computing time in ``time_s`` (s).
        """
        ref = self.__dict__.get("_ref")
        if ref is None:
            t = time.perf_counter()
            ref = self._reference()
            object.__setattr__(ref, "time_s", time.perf_counter() - t)
            self.__dict__["_ref"] = ref
        return ref

    def accepts(self, backend) -> bool:
        """True when ``backend`` (a :class:`~rpoplan.solvers.Backend`) can take this formulation.

        Parameters
        ----------
        backend : Backend
            A registered back-end.

        Returns
        -------
        bool
            The back-end's interface can pose this formulation and it solves its problem class.
        """
        return backend.interface in self.interfaces and backend.accepts(self.problem_class)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(kind={self.kind!r}, class={self.problem_class}, n={self.n_variables}, name={self.name!r})"
