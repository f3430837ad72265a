"""Figures and the interactive viewer: the only package that imports matplotlib (and plotly), on first use.

Every figure function takes computed results (it does no mathematics beyond
sampling what the result already defines: :mod:`._data` holds those
numbers, apart from the drawing), returns the matplotlib Figure, writes it
to ``path`` when given (png, svg or pdf by extension; the name is checked
before any drawing), and draws into the caller's Figure or SubFigure when
given ``fig=`` (``ax=`` for single-panel figures) so that figures compose.
Without a display the Agg back-end is selected.

One module per figure kind: ``_plan`` (plans, the primer vector),
``_verify`` (truth model against CW), ``_glideslope``, ``_compare``
(back-ends), ``_sweep`` (dispersion histograms), ``_lincov`` (LinCov
ellipses, Δv densities against the Monte Carlo, arrival scatter), ``_safety`` (keep-out
zones, abort drifts, closest-approach markers), ``_html`` (the
self-contained interactive viewer, with plotly), ``_common`` (files, the
back-end, label placement).
"""

from ._common import (
    FIGURE_FORMATS,
    FIGURE_MARK,
    check_figure_path,
    figure_bytes,
    save_figure,
    written_by_rpoplan,
)
from ._compare import plot_comparison
from ._glideslope import plot_glideslope
from ._html import HTML_FORMATS, check_html_path, viewer_figure, write_html
from ._lincov import plot_arrival_scatter, plot_dv_densities, plot_lincov, plot_linear_comparison
from ._plan import draw_dv_bars, draw_orbital_plane, draw_time_history, plot_plan, plot_primer
from ._sweep import plot_sweep
from ._verify import plot_verification

__all__ = [
    "plot_plan",
    "plot_primer",
    "plot_glideslope",
    "plot_verification",
    "plot_comparison",
    "plot_sweep",
    "plot_lincov",
    "plot_dv_densities",
    "plot_arrival_scatter",
    "plot_linear_comparison",
    "draw_orbital_plane",
    "draw_time_history",
    "draw_dv_bars",
    "write_html",
    "viewer_figure",
    "check_html_path",
    "save_figure",
    "check_figure_path",
    "figure_bytes",
    "written_by_rpoplan",
    "FIGURE_FORMATS",
    "FIGURE_MARK",
    "HTML_FORMATS",
]
