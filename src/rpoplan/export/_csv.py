"""A plan as CSV for spreadsheets and pandas: time, UTC, the LVLH state, and Δv events.

One row per sample (``kind = state``), the post-burn state at a burn's epoch; one row per burn
(``kind = burn``) with its name and Δv (the scenario's length unit per second) and the pre-burn
state.  Columns: ``time_s, utc, kind, event, x, y, z, xdot, ydot, zdot, dvx, dvy, dvz`` (units in the
header, ``x_m`` …); ``utc`` is empty without an epoch.
"""

from __future__ import annotations

import csv
import io

from ..orbits._epoch import format_utc
from ..plans._plan import sample_times

__all__ = ["csv_text", "csv_rows", "sample_times"]


def csv_rows(plan, times, states, pre_burn_states) -> list[list]:
    """Rows (times in s, states in the length unit) in time order, a burn's row before its post-burn state."""
    sc = plan.scenario
    ep = sc.epoch
    utc = (lambda t: format_utc(ep, t)) if ep is not None else (lambda t: "")
    rows = []
    burns = list(zip(plan.burns, pre_burn_states))
    j = 0
    for t, s in zip(times, states):
        while j < len(burns) and burns[j][0].time <= t:
            b, sp = burns[j]
            rows.append([b.time, utc(b.time), "burn", b.name, *map(float, sp), *map(float, b.dv)])
            j += 1
        rows.append([float(t), utc(t), "state", "", *map(float, s), "", "", ""])
    return rows


def csv_text(plan, times, states, pre_burn_states, comment: str) -> str:
    """The CSV document (a ``#`` comment line first: scenario, frame and source)."""
    u = plan.scenario.length_unit
    buf = io.StringIO()
    buf.write(f"# {comment}\n")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["time_s", "utc", "kind", "event"] + [f"{k}_{u}" for k in ("x", "y", "z")]
               + [f"{k}_{u}/s" for k in ("xdot", "ydot", "zdot", "dvx", "dvy", "dvz")])
    for r in csv_rows(plan, times, states, pre_burn_states):
        w.writerow([repr(v) if isinstance(v, float) else v for v in r])
    return buf.getvalue()
