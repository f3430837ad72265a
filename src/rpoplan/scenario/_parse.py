"""The TOML scenario format: a parsed document → a validated :class:`~rpoplan.scenario.Scenario`.

See the README section "Scenario files" for the format.  Every check names
the field, the value and the fix.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from types import MappingProxyType
from collections.abc import Mapping
from typing import Any

import numpy as np

from .._errors import ScenarioError, suggest
from .._units import (
    BODIES,
    LENGTH_UNITS,
    MIN_ALTITUDE,
    R_EARTH,
    mean_motion_from_radius,
    radius_from_mean_motion,
    to_metres,
)
from ..dynamics import DYNAMICS, check_eccentricity, check_mean_motion
from ..dynamics._kepler import true_from_mean
from ._objects import (
    ACCEL_KEYS,
    AXES,
    CONSTRAINT_KEYS,
    STATE_KEYS,
    Burn,
    Constraint,
    Scenario,
    Target,
    elevation_row,
    time_label,
)
from ._validate import check_keys as _check_keys
from ._validate import epoch as _epoch
from ._validate import exactly_one as _exactly_one
from ._validate import max_dv as _max_dv
from ._validate import number as _number
from ._validate import string as _string
from ._absolute import parse_absolute
from ._validate import components
from ._validate import table as _table

__all__ = ["build", "EXTENSION_TABLES"]

#: Extension tables: top-level TOML table → the parser that validates it.  Each is
#: called as ``f(raw, **context)`` with those of ``length_unit``, ``omega``, ``model``
#: (the target's relative-dynamics model), ``field``, ``t0``, ``events`` (name → time)
#: it declares as keyword arguments;
#: its result is stored in ``Scenario.extensions[name]``.
class _Tables(Mapping):
    """Table name → parser, each parser's module imported the first time a scenario has its table."""

    _WHERE = {"glideslope": "._glideslope", "grid": "._grid", "path": "._path", "dispersion": "._dispersion",
              "truth": "._truth", "spacecraft": "._spacecraft", "keep_out": "._keep_out", "safety": "._keep_out"}

    def __getitem__(self, key: str):
        import importlib

        return getattr(importlib.import_module(self._WHERE[key], __package__), "parse_" + key)

    def __iter__(self):
        return iter(self._WHERE)

    def __len__(self) -> int:
        return len(self._WHERE)


EXTENSION_TABLES = _Tables()

_TOP_KEYS = ("name", "description", "length_unit", "epoch", "relative_frame", "target", "chaser", "initial", "burn",
             "constraint")


# --------------------------------------------------------------------------- parsing
_TARGET_SIZE = ("semi_major_axis", "perigee_radius", "perigee_altitude", "period", "mean_motion", "altitude")
_TARGET_PHASE = ("true_anomaly", "true_anomaly_deg", "mean_anomaly_deg")
_TARGET_ORIENTATION = ("i_deg", "raan_deg", "argp_deg")
_TARGET_KEYS = ("body", "mu", "eccentricity", "dynamics") + _TARGET_SIZE + _TARGET_PHASE + _TARGET_ORIENTATION


def _unit_slip(v: float, unit: str, body: str) -> str:
    """'; did you mean <v> <other unit> …?' when another length unit would put an altitude in orbit."""
    guess = next((u for u, f in sorted(LENGTH_UNITS.items(), key=lambda kv: kv[1])
                  if MIN_ALTITUDE[body] <= v * f <= 50 * R_EARTH), None)
    return f"; did you mean {v:g} {guess} (length_unit = \"{guess}\")?" if guess and guess != unit else ""


