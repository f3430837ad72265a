"""Eccentric targets: the Yamanaka–Ankersen model's cost against CW, and where CW stops being adequate.

1. Assembly of the numerical example on an e = 0.3 target against the CW assembly of the paper's example, in
   the same run: on freshly parsed scenarios (the model's memo of per-epoch factors empty; parsing has
   already solved Kepler's equation at the burn and constraint epochs) and repeated (the memo warm).
   Goal ≤ 3×.
2. 10⁶ initial states through the exact gains of that YA scenario against a bare matmul (goal ≤ 1.5×, the
   same as CW: the gains do not care which model built them).
3. Least-fuel grid of 1000 burns on eccentric targets (the grid version of the example at e = 0.01, and
   the GTO problem with a grid through perigee): fresh build + solve in a subprocess, with its peak memory
   (``ru_maxrss``).  Goal < 1 s, < 0.5 GB.
4. The table of docs/dynamics.md: the two-body truth miss of a CW plan (the same scenario as if the target
   were circular with the same period) and of a YA plan, against eccentricity.

Writes ``benchmarks/results/dynamics.md``.  Run: ``python benchmarks/bench_dynamics.py``.
"""

from __future__ import annotations

import copy
import json
import platform
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
from _common import batch_vs_matmul, best_of  # noqa: E402

PROBLEMS = ROOT / "problems"


def _doc(name: str) -> dict:
    with (PROBLEMS / name).open("rb") as fh:
        return tomllib.load(fh)


def _numex_eccentric(e: float) -> dict:
    d = _doc("dannemiller-numerical-example.toml")
    d["target"] = {"eccentricity": e, "perigee_altitude": 500e3 / 0.3048}  # ft, like the example
    return d


def assembly_rows() -> list:
    import rpoplan
    from rpoplan.assembly import assemble

    cw_doc, ya_doc = _doc("dannemiller-numerical-example.toml"), _numex_eccentric(0.3)
    rows = []
    for what in ("freshly parsed", "repeated"):
        ratios, tc, ty = [], [], []
        for _ in range(7):
            if what == "freshly parsed":
                cws = [rpoplan.Scenario.from_dict(cw_doc) for _ in range(200)]
                yas = [rpoplan.Scenario.from_dict(ya_doc) for _ in range(200)]
                t0 = time.perf_counter()
                for s in cws:
                    assemble(s)
                t1 = time.perf_counter()
                for s in yas:
                    assemble(s)
                t2 = time.perf_counter()
                c, y = (t1 - t0) / 200, (t2 - t1) / 200
            else:
                cw, ya = rpoplan.Scenario.from_dict(cw_doc), rpoplan.Scenario.from_dict(ya_doc)
                c = best_of(lambda: assemble(cw), 200)
                y = best_of(lambda: assemble(ya), 200)
            tc.append(c), ty.append(y), ratios.append(y / c)
        rows.append((f"YA assembly of the numerical example, e = 0.3 ({what})", f"{np.median(ty) * 1e6:.0f} µs",
                     f"CW assembly of the numerical example {np.median(tc) * 1e6:.0f} µs",
                     f"{np.median(ratios):.2f}× (range {min(ratios):.2f}–{max(ratios):.2f})", "≤ 3×"))
    return rows


def gains_rows(n: int = 1_000_000) -> list:
    import rpoplan

    rows = []
    for doc, label in ((_doc("dannemiller-numerical-example.toml"), "CW gains (the paper's example)"),
                       (_numex_eccentric(0.3), "YA gains (e = 0.3)")):
        gains = rpoplan.precompute_gains(rpoplan.Scenario.from_dict(doc))
        rows.append(batch_vs_matmul(gains, n, f"batch exact targeting, {n:.0e} states, {label}"))
    return rows


def _grid_doc(which: str, count: int) -> dict:
    if which in ("numex", "numex-cw"):
        d = _doc("dannemiller-grid.toml")
        if which == "numex":
            d["target"]["eccentricity"] = 0.01
    else:
        d = _doc("eccentric-gto.toml")
        d["grid"] = {"start": "NC", "end": "TPF", "count": count, "components": ["x", "y", "z"],
                     "include_endpoints": True}
    d["grid"]["count"] = count
    return d


def grid_child(which: str, count: int) -> dict:
    """One fresh build + solve of a 1000-burn grid (run in its own subprocess)."""
    import resource
    import warnings

    import rpoplan
    from rpoplan.convex import solve_convex

    doc = _grid_doc(which, count)
    times = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(6):
            sc = rpoplan.Scenario.from_dict(copy.deepcopy(doc))
            t = time.perf_counter()
            plan = solve_convex(sc, method="min-fuel")
            times.append(time.perf_counter() - t)
    return {"time": float(np.median(times[1:])), "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "dv": plan.total_dv, "primer_max": plan.info.get("primer_max"), "lawden_ok": plan.info.get("lawden_ok"),
            "unit": sc.length_unit, "e": sc.target.eccentricity}


def _grid_run(which: str) -> dict:
    out = subprocess.run([sys.executable, __file__, "--grid-child", which, "1000"], capture_output=True, text=True,
                         check=True, env={"PYTHONPATH": str(ROOT / "src"), "PATH": "/usr/bin:/bin"})
    return json.loads(out.stdout.strip().splitlines()[-1])


