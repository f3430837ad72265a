"""The uniform call and the cross-validation of one formulation over every back-end."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Iterable

import numpy as np

from .._errors import SolverNotFound
from ._formulate import formulate
from ._formulation import Formulation, Reference
from ..backends import Backend, available_backends, solver_options
from ._result import BackendResult
from ._tolerances import Tolerance, tolerance_for

__all__ = ["solve_formulation", "cross_validate", "applicable_backends", "Comparison", "ComparisonRow"]


def applicable_backends(formulation: Formulation) -> list[Backend]:
    """Installed back-ends that accept the formulation's problem class through an interface it offers.

    A back-end that does not accept the class (OSQP for an SOCP, GLPK for a
    QP) is left out: it gives no row, because there is nothing to compare.

    Parameters
    ----------
    formulation : Formulation

    Returns
    -------
    backends : list of Backend
        In the order of :func:`available_backends` (cvxpy's, then qpsolvers').
    """
    return [b for b in available_backends() if formulation.accepts(b)]


def _resolve(formulation: Formulation, solver: str | Backend, interface: str | None) -> Backend:
    if isinstance(solver, Backend):
        return solver
    if ":" in solver:
        interface, solver = solver.split(":", 1)
    pool = available_backends(interface=interface)
    matches = [b for b in pool if b.name.lower() == solver.lower()]
    # A name both interfaces know (clarabel, osqp, …): prefer the one that takes this formulation, cvxpy first.
    for b in matches:
        if formulation.accepts(b):
            return b
    if matches:
        return matches[0]
    from ..backends import INSTALL_HINTS

    hint = INSTALL_HINTS.get(solver.lower(), "")
    hint = f"{hint} or pip install 'rpoplan[solvers]'" if hint else "pip install 'rpoplan[solvers]'"
    raise SolverNotFound(solver, sorted({b.key for b in pool}), hint)


def solve_formulation(
    formulation: Formulation, solver: str | Backend, *, interface: str | None = None, options: dict | None = None
) -> BackendResult:
    """Solve a formulation with one named back-end: the uniform call.

    Parameters
    ----------
    formulation : Formulation
        From :func:`~rpoplan.solvers.formulate`.
    solver : str or Backend
        ``"ECOS"``, ``"osqp"``, or unambiguous ``"cvxpy:OSQP"`` / ``"qpsolvers:osqp"``.
    interface : {"cvxpy", "qpsolvers"}, optional
        Where to look the name up (default: both, cvxpy first).
    options : dict, optional
        Back-end settings; default: those of :data:`~rpoplan.backends.SOLVER_OPTIONS`.

    Returns
    -------
    BackendResult
        Never raises for a back-end failure: a crash, a missing binary or an
        unsupported cone is a result with ``status="failed"`` and ``error``.

    Raises
    ------
    SolverNotFound
        ``solver`` is not installed (the message lists what is).
    """
    b = _resolve(formulation, solver, interface)
    opts = solver_options(b.interface, b.name) if options is None else dict(options)
    if not formulation.accepts(b):
        why = (
            f"{b.key} takes {'/'.join(b.classes)}, not this {formulation.problem_class}"
            if b.interface in formulation.interfaces
            else f"this {formulation.kind} formulation cannot be posed through {b.interface}"
        )
        return BackendResult(solver=b.name, interface=b.interface, status="failed", error=f"unsupported: {why}",
                             formulation=formulation)
    if b.needs_positive_definite and not formulation.strictly_convex:
        return BackendResult(
            solver=b.name, interface=b.interface, status="skipped", formulation=formulation,
            error=f"{b.name} needs a positive-definite P; this QP's P is only semidefinite",
        )
    if b.interface == "cvxpy":
        from ._cvxpy_ import solve_cvxpy

        return solve_cvxpy(formulation, b.name, opts)
    from ._qpsolvers_ import solve_qpsolvers

    return solve_qpsolvers(formulation, b.name, opts)


def _finite(v) -> float | None:
    return float(v) if v is not None and math.isfinite(float(v)) else None


@dataclass(eq=False)
class ComparisonRow:
    """One back-end against the reference.

    Attributes
    ----------
    result : BackendResult
    objective_error : float or None
        |J − J_ref| / |J_ref|.
    max_residual : float or None
        Largest constraint residual, in the unit of its row (``residual_unit``,
        e.g. ft, ft/s, m/s), at row ``residual_row``.
    relative_residual : float or None
        Largest unit-free residual (what the tolerance applies to).
    solution_distance : float or None
        ‖x − x_ref‖ / ‖x_ref‖ (glideslope: relative max error of the control).
    tolerance : Tolerance
    agrees : bool or None
        None for a skipped back-end.
    reason : str or None
        Why it does not agree.
    """

    result: BackendResult
    objective_error: float | None
    max_residual: float | None
    residual_row: str | None
    residual_unit: str | None
    relative_residual: float | None
    solution_distance: float | None
    tolerance: Tolerance
    agrees: bool | None
    reason: str | None = None

    @property
    def solver(self) -> str:
        return self.result.key

    def to_dict(self) -> dict:
        """The row as JSON-ready values (``docs/json.md``).

        Returns
        -------
        data : dict
            The back-end's ``solver``, ``status``, ``raw_status``, ``objective``, ``iterations`` and ``time_s``
            (s); the measured ``objective_error``, ``max_residual`` with ``residual_unit`` and ``residual_row``,
            ``relative_residual`` and ``solution_distance``; ``agrees``, ``reason`` and the ``tolerance`` applied.
        """
        r = self.result
        return {
            "solver": r.key,
            "status": r.status,
            "raw_status": r.raw_status,
            "objective": _finite(r.objective) if r.objective is not None else None,
            "objective_error": self.objective_error,
            "max_residual": self.max_residual,
            "residual_unit": self.residual_unit,
            "residual_row": self.residual_row,
            "relative_residual": self.relative_residual,
            "solution_distance": self.solution_distance,
            "iterations": r.iterations,
            "time_s": r.time_s,
            "agrees": self.agrees,
            "reason": self.reason,
            # None: not tested (the distance of an LP, see NON_UNIQUE_CLASSES)
            "tolerance": {"objective": _finite(self.tolerance.objective), "residual": _finite(self.tolerance.residual),
                          "distance": _finite(self.tolerance.distance)},
        }


def _row(result: BackendResult, ref: Reference, formulation: Formulation) -> ComparisonRow:
    tol = tolerance_for(result.solver, formulation.problem_class)
    if result.status == "skipped":
        return ComparisonRow(result, None, None, None, None, None, None, tol, None, result.error)
    if not result.found:
        why = result.error or f"status {result.status}"
        return ComparisonRow(result, None, None, None, None, None, None, tol, False, why)
    vals, labels, units = formulation.residuals(result.x)
    i = int(np.argmax(np.abs(vals))) if vals.size else None
    max_res = float(abs(vals[i])) if i is not None else 0.0
    rel_all = formulation.relative_residuals(result.x)
    j = int(np.argmax(rel_all)) if rel_all.size else None
    rel_res = float(rel_all[j]) if j is not None else 0.0
    obj_err = dist = None
    reasons = []
    if not ref.ok:
        reasons.append(f"no reference: {ref.error}")
    else:
        obj_err = abs(result.objective - ref.objective) / max(abs(ref.objective), 1e-300)
        if ref.x is not None or formulation.kind == "glideslope-qp":
            dist = formulation.distance(result.x, ref)
        if not obj_err <= tol.objective + ref.objective_allowance:
            reasons.append(f"objective error {obj_err:.1e} > {tol.objective + ref.objective_allowance:.1e}")
        if dist is not None and not dist <= tol.distance + ref.distance_allowance:
            reasons.append(f"solution distance {dist:.1e} > {tol.distance + ref.distance_allowance:.1e}")
    if not rel_res <= tol.residual:
        reasons.append(f"relative residual {rel_res:.1e} > {tol.residual:.1e} (row {labels[j]})")
    return ComparisonRow(
        result, _finite(obj_err), _finite(max_res), labels[i] if i is not None else None,
        units[i] if i is not None else None, _finite(rel_res), _finite(dist), tol, not reasons,
        "; ".join(reasons) or None,
    )


@dataclass(eq=False)
class Comparison:
    """Every applicable back-end on one formulation, against its reference.

    Attributes
    ----------
    formulation : Formulation
    reference : Reference
    rows : list of ComparisonRow
    """

    formulation: Formulation
    reference: Reference
    rows: list[ComparisonRow]

    @property
    def all_agree(self) -> bool:
        """True when the reference exists, at least one back-end ran, and every one that ran agrees."""
        ran = [r for r in self.rows if r.agrees is not None]
        return self.reference.ok and bool(ran) and all(r.agrees for r in ran)

    def row(self, solver: str) -> ComparisonRow:
        """The row of ``"interface:name"`` (or a bare name, cvxpy first).

        Parameters
        ----------
        solver : str
            ``"interface:name"`` or a bare back-end name, any case.

        Returns
        -------
        row : ComparisonRow
            That back-end's row (for a bare name, the first one listed, cvxpy's before qpsolvers').

        Raises
        ------
        KeyError
            No row has that back-end (the message lists the rows).
        """
        for r in self.rows:
            if r.solver.lower() == solver.lower():
                return r
        for r in self.rows:
            if r.result.solver.lower() == solver.lower():
                return r
        raise KeyError(f"no row for {solver!r}; rows: {', '.join(r.solver for r in self.rows)}")

    def to_dict(self) -> dict:
        """The comparison as JSON-ready values (``docs/json.md``).

        Returns
        -------
        data : dict
            ``scenario``, ``formulation`` (kind, method, problem class, variables, objective unit), ``reference``
            (label, ok, objective, error, allowances), ``all_agree`` and ``rows`` (each :meth:`ComparisonRow.to_dict`).
        """
        f, ref = self.formulation, self.reference
        return {
            "scenario": f.name,
            "formulation": {"kind": f.kind, "method": f.method, "problem_class": f.problem_class,
                            "n_variables": f.n_variables, "objective_unit": f.objective_unit},
            "reference": {
                "label": ref.label,
                "ok": ref.ok,
                "objective": _finite(ref.objective) if ref.objective is not None else None,
                "error": ref.error,
                "objective_allowance": ref.objective_allowance,
                "distance_allowance": ref.distance_allowance,
            },
            "all_agree": self.all_agree,
            "rows": [r.to_dict() for r in self.rows],
        }

    def table(self) -> str:
        """Text table, one line per back-end, with the reasons of disagreements below it.

        Returns
        -------
        text : str
            The formulation and reference, one line per back-end (status, objective, errors, residual with its
            unit, distance, iterations, time in s, verdict), the count that agree, and the reasons below.
        """
        f, ref = self.formulation, self.reference
        head = (
            f"{f.name}  [{f.kind}, {f.problem_class}, {f.n_variables} variables]\n"
            f"reference: {ref.label}"
            + (f", objective {ref.objective:.10g} {f.objective_unit}" if ref.ok else f": NOT AVAILABLE ({ref.error})")
        )
        if ref.objective_allowance:
            head += f"\n(discretisation error of the QP itself, added to each tolerance: objective " \
                    f"{ref.objective_allowance:.1e}, control {ref.distance_allowance:.1e})"
        w = max([len(r.solver) for r in self.rows] + [7])
        cols = f"{'solver'.ljust(w)} {'status':>18} {'objective':>16} {'obj.err':>9} {'residual':>18} {'dist':>9} " \
               f"{'iter':>6} {'time[s]':>9}  agrees"
        lines = [head, "", cols, "-" * len(cols)]

        def g(v, spec=".1e"):
            return "-" if v is None else format(v, spec)

        notes, skipped = [], []
        for r in self.rows:
            res = r.result
            resid = "-" if r.max_residual is None else f"{r.max_residual:.1e} {r.residual_unit}"
            verdict = {True: "yes", False: "NO", None: "skipped"}[r.agrees]
            lines.append(
                f"{r.solver.ljust(w)} {res.status:>18} {g(res.objective, '.10g'):>16} {g(r.objective_error):>9} "
                f"{resid:>18} {g(r.solution_distance):>9} {g(res.iterations, 'd'):>6} {res.time_s:9.4f}  {verdict}"
            )
            if r.reason and r.agrees is None:
                skipped.append(f"  {r.solver}: {r.reason}")
            elif r.reason and r.agrees is False:
                notes.append(f"  {r.solver}: {r.reason}")
        if not self.rows:
            lines.append("(no installed back-end accepts this problem class)")
        ran = [r for r in self.rows if r.agrees is not None]
        ok = sum(1 for r in ran if r.agrees)
        lines.append("")
        lines.append(f"{ok} of {len(ran)} back-ends agree with the reference within their tolerance"
                     + (f" ({len(self.rows) - len(ran)} skipped)" if len(ran) < len(self.rows) else ""))
        if notes:
            lines.append("disagreements and failures:")
            lines += notes
        if skipped:
            lines.append("skipped (not run on purpose; not failures):")
            lines += skipped
        return "\n".join(lines)

    def __repr__(self) -> str:
        ran = [r for r in self.rows if r.agrees is not None]
        return (f"<Comparison {self.formulation.name!r}: {sum(bool(r.agrees) for r in ran)} of {len(ran)} back-ends"
                f" agree, {len(self.rows) - len(ran)} skipped>")


def cross_validate(
    problem,
    method: str | None = None,
    *,
    steps: int | None = None,
    backends: Iterable[str | Backend] | None = None,
    progress: Callable[[int, int, str], None] | None = None,
) -> Comparison:
    """Run one problem through every applicable back-end and compare each with the reference.

    Parameters
    ----------
    problem : Formulation, Scenario, or path of a TOML file
    method : str, optional
        As :func:`~rpoplan.solvers.formulate` (ignored for a Formulation).
    steps : int, optional
        Glideslope QP steps.
    backends : iterable of str or Backend, optional
        Restrict to these (names as in :func:`solve_formulation`); default:
        :func:`applicable_backends`.
    progress : callable (i, n, key), optional
        Called before each back-end runs.

    Returns
    -------
    Comparison
        Never raises for a back-end failure: each is a row with its reason.
    """
    f = problem if isinstance(problem, Formulation) else formulate(problem, method, steps=steps)
    ref = f.reference()
    if backends is None:
        chosen = applicable_backends(f)
    else:
        chosen = [_resolve(f, b, None) for b in backends]
    rows = []
    for i, b in enumerate(chosen):
        if progress is not None:
            progress(i, len(chosen), b.key)
        # Back-end failures are rows (solve_formulation never raises for them); anything else is a bug
        # of rpoplan's and propagates instead of hiding in a row.
        rows.append(_row(solve_formulation(f, b), ref, f))
    return Comparison(f, ref, rows)
