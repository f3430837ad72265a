"""Rank and conditioning of the MM_CW_TGT system, judged in physical scale.

Row normalisation makes every row of B a unit vector, so a row that is pure
roundoff (``sin 2π / ω ≈ 1e-13`` after a transfer of one revolution) looks as
healthy as any other.  Here B is nondimensionalised with the target's orbit
rate ω instead — time in units of 1/ω, every length in one length unit L —
and nothing else:

* a row that constrains a position (or an elevation functional, a length)
  is divided by L, a velocity row by Lω, an acceleration row by Lω²;
* a Δv column is multiplied by Lω.

L cancels, so ``B̃ = diag(ω^{1−k_i}) B`` with k_i = 0, 1, 2 for position,
velocity and acceleration rows.  Its entries are the dimensionless CW
sensitivities (sin ωτ, 1 − cos ωτ, 3ωτ − 4 sin ωτ, …): O(1) for transfers of
a fraction of an orbit, growing like ωτ with the secular terms of long
transfers.  The roundoff row stays ~1e-16 and the singular values of B̃ say
what the physics says.

The physical condition number is κ = max(σ_max, 1)/σ_min, σ_min the n-th
singular value of B̃ (n the number of constraints).  The 1 is the orbit's own
sensitivity — a Δv of Lω moves a position by about L in 1/ω — so a single
constraint that a burn can hardly move (a y burn half an orbit before a y
constraint: B̃ = sin π ≈ 1e-16) is as singular as one far below σ_max.  κ
bounds how much a relative error in the initial state or the targets is
amplified in Δv, in units where every term is comparable.  Double precision
leaves ~16 digits:

* κ > :data:`MAX_CONDITION` (1e10, fewer than ~6 digits left, and the
  linear model's answer is then dominated by how exactly the epochs were
  typed) is an :class:`~rpoplan.UncontrollableError` naming the constraint
  groups in the weak directions and why they are weak;
* κ > :data:`WARN_CONDITION` (1e6) is an :class:`IllConditionedWarning`.

The same module serves the exact solve, the gains, the convex methods, the
sweeps and the iterative corrector: there is one definition of "singular".
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from .._errors import UncontrollableError
from .._lazy import remember_last

__all__ = [
    "MAX_CONDITION",
    "WARN_CONDITION",
    "IllConditionedWarning",
    "Controllability",
    "rate_power",
    "length_scale",
    "nondimensional_B",
    "physical_condition",
    "condition_from_singular_values",
    "singular_cut",
    "controllability",
    "require_controllable",
]

#: Largest physical condition number accepted (see the module docstring).
MAX_CONDITION = 1e10

#: Physical condition number above which a plan is solved but flagged.
WARN_CONDITION = 1e6

# A left singular vector's entry below this share of its largest entry does not
# put that constraint in the vector's group.
_GROUP_WEIGHT = 1e-3

# A column whose nondimensional norm is below this share of the largest one is idle.
_IDLE_SHARE = 1e-12

# ωτ/π within this (relative) of a whole number is "a whole number of half revolutions".
_HALF_REV_TOL = 1e-6

# Spans ωτ below this are "coincident" epochs.
_COINCIDENT = 1e-6


class IllConditionedWarning(UserWarning):
    """The MM_CW_TGT system is solvable but amplifies input errors strongly (physical scale)."""


def rate_power(key: str) -> int:
    """Power of the rate in the unit of a constraint quantity: 0 position/elevation, 1 velocity, 2 acceleration.

    Parameters
    ----------
    key : str
        A constraint key (:data:`rpoplan.scenario.CONSTRAINT_KEYS`).

    Returns
    -------
    k : int
        2 for ``*ddot``, 1 for ``*dot``, 0 otherwise: the unit is length unit · s⁻ᵏ.
    """
    if key.endswith("ddot"):
        return 2
    if key.endswith("dot"):
        return 1
    return 0


def length_scale(scenario) -> float:
    """The scenario's own length scale (its length unit): positions, velocities/ω, accelerations/ω².

    The largest of the initial state and the constraint targets so expressed;
    1 when all are zero (a plan from rest at the target to the target).

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    L : float
        max(‖r0‖, ‖v0‖/ω, |target_i|/ωᵏⁱ over the non-elevation constraints), in
        the scenario's length unit; 1.0 when that is zero or not finite.
    """
    w = scenario.omega
    x = np.asarray(scenario.s0, dtype=float).tolist()
    L = max(math.hypot(x[0], x[1], x[2]), math.hypot(x[3], x[4], x[5]) / w, _target_scale(scenario.constraints, w))
    return L if L > 0 and math.isfinite(L) else 1.0


@remember_last
def _target_scale(constraints: tuple, w: float) -> float:
    """max |target_i|/ωᵏⁱ over the non-elevation constraints (0 without any); a re-solve
    (``with_initial_state``) keeps its constraints and changes only s0."""
    return max((abs(c.target) / w ** rate_power(c.key) for c in constraints if not c.key.startswith("elevation")),
               default=0.0)


def nondimensional_B(system, rate: float | None = None, B=None) -> np.ndarray:
    """``B̃ = diag(ω^{1−k_i}) B``: the system's B (or another matrix with its rows and Δv columns,
    e.g. a finite-difference Jacobian) in units of the orbit rate (module docstring).

    Parameters
    ----------
    system : LinearSystem
        Gives the constraint keys (k_i, :func:`rate_power`) and ω.
    rate : float, optional
        ω, rad/s; default the scenario's.
    B : array_like, shape (n, m), optional
        The matrix to scale; default ``system.B``.

    Returns
    -------
    Bt : ndarray, shape (n, m)
        Dimensionless: the change of each constraint, in units of L ωᵏⁱ, per
        unit burn component in units of L ω.
    """
    w = float(system.scenario.omega if rate is None else rate)
    k = np.array([rate_power(c.key) for c in system.scenario.constraints], dtype=float)
    M = np.asarray(system.B if B is None else B, dtype=float)
    return M * (w ** (1.0 - k))[:, None]


def physical_condition(system, B=None) -> float:
    """κ = max(σ_max, 1)/σ_n of :func:`nondimensional_B` (module docstring); inf when singular.

    Parameters
    ----------
    system : LinearSystem
    B : array_like, shape (n, m), optional
        Another matrix with the rows and columns of ``system.B`` (default ``system.B``).

    Returns
    -------
    kappa : float
        Dimensionless, ≥ 1; ``inf`` when σ_n = 0, when there are no rows or
        fewer columns than rows, or when B̃ is not finite.
    """
    Bt = nondimensional_B(system, B=B)
    n, m = Bt.shape
    if n == 0 or m < n or not np.all(np.isfinite(Bt)):
        return math.inf
    return condition_from_singular_values(np.linalg.svd(Bt, compute_uv=False), n)


def condition_from_singular_values(s: np.ndarray, n: int) -> float:
    """max(σ_max, 1)/σ_n: the orbit's own unit sensitivity bounds σ_max from below (module docstring).

    Parameters
    ----------
    s : ndarray
        Singular values of B̃, descending.
    n : int
        How many count: σ_n is ``s[n - 1]``.

    Returns
    -------
    kappa : float
        The physical condition number, ``inf`` when σ_n is zero or missing.
    """
    smin = float(s[n - 1]) if s.size >= n else 0.0
    return math.inf if smin == 0.0 else max(float(s[0]), 1.0) / smin


def singular_cut(s: np.ndarray, limit: float) -> float:
    """The singular value at or below which κ would exceed ``limit``: max(σ_max, 1)/limit.

    Parameters
    ----------
    s : ndarray
        Singular values of B̃, descending.
    limit : float
        The largest acceptable condition number.

    Returns
    -------
    cut : float
        Singular values at or below it are out of reach.
    """
    return max(float(s[0]) if s.size else 0.0, 1.0) / limit


@dataclass(frozen=True, eq=False)
class Controllability:
    """Physical-scale diagnosis of B (see the module docstring).

    Attributes
    ----------
    condition_number : float
        κ = max(σ_max, 1)/σ_n of B̃ (inf when a constraint is unreachable).
    singular_values : ndarray
        Of B̃, descending.
    weak_groups : list of list of str
        Constraint labels with weight in each left singular direction whose
        singular value is below σ_max / :data:`WARN_CONDITION`.
    singular_groups : list of list of str
        The same for σ below σ_max / ``max_condition`` (the ones that make
        the system unsolvable).
    idle_components : list of str
        Burn components that affect no constraint (square systems only).
    reasons : list of str
        Why the weak directions are weak, where a timing explains it
        (whole numbers of half revolutions, coincident epochs).
    max_condition : float
    """

    condition_number: float
    singular_values: np.ndarray
    weak_groups: list[list[str]]
    singular_groups: list[list[str]]
    idle_components: list[str]
    reasons: list[str] = field(default_factory=list)
    max_condition: float = MAX_CONDITION

    @property
    def controllable(self) -> bool:
        """No constraint group is out of reach and no component is idle."""
        return self.condition_number <= self.max_condition and not self.idle_components


def _groups(U: np.ndarray, s: np.ndarray, cut: float, labels) -> list[list[str]]:
    out: list[list[str]] = []
    for k in np.nonzero(s < cut)[0]:
        u = np.abs(U[:, k])
        g = [labels[i] for i in np.nonzero(u > _GROUP_WEIGHT * u.max())[0]]
        if g not in out:
            out.append(g)
    return out


def _reasons(system, groups: list[list[str]]) -> list[str]:
    """Timings that explain weak directions: spans of n·π of the target's true anomaly (ωτ = nπ on a
    circular orbit) and coincident epochs."""
    sc = system.scenario
    w = sc.omega
    model = sc.model
    circular = model.eccentricity == 0.0
    by_label = {c.label: c for c in sc.constraints}
    burns = sc.burns
    out: list[str] = []

    def add(msg):
        if msg not in out:
            out.append(msg)

    for g in groups:
        times = sorted({by_label[lab].time for lab in g if lab in by_label})
        for tc in times:
            for b in burns:
                tau = tc - b.time
                if tau < 0:
                    continue
                a = w * tau if circular else float(model.true_anomaly(tc) - model.true_anomaly(b.time))
                n = a / math.pi
                if a < _COINCIDENT:
                    if tau > 0:
                        add(f"{b.name} is only {tau:.3g} s before the constraint epoch t = {tc:.6g} s")
                    continue
                if round(n) >= 1 and abs(n - round(n)) <= _HALF_REV_TOL * n:
                    revs = round(n) / 2
                    off = '' if abs(n - round(n)) == 0 else f' to {abs(n - round(n)) * math.pi:.1e} rad'
                    if circular:
                        add(f"{b.name} → t = {tc:.6g} s spans {revs:g} revolution{'s' if revs != 1 else ''}"
                            f" (ωτ = {round(n)}π{off}), a span at which a CW transfer cannot change "
                            + ("the out-of-plane position and the radial position" if round(n) % 2 == 0
                               else "the out-of-plane position"))
                    else:  # the out-of-plane motion is ρy = A cos θ + B sin θ: no ẏ effect after nπ of θ
                        add(f"{b.name} → t = {tc:.6g} s spans {revs:g} revolution{'s' if revs != 1 else ''} of"
                            f" the target's true anomaly (Δθ = {round(n)}π{off}), a span at which a transfer"
                            " cannot change the out-of-plane position")
    for a, b in zip(burns, burns[1:]):
        if w * (b.time - a.time) < _COINCIDENT:
            add(f"burns {a.name} and {b.name} are only {b.time - a.time:.3g} s apart (ωΔt = {w * (b.time - a.time):.1e}):"
                " their columns are nearly the same")
    return out


def controllability(system, *, max_condition: float = MAX_CONDITION) -> Controllability:
    """Physical-scale diagnosis of the system's B (see the module docstring).

    Parameters
    ----------
    system : LinearSystem
    max_condition : float
        Largest accepted physical condition number.

    Returns
    -------
    Controllability
        Memoised on the system (immutable): a solve and the gains of the same system diagnose it once.
    """
    memo = system.__dict__.setdefault("_controllability", {})
    diag = memo.get(max_condition)
    if diag is None:
        diag = memo[max_condition] = _controllability(system, max_condition)
    return diag


def _controllability(system, max_condition: float) -> Controllability:
    labels = system.row_labels
    n, m = system.B.shape
    if n == 0 or m == 0:
        return Controllability(math.inf, np.zeros(0), [list(labels)], [list(labels)], list(system.col_labels),
                            max_condition=max_condition)
    Bt = nondimensional_B(system)
    if not np.all(np.isfinite(Bt)):
        bad = [labels[i] for i in np.nonzero(~np.isfinite(Bt).all(axis=1))[0]]
        return Controllability(math.inf, np.zeros(0), [bad], [bad], [], ["the transition matrices overflowed"],
                            max_condition=max_condition)
    U, s, _ = np.linalg.svd(Bt, full_matrices=False)
    cond = condition_from_singular_values(s, n)
    if m < n:  # more constraints than components: rank at most m
        s = np.concatenate([s, np.zeros(n - m)])
        U = np.linalg.svd(Bt, full_matrices=True)[0]
    weak = _groups(U, s, singular_cut(s, WARN_CONDITION), labels) if cond > WARN_CONDITION else []
    singular = _groups(U, s, singular_cut(s, max_condition), labels) if cond > max_condition else []
    idle: list[str] = []
    if n == m:
        cn = np.linalg.norm(Bt, axis=0)
        idle = [system.col_labels[j] for j in np.nonzero(cn <= _IDLE_SHARE * max(cn.max(), 1e-300))[0]]
    reasons = _reasons(system, singular or weak) if (weak or singular) else []
    return Controllability(cond, s, weak, singular, idle, reasons, max_condition=max_condition)


def require_controllable(system, *, max_condition: float = MAX_CONDITION, what: str = "the plan") -> Controllability:
    """Diagnose B; raise :class:`UncontrollableError` if it is singular in physical scale, warn if ill-conditioned.

    Parameters
    ----------
    system : LinearSystem
    max_condition : float
        Largest accepted physical condition number.
    what : str
        What the system is, for the warning (``"the plan"``).

    Returns
    -------
    Controllability
        For the caller to record (``plan.info["condition_number"]``).

    Raises
    ------
    UncontrollableError
        κ > ``max_condition`` or an idle component.

    Warns
    -----
    IllConditionedWarning
        κ > :data:`WARN_CONDITION`.
    """
    diag = controllability(system, max_condition=max_condition)
    if not diag.controllable:
        raise UncontrollableError(diag.condition_number, diag.singular_groups, diag.idle_components,
                                  reasons=diag.reasons, max_condition=max_condition)
    if diag.condition_number > WARN_CONDITION:
        groups = "; ".join("{" + ", ".join(g) + "}" for g in diag.weak_groups)
        why = (" (" + "; ".join(diag.reasons) + ")") if diag.reasons else ""
        warnings.warn(
            f"{what} is ill-conditioned: physical condition number {diag.condition_number:.3g} (above"
            f" {WARN_CONDITION:.0e}); errors in the initial state or the targets are amplified up to that factor"
            f" in Δv; weak: {groups}{why}",
            IllConditionedWarning,
            stacklevel=3,
        )
    return diag