def _parse_target(raw: Any, unit: str, t0: float = 0.0) -> Target:
    t = _table(raw, "target")
    _check_keys(t, _TARGET_KEYS, "target")
    body = t.get("body", "earth")
    if not isinstance(body, str) or body not in BODIES:
        raise ScenarioError(
            f"unknown body {body!r}{suggest(str(body), BODIES)}; known: {', '.join(BODIES)}",
            field="target.body",
        )
    mu, r_body = BODIES[body]
    if "mu" in t:
        mu = _number(t["mu"], "target.mu")
        if mu <= 0:
            raise ScenarioError(f"mu must be > 0 m^3/s^2 (whatever the length unit), got {mu!r}", field="target.mu")
    e = check_eccentricity(_number(t.get("eccentricity", 0.0), "target.eccentricity"))
    dynamics = t.get("dynamics", "cw" if e == 0.0 else "yamanaka-ankersen")
    if not isinstance(dynamics, str) or dynamics not in DYNAMICS:
        raise ScenarioError(
            f"unknown dynamics {dynamics!r}{suggest(str(dynamics), DYNAMICS)}; use \"cw\" (Clohessy–Wiltshire,"
            " circular targets), \"yamanaka-ankersen\" (any eccentricity < 1), \"schweighart-sedwick\" (J2,"
            " circular targets) or \"koenig-j2\" (J2, any eccentricity)", field="target.dynamics")
    which = _exactly_one(t, _TARGET_SIZE, "target")
    v = _number(t[which], f"target.{which}")
    if which == "altitude" and e > 0.0:
        raise ScenarioError(
            f"altitude gives a circular orbit, but eccentricity = {e!r}; give perigee_altitude, perigee_radius or"
            " semi_major_axis (in the length unit), period or mean_motion", field="target.altitude")
    if which == "period":
        if v <= 0:
            raise ScenarioError(f"period must be > 0 s, got {v}", field="target.period")
        omega = 2.0 * math.pi / v
    elif which == "mean_motion":
        omega = check_mean_motion(v, field="target.mean_motion")
    else:
        if v <= 0:
            what = "above the body's surface" if which.endswith("altitude") else "from the body's centre"
            raise ScenarioError(f"{which} must be > 0 {unit} ({what}), got {v}", field=f"target.{which}")
        r = to_metres(v, unit) + (r_body if which.endswith("altitude") else 0.0)
        a = r if which in ("altitude", "semi_major_axis") else r / (1.0 - e)
        try:
            omega = mean_motion_from_radius(a, mu)
        except OverflowError:
            omega = 0.0  # rejected below
        if not omega > 0.0:
            raise ScenarioError(f"{which} {v!r} {unit} is too large to give an orbit", field=f"target.{which}")
    try:
        radius = radius_from_mean_motion(omega, mu)
    except (OverflowError, ZeroDivisionError, ValueError):
        radius = 0.0  # an absurd ω (e.g. period 1e-300 s): reported as inside the body below
    if not math.isfinite(omega) or not radius > 0.0 or omega == 0.0:
        raise ScenarioError(
            f"{which} = {v!r} gives no usable {'circular ' if e == 0.0 else ''}orbit (mean motion {omega!r} rad/s);"
            " give a period of at least ~85 min for the Earth",
            field=f"target.{which}",
        )
    perigee = radius * (1.0 - e)
    if perigee - r_body < MIN_ALTITUDE.get(body, 0.0):
        alt = perigee - r_body
        low = MIN_ALTITUDE[body] / 1000
        if which in ("altitude", "perigee_altitude"):
            k = LENGTH_UNITS[unit]
            raise ScenarioError(
                f"{which} {v:g} {unit} ({alt / 1000:.3g} km) is below {low:g} km, where no orbit lasts"
                f"{_unit_slip(v, unit, body)}; {which} is in the scenario's length unit ({unit}, {k:g} m)",
                field=f"target.{which}")
        inside = "lies inside the body" if alt <= 0 else f"is only {alt / 1000:.3g} km above the surface"
        where = "this orbit" if e == 0.0 else f"this orbit's perigee (e = {e:g})"
        raise ScenarioError(
            f"{where} (radius {perigee / 1000:.1f} km) {inside} (radius {r_body / 1000:.1f} km, lowest orbit"
            f" {low:g} km up); give a longer period, a smaller mean motion"
            + (" or a smaller eccentricity" if e > 0.0 else ""),
            field=f"target.{which}",
        )
    phase = [k for k in _TARGET_PHASE if k in t]
    if len(phase) > 1:
        raise ScenarioError(f"give at most one of {', '.join(_TARGET_PHASE)} (got {', '.join(phase)})",
                            field=f"target.{phase[1]}")
    theta = 0.0
    if phase:
        k = phase[0]
        a_ = _number(t[k], f"target.{k}")
        if k == "true_anomaly":
            theta = a_
        elif k == "true_anomaly_deg":
            theta = math.radians(a_)
        else:
            theta = float(true_from_mean(math.radians(a_), e))
    orient = {}
    for k, lo, hi in (("i_deg", 0.0, 180.0), ("raan_deg", -360.0, 360.0),
                      ("argp_deg", -360.0, 360.0)):
        if k in t:
            a_ = _number(t[k], f"target.{k}")
            if not lo <= a_ <= hi:
                raise ScenarioError(f"{k} must be in [{lo:g}, {hi:g}] degrees, got {a_!r}", field=f"target.{k}")
            orient[{"i_deg": "inclination", "raan_deg": "raan", "argp_deg": "argument_of_perigee"}[k]] = math.radians(a_)
    return Target(omega=omega, radius_m=radius, body=body, eccentricity=e, mu=mu, true_anomaly=theta, epoch=t0,
                  dynamics=dynamics, **orient)


