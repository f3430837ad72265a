"""Figures read well, checked mechanically for every bundled problem; they show what they exist to show.

Readability (tests/_readability.py): no two texts overlap, every axis has a
label with a unit, every panel with several labelled artists has a legend.
"""

from __future__ import annotations

import numpy as np
import pytest

import rpoplan
from rpoplan import plotting

from _readability import check_readable, missing_legends, overlapping_texts, unlabelled_axes
from conftest import PROBLEMS

ALL = sorted(PROBLEMS.glob("*.toml"))


def _plan_of(path):
    sc = rpoplan.load_scenario(path)
    if not sc.burns:
        return None
    method = "exact" if sc.n_components == len(sc.constraints) else "min-fuel"
    return rpoplan.solve(sc, method)


# --------------------------------------------------------------------------- the checker itself
def test_the_checker_finds_what_it_looks_for():
    plt = plotting._common.pyplot()
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1], label="a")
    ax.plot([0, 1], [1, 0], label="b")
    ax.text(0.5, 0.5, "NSR")
    ax.text(0.5, 0.5, "TPI")
    ax.set_xlabel("time")  # no unit
    assert overlapping_texts(fig) and unlabelled_axes(fig) and missing_legends(fig)
    plt.close(fig)


# --------------------------------------------------------------------------- every bundled problem
@pytest.mark.parametrize("problem", [p for p in ALL if rpoplan.load_scenario(p).burns], ids=lambda p: p.stem)
def test_plan_figure_is_readable(problem):
    plan = _plan_of(problem)
    fig = plotting.plot_plan(plan, n=300)
    check_readable(fig)
    ax, az, ah, ab = fig.axes[:4]
    # Every drawn burn in view is named once on each plane panel.
    names = [t.get_text() for t in ax.texts]
    assert sorted(names) == sorted(b.name for b in plotting._data.shown_burns(plan))
    # The terminal panel zooms: it spans at most TERMINAL_MAX_SHARE of the whole plane panel.
    whole = max(np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim()))
    zoom = max(np.ptp(az.get_xlim()), np.ptp(az.get_ylim()))
    assert zoom <= 1.3 * plotting._data.TERMINAL_MAX_SHARE * whole * 2
    # A planar plan shows its range, not an empty y(t).
    planar = all(np.all(b.dv[1] == 0) for b in plan.burns) and plan.scenario.s0[1] == 0 and plan.scenario.s0[4] == 0
    assert ("range" in ah.get_ylabel()) == planar
    plotting._common.pyplot().close(fig)


def test_hold_point_and_target_stay_apart_in_the_terminal_panel():
    plan = rpoplan.solve(PROBLEMS / "dannemiller-nc-nh-ti-tf.toml")  # ends at a hold point 1000 ft before the target
    fig = plotting.plot_plan(plan, n=300)
    az = fig.axes[1]
    fig.draw_without_rendering()
    to_px = az.transData.transform
    end = plan.trajectory(times=[plan.burns[-1].time]).states[0]
    d = np.hypot(*(to_px((end[0], end[2])) - to_px((0.0, 0.0))))
    assert d >= 40.0, f"hold point and target {d:.1f} px apart"
    plotting._common.pyplot().close(fig)


@pytest.mark.parametrize("problem", [p for p in ALL if (s := rpoplan.load_scenario(p)).burns
                                     and s.n_components == len(s.constraints)], ids=lambda p: p.stem)
def test_verification_figure_is_readable_and_shows_the_miss(problem):
    from rpoplan import verify

    res = verify.verify(rpoplan.solve(problem))
    fig = plotting.plot_verification(res, n=300)
    check_readable(fig)
    ax, az, ae = fig.axes[:3]
    assert ae.get_yscale() == "log"
    # The arrival zoom holds both end points and is no larger than a few misses across.
    miss = float(np.linalg.norm(res.terminal_error[:3]))
    assert max(np.ptp(az.get_xlim()), np.ptp(az.get_ylim())) <= max(3 * miss, 1e-6 * np.ptp(ax.get_xlim()) * 10)
    # The error panel's ‖Δr‖ curve ends at the terminal miss.
    rline = [ln for ln in ae.lines if "‖Δr‖" in ln.get_label()][0]
    assert rline.get_ydata()[-1] == pytest.approx(miss, rel=1e-6)
    plotting._common.pyplot().close(fig)


