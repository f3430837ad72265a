"""Solver back-ends: registry, uniform call, cross-validation, failure rows.

Tests are generated over every known back-end name (skipped, with the reason,
when it is not installed) × every bundled problem whose class the back-end
accepts.  Each compares the back-end with an independent reference: the exact
solve (square problems), the glideslope closed form, or Clarabel run to tight
tolerances, with the back-end's tolerance from rpoplan.solvers.TOLERANCES.
"""

from __future__ import annotations

import copy
import functools
import json
import subprocess
import sys
import tomllib

import numpy as np
import pytest

import rpoplan
from rpoplan.reference import DANNEMILLER_NUMERICAL_DV, DANNEMILLER_NUMERICAL_DV_PRECISION, printed_tolerance
from rpoplan import SolverError, SolverNotFound
from rpoplan.cli import main
from rpoplan.backends._registry import INSTALL_HINTS
from rpoplan.solvers import (
    Backend,
    BackendResult,
    available_backends,
    available_solvers,
    cross_validate,
    formulate,
    get_backend,
    solve_formulation,
    tolerance_for,
)
from rpoplan.backends._registry import _CVXPY_CLASSES

from conftest import PROBLEMS

# Every name rpoplan knows per interface; the installed ones come from the registry.
KNOWN_CVXPY = ("CLARABEL", "ECOS", "SCS", "CVXOPT", "OSQP", "PIQP", "PROXQP", "QPALM", "DAQP", "HIGHS", "GLPK",
               "SCIPY", "MOSEK", "GUROBI", "QOCO")
KNOWN_QP = ("clarabel", "cvxopt", "daqp", "ecos", "highs", "osqp", "piqp", "proxqp", "qpalm", "quadprog", "scs")
# The paper's Δv agree to half a unit of their printed 0.01 ft/s.
DV_TOL = printed_tolerance(DANNEMILLER_NUMERICAL_DV_PRECISION)
INSTALLED = {b.key for b in available_backends()}
ALL_KEYS = sorted({f"cvxpy:{n}" for n in KNOWN_CVXPY} | {f"qpsolvers:{n}" for n in KNOWN_QP} | INSTALLED)

# id → (file, method, problem class, glideslope steps)
CASES = {
    "numex-exact": ("dannemiller-numerical-example.toml", "exact", "QP", None),
    "nc-nh-ti-tf-exact": ("dannemiller-nc-nh-ti-tf.toml", "exact", "QP", None),
    "two-burn-exact": ("dannemiller-simple-two-burn.toml", "exact", "QP", None),
    "dispersed-exact": ("dannemiller-dispersed.toml", "exact", "QP", None),
    "lincov-exact": ("dannemiller-lincov.toml", "exact", "QP", None),
    "overactuated-min-fuel": ("dannemiller-overactuated.toml", "min-fuel", "SOCP", None),
    "overactuated-l1": ("dannemiller-overactuated.toml", "min-fuel-l1", "LP", None),
    "overactuated-min-energy": ("dannemiller-overactuated.toml", "min-energy", "QP", None),
    "bounded-min-fuel": ("dannemiller-overactuated-bounded.toml", "min-fuel", "SOCP", None),
    "grid-min-fuel": ("dannemiller-grid.toml", "min-fuel", "SOCP", None),
    "molniya-exact": ("eccentric-molniya.toml", "exact", "QP", None),
    "gto-exact": ("eccentric-gto.toml", "exact", "QP", None),
    "leo-e0.001-exact": ("eccentric-leo-numerical-example.toml", "exact", "QP", None),
    "perturbed-exact": ("perturbed-leo-numerical-example.toml", "exact", "QP", None),
    "tle-exact": ("tle-cargo-to-station.toml", "exact", "QP", None),
    "elements-exact": ("elements-leo-phasing.toml", "exact", "QP", None),
    # The keep-out problems' targeting without the zones (the zones are not convex: their restriction is the
    # convex methods' own iteration, tested in test_safety.py).
    "abort-exact": ("safety-passive-abort.toml", "exact", "QP", None),
    "keep-out-min-fuel": ("safety-keep-out-ellipsoid.toml", "min-fuel", "SOCP", None),
    "rbar-qp": ("glideslope-rbar-cygnus.toml", "glideslope", "QP", 200),
    "vbar-qp": ("glideslope-vbar-shuttle.toml", "glideslope", "QP", 200),
    "vbar-dispersed-qp": ("glideslope-vbar-dispersed.toml", "glideslope", "QP", 200),
}
# Formulations a qpsolvers back-end can take (equalities and bounds only).
QP_INTERFACE_CASES = {"numex-exact", "nc-nh-ti-tf-exact", "two-burn-exact", "dispersed-exact", "lincov-exact",
                      "molniya-exact", "gto-exact", "leo-e0.001-exact", "perturbed-exact", "tle-exact", "elements-exact",
                      "overactuated-min-energy", "rbar-qp", "vbar-qp", "vbar-dispersed-qp"}

