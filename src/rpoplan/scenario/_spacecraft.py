"""The ``[spacecraft]`` table: the chaser's physical parameters an OPM with maneuvers carries.

CCSDS 502.0-B-3 asks for the spacecraft parameters whenever an OPM has maneuvers; rpoplan needs
none of them, so every key is optional with a documented default (docs/orbits.md):

==================  ==========  =======  =============================================
key                 unit        default  meaning
==================  ==========  =======  =============================================
``mass``            kg          1000     mass at the initial time (``MASS``)
``isp``             s           300      specific impulse: ``MAN_DELTA_MASS`` by the rocket equation
``solar_rad_area``  m²          0        ``SOLAR_RAD_AREA`` (0: not modelled)
``solar_rad_coeff`` –           0        ``SOLAR_RAD_COEFF``
``drag_area``       m²          0        ``DRAG_AREA`` (0: not modelled)
``drag_coeff``      –           0        ``DRAG_COEFF``
``name``            –           CHASER   the chaser's ``OBJECT_NAME``
==================  ==========  =======  =============================================
"""

from __future__ import annotations

from typing import Any

from .._errors import ScenarioError
from ._validate import check_keys, number, string, table

__all__ = ["SPACECRAFT_DEFAULTS", "parse_spacecraft"]

#: Defaults of every key (what an OPM carries without a [spacecraft] table).
SPACECRAFT_DEFAULTS = {"mass": 1000.0, "isp": 300.0, "solar_rad_area": 0.0, "solar_rad_coeff": 0.0,
                       "drag_area": 0.0, "drag_coeff": 0.0, "name": "CHASER"}


def parse_spacecraft(raw: Any, *, field: str = "spacecraft") -> dict:
    """Validate ``[spacecraft]``; returns every key, defaults filled in."""
    t = table(raw, field)
    check_keys(t, tuple(SPACECRAFT_DEFAULTS), field)
    out = dict(SPACECRAFT_DEFAULTS)
    for k, v in t.items():
        f = f"{field}.{k}"
        if k == "name":
            out[k] = string(v, f)
            continue
        x = number(v, f)
        if x < 0 or (k in ("mass", "isp") and x == 0):
            raise ScenarioError(f"{k} must be {'> 0' if k in ('mass', 'isp') else '>= 0'}, got {x!r}", field=f)
        out[k] = x
    return out
