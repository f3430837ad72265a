"""Reproduce Dannemiller (2011), "Multi-Maneuver Clohessy-Wiltshire Targeting".

Writes into the folder given as the first argument:

- ``numerical_example_dv.md`` / ``.csv``: the Δv table of the NC/NH/NSR/TPI/TPF
  example beside the published values;
- ``numerical_example_A.txt``, ``numerical_example_B.txt``: A and B ×10⁻⁴ as printed;
- ``numerical_example.png``: the trajectory (the paper's Figures 5 and 6);
- ``simple_two_burn.png``, ``nc_nh_ti_tf.png``: the two illustrative examples
  with the values rpoplan chose for them.

Usage::

    python examples/dannemiller_2011.py out/
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import rpoplan
from rpoplan import plotting
from rpoplan.reference import DANNEMILLER_NUMERICAL_DV

ROOT = Path(__file__).resolve().parents[1]


def main(out: Path) -> int:
    out.mkdir(parents=True, exist_ok=True)
    plan = rpoplan.solve(ROOT / "problems" / "dannemiller-numerical-example.toml")
    rows = ["| burn | time [s] | rpoplan Δv [ft/s] | paper Δv [ft/s] | max abs. difference [ft/s] |", "|---|---|---|---|---|"]
    csv = ["burn,time_s,dvx,dvy,dvz,paper_dvx,paper_dvy,paper_dvz"]
    worst = 0.0
    for b in plan.burns:
        paper = np.array(DANNEMILLER_NUMERICAL_DV[b.name])
        diff = float(np.abs(b.dv - paper).max())
        worst = max(worst, diff)
        rows.append(
            f"| {b.name} | {b.time:.1f} | ({', '.join(f'{v:.2f}' for v in b.dv)}) |"
            f" ({', '.join(f'{v:.2f}' for v in paper)}) | {diff:.4f} |"
        )
        csv.append(",".join([b.name, f"{b.time:.3f}", *(f"{v:.6f}" for v in b.dv), *(f"{v:.2f}" for v in paper)]))
    rows.append(f"| total | | {plan.total_dv:.2f} | (not printed) | |")
    (out / "numerical_example_dv.md").write_text(
        "# Dannemiller (2011) numerical example: Δv\n\n" + "\n".join(rows)
        + f"\n\nLargest difference {worst:.4f} ft/s (the paper prints 0.01 ft/s).\n"
    )
    (out / "numerical_example_dv.csv").write_text("\n".join(csv) + "\n")
    (out / "numerical_example_A.txt").write_text(plan.system.table("A") + "\n")
    (out / "numerical_example_B.txt").write_text(plan.system.table("B") + "\n")
    plotting.plot_plan(plan, out / "numerical_example.png")
    for stem, fig in (("dannemiller-simple-two-burn", "simple_two_burn"), ("dannemiller-nc-nh-ti-tf", "nc_nh_ti_tf")):
        plotting.plot_plan(rpoplan.solve(ROOT / "problems" / f"{stem}.toml"), out / f"{fig}.png")
    print("\n".join(rows))
    print(f"\nwritten to {out}/")
    return 0 if worst <= 0.005 else 1


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__.strip().splitlines()[-1].strip(), file=sys.stderr)
        raise SystemExit(2)
    raise SystemExit(main(Path(sys.argv[1])))
