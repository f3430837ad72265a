"""The discretised glideslope QP for any linear relative-motion model: eccentric targets (Yamanaka–Ankersen).

Zanetti & Clark's laws, and the one-dimensional QP of :mod:`._qp`, hold the
chaser on the line with a transversal control that is a feedback of (r, ṙ)
derived from the Clohessy–Wiltshire equations.  On an eccentric target the
line's dynamics are time-varying and have no closed form, so this QP poses the
approach in the full in-plane LVLH state s = (x, z, ẋ, ż) with a piecewise
constant acceleration a_k = (a_x, a_z) on N equal steps h::

    s_{k+1} = Φ(t_{k+1}, t_k) s_k + Γ_k a_k,      Γ_k = ∫_{t_k}^{t_{k+1}} Φ(t_{k+1}, τ)[:, (ẋ, ż)] dτ

— the exact discretisation by the model's transition matrix, with Γ_k by
8-point Gauss–Legendre on the STM (exact to rounding: the integrand is analytic
in τ and ν h ≤ 0.4, ν the local rate) —, the chaser on the line at every node,
e_t · (p_k − p_off) = 0, the boundary states s₀ = (r₀ e_r + p_off, ṙ₀ e_r) and
s_N = (r_f e_r + p_off, ṙ_f e_r), and the cost J_N = ½ Σ h ‖a_k‖² = ½ ∫ uᵀu dt
(exact for the piecewise-constant control).  The variables are interleaved
[s₀, a₀, s₁, a₁, …, s_N] so the KKT matrix is banded; the problem is solved in
the units of :mod:`._qp` (time over min(t_f, 1/n), length over the boundary
values' scale, dynamics rows divided by the step).

There is no closed form to check it against on an eccentric target, and the
result says so.  It is an equality-constrained QP, solved through its KKT system directly
(sparse LU, exact to rounding; see :data:`MODEL_QP_SOLVERS` for why not a QP
back-end).  What is checked: the solve's residual and the solution's
dynamics and boundary rows (:data:`FEASIBILITY_TOL` of :mod:`._qp`), and the
discretisation against itself — the same QP on N/2 steps gives the Richardson
estimate J_R = (4 J_N − J_{N/2})/3 of the continuous optimum (the error is O(h²):
measured at e = 0 against the Zanetti–Clark J*, tests/test_glideslope_eccentric.py),
and an estimated relative error |J_N − J_R|/J_R above :data:`SELF_TOL` is a
:class:`~rpoplan.CrossCheckError` that asks for more steps.  Between nodes the
chaser leaves the line; the largest distance at the step midpoints is reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .._errors import CrossCheckError, ScenarioError, SolverError, SolverNotFound
from .._validate import whole
from ._geometry import check_theta
from ._qp import FEASIBILITY_TOL

__all__ = ["ModelQPResult", "solve_qp_model", "build_qp_model", "SELF_TOL", "MODEL_QP_MAX_STEPS", "NO_CLOSED_FORM",
           "MODEL_QP_SOLVERS"]

#: Largest estimated relative discretisation error |J_N − J_R|/J_R accepted.
SELF_TOL = 1e-3

#: Most steps: the Γ_k quadrature evaluates 16 transition matrices per step; the limit bounds the work of one solve.
MODEL_QP_MAX_STEPS = 200_000

#: Largest ν h (ν the largest local rate of the target's orbit over the approach): 0.4 keeps the
#: optimal solution's fastest mode (≲ 2.5 ν) at most one rate per step, as QP_MAX_STEP does for CW.
MAX_RATE_STEP = 0.4

#: How the result is labelled (text and ``--json``).
NO_CLOSED_FORM = ("no closed-form check: the Zanetti–Clark laws are Clohessy–Wiltshire results and this target is"
                  " eccentric; checked against itself at N/2 steps (Richardson)")

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_IN = np.array([0, 2, 3, 5])  # x, z, ẋ, ż of the LVLH state
_CHUNK = 4096  # steps per block of transition matrices (≈ 15 MB)


@dataclass(eq=False)
class ModelQPResult:
    """The discretised glideslope QP on an eccentric target (SI units; see the module docstring).

    Attributes
    ----------
    n, solver, status : int, str, str
    dynamics : str
        The model's name (``"yamanaka-ankersen"``).
    eccentricity : float
    objective : float
        J_N = ½ ∫ uᵀu dt, m²/s³.
    half_objective : float
        J_{N/2}, m²/s³.
    richardson : float
        J_R = (4 J_N − J_{N/2})/3, m²/s³: the estimate of the continuous optimum.
    estimated_error : float
        |J_N − J_R| / J_R.
    t : ndarray (N+1,)
        Node epochs, s (from the approach's start epoch).
    states : ndarray (N+1, 4)
        (x, z, ẋ, ż) at the nodes, m and m/s (CG to CG).
    controls : ndarray (N, 2)
        (a_x, a_z) on each step, m/s².
    r, v : ndarray (N+1,)
        Range along the line (docking port to docking port) and its rate at the nodes.
    total_dv : float
        Σ h ‖a_k‖, m/s.
    max_offline : float
        Largest distance from the line at the step midpoints, m.
    feasibility : float
        Largest dynamics/boundary defect, relative to the length scale.
    label : str
        :data:`NO_CLOSED_FORM`.
    """

    n: int
    solver: str
    status: str
    dynamics: str
    eccentricity: float
    objective: float
    half_objective: float
    richardson: float
    estimated_error: float
    t: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    r: np.ndarray
    v: np.ndarray
    total_dv: float
    max_offline: float
    feasibility: float
    solve_time: float = 0.0
    label: str = NO_CLOSED_FORM
    info: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The result's scalars as JSON-ready values.

        Returns
        -------
        data : dict
            ``n``, ``solver``, ``status``, ``dynamics``, ``eccentricity``, the objectives ``objective``,
            ``half_steps_objective`` and ``richardson_objective`` (m²/s³), ``estimated_error``, ``total_dv`` (m/s),
            ``max_offline`` (m), ``closed_form_check`` (None), ``label`` and ``unit`` naming the units.
        """
        return {
            "n": self.n, "solver": self.solver, "status": self.status, "dynamics": self.dynamics,
            "eccentricity": self.eccentricity, "objective": self.objective, "half_steps_objective": self.half_objective,
            "richardson_objective": self.richardson, "estimated_error": self.estimated_error,
            "total_dv": self.total_dv, "max_offline": self.max_offline, "closed_form_check": None,
            "label": self.label,
            "unit": {"objective": "m^2/s^3 (J = 1/2 integral of u^T u dt)", "total_dv": "m/s", "max_offline": "m"},
        }


def _discretisation(model, t: np.ndarray):
    """Φ_k (N, 4, 4) and Γ_k (N, 4, 2) of each step, and the midpoint maps (Φ_mid, Γ_mid) from t_k to the midpoint."""
    n = t.size - 1
    Phi, Gam = np.empty((n, 4, 4)), np.empty((n, 4, 2))
    Pm, Gm = np.empty((n, 4, 4)), np.empty((n, 4, 2))
    for j in range(0, n, _CHUNK):
        ta, tb = t[j : j + _CHUNK + 1][:-1], t[j + 1 : j + _CHUNK + 1]
        h = (tb - ta)[:, None]
        tm = 0.5 * (ta + tb)
        Phi[j : j + ta.size] = model.stm(tb, ta)[:, _IN[:, None], _IN]
        Pm[j : j + ta.size] = model.stm(tm, ta)[:, _IN[:, None], _IN]
        for end, G, span in ((tb, Gam, h), (tm, Gm, 0.5 * h)):
            tau = ta[:, None] + 0.5 * span * (_GL_X + 1.0)[None, :]
            cols = model.stm(end[:, None], tau)[..., _IN[:, None], np.array([3, 5])]  # (k, 8, 4, 2)
            G[j : j + ta.size] = np.einsum("kq,kqij->kij", 0.5 * span * _GL_W[None, :], cols)
    return Phi, Gam, Pm, Gm


def build_qp_model(problem, n: int, duration: float, disc=None):
    """Sparse ``min ½ xᵀPx  s.t.  A x = b`` of the module docstring; returns (P, A, b, info)."""
    th = check_theta(problem.theta)
    model = problem.model
    c, s = math.cos(th), math.sin(th)
    e_r, e_t = np.array([c, s]), np.array([-s, c])
    off = np.asarray(problem.offset, dtype=float)
    t = problem.t0 + np.linspace(0.0, duration, n + 1)
    Phi, Gam, Pm, Gm = _discretisation(model, t) if disc is None else disc
    T = min(float(duration), 1.0 / model.mean_motion)
    p0, pf = problem.r0 * e_r + off, problem.rf * e_r + off
    L = max(float(np.abs(p0).max()), float(np.abs(pf).max()), abs(problem.rdot0) * T, abs(problem.rdotf) * T)
    if not (L > 0.0 and math.isfinite(L)):
        raise ScenarioError("the boundary values give no length scale", field="glideslope")
    h = duration / T / n
    # Nondimensional: s̃ = (p/L, v T/L), ã = a T²/L, t̃ = t/T.
    D = np.array([1.0, 1.0, T, T])
    Phin = Phi * D[None, :, None] / D[None, None, :]
    Gamn = Gam * D[None, :, None] / (T * T)
    nv = 6 * n + 4
    base = 6 * np.arange(n)
    # Cost ½ Σ h ‖ã_k‖².
    P = sp.csc_matrix((np.full(2 * n, h), (np.ravel(base[:, None] + [4, 5]), np.ravel(base[:, None] + [4, 5]))),
                      shape=(nv, nv))
    rows, cols, vals = [], [], []
    g = 1.0 / h  # dynamics rows divided by the step: their multipliers are O(1) costates
    for i in range(4):
        r_ = 4 * np.arange(n) + i
        rows += [r_]
        cols += [base + 6 + i]
        vals += [np.full(n, g)]
        for j in range(4):
            rows += [r_]
            cols += [base + j]
            vals += [-g * Phin[:, i, j]]
        for j in range(2):
            rows += [r_]
            cols += [base + 4 + j]
            vals += [-g * Gamn[:, i, j]]
    k = np.arange(1, n)  # on the line at the inner nodes
    r_line = 4 * n + k - 1
    rows += [r_line, r_line]
    cols += [6 * k, 6 * k + 1]
    vals += [np.full(n - 1, e_t[0]), np.full(n - 1, e_t[1])]
    nb = 4 * n + (n - 1)
    rows += [nb + np.arange(4), nb + 4 + np.arange(4)]
    cols += [np.arange(4), 6 * n + np.arange(4)]
    vals += [np.ones(4), np.ones(4)]
    A = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(nb + 8, nv))
    b = np.zeros(nb + 8)
    b[4 * n : nb] = (e_t @ off) / L
    b[nb:] = np.concatenate([p0 / L, problem.rdot0 * e_r * T / L, pf / L, problem.rdotf * e_r * T / L])
    info = {"L": L, "T": T, "cost_scale": L * L / T**3, "h": duration / n, "t": t, "disc": (Phi, Gam, Pm, Gm),
            "e_r": e_r, "e_t": e_t, "off": off}
    return P, A, b, info


