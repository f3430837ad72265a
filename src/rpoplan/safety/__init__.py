"""Trajectory safety: keep-out ellipsoids on the continuous trajectory and passive abort safety.

The layer above the plans: :func:`check_keep_out` (a ``[[keep_out]]`` zone on
a plan, proven between samples), :func:`separating_halfspace` (the convex
restriction of Breger & How 2008 that the convex methods iterate),
:func:`passive_safety` (the free drift of every missed-burn case of
``[safety]``).  The closest approach of every plan is the plans' own
(:attr:`rpoplan.Plan.closest_approach`).
"""

from .._lazy import lazy_getattr
from ..plans._info import Deferred

# Imported when first used: a plan without [[keep_out]] or [safety] (a plain solve) needs none of them,
# and its e/i vectors only when they are read.
_LAZY = {
    **dict.fromkeys(("AbortCase", "SafetyReport", "abort_cases", "drift_states", "passive_safety"), "._abort"),
    **dict.fromkeys(("MAX_ECCENTRICITY", "EIVectors", "ei_separation", "ei_vectors"), "._eivec"),
    **dict.fromkeys(("KeepOutCheck", "check_keep_out", "check_zone", "separating_halfspace"), "._zones"),
}


__getattr__ = lazy_getattr(__name__, _LAZY)


def _ei_separation(plan):
    from ._eivec import ei_separation

    return ei_separation(plan)


__all__ = ["MAX_ECCENTRICITY", "EIVectors", "ei_separation", "ei_vectors", "AbortCase", "SafetyReport", "abort_cases", "drift_states", "passive_safety", "KeepOutCheck", "check_keep_out", "check_zone", "separating_halfspace", "assess"]


def assess(plan) -> None:
    """Check a plan's keep-out zones and passive safety (when the scenario has them) into ``plan.info``,
    with the e/i vectors of its coast arcs on a near-circular target.

    Sets ``keep_out`` (a tuple of :class:`KeepOutCheck`) and ``safety`` (a
    :class:`SafetyReport`); the plan is reported as it is (an exact plan that
    enters a zone is a finding, printed and in ``--json``, not an error).

    Parameters
    ----------
    plan : Plan
        The plan to check; its ``info`` is updated in place.
    """
    ext = plan.scenario.extensions
    zones = ext.get("keep_out", ())
    if zones and plan.info.keep_out is None:
        from ._zones import check_keep_out

        plan.info.keep_out = tuple(check_keep_out(plan, z) for z in zones)
    spec = ext.get("safety")
    if spec is not None and plan.info.safety is None:
        from ._abort import passive_safety

        plan.info.safety = passive_safety(plan, spec, zones)
    if plan.info.ei_separation is None:  # a report, not a check: formed when read
        plan.info.ei_separation = Deferred(_ei_separation, plan)
