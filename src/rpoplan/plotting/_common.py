"""What every figure shares: the back-end, writing files, a figure or the caller's, labels that do not collide."""

from __future__ import annotations

import io
import math
import os
from pathlib import Path

import numpy as np

from .._outputs import atomic_path, check_output_path

__all__ = [
    "FIGURE_FORMATS", "FIGURE_MARK", "check_figure_path", "save_figure", "figure_bytes", "written_by_rpoplan",
    "pyplot", "target_figure", "finish", "place_labels", "tidy_axis", "DPI",
]

FIGURE_FORMATS = (".png", ".svg", ".pdf")

#: Written into every figure rpoplan saves (PNG tEXt / SVG / PDF metadata), so that a report
#: may replace a figure it wrote before but never a file of the user's.
FIGURE_MARK = "rpoplan"

#: Resolution of saved raster figures.
DPI = 150


def pyplot():
    """matplotlib.pyplot, with the Agg back-end when there is no display."""
    import matplotlib

    if not os.environ.get("DISPLAY") and not os.environ.get("MPLBACKEND"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def check_figure_path(path) -> Path:
    """``path`` as a Path if a figure can be written there (before any work), else :class:`OutputPathError`.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    path : pathlib.Path
        ``path``, ending in one of :data:`FIGURE_FORMATS` (any case) in a writable folder.

    Raises
    ------
    OutputPathError
        Wrong extension, a folder, or a place that cannot be written
        (:func:`rpoplan._outputs.check_output_path`).
    """
    return check_output_path(path, FIGURE_FORMATS, "a figure")


def _top(fig):
    return getattr(fig, "figure", None) or fig  # a SubFigure's parent Figure (a Figure's .figure is itself)


def save_figure(fig, path, *, close: bool = True) -> Path:
    """Write ``fig`` (or a SubFigure's figure) to ``path`` (png, svg or pdf) atomically; returns the path.

    The format follows the extension; the file's metadata carries
    :data:`FIGURE_MARK` (:func:`written_by_rpoplan`).

    Parameters
    ----------
    fig : matplotlib.figure.Figure or SubFigure
    path : str or os.PathLike
    close : bool
        Close the figure afterwards (pyplot no longer holds it); False for a caller's figure.

    Returns
    -------
    path : pathlib.Path
        The file written.

    Raises
    ------
    OutputPathError
        ``path`` cannot take a figure.
    """
    p = check_figure_path(path)
    fig = _top(fig)
    fmt = p.suffix.lower().lstrip(".")
    meta = {"Creator": FIGURE_MARK} if fmt in ("svg", "pdf") else {"Software": FIGURE_MARK}
    try:
        with atomic_path(p) as tmp:
            fig.savefig(tmp, dpi=DPI, bbox_inches="tight", format=fmt, metadata=meta)
    finally:
        if close:
            pyplot().close(fig)
    return p


def figure_bytes(fig, *, close: bool = True) -> bytes:
    """``fig`` as PNG bytes (for a report that embeds it).

    Parameters
    ----------
    fig : matplotlib.figure.Figure or SubFigure
    close : bool
        Close the figure afterwards.

    Returns
    -------
    png : bytes
        The figure at :data:`DPI` dpi, its metadata carrying :data:`FIGURE_MARK`.
    """
    buf = io.BytesIO()
    fig = _top(fig)
    try:
        fig.savefig(buf, dpi=DPI, bbox_inches="tight", format="png", metadata={"Software": FIGURE_MARK})
    finally:
        if close:
            pyplot().close(fig)
    return buf.getvalue()


def written_by_rpoplan(path) -> bool:
    """True when ``path`` is a figure rpoplan wrote (its metadata carries :data:`FIGURE_MARK`).

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    bool
        True when the first 64 KiB of the file contain :data:`FIGURE_MARK`;
        False when they do not or the file cannot be read.
    """
    try:
        with open(path, "rb") as fh:
            head = fh.read(65536)
    except OSError:
        return False
    return FIGURE_MARK.encode() in head


def target_figure(fig, figsize):
    """(figure, owned): the caller's Figure or SubFigure, or a new constrained-layout figure we own."""
    if fig is not None:
        return fig, False
    return pyplot().figure(figsize=figsize, layout="constrained"), True


def finish(fig, path, owned: bool):
    """Save to ``path`` when given; a figure the caller passed in is theirs to close."""
    if path is not None:
        save_figure(fig, path, close=owned)
    return fig


_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def tidy_axis(ax, *, x=True, y=True) -> None:
    """At most ~6 major ticks; a power of ten common to the tick values goes into the unit of the label.

    ``downrange x [ft]`` with ticks up to 1 000 000 becomes ``downrange x [10⁶ ft]`` with ticks
    −1.0 … 0 (no offset text at the axis end, which collides with titles).  Call it once the
    axis limits are final.
    """
    from matplotlib.ticker import MaxNLocator, NullFormatter

    for on, axis, lim, get_label, set_label in (
            (x, ax.xaxis, ax.get_xlim, ax.get_xlabel, ax.set_xlabel),
            (y, ax.yaxis, ax.get_ylim, ax.get_ylabel, ax.set_ylabel)):
        if on and axis.get_scale() == "log":
            axis.set_minor_formatter(NullFormatter())  # 2×10⁻³, 3×10⁻³ … crowd a short log axis
        if not on or axis.get_scale() != "linear":
            continue
        axis.set_major_locator(MaxNLocator(nbins=6, steps=[1, 2, 2.5, 5, 10]))
        big = max(abs(v) for v in lim())
        k = int(math.floor(math.log10(big))) if big > 0 and math.isfinite(big) else 0
        k = 3 * (k // 3) if (k >= 4 or k <= -3) else 0
        f = 10.0 ** k
        axis.set_major_formatter(_Decimals(f))
        if k == 0:
            continue
        text = get_label()
        tag = f"10{str(k).translate(_SUPERSCRIPT)}"
        if "[" in text and "]" in text:
            i = text.index("[") + 1
            set_label(f"{text[:i]}{tag} {text[i:]}" if text[i] not in "–-" else f"{text[:i]}{tag}{text[i + 1:]}")
        else:
            set_label(f"{text} [{tag}]")


def _decimals_formatter():
    from matplotlib.ticker import Formatter

    class Decimals(Formatter):
        """Tick values divided by a power of ten, with the fewest decimals that keep every label distinct."""

        def __init__(self, scale: float):
            self.scale = scale

        def format_ticks(self, values):
            v = [x / self.scale for x in values]
            for d in range(0, 13):
                labels = [f"{x:.{d}f}" for x in v]
                if len(set(labels)) == len(labels) and all(abs(float(a) - x) <= 1e-9 * max(abs(x), 1.0)
                                                           or d >= 12 for a, x in zip(labels, v)):
                    break
            return [a[1:] if a.startswith("-") and float(a) == 0.0 else a for a in labels]

        def __call__(self, x, pos=None):  # a lone value (e.g. the cursor readout)
            return f"{x / self.scale:g}"

    return Decimals


def _Decimals(scale: float):
    return _decimals_formatter()(scale)


def anomaly_axis(ax, model) -> None:
    """A second time scale under ``ax``'s time axis: the target's true anomaly θ(t) in degrees.

    Drawn only for an eccentric target, where θ is not proportional to t and the burns' place on the orbit
    (perigee, apogee) is what the reader wants; θ(t) is continuous over revolutions and invertible
    (:meth:`RelativeModel.true_anomaly`, :meth:`RelativeModel.epoch_of_anomaly`).
    """
    if not getattr(model, "eccentricity", 0.0):
        return
    sec = ax.secondary_xaxis(
        -0.32, functions=(lambda t: np.degrees(model.true_anomaly(t)),
                          lambda th: model.epoch_of_anomaly(np.radians(th))))
    sec.set_xlabel("target true anomaly θ [deg]", fontsize=8)
    sec.tick_params(labelsize=8)


def _overlaps(a, b, pad: float = 1.0) -> bool:
    return not (a.x1 + pad <= b.x0 or b.x1 + pad <= a.x0 or a.y1 + pad <= b.y0 or b.y1 + pad <= a.y0)


#: Least gap between two placed labels, points (closer, "NSR" and "TPI" read as one label).
LABEL_GAP = 5.0

#: Offsets tried for a point's label, in points: near first, then farther (with a leader line).
_RINGS = (7, 16, 28, 42)
_DIRECTIONS = ((1, 1), (1, -1), (-1, 1), (-1, -1), (0, 1.3), (0, -1.3), (1.4, 0), (-1.4, 0))


def place_labels(ax, xy, texts, *, color="C1", fontsize=9, obstacles=()):
    """Annotate each data point ``xy[i]`` with ``texts[i]`` where no label, marker or legend is hit.

    Greedy: after the layout is final, each label tries offsets on rings of
    growing radius and takes the first whose box stays inside the axes and
    clear of the labels placed before it, the other points' markers and the
    ``obstacles`` (display-space boxes, e.g. a legend).  Labels away from
    their point get a thin leader line.  A label that fits nowhere is left
    out (dense grids of burns: unnamed markers read better than a pile of
    overlapping names).  Annotations are kept out of the layout so that
    placing them does not move the axes they were placed on.
    """
    from matplotlib.transforms import Bbox

    fig = ax.figure
    top = _top(fig)
    top.draw_without_rendering()
    renderer = top.canvas.get_renderer()
    inside = ax.get_window_extent(renderer)
    pts = ax.transData.transform(np.asarray(xy, dtype=float).reshape(-1, 2)) if len(texts) else np.zeros((0, 2))
    scale = top.dpi / 72.0
    markers = [Bbox.from_extents(p[0] - 4 * scale, p[1] - 4 * scale, p[0] + 4 * scale, p[1] + 4 * scale) for p in pts]
    taken = list(obstacles)
    out = []
    data = np.asarray(xy, dtype=float).reshape(-1, 2)
    for i, (p, text) in enumerate(zip(pts, texts)):
        probe = ax.text(0, 0, text, fontsize=fontsize)
        ext = probe.get_window_extent(renderer)
        probe.remove()
        w, h = ext.width, ext.height
        best, best_score = None, None
        for r in _RINGS:
            for dx, dy in _DIRECTIONS:
                ox, oy = dx * r * scale, dy * r * scale
                # The box's anchor: left of the text when right of the point, and so on.
                x0 = p[0] + ox - (w if dx < 0 else (w / 2 if dx == 0 else 0.0))
                y0 = p[1] + oy - (h if dy < 0 else (h / 2 if dy == 0 else 0.0))
                box = Bbox.from_bounds(x0, y0, w, h)
                hits = sum(_overlaps(box, b, pad=LABEL_GAP * scale) for b in taken) + sum(
                    _overlaps(box, m) for j, m in enumerate(markers) if j != i)
                outside = not (box.x0 >= inside.x0 + 2 and box.x1 <= inside.x1 - 2 and box.y0 >= inside.y0 + 2
                               and box.y1 <= inside.y1 - 2)
                score = (outside, hits, r)
                if best_score is None or score < best_score:
                    best, best_score = (box, r), score
            if not best_score[0] and best_score[1] == 0:
                break
        box, r = best
        if best_score[0] or best_score[1]:
            continue  # nowhere clear: an unnamed marker reads better than overlapping names
        arrow = dict(arrowstyle="-", color=color, lw=0.6, shrinkA=0, shrinkB=3) if r > _RINGS[0] else None
        ann = ax.annotate(text, xy=tuple(data[i]), textcoords="offset points",
                          xytext=((box.x0 - p[0]) / scale, (box.y0 - p[1]) / scale), ha="left", va="bottom",
                          fontsize=fontsize, color=color, annotation_clip=False, arrowprops=arrow)
        ann.set_in_layout(False)
        taken.append(box)
        out.append(ann)
    return out
