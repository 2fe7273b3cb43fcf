"""The figure of an optimisation history (``spherikin optimize --history``): convergence
and Pareto fronts.

Every design evaluated is a point (its objective against its evaluation number, coloured
by generation; designs that do not assemble are marked on the axis, infeasible ones
hollow), and the best feasible objective so far is a step line.

Where the history records a second objective beside the one optimised (the pairs of
:data:`spherikin.plot.pareto.PAIRS`: a widest interval and ``min_transmission`` where
inputs are swept, ``free_tilt`` and ``gci`` for a wrist), a panel below is their Pareto
front over the evaluated designs that assemble and meet the constraints (those that miss
one hollow), the optimum starred: one panel per pair that holds the objective (every pair
recorded where none does).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ..errors import InputError
from ._mpl import new_figure
from .pareto import Front, pairs, pareto_data, pareto_panel


def is_history(ds: Any) -> bool:
    """A Dataset of ``spherikin optimize --history``."""
    return ds.attrs.get("kind") == "optimize"


def fronts(ds: Any) -> list[tuple[tuple[str, str], Front]]:
    """The pairs drawn (see the module) and their values per evaluation."""
    found = [(p, f) for p in pairs(ds) if (f := pareto_data(ds, *p, ("evaluation",), feasible=True)) is not None]
    name = str(ds.attrs.get("objective", ""))
    return [(p, f) for p, f in found if name in p] or found


def convergence_figure(ds: Any, fig: Figure | None = None) -> Figure:
    """The objective of every design evaluated and the best so far; the Pareto fronts of the
    objectives recorded (see the module).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        Where the Dataset has no ``objective``.
    """
    if "objective" not in ds:
        raise InputError("an optimisation history has the variable 'objective'", "dataset")
    obj = np.asarray(ds["objective"].values, float)
    n = len(obj)
    valid = np.asarray(ds["valid"].values, bool) if "valid" in ds else np.isfinite(obj)
    feasible = np.asarray(ds["feasible"].values, bool) if "feasible" in ds else valid
    gen = np.asarray(ds["generation"].values, int) if "generation" in ds else np.zeros(n, int)
    drawn = fronts(ds)
    fig = fig or new_figure(figsize=(8.0, 4.8) if not drawn else (8.0 if len(drawn) == 1 else 11.0, 9.4))
    grid = (fig.add_gridspec(2, len(drawn), hspace=0.38, wspace=0.3, top=0.95, bottom=0.08) if drawn
            else fig.add_gridspec(1, 1))
    ax = fig.add_subplot(grid[0, :])
    x = np.arange(n)
    good = valid & feasible
    sc = ax.scatter(x[good], obj[good], c=gen[good], cmap="viridis", s=18, vmin=0, vmax=max(int(gen.max(initial=0)), 1),
                    label="feasible design", zorder=3)
    bad = valid & ~feasible
    if bad.any():
        ax.scatter(x[bad], obj[bad], facecolors="none", edgecolors="0.45", s=18, label="misses a constraint", zorder=2)
    best = np.where(good, obj, -np.inf)
    running = np.maximum.accumulate(best) if n else best
    shown = np.isfinite(running)
    if shown.any():
        ax.step(x[shown], running[shown], where="post", color="crimson", lw=1.6, label="best so far", zorder=4)
    if (~valid).any():
        lo = np.nanmin(obj[valid]) if valid.any() else 0.0
        ax.plot(x[~valid], np.full(int((~valid).sum()), lo), "x", color="0.6", ms=4, label="does not assemble")
    name = str(ds.attrs.get("objective", "objective"))
    units = " (degrees)" if name.startswith(("widest", "min_transmission")) else ""
    ax.set_xlabel("design evaluated")
    ax.set_ylabel(f"{name}{units}")
    ax.set_title(f"{ds.attrs.get('family', '')}: optimisation of {name}", fontsize=11)
    from matplotlib.ticker import MaxNLocator

    fig.colorbar(sc, ax=ax, label="generation", ticks=MaxNLocator(integer=True))
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(True, alpha=0.3)
    k = int(np.argmin(np.asarray(ds["score"].values, float))) if "score" in ds and n else None
    for j, ((xa, ya), front) in enumerate(drawn):
        a_all = np.asarray(_smallest(ds[xa]), float)
        b_all = np.asarray(_smallest(ds[ya]), float)
        star = None if k is None or not good[k] else (float(a_all[k]), float(b_all[k]))
        pareto_panel(fig.add_subplot(grid[1, j]), front, a_all, b_all, star)
    return fig


def _smallest(var: Any) -> Any:
    """A widest interval's smallest over the inputs (as the Pareto panel draws it)."""
    return var.min("input", skipna=False).values if "input" in var.dims else var.values


__all__ = ["convergence_figure", "fronts", "is_history"]
