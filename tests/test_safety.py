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
from rpoplan.assembly import length_scale

from conftest import PROBLEMS, random_plans, superposed


def _dense_range(plan, t_end, n=1_000_001):
    # Every burn epoch too: the range has a kink there (its rate jumps), where sampling errs to first order.
    t = np.unique(np.concatenate([np.linspace(plan.scenario.t0, t_end, n), plan.times]))
    sc = plan.scenario
    S = superposed(sc.model, sc.t0, sc.s0, t, plan.times, plan.dv)  # not propagate's coasts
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
    eps = 1e-12 * max(rho.max(), length_scale(plan.scenario))  # roundoff of the trajectory itself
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


# ---------------------------------------------------------------- keep-out ellipsoids
import dataclasses
import tomllib


KEEP_OUT = PROBLEMS / "safety-keep-out-ellipsoid.toml"
ABORT = PROBLEMS / "safety-passive-abort.toml"


def _toml(path) -> dict:
    with open(path, "rb") as fh:
        return tomllib.load(fh)


def _without_zones(sc):
    return dataclasses.replace(sc, extensions={k: v for k, v in sc.extensions.items() if k not in ("keep_out", "safety")})


def _dense_factor(plan, zone, n=200_001):
    sc = plan.scenario
    a, b = zone.interval(sc.t0, plan.burns[-1].time)
    t = np.unique(np.concatenate([np.linspace(a, b, n), plan.times[(plan.times >= a) & (plan.times <= b)]]))
    return float(zone.factor(plan.trajectory(times=t).states[:, :3]).min())


def test_the_bundled_hop_passes_through_the_ellipsoid_unless_the_iteration_holds_it_out():
    sc = rpoplan.load_scenario(KEEP_OUT)
    zone = sc.extensions["keep_out"][0]
    free = rpoplan.solve(_without_zones(sc), method="min-fuel")
    assert _dense_factor(free, zone) < 0.8  # the unconstrained optimum is well inside
    plan = rpoplan.solve(sc, method="min-fuel")
    c = plan.info.keep_out[0]
    assert c.ok and c.proven and plan.info.keep_out_rounds >= 1
    assert _dense_factor(plan, zone) >= 1.0 - 1e-6
    assert plan.objective >= free.objective * (1 - 1e-9)  # a restriction costs at least the optimum
    assert plan.to_dict()["keep_out_rounds"] == plan.info.keep_out_rounds


def test_a_resolve_keeps_the_trajectory_outside_the_ellipsoid():
    # A re-solve from another initial state starts from the previous plan's separating half-spaces (each
    # excludes only points outside the ellipsoid, so they stay a sound restriction) and iterates again: the
    # new plan is outside on the continuous trajectory and costs what a fresh solve from that state costs.
    from rpoplan.convex import build_model

    sc = rpoplan.load_scenario(KEEP_OUT)
    zone = sc.extensions["keep_out"][0]
    model = build_model(sc, "min-fuel")
    model.solve()
    for scale in (1.05, 1.0):  # (at 0.9 even a fresh iteration needs more than its 30 rounds: warned)
        s1 = np.asarray(sc.s0) * scale
        again = model.resolve(s0=s1)
        fresh = build_model(sc.with_initial_state(s1), "min-fuel").solve()
        c = again.info.keep_out[0]
        assert c.ok and c.proven and _dense_factor(again, zone) >= 1.0 - 1e-6
        assert abs(again.objective - fresh.objective) <= 1e-6 * fresh.objective


@st.composite
def random_keep_out(draw):
    """Over-actuated plans (4 three-axis burns, full final state) and an ellipsoid about a point of the
    unconstrained path, with random semi-axes and orientation."""
    d = _toml(KEEP_OUT)
    d["initial"]["state"] = [draw(st.floats(-3000, -800)), draw(st.floats(-300, 300)), draw(st.floats(-500, 500)),
                             0.0, 0.0, 0.0]
    d["constraint"][0].update(x=draw(st.floats(800, 3000)), z=draw(st.floats(-500, 500)))
    q, _ = np.linalg.qr(np.array([[draw(st.floats(-1, 1)) for _ in range(3)] for _ in range(3)]) + 2 * np.eye(3))
    axes = [draw(st.floats(150, 500)) for _ in range(3)]
    centre = [draw(st.floats(-200, 200)) for _ in range(3)]
    d["keep_out"] = [{"name": "zone", "semi_axes": axes, "centre": centre, "axes": q.T.tolist()}]
    return d


@given(random_keep_out())
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_the_convex_iteration_ends_outside_the_ellipsoid_at_no_less_cost(d):
    sc = Scenario.from_dict(d)
    zone = sc.extensions["keep_out"][0]
    free = rpoplan.solve(_without_zones(sc), method="min-fuel")
    plan = rpoplan.solve(sc, method="min-fuel")
    c = plan.info.keep_out[0]
    assert c.ok and c.proven
    assert _dense_factor(plan, zone) >= 1.0 - 1e-6
    assert plan.objective >= free.objective * (1 - 1e-7)


