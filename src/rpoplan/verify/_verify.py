"""Verification of a linear plan (CW or Yamanaka–Ankersen) in the two-body truth model."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._errors import ScenarioError
from ..exact import solve_exact
from ..plans import BurnResult, Plan, horizon_end
from ..scenario import ACCEL_KEYS, ANGLE_KEYS, Scenario, constraint_unit, load_scenario, wrap_angle
from .._units import LENGTH_UNITS
from ..dynamics import propagate
from ._frames import inertial_to_lvc, relative_acceleration
from ._truth import TruthModel

__all__ = ["ACCELERATIONS", "Miss", "VerificationResult", "verify", "constraint_units", "row_tolerances"]


#: The unit of a constraint quantity (the scenario layer's definition, under the name this module exported).
constraint_units = constraint_unit


def row_tolerances(scenario: Scenario, tol: float) -> np.ndarray:
    """Tolerance of each constraint row's residual ``c·s − value`` (the rows of B).

    Positions and velocities: ``tol`` (length unit, length unit/s).
    Accelerations: ``tol · ω`` (length unit/s²) — an acceleration error a
    acting for 1/ω changes the velocity by a/ω.
    Elevation rows: the functional sin θ·x + cos θ·z (scaled as in
    :func:`rpoplan.scenario.elevation_row`) is a length, so ``tol``.

    Parameters
    ----------
    scenario : Scenario
    tol : float
        Tolerance on position rows, in the scenario's length unit.

    Returns
    -------
    tols : ndarray, shape (n,)
        One per constraint, in its row's unit (length unit, length unit/s or
        length unit/s²).
    """
    w = scenario.omega
    return np.array([tol * w if c.key in ACCEL_KEYS else tol for c in scenario.constraints], dtype=float)


@dataclass(frozen=True)
class Miss:
    """A constraint evaluated on the truth-model state.

    Attributes
    ----------
    label, key : str
    time : float
        s (post-burn state at a burn's time).
    target : float
        Asked-for value.
    achieved : float
        Value on the truth state (for elevation: :meth:`Constraint.achieved`).
    miss : float
        ``achieved − target`` (angles wrapped into a half-turn about 0).
    unit : str
        Unit of ``target``, ``achieved`` and ``miss``.
    """

    label: str
    key: str
    time: float
    target: float
    achieved: float
    miss: float
    unit: str


@dataclass(eq=False)
class VerificationResult:
    """A plan propagated in the truth model.

    Attributes
    ----------
    plan : Plan
        The verified plan (its burns are LVC/impulse-frame components).
    truth : TruthModel
    misses : tuple of Miss
        Every constraint's miss, in the scenario's units.
    residuals : ndarray, shape (n,)
        ``c_i · s_truth(t_i) − value_i``: the rows of the MM_CW_TGT system
        evaluated on the truth states (elevation rows as the linear functional,
        a length), the quantity the iteration drives to zero.
    final_time : float
        Last burn or constraint time, s.
    final_state : ndarray, shape (6,)
        Truth state at ``final_time`` (post-burn), scenario units.
    final_state_cw : ndarray, shape (6,)
        The designed state at ``final_time``: the CW prediction of the plan
        (for :attr:`IterationResult.corrected`, of the original CW plan).
    """

    plan: Plan
    truth: TruthModel
    misses: tuple[Miss, ...]
    residuals: np.ndarray
    final_time: float
    final_state: np.ndarray
    final_state_cw: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        u = self.length_unit
        return (f"<VerificationResult {self.scenario.name!r}: {self.truth.frame} frame, {len(self.misses)} constraints,"
                f" terminal position error {float(np.linalg.norm(self.terminal_error[:3])):.4g} {u}>")

    @property
    def scenario(self) -> Scenario:
        return self.plan.scenario

    @property
    def length_unit(self) -> str:
        return self.plan.scenario.length_unit

    @property
    def burns(self) -> tuple[BurnResult, ...]:
        return self.plan.burns

    @property
    def total_dv(self) -> float:
        """Σ ‖Δv_k‖ (length unit/s)."""
        return self.plan.total_dv

    @property
    def terminal_error(self) -> np.ndarray:
        """Truth state minus designed (CW) state at ``final_time`` (scenario units)."""
        return self.final_state - self.final_state_cw

    def trajectory(self, n: int = 400):
        """The plan flown in the truth model on ``n`` evenly spaced times (plus the burn epochs).

        Returns a :class:`rpoplan.Trajectory` in the scenario's length unit and
        the verification's frame, comparable with ``plan.trajectory()``.

        Parameters
        ----------
        n : int
            Evenly spaced epochs from t0 to the final time (at least 2).

        Returns
        -------
        trajectory : Trajectory
            Epochs (s) and the LVLH states in the scenario's length unit and length unit/s.
        """
        from ..plans import Trajectory

        sc = self.scenario
        k = LENGTH_UNITS[sc.length_unit]
        times = np.unique(np.concatenate([np.linspace(sc.t0, self.final_time, max(int(n), 2)),
                                          [b.time for b in self.plan.burns]]))
        tr = self.truth.propagate(sc.t0, truth_start(sc, self.truth), times, [b.time for b in self.plan.burns],
                                  np.array([b.dv for b in self.plan.burns]).reshape(-1, 3) * k)
        return Trajectory(times=tr.times, states=tr.states / k)

    def max_scaled_residual(self, tol: float = 1e-3) -> float:
        """max |residual_i| / tolerance_i (see :func:`row_tolerances`).

        Parameters
        ----------
        tol : float
            Tolerance of the position rows, in the scenario's length unit (velocity rows: length unit/s;
            acceleration rows: tol · ω).

        Returns
        -------
        ratio : float
            The largest residual over its row's tolerance, dimensionless (0 without rows; ≤ 1 passes).
        """
        if not self.residuals.size:
            return 0.0
        return float(np.max(np.abs(self.residuals) / row_tolerances(self.scenario, tol)))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: burns, misses (with units) and the terminal error.

        Returns
        -------
        data : dict
            ``length_unit``, ``dynamics``, ``frame``, ``truth`` (the perturbation terms), the ``burns`` (time s,
            Δv length unit/s), ``total_dv``, the ``misses`` of the constraints with their units, ``final_time``,
            ``final_state``, ``terminal_error``, and the UTC times when the scenario has an epoch.
        """
        u = self.length_unit
        d = {
            "length_unit": u,
            "dynamics": self.scenario.model.name,
            "frame": self.truth.frame,
            "truth": list(self.truth.perturbations.terms),
            "burns": [
                {"name": b.name, "time": b.time, "dv": [float(v) for v in b.dv], "magnitude": b.magnitude}
                for b in self.burns
            ],
            "total_dv": self.total_dv,
            "misses": [
                {"label": m.label, "time": m.time, "target": m.target, "achieved": m.achieved, "miss": m.miss,
                 "unit": m.unit}
                for m in self.misses
            ],
            "final_time": self.final_time,
            "final_state": [float(v) for v in self.final_state],
            "terminal_error": [float(v) for v in self.terminal_error],
        }
        ep = self.scenario.epoch
        if ep is not None:  # seconds from the scenario's epoch, also as UTC
            from ..orbits._epoch import format_utc

            d["epoch"] = format_utc(ep)
            for row in d["burns"] + d["misses"]:
                row["utc"] = format_utc(ep, row["time"])
            d["final_utc"] = format_utc(ep, self.final_time)
        return d


