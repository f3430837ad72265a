"""OEM, OPM and CSV of a plan, read back by an independent reader (tests/_ccsds_reader.py): states to 1e-9 km,
impulses to 1e-12 km/s, every mandatory keyword, a new segment at every impulse."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from rpoplan import load_scenario, solve
from rpoplan.cli import main
from rpoplan.dynamics import propagate
from rpoplan.orbits import frame_axes, inertial_to_lvlh

from _ccsds_reader import read_oem, read_opm, seconds_from
from conftest import PROBLEMS

TLE = PROBLEMS / "tle-cargo-to-station.toml"
ELEMENTS = PROBLEMS / "elements-leo-phasing.toml"


def _kepler(X0, mu, t):
    """Two-body state after t seconds, from Lagrange's f and g with the eccentric-anomaly change (Battin §4.5):
    written for this test, apart from the product's Kepler solver."""
    r0, v0 = np.asarray(X0[:3]), np.asarray(X0[3:])
    r, v2 = np.linalg.norm(r0), v0 @ v0
    a = 1.0 / (2.0 / r - v2 / mu)
    n = math.sqrt(mu / a**3)
    sig = r0 @ v0 / math.sqrt(mu)
    dE = n * t
    for _ in range(50):  # Newton on n t = dE − (1 − r/a) sin dE + σ/√a (1 − cos dE)
        f = dE - (1 - r / a) * math.sin(dE) + sig / math.sqrt(a) * (1 - math.cos(dE)) - n * t
        fp = 1 - (1 - r / a) * math.cos(dE) + sig / math.sqrt(a) * math.sin(dE)
        step = f / fp
        dE -= step
        if abs(step) < 1e-15:
            break
    rr = a + (r - a) * math.cos(dE) + sig * math.sqrt(a) * math.sin(dE)
    F = 1 - a / r * (1 - math.cos(dE))
    G = t + math.sqrt(a**3 / mu) * (math.sin(dE) - dE)
    Fd = -math.sqrt(mu * a) / (r * rr) * math.sin(dE)
    Gd = 1 - a / rr * (1 - math.cos(dE))
    return np.concatenate([F * r0 + G * v0, Fd * r0 + Gd * v0])


def _export(tmp_path, problem, *extra):
    oem, opm, csv_ = tmp_path / "p.oem", tmp_path / "p.opm", tmp_path / "p.csv"
    assert main(["export", str(problem), "--oem", str(oem), "--opm", str(opm), "--csv", str(csv_), "-q",
                 *extra]) == 0
    return read_oem(oem.read_text()), read_opm(opm.read_text()), list(csv.reader(
        ln for ln in csv_.read_text().splitlines() if not ln.startswith("#")))


def _write_rect(tmp_path, problem):
    f = tmp_path / ("rect-" + problem.name)
    f.write_text(problem.read_text().replace('epoch = "', 'relative_frame = "rectilinear"\nepoch = "', 1))
    return f


def _split(oem):
    segs = oem["segments"]
    chaser = [s for s in segs if s["meta"]["OBJECT_NAME"] == "CHASER"]
    target = [s for s in segs if s["meta"]["OBJECT_NAME"] == "TARGET"]
    assert len(target) == 1 and len(chaser) + 1 == len(segs)
    return chaser, target[0]


def _target_at(sc, target_seg):
    ep, mu = sc.epoch, sc.target.mu * 1e-9
    e0, X0 = target_seg["lines"][0]
    t0 = seconds_from(ep, e0)
    return lambda t: _kepler(np.array(X0), mu, t - t0)


