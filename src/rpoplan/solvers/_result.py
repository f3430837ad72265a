"""The uniform result of one back-end on one formulation (qpsolvers' ``Solution`` is the model)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["BackendResult", "STATUSES", "SOLVED"]

#: Normalised statuses.  ``optimal``/``optimal_inaccurate`` carry a solution;
#: ``failed`` is a crash, a missing binary or an unknown non-optimal status
#: (the reason is in ``error``); ``skipped`` is a back-end not run on purpose
#: (e.g. a dense-only solver on a problem too large to densify).
STATUSES = ("optimal", "optimal_inaccurate", "infeasible", "unbounded", "user_limit", "failed", "skipped")

#: Statuses that come with a primal solution.
SOLVED = ("optimal", "optimal_inaccurate")


@dataclass(eq=False)
class BackendResult:
    """What one back-end returned for one :class:`~rpoplan.solvers.Formulation`.

    Attributes
    ----------
    solver : str
        Back-end name as its interface spells it (``ECOS``, ``osqp``).
    interface : {"cvxpy", "qpsolvers"}
    status : str
        One of :data:`STATUSES`.
    objective : float or None
        The formulation's objective at ``x`` in the scenario's units
        (Σ‖Δv‖₂ in length/s, Σ‖Δv‖₁, Σ‖Δv‖₂² in (length/s)², or the glideslope
        J = ½∫uᵀu dt in m²/s³), recomputed from ``x`` rather than taken from
        the back-end, so every back-end is measured the same way.
    x : ndarray or None
        Primal solution: burn components ``dv`` in length/s ordered as
        ``formulation.system.col_labels``; for the glideslope QP the
        nondimensional QP variable of :func:`rpoplan.glideslope.build_qp`.
    duals : ndarray or None
        Multipliers λ of the equality rows, with the convention
        ∇J(x) + Bᵀλ = 0 (unscaled for the Δv formulations; for the glideslope
        QP those of its scaled rows).  ``None`` when the back-end gives none.
    iterations : int or None
        As reported by the back-end, when it reports them.
    time_s : float
        Wall time of the call, s (for cvxpy back-ends it includes cvxpy's
        compilation of the problem for that back-end).
    error : str or None
        Why there is no (optimal) solution: the back-end's message or exception.
    raw_status : str or None
        The back-end's own status string.
    extras : dict
        Back-end specific information (solve time without compilation,
        warnings it issued, …).
    formulation : Formulation
    """

    solver: str
    interface: str
    status: str
    objective: float | None = None
    x: np.ndarray | None = None
    duals: np.ndarray | None = None
    iterations: int | None = None
    time_s: float = 0.0
    error: str | None = None
    raw_status: str | None = None
    extras: dict[str, Any] = field(default_factory=dict)
    formulation: Any = field(default=None, repr=False)

    @property
    def key(self) -> str:
        """``interface:solver``."""
        return f"{self.interface}:{self.solver}"

    @property
    def found(self) -> bool:
        """True when the back-end returned a primal solution."""
        return self.status in SOLVED and self.x is not None

    def residuals(self) -> np.ndarray:
        """Constraint residuals (equalities) and violations (inequalities), each in its row's unit.

        See :meth:`Formulation.residuals`; ``labels`` and ``units`` of the rows
        are given by :meth:`Formulation.residual_rows`.

        Returns
        -------
        residuals : ndarray, shape (n_rows,)
            Equality residuals (signed) then inequality violations (> 0 where broken), e.g. length unit, length
            unit/s.
        """
        self._need_x()
        return self.formulation.residuals(self.x)[0]

    def primal_residual(self) -> float:
        """Largest constraint residual, in the unit of its row (see :meth:`residuals`).

        Returns
        -------
        residual : float
            max |residual_i| over the rows (0 without rows), in the unit of the row where it occurs.
        """
        r = self.residuals()
        return float(np.max(np.abs(r))) if r.size else 0.0

    def relative_residual(self) -> float:
        """Largest unit-free residual (see :meth:`Formulation.relative_residuals`).

        Returns
        -------
        residual : float
            The largest relative residual over the rows, dimensionless (0 without rows).
        """
        self._need_x()
        r = self.formulation.relative_residuals(self.x)
        return float(np.max(r)) if r.size else 0.0

    def is_optimal(self, eps: float | None = None) -> bool:
        """Optimal status and relative residual ≤ ``eps`` (default: the back-end's tolerance).

        Parameters
        ----------
        eps : float, optional
            Largest accepted relative residual; the back-end's tolerance for this problem class when omitted.

        Returns
        -------
        bool
            A solution was found, its status is ``"optimal"`` and its relative residual is at most ``eps``.
        """
        if not self.found or self.status != "optimal":
            return False
        if eps is None:
            from ._tolerances import tolerance_for

            eps = tolerance_for(self.solver, self.formulation.problem_class).residual
        return self.relative_residual() <= eps

    def _need_x(self) -> None:
        if self.x is None:
            from .._errors import SolverError

            raise SolverError(
                f"{self.key} returned no solution (status {self.status!r}: {self.error or 'no reason given'}); "
                "check result.found before asking for residuals",
                solver=self.solver,
                status=self.status,
            )

    def to_dict(self) -> dict:
        """JSON-ready summary (no arrays).

        Returns
        -------
        data : dict
            ``solver`` (``interface:name``), ``status``, ``raw_status``, ``objective`` (the formulation's unit),
            ``iterations``, ``time_s`` (s) and ``error``.
        """
        return {
            "solver": self.key,
            "status": self.status,
            "raw_status": self.raw_status,
            "objective": self.objective,
            "iterations": self.iterations,
            "time_s": self.time_s,
            "error": self.error,
        }
