"""Pareto fronts of two recorded objectives, both maximised: which designs no other beats in
both (:func:`pareto_front`), the pairs drawn (:data:`PAIRS`), each pair's values from a
design grid or an optimisation history (:func:`pareto_data`) and the panel that draws them
(:func:`pareto_panel`): every candidate design a point, coloured by its Grashof class, the
designs no other beats in both joined by a step line.
"""

from __future__ import annotations

import json
import textwrap
from dataclasses import dataclass
from typing import Any

import numpy as np

#: The pairs of objectives drawn against each other (x, y): each widest interval against
#: the transmission margin, a wrist's free tilt against its global conditioning index.
PAIRS = (("widest_free_ii", "min_transmission"), ("widest_free", "min_transmission"), ("free_tilt", "gci"))
#: The Grashof classes' colours.
CLASS_COLORS = {"crank-rocker": "#1f77b4", "double-crank": "#2ca02c", "double-rocker": "#d62728",
                "rocker-crank": "#9467bd", "triple-rocker": "#ff7f0e", "change point": "#000000"}
#: Each objective's axis label ({X}: the inputs).
LABELS = {"widest_free_ii": "widest type II-free interval of {X} (degrees)",
          "widest_free": "widest singularity-free interval of {X} (degrees)",
          "min_transmission": "min transmission (degrees)",
          "free_tilt": "largest singularity-free tilt about home (degrees)",
          "gci": "global conditioning index"}