def _as_plan(obj) -> Plan:
    if isinstance(obj, Plan):
        return obj
    if isinstance(obj, Scenario):
        return solve_exact(obj)
    if isinstance(obj, (str, bytes)) or hasattr(obj, "__fspath__"):
        return solve_exact(load_scenario(obj))
    raise ScenarioError(
        f"expected a Plan, a Scenario or a scenario file path, got {type(obj).__name__}", field="plan"
    )


def _truth_for(scenario: Scenario, truth: TruthModel | None, frame: str) -> TruthModel:
    if truth is None:
        return TruthModel.from_scenario(scenario, frame=frame)
    if not isinstance(truth, TruthModel):
        raise ScenarioError(f"truth must be a TruthModel, got {type(truth).__name__}", field="truth")
    if not math.isclose(truth.orbit.omega, scenario.omega, rel_tol=1e-9):
        raise ScenarioError(
            f"the truth model's mean motion {truth.orbit.omega:.9g} rad/s differs from the scenario's"
            f" {scenario.omega:.9g} rad/s; build it with TruthModel.from_scenario(scenario)",
            field="truth",
        )
    if abs(truth.eccentricity - scenario.target.eccentricity) > 1e-12:
        raise ScenarioError(
            f"the truth model's target eccentricity {truth.eccentricity:.9g} differs from the scenario's"
            f" {scenario.target.eccentricity:.9g}; build it with TruthModel.from_scenario(scenario)",
            field="truth",
        )
    return truth


def truth_start(scenario: Scenario, truth: TruthModel) -> np.ndarray:
    """The truth model's initial LVLH state, m and m/s, in its frame.

    A scenario built from absolute orbits starts from the chaser's inertial state itself (rotated into the
    truth model's axes, ``Orbits.plane_axes``), not from its LVLH state: the same to rounding in the scenario's
    ``relative_frame``, and the exact state in the other.
    """
    o = scenario.orbits
    if o is None or o.chaser is None:
        return np.asarray(scenario.s0) * LENGTH_UNITS[scenario.length_unit]
    Q = o.plane_axes
    X = np.concatenate([Q.T @ o.chaser[:3], Q.T @ o.chaser[3:]])
    return inertial_to_lvc(truth.orbit, scenario.t0, X, truth.frame)


