"""Exact multi-maneuver targeting (MM_CW_TGT, Dannemiller 2011): the square solve and precomputed gains.

A method of the fifth layer: numpy only (the ``rpoplan solve`` exact path
imports neither scipy, cvxpy nor matplotlib).
"""

from .._lazy import lazy_getattr
from ._solve import solve_exact

# The gains (and their BLAS thread control) are imported when first used: one solve does not need them.
__getattr__ = lazy_getattr(__name__, dict.fromkeys(("ExactGains", "precompute_gains"), "._gains"))

__all__ = ["ExactGains", "precompute_gains", "solve_exact"]
