"""What a sweep refuses, stops on, records and warns about: outputs, budgets, failures, JSON, fallbacks.

The process-level behaviour under real signals and killed workers is in
``test_sweep_signals.py``; here the same machinery is driven in-process.
"""

from __future__ import annotations

import json
import math
import os
import signal
import time
import warnings

import numpy as np
import pytest
from conftest import PROBLEMS, numerical_example_dict
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rpoplan
from rpoplan import ScenarioError
from rpoplan._errors import OutputPathError
from rpoplan.cli import main
from rpoplan.sweep import (
    BLOCK,
    MAX_SAMPLES,
    Dispersion,
    SweepError,
    SweepWarning,
    _budget,
    _runner,
    sweep,
)
from rpoplan.sweep._pool import ProcessPool, WorkerFailure
from rpoplan.sweep._result import json_safe
from rpoplan.sweep._stop import Stop, StopGuard, exit_status

DISPERSED = str(PROBLEMS / "dannemiller-dispersed.toml")
OVERACT = PROBLEMS / "dannemiller-overactuated.toml"
SIGMA = [1000.0, 1000.0, 1000.0, 1.0, 1.0, 1.0]  # ft, ft/s


def _scenario(max_dv=None, **dispersion):
    d = numerical_example_dict()
    if max_dv is not None:
        d["burn"][0]["max_dv"] = max_dv  # NC: nominal 18.96 ft/s
    if dispersion:
        d["dispersion"] = dispersion
    return rpoplan.Scenario.from_dict(d)


def _stats_tuple(res):
    return [(k, s.count, s.mean, s.std, s.min, s.max, s.p50, s.p95, s.p99) for k, s in res.stats.items()]


def _strict(d) -> dict:
    """``d`` through strict JSON: no NaN or Infinity (json.dumps raises on them with allow_nan=False)."""
    return json.loads(json.dumps(d, allow_nan=False))


@pytest.fixture
def no_work(monkeypatch):
    """Fail the test if a sweep gets as far as building its plan."""
    def boom(*a, **k):
        raise AssertionError("the sweep started working before rejecting its arguments")

    monkeypatch.setattr(_runner, "_exact_spec", boom)
    monkeypatch.setattr(_runner, "_convex_spec", boom)


# --------------------------------------------------------------------------- outputs, before any work
@pytest.mark.parametrize("name, words", [
    ("samples.csv", "ending in .npz, .parquet"),
    ("s\x00.npz", "NUL byte"),
    ("nosuchdir/s.npz", "does not exist"),
])
def test_bad_save_names_are_refused_before_any_work(tmp_path, no_work, name, words):
    with pytest.raises(OutputPathError, match=words):
        sweep(_scenario(sigma=SIGMA), samples=10, save=f"{tmp_path}/{name}")


def test_a_folder_or_an_unwritable_partial_name_is_refused_before_any_work(tmp_path, no_work):
    (tmp_path / "d.npz").mkdir()
    with pytest.raises(OutputPathError, match="it is a folder"):
        sweep(_scenario(sigma=SIGMA), samples=10, save=tmp_path / "d.npz")
    (tmp_path / "s.partial.npz").mkdir()  # where an incomplete sweep would write
    with pytest.raises(OutputPathError, match=r"partial-result name of .*s\.npz"):
        sweep(_scenario(sigma=SIGMA), samples=10, save=tmp_path / "s.npz")


@pytest.mark.parametrize("flag, name, words", [
    ("--plot", "hist.txt", "--plot: cannot write a figure to 'hist.txt': use a file name ending in .png"),
    ("--save", "samples.txt", "--save: cannot write the samples"),
    ("--save", "/", "--save: cannot write the samples to '/'"),
])
def test_cli_checks_every_output_name_before_the_sweep(monkeypatch, capsys, flag, name, words):
    called = []
    monkeypatch.setattr(rpoplan.sweep, "sweep", lambda *a, **k: called.append(1))
    monkeypatch.setattr(_runner, "sweep", lambda *a, **k: called.append(1))
    assert main(["sweep", DISPERSED, "-n", "1e9", flag, name]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0]
    assert not called


