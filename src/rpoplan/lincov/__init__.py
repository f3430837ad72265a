"""Linear covariance analysis (LinCov) of a multi-maneuver plan under navigation and execution errors.

Because MM_CW_TGT targeting is linear (Δv = G s + d), the dispersions of a
plan flown with navigation errors at each burn, Gates burn-execution errors
and closed-loop (or open-loop) re-targeting are exact linear functions of
the error sources in the linear model (Geller 2006, J. Guid. Control Dyn.
29(6)).  :func:`linear_covariance` propagates them; the Δv magnitudes'
statistics come from the exact distribution of a Gaussian vector's norm,
the total's percentiles from a guaranteed bracket.  Everything goes through
the relative-dynamics model seam, so it holds for every model the project has.
See docs/covariance.md.

Public API
----------
linear_covariance(scenario, dispersion=None, *, guidance) -> LinCovResult
LinCovResult        covariances, magnitudes(), budget(), state_covariance(times), to_dict()
GuidedPlan, Stage, guided_plan   the nominal plan and the re-targeting of each burn
MagnitudeStats, BudgetRow, LEVELS, BUDGET_LEVEL
NormDistribution    the distribution of ‖x‖, x ~ N(μ, P), with error bounds
LinCovWarning

Imports numpy only.
"""

from ._covariance import linear_covariance, propagate_factors, psd_factor
from ._magnitudes import BUDGET_LEVEL, LEVELS, MagnitudeStats
from ._plan import GuidedPlan, Stage, guided_plan
from ._quadform import NormDistribution
from ._result import BudgetRow, LinCovResult, LinCovWarning

__all__ = [
    "BUDGET_LEVEL", "BudgetRow", "GuidedPlan", "LEVELS", "LinCovResult", "LinCovWarning", "MagnitudeStats",
    "NormDistribution", "Stage", "guided_plan", "linear_covariance", "propagate_factors", "psd_factor",
]
