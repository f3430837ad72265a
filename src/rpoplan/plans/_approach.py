"""Closest approach: the minimum range to the target over a plan's trajectory, per coast arc and overall.

Between burns the trajectory is a coast of the linear model, analytic in
time.  On each coast arc the local minima of the range ρ(t) = ‖r(t)‖ are
the zeros of the range rate, i.e. of f'(t) = r·ṙ with f = ρ²/2, where f'
changes sign from − to +: they are bracketed on samples (128 per
revolution of the model's phase, at least 16 per arc) and refined by
bisection to the resolution of the epochs.  With the arc's ends they give
the arc's minimum.

Sampling alone could miss a pair of zeros between two samples, so the
minimum is then *proven* with the bisection of
:func:`rpoplan.plans._inequalities.bisect_bound` on g = −ρ²/2, whose
curvature is bounded on the arc by

    −g'' = ‖ṙ‖² + r·r̈ ≤ V² + R·A,

A the largest sampled ‖r̈‖ times 1 + (νh)² (as for the path constraints),
V ≤ max sampled ‖ṙ‖ + A h/2 and R ≤ max sampled ‖r‖ + V h/2 (h the largest
sample spacing, ν the model's local rate).  The proof establishes
ρ(t)² ≥ ρ_min² − 2·lim on the whole arc with
lim = :data:`~rpoplan.plans._inequalities.PATH_TOL` · max(ρ_min, 10⁻³ max ρ)²;
a lower sample found by the bisection is refined like the others.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._inequalities import PATH_TOL, bisect_bound

__all__ = ["ArcApproach", "ClosestApproach", "closest_approach", "coast_arcs", "coast_samples", "coast_bounds", "coast_function",
           "refine_minima", "arc_approach"]

# Samples per revolution of the model's phase and per arc (as for the path constraints).
_PER_REV = 128
_PER_ARC = 16
# Bisection steps of a bracketed zero of the range rate (the bracket shrinks by 2⁻⁶⁰).
_ROOT_STEPS = 60
# Relative floor of the proof's tolerance: a fraction of the arc's largest range.
_FLOOR = 1e-3


@dataclass(frozen=True)
class ArcApproach:
    """The closest approach on one coast arc.

    Attributes
    ----------
    start, end : float
        The arc, s (burn epochs, or the plan's start and end).
    range : float
        Minimum of ‖r‖ on the arc (length unit).
    time : float
        Its epoch, s.
    bound : float
        Proven lower bound of ‖r‖ on the arc (length unit).
    proven : bool
        The bisection ended within its budget (``bound`` holds).
    """

    start: float
    end: float
    range: float
    time: float
    bound: float
    proven: bool

    def to_dict(self) -> dict:
        return {"from": self.start, "to": self.end, "range": self.range, "time": self.time, "bound": self.bound,
                "proven": self.proven}


@dataclass(frozen=True)
class ClosestApproach:
    """The closest approach of a plan to the target (module docstring).

    Attributes
    ----------
    range : float
        Minimum of ‖r(t)‖ over the plan's trajectory (length unit).
    time : float
        Its epoch, s.
    bound : float
        Proven lower bound of ‖r‖ over the trajectory (length unit).
    proven : bool
        Every arc's bound holds.
    arcs : tuple of ArcApproach
        One per coast arc, in time order.
    evaluations : int
        Points of the trajectory evaluated.
    """

    range: float
    time: float
    bound: float
    proven: bool
    arcs: tuple[ArcApproach, ...]
    evaluations: int

    def to_dict(self) -> dict:
        return {"range": self.range, "time": self.time, "bound": self.bound, "proven": self.proven,
                "evaluations": self.evaluations, "arcs": [a.to_dict() for a in self.arcs]}


def coast_arcs(plan, a: float, b: float) -> list[tuple[float, float]]:
    """The coast arcs of a plan between epochs a and b: cut at every burn that fires strictly inside.

    Parameters
    ----------
    plan : Plan
    a, b : float
        The interval, s.

    Returns
    -------
    arcs : list of (float, float)
        Consecutive (start, end) epochs, s, covering [a, b].
    """
    cuts = sorted({a, b} | {bt.time for bt in plan.burns if a < bt.time < b and bt.magnitude > 0.0})
    return list(zip(cuts[:-1], cuts[1:]))


def coast_samples(model, ta: float, tb: float) -> np.ndarray:
    """Epochs of one coast arc: 128 per revolution of the model's phase, at least 16 (both ends included).

    Parameters
    ----------
    model : RelativeModel
    ta, tb : float
        The arc, s.

    Returns
    -------
    ndarray
        Increasing epochs from ta to tb, equally spaced in the model's phase.
    """
    n = max(_PER_ARC, int(math.ceil(model.phase_span(ta, tb) * _PER_REV / (2 * math.pi)))) + 1
    return model.sample(ta, tb, n)


def coast_bounds(model, t: np.ndarray, S: np.ndarray, centre=None) -> tuple[float, float, float]:
    """Bounds (R, V, A) of ‖r − c‖, ‖ṙ‖ and ‖r̈‖ on a coast arc from its samples (module docstring).

    Parameters
    ----------
    model : RelativeModel
    t : ndarray, shape (n,)
        The arc's sample epochs, increasing, s.
    S : ndarray, shape (n, 6)
        The coasting states at ``t``.
    centre : array_like (3,), optional
        c (default the origin).

    Returns
    -------
    R, V, A : float
        Length unit, length unit/s, length unit/s².
    """
    acc = np.einsum("kij,kj->ki", model.accel_rows(t), S)
    nu = np.asarray(model.local_rate(t), dtype=float)
    dt = np.diff(t)
    wh = float(np.max(np.maximum(nu[1:], nu[:-1]) * dt)) if dt.size else 0.0
    h = float(dt.max()) if dt.size else 0.0
    A = float(np.linalg.norm(acc, axis=1).max()) * (1.0 + wh**2)
    V = float(np.linalg.norm(S[:, 3:], axis=1).max()) + A * h / 2
    r = S[:, :3] if centre is None else S[:, :3] - np.asarray(centre, dtype=float)
    R = float(np.linalg.norm(r, axis=1).max()) + V * h / 2
    return R, V, A


def coast_function(model, states, ta: float, tb: float, count: list | None = None):
    """The states of the coast arc leaving ta, as a function of epochs in [ta, tb].

    ``states`` gives the plan's post-burn states; the arc is the coast
    s(t) = Φ(t, ta) s(ta⁺) (one transition matrix per epoch, no superposition
    over the burns), so at tb (a burn) it is the state just before the burn.
    ``count[0]`` (when given) counts the evaluations.

    Parameters
    ----------
    model : RelativeModel
    states : callable
        Epochs → the plan's post-burn states (k, 6).
    ta, tb : float
        The arc, s.
    count : list of int, optional

    Returns
    -------
    callable
        Epochs (k,) → the coasting states (k, 6).
    """
    s_a = states([ta])[0]

    def coast(tm):
        tm = np.asarray(tm, dtype=float)
        if count is not None:
            count[0] += tm.size
        return model.stm(tm, ta) @ s_a

    return coast


def refine_minima(states_at, t: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Epochs of the local minima of a function whose derivative ``d`` is sampled at epochs ``t``.

    Each pair with d < 0 ≤ d' is a bracket of a zero from − to +, halved
    :data:`_ROOT_STEPS` times (vectorised over the brackets).

    Parameters
    ----------
    states_at : callable
        Epochs (k,) → the derivative at them (k,).
    t, d : ndarray, shape (n,)
        Increasing epochs and the derivative there.

    Returns
    -------
    ndarray, shape (m,)
        The refined epochs.
    """
    i = np.flatnonzero((d[:-1] < 0.0) & (d[1:] >= 0.0))
    lo, hi = t[i].copy(), t[i + 1].copy()
    for _ in range(_ROOT_STEPS):
        if lo.size == 0:
            break
        mid = 0.5 * (lo + hi)
        neg = states_at(mid) < 0.0
        lo, hi = np.where(neg, mid, lo), np.where(neg, hi, mid)
        if np.all(hi - lo <= 4 * np.spacing(np.maximum(np.abs(hi), 1.0))):
            break
    return 0.5 * (lo + hi)


def closest_approach(plan, *, t_end: float | None = None, tol: float = PATH_TOL) -> ClosestApproach:
    """The closest approach of a plan to the target, per coast arc and overall (module docstring).

    Parameters
    ----------
    plan : Plan
    t_end : float, optional
        End of the horizon, s (default: the plan's last burn or constraint epoch, as :meth:`Plan.trajectory`).
    tol : float
        Relative tolerance of the proof (on ρ², relative to max(ρ_min, 10⁻³ max ρ)²).

    Returns
    -------
    ClosestApproach
    """
    sc = plan.scenario
    model = sc.model
    if t_end is None:
        t_end = max([sc.t0] + [b.time for b in sc.burns] + [c.time for c in sc.constraints])

    def states(times):
        return plan.trajectory(times=np.asarray(times, dtype=float)).states

    if t_end <= sc.t0:
        rho = float(np.linalg.norm(states([sc.t0])[0, :3]))
        arc = ArcApproach(sc.t0, sc.t0, rho, sc.t0, rho, True)
        return ClosestApproach(rho, sc.t0, rho, True, (arc,), 1)
    arcs, evals = [], 0
    for ta, tb in coast_arcs(plan, sc.t0, float(t_end)):
        arc, n = arc_approach(model, states, ta, tb, tol)
        arcs.append(arc)
        evals += n
    best = min(arcs, key=lambda a: a.range)
    return ClosestApproach(best.range, best.time, min(a.bound for a in arcs), all(a.proven for a in arcs),
                           tuple(arcs), evals)


def arc_approach(model, states, ta: float, tb: float, tol: float = PATH_TOL) -> tuple[ArcApproach, int]:
    """The closest approach on one coast arc (module docstring).

    Parameters
    ----------
    model : RelativeModel
    states : callable
        Epochs → states (k, 6): post-burn states of a plan, or a free drift.
    ta, tb : float
        The arc, s.
    tol : float
        Relative tolerance of the proof.

    Returns
    -------
    arc : ArcApproach
    evaluations : int
    """
    # Post-burn states: the arc is the coast leaving ta; at tb (a burn) only the position is the arc's
    # (it is continuous at an impulse), so the range rate there is that of the coast before the burn.
    count = [0]
    coast = coast_function(model, states, ta, tb, count)

    def rate_at(tm):
        Sm = coast(tm)
        return np.einsum("ij,ij->i", Sm[:, :3], Sm[:, 3:])

    def g_at(tm):
        r = coast(tm)[:, :3]
        return -0.5 * np.einsum("ij,ij->i", r, r)

    t = coast_samples(model, ta, tb)
    S = coast(t)
    cand = [t[[0, -1]], refine_minima(rate_at, t, np.einsum("ij,ij->i", S[:, :3], S[:, 3:]))]
    R, V, A = coast_bounds(model, t, S)
    g = -0.5 * np.einsum("ij,ij->i", S[:, :3], S[:, :3])
    t_seen, g_seen = [t], [g]
    ct = np.concatenate(cand)
    rho = np.sqrt(-2.0 * g_at(ct))
    k = int(np.argmin(rho))
    rmin, tmin = float(rho[k]), float(ct[k])
    lim = tol * max(rmin, _FLOOR * R) ** 2
    bound, _ = bisect_bound(g_at, t[:-1], t[1:], g[:-1], g[1:], np.full(t.size - 1, V**2 + R * A),
                            -0.5 * rmin**2, lim, t_seen, g_seen, 0)
    ts, gs = np.concatenate(t_seen), np.concatenate(g_seen)
    if gs.max() > -0.5 * rmin**2:  # the bisection found a lower range than the bracketed minima: refine there
        order = np.argsort(ts, kind="stable")
        ts, gs = ts[order], gs[order]
        extra = np.concatenate([ts[[int(np.argmax(gs))]], refine_minima(rate_at, ts, rate_at(ts))])
        rx = np.sqrt(-2.0 * g_at(extra))
        j = int(np.argmin(rx))
        if rx[j] < rmin:
            rmin, tmin = float(rx[j]), float(extra[j])
    proven = bound <= -0.5 * rmin**2 + lim
    lower = math.sqrt(max(0.0, -2.0 * bound))
    return ArcApproach(float(ta), float(tb), rmin, tmin, min(lower, rmin), bool(proven)), count[0]
