"""Δv and ∫uᵀu of the two glideslope laws for one scenario.

Accounting (the one that reproduces the paper's figures, see docs/glideslope.md):

* RPOP: the first guidance call puts the vehicle on the nominal with an
  impulse |ṙ₀,nominal − ṙ₀|; afterwards the per-call burns sum to
  ∫|u_t| dt of eq. (9).  ∫uᵀu spreads the initial impulse over one guidance
  interval Δ (it contributes impulse²/Δ) and adds ∫u_t² dt.
* Optimal: Δv = ∫‖u‖ dt = ∫ √(u_r² + u_t²) dt, and ∫uᵀu dt, on the closed-form
  trajectory (the paper's J of eq. 25 is half of the latter).

RPOP integrals use composite Gauss–Legendre quadrature (8 nodes × 512 panels); the optimal
law's use 20 nodes on 512 equal panels plus panels graded towards both ends.
:func:`rpop_impulsive_budget` also flies RPOP as the Shuttle does — one CW
impulse per guidance call — to check the continuous accounting.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._errors import ConvergenceError, ScenarioError
from .._validate import positive
from ._geometry import line_trig
from ._modal import quadrature_nodes
from ._optimal import OptimalSolution, optimal_solution
from ._rpop import RpopReference, rpop_impulse, rpop_reference
from ..scenario._glideslope import MAX_GUIDANCE_CALLS, GlideslopeProblem, guidance_calls

__all__ = ["LawBudget", "LawComparison", "rpop_budget", "rpop_impulsive_budget", "optimal_budget", "compare_laws"]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_PANELS = 512

#: Largest Δv either law may report, in units of the approach's own velocity scale
#: V = ω r₀ + |ṙ₀| + |ṙ_f| + (r₀ − r_f)/t_f.  Measured Δv/V: 1.0–3.7 on the bundled
#: scenarios and on approaches of up to 30 revolutions; a docking-port z offset on a
#: line within 1e-6 rad of the V-bar (c₃ = −z_off/sin θ of 10⁶ m and more) gives 10³–10⁴.
DV_SCALE_LIMIT = 100.0


def velocity_scale(problem: GlideslopeProblem, duration: float) -> float:
    """V = ω r₀ + |ṙ₀| + |ṙ_f| + (r₀ − r_f)/t_f, m/s: the approach's own velocity scale."""
    p = problem
    return p.omega * p.r0 + abs(p.rdot0) + abs(p.rdotf) + (p.r0 - p.rf) / duration


def check_budget(b: "LawBudget", problem: GlideslopeProblem) -> "LawBudget":
    """Raise unless the budget is finite and Δv ≤ DV_SCALE_LIMIT · V (:func:`velocity_scale`)."""
    vals = (b.total_dv, b.integrated_u2, b.duration, b.initial_impulse)
    if not all(math.isfinite(v) for v in vals):
        raise ConvergenceError(f"the {b.law} law's budget is not finite (Δv, ∫uᵀu, t_f, impulse = {vals!r})")
    V = velocity_scale(problem, b.duration)
    if b.total_dv > DV_SCALE_LIMIT * V:
        sin_t = line_trig(problem.theta)[0]
        c3 = -problem.offset[1] / sin_t if problem.offset[1] and sin_t else 0.0
        raise ScenarioError(
            f"the {b.law} law needs Δv = {b.total_dv:.4g} m/s over t_f = {b.duration:.6g} s, more than "
            f"{DV_SCALE_LIMIT:g} × the approach's velocity scale ω r₀ + |ṙ₀| + |ṙ_f| + (r₀ − r_f)/t_f = {V:.4g} m/s: "
            f"absurd for this geometry (range shift c₃ = −z_off/sin θ = {c3:.4g} m); check theta, offset, "
            "rdotf and duration",
            field="glideslope",
        )
    return b


def _nodes(T: float):
    """Composite Gauss–Legendre nodes and weights on [0, T]."""
    edges = np.linspace(0.0, T, _PANELS + 1)
    half = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    t = (mid[:, None] + half[:, None] * _GL_X[None, :]).ravel()
    w = (half[:, None] * _GL_W[None, :]).ravel()
    return t, w


@dataclass
class LawBudget:
    """Cost of one law over the approach.

    Attributes
    ----------
    law : str
        ``"rpop"``, ``"rpop-impulsive"`` (:func:`rpop_impulsive_budget`) or ``"optimal"``.
    total_dv : float
        Total Δv, m/s.
    integrated_u2 : float
        ∫ uᵀu dt, m²/s³ (the paper's "mm/s²" / "m/s²" labels).
    duration : float
        Transfer time, s.
    initial_impulse : float
        RPOP's burn onto the nominal at t = 0, m/s (0 for the optimal law).
    """

    law: str
    total_dv: float
    integrated_u2: float
    duration: float
    initial_impulse: float = 0.0

    def to_dict(self) -> dict:
        """The budget as JSON-ready values.

        Returns
        -------
        data : dict
            ``total_dv`` (m/s), ``integrated_u2`` (m²/s³), ``duration`` (s), ``initial_impulse`` (m/s) and ``unit``
            naming them.
        """
        return {
            "total_dv": self.total_dv,
            "integrated_u2": self.integrated_u2,
            "duration": self.duration,
            "initial_impulse": self.initial_impulse,
            "unit": {"total_dv": "m/s", "integrated_u2": "m^2/s^3", "duration": "s", "initial_impulse": "m/s"},
        }


