"""Burn-time grids, primer vector, bounds and path constraints, infeasibility diagnosis, table parsing."""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

import rpoplan
from rpoplan import InfeasibleError, ScenarioError
from rpoplan.scenario import Scenario
from rpoplan.convex import expand_grid, position_maps, primer_vector, solve_convex

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"
OVER = PROBLEMS / "dannemiller-overactuated.toml"
GRID = PROBLEMS / "dannemiller-grid.toml"
BOUNDED = PROBLEMS / "dannemiller-overactuated-bounded.toml"
REL = 1e-6


def _load(path) -> dict:
    return tomllib.loads(Path(path).read_text())


def _with_grid(count, **changes):
    sc = rpoplan.load_scenario(GRID)
    g = dataclasses.replace(sc.extensions["grid"], count=count, **changes)
    return dataclasses.replace(sc, extensions={**sc.extensions, "grid": g})


@pytest.fixture(scope="module")
def grid_plan():
    return solve_convex(GRID, method="min-fuel")


@pytest.fixture(scope="module")
def over_plan():
    return solve_convex(OVER, method="min-fuel")


# --------------------------------------------------------------------------- grid expansion
def test_grid_expansion_merges_endpoints_into_named_burns():
    sc = rpoplan.load_scenario(GRID)
    g = sc.extensions["grid"]
    ex = expand_grid(sc)
    names = [b.name for b in ex.burns]
    times = np.array([b.time for b in ex.burns])
    assert np.all(np.diff(times) > 0)
    # Grid times at NC and TPF are merged into those burns; all other grid times are new burns.
    assert names[0] == "NC" and names[-1] == "TPF"
    assert len(ex.burns) == len(sc.burns) + g.count - 2
    assert all(len(b.components) == 3 for b in ex.burns)
    assert np.isclose(g.times[0], sc.events["NC"]) and np.isclose(g.times[-1], sc.events["TPF"])


def test_grid_merge_widens_a_partial_named_burn():
    data = _load(GRID)
    data["burn"][0]["components"] = ["x"]  # NC x-only, but the grid allows 3 axes at its time
    ex = expand_grid(Scenario.from_dict(data))
    assert ex.burn("NC").components == (0, 1, 2)


def test_grid_columns_are_the_assembled_columns():
    # The grid burns enter through rpoplan.assemble: a grid burn's column equals
    # a named burn's column placed at the same time in a hand-built scenario.
    sc = rpoplan.load_scenario(GRID)
    ex = expand_grid(sc)
    sys_ = rpoplan.assemble(ex)
    k = 37
    b = ex.burns[k]
    hand = dataclasses.replace(sc, burns=tuple(sorted(sc.burns + (dataclasses.replace(b, name="HAND"),), key=lambda x: x.time)))
    hs = rpoplan.assemble(hand)
    j = [i for i, l in enumerate(hs.col_labels) if l.startswith("HAND.")]
    jj = [i for i, l in enumerate(sys_.col_labels) if l.startswith(b.name + ".")]
    assert np.array_equal(hs.B[:, j], sys_.B[:, jj])


# --------------------------------------------------------------------------- grid optimum
def test_grid_beats_five_burn_version(grid_plan, over_plan):
    exact = rpoplan.solve_exact(rpoplan.load_scenario(PROBLEMS / "dannemiller-numerical-example.toml"))
    # The grid contains the five 3-axis burns, so its optimum cannot be worse.
    assert grid_plan.objective <= over_plan.objective * (1 + 1e-9)
    assert over_plan.objective <= exact.total_dv
    assert grid_plan.system.shape[1] > 300
    res = grid_plan.system.residual(grid_plan.components)
    terms = np.abs(grid_plan.system.B) @ np.abs(grid_plan.components) + np.abs(grid_plan.system.rhs())
    assert np.all(np.abs(res) <= REL * terms)


