"""``rpoplan compare PROBLEM.toml [--method M] [--steps N] [--json] [--plot FILE] [--quiet]``.

Runs one formulation of a scenario through every installed back-end that
accepts it and prints one line per back-end against the reference.  Exit
status: 0 when every back-end that ran agrees within its tolerance, 1 when
any disagrees or fails (including when no reference could be computed), 2 on
an input error (raised as :class:`~rpoplan.RpoplanError`, printed by the main
command).  Importing this module imports neither cvxpy nor qpsolvers.
"""

from __future__ import annotations

from ..solvers._formulation import FORMULATION_OF_METHOD

import argparse
import json
import sys

__all__ = ["configure", "run"]



def configure(parser: argparse.ArgumentParser) -> None:
    """Add the compare subcommand's arguments."""
    parser.add_argument("problem", metavar="PROBLEM.toml", help="scenario file")
    parser.add_argument(
        "--method",
        choices=tuple(FORMULATION_OF_METHOD),
        default=None,
        help="formulation (default: glideslope with a [glideslope] table, exact for a square scenario, "
        "else min-fuel)",
    )
    parser.add_argument("--steps", type=int, default=None, metavar="N", help="glideslope QP steps (default: qp_steps)")
    parser.add_argument(
        "--solver",
        action="append",
        metavar="NAME",
        help="only this back-end (repeatable), e.g. ECOS or qpsolvers:osqp",
    )
    parser.add_argument("--json", action="store_true", help="print the comparison as JSON")
    parser.add_argument("--plot", metavar="FILE", help="bar chart of time and objective error per back-end (.png, .svg, .pdf)")
    parser.add_argument("--quiet", "-q", action="store_true", help="print nothing on success (--json still prints the JSON);"
                        " the exit status tells")
    parser.epilog = (
        "examples:\n  rpoplan compare problems/dannemiller-numerical-example.toml\n"
        "  rpoplan compare problems/dannemiller-overactuated.toml --method min-fuel --json\n"
        "  rpoplan compare problems/glideslope-rbar-cygnus.toml --steps 500 --solver CLARABEL --solver qpsolvers:osqp"
        " --plot solvers.png\n\n"
        "exit status: 0 every back-end that ran agrees (skipped ones are not failures), 1 some disagree or fail,"
        " 2 input error"
    )
    parser.formatter_class = argparse.RawDescriptionHelpFormatter


class _Bar:
    """A progress bar over the back-ends, made on the first call (when their number is known)."""

    def __init__(self, enabled: bool):
        self.enabled, self.bar = enabled, None

    def __call__(self, i: int, n: int, key: str) -> None:
        if self.bar is None:
            from .._progress import make_progress

            self.n = n
            self.bar = make_progress(self.enabled, n, "compare", unit="back-end")
        self.bar.update(i)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.update(self.n)
            self.bar.close()


def run(args: argparse.Namespace) -> int:
    """Load, cross-validate, print; returns the exit status."""
    from . import _common
    from ..scenario import load_scenario
    from ..solvers import cross_validate

    _common.check_outputs(args)
    sc = load_scenario(args.problem)
    bar = _Bar(not args.quiet)
    try:
        with _common.options_named({"qp_steps": "--steps" if args.steps is not None else "glideslope.qp_steps",
                                    "method": "--method"}):
            report = cross_validate(sc, args.method, steps=args.steps, backends=args.solver, progress=bar)
    finally:
        bar.close()
    if args.json:
        print(json.dumps(report.to_dict(), indent=2, allow_nan=False))
    elif not args.quiet:
        print(report.table())
    if args.plot:
        from .. import plotting

        plotting.plot_comparison(report, args.plot)
        if not args.quiet:
            print(f"figure written to {args.plot}", file=sys.stderr)
    return 0 if report.all_agree else 1
