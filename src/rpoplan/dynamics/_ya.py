"""Yamanaka–Ankersen: the linearised relative motion about a target on an elliptic orbit, 0 ≤ e < 1.

Yamanaka, K. and Ankersen, F., "New State Transition Matrix for Relative
Motion on an Arbitrary Elliptical Orbit", J. Guid. Control Dyn. 25(1), 2002.

Frame: the papers' LVLH (x along the local horizontal in the direction of
motion — the target's velocity when e = 0 —, y = −orbit normal, z toward the
Earth: Orekit's ``LVLH_CCSDS``).  With the target's true anomaly θ,
ρ = 1 + e cos θ, p = a(1 − e²), k² = √(μ/p³) (so θ̇ = k²ρ²) and r = p/ρ, the
linearised coasting flight is (Tschauner–Hempel in this frame)::

    ẍ = (θ̇² − μ/r³) x + θ̈ z + 2θ̇ ż
    ÿ = −μ/r³ y
    z̈ = −θ̈ x + (θ̇² + 2μ/r³) z − 2θ̇ ẋ,        θ̈ = −2 k⁴ e ρ³ sin θ

(:meth:`YAModel.accel_rows`; at e = 0 the CW equations).  The paper solves it
in the transformed variables x̃ = ρ x with θ as the independent variable
(x̃′ = dx̃/dθ = −e sin θ x + ẋ/(k²ρ)), where the in-plane motion has the
closed-form fundamental matrix Φ_θ (with J = k²(t − t₀), s = ρ sin θ,
c = ρ cos θ, s′ = cos θ + e cos 2θ, c′ = −(sin θ + e sin 2θ); rows x̃, z̃, x̃′, z̃′)::

    [1  −c(1 + 1/ρ)   s(1 + 1/ρ)   3ρ²J             ]
    [0   s            c            2 − 3esJ         ]
    [0   2s           2c − e       3(1 − 2esJ)      ]
    [0   s′           c′           −3e(s′J + s/ρ²)  ]

and its inverse at J = 0 in closed form (times 1/(1 − e²), subscript 0 at θ₀)::

    [1 − e²   3es₀(1/ρ₀ + 1/ρ₀²)     −es₀(1 + 1/ρ₀)        2 − ec₀ ]
    [0        −3(s₀/ρ₀)(1 + e²/ρ₀)   s₀(1 + 1/ρ₀)          c₀ − 2e ]
    [0        −3(c₀/ρ₀ + e)          c₀(1 + 1/ρ₀) + e      −s₀     ]
    [0        3ρ₀ + e² − 1           −ρ₀²                  es₀     ]

so that the in-plane transition of the transformed state is
Φ_θ(θ, J) Φ_θ⁻¹(θ₀, 0) (the paper's in-plane STM) and the out-of-plane one is
the rotation by θ − θ₀ (ỹ″ + ỹ = 0).  (Equation numbers vary between the
paper's versions; Orekit's ``YamanakaAnkersenEquations`` cites them as 76, 80
and 84.)  :func:`ya_transformed` returns these two matrices for true
anomalies and a time given independently (as the paper and Orekit's tests
do); :func:`ya_stm` maps them to the LVLH state ``[x, y, z, ẋ, ẏ, ż]``:
``Φ(t, t₀) = T(θ)⁻¹ Φ̃ T(θ₀)`` with T(θ) = [[ρ, 0], [−e sin θ, 1/(k²ρ)]] per axis.

The secular terms enter only through J, which is computed from the time span
itself, so a span of many revolutions loses no precision to the anomalies'
wrapping; the anomalies at the two epochs come from Kepler's equation
(:mod:`rpoplan.dynamics._kepler`).  Φ(t₁, t₂) = Φ(t₂, t₁)⁻¹ holds with the
same formula (J < 0), and det Φ = 1 (the system matrix has zero trace).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._errors import ScenarioError
from .._validate import positive
from ._kepler import check_eccentricity, mean_from_true, true_from_mean
from ._model import RelativeModel

__all__ = ["YAModel", "ya_transformed", "ya_stm", "PHASE_TABLE"]

# Arrays of at most this many epochs look their anomalies up in the model's memo of the last
# _MEMO_SIZE epochs (larger ones, e.g. a dense sampling, are solved directly).
_MEMO_BATCH = 256
_MEMO_SIZE = 4096
# ... and the per-epoch factors of the transition matrices (per epoch, and per set of epochs for the
# last few sets).
_MEMO_FACTORS = 64

#: Nodes per revolution of the tabulated phase Ψ(θ) (see :meth:`YAModel.phase_span`).
PHASE_TABLE = 2048


def _k2(a: float, e: float, mu: float) -> float:
    """k² = √(μ/p³), p = a(1 − e²): θ̇ = k²ρ²."""
    p = a * (1.0 - e) * (1.0 + e)
    return math.sqrt(mu / p**3)


def _fundamental(e: float, th) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Φ_θ(θ, J) = F0 + J f1 ⊗ e₄ and Φ_θ⁻¹(θ, 0) (module docstring): (F0 (..., 4, 4), f1 (..., 4), G (..., 4, 4))."""
    th = np.asarray(th, dtype=float)
    sn, cs = np.sin(th), np.cos(th)
    rho = 1.0 + e * cs
    s, c = rho * sn, rho * cs
    sp = cs + e * (cs * cs - sn * sn)  # cos θ + e cos 2θ
    cp = -(sn + 2.0 * e * sn * cs)  # −(sin θ + e sin 2θ)
    ir = 1.0 / rho
    F = np.zeros(th.shape + (4, 4))
    F[..., 0, 0] = 1.0
    F[..., 0, 1] = -c * (1.0 + ir)
    F[..., 0, 2] = s * (1.0 + ir)
    F[..., 1, 1] = s
    F[..., 1, 2] = c
    F[..., 1, 3] = 2.0
    F[..., 2, 1] = 2.0 * s
    F[..., 2, 2] = 2.0 * c - e
    F[..., 2, 3] = 3.0
    F[..., 3, 1] = sp
    F[..., 3, 2] = cp
    F[..., 3, 3] = -3.0 * e * s * ir * ir
    f1 = np.stack([3.0 * rho * rho, -3.0 * e * s, -6.0 * e * s, -3.0 * e * sp], axis=-1)
    G = np.zeros(th.shape + (4, 4))
    G[..., 0, 0] = (1.0 - e) * (1.0 + e)
    G[..., 0, 1] = 3.0 * e * s * (ir + ir * ir)
    G[..., 0, 2] = -e * s * (1.0 + ir)
    G[..., 0, 3] = 2.0 - e * c
    G[..., 1, 1] = -3.0 * s * ir * (1.0 + e * e * ir)
    G[..., 1, 2] = s * (1.0 + ir)
    G[..., 1, 3] = c - 2.0 * e
    G[..., 2, 1] = -3.0 * (c * ir + e)
    G[..., 2, 2] = c * (1.0 + ir) + e
    G[..., 2, 3] = -s
    G[..., 3, 1] = 3.0 * rho + e * e - 1.0
    G[..., 3, 2] = -rho * rho
    G[..., 3, 3] = e * s
    G /= (1.0 - e) * (1.0 + e)
    return F, f1, G