# ---------------------------------------------------------------- passive abort safety
def test_the_bundled_approach_is_not_passively_safe_when_its_braking_burn_is_missed():
    plan = rpoplan.solve(ABORT)
    s = plan.info.safety
    assert not s.safe and [c.label for c in s.failing] == ["TPF missed"]
    f = s.failing[0]
    # The drift from just before TPF, evaluated independently: Φ(t, t_k) of the model applied to the
    # pre-burn state from the plan's own trajectory, densely.
    sc = plan.scenario
    tk = plan.burns[1].time
    pre = plan.trajectory(times=[tk]).states[0].copy()
    pre[3:] -= plan.burns[1].dv
    t = np.linspace(tk, tk + s.horizon, 400_001)
    r = (sc.model.stm(t, tk) @ pre)[:, :3]
    rho = np.linalg.norm(r, axis=1)
    assert f.range == pytest.approx(rho.min(), rel=1e-7)
    assert abs(f.time - t[np.argmin(rho)]) <= 2 * (t[1] - t[0]) + 1e-6 * s.horizon
    zone = sc.extensions["keep_out"][0]
    assert f.worst.factor == pytest.approx(zone.factor(r).min(), rel=1e-7)
    assert f.worst.margin < 0
    text = plan.summary()
    assert "NOT safe: TPF missed" in text


def test_enforced_passive_safety_is_safe():
    d = _toml(ABORT)
    mid = {"name": "MID", "after": "TPI", "degrees": 100.0, "components": ["x", "y", "z"]}
    d["burn"] = [d["burn"][0], mid, {**d["burn"][1], "after": "MID", "degrees": 100.0}]
    d["safety"]["enforce"] = True
    plan = rpoplan.solve(Scenario.from_dict(d), method="min-fuel")
    s = plan.info.safety
    assert s.safe and s.rounds >= 1
    for c in s.cases:  # each drift checked densely, independently of the proof
        zone = plan.scenario.extensions["keep_out"][0]
        b = next(b for b in plan.burns if b.name == c.burn)
        pre = plan.trajectory(times=[b.time]).states[0].copy()
        pre[3:] -= b.dv
        t = np.linspace(b.time, b.time + s.horizon, 100_001)
        assert zone.factor((plan.scenario.model.stm(t, b.time) @ pre)[:, :3]).min() >= 1 - 1e-6


def test_keep_out_and_safety_tables_name_the_field_and_the_fix():
    d = _toml(ABORT)
    bad = [({"keep_out": [{"name": "k", "radius": -1.0}]}, "keep_out[0].radius"),
           ({"keep_out": [{"name": "k", "radius": 1.0, "semi_axes": [1, 1, 1]}]}, "keep_out[0]"),
           ({"keep_out": [{"name": "k", "radius": 1.0, "axes": [[1, 0, 0], [1, 0, 0], [0, 0, 1]]}]}, "keep_out[0].axes"),
           ({"keep_out": [{"name": "k", "radious": 1.0}]}, "keep_out[0].radious"),
           ({"safety": {"horizon_revolutions": 0.0}}, "safety.horizon_revolutions"),
           ({"safety": {"horizon": 100.0, "zones": ["keep-out spere"]}}, "safety.zones[0]"),
           ({"safety": {"horizon": 100.0, "enforce": "yes"}}, "safety.enforce")]
    for patch, field in bad:
        with pytest.raises(rpoplan.ScenarioError) as e:
            Scenario.from_dict({**d, **patch})
        assert e.value.field == field, (patch, e.value)
    with pytest.raises(rpoplan.ScenarioError, match="did you mean 'keep-out sphere'"):
        Scenario.from_dict({**d, "safety": {"horizon": 100.0, "zones": ["keep-out spere"]}})


# ---------------------------------------------------------------- e/i-vector separation
from rpoplan.safety import ei_vectors


@given(st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6), st.floats(0.0, 2 * np.pi),
       st.floats(-0.05, 0.05))
