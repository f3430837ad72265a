"""Active-set re-solve (rpoplan.convex._active_set): equal to a fresh full solve, certified, or not taken.

Every expectation is a fresh full ``solve_convex`` of the same scenario or an
independent evaluation of the dual certificate from the assembled B.
"""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path

import numpy as np
import pytest

import rpoplan
from rpoplan import ScenarioError
from rpoplan.convex import build_model, solve_convex
from rpoplan.convex._active_set import CERT_TOL
from rpoplan.convex._settings import REDUCED_SETTINGS

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"
GRID = PROBLEMS / "dannemiller-grid.toml"
BOUNDED = PROBLEMS / "dannemiller-overactuated-bounded.toml"
OVER = PROBLEMS / "dannemiller-overactuated.toml"
REL = 1e-6

#: Initial-state changes (ft, ft/s): small, moderate, and two that move the burns to other
#: grid times.  (Changes that bring the chaser to the target at TPI are avoided: there the
#: elevation angle of a position ~0 is ill-conditioned for the propagated check.)
PERTURBATIONS = {
    "small": [2000.0, -100.0, 300.0, 0.1, 0.02, -0.05],
    "moderate": [20_000.0, 500.0, 3000.0, 1.0, 0.2, 0.5],
    "large": [-150_000.0, 5000.0, -20_000.0, -8.0, 1.5, 2.0],
    "range": [-200_000.0, 0.0, -30_000.0, 0.0, 0.0, 0.0],
}


@pytest.fixture(scope="module")
def scenario():
    return rpoplan.load_scenario(GRID)


@pytest.fixture(scope="module")
def base(scenario):
    return solve_convex(scenario, method="min-fuel")


def _fresh_model(scenario, method="min-fuel"):
    model = build_model(scenario, method)
    model.solve()
    return model


def _assert_constraints_met(plan, rel=REL):
    sy = plan.system
    scale = np.linalg.norm(sy.B, axis=1) * np.linalg.norm(plan.components) + np.abs(sy.rhs())
    assert np.all(np.abs(sy.residual(plan.components)) <= rel * scale)
    for c, sc_i in zip(plan.constraints, scale):  # propagated check (make_plan)
        unit_scale = max(abs(c.target), 1.0) if c.label.startswith("elevation") else sc_i
        assert abs(c.residual) <= rel * unit_scale, c


def _certificate(plan):
    """max_k ‖B_kᵀ λ‖₂ over every burn of the full system, from the assembled B."""
    sy = plan.system
    g = sy.B.T @ plan.info["eq_dual"]
    return float(np.sqrt(np.bincount(sy.col_burn, weights=g * g)).max())


def _fresh(sc, method="min-fuel", **kw):
    return solve_convex(sc, method=method, **kw)


def _assert_same_plan(again, sc, method="min-fuel"):
    """``again`` equals a fresh full solve of ``sc``: objective, constraints, active burns, burns."""
    fresh = _fresh(sc, method)
    assert again.objective == pytest.approx(fresh.objective, rel=1e-7)
    _assert_constraints_met(again)
    # Σ‖Δv_k‖ is not strictly convex: along its flat directions (one burn shared by
    # adjacent grid times) the burns are fixed only to ~√gap, and at Clarabel's default
    # gap 1e-8 a grid neighbour of a burn can carry ~1e-3 ft/s, just above the 1e-5
    # "active" threshold.  The reduced problems are solved to gap 1e-10, so the active
    # burns are compared with a full solve to the same gap.
    tight = _fresh(sc, method, solver_options=REDUCED_SETTINGS)
    assert tight.status == "optimal"
    assert again.info["active_burns"] == tight.info["active_burns"]
    assert again.objective == pytest.approx(tight.objective, rel=1e-8)
    assert np.linalg.norm(again.components - fresh.components) <= 1e-3 * np.linalg.norm(fresh.components)


# --------------------------------------------------------------------------- equal to the full solve
@pytest.mark.parametrize("which", list(PERTURBATIONS))
def test_active_set_resolve_equals_fresh_full_solve(scenario, which):
    model = _fresh_model(scenario)
    s0 = np.array(scenario.s0) + np.array(PERTURBATIONS[which])
    again = model.resolve(s0=s0)
    info = again.info["resolve"]
    assert info["strategy"] == "active-set"
    assert info["burns"] < len(model.system.scenario.burns) // 2
    _assert_same_plan(again, scenario.with_initial_state(s0))
    # The certificate, recomputed independently on all burns: ‖p_k‖ ≤ 1 + tol.
    assert _certificate(again) == pytest.approx(info["certificate"], abs=1e-12)
    assert info["certificate"] <= 1 + CERT_TOL and info["gap_bound"] <= 1e-7
    assert again.info["lawden_ok"] is True and again.info["primer_max_nodes"] <= 1 + 1e-7
    # Exact zeros outside the final set; the plan still lists every burn.
    assert np.count_nonzero(again.components) == info["columns"] and len(again.burns) == len(model.system.scenario.burns)


