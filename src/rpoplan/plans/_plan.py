"""Plan results: burns, constraint residuals and the trajectory in the scenario's relative-motion model."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._arrays import sorted_unique
from .._lazy import remember_last
from ..assembly import LinearSystem
from ..scenario import ANGLE_KEYS, Scenario, constraint_unit, horizon_end, wrap_angle
from ._check import check_states
from ._info import Deferred, LazyField, PlanInfo, resolve_lazy
from ..dynamics import constraint_states, propagate
from ..dynamics._propagate import constraint_rows, firing

__all__ = ["PlanInfo", "BurnResult", "ConstraintResult", "Trajectory", "Plan", "make_plan", "ACTIVE_SHARE", "active_mask"]


#: A burn fires when its ‖Δv‖ exceeds this share of the largest burn's (on a burn-time grid the
#: idle burns are ~1e-9 of it; the primer check, the tables and the figures all use this one definition).
ACTIVE_SHARE = 1e-5


def sample_times(t0: float, t_end: float, step: float, burn_times) -> np.ndarray:
    """A grid of ``step`` s from ``t0`` to ``t_end`` (both included) with every burn epoch, sorted and unique."""
    n = int(np.ceil((t_end - t0) / step - 1e-9)) if t_end > t0 else 0
    return sorted_unique(np.concatenate([t0 + step * np.arange(n), [t_end], list(burn_times)]))


def active_mask(magnitudes, share: float | None = None) -> np.ndarray:
    """Boolean per burn: ‖Δv_k‖ > share · max_k ‖Δv_k‖ (share defaults to :data:`ACTIVE_SHARE`).

    Parameters
    ----------
    magnitudes : array_like, shape (n,)
        ‖Δv_k‖ of each burn (any one speed unit).
    share : float, optional
        Threshold as a share of the largest magnitude.

    Returns
    -------
    mask : ndarray of bool, shape (n,)
        True for the burns that fire; all False when every magnitude is zero.
    """
    m = np.asarray(magnitudes, dtype=float)
    return m > (ACTIVE_SHARE if share is None else share) * max(float(m.max(initial=0.0)), 1e-300)


def _frozen(cls, **fields):
    """An instance of the frozen dataclass ``cls`` with every field given, without its ``__init__``.

    make_plan builds one Plan, a BurnResult per firing burn and a ConstraintResult per constraint on every
    re-solve of a sweep; the frozen ``__init__`` sets each field through ``object.__setattr__``, a large
    share of a small re-solve's own time.  The object is the same (fields in ``__dict__``, still frozen); the callers
    pass every field, so no default is skipped.
    """
    out = object.__new__(cls)
    out.__dict__.update(fields)
    return out


@dataclass(frozen=True, eq=False)
class BurnResult:
    """One burn of a plan: Δv in the scenario's length unit per second."""

    name: str
    time: float
    dv: np.ndarray
    magnitude: float

    def __repr__(self) -> str:
        v = ", ".join(f"{x:.6g}" for x in self.dv)
        return f"BurnResult({self.name!r}, t={self.time:g} s, dv=[{v}], |dv|={self.magnitude:.6g})"


