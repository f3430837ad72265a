"""LinCov against its own Monte Carlo, figure by figure, each with its sampling interval.

:func:`compare_linear` runs :func:`rpoplan.lincov.linear_covariance` and a
guided sweep of the same error models (``sweep(..., output_moments=True)``)
and checks, with one false-alarm rate α for the whole family (Bonferroni:
each of the N figures at level α/N, z = Φ⁻¹(1 − α/(2N))):

* **means and covariance entries** of every burn's executed Δv vector, every
  achieved constraint value and the state after the last burn: LinCov's value
  against the sample mean and covariance (ddof 1), with the sampling standard
  deviation under LinCov's own Gaussian model — ``√(Σ_ii/n)`` for a mean,
  ``√((Σ_ij² + Σ_ii Σ_jj)/(n − 1))`` for a covariance entry (Wishart);
* **magnitudes**: each burn's mean ‖Δv‖ (standard error s/√n), standard
  deviation (standard error from the sample's fourth moment) and percentiles
  (distribution-free: the order statistics of ranks ``np ∓ z √(np(1−p))``
  bracket the p-quantile), widened by LinCov's own numerical error bound; the
  total's percentiles as LinCov's guaranteed bracket against the same
  intervals (they must overlap).

A figure outside its interval is a disagreement: ``LinearComparison.agree``
is False, the figures are listed, a :class:`CrossCheckWarning` says so, and
``rpoplan sweep --compare-linear`` exits with status 1.  The outputs are
Gaussian in LinCov's model up to the execution errors' product terms
(docs/covariance.md), so the Wishart interval is the test's null distribution.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from statistics import NormalDist
from typing import Any

import numpy as np

from ._result import json_safe

__all__ = ["ALPHA", "CrossCheckWarning", "LinearComparison", "LinearComparisonRow", "compare_linear", "compare_results"]

#: Family-wise false-alarm rate of the comparison.
ALPHA = 1e-3


class CrossCheckWarning(UserWarning):
    """LinCov and its Monte Carlo disagree beyond their sampling intervals."""


@dataclass(frozen=True)
class LinearComparisonRow:
    """One figure: LinCov's value against the Monte Carlo estimate and its interval.

    Attributes
    ----------
    group : str
        ``"mean"``, ``"covariance"``, ``"magnitude"`` or ``"total"``.
    label : str
        E.g. ``cov(NC.x, NC.y)``, ``p99.7 |TPF|``.
    lincov : float
        LinCov's value (for the total: its bracket's midpoint).
    lincov_error : float
        LinCov's own error bound (half its bracket for the total).
    monte_carlo : float
    low, high : float
        The Monte Carlo interval at the comparison's per-figure level.
    sigma : float
        Sampling standard deviation (NaN for percentiles: their interval is an order-statistic one).
    agree : bool
    """

    group: str
    label: str
    lincov: float
    lincov_error: float
    monte_carlo: float
    low: float
    high: float
    sigma: float
    agree: bool


@dataclass(frozen=True, eq=False)
class LinearComparison:
    """LinCov and Monte Carlo side by side (:func:`compare_linear`).

    Attributes
    ----------
    rows : tuple of LinearComparisonRow
    agree : bool
        Every figure within its interval.
    alpha : float
        Family-wise false-alarm rate.
    z : float
        Half-width of each interval in sampling standard deviations.
    samples : int
        Monte Carlo samples used (successful ones).
    lincov : LinCovResult
    sweep : SweepResult
    """

    rows: tuple[LinearComparisonRow, ...]
    agree: bool
    alpha: float
    z: float
    samples: int
    lincov: Any = field(repr=False)
    sweep: Any = field(repr=False)

    @property
    def disagreements(self) -> list[LinearComparisonRow]:
        return [r for r in self.rows if not r.agree]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (strict).

        Returns
        -------
        data : dict
            ``agree``, ``alpha``, ``z``, ``samples``, ``guidance``, the number of ``figures``, the labels of the
            ``disagreements`` and every row's fields in ``rows``.
        """
        return json_safe({
            "agree": self.agree, "alpha": self.alpha, "z": self.z, "samples": self.samples,
            "guidance": self.lincov.guidance, "figures": len(self.rows),
            "disagreements": [r.label for r in self.disagreements],
            "rows": [dict(r.__dict__) for r in self.rows],
        })


