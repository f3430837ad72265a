"""Relative frames from inertial states: the papers' LVLH, RIC/Hill, CCSDS RSW/RTN and TNW.

Every map here takes the target's inertial state ``[r_t, v_t]`` (any inertial frame, any one
unit of length — the maps are rotations and do not care) and needs nothing else: the frame's
axes and its rotation rate come from r_t and v_t.  With h = r_t × v_t:

=========  ==========================  ==============================  =====================
frame      x                           y                               z
=========  ==========================  ==============================  =====================
LVLH       ĥ × r̂ (downrange)           −ĥ (minus the orbit normal)     −r̂ (toward the body)
RIC, Hill  r̂ (radial)                  ĥ × r̂ (in-track)                ĥ (cross-track)
RSW, RTN   R = r̂                       S = T = ĥ × r̂                   W = N = ĥ
TNW        T = v̂ (along the velocity)  N = W × T (in plane, inward)    W = ĥ
=========  ==========================  ==============================  =====================

LVLH is the frame of the papers (Dannemiller; Zanetti & Clark; Yamanaka & Ankersen), CCSDS's
and Orekit's ``LVLH_CCSDS``; RIC/Hill is Vallado's RSW and Basilisk's Hill frame (``rv2hill``),
the same axes as CCSDS RSW and RTN; so LVLH = (S, −W, −R).  On an eccentric orbit ĥ × r̂ is
the local horizontal, not the velocity (which TNW follows).

Relative states.  ρ = r_c − r_t; the LVLH and RIC frames rotate with Ω = θ̇ ĥ, θ̇ = |h|/|r_t|²
(two-body motion: the orbit plane is fixed), and a relative velocity is the one seen in the
rotating frame, ρ′ = E ρ̇ − E(Ω × ρ) (E the rows of the frame's axes) — Basilisk's
``rv2hill``.  The LVLH state comes in two forms (``relative_frame``), the conventions of
:mod:`rpoplan.verify`:

* rectilinear: the Cartesian components above, x = ρ′·x̂, …;
* curvilinear (Dannemiller's Local Vertical Curvilinear): spherical coordinates about the
  body's centre scaled by the target's radius R, x = R Δλ, y = R φ, z = R − r, with their rates
  (``basis_to_lvc`` below, evaluated without differences of large numbers).

TNW is given as axes (:func:`frame_axes`), the frame of an impulse in CCSDS OPM
(``MAN_REF_FRAME = TNW``); a relative *state* in TNW would rotate with the velocity direction,
which needs the gravity model, and is not offered.
"""

from __future__ import annotations

import math

import numpy as np

from .._errors import ScenarioError

__all__ = [
    "RELATIVE_FRAMES",
    "AXES_FRAMES",
    "frame_axes",
    "inertial_to_lvlh",
    "lvlh_to_inertial",
    "inertial_to_ric",
    "ric_to_inertial",
    "check_relative_frame",
    "basis_to_lvc",
    "lvc_to_basis",
    "omega_cross",
    "spherical_axes",
    "row_dot",
    "inertial_states",
]

#: The two forms of the LVLH relative state (``relative_frame``): the same as ``verify --frame``.
RELATIVE_FRAMES = ("curvilinear", "rectilinear")

#: Frames :func:`frame_axes` knows (RTN is RSW; Hill is RIC).
AXES_FRAMES = ("LVLH", "RIC", "HILL", "RSW", "RTN", "TNW")


def check_relative_frame(frame: str, field: str = "relative_frame") -> str:
    """Return ``frame`` or raise naming the accepted values."""
    if frame not in RELATIVE_FRAMES:
        raise ScenarioError(
            f"unknown frame {frame!r} ({type(frame).__name__}); use 'curvilinear' (Dannemiller's LVC, default)"
            " or 'rectilinear' (LVLH)",
            field=field,
        )
    return frame


def spherical_axes(dl, phi):
    """e_r, e_λ, e_φ of the chaser in the target basis.

    Parameters
    ----------
    dl, phi : array_like
        The chaser's longitude and latitude from the target, rad.

    Returns
    -------
    e_r, e_l, e_p : ndarray
        The unit vectors, each shape (..., 3).
    """
    cl, sl, cp, sp = np.cos(dl), np.sin(dl), np.cos(phi), np.sin(phi)
    zero = np.zeros_like(dl)
    e_r = np.stack([cp * cl, cp * sl, sp], axis=-1)
    e_l = np.stack([-sl, cl, zero], axis=-1)
    e_p = np.stack([-sp * cl, -sp * sl, cp], axis=-1)
    return e_r, e_l, e_p


