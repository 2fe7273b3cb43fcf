"""matplotlib helpers shared by the static figures (Agg canvas, no pyplot state)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import InputError
from ._io import check_directory, write_atomically

try:  # matplotlib is an optional extra: spherikin[plot]
    from matplotlib import rc_context
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        "figures need matplotlib: install the plotting extra, pip install 'spherikin[plot]'"
    ) from exc

from .style import (
    GUIDE_COLOR,
    IGC_NAME,
    JOINT_EDGE,
    KENNEDY_COLOR,
    POLE_COLOR,
    TYPE_COLORS,
    link_color,
    type_label,
)

#: Size of the static figures, inches, and their resolution (pixels = inches * dpi).
FIGSIZE = (9.0, 7.5)
DPI = 110
FORMATS = {".png", ".svg", ".pdf"}
#: The sphere and plane views: the drawing and its labels keep left of DRAW_RIGHT and
#: between LABELS_BOTTOM and LABELS_TOP (figure fractions; the badge and the title are
#: above, the footnote below); the legend has the strip right of LEGEND_LEFT to itself.
DRAW_RIGHT = 0.735
LEGEND_LEFT = 0.75
LABELS_BOTTOM = 0.05
LABELS_TOP = 0.885


def new_figure(figsize: tuple[float, float] = FIGSIZE) -> Figure:
    """A figure on its own Agg canvas (no global pyplot state)."""
    fig = Figure(figsize=figsize, dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def check_format(path: str | Path) -> str:
    """The output format named by a file's suffix.

    Raises
    ------
    InputError
        For a suffix other than .png, .svg or .pdf.
    """
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise InputError(f"expected a .png, .svg or .pdf file, got suffix {suffix or '(none)'!r}", "out",
                         value=str(path))
    return suffix[1:]


def save(fig: Figure, path: str | Path) -> Path:
    """Write a figure in the format of the path's suffix (fixed pixel size, no tight crop).

    Raises
    ------
    InputError
        For an unknown suffix, a directory that does not exist or a file that cannot be
        written (``argument`` "out").
    """
    fmt = check_format(path)
    check_directory(path)

    def write(tmp: Path) -> None:
        with rc_context(DETERMINISTIC_RC):
            fig.savefig(tmp, format=fmt, dpi=DPI, facecolor="white", metadata=DETERMINISTIC_METADATA[fmt])

    return write_atomically(path, write)


#: What makes a rerun's SVG and PDF identical byte for byte: no dates, fixed ids.
DETERMINISTIC_RC: dict[Any, Any] = {"svg.hashsalt": "spherikin"}
DETERMINISTIC_METADATA: dict[str, dict[str, Any]] = {
    "png": {}, "svg": {"Date": None}, "pdf": {"CreationDate": None, "ModDate": None},
}


def badge(fig: Figure, kind: str, text: str, x: float = 0.015, y: float = 0.975) -> None:
    """The singularity badge: a coloured box in the figure's top-left corner."""
    color = TYPE_COLORS.get(kind, TYPE_COLORS["n/a"])
    fig.text(
        x, y, type_label(kind).upper() if kind in ("I", "II", "III") else type_label(kind),
        ha="left", va="top", fontsize=13, fontweight="bold", color="white",
        bbox={"boxstyle": "round,pad=0.4", "facecolor": color, "edgecolor": "none"},
    )
    if text:
        fig.text(x, y - 0.055, text, ha="left", va="top", fontsize=9, color="#333333")


def legend(fig: Figure, scene: Any, kennedy: bool, igc: bool = False, arrows: bool = False) -> Any:
    """The legend of the sphere and plane views, in its own strip right of the drawing.

    Links by the paper's numbers, pole and joint markers, guides, the Kennedy circles
    where drawn, the IGC (spelled out, once) where drawn or where arrows point to it.
    """
    from matplotlib.lines import Line2D

    handles = []
    for link in scene.links:
        color = link_color(link.number, link.frame)
        handles.append(Line2D([], [], color=color, lw=1.6 if link.frame else 3.0,
                              ls="--" if link.frame else "-", label=f"{link.number}  {link.name}"))
    handles.append(Line2D([], [], ls="", marker="o", ms=5, color=POLE_COLOR, label="primary pole (joint)"))
    handles.append(Line2D([], [], ls="", marker="o", ms=8, mfc="white", mec=POLE_COLOR, mew=1.8,
                          label="secondary pole"))
    handles.append(Line2D([], [], ls="", marker="o", ms=7, mfc="white", mec=JOINT_EDGE, label="revolute joint"))
    if scene.guides:
        handles.append(Line2D([], [], ls="", marker="s", ms=7, mfc="white", mec=JOINT_EDGE, label="slider block"))
        handles.append(Line2D([], [], color=GUIDE_COLOR, lw=1.0, ls="--", label="slider guide"))
    if kennedy and scene.kennedy:
        handles.append(Line2D([], [], color=KENNEDY_COLOR, lw=1.0, ls=":", label="Kennedy great circles"))
    if igc:
        handles.append(Line2D([], [], color="#8090a0", lw=0.8, ls="--", label=f"{IGC_NAME},\nx = 0"))
    if arrows:
        handles.append(Line2D([], [], ls="", marker=r"$\rightarrow$", ms=11, color=POLE_COLOR,
                              label=f"a point far out, or on the\n{IGC_NAME}"))
    size = 9.0 if len(handles) <= 22 else max(6.0, 9.0 * 22 / len(handles))
    return fig.legend(handles=handles, loc="center left", bbox_to_anchor=(LEGEND_LEFT, 0.5), frameon=False,
                      fontsize=size, title="links (paper's numbers)", title_fontsize=size, alignment="left")
