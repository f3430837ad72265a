"""Discretised glideslope problem as a sparse QP.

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
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .._errors import CrossCheckError, ScenarioError, SolverError, SolverNotFound
from .._validate import whole
from ..backends import ACCURATE_QP_SOLVERS
from ._hyperbolic import shc
from ._geometry import check_theta
from ._modal import quadrature_nodes
from ._optimal import OptimalLaw, _check_span, optimal_solution

__all__ = ["QP_MAX_STEPS", "QPResult", "build_qp", "solve_qp", "predicted_error", "check_convergence"]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)

#: Most QP steps accepted: the sparse problem holds ~40 N doubles and ints, and the back-ends' time
#: and memory grow with N until, an order of magnitude beyond this, a solve no longer ends in a useful
#: time (Clarabel ends AlmostSolved, or memory runs out); the O(h²) error is already ~1e-10 relative here.
QP_MAX_STEPS = 100_000
#: Relative half-width of the band around the predicted (J_N − J*)/J* the cross-check accepts.
#: The next-order terms measured are ≈ 1/N² (1.01e-2 at N = 10, from the boundary conditions)
#: and ≈ −0.02 (a·ω·h)² (−2.0e-2 at a·ω·h = 1 = QP_MAX_STEP); their sum is ≤ 3e-2 over the
#: accepted range, and the band is 3× that (tests/test_glideslope_stable.py).
CONVERGENCE_SAFETY = 0.1
#: Added to the band, relative to J*: the back-ends' tolerances (1e-9 … 1e-10) on J_N.
SOLVER_REL_TOL = 1e-9
#: Largest dynamics / boundary defect of a QP solution, relative to L (its length scale).
FEASIBILITY_TOL = 1e-7

#: Largest a·ω·h (step over the fastest time constant 1/(aω) of the optimal solution) the QP
#: accepts: beyond it the O(h²) error model of the convergence check degrades (the ratio of
#: J_N − J* to its prediction is 0.98 at 1), and cosh(mh) overflows for a·ω·h ≳ 400.
QP_MAX_STEP = 1.0


def check_steps(n) -> int:
    """N as an int, or a ScenarioError naming the limits 2 ≤ N ≤ :data:`QP_MAX_STEPS`."""
    k = whole(n)
    if k is None or k < 2:
        raise ScenarioError(f"the QP needs an integer number of steps N ≥ 2, got {n!r}", field="qp_steps")
    if k > QP_MAX_STEPS:
        raise ScenarioError(
            f"{k} QP steps exceed the limit of {QP_MAX_STEPS} (QP_MAX_STEPS: beyond it the solve takes"
            f" minutes); the discretisation error is already ~1e-10 relative at {QP_MAX_STEPS} steps, "
            f"give qp_steps ≤ {QP_MAX_STEPS}",
            field="qp_steps",
        )
    return k


def _zoh(m: float, s):
    """Φ(s) (…, 2, 2) and Γ(s) (…, 2) for r̈ = m² r + u; stable as m → 0."""
    s = np.asarray(s, dtype=float)
    ms = m * s
    P = np.empty(s.shape + (2, 2))
    P[..., 0, 0] = np.cosh(ms)
    P[..., 0, 1] = s * shc(ms)
    P[..., 1, 0] = m * m * s * shc(ms)
    P[..., 1, 1] = np.cosh(ms)
    G = np.stack([0.5 * s * s * shc(0.5 * ms) ** 2, s * shc(ms)], axis=-1)  # (cosh−1)/m² = s²/2 shc²(ms/2)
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


@dataclass(eq=False)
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
    predicted_error: float = math.nan
    allowed_deviation: float = math.nan
    feasibility: float = 0.0

    def to_dict(self) -> dict:
        """The result's scalars as JSON-ready values.

        Returns
        -------
        data : dict
            ``predicted_error``, ``allowed_deviation`` and ``relative_error`` (dimensionless), ``n``, ``solver``,
            ``status``, ``objective`` and ``closed_form_objective`` (``unit``: m²/s³) and ``max_u_error`` (m/s²).
        """
        return {
            "predicted_error": self.predicted_error,
            "allowed_deviation": self.allowed_deviation,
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

    Parameters
    ----------
    theta, omega : float
        rad, rad/s.
    r0, rdot0, rf, rdotf : float
        Boundary conditions (eq. 39), m and m/s.
    duration : float
        t_f, s.
    n : int
        Steps N ≥ 2 (enough that a·ω·h ≤ :data:`QP_MAX_STEP`).
    offset_z : float
        z docking-port offset, m.
    scaled : bool
        Nondimensional variables (default); ``False`` gives the raw SI
        formulation (L = T = 1).

    Returns
    -------
    P, A : scipy.sparse.csc_matrix
    b : ndarray
    info : dict
        ``L`` (m), ``T`` (s), ``cost_scale`` (J = cost_scale · ½xᵀPx, m²/s³),
        ``c3`` (m): x holds r − c₃ over L, v T/L and u T²/L.
    """
    th = check_theta(theta)
    n = check_steps(n)
    law = OptimalLaw.for_offset(th, omega, offset_z)  # validates ω and the V-bar offset case
    duration = _check_span(law.omega, duration, "duration")
    s, c = law.modes.s, law.modes.c
    c3 = law.c3
    if law.modes.a * omega * duration / n > QP_MAX_STEP * (1.0 + 1e-12):
        need = math.ceil(law.modes.a * omega * duration / QP_MAX_STEP)
        raise ScenarioError(
            f"{n} QP steps of {duration / n:.6g} s do not resolve this approach: a·ω·h = "
            f"{law.modes.a * omega * duration / n:.3g} > {QP_MAX_STEP:g} (a·ω = {law.modes.a * omega:.3g} rad/s is the "
            f"fastest rate of the optimal solution); give qp_steps ≥ {need}",
            field="qp_steps",
        )
    R0, Rf = r0 - c3, rf - c3
    if scaled:
        # Time over min(t_f, 1/ω): long spans keep ωT ≤ 1 (q, m and the cost entries O(1)).
        T = min(float(duration), 1.0 / omega)
        L = max(abs(R0), abs(Rf), abs(rdot0) * T, abs(rdotf) * T)
        if not (L > 0.0 and math.isfinite(L)):
            raise ScenarioError(
                f"the boundary values give no length scale (max |r − c₃|, |ṙ|T = {L!r} m): "
                "the optimal cost is 0 or the values are not finite",
                field="glideslope",
            )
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


