"""The ``[[path]]`` scenario table: convex constraints on the chaser's position.

A constraint at one time (``at = "<event>"`` or ``time = <s>``) or on an
interval (``from`` and ``to``, each an event name or seconds; optional
``samples``, the number of epochs it starts from), with exactly one of::

    cone = { axis = [ax, ay, az], half_angle_deg = 30.0 }   # ‖r‖ cos α ≤ â·r
    keep_out = { normal = [nx, ny, nz], offset = d }        # n̂·r ≥ d
    box = { min = [x, y, z], max = [x, y, z] }              # min ≤ r ≤ max

Interval constraints are enforced at sample epochs by the convex methods and
checked on the continuous trajectory (:mod:`rpoplan.plans._inequalities`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from .._errors import ScenarioError
from .._validate import whole
from ._objects import time_label
from ._validate import epoch, event_time, keys, number, vec3

__all__ = ["PathConstraint", "parse_path", "MAX_PATH_SAMPLES"]

_PATH_KEYS = ("at", "time", "from", "to", "samples", "name", "cone", "keep_out", "box")
_PATH_KINDS = ("cone", "keep_out", "box")

#: Largest number of starting epochs of one interval path constraint.
MAX_PATH_SAMPLES = 10_000


@dataclass(frozen=True, eq=False)
class PathConstraint:
    """A convex constraint on the chaser's position at one time or on an interval.

    Attributes
    ----------
    label : str
        ``{name or kind}@{event or t=…}`` (``…@{start}..{end}`` on an interval), used in messages.
    kind : {"cone", "keep_out", "box"}
    time : float
        Absolute epoch, s (the start of an interval).
    axis : ndarray (3,) or None
        Cone axis, unit length.
    half_angle : float or None
        Cone half-angle, rad, in (0, π/2): ``‖r‖ cos α ≤ â · r``.
    normal : ndarray (3,) or None
        Keep-out normal, unit length.
    offset : float or None
        Keep-out offset (length unit) after normalising: ``n̂ · r ≥ offset``.
    lower, upper : ndarray (3,) or None
        Position box (length unit).
    end : float or None
        End of the interval, s (None: the constraint holds at ``time`` only).
    samples : int or None
        Number of evenly spaced starting epochs on the interval (default: see
        :func:`rpoplan.plans.path_epochs`).
    """

    label: str
    kind: str
    time: float
    axis: np.ndarray | None = None
    half_angle: float | None = None
    normal: np.ndarray | None = None
    offset: float | None = None
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None
    end: float | None = None
    samples: int | None = None

    @property
    def interval(self) -> tuple[float, float]:
        """(start, end), s; start = end for an instant."""
        return (self.time, self.time if self.end is None else self.end)

    def violation(self, r) -> np.ndarray:
        """g(r) for positions ``r`` (..., 3): > 0 where the constraint is broken (length unit).

        * cone ``‖r‖ cos α ≤ â · r``: ``‖r‖ cos α − â · r``;
        * keep-out ``n̂ · r ≥ offset``: ``offset − n̂ · r``;
        * box ``lower ≤ r ≤ upper``: the largest excess over the bounds.

        Parameters
        ----------
        r : array_like, shape (..., 3)
            LVLH positions, length unit.

        Returns
        -------
        g : ndarray, shape (...)
            The violation at each position, length unit (≤ 0 where the constraint holds).
        """
        r = np.asarray(r, dtype=float)
        if self.kind == "cone":
            return np.linalg.norm(r, axis=-1) * math.cos(self.half_angle) - r @ self.axis
        if self.kind == "keep_out":
            return self.offset - r @ self.normal
        ex = []
        if self.lower is not None:
            ex.append(np.max(self.lower - r, axis=-1))
        if self.upper is not None:
            ex.append(np.max(r - self.upper, axis=-1))
        return np.maximum.reduce(ex) if len(ex) > 1 else ex[0]

    @property
    def support_norm(self) -> float:
        """Largest norm of the linear functionals whose maximum is g (1 for half-spaces and boxes,
        1 + cos α for the cone, g = max over unit u of (cos α u − â)·r): |g''| ≤ support_norm · ‖r̈‖."""
        return 1.0 + math.cos(self.half_angle) if self.kind == "cone" else 1.0

    def quantity(self, r) -> np.ndarray:
        """Size of the constrained quantity at positions ``r`` (..., 3): |n̂·r| for a half-space, the
        largest |r_i| over the bounded axes of a box, ‖r‖ for a cone (length unit).

        Parameters
        ----------
        r : array_like, shape (..., 3)
            LVLH positions, length unit.

        Returns
        -------
        size : ndarray, shape (...)
            The quantity's size at each position, length unit (the scale a violation is judged against).
        """
        r = np.asarray(r, dtype=float)
        if self.kind == "keep_out":
            return np.abs(r @ self.normal)
        if self.kind == "box":
            axes = np.zeros(3, dtype=bool)
            for b in (self.lower, self.upper):
                if b is not None:
                    axes |= np.isfinite(b)
            return np.abs(r[..., axes]).max(axis=-1) if axes.any() else np.zeros(r.shape[:-1])
        return np.linalg.norm(r, axis=-1)

    def size(self) -> float:
        """The constraint's own length (|offset|, the largest finite box bound; 0 for a cone).

        Returns
        -------
        length : float
            |offset| for a keep-out half-space, the largest finite |bound| for a box, 0 for a cone; length unit.
        """
        if self.kind == "keep_out":
            return abs(float(self.offset))
        if self.kind == "box":
            v = [np.abs(b[np.isfinite(b)]).max(initial=0.0) for b in (self.lower, self.upper) if b is not None]
            return float(max(v, default=0.0))
        return 0.0


def _unit(v: np.ndarray, field: str) -> np.ndarray:
    nv = float(np.linalg.norm(v))
    if nv == 0.0:
        raise ScenarioError("the vector must not be zero", field=field)
    u = v / nv
    u.setflags(write=False)
    return u


def parse_path(raw: Any, *, t0: float, events: Mapping[str, float], omega: float | None = None,
               field: str = "path") -> tuple[PathConstraint, ...]:
    """Validate a ``[[path]]`` array of tables (see the module docstring).

    Parameters
    ----------
    raw : list of mapping, or mapping
        The parsed ``[[path]]`` tables (one table is taken as a list of one).
    t0 : float
        The scenario's initial epoch, s (no constraint may start before it).
    events : mapping of str to float
        Burn name → epoch, s, for ``at``/``from``/``to`` given as event names.
    omega : float, optional
        Mean motion, rad/s: with it, every epoch is checked against
        :data:`~rpoplan.scenario._validate.MAX_PHASE` (see :func:`~rpoplan.scenario._validate.epoch`).
    field : str
        Prefix of the field names in the messages.

    Returns
    -------
    constraints : tuple of PathConstraint
        In the order written, with distinct labels; axes and normals of unit
        length, keep-out offsets divided by the given normal's norm, the cone
        half-angle in rad, lengths in the scenario's length unit.

    Raises
    ------
    ScenarioError
        Not an array of tables, unknown keys, not exactly one epoch form or one
        kind, a duplicate label, an epoch before t0, or invalid values.
    """
    if isinstance(raw, Mapping):
        raw = [raw]
    if not isinstance(raw, list):
        raise ScenarioError("expected an array of tables: write each path constraint as [[path]]", field=field)
    out: list[PathConstraint] = []
    seen: set[str] = set()
    for i, p in enumerate(raw):
        f = f"{field}[{i}]"
        p = keys(p, _PATH_KEYS, f)
        given = [k for k in ("at", "time", "from") if k in p]
        if len(given) != 1 or ("from" in p) != ("to" in p):
            raise ScenarioError(
                "give exactly one of at = <event>, time = <s>, or an interval from = <event or s> and"
                " to = <event or s>", field=f)
        end = None
        n_samples = None
        if "at" in p:
            if not isinstance(p["at"], str):
                raise ScenarioError(f"expected an event name, got {p['at']!r}", field=f"{f}.at")
            t = event_time(p["at"], f"{f}.at", events)
            where = p["at"]
        elif "time" in p:
            t = number(p["time"], f"{f}.time")
            where = f"t={time_label(t)}"
        else:
            t = event_time(p["from"], f"{f}.from", events)
            end = event_time(p["to"], f"{f}.to", events)
            if not end > t:
                raise ScenarioError(f"the interval ends at {end!r} s, not after its start {t!r} s; give to > from",
                                    field=f"{f}.to")
            where = f"{p['from'] if isinstance(p['from'], str) else f't={time_label(t)}'}.." \
                    f"{p['to'] if isinstance(p['to'], str) else f't={time_label(end)}'}"
            if "samples" in p:
                n_samples = whole(p["samples"])
                if n_samples is None or not 2 <= n_samples <= MAX_PATH_SAMPLES:
                    raise ScenarioError(f"expected an integer from 2 to {MAX_PATH_SAMPLES}, got {p['samples']!r}",
                                        field=f"{f}.samples")
        if "samples" in p and end is None:
            raise ScenarioError("samples goes with an interval (from/to), not with a single epoch", field=f"{f}.samples")
        if t < t0:
            raise ScenarioError(f"path-constraint time {t} s is before the initial time {t0} s", field=f)
        if omega is not None:
            for k, tk in (("time" if "time" in p else "from", t), ("to", end)):
                if tk is not None:
                    epoch(tk, f"{f}.{k}", omega=omega, t0=t0, what="path-constraint time")
        span = dict(end=end, samples=n_samples)
        kinds = [k for k in _PATH_KINDS if k in p]
        if len(kinds) != 1:
            raise ScenarioError(
                f"give exactly one of {', '.join(_PATH_KINDS)} (got {', '.join(kinds) or 'none'})", field=f
            )
        kind = kinds[0]
        name = p.get("name", kind)
        if not isinstance(name, str) or not name.strip():
            raise ScenarioError(f"expected a non-empty string, got {name!r}", field=f"{f}.name")
        label = f"{name}@{where}"
        if label in seen:
            raise ScenarioError(f"duplicate path constraint {label!r}; give it a distinct name", field=f)
        seen.add(label)
        ff = f"{f}.{kind}"
        if kind == "cone":
            c = keys(p[kind], ("axis", "half_angle_deg"), ff, required=("axis", "half_angle_deg"))
            ang = number(c["half_angle_deg"], f"{ff}.half_angle_deg")
            if not 0.0 < ang < 90.0:
                raise ScenarioError(
                    f"half_angle_deg must be in (0, 90) for a convex cone, got {ang}", field=f"{ff}.half_angle_deg"
                )
            out.append(
                PathConstraint(label, kind, t, axis=_unit(vec3(c["axis"], f"{ff}.axis"), f"{ff}.axis"),
                               half_angle=math.radians(ang), **span)
            )
        elif kind == "keep_out":
            c = keys(p[kind], ("normal", "offset"), ff, required=("normal",))
            nvec = vec3(c["normal"], f"{ff}.normal")
            nn = float(np.linalg.norm(nvec))
            off = number(c.get("offset", 0.0), f"{ff}.offset")
            # n·r ≥ offset is the same half-space as n̂·r ≥ offset/‖n‖.
            out.append(PathConstraint(label, kind, t, normal=_unit(nvec, f"{ff}.normal"), offset=off / nn, **span))
        else:
            c = keys(p[kind], ("min", "max"), ff)
            if not c:
                raise ScenarioError("give min = [x, y, z], max = [x, y, z] or both", field=ff)
            lo = vec3(c["min"], f"{ff}.min") if "min" in c else None
            hi = vec3(c["max"], f"{ff}.max") if "max" in c else None
            if lo is not None and hi is not None and np.any(lo > hi):
                raise ScenarioError(f"min {list(lo)} exceeds max {list(hi)} on some axis", field=ff)
            out.append(PathConstraint(label, kind, t, lower=lo, upper=hi, **span))
    return tuple(out)
