"""The result of a linear covariance analysis: covariances, magnitude statistics, the Δv budget.

``LinCovResult.to_dict()`` (``rpoplan covariance --json``) is strict JSON.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._format import json_safe
from ._magnitudes import BUDGET_LEVEL, LEVELS, MagnitudeStats, burn_magnitudes, total_magnitude

__all__ = ["LinCovResult", "BudgetRow"]

_AXES = ("x", "y", "z")

#: A burn whose executed Δv has more than this share of its variance in the execution errors'
#: non-Gaussian part (products of the Gates errors with the commanded Δv's own dispersion,
#: and the fixed-magnitude error's direction) makes the Gaussian magnitude statistics and the
#: fixed-magnitude term of the covariance approximate: LinCov warns and records it.
NONGAUSSIAN_WARN = 0.01




class LinCovWarning(UserWarning):
    """A LinCov figure whose first-order model is strained (recorded in ``LinCovResult.warnings``)."""


@dataclass(frozen=True)
class BudgetRow:
    """One line of the Δv budget: a burn (or the total) at :data:`BUDGET_LEVEL`.

    Attributes
    ----------
    name : str
    nominal, mean, std : float
        std is None for the total.
    budget : float
        The 99.7 % percentile of ‖Δv‖; for the total, the upper end of its guaranteed bracket
        (a budget never understates).
    error : float
        Bound on |budget − exact percentile| (for the total: the bracket's width, the most
        the exact percentile lies below the budget).
    margin : float
        ``budget − nominal``: the dispersion allowance over the nominal plan.
    """

    name: str
    nominal: float
    mean: float
    std: float | None
    budget: float
    error: float
    margin: float


@dataclass(frozen=True, eq=False)
class LinCovResult:
    """Linear covariance analysis of a guided plan (:func:`rpoplan.lincov.linear_covariance`).

    Lengths in ``length_unit``, speeds per second, covariances in their squares.

    Attributes
    ----------
    scenario_name, length_unit, guidance : str
    burn_names : tuple of str
    burn_times : ndarray (K,)
    nominal_dv : ndarray (K, 3)
        The nominal plan's Δv vectors.
    dv_mean : ndarray (K, 3)
        The executed Δv's mean: the nominal, shortened by the pointing error's E[cos|θ|] (and, closed
        loop, the later burns' corrections of that).
    dv_covariance : ndarray (K, 3, 3)
        Executed Δv of each burn.
    commanded_covariance : ndarray (K, 3, 3)
        Commanded Δv (the guidance's output, before the execution errors).
    dv_joint_covariance : ndarray (3K, 3K)
        The stacked executed Δv vectors (burn order, then x, y, z).
    execution_covariance : ndarray (K, 3, 3)
        E[e_k e_kᵀ] of the execution errors.
    navigation_covariance : ndarray (K, 6, 6)
        N_k (zero where navigation is perfect).
    initial_covariance : ndarray (6, 6)
    state_before, state_after : ndarray (K, 6, 6)
        True-state covariance just before and after each burn.
    nominal_before : ndarray (K, 6)
    constraint_labels : tuple of str
    constraint_values : ndarray (n_c,)
        Nominal achieved values ``row · s`` (the targets' right-hand sides).
    constraint_mean : ndarray (n_c,)
        Mean achieved values.
    constraint_covariance : ndarray (n_c, n_c)
        Of the achieved values.
    stages : tuple of Stage
    nongaussian : ndarray (K,)
        Share of each burn's executed Δv variance in the execution errors' non-Gaussian part,
        ``[(σ_p² + 2σ_θ²) tr P_c + σ_f² min(1, tr P_c/|c̄|²)] / tr P_v`` (docs/covariance.md).
    warnings : tuple of str
    """

    scenario_name: str
    length_unit: str
    guidance: str
    burn_names: tuple[str, ...]
    burn_times: np.ndarray
    nominal_dv: np.ndarray
    dv_mean: np.ndarray
    dv_covariance: np.ndarray
    commanded_covariance: np.ndarray
    dv_joint_covariance: np.ndarray
    execution_covariance: np.ndarray
    navigation_covariance: np.ndarray
    initial_covariance: np.ndarray
    state_before: np.ndarray
    state_after: np.ndarray
    nominal_before: np.ndarray
    constraint_labels: tuple[str, ...]
    constraint_values: np.ndarray
    constraint_mean: np.ndarray
    constraint_covariance: np.ndarray
    stages: tuple
    nongaussian: np.ndarray
    warnings: tuple[str, ...] = ()
    plan: Any = field(default=None, repr=False)
    factors: dict = field(default=None, repr=False)

    @classmethod
    def from_factors(cls, plan, dispersion, fac: dict) -> LinCovResult:
        """Assemble the result from :func:`rpoplan.lincov.propagate_factors`'s factors.

        Parameters
        ----------
        plan : GuidedPlan
            The nominal plan and its stage gains.
        dispersion : Dispersion
            The initial-state dispersion and error models.
        fac : dict
            The square-root factors and means that ``propagate_factors`` returns.

        Returns
        -------
        result : LinCovResult
            The Δv, state and constraint means and covariances (length unit, length unit/s), with a
            :class:`LinCovWarning` issued for each burn whose executed Δv is markedly non-Gaussian.
        """
        import warnings as _w

        def cov(M):
            return M @ np.swapaxes(M, -1, -2)

        ex, cm = fac["executed"], fac["commanded"]
        K = plan.n_burns
        joint = ex.reshape(3 * K, -1)
        Pc = cov(cm)
        vbar = plan.nominal_dv
        Pv = cov(ex)
        ng = np.zeros(K)
        for k, g in enumerate(plan.gates):
            if g is None:
                continue
            trc = float(np.trace(Pc[k]))
            n2 = float(vbar[k] @ vbar[k])
            fixed = min(1.0, trc / n2) if n2 > 0 else 1.0
            num = (g.proportional**2 + 2 * g.pointing**2) * trc + g.fixed**2 * fixed
            trv = float(np.trace(Pv[k]))
            ng[k] = num / trv if trv > 0 else 0.0
        notes = []
        for k, name in enumerate(plan.burn_names):
            if ng[k] > NONGAUSSIAN_WARN:
                notes.append(
                    f"{name}: {100 * ng[k]:.3g} % of the executed Δv variance is the execution errors' non-Gaussian"
                    " part (the Gates errors times the commanded Δv's own dispersion): the magnitude statistics"
                    " (Gaussian) and the fixed-magnitude error's covariance (taken along the nominal direction)"
                    " are approximate there; check with a Monte Carlo (compare_linear, rpoplan sweep --compare-linear)")
        for n in notes:
            _w.warn(n, LinCovWarning, stacklevel=3)
        sc = plan.scenario
        out = cls(
            scenario_name=sc.name, length_unit=sc.length_unit, guidance=plan.guidance, burn_names=plan.burn_names,
            burn_times=plan.times, nominal_dv=vbar, dv_mean=vbar + fac["mean_dv"], dv_covariance=Pv,
            commanded_covariance=Pc,
            dv_joint_covariance=joint @ joint.T, execution_covariance=fac["Q"], navigation_covariance=fac["N"],
            initial_covariance=np.asarray(dispersion.covariance, dtype=float), state_before=cov(fac["before"]),
            state_after=cov(fac["after"]), nominal_before=plan.nominal_before,
            constraint_labels=plan.constraint_labels, constraint_values=plan.constraint_values,
            constraint_mean=plan.constraint_values + fac["mean_constraints"],
            constraint_covariance=cov(fac["constraints"]), stages=plan.stages, nongaussian=ng,
            warnings=tuple(notes), plan=plan, factors=fac,
        )
        return out

    # ------------------------------------------------------------------ derived
    @property
    def dv_sigma(self) -> np.ndarray:
        """1σ of each burn's executed Δv components, (K, 3)."""
        return np.sqrt(np.maximum(np.diagonal(self.dv_covariance, axis1=1, axis2=2), 0.0))

    @property
    def constraint_sigma(self) -> np.ndarray:
        """1σ of each constraint's achieved value, (n_c,) (row units: length, length/s, length/s² or, for an
        elevation row, the length ``x sinθ + z cosθ``)."""
        return np.sqrt(np.maximum(np.diag(self.constraint_covariance), 0.0))

    @property
    def arrival_covariance(self) -> np.ndarray:
        """True-state covariance after the last burn, (6, 6)."""
        return self.state_after[-1]

    @property
    def arrival_mean(self) -> np.ndarray:
        """Mean true state after the last burn, (6,)."""
        s = self.nominal_before[-1] + self.factors["mean_after"][-1]
        s = s.copy()
        s[3:] += self.nominal_dv[-1]
        return s

    def magnitudes(self, levels=LEVELS) -> tuple[list[MagnitudeStats], MagnitudeStats]:
        """Per-burn (exact) and total (bracketed) magnitude statistics at ``levels`` (%).

        Parameters
        ----------
        levels : sequence of float
            Percentile levels, %.

        Returns
        -------
        burns : list of MagnitudeStats
        total : MagnitudeStats
        """
        key = tuple(float(v) for v in levels)
        cache = self.__dict__.setdefault("_mag_cache", {})
        if key not in cache:
            burns, dists = [], []
            for k, name in enumerate(self.burn_names):
                st, d = burn_magnitudes(name, self.dv_mean[k], self.dv_covariance[k], key)
                burns.append(st)
                dists.append(d)
            total = total_magnitude(self.dv_mean, self.dv_joint_covariance, burns, key)
            cache[key] = (burns, total, dists)
        burns, total, _ = cache[key]
        return burns, total

    def magnitude_distribution(self, k: int):
        """The :class:`~rpoplan.lincov._quadform.NormDistribution` of burn k's ‖Δv‖ (densities for figures).

        Parameters
        ----------
        k : int
            Burn index, 0-based.

        Returns
        -------
        distribution : NormDistribution
            The distribution of burn k's executed ‖Δv‖ (length unit/s).
        """
        self.magnitudes()
        return self.__dict__["_mag_cache"][tuple(LEVELS)][2][k]

    def budget(self, level: float = BUDGET_LEVEL) -> list[BudgetRow]:
        """The Δv budget at ``level`` (%), one row per burn and the total, as mission designers quote it.

        Parameters
        ----------
        level : float
            Percentile level, %.

        Returns
        -------
        rows : list of BudgetRow
            The total's budget is its bracket's midpoint, with half the bracket as error;
            the per-burn budgets do not add up to it (a sum of percentiles is not a percentile).
        """
        levels = tuple(sorted(set(LEVELS) | {float(level)}))
        burns, total = self.magnitudes(levels)
        j = levels.index(float(level))
        rows = [BudgetRow(b.name, b.nominal, b.mean, b.std, b.quantiles[j], b.errors[j], b.quantiles[j] - b.nominal)
                for b in burns]
        rows.append(BudgetRow("total", total.nominal, total.mean, None, total.upper[j], total.upper[j] - total.lower[j],
                              total.upper[j] - total.nominal))
        return rows

    def state_covariance(self, times) -> np.ndarray:
        """True-state covariance at each epoch of ``times`` (s, ≥ t₀), (n, 6, 6).

        At a burn's epoch the post-burn state is meant; between burns ``Φ(t, t_k) P(t_k⁺) Φᵀ``.

        Parameters
        ----------
        times : array_like, shape (n,)
            Epochs, s, at or after t₀.

        Returns
        -------
        covariance : ndarray, shape (n, 6, 6)
            The LVLH true-state covariance at each epoch (length unit², length unit²/s, (length unit/s)²).
        """
        M = self._state_factor(times)
        return M @ np.swapaxes(M, -1, -2)

    def nominal_state(self, times) -> np.ndarray:
        """The nominal trajectory at each epoch of ``times``, (n, 6) (post-burn at a burn's epoch).

        Parameters
        ----------
        times : array_like, shape (n,)
            Epochs, s.

        Returns
        -------
        states : ndarray, shape (n, 6)
            The nominal LVLH state at each epoch (length unit, length unit/s).
        """
        plan = self.plan
        t = np.atleast_1d(np.asarray(times, dtype=float))
        k = np.searchsorted(plan.times, t, side="right") - 1
        after = plan.nominal_before.copy()
        after[:, 3:] += plan.nominal_dv
        start = np.where(k[:, None] >= 0, after[np.maximum(k, 0)], plan.scenario.s0)
        t_from = np.where(k >= 0, plan.times[np.maximum(k, 0)], plan.t0)
        phi = plan.scenario.model.stm(t, t_from)
        return np.einsum("nij,nj->ni", phi, start)

    def _state_factor(self, times) -> np.ndarray:
        plan, fac = self.plan, self.factors
        t = np.atleast_1d(np.asarray(times, dtype=float))
        if np.any(t < plan.t0):
            from .._errors import ScenarioError

            raise ScenarioError(f"times must be ≥ t0 = {plan.t0} s", field="times")
        k = np.searchsorted(plan.times, t, side="right") - 1
        start = np.where(k[:, None, None] >= 0, fac["after"][np.maximum(k, 0)], fac["initial"][None])
        t_from = np.where(k >= 0, plan.times[np.maximum(k, 0)], plan.t0)
        phi = plan.scenario.model.stm(t, t_from)
        return phi @ start

    # ------------------------------------------------------------------ output
    def to_dict(self, levels=LEVELS, grid=None) -> dict[str, Any]:
        """JSON-ready summary (the schema of ``rpoplan covariance --json``); strict JSON.

        Parameters
        ----------
        levels : sequence of float
            Percentile levels, %.
        grid : array_like, optional
            Epochs (s) at which to add the true-state covariance.

        Returns
        -------
        data : dict
            The scenario's name, unit and guidance, per burn its nominal Δv, mean, covariances and magnitude
            statistics, the total, the budget, the constraints' statistics, the initial and arrival covariances, the
            stages, the warnings and the ``grid`` when asked; arrays as nested lists, non-finite values as null.
        """
        burns, total = self.magnitudes(tuple(sorted(set(levels) | {BUDGET_LEVEL})))
        doc = {
            "name": self.scenario_name,
            "length_unit": self.length_unit,
            "guidance": self.guidance,
            "burns": [],
            "total": total.to_dict(),
            "budget": [r.__dict__ for r in self.budget()],
            "budget_level": BUDGET_LEVEL,
            "constraints": [
                {"label": lab, "nominal": float(v), "mean": float(m), "sigma": float(s)}
                for lab, v, m, s in zip(self.constraint_labels, self.constraint_values, self.constraint_mean,
                                        self.constraint_sigma)
            ],
            "constraint_covariance": self.constraint_covariance,
            "initial_covariance": self.initial_covariance,
            "arrival_covariance": self.arrival_covariance,
            "arrival_mean": self.arrival_mean,
            "stages": [s.to_dict() for s in self.stages],
            "warnings": list(self.warnings),
        }
        for k, name in enumerate(self.burn_names):
            doc["burns"].append({
                "name": name,
                "time": float(self.burn_times[k]),
                "nominal_dv": self.nominal_dv[k],
                "dv_mean": self.dv_mean[k],
                "dv_covariance": self.dv_covariance[k],
                "dv_sigma": self.dv_sigma[k],
                "commanded_covariance": self.commanded_covariance[k],
                "execution_covariance": self.execution_covariance[k],
                "navigation_covariance": self.navigation_covariance[k],
                "state_before_covariance": self.state_before[k],
                "state_after_covariance": self.state_after[k],
                "nongaussian": float(self.nongaussian[k]),
                "magnitude": burns[k].to_dict(),
            })
        if grid is not None:
            g = np.atleast_1d(np.asarray(grid, dtype=float))
            doc["grid"] = {"times": g, "nominal": self.nominal_state(g), "covariance": self.state_covariance(g)}
        return json_safe(doc)
