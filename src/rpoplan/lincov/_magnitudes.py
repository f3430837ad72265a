"""Statistics of the Δv magnitudes from their Gaussian covariance: each burn exactly, the total bracketed.

**A burn**: LinCov's executed Δv_k is Gaussian, N(v̄_k, P_k), so ‖Δv_k‖ has
the distribution of a Gaussian vector's norm (a generalised non-central chi),
computed with rigorous error bounds by :mod:`._quadform`.

**The total** T = Σ_k ‖Δv_k‖ is not a quadratic form.  Its percentiles are
bracketed by two bounds that hold for any p (docs/covariance.md):

* lower: for unit vectors u_k, ``u_kᵀ Δv_k ≤ ‖Δv_k‖``, so
  ``Y = Σ_k u_kᵀ Δv_k ≤ T`` and ``q_T(p) ≥ q_Y(p) = Σ u_kᵀ v̄_k + z_p σ_Y(u)``, Y
  Gaussian.  For p > ½ the u_k are chosen to maximise that bound — a convex
  function of u on a product of spheres, so the iteration
  ``u_k ← normalise(v̄_k + z_p (P u)_k / σ_Y)`` (the maximiser of its
  linearisation) never decreases it — from the nominal directions (a burn
  with a zero nominal starts from u_k = 0, which it may leave);
* upper: Cauchy–Schwarz with weights a_k > 0,
  ``T ≤ √(Σ a_k) √(Σ_k ‖Δv_k‖²/a_k)``, and the second factor is the norm of the
  Gaussian vector ``(Δv_k/√a_k)_k`` (3K components, the joint covariance), whose
  quantiles :mod:`._quadform` gives: ``q_T(p) ≤ √(Σ a_k) q_{‖·‖}(p)``.  Equality
  holds where ‖Δv_k‖ ∝ a_k, so a_k is the burn's own p-quantile.

The estimate is the bracket's midpoint and its error bound half its width
(plus the numerical bounds of each end).  The mean is exact, E T = Σ_k E‖Δv_k‖.

Imports numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from statistics import NormalDist
from typing import Any

import numpy as np

from ._quadform import NormDistribution

__all__ = ["LEVELS", "BUDGET_LEVEL", "MagnitudeStats", "burn_magnitudes", "total_magnitude"]

#: Percentiles reported (%): those of the sweep, and the 99.7 % of a Δv budget.
LEVELS = (50.0, 95.0, 99.0, 99.7)

#: The level of the Δv budget table (the "3σ" of a one-sided budget).
BUDGET_LEVEL = 99.7


@dataclass(frozen=True)
class MagnitudeStats:
    """Statistics of one Δv magnitude (a burn's ‖Δv‖ or the total), length unit/s.

    Attributes
    ----------
    name : str
    nominal : float
        The norm of the mean Δv (of the total: the sum of those).
    mean, mean_error : float
        E‖Δv‖ and a bound on its numerical error.
    std, std_error : float or None
        Standard deviation and its numerical error (None for the total: not computed).
    levels : tuple of float
        Percentile levels, %.
    quantiles, errors : tuple of float
        The percentiles and bounds on |estimate − exact percentile| (for the
        total: half the bracket width plus the numerical errors).
    lower, upper : tuple of float
        Guaranteed brackets of each percentile (for a burn: quantile ∓ error).
    exact : bool
        True for a burn (exact distribution), False for the total (bracket).
    """

    name: str
    nominal: float
    mean: float
    mean_error: float
    std: float | None
    std_error: float | None
    levels: tuple[float, ...]
    quantiles: tuple[float, ...]
    errors: tuple[float, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    exact: bool

    def quantile(self, level: float) -> float:
        """The percentile at ``level`` (one of :attr:`levels`).

        Parameters
        ----------
        level : float
            A percentile level, %, one of :attr:`levels`.

        Returns
        -------
        value : float
            The magnitude's percentile at that level, length unit/s.

        Raises
        ------
        ValueError
            ``level`` is not among :attr:`levels`.
        """
        return self.quantiles[self.levels.index(level)]

    def to_dict(self) -> dict[str, Any]:
        """The statistics as JSON-ready values (``docs/json.md``).

        Returns
        -------
        data : dict
            ``nominal``, ``mean``, ``mean_error``, ``std`` and ``std_error`` (length unit/s), ``exact``, and
            ``percentiles``: per level its ``level`` (%), ``value``, ``error``, ``lower`` and ``upper``.
        """
        return {
            "nominal": self.nominal, "mean": self.mean, "mean_error": self.mean_error, "std": self.std,
            "std_error": self.std_error, "exact": self.exact,
            "percentiles": [{"level": lv, "value": q, "error": e, "lower": lo, "upper": hi}
                            for lv, q, e, lo, hi in zip(self.levels, self.quantiles, self.errors, self.lower,
                                                        self.upper)],
        }


def burn_magnitudes(name: str, mean, cov, levels=LEVELS) -> tuple[MagnitudeStats, NormDistribution]:
    """The exact statistics of ‖x‖ for x ~ N(mean, cov) (3-vector of a burn).

    Parameters
    ----------
    name : str
    mean : array_like (3,)
    cov : array_like (3, 3)
    levels : sequence of float
        Percentile levels, %.

    Returns
    -------
    stats : MagnitudeStats
    dist : NormDistribution
        For densities (figures) and further quantiles.
    """
    d = NormDistribution.of(mean, cov)
    m, em = d.mean()
    sd, esd = d.std()
    q, e = d.quantile(np.asarray(levels) / 100.0)
    return MagnitudeStats(
        name=name, nominal=float(np.linalg.norm(mean)), mean=m, mean_error=em, std=sd, std_error=esd,
        levels=tuple(float(v) for v in levels), quantiles=tuple(float(v) for v in q),
        errors=tuple(float(v) for v in e), lower=tuple(float(a - b) for a, b in zip(q, e)),
        upper=tuple(float(a + b) for a, b in zip(q, e)), exact=True,
    ), d


def _lower_bound(V: np.ndarray, P: np.ndarray, u0: np.ndarray, z: float, K: int, iters: int = 100) -> float:
    """max over unit u_k of Σ u_kᵀ v̄_k + z σ_Y(u) by the ascent of the module docstring (from u0)."""

    def value(u):
        return float(V @ u) + z * math.sqrt(max(float(u @ P @ u), 0.0))

    u = u0
    best = value(u)
    if z <= 0:
        return best
    for _ in range(iters):
        s = math.sqrt(max(float(u @ P @ u), 0.0))
        g = (V + (z * (P @ u) / s if s > 0 else 0.0)).reshape(K, 3)
        n = np.linalg.norm(g, axis=1)
        u_new = np.where(n[:, None] > 0, g / np.where(n > 0, n, 1.0)[:, None], 0.0).reshape(-1)
        f = value(u_new)
        if f <= best * (1 + 1e-13):
            break
        u, best = u_new, f
    return best


def total_magnitude(means, joint_cov, burns: list[MagnitudeStats], levels=LEVELS) -> MagnitudeStats:
    """Bracketed percentiles and the exact mean of T = Σ_k ‖Δv_k‖ (module docstring).

    Parameters
    ----------
    means : ndarray (K, 3)
        Nominal Δv vectors.
    joint_cov : ndarray (3K, 3K)
        Covariance of the stacked Δv vectors.
    burns : list of MagnitudeStats
        Each burn's statistics at ``levels`` (the weights a_k of the upper bound).
    levels : sequence of float

    Returns
    -------
    MagnitudeStats
        ``exact=False``, ``std=None``.
    """
    V = np.asarray(means, dtype=float)
    P = np.asarray(joint_cov, dtype=float)
    K = V.shape[0]
    norms = np.linalg.norm(V, axis=1)
    u = np.where(norms[:, None] > 0, V / np.where(norms > 0, norms, 1.0)[:, None], 0.0).reshape(-1)
    muY = float(norms.sum())
    Vf = V.reshape(-1)
    lows, ups, errs, mids = [], [], [], []
    for j, lv in enumerate(levels):
        p = lv / 100.0
        lo = _lower_bound(Vf, P, u, NormalDist().inv_cdf(p), K)
        a = np.array([b.quantiles[j] for b in burns])
        live = a > 0  # a burn whose magnitude is 0 at this level adds nothing to T there
        if not np.any(live):
            hi, ehi = 0.0, 0.0
        else:
            idx = np.concatenate([np.arange(3 * k, 3 * k + 3) for k in range(K) if live[k]])
            w = np.repeat(1.0 / np.sqrt(a[live]), 3)
            d = NormDistribution.of(V.reshape(-1)[idx] * w, P[np.ix_(idx, idx)] * np.outer(w, w))
            qn, en = d.quantile([p])
            s = math.sqrt(float(a[live].sum()))
            hi, ehi = s * float(qn[0]), s * float(en[0])
        hi_b = hi + ehi
        lows.append(lo)
        ups.append(max(hi_b, lo))
        mids.append(0.5 * (lo + max(hi_b, lo)))
        errs.append(0.5 * (max(hi_b, lo) - lo))
    mean = float(sum(b.mean for b in burns))
    mean_err = float(sum(b.mean_error for b in burns))
    return MagnitudeStats(
        name="total", nominal=muY, mean=mean, mean_error=mean_err, std=None, std_error=None,
        levels=tuple(float(v) for v in levels), quantiles=tuple(mids), errors=tuple(errs), lower=tuple(lows),
        upper=tuple(ups), exact=False,
    )