# Measured disagreements, each with its cause (docs/solvers.md).  strict: the
# test fails when the back-end starts agreeing, so the documentation is kept true.
KNOWN_DISAGREEMENTS = {
    ("cvxpy:PROXQP", "overactuated-l1"): "ProxQP reports the LP (P = 0) infeasible at any eps",
    ("cvxpy:ECOS", "bounded-min-fuel"): "ECOS stops at max_iters (optimal_inaccurate), interval-cone rows 7.5e-4 relative",
    ("cvxpy:SCS", "bounded-min-fuel"): "SCS stops at max_iters = 50 000 (optimal_inaccurate), interval-cone rows 2e-3 relative",
    ("cvxpy:CVXOPT", "bounded-min-fuel"): "CVXOPT at its defaults leaves 3e-6 relative on the last approach-cone epoch",
}


def _classes(key: str) -> tuple[str, ...]:
    iface, name = key.split(":")
    return _CVXPY_CLASSES.get(name, ()) if iface == "cvxpy" else ("QP",)


def _params():
    out = []
    for key in ALL_KEYS:
        for cid, (_, _, cls, _) in CASES.items():
            if cls not in _classes(key):
                continue
            if key.startswith("qpsolvers:") and cid not in QP_INTERFACE_CASES:
                continue
            marks = []
            if (key, cid) in KNOWN_DISAGREEMENTS:
                marks.append(pytest.mark.xfail(strict=True, reason=KNOWN_DISAGREEMENTS[(key, cid)]))
            out.append(pytest.param(key, cid, marks=marks, id=f"{key}-{cid}"))
    return out


@functools.cache
def _formulation(cid: str):
    fname, method, _, steps = CASES[cid]
    f = formulate(PROBLEMS / fname, method, steps=steps)
    f.reference()  # once per case
    return f


def _load(name: str) -> dict:
    with (PROBLEMS / name).open("rb") as fh:
        return tomllib.load(fh)


# --------------------------------------------------------------------------- generated
def test_every_bundled_problem_is_covered():
    names = {CASES[c][0] for c in CASES}
    assert names == {p.name for p in PROBLEMS.glob("*.toml")}


@pytest.mark.parametrize("key,cid", _params())
def test_backend_agrees_with_reference(key, cid):
    if key not in INSTALLED:
        name = key.split(":")[1].lower()
        pytest.skip(f"{key} not installed ({INSTALL_HINTS.get(name, 'pip install rpoplan[solvers]')})")
    f = _formulation(cid)
    assert f.problem_class == CASES[cid][2]
    cmp_ = cross_validate(f, backends=[key])
    (row,) = cmp_.rows
    if row.agrees is None:
        pytest.skip(f"{key}: {row.reason}")
    assert row.agrees, f"{key} on {cid}: {row.reason}"
    tol = tolerance_for(row.result.solver, f.problem_class)
    ref = cmp_.reference
    assert row.objective_error <= tol.objective + ref.objective_allowance
    assert row.relative_residual <= tol.residual
    assert row.result.time_s > 0


