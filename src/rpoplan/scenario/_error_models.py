"""Navigation and burn-execution error models of the ``[dispersion]`` table.

Three error sources act on a plan flown from a dispersed initial state
(docs/covariance.md):

* **navigation** — at each burn the guidance sees the true pre-burn state plus a
  zero-mean Gaussian error ``n_k ~ N(0, N_k)`` in LVLH, independent of the
  initial state, of the execution errors and of the other burns' navigation
  errors.  ``N_k`` is a fixed covariance (``sigma`` or ``covariance``) or
  range-scaled: per axis ``σ_r = √((f_r ρ)² + σ_r0²)`` and
  ``σ_v = √((f_v ρ)² + σ_v0²)``, ρ the *nominal* range at the burn (the
  nominal plan's, so the model stays linear and Gaussian);
* **execution** (Gates 1963) — a commanded Δv ``c`` is delivered as
  ``((1 + ε_p)|c| + ε_f) R(θ) ĉ``: a proportional magnitude error ε_p ~ N(0, σ_p²)
  (a fraction of |c|), a fixed magnitude error ε_f ~ N(0, σ_f²) (length unit/s)
  and a pointing error θ, a rotation of ĉ by the angle vector θ ⊥ ĉ whose two
  components are N(0, σ_θ²) each (σ_θ per axis, rad; the total angle |θ| is
  Rayleigh with scale σ_θ);
* **guidance** — ``closed-loop``: each burn re-targets the remaining
  constraints from the navigated state; ``open-loop``: the whole plan is
  targeted once, at the first burn, from the navigated state there, and every
  later burn is executed as planned.

Each model has a default for every burn and optional per-burn entries.
This module imports numpy only.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._errors import ScenarioError, suggest
from ._validate import check_keys, keys, number as _num, table

__all__ = [
    "DEFAULT_GUIDANCE",
    "GUIDANCE_MODES",
    "ExecutionError",
    "GatesSpec",
    "NavigationError",
    "NavigationSpec",
    "check_guidance",
    "execute_gates",
    "parse_execution",
    "parse_navigation",
]

#: Accepted guidance modes (module docstring).
GUIDANCE_MODES = ("closed-loop", "open-loop")

#: The mode when ``[dispersion] guidance`` is not given: the way MM_CW_TGT is flown.
DEFAULT_GUIDANCE = "closed-loop"

#: A 1σ proportional magnitude error at or beyond this fraction is refused: the
#: delivered magnitude would be negative in a sizeable share of burns.
MAX_PROPORTIONAL = 0.5

#: Largest accepted 1σ pointing error, rad (10°): thrusters are pointed to a
#: degree or better, and a larger value is most often degrees typed as radians.
MAX_POINTING = math.radians(10.0)

_RANGE_KEYS = ("position_per_range", "velocity_per_range", "position_floor", "velocity_floor")
_NAV_KEYS = ("sigma", "covariance", *_RANGE_KEYS)
_GATES_KEYS = ("proportional", "fixed", "pointing", "pointing_deg")


def check_guidance(mode: Any, field: str = "dispersion.guidance") -> str:
    """``mode`` if it is a guidance mode, else a ScenarioError naming them.

    Parameters
    ----------
    mode : str
    field : str

    Returns
    -------
    mode : str
        ``"closed-loop"`` or ``"open-loop"``.
    """
    if not isinstance(mode, str) or mode not in GUIDANCE_MODES:
        hint = suggest(mode, GUIDANCE_MODES) if isinstance(mode, str) else ""
        raise ScenarioError(
            f"unknown guidance mode {mode!r}{hint}; use 'closed-loop' (each burn re-targets the remaining"
            " constraints from the navigated state) or 'open-loop' (targeted once, at the first burn)",
            field=field,
        )
    return mode


def _nonneg(v: Any, field: str, unit: str) -> float:
    x = _num(v, field)
    if x < 0:
        raise ScenarioError(f"must be ≥ 0 ({unit}, a 1σ value), got {x!r}", field=field)
    return x


@dataclass(frozen=True, eq=False)
class NavigationSpec:
    """The navigation error at one burn: a fixed covariance or a range-scaled one (module docstring).

    Attributes
    ----------
    covariance, factor : ndarray (6, 6) or None
        Fixed covariance N (length unit², and per second) and ``L Lᵀ = N``;
        None for the range-scaled form.
    position_per_range : float
        f_r: position 1σ per axis per unit nominal range (dimensionless).
    velocity_per_range : float
        f_v: velocity 1σ per axis per unit nominal range, 1/s.
    position_floor, velocity_floor : float
        σ_r0 (length unit) and σ_v0 (length unit/s), added in root-sum-square.
    """

    covariance: np.ndarray | None = None
    factor: np.ndarray | None = None
    position_per_range: float = 0.0
    velocity_per_range: float = 0.0
    position_floor: float = 0.0
    velocity_floor: float = 0.0

    @property
    def range_scaled(self) -> bool:
        return self.covariance is None

    def sigma_at(self, rng: float) -> np.ndarray:
        """Per-axis 1σ (6,) at nominal range ``rng`` (√diag N for a fixed covariance)."""
        if self.covariance is not None:
            return np.sqrt(np.diag(self.covariance))
        sp = math.hypot(self.position_per_range * rng, self.position_floor)
        sv = math.hypot(self.velocity_per_range * rng, self.velocity_floor)
        return np.array([sp, sp, sp, sv, sv, sv])

    def factor_at(self, rng: float) -> np.ndarray:
        """``L`` (6, 6) with ``L Lᵀ = N`` at nominal range ``rng`` (length unit)."""
        if self.factor is not None:
            return self.factor
        return np.diag(self.sigma_at(rng))

    def covariance_at(self, rng: float) -> np.ndarray:
        """N (6, 6) at nominal range ``rng``."""
        if self.covariance is not None:
            return self.covariance
        return np.diag(self.sigma_at(rng) ** 2)

    @property
    def zero(self) -> bool:
        if self.covariance is not None:
            return not np.any(self.covariance)
        return not any((self.position_per_range, self.velocity_per_range, self.position_floor, self.velocity_floor))

    def to_dict(self) -> dict[str, Any]:
        if self.covariance is not None:
            return {"covariance": [[float(v) for v in row] for row in self.covariance]}
        return {k: float(getattr(self, k)) for k in _RANGE_KEYS}


@dataclass(frozen=True)
class GatesSpec:
    """Gates execution errors of one burn (module docstring), 1σ.

    Attributes
    ----------
    proportional : float
        σ_p, fraction of the commanded magnitude.
    fixed : float
        σ_f, length unit/s.
    pointing : float
        σ_θ per axis, rad.
    """

    proportional: float = 0.0
    fixed: float = 0.0
    pointing: float = 0.0

    @property
    def zero(self) -> bool:
        return self.proportional == 0.0 and self.fixed == 0.0 and self.pointing == 0.0

    def moments(self, mean, cov) -> tuple[float, np.ndarray]:
        """The executed Δv as ``v = κ₁ c + e``: κ₁ and Q = Cov(e), for a Gaussian command c ~ N(``mean``, ``cov``).

        With the model of the module docstring (a the delivered magnitude, θ the
        pointing angle vector ⊥ ĉ, θ̂ its direction, independent of c)::

            v = a (cos|θ| ĉ + sin|θ| θ̂),   a = (1 + ε_p)|c| + ε_f
            E[v | c] = κ₁ c,   κ₁ = E[cos|θ|]        (E[θ̂] = 0 by symmetry)
            E[v vᵀ] = (1 + σ_p²) [κ₂ E[ccᵀ] + ½(1 − κ₂)(E|c|² I − E[ccᵀ])]
                      + σ_f² [κ₂ E[ĉĉᵀ] + ½(1 − κ₂)(I − E[ĉĉᵀ])],   κ₂ = E[cos²|θ|]

        and e = v − κ₁ c is uncorrelated with c and with everything before the burn
        (E[e yᵀ] = E[(v − κ₁c) yᵀ] = 0 for any y that c depends on), so
        ``Q = E[v vᵀ] − κ₁² E[ccᵀ]``.  Every term is a second moment of c except
        ``E[ĉĉᵀ]`` (:func:`direction_moment`, exact for a Gaussian c).

        Parameters
        ----------
        mean : array_like, shape (3,)
            E[c], length unit/s.
        cov : array_like, shape (3, 3)
            Cov(c).

        Returns
        -------
        kappa1 : float
            E[cos|θ|] (1 without pointing errors).
        Q : ndarray, shape (3, 3)
            Symmetric positive semidefinite, (length unit/s)².
        """
        c = np.asarray(mean, dtype=float)
        P = np.asarray(cov, dtype=float)
        k1, k2 = rotation_moments(self.pointing)
        Ecc = np.outer(c, c) + P
        tr = float(np.trace(Ecc))
        eye = np.eye(3)
        Evv = (1.0 + self.proportional**2) * (k2 * Ecc + 0.5 * (1.0 - k2) * (tr * eye - Ecc))
        if self.fixed:
            Euu = direction_moment(c, P)
            Evv = Evv + self.fixed**2 * (k2 * Euu + 0.5 * (1.0 - k2) * (eye - Euu))
        Q = Evv - k1 * k1 * Ecc
        return k1, 0.5 * (Q + Q.T)

    def to_dict(self) -> dict[str, Any]:
        return {"proportional": self.proportional, "fixed": self.fixed, "pointing": self.pointing,
                "pointing_deg": math.degrees(self.pointing)}


@functools.lru_cache(maxsize=64)
def rotation_moments(sigma: float) -> tuple[float, float]:
    """(E[cos|θ|], E[cos²|θ|]) for θ ~ N(0, σ² I₂): |θ|² = 2σ² E with E ~ Exp(1), so
    ``E[cos(b|θ|)] = Σ_n (−1)ⁿ b²ⁿ E|θ|²ⁿ/(2n)! = Σ_n (−2b²σ²)ⁿ n!/(2n)!`` (b = 1 and, for cos² = (1 + cos 2|θ|)/2, b = 2).

    Parameters
    ----------
    sigma : float
        σ_θ per axis, rad (≤ 10°: the series then converges to rounding within 40 terms).

    Returns
    -------
    kappa1, kappa2 : float
    """
    def ecos(b):
        x = -2.0 * b * b * sigma * sigma
        term, total = 1.0, 1.0
        for n in range(1, 60):
            term *= x * n / ((2 * n - 1) * (2 * n))
            total += term
            if abs(term) < 1e-18:
                break
        return total

    return ecos(1.0), 0.5 * (1.0 + ecos(2.0))


# Step in y = log s of direction_moment's trapezoidal rule.  The integrand is analytic within |Im y| < π
# (its poles are at 1 + 2sλ = 0), but where sλ ≪ 1 ≪ s|b|² it behaves like exp(−s|b|²) = exp(−e^y|b|²),
# which grows doubly exponentially once |Im y| > π/2 (Re e^{iη} < 0): the strip that bounds the rule's
# error is |Im y| < π/2, so the error is about exp(−π²/h) — 2.7e-9 at h = 0.5 (measured: 4e-9 on a
# mean 30σ along the covariance's smallest axis), 7e-18 at h = 0.25 (measured: rounding, 1e-15, against
# mpmath and against h = 0.05 over 20 000 random means and covariances spanning 12 decades).
_DM_STEP = 0.25


def direction_moment(mean, cov) -> np.ndarray:
    """E[ĉĉᵀ] (ĉ = c/|c|) for a Gaussian c ~ N(``mean``, ``cov``), by a one-dimensional quadrature.

    ``E[ccᵀ/|c|²] = ∫_0^∞ E[ccᵀ e^{−s|c|²}] ds`` and, in the eigenbasis of the covariance
    (λ_j, b = Vᵀ c̄), ``E[ccᵀ e^{−s|c|²}] = g(s) (diag(λ/(1 + 2sλ)) + m mᵀ)`` with
    ``m = b/(1 + 2sλ)`` and ``g(s) = Π (1 + 2sλ_j)^{−½} exp(−s Σ b_j²/(1 + 2sλ_j))``: a smooth integrand,
    integrated by the trapezoidal rule in y = log s (step 0.25: exponentially convergent, the integrand
    being analytic and bounded in the strip |Im y| < π/2, error ≈ exp(−π²/0.25) ≈ 7e-18; see ``_DM_STEP``) over
    s ∈ [1e-16, 1e40]/E|c|² (what is cut is below 1e-16 of the trace, which is 1; the integrand
    decays at least like s^{−½} in y beyond).
    A deterministic c gives ūūᵀ; c ≡ 0 has no direction and gives the x axis's (the Monte Carlo's choice).

    Parameters
    ----------
    mean : array_like (3,)
    cov : array_like (3, 3)

    Returns
    -------
    Euu : ndarray (3, 3)
        Symmetric, trace 1.
    """
    c = np.asarray(mean, dtype=float)
    P = 0.5 * (np.asarray(cov, dtype=float) + np.asarray(cov, dtype=float).T)
    lam, V = np.linalg.eigh(P)
    lam = np.maximum(lam, 0.0)
    n2 = float(c @ c)
    if not lam[-1] > 0:  # eigh sorts ascending
        if n2 == 0:
            out = np.zeros((3, 3))
            out[0, 0] = 1.0
            return out
        return np.outer(c, c) / n2
    b = V.T @ c
    m2 = n2 + float(lam.sum())
    y = np.arange(np.log(1e-16 / m2), np.log(1e40 / m2), _DM_STEP)
    s = np.exp(y)
    # Axis 0 the eigen-direction, axis 1 the node (rows contiguous: no reductions along a short axis).
    one = 1.0 + lam[:, None] * (2.0 * s)
    inv = 1.0 / one
    mm = b[:, None] * inv
    # log(g(s) ds/dy); Π(1 + 2sλ_j) ≤ (1 + 2e40)³ stays finite, and one log per node instead of three saves work
    w = np.exp(y - 0.5 * np.log(one[0] * one[1] * one[2]) - s * (b @ mm))
    M = (mm * w) @ mm.T
    M.flat[::4] += (lam[:, None] * inv) @ w  # the diagonal
    M = V @ M @ V.T
    return (M + M.T) * (0.5 / (M[0, 0] + M[1, 1] + M[2, 2]))


# cos θ and sin θ/θ as polynomials in t = θ² (their Taylor series to t⁵), used when every θ ≤ 0.15 rad:
# the first term left out is below t⁶/12! = 2.7e-19 there, so they are exact to rounding.
_COS = tuple((-1) ** n / float(np.prod(np.arange(1, 2 * n + 1))) for n in range(6))
_SINC = tuple((-1) ** n / float(np.prod(np.arange(1, 2 * n + 2))) for n in range(6))
_POLY_T = 0.15**2


def _poly(t: np.ndarray, coef, out: np.ndarray) -> np.ndarray:
    """Σ coef[n] tⁿ by Horner's rule, into ``out``."""
    out[...] = coef[-1]
    for c in coef[-2::-1]:
        out *= t
        out += c
    return out


