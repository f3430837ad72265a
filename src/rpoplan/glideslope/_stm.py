"""The state transition matrix Φ(Δt) = e^{AΔt} of the optimal glideslope's state–costate system (eqs. 44–74).

Φ is computed five ways, all checked against an extended-precision reference:

* ``"expm"`` — :func:`scipy.linalg.expm` of the nondimensional matrix (reference);
* ``"cayley-hamilton"`` — eq. (52) with the coefficients α_k from the
  eigenvalue magnitudes computed once (eq. 54), evaluated in a form free of
  cancellation (see :func:`ch_coefficients`);
* ``"vandermonde"`` — eq. (56) literally (confluent rows, eq. 60 corrected,
  when sin θ = 0); kept for comparison: it loses ~ log10(1/(ωΔt)³) digits for
  short Δt;
* the analytic V-bar (eqs. 61–67) and R-bar (eqs. 69–74) matrices,
  :func:`stm_vbar`, :func:`stm_rbar`.

Φ grows like e^{aωΔt}: for long spans the law uses the modal form
(:mod:`._modal`) instead.  Lengths in metres, times in seconds, ω in rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._errors import ScenarioError
from ..dynamics import check_mean_motion as check_omega
from ._geometry import check_theta, is_vbar, line_trig
from ._hyperbolic import SERIES_LIMIT, alpha3_series, shc, shc_scalar
from ._modal import eig_magnitudes

__all__ = [
    "state_costate_matrix",
    "eigenvalues",
    "ch_coefficients",
    "CayleyHamilton",
    "stm",
    "stm_vbar",
    "stm_rbar",
    "stm_expm",
    "phi_rl_inv_vbar",
    "phi_rl_inv_rbar",
    "check_omega",
]

_STM_METHODS = ("cayley-hamilton", "expm", "vandermonde", "vbar", "rbar")


def state_costate_matrix(theta: float, omega: float) -> np.ndarray:
    """The 4×4 matrix A of eq. (45), ẋ = A x with x = [r, v, λ_r, λ_v].

    ::

        A = [[ 0,            1,            0,  0        ],
             [ 3ω²s²,        0,            0, −1        ],
             [−9ω⁴s²c²,      6ω³sc,        0, −3ω²s²    ],
             [ 6ω³sc,       −4ω²,         −1,  0        ]]

    with s = sin θ, c = cos θ.  Rows 3–4 are the costate equations (41)–(42).

    Parameters
    ----------
    theta : float
        Approach angle, rad, in [−π, π] (sin θ snapped to 0 on the V-bar).
    omega : float
        Mean motion, rad/s.

    Returns
    -------
    A : ndarray, shape (4, 4)
        SI units: entry (i, j) in units of ẋ_i / x_j (powers of ω up to ω⁴).
    """
    th = check_theta(theta)
    w = check_omega(omega)
    s, c = line_trig(th)
    return np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [3 * w**2 * s * s, 0.0, 0.0, -1.0],
            [-9 * w**4 * s * s * c * c, 6 * w**3 * s * c, 0.0, -3 * w**2 * s * s],
            [6 * w**3 * s * c, -4 * w**2, -1.0, 0.0],
        ]
    )


def _eig_magnitudes(theta: float) -> tuple[float, float]:
    """Nondimensional eigenvalue magnitudes (ã, b̃), λ = ±ã ω, ±b̃ ω (eq. 54); see :func:`eig_magnitudes`."""
    return eig_magnitudes(line_trig(theta)[0])


def eigenvalues(theta: float, omega: float) -> np.ndarray:
    """The four real eigenvalues of A, eq. (54): [+a, −a, +b, −b] (rad/s), a > b ≥ 0.

    Parameters
    ----------
    theta : float
        Approach angle, rad.
    omega : float
        Mean motion, rad/s.

    Returns
    -------
    eig : ndarray, shape (4,)
        ``[a, −a, b, −b] · ω``, 1/s; b = 0 on the V-bar, (a, b) = (3, 1) ω on the R-bar.
    """
    th = check_theta(theta)
    w = check_omega(omega)
    a, b = _eig_magnitudes(th)
    return np.array([a, -a, b, -b]) * w


def ch_coefficients(a: float, b: float, x) -> np.ndarray:
    """Cayley–Hamilton coefficients α̃_k of e^{Ãx} = Σ α̃_k Ã^k for eigenvalues ±a, ±b.

    Nondimensional: ``x = ωΔt``, ``a, b`` the eigenvalue magnitudes over ω;
    the dimensional coefficients of eq. (52) are α_k = α̃_k / ω^k.  Solving
    eq. (53) splits into even and odd parts because the eigenvalues come in
    ± pairs: with S(λ) = sinh(λx)/λ,

    ::

        α₀ + α₂ λ² = cosh(λx),   α₁ + α₃ λ² = S(λ)     at λ = a, b

        α₂ = (cosh ax − cosh bx)/(a² − b²) = (x²/2) shc((a+b)x/2) shc((a−b)x/2)
        α₀ = (a² cosh bx − b² cosh ax)/(a² − b²)
        α₁ = (a² S(b) − b² S(a))/(a² − b²)
        α₃ = (S(a) − S(b))/(a² − b²)                 (series for small ax)

    with shc(y) = sinh(y)/y.  These are the values of eq. (56) (and of the
    V-bar eqs. 61–64 as b → 0 and the R-bar eqs. 69–72 at a = 3, b = 1) but
    without the cancellation of eq. (56) as x → 0.  a² − b² ≥ 4 for every θ,
    so the division is always well conditioned.

    Parameters
    ----------
    a, b : float
        Eigenvalue magnitudes / ω, a > b ≥ 0.
    x : float or array_like
        ωΔt (any sign).

    Returns
    -------
    ndarray, shape ``np.shape(x) + (4,)``
    """
    x = np.asarray(x, dtype=float)
    xs = np.atleast_1d(x)
    al = np.empty(xs.shape + (4,))
    al[..., 0], al[..., 1], al[..., 2], a3 = _ch_formulas(a, b, xs, np.cosh, shc)
    small = _alpha3_by_series(a, xs)
    if np.any(small):
        a3[small] = alpha3_series(xs[small], a, b)
    al[..., 3] = a3
    return al.reshape(x.shape + (4,))


def _ch_formulas(a: float, b: float, x, cosh, shc_):
    """α̃₀, α̃₁, α̃₂ and the direct α̃₃ of :func:`ch_coefficients`: the one statement of the formulas.

    Arrays pass ``np.cosh`` and :func:`shc`; the per-call guidance path
    (:meth:`CayleyHamilton.alphas_scalar`) passes ``math.cosh`` and
    :func:`shc_scalar`, so both evaluate the same expressions.  α̃₃ cancels
    for small ax: the callers replace it by :func:`alpha3_series` where
    :func:`_alpha3_by_series` says so.

    Parameters
    ----------
    a, b : float
        Eigenvalue magnitudes / ω, a > b ≥ 0.
    x : float or ndarray
        ωΔt.
    cosh, shc_ : callable
        cosh and sinh(y)/y for the type of ``x``.

    Returns
    -------
    alphas : tuple of 4 floats or ndarrays
        α̃₀, α̃₁, α̃₂, α̃₃ (α̃₃ by the difference (S(a) − S(b))/(a² − b²)).
    """
    d = a * a - b * b
    ch_a, ch_b = cosh(a * x), cosh(b * x)
    S_a, S_b = x * shc_(a * x), x * shc_(b * x)  # S(λ) = sinh(λx)/λ, = x at λ = 0 (the V-bar's b)
    return (
        (a * a * ch_b - b * b * ch_a) / d,
        (a * a * S_b - b * b * S_a) / d,
        0.5 * x * x * shc_(0.5 * (a + b) * x) * shc_(0.5 * (a - b) * x),
        (S_a - S_b) / d,
    )


def _alpha3_by_series(a: float, x):
    """True (elementwise) where α̃₃ is summed as :func:`alpha3_series`: |ax| < :data:`SERIES_LIMIT`."""
    return abs(a * x) < SERIES_LIMIT


@dataclass(frozen=True, eq=False)
class CayleyHamilton:
    """Precomputed data for Φ(Δt) = e^{AΔt} by Cayley–Hamilton (eqs. 52–56).

    Build once per (θ, ω) with :meth:`from_angle`; then :meth:`stm` costs a
    few hyperbolic functions and a 4-term matrix sum per Δt.

    Attributes
    ----------
    theta, omega : float
        Approach angle (rad) and mean motion (rad/s).
    a, b : float
        Eigenvalue magnitudes over ω (eq. 54), λ = ±aω, ±bω.
    powers : ndarray, shape (4, 4, 4)
        I, A, A², A³.
    vandermonde_inv : ndarray, shape (4, 4)
        Λ⁻¹ of eq. (56) for the eigenvalues [a, −a, b, −b]ω (nondimensional:
        in units of ω), with the confluent row of eq. (60) when b = 0.
    """

    theta: float
    omega: float
    a: float
    b: float
    powers: np.ndarray = field(repr=False)
    vandermonde_inv: np.ndarray = field(repr=False)

    @classmethod
    def from_angle(cls, theta: float, omega: float) -> "CayleyHamilton":
        """The eigenvalue magnitudes, powers of A and Vandermonde inverse of one approach.

        Parameters
        ----------
        theta : float
            Approach angle, rad.
        omega : float
            Mean motion, rad/s.

        Returns
        -------
        ch : CayleyHamilton
            The checked θ and ω with a, b, I…A³ and Λ⁻¹ (read-only; the confluent row when b = 0, V-bar).
        """
        th = check_theta(theta)
        w = check_omega(omega)
        A = state_costate_matrix(th, w)
        pw = np.stack([np.eye(4), A, A @ A, A @ A @ A])
        a, b = _eig_magnitudes(th)
        lam = np.array([a, -a, b, -b])
        V = np.vander(lam, 4, increasing=True)
        if b == 0.0:
            # V-bar (is_vbar: b is snapped to 0): the distinct-eigenvalue system is singular.
            # Repeated eigenvalue 0: replace its second row by the derivative of
            # eq. (53) w.r.t. λ (eq. 60 corrected): x e^{λx} = Σ_k k α_k λ^{k−1}.
            V[3] = [0.0, 1.0, 0.0, 0.0]
        pw.setflags(write=False)
        Vi = np.linalg.inv(V)
        Vi.setflags(write=False)
        return cls(theta=th, omega=w, a=a, b=b, powers=pw, vandermonde_inv=Vi)

    def alphas_scalar(self, dt: float) -> tuple[float, float, float, float]:
        """Dimensional α_k(Δt) for one float Δt, in pure-Python arithmetic.

        The formulas of :func:`ch_coefficients` (:func:`_ch_formulas`) on
        floats: no array overhead, for the per-call guidance path.

        Parameters
        ----------
        dt : float
            Time span, s.

        Returns
        -------
        alphas : tuple of 4 float
            α₀ (dimensionless), α₁ (s), α₂ (s²), α₃ (s³) with Φ(Δt) = Σ α_k A^k.
        """
        a, b, w = self.a, self.b, self.omega
        x = w * dt
        a0, a1, a2, a3 = _ch_formulas(a, b, x, math.cosh, shc_scalar)
        if _alpha3_by_series(a, x):
            a3 = alpha3_series(x, a, b)
        return a0, a1 / w, a2 / (w * w), a3 / w**3

    def top_blocks(self, dt: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Φ_rr(Δt) and Φ_rλ(Δt) (eq. 46) as row-major 4-tuples, pure Python.

        Parameters
        ----------
        dt : float
            Time span, s.

        Returns
        -------
        phi_rr, phi_rl : tuple of 4 float
            The 2 × 2 blocks of Φ(Δt) mapping (r, v) and (λ_r, λ_v) to (r, v), each (row 0, col 0), (0, 1),
            (1, 0), (1, 1).
        """
        al = self.alphas_scalar(dt)
        P = self._top
        rows = [sum(al[k] * P[k][i] for k in range(4)) for i in range(8)]
        return (rows[0], rows[1], rows[4], rows[5]), (rows[2], rows[3], rows[6], rows[7])

    @property
    def _top(self):
        # First two rows of I, A, A², A³ flattened: [k][0..7], cached on first use.
        cache = self.__dict__.get("_top_cache")
        if cache is None:
            cache = tuple(tuple(float(v) for v in self.powers[k, :2, :].ravel()) for k in range(4))
            object.__setattr__(self, "_top_cache", cache)
        return cache

    def alphas(self, dt) -> np.ndarray:
        """Dimensional α_k(Δt) of eq. (52), shape ``np.shape(dt) + (4,)``.

        Parameters
        ----------
        dt : float or array_like
            Time spans, s.

        Returns
        -------
        alphas : ndarray, shape ``np.shape(dt) + (4,)``
            α₀ (dimensionless), α₁ (s), α₂ (s²), α₃ (s³) per span.
        """
        w = self.omega
        al = ch_coefficients(self.a, self.b, w * np.asarray(dt, dtype=float))
        return al / np.array([1.0, w, w * w, w**3])

    def alphas_vandermonde(self, dt) -> np.ndarray:
        """α_k(Δt) by eq. (56) literally: α = Λ⁻¹ e^{λΔt} (ill-conditioned for small ωΔt).

        Parameters
        ----------
        dt : float or array_like
            Time spans, s.

        Returns
        -------
        alphas : ndarray, shape ``np.shape(dt) + (4,)``
            α₀ … α₃ per span, dimensional as in :meth:`alphas` (a reference for it, not for use at small ωΔt).
        """
        w = self.omega
        x = np.atleast_1d(np.asarray(dt, dtype=float)) * w
        lam = np.array([self.a, -self.a, self.b, -self.b])
        rhs = np.exp(np.multiply.outer(x, lam))
        if self.b == 0.0:
            rhs[..., 3] = x  # x·e^{0·x}: the derivative row (eq. 60 corrected)
        al = rhs @ self.vandermonde_inv.T
        return (al / np.array([1.0, w, w * w, w**3])).reshape(np.shape(dt) + (4,))

    def stm(self, dt, *, method: str = "cayley-hamilton") -> np.ndarray:
        """Φ(Δt) = Σ α_k A^k (eq. 52), shape ``np.shape(dt) + (4, 4)``.

        Parameters
        ----------
        dt : float or array_like
            Time spans, s.
        method : {"cayley-hamilton", "vandermonde"}
            How the α_k are formed.

        Returns
        -------
        phi : ndarray, shape ``np.shape(dt) + (4, 4)``
            The transition matrix of x = [r, v, λ_r, λ_v] over each span.

        Raises
        ------
        ScenarioError
            An unknown ``method``.
        """
        if method == "cayley-hamilton":
            al = self.alphas(dt)
        elif method == "vandermonde":
            al = self.alphas_vandermonde(dt)
        else:
            raise ScenarioError(f"unknown method {method!r}; use 'cayley-hamilton' or 'vandermonde'", field="method")
        return np.einsum("...k,kij->...ij", al, self.powers)


