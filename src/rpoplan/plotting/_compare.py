"""Solver cross-validation figure: wall time and objective error per back-end, coloured by verdict."""

from __future__ import annotations

import numpy as np

from ._common import check_figure_path, finish, target_figure, tidy_axis

__all__ = ["plot_comparison"]

_VERDICT = {True: ("C0", "agrees"), False: ("C3", "disagrees or failed"), None: ("0.6", "skipped (not run)")}


def plot_comparison(report, path=None, *, fig=None):
    """Wall time and objective error per back-end of a solver cross-validation (``rpoplan compare``).

    Back-ends that agree are blue, those that disagree or fail red; a skipped
    back-end (not run on purpose) has no bars and is marked "skipped", one
    without a solution "no solution".  The error axis spans the errors found
    (an exact match, error 0, is a marker at the axis floor labelled "exact");
    each back-end's tolerance is a black tick.

    Parameters
    ----------
    report : rpoplan.solvers.Comparison
        From :func:`rpoplan.solvers.cross_validate`.
    path : str or os.PathLike, optional
    fig : matplotlib Figure or SubFigure, optional

    Returns
    -------
    fig : matplotlib.figure.Figure
        Two axes sharing the back-end names: wall time and relative objective error (log scales).
    """
    from matplotlib.patches import Patch

    if path is not None:
        check_figure_path(path)
    rows = list(report.rows)
    y = np.arange(len(rows))
    fig, owned = target_figure(fig, (12, 0.32 * len(rows) + 2.4))
    at, ae = fig.subplots(1, 2, sharey=True)
    colors = [_VERDICT[r.agrees][0] for r in rows]
    ran = [i for i, r in enumerate(rows) if r.agrees is not None]
    at.barh([y[i] for i in ran], [max(rows[i].result.time_s, 1e-6) for i in ran], color=[colors[i] for i in ran])
    at.set_xscale("log")
    at.set_xlabel("wall time [s]")
    at.set_yticks(y, [r.solver for r in rows], fontsize=8)
    at.invert_yaxis()
    at.grid(True, axis="x", alpha=0.3)
    errs = [r.objective_error for r in rows]
    tols = [r.tolerance.objective + (report.reference.objective_allowance or 0.0) for r in rows]
    positive = [e for e in errs if e is not None and e > 0]
    # The axis spans the errors found (and the tolerances), not a fixed 1e-17: bars start a decade below the least.
    floor = 10 ** np.floor(np.log10(min(positive or [min(tols + [1e-12])]))) / 10
    top = 10 ** np.ceil(np.log10(max(positive + tols + [floor * 100]))) * 3
    for k, (e, r) in enumerate(zip(errs, rows)):
        if r.agrees is None:
            at.text(0.01, k, "skipped", va="center", ha="left", fontsize=7, color="0.4",
                    transform=at.get_yaxis_transform())
            ae.text(floor, k, " skipped", va="center", fontsize=7, color="0.4")
        elif e is None:
            ae.text(floor, k, " no solution", va="center", fontsize=7, color="C3")
        elif e == 0:
            ae.plot([floor], [k], "D", color=colors[k], ms=4)
            ae.text(floor, k, "   exact", va="center", fontsize=7)
        else:
            ae.barh([k], [e - floor], left=floor, color=colors[k])
    ae.plot([t for t, r in zip(tols, rows) if r.agrees is not None], [y[i] for i in ran], "|", color="k", ms=9,
            label="tolerance")
    ae.set_xscale("log")
    ae.set_xlim(floor, top)
    ae.set_xlabel("relative objective error vs the reference [–]")
    ae.grid(True, axis="x", alpha=0.3)
    used = sorted({r.agrees for r in rows}, key=lambda v: (v is None, v is False))
    handles = [Patch(color=_VERDICT[v][0], label=_VERDICT[v][1]) for v in used]
    fig.legend(handles=handles + ae.get_legend_handles_labels()[0], loc="outside lower center", ncols=4, fontsize=8)
    tidy_axis(at, y=False)
    tidy_axis(ae, y=False)
    f = report.formulation
    fig.suptitle(f"{f.name}: {f.kind} ({f.problem_class}), reference {report.reference.label}", fontsize=10)
    return finish(fig, path, owned)
