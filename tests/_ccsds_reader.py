"""A reader of CCSDS OEM and OPM 3.0 KVN files, written from CCSDS 502.0-B-3's tables, for the tests only.

It knows nothing of rpoplan's writer: it splits KVN lines (§7.4: ``KEYWORD = value``, ``COMMENT``
lines, blank lines, at most 254 characters), checks the mandatory keywords of the header (Table 5-2 /
3-1), of each OEM metadata block (Table 5-3) and of the OPM's metadata, state vector, Keplerian
elements, spacecraft parameters and maneuver parameters (Table 3-3), and parses the OEM's ephemeris
data lines (§5.2.4: epoch, X, Y, Z, X_DOT, Y_DOT, Z_DOT[, accelerations]).
"""

from __future__ import annotations

import datetime as dt
import re
from decimal import Decimal

OEM_HEADER = ("CCSDS_OEM_VERS", "CREATION_DATE", "ORIGINATOR")
OEM_META = ("OBJECT_NAME", "OBJECT_ID", "CENTER_NAME", "REF_FRAME", "TIME_SYSTEM", "START_TIME", "STOP_TIME")
OEM_META_OPTIONAL = ("REF_FRAME_EPOCH", "USEABLE_START_TIME", "USEABLE_STOP_TIME", "INTERPOLATION",
                     "INTERPOLATION_DEGREE")
OPM_HEADER = ("CCSDS_OPM_VERS", "CREATION_DATE", "ORIGINATOR")
OPM_META = ("OBJECT_NAME", "OBJECT_ID", "CENTER_NAME", "REF_FRAME", "TIME_SYSTEM")
OPM_STATE = ("EPOCH", "X", "Y", "Z", "X_DOT", "Y_DOT", "Z_DOT")
OPM_KEPLER = ("SEMI_MAJOR_AXIS", "ECCENTRICITY", "INCLINATION", "RA_OF_ASC_NODE", "ARG_OF_PERICENTER", "GM")
OPM_SPACECRAFT = ("MASS", "SOLAR_RAD_AREA", "SOLAR_RAD_COEFF", "DRAG_AREA", "DRAG_COEFF")
OPM_MANEUVER = ("MAN_EPOCH_IGNITION", "MAN_DURATION", "MAN_DELTA_MASS", "MAN_REF_FRAME", "MAN_DV_1", "MAN_DV_2",
                "MAN_DV_3")

_KV = re.compile(r"^([A-Z0-9_]+)\s*=\s*(.*?)\s*$")
_EPOCH = re.compile(r"^(\d{4})-(\d{2})-(\d{2})T(\d{2}):(\d{2}):(\d{2})(\.\d+)?$")


def seconds_from(epoch: dt.datetime, text: str) -> float:
    """A CCSDS UTC epoch (YYYY-MM-DDThh:mm:ss.d…) as seconds after ``epoch``, keeping every decimal."""
    m = _EPOCH.match(text)
    assert m, f"bad epoch {text!r}"
    y, mo, d, h, mi, s = (int(g) for g in m.groups()[:6])
    whole = dt.datetime(y, mo, d, h, mi, s, tzinfo=dt.timezone.utc)
    frac = Decimal(m.group(7) or "0")
    return float(Decimal((whole - epoch).total_seconds()) + frac)


def _lines(text: str):
    for n, raw in enumerate(text.splitlines(), 1):
        assert len(raw) <= 254, f"line {n} has {len(raw)} characters"
        line = raw.strip()
        if not line or line.startswith("COMMENT"):
            continue
        yield n, line


def read_oem(text: str) -> dict:
    """{'header': {...}, 'segments': [{'meta': {...}, 'lines': [(epoch text, [6 floats])]}]}."""
    header, segments, state = {}, [], "header"
    for n, line in _lines(text):
        if line == "META_START":
            assert state in ("header", "data"), f"line {n}: META_START out of place"
            segments.append({"meta": {}, "lines": []})
            state = "meta"
            continue
        if line == "META_STOP":
            assert state == "meta", f"line {n}: META_STOP without META_START"
            state = "data"
            continue
        if state in ("header", "meta"):
            m = _KV.match(line)
            assert m, f"line {n}: not KEYWORD = value: {line!r}"
            d = header if state == "header" else segments[-1]["meta"]
            assert m.group(1) not in d, f"line {n}: {m.group(1)} twice"
            d[m.group(1)] = m.group(2)
            continue
        f = line.split()
        assert len(f) in (7, 10), f"line {n}: an ephemeris line has 7 or 10 fields, got {len(f)}"
        segments[-1]["lines"].append((f[0], [float(x) for x in f[1:7]]))
    assert list(header)[0] == "CCSDS_OEM_VERS", "the header must start with CCSDS_OEM_VERS"
    for k in OEM_HEADER:
        assert k in header, f"header lacks {k}"
    for s in segments:
        for k in OEM_META:
            assert k in s["meta"], f"segment lacks {k}"
        for k in s["meta"]:
            assert k in OEM_META + OEM_META_OPTIONAL, f"unknown metadata keyword {k}"
        assert s["lines"], "a segment without ephemeris lines"
        assert s["lines"][0][0] == s["meta"]["START_TIME"] and s["lines"][-1][0] == s["meta"]["STOP_TIME"]
    return {"header": header, "segments": segments}


def read_opm(text: str) -> dict:
    """{'fields': {...} (single keywords), 'maneuvers': [{...}]}: the maneuver groups in order."""
    fields, mans = {}, []
    for n, line in _lines(text):
        m = _KV.match(line)
        assert m, f"line {n}: not KEYWORD = value: {line!r}"
        k, v = m.groups()
        if k.startswith("MAN_"):
            if k == "MAN_EPOCH_IGNITION":
                mans.append({})
            assert mans, f"line {n}: {k} before MAN_EPOCH_IGNITION"
            assert k not in mans[-1], f"line {n}: {k} twice in one maneuver"
            mans[-1][k] = v
        else:
            assert k not in fields, f"line {n}: {k} twice"
            fields[k] = v
    assert list(fields)[0] == "CCSDS_OPM_VERS"
    for k in OPM_HEADER + OPM_META + OPM_STATE:
        assert k in fields, f"OPM lacks {k}"
    if any(k in fields for k in OPM_KEPLER):
        for k in OPM_KEPLER:
            assert k in fields, f"Keplerian elements lack {k}"
        assert "TRUE_ANOMALY" in fields or "MEAN_ANOMALY" in fields
    if mans:
        for k in OPM_SPACECRAFT:
            assert k in fields, f"an OPM with maneuvers needs {k}"
    for man in mans:
        assert tuple(man) == OPM_MANEUVER, f"maneuver keywords {tuple(man)}"
        assert float(man["MAN_DELTA_MASS"]) <= 0.0
    return {"fields": fields, "maneuvers": mans}
