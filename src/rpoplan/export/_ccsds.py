"""CCSDS Orbit Data Messages in KVN: OEM and OPM, version 3.0 (CCSDS 502.0-B-3, 2023).

OEM (§5): the header (``CCSDS_OEM_VERS``, ``CREATION_DATE``, ``ORIGINATOR``), then per segment
``META_START`` … ``META_STOP`` with the mandatory ``OBJECT_NAME``, ``OBJECT_ID``, ``CENTER_NAME``,
``REF_FRAME``, ``TIME_SYSTEM``, ``START_TIME``, ``STOP_TIME``, then the ephemeris lines
``epoch X Y Z X_DOT Y_DOT Z_DOT`` (km, km/s).  The chaser has one segment per coast arc (a burn ends
one and starts the next at the same epoch, so no reader interpolates across an impulse); the target
one segment.  Comments say which trajectory (two-body truth or the relative model) the states are.

OPM (§3): header, metadata (no META_START in an OPM), the state vector at the initial time, the
osculating Keplerian elements with ``GM``, the spacecraft parameters (required with maneuvers:
``MASS``, ``SOLAR_RAD_AREA``, ``SOLAR_RAD_COEFF``, ``DRAG_AREA``, ``DRAG_COEFF``) and one maneuver
block per impulse: ``MAN_EPOCH_IGNITION``, ``MAN_DURATION = 0`` (impulsive), ``MAN_DELTA_MASS``
(≤ 0, by the rocket equation with the specific impulse), ``MAN_REF_FRAME`` (``RSW`` or ``TNW`` of the
chaser's own pre-burn state), ``MAN_DV_1..3`` (km/s).

Epochs are UTC, ``YYYY-MM-DDThh:mm:ss.ffffff``; numbers carry 16 significant digits; every line is
at most 254 characters (checked).
"""

from __future__ import annotations

import datetime as _dt
import math

import numpy as np

from .._errors import ScenarioError
from .._version import __version__
from ..orbits import frame_axes
from ..orbits._epoch import format_utc
from ..orbits._elements import state_to_elements

__all__ = ["oem_text", "opm_text", "MAN_FRAMES", "MAX_LINE"]

#: Longest KVN line the standard allows (502.0-B-3, §7.4.3 "KVN lines shall not exceed 254 characters").
MAX_LINE = 254

#: Maneuver frames an OPM may carry here.
MAN_FRAMES = ("RSW", "TNW")

#: Standard gravity, m/s² (the rocket equation's g₀; CGPM 1901).
G0 = 9.80665


#: Decimals of the second in an epoch: 1e-12 s, below the 1e-9-km resolution the states carry at 7.7 km/s.
EPOCH_DIGITS = 12


def _utc(ep, t, z=False):
    return format_utc(ep, t, z=False, digits=EPOCH_DIGITS)


def _n(v: float) -> str:
    return f"{v: .15e}"


def _kv(key: str, value) -> str:
    return f"{key:<20s} = {value}"


def _check(lines: list[str]) -> str:
    for ln in lines:
        if len(ln) > MAX_LINE:  # cannot happen with these formats; a guard, not a fix
            raise ScenarioError(f"a KVN line is {len(ln)} characters, beyond {MAX_LINE}", field="export")
    return "\n".join(lines) + "\n"


def _header(kind: str, created: _dt.datetime, comments) -> list[str]:
    out = [_kv(f"CCSDS_{kind}_VERS", "3.0")]
    out += [f"COMMENT {c}" for c in comments]
    out += [_kv("CREATION_DATE", created.strftime("%Y-%m-%dT%H:%M:%S")), _kv("ORIGINATOR", "rpoplan"), ""]
    return out


def _source_comment(eph) -> str:
    if eph.source == "truth":
        return ("states: the plan flown in the two-body truth model (central gravity, mu of the scenario) from the"
                " chaser's inertial state; impulses along the " + eph.frame + " LVLH axes of rpoplan verify")
    return ("states: the relative model's trajectory (" + eph.model + ") mapped to inertial about the target's"
            " two-body orbit (" + eph.frame + " LVLH); not a two-body trajectory")


