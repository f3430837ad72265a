"""Dispersion figures of a linear covariance analysis and of its Monte Carlo.

* :func:`plot_lincov` — the nominal trajectory in the orbital plane with the
  3σ position ellipse (x–z) at every burn and at arrival, one zoomed panel per
  event (the ellipses are far smaller than the approach: drawn to scale,
  around each event's nominal point);
* :func:`plot_dv_densities` — each burn's ‖Δv‖ histogram from the Monte Carlo
  with the LinCov density of the same magnitude overlaid (the exact density of
  a Gaussian vector's norm, :class:`rpoplan.lincov.NormDistribution`);
* :func:`plot_arrival_scatter` — the arrival states of Monte Carlo samples
  (x–z and x–y) with the LinCov 1σ and 3σ ellipses.

The numbers come from the functions of the first section (no drawing there):
:func:`ellipse_points`, :func:`event_ellipses`, :func:`dv_density_curves`,
:func:`arrival_samples`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._common import check_figure_path, finish, target_figure, tidy_axis

__all__ = ["plot_lincov", "plot_dv_densities", "plot_arrival_scatter", "plot_linear_comparison", "ellipse_points", "event_ellipses",
           "dv_density_curves", "arrival_samples", "EventEllipse"]

#: Axes of the in-plane (x, z) and out-of-plane (x, y) views.
_XZ, _XY = (0, 2), (0, 1)


# --------------------------------------------------------------------------- data
def ellipse_points(mean, cov2, k: float = 3.0, n: int = 181) -> np.ndarray:
    """The k-σ ellipse ``{m + k L u : |u| = 1}`` of a 2-D Gaussian (L Lᵀ = ``cov2``), (n, 2).

    Parameters
    ----------
    mean : array_like (2,)
    cov2 : array_like (2, 2)
        Symmetric positive semidefinite (a singular one gives a segment).
    k : float
        Number of standard deviations along each principal axis.
    n : int
        Points on the closed curve.

    Returns
    -------
    points : ndarray (n, 2)
    """
    lam, V = np.linalg.eigh(0.5 * (np.asarray(cov2, float) + np.asarray(cov2, float).T))
    L = V * np.sqrt(np.clip(lam, 0.0, None))
    a = np.linspace(0.0, 2.0 * math.pi, n)
    return np.asarray(mean, float)[None, :] + k * np.stack([np.cos(a), np.sin(a)], axis=1) @ L.T


@dataclass(frozen=True, eq=False)
class EventEllipse:
    """The 3σ position ellipse at one event of a LinCov result.

    Attributes
    ----------
    name : str
        Burn name (before the burn), or ``"arrival"`` (after the last burn).
    time : float
        s.
    center : ndarray (2,)
        Nominal (x, z), length unit.
    ellipse : ndarray (n, 2)
        The 3σ ellipse of (x, z).
    sigma : ndarray (2,)
        1σ of x and z.
    segment : ndarray (m, 2)
        The nominal trajectory near the event (x, z).
    """

    name: str
    time: float
    center: np.ndarray
    ellipse: np.ndarray
    sigma: np.ndarray
    segment: np.ndarray


def event_ellipses(res, k: float = 3.0, n_segment: int = 400) -> list[EventEllipse]:
    """3σ (x, z) ellipses of the true state just before each burn and after the last (arrival).

    Parameters
    ----------
    res : rpoplan.lincov.LinCovResult
    k : float
        Standard deviations.
    n_segment : int
        Points of the whole nominal trajectory, of which the stretch near each event is kept.

    Returns
    -------
    list of EventEllipse
    """
    t = np.linspace(res.plan.t0, float(res.burn_times[-1]), n_segment)
    nom = res.nominal_state(t)[:, list(_XZ)]
    out = []
    events = [(name, float(tb), res.nominal_before[i], res.state_before[i])
              for i, (name, tb) in enumerate(zip(res.burn_names, res.burn_times))]
    after = res.nominal_before[-1].copy()
    after[3:] += res.nominal_dv[-1]
    events.append(("arrival", float(res.burn_times[-1]), after, res.state_after[-1]))
    for name, tb, x, P in events:
        c = np.asarray(x)[list(_XZ)]
        P2 = P[np.ix_(_XZ, _XZ)]
        ell = ellipse_points(c, P2, k)
        half = max(float(np.ptp(ell, axis=0).max()), 1e-12) * 1.2
        near = np.all(np.abs(nom - c) <= half, axis=1)
        out.append(EventEllipse(name, tb, c, ell, np.sqrt(np.clip(np.diag(P2), 0, None)), ell[:0] if not near.any()
                                else nom[near]))
    return out


def dv_density_curves(res, k: int, lo: float, hi: float, n: int = 300) -> tuple[np.ndarray, np.ndarray]:
    """LinCov's density of burn k's ‖Δv‖ on [lo, hi], (r, pdf) in length unit/s and s/length unit.

    Parameters
    ----------
    res : rpoplan.lincov.LinCovResult
    k : int
        Burn index.
    lo, hi : float
        The range, length unit/s.
    n : int

    Returns
    -------
    r, pdf : ndarray (n,)
    """
    r = np.linspace(max(lo, 0.0), hi, n)
    return r, np.asarray(res.magnitude_distribution(k).density(r), dtype=float)


def arrival_samples(scenario, dispersion, n: int = 4000, *, guidance: str | None = None) -> np.ndarray:
    """The true state after the last burn of the guided Monte Carlo's first ``n`` samples, (n, 6).

    The very samples of :func:`rpoplan.sweep.sweep` with the same dispersion and seed (its first
    block, the same streams), as deviations added to the nominal arrival state.

    Parameters
    ----------
    scenario : Scenario
    dispersion : Dispersion
    n : int
        At most one block (16384).
    guidance : {"closed-loop", "open-loop"}, optional

    Returns
    -------
    states : ndarray (n, 6)
    """
    from ..scenario._dispersion import BLOCK
    from ..sweep._guided_sweep import guided_block, guided_spec

    n = int(min(max(n, 1), BLOCK))
    if guidance is not None:
        dispersion = dispersion.with_errors(navigation=dispersion.navigation, execution=dispersion.execution,
                                            guidance=guidance)
    spec, *_ = guided_spec(scenario, dispersion, n, False, False, None, moments=True)
    with np.errstate(over="ignore", invalid="ignore"):
        _, _, out = guided_block(spec, 0)
    return np.ascontiguousarray(out[-6:, :n].T)


# --------------------------------------------------------------------------- drawing
def plot_lincov(res, path=None, *, k: float = 3.0, fig=None):
    """The nominal trajectory with the 3σ position ellipse at each event (one zoomed panel per event).

    Parameters
    ----------
    res : rpoplan.lincov.LinCovResult
    path : str or os.PathLike, optional
        Written when given (.png, .svg or .pdf; checked before drawing).
    k : float
        Ellipse size in standard deviations.
    fig : matplotlib Figure or SubFigure, optional

    Returns
    -------
    fig : matplotlib.figure.Figure
        First panel: the whole approach in the x–z plane with the events marked; then one panel per
        event, to scale around its nominal point.
    """
    if path is not None:
        check_figure_path(path)
    ells = event_ellipses(res, k)
    u = res.length_unit
    n_pan = 1 + len(ells)
    ncols = min(4, n_pan)
    nrows = math.ceil(n_pan / ncols)
    fig, owned = target_figure(fig, (4.0 * ncols, 3.4 * nrows))
    axes = fig.subplots(nrows, ncols, squeeze=False)
    ax0 = axes.flat[0]
    t = np.linspace(res.plan.t0, float(res.burn_times[-1]), 800)
    nom = res.nominal_state(t)
    lin = res.plan.scenario.model.label or "linear"
    ax0.plot(nom[:, 0], nom[:, 2], color="C0", lw=1.3, label=f"{lin} nominal trajectory")
    cs = np.array([e.center for e in ells[:-1]])
    ax0.plot(cs[:, 0], cs[:, 1], "o", color="C1", ms=5, label="burns (zoomed in the other panels)")
    ax0.plot([0], [0], "k*", ms=10, label="target")
    ax0.invert_yaxis()
    ax0.set_xlabel(f"downrange x [{u}]")
    ax0.set_ylabel(f"radial z [{u}] (positive down)")
    ax0.set_title(f"{res.scenario_name[:48]}", fontsize=8)
    tidy_axis(ax0)
    ax0.legend(fontsize=6.5, loc="best", framealpha=0.9)
    for ax, e in zip(list(axes.flat)[1:], ells):
        if e.segment.size:
            ax.plot(e.segment[:, 0], e.segment[:, 1], color="C0", lw=1.0, label=f"{lin} nominal trajectory")
        ax.fill(e.ellipse[:, 0], e.ellipse[:, 1], color="C3", alpha=0.25, lw=0)
        ax.plot(e.ellipse[:, 0], e.ellipse[:, 1], color="C3", lw=1.2, label=f"{k:g}σ position")
        ax.plot([e.center[0]], [e.center[1]], "o" if e.name != "arrival" else "*", color="C1" if e.name != "arrival"
                else "k", ms=6, label="nominal point")
        ax.set_aspect("equal", adjustable="datalim")
        ax.invert_yaxis()
        when = f"before {e.name}" if e.name != "arrival" else f"after {res.burn_names[-1]} (arrival)"
        ax.set_title(f"{when}, t = {e.time:.0f} s: 1σ x {e.sigma[0]:.3g}, z {e.sigma[1]:.3g} {u}", fontsize=7.5)
        ax.set_xlabel(f"x [{u}]")
        ax.set_ylabel(f"z [{u}]")
        tidy_axis(ax)
        ax.legend(fontsize=6, loc="upper right", framealpha=0.85)
    for ax in list(axes.flat)[n_pan:]:
        ax.set_visible(False)
    fig.suptitle(f"LinCov dispersions in the {lin} model, {res.guidance} ({k:g}σ, true state)", fontsize=9)
    return finish(fig, path, owned)


def plot_dv_densities(res, sweep_result, path=None, *, bins: int = 60, fig=None):
    """Each burn's ‖Δv‖ histogram of the Monte Carlo (as a density) with LinCov's density overlaid.

    Parameters
    ----------
    res : rpoplan.lincov.LinCovResult
    sweep_result : rpoplan.sweep.SweepResult
        The guided Monte Carlo of the same error models.
    path : str or os.PathLike, optional
    bins : int
    fig : matplotlib Figure or SubFigure, optional

    Returns
    -------
    fig : matplotlib.figure.Figure
        One panel per burn.
    """
    from ._sweep import readable_count

    if path is not None:
        check_figure_path(path)
    names = list(res.burn_names)
    ncols = min(3, len(names))
    nrows = math.ceil(len(names) / ncols)
    fig, owned = target_figure(fig, (4.4 * ncols, 3.3 * nrows))
    axes = fig.subplots(nrows, ncols, squeeze=False)
    unit = f"{res.length_unit}/s"
    for kb, (ax, name) in enumerate(zip(axes.flat, names)):
        edges, counts = sweep_result.histogram_of(name, bins)
        edges = np.asarray(edges, float)
        counts = np.asarray(counts, float)
        width = np.diff(edges)
        total = counts.sum()
        dens = counts / (total * np.where(width > 0, width, 1.0)) if total else counts
        ax.stairs(dens, edges, fill=True, alpha=0.5, label=f"Monte Carlo, {readable_count(sweep_result.n_ok)} samples")
        r, pdf = dv_density_curves(res, kb, float(edges[0]), float(edges[-1]))
        ax.plot(r, pdf, color="k", lw=1.3, label="LinCov density")
        ax.set_xlabel(f"‖Δv‖ of {name} [{unit}]")
        ax.set_ylabel(f"density [1/({unit})]")
        tidy_axis(ax)
        top = max(float(dens.max(initial=0.0)), float(np.max(pdf, initial=0.0)), 1e-300)
        ax.set_ylim(0, top * 1.45)
        ax.legend(fontsize=6.5, loc="upper right", framealpha=0.9)
    for ax in list(axes.flat)[len(names):]:
        ax.set_visible(False)
    fig.suptitle(f"{res.scenario_name} — ‖Δv‖ per burn, {res.guidance}: Monte Carlo against LinCov", fontsize=9)
    return finish(fig, path, owned)


def plot_arrival_scatter(res, states, path=None, *, fig=None):
    """Arrival states of Monte Carlo samples with LinCov's 1σ and 3σ ellipses, in x–z and x–y.

    Parameters
    ----------
    res : rpoplan.lincov.LinCovResult
    states : array_like (n, 6)
        Arrival states of samples (:func:`arrival_samples`).
    path : str or os.PathLike, optional
    fig : matplotlib Figure or SubFigure, optional

    Returns
    -------
    fig : matplotlib.figure.Figure
        Two panels: in plane (x, z) and out of plane (x, y).
    """
    if path is not None:
        check_figure_path(path)
    S = np.asarray(states, float)
    fig, owned = target_figure(fig, (9.0, 4.0))
    axes = fig.subplots(1, 2, squeeze=False)
    u = res.length_unit
    after = res.nominal_before[-1].copy()
    after[3:] += res.nominal_dv[-1]
    P = res.state_after[-1]
    m = after + res.arrival_mean
    for ax, (i, j), lab in zip(axes.flat, (_XZ, _XY), ("radial z", "cross-track y")):
        ax.plot(S[:, i], S[:, j], ".", ms=1.5, alpha=0.35, color="C0", label=f"Monte Carlo, {len(S)} samples")
        for kk, ls in ((1.0, "--"), (3.0, "-")):
            e = ellipse_points(m[[i, j]], P[np.ix_((i, j), (i, j))], kk)
            ax.plot(e[:, 0], e[:, 1], color="C3", ls=ls, lw=1.2, label=f"LinCov {kk:g}σ")
        ax.plot([after[i]], [after[j]], "k*", ms=9, label="nominal arrival")
        ax.set_aspect("equal", adjustable="datalim")
        if j == 2:
            ax.invert_yaxis()
        ax.set_xlabel(f"downrange x [{u}]")
        ax.set_ylabel(f"{lab} [{u}]" + (" (positive down)" if j == 2 else ""))
        tidy_axis(ax)
        ax.legend(fontsize=6.5, loc="upper right", framealpha=0.85)
    inside = _fraction_inside(S[:, :3] - m[:3], P[:3, :3], 3.0)
    fig.suptitle(f"Arrival after {res.burn_names[-1]}, {res.guidance}: {100 * inside:.1f} % of the samples inside"
                 " the 3σ position ellipsoid (Gaussian: 97.1 %)", fontsize=9)
    return finish(fig, path, owned)


def _fraction_inside(d: np.ndarray, P: np.ndarray, k: float) -> float:
    """Share of rows of d with dᵀ P⁺ d ≤ k² (on P's range)."""
    lam, V = np.linalg.eigh(0.5 * (P + P.T))
    keep = lam > lam.max(initial=0.0) * 1e-12
    if not keep.any():
        return 1.0
    y = d @ V[:, keep]
    return float(np.mean((y * y / lam[keep]).sum(axis=1) <= k * k))


def plot_linear_comparison(comparison, path=None, *, samples: int = 4000, fig=None):
    """``rpoplan sweep --compare-linear --plot``: the ‖Δv‖ densities above, the arrival scatter below.

    Parameters
    ----------
    comparison : rpoplan.sweep.LinearComparison
    path : str or os.PathLike, optional
    samples : int
        Arrival samples drawn in the scatter (the sweep's first ones).
    fig : matplotlib Figure or SubFigure, optional

    Returns
    -------
    fig : matplotlib.figure.Figure
    """
    if path is not None:
        check_figure_path(path)
    res, sw = comparison.lincov, comparison.sweep
    ncols = min(3, len(res.burn_names))
    rows = math.ceil(len(res.burn_names) / ncols)
    fig, owned = target_figure(fig, (4.4 * ncols, 3.3 * rows + 4.4))
    top, bottom = fig.subfigures(2, 1, height_ratios=[3.3 * rows, 4.4])
    plot_dv_densities(res, sw, fig=top)
    states = arrival_samples(res.plan.scenario, sw.dispersion, min(samples, sw.n_ok), guidance=res.guidance)
    plot_arrival_scatter(res, states, fig=bottom)
    return finish(fig, path, owned)
