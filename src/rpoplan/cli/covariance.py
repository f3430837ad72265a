"""``rpoplan covariance``: linear covariance analysis of a plan under its [dispersion] error models."""

from __future__ import annotations

import argparse
import math
import sys

from ._common import check_outputs, load_targeted, print_json, whole_option

__all__ = ["configure", "run", "print_lincov", "HELP"]

HELP = "linear covariance analysis: Δv and arrival dispersions under navigation and burn-execution errors"

_EPILOG = """examples:
  rpoplan covariance problems/dannemiller-lincov.toml
  rpoplan covariance problems/dannemiller-lincov.toml --guidance open-loop
  rpoplan covariance problems/dannemiller-lincov.toml --json --grid 200
  rpoplan covariance problems/dannemiller-lincov.toml --plot dispersions.png

The scenario's [dispersion] table gives the initial-state covariance, the
navigation error at each burn ([dispersion.navigation]), the Gates execution
errors ([dispersion.execution]) and the guidance mode.  Per-burn Δv
percentiles come from the exact distribution of a Gaussian vector's norm
(with their error bounds); the total's from a guaranteed bracket.
Check them against a Monte Carlo of the same models:
rpoplan sweep FILE --compare-linear.
"""


def configure(p: argparse.ArgumentParser) -> None:
    """Add the ``covariance`` options."""
    p.description = ("Linear covariance analysis (Geller 2006) of a scenario's plan: the covariance of every burn's"
                     " Δv, the Δv budget, the constraints' and the arrival's dispersions.")
    p.epilog = _EPILOG
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument("problem", metavar="PROBLEM.toml", help="scenario file with a [dispersion] table")
    p.add_argument("--guidance", choices=("closed-loop", "open-loop"),
                   help="override [dispersion] guidance (default there: closed-loop)")
    p.add_argument("--grid", type=whole_option(2, 10_000, "a whole number of epochs"), metavar="N",
                   help="with --json: the true-state covariance at N epochs from t0 to the last burn")
    p.add_argument("--json", action="store_true", help="print the analysis as JSON")
    p.add_argument("--plot", metavar="FILE", help="write the dispersion figure (.png, .svg or .pdf)")
    p.add_argument("--quiet", "-q", action="store_true", help="print nothing on success (--json still prints the JSON)")


def _f(v, w=10, d=4) -> str:
    if v is None or not math.isfinite(v):
        return f"{'-':>{w}}"
    return f"{v:{w}.{d}f}"


def _errors_line(d, u: str) -> list[str]:
    out = [f"initial 1σ: [{', '.join(f'{v:.4g}' for v in d.sigma)}] ({u}, {u}/s)"]
    nav = d.navigation
    if nav is None or nav.zero:
        out.append("navigation: perfect")
    else:
        parts = []
        if nav.default is not None:
            sp = nav.default
            parts.append(f"1σ [{', '.join(f'{v:.4g}' for v in sp.sigma_at(0.0))}] ({u}, {u}/s)" if not sp.range_scaled
                         else f"{sp.position_per_range:g}·range ⊕ {sp.position_floor:g} {u}, "
                              f"{sp.velocity_per_range:g}/s·range ⊕ {sp.velocity_floor:g} {u}/s")
        if nav.burns:
            parts.append("own models at " + ", ".join(n for n, _ in nav.burns))
        out.append("navigation: " + "; ".join(parts))
    exe = d.execution
    if exe is None or exe.zero:
        out.append("execution: exact")
    else:
        g = exe.default
        text = (f"Gates 1σ: proportional {g.proportional:g}, fixed {g.fixed:g} {u}/s, pointing "
                f"{math.degrees(g.pointing):g}°") if g is not None else "Gates"
        if exe.burns:
            text += "; own values at " + ", ".join(n for n, _ in exe.burns)
        out.append("execution: " + text)
    return out


