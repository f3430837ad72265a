"""The guided plan: what the onboard targeting does with a navigated state at each burn.

Everything here is linear in deviations from the nominal plan (the exact
MM_CW_TGT solution from the nominal initial state), and is built from the
one assembly (:func:`rpoplan.assembly.assemble`, :func:`~rpoplan.assembly.influence`)
and the model's transition matrices (:attr:`rpoplan.Scenario.model`), so it
holds for every relative-dynamics model.

**Stage k** (burn k at t_k) re-targets the constraints still ahead — those at
t_i ≥ t_k (a constraint at a burn's epoch applies after it) — with the
selected components of burns k, k+1, … from the navigated pre-burn state
x̂_k.  In deviations δx̂_k from the nominal pre-burn state, with the rows of
the assembly that remain (``A_k = A[R] Φ(t₀, t_k)``, ``B_k = B[R, C]``)::

    δu = −B_k⁺ A_k δx̂_k     (weighted least squares, minimum norm)

The pseudo-inverse is taken in physical scale, the weights of
:mod:`rpoplan.assembly._conditioning`: a row whose quantity is in L·s⁻ᵏ is
divided by ωᵏ (rows compared in length units), the Δv columns are all in one
unit.  Singular values below ``max(σ_max, 1)/MAX_CONDITION`` of
``B̃ = diag(ω^{1−k_i}) B_k`` are the directions the remaining burns cannot
move (discarded, never inverted); a stage whose kept singular values make
κ > ``WARN_CONDITION`` warns.  Rows the remaining burns cannot change at all
(a position constraint at the burn's own epoch) are what the last burns
"cannot null"; a stage with more reachable rows than rank leaves residuals
(least squares).  Zero deviation gives zero correction, so without errors
every stage flies the nominal plan.

Only burn k's own components of δu are executed; the later ones are
re-computed at their own burns (closed loop).  Stage 1 is the scenario's
square system itself, through :class:`rpoplan.exact.ExactGains`
(``G₁ = G Φ(t₀, t₁)``); open loop executes all of stage 1's solution.

What depends on the scenario alone (its nominal plan's checks, the gains, the
stages) is kept for the last few scenarios analysed, by identity — scenarios
are immutable — so a study of several error models or guidance modes of one
scenario targets and checks it once.

Imports numpy only.
"""

from __future__ import annotations

import collections
import threading
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..assembly import (MAX_CONDITION, WARN_CONDITION, IllConditionedWarning, burn_influence, controllability,
                        nondimensional_B, rate_power)
from ..assembly import condition_from_singular_values, singular_cut
from ..exact import precompute_gains, solve_exact
from ..scenario._error_models import GatesSpec, check_guidance

__all__ = ["GuidedPlan", "Stage", "guided_plan"]


@dataclass(frozen=True, eq=False)
class Stage:
    """The re-targeting at one burn (module docstring).

    Attributes
    ----------
    burn : str
    index : int
        Burn index (0-based).
    constraints : tuple of str
        Labels of the constraints re-targeted (epoch ≥ the burn's).
    unreachable : tuple of str
        Those no remaining burn can change: they keep whatever error reaches them.
    unknowns : int
        Selected components of this and the later burns.
    rank : int
        Directions the stage controls (singular values kept).
    condition_number : float
        κ = max(σ_max, 1)/σ_min of the kept singular values of B̃ (1 when rank 0).
    least_squares : bool
        More reachable constraints than rank: errors leave residuals.
    gain : ndarray (m_k, 6)
        This burn's component deviations per unit navigated pre-burn state deviation.
    """

    burn: str
    index: int
    constraints: tuple[str, ...]
    unreachable: tuple[str, ...]
    unknowns: int
    rank: int
    condition_number: float
    least_squares: bool
    gain: np.ndarray = field(repr=False)

    def to_dict(self) -> dict:
        """The stage as JSON-ready values (``docs/json.md``).

        Returns
        -------
        data : dict
            ``burn``, ``constraints`` and ``unreachable`` (lists of labels), ``unknowns``, ``rank``,
            ``condition_number`` and ``least_squares``.
        """
        return {"burn": self.burn, "constraints": list(self.constraints), "unreachable": list(self.unreachable),
                "unknowns": self.unknowns, "rank": self.rank, "condition_number": self.condition_number,
                "least_squares": self.least_squares}


