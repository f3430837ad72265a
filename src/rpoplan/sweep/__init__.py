"""Monte Carlo dispersion sweeps of a burn plan: the Δv budget over dispersed initial states.

B does not depend on the initial state (Dannemiller 2011, Introduction), so
for the exact method the gains are formed once and a sweep of millions of
samples is a sequence of small matrix products; the convex methods re-solve
one compiled DPP model per worker.  See docs/sweep.md.

Public API
----------
Dispersion           Gaussian initial-state dispersion (sigma or 6×6 covariance, seed, samples)
sweep(scenario, dispersion=None, *, samples, seed, method, workers, dask, ...) -> SweepResult
SweepResult, DvStats, Failure
ApproachStats        each sample's closest approach to the target (sweep(..., closest_approach=True))
SweepError           a sweep refused up front or stopped (budget, failures, dead worker); .result
SweepWarning         failed samples within max_failure_rate, fallbacks, a failed pilot solve
compare_linear(scenario, dispersion=None, *, samples, seed, guidance, alpha, ...) -> LinearComparison
                     LinCov against a guided Monte Carlo, every figure with its sampling interval
BLOCK                samples per random-number block (reproducibility contract)
MAX_SAMPLES, DEFAULT_TIME_LIMIT, DEFAULT_MAX_FAILURE_RATE   the budgets' limits and defaults

Importing this package loads numpy only, and only the dispersion module
eagerly (a scenario's ``[dispersion]`` table is parsed with it); the driver
and its results load on first use of their names.  cvxpy is imported by convex
sweeps, dask by ``dask=...``, matplotlib by :meth:`SweepResult.plot`.
"""

from __future__ import annotations

from .._lazy import lazy_getattr
from ..scenario._dispersion import BLOCK, MAX_SAMPLES, Dispersion, parse_dispersion

# name → module, imported on first access (PEP 562).
_LAZY = {
    "ALPHA": "._compare_linear",
    "CrossCheckWarning": "._compare_linear",
    "LinearComparison": "._compare_linear",
    "LinearComparisonRow": "._compare_linear",
    "compare_linear": "._compare_linear",
    "DEFAULT_MAX_FAILURE_RATE": "._budget",
    "DEFAULT_TIME_LIMIT": "._budget",
    "ApproachStats": "._result",
    "DvStats": "._result",
    "Failure": "._result",
    "SweepError": "._result",
    "SweepResult": "._result",
    "SweepWarning": "._result",
    "METHODS": "._runner",
    "sweep": "._runner",
    "EXACT_PERCENTILE_LIMIT": "._stats",
    "NBINS": "._stats",
    "PERCENTILES": "._stats",
}


__getattr__ = lazy_getattr(__name__, _LAZY)


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "ALPHA",
    "ApproachStats",
    "BLOCK",
    "CrossCheckWarning",
    "LinearComparison",
    "LinearComparisonRow",
    "compare_linear",
    "DEFAULT_MAX_FAILURE_RATE",
    "DEFAULT_TIME_LIMIT",
    "EXACT_PERCENTILE_LIMIT",
    "MAX_SAMPLES",
    "METHODS",
    "NBINS",
    "PERCENTILES",
    "Dispersion",
    "DvStats",
    "Failure",
    "SweepError",
    "SweepResult",
    "SweepWarning",
    "parse_dispersion",
    "sweep",
]
