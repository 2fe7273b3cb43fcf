"""Coupler curves: the paths of points fixed to links, on the sphere and the reference plane.

The figure of a sweep that followed points (``spherikin sweep --trace-point LINK:X,Y,Z``):
on the left the sphere in orthographic projection, looking along the mean of the
mechanism's joints, with the mechanism at the file's pose drawn lightly and each point's
path (front solid, back faint); on the right the same on the reference plane x = 1 (central
projection of the positive shell, as the plane view), where great circles are straight.
"""

from __future__ import annotations

import itertools
import json
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ..errors import InputError
from ..geometry import to_reference_plane
from ..spec import mechanism_from_dict
from ._mpl import new_figure
from .scene import arc_points

#: Line styles of successive curves (colour-blind safe colours, distinct dashes).
CURVE_STYLES = (("#d55e00", "-"), ("#0072b2", "--"), ("#009e73", "-."), ("#cc79a7", ":"))
#: A jump on the plane larger than this (plane units) breaks the drawn curve (the path
#: crossed the IGC, where the projection goes through infinity).
PLANE_JUMP = 2.0
PLANE_LIMIT = 4.0


def point_names(ds: Any) -> list[str]:
    """The ``point_<k>`` variables of a Dataset, in order."""
    names = [str(v) for v in ds.data_vars if str(v).startswith("point_")]
    return sorted(names, key=lambda n: int(n.split("_")[1]) if n.split("_")[1].isdigit() else 0)