def test_grid_refinement_converges(grid_plan):
    # Finer grids can only help when the coarse times are a subset (count − 1 divides).
    coarse = solve_convex(_with_grid(60), method="min-fuel")
    fine = solve_convex(_with_grid(237), method="min-fuel")  # 236 = 4 · 59
    assert fine.objective <= coarse.objective * (1 + 1e-9)
    # The free-time optimum is approached: the change from 60 to 237 nodes is small.
    assert abs(coarse.objective - fine.objective) <= 0.01 * fine.objective
    assert abs(grid_plan.objective - fine.objective) <= 0.01 * fine.objective


def test_active_burns_reported(grid_plan):
    act = grid_plan.info["active_burns"]
    mags = {b.name: b.magnitude for b in grid_plan.burns}
    assert len(act) == grid_plan.info["n_active"] < 20
    biggest = max(mags.values())
    assert all(mags[n] > 1e-5 * biggest for n in act)
    assert sum(mags[n] for n in act) == pytest.approx(grid_plan.total_dv, rel=1e-6)


# --------------------------------------------------------------------------- primer vector
def test_primer_lawden_conditions(grid_plan):
    ph = grid_plan.info["primer"]
    assert grid_plan.info["lawden_ok"] is True
    assert grid_plan.info["primer_max"] == ph.max_norm
    assert ph.max_norm_nodes <= 1 + ph.tol
    assert ph.max_norm <= 1 + ph.dense_tol
    assert np.all(np.abs(ph.burn_norm - 1) <= ph.tol)
    assert ph.max_norm >= 1 - ph.tol  # the maximum is attained at the burns


def test_primer_points_along_the_burns(grid_plan):
    lam = grid_plan.info["eq_dual"]
    for b in grid_plan.burns:
        if b.name in grid_plan.info["active_burns"]:
            p = primer_vector(grid_plan.system, lam, [b.time])[0]
            assert p @ b.dv / (np.linalg.norm(p) * b.magnitude) == pytest.approx(1.0, abs=1e-6)


def test_primer_equals_minus_Bk_transpose_lambda(grid_plan):
    # p(t_k) from the dense formula equals −B_kᵀ λ from the assembled columns.
    sy = grid_plan.system
    lam = grid_plan.info["eq_dual"]
    for k in (3, 50, 90):
        cols = np.nonzero(sy.col_burn == k)[0]
        p = primer_vector(sy, lam, [sy.scenario.burns[k].time])[0]
        assert np.allclose(p[sy.col_axis[cols]], -sy.B[:, cols].T @ lam, rtol=1e-10, atol=1e-12)


def test_primer_of_a_resolve_equals_a_fresh_evaluation(grid_plan):
    # A re-solve serves the primer basis and the λ-independent data from its cache; the
    # history must equal a from-scratch evaluation of p(t) = −B(t)ᵀ λ and of the checks.
    model = grid_plan.info["model"]
    s0 = np.array(grid_plan.scenario.s0) + np.array([20_000.0, 500.0, 3000.0, 1.0, 0.2, 0.5])
    for x in (s0, grid_plan.scenario.s0):
        plan = model.resolve(s0=x)
        ph, sy, lam = plan.info["primer"], plan.system, plan.info["eq_dual"]
        p = primer_vector(sy, lam, ph.times)
        np.testing.assert_allclose(ph.p, p, rtol=0, atol=1e-12)
        np.testing.assert_allclose(ph.norm, np.linalg.norm(p, axis=1), rtol=0, atol=1e-12)
        g = sy.scenario.extensions["grid"]
        inw = (ph.times >= g.start - 1e-6) & (ph.times <= g.end + 1e-6)
        assert np.array_equal(ph.in_window, inw)
        assert ph.max_norm == pytest.approx(np.linalg.norm(p[inw], axis=1).max(), abs=1e-12)
        active = [b for b in sy.scenario.burns if b.name in plan.info["active_burns"]]
        pk = primer_vector(sy, lam, [b.time for b in active])
        want = [np.linalg.norm(pk[i, list(b.components)]) for i, b in enumerate(active)]
        np.testing.assert_allclose(ph.burn_norm, want, rtol=0, atol=1e-12)
        assert plan.info["lawden_ok"] is True


def test_primer_max_tends_to_one_with_refinement():
    ph = solve_convex(_with_grid(400), method="min-fuel").info["primer"]
    assert ph.ok and ph.max_norm - 1 <= 1e-3


