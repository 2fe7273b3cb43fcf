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
#: the witnesses' dots and the map's curves (by type)
WITNESS = "#7f0000"
CURVES = {"II": "#0d47a1", "I": "#ff8f00"}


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
    from matplotlib.lines import Line2D

    handles: list[Any] = [Patch(facecolor=COLORS[k], label=k, hatch="//" if k == "unassembled" else None)
                          for k in COLORS]
    if wx:
        ax.plot(wx, wy, "o", color=WITNESS, markersize=2.0, zorder=4)
        handles.append(Line2D([], [], marker="o", color=WITNESS, linestyle="none", markersize=4, label="witness"))
    drawn = set()
    (bx0, bx1), (by0, by1) = cert["inputs"][names[0]], cert["inputs"][names[-1]]
    for xs, ys, kind in curves:
        ax.plot(xs, ys, "-", color=CURVES.get(kind, CURVES["I"]), linewidth=1.1, zorder=5)
        if any(bx0 <= x <= bx1 and by0 <= y <= by1 for x, y in zip(xs, ys)):  # in the legend if seen
            drawn.add(kind if kind in CURVES else "I")
    for kind in sorted(drawn, key=lambda k: k != "II"):
        handles.append(Line2D([], [], color=CURVES[kind], linewidth=1.5, label=f"type {kind} curve (map)"))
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
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.1 if len(names) == 2 else -0.45),
              ncol=4, frameon=False, fontsize=9)
    types = "+".join(cert.get("types", ["II"]))
    ax.set_title(f"certified against type {types}: {cert['verdict']}, {100 * cert['free_fraction']:.1f} % free")
    fig.tight_layout()
    return fig


def map_curves(path: str | Path, names: Sequence[str],
               expect: dict[str, Any] | None = None) -> list[tuple[list[float], list[float], str]]:
    """The traced curves (degrees, type) of a map over the inputs `names`.

    Parameters
    ----------
    path : path
    names : sequence of str
    expect : dict, optional
        What the map's stored spec must say: ``mechanism`` (the file as
        :func:`spherikin.spec.mechanism_as_dict` writes it), ``branch`` (an index) and
        ``held`` (degrees of the inputs held): a map of another mechanism, branch or
        slice is refused.

    Raises
    ------
    InputError
        (argument ``"curves"``) where the file is not a map with curves over these two
        inputs, or differs from `expect`.
    """
    import xarray as xr

    if len(names) != 2:
        raise InputError(f"a map's curves are drawn over a paving of two inputs, this one has {len(names)}",
                         "curves", value=str(path))
    try:
        ds = xr.open_dataset(path)
    except (OSError, ValueError):
        raise InputError("not a NetCDF dataset of spherikin map", "curves", value=str(path)) from None
    with ds:
        need = ["curve_id", "curve_type"] + [f"curve_{n}" for n in names]
        missing = [v for v in need if v not in ds.variables]
        if missing:
            has = sorted(str(v)[len("curve_"):] for v in ds.variables
                         if str(v).startswith("curve_") and v not in ("curve_id", "curve_type"))
            raise InputError(f"no traced curves over {' and '.join(names)} in this file (missing "
                             f"{', '.join(missing)}; its curves are over: {', '.join(has) or 'none'})",
                             "curves", value=str(path))
        if expect:
            _check_spec(ds.attrs, expect, str(path))
        ids = ds["curve_id"].values
        out = []
        for cid in sorted(set(ids.tolist())):
            sel = ids == cid
            out.append((ds[f"curve_{names[0]}"].values[sel].tolist(), ds[f"curve_{names[1]}"].values[sel].tolist(),
                        str(ds["curve_type"].values[sel][0])))
    return out


def _check_spec(attrs: Any, expect: dict[str, Any], path: str) -> None:
    try:
        spec = json.loads(str(attrs.get("spec", "")))
    except ValueError:
        spec = None
    if not isinstance(spec, dict):
        raise InputError("a dataset without the spec of spherikin map", "curves", value=path)
    if "mechanism" in expect and spec.get("mechanism") != expect["mechanism"]:
        raise InputError("a map of another mechanism (its stored file differs from this one)", "curves", value=path)
    if "branch" in expect and int(attrs.get("branch", -1)) != int(expect["branch"]):
        raise InputError(f"a map of assembly branch {attrs.get('branch')}, this paving is of branch "
                         f"{expect['branch']}", "curves", value=path)
    if "held" in expect:
        got = {k: float(v) for k, v in (spec.get("held") or {}).items()}
        want = {k: float(v) for k, v in expect["held"].items() if k in got or float(v) != 0.0}
        if set(got) - set(want) or any(abs(got.get(k, 0.0) - v) > 1e-9 for k, v in want.items()):
            raise InputError(f"a map holding {got or 'nothing'} (degrees), this paving holds {want or 'nothing'}",
                             "curves", value=path)


def paving_figure_of(cert: dict[str, Any], out: str | Path,
                     curves: Sequence[tuple[list[float], list[float], str]] = ()) -> Path:
    """Write the figure of a certificate (its JSON as a dict) to `out`, with curves
    (:func:`map_curves`) over it."""
    check_format(out)
    return save(paving_figure(cert, curves), out)


def write_paving_figure(path: str | Path, out: str | Path, curves_from: str | Path | None = None) -> Path:
    """Write the figure of the certificate at `path` to `out` (.png, .svg, .pdf).

    Parameters
    ----------
    path : path
        The JSON of ``spherikin certify --json`` (or ``--out``).
    out : path
    curves_from : path, optional
        A map (NetCDF of ``spherikin map``) whose traced curves are drawn over it: over
        the certificate's two inputs, holding the others where the certificate does
        (its ``held``, where it records them). The JSON does not name the mechanism:
        the map must be of the same file and branch.
    """
    cert = read_certificate(path)
    if cert is None:
        raise InputError("not the JSON of spherikin certify", "data", value=str(path))
    expect = {"held": cert["held"]} if isinstance(cert.get("held"), dict) else None
    curves = [] if curves_from is None else map_curves(curves_from, list(cert["inputs"]), expect)
    return paving_figure_of(cert, out, curves)


__all__ = ["COLORS", "map_curves", "paving_figure", "paving_figure_of", "read_certificate", "write_paving_figure"]
