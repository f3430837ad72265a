"""The ``[glideslope]`` scenario table and the problem it describes.

::

    [glideslope]
    theta_deg = 0.0          # or theta (rad); exactly one. In [-180, 180] deg
    r0 = 300.0               # initial range, length_unit
    rdot0 = 0.0              # initial range rate, length_unit/s (optimal law)
    rf = 0.0                 # final range, length_unit
    rdotf = -0.1             # final range rate, length_unit/s (≤ 0)
    duration = 3000.0        # s, optional: the optimal law's transfer time (default: RPOP's)
    offset = [0.0, 0.0]      # docking-port offset (x, z) of eq. (4), length_unit, optional
    guidance_interval = 1.0  # s, optional
    qp_steps = 1000          # N of the discretised QP, optional

Lengths are converted to metres at load time; :class:`GlideslopeProblem`
holds SI values and remembers the scenario's unit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .._errors import ScenarioError
from .._validate import finite_positive, number as _num, positive, real, whole
from ._validate import check_keys, table
from .._units import LENGTH_UNITS, from_metres, to_metres

__all__ = ["GlideslopeProblem", "parse_glideslope", "GLIDESLOPE_KEYS", "MAX_GUIDANCE_CALLS", "MAX_SIMULATED_CALLS",
           "guidance_calls"]

#: Most guidance calls the CW impulsive RPOP budget flies: each is a closed-form step, and the limit
#: keeps a budget's run time bounded.
MAX_GUIDANCE_CALLS = 1_000_000
#: Most guidance calls a closed-loop two-body simulation makes: each is one ODE solve, far dearer than
#: a CW step, hence the lower limit.
MAX_SIMULATED_CALLS = 200_000


def guidance_calls(duration: float, interval: float, limit: int, what: str) -> int:
    """ceil(duration/interval), or a ScenarioError naming the count and the limit."""
    n = math.ceil(duration / interval - 1e-9) if math.isfinite(duration / interval) else math.inf
    if not n <= limit:
        raise ScenarioError(
            f"{what} would take {n if n != math.inf else 'infinitely many'} guidance calls ({duration:.6g} s every {interval:g} s), more than the "
            f"limit of {limit}; give guidance_interval ≥ {duration / limit:.3g} s",
            field="glideslope.guidance_interval",
        )
    return int(n)

#: |sin θ| below which an approach is the V-bar or minus V-bar (b = 0, m = 0, no c₃): every
#: glideslope module tests this one threshold.  sin π is 1.2e-16 in floating point; at
#: |sin θ| = 1e-12 treating the line as V-bar changes A by 3e-24 ω² (far below rounding).
VBAR_SIN = 1e-12


def is_vbar(theta: float) -> bool:
    """True when θ is the V-bar or minus V-bar (|sin θ| < :data:`VBAR_SIN`)."""
    return abs(math.sin(theta)) < VBAR_SIN


def line_trig(theta: float) -> tuple[float, float]:
    """(sin θ, cos θ) with sin θ snapped to 0 and cos θ to ±1 on the V-bar (:func:`is_vbar`)."""
    s, c = math.sin(theta), math.cos(theta)
    if abs(s) < VBAR_SIN:
        return 0.0, math.copysign(1.0, c)
    return s, c


def check_theta(theta, field: str = "theta") -> float:
    """Return θ (rad) as float, or raise if it is not finite or outside [−π, π]."""
    th = real(theta)
    if th is None:
        raise ScenarioError(f"approach angle must be a number in rad, got {theta!r}", field=field)
    if not math.isfinite(th) or abs(th) > math.pi:
        raise ScenarioError(
            f"approach angle must be in [−π, π] rad ([−180, 180] deg), got {th!r} rad; "
            "wrap it into that range (e.g. 270° is −90°, the minus R-bar)",
            field=field,
        )
    return th


GLIDESLOPE_KEYS = (
    "theta_deg",
    "theta",
    "r0",
    "rdot0",
    "rf",
    "rdotf",
    "duration",
    "offset",
    "guidance_interval",
    "qp_steps",
)
_REQUIRED = ("r0", "rf", "rdotf")


@dataclass(frozen=True)
class GlideslopeProblem:
    """A fixed-direction approach from (r₀, ṙ₀) to (r_f, ṙ_f), SI units.

    Attributes
    ----------
    theta : float
        Approach angle, rad, [−π, π] (0 V-bar, π/2 R-bar).
    omega : float
        Mean motion of the target orbit, rad/s.
    r0, rdot0, rf, rdotf : float
        Boundary ranges (m) and range rates (m/s), docking port to docking port.
        ``rdot0`` is used by the optimal law; RPOP starts with the impulse onto
        its own nominal.
    duration : float or None
        Transfer time of the optimal law, s; ``None`` → the RPOP transfer time.
    offset : (float, float)
        Docking-port offset (x, z), m (eq. 4).
    guidance_interval : float
        Guidance call period, s (RPOP burns once per call).
    qp_steps : int
        Steps N of the discretised QP.
    length_unit : str
        Unit of the scenario file, for reporting.
    name : str
    model : RelativeModel or None
        The target's relative-dynamics model (None: Clohessy–Wiltshire of ``omega``).  On an
        eccentric target the closed-form laws do not apply (they are CW results); the discretised
        QP runs with this model (:func:`rpoplan.glideslope.solve_qp_model`).
    t0 : float
        Epoch of the approach's start, s (the scenario's ``[initial] time``).
    """

    theta: float
    omega: float
    r0: float
    rdot0: float
    rf: float
    rdotf: float
    duration: float | None = None
    offset: tuple[float, float] = (0.0, 0.0)
    guidance_interval: float = 1.0
    qp_steps: int = 1000
    length_unit: str = "m"
    name: str = ""
    model: Any = None
    t0: float = 0.0

    def __post_init__(self):
        _validate(self, "glideslope")

    @property
    def eccentricity(self) -> float:
        """The target orbit's eccentricity (0 without a model)."""
        return 0.0 if self.model is None else float(self.model.eccentricity)

    def require_circular(self, what: str) -> None:
        """Raise a ScenarioError when the target is eccentric: ``what`` is a Clohessy–Wiltshire result.

        Parameters
        ----------
        what : str
            The result asked for, named in the message.

        Raises
        ------
        ScenarioError
            The target's eccentricity is > 0 (``field="target.eccentricity"``).
        """
        if self.eccentricity > 0.0:
            raise ScenarioError(
                f"{what} is a Clohessy–Wiltshire result (Zanetti & Clark), valid for a circular target only; this"
                f" target's eccentricity is {self.eccentricity:g}: the discretised QP with the target's"
                " Yamanaka–Ankersen dynamics is the answer there (rpoplan glideslope, or"
                " rpoplan.glideslope.solve_qp_model)", field="target.eccentricity")


