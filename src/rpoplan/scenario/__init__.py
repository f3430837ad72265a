"""Scenarios: the validated description of a rendezvous problem, and its TOML format.

The second layer of rpoplan, above the dynamics: objects (:class:`Scenario`,
:class:`Burn`, :class:`Constraint`, :class:`Target`), the parser of the TOML
format with its extension tables (``[grid]``, ``[[path]]``, ``[glideslope]``,
``[dispersion]``, ``[[keep_out]]``, ``[safety]``), and safe reading of scenario files.  It imports nothing
from the layers above.
"""

from .._lazy import lazy_getattr
from ._files import MAX_SCENARIO_BYTES, bundled_problems_dir, load_scenario, read_toml
from ._objects import (
    ACCEL_KEYS,
    ANGLE_KEYS,
    AXES,
    CONSTRAINT_KEYS,
    STATE_KEYS,
    Burn,
    Constraint,
    Scenario,
    Target,
    constraint_unit,
    elevation_of,
    elevation_row,
    horizon_end,
    time_label,
    wrap_angle,
)
from ._parse import EXTENSION_TABLES

# The extension tables' objects are imported when first used (a scenario without the table never needs them):
# a plain `rpoplan solve` process does not pay for the error models, the glideslope problem or the zones.
_LAZY = {
    "Dispersion": "._dispersion", "parse_dispersion": "._dispersion",
    "GlideslopeProblem": "._glideslope", "parse_glideslope": "._glideslope",
    "MAX_GRID_COUNT": "._grid", "GridSpec": "._grid", "parse_grid": "._grid",
    "MAX_HORIZON_REVS": "._keep_out", "KeepOutZone": "._keep_out", "SafetySpec": "._keep_out",
    "parse_keep_out": "._keep_out", "parse_safety": "._keep_out",
    "MAX_PATH_SAMPLES": "._path", "PathConstraint": "._path", "parse_path": "._path",
}


__getattr__ = lazy_getattr(__name__, _LAZY)


__all__ = [
    "ACCEL_KEYS", "ANGLE_KEYS", "AXES", "Burn", "CONSTRAINT_KEYS", "Constraint", "Dispersion", "EXTENSION_TABLES",
    "GlideslopeProblem", "KeepOutZone", "MAX_HORIZON_REVS", "SafetySpec", "parse_keep_out", "parse_safety", "GridSpec", "MAX_GRID_COUNT", "MAX_PATH_SAMPLES", "MAX_SCENARIO_BYTES",
    "PathConstraint", "STATE_KEYS", "Scenario", "Target", "bundled_problems_dir", "constraint_unit", "elevation_of",
    "elevation_row", "horizon_end", "load_scenario", "parse_dispersion", "parse_glideslope", "parse_grid", "parse_path", "read_toml",
    "time_label", "wrap_angle",
]