def _inplane(e: float, th, th0, J) -> np.ndarray:
    """Φ_θ(θ, J) Φ_θ⁻¹(θ₀, 0): the in-plane transition of [x̃, z̃, x̃′, z̃′] (module docstring), (..., 4, 4)."""
    th, th0, J = np.broadcast_arrays(np.asarray(th, float), np.asarray(th0, float), np.asarray(J, float))
    F, f1, _ = _fundamental(e, th)
    F[..., :, 3] += J[..., None] * f1
    return F @ _fundamental(e, th0)[2]


def _outplane(th, th0) -> np.ndarray:
    """[ỹ, ỹ′] transition: the rotation by θ − θ₀, (..., 2, 2)."""
    d = np.asarray(th, float) - np.asarray(th0, float)
    c, s = np.cos(d), np.sin(d)
    return np.stack([np.stack([c, s], -1), np.stack([-s, c], -1)], -2)


def ya_transformed(theta_to, theta_from, tau, *, e: float, a: float, mu: float) -> tuple[np.ndarray, np.ndarray]:
    """The paper's two transition matrices of the transformed variables, true anomalies given explicitly.

    Parameters
    ----------
    theta_to, theta_from : float or array_like
        Target true anomalies θ and θ₀, rad (broadcast together with ``tau``).
    tau : float or array_like
        Time from θ₀ to θ, s (J = k² τ); independent of the anomalies here, as
        in the paper's and Orekit's test cases.
    e, a, mu : float
        Eccentricity [0, 1), semi-major axis (m) and μ (m³/s²) of the target orbit.

    Returns
    -------
    inplane : ndarray, shape (..., 4, 4)
        Transition of [x̃, z̃, x̃′, z̃′] (x̃ = ρx, ′ = d/dθ).
    outplane : ndarray, shape (..., 2, 2)
        Transition of [ỹ, ỹ′].
    """
    e = check_eccentricity(e, "e")
    J = _k2(positive(a, "a", "m"), e, positive(mu, "mu", "m^3/s^2")) * np.asarray(tau, dtype=float)
    return _inplane(e, theta_to, theta_from, J), _outplane(theta_to, theta_from)


