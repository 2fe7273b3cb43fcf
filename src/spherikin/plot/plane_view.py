"""The reference-plane view: the mechanism on the plane x = 1, as in the paper's Figs. 2-3.

Every axis is taken to the positive shell and projected centrally onto the plane x = 1
(:func:`spherikin.sphere.to_reference_plane`); great circles become straight lines, the
point C = (1, 0, 0) is the origin, y is to the right and z up. Points of the infinity
great circle (IGC, x = 0), and points too far out to show, are drawn as arrows at the
border pointing in their direction.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.transforms import Bbox

from .. import geometry
from ._mpl import DRAW_RIGHT, LABELS_TOP, badge, legend, new_figure
from .labels import (
    PendingLabel,
    marker_box,
    overlay_axes,
    place_labels,
    points_to_pixels,
    wrap_joined,
)
from .scene import Scene, circle_points, joint_labels, pole_labels
from .style import GUIDE_COLOR, JOINT_EDGE, KENNEDY_COLOR, POLE_COLOR, link_color

#: Far points beyond this multiple of the typical radius are shown as border arrows.
FAR_FACTOR = 4.0
LONG = 1e4
#: Marker sizes (diameters, points) of joints, primary and secondary poles and the point C.
JOINT_MS, PRIMARY_MS, SECONDARY_MS, C_MS = 8.0, 4.5, 9.0, 10.0


def _project(p: np.ndarray) -> tuple[np.ndarray, bool]:
    yz, inf = geometry.to_reference_plane(np.asarray(p, dtype=float))
    return np.asarray(yz), bool(inf)


def _window(points: list[tuple[np.ndarray, bool]]) -> tuple[float, float, float, float, float]:
    """Limits (ymin, ymax, zmin, zmax) holding the near points, and the 'far' radius."""
    finite = np.array([yz for yz, inf in points if not inf] + [[0.0, 0.0]])
    r = np.linalg.norm(finite, axis=1)
    typical = max(float(np.percentile(r, 75)), 0.5)
    far = FAR_FACTOR * typical
    near = finite[r <= far]
    lo, hi = near.min(axis=0), near.max(axis=0)
    span = max(float((hi - lo).max()), 0.8)
    centre = (lo + hi) / 2
    half = 0.5 * span * 1.3 + 0.15
    return centre[0] - half, centre[0] + half, centre[1] - half, centre[1] + half, far


def _segment(ax, a: tuple[np.ndarray, bool], b: tuple[np.ndarray, bool], **kw) -> None:  # type: ignore[no-untyped-def]
    (pa, ia), (pb, ib) = a, b
    if ia and ib:
        return
    if ia:
        pa, pb, ia, ib = pb, pa, ib, ia
    end = pa + LONG * pb if ib else pb
    ax.plot([pa[0], end[0]], [pa[1], end[1]], **kw)


def _clip(a: tuple[np.ndarray, bool], b: tuple[np.ndarray, bool],
          box: tuple[float, float, float, float]) -> tuple[np.ndarray, np.ndarray] | None:
    """The part inside `box` of the segment (or ray) from a to b (Liang-Barsky)."""
    (pa, ia), (pb, ib) = a, b
    if ia and ib:
        return None
    if ia:
        pa, pb, ia, ib = pb, pa, ib, ia
    end = pa + LONG * pb if ib else pb
    d = end - pa
    t0, t1 = 0.0, 1.0
    ymin, ymax, zmin, zmax = box
    for p_k, q_k in ((-d[0], pa[0] - ymin), (d[0], ymax - pa[0]), (-d[1], pa[1] - zmin), (d[1], zmax - pa[1])):
        if abs(p_k) < 1e-300:
            if q_k < 0:
                return None
            continue
        t = q_k / p_k
        if p_k < 0:
            t0 = max(t0, t)
        else:
            t1 = min(t1, t)
    if t0 >= t1:
        return None
    return pa + t0 * d, pa + t1 * d


def _line(ax, normal: np.ndarray, **kw) -> None:  # type: ignore[no-untyped-def]
    """The great circle of unit `normal` on the plane: n0 + n1 y + n2 z = 0."""
    n0, n1, n2 = normal
    d = np.hypot(n1, n2)
    if d < 1e-9:  # the IGC itself
        return
    foot = -n0 * np.array([n1, n2]) / d**2
    direction = np.array([-n2, n1]) / d
    a, b = foot - LONG * direction, foot + LONG * direction
    ax.plot([a[0], b[0]], [a[1], b[1]], **kw)


def _curve(ax, pts: np.ndarray, **kw) -> None:  # type: ignore[no-untyped-def]
    """A curve on the sphere, projected; broken where it crosses the IGC."""
    shell = geometry.to_positive_shell(pts)
    flips = np.sign(pts[:, 0]) != np.sign(np.roll(pts[:, 0], 1))
    flips[0] = False
    yz, inf = geometry.to_reference_plane(shell)
    yz = np.where(inf[:, None], np.nan, yz)
    yz[flips] = np.nan
    ax.plot(yz[:, 0], yz[:, 1], **kw)


def _segment_points(a: tuple[np.ndarray, bool], b: tuple[np.ndarray, bool],
                    box: tuple[float, float, float, float]) -> list[np.ndarray]:
    """Candidate points of a link's number on one drawn segment: its visible part's middle first."""
    clipped = _clip(a, b, box)
    if clipped is None:
        return []
    p, q = clipped
    return [p + t * (q - p) for t in (0.5, 0.38, 0.62, 0.28, 0.72, 0.2, 0.8)]


def draw_plane_view(scene: Scene, kennedy: bool = False, fig: Figure | None = None) -> Figure:
    """Draw a scene on the reference plane x = 1.

    Parameters
    ----------
    scene : Scene
    kennedy : bool
        Also draw the Kennedy great circles (straight lines here) through the poles.
    fig : Figure, optional

    Returns
    -------
    matplotlib.figure.Figure
        The plane's axes first; the labels on an overlay axes (pixels) over them; pole
        markers carry the gid "pole", joint markers "joint".
    """
    fig = fig or new_figure()
    ax = fig.add_axes((0.075, 0.085, DRAW_RIGHT - 0.085, LABELS_TOP - 0.085 - 0.01))
    joints = [(jm, _project(jm.point)) for jm in scene.joints]
    poles = [(pm, _project(pm.point)) for pm in scene.poles if pm.point is not None and pm.determined]
    ymin, ymax, zmin, zmax, far = _window([pr for _, pr in joints] + [pr for _, pr in poles])
    window = (ymin, ymax, zmin, zmax)
    centre = np.array([(ymin + ymax) / 2, (zmin + zmax) / 2])

    ax.axhline(0.0, color="#b0b8c0", lw=0.8, zorder=0)
    ax.axvline(0.0, color="#b0b8c0", lw=0.8, zorder=0)
    ax.grid(True, color="#eeeeee", lw=0.6, zorder=0)
    ax.plot([0], [0], marker="+", ms=C_MS, color="#506070", zorder=1)
    # (text, point in data coordinates, kind, style, candidate points of a link number)
    pending: list[tuple[str, np.ndarray, str, dict[str, Any], list[np.ndarray]]] = []
    pending.append(("C (1, 0, 0)", np.zeros(2), "note", {"fontsize": 9, "color": "#506070"}, []))
    marks: list[tuple[np.ndarray, float]] = [(np.zeros(2), C_MS)]  # point and marker diameter (points)

    if kennedy:
        for circle in scene.kennedy:
            _line(ax, circle.normal, color=KENNEDY_COLOR, lw=0.9, ls=(0, (1, 2)), zorder=2)

    for guide in scene.guides:
        _curve(ax, circle_points(guide.axis, guide.radius, 721), color=GUIDE_COLOR, lw=1.0, ls=(0, (5, 2)),
               zorder=2)
        _curve(ax, circle_points(guide.axis, guide.radius, 21, start=guide.at, span=np.radians(8)),
               color=link_color(guide.links[1]), lw=7.0, alpha=0.8, solid_capstyle="butt", zorder=3)

    for link in scene.links:
        verts = [_project(v) for v in link.vertices]
        if len(verts) < 2:
            continue
        color = link_color(link.number, link.frame)
        pairs = list(zip(verts, verts[1:] + verts[:1])) if link.closed else list(itertools.pairwise(verts))
        for a, b in pairs:
            _segment(ax, a, b, color=color, lw=1.6 if link.frame else 3.2, ls=(0, (4, 3)) if link.frame else "-",
                     solid_capstyle="round", zorder=3)
        # candidates on the longest visible segments first
        segments = sorted((_segment_points(a, b, window) for a, b in pairs), key=lambda pts: -(
            float(np.linalg.norm(pts[2] - pts[1])) if pts else 0.0))
        along = [pt for k in range(7) for pts in segments if pts for pt in pts[k:k + 1]]
        if along:
            pending.append((str(link.number), along[0], "link", {
                "fontsize": 9, "color": color, "fontweight": "bold",
                "bbox": {"boxstyle": "circle,pad=0.15", "facecolor": "white", "edgecolor": color}}, along))

    arrows: list[tuple[np.ndarray, str, str]] = []
    for jm, (yz, inf) in joints:
        if inf or np.linalg.norm(yz) > far:
            arrows.append((yz / max(np.linalg.norm(yz), 1e-300), jm.name, JOINT_EDGE))
            continue
        ax.plot([yz[0]], [yz[1]], ls="", marker="s" if jm.type == "slider" else "o", ms=JOINT_MS, mfc="white",
                mec=JOINT_EDGE, mew=1.3, zorder=5, gid="joint")
        marks.append((yz, JOINT_MS + 1.3))
    for point, text in joint_labels(scene.joints):
        yz, inf = _project(point)
        if not inf and np.linalg.norm(yz) <= far:
            pending.append((wrap_joined(text, ", "), yz, "joint", {"fontsize": 8, "style": "italic",
                                                                   "color": "#333333"}, []))
    for pm, (yz, inf) in poles:
        if inf or np.linalg.norm(yz) > far:
            arrows.append((yz / max(np.linalg.norm(yz), 1e-300), pm.label, POLE_COLOR))
            continue
        if pm.primary:
            ax.plot([yz[0]], [yz[1]], ls="", marker="o", ms=PRIMARY_MS, color=POLE_COLOR, zorder=6, gid="pole")
            marks.append((yz, PRIMARY_MS))
        else:
            ax.plot([yz[0]], [yz[1]], ls="", marker="o", ms=SECONDARY_MS, mfc="white", mec=POLE_COLOR, mew=1.8,
                    zorder=6, gid="pole")
            marks.append((yz, SECONDARY_MS + 1.8))
    for point, text in pole_labels(scene.poles):
        yz, inf = _project(point)
        if not inf and np.linalg.norm(yz) <= far:
            pending.append((wrap_joined(text, " = "), yz, "pole", {"fontsize": 9, "color": POLE_COLOR,
                                                                   "fontweight": "bold"}, []))

    half = np.array([(ymax - ymin) / 2, (zmax - zmin) / 2])
    merged = _merge_arrows(arrows)
    arrow_ends: list[tuple[np.ndarray, np.ndarray]] = []
    for direction, text, color in merged:
        # from the window's centre along `direction` to the border
        with np.errstate(divide="ignore"):
            t = np.min(np.where(np.abs(direction) > 1e-12, half / np.abs(direction), np.inf))
        tip = centre + 0.97 * t * direction
        tail = tip - 0.09 * half.max() * direction
        ax.annotate("", tip, xytext=tail, arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.6}, zorder=8)
        arrow_ends.append((tail, tip))
        pending.append((wrap_joined(text, ", "), tail, "arrow", {"fontsize": 8.5, "color": color,
                                                                "fontweight": "bold"}, []))

    ax.set_xlim(ymin, ymax)
    ax.set_ylim(zmin, zmax)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("y / x")
    ax.set_ylabel("z / x")
    fig.canvas.draw()  # fixes the axes' box (equal aspect) and transform for placing the labels

    def to_display(p: np.ndarray) -> tuple[float, float]:
        d = ax.transData.transform((float(p[0]), float(p[1])))
        return float(d[0]), float(d[1])

    region = ax.get_window_extent()
    overlay = overlay_axes(fig, region)
    rank = {"link": 0, "pole": 1, "arrow": 2}
    labels = [PendingLabel(text, to_display(p), style, kind, [to_display(q) for q in along])
              for text, p, kind, style, along in sorted(pending, key=lambda e: rank.get(e[2], 3))]
    boxes = [marker_box(to_display(p), points_to_pixels(fig, size)) for p, size in marks]
    for tail, tip in arrow_ends:  # the arrows, as boxes for the labels to avoid
        (x0, y0), (x1, y1) = to_display(tail), to_display(tip)
        boxes.append(Bbox.from_extents(min(x0, x1) - 3, min(y0, y1) - 3, max(x0, x1) + 3, max(y0, y1) + 3))
    place_labels(fig, overlay, labels, boxes, region)

    legend(fig, scene, kennedy, arrows=bool(merged))
    badge(fig, scene.type, scene.badge_text())
    title = scene.title
    if scene.inputs:
        title += "   " + ", ".join(f"{k} = {v:+.1f}°" for k, v in scene.inputs.items())
    fig.text(0.5, 0.975, title, ha="center", va="top", fontsize=13)
    fig.text(DRAW_RIGHT / 2, 0.012, "reference plane x = 1 (central projection of the positive hemisphere); "
             "arrows: points at infinity or far out, in their direction", ha="center", va="bottom", fontsize=7.5,
             color="#666666")
    return fig


def _merge_arrows(arrows: list[tuple[np.ndarray, str, str]]) -> list[tuple[np.ndarray, str, str]]:
    """Arrows of (nearly) one direction share one arrow and one label."""
    out: list[tuple[np.ndarray, list[str], str]] = []
    for d, text, color in arrows:
        for k, (d2, texts, c2) in enumerate(out):
            if float(d @ d2) > np.cos(np.radians(4)):
                texts.append(text)
                out[k] = (d2, texts, POLE_COLOR if POLE_COLOR in (color, c2) else c2)
                break
        else:
            out.append((d, [text], color))
    return [(d, ", ".join(t), c) for d, t, c in out]