@pytest.mark.parametrize("problem", [TLE, ELEMENTS], ids=["tle", "elements"])
@pytest.mark.parametrize("frame", ["curvilinear", "rectilinear"])
def test_model_ephemeris_and_maneuvers_read_back(tmp_path, problem, frame):
    f = problem if frame == "curvilinear" else _write_rect(tmp_path, problem)
    sc = load_scenario(f)
    assert sc.orbits.relative_frame == frame
    plan = solve(sc, "exact")
    oem, opm, rows = _export(tmp_path, f, "--source", "model", "--step", "300")
    ep, km = sc.epoch, {"m": 1e-3, "km": 1.0}[sc.length_unit]
    chaser, tseg = _split(oem)
    target = _target_at(sc, tseg)
    for e, X in tseg["lines"]:  # the target's ephemeris is its two-body orbit (independent Kepler)
        Xk = target(seconds_from(ep, e))
        np.testing.assert_allclose(X[:3], Xk[:3], rtol=0, atol=1e-9)
        np.testing.assert_allclose(X[3:], Xk[3:], rtol=0, atol=1e-12)
    bt = [b.time for b in plan.burns]
    dv = [b.dv for b in plan.burns]
    for seg in chaser:
        start = seconds_from(ep, seg["meta"]["START_TIME"])
        for j, (e, X) in enumerate(seg["lines"]):
            t = seconds_from(ep, e)
            last = j == len(seg["lines"]) - 1 and len(seg["lines"]) > 1
            n = sum(1 for b in bt if (b < t if last else b <= start + 1e-9))
            want = propagate(sc.model, sc.t0, sc.s0, [t], bt[:n], dv[:n])[0] * km
            got = inertial_to_lvlh(target(t), X, frame)
            np.testing.assert_allclose(got[:3], want[:3], rtol=0, atol=1e-9)
            np.testing.assert_allclose(got[3:], want[3:], rtol=0, atol=1e-12)
    # A new segment at every impulse, each starting where the last stopped.
    starts = [seconds_from(ep, s["meta"]["START_TIME"]) for s in chaser]
    assert starts[1:] == pytest.approx([b for b in bt if b > sc.t0], abs=1e-9)
    for a, b in zip(chaser[:-1], chaser[1:]):
        assert a["meta"]["STOP_TIME"] == b["meta"]["START_TIME"]
    _check_maneuvers(sc, plan, opm, chaser, target, frame, model=True)
    _check_csv(sc, plan, rows)


def _check_maneuvers(sc, plan, opm, chaser, target, frame, model):
    ep, km = sc.epoch, {"m": 1e-3, "km": 1.0}[sc.length_unit]
    fields, mans = opm["fields"], opm["maneuvers"]
    assert len(mans) == len(plan.burns)
    X0 = np.array([float(fields[k]) for k in ("X", "Y", "Z", "X_DOT", "Y_DOT", "Z_DOT")])
    np.testing.assert_allclose(X0, sc.orbits.chaser / 1000.0, rtol=1e-15)
    assert fields["TIME_SYSTEM"] == "UTC" and fields["REF_FRAME"] == "GCRF"
    starts = {s["meta"]["START_TIME"]: s for s in chaser}
    stops = {s["meta"]["STOP_TIME"]: s for s in chaser}
    m = float(fields["MASS"])
    for b, man in zip(plan.burns, mans):
        t = seconds_from(ep, man["MAN_EPOCH_IGNITION"])
        assert t == pytest.approx(b.time, abs=1e-9) and float(man["MAN_DURATION"]) == 0.0
        post = np.array(starts[man["MAN_EPOCH_IGNITION"]]["lines"][0][1])
        pre = X0 if b.time == sc.t0 else np.array(stops[man["MAN_EPOCH_IGNITION"]]["lines"][-1][1])
        d = np.array([float(man[f"MAN_DV_{i}"]) for i in (1, 2, 3)])
        dvi = frame_axes(man["MAN_REF_FRAME"], pre).T @ d
        np.testing.assert_allclose(dvi, post[3:] - pre[3:], rtol=0, atol=1e-12)  # the ephemeris' own jump
        np.testing.assert_allclose(post[:3], pre[:3], rtol=0, atol=1e-9)  # an impulse does not move the chaser
        if model and frame == "rectilinear":  # the model adds Δv to (ẋ, ẏ, ż) along the target's LVLH axes
            np.testing.assert_allclose(frame_axes("LVLH", target(t)) @ dvi, np.asarray(b.dv) * km, rtol=0, atol=1e-12)
        dm = -m * (1.0 - math.exp(-np.linalg.norm(dvi) / (300.0 * 9.80665e-3)))  # defaults: 1000 kg, 300 s
        assert float(man["MAN_DELTA_MASS"]) == pytest.approx(dm, rel=1e-12)
        m += dm


def _check_csv(sc, plan, rows):
    head, body = rows[0], rows[1:]
    assert head[:4] == ["time_s", "utc", "kind", "event"]
    burns = [r for r in body if r[2] == "burn"]
    assert [r[3] for r in burns] == [b.name for b in plan.burns]
    for r, b in zip(burns, plan.burns):
        assert float(r[0]) == b.time and [float(v) for v in r[10:13]] == list(b.dv)
        assert seconds_from(sc.epoch, r[1].rstrip("Z")) == pytest.approx(b.time, abs=1e-6)
    times = [float(r[0]) for r in body]
    assert times == sorted(times)