def _evaluate(scenario: Scenario, truth: TruthModel, dv_vectors: np.ndarray):
    """Truth states (scenario units) at the constraint times and at the final time."""
    k = LENGTH_UNITS[scenario.length_unit]  # metres per unit; speeds scale the same
    tc = [c.time for c in scenario.constraints]
    t_final = horizon_end(scenario)
    traj = truth.propagate(
        scenario.t0, truth_start(scenario, truth), tc + [t_final], [b.time for b in scenario.burns],
        np.asarray(dv_vectors) * k,
    )
    states = traj.states / k
    return states[:-1], states[-1], t_final, traj


#: Accepted values of ``acceleration``.
ACCELERATIONS = ("cw", "truth")


def _check_acceleration(acceleration: str) -> str:
    if acceleration not in ACCELERATIONS:
        raise ScenarioError(
            f"unknown acceleration {acceleration!r}; use 'cw' (the PVA rows of Dannemiller eq. 10 applied to the"
            " truth state) or 'truth' (the truth model's acceleration of that state)",
            field="acceleration",
        )
    return acceleration


def _values(scenario: Scenario, truth: TruthModel, states: np.ndarray, acceleration: str, traj=None) -> np.ndarray:
    """Row values c_i · s_i, with acceleration rows replaced by the truth model's acceleration if asked (with
    perturbations: :meth:`TruthModel.acceleration`, from the trajectory ``traj`` whose first rows are ``states``)."""
    vals = np.array([c.row @ s for c, s in zip(scenario.constraints, states)], dtype=float)
    if acceleration == "truth":
        k = LENGTH_UNITS[scenario.length_unit]
        for i, c in enumerate(scenario.constraints):
            if c.key in ACCEL_KEYS:
                if truth.perturbed:
                    a = truth.acceleration(c.time, traj.target[i], traj.relative[i]) / k
                else:
                    a = relative_acceleration(truth.orbit, states[i] * k, truth.frame, t=c.time) / k
                vals[i] = a[ACCEL_KEYS.index(c.key)]
    return vals


def _residuals(scenario: Scenario, truth: TruthModel, states: np.ndarray, acceleration: str,
               traj=None) -> np.ndarray:
    vals = _values(scenario, truth, states, acceleration, traj)
    return vals - np.array([c.value for c in scenario.constraints], dtype=float)


def verify(
    plan, *, frame: str = "curvilinear", truth: TruthModel | None = None, acceleration: str = "cw"
) -> VerificationResult:
    """Propagate a CW plan in the two-body truth model and measure every constraint's miss.

    The plan's burn components are applied at their times along the impulse
    axes of ``frame`` (see :mod:`rpoplan.verify._frames`).  Each constraint is
    evaluated on the truth relative state at its time (post-burn at a burn's
    time): position, velocity and acceleration constraints as their linear
    functional ``c · s`` (acceleration rows are the PVA rows of Dannemiller
    eq. 10 applied to the truth state), elevation by tan θ = −z/x (eq. 12).

    Parameters
    ----------
    plan : Plan or Scenario or path
        A scenario is solved with :func:`rpoplan.solve_exact` first.
    frame : {"curvilinear", "rectilinear"}
        Relative frame of the plan (Dannemiller's LVC is curvilinear).
    truth : TruthModel, optional
        Custom integrator settings; default ``TruthModel.from_scenario``.
    acceleration : {"cw", "truth"}
        How acceleration constraints are evaluated: ``cw`` — the constraint's
        PVA row applied to the truth state (the linear functional the plan was
        solved for); ``truth`` — the truth model's acceleration of the truth state
        (two-body: :func:`rpoplan.verify.relative_acceleration`; with perturbations
        :meth:`TruthModel.acceleration`), e.g. true co-ellipticity for ``zddot = 0``.

    Returns
    -------
    VerificationResult
    """
    plan = _as_plan(plan)
    sc = plan.scenario
    truth = _truth_for(sc, truth, frame)
    vecs = np.array([b.dv for b in plan.burns]).reshape(-1, 3)
    _check_acceleration(acceleration)
    states, s_final, t_final, traj = _evaluate(sc, truth, vecs)
    vals = _values(sc, truth, states, acceleration, traj)
    misses = []
    for c, s, v in zip(sc.constraints, states, vals):
        ach = float(c.achieved(s)) if c.key in ANGLE_KEYS else float(v)
        misses.append(
            Miss(label=c.label, key=c.key, time=c.time, target=c.target, achieved=ach,
                 miss=float(wrap_angle(c.key, ach - c.target)), unit=constraint_units(c.key, sc.length_unit))
        )
    s_cw = propagate(sc.model, sc.t0, sc.s0, [t_final], [b.time for b in sc.burns], list(vecs))[0]
    return VerificationResult(
        plan=plan, truth=truth, misses=tuple(misses), residuals=_residuals(sc, truth, states, acceleration, traj),
        final_time=t_final, final_state=s_final, final_state_cw=s_cw, info={"n_rhs": traj.n_rhs, "acceleration": acceleration},
    )
