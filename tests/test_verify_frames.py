"""Relative frames ↔ inertial: round trips, geometry by hand, impulse axes, CW agreement to second order."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpoplan import ScenarioError, cw_stm
from rpoplan._units import MU_EARTH, R_EARTH
from rpoplan.verify import (
    FRAMES,
    CircularOrbit,
    TruthModel,
    impulse_axes,
    inertial_to_lvc,
    lvc_to_inertial,
    target_state,
)

ORBIT = CircularOrbit.from_period(5400.0, epoch=1000.0)  # the paper's 90-min orbit
R, W = ORBIT.radius, ORBIT.omega

# LVC states up to ±500 km downrange, ±50 km cross-track/radial, ±50 m/s.
lvc_states = st.tuples(
    st.floats(-5e5, 5e5), st.floats(-5e4, 5e4), st.floats(-5e4, 5e4),
    st.floats(-50, 50), st.floats(-50, 50), st.floats(-50, 50),
).map(np.array)


@pytest.mark.parametrize("frame", FRAMES)
@settings(max_examples=60, deadline=None)
@given(s=lvc_states, t=st.floats(0.0, 1e5))
def test_lvc_inertial_round_trip(frame, s, t):
    X = lvc_to_inertial(ORBIT, t, s, frame)
    s2 = inertial_to_lvc(ORBIT, t, X, frame)
    # 1e-9 relative to the state (plus a 1e-9 m / m/s floor for states near zero).
    assert np.allclose(s2, s, rtol=0, atol=1e-9 * (np.linalg.norm(s) + 1.0))
    X2 = lvc_to_inertial(ORBIT, t, s2, frame)
    assert np.allclose(X2[:3], X[:3], rtol=0, atol=1e-9 * np.linalg.norm(X[:3]))
    assert np.allclose(X2[3:], X[3:], rtol=0, atol=1e-9 * np.linalg.norm(X[3:]))


@pytest.mark.parametrize("frame", FRAMES)
def test_round_trip_vectorised_and_near_target(frame):
    # Near the target the relative precision survives: no R − r differences of large numbers.
    s = np.array([[1e-3, -2e-3, 3e-3, 1e-6, 2e-6, -3e-6], [0.5, 0.1, -0.2, 1e-3, 0, 0]])
    t = np.array([10.0, 20000.0])
    back = inertial_to_lvc(ORBIT, t, lvc_to_inertial(ORBIT, t, s, frame), frame)
    # Absolute: an inertial position of 6.65e6 m carries ~1e-9 m.
    assert np.allclose(back, s, rtol=0, atol=5e-9)


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("t", [0.0, 1000.0, 3333.3, 54321.0])
def test_chaser_at_target_has_zero_relative_state(frame, t):
    s = inertial_to_lvc(ORBIT, t, target_state(ORBIT, t), frame)
    assert np.all(np.abs(s) <= 1e-12)
    assert np.allclose(lvc_to_inertial(ORBIT, t, np.zeros(6), frame), target_state(ORBIT, t), rtol=1e-15, atol=1e-8)


def test_target_state_is_the_circular_orbit():
    t = np.linspace(0, 2 * ORBIT.period, 7)
    X = target_state(ORBIT, t)
    assert np.allclose(np.linalg.norm(X[:, :3], axis=1), R, rtol=1e-15)
    assert np.allclose(np.linalg.norm(X[:, 3:], axis=1), math.sqrt(MU_EARTH / R), rtol=1e-14)
    assert np.allclose(X[:, 2], 0) and np.allclose(X[:, 5], 0)
    # Angular momentum along +Z: the inertial Z axis is the orbit normal ĥ (y = −ĥ).
    assert np.all(np.cross(X[:, :3], X[:, 3:])[:, 2] > 0)


def _inertial_circular(radius, angle):
    """Inertial state of a point on a prograde circular orbit in the target's plane, by hand."""
    v = math.sqrt(MU_EARTH / radius)
    return np.array([radius * math.cos(angle), radius * math.sin(angle), 0.0,
                     -v * math.sin(angle), v * math.cos(angle), 0.0])