def predicted_error(sol, n: int) -> float:
    """Leading discretisation error (J_N − J*)/J* of the N-step ZOH QP, from the closed form.

    With exact dynamics and exact cost integration, the only approximation is
    u_r piecewise constant.  J is quadratic, so J(u) − J* = ½‖u − u*‖²_H over
    controls that meet the boundary conditions, and the best step-wise
    constant u differs from u* by its L² projection, ∫_step (u* − ū)² =
    h³ u̇*²/12 + O(h⁵); the state (hence u_t) and boundary changes it causes
    are O(h²) and enter J only at O(h⁴) (first-order terms vanish at the
    optimum).  Hence::

        J_N − J* = (h²/24) ∫ u̇_r*² dt + O(h⁴),   u̇_r* = −λ̇_v = λ_r + 4ω²v − 6ω³ sc (r − c₃)

    (row 4 of eq. 45).  Measured against J_N − J*: ratio 1 + 1/N² − 0.02 (a·ω·h)² to within
    1e-3, for θ = 0, ±π/2, 0.4, −2.2 and ωt_f from 1e-4 to 200 (tests/test_glideslope_stable.py).

    Parameters
    ----------
    sol : OptimalSolution
        The closed-form optimum (J* > 0).
    n : int
        Steps N of the QP (h = t_f / N).

    Returns
    -------
    rel : float
        Predicted (J_N − J*)/J*, dimensionless and ≥ 0.
    """
    law = sol.law
    w, T = law.omega, sol.duration
    tau, wts = quadrature_nodes(w * T, law.modes.a)
    X = sol.state(tau / w)
    ud = X[..., 2] + 4 * w * w * X[..., 1] - 6 * w**3 * law._sc * (X[..., 0] - law.c3)
    h = T / n
    return (h * h / 24.0) * float(wts @ (ud * ud)) / w / sol.objective


