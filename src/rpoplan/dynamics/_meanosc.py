"""The first-order J2 map between mean and osculating Keplerian elements (Brouwer–Lyddane).

Brouwer, D., "Solution of the problem of artificial satellite theory without drag", Astron. J. 64, 1959;
Lyddane, R. H., "Small eccentricities or inclinations in the Brouwer theory of the artificial satellite",
Astron. J. 68, 1963; in the form of Schaub, H. and Junkins, J. L., *Analytical Mechanics of Space Systems*,
Appendix F ("First-order mapping between mean and osculating orbit elements").

Brouwer's theory, truncated at first order in J2, rather than Kozai's: it carries the long-period terms
(the ones with 1/(1 − 5 cos² i), singular at the critical inclination, and sin 2ω) as well as the
short-period ones, its mean elements are the ones whose secular rates the Koenig–Guffanti–D'Amico STM
uses (:func:`rpoplan.dynamics._koenig.secular_rates`), and Lyddane's form (the updates of e, M and of i, Ω
recombined through e(sin M, cos M) and sin(i/2)(sin Ω, cos Ω)) stays regular at small eccentricity and
inclination, which is where formations fly.  With γ₂ = ±(J2/2)(a_e/a)², η = √(1 − e²), γ₂' = γ₂/η⁴ and
a/r = (1 + e cos f)/η², for example::

    a' = a + a γ₂ [(3cos²i − 1)((a/r)³ − η⁻³) + 3 sin²i (a/r)³ cos(2ω + 2f)]

(the other five updates in :func:`mean_osculating`).  The sign + maps mean elements to osculating ones;
the same formulas with −γ₂ evaluated at the osculating elements are the first-order inverse (Schaub &
Junkins' choice), so a round trip osculating → mean → osculating is the identity to O(J2²), not to
rounding.  A fixed-point iteration of the forward map would invert it exactly, but the map is itself only
first order, so the iteration buys no accuracy and costs several evaluations per call.

:func:`osculating_lvlh_map` linearises "osculating relative LVLH state → the difference of the two mean
orbits in the mean chief's LVLH" about a chief orbit: the map through which the J2 relative models
(Schweighart–Sedwick, Koenig) are initialised from, and read back to, osculating states.
"""

from __future__ import annotations

import math

import numpy as np

from ._gravity import J2, R_GRAVITY, j2_acceleration
from ._kepler import eccentric_from_mean, true_from_eccentric, eccentric_from_true, mean_from_eccentric

__all__ = ["mean_osculating", "mean_to_osculating", "osculating_to_mean", "elements_to_rv", "rv_to_elements",
           "osculating_lvlh_map", "FD_STEP", "MeanChief", "stm_accel_rows", "MODEL_LONG_PERIOD"]


def _wrap(x):
    return (np.asarray(x) + math.pi) % (2.0 * math.pi) - math.pi


