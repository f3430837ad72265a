"""Re-solving a convex model for a new initial state or new targets, without recompiling.

Two strategies give the same plan (to the solvers' accuracy): the full DPP
re-solve (only the Parameters change) and, for the separable norm objectives
without inequalities, the exact active-set re-solve with its dual certificate
(:mod:`._active_set`).
"""

from __future__ import annotations

import dataclasses

import cvxpy as cp
import numpy as np

from .._errors import ScenarioError
from ..plans import Plan
from ..scenario import ANGLE_KEYS, Scenario
from ._active_set import ActiveSet
from .._methods import NORM_KINDS
from ._settings import CONVEX_METHODS, DEFAULT_TOL, REDUCED_SETTINGS, RESOLVE_SETTINGS, RESOLVE_STRATEGIES

__all__ = ["resolve", "scenario_with_targets", "active_set_blocker", "resolve_active_set"]


def scenario_with_targets(sc: Scenario, s_c) -> Scenario:
    """A copy of ``sc`` whose constraint right-hand sides are ``s_c``."""
    s_c = np.asarray(s_c, dtype=float).reshape(-1)
    if s_c.size != len(sc.constraints):
        raise ScenarioError(f"s_c must have {len(sc.constraints)} entries, got {s_c.size}", field="s_c")
    cons = []
    for c, v in zip(sc.constraints, s_c):
        if c.key in ANGLE_KEYS:
            if v != 0.0:
                raise ScenarioError(
                    f"the row of {c.label} is an elevation form row·s = 0; change the angle in the scenario instead",
                    field="s_c",
                )
            cons.append(c)
        else:
            cons.append(dataclasses.replace(c, target=float(v), value=float(v)))
    return dataclasses.replace(sc, constraints=tuple(cons))


def resolve(model, s0=None, s_c=None, *, strategy: str = "auto", **solve_options) -> Plan:
    """Re-solve with a new initial state and/or constraint values — no recompilation.

    Two strategies give the same plan (to the solvers' accuracy):

    ``"full"``
        Only the DPP Parameters ``s0`` and ``s_c`` change, so cvxpy
        reuses its compiled parameter tensor and goes straight to the
        back-end with the whole problem.
    ``"active-set"``
        For ``min-fuel`` / ``min-fuel-l1`` without caps, bounds, path or
        user constraints, solved with Clarabel: column generation from
        the burns active in the last solution, with the dual certificate
        ``max_k ‖p_k‖ ≤ 1 + tol`` checked on every burn (see
        :mod:`rpoplan.convex._active_set`).  With the last solution's
        active burns plus neighbours as the start, a handful of grid
        burns are solved instead of thousands.

    ``"auto"`` (default) takes the active-set path where it applies and
    falls back to the full path otherwise (or when the reduced problem
    does not certify, e.g. the column set grows past half the burns).
    ``plan.info["resolve"]`` records the path: ``strategy``, and for the
    active set ``burns``, ``columns``, ``rounds``, ``certificate`` (max
    ‖p_k‖ over all burns), ``gap_bound`` (a bound on the relative excess of
    the objective over the full optimum, from weak duality), ``tol``; for
    the full path ``reason``.

    Parameters
    ----------
    s0 : array_like (6,), optional
        New initial state ``s(t0−)`` (scenario units).
    s_c : array_like (n,), optional
        New constraint values (rows in ``system.row_labels`` order;
        elevation rows must stay 0).
    strategy : {"auto", "active-set", "full"}
        ``"active-set"`` raises ScenarioError where it does not apply.
    **solve_options
        As :meth:`solve`.
    """
    if strategy not in RESOLVE_STRATEGIES:
        raise ScenarioError(f"unknown resolve strategy {strategy!r}; choose " + ", ".join(RESOLVE_STRATEGIES),
                            field="strategy")
    sc = model.system.scenario
    if s0 is not None:
        sc = sc.with_initial_state(s0)
    if s_c is not None:
        sc = scenario_with_targets(sc, s_c)
    if sc is not model.system.scenario:
        s_new = model.system.s_c if s_c is None else np.array([c.value for c in sc.constraints], dtype=float)
        model.system = model.system.with_scenario(sc, s_new)
    # Shapes and finiteness were checked above (with_initial_state, _scenario_with_targets):
    # save_value skips cvxpy's per-assignment validation, which would dominate a small re-solve.
    model.s0.save_value(np.array(sc.s0, dtype=float))
    model.s_c.save_value(np.array(model.system.s_c, dtype=float))
    reason = "requested" if strategy == "full" else active_set_blocker(model, solve_options)
    if reason is None:
        plan, reason = resolve_active_set(model, **solve_options)
        if plan is not None:
            return plan
    if strategy == "active-set":
        raise ScenarioError(f"the active-set re-solve does not apply: {reason}", field="strategy")
    plan = model.solve(**solve_options)
    plan.info["resolve"] = {"strategy": "full", "reason": reason}
    return plan

def active_set_blocker(model, opts: dict) -> str | None:
    """Why the active-set re-solve does not apply (None if it does)."""
    if CONVEX_METHODS[model.method] not in NORM_KINDS:
        return f"the {model.method} objective is not a separable norm"
    if model.families:
        return "caps, bounds or path constraints (" + ", ".join(model.families) + ")"
    if model.extended_by:
        return "an extended model (user constraints or objective)"
    solver = opts.get("solver")
    if solver is not None and (not isinstance(solver, str) or solver.strip().upper() != "CLARABEL"):
        return f"solver {solver!r} (the active-set path calls Clarabel directly)"
    if model._last_active is None or model._last_active.size != len(model.system.scenario.burns):
        return "no previous solution"
    unknown = set(opts) - {"solver", "solver_options", "polish", "tol", "verbose"}
    if unknown:
        return f"options {sorted(unknown)}"
    return None

def resolve_active_set(model, solver=None, solver_options=None, polish=True, tol=DEFAULT_TOL, verbose=False):
    """The active-set path of :meth:`resolve`: (plan, None) or (None, reason to solve in full)."""
    import clarabel

    opts = dict(solver_options or {})

    def make_settings():
        st = clarabel.DefaultSettings()
        st.verbose = bool(verbose)
        for k, v in RESOLVE_SETTINGS.items():
            setattr(st, k, v)
        if model.grid is not None:  # flat directions between neighbouring grid times (see REDUCED_SETTINGS)
            for k, v in REDUCED_SETTINGS.items():
                setattr(st, k, v)
        for k, v in opts.items():
            setattr(st, k, v)
        return st

    if opts:  # checked here so that a bad option falls back to the full path with its reason
        try:
            make_settings()
        except (AttributeError, TypeError, ValueError) as exc:
            return None, f"Clarabel rejected solver_options ({exc})"
    if model._active_set is None:
        sc = model.system.scenario
        named = np.ones(len(sc.burns), dtype=bool)
        if model.grid is not None:
            gnames = set(model.grid.names())
            named = np.array([b.name not in gnames for b in sc.burns])
        model._active_set = ActiveSet(model._Bs, model.v_ref, model.system.col_burn, len(sc.burns),
                                     CONVEX_METHODS[model.method], named)
    r = model._rhs_scaled()
    red, reason = model._active_set.solve(r, model._last_active,
                                         settings_key=(bool(verbose), tuple(sorted(opts.items(), key=str))),
                                         make_settings=make_settings)
    if red is None:
        return None, reason
    plan = model._finish(red.y, red.nu, name="CLARABEL", status=cp.OPTIMAL, inaccurate=False,
                        solve_time=red.solve_time, polish=polish, tol=tol, reduced=red, rhs=r)
    return plan, None
