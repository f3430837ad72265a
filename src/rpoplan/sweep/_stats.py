"""Mergeable Δv statistics: moments, extremes and percentiles of a sweep.

Moments
    Each random-number block (``BLOCK`` samples, see ``_dispersion``) gives
    ``(n, mean, M2, min, max)`` per column, computed by the same code on the
    same contiguous data wherever it runs.  Blocks are merged in block order
    by the pairwise update of Chan, Golub & LeVeque (1979)::

        n = na + nb,  δ = mean_b − mean_a,
        mean = mean_a + δ nb / n,   M2 = M2a + M2b + δ² na nb / n

    along a fixed binary tree over the block indices (a binary counter), so
    the rounding error grows like O(log K) in the number of blocks K and the
    result does not depend on how blocks were grouped into chunks or workers.
    ``std = √(M2 / (n − 1))`` (sample standard deviation).

Percentiles
    *Exact* (default up to ``EXACT_PERCENTILE_LIMIT`` samples): every
    sample's Δv is kept and ``numpy.percentile`` (linear interpolation
    between order statistics) is used.

    *Histogram sketch* (beyond it): a fixed histogram of ``NBINS`` equal bins
    per column over a range fixed before the sweep from block 0 (the pilot)
    — ``[max(0, min − span/2), max + span]``, span = max − min of the pilot —
    plus an underflow and an overflow bin.  Counts are integers, so merging
    is exact and order-free.  numpy's linear percentile is
    ``x_(k) + f (x_(k+1) − x_(k))`` with ``k + f = q (n − 1)``; the sketch
    locates the bins of the order statistics x_(k) and x_(k+1) from the
    cumulative counts, places each inside its bin by its rank, and
    interpolates the same way.  Error bound (reported per column as
    ``percentile_error``): the exact value and the estimate both lie between
    the left edge of x_(k)'s bin and the right edge of x_(k+1)'s, so
    ``|error| ≤`` that width — one bin width ``w = (hi − lo) / NBINS`` when
    both are in the same bin, which is the rule for large n (in a sparse tail
    of a small sample it can be a few bins).  A percentile in the overflow
    bin is bounded by ``max − hi`` (the exact max is known).

Min and max are exact in both modes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "CoMoments",
    "EXACT_PERCENTILE_LIMIT",
    "NBINS",
    "PERCENTILES",
    "HistogramSketch",
    "Moments",
    "PairwiseMerger",
    "block_moments",
    "merge_moments",
]

#: Percentiles reported.
PERCENTILES = (50.0, 95.0, 99.0)

#: Bins per column of the histogram sketch.
NBINS = 1 << 16

#: Largest sample count whose percentiles are computed exactly (all Δv kept:
#: 8 bytes × (burns + 1) per sample, 480 MB for 10⁷ samples of 5 burns).
EXACT_PERCENTILE_LIMIT = 10_000_000


@dataclass(frozen=True, eq=False)
class Moments:
    """Count, mean, M2 = Σ (x − mean)², min and max per column (arrays of shape (ncol,))."""

    count: int
    mean: np.ndarray
    m2: np.ndarray
    min: np.ndarray
    max: np.ndarray

    @classmethod
    def empty(cls, ncol: int) -> Moments:
        z = np.zeros(ncol)
        return cls(0, z, z.copy(), np.full(ncol, np.inf), np.full(ncol, -np.inf))

    @property
    def std(self) -> np.ndarray:
        """Sample standard deviation √(M2 / (n − 1)); NaN for n < 2."""
        if self.count < 2:
            return np.full(self.mean.shape, np.nan)
        return np.sqrt(self.m2 / (self.count - 1))


def block_moments(v: np.ndarray, dev: np.ndarray | None = None) -> Moments:
    """Moments of one block, ``v`` of shape (ncol, n) with contiguous rows.

    Row sums use numpy's pairwise summation along the contiguous axis.
    ``dev`` (ncol, n) is an optional work buffer.
    """
    ncol, n = v.shape
    if n == 0:
        return Moments.empty(ncol)
    mean = np.add.reduce(v, axis=1) / n
    dev = np.empty_like(v) if dev is None else dev
    np.subtract(v, mean[:, None], out=dev)
    np.multiply(dev, dev, out=dev)
    m2 = np.add.reduce(dev, axis=1)
    return Moments(n, mean, m2, v.min(axis=1), v.max(axis=1))


def _chan(a, b, square) -> tuple:
    """Chan et al. pairwise update of two disjoint, non-empty sets' count, mean and M2.

    Parameters
    ----------
    a, b : Moments or CoMoments
    square : callable
        δ ↦ δ² per column (:class:`Moments`) or δ δᵀ (:class:`CoMoments`), δ = mean_b − mean_a.

    Returns
    -------
    n : int
    mean : ndarray
    m2 : ndarray
        ``M2a + M2b + square(δ) na nb / n``.
    """
    n = a.count + b.count
    delta = b.mean - a.mean
    return n, a.mean + delta * (b.count / n), a.m2 + b.m2 + square(delta) * (a.count * b.count / n)


def merge_moments(a: Moments, b: Moments) -> Moments:
    """Chan et al. pairwise update of two disjoint sets' moments."""
    if a.count == 0:
        return b
    if b.count == 0:
        return a
    return Moments(*_chan(a, b, lambda d: d * d), np.minimum(a.min, b.min), np.maximum(a.max, b.max))