def test_primer_l1_uses_the_dual_norm():
    plan = solve_convex(_with_grid(60), method="min-fuel-l1")
    ph = plan.info["primer"]
    # The discrete conditions hold: ‖p‖∞ ≤ 1 at every allowed time, = 1 on the burns.
    assert ph.max_norm_nodes <= 1 + ph.tol
    assert np.all(np.abs(ph.burn_norm - 1) <= ph.tol)
    # p jumps at constraint times; just after NSR (16660 s) ‖p‖∞ > 1 by more than the
    # smoothness allowance, so lawden_ok reports that this grid is too coarse there.
    i = np.argmax(ph.norm)
    assert plan.info["lawden_ok"] is False and 16660.0 < ph.times[i] < 16660.0 + 200.0


def test_primer_agrees_between_solvers(grid_plan):
    ecos = solve_convex(GRID, method="min-fuel", solver="ECOS")
    assert ecos.objective == pytest.approx(grid_plan.objective, rel=1e-6)
    assert np.allclose(ecos.info["eq_dual"], grid_plan.info["eq_dual"], rtol=1e-3, atol=1e-9)


# --------------------------------------------------------------------------- bounds and path constraints
def test_bounded_problem_meets_every_bound_and_path_constraint(over_plan):
    plan = solve_convex(BOUNDED, method="min-fuel")
    sc = plan.scenario
    tol = 1e-6
    assert plan.objective >= over_plan.objective
    for b, br in zip(sc.burns, plan.burns):
        if b.max_dv is not None:
            assert br.magnitude <= b.max_dv * (1 + tol)
        for a, (lo, hi) in b.bounds.items():
            assert lo - tol * abs(lo) - 1e-9 <= br.dv[a] <= hi + tol * abs(hi) + 1e-9
    paths = sc.extensions["path"]
    r = plan.trajectory(times=[p.time for p in paths]).states[:, :3]
    for p, rr in zip(paths, r):
        if p.kind == "cone":
            # ‖r‖ cos α ≤ â·r, relative to ‖r‖
            assert np.linalg.norm(rr) * math.cos(p.half_angle) - p.axis @ rr <= 1e-5 * np.linalg.norm(rr)
        elif p.kind == "keep_out":
            assert p.normal @ rr >= p.offset - 1e-6 * abs(p.offset)
        else:
            assert np.all(rr >= p.lower - 1e-6 * np.abs(p.lower)) and np.all(rr <= p.upper + 1e-6 * np.abs(p.upper))
    # Each constraint family matters: the unconstrained plan violates each of them.
    fam = plan.info["model"].families
    assert {"max_dv", "bounds"} <= set(fam) and sum(k.startswith("path") for k in fam) == 3
    # Lawden's conditions are those of the unconstrained problem: with caps, bounds and paths they
    # are not applicable, and the plan says so only on a grid (no grid here: no primer check at all).
    assert plan.info["model"].grid is None and "lawden_ok" not in plan.info and "primer_max" not in plan.info


def test_position_maps_match_propagation(over_plan):
    sc = over_plan.scenario
    ts = np.array([1500.0, 16660.0, 20000.0])
    Pa, Pb = position_maps(sc, ts)
    r = Pa @ sc.s0 + Pb @ over_plan.components
    assert np.allclose(r, over_plan.trajectory(times=ts).states[:, :3], rtol=1e-10, atol=1e-6)


def test_infeasible_cap_names_max_dv():
    data = _load(BOUNDED)
    data["burn"][-1]["max_dv"] = 1.0  # TPF must null ≥ 4.3 ft/s of in-plane arrival velocity
    with pytest.raises(InfeasibleError) as ei:
        solve_convex(Scenario.from_dict(data), method="min-fuel")
    e = ei.value
    assert e.culprits == ["max_dv"] and e.status in ("infeasible", "infeasible_inaccurate")
    assert "as far as CLARABEL can tell" in str(e) and "max_dv" in str(e)


