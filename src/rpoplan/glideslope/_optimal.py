"""Optimal fixed-direction (glideslope) guidance law of Zanetti & Clark.

The vehicle stays on the straight line of approach (t = ṫ = 0), so the only
free control is the radial acceleration u_r; the transversal one is whatever
holds the line (eq. 35)::

    ṙ = v,   v̇ = 3ω² sin²θ r + u_r                      (eqs. 37–38)
    u_t* = 2ω v − 3ω² r sinθ cosθ                        (eq. 35)
    J = ½ ∫ (u_r² + u_t²) dt                             (eq. 36)

Pontryagin gives u_r = −λ_v (eq. 43) and the linear state–costate system
ẋ = A x, x = [r, v, λ_r, λ_v] (eqs. 44–45), solved with the state transition
matrix Φ = e^{AΔt} (eq. 46) and the initial costates of eq. (47).

Φ and its five evaluations are in :mod:`._stm`; for spans where Φ's
growing modes e^{aωΔt} would cancel, the costates come from the modal form
of :mod:`._modal`, and J* from quadrature of the stable trajectory.

Lengths in metres, times in seconds, ω in rad/s throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._errors import ScenarioError
from .._validate import finite_positive
from ._geometry import VBAR_SIN, check_theta, line_trig
from ._modal import MIN_SPAN, SHORT_SPAN, ModalArc, Modes, quadrature_nodes

from ._stm import CayleyHamilton

__all__ = ["OptimalLaw", "OptimalSolution", "optimal_solution", "BOUNDARY_TOL"]


def _check_span(omega: float, dt, field: str) -> float:
    """Δt as a float, or a ScenarioError if it is not finite or ωΔt < :data:`MIN_SPAN`."""
    x = finite_positive(dt)
    if x is None:
        raise ScenarioError(f"{field.replace('_', ' ')} must be finite and > 0 s, got {dt!r}", field=field)
    if omega * x < MIN_SPAN:
        raise ScenarioError(
            f"{field.replace('_', ' ')} {x!r} s is too short: ωΔt = {omega * x:.3g} < {MIN_SPAN:g} "
            f"(the costates grow like 1/(ωΔt)³ and underflow/overflow below it); give at least "
            f"{MIN_SPAN / omega:.3g} s",
            field=field,
        )
    return x


@dataclass(frozen=True, eq=False)
class OptimalLaw:
    """The optimal glideslope law, callable every guidance step.

    Build once (eigenvalues, A^k and the modal data precomputed); :meth:`command`
    then gives the acceleration from the current range, range rate and time to go.

    Attributes
    ----------
    theta, omega : float
        Approach angle (rad) and mean motion (rad/s).
    c3 : float
        Range shift that absorbs a docking-port offset, m: the law works on
        r − c₃ with c₃ = −z_offset / sin θ (eq. 16), which turns the offset
        dynamics r̈ = 3ω² sinθ (r sinθ + z_off) + u_r back into eq. (38).
    ch : CayleyHamilton
        Φ for short spans (a ωΔt < :data:`~rpoplan.glideslope._modal.SHORT_SPAN`).
    modes : Modes
        The separated-exponential form for longer spans (see ``_modal``).
    """

    theta: float
    omega: float
    c3: float = 0.0
    ch: CayleyHamilton = field(default=None, repr=False)  # type: ignore[assignment]
    modes: Modes = field(default=None, repr=False)  # type: ignore[assignment]

    def __post_init__(self):
        if self.ch is None:
            object.__setattr__(self, "ch", CayleyHamilton.from_angle(self.theta, self.omega))
        if self.modes is None:
            object.__setattr__(self, "modes", Modes.from_angle(self.ch.theta))
        sc = self.modes.s * self.modes.c
        object.__setattr__(self, "_sc", sc)

    @classmethod
    def for_offset(cls, theta: float, omega: float, offset_z: float = 0.0) -> "OptimalLaw":
        """Law for a docking-port offset with vertical component ``offset_z`` (m).

        Parameters
        ----------
        theta : float
            Approach angle, rad.
        omega : float
            Mean motion, rad/s.
        offset_z : float
            z component of the docking-port offset, m.

        Returns
        -------
        law : OptimalLaw
            The law with c₃ = −offset_z / sin θ (0 on the V-bar).

        Raises
        ------
        ScenarioError
            A nonzero ``offset_z`` on a V-bar approach.
        """
        th = check_theta(theta)
        s, _ = line_trig(th)
        if offset_z != 0.0 and s == 0.0:
            raise ScenarioError(
                f"the optimal law with a vertical docking-port offset ({offset_z!r} m) on a V-bar "
                f"approach (|sin θ| < {VBAR_SIN:g}) is not implemented: the offset adds a constant to u_t "
                "(eq. 9) that the closed form of eq. (47) does not cover; set the z offset to 0",
                field="offset",
            )
        return cls(theta=th, omega=omega, c3=(-offset_z / s if s != 0.0 else 0.0))

    def short_span(self, t_go: float) -> bool:
        """True when eq. (47) through Φ is used for this time to go (a ωΔt < SHORT_SPAN).

        Parameters
        ----------
        t_go : float
            Time to go, s.

        Returns
        -------
        bool
            The Cayley–Hamilton Φ is used (else the separated-exponential form).
        """
        return self.ch.a * self.omega * t_go < SHORT_SPAN

    def costates(self, r, rdot, t_go, rf, rdotf) -> tuple[float, float]:
        """Initial costates (λ_r, λ_v) of the remaining arc (eq. 47, evaluated stably).

        Short spans (a ωΔt < SHORT_SPAN): eq. (47) with the Cayley–Hamilton Φ,
        whose α_k are free of cancellation there.  Longer spans: the boundary
        solve of the separated-exponential form (``_modal``), which never forms
        e^{+aωΔt}; eq. (47) through Φ_rλ⁻¹ would lose (a − b)ωΔt/ln 10 digits.

        Parameters
        ----------
        r, rdot : float
            Current range (m) and range rate (m/s).
        t_go : float
            Time to go, s (> 0).
        rf, rdotf : float
            Final range (m) and range rate (m/s).

        Returns
        -------
        lam_r, lam_v : float
            The costates now, m/s³ and m/s² (u_r = −λ_v).
        """
        w = self.omega
        t_go = _check_span(w, t_go, "t_go")
        R, Rf = r - self.c3, rf - self.c3
        if self.short_span(t_go):
            (p00, p01, p10, p11), (q00, q01, q10, q11) = self.ch.top_blocks(t_go)
            e0 = Rf - (p00 * R + p01 * rdot)
            e1 = rdotf - (p10 * R + p11 * rdot)
            det = q00 * q11 - q01 * q10  # 2×2 inverse of Φ_rλ (eqs. 67/74 in general form)
            return (q11 * e0 - q01 * e1) / det, (q00 * e1 - q10 * e0) / det
        lr, lv = self.modes.initial_costates((R, rdot / w), (Rf, rdotf / w), w * t_go)
        return lr * w**3, lv * w * w

    def command(self, r: float, rdot: float, t_go: float, rf: float, rdotf: float) -> tuple[float, float]:
        """(u_r, u_t), m/s², from the current state and the time to go.

        u_r = −λ_v(now) with the costates of eq. (47) re-solved from the current
        state (eq. 43); u_t = 2ω ṙ − 3ω² (r − c₃) sinθ cosθ (eq. 35).

        Parameters
        ----------
        r, rdot : float
            Current range (m) and range rate (m/s).
        t_go : float
            Time to go, s (> 0).
        rf, rdotf : float
            Final range (m) and range rate (m/s).

        Returns
        -------
        u_r, u_t : float
            The commanded radial (along the approach line) and transversal accelerations, m/s².
        """
        _, lam_v = self.costates(r, rdot, t_go, rf, rdotf)
        w = self.omega
        return -lam_v, 2 * w * rdot - 3 * w * w * self._sc * (r - self.c3)

    def commands(self, r, rdot, t_go: float, rf: float, rdotf: float) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`command` for arrays of ranges and rates sharing one time to go (a fleet flown together).

        The costates are linear in the state (eq. 47): short spans evaluate the same
        expressions on the arrays; longer ones superpose the modal solve's response to
        unit initial states and to the final condition.

        Parameters
        ----------
        r, rdot : array_like
            Ranges (m) and range rates (m/s).
        t_go : float
            Time to go, s (shared).
        rf, rdotf : float

        Returns
        -------
        u_r, u_t : ndarray
            m/s², shaped like ``r``.
        """
        r = np.asarray(r, dtype=float)
        rdot = np.asarray(rdot, dtype=float)
        w = self.omega
        if self.short_span(_check_span(w, t_go, "t_go")):
            return self.command(r, rdot, t_go, rf, rdotf)
        R, Rf = r - self.c3, rf - self.c3
        span = w * t_go
        _, v_r = self.modes.initial_costates((1.0, 0.0), (0.0, 0.0), span)
        _, v_v = self.modes.initial_costates((0.0, 1.0), (0.0, 0.0), span)
        _, v_f = self.modes.initial_costates((0.0, 0.0), (Rf, rdotf / w), span)
        lam_v = (v_r * R + v_v * (rdot / w) + v_f) * w * w
        return -lam_v, 2 * w * rdot - 3 * w * w * self._sc * (r - self.c3)

    def transversal(self, r, rdot):
        """u_t* of eq. (35) (with the offset shift), m/s²; broadcasts.

        Parameters
        ----------
        r, rdot : float or array_like
            Range (m) and range rate (m/s).

        Returns
        -------
        u_t : float or ndarray
            The optimal transversal acceleration, m/s², broadcast over ``r`` and ``rdot``.
        """
        w = self.omega
        return 2 * w * np.asarray(rdot) - 3 * w * w * self._sc * (np.asarray(r) - self.c3)