def _parse_initial(raw: Any, omega: float) -> tuple[float, np.ndarray]:
    t = _table(raw, "initial")
    _check_keys(t, ("time", "state"), "initial", required=("state",))
    t0 = _epoch(_number(t.get("time", 0.0), "initial.time"), "initial.time", omega=omega, what="initial time")
    st = t["state"]
    if not isinstance(st, list) or len(st) != 6:
        raise ScenarioError(
            f"expected 6 numbers [x, y, z, xdot, ydot, zdot], got {st!r}", field="initial.state"
        )
    s0 = np.array([_number(v, f"initial.state[{i}]") for i, v in enumerate(st)])
    s0.setflags(write=False)
    return t0, s0


def _parse_initial_time(raw: Any, omega: float) -> float:
    """[initial] time alone (the chaser given by [chaser]); 0 without the table."""
    if raw is None:
        return 0.0
    t = _table(raw, "initial")
    _check_keys(t, ("time", "state"), "initial")
    return _epoch(_number(t.get("time", 0.0), "initial.time"), "initial.time", omega=omega, what="initial time")


_BURN_KEYS = ("name", "time", "after", "seconds", "revolutions", "degrees", "components", "max_dv", "bounds")
_OFFSET_KEYS = ("seconds", "revolutions", "degrees")


def _parse_burns(raw: Any, t0: float, target: Target) -> tuple[Burn, ...]:
    if raw is None:
        return ()
    if not isinstance(raw, list):
        raise ScenarioError("expected an array of tables: write each burn as [[burn]]", field="burn")
    burns: list[Burn] = []
    times: dict[str, float] = {}
    period, model, omega = target.period, target.model, target.omega
    for i, b in enumerate(raw):
        f = f"burn[{i}]"
        b = _table(b, f)
        if isinstance(b.get("name"), str):
            f = f"burn[{i}] ({b['name']})"
        _check_keys(b, _BURN_KEYS, f, required=("name", "components"))
        name = _string(b["name"], f"{f}.name")
        if name in times:
            raise ScenarioError(f"duplicate burn name {name!r}; names must be unique", field=f"{f}.name")
        if "@" in name or "=" in name:
            raise ScenarioError(f"burn name {name!r} may not contain '@' or '='", field=f"{f}.name")
        if "time" in b and "after" in b:
            raise ScenarioError("give either time or after, not both", field=f)
        if "time" in b:
            for k in _OFFSET_KEYS:
                if k in b:
                    raise ScenarioError(f"{k!r} goes with 'after', not with 'time'", field=f"{f}.{k}")
            t = _number(b["time"], f"{f}.time")
        elif "after" in b:
            ref = _string(b["after"], f"{f}.after")
            if ref not in times:
                known = ", ".join(times) or "none yet"
                raise ScenarioError(
                    f"unknown event {ref!r}{suggest(ref, times)}; 'after' must name an earlier burn"
                    f" (defined so far: {known})",
                    field=f"{f}.after",
                )
            which = _exactly_one(b, _OFFSET_KEYS, f)
            d = _number(b[which], f"{f}.{which}")
            if which == "degrees":  # of the target's true anomaly (ω τ on a circular orbit)
                t = model.after_degrees(times[ref], d)
            else:  # revolutions are orbital periods 2π/n
                t = times[ref] + d * (period if which == "revolutions" else 1.0)
        else:
            raise ScenarioError("missing the burn time: give time = <s> or after = <burn> plus an offset", field=f)
        if t < t0:
            raise ScenarioError(f"burn time {t} s is before the initial time {t0} s", field=f"{f}.time")
        _epoch(t, f"{f}.time" if "time" in b else f"{f}.{which}", omega=omega, t0=t0, what="burn time")
        if burns and t <= burns[-1].time:
            raise ScenarioError(
                f"burn time {t} s is not after the previous burn {burns[-1].name!r} at {burns[-1].time} s;"
                " list burns in increasing time order",
                field=f"{f}.time",
            )
        idx = components(b["components"], f"{f}.components")
        max_dv = None
        if "max_dv" in b:
            max_dv = _max_dv(b["max_dv"], f"{f}.max_dv")
        bounds: dict[int, tuple[float, float]] = {}
        if "bounds" in b:
            bt = _table(b["bounds"], f"{f}.bounds")
            _check_keys(bt, AXES, f"{f}.bounds")
            for ax, pair in bt.items():
                ff = f"{f}.bounds.{ax}"
                if AXES.index(ax) not in idx:
                    raise ScenarioError(f"bounds given for {ax!r}, which is not a selected component", field=ff)
                if not isinstance(pair, list) or len(pair) != 2:
                    raise ScenarioError(f"expected [lo, hi], got {pair!r}", field=ff)
                lo, hi = _number(pair[0], ff + "[0]"), _number(pair[1], ff + "[1]")
                if lo > hi:
                    raise ScenarioError(f"lower bound {lo} exceeds upper bound {hi}", field=ff)
                bounds[AXES.index(ax)] = (lo, hi)
        times[name] = t
        burns.append(
            Burn(name=name, time=t, components=tuple(sorted(idx)), max_dv=max_dv, bounds=MappingProxyType(bounds))
        )
    return tuple(burns)


