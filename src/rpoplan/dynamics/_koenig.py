"""Koenig–Guffanti–D'Amico: the J2 state transition matrix in quasi-nonsingular relative orbital elements.

Koenig, A. W., Guffanti, T. and D'Amico, S., "New State Transition Matrices for Spacecraft Relative Motion in
Perturbed Orbits", J. Guid. Control Dyn. 40(7), 2017.

Relative orbital elements (ROE) of a deputy about a chief with mean elements (a, e, i, Ω, ω, M), λ = M + ω,
(eₓ, e_y) = e (cos ω, sin ω)::

    δa = (a_d − a)/a,   δλ = (λ_d − λ) + (Ω_d − Ω) cos i,   (δeₓ, δe_y) = (eₓ_d − eₓ, e_y_d − e_y),
    δiₓ = i_d − i,      δi_y = (Ω_d − Ω) sin i

(dimensionless; nonsingular for e = 0, singular only for an equatorial chief).  Under the secular J2 drift of
mean elements, with η = √(1 − e²), κ = (3/4) J2 a_e² √μ/(a^{7/2} η⁴), P = 3cos²i − 1, Q = 5cos²i − 1,
S = sin 2i::

    ω̇ = κQ,   Ω̇ = −2κ cos i,   λ̇ = n + κ(ηP + Q)

the ROE move by the differences of these rates between deputy and chief, linear in (δa, δe, δiₓ) with
δe = (eₓ δeₓ + e_y δe_y)/e, and the eccentricity vector turns by ω̇τ.  The STM is the exact Jacobian of that
secular flow at zero separation (:func:`koenig_roe_stm`)::

    δλ(τ)  = δλ + τ (d λ̇ + cos i dΩ̇),      δi_y(τ) = δi_y + τ sin i dΩ̇
    δe(τ)  = R(ω̇τ) δe + τ dω̇ J e(τ),       J e = (−e_y, eₓ),   e(τ) the chief's eccentricity vector at τ
    dẋ = A_x δa + (B_x/e)(eₓ δeₓ + e_y δe_y) + C_x δiₓ  (x = λ, ω, Ω):

    A_λ = −(3/2) n − (7/2) κ (ηP + Q),  B_λ/e = κ [4(ηP + Q)/η² − P/η],  C_λ = −κ S (3η + 5)
    A_ω = −(7/2) κ Q,                   B_ω/e = 4κQ/η²,                    C_ω = −5κ S
    A_Ω = 7κ cos i,                     B_Ω/e = −8κ cos i/η²,              C_Ω = 2κ sin i

(δa and δiₓ are constant; at J2 = 0 it is the Keplerian STM, the δλ row −(3/2) n τ δa).

The LVLH state is mapped to and from the ROE by the exact linearisation of the map from the deputy's elements
to its relative state in the chief's rectilinear LVLH (the frame of Yamanaka–Ankersen; Keplerian, rotating with
θ̇ĥ), taken by complex steps through nonsingular element-to-state formulas (:func:`roe_to_lvlh_matrix`):
Φ(t₂, t₁) = T(t₂) Φ_ROE(t₂, t₁) T(t₁)⁻¹.  The chief's mean elements drift at the secular rates.  A scenario's
target elements are osculating (the truth model's initial state): with ``osculating=True`` (as a scenario builds
the model) they map to mean elements by the first-order Brouwer–Lyddane map and the LVLH states are osculating
ones, Φ = D(t₂)⁻¹ T(t₂) Φ_ROE T(t₁)⁻¹ D(t₁) (:mod:`rpoplan.dynamics._meanosc`).  The target's anomaly, rate and radius
(sampling, event offsets in degrees) are those of its Keplerian orbit (Yamanaka–Ankersen's), an O(J2) timing
difference for degree offsets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._errors import ScenarioError
from ._gravity import J2, R_GRAVITY
from ._kepler import mean_from_true
from ._meanosc import OSCULATING_ACCEL_STEP, MeanChief, stm_accel_rows
from ._model import RelativeModel
from ._ya import YAModel

__all__ = ["KoenigModel", "koenig_roe_stm", "roe_to_lvlh_matrix", "secular_rates"]

#: Smallest sin i accepted: the quasi-nonsingular elements are singular for an equatorial chief.
MIN_SIN_INCLINATION = 1e-3


def secular_rates(a: float, e: float, inclination: float, mu: float, j2: float = J2, r_eq: float = R_GRAVITY):
    """Secular rates (λ̇, ω̇, Ω̇) of mean elements under J2 and their (A, B/e, C) coefficients (module docstring).

    Parameters
    ----------
    a : float
        Semi-major axis, m.
    e : float
        Eccentricity.
    inclination : float
        rad.
    mu : float
        m³/s².
    j2, r_eq : float
        J2 and its reference radius, m.

    Returns
    -------
    rates : dict
        ``n``, ``lam``, ``om`` (ω̇), ``node`` (Ω̇), rad/s, and ``coef``: x → (A_x, B_x/e, C_x) for x in
        ``lam``, ``om``, ``node``.
    """
    eta = math.sqrt((1.0 - e) * (1.0 + e))
    n = math.sqrt(mu / a**3)
    kap = 0.75 * j2 * r_eq**2 * math.sqrt(mu) / (a**3.5 * eta**4)
    ci, si = math.cos(inclination), math.sin(inclination)
    P, Q, S = 3.0 * ci * ci - 1.0, 5.0 * ci * ci - 1.0, math.sin(2.0 * inclination)
    coef = {
        "lam": (-1.5 * n - 3.5 * kap * (eta * P + Q), kap * (4.0 * (eta * P + Q) / eta**2 - P / eta),
                -kap * S * (3.0 * eta + 5.0)),
        "om": (-3.5 * kap * Q, 4.0 * kap * Q / eta**2, -5.0 * kap * S),
        "node": (7.0 * kap * ci, -8.0 * kap * ci / eta**2, 2.0 * kap * si),
    }
    return {"n": n, "lam": n + kap * (eta * P + Q), "om": kap * Q, "node": -2.0 * kap * ci, "coef": coef}


def koenig_roe_stm(tau, ex0: float, ey0: float, inclination: float, rates: dict) -> np.ndarray:
    """Φ_ROE(τ), shape ``np.shape(tau) + (6, 6)``, order (δa, δλ, δeₓ, δe_y, δiₓ, δi_y) (module docstring).

    Parameters
    ----------
    tau : float or array_like
        Elapsed time(s), s.
    ex0, ey0 : float or array_like
        The chief's eccentricity vector e(cos ω, sin ω) at the start (broadcast with ``tau``).
    inclination : float
        rad.
    rates : dict
        :func:`secular_rates` of the chief.

    Returns
    -------
    ndarray
    """
    tau, ex0, ey0 = np.broadcast_arrays(np.asarray(tau, float), np.asarray(ex0, float), np.asarray(ey0, float))
    c = rates["coef"]
    ci, si = math.cos(inclination), math.sin(inclination)
    out = np.zeros(tau.shape + (6, 6))
    out[..., 0, 0] = out[..., 1, 1] = out[..., 4, 4] = out[..., 5, 5] = 1.0
    # δλ
    out[..., 1, 0] = tau * (c["lam"][0] + ci * c["node"][0])
    b = c["lam"][1] + ci * c["node"][1]
    out[..., 1, 2], out[..., 1, 3] = tau * b * ex0, tau * b * ey0
    out[..., 1, 4] = tau * (c["lam"][2] + ci * c["node"][2])
    # δe: rotation by ω̇τ plus the drift of ω along J e(τ)
    w = rates["om"] * tau
    cw, sw = np.cos(w), np.sin(w)
    ex, ey = cw * ex0 - sw * ey0, sw * ex0 + cw * ey0
    out[..., 2, 2], out[..., 2, 3], out[..., 3, 2], out[..., 3, 3] = cw, -sw, sw, cw
    A, B, C = c["om"]
    for row, jv in ((2, -ey), (3, ex)):
        out[..., row, 0] += tau * A * jv
        out[..., row, 2] += tau * B * ex0 * jv
        out[..., row, 3] += tau * B * ey0 * jv
        out[..., row, 4] += tau * C * jv
    # δi_y
    A, B, C = c["node"]
    out[..., 5, 0] = tau * si * A
    out[..., 5, 2], out[..., 5, 3] = tau * si * B * ex0, tau * si * B * ey0
    out[..., 5, 4] = tau * si * C
    return out


def _state(a, lam, ex, ey, inc, node, mu):
    """ECI position and velocity (each (..., 3)) from (a, λ, eₓ, e_y, i, Ω), nonsingular for e = 0 (the equinoctial
    formulas with the node as reference direction); complex-safe for complex-step differentiation."""
    F = lam
    for _ in range(30):  # generalised Kepler's equation F − eₓ sin F + e_y cos F = λ
        d = (F - ex * np.sin(F) + ey * np.cos(F) - lam) / (1.0 - ex * np.cos(F) - ey * np.sin(F))
        F = F - d
        if np.all(np.abs(d) < 1e-15):
            break
    beta = 1.0 / (1.0 + np.sqrt(1.0 - ex * ex - ey * ey))
    cF, sF = np.cos(F), np.sin(F)
    r = a * (1.0 - ex * cF - ey * sF)
    X = a * ((1.0 - ey * ey * beta) * cF + ex * ey * beta * sF - ex)
    Y = a * ((1.0 - ex * ex * beta) * sF + ex * ey * beta * cF - ey)
    k = np.sqrt(mu * a) / r
    Xd = k * (ex * ey * beta * cF - (1.0 - ey * ey * beta) * sF)
    Yd = k * ((1.0 - ex * ex * beta) * cF - ex * ey * beta * sF)
    co, so, c_i, s_i = np.cos(node), np.sin(node), np.cos(inc), np.sin(inc)
    P = (co, so, 0.0 * co)  # the node direction
    Qv = (-so * c_i, co * c_i, s_i)  # 90° ahead in the orbit plane
    pos = np.stack([X * P[j] + Y * Qv[j] for j in range(3)], axis=-1)
    vel = np.stack([Xd * P[j] + Yd * Qv[j] for j in range(3)], axis=-1)
    return pos, vel


def _cross(u, v):
    return np.stack([u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1], u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2],
                     u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]], axis=-1)


def _lvlh(rc, vc, rd, vd):
    """The deputy's rectilinear LVLH state [x, y, z, ẋ, ẏ, ż] about the chief (complex-safe: no abs)."""
    R = np.sqrt(np.sum(rc * rc, axis=-1))
    rh = rc / R[..., None]
    h = _cross(rc, vc)
    hn = np.sqrt(np.sum(h * h, axis=-1))
    hh = h / hn[..., None]
    xh = _cross(hh, rh)
    rho, rhod = rd - rc, vd - vc
    w = rhod - _cross((hn / R**2)[..., None] * hh, rho)
    out = [np.sum(rho * xh, -1), -np.sum(rho * hh, -1), -np.sum(rho * rh, -1),
           np.sum(w * xh, -1), -np.sum(w * hh, -1), -np.sum(w * rh, -1)]
    return np.stack(out, axis=-1)


