"""Every method above the model seam with the J2 models (Schweighart–Sedwick, Koenig): gains, the convex methods,
caps, bounds and paths, a burn-time grid with the primer check, sweeps."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

import rpoplan
from rpoplan import Scenario
from rpoplan.convex import solve_convex
from rpoplan.exact import solve_exact

from conftest import PROBLEMS

MODELS = ["schweighart-sedwick", "koenig-j2"]


def _doc(name, dynamics, **target):
    with (PROBLEMS / name).open("rb") as fh:
        d = tomllib.load(fh)
    d["target"].update({"i_deg": 51.6, "dynamics": dynamics}, **target)
    return d


@pytest.mark.parametrize("dynamics", MODELS)
def test_gains_are_the_exact_solve(dynamics):
    sc = Scenario.from_dict(_doc("dannemiller-numerical-example.toml", dynamics))
    gains = rpoplan.precompute_gains(sc)
    X = sc.s0 + np.random.default_rng(1).normal(size=(3, 6)) * [100, 10, 10, 0.1, 0.01, 0.01]
    for x, dv in zip(X, gains.solve(X)):
        np.testing.assert_allclose(dv, solve_exact(sc.with_initial_state(x)).components, rtol=1e-9, atol=1e-11)


@pytest.mark.parametrize("dynamics", MODELS)
@pytest.mark.parametrize("method", ["min-fuel", "min-energy"])
def test_convex_methods_on_a_square_system_are_the_exact_plan(dynamics, method):
    sc = Scenario.from_dict(_doc("dannemiller-numerical-example.toml", dynamics))
    np.testing.assert_allclose(solve_convex(sc, method=method).dv, solve_exact(sc).dv, rtol=1e-6, atol=1e-6)


@pytest.mark.filterwarnings("ignore::rpoplan.LinearityWarning")
@pytest.mark.parametrize("dynamics", MODELS)
def test_caps_bounds_and_paths(dynamics):
    import warnings

    from rpoplan.convex._status import AccuracyWarning

    sc = Scenario.from_dict(_doc("dannemiller-overactuated-bounded.toml", dynamics))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", AccuracyWarning)
        plan = solve_convex(sc, method="min-fuel")
    # Clarabel may stop at 'optimal_inaccurate' on this problem (measured with Schweighart–Sedwick): flagged, and
    # the plan's own checks below still hold.
    assert all(issubclass(w.category, AccuracyWarning) for w in caught)
    checks = plan.info["path"]
    assert checks and all(c.proven for c in checks)
    for b, spec in zip(plan.burns, sc.burns):
        if spec.max_dv is not None:
            assert b.magnitude <= spec.max_dv * (1 + 1e-4)


@pytest.mark.parametrize("dynamics", MODELS)
def test_grid_with_the_primer_check(dynamics):
    d = _doc("dannemiller-grid.toml", dynamics)
    d["grid"]["count"] = 200
    plan = solve_convex(Scenario.from_dict(d), method="min-fuel")
    ph = plan.info["primer"]
    assert plan.info["lawden_ok"] and ph.max_norm <= 1 + ph.dense_tol


@pytest.mark.parametrize("dynamics", MODELS)
def test_sweep(dynamics):
    from rpoplan.sweep import sweep

    sc = Scenario.from_dict(_doc("dannemiller-dispersed.toml", dynamics))
    res = sweep(sc, samples=100, seed=3)
    assert res.n_ok == 100 and res.n_failed == 0
    X = sc.extensions["dispersion"].with_options(seed=3).sample(sc.s0, 0, 100)
    for i in (0, 99):
        assert res.values[-1, i] == pytest.approx(solve_exact(sc.with_initial_state(X[i])).total_dv, rel=1e-9)
