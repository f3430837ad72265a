"""Core benchmarks: batch targeting through gains, single-scenario latency, CLI process time.

Every figure is a ratio to a baseline measured in the same run.  Writes
``benchmarks/results/core.md``.  Run: ``python benchmarks/bench_core.py [--samples N]``.
"""

from __future__ import annotations

import argparse
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import rpoplan

ROOT = Path(__file__).resolve().parents[1]
PROBLEM = ROOT / "problems" / "dannemiller-numerical-example.toml"


def best_of(fn, repeat: int = 7) -> float:
    """Smallest wall time of ``repeat`` calls, s (the least disturbed run)."""
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=1_000_000)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "core.md"))
    args = ap.parse_args()
    rows = []

    # 1. Batch: 10⁶ initial states through precomputed gains vs a bare matmul of the same shapes.
    sc = rpoplan.load_scenario(PROBLEM)
    gains = rpoplan.precompute_gains(sc)
    rng = np.random.default_rng(0)
    X = sc.s0 + rng.normal(size=(args.samples, 6))
    out = np.empty((args.samples, gains.G.shape[0]))
    # Baseline: the faster of the two layouts of Gᵀ for one bare numpy matmul into a
    # preallocated output.  Here OpenBLAS's timing of that product is bimodal
    # (it may or may not thread it over both cores), so baseline and rpoplan are
    # measured in alternating rounds and the median ratio is reported with its range.
    # After a threaded call OpenBLAS's workers spin for a while and take the
    # cores from whatever runs next, so each block is preceded by a pause.
    GT_c = np.ascontiguousarray(gains.G.T)
    ratios, tb, tg = [], [], []
    for _ in range(7):
        time.sleep(0.2)
        b = min(best_of(lambda: np.matmul(X, gains.G.T, out=out), 5), best_of(lambda: np.matmul(X, GT_c, out=out), 5))
        time.sleep(0.2)
        g = best_of(lambda: gains.solve(X, out=out), 5)
        tb.append(b)
        tg.append(g)
        ratios.append(g / b)
    t_base, t_gain = float(np.median(tb)), float(np.median(tg))
    rows.append(
        (f"batch exact targeting, {args.samples:.0e} states (dv = G s0 + d)", f"{t_gain * 1e3:.1f} ms",
         f"bare numpy matmul (n×6)@(6×10) {t_base * 1e3:.1f} ms (range {min(tb) * 1e3:.1f}–{max(tb) * 1e3:.1f})",
         f"{np.median(ratios):.2f}× (range {min(ratios):.2f}–{max(ratios):.2f})", "≤ 1.5×")
    )

    # 2. Single scenario: load + assemble + exact solve (includes the propagation check).
    t_single = best_of(lambda: rpoplan.solve_exact(rpoplan.load_scenario(PROBLEM)), repeat=50)
    t_solve = best_of(lambda: np.linalg.solve(gains.system.B, gains.system.rhs()), repeat=50)
    rows.append(
        ("load + assemble + solve (numerical example)", f"{t_single * 1e3:.2f} ms",
         f"bare np.linalg.solve 10×10 {t_solve * 1e6:.1f} µs", f"{t_single / t_solve:.0f}×", "—")
    )

    # 3. Whole-process `rpoplan solve` vs `python -c "import numpy"`.
    def run(cmd):
        return lambda: subprocess.run(cmd, check=True, capture_output=True)

    t_np = best_of(run([sys.executable, "-c", "import numpy"]), repeat=5)
    t_cli = best_of(run([sys.executable, "-m", "rpoplan", "solve", str(PROBLEM), "--quiet"]), repeat=5)
    rows.append(
        ("`rpoplan solve` whole process (exact)", f"{t_cli * 1e3:.0f} ms",
         f"`python -c 'import numpy'` {t_np * 1e3:.0f} ms", f"{t_cli / t_np:.2f}×", "—")
    )

    lines = [
        "# Core benchmarks",
        "",
        f"Machine: {platform.machine()}, {platform.python_implementation()} {platform.python_version()},"
        f" numpy {np.__version__}. Best of repeated runs. Written by `benchmarks/bench_core.py`.",
        "",
        "| what | time | baseline (same run) | ratio | goal |",
        "| --- | --- | --- | --- | --- |",
    ]
    lines += [f"| {a} | {b} | {c} | {d} | {e} |" for a, b, c, d, e in rows]
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
