"""Linear covariance analysis: error models, the norm distribution, LinCov against independent formulations
and against its own Monte Carlo (statistical tests with fixed seeds and stated false-alarm rates)."""

from __future__ import annotations

import json
import math
import warnings

import mpmath as mp
import numpy as np
import pytest
from conftest import PROBLEMS, numerical_example_dict
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import special, stats

import rpoplan
from rpoplan import ScenarioError
from rpoplan.cli import main
from rpoplan.lincov import NormDistribution, linear_covariance
from rpoplan.scenario._error_models import parse_execution, parse_navigation
from rpoplan.sweep import BLOCK, compare_linear, sweep
from rpoplan.sweep._compare_linear import compare_results

LINCOV = PROBLEMS / "dannemiller-lincov.toml"
SIGMA = [1000.0, 1000.0, 1000.0, 1.0, 1.0, 1.0]


def _scenario(**dispersion) -> rpoplan.Scenario:
    d = numerical_example_dict()
    if dispersion:
        d["dispersion"] = dispersion
    return rpoplan.Scenario.from_dict(d)


# --------------------------------------------------------------------------- error models
def test_the_bundled_lincov_scenario_parses_every_error_model():
    sc = rpoplan.load_scenario(LINCOV)
    d = sc.extensions["dispersion"]
    assert d.guidance == "closed-loop" and d.has_errors
    nav = d.navigation.for_burn("TPI")
    assert nav.range_scaled and nav.position_per_range == 2e-4 and nav.velocity_floor == 0.01
    # 1σ at a range of 1e6 ft: √((2e-4 · 1e6)² + 10²) ft and √((5e-8 · 1e6)² + 0.01²) ft/s.
    np.testing.assert_allclose(nav.sigma_at(1e6), [math.hypot(200, 10)] * 3 + [math.hypot(0.05, 0.01)] * 3)
    g = d.execution.for_burn("NC")
    assert (g.proportional, g.fixed) == (0.005, 0.01) and g.pointing == pytest.approx(math.radians(0.5), rel=1e-15)


def test_per_burn_entries_override_the_default_and_keep_its_other_keys():
    ev = {"NC": 0.0, "TPF": 1.0}
    exe = parse_execution({"proportional": 0.01, "pointing_deg": 1.0, "burns": {"TPF": {"fixed": 0.2}}},
                          length_unit="m", events=ev)
    assert exe.for_burn("NC").fixed == 0.0
    tpf = exe.for_burn("TPF")
    assert (tpf.proportional, tpf.fixed) == (0.01, 0.2) and tpf.pointing == pytest.approx(math.radians(1.0))
    nav = parse_navigation({"burns": {"TPF": {"sigma": [1, 1, 1, 0.1, 0.1, 0.1]}}}, length_unit="m", events=ev)
    assert nav.for_burn("NC") is None and nav.for_burn("TPF").sigma_at(5.0)[3] == 0.1


@pytest.mark.parametrize("table, field, words", [
    ({"navigation": {"covariance": np.diag([1.0, 1, 1, 1, 1, 1]).tolist(), "sigma": [1] * 6}},
     "dispersion.navigation", "exactly one of sigma"),
    ({"navigation": {"sigma": [1, 1, -1, 0, 0, 0]}}, "dispersion.navigation.sigma[2]", "negative"),
    ({"navigation": {"position_per_range": -0.1}}, "dispersion.navigation.position_per_range", "≥ 0"),
    ({"navigation": {"burns": {"MC": {"sigma": [1] * 6}}}}, "dispersion.navigation.burns.MC", "did you mean 'NC'"),
    ({"execution": {"pointing": 0.5}}, "dispersion.execution.pointing", "did you mean pointing_deg"),
    ({"execution": {"proportional": 0.7}}, "dispersion.execution.proportional", "not a burn-execution error"),
    ({"execution": {"fixd": 0.1}}, "dispersion.execution.fixd", "did you mean 'fixed'"),
    ({"guidance": "closed"}, "dispersion.guidance", "did you mean 'closed-loop'"),
])
def test_bad_error_models_name_the_field(table, field, words):
    with pytest.raises(ScenarioError) as e:
        _scenario(sigma=SIGMA, **table)
    assert e.value.field == field and words in str(e.value)


def test_a_non_psd_navigation_covariance_names_its_entry_and_a_singular_one_is_accepted():
    C = np.diag([100.0**2] * 3 + [0.1**2] * 3)
    C[0, 3] = C[3, 0] = 1.5 * 100 * 0.1  # correlation 1.5
    with pytest.raises(ScenarioError) as e:
        _scenario(sigma=SIGMA, navigation={"covariance": C.tolist()})
    assert e.value.field == "dispersion.navigation.covariance[0][3]" and "correlation" in str(e.value)
    C[0, 3] = C[3, 0] = 100 * 0.1  # perfectly correlated x and ẋ: singular, positive semidefinite
    sc = _scenario(sigma=SIGMA, navigation={"covariance": C.tolist()})
    res = linear_covariance(sc)
    np.testing.assert_allclose(res.navigation_covariance[2], C, rtol=1e-15)
    assert np.all(np.isfinite(res.dv_covariance))


