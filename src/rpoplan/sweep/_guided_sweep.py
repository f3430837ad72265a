"""The Monte Carlo kernel of a guided plan: navigation errors, Gates execution errors, re-targeting.

The same models as :mod:`rpoplan.lincov` (docs/covariance.md), flown sample by
sample in the linear model, all samples of a block at once (arrays of shape
(·, nb), one column per sample).  In deviations from the nominal plan::

    x ← Φ(t₁, t₀) L₀ z₀                                   true pre-burn state at the first burn
    for each burn k:
        u = G_k x + F_k n_k   (open loop: G₁'s rows of burn k, from burn 1)   commanded components
        c = c̄_k + S_k u                                   commanded Δv (x, y, z)
        v = ((1 + σ_p ε_p)|c| + σ_f ε_f) (cos θ ĉ + sin θ θ̂)    Gates, θ = the part of σ_θ g ⊥ ĉ
        x[3:] += v − c̄_k;  x ← Φ(t_{k+1}, t_k) x

with z₀ the sample's initial-state normals (the sweep's stream, so the initial
states are today's) and the error normals n_k, ε_p, ε_f, g (3) from the
block's error stream (:func:`rpoplan.scenario._dispersion.error_normals`),
rows in burn order: for each burn its navigation rows (when it navigates),
then its five execution rows (when it has execution errors).  The navigation
error enters the flight only through the commanded components, ``G_k (x + L_N n)``,
so its part ``G_k L_N n`` is drawn directly with ``F_k F_kᵀ = G_k N_k G_kᵀ``:
min(m_k, 6) normals instead of 6 (the same distribution; the navigated state
itself is never formed).  The pointing
rotation is exact (not small-angle): the delivered magnitude is the Gates one.

The Δv reported are the executed vectors (what the propellant pays for), all
three axes of every burn (pointing errors reach the axes a burn does not
command).  With ``moments`` the kernel also returns each block's mean and
co-moment matrix of the outputs ``[v (3K); achieved constraint values (n_c);
the state after the last burn (6)]`` for :mod:`._compare_linear`.

Imports numpy only.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

import numpy as np

from ..scenario._dispersion import BLOCK, block_normals, error_normals
from ..scenario._error_models import execute_gates
from ._exact_sweep import ChunkResult, _Chunk, blocked_matmul, magnitudes
from ._stats import CoMoments

__all__ = ["GuidedSpec", "guided_block", "guided_spec", "run_guided_chunk"]


@dataclass(frozen=True, eq=False)
class GuidedSpec:
    """Everything a guided chunk needs (plain arrays: cheap to send to a process or Dask worker).

    Attributes
    ----------
    seed, n, n_burns : int
    closed : bool
        Closed-loop guidance (else open loop).
    L0 : ndarray (6, 6)
        Initial-state factor at t₀.
    start : ndarray (6, 6)
        Φ(t₁, t₀) L₀.
    phis : ndarray (K − 1, 6, 6)
    gains : tuple of ndarray
        Closed loop: burn k's (m_k, 6) gain; open loop: one (m, 6) gain.
    comps : tuple of ndarray
        Axes of each burn's selected components.
    open_rows : tuple of ndarray
        Open loop: the rows of the (m, 6) gain that are burn k's.
    vbar : ndarray (K, 3)
    nav : tuple
        Per burn: None, or (F_k (m, r): the navigation error's part of the commanded components, first row).
    gates : tuple
        Per burn: None, or (σ_p, σ_f, σ_θ, first row).
    rows : int
        Error normals per sample.
    col_burn : ndarray (3K,)
    col_labels : tuple of str
    keep_values, keep_comps : bool
    sketch : tuple or None
    moments : bool
        Return the output co-moments of each block.
    out_map : ndarray (n_c, 6 + 3K)
        ``[A | E_1 … E_K]``: constraint deviations from the initial deviation and the Δv deviations.
    out_nominal : ndarray (n_c + 6,)
        Nominal constraint values and nominal state after the last burn.
    approach : ApproachSpec or None
        Also each sample's closest approach on its true trajectory (its initial state and executed Δv;
        :mod:`rpoplan.sweep._approach`).
    """

    seed: int
    n: int
    n_burns: int
    closed: bool
    L0: np.ndarray
    start: np.ndarray
    phis: np.ndarray
    gains: tuple
    comps: tuple
    open_rows: tuple
    vbar: np.ndarray
    nav: tuple
    gates: tuple
    rows: int
    col_burn: np.ndarray
    col_labels: tuple
    keep_values: bool = True
    keep_comps: bool = False
    sketch: tuple | None = None
    moments: bool = False
    out_map: np.ndarray = field(default=None, repr=False)
    out_nominal: np.ndarray = field(default=None, repr=False)
    approach: object = None

    @property
    def n_out(self) -> int:
        return 3 * self.n_burns + self.out_nominal.size


def guided_spec(scenario, disp, n, keep_values, keep_comps, max_condition, moments=False):
    """The spec of a guided sweep, built from :func:`rpoplan.lincov.guided_plan` (the one home of the gains).

    Returns
    -------
    spec : GuidedSpec
    names : tuple of str
        Burn names.
    labels : tuple of str
        Component labels ``NAME.x``, ``NAME.y``, ``NAME.z`` of every burn.
    plan : GuidedPlan
    """
    from ..assembly import MAX_CONDITION
    from ..lincov import guided_plan

    plan = guided_plan(scenario, disp, max_condition=MAX_CONDITION if max_condition is None else max_condition)
    K = plan.n_burns
    closed = plan.guidance == "closed-loop"
    L0 = np.asarray(disp.factor, dtype=float)
    row = 0
    nav, gates = [], []
    for k in range(K):
        f = plan.nav_factors[k]
        if f is not None and (closed or k == 0):
            GL = (plan.burn_gain(k) if closed else plan.open_gain) @ f
            if GL.shape[0] < GL.shape[1]:  # rank ≤ m: m normals (module docstring)
                from ..lincov import psd_factor

                GL = psd_factor(GL @ GL.T)
            nav.append((np.ascontiguousarray(GL), row))
            row += GL.shape[1]
        else:
            nav.append(None)
        g = plan.gates[k]
        if g is not None:
            gates.append((g.proportional, g.fixed, g.pointing, row))
            row += 5
        else:
            gates.append(None)
    if closed:
        gains = tuple(np.ascontiguousarray(plan.burn_gain(k)) for k in range(K))
        open_rows = ()
    else:
        gains = (np.ascontiguousarray(plan.open_gain),)
        open_rows = tuple(np.nonzero(plan.col_burn == k)[0] for k in range(K))
    names = plan.burn_names
    labels = tuple(f"{b}.{a}" for b in names for a in "xyz")
    after_nom = plan.nominal_before[-1].copy()
    after_nom[3:] += plan.nominal_dv[-1]
    out_map = np.concatenate([plan.A, plan.E.reshape(plan.E.shape[0], -1)], axis=1)
    spec = GuidedSpec(
        seed=disp.effective_seed, n=n, n_burns=K, closed=closed, L0=L0, start=plan.phi0 @ L0, phis=plan.phis,
        gains=gains, comps=tuple(plan.components(k) for k in range(K)), open_rows=open_rows,
        vbar=np.asarray(plan.nominal_dv), nav=tuple(nav), gates=tuple(gates), rows=row,
        col_burn=np.repeat(np.arange(K), 3), col_labels=labels, keep_values=keep_values, keep_comps=keep_comps,
        moments=moments, out_map=out_map, out_nominal=np.concatenate([plan.constraint_values, after_nom]),
    )
    return spec, names, labels, plan


class _Workspace:
    """Buffers reused from block to block (see ``_exact_sweep._Workspace``: a fresh block-sized
    temporary is a new mapping and its page faults)."""

    def __init__(self, spec: GuidedSpec):
        K = spec.n_burns
        self.z = np.empty((BLOCK, 6))
        self.ze = np.empty((max(spec.rows, 1), BLOCK))
        self.comps = np.empty((3 * K, BLOCK))
        self.mags = np.empty((K + 1, BLOCK))
        self.tmp = np.empty(BLOCK)
        self.dev = np.empty((K + 1, BLOCK))
        self.x = np.empty((6, BLOCK))
        self.x2 = np.empty((6, BLOCK))
        self.nu = np.empty((max((g.shape[0] for g in spec.gains), default=1), BLOCK))
        self.u = np.empty((max((g.shape[0] for g in spec.gains), default=1), BLOCK))
        self.g = np.empty((3, BLOCK))
        self.s = np.empty((4, BLOCK))
        self.x0 = np.empty((6, BLOCK)) if spec.moments else None
        self.key = (spec.rows, K, spec.moments, self.u.shape[0])


def guided_block(spec: GuidedSpec, k: int, ws: _Workspace | None = None):
    """Executed Δv (3K, nk), magnitudes (K + 1, nk) and, with ``moments``, the outputs (n_out, nk) of block k."""
    ws = ws or _Workspace(spec)
    b0, b1 = k * BLOCK, min((k + 1) * BLOCK, spec.n)
    nb = b1 - b0
    z = block_normals(spec.seed, k, ws.z)[:nb]
    ze = error_normals(spec.seed, k, spec.rows, ws.ze)[:, :nb] if spec.rows else None
    K = spec.n_burns
    x, x2 = ws.x[:, :nb], ws.x2[:, :nb]
    zT = z.T
    blocked_matmul(spec.start, zT, x)
    if spec.moments:
        blocked_matmul(spec.L0, zT, ws.x0[:, :nb])
    comps = ws.comps[:, :nb]
    u = None
    for j in range(K):
        if spec.closed or j == 0:
            G = spec.gains[j] if spec.closed else spec.gains[0]
            u = blocked_matmul(G, x, ws.u[: G.shape[0], :nb])
            nv = spec.nav[j]
            if nv is not None:
                F, r0 = nv
                u += blocked_matmul(F, ze[r0 : r0 + F.shape[1]], ws.nu[: G.shape[0], :nb])
        rows = spec.comps[j] if spec.closed else spec.open_rows[j]
        c = comps[3 * j : 3 * j + 3]
        vb = spec.vbar[j]
        for i in range(3):
            c[i] = vb[i]
        for r, axis in zip(range(rows.size), spec.comps[j]):
            c[axis] += u[r if spec.closed else rows[r]]
        gt = spec.gates[j]
        if gt is not None:
            sp, sf, sth, r0 = gt
            execute_gates(c, ze[r0 : r0 + 5], sp, sf, sth, ws.s[:, :nb], ws.g[:, :nb])
        for i in range(3):
            np.add(x[3 + i], c[i], out=x[3 + i])
            x[3 + i] -= vb[i]
        if j + 1 < K:
            blocked_matmul(spec.phis[j], x, x2)
            x, x2 = x2, x
    mags = magnitudes(comps, spec.col_burn, K, out=ws.mags[:, :nb], tmp=ws.tmp[:nb])
    out = None
    if spec.moments:
        dv = comps - spec.vbar.reshape(-1)[:, None]
        dev = np.concatenate([ws.x0[:, :nb], dv], axis=0)
        cons = spec.out_map @ dev
        n_c = spec.out_map.shape[0]
        out = np.concatenate([comps, cons + spec.out_nominal[:n_c, None], x + spec.out_nominal[n_c:, None]], axis=0)
    return comps, mags, out


_local = threading.local()


def _workspace(spec: GuidedSpec) -> _Workspace:
    ws = getattr(_local, "gws", None)
    if ws is None or ws.key != (spec.rows, spec.n_burns, spec.moments, max(g.shape[0] for g in spec.gains)):
        ws = _local.gws = _Workspace(spec)
    return ws


def run_guided_chunk(spec: GuidedSpec, lo: int, hi: int) -> ChunkResult:
    """Fly samples ``lo … hi−1`` (``lo`` a multiple of BLOCK, ``hi`` one or the sweep's end)."""
    ws = _workspace(spec)
    chunk = _Chunk(spec, lo, hi, spec.n_burns + 1, what="executed Δv")
    mom = []
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(lo // BLOCK, (hi - 1) // BLOCK + 1):
            comps, mags, out = guided_block(spec, k, ws)
            ok = chunk.add(k, comps, mags, ws.dev, ws.z[: comps.shape[1]])
            if spec.moments:
                mom.append((k, CoMoments.of(out if ok is None else out[:, ok])))
    res = chunk.finish()
    res.comoments = mom
    return res
