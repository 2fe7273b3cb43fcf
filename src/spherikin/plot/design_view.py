"""The figure of a design Dataset (``spherikin design``): one panel per recorded quantity.

The Dataset (docs/json.md, "design"): one dimension per design parameter
(``B.polar``, ``B.azimuth``...), ``computed`` and ``valid`` over them, and per swept input
X ``free_range_X`` (the singularity-free range around the design's file pose),
``singular_count_X``, ``full_turn_X``; where present, ``widest_free`` and
``widest_free_ii`` over the parameters and ``input`` (the widest free intervals
anywhere in the swept range). Each of these that holds a value is one panel: a heatmap
over two parameters, a curve over one. The best design of each range is starred; designs
that are not valid mechanisms are grey, designs not computed (an interrupted run) hatched,
full turns ringed.
"""

from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle
from matplotlib.ticker import MaxNLocator

from ..errors import InputError
from ._mpl import new_figure

INVALID_GREY = "#bdbdbd"
#: Quantities drawn, in order: the variable's name (``{X}``: a swept input), the panel's title.
QUANTITIES = (
    ("widest_free", "widest singularity-free interval of {X}"),
    ("widest_free_{X}", "widest singularity-free interval of {X}"),
    ("widest_free_ii", "widest interval of {X} free of type II"),
    ("widest_free_ii_{X}", "widest interval of {X} free of type II"),
    ("free_range_{X}", "singularity-free range of {X} about the file's pose"),
    ("singular_count_{X}", "singular poses of {X} in the swept range"),
)
RANGE_PREFIXES = ("widest_free", "free_range")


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