def test_errors_alone_need_no_initial_dispersion_and_the_sigma_table_is_still_checked():
    sc = _scenario(execution={"fixed": 0.01})
    assert not np.any(sc.extensions["dispersion"].covariance)
    with pytest.raises(ScenarioError) as e:
        _scenario(seed=1)
    assert e.value.field == "dispersion" and "exactly one of sigma" in str(e.value)


# --------------------------------------------------------------------------- the norm distribution
def _ruben_cdf(lam, delta2, c0, x, terms=20000):
    """P(c0 + Σ λ_j χ'²₁(δ_j²) ≤ x) by Ruben's (1962) mixture of central chi-squares, written here from the
    MGF (another formulation than the code's Fourier inversion): with β = min λ, c_j = 1 − β/λ_j,
    Q = β Σ_k a_k χ²_{n+2k}, a_0 = Π (β/λ_j)^½ e^{−Σδ²/2}, (m+1) a_{m+1} = Σ_{k≤m} h_k a_{m−k},
    h_k = ½ Σ_j [c_j^{k+1} + δ_j² (1 − c_j)(k + 1) c_j^k].  The truncation error is ≤ 1 − Σ a_k."""
    lam, d2 = np.asarray(lam, float), np.asarray(delta2, float)
    n, beta = lam.size, lam.min()
    c = 1.0 - beta / lam
    k = np.arange(terms)
    h = 0.5 * (np.power.outer(c, k + 1) + (d2 * (1 - c))[:, None] * (k + 1) * np.power.outer(c, k)).sum(axis=0)
    a = np.zeros(terms)
    a[0] = np.prod(np.sqrt(beta / lam)) * math.exp(-0.5 * d2.sum())
    for m in range(terms - 1):
        a[m + 1] = (h[: m + 1] @ a[m::-1]) / (m + 1)
        if a[: m + 2].sum() > 1 - 1e-15 and a[m + 1] < 1e-18:
            a = a[: m + 2]
            break
    y = max(x - c0, 0.0) / beta
    cdf = float(a @ special.gammainc((n + 2 * np.arange(a.size)) / 2.0, y / 2.0))
    return cdf, 1.0 - a.sum()


def _norm_cdf_1d(lam, b, r):
    """P(|√λ (z + b)| ≤ r) for z ~ N(0, 1): the rank-1 case in closed form."""
    s = r / math.sqrt(lam)
    return stats.norm.cdf(s - b) - stats.norm.cdf(-s - b)


def test_a_rank_one_covariance_matches_the_closed_form():
    # ‖x‖ with x = (μ + √λ z) e: a folded normal whose characteristic function decays like u^{-1/2} (the
    # hard case for Fourier inversion: the smoothed sum is used).
    mu, lam = 1.2, 0.45**2
    d = NormDistribution.of([mu, 0, 0], np.diag([lam, 0, 0]))
    for p in (0.5, 0.95, 0.997):
        q, err = d.quantile([p])
        lo, hi = q[0] - err[0], q[0] + err[0]
        assert _norm_cdf_1d(lam, mu / math.sqrt(lam), lo) <= p <= _norm_cdf_1d(lam, mu / math.sqrt(lam), hi)
        assert err[0] < 2e-3 * 0.45  # the bracket is narrow: a thousandth of σ
    m, em = d.mean()
    # E|N(μ, σ²)| = σ√(2/π) e^{−μ²/2σ²} + μ (1 − 2Φ(−μ/σ))
    s = math.sqrt(lam)
    exact = s * math.sqrt(2 / math.pi) * math.exp(-mu**2 / (2 * lam)) + mu * (1 - 2 * stats.norm.cdf(-mu / s))
    assert abs(m - exact) <= em + 1e-12


