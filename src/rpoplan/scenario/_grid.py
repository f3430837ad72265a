"""The ``[grid]`` scenario table: 3-axis burns allowed at N evenly spaced times.

::

    [grid]
    start = "NC"              # event name or seconds
    end = "TPF"
    count = 100
    components = ["x", "y", "z"]   # default
    include_endpoints = true       # default
    name = "G"                     # burn-name prefix, default "G"
    max_dv = 20.0                  # optional cap on each grid burn's ‖Δv‖₂

Parsed while a scenario is built, so a bad table is reported with its field
before any solve; the grid burns become burns of the convex methods
(:func:`rpoplan.convex.expand_grid`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from .._errors import ScenarioError
from .._validate import whole
from ._validate import components, epoch, event_time, keys, type_name
from ._validate import max_dv as check_max_dv

__all__ = ["GridSpec", "parse_grid", "MAX_GRID_COUNT"]

_GRID_KEYS = ("start", "end", "count", "components", "include_endpoints", "name", "max_dv")

#: Largest number of burn times in a [grid] (memory: N = 5000 takes ~350 MB, docs/convex.md).
MAX_GRID_COUNT = 20_000


@dataclass(frozen=True)
class GridSpec:
    """Burns allowed at ``count`` evenly spaced times in ``[start, end]``.

    Attributes
    ----------
    start, end : float
        Absolute epochs, s (``start < end``).
    count : int
        Number of grid times.
    components : tuple of int
        Axes of every grid burn (default all three).
    include_endpoints : bool
        True: ``linspace(start, end, count)``; False: the ``count`` interior
        points of ``linspace(start, end, count + 2)``.
    name : str
        Grid burns are named ``{name}{index}`` (zero-padded), the TOML key ``name``.
    max_dv : float or None
        Cap on each grid burn's ‖Δv‖₂.
    """

    start: float
    end: float
    count: int
    components: tuple[int, ...] = (0, 1, 2)
    include_endpoints: bool = True
    name: str = "G"
    max_dv: float | None = None

    @property
    def times(self) -> np.ndarray:
        """The grid epochs, s, shape (count,)."""
        if self.include_endpoints:
            return np.linspace(self.start, self.end, self.count)
        return np.linspace(self.start, self.end, self.count + 2)[1:-1]

    def names(self) -> list[str]:
        """Burn names of the grid times, in time order.

        Returns
        -------
        names : list of str
            ``NAME`` followed by the index zero-padded to a common width (``g00`` … ``g19``), ``count`` of them.
        """
        w = len(str(self.count - 1))
        return [f"{self.name}{i:0{w}d}" for i in range(self.count)]


def parse_grid(raw: Any, *, t0: float, events: Mapping[str, float], omega: float | None = None,
               field: str = "grid") -> GridSpec:
    """Validate a ``[grid]`` table (see the module docstring).

    Parameters
    ----------
    raw : mapping
        The parsed ``[grid]`` table.
    t0 : float
        The scenario's initial epoch, s (the grid may not start before it).
    events : mapping of str to float
        Burn name → epoch, s, for ``start``/``end`` given as event names.
    omega : float, optional
        Mean motion, rad/s: with it, every epoch is checked against
        :data:`~rpoplan.scenario._validate.MAX_PHASE` (see :func:`~rpoplan.scenario._validate.epoch`).
    field : str
        Prefix of the field names in the messages.

    Returns
    -------
    grid : GridSpec
        Absolute epochs in s, ``count`` ≤ :data:`MAX_GRID_COUNT`, ``max_dv`` in
        the scenario's length unit per second (or None).

    Raises
    ------
    ScenarioError
        Unknown or missing keys, a start before t0 or an end not after the
        start, a bad count, components, name or cap.
    """
    d = keys(raw, _GRID_KEYS, field, required=("start", "end", "count"))
    start = event_time(d["start"], f"{field}.start", events)
    end = event_time(d["end"], f"{field}.end", events)
    if omega is not None:
        for k, tk in (("start", start), ("end", end)):
            epoch(tk, f"{field}.{k}", omega=omega, t0=t0, what=f"grid {k}")
    if start < t0:
        raise ScenarioError(f"grid start {start} s is before the initial time {t0} s", field=f"{field}.start")
    if not end > start:
        raise ScenarioError(f"grid end {end} s must be after its start {start} s", field=f"{field}.end")
    incl = d.get("include_endpoints", True)
    if not isinstance(incl, bool):
        raise ScenarioError(f"expected true or false, got {incl!r}", field=f"{field}.include_endpoints")
    lo = 2 if incl else 1
    n = whole(d["count"])
    if n is None or n < lo:
        raise ScenarioError(
            f"expected an integer ≥ {lo}, got {d['count']!r} ({type_name(d['count'])})"
            + ("; with include_endpoints = true the grid needs both ends" if incl else ""),
            field=f"{field}.count",
        )
    if n > MAX_GRID_COUNT:
        raise ScenarioError(
            f"a grid of {n} burn times is more than the {MAX_GRID_COUNT} rpoplan solves (the least-fuel problem"
            f" grows as 3 × count variables; at {MAX_GRID_COUNT} it takes ~1 GB); give a smaller count",
            field=f"{field}.count")
    comps = components(d.get("components", ["x", "y", "z"]), f"{field}.components")
    prefix = d.get("name", "G")
    if not isinstance(prefix, str) or not prefix.strip() or "@" in prefix or "=" in prefix:
        raise ScenarioError(f"expected a burn-name prefix without '@' or '=', got {prefix!r}", field=f"{field}.name")
    max_dv = None
    if "max_dv" in d:
        max_dv = check_max_dv(d["max_dv"], f"{field}.max_dv")
    return GridSpec(
        start=start, end=end, count=n, components=comps, include_endpoints=incl, name=prefix, max_dv=max_dv
    )
