"""The MM_CW_TGT linear system ``s_c = A s0 + B dv``, its conditioning, and position maps.

The third layer, above the scenario: :func:`assemble` forms the system with
labelled rows and columns (Dannemiller 2011, General Pattern),
:func:`controllability` judges it in physical scale, :func:`position_maps` and :func:`state_maps`
give positions and states as affine maps of the initial state and the burns.
"""

from ._conditioning import (
    MAX_CONDITION,
    WARN_CONDITION,
    Controllability,
    IllConditionedWarning,
    condition_from_singular_values,
    controllability,
    length_scale,
    nondimensional_B,
    physical_condition,
    rate_power,
    require_controllable,
    singular_cut,
)
from ._system import LinearSystem, assemble, burn_influence, influence
from .._lazy import lazy_getattr

# Imported when first used: the position maps and the solver-side scaling serve the convex methods.
__getattr__ = lazy_getattr(__name__, {"position_maps": "._positions", "state_maps": "._positions",
                                      "row_scaling": "._scaling"})

__all__ = [
    "Controllability", "IllConditionedWarning", "LinearSystem", "MAX_CONDITION", "WARN_CONDITION", "assemble", "burn_influence",
    "controllability", "influence", "length_scale", "nondimensional_B", "physical_condition", "position_maps", "state_maps",
    "rate_power",
    "require_controllable", "row_scaling", "condition_from_singular_values", "singular_cut",
]