@dataclass(frozen=True, eq=False)
class CoMoments:
    """Count, mean vector and co-moment matrix ``M2 = Σ (x − mean)(x − mean)ᵀ`` of vector outputs.

    Merged like :class:`Moments` (Chan et al., matrix form:
    ``M2 = M2a + M2b + δ δᵀ na nb / n``).  A block's M2 is one product of its
    deviations, with BLAS held to one thread so that it is the same wherever it runs.
    """

    count: int
    mean: np.ndarray
    m2: np.ndarray

    @classmethod
    def empty(cls, p: int) -> CoMoments:
        return cls(0, np.zeros(p), np.zeros((p, p)))

    @classmethod
    def of(cls, v: np.ndarray) -> CoMoments:
        """Co-moments of one block, ``v`` of shape (p, n) with contiguous rows."""
        p, n = v.shape
        if n == 0:
            return cls.empty(p)
        mean = np.add.reduce(v, axis=1) / n
        d = v - mean[:, None]
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=1, user_api="blas"):
            m2 = d @ d.T
        return cls(n, mean, 0.5 * (m2 + m2.T))

    @property
    def covariance(self) -> np.ndarray:
        """Sample covariance M2 / (n − 1); NaN for n < 2."""
        if self.count < 2:
            return np.full(self.m2.shape, np.nan)
        return self.m2 / (self.count - 1)


def merge_comoments(a: CoMoments, b: CoMoments) -> CoMoments:
    """Chan et al. pairwise update of two disjoint sets' co-moments."""
    if a.count == 0:
        return b
    if b.count == 0:
        return a
    return CoMoments(*_chan(a, b, lambda d: np.outer(d, d)))


class PairwiseMerger:
    """Merge block moments, fed in block order, along a fixed binary tree.

    Like a binary counter: a new block is level 0; two adjacent entries of
    the same level merge into one of the next level.  The tree depends only
    on the sequence of blocks, never on how they were delivered.  ``merge``
    and ``empty`` default to :class:`Moments`' (:class:`CoMoments` for vectors).
    """

    def __init__(self, ncol: int, merge=None, empty=None):
        self.ncol = ncol
        self._merge = merge_moments if merge is None else merge
        self._empty = Moments.empty if empty is None else empty
        self._stack: list[tuple[int, Moments]] = []

    def push(self, m) -> None:
        level = 0
        while self._stack and self._stack[-1][0] == level:
            _, left = self._stack.pop()
            m = self._merge(left, m)
            level += 1
        self._stack.append((level, m))

    def result(self):
        out = self._empty(self.ncol)
        for _, m in self._stack:
            out = self._merge(out, m)
        return out