def row_dot(a, b):
    """a · b over the last axis.

    Parameters
    ----------
    a, b : ndarray
        Vectors, shape (..., k).

    Returns
    -------
    ndarray
        Shape (...).
    """
    return np.sum(a * b, axis=-1)


# --------------------------------------------------------------------------- relative (basis) <-> LVC
def basis_to_lvc(p: np.ndarray, w: np.ndarray, R, frame: str, Rd=0.0) -> np.ndarray:
    """(p, w) in the target basis → LVC state [x, y, z, ẋ, ẏ, ż] (curvilinear: module docstring).

    Parameters
    ----------
    p, w : ndarray
        The chaser's position and rotating-frame velocity relative to the target in its basis, shape (..., 3).
    R : float or ndarray
        The target's radius, m.
    frame : str
        ``"curvilinear"`` or ``"rectilinear"``.
    Rd : float or ndarray
        The target's radial rate Ṙ, m/s.

    Returns
    -------
    ndarray
        The LVC state, shape (..., 6).
    """
    out = np.empty(p.shape[:-1] + (6,))
    if frame == "rectilinear":
        out[..., 0], out[..., 1], out[..., 2] = p[..., 1], p[..., 2], -p[..., 0]
        out[..., 3], out[..., 4], out[..., 5] = w[..., 1], w[..., 2], -w[..., 0]
        return out
    a = R + p[..., 0]
    b, c = p[..., 1], p[..., 2]
    hxy = np.hypot(a, b)  # r cos φ
    r = np.hypot(hxy, c)
    dl = np.arctan2(b, a)
    phi = np.arctan2(c, hxy)
    e_r, e_l, e_p = spherical_axes(dl, phi)
    out[..., 0] = R * dl
    out[..., 1] = R * phi
    out[..., 2] = -(row_dot(p, p) + 2.0 * R * p[..., 0]) / (r + R)  # R − r without cancellation
    # The chaser's velocity in the rotating frame is Ṙ r̂ + w (r̂ = (1, 0, 0) here): its spherical rates are
    # r cos φ (λ̇ − θ̇) = w·e_λ − Ṙ sin Δλ,  r φ̇ = w·e_φ − Ṙ sin φ cos Δλ,  ṙ = w·e_r + Ṙ cos φ cos Δλ.
    out[..., 3] = R * (row_dot(w, e_l) - Rd * np.sin(dl)) / hxy + Rd * dl
    out[..., 4] = R * (row_dot(w, e_p) - Rd * np.sin(phi) * np.cos(dl)) / r + Rd * phi
    # ż = Ṙ − ṙ = Ṙ (1 − cos φ cos Δλ) − w·e_r, the bracket without cancellation.
    omc = 2.0 * np.sin(0.5 * phi) ** 2 + 2.0 * np.cos(phi) * np.sin(0.5 * dl) ** 2
    out[..., 5] = Rd * omc - row_dot(w, e_r)
    return out


def lvc_to_basis(s: np.ndarray, R, frame: str, Rd=0.0) -> tuple[np.ndarray, np.ndarray]:
    """LVC state → (p, w) in the target basis, the inverse of :func:`basis_to_lvc`.

    Parameters
    ----------
    s : ndarray
        The LVC state, shape (..., 6).
    R : float or ndarray
        The target's radius, m.
    frame : str
        ``"curvilinear"`` or ``"rectilinear"``.
    Rd : float or ndarray
        The target's radial rate Ṙ, m/s.

    Returns
    -------
    p, w : ndarray
        Position and rotating-frame velocity in the target basis, each shape (..., 3).

    Raises
    ------
    ScenarioError
        A curvilinear state outside the coordinates' domain.
    """
    p = np.empty(s.shape[:-1] + (3,))
    w = np.empty_like(p)
    if frame == "rectilinear":
        p[..., 0], p[..., 1], p[..., 2] = -s[..., 2], s[..., 0], s[..., 1]
        w[..., 0], w[..., 1], w[..., 2] = -s[..., 5], s[..., 3], s[..., 4]
        return p, w
    x, y, z = s[..., 0], s[..., 1], s[..., 2]
    if np.any(z >= R) or np.any(np.abs(y) >= 0.5 * math.pi * R) or np.any(np.abs(x) > math.pi * R):
        raise ScenarioError(
            "curvilinear state outside the coordinates' domain (need z < R, |y| < πR/2, |x| ≤ πR,"
            f" R = {R:.6g} m); check the state and its unit",
            field="state",
        )
    dl, phi = x / R, y / R
    r = R - z
    cp = np.cos(phi)
    e_r, e_l, e_p = spherical_axes(dl, phi)
    p[..., 0] = -z * cp * np.cos(dl) - R * (2.0 * np.sin(0.5 * phi) ** 2 + 2.0 * cp * np.sin(0.5 * dl) ** 2)
    p[..., 1] = r * cp * np.sin(dl)
    p[..., 2] = r * np.sin(phi)
    # Spherical rates (module docstring), then w = (velocity in the rotating frame) − Ṙ r̂.
    rdot = Rd - s[..., 5]
    w[...] = (
        rdot[..., None] * e_r
        + (r * cp * (s[..., 3] - Rd * dl) / R)[..., None] * e_l
        + (r * (s[..., 4] - Rd * phi) / R)[..., None] * e_p
    )
    w[..., 0] -= Rd
    return p, w


