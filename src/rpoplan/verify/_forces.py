"""Perturbing forces of the truth model: the Earth's zonal harmonics J2–J4 and drag, and the target's frame.

Inertial frame: the Earth-centred equatorial frame (Z the rotation axis).  The target's orbit of
the scenario (:class:`~rpoplan.verify.CircularOrbit` or :class:`~rpoplan.verify.KeplerOrbit`) gives
its **osculating** Keplerian state at the scenario's t0, in its own orbit-plane frame; the
inclination i, the right ascension of the ascending node Ω and the argument of perigee ω place it
(r = R_z(Ω) R_x(i) R_z(ω) r_plane; on a circular orbit, whose plane frame has X toward the target at
t0, the last angle is the argument of latitude ω + θ at t0).  From there the target and the chaser are integrated together.

Accelerations (per unit mass), with s = z/r and a_e, Jₙ from :mod:`rpoplan.dynamics._gravity`
(the gradient of U = −(μ/r)[1 − Σ Jₙ (a_e/r)ⁿ Pₙ(s)])::

    J2:  −(3/2) J2 μ a_e²/r⁵ [x (1 − 5s²), y (1 − 5s²), z (3 − 5s²)]
    J3:  −(5/2) J3 μ a_e³/r⁷ [x (3z − 7z s²), y (3z − 7z s²), 6z² − 7z² s² − (3/5) r²]
    J4:  (15/8) J4 μ a_e⁴/r⁷ [x (1 − 14s² + 21s⁴), y (1 − 14s² + 21s⁴), z (5 − (70/3) s² + 21s⁴)]
    drag: −ρ(h) |v_r| v_r / (2B),   v_r = v − ω_E ẑ × r,   B = m/(C_D A)

(ρ(h) the exponential atmosphere, the atmosphere co-rotating with the Earth; B per vehicle.)

The target's LVLH frame is the one of its osculating state (r, v): r̂ = r/|r|, ĥ = r × v/|r × v|,
x̂ = ĥ × r̂, rows (r̂, x̂, ŷ = −ĥ).  It rotates with

    Ω = (h/r²) ĥ + (r a_h/h) r̂,     a_h = a·ĥ

(the second term: a force out of the orbit plane turns the plane about the radius), so relative
velocities are ρ̇ − Ω × ρ in it, exactly the time derivative of the relative coordinates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._errors import ScenarioError
from .._validate import finite_positive
from .._units import R_EARTH
from ..dynamics._gravity import OMEGA_EARTH, R_GRAVITY, TRUTH_TERMS, ZONAL, density

__all__ = ["Perturbations", "rotation_to_inertial", "frame_of"]


@dataclass(frozen=True)
class Perturbations:
    """Which perturbations the truth model includes, and the data they need.

    Attributes
    ----------
    terms : tuple of str
        A subset of ``("j2", "j3", "j4", "drag")`` (sorted, unique); empty: two-body.
    inclination : float
        The target orbit's inclination to the equator, rad (needed by any term: drag co-rotates).
    raan : float
        Right ascension of the ascending node, rad (no effect in an axially symmetric field: it only turns the
        inertial frame).
    node_angle : float
        Angle from the ascending node to the orbit's own X axis, rad: the argument of perigee for a
        :class:`~rpoplan.verify.KeplerOrbit` (X toward perigee), the argument of latitude at t0 for a
        :class:`~rpoplan.verify.CircularOrbit` (X toward the target at its epoch t0).
    target_ballistic, chaser_ballistic : float or None
        Ballistic coefficients B = m/(C_D A), kg/m² (needed with ``"drag"``).
    zonal : mapping degree → Jₙ, optional
        Overrides the EGM96 coefficients (tests scale J2 with it).
    """

    terms: tuple = ()
    inclination: float = math.nan
    raan: float = 0.0
    node_angle: float = 0.0
    target_ballistic: float | None = None
    chaser_ballistic: float | None = None
    zonal: tuple | None = None

    def __post_init__(self):
        terms = tuple(sorted(set(self.terms)))
        bad = [t for t in terms if t not in TRUTH_TERMS]
        if bad:
            raise ScenarioError(f"unknown truth term {bad[0]!r}; use any of {', '.join(TRUTH_TERMS)}", field="truth")
        object.__setattr__(self, "terms", terms)
        if not terms:
            return
        i = float(self.inclination)
        if not (math.isfinite(i) and 0.0 <= i <= math.pi):
            raise ScenarioError(
                f"a perturbed truth model ({', '.join(terms)}) needs the target's inclination in [0, 180] deg, got"
                f" {math.degrees(i) if math.isfinite(i) else i!r}; give [target] i_deg",
                field="target.i_deg")
        if "drag" in terms:
            for who in ("target", "chaser"):
                b = getattr(self, f"{who}_ballistic")
                if finite_positive(b) is None:
                    raise ScenarioError(
                        f"drag needs the {who}'s ballistic coefficient m/(C_D A) > 0 in kg/m², got {b!r}; give"
                        f" [truth] {who}_ballistic_coefficient", field=f"truth.{who}_ballistic_coefficient")

    @property
    def active(self) -> bool:
        return bool(self.terms)

    def coefficients(self) -> dict:
        """Degree → Jₙ of the zonal terms switched on.

        Returns
        -------
        coefficients : dict of int to float
            Jₙ (dimensionless) by degree n, for each of J2, J3, J4 in :attr:`terms` (EGM96 unless ``zonal``).
        """
        table = dict(self.zonal) if self.zonal is not None else ZONAL
        return {n: table[n] for n in (2, 3, 4) if f"j{n}" in self.terms}

    def label(self) -> str:
        """The force model's name for tables and figures.

        Returns
        -------
        label : str
            ``"two-body"``, or ``"two-body + "`` followed by the terms (``J2 + J3 + drag``).
        """
        return "two-body" if not self.terms else "two-body + " + " + ".join(t.upper() if t != "drag" else t
                                                                          for t in self.terms)

    def acceleration(self, mu: float):
        """A fast scalar function (x, y, z, vx, vy, vz, B) → (ax, ay, az): the perturbing acceleration, m/s².

        Parameters
        ----------
        mu : float
            Gravitational parameter of the central body, m³/s².

        Returns
        -------
        acc : callable
            ``acc(x, y, z, vx, vy, vz, B)`` of an equatorial inertial state (m, m/s) and a ballistic coefficient
            B (kg/m²) gives the perturbing acceleration (ax, ay, az), m/s², of the switched-on terms.
        """
        J = self.coefficients()
        j2, j3, j4 = J.get(2, 0.0), J.get(3, 0.0), J.get(4, 0.0)
        k2 = -1.5 * j2 * mu * R_GRAVITY**2
        k3 = -2.5 * j3 * mu * R_GRAVITY**3
        k4 = 1.875 * j4 * mu * R_GRAVITY**4
        drag = "drag" in self.terms
        we = OMEGA_EARTH
        rb = R_EARTH  # the table's altitudes: above a spherical Earth of the WGS 84 equatorial radius
        sqrt = math.sqrt

        def acc(x, y, z, vx, vy, vz, B):
            r2 = x * x + y * y + z * z
            r = sqrt(r2)
            s2 = z * z / r2
            ax = ay = az = 0.0
            if j2:
                c = k2 / (r2 * r2 * r)
                g = c * (1.0 - 5.0 * s2)
                ax += g * x
                ay += g * y
                az += c * (3.0 - 5.0 * s2) * z
            if j3:
                c = k3 / (r2 * r2 * r2 * r)
                g = c * z * (3.0 - 7.0 * s2)
                ax += g * x
                ay += g * y
                az += c * (6.0 * z * z - 7.0 * z * z * s2 - 0.6 * r2)
            if j4:
                c = k4 / (r2 * r2 * r2 * r)
                g = c * (1.0 - 14.0 * s2 + 21.0 * s2 * s2)
                ax += g * x
                ay += g * y
                az += c * (5.0 - 70.0 / 3.0 * s2 + 21.0 * s2 * s2) * z
            if drag:
                ux, uy = vx + we * y, vy - we * x
                vr = sqrt(ux * ux + uy * uy + vz * vz)
                d = -0.5 * density(r - rb) * vr / B
                ax += d * ux
                ay += d * uy
                az += d * vz
            return ax, ay, az

        return acc


def rotation_to_inertial(inclination: float, raan: float, angle: float) -> np.ndarray:
    """R_z(Ω) R_x(i) R_z(angle): orbit-plane components (X at ``angle`` before the target's t0 direction) → equatorial."""
    ci, si = math.cos(inclination), math.sin(inclination)
    co, so = math.cos(raan), math.sin(raan)
    ca, sa = math.cos(angle), math.sin(angle)
    Rz_o = np.array([[co, -so, 0.0], [so, co, 0.0], [0.0, 0.0, 1.0]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, ci, -si], [0.0, si, ci]])
    Rz_a = np.array([[ca, -sa, 0.0], [sa, ca, 0.0], [0.0, 0.0, 1.0]])
    return Rz_o @ Rx @ Rz_a


def frame_of(X: np.ndarray, a: np.ndarray):
    """The target's LVLH frame from its state(s) X (..., 6) and acceleration(s) a (..., 3) (module docstring).

    Returns
    -------
    E : ndarray (..., 3, 3)
        Rows r̂, x̂, ŷ = −ĥ.
    R, Rd : ndarray (...)
        |r| and ṙ.
    Omega : ndarray (..., 3)
        The frame's angular velocity in inertial components.
    """
    r, v = X[..., 0:3], X[..., 3:6]
    R = np.linalg.norm(r, axis=-1)
    rh = r / R[..., None]
    h = np.cross(r, v)
    hn = np.linalg.norm(h, axis=-1)
    hh = h / hn[..., None]
    xh = np.cross(hh, rh)
    E = np.stack([rh, xh, -hh], axis=-2)
    Rd = np.sum(rh * v, axis=-1)
    ah = np.sum(a * hh, axis=-1)
    Omega = (hn / R**2)[..., None] * hh + (R * ah / hn)[..., None] * rh
    return E, R, Rd, Omega
