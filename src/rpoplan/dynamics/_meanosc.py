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

__all__ = ["mean_osculating", "mean_to_osculating", "osculating_to_mean", "elements_to_rv", "rv_to_elements",
           "osculating_lvlh_map", "FD_STEP", "MeanChief", "stm_accel_rows", "MODEL_LONG_PERIOD",
           "OSCULATING_ACCEL_STEP"]


def _wrap(x):
    return (np.asarray(x) + math.pi) % (2.0 * math.pi) - math.pi


def _eccentric_from_mean(M, e):
    """Kepler's equation E − e sin E = M by Newton's method, elementwise for arrays of M and e (e < 1)."""
    M, e = np.broadcast_arrays(np.asarray(M, float), np.asarray(e, float))
    Mw = _wrap(M)
    E = np.where(e < 0.8, Mw, math.pi * np.sign(Mw))
    for _ in range(50):
        d = (E - e * np.sin(E) - Mw) / (1.0 - e * np.cos(E))
        E = E - d
        if np.all(np.abs(d) < 1e-15):
            break
    return E + (M - Mw)


def _true_from_mean(M, e):
    E = _eccentric_from_mean(M, e)
    return E + 2.0 * np.arctan2(e * np.sin(E), 1.0 + np.sqrt((1.0 - e) * (1.0 + e)) - e * np.cos(E))


