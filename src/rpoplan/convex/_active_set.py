"""Exact active-set re-solve of the separable norm objectives (column generation).

For the scaled min-fuel problem of :mod:`._build` without caps,
bounds or path constraints::

    (P)   minimise  v_ref Σ_k ‖y_k‖        subject to  B_s y = r,

with ``y_k`` the selected components of burn k, ``B_s`` the row-scaled B
(``B_s = diag(w) B v_ref``, unit-norm rows) and ``r = w ⊙ (s_c − A s0)``,
only a handful of the thousands of grid burns fire.  The Lagrangian
``v_ref Σ‖y_k‖ + νᵀ(B_s y − r)`` (cvxpy's and Clarabel's sign convention)
gives the dual

    (D)   maximise  −rᵀν               subject to  ‖B_{s,k}ᵀ ν‖_* ≤ v_ref  for every burn k,

with ‖·‖_* the dual norm (‖·‖₂ for Σ‖y_k‖₂, ‖·‖∞ for ‖y‖₁).  In physical
units, λ = w ⊙ ν and ``B_{s,k}ᵀ ν / v_ref = B_kᵀ λ = −p_k``: the dual
constraint is Lawden's ‖p_k‖ ≤ 1 at every allowed burn (see :mod:`._primer`).

Algorithm (:meth:`ActiveSet.solve`).  Keep a burn set S — the named burns,
the burns active in the last solution and their time neighbours — and solve
the reduced problem (P_S), i.e. (P) with ``y_k = 0`` for k ∉ S, directly with
Clarabel on prebuilt conic data (cached per S; a new r is a ``b`` update).
Its primal point is feasible for (P) and, by strong duality of (P_S), its
equality dual ν satisfies ``−rᵀν = F_S`` (its objective) and dual feasibility
for k ∈ S.  Then evaluate all burns at once, ``q_k = ‖B_{s,k}ᵀ ν‖_* / v_ref``
(one n × m matrix–vector product):

* if ``q_k ≤ 1 + tol`` for every k ∉ S, ν / q_max is feasible for (D) with
  ``q_max = max(1, max_k q_k)``, so weak duality bounds the optimum of (P)
  from below by ``F_S / q_max``: the reduced point is optimal for the full
  problem to the relative gap ``1 − 1/q_max ≤ tol`` (plus the solver's own
  gap).  This is the certificate; it is exactly the condition that the full
  problem's KKT system holds at (y, ν).
* otherwise add the most violating burns (the largest local maxima of q over
  the burn times, the primer's peaks, with their two neighbours) and repeat.
  S grows every round, so the loop ends; once S would exceed half of the
  burns the reduced problem no longer pays and the caller solves (P) in full.

The reduced solution has exact zeros outside S, so the plan check
(:func:`rpoplan.plans.make_plan` with ``zero_burns``) propagates only the
burns that fire (adding a zero velocity change is exact, so the constraint
values equal a propagation through every burn).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sps

from .._methods import NORM_KINDS
from ..plans import BurnResult

__all__ = ["ActiveSet", "ReducedSolution", "min_norm_operator", "CERT_TOL"]

#: Accepted dual infeasibility max_k q_k − 1 outside S (relative gap bound).
#: Clarabel's default gap and feasibility tolerances are 1e-8, so the duals
#: of burns inside S already scatter by ~1e-9; 1e-7 sits above that noise
#: and bounds the objective's excess over the full optimum by 1e-7 relative.
CERT_TOL = 1e-7

#: Largest share of the burns S may reach before the full problem is solved instead.
MAX_SHARE = 0.5

#: Time neighbours on each side of an active burn put in the starting set
#: (where a burn slides to when s0 changes a little).
NEIGHBOURS = 1

#: Burns added per round (peaks of q), each with its two neighbours.
ADD_PER_ROUND = 8

#: Rounds before giving up (S grows every round, so this only bounds the work).
MAX_ROUNDS = 40

#: Reduced problems cached per model (keyed by the number of components of each burn
#: in S: a new S with the same counts is a data update of a cached one).
CACHE_SIZE = 16


@dataclass(eq=False)
class _Reduced:
    """Prebuilt Clarabel problem (P_S), loaded with the burn set S."""

    burns: np.ndarray  # S, sorted burn indices
    cols: np.ndarray  # columns of S (system column indices), grouped by burn
    solver: Any  # clarabel.DefaultSolver, data A (per S) and b (per r) updated in place
    n_cone: int  # rows after the n equality rows (b = [r; 0])
    eq_rows: np.ndarray  # 0 … n − 1, the rows of b a new r updates
    seg: np.ndarray | None = None  # burn (0 … |S| − 1) of each column
    polish: tuple | None = None  # (B_s,S, B_s,S⁺) once S is reused (dropped when A is updated)
    fallback: dict | None = None  # set when B_s,S⁺ had to come from the SVD (min_norm_operator)


@dataclass(eq=False)
class ReducedSolution:
    """Outcome of :meth:`ActiveSet.solve`.

    Attributes
    ----------
    y : ndarray (m,)
        Scaled components, exact zeros outside ``cols``.
    burns : ndarray of int
        The final burn set S.
    nu : ndarray (n,)
        Equality dual of the scaled rows (cvxpy convention).
    cols : ndarray of int
        Columns of the final burn set.
    Bs : ndarray (n, len(cols))
        ``B_s[:, cols]``, the set's columns of the scaled matrix.
    pinv : ndarray
        ``B_s[:, cols]⁺`` (the polish step within the set; :func:`min_norm_operator`).
    info : dict
        ``strategy``, ``burns``, ``columns``, ``rounds``, ``certificate``
        (max_k q_k over all burns), ``certificate_outside`` (over k ∉ S),
        ``gap_bound`` (relative: ``(F_S − D) / F_S`` with F_S the reduced
        objective and ``D = −rᵀν / max(1, q_max)`` a lower bound on the full
        optimum), ``tol``, ``solver_iterations``.
    solve_time : float
        Clarabel time summed over the rounds, s.
    """

    y: np.ndarray
    burns: np.ndarray
    nu: np.ndarray
    cols: np.ndarray
    Bs: np.ndarray
    pinv: np.ndarray
    info: dict
    solve_time: float


class ActiveSet:
    """Column generation for ``min v_ref Σ‖y_k‖ s.t. B_s y = r`` (see the module docstring).

    Parameters
    ----------
    Bs : ndarray (n, m)
        Row-scaled constraint matrix.
    v_ref : float
    col_burn : ndarray of int (m,)
        Burn of each column; burns are in time order, so k ± 1 are time neighbours.
    n_burns : int
    kind : {"l2", "l1"}
    always : ndarray of bool (n_burns,)
        Burns always kept in S (the named burns).
    tol : float
        Certificate tolerance (:data:`CERT_TOL`).
    """

    def __init__(self, Bs, v_ref, col_burn, n_burns, kind, always, tol=CERT_TOL):
        if kind not in NORM_KINDS:
            raise ValueError(f"the active-set re-solve needs a separable norm objective, got {kind!r}")
        self.Bs = np.ascontiguousarray(Bs)
        self.BsT = np.ascontiguousarray(self.Bs.T)  # q = |Bsᵀ ν| in one contiguous GEMV
        self.v_ref = float(v_ref)
        self.col_burn = np.asarray(col_burn)
        self.K = int(n_burns)
        self.kind = kind
        self.always = np.asarray(always, dtype=bool)
        self.tol = float(tol)
        # Columns grouped by burn: one argsort, then per-burn slices.
        self._order = np.argsort(self.col_burn, kind="stable")
        self._counts = np.bincount(self.col_burn, minlength=self.K)
        self._starts = np.concatenate([[0], np.cumsum(self._counts)[:-1]])
        self._cache: OrderedDict[bytes, _Reduced] = OrderedDict()
        self._zero: tuple | None = None
        # No grid (every burn named): S is always every burn, the same array each time.
        self._every = np.arange(self.K) if self.always.all() else None
        self._last: tuple | None = None  # (burns, settings_key, _Reduced) of the last lookup

    # ------------------------------------------------------------------ sets
    def initial_set(self, active: np.ndarray) -> np.ndarray:
        """Named burns ∪ last active burns ∪ their two time neighbours (bool mask)."""
        s = self.always | active
        for d in range(1, NEIGHBOURS + 1):
            s[d:] |= active[:-d]
            s[:-d] |= active[d:]
        return s

    def primer_norms(self, nu: np.ndarray) -> np.ndarray:
        """``q_k = ‖B_{s,k}ᵀ ν‖_* / v_ref`` for every burn k (= ‖p_k‖ in the dual norm)."""
        g = self.BsT @ nu
        if self.kind == "l2":
            return np.sqrt(np.bincount(self.col_burn, weights=g * g, minlength=self.K)) / self.v_ref
        a = np.abs(g)[self._order]
        q = np.zeros(self.K)
        nz = self._counts > 0
        q[nz] = np.maximum.reduceat(a, self._starts[nz])
        return q / self.v_ref

    def _columns(self, burns: np.ndarray) -> np.ndarray:
        """Columns of the burns, grouped by burn in the order of ``burns``."""
        d = self._counts[burns]
        within = np.arange(d.sum()) - np.repeat(np.cumsum(d) - d, d)
        return self._order[np.repeat(self._starts[burns], d) + within]

    def zero_burns(self, scenario) -> list:
        """One immutable zero :class:`BurnResult` per burn (cached: the burns never change under resolve).

        Burns outside S have exactly zero Δv, so a plan shares these objects
        and creates BurnResults only for the burns in S.
        """
        if self._zero is None or self._zero[0] is not scenario.burns:
            z = np.zeros(3)
            z.setflags(write=False)
            self._zero = (scenario.burns, [BurnResult(name=b.name, time=b.time, dv=z, magnitude=0.0)
                                           for b in scenario.burns])
        return self._zero[1]

    # ------------------------------------------------------------------ reduced problem
    def _reduced(self, burns: np.ndarray, settings_key, make_settings) -> _Reduced:
        """The Clarabel problem (P_S) for the burn set S, with its values loaded.

        The sparsity of (P_S) depends only on the number of components of
        each burn in S (the equality block is dense), so solvers are cached
        per that signature: a new S of a known signature is a data update
        ``solver.update(A=…)`` of the values of its B_s columns, and the
        symbolic factorisation and allocations are kept (which is why
        presolve, which would forbid updates, is off for these problems).
        """
        last = self._last
        if last is not None and last[0] is burns and last[1] == settings_key and last[2].burns is burns:
            return last[2]  # the same set object as last time (no grid: every re-solve)
        d = self._counts[burns]
        key = d.tobytes() + repr(settings_key).encode()
        red = self._cache.get(key)
        if red is not None and np.array_equal(red.burns, burns):
            self._cache.move_to_end(key)
            self._last = (burns, settings_key, red)
            return red
        cols = self._columns(burns)
        n = self.Bs.shape[0]
        p = cols.size
        # Every variable column holds the n equality entries (dense: n ≈ 10)
        # over its −1 in the cone rows; rows are [equality (n); cone rows].
        colB = np.empty((p, n + 1))
        colB[:, :n] = self.BsT[cols]
        colB[:, n] = -1.0
        if self.kind == "l2":
            # x = [y_S (p), t (|S|)]: min v_ref Σ t_k, B_s,S y = r, (t_k, y_k) ∈ SOC.
            data = np.concatenate([colB.ravel(), -np.ones(burns.size)])
        else:
            # x = [y⁺, y⁻] ≥ 0: min v_ref Σ(y⁺ + y⁻), B_s,S (y⁺ − y⁻) = r.
            colBm = colB.copy()
            colBm[:, :n] *= -1.0
            data = np.concatenate([colB.ravel(), colBm.ravel()])
        if red is not None:
            self._cache.move_to_end(key)
            red.solver.update(A=data)
            red.burns, red.cols, red.polish = burns, cols, None
            red.seg = np.repeat(np.arange(burns.size), d)
            self._last = (burns, settings_key, red)
            return red
        import clarabel

        if self.kind == "l2":
            nb = burns.size
            nx = p + nb
            c = np.concatenate([np.zeros(p), np.full(nb, self.v_ref)])
            first = np.concatenate([[0], np.cumsum(d + 1)[:-1]])  # cone row of t_k
            y_rows = np.repeat(first + 1, d) + (np.arange(p) - np.repeat(np.cumsum(d) - d, d))
            idx = np.concatenate([np.column_stack([np.tile(np.arange(n), (p, 1)), n + y_rows]).ravel(), n + first])
            nnz = np.concatenate([np.full(p, n + 1), np.ones(nb, dtype=int)])
            cones = [clarabel.ZeroConeT(n)] + [clarabel.SecondOrderConeT(int(di) + 1) for di in d]
        else:
            nx = 2 * p
            c = np.full(nx, self.v_ref)
            rows_eq = np.tile(np.arange(n), (nx, 1))
            idx = np.column_stack([rows_eq, n + np.arange(nx)]).ravel()
            nnz = np.full(nx, n + 1)
            cones = [clarabel.ZeroConeT(n), clarabel.NonnegativeConeT(nx)]
        # CSC assembled directly (scipy's stacking costs more than the solve).
        indptr = np.concatenate([[0], np.cumsum(nnz)])
        A = sps.csc_matrix((data, idx, indptr), shape=(n + nx, nx))
        P = sps.csc_matrix((nx, nx))
        settings = make_settings()
        settings.presolve_enable = False  # data updates need the problem as given
        settings.input_sparse_dropzeros = False
        solver = clarabel.DefaultSolver(P, c, A, np.zeros(n + nx), cones, settings)
        red = _Reduced(burns=burns, cols=cols, solver=solver, n_cone=nx, eq_rows=np.arange(n),
                       seg=np.repeat(np.arange(burns.size), d))
        self._cache[key] = red
        self._last = (burns, settings_key, red)
        if len(self._cache) > CACHE_SIZE:
            self._cache.popitem(last=False)
        return red

    def _solve_reduced(self, red: _Reduced, r: np.ndarray):
        n = r.size
        red.solver.update(b=(red.eq_rows, r))  # partial update: the cone rows of b stay 0
        sol = red.solver.solve()
        if str(sol.status) != "Solved":
            return None, sol
        x = np.asarray(sol.x)
        p = red.cols.size
        y_s = x[:p] if self.kind == "l2" else x[:p] - x[p:]
        nu = np.asarray(sol.z)[:n]
        return (y_s, nu), sol

    def _pinv(self, red: _Reduced) -> tuple[np.ndarray, np.ndarray]:
        """``(B_s,S, B_s,S⁺)`` of the loaded set, kept until the set changes."""
        if red.polish is None:
            red.fallback = {}
            M = self.Bs[:, red.cols]
            red.polish = (M, min_norm_operator(M, record=red.fallback))
        return red.polish

    def _grow(self, inS: np.ndarray, q_out: np.ndarray) -> np.ndarray:
        """S plus the most violating burns outside it: the largest local maxima of q over the
        (time-ordered) burns above 1 + tol, one per cluster of violators, each with its two
        neighbours (where the burn slides to)."""
        viol = q_out > 1.0 + self.tol
        left = np.concatenate([[-np.inf], q_out[:-1]])
        right = np.concatenate([q_out[1:], [-np.inf]])
        peaks = viol & (q_out >= left) & (q_out >= right)
        cand = np.flatnonzero(peaks if peaks.any() else viol)
        pick = cand[np.argsort(q_out[cand])[::-1][:ADD_PER_ROUND]]
        out = inS.copy()
        for dk in (-1, 0, 1):
            out[np.clip(pick + dk, 0, self.K - 1)] = True
        return out

    # ------------------------------------------------------------------ column generation
    def solve(self, r: np.ndarray, active: np.ndarray, settings_key=(), make_settings=None):
        """Solve (P) for the scaled right-hand side ``r`` from the last active burns.

        Parameters
        ----------
        r : ndarray (n,)
            ``w ⊙ (s_c − A s0)``.
        active : ndarray of bool (n_burns,)
            Burns active in the last solution.
        settings_key : hashable
            Identifies ``make_settings()`` for the cache.
        make_settings : callable
            Returns a ``clarabel.DefaultSettings``.

        Returns
        -------
        ReducedSolution, or (None, reason) when the full problem should be solved instead.
        """
        # Every burn in the set (no grid to leave out): one direct Clarabel call on
        # the prebuilt data, which skips cvxpy's per-solve round trip.
        every = self._every
        inS = None if every is not None else self.initial_set(np.asarray(active, dtype=bool))
        if inS is not None and not inS.all() and inS.sum() > MAX_SHARE * self.K:
            return None, "the active set is not smaller than the problem"
        t_solve = 0.0
        iters = 0
        for rnd in range(1, MAX_ROUNDS + 1):
            burns = every if inS is None else np.flatnonzero(inS)
            red = self._reduced(burns, settings_key, make_settings)
            out, sol = self._solve_reduced(red, r)
            t_solve += float(sol.solve_time)
            iters += int(sol.iterations)
            if out is None:
                return None, f"reduced problem status {sol.status}"
            y_s, nu = out
            q = self.primer_norms(nu)
            q_out = None if inS is None else np.where(inS, -np.inf, q)  # nothing outside S without a grid
            if q_out is None or not (q_out > 1.0 + self.tol).any():
                y = np.zeros(self.Bs.shape[1])
                y[red.cols] = y_s
                qmax = float(q.max(initial=0.0))
                # Weak duality: ν / max(1, q_max) is feasible for (D), so the full
                # optimum is ≥ −rᵀν / max(1, q_max); F_S is attained by y.
                if self.kind == "l2":
                    F = self.v_ref * float(np.sqrt(np.bincount(red.seg, weights=y_s * y_s)).sum())
                else:
                    F = self.v_ref * float(np.abs(y_s).sum())
                D = -float(r @ nu) / max(1.0, qmax)
                info = {
                    "strategy": "direct" if burns.size == self.K else "active-set",
                    "burns": int(burns.size),
                    "columns": int(red.cols.size),
                    "rounds": rnd,
                    "certificate": qmax,
                    "certificate_outside": 0.0 if q_out is None or inS.all() else float(q_out.max(initial=0.0)),
                    "gap_bound": max(0.0, F - D) / max(abs(F), 1e-300),
                    "tol": self.tol,
                    "solver_iterations": iters,
                }
                Bsub, pinv = self._pinv(red)
                if red.fallback:
                    info.update(red.fallback)  # recorded in plan.info["resolve"]
                return ReducedSolution(y=y, burns=burns, nu=nu, cols=red.cols, Bs=Bsub, pinv=pinv, info=info, solve_time=t_solve), None
            inS = self._grow(inS, q_out)
            if inS.sum() > MAX_SHARE * self.K:
                return None, f"column generation reached {MAX_SHARE:.0%} of the burns after {rnd} rounds"
        return None, f"no certificate after {MAX_ROUNDS} rounds"


def min_norm_operator(M: np.ndarray, record: dict | None = None) -> np.ndarray:
    """M⁺ for M (n × p) of full row rank: Mᵀ (M Mᵀ)⁻¹, one small solve instead of an SVD.

    Falls back to the SVD pseudo-inverse when the Gram matrix is singular, or
    singular in all but name (M M⁺ further than 1e-8 from the identity).  For
    a full-row-rank M both are the same operator; otherwise the pseudo-inverse
    gives the least-squares polish and the plan's residual check decides.
    The fallback is written to ``record["polish_fallback"]`` when given.
    """
    n = M.shape[0]
    eye = np.eye(n)
    try:
        P = M.T @ np.linalg.solve(M @ M.T, eye)
    except np.linalg.LinAlgError:
        P = None
    if P is None or not np.abs(M @ P - eye).max() <= 1e-8:  # NaN fails too
        if record is not None:
            record["polish_fallback"] = "pinv (the reduced set's Gram matrix is singular or nearly so)"
        return np.linalg.pinv(M)
    return P
