"""The primer vector of a fuel-optimal impulsive plan (Lawden's conditions).

For ``min Σ_k ‖Δv_k‖ s.t. B dv = s_c − A s0`` the KKT stationarity condition
for burn k is ``0 ∈ ∂‖Δv_k‖ + B_kᵀ λ`` with λ the multiplier of the
equality constraint (cvxpy's convention: the Lagrangian is
``f + λᵀ(B dv − rhs)``, after undoing the row scaling).  So

    p_k = −B_kᵀ λ,   ‖p_k‖ ≤ 1,   p_k = Δv_k / ‖Δv_k‖ where Δv_k ≠ 0.

A burn at any time t would enter the system through the column block
``B(t)[i, :] = c_i · C(t_i − t)[:, 3:6]`` for the constraints with
``t_i ≥ t`` (zero otherwise, Dannemiller General Pattern item 6), so the
primer vector over the horizon is

    p(t) = −Σ_{i: t_i ≥ t} λ_i (c_i · C(t_i − t)[:, 3:6])ᵀ.

Between constraint times this is the adjoint of the dynamics (a linear
combination of velocity-sensitivity rows, for any linear time-varying model:
CW or Yamanaka–Ankersen); it jumps at constraint times.
The jump at a constraint time t_i inside the burn window is why a grid should
have nodes just after constraint epochs: right after t_i no node controls
‖p‖, and a value above 1 there says a burn just after t_i would save fuel.
Lawden's necessary conditions for the impulsive problem, discretised to the
allowed burn times, are ‖p‖ ≤ 1 wherever a burn may occur and ‖p‖ = 1 at the
burns that are used.  For the ℓ1 fuel Σ‖Δv_k‖₁ the same holds with the dual
norm ‖p‖∞.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._methods import CONVEX_METHODS
from ..assembly import LinearSystem, influence
from ..plans import active_mask
from ._grid import grid_burn_mask

__all__ = ["PrimerHistory", "primer_vector", "primer_basis", "lawden_basis", "lawden_prepare", "lawden_check", "model_primer"]


def primer_basis(system: LinearSystem, times) -> np.ndarray:
    """The λ-independent factor of the primer vector: E(t) with p(t) = −E(t)ᵀ λ.

    ``E[t, i, :] = c_i · C(t_i − t)[:, 3:6]`` for ``t_i ≥ t``, else 0 (the
    column block a 3-axis burn at t would have in B).  It depends only on
    the constraint rows and epochs, not on s0, s_c or λ, so a model that is
    re-solved caches it and each primer evaluation is one contraction.

    Returns
    -------
    ndarray, shape (k, n, 3)
    """
    return influence(system.scenario, times).transpose(1, 0, 2)


def primer_vector(system: LinearSystem, lam, times) -> np.ndarray:
    """p(t) = −B(t)ᵀ λ at ``times`` (k,) → (k, 3), in one vectorised STM call.

    Parameters
    ----------
    system : LinearSystem
    lam : array_like, shape (n,)
        Multipliers of ``B dv = s_c − A s0`` in the system's own row units
        (cvxpy sign convention, see the module docstring).
    times : array_like, shape (k,)
        Absolute epochs, s.

    Returns
    -------
    p : ndarray, shape (k, 3)
        Primer vector (x, y, z) at each time, dimensionless (‖p‖ ≤ 1 where a
        burn may fire, = 1 at the burns of a fuel-optimal plan); zeros without
        constraints.
    """
    times = np.atleast_1d(np.asarray(times, dtype=float))
    lam = np.asarray(lam, dtype=float).reshape(-1)
    if not system.scenario.constraints:
        return np.zeros((times.size, 3))
    return -np.einsum("tik,i->tk", primer_basis(system, times), lam)


def lawden_basis(system: LinearSystem, window: tuple[float, float], samples: int = 2001):
    """Sample times and primer basis for :func:`lawden_check`.

    Returns
    -------
    t : ndarray (k,)
        ``samples`` times over ``window``, evenly spaced in the model's phase (in time
        on a circular orbit, denser at perigee), merged with the burn times.
    Et : ndarray (k, 3, n)
        :func:`primer_basis` at ``t``, transposed (C order) so that
        ``p(t) = −E(t)ᵀ λ`` is one matrix–vector product.
    ib : ndarray of int (n_burns,)
        Index of each burn time in ``t``.
    """
    sc = system.scenario
    bt = np.array([b.time for b in sc.burns])
    t = np.unique(np.concatenate([sc.model.sample(window[0], window[1], samples), bt]))
    return t, np.ascontiguousarray(primer_basis(system, t).transpose(0, 2, 1)), np.searchsorted(t, bt)


@dataclass(frozen=True, eq=False)
class PrimerHistory:
    """Primer vector samples and the Lawden check.

    Attributes
    ----------
    times : ndarray (k,)
        Sample times: a dense grid over the burn window plus every allowed burn time.
    p : ndarray (k, 3)
    norm : ndarray (k,)
        ‖p‖₂ (min-fuel) or ‖p‖∞ (min-fuel-l1).
    in_window : ndarray of bool (k,)
        Samples where a 3-axis burn is allowed (the grid span).
    burn_times : ndarray
        Times of the active burns.
    burn_norm : ndarray
        ‖p‖ restricted to each active burn's selected components.
    max_norm : float
        max ‖p‖ over the window (``primer_max``).
    max_norm_nodes : float
        max ‖p‖ over the allowed burn times (where the discrete problem
        enforces ‖p‖ ≤ 1).
    tol : float
        Tolerance at the nodes (solver accuracy).
    dense_tol : float
        Tolerance between nodes: ``tol + max (ν h)² / 4`` over the gaps between
        allowed burn times, h a gap and ν the largest local rate in it
        (discretisation, see :func:`lawden_check`).
    ok : bool
        ``max_norm_nodes ≤ 1 + tol``, ``max_norm ≤ 1 + dense_tol`` and
        ``|burn_norm − 1| ≤ tol`` for all active burns.
    """

    times: np.ndarray
    p: np.ndarray
    norm: np.ndarray
    in_window: np.ndarray
    burn_times: np.ndarray
    burn_norm: np.ndarray
    max_norm: float
    max_norm_nodes: float
    tol: float
    dense_tol: float
    ok: bool


def lawden_prepare(system: LinearSystem, window: tuple[float, float], allowed: np.ndarray, basis: tuple) -> dict:
    """What :func:`lawden_check` needs besides λ and Δv: the window slice of the samples,
    the burn times, a component mask per burn, the sample index of each allowed burn,
    the largest gap h between allowed burn times and the largest ν·h over the gaps (ν the
    local rate, :meth:`rpoplan.dynamics.RelativeModel.local_rate`), for the dense tolerance."""
    sc = system.scenario
    t, _, ib = basis
    bt = np.array([b.time for b in sc.burns])
    span = 1e-9 * max(window[1] - window[0], 1.0)
    # t is sorted (lawden_basis), so the window is one slice.
    i0 = int(np.searchsorted(t, window[0] - span, "left"))
    i1 = int(np.searchsorted(t, window[1] + span, "right"))
    inw = np.zeros(t.size, dtype=bool)
    inw[i0:i1] = True
    inw.setflags(write=False)
    mask = np.zeros((len(sc.burns), 3))
    for k, b in enumerate(sc.burns):
        mask[k, list(b.components)] = 1.0
    allowed = np.asarray(allowed, dtype=bool)
    nodes_t = np.sort(np.concatenate([bt[allowed], [window[0], window[1]]]))
    # The local rate ν in each gap between nodes bounds the curvature of ‖p‖ there (the primer's
    # components are the adjoint of the dynamics: for CW, sinusoids of rate ω).  ν at the samples
    # of the gap and at its two nodes; the largest ν·h over the gaps sets the dense tolerance.
    gaps = np.diff(nodes_t)
    rate_h, rate = 0.0, sc.omega
    if gaps.size and i1 > i0:
        ts = t[i0:i1]
        nu_s = np.asarray(sc.model.local_rate(ts), dtype=float)
        nu_n = np.asarray(sc.model.local_rate(nodes_t), dtype=float)
        g = np.clip(np.searchsorted(nodes_t, ts, "right") - 1, 0, gaps.size - 1)
        nu = np.maximum(nu_n[:-1], nu_n[1:])
        np.maximum.at(nu, g, nu_s)
        rate_h, rate = float(np.max(nu * gaps)), float(np.max(nu))
    return {"i0": i0, "i1": i1, "in_window": inw, "bt": bt, "comp_mask": mask,
            "node_index": ib[allowed], "h": float(gaps.max(initial=0.0)), "rate": rate, "rate_h": rate_h}


def lawden_check(
    system: LinearSystem,
    lam,
    dv,
    *,
    window: tuple[float, float],
    allowed: np.ndarray,
    ord: float = 2,
    tol: float = 1e-4,
    samples: int = 2001,
    basis: tuple | None = None,
    prep: dict | None = None,
) -> PrimerHistory:
    """Evaluate p(t) and Lawden's necessary conditions on a solved plan.

    Parameters
    ----------
    system : LinearSystem
    lam : ndarray (n,)
        Equality multipliers (system row units, cvxpy sign convention).
    dv : ndarray (m,)
        Solved components.
    window : (t_a, t_b)
        Where 3-axis burns may occur (the grid span).
    allowed : ndarray of bool, (n_burns,)
        Burns that may fire in every axis (grid burns); only these enter
        ``max_norm_nodes``.
    ord : 2 or inf
        Dual norm of the fuel measure.
    tol : float
        Tolerance on ‖p‖ − 1 at the allowed burn times.  The discrete problem
        enforces ‖p‖ ≤ 1 there exactly, so only the dual accuracy of the
        back-end enters: interior-point solvers at their default 1e-8 gap give
        ~1e-7 (measured), first-order SCS ~1e-5; 1e-4 covers all of them.
        Between the allowed times only smoothness bounds ‖p‖: its components
        are CW adjoint rows, sinusoids of rate ω plus secular terms, so
        d²‖p‖²/dt² ≲ 4ω² near ‖p‖ = 1 and, over a gap h between two nodes
        where ‖p‖ ≤ 1, ‖p‖ ≤ 1 + (ωh)²/4 (interpolation bound M h²/8 on ‖p‖²).
        For an elliptic target ω is the largest local rate ν in the gap
        (max(θ̇, √(μ/r³)), :meth:`rpoplan.dynamics.RelativeModel.local_rate`).
    samples : int
        Sample times over ``window``, evenly spaced in the model's phase (besides the burn times)
        when ``basis`` is computed here.
    basis : tuple, optional
        ``lawden_basis(system, window, samples)``, cached by a model that is
        re-solved (it does not depend on λ); computed here when omitted.
    prep : dict, optional
        ``lawden_prepare(system, window, allowed, basis)``: the rest of what
        does not depend on λ or Δv (cached alongside ``basis``).

    Returns
    -------
    history : PrimerHistory
        p(t) on ``samples`` times over ``window`` plus the burn times, its norm
        (dimensionless, in the dual norm ``ord``), the maxima over the window
        and at the allowed burn times, the norms at the active burns, both
        tolerances and ``ok`` (all three Lawden conditions hold).
    """
    if basis is None:
        basis = lawden_basis(system, window, samples)
    if prep is None:
        prep = lawden_prepare(system, window, allowed, basis)
    t, Et, ib = basis
    i0, i1, bt = prep["i0"], prep["i1"], prep["bt"]
    lam = np.asarray(lam, dtype=float).reshape(-1)
    p = -(Et.reshape(-1, lam.size) @ lam).reshape(t.size, 3) if lam.size else np.zeros((t.size, 3))
    nrm = np.sqrt(np.einsum("ij,ij->i", p, p)) if ord == 2 else np.linalg.norm(p, ord=ord, axis=1)
    vecs = system.dv_vectors(dv)
    mags = np.sqrt(np.einsum("ij,ij->i", vecs, vecs)) if ord == 2 else np.abs(vecs).sum(axis=1)
    active = active_mask(mags)  # for the ℓ1 fuel, magnitudes in the ℓ1 norm
    pb = p[ib]  # the burn times are among the samples
    # At a burn only its selected components are free, so only they are tested.
    act = np.flatnonzero(active)
    pm = pb[act] * prep["comp_mask"][act]  # unselected components zeroed
    burn_norm = np.sqrt(np.einsum("ij,ij->i", pm, pm)) if ord == 2 else np.abs(pm).max(axis=1, initial=0.0)
    # Allowed burns fire in every axis, so their node norm is the full ‖p‖ there.
    nodes = nrm[prep["node_index"]]
    max_nodes = float(nodes.max(initial=0.0))
    max_w = float(nrm[i0:i1].max(initial=0.0))
    dense_tol = tol + prep["rate_h"] ** 2 / 4.0
    ok = bool(max_nodes <= 1.0 + tol and max_w <= 1.0 + dense_tol and np.all(np.abs(burn_norm - 1.0) <= tol))
    return PrimerHistory(
        times=t, p=p, norm=nrm, in_window=prep["in_window"], burn_times=bt[active], burn_norm=burn_norm,
        max_norm=max_w, max_norm_nodes=max_nodes, tol=tol, dense_tol=dense_tol, ok=ok,
    )


def model_primer(model, lam, dv, *, tol: float = 1e-4, samples: int = 2001) -> PrimerHistory:
    """Primer vector and Lawden check for a solution (see :mod:`._primer`).

    The λ-independent primer basis E(t) (p(t) = −E(t)ᵀ λ) is cached per
    (window, samples, constraint epochs and rows), so a re-solve pays one
    contraction instead of the ~n · (samples + burns) transition matrices.
    """
    g = model.grid
    sc = model.system.scenario
    ord_ = np.inf if CONVEX_METHODS[model.method] == "l1" else 2
    hit = model._primer_basis.get("last")
    # A re-solve keeps the burns and the constraint epochs and rows (s0 and the
    # targets are not in the basis), so the same tuples mean the same basis.
    if hit is not None and hit[0] is sc.burns and hit[1] is sc.constraints and hit[2] == samples:
        window, basis, allowed, prep = hit[3]
        return lawden_check(model.system, lam, dv, window=window, allowed=allowed, ord=ord_, tol=tol,
                            samples=samples, basis=basis, prep=prep)
    if g is None:
        bt = [b.time for b in sc.burns]
        window = (min(bt), max(bt))
    else:
        window = (g.start, g.end)
    key = (window, samples, tuple((c.time, c.row.tobytes()) for c in sc.constraints),
           tuple(b.time for b in sc.burns) if g is None else len(sc.burns))
    cached = model._primer_basis.get(key)
    if cached is None:
        model._primer_basis.clear()  # one entry: the constraints never change under resolve
        basis = lawden_basis(model.system, window, samples)
        allowed = grid_burn_mask(sc, g)
        cached = model._primer_basis[key] = (window, basis, allowed, lawden_prepare(model.system, window, allowed,
                                                                                   basis))
    model._primer_basis["last"] = (sc.burns, sc.constraints, samples, cached)
    window, basis, allowed, prep = cached
    return lawden_check(model.system, lam, dv, window=window, allowed=allowed, ord=ord_, tol=tol, samples=samples,
                        basis=basis, prep=prep)
