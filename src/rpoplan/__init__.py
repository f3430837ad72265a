"""rpoplan — spacecraft rendezvous maneuver planning with linear relative-motion models.

The public surface is curated here (the layers are in docs/architecture.md).
The exact-targeting path (scenario, assembly, exact solve, gains) imports only
numpy; the other public subpackages and modules (backends, convex, glideslope,
lincov, solvers, verify, export, sweep, plotting, report, reference, cli) load
on first use so that ``import rpoplan`` and the ``rpoplan solve`` command stay light.
"""

from __future__ import annotations

from .assembly import LinearSystem, assemble
from ._errors import (
    ConvergenceError,
    CrossCheckError,
    InfeasibleError,
    NotSquareError,
    RpoplanError,
    ScenarioError,
    SolverError,
    SolverNotFound,
    UncontrollableError,
)
from .assembly import Controllability, IllConditionedWarning, controllability
from .exact import solve_exact
from .plans import LinearityWarning, PlanCheckError
from .plans import BurnResult, ConstraintResult, Plan, Trajectory
from .scenario import Burn, Constraint, Scenario, Target, load_scenario
from .dynamics import cw_stm, propagate, pva, system_matrix
from ._methods import METHODS
from ._solve import solve
from ._version import __version__
from ._lazy import lazy_getattr

# Heavy layers, imported on first attribute access (PEP 562): "." is the submodule of that name.
# orbits and safety are imported by the scenario layer; their entries keep them reachable regardless.
_LAZY = {**dict.fromkeys(("orbits", "safety", "backends", "convex", "glideslope", "lincov", "solvers", "verify",
                          "export", "sweep", "plotting", "report", "reference", "cli"), "."),
         **dict.fromkeys(("ExactGains", "precompute_gains"), ".exact")}
__getattr__ = lazy_getattr(__name__, _LAZY)


__all__ = [
    "Burn",
    "BurnResult",
    "Constraint",
    "ConstraintResult",
    "ConvergenceError",
    "Controllability",
    "CrossCheckError",
    "ExactGains",
    "IllConditionedWarning",
    "InfeasibleError",
    "LinearSystem",
    "LinearityWarning",
    "METHODS",
    "NotSquareError",
    "Plan",
    "PlanCheckError",
    "RpoplanError",
    "Scenario",
    "ScenarioError",
    "SolverError",
    "SolverNotFound",
    "Target",
    "Trajectory",
    "UncontrollableError",
    "assemble",
    "controllability",
    "cw_stm",
    "load_scenario",
    "precompute_gains",
    "propagate",
    "pva",
    "solve",
    "solve_exact",
    "system_matrix",
]
