"""The figure of a design Dataset (``spherikin design``): one panel per recorded quantity.

The Dataset (docs/json.md, "design"): one dimension per design parameter
(``B.polar``, ``B.azimuth``...), ``computed`` and ``valid`` over them, and per swept input
X ``free_range_X`` (the singularity-free range around the design's file pose),
``singular_count_X``, ``full_turn_X``; where present, ``widest_free`` and
``widest_free_ii`` over the parameters and ``input`` (the widest free intervals
anywhere in the swept range). A family's design (``spherikin design FAMILY --dim``) adds
``certified_widest_free_ii`` (with ``--certify``), ``min_transmission`` and
``inverse_condition``. Each of these that holds a value is one panel: a heatmap over two
parameters, a curve over one. The best design of each range is starred; designs that are
not valid mechanisms are grey, designs not computed (an interrupted run) hatched, full
turns ringed (outlined, dashed, on a grid of more than :data:`RING_LIMIT` designs). On a
four-bar's heatmaps the borders between its Grashof classes (``grashof_class``) are
drawn along the cells' edges, each class named where it has room.

A wrist's design (``--wrist``) adds ``free_tilt`` and ``gci``, one panel each; the
designs whose ``free_tilt`` is a lower bound (the wrist grid's tilt stop:
``free_tilt_lower_bound``) are marked with a triangle.

Where two objectives are recorded (:data:`spherikin.plot.pareto.PAIRS`: ``widest_free_ii``
or ``widest_free`` and ``min_transmission``; ``free_tilt`` and ``gci``), the last panels are
their Pareto fronts (:func:`~spherikin.plot.pareto.pareto_front`), one per pair: every
valid design a point, coloured by its Grashof class, the designs no other beats in both
joined by a step line.
"""

from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle
from matplotlib.ticker import MaxNLocator

from ..errors import InputError
from ._mpl import new_figure
from .pareto import CLASS_COLORS, pairs, pareto_data, pareto_front, pareto_panel, unswept_inputs

INVALID_GREY = "#bdbdbd"
#: Full turns are ringed on grids of at most this many designs, outlined on larger ones.
RING_LIMIT = 200
#: On grids of at most this many designs every class is named (in its deepest cell).
LABEL_ALL = 36
#: Quantities drawn, in order: the variable's name (``{X}``: a swept input), the panel's title.
QUANTITIES = (
    ("widest_free", "widest singularity-free interval of {X}"),
    ("widest_free_{X}", "widest singularity-free interval of {X}"),
    ("widest_free_ii", "widest interval of {X} free of type II"),
    ("widest_free_ii_{X}", "widest interval of {X} free of type II"),
    ("certified_widest_free_ii", "widest interval of {X} proved free of type II"),
    ("free_range_{X}", "singularity-free range of {X} about the file's pose"),
    ("singular_count_{X}", "singular poses of {X} in the swept range"),
    # over the designs only (no input): drawn once
    ("min_transmission", "smallest transmission margin (distance from a dead centre)"),
    ("inverse_condition", "1 / condition number at the file pose"),
    ("free_tilt", "largest singularity-free tilt about home (a wrist)"),
    ("gci", "global conditioning index (a wrist)"),
)
#: The quantities without units (the others are degrees or counts).
UNITLESS = ("inverse_condition", "gci")
RANGE_PREFIXES = ("widest_free", "free_range", "certified_widest")


def is_design(ds: Any) -> bool:
    """A Dataset of ``spherikin design``: its ``kind`` says so, or it holds design variables
    (``free_range_<input>`` or ``widest_free``) and no sweep variables."""
    if ds.attrs.get("kind") == "design":
        return True
    names = [str(v) for v in ds.data_vars]
    has_design = any(n.startswith(("free_range_", "widest_free")) for n in names)
    return has_design and not any(n in ("type", "ratio") for n in names)


def parameters(ds: Any) -> list[str]:
    """The design parameters (dimensions) of a design Dataset, in order."""
    listed = [p for p in str(ds.attrs.get("parameters", "")).split(",") if p]
    if listed and all(p in ds.dims for p in listed):
        return listed
    for var in ("computed", "valid"):
        if var in ds.data_vars:
            return [str(d) for d in ds[var].dims]
    raise InputError("the design dataset has no 'computed' or 'valid' variable and no 'parameters' attribute")


