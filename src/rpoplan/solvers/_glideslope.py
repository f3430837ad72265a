"""The discretised glideslope QP (Zanetti & Clark) for every back-end interface, against the closed form."""

from __future__ import annotations

import numpy as np

from ._formulation import CvxpyProblem, Formulation, QPData, Reference

__all__ = ["GlideslopeFormulation"]


class GlideslopeFormulation(Formulation):
    """The discretised glideslope QP (:func:`rpoplan.glideslope.build_qp`), N steps."""

    kind = "glideslope-qp"
    problem_class = "QP"
    method = "glideslope"
    interfaces = ("cvxpy", "qpsolvers")
    objective_unit = "m^2/s^3"
    strictly_convex = False  # the rows and columns of z_N in P are zero (z_N is fixed by the final condition)

    def __init__(self, problem, n: int, *, name: str = "", duration: float | None = None):
        from ..glideslope import build_qp, compare_laws

        self.problem = problem
        self.name = name or problem.name
        self.n = int(n)
        self.duration = float(duration) if duration is not None else compare_laws(problem).optimal.duration
        p = problem
        self._P, self._A, self._b, self._info = build_qp(
            p.theta, p.omega, p.r0, p.rdot0, p.rf, p.rdotf, self.duration, self.n, offset_z=p.offset[1]
        )
        L, T, n_ = self._info["L"], self._info["T"], self.n
        h = self._info["h"]
        # Rows: 2k dynamics of r (÷h), 2k+1 of v (÷h), then r0, v0, rf, vf.  Back to m and m/s:
        self._row_phys = np.concatenate([np.tile([h * L, h * L / T], n_), [L, L / T, L, L / T]])
        self._labels = tuple(
            [f"{q}-dynamics step {k}" for k in range(n_) for q in ("r", "v")] + ["r(0)", "rdot(0)", "r(tf)", "rdot(tf)"]
        )
        self._units = tuple(["m", "m/s"] * n_ + ["m", "m/s", "m", "m/s"])

    @property
    def n_variables(self) -> int:
        return int(self._P.shape[0])

    def cvxpy_problem(self) -> CvxpyProblem:
        """``min ½‖F x‖²  s.t.  A x = b`` with FᵀF = P (P has identical PSD 3×3 blocks)."""
        import cvxpy as cp

        from ..glideslope._qp import block_factor

        nv = self.n_variables
        F = block_factor(self._P)
        x = cp.Variable(nv, name="x")
        eq = self._A @ x == self._b
        prob = cp.Problem(cp.Minimize(0.5 * cp.sum_squares(F @ x)), [eq])

        def get_x():
            return None if x.value is None else np.asarray(x.value, dtype=float)

        return CvxpyProblem(prob, get_x, eq, lambda nu: np.asarray(nu, dtype=float).reshape(-1))

    def qp_problem(self) -> QPData:
        return QPData(P=self._P, q=np.zeros(self.n_variables), A=self._A, b=self._b)

    def objective(self, x) -> float:
        """J = ½∫uᵀu dt of the discrete solution, m²/s³."""
        x = np.asarray(x, dtype=float)
        return float(self._info["cost_scale"] * 0.5 * x @ (self._P @ x))

    def residual_rows(self):
        return self._labels, self._units

    def residuals(self, x):
        """Dynamics defects and boundary conditions, in m and m/s."""
        r = (self._A @ np.asarray(x, dtype=float) - self._b) * self._row_phys
        return r, self._labels, self._units

    def relative_residuals(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        An = np.sqrt(np.asarray(self._A.multiply(self._A).sum(axis=1)).ravel())
        den = An * np.linalg.norm(x) + np.abs(self._b)
        return np.abs(self._A @ x - self._b) / np.maximum(den, 1e-300)

    def controls(self, x) -> np.ndarray:
        """Radial acceleration on each step, m/s²."""
        T, L = self._info["T"], self._info["L"]
        return np.asarray(x, dtype=float)[2 : 3 * self.n : 3] * L / T**2

    def distance(self, x, ref: Reference) -> float:
        """max_k |u_k − u*(t_k + h/2)| / max|u*|: the control against the closed form."""
        u_star = ref.extras["u_mid"]
        return float(np.max(np.abs(self.controls(x) - u_star)) / max(float(np.max(np.abs(u_star))), 1e-300))

    def _reference(self) -> Reference:
        import scipy.sparse as sp
        import scipy.sparse.linalg as spla

        from .._errors import RpoplanError
        from ..glideslope import optimal_solution
        from ..glideslope._qp import CONVERGENCE_SAFETY, SOLVER_REL_TOL, predicted_error

        p = self.problem
        label = "closed form (Zanetti & Clark eq. 47)"
        try:
            sol = optimal_solution(p.theta, p.omega, p.r0, p.rdot0, p.rf, p.rdotf, self.duration, offset_z=p.offset[1])
        except RpoplanError as exc:
            return Reference(label, None, None, ok=False, error=f"the closed form failed its own check: {exc}")
        h = self.duration / self.n
        t_mid = np.linspace(0.0, self.duration, self.n + 1)[:-1] + 0.5 * h
        u_mid, _ = sol.controls(t_mid)
        ref = Reference(label, float(sol.objective), None, extras={"u_mid": u_mid})
        # Discretisation error of the QP itself: its KKT system solved directly (equalities only).
        nv, ne = self.n_variables, self._A.shape[0]
        K = sp.bmat([[self._P, self._A.T], [self._A, None]], format="csc")
        z = spla.splu(K).solve(np.concatenate([np.zeros(nv), self._b]))
        xk = z[:nv]
        e_kkt = (self.objective(xk) - sol.objective) / sol.objective
        # The yardstick must pass its own check: the KKT optimum of the QP is J* (1 + e_pred)
        # to within the band of the O(h²) prediction; otherwise J* (or the KKT solve) is wrong
        # and no allowance measured against it means anything.
        e_pred = predicted_error(sol, self.n)
        band = CONVERGENCE_SAFETY * e_pred + SOLVER_REL_TOL
        extras = {"u_mid": u_mid, "kkt_objective": self.objective(xk), "n_equalities": ne,
                  "predicted_error": e_pred, "kkt_error": e_kkt}
        if not (abs(e_kkt - e_pred) <= band):
            return Reference(
                label, ref.objective, xk, ok=False, extras=extras,
                error=(f"the closed form fails its cross-check: the QP's exact KKT optimum differs from J* by "
                       f"{e_kkt:.3e} relative, where O(h²) convergence predicts {e_pred:.3e} ± {band:.1e}"),
            )
        obj_allow = min(abs(e_kkt), e_pred + band)
        dist_allow = self.distance(xk, ref)
        return Reference(
            ref.label, ref.objective, xk, objective_allowance=obj_allow, distance_allowance=dist_allow, extras=extras,
        )
