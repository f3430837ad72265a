"""Singular and near-singular timings: a right plan or a clear error, never an absurd plan.

The reproducers are the ones that printed burns of 1e12–1e16 m/s with clean
residuals and exit 0 when conditioning was judged on the row-normalised B.
The property test draws timings at and near whole numbers of half
revolutions and near-coincident epochs, and checks every plan it gets with
an independent propagation (the matrix exponential of the CW system, not
rpoplan's closed form).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

import rpoplan
from rpoplan import NotSquareError, PlanCheckError, Scenario, UncontrollableError
from rpoplan._units import LENGTH_UNITS


T = 5430.0
W = 2 * math.pi / T


def _two_burn(t2, *, t1=0.0, comps=("x", "y", "z"), keys=("x", "y", "z", "xdot", "ydot", "zdot"),
              s0=(1000.0, 100.0, 50.0, 0.0, 0.0, 0.0)):
    return {
        "name": "two burns", "length_unit": "m", "target": {"period": T},
        "initial": {"time": 0.0, "state": list(s0)},
        "burn": [{"name": "B1", "time": t1, "components": list(comps)},
                 {"name": "B2", "time": t2, "components": list(comps)}],
        "constraint": [{"at": "B2", **{k: 0.0 for k in keys}}],
    }


def test_one_revolution_is_singular_and_names_the_groups():
    with pytest.raises(UncontrollableError) as ei:
        rpoplan.solve_exact(Scenario.from_dict(_two_burn(T)))
    err = ei.value
    assert err.condition_number > 1e15
    flat = {lab for g in err.conflicting_constraints for lab in g}
    assert flat == {"y@B2", "z@B2"}
    assert "1 revolution" in str(err) and "cannot change" in str(err)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_y_constraint_a_whole_number_of_half_revolutions_after_a_y_burn(n):
    # y(t) = cos ωτ y0 + sin ωτ/ω ẏ0: at ωτ = nπ the burn cannot move y (−3.6e14 m/s was printed, cond 1.0).
    d = {
        "name": "y only", "length_unit": "m", "target": {"period": T},
        "initial": {"time": 0.0, "state": [0.0, 100.0, 0.0, 0.0, 0.0, 0.0]},
        "burn": [{"name": "B", "time": 0.0, "components": ["y"]}],
        "constraint": [{"time": n * T / 2, "y": 0.0}],
    }
    with pytest.raises(UncontrollableError) as ei:
        rpoplan.solve_exact(Scenario.from_dict(d))
    assert f"{n / 2:g} revolution" in str(ei.value)
    # Off the singular timing the same plan is fine and has the textbook burn ẏ = −ω y0 cot ωτ.
    d["constraint"][0]["time"] = (n + 0.5) * T / 2
    plan = rpoplan.solve_exact(Scenario.from_dict(d))
    a = W * (n + 0.5) * T / 2
    assert plan.components[0] == pytest.approx(-W * 100.0 * math.cos(a) / math.sin(a), abs=1e-12)


def test_half_revolution_full_state_transfer_is_singular():
    with pytest.raises(UncontrollableError) as ei:
        rpoplan.solve_exact(Scenario.from_dict(_two_burn(T / 2)))
    assert {"y@B2"} <= {lab for g in ei.value.conflicting_constraints for lab in g}


def test_coincident_burns_are_singular():
    with pytest.raises(UncontrollableError) as ei:
        rpoplan.solve_exact(Scenario.from_dict(_two_burn(1e-9)))
    assert ei.value.condition_number > 1e10
    assert "apart" in str(ei.value)


def test_position_constraint_at_the_burns_own_epoch():
    # The position at a burn's epoch does not depend on that burn.
    d = {
        "name": "own epoch", "length_unit": "m", "target": {"period": T},
        "initial": {"time": 0.0, "state": [1000.0, 0.0, 0.0, 0.0, 0.0, 0.0]},
        "burn": [{"name": "B", "time": 100.0, "components": ["x"]}],
        "constraint": [{"at": "B", "x": 0.0}],
    }
    with pytest.raises(UncontrollableError) as ei:
        rpoplan.solve_exact(Scenario.from_dict(d))
    assert ei.value.idle_components == ["B.x"] or ["x@B"] in ei.value.conflicting_constraints


def test_numerical_example_with_a_half_revolution_tpf_is_singular(numex):
    # 3e16 ft/s was printed with exit 0.
    tpf = next(b for b in numex["burn"] if b["name"] == "TPF")
    tpf["degrees"] = 180.0
    with pytest.raises(UncontrollableError) as ei:
        rpoplan.solve_exact(Scenario.from_dict(numex))
    assert "y@TPF" in {lab for g in ei.value.conflicting_constraints for lab in g}


def test_near_singular_timing_is_a_clear_error_with_the_physical_condition_number():
    # T(1 + 1e-9): 4e7 m/s, reported with a (row-normalised) condition number of 2.4.
    with pytest.warns(rpoplan.IllConditionedWarning), pytest.raises(PlanCheckError) as ei:
        rpoplan.solve_exact(Scenario.from_dict(_two_burn(T * (1 + 1e-9))))
    msg = str(ei.value)
    assert "physical condition number 4.2" in msg and "not a usable plan" in msg
    # T(1 + 1e-6): solvable only with a warning, then outside the linear model.
    with pytest.warns(rpoplan.IllConditionedWarning, match="physical condition number"):
        with pytest.raises(PlanCheckError):
            rpoplan.solve_exact(Scenario.from_dict(_two_burn(T * (1 + 1e-6))))


def test_every_method_uses_the_same_diagnosis():
    sc = Scenario.from_dict(_two_burn(T))
    with pytest.raises(UncontrollableError):
        rpoplan.precompute_gains(sc)
    with pytest.raises(UncontrollableError):  # not an "infeasible" blaming the targeting constraints
        rpoplan.solve(sc, method="min-fuel")
    from rpoplan import verify

    with pytest.raises(UncontrollableError):
        verify.iterate(sc)
    from rpoplan.sweep import Dispersion, sweep

    with pytest.raises(UncontrollableError):
        sweep(sc, Dispersion.from_sigma([1, 1, 1, 0, 0, 0]), samples=1000)


def test_cli_reports_one_line_and_exit_2(tmp_path, capsys):
    from rpoplan.cli import main

    f = tmp_path / "onerev.toml"
    f.write_text("""name = "one rev"