def test_large_change_moves_the_burns_and_needs_several_rounds(scenario, base):
    model = _fresh_model(scenario)
    s0 = np.array(scenario.s0) + np.array(PERTURBATIONS["large"])
    again = model.resolve(s0=s0)
    assert set(again.info["active_burns"]) - set(base.info["active_burns"])  # new burn times
    assert again.info["resolve"]["rounds"] > 1
    _assert_same_plan(again, scenario.with_initial_state(s0))


def test_column_generation_from_the_named_burns_alone(scenario, base):
    # Start with no active burn: S is the five named burns; the loop must find the grid burns.
    model = _fresh_model(scenario)
    model._last_active[:] = False
    again = model.resolve(s0=scenario.s0)
    assert again.info["resolve"]["rounds"] >= 2
    _assert_same_plan(again, scenario)


def test_sequence_of_resolves_and_back(scenario, base):
    model = _fresh_model(scenario)
    rng = np.random.default_rng(7)
    for _ in range(4):
        s0 = np.array(scenario.s0) + rng.normal(scale=[20_000, 500, 3000, 1, 0.2, 0.5])
        plan = model.resolve(s0=s0)
        assert plan.info["resolve"]["strategy"] == "active-set"
        _assert_constraints_met(plan)
    back = model.resolve(s0=scenario.s0)
    _assert_same_plan(back, scenario)
    # The cvxpy objects see the active-set point (user expressions stay meaningful).
    assert model.problem.objective.value == pytest.approx(back.objective, rel=1e-12)
    assert np.allclose(model.row_scale * np.asarray(model.equality.dual_value), back.info["eq_dual"])


def test_new_constraint_values_take_the_active_set_path(scenario):
    model = _fresh_model(scenario)
    s_c = np.array(model.system.s_c)
    s_c[model.system.row_labels.index("z@NSR")] = 9000.0
    plan = model.resolve(s_c=s_c)
    assert plan.info["resolve"]["strategy"] == "active-set"
    assert {c.label: c.achieved for c in plan.constraints}["z@NSR"] == pytest.approx(9000.0, rel=1e-9)
    full = model.resolve(s_c=s_c, strategy="full")
    assert full.info["resolve"] == {"strategy": "full", "reason": "requested"}
    assert plan.objective == pytest.approx(full.objective, rel=1e-7)


def test_l1_objective_uses_the_infinity_norm_certificate(scenario):
    sc = dataclasses.replace(scenario, extensions={**scenario.extensions,
                                                   "grid": dataclasses.replace(scenario.extensions["grid"], count=60)})
    model = _fresh_model(sc, "min-fuel-l1")
    s0 = np.array(sc.s0) + np.array(PERTURBATIONS["moderate"])
    again = model.resolve(s0=s0)
    info = again.info["resolve"]
    assert info["strategy"] == "active-set"
    fresh = solve_convex(sc.with_initial_state(s0), method="min-fuel-l1")
    assert again.objective == pytest.approx(fresh.objective, rel=1e-7)
    _assert_constraints_met(again)
    g = np.abs(again.system.B.T @ again.info["eq_dual"])  # ‖p_k‖∞ per column
    assert g.max() == pytest.approx(info["certificate"], abs=1e-12) and g.max() <= 1 + CERT_TOL


# --------------------------------------------------------------------------- where the full path is kept
def test_caps_bounds_and_path_constraints_take_the_full_path():
    model = _fresh_model(rpoplan.load_scenario(BOUNDED))
    s0 = np.array(model.system.scenario.s0) + np.array([2000.0, -100.0, 300.0, 0.1, 0.02, -0.05])
    plan = model.resolve(s0=s0)
    assert plan.info["resolve"]["strategy"] == "full"
    assert "caps, bounds or path constraints" in plan.info["resolve"]["reason"]
    with pytest.raises(ScenarioError, match="does not apply"):
        model.resolve(s0=s0, strategy="active-set")