def rpop_budget(problem: GlideslopeProblem, ref: RpopReference | None = None) -> LawBudget:
    """RPOP Δv = |Δṙ₀| + ∫|u_t| dt and ∫uᵀu = Δṙ₀²/Δ + ∫u_t² dt (Δ the guidance interval).

    Raises ScenarioError on an eccentric target (a Clohessy–Wiltshire result).

    Parameters
    ----------
    problem : GlideslopeProblem
    ref : RpopReference, optional
        The RPOP nominal of ``problem`` (built here when omitted).

    Returns
    -------
    budget : LawBudget
        ``law="rpop"``: Δv (m/s), ∫uᵀu (m²/s³), the RPOP transfer time (s) and
        the initial impulse |ṙ₀,nominal − ṙ₀| (m/s); not range-checked
        (:func:`compare_laws` does that).
    """
    problem.require_circular("the RPOP glideslope")
    if ref is None:
        ref = _rpop_ref(problem)
    imp = abs(ref.rdot0 - problem.rdot0)
    t, w = _nodes(ref.duration)
    ut = ref.transversal_accel(t)
    return LawBudget(
        law="rpop",
        total_dv=float(imp + w @ np.abs(ut)),
        integrated_u2=float(imp * imp / problem.guidance_interval + w @ (ut * ut)),
        duration=ref.duration,
        initial_impulse=imp,
    )


def rpop_impulsive_budget(problem: GlideslopeProblem) -> LawBudget:
    """Fly RPOP with one impulse per guidance call in CW dynamics; sum the burns.

    Each call re-computes the reference from the current range and burns to be
    on it at the next call (:func:`~rpoplan.glideslope.rpop_impulse`); the
    vehicle coasts in between.  Δv = Σ|Δv_k|, ∫uᵀu = Σ|Δv_k|²/Δ.

    Parameters
    ----------
    problem : GlideslopeProblem

    Returns
    -------
    budget : LawBudget
        ``law="rpop-impulsive"``: Σ|Δv_k| (m/s), Σ|Δv_k|²/Δ (m²/s³), the flown
        time (s) and the first call's burn (m/s).

    Raises
    ------
    ScenarioError
        The flight would take more than :data:`MAX_GUIDANCE_CALLS` calls.
    ConvergenceError
        The range did not reach r_f in twice the nominal number of calls.
    """
    from ..dynamics import cw_stm

    th, w, dt = problem.theta, problem.omega, problem.guidance_interval
    ref0 = _rpop_ref(problem)
    budget = guidance_calls(ref0.duration, dt, MAX_GUIDANCE_CALLS, "the impulsive RPOP budget")
    off = np.asarray(problem.offset, dtype=float)
    e_r = np.array([math.cos(th), math.sin(th)])
    X = np.concatenate([off + problem.r0 * e_r, problem.rdot0 * e_r])
    idx = [0, 2, 3, 5]
    C = cw_stm(w, dt)[np.ix_(idx, idx)]
    dvs, total_t = [], 0.0
    tol = 1e-9 * problem.r0
    # Each call advances min(Δ, t_go); the re-computed t_go can exceed the nominal one, so
    # the loop gets twice the nominal number of calls before it stops with an error.
    for _ in range(2 * budget + 2):
        r_now = float((X[:2] - off) @ e_r)
        if r_now - problem.rf <= tol:
            break
        dv, t_go = rpop_impulse(th, w, X, problem.rf, problem.rdotf, dt, offset=tuple(off), stm=C)
        if t_go <= 1e-9:
            break
        X[2:] += dv
        dvs.append(float(np.hypot(*dv)))
        step = min(dt, t_go)
        X = (C if step == dt else cw_stm(w, step)[np.ix_(idx, idx)]) @ X
        total_t += step
        if step < dt:
            break
    else:
        raise ConvergenceError(
            f"the impulsive RPOP flight did not reach r_f = {problem.rf:g} m in {2 * budget + 2} guidance calls "
            f"(twice the nominal {budget}); range left {r_now - problem.rf:.6g} m"
        )
    dvs = np.asarray(dvs)
    return LawBudget(
        law="rpop-impulsive",
        total_dv=float(dvs.sum()),
        integrated_u2=float((dvs * dvs).sum() / dt),
        duration=total_t,
        initial_impulse=float(dvs[0]) if dvs.size else 0.0,
    )