def grid_rows() -> list:
    rows = []
    cw = _grid_run("numex-cw")
    for which, label in (("numex", "numerical example grid, e = 0.01"), ("gto", "GTO through perigee, e = 0.73")):
        r = _grid_run(which)
        rows.append((f"least-fuel grid of 1000 burns, {label}: fresh build + solve (Δv {r['dv']:.4f} {r['unit']}/s,"
                     f" primer max {r['primer_max']:.6f}, Lawden {'hold' if r['lawden_ok'] else 'do not hold'})",
                     f"{r['time']:.2f} s, peak RSS {r['rss_mb']:.0f} MB",
                     f"CW grid of the numerical example {cw['time']:.2f} s, {cw['rss_mb']:.0f} MB",
                     f"{r['time'] / cw['time']:.2f}×", "< 1 s, < 0.5 GB"))
    return rows


def _miss(doc: dict, ecc: float, frame: str) -> tuple[float, float]:
    """Largest position miss (length unit) in the two-body truth of the CW plan and of the YA plan."""
    import rpoplan
    from rpoplan.assembly import assemble
    from rpoplan.plans import make_plan
    from rpoplan.verify import TruthModel, verify

    d = copy.deepcopy(doc)
    d["target"]["eccentricity"] = ecc
    sc = rpoplan.Scenario.from_dict(d)
    truth = TruthModel.from_scenario(sc, frame=frame)
    ya = verify(rpoplan.solve_exact(sc), truth=truth)
    d["target"]["eccentricity"] = 0.0
    d["target"].pop("dynamics", None)
    cw_plan = rpoplan.solve_exact(rpoplan.Scenario.from_dict(d))  # as if the target were circular (same period)
    plan = make_plan(assemble(sc), cw_plan.components, "cw-on-eccentric")
    cw = verify(plan, truth=truth)
    pos = lambda v: max(abs(m.miss) for m in v.misses if m.key in ("x", "y", "z"))  # noqa: E731
    return pos(cw), pos(ya)


def _gto_by_period() -> dict:
    """The GTO problem with its size given as the period, so that the CW plan has the same period."""
    import rpoplan

    d = _doc("eccentric-gto.toml")
    period = rpoplan.Scenario.from_dict(d).target.period
    d["target"] = {"period": period, "eccentricity": d["target"]["eccentricity"],
                   "true_anomaly_deg": d["target"]["true_anomaly_deg"]}
    return d


def miss_table() -> str:
    cases = [
        (_doc("dannemiller-numerical-example.toml"), "dannemiller-numerical-example.toml",
         "Dannemiller's numerical example (3.5 revolutions, 305 km to the target, period 5400 s, perigee at NC; the"
         " rectilinear frame is no use at 305 km, only the curvilinear one is shown)",
         [0.0, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 2e-2], ("curvilinear",)),
        (_doc("eccentric-molniya.toml"), "eccentric-molniya.toml",
         "the Molniya transfer (30 km to a 200-m hold point over 40° of true anomaly across apogee, period 43 082 s)",
         [0.0, 1e-3, 1e-2, 0.05, 0.1, 0.3, 0.5, 0.74], ("curvilinear", "rectilinear")),
        (_gto_by_period(), "eccentric-gto.toml",
         "the GTO rendezvous through perigee (5 km, three burns over 140° of true anomaly; its period kept)",
         [0.0, 0.01, 0.1, 0.3, 0.73], ("curvilinear", "rectilinear")),
    ]
    out = []
    for doc, name, what, es, frames in cases:
        unit = doc.get("length_unit", "m")
        out += [f"**{what}** (`problems/{name}`, eccentricity replaced; largest position miss, {unit}):", ""]
        out += ["| e | " + " | ".join(f"CW plan, {f} | YA plan, {f}" for f in frames) + " |",
                "| ---: |" + " ---: | ---: |" * len(frames)]
        for e in es:
            cells = []
            for f in frames:
                c, y = _miss(doc, e, f)
                cells += [f"{c:.4g}", f"{y:.4g}"]
            out.append(f"| {e:g} | " + " | ".join(cells) + " |")
        out.append("")
    return "\n".join(out)


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--grid-child":
        print(json.dumps(grid_child(sys.argv[2], int(sys.argv[3]))))
        return
    rows = assembly_rows() + gains_rows() + grid_rows()
    machine = (f"Machine: {platform.machine()}, {platform.python_implementation()} {platform.python_version()},"
               f" numpy {np.__version__}, shared with other work. Medians of 7 alternating rounds (assembly),"
               " written by `benchmarks/bench_dynamics.py`.")
    lines = ["# Eccentric targets (Yamanaka–Ankersen)", "", machine, "",
             "| what | time | baseline (same run) | ratio | goal |", "| --- | --- | --- | --- | --- |"]
    lines += [f"| {a} | {b} | {c} | {d} | {e} |" for a, b, c, d, e in rows]
    lines += ["", "## Two-body truth miss of a CW plan and a YA plan", "",
              "The CW plan is the exact solve of the same scenario with the target taken as circular (same period);"
              " both plans are flown in the two-body model of the eccentric target (verify, its default tolerances).",
              "", miss_table()]
    path = ROOT / "benchmarks" / "results" / "dynamics.md"
    path.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