@pytest.mark.parametrize("problem", [p for p in ALL if "glideslope" in rpoplan.load_scenario(p).extensions],
                         ids=lambda p: p.stem)
def test_glideslope_figure_is_readable_and_shows_the_closed_loop(problem):
    from rpoplan.glideslope import compare_laws
    from rpoplan.verify import simulate_glideslope

    sc = rpoplan.load_scenario(problem)
    cmp_ = compare_laws(sc.extensions["glideslope"])
    sims = {law: simulate_glideslope(sc, law) for law in ("rpop", "optimal")}
    fig = plotting.plot_glideslope(cmp_, simulations=sims)
    check_readable(fig)
    ax, au, ad = fig.axes[:3]
    # The closed-loop curves are drawn above the CW ones (with markers) and their difference has its own panel.
    closed = [ln for ln in ax.lines if "closed loop" in ln.get_label()]
    cw = [ln for ln in ax.lines if "closed form" in ln.get_label()]
    assert len(closed) == 2 and all(c.get_zorder() > w.get_zorder() for c in closed for w in cw)
    for law, ln in zip(("rpop", "optimal"), ad.lines):
        sim = sims[law]
        ref = cmp_.reference.range(sim.times) if law == "rpop" else cmp_.solution.range(sim.times)
        np.testing.assert_allclose(ln.get_ydata(), sim.ranges - ref)
    plotting._common.pyplot().close(fig)


def test_comparison_figure_is_readable_with_skipped_backends():
    from rpoplan.solvers import cross_validate

    rep = cross_validate(PROBLEMS / "glideslope-rbar-cygnus.toml", steps=100,
                         backends=["qpsolvers:osqp", "qpsolvers:quadprog", "CLARABEL"])
    assert [r.agrees for r in rep.rows].count(None) == 1  # quadprog: skipped (semidefinite P)
    fig = plotting.plot_comparison(rep)
    check_readable(fig)
    at, ae = fig.axes[:2]
    skipped = [i for i, r in enumerate(rep.rows) if r.agrees is None][0]
    # No bar for the skipped back-end, in either panel; its name is written instead.
    for a in (at, ae):
        assert not any(abs(p.get_y() + p.get_height() / 2 - skipped) < 0.3 for p in a.patches)
    # The error axis spans the errors found, not down to 1e-17.
    errs = [r.objective_error for r in rep.rows if r.objective_error]
    assert ae.get_xlim()[0] >= min(errs) / 1000
    # The colours have a legend.
    assert {"agrees", "skipped (not run)"} <= {t.get_text() for t in fig.legends[0].get_texts()}
    plotting._common.pyplot().close(fig)


def test_sweep_figure_is_readable_and_legends_read_well():
    from rpoplan.sweep import sweep

    res = sweep(PROBLEMS / "dannemiller-dispersed.toml", samples=2000, seed=1)
    fig = plotting.plot_sweep(res)
    check_readable(fig)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels[0] == "2 000 samples"
    assert any(t.startswith("95th percentile") and t.endswith(f"{res.length_unit}/s") for t in labels)
    assert plotting._sweep.readable_count(100_000_000) == "100 million"
    plotting._common.pyplot().close(fig)


# --------------------------------------------------------------------------- composition
def test_every_figure_draws_into_a_callers_figure(tmp_path):
    from rpoplan.glideslope import compare_laws

    plt = plotting._common.pyplot()
    plan = rpoplan.solve(PROBLEMS / "dannemiller-numerical-example.toml")
    outer = plt.figure(figsize=(20, 9), layout="constrained")
    left, right = outer.subfigures(1, 2)
    got = plotting.plot_plan(plan, fig=left, n=200)
    assert got is left and len(left.axes) >= 4
    cmp_ = compare_laws(rpoplan.load_scenario(PROBLEMS / "glideslope-rbar-cygnus.toml").extensions["glideslope"])
    plotting.plot_glideslope(cmp_, fig=right)
    out = plotting.save_figure(outer, tmp_path / "both.png", close=False)
    assert out.stat().st_size > 50_000 and plt.fignum_exists(outer.number)  # the caller's figure stays open
    fig, ax = plt.subplots()
    ph = np.linspace(0, 1, 50)
    assert plotting.plot_primer(ph, 0.5 + 0.5 * ph, [1.0], ax=ax) is fig
    plotting.draw_orbital_plane(ax, plan)
    plt.close("all")