def _order_interval(sorted_v: np.ndarray, p: float, z: float) -> tuple[float, float, float]:
    """(estimate, low, high) of the p-quantile from sorted samples (distribution-free ranks np ∓ z√(np(1−p)))."""
    n = sorted_v.size
    est = float(np.percentile(sorted_v, 100 * p))
    h = z * math.sqrt(n * p * (1 - p))
    lo = int(max(math.floor(n * p - h) - 1, 0))
    hi = int(min(math.ceil(n * p + h), n - 1))
    return est, float(sorted_v[lo]), float(sorted_v[hi])


def compare_linear(scenario, dispersion=None, *, samples: int | None = None, seed: int | None = None,
                   guidance: str | None = None, alpha: float = ALPHA, **sweep_options) -> LinearComparison:
    """LinCov against a Monte Carlo sweep of the same error models (module docstring).

    Parameters
    ----------
    scenario : Scenario or path
    dispersion : Dispersion, optional
        Default: the scenario's ``[dispersion]`` table.
    samples, seed : int, optional
        Of the sweep (as for :func:`rpoplan.sweep.sweep`).
    guidance : {"closed-loop", "open-loop"}, optional
        Overrides the dispersion's mode, for both.
    alpha : float
        Family-wise false-alarm rate, in (0, 1).
    **sweep_options
        Passed to :func:`rpoplan.sweep.sweep` (``workers``, ``dask``, ``chunk_size``, ``progress``,
        ``time_limit``, ``max_failure_rate``, …).

    Returns
    -------
    LinearComparison

    Raises
    ------
    ScenarioError
        Bad alpha, or as for :func:`rpoplan.sweep.sweep` and :func:`rpoplan.lincov.linear_covariance`.
    SweepError
        As for :func:`rpoplan.sweep.sweep`.

    Warns
    -----
    CrossCheckWarning
        A figure outside its interval.
    """
    from .._errors import ScenarioError
    from .._validate import real
    from ..lincov import linear_covariance
    from ..scenario import Scenario, load_scenario
    from ._runner import sweep

    a = real(alpha)
    if a is None or not 0 < a < 1:
        raise ScenarioError(f"alpha must be a false-alarm rate in (0, 1), got {alpha!r}", field="alpha")
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    lc = linear_covariance(scenario, dispersion, guidance=guidance)
    res = sweep(scenario, dispersion, samples=samples, seed=seed, guidance=guidance, output_moments=True,
                **sweep_options)
    return compare_results(lc, res, a)