def stm_vbar(omega: float, dt) -> np.ndarray:
    """Analytic Φ(Δt) for the V-bar and minus V-bar approaches (eqs. 61–66).

    ::

        α₂ = (cosh 2ωΔt − 1)/(4ω²),  α₃ = (sinh 2ωΔt − 2ωΔt)/(8ω³)      (63–64)
        Φ = [[1, Δt + 4ω²α₃,            α₃,            −α₂          ],
             [0, 1 + 4ω²α₂,             α₂,            −Δt − 4ω²α₃  ],
             [0, 0,                     1,              0            ],
             [0, −4ω²Δt − 16ω⁴α₃,      −Δt − 4ω²α₃,     1 + 4ω²α₂   ]]   (66)

    α₂, α₃ are evaluated by :func:`ch_coefficients` (a = 2, b = 0), which
    equals eqs. (63)–(64) but keeps full precision for small ωΔt.

    Parameters
    ----------
    omega : float
        Mean motion, rad/s.
    dt : float or array_like
        Time span(s), s.

    Returns
    -------
    Phi : ndarray, shape ``np.shape(dt) + (4, 4)``
        On x = [r, v, λ_r, λ_v], SI units.
    """
    w = check_omega(omega)
    dt = np.asarray(dt, dtype=float)
    al = ch_coefficients(2.0, 0.0, w * dt)
    a2, a3 = al[..., 2] / w**2, al[..., 3] / w**3
    P = np.zeros(dt.shape + (4, 4))
    P[..., 0, 0] = 1.0
    P[..., 0, 1] = dt + 4 * w**2 * a3
    P[..., 0, 2] = a3
    P[..., 0, 3] = -a2
    P[..., 1, 1] = 1 + 4 * w**2 * a2
    P[..., 1, 2] = a2
    P[..., 1, 3] = -dt - 4 * w**2 * a3
    P[..., 2, 2] = 1.0
    P[..., 3, 1] = -4 * w**2 * dt - 16 * w**4 * a3
    P[..., 3, 2] = -dt - 4 * w**2 * a3
    P[..., 3, 3] = 1 + 4 * w**2 * a2
    return P


