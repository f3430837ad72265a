"""Core benchmarks: batch targeting through gains, single-scenario latency, CLI process time.

Every figure is a ratio to a baseline measured in the same run.  Writes
``benchmarks/results/core.md``.  Run: ``python benchmarks/bench_core.py [--samples N]``.
"""

from __future__ import annotations

import argparse
import platform
import sys
from pathlib import Path

import numpy as np

import rpoplan

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import batch_vs_matmul, best_of, process_time, write_table  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PROBLEM = ROOT / "problems" / "dannemiller-numerical-example.toml"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=1_000_000)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "core.md"))
    args = ap.parse_args()
    rows = []

    # 1. Batch: 10⁶ initial states through precomputed gains vs a bare matmul of the same shapes.
    sc = rpoplan.load_scenario(PROBLEM)
    gains = rpoplan.precompute_gains(sc)
    rows.append(batch_vs_matmul(gains, args.samples, f"batch exact targeting, {args.samples:.0e} states (dv = G s0 + d)"))

    # 2. Single scenario: load + assemble + exact solve (includes the propagation check).
    t_single = best_of(lambda: rpoplan.solve_exact(rpoplan.load_scenario(PROBLEM)), repeat=50)
    t_solve = best_of(lambda: np.linalg.solve(gains.system.B, gains.system.rhs()), repeat=50)
    rows.append(
        ("load + assemble + solve (numerical example)", f"{t_single * 1e3:.2f} ms",
         f"bare np.linalg.solve 10×10 {t_solve * 1e6:.1f} µs", f"{t_single / t_solve:.0f}×", "—")
    )

    # 3. Whole-process `rpoplan solve` vs `python -c "import numpy"`.
    t_np = process_time("-c", "import numpy")
    t_cli = process_time("-m", "rpoplan", "solve", str(PROBLEM), "--quiet")
    rows.append(
        ("`rpoplan solve` whole process (exact)", f"{t_cli * 1e3:.0f} ms",
         f"`python -c 'import numpy'` {t_np * 1e3:.0f} ms", f"{t_cli / t_np:.2f}×", "—")
    )

    machine = (f"Machine: {platform.machine()}, {platform.python_implementation()} {platform.python_version()},"
               f" numpy {np.__version__}. Best of repeated runs. Written by `benchmarks/bench_core.py`.")
    write_table(args.out, "Core benchmarks", machine, rows)


if __name__ == "__main__":
    main()
