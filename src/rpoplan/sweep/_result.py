"""The result of a sweep: Δv statistics per burn and in total, failures, provenance.

``SweepResult.to_dict()`` (``rpoplan sweep --json``) is strict JSON
(``json.dumps(..., allow_nan=False)`` accepts it): a statistic that is not
defined — any statistic when no sample succeeded, ``std`` with fewer than two
— is ``null``, never NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._errors import RpoplanError

from .._format import json_safe

__all__ = ["APPROACH_PERCENTILES", "ApproachStats", "DvStats", "Failure", "SweepError", "SweepResult", "SweepWarning",
           "json_safe", "values_hist"]

#: Percentiles of the closest approach reported (the low tail is the risk).
APPROACH_PERCENTILES = (0.1, 1.0, 5.0, 50.0)


class SweepError(RpoplanError, RuntimeError):
    """A sweep that cannot give a trustworthy answer.

    Attributes
    ----------
    reason : str
        ``"time limit"``, ``"memory"``, ``"disk"`` (refused up front or
        stopped), ``"failures"`` (too many failed samples, or all of them),
        ``"worker failed"`` (a worker process died or a chunk raised).
    result : SweepResult or None
        The statistics of the samples done before the sweep stopped (None when
        it was refused before any); ``result.saved`` names the file holding
        them (``….partial.npz`` unless the sweep ran to its end).
    """

    def __init__(self, message: str, *, reason: str, result: SweepResult | None = None):
        super().__init__(message)
        self.reason = reason
        self.result = result


class SweepWarning(UserWarning):
    """Something the statistics do not show by themselves: failed samples, a fallback, a failed pilot solve."""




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
        """The statistics as JSON-ready values.

        Returns
        -------
        data : dict
            ``count``, ``mean``, ``std``, ``min``, ``max``, ``p50``, ``p95``, ``p99`` and ``percentile_error``
            (length unit/s).
        """
        # An undefined statistic (NaN: no successful sample, std of one) becomes null.
        return json_safe(dict(self.__dict__))


@dataclass(frozen=True, eq=False)
class ApproachStats:
    """The closest approach to the target over a sweep's samples (``sweep(..., closest_approach=True)``).

    Each sample's value is the minimum range over the trajectory it flies, proven on the continuous
    trajectory (:mod:`rpoplan.sweep._approach`, docs/safety.md); the statistics are over the successful
    samples whose states stay finite.

    Attributes
    ----------
    count : int
        Samples with a closest approach.
    min, mean, max : float
        Length unit (NaN without samples).
    p0_1, p1, p5, p50 : float
        Percentiles 0.1, 1, 5 and 50 (numpy's linear interpolation, every sample kept), length unit.
    time : float
        Epoch of the overall minimum, s.
    sample : int or None
        Index of the sample that comes closest.
    bound : float
        The smallest proven lower bound over the samples (length unit): no sample's range falls below it,
        if every sample is proven.
    n_unproven : int
        Samples whose proof did not close within its budget (their range is an upper bound of their minimum;
        ``unproven`` lists the first 1000); a sample whose states overflowed counts here too.
    unproven : tuple of int
    length_unit : str
    ranges, times : ndarray (n_done,)
        Every sample's minimum range and its epoch (NaN for a failed sample).
    proven : ndarray of bool (n_done,)
    arcs : ndarray (A, 2)
        The coast arcs (start, end epochs, s) of the schedule; ``save=`` holds each one's minimum per sample.
    """

    count: int
    min: float
    mean: float
    max: float
    p0_1: float
    p1: float
    p5: float
    p50: float
    time: float
    sample: int | None
    bound: float
    n_unproven: int
    unproven: tuple[int, ...]
    length_unit: str
    ranges: np.ndarray = field(repr=False)
    times: np.ndarray = field(repr=False)
    proven: np.ndarray = field(repr=False)
    arcs: np.ndarray = field(repr=False)

    @classmethod
    def of(cls, values: np.ndarray, arcs, n_unproven: int, unproven, length_unit: str) -> ApproachStats:
        """The statistics of per-sample values (4, n): range, epoch, bound, 1.0 where proven (NaN: failed).

        Parameters
        ----------
        values : ndarray, shape (4, n)
            Per sample: minimum range (length unit), its epoch (s), the proven lower bound (length unit), and 1.0
            where the bound is proven; NaN for a failed sample.
        arcs : array_like, shape (A, 2)
            The schedule's coast arcs (start, end), s.
        n_unproven : int
            Samples whose proof did not close.
        unproven : sequence of int
            Their indices (the first ones).
        length_unit : str
            The scenario's length unit.

        Returns
        -------
        stats : ApproachStats
            Count, min, mean, max and percentiles of the successful samples' ranges (length unit), the epoch and
            index of the lowest, the lowest bound, and the per-sample arrays.
        """
        rng, tim, low, prv = values
        ok = np.isfinite(rng)
        r = rng[ok]
        if r.size:
            k = int(np.flatnonzero(ok)[int(np.argmin(r))])  # the first sample of the lowest range
            pct = np.percentile(r, APPROACH_PERCENTILES)
            stats = {"min": float(r.min()), "mean": float(r.mean()), "max": float(r.max()), "time": float(tim[k]),
                     "sample": k, "bound": float(np.min(low[ok]))}
        else:
            pct = np.full(len(APPROACH_PERCENTILES), np.nan)
            stats = {"min": math.nan, "mean": math.nan, "max": math.nan, "time": math.nan, "sample": None,
                     "bound": math.nan}
        return cls(count=int(r.size), p0_1=float(pct[0]), p1=float(pct[1]), p5=float(pct[2]), p50=float(pct[3]),
                   n_unproven=int(n_unproven), unproven=tuple(unproven), length_unit=length_unit,
                   ranges=rng.copy(), times=tim.copy(), proven=prv == 1.0, arcs=np.asarray(arcs, dtype=float),
                   **stats)

    def histogram(self, bins: int = 60) -> tuple[np.ndarray, np.ndarray]:
        """(edges, counts) of the samples' ranges for drawing, about ``bins`` bins.

        Parameters
        ----------
        bins : int
            About this many bins.

        Returns
        -------
        edges : ndarray
            Bin edges, length unit.
        counts : ndarray
            Samples per bin (one fewer entries than ``edges``).
        """
        return values_hist(self.ranges[np.isfinite(self.ranges)], bins)

    @property
    def all_proven(self) -> bool:
        """Every sample's minimum is proven (``bound`` is then a lower bound of every range)."""
        return self.n_unproven == 0

    def to_dict(self) -> dict[str, Any]:
        """The ``closest_approach`` entry of ``rpoplan sweep --json``.

        Returns
        -------
        data : dict
            ``count``, ``min``, ``mean``, ``max``, the percentiles ``p0_1``, ``p1``, ``p5``, ``p50`` and the lowest
            ``bound`` (length unit), ``time`` (s) and ``sample`` of the minimum, ``proven``, ``unproven`` with
            ``unproven_samples``, and the number of ``arcs``; undefined figures are null.
        """
        return json_safe({
            "count": self.count, "min": self.min, "mean": self.mean, "max": self.max, "p0_1": self.p0_1,
            "p1": self.p1, "p5": self.p5, "p50": self.p50, "time": self.time, "sample": self.sample,
            "bound": self.bound, "proven": self.all_proven, "unproven": self.n_unproven,
            "unproven_samples": list(self.unproven), "arcs": len(self.arcs),
        })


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


@dataclass(frozen=True, eq=False)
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
        Samples processed (all of them unless the sweep stopped early; then
        the first ``n_done``, indices ``0 … n_done − 1``).
    n_failed : int
        Processed samples that failed; ``failures`` lists the first of them.
        The statistics are of the other ``n_ok`` samples only.
    n_inaccurate : int
        Convex samples solved with an accuracy warning (counted as successes).
    interrupted : bool
        True when the sweep stopped before its last sample (``stop_reason`` says why).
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
        File every sample was written to: the ``save`` path when the sweep
        ran to its end, else its partial name (``out.partial.npz``; the
        ``save`` path is then left as it was).
    values : ndarray (n_burns + 1, n_ok) or None
        Every successful sample's per-burn ‖Δv‖ and total (rows in
        ``burn_names + ("total",)`` order), when percentiles are exact.
    histogram : (lo, width, counts) or None
        The sketch (percentile_method ``"histogram"``): per column the first
        bin edge, bin width and counts with under/overflow bins.
    stop_reason : str or None
        None when every sample was processed; else ``"SIGINT"`` (Ctrl-C, or a
        KeyboardInterrupt from ``progress``), ``"SIGTERM"``, ``"SIGHUP"``,
        ``"time limit"``, ``"failures"`` (more failures than
        ``max_failure_rate`` allows) or ``"worker failed"``.
    time_limit, max_failure_rate : float
        The budgets the sweep ran under (see :mod:`rpoplan.sweep._budget`).
    pilot_failure : str or None
        Why the convex pilot solve at the nominal state failed, if it did
        (the samples were still run: a dispersed state may be feasible).
    n_fallback : int
        Convex samples the direct Clarabel re-solve declined and the cold full
        DPP path solved instead (same optimum to the solvers' tolerance, not
        the same bits as the direct path).
    resolve_path : str or None
        Convex re-solve path: ``"direct"`` (Clarabel on prebuilt data) or
        ``"full"`` (cold DPP path); None for the exact method.
    warnings : tuple of str
        Every warning the sweep issued (also raised as :class:`SweepWarning`).
    output_moments : CoMoments or None
        Guided sweeps with ``output_moments=True``: count, mean and co-moments
        of the outputs named by ``output_labels`` (executed Δv components of
        every burn, achieved constraint values, the state after the last burn).
    output_labels : tuple of str
    closest_approach : ApproachStats or None
        With ``closest_approach=True``: every sample's minimum range to the target and its statistics.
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
    stop_reason: str | None = None
    time_limit: float | None = None
    max_failure_rate: float | None = None
    pilot_failure: str | None = None
    n_fallback: int = 0
    resolve_path: str | None = None
    warnings: tuple[str, ...] = ()
    output_moments: Any = field(default=None, repr=False)
    output_labels: tuple[str, ...] = ()
    closest_approach: ApproachStats | None = field(default=None, repr=False)

    def __repr__(self) -> str:
        t = self.stats["total"]
        u = f"{self.length_unit}/s"
        state = "complete" if self.complete else f"stopped ({self.stop_reason})"
        return (f"<SweepResult {self.scenario_name!r}: {self.method}, {self.n_done} of {self.n_requested} samples"
                f" ({self.n_failed} failed), total Δv mean {t.mean:.4g} p99 {t.p99:.4g} {u}, {state}>")

    def to_dataframe(self):
        """The statistics as a pandas DataFrame: one row per burn and ``total``; count, mean, std, p50, p95, p99,
        max (length unit / s).  Needs pandas.

        Returns
        -------
        frame : pandas.DataFrame
            Indexed by burn name and ``total``; ``attrs["length_unit"]`` names the unit.
        """
        from ..plans._text import require_pandas

        pd = require_pandas()
        rows = [*self.burn_names, "total"]
        cols = ("count", "mean", "std", "p50", "p95", "p99", "max")
        df = pd.DataFrame([[getattr(self.stats[r], c) for c in cols] for r in rows], columns=list(cols),
                          index=pd.Index(rows, name="burn"))
        df.attrs["length_unit"] = self.length_unit
        return df

    @property
    def n_ok(self) -> int:
        return self.n_done - self.n_failed

    @property
    def complete(self) -> bool:
        """Every requested sample was processed."""
        return self.n_done == self.n_requested and self.stop_reason is None

    @property
    def failure_rate(self) -> float:
        """``n_failed / n_done`` (NaN before any sample)."""
        return self.n_failed / self.n_done if self.n_done else float("nan")

    @property
    def total(self) -> DvStats:
        """Statistics of the total Δv."""
        return self.stats["total"]

    @property
    def samples_per_second(self) -> float:
        return self.n_done / self.elapsed if self.elapsed > 0 else float("nan")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (the schema of ``rpoplan sweep --json``); strict JSON (module docstring).

        Returns
        -------
        data : dict
            The run's settings and progress (samples, failures, seed, dispersion, back-end, timing in s), the
            ``burns`` and ``total`` Δv statistics (length unit/s), the ``failures``, the ``saved`` file and the
            ``closest_approach``; undefined figures are null.
        """
        return json_safe({
            "name": self.scenario_name,
            "method": self.method,
            "length_unit": self.length_unit,
            "samples": self.n_requested,
            "done": self.n_done,
            "failed": self.n_failed,
            "failure_rate": self.failure_rate,
            "inaccurate": self.n_inaccurate,
            "complete": self.complete,
            "interrupted": self.interrupted,
            "stop_reason": self.stop_reason,
            "seed": self.seed,
            "dispersion": self.dispersion.to_dict(),
            "percentile_method": self.percentile_method,
            "backend": self.backend,
            "workers": self.workers,
            "chunk_size": self.chunk_size,
            "elapsed": self.elapsed,
            "samples_per_second": self.samples_per_second,
            "time_limit": self.time_limit,
            "max_failure_rate": self.max_failure_rate,
            "resolve_path": self.resolve_path,
            "pilot_failure": self.pilot_failure,
            "fallbacks": self.n_fallback,
            "warnings": list(self.warnings),
            "burns": {name: self.stats[name].to_dict() for name in self.burn_names},
            "total": self.stats["total"].to_dict(),
            "failures": [{"index": f.index, "status": f.status, "reason": f.reason} for f in self.failures],
            "saved": self.saved,
            "closest_approach": None if self.closest_approach is None else self.closest_approach.to_dict(),
        })

    def histogram_of(self, name: str, bins: int = 60) -> tuple[np.ndarray, np.ndarray]:
        """(edges, counts) of ``name`` (a burn or ``"total"``) for drawing.

        From the kept samples when they fit (exact percentiles), otherwise the
        fixed-bin sketch rebinned to about ``bins`` bins (under/overflow dropped).

        Parameters
        ----------
        name : str
            A burn's name or ``"total"``.
        bins : int
            About this many bins.

        Returns
        -------
        edges : ndarray
            Bin edges, length unit/s.
        counts : ndarray
            Samples per bin (one fewer entries than ``edges``).
        """
        names = [*self.burn_names, "total"]
        return _column_hist(self, names.index(name), bins)

    def plot(self, path=None, **kwargs):
        """Histograms of the total and per-burn Δv (see :func:`rpoplan.plotting.plot_sweep`).

        Raises OutputPathError for a name that cannot be written, before drawing.

        Parameters
        ----------
        path : str or path-like, optional
            File to save the figure to.
        **kwargs
            Passed to :func:`rpoplan.plotting.plot_sweep`.

        Returns
        -------
        fig : matplotlib.figure.Figure
            The histograms' figure (the ``fig`` passed in ``kwargs`` when given).
        """
        from .._outputs import check_output_path
        from ..plotting import FIGURE_FORMATS, plot_sweep

        if path is not None:
            check_output_path(path, FIGURE_FORMATS, "a figure")
        return plot_sweep(self, path, **kwargs)


def values_hist(v: np.ndarray, bins: int) -> tuple[np.ndarray, np.ndarray]:
    """(edges, counts) of kept sample values (finite), about ``bins`` bins."""
    if v.size == 0:
        return np.array([0.0, 1.0]), np.zeros(1)
    lo_v, hi_v = float(v.min()), float(v.max())
    # np.histogram cannot cut a spread narrower than bins × the values' resolution into
    # finite bins (two samples whose Δv differ in the last digits): one bin around them.
    if not hi_v - lo_v > 4 * bins * np.spacing(max(abs(lo_v), abs(hi_v))):
        half = max(abs(hi_v) * 1e-9, np.finfo(float).tiny)
        counts, edges = np.histogram(v, bins=1, range=(lo_v - half, hi_v + half))
        return edges, counts
    counts, edges = np.histogram(v, bins=bins)
    return edges, counts


def _column_hist(result, j: int, bins: int):
    """(edges, counts) of column j: from the kept samples, or the sketch rebinned to ~``bins`` bins."""
    if result.values is not None:
        return values_hist(result.values[j], bins)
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
