"""Closed-loop glideslope Monte Carlo: many flights at once, under navigation and execution errors.

The flights of :func:`rpoplan.verify.simulate_glideslope` (Zanetti & Clark's
laws called every Δ seconds, two-body truth), vectorised across samples:
every state, law and integration step is an array with one column per
flight, never a Python loop per flight.

* **Truth**: the chaser's position and velocity relative to the target in
  inertial components (Encke's form, :mod:`rpoplan.verify._truth`), integrated
  with the classical fourth-order Runge–Kutta method, ``substeps`` equal steps
  per guidance interval (default 1: h = Δ).  The control acceleration of the
  optimal law is held constant in the rectilinear LVLH frame over the interval
  and rotated into inertial components at each stage; an RPOP impulse is added
  to the LVLH velocity at the call.
* **Step error**: the nominal flight (no dispersion) is flown alongside with
  steps h and h/2; their difference, ×16/15 (Richardson: RK4's error falls 16×
  when h halves), estimates the final-state error of the h flight and is
  reported (``integration_error``).  For the 3000-s V-bar approach at 1 Hz it
  is ~1e-10 m (ωh ≈ 1e-3: the local error is ~(ωh)⁵ of the state).
* **Errors** (the ``[dispersion]`` table, converted to SI): the initial state
  ``s₀ = s̄₀ + L₀ z`` about the glideslope's nominal start (the sweep's
  initial-state stream); at every guidance call a navigation error
  ``ŝ = s + L_N n`` (LVLH; range-scaled models use the nominal flight's range at
  that call) — the law sees ŝ, the truth flies s; and the Gates execution
  error of :func:`rpoplan.scenario._error_models.execute_gates` on each call's
  Δv (the RPOP impulse; for the optimal law, u·Δ_k, then held as an acceleration).
* **Randomness**: sample i belongs to block k = i // BLOCK; its initial state
  is row i mod BLOCK of the sweep's block k; call j's errors are row i mod
  BLOCK of ``standard_normal((n_k, r))`` from ``SeedSequence(seed,
  spawn_key=(k, 1, j))`` (n_k the block's samples, r = 6 navigation + 5
  execution rows): drawn sample after sample, so a sample's values depend on
  the seed and its index only.

Docking accuracy: final range along the approach line, range rate, and the
lateral offsets (in-plane transverse t and out-of-plane y) at each flight's
end, with their statistics and sampling uncertainty.

With zero navigation and execution errors every sample is the deterministic
closed-loop simulation of its initial state; the tests check that to the
integrators' tolerance.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from statistics import NormalDist
from typing import Any

import numpy as np

from .._errors import ConvergenceError, ScenarioError
from .._validate import real, whole
from .._progress import make_progress
from ..scenario._dispersion import BLOCK, block_normals
from ..scenario._error_models import execute_gates
from ._frames import CircularOrbit, _lvc_to_relative, _relative_to_lvc
from .._format import json_safe

__all__ = ["GlideslopeMonteCarlo", "MAX_FLIGHT_STEPS", "glideslope_monte_carlo"]

#: Most (flights × integration steps) one run may take (about 10 minutes here): refused up front.
MAX_FLIGHT_STEPS = 2_000_000_000

#: Statistics' percentile levels, %.
LEVELS = (50.0, 95.0, 99.0, 99.7)


@dataclass(frozen=True, eq=False)
class GlideslopeMonteCarlo:
    """Closed-loop glideslope flights under dispersions (SI units).

    Attributes
    ----------
    law : str
    samples : int
    seed : int
    interval : float
        Guidance period Δ, s.
    substeps : int
        Runge–Kutta steps per guidance interval.
    final_range, final_range_rate : ndarray (n,)
        Docking-port range along the line (m) and its rate (m/s) at each flight's end.
    final_transverse, final_y : ndarray (n,)
        Lateral offsets at the end: in-plane across the line, and out of plane (m).
    final_transverse_rate, final_y_rate : ndarray (n,)
        Their rates, m/s.
    total_dv : ndarray (n,)
        Executed Δv of each flight, m/s.
    duration : ndarray (n,)
        Time flown, s.
    ok : ndarray of bool (n,)
        False for a flight that failed (non-finite, an absurd command, no arrival in the call budget).
    failures : tuple of (int, str)
        Index and reason of the first failed flights.
    nominal : dict
        The undispersed flight: ``final_range``, ``final_range_rate``, ``total_dv``, ``duration``.
    integration_error : float
        Richardson estimate of the nominal flight's final position error from the step (m).
    final_states : ndarray (n, 6)
        Rectilinear LVLH states at each flight's end (m, m/s).
    initial_states : ndarray (n, 6)
        Each flight's rectilinear LVLH initial state (m, m/s).
    elapsed : float
        Wall time, s.
    """

    law: str
    samples: int
    seed: int
    interval: float
    substeps: int
    final_range: np.ndarray
    final_range_rate: np.ndarray
    final_transverse: np.ndarray
    final_y: np.ndarray
    final_transverse_rate: np.ndarray
    final_y_rate: np.ndarray
    total_dv: np.ndarray
    duration: np.ndarray
    ok: np.ndarray
    failures: tuple
    nominal: dict
    integration_error: float
    final_states: np.ndarray = field(repr=False)
    initial_states: np.ndarray = field(default=None, repr=False)
    elapsed: float = 0.0
    problem: Any = field(default=None, repr=False)

    @property
    def lateral(self) -> np.ndarray:
        """Total lateral offset √(t² + y²) at the end, m."""
        return np.hypot(self.final_transverse, self.final_y)

    def statistics(self, confidence: float = 0.95) -> dict[str, dict[str, Any]]:
        """Docking-accuracy statistics of the successful flights, each with its sampling uncertainty.

        Parameters
        ----------
        confidence : float
            Level of the intervals (mean: ± z·s/√n; percentiles: distribution-free order-statistic ranks
            np ∓ z√(np(1−p))).

        Returns
        -------
        dict
            Quantity → ``{"mean", "mean_low", "mean_high", "std", "min", "max", "percentiles": [{"level",
            "value", "low", "high"}]}`` for the range error (final − r_f), range-rate error (final − ṙ_f),
            lateral offset and its components, and Δv.
        """
        z = NormalDist().inv_cdf(0.5 + confidence / 2)
        prob = self.problem
        q = {
            "range_error": self.final_range - prob.rf,
            "range_rate_error": self.final_range_rate - prob.rdotf,
            "lateral": self.lateral,
            "transverse": self.final_transverse,
            "y": self.final_y,
            "lateral_rate": np.hypot(self.final_transverse_rate, self.final_y_rate),
            "total_dv": self.total_dv,
        }
        out = {}
        for name, v in q.items():
            v = v[self.ok]
            n = v.size
            if n == 0:
                out[name] = {"count": 0}
                continue
            m, s = float(v.mean()), float(v.std(ddof=1)) if n > 1 else math.nan
            se = s / math.sqrt(n) if n > 1 else math.nan
            srt = np.sort(v)
            pct = []
            for lv in LEVELS:
                p = lv / 100
                h = z * math.sqrt(n * p * (1 - p))
                lo = int(max(math.floor(n * p - h) - 1, 0))
                hi = int(min(math.ceil(n * p + h), n - 1))
                pct.append({"level": lv, "value": float(np.percentile(srt, lv)), "low": float(srt[lo]),
                            "high": float(srt[hi])})
            out[name] = {"count": n, "mean": m, "mean_low": m - z * se, "mean_high": m + z * se, "std": s,
                         "min": float(srt[0]), "max": float(srt[-1]), "percentiles": pct}
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (strict: undefined figures are null).

        Returns
        -------
        data : dict
            ``law``, ``samples``, ``seed``, ``interval`` (s), ``substeps``, the ``failed`` count, ``integration_error``,
            ``elapsed`` (s), the ``nominal`` run, the ``statistics`` of the final errors and Δv, the ``failures``
            (index, reason) and ``unit`` naming the units (m, m/s).
        """
        return json_safe({
            "law": self.law, "samples": self.samples, "seed": self.seed, "interval": self.interval,
            "substeps": self.substeps, "failed": int((~self.ok).sum()), "integration_error": self.integration_error,
            "elapsed": self.elapsed, "nominal": self.nominal, "statistics": self.statistics(),
            "failures": [{"index": i, "reason": r} for i, r in self.failures],
            "unit": {"range_error": "m", "range_rate_error": "m/s", "lateral": "m", "total_dv": "m/s"},
        })




