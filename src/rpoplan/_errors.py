"""Exception hierarchy of rpoplan.

Every error rpoplan raises derives from :class:`RpoplanError`; each subclass
also inherits the builtin exception a Python user would expect to catch
(``ValueError`` for bad input, ``ImportError`` for a missing back-end), so
``except ValueError`` keeps working.  Messages name the field, the offending
value and the fix.
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = [
    "RpoplanError",
    "ScenarioError",
    "NotSquareError",
    "UncontrollableError",
    "SolverError",
    "SolverNotFound",
    "MissingDependency",
    "InfeasibleError",
    "ConvergenceError",
    "CrossCheckError",
    "OutputPathError",
    "suggest",
]


class RpoplanError(Exception):
    """Root of every error raised by rpoplan."""


class ScenarioError(RpoplanError, ValueError):
    """A scenario (file or object) is malformed.

    Parameters
    ----------
    message : str
        What is wrong and how to fix it.
    field : str, optional
        Dotted path of the offending field, e.g. ``burn[2].components``.
    source : str, optional
        File the scenario came from.
    """

    def __init__(self, message: str, *, field: str | None = None, source: str | None = None):
        self.field = field
        self.source = source
        self.message = message
        super().__init__(self._render())

    def _render(self) -> str:
        where = ""
        if self.source:
            where += f"{self.source}: "
        if self.field:
            where += f"{self.field}: "
        return where + self.message

    def with_source(self, source: str) -> "ScenarioError":
        """Return a copy of this error that names the file it came from.

        Parameters
        ----------
        source : str
            The file the scenario came from.

        Returns
        -------
        error : ScenarioError
            A new error with this one's message and field and ``source``.
        """
        return ScenarioError(self.message, field=self.field, source=source)


class NotSquareError(RpoplanError, ValueError):
    """The exact method needs as many burn components as constraints."""

    def __init__(self, n_constraints: int, n_components: int):
        self.n_constraints = n_constraints
        self.n_components = n_components
        if n_components > n_constraints:
            hint = (
                "the plan is over-actuated: use a least-fuel method "
                "(--method min-fuel, or rpoplan.solve(scenario, method='min-fuel')) or remove burn components"
            )
        else:
            hint = "the plan is under-actuated: add burn components or remove constraints"
        super().__init__(
            f"exact targeting needs a square system, but the scenario has "
            f"{n_constraints} constraint(s) and {n_components} burn component(s); {hint}"
        )


class UncontrollableError(RpoplanError, ValueError):
    """The constraints cannot be met by the selected burn components.

    Judged in physical scale (:mod:`rpoplan.assembly._conditioning`): B in units of the
    orbit rate, no row normalisation.

    Attributes
    ----------
    condition_number : float
        Physical condition number of B (σ_max/σ_n of the nondimensional B).
    conflicting_constraints : list of list of str
        Groups of constraint labels spanning the (numerically) left null space
        of B: the burns cannot change each group independently.
    idle_components : list of str
        Burn components whose column of B is (numerically) zero.
    reasons : list of str
        Timings that explain it (whole numbers of half revolutions, coincident epochs).
    """

    def __init__(
        self,
        condition_number: float,
        conflicting_constraints: list[list[str]],
        idle_components: list[str],
        *,
        reasons: list[str] | None = None,
        max_condition: float | None = None,
    ):
        self.condition_number = condition_number
        self.conflicting_constraints = conflicting_constraints
        self.idle_components = idle_components
        self.reasons = list(reasons or [])
        limit = f" (limit {max_condition:.0e})" if max_condition else ""
        kind = "singular" if condition_number > 1e15 else "too ill-conditioned to solve"
        parts = [f"the scenario is uncontrollable: B is {kind}, physical condition number"
                 f" {condition_number:.3g}{limit}"]
        if conflicting_constraints:
            groups = "; ".join("{" + ", ".join(g) + "}" for g in conflicting_constraints)
            parts.append(f"the burns cannot change these constraints (independently): {groups}")
        if self.reasons:
            parts.append("because " + "; ".join(self.reasons))
        if idle_components:
            parts.append("these burn components affect no constraint: " + ", ".join(idle_components))
        parts.append("change burn components or burn times (avoid whole numbers of half revolutions n·π/ω between"
                     " a burn and the constraints it must reach, and near-coincident epochs), or remove a constraint"
                     " of each group")
        super().__init__("; ".join(parts))


class SolverError(RpoplanError, RuntimeError):
    """A numerical back-end did not return an optimal solution.

    Attributes
    ----------
    solver : str
        Back-end name.
    status : str
        The back-end's own status string.
    """

    def __init__(self, message: str, *, solver: str | None = None, status: str | None = None):
        self.solver = solver
        self.status = status
        super().__init__(message)


class InfeasibleError(SolverError, ValueError):
    """The back-end reports the problem infeasible."""


class SolverNotFound(RpoplanError, ImportError):
    """A requested back-end is not installed or unknown."""

    def __init__(self, name: str, available: Iterable[str], install_hint: str | None = None):
        self.name = name
        self.available = sorted(available)
        hint = install_hint or "pip install 'rpoplan[solvers]'"
        super().__init__(
            f"solver {name!r} is not available; installed: {', '.join(self.available) or 'none'}"
            f" (to get more: {hint})"
        )


class MissingDependency(RpoplanError, ImportError):
    """An optional package a feature needs is not installed; the message says how to install it."""

    def __init__(self, feature: str, package: str, extra: str | None = None):
        self.feature, self.package = feature, package
        how = f"pip install 'rpoplan[{extra}]'" if extra else f"pip install {package}"
        super().__init__(f"{feature} needs {package}, which is optional and not installed: {how}")


class ConvergenceError(RpoplanError, RuntimeError):
    """An iterative method did not converge.

    Attributes
    ----------
    history : list
        Whatever the method recorded per iteration (e.g. residual norms).
    """

    def __init__(self, message: str, history: list | None = None):
        self.history = list(history or [])
        super().__init__(message)


class CrossCheckError(RpoplanError, RuntimeError):
    """Two independent computations of one quantity disagree beyond what theory allows.

    Attributes
    ----------
    suspect : str
        Which side the evidence points at (e.g. ``"closed form"``, ``"QP"``).
    measured, allowed : float
        The disagreement and the bound it broke.
    """

    def __init__(self, message: str, *, suspect: str, measured: float, allowed: float):
        self.suspect, self.measured, self.allowed = suspect, measured, allowed
        super().__init__(message)


class OutputPathError(RpoplanError, ValueError):
    """An output file cannot be written where the user asked.

    Attributes
    ----------
    path : str
        The path as given.
    field : str or None
        What gave the path, set by a caller that knows it; the message then starts with it.
    """

    def __init__(self, message: str, *, path: str, field: str | None = None):
        self.message = message
        self.path = path
        self.field = field
        super().__init__(f"{field}: {message}" if field else message)


#: Names users type for rpoplan's keys (other tools' conventions): checked before spelling distance,
#: so that ``vx`` suggests ``xdot`` rather than ``x``.
ALIASES = {
    **{f"v{a}": f"{a}dot" for a in "xyz"},
    **{f"{a}_dot": f"{a}dot" for a in "xyz"},
    **{f"{a}d": f"{a}dot" for a in "xyz"},
    **{f"d{a}": f"{a}dot" for a in "xyz"},
    **{f"a{a}": f"{a}ddot" for a in "xyz"},
    **{f"{a}_ddot": f"{a}ddot" for a in "xyz"},
    **{f"{a}dd": f"{a}ddot" for a in "xyz"},
    **{f"r{a}": a for a in "xyz"},
    "elev": "elevation", "el": "elevation", "elevation_rad": "elevation", "elev_deg": "elevation_deg",
    "elevation_degrees": "elevation_deg", "omega": "mean_motion", "n": "mean_motion", "w": "mean_motion",
    "t": "time", "epoch": "time", "t0": "time", "s0": "state", "x0": "state", "initial_state": "state",
    "unit": "length_unit", "units": "length_unit", "alt": "altitude", "h": "altitude", "T": "period",
    "event": "at", "burn": "at", "dv_max": "max_dv", "maxdv": "max_dv", "axes": "components",
}


def suggest(name: str, valid: Iterable[str]) -> str:
    """Return ``" (did you mean 'x'?)"`` for the closest valid name (an alias users type first), or ``""``."""
    valid = list(valid)
    alias = ALIASES.get(name, ALIASES.get(name.lower())) if isinstance(name, str) else None
    if alias in valid:
        return f" (did you mean {alias!r}?)"
    import difflib  # only on the way to an error message

    match = difflib.get_close_matches(name, valid, n=1, cutoff=0.5)
    return f" (did you mean {match[0]!r}?)" if match else ""
