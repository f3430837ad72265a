"""Bad input is a typed, one-line error naming the field and the fix; outputs are checked before any work."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

import rpoplan
from rpoplan import Scenario, ScenarioError
from rpoplan.cli import main

from conftest import PROBLEMS

NUMEX = str(PROBLEMS / "dannemiller-numerical-example.toml")
OVER = str(PROBLEMS / "dannemiller-overactuated.toml")


# --------------------------------------------------------------------------- unit slips
@pytest.mark.parametrize("unit,value,guess", [("m", 400.0, "km"), ("ft", 400.0, "km"), ("km", 50.0, None)])
def test_an_altitude_below_the_atmosphere_is_a_unit_slip(unit, value, guess):
    with pytest.raises(ScenarioError, match="below 100 km") as ei:
        Scenario.from_dict({"name": "x", "length_unit": unit, "target": {"altitude": value}})
    assert ei.value.field == "target.altitude"
    if guess:
        assert f'did you mean {value:g} {guess}' in str(ei.value)
    assert Scenario.from_dict({"name": "x", "length_unit": "km", "target": {"altitude": 400.0}}).omega > 0


def test_an_elevation_beyond_pi_radians_is_refused(numex):
    c = next(c for c in numex["constraint"] if "elevation" in c)
    c["elevation"] = 30.0  # meant as degrees
    with pytest.raises(ScenarioError, match="did you mean elevation_deg = 30.0") as ei:
        Scenario.from_dict(numex)
    assert ei.value.field.endswith(".elevation")


def test_elevation_at_the_target_is_undefined():
    # The linear row sin θ·x + cos θ·z = 0 is met at zero range by every angle.
    # From rest at the target, the one burn that meets the row is no burn at all: range 0 at the epoch.
    d = {"name": "zero range", "target": {"period": 5400.0}, "initial": {"state": [0.0] * 6},
         "burn": [{"name": "B", "time": 0.0, "components": ["x"]}],
         "constraint": [{"time": 1000.0, "elevation_deg": 30.0}]}
    with pytest.raises(rpoplan.PlanCheckError, match="elevation_deg@t=1000 is undefined"):
        rpoplan.solve(Scenario.from_dict(d))


def test_text_output_has_significant_figures_not_fixed_decimals(capsys, numex, tmp_path):
    numex["length_unit"] = "km"
    numex["initial"]["state"] = [v * 0.0003048 for v in numex["initial"]["state"]]
    for c in numex["constraint"]:
        for k in ("z", "x", "y", "zdot", "xdot", "ydot", "zddot"):
            if k in c:
                c[k] *= 0.0003048
    f = tmp_path / "km.toml"
    f.write_text(_toml(numex))
    assert main(["solve", str(f)]) == 0
    out = capsys.readouterr().out
    nc = next(ln for ln in out.splitlines() if ln.startswith("NC ")).split()
    ft = rpoplan.solve_exact(rpoplan.load_scenario(NUMEX)).burns[0].dv[0]
    assert float(nc[2]) == pytest.approx(ft * 0.0003048, rel=1e-5)  # km/s, not rounded to "-0.0058"
    assert len(nc[2].lstrip("-0.").replace(".", "")) == 6  # six significant figures


def test_iterate_tolerance_defaults_to_a_millimetre():
    from rpoplan import verify

    res = verify.iterate(rpoplan.load_scenario(NUMEX))
    assert res.tol == pytest.approx(1e-3 / 0.3048)  # 1 mm in ft
    assert res.converged


# --------------------------------------------------------------------------- scenario files
def test_a_byte_order_mark_is_read(tmp_path):
    f = tmp_path / "bom.toml"
    f.write_bytes(b"\xef\xbb\xbf" + (PROBLEMS / "dannemiller-numerical-example.toml").read_bytes())
    assert rpoplan.load_scenario(f).name == rpoplan.load_scenario(NUMEX).name


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
def test_a_device_is_not_read_forever():
    with pytest.raises(ScenarioError, match="no such file|not|regular|MB"):
        rpoplan.load_scenario("/dev/zero")


def test_deeply_nested_arrays_are_an_error(tmp_path):
    f = tmp_path / "deep.toml"
    f.write_text('name = "x"\nx = ' + "[" * 2000 + "]" * 2000 + "\n")
    with pytest.raises(ScenarioError, match="nested too deeply|not valid TOML"):
        rpoplan.load_scenario(f)


def test_a_huge_integer_is_an_error_not_an_overflow(numex):
    numex["initial"]["state"][0] = 10**400
    with pytest.raises(ScenarioError, match="integer of 401 digits") as ei:
        Scenario.from_dict(numex)
    assert ei.value.field == "initial.state[0]"


def test_a_huge_grid_is_refused_before_any_allocation():
    d = {"name": "g", "target": {"period": 5400.0}, "initial": {"state": [1.0, 0, 0, 0, 0, 0]},
         "burn": [{"name": "A", "time": 0.0, "components": ["x"]}, {"name": "B", "time": 100.0, "components": ["x"]}],
         "grid": {"start": "A", "end": "B", "count": 10**12}}
    with pytest.raises(ScenarioError, match="more than the 20000") as ei:
        Scenario.from_dict(d)
    assert ei.value.field == "grid.count"


def test_bare_names_load_the_bundled_scenario_even_with_a_local_copy(tmp_path, monkeypatch):
    (tmp_path / "problems").mkdir()
    (tmp_path / "problems" / "dannemiller-numerical-example.toml").write_text('name = "my copy"\n[target]\nperiod = 5400.0\n')
    (tmp_path / "problems" / "broken.toml").write_text("this is = = not toml")
    monkeypatch.chdir(tmp_path)
    with pytest.warns(UserWarning, match="using the bundled scenario"):
        sc = rpoplan.load_scenario("dannemiller-numerical-example")
    assert sc.name != "my copy"


def test_problems_lists_every_bundled_file(capsys):
    assert main(["problems"]) == 0
    out = capsys.readouterr().out
    assert len(out.splitlines()) == len(list(PROBLEMS.glob("*.toml")))


# --------------------------------------------------------------------------- outputs
@pytest.mark.parametrize("flag,name,expect", [
    ("--plot", "plan.txt", "ending in .png"),
    ("--plot", "no/such/folder/plan.png", "does not exist"),
    ("--plot", ".", "folder"),
    ("--report", "report.txt", "ending in .md"),
    ("--plot", "x" * 300 + ".png", "shorter name"),
])
def test_bad_output_names_are_refused_before_any_work(flag, name, expect, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["solve", NUMEX, flag, name]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and flag in err and expect in err, err


def test_a_markdown_report_never_replaces_a_file_it_did_not_write(tmp_path, capsys):
    mine = tmp_path / "r.png"
    mine.write_bytes(b"my own picture")
    assert main(["solve", NUMEX, "--report", str(tmp_path / "r.md")]) == 2
    assert mine.read_bytes() == b"my own picture" and not (tmp_path / "r.md").exists()
    assert "--report" in capsys.readouterr().err
    mine.unlink()
    for _ in range(2):  # its own figure may be replaced (a re-run)
        assert main(["solve", NUMEX, "--report", str(tmp_path / "r.md")]) == 0
    # An HTML report embeds its figure: nothing is written beside it.
    assert main(["solve", NUMEX, "--report", str(tmp_path / "h.html"), "--quiet"]) == 0
    assert not (tmp_path / "h.png").exists()
    # --plot and a Markdown report with the same PNG: written once, both satisfied.
    assert main(["solve", NUMEX, "--plot", str(tmp_path / "s.png"), "--report", str(tmp_path / "s.md"), "--quiet"]) == 0
    assert (tmp_path / "s.png").stat().st_size > 0


@pytest.mark.skipif("HIGHS" not in rpoplan.convex.installed_solvers(), reason="HiGHS not installed")
def test_back_end_banners_stay_off_stdout(capfd):
    assert main(["solve", OVER, "--method", "min-energy", "--solver", "HIGHS", "--json"]) == 0
    out = capfd.readouterr().out
    assert json.loads(out)["solver"] == "HIGHS"


def test_warnings_come_after_the_result_and_an_error_is_one_line(tmp_path, capsys):
    d = {"name": "w", "length_unit": "m", "target": {"period": 5430.0}, "initial": {"state": [1000, 100, 50, 0, 0, 0]},
         "burn": [{"name": "B1", "time": 0.0, "components": ["x", "y", "z"]},
                  {"name": "B2", "time": 5430.0 * 1.0005, "components": ["x", "y", "z"]}],
         "constraint": [{"at": "B2", "x": 0.0, "y": 0.0, "z": 0.0, "xdot": 0.0, "ydot": 0.0, "zdot": 0.0}]}
    f = tmp_path / "w.toml"
    f.write_text(_toml(d))
    code = main(["solve", str(f)])
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert all(ln.startswith("rpoplan: ") for ln in lines), err
    if code == 0:
        assert out and all("warning" in ln for ln in lines)
    else:
        assert code == 2 and len(lines) == 1


# --------------------------------------------------------------------------- API misuse
def test_the_exact_method_takes_no_solver():
    with pytest.raises(ScenarioError, match="no effect with the exact method") as ei:
        rpoplan.solve(NUMEX, solver="ECOS")
    assert ei.value.field == "solver"


def test_an_extended_model_and_its_parent_each_solve_their_own_scenario():
    from rpoplan.convex import build_model

    model = build_model(OVER, "min-fuel")
    import cvxpy as cp

    ext = model.extended(objective=1e-3 * cp.norm(model.dv, 1))
    s0 = np.array(model.system.scenario.s0) + [20_000.0, -500.0, 3000.0, 1.0, 0.2, -0.5]
    ext.resolve(s0=s0)
    plan = model.solve()  # for its own (old) scenario, whatever the shared Parameters hold
    assert max(plan.max_residuals.values()) < 1e-6
    again = model.resolve(s0=np.array(model.system.scenario.s0))
    np.testing.assert_allclose(again.components, plan.components, rtol=1e-6, atol=1e-9)


def _toml(d: dict) -> str:
    """A minimal TOML writer for the dicts these tests build (tables, arrays of tables, scalars, lists)."""
    def val(v):
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(val(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {val(x)}" for k, x in v.items()) + " }"
        return repr(float(v)) if isinstance(v, float) else str(v)

    lines = [f"{k} = {val(v)}" for k, v in d.items() if not isinstance(v, (dict, list)) or (
        isinstance(v, list) and not (v and isinstance(v[0], dict)))]
    for k, v in d.items():
        if isinstance(v, dict):
            lines.append(f"[{k}]")
            lines += [f"{kk} = {val(vv)}" for kk, vv in v.items()]
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            for item in v:
                lines.append(f"[[{k}]]")
                lines += [f"{kk} = {val(vv)}" for kk, vv in item.items()]
    return "\n".join(lines) + "\n"
