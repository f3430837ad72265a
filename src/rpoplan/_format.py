"""Number formatting shared by the text output and the reports.

Significant figures, not fixed decimals: a burn of 0.00403 km/s must not
print as ``0.0040``.  Negative zero never prints as ``-0``.
"""

from __future__ import annotations

import math

__all__ = ["sig", "fixed"]


def sig(v, digits: int = 6, width: int = 0) -> str:
    """``v`` with ``digits`` significant figures (``-0`` printed as ``0``), right-aligned in ``width``."""
    x = float(v)
    if x == 0.0:
        x = 0.0  # drops the sign of -0.0
    s = f"{x:.{digits}g}" if math.isfinite(x) else str(x)
    return s.rjust(width) if width else s


def fixed(v, decimals: int = 4, width: int = 0) -> str:
    """``v`` with ``decimals`` decimals; a value that rounds to zero prints without a sign (never ``-0.0000``)."""
    x = float(v)
    if not math.isfinite(x):
        return str(x).rjust(width) if width else str(x)
    s = f"{x:.{decimals}f}"
    if s.startswith("-") and float(s) == 0.0:
        s = s[1:]
    return s.rjust(width) if width else s