length_unit = "m"
[target]
period = 5430.0
[initial]
state = [1000.0, 100.0, 50.0, 0.0, 0.0, 0.0]
[[burn]]
name = "B1"
time = 0.0
components = ["x", "y", "z"]
[[burn]]
name = "B2"
time = 5430.0
components = ["x", "y", "z"]
[[constraint]]
at = "B2"
x = 0.0
y = 0.0
z = 0.0
xdot = 0.0
ydot = 0.0
zdot = 0.0
""")
    for argv in (["solve", str(f)], ["solve", str(f), "--method", "min-fuel"], ["verify", str(f), "--iterate"]):
        assert main(argv) == 2
        out, err = capsys.readouterr()
        assert out == "" and err.count("\n") == 1 and str(f) in err and "y@B2" in err, (argv, err)


# ----------------------------------------------------------------------- property test
def _F(w):
    F = np.zeros((6, 6))
    F[0:3, 3:6] = np.eye(3)
    F[3, 5] = 2 * w
    F[4, 1] = -w * w
    F[5, 2] = 3 * w * w
    F[5, 3] = -2 * w
    return F


def _independent_states(sc, dv_vectors, times):
    """s(t) by the matrix exponential of the CW system (Dannemiller eq. 1), and the termwise scale."""
    F = _F(sc.omega)
    out, scale = [], []
    for t in times:
        P0 = expm(F * (t - sc.t0))
        s = P0 @ sc.s0
        sabs = np.abs(P0) @ np.abs(sc.s0)
        for b, v in zip(sc.burns, dv_vectors):
            if b.time <= t:
                P = expm(F * (t - b.time))[:, 3:]
                s = s + P @ v
                sabs = sabs + np.abs(P) @ np.abs(v)
        out.append(s)
        scale.append(sabs)
    return np.array(out), np.array(scale)


def _independent_condition(sc):
    """Physical condition number from expm-built B (rows nondimensionalised with ω, columns × ω)."""
    F = _F(sc.omega)
    cols = []
    for b in sc.burns:
        for a in b.components:
            col = []
            for c in sc.constraints:
                tau = c.time - b.time
                e = expm(F * tau)[:, 3 + a] if tau >= 0 else np.zeros(6)
                k = 2 if c.key.endswith("ddot") else (1 if c.key.endswith("dot") else 0)
                col.append(float(c.row @ e) * sc.omega ** (1 - k))
            cols.append(col)
    B = np.array(cols).T
    s = np.linalg.svd(B, compute_uv=False)
    return math.inf if s[-1] == 0 else max(s[0], 1.0) / s[-1]


KEYS = ["x", "y", "z", "xdot", "ydot", "zdot", "xddot", "yddot", "zddot", "elevation"]
_DELTAS = [0.0, 1e-15, -1e-12, 1e-9, -1e-9, 1e-6, -1e-6, 1e-3, 0.05]


@st.composite
def timing_scenarios(draw):
    """Square scenarios whose gaps are often whole numbers of half revolutions (± tiny) or near zero."""
    n_burns = draw(st.integers(1, 4))
    burns, t = [], 0.0
    for k in range(n_burns):
        comps = draw(st.lists(st.sampled_from(["x", "y", "z"]), min_size=1, max_size=3, unique=True))
        burns.append({"name": f"B{k}", "time": t, "components": comps})
        kind = draw(st.sampled_from(["half-revs", "coincident", "free", "free"]))
        if kind == "half-revs":
            t += draw(st.integers(1, 6)) * T / 2 * (1 + draw(st.sampled_from(_DELTAS)))
        elif kind == "coincident":
            t += draw(st.sampled_from([1e-9, 1e-6, 1e-3, 1.0]))
        else:
            t += draw(st.floats(0.05, 2.0)) * T
    m = sum(len(b["components"]) for b in burns)
    slots = [("at", b["name"]) for b in burns] + [("time", t + draw(st.sampled_from([0.0, T / 2, T, 0.3 * T])))]
    cons, used = [], set()
    while len(cons) < m:
        kind, where = draw(st.sampled_from(slots))
        key = draw(st.sampled_from(KEYS))
        if (where, key) in used or (kind == "time" and where < burns[0]["time"]):
            continue
        used.add((where, key))
        value = draw(st.floats(-0.6, 0.6)) if key == "elevation" else draw(st.floats(-1e3, 1e3))
        value *= {2: 1e-6, 1: 1e-3}.get(2 if key.endswith("ddot") else (1 if key.endswith("dot") else 0), 1.0)
        cons.append({kind: where, key: value})
    s0 = draw(st.lists(st.floats(-1e4, 1e4), min_size=3, max_size=3)) + draw(
        st.lists(st.floats(-5.0, 5.0), min_size=3, max_size=3))
    return {"name": "timings", "length_unit": "m", "target": {"period": T},
            "initial": {"time": 0.0, "state": s0}, "burn": burns, "constraint": cons}


@given(timing_scenarios())
@settings(max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@pytest.mark.filterwarnings("ignore::rpoplan.IllConditionedWarning", "ignore::rpoplan.LinearityWarning")
def test_near_singular_timings_give_a_right_plan_or_a_clear_error(d):
    sc = Scenario.from_dict(d)
    try:
        plan = rpoplan.solve_exact(sc)
    except (UncontrollableError, PlanCheckError, NotSquareError) as exc:
        event(type(exc).__name__)
        if isinstance(exc, UncontrollableError):
            # A system the independent diagnosis calls well-conditioned must not be refused.
            assert _independent_condition(sc) > 1e6, str(exc)
        return
    event("plan")
    R = sc.target.radius_m / LENGTH_UNITS[sc.length_unit]
    V = sc.omega * R
    # Never an absurd plan: no burn beyond a quarter of the orbital speed.
    assert max(b.magnitude for b in plan.burns) <= 0.25 * V
    vecs = np.array([b.dv for b in plan.burns])
    states, scale = _independent_states(sc, vecs, [c.time for c in sc.constraints])
    L = max(float(np.abs(sc.s0[:3]).max()), float(np.abs(sc.s0[3:]).max()) / sc.omega, 1.0)
    for c, s, sa in zip(sc.constraints, states, scale):
        k = 2 if c.key.endswith("ddot") else (1 if c.key.endswith("dot") else 0)
        tol = 1e-8 * (np.abs(c.row) @ sa + abs(c.value)) + 1e-9 * L * sc.omega**k
        assert abs(c.row @ s - c.value) <= tol, (c.label, c.row @ s, c.value, tol)