def _inputs(ds: Any) -> list[str]:
    listed = [x for x in str(ds.attrs.get("inputs", "")).split(",") if x]
    if listed:
        return listed
    return sorted(str(v)[len("free_range_"):] for v in ds.data_vars if str(v).startswith("free_range_"))


@dataclass(frozen=True)
class Panel:
    """One recorded quantity of one input: the variable, the input, the quantity's title
    pattern (``{X}`` the input) and its values over the parameters (NaN: none)."""

    var: str
    input: str
    pattern: str
    values: np.ndarray

    @property
    def title(self) -> str:
        return self.pattern.format(X=self.input)

    @property
    def is_count(self) -> bool:
        return self.var.startswith("singular_count")

    @property
    def units(self) -> str:
        return "" if self.var in UNITLESS else "°"


def panels(ds: Any) -> list[Panel]:
    """Each recorded quantity of each input with a finite value, in the order of :data:`QUANTITIES`
    per input. A variable over the parameters and ``input`` gives one panel per input; an
    input swept over a range of no width has none."""
    params = parameters(ds)
    out: list[Panel] = []
    inputs = _inputs(ds)
    unswept = unswept_inputs(ds)
    for x in [*inputs, ""]:
        if x in unswept:  # a range of no width: its intervals are 0
            continue
        for pattern, title in QUANTITIES:
            once = "{X}" not in pattern and "{X}" not in title
            if once != (x == ""):
                continue
            name = pattern.format(X=x)
            if name not in ds.data_vars:
                continue
            var = ds[name]
            dims = [str(d) for d in var.dims]
            extra = [d for d in dims if d not in params]
            if set(params) - set(dims) or len(extra) > 1:
                continue
            if extra:
                (dim,) = extra
                labels = [str(v) for v in ds[dim].values] if dim in ds.coords else []
                if x not in labels:
                    continue
                var = var.isel({dim: labels.index(x)})
            values = np.asarray(var.transpose(*params).values, dtype=float)
            if name.startswith("singular_count"):
                values = np.where(values < 0, np.nan, values)
            if np.isfinite(values).any():
                out.append(Panel(name, x, title, values))
    return out


def _mask(ds: Any, var: str, shape: tuple[int, ...], params: list[str]) -> np.ndarray:
    if var in ds.data_vars:
        return np.asarray(ds[var].transpose(*params).values, dtype=bool)
    return np.ones(shape, dtype=bool)


def _best(values: np.ndarray) -> tuple[int, ...] | None:
    if not np.isfinite(values).any():
        return None
    return tuple(int(i) for i in np.unravel_index(int(np.nanargmax(values)), values.shape))


