"""A target's and a chaser's orbits from absolute inputs, at a UTC epoch.

Each of ``[target]`` and ``[chaser]`` is one of: Keplerian elements (``a`` km, ``e``, ``i_deg``,
``raan_deg``, ``argp_deg``, ``true_anomaly_deg`` or ``mean_anomaly_deg``; radians without
``_deg``), an inertial state (``frame``, ``position`` km, ``velocity`` km/s) or a TLE (``tle``,
SGP4 to the epoch).  Every state is taken to GCRF; the target's osculating two-body orbit
there is the relative model's target, and the chaser's state relative to it is the LVLH
initial state (in km here; the scenario converts to its length unit).
"""

from __future__ import annotations

import datetime as _dt
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from .._errors import ScenarioError
from .._units import MIN_ALTITUDE
from .._validate import number, real
from ..dynamics._kepler import true_from_mean
from ._elements import elements_to_state, state_to_elements
from ._frames import check_relative_frame, inertial_to_lvlh
from ._inertial import to_gcrf
from ._keys import _ANGLES, ABSOLUTE_KEYS, ELEMENT_KEYS, STATE_KEYS, is_absolute
from ._tle import tle_state

__all__ = ["ABSOLUTE_KEYS", "Orbits", "is_absolute", "absolute_state", "resolve_orbits"]

@dataclass(frozen=True, eq=False)
class Orbits:
    """The absolute orbits behind a scenario, at its initial time.

    Attributes
    ----------
    epoch : datetime.datetime
        UTC epoch of the initial time.
    target : ndarray, shape (6,)
        The target's GCRF state, m and m/s.
    chaser : ndarray, shape (6,) or None
        The chaser's GCRF state (None without a [chaser]).
    elements : mapping
        The target's osculating elements: ``a`` (m), ``e``, ``i``, ``raan``, ``argp``, ``nu`` (rad).
    plane_axes : ndarray, shape (3, 3)
        Columns: the truth model's inertial axes (:mod:`rpoplan.verify`: X toward perigee, or toward the
        target at the initial time on a circular orbit; Z the orbit normal) in GCRF.
    relative_frame : {"curvilinear", "rectilinear"}
        The LVLH form of the scenario's initial state.
    sources : mapping
        ``target``/``chaser`` → ``"elements"``, ``"state"`` or ``"tle"``.
    object_ids : mapping
        ``target``/``chaser`` → the international designator of a TLE (``1998-067A``), else ``UNKNOWN``.
    """

    epoch: _dt.datetime
    target: np.ndarray
    chaser: np.ndarray | None
    elements: Mapping[str, float]
    plane_axes: np.ndarray
    relative_frame: str = "curvilinear"
    sources: Mapping[str, str] = field(default_factory=dict)
    object_ids: Mapping[str, str] = field(default_factory=dict)


def _num(t, k, f):
    return number(t[k], f"{f}.{k}")


def _angle(t, name, f, required=True):
    both = [k for k in (name, name + "_deg") if k in t]
    if len(both) > 1:
        raise ScenarioError(f"give {name} (rad) or {name}_deg, not both", field=f"{f}.{name}")
    if not both:
        if required:
            raise ScenarioError(f"missing {name}_deg (or {name} in rad)", field=f"{f}.{name}_deg")
        return None
    v = _num(t, both[0], f)
    return math.radians(v) if both[0].endswith("_deg") else v


def _vec(t, k, f, unit):
    v = t.get(k)
    xs = [real(x) for x in v] if isinstance(v, list) and len(v) == 3 else []
    if not xs or not all(x is not None and math.isfinite(x) for x in xs):
        raise ScenarioError(f"expected 3 finite numbers in {unit}, got {v!r}", field=f"{f}.{k}")
    return xs


