"""RPOP (Space Shuttle) glideslope reference trajectory (Zanetti & Clark eqs. 11–24).

With no radial thrust (plume impingement) the range obeys eq. (11)::

    r̈ − 3ω² sin²θ r = 3ω² z_off sinθ

whose solution for sin θ ≠ 0 is (eqs. 12–16)::

    r(t) = c₁ cosh(mt) + c₂ sinh(mt) + c₃,   m = √3 |sinθ| ω,
    c₁ = r₀ − c₃,  c₂ = ṙ₀/m,  c₃ = −z_off / sinθ.

(The text has m = √3 sinθ ω; only m² enters the ODE and c₂ sinh(mt) is even
in m, so |sin θ| is used to keep m > 0 in the inverse hyperbolic functions.)
The initial rate is back-propagated from (r_f, ṙ_f) (eqs. 19/20) and the
transfer time solves eq. (21)::

    (r_f − c₃) cosh(m t_f) − (ṙ_f/m) sinh(m t_f) = c₁

analytically (eq. 22) or by Newton–Raphson.  For V-bar (sin θ = 0), r̈ = 0
and r = r₀ + ṙ_f t (eqs. 23–24): the final rate must be closing.

The thrust is purely transversal, u_t of eq. (9).  The Shuttle flies it with
impulses: at every guidance call the burn that puts the vehicle back on the
(re-computed) nominal trajectory at the next call (:func:`rpop_impulse`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._errors import ConvergenceError, ScenarioError
from .._validate import number
from ._geometry import check_theta, line_trig, radial_unit, required_transversal_accel

__all__ = ["RpopReference", "rpop_reference", "rpop_transfer_time", "rpop_impulse", "rpop_impulses"]

_TF_METHODS = ("analytic", "newton")


def _check_bounds(theta, omega, r0, rf, rdotf, offset_z):
    """Validate the RPOP boundary conditions; return (θ, ω, m, c₃) or raise."""
    th = check_theta(theta)
    w = number(omega, "omega")
    if w <= 0:
        raise ScenarioError(f"mean motion must be > 0 rad/s, got {w!r}", field="omega")
    r0, rf, rdotf, offset_z = (number(v, f) for v, f in ((r0, "r0"), (rf, "rf"), (rdotf, "rdotf"), (offset_z, "offset")))
    s, _ = line_trig(th)
    if s == 0.0:  # V-bar or minus V-bar (is_vbar)
        if rdotf >= 0.0:
            raise ScenarioError(
                f"a V-bar approach (sin θ = 0) flies at constant range rate (eq. 24), so it needs a "
                f"closing final rate rdotf < 0, got {rdotf!r}; give e.g. rdotf = -0.1 (ft/s in a ft scenario)",
                field="rdotf",
            )
        return th, w, 0.0, 0.0
    m, c3 = _line_constants(s, w, offset_z)
    if rdotf > 0.0:
        raise ScenarioError(
            f"the final range rate must be closing or zero (rdotf ≤ 0), got {rdotf!r}", field="rdotf"
        )
    if not (r0 - c3 > rf - c3 >= 0.0):
        raise ScenarioError(
            f"the glideslope law cannot reach r_f = {rf!r} from r_0 = {r0!r} (need r_0 > r_f ≥ c₃ = {c3!r}, "
            "the range where the free motion r̈ = m²(r − c₃) has its equilibrium); give rf < r0",
            field="rf",
        )
    if rf - c3 == 0.0 and rdotf == 0.0:
        raise ScenarioError(
            "reaching r_f = c₃ (zero range, zero offset) with zero final rate takes infinite time "
            "(r = c₃ is the equilibrium of eq. 11); give a closing final rate rdotf < 0",
            field="rdotf",
        )
    return th, w, m, c3


def _line_constants(s: float, w: float, offset_z: float) -> tuple[float, float]:
    """(m, c₃) of eqs. (13) and (16) for sin θ = s: m = √3 |s| ω, c₃ = −offset_z / s; (0, 0) on the V-bar."""
    if s == 0.0:
        return 0.0, 0.0
    return math.sqrt(3.0) * abs(s) * w, -offset_z / s


#: (acosh, asinh, log) for one range (floats) or many (arrays): the formulas below are written once for both.
_SCALAR = (math.acosh, math.asinh, math.log)
_ARRAY = (np.arccosh, np.arcsinh, np.log)


def _tf_analytic(m: float, R0, Rf: float, rdotf: float, fns=_SCALAR):
    """Eq. (22) for shifted ranges R = r − c₃ (exact also with an offset), m > 0.

    ``R0`` is a float (``fns`` :data:`_SCALAR`) or an array of initial ranges (:data:`_ARRAY`): the branch
    depends only on R_f and ṙ_f, common to all.
    """
    acosh, asinh, log = fns
    if rdotf == 0.0:
        return acosh(R0 / Rf) / m
    k = m * Rf / rdotf  # ≤ 0: rdotf < 0, Rf ≥ 0
    if abs(k) < 1.0:
        phi = math.atanh(-k)
        return (asinh(-m * R0 * math.cosh(phi) / rdotf) - phi) / m
    if abs(k) > 1.0:
        phi = math.atanh(-rdotf / (m * Rf))  # the text has −ṙ_f/(m ṙ_f): typo
        return (acosh(-m * R0 * math.sinh(phi) / rdotf) - phi) / m
    # |m r_f / ṙ_f| = 1, between the cases of eq. (22): R_f e^{m t_f} = R₀.
    return log(R0 / Rf) / m


def _rdot0(m: float, R0, rdotf: float, tf, cosh, sinh):
    """The initial rate of the reference, eq. (20) (rather than 19: no cancellation when ṙ_f = 0 and for short
    arcs), for floats (``math``'s cosh and sinh) or arrays (numpy's)."""
    return (rdotf - m * R0 * sinh(m * tf)) / cosh(m * tf)


def _tf_newton(m, R0, Rf, rdotf, guess=None, tol=1e-13, maxiter=60) -> float:
    """Newton–Raphson on eq. (21) in x = m t_f: f(x) = R_f cosh x − (ṙ_f/m) sinh x − R₀."""
    B = rdotf / m
    f = lambda x: Rf * math.cosh(x) - B * math.sinh(x) - R0  # noqa: E731
    df = lambda x: Rf * math.sinh(x) - B * math.cosh(x)  # noqa: E731  (> 0 for x > 0)
    # Start right of the root: f is convex increasing there, so Newton decreases
    # monotonically to it.  x₀ solves the dominant exponential: (R_f − B)/2 e^x = R₀.
    x = guess * m if guess else max(math.log(2.0 * R0 / (Rf - B)) + 1.0, 1.0)
    history = []
    for _ in range(maxiter):
        fx = f(x)
        history.append((x / m, fx))
        d = df(x)
        if d <= 0.0:
            break
        step = fx / d
        x -= step
        if abs(step) <= tol * max(1.0, abs(x)):
            return x / m
    raise ConvergenceError(
        f"Newton's method on eq. (21) did not converge in {maxiter} iterations "
        f"(r0 = {R0!r}, rf = {Rf!r}, rdotf = {rdotf!r}, shifted by c3)",
        history,
    )


def rpop_transfer_time(theta, omega, r0, rf, rdotf, *, offset_z=0.0, method="analytic") -> float:
    """Transfer time t_f of the RPOP glideslope, s.

    Solves eq. (21), (r_f − c₃) cosh(m t_f) − (ṙ_f/m) sinh(m t_f) = r₀ − c₃:
    ``method="analytic"`` by eq. (22) (three cases, plus the limit
    |m r_f/ṙ_f| = 1 between them, t_f = ln(r₀/r_f)/m), ``"newton"`` by
    Newton–Raphson.  With an offset the same formulas hold in R = r − c₃.
    V-bar: t_f = (r_f − r₀)/ṙ_f (eq. 24).

    Parameters
    ----------
    theta, omega, r0, rf, rdotf, offset_z
        As for :func:`rpop_reference` (rad, rad/s, m, m/s).
    method : {"analytic", "newton"}
        How eq. (21) is solved.

    Returns
    -------
    t_f : float
        Transfer time from r₀ to r_f on the RPOP nominal, s (> 0).

    Raises
    ------
    ScenarioError
        Unknown method, or boundary conditions the law cannot fly (r₀ ≤ r_f,
        an opening final rate, a V-bar approach without a closing rate).
    ConvergenceError
        Newton–Raphson did not converge.
    """
    if method not in _TF_METHODS:
        raise ScenarioError(f"unknown method {method!r}; use 'analytic' or 'newton'", field="method")
    th, w, m, c3 = _check_bounds(theta, omega, r0, rf, rdotf, offset_z)
    if m == 0.0:
        if not r0 > rf:
            raise ScenarioError(f"the glideslope law cannot reach r_f = {rf!r} from r_0 = {r0!r}; give rf < r0", field="rf")
        return (rf - r0) / rdotf
    R0, Rf = r0 - c3, rf - c3
    return _tf_analytic(m, R0, Rf, rdotf) if method == "analytic" else _tf_newton(m, R0, Rf, rdotf)


@dataclass(frozen=True)
class RpopReference:
    """The RPOP nominal trajectory r(t) = c₁ cosh(mt) + c₂ sinh(mt) + c₃ (eq. 12).

    Attributes
    ----------
    theta, omega : float
        rad, rad/s.
    r0, rdot0 : float
        Initial range (m) and the rate the law requires there (m/s, eq. 19/20);
        the vehicle's actual initial rate is not an input — the first burn
        puts it on this trajectory.
    rf, rdotf, duration : float
        Final range (m), rate (m/s) and transfer time (s).
    m, c1, c2, c3 : float
        Eqs. (13)–(16); m = 0 for V-bar, where r = r₀ + ṙ_f t.
    offset_z : float
        z docking-port offset, m.
    """

    theta: float
    omega: float
    r0: float
    rdot0: float
    rf: float
    rdotf: float
    duration: float
    m: float
    c1: float
    c2: float
    c3: float
    offset_z: float = 0.0

    def range(self, t):
        """r(t), m (eq. 12 or 24).

        Parameters
        ----------
        t : float or array_like
            Time since the start of the approach, s.

        Returns
        -------
        r : ndarray
            Nominal range along the approach line at ``t``, m, shaped as ``t``.
        """
        t = np.asarray(t, dtype=float)
        if self.m == 0.0:
            return self.r0 + self.rdot0 * t
        return self.c1 * np.cosh(self.m * t) + self.c2 * np.sinh(self.m * t) + self.c3

    def range_rate(self, t):
        """ṙ(t), m/s.

        Parameters
        ----------
        t : float or array_like
            Time since the start of the approach, s.

        Returns
        -------
        rdot : ndarray
            Nominal range rate at ``t``, m/s, shaped as ``t`` (negative while closing).
        """
        t = np.asarray(t, dtype=float)
        if self.m == 0.0:
            return np.full_like(t, self.rdot0)
        return self.m * (self.c1 * np.sinh(self.m * t) + self.c2 * np.cosh(self.m * t))

    def transversal_accel(self, t):
        """u_t(t) on the nominal, eq. (9), m/s².

        Parameters
        ----------
        t : float or array_like
            Time since the start of the approach, s.

        Returns
        -------
        u_t : ndarray
            The transversal acceleration that holds the nominal on the approach line, m/s², shaped as ``t``.
        """
        return required_transversal_accel(self.theta, self.omega, self.range(t), self.range_rate(t), self.offset_z)


def rpop_reference(theta, omega, r0, rf, rdotf, *, offset_z=0.0, method="analytic") -> RpopReference:
    """Build the RPOP reference trajectory from r₀ to (r_f, ṙ_f).

    Parameters
    ----------
    theta : float
        Approach angle, rad, in [−π, π].
    omega : float
        Mean motion, rad/s.
    r0, rf : float
        Initial and final range along the line of approach, m, r₀ > r_f ≥ 0.
    rdotf : float
        Final range rate, m/s, ≤ 0 (< 0 for V-bar).
    offset_z : float
        z component of the docking-port offset of eq. (4), m.
    method : {"analytic", "newton"}
        How eq. (21) is solved for t_f.

    Returns
    -------
    reference : RpopReference
        The nominal r(t) with m, c₁, c₂, c₃ (eqs. 13–16), the transfer time
        (s) and the initial rate the law requires, ṙ₀ from eq. (20) (m/s);
        for V-bar m = c₁ = c₂ = c₃ = 0 and ṙ₀ = ṙ_f.

    Raises
    ------
    ScenarioError, ConvergenceError
        As for :func:`rpop_transfer_time`.
    """
    tf = rpop_transfer_time(theta, omega, r0, rf, rdotf, offset_z=offset_z, method=method)
    th, w, m, c3 = _check_bounds(theta, omega, r0, rf, rdotf, offset_z)
    if m == 0.0:
        return RpopReference(th, w, float(r0), float(rdotf), float(rf), float(rdotf), tf, 0.0, 0.0, 0.0, 0.0, float(offset_z))
    c1 = r0 - c3
    rdot0 = _rdot0(m, c1, rdotf, tf, math.cosh, math.sinh)
    return RpopReference(th, w, float(r0), rdot0, float(rf), float(rdotf), tf, m, c1, rdot0 / m, c3, float(offset_z))


def rpop_impulse(theta, omega, state, rf, rdotf, interval, *, offset=(0.0, 0.0), stm=None) -> tuple[np.ndarray, float]:
    """The RPOP burn at one guidance call.

    Re-computes the reference trajectory from the current range (the RPOP
    reference "is recalculated by the guidance algorithm at each call") and
    returns the impulse that puts the vehicle on it at the next call, by CW
    targeting over ``min(interval, t_go)``::

        p(t + Δ) = Φ_pp p + Φ_pv v⁺  →  v⁺ = Φ_pv⁻¹ (p_nom(Δ) − Φ_pp p)

    Parameters
    ----------
    theta, omega : float
        rad, rad/s.
    state : array_like, shape (4,)
        In-plane CG-to-CG LVLH state (x, z, ẋ, ż), m and m/s.
    rf, rdotf : float
        Final range (m) and rate (m/s).
    interval : float
        Guidance interval, s.
    offset : (float, float)
        Docking-port offset (x, z), m.
    stm : ndarray, optional
        Precomputed 4×4 in-plane CW matrix for ``interval`` (ordering x, z, ẋ, ż).

    Returns
    -------
    dv : ndarray, shape (2,)
        Impulse (Δẋ, Δż), m/s.
    t_go : float
        Remaining transfer time on the re-computed reference, s.
    """
    from ..dynamics import cw_stm

    x = np.asarray(state, dtype=float)
    e_r = radial_unit(theta)
    r_now = float((x[:2] - np.asarray(offset)) @ e_r)
    ref = rpop_reference(theta, omega, r_now, rf, rdotf, offset_z=offset[1])
    dt = min(interval, ref.duration)
    if stm is None or dt != interval:
        C = cw_stm(omega, dt)[np.ix_([0, 2, 3, 5], [0, 2, 3, 5])]
    else:
        C = stm
    p_nom = np.asarray(offset) + float(ref.range(dt)) * e_r
    v_plus = np.linalg.solve(C[:2, 2:], p_nom - C[:2, :2] @ x[:2])
    return v_plus - x[2:], ref.duration


def rpop_impulses(theta, omega, states, rf, rdotf, interval, *, offset=(0.0, 0.0), stm=None):
    """The RPOP burn of :func:`rpop_impulse` for many vehicles at once (the same formulas on arrays).

    Parameters
    ----------
    theta, omega : float
        rad, rad/s.
    states : array_like, shape (n, 4)
        In-plane CG-to-CG LVLH states (x, z, ẋ, ż), m and m/s; every range along the line must
        exceed r_f (the caller retires the vehicles that have arrived).
    rf, rdotf : float
        Final range (m) and rate (m/s).
    interval : float
        Guidance interval, s.
    offset : (float, float)
        Docking-port offset (x, z), m.
    stm : ndarray, optional
        Precomputed 4×4 in-plane CW matrix for ``interval`` (ordering x, z, ẋ, ż).

    Returns
    -------
    dv : ndarray, shape (n, 2)
        Impulses (Δẋ, Δż), m/s.
    t_go : ndarray, shape (n,)
        Remaining transfer time of each vehicle's re-computed reference, s.
    """
    from ..dynamics import cw_stm

    x = np.asarray(states, dtype=float)
    th = check_theta(theta)
    s, _ = line_trig(th)
    w = float(omega)
    e_r = radial_unit(th)
    off = np.asarray(offset, dtype=float)
    r_now = (x[:, :2] - off) @ e_r
    m, c3 = _line_constants(s, w, off[1])
    R0, Rf = r_now - c3, rf - c3
    if m == 0.0:  # V-bar: eq. (24)
        tf = (Rf - R0) / rdotf
        dt = np.minimum(interval, tf)
        rng = r_now + rdotf * dt
    else:
        tf = _tf_analytic(m, R0, Rf, rdotf, _ARRAY)
        dt = np.minimum(interval, tf)
        rdot0 = _rdot0(m, R0, rdotf, tf, np.cosh, np.sinh)
        rng = R0 * np.cosh(m * dt) + rdot0 / m * np.sinh(m * dt) + c3  # eq. (12) with c₁ = R₀, c₂ = ṙ₀/m
    idx = [0, 2, 3, 5]
    if stm is not None and np.all(dt == interval):
        C = np.broadcast_to(stm, (x.shape[0], 4, 4))
    else:
        C = cw_stm(w, dt)[:, idx][:, :, idx]
    p_nom = off[None, :] + rng[:, None] * e_r[None, :]
    rhs = p_nom - np.einsum("nij,nj->ni", C[:, :2, :2], x[:, :2])
    # v⁺ = C_pv⁻¹ rhs, the 2 × 2 inverse written out (one per vehicle)
    a, b, c, d = C[:, 0, 2], C[:, 0, 3], C[:, 1, 2], C[:, 1, 3]
    det = a * d - b * c
    v_plus = np.stack([(d * rhs[:, 0] - b * rhs[:, 1]) / det, (a * rhs[:, 1] - c * rhs[:, 0]) / det], axis=1)
    return v_plus - x[:, 2:], tf

