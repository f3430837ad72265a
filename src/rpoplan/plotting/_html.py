"""The interactive viewer: one self-contained HTML page (plotly, an optional extra) of a plan, a verification or a sweep.

The page holds a 3-D LVLH view (x downrange, y, z down: the papers' frame,
drawn with z increasing downward) of the trajectory with the burns, the
constrained states, the path constraints (keep-out boundaries, boxes,
approach cones) and the initial-state dispersion ellipsoid; a time slider
that moves the chaser along it; hover values with units; the Δv table.  A
verification adds the truth-model trajectories and the position error
against time, a sweep the Δv histograms (and its samples' closest approach).  plotly.js is embedded, so the
page needs no network.
"""

from __future__ import annotations

import html
import math
from pathlib import Path

import numpy as np

from .._format import sig
from .._outputs import atomic_path, check_output_path
from ._safety import abort_drifts, zone_surface
from ._data import box_bounds, plan_curves, truth_errors

__all__ = ["HTML_FORMATS", "check_html_path", "viewer_figure", "write_html", "SLIDER_STEPS"]

HTML_FORMATS = (".html", ".htm")

#: Positions of the time slider (the chaser's marker moves along the trajectory).
SLIDER_STEPS = 120


def check_html_path(path) -> Path:
    """``path`` as a Path if the viewer can be written there (before any work), else :class:`OutputPathError`.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    path : pathlib.Path
        ``path``, ending in ``.html`` or ``.htm``, in a writable folder.
    """
    return check_output_path(path, HTML_FORMATS, "an HTML viewer")


def _plotly():
    try:
        import plotly.graph_objects as go
        from plotly.subplots import make_subplots
    except ImportError:
        from .._errors import MissingDependency

        raise MissingDependency("the HTML viewer", "plotly", extra="viewer") from None
    return go, make_subplots


def _kind(result) -> str:
    if hasattr(result, "corrected"):
        return "iteration"
    if hasattr(result, "misses"):
        return "verification"
    if hasattr(result, "stats") and hasattr(result, "burn_names"):
        return "sweep"
    return "plan"


def _plan_of(result, kind, scenario):
    if kind == "iteration":
        return result.cw.plan
    if kind == "verification":
        return result.plan
    if kind == "sweep":
        if scenario is None:
            from .._errors import ScenarioError

            raise ScenarioError("the viewer of a sweep needs its scenario: write_html(result, path, scenario=sc)",
                                field="scenario")
        from .._solve import solve

        return solve(scenario, result.method)
    return result


def _hover(u: str) -> str:
    return (f"t = %{{customdata:.1f}} s<br>x = %{{x:.5g}} {u}<br>y = %{{y:.5g}} {u}<br>z = %{{z:.5g}} {u}"
            "<extra>%{fullData.name}</extra>")


