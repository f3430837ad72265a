"""Mapping between the relative LVC state and inertial states for a circular or elliptic target.

The LVLH state's two forms (``basis_to_lvc``, ``lvc_to_basis``) are :mod:`rpoplan.orbits._frames`'s, the
one home of the relative frames; this module gives the truth model's target orbits and their bases.

Inertial frame
--------------
Centred on the body, X-Y plane = the target's orbit plane, Z = the target's
orbit normal ĥ.  The target moves on the circle of radius ``R`` with mean
motion ω = sqrt(μ/R³) and argument of latitude u = ω (t − epoch)::

    r_t(t) = R (cos u, sin u, 0),      v_t(t) = R ω (−sin u, cos u, 0).

Target basis (rows of ``E(t)``): r̂ = r_t/R (up), x̂ = v_t/(Rω) (downrange),
ŷ = −ĥ.  The papers' LVLH axes are x̂, ŷ and ẑ = −r̂ (down), with
ŷ = ẑ × x̂ (Dannemiller Fig. 1; Zanetti & Clark, "RPOP reference
trajectory").  The frame rotates with Ω = ω ĥ.

Writing ρ = r_c − r_t for the chaser's position relative to the target,
``p = E ρ = (p_r, p_x, p_y)`` are its components in the target basis and
``w = E ρ̇ − E (Ω × ρ) = (E ρ̇)_r + ω p_x, (E ρ̇)_x − ω p_r, (E ρ̇)_y`` the
components of the velocity seen in the rotating frame.

Rectilinear LVLH
----------------
``x = p_x, y = p_y, z = −p_r`` and ``ẋ = w_x, ẏ = w_y, ż = −w_r``.

Curvilinear (Local Vertical Curvilinear, the default)
-----------------------------------------------------
Spherical coordinates of the chaser about the body's centre, with the
target's orbit plane as equator and the target's direction as zero
longitude: radius r, in-plane angle Δλ ahead of the target, latitude φ
toward −ĥ::

    x = R Δλ          (arc length along the target orbit)
    y = R φ           (cross-track arc)
    z = R − r         (target radius minus chaser radius; > 0 below the target)
    ẋ = R (λ̇ − ω),    ẏ = R φ̇,    ż = −ṙ

With the chaser's spherical unit vectors in the target basis::

    e_r = ( cos φ cos Δλ,  cos φ sin Δλ,  sin φ)
    e_λ = (−sin Δλ,        cos Δλ,        0    )
    e_φ = (−sin φ cos Δλ, −sin φ sin Δλ,  cos φ)

the rotating-frame velocity is w = ṙ e_r + r cos φ (λ̇ − ω) e_λ + r φ̇ e_φ, so
``ẋ = R (w·e_λ)/(r cos φ)``, ``ẏ = R (w·e_φ)/r``, ``ż = −w·e_r``.  Both
directions are evaluated without differences of large numbers:
``R − r = −(ρ·ρ + 2 R p_r)/(r + R)`` and
``p_r = −z cos φ cos Δλ − R (2 sin²(φ/2) + 2 cos φ sin²(Δλ/2))``, so a state
near the target keeps its relative precision.  The map is one-to-one for
|Δλ| < π, |φ| < π/2 and r > 0, and exactly invertible there.

Elliptic targets (:class:`KeplerOrbit`)
---------------------------------------
The target moves on its Kepler orbit (X toward perigee, u = θ the true anomaly,
r_t = p/(1 + e cos θ)); the target basis is the same with x̂ the local
horizontal (⊥ r̂, in the direction of motion, not along v_t), and the frame
rotates with Ω = θ̇ ĥ.  Rectilinear LVLH is then unambiguous (the frame of
Yamanaka & Ankersen, Orekit's ``LVLH_CCSDS``).  Curvilinear: the same spherical
coordinates scaled by the target's current radius R = r_t(t) — arc length
along the circle of radius r_t(t) through the target —, and their time
derivatives::

    x = R Δλ,  y = R φ,  z = R − r,   ẋ = Ṙ Δλ + R (λ̇ − θ̇),  ẏ = Ṙ φ + R φ̇,  ż = Ṙ − ṙ

Both agree with the rectilinear state to first order in the separation (the
order of the linear model), so a Yamanaka–Ankersen plan may be verified in
either; they differ at second order, as for a circular target.  With Ṙ = 0 and
θ̇ = ω these are the circular formulas above.

Impulse frame
-------------
A burn's components (Δvx, Δvy, Δvz) are applied along:

* curvilinear: the chaser's own local frame (e_λ, e_φ, −e_r) — local
  horizontal along the target's orbit direction, local horizontal toward
  −ĥ, local down — i.e. the LVLH frame of the chaser's position aligned with
  the curvilinear coordinate lines.  To first order in the separation this is
  the CW Δv; exactly, it changes ẋ by R/(r cos φ) Δvx and ẏ by R/r Δvy.
* rectilinear: the target's LVLH axes (x̂, ŷ, −r̂); this adds exactly
  (Δvx, Δvy, Δvz) to (ẋ, ẏ, ż).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._errors import ScenarioError
from ..dynamics import check_eccentricity
from ..orbits._frames import RELATIVE_FRAMES, check_relative_frame
from ..orbits._frames import basis_to_lvc, inertial_states, lvc_to_basis, omega_cross, row_dot, spherical_axes
from ..dynamics._kepler import eccentric_from_mean, mean_from_true, true_from_eccentric
from .._validate import number, positive
from .._units import BODIES, MU_EARTH, R_EARTH, radius_from_mean_motion

__all__ = [
    "FRAMES",
    "CircularOrbit",
    "KeplerOrbit",
    "orbit_of",
    "target_state",
    "lvc_to_inertial",
    "inertial_to_lvc",
    "impulse_axes",
    "relative_acceleration",
]

#: Accepted values of ``frame`` (the LVLH state's two forms, :data:`rpoplan.orbits.RELATIVE_FRAMES`).
FRAMES = RELATIVE_FRAMES


def check_frame(frame: str) -> str:
    """Return ``frame`` or raise naming the accepted values."""
    return check_relative_frame(frame, "frame")


@dataclass(frozen=True)
class CircularOrbit:
    """The target's circular orbit about a spherical body.

    Attributes
    ----------
    radius : float
        Orbit radius R, m.  Must exceed ``body_radius``.
    mu : float
        Gravitational parameter μ, m³/s² (default: Earth, WGS 84, see
        :data:`rpoplan._units.MU_EARTH`).
    body_radius : float
        Radius of the body, m (default: Earth's equatorial radius, WGS 84,
        :data:`rpoplan._units.R_EARTH`).
    epoch : float
        Time, s, at which the target crosses the inertial X axis (u = 0).
        Only fixes the inertial frame's orientation; relative motion does not
        depend on it.

    Raises
    ------
    ScenarioError
        A non-positive or non-finite value, or an orbit inside the body.
    """

    radius: float
    mu: float = MU_EARTH
    body_radius: float = R_EARTH
    epoch: float = 0.0

    def __post_init__(self):
        r = positive(self.radius, "target.radius", "m")
        mu = positive(self.mu, "target.mu", "m^3/s^2")
        rb = positive(self.body_radius, "target.body_radius", "m")
        ep = number(self.epoch, "target.epoch")
        if r <= rb:
            raise ScenarioError(
                f"the target orbit (radius {r / 1000:.1f} km) lies inside the body (radius {rb / 1000:.1f} km);"
                " give a longer period, a smaller mean motion or a larger radius",
                field="target.radius",
            )
        object.__setattr__(self, "radius", r)
        object.__setattr__(self, "mu", mu)
        object.__setattr__(self, "body_radius", rb)
        object.__setattr__(self, "epoch", ep)

    @property
    def omega(self) -> float:
        """Mean motion ω = sqrt(μ/R³), rad/s."""
        return math.sqrt(self.mu / self.radius**3)

    @property
    def period(self) -> float:
        """Period 2π/ω, s."""
        return 2.0 * math.pi / self.omega

    @classmethod
    def from_mean_motion(cls, omega: float, body: str = "earth", epoch: float = 0.0) -> "CircularOrbit":
        """The circular orbit of mean motion ``omega`` (rad/s): R = (μ/ω²)^(1/3).

        Parameters
        ----------
        omega : float
            Mean motion, rad/s (> 0).
        body : str
            Central body, as in a scenario's ``[target] body``.
        epoch : float
            Epoch of the orbit's phase 0, s.

        Returns
        -------
        orbit : CircularOrbit
            The orbit with its radius (m), the body's μ and radius.
        """
        w = positive(omega, "target.mean_motion", "rad/s")
        mu, rb = _body(body)
        return cls(radius=radius_from_mean_motion(w, mu), mu=mu, body_radius=rb, epoch=epoch)

    @classmethod
    def from_period(cls, period: float, body: str = "earth", epoch: float = 0.0) -> "CircularOrbit":
        """The circular orbit of period ``period`` (s).

        Parameters
        ----------
        period : float
            Orbital period, s (> 0).
        body : str
            Central body, as in a scenario's ``[target] body``.
        epoch : float
            Epoch of the orbit's phase 0, s.

        Returns
        -------
        orbit : CircularOrbit
            The orbit of mean motion 2π/period.
        """
        p = positive(period, "target.period", "s")
        return cls.from_mean_motion(2.0 * math.pi / p, body, epoch)

    @classmethod
    def from_target(cls, target, epoch: float = 0.0) -> "CircularOrbit":
        """From a scenario's :class:`rpoplan.Target` (its radius and body).

        Parameters
        ----------
        target : Target
            A scenario's target.
        epoch : float
            Epoch of the orbit's phase 0, s.

        Returns
        -------
        orbit : CircularOrbit
            The orbit of the target's radius (m) about its body.
        """
        mu, rb = _body(target.body)
        return cls(radius=target.radius_m, mu=mu, body_radius=rb, epoch=epoch)


@dataclass(frozen=True)
class KeplerOrbit:
    """The target's elliptic (or circular) Kepler orbit about a spherical body.

    Attributes
    ----------
    a : float
        Semi-major axis, m.
    e : float
        Eccentricity, 0 ≤ e < 1.
    mu : float
        Gravitational parameter, m³/s² (default: Earth, WGS 84).
    body_radius : float
        Radius of the body, m (default: Earth's equatorial radius, WGS 84).
    epoch : float
        Time, s, at which the target's true anomaly is ``theta0``.
    theta0 : float
        True anomaly at ``epoch``, rad (the inertial X axis points to perigee).

    Raises
    ------
    ScenarioError
        A non-positive or non-finite value, e outside [0, 1), or a perigee inside the body.
    """

    a: float
    e: float = 0.0
    mu: float = MU_EARTH
    body_radius: float = R_EARTH
    epoch: float = 0.0
    theta0: float = 0.0

    def __post_init__(self):
        a = positive(self.a, "target.semi_major_axis", "m")
        e = check_eccentricity(self.e)
        mu = positive(self.mu, "target.mu", "m^3/s^2")
        rb = positive(self.body_radius, "target.body_radius", "m")
        for k in ("epoch", "theta0"):
            object.__setattr__(self, k, number(getattr(self, k), f"target.{k}"))
        if a * (1.0 - e) <= rb:
            raise ScenarioError(
                f"the target orbit's perigee (radius {a * (1.0 - e) / 1000:.1f} km) lies inside the body (radius"
                f" {rb / 1000:.1f} km); give a larger semi-major axis or a smaller eccentricity",
                field="target.semi_major_axis")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "e", e)
        object.__setattr__(self, "mu", mu)
        object.__setattr__(self, "body_radius", rb)

    @property
    def omega(self) -> float:
        """Mean motion n = √(μ/a³), rad/s."""
        return math.sqrt(self.mu / self.a**3)

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.omega

    @property
    def p(self) -> float:
        """Semi-latus rectum a(1 − e²), m."""
        return self.a * (1.0 - self.e) * (1.0 + self.e)

    @property
    def mean_anomaly0(self) -> float:
        return float(mean_from_true(self.theta0, self.e))

    @classmethod
    def from_target(cls, target, epoch: float | None = None) -> "KeplerOrbit":
        """From a scenario's :class:`rpoplan.Target` (a, e, μ, its body, and its true anomaly at its epoch).

        Parameters
        ----------
        target : Target
            A scenario's target.
        epoch : float, optional
            Epoch of the target's true anomaly, s; the target's own when omitted.

        Returns
        -------
        orbit : KeplerOrbit
            The target's Kepler orbit (a in m, e, μ, the body's radius) with the true anomaly at ``epoch``.
        """
        _, rb = _body(target.body)
        return cls(a=target.radius_m, e=target.eccentricity, mu=target.mu, body_radius=rb,
                   epoch=target.epoch if epoch is None else epoch, theta0=target.true_anomaly)

    def eccentric_anomaly(self, t):
        """The eccentric anomaly at epochs, from Kepler's equation.

        Parameters
        ----------
        t : float or array_like
            Epochs, s.

        Returns
        -------
        E : float or ndarray
            The eccentric anomaly at each epoch, rad, shaped as ``t``.
        """
        return eccentric_from_mean(self.mean_anomaly0 + self.omega * (np.asarray(t, dtype=float) - self.epoch), self.e)


def _geometry(orbit, t, accel: bool = False):
    """(u, R, Ṙ, θ̇, θ̈) of the target at t: argument angle, radius, radial rate, rate and its derivative
    (and R̈ = Rθ̇² − μ/R² with ``accel``); exact zeros for a circular orbit."""
    if isinstance(orbit, CircularOrbit):
        out = (orbit.omega * (np.asarray(t, dtype=float) - orbit.epoch), orbit.radius, 0.0, orbit.omega, 0.0)
        return out + (0.0,) if accel else out
    e, p, mu = orbit.e, orbit.p, orbit.mu
    u = true_from_eccentric(orbit.eccentric_anomaly(t), e)
    rho = 1.0 + e * np.cos(u)
    R = p / rho
    w = math.sqrt(mu * p) / (R * R)
    Rd = math.sqrt(mu / p) * e * np.sin(u)
    out = (u, R, Rd, w, -2.0 * Rd * w / R)
    return out + (R * w * w - mu / (R * R),) if accel else out


def _body(body: str) -> tuple[float, float]:
    if body not in BODIES:
        raise ScenarioError(f"unknown body {body!r}; known: {', '.join(BODIES)}", field="target.body")
    return BODIES[body]


# --------------------------------------------------------------------------- basis
def _basis(orbit, t, u=None) -> np.ndarray:
    """E(t): rows r̂, x̂, ŷ = −ĥ of the target basis in inertial components, shape (..., 3, 3)."""
    u = _geometry(orbit, t)[0] if u is None else u
    c, s = np.cos(u), np.sin(u)
    E = np.zeros(u.shape + (3, 3))
    E[..., 0, 0], E[..., 0, 1] = c, s
    E[..., 1, 0], E[..., 1, 1] = -s, c
    E[..., 2, 2] = -1.0
    return E


def target_state(orbit, t) -> np.ndarray:
    """Inertial state [r_t, v_t] of the target at time(s) ``t``, shape (..., 6).

    Parameters
    ----------
    orbit : CircularOrbit or KeplerOrbit
    t : float or array_like
        Time(s), s.

    Returns
    -------
    X : ndarray, shape ``np.shape(t) + (6,)``
        r_t = R r̂, v_t = Ṙ r̂ + Rθ̇ x̂ (u the argument angle: ω (t − epoch) on a circular orbit, the true
        anomaly on a Kepler orbit); m and m/s, inertial frame of the module docstring.
    """
    u, R, Rd, w, _ = _geometry(orbit, t)
    E = _basis(orbit, t, u)
    R, Rd, w = (np.asarray(v, dtype=float)[..., None] for v in (R, Rd, w))
    out = np.empty(E.shape[:-2] + (6,))
    out[..., 0:3] = R * E[..., 0, :]
    out[..., 3:6] = R * w * E[..., 1, :] + Rd * E[..., 0, :]
    return out


def _relative_to_lvc(orbit, t, rel: np.ndarray, frame: str) -> np.ndarray:
    """Inertial relative state [ρ, ρ̇] (chaser − target) → LVC."""
    u, R, Rd, wt, _ = _geometry(orbit, t)
    E = _basis(orbit, t, u)
    p = np.einsum("...ij,...j->...i", E, rel[..., 0:3])
    w = np.einsum("...ij,...j->...i", E, rel[..., 3:6]) - omega_cross(p, wt)
    return basis_to_lvc(p, w, R, frame, Rd)


def _lvc_to_relative(orbit, t, s: np.ndarray, frame: str) -> np.ndarray:
    """LVC → inertial relative state [ρ, ρ̇]."""
    u, R, Rd, wt, _ = _geometry(orbit, t)
    p, w = lvc_to_basis(s, R, frame, Rd)
    E = _basis(orbit, t, u)
    out = np.empty(s.shape)
    out[..., 0:3] = np.einsum("...ji,...j->...i", E, p)
    out[..., 3:6] = np.einsum("...ji,...j->...i", E, w + omega_cross(p, wt))
    return out


def lvc_to_inertial(orbit, t, s, frame: str = "curvilinear") -> np.ndarray:
    """Inertial chaser state [r_c, v_c] (m, m/s) from a relative LVC state.

    Parameters
    ----------
    orbit : CircularOrbit or KeplerOrbit
    t : float or array_like
        Time(s), s; broadcast against the leading axes of ``s``.
    s : array_like, shape (6,) or (n, 6)
        [x, y, z, ẋ, ẏ, ż] in m and m/s (see the module docstring for the frames).
    frame : {"curvilinear", "rectilinear"}

    Returns
    -------
    ndarray, same shape as ``s``
    """
    check_frame(frame)
    s = inertial_states(s, "state")
    rel = _lvc_to_relative(orbit, t, s, frame)
    return target_state(orbit, t) + rel


def inertial_to_lvc(orbit, t, X, frame: str = "curvilinear") -> np.ndarray:
    """Relative LVC state from an inertial chaser state [r_c, v_c] (m, m/s); inverse of :func:`lvc_to_inertial`.

    Parameters
    ----------
    orbit : CircularOrbit or KeplerOrbit
    t : float or array_like
        Time(s), s; broadcast against the leading axes of ``X``.
    X : array_like, shape (6,) or (n, 6)
        Inertial chaser state [r_c, v_c], m and m/s (finite).
    frame : {"curvilinear", "rectilinear"}

    Returns
    -------
    s : ndarray, shape ``broadcast(t, X[..., 0]).shape + (6,)``
        [x, y, z, ẋ, ẏ, ż] relative to the target in the papers' frame, m and m/s.

    Raises
    ------
    ScenarioError
        Unknown frame, or a state of the wrong shape or not finite.
    """
    check_frame(frame)
    X = inertial_states(X, "inertial state")
    return _relative_to_lvc(orbit, t, X - target_state(orbit, t), frame)


def _impulse_basis(rel_p: np.ndarray, R, frame: str) -> np.ndarray:
    """Impulse axes as columns, in the target basis, shape (..., 3, 3)."""
    if frame == "rectilinear":
        M = np.zeros(rel_p.shape[:-1] + (3, 3))
        M[..., 1, 0] = 1.0  # x̂
        M[..., 2, 1] = 1.0  # ŷ
        M[..., 0, 2] = -1.0  # −r̂
        return M
    a = R + rel_p[..., 0]
    b, c = rel_p[..., 1], rel_p[..., 2]
    dl = np.arctan2(b, a)
    phi = np.arctan2(c, np.hypot(a, b))
    e_r, e_l, e_p = spherical_axes(dl, phi)
    return np.stack([e_l, e_p, -e_r], axis=-1)


def impulse_axes(orbit, t, X, frame: str = "curvilinear") -> np.ndarray:
    """Inertial unit vectors along which a burn's (Δvx, Δvy, Δvz) act, as columns.

    ``Δv_inertial = impulse_axes(...) @ [Δvx, Δvy, Δvz]``.  Curvilinear: the
    chaser's local (e_λ, e_φ, −e_r); rectilinear: the target's (x̂, ŷ, −r̂).

    Parameters
    ----------
    orbit : CircularOrbit or KeplerOrbit
    t : float
    X : array_like, shape (6,) or (3,)
        Inertial chaser state or position, m.
    frame : {"curvilinear", "rectilinear"}

    Returns
    -------
    axes : ndarray, shape (3, 3)
        Columns: the inertial unit vectors of the burn's x, y, z components.
    """
    check_frame(frame)
    X = np.asarray(X, dtype=float)
    u, R, _, _, _ = _geometry(orbit, t)
    E = _basis(orbit, t, u)
    p = E @ (X[:3] - target_state(orbit, t)[:3])
    return E.T @ _impulse_basis(p, R, frame)


def relative_acceleration(orbit, s, frame: str = "curvilinear", t=None) -> np.ndarray:
    """Coasting acceleration [ẍ, ÿ, z̈] of an LVC state under central gravity (the truth model).

    The two-body counterpart of the linear rows R(t) · s (Dannemiller eq. 10 for CW).

    Curvilinear (spherical coordinates r = R − z, Δλ = x/R, φ = y/R, R = r_t(t);
    no transverse forces)::

        r̈ = r φ̇² + r cos²φ λ̇² − μ/r²
        φ̈ = −2 ṙ φ̇ / r − sin φ cos φ λ̇²
        λ̈ = −2 ṙ λ̇ / r + 2 tan φ φ̇ λ̇,     λ̇ = θ̇ + Δλ̇
        ẍ = R̈ Δλ + 2Ṙ Δλ̇ + R (λ̈ − θ̈),  ÿ = R̈ φ + 2Ṙ φ̇ + R φ̈,  z̈ = R̈ − r̈

    (Ṙ = R̈ = θ̈ = 0 and θ̇ = ω on a circular orbit).  Rectilinear (rotating
    target frame, components along r̂, x̂, ŷ)::

        a = g(ρ) − 2 Ω × w − Ω̇ × ρ − Ω × (Ω × ρ),   g = −μ/|r_c|³ (ρ − f r_t)  (see _truth)

    Parameters
    ----------
    orbit : CircularOrbit or KeplerOrbit
    s : array_like, shape (6,) or (n, 6)
        LVC state(s), m and m/s.
    frame : {"curvilinear", "rectilinear"}
    t : float or array_like, optional
        Epoch(s), s: needed for an elliptic orbit (the frame's rate and the target's radius vary).

    Returns
    -------
    ndarray, shape (3,) or (n, 3), m/s²
    """
    check_frame(frame)
    s = inertial_states(s, "state")
    if t is None:
        if not isinstance(orbit, CircularOrbit):
            raise ScenarioError("the epoch t is needed for an elliptic target orbit", field="t")
        t = orbit.epoch
    _, R, Rd, w, wd, Rdd = _geometry(orbit, t, accel=True)
    mu = orbit.mu
    out = np.empty(s.shape[:-1] + (3,))
    if frame == "curvilinear":
        r = R - s[..., 2]
        rd = Rd - s[..., 5]
        dl = s[..., 0] / R
        phi = s[..., 1] / R
        dld = (s[..., 3] - Rd * dl) / R
        phid = (s[..., 4] - Rd * phi) / R
        lamd = w + dld
        cp, sp = np.cos(phi), np.sin(phi)
        out[..., 0] = R * (-2.0 * rd * lamd / r + 2.0 * np.tan(phi) * phid * lamd - wd) + Rdd * dl + 2.0 * Rd * dld
        out[..., 1] = R * (-2.0 * rd * phid / r - sp * cp * lamd**2) + Rdd * phi + 2.0 * Rd * phid
        out[..., 2] = Rdd - (r * phid**2 + r * cp**2 * lamd**2 - mu / r**2)
        return out
    p, v = lvc_to_basis(s, R, frame)
    q = (2.0 * R * p[..., 0] + row_dot(p, p)) / R**2
    f = np.expm1(1.5 * np.log1p(q))
    k = -mu / (R**3 * (1.0 + f))
    g = k[..., None] * p
    g[..., 0] -= k * f * R
    a = g - 2.0 * omega_cross(v, w) - omega_cross(p, wd)
    a[..., 0] += w**2 * p[..., 0]
    a[..., 1] += w**2 * p[..., 1]
    out[..., 0], out[..., 1], out[..., 2] = a[..., 1], a[..., 2], -a[..., 0]
    return out


def orbit_of(scenario, epoch: float | None = None):
    """The truth model's orbit of a scenario's target: a :class:`CircularOrbit` for e = 0 (inertial epoch at
    ``epoch``, default the scenario's t0), else its :class:`KeplerOrbit`."""
    tgt = scenario.target
    if tgt.eccentricity == 0.0:
        return CircularOrbit.from_target(tgt, epoch=scenario.t0 if epoch is None else epoch)
    return KeplerOrbit.from_target(tgt)
