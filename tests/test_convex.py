"""Convex targeting (rpoplan.convex): square cross-check, over-actuated fuel, solvers, DPP re-solve.

Reference values are never typed in: every expectation is an exact solve
(Dannemiller eq. 8), another back-end, or an independent propagation.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import rpoplan
from rpoplan import NotSquareError, ScenarioError, SolverError, SolverNotFound, UncontrollableError
from rpoplan.scenario import Scenario
from rpoplan.convex import AccuracyWarning, build_model, installed_solvers, solve_convex

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"
NUMERICAL = PROBLEMS / "dannemiller-numerical-example.toml"
OVER = PROBLEMS / "dannemiller-overactuated.toml"

#: The issue's acceptance tolerance: 1e-6 relative.
REL = 1e-6


def _rel(a, b) -> float:
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(np.linalg.norm(b), 1e-300))


def _square_problems():
    out = []
    for p in sorted(PROBLEMS.glob("*.toml")):
        sc = rpoplan.load_scenario(p)
        if "grid" in sc.extensions or not sc.constraints:
            continue
        if rpoplan.assemble(sc).is_square:
            out.append(p)
    return out


def _assert_constraints_met(plan, rel=REL):
    """|A s0 + B dv − s_c|_i ≤ rel · (‖B_i‖ ‖dv‖ + |rhs_i|), and the same for the propagated check."""
    sy = plan.system
    scale = np.linalg.norm(sy.B, axis=1) * np.linalg.norm(plan.components) + np.abs(sy.rhs())
    assert np.all(np.abs(sy.residual(plan.components)) <= rel * scale)
    for c, sc_i, row in zip(plan.constraints, scale, sy.B):
        # make_plan propagates burn by burn (eq. 1): an independent check of the assembly.
        # Elevation residuals are angles (rad or deg): compare them with the angle itself.
        unit_scale = max(abs(c.target), 1.0) if c.label.startswith("elevation") else sc_i
        assert abs(c.residual) <= rel * unit_scale, c


# --------------------------------------------------------------------------- square: cvxpy == exact
def test_square_problems_found():
    names = {p.name for p in _square_problems()}
    assert "dannemiller-numerical-example.toml" in names
    assert len(names) >= 3


@pytest.mark.parametrize("path", _square_problems(), ids=lambda p: p.stem)
@pytest.mark.parametrize("polish", [False, True])
def test_square_cvxpy_equals_exact(path, polish):
    exact = rpoplan.solve_exact(rpoplan.load_scenario(path))
    plan = solve_convex(path, method="min-energy", polish=polish)
    assert plan.status == "optimal" and plan.solver == "CLARABEL"
    assert _rel(plan.components, exact.components) <= REL
    _assert_constraints_met(plan)


@pytest.mark.parametrize("method", ["min-fuel", "min-fuel-l1", "min-energy"])
def test_square_every_objective_recovers_exact(method):
    # A square controllable system has one feasible point, whatever the objective.
    exact = rpoplan.solve_exact(rpoplan.load_scenario(NUMERICAL))
    plan = solve_convex(NUMERICAL, method=method, polish=False)
    assert _rel(plan.components, exact.components) <= REL


@pytest.mark.parametrize("solver", [s for s in ("ECOS", "SCS", "OSQP") if s in installed_solvers()])
def test_square_other_solvers_recover_exact(solver):
    exact = rpoplan.solve_exact(rpoplan.load_scenario(NUMERICAL))
    plan = solve_convex(NUMERICAL, method="min-energy", solver=solver.lower())
    assert plan.solver == solver
    assert _rel(plan.components, exact.components) <= REL


_KEYS = ("x", "y", "z", "xdot", "ydot", "zdot", "zddot", "elevation_deg")


def _phys(lo, hi):
    """Floats in [lo, hi] that are 0 or at least 1e-6 of the range (no subnormal targets)."""
    tiny = 1e-6 * max(abs(lo), abs(hi))
    return st.floats(lo, hi).map(lambda v: 0.0 if abs(v) < tiny else v)


_SCALE = {"x": 1.0, "y": 1.0, "z": 1.0, "xdot": 1e-3, "ydot": 1e-3, "zdot": 1e-3, "zddot": 1e-6}


@st.composite
def _scenarios(draw):
    """Random square scenarios in the spirit of the paper's examples (m, 90-min orbit)."""
    nb = draw(st.integers(2, 4))
    gaps = draw(st.lists(st.floats(300.0, 3000.0), min_size=nb - 1, max_size=nb - 1))
    comps = [draw(st.lists(st.sampled_from("xyz"), min_size=1, max_size=3, unique=True)) for _ in range(nb)]
    m = sum(len(c) for c in comps)
    times = np.cumsum([0.0] + gaps)
    burns = [{"name": f"B{k}", "time": float(t), "components": sorted(c)} for k, (t, c) in enumerate(zip(times, comps))]
    # Constraints at burn times after the first, spread so the system can be controllable.
    cons, used = [], set()
    for _ in range(m):
        k = draw(st.integers(1, nb - 1))
        key = draw(st.sampled_from(_KEYS))
        if (k, key) in used:
            continue
        used.add((k, key))
        val = draw(_phys(-20.0, 20.0)) if key == "elevation_deg" else draw(_phys(-2000.0, 2000.0)) * _SCALE[key]
        cons.append({"at": f"B{k}", key: float(val)})
    assume(len(cons) == m)
    s0 = draw(st.lists(_phys(-5000.0, 5000.0), min_size=3, max_size=3)) + draw(
        st.lists(_phys(-5.0, 5.0), min_size=3, max_size=3)
    )
    return {
        "name": "random",
        "length_unit": "m",
        "target": {"period": 5400.0},
        "initial": {"time": 0.0, "state": s0},
        "burn": burns,
        "constraint": cons,
    }


