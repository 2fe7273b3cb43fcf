"""The figure of an optimisation history (``spherikin optimize --history``): convergence.

Every design evaluated is a point (its objective against its evaluation number, coloured
by generation; designs that do not assemble are marked on the axis, infeasible ones
hollow), and the best feasible objective so far is a step line.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ..errors import InputError
from ._mpl import new_figure


def is_history(ds: Any) -> bool:
    """A Dataset of ``spherikin optimize --history``."""
    return ds.attrs.get("kind") == "optimize"


def convergence_figure(ds: Any, fig: Figure | None = None) -> Figure:
    """The objective of every design evaluated and the best so far.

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
    fig = fig or new_figure(figsize=(8.0, 4.8))
    ax = fig.add_subplot(1, 1, 1)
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
    fig.colorbar(sc, ax=ax, label="generation")
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(True, alpha=0.3)
    return fig


__all__ = ["convergence_figure", "is_history"]
