"""The figures of the report page (plotly): the 3-D view, the map of the input plane and
the measures along the paths.

The 3-D view holds the reference sphere and empty traces that the page's script
(:mod:`spherikin.plot.report_script`) fills for the pose shown; the map and the sweep are
complete, and the script moves their mark of the pose.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import plotly.graph_objects as go

from ..model import Mechanism
from .frames import FrameSet
from .report_data import shade
from .scene import circle_points
from .style import (
    GUIDE_COLOR,
    JOINT_EDGE,
    KENNEDY_COLOR,
    POLE_COLOR,
    SPHERE_COLOR,
    TYPE_COLORS,
    link_color,
)

#: The grey of the unassembled region (that of :data:`spherikin.plot.maps.UNASSEMBLED_GREY`,
#: whose module would import matplotlib).
UNASSEMBLED = "#bdbdbd"
#: Most points of the curves drawn on the map (a curve keeps every k-th point beyond).
MAX_CURVE_POINTS = 12000
_AXIS = {"range": [-1.05, 1.05], "showbackground": False, "showgrid": False, "zeroline": False,
         "showticklabels": False, "showspikes": False, "title": {"text": ""}}


def _polyline(chunks: list[np.ndarray]) -> tuple[list[float | None], ...]:
    xs: list[float | None] = []
    ys: list[float | None] = []
    zs: list[float | None] = []
    for c in chunks:
        c = np.round(c, 4)
        xs.extend(c[:, 0].tolist() + [None])
        ys.extend(c[:, 1].tolist() + [None])
        zs.extend(c[:, 2].tolist() + [None])
    return xs, ys, zs


def _static_traces() -> list[Any]:
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 49), np.linspace(0, np.pi, 25))
    surface = go.Surface(
        x=np.round(np.cos(u) * np.sin(v) * 0.995, 4), y=np.round(np.sin(u) * np.sin(v) * 0.995, 4),
        z=np.round(np.cos(v) * 0.995, 4), showscale=False, opacity=0.18,
        colorscale=[[0, SPHERE_COLOR], [1, SPHERE_COLOR]], hoverinfo="skip", name="reference sphere",
        showlegend=False,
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
    x, y, z = _polyline([circle_points(np.array([1.0, 0.0, 0.0]), np.pi / 2, 121)])
    igc = go.Scatter3d(x=x, y=y, z=z, mode="lines", line={"color": "#8090a0", "width": 2, "dash": "dash"},
                       name="IGC (x = 0)", hoverinfo="name")
    c_mark = go.Scatter3d(x=[1.0], y=[0.0], z=[0.0], mode="markers+text", text=["C (1, 0, 0)"],
                          textposition="bottom center", marker={"symbol": "cross", "size": 4, "color": "#506070"},
                          name="C", showlegend=False, hoverinfo="text")
    return [surface, wire, igc, c_mark]


def sphere_figure(mech: Mechanism, view: np.ndarray) -> tuple[go.Figure, list[int]]:
    """The 3-D view: the sphere and empty traces that the page's script fills per pose.

    Returns
    -------
    figure : plotly.graph_objects.Figure
    dynamic : list of int
        The indices of the traces drawn per pose: one per link, the guides, the joints,
        the primary and the secondary poles, the Kennedy great circles.
    """
    static = _static_traces()
    frame = mech.link_index[mech.frame]
    dynamic: list[Any] = []
    for number, name in enumerate(mech.links):
        is_frame = number == frame
        dynamic.append(go.Scatter3d(
            x=[], y=[], z=[], mode="lines", name=f"{number} {name}", hoverinfo="name",
            line={"color": link_color(number, is_frame), "width": 4 if is_frame else 9,
                  "dash": "dash" if is_frame else "solid"}))
    dynamic.append(go.Scatter3d(x=[], y=[], z=[], mode="lines", line={"color": GUIDE_COLOR, "width": 2, "dash": "dot"},
                                name="slider guides", hoverinfo="name", showlegend=bool(any(
                                    j.type == "slider" for j in mech.joints))))
    dynamic.append(go.Scatter3d(
        x=[], y=[], z=[], mode="markers+text", textposition="bottom left", textfont={"color": "#333333", "size": 11},
        marker={"size": 7, "color": "white", "line": {"color": JOINT_EDGE, "width": 2}}, name="joints",
        hoverinfo="text"))
    for primary in (True, False):
        dynamic.append(go.Scatter3d(
            x=[], y=[], z=[], mode="markers+text", textposition="top right" if primary else "bottom right",
            textfont={"color": POLE_COLOR, "size": 12},
            marker={"size": 4 if primary else 7, "color": POLE_COLOR if primary else "white",
                    "line": {"color": POLE_COLOR, "width": 3}},
            name="primary poles" if primary else "secondary poles", hoverinfo="text"))
    dynamic.append(go.Scatter3d(x=[], y=[], z=[], mode="lines",
                                line={"color": KENNEDY_COLOR, "width": 2, "dash": "dot"},
                                name="Kennedy great circles", hoverinfo="name", visible="legendonly"))
    eye = 1.6 * view
    fig = go.Figure(data=static + dynamic)
    fig.update_layout(
        autosize=True,
        margin={"l": 0, "r": 0, "t": 0, "b": 0},
        scene={"xaxis": _AXIS, "yaxis": _AXIS, "zaxis": _AXIS, "aspectmode": "cube",
               "camera": {"eye": {"x": float(eye[0]), "y": float(eye[1]), "z": float(eye[2])}}},
        legend={"orientation": "h", "x": 0.0, "y": 0.0, "yanchor": "top", "bgcolor": "rgba(255,255,255,0.7)"},
        uirevision="keep",
    )
    return fig, list(range(len(static), len(static) + len(dynamic)))


def map_figure(fs: FrameSet) -> tuple[go.Figure, int]:
    """The input plane: its shading, the unassembled grey, the curves; a mark of the pose.

    Returns
    -------
    figure : plotly.graph_objects.Figure
    marker : int
        The index of the trace that marks the shown pose.
    """
    levels, lo, hi = shade(fs)
    x, y = (np.round(np.degrees(v), 9) for v in fs.values)
    a, b = fs.moving
    viridis = ["#440154", "#414487", "#2a788e", "#22a884", "#7ad151", "#fde725"]
    top = 254 / 255
    scale = [[top * k / (len(viridis) - 1), c] for k, c in enumerate(viridis)] + \
        [[(254.5 / 255), UNASSEMBLED], [1.0, UNASSEMBLED]]
    spacing = next((d for d in (0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 5.0) if (hi - lo) / d <= 6), 10.0)
    ticks = spacing * np.arange(math.ceil(lo / spacing - 1e-9), math.floor(hi / spacing + 1e-9) + 1)
    fig = go.Figure(go.Heatmap(
        x=x, y=y, z=levels.T, zmin=0, zmax=255, colorscale=scale, name="smallest measure",
        colorbar={"title": {"text": "log10 smallest measure", "side": "right"}, "thickness": 12,
                  "tickvals": [float((t - lo) / (hi - lo) * 254) for t in ticks if lo <= t <= hi],
                  "ticktext": [f"{t:.2f}".rstrip("0").rstrip(".") for t in ticks if lo <= t <= hi]},
        hovertemplate=f"{a} = %{{x}}°<br>{b} = %{{y}}°<extra>click: this pose</extra>"))
    total = sum(len(c) for _, c in fs.curves)
    every = max(1, math.ceil(total / MAX_CURVE_POINTS))
    for kind in dict.fromkeys(k for k, _ in fs.curves):
        xs: list[float | None] = []
        ys: list[float | None] = []
        for _, pts in (c for c in fs.curves if c[0] == kind):
            keep = np.unique(np.r_[np.arange(0, len(pts), every), len(pts) - 1])
            d = np.round(np.degrees(pts[keep]), 3)
            xs += d[:, 0].tolist() + [None]
            ys += d[:, 1].tolist() + [None]
        fig.add_trace(go.Scatter(x=xs, y=ys, mode="lines", line={"color": TYPE_COLORS.get(kind, "#000000"),
                                                                 "width": 2.5},
                                 name=f"type {kind} curve", hovertemplate=f"type {kind} curve<extra></extra>"))
    fig.add_trace(go.Scatter(x=[0.0], y=[0.0], mode="markers", name="this pose", hoverinfo="skip",
                             marker={"symbol": "circle-open", "size": 14, "color": "#d62728", "line": {"width": 3}}))
    fig.update_layout(
        autosize=True, margin={"l": 55, "r": 10, "t": 10, "b": 45},
        xaxis={"title": {"text": f"{a} turn from the file's pose (°)"}, "range": [float(x[0]), float(x[-1])],
               "constrain": "domain"},
        yaxis={"title": {"text": f"{b} turn (°)"}, "range": [float(y[0]), float(y[-1])],
               "scaleanchor": "x", "constrain": "domain"},
        legend={"orientation": "h", "x": 0.0, "y": 1.0, "yanchor": "bottom", "bgcolor": "rgba(255,255,255,0.8)"},
        hovermode="closest", clickmode="event", dragmode=False, uirevision="keep",
    )
    return fig, len(fig.data) - 1


def sweep_figure(mech: Mechanism, sets: list[FrameSet]) -> tuple[go.Figure, list[int], list[int]]:
    """The ratio and the measures along each path (log scale), its located poses marked.

    Returns
    -------
    figure : plotly.graph_objects.Figure
    trace_sets : list of int
        The path of each trace (the page shows the traces of the path shown).
    shape_sets : list of int
        The path of each shape; the first (-1) marks the shown pose.
    """
    from plotly.subplots import make_subplots

    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.1,
                        subplot_titles=("output / input rate (ratio)",
                                        "singularity measures (0 where a condition holds)"))
    trace_sets: list[int] = []
    shapes: list[dict[str, Any]] = [{"type": "line", "xref": "x", "yref": "paper", "x0": 0, "x1": 0, "y0": 0,
                                     "y1": 1, "line": {"color": "#d62728", "width": 2}}]
    shape_sets = [-1]
    for s, fs in enumerate(sets):
        (name,) = fs.moving
        x = np.degrees(fs.values[0]).astype(np.float32)
        key = "ratio" if len(mech.inputs) == 1 else f"ratio_{name}"
        ok = fs.assembled
        if key in fs.variables:
            r = np.where(ok, np.asarray(fs.variables[key], dtype=float), np.nan)
            fig.add_trace(go.Scatter(x=x, y=r.astype(np.float32), mode="lines", name="ratio" if key == "ratio" else
                                     f"ratio of the sub-mechanism {name}", visible=s == 0, line={"width": 2}),
                          row=1, col=1)
            trace_sets.append(s)
        for m in (k for k in fs.variables if k.startswith("measure_")):
            v = np.asarray(fs.variables[m], dtype=float)
            v = np.where(ok & np.isfinite(v) & (v > 0), v, np.nan)
            fig.add_trace(go.Scatter(x=x, y=v.astype(np.float32), mode="lines", name=m.replace("measure_", "measure "),
                                     visible=s == 0, line={"width": 1.5}), row=2, col=1)
            trace_sets.append(s)
        for k, sp in fs.marks():
            kind = sp.type
            shapes.append({"type": "line", "xref": "x", "yref": "paper", "x0": float(x[k]), "x1": float(x[k]),
                           "y0": 0, "y1": 1, "visible": s == 0,
                           "line": {"color": TYPE_COLORS.get(kind, "#333333"), "width": 1, "dash": "dash"}})
            shape_sets.append(s)
        finite = r[np.isfinite(r)] if key in fs.variables else np.array([])
        if s == 0 and finite.size:
            lim = float(np.percentile(np.abs(finite), 98)) * 1.3 + 1e-9
            fig.update_yaxes(range=[-lim if finite.min() < 0 else -0.05 * lim, lim], row=1, col=1)
    fig.update_yaxes(type="log", exponentformat="power", row=2, col=1)
    title = "the input's turn from the file's pose (°)" if len(sets) > 1 else \
        f"{sets[0].moving[0]} turn from the file's pose (°)"
    fig.update_xaxes(title_text=title, row=2, col=1)
    fig.update_layout(autosize=True, margin={"l": 55, "r": 10, "t": 30, "b": 45}, shapes=shapes,
                      legend={"orientation": "h", "x": 0.0, "y": -0.18, "yanchor": "top"}, uirevision="keep")
    return fig, trace_sets, shape_sets


__all__ = ["MAX_CURVE_POINTS", "UNASSEMBLED", "map_figure", "sphere_figure", "sweep_figure"]
