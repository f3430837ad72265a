"""The sweep driver: split the samples into chunks, run them, merge the results in order.

Chunks are contiguous ranges of sample indices.  Whatever runs them (this
process, a pool of local processes, Dask workers), the driver consumes their
results in chunk order, so the Δv moments are merged block by block along
the same tree (``_stats.PairwiseMerger``) and the results are bit-identical
for a given seed and sample count, whatever the chunk size or worker count.
"""

from __future__ import annotations

import math
import pickle
import signal
import time
from collections import deque

import numpy as np

from .._errors import ScenarioError, SolverError
from .._methods import METHODS, check_method
from .._progress import make_progress
from .._validate import real_in, whole_at_least
from ..scenario import Scenario, load_scenario
from ._budget import DEFAULT_MAX_FAILURE_RATE, DEFAULT_TIME_LIMIT, check_disk, check_memory, check_time, fmt_duration
from ..scenario._dispersion import BLOCK, Dispersion, check_reach, resolve_dispersion
from ._exact_sweep import (
    MAX_FAILURES,
    ExactSpec,
    exact_block,
    magnitudes,
    run_exact_chunk,
)
from ._result import DvStats, Failure, SweepError, SweepResult, SweepWarning
from ._stop import TIME_LIMIT, Stop, StopGuard, WorkerFailure
from ._stats import (
    EXACT_PERCENTILE_LIMIT,
    PERCENTILES,
    CoMoments,
    HistogramSketch,
    PairwiseMerger,
    block_moments,
    merge_comoments,
)

__all__ = ["DEFAULT_CHUNK", "METHODS", "sweep"]


#: Default samples per chunk: 64 blocks (2²⁰) for the exact kernel, 256 convex re-solves.
DEFAULT_CHUNK = {"exact": 64 * BLOCK, "convex": 256}

#: The probe: the first chunks, run by the driver itself, doubling in size from the first
#: (exact: 1, 1, 2 blocks; convex: 4, 4, 8, 16, 32 samples) up to the total given here,
#: or until they have taken PROBE_SECONDS.  The last one's rate, past the warm-up, is the
#: time estimate; after a failed pilot solve their samples decide whether the plan can be
#: solved at all.
PROBE = {"exact": (BLOCK, 4 * BLOCK), "convex": (4, 64)}
PROBE_SECONDS = 1.0


# --------------------------------------------------------------------------- executors
class _Serial:
    """Chunks run in the driver itself, when their result is asked for."""

    backend = "serial"
    workers = 1

    def submit(self, fn, spec, lo, hi):
        return (fn, spec, lo, hi)

    def result(self, task, timeout=None):
        fn, spec, lo, hi = task
        try:
            return fn(spec, lo, hi)
        except Exception as exc:  # noqa: BLE001 - a chunk that raises is reported like a failed worker's
            raise WorkerFailure(f"the chunk of samples {lo}–{hi - 1} raised {type(exc).__name__}: {exc}") from exc

    def abort(self, futs):
        pass

    def close(self):
        pass


