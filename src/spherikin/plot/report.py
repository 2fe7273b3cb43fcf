"""The interactive report: one self-contained HTML page (plotly, bundle inlined).

The page shows the mechanism on the reference sphere in 3-D with a slider over the first
input's range: each slider step is a pose precomputed by the position analysis along the
path from the file's pose (on its assembly branch), with its poles and singularity
status. Below it: the pole table of the current pose, the singular poses along the
path, and the sweep (ratio and measures along the path) or the map of a dataset from
``spherikin sweep`` / ``map``. Opening it needs no network.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

try:
    import plotly
    import plotly.graph_objects as go
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("the report needs plotly: install the plotting extra, pip install 'spherikin[plot]'") from exc

import itertools

from ..errors import InputError
from ..model import Mechanism
from ._io import check_directory, load_data, write_text
from .frames import Frame, compute_frames, singular_turns, sweep_along
from .scene import Scene, arc_points, circle_points, visible_end
from .style import (
    GUIDE_COLOR,
    JOINT_EDGE,
    KENNEDY_COLOR,
    POLE_COLOR,
    SPHERE_COLOR,
    TYPE_COLORS,
    link_color,
    type_label,
)

PLOT_ID = "sphere-view"
#: Intervals of the report's own sweep over the slider's range (each singularity crossed
#: is then located exactly, whatever the spacing).
SWEEP_SAMPLES = 180
#: Most slider steps of a report (each is a pose in the page).
MAX_FRAMES = 2000
#: Coordinates in the page are rounded to this many decimals (1e-4 of the sphere's radius).
DECIMALS = 4
_AXIS = {"range": [-1.05, 1.05], "showbackground": False, "showgrid": False, "zeroline": False,
         "showticklabels": False, "showspikes": False}


# ---------------------------------------------------------------------- plotly traces
def _polyline(chunks: list[np.ndarray]) -> tuple[list[float | None], ...]:
    xs: list[float | None] = []
    ys: list[float | None] = []
    zs: list[float | None] = []
    for c in chunks:
        c = np.round(c, DECIMALS)
        xs.extend(c[:, 0].tolist() + [None])
        ys.extend(c[:, 1].tolist() + [None])
        zs.extend(c[:, 2].tolist() + [None])
    return xs, ys, zs


def _static_traces() -> list[Any]:
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 49), np.linspace(0, np.pi, 25))
    surface = go.Surface(
        x=np.cos(u) * np.sin(v) * 0.995, y=np.sin(u) * np.sin(v) * 0.995, z=np.cos(v) * 0.995,
        showscale=False, opacity=0.18, colorscale=[[0, SPHERE_COLOR], [1, SPHERE_COLOR]], hoverinfo="skip",
        name="reference sphere", showlegend=False,
    )
    t = np.linspace(0, 2 * np.pi, 121)
    chunks = []
    for lat in np.radians([-60, -30, 0, 30, 60]):
        chunks.append(np.stack([np.cos(lat) * np.cos(t), np.cos(lat) * np.sin(t), np.full_like(t, np.sin(lat))], -1))
    for lon in np.radians(np.arange(0, 180, 30)):
        chunks.append(np.stack([np.cos(t) * np.cos(lon), np.cos(t) * np.sin(lon), np.sin(t)], -1))
    x, y, z = _polyline(chunks)
    wire = go.Scatter3d(x=x, y=y, z=z, mode="lines", line={"color": SPHERE_COLOR, "width": 1}, hoverinfo="skip",
                        name="wireframe", showlegend=False)
    igc = circle_points(np.array([1.0, 0.0, 0.0]), np.pi / 2, 121)
    igc_trace = go.Scatter3d(x=igc[:, 0], y=igc[:, 1], z=igc[:, 2], mode="lines",
                             line={"color": "#8090a0", "width": 2, "dash": "dash"}, name="IGC (x = 0)",
                             hoverinfo="name")
    c_trace = go.Scatter3d(x=[1.0], y=[0.0], z=[0.0], mode="markers+text", text=["C (1, 0, 0)"],
                           textposition="bottom center", marker={"symbol": "cross", "size": 4, "color": "#506070"},
                           name="C", showlegend=False, hoverinfo="text")
    return [surface, wire, igc_trace, c_trace]


def _dynamic_traces(scene: Scene | None, n_links: int, frame_flags: list[bool]) -> list[Any]:
    """Traces that move with the slider; the same number and order for every frame."""
    traces: list[Any] = []
    for number in range(n_links):
        chunks = []
        if scene is not None:
            link = scene.links[number]
            verts = link.vertices
            if len(verts) >= 2:
                pairs = list(zip(verts, np.roll(verts, -1, 0))) if link.closed else list(itertools.pairwise(verts))
                chunks = [arc_points(p, q, 25) for p, q in pairs]
        x, y, z = _polyline(chunks)
        frame = frame_flags[number]
        traces.append(go.Scatter3d(
            x=x, y=y, z=z, mode="lines",
            line={"color": link_color(number, frame), "width": 4 if frame else 9, "dash": "dash" if frame else "solid"},
            name=f"{number} {scene.link_names[number] if scene else ''}".strip(), hoverinfo="name",
        ))
    # guides
    chunks = [circle_points(g.axis, g.radius, 121) for g in scene.guides] if scene else []
    x, y, z = _polyline(chunks)
    traces.append(go.Scatter3d(x=x, y=y, z=z, mode="lines", line={"color": GUIDE_COLOR, "width": 2, "dash": "dot"},
                               name="slider guides", hoverinfo="name"))
    # joints
    pts = np.round(np.array([j.point for j in scene.joints]), DECIMALS) if scene else np.zeros((0, 3))
    traces.append(go.Scatter3d(
        x=pts[:, 0].tolist(), y=pts[:, 1].tolist(), z=pts[:, 2].tolist(), mode="markers+text",
        text=[j.name for j in scene.joints] if scene else [], textposition="bottom left",
        textfont={"color": "#333333", "size": 11},
        marker={"size": 7, "color": "white", "line": {"color": JOINT_EDGE, "width": 2}},
        name="joints", hovertext=[f"joint {j.name} ({j.type})" for j in scene.joints] if scene else [],
        hoverinfo="text",
    ))
    view = scene.view if scene else np.array([1.0, 0.0, 0.0])
    for primary in (True, False):
        marks = [p for p in (scene.poles if scene else ()) if p.determined and p.point is not None
                 and p.primary == primary]
        pts = (np.round(np.array([visible_end(p.point, view) for p in marks]), DECIMALS)  # type: ignore[arg-type]
               if marks else np.zeros((0, 3)))
        traces.append(go.Scatter3d(
            x=pts[:, 0].tolist(), y=pts[:, 1].tolist(), z=pts[:, 2].tolist(), mode="markers+text",
            text=[p.label for p in marks], textposition="top right" if primary else "bottom right",
            textfont={"color": POLE_COLOR, "size": 12},
            marker={"size": 4 if primary else 7, "color": POLE_COLOR if primary else "white",
                    "line": {"color": POLE_COLOR, "width": 3}},
            name="primary poles" if primary else "secondary poles",
            hovertext=[f"{p.label}: {p.links[0]} / {p.links[1]}" for p in marks], hoverinfo="text",
        ))
    chunks = [circle_points(k.normal, np.pi / 2, 73) for k in scene.kennedy] if scene else []
    x, y, z = _polyline(chunks)
    traces.append(go.Scatter3d(x=x, y=y, z=z, mode="lines", line={"color": KENNEDY_COLOR, "width": 2, "dash": "dot"},
                               name="Kennedy great circles", hoverinfo="name", visible="legendonly"))
    return traces


def _frame_label(turn: float) -> str:
    deg = math.degrees(turn)
    return f"{deg:+.1f}" if abs(deg * 10 - round(deg * 10)) < 1e-6 else f"{deg:+.4f}"


def _status(frame: Frame, input_name: str) -> dict[str, Any]:
    angle = f"{input_name} = {_frame_label(frame.turn)}°"
    if frame.scene is None:
        kind = "not assembled"
        text = f"{angle} · not assembled: {frame.note}"
    else:
        kind = frame.scene.type
        text = f"{angle} · {frame.scene.status_text()}"
    return {"angle": angle, "type": kind, "text": text, "color": TYPE_COLORS.get(kind, TYPE_COLORS["n/a"])}


def _pole_rows(frame: Frame) -> list[list[str]]:
    if frame.scene is None:
        return []
    rows = []
    for p in frame.scene.poles:
        point = "—" if p.point is None else "[" + ", ".join(f"{c:+.5f}" for c in p.point) + "]"
        rows.append([p.label, f"{p.links[0]} / {p.links[1]}", point, "yes" if p.primary else "",
                     "yes" if p.determined else "no"])
    return rows


def sphere_animation(mech: Mechanism, frames: list[Frame]) -> go.Figure:
    """The 3-D sphere view with one animation frame per pose and a slider over them.

    Returns
    -------
    plotly.graph_objects.Figure
    """
    name = mech.inputs[0]
    flags = [k == mech.link_index[mech.frame] for k in range(len(mech.links))]
    active = int(np.argmin([abs(f.turn) for f in frames]))
    static = _static_traces()
    first = frames[active]
    data = static + _dynamic_traces(first.scene, len(mech.links), flags)
    dynamic_idx = list(range(len(static), len(data)))
    plotly_frames = [
        go.Frame(name=f"step{k}", data=_dynamic_traces(f.scene, len(mech.links), flags), traces=dynamic_idx)
        for k, f in enumerate(frames)
    ]
    steps = [
        {
            "label": _frame_label(f.turn),
            "method": "animate",
            "args": [[f"step{k}"], {"mode": "immediate", "frame": {"duration": 0, "redraw": True},
                                     "transition": {"duration": 0}}],
        }
        for k, f in enumerate(frames)
    ]
    view = first.scene.view if first.scene else np.array([1.0, 0.6, 0.4])
    eye = 1.45 * view
    fig = go.Figure(data=data, frames=plotly_frames)
    fig.update_layout(
        height=640,
        margin={"l": 0, "r": 0, "t": 10, "b": 0},
        scene={
            "xaxis": dict(_AXIS, title={"text": ""}),
            "yaxis": dict(_AXIS, title={"text": ""}),
            "zaxis": dict(_AXIS, title={"text": ""}),
            "aspectmode": "cube",
            "camera": {"eye": {"x": float(eye[0]), "y": float(eye[1]), "z": float(eye[2])}},
        },
        legend={"x": 0.0, "y": 1.0, "bgcolor": "rgba(255,255,255,0.7)"},
        sliders=[{
            "active": active,
            "currentvalue": {"prefix": f"{name} turn from the file's pose (degrees): ", "font": {"size": 14, "color": "#222222"}},
            "pad": {"t": 10, "b": 10},
            "font": {"color": "rgba(0,0,0,0)", "size": 8},
            "ticklen": 3,
            "steps": steps,
        }],
    )
    return fig


def sweep_traces(frames: list[Frame], input_name: str) -> go.Figure:
    """Ratio and the singularity measures along the path (log scale), singular frames marked.

    Returns
    -------
    plotly.graph_objects.Figure
    """
    from plotly.subplots import make_subplots

    deg = [math.degrees(f.turn) for f in frames]
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08,
                        subplot_titles=("output / input rate (ratio)", "singularity measures (0 where a condition holds)"))
    ratio = [f.scene.ratio if f.scene is not None and f.scene.ratio is not None else None for f in frames]
    fig.add_trace(go.Scatter(x=deg, y=ratio, mode="lines+markers", name="ratio", marker={"size": 4}), row=1, col=1)
    names = sorted({k for f in frames if f.scene is not None for k in f.scene.measures})
    for key in names:
        ys = []
        for f in frames:
            v = f.scene.measures.get(key) if f.scene is not None else None
            ys.append(v if v is not None and np.isfinite(v) and v > 0 else None)
        fig.add_trace(go.Scatter(x=deg, y=ys, mode="lines", name=f"measure {key}"), row=2, col=1)
    for f, d in zip(frames, deg):
        if f.scene is not None and f.scene.type not in ("none", "n/a"):
            fig.add_vline(x=d, line={"color": TYPE_COLORS.get(f.scene.type, "#333"), "dash": "dash"})
    fig.update_yaxes(type="log", row=2, col=1)
    fig.update_xaxes(title_text=f"{input_name} turn from the file's pose (degrees)", row=2, col=1)
    fig.update_layout(height=520, margin={"l": 60, "r": 20, "t": 40, "b": 50})
    return fig


def _dataset_parts(ds: Any) -> tuple[str, list[list[str]]]:
    """The map/sweep figure of a dataset as an inline PNG, and its located singular poses."""
    if ds is None:
        return "", []
    from ._mpl import DPI
    from .maps import dataset_figure, singular_rows

    fig = dataset_figure(ds)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, facecolor="white")
    img = f'<img alt="map or sweep of the dataset" src="data:image/png;base64,{base64.b64encode(buf.getvalue()).decode()}">'
    return img, singular_rows(ds)


# ---------------------------------------------------------------------- the page
_CSS = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1100px; color: #222; }
h1 { font-size: 1.5em; margin-bottom: 0.2em; } h2 { font-size: 1.15em; margin-top: 1.6em; }
#status { font-size: 1.05em; padding: 0.45em 0.8em; border-radius: 6px; color: white; display: inline-block; }
#angle { font-weight: bold; margin-right: 1em; }
table { border-collapse: collapse; font-size: 0.9em; } td, th { border-bottom: 1px solid #ddd; padding: 3px 10px; }
th { text-align: left; background: #f4f4f4; } .muted { color: #666; font-size: 0.9em; }
pre { background: #f7f7f7; padding: 0.6em; font-size: 0.85em; white-space: pre-wrap; }
img { max-width: 100%; }
"""

