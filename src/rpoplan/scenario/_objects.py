"""Scenario objects: the target, burns, constraints and the scenario itself.

Immutable and fully validated when built (by :mod:`rpoplan.scenario._parse`
from a TOML document, or by :meth:`Scenario.from_dict`): every later stage —
assembly, methods, verification — trusts them.  Burns and constraints compare
and hash by value (a constraint's row by its bytes), so they can key caches;
a scenario compares by identity.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from .._errors import ScenarioError, suggest
from .._units import BODIES, MU_EARTH
from ..dynamics import DYNAMICS, CWModel, RelativeModel, check_eccentricity

__all__ = [
    "Target",
    "Burn",
    "Constraint",
    "Scenario",
    "AXES",
    "STATE_KEYS",
    "ACCEL_KEYS",
    "ANGLE_KEYS",
    "CONSTRAINT_KEYS",
    "time_label",
    "constraint_unit",
    "elevation_row",
    "elevation_of",
    "wrap_angle",
    "horizon_end",
]

AXES = ("x", "y", "z")
STATE_KEYS = ("x", "y", "z", "xdot", "ydot", "zdot")
ACCEL_KEYS = ("xddot", "yddot", "zddot")
ANGLE_KEYS = ("elevation", "elevation_deg")
CONSTRAINT_KEYS = STATE_KEYS + ACCEL_KEYS + ANGLE_KEYS

# --------------------------------------------------------------------------- objects


def _unfreeze(v):
    return dict(v) if isinstance(v, MappingProxyType) else v


def _rebuild(cls, state: dict):
    """Unpickle a scenario object: its read-only mappings were pickled as dicts."""
    return cls(**{k: MappingProxyType(v) if k in _FROZEN_MAPPINGS else v for k, v in state.items()})


_FROZEN_MAPPINGS = ("bounds", "extensions")


class _Picklable:
    """Pickle support: ``MappingProxyType`` (read-only dict) fields go as dicts."""

    def __reduce__(self):
        state = {f.name: _unfreeze(getattr(self, f.name)) for f in dataclasses.fields(self)}
        return (_rebuild, (type(self), state))

@dataclass(frozen=True)
class Target:
    """The target's orbit and the relative-dynamics model it gives.

    Attributes
    ----------
    omega : float
        Mean motion n = √(μ/a³), rad/s (ω of a circular orbit).
    radius_m : float
        Semi-major axis a, m: the radius of a circular orbit.
    body : str
        Central body (its μ and radius are in :mod:`rpoplan._units`).
    eccentricity : float
        e ∈ [0, 1) (default 0, a circular orbit).
    mu : float or None
        Gravitational parameter, m³/s² (None: the body's, :data:`rpoplan._units.BODIES`).
    true_anomaly : float
        The target's true anomaly at ``epoch``, rad (its argument of latitude for a circular orbit).
    epoch : float
        Epoch of ``true_anomaly``, s (a scenario's ``[initial] time``).
    dynamics : {"cw", "yamanaka-ankersen", "schweighart-sedwick", "koenig-j2"}
        The relative-motion model: Clohessy–Wiltshire (circular targets only), Yamanaka–Ankersen (any
        e < 1; at e = 0 it reproduces CW), Schweighart–Sedwick (J2, circular targets) or Koenig–Guffanti–D'Amico
        (J2, any e < 1, inclined orbits); the J2 models need the inclination.
    inclination : float or None
        Inclination to the body's equator, rad (None: not given; the J2 model and a perturbed truth need it).
    raan, argument_of_perigee : float
        Right ascension of the ascending node and argument of perigee, rad (default 0).
    """

    omega: float
    radius_m: float
    body: str = "earth"
    eccentricity: float = 0.0
    mu: float | None = None
    true_anomaly: float = 0.0
    epoch: float = 0.0
    dynamics: str = "cw"
    inclination: float | None = None
    raan: float = 0.0
    argument_of_perigee: float = 0.0

    def __post_init__(self):
        if self.mu is None:
            object.__setattr__(self, "mu", BODIES[self.body][0] if self.body in BODIES else MU_EARTH)
        e = check_eccentricity(self.eccentricity)
        object.__setattr__(self, "eccentricity", e)
        if self.dynamics not in DYNAMICS:
            raise ScenarioError(
                f"unknown dynamics {self.dynamics!r}{suggest(str(self.dynamics), DYNAMICS)}; use one of"
                f" {', '.join(repr(d) for d in DYNAMICS)}", field="target.dynamics")
        if self.dynamics == "cw" and e > 0.0:
            raise ScenarioError(
                f"dynamics = \"cw\" needs a circular target, but eccentricity = {e!r}: Clohessy–Wiltshire would be a"
                " silent approximation; use dynamics = \"yamanaka-ankersen\" (the default for e > 0) or"
                " eccentricity = 0", field="target.dynamics")
        if self.dynamics == "schweighart-sedwick":
            if e > 0.0:
                raise ScenarioError(
                    f"dynamics = \"schweighart-sedwick\" is a model for circular targets, but eccentricity = {e!r};"
                    " use dynamics = \"yamanaka-ankersen\" or eccentricity = 0", field="target.dynamics")
            if self.inclination is None:
                raise ScenarioError(
                    "dynamics = \"schweighart-sedwick\" (J2) needs the target's inclination; give [target]"
                    " i_deg (e.g. 51.6)", field="target.i_deg")
        if self.dynamics == "koenig-j2" and self.inclination is None:
            raise ScenarioError(
                "dynamics = \"koenig-j2\" needs the target's inclination; give [target] i_deg (e.g. 51.6)",
                field="target.i_deg")

    @property
    def model(self) -> RelativeModel:
        """The linear relative-motion model of this target, derived from its fields (built once):
        Clohessy–Wiltshire for a circular orbit, Yamanaka–Ankersen when asked for or when e > 0."""
        m = self.__dict__.get("_model")
        if m is None:
            if self.dynamics == "cw":
                m = CWModel(self.omega, self.radius_m, t_ref=self.epoch - self.true_anomaly / self.omega)
            elif self.dynamics == "koenig-j2":
                from ..dynamics import KoenigModel  # the eccentric and J2 models load when a target asks for one

                m = KoenigModel(self.radius_m, self.eccentricity, self.inclination, self.mu, t_ref=self.epoch,
                                theta_ref=self.true_anomaly, raan=self.raan,
                                argument_of_perigee=self.argument_of_perigee, osculating=True)
            elif self.dynamics == "schweighart-sedwick":
                from ..dynamics import SSModel

                m = SSModel(self.omega, self.radius_m, self.inclination, t_ref=self.epoch,
                            theta_ref=self.true_anomaly, argument_of_perigee=self.argument_of_perigee,
                            osculating=True)
            else:
                from ..dynamics import YAModel

                m = YAModel(self.radius_m, self.eccentricity, self.mu, t_ref=self.epoch, theta_ref=self.true_anomaly)
            object.__setattr__(self, "_model", m)
        return m

    @property
    def period(self) -> float:
        """Orbital period 2π/n, s."""
        return 2.0 * math.pi / self.omega

    @property
    def semi_major_axis(self) -> float:
        """a, m."""
        return self.radius_m

    @property
    def perigee_radius(self) -> float:
        """a(1 − e), m."""
        return self.radius_m * (1.0 - self.eccentricity)


@dataclass(frozen=True)
class Burn(_Picklable):
    """An impulsive burn with selected Δv components.

    Attributes
    ----------
    name : str
    time : float
        Absolute epoch, s.
    components : tuple of int
        Selected axes, 0 = x, 1 = y, 2 = z (sorted, unique, non-empty).
    max_dv : float or None
        Upper bound on ‖Δv‖₂ (length unit / s), used by the convex methods.
    bounds : mapping axis → (lo, hi)
        Component bounds (length unit / s), used by the convex methods.
    """

    name: str
    time: float
    components: tuple[int, ...]
    max_dv: float | None = None
    bounds: Mapping[int, tuple[float, float]] = field(default_factory=lambda: MappingProxyType({}))

    def labels(self) -> list[str]:
        """Column labels ``NAME.axis`` of the selected components.

        Returns
        -------
        labels : list of str
            ``NAME.x``, ``NAME.y`` or ``NAME.z`` for each selected LVLH component, in the order of ``components``.
        """
        return [f"{self.name}.{AXES[c]}" for c in self.components]

    def __hash__(self) -> int:  # by value: bounds is a read-only mapping
        return hash((self.name, self.time, self.components, self.max_dv, tuple(sorted(self.bounds.items()))))


@dataclass(frozen=True)
class Constraint:
    """One scalar linear constraint ``c · s(t+) = value`` on the post-event state.

    Attributes
    ----------
    label : str
        ``key@event`` (e.g. ``z@NSR``) or ``key@t=<s>``.
    key : str
        One of :data:`CONSTRAINT_KEYS`.
    time : float
        Absolute epoch, s; at a burn's time the post-burn state is meant.
    target : float
        The value the user asked for (length unit, length unit/s, /s², rad or deg).
    row : ndarray, shape (6,)
        Linear functional on the state.  Position/velocity: a unit vector;
        acceleration: a row of PVA (Dannemiller eq. 10); elevation: see
        :func:`elevation_row`.
    value : float
        Right-hand side of ``row · s = value`` (0 for elevation).
    event : str or None
        Event name when given by ``at``.
    """

    label: str
    key: str
    time: float
    target: float
    row: np.ndarray
    value: float
    event: str | None = None

    def __post_init__(self):
        # Read-only: plans and primer checks cache per constraints tuple, so a row
        # must not change under them (a writable row is copied once here).
        r = self.row
        if not (isinstance(r, np.ndarray) and r.dtype == np.float64 and r.shape == (6,) and not r.flags.writeable):
            r = np.array(r, dtype=float).reshape(6)
            r.setflags(write=False)
            object.__setattr__(self, "row", r)

    def _key(self) -> tuple:
        return (self.label, self.key, self.time, self.target, self.row.tobytes(), self.value, self.event)

    def __eq__(self, other) -> bool:  # by value, the row by its bytes (the dataclass default compares arrays)
        return isinstance(other, Constraint) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def achieved(self, state: np.ndarray) -> float:
        """The constrained quantity evaluated on a post-event state (target's units).

        Parameters
        ----------
        state : ndarray, shape (6,)
            The LVLH state just after the constraint's event (length unit, length unit/s).

        Returns
        -------
        value : float
            The quantity in the units of ``target`` (length unit, length unit/s, rad or deg); an elevation on the
            branch nearest ``target`` (the linear row fixes it modulo π).
        """
        if self.key in ANGLE_KEYS:
            theta = elevation_of(state)
            # The linear form fixes θ only modulo π: report the branch nearest the target.
            t = math.radians(self.target) if self.key == "elevation_deg" else self.target
            theta = t + ((theta - t + math.pi / 2) % math.pi - math.pi / 2)
            return math.degrees(theta) if self.key == "elevation_deg" else theta
        return float(self.row @ state)


def constraint_unit(key: str, length_unit: str) -> str:
    """Unit of a constraint quantity: the length unit (``ft``), ``ft/s``, ``ft/s^2``, ``rad`` or ``deg``.

    Parameters
    ----------
    key : str
        A constraint key (:data:`CONSTRAINT_KEYS`).
    length_unit : str
        The scenario's length unit.

    Returns
    -------
    unit : str
        ``length_unit`` for x, y, z; ``length_unit + "/s"`` for velocities,
        ``+ "/s^2"`` for accelerations; ``deg`` for ``elevation_deg``, ``rad``
        for any other key.
    """
    if key in STATE_KEYS[:3]:
        return length_unit
    if key in STATE_KEYS[3:]:
        return f"{length_unit}/s"
    if key in ACCEL_KEYS:
        return f"{length_unit}/s^2"
    return "deg" if key == "elevation_deg" else "rad"


def time_label(t: float) -> str:
    """The shortest text that reads back as ``t`` (``1000``, ``123456.7``), for labels such as ``x@t=…``.

    Distinct epochs always get distinct labels (``:g`` would print 123456.7 and
    123456.9 both as 123457).

    Parameters
    ----------
    t : float
        Epoch, s.

    Returns
    -------
    label : str
        ``str(int(t))`` for a whole number below 1e16 in magnitude, else ``repr(float(t))``.
    """
    t = float(t)
    return str(int(t)) if t.is_integer() and abs(t) < 1e16 else repr(t)


def elevation_row(theta: float) -> np.ndarray:
    """Linear functional for an elevation-angle constraint (Dannemiller eq. 12–15).

    The paper's tan θ = −z/x gives the row ``z + tan θ · x = 0`` (eq. 15),
    which is undefined at θ = ±90°.  Multiplying by cos θ gives the equivalent
    ``sin θ · x + cos θ · z = 0``, valid for every θ; it is divided by
    max(|sin θ|, |cos θ|) so that for |θ| ≤ 45° the row is exactly the paper's
    (and its printed A and B are reproduced), and the row never degenerates.

    Parameters
    ----------
    theta : float
        Elevation angle, rad.

    Returns
    -------
    row : ndarray, shape (6,)
        ``(sin θ, 0, cos θ, 0, 0, 0) / max(|sin θ|, |cos θ|)`` on ``[x, y, z, ẋ, ẏ, ż]``,
        dimensionless (the constraint is ``row · s = 0``, in the state's length unit).
    """
    s, c = math.sin(theta), math.cos(theta)
    row = np.zeros(6)
    row[0], row[2] = s, c
    return row / max(abs(s), abs(c))


def wrap_angle(key: str, d: float) -> float:
    """A residual ``d`` of constraint quantity ``key``: elevation angles wrapped into a half-turn about 0
    (the linear form fixes θ only modulo π), anything else unchanged.

    Parameters
    ----------
    key : str
        One of :data:`CONSTRAINT_KEYS`.
    d : float
        Residual (achieved − target) in the unit of ``key``.

    Returns
    -------
    residual : float
        ``d`` wrapped into [−90, 90) deg for ``elevation_deg``, into [−π/2, π/2)
        rad for ``elevation``; ``d`` itself for every other key.
    """
    if key == "elevation_deg":
        return (d + 90.0) % 180.0 - 90.0
    if key == "elevation":
        return (d + math.pi / 2) % math.pi - math.pi / 2
    return d


def elevation_of(state) -> float:
    """Elevation angle θ of a relative state, tan θ = −z/x (Dannemiller eq. 12).

    Parameters
    ----------
    state : array_like, shape (≥ 3,)
        ``[x, y, z, …]``; only x and z are read.

    Returns
    -------
    theta : float
        ``atan(−z/x)`` in (−π/2, π/2), rad, for x ≠ 0; for x = 0, π/2 with the
        sign of −z (so −π/2 is reached when z > 0), and 0 at x = z = 0.  The
        branch is fixed only modulo π (:meth:`Constraint.achieved` picks the one
        nearest the target).
    """
    x, z = float(state[0]), float(state[2])
    if x == 0.0:
        return math.copysign(math.pi / 2, -z) if z != 0.0 else 0.0
    return math.atan(-z / x)


@dataclass(frozen=True, eq=False)
class Scenario(_Picklable):
    """A validated rendezvous scenario.

    Build it with :func:`load_scenario` or :meth:`from_dict`.

    Attributes
    ----------
    name : str
    length_unit : str
        One of ``m``, ``km``, ``ft``, ``nmi``; speeds are this unit per second.
    target : Target
    t0 : float
        Epoch of the initial state, s.
    s0 : ndarray, shape (6,)
        Initial (pre-burn) relative state ``s(t0−)``.
    burns : tuple of Burn
        In strictly increasing time order, all at or after ``t0``.
    constraints : tuple of Constraint
    extensions : mapping
        Parsed extension tables (``glideslope``, ``grid``, …).
    source : str or None
        File the scenario was read from.
    description : str
        Free text from the file (empty when not given).
    epoch : datetime.datetime or None
        UTC epoch of t = 0 (the TOML's ``epoch``); event times are seconds from it.
    orbits : rpoplan.orbits.Orbits or None
        The absolute orbits the target (and the chaser's s0) came from, at t0: GCRF states, the target's
        elements, the truth model's axes in GCRF (None for a relative scenario).
    """

    name: str
    length_unit: str
    target: Target
    t0: float
    s0: np.ndarray
    burns: tuple[Burn, ...]
    constraints: tuple[Constraint, ...]
    extensions: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    source: str | None = None
    description: str = ""
    epoch: Any = None
    orbits: Any = None

    @property
    def omega(self) -> float:
        """Target mean motion n, rad/s: the rate scale of conditioning and sampling (ω for a circular target)."""
        return self.target.omega

    @property
    def mean_motion(self) -> float:
        """Target mean motion ω, rad/s (the TOML's ``[target] mean_motion``; same as :attr:`omega`)."""
        return self.target.omega

    @property
    def period(self) -> float:
        """Target orbital period 2π/ω, s (the TOML's ``[target] period``)."""
        return self.target.period

    @property
    def initial_state(self) -> np.ndarray:
        """Initial relative state ``[x, y, z, ẋ, ẏ, ż]`` before any burn (the TOML's ``[initial] state``; :attr:`s0`)."""
        return self.s0

    @property
    def initial_time(self) -> float:
        """Epoch of the initial state, s (the TOML's ``[initial] time``; :attr:`t0`)."""
        return self.t0

    def __repr__(self) -> str:
        return (f"<Scenario {self.name!r}: {len(self.burns)} burns, {len(self.constraints)} constraints,"
                f" {self.length_unit}, ω = {self.omega:.6g} rad/s, t0 = {self.t0:g} s>")

    @property
    def model(self) -> RelativeModel:
        """The relative-dynamics model every layer above uses (:mod:`rpoplan.dynamics._model`)."""
        return self.target.model

    @property
    def n_components(self) -> int:
        """Number of selected burn components (columns of B)."""
        return sum(len(b.components) for b in self.burns)

    @property
    def events(self) -> dict[str, float]:
        """Event name → absolute time, s."""
        return {b.name: b.time for b in self.burns}

    def burn(self, name: str) -> Burn:
        """The burn called ``name``.

        Parameters
        ----------
        name : str
            A burn's name.

        Returns
        -------
        burn : Burn
            The burn of ``burns`` with that name.

        Raises
        ------
        KeyError
            No burn has that name (the message suggests near names).
        """
        for b in self.burns:
            if b.name == name:
                return b
        raise KeyError(f"no burn named {name!r}{suggest(name, [b.name for b in self.burns])}")

    def with_initial_state(self, s0) -> "Scenario":
        """A copy of this scenario with another initial state (same units).

        Parameters
        ----------
        s0 : array_like, shape (6,)
            The new LVLH initial state, in this scenario's length unit and length unit/s.

        Returns
        -------
        scenario : Scenario
            This scenario with ``s0`` replaced (read-only) and the chaser's inertial state dropped from ``orbits``
            (the target's orbit is kept).
        """
        s = np.array(s0, dtype=float).reshape(6)
        if not np.isfinite(s).all():
            raise ScenarioError("initial state must be finite", field="initial.state")
        s.setflags(write=False)
        # The chaser's inertial state no longer matches a new s0: drop it (the target's orbit stays).
        orbits = None if self.orbits is None else dataclasses.replace(self.orbits, chaser=None)
        # dataclasses.replace re-reads the fields on every call (a sweep re-solves thousands of times); the copy takes
        # the fields only, so nothing derived from the old s0 could come along.
        new = object.__new__(Scenario)
        new.__dict__.update({k: self.__dict__[k] for k in _SCENARIO_FIELDS}, s0=s, orbits=orbits)
        return new

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: str | None = None) -> "Scenario":
        """Build a scenario from a parsed TOML document (see README, "Scenario files").

        Parameters
        ----------
        data : Mapping
            The parsed document (tables as nested mappings).
        source : str, optional
            The file it came from, named in errors.

        Returns
        -------
        scenario : Scenario
            The validated scenario.
        """
        from ._parse import build  # the format lives with its parser

        try:
            return build(data, source)
        except ScenarioError as exc:
            if source and not exc.source:
                raise exc.with_source(source) from None
            raise


_SCENARIO_FIELDS = tuple(f.name for f in dataclasses.fields(Scenario))


def horizon_end(scenario) -> float:
    """The end of a scenario's horizon: its last burn or constraint epoch, where a plan's trajectory and checks end.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    float
        The epoch, s (at least t0).
    """
    return float(max([scenario.t0] + [b.time for b in scenario.burns] + [c.time for c in scenario.constraints]))