def phi_rl_inv_vbar(omega: float, dt) -> np.ndarray:
    """Φ_rλ⁻¹(Δt) for V-bar, eq. (67)::

        1/(α₂² − α₃(Δt + 4ω²α₃)) · [[−Δt − 4ω²α₃, α₂], [−α₂, α₃]]

    Parameters
    ----------
    omega : float
        Mean motion, rad/s.
    dt : float or array_like
        Time span(s), s (≠ 0: Φ_rλ(0) = 0 is singular).

    Returns
    -------
    inv : ndarray, shape ``np.shape(dt) + (2, 2)``
        Inverse of the (r, v) × (λ_r, λ_v) block of :func:`stm_vbar`, SI units.
    """
    w = check_omega(omega)
    dt = np.asarray(dt, dtype=float)
    al = ch_coefficients(2.0, 0.0, w * dt)
    a2, a3 = al[..., 2] / w**2, al[..., 3] / w**3
    g = dt + 4 * w**2 * a3
    return _inverse_top_right(a2, a3, g)


def stm_rbar(omega: float, dt) -> np.ndarray:
    """Analytic Φ(Δt) for the R-bar approach (eqs. 69–73), eigenvalues ±ω, ±3ω.

    ::

        α₀ = (9 cosh ωΔt − cosh 3ωΔt)/8             α₁ = (9 sinh ωΔt − sinh(3ωΔt)/3)/(8ω)
        α₂ = (cosh 3ωΔt − cosh ωΔt)/(8ω²)            α₃ = (sinh 3ωΔt − 3 sinh ωΔt)/(24ω³)
        Φ = [[α₀+3ω²α₂,          α₁+7ω²α₃,          α₃,             −α₂              ],
             [3ω²α₁+21ω⁴α₃,      α₀+7ω²α₂,          α₂,             −α₁−10ω²α₃       ],
             [36ω⁶α₃,            12ω⁴α₂,            α₀+3ω²α₂,       −3ω²α₁−21ω⁴α₃    ],
             [−12ω⁴α₂,          −4ω²α₁−40ω⁴α₃,     −α₁−7ω²α₃,        α₀+7ω²α₂        ]]  (73)

    The α_k are evaluated by :func:`ch_coefficients` (a = 3, b = 1): equal to
    eqs. (69)–(72), without their cancellation for small ωΔt.

    Parameters
    ----------
    omega : float
        Mean motion, rad/s.
    dt : float or array_like
        Time span(s), s.

    Returns
    -------
    Phi : ndarray, shape ``np.shape(dt) + (4, 4)``
        On x = [r, v, λ_r, λ_v], SI units.
    """
    w = check_omega(omega)
    dt = np.asarray(dt, dtype=float)
    al = ch_coefficients(3.0, 1.0, w * dt)
    a0, a1, a2, a3 = al[..., 0], al[..., 1] / w, al[..., 2] / w**2, al[..., 3] / w**3
    w2, w4 = w * w, w**4
    P = np.empty(dt.shape + (4, 4))
    P[..., 0, :] = np.stack([a0 + 3 * w2 * a2, a1 + 7 * w2 * a3, a3, -a2], axis=-1)
    P[..., 1, :] = np.stack([3 * w2 * a1 + 21 * w4 * a3, a0 + 7 * w2 * a2, a2, -a1 - 10 * w2 * a3], axis=-1)
    P[..., 2, :] = np.stack([36 * w**6 * a3, 12 * w4 * a2, a0 + 3 * w2 * a2, -3 * w2 * a1 - 21 * w4 * a3], axis=-1)
    P[..., 3, :] = np.stack([-12 * w4 * a2, -4 * w2 * a1 - 40 * w4 * a3, -a1 - 7 * w2 * a3, a0 + 7 * w2 * a2], axis=-1)
    return P