def mean_osculating(elements, sign: float, j2: float = J2, r_eq: float = R_GRAVITY,
                    long_period: bool = True) -> tuple:
    """One application of the first-order Brouwer–Lyddane map (Schaub & Junkins, Appendix F).

    Parameters
    ----------
    elements : tuple of float or of arrays (broadcast)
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
    if j2 == 0.0:
        return tuple(elements)
    a, e, i, node, om, M = (np.asarray(v, dtype=float) for v in elements)
    g2 = sign * 0.5 * j2 * (r_eq / a) ** 2
    eta = np.sqrt((1.0 - e) * (1.0 + e))
    g2p = g2 / eta**4
    f = _true_from_mean(M, e)
    ar = (1.0 + e * np.cos(f)) / eta**2
    c = np.cos(i)
    c2 = c * c
    s2 = 1.0 - c2
    k5 = 1.0 - 5.0 * c2  # vanishes at the critical inclination: the long-period terms are singular there
    eqc = _wrap(f - M) + e * np.sin(f)  # f − M + e sin f, with f − M the (small) equation of centre
    cf = np.cos(f)
    s2w, c2w = np.sin(2 * om), np.cos(2 * om)
    S1 = 3 * np.sin(2 * om + 2 * f) + 3 * e * np.sin(2 * om + f) + e * np.sin(2 * om + 3 * f)
    C1 = 3 * np.cos(2 * om + 2 * f) + 3 * e * np.cos(2 * om + f) + e * np.cos(2 * om + 3 * f)
    L1 = (1.0 - 11.0 * c2 - 40.0 * c2 * c2 / k5) if long_period else 0.0

    a_p = a + a * g2 * ((3 * c2 - 1) * (ar**3 - eta**-3) + 3 * s2 * ar**3 * np.cos(2 * om + 2 * f))
    de1 = g2p / 8 * e * eta**2 * L1 * c2w
    poly = 3 * cf + 3 * e * cf**2 + e * e * cf**3
    de = de1 + eta**2 / 2 * (
        g2 * ((3 * c2 - 1) / eta**6 * (e * eta + e / (1 + eta) + poly)
              + 3 * s2 / eta**6 * (e + poly) * np.cos(2 * om + 2 * f))
        - g2p * s2 * (3 * np.cos(2 * om + f) + np.cos(2 * om + 3 * f)))
    di = (-e * de1 / (eta**2 * np.tan(i)) if long_period else 0.0) + g2p / 2 * c * np.sqrt(s2) * C1
    node_lp = g2p / 8 * e * e * c * (11 + 80 * c2 / k5 + 200 * c2 * c2 / k5**2) * s2w if long_period else 0.0
    dnode = -node_lp - g2p / 2 * c * (6 * eqc - S1)
    lam = (M + om + node + g2p / 8 * eta**3 * L1 * s2w
           - (g2p / 16 * (2 + e * e - 11 * (2 + 3 * e * e) * c2 - 40 * (2 + 5 * e * e) * c2 * c2 / k5
                          - 400 * e * e * c2**3 / k5**2) * s2w if long_period else 0.0)
           + g2p / 4 * (-6 * k5 * eqc + (3 - 5 * c2) * S1)
           - node_lp - g2p / 2 * c * (6 * eqc - S1))
    edM = g2p / 8 * e * eta**3 * L1 * s2w - g2p / 4 * eta**3 * (
        2 * (3 * c2 - 1) * ((ar * eta) ** 2 + ar + 1) * np.sin(f)
        + 3 * s2 * ((-(ar * eta) ** 2 - ar + 1) * np.sin(2 * om + f)
                    + ((ar * eta) ** 2 + ar + 1.0 / 3.0) * np.sin(2 * om + 3 * f)))
    # Lyddane's recombination: regular as e → 0 and i → 0.
    d1 = (e + de) * np.sin(M) + edM * np.cos(M)
    d2 = (e + de) * np.cos(M) - edM * np.sin(M)
    M_p = np.arctan2(d1, d2)
    e_p = np.hypot(d1, d2)
    sh, ch = np.sin(i / 2), np.cos(i / 2)
    d3 = (sh + ch * di / 2) * np.sin(node) + sh * dnode * np.cos(node)
    d4 = (sh + ch * di / 2) * np.cos(node) - sh * dnode * np.sin(node)
    node_p = np.arctan2(d3, d4)
    i_p = 2.0 * np.arcsin(np.minimum(1.0, np.hypot(d3, d4)))
    om_p = _wrap(lam - M_p - node_p)
    return a_p, e_p, i_p, node_p, om_p, M_p


def mean_to_osculating(elements, j2: float = J2, r_eq: float = R_GRAVITY, long_period: bool = True) -> tuple:
    """Mean (a, e, i, Ω, ω, M) → osculating, first order in J2 (:func:`mean_osculating`, sign +1)."""
    return mean_osculating(elements, +1.0, j2, r_eq, long_period)


def osculating_to_mean(elements, j2: float = J2, r_eq: float = R_GRAVITY, long_period: bool = True) -> tuple:
    """Osculating (a, e, i, Ω, ω, M) → mean, the first-order inverse (:func:`mean_osculating`, sign −1)."""
    return mean_osculating(elements, -1.0, j2, r_eq, long_period)


def elements_to_rv(elements, mu: float) -> np.ndarray:
    """Inertial [r, v], shape ``broadcast + (6,)``, of Keplerian (a, e, i, Ω, ω, M) in the elements' equatorial
    frame."""
    a, e, i, node, om, M = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in elements))
    p = a * (1.0 - e * e)
    f = _true_from_mean(M, e)
    r = p / (1.0 + e * np.cos(f))
    vr, vt = np.sqrt(mu / p) * e * np.sin(f), np.sqrt(mu / p) * (1.0 + e * np.cos(f))
    u = om + f
    cO, sO, ci, si, cu, su = np.cos(node), np.sin(node), np.cos(i), np.sin(i), np.cos(u), np.sin(u)
    rh = np.stack([cO * cu - sO * su * ci, sO * cu + cO * su * ci, su * si], axis=-1)
    th = np.stack([-cO * su - sO * cu * ci, -sO * su + cO * cu * ci, cu * si], axis=-1)
    return np.concatenate([r[..., None] * rh, vr[..., None] * rh + vt[..., None] * th], axis=-1)


def rv_to_elements(X, mu: float) -> tuple:
    """Keplerian (a, e, i, Ω, ω, M) of inertial [r, v] (..., 6) (elliptic; ω and M from the eccentricity vector,
    the node from the angular momentum, so that ω + M and Ω + ω + M stay defined as e → 0 and i → 0)."""
    X = np.asarray(X, dtype=float)
    r, v = X[..., :3], X[..., 3:6]
    R = np.sqrt(np.sum(r * r, -1))
    h = np.cross(r, v)
    hn = np.sqrt(np.sum(h * h, -1))
    evec = np.cross(v, h) / mu - r / R[..., None]
    e = np.sqrt(np.sum(evec * evec, -1))
    a = 1.0 / (2.0 / R - np.sum(v * v, -1) / mu)
    i = np.arccos(np.clip(h[..., 2] / hn, -1.0, 1.0))
    node = np.arctan2(h[..., 0], -h[..., 1])
    nvec = np.stack([np.cos(node), np.sin(node), np.zeros_like(node)], axis=-1)
    w = np.cross(h / hn[..., None], nvec)  # 90° ahead of the node in the orbit plane
    u = np.arctan2(np.sum(r * w, -1), np.sum(r * nvec, -1))
    om = np.where(e > 0.0, np.arctan2(np.sum(evec * w, -1), np.sum(evec * nvec, -1)), 0.0)
    f = u - om
    E = 2.0 * np.arctan2(np.sqrt(1.0 - e) * np.sin(f / 2), np.sqrt(1.0 + e) * np.cos(f / 2))
    M = _wrap(E - e * np.sin(E))
    return a, e, i, node, om, M


#: Relative step of the central differences of :func:`osculating_lvlh_map`, in units of the chief's radius
#: (position) and speed (velocity): truncation (step²) and rounding (ε/step) balanced near 1e-10.
FD_STEP = 1e-6


def _lvlh_axes(X, a_normal=0.0):
    """LVLH axes (..., 3, 3) (rows x, y, z) of chief states (..., 6) and the frame's angular velocity
    (h/r²) ĥ + (r a_h/h) r̂, a_h the chief's acceleration out of its orbit plane (0 for a Keplerian orbit)."""
    r, v = X[..., :3], X[..., 3:]
    R = np.sqrt(np.sum(r * r, -1))[..., None]
    h = np.cross(r, v)
    hn = np.sqrt(np.sum(h * h, -1))[..., None]
    rh, hh = r / R, h / hn
    xh = np.cross(hh, rh)
    C = np.stack([xh, -hh, -rh], axis=-2)  # rows: LVLH axes x (downrange), y = −normal, z = −radial
    return C, (hn / R**2) * hh + (R * np.asarray(a_normal)[..., None] / hn) * rh


