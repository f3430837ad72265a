"""Every method above the model seam on eccentric targets: gains, the convex methods with caps, bounds, paths and
grids (with the primer check), sweeps, and the command line's dynamics field."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib

import numpy as np
import pytest

import rpoplan
from rpoplan import Scenario
from rpoplan.convex import solve_convex
from rpoplan.exact import solve_exact

from conftest import PROBLEMS, ROOT


def _doc(name, **target):
    with (PROBLEMS / name).open("rb") as fh:
        d = tomllib.load(fh)
    d["target"].update(target)
    return d


def test_gains_are_the_exact_solve_on_an_eccentric_target():
    sc = rpoplan.load_scenario(PROBLEMS / "eccentric-gto.toml")
    gains = rpoplan.precompute_gains(sc)
    X = sc.s0 + np.random.default_rng(1).normal(size=(4, 6)) * [100, 10, 10, 0.1, 0.01, 0.01]
    for x, dv in zip(X, gains.solve(X)):
        np.testing.assert_allclose(dv, solve_exact(sc.with_initial_state(x)).dv.ravel(), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("method", ["min-fuel", "min-fuel-l1", "min-energy"])
def test_convex_methods_on_a_square_eccentric_system_are_the_exact_plan(method):
    sc = rpoplan.load_scenario(PROBLEMS / "eccentric-molniya.toml")
    plan = solve_convex(sc, method=method)
    np.testing.assert_allclose(plan.dv, solve_exact(sc).dv, rtol=1e-6, atol=1e-7)


@pytest.mark.filterwarnings("ignore::rpoplan.LinearityWarning")
def test_caps_bounds_and_paths_on_a_near_circular_target():
    # The bounded over-actuated example with e = 0.01: the caps and bounds hold and every path constraint is
    # proven on the continuous YA trajectory.
    sc = Scenario.from_dict(_doc("dannemiller-overactuated-bounded.toml", eccentricity=0.01))
    assert sc.model.name == "yamanaka-ankersen"
    plan = solve_convex(sc, method="min-fuel")
    checks = plan.info["path"]
    assert checks and all(c.proven for c in checks)
    for b, spec in zip(plan.burns, sc.burns):
        if spec.max_dv is not None:
            assert b.magnitude <= spec.max_dv * (1 + 1e-4)


def test_grid_with_the_primer_check_on_an_eccentric_target():
    d = _doc("dannemiller-grid.toml", eccentricity=0.01)
    d["grid"]["count"] = 1000
    plan = solve_convex(Scenario.from_dict(d), method="min-fuel")
    ph = plan.info["primer"]
    assert plan.info["lawden_ok"] and ph.max_norm <= 1 + ph.dense_tol
    assert ph.dense_tol > ph.tol  # the local rate's (νh)²/4 between nodes


def test_sweep_on_an_eccentric_target(tmp_path):
    d = _doc("dannemiller-dispersed.toml", eccentricity=0.005)
    from rpoplan.sweep import sweep

    sc = Scenario.from_dict(d)
    res = sweep(sc, samples=400, seed=3)
    assert res.n_ok == 400 and res.n_failed == 0
    # Each sample's total is the exact solve at that dispersed state (the gains do not care about the model).
    disp = sc.extensions["dispersion"].with_options(seed=3)
    X = disp.sample(sc.s0, 0, 400)
    for i in (0, 199, 399):
        assert res.values[-1, i] == pytest.approx(solve_exact(sc.with_initial_state(X[i])).total_dv, rel=1e-10)


def test_solve_json_names_the_dynamics():
    out = subprocess.run([sys.executable, "-m", "rpoplan", "solve", "problems/eccentric-molniya.toml", "--json"],
                         capture_output=True, text=True, cwd=ROOT, env={"PYTHONPATH": str(ROOT / "src"),
                                                                        "PATH": "/usr/bin:/bin"})
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["dynamics"] == "yamanaka-ankersen"
    out = subprocess.run([sys.executable, "-m", "rpoplan", "verify", "problems/eccentric-gto.toml", "--iterate",
                          "--json"], capture_output=True, text=True, cwd=ROOT,
                         env={"PYTHONPATH": str(ROOT / "src"), "PATH": "/usr/bin:/bin"})
    doc = json.loads(out.stdout)
    assert doc["cw"]["dynamics"] == "yamanaka-ankersen" and doc["scaled_residual_history"][-1] <= 1.0