# --------------------------------------------------------------------------- acceptance
def test_numerical_example_every_backend_agrees_with_exact_solve():
    f = _formulation("numex-exact")
    cmp_ = cross_validate(f)
    assert cmp_.reference.label.startswith("exact solve")
    sc = rpoplan.load_scenario(PROBLEMS / "dannemiller-numerical-example.toml")
    system = f.system
    # The reference is the paper's plan: every printed Δv component to its printed 0.01 ft/s.
    ref = system.dv_vectors(cmp_.reference.x)
    for b, v in zip(sc.burns, ref):
        np.testing.assert_allclose(v, DANNEMILLER_NUMERICAL_DV[b.name], rtol=0, atol=DV_TOL)
    expected = {b.key for b in available_backends() if b.accepts("QP")}
    assert {r.solver for r in cmp_.rows} == expected  # both interfaces, every QP-capable back-end
    # Every back-end's point, checked here rather than by the comparison's own verdict: it is the
    # paper's plan to its printed precision and it meets every constraint when propagated through
    # the CW transition matrices (not through the assembled B).
    rows = [c for c in sc.constraints]
    for r in cmp_.rows:
        assert r.result.status == "optimal", (r.solver, r.result.status, r.result.error)
        vecs = system.dv_vectors(r.result.x)
        for b, v in zip(sc.burns, vecs):
            np.testing.assert_allclose(v, DANNEMILLER_NUMERICAL_DV[b.name], rtol=0, atol=DV_TOL)
        states = rpoplan.propagate(sc.omega, sc.t0, sc.s0, [c.time for c in rows], [b.time for b in sc.burns], vecs)
        for c, st in zip(rows, states):
            scale = {"ft": 1e6, "ft/s": 1e3, "ft/s^2": 1.0}  # the example's own magnitudes
            k = "ft/s^2" if c.key.endswith("ddot") else ("ft/s" if c.key.endswith("dot") else "ft")
            assert abs(c.row @ st - c.value) <= 1e-7 * scale[k], (r.solver, c.label, c.row @ st - c.value)


def test_overactuated_every_conic_backend_agrees_with_clarabel():
    f = _formulation("overactuated-min-fuel")
    cmp_ = cross_validate(f)
    assert {r.result.solver for r in cmp_.rows} == {b.name for b in available_backends("SOCP")}
    assert cmp_.all_agree, cmp_.table()
    # The exact 10-component plan is feasible for the 15-component problem: least fuel is below it.
    assert cmp_.reference.objective < 54.19


def test_min_energy_reference_is_the_minimum_norm_solution():
    f = _formulation("overactuated-min-energy")
    dv = np.linalg.lstsq(f.system.B, f.system.rhs(), rcond=None)[0]  # B⁺ rhs
    assert f.reference().objective == pytest.approx(dv @ dv, rel=1e-9)
    np.testing.assert_allclose(f.reference().x, dv, rtol=1e-6, atol=1e-8 * np.abs(dv).max())


@pytest.mark.parametrize("cid", ["rbar-qp", "vbar-qp"])
def test_glideslope_qp_backends_agree_with_closed_form(cid):
    f = _formulation(cid)
    ref = f.reference()
    assert ref.label.startswith("closed form")
    # Fast back-ends only here; the slow first-order ones run in the generated tests.
    keys = [k for k in ("qpsolvers:clarabel", "qpsolvers:osqp", "qpsolvers:piqp", "qpsolvers:proxqp",
                        "qpsolvers:highs", "cvxpy:CLARABEL", "cvxpy:OSQP") if k in INSTALLED]
    cmp_ = cross_validate(f, backends=keys)
    assert cmp_.all_agree, cmp_.table()
    for r in cmp_.rows:
        # J_N ≥ J* (the discrete problem is a restriction of the continuous one).
        assert r.result.objective >= ref.objective * (1 - 1e-9)


def test_glideslope_discretisation_allowance_is_second_order():
    gs = rpoplan.load_scenario(PROBLEMS / "glideslope-rbar-cygnus.toml")
    a1 = formulate(gs, "glideslope", steps=100).reference().objective_allowance
    a2 = formulate(gs, "glideslope", steps=200).reference().objective_allowance
    assert a1 / a2 == pytest.approx(4.0, rel=0.05)  # O(h²)


def test_semidefinite_qp_skips_positive_definite_only_backends():
    f = _formulation("vbar-qp")
    for name in ("quadprog", "ecos"):
        if f"qpsolvers:{name}" in INSTALLED:
            res = solve_formulation(f, f"qpsolvers:{name}")
            assert res.status == "skipped" and "positive-definite" in res.error


