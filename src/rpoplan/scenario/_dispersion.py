"""Gaussian initial-state dispersions and the ``[dispersion]`` scenario table.

A dispersion is ``s0 ~ N(s̄0, C)`` about the scenario's initial state s̄0,
with C given either as per-axis standard deviations (``sigma``, C = diag σ²)
or as a full 6 × 6 covariance, in the scenario's length unit and length unit
per second (state order x, y, z, ẋ, ẏ, ż).

Samples are drawn as ``s0 = s̄0 + L z`` with ``z ~ N(0, I₆)`` and ``L Lᵀ = C``.
Sample ``i`` is row ``i mod BLOCK`` of block ``k = i // BLOCK``, and block k is
drawn by ``Generator(PCG64(SeedSequence(seed, spawn_key=(k,))))`` — the k-th
child of ``SeedSequence(seed).spawn`` — so any sample can be regenerated
without the ones before it, and a sweep split into any chunks, over any number
of processes or Dask workers, sees bit-identical samples.

The table also carries the navigation and burn-execution error models and
the guidance mode (:mod:`._error_models`).  Their random numbers come from a
second stream per block, ``SeedSequence(seed, spawn_key=(k, 0))``
(:func:`error_normals`), so the initial states of a seed are the same with or
without them.

This module imports numpy only (it is called while a scenario is parsed).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .._errors import ScenarioError
from .._validate import type_name, whole
from ._error_models import (
    DEFAULT_GUIDANCE,
    ExecutionError,
    NavigationError,
    check_guidance,
    parse_execution,
    parse_navigation,
)
from ._validate import keys, number as _num

__all__ = ["BLOCK", "DEFAULT_SEED", "MAX_SAMPLES", "REACH_SIGMAS", "Dispersion", "block_normals", "check_reach",
           "error_normals", "parse_dispersion", "resolve_dispersion", "sample_range"]

#: A dispersion's reach, in standard deviations, that must stay inside the linear model's limits.
REACH_SIGMAS = 3.0

#: Samples per random-number block.  Part of the reproducibility contract:
#: changing it changes every sample drawn for a given seed.
BLOCK = 16384

#: Most samples a sweep accepts, 2⁵³: every count and index is then exact in a
#: float64 (ranks of the percentiles, rates) as well as in an int64.  Time,
#: memory and disk budgets (``_budget``) refuse most sweeps long before this.
MAX_SAMPLES = 2**53

#: Seed used when neither the scenario nor the caller gives one.
DEFAULT_SEED = 0

_KEYS = ("sigma", "covariance", "seed", "samples", "guidance", "navigation", "execution")
_STATE = ("x", "y", "z", "xdot", "ydot", "zdot")

# Relative tolerances: the covariance is symmetric if max|C − Cᵀ| ≤ _SYM_TOL·max|C|,
# and positive semidefinite if the smallest eigenvalue of its correlation matrix
# D^-½ C D^-½ is ≥ −_PSD_TOL.  The correlation matrix is used because C mixes
# units (ft², ft²/s²): its raw eigenvalues span many decades, those of the
# correlation matrix lie in [0, 6].
_SYM_TOL = 1e-12
_PSD_TOL = 1e-10


def _units(length_unit: str | None) -> str:
    u = length_unit or "length unit"
    return f"{u} and {u}/s"


@dataclass(frozen=True, eq=False)
class Dispersion:
    """A Gaussian dispersion of the initial state, ``s0 ~ N(s̄0, C)``.

    Build it with :meth:`from_sigma` or :meth:`from_covariance` (or from a
    scenario's ``[dispersion]`` table, :func:`parse_dispersion`); both check
    their input.

    Attributes
    ----------
    covariance : ndarray, shape (6, 6)
        C, symmetric positive semidefinite (scenario length unit, per second).
    factor : ndarray, shape (6, 6)
        L with ``L Lᵀ = C``: ``diag(σ)`` for a diagonal C, the Cholesky factor
        of a positive-definite one, ``V √Λ`` from the eigen-decomposition of a
        singular one.
    seed : int or None
        Root of the sample blocks' SeedSequence; None means :data:`DEFAULT_SEED`.
    samples : int or None
        Default sample count of a sweep.
    navigation : NavigationError or None
        Navigation error at each burn (None: perfect navigation).
    execution : ExecutionError or None
        Gates burn-execution errors (None: burns executed exactly).
    guidance : str
        ``"closed-loop"`` (each burn re-targets from the navigated state) or
        ``"open-loop"`` (targeted once at the first burn); see :mod:`._error_models`.
    """

    covariance: np.ndarray
    factor: np.ndarray
    seed: int | None = None
    samples: int | None = None
    navigation: NavigationError | None = None
    execution: ExecutionError | None = None
    guidance: str = DEFAULT_GUIDANCE

    # ------------------------------------------------------------ constructors
    @classmethod
    def from_sigma(cls, sigma, *, seed: int | None = None, samples: int | None = None,
                   field: str = "dispersion.sigma", length_unit: str | None = None) -> Dispersion:
        """Independent axes with standard deviations ``sigma`` (6 numbers, ≥ 0).

        Parameters
        ----------
        sigma : array_like, shape (6,)
            1σ of x, y, z (length unit) and ẋ, ẏ, ż (length unit/s).
        seed : int, optional
            Root of the sample streams (None: :data:`DEFAULT_SEED`).
        samples : int, optional
            Default sample count of a sweep.
        field : str
            Field named in error messages.
        length_unit : str, optional
            The scenario's length unit, named in error messages.

        Returns
        -------
        dispersion : Dispersion
            C = diag σ², L = diag σ, no navigation or execution errors.
        """
        C, L = sigma_covariance(sigma, field, length_unit)
        return cls._make(C, L, seed, samples, field)

    @classmethod
    def from_covariance(cls, covariance, *, seed: int | None = None, samples: int | None = None,
                        field: str = "dispersion.covariance", length_unit: str | None = None) -> Dispersion:
        """A full 6 × 6 covariance, symmetric positive semidefinite.

        Parameters
        ----------
        covariance : array_like, shape (6, 6)
            C, in length unit² and (length unit/s)² (cross terms length unit²/s).
        seed : int, optional
            Root of the sample streams (None: :data:`DEFAULT_SEED`).
        samples : int, optional
            Default sample count of a sweep.
        field : str
            Field named in error messages.
        length_unit : str, optional
            The scenario's length unit, named in error messages.

        Returns
        -------
        dispersion : Dispersion
            C with its factor L (L Lᵀ = C), no navigation or execution errors.
        """
        C, L = checked_covariance(covariance, field, length_unit)
        return cls._make(C, L, seed, samples, field)

    @classmethod
    def _make(cls, C, L, seed, samples, field) -> Dispersion:
        base = field.rsplit(".", 1)[0] if "." in field else "dispersion"
        seed = _check_seed(seed, f"{base}.seed")
        samples = _check_samples(samples, f"{base}.samples")
        C = np.array(C, dtype=float)
        L = np.array(L, dtype=float)
        C.setflags(write=False)
        L.setflags(write=False)
        return cls(covariance=C, factor=L, seed=seed, samples=samples)

    @classmethod
    def zero(cls, *, seed: int | None = None, samples: int | None = None) -> Dispersion:
        """No initial-state dispersion (C = 0): for navigation or execution errors alone.

        Parameters
        ----------
        seed : int, optional
            Root of the sample streams (None: :data:`DEFAULT_SEED`).
        samples : int, optional
            Default sample count of a sweep.

        Returns
        -------
        dispersion : Dispersion
            C = L = 0, no navigation or execution errors (add them with :meth:`with_errors`).
        """
        z = np.zeros((6, 6))
        return cls._make(z, z, seed, samples, "dispersion")

    def with_options(self, *, seed: int | None = None, samples: int | None = None,
                     guidance: str | None = None) -> Dispersion:
        """A copy with the seed, sample count and/or guidance mode replaced (None keeps the current one).

        Parameters
        ----------
        seed : int, optional
            New root of the sample streams.
        samples : int, optional
            New default sample count.
        guidance : str, optional
            ``"closed-loop"`` or ``"open-loop"``.

        Returns
        -------
        dispersion : Dispersion
            The checked copy; the covariance and error models are this one's.
        """
        return replace(
            self,
            seed=self.seed if seed is None else _check_seed(seed, "seed"),
            samples=self.samples if samples is None else _check_samples(samples, "samples"),
            guidance=self.guidance if guidance is None else check_guidance(guidance, "guidance"),
        )

    def with_errors(self, *, navigation: NavigationError | None = None, execution: ExecutionError | None = None,
                    guidance: str | None = None) -> Dispersion:
        """A copy with these error models (and guidance mode) — e.g. another's, after ``--sigma`` replaced C.

        Parameters
        ----------
        navigation : NavigationError, optional
            Navigation error at each burn (None: perfect navigation).
        execution : ExecutionError, optional
            Gates execution errors (None: burns executed exactly).
        guidance : str, optional
            ``"closed-loop"`` or ``"open-loop"`` (None keeps this one's).

        Returns
        -------
        dispersion : Dispersion
            The copy; covariance, seed and samples are this one's, both error models are replaced (None clears one).
        """
        return replace(self, navigation=navigation, execution=execution,
                       guidance=self.guidance if guidance is None else check_guidance(guidance, "guidance"))

    @property
    def has_errors(self) -> bool:
        """True when a navigation or execution error is non-zero at some burn."""
        return any(m is not None and not m.zero for m in (self.navigation, self.execution))

    # ------------------------------------------------------------ properties
    @property
    def sigma(self) -> np.ndarray:
        """Per-axis standard deviations √diag(C)."""
        return np.sqrt(np.diag(self.covariance))

    @property
    def effective_seed(self) -> int:
        return DEFAULT_SEED if self.seed is None else self.seed

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: sigma, covariance, seed, samples, guidance, navigation, execution.

        Returns
        -------
        data : dict
            ``sigma`` (6 floats), ``covariance`` (6 × 6 nested lists), ``seed`` (the effective seed), ``samples``,
            ``guidance``, and ``navigation`` / ``execution`` (their ``to_dict()`` or None).
        """
        return {
            "sigma": [float(v) for v in self.sigma],
            "covariance": [[float(v) for v in row] for row in self.covariance],
            "seed": self.effective_seed,
            "samples": self.samples,
            "guidance": self.guidance,
            "navigation": None if self.navigation is None else self.navigation.to_dict(),
            "execution": None if self.execution is None else self.execution.to_dict(),
        }

    # ------------------------------------------------------------ sampling
    def standard_normals(self, lo: int, hi: int) -> np.ndarray:
        """The z of samples ``lo … hi−1``, shape (hi − lo, 6) (see the module docstring).

        Parameters
        ----------
        lo, hi : int
            First and one-past-last sample index.

        Returns
        -------
        z : ndarray, shape (hi - lo, 6)
            Independent standard normal draws of those samples, the same whatever block they are drawn in.
        """
        return sample_range(self.effective_seed, lo, hi)

    def sample(self, s0, lo: int, hi: int) -> np.ndarray:
        """Initial states ``s̄0 + L z`` of samples ``lo … hi−1``, shape (hi − lo, 6).

        Parameters
        ----------
        s0 : array_like, shape (6,)
            The mean initial state s̄0 (length unit, length unit/s).
        lo, hi : int
            First and one-past-last sample index.

        Returns
        -------
        states : ndarray, shape (hi - lo, 6)
            The sampled LVLH initial states, in the units of ``s0``.
        """
        z = self.standard_normals(lo, hi)
        return np.asarray(s0, dtype=float) + z @ self.factor.T


def sigma_covariance(sigma, field: str, length_unit: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(C, L) = (diag σ², diag σ) of 6 standard deviations ≥ 0, checked (errors name ``field[i]``).

    Parameters
    ----------
    sigma : sequence of 6 numbers
        1σ of x, y, z (length unit) and ẋ, ẏ, ż (length unit/s).
    field : str
        Field named in the messages.
    length_unit : str, optional
        For the messages.

    Returns
    -------
    C, L : ndarray, shape (6, 6)
        The covariance and its factor ``L Lᵀ = C``.
    """
    s = _vector6(sigma, field, length_unit)
    for i, v in enumerate(s):
        if v < 0:
            raise ScenarioError(
                f"sigma[{i}] ({_STATE[i]}) is negative ({float(v)!r}); standard deviations must be ≥ 0"
                f" ({_units(length_unit)})",
                field=f"{field}[{i}]",
            )
    with np.errstate(over="ignore"):
        var = s * s
    if not np.all(np.isfinite(var)):
        i = int(np.nonzero(~np.isfinite(var))[0][0])
        raise ScenarioError(f"sigma[{i}] = {float(s[i])!r} is too large: its variance overflows", field=f"{field}[{i}]")
    return np.diag(var), np.diag(s)


def checked_covariance(covariance, field: str, length_unit: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(C, L) of a 6 × 6 covariance checked symmetric positive semidefinite (errors name the entry).

    Symmetry to ``max|C − Cᵀ| ≤ 1e-12 max|C|``; positive semidefiniteness on the
    correlation matrix ``D^-½ C D^-½`` (smallest eigenvalue ≥ −1e-10), because C
    mixes length² and length²/s².  A singular C is accepted.

    Parameters
    ----------
    covariance : array_like, shape (6, 6)
    field : str
        Field named in the messages (``dispersion.covariance``, ``dispersion.navigation.covariance``, …).
    length_unit : str, optional
        For the messages.

    Returns
    -------
    C : ndarray, shape (6, 6)
        Symmetrised.
    L : ndarray, shape (6, 6)
        ``L Lᵀ = C``: diag √C for a diagonal C, Cholesky when positive definite, else ``V √Λ``.

    Raises
    ------
    ScenarioError
        Not 6 × 6 numbers, not symmetric, a negative variance, or not positive semidefinite.
    """
    C = _matrix6(covariance, field, length_unit)
    scale = float(np.abs(C).max())
    asym = float(np.abs(C - C.T).max())
    if asym > _SYM_TOL * max(scale, 1e-300):
        i, j = np.unravel_index(int(np.argmax(np.abs(C - C.T))), C.shape)
        raise ScenarioError(
            f"covariance must be symmetric (max |C − Cᵀ| = {asym:.3g} at [{i}][{j}] vs [{j}][{i}]:"
            f" {float(C[i, j])!r} ≠ {float(C[j, i])!r}); make C[i][j] equal C[j][i]",
            field=f"{field}[{i}][{j}]",
        )
    C = 0.5 * (C + C.T)
    d = np.diag(C).copy()
    for i, v in enumerate(d):
        if v < 0:
            raise ScenarioError(
                f"covariance[{i}][{i}] (variance of {_STATE[i]}) is negative ({float(v)!r}); variances must be ≥ 0",
                field=f"{field}[{i}][{i}]",
            )
    lam_min = float(np.linalg.eigvalsh(C)[0])
    # Scale-free test on the correlation matrix (see _PSD_TOL).  A zero
    # variance with a non-zero covariance in its row is never PSD.
    pos = d > 0
    if np.any(np.abs(C[~pos]) > 0):
        i = next(int(k) for k in np.nonzero(~pos)[0] if np.any(C[k] != 0))
        j = int(np.nonzero(C[i])[0][0])
        raise ScenarioError(
            f"covariance is not positive semidefinite: the variance of {_STATE[i]} is 0 but its row has"
            f" non-zero covariances (C[{i}][{j}] = {float(C[i, j])!r}; smallest eigenvalue {lam_min:.6g});"
            " zero the row or give a variance",
            field=f"{field}[{i}][{j}]",
        )
    ds = np.sqrt(d[pos])
    R = C[np.ix_(pos, pos)] / np.outer(ds, ds)
    r_min = float(np.linalg.eigvalsh(R)[0]) if R.size else 0.0
    if r_min < -_PSD_TOL:
        why, entry = _psd_culprit(C, R, np.nonzero(pos)[0])
        raise ScenarioError(
            f"covariance is not positive semidefinite: smallest eigenvalue {lam_min:.6g}"
            f" (correlation matrix: {r_min:.3g}); {why}",
            field=field if entry is None else f"{field}{entry}",
        )
    if np.count_nonzero(C - np.diag(d)) == 0:
        L = np.diag(np.sqrt(d))
    else:
        L = _factor(C)
    return C, L


def sample_range(seed: int, lo: int, hi: int) -> np.ndarray:
    """Standard normals of samples ``lo … hi−1`` of the stream of ``seed``, shape (hi − lo, 6).

    Block k (samples ``k·BLOCK … (k+1)·BLOCK − 1``) is always drawn whole, as
    ``standard_normal((BLOCK, 6))`` from its own generator, and then sliced, so
    a sample's value does not depend on the range it was asked for with.
    """
    if hi <= lo:
        return np.empty((0, 6))
    out = np.empty((hi - lo, 6))
    z = np.empty((BLOCK, 6))
    for k in range(lo // BLOCK, (hi - 1) // BLOCK + 1):
        b0 = k * BLOCK
        block_normals(seed, k, z)
        a, b = max(lo, b0), min(hi, b0 + BLOCK)
        out[a - lo : b - lo] = z[a - b0 : b - b0]
    return out


def error_normals(seed: int, k: int, rows: int, out: np.ndarray | None = None) -> np.ndarray:
    """Block k's standard normals of the error models, shape (rows, BLOCK), into ``out`` if given.

    Drawn row after row, ``standard_normal((rows, BLOCK))``, from
    ``Generator(PCG64(SeedSequence(seed, spawn_key=(k, 0))))``: a stream apart
    from the initial states' (:func:`block_normals`), and a row's values do not
    depend on how many rows follow it.

    Parameters
    ----------
    seed : int
    k : int
        Block index.
    rows : int
        Error variables per sample.
    out : ndarray, shape (rows, BLOCK), optional

    Returns
    -------
    z : ndarray, shape (rows, BLOCK)
        Column i is sample ``k·BLOCK + i``.
    """
    g = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(k, 0))))
    if out is None:
        return g.standard_normal((rows, BLOCK))
    return g.standard_normal(out=out)


def block_normals(seed: int, k: int, out: np.ndarray | None = None) -> np.ndarray:
    """The whole block k of standard normals, shape (BLOCK, 6), into ``out`` if given."""
    g = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(k,))))
    if out is None:
        return g.standard_normal((BLOCK, 6))
    return g.standard_normal(out=out)