def roe_to_lvlh_matrix(a: float, lam, ex, ey, inclination: float, node, mu: float) -> np.ndarray:
    """T = ∂(LVLH state)/∂(ROE) at zero separation, shape ``np.shape(lam) + (6, 6)`` (m and m/s per unit ROE).

    The exact linearisation (complex steps, step 1e-30) of: chief mean elements + ROE → the deputy's elements →
    its state relative to the chief in the chief's rectilinear LVLH (module docstring).

    Parameters
    ----------
    a : float
        m.
    lam, ex, ey, node : array_like
        The chief's λ = M + ω, eccentricity vector and node, rad (broadcast).
    inclination : float
        rad, with |sin i| ≥ :data:`MIN_SIN_INCLINATION`.
    mu : float
        m³/s².

    Returns
    -------
    ndarray
    """
    lam, ex, ey, node = np.broadcast_arrays(*(np.asarray(v, float) for v in (lam, ex, ey, node)))
    h = 1e-30
    rc, vc = _state(a, lam, ex, ey, inclination, node, mu)
    si, ci = math.sin(inclination), math.cos(inclination)
    # The six complex steps at once, along a leading axis.
    d = (1j * h * np.eye(6)).reshape((6, 6) + (1,) * lam.ndim)
    dnode = d[5] / si
    rd, vd = _state(a * (1.0 + d[0]), lam + d[1] - dnode * ci, ex + d[2], ey + d[3], inclination + d[4],
                    node + dnode, mu)
    cols = _lvlh(rc.astype(complex), vc.astype(complex), rd, vd).imag / h  # (6 steps, ..., 6 components)
    return np.moveaxis(cols, 0, -1)