def print_lincov(res, dispersion=None, out=None) -> None:
    """Readable tables: per-burn Δv dispersion and budget, the total, constraints, arrival, stages."""
    from ..lincov import BUDGET_LEVEL

    out = sys.stdout if out is None else out
    u = res.length_unit
    print(f"{res.scenario_name}  [linear covariance, {res.guidance}]", file=out)
    if dispersion is not None:
        for line in _errors_line(dispersion, u):
            print(line, file=out)
    names = list(res.burn_names)
    w = max(len(n) for n in names + ["total", "burn"])
    lv = f"p{BUDGET_LEVEL:g}"
    print(f"\n{'burn'.ljust(w)} {'time [s]':>10} {'nominal':>10} {'1σ x':>9} {'1σ y':>9} {'1σ z':>9} {'mean':>10}"
          f" {'std':>9} {lv:>10} {'margin':>9}   |Δv| [{u}/s]", file=out)
    rows = {r.name: r for r in res.budget()}
    sig = res.dv_sigma
    for k, name in enumerate(names):
        r = rows[name]
        print(f"{name.ljust(w)} {res.burn_times[k]:10.2f} {_f(r.nominal)} {_f(sig[k, 0], 9)} {_f(sig[k, 1], 9)}"
              f" {_f(sig[k, 2], 9)} {_f(r.mean)} {_f(r.std, 9)} {_f(r.budget)} {_f(r.margin, 9)}", file=out)
    t = rows["total"]
    _, total = res.magnitudes()
    j = total.levels.index(BUDGET_LEVEL)
    print(f"{'total'.ljust(w)} {'':10} {_f(t.nominal)} {'':9} {'':9} {'':9} {_f(t.mean)} {'':9} {_f(t.budget)}"
          f" {_f(t.margin, 9)}", file=out)
    print(f"\n{lv} of the total lies in [{total.lower[j]:.4f}, {total.upper[j]:.4f}] {u}/s (guaranteed; the budget"
          f" quotes the upper end); per-burn {lv} exact to {max(r.error for r in res.budget()[:-1]):.1g} {u}/s; the"
          " per-burn budgets do not add up to the total's", file=out)
    if res.constraint_labels:
        lw = max(len(c) for c in res.constraint_labels)
        print(f"\n{'constraint'.ljust(lw)} {'nominal':>14} {'1σ achieved':>14}", file=out)
        for lab, v, s in zip(res.constraint_labels, res.constraint_values, res.constraint_sigma):
            print(f"{lab.ljust(lw)} {v:14.6g} {s:14.6g}", file=out)
    a = math.sqrt
    P = res.arrival_covariance
    print(f"\narrival (after {names[-1]}) 1σ: position [{', '.join(f'{a(max(P[i, i], 0)):.4g}' for i in range(3))}]"
          f" {u}, velocity [{', '.join(f'{a(max(P[i, i], 0)):.4g}' for i in range(3, 6))}] {u}/s", file=out)
    notes = []
    for st in res.stages[1:]:
        bits = []
        if st.least_squares:
            bits.append(f"least squares ({st.unknowns} components, rank {st.rank}, {len(st.constraints)} constraints)")
        if st.unreachable:
            bits.append("cannot null " + ", ".join(st.unreachable))
        if bits:
            notes.append(f"{st.burn}: " + "; ".join(bits))
    if notes and res.guidance == "closed-loop":
        print("\nre-targeting: " + " | ".join(notes), file=out)
    print(f"\n(lengths in {u}, speeds in {u}/s; an elevation constraint's value is the length x sinθ + z cosθ)",
          file=out)


def run(args) -> int:
    """Run ``rpoplan covariance``; RpoplanError propagates to the CLI's handler."""
    import warnings

    from ..lincov import LinCovWarning, linear_covariance
    from ..scenario._dispersion import resolve_dispersion

    check_outputs(args)
    sc = load_targeted(args.problem)
    disp = resolve_dispersion(sc, None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LinCovWarning)  # printed below from res.warnings, one line each
        res = linear_covariance(sc, disp, guidance=args.guidance)
    if args.json:
        grid = None
        if args.grid:
            import numpy as np

            grid = np.linspace(sc.t0, float(res.burn_times[-1]), args.grid)
        print_json(res.to_dict(grid=grid))
    elif not args.quiet:
        print_lincov(res, disp)
    if args.plot:
        from ..plotting import plot_lincov

        plot_lincov(res, args.plot)
        if not args.json and not args.quiet:
            print(f"figure written to {args.plot}", file=sys.stderr)
    for w in res.warnings:
        warnings.warn(w, LinCovWarning, stacklevel=1)
    return 0
