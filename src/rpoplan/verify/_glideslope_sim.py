"""Closed-loop glideslope simulation in two-body dynamics (Zanetti & Clark, "Guidance laws comparison").

The paper flies both laws with "the guidance law … called each second and …
driven by perfect navigation", the simulation using "nonlinear dynamics
assuming central gravity only".  Here:

* Truth: the chaser's two-body motion relative to the circular target
  (:class:`rpoplan.verify.TruthModel`), navigated in the rectilinear LVLH
  frame — the frame in which the glideslope is a straight line (the papers'
  x along the target's velocity, z down).
* Guidance calls at t_k = t₀ + kΔ (Δ = ``interval``, 1 s by default); the
  last interval is shortened to end at the transfer time.
* RPOP: at each call the reference is recomputed from the current range and
  one impulse puts the vehicle on it at the next call
  (:func:`rpoplan.glideslope.rpop_impulse`, CW targeting over Δ); the vehicle
  coasts in between.  Δv = Σ‖Δv_k‖, ∫uᵀu = Σ‖Δv_k‖²/Δ (each impulse spread over
  its interval, the accounting of :func:`rpoplan.glideslope.rpop_impulsive_budget`).
* Optimal: at each call (u_r*, u_t*) from the closed form re-solved from the
  current range, range rate and time to go (:meth:`OptimalLaw.command`,
  eqs. 43, 47 and 35), plus the PD inner loop of eqs. (57)–(59)::

      u_r = u_r* − 2ω ṫ − 3ω² sinθ cosθ t
      u_t = u_t* − 3ω² cos²θ t − k_p t − k_d ṫ
      u_y = −k_y ẏ

  held constant in the LVLH frame until the next call (zero-order hold).
  Δv = Σ‖u_k‖ Δ_k, ∫uᵀu = Σ‖u_k‖² Δ_k.

(r, t) are the docking-port range along and offset across the line of
approach (eqs. 5–6), all in SI.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from .._errors import ConvergenceError, ScenarioError
from .._progress import make_progress
from ._frames import CircularOrbit, _lvc_to_relative, _relative_to_lvc
from ._truth import TruthModel

__all__ = ["SimulationResult", "PDGains", "simulate_glideslope", "LAWS"]

#: Accepted values of ``law``.
LAWS = ("rpop", "optimal")

#: Largest arrival error of a flight accepted as a result, as a share of the approach: the range
#: against r₀ − r_f, the range rate against the velocity scale of the approach
#: (:func:`rpoplan.glideslope._compare.velocity_scale`).  Measured on the bundled approaches at
#: guidance intervals of 1–100 s: ≤ 3.5e-7 (range) and ≤ 4e-4 (rate); a 1-s approach flown with one
#: 1-s call ended 470 m past the target at 1.4 km/s, reported as a result.
ARRIVAL_TOL = 1e-3


@dataclass(frozen=True)
class PDGains:
    """Gains of the inner loop of Zanetti & Clark eqs. (57)–(59).

    The paper leaves them as design parameters.  The defaults give the
    transversal loop a natural frequency ω_n = 0.1 rad/s at damping ζ = 0.7
    (k_p = ω_n², k_d = 2ζω_n): ω_n Δ = 0.1 keeps the sampled loop well damped
    at a 1-s guidance interval, and the loop is ~90 times faster than the
    orbit.  The zero-order hold leaves a transversal bias of about
    (du_t/dt) Δ/2 / k_p — 0.2 mm on the paper's R-bar approach.  ẏ is damped
    with a 10-s time constant.

    Attributes
    ----------
    kp : float
        1/s².
    kd, ky : float
        1/s.
    """

    kp: float = 0.1**2
    kd: float = 2 * 0.7 * 0.1
    ky: float = 0.1

    def __post_init__(self):
        for k in ("kp", "kd", "ky"):
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ScenarioError(f"gain {k} must be a finite number ≥ 0, got {v!r}", field=f"gains.{k}")


@dataclass(eq=False)
class SimulationResult:
    """A closed-loop glideslope simulation (SI units).

    Attributes
    ----------
    law : str
        ``"rpop"`` or ``"optimal"``.
    times : ndarray, shape (k + 1,)
        Guidance call times and the final time, s (from 0).
    states : ndarray, shape (k + 1, 6)
        Rectilinear LVLH states [x, y, z, ẋ, ẏ, ż] at ``times`` (m, m/s),
        before the call's burn.
    controls : ndarray, shape (k, 3)
        RPOP: the impulse of each call, m/s; optimal: the acceleration held
        over each interval, m/s² (LVLH x, y, z).
    total_dv : float
        m/s.
    integrated_u2 : float
        ∫uᵀu dt, m²/s³.
    duration : float
        Transfer time flown, s.
    final_range, final_range_rate : float
        Docking-port range (m) and range rate (m/s) along the line at the end.
    problem : GlideslopeProblem
    truth : TruthModel
    """

    law: str
    times: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    total_dv: float
    integrated_u2: float
    duration: float
    final_range: float
    final_range_rate: float
    problem: Any = field(repr=False)
    truth: TruthModel = field(repr=False)
    info: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        return (f"<SimulationResult {self.law}: {len(self.times) - 1} guidance calls, total Δv {self.total_dv:.5g} m/s,"
                f" final range {self.final_range:.4g} m>")

    @property
    def ranges(self) -> np.ndarray:
        """Docking-port range along the approach line at ``times``, m: (r_ccg − offset) · e_r (eq. 4–6)."""
        th = self.problem.theta
        e_r = np.array([math.cos(th), math.sin(th)])
        return (self.states[:, [0, 2]] - np.asarray(self.problem.offset, dtype=float)) @ e_r

    def to_dict(self) -> dict[str, Any]:
        """The simulation's figures as JSON-ready values.

        Returns
        -------
        data : dict
            ``law``, ``total_dv`` (m/s), ``integrated_u2`` (m²/s³), ``duration`` (s), ``final_range`` (m),
            ``final_range_rate`` (m/s), ``guidance_calls`` and ``unit`` naming the units.
        """
        return {
            "law": self.law,
            "total_dv": self.total_dv,
            "integrated_u2": self.integrated_u2,
            "duration": self.duration,
            "final_range": self.final_range,
            "final_range_rate": self.final_range_rate,
            "guidance_calls": int(self.controls.shape[0]),
            "unit": {"total_dv": "m/s", "integrated_u2": "m^2/s^3", "duration": "s",
                     "final_range": "m", "final_range_rate": "m/s"},
        }


def _problem_and_orbit(scenario):
    from ..glideslope import GlideslopeProblem

    if isinstance(scenario, GlideslopeProblem):
        return scenario, CircularOrbit.from_mean_motion(scenario.omega)
    ext = getattr(scenario, "extensions", None)
    if ext is None or "glideslope" not in ext:
        raise ScenarioError(
            "the scenario has no [glideslope] table; add one (theta_deg, r0, rf, rdotf, …) or pass a"
            " GlideslopeProblem",
            field="glideslope",
        )
    if scenario.target.eccentricity > 0.0:
        raise ScenarioError(
            f"the glideslope laws (RPOP and the optimal law of Zanetti & Clark) are Clohessy–Wiltshire results and"
            f" fly a circular target; this target's eccentricity is {scenario.target.eccentricity:g} — the"
            " discretised QP with its Yamanaka–Ankersen dynamics is the answer there (rpoplan.glideslope.solve_qp, or"
            " rpoplan glideslope without --simulate)", field="target.eccentricity")
    return ext["glideslope"], CircularOrbit.from_target(scenario.target)


def _controlled_rhs(tm: TruthModel, u_lvlh: np.ndarray):
    """Two-body relative RHS plus an acceleration fixed in the rectilinear LVLH frame."""
    base, _ = tm._rhs()
    w, ep = tm.orbit.omega, tm.orbit.epoch
    # LVLH (x, y, z) → target basis (r̂, x̂, ŷ): a_r = −u_z, a_x = u_x, a_y = u_y.
    a_r, a_x, a_y = -float(u_lvlh[2]), float(u_lvlh[0]), float(u_lvlh[1])
    cos, sin = math.cos, math.sin

    def rhs(t, y):
        d = base(t, y)
        u = w * (t - ep)
        c, s = cos(u), sin(u)
        d[3] += a_r * c - a_x * s
        d[4] += a_r * s + a_x * c
        d[5] -= a_y
        return d

    return rhs


def simulate_glideslope(
    scenario,
    law: str = "rpop",
    interval: float | None = None,
    *,
    progress: bool = False,
    gains: PDGains | None = None,
    duration: float | None = None,
    truth_options: dict | None = None,
    s0=None,
) -> SimulationResult:
    """Fly a glideslope law in closed loop in two-body dynamics.

    Parameters
    ----------
    scenario : Scenario or GlideslopeProblem
        A scenario with a ``[glideslope]`` table (its target orbit sets R and
        ω), or the problem itself (Earth, radius from its ω).
    law : {"rpop", "optimal"}
    interval : float, optional
        Guidance period Δ, s; default the problem's ``guidance_interval`` (1 s).
    progress : bool
        Draw a progress bar on stderr.
    gains : PDGains, optional
        Inner-loop gains of eqs. (57)–(59) (optimal law).
    duration : float, optional
        Transfer time of the optimal law, s; default the problem's, else the
        RPOP transfer time (eq. 22).
    truth_options : dict, optional
        Passed to :class:`TruthModel` (``rtol``, ``atol_position``, …).
    s0 : array_like, shape (6,), optional
        Initial rectilinear LVLH state (m, m/s); default the problem's start, at r₀ on the line
        with rate ṙ₀ (a dispersed start for the Monte Carlo's sample-by-sample check).

    Returns
    -------
    SimulationResult

    Raises
    ------
    ScenarioError
        Unknown law, non-positive interval, an interval longer than the
        transfer time, or more than ``MAX_SIMULATED_CALLS`` guidance calls
        (refused before any work, with the count and the limit).
    ConvergenceError
        A numerical warning (division by zero, overflow, invalid value) or a
        non-finite or absurd command during the flight, or a flight that does
        not end within twice its nominal number of calls.
    """
    from ..dynamics import cw_stm
    from ..glideslope import OptimalLaw, rpop_impulse, rpop_reference
    from ..glideslope._compare import DV_SCALE_LIMIT, law_duration, velocity_scale
    from ..scenario._glideslope import MAX_SIMULATED_CALLS, guidance_calls

    if law not in LAWS:
        raise ScenarioError(f"unknown law {law!r}; use 'rpop' or 'optimal'", field="law")
    prob, orbit = _problem_and_orbit(scenario)
    if not math.isclose(orbit.omega, prob.omega, rel_tol=1e-9):
        raise ScenarioError("the glideslope problem's mean motion differs from the target's", field="glideslope")
    dt = float(prob.guidance_interval if interval is None else interval)
    if not (math.isfinite(dt) and dt > 0):
        raise ScenarioError(f"the guidance interval must be finite and > 0 s, got {interval!r}", field="interval")
    gains = PDGains() if gains is None else gains
    tm = TruthModel(orbit, frame="rectilinear", **(truth_options or {}))
    settings = getattr(scenario, "extensions", {}).get("truth")
    if tm.perturbed or (settings is not None and settings.terms):
        raise ScenarioError(
            "closed-loop glideslope flights run in the two-body truth model only (the perturbed model integrates"
            " the target with the chaser and has no guidance loop yet); remove the [truth] terms to fly the laws",
            field="truth")
    th, w = prob.theta, prob.omega
    off = np.asarray(prob.offset, dtype=float)
    e_r = np.array([math.cos(th), math.sin(th)])  # (x, z)
    e_t = np.array([-math.sin(th), math.cos(th)])
    ref0 = rpop_reference(th, w, prob.r0, prob.rf, prob.rdotf, offset_z=off[1])
    T = law_duration(prob, law, duration, ref0)
    if dt > T:
        raise ScenarioError(
            f"the guidance interval {dt:g} s is longer than the transfer time {T:.6g} s; give an interval ≤ the"
            " transfer time (the paper calls guidance every 1 s)",
            field="interval",
        )

    n_calls = guidance_calls(T, dt, MAX_SIMULATED_CALLS, f"the closed-loop {law} simulation")
    # One call's Δv beyond the bound for the whole approach is a broken command, not a result.
    dv_limit = DV_SCALE_LIMIT * velocity_scale(prob, T)
    with warnings.catch_warnings(), np.errstate(divide="raise", over="raise", invalid="raise"):
        warnings.simplefilter("error", RuntimeWarning)
        try:
            return _fly(prob, orbit, law, dt, T, gains, tm, off, e_r, e_t, th, w, n_calls, dv_limit, progress,
                        cw_stm, OptimalLaw, rpop_impulse, s0)
        except (FloatingPointError, RuntimeWarning, OverflowError, ZeroDivisionError) as exc:
            raise ConvergenceError(
                f"the closed-loop {law} simulation hit a numerical error ({type(exc).__name__}: {exc}); "
                "no result is reported"
            ) from None


def _check_arrival(prob, law, r_f, rd_f, dt, T, calls) -> None:
    """A flight that does not end at (r_f, ṙ_f) to :data:`ARRIVAL_TOL` of the approach is an error, not a result."""
    from ..glideslope._compare import velocity_scale

    span = prob.r0 - prob.rf
    V = velocity_scale(prob, T)
    miss_r, miss_v = abs(r_f - prob.rf) / span, abs(rd_f - prob.rdotf) / V
    if not (miss_r <= ARRIVAL_TOL and miss_v <= ARRIVAL_TOL):
        raise ConvergenceError(
            f"the closed-loop {law} flight ended at range {r_f:.6g} m, rate {rd_f:.6g} m/s instead of rf ="
            f" {prob.rf:.6g} m, rdotf = {prob.rdotf:.6g} m/s: it misses by {miss_r:.2g} of the approach's span and"
            f" {miss_v:.2g} of its velocity scale {V:.3g} m/s (tolerance {ARRIVAL_TOL:g}); {calls} guidance"
            f" call{'s do' if calls != 1 else ' does'} not resolve a {T:.6g}-s approach at {dt:g} s each: give a shorter"
            " guidance_interval (or a longer duration)")


def _fly(prob, orbit, law, dt, T, gains, tm, off, e_r, e_t, th, w, n_calls, dv_limit, progress,
         cw_stm, OptimalLaw, rpop_impulse, s0=None):
    """The guidance loop of :func:`simulate_glideslope` (numerical warnings are errors here)."""
    s = np.zeros(6)
    s[[0, 2]] = off + prob.r0 * e_r
    s[[3, 5]] = prob.rdot0 * e_r
    if s0 is not None:
        s = np.array(s0, dtype=float).reshape(6)
        if not np.all(np.isfinite(s)):
            raise ScenarioError("the initial state s0 must be 6 finite numbers (m, m/s)", field="s0")
    y = _lvc_to_relative(orbit, 0.0, s, "rectilinear")
    atol = np.array([tm.atol_position] * 3 + [tm.atol_velocity] * 3)
    base, _ = tm._rhs()
    idx = [0, 2, 3, 5]
    C = cw_stm(w, dt)[np.ix_(idx, idx)]
    opt = OptimalLaw.for_offset(th, w, off[1]) if law == "optimal" else None

    times, states, controls = [0.0], [s.copy()], []
    dv_sum = u2_sum = 0.0
    t = 0.0
    bar = make_progress(progress, int(math.ceil(T)), f"glideslope {law}", unit="simulated second")
    n_rhs = 0
    end_tol = 1e-9 * max(T, 1.0)
    calls = 0
    # RPOP ends by its own law (arrival, t_go → 0, the short last step): a dispersed start may take
    # longer than the nominal T; the optimal law flies its fixed transfer time.
    while law == "rpop" or T - t > end_tol:
        calls += 1
        if calls > 2 * n_calls + 2:
            bar.close()
            raise ConvergenceError(
                f"the closed-loop {law} simulation did not end within {2 * n_calls + 2} guidance calls (twice the "
                f"nominal {n_calls}); stopped at t = {t:.6g} s of {T:.6g} s"
            )
        s = _relative_to_lvc(orbit, t, y, "rectilinear")
        xz, vxz = s[[0, 2]], s[[3, 5]]
        if law == "rpop":
            r_now = float((xz - off) @ e_r)
            if r_now - prob.rf <= 1e-9 * prob.r0:
                break
            dv2, t_go = rpop_impulse(th, w, s[idx], prob.rf, prob.rdotf, dt, offset=tuple(off), stm=C)
            if t_go <= end_tol:
                break
            step = min(dt, t_go)
            u = np.array([dv2[0], 0.0, dv2[1]])
            s2 = s.copy()
            s2[3:] += u  # rectilinear: an LVLH impulse adds exactly to (ẋ, ẏ, ż)
            y = _lvc_to_relative(orbit, t, s2, "rectilinear")
            mag = float(np.linalg.norm(u))
            dv_sum += mag
            u2_sum += mag * mag / dt
            rhs = base
            T_eff = t + step
        else:
            step = min(dt, T - t)
            r, tt = (xz - off) @ e_r, (xz - off) @ e_t
            rd, td = vxz @ e_r, vxz @ e_t
            ur_s, ut_s = opt.command(float(r), float(rd), T - t, prob.rf, prob.rdotf)
            sc_ = math.sin(th) * math.cos(th)
            ur = ur_s - 2 * w * td - 3 * w * w * sc_ * tt  # eq. (57)
            ut = ut_s - 3 * w * w * math.cos(th) ** 2 * tt - gains.kp * tt - gains.kd * td  # eq. (58)
            uy = -gains.ky * s[4]  # eq. (59)
            uxz = ur * e_r + ut * e_t  # eqs. (7)–(8)
            u = np.array([uxz[0], uy, uxz[1]])
            mag = float(np.linalg.norm(u))
            dv_sum += mag * step
            u2_sum += mag * mag * step
            rhs = _controlled_rhs(tm, u)
            T_eff = t + step
        if not (mag * (1.0 if law == "rpop" else step) <= dv_limit):
            bar.close()
            raise ConvergenceError(
                f"the {law} law commanded {'an impulse' if law == 'rpop' else 'an acceleration'} of {mag:.4g} "
                f"{'m/s' if law == 'rpop' else 'm/s²'} at t = {t:.6g} s, more Δv in one call than the bound for the "
                f"whole approach ({dv_limit:.4g} m/s); no result is reported"
            )
        sol = solve_ivp(rhs, (t, T_eff), y, method=tm.method, rtol=tm.rtol, atol=atol)
        if sol.status != 0:
            raise ConvergenceError(f"two-body integration failed at t = {t:.3f} s: {sol.message}")
        n_rhs += sol.nfev
        y = sol.y[:, -1]
        t = T_eff
        controls.append(u)
        times.append(t)
        states.append(_relative_to_lvc(orbit, t, y, "rectilinear"))
        bar.update(int(t))
        if law == "rpop" and step < dt:
            break
    bar.close()
    s = states[-1]
    r_f = float((s[[0, 2]] - off) @ e_r)
    rd_f = float(s[[3, 5]] @ e_r)
    _check_arrival(prob, law, r_f, rd_f, dt, t, calls)
    return SimulationResult(
        law=law, times=np.array(times), states=np.array(states), controls=np.array(controls).reshape(-1, 3),
        total_dv=dv_sum, integrated_u2=u2_sum, duration=t, final_range=r_f, final_range_rate=rd_f,
        problem=prob, truth=tm, info={"interval": dt, "n_rhs": n_rhs},
    )


def _bench_scenarios():
    """(name, problem, law) of the benchmark: the paper's 3000-s V-bar approach at 1 Hz, both laws."""
    from pathlib import Path

    from ..scenario import load_scenario

    root = Path(__file__).resolve().parents[3]
    sc = load_scenario(root / "problems" / "glideslope-vbar-shuttle.toml")
    return [("V-bar 300 ft, 3000 s", sc, "rpop"), ("V-bar 300 ft, 3000 s", sc, "optimal")]