# --------------------------------------------------------------------------- accumulation
class _Accumulator:
    """Merges chunk results, fed in chunk order."""

    def __init__(self, ncol: int, n: int, keep_values: bool, sketch: HistogramSketch | None, n_out: int = 0,
                 approach: bool = False):
        self.merger = PairwiseMerger(ncol)
        # Every sample's closest approach (range, epoch, bound, proven), filled in place like the values.
        self.approach = np.full((4, n), np.nan) if approach else None
        self.n_unproven = 0
        self.unproven: list[int] = []
        # Guided sweeps asked for their outputs' co-moments merge them along the same tree.
        self.comerger = PairwiseMerger(n_out, merge_comoments, CoMoments.empty) if n_out else None
        self.ncol = ncol
        self.keep_values = keep_values
        self.sketch = sketch
        # Filled in place (pages are committed as they are written): no concatenation copy at the end.
        self.values = np.empty((ncol, n)) if keep_values else None
        self.failures: list[Failure] = []
        self.n_failed = 0
        self.n_inaccurate = 0
        self.n_fallback = 0
        self.fallback_reason: str | None = None
        # Convex chunks need not align with blocks: values wait here until a block is complete.
        self._buf: list[np.ndarray] = []
        self._buf_len = 0

    def add(self, chunk) -> None:
        if chunk.blocks:
            for _, m in chunk.blocks:
                self.merger.push(m)
            if self.comerger is not None:
                for _, m in chunk.comoments:
                    self.comerger.push(m)
        elif chunk.values is not None:
            self._buf.append(chunk.values)
            self._buf_len += chunk.values.shape[1]
            while self._buf_len >= BLOCK:
                self._flush(BLOCK)
        if self.keep_values and chunk.values is not None:
            self.values[:, chunk.lo : chunk.hi] = chunk.values
        if chunk.counts is not None and self.sketch is not None:
            self.sketch.add_counts(chunk.counts)
        if self.approach is not None and chunk.approach is not None:
            self.approach[:, chunk.lo : chunk.hi] = chunk.approach
            bad = np.flatnonzero(chunk.approach[3] == 0.0)  # evaluated, not proven (NaN: a failed sample)
            self.n_unproven += int(bad.size)
            self.unproven.extend(int(chunk.lo + i) for i in bad[: max(MAX_FAILURES - len(self.unproven), 0)])
        self.n_failed += chunk.n_failed
        self.n_inaccurate += chunk.n_inaccurate
        self.n_fallback += chunk.n_fallback
        if self.fallback_reason is None:
            self.fallback_reason = chunk.fallback_reason
        room = MAX_FAILURES - len(self.failures)
        self.failures.extend(Failure(i, r, st) for i, r, st in chunk.failures[: max(room, 0)])

    def _flush(self, k: int) -> None:
        buf = np.concatenate(self._buf, axis=1) if len(self._buf) > 1 else self._buf[0]
        blk, rest = buf[:, :k], buf[:, k:]
        self.merger.push(block_moments(blk[:, np.isfinite(blk).all(axis=0)]))
        self._buf = [rest] if rest.shape[1] else []
        self._buf_len = rest.shape[1]

    def finish(self):
        if self._buf_len:
            self._flush(self._buf_len)
        return self.merger.result()


# --------------------------------------------------------------------------- specs
def _exact_spec(scenario, disp, n, keep_values, keep_comps, max_condition):
    from ..exact import precompute_gains, solve_exact

    kw = {} if max_condition is None else {"max_condition": max_condition}
    # The nominal plan passes every check `rpoplan solve` makes (residual, the linear model's
    # validity, caps, path constraints): a scenario the solve refuses (a unit slip) is not swept.
    solve_exact(scenario, **kw)
    gains = precompute_gains(scenario, **kw)
    sysm = gains.system
    # dv = G (s̄0 + L z) + d = (G L) z + (G s̄0 + d)  (module docstring of _exact_sweep)
    K = np.ascontiguousarray(gains.G @ disp.factor)
    c = gains.G @ np.asarray(scenario.s0, dtype=float) + gains.d
    names = tuple(b.name for b in scenario.burns)
    spec = ExactSpec(K=K, c=c, seed=disp.effective_seed, n=n, col_burn=np.asarray(sysm.col_burn),
                     col_labels=tuple(sysm.col_labels), n_burns=len(names), keep_values=keep_values,
                     sketch=None, keep_comps=keep_comps)
    return spec, names, tuple(sysm.col_labels), None


def _convex_spec(scenario, disp, method, solver, keep_comps):
    """The convex chunks' spec, after one pilot solve at the nominal state (its failure, if any, is returned)."""
    import warnings

    from ..plans import check_plan
    from ..convex import AccuracyWarning, build_model
    from ._convex_sweep import ConvexSpec, adopt_model, direct_ok

    model = build_model(scenario, method)
    # A pilot solve at the nominal state reports a bad solver name or option
    # once, here, rather than as a failure of every sample.
    pilot = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", AccuracyWarning)
            plan = model.solve(solver)
        # As for `rpoplan solve`: a nominal plan outside the linear model's validity is not swept.
        check_plan(plan, residual_tol=None)
    except SolverError as exc:
        # A status means a numerical outcome at the nominal state (e.g. infeasible),
        # which dispersed states may not share: recorded, and the probe's samples decide
        # (_Run.check_failures).  No status means the back-end rejected the problem or
        # its options (e.g. OSQP for a cone): every sample would fail the same way.
        if exc.status is None:
            raise
        pilot = f"{type(exc).__name__}: {exc}"
    sysm = model.system
    names = tuple(b.name for b in sysm.scenario.burns)
    spec = ConvexSpec(scenario=pickle.dumps(scenario, protocol=pickle.HIGHEST_PROTOCOL), method=method, solver=solver, seed=disp.effective_seed,
                      factor=np.asarray(disp.factor), s0=np.asarray(scenario.s0, dtype=float),
                      col_burn=np.asarray(sysm.col_burn), n_burns=len(names), keep_comps=keep_comps,
                      direct=pilot is None and direct_ok(model, solver))
    adopt_model(spec, model)  # the probe runs in the driver, on this model
    return spec, names, tuple(sysm.col_labels), pilot