@dataclass(frozen=True)
class ConstraintResult:
    """A constraint's target, the value the propagated plan achieves, and their difference.

    ``unit`` is the unit of all three (``ft``, ``ft/s``, ``ft/s²``, ``rad`` or ``deg``).
    """

    label: str
    target: float
    achieved: float
    residual: float
    unit: str = ""

    def __repr__(self) -> str:
        return (f"ConstraintResult({self.label!r}, target={self.target:.6g}, achieved={self.achieved:.6g},"
                f" residual={self.residual:.2e} {self.unit})")


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Relative states on a time grid: ``states[k]`` is ``s(times[k])`` (post-burn at burn times)."""

    times: np.ndarray
    states: np.ndarray

    def __repr__(self) -> str:
        t = self.times
        span = f"{t[0]:g}…{t[-1]:g} s" if len(t) else "empty"
        return f"Trajectory({len(t)} samples, {span})"


@dataclass(frozen=True, eq=False, repr=False)
class Plan:
    """A burn plan and its check against every constraint.

    Attributes
    ----------
    scenario : Scenario
    system : LinearSystem
        The MM_CW_TGT system the plan was solved from.
    method : str
        One of :data:`rpoplan.METHODS` (``exact``, ``min-fuel``, ``min-fuel-l1``,
        ``min-energy``), or ``two-body-iterated`` for the plan corrected by
        :mod:`rpoplan.verify`.
    components : ndarray, shape (m,)
        Solved burn components, ordered as ``system.col_labels`` (the unknowns of ``B dv = s_c − A s0``).
    burns : tuple of BurnResult
    constraints : tuple of ConstraintResult
        Achieved values come from propagating the plan through the
        model's transition matrices burn by burn (Dannemiller eq. 1), not from ``A s0 + B dv``,
        so they check the assembly too.  :func:`make_plan` checks the states when it builds the
        plan and forms these result objects when first read (a sweep's re-solves read only
        :attr:`components`).
    objective, solver, status : optional
        Set by the optimisation methods: J(dv) in the scenario's units, the back-end, its status.
    info : PlanInfo
        How the plan was reached and checked (typed; also reads as a mapping).
    constraint_states : ndarray, shape (n_constraints, 6), optional
        The states at the constraint epochs the achieved values were evaluated on (read-only).

    The arrays :attr:`dv` (n_burns, 3), :attr:`times` and :attr:`magnitudes`
    are one row per burn; values without arguments are properties, anything
    that takes arguments or propagates (:meth:`trajectory`,
    :meth:`active_burns`) is a method.
    """

    scenario: Scenario
    system: LinearSystem
    method: str
    components: np.ndarray
    burns: tuple[BurnResult, ...] = LazyField()  # required (__post_init__); may be Deferred (make_plan)
    constraints: tuple[ConstraintResult, ...] = LazyField()
    objective: float | None = None
    solver: str | None = None
    status: str | None = None
    info: PlanInfo = field(default_factory=PlanInfo)
    constraint_states: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self):
        if self.burns is None or self.constraints is None:
            raise TypeError("Plan() needs its burns and constraints")
        if not isinstance(self.info, PlanInfo):
            object.__setattr__(self, "info", PlanInfo.of(self.info))

    def __getstate__(self):  # a Deferred holds a callable: send the values
        return resolve_lazy(self, ("burns", "constraints"))

    # ------------------------------------------------------------------ arrays
    @property
    def dv(self) -> np.ndarray:
        """Δv of every burn, shape (n_burns, 3), x y z in the scenario's length unit per second (read-only)."""
        out = np.array([b.dv for b in self.burns], dtype=float).reshape(-1, 3)
        out.setflags(write=False)
        return out

    @property
    def times(self) -> np.ndarray:
        """Burn epochs, shape (n_burns,), s."""
        return np.array([b.time for b in self.burns], dtype=float)

    @property
    def magnitudes(self) -> np.ndarray:
        """‖Δv_k‖₂ per burn, shape (n_burns,), length unit / s."""
        return np.array([b.magnitude for b in self.burns], dtype=float)

    @property
    def names(self) -> tuple[str, ...]:
        """Burn names, in time order."""
        return tuple(b.name for b in self.burns)

    @property
    def total_dv(self) -> float:
        """Σ ‖Δv_k‖₂ over the burns (length unit / s)."""
        return float(sum(b.magnitude for b in self.burns))

    @property
    def max_residuals(self) -> dict[str, float]:
        """Largest |achieved − target| per unit kind, e.g. ``{"ft": 2e-10, "ft/s": 3e-14, "rad": 0.0}``."""
        out: dict[str, float] = {}
        for c in self.constraints:
            out[c.unit] = max(out.get(c.unit, 0.0), abs(c.residual))
        return out

    @property
    def residuals(self) -> np.ndarray:
        """Residuals of the linear system ``A s0 + B dv − s_c`` per row (each in its row's unit)."""
        return self.system.residual(self.components)

    def active_burns(self, share: float | None = None) -> tuple[BurnResult, ...]:
        """Burns that fire: ‖Δv_k‖ > ``share`` (default :data:`ACTIVE_SHARE`) · max_k ‖Δv_k‖ (:func:`active_mask`).

        Parameters
        ----------
        share : float, optional
            Fraction of the largest burn's magnitude below which a burn counts as not firing.

        Returns
        -------
        burns : tuple of BurnResult
            The firing burns, in the plan's order.
        """
        mask = active_mask([b.magnitude for b in self.burns], share)
        return tuple(b for b, on in zip(self.burns, mask) if on)

    def trajectory(self, n: int = 400, times=None, t_end: float | None = None) -> Trajectory:
        """Propagate the plan on a time grid.

        Parameters
        ----------
        n : int
            Number of evenly spaced samples from t0 to ``t_end`` when ``times`` is not given.
        times : array_like, optional
            Explicit sample times (≥ t0).
        t_end : float, optional
            End of the grid; default the last burn or constraint time.

        Returns
        -------
        Trajectory
            ``times`` (s) and the post-burn states (length unit, length unit/s);
            without explicit ``times``, the grid plus the epoch of every burn with a nonzero Δv.
        """
        sc = self.scenario
        if times is None:
            t_end = horizon_end(sc) if t_end is None else t_end
            times = np.linspace(sc.t0, t_end, max(int(n), 2))
            # Include the epochs of the burns that fire, so the kinks are drawn where they are.
            times = sorted_unique(np.concatenate([times, [b.time for b in self.burns if b.magnitude > 0.0]]))
        times = np.asarray(times, dtype=float)
        states = propagate(sc.model, sc.t0, sc.s0, times, [b.time for b in self.burns], [b.dv for b in self.burns])
        return Trajectory(times=times, states=states)

    # ------------------------------------------------------------------ views
    @property
    def closest_approach(self):
        """The minimum range to the target over the trajectory, overall and per coast arc, proven on the
        continuous trajectory (:func:`rpoplan.plans.closest_approach`; computed once, kept in ``info``)."""
        if self.info.closest_approach is None:
            from ._approach import closest_approach

            self.info.closest_approach = closest_approach(self)
        return self.info.closest_approach

    def __repr__(self) -> str:
        u = self.scenario.length_unit
        solver = f", {self.solver} {self.status}" if self.solver else ""
        return (f"<Plan {self.scenario.name!r}: {self.method}{solver}, {len(self.burns)} burns,"
                f" total Δv {self.total_dv:.6g} {u}/s, {len(self.constraints)} constraints>")

    def summary(self) -> str:
        """The burn and constraint tables as text (what ``rpoplan solve`` prints).

        Returns
        -------
        text : str
            The scenario and method, the burn table (time s, Δv and magnitude length unit/s, the total), the
            solver's facts, then the constraint table (target, achieved, residual, unit) and the path checks.
        """
        from ._text import plan_text

        return plan_text(self)

    def _repr_html_(self) -> str:
        from ._text import plan_html

        return plan_html(self)

    def to_dataframe(self):
        """The burns as a pandas DataFrame (index: burn name; time, dvx, dvy, dvz, magnitude). Needs pandas.

        Returns
        -------
        frame : pandas.DataFrame
            One row per burn indexed by name: ``time`` (s), ``dvx``, ``dvy``, ``dvz`` and ``magnitude`` (length
            unit/s); ``attrs["length_unit"]`` names the unit.
        """
        from ._text import require_pandas

        pd = require_pandas()
        df = pd.DataFrame({"time": self.times, "dvx": self.dv[:, 0], "dvy": self.dv[:, 1], "dvz": self.dv[:, 2],
                           "magnitude": self.magnitudes}, index=pd.Index(self.names, name="burn"))
        df.attrs["length_unit"] = self.scenario.length_unit
        return df

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (the schema of ``rpoplan solve --json``, ``docs/json.md``).

        Returns
        -------
        data : dict
            The scenario's name, units and dynamics, the method, the burns (time s, Δv and magnitude length unit/s,
            UTC when the scenario has an epoch), the total Δv, the constraints with their residuals, the initial
            state, the solver's facts and the closest approach.
        """
        d: dict[str, Any] = {
            "name": self.scenario.name,
            "length_unit": self.scenario.length_unit,
            "dynamics": self.scenario.model.name,
            "method": self.method,
            "burns": [
                {"name": b.name, "time": b.time, "dv": [float(v) for v in b.dv], "magnitude": b.magnitude}
                for b in self.burns
            ],
            "total_dv": self.total_dv,
            "constraints": [
                {"label": c.label, "target": c.target, "achieved": c.achieved, "residual": c.residual,
                 "unit": c.unit}
                for c in self.constraints
            ],
            "max_residual": self.max_residuals,
            "omega": self.scenario.omega,
            "t0": self.scenario.t0,
            "s0": [float(v) for v in self.scenario.s0],
        }
        if self.scenario.epoch is not None:
            from ..orbits._epoch import format_utc

            d["epoch"] = format_utc(self.scenario.epoch)
            for b, row in zip(self.burns, d["burns"]):
                row["utc"] = format_utc(self.scenario.epoch, b.time)
        if self.objective is not None:
            d["objective"] = self.objective
        if self.solver is not None:
            d["solver"] = self.solver
        if self.status is not None:
            d["status"] = self.status
        d.update(self.info.to_json())
        d["closest_approach"] = self.closest_approach.to_dict()
        return d

    def plot(self, path=None, **kwargs):
        """Draw the plan (:func:`rpoplan.plotting.plot_plan`); returns the matplotlib Figure.

        Parameters
        ----------
        path : str or path-like, optional
            File to save the figure to.
        **kwargs
            Passed to :func:`rpoplan.plotting.plot_plan`.

        Returns
        -------
        fig : matplotlib.figure.Figure
            The plan's figure (the ``fig`` passed in ``kwargs`` when given).
        """
        from .. import plotting

        return plotting.plot_plan(self, path, **kwargs)


@remember_last
def _layout(constraints: tuple, length_unit: str) -> tuple[list, list, list, list]:
    """Each constraint's label, target and unit, and the angle rows (a re-solve asks again for its own tuple)."""
    return ([c.label for c in constraints], [c.target for c in constraints],
            [constraint_unit(c.key, length_unit) for c in constraints],
            [i for i, c in enumerate(constraints) if c.key in ANGLE_KEYS])


