"""Schweighart–Sedwick: linearised relative motion about a circular orbit perturbed by J2.

Schweighart, S. A. and Sedwick, R. J., "High-Fidelity Linearized J2 Model for Satellite Formation
Flight", J. Guid. Control Dyn. 25(6), 2002, pp. 1073–1080.

With the reference orbit's radius r, mean motion n = √(μ/r³) and inclination i, the paper's
constants are::

    s = (3 J2 a_e²/(8 r²)) (1 + 3 cos 2i),    c = √(1 + s),
    k = n c + (3 n J2 a_e²/(2 r²)) cos² i        (the rate of the argument of latitude)

In the paper's frame (x radial out, y along-track, z orbit normal) the in-plane motion of one
satellite relative to another, the J2 forcing common to both cancelling, is::

    ẍ − 2(nc) ẏ − (5c² − 2) n² x = 0,     ÿ + 2(nc) ẋ = 0

which in the papers' LVLH of rpoplan (x downrange = y_SS, z down = −x_SS, y = −z_SS) reads
ẍ = 2nc ż, z̈ = (5c² − 2) n² z − 2nc ẋ: CW with the rate nc and a radial stiffness whose
oscillation frequency is ν = n√(1 − s) = n√(2 − c²).  Its transition matrix is closed form
(:func:`ss_inplane`; with A = 4c²/(2 − c²), the CW matrix at c = 1).

Cross-track: the paper's equation (its eq. for z with q, l and φ) is nonlinear in the initial
conditions (they enter through the second satellite's inclination and node).  Its first order in the
separation is used here: the relative cross-track offset η (along +ĥ; y = −η) of a deputy whose
inclination and node differ by δi, δΩ is r (δi sin u − sin i δΩ cos u), u = u₀ + k τ the
reference's argument of latitude, and J2 makes the node difference drift, δΩ̇ = (∂Ω̇/∂i) δi =
(3/2) n J2 (a_e/r)² sin i δi (the differential nodal regression that the paper's l term carries).
With S = sin i δΩ and g = (3/2) n J2 (a_e/r)² sin² i::

    [η, η̇]/r = M(u) [δi, S(τ)],   M(u) = [[sin u, −cos u], [(k − g) cos u, k sin u]],
    S(τ) = S₀ + g δi τ,

so Φ_y(t, t₀) = M(u) [[1, 0], [gτ, 1]] M(u₀)⁻¹ — time-varying through u, exactly composable, and
the CW rotation at J2 = 0 (k = n, g = 0).  The ODE it solves is
η̈ = −k² η + 2kg sin u (k sin u η + cos u η̇)/(k − g cos² u) (:meth:`SSModel.accel_rows`).
The paper's constants are mean-orbit quantities.  With ``osculating=False`` (the paper's model) r, n and u₀
are the given ones (r the reference orbit's radius) and the states are mean relative states; with
``osculating=True`` (as a scenario builds the model) the given circular orbit is the target's osculating one
at t_ref, i and u₀ are those of its mean orbit (first-order Brouwer–Lyddane, :mod:`rpoplan.dynamics._meanosc`),
r is the radius of the reference orbit of that mean orbit (:func:`reference_radius`: its time-averaged radius,
at which nc, k and ν are the mean-element rates), n = √(μ/r³), and the states are osculating:
Φ = D(t₂)⁻¹ Φ_SS D(t₁), D the linearised osculating → mean relative state map at each epoch.  The kinematics
for sampling and offsets stay the given Keplerian ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._errors import ScenarioError
from ._cw import check_mean_motion
from ._gravity import J2, R_GRAVITY
from ._kepler import true_from_mean
from ._koenig import secular_rates
from ._meanosc import OSCULATING_ACCEL_STEP, MeanChief, stm_accel_rows
from ._model import RelativeModel

__all__ = ["SSModel", "reference_radius", "ss_constants", "ss_inplane"]


def ss_constants(n: float, r: float, inclination: float, j2: float = J2, r_eq: float = R_GRAVITY) -> dict:
    """The Schweighart–Sedwick constants of a reference orbit (module docstring).

    Parameters
    ----------
    n : float
        Mean motion √(μ/r³), rad/s.
    r : float
        Reference radius, m.
    inclination : float
        rad.
    j2, r_eq : float
        J2 and its reference radius, m (default EGM96).

    Returns
    -------
    dict
        ``s``, ``c`` = √(1 + s), ``k`` (rad/s), ``nu`` = n√(1 − s) (rad/s), ``g`` (rad/s).
    """
    e2 = j2 * (r_eq / r) ** 2
    s = 3.0 * e2 / 8.0 * (1.0 + 3.0 * math.cos(2.0 * inclination))
    c = math.sqrt(1.0 + s)
    k = n * c + 1.5 * n * e2 * math.cos(inclination) ** 2
    return {"s": s, "c": c, "k": k, "nu": n * math.sqrt(1.0 - s), "g": 1.5 * n * e2 * math.sin(inclination) ** 2}


def reference_radius(a_mean: float, inclination: float, j2: float = J2, r_eq: float = R_GRAVITY) -> float:
    """The radius of the paper's reference orbit for a circular mean orbit of semi-major axis ``a_mean``, m.

    The paper's reference orbit is a circle of radius r traversed at the rate nc that balances the
    orbit-averaged J2 attraction (n = √(μ/r³)); a Brouwer mean semi-major axis is not that radius.  With
    ε = J2 (a_e/a)² and P = 3 cos² i − 1 the time-averaged radius of a J2 orbit whose mean orbit is circular
    is, to first order::

        r̄ = a (1 − (3/4) ε P)

    and at this radius the paper's rates are the mean-element ones: nc = λ̇ + Ω̇ cos i (the LVLH frame's
    rate about the normal), k = λ̇ (the argument of latitude's) and ν = n√(1 − s) = Ṁ, each to O(J2²).
    With r = a instead they differ from those by (9/8) ε P n, which over 10 revolutions turns a
    cross-track oscillation by 0.01 rad at 500 km and 51.6°.

    Parameters
    ----------
    a_mean : float
        Mean semi-major axis, m.
    inclination : float
        rad.
    j2, r_eq : float
        J2 and its reference radius, m.
    """
    return a_mean * (1.0 - 0.75 * j2 * (r_eq / a_mean) ** 2 * (3.0 * math.cos(inclination) ** 2 - 1.0))


def ss_inplane(n: float, c: float, tau) -> np.ndarray:
    """In-plane transition matrix of ẍ = 2nc ż, z̈ = (5c² − 2)n² z − 2nc ẋ, shape (..., 4, 4), order (x, z, ẋ, ż).

    With a = nc, ν = n√(2 − c²), A = 4a²/ν², S = sin ντ, C = cos ντ, Ω = 1 − C = 2 sin²(ντ/2)::

        x = x₀ − 2a(1 − A)(τ − S/ν) z₀ + ((1 − A)τ + A S/ν) ẋ₀ + 2a Ω/ν² ż₀
        z = (AΩ + C) z₀ − 2a Ω/ν² ẋ₀ + S/ν ż₀
        ẋ = 2a(A − 1)Ω z₀ + (1 − AΩ) ẋ₀ + 2a S/ν ż₀
        ż = −ν S (1 − A) z₀ − 2a S/ν ẋ₀ + C ż₀

    (ẋ = 2a z + ẋ₀ − 2a z₀ integrates the first equation; z is a harmonic oscillation about
    −2a(ẋ₀ − 2a z₀)/ν².)  At c = 1 this is the CW matrix.

    Parameters
    ----------
    n : float
        Mean motion, rad/s.
    c : float
        √(1 + s), in (0, √2).
    tau : float or array_like
        Transfer time(s), s.

    Returns
    -------
    ndarray, shape ``np.shape(tau) + (4, 4)``
    """
    tau = np.asarray(tau, dtype=float)
    a = n * c
    nu = n * math.sqrt(2.0 - c * c)
    A = 4.0 * a * a / (nu * nu)
    S, C = np.sin(nu * tau), np.cos(nu * tau)
    Om = 2.0 * np.sin(0.5 * nu * tau) ** 2
    out = np.zeros(tau.shape + (4, 4))
    out[..., 0, 0] = 1.0
    out[..., 0, 1] = -2.0 * a * (1.0 - A) * (tau - S / nu)
    out[..., 0, 2] = (1.0 - A) * tau + A * S / nu
    out[..., 0, 3] = 2.0 * a * Om / nu**2
    out[..., 1, 1] = A * Om + C
    out[..., 1, 2] = -2.0 * a * Om / nu**2
    out[..., 1, 3] = S / nu
    out[..., 2, 1] = 2.0 * a * (A - 1.0) * Om
    out[..., 2, 2] = 1.0 - A * Om
    out[..., 2, 3] = 2.0 * a * S / nu
    out[..., 3, 1] = -nu * S * (1.0 - A)
    out[..., 3, 2] = -2.0 * a * S / nu
    out[..., 3, 3] = C
    return out


_IN = (0, 2, 3, 5)  # x, z, ẋ, ż in the 6-state


@dataclass(frozen=True)
class SSModel(RelativeModel):
    """Schweighart–Sedwick: a circular target perturbed by J2 (module docstring).

    Attributes
    ----------
    omega : float
        Mean motion n = √(μ/r³) of the reference orbit, rad/s.
    orbit_radius : float
        r, m.
    inclination : float
        i, rad, in [0, π].
    t_ref : float
        Epoch at which the target's anomaly (from perigee) is ``theta_ref``, s.
    theta_ref : float
        rad.
    argument_of_perigee : float
        ω, rad: the argument of latitude is u = ω + θ.
    j2, r_eq : float
        J2 and its reference radius (default EGM96, :mod:`rpoplan.dynamics._gravity`); j2 = 0 is CW.
    osculating : bool
        False (default): the states the matrix maps are mean relative states, the paper's.  True: they are
        osculating (a scenario's, the truth's); the target's elements (r, e = 0, i, Ω = 0, ω, θ at ``t_ref``)
        are osculating too, and Φ = D(t₂)⁻¹ Φ_SS D(t₁) with D(t) the linearised osculating → mean relative
        state map about the target's mean orbit at t (:class:`rpoplan.dynamics._meanosc.MeanChief`).
    """

    omega: float
    orbit_radius: float
    inclination: float
    t_ref: float = 0.0
    theta_ref: float = 0.0
    argument_of_perigee: float = 0.0
    j2: float = J2
    r_eq: float = R_GRAVITY
    osculating: bool = False
    name = "schweighart-sedwick"
    label = "SS"  # short name in tables and figures

    def __post_init__(self):
        object.__setattr__(self, "omega", check_mean_motion(self.omega))
        i = float(self.inclination)
        if not (math.isfinite(i) and 0.0 <= i <= math.pi):
            raise ScenarioError(
                f"the Schweighart–Sedwick model needs the target's inclination in [0, 180] deg, got {i!r} rad; give"
                " [target] i_deg", field="target.i_deg")
        r = float(self.orbit_radius)
        if not (math.isfinite(r) and r > self.r_eq):
            raise ScenarioError(f"orbit radius must exceed the Earth's, got {r!r} m", field="target")
        object.__setattr__(self, "inclination", i)
        chief = None
        n, u0 = self.omega, self.argument_of_perigee + self.theta_ref
        if self.osculating and self.j2 != 0.0:
            mu = self.omega**2 * r**3
            chief = MeanChief((r, 0.0, i, 0.0, self.argument_of_perigee, self.theta_ref), self.t_ref, mu,
                              lambda a, e, inc: secular_rates(a, e, inc, mu, self.j2, self.r_eq), self.j2, self.r_eq)
            # The paper's reference orbit is the mean one: its averaged radius (not the mean semi-major axis),
            # inclination and argument of latitude.
            a_m, e_m, i, _, om_m, M_m = chief.mean
            r = reference_radius(a_m, i, self.j2, self.r_eq)
            n = math.sqrt(mu / r**3)
            u0 = om_m + float(true_from_mean(M_m, e_m))
        object.__setattr__(self, "_chief", chief)
        object.__setattr__(self, "_n", n)
        object.__setattr__(self, "_u0", u0)
        for k_, v in ss_constants(n, r, i, self.j2, self.r_eq).items():
            object.__setattr__(self, "_" + k_, v)

    @property
    def mean_motion(self) -> float:
        return self.omega

    @property
    def constants(self) -> dict:
        """s, c, k, ν, g (module docstring)."""
        return {k: getattr(self, "_" + k) for k in ("s", "c", "k", "nu", "g")}

    def _u(self, t):
        """The reference's argument of latitude in the model, advancing at k."""
        return self._u0 + self._k * (np.asarray(t, dtype=float) - self.t_ref)

    def _M(self, u):
        k, g = self._k, self._g
        su, cu = np.sin(u), np.cos(u)
        M = np.empty(np.shape(u) + (2, 2))
        M[..., 0, 0], M[..., 0, 1] = su, -cu
        M[..., 1, 0], M[..., 1, 1] = (k - g) * cu, k * su
        return M

    def _M_inv(self, u):
        k, g = self._k, self._g
        su, cu = np.sin(u), np.cos(u)
        det = k - g * cu * cu
        M = np.empty(np.shape(u) + (2, 2))
        M[..., 0, 0], M[..., 0, 1] = k * su / det, cu / det
        M[..., 1, 0], M[..., 1, 1] = -(k - g) * cu / det, su / det
        return M

    def prepare(self, epochs) -> None:
        """With ``osculating``: form the osculating ↔ mean maps at these epochs once.

        Parameters
        ----------
        epochs : array_like
            Epochs, s, at which transition matrices will be needed.
        """
        if self._chief is not None:
            self._chief.maps(np.unique(np.asarray(epochs, dtype=float)))

    def stm(self, t_to, t_from) -> np.ndarray:
        t_to, t_from = np.broadcast_arrays(np.asarray(t_to, dtype=float), np.asarray(t_from, dtype=float))
        out = self._mean_stm(t_to, t_from)
        if self._chief is not None:
            _, Di = self._chief.maps(t_to)
            D, _ = self._chief.maps(t_from)
            out = Di @ out @ D
            out[t_to == t_from] = np.eye(6)  # Φ(t, t) = I exactly
        return out

    def _mean_stm(self, t_to, t_from) -> np.ndarray:
        tau = t_to - t_from
        out = np.zeros(tau.shape + (6, 6))
        P = ss_inplane(self._n, self._c, tau)
        out[..., np.array(_IN)[:, None], np.array(_IN)[None, :]] = P
        T = np.zeros(tau.shape + (2, 2))
        T[..., 0, 0] = T[..., 1, 1] = 1.0
        T[..., 1, 0] = self._g * tau
        Y = self._M(self._u(t_to)) @ T @ self._M_inv(self._u(t_from))
        Y[tau == 0.0] = np.eye(2)  # Φ(t, t) = I exactly, not to rounding
        out[..., 1, 1], out[..., 1, 4] = Y[..., 0, 0], Y[..., 0, 1]
        out[..., 4, 1], out[..., 4, 4] = Y[..., 1, 0], Y[..., 1, 1]
        return out

    def accel_rows(self, t) -> np.ndarray:
        if self._chief is not None:  # D(t) varies with t: the rows of d/dt′ Φ(t′, t) at t′ = t
            return stm_accel_rows(self.stm, self.local_rate, t, OSCULATING_ACCEL_STEP)
        n, c, k, g = self._n, self._c, self._k, self._g
        u = self._u(t)
        su, cu = np.sin(u), np.cos(u)
        det = k - g * cu * cu
        out = np.zeros(np.shape(t) + (3, 6))
        out[..., 0, 5] = 2.0 * n * c
        out[..., 2, 2] = (5.0 * c * c - 2.0) * n * n
        out[..., 2, 3] = -2.0 * n * c
        out[..., 1, 1] = -k * k + 2.0 * k * g * su * k * su / det
        out[..., 1, 4] = 2.0 * k * g * su * cu / det
        return out

    # The target's kinematics for sampling and event offsets are its Keplerian ones (ω = n, as for CW): a
    # scenario's "degrees" mean the same epochs whichever model targets it; the STM's own phase u uses k.
    def rate(self, t):
        return np.full(np.shape(t), self.omega) if np.ndim(t) else self.omega

    def radius(self, t):
        return np.full(np.shape(t), self.orbit_radius) if np.ndim(t) else self.orbit_radius

    def true_anomaly(self, t):
        return self.theta_ref + self.omega * (np.asarray(t, dtype=float) - self.t_ref)

    def epoch_of_anomaly(self, theta):
        return self.t_ref + (np.asarray(theta, dtype=float) - self.theta_ref) / self.omega

    def after_degrees(self, t: float, degrees: float) -> float:
        return t + degrees * (self.period / 360.0)

    def _fastest(self) -> float:
        return max(self._k, self._n * self._c, self.omega)

    def local_rate(self, t):
        return np.full(np.shape(t), self._fastest()) if np.ndim(t) else self._fastest()

    def phase_span(self, t_a: float, t_b: float) -> float:
        return self._fastest() * (t_b - t_a)

    def sample(self, t_a: float, t_b: float, n: int) -> np.ndarray:
        return np.linspace(t_a, t_b, n)
