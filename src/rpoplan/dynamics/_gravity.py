"""The Earth's zonal harmonics, rotation and exponential atmosphere: the constants of the perturbed models.

One home for the perturbation constants that the J2-aware relative models (:mod:`._ss`) and the
perturbed truth model (:mod:`rpoplan.verify._forces`) share.

Zonal harmonics (EGM96, Lemoine et al. 1998, NASA/TP-1998-206861, the fully normalised C̄ₙ₀ of
its tide-free coefficient file, with its reference radius and GM): Jₙ = −√(2n + 1) C̄ₙ₀::

    C̄₂₀ = −0.484165371736e-3   → J2 =  1.0826266835532e-3
    C̄₃₀ =  0.957254173792e-6   → J3 = −2.5326564853322e-6
    C̄₄₀ =  0.539873863789e-6   → J4 = −1.619621591367e-6

The potential is U = −(μ/r) [1 − Σₙ Jₙ (a_e/r)ⁿ Pₙ(sin φ)] with a_e = 6 378 136.3 m (EGM96's
reference radius; the WGS 84 semi-major axis, the body radius elsewhere, is 0.7 m larger).

Earth's rotation rate ω_E = 7.292115e-5 rad/s (WGS 84, NIMA TR8350.2, Table 3.1): the atmosphere
co-rotates with it.

Exponential atmosphere (Vallado, *Fundamentals of Astrodynamics and Applications*, 4th ed., 2013,
Table 8-4): in each altitude band [h₀, next h₀), ρ = ρ₀ exp(−(h − h₀)/H), h = |r| − R⊕ (a spherical
Earth of the WGS 84 equatorial radius: the table's own altitude convention is spherical).
"""

from __future__ import annotations

import math
from bisect import bisect_right

import numpy as np

__all__ = ["J2", "J3", "J4", "ZONAL", "R_GRAVITY", "OMEGA_EARTH", "ATMOSPHERE", "density", "TRUTH_TERMS",
           "j2_acceleration"]

_C20, _C30, _C40 = -0.484165371736e-3, 0.957254173792e-6, 0.539873863789e-6

#: Unnormalised zonal coefficients Jₙ = −√(2n+1) C̄ₙ₀ of EGM96 (module docstring).
J2 = -math.sqrt(5.0) * _C20
J3 = -math.sqrt(7.0) * _C30
J4 = -3.0 * _C40

#: Zonal degree → Jₙ.
ZONAL = {2: J2, 3: J3, 4: J4}

#: Reference radius of the EGM96 coefficients, m.
R_GRAVITY = 6378136.3

#: Earth's rotation rate, rad/s (WGS 84).
OMEGA_EARTH = 7.292115e-5

#: The perturbations a truth model may switch on (scenario ``[truth]``, ``verify --truth``).
TRUTH_TERMS = ("j2", "j3", "j4", "drag")

#: Vallado (2013) Table 8-4: base altitude h₀ (km), nominal density ρ₀ (kg/m³), scale height H (km).
ATMOSPHERE = np.array([
    (0, 1.225, 7.249), (25, 3.899e-2, 6.349), (30, 1.774e-2, 6.682), (40, 3.972e-3, 7.554),
    (50, 1.057e-3, 8.382), (60, 3.206e-4, 7.714), (70, 8.770e-5, 6.549), (80, 1.905e-5, 5.799),
    (90, 3.396e-6, 5.382), (100, 5.297e-7, 5.877), (110, 9.661e-8, 7.263), (120, 2.438e-8, 9.473),
    (130, 8.484e-9, 12.636), (140, 3.845e-9, 16.149), (150, 2.070e-9, 22.523), (180, 5.464e-10, 29.740),
    (200, 2.789e-10, 37.105), (250, 7.248e-11, 45.546), (300, 2.418e-11, 53.628), (350, 9.518e-12, 53.298),
    (400, 3.725e-12, 58.515), (450, 1.585e-12, 60.828), (500, 6.967e-13, 63.822), (600, 1.454e-13, 71.835),
    (700, 3.614e-14, 88.667), (800, 1.170e-14, 124.64), (900, 5.245e-15, 181.05), (1000, 3.019e-15, 268.00),
])

# Plain lists: density() is called twice per right-hand side of the truth model, where a scalar bisect and
# math.exp cost a fraction of numpy's per-call overhead.
_H0 = [float(h) * 1000.0 for h in ATMOSPHERE[:, 0]]
_RHO0 = [float(r) for r in ATMOSPHERE[:, 1]]
_HS = [float(h) * 1000.0 for h in ATMOSPHERE[:, 2]]


def density(h: float) -> float:
    """Atmospheric density ρ(h), kg/m³, of the exponential model (module docstring); h in m above R⊕.

    Above 1000 km the last band continues (ρ < 3e-15 kg/m³); below 0 the sea-level band.
    """
    k = max(0, bisect_right(_H0, h) - 1)
    return _RHO0[k] * math.exp(-(h - _H0[k]) / _HS[k])


def j2_acceleration(r, mu: float, j2: float = J2, r_eq: float = R_GRAVITY) -> np.ndarray:
    """The J2 acceleration at equatorial position(s) r (..., 3), m/s²: the gradient of the potential's J2 term,
    −(3/2) J2 μ a_e²/r⁵ [x (1 − 5s²), y (1 − 5s²), z (3 − 5s²)], s = z/r."""
    r = np.asarray(r, dtype=float)
    R2 = np.sum(r * r, axis=-1)
    s2 = r[..., 2] ** 2 / R2
    c = -1.5 * j2 * mu * r_eq**2 / (R2 * R2 * np.sqrt(R2))
    return c[..., None] * np.stack([r[..., 0] * (1 - 5 * s2), r[..., 1] * (1 - 5 * s2), r[..., 2] * (3 - 5 * s2)],
                                   axis=-1)