def execute_gates(c: np.ndarray, e: np.ndarray, sp: float, sf: float, sth: float, work=None, gwork=None) -> None:
    """Executed Δv in place of the commanded Δv ``c`` (3, n), one column per vehicle (module docstring).

    ``v = ((1 + σ_p e₀)|c| + σ_f e₁)(cos|θ| ĉ + sin|θ| θ̂)`` with θ the part of ``σ_θ e[2:5]`` ⊥ ĉ (the
    projection of an isotropic 3-D normal onto the plane ⊥ ĉ is an isotropic 2-D normal there): the
    model :meth:`GatesSpec.moments` takes moments of.  A zero command has no direction: its fixed
    error is taken along x.  cos and sin/θ are polynomials in θ² when every θ ≤ 0.15 rad (exact to
    rounding there), else the functions.

    Parameters
    ----------
    c : ndarray (3, n)
        Commanded Δv (length unit/s); overwritten with the executed Δv.
    e : ndarray (5, n)
        Standard normals: ε_p, ε_f, then the three of the pointing vector.
    sp, sf, sth : float
        σ_p (fraction), σ_f (length unit/s), σ_θ (rad).
    work : ndarray (4, n), optional
    gwork : ndarray (3, n), optional
        Work buffers (reused from block to block by the sweep).
    """
    nb = c.shape[1]
    work = np.empty((4, nb)) if work is None else work
    mag, t, a, b = work[0, :nb], work[1, :nb], work[2, :nb], work[3, :nb]
    np.multiply(c[0], c[0], out=mag)
    np.multiply(c[1], c[1], out=t)
    mag += t
    np.multiply(c[2], c[2], out=t)
    mag += t
    np.sqrt(mag, out=mag)
    # delivered magnitude (1 + σ_p ε_p)|c| + σ_f ε_f
    np.multiply(e[0], sp, out=b)
    b += 1.0
    b *= mag
    if sf:
        np.multiply(e[1], sf, out=t)
        b += t
    if not np.all(mag > 0):  # a zero command has no direction: its fixed error is taken along x
        zero = mag == 0
        c[0][zero] = 1.0
        mag[zero] = 1.0
    np.divide(1.0, mag, out=a)
    c *= a  # c is now ĉ
    if sth > 0:
        g = (np.empty((3, nb)) if gwork is None else gwork)[:, :nb]
        np.multiply(e[2:5], sth, out=g)
        np.multiply(g[0], c[0], out=a)  # g·ĉ
        np.multiply(g[1], c[1], out=t)
        a += t
        np.multiply(g[2], c[2], out=t)
        a += t
        for i in range(3):  # g ⊥ ĉ: the rotation's angle vector θ
            np.multiply(a, c[i], out=t)
            g[i] -= t
        np.multiply(g[0], g[0], out=a)  # θ²
        np.multiply(g[1], g[1], out=t)
        a += t
        np.multiply(g[2], g[2], out=t)
        a += t
        if float(a.max()) <= _POLY_T:
            _poly(a, _SINC, t)
            g *= t
            _poly(a, _COS, t)
        else:
            np.sqrt(a, out=a)
            np.divide(np.sin(a), np.where(a > 0, a, 1.0), out=t)
            t[a == 0] = 1.0
            g *= t
            np.cos(a, out=t)
        c *= t
        c += g
    c *= b