def test_plot_and_markdown_report_write_the_png_once(tmp_path, monkeypatch):
    from rpoplan.cli import main

    calls = []
    real = plotting.plot_plan
    monkeypatch.setattr(plotting, "plot_plan", lambda *a, **k: calls.append(a) or real(*a, **k))
    fig, rep = tmp_path / "x.png", tmp_path / "r.md"
    assert main(["solve", str(PROBLEMS / "dannemiller-numerical-example.toml"), "--quiet", "--plot", str(fig),
                 "--report", str(rep)]) == 0
    assert len(calls) == 1 and not (tmp_path / "r.png").exists()
    assert "![trajectory](x.png)" in rep.read_text()
    html = tmp_path / "r.html"
    calls.clear()
    assert main(["solve", str(PROBLEMS / "dannemiller-numerical-example.toml"), "--quiet", "--plot", str(fig),
                 "--report", str(html)]) == 0
    import base64

    assert len(calls) == 1 and base64.b64encode(fig.read_bytes()).decode() in html.read_text()


def test_a_dense_grid_plan_stays_readable():
    # Least fuel spread over most of a 60-burn grid (a singular arc): names thinned, never piled up.
    import tomllib

    with (PROBLEMS / "dannemiller-simple-two-burn.toml").open("rb") as fh:
        doc = tomllib.load(fh)
    doc["burn"][1] = {"name": "DVf", "after": "DV0", "revolutions": 0.8, "components": ["x", "z"]}
    doc["constraint"] = [{"at": "DVf", "x": -200.0, "z": 0.0, "xdot": 0.0, "zdot": 0.0}]
    doc["initial"]["state"] = [-10_000.0, 0.0, 1_000.0, 0.0, 0.0, 0.0]
    doc["grid"] = {"start": "DV0", "end": "DVf", "count": 60, "components": ["x", "y", "z"]}
    plan = rpoplan.solve(rpoplan.Scenario.from_dict(doc), method="min-fuel")
    assert len(plan.active_burns()) > 30
    fig = plotting.plot_plan(plan, n=300)
    check_readable(fig)
    assert {"DV0", "DVf"} <= {t.get_text() for t in fig.axes[0].texts}
    plotting._common.pyplot().close(fig)


@pytest.mark.parametrize("problem, ecc", [("eccentric-gto", True), ("dannemiller-numerical-example", False)])
def test_figures_name_the_plans_model_and_show_the_true_anomaly_on_eccentric_targets(problem, ecc):
    from rpoplan import verify

    plan = rpoplan.solve(PROBLEMS / f"{problem}.toml")
    lin = "YA" if ecc else "CW"
    for fig in (plotting.plot_plan(plan, n=200), plotting.plot_verification(verify.verify(plan), n=200)):
        check_readable(fig)
        fig.draw_without_rendering()
        labels = [a.get_xlabel() for a in fig.findobj(lambda o: hasattr(o, "get_xlabel"))]
        assert any("true anomaly" in s for s in labels) == ecc
        legends = [t.get_text() for a in fig.axes if a.get_legend() for t in a.get_legend().get_texts()]
        assert any(t.startswith(f"{lin} ") for t in legends) and not any(
            t.startswith("CW " if ecc else "YA ") for t in legends), legends
        if ecc:  # the anomaly scale is the target's: at each burn, θ from Kepler's equation solved here
            sec = [a for a in fig.findobj(lambda o: hasattr(o, "get_xlabel") and "true anomaly" in o.get_xlabel())][0]
            tgt = plan.scenario.target
            e, n = tgt.eccentricity, tgt.omega
            th0 = np.radians(-100.0)  # the file's true_anomaly_deg at t0
            E0 = 2 * np.arctan(np.sqrt((1 - e) / (1 + e)) * np.tan(th0 / 2))
            for b in plan.burns:
                M = E0 - e * np.sin(E0) + n * (b.time - plan.scenario.t0)
                E = M
                for _ in range(60):
                    E -= (E - e * np.sin(E) - M) / (1 - e * np.cos(E))
                th = 2 * np.arctan(np.sqrt((1 + e) / (1 - e)) * np.tan(E / 2))
                assert float(sec._functions[0](b.time)) == pytest.approx(np.degrees(th), abs=1e-6)
        plotting._common.pyplot().close(fig)
