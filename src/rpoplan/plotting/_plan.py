"""Plan figures: the orbital plane, its terminal phase, the out-of-plane (or range) history, Δv per burn; the primer."""

from __future__ import annotations

import math

import numpy as np

from ._common import (anomaly_axis, check_figure_path, finish, place_labels, pyplot, target_figure, tidy_axis,
                      time_axis_label)
from ._safety import draw_safety_plane, draw_safety_range
from ._data import box_bounds, is_planar, plan_curves, terminal_window

__all__ = ["plot_plan", "plot_primer", "draw_orbital_plane", "draw_time_history", "draw_dv_bars", "draw_paths"]


def draw_orbital_plane(ax, plan, curves=None, *, truth=None, window=None, legend=True, labels=True):
    """The (x, z) plane, x downrange and z positive *down* (the target above a lower chaser), on ``ax``.

    Burns are marked and named (labels placed clear of each other), the
    constrained epochs boxed, the target starred, path constraints traced;
    ``window`` = ((x0, x1), (z0, z1)) zooms.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    plan : rpoplan.Plan
    curves : PlanCurves, optional
        The plan sampled for drawing (:func:`rpoplan.plotting._data.plan_curves`); sampled here if not given.
    truth : object with ``times`` and ``states`` (n, 6), optional
        A truth-model trajectory drawn over the CW one.
    window : ((float, float), (float, float)), optional
        x and z limits (scenario length unit).
    legend : bool
        Draw the legend.
    labels : bool
        Name the burns now (False when the caller names them once its layout is final).

    Returns
    -------
    ax : matplotlib.axes.Axes
        The axes drawn on, z increasing downward.
    """
    c = curves or plan_curves(plan)
    u = plan.scenario.length_unit
    ax.plot(c.states[:, 0], c.states[:, 2], color="C0", lw=1.4, label=f"{plan.scenario.model.label} trajectory")
    if truth is not None:
        ax.plot(truth.states[:, 0], truth.states[:, 2], color="C3", lw=1.0, ls="--", label="truth model")
    ax.plot(c.burn_states[:, 0], c.burn_states[:, 2], "o", color="C1", ms=6, label="burns", zorder=3)
    if len(c.constraint_states):
        ax.plot(c.constraint_states[:, 0], c.constraint_states[:, 2], "s", mfc="none", mec="C2", ms=10,
                label="constrained states", zorder=4)
    ax.plot([0], [0], "k*", ms=11, label="target", zorder=5)
    if window is not None:
        ax.set_xlim(*window[0])
        ax.set_ylim(*window[1])
    draw_paths(ax, plan.scenario.extensions.get("path", ()), legend=legend)
    ax.invert_yaxis()  # z is positive toward the Earth: the target is drawn above the chaser
    ax.set_xlabel(f"downrange x [{u}]")
    ax.set_ylabel(f"radial z [{u}] (positive down)")
    ax.grid(True, alpha=0.3)
    tidy_axis(ax)
    if legend:
        ax.legend(loc="best", fontsize=8)
    if labels:
        label_burns(ax, c)
    return ax


def freeze_legend(ax) -> list:
    """Pin a ``loc="best"`` legend where the layout put it (labels placed later must not move it); its box."""
    leg = ax.get_legend()
    if leg is None:
        return []
    box = leg.get_window_extent()
    x0, y0 = ax.transAxes.inverted().transform((box.x0, box.y0))
    leg.set_loc((float(x0), float(y0)))
    return [box]


#: Above this many burns in view on a burn-time grid, only the scenario's own burns are named.
MAX_NAMED_BURNS = 12
#: At most this many burn names along a bar chart's axis (a grid's names are thinned to every k-th).
MAX_BAR_NAMES = 24


