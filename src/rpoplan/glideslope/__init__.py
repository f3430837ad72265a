"""Fixed-direction (glideslope) guidance laws of Zanetti & Clark.

Two laws that keep a chaser on a straight line of approach to a target in a
circular orbit (Clohessy-Wiltshire dynamics):

* the Space Shuttle RPOP glideslope (:func:`rpop_reference`,
  :func:`rpop_impulse`), purely transversal thrust, flown with one impulse
  per guidance call;
* the optimal law minimising ½∫uᵀu dt (:class:`OptimalLaw`,
  :func:`optimal_solution`), with its state transition matrix by
  Cayley–Hamilton (:class:`CayleyHamilton`), ``expm`` or the analytic V-bar /
  R-bar forms (:func:`stm`).

:func:`solve_qp` solves the discretised problem with qpsolvers (Clarabel,
OSQP) or cvxpy and cross-checks it against the closed form
(:func:`predicted_error`, :func:`check_convergence`); :func:`compare_laws`
gives both laws' Δv and ∫uᵀu.  On an eccentric target the laws (CW results)
raise, and :func:`solve_qp_model` solves the discretised problem with the
target's Yamanaka–Ankersen dynamics, checked against itself (no closed form).  The optimal law is evaluated stably for any
span (growing and decaying exponentials separated, see docs/glideslope.md).  Lengths
are metres, times seconds, angles radians; see docs/glideslope.md.
"""

from typing import TYPE_CHECKING

from .._lazy import lazy_getattr

# Name → private module; loaded on first access (PEP 562) so that reading a
# scenario's [glideslope] table (``rpoplan.scenario``) imports neither scipy nor the QP.
_EXPORTS = {
    "LawComparison": "._compare",
    "LawBudget": "._compare",
    "compare_laws": "._compare",
    "optimal_budget": "._compare",
    "rpop_budget": "._compare",
    "rpop_impulsive_budget": "._compare",
    "accel_to_lvlh": "._geometry",
    "from_lvlh": "._geometry",
    "radial_unit": "._geometry",
    "required_transversal_accel": "._geometry",
    "to_lvlh": "._geometry",
    "transversal_unit": "._geometry",
    "CayleyHamilton": "._stm",
    "OptimalLaw": "._optimal",
    "OptimalSolution": "._optimal",
    "ch_coefficients": "._stm",
    "eigenvalues": "._stm",
    "optimal_solution": "._optimal",
    "phi_rl_inv_rbar": "._stm",
    "phi_rl_inv_vbar": "._stm",
    "state_costate_matrix": "._stm",
    "stm": "._stm",
    "stm_expm": "._stm",
    "stm_rbar": "._stm",
    "stm_vbar": "._stm",
    "QPResult": "._qp",
    "build_qp": "._qp",
    "check_convergence": "._qp",
    "predicted_error": "._qp",
    "solve_qp": "._qp",
    "ModelQPResult": "._qp_model",
    "solve_qp_model": "._qp_model",
    "RpopReference": "._rpop",
    "rpop_impulse": "._rpop",
    "rpop_impulses": "._rpop",
    "rpop_reference": "._rpop",
    "rpop_transfer_time": "._rpop",
    "GlideslopeProblem": "..scenario._glideslope",
    "parse_glideslope": "..scenario._glideslope",
}

if TYPE_CHECKING:  # pragma: no cover
    from ._compare import LawBudget, LawComparison, compare_laws, optimal_budget, rpop_budget, rpop_impulsive_budget
    from ._geometry import accel_to_lvlh, from_lvlh, radial_unit, required_transversal_accel, to_lvlh, transversal_unit
    from ._optimal import OptimalLaw, OptimalSolution, optimal_solution
    from ._stm import (
        CayleyHamilton,
        ch_coefficients,
        eigenvalues,
        phi_rl_inv_rbar,
        phi_rl_inv_vbar,
        state_costate_matrix,
        stm,
        stm_expm,
        stm_rbar,
        stm_vbar,
    )
    from ._qp import QPResult, build_qp, check_convergence, predicted_error, solve_qp
    from ._qp_model import ModelQPResult, solve_qp_model
    from ._rpop import RpopReference, rpop_impulse, rpop_impulses, rpop_reference, rpop_transfer_time
    from ..scenario._glideslope import GlideslopeProblem, parse_glideslope


__getattr__ = lazy_getattr(__name__, _EXPORTS)


__all__ = [
    "GlideslopeProblem",
    "parse_glideslope",
    "to_lvlh",
    "from_lvlh",
    "radial_unit",
    "transversal_unit",
    "accel_to_lvlh",
    "required_transversal_accel",
    "RpopReference",
    "rpop_reference",
    "rpop_transfer_time",
    "rpop_impulse",
    "rpop_impulses",
    "state_costate_matrix",
    "eigenvalues",
    "ch_coefficients",
    "CayleyHamilton",
    "stm",
    "stm_expm",
    "stm_vbar",
    "stm_rbar",
    "phi_rl_inv_vbar",
    "phi_rl_inv_rbar",
    "OptimalLaw",
    "OptimalSolution",
    "optimal_solution",
    "QPResult",
    "build_qp",
    "solve_qp",
    "ModelQPResult",
    "solve_qp_model",
    "predicted_error",
    "check_convergence",
    "LawBudget",
    "LawComparison",
    "compare_laws",
    "rpop_budget",
    "rpop_impulsive_budget",
    "optimal_budget",
]
