"""``rpoplan glideslope PROBLEM.toml [--json] [--solver NAME] [--steps N] [--simulate] [--plot FILE]``.

Prints the RPOP and optimal glideslope laws side by side and the discretised
QP against the closed form.  Imports nothing heavy at import time; cvxpy is
imported only with ``--solver cvxpy``.
"""

from __future__ import annotations

import argparse
import json
import sys

__all__ = ["configure", "run", "report"]


def configure(parser: argparse.ArgumentParser) -> None:
    """Add the glideslope subcommand's arguments."""
    parser.add_argument("problem", metavar="PROBLEM", help="scenario TOML file with a [glideslope] table")
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")
    parser.add_argument(
        "--solver", default=None, metavar="NAME",
        help="QP back-end: clarabel (default), osqp or cvxpy (any case); an eccentric target's QP is solved"
             " through its KKT system"
    )
    parser.add_argument("--steps", type=int, default=None, metavar="N", help="QP steps (default: the scenario's qp_steps)")
    parser.add_argument(
        "--simulate",
        action="store_true",
        help="also fly both laws in closed loop in two-body dynamics (guidance every guidance_interval s)",
    )
    parser.add_argument(
        "--monte-carlo", type=int, metavar="N", dest="monte_carlo",
        help="fly both laws for N dispersed samples of the [dispersion] table (initial state, navigation and"
             " execution errors), vectorised; print the docking-accuracy statistics",
    )
    parser.add_argument("--plot", metavar="FILE", help="write range and controls against time (.png, .svg or .pdf)")
    parser.add_argument("--quiet", "-q", action="store_true", help="print nothing on success (--json still prints the JSON)")
    parser.epilog = (
        "examples:\n  rpoplan glideslope problems/glideslope-vbar-shuttle.toml\n"
        "  rpoplan glideslope problems/glideslope-rbar-cygnus.toml --simulate --plot rbar.png --json\n"
        "  rpoplan glideslope problems/glideslope-vbar-dispersed.toml --monte-carlo 1000"
    )
    parser.formatter_class = argparse.RawDescriptionHelpFormatter


def report(problem, *, solver: str | None = None, steps: int | None = None, name: str = "") -> dict:
    """Everything the command prints, as the JSON document."""
    from ..glideslope._compare import compare_laws
    from ..glideslope._qp import solve_qp

    if problem.eccentricity > 0.0:
        return _report_eccentric(problem, steps=steps, name=name)
    solver = "clarabel" if solver is None else solver
    cmp_ = compare_laws(problem)
    n = problem.qp_steps if steps is None else steps
    qp = solve_qp(
        problem.theta,
        problem.omega,
        problem.r0,
        problem.rdot0,
        problem.rf,
        problem.rdotf,
        cmp_.optimal.duration,
        n,
        solver=solver,
        offset_z=problem.offset[1],
    )
    return {
        "scenario": name,
        "omega": problem.omega,
        "dynamics": problem.model.name if problem.model is not None else "cw",
        "eccentricity": 0.0,
        "length_unit": problem.length_unit,
        "laws": {"rpop": cmp_.rpop.to_dict(), "optimal": cmp_.optimal.to_dict()},
        "dv_saving_of_optimal": cmp_.dv_saving,
        "qp": {
            "n": qp.n,
            "solver": qp.solver,
            "status": qp.status,
            "objective": qp.objective,
            "closed_form_objective": qp.closed_form_objective,
            "relative_error": qp.relative_error,
            "predicted_error": qp.predicted_error,
            "allowed_deviation": qp.allowed_deviation,
            "max_u_error": qp.max_u_error,
            "unit": {"objective": "m^2/s^3 (J = 1/2 integral of u^T u dt)", "max_u_error": "m/s^2"},
        },
    }


def _report_eccentric(problem, *, steps: int | None, name: str) -> dict:
    """An eccentric target: no closed-form laws (CW results), the QP with the target's own dynamics, labelled."""
    from ..glideslope._qp_model import solve_qp_model

    qp = solve_qp_model(problem, steps)
    return {
        "scenario": name,
        "omega": problem.omega,
        "dynamics": qp.dynamics,
        "eccentricity": qp.eccentricity,
        "length_unit": problem.length_unit,
        "laws": None,
        "duration": float(problem.duration),
        "qp": qp.to_dict(),
    }