def test_an_isotropic_vector_matches_the_noncentral_chi_distribution():
    # ‖x‖/σ for x ~ N(μ, σ² I₃) is non-central chi with 3 degrees of freedom and non-centrality |μ|/σ.
    mu, s = np.array([3.0, -1.0, 2.0]), 0.7
    d = NormDistribution.of(mu, s * s * np.eye(3))
    a = float(np.linalg.norm(mu)) / s
    r = np.array([2.0, 3.5, 4.0, 5.0])
    lo, hi = d.cdf(r)
    exact = stats.ncx2.cdf((r / s) ** 2, 3, a * a)
    assert np.all(lo <= exact) and np.all(exact <= hi) and np.all(hi - lo < 1e-9)
    m, em = d.mean()
    # E of the non-central chi (3 dof): σ [√(2/π) e^{−a²/2} + (a + 1/a) erf(a/√2)]
    exact_mean = s * (math.sqrt(2 / math.pi) * math.exp(-a * a / 2) + (a + 1 / a) * math.erf(a / math.sqrt(2)))
    assert abs(m - exact_mean) <= em + 1e-13 and em < 1e-10


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    lam=st.lists(st.floats(0.02, 1.0), min_size=1, max_size=4),
    shift=st.lists(st.floats(-8.0, 8.0), min_size=4, max_size=4),
    null_mean=st.floats(0.0, 3.0),
    p=st.sampled_from([0.5, 0.9, 0.99, 0.997]),
)
def test_cdf_brackets_and_quantiles_hold_against_ruben_series(lam, shift, null_mean, p):
    # Random spectra (including near-central and strongly non-central components, and a null
    # direction carrying part of the mean): the bracket must contain Ruben's value.
    n = len(lam)
    lam = np.array(lam)
    b = np.array(shift[:n]) * np.sqrt(lam)  # mean along each eigenvector
    Q, _ = np.linalg.qr(np.random.default_rng(n).standard_normal((n + 1, n + 1)))
    P = Q[:, :n] @ np.diag(lam) @ Q[:, :n].T  # rank n in n + 1 dimensions
    mu = Q[:, :n] @ b + Q[:, n] * null_mean
    d = NormDistribution.of(mu, P)
    q, err = d.quantile([p])
    ref_lo, tail_lo = _ruben_cdf(lam, b**2 / lam, null_mean**2, float((q[0] - err[0]) ** 2))
    ref_hi, tail_hi = _ruben_cdf(lam, b**2 / lam, null_mean**2, float((q[0] + err[0]) ** 2))
    assert ref_lo - tail_lo <= p + 1e-12 and p - 1e-12 <= ref_hi + tail_hi
    x = float(q[0] ** 2)
    lo, hi = d.cdf_sq([x])
    ref, tail = _ruben_cdf(lam, b**2 / lam, null_mean**2, x)
    assert lo[0] - 1e-12 <= ref + tail and ref - 1e-12 <= hi[0]


def test_the_mean_matches_gauss_hermite_quadrature():
    mu = np.array([20.0, 1.0, -2.0])
    P = np.diag([0.25, 0.04, 0.01])
    P[0, 1] = P[1, 0] = 0.05
    L = np.linalg.cholesky(P)
    x, w = np.polynomial.hermite_e.hermegauss(60)
    w = w / w.sum()
    Z = np.stack(np.meshgrid(x, x, x, indexing="ij"), -1).reshape(-1, 3)
    W = np.einsum("i,j,k->ijk", w, w, w).reshape(-1)
    r = np.linalg.norm(mu + Z @ L.T, axis=1)
    m, em = NormDistribution.of(mu, P).mean()
    assert abs(m - W @ r) <= em + 1e-11
    sd, esd = NormDistribution.of(mu, P).std()
    assert abs(sd - math.sqrt(W @ r**2 - (W @ r) ** 2)) <= esd + 1e-9


# --------------------------------------------------------------------------- LinCov against other formulations
def _cw_gains_mpmath():
    """G = −B⁻¹A of the numerical example from the CW closed forms and the paper's rows, in 40 digits."""
    mp.mp.dps = 40
    w = 2 * mp.pi / 5400
    t0 = mp.mpf(1000)
    tb = [t0, t0 + mp.mpf(5) / 2 * 5400, None, None, None]
    tb[2] = tb[1] + mp.mpf(2) / 5 * 5400
    tb[3] = tb[2] + mp.mpf(1) / 2 * 5400
    tb[4] = tb[3] + mp.mpf(130) / 360 * 5400

    def phi(tau):
        s, c = mp.sin(w * tau), mp.cos(w * tau)
        return mp.matrix([
            [1, 0, 6 * (w * tau - s), (4 * s - 3 * w * tau) / w, 0, 2 * (1 - c) / w],
            [0, c, 0, 0, s / w, 0],
            [0, 0, 4 - 3 * c, 2 * (c - 1) / w, 0, s / w],
            [0, 0, 6 * w * (1 - c), 4 * c - 3, 0, 2 * s],
            [0, -w * s, 0, 0, c, 0],
            [0, 0, 3 * w * s, -2 * s, 0, c],
        ])

    def unit(i):
        r = [0] * 6
        r[i] = 1
        return r

    rows = [(2, unit(2)), (2, unit(5)), (2, [0, 0, 3 * w**2, -2 * w, 0, 0]), (3, [mp.tan(0.5), 0, 1, 0, 0, 0])]
    rows += [(4, unit(i)) for i in range(6)]
    cols = [(0, 0), (1, 0), (2, 0), (2, 2), (3, 0), (3, 1), (3, 2), (4, 0), (4, 1), (4, 2)]
    A = mp.matrix(10, 6)
    B = mp.matrix(10, 10)
    for i, (ev, c) in enumerate(rows):
        cr = mp.matrix([c])
        a = cr * phi(tb[ev] - t0)
        for j in range(6):
            A[i, j] = a[0, j]
        for j, (bk, ax) in enumerate(cols):
            if bk <= ev:
                B[i, j] = (cr * phi(tb[ev] - tb[bk]))[0, 3 + ax]
    return -(B**-1) * A, cols


