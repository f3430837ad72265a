"""Number formatting shared by the text output and the reports.

Significant figures, not fixed decimals: a burn of 0.00403 km/s must not
print as ``0.0040``.  Negative zero never prints as ``-0``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["sig", "fixed", "json_safe"]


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


def json_safe(v):
    """``v`` as strict JSON: arrays and numpy scalars as Python lists and numbers, every non-finite float as None.

    Strict JSON has no NaN or Infinity; a statistic that does not exist (no samples) is null.
    """
    if isinstance(v, dict):
        return {k: json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [json_safe(x) for x in v]
    if isinstance(v, np.ndarray):
        return json_safe(v.tolist())
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(v) else None
    return v