def _factors(e: float, k2: float, th) -> tuple:
    """The per-epoch factors of Φ(t, t₀) = L(θ) R(θ₀) + J l(θ) ⊗ R(θ₀)[3] (in plane) and Lo(θ) Ro(θ₀) (out of plane).

    With T(θ) = [[ρ, 0], [−e sin θ, 1/(k²ρ)]] per axis (x̃ = ρx, x̃′ = −e sin θ x + ẋ/(k²ρ)):
    L = T⁻¹F0, l = T⁻¹f1, R = G T (in-plane, order x, z, ẋ, ż); out of plane the rotation by θ − θ₀
    is Rot(θ) Rot(θ₀)ᵀ, so Lo = T⁻¹Rot(θ), Ro = Rot(θ)ᵀT.
    """
    th = np.asarray(th, dtype=float)
    F, f1, G = _fundamental(e, th)
    sn, cs = np.sin(th), np.cos(th)
    rho = 1.0 + e * cs
    q = e * sn
    ir = (1.0 / rho)[..., None, None]
    # T⁻¹: position rows / ρ; velocity rows k²(e sin θ · tilde-position rows + ρ · tilde-rate rows).
    L = np.empty_like(F)
    L[..., :2, :] = F[..., :2, :] * ir
    L[..., 2:, :] = k2 * (q[..., None, None] * F[..., :2, :] + rho[..., None, None] * F[..., 2:, :])
    l = np.empty_like(f1)
    l[..., :2] = f1[..., :2] / rho[..., None]
    l[..., 2:] = k2 * (q[..., None] * f1[..., :2] + rho[..., None] * f1[..., 2:])
    # T on the right: position columns ρ·(·) − e sin θ·(rate columns); rate columns / (k²ρ).
    R = np.empty_like(G)
    R[..., :, :2] = G[..., :, :2] * rho[..., None, None] - G[..., :, 2:] * q[..., None, None]
    R[..., :, 2:] = G[..., :, 2:] * (ir / k2)
    Lo = np.empty(th.shape + (2, 2))
    Lo[..., 0, 0], Lo[..., 0, 1] = cs / rho, sn / rho
    Lo[..., 1, 0] = k2 * (q * cs - rho * sn)
    Lo[..., 1, 1] = k2 * (q * sn + rho * cs)
    Ro = np.empty(th.shape + (2, 2))  # Rot(θ)ᵀ T(θ): Rot(θ)ᵀ = [[c, −s], [s, c]]
    Ro[..., 0, 0] = cs * rho + sn * q
    Ro[..., 0, 1] = -sn / (k2 * rho)
    Ro[..., 1, 0] = sn * rho - cs * q
    Ro[..., 1, 1] = cs / (k2 * rho)
    return L, l, R, Lo, Ro


# The LVLH state [x, y, z, ẋ, ẏ, ż] from the in-plane block (x, z, ẋ, ż) and the out-of-plane (y, ẏ):
# position p of the 6-vector in the order (x, z, ẋ, ż, y, ẏ).
_ORDER = np.array([0, 4, 1, 2, 5, 3])


