"""Perturbed truth model and J2-aware targeting; writes benchmarks/results/perturbations.md.

1. One truth propagation of the numerical example with J2, with J2 + drag and with J2–J4 + drag, against the
   two-body propagation of the same plan in the same run (ratio; issue target ≤ 3×).
2. Assembly of the numerical example with the Schweighart–Sedwick model against the CW assembly (ratio).
3. The miss table of docs/perturbations.md: two-burn rendezvous over 1¼, 5¼ and 15¼ revolutions, targeted with
   each linear model and flown in the J2 + drag truth (|Δr| at arrival), and the corrections that
   ``verify --iterate`` needs.

Run:  python benchmarks/bench_perturbations.py
"""

from __future__ import annotations

import copy
import math
import platform
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import best_of  # noqa: E402

PROBLEMS = ROOT / "problems"


def _doc(name: str) -> dict:
    with (PROBLEMS / name).open("rb") as fh:
        return tomllib.load(fh)


def propagation_rows() -> list:
    import rpoplan
    from rpoplan.verify import TruthModel, verify

    sc = rpoplan.load_scenario(PROBLEMS / "perturbed-leo-numerical-example.toml")
    plan = rpoplan.solve_exact(sc)
    rows = []
    two = TruthModel.from_scenario(sc, terms=())
    for terms in (("j2",), ("j2", "drag"), ("j2", "j3", "j4", "drag")):
        tm = TruthModel.from_scenario(sc, terms=terms)
        ratios, tt, tp = [], [], []
        for _ in range(5):
            t = best_of(lambda: verify(plan, truth=two), 5)
            p = best_of(lambda: verify(plan, truth=tm), 5)
            tt.append(t), tp.append(p), ratios.append(p / t)
        rows.append((f"truth propagation of the numerical example, {' + '.join(terms)}", f"{np.median(tp) * 1e3:.1f} ms",
                     f"two-body {np.median(tt) * 1e3:.1f} ms",
                     f"{np.median(ratios):.2f}× (range {min(ratios):.2f}–{max(ratios):.2f})", "≤ 3×"))
    return rows


def assembly_rows() -> list:
    import rpoplan
    from rpoplan.assembly import assemble

    cw_doc = _doc("dannemiller-numerical-example.toml")
    rows = []
    for label, dyn, target in (("SS", "schweighart-sedwick", "≤ 5×"), ("Koenig J2", "koenig-j2", "≤ 5× (issue)")):
        doc = copy.deepcopy(cw_doc)
        doc["target"].update({"i_deg": 51.6, "dynamics": dyn})
        ratios, tc, ts = [], [], []
        for _ in range(7):
            cws = [rpoplan.Scenario.from_dict(cw_doc) for _ in range(100)]
            sss = [rpoplan.Scenario.from_dict(doc) for _ in range(100)]
            t0 = time.perf_counter()
            for s in cws:
                assemble(s)
            t1 = time.perf_counter()
            for s in sss:
                assemble(s)
            t2 = time.perf_counter()
            c, y = (t1 - t0) / 100, (t2 - t1) / 100
            tc.append(c), ts.append(y), ratios.append(y / c)
        rows.append((f"{label} assembly of the numerical example (freshly parsed)", f"{np.median(ts) * 1e6:.0f} µs",
                     f"CW assembly {np.median(tc) * 1e6:.0f} µs",
                     f"{np.median(ratios):.2f}× (range {min(ratios):.2f}–{max(ratios):.2f})", target))
    return rows


# --------------------------------------------------------------------------- the miss table
LEO = {"altitude": 420.0, "i_deg": 51.6}
ECC = {"perigee_altitude": 500.0, "eccentricity": 0.1, "i_deg": 63.4, "true_anomaly_deg": 30.0}
TRUTH = {"j2": True, "drag": True, "target_ballistic_coefficient": 100.0, "chaser_ballistic_coefficient": 50.0}


def _rendezvous(target: dict, dynamics: str, revs: float) -> dict:
    """Two burns: from 10 km behind and 1 km below (km units) to the target, at rest, after ``revs`` revolutions."""
    return {
        "name": f"two-burn rendezvous, {revs} revolutions", "length_unit": "km",
        "target": dict(target, dynamics=dynamics),
        "initial": {"time": 0.0, "state": [-10.0, 0.5, 1.0, 0.0, 0.0, 0.0]},
        "burn": [{"name": "B1", "time": 0.0, "components": ["x", "y", "z"]},
                 {"name": "B2", "after": "B1", "revolutions": revs, "components": ["x", "y", "z"]}],
        "constraint": [{"at": "B2", "x": 0.0, "y": 0.0, "z": 0.0, "xdot": 0.0, "ydot": 0.0, "zdot": 0.0}],
        "truth": TRUTH,
    }


def miss_rows() -> list:
    import rpoplan
    from rpoplan import ConvergenceError
    from rpoplan.verify import TruthModel, iterate, verify

    rows = []
    for orbit, target, models in (("LEO 420 km, i = 51.6°", LEO, ("cw", "schweighart-sedwick", "koenig-j2")),
                                  ("e = 0.1, perigee 500 km, i = 63.4°", ECC, ("yamanaka-ankersen", "koenig-j2"))):
        for revs in (1.25, 5.25, 15.25):
            for model in models:
                sc = rpoplan.Scenario.from_dict(_rendezvous(target, model, revs))
                v = verify(sc)
                miss = float(np.linalg.norm(v.terminal_error[:3])) * 1000.0
                two, j2 = (float(np.linalg.norm(verify(sc, truth=TruthModel.from_scenario(
                    sc, terms=t)).terminal_error[:3])) * 1000.0 for t in ((), ("j2",)))
                try:
                    it = iterate(sc)
                    n = str(it.iterations)
                except ConvergenceError as exc:
                    n = f"does not converge ({exc.history[-1]:.3g})" if exc.history else "does not converge"
                rows.append((orbit, revs, model, two, j2, miss, n))
    return rows


