"""Precomputed exact gains: ``dv = G s0 + d`` for batches of initial states."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..assembly import MAX_CONDITION, LinearSystem
from .._errors import ScenarioError
from ._solve import as_system, check_square
from ._threads import cpu_count, workers

__all__ = ["ExactGains", "precompute_gains"]

# Rows per block in ExactGains.solve: a 4096-row block stays in L2, which matters
# while BLAS threads each call; with BLAS held to one thread larger blocks are
# better (benchmarks/bench_core.py measures both).
_CHUNK = 4096
_CHUNK_THREADED = 32768
# Threads pay off only above this many rows each.
_ROWS_PER_THREAD = 100_000



@dataclass(frozen=True, eq=False)
class ExactGains:
    """Precomputed gains: ``dv = G · s0 + d`` for any initial state.

    B does not depend on the initial state (Dannemiller, Introduction), so
    ``G = −B⁻¹ A`` and ``d = B⁻¹ s_c`` are formed once and a batch of initial
    states costs one matrix product.

    Attributes
    ----------
    G : ndarray, shape (m, 6)
        −B⁻¹A: burn components per unit initial state (1/s on positions, 1 on velocities).
    d : ndarray, shape (m,)
        B⁻¹ s_c, length unit/s.
    system : LinearSystem
    """

    G: np.ndarray
    d: np.ndarray
    system: LinearSystem

    @classmethod
    def from_system(cls, scenario, *, max_condition: float = MAX_CONDITION) -> "ExactGains":
        """Form the gains of a square scenario or system (one LU of B, :func:`precompute_gains`).

        Parameters
        ----------
        scenario : Scenario or LinearSystem
            A square problem: as many burn components as constraint rows.
        max_condition : float
            Largest physical-scale condition number accepted.

        Returns
        -------
        gains : ExactGains
            G = −B⁻¹A and d = B⁻¹s_c (read-only) with the system they came from.
        """
        system = as_system(scenario)
        check_square(system, max_condition)
        # One LU of B for all seven right-hand sides (numpy only: keeps the CLI light).
        sol = np.linalg.solve(system.B, np.column_stack([system.A, system.s_c]))
        G = np.ascontiguousarray(-sol[:, :6])
        d = np.ascontiguousarray(sol[:, 6])
        G.setflags(write=False)
        d.setflags(write=False)
        return cls(G=G, d=d, system=system)

    def solve(self, s0, out: np.ndarray | None = None) -> np.ndarray:
        """Burn components for a batch of initial states.

        Parameters
        ----------
        s0 : array_like, shape (6,) or (n, 6)
        out : ndarray, shape (n, m), optional
            Preallocated output.

        Returns
        -------
        ndarray, shape (m,) or (n, m), ordered as ``system.col_labels``.
        """
        X = np.asarray(s0, dtype=float)
        if X.shape[-1] != 6 or X.ndim > 2:
            raise ScenarioError(f"initial states must have shape (6,) or (n, 6), got {X.shape}", field="s0")
        if X.ndim == 1:
            return self.G @ X + self.d
        n = X.shape[0]
        res = np.empty((n, self.d.size)) if out is None else out
        n_threads = min(cpu_count(), n // _ROWS_PER_THREAD)
        if n_threads <= 1:
            self._solve_range(X, res, 0, n, _CHUNK)
            return res
        # The rows are spread over one thread per core (matmul releases the GIL),
        # each with BLAS held to one thread: two levels of threads on the same
        # cores thrash, and with BLAS single-threaded 4× larger blocks pay off
        # (closer to a bare matmul: benchmarks/bench_core.py).
        pool, blas = workers()
        edges = np.linspace(0, n, n_threads + 1).astype(int)
        with blas.limit(limits=1, user_api="blas"):
            jobs = [
                pool.submit(self._solve_range, X, res, edges[k], edges[k + 1], _CHUNK_THREADED)
                for k in range(n_threads)
            ]
            for job in jobs:
                job.result()
        return res

    def _solve_range(self, X: np.ndarray, res: np.ndarray, lo: int, hi: int, chunk: int) -> None:
        # dv = s0 · Gᵀ + d block by block: each block's matmul reads s0 where it is,
        # and d is added while the block is still in cache, as one contiguous add
        # over the flattened block (a broadcast add over rows of m costs twice as
        # much; staging [s0, 1] in a buffer for one matmul with [Gᵀ; dᵀ] costs a
        # strided copy: both measured slower, benchmarks/bench_core.py).
        GT = self._GT
        m = self.d.size
        flat = res.flags.c_contiguous
        dd = np.tile(self.d, min(chunk, hi - lo)) if flat else self.d
        for i in range(lo, hi, chunk):
            k = min(chunk, hi - i)
            o = res[i : i + k]
            np.matmul(X[i : i + k], GT, out=o)
            if flat:
                v = o.reshape(-1)  # a view: the rows of a C-contiguous res are contiguous
                v += dd[: k * m]
            else:
                o += self.d

    @property
    def _GT(self) -> np.ndarray:
        """Gᵀ, shape (6, m), C-contiguous (cached)."""
        gt = self.__dict__.get("_gt")
        if gt is None:
            gt = np.ascontiguousarray(self.G.T)
            object.__setattr__(self, "_gt", gt)
        return gt

    def dv_vectors(self, s0) -> np.ndarray:
        """Per-burn Δv vectors for a batch, shape (n, n_burns, 3).

        Parameters
        ----------
        s0 : array_like, shape (6,) or (n, 6)
            LVLH initial states (length unit, length unit/s).

        Returns
        -------
        dv : ndarray, shape (n, n_burns, 3)
            Each state's LVLH Δv per burn, length unit/s (n = 1 for a single state); unselected components are 0.
        """
        comp = np.atleast_2d(self.solve(s0))
        out = np.zeros((comp.shape[0], len(self.system.scenario.burns), 3))
        out[:, self.system.col_burn, self.system.col_axis] = comp
        return out

    def total_dv(self, s0) -> np.ndarray:
        """Σ ‖Δv_k‖ per initial state, shape (n,).

        Parameters
        ----------
        s0 : array_like, shape (6,) or (n, 6)
            LVLH initial states (length unit, length unit/s).

        Returns
        -------
        total : ndarray, shape (n,)
            Σ_k ‖Δv_k‖ of each state's plan, length unit/s.
        """
        return np.linalg.norm(self.dv_vectors(s0), axis=2).sum(axis=1)


def precompute_gains(scenario, *, max_condition: float = MAX_CONDITION) -> ExactGains:
    """Shorthand for :meth:`ExactGains.from_system`.

    Parameters
    ----------
    scenario : Scenario or LinearSystem
        A square system (as many constraints as burn components).
    max_condition : float
        Largest accepted physical condition number of B (as for :func:`solve_exact`).

    Returns
    -------
    gains : ExactGains
        ``G = −B⁻¹A`` (m, 6) and ``d = B⁻¹ s_c`` (m,), so that ``dv = G s0 + d``
        in the scenario's length unit per second for any initial state.

    Raises
    ------
    ScenarioError, NotSquareError, UncontrollableError
        As for :func:`solve_exact`.
    """
    return ExactGains.from_system(scenario, max_condition=max_condition)
