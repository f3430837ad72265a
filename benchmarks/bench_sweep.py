"""Sweep benchmarks: every figure as a ratio to its limit or peer, measured in one run.

* exact batch targeting (``ExactGains.solve``) vs a bare numpy matmul of the
  same shapes (goal ≤ 1.5×), in alternating rounds (OpenBLAS's timing of the
  bare (n×6)@(6×10) product is bimodal here: it sometimes threads it over both
  cores), median and range;
* exact sweep throughput (samples/s), exact percentiles and histogram sketch,
  including a 10⁸-sample sweep; the same sweep saving every sample to .npz;
* convex re-solve as the sweep does it (``ConvexModel.resolve``: the direct
  Clarabel path without a grid; the cold full DPP path for comparison) vs a
  fresh cvxpy build-and-solve (goal ≥ 10× faster) and vs a direct Clarabel
  call on the same conic data (goal ≤ 2×), with Clarabel's defaults and with
  the re-solve's own settings; cvxpy's bare ``problem.solve`` for reference.
  Blocks of back-to-back calls, as a sweep makes them, alternate round by
  round;
* local sweep throughput vs worker processes (1, 2), exact and convex;
* Dask LocalCluster (2 single-threaded worker processes) vs 2 local processes
  on the same sweeps (results checked identical);
* ``rpoplan solve`` and ``rpoplan sweep`` whole-process time vs
  ``python -c "import numpy"``;
* the same sweeps with and without ``closest_approach=True`` (exact, guided,
  convex), in alternating rounds, the best of each (the machine is shared: the
  least-disturbed round).

The machine is shared with other jobs: rounds alternate and medians are
reported.  Writes ``benchmarks/results/sweep.md``.  Run::

    python benchmarks/bench_sweep.py [--big 100000000] [--convex-samples 3000] [--save-samples 10000000]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import rpoplan

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import batch_vs_matmul, clarabel_args, process_time, write_table  # noqa: E402
from rpoplan.sweep import BLOCK, Dispersion, sweep

ROOT = Path(__file__).resolve().parents[1]
DISPERSED = ROOT / "problems" / "dannemiller-dispersed.toml"
OVERACT = ROOT / "problems" / "dannemiller-overactuated.toml"
SIGMA = [1000.0, 1000.0, 1000.0, 1.0, 1.0, 1.0]


def key(res):
    return [(k, s.mean, s.std, s.p50, s.p95, s.p99, s.max) for k, s in res.stats.items()]


def bench_matmul(rows, n: int) -> None:
    gains = rpoplan.precompute_gains(rpoplan.load_scenario(DISPERSED))
    rows.append(batch_vs_matmul(gains, n, f"exact batch targeting `ExactGains.solve`, {n:.0e} states"))


def bench_exact_sweep(rows, big: int) -> dict:
    sc = rpoplan.load_scenario(DISPERSED)
    out = {}
    for n, lim in ((10**6, None), (10**7, None), (10**7, 0), (big, None)):
        kw = {} if lim is None else {"exact_percentile_limit": lim}
        sweep(sc, samples=10**5, **kw)  # warm-up
        t = time.perf_counter()
        r = sweep(sc, samples=n, **kw)
        dt = time.perf_counter() - t
        label = "exact percentiles" if r.percentile_method == "exact" else "histogram sketch"
        out[(n, label)] = n / dt
        rows.append((f"exact sweep, {n:.0e} samples, 1 process, {label}", f"{dt:.2f} s",
                     f"{n / dt:.3g} samples/s" + (f"; p99 error bound {r.total.percentile_error:.1e} ft/s"
                                                 if r.percentile_method == "histogram" else ""),
                     f"{dt / n * 1e9:.0f} ns/sample", "—"))
    return out


def bench_save(rows, n: int) -> None:
    """Exact sweep writing every sample to .npz, against the same sweep without saving (same run)."""
    import tempfile

    if n <= 0:
        return
    sc = rpoplan.load_scenario(DISPERSED)
    with tempfile.TemporaryDirectory(dir=str(ROOT / "benchmarks")) as d:
        path = Path(d) / "samples.npz"
        sweep(sc, samples=10**5, save=path)  # warm-up
        t = time.perf_counter()
        sweep(sc, samples=n)
        t_plain = time.perf_counter() - t
        t = time.perf_counter()
        sweep(sc, samples=n, save=path)
        t_save = time.perf_counter() - t
        size = path.stat().st_size
    rows.append((f"exact sweep, {n:.0e} samples, `save=` .npz ({size / 1e9:.2f} GB)", f"{t_save:.2f} s",
                 f"the same sweep without saving {t_plain:.2f} s; {size / t_save / 1e6:.0f} MB/s written",
                 f"{t_save / t_plain:.1f}×", "—"))


def bench_convex_resolve(rows, rounds: int = 21, block: int = 10) -> None:
    """Convex re-solve vs a fresh build-and-solve and vs direct Clarabel calls.

    A sweep re-solves back to back, so each round times blocks of ``block``
    consecutive calls, each with its own dispersed s0, per contender (the
    re-solve, the cold full DPP path, cvxpy's bare ``problem.solve``, and
    direct Clarabel calls on conic data prepared before the block), and one
    fresh ``solve_convex``; blocks alternate round by round and the medians
    of the per-call times over the rounds are reported.  Direct Clarabel is
    timed twice: with Clarabel's defaults, and with the settings the re-solve
    itself uses (:data:`rpoplan.convex._settings.RESOLVE_SETTINGS`).
    """
    import clarabel
    import cvxpy as cp

    from rpoplan.convex import build_model, solve_convex
    from rpoplan.convex._settings import RESOLVE_SETTINGS

    sc = rpoplan.load_scenario(OVERACT)
    disp = Dispersion.from_sigma(SIGMA, seed=5)
    X = disp.sample(sc.s0, 0, (rounds + 1) * block)
    model = build_model(sc, "min-fuel")
    model.solve()
    bare = build_model(sc, "min-fuel")
    bare.solve()
    # As swept (rpoplan.sweep._convex_sweep): no grid, so the direct Clarabel path;
    # and the cold full DPP path that sweeps on a grid take.
    opts = {"strategy": "active-set"}
    full_opts = {"solver_options": {"warm_start": False}, "strategy": "full"}
    default = clarabel.DefaultSettings()
    default.verbose = False
    same = clarabel.DefaultSettings()
    same.verbose = False
    for k, v in RESOLVE_SETTINGS.items():
        setattr(same, k, v)

    def per_call(fn, xs):
        t0 = time.perf_counter()
        for x in xs:
            fn(x)
        return (time.perf_counter() - t0) / len(xs)

    def bare_solve(x):
        bare.s0.value = x
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            bare.problem.solve(solver=cp.CLARABEL, warm_start=False)

    def direct(settings):
        def run(args):
            res = clarabel.DefaultSolver(*args, settings).solve()
            assert str(res.status) == "Solved"
        return run

    t = {k: [] for k in ("fresh", "cold", "resolve", "full", "bare", "direct", "direct_same")}
    for i in range(rounds + 1):
        xs = X[i * block:(i + 1) * block]
        t0 = time.perf_counter()
        fresh = solve_convex(sc.with_initial_state(xs[0]), "min-fuel")
        t["fresh"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()  # one re-solve straight after other work (cold caches)
        model.resolve(s0=xs[-1], **opts)
        t["cold"].append(time.perf_counter() - t0)
        t["resolve"].append(per_call(lambda x: model.resolve(s0=x, **opts), xs))
        again = model.resolve(s0=xs[0], **opts)
        assert again.info["resolve"]["strategy"] == "direct"
        assert abs(again.objective - fresh.objective) <= 1e-6 * fresh.objective
        t["full"].append(per_call(lambda x: model.resolve(s0=x, **full_opts), xs))
        t["bare"].append(per_call(bare_solve, xs))
        data = [clarabel_args(bare, x) for x in xs]
        t["direct"].append(per_call(direct(default), data))
        t["direct_same"].append(per_call(direct(same), data))
        if i == 0:  # warm-up round
            for v in t.values():
                v.clear()
    med = {k: statistics.median(v) for k, v in t.items()}
    same_txt = ", ".join(f"{k}={v}" for k, v in RESOLVE_SETTINGS.items())
    rows.append(("convex re-solve as swept (`resolve`, direct Clarabel path), over-actuated min-fuel",
                 f"{med['resolve'] * 1e3:.3f} ms", f"fresh build-and-solve `solve_convex` {med['fresh'] * 1e3:.2f} ms",
                 f"{med['fresh'] / med['resolve']:.1f}× faster", "≥ 10× faster"))
    rows.append(("convex re-solve as swept (same)", f"{med['resolve'] * 1e3:.3f} ms",
                 f"direct `clarabel.DefaultSolver(...).solve()` on the same conic data, Clarabel defaults "
                 f"{med['direct'] * 1e3:.3f} ms",
                 f"{med['resolve'] / med['direct']:.2f}×", "≤ 2×"))
    rows.append(("convex re-solve as swept (same)", f"{med['resolve'] * 1e3:.3f} ms",
                 f"the same direct call with the re-solve's own settings ({same_txt}) {med['direct_same'] * 1e3:.3f} ms",
                 f"{med['resolve'] / med['direct_same']:.2f}×", "≤ 2×"))
    rows.append(("convex re-solve, single call straight after a fresh solve (cold caches)", f"{med['cold'] * 1e3:.3f} ms",
                 f"fresh build-and-solve {med['fresh'] * 1e3:.2f} ms; direct Clarabel (defaults, back to back) "
                 f"{med['direct'] * 1e3:.3f} ms",
                 f"{med['fresh'] / med['cold']:.1f}× faster; {med['cold'] / med['direct']:.2f}× direct", "—"))
    rows.append(("convex re-solve, cold full DPP path (sweeps on a burn-time grid)", f"{med['full'] * 1e3:.2f} ms",
                 f"fresh build-and-solve {med['fresh'] * 1e3:.2f} ms; direct Clarabel {med['direct'] * 1e3:.3f} ms",
                 f"{med['fresh'] / med['full']:.1f}× faster; {med['full'] / med['direct']:.1f}× direct", "—"))
    rows.append(("cvxpy bare `problem.solve` with the new s0 (no rpoplan checks)", f"{med['bare'] * 1e3:.2f} ms",
                 f"direct Clarabel {med['direct'] * 1e3:.3f} ms", f"{med['bare'] / med['direct']:.1f}×", "—"))


def bench_workers(rows, n_exact: int, n_convex: int) -> dict:
    sc = rpoplan.load_scenario(DISPERSED)
    sco = rpoplan.load_scenario(OVERACT)
    disp = Dispersion.from_sigma(SIGMA, seed=5)
    res = {}
    for label, run in (
        ("exact", lambda **kw: sweep(sc, samples=n_exact, **kw)),
        ("convex min-fuel", lambda **kw: sweep(sco, disp, samples=n_convex, method="min-fuel", **kw)),
    ):
        n = n_exact if label == "exact" else n_convex
        r1 = run()
        t1 = r1.elapsed
        r2 = run(workers=2)
        t2 = r2.elapsed
        assert key(r1) == key(r2)
        res[label] = (r1, r2)
        # The pool's fixed cost (spawn, imports, model build): a sweep just past the first chunks,
        # which the driver runs itself (4 blocks or 64 convex samples), with one chunk for each
        # of the 2 processes.
        sc_small = sc if label == "exact" else sco
        kw = {} if label == "exact" else {"method": "min-fuel"}
        small, chunk = (6 * BLOCK, BLOCK) if label == "exact" else (68, 2)
        t0 = sweep(sc_small, disp, samples=small, workers=2, chunk_size=chunk, **kw).elapsed
        rows.append((f"{label} sweep, {n:.0e} samples: 1 → 2 local processes", f"{t1:.2f} s → {t2:.2f} s",
                     (f"{n / t1:.3g} → {n / t2:.3g} samples/s; the 2-process time includes {t0:.2f} s of pool"
                      f" start (→ {n / max(t2 - t0, 1e-9):.3g} samples/s after it)"),
                     f"{t1 / t2:.2f}× ({t1 / max(t2 - t0, 1e-9):.2f}× after start)", "≤ 2× (2 cores)"))
    return res


def bench_dask(rows, n_exact: int, n_convex: int, local) -> None:
    import distributed

    sc = rpoplan.load_scenario(DISPERSED)
    sco = rpoplan.load_scenario(OVERACT)
    disp = Dispersion.from_sigma(SIGMA, seed=5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t0 = time.perf_counter()
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
        client = distributed.Client(cluster)
        t_start = time.perf_counter() - t0
        try:
            for label, run, n in (
                ("exact", lambda **kw: sweep(sc, samples=n_exact, **kw), n_exact),
                ("convex min-fuel", lambda **kw: sweep(sco, disp, samples=n_convex, method="min-fuel", **kw), n_convex),
            ):
                run(dask=client)  # warm the workers (imports, model build)
                r = run(dask=client)
                ref = local[label][1]
                assert key(r) == key(ref), "dask and local results differ"
                rows.append((f"{label} sweep, {n:.0e} samples: Dask LocalCluster (2 worker processes, warm)",
                             f"{r.elapsed:.2f} s", f"2 local processes {ref.elapsed:.2f} s (cold pool); identical statistics",
                             f"{r.elapsed / ref.elapsed:.2f}×", "—"))
        finally:
            client.close()
            cluster.close()
    rows.append(("Dask LocalCluster start (2 worker processes)", f"{t_start:.2f} s", "—", "—", "—"))


def bench_cli(rows) -> None:
    t_np = process_time("-c", "import numpy")
    t_solve = process_time("-m", "rpoplan", "solve", str(DISPERSED), "--quiet")
    t_sweep = process_time("-m", "rpoplan", "sweep", str(DISPERSED), "--quiet")
    rows.append(("`rpoplan solve` whole process (exact)", f"{t_solve * 1e3:.0f} ms",
                 f"`python -c 'import numpy'` {t_np * 1e3:.0f} ms", f"{t_solve / t_np:.2f}×", "—"))
    rows.append(("`rpoplan sweep` whole process (exact, 10⁵ samples)", f"{t_sweep * 1e3:.0f} ms",
                 f"`python -c 'import numpy'` {t_np * 1e3:.0f} ms", f"{t_sweep / t_np:.2f}×", "—"))


def bench_approach(rows, n_exact: int = 100_000, n_convex: int = 300, rounds: int = 3) -> None:
    """Each sample's closest approach (``closest_approach=True``) against the same sweep without it."""
    passive = rpoplan.load_scenario(ROOT / "problems" / "safety-passive-abort.toml")
    cases = [
        ("exact, numerical example (4 arcs, docks at the target)", rpoplan.load_scenario(DISPERSED), None, n_exact,
         "exact"),
        ("exact, V-bar approach (1 arc, passes 300 m from the target)", passive,
         Dispersion.from_sigma([20.0, 20.0, 20.0, 0.02, 0.02, 0.02]), n_exact, "exact"),
        ("guided, numerical example with navigation and execution errors (4 arcs)",
         rpoplan.load_scenario(ROOT / "problems" / "dannemiller-lincov.toml"), None, n_exact, "exact"),
        ("convex min-fuel, over-actuated numerical example (4 arcs)", rpoplan.load_scenario(OVERACT),
         Dispersion.from_sigma(SIGMA, seed=1), n_convex, "min-fuel"),
    ]
    for label, sc, disp, n, method in cases:
        times = {False: [], True: []}
        sweep(sc, disp, samples=min(n, 2 * BLOCK), method=method, closest_approach=True)  # warm-up
        for _ in range(rounds):
            for ca in (False, True):
                t = time.perf_counter()
                sweep(sc, disp, samples=n, method=method, closest_approach=ca)
                times[ca].append(time.perf_counter() - t)
        t0, t1 = min(times[False]), min(times[True])
        more = (t1 - t0) / n * 1e6
        rows.append((f"sweep with `closest_approach=True`, {label}, {n:.0e} samples", f"{t1:.3g} s",
                     f"without it {t0:.3g} s; {n / t1:.3g} samples/s with it; {more:.3g} µs per sample more",
                     f"{t1 / t0:.1f}×", "—"))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--matmul-samples", type=int, default=1_000_000)
    ap.add_argument("--big", type=int, default=100_000_000, help="samples of the large exact sweep")
    ap.add_argument("--exact-samples", type=int, default=20_000_000, help="exact sweep for the worker/Dask rows")
    ap.add_argument("--convex-samples", type=int, default=3000)
    ap.add_argument("--save-samples", type=int, default=10_000_000, help="exact sweep saved to .npz (0: skip)")
    ap.add_argument("--skip-dask", action="store_true")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "sweep.md"))
    args = ap.parse_args()
    rows: list[tuple] = []
    # The whole-process timings first: after the 1.85 GB save and the Dask cluster, the host is still
    # writing back and tearing down, which showed as 1.2× slower processes.
    cli_rows: list[tuple] = []
    bench_cli(cli_rows)
    bench_matmul(rows, args.matmul_samples)
    bench_exact_sweep(rows, args.big)
    bench_save(rows, args.save_samples)
    bench_convex_resolve(rows)
    local = bench_workers(rows, args.exact_samples, args.convex_samples)
    if not args.skip_dask:
        bench_dask(rows, args.exact_samples, args.convex_samples, local)
    rows += cli_rows
    bench_approach(rows)

    import cvxpy

    machine = (f"Machine: {platform.machine()}, {os.cpu_count()} CPUs, {platform.python_implementation()}"
               f" {platform.python_version()}, numpy {np.__version__}, cvxpy {cvxpy.__version__}."
               " Shared with other jobs while measured: medians of alternating rounds where noted, else single runs."
               " Written by `benchmarks/bench_sweep.py`.")
    write_table(args.out, "Sweep benchmarks", machine, rows, head="baseline / peer (same run)")

if __name__ == "__main__":
    main()