@dataclass(frozen=True, eq=False)
class GuidedPlan:
    """The nominal plan, the transition matrices between its burns and the stage gains.

    Attributes
    ----------
    scenario : Scenario
    guidance : str
        ``"closed-loop"`` or ``"open-loop"``.
    burn_names : tuple of str
    times : ndarray (K,)
        Burn epochs, s.
    t0 : float
    nominal_dv : ndarray (K, 3)
        The nominal plan's Δv vectors (length unit/s).
    nominal_before : ndarray (K, 6)
        Nominal pre-burn states.
    ranges : ndarray (K,)
        Nominal range ‖r‖ before each burn (length unit).
    phi0 : ndarray (6, 6)
        Φ(t₁, t₀).
    phis : ndarray (K − 1, 6, 6)
        Φ(t_{k+1}, t_k).
    stages : tuple of Stage
        One per burn (closed loop), or the first only (open loop).
    open_gain : ndarray (m, 6)
        Stage 1's gain for every selected component (open loop).
    col_burn, col_axis : ndarray (m,)
        Burn and axis of each selected component.
    A : ndarray (n_c, 6)
        Constraint rows per unit initial state at t₀.
    E : ndarray (n_c, K, 3)
        Constraint rows per unit Δv at each burn (:func:`rpoplan.assembly.influence`).
    constraint_labels : tuple of str
    constraint_values : ndarray (n_c,)
        The nominal achieved values ``row · s`` (the constraints' right-hand sides).
    nav_factors : tuple of (ndarray (6, 6) or None)
        ``L`` with ``L Lᵀ = N_k`` per burn (None: perfect navigation there).
    nav_covariances : tuple of (ndarray (6, 6) or None)
        N_k itself.
    gates : tuple of (GatesSpec or None)
        Execution errors per burn (None: executed exactly).
    """

    scenario: object = field(repr=False)
    guidance: str
    burn_names: tuple[str, ...]
    times: np.ndarray
    t0: float
    nominal_dv: np.ndarray
    nominal_before: np.ndarray
    ranges: np.ndarray
    phi0: np.ndarray
    phis: np.ndarray
    stages: tuple[Stage, ...]
    open_gain: np.ndarray
    col_burn: np.ndarray
    col_axis: np.ndarray
    A: np.ndarray
    E: np.ndarray
    constraint_labels: tuple[str, ...]
    constraint_values: np.ndarray
    nav_factors: tuple
    nav_covariances: tuple
    gates: tuple[GatesSpec | None, ...]

    @property
    def n_burns(self) -> int:
        return len(self.burn_names)

    def burn_gain(self, k: int) -> np.ndarray:
        """Burn k's component deviations per unit navigated state deviation at the burn that targets it:
        stage k's gain (closed loop) or stage 1's rows for burn k (open loop).

        Parameters
        ----------
        k : int
            Burn index, 0-based.

        Returns
        -------
        gain : ndarray, shape (m_k, 6)
            Deviation of each of burn k's selected components (length unit/s) per unit deviation of the navigated
            LVLH state (1/s on positions, 1 on velocities).
        """
        if self.guidance == "closed-loop":
            return self.stages[k].gain
        return self.open_gain[self.col_burn == k]

    def components(self, k: int) -> np.ndarray:
        """Axes of burn k's selected components.

        Parameters
        ----------
        k : int
            Burn index, 0-based.

        Returns
        -------
        axes : ndarray of int, shape (m_k,)
            The LVLH axes (0 = x, 1 = y, 2 = z) of burn k's selected components, in column order.
        """
        return self.col_axis[self.col_burn == k]