def omega_cross(p: np.ndarray, omega) -> np.ndarray:
    """Ω × ρ in the target basis, Ω = ω ĥ = −ω ŷ: ω (−p_x, p_r, 0).

    Parameters
    ----------
    p : ndarray
        Positions ρ in the target basis, shape (..., 3).
    omega : float or ndarray
        The frame's rate ω, rad/s.

    Returns
    -------
    ndarray
        Shape (..., 3).
    """
    out = np.zeros_like(p)
    out[..., 0] = -omega * p[..., 1]
    out[..., 1] = omega * p[..., 0]
    return out


# --------------------------------------------------------------------------- from inertial states
def inertial_states(X, name: str) -> np.ndarray:
    """``X`` as finite float states of shape (6,) or (n, 6).

    Parameters
    ----------
    X : array_like
        Inertial states [r, v].
    name : str
        The field the errors name.

    Returns
    -------
    ndarray

    Raises
    ------
    ScenarioError
        Another shape, or a value that is not finite.
    """
    a = np.asarray(X, dtype=float)
    if a.shape[-1:] != (6,):
        raise ScenarioError(f"{name} must have shape (6,) or (n, 6), got {a.shape}", field=name)
    if not np.all(np.isfinite(a)):
        raise ScenarioError(f"{name} must be finite", field=name)
    return a


def _geometry(target: np.ndarray):
    """(E, R, Ṙ, θ̇): rows r̂, ĥ × r̂, −ĥ of the target basis (shape (..., 3, 3)), radius, radial rate and the
    frame's rate |h|/R², from the target's inertial state."""
    r, v = target[..., 0:3], target[..., 3:6]
    R = np.linalg.norm(r, axis=-1)
    h = np.cross(r, v)
    hn = np.linalg.norm(h, axis=-1)
    if np.any(R == 0.0) or np.any(hn <= 1e-12 * R * np.linalg.norm(v, axis=-1)):
        raise ScenarioError("the target's state has no orbit plane (zero radius, or velocity along the radius)",
                            field="target")
    rh = r / R[..., None]
    hh = h / hn[..., None]
    E = np.stack([rh, np.cross(hh, rh), -hh], axis=-2)
    return E, R, row_dot(r, v) / R, hn / (R * R)


def frame_axes(frame: str, target) -> np.ndarray:
    """Rotation from inertial components into a local orbital frame of the target.

    Parameters
    ----------
    frame : {"LVLH", "RIC", "HILL", "RSW", "RTN", "TNW"}
        Axes in the module's table (case-insensitive).
    target : array_like, shape (..., 6)
        The target's inertial state [r, v] (any one unit).

    Returns
    -------
    ndarray, shape (..., 3, 3)
        M with rows the frame's x, y, z axes in inertial components: ``u_frame = M @ u_inertial``,
        ``u_inertial = M.T @ u_frame`` (e.g. an impulse).
    """
    name = frame.upper() if isinstance(frame, str) else frame
    if name not in AXES_FRAMES:
        raise ScenarioError(f"unknown frame {frame!r}; use one of {', '.join(AXES_FRAMES)}", field="frame")
    X = inertial_states(target, "target")
    E, _, _, _ = _geometry(X)
    r_, s_, w_ = E[..., 0, :], E[..., 1, :], -E[..., 2, :]
    if name == "LVLH":
        return np.stack([s_, -w_, -r_], axis=-2)
    if name == "TNW":
        t_ = X[..., 3:6] / np.linalg.norm(X[..., 3:6], axis=-1)[..., None]
        return np.stack([t_, np.cross(w_, t_), w_], axis=-2)
    return np.stack([r_, s_, w_], axis=-2)