def check_finite(doc, path: str = "") -> None:
    """Raise ConvergenceError naming the first non-finite number in ``doc`` (never printed as a result)."""
    import math

    from .._errors import ConvergenceError

    if isinstance(doc, dict):
        for k, v in doc.items():
            check_finite(v, f"{path}.{k}" if path else str(k))
    elif isinstance(doc, (list, tuple)):
        for i, v in enumerate(doc):
            check_finite(v, f"{path}[{i}]")
    elif isinstance(doc, float) and not math.isfinite(doc):
        raise ConvergenceError(f"the result {path} is {doc!r}, not a finite number; nothing is reported")


def _print_eccentric(doc: dict, out) -> None:
    q = doc["qp"]
    print(f"{doc['scenario']}  [n = {doc['omega']:.6g} rad/s, e = {doc['eccentricity']:.6g}, dynamics:"
          f" {doc['dynamics']}, scenario lengths in {doc['length_unit']}]", file=out)
    print("\nRPOP and the optimal law: not computed (Clohessy–Wiltshire results, circular targets only)", file=out)
    print(f"\ndiscretised QP with {doc['dynamics']} dynamics, N = {q['n']} ({q['solver']}), t_f = {doc['duration']:.6g} s:",
          file=out)
    print(f"  J_N = {q['objective']:.10e} m2/s3 [J = 1/2 int u^T u dt]   total dv = {q['total_dv']:.6g} m/s", file=out)
    print(f"  J_N/2 = {q['half_steps_objective']:.10e}, Richardson J = {q['richardson_objective']:.10e}:"
          f" estimated discretisation error {q['estimated_error']:.2e}", file=out)
    print(f"  off the line between nodes: at most {q['max_offline']:.3g} m", file=out)
    print(f"  {q['label']}", file=out)


def _print_table(doc: dict, out=None) -> None:
    from .._format import fixed
    out = sys.stdout if out is None else out  # at call time: a default bound at import misses a redirected stdout
    if doc["laws"] is None:
        return _print_eccentric(doc, out)
    r, o = doc["laws"]["rpop"], doc["laws"]["optimal"]
    q = doc["qp"]
    print(f"{doc['scenario']}  [omega = {doc['omega']:.6g} rad/s, scenario lengths in {doc['length_unit']}]", file=out)
    print(f"\n{'':28} {'RPOP glideslope':>16} {'optimal':>16}", file=out)
    print(f"{'duration [s]':28} {fixed(r['duration'], 2, 16)} {fixed(o['duration'], 2, 16)}", file=out)
    print(f"{'total dv [m/s]':28} {fixed(r['total_dv'], 5, 16)} {fixed(o['total_dv'], 5, 16)}", file=out)
    print(f"{'integral u^T u dt [m2/s3]':28} {r['integrated_u2']:16.5e} {o['integrated_u2']:16.5e}", file=out)
    print(f"{'initial impulse [m/s]':28} {fixed(r['initial_impulse'], 5, 16)} {'-':>16}", file=out)
    # The same number and sign as the JSON's dv_saving_of_optimal (positive: the optimal law uses less).
    print(f"\ndv saving of the optimal law over RPOP: {100 * doc['dv_saving_of_optimal']:+.2f} %"
          " ((dv_RPOP - dv_optimal) / dv_RPOP)", file=out)
    print(
        f"\nQP, N = {q['n']} ({q['solver']}, {q['status']}): J_N = {q['objective']:.10e}  "
        f"J* = {q['closed_form_objective']:.10e}  (J_N - J*)/J* = {q['relative_error']:.3e}  [J = 1/2 int u^T u dt, m2/s3]",
        file=out,
    )
    print(
        f"cross-check: O(h^2) predicts (J_N - J*)/J* = {q['predicted_error']:.3e} +/- {q['allowed_deviation']:.1e}: agrees",
        file=out,
    )


def _print_simulation(sims: dict, out=None) -> None:
    from .._format import fixed
    out = sys.stdout if out is None else out
    r, o = sims["rpop"], sims["optimal"]
    print("\nclosed loop in two-body dynamics (perfect navigation):", file=out)
    print(f"{'':28} {'RPOP glideslope':>16} {'optimal':>16}", file=out)
    print(f"{'guidance calls':28} {r['guidance_calls']:16d} {o['guidance_calls']:16d}", file=out)
    print(f"{'total dv [m/s]':28} {fixed(r['total_dv'], 5, 16)} {fixed(o['total_dv'], 5, 16)}", file=out)
    print(f"{'integral u^T u dt [m2/s3]':28} {r['integrated_u2']:16.5e} {o['integrated_u2']:16.5e}", file=out)
    print(f"{'final range [m]':28} {fixed(r['final_range'], 4, 16)} {fixed(o['final_range'], 4, 16)}", file=out)
    print(f"{'final range rate [m/s]':28} {fixed(r['final_range_rate'], 5, 16)} {fixed(o['final_range_rate'], 5, 16)}", file=out)


