"""Propagation through impulsive burns by superposing CW transition matrices (Dannemiller eq. 1).

:func:`propagate` evaluates states at any times; :func:`constraint_states` is
the same computation at a scenario's constraint epochs with the transition
matrices memoised, because a re-solve (a sweep, a resolve) changes the
initial state and the burns but not the epochs.
"""

from __future__ import annotations

import functools

import numpy as np

from .._errors import ScenarioError
from .._lazy import remember_last
from ._model import as_model

__all__ = ["propagate", "constraint_states", "constraint_rows", "firing", "MEMO_BURNS"]


def propagate(
    model,
    t0: float,
    s0,
    times,
    burn_times=(),
    burn_dvs=(),
) -> np.ndarray:
    """States at ``times`` from ``s0`` at ``t0`` through impulsive burns.

    Implements Dannemiller eq. (1): a state at or after a burn's time includes
    that burn (post-burn convention), i.e. ``s(t_k) = s(t_k+)``.

    Parameters
    ----------
    model : RelativeModel or float
        The relative-dynamics model (:mod:`rpoplan.dynamics._model`), or a
        mean motion in rad/s for Clohessy–Wiltshire.
    t0 : float
        Epoch of ``s0``, s.  ``s0`` is the pre-burn state ``s(t0−)``.
    s0 : array_like, shape (6,)
    times : array_like, shape (m,)
        Output times, each ≥ ``t0``.
    burn_times : sequence of float
        Burn epochs, each ≥ ``t0``.
    burn_dvs : sequence of array_like, shape (3,)
        Velocity changes, same order as ``burn_times``.

    Returns
    -------
    ndarray, shape (m, 6)
    """
    model = as_model(model)
    times = np.atleast_1d(np.asarray(times, dtype=float))
    s0 = np.asarray(s0, dtype=float).reshape(6)
    if np.any(times < t0):
        raise ScenarioError(f"output times must be ≥ t0 = {t0} s", field="times")
    bt = np.asarray(burn_times, dtype=float).reshape(-1)
    dv = np.asarray(burn_dvs, dtype=float).reshape(-1, 3)
    if bt.size != dv.shape[0]:
        raise ScenarioError("burn_times and burn_dvs differ in length", field="burn_dvs")
    if np.any(bt < t0):
        raise ScenarioError(f"burn times must be ≥ t0 = {t0} s", field="burn_times")
    # Burns with Δv = 0 add nothing (most of a burn-time grid).
    keep = np.any(dv != 0.0, axis=1)
    if 0 < keep.sum() <= ARC_BURNS:
        return _by_arcs(model, t0, s0, times, bt[keep], dv[keep])
    # Superpose: s(t) = Φ(t, t0) s0 + Σ_{t_k ≤ t} Φ(t, t_k) [0; Δv_k]   (eq. 1); the model sums it.
    out = model.stm(times, t0) @ s0
    if keep.any():
        model.superpose(times, bt[keep], dv[keep], out=out)
    return out


#: Up to this many firing burns :func:`propagate` coasts arc by arc (one transition matrix per output time
#: instead of one per (time, burn) pair); beyond it the model's superposition (eq. 1) is cheaper.
ARC_BURNS = 64


def _by_arcs(model, t0: float, s0: np.ndarray, times: np.ndarray, bt: np.ndarray, dv: np.ndarray) -> np.ndarray:
    """Eq. (1) coast by coast: s(t) = Φ(t, t_k) s(t_k⁺) on the arc after the last burn t_k ≤ t (t_0 = t0,
    s(t_0) = s0), with s(t_k⁺) = Φ(t_k, t_{k−1}) s(t_{k−1}⁺) + [0; Δv_k] — the superposition regrouped by
    the semigroup property Φ(t, t_j) = Φ(t, t_k) Φ(t_k, t_j), for any model."""
    order = np.argsort(bt, kind="stable")
    bt, dv = bt[order], dv[order]
    epochs, kicks = [float(t0)], []
    for t, v in zip(bt.tolist(), dv):  # simultaneous burns are one impulse
        if t == epochs[-1] and kicks:
            kicks[-1] = kicks[-1] + v
        else:
            epochs.append(t)
            kicks.append(v)
    ep = np.asarray(epochs)
    post = np.empty((ep.size, 6))
    post[0] = s0
    hops = model.stm(ep[1:], ep[:-1])
    for k, v in enumerate(kicks):
        post[k + 1] = hops[k] @ post[k]
        post[k + 1, 3:] += v
    arc = np.searchsorted(ep[1:], times, side="right")  # burns at or before t: post-burn convention
    return np.einsum("mij,mj->mi", model.stm(times, ep[arc]), post[arc])