def design_figure(ds: Any, fig: Figure | None = None) -> Figure:
    """The figure of a design Dataset: one panel per recorded quantity (see the module).

    Over two parameters, one heatmap per quantity and input; over one, one panel per
    quantity with a curve per input.

    Parameters
    ----------
    ds : xarray.Dataset
        Of ``spherikin design``.
    fig : Figure, optional

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        With more than two design parameters, or nothing computed to draw.
    """
    params = parameters(ds)
    if len(params) not in (1, 2):
        raise InputError(f"a design figure shows one or two design parameters; this dataset has {len(params)} "
                         f"({', '.join(params)})")
    found = panels(ds)
    if not found:
        raise InputError("the design dataset holds no computed value to draw (no free range, widest interval "
                         "or singular count)")
    fronts = [f for f in (pareto_data(ds, x, y, tuple(params)) for x, y in pairs(ds)) if f is not None]
    coords = [np.asarray(ds[p].values, dtype=float) for p in params]
    shape = tuple(len(c) for c in coords)
    valid = _mask(ds, "valid", shape, params)
    computed = _mask(ds, "computed", shape, params)
    groups: list[list[Panel]] = []
    inputs = list(dict.fromkeys(p.input for p in found if p.input))
    if len(params) == 2:
        groups = [[p] for p in found]
    else:  # one panel per quantity, a curve per input
        by_pattern: dict[str, list[Panel]] = {}
        for p in found:
            by_pattern.setdefault(p.pattern, []).append(p)
        groups = list(by_pattern.values())
    n = len(groups) + len(fronts)
    ncols = 1 if n == 1 else (2 if n <= 6 else 3)
    nrows = math.ceil(n / ncols)
    width = 9.0 if ncols <= 2 else 12.0
    height = 1.6 + (3.3 if len(params) == 2 else 2.6) * nrows
    fig = fig or new_figure((width, height))
    name = ds.attrs.get("mechanism") or ""
    fig.suptitle(f"{name}: design sweep" if name else "design sweep", fontsize=13, y=1 - 0.12 / height)
    grid = fig.add_gridspec(nrows, ncols, left=0.09 if ncols == 1 else 0.08, right=0.955, top=1 - 0.95 / height,
                            bottom=1.0 / height, hspace=0.62 if len(params) == 2 else 0.6,
                            wspace=0.45 if len(params) == 2 else 0.28)
    full_any = False
    classes = _classes(ds, params) if len(params) == 2 else None
    borders_any = bounded_any = False
    for k, group in enumerate(groups):
        ax = fig.add_subplot(grid[k // ncols, k % ncols])
        if len(params) == 2:
            (panel,) = group
            full = _full_turns(ds, panel, params, computed)
            best = None if panel.is_count else _best(panel.values)
            full_any |= _heatmap(fig, ax, coords, params, panel.values, panel.is_count, valid, computed, full, best,
                     "degrees" if panel.units else "", classes)
            if classes is not None:
                borders_any |= _class_borders(ax, coords, classes)
            title = "\n".join(textwrap.wrap(panel.title, 52 if ncols <= 2 else 40))
            if best is not None:
                where = ", ".join(f"{p} = {c[i]:g}" for p, c, i in zip(params, coords, best))
                title += f"\nlargest {panel.values[best]:.4g}{panel.units} at {where}"
        else:
            bests = []
            for panel in group:
                full = _full_turns(ds, panel, params, computed)
                full_any |= full is not None and bool(full.any())
                j = inputs.index(panel.input) if panel.input in inputs else 0
                best = _curve(ax, coords[0], panel, j, valid, computed, full)
                if best is not None:
                    bests.append(f"{panel.input + ' ' if len(inputs) > 1 else ''}{panel.values[best]:.4g}"
                                 f"{panel.units} at {coords[0][best[0]]:g}")
            _shade(ax, coords[0], valid, computed)
            ax.set_xlabel(f"{params[0]} (degrees)", fontsize=9)
            ax.set_ylabel("poses" if group[0].is_count else (group[0].units and "degrees"), fontsize=9)
            if group[0].is_count:
                finite = np.concatenate([p.values[np.isfinite(p.values)] for p in group])
                ax.set_ylim(finite.min() - 0.6, finite.max() + 0.6)
                ax.yaxis.set_major_locator(MaxNLocator(integer=True))
            one = group[0].title if len(inputs) == 1 or not group[0].input else \
                group[0].pattern.replace(" of {X}", "").replace("{X}", "each input")
            title = "\n".join(textwrap.wrap(one, 52 if ncols <= 2 else 40))
            if bests:
                title += "\nlargest " + ", ".join(bests)
        if group[0].var == "free_tilt":
            bounded_any |= _lower_bounds(ax, ds, params, coords, valid & computed, group[0].values)
        ax.set_title(title, fontsize=9)
    for k, front in enumerate(fronts, start=len(groups)):
        pareto_panel(fig.add_subplot(grid[k // ncols, k % ncols]), front)
    handles: list[Any] = []
    if len(params) == 1 and len(inputs) > 1:
        for j, x in enumerate(inputs):
            color, ls, marker = CURVE_STYLES[j % len(CURVE_STYLES)]
            handles.append(Line2D([], [], color=color, ls=ls, marker=marker, ms=3.5, lw=1.6, label=x))
    if any(not p.is_count for p in found):
        handles.append(Line2D([], [], ls="", marker="*", ms=11, mfc="white", mec="black", label="best design"))
    if full_any:
        if len(params) == 2 and int(np.prod(shape)) > RING_LIMIT:
            handles.append(Line2D([], [], color="black", ls=(0, (3, 2)), lw=1.2,
                                  label="border of the full turns" + (" (where no class border)" if borders_any
                                                                       else "")))
        else:
            handles.append(Line2D([], [], ls="", marker="o", ms=7, mfc="none", mec="black", mew=1.2,
                                  label="a full turn" if "full_turn" in ds else "a full turn, no singularity"))
    if borders_any:
        handles.append(Line2D([], [], color="black", lw=2.0, label="Grashof class border"))
    if bounded_any:
        handles.append(Line2D([], [], ls="", marker="^", ms=5, mfc="white", mec="black", mew=0.8,
                              label="free tilt: the wrist grid's stop (a lower bound)"))
    if (computed & ~valid).any():
        handles.append(Patch(color=INVALID_GREY, label="not a valid mechanism"))
    if (~computed).any():
        handles.append(Patch(facecolor="white", edgecolor="#777777", hatch="///", label="not computed"))
    if handles:
        fig.legend(handles=handles, loc="lower center", ncol=len(handles), frameon=False, fontsize=8.5,
                   bbox_to_anchor=(0.5, 0.1 / height))
    return fig


def _lower_bounds(ax: Any, ds: Any, params: list[str], coords: list[np.ndarray], ok: np.ndarray,
                  values: np.ndarray) -> bool:
    """Mark the designs whose ``free_tilt`` is a lower bound (``free_tilt_lower_bound``:
    nothing bounds it within the wrist grid); False where there is none."""
    if "free_tilt_lower_bound" not in ds.data_vars:
        return False
    lb = np.asarray(ds["free_tilt_lower_bound"].transpose(*params).values, bool) & ok & np.isfinite(values)
    if not lb.any():
        return False
    idx = np.nonzero(lb)
    x = coords[0][idx[0]]
    y = coords[1][idx[1]] if len(params) == 2 else values[idx]
    ax.plot(x, y, ls="", marker="^", ms=5, mfc="white", mec="black", mew=0.8, zorder=4.5, label="lower bound")
    return True


def _full_turns(ds: Any, panel: Panel, params: list[str], computed: np.ndarray) -> np.ndarray | None:
    """Where the input turns fully (for the ranges' panels): ``full_turn_X`` (no singular
    pose) of the joint-axis form; a family's ``full_turn`` (no type II pose) on its type
    II-free panels, ``certified_full_turn`` on the certified one."""
    name = f"full_turn_{panel.input}"
    if panel.is_count or not panel.input or not panel.var.startswith(RANGE_PREFIXES):
        return None
    if name in ds.data_vars:
        var = ds[name]
    elif "full_turn" in ds.data_vars and "input" in ds["full_turn"].dims:  # a family's design
        labels = [str(v) for v in ds["input"].values]
        if panel.input not in labels:
            return None
        if not panel.var.startswith(("widest_free_ii", "certified")):  # a full turn of type II only
            return None
        var = ds["full_turn"].isel(input=labels.index(panel.input))
    else:
        return None
    if panel.var.startswith("certified") and "certified_full_turn" in ds.data_vars:
        var = ds["certified_full_turn"].isel(input=[str(v) for v in ds["input"].values].index(panel.input))
    return np.asarray(var.transpose(*params).values, dtype=bool) & computed


def _heatmap(fig: Figure, ax: Any, coords: list[np.ndarray], params: list[str], values: np.ndarray,
             is_count: bool, valid: np.ndarray, computed: np.ndarray, full: np.ndarray | None,
             best: tuple[int, ...] | None, units: str = "degrees", classes: np.ndarray | None = None) -> bool:
    """One heatmap; True where full turns are drawn (ringed, or outlined where no class
    border runs)."""
    x, y = coords
    drew = False
    shown = np.where(valid & computed, values, np.nan)
    if is_count:
        finite = shown[np.isfinite(shown)]
        lo, hi = (int(finite.min()), int(finite.max())) if finite.size else (0, 1)
        bounds = np.arange(lo - 0.5, hi + 1.5, 1.0)
        cmap = ListedColormap([_count_color(k, lo, hi) for k in range(lo, hi + 1)])
        mesh = ax.pcolormesh(x, y, shown.T, shading="nearest", cmap=cmap, norm=BoundaryNorm(bounds, cmap.N))
        cbar = fig.colorbar(mesh, ax=ax, ticks=range(lo, hi + 1) if hi - lo <= 12 else None, fraction=0.06, pad=0.03)
        cbar.set_label("poses", fontsize=8)
    else:
        mesh = ax.pcolormesh(x, y, shown.T, shading="nearest", cmap="viridis")
        cbar = fig.colorbar(mesh, ax=ax, fraction=0.06, pad=0.03)
        if units:
            cbar.set_label(units, fontsize=8)
    cbar.ax.tick_params(labelsize=8)
    invalid = np.where(computed & ~valid, 1.0, np.nan)
    if np.isfinite(invalid).any():
        ax.pcolormesh(x, y, invalid.T, shading="nearest", cmap=ListedColormap([INVALID_GREY]), vmin=0, vmax=2)
    if (~computed).any():
        ex, ey = _edges(x), _edges(y)
        for i, j in zip(*np.nonzero(~computed)):
            ax.add_patch(Rectangle((ex[i], ey[j]), ex[i + 1] - ex[i], ey[j + 1] - ey[j], facecolor="white",
                                   edgecolor="#777777", hatch="///", lw=0))
    if full is not None and full.any() and full.size > RING_LIMIT:
        ex, ey = _edges(x), _edges(y)
        segments = _border_segments(ex, ey, np.where(full, "full", ""), skip_empty=False)
        if classes is not None:  # where a class border runs, it is drawn instead
            drawn = {tuple(map(tuple, seg)) for seg in _border_segments(ex, ey, classes, skip_empty=True)}
            segments = [seg for seg in segments if tuple(map(tuple, seg)) not in drawn]
        ax.add_collection(LineCollection(segments, colors="white", linewidths=2.6, zorder=3.5))
        ax.add_collection(LineCollection(segments, colors="black", linewidths=1.2, linestyles=(0, (3, 2)),
                                         zorder=3.6))
        drew = bool(segments)
    elif full is not None and full.any():
        drew = True
        i, j = np.nonzero(full)  # a ring that reads on any colour: black under white
        ax.plot(x[i], y[j], ls="", marker="o", ms=7, mfc="none", mec="black", mew=2.6)
        ax.plot(x[i], y[j], ls="", marker="o", ms=7, mfc="none", mec="white", mew=1.2)
    if best is not None:
        ax.plot([x[best[0]]], [y[best[1]]], ls="", marker="*", ms=15, mfc="white", mec="black", mew=1.0, clip_on=False,
                zorder=5)
    ax.set_xlabel(f"{params[0]} (degrees)", fontsize=9)
    ax.set_ylabel(f"{params[1]} (degrees)", fontsize=9)
    ax.tick_params(labelsize=8)
    return drew


def _classes(ds: Any, params: list[str]) -> np.ndarray | None:
    """The Grashof class of each valid, computed design ("" elsewhere), or None where the
    dataset records none (not a four-bar)."""
    if "grashof_class" not in ds.data_vars:
        return None
    cls = np.asarray(ds["grashof_class"].transpose(*params).values).astype(str).astype(object)
    shape = cls.shape
    ok = _mask(ds, "valid", shape, params) & _mask(ds, "computed", shape, params)
    cls = np.where(ok, cls, "")
    return cls if (cls != "").any() else None


def _border_segments(ex: np.ndarray, ey: np.ndarray, labels: np.ndarray,
                     skip_empty: bool) -> list[list[tuple[float, float]]]:
    """The edges between neighbouring cells (edges `ex`, `ey`) whose labels differ; with
    `skip_empty`, only where both are labelled (a class border, not an invalid design's)."""
    out: list[list[tuple[float, float]]] = []
    nx, ny = labels.shape
    for i in range(nx):
        for j in range(ny):
            for di, dj in ((1, 0), (0, 1)):
                k, m = i + di, j + dj
                if k >= nx or m >= ny:
                    continue
                a, b = labels[i, j], labels[k, m]
                if a == b or (skip_empty and (a == "" or b == "")):
                    continue
                if di:
                    out.append([(ex[k], ey[j]), (ex[k], ey[j + 1])])
                else:
                    out.append([(ex[i], ey[m]), (ex[i + 1], ey[m])])
    return out


def _class_borders(ax: Any, coords: list[np.ndarray], classes: np.ndarray) -> bool:
    """Draw the borders between Grashof classes and name each class where it has room;
    False where there is no border."""
    from scipy import ndimage

    x, y = coords
    ex, ey = _edges(x), _edges(y)
    segments = _border_segments(ex, ey, classes, skip_empty=True)
    if segments:
        ax.add_collection(LineCollection(segments, colors="white", linewidths=3.2, zorder=3.2))
        ax.add_collection(LineCollection(segments, colors="black", linewidths=1.4, zorder=3.3))
    for name in sorted(set(classes.ravel().tolist()) - {""}):
        regions, count = ndimage.label(classes == name)
        if not count:
            continue
        sizes = np.bincount(regions.ravel())[1:]
        largest = regions == (int(np.argmax(sizes)) + 1)
        # the cell farthest from other classes and the grid's edge holds the name
        depth = ndimage.distance_transform_edt(np.pad(largest, 1))[1:-1, 1:-1]
        small = classes.size <= LABEL_ALL
        if not small and (sizes.max() < 4 or depth.max() < 1.4):
            continue  # too small to hold a name (the change points: a line of cells)
        i, j = np.unravel_index(int(np.argmax(depth)), depth.shape)
        ey = _edges(y)
        lift = 0.3 * (ey[j + 1] - ey[j]) if classes.size <= RING_LIMIT else 0.0  # above the cell's ring
        ax.text(x[i], y[j] + lift, name, ha="center", va="center", fontsize=7, zorder=4,
                bbox={"boxstyle": "round,pad=0.2", "facecolor": "white", "edgecolor": "none", "alpha": 0.8})
    return bool(segments)


def _edges(c: np.ndarray) -> np.ndarray:
    """The cell edges of centres `c` (as pcolormesh's "nearest" shading draws them)."""
    if len(c) == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = (c[1:] + c[:-1]) / 2
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def _count_color(k: int, lo: int, hi: int) -> Any:
    from matplotlib import colormaps

    t = 0.15 + 0.75 * ((k - lo) / (hi - lo) if hi > lo else 0.5)
    return colormaps["magma_r"](t)


#: Curves of the inputs over one parameter: colour, line style, marker.
CURVE_STYLES = (("#1f77b4", "-", "o"), ("#2ca02c", (0, (5, 2)), "s"), ("#8c564b", (0, (1, 1.5)), "^"),
                ("#17becf", (0, (6, 2, 1, 2)), "D"), ("#7f7f7f", "-", "v"))


def _curve(ax: Any, x: np.ndarray, panel: Panel, k: int, valid: np.ndarray, computed: np.ndarray,
           full: np.ndarray | None) -> tuple[int, ...] | None:
    """One input's curve (style `k`); returns the index of its largest range (None for counts)."""
    color, ls, marker = CURVE_STYLES[k % len(CURVE_STYLES)]
    shown = np.where(valid & computed, panel.values, np.nan)
    if panel.is_count:
        ax.step(x, shown, where="mid", color=color, ls=ls, lw=1.6)
        best = None
    else:
        best = _best(shown)
        ax.plot(x, shown, color=color, ls=ls, lw=1.6, marker=marker if len(x) <= 40 else "", ms=3.5)
        if best is not None:
            ax.plot([x[best[0]]], [shown[best]], ls="", marker="*", ms=14, mfc="white", mec=color, mew=1.2, zorder=5,
                    clip_on=False)
    if full is not None and full.any():
        ax.plot(x[full], shown[full], ls="", marker="o", ms=7, mfc="none", mec="black", mew=1.2)
    ax.grid(True, color="#eeeeee")
    ax.tick_params(labelsize=8)
    return best


def _shade(ax: Any, x: np.ndarray, valid: np.ndarray, computed: np.ndarray) -> None:
    """Grey where a design is not a valid mechanism, hatched where it was not computed."""
    step = float(np.diff(x).mean()) / 2 if len(x) > 1 else 0.5
    for mask, kw in ((computed & ~valid, {"color": INVALID_GREY, "alpha": 0.8, "lw": 0}),
                     (~computed, {"facecolor": "white", "edgecolor": "#777777", "hatch": "///", "lw": 0})):
        for k in np.nonzero(mask)[0]:
            ax.axvspan(x[k] - step, x[k] + step, zorder=0, **kw)


__all__ = ["CLASS_COLORS", "CURVE_STYLES", "QUANTITIES", "Panel", "design_figure", "is_design", "panels",
           "parameters", "pareto_front"]
