"""``rpoplan relative``: the target's orbit and the chaser's LVLH state from a scenario's absolute inputs."""

from __future__ import annotations

import argparse
import math
import sys

from ._common import print_json

__all__ = ["configure", "run", "report", "HELP"]

HELP = "print the target's orbit and the chaser's relative state from absolute inputs (elements, states, TLEs)"

_EPILOG = """examples:
  rpoplan relative problems/tle-cargo-to-station.toml
  rpoplan relative problems/elements-leo-phasing.toml --json
"""


def configure(p: argparse.ArgumentParser) -> None:
    """Add the ``relative`` options."""
    p.description = ("Map a scenario's absolute [target] and [chaser] (Keplerian elements, inertial states or TLEs at"
                     " its epoch) to the target's orbit and the chaser's LVLH state.")
    p.epilog = _EPILOG
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument("problem", metavar="PROBLEM.toml", help="scenario file with an absolute [target]")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--quiet", "-q", action="store_true", help="print nothing on success (--json still prints the JSON)")


def report(sc) -> dict:
    """The JSON document of ``rpoplan relative`` (fields in docs/json.md)."""
    from .._errors import ScenarioError
    from ..orbits._epoch import format_utc

    o = sc.orbits
    if o is None:
        raise ScenarioError("the scenario has no absolute [target]: give its orbit as elements (a, e, i_deg, …), an"
                            " inertial state (frame, position, velocity) or a tle, with an epoch", field="target")
    el = o.elements
    doc = {
        "name": sc.name,
        "epoch": format_utc(o.epoch, sc.t0),
        "target": {
            "source": o.sources["target"],
            "a": el["a"] / 1000.0,
            "e": el["e"],
            "i_deg": math.degrees(el["i"]),
            "raan_deg": math.degrees(el["raan"]),
            "argp_deg": math.degrees(el["argp"]),
            "true_anomaly_deg": math.degrees(el["nu"]),
            "mean_motion": sc.target.omega,
            "period": sc.target.period,
            "perigee_altitude": (sc.target.perigee_radius - _body_radius(sc)) / 1000.0,
            "dynamics": sc.target.dynamics,
            "gcrf": [v / 1000.0 for v in o.target.tolist()],
        },
        "relative_frame": o.relative_frame,
        "length_unit": sc.length_unit,
    }
    if o.chaser is not None:
        doc["chaser"] = {"source": o.sources["chaser"], "gcrf": [v / 1000.0 for v in o.chaser.tolist()]}
        doc["state"] = [float(v) for v in sc.s0]
    return doc


def _body_radius(sc) -> float:
    from .._units import BODIES

    return BODIES[sc.target.body][1]


def run(args) -> int:
    """Run ``rpoplan relative``."""
    from ..scenario import load_scenario

    sc = load_scenario(args.problem)
    doc = report(sc)
    if args.json:
        print_json(doc)
        return 0
    if args.quiet:
        return 0
    t = doc["target"]
    u = sc.length_unit
    lines = [
        f"{sc.name}",
        f"epoch {doc['epoch']} (UTC)",
        "",
        f"target ({t['source']}), osculating GCRF elements:",
        f"  a = {t['a']:.6f} km   e = {t['e']:.8f}   i = {t['i_deg']:.6f} deg",
        f"  RAAN = {t['raan_deg']:.6f} deg   argp = {t['argp_deg']:.6f} deg   true anomaly = {t['true_anomaly_deg']:.6f} deg",
        f"  mean motion {t['mean_motion']:.10g} rad/s, period {t['period']:.3f} s, perigee altitude"
        f" {t['perigee_altitude']:.3f} km; relative model: {t['dynamics']}",
    ]
    if "state" in doc:
        s = doc["state"]
        lines += [
            "",
            f"chaser ({doc['chaser']['source']}), LVLH state ({doc['relative_frame']}; x downrange, y = -orbit normal,"
            " z toward the Earth):",
            f"  position [{s[0]:.6f}, {s[1]:.6f}, {s[2]:.6f}] {u}",
            f"  velocity [{s[3]:.9f}, {s[4]:.9f}, {s[5]:.9f}] {u}/s",
        ]
    print("\n".join(lines), file=sys.stdout)
    return 0
