"""Trajectory safety: keep-out ellipsoids on the continuous trajectory and passive abort safety.

The layer above the plans: :func:`check_keep_out` (a ``[[keep_out]]`` zone on
a plan, proven between samples), :func:`separating_halfspace` (the convex
restriction of Breger & How 2008 that the convex methods iterate),
:func:`passive_safety` (the free drift of every missed-burn case of
``[safety]``).  The closest approach of every plan is the plans' own
(:attr:`rpoplan.Plan.closest_approach`).
"""

from ._zones import KeepOutCheck, check_keep_out, check_zone, plan_end, separating_halfspace

__all__ = ["KeepOutCheck", "check_keep_out", "check_zone", "plan_end", "separating_halfspace"]
