"""``rpoplan solve``: the burns of a scenario, exact or convex; tables, JSON, figure, report."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .._methods import METHODS
from ._common import check_outputs, load_targeted, note, options_named, print_json

__all__ = ["configure", "run", "print_plan", "HELP"]

HELP = "solve a scenario's burns (exact MM_CW_TGT or a convex method)"

_EPILOG = """examples:
  rpoplan solve problems/dannemiller-numerical-example.toml
  rpoplan solve problems/dannemiller-numerical-example.toml --json
  rpoplan solve problems/dannemiller-numerical-example.toml --plot plan.png --report plan.md
  rpoplan solve problems/dannemiller-numerical-example.toml --html plan.html
  rpoplan solve problems/dannemiller-overactuated.toml --method min-fuel --solver ECOS
"""


def configure(p: argparse.ArgumentParser) -> None:
    """Add the ``solve`` options."""
    p.description = "Solve the burns of a scenario file and print burns, total Δv and constraint residuals."
    p.epilog = _EPILOG
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument("problem", metavar="PROBLEM.toml", help="scenario file")
    p.add_argument("--method", choices=METHODS, default="exact", help="targeting method (default: exact)")
    p.add_argument("--solver", metavar="NAME", help="convex back-end, e.g. CLARABEL, ECOS, SCS, OSQP")
    p.add_argument("--json", action="store_true", help="print the plan as JSON")
    p.add_argument("--plot", metavar="FILE", help="write the trajectory figure (.png, .svg or .pdf)")
    p.add_argument("--report", metavar="FILE", help="write a report (.md linking the --plot figure or a .png beside"
                   " it, or a single-file .html)")
    p.add_argument("--html", metavar="FILE", help="write the interactive 3-D viewer (.html; needs plotly)")
    p.add_argument("--trajectory", type=float, metavar="STEP", help="with --json: the sampled trajectory, every STEP s"
                   " plus the burn epochs (post-burn states)")
    p.add_argument("--quiet", "-q", action="store_true", help="print nothing on success (--json still prints the JSON)")


def print_plan(plan, out=None) -> None:
    """Readable table of burns, total Δv, constraint residuals and path constraints (:meth:`Plan.summary`)."""
    print(plan.summary(), file=sys.stdout if out is None else out)


def trajectory_doc(plan, step: float) -> dict:
    """The plan's trajectory every ``step`` s plus its burn epochs: times, UTC (with an epoch), post-burn states."""
    from .._errors import ScenarioError
    from ..plans import horizon_end
    from ..plans._plan import sample_times

    sc = plan.scenario
    last = horizon_end(sc)
    if not (step > 0 and step < float("inf")) or (last - sc.t0) / step > 100_000:
        raise ScenarioError(f"--trajectory must be a positive step in s giving at most 100000 samples, got {step!r}",
                            field="--trajectory")
    tr = plan.trajectory(times=sample_times(sc.t0, last, step, [b.time for b in plan.burns]))
    doc = {"times": [float(t) for t in tr.times], "states": [[float(v) for v in s] for s in tr.states]}
    if sc.epoch is not None:
        from ..orbits._epoch import format_utc

        doc["utc"] = [format_utc(sc.epoch, t) for t in tr.times]
    return doc


def run(args) -> int:
    """Run ``rpoplan solve``; RpoplanError propagates to the CLI's handler."""
    check_outputs(args)
    if args.trajectory is not None and not args.json:
        from .._errors import ScenarioError

        raise ScenarioError("--trajectory adds the sampled trajectory to the JSON: use it with --json",
                            field="--trajectory")
    if args.solver and args.method == "exact":
        from .._errors import ScenarioError

        raise ScenarioError(
            f"--solver {args.solver} has no effect with the exact method; add --method min-fuel (or"
            " min-fuel-l1, min-energy) to choose a convex back-end",
            field="--solver",
        )
    sc = load_targeted(args.problem)
    if args.method == "exact":
        from ..exact import solve_exact

        plan = solve_exact(sc)
    else:
        from .. import convex

        opts = {"solver": args.solver} if args.solver else {}
        with options_named({"method": "--method", "solver": "--solver"}):
            plan = convex.solve_convex(sc, method=args.method, **opts)
        if plan.info.get("inaccurate"):
            from .._errors import SolverError

            raise SolverError(
                f"{plan.solver} stopped at reduced accuracy ({plan.status}; equality residual"
                f" {plan.info.get('residual', float('nan')):.1e} relative): not a plan to fly; use --solver CLARABEL"
                " (or tighter back-end options through the library)", solver=plan.solver, status=plan.status)
    if args.json:
        doc = plan.to_dict()
        if args.trajectory is not None:
            doc["trajectory"] = trajectory_doc(plan, args.trajectory)
        print_json(doc)
    elif not args.quiet:
        print_plan(plan)
    if args.plot:
        from .. import plotting

        plotting.plot_plan(plan, args.plot)
        note(args, f"figure written to {args.plot}")
        ph = plan.info.get("primer")
        if ph is not None:  # burn-time grid: the primer-vector figure beside the plan's
            pp = Path(args.plot)
            pp = pp.with_name(pp.stem + "_primer" + pp.suffix)
            plotting.plot_primer(ph.times, ph.norm, ph.burn_times, pp, title=f"{sc.name}: primer vector")
            note(args, f"figure written to {pp}")
    if args.html:
        from ..plotting import write_html

        note(args, f"viewer written to {write_html(plan, args.html)}")
    if args.report:
        from ..report import write_report

        note(args, f"report written to {write_report(plan, args.report, figure=args.plot)}")
    return 0