def _validate(p: GlideslopeProblem, field: str) -> None:
    u = p.length_unit if p.length_unit in LENGTH_UNITS else "m"
    show = lambda v: f"{from_metres(v, u):g} {u}"  # noqa: E731  (values as the user wrote them)
    check_theta(p.theta, field=f"{field}.theta")
    if finite_positive(p.omega) is None:
        raise ScenarioError(f"mean motion must be finite and > 0 rad/s, got {p.omega!r}", field="target")
    for k in ("r0", "rdot0", "rf", "rdotf"):
        _num(getattr(p, k), f"{field}.{k}")
    if p.r0 <= 0:
        raise ScenarioError(f"initial range must be > 0, got {show(p.r0)}", field=f"{field}.r0")
    if p.rf < 0:
        raise ScenarioError(f"final range must be ≥ 0, got {show(p.rf)}", field=f"{field}.rf")
    if p.rf >= p.r0:
        raise ScenarioError(
            f"final range rf = {show(p.rf)} is not below the initial range r0 = {show(p.r0)}: the "
            "glideslope law only closes; give rf < r0",
            field=f"{field}.rf",
        )
    if p.rdotf > 0:
        raise ScenarioError(
            f"final range rate must be closing or zero (≤ 0), got {show(p.rdotf)}/s", field=f"{field}.rdotf"
        )
    if is_vbar(p.theta) and p.rdotf == 0:
        raise ScenarioError(
            "a V-bar approach (theta = 0 or ±180°) flies at constant range rate (eq. 24) and needs a "
            "closing final rate; give rdotf < 0 (e.g. -0.1 ft/s for the Shuttle)",
            field=f"{field}.rdotf",
        )
    if p.duration is not None:
        d = _num(p.duration, f"{field}.duration")
        if d <= 0:
            raise ScenarioError(f"duration must be > 0 s, got {d!r}; omit it to use the RPOP transfer time", field=f"{field}.duration")
    if len(p.offset) != 2:
        raise ScenarioError(f"offset must be [x, z], got {p.offset!r}", field=f"{field}.offset")
    for v in p.offset:
        _num(v, f"{field}.offset")
    positive(p.guidance_interval, f"{field}.guidance_interval", "s")
    n = whole(p.qp_steps)
    if n is None or n < 2:
        raise ScenarioError(f"qp_steps must be an integer ≥ 2, got {p.qp_steps!r}", field=f"{field}.qp_steps")
    if p.length_unit not in LENGTH_UNITS:
        raise ScenarioError(f"unknown length unit {p.length_unit!r}", field="length_unit")
    _check_reach(p, field, show)


