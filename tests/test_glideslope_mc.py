"""The vectorised closed-loop glideslope Monte Carlo: zero errors reproduce the deterministic simulation
sample by sample, the Runge–Kutta step error is what its estimate says, the streams are reproducible."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import PROBLEMS

import rpoplan
from rpoplan import ScenarioError
from rpoplan.cli import main
from rpoplan.scenario import Dispersion
from rpoplan.scenario._error_models import parse_execution, parse_navigation
from rpoplan.verify import glideslope_monte_carlo, simulate_glideslope

VBAR = PROBLEMS / "glideslope-vbar-shuttle.toml"
RBAR = PROBLEMS / "glideslope-rbar-cygnus.toml"
DISPERSED = PROBLEMS / "glideslope-vbar-dispersed.toml"


@pytest.mark.parametrize("path, law", [(VBAR, "rpop"), (VBAR, "optimal"), (RBAR, "rpop"), (RBAR, "optimal")])
def test_zero_errors_reproduce_the_deterministic_simulation_sample_by_sample(path, law):
    # Dispersed starts, no navigation or execution errors: each flight must be simulate_glideslope from
    # its own start (solve_ivp DOP853 at rtol 1e-13, atol 1e-10 m) — a different integrator — to 1e-7 m
    # and 1e-9 m/s in the final state, 1e-10 relative in Δv, and end at the same time (1e-6 s).
    sc = rpoplan.load_scenario(path)
    unit = 0.3048 if sc.length_unit == "ft" else 1.0
    d = Dispersion.from_sigma(np.array([3.0, 3.0, 3.0, 0.01, 0.01, 0.01]) / unit, samples=3, seed=3)
    mc = glideslope_monte_carlo(sc, law, dispersion=d)
    assert mc.ok.all() and mc.integration_error < 1e-9
    for i in range(3):
        det = simulate_glideslope(sc, law, s0=mc.initial_states[i])
        np.testing.assert_allclose(mc.final_states[i, :3], det.states[-1, :3], rtol=0, atol=1e-7)
        np.testing.assert_allclose(mc.final_states[i, 3:], det.states[-1, 3:], rtol=0, atol=1e-9)
        assert mc.total_dv[i] == pytest.approx(det.total_dv, rel=1e-10)
        assert mc.duration[i] == pytest.approx(det.duration, abs=1e-6)
        assert mc.final_range[i] == pytest.approx(det.final_range, abs=1e-7)


def test_the_nominal_flight_is_the_deterministic_one():
    sc = rpoplan.load_scenario(RBAR)
    for law in ("rpop", "optimal"):
        mc = glideslope_monte_carlo(sc, law, dispersion=Dispersion.zero(samples=1))
        det = simulate_glideslope(sc, law)
        assert mc.nominal["total_dv"] == pytest.approx(det.total_dv, rel=1e-12)
        assert mc.nominal["final_range_rate"] == pytest.approx(det.final_range_rate, abs=1e-12)
        assert mc.nominal["duration"] == pytest.approx(det.duration, abs=1e-6)


def test_the_step_error_estimate_bounds_the_step_error():
    # RPOP on the R-bar with a 60-s guidance interval and one RK4 step per interval: the step error is
    # measurable (ωh = 0.068, ~1.6e-7 m).  The Richardson estimate must be within a factor 2 of the actual
    # error against solve_ivp (whose own error is ~1e-10 m), and the error must fall like h⁴ with substeps.
    sc = rpoplan.load_scenario(RBAR)
    det = simulate_glideslope(sc, "rpop", interval=60.0)
    errs = []
    for sub in (1, 2):
        mc = glideslope_monte_carlo(sc, "rpop", interval=60.0, substeps=sub, dispersion=Dispersion.zero(samples=1))
        actual = float(np.linalg.norm(mc.final_states[0, :3] - det.states[-1, :3]))
        errs.append(actual)
        assert 0.5 * actual <= mc.integration_error <= 2.0 * actual, (sub, actual, mc.integration_error)
    assert errs[0] > 1e-8 and 10 < errs[0] / errs[1] < 22  # RK4: 2⁴ = 16


def test_samples_depend_on_the_seed_and_their_index_only():
    sc = rpoplan.load_scenario(RBAR)
    nav = parse_navigation({"sigma": [0.01, 0.01, 0.01, 1e-4, 1e-4, 1e-4]}, length_unit="m")
    exe = parse_execution({"proportional": 0.02, "fixed": 1e-4, "pointing_deg": 1.0}, length_unit="m")
    d = Dispersion.from_sigma([1.0, 1.0, 1.0, 0.003, 0.003, 0.003], seed=8).with_errors(navigation=nav, execution=exe)
    a = glideslope_monte_carlo(sc, "optimal", 5, dispersion=d)
    b = glideslope_monte_carlo(sc, "optimal", 9, dispersion=d)
    assert np.array_equal(a.final_states, b.final_states[:5])
    assert np.array_equal(a.total_dv, b.total_dv[:5])
    c = glideslope_monte_carlo(sc, "optimal", 5, dispersion=d, seed=1)
    assert not np.array_equal(a.final_states, c.final_states)


def test_navigation_and_execution_errors_spread_the_arrival():
    sc = rpoplan.load_scenario(VBAR)
    base = Dispersion.zero(samples=64, seed=4)
    nav = parse_navigation({"sigma": [0.03, 0.03, 0.03, 3e-4, 3e-4, 3e-4]}, length_unit="ft")
    exe = parse_execution({"proportional": 0.02, "pointing_deg": 1.0}, length_unit="ft")
    clean = glideslope_monte_carlo(sc, "optimal", dispersion=base)
    noisy = glideslope_monte_carlo(sc, "optimal", dispersion=base.with_errors(navigation=nav, execution=exe))
    assert np.ptp(clean.final_range) < 1e-9 and np.ptp(clean.total_dv) < 1e-12  # 64 identical flights
    s = noisy.statistics()
    assert s["range_rate_error"]["std"] > 1e-3 and s["total_dv"]["std"] > 1e-3
    assert s["lateral"]["mean_low"] <= s["lateral"]["mean"] <= s["lateral"]["mean_high"]
    p = s["range_error"]["percentiles"][-1]
    assert p["level"] == 99.7 and p["low"] <= p["value"] <= p["high"]
    json.dumps(noisy.to_dict(), allow_nan=False)


def test_work_is_bounded_and_inputs_are_checked():
    sc = rpoplan.load_scenario(VBAR)
    with pytest.raises(ScenarioError) as e:
        glideslope_monte_carlo(sc, "rpop", dispersion=Dispersion.zero(samples=10**9))
    assert e.value.field == "samples" and "flight-steps" in str(e.value)
    with pytest.raises(ScenarioError) as e:
        glideslope_monte_carlo(sc, "rpop", 3, dispersion=Dispersion.zero(), substeps=0)
    assert e.value.field == "substeps"
    with pytest.raises(ScenarioError) as e:
        glideslope_monte_carlo(sc, "rpop", 3)
    assert e.value.field == "dispersion"
    for bad in (True, "60"):  # float() took both: a guidance interval of 1 s and of 60 s
        with pytest.raises(ScenarioError, match="finite and > 0 s") as e:
            glideslope_monte_carlo(sc, "rpop", 3, dispersion=Dispersion.zero(), interval=bad)
        assert e.value.field == "interval"


def test_an_absurd_dispersion_fails_samples_not_the_run():
    # A 1e6-ft dispersion sends some flights far off: they fail with a reason, the others are reported.
    sc = rpoplan.load_scenario(VBAR)
    d = Dispersion.from_sigma([1e6, 0, 0, 0, 0, 0], samples=8, seed=2)
    mc = glideslope_monte_carlo(sc, "rpop", dispersion=d)
    assert (~mc.ok).any() and len(mc.failures) == int((~mc.ok).sum())
    assert all(isinstance(r, str) and r for _, r in mc.failures)


def test_cli_monte_carlo_prints_docking_accuracy(capsys):
    assert main(["glideslope", str(DISPERSED), "--monte-carlo", "4", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    mc = doc["monte_carlo"]
    assert set(mc) == {"rpop", "optimal"} and mc["optimal"]["samples"] == 4
    assert math.isfinite(mc["rpop"]["statistics"]["lateral"]["mean"])
    assert main(["glideslope", str(DISPERSED), "--monte-carlo", "3"]) == 0
    out = capsys.readouterr().out
    assert "closed-loop Monte Carlo" in out and "lateral offset [m] p99.7" in out


@pytest.mark.parametrize("bad", [0.0, -600.0, math.nan, "600", True])
def test_a_bad_optimal_duration_is_named_not_replaced(bad):
    # 0 used to fall through to the problem's duration (``duration or …``), a negative one to read as a
    # guidance interval longer than the transfer, a string to a ValueError.
    sc = rpoplan.load_scenario(VBAR)
    with pytest.raises(ScenarioError) as err:
        simulate_glideslope(sc, "optimal", duration=bad)
    assert err.value.field == "duration"
    with pytest.raises(ScenarioError) as err:
        glideslope_monte_carlo(sc, "optimal", dispersion=Dispersion.zero(samples=1), duration=bad)
    assert err.value.field == "duration"


def test_the_optimal_law_flies_the_duration_it_is_given():
    sc = rpoplan.load_scenario(VBAR)
    rpop = simulate_glideslope(sc, "rpop")
    assert simulate_glideslope(sc, "optimal").duration == pytest.approx(rpop.duration, abs=1.0)
    assert simulate_glideslope(sc, "optimal", duration=1.2 * rpop.duration).duration == pytest.approx(
        1.2 * rpop.duration, abs=1.0)
