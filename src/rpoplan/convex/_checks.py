"""Check a solved plan against its inequality constraints, in the scenario's units.

The back-end's own tolerances apply to its scaled problem; a first-order
method at default settings can return "optimal" for a point that is tens of
feet outside an approach cone.  These checks evaluate every burn cap, bound and
path constraint on the plan itself (Δv from the plan, positions by propagating
it), independent of cvxpy.
"""

from __future__ import annotations

import math

import numpy as np

from .._errors import SolverError

__all__ = ["inequality_violations", "check_inequalities", "INEQUALITY_TOL"]

#: Largest accepted violation, relative to the size of the constrained quantity
#: (the cap, the bound's |Δv| scale, or the position's norm).  Interior-point
#: back-ends at their default tolerances stay below 1e-5 on the bundled problems.
INEQUALITY_TOL = 1e-4


def inequality_violations(plan, path=()) -> dict[str, tuple[float, float]]:
    """Each inequality family's worst violation: label → (violation, scale).

    Violations are positive when the constraint is broken, in the scenario's
    length unit (path constraints) or length unit per second (caps, bounds):

    * cap ``‖Δv_k‖ ≤ c``: ``‖Δv_k‖ − c``; scale ``c``;
    * bounds ``lo ≤ Δv_k,i ≤ hi``: ``max(lo − Δv, Δv − hi)``; scale the larger of |lo|, |hi|, |Δv|;
    * cone ``‖r‖ cos α ≤ â · r``: ``‖r‖ cos α − â · r``; scale ``‖r‖``;
    * keep-out ``n̂ · r ≥ offset``: ``offset − n̂ · r``; scale ``max(‖r‖, |offset|)``;
    * box ``lower ≤ r ≤ upper``: the largest excess over the bounds; scale ``‖r‖`` or the box size.
    """
    out: dict[str, tuple[float, float]] = {}

    def keep(label, v, scale):
        prev = out.get(label)
        if prev is None or v / max(scale, 1e-300) > prev[0] / max(prev[1], 1e-300):
            out[label] = (float(v), float(max(scale, 1e-300)))

    burns = plan.system.scenario.burns
    for b, br in zip(burns, plan.burns):
        if b.max_magnitude is not None:
            keep("max_dv", br.magnitude - b.max_magnitude, b.max_magnitude)
        for axis, (lo, hi) in b.bounds.items():
            v = float(br.dv[axis])
            keep("bounds", max(lo - v, v - hi), max(abs(lo), abs(hi), abs(v)))
    if path:
        pos = plan.trajectory(times=[p.time for p in path]).states[:, :3]
        for p, r in zip(path, pos):
            nr = float(np.linalg.norm(r))
            label = f"path {p.label} ({p.kind})"
            if p.kind == "cone":
                keep(label, nr * math.cos(p.half_angle) - float(p.axis @ r), nr)
            elif p.kind == "keep_out":
                keep(label, p.offset - float(p.normal @ r), max(nr, abs(p.offset)))
            else:
                ex = []
                if p.lower is not None:
                    ex.append(np.max(p.lower - r))
                if p.upper is not None:
                    ex.append(np.max(r - p.upper))
                size = [nr] + [float(np.abs(v).max()) for v in (p.lower, p.upper) if v is not None]
                keep(label, max(ex), max(size))
    return out


def check_inequalities(plan, path=(), *, solver: str | None = None, status: str | None = None,
                       tol: float = INEQUALITY_TOL) -> dict[str, float]:
    """Raise :class:`SolverError` when a plan breaks an inequality by more than ``tol`` (relative).

    Returns label → violation (units as in :func:`inequality_violations`) for ``plan.info``.
    """
    viol = inequality_violations(plan, path)
    bad = {k: v for k, v in viol.items() if v[0] > tol * v[1]}
    if bad:
        worst = max(bad, key=lambda k: bad[k][0] / bad[k][1])
        v, s = bad[worst]
        u = plan.scenario.length_unit
        unit = f"{u}/s" if worst in ("max_dv", "bounds") else u
        raise SolverError(
            f"{solver or 'the back-end'} returned {status!r} but its plan breaks {worst} by {v:.3g} {unit}"
            f" ({v / s:.1e} of the constrained quantity, tolerance {tol:.0e})"
            + (f"; also {', '.join(k for k in bad if k != worst)}" if len(bad) > 1 else "")
            + "; tighten the back-end's tolerances (solver_options) or use CLARABEL",
            solver=solver,
            status=status,
        )
    return {k: v[0] for k, v in viol.items()}
