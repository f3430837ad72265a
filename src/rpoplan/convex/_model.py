"""The compiled convex targeting problem: solve, polish, check and package a plan; extend it.

See :mod:`rpoplan.convex._build` for the formulation and its scaling.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import cvxpy as cp
import numpy as np

from .._errors import SolverError
from ..assembly import LinearSystem
from ..assembly import position_maps
from ..backends import STATUS_MESSAGES, resolve_cvxpy_solver
from ..plans import InequalityError, Plan, active_mask, check_burn_limits, check_paths, check_epoch_linearity, make_plan
from ..scenario import GridSpec, PathConstraint
from . import _resolve
from ._diagnose import diagnose_infeasible, run
from ..safety import assess
from ._keep_out import drop_zone_rows, hold_keep_out
from ._paths import path_constraints, path_family
from ._primer import PrimerHistory, model_primer
from .._methods import NORM_KINDS
from ._settings import CONVEX_METHODS, DEFAULT_TOL, MAX_PATH_ROUNDS, REDUCED_SETTINGS
from ._status import AccuracyWarning

__all__ = ["ConvexModel"]


@dataclass(eq=False)
class ConvexModel:
    """A compiled convex targeting problem that can be re-solved and extended.

    Attributes
    ----------
    system : LinearSystem
        The (grid-expanded) system; its columns are the entries of ``dv``.
    method : str
    problem : cvxpy.Problem
    y : cvxpy.Variable, shape (m,)
        Scaled burn components, ``dv = v_ref · y``.
    dv : cvxpy.Expression, shape (m,)
        Burn components in the scenario's units (length unit / s).
    dv_burns : cvxpy.Expression, shape (n_burns, 3)
        Per-burn Δv vectors (zero in unselected axes).
    s0 : cvxpy.Parameter, shape (6,)
        Initial state (scenario units).
    s_c : cvxpy.Parameter, shape (n,)
        Constraint right-hand sides (scenario units).
    equality : cvxpy.Constraint
        The scaled ``B dv = s_c − A s0``.
    families : dict str → list of cvxpy.Constraint
        The other constraint sets: ``max_dv``, ``bounds``, one per path constraint.
    fuel : cvxpy.Expression
        The method's objective J(dv) (scenario units).
    v_ref : float
    row_scale : ndarray (n,)
        ``w``: the equality rows are ``w ⊙ (B dv − rhs) = 0``.
    grid : GridSpec or None
    path : tuple of PathConstraint
    """

    system: LinearSystem
    method: str
    problem: cp.Problem
    y: cp.Variable
    dv: Any
    dv_burns: Any
    s0: cp.Parameter
    s_c: cp.Parameter
    equality: Any
    families: dict[str, list]
    fuel: Any
    v_ref: float
    row_scale: np.ndarray
    grid: GridSpec | None = None
    path: tuple[PathConstraint, ...] = ()
    extended_by: dict[str, Any] = field(default_factory=dict)
    #: Physical condition number of B (:mod:`rpoplan.assembly._conditioning`).
    condition_number: float = math.nan
    #: Epochs at which each path constraint (by label) is enforced; grows as violations between them are found.
    path_epochs: dict[str, np.ndarray] = field(default_factory=dict)
    _Bs: np.ndarray | None = field(default=None, repr=False)
    _qr: tuple | None = field(default=None, repr=False)
    #: Re-solve caches: row norms of Bs, the primer basis, the active-set
    #: solver, and the burns active in the last solution (bool per burn).
    _bs_rownorm: np.ndarray | None = field(default=None, repr=False)
    _primer_basis: dict = field(default_factory=dict, repr=False)
    _active_set: Any = field(default=None, repr=False)
    _last_active: np.ndarray | None = field(default=None, repr=False)
    _burn_names: tuple | None = field(default=None, repr=False)

    # ------------------------------------------------------------------ access
    @property
    def variables(self) -> dict[str, Any]:
        """``{"y": y, "dv": dv, "dv_burns": dv_burns}`` (dv and dv_burns are expressions of y)."""
        return {"y": self.y, "dv": self.dv, "dv_burns": self.dv_burns}

    @property
    def parameters(self) -> dict[str, cp.Parameter]:
        """``{"s0": s0, "s_c": s_c}``."""
        return {"s0": self.s0, "s_c": self.s_c}

    def burn_dv(self, name: str):
        """The Δv vector (3,) of burn ``name`` as a cvxpy expression (scenario units).

        Parameters
        ----------
        name : str
            A burn's name.

        Returns
        -------
        dv : cvxpy.Expression, shape (3,)
            The burn's LVLH Δv, length unit/s (unselected components are 0).

        Raises
        ------
        KeyError
            No burn has that name.
        """
        names = [b.name for b in self.system.scenario.burns]
        if name not in names:
            from .._errors import suggest

            raise KeyError(f"no burn named {name!r}{suggest(name, names)}")
        return self.dv_burns[names.index(name), :]

    def position(self, t: float):
        """Position r(t) (3,) as a cvxpy expression, ``Pa s0 + Pb dv`` (scenario units).

        Parameters
        ----------
        t : float
            Epoch, s.

        Returns
        -------
        r : cvxpy.Expression, shape (3,)
            The LVLH position at ``t`` (length unit), affine in the burn variable.
        """
        Pa, Pb = position_maps(self.system.scenario, [t])
        return Pa[0] @ self.s0 + (Pb[0] * self.v_ref) @ self.y

    # ------------------------------------------------------------------ solving
    def _rhs_scaled(self) -> np.ndarray:
        return self.row_scale * (self.s_c.value - self.system.A @ self.s0.value)

    def relative_residual(self, y) -> np.ndarray:
        """Per row ``|B dv − rhs|_i / (‖B_i‖₂ ‖dv‖₂ + |rhs_i|)`` (dimensionless).

        The denominator is the Cauchy–Schwarz bound of what row i can see, so
        the measure is independent of the row's units and stays meaningful
        for rows whose target and terms are all zero.

        Parameters
        ----------
        y : ndarray, shape (m,)
            Scaled burn components, Δv / ``v_ref``.

        Returns
        -------
        residual : ndarray, shape (n_rows,)
            Each equality row's relative residual, dimensionless.
        """
        r = self._rhs_scaled()
        return self._relres(self._Bs @ y - r, float(np.linalg.norm(y)), np.abs(r))

    def _relres(self, e: np.ndarray, ynorm: float, absr: np.ndarray) -> np.ndarray:
        """``|e_i| / (‖B_i‖₂ ynorm + |r_i|)`` for the residual ``e = B_s y − r``."""
        if self._bs_rownorm is None:
            self._bs_rownorm = np.linalg.norm(self._Bs, axis=1)
        return np.abs(e) / np.maximum(self._bs_rownorm * ynorm + absr, 1e-300)

    def _polish(self, y: np.ndarray) -> np.ndarray:
        """Least-squares projection onto the equality set: y − Bs⁺ (Bs y − rs).

        Bs⁺ = Q R⁻ᵀ from the thin QR of Bsᵀ (formed once).  This is one step
        of iterative refinement: it moves y by the solver's own equality error
        only (≈ its feasibility tolerance), leaving inequality constraints
        satisfied to that order.
        """
        if self._qr is None:
            self._qr = np.linalg.qr(self._Bs.T)
        Q, R = self._qr
        res = self._Bs @ y - self._rhs_scaled()
        return y - Q @ np.linalg.solve(R.T, res)

    def solve(
        self,
        solver: str | None = None,
        *,
        solver_options: dict | None = None,
        polish: bool = True,
        tol: float = DEFAULT_TOL,
        verbose: bool = False,
    ) -> Plan:
        """Solve (or re-solve with the current parameter values) and return a Plan.

        Parameters
        ----------
        solver : str, optional
            cvxpy back-end, any case; default CLARABEL.
        solver_options : dict, optional
            Passed to ``problem.solve``.
        polish : bool
            Apply :meth:`_polish` to the solver's point (recommended).
        tol : float
            Accepted relative equality residual after polishing; above it an
            :class:`AccuracyWarning` is issued and ``info["inaccurate"]`` set.
        verbose : bool
            Print the back-end's log.

        Returns
        -------
        plan : Plan
            The solved plan (Δv in length unit/s), checked by propagation; ``plan.info`` holds the solver's
            facts (dual values, primer vector, residuals, fallbacks).

        Raises
        ------
        InfeasibleError
            Names the constraint family whose removal restores feasibility,
            as far as the solver can tell.
        SolverError
            Any other non-optimal status (carried in ``.status``) or a back-end failure.
        """
        name = resolve_cvxpy_solver(solver, quadratic_only=self._quadratic_only())
        opts = dict(solver_options or {})
        if self.path and name == "CLARABEL" and not opts:
            # Path constraints are proven to PATH_TOL (1e-6) of their scale: Clarabel's default 1e-8 on
            # its own scaling leaves ~1e-6 on the cone rows, so it runs at the tighter settings here.
            opts = dict(REDUCED_SETTINGS)
        # The Parameters may be shared with an extended model (or its parent) that was
        # re-solved for another state: solve for this model's own scenario.
        self.s0.save_value(np.array(self.system.scenario.s0, dtype=float))
        self.s_c.save_value(np.array(self.system.s_c, dtype=float))
        ext = self.system.scenario.extensions
        if ext.get("keep_out"):
            drop_zone_rows(self)
        plan = self._solve_paths(name, opts, verbose, polish, tol)
        if ext.get("keep_out"):  # the separating half-space iteration (Breger & How 2008)
            plan = hold_keep_out(self, plan, lambda: self._solve_paths(name, opts, verbose, polish, tol))
        assess(plan)  # what the iteration did not set: the e/i vectors, or safety when only checked
        return plan

    def _solve_paths(self, name, opts, verbose, polish, tol) -> Plan:
        """Solve, adding the epochs where a path constraint is broken between its samples, until it holds."""
        for rounds in range(MAX_PATH_ROUNDS + 1):
            plan = self._solve_once(name, opts, verbose, polish, tol)
            if not self.path:
                return plan
            checks = check_paths(plan, self.path)
            added = self._add_path_epochs(checks, name, plan.status)
            if not added:
                break
        plan.info["path"] = tuple(checks)
        plan.info["path_rounds"] = rounds
        bad = [c for c in checks if not c.ok]
        if bad:
            c = max(bad, key=lambda c: c.worst / c.scale)
            raise InequalityError(
                f"{name} could not hold path constraint {c.label} on its interval: after {rounds} rounds of added"
                f" epochs it is still broken by {c.worst:.3g} {self.system.scenario.length_unit} at t = {c.time:.6g} s"
                f" ({c.worst / c.scale:.1e} of its scale, tolerance {c.tol:.0e}); give the interval more samples"
                " or relax the constraint")
        return plan

    def _add_path_epochs(self, checks, name, status) -> bool:
        """Add the epochs where a path constraint is broken between its samples; rebuild the problem.

        Returns False when nothing was added.  A violation at an epoch the
        solver already had is the back-end's own inaccuracy: a SolverError.
        """
        added = False
        sc = self.system.scenario
        for p, c in zip(self.path, checks):
            if not c.epochs:
                continue
            have = self.path_epochs[p.label]
            new = [t for t in c.epochs if np.min(np.abs(have - t)) > 1e-9 * max(p.interval[1] - p.interval[0], 1.0)]
            if not new:
                raise SolverError(
                    f"{name} returned {status!r} but its plan breaks path constraint {p.label} by {c.worst:.3g}"
                    f" {sc.length_unit} at t = {c.time:.6g} s, an epoch it was given ({c.worst / c.scale:.1e} of"
                    f" the constrained quantity, tolerance {c.tol:.0e}); tighten the back-end's tolerances"
                    " (solver_options) or use CLARABEL", solver=name, status=status)
            self.path_epochs[p.label] = np.sort(np.concatenate([have, new]))
            self.families[path_family(p)] = path_constraints(sc, p, self.path_epochs[p.label], self.s0, self.y,
                                                               self.v_ref)
            added = True
        if added:
            self.problem = cp.Problem(self.problem.objective,
                                      [self.equality] + [c for cs in self.families.values() for c in cs])
        return added

    def _solve_once(self, name, opts, verbose, polish, tol) -> Plan:
        status = run(self.problem, name, opts, verbose)
        fallback = None
        if status == cp.OPTIMAL_INACCURATE and name == "CLARABEL" and opts == REDUCED_SETTINGS:
            # The tight settings are rpoplan's choice for path constraints, not the user's: on a nearly
            # degenerate set (a trajectory riding a path bound, the refinement's epochs a second apart)
            # Clarabel can stall short of them.  Its own defaults are then tried; the path proof that
            # follows decides whether their accuracy holds the constraints (more epochs, or an error).
            if run(self.problem, name, {}, verbose) == cp.OPTIMAL:
                status = cp.OPTIMAL
                fallback = ("CLARABEL stalled at the tight path-constraint tolerances (gap and feasibility"
                            f" {REDUCED_SETTINGS['tol_feas']:g}): solved at its default tolerances, then checked")
            else:
                run(self.problem, name, opts, verbose)  # report the tight solve's own point and status
        if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
            raise diagnose_infeasible(self, name, opts, status)
        if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or self.y.value is None:
            raise SolverError(
                f"{name} returned status {status!r}: {STATUS_MESSAGES.get(status, 'no solution')}",
                solver=name,
                status=status,
            )
        inaccurate = status == cp.OPTIMAL_INACCURATE
        if inaccurate:
            warnings.warn(
                f"{name} returned 'optimal_inaccurate': {STATUS_MESSAGES[status]}", AccuracyWarning, stacklevel=3
            )
        eq_dual = self.equality.dual_value
        nu = None if eq_dual is None else np.asarray(eq_dual, dtype=float).reshape(-1)
        stats = self.problem.solver_stats
        plan = self._finish(
            np.array(self.y.value, dtype=float), nu, name=name, status=status, inaccurate=inaccurate,
            solve_time=float(stats.solve_time) if stats and stats.solve_time is not None else None,
            polish=polish, tol=tol,
        )
        plan.info.solver_fallback = fallback
        return plan

    def _finish(self, y, nu, *, name, status, inaccurate, solve_time, polish, tol, reduced=None, rhs=None) -> Plan:
        """Polish, check and package a solver point ``y`` (scaled) with equality dual ``nu``.

        ``reduced`` (an active-set :class:`~._active_set.ReducedSolution`)
        means y is exactly zero outside ``reduced.cols``: the polish stays
        within those columns (``B_s,S⁺``) so the zeros stay exact, and the
        plan is verified by propagating the burns that fire only (``make_plan(zero_burns=…)``);
        ``rhs`` is its scaled right-hand side when the caller has it (:meth:`_rhs_scaled`).
        """
        if reduced is None:
            res_solver = float(self.relative_residual(y).max())
            y_solver = y
            if polish:
                y = self._polish(y)
            res = float(self.relative_residual(y).max())
            step = float(np.linalg.norm(y - y_solver) / max(np.linalg.norm(y), 1e-300))
        else:  # zero outside cols; short vectors also keep multithreaded BLAS-1 calls out of the way
            r = self._rhs_scaled() if rhs is None else rhs
            absr = np.abs(r)
            cols = reduced.cols
            ys = y[cols]
            e = reduced.Bs @ ys - r
            res = res_solver = float(self._relres(e, math.sqrt(ys @ ys), absr).max())
            step = 0.0
            if polish:
                d = reduced.pinv @ e
                ys = ys - d
                y[cols] = ys
                n1 = math.sqrt(ys @ ys)
                res = float(self._relres(reduced.Bs @ ys - r, n1, absr).max())
                step = math.sqrt(d @ d) / max(n1, 1e-300)
        if res > tol:
            inaccurate = True
            warnings.warn(
                f"the equality constraints are met only to {res:.2e} relative (tolerance {tol:.0e})"
                + ("" if polish else "; solve with polish=True"),
                AccuracyWarning,
                stacklevel=3,
            )
        # So problem.objective.value and user expressions see the polished point (y has
        # the variable's shape by construction; save_value skips the validation).
        self.y.save_value(np.asarray(y, dtype=float))
        dv = y * self.v_ref
        info: dict[str, Any] = {
            "objective_kind": CONVEX_METHODS[self.method],
            "inaccurate": inaccurate,
            "residual": res,
            "residual_solver": res_solver,
            "polish_step": step,
            "solve_time": solve_time,
            "n_components": int(dv.size),
            "condition_number": self.condition_number,
            "model": self,
        }
        vecs = self.system.dv_vectors(dv)
        mags = np.sqrt(np.einsum("ij,ij->i", vecs, vecs))
        active = active_mask(mags)
        self._last_active = active
        burns = self.system.scenario.burns
        if self._burn_names is None or self._burn_names[0] is not burns:  # burns never change under resolve
            self._burn_names = (burns, [b.name for b in burns])
        names = self._burn_names[1]
        info["active_burns"] = tuple(itertools.compress(names, active.tolist()))
        info["n_active"] = int(active.sum())
        if nu is not None:
            # ν is the multiplier of the scaled rows w ⊙ (B dv − rhs) = 0 in the
            # objective's units; λ = w ⊙ ν is that of B dv − rhs = 0.
            info["eq_dual"] = self.row_scale * nu
            if reduced is not None:
                self.equality.save_dual_value(nu)  # as a full solve would leave it
        if self.grid is not None:
            info["grid_count"] = self.grid.count
            if info["objective_kind"] in NORM_KINDS and "eq_dual" in info and not self.extended_by:
                ph = self.primer(info["eq_dual"], dv)
                info["primer"] = ph
                info["primer_max"] = ph.max_norm
                info["primer_max_nodes"] = ph.max_norm_nodes
                # Lawden's conditions are those of the unconstrained impulsive
                # problem; burn caps or path constraints change them.
                applicable = not self.path and not self.families.get("max_dv") and not self.families.get("bounds")
                info["lawden_ok"] = ph.ok if applicable else None
        system = self.system
        if reduced is None:
            objective = float(self.problem.objective.value)
            plan = make_plan(system, dv, self.method, objective=objective, solver=name, status=status, info=info)
            check_epoch_linearity(plan)  # solve_convex also samples the trajectory
            if self.families:  # caps and bounds: checked on the plan itself, in scenario units (paths: in solve)
                plan.info["inequality_violation"] = check_burn_limits(plan, solver=name, status=status)
            return plan
        # The fuel J(v_ref y) evaluated directly (the cvxpy expression would
        # walk all m columns); equal to problem.objective.value at this y.
        objective = float(mags.sum()) if CONVEX_METHODS[self.method] == "l2" else float(np.abs(dv).sum())
        info["resolve"] = dict(reduced.info)
        plan = make_plan(system, dv, self.method, zero_burns=self._active_set.zero_burns(system.scenario),
                         vectors=vecs, objective=objective, solver=name, status=status, info=info)
        # A re-solve's own checked states must stay where the linear model holds (a new s0 can leave it).
        check_epoch_linearity(plan)
        return plan

    def primer(self, lam, dv, *, tol: float = 1e-4, samples: int = 2001) -> PrimerHistory:
        """Primer vector and Lawden check for a solution (:func:`._primer.model_primer`, cached per model).

        Parameters
        ----------
        lam : ndarray, shape (n_rows,)
            Equality multipliers of the solution (cvxpy sign convention).
        dv : ndarray, shape (m,)
            The solved burn components, length unit/s.
        tol : float
            Allowed excess of ‖p‖ over 1.
        samples : int
            Points of the dense time grid.

        Returns
        -------
        history : PrimerHistory
            The primer vector p(t) on the samples and the burn times, its norms and the Lawden verdict.
        """
        return model_primer(self, lam, dv, tol=tol, samples=samples)

    def resolve(self, s0=None, s_c=None, *, strategy: str = "auto", **solve_options) -> Plan:
        """Re-solve with a new initial state and/or constraint values — no recompilation.

        See :func:`rpoplan.convex._resolve.resolve` (strategies ``"auto"``,
        ``"active-set"``, ``"full"``, and what ``plan.info["resolve"]`` records).

        Parameters
        ----------
        s0 : array_like, shape (6,), optional
            New LVLH initial state (length unit, length unit/s); the current one when omitted.
        s_c : array_like, shape (n_rows,), optional
            New constraint targets; the current ones when omitted.
        strategy : {"auto", "active-set", "full"}
            How to re-solve.
        **solve_options
            Passed on to :meth:`solve`.

        Returns
        -------
        plan : Plan
            The plan for the new values, ``plan.info["resolve"]`` recording how it was found.
        """
        return _resolve.resolve(self, s0, s_c, strategy=strategy, **solve_options)

    def extended(self, constraints=(), objective=None) -> "ConvexModel":
        """A model with extra cvxpy constraints and/or an extra objective term.

        The new problem shares this model's variable and parameters, so
        expressions built from :attr:`dv`, :meth:`burn_dv`, :meth:`position`,
        :attr:`s0` keep their meaning.  Its ``solve``/``resolve`` return Plans
        like this one's (the primer check is skipped: the optimality
        conditions of the extended problem are the user's).

        Parameters
        ----------
        constraints : sequence of cvxpy.Constraint
        objective : cvxpy.Expression, optional
            Added to the fuel (scalar, convex, in the fuel's units).

        Returns
        -------
        model : ConvexModel
            The extended model; this one is unchanged.
        """
        cons = list(constraints)
        obj = self.problem.objective.args[0] + (objective if objective is not None else 0)
        problem = cp.Problem(cp.Minimize(obj), list(self.problem.constraints) + cons)
        fam = dict(self.families)
        if cons:
            fam["user constraints"] = cons
        ext = dict(self.extended_by)
        ext.update({"constraints": cons, "objective": objective})
        return dataclasses.replace(self, problem=problem, families=fam, extended_by=ext,
                                   path_epochs=dict(self.path_epochs))

    # ------------------------------------------------------------------ internals
    def _quadratic_only(self) -> bool:
        return not any(isinstance(c, cp.constraints.SOC) for c in self.problem.constraints) and \
            CONVEX_METHODS[self.method] != "l2" and not self.families.get("max_dv") and \
            not any(p.kind == "cone" for p in self.path)