@settings(max_examples=200, deadline=None)
def test_the_guaranteed_radial_normal_distance_is_at_most_the_true_minimum(v, u, drift):
    """Random relative orbits about a circular target: the guarantee never exceeds the minimum range over
    a revolution (dense CW propagation), and the e/i vectors give the state back through D'Amico's forward
    map (written here from the paper, not from the inverse)."""
    n, a = 2 * np.pi / 5400.0, 6_778_137.0
    rng = 1000.0
    s = np.array([v[0] * rng, v[1] * rng, v[2] * rng, v[3] * rng * n, v[4] * rng * n, v[5] * rng * n])
    s[3] += drift * s[2] * n  # a range of along-track drifts
    da, dl, de, di, g = ei_vectors(s, u, n, a)
    cu, su = np.cos(u), np.sin(u)
    R = a * (da - de[0] * cu - de[1] * su)
    T = a * (dl + 2 * de[0] * su - 2 * de[1] * cu)
    N = a * (di[0] * su - di[1] * cu)
    Rd = a * n * (de[0] * su - de[1] * cu)
    Td = a * n * (-1.5 * da + 2 * (de[0] * cu + de[1] * su))
    Nd = a * n * (di[0] * cu + di[1] * su)
    back = np.array([T, -N, -R, Td, -Nd, -Rd])
    assert np.allclose(back, s, rtol=0, atol=1e-9 * rng)
    model = rpoplan.dynamics.CWModel(n)
    t = np.linspace(0.0, 5400.0, 20_001)
    r = (model.stm(t, 0.0) @ s)[:, :3]
    rho = np.linalg.norm(r, axis=1)
    assert g <= rho.min() * (1 + 1e-9) + 1e-9 * rng
    rn = np.linalg.norm(r[:, 1:], axis=1)  # the radial–normal part, y and z
    assert g <= rn.min() * (1 + 1e-9) + 1e-9 * rng


def test_parallel_e_i_vectors_guarantee_their_common_size():
    # δe ∥ δi, |δe| = |δi| = 1e-4, δa = 0: the radial–normal motion is a circle of radius a·1e-4.
    n, a, u = 2 * np.pi / 5400.0, 7_000_000.0, 0.3
    de = di = 1e-4 * np.array([np.cos(0.7), np.sin(0.7)])
    cu, su = np.cos(u), np.sin(u)
    R, T, N = a * (-de[0] * cu - de[1] * su), a * (2 * de[0] * su - 2 * de[1] * cu), a * (di[0] * su - di[1] * cu)
    Rd, Td, Nd = a * n * (de[0] * su - de[1] * cu), 2 * a * n * (de[0] * cu + de[1] * su), a * n * (di[0] * cu + di[1] * su)
    *_, g = ei_vectors([T, -N, -R, Td, -Nd, -Rd], u, n, a)
    assert g == pytest.approx(a * 1e-4, rel=1e-12)
    assert "e/i separation" in rpoplan.solve(PROBLEMS / "safety-keep-out-ellipsoid.toml", method="min-fuel").summary()


def _two_body_min_range(sc, t0, s_lvlh, horizon, n_out=20_001):
    """Minimum range of a free drift flown in two-body dynamics (chaser and target integrated inertially,
    the relative state put on the circular target's LVLH axes at t0): independent of the linear model."""
    from scipy.integrate import solve_ivp

    mu = 3.986004418e14
    n = sc.omega
    a = (mu / n**2) ** (1 / 3)
    th = n * t0
    xh, yh, zh = np.array([-np.sin(th), np.cos(th), 0.0]), np.array([0.0, 0.0, -1.0]), -np.array([np.cos(th), np.sin(th), 0.0])
    C = np.column_stack([xh, yh, zh])
    r_lv, v_lv = np.asarray(s_lvlh[:3]), np.asarray(s_lvlh[3:])
    w = np.array([0.0, -n, 0.0])  # the frame's rate in LVLH (about −y = the orbit normal)
    rt, vt = -a * zh, a * n * xh
    rc, vc = rt + C @ r_lv, vt + C @ (v_lv + np.cross(w, r_lv))

    def f(t, y):
        out = np.empty(12)
        for k in (0, 6):
            r = y[k:k + 3]
            out[k:k + 3], out[k + 3:k + 6] = y[k + 3:k + 6], -mu * r / np.linalg.norm(r) ** 3
        return out

    t = np.linspace(0.0, horizon, n_out)
    sol = solve_ivp(f, (0.0, horizon), np.concatenate([rt, vt, rc, vc]), t_eval=t, rtol=1e-12, atol=1e-6,
                    method="DOP853")
    rho = np.linalg.norm(sol.y[6:9] - sol.y[0:3], axis=0)
    return float(rho.min()), float(rho.max()), a


def test_abort_minimum_distances_agree_with_two_body_drifts():
    plan = rpoplan.solve(ABORT)
    sc = plan.scenario
    s = plan.info.safety
    for c in s.cases:
        b = next(b for b in plan.burns if b.name == c.burn)
        pre = plan.trajectory(times=[b.time]).states[0].copy()
        pre[3:] -= b.dv
        truth, rmax, a = _two_body_min_range(sc, b.time, pre, s.horizon)
        # The linear model's error over the drift: the neglected second-order acceleration ~ (3/2) n² ρ²/a,
        # integrated twice over the horizon.
        expected = 1.5 * sc.omega**2 * rmax**2 / a * s.horizon**2 / 2
        assert abs(truth - c.range) <= expected, (c, truth, expected)
        assert abs(truth - c.range) <= 0.05 * c.range  # and the verdict stands: still deep inside the sphere
