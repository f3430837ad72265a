"""Inertial frames: GCRF (rpoplan's), EME2000 (J2000 mean equator and equinox) and TEME (SGP4's).

* EME2000 → GCRF: the constant frame bias, IERS Conventions (2010), IERS TN 36, eq. (5.21)–(5.24):
  r_EME2000 = B r_GCRF, B = R1(−η₀) R2(ξ₀) R3(dα₀), ξ₀ = −16.6170 mas, η₀ = −6.8192 mas,
  dα₀ = −14.6 mas (about 23 mas: 0.75 m at 7000 km).
* TEME → GCRF: through Skyfield's ``TEME`` frame (the ``orbits`` extra): TEME = R3(θ_GMST82 − GAST)
  · N · P · B (Vallado et al. 2006, AIAA 2006-6753, appendix C, with Skyfield's IAU 2000A
  nutation and IAU 2006 precession), and Skyfield's built-in time scale (leap seconds and ΔT
  shipped with the package: no download at run time; ΔT beyond its table is extrapolated, and
  enters only through GMST82 − GAST, which changes by 1e-13 rad per second of ΔT).  The
  velocity is rotated by the same matrix: the frame's own rotation (precession, ~2e-12 rad/s)
  is left out, 1.5e-8 km/s at 7000 km.

A relative state does not depend on the inertial frame (a rotation of both states leaves it
unchanged), so the accuracy of this conversion matters only for the absolute ephemerides a
plan exports, where it is far inside a TLE's own error (~1 km).
"""

from __future__ import annotations

import datetime as _dt
import math

import numpy as np

from .._errors import MissingDependency, ScenarioError, suggest

__all__ = ["INERTIAL_FRAMES", "to_gcrf", "frame_bias", "teme_to_gcrf_matrix"]

#: The inertial frames an absolute state may be given in.
INERTIAL_FRAMES = ("GCRF", "EME2000", "TEME")

_MAS = math.pi / (180.0 * 3600.0 * 1000.0)


def _r1(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def _r2(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def _r3(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def frame_bias() -> np.ndarray:
    """B, GCRF → EME2000 (IERS Conventions 2010, eq. 5.21: B = R1(−η₀) R2(ξ₀) R3(dα₀)).

    Returns
    -------
    ndarray, shape (3, 3)
    """
    return _r1(6.8192 * _MAS) @ _r2(-16.6170 * _MAS) @ _r3(-14.6 * _MAS)


def teme_to_gcrf_matrix(epoch: _dt.datetime) -> np.ndarray:
    """The rotation TEME → GCRF at a UTC epoch (Skyfield's TEME frame, transposed).

    Parameters
    ----------
    epoch : datetime.datetime
        Aware UTC epoch.

    Returns
    -------
    ndarray, shape (3, 3)
        ``r_GCRF = M @ r_TEME``.
    """
    try:
        from skyfield.api import load
        from skyfield.sgp4lib import TEME
    except ImportError:
        raise MissingDependency("a TEME state (a TLE or frame = \"TEME\")", "skyfield", "orbits") from None
    ts = load.timescale(builtin=True)
    return np.array(TEME.rotation_at(ts.from_datetime(epoch))).T


def to_gcrf(frame: str, X, epoch: _dt.datetime, field: str) -> np.ndarray:
    """A state [r, v] in ``frame`` at ``epoch`` → GCRF.

    Parameters
    ----------
    frame : {"GCRF", "EME2000", "TEME"}
    X : array_like, shape (6,)
    epoch : datetime.datetime
        Needed for TEME (a frame of date).
    field : str
        Named in the error of an unknown frame.

    Returns
    -------
    ndarray, shape (6,)
    """
    if not isinstance(frame, str) or frame not in INERTIAL_FRAMES:
        raise ScenarioError(f"unknown inertial frame {frame!r}{suggest(str(frame), INERTIAL_FRAMES)}; use one of"
                            f" {', '.join(INERTIAL_FRAMES)}", field=field)
    X = np.asarray(X, dtype=float)
    if frame == "GCRF":
        return X.copy()
    M = frame_bias().T if frame == "EME2000" else teme_to_gcrf_matrix(epoch)
    return np.concatenate([M @ X[:3], M @ X[3:]])