def _constraint_row(key: str, value: float, model, t: float) -> tuple[np.ndarray, float]:
    if key in STATE_KEYS:
        return np.eye(6)[STATE_KEYS.index(key)], value
    if key in ACCEL_KEYS:  # the model's linearised acceleration at the epoch (Dannemiller eq. 10 for CW)
        return np.array(model.accel_rows(t)[ACCEL_KEYS.index(key)]), value
    theta = math.radians(value) if key == "elevation_deg" else value
    return elevation_row(theta), 0.0


def _parse_constraints(raw: Any, t0: float, model, events: Mapping[str, float]) -> tuple[Constraint, ...]:
    if raw is None:
        return ()
    if not isinstance(raw, list):
        raise ScenarioError("expected an array of tables: write each constraint as [[constraint]]", field="constraint")
    out: list[Constraint] = []
    labels: set[str] = set()
    for i, c in enumerate(raw):
        f = f"constraint[{i}]"
        c = _table(c, f)
        _check_keys(c, ("at", "time") + CONSTRAINT_KEYS, f)
        if "at" in c and "time" in c:
            raise ScenarioError("give either at = <event> or time = <s>, not both", field=f)
        if "at" in c:
            ev = _string(c["at"], f"{f}.at")
            if ev not in events:
                raise ScenarioError(
                    f"unknown event {ev!r}{suggest(ev, events)}; known events: {', '.join(events) or 'none'}",
                    field=f"{f}.at",
                )
            t, where = events[ev], ev
        elif "time" in c:
            t = _number(c["time"], f"{f}.time")
            where, ev = f"t={time_label(t)}", None
        else:
            raise ScenarioError("missing the constraint time: give at = <event> or time = <s>", field=f)
        if t < t0:
            raise ScenarioError(f"constraint time {t} s is before the initial time {t0} s", field=f)
        _epoch(t, f"{f}.time", omega=model.mean_motion, t0=t0, what="constraint time")
        keys = [k for k in c if k in CONSTRAINT_KEYS]
        if not keys:
            raise ScenarioError(
                f"no constrained quantity; give one or more of {', '.join(CONSTRAINT_KEYS)}", field=f
            )
        if "elevation" in keys and "elevation_deg" in keys:
            raise ScenarioError("give elevation (rad) or elevation_deg, not both", field=f)
        for k in keys:
            v = _number(c[k], f"{f}.{k}")
            if k == "elevation" and abs(v) > math.pi:
                raise ScenarioError(
                    f"elevation is in radians and must be in [-π, π], got {v!r}; did you mean elevation_deg = {v!r}?",
                    field=f"{f}.{k}")
            if k == "elevation_deg" and abs(v) > 180.0:
                raise ScenarioError(f"elevation_deg must be in [-180, 180], got {v!r}", field=f"{f}.{k}")
            label = f"{k}@{where}"
            if label in labels:
                raise ScenarioError(f"duplicate constraint {label!r}", field=f"{f}.{k}")
            labels.add(label)
            row, rhs = _constraint_row(k, v, model, t)
            row.setflags(write=False)
            out.append(Constraint(label=label, key=k, time=t, target=v, row=row, value=rhs, event=ev))
    return tuple(out)