def _pairs(e: float, k2: float, th_u: np.ndarray, i: np.ndarray, j: np.ndarray, tau: np.ndarray,
           factors: tuple | None = None) -> np.ndarray:
    """Φ for the pairs (θ_u[i], θ_u[j]) with spans τ, (P, 6, 6): the factors of each distinct epoch once."""
    L, l, R, Lo, Ro = _factors(e, k2, th_u) if factors is None else factors
    J = k2 * tau
    blk = np.zeros((i.size, 6, 6))
    Rj = R[j]
    blk[:, :4, :4] = L[i] @ Rj + (J[:, None] * l[i])[:, :, None] * Rj[:, 3, None, :]
    blk[:, 4:, 4:] = Lo[i] @ Ro[j]
    out = blk[:, _ORDER][:, :, _ORDER]
    same = (i == j) & (tau == 0.0)
    if same.any():  # Φ(t, t) = I exactly (a constraint at a burn's epoch sees the burn's Δv unchanged)
        out[same] = np.eye(6)
    return out


def _stm(e: float, k2: float, th, th0, tau) -> np.ndarray:
    th, th0, tau = np.broadcast_arrays(np.asarray(th, float), np.asarray(th0, float), np.asarray(tau, float))
    u, inv = np.unique(np.concatenate([th.reshape(-1), th0.reshape(-1)]), return_inverse=True)
    out = _pairs(e, k2, u, inv[: th.size], inv[th.size:], tau.reshape(-1))
    return out.reshape(th.shape + (6, 6))


def ya_stm(theta_to, theta_from, tau, *, e: float, a: float, mu: float) -> np.ndarray:
    """The Yamanaka–Ankersen transition matrix of the LVLH state ``[x, y, z, ẋ, ẏ, ż]``, anomalies given explicitly.

    ``s(t) = Φ s(t₀)`` with θ = θ(t), θ₀ = θ(t₀), τ = t − t₀ (module docstring).
    For a consistent θ(t) use :meth:`YAModel.stm`.

    Parameters
    ----------
    theta_to, theta_from : float or array_like
        Target true anomalies at the two epochs, rad (broadcast with ``tau``).
    tau : float or array_like
        Time from the second epoch to the first, s (J = k² τ).
    e, a, mu : float
        Eccentricity [0, 1), semi-major axis (m) and μ (m³/s²) of the target orbit.

    Returns
    -------
    ndarray, shape ``broadcast(theta_to, theta_from, tau).shape + (6, 6)``
    """
    e = check_eccentricity(e, "e")
    return _stm(e, _k2(positive(a, "a", "m"), e, positive(mu, "mu", "m^3/s^2")), theta_to, theta_from, tau)


