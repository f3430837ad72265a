"""Iterative targeting in the two-body model with the MM_CW_TGT system as corrector."""

from __future__ import annotations

import numpy as np
import pytest

from rpoplan import ConvergenceError, Scenario, ScenarioError, load_scenario, solve_exact
from rpoplan.verify import iterate, row_tolerances, verify

from conftest import PROBLEMS
from test_verify_truth import FT, _reference_misses


@pytest.fixture(scope="module")
def numex():
    sc = load_scenario(PROBLEMS / "dannemiller-numerical-example.toml")
    return sc, solve_exact(sc)


@pytest.fixture(scope="module")
def iterated(numex):
    return iterate(numex[1])


def test_papers_plan_converges_in_a_handful_of_iterations(numex, iterated):
    sc, plan = numex
    res = iterated
    assert res.converged and 1 <= res.iterations <= 6
    assert len(res.residual_history) == res.iterations + 1 == len(res.scaled_history)
    # Iteration 0 is the CW plan's own residual in the truth model.
    assert np.allclose(res.residual_history[0], res.cw.residuals)
    # The chord iteration contracts: every correction reduces the scaled residual ≥ 10×.
    h = res.scaled_history
    assert all(b < a / 10 for a, b in zip(h, h[1:]))
    # Every constraint met to tolerance (1e-3 ft, ft/s; 1e-3·ω ft/s²; elevation row 1e-3 ft).
    tols = row_tolerances(sc, 1e-3)
    assert np.all(np.abs(res.corrected.residuals) <= tols)
    assert res.cw.plan is plan and res.corrected_plan.method == "two-body-iterated"


def test_corrected_plan_checked_by_independent_propagation(numex, iterated):
    sc, _ = numex
    ref = _reference_misses(sc, iterated.corrected.burns)
    # Kepler/f-g pipeline (shares no code): positions 1e-3 ft plus its 1e-4 ft agreement margin;
    # the elevation miss scaled by the TPI range (~2.3e4 ft) to a length.
    labels = [c.label for c in sc.constraints]
    for lab, r, m in zip(labels, ref, iterated.corrected.misses):
        if m.unit == "rad":
            assert abs(r) * 2.3e4 <= 1.1e-3, lab
        elif m.unit == "ft/s^2":
            assert abs(r) <= 1e-3 * sc.omega + 1e-11, lab
        else:
            assert abs(r) <= 1.1e-3, (lab, r)


def test_fd_jacobian_is_newton_and_finds_the_same_plan(numex, iterated):
    res = iterate(numex[1], jacobian="fd")
    assert res.converged and res.iterations <= 3
    # Same root: the burns agree to the tolerance's effect (1e-3 ft over ~1e4 s ≈ 1e-7 ft/s, plus margin).
    a = np.array([b.dv for b in res.corrected.burns])
    b = np.array([b.dv for b in iterated.corrected.burns])
    assert np.allclose(a, b, atol=1e-5)
    # Newton converges quadratically: the last step gains far more than the chord's ~100×.
    assert res.scaled_history[-1] < 1e-3 * res.scaled_history[-2]


def test_simple_two_burn_example_converges():
    res = iterate(load_scenario(PROBLEMS / "dannemiller-simple-two-burn.toml"), tol=1e-6)
    assert res.converged
    assert np.all(np.abs(res.corrected.residuals) <= 1e-6)


def _near_one_orbit(rev: float) -> Scenario:
    # A two-burn rendezvous from 200 km behind in just under one orbit: CW's B is nearly singular
    # there (a full-orbit transfer cannot change the phase), so its corrections overshoot.
    return Scenario.from_dict({
        "name": "near-singular", "length_unit": "km", "target": {"period": 5400.0},
        "initial": {"time": 0.0, "state": [-200.0, 0.0, 0.0, 0.0, 0.0, 0.0]},
        "burn": [{"name": "A", "time": 0.0, "components": ["x", "z"]},
                 {"name": "B", "after": "A", "revolutions": rev, "components": ["x", "z"]}],
        "constraint": [{"at": "B", "x": 0.0, "z": 0.0, "xdot": 0.0, "zdot": 0.0}],
    })


def test_diverging_corrections_raise_with_history():
    with pytest.raises(ConvergenceError, match="diverged") as ei:
        iterate(_near_one_orbit(0.999))
    h = ei.value.history
    assert len(h) >= 4 and h[-1] > h[-2] > h[-3]


def test_iteration_limit_raises_with_history(numex):
    with pytest.raises(ConvergenceError, match="max_iter = 1") as ei:
        iterate(numex[1], max_iter=1)
    assert len(ei.value.history) == 2 and ei.value.history[1] < ei.value.history[0]


def test_bad_options(numex):
    plan = numex[1]
    with pytest.raises(ScenarioError, match="tol"):
        iterate(plan, tol=0.0)
    with pytest.raises(ScenarioError, match="jacobian"):
        iterate(plan, jacobian="broyden")
    with pytest.raises(ScenarioError, match="max_iter"):
        iterate(plan, max_iter=0)
    # A bool is not a number (it was a tolerance of 1, a finite-difference step of 1); a string is not either.
    for kw, field in ((dict(tol=True), "tol"), (dict(fd_step=True, jacobian="fd"), "fd_step"),
                      (dict(fd_step="1e-3", jacobian="fd"), "fd_step")):
        with pytest.raises(ScenarioError, match="finite number > 0") as ei:
            iterate(plan, **kw)
        assert ei.value.field == field
    with pytest.raises(ScenarioError, match="Plan"):
        verify(42)


def test_truth_acceleration_makes_nsr_truly_coelliptic(numex, iterated):
    from rpoplan.verify import relative_acceleration

    sc = numex[0]
    # With the PVA functional the corrected plan is co-elliptic only to CW accuracy: its true z̈ is ≫ tol·ω.
    res_cw = verify(iterated.corrected_plan, acceleration="truth")
    assert abs(res_cw.misses[2].miss) > 10 * 1e-3 * sc.omega
    res = iterate(numex[1], acceleration="truth")
    assert res.converged and res.iterations <= 6
    m = {x.label: x for x in res.corrected.misses}
    assert abs(m["zddot@NSR"].miss) <= 1e-3 * sc.omega
    # Cross-check the reported value with relative_acceleration on the truth state at NSR+.
    tm = res.corrected.truth
    bt = [b.time for b in sc.burns]
    st = tm.propagate(sc.t0, np.asarray(sc.s0) * FT, [bt[2]], bt[:3], [b.dv * FT for b in res.corrected.burns[:3]])
    assert relative_acceleration(tm.orbit, st.states[0])[2] / FT == pytest.approx(m["zddot@NSR"].achieved, abs=1e-12)
    with pytest.raises(ScenarioError, match="acceleration"):
        verify(numex[1], acceleration="exact")