@pytest.mark.parametrize("guidance", ["closed-loop", "open-loop"])
def test_pure_initial_dispersion_equals_g_p_gt_computed_independently(guidance):
    G, cols = _cw_gains_mpmath()
    C = np.diag(np.square(SIGMA))
    C[0, 3] = C[3, 0] = 0.4 * 1000 * 1.0
    C[2, 5] = C[5, 2] = -0.3 * 1000 * 1.0
    ref = np.array((G * mp.matrix(C.tolist()) * G.T).tolist(), dtype=float)
    res = linear_covariance(_scenario(covariance=C.tolist()), guidance=guidance)
    assert not res.warnings
    flat = [(k, a) for k, a in cols]
    got = res.dv_joint_covariance[np.ix_(*[[3 * k + a for k, a in flat]] * 2)]
    # 1e-12 relative to each entry's own scale √(Σ_ii Σ_jj); the in-plane TPI and TPF components do not
    # depend on the initial state at all (Σ_ii ≈ 1e-80 in 40 digits), and theirs are judged against ‖Σ‖.
    scale = np.sqrt(np.outer(np.diag(ref), np.diag(ref)))
    norm = np.linalg.norm(ref, 2)
    tol = np.where(scale >= 1e-6 * norm, 1e-12 * scale, 1e-12 * norm)
    bad = np.argwhere(np.abs(got - ref) > tol)
    assert bad.size == 0, [(flat[i], flat[j], got[i, j], ref[i, j]) for i, j in bad[:3]]
    # Axes a burn does not command get nothing.
    sel = {3 * k + a for k, a in flat}
    other = [i for i in range(15) if i not in sel]
    assert not np.any(res.dv_joint_covariance[other])


def test_zero_errors_give_zero_covariances():
    sc = _scenario(sigma=[0.0] * 6, navigation={"sigma": [0.0] * 6},
                   execution={"proportional": 0.0, "fixed": 0.0, "pointing": 0.0})
    for guidance in ("closed-loop", "open-loop"):
        res = linear_covariance(sc, guidance=guidance)
        for a in (res.dv_covariance, res.dv_joint_covariance, res.state_before, res.state_after,
                  res.constraint_covariance, res.navigation_covariance, res.execution_covariance):
            assert not np.any(a)
        assert not np.any(res.state_covariance(np.linspace(1000.0, 21310.0, 7)))
        burns, total = res.magnitudes()
        for b in burns:
            assert b.std == 0.0 and b.quantiles == (b.nominal,) * len(b.levels)
        assert total.lower == total.upper == (pytest.approx(total.nominal, rel=1e-15),) * len(total.levels)


def test_a_memoised_nominal_plan_reissues_its_warnings_and_keeps_results(monkeypatch):
    # Every later stage made to warn: the second analysis of the same scenario (its nominal plan memoised)
    # warns as the first did, open loop does not warn about re-targeting it does not fly, and the
    # memoised analysis gives the same numbers as the first.
    from rpoplan.lincov import _plan

    monkeypatch.setattr(_plan, "WARN_CONDITION", 1.0)
    sc = rpoplan.load_scenario(LINCOV)
    runs, said = [], []
    for _ in range(2):
        with pytest.warns(rpoplan.IllConditionedWarning) as rec:
            runs.append(linear_covariance(sc))
        said.append(sorted(str(w.message) for w in rec))
    assert said[0] == said[1] and any("the re-targeting at NH" in m for m in said[0])
    np.testing.assert_array_equal(runs[0].dv_covariance, runs[1].dv_covariance)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        linear_covariance(sc, guidance="open-loop")


def test_the_nominal_plan_is_memoised_on_the_scenario_object_itself():
    # The key holds the scenario (no id to be reused after a collection); an equal scenario read again is
    # another object and is analysed anew.
    from rpoplan.assembly import MAX_CONDITION
    from rpoplan.lincov import _plan

    sc = rpoplan.load_scenario(LINCOV)
    first = _plan._nominal(sc, MAX_CONDITION)
    assert _plan._nominal(sc, MAX_CONDITION) is first and (sc, MAX_CONDITION) in _plan._MEMO
    assert _plan._nominal(rpoplan.load_scenario(LINCOV), MAX_CONDITION) is not first


