"""The two-body truth model about an elliptic target: its orbit and frames, second-order agreement of the
Yamanaka–Ankersen prediction, the truth acceleration, verification and iterative targeting."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpoplan import Scenario, ScenarioError
from rpoplan._units import MU_EARTH
from rpoplan.dynamics import propagate
from rpoplan.exact import solve_exact
from rpoplan.verify import (
    FRAMES,
    KeplerOrbit,
    TruthModel,
    inertial_to_lvc,
    iterate,
    lvc_to_inertial,
    relative_acceleration,
    simulate_glideslope,
    target_state,
    verify,
)

ORBIT = KeplerOrbit(a=2.0e7, e=0.6, epoch=500.0, theta0=2.0)


def _scenario(e=0.5, theta_deg=40.0, sep=3000.0, frame_len="m"):
    return Scenario.from_dict({
        "name": "eccentric", "length_unit": frame_len,
        "target": {"eccentricity": e, "perigee_altitude": 600e3, "true_anomaly_deg": theta_deg},
        "initial": {"time": 0.0, "state": [-sep, 0.1 * sep, 0.05 * sep, 0.0, 0.0, 0.0]},
        "burn": [{"name": "B1", "time": 0.0, "components": ["x", "y", "z"]},
                 {"name": "B2", "after": "B1", "degrees": 150.0, "components": ["x", "y", "z"]}],
        "constraint": [{"at": "B2", **{k: 0.0 for k in ("x", "y", "z", "xdot", "ydot", "zdot")}}],
    })


def test_target_state_is_the_kepler_orbit():
    t = np.linspace(-3e4, 3e4, 11)
    X = target_state(ORBIT, t)
    r, v = X[:, :3], X[:, 3:]
    mu, a, e = ORBIT.mu, ORBIT.a, ORBIT.e
    np.testing.assert_allclose(0.5 * np.sum(v * v, 1) - mu / np.linalg.norm(r, axis=1), -mu / (2 * a), rtol=1e-13)
    np.testing.assert_allclose(np.cross(r, v)[:, 2], math.sqrt(mu * a * (1 - e * e)), rtol=1e-13)
    X0 = target_state(ORBIT, 500.0)  # true anomaly θ₀ = 2 rad from perigee (+X)
    assert math.atan2(X0[1], X0[0]) == pytest.approx(2.0, abs=1e-14)
    # The truth model's fast position is the same orbit.
    pos = TruthModel(ORBIT).target_position()
    for ti, Xi in zip(t, X):
        assert np.allclose(pos(ti), Xi[:2], rtol=0, atol=1e-7)


@pytest.mark.parametrize("frame", FRAMES)
@settings(max_examples=40, deadline=None)
@given(s=st.tuples(st.floats(-2e5, 2e5), st.floats(-3e4, 3e4), st.floats(-3e4, 3e4),
                   st.floats(-30, 30), st.floats(-30, 30), st.floats(-30, 30)).map(np.array),
       t=st.floats(-5e4, 5e4))
def test_kepler_frames_round_trip(frame, s, t):
    X = lvc_to_inertial(ORBIT, t, s, frame)
    back = inertial_to_lvc(ORBIT, t, X, frame)
    # The round trip passes through inertial coordinates of the orbit's size: rounding ~ε r (r up to the apogee).
    atol = 1e-9 * (np.linalg.norm(s) + 1.0) + 64 * np.finfo(float).eps * ORBIT.a * (1 + ORBIT.e)
    assert np.allclose(back[:3], s[:3], rtol=0, atol=atol)
    assert np.allclose(back[3:], s[3:], rtol=0, atol=atol * 1e-3)  # velocities: the rate is ≲ 1e-3 /s


@pytest.mark.parametrize("frame", FRAMES)
def test_chaser_at_the_target_is_zero_and_the_frames_agree_to_first_order(frame):
    for t in (0.0, 777.0, 12345.0):
        assert np.all(np.abs(inertial_to_lvc(ORBIT, t, target_state(ORBIT, t), frame)) <= 1e-8)
    # Curvilinear and rectilinear differ at second order in the separation.
    s = np.array([4e3, -1e3, 2e3, 2.0, 1.0, -3.0])
    d = [np.abs(inertial_to_lvc(ORBIT, 900.0, lvc_to_inertial(ORBIT, 900.0, k * s, "curvilinear"), "rectilinear")
                - k * s).max() for k in (1.0, 0.5)]
    assert d[0] / d[1] == pytest.approx(4.0, rel=0.02)


@pytest.mark.parametrize("frame", FRAMES)
def test_truth_acceleration_is_the_derivative_of_the_truth_velocity(frame):
    tm = TruthModel(ORBIT, frame=frame)
    s0 = np.array([2e3, -500.0, 800.0, 1.0, 0.5, -0.7])
    t, h = 3000.0, 0.5
    S = tm.propagate(0.0, s0, [t - 2 * h, t - h, t, t + h, t + 2 * h]).states
    acc = (8 * (S[3, 3:] - S[1, 3:]) - (S[4, 3:] - S[0, 3:])) / (12 * h)
    np.testing.assert_allclose(relative_acceleration(ORBIT, S[2], frame, t=t), acc, rtol=0, atol=1e-9)
    with pytest.raises(ScenarioError, match="epoch t is needed"):
        relative_acceleration(ORBIT, S[2], frame)


@pytest.mark.parametrize("e", [0.1, 0.5, 0.74])
@pytest.mark.parametrize("frame", FRAMES)
def test_ya_agrees_with_the_truth_to_second_order(e, frame):
    # A 10-m separation coasting 1.3 revolutions: the linear model's error scales with separation², so
    # halving it divides the error by 4 (a first-order error in the model or the frames would give 2).
    sc = _scenario(e=e)
    tm = TruthModel.from_scenario(sc, frame=frame)
    tf = 1.3 * sc.target.period
    err, size = [], []
    for d in (10.0, 5.0):
        s0 = np.array([d, 0.3 * d, -0.5 * d, 1e-3 * d, 2e-3 * d, -1e-3 * d])
        lin = propagate(sc.model, 0.0, s0, [tf])[0]
        err.append(np.abs(tm.propagate(0.0, s0, [tf]).states[0] - lin).max())
        size.append(np.abs(lin).max())
    assert err[0] / err[1] == pytest.approx(4.0, rel=0.01)
    assert err[0] < 1e-3 * size[0]  # and small against the first-order motion


@pytest.mark.parametrize("frame", FRAMES)
def test_verify_and_iterate_an_eccentric_plan(frame):
    # The truth-model miss of a YA plan is the second-order remainder: halving the approach quarters it.
    miss = [max(abs(m.miss) for m in verify(solve_exact(_scenario(e=0.5, sep=d)), frame=frame).misses
                if m.unit == "m") for d in (3000.0, 1500.0)]
    assert miss[0] / miss[1] == pytest.approx(4.0, rel=0.05)
    it = iterate(solve_exact(_scenario(e=0.5)), frame=frame)
    assert it.converged and it.iterations <= 4
    assert max(abs(m.miss) for m in it.corrected.misses if m.unit == "m") <= 1e-3


def test_forced_ya_at_e0_verifies_like_cw(numex):
    cw = verify(solve_exact(Scenario.from_dict(numex)))
    numex["target"]["dynamics"] = "yamanaka-ankersen"
    ya = verify(solve_exact(Scenario.from_dict(numex)))
    for a, b in zip(cw.misses, ya.misses):
        assert a.miss == pytest.approx(b.miss, rel=1e-6, abs=1e-6)


def test_truth_model_of_another_target_is_refused():
    sc = _scenario(e=0.5)
    other = TruthModel(KeplerOrbit(a=sc.target.semi_major_axis, e=0.3))
    with pytest.raises(ScenarioError, match="eccentricity"):
        verify(solve_exact(sc), truth=other)


def test_glideslope_flights_refuse_eccentric_targets():
    doc = {"name": "g", "length_unit": "m", "target": {"eccentricity": 0.2, "perigee_altitude": 400e3},
           "glideslope": {"theta_deg": 90.0, "r0": 250.0, "rf": 15.0, "rdotf": 0.0}}
    with pytest.raises(ScenarioError, match="Clohessy–Wiltshire results"):
        simulate_glideslope(Scenario.from_dict(doc), "rpop")


def test_kepler_orbit_inside_the_body_is_refused():
    with pytest.raises(ScenarioError, match="perigee"):
        KeplerOrbit(a=1.0e7, e=0.5, mu=MU_EARTH)
