"""Safety benchmarks: the closest approach, keep-out and abort checks against the solve they follow.

Every figure is a ratio to the solve of the same plan measured in the same run.  Writes
``benchmarks/results/safety.md``.  Run: ``python benchmarks/bench_safety.py``.
"""

from __future__ import annotations

import dataclasses
import platform
import sys
from pathlib import Path

import rpoplan
from rpoplan.plans import closest_approach
from rpoplan.safety import check_keep_out, passive_safety

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import best_of, write_table  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
P = ROOT / "problems"


def _bare(sc):
    return dataclasses.replace(sc, extensions={k: v for k, v in sc.extensions.items() if k not in ("keep_out", "safety")})


def main() -> None:
    rows = []
    for name, method in (("dannemiller-numerical-example", "exact"), ("eccentric-molniya", "exact"),
                         ("dannemiller-grid", "min-fuel")):
        sc = rpoplan.load_scenario(P / f"{name}.toml")
        plan = rpoplan.solve(sc, method)
        t_solve = best_of(lambda: rpoplan.solve(sc, method), repeat=5 if method == "exact" else 2)
        t_ca = best_of(lambda: closest_approach(plan), repeat=5)
        rows.append((f"closest approach, {name} ({method}, {len(plan.closest_approach.arcs)} arcs)",
                     f"{t_ca * 1e3:.2f} ms", f"solve {t_solve * 1e3:.2f} ms", f"{t_ca / t_solve:.2f}", "—"))
    sc = rpoplan.load_scenario(P / "safety-passive-abort.toml")
    plan = rpoplan.solve(sc)
    t_solve = best_of(lambda: rpoplan.solve_exact(_bare(sc)), repeat=5)
    zones, spec = sc.extensions["keep_out"], sc.extensions["safety"]
    t_k = best_of(lambda: check_keep_out(plan, zones[0]), repeat=5)
    t_a = best_of(lambda: passive_safety(plan, spec, zones), repeat=5)
    rows.append(("keep-out check, safety-passive-abort", f"{t_k * 1e3:.2f} ms", f"exact solve {t_solve * 1e3:.2f} ms",
                 f"{t_k / t_solve:.2f}", "—"))
    rows.append(("passive safety (2 drifts of 1 rev)", f"{t_a * 1e3:.2f} ms", f"exact solve {t_solve * 1e3:.2f} ms",
                 f"{t_a / t_solve:.2f}", "—"))
    sc = rpoplan.load_scenario(P / "safety-keep-out-ellipsoid.toml")
    t_free = best_of(lambda: rpoplan.solve(_bare(sc), "min-fuel"), repeat=3)
    t_iter = best_of(lambda: rpoplan.solve(sc, "min-fuel"), repeat=3)
    rounds = rpoplan.solve(sc, "min-fuel").info.keep_out_rounds
    rows.append((f"min-fuel with the keep-out iteration ({rounds} rounds)", f"{t_iter * 1e3:.1f} ms",
                 f"without the zone {t_free * 1e3:.1f} ms", f"{t_iter / t_free:.1f}", "≈ rounds + 1"))
    write_table(ROOT / "benchmarks" / "results" / "safety.md", "Safety: cost against the solve", platform.platform(), rows)


if __name__ == "__main__":
    main()