def test_state_covariance_on_a_grid_is_the_transition_of_the_event_covariances():
    res = linear_covariance(rpoplan.load_scenario(LINCOV))
    sc = rpoplan.load_scenario(LINCOV)
    t = res.burn_times
    # At each burn the post-burn covariance; between burns Φ P Φᵀ of the last one; before the first, P₀'s.
    np.testing.assert_allclose(res.state_covariance(t), res.state_after, rtol=1e-12, atol=0)
    mid = 0.5 * (t[1] + t[2])
    phi = sc.model.stm(mid, t[1])
    np.testing.assert_allclose(res.state_covariance([mid])[0], phi @ res.state_after[1] @ phi.T, rtol=1e-12)
    phi2 = sc.model.stm(t[2], t[1])
    np.testing.assert_allclose(res.state_before[2], phi2 @ res.state_after[1] @ phi2.T, rtol=1e-12)
    nom = res.nominal_state(t)
    plan = rpoplan.solve(sc)
    np.testing.assert_allclose(nom[-1], np.zeros(6), atol=1e-6)  # the plan ends at the target
    np.testing.assert_allclose(nom[:, 3:] - res.nominal_before[:, 3:], [b.dv for b in plan.burns], atol=1e-12)


def test_gates_moments_match_a_direct_simulation_of_the_model():
    # The Gates model drawn here sample by sample (a rotation of ĉ by an angle θ ⊥ ĉ built from two
    # perpendicular unit vectors, magnitude (1 + ε_p)|c| + ε_f) for a Gaussian command c, 10⁶ draws,
    # against GatesSpec.moments: E[v] = κ₁ E[c] and Cov(v − κ₁ c) = Q.
    from rpoplan.scenario._error_models import GatesSpec

    rng = np.random.default_rng(7)
    g = GatesSpec(proportional=0.02, fixed=0.3, pointing=0.1)
    c_mean = np.array([1.5, -0.5, 0.25])
    P = np.array([[1.0, 0.3, 0.0], [0.3, 0.5, 0.1], [0.0, 0.1, 0.2]])
    n = 1_000_000
    c = c_mean + rng.standard_normal((n, 3)) @ np.linalg.cholesky(P).T
    u = c / np.linalg.norm(c, axis=1, keepdims=True)
    a = np.cross(u, np.where(np.abs(u[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]]))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = np.cross(u, a)
    th = g.pointing * (rng.standard_normal((n, 1)) * a + rng.standard_normal((n, 1)) * b)
    t = np.linalg.norm(th, axis=1, keepdims=True)
    mag = (1 + g.proportional * rng.standard_normal((n, 1))) * np.linalg.norm(c, axis=1, keepdims=True) \
        + g.fixed * rng.standard_normal((n, 1))
    v = mag * (np.cos(t) * u + np.sin(t) * th / t)
    k1, Q = g.moments(c_mean, P)
    e = v - k1 * c
    # Means within 5 standard errors, each entry of Cov(e) and of Cov(e, c) too (false-alarm rate < 1e-4).
    se_m = v.std(axis=0) / math.sqrt(n)
    assert np.all(np.abs(v.mean(axis=0) - k1 * c_mean) <= 5 * se_m)
    d = e - e.mean(axis=0)
    emp = d.T @ d / n
    se = np.sqrt((d[:, :, None] * d[:, None, :]).var(axis=0) / n)
    assert np.all(np.abs(emp - Q) <= 5 * se)
    dc = c - c.mean(axis=0)
    cross = d.T @ dc / n
    se_x = np.sqrt((d[:, :, None] * dc[:, None, :]).var(axis=0) / n)
    assert np.all(np.abs(cross) <= 5 * se_x)



@pytest.mark.parametrize("ratio", [8.0, 20.0, 60.0])
@pytest.mark.parametrize("mean, variances", [
    ([0.0, 0.0, 1.0], [1.0, 1e-4, 1e-8]),   # the mean along the covariance's smallest axis
    ([0.0, 1.0, 0.0], [1.0, 1e-3, 1e-6]),
    ([0.6, 0.0, 0.8], [1.0, 1e-2, 1e-6]),   # oblique: the hardest case for the log-s trapezoidal rule
])
def test_direction_moment_matches_a_gauss_hermite_cube(mean, variances, ratio):
    # E[ĉĉᵀ] as a 3-D Gauss–Hermite product rule (60³ nodes) of ccᵀ/|c|², another formulation than
    # direction_moment's 1-D integral in s.  With |c̄| ≥ 8 σ_max the integrand is analytic far from the
    # nodes, so the cube is exact to ~3e-14 (60 against 80 nodes); the quadrature in s at the step it uses
    # is held to 1e-12 (a step of 0.5, whose error is exp(−π²/h), misses by 1e-10 to 1e-9 here).
    from rpoplan.scenario._error_models import direction_moment

    c = np.asarray(mean)
    rot = np.linalg.qr(np.array([[1.0, 0.2, 0.3], [0.1, 1.0, -0.2], [0.4, 0.0, 1.0]]))[0]
    P = rot @ np.diag(np.asarray(variances) / ratio**2) @ rot.T
    c = rot @ c
    x, w = np.polynomial.hermite_e.hermegauss(60)
    w = w / w.sum()
    lam, V = np.linalg.eigh(P)
    Z = np.stack(np.meshgrid(x, x, x, indexing="ij"), -1).reshape(-1, 3)
    W = np.einsum("i,j,k->ijk", w, w, w).ravel()
    C = c + Z @ (V * np.sqrt(np.clip(lam, 0.0, None))).T
    ref = np.einsum("n,ni,nj->ij", W / (C * C).sum(axis=1), C, C)
    np.testing.assert_allclose(direction_moment(c, P), ref, rtol=0, atol=1e-12)

