"""``rpoplan sweep``: argument parsing and printing only.

Imports nothing heavy at module level: the sweep layer (numpy), cvxpy,
dask and matplotlib load only when the options ask for them.
"""

from __future__ import annotations

from .._methods import METHODS
from ._common import for_option, whole_option

import json
import math
import sys

_EPILOG = """examples:
  rpoplan sweep problems/dannemiller-dispersed.toml
  rpoplan sweep problems/dannemiller-dispersed.toml --samples 10000000 --plot dv.png
  rpoplan sweep problems/dannemiller-numerical-example.toml --samples 1000 --sigma 1000 1000 1000 1 1 1
  rpoplan sweep problems/dannemiller-overactuated.toml --sigma 1000 1000 1000 1 1 1 --samples 2000 --method min-fuel --workers 2
  rpoplan sweep problems/dannemiller-dispersed.toml --samples 100000000 --dask tcp://scheduler:8786
  rpoplan sweep problems/dannemiller-lincov.toml --compare-linear
  rpoplan sweep problems/safety-passive-abort.toml --sigma 20 20 20 .02 .02 .02 -n 10000 --closest-approach

Dispersion options override the scenario's [dispersion] table.  The same
seed gives the same statistics for any --workers, --chunk-size or --dask.

Ctrl-C, SIGTERM or SIGHUP stop the sweep and print the statistics of the
samples done (exit 130, 143, 129); --save then writes them to NAME.partial.npz
(or .parquet) and leaves NAME.npz as it was.  Errors (exit 2, one line on
stderr): more failed samples than --max-failure-rate allows (default {rate:g})
or all of them, the --time-limit reached (default {limit:g} s) or refused up
front, a worker that died; the statistics of the samples done are still printed.
"""



def configure(parser) -> None:
    """Add the ``sweep`` options to ``parser``."""
    import argparse

    from ..sweep._budget import DEFAULT_MAX_FAILURE_RATE, DEFAULT_TIME_LIMIT

    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = _EPILOG.format(rate=DEFAULT_MAX_FAILURE_RATE, limit=DEFAULT_TIME_LIMIT)
    parser.add_argument("problem", metavar="PROBLEM.toml", help="scenario file (with or without a [dispersion] table)")
    parser.add_argument("--samples", "-n", type=_count, metavar="N",
                        help="number of samples, e.g. 100000 or 1e5 (default: [dispersion] samples)")
    parser.add_argument("--method", choices=METHODS, default="exact", help="targeting method (default: exact)")
    parser.add_argument("--solver", metavar="NAME", help="convex back-end, e.g. CLARABEL, ECOS, SCS, OSQP")
    parser.add_argument("--seed", type=int, metavar="S", help="random seed (default: [dispersion] seed, else 0)")
    g = parser.add_mutually_exclusive_group()
    g.add_argument("--sigma", type=float, nargs=6, metavar=("X", "Y", "Z", "XDOT", "YDOT", "ZDOT"),
                   help="1σ dispersion per axis, in the scenario's length unit and per second")
    g.add_argument("--covariance", metavar="FILE",
                   help="6×6 covariance from a .npy file or a text file of 6 rows of 6 numbers")
    parser.add_argument("--workers", "-j", type=int, default=1, metavar="N",
                        help="local worker processes (with --dask local: Dask workers); default 1")
    parser.add_argument("--dask", metavar="ADDRESS",
                        help="run on a Dask cluster: a scheduler address (tcp://host:8786) or 'local'")
    parser.add_argument("--chunk-size", type=int, metavar="N", help="samples per chunk (memory/granularity only)")
    parser.add_argument("--save", metavar="FILE", help="write every sample to FILE.npz or FILE.parquet")
    parser.add_argument("--plot", metavar="FILE", help="save histograms of the total and per-burn Δv (png, pdf, svg)")
    parser.add_argument("--failures", type=whole_option(0), default=10, metavar="N",
                        help="failed samples to list (default 10, 0 for none)")
    # --time-limit and --max-failure-rate are checked by sweep() before any work (the error names the option).
    parser.add_argument("--time-limit", type=float, default=DEFAULT_TIME_LIMIT, metavar="SECONDS",
                        help=f"time budget (default {DEFAULT_TIME_LIMIT:g}): refused up front if it cannot be met,"
                             " an error if reached")
    parser.add_argument("--max-failure-rate", type=float, default=DEFAULT_MAX_FAILURE_RATE, metavar="R",
                        help=f"largest fraction of failed samples accepted, 0…1 (default {DEFAULT_MAX_FAILURE_RATE:g});"
                             " beyond it an error")
    parser.add_argument("--guidance", choices=("closed-loop", "open-loop"),
                        help="override [dispersion] guidance (navigation and execution errors)")
    parser.add_argument("--compare-linear", action="store_true",
                        help="also run the linear covariance analysis and print it beside the Monte Carlo, each"
                             " figure with its sampling interval; exit 1 when one disagrees")
    parser.add_argument("--closest-approach", action="store_true",
                        help="also each sample's closest approach to the target: the minimum range over the"
                             " trajectory it flies, proven on the continuous trajectory (statistics in the table"
                             " and --json, every sample in --save, a histogram in --plot and --html)")
    parser.add_argument("--json", action="store_true", help="print the statistics as JSON")
    parser.add_argument("--html", metavar="FILE", help="write an interactive viewer of the plan and the Δv"
                        " distributions (.html; needs plotly)")
    parser.add_argument("--quiet", "-q", action="store_true", help="print nothing on success (no table, no progress"
                        " bar); --json still prints the JSON")


