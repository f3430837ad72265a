"""Kepler's equation and the anomalies of an elliptic orbit, 0 ≤ e < 1, vectorised.

Mean anomaly M, eccentric anomaly E and true anomaly θ::

    M = E − e sin E                                   (Kepler's equation)
    tan(θ/2) = √((1 + e)/(1 − e)) tan(E/2)

Anomalies are *unwrapped*: an M of 7π gives E and θ in the fourth revolution
(their values in (−π, π] plus the same 2πk), so a time → anomaly map stays
continuous over many revolutions.

Kepler's equation is solved on the reduced anomaly m ∈ [0, π] (the odd symmetry
gives the rest), where the root lies in [m, min(m + e, π)] because
E − m = e sin E ∈ [0, e].  Markley's non-iterative estimate (accurate to about
1e-15) starts Halley's method, which is kept inside that bracket (a step
that leaves it is replaced by bisection), so it converges for every e < 1 and
every m, also for e → 1 at small m where f' = 1 − e cos E → 1 − e is tiny.  The
residual is evaluated (for e > 0.3) as (1 − e)E + e(E − sin E) − m with
E − sin E by its series for small E (the series of :mod:`rpoplan.dynamics._cw`), so a tiny m keeps
its relative precision near e = 1; at e = 0 the root is E = m exactly.  The
iteration stops when the step is below 4 ulp of E or the residual is at
the rounding level of its terms, and fails loudly (a
:class:`~rpoplan.ConvergenceError`) after :data:`MAX_ITERATIONS` — it never
hangs.
"""

from __future__ import annotations

import math

import numpy as np

from .._errors import ConvergenceError, ScenarioError
from ._cw import _a_minus_sin as a_minus_sin

__all__ = [
    "MAX_ITERATIONS",
    "check_eccentricity",
    "eccentric_from_mean",
    "true_from_eccentric",
    "eccentric_from_true",
    "mean_from_eccentric",
    "true_from_mean",
    "mean_from_true",
]

#: Largest number of safeguarded Halley steps (a bound that is never reached; see the tests).
MAX_ITERATIONS = 60

_TWO_PI = 2.0 * math.pi

# Above this e the residual near E = 0 is summed as (1 − e)E + e(E − sin E): the direct form
# loses a factor ~1/(1 − e) of relative precision there.
_SERIES_E = 0.3


def check_eccentricity(e, field: str = "target.eccentricity") -> float:
    """``e`` as a float in [0, 1), else a ScenarioError naming the field.

    Parameters
    ----------
    e : float
        Eccentricity.
    field : str
        Field named in the message.

    Returns
    -------
    e : float
        The eccentricity, 0 ≤ e < 1.

    Raises
    ------
    ScenarioError
        Not a number, not finite or outside [0, 1).
    """
    try:
        x = float(e)
    except (TypeError, ValueError):
        raise ScenarioError(f"eccentricity must be a number, got {e!r} ({type(e).__name__})", field=field) from None
    if not (math.isfinite(x) and 0.0 <= x < 1.0):
        raise ScenarioError(
            f"eccentricity must be in [0, 1) (an elliptic or circular target orbit), got {x!r}", field=field)
    return x


