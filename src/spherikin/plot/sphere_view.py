"""The sphere view: the mechanism on the reference sphere, as in the paper's figures.

Links are great-circle arcs between their joints, sliders their guide circles, poles
labelled points (primary filled, secondary hollow), optionally the Kennedy great circles
through the poles; the far side of the sphere is drawn fainter. Orthographic projection,
looking along the mean of the joints' points.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.transforms import Bbox
from mpl_toolkits.mplot3d import proj3d

from ._mpl import DRAW_RIGHT, LABELS_BOTTOM, LABELS_TOP, badge, legend, new_figure
from .labels import (
    PendingLabel,
    marker_box,
    overlay_axes,
    place_labels,
    points_to_pixels,
    wrap_joined,
)
from .scene import Scene, arc_points, circle_points, joint_labels, pole_labels, visible_end
from .style import (
    GUIDE_COLOR,
    JOINT_EDGE,
    KENNEDY_COLOR,
    POLE_COLOR,
    SPHERE_COLOR,
    link_color,
)

BACK_ALPHA = 0.25
#: Marker areas (points squared) of joints, primary and secondary poles and the point C.
JOINT_SIZE, PRIMARY_SIZE, SECONDARY_SIZE, C_SIZE = 46.0, 22.0, 70.0, 60.0
Z_BACK, Z_SPHERE, Z_FRONT, Z_MARK, Z_TEXT = 1, 3, 5, 8, 10


def _screen_basis(view: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors pointing right and up on the screen for a viewer along `view`."""
    right = np.cross([0.0, 0.0, 1.0], view)
    if np.linalg.norm(right) < 1e-9:
        right = np.array([0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    return right, np.cross(view, right)


def _runs(pts: np.ndarray, view: np.ndarray) -> list[tuple[bool, np.ndarray]]:
    """Split a polyline into contiguous front (facing the viewer) and back runs."""
    front = pts @ view >= 0.0
    out: list[tuple[bool, np.ndarray]] = []
    start = 0
    for k in range(1, len(pts) + 1):
        if k == len(pts) or front[k] != front[start]:
            seg = pts[start : k + 1] if k < len(pts) else pts[start:k]
            if len(seg) >= 2:
                out.append((bool(front[start]), seg))
            start = k
    return out


def _curve(ax, pts: np.ndarray, view: np.ndarray, back_alpha: float = BACK_ALPHA, **kw) -> None:  # type: ignore[no-untyped-def]
    alpha = kw.pop("alpha", 1.0)
    for front, seg in _runs(pts, view):
        ax.plot(
            seg[:, 0], seg[:, 1], seg[:, 2],
            alpha=alpha if front else alpha * back_alpha,
            zorder=Z_FRONT if front else Z_BACK,
            **kw,
        )


def _sphere(ax, view: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Light wireframe (meridians, parallels), the outline, the IGC and the point C."""
    t = np.linspace(0, 2 * np.pi, 181)
    for lat in np.radians([-60, -30, 0, 30, 60]):
        pts = np.stack([np.cos(lat) * np.cos(t), np.cos(lat) * np.sin(t), np.full_like(t, np.sin(lat))], axis=-1)
        _curve(ax, pts, view, color=SPHERE_COLOR, lw=0.6, back_alpha=0.35)
    for lon in np.radians(np.arange(0, 180, 30)):
        pts = np.stack([np.cos(t) * np.cos(lon), np.cos(t) * np.sin(lon), np.sin(t)], axis=-1)
        _curve(ax, pts, view, color=SPHERE_COLOR, lw=0.6, back_alpha=0.35)
    outline = circle_points(view, np.pi / 2, 241)
    ax.plot(outline[:, 0], outline[:, 1], outline[:, 2], color="#8090a0", lw=1.2, zorder=Z_SPHERE)
    igc = circle_points(np.array([1.0, 0.0, 0.0]), np.pi / 2, 181)
    _curve(ax, igc, view, color="#8090a0", lw=0.8, ls=(0, (6, 4)), back_alpha=0.4)
    c = np.array([1.0, 0.0, 0.0])
    front = float(c @ view) >= 0
    ax.scatter([1.0], [0.0], [0.0], marker="+", s=C_SIZE, color="#506070", alpha=1.0 if front else 0.35,
               zorder=Z_MARK if front else Z_BACK, depthshade=False)
    return c


def _point(ax, p: np.ndarray, view: np.ndarray, size: float, gid: str, **kw) -> bool:  # type: ignore[no-untyped-def]
    front = float(p @ view) >= -1e-9
    alpha = kw.pop("alpha", 1.0)
    ax.scatter([p[0]], [p[1]], [p[2]], s=size, alpha=alpha if front else alpha * 0.35, gid=gid,
               zorder=Z_MARK if front else Z_BACK + 1, depthshade=False, **kw)
    return front


def _label(pending: list, p: np.ndarray, text: str, view: np.ndarray, kind: str,  # type: ignore[type-arg]
           along: list[np.ndarray] | None = None, **kw) -> None:
    """Queue a label at point p; they are placed together at the end (:func:`_place_labels`)."""
    front = float(p @ view) >= -1e-9
    pending.append((np.asarray(p, dtype=float), text, kind, dict(kw, alpha=1.0 if front else 0.45), along or []))


def _place_labels(fig: Figure, ax: Any, pending: list, marks: list[tuple[np.ndarray, float]]) -> None:  # type: ignore[type-arg]
    """Draw the queued labels on an overlay in pixels (:mod:`spherikin.plot.labels`).

    The 3-D axes are drawn once to fix their projection; each label's point, a link
    number's candidate points and the markers are then projected to the canvas (public
    ``proj3d.proj_transform`` and ``transData``).
    """
    fig.canvas.draw()
    proj = ax.get_proj()

    def to_display(p: np.ndarray) -> tuple[float, float]:
        x, y, _ = proj3d.proj_transform(p[0], p[1], p[2], proj)
        d = ax.transData.transform((x, y))
        return float(d[0]), float(d[1])

    width, height = fig.canvas.get_width_height()
    region = Bbox.from_extents(0.005 * width, LABELS_BOTTOM * height, DRAW_RIGHT * width, LABELS_TOP * height)
    overlay = overlay_axes(fig, region)
    labels = [PendingLabel(text, to_display(p), kw, kind, [to_display(q) for q in along])
              for p, text, kind, kw, along in pending]
    # link numbers first, then poles, then the rest
    rank = {"link": 0, "pole": 1}
    labels.sort(key=lambda lab: rank.get(lab.kind, 2))
    boxes = [marker_box(to_display(p), points_to_pixels(fig, size)) for p, size in marks]
    place_labels(fig, overlay, labels, boxes, region)


def _along(verts: np.ndarray, pairs: list[tuple[np.ndarray, np.ndarray]], view: np.ndarray) -> list[np.ndarray]:
    """Candidate points of a link's number on its arcs: middles first, front side first."""
    out: list[np.ndarray] = []
    for t in (0.5, 0.38, 0.62, 0.28, 0.72, 0.2, 0.8):
        for p, q in sorted(pairs, key=lambda pq: -float(np.arccos(np.clip(pq[0] @ pq[1], -1, 1)))):
            pts = arc_points(p, q, 101)
            out.append(pts[round(t * 100)])
    front = [p for p in out if float(p @ view) >= 0]
    return front + [p for p in out if float(p @ view) < 0]


def draw_sphere_view(scene: Scene, kennedy: bool = False, fig: Figure | None = None) -> Figure:
    """Draw a scene on the reference sphere.

    Parameters
    ----------
    scene : Scene
    kennedy : bool
        Also draw the Kennedy great circles through the poles (dotted).
    fig : Figure, optional
        Drawn into; a new figure of :data:`~spherikin.plot._mpl.FIGSIZE` by default.

    Returns
    -------
    matplotlib.figure.Figure
        The 3-D axes first; the labels on an overlay axes (pixels); pole markers carry
        the gid "pole", joint markers "joint".
    """
    fig = fig or new_figure()
    ax: Any = fig.add_axes((0.0, LABELS_BOTTOM, DRAW_RIGHT, LABELS_TOP - LABELS_BOTTOM), projection="3d")
    ax.computed_zorder = False
    view = scene.view
    elev = float(np.degrees(np.arcsin(np.clip(view[2], -1, 1))))
    azim = float(np.degrees(np.arctan2(view[1], view[0])))
    ax.view_init(elev=elev, azim=azim)
    ax.set_proj_type("ortho")
    ax.set_xlim(-1, 1)
    ax.set_ylim(-1, 1)
    ax.set_zlim(-1, 1)
    ax.set_box_aspect((1, 1, 1), zoom=1.42)
    ax.set_axis_off()

    pending: list = []  # type: ignore[type-arg]
    marks: list[tuple[np.ndarray, float]] = []  # point and marker diameter (points)
    c_point = _sphere(ax, view)
    marks.append((c_point, float(np.sqrt(C_SIZE))))
    _label(pending, c_point, "C (1, 0, 0)", view, "note", fontsize=7, color="#506070")

    if kennedy:
        for circle in scene.kennedy:
            pts = circle_points(circle.normal, np.pi / 2, 241)
            _curve(ax, pts, view, color=KENNEDY_COLOR, lw=0.8, ls=(0, (1, 2)), back_alpha=0.4)

    for guide in scene.guides:
        pts = circle_points(guide.axis, guide.radius, 241)
        _curve(ax, pts, view, color=GUIDE_COLOR, lw=1.0, ls=(0, (5, 2)), back_alpha=0.4)
        # the block: a short thick arc along the guide, in the block's colour
        block = circle_points(guide.axis, guide.radius, 21, start=guide.at, span=np.radians(14))
        _curve(ax, block, view, color=link_color(guide.links[1]), lw=7.0, alpha=0.8, solid_capstyle="butt")

    for link in scene.links:
        verts = link.vertices
        if len(verts) < 2:
            continue
        color = link_color(link.number, link.frame)
        pairs = list(zip(verts, np.roll(verts, -1, axis=0))) if link.closed else list(itertools.pairwise(verts))
        for p, q in pairs:
            pts = arc_points(p, q, 64)
            _curve(ax, pts, view, color=color, lw=1.6 if link.frame else 3.2,
                   ls=(0, (4, 3)) if link.frame else "-", solid_capstyle="round")
        along = _along(verts, pairs, view)
        _label(pending, along[0], str(link.number), view, "link", along=along, fontsize=9, color=color,
               fontweight="bold",
               bbox={"boxstyle": "circle,pad=0.15", "facecolor": "white", "edgecolor": color, "lw": 1.0})

    for joint in scene.joints:
        marker = "s" if joint.type == "slider" else "o"
        _point(ax, joint.point, view, JOINT_SIZE, "joint", marker=marker, facecolor="white", edgecolor=JOINT_EDGE,
               linewidths=1.3)
        marks.append((joint.point, float(np.sqrt(JOINT_SIZE)) + 1.3))
    for point, text in joint_labels(scene.joints):
        _label(pending, point, wrap_joined(text, ", "), view, "joint", fontsize=8, color="#333333", style="italic")

    for pole in scene.poles:
        if pole.point is None or not pole.determined:
            continue
        p = visible_end(pole.point, view)
        if pole.primary:
            _point(ax, p, view, PRIMARY_SIZE, "pole", marker="o", color=POLE_COLOR)
            marks.append((p, float(np.sqrt(PRIMARY_SIZE))))
        else:
            _point(ax, p, view, SECONDARY_SIZE, "pole", marker="o", facecolor="white", edgecolor=POLE_COLOR,
                   linewidths=1.8)
            marks.append((p, float(np.sqrt(SECONDARY_SIZE)) + 1.8))
    for point, text in pole_labels(scene.poles):
        _label(pending, visible_end(point, view), wrap_joined(text, " = "), view, "pole", fontsize=9,
               color=POLE_COLOR, fontweight="bold")
    _place_labels(fig, ax, pending, marks)

    legend(fig, scene, kennedy, igc=True)
    badge(fig, scene.type, scene.badge_text())
    title = scene.title
    if scene.inputs:
        title += "   " + ", ".join(f"{k} = {v:+.1f}°" for k, v in scene.inputs.items())
    fig.text(0.5, 0.975, title, ha="center", va="top", fontsize=13)
    fig.text(DRAW_RIGHT / 2, 0.015, "sphere view: far side faint; poles at the visible end of their axis",
             ha="center", va="bottom", fontsize=8, color="#666666")
    return fig