def mean_osculating(elements, sign: float, j2: float = J2, r_eq: float = R_GRAVITY,
                    long_period: bool = True) -> tuple:
    """One application of the first-order Brouwer–Lyddane map (Schaub & Junkins, Appendix F).

    Parameters
    ----------
    elements : tuple of float
        (a [m], e, i, Ω, ω, M) [rad]: mean elements for ``sign`` = +1, osculating for −1.
    sign : float
        +1: mean → osculating; −1: osculating → mean (the first-order inverse).
    j2, r_eq : float
        J2 and its reference radius, m (EGM96 by default).
    long_period : bool
        True (Brouwer's mean elements): the long-period terms (in sin 2ω, cos 2ω, with 1/(1 − 5cos²i)) too;
        singular at the critical inclinations 63.43° and 116.57°.  False: the short-period terms only, regular at
        every inclination; the long-period part, which changes at the rate ω̇ (months in LEO, frozen at the
        critical inclination), then stays in the mean elements.

    Returns
    -------
    tuple of float
        (a', e', i', Ω', ω', M').
    """
    a, e, i, node, om, M = (float(v) for v in elements)
    if j2 == 0.0:
        return a, e, i, node, om, M
    g2 = sign * 0.5 * j2 * (r_eq / a) ** 2
    eta = math.sqrt((1.0 - e) * (1.0 + e))
    g2p = g2 / eta**4
    E = float(eccentric_from_mean(M, e))
    f = float(true_from_eccentric(E, e))
    ar = (1.0 + e * math.cos(f)) / eta**2
    c = math.cos(i)
    c2 = c * c
    s2 = 1.0 - c2
    k5 = 1.0 - 5.0 * c2  # vanishes at the critical inclination: the long-period terms are singular there
    eqc = float(_wrap(f - M)) + e * math.sin(f)  # f − M + e sin f, with f − M the (small) equation of centre
    cf = math.cos(f)
    s2w, c2w = math.sin(2 * om), math.cos(2 * om)
    S1 = 3 * math.sin(2 * om + 2 * f) + 3 * e * math.sin(2 * om + f) + e * math.sin(2 * om + 3 * f)
    C1 = 3 * math.cos(2 * om + 2 * f) + 3 * e * math.cos(2 * om + f) + e * math.cos(2 * om + 3 * f)
    L1 = (1.0 - 11.0 * c2 - 40.0 * c2 * c2 / k5) if long_period else 0.0

    a_p = a + a * g2 * ((3 * c2 - 1) * (ar**3 - eta**-3) + 3 * s2 * ar**3 * math.cos(2 * om + 2 * f))
    de1 = g2p / 8 * e * eta**2 * L1 * c2w
    poly = 3 * cf + 3 * e * cf**2 + e * e * cf**3
    de = de1 + eta**2 / 2 * (
        g2 * ((3 * c2 - 1) / eta**6 * (e * eta + e / (1 + eta) + poly)
              + 3 * s2 / eta**6 * (e + poly) * math.cos(2 * om + 2 * f))
        - g2p * s2 * (3 * math.cos(2 * om + f) + math.cos(2 * om + 3 * f)))
    di = (-e * de1 / (eta**2 * math.tan(i)) if de1 else 0.0) + g2p / 2 * c * math.sqrt(s2) * C1
    node_lp = g2p / 8 * e * e * c * (11 + 80 * c2 / k5 + 200 * c2 * c2 / k5**2) * s2w if long_period else 0.0
    dnode = -node_lp - g2p / 2 * c * (6 * eqc - S1)
    lam = (M + om + node + g2p / 8 * eta**3 * L1 * s2w
           - (g2p / 16 * (2 + e * e - 11 * (2 + 3 * e * e) * c2 - 40 * (2 + 5 * e * e) * c2 * c2 / k5
                          - 400 * e * e * c2**3 / k5**2) * s2w if long_period else 0.0)
           + g2p / 4 * (-6 * k5 * eqc + (3 - 5 * c2) * S1)
           - node_lp - g2p / 2 * c * (6 * eqc - S1))
    edM = g2p / 8 * e * eta**3 * L1 * s2w - g2p / 4 * eta**3 * (
        2 * (3 * c2 - 1) * ((ar * eta) ** 2 + ar + 1) * math.sin(f)
        + 3 * s2 * ((-(ar * eta) ** 2 - ar + 1) * math.sin(2 * om + f)
                    + ((ar * eta) ** 2 + ar + 1.0 / 3.0) * math.sin(2 * om + 3 * f)))
    # Lyddane's recombination: regular as e → 0 and i → 0.
    d1 = (e + de) * math.sin(M) + edM * math.cos(M)
    d2 = (e + de) * math.cos(M) - edM * math.sin(M)
    M_p = math.atan2(d1, d2)
    e_p = math.hypot(d1, d2)
    sh, ch = math.sin(i / 2), math.cos(i / 2)
    d3 = (sh + ch * di / 2) * math.sin(node) + sh * dnode * math.cos(node)
    d4 = (sh + ch * di / 2) * math.cos(node) - sh * dnode * math.sin(node)
    node_p = math.atan2(d3, d4)
    i_p = 2.0 * math.asin(min(1.0, math.hypot(d3, d4)))
    om_p = float(_wrap(lam - M_p - node_p))
    return a_p, e_p, i_p, node_p, om_p, M_p


def mean_to_osculating(elements, j2: float = J2, r_eq: float = R_GRAVITY, long_period: bool = True) -> tuple:
    """Mean (a, e, i, Ω, ω, M) → osculating, first order in J2 (:func:`mean_osculating`, sign +1)."""
    return mean_osculating(elements, +1.0, j2, r_eq, long_period)


def osculating_to_mean(elements, j2: float = J2, r_eq: float = R_GRAVITY, long_period: bool = True) -> tuple:
    """Osculating (a, e, i, Ω, ω, M) → mean, the first-order inverse (:func:`mean_osculating`, sign −1)."""
    return mean_osculating(elements, -1.0, j2, r_eq, long_period)


def elements_to_rv(elements, mu: float) -> np.ndarray:
    """Inertial [r, v] (6,) of Keplerian (a, e, i, Ω, ω, M), equatorial frame of the elements."""
    a, e, i, node, om, M = (float(v) for v in elements)
    E = float(eccentric_from_mean(M, e))
    p = a * (1.0 - e * e)
    f = float(true_from_eccentric(E, e))
    r = p / (1.0 + e * math.cos(f))
    vr, vt = math.sqrt(mu / p) * e * math.sin(f), math.sqrt(mu / p) * (1.0 + e * math.cos(f))
    u = om + f
    cO, sO, ci, si, cu, su = math.cos(node), math.sin(node), math.cos(i), math.sin(i), math.cos(u), math.sin(u)
    rh = np.array([cO * cu - sO * su * ci, sO * cu + cO * su * ci, su * si])
    th = np.array([-cO * su - sO * cu * ci, -sO * su + cO * cu * ci, cu * si])
    return np.concatenate([r * rh, vr * rh + vt * th])


