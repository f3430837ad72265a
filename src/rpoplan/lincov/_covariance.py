"""Linear covariance analysis of a guided plan (Geller 2006, "Linear covariance techniques for
orbital rendezvous analysis and autonomous onboard mission planning", J. Guid. Control Dyn. 29(6)).

Every quantity of the flight is, to first order, a linear function of the
independent zero-mean error sources: the initial-state deviation δx₀ ~ (0, P₀),
the navigation errors n_k ~ (0, N_k) and the execution errors e_k at each burn.
Writing each as ``M ζ`` with ζ the stacked unit-variance sources (columns of
M: 6 for δx₀, 6 per navigated burn, 3 per executed burn), covariances are
``Cov(a, b) = M_a M_bᵀ``.  The recursion over the burns (docs/covariance.md)::

    M_x(t₁⁻)  = Φ(t₁, t₀) [L₀ 0 …]                       true pre-burn state
    M_x̂,k     = M_x(t_k⁻) + [… L_{N,k} …]                 navigated state
    M_c,k     = S_k G_k M_x̂,k                            commanded Δv (3 × ·); open loop: G₁'s rows, from M_x̂,1
    κ_k, Q_k  = GatesSpec.moments(c̄_k + m_c,k, M_c,k M_c,kᵀ)   executed v = κ c + e, Cov(e) = Q
    M_v,k     = κ_k M_c,k + [… L_{Q,k} …]                executed Δv,  L_Q L_Qᵀ = Q_k
    M_x(t_k⁺) = M_x(t_k⁻) + Γ M_v,k,   M_x(t_{k+1}⁻) = Φ(t_{k+1}, t_k) M_x(t_k⁺)

and the means of the deviations (zero but for the pointing error's E[cos|θ|] < 1,
which shortens every burn a little and which the closed loop corrects) follow
the same recursion: ``m_c = S_k G_k m_x``, ``m_v = κ_k (c̄_k + m_c) − c̄_k``.

with S_k the scatter of burn k's selected components into (x, y, z), G_k the
stage gain of :mod:`._plan` and Γ = [0; I₃].  The execution error is
uncorrelated with everything before it (its ε's are zero-mean and independent
of the commanded Δv), so its column block is new.  The constraints' achieved
values are ``δs_c = A δx₀ + Σ_k E_k δv_k`` (the assembly's A and influence
E), so ``M_s = A M_x₀ + Σ_k E_k M_v,k``.

The means and covariances are exact for the linear model and the Gates model
as the Monte Carlo flies it, except that ``E[ĉĉᵀ]`` (the fixed-magnitude
error's direction) is evaluated for a Gaussian command — the commands are
Gaussian but for the execution errors of earlier burns, whose non-Gaussian
share :class:`LinCovResult` reports per burn.

Imports numpy only.
"""

from __future__ import annotations

import numpy as np

from ..assembly import MAX_CONDITION
from ._plan import GuidedPlan, guided_plan
from ._result import LinCovResult

__all__ = ["linear_covariance", "propagate_factors", "psd_factor"]


def psd_factor(Q: np.ndarray) -> np.ndarray:
    """L with L Lᵀ = Q for a symmetric positive semidefinite Q (eigen-decomposition; negative roundoff → 0).

    Parameters
    ----------
    Q : ndarray (n, n)

    Returns
    -------
    L : ndarray (n, n)
    """
    lam, V = np.linalg.eigh(0.5 * (Q + Q.T))
    return V * np.sqrt(np.clip(lam, 0.0, None))


def _exec_factor(Q: np.ndarray) -> np.ndarray:
    """A factor of an execution-error covariance: Cholesky when Q is positive definite (a third of an
    eigen-decomposition's cost), else :func:`psd_factor`.  Only L Lᵀ enters the analysis (the three
    columns of a burn's execution error are summed whenever they are read), so either factor serves."""
    try:
        return np.linalg.cholesky(Q)
    except np.linalg.LinAlgError:
        return psd_factor(Q)


