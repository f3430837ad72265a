"""Discretised glideslope problem as a sparse QP (issue 4, item 4).

N steps of h = t_f/N with a piecewise-constant radial acceleration u_k and an
exact zero-order-hold discretisation of r̈ = m² r + u_r (m² = 3ω² sin²θ)::

    z_{k+1} = Φ(h) z_k + Γ(h) u_k,   z = (r, v)
    Φ(s) = [[cosh ms, sinh(ms)/m], [m sinh ms, cosh ms]],
    Γ(s) = [(cosh ms − 1)/m², sinh(ms)/m]

The cost ½ ∫ (u_r² + u_t²) dt with u_t = qᵀz(t), q = (−3ω² sinθ cosθ, 2ω),
is integrated *exactly* over each step for the ZOH control: z(s) is the
closed form above, and ∫₀ʰ (qᵀz(s))² ds is evaluated by 8-point
Gauss–Legendre, exact to rounding for (2mh) ≲ 1 (the integrand is a sum of
e^{±2ms} and constants).  So J_N ≥ J* for every N, and J_N − J* = O(h²).

Scaling: in SI the problem mixes 1 … ω⁴ ≈ 1e-12 and loses accuracy at
N ≳ 1000.  It is solved nondimensionally (time over t_f, length over
L = max|r|, |v| t_f of the boundary values), and each dynamics row is
divided by the step h, so that its Lagrange multiplier is the (O(1))
costate rather than N times it.  (Measured at N = 10⁴, R-bar: without the
row scaling Clarabel stops at "AlmostSolved" with J off by 1.6e-7; with it,
"Solved" and J − J* matches the O(h²) discretisation error to 3 digits.)

Boundary conditions are equality constraints; the variables are interleaved
[z₀, u₀, z₁, u₁, …, z_N] so the KKT matrix is banded.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .._errors import ScenarioError, SolverError, SolverNotFound
from ._geometry import check_theta
from ._optimal import optimal_solution

__all__ = ["QP_SOLVERS", "QPResult", "build_qp", "solve_qp"]

#: Back-ends: qpsolvers' Clarabel and OSQP, and cvxpy (with its Clarabel).
QP_SOLVERS = ("clarabel", "osqp", "cvxpy")

# Tolerances: the discretisation error at N = 1e4 is ~1e-8 relative, so the
# solvers must be tighter than that.
_SETTINGS = {
    "clarabel": dict(tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10),
    # Only equalities: the polish step solves the KKT system exactly, the
    # ADMM iterations only need to get there.
    "osqp": dict(eps_abs=1e-9, eps_rel=1e-9, polish=True, max_iter=200000),
}

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)


def _shc(x):
    x = np.asarray(x, dtype=float)
    out = np.ones_like(x)
    nz = np.abs(x) > 1e-4
    out[nz] = np.sinh(x[nz]) / x[nz]
    out[~nz] = 1.0 + x[~nz] ** 2 / 6.0
    return out


def _zoh(m: float, s):
    """Φ(s) (…, 2, 2) and Γ(s) (…, 2) for r̈ = m² r + u; stable as m → 0."""
    s = np.asarray(s, dtype=float)
    ms = m * s
    P = np.empty(s.shape + (2, 2))
    P[..., 0, 0] = np.cosh(ms)
    P[..., 0, 1] = s * _shc(ms)
    P[..., 1, 0] = m * m * s * _shc(ms)
    P[..., 1, 1] = np.cosh(ms)
    G = np.stack([0.5 * s * s * _shc(0.5 * ms) ** 2, s * _shc(ms)], axis=-1)  # (cosh−1)/m² = s²/2 shc²(ms/2)
    return P, G


def _step_cost(m: float, q: np.ndarray, h: float) -> np.ndarray:
    """3×3 M with ∫₀ʰ (u² + (qᵀz(s))²) ds = ξᵀ M ξ, ξ = (r_k, v_k, u_k)."""
    s = 0.5 * h * (_GL_X + 1.0)
    w = 0.5 * h * _GL_W
    P, G = _zoh(m, s)
    psi = np.concatenate([P.transpose(0, 2, 1) @ q, (G @ q)[:, None]], axis=1)  # rows: ∂(qᵀz(s))/∂ξ
    M = (psi * w[:, None]).T @ psi
    M[2, 2] += h
    return M


@dataclass
class QPResult:
    """Solution of the discretised glideslope QP (SI units).

    Attributes
    ----------
    n : int
        Steps.
    solver : str
    status : str
        Back-end status (always the optimal one; otherwise SolverError).
    objective : float
        J_N = ½ ∫ (u_r² + u_t²) dt of the discrete solution, m²/s³.
    closed_form_objective : float
        J* of the continuous optimum (eq. 47 closed form), m²/s³.
    relative_error : float
        (J_N − J*)/J*.
    t : ndarray, (N+1,)
        Nodes, s.
    r, v : ndarray, (N+1,)
        Range (m) and range rate (m/s) at the nodes.
    u_r : ndarray, (N,)
        Radial acceleration on each step, m/s².
    max_u_error : float
        max_k |u_k − u_r*(t_k + h/2)|, m/s² (midpoint of each step).
    solve_time : float
        Wall time of the back-end call, s.
    scaled : bool
    """

    n: int
    solver: str
    status: str
    objective: float
    closed_form_objective: float
    relative_error: float
    t: np.ndarray
    r: np.ndarray
    v: np.ndarray
    u_r: np.ndarray
    max_u_error: float
    solve_time: float
    scaled: bool = True

    def to_dict(self) -> dict:
        return {
            "n": self.n,
            "solver": self.solver,
            "status": self.status,
            "objective": self.objective,
            "closed_form_objective": self.closed_form_objective,
            "relative_error": self.relative_error,
            "max_u_error": self.max_u_error,
            "unit": "m^2/s^3",
        }


def build_qp(theta, omega, r0, rdot0, rf, rdotf, duration, n, *, offset_z=0.0, scaled=True):
    """Sparse QP ``min ½ xᵀPx  s.t.  A x = b`` of the discretised problem.

    Returns
    -------
    P, A : scipy.sparse.csc_matrix
    b : ndarray
    info : dict
        ``L`` (m), ``T`` (s), ``cost_scale`` (J = cost_scale · ½xᵀPx, m²/s³),
        ``c3`` (m): x holds r − c₃ over L, v T/L and u T²/L.
    """
    th = check_theta(theta)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise ScenarioError(f"the QP needs an integer number of steps N ≥ 2, got {n!r}", field="qp_steps")
    if not (math.isfinite(duration) and duration > 0):
        raise ScenarioError(f"duration must be finite and > 0 s, got {duration!r}", field="duration")
    n = int(n)
    s, c = math.sin(th), math.cos(th)
    c3 = -offset_z / s if s != 0.0 else 0.0
    if offset_z != 0.0 and s == 0.0:
        raise ScenarioError("the QP with a vertical offset on a V-bar approach is not implemented; set the z offset to 0", field="offset")
    R0, Rf = r0 - c3, rf - c3
    if scaled:
        T = float(duration)
        L = max(abs(R0), abs(Rf), abs(rdot0) * T, abs(rdotf) * T)
    else:
        T, L = 1.0, 1.0
    w = omega * T
    m = math.sqrt(3.0) * abs(s) * w
    q = np.array([-3.0 * w * w * s * c, 2.0 * w])
    h = duration / T / n
    Phi, Gam = _zoh(m, h)
    M = _step_cost(m, q, h)
    k = 1.0
    nv = 3 * n + 2
    # P: one 3×3 block per step on (z_k, u_k); upper triangle suffices for the
    # solvers but the full matrix keeps cvxpy and the objective evaluation simple.
    base = 3 * np.arange(n)
    ii, jj = np.meshgrid(np.arange(3), np.arange(3), indexing="ij")
    rows = (base[:, None, None] + ii).ravel()
    cols = (base[:, None, None] + jj).ravel()
    vals = np.broadcast_to(k * M, (n, 3, 3)).ravel()
    P = sp.csc_matrix((vals, (rows, cols)), shape=(nv, nv))
    # Dynamics: z_{k+1} − Φ z_k − Γ u_k = 0, then z_0 and z_N.
    er, ec, ev = [], [], []
    for i in range(2):
        rr = 2 * np.arange(n) + i
        er += [rr, rr, rr, rr]
        ec += [base + 3 + i, base, base + 1, base + 2]
        # Rows divided by h (scaled): (z_{k+1} − Φ z_k − Γ u_k)/h = 0 reads as a
        # derivative, so its multipliers are the O(1) costates instead of O(N).
        g = 1.0 / h if scaled else 1.0
        ev += [np.full(n, g), np.full(n, -g * Phi[i, 0]), np.full(n, -g * Phi[i, 1]), np.full(n, -g * Gam[i])]
    er += [np.array([2 * n, 2 * n + 1, 2 * n + 2, 2 * n + 3])]
    ec += [np.array([0, 1, 3 * n, 3 * n + 1])]
    ev += [np.ones(4)]
    A = sp.csc_matrix((np.concatenate(ev), (np.concatenate(er), np.concatenate(ec))), shape=(2 * n + 4, nv))
    b = np.zeros(2 * n + 4)
    b[2 * n :] = [R0 / L, rdot0 * T / L, Rf / L, rdotf * T / L]
    info = {"L": L, "T": T, "cost_scale": L * L / T**3 / k, "c3": c3, "h": duration / n}
    return P, A, b, info


def _solve_backend(name, P, A, b):
    """x, status string, wall time; raises SolverError/SolverNotFound."""
    nv = P.shape[0]
    q = np.zeros(nv)
    t0 = time.perf_counter()
    if name == "cvxpy":
        try:
            import cvxpy as cp
        except ImportError:  # pragma: no cover - cvxpy is a dependency
            raise SolverNotFound("cvxpy", QP_SOLVERS[:2]) from None
        # ½ xᵀPx as a sum of squares of a factor: P is block diagonal with PSD 3×3 blocks.
        x = cp.Variable(nv)
        F = _block_factor(P)
        prob = cp.Problem(cp.Minimize(0.5 * cp.sum_squares(F @ x)), [A @ x == b])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                prob.solve(solver=cp.CLARABEL, **_SETTINGS["clarabel"])
            except cp.error.SolverError as exc:
                raise SolverError(f"cvxpy/Clarabel failed: {exc}", solver="cvxpy", status="error") from None
        status = str(prob.status)
        if status != cp.OPTIMAL:
            raise SolverError(
                f"cvxpy returned status {status!r} for the glideslope QP; try fewer steps or another solver",
                solver="cvxpy",
                status=status,
            )
        return np.asarray(x.value), status, time.perf_counter() - t0
    import qpsolvers

    if name not in QP_SOLVERS or name not in qpsolvers.available_solvers:
        raise SolverNotFound(name, [s for s in QP_SOLVERS if s == "cvxpy" or s in qpsolvers.available_solvers])
    problem = qpsolvers.Problem(P, q, A=A, b=b)
    with warnings.catch_warnings():
        # qpsolvers warns on a non-optimal status; we raise instead.
        warnings.simplefilter("ignore")
        sol = qpsolvers.solve_problem(problem, solver=name, **_SETTINGS[name])
    elapsed = time.perf_counter() - t0
    if name == "clarabel":
        status = str(sol.extras.get("status"))
    else:
        info = sol.extras.get("info")
        status = str(getattr(info, "status", "unknown"))
    if not sol.found or sol.x is None:
        raise SolverError(
            f"{name} did not solve the glideslope QP (status {status}); try fewer steps or another solver",
            solver=name,
            status=status,
        )
    return np.asarray(sol.x), status, elapsed


def _block_factor(P) -> sp.csc_matrix:
    """F with FᵀF = P for the block-diagonal P of :func:`build_qp` (3×3 blocks)."""
    nv = P.shape[0]
    n = (nv - 2) // 3
    B = P[:3, :3].toarray()
    lam, V = np.linalg.eigh(B)
    Fb = (V * np.sqrt(np.clip(lam, 0.0, None))).T  # FbᵀFb = B
    base = 3 * np.arange(n)
    ii, jj = np.meshgrid(np.arange(3), np.arange(3), indexing="ij")
    rows = (base[:, None, None] + ii).ravel()
    cols = (base[:, None, None] + jj).ravel()
    return sp.csc_matrix((np.broadcast_to(Fb, (n, 3, 3)).ravel(), (rows, cols)), shape=(3 * n, nv))


def solve_qp(theta, omega, r0, rdot0, rf, rdotf, duration, n, *, solver="clarabel", offset_z=0.0, scaled=True) -> QPResult:
    """Solve the discretised glideslope QP and compare with the closed form.

    Parameters
    ----------
    theta, omega : float
        rad, rad/s.
    r0, rdot0, rf, rdotf : float
        Boundary conditions (eq. 39), m and m/s.
    duration : float
        t_f, s.
    n : int
        Steps N ≥ 2.
    solver : {"clarabel", "osqp", "cvxpy"}
    offset_z : float
        z docking-port offset, m.
    scaled : bool
        Solve the nondimensional problem (default); ``False`` gives the raw SI
        formulation, kept to document its loss of accuracy.

    Raises
    ------
    SolverNotFound
        Unknown or uninstalled back-end.
    SolverError
        The back-end did not report an optimal solution.
    """
    if solver not in QP_SOLVERS:
        raise SolverNotFound(solver, QP_SOLVERS)
    P, A, b, info = build_qp(theta, omega, r0, rdot0, rf, rdotf, duration, n, offset_z=offset_z, scaled=scaled)
    x, status, elapsed = _solve_backend(solver, P, A, b)
    L, T = info["L"], info["T"]
    J = float(info["cost_scale"] * 0.5 * x @ (P @ x))
    ref = optimal_solution(theta, omega, r0, rdot0, rf, rdotf, duration, offset_z=offset_z)
    Z = x[: 3 * n + 2].copy()
    r = np.append(Z[0 : 3 * n : 3], Z[3 * n]) * L + info["c3"]
    v = np.append(Z[1 : 3 * n : 3], Z[3 * n + 1]) * L / T
    u = Z[2 : 3 * n : 3] * L / T**2
    h = duration / n
    t = np.linspace(0.0, duration, n + 1)
    u_star, _ = ref.controls(t[:-1] + 0.5 * h)
    return QPResult(
        n=int(n),
        solver=solver,
        status=status,
        objective=J,
        closed_form_objective=ref.objective,
        relative_error=(J - ref.objective) / ref.objective,
        t=t,
        r=r,
        v=v,
        u_r=u,
        max_u_error=float(np.max(np.abs(u - u_star))),
        solve_time=elapsed,
        scaled=scaled,
    )