def _solve_backend(name, P, A, b):
    """x, the back-end's status, wall time through :func:`rpoplan.backends.solve_qp`; raises SolverError."""
    from ..backends import accurate_qp_options, accurate_qp_solvers, solve_qp as backend_qp

    available = accurate_qp_solvers()
    if name not in available:
        raise SolverNotFound(name, available)
    nv = P.shape[0]
    sol = backend_qp(P, np.zeros(nv), A, b, solver=name, options=accurate_qp_options(name),
                     factor=block_factor(P) if name == "cvxpy" else None)
    if not sol.optimal:
        raise SolverError(
            f"{name} did not solve the glideslope QP ({sol.status}; {sol.error or sol.raw_status}); try fewer steps"
            " or another solver",
            solver=name,
            status=sol.raw_status or sol.status,
        )
    return sol.x, sol.raw_status or sol.status, sol.time_s


def block_factor(P) -> sp.csc_matrix:
    """F with FᵀF = P for the block-diagonal P of :func:`build_qp` (identical PSD 3×3 blocks).

    The cvxpy back-end and the cross-validation pose the objective as ½‖F x‖².

    Parameters
    ----------
    P : scipy.sparse matrix, (3N + 2, 3N + 2)
        The cost matrix of :func:`build_qp`.

    Returns
    -------
    F : scipy.sparse.csc_matrix, (3N, 3N + 2)
        One 3×3 block per step, Fbᵀ Fb = the step's block of P.
    """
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


