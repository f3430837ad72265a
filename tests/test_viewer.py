"""The interactive HTML viewer, opened in a real headless browser (Debian's Chromium, driven by Selenium).

The page must load with no console error, hold the expected traces (with
units in their hover text), have a time slider that moves the chaser, and
render a non-blank picture.  Skips, saying why, when plotly, Selenium or
the browser is missing (``.ci/run`` installs all three).
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

import rpoplan
from rpoplan.cli import main

from conftest import PROBLEMS

NUMEX = PROBLEMS / "dannemiller-numerical-example.toml"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver")


def test_viewer_is_one_self_contained_file(tmp_path):
    pytest.importorskip("plotly", reason="the viewer needs plotly: pip install 'rpoplan[viewer]'")
    out = tmp_path / "plan.html"
    assert main(["solve", str(NUMEX), "--quiet", "--html", str(out)]) == 0
    text = out.read_text()
    # plotly.js is inside the page: no script is loaded from anywhere.
    assert "<script src=" not in text.replace("<script src=\"data:", "") and len(text) > 1_000_000
    for name in ("NC", "NH", "NSR", "TPI", "TPF", "54.1906", "dv-table"):
        assert name in text


def test_viewer_output_name_is_checked_before_any_work(capsys):
    assert main(["solve", str(NUMEX), "--html", "plan.png"]) == 2
    cap = capsys.readouterr()
    assert cap.out == "" and "--html" in cap.err and ".html" in cap.err


def test_viewer_without_plotly_is_a_typed_error(monkeypatch, tmp_path):
    import builtins

    real = builtins.__import__

    def no_plotly(name, *a, **k):
        if name.startswith("plotly"):
            raise ImportError("no plotly")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_plotly)
    from rpoplan.plotting import write_html

    with pytest.raises(ImportError, match=r"pip install 'rpoplan\[viewer\]'") as info:
        write_html(rpoplan.solve(NUMEX), tmp_path / "v.html")
    assert isinstance(info.value, rpoplan.RpoplanError)


def _missing(why: str):
    # .ci/run sets RPOPLAN_REQUIRE_BROWSER: there the browser test must run, not skip.
    if os.environ.get("RPOPLAN_REQUIRE_BROWSER"):
        pytest.fail(f"RPOPLAN_REQUIRE_BROWSER is set but {why}")
    pytest.skip(why)


@pytest.fixture(scope="module")
def browser():
    try:
        import plotly  # noqa: F401
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError as exc:
        _missing(f"the browser test needs plotly and selenium (pip install '.[test]'): {exc}")
    if not (CHROMIUM and CHROMEDRIVER):
        _missing("no headless browser: apt-get install -y chromium chromium-driver (.ci/run does)")
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    # Headless, offline: no background connections on a machine without network; WebGL in software.
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
              "--disable-background-networking", "--disable-component-update", "--disable-sync",
              "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--window-size=1300,1300"):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    driver.set_page_load_timeout(60)
    driver.set_script_timeout(30)
    yield driver
    driver.quit()


def _open(driver, path: Path):
    driver.get(path.resolve().as_uri())
    # Ready when plotly has laid the plot out (bounded: the script timeout ends it).
    driver.execute_async_script(
        "const done = arguments[arguments.length - 1]; let n = 0;"
        "(function wait(){ const g = document.getElementById('rpoplan-viewer');"
        " if (g && g._fullLayout && g.querySelector('canvas, .main-svg')) { setTimeout(() => done(true), 500); }"
        " else if (++n > 200) { done(false); } else { setTimeout(wait, 100); } })();")
    errors = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
    assert not errors, errors
    return driver.execute_script(
        "const g = document.getElementById('rpoplan-viewer');"
        "return {names: g.data.map(t => t.name), hover: g.data.map(t => t.hovertemplate || ''),"
        " slider: g.layout.sliders[0].steps.length,"
        " chaser: g.data.findIndex(t => t.name === \"chaser at the slider's time\")};")


def _non_blank(png: bytes) -> float:
    import io

    import matplotlib.image as mpimg

    img = mpimg.imread(io.BytesIO(png), format="png")[..., :3]
    return float(np.mean(np.any(np.abs(img - 1.0) > 0.1, axis=-1)))  # share of pixels that are not white


@pytest.mark.parametrize("cmd,extra", [
    ("solve", []),
    ("verify", ["--iterate"]),
    ("solve", ["--method", "min-fuel"]),
], ids=["solve", "verify-iterate", "solve-min-fuel-paths"])
def test_viewer_in_a_headless_browser(browser, tmp_path, cmd, extra):
    problem = PROBLEMS / ("dannemiller-overactuated-bounded.toml" if "min-fuel" in extra else NUMEX.name)
    out = tmp_path / "v.html"
    assert main([cmd, str(problem), "--quiet", "--html", str(out), *extra]) == 0
    page = _open(browser, out)
    names = page["names"]
    assert {"CW trajectory", "burns", "target", "chaser at the slider's time"} <= set(names)
    if cmd == "verify":
        assert {"CW plan, truth model", "corrected plan, truth model", "CW plan: ‖Δr‖"} <= set(names)
    if "min-fuel" in extra:  # the bounded scenario's keep-out floor, box and approach cone are drawn
        assert any(n.startswith("keep-out boundary") for n in names)
        assert any(n.startswith("approach cone") for n in names)
        assert any(n.startswith("position box") for n in names)
    unit = rpoplan.load_scenario(problem).length_unit
    assert f"x = %{{x:.5g}} {unit}" in page["hover"][names.index("CW trajectory")]
    assert page["slider"] >= 50
    # Moving the slider moves the chaser along the trajectory.
    before = browser.execute_script(f"return document.getElementById('rpoplan-viewer').data[{page['chaser']}].x[0]")
    browser.execute_script(
        "const g = document.getElementById('rpoplan-viewer'); const s = g.layout.sliders[0].steps;"
        "Plotly.restyle(g, s[s.length - 1].args[0], s[s.length - 1].args[1]);")
    after = browser.execute_script(f"return document.getElementById('rpoplan-viewer').data[{page['chaser']}].x[0]")
    if cmd == "verify":  # the error panel's cursor moves with the chaser: the last step is the arrival time
        cur = browser.execute_script("const g = document.getElementById('rpoplan-viewer');"
                                     "return g.data.find(t => t.name === \"error at the slider's time\").x[0]")
        assert cur == pytest.approx(rpoplan.load_scenario(problem).burns[-1].time)
    plan = rpoplan.solve(problem, "min-fuel" if "min-fuel" in extra else "exact")
    end = plan.trajectory(n=600).states[-1]
    assert after == pytest.approx(end[0], abs=1e-6 * max(1.0, abs(end[0]))) and after != before
    shot = browser.get_screenshot_as_png()
    assert _non_blank(shot) > 0.05, "the screenshot is (nearly) blank"
    (tmp_path / "shot.png").write_bytes(shot)


def test_sweep_viewer_in_a_headless_browser(browser, tmp_path):
    out = tmp_path / "s.html"
    assert main(["sweep", str(PROBLEMS / "dannemiller-dispersed.toml"), "-n", "500", "--quiet", "--html",
                 str(out)]) == 0
    page = _open(browser, out)
    assert "initial-state dispersion, 3σ position" in page["names"]
    assert "total Δv, samples per bin" in page["names"]
    assert _non_blank(browser.get_screenshot_as_png()) > 0.05
    json.dumps(page)  # plain data came back from the page