def pareto_front(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Which points no other beats in both (both maximised): True where no point has
    ``a' >= a`` and ``b' >= b`` with one of them strictly; NaN points are never on it.

    Sorted by `a` descending (ties by `b` descending), a point is on the front where its
    `b` exceeds every `b` before it (of equal points, one is on the front)."""
    a = np.asarray(a, float).ravel()
    b = np.asarray(b, float).ravel()
    ok = np.isfinite(a) & np.isfinite(b)
    out = np.zeros(a.shape, bool)
    idx = np.nonzero(ok)[0]
    order = idx[np.lexsort((-b[idx], -a[idx]))]
    top = -np.inf
    for k in order:
        if b[k] > top:
            out[k] = True
            top = b[k]
    return out


@dataclass(frozen=True)
class Front:
    """Two objectives of every design, flattened: `a` (x) and `b` (y), NaN where the
    design is no candidate (not valid, not computed, or with `others` missing a
    constraint); `others`, the designs drawn but no candidates; `cls`, each design's
    Grashof class ("" where none); the axes' labels."""

    a: np.ndarray
    b: np.ndarray
    others: np.ndarray
    cls: np.ndarray
    xlabel: str
    ylabel: str


def unswept_inputs(ds: Any) -> set[str]:
    """The inputs whose swept range (the ``spec`` attribute of a family's design or history)
    has no width: their widest intervals are 0 and say nothing (a wrist measured at home only)."""
    try:
        spec = json.loads(str(ds.attrs.get("spec", "{}")))
        return {str(a[0]) for a in spec.get("inputs", ()) if float(a[1]) == float(a[2])}
    except (ValueError, TypeError, IndexError, KeyError, AttributeError):
        return set()


def pairs(ds: Any) -> list[tuple[str, str]]:
    """The pairs of :data:`PAIRS` that may be drawn: not a widest interval where an input
    is not swept."""
    return [p for p in PAIRS if not (p[0].startswith("widest") and unswept_inputs(ds))]


def _values(ds: Any, name: str, dims: tuple[str, ...]) -> np.ndarray | None:
    if name not in ds.data_vars:
        return None
    v = ds[name]
    if "input" in v.dims:
        if v.sizes["input"] == 0:
            return None
        v = v.min("input", skipna=False)
    if set(v.dims) != set(dims):
        return None
    return np.asarray(v.transpose(*dims).values, float).ravel()


def pareto_data(ds: Any, x: str, y: str, dims: tuple[str, ...], *, feasible: bool = False) -> Front | None:
    """The pair (`x`, `y`) of a design grid or history over `dims` (a widest interval the
    smallest over the inputs); the candidates are the valid, computed designs (with
    `feasible`, also meeting the constraints: ``feasible``); None where either is not
    recorded or no candidate has both."""
    a, b = _values(ds, x, dims), _values(ds, y, dims)
    if a is None or b is None:
        return None
    ok = np.ones(a.shape, bool)
    for var in ("valid", "computed"):
        if var in ds.data_vars:
            ok &= np.asarray(ds[var].transpose(*dims).values, bool).ravel()
    drawn = ok & np.isfinite(a) & np.isfinite(b)
    cand = drawn.copy()
    if feasible and "feasible" in ds.data_vars:
        cand &= np.asarray(ds["feasible"].transpose(*dims).values, bool).ravel()
    if not cand.any():
        return None
    cls = (np.asarray(ds["grashof_class"].transpose(*dims).values).astype(str).ravel()
           if "grashof_class" in ds.data_vars else np.full(a.shape, ""))
    inputs = [str(v) for v in ds["input"].values] if "input" in ds.coords else []
    what = inputs[0] if len(inputs) == 1 else "the inputs (smallest)"
    return Front(np.where(cand, a, np.nan), np.where(cand, b, np.nan), drawn & ~cand, cls,
                 LABELS.get(x, x).format(X=what), LABELS.get(y, y).format(X=what))


def pareto_panel(ax: Any, front: Front, a_all: np.ndarray | None = None, b_all: np.ndarray | None = None,
                 best: tuple[float, float] | None = None) -> np.ndarray:
    """Draw `front`'s candidates by class and their Pareto front; the designs of
    ``front.others`` (values `a_all`, `b_all`) hollow; `best` starred. Returns the front's
    mask."""
    a, b, cls = front.a, front.b, front.cls
    ok = np.isfinite(a) & np.isfinite(b)
    for name in sorted(set(cls[ok].tolist())):
        m = ok & (cls == name)
        ax.scatter(a[m], b[m], s=12, color=CLASS_COLORS.get(name, "#7f7f7f"), alpha=0.55, lw=0,
                   label=name or "designs", zorder=2)
    if a_all is not None and b_all is not None and front.others.any():
        ax.scatter(a_all[front.others], b_all[front.others], s=14, facecolors="none", edgecolors="0.55", lw=0.8,
                   label="misses a constraint", zorder=1)
    on = pareto_front(a, b)
    order = np.argsort(a[on])
    fa, fb = a[on][order], b[on][order]
    ax.step(fa, fb, where="pre", color="crimson", lw=1.4, zorder=3)
    ax.scatter(fa, fb, s=26, facecolors="none", edgecolors="crimson", lw=1.2, zorder=4,
               label=f"Pareto front ({len(fa)})")
    if best is not None:
        ax.plot([best[0]], [best[1]], ls="", marker="*", ms=14, mfc="white", mec="black", mew=1.0, zorder=5,
                label="the optimum")
    ax.set_xlabel("\n".join(textwrap.wrap(front.xlabel, 48)), fontsize=9)
    ax.set_ylabel("\n".join(textwrap.wrap(front.ylabel, 40)), fontsize=9)
    title = "Pareto front: the designs no other beats in both"
    if len(fa) == 1:
        title += f"\none design is best in both: {fa[0]:.4g}, {fb[0]:.4g}"
    ax.set_title(title, fontsize=9)
    ax.grid(True, color="#eeeeee")
    ax.tick_params(labelsize=8)
    ax.legend(fontsize=7, loc="best", framealpha=0.85)
    return on


__all__ = ["CLASS_COLORS", "LABELS", "PAIRS", "Front", "pairs", "pareto_data", "pareto_front", "pareto_panel",
           "unswept_inputs"]
