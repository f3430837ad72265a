"""Case generators: mutations of the bundled scenarios and command lines for every subcommand.

A case is plain data (:class:`Case`): the bundled file it starts from, a list of
mutations (each a small tuple re-applied to the parsed TOML), an optional raw-text
corruption and the command line.  Keeping the mutations as data lets the campaign
shrink a failing case by dropping mutations one at a time.

Generators draw through a :class:`Draw` so the same code runs under hypothesis
(:class:`HypothesisDraw`, which shrinks) and from a seeded ``random.Random``
(:class:`RandomDraw`, for campaigns).  The draws are arranged so that the shrink
target (hypothesis's zero) is "no mutation".
"""

from __future__ import annotations

import copy
import json
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = ROOT / "problems"

MU_EARTH = 3.986004418e14  # m³/s², WGS 84 (written here again: the oracle does not import rpoplan's constants)
R_EARTH = 6378137.0  # m
UNITS = {"m": 1.0, "km": 1000.0, "ft": 0.3048, "nmi": 1852.0}

COMMANDS = ("solve", "verify", "glideslope", "sweep", "compare", "problems")


def load_bases() -> dict[str, dict]:
    """Every bundled scenario, parsed (name without .toml → dict)."""
    out = {}
    for p in sorted(PROBLEMS.glob("*.toml")):
        with p.open("rb") as fh:
            out[p.stem] = tomllib.load(fh)
    return out


BASES = load_bases()
GLIDE_BASES = tuple(k for k, v in BASES.items() if "glideslope" in v)
# The oracle re-derives plans with its own Clohessy–Wiltshire algebra, so its bases are circular targets with
# CW dynamics; eccentric targets have their independent checks in test_ya.py (variational equations, Orekit's
# matrices), the J2 models theirs in test_ss.py and test_koenig.py, and targets given as orbits (elements,
# states, TLEs) theirs in test_orbits.py and test_export.py.
PLAN_BASES = tuple(k for k, v in BASES.items() if "burn" in v and not v.get("target", {}).get("eccentricity")
                   and v.get("target", {}).get("dynamics", "cw") == "cw" and "chaser" not in v and "epoch" not in v)


# --------------------------------------------------------------------------------------------- draws
class Draw:
    """What a generator may ask for."""

    def integer(self, lo: int, hi: int) -> int:  # inclusive
        raise NotImplementedError

    def choice(self, seq: Sequence[Any]) -> Any:
        seq = list(seq)
        return seq[self.integer(0, len(seq) - 1)]

    def chance(self, p: float) -> bool:
        """True with probability p; shrinks to False."""
        return self.integer(0, 999) >= round((1.0 - p) * 1000)

    def uniform(self, lo: float, hi: float) -> float:
        return lo + (hi - lo) * self.integer(0, 10**6) / 10**6


class RandomDraw(Draw):
    def __init__(self, rng):
        self.rng = rng

    def integer(self, lo, hi):
        return self.rng.randint(lo, hi)


class HypothesisDraw(Draw):
    def __init__(self, data):
        from hypothesis import strategies as st

        self.data, self.st = data, st

    def integer(self, lo, hi):
        return self.data.draw(self.st.integers(lo, hi))


# --------------------------------------------------------------------------------------------- cases
@dataclass
class Case:
    """One fuzz case: a bundled scenario, mutations, optional raw corruption, a command line."""

    command: str
    base: str
    mutations: list = field(default_factory=list)
    raw: tuple | None = None  # (kind, arg) text-level corruption applied after writing
    options: list = field(default_factory=list)  # argv after the file
    file: str = "scenario"  # "scenario", "missing", "directory"

    def scenario_dict(self) -> dict:
        d = copy.deepcopy(BASES[self.base])
        for m in self.mutations:
            apply_mutation(d, m)
        return d

    def toml_bytes(self) -> bytes:
        data = to_toml(self.scenario_dict()).encode()
        return corrupt(data, self.raw) if self.raw else data

    def argv(self, path: str, tmp: str = ".") -> list[str]:
        if self.command == "problems":
            return ["problems"]
        return [self.command, path, *(o.replace(TMP, tmp) for o in self.options)]

    def to_json(self) -> str:
        # json writes nan/inf as NaN/Infinity and reads them back; big integers survive.
        return json.dumps({"command": self.command, "base": self.base, "mutations": self.mutations,
                           "raw": self.raw, "options": self.options, "file": self.file})

    @classmethod
    def from_json(cls, text: str) -> "Case":
        d = json.loads(text)
        d["mutations"] = [(m[0], tuple(m[1]), *m[2:]) for m in d["mutations"]]
        d["raw"] = tuple(d["raw"]) if d["raw"] else None
        return cls(**d)


