"""Which numerical back-ends are reachable here, and for which problem classes.

In the style of qpsolvers' ``available_solvers``: the lists are filled by
asking cvxpy and qpsolvers what they can import, when first needed (never at
``import rpoplan``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from .._errors import SolverNotFound

__all__ = [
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
]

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
    def first_order(self) -> bool:
        return self.name in FIRST_ORDER

    @property
    def needs_positive_definite(self) -> bool:
        """True for a qpsolvers back-end that rejects a semidefinite P (see :data:`PD_ONLY`)."""
        return self.interface == "qpsolvers" and self.name in PD_ONLY

    def accepts(self, problem_class: str) -> bool:
        return problem_class in self.classes


@functools.cache
def conic_backends() -> tuple[Backend, ...]:
    """cvxpy back-ends installed here that take at least one of our problem classes."""
    import cvxpy as cp

    out = []
    for name in cp.installed_solvers():
        if name in _CVXPY_CLASSES:
            out.append(Backend(name, "cvxpy", _CVXPY_CLASSES[name]))
    return tuple(out)


@functools.cache
def qp_backends() -> tuple[Backend, ...]:
    """qpsolvers back-ends installed here (all take QPs; LPs as QPs with P = 0 where allowed)."""
    import qpsolvers

    return tuple(Backend(name, "qpsolvers", ("QP",)) for name in sorted(qpsolvers.available_solvers))


def available_backends(problem_class: str | None = None, interface: str | None = None) -> list[Backend]:
    """Installed back-ends, optionally only those for a problem class and/or interface."""
    out = []
    if interface in (None, "cvxpy"):
        out += conic_backends()
    if interface in (None, "qpsolvers"):
        out += qp_backends()
    if problem_class is not None:
        out = [b for b in out if b.accepts(problem_class)]
    return out


def get_backend(name: str, interface: str = "cvxpy") -> Backend:
    """The installed back-end called ``name`` (case-insensitive) or :class:`SolverNotFound`."""
    pool = available_backends(interface=interface)
    for b in pool:
        if b.name.lower() == name.lower():
            return b
    hint = INSTALL_HINTS.get(name.lower(), "")
    hint = f"{hint} or pip install 'rpoplan[solvers]'" if hint else "pip install 'rpoplan[solvers]'"
    raise SolverNotFound(name, [b.name for b in pool], hint)


def available_solvers() -> dict[str, list[str]]:
    """``{"cvxpy": [...], "qpsolvers": [...]}``: the installed back-ends' names per interface."""
    return {"cvxpy": [b.name for b in conic_backends()], "qpsolvers": [b.name for b in qp_backends()]}