@dataclass(frozen=True)
class _PerBurn:
    default: Any = None
    burns: tuple = ()  # ((name, spec), ...): a tuple, so the model pickles and stays immutable

    def for_burn(self, name: str):
        """The spec of the burn called ``name`` (its own entry, else the default; None when neither)."""
        for n, spec in self.burns:
            if n == name:
                return spec
        return self.default

    def specs(self, names) -> list:
        """The spec of each burn of ``names``, with ``None`` where there is none or it is zero."""
        out = []
        for n in names:
            s = self.for_burn(n)
            out.append(None if s is None or s.zero else s)
        return out

    @property
    def zero(self) -> bool:
        return all(s is None or s.zero for s in [self.default, *(s for _, s in self.burns)])

    def to_dict(self) -> dict[str, Any]:
        return {"default": None if self.default is None else self.default.to_dict(),
                "burns": {n: s.to_dict() for n, s in self.burns}}


@dataclass(frozen=True)
class NavigationError(_PerBurn):
    """Navigation error at each burn: ``default`` (a :class:`NavigationSpec` or None) and per-burn entries."""


@dataclass(frozen=True)
class ExecutionError(_PerBurn):
    """Gates execution errors at each burn: ``default`` (a :class:`GatesSpec` or None) and per-burn entries."""


