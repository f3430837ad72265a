"""Monte Carlo sweeps: dispersions, statistics vs a plain loop, reproducibility, failures, Ctrl-C, CLI."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings

import numpy as np
import pytest
from conftest import PROBLEMS, numerical_example_dict

import rpoplan
from rpoplan import ScenarioError
from rpoplan.cli import main
from rpoplan.sweep import BLOCK, Dispersion, SweepWarning, _runner, sweep

DISPERSED = str(PROBLEMS / "dannemiller-dispersed.toml")
SIGMA = [1000.0, 1000.0, 1000.0, 1.0, 1.0, 1.0]  # ft, ft/s


def _scenario(**dispersion):
    d = numerical_example_dict()
    if dispersion:
        d["dispersion"] = dispersion
    return rpoplan.Scenario.from_dict(d)


def _stats_tuple(res):
    return [(k, s.count, s.mean, s.std, s.min, s.max, s.p50, s.p95, s.p99) for k, s in res.stats.items()]


def _loop_stats(values):
    """Reference statistics of an (n, ncol) array, column by column, with plain numpy."""
    return {
        "mean": values.mean(axis=0),
        "std": values.std(axis=0, ddof=1),
        "max": values.max(axis=0),
        "min": values.min(axis=0),
        "pct": np.percentile(values, [50, 95, 99], axis=0),
    }


# --------------------------------------------------------------------------- dispersion input
def test_dispersed_problem_file_parses():
    sc = rpoplan.load_scenario(DISPERSED)
    disp = sc.extensions["dispersion"]
    assert isinstance(disp, Dispersion)
    np.testing.assert_array_equal(disp.sigma, SIGMA)
    assert disp.seed == 2011 and disp.samples == 100_000
    np.testing.assert_array_equal(disp.factor, np.diag(SIGMA))


def test_covariance_table_and_factor():
    C = np.diag(np.square(SIGMA))
    C[0, 2] = C[2, 0] = 0.5 * 1000.0 * 1000.0  # x–z correlation 0.5
    sc = _scenario(covariance=C.tolist(), seed=1)
    disp = sc.extensions["dispersion"]
    np.testing.assert_allclose(disp.factor @ disp.factor.T, C, rtol=1e-12)
    # A singular (semidefinite) covariance is accepted: perfectly correlated x and z.
    C[0, 2] = C[2, 0] = 1e6
    disp = Dispersion.from_covariance(C)
    np.testing.assert_allclose(disp.factor @ disp.factor.T, C, rtol=1e-9, atol=1e-6)


@pytest.mark.parametrize(
    "table, field, words",
    [
        ({"sigma": [1000.0, -1.0, 1000.0, 1.0, 1.0, 1.0]}, "dispersion.sigma[1]", ["sigma[1]", "negative", "≥ 0"]),
        ({"sigma": [1.0] * 5}, "dispersion.sigma", ["6 standard deviations"]),
        ({"sigma": [1e200] + [1.0] * 5}, "dispersion.sigma[0]", ["too large", "overflows"]),
        ({"sigma": SIGMA, "covariance": np.eye(6).tolist()}, "dispersion", ["exactly one"]),
        ({"seed": 3}, "dispersion", ["exactly one", "none"]),
        ({"sigma": SIGMA, "samples": 0}, "dispersion.samples", ["≥ 1", "got 0"]),
        ({"sigma": SIGMA, "samples": -5}, "dispersion.samples", ["≥ 1", "got -5"]),
        ({"sigma": SIGMA, "seed": -1}, "dispersion.seed", ["integer ≥ 0"]),
        ({"sigma": SIGMA, "sample": 10}, "dispersion.sample", ["unknown key", "did you mean 'samples'"]),
        ({"covariance": [[1.0] * 6] * 5}, "dispersion.covariance", ["6 × 6"]),
    ],
)
def test_bad_dispersion_tables(table, field, words):
    with pytest.raises(ScenarioError) as ei:
        _scenario(**table)
    assert ei.value.field == field
    for w in words:
        assert w in str(ei.value)


def test_non_symmetric_covariance_names_the_asymmetry():
    C = np.eye(6)
    C[0, 1] = 0.3
    with pytest.raises(ScenarioError, match=r"covariance must be symmetric \(max \|C − Cᵀ\| = 0\.3") as ei:
        _scenario(covariance=C.tolist())
    assert ei.value.field == "dispersion.covariance[0][1]"  # the field names the entry


def test_non_psd_covariance_names_the_smallest_eigenvalue():
    C = np.diag(np.square(SIGMA))
    C[0, 1] = C[1, 0] = 1.5e6  # correlation 1.5
    lam = np.linalg.eigvalsh(C)[0]
    assert lam < 0
    with pytest.raises(ScenarioError, match="not positive semidefinite: smallest eigenvalue") as ei:
        _scenario(covariance=C.tolist())
    assert f"{lam:.6g}" in str(ei.value)
    # A negative variance is named by its index.
    C = np.eye(6)
    C[4, 4] = -1.0
    with pytest.raises(ScenarioError, match=r"covariance\[4\]\[4\].*negative"):
        Dispersion.from_covariance(C)


def test_bad_sweep_arguments():
    sc = _scenario(sigma=SIGMA)
    with pytest.raises(ScenarioError, match="no sample count"):
        sweep(sc)
    with pytest.raises(ScenarioError, match="≥ 1, got 0"):
        sweep(sc, samples=0)
    with pytest.raises(ScenarioError, match="did you mean 'min-fuel'"):
        sweep(sc, samples=10, method="min-fuell")
    with pytest.raises(ScenarioError, match="workers must be"):
        sweep(sc, samples=10, workers=0)
    with pytest.raises(ScenarioError, match=r"no \[dispersion\] table"):
        sweep(_scenario(), samples=10)
    with pytest.raises(rpoplan.NotSquareError):
        sweep(rpoplan.load_scenario(PROBLEMS / "dannemiller-overactuated.toml"), Dispersion.from_sigma(SIGMA), samples=5)


# --------------------------------------------------------------------------- reproducibility scheme
def test_samples_follow_the_documented_seed_scheme():
    disp = Dispersion.from_sigma(SIGMA, seed=7)
    s0 = np.array([-1e6, 2000.0, 0, 0, 0, 0])
    n = BLOCK + 100
    X = disp.sample(s0, 0, n)
    # Block k is the k-th child of SeedSequence(seed), drawn whole as (BLOCK, 6).
    children = np.random.SeedSequence(7).spawn(2)
    z = np.vstack([np.random.Generator(np.random.PCG64(c)).standard_normal((BLOCK, 6)) for c in children])[:n]
    np.testing.assert_array_equal(X, s0 + z * np.array(SIGMA))
    # Any sub-range is the same rows.
    np.testing.assert_array_equal(disp.sample(s0, BLOCK - 5, BLOCK + 7), X[BLOCK - 5 : BLOCK + 7])


# --------------------------------------------------------------------------- exact sweep vs a plain loop
def test_exact_sweep_matches_a_plain_loop():
    sc = _scenario(sigma=SIGMA, seed=11, samples=300)
    res = sweep(sc)
    X = sc.extensions["dispersion"].sample(sc.s0, 0, 300)
    rows = []
    for x in X:
        plan = rpoplan.solve_exact(sc.with_initial_state(x))
        rows.append([b.magnitude for b in plan.burns] + [plan.total_dv])
    ref = _loop_stats(np.array(rows))
    assert res.n_done == 300 and res.n_failed == 0 and not res.interrupted
    assert res.burn_names == ("NC", "NH", "NSR", "TPI", "TPF")
    assert res.percentile_method == "exact"
    for j, name in enumerate([*res.burn_names, "total"]):
        s = res.stats[name]
        assert s.count == 300
        # Gains vs one LU solve per sample: agreement to rounding (Δv ~ 1–60 ft/s).
        assert s.mean == pytest.approx(ref["mean"][j], rel=1e-9, abs=1e-9)
        assert s.std == pytest.approx(ref["std"][j], rel=1e-7, abs=1e-9)
        assert s.max == pytest.approx(ref["max"][j], rel=1e-9, abs=1e-9)
        assert s.min == pytest.approx(ref["min"][j], rel=1e-9, abs=1e-9)
        for k, p in enumerate((s.p50, s.p95, s.p99)):
            assert p == pytest.approx(ref["pct"][k, j], rel=1e-9, abs=1e-9)
    # The dispersion matters: the spread of the total is far from zero.
    assert res.total.std > 1.0


def test_exact_statistics_do_not_depend_on_chunking():
    sc = _scenario(sigma=SIGMA, seed=5)
    n = 3 * BLOCK + 123
    a = sweep(sc, samples=n)
    b = sweep(sc, samples=n, chunk_size=BLOCK)
    c = sweep(sc, samples=n, chunk_size=2 * BLOCK)
    assert _stats_tuple(a) == _stats_tuple(b) == _stats_tuple(c)  # bit-identical
    d = sweep(sc, samples=n, seed=6)
    assert d.total.mean != a.total.mean


def test_exact_sweep_on_two_processes_is_identical():
    sc = _scenario(sigma=SIGMA, seed=5)
    n = 6 * BLOCK + 7  # beyond the probe (4 blocks, run in the driver)
    a = sweep(sc, samples=n)
    b = sweep(sc, samples=n, workers=2, chunk_size=BLOCK)
    assert b.backend == "processes" and b.workers == 2
    assert _stats_tuple(a) == _stats_tuple(b)


def test_histogram_percentiles_within_their_bound():
    sc = _scenario(sigma=SIGMA, seed=9)
    n = 2 * BLOCK + 500
    exact = sweep(sc, samples=n)
    sk = sweep(sc, samples=n, exact_percentile_limit=0)
    sk2 = sweep(sc, samples=n, exact_percentile_limit=0, chunk_size=BLOCK)
    assert sk.percentile_method == "histogram" and sk.values is None
    assert _stats_tuple(sk) == _stats_tuple(sk2)
    for name, s in sk.stats.items():
        e = exact.stats[name]
        # Moments and extremes come from the same block merge in both modes.
        assert (s.mean, s.std, s.min, s.max) == (e.mean, e.std, e.min, e.max)
        assert s.percentile_error > 0
        for q in ("p50", "p95", "p99"):
            assert abs(getattr(s, q) - getattr(e, q)) <= s.percentile_error
    # The bound is a bin width where samples are dense (it widens in the sparse tails of a small sweep).
    assert sk.total.percentile_error < 1e-3 * (exact.total.max - exact.total.min)


def test_exact_failures_are_reported_with_index_and_reason(monkeypatch):
    # NC.x = −ẋ0 + …: with σ(ẋ) = 1e154 ft/s, ‖Δv_NC‖² overflows where |z| > 1.34 (~18 % of samples).
    # sweep() refuses such a dispersion at the door (check_reach: 3σ beyond 0.1·ωR); the per-sample
    # failure accounting behind that door is tested with the door held open.
    monkeypatch.setattr("rpoplan.sweep._runner.check_reach", lambda disp, scenario: None)
    sc = _scenario(sigma=[0, 0, 0, 1e154, 0, 0], seed=2)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = sweep(sc, samples=200, max_failure_rate=1.0)
    said = [str(w.message) for w in caught if w.category is SweepWarning]
    assert "samples failed" in said[0] and "the statistics are of the other" in said[0]
    # The survivors reach |Δv_NC| ≈ 1e154: Σ(x − mean)² overflows, so std is undefined, not inf.
    assert said[1:] == ["std of NC overflows double precision (Δv up to 1.3e+154 ft/s) and is reported as undefined",
                        "std of total overflows double precision (Δv up to 1.3e+154 ft/s) and is reported as"
                        " undefined"]
    assert np.isnan(res.stats["NC"].std) and np.isfinite(res.stats["NH"].std)
    assert 0 < res.n_failed < 200
    assert res.stats["total"].count == 200 - res.n_failed
    f = res.failures[0]
    assert f.status == "non-finite" and "non-finite Δv magnitude" in f.reason
    X = sc.extensions["dispersion"].sample(sc.s0, 0, 200)
    gains = rpoplan.precompute_gains(sc)
    with np.errstate(over="ignore", invalid="ignore"):
        bad = ~np.isfinite(gains.total_dv(X))
    assert [g.index for g in res.failures] == list(np.nonzero(bad)[0])


# --------------------------------------------------------------------------- convex sweep
def _capped_scenario(samples=12):
    d = numerical_example_dict()
    d["burn"][0]["max_dv"] = 20.0  # NC: nominal 18.96 ft/s; dispersed samples exceed it
    d["dispersion"] = {"sigma": SIGMA, "seed": 4, "samples": samples}
    return rpoplan.Scenario.from_dict(d)


def test_convex_sweep_matches_a_loop_and_reports_infeasible_samples():
    sc = _capped_scenario()
    with pytest.warns(SweepWarning, match="6 of 12 samples failed"):
        res = sweep(sc, method="min-fuel", max_failure_rate=0.5)
    X = sc.extensions["dispersion"].sample(sc.s0, 0, 12)
    rows, failed = [], []
    for i, x in enumerate(X):
        try:
            plan = rpoplan.solve(sc.with_initial_state(x), method="min-fuel")
        except rpoplan.InfeasibleError:
            failed.append(i)
            continue
        rows.append([b.magnitude for b in plan.burns] + [plan.total_dv])
    assert failed and rows, "the test needs both feasible and infeasible samples"
    assert [f.index for f in res.failures] == failed
    assert all(f.status == "infeasible" and "max_dv" in f.reason for f in res.failures)
    ref = _loop_stats(np.array(rows))
    for j, name in enumerate([*res.burn_names, "total"]):
        s = res.stats[name]
        assert s.count == len(rows)
        # Interior-point tolerance: ~1e-8 relative on the Δv.
        assert s.mean == pytest.approx(ref["mean"][j], rel=1e-6, abs=1e-6)
        assert s.max == pytest.approx(ref["max"][j], rel=1e-6, abs=1e-6)
        assert s.p95 == pytest.approx(ref["pct"][1, j], rel=1e-6, abs=1e-6)


def test_convex_sweep_is_identical_across_chunks_and_processes():
    sc = rpoplan.load_scenario(PROBLEMS / "dannemiller-overactuated.toml")
    disp = Dispersion.from_sigma(SIGMA, seed=3)
    n = 80  # beyond the probe (64 samples, run in the driver)
    a = sweep(sc, disp, samples=n, method="min-energy")
    b = sweep(sc, disp, samples=n, method="min-energy", chunk_size=3)
    c = sweep(sc, disp, samples=n, method="min-energy", workers=2, chunk_size=4)
    assert a.n_failed == 0 and c.backend == "processes"
    assert _stats_tuple(a) == _stats_tuple(b) == _stats_tuple(c)


def test_convex_configuration_errors_are_raised_once_not_per_sample():
    sc = rpoplan.load_scenario(PROBLEMS / "dannemiller-overactuated.toml")
    disp = Dispersion.from_sigma(SIGMA)
    with pytest.raises(rpoplan.SolverNotFound, match="NOSUCH"):
        sweep(sc, disp, samples=3, method="min-fuel", solver="NOSUCH")
    with pytest.raises(rpoplan.SolverError, match="quadratic programs only"):
        sweep(sc, disp, samples=3, method="min-fuel", solver="OSQP")


# --------------------------------------------------------------------------- Ctrl-C
def test_interrupt_returns_the_statistics_of_the_samples_done():
    sc = _scenario(sigma=SIGMA, seed=8)
    calls = []

    def stop_after_two(done, total):
        calls.append(done)
        if len(calls) == 2:
            raise KeyboardInterrupt

    res = sweep(sc, samples=5 * BLOCK, chunk_size=BLOCK, progress=stop_after_two)
    assert res.interrupted and res.n_done == 2 * BLOCK and res.n_requested == 5 * BLOCK
    assert calls == [BLOCK, 2 * BLOCK]
    # The partial result is exactly the sweep of the first n_done samples.
    full = sweep(sc, samples=2 * BLOCK)
    assert _stats_tuple(res) == _stats_tuple(full)


def test_interrupt_stops_worker_processes(tmp_path):
    sc = _scenario(sigma=SIGMA, seed=8)

    def stop(done, total):
        if done > 4 * BLOCK:  # the probe (4 blocks) runs in the driver; stop once a worker delivered a chunk
            raise KeyboardInterrupt

    res = sweep(sc, samples=8 * BLOCK, chunk_size=BLOCK, workers=2, progress=stop, save=tmp_path / "s.npz")
    assert res.interrupted and res.n_done == 5 * BLOCK and res.backend == "processes"
    assert res.stop_reason == "SIGINT" and res.saved == str(tmp_path / "s.partial.npz")
    assert not (tmp_path / "s.npz").exists()
    with np.load(tmp_path / "s.partial.npz") as f:
        assert f["total_dv"].shape == (5 * BLOCK,) and not bool(f["complete"])
        assert int(f["n_requested"]) == 8 * BLOCK and str(f["stop_reason"]) == "SIGINT"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.partial.npz"]  # no temporary files left


def test_cli_interrupt_prints_partial_statistics_and_exits_130(monkeypatch, capsys):
    class Stop:
        def update(self, done):
            raise KeyboardInterrupt

        def close(self):
            pass

    monkeypatch.setattr(_runner, "make_progress", lambda *a, **k: Stop())
    rc = main(["sweep", DISPERSED, "--samples", str(3 * BLOCK), "--chunk-size", str(BLOCK)])
    cap = capsys.readouterr()
    assert rc == 130
    assert f"stopped (SIGINT): statistics of the first {BLOCK} of {3 * BLOCK} samples" in cap.out
    assert "total" in cap.out and f"stopped by SIGINT after {BLOCK} of {3 * BLOCK} samples" in cap.err


# --------------------------------------------------------------------------- output
def test_save_npz_holds_every_sample(tmp_path):
    sc = _scenario(sigma=SIGMA, seed=12)
    path = tmp_path / "samples.npz"
    res = sweep(sc, samples=1000, save=path)
    assert res.saved == str(path)
    with np.load(path) as f:
        assert f["s0"].shape == (1000, 6) and f["dv"].shape == (1000, 10) and f["burn_dv"].shape == (1000, 5)
        np.testing.assert_array_equal(f["index"], np.arange(1000))
        np.testing.assert_array_equal(f["s0"], sc.extensions["dispersion"].sample(sc.s0, 0, 1000))
        assert list(f["burn_names"]) == list(res.burn_names)
        assert int(f["seed"]) == 12 and str(f["length_unit"]) == "ft"
        assert f["ok"].all()
        assert f["total_dv"].max() == res.total.max
        assert f["total_dv"].mean() == pytest.approx(res.total.mean, rel=1e-12)
        # Each row is the exact solve of its own initial state.
        plan = rpoplan.solve_exact(sc.with_initial_state(f["s0"][17]))
        np.testing.assert_allclose(f["dv"][17], plan.components, rtol=1e-9, atol=1e-9)


def test_parquet_needs_pyarrow(tmp_path):
    sc = _scenario(sigma=SIGMA)
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        with pytest.raises(rpoplan.RpoplanError, match="pip install pyarrow"):
            sweep(sc, samples=10, save=tmp_path / "s.parquet")
        return
    import pyarrow.parquet as pq

    sweep(sc, samples=10, save=tmp_path / "s.parquet")
    t = pq.read_table(tmp_path / "s.parquet")
    assert t.num_rows == 10 and "total_dv" in t.column_names and "NC.x" in t.column_names


def test_unknown_save_suffix(tmp_path):
    with pytest.raises(rpoplan.RpoplanError, match=r"use a file name ending in \.npz, \.parquet"):
        sweep(_scenario(sigma=SIGMA), samples=10, save=tmp_path / "s.csv")


def test_to_dict_is_json(tmp_path):
    res = sweep(_scenario(sigma=SIGMA, seed=1), samples=100)
    d = json.loads(json.dumps(res.to_dict(), allow_nan=False))
    assert d["done"] == 100 and d["seed"] == 1 and d["length_unit"] == "ft"
    assert set(d["total"]) >= {"mean", "std", "p50", "p95", "p99", "max"}
    assert list(d["burns"]) == ["NC", "NH", "NSR", "TPI", "TPF"]


def test_plot_writes_histograms(tmp_path):
    res = sweep(_scenario(sigma=SIGMA, seed=1), samples=500)
    res.plot(tmp_path / "h.png")
    assert (tmp_path / "h.png").stat().st_size > 10_000
    sk = sweep(_scenario(sigma=SIGMA, seed=1), samples=500, exact_percentile_limit=0)
    sk.plot(tmp_path / "s.png")
    assert (tmp_path / "s.png").exists()


# --------------------------------------------------------------------------- CLI
def test_cli_table_and_overrides(capsys, tmp_path):
    assert main(["sweep", DISPERSED, "--samples", "2000", "--seed", "3", "--plot", str(tmp_path / "p.png")]) == 0
    out = capsys.readouterr().out
    assert "total" in out and "p99" in out and "[ft/s]" in out and "2000 of 2000 done, 0 failed" in out
    assert (tmp_path / "p.png").exists()
    ref = sweep(DISPERSED, samples=2000, seed=3)
    assert f"{ref.total.mean:10.4f}" in out


def test_cli_json_with_sigma_flag(capsys):
    numex = str(PROBLEMS / "dannemiller-numerical-example.toml")
    assert main(["sweep", numex, "--samples", "500", "--sigma", *map(str, SIGMA), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["samples"] == 500 and d["dispersion"]["sigma"] == SIGMA and d["seed"] == 0


def test_cli_errors_are_one_line(capsys, tmp_path):
    assert main(["sweep", DISPERSED, "--samples", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "samples" in err[0] and "≥ 1" in err[0]
    assert main(["sweep", DISPERSED, "--sigma", "1", "-1", "1", "1", "1", "1"]) == 2
    assert "--sigma[1]" in capsys.readouterr().err
    cov = tmp_path / "c.txt"
    C = np.eye(6)
    C[2, 3] = 0.5
    np.savetxt(cov, C)
    assert main(["sweep", DISPERSED, "--covariance", str(cov), "-n", "10"]) == 2
    assert "covariance must be symmetric" in capsys.readouterr().err


def test_sweep_cli_imports_no_cvxpy_or_dask():
    code = (
        "import sys; from rpoplan.cli import main; "
        f"rc = main(['sweep', {DISPERSED!r}, '-n', '1000', '--quiet', '--json']); "
        "bad = [m for m in ('cvxpy', 'distributed', 'dask', 'matplotlib') if m in sys.modules]; "
        "print(rc, bad, file=sys.stderr)"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stderr.strip().endswith("0 []"), r.stderr
