"""Scenario files: the documented form, units, and a clear error for each kind of bad input."""

from __future__ import annotations

import math

import pytest

from rpoplan import NotSquareError, Scenario, ScenarioError, UncontrollableError, load_scenario, solve_exact
from rpoplan._units import MU_EARTH, R_EARTH

from conftest import PROBLEMS


def test_bundled_problems_load():
    names = sorted(p.name for p in PROBLEMS.glob("dannemiller-*.toml"))
    assert "dannemiller-numerical-example.toml" in names
    for p in PROBLEMS.glob("*.toml"):
        sc = load_scenario(p)
        assert sc.name and sc.omega > 0 and sc.source == str(p)


def test_event_offsets(numex):
    sc = Scenario.from_dict(numex)
    t = sc.events
    assert t["NC"] == 1000.0
    assert t["NSR"] - t["NH"] == pytest.approx(0.4 * 5400.0)
    numex["burn"][1] = {"name": "NH", "after": "NC", "seconds": 300.0, "components": ["x"]}
    assert Scenario.from_dict(numex).events["NH"] == 1300.0


def test_altitude_gives_the_mean_motion_from_mu():
    sc = Scenario.from_dict(
        {"name": "alt", "length_unit": "km", "target": {"altitude": 400.0}}
    )
    assert sc.omega == pytest.approx(math.sqrt(MU_EARTH / (R_EARTH + 400e3) ** 3), rel=1e-12)
    assert sc.target.radius_m == pytest.approx(R_EARTH + 400e3, rel=1e-12)


def _err(d) -> str:
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(d)
    return str(info.value)


def test_missing_key(numex):
    del numex["name"]
    assert "missing required key 'name'" in _err(numex)


def test_missing_initial(numex):
    del numex["initial"]
    assert "[initial]" in _err(numex)


def test_unknown_key_suggests_the_nearest(numex):
    numex["burn"][2]["compnents"] = numex["burn"][2].pop("components")
    msg = _err(numex)
    assert "burn[2] (NSR).compnents" in msg and "did you mean 'components'" in msg


def test_unknown_top_level_key(numex):
    numex["lenght_unit"] = "ft"
    assert "did you mean 'length_unit'" in _err(numex)


@pytest.mark.parametrize(
    "path, value, expect",
    [
        (("initial", "time"), "1000", "initial.time: expected a number, got '1000' (str)"),
        (("initial", "time"), True, "expected a number, got True (bool)"),
        (("initial", "state"), [1.0, 2.0], "expected 6 numbers"),
        (("initial", "state"), [1, 2, 3, 4, 5, float("nan")], "initial.state[5]: must be finite, got nan"),
        (("initial", "state"), [1, 2, 3, 4, 5, float("inf")], "must be finite, got inf"),
        (("target", "period"), -5400.0, "period must be > 0"),
        (("target", "period"), 3000.0, "inside the body"),
        (("length_unit",), "furlong", "unknown length unit 'furlong'"),
        (("burn", 0, "max_dv"), 0.0, "burn[0] (NC).max_dv: must be > 0 (length unit/s), got 0.0"),
        (("burn", 2, "max_dv"), -3.0, "must be > 0 (length unit/s), got -3.0"),
        (("burn", 2, "max_dv"), "5", "expected a number, got '5' (str)"),
    ],
)
def test_wrong_values(numex, path, value, expect):
    d = numex
    for k in path[:-1]:
        d = d[k]
    d[path[-1]] = value
    assert expect in _err(numex)


def test_target_needs_exactly_one_definition(numex):
    numex["target"]["mean_motion"] = 0.001
    assert "exactly one of semi_major_axis, perigee_radius, perigee_altitude, period, mean_motion, altitude" in _err(numex)


def test_unknown_event_in_after(numex):
    numex["burn"][1]["after"] = "MC"
    msg = _err(numex)
    assert "unknown event 'MC'" in msg and "did you mean 'NC'" in msg


def test_unknown_event_in_at(numex):
    numex["constraint"][1]["at"] = "TPJ"
    msg = _err(numex)
    assert "constraint[1].at" in msg and "unknown event 'TPJ'" in msg and "'TPI'" in msg


def test_after_must_name_an_earlier_burn(numex):
    numex["burn"][1]["after"] = "TPF"
    assert "'after' must name an earlier burn" in _err(numex)