def _load_covariance(path: str):
    """The 6 × 6 array in ``path`` (.npy, else text/CSV), with its shape and dtype checked."""
    import contextlib
    import warnings

    import numpy as np

    from .._errors import ScenarioError

    field = "--covariance"
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # e.g. loadtxt's "input contained no data": reported below
            if path.lower().endswith((".npy", ".npz")):
                C = np.load(path, allow_pickle=False)
            else:
                C = np.loadtxt(path, delimiter="," if path.lower().endswith(".csv") else None, ndmin=2)
    except (OSError, ValueError, EOFError) as exc:
        raise ScenarioError(f"cannot read a 6 × 6 covariance from {path!r}: {exc}", field=field) from None
    if not isinstance(C, np.ndarray):
        with contextlib.suppress(Exception):
            C.close()
        raise ScenarioError(f"{path!r} is an archive of arrays, not one array; save the 6 × 6 covariance with"
                            " numpy.save (.npy) or as 6 rows of 6 numbers (text or .csv)", field=field)
    if C.shape != (6, 6):
        raise ScenarioError(
            f"expected a 6 × 6 covariance (6 rows of 6 numbers, state order x, y, z, xdot, ydot, zdot);"
            f" read an array of shape {C.shape} ({C.dtype}) from {path!r}", field=field)
    if C.dtype.kind not in "fiu":
        raise ScenarioError(f"expected real numbers in the covariance; read {C.dtype} entries from {path!r}",
                            field=field)
    return C.astype(float)


def _count(text: str) -> int:
    """A whole number of samples: digits, or an exact power-of-ten form such as 1e6 or 2.5e3."""
    import argparse
    from decimal import Decimal, InvalidOperation

    try:
        d = Decimal(text.replace("_", ""))
        ok = d.is_finite() and d == d.to_integral_value()
    except InvalidOperation:
        ok = False
    if not ok:
        raise argparse.ArgumentTypeError(f"expected a whole number of samples such as 100000 or 1e5, got {text!r}")
    if d.adjusted() > 100:  # far beyond MAX_SAMPLES: no need to build the integer
        raise argparse.ArgumentTypeError(f"{text} samples is more than a sweep can count exactly (2⁵³)")
    return int(d)


def _f(v: float) -> str:
    from .._format import fixed

    return fixed(v, 4, 10) if math.isfinite(v) else f"{'-':>10}"