@dataclass(frozen=True)
class YAModel(RelativeModel):
    """Yamanaka–Ankersen: a target on a Kepler orbit of semi-major axis ``a`` and eccentricity ``e``.

    Attributes
    ----------
    a : float
        Semi-major axis, m.
    e : float
        Eccentricity, 0 ≤ e < 1 (e = 0 reproduces Clohessy–Wiltshire).
    mu : float
        Gravitational parameter, m³/s².
    t_ref : float
        Epoch of ``theta_ref``, s.
    theta_ref : float
        The target's true anomaly at ``t_ref``, rad.
    """

    a: float
    e: float
    mu: float
    t_ref: float = 0.0
    theta_ref: float = 0.0
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False, hash=False)
    name = "yamanaka-ankersen"
    label = "YA"

    def __post_init__(self):
        object.__setattr__(self, "a", positive(self.a, "target.semi_major_axis", "m"))
        object.__setattr__(self, "e", check_eccentricity(self.e))
        object.__setattr__(self, "mu", positive(self.mu, "target.mu", "m^3/s^2"))
        for k in ("t_ref", "theta_ref"):
            v = float(getattr(self, k))
            if not math.isfinite(v):
                raise ScenarioError(f"{k} must be finite, got {v!r}", field=f"target.{k}")
            object.__setattr__(self, k, v)
        n = math.sqrt(self.mu / self.a**3)
        if not (math.isfinite(n) and n > 0.0):
            raise ScenarioError(f"a = {self.a!r} m and mu = {self.mu!r} give no usable mean motion", field="target")
        c = self._cache
        c["n"] = n
        c["k2"] = _k2(self.a, self.e, self.mu)
        c["p"] = self.a * (1.0 - self.e) * (1.0 + self.e)
        c["M_ref"] = float(mean_from_true(self.theta_ref, self.e))
        c["theta"] = {}
        c["factors"] = {}
        c["epoch_factors"] = {}

    def __getstate__(self):
        return {"a": self.a, "e": self.e, "mu": self.mu, "t_ref": self.t_ref, "theta_ref": self.theta_ref}

    def __setstate__(self, state):
        object.__setattr__(self, "_cache", {})
        for k, v in state.items():
            object.__setattr__(self, k, v)
        self.__post_init__()

    @property
    def mean_motion(self) -> float:
        return self._cache["n"]

    @property
    def eccentricity(self) -> float:
        return self.e

    # ------------------------------------------------------------------ the target on its orbit
    def true_anomaly(self, t):
        """θ(t) from Kepler's equation, M = M_ref + n(t − t_ref), unwrapped (continuous over revolutions).

        The anomalies of the last few thousand epochs seen are kept (a plan's epochs recur in every
        transition matrix of its assembly, checks and re-solves).

        Parameters
        ----------
        t : float or array_like
            Epochs, s.

        Returns
        -------
        theta : float or ndarray
            The continuous true anomaly at each epoch, rad, shaped as ``t`` (a float for a scalar ``t``).
        """
        t = np.asarray(t, dtype=float)
        if t.size > _MEMO_BATCH:
            return self._anomaly(t)
        memo = self._cache["theta"]
        keys = t.reshape(-1).tolist()
        got = [memo.get(k) for k in keys]
        if None in got:
            miss = sorted({k for k, g in zip(keys, got) if g is None})
            new = dict(zip(miss, np.atleast_1d(self._anomaly(np.array(miss))).tolist()))
            if len(memo) > _MEMO_SIZE:
                memo.clear()
            memo.update(new)
            got = [new[k] if g is None else g for k, g in zip(keys, got)]
        return np.array(got, dtype=float).reshape(t.shape) if t.ndim else float(got[0])

    def _anomaly(self, t):
        M = self._cache["M_ref"] + self.mean_motion * (np.asarray(t, dtype=float) - self.t_ref)
        th = true_from_mean(M, self.e)
        return th if th.ndim else float(th)

    def epoch_of_anomaly(self, theta):
        th = np.asarray(theta, dtype=float)
        t = self.t_ref + (mean_from_true(th, self.e) - self._cache["M_ref"]) / self.mean_motion
        return t if t.ndim else float(t)

    def after_degrees(self, t: float, degrees: float) -> float:
        th = float(self.true_anomaly(t))
        dM = float(mean_from_true(th + math.radians(degrees), self.e) - mean_from_true(th, self.e))
        return float(t) + dM / self.mean_motion

    def _rho(self, t):
        return 1.0 + self.e * np.cos(self.true_anomaly(t))

    def rate(self, t):
        """θ̇ = k²ρ², rad/s.

        Parameters
        ----------
        t : float or array_like
            Epochs, s.

        Returns
        -------
        rate : float or ndarray
            θ̇ at each epoch, rad/s, shaped as ``t`` (a float for a scalar ``t``).
        """
        r = self._cache["k2"] * self._rho(t) ** 2
        return r if np.ndim(r) else float(r)

    def radius(self, t):
        """r = p/ρ, m.

        Parameters
        ----------
        t : float or array_like
            Epochs, s.

        Returns
        -------
        radius : float or ndarray
            The target's orbit radius at each epoch, m, shaped as ``t`` (a float for a scalar ``t``).
        """
        r = self._cache["p"] / self._rho(t)
        return r if np.ndim(r) else float(r)

    def local_rate(self, t):
        """max(θ̇, √(μ/r³)) = √(μ/r³) max(√ρ, 1) (θ̇² = ρ μ/r³).

        Parameters
        ----------
        t : float or array_like
            Epochs, s.

        Returns
        -------
        rate : float or ndarray
            The fastest natural rate of the coasting motion at each epoch, rad/s, shaped as ``t``.
        """
        rho = self._rho(t)
        k = self._cache["k2"] * rho**1.5  # √(μ/r³) = k² ρ^{3/2}
        r = k * np.maximum(np.sqrt(rho), 1.0)
        return r if np.ndim(r) else float(r)

    # ------------------------------------------------------------------ relative motion
    def stm(self, t_to, t_from) -> np.ndarray:
        t_to = np.asarray(t_to, dtype=float)
        t_from = np.asarray(t_from, dtype=float)
        if not (np.all(np.isfinite(t_to)) and np.all(np.isfinite(t_from))):
            raise ScenarioError("transfer times must be finite", field="tau")
        a, b = np.broadcast_arrays(t_to, t_from)
        # Kepler's equation and the factors once per distinct epoch (an assembly repeats a few epochs).
        u, inv = np.unique(np.concatenate([a.reshape(-1), b.reshape(-1)]), return_inverse=True)
        th = np.asarray(self.true_anomaly(u), dtype=float).reshape(-1)
        fac = self._factors_of(u, th)
        out = _pairs(self.e, self._cache["k2"], th, inv[: a.size], inv[a.size:], (a - b).reshape(-1), fac)
        return out.reshape(a.shape + (6, 6))

    def prepare(self, epochs) -> None:
        """Solve Kepler's equation and form the per-epoch factors at these epochs once (memoised; a
        scenario's burn and constraint epochs).

        Parameters
        ----------
        epochs : array_like
            Epochs, s, at which transition matrices will be needed.
        """
        u = np.unique(np.asarray(epochs, dtype=float).reshape(-1))
        if 0 < u.size <= _MEMO_BATCH:
            self._factors_of(u, np.asarray(self.true_anomaly(u), dtype=float).reshape(-1))

    def _factors_of(self, u: np.ndarray, th: np.ndarray) -> tuple:
        """The factors of :func:`_factors` at the sorted distinct epochs ``u`` (anomalies ``th``), memoised per set
        of epochs and per epoch (the sets of an assembly's calls differ, their epochs do not)."""
        if u.size > _MEMO_BATCH:
            return _factors(self.e, self._cache["k2"], th)
        sets, per = self._cache["factors"], self._cache["epoch_factors"]
        key = u.tobytes()
        fac = sets.get(key)
        if fac is not None:
            return fac
        keys = u.tolist()
        rows = [per.get(k) for k in keys]
        miss = [i for i, r in enumerate(rows) if r is None]
        if miss:
            new = _factors(self.e, self._cache["k2"], th[miss])
            if len(per) > _MEMO_SIZE:
                per.clear()
            for j, i in enumerate(miss):
                rows[i] = per[keys[i]] = tuple(f[j] for f in new)
        fac = tuple(np.stack([r[q] for r in rows]) for q in range(5))
        if len(sets) > _MEMO_FACTORS:
            sets.clear()
        sets[key] = fac
        return fac

    def superpose(self, times, burn_times, burn_dvs, out=None) -> np.ndarray:
        """Σ_{t_k ≤ t} Φ(t, t_k)[:, 3:6] Δv_k by cumulative sums over the burns (the base class's contract).

        With the per-epoch factors Φ(t, t_k) = L(t) R(t_k) + k²(t − t_k) l(t) ⊗ R(t_k)[3] (in plane) and
        Lo(t) Ro(t_k) (out of plane), the sum over the burns before t is L(t) Σ R(t_k)V_k +
        k² l(t) ((t − o) Σ c_k − Σ (t_k − o) c_k) with c_k = R(t_k)[3]·V_k: prefix sums over the burns sorted
        by time, O(times + burns) instead of O(times × burns) transition matrices.

        Parameters
        ----------
        times : ndarray, shape (m,)
            Epochs, s.
        burn_times : ndarray, shape (b,)
            Burn epochs, s.
        burn_dvs : ndarray, shape (b, 3)
            The burns' LVLH Δv, length unit/s.
        out : ndarray, shape (m, 6), optional
            Added to in place (e.g. the coasted initial state).

        Returns
        -------
        states : ndarray, shape (m, 6)
            The LVLH state (length unit, length unit/s) the burns add at each of ``times``; ``out`` when given.
        """
        times = np.asarray(times, dtype=float).reshape(-1)
        bt = np.asarray(burn_times, dtype=float).reshape(-1)
        dv = np.asarray(burn_dvs, dtype=float).reshape(-1, 3)
        out = np.zeros((times.size, 6)) if out is None else out
        if bt.size == 0 or times.size == 0:
            return out
        order = np.argsort(bt, kind="stable")
        bt, dv = bt[order], dv[order]
        k2 = self._cache["k2"]
        L, l, _, Lo, _ = _factors(self.e, k2, np.asarray(self.true_anomaly(times), dtype=float).reshape(-1))
        _, _, R, _, Ro = _factors(self.e, k2, np.asarray(self.true_anomaly(bt), dtype=float).reshape(-1))
        v_in = np.einsum("kij,kj->ki", R[:, :, 2:4], dv[:, [0, 2]])  # R(t_k) [0, 0, Δvx, Δvz]
        v_out = Ro[:, :, 1] * dv[:, 1:2]  # Ro(t_k) [0, Δvy]
        o = bt[0]
        c = v_in[:, 3]
        zero = np.zeros((1, 4))
        S_in = np.concatenate([zero, np.cumsum(v_in, axis=0)])
        S_out = np.concatenate([zero[:, :2], np.cumsum(v_out, axis=0)])
        C = np.concatenate([[0.0], np.cumsum(c)])
        D = np.concatenate([[0.0], np.cumsum((bt - o) * c)])
        k = np.searchsorted(bt, times, side="right")  # burns at or before each time (post-burn)
        a_in = np.einsum("mij,mj->mi", L, S_in[k]) + l * (k2 * ((times - o) * C[k] - D[k]))[:, None]
        a_out = np.einsum("mij,mj->mi", Lo, S_out[k])
        out[:, [0, 2, 3, 5]] += a_in  # (x, z, ẋ, ż) of the in-plane block
        out[:, [1, 4]] += a_out
        return out

    def accel_rows(self, t) -> np.ndarray:
        """R(t) with [ẍ, ÿ, z̈] = R(t) s (module docstring), shape ``np.shape(t) + (3, 6)``.

        Parameters
        ----------
        t : float or array_like
            Epochs, s.

        Returns
        -------
        rows : ndarray, shape ``np.shape(t) + (3, 6)``
            R(t): the LVLH acceleration (length unit/s²) of a coasting state is ``R(t) @ s``.
        """
        th = np.asarray(self.true_anomaly(t), dtype=float)
        e, k2 = self.e, self._cache["k2"]
        rho = 1.0 + e * np.cos(th)
        w = k2 * rho**2  # θ̇
        kk = k2 * k2 * rho**3  # μ/r³
        wd = -2.0 * k2 * k2 * e * rho**3 * np.sin(th)  # θ̈ = −2ṙθ̇/r
        R = np.zeros(th.shape + (3, 6))
        R[..., 0, 0] = w * w - kk
        R[..., 0, 2] = wd
        R[..., 0, 5] = 2.0 * w
        R[..., 1, 1] = -kk
        R[..., 2, 0] = -wd
        R[..., 2, 2] = w * w + 2.0 * kk
        R[..., 2, 3] = -2.0 * w
        return R

    # ------------------------------------------------------------------ sampling
    def _phase_table(self):
        """Ψ(θ) = ∫₀^θ max(1, ρ^{−1/2}) dθ′ on one revolution (dΨ = local_rate dt), and Ψ per revolution."""
        tab = self._cache.get("phase")
        if tab is None:
            th = np.linspace(0.0, 2.0 * math.pi, PHASE_TABLE + 1)
            f = np.maximum(1.0, 1.0 / np.sqrt(1.0 + self.e * np.cos(th)))
            psi = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(th))])
            tab = self._cache["phase"] = (th, psi, float(psi[-1]))
        return tab

    def _phase(self, theta):
        th_t, psi_t, per = self._phase_table()
        k = np.floor(np.asarray(theta) / (2.0 * math.pi))
        return np.interp(np.asarray(theta) - 2.0 * math.pi * k, th_t, psi_t) + per * k

    def _anomaly_of_phase(self, psi):
        th_t, psi_t, per = self._phase_table()
        k = np.floor(np.asarray(psi) / per)
        return np.interp(np.asarray(psi) - per * k, psi_t, th_t) + 2.0 * math.pi * k

    def phase_span(self, t_a: float, t_b: float) -> float:
        th = np.asarray(self.true_anomaly(np.array([t_a, t_b], dtype=float)))
        ps = self._phase(th)
        return float(ps[1] - ps[0])

    def sample(self, t_a: float, t_b: float, n: int) -> np.ndarray:
        if n < 2 or t_b <= t_a:
            return np.linspace(t_a, t_b, max(int(n), 1))
        th = np.asarray(self.true_anomaly(np.array([t_a, t_b], dtype=float)))
        ps = self._phase(th)
        t = np.asarray(self.epoch_of_anomaly(self._anomaly_of_phase(np.linspace(ps[0], ps[1], int(n)))), dtype=float)
        t[0], t[-1] = t_a, t_b
        return np.clip(np.maximum.accumulate(t), t_a, t_b)
