"""The example scripts run (on small settings) and write what they promise."""

from __future__ import annotations

import subprocess
import sys

import pytest

from conftest import ROOT

EXAMPLES = sorted((ROOT / "examples").glob("*.py"))


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.stem)
def test_example_runs(script, tmp_path):
    args = [sys.executable, str(script), str(tmp_path / "out")]
    if "--small" in script.read_text():
        args.append("--small")
    r = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    written = list((tmp_path / "out").iterdir())
    assert written, "the example wrote nothing"
    for f in written:
        assert f.stat().st_size > 0, f


def test_dannemiller_example_writes_the_tables(tmp_path):
    script = ROOT / "examples" / "dannemiller_2011.py"
    subprocess.run([sys.executable, str(script), str(tmp_path)], check=True, capture_output=True)
    for name in ("numerical_example_dv.md", "numerical_example_dv.csv", "numerical_example_A.txt",
                 "numerical_example_B.txt", "numerical_example.png", "simple_two_burn.png", "nc_nh_ti_tf.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    csv = (tmp_path / "numerical_example_dv.csv").read_text().splitlines()
    assert csv[1].startswith("NC,1000.000,-18.96")