def test_curvilinear_geometry_by_hand():
    t = 1000.0 + 123.0  # u = ω·123 s
    u = W * 123.0
    # Same orbit, 0.05 rad ahead: pure arc length, no relative motion.
    s = inertial_to_lvc(ORBIT, t, _inertial_circular(R, u + 0.05), "curvilinear")
    assert np.allclose(s, [R * 0.05, 0, 0, 0, 0, 0], atol=1e-7)
    # 10 km lower circular orbit, 0.01 rad behind: z = 10 km, ẋ = R (n_c − ω), ż = 0.
    rc = R - 1e4
    s = inertial_to_lvc(ORBIT, t, _inertial_circular(rc, u - 0.01), "curvilinear")
    n_c = math.sqrt(MU_EARTH / rc**3)
    assert np.allclose(s, [-R * 0.01, 0, 1e4, R * (n_c - W), 0, 0], atol=1e-7)
    # Rectilinear sees the same lower point with x = r_c sin Δλ, z = R − r_c cos Δλ.
    s = inertial_to_lvc(ORBIT, t, _inertial_circular(rc, u - 0.01), "rectilinear")
    assert s[0] == pytest.approx(-rc * math.sin(0.01), abs=1e-7)
    assert s[2] == pytest.approx(R - rc * math.cos(0.01), abs=1e-7)


def test_cross_track_sign_is_minus_orbit_normal():
    t = 1000.0
    X = target_state(ORBIT, t)
    X[2] = -100.0  # 100 m below the plane along −Z = −ĥ → y = +100 m
    for frame in FRAMES:
        s = inertial_to_lvc(ORBIT, t, X, frame)
        assert s[1] == pytest.approx(100.0 if frame == "rectilinear" else R * math.asin(100.0 / math.hypot(R, 100.0)),
                                     abs=1e-8)
        assert s[2] == pytest.approx(R - math.hypot(R, 100.0) if frame == "curvilinear" else 0.0, abs=1e-8)


@pytest.mark.parametrize("frame", FRAMES)
def test_impulse_axes(frame):
    t = 2000.0
    s = np.array([-3e5, 2e4, 1e4, 1.0, 2.0, 3.0])
    X = lvc_to_inertial(ORBIT, t, s, frame)
    M = impulse_axes(ORBIT, t, X, frame)
    assert np.allclose(M.T @ M, np.eye(3), atol=1e-15)
    assert np.allclose(np.cross(M[:, 2], M[:, 0]), M[:, 1], atol=1e-15)  # y = z × x
    if frame == "curvilinear":
        # Chaser-local: z down the chaser's radius, x horizontal and ⟂ to the target's orbit normal.
        assert np.allclose(M[:, 2], -X[:3] / np.linalg.norm(X[:3]), atol=1e-15)
        hxr = np.cross([0.0, 0.0, 1.0], X[:3])
        assert np.allclose(M[:, 0], hxr / np.linalg.norm(hxr), atol=1e-15)
    else:
        T = target_state(ORBIT, t)
        assert np.allclose(M[:, 2], -T[:3] / R, atol=1e-15)
        assert np.allclose(M[:, 0], T[3:] / np.linalg.norm(T[3:]), atol=1e-15)
    # A curvilinear impulse changes (ẋ, ẏ, ż) by (R/(r cos φ), R/r, 1)·Δv; rectilinear by exactly Δv.
    dv = np.array([0.3, -0.2, 0.1])
    X2 = X.copy()
    X2[3:] += M @ dv
    ds = inertial_to_lvc(ORBIT, t, X2, frame) - s
    if frame == "rectilinear":
        assert np.allclose(ds, [0, 0, 0, *dv], atol=1e-9)
    else:
        r, phi = R - s[2], s[1] / R
        assert np.allclose(ds, [0, 0, 0, R / (r * math.cos(phi)) * dv[0], R / r * dv[1], dv[2]], atol=1e-9)


