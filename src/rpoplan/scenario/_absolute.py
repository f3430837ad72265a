"""The scenario's absolute inputs: ``epoch``, an absolute ``[target]``, ``[chaser]``, ``relative_frame``.

The orbits themselves are :mod:`rpoplan.orbits`'; this module reads the tables, builds the
:class:`Target` of the relative model from the target's osculating orbit and converts the
chaser's LVLH state to the scenario's length unit.
"""

from __future__ import annotations

import math
from typing import Any, Mapping


from .._errors import ScenarioError, suggest
from .._units import BODIES, LENGTH_UNITS
from ..dynamics import DYNAMICS
from ..orbits._keys import ABSOLUTE_KEYS, is_absolute
from ._objects import Target
from ._validate import check_keys, number, table

__all__ = ["parse_absolute"]

_TARGET_EXTRA = ("body", "mu", "dynamics")


def parse_absolute(d: Mapping[str, Any], unit: str):
    """(utc epoch or None, Orbits or None, Target or None, s0 or None) of a scenario document.

    Parameters
    ----------
    d : mapping
        The whole document.
    unit : str
        Its length unit.

    Returns
    -------
    tuple
    """
    if "epoch" in d:
        from ..orbits._epoch import parse_epoch

        utc = parse_epoch(d["epoch"], "epoch")
    else:
        utc = None
    tgt = table(d["target"], "target")
    chaser = table(d["chaser"], "chaser") if "chaser" in d else None
    frame = d.get("relative_frame", "curvilinear")
    if not is_absolute(tgt):
        if chaser is not None:
            raise ScenarioError("a [chaser] orbit needs the target's orbit too: give [target] as elements (a, e,"
                                " i_deg, …), an inertial state (frame, position, velocity) or a tle", field="chaser")
        if "relative_frame" in d:
            raise ScenarioError("relative_frame says which LVLH state a [chaser] orbit gives; it needs a [chaser]",
                                field="relative_frame")
        return utc, None, None, None
    if utc is None:
        raise ScenarioError("an absolute [target] (elements, a state or a TLE) needs the scenario's epoch: add"
                            " epoch = \"2026-12-15T12:00:00Z\" (UTC) at the top", field="epoch")
    from ..orbits._absolute import relative_state, resolve_orbits  # the orbits themselves: only when given

    check_keys(tgt, ABSOLUTE_KEYS + _TARGET_EXTRA, "target")
    if chaser is not None:
        check_keys(chaser, ABSOLUTE_KEYS, "chaser")
    body = tgt.get("body", "earth")
    if not isinstance(body, str) or body not in BODIES:
        raise ScenarioError(f"unknown body {body!r}{suggest(str(body), BODIES)}; known: {', '.join(BODIES)}",
                            field="target.body")
    mu, r_body = BODIES[body]
    if "mu" in tgt:
        mu = number(tgt["mu"], "target.mu")
        if mu <= 0:
            raise ScenarioError(f"mu must be > 0 m^3/s^2 (whatever the length unit), got {mu!r}", field="target.mu")
    orbits = resolve_orbits(tgt, chaser, utc, mu, r_body, body, frame)
    el = orbits.elements
    e = el["e"]
    dynamics = tgt.get("dynamics", "cw" if e == 0.0 else "yamanaka-ankersen")
    if not isinstance(dynamics, str) or dynamics not in DYNAMICS:
        raise ScenarioError(f"unknown dynamics {dynamics!r}{suggest(str(dynamics), DYNAMICS)}; use one of"
                            f" {', '.join(repr(k) for k in DYNAMICS)}", field="target.dynamics")
    if dynamics == "cw" and e > 0.0:
        raise ScenarioError(
            f"dynamics = \"cw\" needs a circular target, but this orbit's eccentricity is {e:.3g}: Clohessy–Wiltshire"
            " would be a silent approximation; use the Yamanaka–Ankersen model (dynamics = \"yamanaka-ankersen\","
            " the default for e > 0)", field="target.dynamics")
    a = el["a"]
    target = Target(omega=math.sqrt(mu / a**3), radius_m=a, body=body, eccentricity=e, mu=mu,
                    true_anomaly=el["nu"], epoch=0.0, dynamics=dynamics, inclination=el["i"], raan=el["raan"],
                    argument_of_perigee=el["argp"])
    s0 = None
    if orbits.chaser is not None:
        s0 = relative_state(orbits) / LENGTH_UNITS[unit]
        s0.setflags(write=False)
    return utc, orbits, target, s0