class _Fleet:
    """The vectorised truth: inertial relative states (6, n) and the two-body right-hand side."""

    def __init__(self, orbit: CircularOrbit):
        self.R = orbit.radius
        self.w = orbit.omega
        self.ep = orbit.epoch
        self.k0 = orbit.mu / orbit.radius**3

    def rhs(self, t, Y, acc):
        """dY/dt for states Y (6, n) at times t (scalar or (n,)), LVLH acceleration ``acc`` (3, n) or None."""
        R, w = self.R, self.w
        u = w * (np.asarray(t) - self.ep)
        c, s = np.cos(u), np.sin(u)
        px, py, pz = Y[0], Y[1], Y[2]
        rx, ry = R * c, R * s
        q = (2.0 * (rx * px + ry * py) + px * px + py * py + pz * pz) / (R * R)
        f = np.expm1(1.5 * np.log1p(q))  # (1+q)^{3/2} − 1, as in the truth model
        k = -self.k0 / (1.0 + f)
        d = np.empty_like(Y)
        d[0:3] = Y[3:6]
        d[3] = k * (px - f * rx)
        d[4] = k * (py - f * ry)
        d[5] = k * pz
        if acc is not None:
            # LVLH (x, y, z) → target basis (r̂, x̂, ŷ): a_r = −u_z, a_x = u_x, a_y = u_y (_glideslope_sim)
            a_r, a_x, a_y = -acc[2], acc[0], acc[1]
            d[3] += a_r * c - a_x * s
            d[4] += a_r * s + a_x * c
            d[5] -= a_y
        return d

    def rk4(self, t, Y, h, acc, n: int):
        """n classical RK4 steps of length h (scalar or (n_flights,)) from t."""
        for _ in range(n):
            k1 = self.rhs(t, Y, acc)
            k2 = self.rhs(t + 0.5 * h, Y + (0.5 * h) * k1, acc)
            k3 = self.rhs(t + 0.5 * h, Y + (0.5 * h) * k2, acc)
            k4 = self.rhs(t + h, Y + h * k3, acc)
            Y = Y + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
            t = t + h
        return Y