def print_result(res, out=None, n_failures: int = 10) -> None:
    """Readable table of the Δv statistics ("-": undefined, e.g. no successful sample)."""
    out = sys.stdout if out is None else out
    u = res.length_unit
    sig = ", ".join(f"{v:.4g}" for v in res.dispersion.sigma)
    print(f"{res.scenario_name}  [method: {res.method}, seed {res.seed}]", file=out)
    print(f"dispersion 1σ: [{sig}] ({u}, {u}/s)", file=out)
    names = [*res.burn_names, "total"]
    w = max(len(n) for n in names + ["burn"])
    head = f"\n{'burn'.ljust(w)} " + " ".join(f"{h:>10}" for h in ("mean", "std", "p50", "p95", "p99", "max"))
    print(head + f"   [{u}/s]", file=out)
    for name in names:
        s = res.stats[name]
        row = " ".join(_f(v) for v in (s.mean, s.std, s.p50, s.p95, s.p99, s.max))
        print(f"{name.ljust(w)} {row}", file=out)
    note = "exact" if res.percentile_method == "exact" else (
        f"histogram sketch, error ≤ {res.total.percentile_error:.2g} {u}/s (total)")
    failed = f"{res.n_failed} failed" + (f" ({100 * res.failure_rate:.3g} %)" if res.n_failed else "")
    print(f"\nsamples: {res.n_done} of {res.n_requested} done, {failed}"
          + (f", {res.n_inaccurate} inaccurate" if res.n_inaccurate else "") + f"; percentiles: {note}", file=out)
    rate = res.samples_per_second
    rate_s = f"{rate:.3g} samples/s" if math.isfinite(rate) else "-"
    print(f"{res.backend} ({res.workers} worker{'s' if res.workers != 1 else ''}), chunk {res.chunk_size},"
          f" {res.elapsed:.2f} s, {rate_s}", file=out)
    if res.closest_approach is not None:
        print_approach(res.closest_approach, out)
    if res.failures and n_failures > 0:
        print(f"\nfailed samples (first {min(n_failures, len(res.failures))} of {res.n_failed}):", file=out)
        for f in res.failures[:n_failures]:
            print(f"  #{f.index}: {f.reason}", file=out)
    if res.saved:
        what = "samples" if res.complete else f"the {res.n_done} samples done (a partial result)"
        print(f"{what} written to {res.saved}", file=out)
    if not res.complete:
        print(f"\nstopped ({res.stop_reason}): statistics of the first {res.n_done} of {res.n_requested} samples",
              file=out)


def print_approach(ca, out=None) -> None:
    """The closest-approach part of the table ("-": undefined, e.g. no successful sample)."""
    out = sys.stdout if out is None else out
    u = ca.length_unit
    print(f"\nclosest approach to the target, per sample (proven on the continuous trajectory)   [{u}]", file=out)
    heads = ("min", "p0.1", "p1", "p5", "p50", "mean", "max")
    print(" ".join(f"{h:>10}" for h in heads), file=out)
    print(" ".join(_f(v) for v in (ca.min, ca.p0_1, ca.p1, ca.p5, ca.p50, ca.mean, ca.max)), file=out)
    if ca.sample is not None:
        print(f"closest: sample #{ca.sample}, {_g(ca.min, 0).strip()} {u} at t = {ca.time:.2f} s; no sample below"
              f" {_g(ca.bound, 0).strip()} {u}" + ("" if ca.all_proven else " among the proven ones"), file=out)
    verdict = "every sample proven" if ca.all_proven else (
        f"{ca.n_unproven} samples NOT proven (first #{', #'.join(str(i) for i in ca.unproven[:5])})")
    na = len(ca.arcs)
    print(f"{ca.count} samples, {na} coast arc{'s' if na != 1 else ''} each; {verdict}", file=out)


def _warn(msg: str) -> None:
    print(f"rpoplan: warning: {msg}", file=sys.stderr)