def _to_basis(target: np.ndarray, chaser: np.ndarray):
    """(p, w, R, Ṙ): the chaser's position and rotating-frame velocity in the target basis."""
    E, R, Rd, wt = _geometry(target)
    rel = chaser - target
    p = np.einsum("...ij,...j->...i", E, rel[..., 0:3])
    w = np.einsum("...ij,...j->...i", E, rel[..., 3:6]) - omega_cross(p, wt)
    return p, w, R, Rd


def _from_basis(target: np.ndarray, p: np.ndarray, w: np.ndarray) -> np.ndarray:
    E, _, _, wt = _geometry(target)
    out = np.empty(np.broadcast_shapes(target.shape, p.shape[:-1] + (6,)))
    out[..., 0:3] = target[..., 0:3] + np.einsum("...ji,...j->...i", E, p)
    out[..., 3:6] = target[..., 3:6] + np.einsum("...ji,...j->...i", E, w + omega_cross(p, wt))
    return out


def inertial_to_lvlh(target, chaser, frame: str = "curvilinear") -> np.ndarray:
    """The chaser's LVLH state relative to the target, from both inertial states.

    Parameters
    ----------
    target, chaser : array_like, shape (..., 6)
        Inertial states [r, v] in one frame and one unit (length, length/s).
    frame : {"curvilinear", "rectilinear"}
        The LVLH state's form (module docstring).

    Returns
    -------
    ndarray, shape (..., 6)
        [x, y, z, ẋ, ẏ, ż]: x downrange, y = −orbit normal, z toward the body, in the states' unit.
    """
    check_relative_frame(frame, "frame")
    T, C = inertial_states(target, "target"), inertial_states(chaser, "chaser")
    p, w, R, Rd = _to_basis(T, C)
    return basis_to_lvc(p, w, R, frame, Rd)


def lvlh_to_inertial(target, state, frame: str = "curvilinear") -> np.ndarray:
    """The chaser's inertial state from the target's and the LVLH state: the inverse of :func:`inertial_to_lvlh`.

    Parameters
    ----------
    target : array_like, shape (..., 6)
        The target's inertial state.
    state : array_like, shape (..., 6)
        [x, y, z, ẋ, ẏ, ż] in the target's unit.
    frame : {"curvilinear", "rectilinear"}

    Returns
    -------
    ndarray, shape (..., 6)
        The chaser's inertial [r, v].
    """
    check_relative_frame(frame, "frame")
    T, s = inertial_states(target, "target"), inertial_states(state, "state")
    _, R, Rd, _ = _geometry(T)
    p, w = lvc_to_basis(s, R, frame, Rd)
    return _from_basis(T, p, w)


def inertial_to_ric(target, chaser) -> np.ndarray:
    """The chaser's state in the target's rotating RIC/Hill frame (= CCSDS RSW/RTN), Basilisk's ``rv2hill``.

    ρ_H = E_H (r_c − r_t),  ρ′_H = E_H (v_c − v_t) − Ω × ρ_H,  Ω = (0, 0, |h|/|r_t|²) in RIC.

    Parameters
    ----------
    target, chaser : array_like, shape (..., 6)
        Inertial states in one frame and unit.

    Returns
    -------
    ndarray, shape (..., 6)
        [ρ_H, ρ′_H]: radial, in-track, cross-track position and rotating-frame velocity.
    """
    T, C = inertial_states(target, "target"), inertial_states(chaser, "chaser")
    p, w, _, _ = _to_basis(T, C)
    out = np.empty(p.shape[:-1] + (6,))
    out[..., 0:2], out[..., 2] = p[..., 0:2], -p[..., 2]
    out[..., 3:5], out[..., 5] = w[..., 0:2], -w[..., 2]
    return out


def ric_to_inertial(target, state) -> np.ndarray:
    """The chaser's inertial state from the target's and a RIC/Hill state: the inverse of :func:`inertial_to_ric`.

    Parameters
    ----------
    target : array_like, shape (..., 6)
    state : array_like, shape (..., 6)
        [ρ_H, ρ′_H] in the target's unit.

    Returns
    -------
    ndarray, shape (..., 6)
    """
    T, s = inertial_states(target, "target"), inertial_states(state, "state")
    p = np.stack([s[..., 0], s[..., 1], -s[..., 2]], axis=-1)
    w = np.stack([s[..., 3], s[..., 4], -s[..., 5]], axis=-1)
    return _from_basis(T, p, w)
