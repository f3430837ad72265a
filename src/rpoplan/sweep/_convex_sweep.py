"""The convex-method sweep kernel: re-solve one DPP model per worker.

:func:`rpoplan.convex.build_model` compiles the problem once with the
initial state as a cvxpy Parameter; :meth:`ConvexModel.resolve` then changes
only that parameter and calls the back-end, without recompiling.  Each worker
process (or Dask worker thread) builds its model once and keeps it in a
thread-local cache keyed by the scenario's bytes, method and solver.
Every re-solve is a function of its initial state alone, not of the samples
solved before it on the same worker, so local, multi-process and Dask sweeps
agree bit for bit: without a burn-time grid (min-fuel, ℓ1, Clarabel) it is the
direct Clarabel path of :meth:`ConvexModel.resolve`, whose burn set is every
burn; otherwise the cold (``warm_start=False``) full DPP path
(``strategy="full"``, not the active-set path that starts from the previous
solution).  The driver decides which (``ConvexSpec.direct``: the direct path
also needs the nominal pilot solve to have succeeded), so every worker takes
the same path.  A sample the direct path declines is re-solved on the cold
full path, and counted (``ChunkResult.n_fallback``): the sweep records and
warns about it.

Scenarios pickle (their read-only mappings go as dicts), so a spec carries
the pickled scenario and workers key their model by its bytes.
"""

from __future__ import annotations

import hashlib
import pickle
import threading
import warnings
from dataclasses import dataclass

import numpy as np

from .._errors import RpoplanError, ScenarioError, SolverError
from ..scenario._dispersion import sample_range
from ._exact_sweep import MAX_FAILURES, ChunkResult, magnitudes

__all__ = ["ConvexSpec", "adopt_model", "direct_ok", "forget_models", "model_for", "run_convex_chunk"]


@dataclass(frozen=True, eq=False)
class ConvexSpec:
    """Everything a convex chunk needs.

    Attributes
    ----------
    scenario : bytes
        The pickled scenario (with its nominal ``s0``).
    method, solver : str, str or None
    seed : int
    factor : ndarray (6, 6)
        L of the dispersion.
    s0 : ndarray (6,)
        Nominal initial state s̄0.
    col_burn : ndarray (m,)
    n_burns : int
    keep_comps : bool
    direct : bool
        Re-solve on the direct Clarabel path (see the module docstring).
    approach : ApproachSpec or None
        Also each sample's closest approach (:mod:`rpoplan.sweep._approach`), one sample at a time (a
        function of the sample alone, like its re-solve).
    """

    scenario: bytes
    method: str
    solver: str | None
    seed: int
    factor: np.ndarray
    s0: np.ndarray
    col_burn: np.ndarray
    n_burns: int
    keep_comps: bool = False
    direct: bool = False
    approach: object = None

    @property
    def key(self) -> tuple:
        return (hashlib.sha1(self.scenario).hexdigest(), self.method, self.solver)


_local = threading.local()


def model_for(spec: ConvexSpec):
    """This thread's compiled model for ``spec`` (built on first use)."""
    cache = getattr(_local, "models", None)
    if cache is None:
        cache = _local.models = {}
    key = spec.key
    if key not in cache:
        from ..convex import build_model

        cache.clear()  # one model per thread is enough; a new sweep replaces it
        model = build_model(pickle.loads(spec.scenario), spec.method)
        if spec.direct:
            # The direct re-solve needs one solution to start from (its content does
            # not matter); the driver's pilot solve of the same model succeeded.
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                model.solve()
        cache[key] = model
    return cache[key]


def adopt_model(spec: ConvexSpec, model) -> None:
    """Use the driver's already-built (and pilot-solved) ``model`` for chunks run in this thread."""
    _local.models = {spec.key: model}


def forget_models() -> None:
    """Drop this thread's cached model (e.g. after a re-solve was cut short by a signal)."""
    _local.models = {}