def _burn_results(burns: tuple, vecs: np.ndarray, zero_burns, fired: np.ndarray) -> tuple:
    """One :class:`BurnResult` per burn (Δv rows of ``vecs``); the shared ``zero_burns`` where none fires."""
    if zero_burns is None:
        mags = np.sqrt(np.einsum("ij,ij->i", vecs, vecs)).tolist()  # one pass, not a norm call per burn
        return tuple(_frozen(BurnResult, name=b.name, time=b.time, dv=vecs[k], magnitude=mags[k])
                     for k, b in enumerate(burns))
    out = list(zero_burns)
    v = vecs[fired]
    mags = np.sqrt(np.einsum("ij,ij->i", v, v)).tolist()
    for i, k in enumerate(fired.tolist()):
        b = burns[k]
        out[k] = _frozen(BurnResult, name=b.name, time=b.time, dv=vecs[k], magnitude=mags[i])
    return tuple(out)


def _constraint_results(sc, states: np.ndarray) -> tuple:
    """One :class:`ConstraintResult` per constraint from the checked states at its epoch."""
    if not sc.constraints:
        return ()
    labels, targets, units, angles = _layout(sc.constraints, sc.length_unit)
    ach = np.einsum("ij,ij->i", constraint_rows(sc.constraints), states).tolist()  # c · s, as Constraint.achieved
    res = [a - t for a, t in zip(ach, targets)]
    for i in angles:
        c = sc.constraints[i]
        ach[i] = float(c.achieved(states[i]))
        res[i] = float(wrap_angle(c.key, ach[i] - c.target))
    return tuple(_frozen(ConstraintResult, label=lab, target=t, achieved=a, residual=r, unit=u)
                 for lab, t, a, r, u in zip(labels, targets, ach, res, units))