def _factor(C: np.ndarray) -> np.ndarray:
    """L with L Lᵀ = C: Cholesky when C is positive definite, else V √Λ₊."""
    try:
        return np.linalg.cholesky(C)
    except np.linalg.LinAlgError:
        lam, V = np.linalg.eigh(C)
        return V * np.sqrt(np.clip(lam, 0.0, None))


def _psd_culprit(C: np.ndarray, R: np.ndarray, axes: np.ndarray) -> tuple[str, str | None]:
    """Why C is indefinite and the entry to blame (``"[i][j]"``, a correlation beyond ±1) if there is one.

    ``R`` is the correlation matrix of the axes ``axes`` (those with a variance).
    Otherwise every 2 × 2 minor is fine and the eigenvector of the negative
    eigenvalue names the axes whose correlations disagree.
    """
    off = np.abs(R - np.diag(np.diag(R)))
    a, b = np.unravel_index(int(np.argmax(off)), off.shape)
    if off[a, b] > 1.0 + _PSD_TOL:
        i, j = sorted((int(axes[a]), int(axes[b])))
        return (f"|C[{i}][{j}]| = {abs(float(C[i, j])):.6g} exceeds √(C[{i}][{i}] C[{j}][{j}]) ="
                f" {math.sqrt(C[i, i] * C[j, j]):.6g} (correlation of {_STATE[i]} and {_STATE[j]}:"
                f" {float(R[a, b]):.4g}); a correlation lies in [−1, 1]", f"[{i}][{j}]")
    lam, V = np.linalg.eigh(R)
    v = np.abs(V[:, 0])
    top = [int(axes[k]) for k in np.argsort(-v)[:3] if v[k] > 0.1]
    return ("every pairwise correlation is within [−1, 1] but together they are inconsistent; the negative"
            f" direction involves {', '.join(_STATE[i] for i in top)}: check the correlations among them"), None


