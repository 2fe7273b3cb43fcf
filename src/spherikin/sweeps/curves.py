"""The singularity curves of a 2-D map, traced by continuation, and joined polylines.

Seeds are the grid edges where a signed measure changes sign (type I, type II,
:mod:`spherikin.sweeps.measures`) or the assembled region ends (a dyad's fold, type
II). From each seed not already on a traced curve, :func:`trace_curve` follows the
curve: a tangent predictor and a corrector by Brent's method along the normal, on the
closed form's poses. Where the closed form does not apply, each crossing is located on
its grid edge and the crossings are joined cell by cell.

Points are input vectors of the two swept inputs, radians (offsets from the file's
pose).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..backends import pose_velocities
from ..kinematics.velocity import is_square, output_velocities, type_ii_measure
from ..model import Mechanism
from ..tolerances import TOL
from .grid import SweepSpec, input_vectors
from .locate import LOCATE_XTOL, Unassembled, finite
from .measures import type_i_crossing
from .poser import Poser

FloatArray = NDArray[np.float64]


def _normal_root(g: Callable[[FloatArray], float], p: FloatArray, n: FloatArray, reach: float) -> FloatArray | None:
    """The zero of g on the line p + s n, |s| <= reach, nearest to p."""
    g0 = g(p)
    if not np.isfinite(g0):
        return None
    if g0 == 0.0:
        return p
    for scale in (0.25, 0.5, 1.0):
        for sgn in (1.0, -1.0):
            s1 = sgn * scale * reach
            try:
                g1 = g(p + s1 * n)
            except Unassembled:
                continue
            if np.isfinite(g1) and np.sign(g1) != np.sign(g0):
                from scipy.optimize import brentq  # (here: scipy.optimize takes long to import)

                try:
                    s = brentq(lambda s: finite(g(p + s * n)), 0.0, s1, xtol=LOCATE_XTOL, maxiter=200)
                except (ValueError, RuntimeError, Unassembled):
                    return None
                return p + s * n
    return None


def trace_curve(
    g: Callable[[FloatArray], float], seed: FloatArray, lower: FloatArray, upper: FloatArray, step: float,
    max_points: int = 4000, refresh: Callable[[FloatArray], None] | None = None,
) -> FloatArray:
    """Trace a zero curve of g over a rectangle by predictor-corrector continuation.

    Parameters
    ----------
    g : callable (2,) -> float
        Signed, smooth across the curve; may raise or return NaN outside its domain.
    seed : ndarray, shape (2,)
        A point on the curve.
    lower, upper : ndarray, shape (2,)
        The rectangle (radians).
    step : float
        Largest step along the curve, in units of the rectangle's larger side.
    refresh : callable, optional
        Called with each new curve point before the next step (to update references).

    Returns
    -------
    ndarray, shape (m, 2)
        Points of the curve in order, each on the curve to Brent's tolerance.
    """
    span = upper - lower
    size = float(np.max(span))
    h_max = step * size
    h_min = 1e-6 * size

    def grad(p: FloatArray) -> FloatArray | None:
        eps = 1e-7 * size
        out = np.zeros(2)
        for i in range(2):
            e = np.zeros(2)
            e[i] = eps
            try:
                out[i] = (g(p + e) - g(p - e)) / (2 * eps)
            except Unassembled:
                try:
                    out[i] = (g(p + e) - g(p)) / eps
                except Unassembled:
                    try:
                        out[i] = (g(p) - g(p - e)) / eps
                    except Unassembled:
                        return None
        if not np.all(np.isfinite(out)) or np.linalg.norm(out) == 0:
            return None
        return out / np.linalg.norm(out)

    def inside(p: FloatArray) -> bool:
        return bool(np.all(p >= lower - 1e-12) and np.all(p <= upper + 1e-12))

    branches = []
    closed = False
    for direction in (1.0, -1.0):
        pts = [seed]
        p = seed.copy()
        n0 = grad(p)
        if n0 is None:
            break
        t_prev = direction * np.array([-n0[1], n0[0]])
        h = h_max / 4
        while len(pts) < max_points:
            nrm = grad(p)
            if nrm is None:
                break
            t = np.array([-nrm[1], nrm[0]])
            if np.dot(t, t_prev) < 0:
                t = -t
            q = p + h * t
            new = None
            if inside(q):
                try:
                    nq = grad(q)
                    new = None if nq is None else _normal_root(g, q, nq, h)
                except Unassembled:
                    new = None
            if new is not None and np.linalg.norm(new - p) > 1.5 * h:
                new = None
            if new is None:
                if not inside(q):
                    # end on the boundary: the largest inside step
                    lo, hi = 0.0, h
                    for _ in range(50):
                        mid = 0.5 * (lo + hi)
                        (lo, hi) = (mid, hi) if inside(p + mid * t) else (lo, mid)
                    if lo * 2 < h_min:
                        break
                    h = lo
                    continue
                h *= 0.5
                if h < h_min:
                    break
                continue
            d_new = new - p
            turn = abs(math.atan2(t_prev[0] * d_new[1] - t_prev[1] * d_new[0], float(np.dot(t_prev, d_new))))
            if turn > math.radians(12) and h > h_min * 4:
                h *= 0.5
                continue
            t_prev = (new - p) / np.linalg.norm(new - p)
            p = new
            pts.append(p)
            if refresh is not None:
                refresh(p)
            if len(pts) > 4 and np.linalg.norm(p - seed) < 0.75 * h:
                pts.append(seed)
                closed = True
                break
            h = min(h * 1.5, h_max)
        branches.append(pts)
        if closed:
            break
    if not branches:
        return np.zeros((0, 2))
    if closed or len(branches) == 1:
        return np.array(branches[0])
    return np.array(branches[1][::-1] + branches[0][1:])


def _segment_distance(points: FloatArray, curve: FloatArray) -> FloatArray:
    """Distance of each point (m, 2) to a polyline (k, 2)."""
    if len(curve) == 1:
        return np.linalg.norm(points - curve[0], axis=-1)
    a, b = curve[:-1], curve[1:]
    ab = b - a
    ap = points[:, None, :] - a[None]
    t = np.clip(np.sum(ap * ab, -1) / np.maximum(np.sum(ab * ab, -1), 1e-300), 0, 1)
    d = np.linalg.norm(ap - t[..., None] * ab, axis=-1)
    return d.min(axis=1)


def trace_curves(
    mech: Mechanism, poser: Poser, spec: SweepSpec, axes: FloatArray, tol: float = TOL,
    step: float = 0.02, progress: Callable[[int, int], None] | None = None,
    w: FloatArray | None = None, f2: FloatArray | None = None,
) -> list[tuple[str, FloatArray]]:
    """The type I and type II curves of a 2-D map, as polylines in input space (radians).

    Seeds are the grid edges where a signed measure changes sign (type I, type II) or
    the assembled region ends (a dyad's fold, type II); from each seed not already on a
    traced curve, the curve is followed by continuation: a tangent predictor and a
    corrector by Brent's method along the normal, on the closed form's poses. Where the
    closed form does not apply, each crossing is located on its grid edge by Brent's
    method on the position analysis's poses and the crossings are joined cell by cell.

    Parameters
    ----------
    mech : Mechanism
    poser : Poser
        The branch of the map's poses.
    spec : SweepSpec
        With two swept inputs (n_0 and n_1 samples).
    axes : ndarray, shape (n_0, n_1, J, 3)
        The poses of the grid (NaN where not assembled).
    tol : float
        Tolerance of the singularity conditions (unused by the signed measures).
    step : float
        Largest continuation step, as a fraction of the map's larger side.
    progress : callable (done, total), optional
        Called as seeds are used up.
    w, f2 : ndarray, optional
        Output velocities (n_0, n_1, 3, n_inputs) and type II measures (n_0, n_1) of
        the grid, where already computed.

    Returns
    -------
    list of (str, ndarray of shape (m, 2))
        The type ("I" or "II") and the points of each curve, radians of the two swept
        inputs. Empty where [C; E] is not square or the grid has a single row or column.
    """
    a0, a1 = spec.axes
    ga, gb = a0.radians, a1.radians
    ok = np.all(np.isfinite(axes), axis=(-1, -2))
    if not is_square(mech) or ok.sum() == 0 or len(ga) < 2 or len(gb) < 2:
        return []
    if w is None or f2 is None:
        w = np.full((*ok.shape, 3, len(mech.inputs)), np.nan)
        f2 = np.full(ok.shape, np.nan)
        w[ok] = output_velocities(mech, axes[ok])
        f2[ok] = type_ii_measure(mech, axes[ok])
    with np.errstate(invalid="ignore"):
        g_self = type_i_crossing(w, w)
        step0 = np.full(ok.shape, np.nan)
        step0[1:] = type_i_crossing(w[:-1], w[1:])
        step1 = np.full(ok.shape, np.nan)
        step1[:, 1:] = type_i_crossing(w[:, :-1], w[:, 1:])
    seeds = block_seeds(spec, 0, {"ok": ok, "g_self": g_self, "step0": step0, "step1": step1, "f2": f2})
    return trace_seeds(mech, poser, spec, seeds, step, progress)


#: Seeds of a map: per kind ("I", "II", "fold"), (point estimate, data) with data the
#: grid index (i, j) of the edge's first sample for type I, None for type II and
#: (i, j, axis, first sample assembled) for a fold.
Seeds = dict[str, list[tuple[FloatArray, Any]]]


def block_seeds(spec: SweepSpec, row0: int, block: dict[str, NDArray[Any]],
                previous: dict[str, NDArray[Any]] | None = None, axes: tuple[int, ...] = (0, 1)) -> Seeds:
    """The seeds on the grid edges of a block of rows of a map.

    Parameters
    ----------
    spec : SweepSpec
    row0 : int
        The block's first row (of the first swept input).
    block : dict of ndarray, shape (rows, n_1)
        ``ok`` (assembled), ``g_self`` (det(W^T W)), ``step0`` (det(W_prev^T W) with the
        previous row), ``step1`` (with the previous sample of the row) and ``f2``
        (det([C; E])).
    previous : dict of ndarray, shape (1, n_1), optional
        ``ok``, ``g_self`` and ``f2`` of row ``row0 - 1``, for the edges between the
        previous block and this one.
    axes : tuple of int
        The edges looked at: along the first swept input (0: between rows) and along
        the second (1: within rows).

    Returns
    -------
    Seeds
        Grid indices are those of the whole map.
    """
    a0, a1 = spec.axes
    gb = a1.radians
    seeds: Seeds = {"I": [], "II": [], "fold": []}

    def ga(i: NDArray[Any] | int) -> Any:
        return np.radians(a0.start + a0.step * np.asarray(i, dtype=float))

    # edges between rows (axis 0): p in row i, q in row i + 1
    if previous is not None:
        rows = {k: np.concatenate([previous[k], block[k]]) for k in ("ok", "g_self", "f2")}
        first, gq0 = row0 - 1, block["step0"]
    else:
        rows = {k: block[k] for k in ("ok", "g_self", "f2")}
        first, gq0 = row0, block["step0"][1:]
    edges = [(0, rows["ok"][:-1], rows["ok"][1:], rows["g_self"][:-1], gq0, rows["f2"][:-1], rows["f2"][1:], first),
             (1, block["ok"][:, :-1], block["ok"][:, 1:], block["g_self"][:, :-1], block["step1"][:, 1:],
              block["f2"][:, :-1], block["f2"][:, 1:], row0)]
    for axis, okp, okq, gp, gq, fp, fq, r0 in edges:
        if axis not in axes:
            continue
        both = okp & okq

        def point(i: int, j: int, t: float, axis: int = axis, r0: int = r0) -> FloatArray:
            gi = r0 + i
            if axis == 0:
                return np.array([ga(gi) + t * (ga(gi + 1) - ga(gi)), gb[j]])
            return np.array([ga(gi), gb[j] + t * (gb[j + 1] - gb[j])])

        with np.errstate(invalid="ignore"):
            ii, jj = np.nonzero(both & (gq < 0))
        for i, j in zip(ii, jj):
            t = float(gp[i, j]) / (float(gp[i, j]) - float(gq[i, j]))
            seeds["I"].append((point(int(i), int(j), t), (r0 + int(i), int(j))))
        ii, jj = np.nonzero(both & (np.sign(fp) != np.sign(fq)))
        for i, j in zip(ii, jj):
            t = float(fp[i, j]) / (float(fp[i, j]) - float(fq[i, j]))
            seeds["II"].append((point(int(i), int(j), t), None))
        ii, jj = np.nonzero(okp != okq)
        for i, j in zip(ii, jj):
            seeds["fold"].append((point(int(i), int(j), 0.5), (r0 + int(i), int(j), axis, bool(okp[i, j]))))
    return seeds


def join_seeds(parts: list[Seeds]) -> Seeds:
    """The seeds of consecutive blocks together."""
    out: Seeds = {"I": [], "II": [], "fold": []}
    for part in parts:
        for kind, items in part.items():
            out[kind].extend(items)
    return out


def trace_seeds(mech: Mechanism, poser: Poser, spec: SweepSpec, seeds: Seeds, step: float = 0.02,
                progress: Callable[[int, int], None] | None = None) -> list[tuple[str, FloatArray]]:
    """The curves through the seeds of a map (:func:`block_seeds`), as polylines.

    Returns
    -------
    list of (str, ndarray of shape (m, 2))
        As :func:`trace_curves`.
    """
    a0, a1 = spec.axes
    ia, ib = mech.inputs.index(a0.name), mech.inputs.index(a1.name)
    base = input_vectors(mech, spec, slice(0, 1))[0, 0].copy()
    lower = np.radians([a0.start, a1.start])
    upper = np.radians([a0.degrees[-1] if len(a0.degrees) < 2 else a0.start + a0.step * (spec.shape[0] - 1),
                        a1.degrees[-1]])

    def grid(i: int, j: int) -> FloatArray:
        return np.radians([a0.start + a0.step * i, a1.start + a1.step * j])

    def vec(p: FloatArray) -> FloatArray:
        v = base.copy()
        v[ia], v[ib] = p[0], p[1]
        return v

    total = sum(len(v) for v in seeds.values())
    done = 0
    curves: list[tuple[str, FloatArray]] = []
    h_cell = max(abs(math.radians(a0.step)), abs(math.radians(a1.step)))
    for kind in ("I", "II", "fold"):
        pending = list(seeds[kind])
        label = "I" if kind == "I" else "II"
        while pending:
            point, data = pending.pop(0)
            done += 1
            ref: dict[str, Any] = {}

            if kind == "I":
                ax0 = poser.pose(vec(grid(*data)))
                if ax0 is None:
                    continue
                ref["w"] = pose_velocities(mech, ax0)

                def g(p: FloatArray, ref: dict[str, Any] = ref) -> float:
                    ax = poser.pose(vec(p))
                    if ax is None:
                        raise Unassembled
                    return float(type_i_crossing(ref["w"], pose_velocities(mech, ax)))

                def refresh(p: FloatArray, ref: dict[str, Any] = ref) -> None:
                    # a new reference W near the curve point, on the side where g > 0, so
                    # that g keeps its sign on each side while the curve turns
                    off = 0.25 * h_cell
                    for sgn in (1.0, -1.0):
                        for e in (np.array([off, 0.0]), np.array([0.0, off])):
                            q = p + sgn * e
                            ax = poser.pose(vec(q))
                            if ax is None:
                                continue
                            wq = pose_velocities(mech, ax)
                            if float(type_i_crossing(ref["w"], wq)) > 0 and \
                                    abs(float(type_i_crossing(wq, wq))) > 0:
                                ref["w"] = wq
                                return

            elif kind == "II":
                def g_ii(p: FloatArray) -> float:
                    ax = poser.pose(vec(p))
                    if ax is None:
                        raise Unassembled
                    return float(type_ii_measure(mech, ax))

                g = g_ii  # type: ignore[assignment]
                refresh = None  # type: ignore[assignment]
            else:
                if not poser.closed:
                    continue
                i, j, axis, p_ok = data
                pa = grid(i, j)
                pb = grid(i + 1, j) if axis == 0 else grid(i, j + 1)
                din, dout = (poser.discriminants(vec(pa)), poser.discriminants(vec(pb))) if p_ok else \
                    (poser.discriminants(vec(pb)), poser.discriminants(vec(pa)))
                bad = [d for d in range(len(din)) if np.isfinite(outv := dout[d]) and outv < -1e-12]
                if not bad:
                    continue
                d_idx = bad[0]

                def g_fold(p: FloatArray, d_idx: int = d_idx) -> float:
                    return finite(float(poser.discriminants(vec(p))[d_idx]))

                g = g_fold  # type: ignore[assignment]
                refresh = None  # type: ignore[assignment]
            start = _refine_edge(g, point, h_cell)
            if poser.closed:
                if start is None:
                    continue
                pts = trace_curve(g, start, lower, upper, step, refresh=refresh)
            else:
                pts = np.array([start]) if start is not None else np.zeros((0, 2))
            if len(pts) == 0:
                continue
            curves.append((label, pts))
            if pending:
                rest = np.array([s[0] for s in pending])
                near = _segment_distance(rest, pts) <= 1.5 * h_cell + 0.02 * step * float(np.max(upper - lower))
                done += int(near.sum())
                pending = [s for s, n in zip(pending, near) if not n]
            if progress is not None:
                progress(done, total)
    if not poser.closed:
        curves = _join_points(curves, h_cell)
    return curves


def _join_points(curves: list[tuple[str, FloatArray]], h: float) -> list[tuple[str, FloatArray]]:
    """Join single crossing points of one type into polylines (nearest neighbours within
    a cell diagonal), for maps without the closed form."""
    out: list[tuple[str, FloatArray]] = []
    for kind in ("I", "II"):
        pts = [c[1][0] for c in curves if c[0] == kind]
        remaining = list(range(len(pts)))
        while remaining:
            chain = [remaining.pop(0)]
            for end in (1, 0):
                while True:
                    tip = pts[chain[-1] if end else chain[0]]
                    if not remaining:
                        break
                    d = [float(np.linalg.norm(pts[r] - tip)) for r in remaining]
                    k = int(np.argmin(d))
                    if d[k] > 1.5 * h:
                        break
                    nxt = remaining.pop(k)
                    if end:
                        chain.append(nxt)
                    else:
                        chain.insert(0, nxt)
            out.append((kind, np.array([pts[c] for c in chain])))
    return out


def _refine_edge(g: Callable[[FloatArray], float], point: FloatArray, h: float) -> FloatArray | None:
    """Put a seed exactly on the curve: Brent along the grid edge through it (or along
    the other direction), within one cell."""
    for direction in (np.array([1.0, 0.0]), np.array([0.0, 1.0])):
        try:
            r = _normal_root(g, point, direction, h)
        except Unassembled:
            r = None
        if r is not None:
            return r
    return None


__all__ = ["Seeds", "block_seeds", "join_seeds", "trace_curve", "trace_curves", "trace_seeds"]