def run(args) -> int:
    """Run ``rpoplan sweep``; RpoplanError propagates to the CLI's handler."""
    import warnings

    from .._errors import OutputPathError, ScenarioError
    from ..sweep import Dispersion, SweepError, SweepWarning, sweep
    from ..sweep._stop import Stop, exit_status
    from . import _common

    _common.check_outputs(args)  # every output name before any work
    sc = _common.load_targeted(args.problem)
    disp = sc.extensions.get("dispersion")
    extra = {} if disp is None else {"seed": disp.seed, "samples": disp.samples}
    table = disp
    if args.sigma is not None:
        disp = Dispersion.from_sigma(args.sigma, field="--sigma", length_unit=sc.length_unit, **extra)
    elif args.covariance is not None:
        disp = Dispersion.from_covariance(_load_covariance(args.covariance), field="--covariance",
                                          length_unit=sc.length_unit, **extra)
    if table is not None and disp is not table:  # the table's error models and guidance still apply
        disp = disp.with_errors(navigation=table.navigation, execution=table.execution, guidance=table.guidance)
    if args.compare_linear:
        return _compare(sc, disp, args)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SweepWarning)  # printed below, one line each, from res.warnings
            res = sweep(
                sc,
                disp,
                samples=args.samples,
                seed=args.seed,
                method=args.method,
                solver=args.solver,
                workers=args.workers,
                dask=args.dask,
                chunk_size=args.chunk_size,
                progress=not args.quiet,  # on stderr, and only when it is a terminal
                save=args.save,
                time_limit=args.time_limit,
                max_failure_rate=args.max_failure_rate,
                guidance=args.guidance,
                closest_approach=args.closest_approach,
            )
    except OutputPathError as exc:
        raise for_option(exc, "--save") from None
    except ScenarioError as exc:
        if exc.field in ("dask", "time_limit", "max_failure_rate", "samples", "seed", "chunk_size", "workers",
                         "method", "solver"):
            raise ScenarioError(exc.message, field="--" + exc.field.replace("_", "-")) from None
        raise
    except SweepError as exc:
        if exc.result is not None:  # the statistics of what was done, then the one-line error
            _report(exc.result, args, always=True)
        raise
    except Stop as exc:  # a signal before the first sample: nothing to report
        print(f"rpoplan: stopped by {exc.reason} before the first sample", file=sys.stderr)
        return exit_status(exc.reason) or 130
    _report(res, args)
    if args.plot:
        res.plot(args.plot)
        if not (args.quiet or args.json):
            print(f"histograms written to {args.plot}", file=sys.stderr)
    if args.html:
        from ..plotting import write_html

        write_html(res, args.html, scenario=sc)
        if not (args.quiet or args.json):
            print(f"viewer written to {args.html}", file=sys.stderr)
    if not res.complete:
        print(f"rpoplan: stopped by {res.stop_reason} after {res.n_done} of {res.n_requested} samples",
              file=sys.stderr)
        return exit_status(res.stop_reason) or 130
    return 0


def _report(res, args, always: bool = False) -> None:
    if args.json:
        print(json.dumps(res.to_dict(), indent=2, allow_nan=False))
    elif always or not args.quiet or not res.complete:  # a failed or stopped sweep always shows what it did
        print_result(res, n_failures=args.failures)
    for w in res.warnings:
        _warn(w)