def _vector6(v: Any, field: str, length_unit: str | None) -> np.ndarray:
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if not isinstance(v, (list, tuple)) or len(v) != 6:
        raise ScenarioError(
            f"expected 6 standard deviations [x, y, z, xdot, ydot, zdot] ({_units(length_unit)}), got {v!r}",
            field=field,
        )
    return np.array([_num(x, f"{field}[{i}]") for i, x in enumerate(v)])


def _matrix6(v: Any, field: str, length_unit: str | None) -> np.ndarray:
    expected = (f"expected a 6 × 6 array (6 rows of 6 numbers, state order x, y, z, xdot, ydot, zdot;"
                f" {_units(length_unit)})")
    if isinstance(v, np.ndarray):
        if v.shape != (6, 6):
            raise ScenarioError(f"{expected}, got an array of shape {v.shape} ({v.dtype})", field=field)
        v = v.tolist()
    if not isinstance(v, (list, tuple)):
        raise ScenarioError(f"{expected}, got {type(v).__name__} {_short(v)}", field=field)
    if len(v) != 6:
        raise ScenarioError(f"{expected}, got {len(v)} rows", field=field)
    for i, r in enumerate(v):
        if not isinstance(r, (list, tuple)) or len(r) != 6:
            what = f"{len(r)} entries" if isinstance(r, (list, tuple)) else f"{type(r).__name__} {_short(r)}"
            raise ScenarioError(f"{expected}, but row {i} has {what}", field=f"{field}[{i}]")
    return np.array([[_num(x, f"{field}[{i}][{j}]") for j, x in enumerate(r)] for i, r in enumerate(v)])


