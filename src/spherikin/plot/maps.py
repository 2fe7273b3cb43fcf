"""Map and sweep figures from the Dataset of ``spherikin map`` and ``spherikin sweep``.

The Dataset layout (see :mod:`spherikin.sweeps`):

* dims: the swept input joint names (e.g. ``A1``, ``A2``), coordinates in degrees;
* ``ratio`` (NaN where undefined), ``type`` (int8: 0 none, 1 I, 2 II, 3 III, -1 not
  assembled), ``assembled`` (bool), ``branch`` (int), ``measure_<cond>`` per condition;
* located singular poses on dim ``singular``: ``singular_<input>`` (degrees),
  ``singular_type`` (str), ``singular_conditions`` (str);
* traced 2-D singularity curves as polylines on dim ``curve_point``: ``curve_id``,
  ``curve_<input>`` (degrees) for the two inputs, ``curve_type`` (str).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ..errors import InputError
from ._mpl import new_figure
from .style import MEASURE_STYLES, RATIO_STYLES, TYPE_COLORS

UNASSEMBLED_GREY = "#bdbdbd"
SPECIAL_DIMS = ("singular", "curve_point")


def input_dims(ds: Any) -> list[str]:
    """The swept input dimensions of a dataset, in order.

    Raises
    ------
    InputError
        If the dataset has neither ``type`` nor ``ratio``.
    """
    for var in ("type", "ratio", "assembled"):
        if var in ds.data_vars:
            return [str(d) for d in ds[var].dims]
    raise InputError("the dataset has no 'type' or 'ratio' variable: not written by spherikin sweep or map")


def measure_names(ds: Any) -> list[str]:
    """Condition names of the ``measure_<cond>`` variables (``8a``, ``rank_II``, ...)."""
    return [str(v)[len("measure_"):] for v in ds.data_vars if str(v).startswith("measure_")]


def _measure(ds: Any, measure: str | None) -> tuple[np.ndarray | None, str]:
    names = measure_names(ds)
    if not names:
        return None, ""
    if measure is None:
        stack = np.stack([np.asarray(ds[f"measure_{n}"].values, dtype=float) for n in names])
        with np.errstate(invalid="ignore"):
            all_nan = np.all(np.isnan(stack), axis=0)
            values = np.where(all_nan, np.nan, np.nanmin(np.where(np.isnan(stack), np.inf, stack), axis=0))
        return values, "smallest measure"
    key = measure.removeprefix("measure_")
    if key not in names:
        raise InputError(f"the dataset has {', '.join(names)}", "measure", value=measure)
    return np.asarray(ds[f"measure_{key}"].values, dtype=float), f"measure {key}"


def _assembled(ds: Any) -> np.ndarray:
    if "assembled" in ds.data_vars:
        return np.asarray(ds["assembled"].values, dtype=bool)
    if "type" in ds.data_vars:
        return np.asarray(ds["type"].values) >= 0
    return np.isfinite(np.asarray(ds["ratio"].values, dtype=float))


def _singular(ds: Any, dims: list[str]) -> list[tuple[tuple[float, ...], str, str]]:
    if "singular" not in ds.dims:
        return []
    n = ds.sizes["singular"]
    out = []
    for k in range(n):
        coords = tuple(float(ds[f"singular_{d}"].values[k]) if f"singular_{d}" in ds else np.nan for d in dims)
        kind = str(ds["singular_type"].values[k]) if "singular_type" in ds else "?"
        conds = str(ds["singular_conditions"].values[k]) if "singular_conditions" in ds else ""
        out.append((coords, kind, conds))
    return out


def singular_rows(ds: Any) -> list[list[str]]:
    """Table rows (pose, type, conditions) of the located singular poses of a dataset."""
    dims = input_dims(ds)
    rows = []
    for coords, kind, conds in _singular(ds, dims):
        pose = ", ".join(f"{d} = {c:.6f}°" for d, c in zip(dims, coords))
        rows.append([pose, kind, conds])
    return rows


def _title(ds: Any, what: str) -> str:
    name = ds.attrs.get("mechanism") or ds.attrs.get("name") or ""
    return f"{name}: {what}" if name else what


def map_figure(ds: Any, measure: str | None = None, fig: Figure | None = None) -> Figure:
    """A 2-D singularity map: measure shading, type regions, unassembled grey, curves.

    Parameters
    ----------
    ds : xarray.Dataset
        Of ``spherikin map`` (two input dims).
    measure : str, optional
        Condition whose measure shades the map (``8b``, ``rank_II``...); the smallest of
        all measures (the distance to the nearest condition) by default.
    fig : Figure, optional

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        If the dataset is not a 2-D map (use :func:`sweep_figure` for 1-D).
    """
    dims = input_dims(ds)
    if len(dims) != 2:
        raise InputError(f"a map needs a dataset with two input dimensions, got {dims}")
    xd, yd = dims
    x = np.asarray(ds[xd].values, dtype=float)
    y = np.asarray(ds[yd].values, dtype=float)
    fig = fig or new_figure((9.0, 7.5))
    ax = fig.add_axes((0.08, 0.09, 0.57, 0.78))
    values, label = _measure(ds, measure)
    assembled = _assembled(ds)
    if values is not None:
        with np.errstate(divide="ignore", invalid="ignore"):
            shade = np.log10(np.where(values > 0, values, np.nan))
        shade = np.where(assembled, shade, np.nan)
        finite = shade[np.isfinite(shade)]
        if finite.size:
            hi = float(finite.max())
            lo = max(float(np.percentile(finite, 2)), hi - 4.0)  # four decades: near-singular is dark
            hi = max(hi, lo + 1e-9)
            mesh = ax.pcolormesh(x, y, shade.T, shading="nearest", cmap="viridis", vmin=lo, vmax=hi, zorder=1)
            cbar = fig.colorbar(mesh, cax=fig.add_axes((0.745, 0.09, 0.025, 0.78)))
            cbar.set_label(f"log10 {label}")
            if finite.size > 4 and np.ptp(finite) > 1e-6 and len(x) > 2 and len(y) > 2:
                ax.contour(x, y, shade.T, levels=6, colors="white", linewidths=0.6, alpha=0.7, zorder=2)
    if "type" in ds.data_vars:
        codes = np.asarray(ds["type"].values, dtype=float)
        singular_cells = np.where(np.isin(codes, (1, 2, 3)), codes, np.nan)
        if np.isfinite(singular_cells).any():
            cmap = ListedColormap([TYPE_COLORS["I"], TYPE_COLORS["II"], TYPE_COLORS["III"]])
            ax.pcolormesh(x, y, singular_cells.T, shading="nearest", cmap=cmap, vmin=0.5, vmax=3.5, zorder=3)
    grey = np.where(assembled, np.nan, 1.0)
    if np.isfinite(grey).any():
        ax.pcolormesh(x, y, grey.T, shading="nearest", cmap=ListedColormap([UNASSEMBLED_GREY]), vmin=0, vmax=2,
                      zorder=4)
    present = set(np.unique(np.asarray(ds["type"].values)).tolist()) if "type" in ds.data_vars else set()
    handles: list[Any] = [Patch(color=TYPE_COLORS[k], label=f"type {k} cells")
                          for code, k in ((1, "I"), (2, "II"), (3, "III")) if code in present]
    if not assembled.all():
        handles.append(Patch(color=UNASSEMBLED_GREY, label="not assembled"))
    if "curve_point" in ds.dims and f"curve_{xd}" in ds and f"curve_{yd}" in ds:
        ids = np.asarray(ds["curve_id"].values) if "curve_id" in ds else np.zeros(ds.sizes["curve_point"], int)
        kinds = np.asarray(ds["curve_type"].values).astype(str) if "curve_type" in ds else np.full(len(ids), "?")
        cx = np.asarray(ds[f"curve_{xd}"].values, dtype=float)
        cy = np.asarray(ds[f"curve_{yd}"].values, dtype=float)
        seen: set[str] = set()
        for cid in np.unique(ids):
            sel = ids == cid
            kind = str(kinds[sel][0])
            color = TYPE_COLORS.get(kind, "#000000")
            ax.plot(cx[sel], cy[sel], color="white", lw=4.0, zorder=5)
            ax.plot(cx[sel], cy[sel], color=color, lw=2.0, zorder=6)
            if kind not in seen:
                seen.add(kind)
                handles.append(Line2D([], [], color=color, lw=2.0, label=f"type {kind} curve"))
    marks = _singular(ds, dims)
    if marks:
        for coords, kind, _ in marks:
            ax.plot([coords[0]], [coords[1]], ls="", marker="D", ms=6, mfc=TYPE_COLORS.get(kind, "#000"),
                    mec="white", zorder=7)
        handles.append(Line2D([], [], ls="", marker="D", ms=6, mfc="#555", mec="white", label="singular pose"))
    ax.set_xlim(float(x.min()), float(x.max()))
    ax.set_ylim(float(y.min()), float(y.max()))
    ax.set_xlabel(f"{xd}: offset from the file's pose (degrees)")
    ax.set_ylabel(f"{yd}: offset from the file's pose (degrees)")
    absolute_axis(ax, ds, xd, "x")
    absolute_axis(ax, ds, yd, "y")
    ax.set_title(_title(ds, "singularity map"), pad=28)
    fig.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.83, 0.88), frameon=False, fontsize=8.5)
    return fig


#: Two measures whose logarithms differ by no more than this (decades) over the whole sweep
#: draw as one curve: far below a pixel of the log axis.
SAME_MEASURE_DECADES = 1e-3


def identical_measures(curves: dict[str, np.ndarray]) -> list[list[str]]:
    """Groups of measures that are one curve on the figure: NaN (not drawn) at the same
    samples and within :data:`SAME_MEASURE_DECADES` of each other on the log axis elsewhere.

    Parameters
    ----------
    curves : dict of str to ndarray
        The values as drawn (NaN where not drawn).

    Returns
    -------
    list of list of str
        In the order given; each group in the order given.
    """
    groups: list[list[str]] = []
    logs = {}
    for name, v in curves.items():
        with np.errstate(divide="ignore", invalid="ignore"):
            logs[name] = np.log10(np.where(v > 0, v, np.nan))
    for name in curves:
        for group in groups:
            a, b = logs[group[0]], logs[name]
            nan = np.isnan(a)
            if np.array_equal(nan, np.isnan(b)) and (nan.all() or float(np.max(np.abs(a[~nan] - b[~nan]))) <=
                                                     SAME_MEASURE_DECADES):
                group.append(name)
                break
        else:
            groups.append([name])
    return groups


def _ratio_curves(ds: Any, assembled: np.ndarray) -> list[tuple[str, np.ndarray]]:
    """The ratio, or (several inputs) the ratio of each sub-mechanism, where any is finite."""
    out = []
    if "ratio" in ds.data_vars:
        ratio = np.where(assembled, np.asarray(ds["ratio"].values, dtype=float), np.nan)
        if np.isfinite(ratio).any():
            return [("ratio", ratio)]
    for name in ds.data_vars:
        name = str(name)
        if name.startswith("ratio_") and ds[name].ndim == 1:
            values = np.where(assembled, np.asarray(ds[name].values, dtype=float), np.nan)
            if np.isfinite(values).any():
                out.append((f"ratio, {name[len('ratio_'):]} driven", values))
    return out


def sweep_figure(ds: Any, fig: Figure | None = None) -> Figure:
    """A 1-D sweep: the ratio and the measures (log scale), singular poses marked.

    Each measure has its own colour and line style (none in the types' colours, which
    mark the singular poses); measures that are one curve over the whole sweep
    (:func:`identical_measures`) are drawn once, as "measure 8a = 9a".

    Parameters
    ----------
    ds : xarray.Dataset
        Of ``spherikin sweep`` (one input dim).
    fig : Figure, optional

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        If the dataset is not 1-D.
    """
    dims = input_dims(ds)
    if len(dims) != 1:
        raise InputError(f"a sweep figure needs a dataset with one input dimension, got {dims}")
    (xd,) = dims
    x = np.asarray(ds[xd].values, dtype=float)
    fig = fig or new_figure((9.0, 7.5))
    top = fig.add_axes((0.1, 0.55, 0.62, 0.36))
    bottom = fig.add_axes((0.1, 0.09, 0.62, 0.4), sharex=top)
    assembled = _assembled(ds)
    handles: list[Any] = []
    ratios = _ratio_curves(ds, assembled)
    finite_ratio = np.concatenate([r[np.isfinite(r)] for _, r in ratios]) if ratios else np.array([])
    for k, (label, ratio) in enumerate(ratios):
        color, ls = RATIO_STYLES[k % len(RATIO_STYLES)]
        (line,) = top.plot(x, ratio, color=color, ls=ls, lw=1.8, label=label)
        handles.append(line)
    top.axhline(0.0, color="#999999", lw=0.7)
    top.set_ylabel("ratio (output / input rate)")
    if finite_ratio.size:
        lim = float(np.percentile(np.abs(finite_ratio), 98)) * 1.3 + 1e-9
        top.set_ylim(-lim if finite_ratio.min() < 0 else min(0.0, float(finite_ratio.min())) - 0.05 * lim, lim)
    else:
        top.text(0.5, 0.5, "no ratio: several inputs, or a point output", transform=top.transAxes, ha="center",
                 va="center", color="#777777", fontsize=9)
    curves = {}
    for name in measure_names(ds):
        vals = np.where(assembled, np.asarray(ds[f"measure_{name}"].values, dtype=float), np.nan)
        curves[name] = np.where(vals > 0, vals, np.nan)
    for k, group in enumerate(identical_measures(curves)):
        color, ls = MEASURE_STYLES[k % len(MEASURE_STYLES)]
        (line,) = bottom.plot(x, curves[group[0]], lw=1.4, color=color, ls=ls, label="measure " + " = ".join(group))
        handles.append(line)
    if curves and any(np.isfinite(v).any() for v in curves.values()):
        bottom.set_yscale("log")
    bottom.set_ylabel("measures (0 where a condition holds)")
    bottom.set_xlabel(f"{xd}: offset from the file's pose (degrees)")
    absolute_axis(top, ds, xd, "x")
    for axis in (top, bottom):
        _shade_unassembled(axis, x, assembled)
        axis.grid(True, color="#eeeeee")
    top.set_xlim(float(x.min()), float(x.max()))
    marks = _singular(ds, dims)
    for coords, kind, _ in marks:
        color = TYPE_COLORS.get(kind, "#000000")
        for axis in (top, bottom):
            axis.axvline(coords[0], color=color, ls="-", lw=1.1, alpha=0.9, zorder=4)
        top.plot([coords[0]], [1.0], transform=top.get_xaxis_transform(), ls="", marker="v", ms=7, color=color,
                 clip_on=False, zorder=5)
    _singular_labels(fig, top, x, marks)
    kinds = sorted({kind for _, kind, _ in marks})
    handles += [Line2D([], [], color=TYPE_COLORS.get(k, "#000"), lw=1.1, marker="v", ms=6,
                       label=f"singular pose, type {k}") for k in kinds]
    if not assembled.all():
        handles.append(Patch(color=UNASSEMBLED_GREY, alpha=0.6, label="not assembled"))
    top.set_title(_title(ds, "sweep"), pad=12)
    fig.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.76, 0.92), frameon=False, fontsize=8.5)
    return fig


def _singular_labels(fig: Figure, ax: Any, x: np.ndarray, marks: list[tuple[tuple[float, ...], str, str]]) -> None:
    """The type and conditions of each located pose, written down its line; labels closer
    than a label's width step down in rows instead of covering each other."""
    if not marks:
        return
    width_px = ax.get_position().width * fig.get_figwidth() * fig.dpi
    span = float(x.max() - x.min()) or 1.0
    gap = span * 13.0 / width_px  # a rotated 8-point label is about 11 pixels wide
    last: list[float] = []  # per row, the last label's input
    for coords, kind, conds in sorted(marks, key=lambda m: m[0][0]):
        pos = coords[0]
        row = next((r for r, prev in enumerate(last) if pos - prev > gap), len(last))
        if row == len(last):
            last.append(pos)
        else:
            last[row] = pos
        color = TYPE_COLORS.get(kind, "#000000")
        ax.annotate(f"{kind}" + (f" ({conds})" if conds else ""), (pos, 1.0), xycoords=("data", "axes fraction"),
                    xytext=(3, -12 - 62 * row), textcoords="offset points", fontsize=8, color=color, rotation=90,
                    va="top")