@functools.lru_cache(maxsize=8192)
def _stm_columns(model, t_from: float, times: tuple, velocity_only: bool) -> np.ndarray:
    """Φ(t, t_from) for each t in ``times`` (zero where t < t_from), read-only; memoised per model.

    A re-solve changes s0 and Δv but not the epochs, so the checks of its
    plans reuse these (a burn-time grid adds one entry per burn that fires).
    ``velocity_only`` keeps the columns a velocity change enters, C[:, 3:6].
    """
    t = np.asarray(times, dtype=float)
    after = t >= t_from
    C = model.stm(t, np.where(after, t_from, t))
    C[~after] = 0.0
    if velocity_only:
        C = np.ascontiguousarray(C[..., 3:6])
    C.setflags(write=False)
    return C


def constraint_states(sc, vecs: np.ndarray, fired: np.ndarray | None = None) -> np.ndarray:
    """States at the constraint epochs by superposition, Dannemiller eq. (1).

    ``s(t_c) = Φ(t_c, t0) s0 + Σ_{t_k ≤ t_c} Φ(t_c, t_k) [0; Δv_k]`` — the
    computation of :func:`rpoplan.dynamics.propagate` (post-burn convention),
    with the transition matrices memoised (:func:`_stm_columns`,
    :func:`_epochs`) when at most :data:`MEMO_BURNS` burns fire, and by
    ``propagate`` itself otherwise.  It uses the dynamics only, not the
    assembled A and B, so it checks them.

    Parameters
    ----------
    sc : Scenario
        Gives the dynamics, t0, s0, the burn epochs and the constraint epochs.
    vecs : ndarray, shape (len(sc.burns), 3)
        Δv of each burn of ``sc`` (zero on unselected axes), length unit/s.
    fired : ndarray of int or None
        Indices of the burns with a nonzero Δv (:func:`firing`), when the
        caller has them; None computes them.

    Returns
    -------
    states : ndarray, shape (len(sc.constraints), 6)
        Post-burn state ``[x, y, z, ẋ, ẏ, ż]`` at each constraint's time, in
        constraint order; length unit and length unit/s.
    """
    ep = _epochs(sc.constraints, sc.burns, sc.model, sc.t0)
    if fired is None:
        fired = firing(vecs)
    if fired.size > MEMO_BURNS:  # e.g. a full solve on a grid: every burn ~nonzero, a set never seen again
        bt = np.asarray(ep["burn_times"])[fired]
        return propagate(sc.model, sc.t0, sc.s0, np.asarray(ep["times"]), bt, vecs[fired])
    out = ep["phi0"] @ np.asarray(sc.s0, dtype=float)
    if fired.size:
        key = fired.tobytes()
        M = ep["blocks"].get(key)
        if M is None:
            if len(ep["blocks"]) > 64:
                ep["blocks"].clear()
            bt = ep["burn_times"]
            C = np.stack([_stm_columns(sc.model, bt[k], ep["times"], True) for k in fired.tolist()])  # (b, n, 6, 3)
            # One (6n × 3b) matrix: the superposition is then a single GEMV.
            M = ep["blocks"][key] = np.ascontiguousarray(C.transpose(1, 2, 0, 3).reshape(6 * len(ep["times"]), -1))
            M.setflags(write=False)
        out += (M @ vecs[fired].ravel()).reshape(-1, 6)
    return out


#: Largest set of firing burns whose stacked transition matrices are memoised (a re-solve
#: fires a few dozen at most); larger sets go through :func:`rpoplan.dynamics.propagate`.
MEMO_BURNS = 64


@remember_last
def _epochs(constraints: tuple, burns: tuple, model, t0: float) -> dict:
    """The epochs of a scenario with C(t_c − t0) for its constraint times and the stacked
    velocity blocks of each set of firing burns seen so far.

    A re-solve (``with_initial_state``, new targets: the same tuples) finds the
    last entry by identity; other scenarios by value (:func:`_epochs_of`).
    """
    return _epochs_of(burns, tuple(c.time for c in constraints), model, t0)


@functools.lru_cache(maxsize=16)
def _epochs_of(burns: tuple, times: tuple, model, t0: float) -> dict:
    """:func:`_epochs` by value (burns and models hash by value).

    The times are checked against t0 here, once, as ``propagate`` checks
    them on every call.
    """
    burn_times = tuple(b.time for b in burns)
    if (times and min(times) < t0) or (burn_times and min(burn_times) < t0):
        raise ScenarioError(f"burn and constraint times must be ≥ t0 = {t0} s", field="t0")
    return {"times": times, "burn_times": burn_times, "phi0": _stm_columns(model, t0, times, False), "blocks": {}}


def firing(vecs: np.ndarray) -> np.ndarray:
    """Indices of the burns with a nonzero Δv (a zero Δv adds exactly nothing to later states)."""
    return np.flatnonzero(vecs.any(axis=1))


@remember_last
def constraint_rows(constraints: tuple) -> np.ndarray:
    """The constraint rows stacked (n, 6), read-only; a re-solve asks again for its own tuple."""
    return _rows_of(constraints)


@functools.lru_cache(maxsize=16)
def _rows_of(constraints: tuple) -> np.ndarray:
    """:func:`constraint_rows` by value (constraints hash by value, their rows by bytes)."""
    rows = np.array([c.row for c in constraints], dtype=float).reshape(-1, 6)
    rows.setflags(write=False)
    return rows
