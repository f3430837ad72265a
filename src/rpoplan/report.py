"""Short plan reports in Markdown or HTML: scenario, burns, residuals and the figure."""

from __future__ import annotations

import base64
import html
import math
import os
from pathlib import Path

from ._errors import OutputPathError
from ._format import sig
from ._outputs import atomic_path, check_output_path

__all__ = ["write_report", "check_report_path", "REPORT_FORMATS"]

REPORT_FORMATS = (".md", ".html", ".htm")


def check_report_path(path, figure=None) -> Path:
    """Check a report name before any work; return it.

    A Markdown report links the ``figure`` the same command writes (``--plot``)
    or, without one, a PNG it writes beside itself (``<stem>.png``): that file
    may be replaced only if rpoplan wrote it (a figure of an earlier run); an
    HTML report embeds its figure and writes nothing else.

    Parameters
    ----------
    path : str or os.PathLike
        The report, ``.md`` or ``.html``.
    figure : str or os.PathLike, optional
        The figure the same command writes (``--plot``).

    Returns
    -------
    path : pathlib.Path
        ``path``, checked by :func:`rpoplan._outputs.check_output_path`.

    Raises
    ------
    OutputPathError
        ``path`` cannot take a report, or (without ``figure``) the Markdown
        report's ``<stem>.png`` exists and was not written by rpoplan.
    """
    from .plotting import written_by_rpoplan

    p = check_output_path(path, REPORT_FORMATS, "a report")
    if p.suffix.lower() == ".md" and figure is None:
        fig = p.with_suffix(".png")
        same = figure is not None and Path(figure).resolve() == fig.resolve()
        if fig.exists() and not same and not written_by_rpoplan(fig):
            raise OutputPathError(
                f"the Markdown report {str(p)!r} links its figure as {str(fig)!r}, which exists and was not written"
                " by rpoplan; move it, or write an HTML report (it embeds the figure)", path=str(p))
    return p


def _rows(plan):
    u = plan.scenario.length_unit
    burns = [["burn", "time [s]", f"Δv_x [{u}/s]", f"Δv_y [{u}/s]", f"Δv_z [{u}/s]", f"‖Δv‖ [{u}/s]"]]
    for b in plan.burns:
        burns.append([b.name, f"{b.time:.2f}", *(sig(v) for v in b.dv), sig(b.magnitude)])
    burns.append(["**total**", "", "", "", "", f"**{sig(plan.total_dv)}**"])
    cons = [["constraint", "target", "achieved", "residual", "unit"]]
    for c in plan.constraints:
        cons.append([c.label, sig(c.target), sig(c.achieved), f"{c.residual + 0.0:.2e}", c.unit])
    paths = [["path constraint", "from [s]", "to [s]", f"worst margin [{u}]", "at [s]", "proven"]]
    for c in plan.info.get("path", ()):
        paths.append([c.label, f"{c.interval[0]:.2f}", f"{c.interval[1]:.2f}", sig(c.margin), f"{c.time:.2f}",
                      "yes" if c.proven else "no"])
    return burns, cons, paths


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


