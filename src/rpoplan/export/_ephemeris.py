"""A plan's chaser and target as inertial (GCRF) ephemerides, one coast arc at a time.

Two sources (``source``):

* ``"truth"`` (default): the plan flown in the two-body truth model (:mod:`rpoplan.verify`) from the
  chaser's inertial state, impulses applied as the truth model applies them in the scenario's
  ``relative_frame``; the ephemeris a mission tool would reproduce by propagating the OPM.
* ``"model"``: the relative model's trajectory (CW or YA), each LVLH state mapped to inertial about
  the target's two-body orbit — the plan's own states, not a physical trajectory.

The arcs break at every burn: an arc ends with the pre-burn state and the next begins with the
post-burn state at the same epoch, so no reader interpolates across an impulse.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._errors import ScenarioError
from .._units import LENGTH_UNITS
from ..dynamics import propagate
from ..plans import horizon_end
from ..verify import TruthModel, lvc_to_inertial, target_state
from ..verify._frames import orbit_of
from ..verify._verify import truth_start

__all__ = ["SOURCES", "Arc", "Ephemerides", "ephemerides", "MAX_EPHEMERIS_LINES"]

#: Accepted values of ``source``.
SOURCES = ("truth", "model")

#: Most ephemeris lines (per object) an export writes: a step far below the span is refused, not written
#: for hours (1e5 lines of 60 s are 69 days).
MAX_EPHEMERIS_LINES = 100_000


@dataclass(frozen=True, eq=False)
class Arc:
    """One coast arc of the chaser: times (s from the epoch), GCRF states (km, km/s), LVLH states (length unit)."""

    times: np.ndarray
    inertial: np.ndarray
    lvlh: np.ndarray


@dataclass(frozen=True, eq=False)
class Ephemerides:
    """The chaser's arcs, the target over the whole span, and the impulses.

    Attributes
    ----------
    arcs : list of Arc
    target_times : ndarray
    target : ndarray, shape (n, 6)
        The target's GCRF states, km and km/s.
    dv_inertial : ndarray, shape (burns, 3)
        Each impulse in GCRF, km/s: v(t_k+) − v(t_k−) of the chaser.
    pre_burn : ndarray, shape (burns, 6)
        The chaser's GCRF state just before each burn, km and km/s.
    source : str
    frame : str
        The LVLH form of the states and of the impulses (the scenario's relative_frame).
    model : str
        The plan's relative-dynamics model (``cw``, ``yamanaka-ankersen``).
    """

    arcs: list
    target_times: np.ndarray
    target: np.ndarray
    dv_inertial: np.ndarray
    pre_burn: np.ndarray
    source: str
    frame: str
    model: str = ""


def _grid(a: float, b: float, step: float) -> np.ndarray:
    n = int(np.ceil((b - a) / step - 1e-9))
    return np.unique(np.concatenate([a + step * np.arange(n), [b]])) if b > a else np.array([a])


def _rotate(Q: np.ndarray, X: np.ndarray) -> np.ndarray:
    out = np.empty_like(X)
    out[..., 0:3] = X[..., 0:3] @ Q.T
    out[..., 3:6] = X[..., 3:6] @ Q.T
    return out


def ephemerides(plan, step: float = 60.0, source: str = "truth", tail: float | None = None) -> Ephemerides:
    """Sample a plan's chaser (per coast arc) and target as GCRF ephemerides.

    Parameters
    ----------
    plan : rpoplan.Plan
        A plan of a scenario built from absolute orbits (``scenario.orbits`` with a chaser).
    step : float
        Sampling step, s (each arc also has its two ends).
    source : {"truth", "model"}
    tail : float, optional
        Coast after a burn at the plan's last epoch (s; default half the target's period), so the final
        post-burn state has an arc of its own.

    Returns
    -------
    Ephemerides
    """
    sc = plan.scenario
    o = sc.orbits
    if o is None or o.chaser is None:
        raise ScenarioError("an inertial ephemeris needs the scenario's absolute orbits: an epoch, the [target]'s"
                            " orbit (elements, state or tle) and a [chaser]", field="chaser")
    if source not in SOURCES:
        raise ScenarioError(f"unknown source {source!r}; use 'truth' (two-body) or 'model' (the relative model"
                            " mapped to inertial)", field="source")
    if not (isinstance(step, (int, float)) and np.isfinite(step) and step > 0):
        raise ScenarioError(f"the step must be a positive number of seconds, got {step!r}", field="step")
    k = LENGTH_UNITS[sc.length_unit]
    frame = o.relative_frame
    orbit = orbit_of(sc)
    Q = o.plane_axes
    t0 = sc.t0
    t_end = horizon_end(sc)
    if plan.burns and plan.burns[-1].time >= t_end:
        t_end += 0.5 * sc.target.period if tail is None else float(tail)
    if (t_end - t0) / step > MAX_EPHEMERIS_LINES:
        raise ScenarioError(f"a step of {step:g} s over {t_end - t0:g} s gives more than {MAX_EPHEMERIS_LINES} lines;"
                            " give a larger step", field="step")
    bt = [b.time for b in plan.burns]
    dv = np.array([b.dv for b in plan.burns], dtype=float).reshape(-1, 3)
    edges = sorted({t0, t_end, *[t for t in bt if t0 < t < t_end]})
    truth = TruthModel.from_scenario(sc, frame=frame) if source == "truth" else None
    start = truth_start(sc, truth) if truth is not None else None

    def states(times, upto):
        """(LVLH in the length unit, inertial plane-frame m) with the burns at or before ``upto``."""
        sel = [i for i, t in enumerate(bt) if t <= upto]
        if truth is not None:
            tr = truth.propagate(t0, start, times, [bt[i] for i in sel], dv[sel] * k)
            return tr.states / k, target_state(orbit, times) + tr.relative
        s = propagate(sc.model, t0, sc.s0, times, [bt[i] for i in sel], list(dv[sel]))
        return s, lvc_to_inertial(orbit, times, s * k, frame)

    arcs = []
    for a, b in zip(edges[:-1], edges[1:]):
        times = _grid(a, b, step)
        # The last point of an arc is the pre-burn state: only burns up to the arc's start act on it.
        lv, X = states(times[:-1], a) if len(times) > 1 else (np.empty((0, 6)), np.empty((0, 6)))
        lv_end, X_end = states(np.array([b]), np.nextafter(b, -np.inf))
        lv, X = np.vstack([lv, lv_end]), np.vstack([X, X_end])
        arcs.append(Arc(times=times, inertial=_rotate(Q, X) / 1000.0, lvlh=lv))
    pre, post = [], []
    for t in bt:
        _, Xm = states(np.array([t]), np.nextafter(t, -np.inf))
        _, Xp = states(np.array([t]), t)
        pre.append(_rotate(Q, Xm[0]) / 1000.0)
        post.append(_rotate(Q, Xp[0]) / 1000.0)
    pre_a = np.array(pre).reshape(-1, 6)
    dvi = (np.array(post).reshape(-1, 6) - pre_a)[:, 3:6]
    if truth is not None:
        # The exact impulse (not a difference of 7.7-km/s velocities): the truth model's axes at the burn.
        from ..verify import impulse_axes

        for i, t in enumerate(bt):
            Xp = np.concatenate([Q.T @ pre_a[i, :3], Q.T @ pre_a[i, 3:]]) * 1000.0
            dvi[i] = Q @ (impulse_axes(orbit, t, Xp, frame) @ (dv[i] * k)) / 1000.0
    tt = _grid(t0, t_end, step)
    T = _rotate(Q, target_state(orbit, tt)) / 1000.0
    return Ephemerides(arcs=arcs, target_times=tt, target=T, dv_inertial=dvi, pre_burn=pre_a, source=source,
                       frame=frame, model=sc.model.name)