def _burn_tables(raw: Mapping[str, Any], field: str, events: Mapping[str, float]):
    burns = raw.get("burns", {})
    if not isinstance(burns, Mapping):
        raise ScenarioError(f"expected a table of burn names, got {burns!r} ({type(burns).__name__})",
                            field=f"{field}.burns")
    for name, sub in burns.items():
        if name not in events:
            known = ", ".join(events) if events else "none: the scenario has no burns"
            raise ScenarioError(f"unknown burn {name!r}{suggest(name, list(events))}; burns: {known}",
                                field=f"{field}.burns.{name}")
        table(sub, f"{field}.burns.{name}")
    return burns


def _nav_spec(raw: Mapping[str, Any], field: str, length_unit: str) -> NavigationSpec:
    from ._dispersion import checked_covariance, sigma_covariance

    groups = [k for k in ("sigma", "covariance") if k in raw]
    if any(k in raw for k in _RANGE_KEYS):
        groups.append("range-scaled (" + ", ".join(k for k in _RANGE_KEYS if k in raw) + ")")
    if len(groups) != 1:
        raise ScenarioError(
            "give exactly one of sigma (6 standard deviations), covariance (6 × 6) or the range-scaled keys"
            f" ({', '.join(_RANGE_KEYS)}) (got {', '.join(groups) if groups else 'none'})", field=field)
    if "sigma" in raw:
        C, L = sigma_covariance(raw["sigma"], f"{field}.sigma", length_unit)
    elif "covariance" in raw:
        C, L = checked_covariance(raw["covariance"], f"{field}.covariance", length_unit)
        if not np.allclose(L, np.tril(L)) or np.any(np.diag(L) == 0):
            L = scaled_factor(C)  # singular: factor the correlation matrix, each axis in its own unit
    else:
        u = length_unit
        units = {"position_per_range": "dimensionless", "velocity_per_range": "1/s",
                 "position_floor": u, "velocity_floor": f"{u}/s"}
        vals = {k: _nonneg(raw[k], f"{field}.{k}", units[k]) for k in _RANGE_KEYS if k in raw}
        return NavigationSpec(**vals)
    for a in (C, L):
        a.setflags(write=False)
    return NavigationSpec(covariance=C, factor=L)