def direct_ok(model, solver: str | None) -> bool:
    """Whether re-solves can take the direct Clarabel path, a function of s0 alone.

    Without a burn-time grid the active-set path's set is every burn whatever
    the previous sample was, so it is one direct Clarabel call on prebuilt data
    (no cvxpy round trip) and still history-free.  The other conditions are the
    active-set path's own (:func:`rpoplan.convex._resolve.active_set_blocker`,
    asked after the pilot solve: it also needs a previous solution).
    """
    from ..convex._resolve import active_set_blocker

    return model.grid is None and active_set_blocker(model, {} if solver is None else {"solver": solver}) is None


def run_convex_chunk(spec: ConvexSpec, lo: int, hi: int) -> ChunkResult:
    """Re-solve samples ``lo … hi−1``; solver failures become failed samples with their status."""
    from ..convex import AccuracyWarning

    model = model_for(spec)
    X = spec.s0 + sample_range(spec.seed, lo, hi) @ spec.factor.T
    m = model.system.shape[1]
    compsT = np.full((m, hi - lo), np.nan)
    res = ChunkResult(lo, hi)
    # warm_start=False: with it cvxpy reuses the previous solve's back-end data,
    # and a sample's Δv then depends (at ~1e-9) on which samples this worker
    # solved before — results would change with the chunking.  It costs nothing here.
    opts = {"solver_options": {"warm_start": False}}
    if spec.solver:
        opts["solver"] = spec.solver
    cold_full = dict(opts, strategy="full")
    appr = spec.approach
    if appr is not None:
        from ._approach import block_approach

        res.approach = np.full((4, hi - lo), np.nan)
        if appr.keep_arcs:
            res.approach_arcs = np.full((hi - lo, appr.n_arcs), np.nan)
    direct = spec.direct
    if direct:
        opts = {"strategy": "active-set"}  # every burn in the set: the direct path (see direct_ok)
    else:
        # On a grid the active-set re-solve starts from the previous sample's active
        # burns: history-dependent.  The full DPP re-solve is a function of s0 alone.
        opts["strategy"] = "full"
    for i, x in enumerate(X):
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", AccuracyWarning)
                try:
                    plan = model.resolve(s0=x, **opts)
                except ScenarioError as exc:
                    # The direct path declined this s0 (e.g. Clarabel "AlmostSolved" at its
                    # tight tolerance): the cold full re-solve, again a function of s0 alone.
                    if not direct:
                        raise
                    res.n_fallback += 1
                    if res.fallback_reason is None:
                        res.fallback_reason = f"sample {lo + i}: {exc}"
                    plan = model.resolve(s0=x, **cold_full)
            inaccurate = [w for w in caught if issubclass(w.category, AccuracyWarning)]
            if inaccurate:
                # Not an optimal solve: a failed sample (counted against the failure rate), not a statistic.
                res.n_inaccurate += 1
                raise SolverError(f"reduced accuracy: {inaccurate[0].message}", status="optimal_inaccurate")
            compsT[:, i] = plan.components
            if appr is not None:
                vals, arcs = block_approach(appr, x[:, None], compsT[:, i : i + 1])
                res.approach[:, i] = vals[:, 0]
                if arcs is not None:
                    res.approach_arcs[i] = arcs[0]
        except SolverError as exc:
            res.n_failed += 1
            if len(res.failures) < MAX_FAILURES:
                res.failures.append((lo + i, f"{type(exc).__name__}: {exc}", exc.status))
        except RpoplanError as exc:
            res.n_failed += 1
            if len(res.failures) < MAX_FAILURES:
                res.failures.append((lo + i, f"{type(exc).__name__}: {exc}", None))
    with np.errstate(over="ignore", invalid="ignore"):
        res.values = magnitudes(compsT, spec.col_burn, spec.n_burns)
    if spec.keep_comps:
        res.comps = compsT.T.copy()
    return res
