"""Yamanaka–Ankersen: the published matrices, CW at e = 0, the two-body variational equations, group properties,
the linearised acceleration, Kepler's equation, the [target] keys, and random eccentric scenarios solved exactly."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import rpoplan
from rpoplan import Scenario, ScenarioError
from rpoplan.assembly import assemble, controllability
from rpoplan.dynamics import YAModel, cw_stm, pva, ya_stm, ya_transformed
from rpoplan.dynamics._kepler import eccentric_from_mean, mean_from_true, true_from_eccentric, true_from_mean
from rpoplan.exact import solve_exact
from rpoplan.scenario import load_scenario

from conftest import PROBLEMS

MU = 3.986004418e14


def _nd(model, Phi):
    """Φ̃ = D Φ D⁻¹ with D = diag(1, 1, 1, 1/n, 1/n, 1/n): time in units of 1/n (lengths cancel)."""
    n = model.mean_motion
    d = np.array([1, 1, 1, 1 / n, 1 / n, 1 / n])
    return Phi * d[..., :, None] / d[..., None, :]


# ----------------------------------------------------------------------------- Orekit's published matrices
# Orekit, YamanakaAnkersenMatricesTest (development line): targetA = 18000 km, e = 0.8, θ₀ = 15°, θ = 45°,
# μ = 398600e9, t = 900 s; θ and t are independent inputs there.
OREKIT = dict(e=0.8, a=18000e3, mu=398600e9)
OREKIT_INPLANE = np.array([
    [1.0, 91.65856555, -57.61316931, 7.03989058],
    [0.0, -31.85972392, 20.71074309, -1.97740435],
    [0.0, -65.71944785, 42.42148618, -3.95480869],
    [0.0, -20.28609784, 12.4474521, -0.84853331],
])
OREKIT_OUTPLANE = np.array([[0.8660254, 0.5], [-0.5, 0.8660254]])


def test_transformed_matrices_are_orekits():
    P, Q = ya_transformed(math.radians(45.0), math.radians(15.0), 900.0, **OREKIT)
    for got, ref in ((P, OREKIT_INPLANE), (Q, OREKIT_OUTPLANE)):
        nz = ref != 0
        assert np.max(np.abs(got[nz] - ref[nz]) / np.abs(ref[nz])) <= 1e-8
        assert np.abs(got[~nz]).max(initial=0.0) <= 1e-8 * np.abs(ref).max()


def test_transform_is_orekits():
    # Position (10, 20, 30) m, velocity (2, 3, 4) m/s in LVLH_CCSDS = the papers' LVLH, x, y, z order.
    s = ya_stm(math.radians(45.0), math.radians(15.0), 900.0, **OREKIT) @ np.array([10, 20, 30, 2, 3, 4.0])
    ref = np.array([-22744.724949364987, 464.8029487831341, 8873.951448243051,
                    29.836822546829715, 2.7524908430290833, 26.418869170876388])
    np.testing.assert_allclose(s, ref, rtol=1e-9, atol=0)


# ----------------------------------------------------------------------------- Curtis via Orekit's YA test
def test_curtis_rendezvous_at_e0():
    # Orekit's YamanakaAnkersenRendezVousTest: Curtis, Orbital Mechanics for Engineering Students, ch. 7
    # (p. 332), given in QSW (x radial, y along-track, z normal): chaser at (20, 20, 20) km with
    # (−20, 20, −5) m/s, rendezvous after 8 h, n = 0.00115697 rad/s.  LVLH = (y, −z, −x) of QSW.
    q2l = np.array([[0, 1, 0], [0, 0, -1], [-1, 0, 0.0]])
    r0, v0 = q2l @ [20e3, 20e3, 20e3], q2l @ [-20.0, 20.0, -5.0]
    doc = {"name": "curtis", "length_unit": "m",
           "target": {"mean_motion": 0.00115697, "dynamics": "yamanaka-ankersen"},
           "initial": {"time": 0.0, "state": [*r0, *v0]},
           "burn": [{"name": "B1", "time": 0.0, "components": ["x", "y", "z"]},
                    {"name": "B2", "time": 8 * 3600.0, "components": ["x", "y", "z"]}],
           "constraint": [{"at": "B2", **{k: 0.0 for k in ("x", "y", "z", "xdot", "ydot", "zdot")}}]}
    sc = Scenario.from_dict(doc)
    assert isinstance(sc.model, YAModel) and sc.model.eccentricity == 0.0
    plan = solve_exact(sc)
    dv1, dv2 = (q2l.T @ b.dv for b in plan.burns)  # back to QSW
    np.testing.assert_allclose(dv1, [29.357511488321, -66.751151058767, 13.029719714205], rtol=0, atol=1e-10)
    np.testing.assert_allclose(dv2, [25.820815904441, 0.4723510587678, 24.493024130325], rtol=0, atol=1e-10)


# ----------------------------------------------------------------------------- e = 0 is CW
@pytest.mark.parametrize("theta0", [0.0, 0.3, -2.5])
def test_circular_ya_is_cw(theta0):
    m = YAModel(6778e3, 0.0, MU, t_ref=100.0, theta_ref=theta0)
    n = m.mean_motion
    t = np.linspace(-1.5, 10.0, 2001) * m.period
    for t_to, t_from in ((t, 37.0), (37.0, t), (t, t[::-1])):
        C = cw_stm(n, np.asarray(t_to) - np.asarray(t_from))
        assert np.max(np.abs(_nd(m, m.stm(t_to, t_from)) - _nd(m, C))) <= 1e-12 * max(1.0, np.abs(_nd(m, C)).max())
    np.testing.assert_allclose(m.accel_rows(t[:3]), np.broadcast_to(pva(n), (3, 3, 6)), rtol=0, atol=1e-15 * n * n)
    np.testing.assert_allclose(m.rate(t[:5]), n, rtol=1e-15)


def test_forcing_ya_at_e0_reproduces_the_cw_plan(numex):
    cw = solve_exact(Scenario.from_dict(numex))
    numex["target"]["dynamics"] = "yamanaka-ankersen"
    sc = Scenario.from_dict(numex)
    assert isinstance(sc.model, YAModel)
    ya = solve_exact(sc)
    np.testing.assert_allclose(ya.dv, cw.dv, rtol=1e-10, atol=1e-10 * np.abs(cw.dv).max())
    assert [b.time for b in ya.burns] == [b.time for b in cw.burns]


# ----------------------------------------------------------------------------- two-body variational equations
def _lvlh_jacobian(r, v):
    """(δr, δv) inertial = M (LVLH state): M = [[Eᵀ, 0], [W× Eᵀ, Eᵀ]], E the LVLH axes (rows), W = r × v/|r|²."""
    rn = np.linalg.norm(r)
    h = np.cross(r, v)
    z = -r / rn
    y = -h / np.linalg.norm(h)
    E = np.array([np.cross(y, z), y, z])
    W = h / rn**2
    Wx = np.array([[0, -W[2], W[1]], [W[2], 0, -W[0]], [-W[1], W[0], 0]])
    M = np.zeros((6, 6))
    M[:3, :3] = M[3:, 3:] = E.T
    M[3:, :3] = Wx @ E.T
    return M


def _variational(tt, y):
    """Two-body orbit and its variational equations δr̈ = μ/r³ (3 r̂r̂ᵀ − I) δr, in units a = 1, 1/n = 1, μ = 1."""
    r, v, Phi = y[:3], y[3:6], y[6:].reshape(6, 6)
    rn = np.linalg.norm(r)
    G = (3.0 * np.outer(r, r) / rn**2 - np.eye(3)) / rn**3
    return np.concatenate([v, -r / rn**3, Phi[3:].ravel(), (G @ Phi[:3]).ravel()])


def _integrated_stm(e, theta0, revs, per_rev=64):
    """Φ̃(5 revs …) by integrating the variational equations in inertial axes (DOP853, rtol 1e-13) on arcs of
    2π/per_rev of true anomaly (each from the identity, from the Kepler state at its start), mapped into
    LVLH at both ends of each arc and composed.  The arcs keep each perigee pass inside a short integration:
    one integration over 5 revolutions accumulates 3.5e-9 relative at e = 0.95 (measured)."""
    p = (1 - e) * (1 + e)
    h = math.sqrt(p)

    def state(th):
        r = p / (1 + e * math.cos(th))
        return np.array([r * math.cos(th), r * math.sin(th), 0.0]), np.array([-math.sin(th) / h, (e + math.cos(th)) / h, 0.0])

    M0 = float(mean_from_true(theta0, e))
    T = revs * 2 * math.pi
    th_end = float(true_from_mean(M0 + T, e))
    cuts = np.arange(theta0, th_end, 2 * math.pi / per_rev)[1:]
    times = [0.0] + [float(mean_from_true(c, e)) - M0 for c in cuts] + [T]
    Phi = np.eye(6)
    for ta, tb in zip(times[:-1], times[1:]):
        R, V = state(float(true_from_mean(M0 + ta, e)))
        sol = solve_ivp(_variational, (ta, tb), np.concatenate([R, V, np.eye(6).ravel()]), method="DOP853",
                        rtol=1e-13, atol=1e-15)
        y = sol.y[:, -1]
        Phi = np.linalg.solve(_lvlh_jacobian(y[:3], y[3:6]), y[6:].reshape(6, 6) @ _lvlh_jacobian(R, V)) @ Phi
    return Phi


ECCENTRICITIES = [0.0, 0.001, 0.1, 0.5, 0.8, 0.95]


@pytest.mark.parametrize("e", ECCENTRICITIES)
@pytest.mark.parametrize("revs", [0.3, 1.7, 5.0])
def test_stm_is_the_integrated_two_body_variational_equations(e, revs):
    # Nondimensional (time in 1/n), relative to the matrix's own size: the entries reach 3e7 at e = 0.95
    # after 5 revolutions, where double precision itself carries ~1e-8 absolute.  There the integration's
    # own spread over arc layouts (32–128 arcs per revolution, restarted or continued) is 1.1e-10 to 5.2e-10
    # of the scale (measured), so its bound is 6e-10; the exact linearisation below pins that case to 1e-10.
    th0 = 0.4
    m = YAModel(7e6 / (1 - e), e, MU, t_ref=0.0, theta_ref=th0)
    ref = _integrated_stm(e, th0, revs)
    got = _nd(m, m.stm(revs * m.period, 0.0))
    tol = 6e-10 if (e, revs) == (0.95, 5.0) else 1e-10
    assert np.max(np.abs(got - ref)) <= tol * max(1.0, np.abs(ref).max())


def _kepler_flow(x, dt):
    """Two-body flow (μ = 1) by the f and g functions of the eccentric-anomaly change ΔE; every operation is
    holomorphic, so a complex step in x gives ∂x(t)/∂x₀ to rounding (no difference of nearby values)."""
    r0, v0 = x[:3], x[3:]
    rn = np.sqrt(r0 @ r0)
    sig = r0 @ v0  # σ₀√μ
    a = 1 / (2 / rn - v0 @ v0)
    sa, n = np.sqrt(a), a**-1.5
    dE = n * dt
    for _ in range(50):  # n Δt = ΔE − (1 − r₀/a) sin ΔE + (σ₀/√a)(1 − cos ΔE)
        d = (dE - (1 - rn / a) * np.sin(dE) + sig / sa * (1 - np.cos(dE)) - n * dt) / (
            1 - (1 - rn / a) * np.cos(dE) + sig / sa * np.sin(dE))
        dE = dE - d
        if abs(d) < 1e-16 * (1 + abs(dE)):
            break
    r = a + (rn - a) * np.cos(dE) + sig * sa * np.sin(dE)
    f, g = 1 - a / rn * (1 - np.cos(dE)), dt - a**1.5 * (dE - np.sin(dE))
    fd, gd = -sa / (r * rn) * np.sin(dE), 1 - a / r * (1 - np.cos(dE))
    return np.concatenate([f * r0 + g * v0, fd * r0 + gd * v0])


@pytest.mark.parametrize("e", ECCENTRICITIES)
@pytest.mark.parametrize("revs", [0.3, 1.7, 5.0])
@pytest.mark.parametrize("th0", [0.4, 2.9])
def test_stm_is_the_exact_two_body_linearisation(e, revs, th0):
    # ∂(r, v)(t)/∂(r₀, v₀) of the Kepler flow by complex steps, mapped into LVLH at both ends.
    m = YAModel(7e6 / (1 - e), e, MU, t_ref=0.0, theta_ref=th0)
    p, h = (1 - e) * (1 + e), math.sqrt((1 - e) * (1 + e))
    r = p / (1 + e * math.cos(th0))
    x0 = np.array([r * math.cos(th0), r * math.sin(th0), 0, -math.sin(th0) / h, (e + math.cos(th0)) / h, 0])
    dt = revs * 2 * math.pi
    X = _kepler_flow(x0.astype(complex), dt).real
    J = np.empty((6, 6))
    for j in range(6):
        xc = x0.astype(complex)
        xc[j] += 1e-30j
        J[:, j] = _kepler_flow(xc, dt).imag / 1e-30
    ref = np.linalg.solve(_lvlh_jacobian(X[:3], X[3:]), J @ _lvlh_jacobian(x0[:3], x0[3:]))
    got = _nd(m, m.stm(revs * m.period, 0.0))
    assert np.max(np.abs(got - ref)) <= 1e-10 * max(1.0, np.abs(ref).max())


# ----------------------------------------------------------------------------- group properties
models = st.builds(
    lambda e, rp, th: YAModel((6678e3 + rp) / (1 - e), e, MU, t_ref=0.0, theta_ref=th),
    st.one_of(st.just(0.0), st.floats(0.0, 0.95)), st.floats(0.0, 3e7), st.floats(-math.pi, math.pi),
)


@settings(max_examples=80, deadline=None)
@given(m=models, t=st.lists(st.floats(-2.5, 2.5), min_size=3, max_size=3))
def test_composition_inverse_and_determinant(m, t):
    t1, t2, t3 = (x * m.period for x in t)
    A, B, C = _nd(m, m.stm(t2, t1)), _nd(m, m.stm(t3, t2)), _nd(m, m.stm(t3, t1))
    assert np.max(np.abs(B @ A - C)) <= 1e-12 * np.abs(B).max() * np.abs(A).max() * 36
    Ainv = _nd(m, m.stm(t1, t2))
    assert np.max(np.abs(Ainv @ A - np.eye(6))) <= 1e-12 * np.abs(Ainv).max() * np.abs(A).max() * 36
    # det Φ = 1 (the system matrix has zero trace): the determinant's rounding grows with the entries.
    assert abs(np.linalg.det(A) - 1.0) <= 1e-13 * np.linalg.cond(A)
    np.testing.assert_array_equal(m.stm(t1, t1), np.eye(6))  # exactly: a constraint at a burn's epoch


def test_stm_broadcasts():
    m = YAModel(1.2e7, 0.4, MU, theta_ref=1.0)
    ta, tb = np.linspace(0, 9000, 7)[:, None], np.linspace(-3000, 500, 5)[None, :]
    P = m.stm(ta, tb)
    assert P.shape == (7, 5, 6, 6)
    np.testing.assert_array_equal(P[3, 2], m.stm(float(ta[3, 0]), float(tb[0, 2])))


# ----------------------------------------------------------------------------- the linearised acceleration
@pytest.mark.parametrize("e", [0.0, 0.3, 0.74, 0.95])
@pytest.mark.parametrize("t", [0.0, 1234.5, 40000.0])
def test_accel_rows_are_the_derivative_of_the_stm(e, t):
    # dΦ(t, t₀)/dt at t = t₀ is the system matrix F(t₀) = [[0, I], [R(t₀)]]: a fourth-order central
    # difference of the closed-form STM (an independent check of the θ̇, θ̈ and μ/r³ terms).
    m = YAModel(7e6 / (1 - e), e, MU, theta_ref=0.4)
    h = 1e-3 / m.rate(t)
    d = lambda k: m.stm(t + k * h, t)  # noqa: E731
    F = (8 * (d(1) - d(-1)) - (d(2) - d(-2))) / (12 * h)
    np.testing.assert_allclose(F[:3], np.hstack([np.zeros((3, 3)), np.eye(3)]), atol=1e-9)
    R = m.accel_rows(t)
    scale = np.abs(R).max()
    np.testing.assert_allclose(F[3:], R, rtol=0, atol=1e-8 * scale)


def test_rate_radius_and_anomaly_are_the_kepler_orbit():
    e, a = 0.6, 2.0e7
    m = YAModel(a, e, MU, t_ref=500.0, theta_ref=-1.0)
    t = np.linspace(-2e5, 2e5, 9)
    th = m.true_anomaly(t)
    E = 2 * np.arctan(np.sqrt((1 - e) / (1 + e)) * np.tan(th / 2))
    np.testing.assert_allclose(m.radius(t), a * (1 - e * np.cos(E)), rtol=1e-14)
    h = 1e-2
    np.testing.assert_allclose(m.rate(t), (m.true_anomaly(t + h) - m.true_anomaly(t - h)) / (2 * h), rtol=1e-8)
    assert np.all(np.diff(m.true_anomaly(np.linspace(-2e5, 2e5, 5001))) > 0)  # continuous over revolutions
    np.testing.assert_allclose(m.epoch_of_anomaly(th), t, rtol=0, atol=1e-8 * m.period)
    assert m.true_anomaly(500.0) == pytest.approx(-1.0, abs=1e-15)


def test_sampling_is_uniform_in_phase_and_ends_at_the_interval():
    m = YAModel(7e6 / 0.26, 0.74, MU)
    t = m.sample(0.0, 2 * m.period, 257)
    assert t[0] == 0.0 and t[-1] == 2 * m.period and np.all(np.diff(t) > 0)
    nu = np.asarray(m.local_rate(t))
    step = np.maximum(nu[1:], nu[:-1]) * np.diff(t)  # ν h: the same everywhere to the table's accuracy
    assert step.max() / step.min() < 1.5
    assert m.phase_span(0.0, m.period) == pytest.approx(m._phase_table()[2], rel=1e-9)


# ----------------------------------------------------------------------------- Kepler's equation
@settings(max_examples=300, deadline=None)
@given(e=st.one_of(st.floats(0.0, 0.999999), st.just(1 - 1e-12), st.just(0.0)),
       M=st.one_of(st.floats(-60.0, 60.0, allow_subnormal=False), st.floats(-1e-6, 1e-6, allow_subnormal=False), st.just(math.pi),
                   st.just(-math.pi)))
def test_kepler_against_mpmath(e, M):
    E = float(eccentric_from_mean(M, e))
    mpmath.mp.dps = 40
    ex = mpmath.findroot(lambda x: x - e * mpmath.sin(x) - mpmath.mpf(M), mpmath.mpf(E))
    assert abs(E - float(ex)) <= 2e-15 * max(abs(float(ex)), 1e-300)
    th = float(true_from_eccentric(E, e))
    thx = 2 * mpmath.atan2(mpmath.sqrt(1 + e) * mpmath.sin(ex / 2), mpmath.sqrt(1 - e) * mpmath.cos(ex / 2))
    d = (th - float(thx) + math.pi) % (2 * math.pi) - math.pi  # unwrapped like E: equal modulo 2π
    assert abs(d) <= 4e-15 * max(1.0, abs(th)) / math.sqrt(1 - e)
    assert abs(th - E) <= math.pi  # the same revolution as E


def test_kepler_is_vectorised_and_bounded():
    M = np.concatenate([np.linspace(-1e4, 1e4, 100001), [0.0, 1e-300, -1e-300]])
    for e in (0.0, 0.5, 0.99, 1 - 1e-15):
        E = eccentric_from_mean(M, e)
        assert E.shape == M.shape and np.all(np.isfinite(E))
    with pytest.raises(ScenarioError, match="finite"):
        eccentric_from_mean(np.array([0.0, np.nan]), 0.3)


# ----------------------------------------------------------------------------- the [target] keys
def _doc(**target):
    return {"name": "t", "length_unit": "km", "target": target,
            "initial": {"time": 100.0, "state": [-10.0, 0, 0, 0, 0, 0]},
            "burn": [{"name": "A", "time": 100.0, "components": ["x", "z"]},
                     {"name": "B", "after": "A", "degrees": 135.0, "components": ["x", "z"]}],
            "constraint": [{"at": "B", "x": 0.0, "z": 0.0}, {"at": "A", "xdot": 0.0}, {"at": "B", "zdot": 0.0}]}


def _err(doc) -> str:
    with pytest.raises(ScenarioError) as exc:
        Scenario.from_dict(doc)
    return str(exc.value)


def test_target_sizes_agree():
    e, rp = 0.3, 7000.0
    docs = [_doc(eccentricity=e, perigee_radius=rp), _doc(eccentricity=e, perigee_altitude=rp - 6378.137),
            _doc(eccentricity=e, semi_major_axis=rp / (1 - e))]
    a = rp / (1 - e) * 1e3
    docs.append(_doc(eccentricity=e, period=2 * math.pi * math.sqrt(a**3 / MU)))
    docs.append(_doc(eccentricity=e, mean_motion=math.sqrt(MU / a**3)))
    for d in docs:
        sc = Scenario.from_dict(d)
        assert sc.target.semi_major_axis == pytest.approx(a, rel=1e-12)
        assert sc.target.dynamics == "yamanaka-ankersen" and sc.model.eccentricity == e
        assert sc.omega == pytest.approx(math.sqrt(MU / a**3), rel=1e-12)


def test_target_phase_keys():
    base = dict(eccentricity=0.5, perigee_altitude=800.0)
    th = lambda **k: Scenario.from_dict(_doc(**base, **k)).model.true_anomaly(100.0)  # noqa: E731
    assert th() == 0.0  # perigee at [initial] time by default
    assert th(true_anomaly=1.25) == pytest.approx(1.25, abs=1e-15)
    assert th(true_anomaly_deg=-60.0) == pytest.approx(math.radians(-60.0), abs=1e-15)
    # mean anomaly 90°: E from Kepler's equation (mpmath), θ from the half-angle formula.
    E = float(mpmath.findroot(lambda x: x - 0.5 * mpmath.sin(x) - mpmath.pi / 2, 1.5))
    assert th(mean_anomaly_deg=90.0) == pytest.approx(2 * math.atan(math.sqrt(3) * math.tan(E / 2)), abs=1e-14)


def test_degrees_advance_the_true_anomaly_and_revolutions_are_periods():
    sc = Scenario.from_dict(_doc(eccentricity=0.7, perigee_altitude=500.0, true_anomaly_deg=170.0))
    A, B = sc.burns
    assert sc.model.true_anomaly(B.time) - sc.model.true_anomaly(A.time) == pytest.approx(math.radians(135.0),
                                                                                           abs=1e-12)
    d = _doc(eccentricity=0.7, perigee_altitude=500.0)
    d["burn"][1] = {"name": "B", "after": "A", "revolutions": 1.5, "components": ["x", "z"]}
    sc = Scenario.from_dict(d)
    assert sc.burns[1].time - sc.burns[0].time == 1.5 * sc.target.period
    # On a circular orbit, degrees are ωτ exactly as before (the numerical example's 130°).
    sc = load_scenario(PROBLEMS / "dannemiller-numerical-example.toml")
    assert sc.burns[-1].time - sc.burns[-2].time == 130.0 * (5400.0 / 360.0)


@pytest.mark.parametrize("target, field, words", [
    (dict(eccentricity=0.1, period=7000.0, dynamics="cw"), "target.dynamics", "silent approximation"),
    (dict(eccentricity=0.1, altitude=500.0), "target.altitude", "perigee_altitude"),
    (dict(eccentricity=1.0, perigee_altitude=500.0), "target.eccentricity", "[0, 1)"),
    (dict(eccentricity=-0.1, perigee_altitude=500.0), "target.eccentricity", "[0, 1)"),
    (dict(eccentricity=0.5, perigee_altitude=50.0), "target.perigee_altitude", "below 100 km"),
    (dict(eccentricity=0.9, period=5600.0), "target.period", "perigee"),
    (dict(eccentricity=0.2, perigee_altitude=500.0, dynamics="ya"), "target.dynamics", "yamanaka-ankersen"),
    (dict(eccentricity=0.2, perigee_altitude=500.0, true_anomaly=1.0, mean_anomaly_deg=3.0), "target.mean_anomaly_deg",
     "at most one"),
    (dict(eccentricity=0.2, perigee_altitude=500.0, mu=-1.0), "target.mu", "whatever the length unit"),
    (dict(eccentricity=0.2, perigee_altitude=500.0, semi_major_axis=9000.0), "target", "exactly one"),
])
def test_target_errors_name_the_field(target, field, words):
    msg = _err(_doc(**target))
    assert msg.startswith(field + ":") and words in msg, msg


def test_perigee_altitude_unit_slip():
    d = _doc(eccentricity=0.3, perigee_altitude=500.0)
    d["length_unit"] = "m"
    msg = _err(d)
    assert msg.startswith("target.perigee_altitude:") and 'did you mean 500 km (length_unit = "km")' in msg


def test_cw_with_eccentricity_is_refused_in_the_api_too():
    with pytest.raises(ScenarioError, match="silent approximation"):
        rpoplan.Target(omega=1e-3, radius_m=7e6, eccentricity=0.01, dynamics="cw")


def test_mu_sets_the_size_of_a_given_period():
    a = lambda mu: Scenario.from_dict(_doc(period=7000.0, mu=mu)).target.semi_major_axis  # noqa: E731
    assert a(4.0e14) / a(3.986004418e14) == pytest.approx((4.0e14 / 3.986004418e14) ** (1 / 3), rel=1e-14)


# ----------------------------------------------------------------------------- random eccentric scenarios
KEYS = ["x", "y", "z", "xdot", "ydot", "zdot", "xddot", "yddot", "zddot", "elevation"]


@st.composite
def eccentric_scenarios(draw):
    """Square scenarios on eccentric targets: 1–4 burns (offsets in seconds, revolutions or degrees of true
    anomaly), random axes, constraints of every kind at the burns or later."""
    e = draw(st.floats(0.0, 0.9))
    hp = draw(st.floats(300.0, 5000.0))  # perigee altitude, km
    th0 = draw(st.floats(-180.0, 180.0))
    n_burns = draw(st.integers(1, 4))
    burns = [{"name": "B0", "time": 0.0, "components": draw(st.lists(st.sampled_from(["x", "y", "z"]), min_size=1,
                                                                       max_size=3, unique=True))}]
    for k in range(1, n_burns):
        kind = draw(st.sampled_from(["revolutions", "degrees"]))
        off = draw(st.floats(0.05, 0.8)) * (1.0 if kind == "revolutions" else 360.0)
        burns.append({"name": f"B{k}", "after": f"B{k - 1}", kind: off,
                      "components": draw(st.lists(st.sampled_from(["x", "y", "z"]), min_size=1, max_size=3,
                                                  unique=True))})
    m = sum(len(b["components"]) for b in burns)
    slots = [("at", b["name"]) for b in burns] + [("time", None)]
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
        st.lists(st.floats(-5.0, 5.0), min_size=3, max_size=3))
    doc = {"name": "random-eccentric", "length_unit": "m",
           "target": {"eccentricity": e, "perigee_altitude": hp * 1e3, "true_anomaly_deg": th0,
                      "dynamics": "yamanaka-ankersen"},
           "initial": {"time": 0.0, "state": s0}, "burn": burns, "constraint": cons}
    # A free constraint time after the last burn.
    last = Scenario.from_dict({**doc, "constraint": []}).burns[-1].time
    period = Scenario.from_dict({**doc, "burn": [], "constraint": []}).target.period
    t_free = last + draw(st.floats(0.05, 0.5)) * period
    for c in cons:
        if "time" in c:
            c["time"] = t_free
    return doc


@given(eccentric_scenarios())
@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@pytest.mark.filterwarnings("ignore::rpoplan.LinearityWarning")
def test_random_eccentric_scenarios_meet_every_constraint(d):
    sc = Scenario.from_dict(d)
    diag = controllability(assemble(sc))
    assume(diag.controllable and diag.condition_number < 1e6)
    try:
        plan = solve_exact(sc)
    except rpoplan.PlanCheckError:  # outside the linear model or an undefined elevation: a clear error
        assume(False)
    states = plan.trajectory(times=[c.time for c in sc.constraints]).states
    model = sc.model
    for c, s in zip(sc.constraints, states):
        # Relative to the sizes of the terms that add up to the constrained quantity (absolute values summed).
        scale = float(np.abs(c.row) @ np.abs(model.stm(c.time, sc.t0)) @ np.abs(sc.s0)) + abs(c.value)
        for b in plan.burns:
            if b.time <= c.time:
                scale += float(np.abs(c.row) @ np.abs(model.stm(c.time, b.time)[:, 3:]) @ np.abs(b.dv))
        k = 2 if c.key.endswith("ddot") else (1 if c.key.endswith("dot") else 0)
        w = float(model.local_rate(c.time))
        # The solve's rounding is relative to the whole solution, not to this row's terms alone (a zero
        # target with s0 = 0 gets a Δv component of ε·‖Δv‖): the plan's Δv over ω is a length scale too.
        L = max(float(np.abs(sc.s0[:3]).max()), float(np.abs(sc.s0[3:]).max()) / sc.omega,
                sum(b.magnitude for b in plan.burns) / sc.omega, 1.0)
        assert abs(c.row @ s - c.value) <= 1e-9 * scale + 1e-12 * L * w**k, (c.label, c.row @ s, c.value, scale)
        if c.key in ("xddot", "yddot", "zddot"):  # the row is the linearised acceleration at that epoch
            np.testing.assert_array_equal(c.row, model.accel_rows(c.time)[("xddot", "yddot", "zddot").index(c.key)])


# ----------------------------------------------------------------------------- superposition through impulses
@pytest.mark.parametrize("e", [0.0, 0.3, 0.9])
def test_cumulative_superposition_is_the_pairwise_sum(e):
    # YAModel.superpose sums Φ(t, t_k)[:, 3:6] Δv_k by prefix sums over its fundamental matrix; the base class
    # evaluates every (time, burn) pair.  Burns in any order, output times before, between and at the burns.
    from rpoplan.dynamics import RelativeModel

    m = YAModel(7e6 / (1 - e), e, MU, theta_ref=0.7)
    rng = np.random.default_rng(4)
    bt = rng.uniform(0, 3 * m.period, 40)
    dv = rng.normal(size=(40, 3))
    t = np.concatenate([np.sort(rng.uniform(-100.0, 3.5 * m.period, 200)), bt[:6]])
    got, ref = m.superpose(t, bt, dv), RelativeModel.superpose(m, t, bt, dv)
    d = np.array([1, 1, 1, 1 / m.mean_motion, 1 / m.mean_motion, 1 / m.mean_motion])  # velocities × 1/n
    assert got.shape == (206, 6)
    assert np.abs((got - ref) * d).max() <= 1e-12 * np.abs(ref * d).max()
    np.testing.assert_array_equal(m.superpose(t[:3], bt[:0], dv[:0]), np.zeros((3, 6)))


def test_prepared_epochs_give_the_same_matrices():
    a = YAModel(1.1e7, 0.5, MU, theta_ref=0.2)
    b = YAModel(1.1e7, 0.5, MU, theta_ref=0.2)
    ep = np.array([0.0, 1000.0, 2500.0, 9000.0])
    b.prepare(ep)
    np.testing.assert_array_equal(a.stm(ep[:, None], ep[None, :]), b.stm(ep[:, None], ep[None, :]))
    np.testing.assert_array_equal(a.stm(ep[1:], ep[0]), b.stm(ep[1:], ep[0]))