def oem_text(sc, eph, ids: dict, created: _dt.datetime, notes=()) -> str:
    """The OEM of a plan's ephemerides (:func:`rpoplan.export._ephemeris.ephemerides`).

    Parameters
    ----------
    sc : Scenario
    eph : Ephemerides
    ids : dict
        ``{"chaser": (name, id), "target": (name, id)}``.
    created : datetime.datetime
        CREATION_DATE (UTC).
    notes : sequence of str
        Further header comments.

    Returns
    -------
    str
    """
    ep = sc.orbits.epoch
    lines = _header("OEM", created, [f"rpoplan {__version__}: {sc.name}", _source_comment(eph), *notes])

    def segment(who, times, X, comment):
        name, oid = ids[who]
        seg = ["META_START", _kv("OBJECT_NAME", name), _kv("OBJECT_ID", oid), _kv("CENTER_NAME", "EARTH"),
               _kv("REF_FRAME", "GCRF"), _kv("TIME_SYSTEM", "UTC"),
               _kv("START_TIME", _utc(ep, times[0], z=False)), _kv("STOP_TIME", _utc(ep, times[-1], z=False)),
               "META_STOP", "", f"COMMENT {comment}"]
        seg += [_utc(ep, t, z=False) + " " + " ".join(_n(v) for v in x) for t, x in zip(times, X)]
        return seg + [""]

    at = {b.time: b.name for b in sc.burns}
    for k, arc in enumerate(eph.arcs):
        t = arc.times[0]
        first = f"after burn {at[t]}" if t in at else "from the initial state"
        lines += segment("chaser", arc.times, arc.inertial, f"coast arc {k + 1} of {len(eph.arcs)}, {first}")
    lines += segment("target", eph.target_times, eph.target, "the target's two-body orbit")
    return _check(lines)


def opm_text(sc, plan, eph, ids: dict, created: _dt.datetime, spacecraft: dict, man_frame: str = "RSW",
             notes=()) -> str:
    """The OPM of a plan: the chaser's initial state and elements and one maneuver block per burn.

    Parameters
    ----------
    sc : Scenario
    plan : Plan
    eph : Ephemerides
    ids : dict
    created : datetime.datetime
    spacecraft : dict
        ``mass`` (kg), ``isp`` (s), ``solar_rad_area``, ``drag_area`` (m²), ``solar_rad_coeff``, ``drag_coeff``.
    man_frame : {"RSW", "TNW"}
    notes : sequence of str
        Further header comments.

    Returns
    -------
    str
    """
    if man_frame not in MAN_FRAMES:
        raise ScenarioError(f"unknown maneuver frame {man_frame!r}; use RSW or TNW", field="man_frame")
    o = sc.orbits
    ep = o.epoch
    X0 = o.chaser / 1000.0
    mu_km = sc.target.mu * 1e-9
    el = state_to_elements(X0, mu_km, field="chaser")
    name, oid = ids["chaser"]
    lines = _header("OPM", created, [f"rpoplan {__version__}: {sc.name}", _source_comment(eph), *notes])
    lines += [_kv("OBJECT_NAME", name), _kv("OBJECT_ID", oid), _kv("CENTER_NAME", "EARTH"), _kv("REF_FRAME", "GCRF"),
              _kv("TIME_SYSTEM", "UTC"), ""]
    lines += ["COMMENT state vector at the initial time (before any burn), km and km/s",
              _kv("EPOCH", _utc(ep, sc.t0, z=False))]
    lines += [_kv(k, _n(v)) for k, v in zip(("X", "Y", "Z", "X_DOT", "Y_DOT", "Z_DOT"), X0)]
    lines += ["", "COMMENT osculating Keplerian elements (two-body, GCRF)",
              _kv("SEMI_MAJOR_AXIS", _n(el["a"])), _kv("ECCENTRICITY", _n(el["e"])),
              _kv("INCLINATION", _n(math.degrees(el["i"]))), _kv("RA_OF_ASC_NODE", _n(math.degrees(el["raan"]))),
              _kv("ARG_OF_PERICENTER", _n(math.degrees(el["argp"]))), _kv("TRUE_ANOMALY", _n(math.degrees(el["nu"]))),
              _kv("GM", _n(mu_km)), ""]
    m = float(spacecraft["mass"])
    lines += ["COMMENT spacecraft parameters (rpoplan's [spacecraft] table, documented defaults)",
              _kv("MASS", _n(m)), _kv("SOLAR_RAD_AREA", _n(spacecraft["solar_rad_area"])),
              _kv("SOLAR_RAD_COEFF", _n(spacecraft["solar_rad_coeff"])), _kv("DRAG_AREA", _n(spacecraft["drag_area"])),
              _kv("DRAG_COEFF", _n(spacecraft["drag_coeff"])), ""]
    ve = spacecraft["isp"] * G0 / 1000.0  # exhaust speed, km/s
    for b, X, dvi in zip(plan.burns, eph.pre_burn, eph.dv_inertial):
        M = frame_axes(man_frame, X)
        d = M @ dvi
        dm = -m * -math.expm1(-float(np.linalg.norm(dvi)) / ve)  # rocket equation, ≤ 0
        m += dm
        lines += [f"COMMENT burn {b.name} (impulsive), in the chaser's {man_frame} frame at ignition",
                  _kv("MAN_EPOCH_IGNITION", _utc(ep, b.time, z=False)), _kv("MAN_DURATION", _n(0.0)),
                  _kv("MAN_DELTA_MASS", _n(dm)), _kv("MAN_REF_FRAME", man_frame),
                  _kv("MAN_DV_1", _n(d[0])), _kv("MAN_DV_2", _n(d[1])), _kv("MAN_DV_3", _n(d[2])), ""]
    return _check(lines)