def _short(v: Any, limit: int = 60) -> str:
    r = repr(v)
    return r if len(r) <= limit else r[: limit - 1] + "…"


def _check_seed(seed: Any, field: str) -> int | None:
    if seed is None:
        return None
    s = whole(seed)
    if s is None or s < 0:
        raise ScenarioError(f"must be an integer ≥ 0, got {seed!r} ({type_name(seed)})", field=field)
    return s


def _check_samples(n: Any, field: str) -> int | None:
    if n is None:
        return None
    k = whole(n)
    if k is None:
        raise ScenarioError(f"must be a whole number ≥ 1, got {n!r} ({type_name(n)})", field=field)
    if k <= 0:
        raise ScenarioError(f"must be ≥ 1, got {k}; ask for at least one sample", field=field)
    if k > MAX_SAMPLES:
        raise ScenarioError(
            f"{count_text(k)} samples is more than a sweep can count exactly (2⁵³ = {MAX_SAMPLES:.3g});"
            " ask for fewer samples", field=field)
    return k


def count_text(n: int) -> str:
    """A sample count for a message: its digits below 10⁹, else ``1.23e+30`` (exact for any int size)."""
    d = str(int(n))
    return d if len(d) <= 9 else f"{d[0]}.{d[1:3]}e+{len(d) - 1}"


