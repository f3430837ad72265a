"""The exact-method sweep kernel: precomputed gains, one matrix product per block.

B does not depend on the initial state (Dannemiller 2011, Introduction), so
the gains ``dv = G s0 + d`` (``G = −B⁻¹A``, ``d = B⁻¹ s_c``) are formed once.
With ``s0 = s̄0 + L z`` the dispersion folds into them::

    dv = (G L) z + (G s̄0 + d) = K z + c

so a block of standard normals z (BLOCK × 6) costs one (m × 6)·(6 × BLOCK)
product, written column-major (m × BLOCK) so that each component's row is
contiguous for the per-burn norms ‖Δv_k‖₂ = √(Σ_a dv_{k,a}²).

Imports numpy only: the exact sweep never imports cvxpy.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

import numpy as np

from ..scenario._dispersion import BLOCK, block_normals
from ._stats import HistogramSketch, block_moments

__all__ = ["MAX_FAILURES", "ChunkResult", "ExactSpec", "blocked_matmul", "magnitudes", "run_exact_chunk"]

#: Failed samples listed with their reason (all are counted).
MAX_FAILURES = 1000

# Columns per matrix product (the exact and guided kernels').  OpenBLAS does not
# thread a (m×6)·(6×2048) product; the whole block's (m×6)·(6×16384) it may, and its threads, contending
# with the sweep's own workers for the cores, make the product far slower.
# The split is fixed within a block, so it never changes a sample's result.
_SUB = 2048


@dataclass(eq=False)
class ChunkResult:
    """What one chunk of samples ``lo … hi−1`` gives back to the driver.

    Attributes
    ----------
    blocks : list of (int, Moments)
        Moments of whole random-number blocks (exact kernel); empty when the
        driver forms them from ``values`` (convex kernel).
    values : ndarray (ncol, hi − lo) or None
        Per-burn ‖Δv‖ and total per sample, NaN where the sample failed.
    counts : ndarray (ncol, NBINS + 2) or None
        Histogram-sketch counts.
    comps : ndarray (hi − lo, m) or None
        Burn components per sample (when the sweep saves every sample).
    failures : list of (int, str, str or None)
        Up to MAX_FAILURES failed samples: index, reason, status.
    n_failed, n_inaccurate : int
    n_fallback : int
        Convex samples re-solved on the cold full path after the direct path declined them.
    fallback_reason : str or None
        Why the first of them was declined.
    comoments : list of (int, CoMoments)
        Guided sweeps asked for output moments: each block's (``_guided_sweep``).
    approach : ndarray (4, hi − lo) or None
        With a closest approach: per sample its range, epoch, lower bound and 1.0 where proven
        (:func:`rpoplan.sweep._approach.block_approach`; NaN where the sample failed).
    approach_arcs : ndarray (hi − lo, A) or None
        Each coast arc's minimum range per sample (when the sweep saves every sample).
    """

    lo: int
    hi: int
    blocks: list = field(default_factory=list)
    values: np.ndarray | None = None
    counts: np.ndarray | None = None
    comps: np.ndarray | None = None
    failures: list = field(default_factory=list)
    n_failed: int = 0
    n_inaccurate: int = 0
    n_fallback: int = 0
    fallback_reason: str | None = None
    comoments: list = field(default_factory=list)
    approach: np.ndarray | None = None
    approach_arcs: np.ndarray | None = None


def magnitudes(compsT: np.ndarray, col_burn: np.ndarray, n_burns: int, out=None, tmp=None) -> np.ndarray:
    """Per-burn ‖Δv_k‖₂ and their sum, shape (n_burns + 1, n), from components (m, n).

    The total is summed burn by burn in burn order (the same order as
    :attr:`rpoplan.Plan.total_dv`).  ``out`` (n_burns + 1, n) and ``tmp``
    (n,) are optional buffers.
    """
    n = compsT.shape[1]
    out = np.empty((n_burns + 1, n)) if out is None else out
    tmp = np.empty(n) if tmp is None else tmp
    out[...] = 0.0
    for j in range(compsT.shape[0]):
        row = compsT[j]
        np.multiply(row, row, out=tmp)
        out[col_burn[j]] += tmp
    np.sqrt(out[:n_burns], out=out[:n_burns])
    for k in range(n_burns):
        out[n_burns] += out[k]
    return out


@dataclass(frozen=True, eq=False)
class ExactSpec:
    """Everything an exact chunk needs (plain arrays: cheap to send to a process or Dask worker).

    Attributes
    ----------
    K : ndarray (m, 6)
        ``G L``.
    c : ndarray (m,)
        ``G s̄0 + d``.
    seed : int
    n : int
        Samples in the whole sweep (the last block may be short).
    col_burn : ndarray (m,)
        Burn index of each component.
    col_labels : tuple of str
    n_burns : int
    keep_values : bool
        Return every sample's magnitudes (exact percentiles).
    sketch : (lo, width, nbins) or None
        Histogram-sketch parameters.
    keep_comps : bool
        Return the components (saving every sample).
    approach : ApproachSpec or None
        Also each sample's closest approach (:mod:`rpoplan.sweep._approach`).
    """

    K: np.ndarray
    c: np.ndarray
    seed: int
    n: int
    col_burn: np.ndarray
    col_labels: tuple[str, ...]
    n_burns: int
    keep_values: bool = True
    sketch: tuple | None = None
    keep_comps: bool = False
    approach: object = None


def _failure_reason(compsT: np.ndarray, mags: np.ndarray, i: int, labels, what: str = "Δv") -> str:
    bad = np.nonzero(~np.isfinite(compsT[:, i]))[0]
    if bad.size:
        j = int(bad[0])
        return f"non-finite {what} component {labels[j]} ({float(compsT[j, i])!r})"
    return f"non-finite Δv magnitude ({float(mags[-1, i])!r}: overflow in the norm)"


class _Chunk:
    """The bookkeeping of one chunk, block by block, shared by the exact and the guided sweep: failures
    (non-finite samples), each block's moments, the kept values, the histogram sketch, the kept components
    and the closest approach."""

    def __init__(self, spec, lo: int, hi: int, ncol: int, what: str = "Δv"):
        self.spec, self.what = spec, what
        self.res = ChunkResult(lo, hi)
        self.vals, self.comps, self.appr, self.arcs = [], [], [], []
        self.hist = _HistBuffer(spec.sketch, ncol) if spec.sketch is not None else None

    def add(self, k: int, compsT: np.ndarray, mags: np.ndarray, dev: np.ndarray, z: np.ndarray | None = None):
        """Record block ``k`` (``z`` its initial-state normals, for the closest approach); returns the mask
        of its finite samples, or None when all are."""
        res, spec = self.res, self.spec
        ok = np.isfinite(mags).all(axis=0)
        all_ok = bool(ok.all())
        good = mags if all_ok else mags[:, ok]
        if not all_ok:
            bad = np.nonzero(~ok)[0]
            res.n_failed += int(bad.size)
            for i in bad[: max(MAX_FAILURES - len(res.failures), 0)]:
                reason = _failure_reason(compsT, mags, int(i), spec.col_labels, self.what)
                res.failures.append((k * BLOCK + int(i), reason, "non-finite"))
        res.blocks.append((k, block_moments(good, dev=dev[:, : good.shape[1]])))
        if spec.keep_values:
            self.vals.append(mags.copy() if all_ok else np.where(ok, mags, np.nan))
        if self.hist is not None:
            self.hist.add(good)
        if spec.keep_comps:
            self.comps.append(compsT.T.copy())
        if spec.approach is not None:
            from ._approach import block_approach, initial_states

            vals, arcs = block_approach(spec.approach, initial_states(spec.approach, z), compsT,
                                        None if all_ok else ok)
            self.appr.append(vals)
            if arcs is not None:
                self.arcs.append(arcs)
        return None if all_ok else ok

    def finish(self) -> ChunkResult:
        res, spec = self.res, self.spec
        if spec.keep_values:
            res.values = np.concatenate(self.vals, axis=1)
        if self.hist is not None:
            res.counts = self.hist.finish()
        if spec.keep_comps:
            res.comps = np.concatenate(self.comps, axis=0)
        if self.appr:
            res.approach = np.concatenate(self.appr, axis=1)
            if self.arcs:
                res.approach_arcs = np.concatenate(self.arcs, axis=0)
        return res


class _Workspace:
    """Buffers reused from block to block, and from chunk to chunk in a thread.

    Dask's worker processes set ``MALLOC_TRIM_THRESHOLD_``, which freezes
    glibc's mmap threshold at 128 kB: every fresh block-sized temporary is
    then a new mapping and its page faults, several times slower per sample.
    Reused buffers avoid that everywhere.
    """

    def __init__(self, m: int, ncol: int):
        self.z = np.empty((BLOCK, 6))
        self.comps = np.empty((m, BLOCK))
        self.mags = np.empty((ncol, BLOCK))
        self.tmp = np.empty(BLOCK)
        self.dev = np.empty((ncol, BLOCK))


def blocked_matmul(M: np.ndarray, X: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``M @ X`` into ``out``, column block by column block (see _SUB); returns ``out``."""
    n = X.shape[1]
    for i in range(0, n, _SUB):
        np.matmul(M, X[:, i : i + _SUB], out=out[:, i : i + _SUB])
    return out


