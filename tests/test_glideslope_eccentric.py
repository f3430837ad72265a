"""The glideslope on an eccentric target: the full-state QP with the model's transition matrices, checked at e = 0
against the Zanetti–Clark optimum, converging at O(h²) on eccentric targets, and the laws refused there."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys

import pytest

from rpoplan import Scenario, ScenarioError
from rpoplan.dynamics import CWModel, YAModel
from rpoplan.glideslope import compare_laws, optimal_solution, solve_qp_model
from rpoplan.glideslope._qp_model import SELF_TOL

from conftest import ROOT


def _problem(theta_deg=90.0, e=0.0, rdotf=0.0, offset=(0.0, 0.0), duration=1800.0, **target):
    tgt = {"mean_motion": 0.00113} if e == 0.0 else {"eccentricity": e, "perigee_altitude": 400e3, **target}
    doc = {"name": "g", "length_unit": "m", "target": tgt,
           "glideslope": {"theta_deg": theta_deg, "r0": 250.0, "rdot0": 0.0, "rf": 15.0, "rdotf": rdotf,
                          "offset": list(offset), "duration": duration}}
    return Scenario.from_dict(doc).extensions["glideslope"]


@pytest.mark.parametrize("theta_deg, rdotf, offset", [(90.0, 0.0, (0.0, 0.0)), (30.0, -0.01, (0.5, 1.5)),
                                                      (0.0, -0.05, (0.0, 0.0)), (-120.0, 0.0, (0.0, 0.0))])
def test_at_e0_the_full_state_qp_converges_to_the_closed_form(theta_deg, rdotf, offset):
    # The QP of the eccentric case, run with a circular model, against the optimum of eq. (47).
    p = dataclasses.replace(_problem(theta_deg, rdotf=rdotf, offset=offset), model=CWModel(0.00113))
    J = optimal_solution(p.theta, p.omega, p.r0, p.rdot0, p.rf, p.rdotf, p.duration, offset_z=p.offset[1]).objective
    r1, r2 = solve_qp_model(p, 200), solve_qp_model(p, 400)
    e1, e2 = (r1.objective - J) / J, (r2.objective - J) / J
    assert e1 > 0 and e2 / e1 == pytest.approx(0.25, rel=0.01)  # O(h²) from above
    assert abs(r2.richardson - J) <= 1e-8 * J  # the self-check's estimate is the continuous optimum
    assert r2.estimated_error == pytest.approx(e2, rel=0.01)  # and its error estimate is the true error
    assert r2.r[0] == pytest.approx(250.0, abs=1e-9) and r2.r[-1] == pytest.approx(15.0, abs=1e-9)


@pytest.mark.parametrize("e", [0.05, 0.3, 0.74])
def test_eccentric_qp_converges_at_second_order(e):
    p = _problem(e=e, true_anomaly_deg=-40.0)
    assert isinstance(p.model, YAModel)
    res = [solve_qp_model(p, n) for n in (200, 400, 800)]
    d1, d2 = res[0].objective - res[1].objective, res[1].objective - res[2].objective
    assert d2 / d1 == pytest.approx(0.25, rel=0.02)
    assert res[2].estimated_error < res[1].estimated_error / 3.5
    assert res[2].max_offline < 1e-6 * 250.0 and res[2].estimated_error < SELF_TOL
    assert "no closed-form check" in res[2].label and res[2].to_dict()["closed_form_check"] is None


def test_eccentric_qp_tends_to_the_circular_one():
    # e → 0 with the same orbit size: the YA QP approaches the CW QP (a continuity check across the two models).
    ya = _problem(e=1e-7)
    cw = dataclasses.replace(ya, model=CWModel(ya.model.mean_motion))
    a, b = solve_qp_model(ya, 400).objective, solve_qp_model(cw, 400).objective
    assert abs(a - b) <= 1e-5 * b


def test_the_laws_are_refused_on_an_eccentric_target():
    p = _problem(e=0.2)
    with pytest.raises(ScenarioError, match="Clohessy–Wiltshire result"):
        compare_laws(p)


@pytest.mark.parametrize("change, field, words", [
    (dict(duration=None), "glideslope.duration", "RPOP's, a Clohessy–Wiltshire result"),
    (dict(qp_steps=3), "qp_steps", "even number of steps"),
    (dict(qp_steps=6), "qp_steps", "do not resolve this approach"),
])
def test_eccentric_qp_input_errors(change, field, words):
    p = dataclasses.replace(_problem(e=0.6), **change)
    with pytest.raises(ScenarioError) as exc:
        solve_qp_model(p)
    assert exc.value.field == field and words in str(exc.value)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "rpoplan", "glideslope", *args], capture_output=True, text=True,
                          cwd=ROOT, env={"PYTHONPATH": str(ROOT / "src"), "PATH": "/usr/bin:/bin"})


def test_cli_reports_the_eccentric_qp_labelled(tmp_path):
    f = tmp_path / "ecc.toml"
    f.write_text('name = "ecc"\n[target]\neccentricity = 0.3\nperigee_altitude = 400e3\n'
                 '[glideslope]\ntheta_deg = 90.0\nr0 = 250.0\nrf = 15.0\nrdotf = 0.0\nduration = 1800.0\n')
    out = _cli(str(f), "--json")
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc["dynamics"] == "yamanaka-ankersen" and doc["laws"] is None
    assert doc["qp"]["closed_form_check"] is None and doc["qp"]["estimated_error"] < SELF_TOL
    text = _cli(str(f))
    assert "not computed (Clohessy–Wiltshire results" in text.stdout and "no closed-form check" in text.stdout
    for flag in (["--simulate"], ["--plot", str(tmp_path / "g.png")], ["--solver", "osqp"]):
        bad = _cli(str(f), *flag)
        assert bad.returncode == 2 and f"{flag[0]} is not available for an eccentric target" in bad.stderr
        assert bad.stdout == "" and not (tmp_path / "g.png").exists()


def test_cli_at_e0_keeps_the_closed_form_and_reports_cw():
    out = _cli("problems/glideslope-rbar-cygnus.toml", "--json")
    doc = json.loads(out.stdout)
    assert doc["dynamics"] == "cw" and doc["laws"]["optimal"]["duration"] == pytest.approx(1791.14, abs=0.01)
    assert math.isfinite(doc["qp"]["closed_form_objective"])
