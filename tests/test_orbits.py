"""Absolute inputs: epochs, elements, inertial frames, TLEs through SGP4, the scenario keys and their errors,
and a plan from two orbits flown in the truth model from the inertial states."""

from __future__ import annotations

import datetime as dt
import json
import math
import sys

import numpy as np
import pytest

from rpoplan import ScenarioError
from rpoplan._errors import MissingDependency
from rpoplan.cli import main
from rpoplan.orbits._elements import elements_to_state, state_to_elements
from rpoplan.orbits._epoch import format_utc, parse_epoch
from rpoplan.orbits._inertial import frame_bias, teme_to_gcrf_matrix
from rpoplan.orbits._tle import tle_epoch
from rpoplan.scenario import Scenario, load_scenario

from conftest import PROBLEMS

# python-sgp4, sgp4/SGP4-VER.TLE and sgp4/tcppver.out (Vallado's verification set), satellite 00005.
L1 = "1 00005U 58002B   00179.78495062  .00000023  00000-0  28098-4 0  4753"
L2 = "2 00005  34.2682 348.7242 1859667 331.7664  19.3264 10.82419157413667"
TCPPVER = {
    0.0: [7022.46529266, -1400.08296755, 0.03995155, 1.893841015, 6.405893759, 4.534807250],
    360.0: [-7154.03120202, -3783.17682504, -3536.19412294, 4.741887409, -4.151817765, -2.093935425],
}
MU_KM = 398600.4418


def _doc(**over):
    d = {
        "name": "t",
        "length_unit": "m",
        "epoch": "2026-12-15T12:00:00Z",
        "target": {"a": 6878.137, "e": 0.001, "i_deg": 51.6, "raan_deg": 10.0, "argp_deg": 20.0,
                   "true_anomaly_deg": 30.0},
        "chaser": {"a": 6877.0, "e": 0.001, "i_deg": 51.6, "raan_deg": 10.0, "argp_deg": 20.0,
                   "true_anomaly_deg": 29.9},
    }
    for k, v in over.items():
        if v is None:
            d.pop(k, None)
        else:
            d[k] = v
    return d


def test_sgp4_verification_case_00005_through_the_scenario():
    """The TEME state out of rpoplan's TLE path (the scenario's target, GCRF, rotated back) = tcppver.out."""
    ep = tle_epoch(L1)
    assert format_utc(ep) == "2000-06-27T18:50:19.733568Z"
    for minutes, ref in TCPPVER.items():
        t = ep + dt.timedelta(minutes=minutes)
        sc = Scenario.from_dict({"name": "00005", "epoch": format_utc(t), "target": {"tle": [L1, L2]}})
        M = teme_to_gcrf_matrix(t)
        X = sc.orbits.target / 1000.0
        teme = np.concatenate([M.T @ X[:3], M.T @ X[3:]])
        np.testing.assert_allclose(teme[:3], ref[:3], rtol=0, atol=2e-7)
        np.testing.assert_allclose(teme[3:], ref[3:], rtol=0, atol=2e-9)


def test_teme_to_gcrf_vallado_example():
    """Vallado, Crawford, Hujsak & Kelso (2006), AIAA 2006-6753, the TEME → GCRF example (2004-04-06
    07:51:28.386009 UTC): r_GCRF = (5102.508958, 6123.011401, 6378.136928) km, v = (−4.74322016, 0.79053650,
    5.53375528) km/s; Skyfield's IAU 2000A frame against Vallado's IAU-76/FK5: millimetres."""
    M = teme_to_gcrf_matrix(dt.datetime(2004, 4, 6, 7, 51, 28, 386009, tzinfo=dt.timezone.utc))
    r = M @ [5094.18016210, 6127.64465950, 6380.34453270]
    v = M @ [-4.746131487, 0.785818041, 5.531931288]
    np.testing.assert_allclose(r, [5102.508958, 6123.011401, 6378.136928], rtol=0, atol=5e-6)
    np.testing.assert_allclose(v, [-4.74322016, 0.79053650, 5.53375528], rtol=0, atol=1e-6)


def test_frame_bias_against_skyfield():
    from skyfield.framelib import ICRS_to_J2000

    np.testing.assert_allclose(frame_bias(), ICRS_to_J2000, rtol=0, atol=1e-14)


def test_rv2coe_vallado_example_2_5():
    """Vallado (2013), Example 2-5: a = 36127.343 km, e = 0.832853, i = 87.870°, Ω = 227.89°, ω = 53.38°,
    ν = 92.335° (held to one unit of the last printed digit), and COE2RV back to the state."""
    X = [6524.834, 6862.875, 6448.296, 4.901327, 5.533756, -1.976341]
    el = state_to_elements(X, MU_KM)
    assert el["a"] == pytest.approx(36127.343, abs=0.01)
    assert el["e"] == pytest.approx(0.832853, abs=1e-6)
    assert math.degrees(el["i"]) == pytest.approx(87.870, abs=1.5e-3)
    assert math.degrees(el["raan"]) == pytest.approx(227.89, abs=0.01)
    assert math.degrees(el["argp"]) == pytest.approx(53.38, abs=0.01)
    assert math.degrees(el["nu"]) == pytest.approx(92.335, abs=1e-3)
    back = elements_to_state(el["a"], el["e"], el["i"], el["raan"], el["argp"], el["nu"], MU_KM)
    np.testing.assert_allclose(back, X, rtol=1e-12)


