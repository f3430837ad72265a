"""Verification figures: CW against the truth model, the error against time, a zoom on the arrival."""

from __future__ import annotations

import numpy as np

from .._format import sig
from ._common import anomaly_axis, check_figure_path, finish, target_figure, tidy_axis
from ._data import arrival_window, plan_curves, truth_errors
from ._plan import burn_lines, label_burns, thin_burn_names

__all__ = ["plot_verification"]

_RUN_COLORS = ("C3", "C4")


def plot_verification(result, path=None, *, n: int = 800, fig=None):
    """A plan flown in the truth model against its CW design: where, how much, and when the miss grows.

    Panels: (1) the orbital plane, CW design and truth trajectories with the
    burns; (2) a zoom on the arrival, where the miss is visible (the designed
    end point and each truth end point, the miss written out); (3) the error
    truth − CW against time on a log scale, per axis |Δx|, |Δy|, |Δz| and the
    position error ‖Δr‖, with the burn epochs named.

    Parameters
    ----------
    result : rpoplan.verify.VerificationResult or rpoplan.verify.IterationResult
        For an iteration, the corrected plan is drawn too (its error is against the same CW design).
    path : str or os.PathLike, optional
    n : int
        Samples of each trajectory.
    fig : matplotlib Figure or SubFigure, optional

    Returns
    -------
    matplotlib.figure.Figure
        Axes: orbital plane, arrival zoom, error against time.
    """
    if path is not None:
        check_figure_path(path)
    errs = truth_errors(result, n=n)
    plan = result.cw.plan if hasattr(result, "corrected") else result.plan
    u = plan.scenario.length_unit
    c = plan_curves(plan, n=n)
    fig, owned = target_figure(fig, (13, 8.5))
    gs = fig.add_gridspec(2, 2, height_ratios=[1.3, 1], width_ratios=[1.5, 1])
    ax, az, ae = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[0, 1]), fig.add_subplot(gs[1, :])
    for a in (ax, az):
        a.plot(c.states[:, 0], c.states[:, 2], color="C0", lw=1.4, label=f"{plan.scenario.model.label} design")
        for k, e in enumerate(errs):
            a.plot(e.truth[:, 0], e.truth[:, 2], color=_RUN_COLORS[k], lw=1.0, ls="--", label=f"{e.label}, truth model")
        a.plot(c.burn_states[:, 0], c.burn_states[:, 2], "o", color="C1", ms=5, label="burns", zorder=3)
        a.plot([0], [0], "k*", ms=10, label="target", zorder=5)
        a.set_xlabel(f"downrange x [{u}]")
        a.set_ylabel(f"radial z [{u}] (positive down)")
        a.grid(True, alpha=0.3)
    end = errs[0].design[-1]
    az.plot([end[0]], [end[2]], "P", color="C0", ms=9, label="designed arrival", zorder=6)
    for k, e in enumerate(errs):
        az.plot([e.truth[-1, 0]], [e.truth[-1, 2]], "X", color=_RUN_COLORS[k], ms=8, zorder=6,
                label=f"{e.label}: miss {sig(float(np.linalg.norm(e.truth[-1, :3] - end[:3])), 4)} {u}")
    xw, zw = arrival_window(errs)
    az.set_xlim(*xw)
    az.set_ylim(*zw)
    for a in (ax, az):
        a.invert_yaxis()
        tidy_axis(a)
    ax.set_title(f"{plan.scenario.name}: {plan.scenario.model.label} design vs truth model", fontsize=10)
    az.set_title(f"arrival at t = {errs[0].times[-1]:.6g} s", fontsize=10)
    ax.legend(loc="best", fontsize=8)
    az.legend(loc="best", fontsize=8)

    styles = (("|Δx|", ":"), ("|Δy|", "-."), ("|Δz|", "--"), ("‖Δr‖", "-"))
    for k, e in enumerate(errs):
        E = e.errors
        for j, (name, ls) in enumerate(styles):
            v = np.where(E[:, j] > 0, E[:, j], np.nan)  # exact zeros (e.g. at t0) have no place on a log axis
            if np.all(np.isnan(v)):
                continue
            ae.plot(e.times, v, color=_RUN_COLORS[k], ls=ls, lw=1.6 if j == 3 else 0.9,
                    label=f"{e.label}: {name}")
    ae.set_yscale("log")
    top = max(float(np.nanmax(e.errors)) for e in errs)
    if top > 0:  # the first instants (errors of 1e-12 and less) would take most of the decades
        ae.set_ylim(bottom=max(ae.get_ylim()[0], top * 1e-7))
    ae.set_xlabel("time [s]")
    anomaly_axis(ae, plan.scenario.model)
    ae.set_ylabel(f"truth − {plan.scenario.model.label} position error [{u}]")
    ae.grid(True, which="both", alpha=0.25)
    burn_lines(ae, c.burns)
    tidy_axis(ae, y=False)
    ae.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    thin_burn_names(fig)
    label_burns(ax, c)
    return finish(fig, path, owned)
