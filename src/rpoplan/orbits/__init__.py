"""Real orbits: epochs, orbital elements, inertial frames, TLEs, and the relative frames of inertial states.

* :func:`inertial_to_lvlh`, :func:`lvlh_to_inertial`, :func:`inertial_to_ric`, :func:`ric_to_inertial`,
  :func:`frame_axes` — the papers' LVLH (curvilinear or rectilinear), RIC/Hill, CCSDS RSW/RTN and TNW.

See docs/orbits.md.
"""

from ._frames import (
    AXES_FRAMES,
    RELATIVE_FRAMES,
    frame_axes,
    inertial_to_lvlh,
    inertial_to_ric,
    lvlh_to_inertial,
    ric_to_inertial,
)

__all__ = [
    "AXES_FRAMES",
    "RELATIVE_FRAMES",
    "frame_axes",
    "inertial_to_lvlh",
    "inertial_to_ric",
    "lvlh_to_inertial",
    "ric_to_inertial",
]
