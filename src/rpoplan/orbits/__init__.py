"""Real orbits: epochs, orbital elements, inertial frames, TLEs, and the relative frames of inertial states.

* :func:`inertial_to_lvlh`, :func:`lvlh_to_inertial`, :func:`inertial_to_ric`, :func:`ric_to_inertial`,
  :func:`frame_axes` — the papers' LVLH (curvilinear or rectilinear), RIC/Hill, CCSDS RSW/RTN and TNW.
* :func:`elements_to_state`, :func:`state_to_elements` — Keplerian elements (Vallado's COE2RV, RV2COE).
* :func:`to_gcrf` — GCRF, EME2000 (frame bias) and TEME (Skyfield) states to GCRF.
* :func:`tle_state` — a TLE's TEME state at an epoch by SGP4 (the ``orbits`` extra).
* :func:`parse_epoch`, :func:`format_utc` — UTC epochs.
* :class:`Orbits` — the absolute orbits behind a scenario (``Scenario.orbits``).

See docs/orbits.md.
"""

from .._lazy import lazy_getattr

# Imported when first used: a scenario with a relative target reads only the keys (._keys).
__getattr__ = lazy_getattr(__name__, {
    "Orbits": "._absolute",
    **dict.fromkeys(("elements_to_state", "state_to_elements"), "._elements"),
    **dict.fromkeys(("format_utc", "parse_epoch"), "._epoch"),
    **dict.fromkeys(("AXES_FRAMES", "RELATIVE_FRAMES", "frame_axes", "inertial_to_lvlh", "inertial_to_ric",
                     "lvlh_to_inertial", "ric_to_inertial"), "._frames"),
    **dict.fromkeys(("INERTIAL_FRAMES", "to_gcrf"), "._inertial"),
    "tle_state": "._tle",
})

__all__ = [
    "AXES_FRAMES",
    "INERTIAL_FRAMES",
    "Orbits",
    "RELATIVE_FRAMES",
    "elements_to_state",
    "format_utc",
    "frame_axes",
    "inertial_to_lvlh",
    "inertial_to_ric",
    "lvlh_to_inertial",
    "parse_epoch",
    "ric_to_inertial",
    "state_to_elements",
    "tle_state",
    "to_gcrf",
]
