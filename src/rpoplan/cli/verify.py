"""``rpoplan verify``: propagate a plan in two-body dynamics and optionally iterate it.

Argument parsing and printing only; imports the verification layer when run.
"""

from __future__ import annotations

import sys

_EPILOG = """examples:
  rpoplan verify problems/dannemiller-numerical-example.toml
  rpoplan verify problems/dannemiller-numerical-example.toml --iterate
  rpoplan verify problems/dannemiller-numerical-example.toml --iterate --json
  rpoplan verify problems/dannemiller-numerical-example.toml --iterate --plot truth.png --html truth.html
"""


def configure(parser) -> None:
    """Add the ``verify`` options to ``parser``."""
    import argparse

    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = _EPILOG
    from .._methods import METHODS

    parser.add_argument("problem", metavar="PROBLEM.toml", help="scenario file")
    parser.add_argument("--method", choices=METHODS, default="exact",
                        help="how the plan to verify is solved (default: exact MM_CW_TGT)")
    parser.add_argument("--solver", metavar="NAME", help="convex back-end for a convex --method")
    parser.add_argument("--iterate", action="store_true",
                        help="correct the burns until every constraint is met in the two-body model")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--frame", choices=("curvilinear", "rectilinear"), default=None,
                        help="relative frame of the plan (default: the scenario's relative_frame, else curvilinear,"
                        " Dannemiller's LVC)")
    parser.add_argument("--tol", type=float, default=None, metavar="TOL",
                        help="iteration tolerance in the scenario's length unit and per second"
                             " (default: 1 mm and 1 mm/s in that unit)")
    parser.add_argument("--max-iter", type=int, default=20, metavar="N", help="largest number of corrections (default 20)")
    parser.add_argument("--acceleration", choices=("cw", "truth"), default="cw",
                        help="acceleration constraints as the CW PVA row of the truth state (default) or as its"
                             " two-body acceleration")
    parser.add_argument("--jacobian", choices=("cw", "fd"), default="cw",
                        help="corrector: the CW B matrix (default) or finite differences of the truth model")
    parser.add_argument("--plot", metavar="FILE", help="write CW against truth-model trajectories (.png, .svg or .pdf)")
    parser.add_argument("--html", metavar="FILE", help="write the interactive 3-D viewer, CW against truth (.html;"
                        " needs plotly)")
    parser.add_argument("--truth", metavar="TERMS",
                        help="perturbations of the truth model, overriding the scenario's [truth] table: 'two-body',"
                             " or a comma list of j2, j3, j4, drag (e.g. --truth j2,drag)")
    parser.add_argument("--quiet", "-q", action="store_true", help="print nothing on success (--json still prints the JSON)")


def _burn_table(title, burns, unit, out, other=None):
    from .._format import fixed

    w = max([len(b.name) for b in burns] + [4])
    print(f"\n{title}  [{unit}/s, burn components]", file=out)
    head = f"{'burn'.ljust(w)} {'time [s]':>10} {'dvx':>11} {'dvy':>11} {'dvz':>11} {'|dv|':>10}"
    if other is not None:
        head += f" {'change':>10}"
    print(head, file=out)
    for k, b in enumerate(burns):
        line = f"{b.name.ljust(w)} {b.time:10.2f} " + " ".join(fixed(v, 4, 11) for v in b.dv) + f" {fixed(b.magnitude, 4, 10)}"
        if other is not None:
            line += f" {fixed(float(((b.dv - other[k].dv) ** 2).sum() ** 0.5), 4, 10)}"
        print(line, file=out)
    print(f"{'total'.ljust(w)} {'':10} {'':11} {'':11} {'':11} {fixed(sum(b.magnitude for b in burns), 4, 10)}", file=out)


def _miss_table(title, result, out, lin="CW"):
    import numpy as np

    from .._format import sig

    lw = max([len(m.label) for m in result.misses] + [10])
    print(f"\n{title}", file=out)
    print(f"{'constraint'.ljust(lw)} {'target':>12} {'achieved':>16} {'miss':>12}  unit", file=out)
    for m in result.misses:
        print(f"{m.label.ljust(lw)} {sig(m.target, 6, 12)} {sig(m.achieved, 9, 16)} {m.miss + 0.0:12.4e}  {m.unit}",
              file=out)
    u = result.length_unit
    err = result.terminal_error
    print(
        f"terminal state, {result.truth.perturbations.label()} truth minus {lin} prediction at t = {result.final_time:.2f} s: position"
        f" [{', '.join(sig(v, 4) for v in err[:3])}] {u} (|Δr| = {sig(float(np.linalg.norm(err[:3])), 4)} {u}),"
        f" velocity [{', '.join(sig(v, 4) for v in err[3:])}] {u}/s",
        file=out,
    )