def scaled_factor(C: np.ndarray) -> np.ndarray:
    """``L`` with ``L Lᵀ = C`` for a symmetric PSD C that mixes units: ``D V √Λ`` from the eigen-decomposition of
    the correlation matrix ``D⁻¹ C D⁻¹`` (D = √diag C; zero-variance axes get zero rows), so every entry of
    ``L Lᵀ`` keeps its relative precision in its own unit (a plain eigen-factor of C would not in the ft²/s² block).

    Parameters
    ----------
    C : ndarray (n, n)

    Returns
    -------
    L : ndarray (n, n)
    """
    d = np.sqrt(np.clip(np.diag(C), 0.0, None))
    pos = d > 0
    L = np.zeros_like(C)
    R = C[np.ix_(pos, pos)] / np.outer(d[pos], d[pos])
    lam, V = np.linalg.eigh(0.5 * (R + R.T))
    L[np.ix_(pos, pos)] = d[pos][:, None] * (V * np.sqrt(np.clip(lam, 0.0, None)))
    return L


def parse_navigation(raw: Any, *, length_unit: str, field: str = "dispersion.navigation",
                     events: Mapping[str, float] | None = None) -> NavigationError:
    """Parse ``[dispersion.navigation]``.

    ::

        [dispersion.navigation]              # every burn; one of:
        sigma = [100, 100, 100, 0.1, 0.1, 0.1]   # 1σ x, y, z, ẋ, ẏ, ż (length unit, /s)
        # covariance = [[...6 × 6...]]
        # position_per_range = 0.001; velocity_per_range = 1e-6; position_floor = 1; velocity_floor = 0.001
        [dispersion.navigation.burns.TPF]    # one burn's own model (the same keys)
        sigma = [10, 10, 10, 0.01, 0.01, 0.01]

    Parameters
    ----------
    raw : mapping
        The table.
    length_unit : str
        The scenario's length unit, for the messages.
    field : str
        Prefix of the field names in the messages.
    events : mapping, optional
        Burn name → time: the names a ``burns`` entry may use.

    Returns
    -------
    navigation : NavigationError
        ``default`` None when the table has only ``burns`` entries.

    Raises
    ------
    ScenarioError
        Unknown key or burn, both or none of the forms, a negative 1σ, a
        non-symmetric or non-positive-semidefinite covariance.
    """
    keys(raw, (*_NAV_KEYS, "burns"), field)
    burns = _burn_tables(raw, field, events or {})
    own = {k: v for k, v in raw.items() if k != "burns"}
    default = _nav_spec(own, field, length_unit) if own else None
    per = []
    for name, sub in burns.items():
        f = f"{field}.burns.{name}"
        check_keys(sub, _NAV_KEYS, f)
        per.append((name, _nav_spec(sub, f, length_unit)))
    return NavigationError(default=default, burns=tuple(per))


