"""Standard files out: CCSDS OEM and OPM (502.0-B-3, KVN) and CSV of a plan.

* :func:`ephemerides` — the chaser per coast arc and the target, GCRF, from the two-body truth or the
  relative model.
* :func:`write_oem`, :func:`write_opm`, :func:`write_csv` — the files, written atomically.

See docs/orbits.md.
"""

from ._ephemeris import MAX_EPHEMERIS_LINES, SOURCES, Arc, Ephemerides, ephemerides
from ._write import write_csv, write_oem, write_opm

__all__ = ["MAX_EPHEMERIS_LINES", "SOURCES", "Arc", "Ephemerides", "ephemerides", "write_csv", "write_oem",
           "write_opm"]