def formation_rows() -> list:
    """SS, Koenig and CW predictions of 1-km formations against the J2 truth after 10 revolutions (|Δr|, m), and the
    truth's no-drift ẋ₀/(2n z₀) of a 500-m radial offset, against SS's c and CW's 1."""
    from rpoplan.dynamics import CWModel, KoenigModel, SSModel
    from rpoplan.verify import CircularOrbit, TruthModel
    from rpoplan.verify._forces import Perturbations

    r = 6378137.0 + 500e3
    orbit = CircularOrbit(r)
    n = orbit.omega
    times = np.array([0.0, 10 * orbit.period])
    rows = []
    for u0 in (0.0, 1.0):
        i = math.radians(51.6)
        tm = TruthModel(orbit, frame="rectilinear", perturbations=Perturbations(("j2",), inclination=i, node_angle=u0))
        # The J2 models as a scenario builds them: osculating states, mean orbits (docs/perturbations.md).
        ss, cw = SSModel(n, r, i, theta_ref=u0, osculating=True), CWModel(n)
        kg = KoenigModel(r, 0.0, i, orbit.mu, theta_ref=u0, osculating=True)
        for name, s0 in (("along-track 1 km", [1000.0, 0, 0, 0, 0, 0]),
                         ("along-track 100 m", [100.0, 0, 0, 0, 0, 0]),
                         ("2:1 ellipse, 1 km", [0, 0, 500.0, 2 * n * 500.0, 0, 0]),
                         ("cross-track 1 km", [0, 1000.0, 0, 0, 0, 0]),
                         ("cross-track velocity, 1 km", [0, 0, 0, 0, 1000.0 * n, 0])):
            s0 = np.array(s0)
            x = tm.propagate(0.0, s0, times).states[-1, :3]
            e_ss = float(np.linalg.norm(x - (ss.stm(times[-1], 0.0) @ s0)[:3]))
            e_cw = float(np.linalg.norm(x - (cw.stm(times[-1], 0.0) @ s0)[:3]))
            e_kg = float(np.linalg.norm(x - (kg.stm(times[-1], 0.0) @ s0)[:3]))
            rows.append((u0, name, e_ss, e_cw, e_kg))
        lo, hi = 2 * n * 500.0 * 0.99, 2 * n * 500.0 * 1.01
        f_lo, f_hi = (tm.propagate(0.0, [0, 0, 500.0, v, 0, 0], times).states[-1, 0] for v in (lo, hi))
        rows.append((u0, "no-drift ẋ₀/(2n z₀), truth", (lo - f_lo * (hi - lo) / (f_hi - f_lo)) / (2 * n * 500.0),
                     ss.constants["c"], None))
    return rows


def main() -> int:
    import scipy

    prop, asm, miss, form = propagation_rows(), assembly_rows(), miss_rows(), formation_rows()
    lines = [
        "# Perturbation benchmarks",
        "",
        f"Python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, {platform.machine()},"
        f" {platform.system()}.  Ratios are medians (range) of alternating rounds in the same run.",
        "",
        "| case | time | baseline | ratio | target |",
        "|---|---:|---|---:|---|",
    ]
    lines += [f"| {a} | {b} | {c} | {d} | {e} |" for a, b, c, d, e in prop + asm]
    lines += [
        "",
        "## Miss of linear plans in the J2 + drag truth",
        "",
        "Two-burn rendezvous from [−10, 0.5, 1] km at rest to the target at rest after the given revolutions;",
        "curvilinear frame; ballistic coefficients 100 (target) and 50 kg/m² (chaser); |Δr| at arrival, m;",
        "corrections of `verify --iterate` (CW-Jacobian chord iteration, 1 mm and 1 mm/s).",
        "",
        "| orbit | revolutions | targeted with | two-body [m] | J2 [m] | J2 + drag [m] | corrections (J2 + drag) |",
        "|---|---:|---|---:|---:|---:|---|",
    ]
    lines += [f"| {o} | {r} | {m} | {t:.4g} | {j:.4g} | {p:.4g} | {n} |" for o, r, m, t, j, p, n in miss]
    lines += [
        "",
        "## 1-km formations after 10 revolutions in the J2 truth (500 km, i = 51.6°)",
        "",
        "The truth's osculating relative state at t0 is fed to each model; SS and Koenig map it through the mean",
        "orbits (first-order Brouwer–Lyddane), CW propagates it as it is.",
        "",
        "The target starts at the ascending node (u₀ = 0) or one radian later.",
        "Rectilinear frame (the Koenig model's); its relative state is fed to each model.",
        "",
        "| u₀ [rad] | formation | SS error [m] | Koenig error [m] | CW error [m] | CW/SS | CW/Koenig |",
        "|---:|---|---:|---:|---:|---:|---:|",
    ]
    for u0, name, a, b, c in form:
        if name.startswith("no-drift"):
            lines.append(f"| {u0:g} | {name} | {a:.6f} | SS c = {b:.6f}, CW 1 | | | |")
        else:
            lines.append(f"| {u0:g} | {name} | {a:.4g} | {c:.4g} | {b:.4g} | {b / a:.2f} | {b / c:.2f} |")
    out = ROOT / "benchmarks" / "results" / "perturbations.md"
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
