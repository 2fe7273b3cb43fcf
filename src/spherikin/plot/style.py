"""Colours and marks shared by every figure (matplotlib and plotly alike)."""

from __future__ import annotations

from typing import Any

#: One colour per link number (the frame is drawn in grey).
LINK_COLORS = (
    "#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b",
    "#e377c2", "#17becf", "#bcbd22", "#d62728", "#7f7f7f",
)
FRAME_COLOR = "#555555"
POLE_COLOR = "#c0392b"
JOINT_EDGE = "#222222"
KENNEDY_COLOR = "#7a7a7a"
GUIDE_COLOR = "#333333"
SPHERE_COLOR = "#b8c4d0"
#: The infinity great circle x = 0 (docs/method.md), spelled out.
IGC_NAME = "IGC (infinity great circle)"

#: Singularity type -> badge colour.
TYPE_COLORS = {
    "none": "#2e8b57",
    "I": "#e67e22",
    "II": "#c0392b",
    "III": "#8e44ad",
    "n/a": "#7f8c8d",
    "not assembled": "#95a5a6",
}

#: Colour and line style of each measure curve of a sweep figure, in turn: no orange, red
#: or purple (the types' colours, which mark the singular poses).
MEASURE_STYLES: tuple[tuple[str, Any], ...] = (
    ("#1f77b4", "-"),
    ("#2ca02c", (0, (6, 2))),
    ("#17becf", (0, (1, 1.3))),
    ("#8c564b", (0, (7, 2, 1.5, 2))),
    ("#555555", (0, (3, 1.5))),
    ("#bcbd22", (0, (8, 2, 1, 2, 1, 2))),
    ("#006d5b", (0, (2, 1))),
    ("#6b8e23", (0, (10, 3))),
)
#: The ratio curves (one per sub-mechanism where there are several): navy, by line style.
RATIO_STYLES: tuple[tuple[str, Any], ...] = (("#1f3b73", "-"), ("#1f3b73", (0, (5, 2))), ("#1f3b73", (0, (1, 1.2))), ("#1f3b73", (0, (6, 2, 1, 2))))

#: Integer codes of the map datasets (variable ``type``).
TYPE_CODES = {-1: "not assembled", 0: "none", 1: "I", 2: "II", 3: "III"}


def link_color(number: int, frame: bool = False) -> str:
    """Colour of link `number` (grey for the frame)."""
    if frame:
        return FRAME_COLOR
    return LINK_COLORS[(number - 1) % len(LINK_COLORS)]


def type_label(kind: str) -> str:
    """``type II``, ``none``, ``not analysed``."""
    if kind in ("none", "not assembled"):
        return kind
    if kind == "n/a":
        return "not analysed"
    return f"type {kind}"