def phi_rl_inv_rbar(omega: float, dt) -> np.ndarray:
    """Φ_rλ⁻¹(Δt) for R-bar, eq. (74) corrected (α₁ where the text has Δt)::

        1/(α₂² − α₃(α₁ + 10ω²α₃)) · [[−α₁ − 10ω²α₃, α₂], [−α₂, α₃]]

    Parameters
    ----------
    omega : float
        Mean motion, rad/s.
    dt : float or array_like
        Time span(s), s (≠ 0: Φ_rλ(0) = 0 is singular).

    Returns
    -------
    inv : ndarray, shape ``np.shape(dt) + (2, 2)``
        Inverse of the (r, v) × (λ_r, λ_v) block of :func:`stm_rbar`, SI units.
    """
    w = check_omega(omega)
    dt = np.asarray(dt, dtype=float)
    al = ch_coefficients(3.0, 1.0, w * dt)
    a1, a2, a3 = al[..., 1] / w, al[..., 2] / w**2, al[..., 3] / w**3
    g = a1 + 10 * w**2 * a3
    return _inverse_top_right(a2, a3, g)


def _inverse_top_right(a2, a3, g) -> np.ndarray:
    """Inverse of Φ_rλ = [[α₃, −α₂], [α₂, −g]] (eqs. 67 and 74, with g their bottom-right entry)."""
    det = a2 * a2 - a3 * g
    out = np.empty(np.shape(det) + (2, 2))
    out[..., 0, 0] = -g / det
    out[..., 0, 1] = a2 / det
    out[..., 1, 0] = -a2 / det
    out[..., 1, 1] = a3 / det
    return out


