"""Research extension: add your own constraint and objective term to a convex plan.

Loads the over-actuated Dannemiller (2011) numerical example, solves it for
least fuel, then takes the cvxpy problem out of the result and

1. caps the NC burn at 90 % of its optimal size (a constraint on a burn),
2. adds a keep-out half-space on the position half-way from NH to NSR
   (a constraint on the trajectory, through ``model.position(t)``),
3. adds a small penalty on the out-of-plane Δv (an objective term),

re-solves each variant without rebuilding the formulation, re-solves the last
one for a new initial state (DPP: no recompilation), and prints and saves the
comparison.

Usage::

    python examples/research_extension.py OUTPUT_DIR
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import cvxpy as cp
import numpy as np

import rpoplan

ROOT = Path(__file__).resolve().parents[1]
PROBLEM = ROOT / "problems" / "dannemiller-overactuated.toml"


def main(out_dir: str) -> int:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)

    base = rpoplan.solve(PROBLEM, method="min-fuel")
    model = base.info["model"]  # rpoplan.convex.ConvexModel
    print(f"cvxpy problem: {len(model.problem.constraints)} constraint objects, "
          f"parameters {sorted(model.parameters)}, variable y of shape {model.y.shape}")

    # 1. Cap one burn.
    nc_cap = 0.9 * base.burns[0].magnitude
    capped = model.extended(constraints=[cp.norm(model.burn_dv("NC")) <= nc_cap]).solve()

    # 2. Keep the chaser at least 40 000 ft below the target half-way from NH to NSR.
    ev = base.scenario.events
    t_mid = 0.5 * (ev["NH"] + ev["NSR"])
    z_mid = float(base.trajectory(times=[t_mid]).states[0, 2])
    r_mid = model.position(t_mid)  # cvxpy expression, ft
    # Divide by a length scale so the row is of the same size as the solver's scaled rows.
    keep_out = model.extended(constraints=[r_mid[2] / 1e4 >= 4.0]).solve()

    # 3. Penalise out-of-plane Δv (y axis) on top of the fuel, in ft/s.
    penalty = 2.0 * cp.sum(cp.abs(model.dv_burns[:, 1]))
    in_plane = model.extended(objective=penalty)
    planar = in_plane.solve()

    # DPP re-solve of the extended model for a new initial state.
    s0_new = np.array(base.scenario.s0) + np.array([50_000.0, 0.0, 2_000.0, 0.0, 0.0, 0.0])
    moved = in_plane.resolve(s0=s0_new)

    rows = [
        ("min-fuel (paper's constraints)", base),
        (f"NC capped at {nc_cap:.2f} ft/s", capped),
        (f"z ≥ 40000 ft at t = {t_mid:.0f} s (was {z_mid:.0f})", keep_out),
        ("+ 2·Σ|Δv_y| penalty", planar),
        ("same, new initial state (DPP re-solve)", moved),
    ]
    exact = rpoplan.solve(ROOT / "problems" / "dannemiller-numerical-example.toml")
    print(f"\nexact 10-component plan (Dannemiller eq. 8): Σ‖Δv‖ = {exact.total_dv:.3f} ft/s\n")
    print(f"{'variant':52s} {'Σ‖Δv‖ [ft/s]':>13s} {'objective':>10s} {'Σ|Δv_y|':>9s} {'max resid':>10s}")
    summary = []
    for label, p in rows:
        ysum = float(np.abs([b.dv[1] for b in p.burns]).sum())
        print(f"{label:52s} {p.total_dv:13.3f} {p.objective:10.3f} {ysum:9.3f} {max(p.max_residuals.values()):10.1e}")
        summary.append({"variant": label, "total_dv": p.total_dv, "objective": p.objective,
                        "sum_abs_dvy": ysum, "max_residual": max(p.max_residuals.values()), "status": p.status,
                        "burns": [{"name": b.name, "dv": list(map(float, b.dv))} for b in p.burns]})
    z_after = float(keep_out.trajectory(times=[t_mid]).states[0, 2])
    print(f"\nkeep-out check: z({t_mid:.0f} s) = {z_after:.1f} ft;  NC after cap: {capped.burns[0].magnitude:.3f} ft/s")
    (out / "research_extension.json").write_text(json.dumps(summary, indent=2))
    print(f"wrote {out / 'research_extension.json'}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__.strip().splitlines()[-1].strip(), file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