def _print_monte_carlo(mcs: dict, out=None) -> None:
    out = sys.stdout if out is None else out
    r = mcs["rpop"]
    print(f"\nclosed-loop Monte Carlo in two-body dynamics: {r['samples']} samples (seed {r['seed']}), guidance every"
          f" {r['interval']:g} s, RK4 with {r['substeps']} step(s) per interval (step error ≈"
          f" {max(m['integration_error'] for m in mcs.values()):.1g} m)", file=out)
    print(f"{'at docking (95 % intervals)':28} {'RPOP glideslope':>27} {'optimal':>27}", file=out)
    rows = (("range error [m]", "range_error"), ("range-rate error [m/s]", "range_rate_error"),
            ("lateral offset [m]", "lateral"), ("total dv [m/s]", "total_dv"))
    for label, key in rows:
        for what in ("mean", "p99.7"):
            cells = []
            for law in ("rpop", "optimal"):
                st = mcs[law]["statistics"][key]
                if not st.get("count"):
                    cells.append(f"{'-':>27}")
                elif what == "mean":
                    cells.append(f"{st['mean']:11.4g} [{st['mean_low']:.4g}, {st['mean_high']:.4g}]".rjust(27))
                else:
                    p = st["percentiles"][-1]
                    cells.append(f"{p['value']:11.4g} [{p['low']:.4g}, {p['high']:.4g}]".rjust(27))
            print(f"{(label + ' ' + what):28} {cells[0]} {cells[1]}", file=out)
    for law, m in mcs.items():
        if m["failed"]:
            print(f"{law}: {m['failed']} failed samples (first: {m['failures'][0]['reason']})", file=out)


def run(args: argparse.Namespace) -> int:
    """Load the scenario, compare the laws, print; RpoplanError propagates."""
    from . import _common
    from .._errors import ScenarioError
    from ..scenario import load_scenario

    _common.check_outputs(args)
    sc = load_scenario(args.problem)
    problem = sc.extensions.get("glideslope")
    if problem is None:
        raise ScenarioError("the scenario has no [glideslope] table", field="glideslope", source=str(args.problem))
    if problem.eccentricity > 0.0:  # refused before any work
        for flag, given, why in (("--simulate", args.simulate, "the closed-loop laws are Clohessy–Wiltshire results"),
                                 ("--plot", args.plot, "the glideslope figure draws the CW laws"),
                                 ("--solver", args.solver, "the eccentric-target QP is solved through its KKT system")):
            if given:
                raise ScenarioError(f"{flag} is not available for an eccentric target (e = {problem.eccentricity:g}):"
                                    f" {why}; drop {flag}", field=flag, source=str(args.problem))
    with _common.options_named({"qp_steps": "--steps" if args.steps is not None else "glideslope.qp_steps"}):
        doc = report(problem, solver=args.solver, steps=args.steps, name=sc.name)
    sims = None
    if args.simulate:
        from ..verify import simulate_glideslope

        show = not (args.quiet or args.json) and sys.stderr.isatty()
        sims = {law: simulate_glideslope(sc, law, progress=show) for law in ("rpop", "optimal")}
        doc["simulation"] = {law: res.to_dict() for law, res in sims.items()}
    mcs = None
    if args.monte_carlo is not None:
        from ..verify import glideslope_monte_carlo

        if args.monte_carlo < 1:
            raise ScenarioError(f"--monte-carlo takes a number of samples ≥ 1, got {args.monte_carlo}",
                                field="--monte-carlo")
        show = not (args.quiet or args.json) and sys.stderr.isatty()
        mcs = {law: glideslope_monte_carlo(sc, law, args.monte_carlo, progress=show) for law in ("rpop", "optimal")}
        doc["monte_carlo"] = {law: res.to_dict() for law, res in mcs.items()}
    check_finite(doc)
    if args.json:
        print(json.dumps(doc, indent=2, allow_nan=False))
    elif not args.quiet:
        _print_table(doc)
        if sims:
            _print_simulation(doc["simulation"])
        if mcs:
            _print_monte_carlo(doc["monte_carlo"])
    if args.plot:
        from .. import plotting
        from ..glideslope._compare import compare_laws

        fig = plotting.plot_glideslope(compare_laws(problem), simulations=sims)
        fig.suptitle(sc.name)
        plotting.save_figure(fig, args.plot)
        if not args.quiet:
            print(f"figure written to {args.plot}", file=sys.stderr)
    return 0