@dataclass(eq=False)
class OptimalSolution:
    """Open-loop optimal glideslope trajectory from (r₀, ṙ₀) to (r_f, ṙ_f) in ``duration``.

    Attributes
    ----------
    law : OptimalLaw
    x0 : ndarray, shape (4,)
        [r₀ − c₃, ṙ₀, λ_r(0), λ_v(0)] (eq. 47).
    duration : float
        s.
    objective : float
        J* = ½ ∫ (u_r² + u_t²) dt, m²/s³, by Gauss–Legendre quadrature of the
        stable trajectory on panels graded towards both ends (every term ≥ 0).
        (The costate identity J* = ½(λ(0)ᵀx(0) − λ(t_f)ᵀx(t_f)) is exact but a
        cancelling difference: it lost all digits at ωΔt ≈ 22, and also cancels
        when r₀ ≈ r_f.)
    arc : ModalArc or None
        The separated-exponential form (spans a ωΔt ≥ SHORT_SPAN), else None
        and :meth:`state` uses Φ(t) x0.
    boundary_residual : float
        max(|r(t_f) − r_f|, |ṙ(t_f) − ṙ_f| t_f) / L of the evaluated
        trajectory, L = max(|r₀ − c₃|, |r_f − c₃|, |ṙ₀| t_f, |ṙ_f| t_f): the
        closed form's own check.
    """

    law: OptimalLaw
    x0: np.ndarray
    duration: float
    objective: float
    arc: ModalArc | None = None
    boundary_residual: float = 0.0

    def state(self, t) -> np.ndarray:
        """[r, v, λ_r, λ_v] at ``t`` (s), shape ``np.shape(t) + (4,)``; r includes c₃ back.

        Parameters
        ----------
        t : float or array_like
            Time since the start, s.

        Returns
        -------
        x : ndarray, shape ``np.shape(t) + (4,)``
            Range (m), range rate (m/s), λ_r (m/s³) and λ_v (m/s²) at each time.
        """
        t = np.asarray(t, dtype=float)
        w = self.law.omega
        if self.arc is None:
            X = self.law.ch.stm(t) @ self.x0
        else:
            X = self.arc.state(w * t) * np.array([1.0, w, w**3, w**2])
        X[..., 0] += self.law.c3
        return X

    def range(self, t):
        """The range r(t) of the optimal trajectory.

        Parameters
        ----------
        t : float or array_like
            Time since the start, s.

        Returns
        -------
        r : ndarray
            Range at each time, m, shaped as ``t``.
        """
        return self.state(t)[..., 0]

    def range_rate(self, t):
        """The range rate ṙ(t) of the optimal trajectory.

        Parameters
        ----------
        t : float or array_like
            Time since the start, s.

        Returns
        -------
        rdot : ndarray
            Range rate at each time, m/s, shaped as ``t``.
        """
        return self.state(t)[..., 1]

    def controls(self, t) -> tuple[np.ndarray, np.ndarray]:
        """(u_r*(t), u_t*(t)), m/s² (eqs. 48 corrected and 35).

        Parameters
        ----------
        t : float or array_like
            Time since the start, s.

        Returns
        -------
        u_r, u_t : ndarray
            Radial and transversal accelerations at each time, m/s², shaped as ``t``.
        """
        X = self.state(t)
        return -X[..., 3], self.law.transversal(X[..., 0], X[..., 1])


