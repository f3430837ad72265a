"""Benchmark of the convex targeting formulation (rpoplan.convex) on burn-time grids.

For grids of 50, 200, 1000 and 5000 burn times (problems/dannemiller-grid.toml
with its ``count`` replaced) it measures, each size in a fresh subprocess so
peak memory is per size:

* build: ``build_model`` (assembly + cvxpy problem), and the first solve
  (DPP compilation + Clarabel), i.e. a fresh build-and-solve;
* re-solve with a new initial state (``s0`` Parameter only): cvxpy's
  ``problem.solve`` and the full ``model.resolve`` (which also verifies the
  plan by propagation, :func:`rpoplan._plan.make_plan`);
* a direct Clarabel call on the same conic data
  (``problem.get_problem_data(cp.CLARABEL)`` then ``clarabel.DefaultSolver``);
* the DPP parameter tensor's size and the peak memory (``ru_maxrss`` of the
  subprocess, and the tracemalloc peak of Python allocations during one
  build-and-solve).

Usage::

    python benchmarks/bench_convex.py            # writes benchmarks/results/convex.md
    python benchmarks/bench_convex.py 50 200     # other sizes
"""

from __future__ import annotations

import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
GRID = ROOT / "problems" / "dannemiller-grid.toml"
SIZES = (50, 200, 1000, 5000)
REPEAT = 7


def _median_time(fn, repeat=REPEAT):
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def measure(count: int) -> dict:
    """One grid size (run inside its own subprocess)."""
    import dataclasses
    import tracemalloc
    import warnings

    import clarabel
    import cvxpy as cp
    import numpy as np
    from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import dims_to_solver_cones

    import rpoplan
    from rpoplan.convex import build_model

    rss_imports = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    sc0 = rpoplan.load_scenario(GRID)
    sc = dataclasses.replace(sc0, extensions={**sc0.extensions, "grid": dataclasses.replace(sc0.extensions["grid"], count=count)})

    t = time.perf_counter()
    model = build_model(sc, "min-fuel")
    t_build = time.perf_counter() - t
    t = time.perf_counter()
    plan = model.solve()
    t_first = time.perf_counter() - t
    solver_first = plan.info["solve_time"]
    m = model.system.shape[1]

    rng = np.random.default_rng(1)
    s_base = np.array(sc.s0)
    states = [s_base + rng.normal(scale=[20_000, 500, 3000, 1, 0.2, 0.5]) for _ in range(REPEAT)]
    it = iter(states * 3)

    def cvx_resolve():
        model.s0.value = next(it)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model.problem.solve(solver=cp.CLARABEL)
        assert model.problem.status == cp.OPTIMAL

    t_resolve_cvx = _median_time(cvx_resolve)
    solver_resolve = model.problem.solver_stats.solve_time
    t_resolve_plan = _median_time(lambda: model.resolve(s0=next(it)))

    # Same conic data straight into Clarabel.
    model.s0.value = states[0]
    data, _, _ = model.conic_data(cp.CLARABEL)
    P = data.get("P")
    import scipy.sparse as sps

    nvar = data["c"].size
    P = sps.csc_matrix((nvar, nvar)) if P is None else sps.triu(P).tocsc()
    cones = dims_to_solver_cones(data["dims"])
    settings = clarabel.DefaultSettings()
    settings.verbose = False

    def direct():
        s = clarabel.DefaultSolver(P, data["c"], data["A"], data["b"], cones, settings)
        r = s.solve()
        assert str(r.status) == "Solved", r.status

    t_direct = _median_time(direct)

    def fresh():
        mm = build_model(sc, "min-fuel")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            mm.problem.solve(solver=cp.CLARABEL)

    t_fresh = _median_time(fresh, repeat=3)
    t_fresh_plan = _median_time(lambda: rpoplan.convex.solve_convex(sc, "min-fuel"), repeat=3)

    pp = model.problem._cache.param_prog
    tensor_shape = list(pp.A.shape)
    tensor_nnz = int(pp.A.nnz)
    rss_peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0

    tracemalloc.start()
    mm = build_model(sc, "min-fuel")
    mm.solve()
    _, tm_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()

    return {
        "count": count,
        "components": m,
        "objective": plan.objective,
        "n_active": plan.info["n_active"],
        "primer_max": plan.info.get("primer_max"),
        "lawden_ok": plan.info.get("lawden_ok"),
        "build_s": t_build,
        "first_solve_s": t_first,
        "solver_first_s": solver_first,
        "fresh_s": t_fresh,
        "fresh_plan_s": t_fresh_plan,
        "resolve_cvx_s": t_resolve_cvx,
        "resolve_plan_s": t_resolve_plan,
        "solver_resolve_s": solver_resolve,
        "direct_clarabel_s": t_direct,
        "tensor_shape": tensor_shape,
        "tensor_nnz": tensor_nnz,
        "rss_imports_mb": rss_imports,
        "rss_peak_mb": rss_peak,
        "tracemalloc_peak_mb": tm_peak / 2**20,
    }


