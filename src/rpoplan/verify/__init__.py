"""Nonlinear verification of linear plans: the two-body truth model, iterative targeting, closed-loop glideslope flights.

* :class:`CircularOrbit`, :class:`KeplerOrbit`, :func:`lvc_to_inertial`, :func:`inertial_to_lvc`,
  :func:`impulse_axes` — the relative frames (curvilinear LVC, default, or
  rectilinear LVLH) and their exact maps to inertial states.
* :class:`TruthModel` — two-body propagation with impulsive burns.
* :func:`verify` — a plan's constraint misses in the truth model.
* :func:`iterate` — iterative targeting with the MM_CW_TGT system as corrector.
* :func:`simulate_glideslope` — closed-loop RPOP / optimal glideslope flights
  in two-body dynamics (Zanetti & Clark).
* :func:`glideslope_monte_carlo` — the same flights for many dispersed
  samples at once, under navigation and execution errors (vectorised).

See docs/verification.md.
"""

from ._frames import (
    FRAMES,
    CircularOrbit,
    KeplerOrbit,
    impulse_axes,
    inertial_to_lvc,
    lvc_to_inertial,
    relative_acceleration,
    target_state,
)
from ._glideslope_mc import GlideslopeMonteCarlo, glideslope_monte_carlo
from ._glideslope_sim import LAWS, PDGains, SimulationResult, simulate_glideslope
from ._iterate import JACOBIANS, IterationResult, iterate
from ._truth import TruthModel, TruthTrajectory
from ._verify import ACCELERATIONS, Miss, VerificationResult, constraint_units, row_tolerances, verify

__all__ = [
    "ACCELERATIONS",
    "FRAMES",
    "GlideslopeMonteCarlo",
    "JACOBIANS",
    "LAWS",
    "PDGains",
    "SimulationResult",
    "simulate_glideslope",
    "glideslope_monte_carlo",
    "CircularOrbit",
    "KeplerOrbit",
    "IterationResult",
    "Miss",
    "TruthModel",
    "TruthTrajectory",
    "VerificationResult",
    "constraint_units",
    "impulse_axes",
    "inertial_to_lvc",
    "iterate",
    "lvc_to_inertial",
    "relative_acceleration",
    "row_tolerances",
    "target_state",
    "verify",
]