def _path_traces(go, paths, span: float, u: str):
    """Keep-out boundary planes, boxes (edges) and approach cones, clipped to ``span`` about the target."""
    out = []
    for p in paths:
        if p.kind == "keep_out":
            n = np.asarray(p.normal, dtype=float)
            # Two unit vectors in the plane n·r = offset, and the plane's point nearest the target.
            a = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
            a /= np.linalg.norm(a)
            b = np.cross(n, a)
            c = n * p.offset
            corners = np.array([c + span * (i * a + j * b) for i, j in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
            out.append(go.Mesh3d(x=corners[:, 0], y=corners[:, 1], z=corners[:, 2], i=[0, 0], j=[1, 2], k=[2, 3],
                                 color="red", opacity=0.15, name=f"keep-out boundary {p.label}", showlegend=True,
                                 hovertemplate=f"{html.escape(p.label)}: n·r ≥ {sig(p.offset)} {u}<extra></extra>"))
        elif p.kind == "box":
            lo, hi = box_bounds(p.lower, p.upper, span)
            xs, ys, zs = [], [], []
            for e in _box_edges(lo, hi):
                xs += [e[0][0], e[1][0], None]
                ys += [e[0][1], e[1][1], None]
                zs += [e[0][2], e[1][2], None]
            out.append(go.Scatter3d(x=xs, y=ys, z=zs, mode="lines", line=dict(color="purple", width=3, dash="dash"),
                                    name=f"position box {p.label}", hoverinfo="name"))
        elif p.kind == "cone":
            axis = np.asarray(p.axis, dtype=float)
            a = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
            a /= np.linalg.norm(a)
            b = np.cross(axis, a)
            ang = np.linspace(0.0, 2 * math.pi, 33)
            rad = span * math.tan(p.half_angle)
            rim = span * axis + rad * (np.cos(ang)[:, None] * a + np.sin(ang)[:, None] * b)
            pts = np.vstack([[0.0, 0.0, 0.0], rim])
            k = len(rim)
            out.append(go.Mesh3d(x=pts[:, 0], y=pts[:, 1], z=pts[:, 2], i=[0] * (k - 1), j=list(range(1, k)),
                                 k=list(range(2, k + 1)), color="green", opacity=0.15, showlegend=True,
                                 name=f"approach cone {p.label}",
                                 hovertemplate=f"{html.escape(p.label)}: half-angle"
                                               f" {math.degrees(p.half_angle):.3g}°<extra></extra>"))
    return out


def _box_edges(lo, hi):
    c = [np.array([x, y, z]) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    return [(c[i], c[j]) for i in range(8) for j in range(i + 1, 8) if np.count_nonzero(c[i] != c[j]) == 1]


def _ellipsoid(go, center, cov3, u: str, nsig: float = 3.0):
    """The ``nsig``-σ position ellipsoid of a 3 × 3 covariance about ``center`` (a sampled surface)."""
    w, V = np.linalg.eigh(0.5 * (cov3 + cov3.T))
    w = np.sqrt(np.clip(w, 0.0, None))
    th, ph = np.meshgrid(np.linspace(0, math.pi, 13), np.linspace(0, 2 * math.pi, 25))
    unit = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=-1)
    pts = center + nsig * (unit * w) @ V.T
    return go.Surface(x=pts[..., 0], y=pts[..., 1], z=pts[..., 2], opacity=0.25, showscale=False,
                      colorscale=[[0, "orange"], [1, "orange"]], name=f"initial-state dispersion, {nsig:g}σ position",
                      showlegend=True, hovertemplate=f"initial-state dispersion {nsig:g}σ [{u}]<extra></extra>")


def viewer_figure(result, *, scenario=None, n: int = 600):
    """The viewer's plotly Figure (for a notebook, or :func:`write_html`).

    Parameters
    ----------
    result : Plan, VerificationResult, IterationResult or SweepResult
    scenario : Scenario, optional
        A sweep's scenario (its nominal plan is drawn; a SweepResult keeps statistics only).
    n : int
        Trajectory samples.

    Returns
    -------
    fig : plotly.graph_objects.Figure
        The 3-D LVLH scene with the slider (and for a verification or a sweep, the panel below it).
    """
    kind = _kind(result)
    return _figure(result, kind, _plan_of(result, kind, scenario), n)


def _figure(result, kind, plan, n):
    go, make_subplots = _plotly()
    sc = plan.scenario
    u = sc.length_unit
    c = plan_curves(plan, n=n)
    lower = kind in ("verification", "iteration", "sweep")
    ca = getattr(result, "closest_approach", None) if kind == "sweep" else None
    if ca is not None:  # the Δv and the closest approach side by side below the scene
        fig = make_subplots(rows=2, cols=2, specs=[[{"type": "scene", "colspan": 2}, None], [{"type": "xy"}] * 2],
                            row_heights=[0.7, 0.3], vertical_spacing=0.07,
                            subplot_titles=("LVLH trajectory", "Δv distribution", "closest approach to the target"))
    elif lower:
        title2 = f"truth − {sc.model.label} position error" if kind != "sweep" else "Δv distribution"
        fig = make_subplots(rows=2, cols=1, specs=[[{"type": "scene"}], [{"type": "xy"}]], row_heights=[0.7, 0.3],
                            vertical_spacing=0.07, subplot_titles=("LVLH trajectory", title2))
    else:
        fig = go.Figure()
    add = (lambda tr: fig.add_trace(tr, row=1, col=1)) if lower else fig.add_trace

    X, Y, Z = c.states[:, 0], c.states[:, 1], c.states[:, 2]
    add(go.Scatter3d(x=X, y=Y, z=Z, mode="lines", line=dict(color="#1f77b4", width=4), name=f"{sc.model.label} trajectory",
                     customdata=c.times, hovertemplate=_hover(u)))
    errs = truth_errors(result, n=n) if kind in ("verification", "iteration") else []
    for k, e in enumerate(errs):
        add(go.Scatter3d(x=e.truth[:, 0], y=e.truth[:, 1], z=e.truth[:, 2], mode="lines",
                         line=dict(color=("#d62728", "#9467bd")[k], width=3, dash="dash"),
                         name=f"{e.label}, truth model", customdata=e.times, hovertemplate=_hover(u)))
    bd = [f"{b.name}: t = {b.time:.2f} s<br>Δv = [{', '.join(sig(v, 5) for v in b.dv)}] {u}/s<br>"
          f"‖Δv‖ = {sig(b.magnitude, 5)} {u}/s" for b in c.burns]
    add(go.Scatter3d(x=c.burn_states[:, 0], y=c.burn_states[:, 1], z=c.burn_states[:, 2], mode="markers+text",
                     marker=dict(size=5, color="#ff7f0e"), text=[b.name for b in c.burns], textposition="top center",
                     name="burns", customdata=bd, hovertemplate="%{customdata}<extra></extra>"))
    if len(c.constraint_states):
        by_t: dict[float, list[str]] = {}
        for cr, con in zip(plan.constraints, sc.constraints):
            by_t.setdefault(con.time, []).append(
                f"{cr.label}: target {sig(cr.target)}, achieved {sig(cr.achieved)}, residual {cr.residual + 0.0:.1e}"
                f" {cr.unit}")
        cd = ["<br>".join(by_t.get(t, [])) or f"t = {t:.2f} s" for t in c.constraint_times]
        add(go.Scatter3d(x=c.constraint_states[:, 0], y=c.constraint_states[:, 1], z=c.constraint_states[:, 2],
                         mode="markers", marker=dict(size=7, symbol="square-open", color="#2ca02c"),
                         name="constrained states", customdata=cd, hovertemplate="%{customdata}<extra></extra>"))
    add(go.Scatter3d(x=[0.0], y=[0.0], z=[0.0], mode="markers", marker=dict(size=6, symbol="diamond", color="black"),
                     name="target", hovertemplate="target (origin of the LVLH frame)<extra></extra>"))
    # The scene spans the trajectory and the target (padded); constraint geometry is drawn to that size
    # and the axis ranges clip what reaches beyond (a ±10⁷ ft box must not shrink the trajectory to a dot).
    pts = np.vstack([c.states[:, :3], np.zeros((1, 3))])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.08 * np.maximum(hi - lo, 1e-9 * max(float(np.max(hi - lo)), 1e-9))
    lo, hi = lo - pad, hi + pad
    span = float(np.max(hi - lo))
    for tr in _path_traces(go, sc.extensions.get("path", ()), span, u):
        add(tr)
    for z in sc.extensions.get("keep_out", ()):  # keep-out zones and the abort drifts (dashed)
        P = zone_surface(z)
        add(go.Mesh3d(x=P[:, 0], y=P[:, 1], z=P[:, 2], alphahull=0, opacity=0.2, color="#d62728",
                      name=f"keep-out {z.label}", showlegend=True, hoverinfo="name"))
    for burn, kind, t, S in abort_drifts(plan):
        add(go.Scatter3d(x=S[:, 0], y=S[:, 1], z=S[:, 2], mode="lines", line=dict(color="#7f7f7f", width=2, dash="dash"),
                         name=f"abort: {burn} {kind}", customdata=t, hovertemplate=_hover(u)))
    # A sweep's own dispersion (the CLI's --sigma or --covariance may have replaced the scenario's).
    disp = result.dispersion if kind == "sweep" else sc.extensions.get("dispersion")
    if disp is not None:
        add(_ellipsoid(go, np.asarray(sc.s0[:3], dtype=float), np.asarray(disp.covariance)[:3, :3], u))
    # The chaser at the slider's time: the last trace of the scene, restyled by the slider.
    add(go.Scatter3d(x=[X[0]], y=[Y[0]], z=[Z[0]], mode="markers", marker=dict(size=8, color="#17becf"),
                     name="chaser at the slider's time", customdata=[c.times[0]], hovertemplate=_hover(u)))
    chaser = len(fig.data) - 1
    idx = np.unique(np.linspace(0, len(c.times) - 1, SLIDER_STEPS).round().astype(int))
    ts = c.times[idx]
    # The slider moves every cursor together: the chaser on the CW design, and for a verification the chaser
    # on the CW plan's truth trajectory and the point of its error curve at the same time.
    cursors = [(chaser, X[idx], Y[idx], Z[idx])]
    if errs:
        e = errs[0]
        tx, ty, tz = (np.interp(ts, e.times, e.truth[:, k]) for k in range(3))
        add(go.Scatter3d(x=[tx[0]], y=[ty[0]], z=[tz[0]], mode="markers", marker=dict(size=7, color="#d62728"),
                         name="truth-model chaser at the slider's time", customdata=[ts[0]], hovertemplate=_hover(u)))
        cursors.append((len(fig.data) - 1, tx, ty, tz))
    # Lengths on each axis in proportion, but no axis thinner than a third of the longest
    # (a 1000-km phasing with 2 km out of plane would be a line).
    ext = hi - lo
    ratio = np.maximum(ext / max(float(ext.max()), 1e-12), 1.0 / 3.0)
    scene = dict(xaxis=dict(title=f"x downrange [{u}]", range=[float(lo[0]), float(hi[0])]),
                 yaxis=dict(title=f"y [{u}]", range=[float(lo[1]), float(hi[1])]),
                 zaxis=dict(title=f"z radial, down [{u}]", range=[float(hi[2]), float(lo[2])]),
                 aspectmode="manual", aspectratio=dict(x=float(ratio[0]), y=float(ratio[1]), z=float(ratio[2])),
                 camera=dict(eye=dict(x=0.15, y=-1.35, z=0.35)))  # nearly face-on to the orbital plane (x, z)

    if kind in ("verification", "iteration"):
        for k, e in enumerate(errs):
            fig.add_trace(go.Scatter(x=e.times, y=np.where(e.errors[:, 3] > 0, e.errors[:, 3], np.nan), mode="lines",
                                     line=dict(color=("#d62728", "#9467bd")[k]), name=f"{e.label}: ‖Δr‖",
                                     hovertemplate=f"t = %{{x:.1f}} s<br>‖Δr‖ = %{{y:.4g}} {u}<extra></extra>"),
                          row=2, col=1)
        er = np.interp(ts, errs[0].times, errs[0].errors[:, 3])
        fig.add_trace(go.Scatter(x=[ts[0]], y=[max(er[0], 1e-300)], mode="markers", marker=dict(size=9, color="#17becf"),
                                 name="error at the slider's time",
                                 hovertemplate=f"t = %{{x:.1f}} s<br>‖Δr‖ = %{{y:.4g}} {u}<extra></extra>"),
                      row=2, col=1)
        cursors.append((len(fig.data) - 1, ts, np.maximum(er, 1e-300), None))
        fig.update_yaxes(type="log", title_text=f"‖r_truth − r_CW‖ [{u}]", row=2, col=1)
        fig.update_xaxes(title_text="time [s]", row=2, col=1)
    elif kind == "sweep":
        edges, counts = result.histogram_of("total")
        mid = 0.5 * (edges[1:] + edges[:-1])
        fig.add_trace(go.Bar(x=mid, y=counts, width=np.diff(edges), name="total Δv, samples per bin",
                             marker_color="#1f77b4",
                             hovertemplate=f"Δv = %{{x:.4g}} {u}/s<br>%{{y}} samples<extra></extra>"), row=2, col=1)
        fig.update_xaxes(title_text=f"total Δv [{u}/s]", row=2, col=1)
        fig.update_yaxes(title_text="samples per bin", row=2, col=1)
        if ca is not None:
            edges, counts = ca.histogram()
            mid = 0.5 * (edges[1:] + edges[:-1])
            fig.add_trace(go.Bar(x=mid, y=counts, width=np.diff(edges), marker_color="#9467bd",
                                 name=f"closest approach, samples per bin (closest: {sig(ca.min)} {u},"
                                      f" sample #{ca.sample})",
                                 hovertemplate=f"min ‖r‖ = %{{x:.4g}} {u}<br>%{{y}} samples<extra></extra>"),
                          row=2, col=2)
            fig.update_xaxes(title_text=f"closest approach min‖r‖ [{u}]", row=2, col=2)
            fig.update_yaxes(title_text="samples per bin", row=2, col=2)
    # One restyle per step for every cursor (a 2-D scatter ignores the z it is given).
    steps = [dict(method="restyle", label=f"{t:.0f}",
                  args=[{"x": [[float(cx[j])] for _, cx, _, _ in cursors],
                         "y": [[float(cy[j])] for _, _, cy, _ in cursors],
                         "z": [[float(cz[j]) if cz is not None else 0.0] for _, _, _, cz in cursors],
                         "customdata": [[float(t)] for _ in cursors]},
                        [i for i, *_ in cursors]])
             for j, t in enumerate(ts)]
    fig.update_layout(
        title=f"{sc.name} — {plan.method}" + (f" ({plan.solver})" if plan.solver else ""),
        scene=scene, height=900 if lower else 720, legend=dict(font=dict(size=10)),
        sliders=[dict(active=0, steps=steps, currentvalue=dict(prefix="chaser at time [s]: "), pad=dict(t=50),
                      x=0.0, len=1.0, y=0.0, yanchor="top")],
        margin=dict(l=10, r=10, t=60, b=120),
    )
    return fig


def _dv_table(plan) -> str:
    u = html.escape(plan.scenario.length_unit)
    head = "".join(f"<th>{h}</th>" for h in ("burn", "time [s]", f"Δv<sub>x</sub> [{u}/s]", f"Δv<sub>y</sub> [{u}/s]",
                                              f"Δv<sub>z</sub> [{u}/s]", f"‖Δv‖ [{u}/s]"))
    from ..plans._text import listed_burns

    body = "".join(f"<tr><td>{html.escape(b.name)}</td><td>{b.time:.2f}</td>"
                   + "".join(f"<td>{sig(v)}</td>" for v in (*b.dv, b.magnitude)) + "</tr>" for b in listed_burns(plan))
    body += f"<tr><th>total</th><td></td><td></td><td></td><td></td><th>{sig(plan.total_dv)}</th></tr>"
    return f"<table id='dv-table'><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def write_html(result, path, *, scenario=None, n: int = 600) -> Path:
    """Write the viewer of ``result`` to ``path`` (.html), one self-contained file; returns the path.

    Parameters
    ----------
    result : Plan, VerificationResult, IterationResult or SweepResult
    path : str or os.PathLike
    scenario : Scenario, optional
        Required for a SweepResult (the nominal plan is drawn).
    n : int
        Trajectory samples.

    Returns
    -------
    path : pathlib.Path
        The page written (plotly.js embedded: it needs no network).

    Raises
    ------
    OutputPathError
        ``path`` cannot take the page (checked before any work).
    MissingDependency
        plotly is not installed (``pip install 'rpoplan[viewer]'``).
    """
    p = check_html_path(path)
    kind = _kind(result)
    plan = _plan_of(result, kind, scenario)
    fig = _figure(result, kind, plan, n)
    div = fig.to_html(full_html=False, include_plotlyjs=True, include_mathjax=False, div_id="rpoplan-viewer",
                      config={"displaylogo": False, "responsive": True})
    name = html.escape(plan.scenario.name)
    page = (
        "<!doctype html><html><head><meta charset='utf-8'>"
        f"<title>{name} — rpoplan viewer</title>"
        "<style>body{font-family:sans-serif;margin:0 auto;max-width:1300px;padding:0 12px}"
        "table{border-collapse:collapse;margin:8px 0 24px}td,th{padding:2px 10px;text-align:right}"
        "tr:nth-child(even){background:#f4f4f4}</style></head><body>"
        f"<h1>{name}</h1><p>{html.escape(plan.scenario.description)}</p>"
        f"<p>LVLH frame: x downrange, z radial toward the Earth (drawn downward), y = −orbit normal;"
        f" lengths in {html.escape(plan.scenario.length_unit)}, time in s. Drag the slider to move the chaser;"
        " hover for values.</p>"
        f"{div}<h2>Δv per burn ({html.escape(plan.method)})</h2>{_dv_table(plan)}"
        "<p><small>written by rpoplan</small></p></body></html>"
    )
    with atomic_path(p) as tmp:
        tmp.write_text(page, encoding="utf-8")
    return p
