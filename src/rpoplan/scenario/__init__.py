"""Scenarios: the validated description of a rendezvous problem, and its TOML format.

The second layer of rpoplan, above the dynamics: objects (:class:`Scenario`,
:class:`Burn`, :class:`Constraint`, :class:`Target`), the parser of the TOML
format with its extension tables (``[grid]``, ``[[path]]``, ``[glideslope]``,
``[dispersion]``, ``[[keep_out]]``, ``[safety]``), and safe reading of scenario files.  It imports nothing
from the layers above.
"""

from ._dispersion import Dispersion, parse_dispersion
from ._files import MAX_SCENARIO_BYTES, bundled_problems_dir, load_scenario, read_toml
from ._glideslope import GlideslopeProblem, parse_glideslope
from ._grid import MAX_GRID_COUNT, GridSpec, parse_grid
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
    time_label,
    wrap_angle,
)
from ._parse import EXTENSION_TABLES
from ._keep_out import MAX_HORIZON_REVS, KeepOutZone, SafetySpec, parse_keep_out, parse_safety
from ._path import MAX_PATH_SAMPLES, PathConstraint, parse_path

__all__ = [
    "ACCEL_KEYS", "ANGLE_KEYS", "AXES", "Burn", "CONSTRAINT_KEYS", "Constraint", "Dispersion", "EXTENSION_TABLES",
    "GlideslopeProblem", "KeepOutZone", "MAX_HORIZON_REVS", "SafetySpec", "parse_keep_out", "parse_safety", "GridSpec", "MAX_GRID_COUNT", "MAX_PATH_SAMPLES", "MAX_SCENARIO_BYTES",
    "PathConstraint", "STATE_KEYS", "Scenario", "Target", "bundled_problems_dir", "constraint_unit", "elevation_of",
    "elevation_row", "load_scenario", "parse_dispersion", "parse_glideslope", "parse_grid", "parse_path", "read_toml",
    "time_label", "wrap_angle",
]
