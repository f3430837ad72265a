"""Iterative targeting in the truth model, with the MM_CW_TGT system as corrector.

Dannemiller (2011, Conclusion) expects MM_CW_TGT "to be useful as a part of
iterative methods … initial guesses … corrections between iterations"; this is
that method.  With ``dv`` the burn components (the columns of B) and
``r(dv)`` the constraint rows evaluated on the truth trajectory
(:attr:`VerificationResult.residuals`)::

    dv₀ = B⁻¹ (s_c − A s0)                        (the CW plan, eq. 8)
    dv_{k+1} = dv_k − J⁺ r(dv_k)                   until |r_i| ≤ tol_i for all i

with J = B (the CW Jacobian, fixed: a chord/quasi-Newton iteration whose rate
is the CW model's relative error) or J = ∂r/∂dv by central differences of the
truth model at every iterate (Newton).  J⁺ is a solve for square J and the
minimum-norm least-squares correction otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..assembly import MAX_CONDITION, physical_condition
from .._errors import ConvergenceError, ScenarioError
from .._validate import finite_positive, whole
from ..plans import Plan, make_plan
from .._units import LENGTH_UNITS
from ._truth import TruthModel
from ._verify import (
    VerificationResult,
    _as_plan,
    _check_acceleration,
    _evaluate,
    _residuals,
    _truth_for,
    row_tolerances,
    verify,
)

__all__ = ["IterationResult", "iterate", "JACOBIANS", "DEFAULT_TOL_M"]

#: Accepted values of ``jacobian``.
JACOBIANS = ("cw", "fd")

#: Default tolerance of the iteration: 1 mm on positions and elevation rows, 1 mm/s on velocities
#: (converted to the scenario's length unit; accelerations get tol·ω, see row_tolerances).
DEFAULT_TOL_M = 1e-3


@dataclass(eq=False)
class IterationResult:
    """Outcome of :func:`iterate`.

    Attributes
    ----------
    cw : VerificationResult
        The CW plan in the truth model (iteration 0).
    corrected : VerificationResult
        The corrected plan in the truth model.
    corrected_plan : Plan
        The corrected burns (method ``"two-body-iterated"``); its
        ``constraints`` are the CW-model check of those burns, which no longer
        vanish — the truth-model misses are in ``corrected.misses``.
    iterations : int
        Corrections applied.
    residual_history : list of ndarray
        Constraint-row residuals (row units) before each correction and at the
        end; ``residual_history[0]`` is the CW plan's.
    scaled_history : list of float
        max_i |r_i| / tol_i per entry of ``residual_history``.
    tol : float
    jacobian : str
    """

    cw: VerificationResult
    corrected: VerificationResult
    corrected_plan: Plan
    iterations: int
    residual_history: list[np.ndarray]
    scaled_history: list[float]
    tol: float
    jacobian: str
    info: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        u = self.cw.length_unit
        miss = float(np.linalg.norm(self.corrected.final_state[:3] - self.cw.final_state_cw[:3]))
        return (f"<IterationResult {self.cw.scenario.name!r}: {self.iterations} corrections ({self.jacobian} Jacobian),"
                f" {'converged' if self.converged else 'NOT converged'}, max |r|/tol {self.scaled_history[-1]:.3g},"
                f" terminal position error {float(np.linalg.norm(self.cw.terminal_error[:3])):.4g} {u} (CW plan),"
                f" {miss:.4g} {u} (corrected)>")

    @property
    def converged(self) -> bool:
        return self.scaled_history[-1] <= 1.0

    def to_dict(self) -> dict[str, Any]:
        """The schema of ``rpoplan verify --iterate --json``.

        Returns
        -------
        data : dict
            ``length_unit``, ``frame``, the CW plan's verification ``cw``, ``iterations``, ``tolerance``,
            ``jacobian``, the ``residual_labels`` with the ``residual_history`` (row units) and
            ``scaled_residual_history``, and the ``corrected`` plan's verification.
        """
        cw = self.cw.to_dict()
        cor = self.corrected.to_dict()
        return {
            "length_unit": cw["length_unit"],
            "frame": cw["frame"],
            "cw": cw,
            "iterations": self.iterations,
            "tolerance": self.tol,
            "jacobian": self.jacobian,
            "residual_labels": list(self.cw.plan.system.row_labels),
            "residual_history": [[float(v) for v in r] for r in self.residual_history],
            "scaled_residual_history": [float(v) for v in self.scaled_history],
            "corrected": cor,
        }


def _check_options(tol, max_iter, jacobian):
    x = finite_positive(tol)
    if x is None:
        raise ScenarioError(f"tol must be a finite number > 0 (length unit, per second), got {tol!r}", field="tol")
    n = whole(max_iter)
    if n is None or n < 1:
        raise ScenarioError(f"max_iter must be an integer ≥ 1, got {max_iter!r}", field="max_iter")
    if jacobian not in JACOBIANS:
        raise ScenarioError(
            f"unknown jacobian {jacobian!r}; use 'cw' (the MM_CW_TGT B matrix) or 'fd' (finite differences"
            " of the truth model)",
            field="jacobian",
        )
    return x, n


def iterate(
    plan,
    *,
    tol: float | None = None,
    max_iter: int = 20,
    jacobian: str = "cw",
    frame: str = "curvilinear",
    truth: TruthModel | None = None,
    fd_step: float | None = None,
    patience: int = 3,
    acceleration: str = "cw",
) -> IterationResult:
    """Correct a CW plan until it meets every constraint in the truth model.

    Parameters
    ----------
    plan : Plan or Scenario or path
        The starting plan (a scenario is solved with :func:`solve_exact`).
    tol : float, optional
        Tolerance in the scenario's length unit: ``tol`` on positions and
        elevation rows, ``tol`` per second on velocities, ``tol·ω`` on
        accelerations (:func:`rpoplan.verify.row_tolerances`).  Default: 1 mm
        and 1 mm/s (:data:`DEFAULT_TOL_M`) in the scenario's unit.
    max_iter : int
        Largest number of corrections (default 20).
    jacobian : {"cw", "fd"}
        ``cw``: the assembled B (fixed); ``fd``: central differences of the
        truth model, recomputed at every iterate (2 m propagations each).
    frame : {"curvilinear", "rectilinear"}
    truth : TruthModel, optional
    fd_step : float, optional
        Finite-difference step, length unit/s (default 1e-3 m/s in the unit).
    patience : int
        Divergence: the scaled residual norm grew on this many consecutive
        iterations (default 3).
    acceleration : {"cw", "truth"}
        Acceleration rows as the PVA functional of the truth state (default)
        or as its two-body acceleration (see :func:`verify`).

    Returns
    -------
    IterationResult

    Raises
    ------
    ConvergenceError
        Non-finite residuals, a residual that keeps growing, a trajectory that
        enters the body, or ``max_iter`` corrections without convergence.
        ``history`` holds the scaled residual norms so far.
    """
    plan = _as_plan(plan)
    sc = plan.scenario
    if tol is None:
        tol = DEFAULT_TOL_M / LENGTH_UNITS[sc.length_unit]
    tol, max_iter = _check_options(tol, max_iter, jacobian)
    _check_acceleration(acceleration)
    system = plan.system
    truth = _truth_for(sc, truth, frame)
    if not sc.constraints:
        raise ScenarioError("the scenario has no constraints to iterate on", field="constraint")
    tols = row_tolerances(sc, tol)
    h = (1e-3 / LENGTH_UNITS[sc.length_unit]) if fd_step is None else finite_positive(fd_step)
    if h is None:
        raise ScenarioError(f"fd_step must be a finite number > 0, got {fd_step!r}", field="fd_step")

    def residual(dv: np.ndarray) -> np.ndarray:
        states, _, _, traj = _evaluate(sc, truth, system.dv_vectors(dv))
        return _residuals(sc, truth, states, acceleration, traj)

    cw_result = verify(plan, truth=truth, acceleration=acceleration)
    dv = np.array(plan.components, dtype=float)
    r = cw_result.residuals
    history = [r.copy()]
    scaled = [float(np.max(np.abs(r) / tols))]
    grew = 0
    n_prop = 1
    B = np.asarray(system.B, dtype=float)
    it = 0
    # Every propagation integrates the same span: the corrections' work is bounded up front.
    from ._truth import MAX_TRUTH_REVOLUTIONS

    span = truth.cost(max([c.time for c in sc.constraints] + [b.time for b in sc.burns]) - sc.t0, len(sc.burns) + 1)
    per_step = 1 + (2 * dv.size if jacobian == "fd" else 0)
    while scaled[-1] > 1.0:
        if (n_prop + per_step + 1) * span > MAX_TRUTH_REVOLUTIONS:
            raise ConvergenceError(
                f"iterative targeting stopped after {it} corrections ({n_prop} two-body propagations costing"
                f" {span:.3g} revolutions of integration each): one more ({per_step} propagations with"
                f" jacobian='{jacobian}') would take more than {MAX_TRUTH_REVOLUTIONS}; max residual/tolerance"
                f" {scaled[-1]:.3g}" + ("; try jacobian='cw' (one propagation per correction)" if jacobian == "fd"
                                        else "; raise tol or verify a shorter plan"),
                history=scaled)
        if it >= max_iter:
            raise ConvergenceError(
                f"iterative targeting did not meet the constraints within max_iter = {max_iter} corrections"
                f" (max residual/tolerance {scaled[-1]:.3g}); raise max_iter or tol, or try jacobian='fd'",
                history=scaled,
            )
        if jacobian == "fd":
            J = np.empty((r.size, dv.size))
            for j in range(dv.size):
                e = np.zeros(dv.size)
                e[j] = h
                J[:, j] = (_safe(residual, dv + e, scaled) - _safe(residual, dv - e, scaled)) / (2.0 * h)
            n_prop += 2 * dv.size
            kappa = physical_condition(system, B=J)
            if kappa > MAX_CONDITION:
                raise ConvergenceError(
                    f"the truth model's Jacobian is singular at iteration {it} (physical condition number"
                    f" {kappa:.3g}, limit {MAX_CONDITION:.0e}): the burns cannot correct every constraint there;"
                    " try jacobian='cw'", history=scaled)
        else:
            J = B
        if J.shape[0] == J.shape[1]:
            step = np.linalg.solve(J, r)
        else:
            step = np.linalg.lstsq(J, r, rcond=None)[0]
        dv = dv - step
        it += 1
        r = _safe(residual, dv, scaled)
        n_prop += 1
        history.append(r.copy())
        s = float(np.max(np.abs(r) / tols)) if np.all(np.isfinite(r)) else math.inf
        scaled.append(s)
        if not math.isfinite(s):
            raise ConvergenceError(
                f"iterative targeting diverged: non-finite residuals after {it} corrections", history=scaled
            )
        grew = grew + 1 if s > scaled[-2] else 0
        if grew >= patience or s > 1e6 * max(scaled[0], 1.0):
            raise ConvergenceError(
                f"iterative targeting diverged: the max residual/tolerance grew from {scaled[0]:.3g} to {s:.3g}"
                f" over {it} corrections ({'; '.join(f'{v:.3g}' for v in scaled)}); the CW plan is too far from"
                " a two-body solution — try jacobian='fd', shorter transfers or smaller separations",
                history=scaled,
            )
    corrected_plan = make_plan(system, dv, "two-body-iterated", info={"iterations": it, "jacobian": jacobian})
    corrected = verify(corrected_plan, truth=truth, acceleration=acceleration)
    # The state the design aims for is the CW plan's prediction, not the corrected burns' CW image.
    corrected.final_state_cw = cw_result.final_state_cw.copy()
    return IterationResult(
        cw=cw_result, corrected=corrected, corrected_plan=corrected_plan, iterations=it,
        residual_history=history, scaled_history=scaled, tol=float(tol), jacobian=jacobian,
        info={"propagations": n_prop + 1},
    )


def _safe(residual, dv, scaled):
    """``residual(dv)``, turning a trajectory into the body into a ConvergenceError with the history."""
    try:
        return residual(dv)
    except ScenarioError as exc:
        raise ConvergenceError(f"iterative targeting diverged: {exc.message}", history=scaled) from exc
