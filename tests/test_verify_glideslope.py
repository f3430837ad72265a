"""Closed-loop glideslope flights in two-body dynamics against Zanetti & Clark's published figures."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rpoplan import ScenarioError, load_scenario
from rpoplan.reference import ZANETTI_CLARK, printed_tolerance
from rpoplan.verify import PDGains, simulate_glideslope

from conftest import PROBLEMS

# Zanetti & Clark, "Guidance laws comparison" (rpoplan.reference): total Δv and ∫uᵀu per law,
# and the unit of the last printed digit of each.
PAPER = {(case, law): ZANETTI_CLARK[case][law] for case in ZANETTI_CLARK for law in ("rpop", "optimal")}
PRECISION = {(case, law): ZANETTI_CLARK[case]["precision"][law] for case, law in PAPER}
FILES = {case: v["file"] for case, v in ZANETTI_CLARK.items()}


@pytest.fixture(scope="module")
def scenarios():
    return {k: load_scenario(PROBLEMS / f) for k, f in FILES.items()}


@pytest.fixture(scope="module")
def runs(scenarios):
    return {(k, law): simulate_glideslope(scenarios[k], law=law) for k in FILES for law in ("rpop", "optimal")}


@pytest.mark.parametrize("case", list(PAPER))
def test_reproduces_the_papers_dv(runs, case):
    res = runs[case]
    dv, u2 = PAPER[case]
    # Δv within the 0.25 % documented in docs/verification.md (measured −0.06 … −0.245 %).
    assert res.total_dv == pytest.approx(dv, rel=2.5e-3)
    # ∫uᵀu at the paper's printed precision: half a unit in its last printed digit.
    assert res.integrated_u2 == pytest.approx(u2, abs=printed_tolerance(PRECISION[case][1]))


@pytest.mark.parametrize("case", list(PAPER))
def test_meets_the_boundary_conditions(runs, case):
    res = runs[case]
    prob = res.problem
    # Docking-port range and rate at the end: mm and 0.01 mm/s in two-body motion (guidance is CW-based).
    assert res.final_range == pytest.approx(prob.rf, abs=1e-3)
    assert res.final_range_rate == pytest.approx(prob.rdotf, abs=1e-5)
    # It stays on the line of approach: transversal offset under 0.5 mm all along (the optimal
    # law's zero-order hold leaves ~0.1 mm on the R-bar, see PDGains).
    th = prob.theta
    e_t = np.array([-math.sin(th), math.cos(th)])
    assert np.max(np.abs(res.states[:, [0, 2]] @ e_t)) < 5e-4
    # The paper's 3000 s and 1791 s, at their printed precision (1 s).
    paper = ZANETTI_CLARK[case[0]]
    assert res.duration == pytest.approx(paper["duration"], abs=printed_tolerance(paper["precision"]["duration"]))
    assert res.controls.shape == (len(res.times) - 1, 3)


def test_rpop_in_two_body_matches_the_cw_budget(scenarios, runs):
    from rpoplan.glideslope import rpop_impulsive_budget

    for k in FILES:
        cw = rpop_impulsive_budget(scenarios[k].extensions["glideslope"])
        # At 300 ft / 250 m from the target CW is accurate to ~r/R ≈ 1e-5.
        assert runs[(k, "rpop")].total_dv == pytest.approx(cw.total_dv, rel=1e-4)


def test_guidance_interval_longer_than_the_horizon_is_an_error(scenarios):
    with pytest.raises(ScenarioError, match="longer than the transfer time") as ei:
        simulate_glideslope(scenarios["rbar"], law="optimal", interval=2000.0)
    assert ei.value.field == "interval"
    with pytest.raises(ScenarioError, match="> 0"):
        simulate_glideslope(scenarios["vbar"], interval=0.0)
    with pytest.raises(ScenarioError, match="law"):
        simulate_glideslope(scenarios["vbar"], law="pid")
    with pytest.raises(ScenarioError, match="glideslope"):
        simulate_glideslope(load_scenario(PROBLEMS / "dannemiller-numerical-example.toml"))
    with pytest.raises(ScenarioError, match="gain"):
        PDGains(kp=-1.0)


def test_progress_bar_and_coarser_guidance(scenarios, capsys):
    # A callable receives (simulated seconds done, total); a bar (True) draws only on a terminal.
    calls = []
    res = simulate_glideslope(scenarios["vbar"], law="optimal", interval=10.0, progress=lambda d, n: calls.append((d, n)))
    assert calls and calls[-1] == (3000, 3000) and all(a[0] <= b[0] for a, b in zip(calls, calls[1:]))
    simulate_glideslope(scenarios["vbar"], law="optimal", interval=10.0, progress=True)
    assert capsys.readouterr().err == ""  # not a terminal here
    assert len(res.times) == 301
    # Zero-order hold over 10 s instead of 1 s changes the optimal Δv by well under 1 % (of the paper's).
    assert res.total_dv == pytest.approx(ZANETTI_CLARK["vbar"]["optimal"][0], rel=0.01)
