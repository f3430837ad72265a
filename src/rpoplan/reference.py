"""Published reference numbers, in one place for tests, examples and benchmarks.

Each constant names its source (paper, section, equation or figure) and records its printed
precision: the unit of its last printed digit, in the constant's own units.  Values are
transcribed as printed (rounded); a computed value reproduces one when it lies within
:func:`printed_tolerance` of it.  The papers: docs/references.md.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "DANNEMILLER_NUMERICAL_DV",
    "DANNEMILLER_NUMERICAL_DV_PRECISION",
    "DANNEMILLER_NUMERICAL_A",
    "DANNEMILLER_NUMERICAL_B",
    "DANNEMILLER_NUMERICAL_MATRIX_PRECISION",
    "ZANETTI_CLARK",
    "printed_tolerance",
]


def printed_tolerance(precision: float) -> float:
    """How far a computed value may lie from a printed one: half a unit in its last printed digit.

    Plus 1e-7 of that unit, so that the binary rounding of the two numbers does
    not decide a difference of exactly half a unit.

    Parameters
    ----------
    precision : float
        The unit of the last printed digit (0.01 for a value printed as -18.96), in the value's units.

    Returns
    -------
    tolerance : float
        ``0.5 * precision + 1e-7 * precision``, in the same units.
    """
    return 0.5 * precision + 1e-7 * precision


#: Dannemiller (2011), section "NC, NH, NSR, TPI, TPF numerical example": Δv per burn in ft/s,
#: the solution of Eq. (8) printed after the A and B matrices (problems/dannemiller-numerical-example.toml).
#: The zeros are the components a burn does not fire (printed "0").
DANNEMILLER_NUMERICAL_DV: dict[str, tuple[float, float, float]] = {
    "NC": (-18.96, 0.0, 0.0),
    "NH": (-1.21, 0.0, 0.0),
    "NSR": (14.36, 0.0, 20.86),
    "TPI": (3.05, -0.21, -2.09),
    "TPF": (2.76, -2.46, 3.33),
}
#: Printed precision of :data:`DANNEMILLER_NUMERICAL_DV`: two decimals, 0.01 ft/s.
DANNEMILLER_NUMERICAL_DV_PRECISION = 0.01

#: Same example, the A matrix of the linear system Eq. (7) as printed (the paper prints it "· 10⁴":
#: multiply by 10⁴ for the matrix itself), rows z@NSR, zdot@NSR, zddot@NSR, elevation@TPI,
#: x..zdot@TPF; four decimals (:data:`DANNEMILLER_NUMERICAL_MATRIX_PRECISION`), "-0.0000" kept as −0.
DANNEMILLER_NUMERICAL_A = np.array(
    [
        [0, 0, 0.0002, -0.0328, 0, -0.0505],
        [0, 0, -0.0000, 0.0001, 0, 0.0001],
        [0, 0, 0.0000, -0.0000, 0, 0.0000],
        [0.0001, 0, 0.0075, -3.2096, 0, 0.2204],
        [0.0001, 0, 0.0148, -6.4359, 0, 0.1599],
        [0, 0.0000, 0, 0, -0.0857, 0],
        [0, 0, 0.0004, -0.1599, 0, -0.0857],
        [0, 0, 0.0000, -0.0003, 0, -0.0002],
        [0, 0.0000, 0, 0, 0.0000, 0],
        [0, 0, -0.0000, 0.0002, 0, 0.0000],
    ]
)

#: Same example, the B matrix of Eq. (7) as printed (also "· 10⁴"), columns NC.x, NH.x, NSR.x,
#: NSR.z, TPI.x, TPI.y, TPI.z, TPF.x, TPF.y, TPF.z; four decimals.
DANNEMILLER_NUMERICAL_B = np.array(
    [
        [-0.0328, -0.3109, 0, 0, 0, 0, 0, 0, 0, 0],
        [0.0001, -0.0001, 0, 0.0001, 0, 0, 0, 0, 0, 0],
        [-0.0000, 0.0000, -0.0000, 0, 0, 0, 0, 0, 0, 0],
        [-3.2096, -0.9397, -0.7863, 0.1878, 0, 0, 0, 0, 0, 0],
        [-6.4359, -1.7001, -1.6583, 0.0614, -0.3217, 0, 0.2824, 0, 0, 0],
        [0, 0, 0, 0, 0, 0.0658, 0, 0, 0, 0],
        [-0.1599, -0.1839, -0.0614, -0.0658, -0.2824, 0, 0.0658, 0, 0, 0],
        [-0.0003, -0.0003, -0.0000, -0.0002, -0.0006, 0, 0.0002, 0.0001, 0, 0],
        [0, 0, 0, 0, 0, -0.0001, 0, 0, 0.0001, 0],
        [0.0002, -0.0002, 0.0002, 0.0001, -0.0002, 0, -0.0001, 0, 0, 0.0001],
    ]
)


#: Printed precision of :data:`DANNEMILLER_NUMERICAL_A` and :data:`DANNEMILLER_NUMERICAL_B`,
#: before the factor 10⁴: four decimals.
DANNEMILLER_NUMERICAL_MATRIX_PRECISION = 1e-4


#: Zanetti & Clark, section "Guidance Laws Comparison" (running text, no table): the two approaches
#: flown with guidance every 1 s, perfect navigation, in central gravity.  Per case: the bundled
#: scenario, the transfer time ``duration`` (s), per law (``rpop``: glideslope, ``optimal``) the
#: total Δv (m/s) and ∫uᵀu dt (m²/s³; the text prints "mm/s^2" for the V-bar, i.e. 10⁻³ m²/s³, and
#: "m/s^2" for the R-bar: docs/errata.md), and ``precision``, the unit of the last printed digit
#: of each of these values in the same units.
#:
#: * ``vbar``: the Shuttle V-bar paragraph (with Fig. 1): "a constant-rate approach at 0.1 ft/s
#:   lasting 3000 seconds"; ∫uᵀu "0.9433 mm/s^2 and 0.0168 mm/s^2"; Δv "0.2372 m/s, while the
#:   optimal solution requires 0.2235 m/s, a 5.78% improvement" (``dv_saving_percent``).
#: * ``rbar``: the Cygnus R-bar paragraph: ∫uᵀu "0.24 m/s^2 for glideslope and 0.0012 m/s^2 for
#:   the optimal solution"; Δv "1.187 m/s while glideslope requires only 1.021 m/s"; "a transfer
#:   time of 1791 s".
ZANETTI_CLARK: dict[str, dict] = {
    "vbar": {"file": "glideslope-vbar-shuttle.toml", "duration": 3000.0,
             "rpop": (0.2372, 0.9433e-3), "optimal": (0.2235, 0.0168e-3), "dv_saving_percent": 5.78,
             "precision": {"duration": 1.0, "rpop": (1e-4, 1e-7), "optimal": (1e-4, 1e-7),
                           "dv_saving_percent": 0.01}},
    "rbar": {"file": "glideslope-rbar-cygnus.toml", "duration": 1791.0,
             "rpop": (1.021, 0.24), "optimal": (1.187, 0.0012),
             "precision": {"duration": 1.0, "rpop": (1e-3, 1e-2), "optimal": (1e-3, 1e-4)}},
}