def write_report(plan, path, *, figure=None) -> Path:
    """Write a report of ``plan`` to ``path`` (``.md`` or ``.html``), atomically.

    ``figure``: the figure the caller has written already (``--plot``); the
    report uses it rather than drawing the same figure again.  The Markdown
    report links it (else a PNG it writes beside itself, ``<stem>.png``, see
    :func:`check_report_path`); the HTML report embeds it (a PNG or SVG as
    it is, a PDF figure is drawn again as PNG), so it is a single file.

    Parameters
    ----------
    plan : Plan
    path : str or os.PathLike
        The report, ``.md`` or ``.html``.
    figure : str or os.PathLike, optional
        The figure the caller has written (``--plot``).

    Returns
    -------
    path : pathlib.Path
        The report written (for Markdown without ``figure``, ``<stem>.png`` beside it).

    Raises
    ------
    OutputPathError
        As for :func:`check_report_path` (checked before any work).
    """
    from . import plotting

    p = check_report_path(path, figure)
    kind = p.suffix.lower()
    sc = plan.scenario
    burns, cons, paths = _rows(plan)
    facts = [
        ("scenario", sc.name),
        ("file", sc.source or "—"),
        ("method", plan.method + (f" ({plan.solver}, {plan.status})" if plan.solver else "")),
        ("length unit", sc.length_unit),
        ("target orbit", f"period {sc.target.period:.1f} s, ω = {sc.omega:.6e} rad/s"),
        ("initial state", f"t0 = {sc.t0:g} s, s0 = [{', '.join(sig(v) for v in sc.s0)}]"),
        ("largest |residual| per unit", ", ".join(f"{v:.2e} {k}" for k, v in plan.max_residuals.items()) or "—"),
    ]
    ca = plan.closest_approach
    facts.append(("closest approach", f"{sig(ca.range)} {sc.length_unit} at t = {ca.time:.2f} s"
                  + ("" if ca.proven else " (not proven between samples)")))
    for c in plan.info.get("keep_out", ()):
        facts.append((f"keep-out {c.label}", f"{'outside' if c.ok else 'ENTERED'}, margin {sig(c.margin)}"
                      f" {sc.length_unit} at t = {c.time:.2f} s"))
    if plan.info.get("safety") is not None:
        facts.append(("passive safety", plan.info["safety"].verdict(sc.length_unit)))
    if plan.info.get("condition_number") is not None:
        facts.append(("physical condition number of B", f"{plan.info['condition_number']:.3g}"))
    if plan.objective is not None and math.isfinite(plan.objective):
        facts.append(("objective", sig(plan.objective)))
    if kind == ".md":
        if figure is not None:
            fig_path = Path(figure)
            try:
                link = os.path.relpath(fig_path.resolve(), p.resolve().parent)
            except ValueError:  # another drive
                link = str(fig_path.resolve())
        else:
            fig_path = p.with_suffix(".png")
            plotting.plot_plan(plan, fig_path)
            link = fig_path.name
        text = [f"# {sc.name}", ""]
        if sc.description:
            text += [sc.description, ""]
        text += [f"- **{k}**: {v}" for k, v in facts]
        text += ["", "## Burns", "", _md_table(burns), "", "## Constraints", "", _md_table(cons), ""]
        if len(paths) > 1:
            text += ["## Path constraints", "", _md_table(paths), ""]
        text += ["## Trajectory", "", f"![trajectory]({Path(link).as_posix()})", ""]
        body = "\n".join(text)
    else:
        suffix = Path(figure).suffix.lower() if figure is not None else ""
        if suffix in (".png", ".svg"):
            mime = "image/png" if suffix == ".png" else "image/svg+xml"
            raw = Path(figure).read_bytes()
        else:
            mime, raw = "image/png", plotting.figure_bytes(plotting.plot_plan(plan))
        img = base64.b64encode(raw).decode("ascii")
        items = "".join(f"<li><b>{html.escape(k)}</b>: {html.escape(str(v))}</li>" for k, v in facts)
        body = (
            "<!doctype html><html><head><meta charset='utf-8'>"
            f"<title>{html.escape(sc.name)}</title>"
            "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}"
            "td,th{padding:2px 10px;text-align:right}table{border-collapse:collapse}"
            "tr:nth-child(even){background:#f4f4f4}</style></head><body>"
            f"<h1>{html.escape(sc.name)}</h1><p>{html.escape(sc.description)}</p><ul>{items}</ul>"
            f"<h2>Burns</h2>{_html_table(burns)}<h2>Constraints</h2>{_html_table(cons)}"
            + (f"<h2>Path constraints</h2>{_html_table(paths)}" if len(paths) > 1 else "")
            + f"<h2>Trajectory</h2><img alt='trajectory' style='max-width:100%' src='data:{mime};base64,{img}'>"
            "</body></html>"
        )
    with atomic_path(p) as tmp:
        tmp.write_text(body, encoding="utf-8")
    return p
