"""Dispersion sweep figure: histograms of the total and per-burn Δv with their mean and percentiles, and of
the samples' closest approach to the target when the sweep has one."""

from __future__ import annotations

import math

from ._common import check_figure_path, finish, target_figure, tidy_axis

__all__ = ["plot_sweep", "readable_count"]


def readable_count(n: int) -> str:
    """A sample count for a figure, read at a glance: thousands spaced (2 000), millions in words (1.5 million).

    Not :func:`rpoplan.scenario._dispersion.count_text`, whose exact digits suit an error message.

    Parameters
    ----------
    n : int

    Returns
    -------
    str
    """
    if n >= 10**6:
        m = n / 10**6
        return f"{m:.3g} million"
    return f"{n:,}".replace(",", " ")


def plot_sweep(result, path=None, *, bins: int = 60, show_percentiles: bool = True, fig=None):
    """Histograms of a dispersion sweep: total Δv and each burn's ‖Δv‖, with mean, p95 and p99.

    Parameters
    ----------
    result : rpoplan.sweep.SweepResult
    path : str or os.PathLike, optional
    bins : int
        Bins per panel.
    show_percentiles : bool
        Draw the mean, p95 and p99 lines (with their values and unit in the legend).
    fig : matplotlib Figure or SubFigure, optional

    Returns
    -------
    fig : matplotlib.figure.Figure
        One histogram per column: the total first, then each burn; then, with a closest approach
        (``sweep(..., closest_approach=True)``), the histogram of the samples' minimum range to the target
        with its minimum, 1st percentile and median.
    """
    if path is not None:
        check_figure_path(path)
    names = ["total", *result.burn_names]
    ca = getattr(result, "closest_approach", None)
    panels = len(names) + (ca is not None)
    ncols = min(3, panels)
    nrows = math.ceil(panels / ncols)
    fig, owned = target_figure(fig, (4.4 * ncols, 3.3 * nrows))
    axes = fig.subplots(nrows, ncols, squeeze=False)
    unit = f"{result.length_unit}/s"
    for ax, name in zip(axes.flat, names):
        edges, counts = result.histogram_of(name, bins)
        ax.stairs(counts, edges, fill=True, alpha=0.6, label=f"{readable_count(result.n_ok)} samples")
        st = result.stats[name]
        if show_percentiles and st.count:
            ax.axvline(st.mean, color="k", lw=1.2, label=f"mean {st.mean:.4g} {unit}")
            ax.axvline(st.p95, color="tab:orange", ls="--", lw=1.0, label=f"95th percentile {st.p95:.4g} {unit}")
            ax.axvline(st.p99, color="tab:red", ls=":", lw=1.2, label=f"99th percentile {st.p99:.4g} {unit}")
        label = "total Δv Σ‖Δv_k‖" if name == "total" else f"‖Δv‖ of {name}"
        ax.set_xlabel(f"{label} [{unit}]")
        ax.set_ylabel("samples per bin [–]")
        tidy_axis(ax)
        # Headroom above the tallest bin keeps the legend off the distribution.
        ax.set_ylim(0, max(float(max(counts, default=0)), 1.0) * 1.55)
        ax.legend(fontsize=6.5, loc="upper right", framealpha=0.9)
    if ca is not None:
        _approach_panel(list(axes.flat)[len(names)], ca, bins, show_percentiles, result.n_ok)
    for ax in list(axes.flat)[panels:]:
        ax.set_visible(False)
    title = f"{result.scenario_name} — {result.method}, {readable_count(result.n_done)} samples, seed {result.seed}"
    if result.interrupted:
        title += f" (interrupted: {readable_count(result.n_done)} of {readable_count(result.n_requested)})"
    fig.suptitle(title, fontsize=9)
    return finish(fig, path, owned)


def _approach_panel(ax, ca, bins: int, show_percentiles: bool, n_ok: int) -> None:
    """The histogram of the samples' closest approach, with its minimum, 1st percentile and median."""
    u = ca.length_unit
    edges, counts = ca.histogram(bins)
    ax.stairs(counts, edges, fill=True, alpha=0.6, color="tab:purple", label=f"{readable_count(ca.count)} samples")
    if show_percentiles and ca.count:
        ax.axvline(ca.min, color="tab:red", lw=1.4, label=f"closest {ca.min:.4g} {u} (sample #{ca.sample})")
        ax.axvline(ca.p1, color="tab:orange", ls="--", lw=1.0, label=f"1st percentile {ca.p1:.4g} {u}")
        ax.axvline(ca.p50, color="k", ls=":", lw=1.0, label=f"median {ca.p50:.4g} {u}")
    ax.set_xlabel(f"closest approach min‖r‖ over the trajectory [{u}]")
    ax.set_ylabel("samples per bin [–]")
    tidy_axis(ax)
    ax.set_ylim(0, max(float(max(counts, default=0)), 1.0) * 1.55)
    ax.legend(fontsize=6.5, loc="upper right", framealpha=0.9)
    if not ca.all_proven:
        ax.set_title(f"{ca.n_unproven} of {n_ok} samples not proven", fontsize=7, color="tab:red")
