"""The one registry of back-end facts: which are reachable here, what each accepts, how to get it.

In the style of qpsolvers' ``available_solvers``: the lists are filled by
asking cvxpy and qpsolvers what they can import, when first needed (never at
``import rpoplan``).  The convex methods (:func:`resolve_cvxpy_solver`), the
glideslope QP and the cross-validation all read these facts from here.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from .._errors import SolverError, SolverNotFound

__all__ = [
    "DEFAULT_SOLVER",
    "STATUS_MESSAGES",
    "accepts_cones",
    "installed_solvers",
    "resolve_cvxpy_solver",
    "Backend",
    "conic_backends",
    "qp_backends",
    "available_backends",
    "available_solvers",
    "get_backend",
    "PROBLEM_CLASSES",
    "FIRST_ORDER",
    "PD_ONLY",
    "INSTALL_HINTS",
    "SOLVER_OPTIONS",
    "solver_options",
    "ACCURATE_QP_OPTIONS",
    "ACCURATE_QP_SOLVERS",
    "accurate_qp_solvers",
    "accurate_qp_options",
]

#: Interior-point SOCP/QP back-end used unless another is named (cvxpy's name).
DEFAULT_SOLVER = "CLARABEL"

#: Problem classes of rpoplan's formulations.
PROBLEM_CLASSES = ("LP", "QP", "SOCP")

# What each cvxpy back-end accepts among our classes.  cvxpy rewrites a QP
# objective as a second-order cone for conic solvers, so SOCP solvers take QPs.
_CVXPY_CLASSES: dict[str, tuple[str, ...]] = {
    "CLARABEL": ("LP", "QP", "SOCP"),
    "ECOS": ("LP", "QP", "SOCP"),
    "SCS": ("LP", "QP", "SOCP"),
    "CVXOPT": ("LP", "QP", "SOCP"),
    "MOSEK": ("LP", "QP", "SOCP"),
    "GUROBI": ("LP", "QP", "SOCP"),
    "QOCO": ("LP", "QP", "SOCP"),
    "OSQP": ("LP", "QP"),
    "PIQP": ("LP", "QP"),
    "PROXQP": ("LP", "QP"),
    "QPALM": ("LP", "QP"),
    "DAQP": ("LP", "QP"),
    "HIGHS": ("LP", "QP"),
    "GLPK": ("LP",),
    "SCIPY": ("LP",),
}

#: First-order (ADMM / splitting) methods: accurate to their stopping tolerances only.
FIRST_ORDER = frozenset({"SCS", "OSQP", "QPALM", "scs", "osqp", "qpalm"})

#: qpsolvers back-ends that need a positive-definite P (quadprog's dual
#: active-set method; qpsolvers' ECOS path factorises P by Cholesky).  On a QP
#: whose P is only semidefinite they are reported as skipped, with the reason.
PD_ONLY = frozenset({"quadprog", "ecos"})

#: Where each back-end comes from, for the "pip install" of SolverNotFound.
INSTALL_HINTS = {
    "clarabel": "pip install clarabel",
    "ecos": "pip install ecos",
    "scs": "pip install scs",
    "cvxopt": "pip install cvxopt",
    "osqp": "pip install osqp",
    "daqp": "pip install daqp",
    "piqp": "pip install piqp",
    "proxqp": "pip install proxsuite",
    "qpalm": "pip install qpalm",
    "quadprog": "pip install quadprog",
    "highs": "pip install highspy",
    "glpk": "pip install cvxopt (cvxpy's GLPK comes with it)",
    "scipy": "pip install scipy",
    "qoco": "pip install qoco",
    "mosek": "commercial: pip install mosek and a licence (not in rpoplan[solvers])",
    "gurobi": "commercial: pip install gurobipy and a licence (not in rpoplan[solvers])",
}


#: Settings per (interface, name) when back-ends are compared with a reference.  Interior-point
#: and active-set back-ends run at their defaults (what a user gets); first-order ones are
#: tightened, since at their defaults (eps ≈ 1e-4…1e-5) they only show how loose a default is
#: (e.g. qpsolvers' OSQP: 2e-4 objective error on the numerical example, docs/solvers.md).
SOLVER_OPTIONS: dict = {
    ("cvxpy", "scs"): {"eps_abs": 1e-8, "eps_rel": 1e-8, "max_iters": 50_000},
    ("cvxpy", "osqp"): {"eps_abs": 1e-8, "eps_rel": 1e-8, "max_iter": 50_000, "polish": True},
    ("cvxpy", "qpalm"): {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iter": 50_000},
    # cvxpy's ProxQP interface densifies P and A; its backend="sparse" path
    # fails with proxsuite 0.8 (TypeError in proxqp.sparse.QP), so it stays dense.
    ("cvxpy", "proxqp"): {"eps_abs": 1e-9, "eps_rel": 0.0, "max_iter": 50_000},
    ("qpsolvers", "scs"): {"eps_abs": 1e-8, "eps_rel": 1e-8, "max_iters": 50_000},
    ("qpsolvers", "osqp"): {"eps_abs": 1e-8, "eps_rel": 1e-8, "max_iter": 50_000, "polish": True},
    ("qpsolvers", "qpalm"): {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iter": 50_000},
    ("qpsolvers", "proxqp"): {"eps_abs": 1e-9, "eps_rel": 0.0, "max_iter": 50_000},
}

_CLARABEL_ACCURATE = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}

#: Back-ends of :func:`rpoplan.backends.solve_qp` for a sparse equality-constrained QP solved
#: beyond its discretisation error (the glideslope QP: ~1e-8 relative at N = 10⁴, so the back-end
#: must stop tighter than that), with their settings: qpsolvers' Clarabel and OSQP, and
#: ``"cvxpy"``, cvxpy with its Clarabel (Clarabel's settings).
ACCURATE_QP_OPTIONS: dict[str, dict] = {
    "clarabel": _CLARABEL_ACCURATE,
    # Only equalities: the polish step solves the KKT system exactly, the
    # ADMM iterations only need to get there.
    "osqp": {"eps_abs": 1e-9, "eps_rel": 1e-9, "polish": True, "max_iter": 200000},
    "cvxpy": _CLARABEL_ACCURATE,
}

#: The names of :data:`ACCURATE_QP_OPTIONS`, in its order.
ACCURATE_QP_SOLVERS: tuple[str, ...] = tuple(ACCURATE_QP_OPTIONS)


@dataclass(frozen=True)
class Backend:
    """A back-end reachable through one interface.

    Attributes
    ----------
    name : str
        As the interface spells it (cvxpy: upper case, qpsolvers: lower case).
    interface : {"cvxpy", "qpsolvers"}
    classes : tuple of str
        Problem classes it accepts among LP, QP, SOCP.
    """

    name: str
    interface: str
    classes: tuple[str, ...]

    @property
    def key(self) -> str:
        """``interface:name``, unique across interfaces."""
        return f"{self.interface}:{self.name}"

    @property
    def needs_positive_definite(self) -> bool:
        """True for a qpsolvers back-end that rejects a semidefinite P (see :data:`PD_ONLY`)."""
        return self.interface == "qpsolvers" and self.name in PD_ONLY

    def accepts(self, problem_class: str) -> bool:
        """True when ``problem_class`` (LP, QP or SOCP) is among :attr:`classes`.

        Parameters
        ----------
        problem_class : str
            ``"LP"``, ``"QP"`` or ``"SOCP"``.

        Returns
        -------
        bool
            The backend solves that class of problem.
        """
        return problem_class in self.classes


@functools.cache
def conic_backends() -> tuple[Backend, ...]:
    """cvxpy back-ends installed here that take at least one of our problem classes.

    Cached for the process (cvxpy is asked once).

    Returns
    -------
    backends : tuple of Backend
        ``interface="cvxpy"``, upper-case names in cvxpy's order, each with
        the classes among LP, QP, SOCP it accepts.
    """
    import cvxpy as cp

    out = []
    for name in cp.installed_solvers():
        if name in _CVXPY_CLASSES:
            out.append(Backend(name, "cvxpy", _CVXPY_CLASSES[name]))
    return tuple(out)


@functools.cache
def qp_backends() -> tuple[Backend, ...]:
    """qpsolvers back-ends installed here (all take QPs; LPs as QPs with P = 0 where allowed).

    Cached for the process (qpsolvers is asked once).

    Returns
    -------
    backends : tuple of Backend
        ``interface="qpsolvers"``, lower-case names sorted, classes ``("QP",)``.
    """
    import qpsolvers

    return tuple(Backend(name, "qpsolvers", ("QP",)) for name in sorted(qpsolvers.available_solvers))


def available_backends(problem_class: str | None = None, interface: str | None = None) -> list[Backend]:
    """Installed back-ends, optionally only those for a problem class and/or interface.

    Parameters
    ----------
    problem_class : {"LP", "QP", "SOCP"}, optional
        Keep the back-ends that accept it.
    interface : {"cvxpy", "qpsolvers"}, optional
        Keep the back-ends of one interface.

    Returns
    -------
    backends : list of Backend
        cvxpy's (:func:`conic_backends`) first, then qpsolvers' (:func:`qp_backends`).
    """
    out = []
    if interface in (None, "cvxpy"):
        out += conic_backends()
    if interface in (None, "qpsolvers"):
        out += qp_backends()
    if problem_class is not None:
        out = [b for b in out if b.accepts(problem_class)]
    return out


def get_backend(name: str, interface: str = "cvxpy") -> Backend:
    """The installed back-end called ``name`` (case-insensitive) or :class:`SolverNotFound`.

    Parameters
    ----------
    name : str
        Back-end name, any case.
    interface : {"cvxpy", "qpsolvers"}
        The interface to look in.

    Returns
    -------
    backend : Backend
        The installed back-end of that interface with that name.

    Raises
    ------
    SolverNotFound
        Not installed for that interface; the message lists the installed ones
        and how to install it.
    """
    pool = available_backends(interface=interface)
    for b in pool:
        if b.name.lower() == name.lower():
            return b
    hint = INSTALL_HINTS.get(name.lower(), "")
    hint = f"{hint} or pip install 'rpoplan[solvers]'" if hint else "pip install 'rpoplan[solvers]'"
    raise SolverNotFound(name, [b.name for b in pool], hint)


def solver_options(interface: str, name: str) -> dict:
    """A copy of the comparison settings of back-end ``name`` through ``interface``.

    Parameters
    ----------
    interface : {"cvxpy", "qpsolvers"}
    name : str
        Back-end name, any case.

    Returns
    -------
    options : dict
        The back-end's keyword options from :data:`SOLVER_OPTIONS` (a new dict;
        empty for back-ends run at their defaults).
    """
    return dict(SOLVER_OPTIONS.get((interface, name.lower()), {}))


def accurate_qp_solvers() -> list[str]:
    """The back-ends of :data:`ACCURATE_QP_SOLVERS` installed here, in its order.

    ``"cvxpy"`` is always among them (cvxpy and Clarabel are dependencies of
    rpoplan); the others when qpsolvers finds them (:func:`qp_backends`).

    Returns
    -------
    names : list of str
        Lower-case names accepted by :func:`accurate_qp_options`.
    """
    installed = {b.name for b in qp_backends()}
    return [s for s in ACCURATE_QP_SOLVERS if s == "cvxpy" or s in installed]


def accurate_qp_options(name: str) -> dict:
    """A copy of the settings of :data:`ACCURATE_QP_OPTIONS` for back-end ``name``.

    Parameters
    ----------
    name : str
        One of :data:`ACCURATE_QP_SOLVERS` (lower case).

    Returns
    -------
    options : dict
        Keyword options for :func:`rpoplan.backends.solve_qp` (a new dict).
    """
    return dict(ACCURATE_QP_OPTIONS[name])


def available_solvers() -> dict[str, list[str]]:
    """``{"cvxpy": [...], "qpsolvers": [...]}``: the installed back-ends' names per interface.

    Returns
    -------
    names : dict of str to list of str
        Interface → the names of :func:`conic_backends` (upper case) and of
        :func:`qp_backends` (lower case).
    """
    return {"cvxpy": [b.name for b in conic_backends()], "qpsolvers": [b.name for b in qp_backends()]}


def accepts_cones(name: str) -> bool:
    """True when cvxpy back-end ``name`` (any case) takes second-order cones (SOCP in its classes).

    Parameters
    ----------
    name : str
        cvxpy back-end name, any case, surrounding blanks ignored.

    Returns
    -------
    bool
        False for a QP/LP-only back-end and for a name rpoplan does not know
        (installed or not: this reads the registry, not the environment).
    """
    return "SOCP" in _CVXPY_CLASSES.get(name.strip().upper(), ())


#: cvxpy status (its string values, so nothing imports cvxpy) → what it means and what to do.
STATUS_MESSAGES = {
    "optimal_inaccurate": "the back-end stopped at a solution of reduced accuracy; "
    "try another solver (solver='CLARABEL', --solver CLARABEL) or tighter solver options",
    "infeasible": "the back-end found the problem infeasible",
    "infeasible_inaccurate": "the back-end found the problem infeasible (to reduced accuracy)",
    "unbounded": "the back-end found the problem unbounded; this should not happen for a "
    "fuel or energy objective: report it as a bug with the scenario",
    "unbounded_inaccurate": "the back-end found the problem unbounded (to reduced accuracy)",
    "user_limit": "the back-end stopped at an iteration or time limit; raise max_iter in solver_options",
    "solver_error": "the back-end failed; try another solver (CLARABEL, ECOS, SCS)",
}


_INSTALLED: tuple[str, ...] | None = None


def installed_solvers() -> list[str]:
    """cvxpy back-ends installed in this environment (cvxpy's names).

    Cached after the first call: cvxpy probes every back-end by importing it,
    which a re-solve should not pay each time.

    Returns
    -------
    names : list of str
        cvxpy's upper-case names, sorted (a new list on every call).
    """
    global _INSTALLED
    if _INSTALLED is None:
        import cvxpy as cp

        _INSTALLED = tuple(sorted(cp.installed_solvers()))
    return list(_INSTALLED)


def resolve_cvxpy_solver(name: str | None, *, quadratic_only: bool) -> str:
    """Map a user's solver name to cvxpy's, checking it is installed and suitable.

    Parameters
    ----------
    name : str or None
        Back-end name in any case; ``None`` gives :data:`DEFAULT_SOLVER`.
    quadratic_only : bool
        True when the problem has no second-order cone (a QP or LP), so a
        QP-only back-end such as OSQP may be used.

    Returns
    -------
    name : str
        cvxpy's (upper-case) name of an installed back-end suited to the problem.

    Raises
    ------
    SolverNotFound
        The name is unknown or not installed; the message lists the installed ones.
    SolverError
        A QP-only back-end was asked for a problem with cones.
    """
    if name is None:
        name = DEFAULT_SOLVER
    if not isinstance(name, str):
        raise SolverNotFound(repr(name), installed_solvers())
    key = name.strip().upper()
    avail = installed_solvers()
    if key not in avail:
        raise SolverNotFound(name, avail)
    if not quadratic_only and not accepts_cones(key):
        raise SolverError(
            f"{key} solves quadratic programs only, but this problem has second-order cones "
            "(the min-fuel objective Σ‖Δv‖₂, a max_dv or an approach cone); use method 'min-energy' "
            "(--method min-energy) or 'min-fuel-l1' without max_dv/cone constraints, or choose CLARABEL, ECOS or SCS",
            solver=key,
            status=None,
        )
    return key


