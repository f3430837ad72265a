"""Keep-out ellipsoids checked on the continuous trajectory, and their separating half-spaces.

A zone is q(r) = ‖A (r − c)‖ < 1 (:class:`rpoplan.scenario.KeepOutZone`).  On
a coast arc the check bounds g(t) = 1 − q(r(t))² (> 0 inside) with the
bisection of the path constraints (:func:`rpoplan.plans.bisect_bound`): with
d = A (r − c),

    g'' = −2 ‖A ṙ‖² − 2 d · A r̈ ≥ −2 (V² + R·Acc) / a_min²,

a_min the smallest semi-axis (‖A‖ = 1/a_min) and R, V, Acc the bounds of
‖r − c‖, ‖ṙ‖, ‖r̈‖ on the arc from its samples
(:func:`rpoplan.plans.coast_bounds`).  It proves g ≤ tol on the arc or finds
where it is not, and locates the smallest q to ``tol``.

The margin reported is a_min (q_min − 1): a point with q ≥ 1 + δ/a_min is
at least δ from the ellipsoid (the support function of qE exceeds E's by
(q − 1) h_E(u) ≥ (q − 1) a_min), so a positive margin is a proven Euclidean
clearance; for a sphere it is the distance to its surface.

The convex restriction (Breger & How 2008, §III): q(r) ≥ n̂ · A (r − c)
for any unit n̂ (Cauchy–Schwarz), so the half-space n̂ · A (r − c) ≥ 1,
n̂ = d̄/‖d̄‖ at a predicted position r̄, lies outside the zone: a plan that
meets it at an epoch is outside there.  A predicted position already outside
meets its own half-space, so the previous plan stays feasible and the
iteration's cost does not increase once a plan is outside.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..plans import PATH_TOL, bisect_bound, coast_arcs, coast_bounds, coast_function, coast_samples, horizon_end

__all__ = ["KeepOutCheck", "check_zone", "check_keep_out", "separating_halfspace"]


@dataclass(frozen=True)
class KeepOutCheck:
    """A keep-out zone evaluated on a trajectory.

    Attributes
    ----------
    label : str
    interval : (float, float)
        s.
    factor : float
        Smallest q = ‖A (r − c)‖ found (< 1: inside), dimensionless.
    time : float
        Its epoch, s.
    size : float
        The zone's smallest semi-axis a_min (length unit).
    bound : float
        Proven upper bound of g = 1 − q² on the interval.
    tol : float
        Tolerance on g.
    epochs : tuple of float
        Epochs where g > tol (worst first, for the convex iteration).
    evaluations : int
    """

    label: str
    interval: tuple[float, float]
    factor: float
    time: float
    size: float
    bound: float
    tol: float
    epochs: tuple[float, ...] = ()
    evaluations: int = 0

    @property
    def margin(self) -> float:
        """a_min (q_min − 1), length unit: a proven clearance when > 0 (module docstring)."""
        return self.size * (self.factor - 1.0)

    @property
    def ok(self) -> bool:
        """Outside the zone to tolerance: 1 − q_min² ≤ tol."""
        return 1.0 - self.factor**2 <= self.tol

    @property
    def proven(self) -> bool:
        """g ≤ tol proven on the whole interval."""
        return self.bound <= self.tol

    def to_dict(self) -> dict:
        """The zone's check as JSON-ready values (``docs/json.md``).

        Returns
        -------
        data : dict
            ``label``, ``from`` and ``to`` (s), ``factor`` (dimensionless), ``margin`` (length unit), ``time`` (s),
            ``bound``, ``proven`` and ``ok``.
        """
        return {"label": self.label, "from": self.interval[0], "to": self.interval[1], "factor": self.factor,
                "margin": self.margin, "time": self.time, "bound": self.bound, "proven": self.proven, "ok": self.ok}


def check_zone(model, arcs, zone, *, label: str | None = None, tol: float = PATH_TOL,
               max_epochs: int = 8) -> KeepOutCheck:
    """Smallest q of a zone over coast arcs and a proof (or not) that the arcs stay outside (module docstring).

    Parameters
    ----------
    model : RelativeModel
    arcs : sequence of (float, float, callable)
        (t_a, t_b, states): each arc's epochs and its coasting states as a function of epochs in [t_a, t_b].
    zone : KeepOutZone
    label : str, optional
        Default the zone's label.
    tol : float
        Tolerance on g = 1 − q².
    max_epochs : int
        Most epochs of violation returned.

    Returns
    -------
    KeepOutCheck
    """
    T0, T1, G0, G1, Ms, t_seen, g_seen, fns = [], [], [], [], [], [], [], []
    for ta, tb, states in arcs:
        t = coast_samples(model, ta, tb) if tb > ta else np.array([ta])
        S = states(t)
        g = 1.0 - zone.factor(S[:, :3]) ** 2
        t_seen.append(t), g_seen.append(g)
        if t.size < 2:
            continue
        R, V, Acc = coast_bounds(model, t, S, zone.centre)
        M = 2.0 * (V**2 + R * Acc) / zone.size**2
        T0.append(t[:-1]), T1.append(t[1:]), G0.append(g[:-1]), G1.append(g[1:]), Ms.append(np.full(t.size - 1, M))
        fns.append((ta, tb, states))
    worst = float(max(float(g.max()) for g in g_seen))
    evals = sum(x.size for x in t_seen)
    bound = worst
    if T0:
        def g_at(tm):
            out = np.empty(tm.size)
            for ta, tb, states in fns:
                sel = (tm >= ta) & (tm <= tb)
                if sel.any():
                    out[sel] = 1.0 - zone.factor(states(tm[sel])[:, :3]) ** 2
            return out

        b, evals = bisect_bound(g_at, *(np.concatenate(v) for v in (T0, T1, G0, G1, Ms)), worst, tol, t_seen,
                                g_seen, evals)
        bound = max(bound, b)
    ft, fg = np.concatenate(t_seen), np.concatenate(g_seen)
    k = int(np.argmax(fg))
    epochs: list[float] = []
    span = max(arcs[-1][1] - arcs[0][0], 1.0)
    for i in np.argsort(fg)[::-1]:
        if fg[i] <= tol or len(epochs) >= max_epochs:
            break
        if all(abs(ft[i] - e) > span / 1000.0 for e in epochs):
            epochs.append(float(ft[i]))
    q = math.sqrt(max(0.0, 1.0 - float(fg[k])))
    return KeepOutCheck(label or zone.label, (float(arcs[0][0]), float(arcs[-1][1])), q, float(ft[k]), zone.size,
                        float(bound), tol, tuple(epochs), int(evals))


def check_keep_out(plan, zone, *, tol: float = PATH_TOL) -> KeepOutCheck:
    """A zone checked on a plan's trajectory over the zone's interval (:func:`check_zone`).

    Parameters
    ----------
    plan : Plan
    zone : KeepOutZone
    tol : float

    Returns
    -------
    KeepOutCheck
    """
    sc = plan.scenario
    a, b = zone.interval(sc.t0, horizon_end(sc))

    def states(times):
        return plan.trajectory(times=np.asarray(times, dtype=float)).states

    arcs = [(ta, tb, coast_function(sc.model, states, ta, tb)) for ta, tb in coast_arcs(plan, a, b)] \
        if b > a else [(a, a, states)]
    return check_zone(sc.model, arcs, zone, tol=tol)


def separating_halfspace(zone, r_bar, fallback=None) -> tuple[np.ndarray, float]:
    """The half-space n · r ≥ d (n unit) separating a predicted position from a zone (module docstring).

    n̂ · A (r − c) ≥ 1 with n̂ = A (r̄ − c)/‖A (r̄ − c)‖, written with the
    normal w = Aᵀ n̂ normalised: n = w/‖w‖, d = (1 + w · c)/‖w‖.

    Parameters
    ----------
    zone : KeepOutZone
    r_bar : array_like (3,)
        The predicted position, length unit.
    fallback : array_like (3,), optional
        The direction used when r̄ is the zone's centre (default: the zone's first axis).

    Returns
    -------
    n : ndarray (3,)
    d : float
        Length unit.
    """
    A = zone.matrix
    dbar = A @ (np.asarray(r_bar, dtype=float) - zone.centre)
    nd = float(np.linalg.norm(dbar))
    if nd <= 1e-12:
        u = np.asarray(fallback if fallback is not None else zone.axes[0], dtype=float)
        dbar, nd = A @ u, float(np.linalg.norm(A @ u))
    w = A.T @ (dbar / nd)
    nw = float(np.linalg.norm(w))
    return w / nw, float((1.0 + w @ zone.centre) / nw)
