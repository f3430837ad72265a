"""Keplerian elements ↔ inertial states (two-body, elliptic orbits).

Perifocal axes (Vallado, *Fundamentals of Astrodynamics and Applications*, 4th ed., §2.6,
algorithm 10 COE2RV and 9 RV2COE): P toward perigee, W along the angular momentum,
Q = W × P; the rotation perifocal → inertial is R3(−Ω) R1(−i) R3(−ω)::

    p = a(1 − e²),  r = p/(1 + e cos ν)
    r_PQW = (r cos ν, r sin ν, 0),  v_PQW = √(μ/p) (−sin ν, e + cos ν, 0)

Back: h = r × v, n̂ = Ẑ × h, e⃗ = ((v² − μ/r) r − (r·v) v)/μ, a = −μ/(2ℰ).  Circular or equatorial
orbits leave ω (and Ω) undefined: then ω = 0 and ν is measured from the node (the argument of
latitude), and for an equatorial orbit Ω = 0 and ω or ν from the X axis; the state is the same.
"""

from __future__ import annotations

import math

import numpy as np

from .._errors import ScenarioError

__all__ = ["perifocal_axes", "elements_to_state", "state_to_elements"]

#: Eccentricity and inclination below which ω (resp. Ω) is undefined and set to 0 (Vallado's "small").
_SMALL = 1e-11


def _wrap(x: float) -> float:
    """x in [0, 2π) (a tiny negative angle modulo 2π rounds to 2π itself)."""
    v = x % (2.0 * math.pi)
    return 0.0 if v >= 2.0 * math.pi else v


def perifocal_axes(i: float, raan: float, argp: float) -> np.ndarray:
    """Columns P, Q, W of the perifocal frame in inertial components: R3(−Ω) R1(−i) R3(−ω).

    Parameters
    ----------
    i, raan, argp : float
        Inclination, right ascension of the ascending node and argument of perigee, rad.

    Returns
    -------
    ndarray, shape (3, 3)
    """
    cO, sO, ci, si, cw, sw = math.cos(raan), math.sin(raan), math.cos(i), math.sin(i), math.cos(argp), math.sin(argp)
    return np.array([
        [cO * cw - sO * sw * ci, -cO * sw - sO * cw * ci, sO * si],
        [sO * cw + cO * sw * ci, -sO * sw + cO * cw * ci, -cO * si],
        [sw * si, cw * si, ci],
    ])


def elements_to_state(a: float, e: float, i: float, raan: float, argp: float, nu: float, mu: float) -> np.ndarray:
    """Inertial state [r, v] of an elliptic orbit from its elements (Vallado algorithm 10).

    Parameters
    ----------
    a : float
        Semi-major axis (length unit of ``mu``).
    e : float
        Eccentricity, 0 ≤ e < 1.
    i, raan, argp, nu : float
        Inclination, RAAN, argument of perigee, true anomaly, rad.
    mu : float
        Gravitational parameter, length³/s².

    Returns
    -------
    ndarray, shape (6,)
    """
    p = a * (1.0 - e) * (1.0 + e)
    r = p / (1.0 + e * math.cos(nu))
    k = math.sqrt(mu / p)
    M = perifocal_axes(i, raan, argp)
    rp = np.array([r * math.cos(nu), r * math.sin(nu), 0.0])
    vp = np.array([-k * math.sin(nu), k * (e + math.cos(nu)), 0.0])
    return np.concatenate([M @ rp, M @ vp])


def state_to_elements(X, mu: float, field: str = "state") -> dict:
    """Osculating elements of an inertial state (Vallado algorithm 9).

    Parameters
    ----------
    X : array_like, shape (6,)
        [r, v] (length, length/s of ``mu``).
    mu : float
        Gravitational parameter.
    field : str
        Named in the error when the state is not a bound orbit.

    Returns
    -------
    dict
        ``a, e, i, raan, argp, nu`` (rad) and ``axes`` (the perifocal P, Q, W columns: P toward perigee,
        or the ascending node / the X axis when e (and i) vanish).
    """
    X = np.asarray(X, dtype=float)
    r, v = X[:3], X[3:]
    rn, vn = float(np.linalg.norm(r)), float(np.linalg.norm(v))
    h = np.cross(r, v)
    hn = float(np.linalg.norm(h))
    energy = 0.5 * vn * vn - mu / rn
    if not energy < 0.0 or hn <= 1e-12 * rn * vn:
        raise ScenarioError(
            f"the state (|r| = {rn:.6g}, |v| = {vn:.6g}) is not an elliptic orbit (energy {energy:.6g},"
            f" |h| = {hn:.6g}): check the units (km and km/s) and the frame", field=field)
    a = -mu / (2.0 * energy)
    ev = ((vn * vn - mu / rn) * r - float(r @ v) * v) / mu
    e = float(np.linalg.norm(ev))
    W = h / hn
    i = math.acos(max(-1.0, min(1.0, W[2])))
    node = np.array([-h[1], h[0], 0.0])
    nn = float(np.linalg.norm(node))
    if nn > _SMALL * hn:
        raan = _wrap(math.atan2(node[1], node[0]))
        nhat = node / nn
    else:
        raan, nhat = 0.0, np.array([1.0, 0.0, 0.0])
    if e > _SMALL:
        P = ev / e
    else:
        e, P = 0.0, nhat
    Q = np.cross(W, P)
    argp = _wrap(math.atan2(float(P @ np.cross(W, nhat)), float(P @ nhat)))
    nu = _wrap(math.atan2(float(r @ Q), float(r @ P)))
    return {"a": a, "e": e, "i": i, "raan": raan, "argp": argp, "nu": nu, "axes": np.stack([P, Q, W], axis=1)}
