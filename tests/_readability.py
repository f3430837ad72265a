"""A mechanical reader of matplotlib figures: no two texts overlap, every axis has a unit, legends are there.

Written against matplotlib's public geometry (window extents after a layout
pass), not against rpoplan's drawing code: it reads the figure as a person
would look at it.
"""

from __future__ import annotations

from matplotlib.legend import Legend
from matplotlib.text import Text
from matplotlib.ticker import FixedFormatter, FixedLocator


def _visible_axes(fig):
    out = []
    for ax in fig.get_axes():
        if not ax.get_visible():
            continue
        out.append(ax)
        out += [c for c in getattr(ax, "child_axes", []) if c.get_visible()]
    return out


def _tick_labels(axis):
    ticks = axis._update_ticks()  # the ticks that are drawn (inside the view interval)
    out = []
    for t in ticks:
        for lab in (t.label1, t.label2):
            if lab.get_visible() and lab.get_text().strip():
                out.append(lab)
    return out


def _boxes(fig, renderer):
    """(description, bbox) of every drawn text, and of each legend as one box (its texts are inside it)."""
    items = []
    legends = []
    for ax in _visible_axes(fig):
        for axis in (ax.xaxis, ax.yaxis):
            if not axis.get_visible():
                continue
            items += [(f"tick {t.get_text()!r}", t) for t in _tick_labels(axis)]
            label = axis.label
            if label.get_visible() and label.get_text().strip():
                items.append((f"axis label {label.get_text()!r}", label))
            off = axis.get_offset_text()
            if off.get_visible() and off.get_text().strip():
                items.append((f"offset text {off.get_text()!r}", off))
        for t in (ax.title, ax._left_title, ax._right_title):
            if t.get_visible() and t.get_text().strip():
                items.append((f"title {t.get_text()!r}", t))
        items += [(f"text {t.get_text()!r}", t) for t in ax.texts if t.get_visible() and t.get_text().strip()]
        if ax.get_legend() is not None and ax.get_legend().get_visible():
            legends.append(ax.get_legend())
    for f in [fig, *fig.subfigs]:
        items += [(f"figure text {t.get_text()!r}", t) for t in f.texts if t.get_visible() and t.get_text().strip()]
        sup = getattr(f, "_suptitle", None)
        if sup is not None and sup.get_text().strip() and all(t is not sup for _, t in items):
            items.append((f"suptitle {sup.get_text()!r}", sup))
        legends += [lg for lg in f.legends if lg.get_visible()]
    # Text.get_window_extent: an annotation's own text, without its leader line.
    out = [(d, Text.get_window_extent(t, renderer)) for d, t in items]
    out += [(f"legend {[t.get_text() for t in lg.get_texts()][:3]}", lg.get_window_extent(renderer)) for lg in legends]
    return out


def overlapping_texts(fig, min_overlap_px: float = 1.0) -> list[tuple[str, str]]:
    """Pairs of drawn texts (or legends) whose boxes overlap by more than ``min_overlap_px`` in both directions."""
    fig.draw_without_rendering()
    r = fig.canvas.get_renderer()
    boxes = _boxes(fig, r)
    bad = []
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            a, b = boxes[i][1], boxes[j][1]
            dx = min(a.x1, b.x1) - max(a.x0, b.x0)
            dy = min(a.y1, b.y1) - max(a.y0, b.y0)
            if dx > min_overlap_px and dy > min_overlap_px:
                bad.append((boxes[i][0], boxes[j][0]))
    return bad


def _categorical(axis) -> bool:
    """Ticks at fixed places named by words (burn names, back-ends), not numbers."""
    if not isinstance(axis.get_major_locator(), FixedLocator) and not isinstance(axis.get_major_formatter(),
                                                                                 FixedFormatter):
        return False
    words = [t.get_text() for t in axis.get_ticklabels() if t.get_text()]

    def number(s):
        try:
            float(s.replace("−", "-"))
            return True
        except ValueError:
            return False

    return bool(words) and not any(number(w) for w in words)


def unlabelled_axes(fig) -> list[str]:
    """Axes (x or y) with no label carrying a unit in brackets; categorical axes (named ticks) are exempt."""
    bad = []
    for ax in fig.get_axes():
        if not ax.get_visible() or ax in [c for a in fig.get_axes() for c in getattr(a, "child_axes", [])]:
            continue
        for name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            shared = (ax.get_shared_x_axes() if name == "x" else ax.get_shared_y_axes()).get_siblings(ax)
            if _categorical(axis) or any(_categorical(getattr(s, f"{name}axis")) for s in shared if s is not ax):
                continue
            text = axis.label.get_text()
            if not ("[" in text and "]" in text and text.index("[") < text.index("]")):
                bad.append(f"{ax.get_title() or ax}: {name} label {text!r}")
    return bad


def missing_legends(fig) -> list[str]:
    """Axes showing two or more labelled artists that no legend of the figure names (a zoom may share its
    parent panel's legend)."""
    fig_labels = {t.get_text() for lg in fig.legends for t in lg.get_texts()}
    fig_labels |= {t.get_text() for ax in fig.get_axes() if ax.get_legend() is not None
                   for t in ax.get_legend().get_texts()}
    bad = []
    for ax in fig.get_axes():
        if not ax.get_visible():
            continue
        handles, labels = ax.get_legend_handles_labels()
        if len(labels) < 2:
            continue
        leg = ax.get_legend()
        shown = {t.get_text() for t in leg.get_texts()} if isinstance(leg, Legend) else set()
        missing = [lab for lab in labels if lab not in shown and lab not in fig_labels]
        if missing:
            bad.append(f"{ax.get_title()}: {missing}")
    return bad


def check_readable(fig) -> None:
    """Assert the three properties, listing every offence."""
    problems = [f"overlap: {a} / {b}" for a, b in overlapping_texts(fig)]
    problems += [f"no unit: {s}" for s in unlabelled_axes(fig)]
    problems += [f"no legend: {s}" for s in missing_legends(fig)]
    assert not problems, "\n".join(problems)


__all__ = ["check_readable", "overlapping_texts", "unlabelled_axes", "missing_legends", "Text"]