def _ranges(n: int, first: int, size: int):
    """Chunks ``(lo, hi)`` of ``size`` samples from ``first`` on (lazily: n may be huge)."""
    for lo in range(first, n, size):
        yield lo, min(lo + size, n)


def _align(k: int, align: int) -> int:
    return max(align, (k + align - 1) // align * align)


# --------------------------------------------------------------------------- driver
def sweep(
    scenario,
    dispersion: Dispersion | None = None,
    *,
    samples: int | None = None,
    seed: int | None = None,
    method: str = "exact",
    solver: str | None = None,
    workers: int = 1,
    dask=None,
    chunk_size: int | None = None,
    progress=False,
    save=None,
    exact_percentile_limit: int = EXACT_PERCENTILE_LIMIT,
    max_condition: float | None = None,
    time_limit: float = DEFAULT_TIME_LIMIT,
    max_failure_rate: float = DEFAULT_MAX_FAILURE_RATE,
    guidance: str | None = None,
    output_moments: bool = False,
    closest_approach: bool = False,
) -> SweepResult:
    """Run a burn plan over dispersed initial states and collect the Δv budget.

    Samples ``s0_i = s̄0 + L z_i`` (``z_i ~ N(0, I₆)``, ``L Lᵀ = C``) are
    targeted with the scenario's burns and constraints; per burn and in
    total the Δv magnitudes' mean, standard deviation, percentiles 50/95/99
    and max are reported.

    Parameters
    ----------
    scenario : Scenario or path of a TOML file
    dispersion : Dispersion, optional
        Default: the scenario's ``[dispersion]`` table.
    samples, seed : int, optional
        Override the dispersion's.  The seed defaults to 0.
    method : {"exact", "min-fuel", "min-fuel-l1", "min-energy"}
        ``exact``: precomputed gains, ``dv = (G L) z + (G s̄0 + d)``, one
        matrix product per block of samples (numpy only).  Others: a DPP
        cvxpy model built once per worker and re-solved per sample.
    solver : str, optional
        Convex back-end (default CLARABEL).
    workers : int
        Local worker processes (1: run in this process); with ``dask="local"``
        the number of Dask workers.
    dask : None, "local", scheduler address or distributed.Client
        Run the chunks on a Dask cluster (addresses: ``tcp://HOST:PORT``,
        ``tls://``, ``ws://``, ``wss://``; ``HOST:PORT`` means tcp).
    chunk_size : int, optional
        Samples per chunk (rounded up to a multiple of BLOCK for the exact
        method).  Changes memory use and parallel granularity, never the results.
    progress : bool or callable
        True: a progress bar on stderr when it is a terminal.  A callable
        gets ``(done, total)`` after each chunk (it may raise KeyboardInterrupt).
    save : str or path, optional
        Write every sample to ``.npz`` (numpy) or ``.parquet`` (pyarrow),
        replaced in one step when the sweep ends; a sweep that stops early
        writes ``<name>.partial.npz`` instead and leaves ``save`` untouched.
    exact_percentile_limit : int
        Up to this many samples the percentiles are exact (every Δv is
        kept); beyond it they come from the histogram sketch of
        :mod:`rpoplan.sweep._stats` (exact method only; convex sweeps always
        keep their samples).
    max_condition : float, optional
        Passed to :func:`rpoplan.precompute_gains` (exact method).
    time_limit : float
        Budget in seconds (default 3600): refused up front when the first
        chunk's rate says it cannot be met, stopped when reached.
    max_failure_rate : float
        Largest fraction of failed samples accepted, in [0, 1] (default
        0.01).  Up to it the sweep warns (:class:`SweepWarning`); beyond it,
        or when every sample failed, it raises.
    guidance : {"closed-loop", "open-loop"}, optional
        Overrides the dispersion's guidance mode (navigation and execution errors).
    output_moments : bool
        Fly the guided kernel (``_guided_sweep``) even without navigation or
        execution errors, and collect the mean and covariance of every
        executed Δv vector, achieved constraint value and the state after the
        last burn (``SweepResult.output_moments``; used by
        :func:`rpoplan.sweep.compare_linear`).  Exact method only.
    closest_approach : bool
        Also each sample's closest approach to the target: the minimum range over the trajectory it flies
        (with navigation and execution errors the true one), its epoch, proven on the continuous
        trajectory as :attr:`rpoplan.Plan.closest_approach` is (:mod:`rpoplan.sweep._approach`);
        statistics in ``SweepResult.closest_approach``, every sample (and each coast arc's minimum) in
        ``save``.  Every method.

    Returns
    -------
    SweepResult
        With ``interrupted=True``, ``stop_reason`` the signal's name and the
        statistics of the first ``n_done`` samples if the sweep was stopped
        by SIGINT (Ctrl-C, or a KeyboardInterrupt from ``progress``),
        SIGTERM or SIGHUP.

    Raises
    ------
    ScenarioError
        No dispersion, bad sample count, seed, workers, chunk size, method,
        time limit, failure rate, Dask address or ``closest_approach`` (not a bool).
    OutputPathError
        ``save`` cannot be written (checked before any work).
    NotSquareError, UncontrollableError, SolverError
        The scenario cannot be targeted at all (before any sample).
    SweepError
        Refused up front (time, memory or disk budget), or stopped: time
        limit reached, more failed samples than ``max_failure_rate`` allows,
        every sample failed, or a worker died.  ``.result`` holds the
        statistics of the samples done, ``.result.saved`` their file.
    """
    t_start = time.perf_counter()
    # ---- every argument and output name, before any work
    paths = None
    if save is not None:
        from ._save import check_save_path  # (zipfile, tempfile: only when saving)

        paths = check_save_path(save)
    time_limit = real_in(time_limit, "time_limit", 0.0, math.inf, lo_open=True,
                             fix=" (seconds; every sweep has a budget)")
    max_failure_rate = real_in(max_failure_rate, "max_failure_rate", 0.0, 1.0,
                                   fix=" (the fraction of failed samples accepted, e.g. 0.01)")
    if isinstance(dask, str):
        from ._dask import check_address

        check_address(dask)
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    check_method(method)
    disp = resolve_dispersion(scenario, dispersion).with_options(seed=seed, samples=samples, guidance=guidance)
    check_reach(disp, scenario)
    if disp.samples is None:
        raise ScenarioError(
            "no sample count: give samples (rpoplan sweep --samples N) or set samples in [dispersion]",
            field="samples",
        )
    n = disp.samples
    workers = whole_at_least(workers, "workers", 1)
    kind = "exact" if method == "exact" else "convex"
    guided = disp.has_errors or bool(output_moments)
    if guided and kind != "exact":
        raise ScenarioError(
            f"navigation and execution errors (and output moments) are flown with the exact method's re-targeting"
            f" only; use method 'exact' (got {method!r}), or drop [dispersion.navigation] and"
            " [dispersion.execution]", field="method")
    size = DEFAULT_CHUNK[kind] if chunk_size is None else whole_at_least(chunk_size, "chunk_size", 1)
    exact_percentile_limit = whole_at_least(exact_percentile_limit, "exact_percentile_limit", 0)
    if not isinstance(closest_approach, (bool, np.bool_)):
        raise ScenarioError(f"closest_approach must be True or False, got {closest_approach!r}",
                            field="closest_approach")
    keep_values = kind == "convex" or n <= exact_percentile_limit
    keep_comps = save is not None

    # From here on, signals stop the sweep cleanly and the time limit runs (StopGuard).
    with StopGuard(max(time_limit - (time.perf_counter() - t_start), 1e-3)) as guard:
        try:
            run = _prepare(scenario, method, disp, n, kind, solver, keep_values, keep_comps, max_condition,
                           exact_percentile_limit, paths, time_limit, max_failure_rate, t_start,
                           guided, bool(output_moments), bool(closest_approach))
        except Stop as exc:
            if kind == "convex":
                from ._convex_sweep import forget_models

                forget_models()
            if exc.reason != TIME_LIMIT:
                raise  # a signal before any sample: nothing to report (the CLI exits 128 + its number)
            raise SweepError(
                f"time limit of {fmt_duration(time_limit)} reached before the first sample, while the plan was"
                " built" + (" and solved at the nominal state" if kind == "convex" else "") + "; raise it"
                " (rpoplan sweep --time-limit SECONDS, sweep(..., time_limit=...))", reason="time limit") from None
        stop, failure, saved = run.execute(guard, dask=dask, workers=workers, size=size, chunk_size=chunk_size,
                                           progress=progress)
        late = guard.reason if stop is None else None
    if late is not None and late != TIME_LIMIT:
        # A signal that arrived while the finished file was written: delivered now, with
        # the file complete and the handlers restored (SIGTERM, SIGHUP end the process).
        signal.raise_signal(getattr(signal, late))
    return run.verdict(stop, failure, saved)


def _prepare(scenario, method, disp, n, kind, solver, keep_values, keep_comps, max_condition,
             exact_percentile_limit, paths, time_limit, max_failure_rate, t_start, guided=False,
             output_moments=False, closest_approach=False) -> _Run:
    """The plan (an error here is the command's error), the memory and disk budgets, the histogram range."""
    from dataclasses import replace

    n_out = 0
    pilot_block = exact_block
    if guided:
        from ._guided_sweep import guided_block, guided_spec, run_guided_chunk

        spec, names, labels, _plan = guided_spec(scenario, disp, n, keep_values, keep_comps, max_condition,
                                                 moments=output_moments)
        pilot = None
        fn = run_guided_chunk
        n_out = spec.n_out if output_moments else 0

        def pilot_block(sp, k):
            return guided_block(sp, k)[:2]
    elif kind == "exact":
        spec, names, labels, pilot = _exact_spec(scenario, disp, n, keep_values, keep_comps, max_condition)
        fn = run_exact_chunk
    else:
        from ._convex_sweep import run_convex_chunk

        spec, names, labels, pilot = _convex_spec(scenario, disp, method, solver, keep_comps)
        fn = run_convex_chunk
    ncol = len(names) + 1
    n_arcs = 0
    if closest_approach:
        spec = replace(spec, approach=_approach_spec(scenario, disp, spec, kind, guided, keep_comps))
        n_arcs = spec.approach.n_arcs

    # Memory and disk, before allocating.
    kept, why, fix = 0, [], ""
    if keep_values:
        kept = ncol
        if kind == "convex":
            why.append("a convex sweep keeps every sample's Δv for its exact percentiles")
        else:
            why.append(f"exact percentiles keep every sample's Δv (up to exact_percentile_limit ="
                       f" {exact_percentile_limit} samples)")
            fix = ", or lower exact_percentile_limit (the histogram sketch's memory does not grow with n)"
    if closest_approach:
        # Range, epoch, bound and verdict of every sample, and the percentiles' copy of the ranges: 2.5 columns.
        kept += 3
        why.append("the closest approach keeps every sample's range, epoch, bound and verdict")
    if kept:
        check_memory(n, kept, " and ".join(why), fix)
    if paths is not None:
        from ._save import sample_bytes

        check_disk(paths[0], n, sample_bytes(len(labels), len(names), n_arcs if closest_approach else None))

    sketch = None
    if not keep_values:
        # Pilot: block 0, which every run draws identically, fixes the histogram range.
        with np.errstate(over="ignore", invalid="ignore"):
            _, mags = pilot_block(spec, 0)
        sketch = HistogramSketch.from_pilot(mags[:, np.isfinite(mags).all(axis=0)])
        spec = replace(spec, sketch=sketch.params())

    return _Run(scenario=scenario, method=method, disp=disp, n=n, fn=fn, spec=spec, names=names, labels=labels,
                kind=kind, pilot=pilot, acc=_Accumulator(ncol, n, keep_values, sketch, n_out, closest_approach),
                paths=paths, time_limit=time_limit, max_failure_rate=max_failure_rate, t_start=t_start)


def _approach_spec(scenario, disp, spec, kind, guided, keep_arcs):
    """The closest approach's spec: the schedule whose burns are the kernel's Δv columns (module
    :mod:`._approach`)."""
    import dataclasses

    from ._approach import approach_spec

    if guided:  # executed Δv: every axis of every burn
        schedule = dataclasses.replace(
            scenario, burns=tuple(dataclasses.replace(b, components=(0, 1, 2)) for b in scenario.burns))
    elif kind == "convex":
        from ._convex_sweep import model_for

        schedule = model_for(spec).system.scenario  # grid-expanded on a burn-time grid
    else:
        schedule = scenario
    return approach_spec(scenario, schedule, disp, keep_arcs)


class _Halt(Exception):
    """The driver's own decision to stop: too many failed samples."""

    def __init__(self, message: str):
        super().__init__(message)


class _Run:
    """One sweep's driver state: chunks in order, budgets, stop handling, the sample file."""

    def __init__(self, **kw):
        self.__dict__.update(kw)
        self.done = 0
        self.writer = None
        self.ex = None
        self.pending = ()
        self.size = 0
        self.allowed_failures = math.floor(self.max_failure_rate * self.n)

    # -- one chunk's result, in order (run under StopGuard.deferred)
    def consume(self, chunk) -> None:
        self.acc.add(chunk)
        if self.writer is not None:
            try:
                _write(self.writer, chunk, self.disp, self.scenario, self.spec)
            except OSError as exc:
                raise self._write_error(exc) from exc
        self.done = chunk.hi

    def _write_error(self, exc: OSError) -> SweepError:
        return SweepError(f"writing the samples to temporary files beside {self.paths[0]} failed: {exc};"
                          " nothing was written (the previous file, if any, is untouched)", reason="disk")

    def probe(self, guard, bar) -> float:
        """Run the probe chunks (see PROBE) here; the samples per second of the last one."""
        step, total = PROBE[self.kind]
        end = min(self.n, total)
        rate, spent = math.nan, 0.0
        while self.done < end and spent < PROBE_SECONDS:
            lo = self.done
            hi = min(end, max(2 * lo, step))
            t0 = time.perf_counter()
            chunk = _Serial().result((self.fn, self.spec, lo, hi))
            dt = time.perf_counter() - t0
            spent += dt
            rate = (hi - lo) / max(dt, 1e-9)
            with guard.deferred():
                self.consume(chunk)
            guard.check()
            bar.update(self.done)
            self.check_failures(after_probe=False)
        self.check_failures(after_probe=True)
        return rate

    def check_failures(self, after_probe: bool) -> None:
        """Stop (``_Halt``) once the failures exceed the budget, or the probe failed after a failed pilot."""
        acc = self.acc
        over = acc.n_failed > self.allowed_failures
        if self.pilot is not None and acc.n_failed == self.done < self.n and (after_probe or over):
            raise _Halt(
                f"the solve at the nominal initial state failed ({self.pilot}) and so did every one of the first"
                f" {self.done} dispersed samples (first: {_first_failure(acc)}): the scenario cannot be solved as"
                " posed; fix it before sweeping it"
            )
        if over:
            raise _Halt(
                f"stopped after {self.done} of {self.n} samples: {acc.n_failed} failed, more than"
                f" max_failure_rate = {self.max_failure_rate:g} allows ({self.allowed_failures} of {self.n});"
                f" statistics without the failed samples would understate the Δv budget; first failure:"
                f" {_first_failure(acc)}; fix the scenario or its dispersion, or accept more failures"
                " (rpoplan sweep --max-failure-rate R, sweep(..., max_failure_rate=R))"
            )

    def execute(self, guard, *, dask, workers, size, chunk_size, progress):
        """Run every chunk under ``guard``; ``(stop_reason, failure message, saved file)``."""
        n = self.n
        stop = failure = None
        refused = False
        bar = make_progress(progress, n, desc=f"sweep {self.method}")
        deadline = self.t_start + self.time_limit
        try:
            if self.paths is not None:
                from ._save import open_writer

                appr = getattr(self.spec, "approach", None)
                try:
                    self.writer = open_writer(self.paths[0], self.labels, self.names,
                                              seed=self.disp.effective_seed, length_unit=self.scenario.length_unit,
                                              approach_arcs=None if appr is None else appr.grid.arcs)
                except OSError as exc:
                    raise self._write_error(exc) from exc
            # The probe runs here: its rate bounds the time needed, and a plan that fails
            # on it (after a failed pilot) stops before any worker starts.
            rate = self.probe(guard, bar)
            if self.done < n:
                self._run_rest(dask, workers, size, chunk_size, rate, bar, guard, deadline)
        except KeyboardInterrupt as exc:  # Stop: a signal or the time limit; or Ctrl-C via `progress`
            if self.done < n:
                stop = getattr(exc, "reason", "SIGINT")
            # else every sample is in: the sweep is complete, a signal is delivered after the file
        except _Halt as exc:
            stop, failure = "failures", str(exc)
        except WorkerFailure as exc:
            stop, failure = "worker failed", str(exc)
        except BaseException:
            refused = True  # refused up front (budget) or a plain error: no file is written
            raise
        finally:
            guard.hold()  # from here on a signal is recorded, never cuts the cleanup
            if refused or stop is not None:
                self._cleanup_after_stop()
            bar.close()
            if self.ex is not None:
                self.ex.close()
            if refused and self.writer is not None:
                self.writer.abort()
        return stop, failure, self._finish_file(stop)

    def _run_rest(self, dask, workers, size, chunk_size, rate, bar, guard, deadline) -> None:
        n, first = self.n, self.done
        if dask is not None:
            from ._dask import DaskExecutor

            self.ex = DaskExecutor(dask, workers)
        elif workers > 1:
            from ._pool import ProcessPool

            self.ex = ProcessPool(workers)
        else:
            self.ex = _Serial()
        ex = self.ex
        par = ex.workers
        check_time(n - first, rate, par, time.perf_counter() - self.t_start, self.time_limit, first)
        if par > 1 and chunk_size is None:
            # Small sweeps: at least ~4 chunks per worker, so every worker gets some.
            size = min(size, max(1, math.ceil(n / (4 * par))))
        size = _align(size, BLOCK if self.kind == "exact" else 1)
        self.size = min(size, n)
        pending: deque = deque()
        self.pending = pending  # cancelled by _cleanup_after_stop
        it = _ranges(n, first, size)
        window = 1 if par == 1 else 2 * par

        def fill():
            while len(pending) < window:
                nxt = next(it, None)
                if nxt is None:
                    return
                pending.append((nxt, ex.submit(self.fn, self.spec, *nxt)))

        fill()
        while pending:
            left = deadline - time.perf_counter()
            if left <= 0:
                guard.request(TIME_LIMIT)
                raise Stop(TIME_LIMIT)
            _, fut = pending[0]
            try:
                chunk = ex.result(fut, timeout=left)
            except TimeoutError:
                guard.request(TIME_LIMIT)
                raise Stop(TIME_LIMIT) from None
            with guard.deferred():
                pending.popleft()
                self.consume(chunk)
            guard.check()
            self.check_failures(after_probe=False)
            fill()
            bar.update(self.done)

    def _cleanup_after_stop(self) -> None:
        if self.ex is not None:
            self.ex.abort([f for _, f in self.pending])
        if self.kind == "convex":
            from ._convex_sweep import forget_models

            forget_models()  # a re-solve in this thread may have been cut short

    def _finish_file(self, stop) -> str | None:
        w = self.writer
        if w is None:
            return None
        self.writer = None
        if self.done == 0:
            w.abort()  # nothing to keep; the previous file stays as it was
            return None
        complete = stop is None and self.done == self.n
        dest = self.paths[0] if complete else self.paths[1]
        try:
            return str(w.finish(dest, complete=complete, n_requested=self.n, stop_reason=stop))
        except OSError as exc:
            raise SweepError(f"writing {dest} failed: {exc}; the previous file, if any, is untouched",
                             reason="disk") from exc

    def verdict(self, stop, failure, saved) -> SweepResult:
        import warnings

        acc, n, done = self.acc, self.n, self.done
        notes = []
        if self.pilot is not None:
            notes.append(f"the pilot solve at the nominal initial state failed ({self.pilot});"
                         " the dispersed samples were run anyway")
        if acc.n_failed and done and acc.n_failed < done and failure is None:
            notes.append(f"{acc.n_failed} of {done} samples failed ({100 * acc.n_failed / done:.3g} %): the statistics"
                         f" are of the other {done - acc.n_failed} only and may understate the Δv budget; first"
                         f" failure: {_first_failure(acc)}")
        if acc.n_inaccurate:
            notes.append(f"{acc.n_inaccurate} samples were solved only to reduced accuracy (optimal_inaccurate)"
                         " and are counted as successes")
        if acc.n_fallback:
            notes.append(f"{acc.n_fallback} samples were re-solved on the cold full DPP path after the direct"
                         f" Clarabel re-solve declined them (first: {acc.fallback_reason}); their Δv agree with"
                         " the direct path's to the solver's tolerance")
        moments = acc.finish()
        res = _result(self, stop, moments, time.perf_counter() - self.t_start, saved, notes)
        where = ""
        if saved is not None and not res.complete:
            where = f"; the {done} samples done were written to {saved} ({self.paths[0]} is untouched)"
        if failure is not None:
            raise SweepError(failure + where, reason=stop, result=res)
        if stop == TIME_LIMIT:
            raise SweepError(
                f"time limit of {fmt_duration(self.time_limit)} reached after {done} of {n} samples: statistics of"
                f" those only{where}; raise it (rpoplan sweep --time-limit SECONDS, sweep(..., time_limit=...)) or"
                " ask for fewer samples", reason="time limit", result=res)
        if done and acc.n_failed == done:
            raise SweepError(f"every one of the {done} samples failed, so there are no statistics; first failure:"
                             f" {_first_failure(acc)}{where}", reason="failures", result=res)
        for note in notes:
            warnings.warn(note, SweepWarning, stacklevel=3)
        return res


def _first_failure(acc) -> str:
    if not acc.failures:
        return "(none listed)"
    f = acc.failures[0]
    return f"sample #{f.index}: {f.reason}"


def _write(writer, chunk, disp, scenario, spec) -> None:
    lo, hi = chunk.lo, chunk.hi
    X = disp.sample(scenario.s0, lo, hi)
    comps = chunk.comps
    with np.errstate(over="ignore", invalid="ignore"):
        mags = magnitudes(np.ascontiguousarray(comps.T), spec.col_burn, spec.n_burns)
        ok = np.isfinite(mags).all(axis=0)
    writer.write(lo, hi, X, comps, mags, ok, chunk.approach, chunk.approach_arcs)


def _output_labels(run: _Run) -> tuple[str, ...]:
    """Labels of the guided outputs: executed Δv components, achieved constraints, the final state."""
    if run.acc.comerger is None:
        return ()
    cons = tuple(c.label for c in run.scenario.constraints)
    last = run.names[-1]
    return tuple(run.labels) + cons + tuple(f"{a} after {last}" for a in ("x", "y", "z", "xdot", "ydot", "zdot"))


def _result(run: _Run, stop, moments, elapsed, saved, notes) -> SweepResult:
    acc, done = run.acc, run.done
    cols = list(run.names) + ["total"]
    ncol = len(cols)
    if acc.keep_values:
        vals = acc.values[:, :done]
        ok = np.isfinite(vals).all(axis=0)
        if not ok.all():
            vals = vals[:, ok]
        if vals.shape[1]:
            pct = np.percentile(vals, PERCENTILES, axis=1).T
        else:
            pct = np.full((ncol, len(PERCENTILES)), np.nan)
        perr = np.zeros(ncol)
        pmethod, hist, values = "exact", None, vals
    else:
        pct, err = acc.sketch.quantiles(PERCENTILES, moments.min, moments.max)
        # fmax ignores NaN (a column without samples) without numpy's all-NaN warning.
        perr = np.fmax.reduce(err, axis=1) if err.size else np.zeros(ncol)
        pmethod = "histogram"
        hist = (acc.sketch.lo.copy(), acc.sketch.width.copy(), acc.sketch.counts)
        values = None
    std = moments.std
    empty = moments.count == 0
    stats = {}
    for j, name in enumerate(cols):
        st = DvStats(
            count=moments.count,
            mean=float("nan") if empty else float(moments.mean[j]),
            std=float(std[j]),
            min=float("nan") if empty else float(moments.min[j]),
            max=float("nan") if empty else float(moments.max[j]),
            p50=float(pct[j, 0]),
            p95=float(pct[j, 1]),
            p99=float(pct[j, 2]),
            percentile_error=float(perr[j]),
        )
        # Finite Δv whose squares or sums overflow (|Δv| ≳ 1e154): the statistic is not representable,
        # so it is undefined (NaN, null in JSON) and said so — never reported as inf.
        bad = [k for k, v in st.__dict__.items() if k != "count" and isinstance(v, float) and math.isinf(v)]
        if bad:
            from dataclasses import replace

            st = replace(st, **{k: float("nan") for k in bad})
            one = len(bad) == 1
            notes.append(f"{', '.join(bad)} of {name} overflow{'s' if one else ''} double precision (Δv up to"
                         f" {st.max:.3g} {run.scenario.length_unit}/s) and {'is' if one else 'are'} reported as"
                         " undefined")
        stats[name] = st
    appr = None
    if acc.approach is not None:
        from ._result import ApproachStats

        appr = ApproachStats.of(acc.approach[:, :done], run.spec.approach.grid.arcs, acc.n_unproven, acc.unproven,
                                run.scenario.length_unit)
        if appr.n_unproven:
            notes.append(f"the closest approach of {appr.n_unproven} of {done} samples is not proven on the continuous"
                         f" trajectory (first: sample #{appr.unproven[0]}): their range is the lowest found, an upper"
                         " bound of their minimum, and the statistics include them")
    ex = run.ex if run.ex is not None else _Serial()
    return SweepResult(
        scenario_name=run.scenario.name,
        method=run.method,
        length_unit=run.scenario.length_unit,
        burn_names=tuple(run.names),
        stats=stats,
        n_requested=run.n,
        n_done=done,
        n_failed=acc.n_failed,
        n_inaccurate=acc.n_inaccurate,
        interrupted=done < run.n,
        seed=run.disp.effective_seed,
        dispersion=run.disp,
        percentile_method=pmethod,
        backend=ex.backend,
        workers=ex.workers,
        chunk_size=run.size or done,
        elapsed=elapsed,
        failures=tuple(acc.failures),
        saved=saved,
        values=values,
        histogram=hist,
        stop_reason=stop,
        time_limit=run.time_limit,
        max_failure_rate=run.max_failure_rate,
        pilot_failure=run.pilot,
        n_fallback=acc.n_fallback,
        resolve_path=None if run.kind == "exact" else ("direct" if run.spec.direct else "full"),
        output_moments=None if acc.comerger is None else acc.comerger.result(),
        output_labels=_output_labels(run),
        warnings=tuple(notes),
        closest_approach=appr,
    )
