"""Trajectory safety: closest approach, keep-out ellipsoids, passive abort safety, e/i-vector separation.

The closest approach is checked against brute-force dense evaluation of the
plan's own trajectory (10⁶ samples, independent of the root finding and the
bisection).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rpoplan
from rpoplan import Scenario

from conftest import PROBLEMS


@st.composite
def random_plans(draw):
    """Random exact plans: 2–3 three-axis burns to a random final point (not the target: a range minimum
    inside the horizon) on a circular (CW) or eccentric (YA) target."""
    e = draw(st.sampled_from([0.0, 0.0, 0.05, 0.3]))
    T = 5400.0 if e == 0.0 else 14_000.0  # an eccentric orbit's perigee above the Earth
    n = draw(st.integers(2, 3))
    gaps = draw(st.lists(st.floats(0.1 * T, 1.2 * T), min_size=n - 1, max_size=n - 1))
    times = list(np.cumsum([0.0] + gaps))
    s0 = [draw(st.floats(-5000, 5000)) for _ in range(3)] + [draw(st.floats(-2, 2)) for _ in range(3)]
    burns = [{"name": f"B{k}", "time": t, "components": ["x", "y", "z"]} for k, t in enumerate(times)]
    end = [draw(st.floats(-3000, 3000)) for _ in range(3)]
    cons = [{"at": f"B{n - 1}", "x": end[0], "y": end[1], "z": end[2], "xdot": 0.0, "ydot": 0.0, "zdot": 0.0}]
    if n == 3:
        cons.append({"at": "B1", "x": draw(st.floats(-2000, 2000)), "y": 0.0, "z": draw(st.floats(-2000, 2000))})
    target = {"period": T} if e == 0.0 else {"period": T, "eccentricity": e}
    return {"name": "random", "length_unit": "m", "target": target, "initial": {"time": 0.0, "state": s0},
            "burn": burns, "constraint": cons}


def _dense_range(plan, t_end, n=1_000_001):
    # Every burn epoch too: the range has a kink there (its rate jumps), where sampling errs to first order.
    t = np.unique(np.concatenate([np.linspace(plan.scenario.t0, t_end, n), plan.times]))
    S = plan.trajectory(times=t).states
    rho = np.linalg.norm(S[:, :3], axis=1)
    # The brute force's own error: ρ² sampled h apart misses its minimum by at most max (ρ²)'' h²/8 · 2,
    # (ρ²)'' = 2(‖ṙ‖² + r·r̈) (r̈ from the model at each sample).
    acc = np.einsum("kij,kj->ki", plan.scenario.model.accel_rows(t), S)
    curv = 2.0 * float(np.max(np.einsum("ij,ij->i", S[:, 3:], S[:, 3:]) + np.einsum("ij,ij->i", S[:, :3], acc)))
    slack = max(curv, 0.0) * float(np.diff(t).max()) ** 2 / 8
    return rho, t, slack


@given(random_plans())
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@pytest.mark.filterwarnings("ignore::rpoplan.LinearityWarning", "ignore::rpoplan.IllConditionedWarning")
def test_closest_approach_equals_a_dense_brute_force_evaluation(d):
    try:
        plan = rpoplan.solve_exact(Scenario.from_dict(d))
    except (rpoplan.UncontrollableError, rpoplan.PlanCheckError):
        return
    ca = plan.closest_approach
    rho, t, slack = _dense_range(plan, plan.burns[-1].time)
    h = float(np.diff(t).max())
    eps = 1e-12 * rho.max()  # roundoff of the trajectory itself
    assert ca.proven

    def agrees(found, inside):
        dense = float(rho[inside].min())
        # Never above the brute force (the root is the true minimum; 1e-9 relative), and the brute force
        # never above it by more than its own sampling error.
        return found <= dense * (1 + 1e-9) + eps and dense**2 <= found**2 * (1 + 2e-9) + slack + eps**2

    assert agrees(ca.range, slice(None)), (ca.range, rho.min(), slack)
    at = float(np.linalg.norm(plan.trajectory(times=[ca.time]).states[0, :3]))
    assert abs(at - ca.range) <= eps  # the range is the trajectory's at the reported epoch
    # The epoch to the sample spacing, unless the brute force's minimum is as low (to its error) elsewhere.
    k = int(np.argmin(rho))
    if abs(ca.time - t[k]) > h:
        assert rho[np.abs(t - ca.time) <= h].min() ** 2 <= rho[k] ** 2 * (1 + 2e-9) + slack + eps**2
    assert ca.bound <= rho.min() * (1 + 1e-9) + eps  # the proven lower bound is one
    for arc in ca.arcs:
        assert agrees(arc.range, (t >= arc.start) & (t <= arc.end)), arc
        assert arc.bound <= arc.range


def test_closest_approach_is_in_every_plan_output():
    plan = rpoplan.solve(PROBLEMS / "dannemiller-simple-two-burn.toml")
    d = plan.to_dict()
    assert d["closest_approach"]["range"] == pytest.approx(plan.closest_approach.range)
    assert "closest approach" in plan.summary()
