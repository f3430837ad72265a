"""The ``[truth]`` scenario table: which perturbations the verification's truth model includes.

::

    [truth]
    j2 = true                            # zonal harmonics (EGM96), each default false
    j3 = false
    j4 = false
    drag = true                          # exponential atmosphere (Vallado 2013, Table 8-4)
    target_ballistic_coefficient = 100.0 # m/(C_D A), kg/m² whatever the length unit; needed with drag
    chaser_ballistic_coefficient = 50.0

Any term needs the target's orientation (``[target] i_deg``, checked when the truth model
is built).  ``rpoplan verify --truth`` overrides the terms.  See docs/perturbations.md.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .._errors import ScenarioError
from ..dynamics._gravity import TRUTH_TERMS
from ._validate import keys, number

__all__ = ["TruthSettings", "parse_truth"]

_BALLISTIC = ("target_ballistic_coefficient", "chaser_ballistic_coefficient")


@dataclass(frozen=True)
class TruthSettings:
    """A scenario's ``[truth]`` table.

    Attributes
    ----------
    terms : tuple of str
        The perturbations switched on, a sorted subset of ``("drag", "j2", "j3", "j4")``.
    target_ballistic, chaser_ballistic : float or None
        Ballistic coefficients m/(C_D A), kg/m².
    """

    terms: tuple = ()
    target_ballistic: float | None = None
    chaser_ballistic: float | None = None


def parse_truth(raw: Any, *, field: str = "truth") -> TruthSettings:
    """Validate a ``[truth]`` table (module docstring).

    Raises
    ------
    ScenarioError
        Unknown keys, a switch that is not true/false, drag without both ballistic coefficients, or a
        coefficient that is not a finite number > 0.
    """
    d = keys(raw, TRUTH_TERMS + _BALLISTIC, field)
    terms = []
    for t in TRUTH_TERMS:
        v = d.get(t, False)
        if not isinstance(v, bool):
            raise ScenarioError(f"expected true or false, got {v!r}", field=f"{field}.{t}")
        if v:
            terms.append(t)
    b = {}
    for k in _BALLISTIC:
        if k in d:
            v = number(d[k], f"{field}.{k}")
            if not v > 0:
                raise ScenarioError(f"{k} must be a finite number > 0 kg/m² (m/(C_D A)), got {v!r}",
                                    field=f"{field}.{k}")
            b[k] = v
        elif "drag" in terms:
            raise ScenarioError(f"drag = true needs {k} (m/(C_D A) in kg/m², e.g. 100)", field=f"{field}.{k}")
    return TruthSettings(terms=tuple(sorted(terms)), target_ballistic=b.get(_BALLISTIC[0]),
                         chaser_ballistic=b.get(_BALLISTIC[1]))
