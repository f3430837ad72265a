"""``rpoplan verify`` on the command line."""

from __future__ import annotations

import json
import subprocess
import sys

from rpoplan.cli import main

from conftest import PROBLEMS

NUMEX = str(PROBLEMS / "dannemiller-numerical-example.toml")


def test_verify_prints_misses_with_units(capsys):
    assert main(["verify", NUMEX]) == 0
    out = capsys.readouterr().out
    assert "z@NSR" in out and "ft/s^2" in out and "terminal state, two-body truth minus CW prediction" in out
    assert "corrected" not in out


def test_verify_iterate_json_schema(capsys):
    assert main(["verify", NUMEX, "--iterate", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert {"burns", "misses"} <= set(d["cw"])
    assert {"burns", "total_dv", "misses"} <= set(d["corrected"])
    assert d["iterations"] == len(d["residual_history"]) - 1 >= 1
    assert len(d["residual_history"][0]) == len(d["cw"]["misses"]) == 10
    assert all(abs(m["miss"]) <= 1e-3 for m in d["corrected"]["misses"] if m["unit"] in ("ft", "ft/s"))
    assert d["length_unit"] == "ft"


def test_verify_json_without_iterate(capsys):
    assert main(["verify", NUMEX, "--json", "--frame", "rectilinear"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["frame"] == "rectilinear" and "iterations" not in d


def test_verify_errors_are_one_line(capsys, tmp_path):
    assert main(["verify", str(tmp_path / "missing.toml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rpoplan: error:") and err.count("\n") == 1
    # An iteration limit is reported, not a traceback.
    assert main(["verify", NUMEX, "--iterate", "--max-iter", "1"]) == 2
    err = capsys.readouterr().err
    assert "max_iter = 1" in err and err.count("\n") == 1


def test_verify_cli_imports_lightly():
    code = (
        "import sys, rpoplan.cli.verify, rpoplan.verify; "
        "bad = [m for m in ('cvxpy', 'matplotlib') if m in sys.modules]; assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_verify_shows_utc_epochs_with_a_scenario_epoch(capsys):
    # Seconds from the epoch, and the same instants as UTC, in the text and the JSON, as solve gives them.
    import datetime as dt
    import json

    from rpoplan.cli import main

    f = str(PROBLEMS / "elements-leo-phasing.toml")
    assert main(["verify", f, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)["cw"]
    assert main(["solve", f, "--json"]) == 0
    plan = json.loads(capsys.readouterr().out)
    ep = dt.datetime.fromisoformat(doc["epoch"].replace("Z", "+00:00"))
    assert doc["epoch"] == plan["epoch"]
    for b, pb in zip(doc["burns"], plan["burns"]):
        assert b["utc"] == pb["utc"]
        got = dt.datetime.fromisoformat(b["utc"].replace("Z", "+00:00"))
        assert abs((got - ep).total_seconds() - b["time"]) < 1e-6
    for m in doc["misses"]:
        got = dt.datetime.fromisoformat(m["utc"].replace("Z", "+00:00"))
        assert abs((got - ep).total_seconds() - m["time"]) < 1e-6
    assert main(["verify", f]) == 0
    text = capsys.readouterr().out
    assert f"epoch t = 0: {doc['epoch']} (UTC)" in text and f"terminal state at {doc['final_utc']}" in text
