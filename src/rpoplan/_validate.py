"""The number checks every layer shares: what counts as a number, a finite one, a positive one.

:func:`real` and :func:`whole` hold the one test of what is a number (a bool is not, numpy
scalars are); :func:`number` and :func:`positive` raise :class:`rpoplan.ScenarioError` naming the
field, the value (with its type) and the fix; :func:`real_in` and :func:`whole_at_least` check a
range and name it.  A check whose message says more (the fix of one parameter) keeps its message
and asks :func:`real`, :func:`whole` or :func:`finite_positive`.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from ._errors import ScenarioError

__all__ = ["type_name", "real", "whole", "finite_positive", "number", "positive", "real_in", "whole_at_least"]


def type_name(v: Any) -> str:
    """The name of ``v``'s type, for messages (``'1000' (str)``)."""
    return type(v).__name__


def real(v: Any) -> float | None:
    """``v`` as a float if it is a real number, else None.

    Parameters
    ----------
    v : object

    Returns
    -------
    x : float or None
        None for a bool (a TOML ``true``; Python's bool is an int) or a non-number; numpy
        scalars are numbers.  Not necessarily finite: an integer beyond double range is ±inf.
    """
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real):
        return None
    try:
        return float(v)
    except OverflowError:  # an integer beyond double range (e.g. a TOML 10**400); copysign would overflow too
        return math.inf if v > 0 else -math.inf


def whole(v: Any) -> int | None:
    """``v`` as an int if it is an integer (Python's or numpy's, not a bool), else None.

    Parameters
    ----------
    v : object

    Returns
    -------
    n : int or None
    """
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        return None
    return int(v)


def finite_positive(v: Any) -> float | None:
    """``v`` as a float if it is a finite real number > 0, else None (for a check with its own message).

    Parameters
    ----------
    v : object

    Returns
    -------
    x : float or None
    """
    x = real(v)
    return x if x is not None and math.isfinite(x) and x > 0.0 else None


def number(v: Any, field: str) -> float:
    """A finite real number as a float, else a ScenarioError naming the field.

    Parameters
    ----------
    v : object
    field : str
        The field named in the error.

    Returns
    -------
    x : float
    """
    x = real(v)
    if x is None:
        raise ScenarioError(f"expected a number, got {v!r} ({type_name(v)})", field=field)
    if not math.isfinite(x):
        if isinstance(v, numbers.Integral):  # only an integer beyond double range converts to ±inf
            raise ScenarioError(f"must be finite, got an integer of {len(str(abs(v)))} digits", field=field)
        raise ScenarioError(f"must be finite, got {x!r}", field=field)
    return x


def positive(v: Any, field: str, unit: str) -> float:
    """A finite number > 0 (in ``unit``, named in the message), else a ScenarioError naming the field.

    Parameters
    ----------
    v : object
    field : str
        The field named in the error.
    unit : str
        The unit the number is in.

    Returns
    -------
    x : float
    """
    x = number(v, field)
    if x <= 0.0:
        raise ScenarioError(f"must be > 0 {unit}, got {x!r}", field=field)
    return x


def real_in(v: Any, field: str, lo: float, hi: float, *, lo_open: bool = False, fix: str = "") -> float:
    """A finite real number in [lo, hi] (or (lo, hi]), else a ScenarioError naming the field and the range.

    Parameters
    ----------
    v : object
    field : str
        The field, named in the error and its message.
    lo, hi : float
        The bounds; ``hi`` may be inf (the number must still be finite).
    lo_open : bool, optional
        Exclude ``lo`` itself.
    fix : str, optional
        Appended to the message (the fix, starting with its separator).

    Returns
    -------
    x : float
    """
    x = real(v)
    if x is None or not (math.isfinite(x) and (x > lo if lo_open else x >= lo) and x <= hi):
        lo_s = f"> {lo:g}" if lo_open else f"≥ {lo:g}"
        hi_s = "finite" if hi == math.inf else f"≤ {hi:g}"
        raise ScenarioError(f"{field} must be a number {lo_s} and {hi_s}, got {v!r}{fix}", field=field)
    return x


def whole_at_least(v: Any, field: str, minimum: int) -> int:
    """An integer ≥ ``minimum`` (not a bool), else a ScenarioError naming the field and the minimum.

    Parameters
    ----------
    v : object
    field : str
        The field, named in the error and its message.
    minimum : int

    Returns
    -------
    n : int
    """
    n = whole(v)
    if n is None or n < minimum:
        raise ScenarioError(f"{field} must be a whole number ≥ {minimum}, got {v!r}", field=field)
    return n