def test_infeasible_cone_names_the_path_constraint():
    data = _load(OVER)
    # 3° about +z at 3/4 of TPI→TPF: the in-plane position there is fixed at 4.1° off +z.
    data["path"] = [{"name": "tight cone", "time": 20822.5, "cone": {"axis": [0, 0, 1], "half_angle_deg": 3.0}}]
    with pytest.raises(InfeasibleError) as ei:
        solve_convex(Scenario.from_dict(data), method="min-fuel")
    assert ei.value.culprits == ["path tight cone@t=20822.5 (cone)"]


def test_infeasible_bounds_are_an_rpoplan_and_value_error():
    data = _load(OVER)
    data["burn"][0]["bounds"] = {"x": [0.0, 1.0], "y": [0.0, 0.0], "z": [0.0, 0.0]}
    data["burn"][1]["bounds"] = {"x": [0.0, 0.0], "y": [0.0, 0.0], "z": [0.0, 0.0]}
    with pytest.raises(ValueError) as ei:
        solve_convex(Scenario.from_dict(data), method="min-energy")
    assert isinstance(ei.value, rpoplan.RpoplanError) and ei.value.culprits == ["bounds"]


# --------------------------------------------------------------------------- table parsing
@pytest.mark.parametrize(
    "table,field,match",
    [
        ({"start": "NC", "end": "TPF", "cout": 10}, "grid.cout", "did you mean 'count'"),
        ({"start": "NX", "end": "TPF", "count": 10}, "grid.start", "unknown event 'NX'"),
        ({"start": "TPF", "end": "NC", "count": 10}, "grid.end", "after its start"),
        ({"start": "NC", "end": "TPF", "count": 1}, "grid.count", "integer ≥ 2"),
        ({"start": "NC", "end": "TPF", "count": 10, "components": ["x", "w"]}, "grid.components", "unknown component"),
        ({"start": 0.0, "end": "TPF", "count": 10}, "grid.start", "before the initial time"),
        ({"start": "NC", "end": "TPF", "count": 10, "max_dv": 0.0}, "grid.max_dv", r"must be > 0 \(length unit/s\)"),
        ({"start": "NC", "end": "TPF", "count": 10, "max_dv": "1"}, "grid.max_dv", "expected a number"),
    ],
)
def test_grid_table_errors(table, field, match):
    data = _load(OVER)
    data["grid"] = table
    with pytest.raises(ScenarioError, match=match) as ei:
        Scenario.from_dict(data)
    assert ei.value.field == field


@pytest.mark.parametrize(
    "entry,field,match",
    [
        ({"at": "TPI", "cone": {"axis": [0, 0, 1], "half_angle_deg": 95.0}}, "path[0].cone.half_angle_deg", r"\(0, 90\)"),
        ({"at": "TPI", "cone": {"axis": [0, 0, 0], "half_angle_deg": 30.0}}, "path[0].cone.axis", "not be zero"),
        ({"at": "TPI", "keep_out": {"normal": [1, 0, 0]}, "box": {"min": [0, 0, 0]}}, "path[0]", "exactly one of"),
        ({"at": "TPI", "box": {"min": [1, 0, 0], "max": [0, 1, 1]}}, "path[0].box", "exceeds max"),
        ({"at": "TPJ", "box": {"min": [0, 0, 0]}}, "path[0].at", "did you mean 'TPI'"),
        ({"at": "TPI", "cone": {"axis": [0, 0, 1], "half_angle": 30.0}}, "path[0].cone.half_angle", "half_angle_deg"),
    ],
)
def test_path_table_errors(entry, field, match):
    data = _load(OVER)
    data["path"] = [entry]
    with pytest.raises(ScenarioError, match=match) as ei:
        Scenario.from_dict(data)
    assert ei.value.field == field


def test_keep_out_normal_is_normalised():
    data = _load(OVER)
    data["path"] = [{"at": "TPI", "keep_out": {"normal": [0, 0, -2.0], "offset": -20000.0}}]
    p = Scenario.from_dict(data).extensions["path"][0]
    assert np.allclose(p.normal, [0, 0, -1]) and p.offset == pytest.approx(-10000.0)
