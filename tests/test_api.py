"""The library as a scientific-Python user meets it: arrays, short reprs, typed info, dataframes, documented names."""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest

import rpoplan
from rpoplan.reference import DANNEMILLER_NUMERICAL_DV, DANNEMILLER_NUMERICAL_DV_PRECISION, printed_tolerance

from conftest import PROBLEMS

NUMEX = PROBLEMS / "dannemiller-numerical-example.toml"


@pytest.fixture(scope="module")
def plan():
    return rpoplan.solve(NUMEX)


@pytest.fixture(scope="module")
def grid_plan():
    return rpoplan.solve(PROBLEMS / "dannemiller-grid.toml", method="min-fuel")


def test_plan_arrays_have_one_row_per_burn(plan):
    assert plan.dv.shape == (5, 3) and plan.times.shape == (5,) and plan.magnitudes.shape == (5,)
    assert plan.names == ("NC", "NH", "NSR", "TPI", "TPF")
    # Against the paper at its printed precision (0.01 ft/s), through the arrays.
    for k, name in enumerate(plan.names):
        np.testing.assert_allclose(plan.dv[k], DANNEMILLER_NUMERICAL_DV[name],
                                   atol=printed_tolerance(DANNEMILLER_NUMERICAL_DV_PRECISION))
    np.testing.assert_allclose(plan.magnitudes, np.linalg.norm(plan.dv, axis=1), rtol=1e-15)
    assert plan.total_dv == pytest.approx(plan.magnitudes.sum(), rel=1e-15)
    with pytest.raises(ValueError):
        plan.dv[0, 0] = 1.0  # read-only: a plan is a result, not a buffer
    # The solved unknowns, in the system's column order, rebuild the same burns.
    np.testing.assert_array_equal(plan.system.dv_vectors(plan.components), plan.dv)


def test_reprs_are_short_and_say_what_matters(plan):
    from rpoplan import verify

    it = verify.iterate(plan)
    for obj, must in ((plan, ["exact", "5 burns", "54.19", "ft/s"]), (it, ["converged", "corrections", "ft"]),
                      (it.cw, ["terminal position error"]), (plan.scenario, ["ft", "rad/s"]),
                      (plan.burns[0], ["NC", "dv="]), (plan.constraints[0], ["z@NSR", "ft"]),
                      (plan.trajectory(n=10), ["samples"]), (plan.info, ["condition_number"])):
        text = repr(obj)
        assert len(text) <= 300, (type(obj).__name__, len(text))
        for m in must:
            assert m in text, (m, text)


def test_summary_and_notebook_view(plan):
    text = plan.summary()
    assert "54.1906" in text and "elevation@TPI" in text and "largest |residual| per unit" in text
    html = plan._repr_html_()
    assert html.startswith("<div") and html.count("<tr>") == len(plan.burns) + 2 and "ft/s" in html


def test_residuals_per_unit_kind(plan):
    worst = plan.max_residuals
    assert set(worst) == {"ft", "ft/s", "ft/s^2", "rad"}
    assert all(0 <= v < 1e-8 for v in worst.values())
    for c in plan.constraints:
        assert worst[c.unit] >= abs(c.residual)
    units = {c.label: c.unit for c in plan.constraints}
    assert units["z@NSR"] == "ft" and units["zdot@NSR"] == "ft/s" and units["zddot@NSR"] == "ft/s^2"
    assert units["elevation@TPI"] == "rad"
    d = plan.to_dict()
    assert d["max_residual"] == worst and {c["unit"] for c in d["constraints"]} == set(worst)


def test_convex_info_is_typed_and_complete_in_json(grid_plan):
    info = grid_plan.info
    assert isinstance(info, rpoplan.plans.PlanInfo)
    assert info.objective_kind == "l2" and info.inaccurate is False and info.lawden_ok is True
    assert info.primer_max == pytest.approx(info.primer.max_norm) and info.model is not None
    assert info.fallbacks == () and info["primer_max"] == info.primer_max  # the mapping view reads the same
    assert "resolve" not in info and info.get("resolve") is None
    d = grid_plan.to_dict()
    for key in ("objective_kind", "inaccurate", "residual", "primer_max", "lawden_ok", "active_burns", "fallbacks",
                "condition_number", "linearity", "n_active", "grid_count"):
        assert key in d, key
    assert d["active_burns"] == list(info.active_burns) and d["n_active"] == len(info.active_burns)


def test_a_fallback_is_recorded_and_shown():
    fuel = rpoplan.solve(PROBLEMS / "dannemiller-overactuated-bounded.toml", method="min-fuel")
    model = fuel.info.model
    again = model.resolve(s0=np.asarray(fuel.scenario.s0) * 1.001)  # bounds: the active set does not apply
    assert again.info.resolve["strategy"] == "full"
    assert again.info.fallbacks and "caps, bounds or path constraints" in again.info.fallbacks[0]
    assert again.to_dict()["fallbacks"] == list(again.info.fallbacks)
    assert "fallback:" in again.summary()
    margins = again.info.path_margins
    assert set(margins) == {c.label for c in again.info.path}
    assert all(margins[c.label] == -c.worst >= -c.tol * c.scale for c in again.info.path)