def resolve_dispersion(scenario, dispersion=None) -> Dispersion:
    """``dispersion``, or the scenario's ``[dispersion]`` table when it is None.

    Parameters
    ----------
    scenario : Scenario
    dispersion : Dispersion or None

    Returns
    -------
    dispersion : Dispersion

    Raises
    ------
    ScenarioError
        Neither is given, or ``dispersion`` is not a :class:`Dispersion`.
    """
    if dispersion is None:
        dispersion = scenario.extensions.get("dispersion")
        if dispersion is None:
            raise ScenarioError(
                "the scenario has no [dispersion] table; add one (sigma = [6 numbers] or covariance = [[6×6]],"
                " and optionally [dispersion.navigation] and [dispersion.execution]) or give the dispersion"
                " (rpoplan sweep --sigma …, sweep(..., dispersion=Dispersion.from_sigma(...)))",
                field="dispersion",
            )
    if not isinstance(dispersion, Dispersion):
        raise ScenarioError(
            f"dispersion must be a rpoplan.sweep.Dispersion, got {type(dispersion).__name__}", field="dispersion"
        )
    return dispersion


def parse_dispersion(raw: Mapping[str, Any], *, length_unit: str, field: str = "dispersion",
                     events: Mapping[str, float] | None = None) -> Dispersion:
    """Parse the ``[dispersion]`` scenario table.

    ::

        [dispersion]
        sigma = [1000.0, 1000.0, 1000.0, 1.0, 1.0, 1.0]   # or covariance = [[...6×6...]]
        seed = 42          # optional, default 0
        samples = 10000    # optional default for `rpoplan sweep`
        guidance = "closed-loop"   # optional: or "open-loop"
        [dispersion.navigation]    # optional, see parse_navigation
        [dispersion.execution]     # optional, see parse_execution

    ``sigma`` (standard deviations) or ``covariance`` — exactly one, or neither
    when a navigation or execution table is given (no initial-state dispersion)
    — in the scenario's length unit and length unit per second.

    Parameters
    ----------
    raw : mapping
        The parsed ``[dispersion]`` table.
    length_unit : str
        The scenario's length unit, for the messages.
    field : str
        Prefix of the field names in the messages.
    events : mapping, optional
        Burn name → time: the burns that per-burn error entries may name.

    Returns
    -------
    dispersion : Dispersion
        Covariance and factor in the scenario's length unit (and per second),
        with the table's ``seed`` and ``samples`` (None when not given), error
        models and guidance mode.

    Raises
    ------
    ScenarioError
        Unknown key, both or neither of sigma/covariance (neither is allowed
        with an error model), a negative sigma, a non-symmetric or
        non-positive-semidefinite covariance, a bad seed, sample count,
        guidance mode or error model; the message names the field and the fix.
    """
    keys(raw, _KEYS, field)
    present = [k for k in ("sigma", "covariance") if k in raw]
    errors = [k for k in ("navigation", "execution") if k in raw]
    if len(present) > 1 or (not present and not errors):
        got = ", ".join(present) if present else "none"
        raise ScenarioError(
            f"give exactly one of sigma (6 standard deviations) or covariance (6 × 6) (got {got})", field=field
        )
    seed, samples = raw.get("seed"), raw.get("samples")
    if not present:
        disp = Dispersion.zero(seed=seed, samples=samples)
    elif present[0] == "sigma":
        disp = Dispersion.from_sigma(raw["sigma"], seed=seed, samples=samples, field=f"{field}.sigma",
                                     length_unit=length_unit)
    else:
        disp = Dispersion.from_covariance(raw["covariance"], seed=seed, samples=samples,
                                          field=f"{field}.covariance", length_unit=length_unit)
    ev = events or {}
    nav = parse_navigation(raw["navigation"], length_unit=length_unit, field=f"{field}.navigation", events=ev) \
        if "navigation" in raw else None
    exe = parse_execution(raw["execution"], length_unit=length_unit, field=f"{field}.execution", events=ev) \
        if "execution" in raw else None
    guidance = check_guidance(raw.get("guidance", DEFAULT_GUIDANCE), f"{field}.guidance")
    return replace(disp, navigation=nav, execution=exe, guidance=guidance)


