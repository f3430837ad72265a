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