def panels(ds: Any) -> list[Panel]:
    """Each recorded quantity of each input with a finite value, in the order of :data:`QUANTITIES`
    per input. A variable over the parameters and ``input`` gives one panel per input."""
    params = parameters(ds)
    out: list[Panel] = []
    for x in _inputs(ds):
        for pattern, title in QUANTITIES:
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
    coords = [np.asarray(ds[p].values, dtype=float) for p in params]
    shape = tuple(len(c) for c in coords)
    valid = _mask(ds, "valid", shape, params)
    computed = _mask(ds, "computed", shape, params)
    groups: list[list[Panel]] = []
    inputs = list(dict.fromkeys(p.input for p in found))
    if len(params) == 2:
        groups = [[p] for p in found]
    else:  # one panel per quantity, a curve per input
        by_pattern: dict[str, list[Panel]] = {}
        for p in found:
            by_pattern.setdefault(p.pattern, []).append(p)
        groups = list(by_pattern.values())
    n = len(groups)
    ncols = 1 if n == 1 else (2 if n <= 6 else 3)
    nrows = math.ceil(n / ncols)
    width = 9.0 if ncols <= 2 else 12.0
    height = 1.6 + (3.3 if len(params) == 2 else 2.6) * nrows
    fig = fig or new_figure((width, height))
    name = ds.attrs.get("mechanism") or ""
    fig.suptitle(f"{name}: design sweep" if name else "design sweep", fontsize=13, y=1 - 0.12 / height)
    grid = fig.add_gridspec(nrows, ncols, left=0.09 if ncols == 1 else 0.08, right=0.97, top=1 - 0.95 / height,
                            bottom=1.0 / height, hspace=0.62 if len(params) == 2 else 0.6,
                            wspace=0.45 if len(params) == 2 else 0.28)
    full_any = False
    for k, group in enumerate(groups):
        ax = fig.add_subplot(grid[k // ncols, k % ncols])
        if len(params) == 2:
            (panel,) = group
            full = _full_turns(ds, panel, params, computed)
            full_any |= full is not None and bool(full.any())
            best = None if panel.is_count else _best(panel.values)
            _heatmap(fig, ax, coords, params, panel.values, panel.is_count, valid, computed, full, best)
            title = "\n".join(textwrap.wrap(panel.title, 52 if ncols <= 2 else 40))
            if best is not None:
                where = ", ".join(f"{p} = {c[i]:g}" for p, c, i in zip(params, coords, best))
                title += f"\nlargest {panel.values[best]:.4g}° at {where}"
        else:
            bests = []
            for panel in group:
                full = _full_turns(ds, panel, params, computed)
                full_any |= full is not None and bool(full.any())
                j = inputs.index(panel.input)
                best = _curve(ax, coords[0], panel, j, valid, computed, full)
                if best is not None:
                    bests.append(f"{panel.input + ' ' if len(inputs) > 1 else ''}{panel.values[best]:.4g}° "
                                 f"at {coords[0][best[0]]:g}")
            _shade(ax, coords[0], valid, computed)
            ax.set_xlabel(f"{params[0]} (degrees)", fontsize=9)
            ax.set_ylabel("poses" if group[0].is_count else "degrees", fontsize=9)
            if group[0].is_count:
                finite = np.concatenate([p.values[np.isfinite(p.values)] for p in group])
                ax.set_ylim(finite.min() - 0.6, finite.max() + 0.6)
                ax.yaxis.set_major_locator(MaxNLocator(integer=True))
            one = group[0].pattern.format(X=group[0].input) if len(inputs) == 1 else \
                group[0].pattern.replace(" of {X}", "").replace("{X}", "each input")
            title = "\n".join(textwrap.wrap(one, 52 if ncols <= 2 else 40))
            if bests:
                title += "\nlargest " + ", ".join(bests)
        ax.set_title(title, fontsize=9)
    handles: list[Any] = []
    if len(params) == 1 and len(inputs) > 1:
        for j, x in enumerate(inputs):
            color, ls, marker = CURVE_STYLES[j % len(CURVE_STYLES)]
            handles.append(Line2D([], [], color=color, ls=ls, marker=marker, ms=3.5, lw=1.6, label=x))
    if any(not p.is_count for p in found):
        handles.append(Line2D([], [], ls="", marker="*", ms=11, mfc="white", mec="black", label="best design"))
    if full_any:
        handles.append(Line2D([], [], ls="", marker="o", ms=7, mfc="none", mec="black", mew=1.2,
                              label="a full turn, no singularity"))
    if (computed & ~valid).any():
        handles.append(Patch(color=INVALID_GREY, label="not a valid mechanism"))
    if (~computed).any():
        handles.append(Patch(facecolor="white", edgecolor="#777777", hatch="///", label="not computed"))
    if handles:
        fig.legend(handles=handles, loc="lower center", ncol=len(handles), frameon=False, fontsize=8.5,
                   bbox_to_anchor=(0.5, 0.1 / height))
    return fig


def _full_turns(ds: Any, panel: Panel, params: list[str], computed: np.ndarray) -> np.ndarray | None:
    """Where the input turns fully without a singularity (for the ranges' panels)."""
    name = f"full_turn_{panel.input}"
    if panel.is_count or name not in ds.data_vars:
        return None
    return np.asarray(ds[name].transpose(*params).values, dtype=bool) & computed


def _heatmap(fig: Figure, ax: Any, coords: list[np.ndarray], params: list[str], values: np.ndarray,
             is_count: bool, valid: np.ndarray, computed: np.ndarray, full: np.ndarray | None,
             best: tuple[int, ...] | None) -> None:
    x, y = coords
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
        cbar.set_label("degrees", fontsize=8)
    cbar.ax.tick_params(labelsize=8)
    invalid = np.where(computed & ~valid, 1.0, np.nan)
    if np.isfinite(invalid).any():
        ax.pcolormesh(x, y, invalid.T, shading="nearest", cmap=ListedColormap([INVALID_GREY]), vmin=0, vmax=2)
    if (~computed).any():
        ex, ey = _edges(x), _edges(y)
        for i, j in zip(*np.nonzero(~computed)):
            ax.add_patch(Rectangle((ex[i], ey[j]), ex[i + 1] - ex[i], ey[j + 1] - ey[j], facecolor="white",
                                   edgecolor="#777777", hatch="///", lw=0))
    if full is not None and full.any():
        i, j = np.nonzero(full)  # a ring that reads on any colour: black under white
        ax.plot(x[i], y[j], ls="", marker="o", ms=7, mfc="none", mec="black", mew=2.6)
        ax.plot(x[i], y[j], ls="", marker="o", ms=7, mfc="none", mec="white", mew=1.2)
    if best is not None:
        ax.plot([x[best[0]]], [y[best[1]]], ls="", marker="*", ms=15, mfc="white", mec="black", mew=1.0, clip_on=False)
    ax.set_xlabel(f"{params[0]} (degrees)", fontsize=9)
    ax.set_ylabel(f"{params[1]} (degrees)", fontsize=9)
    ax.tick_params(labelsize=8)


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