# --------------------------------------------------------------------------- uniform result
def test_result_fields_and_self_checks():
    f = _formulation("overactuated-min-energy")
    res = solve_formulation(f, "CLARABEL")
    assert isinstance(res, BackendResult) and res.key == "cvxpy:CLARABEL"
    assert res.status == "optimal" and res.is_optimal()
    assert res.iterations is not None and res.time_s > 0
    # Each row relative to what it can see (unit-free; measured 1.4e-16), and each row in its own unit.
    assert f.relative_residuals(res.x).max() < 1e-12
    vals, _, units = f.residuals(res.x)
    per_unit = {"ft": 1e-8, "ft/s": 1e-11, "ft/s^2": 1e-14}  # measured 1.3e-11 ft, 9e-15 ft/s, 7e-18 ft/s²
    assert all(abs(v) <= per_unit[u] for v, u in zip(vals, units)), list(zip(vals, units))
    labels, units = f.residual_rows()
    assert len(labels) == len(units) == f.system.shape[0]
    assert set(units) <= {"ft", "ft/s", "ft/s^2"}
    # KKT of min Σdv² s.t. B dv = rhs with the documented sign: 2 dv + Bᵀλ = 0.
    np.testing.assert_allclose(2 * res.x + f.system.B.T @ res.duals, 0, atol=1e-6 * np.abs(2 * res.x).max())


def test_duals_agree_across_interfaces():
    f = _formulation("overactuated-min-energy")
    a = solve_formulation(f, "cvxpy:CLARABEL").duals
    b = solve_formulation(f, "qpsolvers:clarabel").duals
    np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-8 * np.abs(a).max())


def test_solver_name_resolution():
    f = _formulation("numex-exact")
    assert solve_formulation(f, "ecos").interface == "cvxpy"  # cvxpy first for a shared name
    assert solve_formulation(f, "qpsolvers:ecos").interface == "qpsolvers"
    with pytest.raises(SolverNotFound, match="installed:.*pip install") as exc:
        solve_formulation(f, "NOSUCH")
    assert isinstance(exc.value, ImportError)


def test_registry():
    sol = available_solvers()
    assert set(sol) == {"cvxpy", "qpsolvers"}
    assert "CLARABEL" in sol["cvxpy"] and "clarabel" in sol["qpsolvers"]  # hard dependencies
    assert all(isinstance(b, Backend) for b in available_backends("SOCP"))
    assert "OSQP" not in {b.name for b in available_backends("SOCP", "cvxpy")}
    assert get_backend("clarabel").name == "CLARABEL"
    with pytest.raises(SolverNotFound, match="pip install"):
        get_backend("mosek-not-here")


def test_unsupported_class_gives_a_failure_result_not_an_exception():
    f = _formulation("overactuated-min-fuel")  # SOCP
    res = solve_formulation(f, "cvxpy:OSQP")
    assert res.status == "failed" and "unsupported" in res.error
    res = solve_formulation(f, "qpsolvers:osqp")
    assert res.status == "failed" and "unsupported" in res.error
    with pytest.raises(SolverError, match="no solution"):
        res.primal_residual()


# --------------------------------------------------------------------------- failures
def test_backend_crash_is_a_row(monkeypatch):
    import qpsolvers

    def boom(*a, **k):
        raise RuntimeError("simulated crash in the back-end")

    monkeypatch.setattr(qpsolvers, "solve_problem", boom)
    f = _formulation("numex-exact")
    cmp_ = cross_validate(f, backends=["qpsolvers:clarabel", "cvxpy:CLARABEL"])
    bad, good = cmp_.rows
    assert bad.result.status == "failed" and "simulated crash" in bad.reason and bad.agrees is False
    assert good.agrees
    assert not cmp_.all_agree


def test_bad_option_is_a_row():
    res = solve_formulation(_formulation("numex-exact"), "ECOS", options={"no_such_option": 1})
    assert res.status == "failed" and res.error


def _infeasible_scenario(kind: str):
    d = copy.deepcopy(_load("dannemiller-overactuated.toml"))
    for b in d["burn"]:
        if kind == "cap":
            b["max_dv"] = 0.01  # ft/s: far below the ~51 ft/s the constraints need
        else:
            b["bounds"] = {"x": [0.0, 1e-3], "y": [0.0, 1e-3], "z": [0.0, 1e-3]}
    return rpoplan.Scenario.from_dict(d)


