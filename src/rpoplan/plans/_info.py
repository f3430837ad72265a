"""What a method records about how it reached a plan: a typed object that also reads as a mapping.

Every field has one meaning and one unit; a field a method does not set is
``None`` and absent from the mapping view (``"primer" in plan.info`` is False
on an exact plan).  Keys no method declares (e.g. a verification's iteration
count) go to :attr:`PlanInfo.extra`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import MutableMapping
from dataclasses import dataclass, field
from typing import Any, Iterator

__all__ = ["PlanInfo", "Deferred", "LazyField", "resolve_lazy"]


class Deferred:
    """A report computed on first read: ``Deferred(fn, *args)`` in a lazy field evaluates ``fn(*args)`` once.

    For what a plan reports but no check needs (the e/i vectors of its coast arcs): a sweep or a covariance
    analysis that never reads it does not pay for it.
    """

    __slots__ = ("fn", "args")

    def __init__(self, fn, *args):
        self.fn, self.args = fn, args


class LazyField:
    """A dataclass field whose value may be :class:`Deferred` (resolved on first read; default None).

    The value lives under ``"_" + name`` in the instance's ``__dict__``.
    """

    def __set_name__(self, owner, name):
        self.key = "_" + name

    def __get__(self, obj, owner=None):
        if obj is None:
            return None  # the dataclass default
        v = obj.__dict__.get(self.key)
        if isinstance(v, Deferred):
            v = obj.__dict__[self.key] = v.fn(*v.args)
        return v

    def __set__(self, obj, value):
        obj.__dict__[self.key] = value


def resolve_lazy(obj, names) -> dict:
    """Evaluate every :class:`Deferred` of the lazy fields ``names`` of ``obj``; return ``obj.__dict__``.

    For ``__getstate__``: a pickle carries values, not the callables that would make them.

    Parameters
    ----------
    obj : object
        An instance with :class:`LazyField` attributes.
    names : iterable of str
        Their names.

    Returns
    -------
    state : dict
        The instance's ``__dict__``, every lazy value resolved.
    """
    for f in names:
        getattr(obj, f)
    return obj.__dict__


@dataclass(eq=False, repr=False)
class PlanInfo(MutableMapping):
    """How a plan was reached and how it was checked.

    Read it by attribute (``plan.info.primer_max``) or as a mapping
    (``plan.info["primer_max"]``, ``plan.info.get("path", ())``); only the
    fields that are set are keys.  The solver, its status and the objective
    value are the plan's own fields (``plan.solver``, ``plan.status``,
    ``plan.objective``).

    Attributes
    ----------
    condition_number : float
        Physical condition number of B (``docs/checks.md``); every method.
    max_relative_residual : float
        Backward error of the exact solve, max_i |B dv − rhs|_i / (|B| |dv| + |rhs|)_i (dimensionless).
    linearity : float
        Largest relative-motion range over the target's orbit radius on the plan (dimensionless).
    inequality_violation : dict label → float
        Burn caps and bounds: the largest relative violation found per limit (≤ tolerance, else an error).
    path : tuple of PathCheck
        Path constraints proven on the continuous trajectory (margins in the length unit).
    path_rounds : int
        Convex methods: rounds of epochs added to hold the path constraints between samples.
    objective_kind : str
        ``l2`` (Σ‖Δv‖₂), ``l1`` (Σ‖Δv‖₁) or ``energy`` (Σ‖Δv‖₂²).
    inaccurate : bool
        The back-end said ``optimal_inaccurate``, or the polished point meets the equalities to more than ``tol``.
    residual, residual_solver : float
        Largest relative equality residual after and before the polish (dimensionless).
    polish_step : float
        ‖y_polished − y_solver‖ / ‖y_polished‖ (dimensionless).
    solve_time, build_time : float
        Back-end and model-build wall time, s.
    n_components : int
        Columns of the (grid-expanded) system.
    model : rpoplan.convex.ConvexModel
        The compiled problem, for re-solves and extensions (not pickled: a pickled plan has None).
    active_burns : tuple of str
        Burns that fire (:data:`ACTIVE_SHARE`).
    n_active : int
    eq_dual : ndarray
        Multipliers λ of ``B dv − rhs = 0`` (objective units per row unit).
    grid_count : int
        Burns of the burn-time grid.
    primer : PrimerHistory
        Primer vector on the horizon (grids with a fuel objective).
    primer_max, primer_max_nodes : float
        max ‖p(t)‖ on the dense check and at the grid nodes (dimensionless).
    lawden_ok : bool or None
        Lawden's necessary conditions hold (None: not applicable with caps, bounds or path constraints).
    closest_approach : ClosestApproach
        Minimum range to the target, overall and per coast arc (:attr:`Plan.closest_approach`).
    keep_out : tuple of KeepOutCheck
        Keep-out ellipsoids checked on the continuous trajectory (:mod:`rpoplan.safety`).
    keep_out_rounds : int
        Convex methods: separating half-space iterations that kept the trajectory outside the ellipsoids.
    safety : SafetyReport
        Passive abort safety: the free drift of every missed-burn case (:mod:`rpoplan.safety`).
    ei_separation : tuple of EIVectors
        Near-circular targets: the relative e/i vectors of each coast arc and the radial–normal distance
        they guarantee (:mod:`rpoplan.safety`).
    resolve : dict
        How a re-solve went: ``strategy`` and its details (``docs/convex.md``).
    solver_fallback : str
        The back-end's settings were changed after it stalled (one sentence: which, and what was checked).
    extra : dict
        Keys no method declares.
    """

    condition_number: float | None = None
    max_relative_residual: float | None = None
    linearity: float | None = None
    inequality_violation: dict | None = None
    path: tuple | None = None
    path_rounds: int | None = None
    objective_kind: str | None = None
    inaccurate: bool | None = None
    residual: float | None = None
    residual_solver: float | None = None
    polish_step: float | None = None
    solve_time: float | None = None
    build_time: float | None = None
    n_components: int | None = None
    model: Any = None
    active_burns: tuple | None = None
    n_active: int | None = None
    eq_dual: Any = None
    grid_count: int | None = None
    primer: Any = None
    primer_max: float | None = None
    primer_max_nodes: float | None = None
    lawden_ok: bool | None = None
    closest_approach: Any = None
    keep_out: tuple | None = None
    keep_out_rounds: int | None = None
    safety: Any = None
    ei_separation: tuple | None = LazyField()  # may be set Deferred (:class:`Deferred`)
    resolve: dict | None = None
    solver_fallback: str | None = None
    extra: dict = field(default_factory=dict)

    @classmethod
    def of(cls, info) -> "PlanInfo":
        """``info`` as a PlanInfo (a mapping's declared keys become fields, the others :attr:`extra`).

        Parameters
        ----------
        info : PlanInfo, Mapping or None
            A method's facts about its solve.

        Returns
        -------
        info : PlanInfo
            ``info`` itself when it is a PlanInfo, else a new one (empty for None).
        """
        if isinstance(info, PlanInfo):
            return info
        # What __init__ would store, without its 35 keyword defaults (a re-solve builds one per plan).
        state = _DEFAULT_STATE.copy()
        extra: dict = {}
        for k, v in (info or {}).items():
            if k in _FIELD_SET:
                state[_STORED.get(k, k)] = v
            else:
                extra[k] = v
        state["extra"] = extra
        out = object.__new__(cls)
        out.__dict__.update(state)
        return out

    def __getstate__(self):
        # A Deferred holds a callable: send the value.  The compiled model holds the back-end's native solver
        # objects, which do not pickle: a pickled plan carries its results, not the model (rebuild it with
        # rpoplan.convex.build_model to re-solve).
        state = resolve_lazy(self, _LAZY)
        return state if state.get("model") is None else {**state, "model": None}

    # ------------------------------------------------------------------ mapping view
    def __getitem__(self, key: str):
        if key in _FIELDS:
            v = getattr(self, key)
            if v is None:
                raise KeyError(key)
            return v
        return self.extra[key]

    def __setitem__(self, key: str, value) -> None:
        if key in _FIELDS:
            setattr(self, key, value)
        else:
            self.extra[key] = value

    def __delitem__(self, key: str) -> None:
        if key in _FIELDS:
            if getattr(self, key) is None:
                raise KeyError(key)
            setattr(self, key, None)
        else:
            del self.extra[key]

    def __iter__(self) -> Iterator[str]:
        yield from (k for k in _FIELDS if getattr(self, k) is not None)
        yield from self.extra

    def __len__(self) -> int:
        return sum(1 for _ in self)

    def __repr__(self) -> str:
        return f"PlanInfo({', '.join(sorted(self))})"

    # ------------------------------------------------------------------ derived
    @property
    def fallbacks(self) -> tuple[str, ...]:
        """Every fallback taken on the way to this plan, one sentence each (empty when none)."""
        out = []
        r = self.resolve or {}
        if r.get("strategy") == "full" and r.get("reason") not in (None, "requested"):
            out.append(f"re-solved on the full DPP path: {r['reason']}")
        if r.get("polish_fallback"):
            out.append(f"polish operator from {r['polish_fallback']}")
        if self.solver_fallback:
            out.append(self.solver_fallback)
        return tuple(out)

    @property
    def path_margins(self) -> dict[str, float]:
        """Path constraint label → worst margin on the continuous trajectory (length unit; < 0 when broken)."""
        return {c.label: c.margin for c in (self.path or ())}

    def to_json(self) -> dict[str, Any]:
        """The JSON fields (``docs/json.md``): numbers, strings, booleans and lists of them; no solver objects.

        Returns
        -------
        data : dict
            The scalar facts that are set, with the active burns, inequality violations, re-solve facts, Lawden
            verdict, path and keep-out checks, safety report and EI separations when present, and ``fallbacks``.
        """
        out: dict[str, Any] = {}
        for k in self:
            v = self[k]
            if isinstance(v, bool) or v is None or isinstance(v, (int, float, str)):
                out[k] = v
        if self.active_burns is not None:
            out["active_burns"] = list(self.active_burns)
        if self.inequality_violation is not None:
            out["inequality_violation"] = {k: float(v) for k, v in self.inequality_violation.items()}
        if self.resolve is not None:
            out["resolve"] = {k: v for k, v in self.resolve.items() if isinstance(v, (bool, int, float, str))}
        if self.primer_max is not None:
            out["lawden_ok"] = self.lawden_ok  # null: not applicable (caps, bounds or path constraints)
        if self.path:
            out["path"] = [c.to_dict() for c in self.path]
        if self.keep_out:
            out["keep_out"] = [c.to_dict() for c in self.keep_out]
        if self.safety is not None:
            out["safety"] = self.safety.to_dict()
        if self.ei_separation is not None:
            out["ei_separation"] = [e.to_dict() for e in self.ei_separation]
        out.pop("solver_fallback", None)  # one of the fallbacks: printed there, once
        out["fallbacks"] = list(self.fallbacks)
        return out


_FIELDS = tuple(f.name for f in dataclasses.fields(PlanInfo) if f.name != "extra")
_FIELD_SET = frozenset(_FIELDS)
_LAZY = tuple(k for k, v in vars(PlanInfo).items() if isinstance(v, LazyField))
_STORED = {k: vars(PlanInfo)[k].key for k in _LAZY}  # a lazy field's value lives under its private key
_DEFAULT_STATE = {k: v for k, v in PlanInfo().__dict__.items() if k != "extra"}