def _reduce(angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(a, k) with angle = a + 2πk, a ∈ [−π, π)."""
    k = np.floor((angle + math.pi) / _TWO_PI)
    return angle - _TWO_PI * k, k


def mean_from_eccentric(E, e: float) -> np.ndarray:
    """M = E − e sin E, evaluated as (1 − e)E + e(E − sin E) on the reduced anomaly (no cancellation near e = 1)."""
    E = np.asarray(E, dtype=float)
    a, k = _reduce(E)
    return (1.0 - e) * a + e * a_minus_sin(np.atleast_1d(a)).reshape(a.shape) + _TWO_PI * k


def _residual(E: np.ndarray, e: float, m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """E − e sin E − m and its rounding level; near e = 1 as (1 − e)E + e(E − sin E) − m with the
    series for small E (whose terms are all below m, so its rounding is ≈ ε m instead of ε E)."""
    f = E - e * np.sin(E) - m
    noise = 4.5e-16 * (E + m)
    if e > _SERIES_E:
        small = E < 0.5
        if small.any():
            Es = E[small]
            f[small] = (1.0 - e) * Es + e * a_minus_sin(Es) - m[small]
            noise[small] = 9e-16 * m[small]
    return f, noise


def _markley(m: np.ndarray, e: float) -> np.ndarray:
    """Markley's starter for m ∈ [0, π] (F. L. Markley, "Kepler equation solver", Celest. Mech. Dyn. Astron. 63,
    1995, eqs. 20–23, 5): a cubic Padé estimate, then one fifth-order correction; ~1e-15 relative for every e < 1."""
    pi2 = math.pi * math.pi
    alpha = (3.0 * pi2 + 1.6 * math.pi * (math.pi - m) / (1.0 + e)) / (pi2 - 6.0)
    d = 3.0 * (1.0 - e) + alpha * e
    q = 2.0 * alpha * d * (1.0 - e) - m * m
    r = 3.0 * alpha * d * (d - 1.0 + e) * m + m * m * m
    w = (np.abs(r) + np.sqrt(q * q * q + r * r)) ** (2.0 / 3.0)
    E = (2.0 * r * w / (w * w + w * q + q * q) + m) / d
    f, _ = _residual(E, e, m)
    sh = np.sin(0.5 * E)
    f1 = (1.0 - e) + 2.0 * e * sh * sh  # f′ = 1 − e cos E
    f2 = e * np.sin(E)  # f″; f‴ = 1 − f′, f⁗ = −f″
    f3 = 1.0 - f1
    d3 = -f / (f1 - 0.5 * f * f2 / f1)
    d4 = -f / (f1 + 0.5 * d3 * f2 + d3 * d3 * f3 / 6.0)
    d5 = -f / (f1 + 0.5 * d4 * f2 + d4 * d4 * f3 / 6.0 - d4 * d4 * d4 * f2 / 24.0)
    return E + d5


def eccentric_from_mean(M, e: float) -> np.ndarray:
    """E solving Kepler's equation E − e sin E = M (unwrapped like M; module docstring)."""
    M = np.asarray(M, dtype=float)
    if not np.all(np.isfinite(M)):
        raise ScenarioError("mean anomalies must be finite (check the epochs)", field="time")
    a, k = _reduce(M)
    sign = np.where(a < 0.0, -1.0, 1.0)
    m = np.abs(a).reshape(-1)  # [0, π]
    if e == 0.0:
        E = m
    else:
        lo = m.copy()
        hi = np.minimum(m + e, math.pi)
        E = np.clip(_markley(m, e), lo, hi)
        for _ in range(MAX_ITERATIONS):
            f, noise = _residual(E, e, m)
            sh = np.sin(0.5 * E)
            fp = (1.0 - e) + 2.0 * e * sh * sh  # 1 − e cos E without cancellation
            pos = f > 0.0
            hi = np.where(pos, np.minimum(hi, E), hi)
            lo = np.where(pos, lo, np.maximum(lo, E))
            # Halley's step (f'' = e sin E), kept inside the bracket (else bisection).
            step = f / (fp - 0.5 * f * e * np.sin(E) / fp)
            new = E - step
            out = (new < lo) | (new > hi)
            new = np.where(out, 0.5 * (lo + hi), new)
            # Done: a step below 4 ulp, a residual at the rounding level of its terms, or a bracket
            # 4 ulp wide.
            flat = np.abs(f) <= noise
            done = ((np.abs(step) <= 4.0 * np.spacing(np.maximum(new, 1e-300))) & ~out) | flat
            done |= hi - lo <= 4.0 * np.spacing(np.maximum(hi, 1e-300))
            E = np.where(flat, E, new)
            if done.all():
                break
        else:
            bad = np.flatnonzero(~done)
            raise ConvergenceError(
                f"Kepler's equation did not converge in {MAX_ITERATIONS} steps for e = {e!r} at"
                f" {bad.size} anomalies (e.g. M = {float(m[bad[0]])!r}); this is a bug, please report it")
    return sign * E.reshape(a.shape) + _TWO_PI * k


def true_from_eccentric(E, e: float) -> np.ndarray:
    """θ from E: θ = 2 atan2(√(1 + e) sin(E/2), √(1 − e) cos(E/2)) on the reduced anomaly, unwrapped like E."""
    E = np.asarray(E, dtype=float)
    a, k = _reduce(E)
    th = 2.0 * np.arctan2(math.sqrt(1.0 + e) * np.sin(0.5 * a), math.sqrt(1.0 - e) * np.cos(0.5 * a))
    return th + _TWO_PI * k


def eccentric_from_true(theta, e: float) -> np.ndarray:
    """E from θ: E = 2 atan2(√(1 − e) sin(θ/2), √(1 + e) cos(θ/2)), unwrapped like θ."""
    th = np.asarray(theta, dtype=float)
    a, k = _reduce(th)
    E = 2.0 * np.arctan2(math.sqrt(1.0 - e) * np.sin(0.5 * a), math.sqrt(1.0 + e) * np.cos(0.5 * a))
    return E + _TWO_PI * k


def true_from_mean(M, e: float) -> np.ndarray:
    """θ(M): Kepler's equation, then the half-angle formula (unwrapped)."""
    return true_from_eccentric(eccentric_from_mean(M, e), e)


def mean_from_true(theta, e: float) -> np.ndarray:
    """M(θ) (unwrapped)."""
    return mean_from_eccentric(eccentric_from_true(theta, e), e)