def _stage(system, k: int, A0: np.ndarray, phi_back: np.ndarray, max_condition: float, burn_name: str) -> Stage:
    """Stage k's gain and diagnosis (module docstring)."""
    sc = system.scenario
    tk = sc.burns[k].time
    cons = sc.constraints
    rows = [i for i, c in enumerate(cons) if c.time >= tk]
    cols = np.nonzero(system.col_burn >= k)[0]
    own = system.col_burn[cols] == k
    labels = tuple(cons[i].label for i in rows)
    w = sc.model.mean_motion
    if not rows or cols.size == 0:
        return Stage(burn_name, k, labels, labels, int(cols.size), 0, 1.0, False, np.zeros((int(own.sum()), 6)))
    kpow = np.array([rate_power(cons[i].key) for i in rows], dtype=float)
    weight = w ** (-kpow)  # rows in units of L (docstring); columns share one unit
    Ak = A0[rows] @ phi_back
    Bt = nondimensional_B(system, rate=w)[np.ix_(rows, cols)]  # B̃ = diag(ω^{1−k}) B_k
    U, s, Vt = np.linalg.svd(Bt, full_matrices=False)
    cut = singular_cut(s, max_condition)
    keep = s > cut
    r = int(keep.sum())
    reach = np.linalg.norm(Bt, axis=1) > cut
    unreachable = tuple(lab for lab, ok in zip(labels, reach) if not ok)
    kappa = condition_from_singular_values(s, r) if r else 1.0  # over the kept singular values, s[:r]
    if kappa > WARN_CONDITION:
        warnings.warn(
            f"the re-targeting at {burn_name} is ill-conditioned (physical condition number {kappa:.3g} > "
            f"{WARN_CONDITION:g}): navigation errors there are amplified strongly in its Δv",
            IllConditionedWarning, stacklevel=4)
    # δu = −ω B̃⁺ W A_k δx̂ (the uniform column scale ω does not change the minimum-norm solution)
    pinv = (Vt[keep].T / s[keep]) @ U[:, keep].T
    gain_all = -w * pinv @ (weight[:, None] * Ak)
    return Stage(burn_name, k, labels, unreachable, int(cols.size), r, kappa, r < int(reach.sum()),
                 np.ascontiguousarray(gain_all[own]))


# The nominal plans of the last scenarios analysed, keyed on the scenario itself (immutable, it hashes and
# compares by identity, and the key holds it while it is kept): a trade study over error models or guidance
# modes checks and targets each scenario once.  The first analysis's warnings are kept and re-issued.
_MEMO: collections.OrderedDict = collections.OrderedDict()
_MEMO_SIZE = 8
_MEMO_LOCK = threading.Lock()


def _nominal(scenario, max_condition: float) -> dict:
    """Everything of the guided plan that depends on the scenario alone (memoised; module docstring)."""
    key = (scenario, max_condition)
    with _MEMO_LOCK:
        hit = _MEMO.get(key)
        if hit is not None:
            _MEMO.move_to_end(key)
            return hit
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = _nominal_uncached(scenario, max_condition)
    out["warnings"] = tuple((w.category, str(w.message)) for w in caught)
    with _MEMO_LOCK:
        _MEMO[key] = out
        while len(_MEMO) > _MEMO_SIZE:
            _MEMO.popitem(last=False)
    return out


