"""Input checks shared by every scenario-table parser.

Each raises :class:`rpoplan.ScenarioError` naming the field, the value (with
its type) and the fix, so all tables of a scenario file fail the same way.
The number checks (:func:`number`, :func:`positive`) live in :mod:`rpoplan._validate`,
below the dynamics and orbits layers that use them too.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from .._errors import ScenarioError, suggest
from .._validate import number, positive, type_name

__all__ = ["PHASE_RESOLUTION", "MAX_PHASE", "epoch", "type_name", "number", "positive", "string", "table", "check_keys", "exactly_one", "keys", "vec3", "event_time", "components", "max_dv"]


#: Finest orbital phase (rad) every epoch of a scenario must be resolved to.  A double holds the
#: phase a = ωt to ε·a (ε = 2⁻⁵²); the CW states of a plan are sums of sin a, cos a and a times
#: the state, so beyond that the plan's answer would depend on the last bits of ω and the epochs
#: (a 1e15-s epoch moves y by ~0.5 ft in the Dannemiller example) while its residuals look exact.
PHASE_RESOLUTION = 1e-9

#: Largest phase ω·|t| (from t = 0 and from the initial time) that meets :data:`PHASE_RESOLUTION`:
#: 1e-9 / 2⁻⁵² ≈ 4.5e6 rad, 7.2e5 revolutions (123 years at a 90-minute period).
MAX_PHASE = PHASE_RESOLUTION / 2.0**-52


def epoch(t: float, field: str, *, omega: float, t0: float = 0.0, what: str = "time") -> float:
    """Return the epoch ``t`` (s), or raise if its orbital phase is beyond :data:`MAX_PHASE`.

    Both ω|t| (the epoch as written) and ω|t − t0| (the span propagated from the initial
    time ``t0``) must be at most :data:`MAX_PHASE`, so that every phase is known to
    :data:`PHASE_RESOLUTION` rad in double precision.
    """
    frm, a = max((("from t = 0", omega * abs(t)), ("from the initial time", omega * abs(t - t0))),
                 key=lambda p: p[1])
    if not a <= MAX_PHASE:
        revs = a / (2.0 * math.pi)
        raise ScenarioError(
            f"{what} {t:.6g} s is {revs:.3g} revolutions {frm}: double precision resolves the orbital phase there"
            f" only to {a * 2.0**-52:.2g} rad (more than {PHASE_RESOLUTION:g} rad), so the CW solution would be"
            f" round-off; keep every epoch within {MAX_PHASE / (2.0 * math.pi):.3g} revolutions of t = 0 and of the"
            " initial time (measure times from the start of the plan)",
            field=field,
        )
    return t


def string(v: Any, field: str) -> str:
    if not isinstance(v, str) or not v.strip():
        raise ScenarioError(f"expected a non-empty string, got {v!r} ({type_name(v)})", field=field)
    return v


def table(v: Any, field: str) -> Mapping[str, Any]:
    if not isinstance(v, Mapping):
        raise ScenarioError(f"expected a table, got {v!r} ({type_name(v)})", field=field)
    return v


def check_keys(d: Mapping[str, Any], allowed, field: str, required=()) -> None:
    for k in d:
        if k not in allowed:
            raise ScenarioError(
                f"unknown key {k!r}{suggest(k, allowed)}; valid keys: {', '.join(allowed)}",
                field=f"{field}.{k}" if field else k,
            )
    for k in required:
        if k not in d:
            raise ScenarioError(f"missing required key {k!r}", field=f"{field}.{k}" if field else k)


def exactly_one(d: Mapping[str, Any], keys, field: str) -> str:
    present = [k for k in keys if k in d]
    if len(present) != 1:
        got = ", ".join(present) if present else "none"
        raise ScenarioError(f"give exactly one of {', '.join(keys)} (got {got})", field=field)
    return present[0]


def keys(d: Any, allowed, field: str, required=()) -> Mapping[str, Any]:
    check_keys(table(d, field), allowed, field, required)
    return d


def vec3(v: Any, field: str) -> np.ndarray:
    if not isinstance(v, list) or len(v) != 3:
        raise ScenarioError(f"expected 3 numbers [x, y, z], got {v!r}", field=field)
    out = np.array([number(x, f"{field}[{i}]") for i, x in enumerate(v)])
    out.setflags(write=False)
    return out


def event_time(v: Any, field: str, events: Mapping[str, float]) -> float:
    """An event name (→ its time) or a number of seconds."""
    if isinstance(v, str):
        if v not in events:
            raise ScenarioError(
                f"unknown event {v!r}{suggest(v, events)}; known events: {', '.join(events) or 'none'}"
                " (or give a time in seconds)",
                field=field,
            )
        return float(events[v])
    return number(v, field)


def max_dv(v: Any, field: str) -> float:
    """A burn's Δv cap: a finite number > 0 in the scenario's length unit per second, else a ScenarioError.

    Parameters
    ----------
    v : object
    field : str
        The field named in the error (``burns[k].max_dv``, ``grid.max_dv``).

    Returns
    -------
    cap : float
        The largest ‖Δv‖ allowed, length unit/s.
    """
    return positive(v, field, "(length unit/s)")


def components(v: Any, field: str) -> tuple[int, ...]:
    """A non-empty list of distinct axes from x, y, z → sorted indices (0, 1, 2)."""
    from ._objects import AXES

    if not isinstance(v, list) or not v:
        raise ScenarioError(f"expected a non-empty list of axes from x, y, z, got {v!r}", field=field)
    idx: list[int] = []
    for c in v:
        if c not in AXES:
            raise ScenarioError(f"unknown component {c!r}{suggest(str(c), AXES)}; use x, y or z", field=field)
        if AXES.index(c) in idx:
            raise ScenarioError(f"component {c!r} listed twice", field=field)
        idx.append(AXES.index(c))
    return tuple(sorted(idx))
