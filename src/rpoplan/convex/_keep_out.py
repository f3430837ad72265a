"""Keep-out ellipsoids (and abort drifts) in the convex methods: the separating half-space iteration.

The zone is non-convex to stay out of.  Breger & How (2008), "Safe
trajectories for autonomous rendezvous of spacecraft", J. Guid. Control Dyn.
31(5), replace it at each epoch by the half-space tangent to the scaled
ellipsoid through the predicted position (:func:`rpoplan.safety.separating_halfspace`),
a sound restriction (any point of it is outside).  The iteration:

1. solve (without the zones, or with the last half-spaces);
2. check every zone on the continuous trajectory (and, with ``[safety]
   enforce = true``, every abort drift), adding the epochs of any violation
   to the enforced epochs;
3. linearise the half-spaces at the new trajectory, at every enforced epoch;
   re-solve; stop when the plan is outside on the continuous trajectory and
   its objective changed by less than :data:`CONVERGED` (relative).

Once a plan is outside at the enforced epochs it meets the next round's
half-spaces (they are tangent at its own positions), so the objective does
not increase from then on.  The epochs start at 16 per revolution of each
zone's interval (and of each drift) plus the burn epochs.
"""

from __future__ import annotations

import warnings

import cvxpy as cp
import numpy as np

from .._errors import SolverError
from ..assembly import position_maps
from ..plans import InequalityError, horizon_end
from ..plans._inequalities import span_epochs
from ..safety import abort_cases, check_keep_out, passive_safety, separating_halfspace
from ..safety import drift_states
from ..safety import check_zone
from ._paths import scaled_position

__all__ = ["drop_zone_rows", "hold_keep_out", "MAX_KEEP_OUT_ROUNDS", "CONVERGED"]

#: Most rounds of the separating half-space iteration.
MAX_KEEP_OUT_ROUNDS = 30
#: Relative change of the objective below which the iteration has converged.
CONVERGED = 1e-6


class KeepOutWarning(UserWarning):
    """The separating half-space iteration stopped before its objective converged (the plan is outside)."""


def _rows(model, epochs, zone, r_bar, keep_cols, s0, y, v_ref, label):
    """cvxpy rows n_j · r(t_j) ≥ d_j at the epochs, scaled like the path constraints' rows."""
    sc = model.system.scenario
    Pa, Pb = position_maps(sc, epochs)
    if keep_cols is not None:
        Pb = Pb * keep_cols[None, None, :]
    out = []
    for pa, pb, rb, t in zip(Pa, Pb, r_bar, epochs):
        n, d = separating_halfspace(zone, rb)
        row = n @ pb
        nb = float(np.linalg.norm(row))
        fixed = float(n @ (pa @ sc.s0))
        if nb * v_ref <= 1e-14 * max(abs(fixed), abs(d), 1.0):
            # No burn moves this point: a fixed position, outside or not.
            if fixed < d - 1e-9 * max(abs(d), 1.0) and zone.factor(pa @ sc.s0) < 1.0:
                raise InequalityError(
                    f"{label} enters keep-out zone {zone.label} at t = {t:.6g} s whatever the burns do (it"
                    " depends on the initial state only); move the zone, the initial state or the first burn")
            continue
        sig, rho = scaled_position(n @ pa, row, nb, s0, y, v_ref)
        out.append(rho >= sig * d)
    return out


def drop_zone_rows(model) -> None:
    """Remove the separating half-spaces of an earlier solve (a re-solve from another state starts, as the
    iteration requires, from the plan without the zones; half-spaces linearised at another trajectory would
    make its first point a needlessly restricted one, and the iteration would stop there)."""
    stale = [k for k in model.families if k.startswith(("keep-out ", "abort "))]
    if stale:
        for k in stale:
            del model.families[k]
        model.problem = cp.Problem(model.problem.objective,
                                   [model.equality] + [c for cs in model.families.values() for c in cs])