def exact_block(spec: ExactSpec, k: int, ws: _Workspace | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Components (m, nk) and magnitudes (n_burns + 1, nk) of block k (views into ``ws`` if given)."""
    ws = ws or _Workspace(spec.K.shape[0], spec.n_burns + 1)
    b0, b1 = k * BLOCK, min((k + 1) * BLOCK, spec.n)
    nb = b1 - b0
    z = block_normals(spec.seed, k, ws.z)[:nb]
    compsT = ws.comps[:, :nb]
    blocked_matmul(spec.K, z.T, compsT)
    compsT += spec.c[:, None]
    mags = magnitudes(compsT, spec.col_burn, spec.n_burns, out=ws.mags[:, :nb], tmp=ws.tmp[:nb])
    return compsT, mags


#: Blocks whose values are histogrammed together (the counts are integers: any grouping gives the same sums).
_HIST_GROUP = 16


_local = threading.local()


def _workspace(m: int, ncol: int) -> _Workspace:
    """This thread's workspace for (m, ncol), kept from chunk to chunk (see _Workspace)."""
    ws = getattr(_local, "ws", None)
    if ws is None or ws.comps.shape[0] != m or ws.mags.shape[0] != ncol:
        ws = _local.ws = _Workspace(m, ncol)
    return ws


def run_exact_chunk(spec: ExactSpec, lo: int, hi: int) -> ChunkResult:
    """Solve samples ``lo … hi−1`` (``lo`` a multiple of BLOCK, ``hi`` one or the sweep's end)."""
    ncol = spec.n_burns + 1
    ws = _workspace(spec.K.shape[0], ncol)
    chunk = _Chunk(spec, lo, hi, ncol)
    # A dispersion of 1e300 can overflow: such samples are reported as failed, not warned about.
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(lo // BLOCK, (hi - 1) // BLOCK + 1):
            compsT, mags = exact_block(spec, k, ws)
            chunk.add(k, compsT, mags, ws.dev, ws.z[: compsT.shape[1]])
    return chunk.finish()


class _HistBuffer:
    """Collects up to _HIST_GROUP blocks of values, then counts them in one pass."""

    def __init__(self, sketch, ncol: int):
        self.sketch = sketch
        self.buf = np.empty((ncol, _HIST_GROUP * BLOCK))
        self.fill = 0
        self.counts = None

    def add(self, v: np.ndarray) -> None:
        if self.fill + v.shape[1] > self.buf.shape[1]:
            self._count()
        self.buf[:, self.fill : self.fill + v.shape[1]] = v
        self.fill += v.shape[1]

    def _count(self) -> None:
        if self.fill:
            c = HistogramSketch.count(self.buf[:, : self.fill], *self.sketch)
            self.counts = c if self.counts is None else self.counts + c
            self.fill = 0

    def finish(self):
        self._count()
        return self.counts