def build(data: Mapping[str, Any], source: str | None) -> Scenario:
    d = _table(data, "")
    _check_keys(d, _TOP_KEYS + tuple(EXTENSION_TABLES), "", required=("name", "target"))
    name = _string(d["name"], "name")
    unit = d.get("length_unit", "m")
    if not isinstance(unit, str) or unit not in LENGTH_UNITS:
        raise ScenarioError(
            f"unknown length unit {unit!r}{suggest(str(unit), LENGTH_UNITS)}; use one of {', '.join(LENGTH_UNITS)}",
            field="length_unit",
        )
    desc = d.get("description", "")
    if not isinstance(desc, str):
        raise ScenarioError(f"expected a string, got {desc!r}", field="description")
    has_plan = "burn" in d or "constraint" in d
    if has_plan and "initial" not in d and "chaser" not in d:
        raise ScenarioError("missing required table [initial] (time and state)", field="initial")
    # Absolute inputs (a UTC epoch, the target's orbit, a [chaser]) give the target and possibly s0 themselves.
    utc, orbits, target, s0 = parse_absolute(d, unit)
    if target is None:
        target = _parse_target(d["target"], unit)
    if "initial" in d and (s0 is None or "state" in _table(d["initial"], "initial")):
        if s0 is not None:
            raise ScenarioError("give the chaser either as [chaser] (an orbit) or as [initial] state, not both",
                                field="initial.state")
        t0, s0 = _parse_initial(d["initial"], target.omega)
    else:
        t0 = _parse_initial_time(d.get("initial"), target.omega)
        if s0 is None:
            s0 = np.zeros(6)
            s0.setflags(write=False)
    if orbits is not None and t0 != 0.0:
        raise ScenarioError(
            f"with an absolute [target] the initial time is the epoch (0 s), got {t0!r} s; move the epoch instead",
            field="initial.time")
    target = dataclasses.replace(target, epoch=t0)  # the phase keys give the target's anomaly at [initial] time
    burns = _parse_burns(d.get("burn"), t0, target)
    events = {b.name: b.time for b in burns}
    constraints = _parse_constraints(d.get("constraint"), t0, target.model, events)
    # The epochs every transition matrix of this scenario joins (an eccentric target solves Kepler's equation
    # and forms its per-epoch factors there once).
    target.model.prepare([t0] + list(events.values()) + [c.time for c in constraints])
    ext: dict[str, Any] = {}
    for key in EXTENSION_TABLES:
        if key in d:
            parser = EXTENSION_TABLES[key]  # its module imported now, not for every scenario
            context = {"length_unit": unit, "omega": target.omega, "model": target.model, "field": key, "t0": t0,
                       "events": events}
            # Each parser declares the context it needs (keyword-only arguments).
            accepted = inspect.signature(parser).parameters
            ext[key] = parser(d[key], **{k: v for k, v in context.items() if k in accepted})
    if "safety" in ext:
        from ._keep_out import check_zone_names

        check_zone_names(ext["safety"], ext.get("keep_out", ()))
    return Scenario(
        name=name,
        length_unit=unit,
        target=target,
        t0=t0,
        s0=s0,
        burns=burns,
        constraints=constraints,
        extensions=MappingProxyType(ext),
        source=source,
        description=desc,
        epoch=utc,
        orbits=orbits,
    )