def test_elements_round_trip_and_vis_viva():
    rng = np.random.default_rng(7)
    for _ in range(200):
        a, e = rng.uniform(6800, 42000), rng.uniform(0, 0.7)
        i, O, w, nu = rng.uniform(0.01, 3.1), *rng.uniform(0, 2 * np.pi, 3)
        X = elements_to_state(a, e, i, O, w, nu, MU_KM)
        r, v = np.linalg.norm(X[:3]), np.linalg.norm(X[3:])
        assert v * v == pytest.approx(MU_KM * (2 / r - 1 / a), rel=1e-12)  # vis-viva, independent of the angles
        el = state_to_elements(X, MU_KM)
        np.testing.assert_allclose(elements_to_state(el["a"], el["e"], el["i"], el["raan"], el["argp"], el["nu"],
                                                     MU_KM), X, rtol=1e-10, atol=1e-9)


def test_epochs():
    assert parse_epoch("2026-12-15T12:00:00Z") == dt.datetime(2026, 12, 15, 12, tzinfo=dt.timezone.utc)
    assert parse_epoch("2026-12-15T13:30:00+01:30") == dt.datetime(2026, 12, 15, 12, tzinfo=dt.timezone.utc)
    assert format_utc(parse_epoch("2026-12-15T12:00:00.1234567Z"), 1.5) == "2026-12-15T12:00:01.623456Z"


def test_scenario_from_elements():
    sc = Scenario.from_dict(_doc())
    assert sc.epoch == dt.datetime(2026, 12, 15, 12, tzinfo=dt.timezone.utc)
    assert sc.target.eccentricity == pytest.approx(0.001, rel=1e-9)
    assert sc.target.dynamics == "yamanaka-ankersen"
    assert sc.target.true_anomaly == pytest.approx(math.radians(30.0), rel=1e-9)
    assert sc.target.radius_m == pytest.approx(6878137.0, rel=1e-12)
    # The chaser 0.1° of true anomaly behind on a nearly identical orbit: about 12 km behind, 1 km lower.
    assert -12.3e3 < sc.s0[0] < -11.7e3 and 0.9e3 < sc.s0[2] < 1.2e3 and abs(sc.s0[1]) < 1e-6
    km = Scenario.from_dict(_doc(length_unit="km"))
    np.testing.assert_allclose(km.s0 * 1000.0, sc.s0, rtol=1e-14)
    rect = Scenario.from_dict(_doc(relative_frame="rectilinear"))
    assert rect.orbits.relative_frame == "rectilinear"
    assert abs(rect.s0[2] - sc.s0[2]) > 1.0  # the two LVLH forms differ at second order (x²/2R ≈ 10 m here)


def test_inertial_state_frames_agree():
    """A chaser given as a GCRF state or as the same state in EME2000 or TEME gives the same relative state."""
    base = Scenario.from_dict(_doc())
    X = base.orbits.chaser / 1000.0
    ep = base.epoch
    for frame, M in (("GCRF", np.eye(3)), ("EME2000", frame_bias()), ("TEME", teme_to_gcrf_matrix(ep).T)):
        ch = {"frame": frame, "position": list(M @ X[:3]), "velocity": list(M @ X[3:])}
        sc = Scenario.from_dict(_doc(chaser=ch))
        np.testing.assert_allclose(sc.s0, base.s0, rtol=1e-9, atol=1e-7)


def test_circular_target_is_cw():
    sc = load_scenario(PROBLEMS / "elements-leo-phasing.toml")
    assert sc.target.dynamics == "cw" and sc.target.eccentricity == 0.0
    with pytest.raises(ScenarioError, match="target.dynamics.*Yamanaka"):
        Scenario.from_dict(_doc(target={**_doc()["target"], "dynamics": "cw"}))


