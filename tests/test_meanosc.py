"""The first-order J2 mean ↔ osculating map and the J2 models initialised through it.

The J2 trajectories here are integrated from the absolute equations of motion with the J2 acceleration written
from the potential in spherical form (∂U/∂r and ∂U/∂φ of U = −(μ/r)[1 − J2 (a_e/r)² P₂(sin φ)], rotated to
Cartesian), not the Cartesian closed form of the code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from rpoplan.dynamics import CWModel, KoenigModel, SSModel
from rpoplan.dynamics._meanosc import (elements_to_rv, mean_to_osculating, osculating_lvlh_map, osculating_to_mean,
                                       rv_to_elements)
from rpoplan.verify import CircularOrbit, TruthModel
from rpoplan.verify._forces import Perturbations

MU = 3.986004418e14
J2_ = 1.0826266835532e-3  # EGM96, typed from the source
RE = 6378136.3


def _j2_rhs(t, X):
    r = X[:3]
    R = math.sqrt(r @ r)
    sphi = r[2] / R
    # U = −μ/r + μ J2 a_e² P₂(sin φ)/r³, P₂(s) = (3s² − 1)/2: the radial and latitudinal derivatives.
    dUdr = MU / R**2 - 3.0 * MU * J2_ * RE**2 * (1.5 * sphi**2 - 0.5) / R**4
    dUdphi = MU * J2_ * RE**2 * 3.0 * sphi * math.sqrt(1.0 - sphi**2) / R**3
    rh = r / R
    zh = np.array([0.0, 0.0, 1.0])
    eph = (zh - sphi * rh) / math.sqrt(1.0 - sphi**2)  # unit vector of increasing latitude
    acc = -dUdr * rh - dUdphi / R * eph
    return np.concatenate([X[3:], acc])


def _round_trip_error(el, j2, long_period=True):
    """|state(osc → mean → osc) − state(osc)|, m."""
    back = mean_to_osculating(osculating_to_mean(el, j2=j2, long_period=long_period), j2=j2, long_period=long_period)
    return float(np.linalg.norm(elements_to_rv(back, MU)[:3] - elements_to_rv(el, MU)[:3]))


@settings(max_examples=40, deadline=None)
@given(alt=st.floats(300e3, 2000e3), e=st.floats(0.0, 0.3), i=st.floats(5.0, 175.0),
       node=st.floats(-math.pi, math.pi), om=st.floats(-math.pi, math.pi), M=st.floats(-math.pi, math.pi),
       long_period=st.booleans())
def test_round_trip_is_second_order_in_j2(alt, e, i, node, om, M, long_period):
    # With the long-period terms: away from the critical inclinations (63.4°, 116.6°), where they are singular;
    # the short-period map is regular at every inclination.
    if long_period and min(abs(i - 63.435), abs(i - 116.565)) < 4.0:
        return
    a = (6378137.0 + alt) / (1.0 - e)  # perigee above 300 km
    el = (a, e, math.radians(i), node, om, M)
    e1, e2 = _round_trip_error(el, 4 * J2_, long_period), _round_trip_error(el, 2 * J2_, long_period)
    if e1 < 1e-6 * a * (4 * J2_) ** 2:  # a configuration where the second-order term vanishes: nothing to scale
        return
    # Error ∝ J2²: halving J2 divides it by 4 (the O(J2³) remainder allows ±20% at 4 × J2).
    assert 4.0 * 0.8 < e1 / e2 < 4.0 * 1.2, (e1, e2)
    # And it is second order: well below the first-order size of the map itself (J2 a).
    assert e1 < 0.05 * (4 * J2_) * a


@pytest.mark.parametrize("e, inc, long_period", [(0.001, 51.6, True), (0.05, 43.0, True), (0.0, 97.4, True),
                                                 (0.3, 28.5, True), (0.001, 51.6, False), (0.1, 63.435, False)])
def test_mean_elements_are_constant_along_a_j2_trajectory(e, inc, long_period):
    a = (6378137.0 + 500e3) / (1.0 - e)
    el_mean = (a, e, math.radians(inc), 0.3, 1.0, 0.5)
    X0 = elements_to_rv(mean_to_osculating(el_mean, long_period=long_period), MU)
    T = 2 * math.pi * math.sqrt(a**3 / MU)
    ts = np.linspace(0.0, 3 * T, 181)
    sol = solve_ivp(_j2_rhs, (0.0, ts[-1]), X0, method="DOP853", rtol=1e-12, atol=1e-6, t_eval=ts)
    osc = np.array([rv_to_elements(x, MU) for x in sol.y.T])
    mean = np.array([osculating_to_mean(o, long_period=long_period) for o in osc])
    # The osculating a oscillates by kilometres (O(J2 a)); the mean a is constant to O(J2² a) (measured ≥ 600×).
    assert np.ptp(osc[:, 0]) > 5e3
    assert np.ptp(mean[:, 0]) * 50.0 < np.ptp(osc[:, 0])
    assert np.ptp(mean[:, 2]) * 50.0 < np.ptp(osc[:, 2])  # inclination
    # The mean node and argument of latitude drift at the secular rates (written here from the textbook).
    p = a * (1 - e * e)
    n = math.sqrt(MU / a**3)
    k = 0.75 * n * J2_ * (RE / p) ** 2
    ci = math.cos(math.radians(inc))
    node_dot = -2 * k * ci
    lam_dot = n + k * (5 * ci * ci - 1) + k * math.sqrt(1 - e * e) * (3 * ci * ci - 1)  # ω̇ + Ṁ
    lam = np.unwrap(mean[:, 4] + mean[:, 5])
    node = np.unwrap(mean[:, 3])
    # O(J2²) residuals over 3 revolutions: the secular J2 terms are ~1e-3 of the rates, their error ≪ that.
    assert np.max(np.abs(node - node[0] - node_dot * ts)) < 0.02 * abs(node_dot) * ts[-1] + 2e-6
    assert np.max(np.abs(lam - lam[0] - lam_dot * ts)) < 0.02 * k * ts[-1] + 2e-6


def test_zero_j2_is_the_identity():
    el = (7.0e6, 0.1, 0.9, 0.2, 0.3, 0.4)
    assert mean_to_osculating(el, j2=0.0) == el
    assert osculating_to_mean(el, j2=0.0) == el
    np.testing.assert_array_equal(osculating_lvlh_map(el, MU, j2=0.0), np.eye(6))


@pytest.mark.parametrize("e", [0.0, 0.01, 0.2])
def test_elements_state_round_trip(e):
    el = (7.2e6, e, 1.1, 0.4, 0.7 if e else 0.0, 2.0)
    back = rv_to_elements(elements_to_rv(el, MU), MU)
    np.testing.assert_allclose(elements_to_rv(back, MU), elements_to_rv(el, MU), rtol=0, atol=1e-6)


def test_map_is_regular_at_zero_eccentricity():
    # A circular mean orbit: ω is arbitrary, only ω + M counts (Lyddane's form is regular there).
    states = [elements_to_rv(mean_to_osculating((6.9e6, 0.0, 0.9, 0.3, om, 0.7 - om)), MU) for om in (0.0, 1.0, 2.5)]
    np.testing.assert_allclose(states[1], states[0], rtol=0, atol=1e-6)
    np.testing.assert_allclose(states[2], states[0], rtol=0, atol=1e-6)


# -- the J2 models initialised from osculating states -----------------------------------------------------------

R500 = 6378137.0 + 500e3


def _formation_errors(u0, s0):
    """|Δr| after 10 revolutions in the J2 truth of the SS, Koenig and CW predictions, m."""
    orbit = CircularOrbit(R500)
    n = orbit.omega
    i = math.radians(51.6)
    tm = TruthModel(orbit, frame="rectilinear", perturbations=Perturbations(("j2",), inclination=i, node_angle=u0))
    times = np.array([0.0, 10 * orbit.period])
    x = tm.propagate(0.0, np.asarray(s0, float), times).states[-1, :3]
    models = (SSModel(n, R500, i, theta_ref=u0, osculating=True),
              KoenigModel(R500, 0.0, i, orbit.mu, theta_ref=u0, osculating=True), CWModel(n))
    return [float(np.linalg.norm(x - (m.stm(times[-1], 0.0) @ np.asarray(s0, float))[:3])) for m in models]


@pytest.mark.parametrize("u0", [0.0, 1.0])
@pytest.mark.parametrize("kind", ["ellipse", "cross-track velocity"])
def test_koenig_from_osculating_states_predicts_the_j2_truth(u0, kind):
    n = math.sqrt(MU / R500**3)
    s0 = [0, 0, 500.0, 2 * n * 500.0, 0, 0] if kind == "ellipse" else [0, 0, 0, 0, 1000.0 * n, 0]
    ss, kg, cw = _formation_errors(u0, s0)
    # Measured: CW/Koenig 72, 19 (ellipse), 13, 5.8 (cross-track velocity); the floor is the nonlinearity of the
    # 1-km formation (tens of metres for CW's, 3–14 m for Koenig's).
    assert kg < 20.0
    assert cw > 5.0 * kg


def test_koenig_cross_track_offset_10x_better_than_cw():
    ss, kg, cw = _formation_errors(1.0, [0, 1000.0, 0, 0, 0, 0])
    assert cw > 10.0 * kg  # measured 562 m against 13 m (42×)
    assert ss < 0.5 * cw   # SS's differential nodal drift (measured 238 m)


@pytest.mark.parametrize("u0, truth", [(0.0, 1.001182), (1.0, 0.999664)])
def test_koenig_no_drift_condition_follows_the_phase(u0, truth):
    """The no-drift ẋ₀/(2n z₀) of a radial offset in the J2 truth (measured in benchmarks/bench_perturbations.py over
    10 revolutions: 1.001182 at the node, 0.999664 one radian later) is the osculating model's to 3e-5; fed
    osculating states as mean ones the model gives one value whatever the phase."""
    n = math.sqrt(MU / R500**3)
    T = 2 * math.pi / n
    i = math.radians(51.6)
    P = KoenigModel(R500, 0.0, i, MU, theta_ref=u0, osculating=True).stm(10 * T, 0.0)
    assert abs(-P[0, 2] / P[0, 3] / (2 * n) - truth) < 3e-5
    P0 = KoenigModel(R500, 0.0, i, MU, theta_ref=u0).stm(10 * T, 0.0)
    assert abs(-P0[0, 2] / P0[0, 3] / (2 * n) - truth) > 2e-4


@settings(max_examples=15, deadline=None)
@given(t1=st.floats(-6000.0, 6000.0), t2=st.floats(-6000.0, 6000.0), t3=st.floats(-6000.0, 6000.0),
       which=st.sampled_from(["ss", "koenig"]))
def test_osculating_models_compose_and_invert(t1, t2, t3, which):
    n = math.sqrt(MU / R500**3)
    i = math.radians(51.6)
    m = (SSModel(n, R500, i, theta_ref=0.3, osculating=True) if which == "ss"
         else KoenigModel(R500, 0.01, i, MU, theta_ref=0.3, osculating=True))
    # Nondimensional: positions in R500, velocities in n R500.
    S = np.diag([1.0, 1.0, 1.0, 1.0 / n, 1.0 / n, 1.0 / n])
    A = S @ (m.stm(t3, t2) @ m.stm(t2, t1)) @ np.linalg.inv(S)
    B = S @ m.stm(t3, t1) @ np.linalg.inv(S)
    np.testing.assert_allclose(A, B, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(m.stm(t1, t1), np.eye(6))


@pytest.mark.parametrize("which", ["ss", "koenig"])
def test_osculating_models_at_zero_j2_are_the_plain_ones(which):
    n = math.sqrt(MU / R500**3)
    i = math.radians(51.6)
    if which == "ss":
        a, b = SSModel(n, R500, i, j2=0.0, osculating=True), SSModel(n, R500, i, j2=0.0)
    else:
        a, b = KoenigModel(R500, 0.1, i, MU, j2=0.0, osculating=True), KoenigModel(R500, 0.1, i, MU, j2=0.0)
    np.testing.assert_array_equal(a.stm(3000.0, 100.0), b.stm(3000.0, 100.0))


def test_scenario_models_are_osculating():
    from rpoplan.scenario import Scenario

    for dyn in ("schweighart-sedwick", "koenig-j2"):
        sc = Scenario.from_dict({
            "name": "x", "length_unit": "km", "target": {"altitude": 500.0, "i_deg": 51.6, "dynamics": dyn},
            "initial": {"time": 0.0, "state": [-1.0, 0, 0, 0, 0, 0]},
            "burn": [{"name": "B1", "time": 0.0, "components": ["x", "y", "z"]},
                     {"name": "B2", "after": "B1", "revolutions": 1.25, "components": ["x", "y", "z"]}],
            "constraint": [{"at": "B2", "x": 0.0, "y": 0.0, "z": 0.0}]})
        assert sc.target.model.osculating


def test_osculating_koenig_is_first_order_in_j2_at_the_critical_inclination():
    """The models' map (short-period terms only) is regular at i = 63.4°: the osculating Koenig STM departs from the
    Keplerian one (Yamanaka–Ankersen's) linearly in J2 (with the long-period terms, 1/(1 − 5cos²i) makes it O(1))."""
    from rpoplan.dynamics import YAModel

    a, e, i = (6378137.0 + 500e3) / 0.9, 0.1, math.radians(63.4)
    n = math.sqrt(MU / a**3)
    S = np.diag([1.0, 1.0, 1.0, 1.0 / n, 1.0 / n, 1.0 / n])
    t = 1.25 * 2 * math.pi / n
    ya = S @ YAModel(a, e, MU).stm(t, 0.0) @ np.linalg.inv(S)
    d = [np.abs(S @ KoenigModel(a, e, i, MU, j2=f * J2_, osculating=True).stm(t, 0.0) @ np.linalg.inv(S) - ya).max()
         for f in (1.0, 0.5)]
    assert d[0] < 0.5  # measured 0.13 (in units of the orbit radius and n × radius)
    assert 1.8 < d[0] / d[1] < 2.2


def test_koenig_needs_no_more_corrections_than_cw_on_the_numerical_example():
    """verify --iterate in the scenario's J2 + drag truth (measured: CW 5, Koenig 5, Schweighart–Sedwick 5;
    docs/perturbations.md)."""
    import copy
    import tomllib

    from rpoplan.scenario import Scenario
    from rpoplan.verify import iterate

    from conftest import PROBLEMS

    with (PROBLEMS / "perturbed-leo-numerical-example.toml").open("rb") as fh:
        doc = tomllib.load(fh)
    counts = {}
    for dyn in ("cw", "koenig-j2"):
        d = copy.deepcopy(doc)
        d["target"]["dynamics"] = dyn
        counts[dyn] = iterate(Scenario.from_dict(d)).iterations
    assert counts["koenig-j2"] <= counts["cw"]