def _gates_values(raw: Mapping[str, Any], field: str, length_unit: str) -> dict[str, float]:
    if "pointing" in raw and "pointing_deg" in raw:
        raise ScenarioError("give pointing (rad) or pointing_deg (degrees), not both", field=f"{field}.pointing")
    out = {}
    if "proportional" in raw:
        p = _nonneg(raw["proportional"], f"{field}.proportional", "a fraction of the commanded magnitude")
        if p >= MAX_PROPORTIONAL:
            raise ScenarioError(
                f"a 1σ proportional magnitude error of {p:g} ({100 * p:g} %) is not a burn-execution error;"
                f" give a fraction below {MAX_PROPORTIONAL:g} (e.g. 0.001 for 0.1 %)",
                field=f"{field}.proportional")
        out["proportional"] = p
    if "fixed" in raw:
        out["fixed"] = _nonneg(raw["fixed"], f"{field}.fixed", f"{length_unit}/s")
    for key, scale, unit in (("pointing", 1.0, "rad"), ("pointing_deg", math.pi / 180.0, "degrees")):
        if key in raw:
            th = _nonneg(raw[key], f"{field}.{key}", unit) * scale
            if th > MAX_POINTING:
                shown = f"{th:g} rad" if key == "pointing" else f"{raw[key]:g}°"
                raise ScenarioError(
                    f"a 1σ pointing error of {shown} ({math.degrees(th):.3g}°) is beyond any thruster's; give at"
                    f" most {math.degrees(MAX_POINTING):g}° ({MAX_POINTING:.4g} rad)"
                    + ("; did you mean pointing_deg?" if key == "pointing" and raw[key] <= 10.0 else ""),
                    field=f"{field}.{key}")
            out["pointing"] = th
    return out