class HistogramSketch:
    """Fixed equal-width histograms, one per column, with under/overflow bins.

    Parameters
    ----------
    lo, hi : ndarray, shape (ncol,)
        Range of the NBINS regular bins of each column.
    """

    def __init__(self, lo, hi, nbins: int = NBINS):
        self.lo = np.asarray(lo, dtype=float)
        hi = np.asarray(hi, dtype=float)
        self.nbins = int(nbins)
        self.width = np.where(hi > self.lo, hi - self.lo, 1.0) / self.nbins
        self.hi = self.lo + self.width * self.nbins
        self.counts = np.zeros((self.lo.size, self.nbins + 2), dtype=np.int64)

    @classmethod
    def from_pilot(cls, v: np.ndarray, nbins: int = NBINS) -> HistogramSketch:
        """Range from a pilot block ``v`` (ncol, n) of finite values (module docstring)."""
        if v.shape[1] == 0:
            return cls(np.zeros(v.shape[0]), np.ones(v.shape[0]), nbins)
        vmin, vmax = v.min(axis=1), v.max(axis=1)
        span = np.maximum(vmax - vmin, 1e-9 * np.maximum(np.abs(vmax), 1.0))
        return cls(np.maximum(vmin - 0.5 * span, 0.0), vmax + span, nbins)

    def params(self) -> tuple[np.ndarray, np.ndarray, int]:
        return self.lo, self.width, self.nbins

    @staticmethod
    def count(v: np.ndarray, lo: np.ndarray, width: np.ndarray, nbins: int) -> np.ndarray:
        """Histogram counts of ``v`` (ncol, n), shape (ncol, nbins + 2); bin 0 underflow, last overflow."""
        out = np.empty((v.shape[0], nbins + 2), dtype=np.int64)
        for c in range(v.shape[0]):
            f = np.floor((v[c] - lo[c]) / width[c])
            idx = np.clip(f, -1, nbins).astype(np.intp) + 1
            out[c] = np.bincount(idx, minlength=nbins + 2)
        return out

    def add_counts(self, counts: np.ndarray) -> None:
        self.counts += counts

    def _bin_of_rank(self, c: int, cum: np.ndarray, r: int, vmin, vmax) -> tuple[float, float, float]:
        """Estimate of the order statistic of rank r (0-based) of column c, and its bin's edges."""
        cnt = self.counts[c]
        b = int(np.searchsorted(cum, r, side="right"))  # first bin with cum > r
        before = int(cum[b - 1]) if b > 0 else 0
        if b == 0:  # underflow: between the exact min and lo
            left, right = vmin, self.lo[c]
        elif b == self.nbins + 1:  # overflow: between hi and the exact max
            left, right = self.hi[c], vmax
        else:
            left = self.lo[c] + (b - 1) * self.width[c]
            right = left + self.width[c]
        est = left + (r - before + 0.5) / cnt[b] * (right - left)
        return min(max(est, vmin), vmax), left, right

    def quantiles(self, qs, vmin: np.ndarray, vmax: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Estimated q-percentiles per column and their error bounds, both shape (ncol, len(qs)).

        numpy's linear percentile is ``x_(k) + f (x_(k+1) − x_(k))`` with
        ``k + f = q (n − 1)``; x_(k) and x_(k+1) are located in their bins and
        interpolated the same way.  The exact value lies between the left
        edge of x_(k)'s bin and the right edge of x_(k+1)'s, and so does the
        estimate: that interval's width is the bound returned (one bin width
        when both fall in the same in-range bin).
        """
        ncol = self.lo.size
        est = np.full((ncol, len(qs)), np.nan)
        err = np.full((ncol, len(qs)), np.nan)
        for c in range(ncol):
            n = int(self.counts[c].sum())
            if n == 0:
                continue
            cum = np.cumsum(self.counts[c])
            for j, q in enumerate(qs):
                r = q / 100.0 * (n - 1)
                k = int(np.floor(r))
                f = r - k
                e0, left, right = self._bin_of_rank(c, cum, k, vmin[c], vmax[c])
                if f > 0 and k + 1 < n:
                    e1, _, right = self._bin_of_rank(c, cum, k + 1, vmin[c], vmax[c])
                    e0 = e0 + f * (e1 - e0)
                est[c, j] = e0
                err[c, j] = max(right - left, 0.0)
        return est, err
