"""Run the CLI in-process with a time bound and judge the outcome independently of rpoplan.

The oracles re-read the scenario text with ``tomllib`` and compute what they need
themselves: ω from ``[target]`` (WGS 84 μ and R, written here again), the event
times from ``time`` / ``after`` + offset, and the states at every constraint epoch
by propagating the printed burns through ``scipy.linalg.expm`` of the CW system
matrix (never ``rpoplan.assemble`` or ``cw_stm``).

Bounds used (documented in docs/fuzzing.md):

* constraint residual ≤ tol · (the size of the terms + the physical scale): x(t)
  is the sum of the terms Φ(t − t0) s0 and Φ(t − t_j)(0, Δv_j), the size of a row
  c·x(t) is |c|·Σ|term| + |target|, and the physical scale is the problem's
  length L (the largest of ‖r0‖, ‖v0‖/ω, the position targets, the velocity
  targets/ω, the acceleration targets/ω², ‖Δv‖/ω) times ω^k for a row of
  k-th derivatives; tol = 1e-9 for the exact method and 1e-6 for the convex ones
  (their accepted equality residual);
* every burn ‖Δv‖ ≤ ωR/4 (R = (μ/ω²)^⅓ in the scenario's unit): a larger burn
  leaves a relative speed above ωR/8 before or after it, far outside the linear
  model;
* caps, bounds and path constraints met to the same relative tolerance.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import signal
import sys
import tempfile
import time
import tomllib
import traceback
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import expm

from .gen import MU_EARTH, TMP, UNITS, Case, omega_of

TOL_EXACT = 1e-9
TOL_CONVEX = 1e-6
DV_FRACTION = 0.25  # largest burn, as a share of the orbital speed ωR
PATH_SAMPLES = 200  # dense samples per interval path constraint


class CaseTimeout(BaseException):
    """Raised in the main thread when a case runs past its time bound (BaseException: not swallowed)."""


@dataclass
class Run:
    code: int | None
    stdout: str
    stderr: str
    elapsed: float
    exc: BaseException | None = None
    tb: list = field(default_factory=list)
    timed_out: bool = False


def _alarm(signum, frame):
    raise CaseTimeout()


def run_cli(argv: list[str], timeout: float) -> Run:
    """``rpoplan.cli.main(argv)`` with stdout/stderr captured at the file-descriptor level and a time bound."""
    from rpoplan.cli import main

    out_py, err_py = io.StringIO(), io.StringIO()
    code, exc, tb, timed_out = None, None, [], False
    with tempfile.TemporaryFile() as f1, tempfile.TemporaryFile() as f2:
        for s in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                s.flush()
        saved = os.dup(1), os.dup(2)
        os.dup2(f1.fileno(), 1)
        os.dup2(f2.fileno(), 2)
        old = signal.signal(signal.SIGALRM, _alarm)
        t = time.perf_counter()
        try:
            signal.setitimer(signal.ITIMER_REAL, timeout)
            with contextlib.redirect_stdout(out_py), contextlib.redirect_stderr(err_py):
                code = main(argv)
        except CaseTimeout:
            timed_out = True
        except BaseException as e:  # noqa: BLE001 - anything escaping main is a finding
            exc, tb = e, traceback.extract_tb(e.__traceback__)
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, old)
            elapsed = time.perf_counter() - t
            for st in (sys.stdout, sys.stderr, sys.__stdout__, sys.__stderr__):
                with contextlib.suppress(Exception):
                    st.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
        f1.seek(0)
        f2.seek(0)
        fd_out = f1.read().decode(errors="replace")
        fd_err = f2.read().decode(errors="replace")
    return Run(code, out_py.getvalue() + fd_out, err_py.getvalue() + fd_err, elapsed, exc, tb, timed_out)


# ------------------------------------------------------------------------------------------ verdicts
@dataclass
class Verdict:
    outcome: str  # ok | error | disagree | fail
    signature: str = ""
    detail: str = ""


class OracleFailure(Exception):
    def __init__(self, name: str, detail: str):
        super().__init__(f"{name}: {detail}")
        self.name, self.detail = name, detail


def _fail(name, detail):
    raise OracleFailure(name, detail)


_UNCLEAR = re.compile(
    r"Traceback|object at 0x|<class |NoneType|unsupported operand|not subscriptable|has no attribute|"
    r"index out of range|invalid literal|could not convert|division by zero|math domain error|unhashable|"
    r"positional argument|unexpected keyword|not iterable|cannot be interpreted|overflow encountered|"
    r"invalid value encountered|out of bounds|must be real number|referenced before assignment|"
    r"^\w+(Error|Exception): ")
#: A field named by the library's keyword where the user typed an option (--tol, --steps, …).
_BARE_FIELD = re.compile(r"^(?:\S*: )?(tol|max_iter|qp_steps|chunk_size|seed|workers|samples|steps|time_limit|"
                         r"max_failure_rate|dask|fd_step|method|solver|frame|jacobian|acceleration): ")
_NONFINITE_TEXT = re.compile(r"(?<![A-Za-z])([-+]?nan|[-+]?inf)(?![A-Za-z])", re.I)


def _where(tb) -> str:
    """Innermost frame inside rpoplan (else the innermost frame)."""
    frames = [f for f in tb if "/rpoplan/" in f.filename] or list(tb)
    if not frames:
        return "?"
    f = frames[-1]
    return f"{os.path.basename(f.filename)}:{f.name}"


def _strict_json(text: str):
    def bad(c):
        raise ValueError(f"non-finite number {c} in the JSON")

    return json.loads(text, parse_constant=bad)


def judge(case: Case, run: Run, text: bytes, *, tmp: str = "") -> Verdict:
    """Classify one run (see module docstring for the oracles)."""
    cmd = case.command
    method = _opt(case.options, "--method") or "exact"
    if run.timed_out:
        return Verdict("fail", f"hang:{cmd}", f"no answer within the bound ({run.elapsed:.1f} s)")
    if run.exc is not None:
        if isinstance(run.exc, SystemExit):
            return Verdict("fail", f"systemexit:{cmd}", f"SystemExit({run.exc.code}) escaped main: {run.stderr[-300:]}")
        return Verdict("fail", f"exception:{type(run.exc).__name__}@{_where(run.tb)}",
                       f"{type(run.exc).__name__}: {run.exc}\n" + "".join(traceback.format_list(run.tb[-4:])))
    if "Traceback" in run.stderr:
        return Verdict("fail", f"traceback-printed:{cmd}", run.stderr[-600:])
    if run.code == 2:
        lines = [ln for ln in run.stderr.splitlines() if ln.strip()]
        # A sweep stopped by its failure budget or time limit prints the statistics of the samples
        # done (a whole report; JSON says "complete": false) and their warnings before the error line.
        report = cmd == "sweep" and _stopped_sweep_report(case, run.stdout)
        extra_ok = report and all(ln.startswith("rpoplan: warning: ") for ln in lines[:-1])
        if not lines or not lines[-1].startswith("rpoplan: error: ") or (len(lines) != 1 and not extra_ok):
            return Verdict("fail", f"stderr-format:{cmd}", run.stderr[-600:])
        if run.stdout.strip() and not report:
            return Verdict("fail", f"stdout-on-error:{cmd}", run.stdout[:300] + "\n--\n" + lines[-1])
        lines = lines[-1:]
        msg = lines[0][len("rpoplan: error: "):]
        if tmp:
            msg = msg.replace(tmp, "")
        m = _UNCLEAR.search(msg)
        if m:
            return Verdict("fail", f"unclear-error:{m.group(0)}:{cmd}", lines[0])
        m = _BARE_FIELD.match(msg)
        if m:
            return Verdict("fail", f"unclear-error:field-{m.group(1)}:{cmd}", lines[0])
        if len(msg) < 25:
            return Verdict("fail", f"unclear-error:short:{cmd}", lines[0])
        return Verdict("error", "", lines[0])
    if run.code == 1 and cmd == "compare":
        return Verdict("disagree", "", run.stdout[-300:])
    if run.code != 0:
        return Verdict("fail", f"exit-{run.code}:{cmd}", run.stderr[-600:])
    # exit 0
    bad = [ln for ln in run.stderr.splitlines() if ln.strip() and not ln.startswith("rpoplan: warning: ")
           and " written to " not in ln]
    if bad:
        return Verdict("fail", f"stderr-noise:{cmd}", "\n".join(bad[:5]))
    try:
        _oracle_ok(case, run, text, method)
    except OracleFailure as f:
        return Verdict("fail", f"oracle:{f.name}:{cmd}:{method}", f.detail)
    except Exception as e:  # noqa: BLE001 - the oracle met something it did not expect: look at it
        return Verdict("fail", f"oracle-crash:{type(e).__name__}:{cmd}",
                       f"{type(e).__name__}: {e}\n" + "".join(traceback.format_exception(e)[-3:]))
    return Verdict("ok")


def _stopped_sweep_report(case: Case, stdout: str) -> bool:
    if not stdout.strip():
        return False
    if "--json" not in case.options:
        return "stopped (" in stdout
    try:
        doc = _strict_json(stdout)
    except ValueError:
        return False
    return doc.get("complete") is False and doc.get("stop_reason") is not None


def _opt(options, name):
    if name in options:
        i = options.index(name)
        return options[i + 1] if i + 1 < len(options) else None
    return None


def _oracle_ok(case: Case, run: Run, text: bytes, method: str) -> None:
    cmd = case.command
    js = "--json" in case.options
    if cmd == "problems":
        if len(run.stdout.strip().splitlines()) < 1:
            _fail("problems-empty", run.stdout)
        return
    if ("--quiet" in case.options or "-q" in case.options) and not js:  # -q: nothing on success, every command
        if run.stdout.strip():
            _fail("quiet-not-quiet", run.stdout[:200])
        return
    if not js:
        if not run.stdout.strip():
            _fail("no-output", "exit 0 printed nothing")
        # The output echoes the scenario's own name (which may be "nan"): blank it out, keep every table line.
        out = run.stdout
        try:
            name = tomllib.loads(text.decode("utf-8-sig")).get("name")
        except (ValueError, UnicodeDecodeError):
            name = None
        if isinstance(name, str) and name:
            out = out.replace(name, " " * len(name))
        m = _NONFINITE_TEXT.search(out)
        if m:
            i = m.start()
            _fail("nonfinite-table", run.stdout[max(0, i - 200): i + 50])
        return
    try:
        doc = _strict_json(run.stdout)
    except ValueError as e:
        _fail("bad-json", f"{e}: {run.stdout[:300]}")
    d = tomllib.loads(text.decode("utf-8-sig"))
    if cmd == "solve":
        check_plan(d, doc["burns"], method)
    elif cmd == "verify":
        check_verify(d, doc, case, method)
    elif cmd == "glideslope":
        check_glideslope(d, doc)
    elif cmd == "sweep":
        check_sweep(d, doc)
    elif cmd == "compare":
        if not doc.get("all_agree"):
            _fail("compare-exit0-disagree", "exit 0 but all_agree is false")


# --------------------------------------------------------------------------------- CW propagation
def cw_matrix(w: float) -> np.ndarray:
    """ẋ = A x for x = (r, v): ẍ = 2ωż, ÿ = −ω²y, z̈ = 3ω²z − 2ωẋ."""
    A = np.zeros((6, 6))
    A[0:3, 3:6] = np.eye(3)
    A[3, 5] = 2 * w
    A[4, 1] = -w * w
    A[5, 2] = 3 * w * w
    A[5, 3] = -2 * w
    return A


def _when(v, events):
    return events[v] if isinstance(v, str) else float(v)


def _event_times(d: dict, w: float) -> dict[str, float]:
    period = 2 * math.pi / w
    out: dict[str, float] = {}
    for b in d.get("burn", []):
        if "time" in b:
            t = float(b["time"])
        else:
            off = next(k for k in ("seconds", "revolutions", "degrees") if k in b)
            t = out[b["after"]] + float(b[off]) * {"seconds": 1.0, "revolutions": period,
                                                   "degrees": period / 360.0}[off]
        out[b["name"]] = t
    return out


def _radius(w: float, unit: str) -> float:
    return (MU_EARTH / w**2) ** (1 / 3) / UNITS[unit]


def check_plan(d: dict, burns: list[dict], method: str) -> None:
    """The printed burns meet every constraint, cap, bound and path constraint of the scenario file."""
    unit = d.get("length_unit", "m")
    w = omega_of(d)
    if not (w and math.isfinite(w) and w > 0):
        _fail("omega", f"exit 0 with ω = {w}")
    tol = TOL_EXACT if method == "exact" else TOL_CONVEX
    t0 = float(d.get("initial", {}).get("time", 0.0))
    s0 = np.array(d["initial"]["state"], dtype=float)
    events = _event_times(d, w)
    named = {b["name"]: b for b in d.get("burn", [])}
    grid = d.get("grid")
    grid_comps = set(grid.get("components", ["x", "y", "z"])) if isinstance(grid, dict) else set()
    vmax = DV_FRACTION * w * _radius(w, unit)
    span = max([abs(t) for t in events.values()] + [abs(t0), 2 * math.pi / w])
    seen = set()
    plan = []
    # caps and bounds are met to tol of the plan's largest burn (solvers stop at a feasibility tolerance)
    vscale = max([float(np.linalg.norm(b["dv"])) for b in burns] + [0.0])
    for b in burns:
        dv = np.array(b["dv"], dtype=float)
        t = float(b["time"])
        if not (np.isfinite(dv).all() and math.isfinite(t)):
            _fail("nonfinite", f"burn {b['name']}: t={t}, dv={dv}")
        mag = float(np.linalg.norm(dv))
        if mag > vmax:
            _fail("dv-bound", f"burn {b['name']} |dv| = {mag:.6g} {unit}/s > ωR/4 = {vmax:.6g}")
        if b["name"] in named:
            seen.add(b["name"])
            nb = named[b["name"]]
            if abs(t - events[b["name"]]) > 1e-9 * span:
                _fail("burn-time", f"{b['name']} at {t!r} s, the file says {events[b['name']]!r} s")
            allowed = set(nb["components"]) | grid_comps
            for a, ax in enumerate("xyz"):
                if ax not in allowed and dv[a] != 0.0:
                    _fail("component", f"{b['name']} fires {ax} ({dv[a]!r}) outside components {nb['components']}")
            cap = nb.get("max_dv")
            if cap is not None and mag > float(cap) + tol * max(float(cap), vscale):
                _fail("max_dv", f"{b['name']} |dv| = {mag!r} > max_dv {cap!r}")
            for ax, (lo, hi) in nb.get("bounds", {}).items():
                a = "xyz".index(ax)
                slack = tol * (abs(lo) + abs(hi) + vscale)
                if not lo - slack <= dv[a] <= hi + slack:
                    _fail("bounds", f"{b['name']}.{ax} = {dv[a]!r} outside [{lo!r}, {hi!r}]")
        else:
            if not isinstance(grid, dict):
                _fail("extra-burn", f"burn {b['name']} is not in the file")
            cap = grid.get("max_dv")
            if cap is not None and mag > float(cap) + tol * max(float(cap), vscale):
                _fail("max_dv", f"grid burn {b['name']} |dv| = {mag!r} > max_dv {cap!r}")
            if t < t0:
                _fail("burn-time", f"grid burn {b['name']} at {t} s before the initial time {t0} s")
        plan.append((t, dv))
    missing = set(named) - seen
    if missing:
        _fail("missing-burn", f"burns {sorted(missing)} are not in the result")

    # epochs to check: constraints and path constraints (post-burn at a burn epoch)
    checks: list[tuple[float, str, object]] = []
    lengths = [np.linalg.norm(s0[:3]), np.linalg.norm(s0[3:]) / w, vscale / w]
    for c in d.get("constraint", []):
        tc = events[c["at"]] if "at" in c else float(c["time"])
        for k, v in c.items():
            if k not in ("at", "time"):
                checks.append((tc, "c", (k, float(v), f"{k}@{c.get('at', tc)}")))
                if not k.startswith("elevation"):
                    lengths.append(abs(float(v)) / w ** _order(k))
    L = max(lengths)
    for p in d.get("path", []) if isinstance(d.get("path"), list) else [d.get("path")] if d.get("path") else []:
        if "from" in p:
            a, bnd = _when(p["from"], events), _when(p["to"], events)
            for tt in np.linspace(a, bnd, PATH_SAMPLES):
                checks.append((float(tt), "p", p))
        else:
            checks.append((events[p["at"]] if "at" in p else float(p["time"]), "p", p))
    # every check epoch from the initial state: x(t) = Φ(t − t0) s0 + Σ_{t_j ≤ t} Φ(t − t_j) (0, Δv_j), post-burn
    # at a burn epoch; each term is kept to size the tolerance
    A = cw_matrix(w)
    bt = np.array([t for t, _ in plan])
    bv = np.array([dv for _, dv in plan]).reshape(-1, 3)
    for t, kind, item in checks:
        on = bt <= t
        dts = np.concatenate([[t - t0], t - bt[on]])
        P = expm(A[None] * dts[:, None, None])
        terms = np.concatenate([(P[0] @ s0)[None], np.einsum("kij,kj->ki", P[1:, :, 3:], bv[on])])
        x, sz = terms.sum(axis=0), np.abs(terms).sum(axis=0)
        if kind == "c":
            _check_constraint(x, sz, w, item, tol, L)
        else:
            _check_path(x, sz, item, tol, t, L)


def _order(key: str) -> int:
    """Time derivatives in a constraint quantity (0 position or elevation, 1 velocity, 2 acceleration)."""
    return 2 if key.endswith("ddot") else 1 if key.endswith("dot") else 0


def _check_constraint(x, s, w, c, tol, L):
    key, target, label = c
    keys = ("x", "y", "z", "xdot", "ydot", "zdot")
    if key in keys:
        row = np.eye(6)[keys.index(key)]
    elif key == "xddot":
        row = np.array([0, 0, 0, 0, 0, 2 * w])
    elif key == "yddot":
        row = np.array([0, -w * w, 0, 0, 0, 0])
    elif key == "zddot":
        row = np.array([0, 0, 3 * w * w, -2 * w, 0, 0])
    else:
        th = math.radians(target) if key == "elevation_deg" else target
        row, target = np.array([math.sin(th), 0, math.cos(th), 0, 0, 0]), 0.0
        if math.hypot(x[0], x[2]) <= 1e-12 * (s[0] + s[2]):
            _fail("elevation-undefined", f"{label}: the chaser is at the target (x, z) = ({x[0]!r}, {x[2]!r})")
    val = float(row @ x)
    scale = float(np.abs(row) @ s) + abs(target) + L * w ** _order(key)
    if not math.isfinite(val) or abs(val - target) > tol * scale:
        _fail("constraint", f"{label}: CW re-propagation gives {val!r}, target {target!r}"
                            f" (|miss| {abs(val - target):.3g} > {tol:g} × scale {scale:.3g})")


def _check_path(x, s, p, tol, t, L):
    r, scale = x[:3], float(np.linalg.norm(s[:3])) + L
    if "cone" in p:
        a = np.array(p["cone"]["axis"], dtype=float)
        a = a / np.linalg.norm(a)
        g = np.linalg.norm(r) * math.cos(math.radians(p["cone"]["half_angle_deg"])) - a @ r
        slack = tol * scale
    elif "keep_out" in p:
        n = np.array(p["keep_out"]["normal"], dtype=float)
        nn = np.linalg.norm(n)
        g = float(p["keep_out"]["offset"]) / nn - (n / nn) @ r
        slack = tol * (scale + abs(float(p["keep_out"]["offset"]) / nn))
    else:
        lo = np.array(p["box"].get("min", [-np.inf] * 3), dtype=float)
        hi = np.array(p["box"].get("max", [np.inf] * 3), dtype=float)
        g = float(max(np.max(lo - r), np.max(r - hi)))
        fin = np.concatenate([lo[np.isfinite(lo)], hi[np.isfinite(hi)]])
        slack = tol * (scale + (float(np.max(np.abs(fin))) if fin.size else 0.0))
    if not g <= slack:
        _fail("path", f"{p.get('name', '')} {list(k for k in p if k in ('cone', 'keep_out', 'box'))} at t = {t!r}:"
                      f" violated by {g:.4g} (allowed {slack:.3g}); r = {r}")


# ---------------------------------------------------------------------------------- other commands
def check_verify(d, doc, case, method):
    burns = doc["cw"]["burns"]
    check_plan(d, burns, method)
    if "corrected" in doc:
        unit = d.get("length_unit", "m")
        w = omega_of(d)
        vmax = DV_FRACTION * w * _radius(w, unit)
        hist = doc["scaled_residual_history"]
        if not hist or not hist[-1] <= 1.0:
            _fail("iterate-not-converged", f"exit 0 with max |residual|/tolerance history {hist}")
        mi = _opt(case.options, "--max-iter")
        if mi is not None and doc["iterations"] > int(mi):
            _fail("iterate-budget", f"{doc['iterations']} corrections > --max-iter {mi}")
        tol = doc["tolerance"]
        for m in doc["corrected"]["misses"]:
            if m["label"].split("@")[0] in ("x", "y", "z", "xdot", "ydot", "zdot") and not abs(m["miss"]) <= tol * (1 + 1e-9):
                _fail("iterate-miss", f"{m['label']} misses by {m['miss']!r} > tolerance {tol!r}")
        for b in doc["corrected"]["burns"]:
            if not np.linalg.norm(b["dv"]) <= vmax:
                _fail("dv-bound", f"corrected {b['name']} |dv| = {np.linalg.norm(b['dv']):.6g} > ωR/4 = {vmax:.6g}")


def check_glideslope(d, doc):
    g = d["glideslope"]
    unit = d.get("length_unit", "m")
    k = UNITS[unit]
    w = omega_of(d)
    theta = math.radians(g["theta_deg"]) if "theta_deg" in g else float(g.get("theta", 0.0))
    r0, rf, rdotf = float(g["r0"]) * k, float(g["rf"]) * k, float(g["rdotf"]) * k
    rdot0 = float(g.get("rdot0", 0.0)) * k
    z_off = abs(float(g.get("offset", [0.0, 0.0])[1])) * k
    for law in ("rpop", "optimal"):
        L = doc["laws"][law]
        T = L["duration"]
        if not T > 0:
            _fail("glide-duration", f"{law} duration {T!r}")
        # Continuous thrust: holding the line against the gravity gradient costs at most 3ω²(r0 + |z_off|)
        # per second, closing r0 − rf in T about 2(r0 − rf)/T plus the Coriolis ω(r0 − rf), and the end
        # rates |ṙ0| + |ṙf|; ten times that is absurd (a per-burn ωR/4 does not apply to a T-long law).
        vmax = 10 * (3 * w * w * (r0 + z_off) * T + (r0 - rf) * (2 / T + w) + abs(rdot0) + abs(rdotf))
        if not 0 <= L["total_dv"] <= vmax:
            _fail("dv-bound", f"{law} total dv {L['total_dv']!r} m/s outside [0, {vmax:.4g}] (10 × the approach's"
                              " Δv scale)")
    if abs(math.sin(theta)) < 1e-12:
        exp = (rf - r0) / rdotf
        if abs(doc["laws"]["rpop"]["duration"] - exp) > 1e-9 * exp:
            _fail("glide-vbar-duration", f"RPOP V-bar duration {doc['laws']['rpop']['duration']!r} s, (rf − r0)/ṙf = {exp!r}")
    if "duration" in g and abs(doc["laws"]["optimal"]["duration"] - float(g["duration"])) > 1e-12 * float(g["duration"]):
        _fail("glide-duration", f"optimal duration {doc['laws']['optimal']['duration']!r} s, the file says {g['duration']!r}")
    q = doc["qp"]
    if not abs(q["relative_error"] - q["predicted_error"]) <= q["allowed_deviation"]:
        _fail("qp-crosscheck", f"(J_N − J*)/J* = {q['relative_error']!r}, predicted {q['predicted_error']!r}"
                               f" ± {q['allowed_deviation']!r}")
    for law, sim in doc.get("simulation", {}).items():
        if abs(sim["final_range"] - rf) > 1e-3 * max(r0, rf) + 1e-6:
            _fail("sim-final-range", f"{law}: final range {sim['final_range']!r} m, rf = {rf!r} m")


def check_sweep(d, doc):
    unit = doc["length_unit"]
    w = omega_of(d)
    vmax = DV_FRACTION * w * _radius(w, unit)
    if not 0 <= doc["done"] <= doc["samples"] or not 0 <= doc["failed"] <= doc["done"]:
        _fail("sweep-counts", f"samples {doc['samples']}, done {doc['done']}, failed {doc['failed']}")
    nb = len(doc["burns"])
    for name, s in [*doc["burns"].items(), ("total", doc["total"])]:
        if s["count"] == 0:
            continue
        eps = 1e-12 * abs(s["max"]) + s.get("percentile_error", 0.0)
        if not (0 <= s["min"] <= s["p50"] + eps and s["p50"] <= s["p95"] + eps and s["p95"] <= s["p99"] + eps
                and s["p99"] <= s["max"] + eps and s["min"] - eps <= s["mean"] <= s["max"] + eps
                and (s["std"] >= 0 if s["count"] > 1 else s["std"] in (None, 0.0))):
            _fail("sweep-stats", f"{name}: {s}")
        lim = vmax * (nb if name == "total" else 1)
        if s["max"] > lim:
            _fail("dv-bound", f"sweep {name} max |dv| {s['max']:.6g} {unit}/s > {lim:.6g} (ωR/4 per burn)")


def run_case(case: Case, tmpdir: str, timeout: float) -> tuple[Run, Verdict]:
    """Write the case's scenario into ``tmpdir``, run the CLI on it and judge the outcome."""
    text = case.toml_bytes()
    path = os.path.join(tmpdir, "case.toml")
    if case.file == "missing":
        path = os.path.join(tmpdir, "no-such-file.toml")
    elif case.file == "directory":
        path = os.path.join(tmpdir, "adir.toml")
        os.makedirs(path, exist_ok=True)
    else:
        with open(path, "wb") as fh:
            fh.write(text)
    before = set(os.listdir(tmpdir))
    run = run_cli(case.argv(path, tmpdir), timeout)
    verdict = judge(case, run, text, tmp=tmpdir)
    if verdict.outcome != "fail":
        verdict = _check_outputs(case, run, tmpdir, before) or verdict
    _clean(tmpdir, keep={"case.toml", "adir.toml"})
    return run, verdict