@settings(max_examples=int(__import__('os').environ.get('RPOPLAN_HYPOTHESIS_EXAMPLES', 25)), deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(_scenarios())
@pytest.mark.filterwarnings("ignore::rpoplan.LinearityWarning")
def test_random_square_scenarios_cvxpy_equals_exact(data):
    sc = Scenario.from_dict(data)
    try:
        exact = rpoplan.solve_exact(sc, max_condition=1e6)
    except (UncontrollableError, NotSquareError, rpoplan.PlanCheckError):
        assume(False)
    plan = solve_convex(sc, method="min-energy", polish=False)
    assert _rel(plan.components, exact.components) <= REL


# --------------------------------------------------------------------------- over-actuated
def test_overactuated_beats_exact_and_meets_constraints():
    exact = rpoplan.solve_exact(rpoplan.load_scenario(NUMERICAL))
    plan = solve_convex(OVER, method="min-fuel")
    assert plan.system.shape == (10, 15)
    assert plan.objective == pytest.approx(plan.total_dv, rel=1e-9)
    # The exact plan is feasible for the over-actuated problem, so it bounds the optimum;
    # the issue quotes 54.17 ft/s (the paper's rounded magnitudes), the exact plan is 54.19.
    assert plan.objective <= exact.total_dv
    assert plan.objective <= 54.17
    _assert_constraints_met(plan)
    assert plan.info["residual"] <= REL and not plan.info["inaccurate"]


def test_overactuated_objectives_bound_the_exact_plan():
    exact = rpoplan.solve_exact(rpoplan.load_scenario(NUMERICAL))
    vec = exact.system.dv_vectors(exact.components)
    l1 = solve_convex(OVER, method="min-fuel-l1")
    en = solve_convex(OVER, method="min-energy")
    assert l1.objective <= np.abs(vec).sum()
    assert l1.objective == pytest.approx(np.abs(l1.components).sum(), rel=1e-9)
    assert en.objective <= (vec**2).sum()
    # min-energy has the closed form dv = B⁺ rhs (minimum-norm solution).
    ln = np.linalg.lstsq(en.system.B, en.system.rhs(), rcond=None)[0]
    assert _rel(en.components, ln) <= REL
    # min-energy on an over-actuated system: checked against the closed-form minimum-norm plan.
    assert _rel(solve_convex(OVER, method="min-energy").components, ln) <= REL
    # Each objective is minimal for its own measure.
    fuel = solve_convex(OVER, method="min-fuel")
    assert fuel.total_dv <= l1.total_dv + 1e-9 and fuel.total_dv <= en.total_dv + 1e-9
    for p in (l1, en):
        _assert_constraints_met(p)


@pytest.mark.parametrize("solver,rtol", [("ECOS", 1e-6), ("SCS", 1e-3)])
def test_overactuated_solvers_agree(solver, rtol):
    ref = solve_convex(OVER, method="min-fuel")
    other = solve_convex(OVER, method="min-fuel", solver=solver)
    assert other.objective == pytest.approx(ref.objective, rel=rtol)
    _assert_constraints_met(other)


def test_osqp_min_energy_agrees_with_clarabel():
    ref = solve_convex(OVER, method="min-energy")
    q = solve_convex(OVER, method="min-energy", solver="OSQP")
    assert q.objective == pytest.approx(ref.objective, rel=1e-6)


def test_under_actuated_is_a_clear_error():
    data = tomllib.loads(NUMERICAL.read_text())
    data["burn"][-1]["components"] = ["x", "y"]  # 9 components, 10 constraints
    with pytest.raises(ScenarioError, match=r"under-actuated: 10 constraint\(s\) but only 9"):
        solve_convex(Scenario.from_dict(data), method="min-fuel")


def test_dependent_constraints_are_uncontrollable():
    data = tomllib.loads(OVER.read_text())
    data["constraint"].append({"at": "TPF", "zddot": 0.0})  # implied by z = xdot = 0 at TPF
    with pytest.raises(UncontrollableError):
        solve_convex(Scenario.from_dict(data), method="min-fuel")


# --------------------------------------------------------------------------- solvers and statuses
def test_unknown_solver_lists_installed():
    with pytest.raises(SolverNotFound) as ei:
        solve_convex(OVER, solver="GUROBBI")
    msg = str(ei.value)
    assert "GUROBBI" in msg
    for s in installed_solvers():
        assert s in msg


def test_osqp_refuses_cones():
    with pytest.raises(SolverError, match="quadratic programs only"):
        solve_convex(OVER, method="min-fuel", solver="osqp")


def test_optimal_inaccurate_warns_and_flags():
    model = build_model(OVER, "min-fuel")
    with pytest.warns(AccuracyWarning, match="optimal_inaccurate"):
        plan = model.solve("SCS", solver_options={"max_iters": 20})
    assert plan.status == "optimal_inaccurate"
    assert plan.info["inaccurate"] is True
    assert plan.to_dict()["inaccurate"] is True


def test_iteration_limit_raises_with_status():
    model = build_model(OVER, "min-fuel")
    with pytest.raises(SolverError) as ei:
        model.solve("CLARABEL", solver_options={"max_iter": 2})
    assert ei.value.status == "user_limit" and ei.value.solver == "CLARABEL"
    assert "max_iter" in str(ei.value)


def test_unpolished_residual_above_tolerance_warns():
    model = build_model(OVER, "min-energy")
    with pytest.warns(AccuracyWarning, match="met only to"):
        plan = model.solve("SCS", polish=False, tol=1e-12)
    assert plan.info["inaccurate"] is True


# --------------------------------------------------------------------------- DPP re-solve and extensions
def test_resolve_new_initial_state_matches_fresh_solve_without_recompiling():
    model = build_model(OVER, "min-fuel")
    model.solve()
    compiled = model.problem._cache.param_prog
    assert model.problem.is_dcp(dpp=True)
    s0 = np.array(model.system.scenario.s0) + np.array([20_000.0, -500.0, 3000.0, 1.0, 0.2, -0.5])
    again = model.resolve(s0=s0)
    assert model.problem._cache.param_prog is compiled  # the parameter tensor was reused
    fresh = solve_convex(model.system.scenario.with_initial_state(s0), method="min-fuel")
    assert again.objective == pytest.approx(fresh.objective, rel=1e-7)
    # Σ‖Δv_k‖ is not strictly convex: at a duality gap of ~1e-8 the burns are
    # determined only to ~√1e-8 along its flat directions, hence the looser dv check.
    assert _rel(again.components, fresh.components) <= 1e-3
    assert np.allclose(again.scenario.s0, s0)
    _assert_constraints_met(again)


def test_resolve_new_constraint_values():
    model = build_model(OVER, "min-fuel")
    s_c = np.array(model.system.s_c)
    i = model.system.row_labels.index("z@NSR")
    s_c[i] = 8000.0
    plan = model.resolve(s_c=s_c)
    assert {c.label: c.achieved for c in plan.constraints}["z@NSR"] == pytest.approx(8000.0, rel=1e-9)
    with pytest.raises(ScenarioError, match="elevation"):
        bad = s_c.copy()
        bad[model.system.row_labels.index("elevation@TPI")] = 0.1
        model.resolve(s_c=bad)


def test_extension_cap_on_a_burn():
    import cvxpy as cp

    base = solve_convex(OVER, method="min-fuel")
    model = base.info["model"]
    assert set(model.parameters) == {"s0", "s_c"} and "dv" in model.variables
    nc = base.burns[0].magnitude
    capped = model.extended(constraints=[cp.norm(model.burn_dv("NC")) <= 0.95 * nc]).solve()
    assert capped.burns[0].magnitude <= 0.95 * nc * (1 + 1e-6)
    assert capped.objective >= base.objective - 1e-9
    _assert_constraints_met(capped)
    assert "primer_max" not in capped.info  # the user's problem has its own optimality conditions


def test_position_expression_matches_propagation():
    plan = solve_convex(OVER, method="min-fuel")
    model = plan.info["model"]
    t = 18000.0
    r = model.position(t).value
    assert np.allclose(r, plan.trajectory(times=[t]).states[0, :3], rtol=1e-9, atol=1e-6)


# --------------------------------------------------------------------------- CLI and import hygiene
@pytest.mark.parametrize("method", ["min-fuel", "min-fuel-l1", "min-energy"])
def test_cli_json_schema(method, capsys):
    from rpoplan.cli import main

    assert main(["solve", str(OVER), "--method", method, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    for k in ("name", "method", "burns", "total_dv", "constraints", "objective", "solver", "status"):
        assert k in d
    assert d["method"] == method and d["solver"] == "CLARABEL" and d["status"] == "optimal"


def test_cli_grid_reports_primer_and_solver_choice(capsys):
    from rpoplan.cli import main

    assert main(["solve", str(PROBLEMS / "dannemiller-grid.toml"), "--method", "min-fuel", "--solver", "ecos", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["solver"] == "ECOS" and d["primer_max"] >= 1.0 - 1e-4 and d["lawden_ok"] is True


def test_cli_unknown_solver_exit_code(capsys):
    from rpoplan.cli import main

    assert main(["solve", str(OVER), "--method", "min-fuel", "--solver", "nope"]) == 2
    assert "installed" in capsys.readouterr().err


def test_import_rpoplan_and_parsing_grid_files_stay_free_of_cvxpy():
    code = (
        "import sys, rpoplan; rpoplan.load_scenario(sys.argv[1]); rpoplan.solve(sys.argv[2]);"
        "print('cvxpy' in sys.modules)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, str(PROBLEMS / "dannemiller-overactuated-bounded.toml"), str(NUMERICAL)],
        capture_output=True, text=True, check=True,
    )
    assert out.stdout.strip() == "False"


# ------------------------------------------------------------- inequalities checked on the plan
BOUNDED_FILE = Path(__file__).resolve().parents[1] / "problems" / "dannemiller-overactuated-bounded.toml"


def test_inequalities_are_checked_on_the_propagated_plan():
    # Clarabel meets every cap, bound and path constraint to its tolerance, in scenario units.
    import math

    plan = solve_convex(rpoplan.load_scenario(BOUNDED_FILE), "min-fuel")
    viol = plan.info["inequality_violation"]
    assert "max_dv" in viol and "bounds" in viol
    checks = {c.kind: c for c in plan.info["path"]}
    assert set(checks) == {"cone", "keep_out", "box"}
    for c in checks.values():  # on the continuous trajectory, proven (measured ≤ 6e-7 of the scale)
        assert c.worst <= 1e-6 * c.scale and c.proven, (c.label, c.worst, c.scale)
    path = plan.scenario.extensions["path"]
    cone = next(p for p in path if p.kind == "cone")
    t = np.linspace(*cone.interval, 20001)  # dense, independent of the check's own sampling and formula
    r = plan.trajectory(times=t).states[:, :3]
    off_axis = np.degrees(np.arccos(r @ cone.axis / np.linalg.norm(r, axis=1)))
    assert off_axis.max() <= math.degrees(cone.half_angle) + 1e-5
    # Caps and bounds: met to 1e-7 of the cap (4.4 ft/s) and of the bound's speed scale.
    for label, v in viol.items():
        assert v <= 1e-7 * 4.4, (label, v)  # ft/s


@pytest.mark.skipif("SCS" not in installed_solvers(), reason="SCS not installed")
def test_a_back_end_point_outside_the_cone_is_an_error_not_a_plan():
    # SCS at its default tolerances returns "optimal" for a point 24 ft outside the approach cone.
    with pytest.raises(SolverError, match=r"SCS returned 'optimal' but its plan breaks path .*cone"):
        solve_convex(rpoplan.load_scenario(BOUNDED_FILE), "min-fuel", solver="SCS")


def test_the_cvxpy_method_name_is_retired_with_a_pointer():
    # 'cvxpy' was a library's name for the min-energy objective: the error says what to use instead.
    for call in (lambda: rpoplan.solve(OVER, method="cvxpy"), lambda: build_model(OVER, "cvxpy")):
        with pytest.raises(ScenarioError, match="retired: it is 'min-energy'") as ei:
            call()
        assert ei.value.field == "method"


def test_a_plan_draws_itself(tmp_path):
    plan = rpoplan.solve_exact(rpoplan.load_scenario(NUMERICAL))
    fig = plan.plot(tmp_path / "p.png")
    assert (tmp_path / "p.png").stat().st_size > 0 and fig.axes