def parse_execution(raw: Any, *, length_unit: str, field: str = "dispersion.execution",
                    events: Mapping[str, float] | None = None) -> ExecutionError:
    """Parse ``[dispersion.execution]`` (Gates model, 1σ values).

    ::

        [dispersion.execution]
        proportional = 0.001    # fraction of the commanded |Δv|
        fixed = 0.005           # length unit/s
        pointing_deg = 0.5      # per axis (or pointing, rad)
        [dispersion.execution.burns.NC]
        proportional = 0.002    # this burn's own values; the keys it omits keep the table's

    Parameters
    ----------
    raw : mapping
        The table.
    length_unit : str
        The scenario's length unit, for the messages.
    field : str
        Prefix of the field names in the messages.
    events : mapping, optional
        Burn name → time: the names a ``burns`` entry may use.

    Returns
    -------
    execution : ExecutionError

    Raises
    ------
    ScenarioError
        Unknown key or burn, a negative 1σ, a proportional error ≥ 0.5 or a
        pointing error beyond 10°.
    """
    keys(raw, (*_GATES_KEYS, "burns"), field)
    burns = _burn_tables(raw, field, events or {})
    base = _gates_values(raw, field, length_unit)
    default = GatesSpec(**base)
    per = []
    for name, sub in burns.items():
        f = f"{field}.burns.{name}"
        check_keys(sub, _GATES_KEYS, f)
        per.append((name, GatesSpec(**{**base, **_gates_values(sub, f, length_unit)})))
    return ExecutionError(default=default, burns=tuple(per))
