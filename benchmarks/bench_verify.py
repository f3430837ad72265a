"""Benchmarks of the nonlinear verification layer; writes benchmarks/results/verify.md.

Run:  python benchmarks/bench_verify.py
"""

from __future__ import annotations

import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import scipy

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from rpoplan import load_scenario, solve_exact  # noqa: E402
from rpoplan.verify import TruthModel, iterate, verify  # noqa: E402

NUMEX = ROOT / "problems" / "dannemiller-numerical-example.toml"


def _time(fn, repeat: int) -> tuple[float, float, object]:
    ts, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return min(ts), statistics.median(ts), out


def main() -> int:
    sc = load_scenario(NUMEX)
    plan = solve_exact(sc)
    tm = TruthModel.from_scenario(sc)
    rows = []

    best, med, res = _time(lambda: verify(plan, truth=tm), 20)
    rows.append(("truth-model propagation of the numerical example (verify)", best, med,
                 f"{res.info['n_rhs']} RHS evaluations, 5 burns, 20 310 s"))
    for jac, rep in (("cw", 10), ("fd", 3)):
        best, med, it = _time(lambda: iterate(plan, truth=tm, jacobian=jac), rep)
        rows.append((f"iterative targeting, {jac} Jacobian", best, med,
                     f"{it.iterations} corrections, {it.info['propagations']} propagations,"
                     f" final max |r|/tol {it.scaled_history[-1]:.3g}"))
    sim_rows = []
    try:
        from rpoplan.verify import simulate_glideslope  # noqa: F401
        from rpoplan.verify._glideslope_sim import _bench_scenarios
    except ImportError:
        sim_rows.append("closed-loop glideslope simulation: not available in this build")
    else:
        for name, scen, law in _bench_scenarios():
            best, med, r = _time(lambda: simulate_glideslope(scen, law=law, interval=1.0), 1)
            sim_rows.append(f"| {name}, {law} | {best:.2f} | {len(r.times) - 1} calls | Δv {r.total_dv:.4f} m/s |")

    lines = [
        "# Verification benchmarks",
        "",
        f"Python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__},"
        f" {platform.machine()}, {platform.system()}.  Times are wall-clock seconds (best and median of repeats).",
        "Truth model: DOP853, rtol 1e-13, atol 1e-10 m / 1e-13 m/s.",
        "",
        "| case | best [s] | median [s] | notes |",
        "|---|---:|---:|---|",
    ]
    for name, best, med, note in rows:
        lines.append(f"| {name} | {best:.4f} | {med:.4f} | {note} |")
    lines += ["", "## Closed-loop glideslope (3000 s at 1 Hz)", ""]
    if sim_rows and sim_rows[0].startswith("|"):
        lines += ["| case | time [s] | guidance calls | result |", "|---|---:|---:|---|"]
    lines += sim_rows
    out = ROOT / "benchmarks" / "results" / "verify.md"
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