def hold_keep_out(model, plan, solve_paths):
    """Iterate the separating half-spaces until the plan stays outside every zone (module docstring).

    Parameters
    ----------
    model : ConvexModel
    plan : Plan
        The plan solved without the zones.
    solve_paths : callable
        () → Plan: solve the current problem (with the path constraints' refinement).

    Returns
    -------
    plan : Plan
        Outside every zone on the continuous trajectory; ``info.keep_out``,
        ``info.keep_out_rounds`` (and ``info.safety`` with passive safety) set.

    Raises
    ------
    InequalityError
        A zone still entered after :data:`MAX_KEEP_OUT_ROUNDS` rounds, or an abort drift that no burn can move.
    """
    sc = model.system.scenario
    zones = sc.extensions.get("keep_out", ())
    spec = sc.extensions.get("safety")
    enforce = spec is not None and spec.enforce
    chosen = [z for z in zones if not enforce or spec.zones is None or z.label in spec.zones]
    t_end = horizon_end(plan.scenario)
    epochs = {}
    for z in zones:
        a, b = z.interval(sc.t0, t_end)
        epochs[z.label] = span_epochs(sc, a, b)
    col_burn = model.system.col_burn
    prev = None
    for rounds in range(1, MAX_KEEP_OUT_ROUNDS + 1):
        checks = tuple(check_keep_out(plan, z) for z in zones)
        report = passive_safety(plan, spec, zones, rounds=rounds - 1) if spec is not None else None
        ok = all(c.ok for c in checks) and (not enforce or report.safe)
        obj = float(plan.objective)
        if ok and (prev is None and rounds == 1 or prev is not None and
                   abs(obj - prev) <= CONVERGED * max(abs(obj), abs(prev), 1e-300)):
            break
        prev = obj if ok else None
        for z, c in zip(zones, checks):
            new = [t for t in c.epochs if np.min(np.abs(epochs[z.label] - t)) > 1e-9 * max(t_end - sc.t0, 1.0)]
            epochs[z.label] = np.sort(np.concatenate([epochs[z.label], new]))
        for z in zones:
            ts = epochs[z.label]
            rb = plan.trajectory(times=ts).states[:, :3]
            model.families[f"keep-out {z.label}"] = _rows(model, ts, z, rb, None, model.s0, model.y, model.v_ref,
                                                          "the plan")
        if enforce:
            names = [b.name for b in sc.burns]
            for burn, kind, tk, sk in abort_cases(plan, spec):
                k = names.index(burn)
                keep = (col_burn < k) if kind == "missed" else (col_burn <= k)
                fn = drift_states(sc.model, tk, sk)
                ts = span_epochs(sc, tk, tk + spec.horizon)[1:]
                for z in chosen:
                    c = check_zone(sc.model, [(tk, tk + spec.horizon, fn)], z)
                    ts_z = np.unique(np.concatenate([ts, [t for t in c.epochs if t > tk]]))
                    key = f"abort {burn} {kind} {z.label}"
                    have = model.path_epochs.get(key)
                    ts_z = ts_z if have is None else np.unique(np.concatenate([have, ts_z]))
                    model.path_epochs[key] = ts_z
                    model.families[key] = _rows(model, ts_z, z, fn(ts_z)[:, :3], keep.astype(float), model.s0,
                                                model.y, model.v_ref, f"the drift after {burn} is {kind}")
        model.problem = cp.Problem(model.problem.objective,
                                   [model.equality] + [c for cs in model.families.values() for c in cs])
        try:
            plan = solve_paths()
        except SolverError as e:
            raise InequalityError(f"the separating half-space iteration for the keep-out zones failed at round"
                                  f" {rounds}: {e}") from e
    else:
        checks = tuple(check_keep_out(plan, z) for z in zones)
        report = passive_safety(plan, spec, zones, rounds=rounds) if spec is not None else None
        ok = all(c.ok for c in checks) and (not enforce or report.safe)
        rounds += 1
        if not ok:
            worst = min(checks, key=lambda c: c.margin)
            raise InequalityError(
                f"after {MAX_KEEP_OUT_ROUNDS} separating half-space rounds the plan still enters keep-out zone"
                f" {worst.label} (margin {worst.margin:.3g} {sc.length_unit} at t = {worst.time:.6g} s)"
                + ("" if not enforce or report.safe else "; or an abort drift does") +
                "; move the burns or the zone, or add burns")
        warnings.warn(f"the keep-out iteration stopped after {MAX_KEEP_OUT_ROUNDS} rounds before its objective"
                      f" converged (the plan stays outside; its Δv may not be the restricted optimum)",
                      KeepOutWarning, stacklevel=3)
        plan.info.extra["keep_out_converged"] = False
    plan.info.keep_out = checks
    plan.info.keep_out_rounds = rounds - 1
    if report is not None:
        plan.info.safety = report
    return plan