@dataclass(frozen=True)
class KoenigModel(RelativeModel):
    """Koenig–Guffanti–D'Amico J2 model of a circular or elliptic target (module docstring).

    Attributes
    ----------
    a : float
        Mean semi-major axis, m.
    e : float
        Mean eccentricity, 0 ≤ e < 1.
    inclination : float
        rad, not equatorial (|sin i| ≥ 1e-3).
    mu : float
        m³/s².
    t_ref : float
        Epoch of ``theta_ref``, s.
    theta_ref : float
        True anomaly at ``t_ref``, rad.
    raan, argument_of_perigee : float
        Ω and ω at ``t_ref``, rad.
    j2, r_eq : float
        J2 and its reference radius (EGM96 by default); j2 = 0 is the Keplerian motion (Yamanaka–Ankersen's).
    osculating : bool
        False (default): the elements are mean elements and the states the matrix maps are mean relative
        states (the paper's).  True: the elements at ``t_ref`` are osculating (a scenario's, the truth's); the
        target's mean elements are theirs under the first-order Brouwer–Lyddane map and the states are
        osculating relative states, Φ = D(t₂)⁻¹ T(t₂) Φ_ROE T(t₁)⁻¹ D(t₁) with D(t) the linearised osculating →
        mean relative state map about the mean orbit at t (:class:`rpoplan.dynamics._meanosc.MeanChief`).
    """

    a: float
    e: float
    inclination: float
    mu: float
    t_ref: float = 0.0
    theta_ref: float = 0.0
    raan: float = 0.0
    argument_of_perigee: float = 0.0
    j2: float = J2
    r_eq: float = R_GRAVITY
    osculating: bool = False
    name = "koenig-j2"
    label = "KGD"  # short name in tables and figures

    def __post_init__(self):
        i = float(self.inclination)
        if not (math.isfinite(i) and 0.0 <= i <= math.pi and math.sin(i) >= MIN_SIN_INCLINATION):
            raise ScenarioError(
                f"the Koenig J2 model needs an inclined target (sin i ≥ {MIN_SIN_INCLINATION:g}: its relative elements"
                f" are singular on an equatorial orbit), got i = {i!r} rad; give [target] i_deg between"
                " 0.06 and 179.94, or use dynamics = \"yamanaka-ankersen\"", field="target.i_deg")
        object.__setattr__(self, "inclination", i)
        object.__setattr__(self, "_kepler", YAModel(self.a, self.e, self.mu, t_ref=self.t_ref,
                                                     theta_ref=self.theta_ref))
        M0 = float(mean_from_true(self.theta_ref, self.e))
        chief = None
        mean = (self.a, self.e, i, self.raan, self.argument_of_perigee, M0)
        if self.osculating and self.j2 != 0.0:
            chief = MeanChief(mean, self.t_ref, self.mu,
                              lambda a, e, inc: secular_rates(a, e, inc, self.mu, self.j2, self.r_eq), self.j2, self.r_eq)
            mean = chief.mean
        object.__setattr__(self, "_chief", chief)
        # The mean elements at t_ref that the ROE and their drift use: (a, e, i, Ω, ω, M).
        object.__setattr__(self, "_mean", tuple(float(v) for v in mean))
        object.__setattr__(self, "_rates", secular_rates(mean[0], mean[1], mean[2], self.mu, self.j2, self.r_eq))
        object.__setattr__(self, "_memo", {})

    def __getstate__(self):
        return {f: getattr(self, f) for f in ("a", "e", "inclination", "mu", "t_ref", "theta_ref", "raan",
                                              "argument_of_perigee", "j2", "r_eq", "osculating")}

    def __setstate__(self, state):
        for k, v in state.items():
            object.__setattr__(self, k, v)
        self.__post_init__()

    @property
    def mean_motion(self) -> float:
        return self._kepler.mean_motion

    @property
    def eccentricity(self) -> float:
        return self.e

    def _elements(self, t):
        """The chief's mean (λ, eₓ, e_y, Ω) at t under the secular drift."""
        dt = np.asarray(t, dtype=float) - self.t_ref
        r = self._rates
        a, e, _, node, argp, M0 = self._mean
        om = argp + r["om"] * dt
        lam = M0 + argp + r["lam"] * dt
        return lam, e * np.cos(om), e * np.sin(om), node + r["node"] * dt

    def _T(self, t):
        """∂(LVLH state)/∂(ROE) at epochs t: the mean relative state's, or with ``osculating`` the osculating one's
        (D(t)⁻¹ T(t))."""
        lam, ex, ey, node = self._elements(t)
        T = roe_to_lvlh_matrix(self._mean[0], lam, ex, ey, self._mean[2], node, self.mu)
        if self._chief is not None:
            T = self._chief.maps(t)[1] @ T
        return T

    #: Most epochs memoised (then the memo starts afresh): 2 × 36 doubles each, ~60 MB at the limit.
    MEMO_LIMIT = 100_000

    def _factors(self, u: np.ndarray):
        """T and T⁻¹ at the distinct epochs ``u`` (sorted), from the memo or computed in one batch."""
        memo = self._memo
        missing = [t for t in u.tolist() if t not in memo]
        if missing:
            if len(memo) + len(missing) > self.MEMO_LIMIT:
                memo.clear()
                missing = u.tolist()  # the epochs that were memoised are asked for too
            T = self._T(np.array(missing))
            for t, a, b in zip(missing, T, np.linalg.inv(T)):
                memo[t] = (a, b)
        pairs = [memo[t] for t in u.tolist()]
        return np.array([p[0] for p in pairs]).reshape(u.shape + (6, 6)), np.array([p[1] for p in pairs]).reshape(
            u.shape + (6, 6))

    def prepare(self, epochs) -> None:
        """Form T and T⁻¹ at these epochs once (a scenario's burn and constraint epochs).

        Parameters
        ----------
        epochs : array_like
            Epochs, s, at which transition matrices will be needed.
        """
        u = np.unique(np.asarray(epochs, dtype=float).reshape(-1))
        if u.size:
            self._factors(u)

    def stm(self, t_to, t_from) -> np.ndarray:
        t_to, t_from = np.broadcast_arrays(np.asarray(t_to, dtype=float), np.asarray(t_from, dtype=float))
        _, ex0, ey0, _ = self._elements(t_from)
        P = koenig_roe_stm(t_to - t_from, ex0, ey0, self._mean[2], self._rates)
        # T and T⁻¹ once per distinct epoch (a grid's plan check asks for every (time, burn) pair), memoised.
        u, idx = np.unique(np.concatenate([t_to.ravel(), t_from.ravel()]), return_inverse=True)
        T, Ti = self._factors(u)
        k = t_to.size
        out = T[idx[:k]].reshape(t_to.shape + (6, 6)) @ P @ Ti[idx[k:]].reshape(t_from.shape + (6, 6))
        out[t_to == t_from] = np.eye(6)  # Φ(t, t) = I exactly
        return out

    #: Step of the central differences of :meth:`accel_rows`, in units of 1/local_rate(t).
    ACCEL_STEP = 3e-4

    def accel_rows(self, t) -> np.ndarray:
        """∂Φ(t', t)/∂t' at t' = t, velocity rows: Richardson-extrapolated central differences (steps h, 2h,
        h = :attr:`ACCEL_STEP`/local_rate(t)); at J2 = 0 they equal Yamanaka–Ankersen's rows to 4e-11 of the rows'
        size at e = 0.7 (truncation and rounding balanced).  With ``osculating``: step
        :data:`rpoplan.dynamics._meanosc.OSCULATING_ACCEL_STEP` (D(t)'s rounding).

        Parameters
        ----------
        t : float or array_like
            Epochs, s.

        Returns
        -------
        rows : ndarray, shape ``np.shape(t) + (3, 6)``
            R(t): the LVLH acceleration (length unit/s²) of a coasting state is ``R(t) @ s``.
        """
        step = self.ACCEL_STEP if self._chief is None else OSCULATING_ACCEL_STEP
        return stm_accel_rows(self.stm, self.local_rate, t, step)

    # Kinematics of the target for sampling and offsets: its Keplerian orbit (module docstring).
    def rate(self, t):
        return self._kepler.rate(t)

    def radius(self, t):
        return self._kepler.radius(t)

    def true_anomaly(self, t):
        return self._kepler.true_anomaly(t)

    def epoch_of_anomaly(self, theta):
        return self._kepler.epoch_of_anomaly(theta)

    def after_degrees(self, t: float, degrees: float) -> float:
        return self._kepler.after_degrees(t, degrees)

    def local_rate(self, t):
        return self._kepler.local_rate(t)

    def phase_span(self, t_a: float, t_b: float) -> float:
        return self._kepler.phase_span(t_a, t_b)

    def sample(self, t_a: float, t_b: float, n: int) -> np.ndarray:
        return self._kepler.sample(t_a, t_b, n)