@pytest.mark.parametrize("address, words", [
    ("foo", "cannot use 'foo': expected 'local', or a scheduler address SCHEME://HOST:PORT"),
    ("tcp://", "cannot use 'tcp://': expected 'local'"),
    ("inproc://x", "exists only inside the Python process that made it"),
    ("http://h:8786", "unknown address scheme 'http'"),
    ("tcp://h:99999", "port 99999 is not in 1–65535"),
    ("tcp://h:port", "cannot use 'tcp://h:port'"),
])
def test_dask_addresses_are_checked_before_any_work(no_work, capsys, address, words):
    with pytest.raises(ScenarioError, match=words) as ei:
        sweep(_scenario(sigma=SIGMA), samples=10, dask=address)
    assert ei.value.field == "dask" and "tcp, tls, ws or wss" in str(ei.value)
    assert main(["sweep", DISPERSED, "-n", "10", "--dask", address]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--dask: " in err[0] and words in err[0]


# --------------------------------------------------------------------------- budgets
def test_sample_count_beyond_what_a_sweep_can_count(no_work, capsys):
    with pytest.raises(ScenarioError, match=r"1\.00e\+30 samples is more than a sweep can count exactly \(2⁵³"):
        sweep(_scenario(sigma=SIGMA), samples=10**30)
    assert MAX_SAMPLES == 2**53
    assert main(["sweep", DISPERSED, "--samples", "1e30"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--samples: 1.00e+30 samples" in err[0]


def test_samples_in_scientific_notation(capsys):
    assert main(["sweep", DISPERSED, "-n", "2e3", "--quiet", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["samples"] == 2000
    with pytest.raises(SystemExit):
        main(["sweep", DISPERSED, "-n", "2.5"])
    assert "expected a whole number of samples" in capsys.readouterr().err


def test_saving_more_samples_than_the_disk_holds_is_refused_with_the_numbers(tmp_path):
    # 10 burn components and 5 burns: 8 + 48 + 80 + 40 + 8 + 1 = 185 bytes per sample, written twice.
    with pytest.raises(SweepError, match=r"needs 370 TB .*185 bytes per sample.*free there; ask for at most") as ei:
        sweep(_scenario(sigma=SIGMA), samples=10**12, save=tmp_path / "s.npz")
    assert ei.value.reason == "disk" and ei.value.result is None
    assert list(tmp_path.iterdir()) == []


def test_keeping_more_values_than_memory_holds_is_refused(monkeypatch):
    monkeypatch.setattr(_budget, "available_memory", lambda: (10**9, "memory available (test)"))
    sc = rpoplan.load_scenario(OVERACT)
    with pytest.raises(SweepError, match=r"keeps every sample's Δv .* 10000000 samples × 6 columns × 8 bytes.*"
                                         r"= 960 MB, more than the 800 MB") as ei:
        sweep(sc, Dispersion.from_sigma(SIGMA), samples=10**7, method="min-fuel")
    assert ei.value.reason == "memory" and "ask for at most 8333333 samples" in str(ei.value)
    # Exact percentiles have the same budget; the histogram sketch does not grow with n.
    with pytest.raises(SweepError, match="lower exact_percentile_limit"):
        sweep(_scenario(sigma=SIGMA), samples=10**7)
    res = sweep(_scenario(sigma=SIGMA), samples=5 * BLOCK, exact_percentile_limit=0)
    assert res.percentile_method == "histogram"


def test_a_sweep_that_cannot_meet_its_time_limit_is_refused_up_front(tmp_path):
    # 1e15 samples: days at any rate this kernel reaches, against the default hour.
    with pytest.raises(SweepError, match=r"would take about .* days .* more than its time limit of 60 min") as ei:
        sweep(_scenario(sigma=SIGMA), samples=10**15)
    assert ei.value.reason == "time limit" and ei.value.result is None
    # ~1 s of work (4e6 samples at a few 1e6/s) against 0.2 s: refused after the probe, nothing written.
    with pytest.raises(SweepError, match=r"more than its time limit of 0\.2 s"):
        sweep(_scenario(sigma=SIGMA), samples=4_000_000, time_limit=0.2, save=tmp_path / "s.npz")
    assert list(tmp_path.iterdir()) == []


@pytest.fixture
def no_estimate(monkeypatch):
    # The up-front estimate has its own tests; here a slow pool start on a busy machine
    # must not turn "stopped at the limit" into "refused up front".
    monkeypatch.setattr(_runner, "check_time", lambda *a, **k: None)


@pytest.mark.parametrize("workers", [1, 2])
def test_reaching_the_time_limit_is_an_error_with_the_statistics_so_far(tmp_path, no_estimate, workers):
    sc = _scenario(sigma=SIGMA, seed=3)

    def slow(done, total):
        if done > 4 * BLOCK:  # after the probe: the estimate passes, then the run is slow
            time.sleep(0.25)

    with pytest.raises(SweepError, match=r"time limit of 1 s reached after \d+ of") as ei:
        sweep(sc, samples=60 * BLOCK, chunk_size=BLOCK, progress=slow, time_limit=1.0, workers=workers,
              save=tmp_path / "s.npz")
    res = ei.value.result
    assert ei.value.reason == "time limit" and res.stop_reason == "time limit" and not res.complete
    assert 0 < res.n_done < 60 * BLOCK and res.saved == str(tmp_path / "s.partial.npz")
    assert _stats_tuple(res) == _stats_tuple(sweep(sc, samples=res.n_done))
    with np.load(tmp_path / "s.partial.npz") as f:
        assert f["total_dv"].shape == (res.n_done,) and str(f["stop_reason"]) == "time limit"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.partial.npz"]


def test_time_limit_and_signals_cover_the_preparation_too(monkeypatch, capsys):
    real = _runner._exact_spec

    def slow_spec(*a, **k):
        time.sleep(3.0)  # e.g. a huge plan to build: the alarm interrupts it
        return real(*a, **k)

    monkeypatch.setattr(_runner, "_exact_spec", slow_spec)
    with pytest.raises(SweepError, match=r"time limit of 0\.5 s reached before the first sample, while the plan"):
        sweep(_scenario(sigma=SIGMA), samples=10, time_limit=0.5)

    def terminated(*a, **k):
        signal.raise_signal(signal.SIGTERM)

    monkeypatch.setattr(_runner, "_exact_spec", terminated)
    with pytest.raises(Stop, match="SIGTERM"):
        sweep(_scenario(sigma=SIGMA), samples=10)
    assert main(["sweep", DISPERSED, "-n", "10"]) == 128 + signal.SIGTERM
    assert capsys.readouterr().err.strip() == "rpoplan: stopped by SIGTERM before the first sample"


def test_time_limit_holds_off_the_main_thread_too(no_estimate):
    import threading

    out = {}

    def run():
        try:
            sweep(_scenario(sigma=SIGMA), samples=60 * BLOCK, chunk_size=BLOCK, workers=2, time_limit=1.0,
                  progress=lambda d, t: time.sleep(0.25 if d > 4 * BLOCK else 0))
        except SweepError as exc:
            out["err"] = exc

    th = threading.Thread(target=run)
    th.start()
    th.join(timeout=120)
    assert out["err"].reason == "time limit" and out["err"].result.n_done < 60 * BLOCK


@pytest.mark.parametrize("kw, words", [
    ({"time_limit": 0}, "time_limit must be a number > 0"),
    ({"time_limit": math.inf}, "time_limit must be a number > 0 and finite"),
    ({"max_failure_rate": 1.5}, "max_failure_rate must be a number ≥ 0 and ≤ 1"),
    ({"max_failure_rate": float("nan")}, "max_failure_rate"),
])
def test_budget_arguments_are_checked_before_any_work(no_work, kw, words):
    with pytest.raises(ScenarioError, match=words):
        sweep(_scenario(sigma=SIGMA), samples=10, **kw)


# --------------------------------------------------------------------------- failures
def test_every_sample_failed_is_an_error_with_the_first_reason(capsys):
    # NC capped at 10 ft/s (nominal 18.96): infeasible at the nominal state and for every dispersed one.
    sc = _scenario(max_dv=10.0, sigma=SIGMA, seed=4, samples=10)
    with pytest.raises(SweepError, match=r"every one of the 10 samples failed, so there are no statistics;"
                                         r" first failure: sample #0: InfeasibleError") as ei:
        sweep(sc, method="min-fuel", max_failure_rate=1.0)
    res = ei.value.result
    assert ei.value.reason == "failures" and res.n_failed == res.n_done == 10 and res.total.count == 0
    d = _strict(res.to_dict())
    assert d["total"]["mean"] is None and d["total"]["p99"] is None and d["failed"] == 10
    assert d["pilot_failure"].startswith("InfeasibleError")


def test_a_scenario_whose_nominal_solve_fails_fails_fast():
    sc = _scenario(max_dv=10.0, sigma=SIGMA, seed=4, samples=100_000)
    with pytest.raises(SweepError, match=r"the solve at the nominal initial state failed \(InfeasibleError.*and so"
                                         r" did every one of the first \d+ dispersed samples") as ei:
        sweep(sc, method="min-fuel", max_failure_rate=1.0)
    assert ei.value.result.n_done <= _runner.PROBE["convex"][1]


def test_more_failures_than_the_budget_stop_the_sweep_early():
    sc = _scenario(max_dv=20.0, sigma=SIGMA, seed=4, samples=2000)  # ~1/3 of the samples infeasible
    with pytest.raises(SweepError, match=r"stopped after \d+ of 2000 samples: \d+ failed, more than"
                                         r" max_failure_rate = 0.01 allows \(20 of 2000\)") as ei:
        sweep(sc, method="min-fuel")
    res = ei.value.result
    assert ei.value.reason == "failures" and res.stop_reason == "failures"
    assert 20 < res.n_failed and res.n_done < 2000  # stopped as soon as the verdict was certain
    assert _strict(res.to_dict())["complete"] is False


def test_failures_within_the_budget_are_a_warning_and_recorded():
    sc = _scenario(max_dv=20.0, sigma=SIGMA, seed=4, samples=200)
    with pytest.warns(SweepWarning, match=r"\d+ of 200 samples failed \(.* %\): the statistics are of the other"):
        res = sweep(sc, method="min-fuel", max_failure_rate=0.5)
    assert res.complete and 0 < res.n_failed < 100 and res.total.count == 200 - res.n_failed
    assert res.warnings and "samples failed" in res.warnings[0]
    d = _strict(res.to_dict())
    assert d["failure_rate"] == res.n_failed / 200 and d["max_failure_rate"] == 0.5 and d["warnings"]


def test_cli_failure_rules(capsys, tmp_path):
    path = tmp_path / "capped.toml"
    text = (PROBLEMS / "dannemiller-numerical-example.toml").read_text()
    path.write_text(text.replace('components = ["x"]', 'components = ["x"]\nmax_dv = 20.0', 1)
                    + "\n[dispersion]\nsigma = [1000.0, 1000.0, 1000.0, 1.0, 1.0, 1.0]\nseed = 4\nsamples = 200\n")
    # Beyond the default 1 %: exit 2, the statistics of what was done on stdout, one error line.
    assert main(["sweep", str(path), "--method", "min-fuel", "--quiet"]) == 2
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert len(err) == 1 and "more than max_failure_rate = 0.01 allows" in err[0]
    assert "stopped (failures)" in cap.out
    # Accepted: exit 0 and one warning line with the count.
    assert main(["sweep", str(path), "--method", "min-fuel", "--max-failure-rate", "0.5"]) == 0
    cap = capsys.readouterr()
    assert cap.err.startswith("rpoplan: warning: ") and " of 200 samples failed (" in cap.err
    assert "failed (" in cap.out


# --------------------------------------------------------------------------- JSON
def test_json_safe_replaces_every_non_finite_number():
    v = {"a": [1.0, math.nan, np.float64(np.inf)], "b": (np.int64(3), -math.inf), "c": np.bool_(True), "d": "nan"}
    assert json_safe(v) == {"a": [1.0, None, None], "b": [3, None], "c": True, "d": "nan"}
    _strict(json_safe(v))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(1, 4), sx=st.sampled_from([0.0, 1.0, 1e3, 1e153, 1e154]),
       sv=st.sampled_from([0.0, 1e-3, 1.0, 1e154]), seed=st.integers(0, 3))
def test_result_json_is_strict_whatever_failed(n, sx, sv, seed):
    # Zero spread, one sample (no std), overflowing samples (failed), all failed: always strict JSON.
    # sweep() refuses dispersions beyond the linear model (check_reach); the overflowing samples
    # behind that door are tested with it held open.
    from unittest import mock

    sc = _scenario(sigma=[sx, sx, sx, sv, sv, sv], seed=seed)
    with warnings.catch_warnings(), mock.patch("rpoplan.sweep._runner.check_reach", lambda disp, scenario: None):
        warnings.simplefilter("ignore", SweepWarning)
        try:
            res = sweep(sc, samples=n, max_failure_rate=1.0)
        except SweepError as exc:
            res = exc.result
    d = _strict(res.to_dict())
    overflow = any("std of total overflows double precision" in w for w in res.warnings)
    assert d["done"] == n and (d["total"]["std"] is None) == (res.total.count < 2 or overflow)
    # Whatever is reported is a real number: no inf stands in for an overflowed statistic.
    for st_ in res.stats.values():
        assert not any(math.isinf(v) for v in st_.__dict__.values())


def test_cli_json_is_strict_for_one_sample(capsys):
    assert main(["sweep", DISPERSED, "-n", "1", "--json", "--quiet"]) == 0
    d = json.loads(capsys.readouterr().out, parse_constant=lambda c: pytest.fail(f"non-strict JSON {c}"))
    assert d["total"]["std"] is None and d["total"]["mean"] > 0 and d["complete"] is True


# --------------------------------------------------------------------------- covariance files
def _cov_error(tmp_path, capsys, name, write):
    path = tmp_path / name
    write(path)
    assert main(["sweep", DISPERSED, "--covariance", str(path), "-n", "10"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    return err[0]


def test_covariance_file_shape_and_dtype_are_named(tmp_path, capsys):
    err = _cov_error(tmp_path, capsys, "c.npy", lambda p: np.save(p, np.eye(5)))
    assert "expected a 6 × 6 covariance" in err and "read an array of shape (5, 5) (float64) from" in err
    err = _cov_error(tmp_path, capsys, "c.txt", lambda p: np.savetxt(p, np.arange(36.0)))
    assert "shape (36, 1)" in err
    err = _cov_error(tmp_path, capsys, "c2.npy", lambda p: np.save(p, np.eye(6) * (1 + 1j)))
    assert "expected real numbers" in err and "complex128" in err
    err = _cov_error(tmp_path, capsys, "c.npz", lambda p: np.savez(p, a=np.eye(6)))
    assert "an archive of arrays" in err


def test_covariance_file_entries_are_named(tmp_path, capsys):
    def with_entry(i, j, v, sym=True):
        C = np.diag(np.square(SIGMA))
        C[i, j] = v
        if sym:
            C[j, i] = v
        return lambda p: np.savetxt(p, C)

    err = _cov_error(tmp_path, capsys, "nan.txt", with_entry(2, 3, np.nan))
    assert "--covariance[2][3]: must be finite, got nan" in err
    err = _cov_error(tmp_path, capsys, "asym.txt", with_entry(0, 4, 0.5, sym=False))
    assert "--covariance[0][4]: covariance must be symmetric" in err
    err = _cov_error(tmp_path, capsys, "npsd.txt", with_entry(0, 1, 1.5e6))
    assert "--covariance[0][1]: covariance is not positive semidefinite" in err
    assert "|C[0][1]| = 1.5e+06 exceeds √(C[0][0] C[1][1]) = 1e+06 (correlation of x and y: 1.5)" in err


def test_jointly_inconsistent_correlations_name_the_axes():
    C = np.eye(6)
    C[0, 1] = C[1, 0] = C[0, 2] = C[2, 0] = 0.9
    C[1, 2] = C[2, 1] = -0.9  # every pair within ±1, together impossible
    with pytest.raises(ScenarioError, match="the negative direction involves") as ei:
        Dispersion.from_covariance(C)
    assert all(a in str(ei.value) for a in ("x", "y", "z")) and ei.value.field == "dispersion.covariance"


# --------------------------------------------------------------------------- fallbacks
def test_a_failed_pilot_solve_is_recorded_and_warned_about():
    # NC capped at 18.5 ft/s: infeasible at the nominal 18.96, feasible for some dispersed states.
    sc = _scenario(max_dv=18.5, sigma=SIGMA, seed=4, samples=64)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = sweep(sc, method="min-fuel", max_failure_rate=1.0)
    said = [str(w.message) for w in caught if w.category is SweepWarning]
    assert said == list(res.warnings) and len(said) == 2
    assert said[0].startswith("the pilot solve at the nominal initial state failed (InfeasibleError")
    assert "samples failed" in said[1]
    assert res.pilot_failure.startswith("InfeasibleError") and 0 < res.n_ok
    assert _strict(res.to_dict())["pilot_failure"] == res.pilot_failure


def test_direct_resolve_fallbacks_are_counted_recorded_and_warned_about(monkeypatch):
    from rpoplan.convex import ConvexModel

    sc = rpoplan.load_scenario(OVERACT)
    disp = Dispersion.from_sigma(SIGMA, seed=2)
    plain = sweep(sc, disp, samples=30, method="min-fuel")
    assert plain.resolve_path == "direct" and plain.n_fallback == 0 and not plain.warnings
    real = ConvexModel.resolve
    calls = []

    def decline_every_third(self, s0=None, s_c=None, *, strategy="auto", **kw):
        if strategy == "active-set":
            calls.append(1)
            if len(calls) % 3 == 0:
                raise ScenarioError("the active-set re-solve does not apply: test", field="strategy")
        return real(self, s0, s_c, strategy=strategy, **kw)

    monkeypatch.setattr(ConvexModel, "resolve", decline_every_third)
    with pytest.warns(SweepWarning, match=r"10 samples were re-solved on the cold full DPP path .*first: sample 2:"):
        res = sweep(sc, disp, samples=30, method="min-fuel")
    assert res.n_fallback == 10 and _strict(res.to_dict())["fallbacks"] == 10
    # The same optimum, to the interior-point tolerance.
    for name in res.stats:
        assert res.stats[name].mean == pytest.approx(plain.stats[name].mean, rel=1e-6, abs=1e-6)


# --------------------------------------------------------------------------- the pool and the stop guard
def _raises(spec, lo, hi):
    raise ValueError(f"boom {lo}")


def _exits(spec, lo, hi):
    os._exit(3)


def _killed(spec, lo, hi):
    os.kill(os.getpid(), signal.SIGKILL)


def _echo(spec, lo, hi):
    return (spec, lo, hi, os.getpid())


@pytest.mark.parametrize("fn, words", [
    (_raises, "worker process 1 of 1 failed on samples 5–6: ValueError: boom 5"),
    (_exits, "worker process 1 of 1 (pid {pid}) exited with status 3 while solving samples 5–6"),
    (_killed, "worker process 1 of 1 (pid {pid}) was killed by SIGKILL"),
])
def test_pool_reports_what_happened_to_a_chunk(fn, words):
    pool = ProcessPool(1)
    try:
        pid = pool._procs[0].pid
        with pytest.raises(WorkerFailure) as ei:
            pool.result(pool.submit(fn, "spec", 5, 7), timeout=60)
        assert words.format(pid=pid) in str(ei.value)
    finally:
        pool.abort(())
    assert not pool._procs


def test_pool_runs_chunks_and_stops_its_workers():
    pool = ProcessPool(2)
    pids = [p.pid for p in pool._procs]
    tasks = [pool.submit(_echo, "S", i, i + 1) for i in range(6)]
    out = [pool.result(t, timeout=60) for t in tasks]
    assert [o[:3] for o in out] == [("S", i, i + 1) for i in range(6)]
    assert {o[3] for o in out} == set(pids)  # both workers took chunks
    with pytest.raises(TimeoutError):
        pool.result(pool.submit(_sleep, 30.0, 0, 1), timeout=0.05)
    pool.abort(())  # kills the sleeping worker at once, and reaps both
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)


def _sleep(spec, lo, hi):
    time.sleep(spec)


def test_stop_guard_turns_signals_into_stop_and_defers_them():
    before = signal.getsignal(signal.SIGTERM)
    with StopGuard() as guard:
        with pytest.raises(Stop) as ei:
            signal.raise_signal(signal.SIGTERM)
        assert ei.value.reason == "SIGTERM"
    g2 = StopGuard()
    with g2:
        with g2.deferred():
            signal.raise_signal(signal.SIGHUP)  # recorded only
            recorded = g2.reason
        with pytest.raises(Stop, match="SIGHUP"):
            g2.check()
    assert recorded == "SIGHUP" and guard.reason == "SIGTERM"
    assert signal.getsignal(signal.SIGTERM) is before
    assert exit_status("SIGTERM") == 143 and exit_status("SIGINT") == 130 and exit_status("time limit") is None


def test_stop_guard_leaves_a_callers_handler_alone():
    seen = []
    old = signal.signal(signal.SIGTERM, lambda s, f: seen.append(s))
    try:
        with StopGuard():
            signal.raise_signal(signal.SIGTERM)  # the caller's handler runs, no Stop
        assert seen == [signal.SIGTERM]
    finally:
        signal.signal(signal.SIGTERM, old)