def stm_expm(theta: float, omega: float, dt) -> np.ndarray:
    """Φ(Δt) by :func:`scipy.linalg.expm`, on the nondimensional matrix.

    A mixes entries from 1 to ω⁴ ≈ 1e-12 (SI); ``expm(A Δt)`` is accurate
    only relative to its largest entry, so its small entries can be wrong
    in the leading digit (measured: 1e-2 relative at θ = 1e-6 rad).  With
    D = diag(1, ω, ω³, ω²) (the units of r, v, λ_r, λ_v over a length) and
    τ = ωΔt, Ã = D⁻¹AD/ω has O(1) entries and Φ = D e^{Ãτ} D⁻¹.

    Parameters
    ----------
    theta : float
        Approach angle, rad.
    omega : float
        Mean motion, rad/s.
    dt : float or array_like
        Time span(s), s.

    Returns
    -------
    Phi : ndarray, shape ``np.shape(dt) + (4, 4)``
        On x = [r, v, λ_r, λ_v], SI units (one ``expm`` per span).
    """
    from scipy.linalg import expm

    w = check_omega(omega)
    d = np.array([1.0, w, w**3, w**2])
    At = state_costate_matrix(theta, w) * d[None, :] / d[:, None] / w
    dts = np.asarray(dt, dtype=float)
    flat = [expm(At * (w * t)) for t in dts.reshape(-1)]
    return (np.array(flat) * d[:, None] / d[None, :]).reshape(dts.shape + (4, 4))


