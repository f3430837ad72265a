"""Relative eccentricity/inclination vectors and the radial–normal separation they guarantee (D'Amico).

For a near-circular target of mean motion n and radius a, a coasting
relative orbit in RTN (R = −z radial up, T = x along-track, N = −y orbit
normal, from the papers' LVLH) is, at the argument of latitude u
(D'Amico & Montenbruck 2006, "Proximity operations of formation-flying
spacecraft using an eccentricity/inclination vector separation", J. Guid.
Control Dyn. 29(3), eq. 2, linearised):

    R/a = δa − δe_x cos u − δe_y sin u,      Ṙ/(an) = δe_x sin u − δe_y cos u,
    T/a = δλ + 2 δe_x sin u − 2 δe_y cos u,  Ṫ/(an) = −3/2 δa + 2 (δe_x cos u + δe_y sin u),
    N/a = δi_x sin u − δi_y cos u,           Ṅ/(an) = δi_x cos u + δi_y sin u,

exactly the Clohessy–Wiltshire solution (with δλ drifting by −3/2 δa n t).
Inverted at the state's own u: δa = (4R + 2Ṫ/n)/a, c = δa − R/a,
s = Ṙ/(an), δe = (c cos u + s sin u, c sin u − s cos u),
δi = ((N sin u + Ṅ/n cos u)/a, (−N cos u + Ṅ/n sin u)/a), δλ = T/a − 2s.

The radial–normal motion about its mean radial offset a δa is
a M (cos u, sin u) with M = [[−δe_x, −δe_y], [−δi_y, δi_x]], whose smallest
distance from the origin over a revolution is a σ_min(M):

    d_RN = √2 a |δe·δi| / (δe² + δi² + |δe + δi| |δe − δi|)^{1/2}

(D'Amico & Montenbruck 2006, eq. 8): largest for parallel (or anti-parallel)
δe and δi.  The radial offset a δa moves the curve by at most a |δa|, so
the distance guaranteed over any revolution of the coast is
max(0, d_RN − a |δa|): the range never falls below it (the 3-D distance is
at least its radial–normal part).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._units import to_metres
from ..plans import coast_arcs, horizon_end

__all__ = ["EIVectors", "ei_vectors", "ei_separation", "MAX_ECCENTRICITY"]

#: Largest target eccentricity for which the e/i vectors are reported (a near-circular target).
MAX_ECCENTRICITY = 0.01


@dataclass(frozen=True, eq=False)
class EIVectors:
    """The relative e/i vectors of one coast arc (module docstring).

    Attributes
    ----------
    start, end : float
        The coast arc, s.
    da, dlambda : float
        δa and δλ (dimensionless, relative to the target's radius).
    de, di : ndarray (2,)
        δe and δi (dimensionless).
    angle : float or None
        The angle between δe and δi, deg, in [0, 180] (0 or 180: parallel, the safest; None when one is zero).
    guaranteed : float
        The radial–normal distance guaranteed over every revolution of the coast, length unit.
    """

    start: float
    end: float
    da: float
    dlambda: float
    de: np.ndarray
    di: np.ndarray
    angle: float | None
    guaranteed: float

    def to_dict(self) -> dict:
        """The arc's e/i vectors as JSON-ready values.

        Returns
        -------
        data : dict
            ``from`` and ``to`` (s), ``da``, ``dlambda``, ``de`` and ``di`` (dimensionless), ``angle_deg`` (deg or
            None) and ``guaranteed`` (length unit).
        """
        return {"from": self.start, "to": self.end, "da": self.da, "dlambda": self.dlambda,
                "de": [float(v) for v in self.de], "di": [float(v) for v in self.di], "angle_deg": self.angle,
                "guaranteed": self.guaranteed}


def ei_vectors(state, u: float, n: float, a: float) -> tuple[float, float, np.ndarray, np.ndarray, float]:
    """δa, δλ, δe, δi of an LVLH state and the radial–normal distance they guarantee (module docstring).

    Parameters
    ----------
    state : array_like (6,)
        [x, y, z, ẋ, ẏ, ż] in the papers' LVLH (length unit, length unit/s).
    u : float
        The target's argument of latitude at the state's epoch, rad.
    n : float
        Mean motion, rad/s.
    a : float
        The target's orbit radius, length unit.

    Returns
    -------
    da, dlambda : float
    de, di : ndarray (2,)
    guaranteed : float
        max(0, a σ_min(M) − a |δa|), length unit.
    """
    x, y, z, vx, vy, vz = (float(v) for v in state)
    R, T, N, Rd, Td, Nd = -z, x, -y, -vz, vx, -vy
    da = (4.0 * R + 2.0 * Td / n) / a
    c, s = da - R / a, Rd / (a * n)
    cu, su = math.cos(u), math.sin(u)
    de = np.array([c * cu + s * su, c * su - s * cu])
    di = np.array([(N * su + Nd / n * cu) / a, (-N * cu + Nd / n * su) / a])
    M = np.array([[-de[0], -de[1]], [-di[1], di[0]]])
    smin = float(np.linalg.svd(M, compute_uv=False)[-1])
    return da, T / a - 2.0 * s, de, di, max(0.0, a * (smin - abs(da)))


def ei_separation(plan) -> tuple[EIVectors, ...] | None:
    """The e/i vectors of every coast arc of a plan (None when the target is not near-circular).

    Parameters
    ----------
    plan : Plan

    Returns
    -------
    tuple of EIVectors or None
        One per coast arc (from the state just after the burn that starts it); None when the target's
        eccentricity exceeds :data:`MAX_ECCENTRICITY` or its radius is unknown.
    """
    sc = plan.scenario
    model = sc.model
    radius_m = float(model.radius(sc.t0))
    if model.eccentricity > MAX_ECCENTRICITY or not math.isfinite(radius_m):
        return None
    a = radius_m / to_metres(1.0, sc.length_unit)
    n = model.mean_motion
    arcs = coast_arcs(plan, sc.t0, horizon_end(sc))
    if not arcs:  # a plan that ends where it starts has no coast
        return ()
    states = plan.trajectory(times=np.array([ta for ta, _ in arcs], dtype=float)).states
    out = []
    for (ta, tb), s in zip(arcs, states):
        da, dl, de, di, g = ei_vectors(s, float(model.true_anomaly(ta)), n, a)
        ne, ni = float(np.linalg.norm(de)), float(np.linalg.norm(di))
        ang = math.degrees(math.acos(max(-1.0, min(1.0, float(de @ di) / (ne * ni))))) if ne * ni > 0 else None
        out.append(EIVectors(float(ta), float(tb), da, dl, de, di, ang, g))
    return tuple(out)
