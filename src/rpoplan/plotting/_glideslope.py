"""Glideslope figures: range and controls of the RPOP and optimal laws, and their closed-loop flights."""

from __future__ import annotations

import numpy as np

from ._common import check_figure_path, finish, target_figure, tidy_axis

__all__ = ["plot_glideslope"]

_LAW_COLORS = {"rpop": "C0", "optimal": "C1"}


def plot_glideslope(comparison, path=None, *, simulations=None, n: int = 600, fig=None):
    """Range against time for the RPOP and optimal laws (Zanetti & Clark Fig. 1) and their controls.

    With ``simulations`` a third panel shows what the overlay cannot: the
    closed-loop range minus the CW closed form against time, per law (the
    closed-loop curves are also drawn over the closed forms, with markers at
    the guidance calls).

    Parameters
    ----------
    comparison : rpoplan.glideslope.LawComparison
        From :func:`rpoplan.glideslope.compare_laws` (CW closed forms, SI units).
    path : str or os.PathLike, optional
    simulations : mapping law → SimulationResult, optional
        Closed-loop runs (:func:`rpoplan.verify.simulate_glideslope`).
    n : int
        Samples of the closed forms.
    fig : matplotlib Figure or SubFigure, optional

    Returns
    -------
    matplotlib.figure.Figure
        Axes: range, controls, and with simulations the closed-loop difference.
    """
    if path is not None:
        check_figure_path(path)
    ref, sol = comparison.reference, comparison.solution
    t_r = np.linspace(0.0, comparison.rpop.duration, n)
    t_o = np.linspace(0.0, comparison.optimal.duration, n)
    sims = dict(simulations or {})
    fig, owned = target_figure(fig, (13, 4.8) if not sims else (13, 8))
    if sims:
        gs = fig.add_gridspec(2, 2, height_ratios=[1.2, 1])
        ax, au, ad = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[0, 1]), fig.add_subplot(gs[1, :])
    else:
        ax, au = fig.subplots(1, 2)
        ad = None
    ax.plot(t_r, ref.range(t_r), color="C0", lw=1.5, label="RPOP glideslope (CW closed form)")
    ax.plot(t_o, sol.range(t_o), color="C1", lw=1.5, ls="--", label="optimal (CW closed form)")
    for law, sim in sims.items():
        color = _LAW_COLORS.get(law, "C2")
        every = max(1, len(sim.times) // 25)
        ax.plot(sim.times, sim.ranges, color=color, lw=0.9, ls=":", marker="o", ms=3, markevery=every, zorder=4,
                alpha=0.9, label=f"{law}, closed loop (two-body)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("range to the docking port [m]")
    ax.set_title("range along the approach line", fontsize=10)
    ax.grid(True, alpha=0.3)
    tidy_axis(ax)
    ax.legend(loc="best", fontsize=8)

    ur, ut = sol.controls(t_o)
    au.plot(t_r, ref.transversal_accel(t_r), color="C0", lw=1.5, label="RPOP u_t (u_r = 0 after the initial impulse)")
    au.plot(t_o, ur, color="C1", lw=1.5, ls="--", label="optimal u_r*")
    au.plot(t_o, ut, color="C2", lw=1.5, ls="-.", label="optimal u_t*")
    au.axhline(0.0, color="k", lw=0.5)
    au.set_xlabel("time [s]")
    au.set_ylabel("acceleration [m/s²]")
    au.set_title(f"controls (RPOP initial impulse {comparison.rpop.initial_impulse:.4g} m/s)", fontsize=10)
    au.grid(True, alpha=0.3)
    tidy_axis(au)
    au.legend(loc="best", fontsize=8)

    if ad is not None:
        for law, sim in sims.items():
            closed = ref.range(sim.times) if law == "rpop" else sol.range(sim.times)
            ad.plot(sim.times, sim.ranges - closed, color=_LAW_COLORS.get(law, "C2"), lw=1.2,
                    label=f"{law}: closed loop − CW closed form (final {sim.final_range:.3g} m)")
        ad.axhline(0.0, color="k", lw=0.5)
        ad.set_xlabel("time [s]")
        ad.set_ylabel("range difference [m]")
        ad.set_title("two-body closed loop against the CW closed form", fontsize=10)
        ad.grid(True, alpha=0.3)
        tidy_axis(ad)
        ad.legend(loc="best", fontsize=8)
    fig.suptitle(getattr(comparison.problem, "name", "") or "glideslope approach")
    return finish(fig, path, owned)
