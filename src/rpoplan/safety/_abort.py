"""Passive abort safety: the free drift of every missed-burn case stays outside the keep-out zones.

For each burn k that fires, the chaser may miss it: it then drifts freely
from the state just before the burn, s(t_k⁻) = s(t_k⁺) − [0; Δv_k], over the
horizon H of ``[safety]``; with ``after_burns``, the burns after k may be
missed too: the drift from s(t_k⁺).  Each drift is one coast of the model,
s(t) = Φ(t, t_k) s_k on [t_k, t_k + H], checked against every zone on the
continuous trajectory (:func:`rpoplan.safety.check_zone`) and its closest
approach to the target found as for a plan (range-rate roots, proven by the
bisection).  The zones' own intervals do not apply to a drift: an abort must
stay clear whenever it happens.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._format import sig
from ..plans import PATH_TOL, arc_approach
from ._zones import KeepOutCheck, check_zone

__all__ = ["AbortCase", "SafetyReport", "passive_safety", "abort_cases", "drift_states"]


@dataclass(frozen=True)
class AbortCase:
    """One failure case: the free drift after a missed burn.

    Attributes
    ----------
    burn : str
        The burn.
    kind : {"missed", "after"}
        ``missed``: burn k is missed (drift from just before it); ``after``: the burns after k are missed.
    start, end : float
        The drift, s.
    range : float
        Its closest approach to the target (length unit).
    time : float
        Its epoch, s.
    zones : tuple of KeepOutCheck
        Each zone on the drift.
    """

    burn: str
    kind: str
    start: float
    end: float
    range: float
    time: float
    zones: tuple[KeepOutCheck, ...]

    @property
    def safe(self) -> bool:
        """The drift stays outside every zone (to tolerance)."""
        return all(z.ok for z in self.zones)

    @property
    def worst(self) -> KeepOutCheck:
        """The zone the drift comes closest to entering (smallest margin)."""
        return min(self.zones, key=lambda z: z.margin)

    @property
    def label(self) -> str:
        return f"{self.burn} {'missed' if self.kind == 'missed' else 'then drift'}"

    def to_dict(self) -> dict:
        """The failure case as JSON-ready values.

        Returns
        -------
        data : dict
            ``burn``, ``kind``, ``from`` and ``to`` (s), ``range`` (length unit) and ``time`` (s) of the closest
            approach, ``safe``, the worst ``zone`` with its ``margin`` (length unit) and ``margin_time`` (s), and
            ``proven`` (every zone's bound holds).
        """
        w = self.worst
        return {"burn": self.burn, "kind": self.kind, "from": self.start, "to": self.end, "range": self.range,
                "time": self.time, "safe": self.safe, "zone": w.label, "margin": w.margin, "margin_time": w.time,
                "proven": all(z.proven for z in self.zones)}


@dataclass(frozen=True)
class SafetyReport:
    """Passive abort safety of a plan (module docstring).

    Attributes
    ----------
    horizon : float
        Each drift's length, s.
    cases : tuple of AbortCase
    rounds : int
        Convex methods enforcing it: the separating half-space iterations (0: checked only).
    """

    horizon: float
    cases: tuple[AbortCase, ...]
    rounds: int = 0

    @property
    def safe(self) -> bool:
        return all(c.safe for c in self.cases)

    @property
    def failing(self) -> tuple[AbortCase, ...]:
        """The unsafe cases, in time order."""
        return tuple(c for c in self.cases if not c.safe)

    def verdict(self, unit: str) -> str:
        """One line: safe with the smallest margin, or the first failing case.

        Parameters
        ----------
        unit : str
            The scenario's length unit, printed with the margins.

        Returns
        -------
        line : str
            ``safe over … s: smallest margin …`` naming the case, zone and epoch, or ``NOT safe: …`` naming the first
            failing case, the zone it enters and the number of failing cases.
        """
        if self.safe:
            c = min(self.cases, key=lambda c: c.worst.margin)
            return (f"safe over {self.horizon:.6g} s: smallest margin {sig(c.worst.margin)} {unit} ({c.label},"
                    f" zone {c.worst.label}, t = {c.time:.2f} s)")
        f = self.failing[0]
        return (f"NOT safe: {f.label} enters {f.worst.label} at t = {f.worst.time:.2f} s (margin"
                f" {sig(f.worst.margin)} {unit}); {len(self.failing)} failing case(s)")

    def text_lines(self, unit: str) -> list[str]:
        """The report as text: the verdict, then a table of the failure cases.

        Parameters
        ----------
        unit : str
            The scenario's length unit, printed with the ranges and margins.

        Returns
        -------
        lines : list of str
            The verdict line, the table header, and one line per case (closest range and epoch, worst zone margin
            and epoch, ``UNSAFE`` when it fails).
        """
        out = [f"\npassive safety: {self.verdict(unit)}"]
        w = max(len(c.label) for c in self.cases)
        out.append(f"{'failure case'.ljust(w)} {'min range':>12} {'at [s]':>11} {'zone margin':>12} {'at [s]':>11}"
                   f"  [{unit}; free drift]")
        for c in self.cases:
            z = c.worst
            out.append(f"{c.label.ljust(w)} {sig(c.range, width=12)} {c.time:11.2f} {sig(z.margin, width=12)}"
                       f" {z.time:11.2f}" + ("" if c.safe else "  UNSAFE"))
        return out

    def to_dict(self) -> dict:
        """The report as JSON-ready values (``docs/json.md``).

        Returns
        -------
        data : dict
            ``horizon`` (s), ``safe``, ``rounds`` and ``cases`` (each :meth:`AbortCase.to_dict`).
        """
        return {"horizon": self.horizon, "safe": self.safe, "rounds": self.rounds,
                "cases": [c.to_dict() for c in self.cases]}


def abort_cases(plan, spec) -> list[tuple[str, str, float, np.ndarray]]:
    """(burn, kind, t_k, s_k) of every failure case: the state each drift starts from (module docstring).

    Parameters
    ----------
    plan : Plan
        The plan whose burns may fail.
    spec : SafetySpec
        The scenario's ``[safety]`` table (``after_burns`` adds the drifts after each burn).

    Returns
    -------
    cases : list of (str, str, float, ndarray)
        For each firing burn, in time order: its name, ``"missed"`` and its epoch t_k (s) with the LVLH state
        just before it, then, with ``after_burns``, ``"after"`` with the state just after it (length unit,
        length unit/s).
    """
    post = plan.trajectory(times=np.array([b.time for b in plan.burns], dtype=float)).states
    out = []
    for b, s in zip(plan.burns, post):
        if b.magnitude <= 0.0:
            continue
        pre = s.copy()
        pre[3:] -= b.dv
        out.append((b.name, "missed", b.time, pre))
        if spec.after_burns:
            out.append((b.name, "after", b.time, s.copy()))
    return out


def drift_states(model, t_k: float, s_k: np.ndarray):
    """The free drift s(t) = Φ(t, t_k) s_k as a function of epochs.

    Parameters
    ----------
    model : RelativeModel
        The relative dynamics.
    t_k : float
        Epoch the drift starts at, s.
    s_k : ndarray, shape (6,)
        LVLH state at ``t_k`` (length unit, length unit/s).

    Returns
    -------
    states : callable
        ``states(times)`` gives the drifting LVLH states at ``times`` (s), shape ``np.shape(times) + (6,)``.
    """
    return lambda times: model.stm(np.asarray(times, dtype=float), t_k) @ s_k


def passive_safety(plan, spec, zones, *, tol: float = PATH_TOL, rounds: int = 0) -> SafetyReport:
    """The passive abort safety of a plan (module docstring).

    Parameters
    ----------
    plan : Plan
    spec : SafetySpec
    zones : sequence of KeepOutZone
        The scenario's zones (``spec.zones`` selects among them).
    tol : float
        Tolerance on g = 1 − q² (:func:`rpoplan.safety.check_zone`).
    rounds : int
        Recorded: the iterations that enforced it.

    Returns
    -------
    SafetyReport
    """
    model = plan.scenario.model
    chosen = [z for z in zones if spec.zones is None or z.label in spec.zones]
    cases = []
    for burn, kind, tk, sk in abort_cases(plan, spec):
        fn = drift_states(model, tk, sk)
        te = tk + spec.horizon
        ca, _ = arc_approach(model, fn, tk, te, tol)
        checks = tuple(check_zone(model, [(tk, te, fn)], z, tol=tol) for z in chosen)
        cases.append(AbortCase(burn, kind, tk, te, ca.range, ca.time, checks))
    return SafetyReport(spec.horizon, tuple(cases), rounds)
