"""Closest approach: the minimum range to the target over a plan's trajectory, per coast arc and overall.

Between burns the trajectory is a coast of the linear model, analytic in
time.  On each coast arc the local minima of the range ρ(t) = ‖r(t)‖ are
the zeros of the range rate, i.e. of f'(t) = r·ṙ with f = ρ²/2, where f'
changes sign from − to +: they are bracketed on samples (128 per
revolution of the model's phase, at least 16 per arc) and refined to the
resolution of the epochs by the Illinois variant of false position, which
keeps the bracket (Dowell & Jarratt 1971; a step that fails to halve the
bracket over three steps is a bisection).  With the arc's ends they give
the arc's minimum.  Each refined epoch is then polished by one Newton step
on the range of the positions alone (:func:`polish_minima`), whose rate r·ṙ
equals the state's only when its velocity is the derivative of its position
(not for the J2 models' osculating states).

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

:func:`batch_approach` is the same computation for many trajectories at
once (a sweep's samples): on each coast arc the state is linear in the
state leaving the arc's start, s(t) = Φ(t, t_a) x, so the samples of every
arc (:class:`CoastGrid`, shared by all trajectories) are evaluated for all
of them with one batched product, and the root refinement and the bisection
run on the brackets and pairs of all trajectories together, each judged
against its own minimum and tolerance.  A trajectory-arc whose bisection
finds a lower range than its refined minima, or does not close within the
budget it shares with the others, is redone with :func:`arc_approach`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..scenario import horizon_end
from ._inequalities import _MAX_EVALS, PATH_TOL, bisect_bound, coast_arcs, schedule_arcs

__all__ = ["ArcApproach", "ClosestApproach", "CoastGrid", "batch_approach", "closest_approach", "coast_arcs",
           "coast_grid", "coast_samples", "coast_bounds", "coast_function", "refine_minima",
           "refine_roots", "polish_minima", "schedule_arcs", "arc_approach"]

# Samples per revolution of the model's phase and per arc (as for the path constraints).
_PER_REV = 128
_PER_ARC = 16
# Steps of the refinement of a bracketed zero of the range rate (false position, with a bisection at least
# every fourth step: the bracket shrinks by 2⁻⁵⁰ at the least).
_ROOT_STEPS = 200
# Phase step ν δ of the central difference that polishes a minimum on the positions (polish_minima).
_RATE_STEP = 1e-3
# Bytes of the states of one group of trajectories evaluated together on a CoastGrid (bounds the memory).
_BATCH_BYTES = 1 << 23
# Below this many trajectories a batch evaluates its samples with one stacked product, above it one per arc.
_FEW = 16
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
        """The arc's closest approach as JSON-ready values.

        Returns
        -------
        data : dict
            ``from`` and ``to`` (s), ``range`` and ``bound`` (length unit), ``time`` (s) and ``proven``.
        """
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
        """The closest approach as JSON-ready values (``docs/json.md``).

        Returns
        -------
        data : dict
            ``range`` and ``bound`` (length unit), ``time`` (s), ``proven``, ``evaluations`` and ``arcs`` (each
            arc's :meth:`ArcApproach.to_dict`).
        """
        return {"range": self.range, "time": self.time, "bound": self.bound, "proven": self.proven,
                "evaluations": self.evaluations, "arcs": [a.to_dict() for a in self.arcs]}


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
    h, wh = _spacing(model, t)
    r = S[:, :3] if centre is None else S[:, :3] - np.asarray(centre, dtype=float)
    R, V, A = _sample_bounds(float(np.linalg.norm(r, axis=1).max()), float(np.linalg.norm(S[:, 3:], axis=1).max()),
                             float(np.linalg.norm(acc, axis=1).max()), h, wh)
    return float(R), float(V), float(A)


def _spacing(model, t: np.ndarray) -> tuple[float, float]:
    """(h, max ν h) of an arc's samples: the largest spacing, and the largest phase step at the local rate ν."""
    nu = np.asarray(model.local_rate(t), dtype=float)
    dt = np.diff(t)
    if not dt.size:
        return 0.0, 0.0
    return float(dt.max()), float(np.max(np.maximum(nu[1:], nu[:-1]) * dt))


def _sample_bounds(r_max, v_max, a_max, h, wh):
    """(R, V, A) on an arc from the largest sampled ‖r‖, ‖ṙ‖, ‖r̈‖ (module docstring; arrays broadcast).

    r̈ is itself a coast of the model, so between samples h apart it exceeds its sampled size by at most the
    factor 1 + (νh)²; ṙ and r then move by at most A h/2 and V h/2 from the nearest sample.
    """
    A = a_max * (1.0 + wh**2)
    V = v_max + A * h / 2
    R = r_max + V * h / 2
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


def refine_minima(states_at, t: np.ndarray, d: np.ndarray, f_at=None, model=None) -> np.ndarray:
    """Epochs of the local minima of a function whose derivative ``d`` is sampled at epochs ``t``.

    Each pair with d < 0 ≤ d' is a bracket of a zero from − to +, refined by :func:`refine_roots`
    (vectorised over the brackets); with ``f_at`` each refined epoch is also polished on the function
    itself (:func:`polish_minima`), and both are returned.

    Parameters
    ----------
    states_at : callable
        Epochs (k,) → the derivative at them (k,).
    t, d : ndarray, shape (n,)
        Increasing epochs and the derivative there.
    f_at : callable, optional
        Epochs (k,) → the function (ρ²) at them.
    model : RelativeModel, optional
        With ``f_at``: its local rate sets the polish's step.

    Returns
    -------
    ndarray, shape (m,) or (2m,)
        The refined epochs (then the polished ones).
    """
    i = np.flatnonzero((d[:-1] < 0.0) & (d[1:] >= 0.0))
    roots = refine_roots(lambda tm, _which: states_at(tm), t[i], t[i + 1], d[i], d[i + 1])
    if f_at is None:
        return roots
    slope = (d[i + 1] - d[i]) / (t[i + 1] - t[i])
    return np.concatenate([roots, polish_minima(lambda tm, _which: f_at(tm), model, roots, slope, t[0], t[-1])])


def polish_minima(f_at, model, roots, slope, ta, tb) -> np.ndarray:
    """One Newton step from zeros of a state's range rate to the minima of the range of its positions.

    r·ṙ, with ṙ the state's velocity, is the range rate of the positions only when the velocity is the
    derivative of the position: so for Clohessy–Wiltshire and Yamanaka–Ankersen, not for the J2 models'
    osculating states (they differ by O(J2), docs/safety.md).  So from each zero t₁ the step
    t₂ = t₁ − D(t₁)/D' is taken on D = (ρ²)'/2 of the positions alone, by central difference at ±δ,
    δ = 10⁻³/ν (ν the local rate: bias (νδ)²/6, rounding ε/(νδ) of D), with D' the sampled slope of r·ṙ
    on the bracket (a first-order error, so the step's error is that slope's relative error times the
    step).  The minimum's range is stationary, so an epoch off by δt costs only ρ'' δt²/2; the caller
    keeps the lower of t₁ and t₂.

    Parameters
    ----------
    f_at : callable
        ``f_at(epochs, which)`` → ρ² (k,), ``which`` the brackets the epochs belong to (as :func:`refine_roots`).
    model : RelativeModel
    roots : ndarray, shape (m,)
        Zeros t₁ of r·ṙ, s.
    slope : ndarray, shape (m,)
        D' (> 0), length unit²/s².
    ta, tb : float or ndarray (m,)
        The arcs: the polished epochs are clipped to them.

    Returns
    -------
    ndarray, shape (m,)
        The epochs t₂, s.
    """
    if not np.size(roots):
        return np.asarray(roots, dtype=float)
    which = np.arange(np.size(roots))
    step = _RATE_STEP / np.asarray(model.local_rate(roots), dtype=float)
    D = (f_at(roots + step, which) - f_at(roots - step, which)) / (4 * step)
    return np.clip(roots - D / slope, ta, tb)


def refine_roots(rate_at, lo, hi, dlo, dhi) -> np.ndarray:
    """Zeros of functions in brackets where they go from − to +, to the resolution of the epochs.

    The Illinois variant of false position (Dowell & Jarratt 1971): the next epoch is where the chord
    through the bracket's ends crosses zero, and an end kept twice in a row has its value halved, so both
    ends converge (order ≈ 1.44 per evaluation); a bracket that did not halve over the last three steps
    is bisected instead, and an epoch within 2 units in the last place of an end moves that far inside
    (a root at an end, where the chord lands, is then closed in one step).  Every step keeps d(lo) < 0 ≤ d(hi),
    so the result lies in the bracket whatever the function.  A bracket is done when it is no wider than
    4 units in the last place of its epochs, or d is exactly 0.

    Parameters
    ----------
    rate_at : callable
        ``rate_at(epochs, which)`` → the function at ``epochs`` (k,), ``which`` (k,) the brackets they
        belong to (indices into ``lo``).
    lo, hi, dlo, dhi : ndarray, shape (m,)
        The brackets' ends (lo < hi, s) and the function there (dlo < 0 ≤ dhi).

    Returns
    -------
    ndarray, shape (m,)
        The refined epochs.
    """
    lo, hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
    flo, fhi = np.array(dlo, dtype=float), np.array(dhi, dtype=float)
    out = 0.5 * (lo + hi)
    which = np.arange(lo.size)
    side = np.zeros(lo.size, dtype=np.int8)  # the end replaced last: −1 lo, +1 hi
    hist = np.full((3, lo.size), np.inf)  # the bracket's width 1, 2 and 3 steps ago
    for step in range(_ROOT_STEPS + 1):
        w = hi - lo
        done = w <= 4 * np.spacing(np.maximum(np.abs(hi), 1.0))
        if step == _ROOT_STEPS:
            done[:] = True
        if done.any():
            out[which[done]] = 0.5 * (lo[done] + hi[done])
            keep = ~done
            lo, hi, flo, fhi, side, which, w = (v[keep] for v in (lo, hi, flo, fhi, side, which, w))
            hist = hist[:, keep]
        if not which.size:
            break
        x = lo - flo * (w / (fhi - flo))
        # An epoch within 2 ulp of an end moves 2 ulp inside (a root at the end is then closed in one step).
        u = 2 * np.spacing(np.maximum(np.abs(hi), 1.0))
        x = np.clip(x, lo + u, hi - u)
        x = np.where(np.isnan(x) | (w > 0.5 * hist[2]), 0.5 * (lo + hi), x)
        fx = np.asarray(rate_at(x, which), dtype=float)
        neg = fx < 0.0
        fhi = np.where(neg & (side == -1), 0.5 * fhi, fhi)  # hi kept twice: Illinois
        flo = np.where(~neg & (side == 1), 0.5 * flo, flo)
        lo, flo = np.where(neg, x, lo), np.where(neg, fx, flo)
        hi, fhi = np.where(neg, hi, x), np.where(neg, fhi, fx)
        zero = fx == 0.0
        lo, hi = np.where(zero, x, lo), np.where(zero, x, hi)
        side = np.where(neg, -1, 1).astype(np.int8)
        hist = np.vstack([w[None], hist[:2]])
    return out


def closest_approach(plan, *, t_end: float | None = None, tol: float = PATH_TOL) -> ClosestApproach:
    """The closest approach of a plan to the target, per coast arc and overall (module docstring).

    The plan's coast arcs (cut at the burns that fire) are evaluated together by :func:`batch_approach`
    (one trajectory).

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
    if t_end is None:
        t_end = horizon_end(sc)
    arcs = coast_arcs(plan, sc.t0, float(t_end))
    # The post-burn state leaving each arc's start: the arc is the coast from it.
    X = plan.trajectory(times=np.array([a for a, _ in arcs], dtype=float)).states
    count = [0]
    rng, tim, low, ok = batch_approach(coast_grid(sc.model, arcs), X[:, :, None], tol, count)
    out = tuple(ArcApproach(float(a), float(b), float(rng[k, 0]), float(tim[k, 0]), float(low[k, 0]), bool(ok[k, 0]))
                for k, (a, b) in enumerate(arcs))
    best = min(out, key=lambda a: a.range)
    return ClosestApproach(best.range, best.time, min(a.bound for a in out), all(a.proven for a in out), out,
                           count[0])


def arc_approach(model, states, ta: float, tb: float, tol: float = PATH_TOL) -> tuple[ArcApproach, int]:
    """The closest approach on one coast arc (module docstring): :func:`batch_approach` of one trajectory.

    Parameters
    ----------
    model : RelativeModel
    states : callable
        Epochs → states (k, 6): post-burn states of a plan, or a free drift; the arc is the coast from
        ``states([ta])`` (at tb, a burn, only its position is the arc's: it is continuous at an impulse).
    ta, tb : float
        The arc, s.
    tol : float
        Relative tolerance of the proof.

    Returns
    -------
    arc : ArcApproach
    evaluations : int
    """
    x = np.asarray(states([ta]), dtype=float)[0]
    count = [0]
    rng, tim, low, ok = batch_approach(coast_grid(model, [(ta, tb)]), x[None, :, None], tol, count)
    return ArcApproach(float(ta), float(tb), float(rng[0, 0]), float(tim[0, 0]), float(low[0, 0]),
                       bool(ok[0, 0])), count[0]


# --------------------------------------------------------------------------- many trajectories at once
@dataclass(frozen=True, eq=False)
class CoastGrid:
    """The samples of a burn schedule's coast arcs, shared by every trajectory flying it (module docstring).

    Plain arrays and the model (frozen, picklable): cheap to send to a worker process.

    Attributes
    ----------
    model : RelativeModel
    arcs : ndarray, shape (A, 2)
        The coast arcs (start, end), s.
    t : ndarray, shape (N,)
        Every arc's samples (:func:`coast_samples`), arc after arc.
    arc : ndarray of int, shape (N,)
        The arc of each sample.
    first, last : ndarray of int, shape (A,)
        Index of each arc's first and last sample.
    prop : ndarray, shape (N, 9, 6)
        [Φ(t, t_a); R(t) Φ(t, t_a)] of each sample: its state and acceleration per unit state leaving its
        arc's start t_a (R the model's acceleration rows).
    h, wh : ndarray, shape (A,)
        Each arc's largest sample spacing (s) and largest phase step ν h.
    pairs : ndarray of int, shape (P,)
        Index of the first sample of every pair of consecutive samples on one arc.
    """

    model: object
    arcs: np.ndarray
    t: np.ndarray
    arc: np.ndarray
    first: np.ndarray
    last: np.ndarray
    prop: np.ndarray
    h: np.ndarray
    wh: np.ndarray
    pairs: np.ndarray

    @property
    def n_arcs(self) -> int:
        return len(self.arcs)


def coast_grid(model, arcs) -> CoastGrid:
    """The :class:`CoastGrid` of ``arcs`` (e.g. :func:`schedule_arcs`) for ``model``.

    Parameters
    ----------
    model : RelativeModel
    arcs : sequence of (float, float)
        Consecutive coast arcs, s (an arc (a, a) is the single epoch a).

    Returns
    -------
    CoastGrid
    """
    ts, idx, hs, whs = [], [], [], []
    for k, (ta, tb) in enumerate(arcs):
        t = coast_samples(model, ta, tb) if tb > ta else np.array([float(ta)])
        h, wh = _spacing(model, t)
        ts.append(t), idx.append(np.full(t.size, k)), hs.append(h), whs.append(wh)
    t = np.concatenate(ts)
    arc = np.concatenate(idx)
    starts = np.array([a for a, _ in arcs], dtype=float)
    sizes = np.array([x.size for x in ts])
    first = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    last = first + sizes - 1
    pairs = np.flatnonzero(arc[:-1] == arc[1:])
    phi = model.stm(t, starts[arc])
    prop = np.concatenate([phi, np.matmul(model.accel_rows(t), phi)], axis=1)
    return CoastGrid(model=model, arcs=np.array(arcs, dtype=float).reshape(-1, 2), t=t, arc=arc, first=first,
                     last=last, prop=np.ascontiguousarray(prop), h=np.array(hs), wh=np.array(whs), pairs=pairs)


def batch_approach(grid: CoastGrid, X: np.ndarray, tol: float = PATH_TOL, count: list | None = None):
    """The closest approach on every coast arc of many trajectories (module docstring).

    Parameters
    ----------
    grid : CoastGrid
    X : ndarray, shape (A, 6, n)
        Each trajectory's state leaving each arc's start (post-burn), one column per trajectory; finite.
    tol : float
        Relative tolerance of the proof, as :func:`closest_approach`.
    count : list of int, optional
        ``count[0]`` is increased by the points of the trajectories evaluated.

    Returns
    -------
    range, time, bound : ndarray, shape (A, n)
        Each arc's minimum range (length unit), its epoch (s) and the proven lower bound of the range on
        the arc (length unit).
    proven : ndarray of bool, shape (A, n)
        The bound holds (the bisection ended within its budget), as :attr:`ArcApproach.proven`.
    """
    X = np.asarray(X, dtype=float)
    A, _, n = X.shape
    out = [np.empty((A, n)) for _ in range(3)] + [np.empty((A, n), dtype=bool)]
    # Column groups of a size fixed by the grid alone: a trajectory's result depends on its group only.
    step = max(1, _BATCH_BYTES // (grid.t.size * 9 * 8))
    count = [0] if count is None else count
    for c0 in range(0, n, step):
        part = _batch_part(grid, X[:, :, c0 : c0 + step], tol, count)
        for o, v in zip(out, part):
            o[:, c0 : c0 + step] = v
    return tuple(out)


def _dot3(a, b):
    """Σ_i a_i b_i over axis 1 of length 3, in a fixed order (elementwise: a column's value never depends on
    the other columns)."""
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]


def _batch_part(grid: CoastGrid, X: np.ndarray, tol: float, count: list, retry: bool = True):
    """:func:`batch_approach` for one group of columns (``retry``: redo an unproven trajectory-arc alone)."""
    model = grid.model
    A, _, n = X.shape
    count[0] += grid.t.size * n
    t, first, p = grid.t, grid.first, grid.pairs
    starts = grid.arcs[:, 0]
    # [s; r̈](t) = [Φ(t, t_a); R(t) Φ(t, t_a)] x_a, (N, 9, n): one product per arc (or one stacked product of
    # all samples for a few columns).
    P = grid.prop
    if n < _FEW:
        S = np.matmul(P, X[grid.arc])
    else:
        S = np.empty((t.size, 9, n))
        flat = S.reshape(-1, n)
        for a in range(A):
            i0, i1 = first[a], grid.last[a] + 1
            np.matmul(P[i0:i1].reshape(-1, 6), X[a], out=flat[9 * i0 : 9 * i1])
    r, v, acc = S[:, :3], S[:, 3:6], S[:, 6:]
    f, d = _dot3(r, r), _dot3(r, v)  # ρ² and the range rate's numerator r·ṙ, (N, n)
    R, V, Acc = _sample_bounds(np.sqrt(np.maximum.reduceat(f, first, axis=0)),
                               np.sqrt(np.maximum.reduceat(_dot3(v, v), first, axis=0)),
                               np.sqrt(np.maximum.reduceat(_dot3(acc, acc), first, axis=0)),
                               grid.h[:, None], grid.wh[:, None])
    M = V**2 + R * Acc  # −g'' ≤ M on each arc, g = −ρ²/2 (module docstring), (A, n)
    pa = grid.arc[p]
    hp = (t[p + 1] - t[p])[:, None]
    Mp = M[pa]

    def coast(tm, g):  # the states of trajectory-arcs g (flat index a·n + column) at epochs tm
        if not np.size(tm):
            return np.empty((0, 6))
        count[0] += np.size(tm)
        a, c = np.divmod(g, n)
        return np.einsum("kij,kj->ki", model.stm(tm, starts[a]), X[a, :, c])

    # Brackets d < 0 ≤ d' of a minimum that could lie below the arc's lowest sample (the others cannot hold
    # the arc's minimum: ρ² ≥ min(ρ_a², ρ_b²) − M h²/4 on a pair), refined together.
    f_low = np.minimum.reduceat(f, first, axis=0)
    br = (d[p] < 0.0) & (d[p + 1] >= 0.0) & (np.minimum(f[p], f[p + 1]) - Mp * hp**2 / 4 <= f_low[pa])
    bi, bc = np.nonzero(br)
    bg = pa[bi] * n + bc

    def rate_at(tm, which):
        s = coast(tm, bg[which])
        return _dot3(s[:, :3], s[:, 3:])

    def f_at(tm, which):
        s = coast(tm, bg[which])[:, :3]
        return _dot3(s, s)

    d0, d1 = d[p[bi], bc], d[p[bi] + 1, bc]
    roots = refine_roots(rate_at, t[p[bi]], t[p[bi] + 1], d0, d1)
    ab = grid.arcs[pa[bi]]
    polished = polish_minima(f_at, model, roots, (d1 - d0) / (t[p[bi] + 1] - t[p[bi]]), ab[:, 0], ab[:, 1])
    every = np.arange(roots.size)
    # Candidates: both ends of every arc, then the roots in time order, then their polished epochs; the
    # first lowest is the minimum.
    G = A * n
    cf = np.concatenate([f[first].ravel(), f[grid.last].ravel(), f_at(roots, every), f_at(polished, every)])
    ct = np.concatenate([np.repeat(t[first], n), np.repeat(t[grid.last], n), roots, polished])
    cg = np.concatenate([np.arange(G), np.arange(G), bg, bg])
    order = np.lexsort((cf, cg))
    best = order[np.searchsorted(cg[order], np.arange(G))]
    f_min, t_min = cf[best], ct[best]
    rmin = np.sqrt(f_min)
    worst = -0.5 * rmin**2
    lim = tol * np.maximum(rmin, _FLOOR * R.ravel()) ** 2
    worst0 = worst.copy()

    def g_at(tm, g):
        s = coast(tm, g)[:, :3]
        return -0.5 * _dot3(s, s)

    pg = (pa[:, None] * n + np.arange(n)[None, :]).ravel()
    # The budget grows with the pairs (a proof takes about 0.1 evaluation per pair), bounding the work and
    # memory a pathological trajectory can take from the others.
    t_seen, g_seen, grp_seen = [], [], []
    bound, _ = bisect_bound(g_at, np.repeat(t[p], n), np.repeat(t[p + 1], n), (-0.5 * f[p]).ravel(),
                            (-0.5 * f[p + 1]).ravel(), Mp.ravel(), worst, lim, t_seen, g_seen, 0, group=pg,
                            max_evals=_MAX_EVALS + 8 * pg.size, seen_groups=grp_seen)
    bound = np.where(np.isneginf(bound), worst0, bound)  # an arc of one epoch: its value
    rng, tim = rmin.copy(), t_min.copy()
    # The bisection found a lower range than the refined minima (two zeros of the range rate between two
    # samples): refine about it, from that trajectory-arc's samples and bisection points.
    lower_found = np.flatnonzero(worst > worst0)
    if lower_found.size:
        ts_all, gs_all, gr_all = (np.concatenate(v) for v in (t_seen, g_seen, grp_seen))
        for g in lower_found:
            a, c = divmod(int(g), n)
            mine = gr_all == g
            ts = np.concatenate([t[first[a] : grid.last[a] + 1], ts_all[mine]])
            gs = np.concatenate([-0.5 * f[first[a] : grid.last[a] + 1, c], gs_all[mine]])
            order = np.argsort(ts, kind="stable")
            ts, gs = ts[order], gs[order]

            def rate_g(tm, g=g):
                s = coast(tm, np.full(np.size(tm), g))
                return _dot3(s[:, :3], s[:, 3:])

            def f_g(tm, g=g):
                return -2.0 * g_at(tm, np.full(np.size(tm), g))

            extra = np.concatenate([ts[[int(np.argmax(gs))]], refine_minima(rate_g, ts, rate_g(ts), f_g, model)])
            fx = f_g(extra)
            j = int(np.argmin(fx))
            if fx[j] < f_min[g]:
                rng[g], tim[g] = math.sqrt(fx[j]), float(extra[j])
    proven = bound <= -0.5 * rng**2 + lim
    lower = np.minimum(np.sqrt(np.maximum(0.0, -2.0 * bound)), rng)
    # A proof that did not close within the budget the trajectory-arcs share is redone alone, with its own.
    if retry and G > 1:
        for g in np.flatnonzero(~proven):
            a, c = divmod(int(g), n)
            one = _batch_part(coast_grid(model, [tuple(grid.arcs[a])]), X[a : a + 1, :, c : c + 1], tol, count,
                              retry=False)
            rng[g], tim[g], lower[g], proven[g] = (float(v[0, 0]) for v in one)
    return rng.reshape(A, n), tim.reshape(A, n), lower.reshape(A, n), proven.reshape(A, n)
