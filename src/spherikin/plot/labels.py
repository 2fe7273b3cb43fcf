"""Placement of the labels of the sphere and plane views: no label covers another label or a marker.

The labels of a view are drawn on a transparent overlay axes whose data coordinates are
the canvas's pixels and which covers only the drawing's area (not the legend's strip,
the badge or the footnote), so that no label can reach the legend. Then:

1. each link number sits on its link, at the first of its candidate points (the middle
   of the link first) where it covers no marker and no other number;
2. the other labels start beside their point and adjustText (:func:`adjustText.adjust_text`,
   a fixed number of iterations: deterministic) pushes them apart, off the markers and
   off the link numbers, inside the overlay;
3. a check of every label's box against every other box and marker: a label that still
   touches one moves to the nearest free place on rings around its point;
4. a label that ended away from its point gets a thin leader line to it.

:data:`PLACE` False skips steps 1-3 (each label stays beside its point); the tests use it
to show that their overlap check can fail.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from matplotlib import patheffects
from matplotlib.figure import Figure
from matplotlib.text import Text
from matplotlib.transforms import Bbox

#: Place the labels (False: leave each beside its point, for tests of the overlap check).
PLACE = True
#: Iterations of adjustText (a count, not a time limit, so that figures are reproducible).
ADJUST_ITERATIONS = 300
#: Pixels kept free around each label's box.
PAD = 1.5
#: Gap (pixels) between a label and its point where it sits beside it.
GAP = 3.0
#: A label whose box is farther than this (pixels) from its point gets a leader line.
LEADER_MIN = 7.0
#: Characters per line of a merged label before it wraps.
WRAP = 12


@dataclass
class PendingLabel:
    """A label to place.

    Attributes
    ----------
    text : str
    anchor : (float, float)
        Its point, canvas pixels.
    style : dict
        Keyword arguments of the text (fontsize, color...).
    kind : str
        "link" (a link number: stays on its link), or any other word (a movable label:
        "pole", "joint", "note").
    along : sequence of (float, float)
        A link number's candidate centres on its link (pixels), best first.
    """

    text: str
    anchor: tuple[float, float]
    style: dict[str, Any] = field(default_factory=dict)
    kind: str = "pole"
    along: Sequence[tuple[float, float]] = ()


def wrap_joined(text: str, sep: str, width: int = WRAP) -> str:
    """Break a label made of names joined by `sep` (``P10 = P42 = P63``) into lines of
    about `width` characters, each line but the last ending with the separator."""
    names = text.split(sep)
    lines: list[str] = []
    current = ""
    for name in names:
        candidate = name if not current else current + sep + name
        if current and len(candidate) > width:
            lines.append(current + sep.rstrip())
            current = name
        else:
            current = candidate
    lines.append(current)
    return "\n".join(lines)


def marker_box(xy: tuple[float, float], diameter: float) -> Bbox:
    """The box (pixels) of a round marker of `diameter` pixels centred at xy."""
    r = diameter / 2.0
    return Bbox.from_extents(xy[0] - r, xy[1] - r, xy[0] + r, xy[1] + r)


def points_to_pixels(fig: Figure, points: float) -> float:
    """A length in points (marker sizes, line widths) in canvas pixels."""
    return points * fig.dpi / 72.0


def overlay_axes(fig: Figure, region: Bbox) -> Any:
    """A transparent axes over `region` (figure pixels) whose data coordinates are pixels."""
    width, height = fig.canvas.get_width_height()
    rect = (region.x0 / width, region.y0 / height, region.width / width, region.height / height)
    overlay = fig.add_axes(rect)
    overlay.set_xlim(region.x0, region.x1)
    overlay.set_ylim(region.y0, region.y1)
    overlay.set_axis_off()
    overlay.set_zorder(10)
    return overlay


def text_box(text: Text, renderer: Any) -> Bbox:
    """The box of a text on the canvas, its frame (a bbox patch) included."""
    box = text.get_window_extent(renderer)
    patch = text.get_bbox_patch()
    if patch is not None:
        text.update_bbox_position_size(renderer)  # the frame follows the text only when drawn
        box = Bbox.union([box, patch.get_window_extent(renderer)])
    return box


def _padded(box: Bbox, pad: float = PAD) -> Bbox:
    return Bbox.from_extents(box.x0 - pad, box.y0 - pad, box.x1 + pad, box.y1 + pad)


def _area(a: Bbox, b: Bbox) -> float:
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return w * h if w > 0 and h > 0 else 0.0


def _cost(box: Bbox, others: Sequence[Bbox], region: Bbox) -> float:
    """Overlap area with the other boxes, plus the part outside the region (weighted)."""
    total = sum(_area(box, o) for o in others)
    inside = _area(box, region)
    return total + 4.0 * (box.width * box.height - inside)


def _ring_centres(anchor: tuple[float, float], w: float, h: float, steps: int = 24) -> list[tuple[float, float]]:
    """Centres for a w x h box around `anchor`: beside it first, then farther out, upper right first."""
    out: list[tuple[float, float]] = []
    angles = [math.radians(a) for a in (30, 150, -30, -150, 90, -90, 0, 180, 60, 120, -60, -120,
                                        15, 165, -15, -165, 45, 135, -45, -135, 75, 105, -75, -105)]
    for k in range(steps):
        extra = 3.0 * k
        for t in angles:
            c, s = math.cos(t), math.sin(t)
            # the box's edge at GAP + extra from the point, along the direction t
            scale = min(abs((w / 2) / c) if abs(c) > 1e-9 else math.inf, abs((h / 2) / s) if abs(s) > 1e-9 else math.inf)
            d = scale + GAP + extra
            out.append((anchor[0] + d * c, anchor[1] + d * s))
    return out


def _move(text: Text, centre: tuple[float, float]) -> None:
    text.set_horizontalalignment("center")
    text.set_verticalalignment("center")
    text.set_position(centre)


def place_labels(fig: Figure, overlay: Any, labels: Sequence[PendingLabel], markers: Sequence[Bbox],
                 region: Bbox | None = None) -> list[Text]:
    """Draw the labels on the overlay, none covering another or a marker (see the module).

    Parameters
    ----------
    fig : Figure
    overlay : Axes
        From :func:`overlay_axes`.
    labels : sequence of PendingLabel
        Link numbers first among equals; the movable ones in order of priority.
    markers : sequence of Bbox
        The markers' boxes (pixels).
    region : Bbox, optional
        Where labels may go (pixels); the overlay's area by default.

    Returns
    -------
    list of Text
        The drawn labels, in the order given.
    """
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    if region is None:
        region = overlay.get_window_extent(renderer)
    markers = [_padded(m, 0.5) for m in markers]
    texts: list[Text] = []
    for label in labels:
        style = dict(label.style)
        style.setdefault("zorder", 12)
        if "bbox" not in style:  # a white halo keeps the text legible over lines
            style.setdefault("path_effects", [patheffects.withStroke(linewidth=2.2, foreground="white")])
        t = overlay.text(label.anchor[0], label.anchor[1], label.text, ha="left", va="bottom", **style)
        texts.append(t)
    if not texts:
        return texts
    # beside the point, upper right
    for label, t in zip(labels, texts):
        box = text_box(t, renderer)
        _move(t, (label.anchor[0] + box.width / 2 + GAP + 2, label.anchor[1] + box.height / 2 + GAP))
    if not PLACE:
        _leaders(overlay, labels, texts, renderer)
        return texts

    links = [k for k, lab in enumerate(labels) if lab.kind == "link"]
    movable = [k for k, lab in enumerate(labels) if lab.kind != "link"]
    placed: list[Bbox] = []
    for k in links:
        t, label = texts[k], labels[k]
        box = text_box(t, renderer)
        best, best_cost = label.anchor, math.inf
        for c in list(label.along) or [label.anchor]:
            _move(t, c)
            cand = _padded(text_box(t, renderer))
            cost = _cost(cand, list(markers) + placed, region)
            if cost < best_cost:
                best, best_cost = c, cost
            if cost == 0.0:
                break
        _move(t, best)
        placed.append(_padded(text_box(t, renderer)))
        del box

    if movable:
        from adjustText import adjust_text

        objects = [Bbox(m.get_points()) for m in markers] + [Bbox(p.get_points()) for p in placed]
        adjust_text([texts[k] for k in movable], objects=objects or None, ax=overlay, avoid_self=False,
                    iter_lim=ADJUST_ITERATIONS, ensure_inside_axes=True, expand=(1.12, 1.3),
                    force_text=(0.2, 0.3), force_static=(0.2, 0.3), force_pull=(0.02, 0.02),
                    prevent_crossings=False, max_move=(6, 6))
    _repair(fig, labels, texts, markers, region, renderer)
    _leaders(overlay, labels, texts, renderer)
    return texts


def _shifted(box: Bbox, centre: tuple[float, float]) -> Bbox:
    """`box` moved so that its centre is `centre`."""
    hw, hh = box.width / 2, box.height / 2
    return Bbox.from_extents(centre[0] - hw, centre[1] - hh, centre[0] + hw, centre[1] + hh)


def _repair(fig: Figure, labels: Sequence[PendingLabel], texts: list[Text], markers: Sequence[Bbox],
            region: Bbox, renderer: Any) -> int:
    """Move every label that still touches a box to the nearest free place around its point
    (movable labels before link numbers).

    Returns the number of moves.
    """
    boxes = [_padded(text_box(t, renderer)) for t in texts]
    moved = 0
    order = [k for k, lab in enumerate(labels) if lab.kind != "link"] + \
            [k for k, lab in enumerate(labels) if lab.kind == "link"]
    for _ in range(3):
        changed = False
        for k in order:
            label, t = labels[k], texts[k]
            others = [b for j, b in enumerate(boxes) if j != k] + list(markers)
            box = boxes[k]
            best_cost = _cost(box, others, region)
            if best_cost == 0.0:
                continue
            inner = text_box(t, renderer)
            candidates = (list(label.along) if label.kind == "link" else []) + \
                _ring_centres(label.anchor, inner.width, inner.height)
            best = None
            for c in candidates:
                cost = _cost(_shifted(box, c), others, region)
                if cost < best_cost:
                    best, best_cost = c, cost
                if cost == 0.0:
                    break
            if best is not None:
                _move(t, best)
                boxes[k] = _padded(text_box(t, renderer))
                moved += 1
                changed = True
        if not changed:
            break
    return moved


def _leaders(overlay: Any, labels: Sequence[PendingLabel], texts: list[Text], renderer: Any) -> None:
    """A thin line from each label's point to its box, where the box is away from the point."""
    for label, t in zip(labels, texts):
        if label.kind == "link":
            continue
        box = text_box(t, renderer)
        ax_, ay = label.anchor
        # the nearest point of the box
        nx = min(max(ax_, box.x0), box.x1)
        ny = min(max(ay, box.y0), box.y1)
        dist = math.hypot(nx - ax_, ny - ay)
        if dist <= LEADER_MIN:
            continue
        ux, uy = (nx - ax_) / dist, (ny - ay) / dist
        color = t.get_color()
        overlay.plot([ax_ + 3.0 * ux, nx], [ay + 3.0 * uy, ny], color=color, lw=0.6, alpha=0.7 * (t.get_alpha() or 1.0),
                     zorder=11, solid_capstyle="butt")


def overlaps(boxes: Sequence[Bbox], markers: Sequence[Bbox] = ()) -> list[tuple[int, int | str]]:
    """Pairs of intersecting boxes ``(i, j)`` and boxes covering a marker ``(i, "marker k")``."""
    out: list[tuple[int, int | str]] = []
    for i, a in enumerate(boxes):
        for j in range(i + 1, len(boxes)):
            if _area(a, boxes[j]) > 0:
                out.append((i, j))
        for k, m in enumerate(markers):
            if _area(a, m) > 0:
                out.append((i, f"marker {k}"))
    return out