# -------------------------------------------------------------------------------------- TOML writer
_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k) -> str:
    k = str(k)
    return k if _BARE.match(k) else json.dumps(k)


def _val(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        r = repr(v)
        return r if any(c in r for c in ".en") else r + ".0"
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_val(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_val(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v)} to TOML")


def to_toml(d: dict) -> str:
    """TOML text of a parsed-scenario dict (tables and arrays of tables at the top level, inline below)."""
    head, tables, arrays = [], [], []
    for k, v in d.items():
        if isinstance(v, dict):
            tables.append((k, v))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            arrays.append((k, v))
        else:
            head.append(f"{_key(k)} = {_val(v)}")
    out = head[:]
    for k, v in tables:
        out.append(f"\n[{_key(k)}]")
        out += [f"{_key(a)} = {_val(b)}" for a, b in v.items()]
    for k, v in arrays:
        for item in v:
            out.append(f"\n[[{_key(k)}]]")
            out += [f"{_key(a)} = {_val(b)}" for a, b in item.items()]
    return "\n".join(out) + "\n"


def corrupt(data: bytes, raw: tuple) -> bytes:
    kind, arg = raw
    if kind == "empty":
        return b""
    if kind == "truncate":
        return data[: int(len(data) * arg)]
    if kind == "bom":
        return b"\xef\xbb\xbf" + data
    if kind == "nul":
        i = int(len(data) * arg)
        return data[:i] + b"\x00" + data[i:]
    if kind == "latin1":
        i = int(len(data) * arg)
        return data[:i] + b"\xe9\xff" + data[i:]
    if kind == "dupline":
        lines = data.split(b"\n")
        i = int(len(lines) * arg) % max(len(lines), 1)
        return b"\n".join(lines[: i + 1] + lines[i:])
    if kind == "deep":
        return data + b"\nz = " + b"[" * int(arg) + b"]" * int(arg) + b"\n"
    if kind == "huge":
        return data + b"\n# " + b"x" * int(arg) + b"\n"
    raise ValueError(kind)


# ----------------------------------------------------------------------------------------- mutations
def _get(d, path):
    for p in path:
        if isinstance(d, dict) and p in d:
            d = d[p]
        elif isinstance(d, list) and isinstance(p, int) and -len(d) <= p < len(d):
            d = d[p]
        else:
            return None, False
    return d, True


def apply_mutation(d: dict, m: tuple) -> None:
    """Apply one mutation in place; a path that no longer exists makes it a no-op."""
    op, path = m[0], tuple(m[1])
    parent, ok = _get(d, path[:-1])
    if not ok or not path:
        return
    last = path[-1]
    if op == "set":
        if isinstance(parent, dict):
            parent[last] = copy.deepcopy(m[2])
        elif isinstance(parent, list) and isinstance(last, int) and -len(parent) <= last < len(parent):
            parent[last] = copy.deepcopy(m[2])
    elif op == "del":
        if isinstance(parent, dict):
            parent.pop(last, None)
        elif isinstance(parent, list) and isinstance(last, int) and -len(parent) <= last < len(parent):
            del parent[last]
    elif op == "dup":  # duplicate an element of an array (of tables)
        if isinstance(parent, dict) and isinstance(parent.get(last), list) and parent[last]:
            arr = parent[last]
            i = m[2] % len(arr)
            arr.insert(i + 1, copy.deepcopy(arr[i]))
    elif op == "append":
        if isinstance(parent, dict):
            arr = parent.setdefault(last, [])
            if isinstance(arr, list):
                arr.append(copy.deepcopy(m[2]))
    elif op == "offset":  # a burn's time as `after` + exactly one offset key
        if isinstance(parent, dict) and isinstance(parent.get(last), list) and parent[last]:
            arr = parent[last]
            i = m[2] % len(arr)
            b = arr[i]
            if isinstance(b, dict):
                for k in ("time", "seconds", "revolutions", "degrees"):
                    b.pop(k, None)
                if i > 0 and isinstance(arr[i - 1], dict) and "name" in arr[i - 1]:
                    b["after"] = arr[i - 1]["name"]
                    b[m[3]] = m[4]
                else:
                    b.pop("after", None)
                    b["time"] = m[4]
    else:
        raise ValueError(op)


EXTREME = (0.0, -0.0, 1e-300, -1e-300, 5e-324, 1e300, -1e300, 1.7976931348623157e308, math.inf, -math.inf,
           math.nan, 2**63, -(2**63), 10**30, 10**400, -1, -1.0, 1e-9, 1e9, 1, 0)
WRONG_TYPE = ("nan", "inf", "1e3", "", "x", True, [1.0, 2.0], {"a": 1}, [], "NC", ["x"])
FACTORS = (1e-12, 1e-6, 1e-3, 0.5, -1.0, 1.0000001, 2.0, 1e3, 1e6, 1e12)


def omega_of(d: dict) -> float | None:
    """ω (rad/s) of a parsed scenario's [target], or None where it is not a valid single choice."""
    t = d.get("target")
    if not isinstance(t, dict):
        return None
    unit = d.get("length_unit", "m")
    try:
        if "period" in t:
            return 2 * math.pi / float(t["period"])
        if "mean_motion" in t:
            return float(t["mean_motion"])
        if "altitude" in t:
            r = R_EARTH + float(t["altitude"]) * UNITS[unit]
            return math.sqrt(MU_EARTH / r**3)
    except (TypeError, ValueError, ZeroDivisionError, KeyError, OverflowError):
        return None
    return None


def value_like(draw: Draw, orig) -> Any:
    """A replacement for ``orig``: an extreme number, a scaled original or a wrong type."""
    k = draw.integer(0, 9)
    if k <= 3 and isinstance(orig, (int, float)) and not isinstance(orig, bool):
        try:
            v = orig * draw.choice(FACTORS)
        except OverflowError:  # an int beyond any float (an earlier mutation's extreme)
            return orig
        return v if isinstance(v, float) and math.isfinite(v) else orig
    if k <= 7:
        return draw.choice(EXTREME)
    if isinstance(orig, list) and orig:
        return [value_like(draw, x) for x in orig[: draw.integer(0, len(orig) + 1)]] + \
            ([draw.choice(EXTREME)] if draw.chance(0.3) else [])
    return draw.choice(WRONG_TYPE)


def _leaf_paths(d, prefix=()):
    """Every (path, value) of scalar or list-of-scalar leaves."""
    out = []
    if isinstance(d, dict):
        for k, v in d.items():
            if isinstance(v, (dict, list)) and not (isinstance(v, list) and v and not isinstance(v[0], (dict, list))):
                out += _leaf_paths(v, prefix + (k,))
            else:
                out.append((prefix + (k,), v))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            if isinstance(v, (dict, list)):
                out += _leaf_paths(v, prefix + (i,))
            else:
                out.append((prefix + (i,), v))
    return out


def _burn_times(d: dict) -> list[tuple[str, float]]:
    """Event times of the burns as the format defines them (None where the table is not valid)."""
    w = omega_of(d)
    burns = d.get("burn")
    if not w or not isinstance(burns, list):
        return []
    period = 2 * math.pi / w
    times: dict[str, float] = {}
    out = []
    for b in burns:
        try:
            if "time" in b:
                t = float(b["time"])
            else:
                off = [k for k in ("seconds", "revolutions", "degrees") if k in b][0]
                t = times[b["after"]] + float(b[off]) * {"seconds": 1.0, "revolutions": period,
                                                          "degrees": period / 360.0}[off]
            times[b["name"]] = t
            out.append((b["name"], t))
        except (KeyError, IndexError, TypeError, ValueError, OverflowError):
            return out
    return out


def gen_mutation(draw: Draw, d: dict) -> tuple:
    """One mutation of the (already mutated) scenario ``d``."""
    families = ["benign", "benign", "benign", "leaf", "leaf", "timing", "timing", "constraint", "structure",
                "target", "unit"]
    if "burn" in d:
        families += ["path", "grid", "caps", "dispersion"]
    if "glideslope" in d:
        families += ["glide", "glide", "glide"]
    if "dispersion" in d:
        families += ["dispersion"]
    fam = draw.choice(families)
    w = omega_of(d) or 1e-3
    period = 2 * math.pi / w
    burns = d.get("burn") if isinstance(d.get("burn"), list) else []
    events = _burn_times(d)
    nb = max(len(burns), 1)

    if fam == "benign":  # a plausible edit: a number scaled a little, so the case still reaches the methods
        leaves = [(p, v) for p, v in _leaf_paths(d) if isinstance(v, (int, float)) and not isinstance(v, bool)
                  and "dispersion" not in p and "qp_steps" not in p and "count" not in p]
        if not leaves:
            return ("del", ("description",))
        path, orig = draw.choice(leaves)
        f = draw.choice((0.5, 0.9, 0.99, 1.01, 1.1, 2.0))
        try:
            return ("set", path, orig * f if orig else draw.choice((1.0, -1.0, 100.0)))
        except OverflowError:  # an int beyond any float (an earlier mutation's extreme)
            return ("set", path, orig)
    if fam == "leaf":
        leaves = _leaf_paths(d)
        if not leaves:
            return ("del", ("name",))
        path, orig = draw.choice(leaves)
        if draw.chance(0.1):
            return ("del", path)
        return ("set", path, value_like(draw, orig))
    if fam == "timing":
        k = draw.integer(0, 7)
        i = draw.integer(0, nb - 1)
        if k == 0:  # burns n·π/ω apart (CW's singular spacings)
            return ("offset", ("burn",), i, "revolutions", draw.integer(1, 8) / 2)
        if k == 1:  # coincident or nearly coincident epochs, 1e-9 s transfers
            return ("offset", ("burn",), i, "seconds", draw.choice((0.0, 1e-9, 1e-6, -1e-9, 1e-3)))
        if k == 2:  # tens of revolutions
            return ("offset", ("burn",), i, "revolutions", draw.choice((10.0, 25.0, 37.5, 100.0, 1e4, 1e9)))
        if k == 3:
            return ("offset", ("burn",), i, "degrees", draw.choice((180.0, 360.0, 540.0, 1e-9, 0.0, -90.0, 1e6)))
        if k == 4 and events:  # initial time at / after a burn
            name, t = draw.choice(events)
            return ("set", ("initial", "time"), t + draw.choice((0.0, 1e-9, -1e-9, 1.0)))
        if k == 5 and events:  # a constraint at a burn epoch, given as a time
            name, t = draw.choice(events)
            return ("append", ("constraint",), {"time": t + draw.choice((0.0, 0.0, 1e-9, -1e-9)),
                                               draw.choice(("x", "y", "z", "xdot", "zdot", "zddot")): 0.0})
        if k == 6:  # absolute time of a burn: huge / tiny
            return ("offset", ("burn",), i, "seconds", draw.choice((1e300, 1e15, period * 1e-12, 5e-324)))
        return ("set", ("initial", "time"), draw.choice((0.0, -1e300, 1e300, 1e15, -5400.0, math.nan)))
    if fam == "constraint":
        k = draw.integer(0, 4)
        if k == 0 and events:
            name, _ = draw.choice(events)
            key = draw.choice(("x", "y", "z", "xdot", "ydot", "zdot", "xddot", "yddot", "zddot", "elevation",
                               "elevation_deg"))
            val = draw.choice((0.0, 1.0, -1e4, 1e8, 1e-300, 90.0, -90.0, 180.0, math.pi / 2, 1e300))
            return ("append", ("constraint",), {"at": name, key: val})
        if k == 1:
            return ("dup", ("constraint",), draw.integer(0, 20))
        if k == 2:
            return ("del", ("constraint", draw.integer(0, 5)))
        if k == 3:
            return ("set", ("constraint", draw.integer(0, 5), draw.choice(("elevation_deg", "elevation"))),
                    draw.choice((0.0, 90.0, -90.0, 180.0, math.pi, 1e-12, 45.0)))
        return ("append", ("constraint",), {"time": draw.choice((0.0, 1.0, 1e6, 1e300, -1.0)), "x": 0.0})
    if fam == "structure":
        k = draw.integer(0, 4)
        tables = [k_ for k_, v in d.items() if isinstance(v, (dict, list))] or ["target"]
        if k == 0:
            return ("del", (draw.choice(tables),))
        if k == 1:
            return ("dup", ("burn",), draw.integer(0, 20))
        if k == 2:
            path, _ = draw.choice(_leaf_paths(d) or [(("name",), "")])
            return ("set", path[:-1] + ("bogus_" + str(path[-1]),), 1.0)
        if k == 3:
            return ("set", (draw.choice(tables),), draw.choice((1.0, "x", [], {}, [{}], [1, 2])))
        return ("del", ("burn", draw.integer(0, nb - 1)))
    if fam == "target":
        k = draw.integer(0, 3)
        if k == 0:
            return ("set", ("target",), {"period": draw.choice((1e-9, 1.0, 60.0, 5400.0 * 1e3, 1e300, 5e-324))})
        if k == 1:
            return ("set", ("target",), {"mean_motion": draw.choice((1e-300, 1e-9, 0.00113, 1.0, 1e3, 7.0))})
        if k == 2:
            return ("set", ("target",), {"altitude": draw.choice((0.0, 1.0, 99.0, 1e5, 4e5, 4e8, -7e6, 1e300)),
                                         "body": draw.choice(("earth", "earth", "mars", 1))})
        return ("set", ("target",), {"period": 5400.0, "mean_motion": 0.00113})
    if fam == "unit":
        return ("set", ("length_unit",), draw.choice(("m", "km", "ft", "nmi", "mm", "", 1, "FT")))
    if fam == "path":
        k = draw.integer(0, 2)
        where: dict
        if events and draw.chance(0.6):
            a = draw.choice(events)
            b = draw.choice(events)
            where = {"at": a[0]} if draw.chance(0.4) else {"from": a[0], "to": b[0]}
            if "from" in where and draw.chance(0.3):
                where["samples"] = draw.choice((2, 3, 1, 0, 10**6, 10**12))
        else:
            t = events[-1][1] if events else 0.0
            where = {"time": t * draw.choice((0.5, 1.0, 1.0000000001, 2.0))}
        if k == 0:
            kind = {"cone": {"axis": draw.choice(([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [-1.0, 0, 0], [0.0, 0.0, 0.0],
                                                  [1e-300, 0.0, 0.0])),
                             "half_angle_deg": draw.choice((8.0, 45.0, 89.999, 1e-9, 0.0, 90.0))}}
        elif k == 1:
            kind = {"keep_out": {"normal": draw.choice(([0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [1e-300, 0.0, 0.0])),
                                 "offset": draw.choice((-6e4, 0.0, 1e300, -1e300, 1e4))}}
        else:
            lo = draw.choice((-1e7, -500.0, 0.0, 1e300))
            hi = draw.choice((1e7, 500.0, 0.0, -1e300))
            kind = {"box": {"min": [lo, lo, lo], "max": [hi, hi, hi]}}
        return ("append", ("path",), {**where, **kind})
    if fam == "grid":
        names = [n for n, _ in events] or ["NC"]
        i = draw.integer(0, len(names) - 1)
        j = draw.integer(min(i + 1, len(names) - 1), len(names) - 1) if draw.chance(0.8) else draw.integer(0, i)
        g = {"start": names[i], "end": names[j],
             "count": draw.choice((1, 2, 3, 10, 60, 1000, 0, -1, 10**6, 10**9))}
        if draw.chance(0.3):
            g["max_dv"] = draw.choice((1e-9, 1.0, 20.0, 0.0))
        if draw.chance(0.2):
            g["include_endpoints"] = False
        if draw.chance(0.2):
            g["components"] = draw.choice((["x"], ["y"], [], ["x", "x"]))
        return ("set", ("grid",), g)
    if fam == "caps":
        i = draw.integer(0, nb - 1)
        if draw.chance(0.5):
            return ("set", ("burn", i, "max_dv"), draw.choice((1e-9, 1.0, 4.4, 1e300, 0.0, -1.0)))
        lo, hi = draw.choice(((0.0, 0.0), (-1e-9, 1e-9), (0.0, 15.0), (5.0, -5.0), (-1e300, 1e300)))
        return ("set", ("burn", i, "bounds"), {"x": [lo, hi]})
    if fam == "dispersion":
        k = draw.integer(0, 3)
        if k == 0:
            s = draw.choice((0.0, 1.0, 1e3, 1e300, -1.0, 1e-300, 1e9))
            return ("set", ("dispersion",), {"sigma": [s, 1000.0, 1000.0, 1.0, 1.0, draw.choice((1.0, s))],
                                             "seed": 1, "samples": 10})
        if k == 1:
            a = draw.choice((1.0, 1e6, 1e300, 0.0))
            off = draw.choice((0.0, 0.3, a, 2 * a))
            C = [[a if i == j else 0.0 for j in range(6)] for i in range(6)]
            C[0][1] = off
            C[1][0] = off if draw.chance(0.7) else 0.0
            return ("set", ("dispersion",), {"covariance": C})
        if k == 2:
            return ("set", ("dispersion", draw.choice(("seed", "samples"))),
                    draw.choice((0, 1, -1, 2**63, 10**30, 1.5, "1")))
        return ("set", ("dispersion",), {"sigma": [1.0] * 6, "covariance": [[1.0] * 6] * 6})
    # glide
    key = draw.choice(("theta_deg", "theta", "r0", "rdot0", "rf", "rdotf", "duration", "offset",
                       "guidance_interval", "qp_steps"))
    vals = {
        "theta_deg": (0.0, 90.0, -90.0, 180.0, -180.0, 1e-10, 45.0, 179.9999999, 1e-300, 200.0),
        "theta": (0.0, math.pi / 2, math.pi, -math.pi, 1e-13, 3.2),
        "r0": (250.0, 15.0, 0.0, 1e-9, 1e6, 1e9, -1.0, 1e300),
        "rdot0": (0.0, -0.1, 0.1, -1e3, 1e300),
        "rf": (0.0, 15.0, 250.0, 300.0, -1.0, 1e-12),
        "rdotf": (-0.1, 0.0, 0.1, -1e-12, -1e3, -1e300),
        "duration": (1e-9, 1e-3, 1.0, 1e5, 1e7, 1e300, 0.0, -1.0),
        "offset": ([0.0, 0.0], [1.5, 1.5], [0.0, 1e6], [0.0], [1e300, 0.0]),
        "guidance_interval": (1e-9, 1e-3, 10.0, 1e4, 0.0, -1.0, 1e300),
        "qp_steps": (0, 1, 2, 3, 10, 10**6, 10**9, 2**63, 1.5),
    }[key]
    if draw.chance(0.15):
        return ("del", ("glideslope", key))
    return ("set", ("glideslope", key), draw.choice(vals))


# ---------------------------------------------------------------------------------------- options


def gen_options(draw: Draw, command: str, cheap: bool, base_has_dispersion: bool = True) -> list[str]:
    """Command-line options of a case (argparse-valid, semantically anything)."""
    o: list[str] = []
    if command == "solve":
        m = draw.choice(("exact", "exact", "exact", "min-fuel", "min-fuel", "min-energy", "min-fuel-l1", "min-energy"))
        o += ["--method", m]
        if m != "exact" and draw.chance(0.15):
            o += ["--solver", draw.choice(("CLARABEL", "ECOS", "SCS", "OSQP", "clarabel", "NOPE"))]
        if not draw.chance(0.15):
            o.append("--json")
    elif command == "verify":
        o += ["--method", draw.choice(("exact", "exact", "exact", "min-fuel"))]
        if draw.chance(0.5):
            o.append("--iterate")
            if draw.chance(0.2):
                o += ["--jacobian", "fd"]
            if draw.chance(0.3):
                o += ["--tol", draw.choice(("1e-3", "0", "-1", "1e-300", "1e300", "nan", "inf", "1e-12"))]
            if draw.chance(0.3):
                o += ["--max-iter", draw.choice(("0", "1", "5", "1000", "-1", str(10**12)))]
        if draw.chance(0.2):
            o += ["--frame", "rectilinear"]
        if draw.chance(0.1):
            o += ["--acceleration", "truth"]
        if not draw.chance(0.15):
            o.append("--json")
    elif command == "glideslope":
        if draw.chance(0.3):
            o += ["--steps", draw.choice(("1", "2", "3", "10", "50", "0", "-5", "5000") +
                                         (() if cheap else ("100000", "10000000")))]
        if draw.chance(0.2):
            o += ["--solver", draw.choice(("clarabel", "osqp", "cvxpy", "OSQP", "nope"))]
        if not cheap and draw.chance(0.12):
            o.append("--simulate")
        if not draw.chance(0.15):
            o.append("--json")
    elif command == "sweep":
        o += ["--samples", str(draw.choice((1, 2, 3, 5, 10, 20, 20, 0, -1)))]
        if draw.chance(0.5 if base_has_dispersion else 0.85):
            if draw.chance(0.5):  # sane, in the scenario's unit
                s = [draw.choice(("0", "1", "100", "1000")) for _ in range(3)] + \
                    [draw.choice(("0", "0.1", "1")) for _ in range(3)]
            else:
                s = [draw.choice(("0", "1", "1000", "1e300", "-1", "1e-300", "nan", "inf", "1e9")) for _ in range(6)]
            o += ["--sigma", *s]
        if draw.chance(0.2):
            o += ["--seed", draw.choice(("0", "-1", str(2**70), "7"))]
        if draw.chance(0.25):
            o += ["--method", draw.choice(("min-fuel", "min-fuel", "min-energy", "min-fuel-l1"))]
        if draw.chance(0.15):
            o += ["--chunk-size", draw.choice(("1", "3", "0", "-1"))]
        if not cheap and draw.chance(0.03):
            o += ["--workers", "2"]
        o.append("-q")
        if not draw.chance(0.15):
            o.append("--json")
    elif command == "compare":
        if draw.chance(0.5):
            o += ["--method", draw.choice(("exact", "min-fuel", "min-fuel-l1", "min-energy", "glideslope"))]
        if draw.chance(0.2):
            o += ["--steps", draw.choice(("2", "10", "0", "-1", "500"))]
        if cheap or draw.chance(0.6):
            o += ["--solver", draw.choice(("CLARABEL", "cvxpy:CLARABEL", "qpsolvers:osqp", "ECOS", "nope"))]
        o.append("--quiet" if draw.chance(0.1) else "--json")
    return o


#: Stands for the case's scratch folder in output options (replaced when the case runs).
TMP = "@TMP@"
OUTPUT_NAMES = ("out.png", "out.svg", "out.pdf", "out.txt", "no-such-dir/out.png", "", "adir.toml", "out")


def gen_outputs(draw: Draw, command: str) -> list[str]:
    """Output options (figures, reports, saved samples), valid or not; costly, so only in campaigns."""
    o: list[str] = []
    if command in ("solve", "verify", "glideslope", "sweep", "compare") and draw.chance(0.5):
        o += ["--plot", f"{TMP}/{draw.choice(OUTPUT_NAMES)}"]
    if command == "solve" and draw.chance(0.4):
        o += ["--report", f"{TMP}/{draw.choice(('report.md', 'report.html', 'report.png', 'nodir/r.md'))}"]
    if command == "sweep" and draw.chance(0.4):
        o += ["--save", f"{TMP}/{draw.choice(('s.npz', 's.parquet', 's.csv', 'nodir/s.npz', 's'))}"]
    return o


def gen_case(draw: Draw, *, cheap: bool = False, command: str | None = None) -> Case:
    """A case: a subcommand, a bundled scenario, 0–4 mutations, options."""
    if command is None:
        command = draw.choice(("solve",) * 7 + ("verify",) * 3 + ("glideslope",) * 3 + ("sweep",) * 4
                              + ("compare",) * 2 + ("problems",))
    if command == "glideslope" or (command == "compare" and draw.chance(0.3)):
        base = draw.choice(GLIDE_BASES + (PLAN_BASES[0],))
    elif command == "sweep":
        base = draw.choice(("dannemiller-dispersed", "dannemiller-dispersed", "dannemiller-numerical-example",
                            "dannemiller-overactuated", "dannemiller-simple-two-burn"))
    else:
        base = draw.choice(PLAN_BASES)
    case = Case(command=command, base=base)
    d = case.scenario_dict()
    for _ in range(draw.integer(0, 4)):
        m = gen_mutation(draw, d)
        case.mutations.append(m)
        apply_mutation(d, m)
    if draw.chance(0.04):
        kind = draw.choice(("empty", "truncate", "bom", "nul", "latin1", "dupline", "deep", "huge"))
        arg = {"deep": draw.choice((10, 1000, 100000)), "huge": draw.choice((10, 2 * 10**6))}.get(kind,
                                                                                                  draw.uniform(0, 1))
        case.raw = (kind, arg)
    if draw.chance(0.01):
        case.file = draw.choice(("missing", "directory"))
    case.options = gen_options(draw, command, cheap, "dispersion" in d)
    if not cheap and draw.chance(0.06):
        case.options += gen_outputs(draw, command)
    return case