def solve_qp(
    theta, omega, r0, rdot0, rf, rdotf, duration, n, *, solver="clarabel", offset_z=0.0, scaled=True, check=True
) -> QPResult:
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
    check : bool
        Run the cross-check :func:`check_convergence` (default).

    Returns
    -------
    result : QPResult
        The N-step solution (nodes in s, range m, rate m/s, u_r m/s²), its
        J_N and the closed-form J* (m²/s³), (J_N − J*)/J*, and the largest
        control error against the closed form at the step midpoints (m/s²).

    Raises
    ------
    ScenarioError
        J* ≤ 0 (the free motion meets the boundary conditions: nothing to
        compare), or what :func:`optimal_solution` raises.
    SolverNotFound
        Unknown or uninstalled back-end.
    SolverError
        The back-end did not report an optimal solution.
    CrossCheckError
        J_N and J* disagree beyond the O(h²) prediction (the message names the suspect side).
    """
    solver = _solver_name(solver)
    ref = optimal_solution(theta, omega, r0, rdot0, rf, rdotf, duration, offset_z=offset_z)
    if not ref.objective > 0.0:
        raise ScenarioError(
            f"J* = {ref.objective!r}: the free motion already meets these boundary conditions, so there is "
            "nothing to cross-check relative to J*",
            field="glideslope",
        )
    res = _solve_discrete(theta, omega, r0, rdot0, rf, rdotf, duration, n, solver, offset_z, scaled, ref)
    if check:
        check_convergence(res, lambda m: _solve_discrete(theta, omega, r0, rdot0, rf, rdotf, duration, m, solver,
                                                         offset_z, scaled, ref))
    return res


def _solver_name(solver) -> str:
    """The back-end name in lower case, or SolverNotFound (names are case-insensitive)."""
    name = str(solver).lower()
    if name not in ACCURATE_QP_SOLVERS:  # qpsolvers' Clarabel and OSQP, and cvxpy, at settings tighter than the discretisation
        raise SolverNotFound(str(solver), ACCURATE_QP_SOLVERS,
                             "back-end names are case-insensitive: " + ", ".join(ACCURATE_QP_SOLVERS))
    return name


def _solve_discrete(theta, omega, r0, rdot0, rf, rdotf, duration, n, solver, offset_z, scaled, ref) -> QPResult:
    P, A, b, info = build_qp(theta, omega, r0, rdot0, rf, rdotf, duration, n, offset_z=offset_z, scaled=scaled)
    x, status, elapsed = _solve_backend(solver, P, A, b)
    if not np.all(np.isfinite(x)):
        raise SolverError(f"{solver} returned a non-finite solution of the glideslope QP (status {status})",
                          solver=solver, status=status)
    L, T = info["L"], info["T"]
    J = float(info["cost_scale"] * 0.5 * x @ (P @ x))
    Z = x[: 3 * n + 2].copy()
    r = np.append(Z[0 : 3 * n : 3], Z[3 * n]) * L + info["c3"]
    v = np.append(Z[1 : 3 * n : 3], Z[3 * n + 1]) * L / T
    u = Z[2 : 3 * n : 3] * L / T**2
    h = duration / n
    t = np.linspace(0.0, duration, n + 1)
    u_star, _ = ref.controls(t[:-1] + 0.5 * h)
    # Defects in units of L: dynamics rows were divided by the scaled step.
    defect = (A @ x - b) * np.concatenate([np.full(2 * n, info["h"] / T if scaled else 1.0), np.ones(4)])
    e_pred = predicted_error(ref, n)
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
        predicted_error=e_pred,
        allowed_deviation=CONVERGENCE_SAFETY * e_pred + SOLVER_REL_TOL,
        feasibility=float(np.max(np.abs(defect))) / (1.0 if scaled else max(float(np.max(np.abs(b))), 1e-300)),
    )


def check_convergence(res: QPResult, solve_at=None) -> None:
    """The QP cross-check: raise CrossCheckError unless (J_N − J*)/J* is what O(h²) predicts.

    Accepts |e − e_pred| ≤ CONVERGENCE_SAFETY·e_pred + SOLVER_REL_TOL with
    e = (J_N − J*)/J* and e_pred of :func:`predicted_error`, and a QP
    solution that meets its dynamics and boundary rows (FEASIBILITY_TOL).
    On a failure the suspect side is named: J_N < J* for a feasible discrete
    control means J* is not the minimum (closed form); otherwise, when
    ``solve_at(2N)`` is given, the Richardson value J_R = (4 J_2N − J_N)/3
    (an O(h⁴) estimate of J* independent of the closed form) decides: J_R ≈ J*
    blames the QP at N, J_R ≠ J* the closed form.

    Parameters
    ----------
    res : QPResult
        The N-step solution with its predicted error and allowed deviation.
    solve_at : callable, optional
        ``solve_at(N) -> QPResult`` for the same problem, used for the
        Richardson verdict at 2N (when 2N ≤ :data:`QP_MAX_STEPS`).

    Raises
    ------
    CrossCheckError
        The QP solution is infeasible beyond :data:`FEASIBILITY_TOL`, or the
        measured error is not the predicted one; ``suspect`` names the side.
    """
    e, ep, tol = res.relative_error, res.predicted_error, res.allowed_deviation
    where = f"N = {res.n}, {res.solver}: J_N = {res.objective:.10e}, J* = {res.closed_form_objective:.10e} m²/s³"
    if res.feasibility > FEASIBILITY_TOL:
        raise CrossCheckError(
            f"QP suspect: its solution violates the dynamics/boundary rows by {res.feasibility:.3g} (relative, "
            f"limit {FEASIBILITY_TOL:g}) ({where}); try another solver or fewer steps",
            suspect="QP", measured=res.feasibility, allowed=FEASIBILITY_TOL,
        )
    if abs(e - ep) <= tol:
        return
    if e < -SOLVER_REL_TOL:
        raise CrossCheckError(
            f"closed form suspect: J* exceeds the cost of the QP's feasible control by {-e:.3e} relative "
            f"(theory: J_N − J* = +{ep:.3e}·J* ± {tol:.1e}) ({where}); the closed form is not the minimum",
            suspect="closed form", measured=e, allowed=tol,
        )
    verdict, extra = "QP or closed form suspect", ""
    if solve_at is not None and 2 * res.n <= QP_MAX_STEPS:
        r2 = solve_at(2 * res.n)
        JR = (4.0 * r2.objective - res.objective) / 3.0
        dR = (JR - res.closed_form_objective) / res.closed_form_objective
        extra = f"; Richardson (N, 2N) gives J_R = {JR:.10e} ({dR:+.3e} from J*)"
        verdict = "QP suspect" if abs(dR) <= tol else "closed form suspect"
    raise CrossCheckError(
        f"{verdict}: (J_N − J*)/J* = {e:.3e}, but O(h²) convergence predicts {ep:.3e} ± {tol:.1e} ({where}{extra})",
        suspect=verdict.split(" suspect")[0], measured=e - ep, allowed=tol,
    )
