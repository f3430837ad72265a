"""Histograms of a sweep's total and per-burn Δv (the only sweep module that imports matplotlib)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["plot_sweep"]


def _column_hist(result, j: int, bins: int):
    """(edges, counts) of column j: from the kept samples, or the sketch rebinned to ~``bins`` bins."""
    if result.values is not None:
        v = result.values[j]
        if v.size == 0:
            return np.array([0.0, 1.0]), np.zeros(1)
        counts, edges = np.histogram(v, bins=bins)
        return edges, counts
    lo, width, counts = result.histogram
    c = counts[j][1:-1]  # drop under/overflow (their samples are outside the drawn range)
    nz = np.nonzero(c)[0]
    if nz.size == 0:
        return np.array([0.0, 1.0]), np.zeros(1)
    a, b = nz[0], nz[-1] + 1
    step = max(1, math.ceil((b - a) / bins))
    b = a + math.ceil((b - a) / step) * step
    c = np.pad(c, (0, max(0, b - c.size)))[a:b].reshape(-1, step).sum(axis=1)
    edges = lo[j] + width[j] * (a + step * np.arange(c.size + 1))
    return edges, c


def plot_sweep(result, path=None, *, bins: int = 60, show_percentiles: bool = True):
    """Draw histograms of the total Δv and of each burn's ‖Δv‖.

    Parameters
    ----------
    result : SweepResult
    path : str or path, optional
        Save the figure there (format from the suffix) and close it.
    bins : int
        Histogram bins per panel.

    Returns
    -------
    matplotlib.figure.Figure or None
        The figure when ``path`` is None.
    """
    import matplotlib

    if path is not None:
        matplotlib.use("Agg")  # file output needs no display
    import matplotlib.pyplot as plt

    names = ["total", *result.burn_names]
    cols = {name: j for j, name in enumerate([*result.burn_names, "total"])}
    ncols = min(3, len(names))
    nrows = math.ceil(len(names) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 3.2 * nrows), squeeze=False)
    unit = f"{result.length_unit}/s"
    for ax, name in zip(axes.flat, names):
        j = cols[name]
        edges, counts = _column_hist(result, j, bins)
        ax.stairs(counts, edges, fill=True, alpha=0.6, label=f"{result.n_ok} samples")
        st = result.stats[name]
        if show_percentiles and st.count:
            ax.axvline(st.mean, color="k", lw=1.2, label=f"mean {st.mean:.3g}")
            ax.axvline(st.p95, color="tab:orange", ls="--", lw=1.0, label=f"p95 {st.p95:.3g}")
            ax.axvline(st.p99, color="tab:red", ls=":", lw=1.2, label=f"p99 {st.p99:.3g}")
        label = "total Δv  Σ‖Δv_k‖" if name == "total" else f"‖Δv‖ of {name}"
        ax.set_xlabel(f"{label} [{unit}]")
        ax.set_ylabel("samples per bin")
        ax.legend(fontsize=7, loc="upper right")
    for ax in list(axes.flat)[len(names):]:
        ax.set_visible(False)
    title = f"{result.scenario_name} — {result.method}, {result.n_done} samples, seed {result.seed}"
    if result.interrupted:
        title += f" (interrupted: {result.n_done} of {result.n_requested})"
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
        return None
    return fig