def absolute_state(t: Mapping[str, Any], f: str, epoch: _dt.datetime, mu_km: float, r_body_km: float,
                   min_alt_km: float) -> tuple[np.ndarray, str]:
    """The GCRF state (km, km/s) of an absolute [target]/[chaser] table at ``epoch``, and its kind.

    Parameters
    ----------
    t : mapping
        The table.
    f : str
        Its name (``target``, ``chaser``), for errors.
    epoch : datetime.datetime
    mu_km : float
        μ, km³/s².
    r_body_km, min_alt_km : float
        The body's radius and the lowest orbit's altitude, km (a perigee below is refused).

    Returns
    -------
    (ndarray, str)
    """
    kinds = [k for k, keys in (("elements", ELEMENT_KEYS), ("state", STATE_KEYS), ("tle", ("tle",)))
             if any(x in t for x in keys)]
    if len(kinds) != 1:
        raise ScenarioError(
            "give one of: elements (a, e, i_deg, raan_deg, argp_deg, true_anomaly_deg or mean_anomaly_deg), an"
            f" inertial state (frame, position, velocity) or a TLE (tle); got {' and '.join(kinds) or 'none'}",
            field=f)
    kind = kinds[0]
    if kind == "tle":
        X = to_gcrf("TEME", tle_state(t["tle"], epoch, f"{f}.tle"), epoch, f"{f}.tle")
        el = state_to_elements(X, mu_km, field=f"{f}.tle")
        _check_orbit(el["a"], el["e"], f"{f}.tle", r_body_km, min_alt_km)
        return X, kind
    if kind == "state":
        for k in STATE_KEYS:
            if k not in t:
                raise ScenarioError(f"missing {k!r} (an inertial state is frame, position in km, velocity in km/s)",
                                    field=f"{f}.{k}")
        X = np.array(_vec(t, "position", f, "km") + _vec(t, "velocity", f, "km/s"))
        X = to_gcrf(t["frame"], X, epoch, f"{f}.frame")
        el = state_to_elements(X, mu_km, field=f"{f}.velocity")
        _check_orbit(el["a"], el["e"], f"{f}.velocity", r_body_km, min_alt_km)
        return X, kind
    for k in ("a", "e"):
        if k not in t:
            raise ScenarioError(f"missing {k!r} (elements: a in km, e, i_deg, raan_deg, argp_deg and an anomaly)",
                                field=f"{f}.{k}")
    a, e = _num(t, "a", f), _num(t, "e", f)
    if not 0.0 <= e < 1.0:
        raise ScenarioError(f"e must be in [0, 1) (an elliptic orbit), got {e!r}", field=f"{f}.e")
    if a <= 0.0:
        raise ScenarioError(f"a must be > 0 km, got {a!r}", field=f"{f}.a")
    _check_orbit(a, e, f"{f}.a", r_body_km, min_alt_km)
    i, raan, argp = (_angle(t, k, f) for k in _ANGLES)
    nu, m = _angle(t, "true_anomaly", f, required=False), _angle(t, "mean_anomaly", f, required=False)
    if (nu is None) == (m is None):
        raise ScenarioError("give exactly one of true_anomaly_deg, mean_anomaly_deg (or their radian forms)",
                            field=f"{f}.true_anomaly_deg")
    if nu is None:
        nu = float(true_from_mean(m, e))
    return elements_to_state(a, e, i, raan, argp, nu, mu_km), kind


def _check_orbit(a_km, e, f, r_body_km, min_alt_km):
    perigee = a_km * (1.0 - e)
    if perigee - r_body_km < min_alt_km:
        where = "inside the body" if perigee <= r_body_km else f"only {perigee - r_body_km:.4g} km above the surface"
        raise ScenarioError(
            f"the orbit's perigee (radius {perigee:.6g} km, a = {a_km:.6g} km, e = {e:.6g}) is {where} (radius"
            f" {r_body_km:.6g} km, lowest orbit {min_alt_km:g} km up); a is in km, from the body's centre", field=f)


def resolve_orbits(target: Mapping[str, Any], chaser: Mapping[str, Any] | None, epoch: _dt.datetime,
                   mu: float, r_body: float, body: str, relative_frame: str = "curvilinear") -> Orbits:
    """The target's and chaser's GCRF states at ``epoch``, the target's elements and the orbit-plane axes.

    Parameters
    ----------
    target, chaser : mapping
        The [target] and [chaser] tables (chaser may be None).
    epoch : datetime.datetime
    mu, r_body : float
        m³/s² and m.
    body : str
    relative_frame : {"curvilinear", "rectilinear"}

    Returns
    -------
    Orbits
        States in m and m/s.
    """
    check_relative_frame(relative_frame)
    mu_km, rb = mu * 1e-9, r_body * 1e-3
    low = MIN_ALTITUDE.get(body, 0.0) * 1e-3
    T, kt = absolute_state(target, "target", epoch, mu_km, rb, low)
    el = state_to_elements(T, mu_km, field="target")
    _check_orbit(el["a"], el["e"], "target", rb, low)
    out = {"target": kt}
    C = None
    if chaser is not None:
        C, kc = absolute_state(chaser, "chaser", epoch, mu_km, rb, low)
        out["chaser"] = kc
        C = C * 1e3
    axes = el["axes"]
    if el["e"] == 0.0:  # a circular target: the truth model's X axis points at the target at the initial time
        c, s = math.cos(el["nu"]), math.sin(el["nu"])
        axes = axes @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    elements = {k: float(el[k]) for k in ("a", "e", "i", "raan", "argp", "nu")}
    elements["a"] *= 1e3
    T = T * 1e3
    for a_ in (T, C, axes):
        if a_ is not None:
            a_.setflags(write=False)
    ids = {k: _designator(tab) for k, tab in (("target", target), ("chaser", chaser)) if tab is not None}
    return Orbits(epoch=epoch, target=T, chaser=C, elements=elements, plane_axes=axes, relative_frame=relative_frame,
                  sources=out, object_ids=ids)


def _designator(table: Mapping[str, Any]) -> str:
    """A TLE's international designator (line 1, columns 10-17: YYNNNPPP) as YYYY-NNNPPP, else UNKNOWN."""
    tle = table.get("tle")
    if not tle:
        return "UNKNOWN"
    d = tle[0][9:17].strip()
    if len(d) < 5 or not d[:5].isdigit():
        return "UNKNOWN"
    yy = int(d[:2])
    return f"{1900 + yy if yy >= 57 else 2000 + yy}-{d[2:]}"


def relative_state(orbits: Orbits) -> np.ndarray:
    """The chaser's LVLH state relative to the target (m, m/s) in ``orbits.relative_frame``."""
    return inertial_to_lvlh(orbits.target, orbits.chaser, orbits.relative_frame)