def test_events_out_of_order(numex):
    numex["burn"][2] = {"name": "NSR", "time": 2000.0, "components": ["x", "z"]}
    assert "not after the previous burn 'NH'" in _err(numex)


def test_burn_before_initial_time(numex):
    numex["burn"][0]["time"] = 500.0
    assert "before the initial time 1000.0 s" in _err(numex)


def test_constraint_before_initial_time(numex):
    numex["constraint"].append({"time": 10.0, "x": 0.0})
    assert "before the initial time" in _err(numex)


def test_unknown_component(numex):
    numex["burn"][0]["components"] = ["w"]
    assert "unknown component 'w'" in _err(numex)


def test_empty_components(numex):
    numex["burn"][0]["components"] = []
    assert "non-empty list of axes" in _err(numex)


def test_duplicate_burn_names(numex):
    numex["burn"][1]["name"] = "NC"
    numex["burn"][1]["after"] = "NC"
    assert "duplicate burn name 'NC'" in _err(numex)


def test_duplicate_constraint(numex):
    numex["constraint"].append({"at": "NSR", "z": 5.0})
    assert "duplicate constraint 'z@NSR'" in _err(numex)


def test_constraint_without_quantity(numex):
    numex["constraint"].append({"at": "NSR"})
    assert "no constrained quantity" in _err(numex)


def test_file_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[target]\nperod = 5400\n')
    with pytest.raises(ScenarioError) as info:
        load_scenario(bad)
    assert str(bad) in str(info.value) and "did you mean 'period'" in str(info.value)
    bad.write_text("name = \n")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(bad)
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario(tmp_path / "missing.toml")


def test_non_square_and_uncontrollable_are_typed(numex):
    numex["burn"][3]["components"] = ["x", "z"]
    with pytest.raises(NotSquareError):
        solve_exact(Scenario.from_dict(numex))
    numex["burn"][3]["components"] = ["x", "y", "z"]
    numex["burn"][0]["components"] = ["y"]  # NC.y cannot fix the in-plane phasing alone
    with pytest.raises(UncontrollableError):
        solve_exact(Scenario.from_dict(numex))


def test_bundled_scenarios_load_by_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # away from ./problems: found through the package's own copy
    sc = load_scenario("dannemiller-numerical-example")
    assert sc.name == "NC-NH-NSR-TPI-TPF numerical example" and sc.source.endswith(".toml")
    with pytest.raises(ScenarioError, match="did you mean 'dannemiller-numerical-example.toml'"):
        load_scenario("dannemiler-numerical-example.toml")


@pytest.mark.parametrize(
    "path, value, expect",
    [
        (("length_unit",), ["ft"], "unknown length unit"),
        (("target", "body"), [1], "unknown body"),
        (("target", "period"), 1e300, "no usable circular orbit"),
        (("target", "period"), 1e-300, "no usable circular orbit"),
    ],
)
def test_absurd_values_are_scenario_errors(numex, path, value, expect):
    d = numex
    for k in path[:-1]:
        d = d[k]
    d[path[-1]] = value
    assert expect in _err(numex)


@pytest.mark.parametrize("target", [{"mean_motion": 1e300}, {"altitude": 1e300}])
def test_absurd_orbits_are_scenario_errors(numex, target):
    numex["target"] = target
    with pytest.raises(ScenarioError, match="target"):
        Scenario.from_dict(numex)


def test_unreadable_files_are_scenario_errors(tmp_path):
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(b'name = "\xff\xfe"\n')
    with pytest.raises(ScenarioError, match="not UTF-8"):
        load_scenario(bad)


def test_scenarios_pickle(tmp_path):
    # For process pools (sweeps, user scripts): read-only mappings survive a round trip.
    import pickle

    for p in PROBLEMS.glob("*.toml"):
        sc = load_scenario(p)
        back = pickle.loads(pickle.dumps(sc))
        assert back.name == sc.name and back.burns == sc.burns
        assert list(back.extensions) == list(sc.extensions)
        assert (back.s0 == sc.s0).all() and back.t0 == sc.t0 and back.omega == sc.omega
        assert [c.label for c in back.constraints] == [c.label for c in sc.constraints]
        assert all((a.row == b.row).all() and a.value == b.value for a, b in zip(back.constraints, sc.constraints))
        for b in back.burns:
            with pytest.raises(TypeError):
                b.bounds[0] = (0.0, 1.0)  # still read-only