def _basis(view: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    right = np.cross([0.0, 0.0, 1.0], view)
    if np.linalg.norm(right) < 1e-9:
        right = np.array([0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    return right, np.cross(view, right)


def _runs(mask: np.ndarray) -> list[slice]:
    out, start = [], None
    for k, m in enumerate(np.append(mask, False)):
        if m and start is None:
            start = k
        elif not m and start is not None:
            if k - start >= 2:
                out.append(slice(start, k))
            start = None
    return out


def _sphere_curve(ax: Any, pts: np.ndarray, view: np.ndarray, right: np.ndarray, up: np.ndarray, **kw: Any) -> None:
    ok = np.all(np.isfinite(pts), axis=1)
    front = (pts @ view) >= 0
    label = kw.pop("label", None)
    for mask, alpha, ls in ((ok & front, 1.0, kw.get("ls", "-")), (ok & ~front, 0.3, ":")):
        for s in _runs(mask):
            seg = pts[s]
            ax.plot(seg @ right, seg @ up, **{**kw, "alpha": alpha, "ls": ls}, label=label if alpha == 1.0 else None)
            if alpha == 1.0:
                label = None


def _plane_curve(ax: Any, pts: np.ndarray, **kw: Any) -> None:
    ok = np.all(np.isfinite(pts), axis=1)
    yz, inf = to_reference_plane(np.where(ok[:, None], pts, 1.0))
    good = ok & ~inf & (np.abs(yz).max(axis=1) < 50)
    jump = np.zeros(len(pts), bool)
    jump[1:] = np.linalg.norm(np.diff(yz, axis=0), axis=1) > PLANE_JUMP
    label = kw.pop("label", None)
    start = 0
    for k in list(np.nonzero(jump)[0]) + [len(pts)]:
        piece = slice(start, k)
        for s in _runs(good[piece]):
            seg = yz[piece][s]
            ax.plot(seg[:, 0], seg[:, 1], **kw, label=label)
            label = None
        start = int(k)


def _joint_label(ax: Any, xy: np.ndarray, centre: np.ndarray, text: str) -> None:
    """A joint's name beside its marker, pushed away from the mechanism's centre."""
    d = xy - centre
    d = d / np.linalg.norm(d) if np.linalg.norm(d) > 1e-9 else np.array([0.0, 1.0])
    ax.annotate(text, xy=(float(xy[0]), float(xy[1])), xytext=(float(9 * d[0]), float(9 * d[1])),
                textcoords="offset points", ha="center", va="center", fontsize=8, color="#39424c")


def coupler_figure(ds: Any) -> Figure:
    """The coupler curves of a sweep Dataset with ``point_<k>`` variables.

    Parameters
    ----------
    ds : xarray.Dataset
        Of ``spherikin sweep --trace-point`` (or :func:`spherikin.sweep` with `points`).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        Where the Dataset followed no point or is not a sweep of one input (``argument``
        "view").
    """
    names = point_names(ds)
    if not names:
        raise InputError("this dataset follows no point; run the sweep with --trace-point LINK:X,Y,Z", "view",
                         value="coupler")
    swept = [d for d in ds[names[0]].dims if d != "xyz"]
    if len(swept) != 1:
        raise InputError(f"coupler curves are drawn from a sweep of one input; this dataset sweeps {len(swept)}",
                         "view", value="coupler")
    mech = mechanism_from_dict(json.loads(ds.attrs["spec"])["mechanism"])
    axes = mech.axes
    view = axes.mean(axis=0)
    view = view / np.linalg.norm(view) if np.linalg.norm(view) > 1e-9 else np.array([1.0, 0.0, 0.0])
    right, up = _basis(view)
    fig = new_figure((12.0, 6.2))
    ax_s = fig.add_axes((0.03, 0.12, 0.45, 0.76))
    ax_p = fig.add_axes((0.54, 0.12, 0.43, 0.76))
    t = np.linspace(0, 2 * np.pi, 241)
    ax_s.plot(np.cos(t), np.sin(t), color="#8090a0", lw=1.0)
    links = []
    for link in mech.links:
        idx = [j for j, joint in enumerate(mech.joints) if link in joint.links]
        for a, b in itertools.pairwise(idx):
            links.append(arc_points(axes[a], axes[b]))
    for arc in links:
        _sphere_curve(ax_s, arc, view, right, up, color="#9aa5b1", lw=1.4)
        _plane_curve(ax_p, arc, color="#9aa5b1", lw=1.4)
    centre_s = np.array([axes @ right, axes @ up]).mean(axis=1)
    plane_pts = [to_reference_plane(u) for u in axes]
    finite = [yz for yz, inf in plane_pts if not bool(inf)]
    centre_p = np.mean(finite, axis=0) if finite else np.zeros(2)
    for j, joint in enumerate(mech.joints):
        u = axes[j]
        if u @ view >= 0:
            xy = np.array([u @ right, u @ up])
            ax_s.plot([xy[0]], [xy[1]], "o", ms=4, color="#5a6470")
            _joint_label(ax_s, xy, centre_s, joint.name)
        yz, inf = plane_pts[j]
        if not bool(inf) and np.abs(yz).max() < PLANE_LIMIT:
            ax_p.plot([yz[0]], [yz[1]], "o", ms=4, color="#5a6470")
            _joint_label(ax_p, np.asarray(yz), centre_p, joint.name)
    for k, name in enumerate(names):
        var = ds[name]
        pts = np.asarray(var.values, dtype=float).reshape(-1, 3)
        color, ls = CURVE_STYLES[k % len(CURVE_STYLES)]
        label = f"{name.replace('_', ' ')} on {var.attrs.get('link', '?')}"
        _sphere_curve(ax_s, pts, view, right, up, color=color, ls=ls, lw=2.0, label=label)
        _plane_curve(ax_p, pts, color=color, ls=ls, lw=2.0, label=label)
        p0 = np.asarray(var.attrs.get("at_file", pts[0]), dtype=float)
        if p0 @ view >= 0:
            ax_s.plot([p0 @ right], [p0 @ up], "s", ms=6, color=color)
        yz, inf = to_reference_plane(p0)
        if not bool(inf):
            ax_p.plot([yz[0]], [yz[1]], "s", ms=6, color=color)
    ax_s.set_aspect("equal")
    ax_s.set_xlim(-1.08, 1.08)
    ax_s.set_ylim(-1.08, 1.08)
    ax_s.axis("off")
    ax_s.set_title("on the sphere (far side dotted)", fontsize=10)
    ax_p.set_aspect("equal", adjustable="datalim")
    ax_p.set_xlabel("y / x")
    ax_p.set_ylabel("z / x")
    ax_p.grid(True, color="#e3e7eb", lw=0.6)
    ax_p.set_title("on the reference plane x = 1", fontsize=10)
    lims = ax_p.dataLim
    if not (np.isfinite(lims.x0) and abs(lims.x0) < PLANE_LIMIT and abs(lims.x1) < PLANE_LIMIT):
        ax_p.set_xlim(-PLANE_LIMIT, PLANE_LIMIT)
        ax_p.set_ylim(-PLANE_LIMIT, PLANE_LIMIT)
    fig.suptitle(f"coupler curves of {mech.name or 'a mechanism'} (squares: the points at the file's pose)",
                 fontsize=11)
    handles, labels = ax_p.get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=max(1, len(labels)), frameon=False, fontsize=9)
    return fig


__all__ = ["coupler_figure", "point_names"]
