"""The perturbed truth model (J2–J4, drag) against formulations written here from the potential and the physics.

* The zonal accelerations are checked against the gradient of the potential
  U = −(μ/r)[1 − Σ Jₙ (a_e/r)ⁿ Pₙ(sin φ)] taken by complex steps (no closed-form gradient), and whole
  trajectories against an integration of the absolute equations of motion with that gradient (not the
  product's Encke form, its frames or its formulas), 1e-9 relative over one day.
* Axially symmetric field, drag off: the energy E = v²/2 + U and the axial angular momentum h_z are
  each conserved (so is the Jacobi-like C = E − ω_E h_z, the energy in the frame rotating with the Earth).
* Drag: the osculating semi-major axis falls at the rate of the analytic decay of a circular orbit,
  da/dt = −(ρ/B) √(μa) ⟨√(1 + ω_E² a³ cos²φ/μ)⟩ (polar orbit: the co-rotating atmosphere adds only speed).
* The frames: relative velocities are the time derivatives of the relative coordinates (central
  differences of the output), so the rotation of the osculating plane is accounted for.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rpoplan import ScenarioError
from rpoplan._units import MU_EARTH, R_EARTH
from rpoplan.scenario import Scenario
from rpoplan.verify import CircularOrbit, KeplerOrbit, TruthModel, iterate, verify
from rpoplan.verify._forces import Perturbations

from conftest import PROBLEMS

# EGM96 (Lemoine et al. 1998), normalised C̄n0 → Jn = −√(2n+1) C̄n0: typed here from the source, not imported.
J_REF = {2: math.sqrt(5) * 0.484165371736e-3, 3: -math.sqrt(7) * 0.957254173792e-6, 4: -3 * 0.539873863789e-6}
AE = 6378136.3
W_EARTH = 7.292115e-5
DAY = 86400.0


def legendre(n, x):
    return {2: (3 * x**2 - 1) / 2, 3: (5 * x**3 - 3 * x) / 2, 4: (35 * x**4 - 30 * x**2 + 3) / 8}[n]


def potential(r, J, central=True):
    """U(r), or its zonal part alone (works on complex r for the complex-step gradient)."""
    rn = np.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2)
    s = r[2] / rn
    zonal = MU_EARTH / rn * sum(j * (AE / rn) ** n * legendre(n, s) for n, j in J.items())
    return zonal - MU_EARTH / rn if central else zonal


def gradient(r, J, h=1e-20, central=True):
    """−∇U by complex steps: Im U(r + i h e_k)/h, exact to rounding."""
    g = np.empty(3)
    for k in range(3):
        rc = np.array(r, dtype=complex)
        rc[k] += 1j * h
        g[k] = -potential(rc, J, central).imag / h
    return g


def integrate_absolute(X0, J, t_end, times):
    def rhs(t, y):
        return np.concatenate([y[3:], gradient(y[:3], J)])

    sol = solve_ivp(rhs, (0.0, t_end), X0, method="DOP853", rtol=1e-13, atol=1e-9, t_eval=times)
    return sol.y.T


def test_zonal_acceleration_is_the_gradient_of_the_potential():
    rng = np.random.default_rng(1)
    for terms in (("j2",), ("j3",), ("j4",), ("j2", "j3", "j4")):
        p = Perturbations(terms, inclination=0.5)
        acc = p.acceleration(MU_EARTH)
        J = {int(t[1]): J_REF[int(t[1])] for t in terms}
        for _ in range(20):
            r = rng.normal(size=3)
            r *= rng.uniform(6.6e6, 4.2e7) / np.linalg.norm(r)
            a = np.array(acc(*r, 0, 0, 0, 1.0))
            assert np.allclose(a, gradient(r, J, central=False), rtol=1e-12, atol=1e-14 * np.linalg.norm(a)), terms


@pytest.mark.parametrize("terms", [("j2",), ("j2", "j3", "j4")])
def test_one_day_against_the_potential_integrated_in_absolute_form(terms):
    orbit = KeplerOrbit(6378137.0 + 600e3, 0.02, theta0=0.4, epoch=0.0)
    pert = Perturbations(terms, inclination=math.radians(63.0), raan=0.7, node_angle=1.1)
    tm = TruthModel(orbit, perturbations=pert, frame="rectilinear")
    times = np.linspace(0.0, DAY, 7)
    s0 = [-1200.0, 300.0, 400.0, 0.3, -0.2, 0.9]
    tr = tm.propagate(0.0, s0, times)
    J = {int(t[1]): J_REF[int(t[1])] for t in terms}
    X_t = integrate_absolute(tm.initial_target_state(), J, DAY, times)
    X_c = integrate_absolute(tm.initial_target_state() + tr.relative[0], J, DAY, times)
    r = np.linalg.norm(X_t[:, :3], axis=1)
    assert np.max(np.linalg.norm(tr.target[:, :3] - X_t[:, :3], axis=1) / r) < 1e-9
    chaser = tr.target + tr.relative
    assert np.max(np.linalg.norm(chaser[:, :3] - X_c[:, :3], axis=1) / r) < 1e-9
    assert np.max(np.linalg.norm(chaser[:, 3:] - X_c[:, 3:], axis=1) / np.linalg.norm(X_c[:, 3:], axis=1)) < 1e-9


def test_energy_and_axial_angular_momentum_are_conserved_with_drag_off():
    orbit = KeplerOrbit(6378137.0 + 700e3, 0.05, theta0=2.0)
    tm = TruthModel(orbit, perturbations=Perturbations(("j2", "j3", "j4"), inclination=1.0, node_angle=0.3))
    times = np.linspace(0.0, DAY, 25)
    tr = tm.propagate(0.0, [2000.0, -500.0, 800.0, 0.5, 1.0, -0.4], times)
    for X in (tr.target, tr.target + tr.relative):
        E = 0.5 * np.sum(X[:, 3:] ** 2, axis=1) + np.array([potential(x[:3], J_REF) for x in X])
        hz = X[:, 0] * X[:, 4] - X[:, 1] * X[:, 3]
        C = E - W_EARTH * hz
        assert np.ptp(E) / abs(E[0]) < 1e-11
        assert np.ptp(hz) / abs(hz[0]) < 1e-11
        assert np.ptp(C) / abs(C[0]) < 1e-11
    # J2 alone does not conserve the Keplerian energy: the test can tell the terms apart.
    X = tr.target
    kepler = 0.5 * np.sum(X[:, 3:] ** 2, axis=1) - MU_EARTH / np.linalg.norm(X[:, :3], axis=1)
    assert np.ptp(kepler) / abs(kepler[0]) > 1e-5


def test_drag_lowers_the_semi_major_axis_at_the_analytic_rate():
    from rpoplan.dynamics._gravity import density

    a0 = R_EARTH + 420e3
    B = 80.0
    orbit = CircularOrbit(a0)
    tm = TruthModel(orbit, perturbations=Perturbations(("drag",), inclination=math.pi / 2, target_ballistic=B,
                                                       chaser_ballistic=B / 2))
    span = DAY / 2
    times = np.linspace(0.0, span, 3)
    tr = tm.propagate(0.0, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], times)
    X = tr.target
    r, v2 = np.linalg.norm(X[:, :3], axis=1), np.sum(X[:, 3:] ** 2, axis=1)
    a = 1.0 / (2.0 / r - v2 / MU_EARTH)
    eps_u = np.linspace(0, 2 * math.pi, 4001)[:-1]

    def rate(t, y):
        f = np.mean(np.sqrt(1.0 + W_EARTH**2 * y[0] ** 3 * np.cos(eps_u) ** 2 / MU_EARTH))
        return [-density(y[0] - R_EARTH) / B * math.sqrt(MU_EARTH * y[0]) * f]

    ref = solve_ivp(rate, (0, span), [a0], rtol=1e-10, t_eval=times).y[0]
    decay, decay_ref = a0 - a[-1], a0 - ref[-1]
    assert decay_ref > 50.0  # metres: the test measures something
    assert abs(decay - decay_ref) < 1e-5 * decay_ref  # measured 1.7e-7
    # The chaser (half the ballistic coefficient) decays about twice as fast: differential drag.
    Xc = X + tr.relative
    ac = 1.0 / (2.0 / np.linalg.norm(Xc[:, :3], axis=1) - np.sum(Xc[:, 3:] ** 2, axis=1) / MU_EARTH)
    assert abs((a0 - ac[-1]) / decay - 2.0) < 0.01


@pytest.mark.parametrize("frame", ["curvilinear", "rectilinear"])
def test_relative_velocities_are_the_derivatives_of_the_coordinates(frame):
    orbit = CircularOrbit(R_EARTH + 400e3)
    tm = TruthModel(orbit, frame=frame, perturbations=Perturbations(("j2", "j3"), inclination=0.9, node_angle=0.5))
    t = 3000.0
    h = 2.0
    times = np.array([t - 2 * h, t - h, t + h, t + 2 * h, t])
    tr = tm.propagate(0.0, [-3000.0, 1500.0, 900.0, 1.0, -0.8, 0.5], times)
    s = tr.states
    deriv = (8 * (s[2, :3] - s[1, :3]) - (s[3, :3] - s[0, :3])) / (12 * h)
    assert np.allclose(deriv, s[4, 3:], rtol=0, atol=2e-8)


def test_zero_coefficients_reproduce_the_two_body_model():
    orbit = KeplerOrbit(R_EARTH + 1500e3, 0.1, theta0=0.7)
    s0 = [-5000.0, 200.0, 300.0, 1.0, 0.1, -0.5]
    times = np.linspace(0.0, 2 * orbit.period, 5)
    for frame in ("curvilinear", "rectilinear"):
        ref = TruthModel(orbit, frame=frame).propagate(0.0, s0, times, [1000.0], [[0.3, -0.2, 0.1]])
        p = Perturbations(("j2",), inclination=1.2, raan=2.0, node_angle=0.4, zonal=((2, 0.0),))
        got = TruthModel(orbit, frame=frame, perturbations=p).propagate(0.0, s0, times, [1000.0], [[0.3, -0.2, 0.1]])
        assert np.allclose(got.states[:, :3], ref.states[:, :3], rtol=0, atol=1e-6)
        assert np.allclose(got.states[:, 3:], ref.states[:, 3:], rtol=0, atol=1e-9)


def _example(extra_target="i_deg = 51.6\n", truth="[truth]\nj2 = true\n"):
    import tomllib

    text = (PROBLEMS / "dannemiller-numerical-example.toml").read_text()
    text = text.replace("period = 5400.0", "period = 5400.0\n" + extra_target, 1)
    return Scenario.from_dict(tomllib.loads(text + "\n" + truth))


def test_scenario_truth_table_and_its_errors():
    sc = _example(truth="[truth]\nj2 = true\ndrag = true\ntarget_ballistic_coefficient = 100.0\n"
                        "chaser_ballistic_coefficient = 50.0\n")
    tm = TruthModel.from_scenario(sc)
    assert tm.perturbations.terms == ("drag", "j2")
    assert tm.perturbations.inclination == pytest.approx(math.radians(51.6))
    assert TruthModel.from_scenario(sc, terms=()).perturbed is False
    with pytest.raises(ScenarioError) as e:
        _example(truth="[truth]\ndrag = true\ntarget_ballistic_coefficient = 100.0\n")
    assert e.value.field == "truth.chaser_ballistic_coefficient"
    with pytest.raises(ScenarioError) as e:
        _example(truth="[truth]\nj5 = true\n")
    assert "j5" in str(e.value)
    with pytest.raises(ScenarioError) as e:
        _example(truth="[truth]\nj2 = 1\n")
    assert e.value.field == "truth.j2"
    with pytest.raises(ScenarioError) as e:
        _example(extra_target="i_deg = 200.0\n")
    assert e.value.field == "target.i_deg"
    with pytest.raises(ScenarioError) as e:  # a perturbed truth needs the orientation
        TruthModel.from_scenario(_example(extra_target=""))
    assert e.value.field == "target.i_deg"


def test_iterative_targeting_converges_in_j2_and_drag():
    sc = _example(truth="[truth]\nj2 = true\ndrag = true\ntarget_ballistic_coefficient = 100.0\n"
                        "chaser_ballistic_coefficient = 50.0\n")
    v = verify(sc)
    assert abs(v.misses[4].miss) > 1e4  # x@TPF: kilometres (ft) of J2 and differential drag
    res = iterate(sc)
    assert res.converged and res.iterations <= 8
    assert max(abs(m.miss) for m in res.corrected.misses if m.unit == "ft") < 3.3e-3
    tr = iterate(sc, acceleration="truth")  # co-elliptic in the perturbed truth: its z̈ vanishes at NSR
    assert tr.converged
    zdd = next(m for m in tr.corrected.misses if m.label == "zddot@NSR")
    assert abs(zdd.miss) < 3.3e-3 * sc.omega


@pytest.mark.parametrize("frame", ["curvilinear", "rectilinear"])
def test_perturbed_acceleration_reduces_to_the_two_body_one(frame):
    """With a zero J2 coefficient, the differentiated trajectory's acceleration is the closed-form two-body
    relative acceleration (rpoplan.verify.relative_acceleration, its own formulas)."""
    from rpoplan.verify import relative_acceleration

    orbit = KeplerOrbit(R_EARTH + 800e3, 0.05, theta0=0.3)
    p = Perturbations(("j2",), inclination=0.8, node_angle=0.2, zonal=((2, 0.0),))
    tm = TruthModel(orbit, frame=frame, perturbations=p)
    t = 2500.0
    tr = tm.propagate(0.0, [-40e3, 2e3, 3e3, 10.0, -1.0, 2.0], [t])
    a = tm.acceleration(t, tr.target[0], tr.relative[0])
    ref = relative_acceleration(orbit, tr.states[0], frame, t=t)
    assert np.allclose(a, ref, rtol=0, atol=1e-11)
    assert np.abs(ref).max() > 1e-3  # a 40-km separation: the comparison has digits to lose
    # With J2 the acceleration differs from the two-body one by the differential J2 (~1e-5 m/s² here).
    tm2 = TruthModel(orbit, frame=frame, perturbations=Perturbations(("j2",), inclination=0.8, node_angle=0.2))
    tr2 = tm2.propagate(0.0, [-40e3, 2e3, 3e3, 10.0, -1.0, 2.0], [t])
    assert np.abs(tm2.acceleration(t, tr2.target[0], tr2.relative[0])
                  - relative_acceleration(orbit, tr2.states[0], frame, t=t)).max() > 1e-7


PERTURBED = str(PROBLEMS / "perturbed-leo-numerical-example.toml")


def test_cli_truth_option_overrides_the_table(capsys):
    import json

    from rpoplan.cli import main

    assert main(["verify", PERTURBED, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["cw"]["truth"] == ["drag", "j2"] and d["cw"]["dynamics"] == "schweighart-sedwick"
    assert main(["verify", PERTURBED, "--json", "--truth", "two-body"]) == 0
    two = json.loads(capsys.readouterr().out)
    assert two["cw"]["truth"] == []
    assert main(["verify", PERTURBED, "--json", "--truth", "j2"]) == 0
    j2 = json.loads(capsys.readouterr().out)
    x = {k: next(m["miss"] for m in r["cw"]["misses"] if m["label"] == "x@TPF") for k, r in
         (("all", d), ("two", two), ("j2", j2))}
    assert len({round(v, 3) for v in x.values()}) == 3  # three different truth models
    assert main(["verify", PERTURBED]) == 0
    assert "two-body + drag + J2 truth model" in capsys.readouterr().out
    assert main(["verify", PERTURBED, "--truth", "j2,dragg"]) == 2
    err = capsys.readouterr().err
    assert "--truth" in err and "dragg" in err and "drag" in err


def test_atmosphere_table_is_continuous_at_its_printed_precision():
    """Vallado's bands are fitted to meet: each band's exponential reaches the next band's ρ₀ (a mistyped digit
    would break it).  Measured: within 1e-4 everywhere but the sea-level band (1.4e-3)."""
    from rpoplan.dynamics._gravity import ATMOSPHERE, density

    for (h0, r0, H), (h1, r1, _) in zip(ATMOSPHERE[:-1], ATMOSPHERE[1:]):
        assert abs(r0 * math.exp(-(h1 - h0) / H) / r1 - 1) < 2e-3, h0
        assert density(h1 * 1000.0) == pytest.approx(r1, rel=1e-15)
        assert density(h1 * 1000.0 - 1e-6) == pytest.approx(r1, rel=2e-3)
    assert density(400e3) == 3.725e-12  # Table 8-4, as printed
