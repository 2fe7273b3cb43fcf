"""The figure of a certificate (`spherikin certify --json`): its boxes over the inputs.

Free boxes green, singular red (their witnesses as dots), undecided grey, unassembled
light grey hatched; for two inputs, the singularity curves of a map (`spherikin map`)
may be drawn over them.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..errors import InputError
from ._mpl import Figure, check_format, new_figure, save

#: Fill colours of the kinds of box.
COLORS = {"free": "#4caf50", "singular": "#e53935", "undecided": "#9e9e9e", "unassembled": "#e0e0e0"}


def read_certificate(path: str | Path) -> dict[str, Any] | None:
    """The JSON of `spherikin certify` at `path`, or None where the file is something else."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if isinstance(data, dict) and "verdict" in data and "free" in data and "inputs" in data:
        return data
    return None


def paving_figure(cert: dict[str, Any], curves: Sequence[tuple[list[float], list[float], str]] = ()) -> Figure:
    """Draw a certificate of one or two inputs.

    Parameters
    ----------
    cert : dict
        The JSON of ``spherikin certify --json``.
    curves : sequence of (xs, ys, type)
        Traced singularity curves to draw over a 2-D paving (degrees).

    Raises
    ------
    InputError
        For a certificate of three inputs.
    """
    names = list(cert["inputs"])
    if len(names) > 2:
        raise InputError("a certificate of three inputs is not drawn; certify two at a time", "data")
    fig = new_figure((8.0, 6.5 if len(names) == 2 else 2.8))
    ax = fig.add_subplot(1, 1, 1)
    kinds = [("unassembled", cert["unassembled"]), ("undecided", cert["undecided"]), ("free", cert["free"]),
             ("singular", [s["box"] for s in cert["singular"]])]
    from matplotlib.patches import Patch, Rectangle

    for kind, boxes in kinds:
        for b in boxes:
            x0, x1 = b[names[0]]
            y0, y1 = b[names[1]] if len(names) == 2 else (0.0, 1.0)
            edge = "white" if len(names) == 2 else COLORS[kind]
            ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor=COLORS[kind], edgecolor=edge,
                                   linewidth=0.3, hatch="//" if kind == "unassembled" else None))
    wx = [s["witness"][names[0]] for s in cert["singular"]]
    wy = [s["witness"][names[1]] for s in cert["singular"]] if len(names) == 2 else [0.5] * len(wx)
    if wx:
        ax.plot(wx, wy, "o", color="#7f0000", markersize=2.5, label="witness")
    for xs, ys, kind in curves:
        ax.plot(xs, ys, "-", color="black" if kind == "II" else "#1565c0", linewidth=1.0)
    x0, x1 = cert["inputs"][names[0]]
    ax.set_xlim(x0, x1)
    ax.set_xlabel(f"{names[0]} (degrees, offset)")
    if len(names) == 2:
        y0, y1 = cert["inputs"][names[1]]
        ax.set_ylim(y0, y1)
        ax.set_ylabel(f"{names[1]} (degrees, offset)")
        ax.set_aspect("equal", adjustable="box")
    else:
        ax.set_ylim(0, 1)
        ax.set_yticks([])
    handles = [Patch(facecolor=COLORS[k], label=k) for k in COLORS]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.18 if len(names) == 2 else -0.45),
              ncol=4, frameon=False)
    types = "+".join(cert.get("types", ["II"]))
    ax.set_title(f"certified against type {types}: {cert['verdict']}, {100 * cert['free_fraction']:.1f} % free")
    fig.tight_layout()
    return fig


def write_paving_figure(path: str | Path, out: str | Path, curves_from: str | Path | None = None) -> Path:
    """Write the figure of the certificate at `path` to `out` (.png, .svg, .pdf).

    Parameters
    ----------
    path : path
        The JSON of ``spherikin certify --json`` (or ``--out``).
    out : path
    curves_from : path, optional
        A map (NetCDF of ``spherikin map``) whose traced curves are drawn over it.
    """
    cert = read_certificate(path)
    if cert is None:
        raise InputError("not the JSON of spherikin certify", "data", value=str(path))
    curves: list[tuple[list[float], list[float], str]] = []
    if curves_from is not None:
        import xarray as xr

        names = list(cert["inputs"])
        with xr.open_dataset(curves_from) as ds:
            ids = ds["curve_id"].values
            for cid in sorted(set(ids.tolist())):
                sel = ids == cid
                curves.append((ds[f"curve_{names[0]}"].values[sel].tolist(),
                               ds[f"curve_{names[1]}"].values[sel].tolist(), str(ds["curve_type"].values[sel][0])))
    check_format(out)
    return save(paving_figure(cert, curves), out)


__all__ = ["COLORS", "paving_figure", "read_certificate", "write_paving_figure"]