def compare_results(lc, res, alpha: float = ALPHA) -> LinearComparison:
    """Compare a LinCov result with a guided sweep's (``output_moments=True``) (module docstring).

    Parameters
    ----------
    lc : LinCovResult
    res : SweepResult
        Of the same scenario, with ``output_moments``.
    alpha : float
        Family-wise false-alarm rate.

    Returns
    -------
    LinearComparison

    Warns
    -----
    CrossCheckWarning
        A figure outside its interval.
    """
    from .._errors import ScenarioError
    from ..lincov import BUDGET_LEVEL, LEVELS

    if res.output_moments is None or res.output_moments.count < 2:
        raise ScenarioError("the sweep has no output moments (run it with output_moments=True and ≥ 2 samples)",
                            field="output_moments")
    mom = res.output_moments
    n = mom.count
    K = len(lc.burn_names)
    labels = res.output_labels
    # LinCov's mean and covariance of the same outputs.
    mu = np.concatenate([lc.dv_mean.reshape(-1), lc.constraint_mean, lc.arrival_mean])
    fac = lc.factors
    M = np.concatenate([fac["executed"].reshape(3 * K, -1), fac["constraints"], fac["after"][-1]], axis=0)
    S = M @ M.T
    C = mom.covariance
    levels = tuple(sorted(set(LEVELS) | {BUDGET_LEVEL}))
    burns, total = lc.magnitudes(levels)
    p_dim = len(labels)
    n_figs = p_dim + p_dim * (p_dim + 1) // 2 + K * (2 + len(levels)) + len(levels)
    z = NormalDist().inv_cdf(1 - alpha / (2 * n_figs))
    rows: list[LinearComparisonRow] = []
    scale = np.sqrt(np.maximum(np.diag(S), 0.0))
    floor = 1e-9 * max(float(scale.max()), 1e-300)  # rounding of exactly-zero figures (an axis never commanded)

    def add(group, label, lin, lin_err, mc, sig, lo=None, hi=None):
        if lo is None:
            half = z * sig + lin_err + floor
            lo, hi = mc - half, mc + half
            ok = abs(mc - lin) <= half
        else:
            ok = (lin + lin_err >= lo) and (lin - lin_err <= hi)
        rows.append(LinearComparisonRow(group, label, float(lin), float(lin_err), float(mc), float(lo),
                                        float(hi), float(sig), bool(ok)))

    for i, lab in enumerate(labels):
        add("mean", f"mean {lab}", mu[i], 0.0, mom.mean[i], math.sqrt(max(S[i, i], 0.0) / n))
    for i in range(p_dim):
        for j in range(i, p_dim):
            sd = math.sqrt(max(S[i, j] ** 2 + S[i, i] * S[j, j], 0.0) / (n - 1))
            name = f"var {labels[i]}" if i == j else f"cov({labels[i]}, {labels[j]})"
            add("covariance", name, S[i, j], 0.0, C[i, j], sd)
    vals = res.values
    cols = [np.sort(vals[k]) for k in range(K + 1)] if vals is not None else None
    for k, b in enumerate(burns):
        st = res.stats[b.name]
        add("magnitude", f"mean |{b.name}|", b.mean, b.mean_error, st.mean, st.std / math.sqrt(n))
        if cols is not None:
            d = cols[k] - st.mean
            m4 = float(np.mean(d**4))
            var = st.std**2
            sd_std = math.sqrt(max(m4 - var * var, 0.0) / (4 * var * n)) if var > 0 else 0.0
        else:
            sd_std = st.std / math.sqrt(2 * n)
        add("magnitude", f"std |{b.name}|", b.std, b.std_error, st.std, sd_std)
        if cols is not None:
            for lv, q, e in zip(b.levels, b.quantiles, b.errors):
                est, lo, hi = _order_interval(cols[k], lv / 100, z)
                add("magnitude", f"p{lv:g} |{b.name}|", q, e, est, math.nan, lo, hi)
    if cols is not None:
        for lv, q, e in zip(total.levels, total.quantiles, total.errors):
            est, lo, hi = _order_interval(cols[K], lv / 100, z)
            add("total", f"p{lv:g} total", q, e, est, math.nan, lo, hi)
    st = res.stats["total"]
    add("total", "mean total", total.mean, total.mean_error, st.mean, st.std / math.sqrt(n))
    agree = all(r.agree for r in rows)
    out = LinearComparison(rows=tuple(rows), agree=agree, alpha=alpha, z=z, samples=n, lincov=lc, sweep=res)
    if not agree:
        bad = out.disagreements
        warnings.warn(
            f"LinCov and Monte Carlo disagree on {len(bad)} of {len(rows)} figures beyond their sampling intervals"
            f" (family-wise false-alarm rate {alpha:g}, ±{z:.2f}σ each): " + "; ".join(
                f"{r.label}: LinCov {r.lincov:.6g}, Monte Carlo {r.monte_carlo:.6g} [{r.low:.6g}, {r.high:.6g}]"
                for r in bad[:5]) + ("; …" if len(bad) > 5 else ""), CrossCheckWarning, stacklevel=2)
    return out
