"""The command line: tables, JSON schema, one-line errors, light imports."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from rpoplan.cli import main

from conftest import PROBLEMS

NUMEX = str(PROBLEMS / "dannemiller-numerical-example.toml")


def test_solve_prints_the_table(capsys):
    from rpoplan.reference import DANNEMILLER_NUMERICAL_DV, DANNEMILLER_NUMERICAL_DV_PRECISION, printed_tolerance

    assert main(["solve", NUMEX]) == 0
    out = capsys.readouterr().out
    assert "elevation@TPI" in out and "ft/s" in out
    # Every printed Δv row is the paper's value at its printed precision (0.01 ft/s).
    tol = printed_tolerance(DANNEMILLER_NUMERICAL_DV_PRECISION)
    rows = {ln.split()[0]: [float(v) for v in ln.split()[2:5]] for ln in out.splitlines()
            if ln.split() and ln.split()[0] in DANNEMILLER_NUMERICAL_DV}
    assert set(rows) == set(DANNEMILLER_NUMERICAL_DV)
    for name, dv in rows.items():
        assert all(abs(a - b) <= tol for a, b in zip(dv, DANNEMILLER_NUMERICAL_DV[name])), (name, dv)
    total = next(float(ln.split()[-1]) for ln in out.splitlines() if ln.startswith("total"))
    assert abs(total - 54.19) <= 0.005  # the paper's magnitudes sum to 54.17 when rounded first (errata 6)


def test_solve_json_schema(capsys):
    from rpoplan.reference import DANNEMILLER_NUMERICAL_DV, DANNEMILLER_NUMERICAL_DV_PRECISION, printed_tolerance

    assert main(["solve", NUMEX, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert {"name", "length_unit", "method", "burns", "total_dv", "constraints"} <= set(d)
    assert d["length_unit"] == "ft" and d["method"] == "exact"
    assert [b["name"] for b in d["burns"]] == ["NC", "NH", "NSR", "TPI", "TPF"]
    assert set(d["burns"][0]) == {"name", "time", "dv", "magnitude"}
    assert len(d["burns"][2]["dv"]) == 3
    assert d["burns"][0]["dv"][0] == pytest.approx(DANNEMILLER_NUMERICAL_DV["NC"][0],
                                                   abs=printed_tolerance(DANNEMILLER_NUMERICAL_DV_PRECISION))
    assert set(d["constraints"][0]) == {"label", "target", "achieved", "residual", "unit"}
    assert {c["unit"] for c in d["constraints"]} == {"ft", "ft/s", "ft/s^2", "rad"}
    assert d["total_dv"] == pytest.approx(sum(b["magnitude"] for b in d["burns"]))


def test_bad_input_is_one_line_on_stderr(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(Path(NUMEX).read_text().replace('after = "NC"', 'after = "MC"'))
    assert main(["solve", str(bad)]) == 2
    cap = capsys.readouterr()
    assert cap.out == ""
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1
    assert str(bad) in lines[0] and "burn[1] (NH).after" in lines[0] and "did you mean 'NC'" in lines[0]
    assert "Traceback" not in cap.err


def test_uncontrollable_exits_nonzero(tmp_path, capsys):
    bad = tmp_path / "unc.toml"
    bad.write_text(Path(NUMEX).read_text().replace('components = ["x"]\n', 'components = ["y"]\n', 1))
    assert main(["solve", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "uncontrollable" in err and "condition number" in err


def test_problems_lists_bundled_files(capsys):
    assert main(["problems"]) == 0
    assert "dannemiller-numerical-example.toml" in capsys.readouterr().out


def test_exact_path_imports_numpy_only():
    # Every bundled scenario, loaded and (where square) solved exactly: reading its
    # extension tables ([grid], [[path]], [glideslope], [dispersion]) stays light too.
    code = (
        "import sys, pathlib\n"
        "from rpoplan.cli import main\n"
        f"for p in sorted(pathlib.Path({str(PROBLEMS)!r}).glob('*.toml')):\n"
        "    main(['solve', str(p), '--quiet'])\n"
        "heavy = sorted({m.split('.')[0] for m in sys.modules} & {'cvxpy', 'scipy', 'matplotlib', 'clarabel',"
        " 'osqp', 'qpsolvers', 'dask'})\n"
        "assert not heavy, heavy\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)


def test_errors_after_loading_name_the_file(capsys):
    assert main(["solve", str(PROBLEMS / "glideslope-vbar-shuttle.toml")]) == 2
    err = capsys.readouterr().err
    assert "glideslope-vbar-shuttle.toml" in err and "rpoplan glideslope" in err


def test_solver_without_a_convex_method_is_an_error(capsys):
    assert main(["solve", NUMEX, "--solver", "ECOS"]) == 2
    assert "--method min-fuel" in capsys.readouterr().err


def test_module_entry_point_and_version():
    r = subprocess.run([sys.executable, "-m", "rpoplan", "--version"], capture_output=True, text=True, check=True)
    assert r.stdout.startswith("rpoplan ")