def label_burns(ax, c, grid_names=frozenset()) -> None:
    """Name the burns in view on an orbital-plane panel, clear of each other and of the legend.

    Call it once the figure's layout is final (the placement needs the final transforms).
    """
    from ._common import _top

    xl, zl = sorted(ax.get_xlim()), sorted(ax.get_ylim())
    keep = [i for i, s in enumerate(c.burn_states) if xl[0] <= s[0] <= xl[1] and zl[0] <= s[2] <= zl[1]]
    if len(keep) > MAX_NAMED_BURNS and grid_names:
        keep = [i for i in keep if c.burns[i].name not in grid_names]  # a dense grid: name the scenario's burns
    if not keep:
        return
    _top(ax.figure).draw_without_rendering()
    obstacles = freeze_legend(ax)
    place_labels(ax, c.burn_states[keep][:, [0, 2]], [c.burns[i].name for i in keep], obstacles=obstacles)


def draw_time_history(ax, plan, curves=None, *, truth=None, planar=None):
    """y(t), or the range to the target ρ(t) for a planar plan (whose y(t) is identically zero), on ``ax``.

    The burn epochs are vertical lines named along the top axis.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    plan : rpoplan.Plan
    curves : PlanCurves, optional
        The plan sampled for drawing; sampled here if not given.
    truth : object with ``times`` and ``states`` (n, 6), optional
        A truth-model trajectory drawn over the CW one.
    planar : bool, optional
        Draw the range instead of y; default: when the plan never leaves the orbital plane.

    Returns
    -------
    ax : matplotlib.axes.Axes
        The axes drawn on.
    """
    c = curves or plan_curves(plan)
    u = plan.scenario.length_unit
    planar = is_planar(plan, c) if planar is None else planar
    if planar:
        rng = np.linalg.norm(c.states[:, :3], axis=1)
        ax.plot(c.times, rng, color="C0", lw=1.2, label=f"{plan.scenario.model.label} range ρ = ‖r‖")
        if truth is not None:
            ax.plot(truth.times, np.linalg.norm(truth.states[:, :3], axis=1), color="C3", lw=1.0, ls="--",
                    label="truth range")
        ax.set_ylabel(f"range to the target ρ [{u}]")
        ax.set_title("range (the plan stays in the orbital plane: y ≡ 0)", fontsize=9)
    else:
        ax.plot(c.times, c.states[:, 1], color="C0", lw=1.2, label=f"{plan.scenario.model.label} y")
        if truth is not None:
            ax.plot(truth.times, truth.states[:, 1], color="C3", lw=1.0, ls="--", label="truth y")
        ax.set_ylabel(f"out-of-plane y [{u}]")
    ax.set_xlabel(time_axis_label(plan.scenario))
    ax.grid(True, alpha=0.3)
    burn_lines(ax, c.burns)
    anomaly_axis(ax, plan.scenario.model)
    tidy_axis(ax)
    ax.legend(loc="best", fontsize=8)
    return ax


def burn_lines(ax, burns, *, color="C1") -> None:
    """Vertical lines at the burn epochs, named on a top axis; names too close to read are thinned out."""
    if not burns:
        return
    for b in burns:
        ax.axvline(b.time, color=color, lw=0.6, alpha=0.6)
    top = ax.secondary_xaxis("top")
    times = [b.time for b in burns]
    names = [b.name for b in burns]
    top.set_xticks(times, names, fontsize=8, color=color)
    top.tick_params(length=2, pad=1)
    top.set_xlabel("burns", fontsize=8, color=color)
    ax._rpoplan_burn_axis = top  # thinned once the layout is known (thin_burn_names)


def thin_burn_names(fig) -> None:
    """Hide burn names on the top axes that would overlap their neighbours (every name keeps its line)."""
    from ._common import _overlaps, _top

    top = _top(fig)
    axes = [a for a in fig.axes if getattr(a, "_rpoplan_burn_axis", None) is not None]
    if not axes:
        return
    top.draw_without_rendering()
    r = top.canvas.get_renderer()
    for a in axes:
        last = None
        for t in a._rpoplan_burn_axis.get_xticklabels():
            if not t.get_text():
                continue
            box = t.get_window_extent(r)
            if last is not None and _overlaps(box, last, pad=3.0):
                t.set_visible(False)
            else:
                last = box


