"""Path constraints of a scenario as cvxpy constraints at their epochs."""

from __future__ import annotations

import math

import cvxpy as cp
import numpy as np

from ..assembly import position_maps
from ..scenario import Scenario

__all__ = ["path_family", "path_constraints", "scaled_position"]


def scaled_position(pa, pb, nb: float, s0, y, v_ref: float, sig: float | None = None):
    """σ (pa s0 + pb Δv) as cvxpy with Δv = v_ref y, and σ: rows of unit norm in y like the equality rows.

    Parameters
    ----------
    pa, pb : ndarray
        The rows' maps of the initial state and of the burn components.
    nb : float
        ``‖pb‖``, > 0 unless ``sig`` is given.
    s0, y : cvxpy.Parameter, cvxpy.Variable
        The model's initial state and scaled burn components.
    v_ref : float
        The speed scale of y.
    sig : float, optional
        The scale; default ``1 / (nb v_ref)``.

    Returns
    -------
    sig : float
    rows : cvxpy.Expression
    """
    if sig is None:
        sig = 1.0 / (nb * v_ref)
    return sig, (sig * pa) @ s0 + (sig * v_ref * pb) @ y


def path_family(p) -> str:
    return f"path {p.label} ({p.kind})"


def path_constraints(sc: Scenario, p, epochs, s0, y, v_ref: float) -> list:
    """cvxpy constraints of a path constraint at ``epochs``: g(r(t_j)) ≤ 0 with r = Pa s0 + Pb dv.

    Each epoch's rows are scaled to unit norm like the equality rows; an epoch
    before every burn has a fixed position and is scaled by it.
    """
    Pa, Pb = position_maps(sc, epochs)
    out = []
    for pa, pb in zip(Pa, Pb):
        nb = float(np.linalg.norm(pb))
        fixed = None if nb > 0 else 1.0 / max(float(np.linalg.norm(pa @ sc.s0)), 1.0)
        sig, rho = scaled_position(pa, pb, nb, s0, y, v_ref, fixed)  # σ r(t)
        if p.kind == "cone":
            out.append(cp.SOC(p.axis @ rho, math.cos(p.half_angle) * rho))
        elif p.kind == "keep_out":
            out.append(p.normal @ rho >= sig * p.offset)
        else:
            if p.lower is not None:
                out.append(rho >= sig * p.lower)
            if p.upper is not None:
                out.append(rho <= sig * p.upper)
    return out