def _compare(sc, disp, args) -> int:
    """``--compare-linear``: LinCov and the guided Monte Carlo side by side; exit 1 on a disagreement."""
    import warnings

    from .._errors import ScenarioError
    from ..lincov import LinCovWarning
    from ..sweep import CrossCheckWarning, SweepError, SweepWarning, compare_linear

    if args.method != "exact" or args.save or args.html or args.closest_approach:
        what = ("--method " + args.method if args.method != "exact" else "--save" if args.save else "--html"
                if args.html else "--closest-approach")
        raise ScenarioError(f"--compare-linear compares with the exact method's guided Monte Carlo and writes no"
                            f" samples, viewer or closest approach (--plot draws the comparison); drop {what}",
                            field="--compare-linear")
    try:
        with warnings.catch_warnings():
            for w in (SweepWarning, LinCovWarning, CrossCheckWarning):
                warnings.simplefilter("ignore", w)  # printed below from the results, one line each
            cmp = compare_linear(sc, disp, samples=args.samples, seed=args.seed, guidance=args.guidance,
                                 workers=args.workers, dask=args.dask, chunk_size=args.chunk_size,
                                 progress=not args.quiet, time_limit=args.time_limit,
                                 max_failure_rate=args.max_failure_rate)
    except ScenarioError as exc:
        if exc.field in ("dask", "time_limit", "max_failure_rate", "samples"):
            raise ScenarioError(exc.message, field="--" + exc.field.replace("_", "-")) from None
        raise
    except SweepError as exc:
        if exc.result is not None:
            _report(exc.result, args)
        raise
    res = cmp.sweep
    if args.json:
        print(json.dumps({"sweep": res.to_dict(), "comparison": cmp.to_dict()}, indent=2, allow_nan=False))
    elif not args.quiet:
        print_comparison(cmp)
    if args.plot:
        from ..plotting import plot_linear_comparison

        plot_linear_comparison(cmp, args.plot)
        if not (args.quiet or args.json):
            print(f"comparison figure written to {args.plot}", file=sys.stderr)
    for w in (*cmp.lincov.warnings, *res.warnings):
        _warn(w)
    if not cmp.agree:
        bad = cmp.disagreements
        _warn(f"LinCov and Monte Carlo disagree on {len(bad)} of {len(cmp.rows)} figures beyond their sampling"
              f" intervals (family-wise false-alarm rate {cmp.alpha:g}): " + ", ".join(r.label for r in bad[:8])
              + (", …" if len(bad) > 8 else ""))
        return 1
    return 0


def _g(v: float, w: int = 11) -> str:
    return f"{v:{w}.5g}" if math.isfinite(v) else f"{'-':>{w}}"


def print_comparison(cmp, out=None) -> None:
    """LinCov beside Monte Carlo: each figure, the Monte Carlo interval, agreement."""
    out = sys.stdout if out is None else out
    res, lc = cmp.sweep, cmp.lincov
    u = res.length_unit
    print(f"{res.scenario_name}  [LinCov vs Monte Carlo, {lc.guidance}, {cmp.samples} samples, seed {res.seed}]",
          file=out)
    print(f"intervals: ±{cmp.z:.2f} σ per figure (family-wise false-alarm rate {cmp.alpha:g} over {len(cmp.rows)}"
          " figures); percentiles: order-statistic intervals; LinCov's own error bound added", file=out)
    by = {r.label: r for r in cmp.rows}
    names = list(res.burn_names)
    w = max(len(n) for n in names + ["total"]) + 8
    print(f"\n{'|Δv| of'.ljust(w)} {'LinCov':>11} {'± bound':>9} {'Monte Carlo':>11} {'interval':>25}   [{u}/s]",
          file=out)
    for name in [*names, "total"]:
        keys = (["mean", "std"] if name != "total" else ["mean"]) + ["p50", "p95", "p99", "p99.7"]
        for key in keys:
            lab = f"{key} {name}" if name == "total" else f"{key} |{name}|"
            r = by.get(lab)
            if r is None:
                continue
            flag = "" if r.agree else "  DISAGREE"
            print(f"{(key + ' ' + name).ljust(w)} {_g(r.lincov)} {r.lincov_error:9.2g} {_g(r.monte_carlo)}"
                  f" [{_g(r.low)}, {_g(r.high)}]{flag}", file=out)
    print(f"\n{'1σ'.ljust(w)} {'LinCov':>11} {'Monte Carlo':>11} {'± sampling':>11}", file=out)
    lab_sig = [lb for lb in res.output_labels]
    for lab in lab_sig:
        r = by.get(f"var {lab}")
        if r is None:
            continue
        s_l = math.sqrt(max(r.lincov, 0.0))
        s_m = math.sqrt(max(r.monte_carlo, 0.0))
        se = r.sigma / (2 * s_l) if s_l > 0 else 0.0
        flag = "" if r.agree else "  DISAGREE"
        print(f"{lab.ljust(w)} {_g(s_l)} {_g(s_m)} {se:11.2g}{flag}", file=out)
    n_cov = sum(r.group == "covariance" for r in cmp.rows)
    n_bad = len(cmp.disagreements)
    print(f"\n{len(cmp.rows)} figures compared ({n_cov} covariance entries, all of them, not only the variances"
          f" above): {'all agree' if n_bad == 0 else f'{n_bad} DISAGREE'}", file=out)