# --------------------------------------------------------------------------- LinCov against its Monte Carlo
@pytest.fixture(scope="module")
def comparisons():
    """Both guidance modes of the bundled scenario, 10⁵ samples each, fixed seeds."""
    sc = rpoplan.load_scenario(LINCOV)
    out = {}
    for guidance, seed in (("closed-loop", 2006), ("open-loop", 2007)):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            out[guidance] = compare_linear(sc, samples=100_000, seed=seed, guidance=guidance)
    return out


@pytest.mark.parametrize("guidance", ["closed-loop", "open-loop"])
def test_lincov_agrees_with_monte_carlo_with_all_three_error_sources(comparisons, guidance):
    # Family-wise false-alarm rate 1e-3 over every figure (Bonferroni): a correct implementation fails
    # this for at most one seed in a thousand.  Every covariance entry of every burn's Δv, every
    # constraint and the arrival state, their means, and each burn's magnitude statistics and percentiles.
    c = comparisons[guidance]
    assert c.samples == 100_000 and c.alpha == 1e-3
    groups = {r.group for r in c.rows}
    assert groups == {"mean", "covariance", "magnitude", "total"}
    assert sum(r.group == "covariance" for r in c.rows) == 31 * 32 // 2  # 15 Δv + 10 constraints + 6 states
    assert c.agree, [r.label for r in c.disagreements]


@pytest.mark.parametrize("guidance", ["closed-loop", "open-loop"])
def test_per_entry_99_9_percent_intervals_fail_as_rarely_as_they_should(comparisons, guidance):
    # Each covariance entry against its own 99.9 % interval (z = 3.29): the number of entries outside
    # is at most Binomial(N, 0.001); P(more than 4 of 496) < 2e-4 (the entries are correlated, which
    # spreads the count but keeps its mean).
    c = comparisons[guidance]
    rows = [r for r in c.rows if r.group == "covariance"]
    outside = sum(abs(r.monte_carlo - r.lincov) > 3.2905 * r.sigma + 1e-9 * abs(r.lincov) for r in rows)
    assert outside <= 4


def test_the_comparison_catches_a_wrong_lincov(comparisons):
    # The same Monte Carlo against LinCov without its execution errors (or in the other mode) must disagree.
    c = comparisons["closed-loop"]
    sc = rpoplan.load_scenario(LINCOV)
    d = sc.extensions["dispersion"]
    wrong = linear_covariance(sc, d.with_errors(navigation=d.navigation, execution=None))
    with pytest.warns(Warning, match="disagree"):
        bad = compare_results(wrong, c.sweep)
    assert not bad.agree and any(r.group == "covariance" for r in bad.disagreements)
    other = comparisons["open-loop"].lincov
    with pytest.warns(Warning, match="disagree"):
        assert not compare_results(other, c.sweep).agree


def test_magnitude_percentiles_agree_within_their_sampling_error(comparisons):
    for c in comparisons.values():
        rows = [r for r in c.rows if r.group in ("magnitude", "total") and r.label.startswith("p")]
        assert len(rows) == 5 * 4 + 4
        for r in rows:
            assert r.low <= r.monte_carlo <= r.high and r.agree


# --------------------------------------------------------------------------- the guided Monte Carlo
def test_guided_kernel_without_errors_reproduces_the_plain_sweep_sample_by_sample():
    sc = _scenario(sigma=SIGMA)
    n = 2 * BLOCK + 17
    plain = sweep(sc, samples=n, seed=5)
    for guidance in ("closed-loop", "open-loop"):
        guided = sweep(sc, samples=n, seed=5, guidance=guidance, output_moments=True)
        np.testing.assert_allclose(guided.values, plain.values, rtol=1e-12, atol=1e-12)


def test_guided_sweeps_are_bit_identical_for_any_chunking_and_processes():
    sc = rpoplan.load_scenario(LINCOV)
    n = 5 * BLOCK + 99  # beyond the probe
    a = sweep(sc, samples=n, output_moments=True)
    b = sweep(sc, samples=n, output_moments=True, chunk_size=BLOCK)
    c = sweep(sc, samples=n, output_moments=True, workers=2, chunk_size=2 * BLOCK)
    for other in (b, c):
        assert [(k, s.mean, s.std, s.p50, s.p99, s.max) for k, s in other.stats.items()] == \
               [(k, s.mean, s.std, s.p50, s.p99, s.max) for k, s in a.stats.items()]
        assert np.array_equal(other.output_moments.m2, a.output_moments.m2)
        assert np.array_equal(other.output_moments.mean, a.output_moments.mean)


