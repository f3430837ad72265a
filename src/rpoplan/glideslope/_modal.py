"""The optimal glideslope boundary-value problem solved stably for any span.

Nondimensional form: τ = ωt, x̃ = D⁻¹x with D = diag(1, ω, ω³, ω²) (lengths
unchanged), so that dx̃/dτ = Ã x̃ with the O(1) matrix (eq. 45 over ω)::

    Ã = [[ 0,        1,    0,  0   ],
         [ 3s²,      0,    0, −1   ],
         [−9s²c²,    6sc,  0, −3s² ],
         [ 6sc,     −4,   −1,  0   ]]        s = sin θ, c = cos θ

Ã has the real eigenvalues ±a, ±b (eq. 54, a > b ≥ 0, a² − b² ≥ 4).  The
paper's eq. (47) inverts Φ_rλ(Δt): Φ has entries ~ e^{aωΔt}, Φ_rλ is rank one
to within e^{−(a−b)ωΔt}, so the costates lose ~ (a−b)ωΔt/ln 10 digits and
cosh overflows beyond ωΔt ≈ 236.  Here the solution is written with the
growing and the decaying exponentials separated, each referred to the end
where it is O(1)::

    x̃(τ) = v₋ₐ e^{−aτ} c₁ + v₊ₐ e^{−a(T−τ)} c₂ + slow(τ),         T = ωΔt

    slow(τ) = v₋ᵦ e^{−bτ} c₃ + v₊ᵦ e^{−b(T−τ)} c₄                 if bT > SLOW_SPLIT
            = (cosh(bτ) P + τ shc(bτ) ÃP) (c₃, c₄)                  otherwise

v_{±μ} = (μI ± Ã) P_μ w are the eigenvectors (P_a = (Ã² − b²I)/(a² − b²),
P_b = (a²I − Ã²)/(a² − b²) the spectral projectors, well conditioned since
a² − b² ≥ 4), P an orthonormal basis of the slow plane P_b.  The unsplit slow
form covers the V-bar, where ±b = 0 is a Jordan block, and small sin θ.  Every
factor is ≤ max(1, cosh SLOW_SPLIT) and nothing overflows for any T.  The four
c_k solve the 4×4 system of the state rows at τ = 0 and τ = T (solved, never
inverted); the costates are the bottom rows at τ = 0.

J* = ½∫(u_r² + u_t²) dt is a quadrature of the stable trajectory (every term
≥ 0, no cancelling difference): composite 20-point Gauss–Legendre on panels
that double in width away from both ends, [0, h₀], [h₀, 2h₀], [2h₀, 4h₀], …
For any rate μ, e^{−μτ} on a panel [τ₀, 2τ₀] is integrated to within
max_x e^{−x}(x/2)^{40}/40! ≈ 6e-14 of its peak, independently of μ, and the
first panel has μh₀ ≤ 2; so the rule is uniform in T with ~2 log₂(aT) panels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ._hyperbolic import shc, shc_scalar
from ._geometry import line_trig

__all__ = ["MIN_SPAN", "SHORT_SPAN", "SLOW_SPLIT", "Modes", "ModalArc", "eig_magnitudes", "nondimensional_matrix", "quadrature_nodes"]

#: Shortest span ωΔt the law accepts: the costates grow like 1/(ωΔt)³ and Φ_rλ's determinant
#: like (ωΔt)⁴, which would leave the double range well before ωΔt = 1e-77.
MIN_SPAN = 1e-9
#: a·ωΔt below which eq. (47) through Φ (Cayley–Hamilton) is used: there it loses at most
#: e^{(a−b)ωΔt} ≤ e⁸ ≈ 3000 ulps (7e-13; measured ≤ 2e-13), while the modal system, whose
#: columns differ by O(ωΔt), would lose ~ 1/(ωΔt)³ for short spans.  At and above it the
#: modal form is used (eq. 47 is the cheaper of the two per guidance call: benchmarks/results/glideslope.md).
SHORT_SPAN = 8.0
#: b·ωΔt above which the slow pair ±b is split into its decaying and growing modes
#: (below it cosh(bτ) ≤ cosh 2 = 3.8 and the Jordan limit b → 0 is exact).
SLOW_SPLIT = 2.0

_GL_X, _GL_W = np.polynomial.legendre.leggauss(20)


def eig_magnitudes(s: float) -> tuple[float, float]:
    """Nondimensional eigenvalue magnitudes (a, b) of Ã for s = sin θ (eq. 54).

    a² = 3s² + 2 + q, b² = 3s² + 2 − q with q = √(9s⁴ + 3s² + 4).  The minus
    branch is evaluated as b² = 9s²/a² (a²b² = 9s² is the constant term of
    the characteristic polynomial λ⁴ − 2(3s² + 2)λ² + 9s²): no cancellation
    as sin θ → 0.
    """
    s2 = s * s
    q = math.sqrt(9 * s2 * s2 + 3 * s2 + 4)
    a2 = 3 * s2 + 2 + q
    return math.sqrt(a2), math.sqrt(9 * s2 / a2)


def nondimensional_matrix(s: float, c: float) -> np.ndarray:
    """Ã = D⁻¹AD/ω of eq. (45), D = diag(1, ω, ω³, ω²)."""
    return np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [3 * s * s, 0.0, 0.0, -1.0],
            [-9 * s * s * c * c, 6 * s * c, 0.0, -3 * s * s],
            [6 * s * c, -4.0, -1.0, 0.0],
        ]
    )


def _image_vector(M: np.ndarray) -> np.ndarray:
    """Unit vector spanning the (rank-one) image of M: its longest column, normalised."""
    j = int(np.argmax(np.linalg.norm(M, axis=0)))
    v = M[:, j]
    return v / np.linalg.norm(v)


def _solve4(M: list, rhs: list) -> list:
    """Solve a 4×4 system by Gaussian elimination with partial pivoting (pure Python: no array overhead per call)."""
    r = [M[0] + [rhs[0]], M[1] + [rhs[1]], M[2] + [rhs[2]], M[3] + [rhs[3]]]
    for k in range(4):
        p, best = k, abs(r[k][k])
        for i in range(k + 1, 4):
            v = abs(r[i][k])
            if v > best:
                p, best = i, v
        if best == 0.0:
            raise ZeroDivisionError("singular boundary-value system")
        if p != k:
            r[k], r[p] = r[p], r[k]
        pk = r[k]
        piv = pk[k]
        for i in range(k + 1, 4):
            ri = r[i]
            f = ri[k] / piv
            if f:
                r[i] = [a - f * b for a, b in zip(ri, pk)]
    x3 = r[3][4] / r[3][3]
    x2 = (r[2][4] - r[2][3] * x3) / r[2][2]
    x1 = (r[1][4] - r[1][2] * x2 - r[1][3] * x3) / r[1][1]
    x0 = (r[0][4] - r[0][1] * x1 - r[0][2] * x2 - r[0][3] * x3) / r[0][0]
    return [x0, x1, x2, x3]


@dataclass(frozen=True, eq=False)
class Modes:
    """Modal data of Ã for one approach angle (nondimensional, independent of ω).

    Attributes
    ----------
    s, c : float
        sin θ, cos θ (sin θ snapped to 0 on the V-bar).
    a, b : float
        Eigenvalue magnitudes of Ã.
    At : ndarray, (4, 4)
    fast_m, fast_p : ndarray, (4,)
        Unit eigenvectors of −a and +a.
    slow, slow_A : ndarray, (4, 2)
        Orthonormal basis P of the ±b plane, and ÃP.
    slow_m, slow_p : ndarray, (4,) or None
        Unit eigenvectors of −b and +b (None on the V-bar, b = 0).
    """

    s: float
    c: float
    a: float
    b: float
    At: np.ndarray = field(repr=False)
    fast_m: np.ndarray = field(repr=False)
    fast_p: np.ndarray = field(repr=False)
    slow: np.ndarray = field(repr=False)
    slow_A: np.ndarray = field(repr=False)
    slow_m: np.ndarray | None = field(repr=False, default=None)
    slow_p: np.ndarray | None = field(repr=False, default=None)

    @classmethod
    def from_angle(cls, theta: float) -> "Modes":
        s, c = line_trig(theta)
        a, b = eig_magnitudes(s)
        At = nondimensional_matrix(s, c)
        I = np.eye(4)
        A2 = At @ At
        d = a * a - b * b
        Pa, Pb = (A2 - b * b * I) / d, (a * a * I - A2) / d
        fast_p, fast_m = _image_vector((a * I + At) @ Pa), _image_vector((a * I - At) @ Pa)
        U, _, _ = np.linalg.svd(Pb)
        slow = U[:, :2].copy()
        slow_m = slow_p = None
        if b > 0.0:
            slow_p, slow_m = _image_vector((b * I + At) @ slow), _image_vector((b * I - At) @ slow)
        return cls(s, c, a, b, At, fast_m, fast_p, slow, At @ slow, slow_m, slow_p)

    # -- pure-Python boundary solve (the per-call guidance path) ----------------------
    @property
    def _py(self):
        cache = self.__dict__.get("_py_cache")
        if cache is None:
            f = lambda v: tuple(float(t) for t in v)  # noqa: E731
            cache = (
                f(self.fast_m),
                f(self.fast_p),
                tuple(f(col) for col in self.slow.T),
                tuple(f(col) for col in self.slow_A.T),
                None if self.slow_m is None else f(self.slow_m),
                None if self.slow_p is None else f(self.slow_p),
            )
            object.__setattr__(self, "_py_cache", cache)
        return cache

    def split(self, span: float) -> bool:
        """True when the slow pair is split over a span T = ωΔt (bT > :data:`SLOW_SPLIT`)."""
        return self.b * span > SLOW_SPLIT

    def boundary_coefficients(self, z0, zT, span: float) -> tuple[list, bool]:
        """c₁…c₄ of the modal form for state z̃(0) = z0, z̃(T) = zT (nondimensional (r, v/ω))."""
        fm, fp, P, AP, sm, sp = self._py
        T = float(span)
        ea = math.exp(-self.a * T)
        split = self.split(T)
        if split:
            eb = math.exp(-self.b * T)
            s0 = ((sm[0], sp[0] * eb), (sm[1], sp[1] * eb))
            sT = ((sm[0] * eb, sp[0]), (sm[1] * eb, sp[1]))
        else:
            ch, tsh = math.cosh(self.b * T), T * shc_scalar(self.b * T)
            s0 = ((P[0][0], P[1][0]), (P[0][1], P[1][1]))
            sT = tuple((ch * P[0][i] + tsh * AP[0][i], ch * P[1][i] + tsh * AP[1][i]) for i in range(2))
        M = [
            [fm[0], fp[0] * ea, s0[0][0], s0[0][1]],
            [fm[1], fp[1] * ea, s0[1][0], s0[1][1]],
            [fm[0] * ea, fp[0], sT[0][0], sT[0][1]],
            [fm[1] * ea, fp[1], sT[1][0], sT[1][1]],
        ]
        return _solve4(M, [float(z0[0]), float(z0[1]), float(zT[0]), float(zT[1])]), split

    def initial_costates(self, z0, zT, span: float) -> tuple[float, float]:
        """Nondimensional (λ̃_r(0), λ̃_v(0)) of the arc from z0 to zT over T = ωΔt.

        The same system as :meth:`boundary_coefficients`, written out for the
        per-call guidance path (one exp or cosh per pair, one 4×4 solve).
        """
        fm, fp, P, AP, sm, sp = self._py
        T = float(span)
        ea = math.exp(-self.a * T)
        if self.b * T > SLOW_SPLIT:
            eb = math.exp(-self.b * T)
            p0, p1 = sm, sp
            m02, m03, m12, m13 = sm[0], sp[0] * eb, sm[1], sp[1] * eb
            m22, m23, m32, m33 = sm[0] * eb, sp[0], sm[1] * eb, sp[1]
            b2, b3 = (sm[2], sp[2] * eb), (sm[3], sp[3] * eb)
        else:
            bT = self.b * T
            ch, tsh = math.cosh(bT), T * shc_scalar(bT)
            p0, p1 = P
            q0, q1 = AP
            m02, m03, m12, m13 = p0[0], p1[0], p0[1], p1[1]
            m22, m23 = ch * p0[0] + tsh * q0[0], ch * p1[0] + tsh * q1[0]
            m32, m33 = ch * p0[1] + tsh * q0[1], ch * p1[1] + tsh * q1[1]
            b2, b3 = (p0[2], p1[2]), (p0[3], p1[3])
        c = _solve4(
            [[fm[0], fp[0] * ea, m02, m03], [fm[1], fp[1] * ea, m12, m13],
             [fm[0] * ea, fp[0], m22, m23], [fm[1] * ea, fp[1], m32, m33]],
            [float(z0[0]), float(z0[1]), float(zT[0]), float(zT[1])],
        )
        lr = fm[2] * c[0] + fp[2] * ea * c[1] + b2[0] * c[2] + b2[1] * c[3]
        lv = fm[3] * c[0] + fp[3] * ea * c[1] + b3[0] * c[2] + b3[1] * c[3]
        return lr, lv

    def arc(self, z0, zT, span: float) -> "ModalArc":
        cf, split = self.boundary_coefficients(z0, zT, span)
        return ModalArc(self, float(span), np.array(cf), split)


@dataclass(frozen=True, eq=False)
class ModalArc:
    """One solved arc in modal form (nondimensional); :meth:`state` evaluates x̃(τ)."""

    modes: Modes
    span: float
    coef: np.ndarray
    split: bool

    def state(self, tau) -> np.ndarray:
        """x̃(τ) = [r, v/ω, λ_r/ω³, λ_v/ω²], shape ``np.shape(tau) + (4,)``."""
        m, T, c = self.modes, self.span, self.coef
        tau = np.asarray(tau, dtype=float)
        t = tau[..., None]
        X = np.exp(-m.a * t) * (m.fast_m * c[0]) + np.exp(-m.a * (T - t)) * (m.fast_p * c[1])
        if self.split:
            X += np.exp(-m.b * t) * (m.slow_m * c[2]) + np.exp(-m.b * (T - t)) * (m.slow_p * c[3])
        else:
            sv, sav = m.slow @ c[2:], m.slow_A @ c[2:]
            X += np.cosh(m.b * t) * sv + (t * shc(m.b * t)) * sav
        return X


def quadrature_nodes(span: float, scale: float, *, uniform: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Composite 20-point Gauss–Legendre nodes and weights on [0, span].

    Panels double in width from both ends, starting at h₀ = min(span/2, 1/scale)
    (``scale`` the fastest rate of the integrand's exponentials over 2), see the
    module docstring; ``uniform`` adds that many equal panels' edges (for
    integrands with kinks, e.g. |u|).
    """
    T = float(span)
    half = 0.5 * T
    h0 = min(half, 1.0 / scale)
    left = [0.0, h0]
    while 2.0 * left[-1] < half:
        left.append(2.0 * left[-1])
    left.append(half)
    left = np.array(left)
    edges = np.concatenate([left, T - left[::-1]])
    if uniform:
        edges = np.concatenate([edges, np.linspace(0.0, T, uniform + 1)])
    edges = np.unique(edges)
    half_w = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    nodes = (mid[:, None] + half_w[:, None] * _GL_X[None, :]).ravel()
    weights = (half_w[:, None] * _GL_W[None, :]).ravel()
    return nodes, weights