def test_infeasible_socp_reported_per_backend():
    cmp_ = cross_validate(_infeasible_scenario("cap"), "min-fuel")
    assert not cmp_.reference.ok
    assert cmp_.rows and all(r.agrees is False for r in cmp_.rows)
    assert all(r.result.status in ("infeasible", "failed", "optimal_inaccurate") for r in cmp_.rows)
    assert "NOT AVAILABLE" in cmp_.table()


def test_infeasible_qp_with_bounds_reported_per_backend_on_both_interfaces():
    f = formulate(_infeasible_scenario("bounds"), "min-energy")
    assert f.interfaces == ("cvxpy", "qpsolvers") and f.problem_class == "QP"
    cmp_ = cross_validate(f)
    assert {r.result.interface for r in cmp_.rows} == {"cvxpy", "qpsolvers"}
    assert not cmp_.all_agree
    for r in cmp_.rows:
        assert r.agrees is not True
        if r.result.found:  # a back-end claiming a solution must show it violates something
            assert r.relative_residual > 1e-6


# --------------------------------------------------------------------------- CLI
def test_cli_json_numerical_example(capfd):
    assert main(["compare", str(PROBLEMS / "dannemiller-numerical-example.toml"), "--json",
                 "--solver", "CLARABEL", "--solver", "qpsolvers:highs"]) == 0
    out = capfd.readouterr().out  # fd level: HiGHS' banner must not reach stdout
    doc = json.loads(out)
    assert doc["reference"]["label"].startswith("exact solve")
    assert [r["solver"] for r in doc["rows"]] == ["cvxpy:CLARABEL", "qpsolvers:highs"]
    for row in doc["rows"]:
        assert {"solver", "status", "objective", "objective_error", "max_residual", "solution_distance",
                "time_s", "agrees"} <= set(row)
        assert row["agrees"] is True


def test_cli_table_and_plot(tmp_path, capsys):
    png = tmp_path / "cmp.png"
    rc = main(["compare", str(PROBLEMS / "dannemiller-overactuated.toml"), "--method", "min-fuel-l1",
               "--solver", "CLARABEL", "--solver", "HIGHS", "--plot", str(png)])
    assert rc == 0
    out = capsys.readouterr().out
    assert "cvxpy:HIGHS" in out and "2 of 2 back-ends agree" in out
    assert png.stat().st_size > 0


def test_cli_disagreement_exits_1_with_table(tmp_path, capsys):
    p = tmp_path / "infeasible.toml"
    d = _load("dannemiller-overactuated.toml")
    body = (PROBLEMS / "dannemiller-overactuated.toml").read_text()
    p.write_text(body.replace('name = "TPF"', 'name = "TPF"\nmax_dv = 0.01'))
    assert d["burn"][-1]["name"] == "TPF"
    rc = main(["compare", str(p), "--solver", "CLARABEL", "--solver", "ECOS"])
    assert rc == 1
    out = capsys.readouterr().out
    assert "infeasible" in out and "0 of 2" in out


def test_cli_default_methods():
    from rpoplan.solvers import default_method

    assert default_method(rpoplan.load_scenario(PROBLEMS / "dannemiller-numerical-example.toml")) == "exact"
    assert default_method(rpoplan.load_scenario(PROBLEMS / "dannemiller-overactuated.toml")) == "min-fuel"
    assert default_method(rpoplan.load_scenario(PROBLEMS / "dannemiller-grid.toml")) == "min-fuel"
    assert default_method(rpoplan.load_scenario(PROBLEMS / "glideslope-vbar-shuttle.toml")) == "glideslope"


@pytest.mark.parametrize(
    "argv,msg",
    [
        (["dannemiller-overactuated.toml", "--method", "exact"], "square"),
        (["dannemiller-numerical-example.toml", "--method", "glideslope"], "[glideslope]"),
        (["glideslope-vbar-shuttle.toml", "--method", "min-fuel"], "--method glideslope"),
        (["dannemiller-numerical-example.toml", "--solver", "NOSUCH"], "pip install"),
        (["dannemiller-numerical-example.toml", "--plot", "x.txt"], ".png"),
    ],
)
def test_cli_input_errors_exit_2(argv, msg, capsys):
    assert main(["compare", str(PROBLEMS / argv[0]), *argv[1:]]) == 2
    assert msg in capsys.readouterr().err


def test_cli_module_imports_no_solver():
    code = "import sys, rpoplan.cli.compare, rpoplan.solvers; print('cvxpy' in sys.modules, 'qpsolvers' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]