def _check_reach(p: GlideslopeProblem, field: str, show) -> None:
    """The approach stays where the CW model holds (the plan checks' limits, at the boundaries).

    Radial extent r·|sin θ| + |z_off| ≤ ``LINEAR_LIMIT``·R, downrange r·|cos θ| + |x_off| ≤
    ``DOWNRANGE_LIMIT``·πR, and every given speed (ṙ₀, ṙ_f and the mean closing rate
    (r₀ − r_f)/duration) ≤ ``LINEAR_LIMIT``·ωR, with R = (μ/ω²)^⅓: beyond them the laws'
    Δv would be that of a model that no longer describes the approach (a unit slip).
    """
    from ..dynamics import DOWNRANGE_LIMIT, LINEAR_LIMIT
    from .._units import radius_from_mean_motion

    R = radius_from_mean_motion(p.omega)
    V = p.omega * R
    s, c = abs(math.sin(p.theta)), abs(math.cos(p.theta))
    x_off, z_off = (abs(v) for v in p.offset)
    unit_hint = f"; check the length unit ({p.length_unit}) and the values"
    for k in ("r0", "rf"):
        r = getattr(p, k)
        if not r * s + z_off <= LINEAR_LIMIT * R:
            raise ScenarioError(
                f"{k} = {show(r)} puts the approach {from_metres(r * s + z_off, 'km'):.4g} km off the V-bar"
                f" radially, more than {LINEAR_LIMIT:g} of the orbit radius R = {R / 1e3:.6g} km, where the linear"
                f" (CW) model no longer holds{unit_hint}", field=f"{field}.{k}")
        if not r * c + x_off <= DOWNRANGE_LIMIT * math.pi * R:
            raise ScenarioError(
                f"{k} = {show(r)} puts the approach {from_metres(r * c + x_off, 'km'):.4g} km downrange, more than"
                f" {DOWNRANGE_LIMIT:g}·πR = {DOWNRANGE_LIMIT * math.pi * R / 1e3:.6g} km, where the relative frame"
                f" wraps round the body{unit_hint}", field=f"{field}.{k}")
    speeds = [("rdot0", abs(p.rdot0)), ("rdotf", abs(p.rdotf))]
    if p.duration is not None:
        speeds.append(("duration", (p.r0 - p.rf) / p.duration))
    for k, v in speeds:
        if not v <= LINEAR_LIMIT * V:
            what = "the mean closing rate (r0 − rf)/duration" if k == "duration" else k
            raise ScenarioError(
                f"{what} is {show(v)}/s, more than {LINEAR_LIMIT:g} of the orbital speed ωR = {V:.6g} m/s, where"
                f" the linear (CW) model no longer holds{unit_hint}", field=f"{field}.{k}")


