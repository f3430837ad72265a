"""Safety in the plan figures: keep-out zones, abort drifts (dashed) and the closest-approach markers.

The zones are drawn as their outlines in the orbital plane: the projection
of the ellipsoid {c + Uᵀ diag(a) u : ‖u‖ ≤ 1} onto (x, z) is the ellipse
c_xz + L (cos θ, sin θ) with L Lᵀ = N Nᵀ, N the x and z rows of Uᵀ diag(a).
"""

from __future__ import annotations

import numpy as np

__all__ = ["zone_outline", "zone_surface", "abort_drifts", "draw_safety_plane", "draw_safety_range"]

# Samples of an outline and of an abort drift.
_OUTLINE = 181
_DRIFT = 400


def zone_outline(zone) -> np.ndarray:
    """The (x, z) outline of a zone's projection onto the orbital plane, shape (181, 2) (module docstring)."""
    N = (zone.axes.T * zone.semi_axes[None, :])[[0, 2], :]
    L = np.linalg.cholesky(N @ N.T)
    th = np.linspace(0.0, 2.0 * np.pi, _OUTLINE)
    return zone.centre[[0, 2]] + (L @ np.vstack([np.cos(th), np.sin(th)])).T


def zone_surface(zone, k: int = 16) -> np.ndarray:
    """Points of a zone's surface, c + Uᵀ diag(a) w over a (k × 2k) grid of unit vectors w, shape (2k², 3)."""
    th, ph = np.meshgrid(np.linspace(0.0, np.pi, k), np.linspace(0.0, 2.0 * np.pi, 2 * k))
    w = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=-1).reshape(-1, 3)
    return zone.centre + (w * zone.semi_axes) @ zone.axes


def abort_drifts(plan):
    """(burn, kind, times, states) of every abort drift of ``[safety]`` (empty without it), sampled for drawing."""
    from ..safety import abort_cases, drift_states

    spec = plan.scenario.extensions.get("safety")
    if spec is None:
        return []
    out = []
    for burn, kind, tk, sk in abort_cases(plan, spec):
        t = np.linspace(tk, tk + spec.horizon, _DRIFT)
        out.append((burn, kind, t, drift_states(plan.scenario.model, tk, sk)(t)))
    return out


def draw_safety_plane(axes, plan) -> None:
    """Keep-out outlines, abort drifts (dashed) and the closest approach on orbital-plane axes.

    Parameters
    ----------
    axes : sequence of matplotlib.axes.Axes
        The orbital-plane views (the whole plane, the terminal phase); their limits are kept.
    plan : rpoplan.Plan
    """
    zones = plan.scenario.extensions.get("keep_out", ())
    drifts = abort_drifts(plan)
    ca = plan.closest_approach
    r_ca = plan.trajectory(times=[ca.time]).states[0]
    safety = plan.info.get("safety")
    for k, ax in enumerate(axes):
        lims = ax.get_xlim(), ax.get_ylim()
        for j, z in enumerate(zones):
            xy = zone_outline(z)
            ax.fill(xy[:, 0], xy[:, 1], color="C3", alpha=0.12, lw=1.0, ec="C3",
                    label="keep-out zone" if j == 0 and k == 0 else None)
        for i, (burn, kind, t, S) in enumerate(drifts):
            bad = safety is not None and any(c.burn == burn and c.kind == kind and not c.safe for c in safety.cases)
            ax.plot(S[:, 0], S[:, 2], ls="--", lw=0.9, color="C3" if bad else "0.5",
                    label=("abort drift (unsafe: red)" if i == 0 and k == 0 else None))
        ax.plot([r_ca[0]], [r_ca[2]], "v", color="C4", ms=8, zorder=6,
                label="closest approach" if k == 0 else None)
        ax.set_xlim(*lims[0])
        ax.set_ylim(*lims[1])
    if axes:
        axes[0].legend(loc="best", fontsize=8)


def draw_safety_range(ax, plan) -> None:
    """The closest approach of every coast arc marked on a range-against-time panel.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    plan : rpoplan.Plan
    """
    ca = plan.closest_approach
    ax.plot([a.time for a in ca.arcs], [a.range for a in ca.arcs], "v", color="C4", ms=6,
            label="closest approach per coast arc")
    ax.legend(loc="best", fontsize=8)