def test_truth_ephemeris_after_iterate_meets_the_constraints(tmp_path):
    """The OEM of the two-body-corrected plan: the chaser's arcs are two-body conics (independent Kepler), and at
    the arrival its LVLH state is the constraints' within the iteration's tolerance (1 mm, 1 mm/s)."""
    sc = load_scenario(TLE)
    oem, opm, rows = _export(tmp_path, TLE, "--iterate", "--step", "600")
    assert "two-body truth model" in (tmp_path / "p.oem").read_text().splitlines()[2]
    ep, mu = sc.epoch, sc.target.mu * 1e-9
    chaser, tseg = _split(oem)
    target = _target_at(sc, tseg)
    for seg in chaser:
        e0, X0 = seg["lines"][0]
        t0 = seconds_from(ep, e0)
        for e, X in seg["lines"]:
            Xk = _kepler(np.array(X0), mu, seconds_from(ep, e) - t0)
            np.testing.assert_allclose(X[:3], Xk[:3], rtol=0, atol=1e-8)
            np.testing.assert_allclose(X[3:], Xk[3:], rtol=0, atol=1e-11)
    e, X = chaser[-1]["lines"][0]  # just after the final burn
    got = inertial_to_lvlh(target(seconds_from(ep, e)), X, sc.orbits.relative_frame) * 1000.0
    want = {c.key: c.target for c in sc.constraints}
    for i, k in enumerate(("x", "y", "z", "xdot", "ydot", "zdot")):
        assert got[i] == pytest.approx(want[k], abs=1e-3), k
    plan = solve(sc, "exact")
    assert len(opm["maneuvers"]) == len(plan.burns)


def test_tnw_maneuvers(tmp_path):
    sc = load_scenario(ELEMENTS)
    oem, opm, _ = _export(tmp_path, ELEMENTS, "--opm-frame", "TNW", "--source", "model")
    assert {m["MAN_REF_FRAME"] for m in opm["maneuvers"]} == {"TNW"}
    chaser, tseg = _split(oem)
    _check_maneuvers(sc, solve(sc, "exact"), opm, chaser, _target_at(sc, tseg), "curvilinear", model=True)


def test_outputs_checked_before_work_and_relative_scenarios(tmp_path, capsys):
    assert main(["export", str(TLE), "--oem", str(tmp_path / "nodir" / "x.oem")]) == 2
    assert "--oem" in capsys.readouterr().err
    assert main(["export", str(TLE), "--opm", str(tmp_path / "x.png")]) == 2
    assert "--opm" in capsys.readouterr().err
    rel = PROBLEMS / "dannemiller-numerical-example.toml"
    assert main(["export", str(rel), "--oem", str(tmp_path / "x.oem")]) == 2
    assert "[chaser]" in capsys.readouterr().err
    out = tmp_path / "rel.csv"
    assert main(["export", str(rel), "--csv", str(out), "-q"]) == 0  # a relative scenario still gives its CSV
    rows = list(csv.reader(ln for ln in out.read_text().splitlines() if not ln.startswith("#")))
    assert rows[1][1] == ""  # no epoch, no UTC
    assert not list(tmp_path.glob("*.oem"))


def test_figures_show_the_utc_epoch(tmp_path):
    from rpoplan.plotting._common import pyplot, time_axis_label

    sc = load_scenario(TLE)
    assert time_axis_label(sc) == "time [s from 2026-12-15T12:00:00 UTC]"
    assert time_axis_label(load_scenario(PROBLEMS / "dannemiller-numerical-example.toml")) == "time [s]"
    fig = solve(sc, "exact").plot(tmp_path / "p.png")
    assert any(a.get_xlabel() == time_axis_label(sc) for a in fig.axes)
    pyplot().close("all")


def test_a_truth_export_that_misses_says_so(tmp_path, capsys):
    """Without --iterate the two-body flight of the linear plan misses the hold point (198 m in x): a warning on
    stderr and in the files' header, never a silent ephemeris."""
    out = tmp_path / "a.oem"
    assert main(["export", str(TLE), "--oem", str(out), "--opm", str(tmp_path / "a.opm"), "-q"]) == 0
    err = capsys.readouterr().err
    assert "rpoplan: warning:" in err and "x@TF" in err and "--iterate" in err
    for f in (out, tmp_path / "a.opm"):
        assert any(ln.startswith("COMMENT WARNING: the exported two-body trajectory misses") for ln in
                   f.read_text().splitlines()[:6])
    read_oem(out.read_text())