def _nominal_uncached(scenario, max_condition: float) -> dict:
    # The nominal plan passes every check `rpoplan solve` makes (residual, the linear model's validity,
    # caps, path constraints): a scenario the solve refuses is not analysed.
    nominal = solve_exact(scenario, max_condition=max_condition)
    gains = precompute_gains(nominal.system, max_condition=max_condition)  # the same system, diagnosed once
    system = gains.system
    sc = system.scenario
    model = sc.model
    names = tuple(b.name for b in sc.burns)
    times = np.array([b.time for b in sc.burns], dtype=float)
    K = len(names)
    s0 = np.asarray(sc.s0, dtype=float)
    vbar = gains.dv_vectors(s0)[0]
    # One call for every transition matrix: Φ(t₁, t₀), Φ(t_{k+1}, t_k), Φ(t₀, t_k) (Φ(t, t) = I exactly).
    Phi = model.stm(np.concatenate([times, np.full(K, sc.t0)]), np.concatenate([[sc.t0], times[:-1], times]))
    phi0, phis, backs = Phi[0], Phi[1:K], Phi[K:]
    before = np.empty((K, 6))
    x = phi0 @ s0
    for k in range(K):
        before[k] = x
        if k + 1 < K:
            y = x.copy()
            y[3:] += vbar[k]
            x = phis[k] @ y
    ranges = np.linalg.norm(before[:, :3], axis=1)
    # Stage 1 through the exact gains: G₁ = G Φ(t₀, t₁).
    G1 = gains.G @ backs[0]
    own1 = system.col_burn == 0
    # Stage 1 is square and controllable (checked by the gains): every constraint reachable, full rank.
    stages = [Stage(names[0], 0, tuple(c.label for c in sc.constraints), (), system.B.shape[1], system.B.shape[0],
                    controllability(system, max_condition=max_condition).condition_number, False,
                    np.ascontiguousarray(G1[own1]))]
    with warnings.catch_warnings(record=True) as caught:  # the later stages' warnings concern the closed loop
        warnings.simplefilter("always")
        for k in range(1, K):
            stages.append(_stage(system, k, system.A, backs[k], max_condition, names[k]))
    E = burn_influence(system)
    values = np.array([c.value for c in sc.constraints], dtype=float)
    for a in (times, vbar, before, ranges, phi0, phis, G1, E, values):
        a.setflags(write=False)
    return {"scenario": scenario, "system": system, "names": names, "times": times, "vbar": vbar, "before": before,
            "ranges": ranges, "phi0": phi0, "phis": phis, "G1": G1, "stages": tuple(stages), "E": E,
            "values": values, "stage_warnings": tuple((w.category, str(w.message)) for w in caught)}


def guided_plan(scenario, dispersion, *, guidance: str | None = None,
                max_condition: float = MAX_CONDITION) -> GuidedPlan:
    """The nominal plan and the guidance of each burn under ``dispersion``'s error models.

    Parameters
    ----------
    scenario : Scenario
        A square MM_CW_TGT scenario (as for :func:`rpoplan.solve` with the exact method).
    dispersion : Dispersion
        Gives the navigation and execution models and the guidance mode.
    guidance : {"closed-loop", "open-loop"}, optional
        Overrides the dispersion's mode.
    max_condition : float
        Largest accepted physical condition number (stage 1, and the cut of the later stages).

    Returns
    -------
    GuidedPlan

    Raises
    ------
    ScenarioError, NotSquareError, UncontrollableError, PlanCheckError, InequalityError
        As for :func:`rpoplan.exact.solve_exact`.
    """
    mode = check_guidance(dispersion.guidance if guidance is None else guidance, "guidance")
    nom = _nominal(scenario, float(max_condition))
    # The nominal plan's warnings, issued at every analysis; the later stages' in closed loop only.
    for category, msg in nom["warnings"] + (nom["stage_warnings"] if mode == "closed-loop" else ()):
        warnings.warn(msg, category, stacklevel=2)
    sc, names, ranges = nom["scenario"], nom["names"], nom["ranges"]
    K = len(names)
    stages = nom["stages"] if mode == "closed-loop" else nom["stages"][:1]
    times, vbar, before, phi0, phis, G1, E, values = (nom[k] for k in ("times", "vbar", "before", "phi0", "phis",
                                                                          "G1", "E", "values"))
    system = nom["system"]
    nav = dispersion.navigation
    exe = dispersion.execution
    nav_specs = nav.specs(names) if nav is not None else [None] * K
    nav_factors = tuple(None if sp is None else np.asarray(sp.factor_at(float(ranges[k])), dtype=float)
                        for k, sp in enumerate(nav_specs))
    nav_covs = tuple(None if sp is None else np.asarray(sp.covariance_at(float(ranges[k])), dtype=float)
                     for k, sp in enumerate(nav_specs))
    gates = tuple(exe.specs(names)) if exe is not None else (None,) * K
    return GuidedPlan(
        scenario=sc, guidance=mode, burn_names=names, times=times, t0=float(sc.t0), nominal_dv=vbar,
        nominal_before=before, ranges=ranges, phi0=phi0, phis=phis, stages=stages,
        open_gain=np.ascontiguousarray(G1), col_burn=np.asarray(system.col_burn), col_axis=np.asarray(system.col_axis),
        A=system.A, E=E, constraint_labels=tuple(c.label for c in sc.constraints), constraint_values=values,
        nav_factors=nav_factors, nav_covariances=nav_covs, gates=gates,
    )


