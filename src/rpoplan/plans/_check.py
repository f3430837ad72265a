"""Checks every planned trajectory passes before a method returns it.

A plan is returned only when

* every number in it is finite;
* every constraint, re-evaluated on the plan propagated through the
  transition matrices (not on ``A s0 + B dv``), is met to a backward-error
  tolerance relative to the size of the terms that make it up;
* every elevation constraint is defined: the chaser is not at the target
  (tan θ = −z/x has no angle at zero range, and the linear row
  sin θ·x + cos θ·z = 0 is then met by any θ);
* the trajectory stays where the linear relative-motion model holds: the
  radial and out-of-plane excursions stay small against the orbit radius R,
  the relative speed against the orbital speed ωR, and the downrange arc
  below half a revolution.

The thresholds are defined here, once.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from .._arrays import sorted_unique
from .._lazy import remember_last
from ..assembly._conditioning import WARN_CONDITION, length_scale, rate_power
from .._errors import RpoplanError
from .._units import LENGTH_UNITS
# The linear model's validity limits live with the model (the scenario layer checks them too).
from ..dynamics import DOWNRANGE_LIMIT, LINEAR_LIMIT, LINEAR_WARN
from ..scenario import horizon_end

__all__ = [
    "judge_linearity",
    "check_epoch_linearity",
    "LINEAR_LIMIT",
    "LINEAR_WARN",
    "DOWNRANGE_LIMIT",
    "RESIDUAL_TOL",
    "ZERO_RANGE",
    "LinearityWarning",
    "PlanCheckError",
    "relative_residuals",
    "linearity",
    "check_states",
    "check_plan",
]

#: Backward-error tolerance of the exact solve's constraint check (relative to the size of the terms).
RESIDUAL_TOL = 1e-9

#: In-plane range below this share of the scenario's length scale leaves an elevation angle undefined.
ZERO_RANGE = 1e-9


class LinearityWarning(UserWarning):
    """The plan reaches separations or speeds where the linear model loses accuracy."""


class PlanCheckError(RpoplanError, ValueError):
    """A computed plan fails a check it must pass (see :func:`check_states` and :func:`check_plan`)."""


def relative_residuals(plan, states=None) -> np.ndarray:
    """Per constraint ``|c_i·s(t_i) − value_i|`` over the size of its terms.

    ``s(t_i)`` is the plan propagated through the transition matrices
    (:meth:`rpoplan.Plan.trajectory`), so the check is independent of the
    assembled A and B.  The size of the terms is the Oettli–Prager scale of
    the linear system, ``|A_i|·|s0| + |B_i|·|dv| + |value_i|``, plus the
    problem's own scale of that quantity, ``L ω^k`` (:func:`length_scale`;
    k = 0, 1, 2 for positions, velocities, accelerations): an entry of A or B
    can itself be a cancellation of larger terms (e.g. z̈ = 3ω²z − 2ωẋ on a
    coelliptic state), and a residual at roundoff of the problem's size is
    not a failure.

    Parameters
    ----------
    plan : Plan
    states : ndarray, shape (n, 6), optional
        The plan's states at the constraint epochs, when the caller has them
        (else propagated here).

    Returns
    -------
    rel : ndarray, shape (n,)
        Dimensionless backward error of each constraint, in constraint order
        (empty when the scenario has none).
    """
    sc, system = plan.scenario, plan.system
    if not sc.constraints:
        return np.zeros(0)
    if states is None:
        states = plan.trajectory(times=[c.time for c in sc.constraints]).states
    rows = np.array([c.row for c in sc.constraints])
    lin = np.einsum("ij,ij->i", rows, states)
    val = np.array([c.value for c in sc.constraints])
    k = np.array([rate_power(c.key) for c in sc.constraints], dtype=float)
    own = length_scale(sc) * sc.omega**k
    scale = np.abs(system.A) @ np.abs(sc.s0) + np.abs(system.B) @ np.abs(plan.components) + np.abs(val) + own
    return np.abs(lin - val) / scale


def _sample_times(plan) -> np.ndarray:
    sc = plan.scenario
    t_end = horizon_end(sc)
    # 64 per revolution of the model's phase (uniform in time on a circular orbit, denser at perigee).
    revs = sc.model.phase_span(sc.t0, t_end) / (2 * math.pi)
    n = int(min(20_000, max(200, 64 * revs)))
    extra = [b.time for b in sc.burns] + [c.time for c in sc.constraints]
    return sorted_unique(np.concatenate([sc.model.sample(sc.t0, t_end, n), extra]))


def linearity(plan, times=None) -> dict:
    """How far the plan goes toward the limits of the linear model.

    Parameters
    ----------
    plan : Plan
    times : array_like, optional
        Sample times, s; default at least 200 and up to 20 000 evenly spaced
        (64 per orbit), plus every burn and constraint epoch.

    Returns
    -------
    dict
        ``ratio`` (the largest of max|z|/R, max|y|/R, max‖v‖/(θ̇R), R and θ̇ the
        target's radius and rate at each sample), ``quantity`` (which), ``time``
        (where), ``downrange`` (max|x|/(πR)), ``radius`` (the smallest R, in the
        scenario's length unit).
    """
    tr = plan.trajectory(times=_sample_times(plan) if times is None else times)
    return _linearity_of(plan.scenario, tr.times, tr.states)


def _linearity_of(sc, times: np.ndarray, S: np.ndarray) -> dict:
    """:func:`linearity` of the states ``S`` at ``times`` (any set of the plan's states)."""
    # The target's radius and orbital speed at each sample (constant for a circular target).
    R = np.asarray(sc.model.radius(times), dtype=float) / LENGTH_UNITS[sc.length_unit]
    V = np.asarray(sc.model.rate(times), dtype=float) * R
    m = {
        "radial position |z|/R": np.abs(S[:, 2]) / R,
        "out-of-plane position |y|/R": np.abs(S[:, 1]) / R,
        "relative speed |v|/(ωR)": np.linalg.norm(S[:, 3:], axis=1) / V,
    }
    worst = max(m, key=lambda k: float(np.nanmax(m[k])) if np.isfinite(m[k]).any() else math.inf)
    k = int(np.nanargmax(m[worst])) if np.isfinite(m[worst]).any() else 0
    ratio = float(np.max(m[worst])) if np.isfinite(m[worst]).all() else math.inf
    return {"ratio": ratio, "quantity": worst, "time": float(np.asarray(times)[k]),
            "downrange": float(np.max(np.abs(S[:, 0]) / (math.pi * R))), "radius": float(np.min(R))}


def judge_linearity(plan, lin: dict, *, warn: bool = True) -> None:
    """Raise :class:`PlanCheckError` when ``lin`` (:func:`linearity`) leaves the linear model's region; warn near it.

    Parameters
    ----------
    plan : Plan
    lin : dict
        What :func:`linearity` measured (or the same measure over fewer states, a lower bound of it).
    warn : bool
        Warn (:class:`LinearityWarning`) above ``LINEAR_WARN``; errors are raised either way.

    Raises
    ------
    PlanCheckError
        A downrange arc beyond ``DOWNRANGE_LIMIT`` of half an orbit, or a ratio beyond ``LINEAR_LIMIT``.
    """
    sc = plan.scenario
    u = sc.length_unit
    cond = plan.info.get("condition_number")
    hint = (f" (physical condition number {cond:.3g}: near-singular burn timing)"
            if cond is not None and cond > WARN_CONDITION else "")
    if lin["downrange"] > DOWNRANGE_LIMIT:
        raise PlanCheckError(
            f"the plan reaches a downrange arc of {lin['downrange'] * math.pi * lin['radius']:.4g} {u},"
            f" {lin['downrange']:.3g} of half an orbit{hint}: the relative frame wraps round the body there"
            " and the linear answer is not a usable plan; check the burn times and the units, or plan the"
            " phasing in smaller pieces")
    if lin["ratio"] > LINEAR_LIMIT:
        raise PlanCheckError(
            f"the plan leaves the region where the linear relative-motion model holds: its"
            f" {lin['quantity']} reaches {lin['ratio']:.3g} at t = {lin['time']:.6g} s (limit {LINEAR_LIMIT:g},"
            f" R = {lin['radius']:.6g} {u}){hint}; the linear answer is not a usable plan — check the burn"
            " times (whole numbers of half revolutions, near-coincident burns), the units, or shorten the"
            " separations")
    if warn and lin["ratio"] > LINEAR_WARN:
        warnings.warn(
            f"the plan's {lin['quantity']} reaches {lin['ratio']:.3g} at t = {lin['time']:.6g} s (above"
            f" {LINEAR_WARN:g}): the linear model loses accuracy there; check it with rpoplan verify",
            LinearityWarning, stacklevel=4)


def check_epoch_linearity(plan) -> None:
    """:func:`judge_linearity` on the states the plan already holds, s0 and the constraint epochs (no propagation).

    A lower bound of the sampled measure, cheap enough for every re-solve of a sweep: a plan whose own
    checked states leave the linear model's region is refused even where the full sampling is not run.
    Within the limits it costs a few array operations (the scales of the epochs are kept per constraint
    tuple); beyond them the full :func:`linearity` dictionary is formed for the message.

    Parameters
    ----------
    plan : Plan

    Raises
    ------
    PlanCheckError
        As :func:`judge_linearity` (no warning is given: that is the sampled check's).
    """
    sc = plan.scenario
    times, W, inv_v2 = _epoch_scales(sc.constraints, sc.model, sc.t0, sc.length_unit)
    S = np.vstack([np.asarray(sc.s0, dtype=float)[None, :], plan.constraint_states])  # finite (check_states)
    v = S[:, 3:]
    if (np.abs(S[:, :3]) * W).max() > 1.0 or (np.einsum("ij,ij->i", v, v) * inv_v2).max() > LINEAR_LIMIT ** 2:
        judge_linearity(plan, _linearity_of(sc, times, S), warn=False)


@remember_last
def _epoch_scales(constraints: tuple, model, t0: float, length_unit: str):
    """t0 and the constraint epochs, the position scales 1/(limit · (πR, R, R)) and 1/(ωR)² there."""
    times = np.array([t0] + [c.time for c in constraints], dtype=float)
    R = np.asarray(model.radius(times), dtype=float) / LENGTH_UNITS[length_unit] * np.ones(times.size)
    V = np.asarray(model.rate(times), dtype=float) * R
    W = 1.0 / np.column_stack([DOWNRANGE_LIMIT * math.pi * R, LINEAR_LIMIT * R, LINEAR_LIMIT * R])
    return times, W, 1.0 / (V * V)


@remember_last
def _elevation_rows(constraints: tuple) -> list[int]:
    """Indices of the elevation constraints (a re-solve asks again for its own tuple)."""
    return [i for i, c in enumerate(constraints) if c.key.startswith("elevation")]


def check_states(scenario, dv: np.ndarray, states: np.ndarray) -> None:
    """The checks that need only the burns and the states at the constraint epochs (every plan passes them).

    Parameters
    ----------
    scenario : Scenario
    dv : ndarray, shape (m,)
        The solved burn components.
    states : ndarray, shape (n, 6)
        The states at the constraint epochs.

    Raises
    ------
    PlanCheckError
        Non-finite numbers, or an elevation constraint at zero range (module docstring).
    """
    if not np.isfinite(dv).all():
        raise PlanCheckError("the solve produced non-finite burn components; the system is singular or overflowed"
                             " (check the burn times and the units)")
    if not np.isfinite(states).all():
        raise PlanCheckError("the planned trajectory is not finite at the constraint epochs; check the burn times")
    rows = _elevation_rows(scenario.constraints)
    L = length_scale(scenario) if rows else None
    for i in rows:
        c, s = scenario.constraints[i], states[i]
        rng = math.hypot(float(s[0]), float(s[2]))
        if rng <= ZERO_RANGE * L:
            raise PlanCheckError(
                f"{c.label} is undefined: the plan puts the chaser at the target at t = {c.time:.6g} s"
                f" (in-plane range {rng:.3g} {scenario.length_unit}), where every elevation angle satisfies"
                " sin θ·x + cos θ·z = 0; constrain a position there instead of the angle, or move the epoch")


def check_plan(plan, *, residual_tol: float | None = RESIDUAL_TOL, check_linearity: bool = True) -> dict:
    """Raise :class:`PlanCheckError` when a plan fails the residual or linearity check; return what was measured.

    (Finiteness and defined elevations are checked for every plan by
    :func:`check_states`, from :func:`rpoplan.plans.make_plan`.)

    Parameters
    ----------
    plan : Plan
    residual_tol : float or None
        Backward-error tolerance of the constraint check; None skips it (the
        convex methods apply their own, with the same measure).
    check_linearity : bool
        Sample the trajectory and check the linear model's validity.

    Returns
    -------
    dict
        ``max_relative_residual`` and, when checked, ``linearity``.
    """
    sc = plan.scenario
    out: dict = {}
    rel = relative_residuals(plan, plan.constraint_states)
    out["max_relative_residual"] = float(rel.max(initial=0.0))
    if residual_tol is not None and rel.size and not rel.max() <= residual_tol:
        i = int(np.nanargmax(rel)) if np.isfinite(rel).any() else 0
        c = sc.constraints[i]
        raise PlanCheckError(
            f"the plan misses {c.label} by {rel[i]:.2e} of the size of its terms (tolerance {residual_tol:.0e}):"
            " the solve lost accuracy; the system is too ill-conditioned for these inputs")
    if check_linearity:
        lin = linearity(plan)
        out["linearity"] = lin
        judge_linearity(plan, lin)
    return out