def _table(rows) -> str:
    out = [
        "| grid N | components | objective [ft/s] | active burns | primer max | Lawden | build [s] | first solve [s] "
        "| Clarabel time in first solve [s] | fresh build+solve [s] | re-solve (cvxpy) [s] | re-solve → Plan [s] "
        "| direct Clarabel [s] | fresh / re-solve | re-solve / direct | param tensor (shape, nnz) | peak RSS [MB] "
        "| tracemalloc peak [MB] |",
        "|" + "---|" * 18,
    ]
    for r in rows:
        out.append(
            f"| {r['count']} | {r['components']} | {r['objective']:.4f} | {r['n_active']} | {r['primer_max']:.6f} "
            f"| {r['lawden_ok']} | {r['build_s']:.3f} | {r['first_solve_s']:.3f} | {r['solver_first_s']:.4f} "
            f"| {r['fresh_s']:.3f} | {r['resolve_cvx_s']:.4f} | {r['resolve_plan_s']:.4f} | {r['direct_clarabel_s']:.4f} "
            f"| {r['fresh_s'] / r['resolve_cvx_s']:.1f}× | {r['resolve_cvx_s'] / r['direct_clarabel_s']:.2f}× "
            f"| {tuple(r['tensor_shape'])}, {r['tensor_nnz']} | {r['rss_peak_mb']:.0f} (imports {r['rss_imports_mb']:.0f}) "
            f"| {r['tracemalloc_peak_mb']:.1f} |"
        )
    return "\n".join(out)


def main(argv) -> int:
    if argv and argv[0] == "--one":
        print(json.dumps(measure(int(argv[1]))))
        return 0
    sizes = [int(a) for a in argv] or list(SIZES)
    rows = []
    for n in sizes:
        out = subprocess.run([sys.executable, __file__, "--one", str(n)], capture_output=True, text=True, check=True)
        rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
        print(f"N={n}: done", file=sys.stderr)
    import cvxpy
    import clarabel

    text = f"""# Convex targeting benchmark (rpoplan.convex)

Generated by `python benchmarks/bench_convex.py` on {platform.platform()}, Python {platform.python_version()},
cvxpy {cvxpy.__version__}, clarabel {clarabel.__version__}, {os.cpu_count()} CPUs.

Problem: `problems/dannemiller-grid.toml` (Dannemiller 2011 numerical example, 10 constraints, five 3-axis named
burns) with `count` 3-axis grid burns between NC and TPF; method min-fuel (SOCP), Clarabel defaults.
Times are medians of {REPEAT} runs (3 for the fresh build-and-solve); each size runs in its own subprocess.

- *build*: `build_model` (grid expansion, assembly, scaling, cvxpy expression tree).
- *first solve*: `model.solve()` the first time (DPP compilation + Clarabel + polish + plan verification).
- *fresh build+solve*: `build_model` + `problem.solve(CLARABEL)`; *re-solve (cvxpy)*: `problem.solve` after
  setting the `s0` Parameter to a new initial state (cvxpy reuses its compiled parameter tensor);
  *re-solve → Plan*: `model.resolve(s0)`, which also polishes and verifies every constraint by propagation.
- *direct Clarabel*: `clarabel.DefaultSolver(P, q, A, b, cones)` + `solve()` on `problem.get_problem_data(CLARABEL)`.
- *param tensor*: cvxpy's DPP tensor mapping (s0, s_c) to the conic data (rows = entries of A and b).
- *peak RSS*: `ru_maxrss` of the subprocess (includes the interpreter and imports, shown in brackets).

{_table(rows)}

Goals (issue 3): re-solve ≥ 10× faster than a fresh build-and-solve; re-solve ≤ 2× a direct Clarabel call;
N = 1000 under 1 s of solver time and under 0.5 GB peak memory.
"""
    (HERE / "results").mkdir(exist_ok=True)
    (HERE / "results" / "convex.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