def draw_dv_bars(ax, plan, curves=None):
    """‖Δv‖ per drawn burn as bars with their values; the total in the legend.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    plan : rpoplan.Plan
    curves : PlanCurves, optional
        The plan sampled for drawing (its drawn burns); sampled here if not given.

    Returns
    -------
    ax : matplotlib.axes.Axes
        The axes drawn on (one bar per drawn burn, in the scenario's length unit per second).
    """
    c = curves or plan_curves(plan)
    u = plan.scenario.length_unit
    names = [b.name for b in c.burns]
    mags = [b.magnitude for b in c.burns]
    many = len(names) > 8
    bars = ax.bar(range(len(names)), mags, color="C1", label=f"‖Δv‖, total {plan.total_dv:.4g} {u}/s")
    step = max(1, -(-len(names) // MAX_BAR_NAMES))
    ticks = list(range(0, len(names), step))
    ax.set_xticks(ticks, [names[i] for i in ticks], rotation=90 if many else 0, fontsize=8 if many else 9)
    if not many:
        ax.bar_label(bars, fmt="%.3g", fontsize=8)
        ax.set_ylim(0, max(mags + [1e-300]) * 1.18)
    ax.set_ylabel(f"Δv [{u}/s]")
    idle = len(plan.burns) - len(c.burns)
    ax.set_title(f"Δv per burn ({plan.method})" + (f"; {idle} idle grid burns not shown" if idle else ""), fontsize=9)
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(True, axis="y", alpha=0.3)
    tidy_axis(ax, x=False)
    return ax


def plot_plan(plan, path=None, *, n: int = 800, truth=None, fig=None):
    """Relative trajectory, terminal phase, time history and Δv of a plan (cf. Dannemiller Figs. 5–6).

    Panels: (1) the orbital plane, downrange x horizontal and radial z positive
    *down*, burns marked and named, constrained states boxed; (2) the terminal
    phase, a window around the arrival chosen from the last burns and
    constraints (:func:`rpoplan.plotting._data.terminal_window`); (3) y
    against time, or the range for a planar plan, with the burn epochs named;
    (4) ‖Δv‖ per burn.

    Parameters
    ----------
    plan : rpoplan.Plan
    path : str or os.PathLike, optional
        Where to write the figure (.png, .svg or .pdf).
    n : int
        Trajectory samples.
    truth : object with ``times`` and ``states`` (n, 6), optional
        A truth-model trajectory in the same frame and unit, drawn over the CW one.
    fig : matplotlib Figure or SubFigure, optional
        Draw into it (to compose a larger figure); by default a new figure.

    Returns
    -------
    matplotlib.figure.Figure (or the given ``fig``)
        Axes in order: orbital plane, terminal phase, time history, Δv bars.
    """
    if path is not None:
        check_figure_path(path)
    fig, owned = target_figure(fig, (12, 8.5))
    c = plan_curves(plan, n=n)
    gs = fig.add_gridspec(2, 2, height_ratios=[1.5, 1], width_ratios=[1.5, 1])
    ax = fig.add_subplot(gs[0, 0])
    az = fig.add_subplot(gs[0, 1])
    ay = fig.add_subplot(gs[1, 0])
    ab = fig.add_subplot(gs[1, 1])
    draw_time_history(ay, plan, c, truth=truth)
    draw_dv_bars(ab, plan, c)
    xw, zw, half = terminal_window(c)
    ax.set_title("relative motion in the orbital plane", fontsize=10)
    az.set_title(f"terminal phase (±{float(f'{half:.3g}'):g} {plan.scenario.length_unit} about the arrival)", fontsize=10)
    draw_orbital_plane(ax, plan, c, truth=truth, labels=False)
    draw_orbital_plane(az, plan, c, truth=truth, window=(xw, zw), legend=False, labels=False)
    draw_safety_plane([ax, az], plan)  # keep-out zones, abort drifts, the closest approach
    if is_planar(plan, c):
        draw_safety_range(ay, plan)
    fig.suptitle(plan.scenario.name)
    thin_burn_names(fig)
    grid = plan.scenario.extensions.get("grid")
    names = frozenset(grid.names()) if grid is not None else frozenset()
    for a in (ax, az):
        label_burns(a, c, names)
    return finish(fig, path, owned)


def draw_paths(ax, paths, legend: bool) -> None:
    """Path constraints in the orbital-plane (x, z) view: half-space boundaries, boxes and cone edges.

    Only their trace in the plane y = 0 is drawn; a constraint with no in-plane
    part (e.g. a bound on y only) is left out.  The view's limits are kept.
    """
    if not paths:
        return
    xl, zl = ax.get_xlim(), ax.get_ylim()
    span = 2.0 * max(abs(xl[0]), abs(xl[1]), abs(zl[0]), abs(zl[1]))
    styles = {"keep_out": ("C3", "--"), "box": ("C4", "-."), "cone": ("C2", ":")}
    used = set()
    for p in paths:
        color, ls = styles[p.kind]
        lab = None
        if legend and p.kind not in used:
            lab = {"keep_out": "keep-out boundary", "box": "position box", "cone": "approach cone"}[p.kind]
            used.add(p.kind)
        if p.kind == "keep_out":
            nx, nz = float(p.normal[0]), float(p.normal[2])
            if math.hypot(nx, nz) < 1e-9:
                continue
            # n·r = offset in the plane y = 0: r0 + s·(−nz, nx)
            k = p.offset / (nx * nx + nz * nz)
            x0, z0 = k * nx, k * nz
            s_ = np.array([-span, span])
            ax.plot(x0 - nz * s_, z0 + nx * s_, color=color, ls=ls, lw=1.0, label=lab)
        elif p.kind == "box":
            lo, hi = box_bounds(p.lower, p.upper, span)
            ax.plot([lo[0], hi[0], hi[0], lo[0], lo[0]], [lo[2], lo[2], hi[2], hi[2], lo[2]], color=color, ls=ls,
                    lw=1.0, label=lab)
        else:
            ax_, az = float(p.axis[0]), float(p.axis[2])
            if math.hypot(ax_, az) < 1e-9:
                continue
            phi = math.atan2(az, ax_)
            for sgn in (-1, 1):
                a = phi + sgn * p.half_angle
                ax.plot([0, span * math.cos(a)], [0, span * math.sin(a)], color=color, ls=ls, lw=1.0,
                        label=lab if sgn < 0 else None)
    ax.set_xlim(xl)
    ax.set_ylim(zl)


def plot_primer(times, primer_norm, burn_times=(), path=None, *, title: str = "primer vector", ax=None):
    """Primer-vector magnitude ‖p(t)‖ with the ‖p‖ = 1 line and the active burns.

    Lawden's necessary conditions for an optimal impulsive plan: ‖p‖ ≤ 1 on the
    whole horizon and ‖p‖ = 1 at every burn.

    Parameters
    ----------
    times : array_like, shape (k,)
        Sample times, s, increasing.
    primer_norm : array_like, shape (k,)
        ‖p‖ at ``times`` (dimensionless), e.g. ``PrimerHistory.norm``.
    burn_times : sequence of float
        Epochs of the active burns, s (marked at the interpolated ‖p‖).
    path : str or os.PathLike, optional
        Where to write the figure.
    title : str
        Axes title.
    ax : matplotlib.axes.Axes, optional
        Draw on these axes instead of a new figure.

    Returns
    -------
    fig : matplotlib.figure.Figure
        The figure of the axes: ‖p(t)‖ against time with the line ‖p‖ = 1.

    Raises
    ------
    OutputPathError
        ``path`` cannot take a figure (checked before drawing).
    """
    if path is not None:
        check_figure_path(path)
    owned = ax is None
    if owned:
        fig, ax = pyplot().subplots(figsize=(9, 4), layout="constrained")
    else:
        fig = ax.figure
    ax.plot(times, primer_norm, color="C0", lw=1.3, label="‖p(t)‖")
    ax.axhline(1.0, color="k", ls="--", lw=0.9, label="‖p‖ = 1")
    bt = np.asarray(list(burn_times), dtype=float)
    if bt.size:
        ax.plot(bt, np.interp(bt, times, primer_norm), "o", color="C1", label="active burns")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("‖p‖ [–]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    tidy_axis(ax)
    ax.legend(loc="best")
    return finish(fig, path, owned)