def make_plan(system: LinearSystem, dv, method: str, *, zero_burns=None, vectors=None, **extra) -> Plan:
    """Build a :class:`Plan` from solved components, checking every constraint by propagation.

    Parameters
    ----------
    system : LinearSystem
    dv : array_like (m,)
        Solved components (system column order).
    method : str
    zero_burns : sequence of BurnResult, optional
        One zero-Δv result per burn, shared by every burn whose Δv is exactly
        zero (an active-set solution on a grid of thousands of burns creates
        results only for the few that fire).
    vectors : ndarray (n_burns, 3), optional
        ``system.dv_vectors(dv)`` when the caller has formed it (read-only afterwards).
    **extra
        Plan fields: ``objective``, ``solver``, ``status``, ``info``.

    Returns
    -------
    plan : Plan
        Burns with Δv in the scenario's length unit per second, and one
        :class:`ConstraintResult` per constraint evaluated on the states
        propagated through the burns (:func:`rpoplan.dynamics.constraint_states`),
        elevation residuals wrapped into a half-turn (:func:`rpoplan.scenario.wrap_angle`).

    Raises
    ------
    PlanCheckError
        Non-finite components or states, or an elevation constraint at zero
        range (:func:`rpoplan.plans.check_states`).
    """
    sc = system.scenario
    dv = np.asarray(dv, dtype=float).reshape(-1)
    vecs = system.dv_vectors(dv) if vectors is None else vectors
    vecs.setflags(write=False)  # before the burns take their rows as views
    fired = firing(vecs)
    states = constraint_states(sc, vecs, fired) if sc.constraints else np.zeros((0, 6))
    check_states(sc, dv, states)
    dv.setflags(write=False)
    states.setflags(write=False)
    unknown = set(extra) - {"objective", "solver", "status", "info"}
    if unknown:
        raise TypeError(f"make_plan() got unexpected keyword arguments {sorted(unknown)}")
    # The result objects are formed when first read (LazyField): the checks above are the plan's.
    return _frozen(Plan, scenario=sc, system=system, method=method, components=dv,
                   _burns=Deferred(_burn_results, sc.burns, vecs, zero_burns, fired),
                   _constraints=Deferred(_constraint_results, sc, states), objective=extra.get("objective"),
                   solver=extra.get("solver"), status=extra.get("status"), info=PlanInfo.of(extra.get("info")),
                   constraint_states=states)