def parse_glideslope(raw, *, length_unit: str, omega: float, model=None, t0: float = 0.0,
                     field: str = "glideslope") -> GlideslopeProblem:
    """Parse and validate a ``[glideslope]`` table (lengths in ``length_unit``).

    Parameters
    ----------
    raw : dict
        The parsed ``[glideslope]`` table (keys: module docstring).
    length_unit : str
        The scenario's length unit, in which the table's lengths are written.
    omega : float
        Mean motion of the target, rad/s.
    model : RelativeModel, optional
        The target's relative-dynamics model (kept in the problem: an eccentric one selects the QP of
        :func:`rpoplan.glideslope.solve_qp_model`).
    t0 : float
        Epoch of the approach's start, s (the scenario's ``[initial] time``).
    field : str
        Prefix of the field names in the messages.

    Returns
    -------
    problem : GlideslopeProblem
        In SI units: ranges and offsets converted to m, range rates to m/s,
        θ in rad (from ``theta_deg`` or ``theta``); ``length_unit`` kept for reporting.

    Raises
    ------
    ScenarioError
        Unknown or missing keys, both/neither of ``theta_deg``/``theta``, values
        out of range.  The field is named ``{field}.<key>``.
    """
    table(raw, field)
    if model is not None and model.name not in ("cw", "yamanaka-ankersen"):
        # The laws are CW results and the figures draw them: a J2 model would be reported but not used.
        raise ScenarioError(
            f"a [glideslope] approach is solved with Clohessy–Wiltshire (or Yamanaka–Ankersen) dynamics, not"
            f" {model.name!r}; use dynamics = \"cw\" (or leave it out) for the glideslope", field="target.dynamics")
    check_keys(raw, GLIDESLOPE_KEYS, field, _REQUIRED)
    if ("theta_deg" in raw) == ("theta" in raw):
        raise ScenarioError(
            "give exactly one of theta_deg (degrees) or theta (radians) for the approach angle",
            field=f"{field}.theta_deg",
        )
    if "theta_deg" in raw:
        deg = _num(raw["theta_deg"], f"{field}.theta_deg")
        if abs(deg) > 180:
            raise ScenarioError(
                f"approach angle must be in [-180, 180] deg, got {deg!r}; wrap it (e.g. 270 is -90, the minus R-bar)",
                field=f"{field}.theta_deg",
            )
        # Exact for the special angles (math.radians(90) == math.pi/2).
        theta = math.radians(deg)
    else:
        theta = check_theta(_num(raw["theta"], f"{field}.theta"), field=f"{field}.theta")
    if length_unit not in LENGTH_UNITS:
        raise ScenarioError(f"unknown length unit {length_unit!r}", field="length_unit")
    L = lambda k, default=0.0: to_metres(_num(raw.get(k, default), f"{field}.{k}"), length_unit)  # noqa: E731
    off = raw.get("offset", [0.0, 0.0])
    if not isinstance(off, list) or len(off) != 2:
        raise ScenarioError(f"offset must be a list [x, z] in {length_unit}, got {off!r}", field=f"{field}.offset")
    offset = tuple(to_metres(_num(v, f"{field}.offset"), length_unit) for v in off)
    dur = raw.get("duration")
    qp = whole(raw.get("qp_steps", 1000))
    if qp is None:
        raise ScenarioError(f"qp_steps must be an integer ≥ 2, got {raw['qp_steps']!r}", field=f"{field}.qp_steps")
    values = dict(
        theta=theta,
        omega=float(omega),
        r0=L("r0"),
        rdot0=L("rdot0"),
        rf=L("rf"),
        rdotf=L("rdotf"),
        duration=None if dur is None else _num(dur, f"{field}.duration"),
        offset=offset,
        guidance_interval=_num(raw.get("guidance_interval", 1.0), f"{field}.guidance_interval"),
        qp_steps=qp,
        length_unit=length_unit,
        model=model,
        t0=float(t0),
    )
    # Validate with the caller's field prefix, then build (which validates again, cheaply).
    probe = object.__new__(GlideslopeProblem)
    for k, v in values.items():
        object.__setattr__(probe, k, v)
    object.__setattr__(probe, "name", "")
    _validate(probe, field)
    return GlideslopeProblem(**values)