#: How :func:`solve_qp_model` solves: the KKT system of this equality-constrained QP directly (sparse LU), exact
#: to rounding.  The QP back-ends reach it only to their tolerances: measured on the R-bar problem at N = 400 with a
#: circular model, Clarabel at its defaults reports "Solved" with J off by 6e-6 relative (at the 1e-10 tolerances
#: of the CW QP it stops at "AlmostSolved"), OSQP leaves 2.5e-6 on the dynamics rows.
MODEL_QP_SOLVERS = ("kkt",)


def _kkt(P, A, b):
    """x of min ½xᵀPx s.t. Ax = b from [[P, Aᵀ], [A, 0]] [x; λ] = [0; b] (sparse LU), and its status."""
    import time

    import scipy.sparse.linalg as spl

    nv = P.shape[0]
    K = sp.bmat([[P, A.T], [A, None]], format="csc")
    rhs = np.concatenate([np.zeros(nv), b])
    t = time.perf_counter()
    try:
        z = spl.splu(K).solve(rhs)
    except RuntimeError as exc:  # "Factor is exactly singular"
        raise SolverError(f"the glideslope QP's KKT system is singular ({exc}): the line and boundary conditions"
                          " leave the approach undetermined", solver="kkt", status="singular") from None
    res = float(np.max(np.abs(K @ z - rhs))) if np.all(np.isfinite(z)) else math.inf
    if not res <= 1e-9 * max(1.0, float(np.max(np.abs(rhs)))):
        raise SolverError(f"the glideslope QP's KKT solve left a residual of {res:.3g}", solver="kkt", status="inaccurate")
    return z[:nv], "solved (sparse LU of the KKT system)", time.perf_counter() - t