def test_grid_cap_energy_objective_and_other_solvers_take_the_full_path(scenario):
    capped = dataclasses.replace(scenario, extensions={
        **scenario.extensions, "grid": dataclasses.replace(scenario.extensions["grid"], count=40, max_dv=30.0)})
    plan = _fresh_model(capped).resolve(s0=capped.s0)
    assert plan.info["resolve"]["strategy"] == "full" and "max_dv" in plan.info["resolve"]["reason"]
    plan = _fresh_model(scenario, "min-energy").resolve(s0=scenario.s0)
    assert plan.info["resolve"]["strategy"] == "full" and "separable norm" in plan.info["resolve"]["reason"]
    model = _fresh_model(scenario)
    plan = model.resolve(s0=scenario.s0, solver="ECOS")
    assert plan.info["resolve"]["strategy"] == "full" and plan.solver == "ECOS"
    import cvxpy as cp

    ext = model.extended(constraints=[cp.norm(model.burn_dv("NC")) <= 60.0])
    assert ext.resolve(s0=scenario.s0).info["resolve"]["strategy"] == "full"


def test_no_previous_solution_takes_the_full_path(scenario):
    plan = build_model(scenario, "min-fuel").resolve(s0=scenario.s0)
    assert plan.info["resolve"] == {"strategy": "full", "reason": "no previous solution"}


def test_few_burns_are_solved_directly_and_match_the_full_solve():
    # Five named burns, nothing to leave out: one direct Clarabel call on the prebuilt data.
    over = _fresh_model(rpoplan.load_scenario(OVER))
    s0 = np.asarray(over.system.scenario.s0) + [3000.0, -200.0, 500.0, 0.5, 0.1, -0.2]
    plan = over.resolve(s0=s0)
    assert plan.info["resolve"]["strategy"] == "direct" and plan.info["resolve"]["rounds"] == 1
    full = over.resolve(s0=s0, strategy="full")
    assert plan.objective == pytest.approx(full.objective, rel=1e-7)
    assert max(plan.max_residuals.values()) <= 1e-6 * 1e4  # ft-scale rows met as tightly as the full path


def test_unknown_strategy_is_a_scenario_error(scenario):
    with pytest.raises(ScenarioError, match="strategy"):
        _fresh_model(scenario).resolve(s0=scenario.s0, strategy="fast")


# --------------------------------------------------------------------------- prebuilt reduced problems
def test_a_reduced_problem_reloaded_with_another_set_equals_a_fresh_build(scenario):
    # Reduced problems are cached by the component counts of S and reloaded with a data
    # update when S changes; the reloaded solver must solve exactly the new problem.
    import clarabel

    from rpoplan.convex._active_set import ActiveSet

    model = _fresh_model(scenario)
    model.resolve(s0=scenario.s0)  # builds the model's ActiveSet
    aset = model._active_set
    s0 = np.array(scenario.s0) + np.array(PERTURBATIONS["moderate"])
    model.s0.value = s0
    r = model._rhs_scaled()

    def settings():
        st = clarabel.DefaultSettings()
        st.verbose = False
        for k, v in REDUCED_SETTINGS.items():
            setattr(st, k, v)
        return st

    named = np.flatnonzero(aset.always)
    grid = np.flatnonzero(~aset.always)
    s1 = np.sort(np.concatenate([named, grid[10:14]]))
    s2 = np.sort(np.concatenate([named, grid[40:44]]))  # same counts, other burns
    red = aset._reduced(s1, "t", settings)
    first, _ = aset._solve_reduced(red, r)
    again = aset._reduced(s2, "t", settings)
    assert again is red and np.array_equal(red.burns, s2)  # reloaded, not rebuilt
    (y2, nu2), sol2 = aset._solve_reduced(red, r)
    fresh = ActiveSet(aset.Bs, aset.v_ref, aset.col_burn, aset.K, aset.kind, aset.always)
    (yf, nuf), solf = fresh._solve_reduced(fresh._reduced(s2, "t", settings), r)
    assert fresh._reduced(s2, "t", settings) is not red
    np.testing.assert_allclose(y2, yf, rtol=0, atol=1e-7 * np.abs(yf).max())
    np.testing.assert_allclose(nu2, nuf, rtol=0, atol=1e-7 * np.abs(nuf).max())
    assert sol2.obj_val == pytest.approx(solf.obj_val, rel=1e-9)
    assert not np.allclose(first[0], y2)  # the two sets really are different problems


def test_min_norm_operator_is_the_pseudo_inverse():
    from rpoplan.convex._active_set import min_norm_operator

    rng = np.random.default_rng(3)
    M = rng.normal(size=(10, 24))
    np.testing.assert_allclose(min_norm_operator(M), np.linalg.pinv(M), rtol=0, atol=1e-12)
    # Rank-deficient rows: the Gram matrix is singular, the SVD pseudo-inverse is used.
    D = np.vstack([M[:9], M[0] + M[1]])
    np.testing.assert_allclose(min_norm_operator(D), np.linalg.pinv(D), rtol=0, atol=1e-9)


