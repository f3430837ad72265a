"""Truth model: a chaser in two-body (central gravity) motion about a circular or elliptic target.

The chaser obeys r̈_c = −μ r_c/|r_c|³; the target's orbit is known in closed
form (:func:`rpoplan.verify._frames.target_state`; an elliptic target through
Kepler's equation, solved at each right-hand-side call by Newton's method from
the previous call's eccentric anomaly, with the bracketed vectorised solver of
:mod:`rpoplan.dynamics._kepler` as the fallback).  The integrated
variable is the chaser's position relative to the target in inertial
components, ρ = r_c − r_t (Encke's formulation): the physics is exactly two-body
but the tolerances act on the relative state, which is what the constraints
measure.  The differential gravity is evaluated without cancellation
(Battin, *An Introduction to the Mathematics and Methods of Astrodynamics*,
1999, §8.3)::

    ρ̈ = −μ r_c/|r_c|³ + μ r_t/R³ = −μ/|r_c|³ (ρ − f r_t),
    q = (2 r_t·ρ + ρ·ρ)/R²,   |r_c|² = R² (1 + q),   f = (1 + q)^{3/2} − 1 = expm1(1.5 log1p q),

with R = |r_t(t)|.

Integration: :func:`scipy.integrate.solve_ivp`, DOP853 (8th order), relative
tolerance 1e-13, absolute 1e-10 m and 1e-13 m/s by default (the paper's
example then agrees with a Kepler's-equation solution to ~2.5e-6 m after
5.7 h); each coast arc ends exactly at the next burn.  Impulses are applied in the frame of
:func:`rpoplan.verify._frames.impulse_axes`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .._errors import ConvergenceError, ScenarioError
from ..dynamics._kepler import eccentric_from_mean
from ..orbits._frames import basis_to_lvc, lvc_to_basis
from ._forces import Perturbations, frame_of, rotation_to_inertial
from ._frames import (
    CircularOrbit,
    KeplerOrbit,
    _basis,
    _geometry,
    _impulse_basis,
    _lvc_to_relative,
    _relative_to_lvc,
    check_frame,
    orbit_of,
    target_state,
)

__all__ = ["ARCS_PER_REVOLUTION", "MAX_TRUTH_REVOLUTIONS", "PERTURBED_COST", "TruthModel", "TruthTrajectory",
           "propagation_cost", "perturbations_of"]

#: Most work a verification does in two-body dynamics, one propagation or all of an iteration's
#: together, in revolutions of integration (:func:`propagation_cost`): a bound on the time a
#: verification takes, which is refused beyond it (e.g. a burn 1e9 s after the start, 1.9e5
#: revolutions, would run for hours).
MAX_TRUTH_REVOLUTIONS = 5000

#: Integration arcs (one per burn, plus the last) that cost as much as a revolution: starting
#: an arc (solve_ivp's set-up and first steps) costs about an eighth of a revolution's
#: integration, so a plan of many burns costs more than its span alone.
ARCS_PER_REVOLUTION = 8


#: Cost of a revolution with perturbations (the target integrated too, zonal terms and drag), in two-body
#: revolutions: the dearest measured case, J2–J4 with drag, rounded up (benchmarks/results/perturbations.md).
PERTURBED_COST = 3.5


def propagation_cost(orbit: CircularOrbit, span: float, arcs: int, perturbed: bool = False) -> float:
    """Work of one truth propagation over ``span`` seconds in ``arcs`` arcs, in two-body revolutions."""
    return abs(span) / orbit.period * (PERTURBED_COST if perturbed else 1.0) + arcs / ARCS_PER_REVOLUTION


def perturbations_of(scenario, terms=None) -> Perturbations:
    """The truth model's perturbations of a scenario: its ``[truth]`` table (``terms`` overrides which are on),
    the target's orientation and the vehicles' ballistic coefficients."""
    settings = scenario.extensions.get("truth")
    if terms is None:
        terms = settings.terms if settings is not None else ()
    tgt = scenario.target
    inc = tgt.inclination if tgt.inclination is not None else math.nan
    angle = tgt.argument_of_perigee + (tgt.true_anomaly if tgt.eccentricity == 0.0 else 0.0)
    return Perturbations(
        terms=tuple(terms), inclination=inc, raan=tgt.raan, node_angle=angle,
        target_ballistic=None if settings is None else settings.target_ballistic,
        chaser_ballistic=None if settings is None else settings.chaser_ballistic)


class _ChaserHitBody(Exception):
    def __init__(self, t: float):
        self.t = t


@dataclass(frozen=True, eq=False)
class TruthTrajectory:
    """States of a truth-model propagation (SI).

    Attributes
    ----------
    times : ndarray, shape (m,)
        s.  At a burn's time the state is post-burn.
    states : ndarray, shape (m, 6)
        Relative LVC states [x, y, z, ẋ, ẏ, ż], m and m/s, in ``frame``.
    relative : ndarray, shape (m, 6)
        Inertial relative states [ρ, ρ̇] = chaser − target, m and m/s (equatorial axes with perturbations).
    frame : str
    n_rhs : int
        Right-hand-side evaluations used.
    target : ndarray, shape (m, 6), or None
        With perturbations: the target's integrated inertial state [r_t, v_t] (equatorial), m and m/s.
    """

    times: np.ndarray
    states: np.ndarray
    relative: np.ndarray
    frame: str
    n_rhs: int
    target: np.ndarray | None = None


@dataclass(frozen=True)
class TruthModel:
    """Two-body truth model for a chaser near a target on a circular or elliptic orbit.

    Attributes
    ----------
    orbit : CircularOrbit or KeplerOrbit
        The target's orbit (size, eccentricity, μ, body radius).
    frame : {"curvilinear", "rectilinear"}
        Relative frame of the input/output states and of the burn components.
    rtol : float
        Relative tolerance of the integrator.
    atol_position, atol_velocity : float
        Absolute tolerances, m and m/s.
    method : str
        :func:`solve_ivp` method (DOP853 by default; an explicit 8th-order
        Runge-Kutta is the efficient choice at tight tolerances).
    perturbations : Perturbations
        Zonal harmonics and drag (:mod:`rpoplan.verify._forces`); default none (two-body, the target's
        orbit in closed form).  With any, the target is integrated with the chaser from its osculating
        state at t0 and the frames follow its osculating state.
    """

    orbit: CircularOrbit | KeplerOrbit
    frame: str = "curvilinear"
    rtol: float = 1e-13
    atol_position: float = 1e-10
    atol_velocity: float = 1e-13
    method: str = "DOP853"
    perturbations: Perturbations = Perturbations()

    def __post_init__(self):
        if not isinstance(self.orbit, (CircularOrbit, KeplerOrbit)):
            raise ScenarioError(
                f"orbit must be a CircularOrbit or a KeplerOrbit, got {type(self.orbit).__name__}; build one with"
                " CircularOrbit.from_period(...), KeplerOrbit(a, e, ...) or TruthModel.from_scenario(...)",
                field="orbit",
            )
        check_frame(self.frame)
        if not isinstance(self.perturbations, Perturbations):
            raise ScenarioError(f"perturbations must be a Perturbations, got {type(self.perturbations).__name__}",
                                field="perturbations")
        for name in ("rtol", "atol_position", "atol_velocity"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ScenarioError(f"{name} must be a finite number > 0, got {v!r}", field=name)

    @classmethod
    def from_scenario(cls, scenario, frame: str = "curvilinear", terms=None, **options) -> "TruthModel":
        """Truth model of a scenario's target (a circular one with its inertial epoch at the scenario's t0), with
        the perturbations of its ``[truth]`` table (``terms``, e.g. ``("j2", "drag")`` or ``()``, overrides them).

        Parameters
        ----------
        scenario : Scenario
            The scenario whose target is modelled.
        frame : {"curvilinear", "rectilinear"}
            Relative frame the states are read in.
        terms : sequence of str, optional
            Perturbations to switch on, overriding the ``[truth]`` table.
        **options
            Other fields of the model (``rtol``, ``method``, ``perturbations``, …).

        Returns
        -------
        model : TruthModel
            The truth model of the scenario's target orbit.
        """
        if "perturbations" not in options:
            options["perturbations"] = perturbations_of(scenario, terms)
        return cls(orbit=orbit_of(scenario), frame=frame, **options)

    @property
    def perturbed(self) -> bool:
        return self.perturbations.active

    def cost(self, span: float, arcs: int) -> float:
        """Work of a propagation over ``span`` s in ``arcs`` arcs, in two-body revolutions.

        Parameters
        ----------
        span : float
            Propagated time, s.
        arcs : int
            Integration arcs (one per burn interval).

        Returns
        -------
        cost : float
            The work, in two-body revolutions (a perturbed model counts more per revolution).
        """
        return propagation_cost(self.orbit, span, arcs, self.perturbed)

    @property
    def eccentricity(self) -> float:
        return 0.0 if isinstance(self.orbit, CircularOrbit) else self.orbit.e

    # ------------------------------------------------------------------ dynamics
    def target_position(self):
        """A fast scalar function t → (x, y) of the target's inertial position (its orbit plane is z = 0).

        Returns
        -------
        position : callable
            ``position(t)`` gives the target's (x, y) in its orbit plane at epoch t (s), m.
        """
        o = self.orbit
        if isinstance(o, CircularOrbit):
            R, w, ep, cos, sin = o.radius, o.omega, o.epoch, math.cos, math.sin
            return lambda t: (R * cos(w * (t - ep)), R * sin(w * (t - ep)))
        a, e, n, ep, M0 = o.a, o.e, o.omega, o.epoch, o.mean_anomaly0
        b = a * math.sqrt((1.0 - e) * (1.0 + e))
        last = [float(eccentric_from_mean(M0, e))]
        cos, sin = math.cos, math.sin

        def position(t):
            M = M0 + n * (t - ep)
            E = last[0]
            for _ in range(12):  # Newton from the last call's E (a step of the integrator away)
                d = (E - e * sin(E) - M) / (1.0 - e * cos(E))
                E -= d
                if abs(d) <= 1e-15 * (1.0 + abs(E)):
                    break
            else:
                E = float(eccentric_from_mean(M, e))
            last[0] = E
            return a * (cos(E) - e), b * sin(E)

        return position

    def _rhs(self):
        if not isinstance(self.orbit, CircularOrbit):
            return self._rhs_kepler()
        R = self.orbit.radius
        mu = self.orbit.mu
        w = self.orbit.omega
        ep = self.orbit.epoch
        R2 = R * R
        k0 = mu / (R2 * R)
        cos, sin, expm1, log1p = math.cos, math.sin, math.expm1, math.log1p

        def rhs(t, y):
            px, py, pz, vx, vy, vz = y
            u = w * (t - ep)
            rx, ry = R * cos(u), R * sin(u)
            q = (2.0 * (rx * px + ry * py) + px * px + py * py + pz * pz) / R2
            f = expm1(1.5 * log1p(q))  # (1+q)^{3/2} − 1
            k = -k0 / (1.0 + f)  # −μ/|r_c|³
            return [vx, vy, vz, k * (px - f * rx), k * (py - f * ry), k * pz]

        rb = self.orbit.body_radius

        def surface(t, y):
            u = w * (t - ep)
            rx, ry = R * cos(u), R * sin(u)
            px, py, pz = y[0], y[1], y[2]
            return math.sqrt((rx + px) ** 2 + (ry + py) ** 2 + pz * pz) - rb

        surface.terminal = True
        surface.direction = -1
        return rhs, surface

    def _rhs_kepler(self):
        """The right-hand side and the surface event for an elliptic target (R = |r_t(t)| varies)."""
        mu = self.orbit.mu
        pos = self.target_position()
        expm1, log1p, sqrt = math.expm1, math.log1p, math.sqrt

        def rhs(t, y):
            px, py, pz, vx, vy, vz = y
            rx, ry = pos(t)
            R2 = rx * rx + ry * ry
            q = (2.0 * (rx * px + ry * py) + px * px + py * py + pz * pz) / R2
            f = expm1(1.5 * log1p(q))  # (1+q)^{3/2} − 1
            k = -mu / (R2 * sqrt(R2) * (1.0 + f))  # −μ/|r_c|³
            return [vx, vy, vz, k * (px - f * rx), k * (py - f * ry), k * pz]

        rb = self.orbit.body_radius

        def surface(t, y):
            rx, ry = pos(t)
            return math.sqrt((rx + y[0]) ** 2 + (ry + y[1]) ** 2 + y[2] * y[2]) - rb

        surface.terminal = True
        surface.direction = -1
        return rhs, surface

    def _coast(self, rhs, surface, t_a, t_b, y, dense=False, what="two-body"):
        """One coast arc of ``y`` (position and velocity triples: the chaser's, or the target's and the
        chaser's); :class:`_ChaserHitBody` when the surface event ends it."""
        atol = np.array([self.atol_position] * 3 + [self.atol_velocity] * 3)
        sol = solve_ivp(
            rhs, (t_a, t_b), y, method=self.method, rtol=self.rtol, atol=np.tile(atol, len(y) // 6),
            dense_output=dense, events=surface,
        )
        if sol.status == 1:
            raise _ChaserHitBody(float(sol.t_events[0][0]))
        if sol.status != 0:
            raise ConvergenceError(f"{what} integration from t = {t_a} s to {t_b} s failed: {sol.message}")
        return sol

    def _arcs(self, t0, y, times, bt, dv, coast, kick):
        """The integrated state at each of ``times`` from ``y`` at ``t0``, arc by arc through the burns.

        Parameters
        ----------
        t0 : float
            s.
        y : ndarray
            The integrated state at ``t0``.
        times : ndarray, shape (m,)
            Output times ≥ t0, s; a state at a burn's time is post-burn.
        bt : ndarray, shape (K,)
            Burn times, increasing, ≥ t0, s.
        dv : ndarray, shape (K, 3)
            Burn components along :func:`impulse_axes`, m/s.
        coast : callable
            ``coast(t_a, t_b, y, dense)``: one arc's :func:`solve_ivp` solution (dense output when asked).
        kick : callable
            ``kick(t, y, dv)``: adds a burn's velocity change to ``y`` in place.

        Returns
        -------
        out : ndarray, shape (m, len(y))
        n_rhs : int
            Right-hand-side evaluations.
        """
        out = np.full((times.size, y.size), np.nan)
        order = np.argsort(times, kind="stable")
        ts = times[order]
        t_cur = t0
        n_rhs = 0
        # Segment ends: each burn, then the last output time.
        ends = list(bt) + [max(float(ts[-1]) if ts.size else t0, bt[-1] if bt.size else t0)]
        for k, t_end in enumerate(ends):
            is_burn = k < bt.size
            # Outputs on [t_cur, t_end) (or [t_cur, t_end] on the last arc).
            hi = np.searchsorted(ts, t_end, side="left" if is_burn else "right")
            lo = np.searchsorted(ts, t_cur, side="left")
            sel = np.arange(lo, hi)
            out[order[sel[ts[sel] == t_cur]]] = y
            inner = sel[(ts[sel] > t_cur) & (ts[sel] < t_end)]
            at_end = sel[(ts[sel] == t_end) & (ts[sel] > t_cur)]  # last arc only
            if t_end > t_cur:
                sol = coast(t_cur, t_end, y, inner.size > 0)
                n_rhs += sol.nfev
                if inner.size:
                    # Interior outputs from the 7th-order dense output; the arc's end is
                    # the integrator's own last step.
                    out[order[inner]] = sol.sol(ts[inner]).T
                y = sol.y[:, -1].copy()
                out[order[at_end]] = y
            t_cur = t_end
            if is_burn:
                kick(t_cur, y, dv[k])
        return out, n_rhs

    def propagate(self, t0: float, s0, times, burn_times=(), burn_dvs=()) -> TruthTrajectory:
        """Propagate a relative state through impulsive burns in two-body dynamics.

        Same convention as :func:`rpoplan.dynamics.propagate` (Dannemiller
        eq. 1): ``s0`` is the pre-burn state at ``t0``; a state at a burn's
        time is post-burn.

        Parameters
        ----------
        t0 : float
            s.
        s0 : array_like, shape (6,)
            Relative LVC state in m, m/s.
        times : array_like, shape (m,)
            Output times ≥ t0, s.
        burn_times : sequence of float
            Increasing, ≥ t0, s.
        burn_dvs : sequence of array_like, shape (3,)
            Burn components along :func:`impulse_axes`, m/s.

        Returns
        -------
        TruthTrajectory

        Raises
        ------
        ScenarioError
            Bad times or shapes, or the chaser's trajectory enters the body.
        ConvergenceError
            The integrator failed.
        """
        t0 = float(t0)
        times = np.atleast_1d(np.asarray(times, dtype=float))
        s0 = np.asarray(s0, dtype=float).reshape(6)
        bt = np.asarray(burn_times, dtype=float).reshape(-1)
        dv = np.asarray(burn_dvs, dtype=float).reshape(-1, 3)
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(s0)) and np.all(np.isfinite(dv))):
            raise ScenarioError("times, initial state and burns must be finite", field="s0")
        if np.any(times < t0):
            raise ScenarioError(f"output times must be ≥ t0 = {t0} s", field="times")
        if bt.size != dv.shape[0]:
            raise ScenarioError(f"{bt.size} burn times but {dv.shape[0]} Δv vectors", field="burn_dvs")
        if np.any(bt < t0) or np.any(np.diff(bt) <= 0):
            raise ScenarioError(f"burn times must be increasing and ≥ t0 = {t0} s", field="burn_times")
        t_last = max([t0] + ([float(times.max())] if times.size else []) + ([float(bt[-1])] if bt.size else []))
        cost = self.cost(t_last - t0, bt.size + 1)
        if not cost <= MAX_TRUTH_REVOLUTIONS:
            raise ScenarioError(
                f"the {self.perturbations.label()} propagation from t = {t0:.6g} s to {t_last:.6g} s through {bt.size} burns costs"
                f" {cost:.4g} revolutions of integration, more than the {MAX_TRUTH_REVOLUTIONS} a verification"
                " integrates (about half a minute); verify a shorter plan, or split it at a burn", field="burn")
        if self.perturbed:
            return self._propagate_perturbed(t0, s0, times, bt, dv)
        rhs, surface = self._rhs()

        def kick(t, y, v):
            u, R, _, _, _ = _geometry(self.orbit, t)
            E = _basis(self.orbit, t, u)
            M = _impulse_basis(E @ y[0:3], R, self.frame)
            y[3:6] += E.T @ (M @ v)

        y = _lvc_to_relative(self.orbit, t0, s0, self.frame)
        try:
            rel_out, n_rhs = self._arcs(t0, y, times, bt, dv,
                                        lambda a, b, y, dense: self._coast(rhs, surface, a, b, y, dense), kick)
        except _ChaserHitBody as hit:
            raise ScenarioError(
                f"the chaser's two-body trajectory enters the body (radius {self.orbit.body_radius / 1000:.1f} km)"
                f" at t = {hit.t:.1f} s; check the initial state, the burns and their unit",
                field="burns",
            ) from None
        states = _relative_to_lvc(self.orbit, times, rel_out, self.frame)
        return TruthTrajectory(times=times, states=states, relative=rel_out, frame=self.frame, n_rhs=n_rhs)

    # ------------------------------------------------------------------ perturbed
    def initial_target_state(self, t0: float | None = None) -> np.ndarray:
        """The target's osculating inertial (equatorial) state where a propagation starts (t0, default the orbit's
        epoch): its Keplerian orbit's state at t0, placed by the orientation; m and m/s.

        Parameters
        ----------
        t0 : float, optional
            Epoch the propagation starts at, s; the orbit's epoch when omitted.

        Returns
        -------
        state : ndarray, shape (6,)
            The target's equatorial inertial position (m) and velocity (m/s).
        """
        o, p = self.orbit, self.perturbations
        Q = rotation_to_inertial(p.inclination, p.raan, p.node_angle)
        X = target_state(o, o.epoch if t0 is None else t0)
        return np.concatenate([Q @ X[0:3], Q @ X[3:6]])

    def _rhs_perturbed(self):
        """Right-hand side for y = [r_t, v_t, ρ, ρ̇] (equatorial): the target's and the chaser's motion under
        central gravity plus the perturbations, the chaser's relative (Encke, as in two-body)."""
        mu = self.orbit.mu
        acc = self.perturbations.acceleration(mu)
        bt = self.perturbations.target_ballistic or 1.0
        bc = self.perturbations.chaser_ballistic or 1.0
        expm1, log1p, sqrt = math.expm1, math.log1p, math.sqrt

        def rhs(t, y):
            tx, ty, tz, tu, tv, tw, px, py, pz, vx, vy, vz = y
            R2 = tx * tx + ty * ty + tz * tz
            q = (2.0 * (tx * px + ty * py + tz * pz) + px * px + py * py + pz * pz) / R2
            f = expm1(1.5 * log1p(q))
            kt = -mu / (R2 * sqrt(R2))
            k = kt / (1.0 + f)
            ax, ay, az = acc(tx, ty, tz, tu, tv, tw, bt)
            cx, cy, cz = acc(tx + px, ty + py, tz + pz, tu + vx, tv + vy, tw + vz, bc)
            return [tu, tv, tw, kt * tx + ax, kt * ty + ay, kt * tz + az,
                    vx, vy, vz, k * (px - f * tx) + cx - ax, k * (py - f * ty) + cy - ay, k * (pz - f * tz) + cz - az]

        rb = self.orbit.body_radius

        def surface(t, y):
            return min(sqrt(y[0] ** 2 + y[1] ** 2 + y[2] ** 2),
                       sqrt((y[0] + y[6]) ** 2 + (y[1] + y[7]) ** 2 + (y[2] + y[8]) ** 2)) - rb

        surface.terminal = True
        surface.direction = -1
        return rhs, surface, acc, bt

    def _target_frame(self, X, acc, bt):
        """frame_of for target state(s) X (..., 6) with their perturbing accelerations."""
        X = np.asarray(X, dtype=float)
        a = np.array([acc(*x, bt) for x in X.reshape(-1, 6)]).reshape(X.shape[:-1] + (3,))
        return frame_of(X, a)

    def _propagate_perturbed(self, t0, s0, times, bt, dv) -> TruthTrajectory:
        rhs, surface, acc, b_t = self._rhs_perturbed()
        X = self.initial_target_state(t0)
        E, R, Rd, Om = self._target_frame(X, acc, b_t)
        p, w = lvc_to_basis(s0, float(R), self.frame, float(Rd))
        rho = E.T @ p
        y = np.concatenate([X, rho, E.T @ w + np.cross(Om, rho)])

        def kick(t, y, v):
            E, R, _, _ = self._target_frame(y[0:6], acc, b_t)
            M = _impulse_basis(E @ y[6:9], float(R), self.frame)
            y[9:12] += E.T @ (M @ v)

        try:
            out, n_rhs = self._arcs(t0, y, times, bt, dv,
                                    lambda a, b, y, dense: self._coast(rhs, surface, a, b, y, dense, "perturbed"),
                                    kick)
        except _ChaserHitBody as hit:
            raise ScenarioError(
                f"a vehicle's {self.perturbations.label()} trajectory enters the body (radius"
                f" {self.orbit.body_radius / 1000:.1f} km) at t = {hit.t:.1f} s; check"
                " the initial state, the burns and their unit (or the target's drag)", field="burns") from None
        states = self._to_lvc(out, acc, b_t)
        return TruthTrajectory(times=times, states=states, relative=out[:, 6:12], frame=self.frame, n_rhs=n_rhs,
                               target=out[:, 0:6])

    def _to_lvc(self, out, acc, b_t):
        """Rows [r_t, v_t, ρ, ρ̇] (equatorial) → LVC states in the target's osculating frame."""
        E, R, Rd, Om = self._target_frame(out[:, 0:6], acc, b_t)
        rel = out[:, 6:12]
        p = np.einsum("...ij,...j->...i", E, rel[:, 0:3])
        w = np.einsum("...ij,...j->...i", E, rel[:, 3:6] - np.cross(Om, rel[:, 0:3]))
        return basis_to_lvc(p, w, R, self.frame, Rd)

    #: Step of the central differences of :meth:`acceleration`, s.
    ACCELERATION_STEP = 2.0

    def acceleration(self, t: float, target, relative) -> np.ndarray:
        """The coasting acceleration [ẍ, ÿ, z̈] (m/s²) of the LVC state at ``t`` in the perturbed model.

        The time derivative of the LVC velocity along the coasting trajectory through the target state
        ``target`` [r_t, v_t] and the chaser's ``relative`` [ρ, ρ̇] (equatorial, as in
        :attr:`TruthTrajectory.target` and ``.relative``): central differences of the propagated velocity at
        steps h and 2h (h = :attr:`ACCELERATION_STEP`), Richardson-extrapolated (error O(h⁴ ω⁵ L), below 1e-13
        m/s² at LEO rates and 100-km separations; rounding ~1e-13 m/s²).

        Parameters
        ----------
        t : float
            Epoch, s.
        target : array_like, shape (6,)
            The target's equatorial inertial state [r_t, v_t], m and m/s.
        relative : array_like, shape (6,)
            The chaser's equatorial relative state [ρ, ρ̇], m and m/s.

        Returns
        -------
        acc : ndarray, shape (3,)
            [ẍ, ÿ, z̈] in the LVC frame, m/s².

        Raises
        ------
        ScenarioError
            The model has no perturbations (``relative_acceleration`` is the two-body one).
        """
        if not self.perturbed:
            raise ScenarioError("TruthModel.acceleration is for a perturbed model; use relative_acceleration",
                                field="perturbations")
        rhs, _, acc, b_t = self._rhs_perturbed()
        y0 = np.concatenate([np.asarray(target, dtype=float), np.asarray(relative, dtype=float)])
        h = self.ACCELERATION_STEP
        atol = np.array(([self.atol_position] * 3 + [self.atol_velocity] * 3) * 2)
        ts = np.array([-2 * h, -h, h, 2 * h]) + t
        rows = np.empty((4, 12))
        for side in (-1.0, 1.0):
            sol = solve_ivp(rhs, (t, t + 2 * side * h), y0, method=self.method, rtol=self.rtol, atol=atol,
                            dense_output=True)
            for j, tj in enumerate(ts):
                if (tj - t) * side > 0:
                    rows[j] = sol.sol(tj)
        v = self._to_lvc(rows, acc, b_t)[:, 3:6]
        d1 = (v[2] - v[1]) / (2 * h)
        d2 = (v[3] - v[0]) / (4 * h)
        return (4.0 * d1 - d2) / 3.0