def propagate_factors(plan: GuidedPlan, P0_factor: np.ndarray) -> dict:
    """The factor recursion of the module docstring.

    Parameters
    ----------
    plan : GuidedPlan
    P0_factor : ndarray (6, 6)
        L₀ with L₀ L₀ᵀ = P₀ (initial state at t₀).

    Returns
    -------
    dict
        ``initial`` (6, nζ), ``before``, ``after`` (K, 6, nζ): true state factors; ``commanded``, ``executed``
        (K, 3, nζ); ``Q`` (K, 3, 3); ``N`` (K, 6, 6); ``constraints`` (n_c, nζ);
        ``columns`` (labels of the error sources, nζ); the mean deviations ``mean_before``, ``mean_after``
        (K, 6), ``mean_dv`` (K, 3), ``mean_constraints`` (n_c,).
    """
    K = plan.n_burns
    nav = [f is not None and (plan.guidance == "closed-loop" or k == 0) for k, f in enumerate(plan.nav_factors)]
    exe = [g is not None for g in plan.gates]
    cols = ["x0"] * 6
    nav_off, exe_off = [], []
    for k, name in enumerate(plan.burn_names):
        nav_off.append(len(cols) if nav[k] else -1)
        if nav[k]:
            cols += [f"nav@{name}"] * 6
    for k, name in enumerate(plan.burn_names):
        exe_off.append(len(cols) if exe[k] else -1)
        if exe[k]:
            cols += [f"exec@{name}"] * 3
    nz = len(cols)
    Mx0 = np.zeros((6, nz))
    Mx0[:, :6] = P0_factor
    Mx = plan.phi0 @ Mx0
    mx = np.zeros(6)
    before = np.empty((K, 6, nz))
    after = np.empty((K, 6, nz))
    cmd = np.empty((K, 3, nz))
    exc = np.empty((K, 3, nz))
    m_before = np.empty((K, 6))
    m_after = np.empty((K, 6))
    m_v = np.zeros((K, 3))
    Q = np.zeros((K, 3, 3))
    N = np.zeros((K, 6, 6))
    open_u = open_m = None
    for k in range(K):
        before[k] = Mx
        m_before[k] = mx
        if plan.nav_covariances[k] is not None:
            N[k] = plan.nav_covariances[k]
        if plan.guidance == "closed-loop" or k == 0:
            Mh = Mx.copy()
            if nav[k]:
                Mh[:, nav_off[k]:nav_off[k] + 6] += plan.nav_factors[k]
            if plan.guidance == "closed-loop":
                u, mu = plan.burn_gain(k) @ Mh, plan.burn_gain(k) @ mx
            else:
                open_u, open_m = plan.open_gain @ Mh, plan.open_gain @ mx
        if plan.guidance == "open-loop":
            sel = plan.col_burn == k
            u, mu = open_u[sel], open_m[sel]
        Mc = np.zeros((3, nz))
        Mc[plan.components(k)] = u
        mc = np.zeros(3)
        mc[plan.components(k)] = mu
        cmd[k] = Mc
        Mv = Mc.copy()
        if exe[k]:
            kappa, Q[k] = plan.gates[k].moments(plan.nominal_dv[k] + mc, Mc @ Mc.T)
            Mv *= kappa
            Mv[:, exe_off[k]:exe_off[k] + 3] = _exec_factor(Q[k])
            m_v[k] = kappa * (plan.nominal_dv[k] + mc) - plan.nominal_dv[k]
        else:
            m_v[k] = mc
        exc[k] = Mv
        Mx = Mx.copy()
        Mx[3:] += Mv
        mx = mx.copy()
        mx[3:] += m_v[k]
        after[k] = Mx
        m_after[k] = mx
        if k + 1 < K:
            Mx = plan.phis[k] @ Mx
            mx = plan.phis[k] @ mx
    Ms = plan.A @ Mx0 + np.einsum("ikj,kjz->iz", plan.E, exc)
    ms = np.einsum("ikj,kj->i", plan.E, m_v)
    return {"initial": Mx0, "before": before, "after": after, "commanded": cmd, "executed": exc, "Q": Q, "N": N,
            "constraints": Ms, "columns": tuple(cols), "mean_before": m_before, "mean_after": m_after,
            "mean_dv": m_v, "mean_constraints": ms}


def linear_covariance(scenario, dispersion=None, *, guidance: str | None = None,
                      max_condition: float = MAX_CONDITION) -> LinCovResult:
    """Linear covariance analysis of a scenario's plan under its dispersion's error models.

    Parameters
    ----------
    scenario : Scenario or path
        A square MM_CW_TGT scenario.
    dispersion : Dispersion, optional
        Initial-state covariance, navigation and execution errors, guidance mode;
        default the scenario's ``[dispersion]`` table.
    guidance : {"closed-loop", "open-loop"}, optional
        Overrides the dispersion's mode.
    max_condition : float
        Largest accepted physical condition number.

    Returns
    -------
    LinCovResult
        Covariances of each burn's Δv (commanded and executed), of the true
        state before and after each burn and on any time grid
        (:meth:`LinCovResult.state_covariance`), the navigation errors, the
        constraints' achieved values; magnitude statistics and the Δv budget on demand.

    Raises
    ------
    ScenarioError
        No dispersion, a scenario that cannot be targeted exactly, or a true-state dispersion whose 3σ
        reaches beyond the linear model's limits (initially or at a burn; see
        :func:`rpoplan.scenario._dispersion.check_reach`).
    NotSquareError, UncontrollableError
        As for :func:`rpoplan.exact.precompute_gains`.
    """
    from .._errors import ScenarioError
    from ..scenario import Scenario, load_scenario
    from ..scenario._dispersion import check_reach, resolve_dispersion

    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    disp = resolve_dispersion(scenario, dispersion)
    check_reach(disp, scenario)
    plan = guided_plan(scenario, disp, guidance=guidance, max_condition=max_condition)
    fac = propagate_factors(plan, np.asarray(disp.factor, dtype=float))
    res = LinCovResult.from_factors(plan, disp, fac)
    # The true state's 3σ must stay where the linear model holds at every burn, as the initial one must:
    # checked at once on the largest 1σ of each axis over the events, then the event is named.
    P = np.concatenate([res.state_before, res.state_after])
    sd = np.sqrt(np.clip(np.diagonal(P, axis1=1, axis2=2), 0.0, None))
    try:
        check_reach(_Cov(np.diag(sd.max(axis=0) ** 2)), scenario)
    except ScenarioError:
        for k, name in enumerate(res.burn_names):
            for when, Pk in (("before", res.state_before[k]), ("after", res.state_after[k])):
                try:
                    check_reach(_Cov(Pk), scenario)
                except ScenarioError as exc:
                    raise ScenarioError(f"{when} {name}, the true state's dispersion: {exc.message}",
                                        field="dispersion") from None
        raise
    return res


class _Cov:
    """A covariance in the shape :func:`rpoplan.scenario._dispersion.check_reach` reads."""

    def __init__(self, P):
        self.covariance = P