def _outputs(case: Case, tmpdir: str) -> list[str]:
    o = case.options
    return [o[i + 1].replace(TMP, tmpdir) for i, k in enumerate(o[:-1]) if k in ("--plot", "--report", "--save")]


def _check_outputs(case: Case, run: Run, tmpdir: str, before: set) -> Verdict | None:
    """Declared outputs exist after exit 0; nothing else is left in the scratch folder (no temp files)."""
    made = set(os.listdir(tmpdir)) - before
    declared = _outputs(case, tmpdir)
    if run.code == 0:
        for p in declared:
            if os.path.basename(p) and not (os.path.isfile(p) and os.path.getsize(p) > 0):
                return Verdict("fail", f"output-missing:{case.command}", f"exit 0 but {p} was not written")
    allowed = {os.path.basename(p) for p in declared} if run.code in (0, 1) else set()
    # a figure beside a report, the primer figure beside the plan's
    stray = {f for f in made if f not in allowed and not any(f.startswith(os.path.splitext(a)[0]) for a in allowed)}
    if stray:
        return Verdict("fail", f"output-litter:{case.command}:exit-{run.code}", f"left in the folder: {sorted(stray)}")
    return None


def _clean(tmpdir: str, keep: set) -> None:
    import shutil

    for f in os.listdir(tmpdir):
        if f not in keep:
            p = os.path.join(tmpdir, f)
            if os.path.isdir(p) and not os.path.islink(p):
                shutil.rmtree(p, ignore_errors=True)
            else:
                with contextlib.suppress(OSError):
                    os.remove(p)
