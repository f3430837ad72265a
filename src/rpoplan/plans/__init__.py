"""Plans: the result of a targeting method, and the checks every plan must pass.

The fourth layer, above the assembly: :class:`Plan` (burns, constraint
residuals, the trajectory), :func:`make_plan` (which checks every constraint
by propagation), the plan checks (:func:`check_plan`: backward error, the
linear model's validity) and the inequality checks (caps, bounds, path
constraints on the continuous trajectory).
"""

from ._check import (
    LINEAR_LIMIT,
    LINEAR_WARN,
    RESIDUAL_TOL,
    LinearityWarning,
    PlanCheckError,
    check_plan,
    check_states,
    check_epoch_linearity,
    judge_linearity,
    linearity,
    relative_residuals,
)
from ..scenario import horizon_end
from ._info import PlanInfo
from ._plan import ACTIVE_SHARE, BurnResult, ConstraintResult, Plan, Trajectory, active_mask, make_plan
from .._lazy import lazy_getattr

# Imported when first used: a plan without caps, bounds or path constraints, whose closest approach is not
# read (``rpoplan solve --quiet``, a sweep), needs neither the inequality proofs nor the approach kernel.
_LAZY = {
    **dict.fromkeys(("INEQUALITY_TOL", "PATH_TOL", "InequalityError", "PathCheck", "burn_limit_rows", "burn_violations",
                     "check_burn_limits", "check_path", "bisect_bound", "check_paths", "path_epochs", "span_epochs"),
                    "._inequalities"),
    **dict.fromkeys(("coast_arcs", "schedule_arcs"), "._inequalities"),
    **dict.fromkeys(("arc_approach", "ArcApproach", "ClosestApproach", "closest_approach", "coast_bounds",
                     "coast_function", "coast_samples", "CoastGrid", "batch_approach", "coast_grid"), "._approach"),
}

__getattr__ = lazy_getattr(__name__, _LAZY)

__all__ = [
    "ACTIVE_SHARE", "active_mask", "BurnResult", "ConstraintResult", "INEQUALITY_TOL", "InequalityError", "LINEAR_LIMIT", "LINEAR_WARN",
    "LinearityWarning", "PATH_TOL", "PathCheck", "Plan", "PlanCheckError", "RESIDUAL_TOL", "Trajectory",
    "burn_limit_rows", "burn_violations", "check_burn_limits", "check_path", "check_paths", "check_plan", "check_states", "check_epoch_linearity", "judge_linearity", "linearity",
    "make_plan", "ArcApproach", "ClosestApproach", "closest_approach", "arc_approach", "coast_arcs", "coast_bounds", "coast_function", "coast_samples", "bisect_bound", "path_epochs", "PlanInfo", "relative_residuals",
    "CoastGrid", "batch_approach", "coast_grid", "horizon_end", "schedule_arcs", "span_epochs",
]
