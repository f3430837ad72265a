"""The ``[[keep_out]]`` and ``[safety]`` scenario tables: zones the chaser must stay out of, and abort safety.

A keep-out zone is the inside of an ellipsoid fixed in the LVLH frame::

    [[keep_out]]
    name = "keep-out sphere"
    radius = 200.0                 # a sphere; or semi_axes = [a, b, c]
    centre = [0.0, 0.0, 0.0]       # default: the target
    axes = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]   # optional: its principal axes (rows, orthonormal) in LVLH
    from = "DV1"                   # optional interval (event names or s); default: the whole plan
    to = "DV3"

A point r is outside when q(r) = ‖A (r − c)‖ ≥ 1, A = diag(1/a, 1/b, 1/c) U
(U the rows of ``axes``).  Passive abort safety (``[safety]``) asks that the
free drift after each missed burn stay outside the zones::

    [safety]
    horizon_revolutions = 1.0      # or horizon = <s>
    after_burns = false            # also the drift from just after each burn (the later ones missed)
    enforce = false                # the convex methods enforce it (separating half-spaces)
    zones = ["keep-out sphere"]    # default: every [[keep_out]] zone
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from .._errors import ScenarioError, suggest
from ._validate import event_time, keys, number, string, vec3

__all__ = ["KeepOutZone", "SafetySpec", "parse_keep_out", "parse_safety"]

_ZONE_KEYS = ("name", "radius", "semi_axes", "centre", "axes", "from", "to")
_SAFETY_KEYS = ("horizon_revolutions", "horizon", "after_burns", "enforce", "zones")
# Largest departure of the given axes from orthonormality (‖U Uᵀ − I‖ entrywise).
_ORTHO_TOL = 1e-9
#: Longest abort drift, revolutions of the target (a longer one leaves the linear model's validity).
MAX_HORIZON_REVS = 20.0


@dataclass(frozen=True, eq=False)
class KeepOutZone:
    """An ellipsoidal keep-out zone fixed in LVLH (module docstring).

    Attributes
    ----------
    label : str
    centre : ndarray (3,)
        c, length unit.
    semi_axes : ndarray (3,)
        a, b, c > 0, length unit, along the rows of ``axes``.
    axes : ndarray (3, 3)
        U: its rows are the principal axes in LVLH (orthonormal).
    start, end : float or None
        The interval it holds on, s (None: the plan's start or end).
    """

    label: str
    centre: np.ndarray
    semi_axes: np.ndarray
    axes: np.ndarray
    start: float | None = None
    end: float | None = None

    @property
    def matrix(self) -> np.ndarray:
        """A = diag(1/semi_axes) U: the zone is ‖A (r − c)‖ < 1."""
        return self.axes / self.semi_axes[:, None]

    @property
    def size(self) -> float:
        """The smallest semi-axis (length unit): the scale of the zone's margins."""
        return float(self.semi_axes.min())

    def factor(self, r) -> np.ndarray:
        """q(r) = ‖A (r − c)‖ for positions (..., 3): < 1 inside (dimensionless).

        Parameters
        ----------
        r : array_like, shape (..., 3)
            LVLH positions, length unit.

        Returns
        -------
        q : ndarray, shape (...)
            The zone's scaled distance ‖A (r − c)‖ at each position: < 1 inside, 1 on the boundary.
        """
        d = (np.asarray(r, dtype=float) - self.centre) @ self.matrix.T
        return np.sqrt(np.einsum("...i,...i->...", d, d))

    def interval(self, t0: float, t_end: float) -> tuple[float, float]:
        """The epochs it holds on within a plan from t0 to t_end, s.

        Parameters
        ----------
        t0, t_end : float
            The plan's first and last epoch, s.

        Returns
        -------
        start, end : float
            The zone's active window clipped to [t0, t_end], s (start > end when the windows do not meet).
        """
        a = t0 if self.start is None else max(t0, self.start)
        b = t_end if self.end is None else min(t_end, self.end)
        return a, b


@dataclass(frozen=True)
class SafetySpec:
    """Passive abort safety: the drifts to check (module docstring).

    Attributes
    ----------
    horizon : float
        Length of each free drift, s.
    after_burns : bool
        Also the drift from just after each burn.
    enforce : bool
        The convex methods enforce it.
    zones : tuple of str or None
        The zones' labels (None: every zone).
    """

    horizon: float
    after_burns: bool = False
    enforce: bool = False
    zones: tuple[str, ...] | None = None


def _boolean(v: Any, field: str) -> bool:
    if not isinstance(v, bool):
        raise ScenarioError(f"expected true or false, got {v!r}", field=field)
    return v


def parse_keep_out(raw: Any, *, events: Mapping[str, float], t0: float,
                   field: str = "keep_out") -> tuple[KeepOutZone, ...]:
    """Validate a ``[[keep_out]]`` array of tables (module docstring).

    Parameters
    ----------
    raw : list of mapping, or mapping
    events : mapping of str to float
        Burn name → epoch, s (for ``from``/``to`` given as names).
    t0 : float
        The initial epoch, s.
    field : str

    Returns
    -------
    zones : tuple of KeepOutZone
        Distinct labels, lengths in the scenario's unit.

    Raises
    ------
    ScenarioError
        Not an array of tables, unknown keys, not exactly one of radius and semi_axes, a non-positive size,
        axes that are not orthonormal, an empty interval, or a duplicate name.
    """
    if isinstance(raw, Mapping):
        raw = [raw]
    if not isinstance(raw, list):
        raise ScenarioError("expected an array of tables: write each zone as [[keep_out]]", field=field)
    out: list[KeepOutZone] = []
    for i, z in enumerate(raw):
        f = f"{field}[{i}]"
        z = keys(z, _ZONE_KEYS, f)
        name = string(z.get("name", f"keep_out{i}"), f"{f}.name")
        if any(o.label == name for o in out):
            raise ScenarioError(f"duplicate keep-out zone {name!r}; give it a distinct name", field=f"{f}.name")
        if ("radius" in z) == ("semi_axes" in z):
            raise ScenarioError("give exactly one of radius = <length> (a sphere) or semi_axes = [a, b, c]", field=f)
        if "radius" in z:
            r = number(z["radius"], f"{f}.radius")
            sa, sf = np.array([r, r, r]), f"{f}.radius"
        else:
            sa, sf = vec3(z["semi_axes"], f"{f}.semi_axes"), f"{f}.semi_axes"
        if not np.all(sa > 0.0):
            raise ScenarioError(f"the zone's size must be > 0 in the length unit, got {sa.tolist()}", field=sf)
        c = vec3(z["centre"], f"{f}.centre") if "centre" in z else np.zeros(3)
        U = np.eye(3)
        if "axes" in z:
            ax = z["axes"]
            if not isinstance(ax, list) or len(ax) != 3:
                raise ScenarioError(f"expected three rows [[ux], [uy], [uz]] (the principal axes), got {ax!r}",
                                    field=f"{f}.axes")
            U = np.array([vec3(row, f"{f}.axes[{k}]") for k, row in enumerate(ax)])
            dev = float(np.abs(U @ U.T - np.eye(3)).max())
            if dev > _ORTHO_TOL:
                raise ScenarioError(f"the axes are not orthonormal (U Uᵀ departs from I by {dev:.2g}); give unit"
                                    " rows at right angles (a rotation matrix)", field=f"{f}.axes")
        start = end = None
        if "from" in z:
            start = event_time(z["from"], f"{f}.from", events)
            if start < t0:
                raise ScenarioError(f"the zone starts at {start} s, before the initial time {t0} s", field=f"{f}.from")
        if "to" in z:
            end = event_time(z["to"], f"{f}.to", events)
            if end <= (t0 if start is None else start):
                raise ScenarioError(f"the interval ends at {end!r} s, not after its start; give to > from",
                                    field=f"{f}.to")
        for arr in (c, sa, U):
            arr.setflags(write=False)
        out.append(KeepOutZone(name, c, sa, U, start, end))
    return tuple(out)


def parse_safety(raw: Any, *, omega: float, field: str = "safety") -> SafetySpec:
    """Validate a ``[safety]`` table (module docstring).

    Parameters
    ----------
    raw : mapping
    omega : float
        Mean motion, rad/s (revolutions → s).
    field : str

    Returns
    -------
    SafetySpec

    Raises
    ------
    ScenarioError
        Unknown keys, not exactly one horizon, a horizon ≤ 0 or beyond 20 revolutions, non-boolean flags.
    """
    d = keys(raw, _SAFETY_KEYS, field)
    if ("horizon" in d) == ("horizon_revolutions" in d):
        raise ScenarioError("give exactly one of horizon_revolutions = <revs> or horizon = <s>", field=field)
    period = 2.0 * math.pi / omega
    if "horizon" in d:
        h, hf = number(d["horizon"], f"{field}.horizon"), f"{field}.horizon"
    else:
        hf = f"{field}.horizon_revolutions"
        h = number(d["horizon_revolutions"], hf) * period
    if not 0.0 < h <= MAX_HORIZON_REVS * period:
        raise ScenarioError(f"the horizon must be > 0 and at most {MAX_HORIZON_REVS:g} revolutions"
                            f" ({MAX_HORIZON_REVS * period:.6g} s), got {h:.6g} s", field=hf)
    zones = None
    if "zones" in d:
        zs = d["zones"]
        if not isinstance(zs, list) or not zs:
            raise ScenarioError(f"expected a non-empty list of [[keep_out]] names, got {zs!r}", field=f"{field}.zones")
        zones = tuple(string(z, f"{field}.zones[{k}]") for k, z in enumerate(zs))
    return SafetySpec(h, _boolean(d.get("after_burns", False), f"{field}.after_burns"),
                      _boolean(d.get("enforce", False), f"{field}.enforce"), zones)


def check_zone_names(spec: SafetySpec, zones: tuple[KeepOutZone, ...], field: str = "safety.zones") -> None:
    """Raise when ``[safety]`` names a zone no ``[[keep_out]]`` table defines (nearest name suggested)."""
    names = [z.label for z in zones]
    if not zones:
        raise ScenarioError("passive safety needs a keep-out zone: add a [[keep_out]] table", field="safety")
    for k, n in enumerate(spec.zones or ()):
        if n not in names:
            raise ScenarioError(f"no [[keep_out]] zone named {n!r}{suggest(n, names)}; known: {', '.join(names)}",
                                field=f"{field}[{k}]")