def _rel_lvlh(Xc, Xd):
    """The deputy's rectilinear LVLH state about a Keplerian chief (the mean orbit's frame), (..., 6)."""
    C, w = _lvlh_axes(Xc)
    rho, rhod = Xd[..., :3] - Xc[..., :3], Xd[..., 3:] - Xc[..., 3:]
    w = np.broadcast_to(w, rho.shape)
    return np.concatenate([np.einsum("...ij,...j->...i", C, rho),
                           np.einsum("...ij,...j->...i", C, rhod - np.cross(w, rho))], axis=-1)


def _from_lvlh(Xc, s, a_normal):
    C, w = _lvlh_axes(Xc, a_normal)
    rho = np.einsum("...ji,...j->...i", C, s[..., :3])
    w = np.broadcast_to(w, rho.shape)
    return Xc + np.concatenate([rho, np.einsum("...ji,...j->...i", C, s[..., 3:]) + np.cross(w, rho)], axis=-1)


#: The J2 relative models' mean elements omit the long-period terms (:func:`mean_osculating`): regular at every
#: inclination (the bench's eccentric case is at the critical 63.4°), and over the days a plan spans those terms
#: change by a fraction ω̇ Δt of their O(J2 e) size.
MODEL_LONG_PERIOD = False


def osculating_lvlh_map(chief_mean, mu: float, j2: float = J2, r_eq: float = R_GRAVITY,
                        long_period: bool = MODEL_LONG_PERIOD) -> np.ndarray:
    """D = ∂(mean relative state)/∂(osculating relative state) about a chief, (..., 6, 6).

    The osculating relative state s (rectilinear LVLH of the chief's osculating orbit, the frame of the perturbed
    truth model: it rotates with (h/r²) ĥ + (r a_h/h) r̂, a_h the normal component of the chief's J2
    acceleration, so that J2 turning the orbit plane is not read as relative velocity) places the deputy's
    osculating state; both osculating orbits map to mean elements (:func:`osculating_to_mean`); the mean
    relative state is the mean deputy's state relative to the mean chief in the mean chief's LVLH.  D is the
    linearisation of s ↦ mean relative state at s = 0, by central differences (step :data:`FD_STEP` of the
    chief's radius and speed).  With j2 = 0 it is the identity.

    Parameters
    ----------
    chief_mean : tuple of float or of arrays
        The chief's mean (a, e, i, Ω, ω, M) at the epoch(s) (broadcast); D has shape ``broadcast + (6, 6)``.
    mu : float
        m³/s².
    j2, r_eq : float
        J2 and its reference radius, m.
    long_period : bool
        Whether the mean elements include Brouwer's long-period terms (default :data:`MODEL_LONG_PERIOD`).
    """
    if j2 == 0.0:
        return np.broadcast_to(np.eye(6), np.broadcast(*(np.asarray(v) for v in chief_mean)).shape + (6, 6)).copy()
    Xco = elements_to_rv(mean_to_osculating(chief_mean, j2, r_eq, long_period), mu)  # (..., 6)
    # The chief's mean as the deputy's map gives it (not the given mean): the O(J2²) round-trip error of the
    # first-order inverse then cancels in the difference instead of appearing as a relative offset.
    Xcm = elements_to_rv(osculating_to_mean(rv_to_elements(Xco, mu), j2, r_eq, long_period), mu)
    r, v = Xco[..., :3], Xco[..., 3:]
    R, V = np.sqrt(np.sum(r * r, -1)), np.sqrt(np.sum(v * v, -1))
    hh = np.cross(r, v)
    a_normal = np.sum(j2_acceleration(r, mu, j2, r_eq) * hh, -1) / np.sqrt(np.sum(hh * hh, -1))
    # The 12 steps (± each of the six components) along a new axis before the last.
    steps = FD_STEP * np.concatenate([np.eye(6), -np.eye(6)])  # (12, 6)
    scale = np.concatenate([np.repeat(R[..., None], 3, -1), np.repeat(V[..., None], 3, -1)], -1)  # (..., 6)
    S = steps * scale[..., None, :]  # (..., 12, 6)
    Xd = _from_lvlh(Xco[..., None, :], S, a_normal[..., None])
    Xdm = elements_to_rv(osculating_to_mean(rv_to_elements(Xd, mu), j2, r_eq, long_period), mu)
    rel = _rel_lvlh(Xcm[..., None, :], Xdm)  # (..., 12, 6)
    D = (rel[..., :6, :] - rel[..., 6:, :]) / (2.0 * FD_STEP * scale[..., :, None])  # (..., step k, component)
    return np.swapaxes(D, -1, -2)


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

    def elements(self, t) -> tuple:
        """The chief's mean (a, e, i, Ω, ω, M) at epoch(s) t."""
        a, e, i, node, om, M = self.mean
        dt = np.asarray(t, dtype=float) - self.t_ref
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
        if missing:
            D = osculating_lvlh_map(self.elements(np.array(missing)), self.mu, self.j2, self.r_eq)
            for t, d, di in zip(missing, D, np.linalg.inv(D)):
                memo[t] = (d, di)
        D = np.array([memo[t][0] for t in flat]).reshape(u.shape + (6, 6))
        Di = np.array([memo[t][1] for t in flat]).reshape(u.shape + (6, 6))
        return D, Di


#: Step of :func:`stm_accel_rows` for the models with the osculating map, in units of 1/local_rate: D(t) carries
#: the central differences' rounding (~1e-10 relative), which a time step h amplifies by 1/(n h); at 1e-2 that
#: and the O((n h)⁴) truncation of the Richardson extrapolation are both ~1e-8.
OSCULATING_ACCEL_STEP = 1e-2


def stm_accel_rows(stm, local_rate, t, step: float) -> np.ndarray:
    """The velocity rows of ∂Φ(t', t)/∂t' at t' = t: Richardson-extrapolated central differences of ``stm``
    (steps h, 2h, h = ``step``/local_rate(t)), shape ``np.shape(t) + (3, 6)``."""
    t = np.asarray(t, dtype=float)
    h = step / np.asarray(local_rate(t), dtype=float)
    hh = h[..., None, None]
    d1 = (stm(t + h, t) - stm(t - h, t)) / (2 * hh)
    d2 = (stm(t + 2 * h, t) - stm(t - 2 * h, t)) / (4 * hh)
    return ((4.0 * d1 - d2) / 3.0)[..., 3:6, :]