@pytest.mark.parametrize("over, field", [
    ({"epoch": "15/12/2026 12:00"}, "epoch"),
    ({"epoch": "2026-13-15T12:00:00Z"}, "epoch"),
    ({"epoch": None}, "epoch"),
    ({"target": {"a": 6878.0, "e": 1.0, "i_deg": 1, "raan_deg": 0, "argp_deg": 0, "true_anomaly_deg": 0}},
     "target.e"),
    ({"target": {"a": 6878.0, "e": 0.1, "i_deg": 1, "raan_deg": 0, "argp_deg": 0, "true_anomaly_deg": 0}},
     "target.a"),
    ({"target": {"a": 6878.0, "e": 0.0, "i_deg": 1, "raan_deg": 0, "argp_deg": 0}}, "target.true_anomaly_deg"),
    ({"chaser": {"frame": "ECI", "position": [7000, 0, 0], "velocity": [0, 7.5, 0]}}, "chaser.frame"),
    ({"chaser": {"frame": "GCRF", "position": [7000, 0, 0], "velocity": [0, 75, 0]}}, "chaser.velocity"),
    ({"chaser": {"frame": "GCRF", "position": [7000, 0, 0]}}, "chaser.velocity"),
    ({"chaser": {"tle": [L1, L2[:-1] + "0"]}}, "chaser.tle[1]"),
    ({"chaser": {"tle": [L1[:-1], L2]}}, "chaser.tle[0]"),
    ({"chaser": {"tle": [L1, L1]}}, "chaser.tle[1]"),
    ({"chaser": {"tle": [L1]}}, "chaser.tle"),
    ({"initial": {"state": [0, 0, 0, 0, 0, 0]}}, "initial.state"),
    ({"initial": {"time": 10.0}}, "initial.time"),
    ({"relative_frame": "polar"}, "relative_frame"),
])
def test_bad_absolute_inputs(over, field):
    with pytest.raises(ScenarioError) as exc:
        Scenario.from_dict(_doc(**over))
    assert exc.value.field == field, str(exc.value)


def test_bad_input_on_the_command_line_is_one_line(tmp_path, capsys):
    bad = (PROBLEMS / "tle-cargo-to-station.toml").read_text().replace("0  9995", "0  9996")
    f = tmp_path / "bad.toml"
    f.write_text(bad)
    assert main(["relative", str(f)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "target.tle[0]" in err and "checksum" in err


def test_chaser_needs_an_absolute_target():
    d = {"name": "x", "target": {"period": 5400.0}, "chaser": _doc()["chaser"]}
    with pytest.raises(ScenarioError, match="chaser"):
        Scenario.from_dict(d)


def test_missing_sgp4_is_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "sgp4.api", None)
    with pytest.raises(MissingDependency, match=r"pip install 'rpoplan\[orbits\]'"):
        load_scenario(PROBLEMS / "tle-cargo-to-station.toml")


def test_relative_json(capsys):
    assert main(["relative", str(PROBLEMS / "tle-cargo-to-station.toml"), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["epoch"] == "2026-12-15T12:00:00.000000Z"
    assert doc["relative_frame"] == "curvilinear" and doc["length_unit"] == "m"
    assert doc["target"]["i_deg"] == pytest.approx(51.6, abs=0.3)  # GCRF, not TEME: within the precession
    assert 400 < doc["target"]["perigee_altitude"] < 430
    sc = load_scenario(PROBLEMS / "tle-cargo-to-station.toml")
    assert doc["state"] == list(sc.s0)
    assert doc["target"]["mean_motion"] == sc.target.omega


@pytest.mark.parametrize("name", ["tle-cargo-to-station.toml", "elements-leo-phasing.toml"])
def test_plan_from_two_orbits_meets_its_constraints_after_iterate(name):
    """Flown in the two-body truth model from the chaser's inertial state, iterate meets every constraint."""
    from rpoplan.verify import TruthModel, iterate, lvc_to_inertial, target_state
    from rpoplan.verify._frames import orbit_of
    from rpoplan.verify._verify import truth_start

    sc = load_scenario(PROBLEMS / name)
    o = sc.orbits
    Q = o.plane_axes
    orbit = orbit_of(sc)
    # The truth model's target is the target's own inertial state, rotated into its axes.
    T = target_state(orbit, sc.t0)
    np.testing.assert_allclose(Q @ T[:3], o.target[:3], rtol=1e-12, atol=1e-6)
    np.testing.assert_allclose(Q @ T[3:], o.target[3:], rtol=1e-12, atol=1e-9)
    for frame in ("curvilinear", "rectilinear"):
        truth = TruthModel.from_scenario(sc, frame=frame)
        X = lvc_to_inertial(orbit, sc.t0, truth_start(sc, truth), frame)
        np.testing.assert_allclose(Q @ X[:3], o.chaser[:3], rtol=1e-12, atol=1e-6)
        np.testing.assert_allclose(Q @ X[3:], o.chaser[3:], rtol=1e-12, atol=1e-9)
    res = iterate(sc, tol=1e-3, frame=o.relative_frame)
    assert res.converged
    assert max(abs(m.miss) for m in res.corrected.misses) < 1e-3
    assert res.iterations >= 1  # the linear plan itself misses by metres in two-body motion


def test_verify_iterate_on_the_command_line(capsys):
    assert main(["verify", str(PROBLEMS / "tle-cargo-to-station.toml"), "--iterate", "--json", "-q"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["frame"] == "curvilinear"  # the scenario's relative_frame
    assert max(abs(m["miss"]) for m in doc["corrected"]["misses"]) < 1e-3
    assert max(abs(m["miss"]) for m in doc["cw"]["misses"]) > 10.0  # the linear plan alone misses in two-body motion
