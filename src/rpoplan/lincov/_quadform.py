"""The distribution of ‖x‖ for a Gaussian vector x ~ N(μ, P), with rigorous error bounds.

With ``P = V Λ Vᵀ`` and ``b = Vᵀ μ``, ``Q = ‖x‖² = c₀ + Σ_j λ_j (z_j + b_j/√λ_j)²``
(z ~ N(0, I); c₀ = Σ b_j² over the null eigenvalues): a generalised
non-central chi-square.  With β_j = b_j² its characteristic function and
moment-generating function are::

    log φ(u) = i u c₀ + Σ_j [ −½ log(1 − 2iλ_j u) + i u β_j / (1 − 2iλ_j u) ]
    log M(t) = t c₀  + Σ_j [ −½ log(1 − 2λ_j t)  +   t β_j / (1 − 2λ_j t) ]      (t < 1/(2λ_max))

**CDF** (Davies 1973, "Numerical inversion of a characteristic function",
Biometrika 60(2)): the Gil-Pelaez integral of W = Q + τX (X ~ N(0, 1)
independent, τ ≥ 0, see below) discretised with step Δ = 2π/D, u_k = (k + ½)Δ::

    S(x) = ½ − Σ_{k=0}^{K−1} Im[φ(u_k) e^{−τ²u_k²/2} e^{−i u_k x}] / (π (k + ½))

1. *Aliasing.*  Untruncated, S(x) − F_W(x) lies in ``[−P(W < x − D), P(W > x + D)]``
   (the sum is the CDF folded with period 2D: docs/covariance.md derives it),
   and each tail is bounded by Chernoff's inequality ``P(W > y) ≤ min_t e^{−ty} M_W(t)``,
   ``P(W < y) ≤ min_t e^{ty} M_W(−t)`` (M_W(t) = M(t) e^{τ²t²/2}); D is chosen to
   make both ≤ ε/2 over the x of interest.
2. *Truncation.*  The terms left out beyond K sum to at most
   ``(1/π) ∫_{(K−½)Δ}^∞ |φ(u)| e^{−τ²u²/2}/u du`` (the integrand decreases),
   bounded in closed form with ``|φ(u)| = Π_j (1 + 4λ_j²u²)^{−1/4} exp(−2β_jλ_ju²/(1 + 4λ_j²u²))``:
   the first factor is at most ``(2λ_j u)^{−1/2}`` for the s largest λ and 1 for
   the others, the rest at most its value at the lower limit (and
   ``∫_U^∞ e^{−a u²}/u du = E₁(aU²)/2``).  K is the smallest with that bound ≤ ε/2.
3. *Smoothing.*  |φ(u)| decays only like a power of u, slowly when Q is close
   to a lower-dimensional or central form (a burn whose dispersion is as
   large as its nominal Δv): then τ > 0 makes the terms decay like a Gaussian,
   and ``F_W(x − c) − α ≤ F_Q(x) ≤ F_W(x + c) + α`` with ``α = P(τX > c)``
   brackets Q's CDF, c = 7τ (α < 1.3e-12).  τ is the smallest that keeps K ≤
   :data:`MAX_TERMS`; when the plain sum converges within :data:`DIRECT_TERMS`
   terms, τ = 0.

So every CDF value comes with a guaranteed bracket (up to rounding, which is
bounded and added), and a **quantile** with the bracket of the roots of the
bracket's two ends (safeguarded Newton steps; the density is the derivative
of the same sum).

**Mean of ‖x‖**: ``E‖x‖ = (1/(2√π)) ∫_0^∞ (1 − M(−s)) s^{−3/2} ds``, a smooth
real integral, by the trapezoidal rule in log s (exponentially convergent);
its error estimate is the difference from the rule with twice the step, plus
the closed-form bounds of the two tails cut off.  ``E‖x‖² = tr P + ‖μ‖²``
exactly, so ``Var ‖x‖ = E‖x‖² − (E‖x‖)²``.

Imports numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["NormDistribution", "CDF_TOL", "DIRECT_TERMS", "MAX_TERMS"]

#: Bound on the error of the CDF sum (aliasing + truncation), before smoothing's bracket.
CDF_TOL = 1e-11

#: Terms the plain (τ = 0) sum may take before smoothing is used instead.
DIRECT_TERMS = 20_000

#: Most terms of a smoothed sum (fixes the smallest τ, hence the accuracy, in hard cases).
MAX_TERMS = 60_000

#: c = SMOOTH_SIGMAS · τ: the shift of the smoothing bracket; P(X > 7) = 1.28e-12.
SMOOTH_SIGMAS = 7.0
_SMOOTH_ALPHA = 1.28e-12


def _e1_bound(z: float) -> float:
    """An upper bound of the exponential integral E₁(z) = ∫_z^∞ e^{−t}/t dt, z > 0: e^{−z} ln(1 + 1/z)."""
    return math.exp(-z) * math.log1p(1.0 / z) if z > 0 else math.inf


_CHUNK = 512


def _phases(x: np.ndarray, u: np.ndarray, delta: float) -> np.ndarray:
    """e^{−i u_k x} for u_k = (k + ½)Δ, (nx, K): exact exponentials every _CHUNK terms, powers of
    e^{−iΔx} in between (one complex product per term instead of a cos and a sin; the powers'
    rounding, ≤ _CHUNK ulps, is below the phase's own |u_k x| ulps)."""
    K = u.size
    if K <= _CHUNK:
        return np.exp(-1j * np.outer(x, u))
    n = -(-K // _CHUNK)
    steps = np.empty((x.size, _CHUNK), dtype=complex)
    steps[:, 0] = 1.0
    steps[:, 1:] = np.exp(-1j * delta * x)[:, None]
    np.cumprod(steps, axis=1, out=steps)
    anchors = np.exp(-1j * np.outer(x, u[:: _CHUNK]))  # (nx, n)
    out = (anchors[:, :, None] * steps[:, None, :]).reshape(x.size, n * _CHUNK)
    return out[:, :K]


@dataclass(frozen=True, eq=False)
class _Sum:
    """A planned CDF sum: step Δ, terms K, smoothing τ and its bracket shift c."""

    delta: float
    K: int
    tau: float
    phi: np.ndarray  # φ(u_k) e^{−τ²u_k²/2}, k = 0 … K−1
    u: np.ndarray

    @property
    def shift(self) -> float:
        return SMOOTH_SIGMAS * self.tau

    @property
    def alpha(self) -> float:
        return _SMOOTH_ALPHA if self.tau > 0 else 0.0


@dataclass(frozen=True, eq=False)
class NormDistribution:
    """The distribution of ``‖x‖``, x ~ N(μ, P) (module docstring).

    Attributes
    ----------
    lam : ndarray (r,)
        The positive eigenvalues λ_j of P, descending.
    beta : ndarray (r,)
        β_j = (v_jᵀ μ)² for their eigenvectors v_j.
    c0 : float
        Σ (v_jᵀ μ)² over the null eigenvectors: Q ≥ c₀ always.
    mean_square : float
        E‖x‖² = tr P + ‖μ‖².
    """

    lam: np.ndarray
    beta: np.ndarray
    c0: float
    mean_square: float

    @classmethod
    def of(cls, mean, cov) -> NormDistribution:
        """The distribution of ‖x‖ for x ~ N(``mean``, ``cov``).

        Parameters
        ----------
        mean : array_like (n,)
        cov : array_like (n, n)
            Symmetric positive semidefinite; eigenvalues below 1e-13 λ_max (roundoff of a
            singular covariance) are taken as 0.

        Returns
        -------
        NormDistribution
        """
        mu = np.asarray(mean, dtype=float).reshape(-1)
        P = np.asarray(cov, dtype=float)
        P = 0.5 * (P + P.T)
        lam, V = np.linalg.eigh(P)
        top = max(float(lam[-1]), 0.0) if lam.size else 0.0
        if lam.size and float(lam[0]) < -1e-10 * max(top, 1e-300):
            raise ValueError(f"the covariance is not positive semidefinite (eigenvalue {float(lam[0]):.3g})")
        b2 = (V.T @ mu) ** 2
        pos = lam > 1e-13 * top
        order = np.argsort(-lam[pos])
        lam_p = np.ascontiguousarray(lam[pos][order])
        beta = np.ascontiguousarray(b2[pos][order])
        c0 = float(b2[~pos].sum())
        return cls(lam_p, beta, c0, float(np.trace(P) + mu @ mu))

    # ------------------------------------------------------------------ moments
    @property
    def degenerate(self) -> bool:
        """Q is the constant c₀ (no variance)."""
        return self.lam.size == 0

    @property
    def mean_q(self) -> float:
        return self.c0 + float(np.sum(self.lam + self.beta))

    @property
    def std_q(self) -> float:
        return math.sqrt(float(np.sum(2 * self.lam**2 + 4 * self.lam * self.beta)))

    # ------------------------------------------------------------------ Chernoff tails of W = Q + τX
    def _saddle(self, tau, upper: bool, smooth: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(y, log bound) of the Chernoff bound at t(τ) for each τ: t = (1 − e^{−τ})/(2λ_max) for the upper
        tail, t = −(e^{τ} − 1)/(2λ_max) for the lower, so that τ ∈ [0, ∞) covers the whole range of t.

        ``1 − 2λ_j t`` is formed as ``(1 − r_j) + r_j e^{−τ}`` (r_j = λ_j/λ_max), which keeps
        its last digits near the pole t → 1/(2λ_max).  ``smooth``: the σ of the added normal.
        """
        lm = float(self.lam[0])
        r = (self.lam / lm)[None, :]
        tau = np.asarray(tau, dtype=float)[:, None]
        if upper:
            t = -np.expm1(-tau) / (2.0 * lm)
            one = (1.0 - r) + r * np.exp(-tau)
        else:
            t = -np.expm1(tau) / (2.0 * lm)
            one = 1.0 + r * np.expm1(tau)
        tt = t[:, 0]
        s2 = smooth * smooth
        logM = tt * self.c0 + np.sum(-0.5 * np.log(one) + t * self.beta / one, axis=1) + 0.5 * s2 * tt * tt
        y = self.c0 + np.sum(self.lam / one + self.beta / one**2, axis=1) + s2 * tt
        return y, -tt * y + logM

    def tail_points(self, eps, upper: bool, smooth: float = 0.0) -> np.ndarray:
        """For each eps a y with P(W > y) ≤ eps (``upper``) or P(W < y) ≤ eps (W = Q + smooth·X).

        Along t the saddle point y(t) = (log M)'(t) and the bound −t y + log M(t)
        are monotone, so bisection on t finds where the bound equals log eps; the
        end kept is the one on the safe side (bound ≤ eps), to 0.1 % in τ.

        Parameters
        ----------
        eps : array_like
            Tail probabilities, in (0, 1).
        upper : bool
            The upper tail (else the lower).
        smooth : float
            τ, the standard deviation of the smoothing term X ~ N(0, 1) added to Q = ‖x‖².

        Returns
        -------
        y : ndarray
            One Chernoff point of W per eps, in the units of ‖x‖² (c₀ for a degenerate distribution).
        """
        eps = np.atleast_1d(np.asarray(eps, dtype=float))
        if self.degenerate:
            return np.full(eps.shape, self.c0)
        target = np.log(eps)
        lo = np.zeros(eps.shape)
        hi = np.ones(eps.shape)
        for _ in range(12):  # grow the bracket: τ up to 300 (e^{±2τ} stays finite)
            over = self._saddle(hi, upper, smooth)[1] > target
            if not over.any():
                break
            lo = np.where(over, hi, lo)
            hi = np.where(over, np.minimum(2.0 * hi, 300.0), hi)
        while np.any(hi - lo > 1e-3 * hi):  # tail points to 0.1 % in τ, on the safe side
            mid = 0.5 * (lo + hi)
            over = self._saddle(mid, upper, smooth)[1] > target
            lo = np.where(over, mid, lo)
            hi = np.where(over, hi, mid)
        y = self._saddle(hi, upper, smooth)[0]
        return y if (upper or smooth > 0) else np.maximum(y, self.c0)

    def tail_point(self, eps: float, upper: bool, smooth: float = 0.0) -> float:
        """:meth:`tail_points` of one eps.

        Parameters
        ----------
        eps : float
            Tail probability, in (0, 1).
        upper : bool
            The upper tail (else the lower).
        smooth : float
            τ of the smoothed variable W = Q + τX.

        Returns
        -------
        y : float
            The Chernoff point, in the units of ‖x‖².
        """
        return float(self.tail_points([eps], upper, smooth)[0])

    # ------------------------------------------------------------------ truncation
    def _abs_phi(self, U: float) -> float:
        """sup_{u ≥ U} |φ(u)| (module docstring, point 2)."""
        lam, beta = self.lam, self.beta
        x = 4.0 * lam * lam * U * U
        return math.exp(float(np.sum(-0.25 * np.log1p(x) - 2.0 * beta * lam * U * U / (1.0 + x))))

    def _tail_bound(self, U: float, tau: float) -> float:
        """(1/π) ∫_U^∞ |φ(u)| e^{−τ²u²/2}/u du, bounded (module docstring, point 2)."""
        lam, beta = self.lam, self.beta
        e = math.exp(-float(np.sum(2.0 * beta * lam * U * U / (1.0 + 4.0 * lam * lam * U * U))))
        best = math.inf
        logp = 0.0
        for s in range(1, lam.size + 1):  # power decay of the s largest factors
            logp += -0.5 * math.log(2.0 * lam[s - 1] * U)
            best = min(best, math.exp(logp) * 2.0 / s)  # Π (2λ_j)^{-1/2} (2/s) U^{-s/2}
        if tau > 0:  # or the Gaussian factor, with |φ| at most its value at U
            best = min(best, self._abs_phi(U) * 0.5 * _e1_bound(0.5 * tau * tau * U * U))
        return e * best / math.pi

    def _truncation_point(self, eps: float, tau: float = 0.0) -> float:
        """Smallest U (to 0.1 %) with the truncation bound ≤ eps (inf if none is representable)."""
        f = self._tail_bound
        hi = 1.0 / float(self.lam[0])
        if f(hi, tau) <= eps:
            lo = hi / 4.0
            while f(lo, tau) <= eps:
                hi, lo = lo, lo / 4.0
                if lo < 1e-300:
                    return hi
        else:
            lo = hi
            while f(hi, tau) > eps:
                lo, hi = hi, hi * 4.0
                if hi > 1e300:
                    return math.inf
        while hi > lo * (1 + 1e-3):
            mid = math.sqrt(lo * hi)
            if f(mid, tau) > eps:
                lo = mid
            else:
                hi = mid
        return hi

    def _terms(self, x_lo: float, x_hi: float, eps: float, tau: float, tails=None) -> tuple[float, int]:
        """(Δ, K) of a sum accurate to ``eps`` on [x_lo, x_hi] with smoothing τ (module docstring)."""
        if tails is None or tau > 0:
            a = self.tail_point(0.5 * eps, upper=False, smooth=tau)
            b = self.tail_point(0.5 * eps, upper=True, smooth=tau)
        else:
            a, b = tails
        D = max(x_hi - a, b - x_lo, 1e-300)
        delta = 2.0 * math.pi / D
        U = self._truncation_point(0.5 * eps, tau)
        K = U / delta + 0.5
        return delta, (math.inf if not math.isfinite(K) else int(math.ceil(K)))

    def plan(self, x_lo: float, x_hi: float, eps: float = CDF_TOL, tails=None) -> _Sum:
        """The sum for every x in [x_lo, x_hi]: τ = 0 if that takes at most DIRECT_TERMS terms, else the
        smallest τ (to 1 %) whose sum takes at most MAX_TERMS.

        Parameters
        ----------
        x_lo, x_hi : float
            Range of the x (values of ‖x‖²) the CDF will be evaluated at.
        eps : float
            Aliasing + truncation bound.
        tails : (float, float), optional
            Chernoff points (a, b) with P(Q < a), P(Q > b) ≤ eps/2, if already known.

        Returns
        -------
        _Sum
        """
        delta, K = self._terms(x_lo, x_hi, eps, 0.0, tails)
        tau = 0.0
        if K > DIRECT_TERMS:
            lo, hi = 0.0, max(self.std_q, 1e-300)
            while self._terms(x_lo, x_hi, eps, hi)[1] > MAX_TERMS:
                hi *= 2.0
            while hi - lo > 1e-2 * hi:
                mid = 0.5 * (lo + hi)
                if self._terms(x_lo, x_hi, eps, mid)[1] > MAX_TERMS:
                    lo = mid
                else:
                    hi = mid
            tau = hi
            delta, K = self._terms(x_lo, x_hi, eps, tau)
        K = max(int(K), 1)
        u = (np.arange(K) + 0.5) * delta
        lam, beta = self.lam[None, :], self.beta[None, :]
        one = 1.0 - 2j * lam * u[:, None]
        lp = 1j * u * self.c0 + np.sum(-0.5 * np.log(one) + 1j * u[:, None] * beta / one, axis=1) - 0.5 * (tau * u) ** 2
        return _Sum(delta, K, tau, np.exp(lp), u)

    @staticmethod
    def _sums(x: np.ndarray, sm: _Sum):
        """S(x), its derivative and a bound on S's rounding error, for every x (module docstring).

        The rounding allowance counts the relative error of each term (a few ulps) and that of its
        phase u_k x (|u_k x| ulps): ``2.2e-16 Σ_k |φ(u_k)| (u_k |x| + 4) / (π (k + ½))``.
        """
        k = np.arange(sm.K) + 0.5
        w = _phases(x, sm.u, sm.delta) * sm.phi[None, :]  # (nx, K)
        S = 0.5 - (w.imag / k[None, :]).sum(axis=1) / math.pi
        dS = (sm.delta / math.pi) * w.real.sum(axis=1)
        a = np.abs(sm.phi) / (math.pi * k)
        rnd = 2.2e-16 * (float(np.abs(x).max()) * float(a @ sm.u) + 4.0 * float(a.sum()))
        return S, dS, rnd

    # ------------------------------------------------------------------ public: CDF and quantiles of Q
    def cdf_sq(self, x, eps: float = CDF_TOL) -> tuple[np.ndarray, np.ndarray]:
        """Guaranteed lower and upper bounds of P(‖x‖² ≤ x) at each x.

        Parameters
        ----------
        x : array_like
            Values of ‖x‖² (squared units).
        eps : float
            Aliasing + truncation bound of the sum (module docstring).

        Returns
        -------
        lo, hi : ndarray
            ``lo ≤ P(‖x‖² ≤ x) ≤ hi``, clipped to [0, 1].
        """
        xs = np.atleast_1d(np.asarray(x, dtype=float))
        if self.degenerate:
            v = (xs >= self.c0).astype(float)
            return v, v
        sm = self.plan(float(xs.min()), float(xs.max()), eps)
        c = sm.shift
        S_lo, _, r1 = self._sums(xs - c, sm)
        S_hi, _, r2 = self._sums(xs + c, sm)
        err = eps + max(r1, r2) + sm.alpha
        return np.clip(S_lo - err, 0.0, 1.0), np.clip(S_hi + err, 0.0, 1.0)

    def density_sq(self, x, eps: float = CDF_TOL) -> np.ndarray:
        """The density of ‖x‖² at each x (of W = Q + τX when smoothed: for drawing).

        Parameters
        ----------
        x : array_like
        eps : float
            Bound on the error of the series (aliasing + truncation).

        Returns
        -------
        f : ndarray
        """
        xs = np.atleast_1d(np.asarray(x, dtype=float))
        if self.degenerate:
            return np.zeros_like(xs)
        sm = self.plan(float(xs.min()), float(xs.max()), eps)
        return np.maximum(self._sums(xs, sm)[1], 0.0)

    def quantile_sq(self, p, eps: float = CDF_TOL) -> tuple[np.ndarray, np.ndarray]:
        """The p-quantiles of ‖x‖² (bracket midpoints) and a bound on each one's error (half the bracket).

        Parameters
        ----------
        p : array_like
            Probabilities in (0, 1).
        eps : float
            CDF accuracy of the sum.

        Returns
        -------
        q, err : ndarray
            Quantiles (squared units) and bounds on |q − true quantile|.
        """
        ps = np.atleast_1d(np.asarray(p, dtype=float))
        if np.any((ps <= 0) | (ps >= 1)):
            raise ValueError("probabilities must lie in (0, 1)")
        if self.degenerate:
            return np.full(ps.shape, self.c0), np.zeros(ps.shape)
        lo = self.tail_points(np.append(ps, 0.5 * eps), upper=False)
        hi = self.tail_points(np.append(1.0 - ps, 0.5 * eps), upper=True)
        tails = (float(lo[-1]), float(hi[-1]))
        lo, hi = lo[:-1], hi[:-1]
        sm = self.plan(float(lo.min()), float(hi.max()), eps, tails=tails)
        c = sm.shift
        err_f = eps + self._sums(hi[:1] + c, sm)[2] + sm.alpha
        # F_Q(x) ≥ S(x − c) − err and ≤ S(x + c) + err: the quantile lies between the roots of
        # S(y) = p + err shifted by +c and of S(y) = p − err shifted by −c.
        t_hi = np.minimum(ps + err_f, 1 - 1e-16)
        t_lo = np.clip(ps - err_f, 1e-300, None)
        y = self._solve(np.concatenate([t_lo, t_hi]), np.tile(lo - c, 2), np.tile(hi + c, 2), sm)
        n = ps.size
        q_lo, q_hi = y[:n] - c, y[n:] + c
        return 0.5 * (q_lo + q_hi), 0.5 * (q_hi - q_lo)

    def _solve(self, targets, lo, hi, sm: _Sum, iters: int = 100):
        """Roots of S(x) = target in [lo, hi], vectorised: Newton steps kept inside a shrinking bracket."""
        lo, hi = lo.copy(), hi.copy()
        x = np.clip(np.full(targets.shape, self.mean_q), lo, hi)
        for _ in range(iters):
            S, dS, rnd = self._sums(x, sm)
            f = S - targets
            lo = np.where(f < 0, x, lo)
            hi = np.where(f >= 0, x, hi)
            with np.errstate(divide="ignore", invalid="ignore"):
                step = np.where(dS > 0, f / dS, np.inf)
            nx = x - step
            bad = ~((nx > lo) & (nx < hi)) | ~np.isfinite(nx)
            nx = np.where(bad, 0.5 * (lo + hi), nx)
            # Converged: S meets the target to its own rounding, or the step is at the last digits.
            done = (np.abs(f) <= rnd) | (np.abs(nx - x) <= 1e-13 * np.maximum(np.abs(x), 1e-300))
            x = np.where(np.abs(f) <= rnd, x, nx)
            if np.all(done | (hi - lo <= 1e-14 * np.maximum(np.abs(hi), 1e-300))):
                break
        return x

    # ------------------------------------------------------------------ public: the norm
    def quantile(self, p, eps: float = CDF_TOL) -> tuple[np.ndarray, np.ndarray]:
        """The p-quantiles of ‖x‖ and bounds on their errors (from :meth:`quantile_sq`).

        Parameters
        ----------
        p : array_like
            Probabilities in (0, 1).
        eps : float

        Returns
        -------
        q, err : ndarray
            Bracket midpoints (length units) and half-widths.
        """
        q2, e2 = self.quantile_sq(p, eps)
        lo = np.sqrt(np.maximum(q2 - e2, 0.0))
        hi = np.sqrt(np.maximum(q2 + e2, 0.0))
        return 0.5 * (lo + hi), 0.5 * (hi - lo)

    def cdf(self, r, eps: float = CDF_TOL) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of P(‖x‖ ≤ r) (see :meth:`cdf_sq`).

        Parameters
        ----------
        r : array_like
            Values of ‖x‖ ≥ 0.
        eps : float

        Returns
        -------
        lo, hi : ndarray
        """
        r = np.asarray(r, dtype=float)
        return self.cdf_sq(np.square(r), eps)

    def density(self, r, eps: float = CDF_TOL) -> np.ndarray:
        """The density of ‖x‖ at r ≥ 0: ``2r f_Q(r²)`` (for drawing).

        Parameters
        ----------
        r : array_like
        eps : float

        Returns
        -------
        f : ndarray
        """
        r = np.atleast_1d(np.asarray(r, dtype=float))
        return 2.0 * r * self.density_sq(np.square(r), eps)

    def mean(self, tol: float = 1e-12) -> tuple[float, float]:
        """E‖x‖ and an estimate of its error (module docstring).

        Parameters
        ----------
        tol : float
            Relative size of the tails cut from the integral.

        Returns
        -------
        mean, err : float
            ``err`` is |trapezoid(h) − trapezoid(2h)| plus the bounds of the cut tails.
        """
        if self.degenerate:
            return math.sqrt(self.c0), 0.0
        m2 = self.mean_square
        eps = tol * math.sqrt(m2)
        # Tails: ∫_{-∞}^{ya} g ≤ 2 E[Q] e^{ya/2}, ∫_{yb}^{∞} g ≤ 2 e^{-yb/2}; each ≤ eps·√π (the 1/(2√π) factor).
        ya = 2.0 * math.log(eps * math.sqrt(math.pi) / (2.0 * m2))
        yb = -2.0 * math.log(eps * math.sqrt(math.pi) / 2.0)
        h = 0.05
        y = np.arange(ya, yb + h, h)
        s = np.exp(y)
        lam, beta = self.lam[None, :], self.beta[None, :]
        one = 1.0 + 2.0 * lam * s[:, None]
        logm = -s * self.c0 + np.sum(-0.5 * np.log1p(2.0 * lam * s[:, None]) - s[:, None] * beta / one, axis=1)
        g = -np.expm1(logm) * np.exp(-0.5 * y)
        fine = h * (g.sum() - 0.5 * (g[0] + g[-1]))
        coarse = 2 * h * (g[::2].sum() - 0.5 * (g[0] + g[::2][-1]))
        c = 1.0 / (2.0 * math.sqrt(math.pi))
        return c * fine, c * abs(fine - coarse) + 2 * eps

    def std(self, tol: float = 1e-12) -> tuple[float, float]:
        """The standard deviation of ‖x‖ and an estimate of its error.

        Parameters
        ----------
        tol : float

        Returns
        -------
        std, err : float
        """
        if self.degenerate:  # ‖x‖ is the constant √c₀: E‖x‖² − (E‖x‖)² would be roundoff, not 0
            return 0.0, 0.0
        m, em = self.mean(tol)
        var = max(self.mean_square - m * m, 0.0)
        sd = math.sqrt(var)
        err = (2 * m * em) / (2 * sd) if sd > 0 else math.sqrt(2 * m * em)
        return sd, err