def check_reach(disp: Dispersion, scenario) -> None:
    """Refuse a dispersion whose 3σ reaches beyond where the linear model holds.

    The limits are the plan checks' (:data:`rpoplan.dynamics.LINEAR_LIMIT` of R for the radial
    and out-of-plane 1σ and of ωR for the velocity's, :data:`~rpoplan.dynamics.DOWNRANGE_LIMIT`
    of πR downrange), applied to ``REACH_SIGMAS`` standard deviations: samples there would be
    summarised as Δv of a model that no longer describes them (a σ given in the wrong unit).
    """
    from ..dynamics import DOWNRANGE_LIMIT, LINEAR_LIMIT
    from .._units import LENGTH_UNITS

    unit = scenario.length_unit
    R = scenario.target.radius_m / LENGTH_UNITS[unit]
    sd = np.sqrt(np.clip(np.diag(disp.covariance), 0.0, None))
    reach = {
        "x": (sd[0], DOWNRANGE_LIMIT * math.pi * R, f"{DOWNRANGE_LIMIT:g}·πR"),
        "y": (sd[1], LINEAR_LIMIT * R, f"{LINEAR_LIMIT:g}·R"),
        "z": (sd[2], LINEAR_LIMIT * R, f"{LINEAR_LIMIT:g}·R"),
        "velocity": (math.hypot(*sd[3:]), LINEAR_LIMIT * scenario.omega * R, f"{LINEAR_LIMIT:g}·ωR"),
    }
    for axis, (sigma, limit, name) in reach.items():
        if not REACH_SIGMAS * sigma <= limit:
            u = f"{unit}/s" if axis == "velocity" else unit
            raise ScenarioError(
                f"the dispersion's 1σ of {axis} is {sigma:.4g} {u}: {REACH_SIGMAS:g}σ reaches beyond {name} ="
                f" {limit:.4g} {u}, where the linear model no longer holds, so its samples' Δv would mean"
                f" nothing; check the unit of sigma/covariance (the scenario's {unit} and {unit}/s) or give"
                f" 1σ ≤ {limit / REACH_SIGMAS:.4g} {u}",
                field="dispersion",
            )
