"""Glideslope guidance laws (Zanetti & Clark): geometry, RPOP, optimal law, QP, CLI."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np

from rpoplan.reference import ZANETTI_CLARK as ZC, printed_tolerance
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from rpoplan._errors import ConvergenceError, ScenarioError, SolverNotFound
from rpoplan.glideslope import (
    CayleyHamilton,
    GlideslopeProblem,
    OptimalLaw,
    accel_to_lvlh,
    compare_laws,
    eigenvalues,
    from_lvlh,
    optimal_solution,
    parse_glideslope,
    phi_rl_inv_rbar,
    phi_rl_inv_vbar,
    required_transversal_accel,
    rpop_impulsive_budget,
    rpop_reference,
    rpop_transfer_time,
    solve_qp,
    state_costate_matrix,
    stm,
    stm_expm,
    to_lvlh,
)
from rpoplan.glideslope._stm import ch_coefficients

ROOT = Path(__file__).resolve().parents[1]
VBAR_TOML = ROOT / "problems" / "glideslope-vbar-shuttle.toml"
RBAR_TOML = ROOT / "problems" / "glideslope-rbar-cygnus.toml"
FT = 0.3048
W = 0.00113  # rad/s, implied by the paper's R-bar transfer time (1791 s)


def _problem(path: Path) -> GlideslopeProblem:
    raw = tomllib.loads(path.read_text())
    omega = raw["target"]["mean_motion"]
    return parse_glideslope(raw["glideslope"], length_unit=raw.get("length_unit", "m"), omega=omega, field="glideslope")


@pytest.fixture(scope="module")
def vbar():
    return _problem(VBAR_TOML)


@pytest.fixture(scope="module")
def rbar():
    return _problem(RBAR_TOML)


def _cw_inplane(t, X, w, ux=0.0, uz=0.0):
    x, z, xd, zd = X
    return [xd, zd, 2 * w * zd + ux, 3 * w * w * z - 2 * w * xd + uz]


# --------------------------------------------------------------------------- geometry
@given(st.floats(-math.pi, math.pi), st.floats(-500, 500), st.floats(-50, 50))
def test_lvlh_round_trip(theta, r, t):
    xz = to_lvlh(theta, r, t, offset=(1.5, -2.0))
    r2, t2 = from_lvlh(theta, xz, offset=(1.5, -2.0))
    assert r2 == pytest.approx(r, abs=1e-9) and t2 == pytest.approx(t, abs=1e-9)


def test_angle_convention():
    # θ = 90° (R-bar) is below the target: +z (radial down); θ = 0 ahead (+x).
    assert np.allclose(to_lvlh(math.pi / 2, 10.0), [0.0, 10.0], atol=1e-12)
    assert np.allclose(to_lvlh(0.0, 10.0), [10.0, 0.0])
    assert np.allclose(accel_to_lvlh(math.pi / 2, 1.0, 0.0), [0.0, 1.0], atol=1e-15)


@given(st.floats(-math.pi, math.pi), st.floats(1.0, 300.0), st.floats(-1.0, 1.0), st.floats(-3.0, 3.0))
@settings(max_examples=40, deadline=None)
def test_eq9_holds_the_line_in_cw(theta, r, rdot, zoff):
    # On the line (t = ṫ = 0) with u_r = r̈ − 3ω² sinθ (r sinθ + z_off) (eq. 10
    # corrected) and u_t of eq. (9), the CW accelerations (1)-(3) have no
    # transversal component: ẗ = 0.
    rddot = 1e-4
    ur = rddot - 3 * W * W * math.sin(theta) * (r * math.sin(theta) + zoff)
    ut = required_transversal_accel(theta, W, r, rdot, zoff)
    ux, uz = accel_to_lvlh(theta, ur, ut)
    x, z = to_lvlh(theta, r, 0.0, offset=(0.0, zoff))
    xd, zd = rdot * math.cos(theta), rdot * math.sin(theta)
    acc = _cw_inplane(0, [x, z, xd, zd], W, ux, uz)[2:]
    e_t = np.array([-math.sin(theta), math.cos(theta)])
    e_r = np.array([math.cos(theta), math.sin(theta)])
    assert abs(np.dot(acc, e_t)) < 1e-15
    assert np.dot(acc, e_r) == pytest.approx(rddot, rel=1e-9, abs=1e-18)


# --------------------------------------------------------------------------- RPOP
CASES_TF = [
    # (theta, r0, rf, rdotf): covers the three cases of eq. (22) and the boundary.
    (math.pi / 2, 250.0, 15.0, 0.0),  # ṙ_f = 0
    (math.pi / 2, 250.0, 15.0, -0.5),  # |m r_f/ṙ_f| < 1
    (math.pi / 2, 250.0, 15.0, -0.01),  # |m r_f/ṙ_f| > 1
    (math.pi / 2, 250.0, 0.0, -0.05),  # r_f = 0
    (0.4, 500.0, 20.0, -0.02),
    (-2.0, 300.0, 10.0, -0.1),  # sin θ < 0 (above the V-bar, behind)
]


@pytest.mark.parametrize("theta,r0,rf,rdotf", CASES_TF)
def test_transfer_time_eq22_matches_eq21_and_newton(theta, r0, rf, rdotf):
    t_a = rpop_transfer_time(theta, W, r0, rf, rdotf)
    t_n = rpop_transfer_time(theta, W, r0, rf, rdotf, method="newton")
    assert t_a == pytest.approx(t_n, rel=1e-11)
    ref = rpop_reference(theta, W, r0, rf, rdotf)
    assert float(ref.range(0.0)) == pytest.approx(r0, rel=1e-12)
    assert float(ref.range(ref.duration)) == pytest.approx(rf, abs=1e-9 * r0)
    assert float(ref.range_rate(ref.duration)) == pytest.approx(rdotf, abs=1e-12)
    # eq. (19) and eq. (20) give the same initial rate
    m = ref.m
    r19 = m * (rf - ref.c3 - ref.c1 * math.cosh(m * ref.duration)) / math.sinh(m * ref.duration)
    assert r19 == pytest.approx(ref.rdot0, rel=1e-9)


def test_transfer_time_boundary_case():
    m = math.sqrt(3) * W
    rf = 20.0
    rdotf = -m * rf  # |m r_f/ṙ_f| = 1 exactly, between the cases of eq. (22)
    t = rpop_transfer_time(math.pi / 2, W, 200.0, rf, rdotf)
    assert t == pytest.approx(math.log(10.0) / m, rel=1e-12)


def test_transfer_time_with_offset_newton():
    # With a docking-port offset the ranges shift by c3 = -z_off/sinθ (eq. 16).
    t_a = rpop_transfer_time(math.pi / 2, W, 250.0, 15.0, -0.02, offset_z=-3.0)
    t_n = rpop_transfer_time(math.pi / 2, W, 250.0, 15.0, -0.02, offset_z=-3.0, method="newton")
    assert t_a == pytest.approx(t_n, rel=1e-11)
    ref = rpop_reference(math.pi / 2, W, 250.0, 15.0, -0.02, offset_z=-3.0)
    assert ref.c3 == pytest.approx(3.0)
    assert float(ref.range(ref.duration)) == pytest.approx(15.0, abs=1e-8)


def test_rpop_trajectory_needs_no_radial_thrust():
    # Flying r(t) of eq. (12) with u_t of eq. (9) and u_r = 0 in the full CW
    # equations keeps the vehicle on the line.
    th, zoff = 1.1, 2.0
    ref = rpop_reference(th, W, 200.0, 10.0, -0.02, offset_z=zoff)

    def f(t, X):
        ux, uz = accel_to_lvlh(th, 0.0, float(ref.transversal_accel(t)))
        return _cw_inplane(t, X, W, ux, uz)

    x0 = to_lvlh(th, 200.0, 0.0, offset=(0.0, zoff))
    v0 = ref.rdot0 * np.array([math.cos(th), math.sin(th)])
    sol = solve_ivp(f, (0, ref.duration), np.r_[x0, v0], rtol=1e-11, atol=1e-12, dense_output=True)
    tt = np.linspace(0, ref.duration, 50)
    r, t = from_lvlh(th, sol.sol(tt)[:2].T, offset=(0.0, zoff))
    assert np.max(np.abs(t)) < 1e-6  # m
    assert np.allclose(r, ref.range(tt), atol=1e-6)


def test_vbar_constant_rate():
    ref = rpop_reference(0.0, W, 91.44, 0.0, -0.03048)
    assert ref.duration == pytest.approx(3000.0, rel=1e-12)
    assert float(ref.range(1500.0)) == pytest.approx(45.72)
    assert ref.rdot0 == -0.03048


def test_newton_failure_is_convergence_error():
    from rpoplan.glideslope._rpop import _tf_newton

    with pytest.raises(ConvergenceError) as e:
        _tf_newton(math.sqrt(3) * W, 250.0, 15.0, 0.0, maxiter=2)
    assert len(e.value.history) == 2


# --------------------------------------------------------------------------- state–costate matrix
ANGLES = [0.0, 1e-6, 0.3, 1.0, math.pi / 2, 2.5, -0.7, math.pi]
DTS = np.geomspace(0.05, 4000.0, 25)  # ωΔt from 6e-5 to 4.5


def _rel_err(P, E):
    """Largest entrywise relative error over the entries that are not structural zeros.

    Compared in the nondimensional variables (r, v/ω, λ_r/ω³, λ_v/ω²) so every
    entry is O(1)·e^{aωΔt}; entries below 1e-14 of the largest are rounding noise.
    """
    d = np.array([1.0, W, W**3, W**2])
    Pn, En = P * d[None, :] / d[:, None], E * d[None, :] / d[:, None]
    mask = np.abs(En) > 1e-14 * np.abs(En).max()
    return np.max(np.abs(Pn - En)[mask] / np.abs(En)[mask])


@pytest.mark.parametrize("theta", ANGLES)
def test_eigenvalues_eq54(theta):
    ev = np.sort(np.linalg.eigvals(state_costate_matrix(theta, W)).real)
    assert np.allclose(np.sort(eigenvalues(theta, W)), ev, rtol=1e-9, atol=1e-9 * W)


@pytest.mark.parametrize("theta", ANGLES)
def test_cayley_hamilton_matches_expm(theta):
    ch = CayleyHamilton.from_angle(theta, W)
    P = ch.stm(DTS)
    E = stm_expm(theta, W, DTS)
    for k in range(len(DTS)):
        assert _rel_err(P[k], E[k]) < 1e-10, DTS[k]


def test_expm_reference_is_itself_consistent():
    # The balanced expm used as reference agrees with plain scipy expm in norm.
    from scipy.linalg import expm

    A = state_costate_matrix(0.8, W)
    for dt in (10.0, 1000.0):
        E1, E2 = stm_expm(0.8, W, dt), expm(A * dt)
        assert np.linalg.norm(E1 - E2) <= 1e-12 * np.linalg.norm(E2)


@pytest.mark.parametrize("theta", [0.0, math.pi])
def test_vbar_closed_form_eq66_67(theta):
    P = stm(theta, W, DTS, method="vbar")
    E = stm_expm(theta, W, DTS)
    Ri = phi_rl_inv_vbar(W, DTS)
    for k in range(len(DTS)):
        assert _rel_err(P[k], E[k]) < 1e-10
        inv = np.linalg.inv(E[k][:2, 2:])
        assert np.max(np.abs(Ri[k] - inv) / np.abs(inv)) < 1e-10


def test_rbar_closed_form_eq73_74():
    P = stm(math.pi / 2, W, DTS, method="rbar")
    E = stm_expm(math.pi / 2, W, DTS)
    Ri = phi_rl_inv_rbar(W, DTS)
    for k in range(len(DTS)):
        assert _rel_err(P[k], E[k]) < 1e-10
        inv = np.linalg.inv(E[k][:2, 2:])
        assert np.max(np.abs(Ri[k] - inv) / np.abs(inv)) < 1e-10


def test_eq74_as_printed_is_wrong():
    # Erratum: the determinant of eq. (74) has Δt where α1 belongs.
    dt = 700.0
    a = ch_coefficients(3.0, 1.0, W * dt) / np.array([1, W, W**2, W**3])
    E = stm_expm(math.pi / 2, W, dt)[:2, 2:]
    M = np.array([[-a[1] - 10 * W**2 * a[3], a[2]], [-a[2], a[3]]])
    printed = M / (-a[3] * (dt + 10 * W**2 * a[3]) + a[2] ** 2)
    assert np.abs(printed @ E - np.eye(2)).max() > 1e-2


def test_paper_alpha_formulas_match_stable_ones_at_moderate_dt():
    # Eqs. (63)-(64) and (69)-(72) as printed, where they are well conditioned.
    x = 1.5  # ωΔt
    a = ch_coefficients(2.0, 0.0, x)
    assert a[2] == pytest.approx((math.cosh(2 * x) - 1) / 4, rel=1e-13)
    assert a[3] == pytest.approx((math.sinh(2 * x) - 2 * x) / 8, rel=1e-13)
    b = ch_coefficients(3.0, 1.0, x)
    assert b[0] == pytest.approx((-math.cosh(3 * x) + 9 * math.cosh(x)) / 8, rel=1e-12)
    assert b[1] == pytest.approx((-math.sinh(3 * x) / 3 + 9 * math.sinh(x)) / 8, rel=1e-12)
    assert b[2] == pytest.approx((math.cosh(3 * x) - math.cosh(x)) / 8, rel=1e-13)
    assert b[3] == pytest.approx((math.sinh(3 * x) - 3 * math.sinh(x)) / 24, rel=1e-13)


def test_scalar_alphas_are_the_array_formulas():
    # The guidance path's float α_k and ch_coefficients evaluate one set of formulas: they differ
    # only by math's against numpy's cosh/sinh, amplified by the cancellation in α₀ and α₁.
    for th in (0.0, 1e-3, 0.4, math.pi / 2, -2.2):
        ch = CayleyHamilton.from_angle(th, W)
        dts = np.concatenate([np.geomspace(1e-6, 2e4, 60), [-300.0]])
        arr = ch.alphas(dts)
        for dt, ref in zip(dts, arr):
            np.testing.assert_allclose(ch.alphas_scalar(float(dt)), ref, rtol=1e-13, atol=0)


def test_vandermonde_eq56_is_accurate_only_for_long_spans():
    # The literal α = Λ⁻¹ e^{λΔt} cancels for small ωΔt (documented loss).
    ch = CayleyHamilton.from_angle(math.pi / 2, W)
    E = stm_expm(math.pi / 2, W, 2000.0)
    assert _rel_err(ch.stm(2000.0, method="vandermonde"), E) < 1e-8
    E1 = stm_expm(math.pi / 2, W, 1.0)
    assert _rel_err(ch.stm(1.0, method="vandermonde"), E1) > 1e-8


# --------------------------------------------------------------------------- optimal law
@pytest.mark.parametrize("theta", [0.0, 0.6, math.pi / 2, -2.2])
def test_optimal_solution_meets_boundary_conditions_and_pmp(theta):
    sol = optimal_solution(theta, W, 200.0, 0.0, 10.0, -0.01, 2000.0)
    X = sol.state(2000.0)
    assert X[0] == pytest.approx(10.0, abs=1e-8) and X[1] == pytest.approx(-0.01, abs=1e-11)
    # The costate trajectory satisfies eqs. (41)-(42): compare with an ODE integration.
    A = state_costate_matrix(theta, W)
    ode = solve_ivp(lambda t, x: A @ x, (0, 2000.0), sol.x0, rtol=1e-12, atol=1e-14)
    assert np.allclose(ode.y[:, -1], sol.law.ch.stm(2000.0) @ sol.x0, rtol=1e-7, atol=1e-12)


def test_objective_closed_form_equals_quadrature():
    sol = optimal_solution(0.9, W, 200.0, -0.05, 10.0, -0.01, 2500.0)
    t = np.linspace(0, 2500.0, 20001)
    ur, ut = sol.controls(t)
    from scipy.integrate import simpson

    J = 0.5 * simpson(ur**2 + ut**2, x=t)
    assert sol.objective == pytest.approx(J, rel=1e-9)


def test_optimal_beats_perturbations():
    # J* is a minimum: a perturbation δu_r that keeps the boundary conditions (in the null space of
    # the boundary map δu ↦ (δr(t_f), δṙ(t_f))) raises the cost, quadratically in its size.
    # Independent of the closed form's algebra: the cost is integrated along r̈ = 3ω²s²r + u_r with
    # u_t of eq. (35) by an ODE solver.
    th, T = math.pi / 2 - 0.3, 1791.0
    sol = optimal_solution(th, W, 250.0, 0.0, 15.0, 0.0, T)
    s, c = math.sin(th), math.cos(th)
    m2 = 3 * W * W * s * s
    basis = [lambda t, k=k: np.sin(k * math.pi * t / T) for k in range(1, 7)]

    def flight(du, x0=(250.0, 0.0)):
        def f(t, y):
            ur = float(sol.controls(t)[0]) + du(t)
            ut = 2 * W * y[1] - 3 * W * W * s * c * y[0]
            return [y[1], m2 * y[0] + ur, 0.5 * (ur * ur + ut * ut)]

        return solve_ivp(f, (0, T), [*x0, 0.0], rtol=1e-11, atol=[1e-10, 1e-13, 1e-16]).y[:, -1]

    def response(phi):  # (δr(t_f), δṙ(t_f)) of δu = φ from rest: the linear boundary map
        g = lambda t, y: [y[1], m2 * y[0] + phi(t)]  # noqa: E731
        return solve_ivp(g, (0, T), [0.0, 0.0], rtol=1e-11, atol=1e-14).y[:, -1]

    B = np.array([response(phi) for phi in basis]).T  # 2 × 6
    null = np.linalg.svd(B)[2][2:]  # 4 directions with B δc = 0
    rng = np.random.default_rng(7)
    u_scale = float(np.max(np.abs(sol.controls(np.linspace(0, T, 50))[0])))
    for _ in range(3):
        coef = rng.standard_normal(4) @ null
        dJ = []
        for eps in (0.05, 0.1):
            du = lambda t, e=eps: e * u_scale * sum(ck * phi(t) for ck, phi in zip(coef, basis))  # noqa: E731
            r_f, v_f, J = flight(du)
            assert r_f == pytest.approx(15.0, abs=1e-5) and v_f == pytest.approx(0.0, abs=1e-8)
            dJ.append(J - sol.objective)
        assert dJ[0] > 0 and dJ[1] > 0
        assert dJ[1] / dJ[0] == pytest.approx(4.0, rel=1e-2)  # second order: J* is stationary
    r_f, v_f, J0 = flight(lambda t: 0.0)
    assert J0 == pytest.approx(sol.objective, rel=1e-8)


def test_closed_loop_command_reproduces_open_loop():
    # Re-solving every step from the current state (as a simulator would) gives
    # the open-loop u_r* — the law is consistent along its own trajectory.
    sol = optimal_solution(math.pi / 2, W, 250.0, 0.0, 15.0, 0.0, 1791.0)
    law = OptimalLaw(theta=math.pi / 2, omega=W)
    # Not too close to the end: with t_go → 0 the law amplifies state errors by
    # ~6/t_go², and the open-loop state itself is only good to ~1e-10 m there.
    for tk in (0.0, 300.0, 1200.0, 1700.0):
        r, v = sol.state(tk)[:2]
        ur, ut = law.command(r, v, 1791.0 - tk, 15.0, 0.0)
        ur_ref, ut_ref = sol.controls(tk)
        assert ur == pytest.approx(float(ur_ref), rel=1e-6, abs=1e-12)
        assert ut == pytest.approx(float(ut_ref), rel=1e-12, abs=1e-15)


# --------------------------------------------------------------------------- paper figures
# Pure CW dynamics, ω = 0.00113 rad/s.  The paper simulated nonlinear (central
# gravity) dynamics with 1-s guidance; our figures are the CW values.
def test_vbar_figures(vbar):
    c = compare_laws(vbar)
    assert c.rpop.duration == pytest.approx(ZC['vbar']['duration'], abs=1e-6)  # 300 ft at 0.1 ft/s, exactly
    assert c.rpop.total_dv == pytest.approx(ZC['vbar']['rpop'][0], rel=5e-3)
    assert c.optimal.total_dv == pytest.approx(ZC['vbar']['optimal'][0], rel=5e-3)
    assert 100 * c.dv_saving == pytest.approx(ZC['vbar']['dv_saving_percent'], abs=0.1)  # percentage points
    assert c.rpop.integrated_u2 == pytest.approx(ZC['vbar']['rpop'][1], rel=5e-3)
    assert c.optimal.integrated_u2 == pytest.approx(ZC['vbar']['optimal'][1], rel=5e-3)


def test_rbar_figures(rbar):
    c = compare_laws(rbar)
    printed = ZC['rbar']['precision']
    assert c.rpop.duration == pytest.approx(ZC['rbar']['duration'], abs=printed_tolerance(printed['duration']))
    assert c.rpop.total_dv == pytest.approx(ZC['rbar']['rpop'][0], rel=5e-3)
    assert c.optimal.total_dv == pytest.approx(ZC['rbar']['optimal'][0], rel=5e-3)
    # The paper gives these to two significant figures: half a unit in the last place.
    assert c.rpop.integrated_u2 == pytest.approx(ZC['rbar']['rpop'][1], abs=printed_tolerance(printed['rpop'][1]))
    assert c.optimal.integrated_u2 == pytest.approx(ZC['rbar']['optimal'][1],
                                                    abs=printed_tolerance(printed['optimal'][1]))


@pytest.mark.parametrize("which", ["vbar", "rbar"])
def test_impulsive_rpop_matches_continuous_accounting(which, request):
    # Flying RPOP with one CW impulse per 1-s call costs the continuous
    # accounting (initial impulse + ∫|u_t| dt) less (|u_t(0)| + |u_t(t_f)|)·Δ/2:
    # the first burn's transversal half-interval share adds in quadrature to the
    # impulse onto the line (R-bar: 1.1e-3 m/s² × 0.5 s = 5.5e-4 m/s), and the
    # arrival after the last burn is not corrected (V-bar: 3.4e-5 m/s).
    p = request.getfixturevalue(which)
    ref = compare_laws(p)
    cont = ref.rpop
    imp = rpop_impulsive_budget(p)
    ut = np.abs(ref.reference.transversal_accel(np.array([0.0, ref.reference.duration])))
    half = 0.5 * float(ut.sum()) * p.guidance_interval
    assert imp.total_dv == pytest.approx(cont.total_dv - half, abs=1e-4 * cont.total_dv)
    assert imp.integrated_u2 == pytest.approx(cont.integrated_u2, rel=5e-4)
    assert imp.initial_impulse == pytest.approx(cont.initial_impulse, rel=1e-5)


def test_vbar_matching_initial_rate_makes_laws_coincide():
    # "placed there with an initial 0.1 ft/s closing velocity the solutions coincide"
    p = GlideslopeProblem(theta=0.0, omega=W, r0=91.44, rdot0=-0.03048, rf=0.0, rdotf=-0.03048, duration=3000.0)
    sol = optimal_solution(0.0, W, 91.44, -0.03048, 0.0, -0.03048, 3000.0)
    t = np.linspace(0, 3000.0, 31)
    assert np.allclose(sol.range(t), 91.44 - 0.03048 * t, atol=1e-9)
    c = compare_laws(p)
    assert c.optimal.total_dv == pytest.approx(c.rpop.total_dv, rel=1e-9)


# --------------------------------------------------------------------------- QP
@pytest.mark.parametrize("which", ["vbar", "rbar"])
def test_qp_second_order_and_tight_at_1e4(which, request):
    p = request.getfixturevalue(which)
    T = compare_laws(p).optimal.duration
    args = (p.theta, p.omega, p.r0, p.rdot0, p.rf, p.rdotf, T)
    errs = []
    for n in (10, 100, 1000, 10000):
        res = solve_qp(*args, n, solver="clarabel")
        assert res.relative_error >= -1e-10  # exact cost integration: J_N ≥ J*
        errs.append(res.relative_error)
    orders = [math.log10(errs[i] / errs[i + 1]) for i in range(3)]
    assert all(abs(o - 2.0) < 0.05 for o in orders), orders
    assert errs[-1] <= 1e-7


@pytest.mark.parametrize("solver", ["osqp", "cvxpy"])
def test_qp_other_backends_agree(solver, rbar):
    T = compare_laws(rbar).optimal.duration
    args = (rbar.theta, rbar.omega, rbar.r0, rbar.rdot0, rbar.rf, rbar.rdotf, T, 300)
    a = solve_qp(*args, solver="clarabel")
    b = solve_qp(*args, solver=solver)
    assert b.objective == pytest.approx(a.objective, rel=1e-8)
    assert np.allclose(b.u_r, a.u_r, rtol=0, atol=1e-9 * np.abs(a.u_r).max())


def test_qp_controls_converge(rbar):
    T = compare_laws(rbar).optimal.duration
    args = (rbar.theta, rbar.omega, rbar.r0, rbar.rdot0, rbar.rf, rbar.rdotf, T)
    e1 = solve_qp(*args, 100).max_u_error
    e2 = solve_qp(*args, 1000).max_u_error
    assert 1.9 < math.log10(e1 / e2) < 2.1


# --------------------------------------------------------------------------- bad input
def _raw(**over):
    d = {"theta_deg": 90.0, "r0": 250.0, "rf": 15.0, "rdotf": 0.0}
    d.update(over)
    return {k: v for k, v in d.items() if v is not None}


@pytest.mark.parametrize(
    "raw,field,words",
    [
        (_raw(theta_deg=200.0), "glideslope.theta_deg", "[-180, 180]"),
        (_raw(theta_deg=None, theta=4.0), "glideslope.theta", "[−π, π]"),
        (_raw(theta=1.0), "glideslope.theta_deg", "exactly one"),
        (_raw(duration=0.0), "glideslope.duration", "> 0"),
        (_raw(duration=-5.0), "glideslope.duration", "> 0"),
        (_raw(theta_deg=0.0, rdotf=0.0), "glideslope.rdotf", "closing"),
        (_raw(rf=250.0), "glideslope.rf", "rf < r0"),
        (_raw(rf=300.0), "glideslope.rf", "rf < r0"),
        (_raw(qp_steps=1), "glideslope.qp_steps", "≥ 2"),
        (_raw(rdotf=0.1), "glideslope.rdotf", "closing"),
        (_raw(guidance_interval=0.0), "glideslope.guidance_interval", "> 0"),
        (_raw(r_0=3.0), "glideslope.r_0", "did you mean 'r0'"),
        (_raw(offset=[1.0]), "glideslope.offset", "[x, z]"),
    ],
)
def test_bad_scenario_tables(raw, field, words):
    with pytest.raises(ScenarioError) as e:
        parse_glideslope(raw, length_unit="m", omega=W, field="glideslope")
    assert e.value.field == field
    assert words in str(e.value)


def test_bad_library_inputs():
    with pytest.raises(ScenarioError, match="closing"):
        rpop_reference(0.0, W, 100.0, 0.0, 0.0)
    with pytest.raises(ScenarioError, match="cannot reach"):
        rpop_reference(math.pi / 2, W, 10.0, 15.0, 0.0)
    with pytest.raises(ScenarioError, match="infinite time"):
        rpop_reference(math.pi / 2, W, 10.0, 0.0, 0.0)
    with pytest.raises(ScenarioError, match=r"\[−π, π\]"):
        stm(3.5, W, 10.0)
    with pytest.raises(ScenarioError, match="duration"):
        optimal_solution(0.0, W, 100.0, 0.0, 0.0, -0.01, 0.0)
    with pytest.raises(ScenarioError, match="N ≥ 2"):
        solve_qp(0.0, W, 100.0, 0.0, 0.0, -0.01, 1000.0, 1)
    with pytest.raises(SolverNotFound):
        solve_qp(0.0, W, 100.0, 0.0, 0.0, -0.01, 1000.0, 10, solver="gurobi-ish")
    with pytest.raises(ScenarioError, match="V-bar"):
        OptimalLaw.for_offset(0.0, W, offset_z=1.0)
    # An integer beyond double range is a ScenarioError, not an OverflowError.
    with pytest.raises(ScenarioError, match=r"\[−π, π\]"):
        stm(10**400, W, 10.0)
    with pytest.raises(ScenarioError, match="duration must be finite"):
        optimal_solution(0.0, W, 100.0, 0.0, 0.0, -0.01, 10**400)
    # A bool is not a mean motion (True passed as 1 rad/s).
    with pytest.raises(ScenarioError, match="mean motion") as e:
        GlideslopeProblem(theta=0.5, omega=True, r0=250.0, rdot0=0.0, rf=15.0, rdotf=0.0)
    assert e.value.field == "target"


def test_units_are_converted(vbar):
    assert vbar.length_unit == "ft"
    assert vbar.r0 == pytest.approx(91.44) and vbar.rdotf == pytest.approx(-0.03048)


# --------------------------------------------------------------------------- CLI
def _run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "rpoplan", "glideslope", *args], capture_output=True, text=True, cwd=ROOT, timeout=120
    )


def test_cli_json_schema():
    out = _run_cli(str(RBAR_TOML), "--json", "--steps", "200")
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    for law in ("rpop", "optimal"):
        assert set(doc["laws"][law]) >= {"total_dv", "integrated_u2", "duration"}
    assert set(doc["qp"]) >= {"n", "solver", "objective", "closed_form_objective", "relative_error"}
    assert doc["qp"]["n"] == 200 and doc["qp"]["solver"] == "clarabel"
    assert doc["laws"]["rpop"]["total_dv"] == pytest.approx(compare_laws(_problem(RBAR_TOML)).rpop.total_dv)


def test_cli_table_and_light_imports():
    code = (
        "import sys; from rpoplan.cli import main; "
        f"rc = main(['glideslope', {str(VBAR_TOML)!r}, '--steps', '50']); "
        "assert rc == 0; assert 'cvxpy' not in sys.modules and 'matplotlib' not in sys.modules, 'heavy import'"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "RPOP glideslope" in out.stdout
    # The printed RPOP Δv against the paper's 0.2372 m/s, to the documented 0.5 % (CW here, central
    # gravity in the paper; docs/glideslope.md): 0.23713 does not round to 0.2372.
    dv_line = next(line for line in out.stdout.splitlines() if line.startswith("total dv"))
    assert float(dv_line.split()[-2]) == pytest.approx(ZC['vbar']['rpop'][0], rel=5e-3)
    assert "cross-check" in out.stdout and "agrees" in out.stdout


def test_cli_errors_are_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(RBAR_TOML.read_text().replace("rf = 15.0", "rf = 300.0"))
    out = _run_cli(str(bad))
    assert out.returncode == 2
    assert "glideslope.rf" in out.stderr and "Traceback" not in out.stderr
    out = _run_cli(str(RBAR_TOML), "--solver", "nope")
    assert out.returncode == 2 and "nope" in out.stderr and "Traceback" not in out.stderr


def test_vandermonde_confluent_vbar():
    # Eq. (60) corrected (Δt e^{λΔt} = Σ k α_k λ^{k−1}) in the literal eq. (56)
    # reproduces expm for V-bar; the printed left side λ e^{λΔt} = 0 at λ = 0
    # would force α1 = 0 instead of Δt (eq. 62).
    ch = CayleyHamilton.from_angle(0.0, W)
    E = stm_expm(0.0, W, 2000.0)
    assert _rel_err(ch.stm(2000.0, method="vandermonde"), E) < 1e-8
    assert ch.alphas_vandermonde(2000.0)[1] == pytest.approx(2000.0, rel=1e-9)