def rv_to_elements(X, mu: float) -> tuple:
    """Keplerian (a, e, i, Ω, ω, M) of an inertial [r, v] (elliptic; ω and M from the eccentricity vector,
    the node from the angular momentum, so that ω + M and Ω + ω + M stay defined as e → 0 and i → 0)."""
    r, v = np.asarray(X[:3], float), np.asarray(X[3:6], float)
    R = math.sqrt(r @ r)
    h = np.cross(r, v)
    hn = math.sqrt(h @ h)
    evec = np.cross(v, h) / mu - r / R
    e = math.sqrt(evec @ evec)
    a = 1.0 / (2.0 / R - (v @ v) / mu)
    i = math.acos(max(-1.0, min(1.0, h[2] / hn)))
    node = math.atan2(h[0], -h[1])
    nvec = np.array([math.cos(node), math.sin(node), 0.0])
    w = np.cross(h / hn, nvec)  # 90° ahead of the node in the orbit plane
    u = math.atan2(r @ w, r @ nvec)
    om = math.atan2(evec @ w, evec @ nvec) if e > 0.0 else 0.0
    f = u - om
    M = float(mean_from_eccentric(eccentric_from_true(f, e), e))
    return a, e, i, node, om, float(_wrap(M))


#: Relative step of the central differences of :func:`osculating_lvlh_map`, in units of the chief's radius
#: (position) and speed (velocity): truncation (step²) and rounding (ε/step) balanced near 1e-10.
FD_STEP = 1e-6


def _lvlh_axes(X, a_normal: float = 0.0):
    """LVLH axes (rows x, y, z) of a chief state and the frame's angular velocity (h/r²) ĥ + (r a_h/h) r̂, a_h the
    chief's acceleration out of its orbit plane (0 for a Keplerian orbit)."""
    r, v = X[:3], X[3:]
    R = math.sqrt(r @ r)
    h = np.cross(r, v)
    hn = math.sqrt(h @ h)
    rh, hh = r / R, h / hn
    xh = np.cross(hh, rh)
    C = np.array([xh, -hh, -rh])  # rows: LVLH axes x (downrange), y = −normal, z = −radial
    return C, (hn / R**2) * hh + (R * a_normal / hn) * rh


def _rel_lvlh(Xc, Xd):
    """The deputy's rectilinear LVLH state about a Keplerian chief (the mean orbit's frame)."""
    C, w = _lvlh_axes(Xc)
    rho, rhod = Xd[:3] - Xc[:3], Xd[3:] - Xc[3:]
    return np.concatenate([C @ rho, C @ (rhod - np.cross(w, rho))])


def _from_lvlh(Xc, s, a_normal: float):
    C, w = _lvlh_axes(Xc, a_normal)
    rho = C.T @ s[:3]
    return Xc + np.concatenate([rho, C.T @ s[3:] + np.cross(w, rho)])


#: The J2 relative models' mean elements omit the long-period terms (:func:`mean_osculating`): regular at every
#: inclination (the bench's eccentric case is at the critical 63.4°), and over the days a plan spans those terms
#: change by a fraction ω̇ Δt of their O(J2 e) size.
MODEL_LONG_PERIOD = False