def truth_terms(text):
    """The ``--truth`` value as a tuple of terms (``()`` for two-body), or a ScenarioError naming the option."""
    from .._errors import ScenarioError, suggest
    from ..dynamics._gravity import TRUTH_TERMS

    if text is None:
        return None
    if text.strip() == "two-body":
        return ()
    terms = [t.strip() for t in text.split(",") if t.strip()]
    for t in terms:
        if t not in TRUTH_TERMS:
            raise ScenarioError(f"unknown truth term {t!r}{suggest(t, TRUTH_TERMS)}; use 'two-body' or a comma list of"
                                f" {', '.join(TRUTH_TERMS)}", field="--truth")
    if not terms:
        raise ScenarioError("--truth needs 'two-body' or a comma list of " + ", ".join(TRUTH_TERMS), field="--truth")
    return tuple(terms)


def run(args) -> int:
    """Run ``rpoplan verify``; RpoplanError propagates to the CLI's handler."""
    from .._solve import solve
    from . import _common
    from ..verify import TruthModel, iterate, verify

    _common.check_outputs(args)
    if args.solver and args.method == "exact":
        from .._errors import ScenarioError

        raise ScenarioError(f"--solver {args.solver} has no effect with the exact method; add --method min-fuel"
                            " (or min-fuel-l1, min-energy)", field="--solver")
    terms = truth_terms(getattr(args, "truth", None))
    sc = _common.load_targeted(args.problem)
    if args.frame is None:
        args.frame = sc.orbits.relative_frame if sc.orbits is not None else "curvilinear"
    truth = TruthModel.from_scenario(sc, frame=args.frame, terms=terms)
    with _common.options_named({"method": "--method", "solver": "--solver"}):
        plan = solve(sc, args.method, **({"solver": args.solver} if args.solver else {}))
    out = sys.stdout
    if args.iterate:
        with _common.options_named({"tol": "--tol", "max_iter": "--max-iter"}):
            res = iterate(plan, tol=args.tol, max_iter=args.max_iter, jacobian=args.jacobian, frame=args.frame,
                          acceleration=args.acceleration, truth=truth)
        cw = res.cw
    else:
        res = None
        cw = verify(plan, frame=args.frame, acceleration=args.acceleration, truth=truth)
    if args.plot:
        from .. import plotting

        plotting.plot_verification(res if res is not None else cw, args.plot)
        _common.note(args, f"figure written to {args.plot}")
    if getattr(args, "html", None):
        from ..plotting import write_html

        write_html(res if res is not None else cw, args.html)
        _common.note(args, f"viewer written to {args.html}")
    if args.json:
        if res is not None:
            _common.print_json(res.to_dict())
        else:
            _common.print_json({"length_unit": sc.length_unit, "frame": args.frame, "cw": cw.to_dict()})
        return 0
    if args.quiet:
        return 0
    u = sc.length_unit
    lin = sc.model.label or sc.model.name  # the plan's linear model
    ecc = f", e = {sc.target.eccentricity:g}" if sc.target.eccentricity else ""
    print(f"{sc.name}  [{truth.perturbations.label()} truth model{ecc}, {args.frame} frame, μ = {sc.target.mu:.10g} m³/s²]", file=out)
    _burn_table(f"{lin} plan ({'exact MM_CW_TGT' if args.method == 'exact' else args.method})", cw.burns, u, out)
    _miss_table(f"{lin} plan in the {truth.perturbations.label()} model", cw, out, lin)
    if res is not None:
        print(f"\niterative targeting ({res.jacobian} Jacobian, tol {res.tol:g} {u}, {u}/s):"
              f" {res.iterations} corrections", file=out)
        print("max |residual|/tolerance: " + " -> ".join(f"{v:.3g}" for v in res.scaled_history), file=out)
        _burn_table("corrected plan", res.corrected.burns, u, out, other=cw.burns)
        _miss_table(f"corrected plan in the {truth.perturbations.label()} model", res.corrected, out, lin)
    if sc.epoch is not None:
        from ..orbits._epoch import epoch_line, format_utc

        print(f"\n{epoch_line(sc.epoch, ((b.name, b.time) for b in cw.burns))}; terminal state at"
              f" {format_utc(sc.epoch, cw.final_time)}", file=out)
    print(f"\n(lengths in {u}, speeds in {u}/s, angles as in the scenario)", file=out)
    return 0
