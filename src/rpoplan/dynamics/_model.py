"""The relative-dynamics model: the one seam between the dynamics and everything above them.

A model is a linear relative-motion model in the papers' LVLH/LVC frame
(x downrange, y = −orbit normal, z toward the Earth — Orekit's
``LVLH_CCSDS``).  The assembly, the plan checks, the convex methods and the
primer vector, the gains and the sweeps use only this interface; none of them
asks which model it holds.  A model provides:

* :meth:`stm` — the transition matrix Φ(t₂, t₁) of coasting flight,
  ``s(t₂) = Φ(t₂, t₁) s(t₁)``, vectorised over broadcast epochs;
* :meth:`accel_rows` — the linearised acceleration of a coasting state at an
  epoch, ``s̈ = R(t) s`` with R (3, 6) (the PVA rows of Dannemiller eq. 10);
* :meth:`rate` and :meth:`radius` — the target's orbital rate θ̇(t) (rad/s) and
  radius (m) at an epoch, :meth:`true_anomaly` and its inverse
  :meth:`epoch_of_anomaly`, and :meth:`after_degrees` (an event offset in
  degrees of true anomaly);
* :meth:`local_rate` — the largest natural rate of the linearised coasting
  dynamics at an epoch, max(θ̇, √(μ/r³)) (ω for CW): the rate that the
  interpolation bounds between samples use (path constraints, the primer
  vector's Lawden bound);
* :meth:`phase_span` and :meth:`sample` — the phase Ψ = ∫ local_rate dt between
  two epochs and epochs equally spaced in it (for CW, ω Δt and equal time
  steps), so that sampling "k per revolution" resolves a perigee pass;
* :attr:`mean_motion` — n, the rate scale of the physical conditioning check
  (:mod:`rpoplan.assembly._conditioning`).

Models are frozen dataclasses, hashable by value (they key memoised
transition matrices).  Clohessy–Wiltshire is :class:`CWModel`,
Yamanaka–Ankersen :class:`rpoplan.dynamics.YAModel`, Schweighart–Sedwick (J2)
:class:`rpoplan.dynamics.SSModel`, Koenig–Guffanti–D'Amico (J2, any e) :class:`rpoplan.dynamics.KoenigModel`.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass

import numpy as np

from ._cw import check_mean_motion, cw_stm, pva

__all__ = ["RelativeModel", "CWModel", "as_model", "DYNAMICS"]

#: The models' names, as in a scenario's ``[target] dynamics`` and in ``--json``.
DYNAMICS = ("cw", "yamanaka-ankersen", "schweighart-sedwick", "koenig-j2")

#: Largest number of doubles in one block of :meth:`RelativeModel.superpose` (≈ 32 MB).
BLOCK_ELEMENTS = 4_000_000

#: Up to this many (time, burn) pairs :meth:`CWModel.superpose` evaluates every pair's transition matrix
#: (the most accurate sum); beyond it, burn-time grids' checks, the harmonic prefix sums (O(times + burns)).
PAIRWISE_LIMIT = 200_000

# Φ(τ)[:, 3:6] of CW = K0 + a K1 + sin a Ks + cos a Kc with a = ωτ, each K times [1/ω or 1 or ω] per row
# (rows x y z ẋ ẏ ż, columns the Δv axes x y z), read off the closed form of rpoplan.dynamics.cw_stm:
# position rows carry 1/ω, velocity rows 1.
_CW_K = np.zeros((4, 6, 3))
_CW_K[0, 2, 0], _CW_K[0, 3, 0], _CW_K[0, 0, 2] = -2.0, -3.0, 2.0          # 1
_CW_K[1, 0, 0] = -3.0                                                     # a
_CW_K[2, 0, 0], _CW_K[2, 1, 1], _CW_K[2, 5, 0] = 4.0, 1.0, -2.0           # sin a
_CW_K[2, 2, 2], _CW_K[2, 3, 2] = 1.0, 2.0
_CW_K[3, 2, 0], _CW_K[3, 3, 0], _CW_K[3, 4, 1] = 2.0, 4.0, 1.0            # cos a
_CW_K[3, 0, 2], _CW_K[3, 5, 2] = -2.0, 1.0


class RelativeModel(abc.ABC):
    """Interface of a linear relative-motion model (module docstring)."""

    #: Short name, as in a scenario's ``[target] dynamics`` and in ``--json`` (``"cw"``, …).
    name: str = ""
    #: Short name for labels in tables and figures ("CW", "YA").
    label: str = ""

    @property
    @abc.abstractmethod
    def mean_motion(self) -> float:
        """n = √(μ/a³), rad/s: the target's mean motion, the rate scale of conditioning and sampling."""

    @property
    def eccentricity(self) -> float:
        """The target orbit's eccentricity (0 for a circular target)."""
        return 0.0

    @property
    def period(self) -> float:
        """Orbital period 2π/n, s."""
        return 2.0 * math.pi / self.mean_motion

    @abc.abstractmethod
    def stm(self, t_to, t_from) -> np.ndarray:
        """Φ(t_to, t_from), shape ``broadcast(t_to, t_from).shape + (6, 6)``: ``s(t_to) = Φ s(t_from)``.

        Valid for t_to < t_from too (the inverse transition).

        Parameters
        ----------
        t_to, t_from : float or array_like
            Epochs, s (broadcast against each other).

        Returns
        -------
        phi : ndarray, shape ``broadcast(t_to, t_from).shape + (6, 6)``
            The transition matrix of the LVLH state (x, y, z, ẋ, ẏ, ż) from ``t_from`` to ``t_to``:
            ``s(t_to) = phi @ s(t_from)`` with the state in any one length unit (and that unit per s).
        """

    @abc.abstractmethod
    def accel_rows(self, t) -> np.ndarray:
        """R(t), shape ``np.shape(t) + (3, 6)``: the coasting acceleration ``[ẍ, ÿ, z̈] = R(t) s`` at epoch t.

        Parameters
        ----------
        t : float or array_like
            Epochs, s.

        Returns
        -------
        rows : ndarray, shape ``np.shape(t) + (3, 6)``
            R(t): the LVLH acceleration (length unit/s²) of a coasting state is ``R(t) @ s``, columns 1/s² on
            position and 1/s on velocity.
        """

    @abc.abstractmethod
    def rate(self, t):
        """θ̇(t), rad/s: the target's orbital rate at epoch t (broadcasts).

        Parameters
        ----------
        t : float or array_like
            Epochs, s.

        Returns
        -------
        rate : float or ndarray
            θ̇ at each epoch, rad/s, shaped as ``t`` (a float for a scalar ``t``).
        """

    @abc.abstractmethod
    def radius(self, t):
        """The target's orbit radius at epoch t, m (broadcasts).

        Parameters
        ----------
        t : float or array_like
            Epochs, s.

        Returns
        -------
        radius : float or ndarray
            The target's distance from the Earth's centre at each epoch, m, shaped as ``t`` (NaN when the model
            does not know it).
        """

    @abc.abstractmethod
    def true_anomaly(self, t):
        """The target's true anomaly at epoch t, rad, continuous over revolutions (for a circular orbit:
        its argument of latitude measured from the model's reference epoch).

        Parameters
        ----------
        t : float or array_like
            Epochs, s.

        Returns
        -------
        theta : float or ndarray
            The continuous true anomaly at each epoch, rad, shaped as ``t``.
        """

    @abc.abstractmethod
    def epoch_of_anomaly(self, theta):
        """The epoch at which the (continuous) true anomaly is ``theta``: the inverse of :meth:`true_anomaly`.

        Parameters
        ----------
        theta : float or array_like
            Continuous true anomalies, rad.

        Returns
        -------
        t : float or ndarray
            The epoch of each anomaly, s, shaped as ``theta``.
        """

    @abc.abstractmethod
    def after_degrees(self, t: float, degrees: float) -> float:
        """The epoch at which the target's true anomaly has advanced by ``degrees`` from its value at ``t``.

        Parameters
        ----------
        t : float
            Starting epoch, s.
        degrees : float
            Advance of the true anomaly, deg (negative goes back).

        Returns
        -------
        epoch : float
            The epoch at which the true anomaly equals its value at ``t`` plus ``degrees``, s.
        """

    @abc.abstractmethod
    def local_rate(self, t):
        """max(θ̇, √(μ/r³)) at epoch t, rad/s (broadcasts): the fastest natural rate of the coasting motion.

        Parameters
        ----------
        t : float or array_like
            Epochs, s.

        Returns
        -------
        rate : float or ndarray
            max(θ̇, √(μ/r³)) at each epoch, rad/s, shaped as ``t``.
        """

    @abc.abstractmethod
    def phase_span(self, t_a: float, t_b: float) -> float:
        """Ψ(t_b) − Ψ(t_a), rad, with dΨ = :meth:`local_rate` dt (ω (t_b − t_a) for CW).

        Parameters
        ----------
        t_a, t_b : float
            Epochs, s.

        Returns
        -------
        span : float
            Ψ(t_b) − Ψ(t_a), rad (negative when t_b < t_a).
        """

    @abc.abstractmethod
    def sample(self, t_a: float, t_b: float, n: int) -> np.ndarray:
        """``n`` epochs from t_a to t_b (both included, increasing) equally spaced in the phase Ψ.

        Parameters
        ----------
        t_a, t_b : float
            First and last epoch, s.
        n : int
            Number of epochs.

        Returns
        -------
        epochs : ndarray, shape (n,)
            Increasing epochs, s, from exactly ``t_a`` to exactly ``t_b``.
        """

    def prepare(self, epochs) -> None:
        """A hint that transition matrices between these epochs will be asked for (a model may precompute);
        the default does nothing.

        Parameters
        ----------
        epochs : array_like
            Epochs, s, at which transition matrices will be needed.
        """

    def superpose(self, times, burn_times, burn_dvs, out=None) -> np.ndarray:
        """Σ_{t_k ≤ t} Φ(t, t_k)[:, 3:6] Δv_k at each of ``times``: what the impulses add to the state, (m, 6).

        The superposition of Dannemiller eq. (1) (post-burn convention: a burn at t counts at t).  This
        default evaluates every (time, burn) pair, in blocks of at most :data:`BLOCK_ELEMENTS` doubles; a
        model may sum it faster (Yamanaka–Ankersen: cumulative sums over its fundamental matrix).

        Parameters
        ----------
        times : ndarray, shape (m,)
        burn_times : ndarray, shape (b,)
        burn_dvs : ndarray, shape (b, 3)
        out : ndarray, shape (m, 6), optional
            Added to in place (e.g. the coasted initial state).

        Returns
        -------
        ndarray, shape (m, 6)
            ``out`` when given.
        """
        times = np.asarray(times, dtype=float)
        bt = np.asarray(burn_times, dtype=float).reshape(-1)
        dv = np.asarray(burn_dvs, dtype=float).reshape(-1, 3)
        out = np.zeros((times.size, 6)) if out is None else out
        block = max(1, BLOCK_ELEMENTS // max(1, 18 * times.size))
        for j in range(0, bt.size, block):
            tb, dvb = bt[j : j + block], dv[j : j + block]
            after = times[:, None] >= tb[None, :]
            cols = self.stm(times[:, None], np.where(after, tb[None, :], times[:, None]))[..., :, 3:6]  # (m, b, 6, 3)
            out += np.einsum("mbij,bj,mb->mi", cols, dvb, after)
        return out


@dataclass(frozen=True)
class CWModel(RelativeModel):
    """Clohessy–Wiltshire: a circular target of mean motion ω (Dannemiller's and Zanetti & Clark's model).

    Coasting flight ``ẍ = 2ωż``, ``ÿ = −ω²y``, ``z̈ = 3ω²z − 2ωẋ``; the transition
    depends only on t₂ − t₁ (:func:`rpoplan.dynamics.cw_stm`).

    Attributes
    ----------
    omega : float
        Mean motion, rad/s (> 0).
    orbit_radius : float
        Radius of the circular orbit, m (NaN when unknown: the relative motion does not need it).
    t_ref : float
        Epoch of true anomaly 0 (the argument of latitude is measured from it), s.
    """

    omega: float
    orbit_radius: float = math.nan
    t_ref: float = 0.0
    name = "cw"
    label = "CW"

    def __post_init__(self):
        object.__setattr__(self, "omega", check_mean_motion(self.omega))

    @property
    def mean_motion(self) -> float:
        return self.omega

    def stm(self, t_to, t_from) -> np.ndarray:
        return cw_stm(self.omega, np.asarray(t_to, dtype=float) - np.asarray(t_from, dtype=float))

    def accel_rows(self, t) -> np.ndarray:
        return np.broadcast_to(pva(self.omega), np.shape(t) + (3, 6))

    def rate(self, t):
        return np.full(np.shape(t), self.omega) if np.ndim(t) else self.omega

    def radius(self, t):
        return np.full(np.shape(t), self.orbit_radius) if np.ndim(t) else self.orbit_radius

    def true_anomaly(self, t):
        return self.omega * (np.asarray(t, dtype=float) - self.t_ref)

    def epoch_of_anomaly(self, theta):
        return self.t_ref + np.asarray(theta, dtype=float) / self.omega

    def after_degrees(self, t: float, degrees: float) -> float:
        return t + degrees * (self.period / 360.0)

    def local_rate(self, t):
        return self.rate(t)

    def phase_span(self, t_a: float, t_b: float) -> float:
        return self.omega * (t_b - t_a)

    def sample(self, t_a: float, t_b: float, n: int) -> np.ndarray:
        return np.linspace(t_a, t_b, n)

    def superpose(self, times, burn_times, burn_dvs, out=None) -> np.ndarray:
        """Σ_{t_k ≤ t} Φ(t − t_k)[:, 3:6] Δv_k (the base class's contract), by harmonic prefix sums when large.

        Every entry of Φ(τ)[:, 3:6] is a combination of 1, a, sin a and cos a (a = ωτ), and with phases
        measured from the first burn o, sin ω(t − t_k) = sin φ cos φ_k − cos φ sin φ_k (φ = ω(t − o),
        φ_k = ω(t_k − o)), so the sum over the burns before t is K0 S + K1 (φ S − Σφ_k Δv_k) +
        Ks (sin φ C − cos φ S_s) + Kc (cos φ C + sin φ S_s) with the prefix sums S = ΣΔv_k,
        C = Σ cos φ_k Δv_k, S_s = Σ sin φ_k Δv_k: O(times + burns).  Its rounding is absolute, of order
        ε Σ‖Δv_k‖ (1 + φ)/ω in position, where the pairwise sum is relative per term; so up to
        :data:`PAIRWISE_LIMIT` pairs every pair is evaluated as the base class does.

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
        if times.size * bt.size <= PAIRWISE_LIMIT:
            return super().superpose(times, bt, burn_dvs, out=out)
        dv = np.asarray(burn_dvs, dtype=float).reshape(-1, 3)
        out = np.zeros((times.size, 6)) if out is None else out
        order = np.argsort(bt, kind="stable")
        bt, dv = bt[order], dv[order]
        w, o = self.omega, bt[0]
        ph_k = w * (bt - o)
        zero = np.zeros((1, 3))
        S = np.concatenate([zero, np.cumsum(dv, axis=0)])
        P = np.concatenate([zero, np.cumsum(ph_k[:, None] * dv, axis=0)])
        C = np.concatenate([zero, np.cumsum(np.cos(ph_k)[:, None] * dv, axis=0)])
        Ss = np.concatenate([zero, np.cumsum(np.sin(ph_k)[:, None] * dv, axis=0)])
        k = np.searchsorted(bt, times, side="right")  # burns at or before each time (post-burn)
        ph = w * (times - o)
        sn, cs = np.sin(ph)[:, None], np.cos(ph)[:, None]
        terms = (S[k], ph[:, None] * S[k] - P[k], sn * C[k] - cs * Ss[k], cs * C[k] + sn * Ss[k])
        add = sum(np.einsum("ij,mj->mi", K, v) for K, v in zip(_CW_K, terms))
        add[:, :3] /= w
        out += add
        return out


def as_model(model_or_omega) -> RelativeModel:
    """A :class:`RelativeModel` as given, or the CW model of a mean motion (rad/s).

    Parameters
    ----------
    model_or_omega : RelativeModel or float
        A model, or the mean motion ω of a circular target, rad/s.

    Returns
    -------
    model : RelativeModel
        ``model_or_omega`` itself, or ``CWModel(model_or_omega)``.
    """
    if isinstance(model_or_omega, RelativeModel):
        return model_or_omega
    return CWModel(model_or_omega)
