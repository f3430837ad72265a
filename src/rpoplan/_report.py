"""Short plan reports in Markdown or HTML: scenario, burns, residuals and the figure."""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path

from ._errors import ScenarioError

__all__ = ["write_report"]


def _rows(plan):
    u = plan.scenario.length_unit
    burns = [["burn", "time [s]", f"Δv_x [{u}/s]", f"Δv_y [{u}/s]", f"Δv_z [{u}/s]", f"‖Δv‖ [{u}/s]"]]
    for b in plan.burns:
        burns.append([b.name, f"{b.time:.2f}", *(f"{v:.4f}" for v in b.dv), f"{b.magnitude:.4f}"])
    burns.append(["**total**", "", "", "", "", f"**{plan.total_dv:.4f}**"])
    cons = [["constraint", "target", "achieved", "residual"]]
    for c in plan.constraints:
        cons.append([c.label, f"{c.target:.6g}", f"{c.achieved:.6g}", f"{c.residual:.2e}"])
    return burns, cons


def _md_table(rows) -> str:
    out = ["| " + " | ".join(rows[0]) + " |", "|" + "---|" * len(rows[0])]
    out += ["| " + " | ".join(r) + " |" for r in rows[1:]]
    return "\n".join(out)


def _html_table(rows) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in rows[0])
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(c.replace('**', ''))}</td>" for c in r) + "</tr>" for r in rows[1:]
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def write_report(plan, path) -> Path:
    """Write a report of ``plan`` to ``path`` (``.md`` or ``.html``).

    The Markdown report links a PNG written beside it (``<stem>.png``); the
    HTML report embeds the figure, so it is a single file.
    """
    from . import plotting

    p = Path(path)
    kind = p.suffix.lower()
    if kind not in (".md", ".html", ".htm"):
        raise ScenarioError(f"cannot write a report to {str(p)!r}: use a name ending in .md or .html", field="--report")
    p.parent.mkdir(parents=True, exist_ok=True)
    sc = plan.scenario
    fig_path = p.with_suffix(".png")
    plotting.plot_plan(plan, fig_path)
    burns, cons = _rows(plan)
    facts = [
        ("scenario", sc.name),
        ("file", sc.source or "—"),
        ("method", plan.method + (f" ({plan.solver}, {plan.status})" if plan.solver else "")),
        ("length unit", sc.length_unit),
        ("target orbit", f"period {sc.target.period:.1f} s, ω = {sc.omega:.6e} rad/s"),
        ("initial state", f"t0 = {sc.t0:g} s, s0 = [{', '.join(f'{v:g}' for v in sc.s0)}]"),
        ("largest |residual|", f"{plan.max_residual:.2e}"),
    ]
    if plan.objective is not None and math.isfinite(plan.objective):
        facts.append(("objective", f"{plan.objective:.6g}"))
    if kind == ".md":
        text = [f"# {sc.name}", ""]
        if sc.description:
            text += [sc.description, ""]
        text += [f"- **{k}**: {v}" for k, v in facts]
        text += ["", "## Burns", "", _md_table(burns), "", "## Constraints", "", _md_table(cons), ""]
        text += ["## Trajectory", "", f"![trajectory]({fig_path.name})", ""]
        p.write_text("\n".join(text), encoding="utf-8")
    else:
        img = base64.b64encode(fig_path.read_bytes()).decode("ascii")
        items = "".join(f"<li><b>{html.escape(k)}</b>: {html.escape(str(v))}</li>" for k, v in facts)
        p.write_text(
            "<!doctype html><html><head><meta charset='utf-8'>"
            f"<title>{html.escape(sc.name)}</title>"
            "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}"
            "td,th{padding:2px 10px;text-align:right}table{border-collapse:collapse}"
            "tr:nth-child(even){background:#f4f4f4}</style></head><body>"
            f"<h1>{html.escape(sc.name)}</h1><p>{html.escape(sc.description)}</p><ul>{items}</ul>"
            f"<h2>Burns</h2>{_html_table(burns)}<h2>Constraints</h2>{_html_table(cons)}"
            f"<h2>Trajectory</h2><img alt='trajectory' style='max-width:100%' src='data:image/png;base64,{img}'>"
            "</body></html>",
            encoding="utf-8",
        )
    return p