def test_resolve_uses_its_settings_and_takes_options(scenario, monkeypatch):
    # RESOLVE_SETTINGS (no iterative refinement) reach the Clarabel solvers the active-set path
    # builds, and so do the user's options.
    import clarabel

    from rpoplan import SolverError

    built = []
    real = clarabel.DefaultSolver

    def spy(*args):
        built.append(args[-1])
        return real(*args)

    model = _fresh_model(scenario)  # its first, full solve goes through cvxpy, at cvxpy's settings
    monkeypatch.setattr(clarabel, "DefaultSolver", spy)
    s0 = np.array(scenario.s0) + np.array(PERTURBATIONS["small"])
    plan = model.resolve(s0=s0, solver_options={"max_iter": 150})
    assert plan.info["resolve"]["strategy"] == "active-set"
    assert built and all((st.iterative_refinement_enable, st.max_iter) == (False, 150) for st in built), built
    _assert_same_plan(plan, scenario.with_initial_state(s0))
    # Three interior-point iterations certify nothing: the full path is tried and its status is an error.
    with pytest.raises(SolverError, match="user_limit") as err:
        model.resolve(s0=s0, solver_options={"max_iter": 3})
    assert err.value.status == "user_limit"


# --------------------------------------------------------------------------- property: any dispersed s0
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_GRID60 = None


def _grid60_model():
    global _GRID60
    if _GRID60 is None:
        sc = rpoplan.load_scenario(GRID)
        sc = dataclasses.replace(sc, extensions={**sc.extensions,
                                                 "grid": dataclasses.replace(sc.extensions["grid"], count=60)})
        _GRID60 = (sc, _fresh_model(sc))
    return _GRID60


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(z=st.lists(st.floats(-2.5, 2.5), min_size=6, max_size=6))
def test_resolve_of_any_dispersed_state_is_the_full_optimum(z):
    # One model re-solved for a sequence of dispersed initial states (its last solution
    # seeds the next, as in a sweep): every plan is a fresh full solve's optimum.
    sc, model = _grid60_model()
    s0 = np.array(sc.s0) + np.array(z) * [20_000, 500, 3000, 1, 0.2, 0.5]
    plan = model.resolve(s0=s0)
    info = plan.info["resolve"]
    fresh = solve_convex(sc.with_initial_state(s0), method="min-fuel")
    assert plan.objective == pytest.approx(fresh.objective, rel=1e-7)
    _assert_constraints_met(plan)
    if info["strategy"] == "active-set":
        assert _certificate(plan) <= 1 + CERT_TOL and info["gap_bound"] <= 1e-7


def test_a_convex_plan_pickles_with_its_results_and_without_its_compiled_model():
    # The compiled model holds Clarabel's native solver, which does not pickle: a pickled plan keeps every
    # result (components, objective, constraint residuals, the resolve record) and drops only the model.
    import pickle

    sc = rpoplan.load_scenario(PROBLEMS / "dannemiller-overactuated.toml")
    model = build_model(sc, "min-fuel")
    model.solve()
    plan = model.resolve(s0=np.asarray(sc.s0) * 1.01, strategy="active-set")
    back = pickle.loads(pickle.dumps(plan))
    assert back.info.model is None and plan.info.model is model
    np.testing.assert_array_equal(back.components, plan.components)
    assert back.objective == plan.objective and back.info["resolve"] == plan.info["resolve"]
    assert [c.residual for c in back.constraints] == [c.residual for c in plan.constraints]


def test_a_re_solve_that_leaves_the_linear_model_is_refused_not_returned():
    # solve_convex samples the trajectory for the linear model's validity; a re-solve (and ConvexModel.solve)
    # checks the states it already holds, s0 and the constraint epochs: a new s0 of 8e6 ft radial (the
    # target's radius is 2.2e7 ft) is an error, as the fresh solve of the same s0 is.
    sc = rpoplan.load_scenario(PROBLEMS / "dannemiller-overactuated.toml")
    model = build_model(sc, "min-fuel")
    model.solve()
    far = np.asarray(sc.s0, dtype=float).copy()
    far[2] = 8e6
    from rpoplan.convex import AccuracyWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AccuracyWarning)  # the back-end's accuracy at this scale is another matter
        with pytest.raises(rpoplan.PlanCheckError, match="linear"):
            solve_convex(sc.with_initial_state(far), "min-fuel")
        for strategy in ("active-set", "full"):
            with pytest.raises(rpoplan.PlanCheckError, match="linear"):
                model.resolve(s0=far, strategy=strategy)
    assert model.resolve(s0=sc.s0).objective > 0  # the model still re-solves afterwards