def stm(theta: float, omega: float, dt, *, method: str = "cayley-hamilton") -> np.ndarray:
    """Φ_A(Δt) = e^{AΔt} of eq. (46) by the chosen method.

    Parameters
    ----------
    theta : float
        Approach angle, rad.
    omega : float
        Mean motion, rad/s.
    dt : float or array_like
        Time span(s), s.
    method : {"cayley-hamilton", "expm", "vandermonde", "vbar", "rbar"}
        ``"vbar"`` needs sin θ = 0 and ``"rbar"`` θ = π/2.

    Returns
    -------
    ndarray, shape ``np.shape(dt) + (4, 4)``
    """
    if method not in _STM_METHODS:
        raise ScenarioError(f"unknown method {method!r}; use one of {', '.join(_STM_METHODS)}", field="method")
    th = check_theta(theta)
    if method == "expm":
        return stm_expm(th, omega, dt)
    if method == "vbar":
        if not is_vbar(th):
            raise ScenarioError(f"the V-bar matrix (eq. 66) needs θ = 0 or ±π, got θ = {th!r} rad", field="theta")
        return stm_vbar(omega, dt)
    if method == "rbar":
        if th != math.pi / 2:
            raise ScenarioError(f"the R-bar matrix (eq. 73) needs θ = π/2, got θ = {th!r} rad", field="theta")
        return stm_rbar(omega, dt)
    return CayleyHamilton.from_angle(th, omega).stm(dt, method=method)


# --------------------------------------------------------------------------- the law