def _solve(problem, n, duration, disc=None):
    P, A, b, info = build_qp_model(problem, n, duration, disc)
    x, status, elapsed = _kkt(P, A, b)
    scale = np.concatenate([np.full(4 * n, info["h"] / info["T"]), np.ones(A.shape[0] - 4 * n)])
    feas = float(np.max(np.abs((A @ x - b) * scale)))
    J = float(info["cost_scale"] * 0.5 * x @ (P @ x))
    return x, J, info, feas, status, elapsed


def solve_qp_model(problem, n: int | None = None, *, solver: str = "kkt", check: bool = True) -> ModelQPResult:
    """Solve the discretised glideslope QP with the problem's relative-dynamics model (module docstring).

    Parameters
    ----------
    problem : GlideslopeProblem
        With ``model`` (the target's) and ``duration`` (required: the RPOP transfer time that sets the
        default is a CW result).
    n : int, optional
        Steps (default the problem's ``qp_steps``); even, ≥ 4.
    solver : {"kkt"}
        The KKT system solved directly (:data:`MODEL_QP_SOLVERS`).
    check : bool
        Run the self-convergence check at N/2 steps (default).

    Returns
    -------
    result : ModelQPResult
        J_N, J_{N/2}, the Richardson estimate and the estimated error, the node states and controls, the
        range and range rate along the line, Δv and the largest distance off the line between nodes (SI);
        labelled :data:`NO_CLOSED_FORM`.

    Raises
    ------
    ScenarioError
        No model or duration, too few or too many steps.
    SolverError, SolverNotFound
        A singular or inaccurate KKT solve, or another solver asked for.
    CrossCheckError
        The solution violates its rows, or the estimated discretisation error exceeds :data:`SELF_TOL`.
    """
    solver = str(solver).lower()
    if solver not in MODEL_QP_SOLVERS:
        raise SolverNotFound(str(solver), MODEL_QP_SOLVERS, "the eccentric-target glideslope QP is solved through its"
                             " KKT system (exact); the QP back-ends apply to the circular-target QP")
    model = problem.model
    if model is None:
        raise ScenarioError("the glideslope problem has no relative-dynamics model; load it from a scenario",
                            field="glideslope")
    if problem.duration is None:
        raise ScenarioError(
            "give [glideslope] duration (s) for an eccentric target: the default transfer time is RPOP's, a"
            " Clohessy–Wiltshire result", field="glideslope.duration")
    duration = float(problem.duration)
    given = problem.qp_steps if n is None else n
    n = whole(given)
    if n is None or n < 4 or n % 2:
        raise ScenarioError(f"the eccentric-target QP needs an even number of steps ≥ 4, got {given!r}", field="qp_steps")
    if n > MODEL_QP_MAX_STEPS:
        raise ScenarioError(f"{n} steps exceed the limit of {MODEL_QP_MAX_STEPS} for the eccentric-target QP",
                            field="qp_steps")
    ts = model.sample(problem.t0, problem.t0 + duration, max(64, int(4 * model.phase_span(
        problem.t0, problem.t0 + duration)) + 2))
    nu = float(np.max(model.local_rate(ts)))
    if nu * duration / n > MAX_RATE_STEP:
        raise ScenarioError(
            f"{n} QP steps of {duration / n:.6g} s do not resolve this approach: ν·h = {nu * duration / n:.3g} >"
            f" {MAX_RATE_STEP:g} (ν = {nu:.3g} rad/s, the target's fastest local rate); give qp_steps ≥"
            f" {2 * math.ceil(nu * duration / MAX_RATE_STEP / 2)}", field="qp_steps")
    x, J, info, feas, status, elapsed = _solve(problem, n, duration)
    L, T = info["L"], info["T"]
    S = x[: 6 * n + 4].reshape(-1)
    states = np.vstack([S[6 * k : 6 * k + 4] for k in range(n + 1)]) * np.array([L, L, L / T, L / T])
    controls = np.vstack([S[6 * k + 4 : 6 * k + 6] for k in range(n)]) * (L / T**2)
    e_r, e_t, off = info["e_r"], info["e_t"], info["off"]
    r = (states[:, :2] - off) @ e_r
    v = states[:, 2:] @ e_r
    Phi, Gam, Pm, Gm = info["disc"]
    mid = np.einsum("kij,kj->ki", Pm, states[:-1]) + np.einsum("kij,kj->ki", Gm, controls)
    offline = float(np.max(np.abs((mid[:, :2] - off) @ e_t)))
    h = duration / n
    dv = float(h * np.sum(np.linalg.norm(controls, axis=1)))
    if feas > FEASIBILITY_TOL:
        raise CrossCheckError(
            f"QP suspect: its solution violates the dynamics/boundary rows by {feas:.3g} (relative, limit"
            f" {FEASIBILITY_TOL:g}); try another solver or fewer steps", suspect="QP", measured=feas,
            allowed=FEASIBILITY_TOL)
    J2, JR, err = math.nan, math.nan, math.nan
    if check:
        J2 = _solve(problem, n // 2, duration)[1]
        JR = (4.0 * J - J2) / 3.0
        err = abs(J - JR) / abs(JR) if JR != 0.0 else math.inf
        if not err <= SELF_TOL:
            raise CrossCheckError(
                f"the eccentric glideslope QP is not converged: J_N = {J:.10e}, J_N/2 = {J2:.10e} m²/s³ give an"
                f" estimated relative error {err:.2e} (limit {SELF_TOL:g}); raise qp_steps (N = {n})",
                suspect="QP", measured=err, allowed=SELF_TOL)
    return ModelQPResult(
        n=n, solver=solver, status=status, dynamics=model.name,
        eccentricity=float(model.eccentricity), objective=J, half_objective=J2, richardson=JR, estimated_error=err,
        t=info["t"] - problem.t0, states=states, controls=controls, r=r, v=v, total_dv=dv, max_offline=offline,
        feasibility=feas, solve_time=elapsed)
