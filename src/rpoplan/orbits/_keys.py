"""The keys of an absolute ``[target]`` or ``[chaser]`` table, and the test that a table is absolute.

Apart from the orbits themselves, so that reading a scenario with a relative target imports none of them.
"""

from __future__ import annotations

from typing import Any, Mapping

__all__ = ["ELEMENT_KEYS", "STATE_KEYS", "ABSOLUTE_KEYS", "is_absolute"]

_ANGLES = ("i", "raan", "argp")
_ANOMALY = ("true_anomaly", "mean_anomaly")
#: Keys of an absolute [target] or [chaser] (besides ``body``/``mu``/``dynamics`` of the target).
ELEMENT_KEYS = ("a", "e") + tuple(k + s for k in _ANGLES + _ANOMALY for s in ("", "_deg"))
STATE_KEYS = ("frame", "position", "velocity")
ABSOLUTE_KEYS = ELEMENT_KEYS + STATE_KEYS + ("tle",)
#: Keys that say a table is absolute.  The anomalies in degrees and the orientation in degrees (i_deg, raan_deg,
#: argp_deg: what the J2 models and a perturbed truth need) are shared with the relative [target].
_MARKERS = ("a", "e", "i", "raan", "argp", "mean_anomaly") + STATE_KEYS + ("tle",)


def is_absolute(table: Mapping[str, Any]) -> bool:
    """Whether a [target] table gives an absolute orbit (elements, a state or a TLE).

    Parameters
    ----------
    table : mapping
        The ``[target]`` table as read.

    Returns
    -------
    bool
        True when it has any of the element, state or TLE keys.
    """
    return any(k in table for k in _MARKERS)
