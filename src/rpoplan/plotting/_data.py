"""The numbers the figures and the HTML viewer draw, apart from the drawing (no matplotlib, no plotly).

Each function samples what a result already defines (a plan's CW
trajectory, a verification's truth trajectory) and chooses what a figure
shows (the terminal-phase window); none does new mathematics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["PlanCurves", "plan_curves", "terminal_window", "is_planar", "TruthErrors", "truth_errors",
           "arrival_window", "shown_burns", "box_bounds"]

#: The terminal panel never spans more than this share of the whole trajectory (else it would copy it).
TERMINAL_MAX_SHARE = 0.3
#: ... and keeps a hold point this many times its distance to the target across, so the two stay apart.
HOLD_POINT_FACTOR = 4.0


def shown_burns(plan):
    """The burns a figure draws: all of them, or on a burn-time grid those that fire."""
    from ..plans._text import listed_burns

    return listed_burns(plan)


def box_bounds(lower, upper, span: float) -> tuple[np.ndarray, np.ndarray]:
    """A position box's corners as drawn: an open or unbounded side at ``span``, every side within ±``span``.

    Parameters
    ----------
    lower, upper : ndarray, shape (3,), or None
        The box's bounds (±inf or None: no bound on that side).
    span : float
        Half the drawn extent.

    Returns
    -------
    lo, hi : ndarray, shape (3,)
    """
    lo = np.where(np.isfinite(lower), lower, -span) if lower is not None else np.full(3, -span)
    hi = np.where(np.isfinite(upper), upper, span) if upper is not None else np.full(3, span)
    return np.clip(lo, -span, span), np.clip(hi, -span, span)


@dataclass(frozen=True, eq=False)
class PlanCurves:
    """A plan sampled for drawing (scenario units): the trajectory, the burns that are drawn, the constraint epochs."""

    times: np.ndarray
    states: np.ndarray
    burns: tuple
    burn_states: np.ndarray
    constraint_times: np.ndarray
    constraint_states: np.ndarray


def plan_curves(plan, n: int = 800) -> PlanCurves:
    """The CW trajectory on ``n`` samples (plus the burn epochs), the drawn burns and the constrained states."""
    traj = plan.trajectory(n=n)
    burns = tuple(shown_burns(plan))
    bs = plan.trajectory(times=[b.time for b in burns]).states if burns else np.zeros((0, 6))
    ct = np.array(sorted({c.time for c in plan.scenario.constraints}), dtype=float)
    cs = plan.trajectory(times=ct).states if ct.size else np.zeros((0, 6))
    return PlanCurves(traj.times, traj.states, burns, bs, ct, cs)


def is_planar(plan, curves: PlanCurves | None = None) -> bool:
    """True when the plan never leaves the orbital plane (y ≡ 0 on the whole trajectory)."""
    c = curves or plan_curves(plan, n=200)
    return bool(np.all(c.states[:, 1] == 0.0) and np.all(c.states[:, 4] == 0.0))


def terminal_window(curves: PlanCurves) -> tuple[tuple[float, float], tuple[float, float], float]:
    """((x0, x1), (z0, z1), half-width) of the terminal-phase panel, from the last burns and constraints.

    Centred on the arrival point: it spans the arc after the second-last
    drawn burn, at most :data:`TERMINAL_MAX_SHARE` of the whole trajectory's
    extent, and when the arrival is a hold point away from the target at
    most :data:`HOLD_POINT_FACTOR` times that distance, so that the hold point
    and the target marker stay apart.
    """
    xz = curves.states[:, [0, 2]]
    end = xz[-1]
    whole = max(float(np.ptp(np.append(xz[:, 0], 0.0))), float(np.ptp(np.append(xz[:, 1], 0.0))), 1e-12)
    t_from = curves.burns[-2].time if len(curves.burns) >= 2 else curves.times[0]
    arc = xz[curves.times >= t_from]
    half = float(np.max(np.abs(arc - end))) if len(arc) else whole
    half = min(half, TERMINAL_MAX_SHARE * whole)
    hold = float(np.max(np.abs(end)))
    if hold > 1e-9 * whole:
        half = min(half, HOLD_POINT_FACTOR * hold)
    # Constrained points close to the arrival are kept in view.
    near = [p for p in curves.constraint_states[:, [0, 2]] if np.max(np.abs(p - end)) <= half * 1.05]
    if half <= 1e-12 * whole:
        half = 0.05 * whole
    inview = xz[np.max(np.abs(xz - end), axis=1) <= half]
    pts = np.vstack([inview, end[None, :]] + ([np.array(near)] if near else []))
    if np.max(np.abs(end)) <= half:
        pts = np.vstack([pts, [[0.0, 0.0]]])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = max(float(np.max(hi - lo)), 1e-12)
    pad = 0.1 * span
    return (lo[0] - pad, hi[0] + pad), (lo[1] - pad, hi[1] + pad), half


@dataclass(frozen=True, eq=False)
class TruthErrors:
    """Truth-model trajectory minus the CW design on one time grid (scenario units).

    ``errors`` columns: |Δx|, |Δy|, |Δz| and the position error ‖Δr‖.
    """

    label: str
    times: np.ndarray
    truth: np.ndarray
    design: np.ndarray

    @property
    def errors(self) -> np.ndarray:
        d = self.truth[:, :3] - self.design[:, :3]
        return np.column_stack([np.abs(d), np.linalg.norm(d, axis=1)])


def truth_errors(result, n: int = 800) -> list[TruthErrors]:
    """One :class:`TruthErrors` per flown plan of a verification (the CW plan; and the corrected one)."""
    lin = (result.cw if hasattr(result, "corrected") else result).plan.scenario.model.label
    runs = [(f"{lin} plan", result)]
    if hasattr(result, "corrected"):
        runs = [(f"{lin} plan", result.cw), ("corrected plan", result.corrected)]
    design = runs[0][1].plan  # the CW design every run is measured against
    out = []
    for label, run in runs:
        tr = run.trajectory(n=n)
        cw = design.trajectory(times=tr.times).states
        out.append(TruthErrors(label, tr.times, tr.states, cw))
    return out


def arrival_window(errs: list[TruthErrors]) -> tuple[tuple[float, float], tuple[float, float]]:
    """(x, z) limits of a zoom on the arrival: the designed end point and every truth end point, padded."""
    pts = [errs[0].design[-1, [0, 2]]] + [e.truth[-1, [0, 2]] for e in errs]
    pts = np.array(pts)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = float(np.max(hi - lo))
    whole = float(np.max(np.ptp(errs[0].design[:, [0, 2]], axis=0)))
    span = max(span, 1e-6 * max(whole, 1e-12))
    c = (lo + hi) / 2
    half = 0.75 * span
    return (c[0] - half, c[0] + half), (c[1] - half, c[1] + half)