def osculating_lvlh_map(chief_mean, mu: float, j2: float = J2, r_eq: float = R_GRAVITY,
                        long_period: bool = MODEL_LONG_PERIOD) -> np.ndarray:
    """D = ∂(mean relative state)/∂(osculating relative state) about a chief, (6, 6).

    The osculating relative state s (rectilinear LVLH of the chief's osculating orbit, the frame of the perturbed
    truth model: it rotates with (h/r²) ĥ + (r a_h/h) r̂, a_h the normal component of the chief's J2
    acceleration, so that J2 turning the orbit plane is not read as relative velocity) places the deputy's
    osculating state; both osculating orbits map to mean elements (:func:`osculating_to_mean`); the mean
    relative state is the mean deputy's state relative to the mean chief in the mean chief's LVLH.  D is the
    linearisation of s ↦ mean relative state at s = 0, by central differences (step :data:`FD_STEP` of the
    chief's radius and speed).  With j2 = 0 it is the identity.

    Parameters
    ----------
    chief_mean : tuple of float
        The chief's mean (a, e, i, Ω, ω, M) at the epoch.
    mu : float
        m³/s².
    j2, r_eq : float
        J2 and its reference radius, m.
    long_period : bool
        Whether the mean elements include Brouwer's long-period terms (default :data:`MODEL_LONG_PERIOD`).
    """
    if j2 == 0.0:
        return np.eye(6)
    Xcm = elements_to_rv(chief_mean, mu)
    Xco = elements_to_rv(mean_to_osculating(chief_mean, j2, r_eq, long_period), mu)
    # The chief's mean as the deputy's map gives it (not the given mean): the O(J2²) round-trip error of the
    # first-order inverse then cancels in the difference instead of appearing as a relative offset.
    Xcm = elements_to_rv(osculating_to_mean(rv_to_elements(Xco, mu), j2, r_eq, long_period), mu)
    R, V = math.sqrt(Xco[:3] @ Xco[:3]), math.sqrt(Xco[3:] @ Xco[3:])
    hh = np.cross(Xco[:3], Xco[3:])
    a_normal = float(j2_acceleration(Xco[:3], mu, j2, r_eq) @ hh) / math.sqrt(hh @ hh)
    D = np.empty((6, 6))
    for k in range(6):
        h = FD_STEP * (R if k < 3 else V)
        cols = []
        for sgn in (1.0, -1.0):
            s = np.zeros(6)
            s[k] = sgn * h
            Xd = _from_lvlh(Xco, s, a_normal)
            Xdm = elements_to_rv(osculating_to_mean(rv_to_elements(Xd, mu), j2, r_eq, long_period), mu)
            cols.append(_rel_lvlh(Xcm, Xdm))
        D[:, k] = (cols[0] - cols[1]) / (2.0 * h)
    return D


class MeanChief:
    """The chief's mean orbit (short-period terms removed, :data:`MODEL_LONG_PERIOD`) under the secular J2 drift,
    from its osculating elements at a reference epoch, and
    the memoised maps D(t) (:func:`osculating_lvlh_map`) between osculating and mean relative states at epochs.

    Parameters
    ----------
    osculating : tuple of float
        The chief's osculating (a, e, i, Ω, ω, M) at ``t_ref``.
    t_ref : float
        s.
    mu : float
        m³/s².
    rates : callable
        (a, e, i) of the mean orbit → dict with ``lam`` (λ̇ = Ṁ + ω̇), ``om`` (ω̇) and ``node`` (Ω̇), rad/s: the
        secular rates (:func:`rpoplan.dynamics._koenig.secular_rates`, one home).
    j2, r_eq : float
        J2 and its reference radius, m.
    """

    #: Most epochs memoised (then the memo starts afresh).
    MEMO_LIMIT = 100_000

    def __init__(self, osculating, t_ref: float, mu: float, rates, j2: float = J2, r_eq: float = R_GRAVITY):
        self.mean = osculating_to_mean(osculating, j2, r_eq, MODEL_LONG_PERIOD)
        self.t_ref, self.mu, self.j2, self.r_eq = float(t_ref), float(mu), float(j2), float(r_eq)
        self.rates = rates(*self.mean[:3])
        self._memo: dict = {}

    def elements(self, t: float) -> tuple:
        """The chief's mean (a, e, i, Ω, ω, M) at epoch t."""
        a, e, i, node, om, M = self.mean
        dt = float(t) - self.t_ref
        r = self.rates
        return a, e, i, node + r["node"] * dt, om + r["om"] * dt, M + (r["lam"] - r["om"]) * dt

    def maps(self, epochs) -> tuple:
        """(D, D⁻¹) at each of ``epochs`` (any shape), each ``shape + (6, 6)``."""
        u = np.asarray(epochs, dtype=float)
        memo = self._memo
        flat = u.reshape(-1).tolist()
        missing = [t for t in dict.fromkeys(flat) if t not in memo]
        if len(memo) + len(missing) > self.MEMO_LIMIT:
            memo.clear()
            missing = list(dict.fromkeys(flat))
        for t in missing:
            D = osculating_lvlh_map(self.elements(t), self.mu, self.j2, self.r_eq)
            memo[t] = (D, np.linalg.inv(D))
        D = np.array([memo[t][0] for t in flat]).reshape(u.shape + (6, 6))
        Di = np.array([memo[t][1] for t in flat]).reshape(u.shape + (6, 6))
        return D, Di


def stm_accel_rows(stm, local_rate, t, step: float) -> np.ndarray:
    """The velocity rows of ∂Φ(t', t)/∂t' at t' = t: Richardson-extrapolated central differences of ``stm``
    (steps h, 2h, h = ``step``/local_rate(t)), shape ``np.shape(t) + (3, 6)``."""
    t = np.asarray(t, dtype=float)
    h = step / np.asarray(local_rate(t), dtype=float)
    hh = h[..., None, None]
    d1 = (stm(t + h, t) - stm(t - h, t)) / (2 * hh)
    d2 = (stm(t + 2 * h, t) - stm(t - 2 * h, t)) / (4 * hh)
    return ((4.0 * d1 - d2) / 3.0)[..., 3:6, :]