def optimal_budget(problem: GlideslopeProblem, duration: float | None = None) -> tuple[LawBudget, OptimalSolution]:
    """Optimal law: Δv = ∫√(u_r² + u_t²) dt and ∫(u_r² + u_t²) dt over ``duration``.

    Raises ScenarioError on an eccentric target (a Clohessy–Wiltshire result).

    Parameters
    ----------
    problem : GlideslopeProblem
    duration : float, optional
        Transfer time, s; default the problem's, else the RPOP transfer time.

    Returns
    -------
    budget : LawBudget
        ``law="optimal"``: Δv (m/s), ∫uᵀu (m²/s³), the duration (s),
        ``initial_impulse=0``; not range-checked (:func:`compare_laws` does that).
    solution : OptimalSolution
        The closed-form trajectory it was integrated on.
    """
    problem.require_circular("the optimal glideslope law")
    T = law_duration(problem, "optimal", duration)
    sol = optimal_solution(
        problem.theta, problem.omega, problem.r0, problem.rdot0, problem.rf, problem.rdotf, T, offset_z=problem.offset[1]
    )
    # Graded towards both ends (the boundary layers of width 1/(aω)) plus 512 equal panels.
    tau, w = quadrature_nodes(problem.omega * T, sol.law.modes.a, uniform=_PANELS)
    t, w = tau / problem.omega, w / problem.omega
    ur, ut = sol.controls(t)
    return (
        LawBudget(law="optimal", total_dv=float(w @ np.hypot(ur, ut)), integrated_u2=float(w @ (ur * ur + ut * ut)), duration=T),
        sol,
    )


def law_duration(problem: GlideslopeProblem, law: str, duration=None, rpop: RpopReference | None = None) -> float:
    """The transfer time a law flies: RPOP's own; the optimal law's ``duration``, else the problem's, else RPOP's.

    Parameters
    ----------
    problem : GlideslopeProblem
    law : {"rpop", "optimal"}
    duration : float, optional
        The optimal law's transfer time, s (> 0; ignored by RPOP, whose transfer time is set by its profile).
    rpop : RpopReference, optional
        The problem's RPOP reference, when the caller has it.

    Returns
    -------
    T : float
        Transfer time, s.

    Raises
    ------
    ScenarioError
        ``duration`` is not a finite number > 0 (field ``duration``).
    """
    if duration is not None:
        duration = positive(duration, "duration", "s")
    if law == "optimal" and duration is not None:
        return duration
    if law == "optimal" and problem.duration is not None:
        return float(problem.duration)
    return (_rpop_ref(problem) if rpop is None else rpop).duration


def _rpop_ref(problem: GlideslopeProblem) -> RpopReference:
    problem.require_circular("the RPOP glideslope")
    return rpop_reference(problem.theta, problem.omega, problem.r0, problem.rf, problem.rdotf, offset_z=problem.offset[1])


@dataclass(eq=False)
class LawComparison:
    """Both laws on one problem.

    Attributes
    ----------
    problem : GlideslopeProblem
    rpop, optimal : LawBudget
        The continuous RPOP accounting and the optimal law's (SI units).
    reference : RpopReference
    solution : OptimalSolution
    """

    problem: GlideslopeProblem
    rpop: LawBudget
    optimal: LawBudget
    reference: RpopReference = field(repr=False)
    solution: OptimalSolution = field(repr=False)

    def __repr__(self) -> str:
        return (f"<LawComparison: RPOP {self.rpop.total_dv:.5g} m/s, optimal {self.optimal.total_dv:.5g} m/s"
                f" (saving {100 * self.dv_saving:+.2f} %)>")

    @property
    def dv_saving(self) -> float:
        """(Δv_rpop − Δv_opt)/Δv_rpop (positive: the optimal law uses less)."""
        return (self.rpop.total_dv - self.optimal.total_dv) / self.rpop.total_dv


def compare_laws(problem: GlideslopeProblem) -> LawComparison:
    """Budgets of RPOP and of the optimal law (same duration as RPOP unless the problem sets one).

    Parameters
    ----------
    problem : GlideslopeProblem

    Returns
    -------
    comparison : LawComparison
        Both :class:`LawBudget` (SI units), the RPOP reference and the optimal
        solution.

    Raises
    ------
    ConvergenceError
        A budget is not finite, or the closed form failed its own check.
    ScenarioError
        An eccentric target (both laws are Clohessy–Wiltshire results), a law that needs more than :data:`DV_SCALE_LIMIT` times the approach's
        velocity scale (:func:`check_budget`), or bad boundary conditions.
    """
    problem.require_circular("the RPOP and optimal glideslope laws' comparison")
    ref = _rpop_ref(problem)
    rb = check_budget(rpop_budget(problem, ref), problem)
    ob, sol = optimal_budget(problem, problem.duration if problem.duration is not None else ref.duration)
    check_budget(ob, problem)
    return LawComparison(problem=problem, rpop=rb, optimal=ob, reference=ref, solution=sol)
