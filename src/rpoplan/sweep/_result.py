"""The result of a sweep: Δv statistics per burn and in total, failures, provenance."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["DvStats", "Failure", "SweepResult"]


@dataclass(frozen=True)
class DvStats:
    """Statistics of one Δv column (a burn's ‖Δv_k‖₂ or the total Σ_k ‖Δv_k‖₂) over the successful samples.

    Attributes
    ----------
    count : int
    mean, std, min, max : float
        ``std`` is the sample standard deviation (ddof = 1).
    p50, p95, p99 : float
        Percentiles (see ``SweepResult.percentile_method``).
    percentile_error : float
        Bound on |estimate − exact| of the percentiles: 0 when exact, the
        histogram bin width (or the overflow bound) for the sketch.
    """

    count: int
    mean: float
    std: float
    min: float
    max: float
    p50: float
    p95: float
    p99: float
    percentile_error: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        # NaN (no successful sample) becomes null: strict JSON has no NaN.
        return {k: (int(v) if k == "count" else (float(v) if math.isfinite(v) else None))
                for k, v in self.__dict__.items()}


@dataclass(frozen=True)
class Failure:
    """A sample whose targeting failed: its index in the sweep, why, and the status.

    ``status`` is ``"non-finite"`` for the exact method (a Δv overflowed) and
    the back-end's status (``"infeasible"``, ``"solver_error"``, …) for the
    convex methods.
    """

    index: int
    reason: str
    status: str | None = None


@dataclass(frozen=True)
class SweepResult:
    """Monte Carlo Δv budget of a burn plan over dispersed initial states.

    Attributes
    ----------
    scenario_name, method, length_unit : str
    burn_names : tuple of str
    stats : dict str → DvStats
        One entry per burn name and ``"total"``; speeds in ``length_unit``/s.
    n_requested : int
        Samples asked for.
    n_done : int
        Samples processed (all of them unless interrupted; then the first
        ``n_done``, indices ``0 … n_done − 1``).
    n_failed : int
        Processed samples that failed; ``failures`` lists the first of them.
    n_inaccurate : int
        Convex samples solved with an accuracy warning (counted as successes).
    interrupted : bool
        True when the sweep was stopped (Ctrl-C) before the end.
    seed : int
    dispersion : Dispersion
    percentile_method : str
        ``"exact"`` or ``"histogram"`` (see :mod:`rpoplan.sweep._stats`).
    backend : str
        ``"serial"``, ``"processes"`` or ``"dask"``.
    workers : int
    chunk_size : int
    elapsed : float
        Wall time of the sweep, s.
    saved : str or None
        File every sample was written to.
    values : ndarray (n_burns + 1, n_ok) or None
        Every successful sample's per-burn ‖Δv‖ and total (rows in
        ``burn_names + ("total",)`` order), when percentiles are exact.
    histogram : (lo, width, counts) or None
        The sketch (percentile_method ``"histogram"``): per column the first
        bin edge, bin width and counts with under/overflow bins.
    """

    scenario_name: str
    method: str
    length_unit: str
    burn_names: tuple[str, ...]
    stats: dict[str, DvStats]
    n_requested: int
    n_done: int
    n_failed: int
    n_inaccurate: int
    interrupted: bool
    seed: int
    dispersion: Any
    percentile_method: str
    backend: str
    workers: int
    chunk_size: int
    elapsed: float
    failures: tuple[Failure, ...] = ()
    saved: str | None = None
    values: np.ndarray | None = field(default=None, repr=False)
    histogram: tuple | None = field(default=None, repr=False)

    @property
    def n_ok(self) -> int:
        return self.n_done - self.n_failed

    @property
    def total(self) -> DvStats:
        """Statistics of the total Δv."""
        return self.stats["total"]

    @property
    def samples_per_second(self) -> float:
        return self.n_done / self.elapsed if self.elapsed > 0 else float("nan")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (the schema of ``rpoplan sweep --json``)."""
        return {
            "name": self.scenario_name,
            "method": self.method,
            "length_unit": self.length_unit,
            "samples": self.n_requested,
            "done": self.n_done,
            "failed": self.n_failed,
            "inaccurate": self.n_inaccurate,
            "interrupted": self.interrupted,
            "seed": self.seed,
            "dispersion": self.dispersion.to_dict(),
            "percentile_method": self.percentile_method,
            "backend": self.backend,
            "workers": self.workers,
            "chunk_size": self.chunk_size,
            "elapsed": self.elapsed,
            "samples_per_second": self.samples_per_second,
            "burns": {name: self.stats[name].to_dict() for name in self.burn_names},
            "total": self.stats["total"].to_dict(),
            "failures": [{"index": f.index, "status": f.status, "reason": f.reason} for f in self.failures],
            "saved": self.saved,
        }

    def histogram_of(self, name: str, bins: int = 60) -> tuple[np.ndarray, np.ndarray]:
        """(edges, counts) of ``name`` (a burn or ``"total"``) for drawing.

        From the kept samples when they fit (exact percentiles), otherwise the
        fixed-bin sketch rebinned to about ``bins`` bins (under/overflow dropped).
        """
        names = [*self.burn_names, "total"]
        return _column_hist(self, names.index(name), bins)

    def plot(self, path=None, **kwargs):
        """Histograms of the total and per-burn Δv (see :func:`rpoplan.plotting.plot_sweep`)."""
        from ..plotting import plot_sweep

        return plot_sweep(self, path, **kwargs)


def _column_hist(result, j: int, bins: int):
    """(edges, counts) of column j: from the kept samples, or the sketch rebinned to ~``bins`` bins."""
    if result.values is not None:
        v = result.values[j]
        if v.size == 0:
            return np.array([0.0, 1.0]), np.zeros(1)
        counts, edges = np.histogram(v, bins=bins)
        return edges, counts
    lo, width, counts = result.histogram
    c = counts[j][1:-1]  # drop under/overflow (their samples are outside the drawn range)
    nz = np.nonzero(c)[0]
    if nz.size == 0:
        return np.array([0.0, 1.0]), np.zeros(1)
    a, b = nz[0], nz[-1] + 1
    step = max(1, math.ceil((b - a) / bins))
    b = a + math.ceil((b - a) / step) * step
    c = np.pad(c, (0, max(0, b - c.size)))[a:b].reshape(-1, step).sum(axis=1)
    edges = lo[j] + width[j] * (a + step * np.arange(c.size + 1))
    return edges, c
