"""The targeting formulations (exact-as-equality, least fuel, ℓ1, energy) for every back-end interface.

Their variable is the vector of burn components ``dv``; the cvxpy problem is
:func:`rpoplan.convex.build_model`'s, the qpsolvers data uses the same
scaling (:func:`rpoplan.assembly.row_scaling`).
"""

from __future__ import annotations

import functools

import numpy as np

from ..plans import burn_limit_rows
from ..plans._inequalities import path_scale

from .._errors import ScenarioError
from .._methods import CONVEX_METHODS, NORM_KINDS
from ..scenario import ACCEL_KEYS, AXES, Scenario

from ._formulation import _CONVEX_METHOD, FORMULATION_OF_METHOD, REFERENCE_OPTIONS, CvxpyProblem, Formulation, QPData, Reference

__all__ = ["DvFormulation"]


def _row_unit(key: str, u: str) -> str:
    if key in ACCEL_KEYS:
        return f"{u}/s^2"
    if key.endswith("dot"):
        return f"{u}/s"
    # Position rows, and elevation rows (sin θ·x + cos θ·z = 0 over max(|sin|, |cos|)): a length.
    return u


class DvFormulation(Formulation):
    """Targeting formulations whose variable is the vector of burn components ``dv``."""

    def __init__(self, scenario: Scenario, kind: str):
        from ..convex import build_model

        self.kind = kind
        self.method = {v: k for k, v in FORMULATION_OF_METHOD.items()}[kind]
        self.scenario = scenario
        self.name = scenario.name
        self._convex_method = _CONVEX_METHOD[kind]
        self._objective = CONVEX_METHODS[self._convex_method]  # "l2", "l1" or "energy" (exact: min-energy)
        model = build_model(scenario, self._convex_method)  # checks shape and rank
        self.system = model.system  # grid-expanded
        if kind == "exact-equality" and not self.system.is_square:
            n, m = self.system.shape
            raise ScenarioError(
                f"method 'exact' needs a square system, but the scenario has {n} constraint(s) and {m} burn "
                "component(s); use method 'min-fuel', 'min-fuel-l1' or 'min-energy' (--method)",
                field="method",
            )
        prob = model.problem
        if self._objective == "l2" or not prob.is_qp():
            self.problem_class = "SOCP"
        elif prob.is_lp():
            self.problem_class = "LP"
        else:
            self.problem_class = "QP"
        sc = self.system.scenario
        self._path = tuple(scenario.extensions.get("path", ()))
        self._caps = [(k, b.max_dv) for k, b in enumerate(sc.burns) if b.max_dv is not None]
        col = {(int(k), int(a)): j for j, (k, a) in enumerate(zip(self.system.col_burn, self.system.col_axis))}
        self._bounds = []  # (column, lo, hi, label)
        for k, b in enumerate(sc.burns):
            for a, (lo, hi) in b.bounds.items():
                self._bounds.append((col[(k, a)], lo, hi, f"{b.name}.{AXES[a]} bounds"))
        self.interfaces = ("cvxpy",)
        self.strictly_convex = self._objective == "energy"  # P = 2I
        if self.strictly_convex and not self._caps and not self._path:
            self.interfaces = ("cvxpy", "qpsolvers")
        u = scenario.length_unit
        self.objective_unit = f"{u}/s" if self._objective in NORM_KINDS else f"({u}/s)^2"
        self._B = np.asarray(self.system.B)
        self._rhs = np.asarray(self.system.rhs())
        # Path constraints at the epochs the convex model enforces them (every back-end gets the same problem).
        self._path_rows = [(p, float(t)) for p in self._path for t in model.path_epochs[p.label]]
        if self._path_rows:
            from ..convex import position_maps

            Pa, Pb = position_maps(sc, [t for _, t in self._path_rows])
            self._pos0 = np.einsum("kij,j->ki", Pa, sc.s0)
            self._Pb = Pb
        labels = list(self.system.row_labels)
        units = [_row_unit(c.key, u) for c in sc.constraints]
        for _, _, _, lab in self._bounds:
            labels.append(lab)
            units.append(f"{u}/s")
        for k, _ in self._caps:
            labels.append(f"|{sc.burns[k].name}| max_dv")
            units.append(f"{u}/s")
        for p, t in self._path_rows:
            labels.append(f"path {p.label}" + (f" at t={t:.6g}" if p.end is not None else ""))
            units.append(u)
        self._labels, self._units = tuple(labels), tuple(units)

    @property
    def n_variables(self) -> int:
        return int(self._B.shape[1])

    # ---------------------------------------------------------------- data
    def cvxpy_problem(self) -> CvxpyProblem:
        """A fresh :class:`rpoplan.convex.ConvexModel` problem (no values left over from another back-end)."""
        from ..convex import build_model

        model = build_model(self.scenario, self._convex_method)
        w = np.asarray(model.row_scale, dtype=float)

        def get_x():
            v = model.dv.value
            return None if v is None else np.asarray(v, dtype=float).reshape(-1)

        # ν multiplies the scaled rows w ⊙ (B dv − rhs) = 0, so λ = w ⊙ ν is that of B dv − rhs = 0.
        return CvxpyProblem(model.problem, get_x, model.equality, lambda nu: w * np.asarray(nu, dtype=float).reshape(-1))

    @functools.cached_property
    def _scaling(self) -> tuple[np.ndarray, float]:
        from ..assembly import row_scaling

        return row_scaling(self._B, self._rhs)

    def qp_problem(self) -> QPData:
        """``min yᵀy  s.t.  B_n y = r_n / v_ref``, bounds ``lo/v_ref ≤ y ≤ hi/v_ref`` (module docstring)."""
        import scipy.sparse as sp

        if "qpsolvers" not in self.interfaces:
            raise ScenarioError(
                f"the {self.kind} formulation of this scenario has second-order cones or path constraints; "
                "qpsolvers back-ends take only equalities and bounds: use a cvxpy back-end",
                field="solver",
            )
        bnorm, v_ref = self._scaling
        m = self.n_variables
        A = sp.csc_matrix(self._B / bnorm[:, None])
        b = self._rhs / bnorm / v_ref
        lb = ub = None
        if self._bounds:
            lb, ub = np.full(m, -np.inf), np.full(m, np.inf)
            for j, lo, hi, _ in self._bounds:
                lb[j], ub[j] = lo / v_ref, hi / v_ref
        # KKT of the scaled problem 2y + B_nᵀμ = 0 ⇔ 2dv + Bᵀλ = 0 with λ = v_ref μ / ‖B_i‖.
        return QPData(
            P=sp.identity(m, format="csc") * 2.0,
            q=np.zeros(m),
            A=A,
            b=b,
            lb=lb,
            ub=ub,
            x_from=lambda z: np.asarray(z, dtype=float) * v_ref,
            dual_from=lambda y: v_ref * np.asarray(y, dtype=float) / bnorm,
        )

    # ---------------------------------------------------------------- evaluation
    def objective(self, x) -> float:
        """J(dv) in the scenario's units: Σ‖Δv_k‖₂, Σ‖Δv_k‖₁ or Σ‖Δv_k‖₂²."""
        x = np.asarray(x, dtype=float)
        if self._objective == "l2":
            return float(np.linalg.norm(self.system.dv_vectors(x), axis=1).sum())
        if self._objective == "l1":
            return float(np.abs(x).sum())
        return float(x @ x)

    def residual_rows(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """(labels, units) of the rows of :meth:`residuals`."""
        return self._labels, self._units

    def _parts(self, x):
        """Residuals in physical units and the scale of each row (same unit) for the relative measure."""
        x = np.asarray(x, dtype=float)
        vals = [self._B @ x - self._rhs]
        scale = [np.linalg.norm(self._B, axis=1) * np.linalg.norm(x) + np.abs(self._rhs)]
        if self._bounds or self._caps:  # the product's own definition (rpoplan.plans.burn_limit_rows)
            fam, viol, sc_, _ = burn_limit_rows(self.system.scenario, self.system.dv_vectors(x))
            order = [i for i, f in enumerate(fam) if f == "bounds"] + [i for i, f in enumerate(fam) if f == "max_dv"]
            vals.append(np.maximum(0.0, viol[order]))
            scale.append(sc_[order])
        if self._path_rows:
            r = self._pos0 + np.einsum("kij,j->ki", self._Pb, x)
            vals.append(np.array([max(0.0, float(p.violation(rk))) for (p, _), rk in zip(self._path_rows, r)]))
            scale.append(np.array([path_scale(p, p.quantity(rk), self.system.scenario) for (p, _), rk in
                                   zip(self._path_rows, r)]))  # the plan check's scale (rpoplan.plans.path_scale)
        return np.concatenate(vals), np.concatenate(scale)

    def residuals(self, x):
        """Equality residuals ``B dv − rhs`` (each row in its own unit: length, length/s, length/s²;
        elevation rows are lengths) then violations of bounds, ``max_dv`` (length/s) and path
        constraints (length), ≥ 0.  Returns (values, labels, units)."""
        return self._parts(x)[0], self._labels, self._units

    def relative_residuals(self, x) -> np.ndarray:
        """|residual_i| / (scale_i): for equality rows ``‖B_i‖₂‖dv‖₂ + |rhs_i|`` (the Cauchy–Schwarz
        bound of what row i can see, as in :mod:`rpoplan.convex`), unit-free."""
        v, s = self._parts(x)
        return np.abs(v) / np.maximum(s, 1e-300)

    def distance(self, x, ref: Reference) -> float:
        """‖dv − dv_ref‖₂ / ‖dv_ref‖₂."""
        d = np.asarray(x, dtype=float) - ref.x
        return float(np.linalg.norm(d) / max(float(np.linalg.norm(ref.x)), 1e-300))

    def _reference(self) -> Reference:
        if self.kind == "exact-equality":
            from ..exact import solve_exact

            plan = solve_exact(self.system)
            return Reference("exact solve (Dannemiller eq. 8)", self.objective(plan.components), np.asarray(plan.components))
        import warnings

        import cvxpy as cp

        data = self.cvxpy_problem()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                data.problem.solve(solver="CLARABEL", **REFERENCE_OPTIONS)
        except cp.error.SolverError as exc:  # the back-end failed: no reference (a bug of ours propagates)
            return Reference("CLARABEL (tight tolerances)", None, None, ok=False, error=f"{type(exc).__name__}: {exc}")
        status = data.problem.status
        x = data.get_x()
        if status != cp.OPTIMAL or x is None:
            return Reference(
                "CLARABEL (tight tolerances)", None, None, ok=False,
                error=f"the reference solve (CLARABEL, tight tolerances) returned status {status!r}",
            )
        return Reference("CLARABEL (tight tolerances)", self.objective(x), x)
