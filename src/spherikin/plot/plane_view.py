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

from .. import geometry
from ._mpl import badge, legend, new_figure
from .labels import Label, offset_label, place, point_boxes
from .scene import Scene, circle_points, joint_labels, pole_labels
from .style import GUIDE_COLOR, JOINT_EDGE, KENNEDY_COLOR, POLE_COLOR, link_color

#: Far points beyond this multiple of the typical radius are shown as border arrows.
FAR_FACTOR = 4.0
LONG = 1e4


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
    """
    fig = fig or new_figure()
    ax = fig.add_axes((0.07, 0.08, 0.64, 0.8))
    joints = [(jm, _project(jm.point)) for jm in scene.joints]
    poles = [(pm, _project(pm.point)) for pm in scene.poles if pm.point is not None and pm.determined]
    ymin, ymax, zmin, zmax, far = _window([pr for _, pr in joints] + [pr for _, pr in poles])
    centre = np.array([(ymin + ymax) / 2, (zmin + zmax) / 2])

    ax.axhline(0.0, color="#b0b8c0", lw=0.8, zorder=0)
    ax.axvline(0.0, color="#b0b8c0", lw=0.8, zorder=0)
    ax.grid(True, color="#eeeeee", lw=0.6, zorder=0)
    ax.plot([0], [0], marker="+", ms=10, color="#506070", zorder=1)
    c_label = ax.annotate("C (1, 0, 0)", (0, 0), xytext=(-5, -12), ha="right", textcoords="offset points", fontsize=9,
                          color="#506070")
    placeable: list[Label] = []
    fixed: list[Any] = []
    marks: list[tuple[float, float]] = [(0.0, 0.0)]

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
        clipped = [_clip(a, b, (ymin, ymax, zmin, zmax)) for a, b in pairs]
        visible = [v for v in clipped if v is not None]
        if visible:
            p, q = max(visible, key=lambda v: float(np.linalg.norm(v[1] - v[0])))
            mid = p + (0.3 if link.frame else 0.5) * (q - p)
            fixed.append(ax.annotate(str(link.number), (float(mid[0]), float(mid[1])), ha="center", va="center", fontsize=9, color=color,
                            fontweight="bold", zorder=6,
                            bbox={"boxstyle": "circle,pad=0.15", "facecolor": "white", "edgecolor": color}))

    arrows: list[tuple[np.ndarray, str, str]] = []
    for jm, (yz, inf) in joints:
        if inf or np.linalg.norm(yz) > far:
            arrows.append((yz / max(np.linalg.norm(yz), 1e-300), jm.name, JOINT_EDGE))
            continue
        ax.plot([yz[0]], [yz[1]], ls="", marker="s" if jm.type == "slider" else "o", ms=8, mfc="white",
                mec=JOINT_EDGE, mew=1.3, zorder=5)
    for point, text in joint_labels(scene.joints):
        yz, inf = _project(point)
        if not inf and np.linalg.norm(yz) <= far:
            placeable.append(offset_label(ax.annotate(
                text, (float(yz[0]), float(yz[1])), xytext=(-9, -12), textcoords="offset points", fontsize=8,
                style="italic", color="#333333", zorder=7), base=(6.0, 6.0)))
    for pm, (yz, inf) in poles:
        if inf or np.linalg.norm(yz) > far:
            arrows.append((yz / max(np.linalg.norm(yz), 1e-300), pm.label, POLE_COLOR))
            continue
        if pm.primary:
            ax.plot([yz[0]], [yz[1]], ls="", marker="o", ms=4.5, color=POLE_COLOR, zorder=6)
        else:
            ax.plot([yz[0]], [yz[1]], ls="", marker="o", ms=9, mfc="white", mec=POLE_COLOR, mew=1.8, zorder=6)
    for point, text in pole_labels(scene.poles):
        yz, inf = _project(point)
        if not inf and np.linalg.norm(yz) <= far:
            placeable.insert(0, offset_label(ax.annotate(
                text, (float(yz[0]), float(yz[1])), xytext=(6, 5), textcoords="offset points", fontsize=9,
                color=POLE_COLOR, fontweight="bold", zorder=7)))

    half = np.array([(ymax - ymin) / 2, (zmax - zmin) / 2])
    for direction, text, color in _merge_arrows(arrows):
        # from the window's centre along `direction` to the border
        with np.errstate(divide="ignore"):
            t = np.min(np.where(np.abs(direction) > 1e-12, half / np.abs(direction), np.inf))
        tip = centre + 0.97 * t * direction
        tail = tip - 0.09 * half.max() * direction
        ax.annotate("", tip, xytext=tail, arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.6}, zorder=8)
        ax.annotate(text, tail, xytext=(-6 * direction[0] * 3, -6 * direction[1] * 3), textcoords="offset points",
                    ha="center", va="center", fontsize=8.5, color=color, fontweight="bold", zorder=8)

    ax.set_xlim(ymin, ymax)
    ax.set_ylim(zmin, zmax)
    ax.set_aspect("equal", adjustable="box")
    fig.canvas.draw()  # fixes the axes' transform for measuring the labels
    marks += [tuple(yz) for _, (yz, inf) in joints + poles if not inf and np.linalg.norm(yz) <= far]
    placeable.append(offset_label(c_label, base=(5.0, 6.0)))
    place(fig, placeable, fixed, point_boxes([tuple(ax.transData.transform(m)) for m in marks]))
    ax.set_xlabel("y / x")
    ax.set_ylabel("z / x")
    legend(fig, scene, kennedy)
    badge(fig, scene.type, scene.badge_text())
    title = scene.title
    if scene.inputs:
        title += "   " + ", ".join(f"{k} = {v:+.1f}°" for k, v in scene.inputs.items())
    fig.text(0.5, 0.975, title, ha="center", va="top", fontsize=13)
    fig.text(0.39, 0.015, "reference plane x = 1 (central projection of the positive hemisphere); "
             "arrows: points at infinity or far out, in their direction", ha="center", va="bottom", fontsize=8,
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
