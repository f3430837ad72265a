"""Dispersion sweep figure: histograms of the total and per-burn Δv with their mean and percentiles."""

from __future__ import annotations

import math

from ._common import check_figure_path, finish, target_figure, tidy_axis

__all__ = ["plot_sweep", "count_text"]


def count_text(n: int) -> str:
    """A sample count people read at a glance: 2 000, 1.5 million, 100 million."""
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
        One histogram per column: the total first, then each burn.
    """
    if path is not None:
        check_figure_path(path)
    names = ["total", *result.burn_names]
    ncols = min(3, len(names))
    nrows = math.ceil(len(names) / ncols)
    fig, owned = target_figure(fig, (4.4 * ncols, 3.3 * nrows))
    axes = fig.subplots(nrows, ncols, squeeze=False)
    unit = f"{result.length_unit}/s"
    for ax, name in zip(axes.flat, names):
        edges, counts = result.histogram_of(name, bins)
        ax.stairs(counts, edges, fill=True, alpha=0.6, label=f"{count_text(result.n_ok)} samples")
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
    for ax in list(axes.flat)[len(names):]:
        ax.set_visible(False)
    title = f"{result.scenario_name} — {result.method}, {count_text(result.n_done)} samples, seed {result.seed}"
    if result.interrupted:
        title += f" (interrupted: {count_text(result.n_done)} of {count_text(result.n_requested)})"
    fig.suptitle(title, fontsize=9)
    return finish(fig, path, owned)
