"""Exact MM_CW_TGT targeting: the paper's numerical example, classic CW targeting, gains, properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import rpoplan
from rpoplan import (
    ExactGains,
    NotSquareError,
    Scenario,
    UncontrollableError,
    assemble,
    controllability,
    cw_stm,
    load_scenario,
    solve_exact,
)
from rpoplan.reference import (
    DANNEMILLER_NUMERICAL_A,
    DANNEMILLER_NUMERICAL_B,
    DANNEMILLER_NUMERICAL_DV,
    DANNEMILLER_NUMERICAL_DV_PRECISION,
    DANNEMILLER_NUMERICAL_MATRIX_PRECISION,
    printed_tolerance,
)

from conftest import PROBLEMS


@pytest.fixture(scope="module")
def numex_plan():
    return solve_exact(load_scenario(PROBLEMS / "dannemiller-numerical-example.toml"))


def test_numerical_example_dv_matches_paper(numex_plan):
    # The paper prints Δv to 0.01 ft/s: a correct plan rounds to the printed value.
    for burn in numex_plan.burns:
        printed = np.array(DANNEMILLER_NUMERICAL_DV[burn.name])
        assert np.all(np.abs(burn.dv - printed) <= printed_tolerance(DANNEMILLER_NUMERICAL_DV_PRECISION)), (
            burn.name, burn.dv, printed)
    assert numex_plan.total_dv == pytest.approx(54.19, abs=0.005)
    assert max(numex_plan.max_residuals.values()) < 1e-8  # ft, ft/s, ft/s², rad


def test_numerical_example_prints_the_papers_A_and_B(numex_plan):
    sysm = numex_plan.system
    assert sysm.row_labels == (
        "z@NSR", "zdot@NSR", "zddot@NSR", "elevation@TPI",
        "x@TPF", "y@TPF", "z@TPF", "xdot@TPF", "ydot@TPF", "zdot@TPF",
    )
    assert sysm.col_labels[:4] == ("NC.x", "NH.x", "NSR.x", "NSR.z")
    # Printed ×10⁴ with 4 decimals: agreement to half a unit of the last digit.
    tol = printed_tolerance(DANNEMILLER_NUMERICAL_MATRIX_PRECISION)
    np.testing.assert_allclose(sysm.A / 1e4, DANNEMILLER_NUMERICAL_A, rtol=0, atol=tol)
    np.testing.assert_allclose(sysm.B / 1e4, DANNEMILLER_NUMERICAL_B, rtol=0, atol=tol)
    assert "NSR.z" in sysm.table("B") and "elevation@TPI" in sysm.table("A")


def test_event_times_are_orbital_periods(numex_plan):
    # Errata: "2.5 · π/w (i.e. 2.5 orbits)" means 2.5 · 2π/ω.
    t = {b.name: b.time for b in numex_plan.burns}
    assert t["NH"] - t["NC"] == pytest.approx(2.5 * 5400.0)
    assert t["TPF"] - t["TPI"] == pytest.approx(130.0 / 360.0 * 5400.0)


def test_trajectory_meets_the_constraints(numex_plan):
    traj = numex_plan.trajectory(n=200)
    assert traj.times[0] == 1000.0
    np.testing.assert_allclose(traj.states[-1], np.zeros(6), atol=1e-8)
    k = int(np.searchsorted(traj.times, numex_plan.scenario.burn("NSR").time))
    assert traj.states[k, 2] == pytest.approx(10000.0, abs=1e-8)


def _one_burn_scenario(omega, s0, tf, rf):
    return Scenario.from_dict(
        {
            "name": "one burn",
            "target": {"mean_motion": omega},
            "initial": {"time": 0.0, "state": list(s0)},
            "burn": [{"name": "B0", "time": 0.0, "components": ["x", "y", "z"]}],
            "constraint": [{"time": tf, "x": rf[0], "y": rf[1], "z": rf[2]}],
        }
    )


def test_one_burn_to_one_position_is_classic_cw_targeting():
    # Clohessy & Wiltshire (1960): v0+ = Φ_rv⁻¹ (r_f − Φ_rr r0), Δv = v0+ − v0.
    w = 2 * math.pi / 5554.0
    s0 = np.array([-3000.0, 120.0, 450.0, 0.2, -0.1, 0.05])
    tf, rf = 2100.0, np.array([-200.0, 0.0, 30.0])
    Phi = cw_stm(w, tf)
    v_plus = np.linalg.solve(Phi[:3, 3:], rf - Phi[:3, :3] @ s0[:3])
    plan = solve_exact(_one_burn_scenario(w, s0, tf, rf))
    np.testing.assert_allclose(plan.burns[0].dv, v_plus - s0[3:], rtol=1e-12, atol=1e-14)


def test_simple_two_burn_example_closed_form():
    # x-axis to x-axis in N whole orbits: x_f = x_0 − 3 N T Δẋ_0, Δẋ_f = −Δẋ_0.
    sc = load_scenario(PROBLEMS / "dannemiller-simple-two-burn.toml")
    plan = solve_exact(sc)
    dx = -10_000.0 - (-30_000.0)
    dv0 = -dx / (3 * 2 * sc.target.period)
    assert plan.burns[0].dv[0] == pytest.approx(dv0, rel=1e-12)
    assert plan.burns[1].dv[0] == pytest.approx(-dv0, rel=1e-12)


def test_units_scale_consistently(numex):
    # Same scenario in metres: every Δv scales by 0.3048 m/ft.
    ft = solve_exact(Scenario.from_dict(numex))
    d = numex
    d["length_unit"] = "m"
    d["initial"]["state"] = [v * 0.3048 for v in d["initial"]["state"]]
    d["constraint"][0]["z"] *= 0.3048
    m = solve_exact(Scenario.from_dict(d))
    np.testing.assert_allclose(m.components, ft.components * 0.3048, rtol=1e-10, atol=1e-12)


def test_not_square_names_both_counts_and_the_fix(numex):
    numex["burn"][0]["components"] = ["x", "z"]
    with pytest.raises(NotSquareError, match=r"10 constraint.*11 burn component.*min-fuel"):
        solve_exact(Scenario.from_dict(numex))
    numex["burn"][0]["components"] = ["x"]
    numex["burn"][1]["components"] = ["x"]
    numex["constraint"].append({"at": "NC", "x": -1e6})
    with pytest.raises(NotSquareError, match="11 constraint.*10 burn component.*under-actuated"):
        solve_exact(Scenario.from_dict(numex))


def test_uncontrollable_names_constraints_and_idle_components():
    # y at the burn's own time cannot be changed by that burn (post-burn position
    # equals pre-burn); the z component of B1 affects nothing that is constrained.
    sc = Scenario.from_dict(
        {
            "name": "bad",
            "target": {"period": 5400.0},
            "initial": {"time": 0.0, "state": [-1000.0, 5.0, 0.0, 0.0, 0.0, 0.0]},
            "burn": [
                {"name": "B0", "time": 0.0, "components": ["x", "y"]},
                {"name": "B1", "after": "B0", "seconds": 600.0, "components": ["z"]},
            ],
            "constraint": [
                {"at": "B0", "y": 0.0},
                {"at": "B0", "ydot": 0.0},
                {"time": 300.0, "x": -900.0},
            ],
        }
    )
    with pytest.raises(UncontrollableError) as info:
        solve_exact(sc)
    err = info.value
    assert ["y@B0"] in err.conflicting_constraints
    assert err.idle_components == ["B1.z"]
    assert "condition number" in str(err) and "y@B0" in str(err) and "B1.z" in str(err)
    assert isinstance(err, ValueError)


def test_elevation_constraint_works_at_ninety_degrees():
    d = {
        "name": "R-bar elevation",
        "target": {"period": 5400.0},
        "initial": {"time": 0.0, "state": [-2000.0, 0.0, 500.0, 0.0, 0.0, 0.0]},
        "burn": [
            {"name": "B0", "time": 0.0, "components": ["x", "z"]},
        ],
        "constraint": [{"time": 900.0, "elevation_deg": 90.0}, {"time": 900.0, "z": 300.0}],
    }
    plan = solve_exact(Scenario.from_dict(d))
    s = plan.trajectory(times=[900.0]).states[0]
    assert abs(s[0]) < 1e-9  # directly below the target: x = 0
    assert s[2] == pytest.approx(300.0)
    # The linear form fixes θ modulo 180°; the branch nearest the target is reported.
    assert plan.constraints[0].achieved == pytest.approx(90.0)
    assert plan.constraints[0].residual == pytest.approx(0.0, abs=1e-9)


def test_gains_solve_a_batch_like_single_solves():
    sc = load_scenario(PROBLEMS / "dannemiller-numerical-example.toml")
    gains = ExactGains.from_system(sc)
    rng = np.random.default_rng(7)
    batch = sc.s0 + rng.normal(size=(50, 6)) * [1000, 100, 100, 1, 1, 1]
    out = gains.solve(batch)
    assert out.shape == (50, 10)
    for k in (0, 17, 49):
        single = solve_exact(sc.with_initial_state(batch[k]))
        np.testing.assert_allclose(out[k], single.components, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(gains.solve(sc.s0), solve_exact(sc).components, rtol=1e-10)
    assert gains.dv_vectors(batch).shape == (50, 5, 3)
    np.testing.assert_allclose(gains.total_dv(sc.s0)[0], solve_exact(sc).total_dv, rtol=1e-10)


def test_solve_dispatches_by_method(tmp_path):
    plan = rpoplan.solve(PROBLEMS / "dannemiller-numerical-example.toml")
    assert plan.method == "exact"
    with pytest.raises(rpoplan.ScenarioError, match="did you mean 'exact'"):
        rpoplan.solve(PROBLEMS / "dannemiller-numerical-example.toml", method="exakt")


# ----------------------------------------------------------------------------- properties
KEYS = ["x", "y", "z", "xdot", "ydot", "zdot", "xddot", "yddot", "zddot", "elevation"]


@st.composite
def square_scenarios(draw):
    """Random square scenarios: 1–4 burns, random axes, constraints of every kind after the burns."""
    period = draw(st.floats(5200.0, 90000.0))  # shorter would put the orbit inside the Earth
    n_burns = draw(st.integers(1, 4))
    gaps = draw(st.lists(st.floats(0.05, 0.8), min_size=n_burns, max_size=n_burns))
    burns, t = [], 0.0
    for k, g in enumerate(gaps):
        comps = draw(st.lists(st.sampled_from(["x", "y", "z"]), min_size=1, max_size=3, unique=True))
        burns.append({"name": f"B{k}", "time": t, "components": comps})
        t += g * period
    m = sum(len(b["components"]) for b in burns)
    # Constraints at the burns (post-burn) or at free times after the first burn.
    slots = [("at", b["name"]) for b in burns] + [("time", t + draw(st.floats(0.05, 0.5)) * period)]
    cons, used = [], set()
    while len(cons) < m:
        kind, where = draw(st.sampled_from(slots))
        key = draw(st.sampled_from(KEYS))
        if (where, key) in used:
            continue
        used.add((where, key))
        value = draw(st.floats(-0.6, 0.6)) if key == "elevation" else draw(st.floats(-1e3, 1e3))
        if key.endswith("ddot"):
            value *= 1e-6
        elif key.endswith("dot"):
            value *= 1e-3
        cons.append({kind: where, key: value})
    s0 = draw(st.lists(st.floats(-1e4, 1e4), min_size=3, max_size=3)) + draw(
        st.lists(st.floats(-5.0, 5.0), min_size=3, max_size=3)
    )
    return {
        "name": "random",
        "target": {"period": period},
        "initial": {"time": 0.0, "state": s0},
        "burn": burns,
        "constraint": cons,
    }


@given(square_scenarios())
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@pytest.mark.filterwarnings("ignore::rpoplan.LinearityWarning")
def test_random_controllable_scenarios_meet_every_constraint(d):
    sc = Scenario.from_dict(d)
    system = assemble(sc)
    diag = controllability(system)
    assume(diag.controllable and diag.condition_number < 1e6)
    try:
        plan = solve_exact(sc)
    except rpoplan.PlanCheckError:  # outside the linear model or an undefined elevation: a clear error
        assume(False)
    states = plan.trajectory(times=[c.time for c in sc.constraints]).states
    for i, (c, s) in enumerate(zip(sc.constraints, states)):
        # Relative to the sizes of the terms that add up to the constrained quantity, each
        # taken in absolute value before summing (an entry of A can itself cancel, e.g.
        # z̈ = 3ω²z − 2ωẋ on a coelliptic state): the coasted initial state and what the
        # plan's burns contribute.
        C0 = cw_stm(sc.omega, c.time - sc.t0)
        scale = float(np.abs(c.row) @ np.abs(C0) @ np.abs(sc.s0)) + abs(c.value)
        for b in plan.burns:
            if b.time <= c.time:
                scale += float(np.abs(c.row) @ np.abs(cw_stm(sc.omega, c.time - b.time)[:, 3:]) @ np.abs(b.dv))
        # Floor: roundoff of the problem's own size in this quantity's unit (L ω^k).
        k = 2 if c.key.endswith("ddot") else (1 if c.key.endswith("dot") else 0)
        L = max(float(np.abs(sc.s0[:3]).max()), float(np.abs(sc.s0[3:]).max()) / sc.omega, 1.0)
        assert abs(c.row @ s - c.value) <= 1e-9 * (scale + L * sc.omega**k), (c.label, c.row @ s, c.value, scale)


def test_gains_large_batch_uses_blocks_and_threads_exactly():
    # Above 2 × 100 000 rows the batch is split over threads and 4096-row blocks;
    # the result must be the plain product to the last bit of the BLAS kernels.
    sc = load_scenario(PROBLEMS / "dannemiller-numerical-example.toml")
    gains = ExactGains.from_system(sc)
    X = np.random.default_rng(3).normal(size=(250_001, 6)) * [1e5, 1e3, 1e4, 10, 1, 10]
    out = np.empty((X.shape[0], 10))
    assert gains.solve(X, out=out) is out
    np.testing.assert_allclose(out, X @ gains.G.T + gains.d, rtol=1e-13, atol=1e-9)


def test_batch_threads_are_pinned_to_distinct_cpus():
    # The batch pool's threads pin themselves to distinct allowed CPUs (Linux), so that a batch
    # after a pause does not run both halves on one core.  The barrier makes the pool run
    # one task on each of its n threads.
    import os
    import threading

    from rpoplan.exact import _threads as _exact

    if not hasattr(os, "sched_setaffinity") or _exact.cpu_count() < 2:
        pytest.skip("needs Linux and two CPUs")
    if os.environ.get("RPOPLAN_PIN_THREADS") == "0":
        pytest.skip("pinning turned off")
    pool, _ = _exact.workers()
    n = _exact.cpu_count()
    barrier = threading.Barrier(n)

    def where():
        barrier.wait(timeout=5.0)
        return threading.get_native_id(), frozenset(os.sched_getaffinity(0))

    seen = [job.result() for job in [pool.submit(where) for _ in range(n)]]
    assert len({tid for tid, _ in seen}) == n
    cpus = [c for _, c in seen]
    assert all(len(c) == 1 for c in cpus) and len(set(cpus)) == n
    assert set().union(*cpus) <= set(os.sched_getaffinity(0))


def test_pinning_failures_and_concurrent_first_calls(monkeypatch):
    # A failing sched_setaffinity leaves the thread unpinned and the batch exact, and
    # concurrent first calls build one pool.
    import os
    import threading

    from rpoplan.exact import _threads as _exact

    if not hasattr(os, "sched_setaffinity"):
        pytest.skip("Linux only")

    def refuse(pid, cpus):
        raise OSError("not allowed")

    monkeypatch.setattr(_exact, "_POOL", None)
    monkeypatch.setattr(os, "sched_setaffinity", refuse)
    pools = []
    threads = [threading.Thread(target=lambda: pools.append(_exact.workers())) for _ in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert all(p is pools[0] for p in pools)
    pool, _ = pools[0]
    assert pool.submit(lambda: 42).result(timeout=2.0) == 42
    X = np.random.default_rng(0).normal(size=(300_000, 6))
    gains = ExactGains.from_system(load_scenario(PROBLEMS / "dannemiller-numerical-example.toml"))
    np.testing.assert_allclose(gains.solve(X), X @ gains.G.T + gains.d, rtol=1e-13, atol=1e-9)
    pool.shutdown()