@pytest.mark.parametrize("frame", FRAMES)
def test_free_drift_agrees_with_cw_to_second_order(frame):
    # Truth − CW after 0.4 orbit of coasting from ε·d scales as ε²: fit the log-log slope.
    tm = TruthModel(ORBIT, frame=frame)
    d = np.array([1.0, 0.5, -0.4, 1e-3, -5e-4, 8e-4])  # 1 km-scale position, 1 m/s-scale velocity per ε
    tau = 0.4 * ORBIT.period
    eps = np.array([100.0, 300.0, 1000.0, 3000.0, 10000.0])
    err = []
    for e in eps:
        s0 = e * d
        truth = tm.propagate(1000.0, s0, [1000.0 + tau]).states[0]
        cw = cw_stm(W, tau) @ s0
        err.append(np.linalg.norm(truth[:3] - cw[:3]))
    slope = np.polyfit(np.log(eps), np.log(err), 1)[0]
    assert slope == pytest.approx(2.0, abs=0.05)
    # And it is small: ε/R ≈ 1.5e-4 at ε = 1 km, times O(10) coefficients from (ωτ)² ≈ 6.3.
    assert err[2] / (1000.0 * np.linalg.norm(d[:3])) < 1e-2


def test_orbit_inside_the_earth_is_rejected():
    with pytest.raises(ScenarioError, match="inside the body") as ei:
        CircularOrbit(radius=6.0e6)
    assert ei.value.field == "target.radius"
    with pytest.raises(ScenarioError, match="inside the body"):
        CircularOrbit.from_period(4000.0)  # a 4000-s orbit has R ≈ 5.4e6 m < R_EARTH
    with pytest.raises(ScenarioError, match="> 0"):
        CircularOrbit.from_mean_motion(-1e-3)
    with pytest.raises(ScenarioError, match="number"):
        CircularOrbit(radius="big")
    assert CircularOrbit(radius=R_EARTH + 1.0).radius > R_EARTH


def test_bad_frame_is_rejected():
    with pytest.raises(ScenarioError, match="curvilinear") as ei:
        lvc_to_inertial(ORBIT, 0.0, np.zeros(6), "lvlh")
    assert ei.value.field == "frame"
    with pytest.raises(ScenarioError, match="frame"):
        TruthModel(ORBIT, frame="cartesian")
    with pytest.raises(ScenarioError, match="domain"):
        lvc_to_inertial(ORBIT, 0.0, np.array([0, 0, 2 * R, 0, 0, 0]), "curvilinear")


@pytest.mark.parametrize("frame", FRAMES)
def test_relative_acceleration_is_the_truth_models(frame):
    from rpoplan import pva
    from rpoplan.verify import relative_acceleration

    tm = TruthModel(ORBIT, frame=frame)
    s = np.array([-3e5, 2e4, 1e4, 5.0, -3.0, 2.0])
    h = 0.5
    st = tm.propagate(0.0, s, h * np.arange(5)).states
    # 4th-order one-sided difference of the propagated velocity (truncation ~h⁴ ω⁵ v ≈ 1e-15 m/s²).
    fd = (-25 * st[0, 3:] + 48 * st[1, 3:] - 36 * st[2, 3:] + 16 * st[3, 3:] - 3 * st[4, 3:]) / (12 * h)
    assert np.allclose(relative_acceleration(ORBIT, s, frame), fd, rtol=0, atol=1e-11)
    # Near the target it tends to the CW rows PVA · s (eq. 10), with a second-order remainder.
    small = 1e-3 * s
    lin = pva(W) @ small
    assert np.allclose(relative_acceleration(ORBIT, small, frame), lin, rtol=0, atol=1e-3 * np.abs(lin).max())
