"""UTC epochs: ISO 8601 strings ↔ aware datetimes, and seconds from a scenario's epoch.

A scenario's ``epoch`` is UTC; its event times stay seconds from it.  Times are printed to the
microsecond (a datetime's resolution, 7.5 mm along a LEO orbit).  Leap seconds: none has been
inserted since 2017-01-01 (TAI − UTC = 37 s, IERS Bulletin C); a span across a future leap second
would be off by that second, and seconds from the epoch are SI seconds of UTC between such events.
"""

from __future__ import annotations

import datetime as _dt
import math
import re

from .._errors import ScenarioError

__all__ = ["parse_epoch", "format_utc"]

_ISO = re.compile(r"^(\d{4})-(\d{2})-(\d{2})[T ](\d{2}):(\d{2}):(\d{2}(?:\.\d+)?)(Z|[+-]\d{2}:?\d{2})?$")


def parse_epoch(value, field: str = "epoch") -> _dt.datetime:
    """An ISO 8601 UTC epoch (``2026-12-15T12:00:00Z``; an explicit offset is converted) → an aware datetime.

    Parameters
    ----------
    value : str or datetime.datetime
        The epoch; a TOML datetime arrives as a datetime (naive: taken as UTC).
    field : str
        Named in the error.

    Returns
    -------
    datetime.datetime
        Timezone-aware, UTC.
    """
    if isinstance(value, _dt.datetime):
        d = value if value.tzinfo else value.replace(tzinfo=_dt.timezone.utc)
        return d.astimezone(_dt.timezone.utc)
    if not isinstance(value, str) or not _ISO.match(value.strip()):
        raise ScenarioError(
            f"epoch {value!r} is not an ISO 8601 UTC time; write e.g. \"2026-12-15T12:00:00Z\"", field=field)
    text = value.strip()
    if text.endswith("Z"):
        text = text[:-1] + "+00:00"
    frac = re.search(r"\.(\d+)", text)
    if frac and len(frac.group(1)) > 6:  # datetime keeps microseconds
        text = text.replace(frac.group(0), "." + frac.group(1)[:6], 1)
    try:
        d = _dt.datetime.fromisoformat(text)
    except ValueError as exc:
        raise ScenarioError(f"epoch {value!r} does not parse ({exc}); write e.g. \"2026-12-15T12:00:00Z\"",
                            field=field) from None
    if d.tzinfo is None:
        d = d.replace(tzinfo=_dt.timezone.utc)
    return d.astimezone(_dt.timezone.utc)


def format_utc(epoch: _dt.datetime, seconds: float = 0.0, *, z: bool = True, digits: int = 6) -> str:
    """``YYYY-MM-DDThh:mm:ss.ffffffZ`` of the instant ``seconds`` after ``epoch`` (CCSDS wants no ``Z``).

    ``digits`` decimals of the second: beyond 6 (a datetime's microseconds) the fraction comes from the float
    ``seconds`` itself, so an ephemeris line's epoch is the sample's time to ~1e-12 s (8e-12 km at LEO speed).

    Parameters
    ----------
    epoch : datetime.datetime
        The scenario's UTC epoch (t = 0).
    seconds : float
        Offset from ``epoch``, s.
    z : bool
        End with ``Z`` (False for CCSDS files).
    digits : int
        Decimals of the second (0: none).

    Returns
    -------
    text : str
        The ISO 8601 UTC instant.
    """
    whole = math.floor(seconds)
    frac = round((seconds - whole) + epoch.microsecond * 1e-6, digits)
    if frac >= 1.0:
        whole, frac = whole + 1, frac - 1.0
    d = epoch.replace(microsecond=0) + _dt.timedelta(seconds=whole)
    s = d.strftime("%Y-%m-%dT%H:%M:%S") + (f"{frac:.{digits}f}"[1:] if digits > 0 else "")
    return s + "Z" if z else s


def epoch_line(epoch: _dt.datetime, events) -> str:
    """The text line that gives seconds their UTC: ``epoch t = 0: … (UTC); burns at NAME utc, …``.

    Parameters
    ----------
    epoch : datetime
        The scenario's epoch (t = 0).
    events : iterable of (str, float)
        Burn names and their times in seconds from the epoch.

    Returns
    -------
    str
    """
    return (f"epoch t = 0: {format_utc(epoch)} (UTC); burns at "
            + ", ".join(f"{name} {format_utc(epoch, t)}" for name, t in events))