def _problem_and_orbit(scenario):
    from ._glideslope_sim import _problem_and_orbit as pao

    return pao(scenario)


def glideslope_monte_carlo(scenario, law: str = "rpop", samples: int | None = None, *, dispersion=None,
                           seed: int | None = None, interval: float | None = None, gains=None,
                           duration: float | None = None, substeps: int = 1, progress: bool = False,
                           initial_states=None) -> GlideslopeMonteCarlo:
    """Fly a glideslope law in closed loop for many dispersed samples at once (module docstring).

    Parameters
    ----------
    scenario : Scenario
        With a ``[glideslope]`` table and a ``[dispersion]`` one (unless ``dispersion`` is given).
    law : {"rpop", "optimal"}
    samples : int, optional
        Default: the dispersion's ``samples``.
    dispersion : Dispersion, optional
        Initial-state covariance (scenario length unit), navigation error at each guidance call
        (the default model: per-burn entries do not apply) and Gates execution errors.
    seed : int, optional
        Overrides the dispersion's.
    interval : float, optional
        Guidance period Δ, s (default the problem's).
    gains : PDGains, optional
        Inner-loop gains of the optimal law.
    duration : float, optional
        Transfer time of the optimal law, s.
    substeps : int
        Runge–Kutta steps per guidance interval (≥ 1).
    progress : bool
        A progress bar on stderr.
    initial_states : array_like (n, 6), optional
        Rectilinear LVLH initial states in SI instead of the dispersion's (then ``samples`` is n).

    Returns
    -------
    GlideslopeMonteCarlo

    Raises
    ------
    ScenarioError
        Unknown law, bad interval, substeps or sample count, no dispersion, more work than
        :data:`MAX_FLIGHT_STEPS`.
    ConvergenceError
        The nominal flight itself fails.
    """
    import time

    from ..glideslope import OptimalLaw, rpop_impulses, rpop_reference
    from ..glideslope._compare import DV_SCALE_LIMIT, law_duration, velocity_scale
    from ..scenario._dispersion import resolve_dispersion
    from .._units import to_metres
    from ._glideslope_sim import LAWS, PDGains
    from ..scenario._glideslope import MAX_SIMULATED_CALLS, guidance_calls

    t_start = time.perf_counter()
    if law not in LAWS:
        raise ScenarioError(f"unknown law {law!r}; use 'rpop' or 'optimal'", field="law")
    k = whole(substeps)
    if k is None or not 1 <= k <= 1000:
        raise ScenarioError(f"substeps must be a whole number from 1 to 1000, got {substeps!r}", field="substeps")
    substeps = k
    prob, orbit = _problem_and_orbit(scenario)
    dt = real(prob.guidance_interval if interval is None else interval)
    if dt is None or not (math.isfinite(dt) and dt > 0):
        raise ScenarioError(f"the guidance interval must be finite and > 0 s, got {interval!r}", field="interval")
    gains = PDGains() if gains is None else gains
    unit = to_metres(1.0, getattr(scenario, "length_unit", "m"))
    if initial_states is None:
        disp = resolve_dispersion(scenario, dispersion).with_options(seed=seed, samples=samples)
        if disp.samples is None:
            raise ScenarioError("no sample count: give samples or set samples in [dispersion]", field="samples")
        n = disp.samples
    else:
        S0 = np.asarray(initial_states, dtype=float)
        if S0.ndim != 2 or S0.shape[1] != 6 or not np.all(np.isfinite(S0)):
            raise ScenarioError(f"initial_states must be a finite (n, 6) array, got shape {S0.shape}",
                                field="initial_states")
        n = S0.shape[0]
        disp = dispersion if dispersion is not None else getattr(scenario, "extensions", {}).get("dispersion")
        from ..scenario._dispersion import Dispersion

        disp = (Dispersion.zero() if disp is None else disp).with_options(seed=seed)
    th, w = prob.theta, prob.omega
    off = np.asarray(prob.offset, dtype=float)
    e_r = np.array([math.cos(th), math.sin(th)])
    e_t = np.array([-math.sin(th), math.cos(th)])
    ref0 = rpop_reference(th, w, prob.r0, prob.rf, prob.rdotf, offset_z=off[1])
    T = law_duration(prob, law, duration, ref0)
    if dt > T:
        raise ScenarioError(f"the guidance interval {dt:g} s is longer than the transfer time {T:.6g} s",
                            field="interval")
    n_calls = guidance_calls(T, dt, MAX_SIMULATED_CALLS, f"the closed-loop {law} Monte Carlo")
    work = (n + 2) * n_calls * substeps * 3  # the h/2 nominal runs alongside
    if work > MAX_FLIGHT_STEPS:
        raise ScenarioError(
            f"{n} flights of {n_calls} guidance calls × {substeps} Runge–Kutta steps is {work:.3g} flight-steps,"
            f" more than the limit of {MAX_FLIGHT_STEPS:.3g}; ask for fewer samples or substeps",
            field="samples")
    dv_limit = DV_SCALE_LIMIT * velocity_scale(prob, T)

    # Nominal initial state and the dispersed ones (SI), columns 0 (nominal, h), 1 (nominal, h/2), 2… samples.
    s_nom = np.zeros(6)
    s_nom[[0, 2]] = off + prob.r0 * e_r
    s_nom[[3, 5]] = prob.rdot0 * e_r
    seed_eff = disp.effective_seed
    if initial_states is None:
        S0 = np.empty((n, 6))
        for k in range(-(-n // BLOCK)):
            a, b = k * BLOCK, min((k + 1) * BLOCK, n)
            z = block_normals(seed_eff, k)[: b - a]
            S0[a:b] = s_nom + (z @ np.asarray(disp.factor).T) * _si_scale(unit)
    S = np.vstack([s_nom, s_nom, S0])  # (m, 6)
    m = S.shape[0]
    nav = disp.navigation.default if disp.navigation is not None else None
    nav = None if nav is None or nav.zero else nav
    exe = disp.execution.default if disp.execution is not None else None
    exe = None if exe is None or exe.zero else exe
    rows = (6 if nav is not None else 0) + (5 if exe is not None else 0)

    fleet = _Fleet(orbit)
    Y = _lvc_to_relative(orbit, 0.0, S, "rectilinear").T.copy()  # (6, m)
    t = np.zeros(m)
    active = np.ones(m, dtype=bool)
    ok = np.ones(m, dtype=bool)
    reasons: dict[int, str] = {}
    dv_sum = np.zeros(m)
    idx4 = [0, 2, 3, 5]
    from ..dynamics import cw_stm

    C = cw_stm(w, dt)[np.ix_(idx4, idx4)]
    opt = OptimalLaw.for_offset(th, w, off[1]) if law == "optimal" else None
    end_tol = 1e-9 * max(T, 1.0)
    nsub = np.full(m, substeps)
    nsub[1] = 2 * substeps  # the h/2 nominal
    bar = make_progress(progress, n_calls, f"glideslope {law} Monte Carlo", unit="call")
    calls = 0
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)  # non-finite flights are failures, found below
        while active.any():
            calls += 1
            if calls > 2 * n_calls + 2:
                for i in np.nonzero(active)[0]:
                    reasons.setdefault(int(i), f"did not arrive within {2 * n_calls + 2} guidance calls")
                ok &= ~active
                break
            A = np.nonzero(active)[0]
            s = _relative_to_lvc(orbit, t[A], Y[:, A].T, "rectilinear")  # (a, 6)
            sh = s.copy()
            if rows:
                e = _call_normals(seed_eff, calls - 1, n, rows)  # (n, rows): samples only
                e = np.vstack([np.zeros((2, rows)), e])[A]
                if nav is not None:
                    rng_nom = float(np.linalg.norm(s[0, :3])) if A[0] == 0 else 0.0
                    sh = sh + e[:, :6] @ (nav.factor_at(rng_nom / unit) * _si_scale(unit)).T
            xz, vxz = sh[:, [0, 2]], sh[:, [3, 5]]
            if law == "rpop":
                r_now = (xz - off) @ e_r
                arrived = r_now - prob.rf <= 1e-9 * prob.r0
                dvc, t_go = rpop_impulses(th, w, sh[:, idx4], prob.rf, prob.rdotf, dt, offset=tuple(off), stm=C)
                arrived |= t_go <= end_tol
                step = np.minimum(dt, t_go)
                u = np.zeros((3, A.size))
                u[0], u[2] = dvc[:, 0], dvc[:, 1]
                u[:, arrived] = 0.0
            else:
                arrived = np.zeros(A.size, dtype=bool)
                step = np.full(A.size, min(dt, T - float(t[A[0]])))
                r, tt = (xz - off) @ e_r, (xz - off) @ e_t
                rd, td = vxz @ e_r, vxz @ e_t
                ur_s, ut_s = opt.commands(r, rd, T - float(t[A[0]]), prob.rf, prob.rdotf)
                sc_ = math.sin(th) * math.cos(th)
                ur = ur_s - 2 * w * td - 3 * w * w * sc_ * tt
                ut = ut_s - 3 * w * w * math.cos(th) ** 2 * tt - gains.kp * tt - gains.kd * td
                uy = -gains.ky * sh[:, 4]
                uxz = ur[:, None] * e_r + ut[:, None] * e_t
                u = np.vstack([uxz[:, 0], uy, uxz[:, 1]]) * step  # the call's Δv
            if exe is not None:
                execute_gates(u, np.ascontiguousarray(e[:, rows - 5:].T), exe.proportional, exe.fixed, exe.pointing)
                u[:, arrived] = 0.0
            mag = np.sqrt((u * u).sum(axis=0))
            bad = ~(mag <= dv_limit) | ~np.isfinite(s).all(axis=1)
            done_now = arrived.copy()
            if bad.any():
                for j in np.nonzero(bad)[0]:
                    reasons.setdefault(int(A[j]), f"the {law} law commanded a Δv of {mag[j]:.4g} m/s at t ="
                                       f" {t[A[j]]:.6g} s (more than the bound for the whole approach) or the"
                                       " state was not finite")
                ok[A[bad]] = False
                done_now |= bad
            go = ~done_now
            Ag = A[go]
            if law == "rpop":
                s2 = s[go].copy()
                s2[:, 3:] += u[:, go].T
                Y[:, Ag] = _lvc_to_relative(orbit, t[Ag], s2, "rectilinear").T
                acc = None
            else:
                acc = u[:, go] / step[go]
            dv_sum[Ag] += mag[go]
            hh = step[go] / nsub[Ag] * 1.0
            # one RK4 loop for all: flights with more substeps (the h/2 nominal) take extra steps after
            base = int(nsub[Ag].min()) if Ag.size else 0
            if Ag.size:
                Y[:, Ag] = fleet.rk4(t[Ag], Y[:, Ag], hh, acc, base)
                extra = nsub[Ag] > base
                if extra.any():
                    E_ = Ag[extra]
                    ts = t[E_] + base * hh[extra]
                    Y[:, E_] = fleet.rk4(ts, Y[:, E_], hh[extra], None if acc is None else acc[:, extra],
                                         int(nsub[E_].max()) - base)
            t[Ag] += step[go]
            active[A[done_now]] = False
            if law == "rpop":
                active[Ag[step[go] < dt]] = False
            else:
                if T - float(t[A[0]]) <= end_tol:
                    active[:] = False
            if progress:
                bar.update(calls)
            if not ok[0] or not ok[1]:
                bar.close()
                raise ConvergenceError(f"the nominal {law} flight failed: {reasons.get(0) or reasons.get(1)}")
    bar.close()
    Sf = _relative_to_lvc(orbit, t, Y.T, "rectilinear")
    bad = ~np.isfinite(Sf).all(axis=1)
    for i in np.nonzero(bad & ok)[0]:
        reasons.setdefault(int(i), "the final state is not finite")
    ok &= ~bad
    rel = Sf[:, [0, 2]] - off
    fr, ft = rel @ e_r, rel @ e_t
    frd, ftd = Sf[:, [3, 5]] @ e_r, Sf[:, [3, 5]] @ e_t
    integ = float(np.linalg.norm(Sf[0, :3] - Sf[1, :3]) * 16.0 / 15.0)
    failures = tuple(sorted((i - 2, r) for i, r in reasons.items() if i >= 2))[:1000]
    sl = slice(2, None)
    return GlideslopeMonteCarlo(
        law=law, samples=n, seed=seed_eff, interval=dt, substeps=int(substeps), final_range=fr[sl],
        final_range_rate=frd[sl], final_transverse=ft[sl], final_y=Sf[sl, 1], final_transverse_rate=ftd[sl],
        final_y_rate=Sf[sl, 4], total_dv=dv_sum[sl], duration=t[sl], ok=ok[sl], failures=failures,
        nominal={"final_range": float(fr[0]), "final_range_rate": float(frd[0]), "total_dv": float(dv_sum[0]),
                 "duration": float(t[0])},
        integration_error=integ, final_states=Sf[sl], initial_states=S0, elapsed=time.perf_counter() - t_start,
        problem=prob,
    )


def _si_scale(unit: float) -> np.ndarray:
    """Per-component factor from the scenario's length unit (and per second) to SI."""
    return np.full(6, unit)


def _call_normals(seed: int, j: int, n: int, rows: int) -> np.ndarray:
    """Standard normals of guidance call j for samples 0 … n−1, (n, rows) (module docstring)."""
    out = np.empty((n, rows))
    for k in range(-(-n // BLOCK)):
        a, b = k * BLOCK, min((k + 1) * BLOCK, n)
        g = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(k, 1, j))))
        out[a:b] = g.standard_normal((b - a, rows))
    return out