def test_scenario_names(plan):
    sc = plan.scenario
    np.testing.assert_array_equal(sc.initial_state, [-1_000_000.0, 2000.0, 0.0, 0.0, 0.0, 0.0])
    assert sc.initial_time == sc.t0 == 1000.0
    assert sc.mean_motion == sc.omega == pytest.approx(2 * math.pi / 5400.0, rel=1e-15)
    assert sc.period == pytest.approx(5400.0, rel=1e-12)


def test_dataframes():
    pd = pytest.importorskip("pandas")
    from rpoplan.sweep import sweep

    plan = rpoplan.solve(NUMEX)
    df = plan.to_dataframe()
    assert list(df.index) == list(plan.names) and list(df.columns) == ["time", "dvx", "dvy", "dvz", "magnitude"]
    np.testing.assert_array_equal(df[["dvx", "dvy", "dvz"]].to_numpy(), plan.dv)
    assert df.attrs["length_unit"] == "ft"
    res = sweep(PROBLEMS / "dannemiller-dispersed.toml", samples=400, seed=2)
    sd = res.to_dataframe()
    assert list(sd.index) == [*res.burn_names, "total"] and sd.loc["total", "count"] == 400
    assert sd.loc["total", "p99"] == res.stats["total"].p99
    assert isinstance(sd, pd.DataFrame)


def test_dataframe_without_pandas_is_a_typed_error(monkeypatch, plan):
    import builtins

    real = builtins.__import__
    monkeypatch.setattr(builtins, "__import__",
                        lambda name, *a, **k: (_ for _ in ()).throw(ImportError(name)) if name == "pandas"
                        else real(name, *a, **k))
    with pytest.raises(ImportError, match=r"pip install 'rpoplan\[pandas\]'") as info:
        plan.to_dataframe()
    assert isinstance(info.value, rpoplan.RpoplanError)


# Values that take no argument and cannot fail are properties; anything with arguments, or that propagates,
# formats or writes, is a method (README, "Library").
PROPERTIES = {
    rpoplan.Plan: ["dv", "times", "magnitudes", "names", "total_dv", "max_residuals", "residuals"],
    rpoplan.Scenario: ["omega", "mean_motion", "period", "initial_state", "initial_time", "n_components", "events"],
}
METHODS = {
    rpoplan.Plan: ["trajectory", "active_burns", "summary", "to_dict", "to_dataframe", "plot"],
}


def test_properties_and_methods_follow_one_rule():
    from rpoplan.verify import SimulationResult, VerificationResult
    from rpoplan.sweep import SweepResult

    props = dict(PROPERTIES)
    props[VerificationResult] = ["scenario", "length_unit", "burns", "total_dv", "terminal_error"]
    props[SimulationResult] = ["ranges"]
    props[SweepResult] = ["n_ok", "complete", "failure_rate", "total", "samples_per_second"]
    meths = dict(METHODS)
    meths[VerificationResult] = ["trajectory", "max_scaled_residual", "to_dict"]
    meths[SweepResult] = ["histogram_of", "to_dict", "to_dataframe", "plot"]
    for cls, names in props.items():
        for n in names:
            assert isinstance(inspect.getattr_static(cls, n), property), f"{cls.__name__}.{n} should be a property"
    for cls, names in meths.items():
        for n in names:
            assert inspect.isfunction(inspect.getattr_static(cls, n)), f"{cls.__name__}.{n} should be a method"


def test_results_hash_and_compare_by_identity(plan):
    import copy

    for obj in (plan, plan.burns[0], plan.system, plan.trajectory(n=10), plan.scenario):
        twin = copy.copy(obj)  # the same arrays: the dataclass default would compare them as tuples
        assert {obj: 1}[obj] == 1 and obj == obj and hash(obj) == hash(obj), type(obj).__name__
        assert obj != twin and obj != copy.deepcopy(obj), type(obj).__name__


def _dataclasses():
    import dataclasses
    import importlib
    import pkgutil

    seen = {}
    for m in pkgutil.walk_packages(rpoplan.__path__, "rpoplan."):
        if m.name.endswith("__main__"):
            continue
        for v in vars(importlib.import_module(m.name)).values():
            if isinstance(v, type) and dataclasses.is_dataclass(v) and v.__module__ == m.name:
                seen[f"{v.__module__}.{v.__qualname__}"] = v
    return seen


def test_every_dataclass_holding_arrays_hashes_and_compares_without_raising():
    """A dataclass's generated ``==`` compares its fields as a tuple, which raises on arrays, and a frozen one's
    hash fails on them: the classes holding arrays compare by identity (``eq=False``), or define ``==`` and a hash
    by value themselves (a Constraint's row by its bytes)."""
    import copy
    import dataclasses

    identity = 0
    for name, cls in _dataclasses().items():
        params = cls.__dataclass_params__
        if params.eq:
            arrays = [f.name for f in dataclasses.fields(cls) if "ndarray" in str(f.type)]
            generated = cls.__eq__.__code__.co_filename == "<string>"
            assert not (params.frozen and arrays and generated), (name, arrays)
            continue
        if cls.__eq__ is not object.__eq__:
            continue  # its own equality, e.g. PlanInfo's, a mapping's
        identity += 1
        x = cls.__new__(cls)
        for f in dataclasses.fields(cls):
            object.__setattr__(x, f.name, np.arange(3.0))
        twin = copy.deepcopy(x)
        assert {x: 1}[x] == 1 and x == x and not (x == twin) and x != twin, name
    assert identity >= 40