def absolute_axis(ax: Any, ds: Any, dim: str, which: str) -> Any:
    """A second axis (top for x, right for y) with the input's absolute joint angle
    (the offset plus the absolute angle at the file's pose, ``angle_<input>.at_file``);
    None where the dataset does not hold it."""
    name = f"angle_{dim}"
    a0 = float(ds[name].attrs.get("at_file", np.nan)) if name in ds else np.nan
    if not np.isfinite(a0):
        return None

    def forward(v: Any) -> Any:
        return np.asarray(v) + a0

    def back(v: Any) -> Any:
        return np.asarray(v) - a0

    if which == "x":
        sec = ax.secondary_xaxis("top", functions=(forward, back))
        sec.set_xlabel(f"{dim}: absolute joint angle (degrees)", fontsize=8.5, color="#555555")
    else:
        sec = ax.secondary_yaxis("right", functions=(forward, back))
        sec.set_ylabel(f"{dim}: absolute (degrees)", fontsize=8.5, color="#555555")
    sec.tick_params(labelsize=8, colors="#555555")
    return sec


def _shade_unassembled(ax, x: np.ndarray, assembled: np.ndarray) -> None:  # type: ignore[no-untyped-def]
    if assembled.all() or len(x) < 2:
        return
    step = np.diff(x).mean() / 2
    start = None
    for k, ok in enumerate(list(assembled) + [True]):
        if not ok and start is None:
            start = k
        elif ok and start is not None:
            ax.axvspan(x[start] - step, x[k - 1] + step, color=UNASSEMBLED_GREY, alpha=0.6, lw=0)
            start = None


def dataset_figure(ds: Any, measure: str | None = None) -> Figure:
    """:func:`map_figure` for a 2-D dataset, :func:`sweep_figure` for a 1-D one, and
    :func:`~spherikin.plot.design_view.design_figure` for a dataset of ``spherikin design``."""
    from .convergence import convergence_figure, is_history
    from .design_view import design_figure, is_design

    if is_history(ds):  # spherikin optimize --history
        if measure is not None:
            raise InputError("an optimisation history has no measures to choose from", "measure", value=measure)
        return convergence_figure(ds)
    if is_design(ds):
        if measure is not None:
            raise InputError("a design dataset has no measures to choose from", "measure", value=measure)
        return design_figure(ds)
    dims = input_dims(ds)
    if len(dims) == 1:
        return sweep_figure(ds)
    if len(dims) == 2:
        return map_figure(ds, measure)
    raise InputError(f"a figure needs one or two input dimensions, got {dims}")