def optimal_solution(theta, omega, r0, rdot0, rf, rdotf, duration, *, offset_z=0.0) -> OptimalSolution:
    """Solve the optimal glideslope problem in closed form (eqs. 44–48), stably for any span.

    Parameters
    ----------
    theta : float
        Approach angle, rad.
    omega : float
        Mean motion, rad/s.
    r0, rdot0, rf, rdotf : float
        Boundary range (m) and range rate (m/s), docking port to docking port.
    duration : float
        Transfer time t_f − t₀, s (> 0, ωΔt ≥ MIN_SPAN).
    offset_z : float
        z component of the docking-port offset (eq. 4), m.

    Returns
    -------
    solution : OptimalSolution
        The law, x0 = [r₀ − c₃, ṙ₀, λ_r(0), λ_v(0)] (eq. 47), the ``objective``
        J* = ½∫(u_r² + u_t²) dt in m²/s³, the modal ``arc`` for long spans
        (else None) and the ``boundary_residual`` (relative, ≤ :data:`BOUNDARY_TOL`).

    Raises
    ------
    ScenarioError
        Bad duration, or V-bar with a z offset.
    ConvergenceError
        The evaluated trajectory is not finite or misses its boundary
        conditions by more than :data:`BOUNDARY_TOL` (relative): the closed
        form failed its own check.
    """
    law = OptimalLaw.for_offset(theta, omega, offset_z)
    w = law.omega
    T = _check_span(w, duration, "duration")
    R0, Rf = r0 - law.c3, rf - law.c3
    x = w * T
    arc = None
    if law.short_span(T):
        lr, lv = law.costates(r0, rdot0, T, rf, rdotf)
        x0 = np.array([R0, rdot0, lr, lv])
    else:
        arc = law.modes.arc((R0, rdot0 / w), (Rf, rdotf / w), x)
        x0 = arc.state(0.0) * np.array([1.0, w, w**3, w**2])
    sol = OptimalSolution(law=law, x0=x0, duration=T, objective=math.nan, arc=arc)
    # J* by quadrature in nondimensional form: J = ω³ · ½∫ (λ̃_v² + (2ṽ − 3sc R̃)²) dτ.
    tau, wts = quadrature_nodes(x, law.modes.a)
    X = sol.state(tau / w)
    ur = X[..., 3] / (w * w)
    ut = 2 * X[..., 1] / w - 3 * law._sc * (X[..., 0] - law.c3)
    J = 0.5 * w**3 * float(wts @ (ur * ur + ut * ut))
    Xf = sol.state(T)
    L = max(abs(R0), abs(Rf), abs(rdot0) * T, abs(rdotf) * T)
    res = max(abs(Xf[0] - rf), abs(Xf[1] - rdotf) * T) / L if L > 0 else 0.0
    # J ≥ 0 by construction (a sum of squares); J* < 0 or non-finite is an error, never a result.
    if not (math.isfinite(J) and J >= 0.0 and np.all(np.isfinite(x0)) and res <= BOUNDARY_TOL):
        from .._errors import ConvergenceError

        raise ConvergenceError(
            f"the optimal-law closed form failed its own check (θ = {law.theta!r} rad, ωΔt = {x:.6g}): "
            f"J* = {J!r}, boundary residual {res:.3g} (relative, limit {BOUNDARY_TOL:g}); "
            "the boundary values are beyond what double precision resolves for this span"
        )
    sol.objective = J
    sol.boundary_residual = float(res)
    return sol


#: Largest relative boundary-condition residual the closed form may leave (its own check):
#: measured ≤ 1.7e-12 for ωΔt from 1e-4 to 200 (the grid of tests/test_glideslope_stable.py).
BOUNDARY_TOL = 1e-9