def test_the_initial_states_do_not_depend_on_the_error_models(tmp_path):
    sc = rpoplan.load_scenario(LINCOV)
    d = sc.extensions["dispersion"]
    p1, p2 = tmp_path / "a.npz", tmp_path / "b.npz"
    sweep(sc, samples=1000, save=p1)
    sweep(sc, d.with_errors(), samples=1000, save=p2)
    a, b = np.load(p1), np.load(p2)
    assert np.array_equal(a["s0"], b["s0"])
    assert a["dv"].shape == (1000, 15) and b["dv"].shape == (1000, 10)  # executed x, y, z of every burn
    assert not np.array_equal(a["burn_dv"], b["burn_dv"])


def test_error_models_need_the_exact_method():
    with pytest.raises(ScenarioError) as e:
        sweep(rpoplan.load_scenario(LINCOV), samples=10, method="min-fuel")
    assert e.value.field == "method" and "exact" in str(e.value)


# --------------------------------------------------------------------------- command line
def test_cli_covariance_prints_the_budget_and_strict_json(capsys):
    assert main(["covariance", str(LINCOV)]) == 0
    out = capsys.readouterr().out
    assert "linear covariance, closed-loop" in out and "p99.7" in out and "arrival (after TPF)" in out
    assert main(["covariance", str(LINCOV), "--json", "--grid", "5", "--guidance", "open-loop"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["guidance"] == "open-loop" and len(doc["burns"]) == 5 and len(doc["grid"]["times"]) == 5
    res = linear_covariance(rpoplan.load_scenario(LINCOV), guidance="open-loop")
    np.testing.assert_allclose(doc["burns"][3]["dv_covariance"], res.dv_covariance[3], rtol=1e-15)
    tot = doc["budget"][-1]
    assert tot["name"] == "total" and tot["budget"] >= doc["total"]["percentiles"][-1]["upper"] - 1e-12


def test_cli_covariance_errors_are_one_line(capsys, tmp_path):
    assert main(["covariance", str(PROBLEMS / "dannemiller-numerical-example.toml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no [dispersion] table" in err
    assert main(["covariance", str(LINCOV), "--plot", str(tmp_path / "x.gif")]) == 2
    err = capsys.readouterr().err
    assert "--plot" in err and err.count("\n") == 1


# --------------------------------------------------------------------------- an eccentric target (Yamanaka–Ankersen)
ECCENTRIC = ("eccentric-leo-numerical-example.toml", "eccentric-gto.toml")


def _eccentric_dict(name: str) -> dict:
    import tomllib

    return tomllib.loads((PROBLEMS / name).read_text())


@pytest.mark.parametrize("name", ECCENTRIC)
@pytest.mark.parametrize("guidance", ["closed-loop", "open-loop"])
def test_pure_initial_dispersion_on_an_eccentric_target_is_g_p_gt(name, guidance):
    # G by central differences of the exact solve itself (solve_exact on the scenario with s0 ± h e_j: the
    # plan is linear in s0, so the differences are exact but for rounding) — neither the gains nor the
    # factor recursion; LinCov's stacked Δv covariance must be G P Gᵀ.  Closed loop re-targets from the
    # true state here (no navigation error), which for a linear plan is the first plan again.
    from rpoplan.exact import solve_exact

    d = _eccentric_dict(name)
    sc = rpoplan.Scenario.from_dict(d)
    assert sc.model.name == "yamanaka-ankersen"
    s0 = np.array(d["initial"]["state"], dtype=float)
    h = np.maximum(np.abs(s0) * 1e-3, [10.0] * 3 + [0.01] * 3)  # ft or m, and per second

    def dv(state):
        dd = json.loads(json.dumps(d))
        dd["initial"]["state"] = [float(v) for v in state]
        return np.concatenate([b.dv for b in solve_exact(rpoplan.Scenario.from_dict(dd)).burns])

    G = np.column_stack([(dv(s0 + h[j] * np.eye(6)[j]) - dv(s0 - h[j] * np.eye(6)[j])) / (2 * h[j])
                         for j in range(6)])
    sig = 0.01 * h
    C = np.diag(sig**2)
    C[0, 3] = C[3, 0] = 0.3 * sig[0] * sig[3]
    d["dispersion"] = {"covariance": C.tolist()}
    res = linear_covariance(rpoplan.Scenario.from_dict(d), guidance=guidance)
    ref = G @ C @ G.T
    # 1e-10 of each entry's scale √(Σ_ii Σ_jj) plus 1e-12 of ‖Σ‖: the differences' rounding leaves ~2e-13
    # of ‖Σ‖ (measured) on the components the initial state hardly moves.  CW in place of YA misses by
    # ~1e-3 at e = 0.001.
    scale = np.sqrt(np.outer(np.diag(ref), np.diag(ref)))
    norm = np.linalg.norm(ref, 2)
    err = np.abs(res.dv_joint_covariance - ref)
    assert np.all(err <= 1e-10 * scale + 1e-12 * norm), (err / (scale + 1e-2 * norm)).max()


def test_lincov_agrees_with_monte_carlo_on_an_eccentric_target():
    # The bundled scenario's three error sources on the e = 0.001 target, closed loop, 10⁵ samples:
    # every figure within its interval at a family-wise false-alarm rate of 1e-3 (fixed seed).
    d = _eccentric_dict("eccentric-leo-numerical-example.toml")
    import tomllib

    d["dispersion"] = tomllib.loads(LINCOV.read_text())["dispersion"]
    sc = rpoplan.Scenario.from_dict(d)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        c = compare_linear(sc, samples=100_000, seed=11)
    assert c.lincov.guidance == "closed-loop" and c.samples == 100_000
    assert sum(r.group == "covariance" for r in c.rows) == 31 * 32 // 2
    assert c.agree, [r.label for r in c.disagreements]
    # The eccentric target changes the answer: the circular scenario's LinCov is not this one.
    circ = linear_covariance(rpoplan.load_scenario(LINCOV))
    assert np.abs(circ.dv_covariance - c.lincov.dv_covariance).max() > 1e-6 * np.abs(circ.dv_covariance).max()


# --------------------------------------------------------------------------- figures
def test_ellipse_points_lie_on_the_k_sigma_contour():
    from rpoplan.plotting._lincov import ellipse_points

    P = np.array([[4.0, 1.5], [1.5, 1.0]])
    e = ellipse_points([1.0, -2.0], P, 3.0) - [1.0, -2.0]
    np.testing.assert_allclose(np.einsum("ni,ij,nj->n", e, np.linalg.inv(P), e), 9.0, rtol=1e-12)
    seg = ellipse_points([0, 0], np.diag([1.0, 0.0]), 2.0)  # singular: a segment on the x axis
    assert np.all(seg[:, 1] == 0) and np.isclose(np.abs(seg[:, 0]).max(), 2.0)


def test_lincov_figures_are_readable_and_show_the_analysis(tmp_path):
    from _readability import check_readable

    from rpoplan import plotting
    from rpoplan.plotting._lincov import arrival_samples, dv_density_curves, event_ellipses

    plt = plotting._common.pyplot()
    sc = rpoplan.load_scenario(LINCOV)
    res = linear_covariance(sc)
    fig = plotting.plot_lincov(res)
    check_readable(fig)
    ells = event_ellipses(res)
    assert [e.name for e in ells] == [*res.burn_names, "arrival"]
    assert len([a for a in fig.axes if a.get_visible()]) == 1 + len(ells)
    np.testing.assert_allclose(ells[-1].sigma, np.sqrt(np.diag(res.arrival_covariance)[[0, 2]]), rtol=1e-12)
    plt.close(fig)
    c = compare_linear(sc, samples=20_000, seed=3)
    fig = plotting.plot_linear_comparison(c)
    check_readable(fig)
    plt.close(fig)
    # The density drawn integrates to the LinCov probability of its range (cdf difference).
    r, pdf = dv_density_curves(res, 3, 2.0, 7.0, n=2001)
    cdf, _ = res.magnitude_distribution(3).cdf(np.array([2.0, 7.0]))
    assert abs(np.trapezoid(pdf, r) - (cdf[1] - cdf[0])) < 1e-5
    # The arrival samples are the guided Monte Carlo's: their covariance matches LinCov's arrival covariance
    # (each variance within 5 standard errors, 16 384 samples: false-alarm rate < 4e-6 over the six).
    S = arrival_samples(sc, sc.extensions["dispersion"], 16384)
    d = S - S.mean(axis=0)
    var = (d * d).mean(axis=0)
    se = np.sqrt(((d * d - var) ** 2).mean(axis=0) / len(S))
    assert np.all(np.abs(var - np.diag(res.arrival_covariance)) <= 5 * se)
    sub = plt.figure(figsize=(16, 7), layout="constrained").subfigures(1, 1)
    assert plotting.plot_lincov(res, fig=sub) is sub
    plt.close("all")


def test_cli_plots_of_covariance_and_compare_linear(tmp_path, capsys):
    out = tmp_path / "cov.png"
    assert main(["covariance", str(LINCOV), "--plot", str(out), "-q"]) == 0
    cap = capsys.readouterr()
    assert out.stat().st_size > 50_000 and cap.out == "" and cap.err == ""
    out2 = tmp_path / "cmp.svg"
    assert main(["sweep", str(LINCOV), "-n", "5000", "--compare-linear", "--plot", str(out2), "-q"]) == 0
    assert out2.stat().st_size > 50_000
    capsys.readouterr()
    # A bad name is refused before any work, naming the option.
    assert main(["sweep", str(LINCOV), "-n", "5000", "--compare-linear", "--plot", str(tmp_path / "x.gif")]) == 2
    err = capsys.readouterr().err
    assert "--plot" in err and err.count("\n") == 1