_JS = """
(function () {
  var frames = %(frames)s;
  window.spherikinFrames = frames;
  function show(k) {
    var f = frames[k];
    if (!f) { return; }
    document.getElementById('angle').textContent = f.angle;
    var st = document.getElementById('status');
    st.textContent = f.text; st.style.background = f.color; st.setAttribute('data-type', f.type);
    var body = document.getElementById('pole-rows');
    body.innerHTML = '';
    f.poles.forEach(function (r) {
      var tr = document.createElement('tr');
      r.forEach(function (c) { var td = document.createElement('td'); td.textContent = c; tr.appendChild(td); });
      body.appendChild(tr);
    });
    if (!f.poles.length) { body.innerHTML = '<tr><td colspan="5">not assembled</td></tr>'; }
  }
  function hook() {
    var gd = document.getElementById('%(plot_id)s');
    if (!gd || !gd.on) { return setTimeout(hook, 50); }
    gd.on('plotly_sliderchange', function (e) { show(e.slider.active); });
    show(%(active)d);
  }
  window.addEventListener('load', hook);
})();
"""


def report_html(mech: Mechanism, frames: list[Frame], dataset: Any = None, source: str = "",
                dataset_note: str = "") -> str:
    """The text of the report page (see :func:`write_report`)."""
    name = mech.inputs[0]
    active = int(np.argmin([abs(f.turn) for f in frames]))
    fig = sphere_animation(mech, frames)
    sphere_div = fig.to_html(full_html=False, include_plotlyjs=True, div_id=PLOT_ID, auto_play=False,
                             config={"displaylogo": False, "responsive": True})
    frame_info = []
    for f in frames:
        s = _status(f, name)
        s["poles"] = _pole_rows(f)
        frame_info.append(s)
    sweep_div = ""
    if dataset is None and len(frames) > 1 and any(f.scene is not None for f in frames):
        sweep_div = sweep_traces(frames, name).to_html(full_html=False, include_plotlyjs=False,
                                                      div_id="sweep-view", config={"displaylogo": False})
    map_img, singular = _dataset_parts(dataset)
    along = [(f, _status(f, name)) for f in frames if f.scene is not None and f.scene.type not in ("none", "n/a")]

    legend = ", ".join(f"{k} {n}" for k, n in enumerate(mech.links))
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        f"<title>spherikin report: {html.escape(mech.name or source)}</title><style>{_CSS}</style></head><body>",
        f"<h1>{html.escape(mech.name or 'mechanism')}</h1>",
        (f"<p class='muted'>{html.escape(source)} · {len(mech.links)} links, {len(mech.joints)} joints, "
        f"{len(mech.inputs)} input(s) ({', '.join(mech.inputs)}), output {html.escape(mech.output.link)} relative to "
        f"{html.escape(mech.output.reference)}. Link numbers (the paper's): {html.escape(legend)}.</p>"),
        (f"<details><summary>description</summary><pre>{html.escape(mech.description.strip())}</pre></details>"
         if mech.description.strip() else ""),
        "<p><span id='angle'></span><span id='status'></span></p>",
        ("<p class='muted'>Move the slider to turn the input "
        f"{html.escape(name)}{' (the other inputs held)' if len(mech.inputs) > 1 else ''}: each step is a pose solved "
        "on the file's assembly branch. Poles are drawn at the end of their axis facing the first view; the legend "
        "toggles the Kennedy great circles.</p>"),
        sphere_div,
        "<h2>Instant poles of this pose</h2>",
        ("<table><thead><tr><th>pole</th><th>links</th><th>point (positive shell)</th><th>primary</th>"
        "<th>determined</th></tr></thead><tbody id='pole-rows'></tbody></table>"),
        "<h2>Singular poses</h2>",
    ]
    if singular:
        parts.append("<p>Located by the sweep (Brent's method on the signed measures); each is also a step of "
                     "the slider:</p><table><thead><tr><th>pose</th><th>type</th>"
                     "<th>conditions</th></tr></thead><tbody>")
        parts.extend("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in singular)
        parts.append("</tbody></table>")
    if along:
        parts.append("<p>Slider steps that are singular (as classified at the step's pose):</p><ul>")
        parts.extend(f"<li>{html.escape(s['text'])}</li>" for _, s in along)
        parts.append("</ul>")
    if not singular and not along:
        parts.append("<p>None along the slider's path" + ("" if dataset is not None else
                     " (a dataset of <code>spherikin sweep</code> or <code>map</code> given to the report adds the "
                     "located singular poses)") + ".</p>")
    if dataset_note:
        parts.append(f"<p class='muted'>{html.escape(dataset_note)}</p>")
    stopped = [f for f in frames if f.scene is None]
    if stopped:
        parts.append(f"<p class='muted'>{len(stopped)} of {len(frames)} steps not reached: "
                     f"{html.escape(stopped[0].note)}</p>")
    if sweep_div:
        parts += ["<h2>Along the slider's path</h2>", sweep_div]
    if map_img:
        title = "Map" if dataset is not None and len(dataset[("type" if "type" in dataset else "ratio")].dims) == 2 \
            else "Sweep"
        parts += [f"<h2>{title} ({html.escape(str(dataset.attrs.get('title', 'dataset')))})</h2>", map_img]
    parts.append("<script>" + _JS % {"frames": json.dumps(frame_info), "plot_id": PLOT_ID, "active": active}
                 + "</script>")
    parts.append(f"<p class='muted'>spherikin {html.escape(_version())}, plotly {plotly.__version__}.</p>")
    parts.append("</body></html>")
    return "\n".join(p for p in parts if p)


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("spherikin")
    except Exception:  # noqa: BLE001
        return ""


def write_report(mech: Mechanism, out: str | Path, data: str | Path | None = None, frames: int = 73,
                 span: tuple[float, float] = (-math.pi, math.pi), source: str = "", sweep: bool = True) -> Path:
    """Write the self-contained HTML report of a mechanism.

    Parameters
    ----------
    mech : Mechanism
    out : str or Path
        The HTML file.
    data : str or Path, optional
        A NetCDF dataset of ``spherikin sweep`` / ``map`` whose figure and located
        singular poses are included. Without it, a sweep of the first input over `span`
        is computed (where :mod:`spherikin.sweeps` is available and `sweep` is true).
    frames : int
        Number of slider steps over `span`, from 2 to :data:`MAX_FRAMES`.
    span : (float, float)
        Range of the first input's turn from the file's pose, radians.
    source : str
        What the mechanism was loaded from (shown on the page).
    sweep : bool
        Compute the sweep where no `data` is given.

    Returns
    -------
    Path

    Raises
    ------
    InputError
        For a number of frames out of range (``argument`` "frames"), an unwritable path
        (``argument`` "out") or an unreadable dataset (``argument`` "data").
    """
    if not 2 <= frames <= MAX_FRAMES:
        raise InputError(f"expected between 2 and {MAX_FRAMES}", "frames", value=frames)
    check_directory(out)
    note = ""
    if data is not None:
        dataset = load_data(data)
        from .maps import input_dims

        input_dims(dataset)  # a dataset of sweep or map, or a clear error
    elif sweep:
        lo, hi = min(span), max(span)
        dataset, note = sweep_along(mech, (lo, hi), max((hi - lo) / SWEEP_SAMPLES, math.radians(0.05)))
    else:
        dataset = None
    steps = compute_frames(mech, span, frames, extra=singular_turns(dataset, mech))
    text = report_html(mech, steps, dataset, source, dataset_note=note)
    return write_text(out, text)


__all__ = [
    "Frame",
    "compute_frames",
    "report_html",
    "sphere_animation",
    "sweep_traces",
    "type_label",
    "write_report",
]
