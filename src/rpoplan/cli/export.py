"""``rpoplan export``: a plan as CCSDS OEM and OPM (502.0-B-3, KVN) and CSV."""

from __future__ import annotations

import argparse
import sys

from .._methods import METHODS
from ._common import for_option, load_targeted, options_named

__all__ = ["configure", "run", "HELP"]

HELP = "write a plan as CCSDS OEM/OPM (inertial ephemerides and maneuvers) and CSV"

_EPILOG = """examples:
  rpoplan export problems/tle-cargo-to-station.toml --oem plan.oem --opm plan.opm --csv plan.csv
  rpoplan export problems/tle-cargo-to-station.toml --oem plan.oem --iterate --step 30
  rpoplan export problems/elements-leo-phasing.toml --oem model.oem --source model
"""

_SUFFIXES = {"oem": (".oem", ".kvn", ".txt"), "opm": (".opm", ".kvn", ".txt"), "csv": (".csv",)}


def configure(p: argparse.ArgumentParser) -> None:
    """Add the ``export`` options."""
    p.description = ("Solve a scenario and write the plan as a CCSDS OEM (the chaser per coast arc and the target, GCRF,"
                     " UTC, km and km/s), an OPM (initial state and one impulsive maneuver per burn) and/or a CSV"
                     " (time, UTC, LVLH state, Δv events).")
    p.epilog = _EPILOG
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument("problem", metavar="PROBLEM.toml", help="scenario file (OEM/OPM: with absolute orbits and an epoch)")
    p.add_argument("--oem", metavar="FILE", help="write the OEM (.oem, .kvn or .txt)")
    p.add_argument("--opm", metavar="FILE", help="write the OPM (.opm, .kvn or .txt)")
    p.add_argument("--csv", metavar="FILE", help="write the CSV (.csv)")
    p.add_argument("--step", type=float, default=60.0, metavar="S", help="ephemeris and CSV step, s (default 60)")
    p.add_argument("--source", choices=("truth", "model"), default=None,
                   help="states from the two-body truth model (default with absolute orbits) or the relative model")
    p.add_argument("--opm-frame", choices=("RSW", "TNW"), default="RSW", help="maneuver frame of the OPM (default RSW)")
    p.add_argument("--method", choices=METHODS, default="exact", help="targeting method (default: exact)")
    p.add_argument("--solver", metavar="NAME", help="convex back-end")
    p.add_argument("--iterate", action="store_true",
                   help="export the plan corrected in the two-body model (rpoplan verify --iterate)")
    p.add_argument("--quiet", "-q", action="store_true", help="print nothing on success")


def run(args) -> int:
    """Run ``rpoplan export``."""
    from .._errors import OutputPathError, ScenarioError
    from .._outputs import check_output_path

    outs = {k: getattr(args, k) for k in ("oem", "opm", "csv") if getattr(args, k)}
    if not outs:
        raise ScenarioError("nothing to write: give --oem FILE, --opm FILE and/or --csv FILE", field="--oem")
    for k, path in outs.items():
        try:
            check_output_path(path, _SUFFIXES[k], f"an {k.upper()} file" if k != "csv" else "a CSV file")
        except OutputPathError as exc:
            raise for_option(exc, f"--{k}") from None
    if not (args.step > 0 and args.step < float("inf")):
        raise ScenarioError(f"--step must be a positive number of seconds, got {args.step!r}", field="--step")
    from .._solve import solve
    from ..export import ephemerides, write_csv, write_oem, write_opm

    sc = load_targeted(args.problem)
    absolute = sc.orbits is not None and sc.orbits.chaser is not None
    if ("oem" in outs or "opm" in outs) and not absolute:
        raise ScenarioError("an OEM or OPM needs inertial states: give the scenario an epoch, the [target]'s orbit"
                            " (elements, state or tle) and a [chaser]", field="chaser")
    source = args.source or ("truth" if absolute else "model")
    if source == "truth" and not absolute:
        raise ScenarioError("--source truth needs the scenario's absolute orbits ([chaser])", field="--source")
    with options_named({"method": "--method", "solver": "--solver"}):
        plan = solve(sc, args.method, **({"solver": args.solver} if args.solver else {}))
    if args.iterate:
        from ..verify import iterate

        frame = sc.orbits.relative_frame if sc.orbits is not None else "curvilinear"
        plan = iterate(plan, frame=frame).corrected_plan
    notes = []
    if source == "truth":
        # The two-body flight of a linear plan misses its constraints by the model's error: say so in the
        # files and on stderr, so that an ephemeris that does not reach the hold point is never taken for one.
        import warnings

        from ..verify import row_tolerances, verify

        v = verify(plan, frame=sc.orbits.relative_frame)
        scaled = [abs(m.miss) / t for m, t in zip(v.misses, row_tolerances(sc, 1e-3))]
        worst = v.misses[scaled.index(max(scaled))] if scaled else None
        if v.max_scaled_residual() > 1.0 and worst is not None:
            msg = (f"the exported two-body trajectory misses the plan's constraints (worst {worst.label}: "
                   f"{worst.miss:.4g} {worst.unit}), the linear model's error; use --iterate to export the plan"
                   " corrected in the two-body model")
            notes.append("WARNING: " + msg)
            warnings.warn(msg, stacklevel=1)
        else:
            notes.append("the two-body trajectory meets every constraint of the scenario (rpoplan verify, tolerance"
                         f" 0.001 {sc.length_unit} and {sc.length_unit}/s)")
    eph = ephemerides(plan, args.step, source) if absolute else None
    if "oem" in outs:
        write_oem(plan, outs["oem"], source=source, eph=eph, notes=notes)
    if "opm" in outs:
        with options_named({"man_frame": "--opm-frame"}):
            write_opm(plan, outs["opm"], source=source, man_frame=args.opm_frame, eph=eph, notes=notes)
    if "csv" in outs:
        write_csv(plan, outs["csv"], step=args.step, source=source, eph=eph if source == "truth" else None)
    if not args.quiet:
        for k, path in outs.items():
            print(f"wrote {path} ({k.upper()}, {source} states)", file=sys.stdout)
    return 0
