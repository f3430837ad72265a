"""Inequality constraints evaluated on a plan itself: burn caps, component bounds, path constraints.

Everything here is measured in the scenario's units on the plan (its Δv and
its propagated trajectory), independently of any solver's scaled problem.

Path constraints on an interval are checked on the continuous trajectory.
g(t) = g(r(t)) is the constraint's violation (> 0 where broken,
:meth:`PathConstraint.violation`).  Between burns r(t) is a CW coast, so on
each coast arc, between two epochs t_a < t_b,

    g(t) ≤ max(g(t_a), g(t_b)) + M (t_b − t_a)² / 8,    M = s_g · max ‖r̈‖,

because g is the maximum of linear functionals of r whose norms are at most
s_g (1 for half-spaces and boxes, 1 + cos α for a cone,
:attr:`PathConstraint.support_norm`), each of which obeys the interpolation
bound of a function with |f''| ≤ M.  ‖r̈‖ on the arc is bounded by its
largest sampled value times 1 + (ωh)² (r̈ is itself a CW coast, so it varies
by at most that much between samples h apart).  :func:`check_path` samples
every arc, bisects only the sample pairs whose bound exceeds the tolerance,
and so either proves ``g ≤ tol · scale`` on the whole interval or finds the
epochs where it is not; either way it locates the worst value of g (the
margin, or the worst violation) to within ``tol · scale``: the bound of every
pair ends at most that far above the worst value found.  ``scale`` is the size of the constrained quantity:
the larger of the constraint's own size (its offset or box bounds) and the
largest value of that quantity on the interval (|n̂·r| for a half-space, the
bounded coordinates for a box, ‖r‖ for a cone; :meth:`PathConstraint.quantity`).

Position is continuous at an impulse (only the velocity jumps), so g is
continuous; its second derivative jumps, which is why arcs end at burns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._arrays import sorted_unique
from ..assembly._conditioning import length_scale
from .._errors import RpoplanError, SolverError

__all__ = [
    "INEQUALITY_TOL",
    "PATH_TOL",
    "PathCheck",
    "InequalityError",
    "path_epochs",
    "span_epochs",
    "coast_arcs",
    "schedule_arcs",
    "path_scale",
    "check_path",
    "check_paths",
    "bisect_bound",
    "burn_limit_rows",
    "burn_violations",
    "check_burn_limits",
]

#: Largest violation of a cap, bound or path constraint at an epoch the solver was given,
#: relative to the constrained quantity (interior-point back-ends at their default
#: tolerances stay below 1e-5 on the bundled problems; first-order ones may not).
INEQUALITY_TOL = 1e-4

#: Largest violation of a path constraint anywhere on its interval, relative to its scale.
PATH_TOL = 1e-6

# Sampling of an interval before bisection: at least this many samples per orbit and per arc.
_PER_REV = 128
_PER_ARC = 16
# Bisection levels and evaluations per check (beyond: not proven, reported as such).
_MAX_LEVELS = 30
_MAX_EVALS = 200_000
# Epochs of the worst violations returned for the convex refinement.
_MAX_NEW_EPOCHS = 4


class InequalityError(RpoplanError, ValueError):
    """A plan breaks an inequality constraint (a burn cap, a component bound, a path constraint)."""


@dataclass(frozen=True)
class PathCheck:
    """A path constraint evaluated on a plan.

    Attributes
    ----------
    label, kind : str
    interval : (float, float)
        s; start = end for an instant.
    worst : float
        Largest violation g found (length unit; ≤ 0 when met, its magnitude the margin).
    time : float
        Epoch of ``worst``, s.
    scale : float
        The constrained quantity's size (length unit) the tolerance is relative to.
    bound : float
        Proven upper bound of g on the interval (length unit); = worst at an instant.
    tol : float
        Relative tolerance.
    epochs : tuple of float
        Epochs of the violations above tolerance (for the convex refinement).
    evaluations : int
        Points of the trajectory evaluated.
    """

    label: str
    kind: str
    interval: tuple[float, float]
    worst: float
    time: float
    scale: float
    bound: float
    tol: float
    epochs: tuple[float, ...] = ()
    evaluations: int = 0

    @property
    def margin(self) -> float:
        """−worst: how far inside the constraint the plan stays (length unit; < 0 when broken)."""
        return -self.worst

    @property
    def ok(self) -> bool:
        """The violation found is within tolerance."""
        return self.worst <= self.tol * self.scale

    @property
    def proven(self) -> bool:
        """g ≤ tol · scale is proven on the whole interval (module docstring)."""
        return self.bound <= self.tol * self.scale

    def to_dict(self) -> dict:
        """The check as JSON-ready values (``docs/json.md``).

        Returns
        -------
        data : dict
            ``label``, ``kind``, ``from`` and ``to`` (s), ``worst``, ``margin``, ``scale`` and ``bound`` (length
            unit), ``time`` (s), ``relative`` (worst / scale), ``proven`` and ``ok``.
        """
        return {"label": self.label, "kind": self.kind, "from": self.interval[0], "to": self.interval[1],
                "worst": self.worst, "time": self.time, "margin": self.margin, "scale": self.scale,
                "relative": self.worst / self.scale, "bound": self.bound, "proven": self.proven, "ok": self.ok}


def path_epochs(p, scenario) -> np.ndarray:
    """The epochs at which a path constraint is first enforced by the convex methods.

    An instant: its time.  An interval: ``p.samples`` epochs evenly spaced in the
    model's phase (in time on a circular orbit), default 16 per revolution (at
    least 9, at most 2000), plus every burn epoch inside it (:func:`span_epochs`).

    Parameters
    ----------
    p : PathConstraint
    scenario : Scenario
        Gives the model (its phase) and the burn epochs (the grid-expanded scenario on a grid).

    Returns
    -------
    epochs : ndarray, shape (k,)
        Sorted, unique absolute epochs, s, from the start to the end of the interval.
    """
    a, b = p.interval
    return span_epochs(scenario, a, b, p.samples)


def span_epochs(scenario, a: float, b: float, samples: int | None = None) -> np.ndarray:
    """Epochs evenly spaced in the model's phase over [a, b] plus every burn epoch strictly inside.

    Parameters
    ----------
    scenario : Scenario
        Gives the model (its phase) and the burn epochs.
    a, b : float
        The span, s (one epoch, ``a``, when b ≤ a).
    samples : int, optional
        Number of evenly spaced epochs; default 16 per revolution of the phase, at least 9, at most 2000.

    Returns
    -------
    epochs : ndarray, shape (k,)
        Sorted, unique absolute epochs, s, from ``a`` to ``b``.
    """
    if b <= a:
        return np.array([a])
    model = scenario.model
    if samples is not None:
        n = samples
    else:
        n = int(min(2000, max(9, math.ceil(16 * model.phase_span(a, b) / (2 * math.pi)) + 1)))
    inside = [bt.time for bt in scenario.burns if a < bt.time < b]
    return sorted_unique(np.concatenate([model.sample(a, b, n), inside]))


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
    return schedule_arcs(a, b, [bt.time for bt in plan.burns if bt.magnitude > 0.0])


def schedule_arcs(a: float, b: float, burn_times) -> list[tuple[float, float]]:
    """The coast arcs between epochs a and b of a burn schedule: cut at every burn strictly inside.

    Parameters
    ----------
    a, b : float
        The interval, s.
    burn_times : iterable of float
        The burns' epochs, s.

    Returns
    -------
    arcs : list of (float, float)
        Consecutive (start, end) epochs, s, covering [a, b] (one arc (a, a) when b ≤ a).
    """
    if b <= a:
        return [(a, a)]
    cuts = sorted({a, b} | {float(t) for t in burn_times if a < t < b})
    return list(zip(cuts[:-1], cuts[1:]))


def _positions(plan, times):
    return plan.trajectory(times=np.asarray(times, dtype=float)).states


def path_scale(p, largest: float, scenario) -> float:
    """The scale a path constraint's violation is measured against (module docstring).

    Parameters
    ----------
    p : PathConstraint
    largest : float
        The largest value of the constrained quantity where it is checked (:meth:`PathConstraint.quantity`),
        length unit.
    scenario : Scenario
        Gives the floor, 1e-12 of its length scale (:func:`rpoplan.assembly.length_scale`).

    Returns
    -------
    scale : float
        ``max(largest, p.size(), 1e-12 L)``, length unit, > 0.
    """
    return max(float(largest), p.size(), 1e-12 * length_scale(scenario))


def check_path(plan, p, *, tol: float = PATH_TOL) -> PathCheck:
    """Worst violation of a path constraint on a plan and a proof (or not) that it holds (module docstring).

    Parameters
    ----------
    plan : Plan
    p : PathConstraint
    tol : float
        Tolerance on the violation, relative to the constrained quantity's scale.

    Returns
    -------
    check : PathCheck
        ``worst`` violation (length unit, ≤ 0 when met) and its ``time`` (s),
        the proven ``bound`` on the interval, ``scale`` and the ``epochs`` of the
        violations above tolerance; the bisection stops after 30 levels or
        200 000 evaluations, and then ``proven`` may be False.
    """
    a, b = p.interval
    if b == a:
        r = _positions(plan, [a])[0, :3]
        g = float(p.violation(r))
        scale = path_scale(p, p.quantity(r), plan.scenario)
        return PathCheck(p.label, p.kind, (a, b), g, a, scale, g, tol, (a,) if g > tol * scale else (), 1)
    model = plan.scenario.model
    T0, T1, G0, G1, Ms, t_seen, g_seen, rmax = [], [], [], [], [], [], [], 0.0
    for ta, tb in coast_arcs(plan, a, b):
        # _PER_REV samples per revolution of the model's phase: equal steps of ν·h, ν the local rate.
        n = max(_PER_ARC, int(math.ceil(model.phase_span(ta, tb) * _PER_REV / (2 * math.pi)))) + 1
        t = model.sample(ta, tb, n)
        S = _positions(plan, t)
        g = p.violation(S[:, :3])
        acc = np.einsum("kij,kj->ki", model.accel_rows(t), S)  # r̈ of the coast at each sample
        # With the local rate ν, r̈ varies by at most (νh)² between samples.
        nu = np.asarray(model.local_rate(t), dtype=float)
        wh = float(np.max(np.maximum(nu[1:], nu[:-1]) * np.diff(t)))
        M = p.support_norm * float(np.linalg.norm(acc, axis=1).max()) * (1.0 + wh**2)
        T0.append(t[:-1]), T1.append(t[1:]), G0.append(g[:-1]), G1.append(g[1:]), Ms.append(np.full(n - 1, M))
        t_seen.append(t), g_seen.append(g)
        rmax = max(rmax, float(p.quantity(S[:, :3]).max()))
    ta, tb, ga, gb, M = (np.concatenate(v) for v in (T0, T1, G0, G1, Ms))
    scale = path_scale(p, rmax, plan.scenario)
    lim = tol * scale
    evals = sum(x.size for x in t_seen)
    worst = float(max(float(g.max()) for g in g_seen))
    bound, evals = bisect_bound(lambda tm: p.violation(_positions(plan, tm)[:, :3]), ta, tb, ga, gb, M,
                                worst, lim, t_seen, g_seen, evals)
    found_t, found_g = np.concatenate(t_seen), np.concatenate(g_seen)
    k = int(np.argmax(found_g))
    worst, t_worst = float(found_g[k]), float(found_t[k])
    bound = max(bound, worst)
    epochs: list[float] = []
    if worst > lim:
        sep = (b - a) / 1000.0
        for i in np.argsort(found_g)[::-1]:
            if found_g[i] <= lim or len(epochs) >= _MAX_NEW_EPOCHS:
                break
            if all(abs(found_t[i] - e) > sep for e in epochs):
                epochs.append(float(found_t[i]))
    return PathCheck(p.label, p.kind, (a, b), worst, t_worst, scale, float(bound), tol, tuple(epochs), evals)


def bisect_bound(evaluate, ta, tb, ga, gb, M, worst, lim, t_seen: list | None, g_seen: list | None,
                 evals: int, *, group=None, max_evals: int = _MAX_EVALS, seen_groups: list | None = None):
    """Bound the maximum of g on sample pairs by bisection with a curvature bound (module docstring).

    On a pair (t_a, t_b) with g'' ≥ −M, ``g ≤ max(g(t_a), g(t_b)) + M (t_b − t_a)² / 8``.  Pairs whose
    bound cannot hide a value more than ``lim`` above the worst value found (and, while no violation
    above ``lim`` is found, whose bound also proves ``g ≤ lim``) are done; the others are halved, for at
    most 30 levels or ``max_evals`` evaluations (200 000 by default).

    With ``group`` the pairs belong to independent functions (e.g. one per sample of a sweep and coast
    arc): ``worst`` and ``lim`` are then arrays with one entry per function, each pair is judged against
    its own function's, and the bound is returned per function.

    Parameters
    ----------
    evaluate : callable
        g at an array of epochs; with ``group``, ``evaluate(epochs, group)`` (the function of each epoch).
    ta, tb, ga, gb, M : ndarray, shape (k,)
        The pairs: their epochs (s), g at them, and M (g's units / s²).
    worst : float, or ndarray (G,) with ``group``
        Largest g found so far (updated in place with ``group``).
    lim : float, or ndarray (G,) with ``group``
        The tolerance on g (g's units).
    t_seen, g_seen : list of ndarray or None
        Appended to: every epoch evaluated and its g (None: not kept).
    evals : int
        Evaluations so far.
    group : ndarray of int, shape (k,), optional
        The function (index into ``worst`` and ``lim``) of each pair.
    max_evals : int
        Evaluations after which the bisection stops (its bound is then not proven).
    seen_groups : list of ndarray, optional
        With ``group``: appended to with the function of every epoch appended to ``t_seen``.

    Returns
    -------
    bound : float, or ndarray (G,) with ``group``
        An upper bound of g over every pair (proven when all pairs were done), g's units
        (−inf for a function without pairs).
    evals : int
        Evaluations after the bisection.
    """
    grouped = group is not None
    if grouped:
        worst = np.asarray(worst, dtype=float)
        lim = np.asarray(lim, dtype=float)
        grp = np.asarray(group, dtype=np.intp)
    else:
        worst = np.array([float(worst)])
        lim = np.array([float(lim)])
        grp = np.zeros(np.shape(ta), dtype=np.intp)
        ev = evaluate

        def evaluate(tm, _g):
            return ev(tm)

    bound = np.full(worst.shape, -math.inf)

    def threshold():
        # While no violation above lim is found, a pair is done only when it also proves g ≤ lim.
        return np.where(worst > lim, worst + lim, np.minimum(lim, worst + lim))

    for _ in range(_MAX_LEVELS + 1):
        bnd = np.maximum(ga, gb) + M * (tb - ta) ** 2 / 8
        done = bnd <= threshold()[grp]
        if done.any():
            np.maximum.at(bound, grp[done], bnd[done])
        if done.all() or evals > max_evals:
            if not done.all():
                np.maximum.at(bound, grp[~done], bnd[~done])
            break
        ta, tb, ga, gb, M, grp = (v[~done] for v in (ta, tb, ga, gb, M, grp))
        tm = 0.5 * (ta + tb)
        gm = np.asarray(evaluate(tm, grp), dtype=float)
        evals += tm.size
        if t_seen is not None:
            t_seen.append(tm), g_seen.append(gm)
            if seen_groups is not None:
                seen_groups.append(grp)
        np.maximum.at(worst, grp, gm)
        ta, tb = np.concatenate([ta, tm]), np.concatenate([tm, tb])
        ga, gb = np.concatenate([ga, gm]), np.concatenate([gm, gb])
        M, grp = np.concatenate([M, M]), np.concatenate([grp, grp])
    else:
        np.maximum.at(bound, grp, np.maximum(ga, gb) + M * (tb - ta) ** 2 / 8)
    return (bound, evals) if grouped else (float(bound[0]), evals)


def check_paths(plan, paths, *, tol: float = PATH_TOL) -> list[PathCheck]:
    """:func:`check_path` for each path constraint.

    Parameters
    ----------
    plan : Plan
    paths : iterable of PathConstraint
    tol : float
        Relative tolerance (:func:`check_path`).

    Returns
    -------
    checks : list of PathCheck
        One per constraint, in the order of ``paths``.
    """
    return [check_path(plan, p, tol=tol) for p in paths]


def burn_limit_rows(scenario, dv_vectors) -> tuple[list[str], np.ndarray, np.ndarray, list[str]]:
    """Every cap and bound of ``scenario``'s burns evaluated on Δv vectors (n_burns, 3): the one definition.

    Violations are positive when broken, in length unit / s: a cap
    ``‖Δv_k‖ ≤ c`` gives ``‖Δv_k‖ − c`` (scale c); bounds
    ``lo ≤ Δv_{k,i} ≤ hi`` give ``max(lo − Δv, Δv − hi)``, scale the largest of
    |lo|, |hi|, ‖Δv_k‖ and the problem's own speed L·ω (an absolute floor, so
    zero-width bounds ``[0, 0]`` are judged against the problem's speeds, not
    against zero).

    Parameters
    ----------
    scenario : Scenario
    dv_vectors : array_like, shape (n_burns, 3)
        Δv of each burn of ``scenario``, length unit/s.

    Returns
    -------
    families : list of str
        ``"max_dv"`` or ``"bounds"`` per row (a burn's cap first, then its bounds per axis).
    violation : ndarray, shape (r,)
        Length unit/s, > 0 where broken.
    scale : ndarray, shape (r,)
        Length unit/s, the size each violation is judged against.
    burns : list of str
        The burn name of each row.
    """
    floor = length_scale(scenario) * scenario.omega
    V = np.asarray(dv_vectors, dtype=float)
    fam, viol, scale, burn = [], [], [], []
    for k, b in enumerate(scenario.burns):
        mag = float(np.linalg.norm(V[k]))
        if b.max_dv is not None:
            fam.append("max_dv"), viol.append(mag - b.max_dv), scale.append(b.max_dv), burn.append(b.name)
        for axis, (lo, hi) in b.bounds.items():
            v = float(V[k, axis])
            fam.append("bounds"), viol.append(max(lo - v, v - hi))
            scale.append(max(abs(lo), abs(hi), mag, floor)), burn.append(b.name)
    return fam, np.array(viol), np.array(scale), burn


def burn_violations(plan) -> dict[str, tuple[float, float, str]]:
    """Worst violation (relative to its scale) of the burn caps and of the component bounds of a plan.

    Parameters
    ----------
    plan : Plan

    Returns
    -------
    worst : dict of str to (float, float, str)
        Family (``"max_dv"``, ``"bounds"``, only those the scenario has) →
        (violation, scale, burn name) of the row with the largest
        violation/scale; violation and scale in length unit/s (:func:`burn_limit_rows`).
    """
    sc = plan.system.scenario
    fam, viol, scale, burn = burn_limit_rows(sc, np.array([b.dv for b in plan.burns]).reshape(-1, 3))
    out: dict[str, tuple[float, float, str]] = {}
    for f, v, s, b in zip(fam, viol, scale, burn):
        prev = out.get(f)
        if prev is None or v / s > prev[0] / prev[1]:
            out[f] = (float(v), float(s), b)
    return out


def check_burn_limits(plan, *, solver: str | None = None, status: str | None = None,
                      tol: float = INEQUALITY_TOL, method_hint: str | None = None) -> dict[str, float]:
    """Raise when a plan breaks a cap or a bound by more than ``tol`` (relative); return family → violation.

    Parameters
    ----------
    plan : Plan
    solver, status : str, optional
        The back-end and its status, for the message.
    tol : float
        Largest accepted violation relative to its scale (:func:`burn_limit_rows`).
    method_hint : str, optional
        Replaces the solver advice in the message (e.g. for the exact method).

    Returns
    -------
    violations : dict of str to float
        Family (``"max_dv"``, ``"bounds"``, those the scenario has) → the
        violation of its worst row (largest violation/scale,
        :func:`burn_violations`), length unit/s; ≤ ``tol`` · scale, negative
        when met with a margin.

    Raises
    ------
    SolverError
        A violation above tolerance, without ``method_hint`` (a back-end's answer).
    InequalityError
        A violation above tolerance, with ``method_hint``.
    """
    viol = burn_violations(plan)
    bad = {k: v for k, v in viol.items() if v[0] > tol * v[1]}
    if bad:
        worst = max(bad, key=lambda k: bad[k][0] / bad[k][1])
        v, s, burn = bad[worst]
        u = plan.scenario.length_unit
        who = f"{solver or 'the back-end'} returned {status!r} but its plan" if method_hint is None else "the plan"
        advice = method_hint or "tighten the back-end's tolerances (solver_options) or use CLARABEL"
        err = (SolverError if method_hint is None else InequalityError)
        msg = (f"{who} breaks {worst} of burn {burn} by {v:.3g} {u}/s ({v / s:.1e} of the constrained quantity,"
               f" tolerance {tol:.0e}); {advice}")
        raise err(msg, solver=solver, status=status) if err is SolverError else err(msg)
    return {k: v[0] for k, v in viol.items()}
