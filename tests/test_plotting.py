"""Figures and reports: produced without a display, labelled, and drawing the computed data."""

from __future__ import annotations

import numpy as np
import pytest

import rpoplan
from rpoplan import plotting
from rpoplan.cli import main

from conftest import PROBLEMS

NUMEX = PROBLEMS / "dannemiller-numerical-example.toml"


def _exact_problems():
    out = []
    for p in sorted(PROBLEMS.glob("*.toml")):
        sc = rpoplan.load_scenario(p)
        if sc.burns and sc.n_components == len(sc.constraints):
            out.append(p)
    return out


@pytest.fixture(scope="module")
def plan():
    return rpoplan.solve(NUMEX)


def _labels_have_units(ax, categorical_x=False):
    for text in ([] if categorical_x else [ax.get_xlabel()]) + [ax.get_ylabel()]:
        assert "[" in text and "]" in text, text


def test_plan_figure_draws_the_plan(plan, tmp_path):
    out = tmp_path / "plan.png"
    fig = plotting.plot_plan(plan, out)
    assert out.stat().st_size > 20_000  # a real rendered figure, not an empty canvas
    ax_plane, ax_zoom, ax_y, ax_dv = fig.axes
    for ax in fig.axes:
        _labels_have_units(ax, categorical_x=ax is ax_dv)  # bars are labelled by burn name
        assert ax.get_legend() is not None or ax is ax_zoom
    # The in-plane line is the CW trajectory of the plan, x horizontal, z down.
    x, z = ax_plane.lines[0].get_data()
    traj = plan.trajectory(n=800)
    np.testing.assert_allclose(x, traj.states[:, 0])
    np.testing.assert_allclose(z, traj.states[:, 2])
    assert ax_plane.yaxis_inverted()
    # Burn markers sit at the burn positions; bars are the burn magnitudes.
    bx, bz = ax_plane.lines[1].get_data()
    at_burns = plan.trajectory(times=[b.time for b in plan.burns]).states
    np.testing.assert_allclose(bx, at_burns[:, 0])
    np.testing.assert_allclose(bz, at_burns[:, 2])
    heights = [p.get_height() for p in ax_dv.patches]
    np.testing.assert_allclose(heights, [b.magnitude for b in plan.burns])
    assert [t.get_text() for t in ax_plane.texts] == [b.name for b in plan.burns]


@pytest.mark.parametrize("problem", _exact_problems(), ids=lambda p: p.stem)
def test_every_square_problem_plots(problem, tmp_path):
    out = tmp_path / f"{problem.stem}.svg"
    assert main(["solve", str(problem), "--quiet", "--plot", str(out)]) == 0
    assert out.stat().st_size > 10_000 and out.read_text().startswith("<?xml")


def test_bad_figure_name_fails_before_solving(capsys):
    assert main(["solve", str(NUMEX), "--plot", "plan.jpg"]) == 2
    cap = capsys.readouterr()
    assert cap.out == "" and "--plot" in cap.err and ".png" in cap.err


@pytest.mark.parametrize("ext", [".md", ".html"])
def test_report(plan, tmp_path, ext):
    out = tmp_path / f"report{ext}"
    assert main(["solve", str(NUMEX), "--quiet", "--report", str(out)]) == 0
    text = out.read_text()
    for name in ("NC", "NH", "NSR", "TPI", "TPF", "elevation@TPI", "54.19"):
        assert name in text
    if ext == ".md":
        assert (tmp_path / "report.png").stat().st_size > 20_000
        assert "![trajectory](report.png)" in text
    else:
        assert "data:image/png;base64," in text


def test_primer_figure(tmp_path):
    t = np.linspace(0, 100, 201)
    p = 0.5 + 0.5 * np.cos(2 * np.pi * t / 100)
    fig = plotting.plot_primer(t, p, burn_times=[0.0, 100.0], path=tmp_path / "p.png")
    ax = fig.axes[0]
    np.testing.assert_allclose(ax.lines[0].get_ydata(), p)
    assert ax.lines[1].get_ydata()[0] == 1.0  # the ‖p‖ = 1 line
    assert ax.get_legend() is not None and (tmp_path / "p.png").stat().st_size > 5000


def _glideslope_problems():
    return [p for p in sorted(PROBLEMS.glob("*.toml")) if "glideslope" in rpoplan.load_scenario(p).extensions]


@pytest.mark.parametrize("problem", _glideslope_problems(), ids=lambda p: p.stem)
def test_glideslope_figure_draws_both_laws(problem, tmp_path):
    from rpoplan.glideslope import compare_laws

    sc = rpoplan.load_scenario(problem)
    cmp_ = compare_laws(sc.extensions["glideslope"])
    fig = plotting.plot_glideslope(cmp_, tmp_path / "g.png")
    ax_r, ax_u = fig.axes
    for ax in fig.axes:
        _labels_have_units(ax)
        assert ax.get_legend() is not None
    t, r = ax_r.lines[0].get_data()
    np.testing.assert_allclose(r, cmp_.reference.range(t))
    t, r = ax_r.lines[1].get_data()
    np.testing.assert_allclose(r, cmp_.solution.range(t))
    assert r[0] == pytest.approx(cmp_.problem.r0) and r[-1] == pytest.approx(cmp_.problem.rf, abs=1e-6)
    t, ur = ax_u.lines[1].get_data()
    np.testing.assert_allclose(ur, cmp_.solution.controls(t)[0])
    assert (tmp_path / "g.png").stat().st_size > 20_000


@pytest.mark.parametrize("problem", _glideslope_problems(), ids=lambda p: p.stem)
def test_glideslope_cli_plot_and_simulate(problem, tmp_path, capsys):
    import json

    out = tmp_path / "g.pdf"
    assert main(["glideslope", str(problem), "--simulate", "--json", "--plot", str(out)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc["simulation"]) == {"rpop", "optimal"}
    for law in ("rpop", "optimal"):
        # Closed loop in two-body dynamics within 1 % of the CW closed forms.
        assert doc["simulation"][law]["total_dv"] == pytest.approx(doc["laws"][law]["total_dv"], rel=1e-2)
    assert out.read_bytes()[:4] == b"%PDF"


def test_verification_figure(tmp_path):
    from rpoplan import verify

    res = verify.iterate(NUMEX)
    fig = plotting.plot_verification(res, tmp_path / "v.png")
    ax, az, ae = fig.axes[:3]  # orbital plane, arrival zoom, error against time
    for a in fig.axes:
        _labels_have_units(a)
        assert a.get_legend() is not None
    traj = res.cw.plan.trajectory(n=800)
    np.testing.assert_allclose(ax.lines[0].get_xdata(), traj.states[:, 0])
    # The truth lines end near the target: the corrected one within the tolerance.
    xc, zc = ax.lines[2].get_data()
    assert abs(xc[-1]) < 1e-2 and abs(zc[-1]) < 1e-2
    assert (tmp_path / "v.png").stat().st_size > 20_000


def test_verify_cli_plot(tmp_path):
    out = tmp_path / "v.svg"
    assert main(["verify", str(NUMEX), "--quiet", "--plot", str(out)]) == 0
    assert out.stat().st_size > 10_000


def test_grid_solution_writes_the_primer_figure(tmp_path, capsys):
    out = tmp_path / "grid.png"
    assert main(["solve", str(PROBLEMS / "dannemiller-grid.toml"), "--method", "min-fuel", "--plot", str(out)]) == 0
    text = capsys.readouterr().out
    assert "primer vector: max |p|" in text and "idle burns" in text
    assert out.stat().st_size > 20_000 and (tmp_path / "grid_primer.png").stat().st_size > 10_000
