"""Assembly of the MM_CW_TGT linear system ``s_c = A s0 + B dv``.

Follows Dannemiller (2011), "General Pattern" (with item 6 corrected, see
docs/errata.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..scenario import AXES, Scenario

__all__ = ["LinearSystem", "assemble", "burn_influence", "influence"]


@dataclass(frozen=True, eq=False)
class LinearSystem:
    """The linear system ``s_c = A · s0 + B · dv`` of a scenario (Dannemiller eq. 7).

    Attributes
    ----------
    A : ndarray, shape (n, 6)
        Effect of the initial state ``s(t0−)`` on the constraints.
    B : ndarray, shape (n, m)
        Effect of the selected burn components on the constraints.
    s_c : ndarray, shape (n,)
        Constraint right-hand sides (0 for elevation rows).
    row_labels : tuple of str
        Constraint labels, e.g. ``z@NSR``.
    col_labels : tuple of str
        Burn-component labels, e.g. ``NSR.x``.
    col_burn : ndarray of int, shape (m,)
        Index of the burn of each column.
    col_axis : ndarray of int, shape (m,)
        Axis (0, 1, 2) of each column.
    scenario : Scenario
    """

    A: np.ndarray
    B: np.ndarray
    s_c: np.ndarray
    row_labels: tuple[str, ...]
    col_labels: tuple[str, ...]
    col_burn: np.ndarray
    col_axis: np.ndarray
    scenario: Scenario

    @property
    def shape(self) -> tuple[int, int]:
        """(number of constraints, number of burn components)."""
        return self.B.shape

    @property
    def is_square(self) -> bool:
        return self.B.shape[0] == self.B.shape[1]

    def with_scenario(self, scenario, s_c) -> "LinearSystem":
        """The same A and B for a scenario with another initial state and/or targets ``s_c`` (a re-solve).

        The epochs, rows and burns must be the scenario's own (the caller's promise: A and B are kept, with
        the memoised diagnosis and influence, which depend on them only).  A field copy, not
        ``dataclasses.replace``, which re-reads the fields on every call (a sweep re-solves thousands of times).

        Parameters
        ----------
        scenario : Scenario
            The scenario with the same epochs, rows and burns.
        s_c : ndarray, shape (n_rows,)
            Its constraint targets.

        Returns
        -------
        system : LinearSystem
            A new system sharing this one's A, B and memoised facts.
        """
        new = object.__new__(LinearSystem)
        new.__dict__.update(self.__dict__, scenario=scenario, s_c=s_c)
        return new

    def rhs(self, s0=None) -> np.ndarray:
        """``s_c − A s0``: what the burns must supply (``s0`` defaults to the scenario's).

        Parameters
        ----------
        s0 : array_like, shape (6,), optional
            LVLH initial state (length unit, length unit/s); the scenario's when omitted.

        Returns
        -------
        rhs : ndarray, shape (n_rows,)
            ``s_c − A s0``, in each row's units.
        """
        s0 = self.scenario.s0 if s0 is None else np.asarray(s0, dtype=float)
        return self.s_c - self.A @ s0

    def residual(self, dv, s0=None) -> np.ndarray:
        """``A s0 + B dv − s_c`` for a component vector ``dv`` (shape (m,)).

        Parameters
        ----------
        dv : array_like, shape (m,)
            Burn components, length unit/s, in the order of ``col_labels``.
        s0 : array_like, shape (6,), optional
            LVLH initial state; the scenario's when omitted.

        Returns
        -------
        residual : ndarray, shape (n_rows,)
            ``A s0 + B dv − s_c``, in each row's units (0 for an exact plan).
        """
        return self.B @ np.asarray(dv, dtype=float) - self.rhs(s0)

    def dv_vectors(self, dv) -> np.ndarray:
        """Scatter a component vector into per-burn Δv vectors, shape (n_burns, 3).

        Parameters
        ----------
        dv : array_like, shape (m,)
            Burn components, length unit/s, in the order of ``col_labels``.

        Returns
        -------
        vectors : ndarray, shape (n_burns, 3)
            Each burn's LVLH Δv, length unit/s; components a burn does not select are 0.
        """
        out = np.zeros((len(self.scenario.burns), 3))
        out[self.col_burn, self.col_axis] = np.asarray(dv, dtype=float)
        return out

    def table(self, which: str = "B", scale: float = 1e-4, decimals: int = 4) -> str:
        """Labelled text table of ``A`` or ``B`` times ``scale`` (the paper prints ×10⁻⁴).

        Parameters
        ----------
        which : {"A", "B"}
            The matrix to print.
        scale : float
            Factor applied to every entry.
        decimals : int
            Digits after the decimal point.

        Returns
        -------
        text : str
            A header of column labels (burn components for B, state components for A), then one line per
            constraint row headed by its label.
        """
        M = {"A": self.A, "B": self.B}[which] * scale
        cols = list(self.col_labels) if which == "B" else ["x", "y", "z", "xdot", "ydot", "zdot"]
        w = max(10, decimals + 6, *(len(c) + 1 for c in cols))
        lw = max(len(r) for r in self.row_labels) + 1
        lines = [" " * lw + "".join(c.rjust(w) for c in cols)]
        for lab, row in zip(self.row_labels, M):
            lines.append(lab.ljust(lw) + "".join(f"{v:{w}.{decimals}f}" for v in row))
        return "\n".join(lines)


def influence(scenario: Scenario, times) -> np.ndarray:
    """The effect of a unit velocity change at each of ``times`` on each constraint: (n, k, 3).

    ``E[i, j, :] = c_i · C(t_i − t_j)[:, 3:6]`` for ``t_j ≤ t_i``, else 0
    (Dannemiller, General Pattern, items 5–6: later burns cannot affect earlier
    constraints; at equal times the post-burn state is meant, C(0) = I).  The
    columns of B are its entries at the burn times and axes; the primer vector
    is −E(t)ᵀλ at any time.

    Parameters
    ----------
    scenario : Scenario
        Gives the dynamics and the constraints (rows ``c_i`` at epochs ``t_i``).
    times : float or array_like, shape (k,)
        Absolute epochs of the velocity changes, s.

    Returns
    -------
    E : ndarray, shape (n, k, 3)
        Change of constraint quantity i per unit Δv along x, y, z at ``times[j]``
        (row unit per length unit/s: s for position and elevation rows, 1 for velocity rows,
        1/s for acceleration rows); shape (0, k, 3) without constraints.
    """
    cons = scenario.constraints
    times = np.atleast_1d(np.asarray(times, dtype=float))
    if not cons:
        return np.zeros((0, times.size, 3))
    rows = np.array([c.row for c in cons])  # (n, 6)
    tc = np.array([c.time for c in cons])
    after = tc[:, None] >= times[None, :]  # (n, k)
    phi = scenario.model.stm(tc[:, None], np.where(after, times[None, :], tc[:, None]))[..., 3:6]  # (n, k, 6, 3)
    eff = np.einsum("ij,ikjl->ikl", rows, phi)  # c_i · Φ(t_i, t_k)[:, 3:6]
    eff[~after] = 0.0
    return eff


def assemble(scenario: Scenario) -> LinearSystem:
    """Form ``s_c = A s0 + B dv`` for a scenario (Dannemiller, General Pattern).

    Row i belongs to constraint i, a linear functional ``c_i`` on the
    post-event state at ``t_i``; column j to component ``a_j`` of the burn at
    ``t_j``::

        A[i, :] = c_i · C(t_i − t0)                                  (item 5)
        B[i, j] = c_i · C(t_i − t_j)[:, 3 + a_j]   if t_j ≤ t_i,  else 0  (item 6)

    ``t_j ≤ t_i`` includes equality: a constraint at a burn's time applies to
    the post-burn state (C(0) = I, so the burn adds its Δv directly).
    Acceleration rows use ``c_i = PVA`` row (eq. 10–11), elevation rows the
    form of :func:`rpoplan.scenario.elevation_row` (eq. 15).

    All transition matrices are computed in one vectorised call.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    system : LinearSystem
        A (n, 6), B (n, m) and s_c (n,), read-only, for n constraints and m
        selected burn components (columns in burn order, then axis order), in
        the scenario's length unit and seconds.
    """
    sc = scenario
    cons = sc.constraints
    n = len(cons)
    col_burn, col_axis, col_labels = [], [], []
    for k, b in enumerate(sc.burns):
        for a in b.components:
            col_burn.append(k)
            col_axis.append(a)
            col_labels.append(f"{b.name}.{AXES[a]}")
    m = len(col_labels)
    col_burn_a = np.array(col_burn, dtype=int)
    col_axis_a = np.array(col_axis, dtype=int)
    if n == 0:
        A = np.zeros((0, 6))
        B = np.zeros((0, m))
    else:
        rows = np.array([c.row for c in cons])  # (n, 6)
        tc = np.array([c.time for c in cons])
        A = np.einsum("ij,ijk->ik", rows, sc.model.stm(tc, sc.t0))
        B = np.zeros((n, m))
    eff = _burn_influence(sc)  # kept with the system (burn_influence)
    if n and m:
        B = eff[:, col_burn_a, col_axis_a]
    s_c = np.array([c.value for c in cons], dtype=float)
    for arr in (A, B, s_c):
        arr.setflags(write=False)
    system = LinearSystem(
        A=A,
        B=B,
        s_c=s_c,
        row_labels=tuple(c.label for c in cons),
        col_labels=tuple(col_labels),
        col_burn=col_burn_a,
        col_axis=col_axis_a,
        scenario=sc,
    )
    system.__dict__["_influence"] = eff
    return system


def burn_influence(system: LinearSystem) -> np.ndarray:
    """:func:`influence` of the system's scenario at its burn epochs, formed once (by :func:`assemble`, whose
    B is its columns at the selected axes).

    Parameters
    ----------
    system : LinearSystem

    Returns
    -------
    E : ndarray, shape (n, n_burns, 3)
        Read-only; ``E[i, k, a]`` is constraint i's change per unit Δv along axis a at burn k.
    """
    E = system.__dict__.get("_influence")
    if E is None:
        E = system.__dict__["_influence"] = _burn_influence(system.scenario)
    return E


def _burn_influence(sc: Scenario) -> np.ndarray:
    """:func:`influence` at the scenario's burn epochs (n, n_burns, 3), read-only."""
    n, k = len(sc.constraints), len(sc.burns)
    E = influence(sc, [b.time for b in sc.burns]) if n and k else np.zeros((n, k, 3))
    E.setflags(write=False)
    return E
