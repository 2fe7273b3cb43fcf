"""Singular witnesses in boxes too narrow to split: a float search, confirmed by the rank truth.

A box that Arb could not prove free at the smallest width is searched for a pose that the
rank truth (:func:`spherikin.backends.batch.analyze_poses`, the NumPy reference) calls
singular of a requested type: the fold of a dyad (the edge of the assembled part), a
sign change of ``det([C; E])`` (type II) or of ``det(W_c^T W)`` (type I, against the
first assembled sample) between the box's centre and corners, each bracketed along the
segment by repeated sampling. All the boxes of a paving are searched together, in
batches: one pose solve per bracketing round and one rank-truth call for every
candidate. Floats only look for witnesses; no proof rests on them.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from ..backends.batch import analyze_poses
from ..kinematics.velocity import output_velocities, type_ii_measure
from ..model import Mechanism
from ..sweeps.measures import type_i_crossing
from ..sweeps.poser import Poser

FloatArray = NDArray[np.float64]
Box = tuple[tuple[float, float], ...]
#: rank-truth type codes that count as a witness of each type
CODES = {"I": (1, 3), "II": (2, 3)}
_SAMPLES = np.linspace(0.0, 1.0, 33)


class Searcher:
    """The float side of a paving: poses of input offsets (degrees) and the witness search.

    Parameters
    ----------
    mech : Mechanism
    poser : Poser
        The branch.
    base : ndarray, shape (n_inputs,)
        Degrees of every input (the held ones; the varied ones are overwritten).
    index : sequence of int
        Which inputs vary, in the order of a box's intervals.
    types : tuple of str
    """

    def __init__(self, mech: Mechanism, poser: Poser, base: FloatArray, index: Sequence[int],
                 types: tuple[str, ...]) -> None:
        self.mech = mech
        self.poser = poser
        self.base = np.asarray(base, dtype=float)
        self.index = list(index)
        self.types = types

    def axes(self, points: FloatArray) -> FloatArray:
        """The branch's poses at points (..., n) of the varied inputs (degrees); NaN where
        it does not close."""
        points = np.asarray(points, dtype=float)
        flat = points.reshape(-1, points.shape[-1])
        vec = np.repeat(self.base[None], len(flat), axis=0)
        vec[:, self.index] = flat
        ax = self.poser.poses(np.radians(vec))[0]
        return ax.reshape(*points.shape[:-1], *ax.shape[-2:])

    def _bisect(self, a: FloatArray, b: FloatArray, same_as_a: Callable[[FloatArray], NDArray[np.bool_]]) -> FloatArray:
        """Per segment a_s-b_s, the last sampled point from a_s where `same_as_a` still holds.

        `same_as_a` maps points (S, T, n) to (S, T) booleans.
        """
        a, b = a.copy(), b.copy()
        rows = np.arange(len(a))
        for _ in range(9):
            pts = a[:, None] + _SAMPLES[None, :, None] * (b - a)[:, None]
            same = same_as_a(pts)
            k = np.where(same.all(axis=1), len(_SAMPLES) - 1, np.argmin(same, axis=1))
            k = np.maximum(k, 1)
            a, b = pts[rows, k - 1], pts[rows, k]
        return a

    def confirmed(self, points: FloatArray) -> NDArray[np.bool_]:
        """Whether the rank truth calls each point (N, n) singular of a requested type."""
        if not len(points):
            return np.zeros(0, dtype=bool)
        axes = self.axes(points)
        ok = np.all(np.isfinite(axes), axis=(-1, -2))
        out = np.zeros(len(points), dtype=bool)
        if ok.any():
            codes = np.asarray(analyze_poses(self.mech, axes[ok], engine="numpy")["type"]).astype(int)
            allowed = [c for t in self.types for c in CODES[t]]
            out[ok] = np.isin(codes, allowed)
        return out

    def witnesses(self, boxes: Sequence[Box]) -> list[FloatArray | None]:
        """A witness (degrees of the varied inputs, in box order) or None, for each box."""
        if not boxes:
            return []
        lo = np.array([[iv[0] for iv in b] for b in boxes], dtype=float)
        hi = np.array([[iv[1] for iv in b] for b in boxes], dtype=float)
        n = lo.shape[1]
        corners = np.array(list(itertools.product((0.0, 1.0), repeat=n)))
        unit = np.vstack([np.full((1, n), 0.5), corners])  # centre first, then the corners
        points = lo[:, None] + unit[None] * (hi - lo)[:, None]  # (B, P, n)
        axes = self.axes(points)
        ok = np.all(np.isfinite(axes), axis=(-1, -2))  # (B, P)
        first_ok = np.argmax(ok, axis=1)
        any_ok = ok.any(axis=1)
        rows = np.arange(len(boxes))
        # candidates: (box, point) in the order fold, type II, type I
        cand_box: list[NDArray[np.intp]] = []
        cand_pts: list[FloatArray] = []
        fold = any_ok & ~ok.all(axis=1)
        if fold.any():
            s = np.flatnonzero(fold)
            a, b = points[s, first_ok[s]], points[s, np.argmax(~ok[s], axis=1)]

            def assembled(p: FloatArray) -> NDArray[np.bool_]:
                return np.all(np.isfinite(self.axes(p)), axis=(-1, -2))
            cand_box.append(s)
            cand_pts.append(self._bisect(a, b, assembled))
        if "II" in self.types and any_ok.any():
            with np.errstate(invalid="ignore"):
                f_ii = np.where(ok, type_ii_measure(self.mech, np.where(ok[..., None, None], axes, 0.0)), np.nan)
            pos, neg = f_ii > 0, f_ii < 0
            s = np.flatnonzero(pos.any(axis=1) & neg.any(axis=1))
            if len(s):
                def sign_ii(p: FloatArray) -> NDArray[np.bool_]:
                    with np.errstate(invalid="ignore"):
                        return np.asarray(type_ii_measure(self.mech, self.axes(p)) > 0)
                a, b = points[s, np.argmax(pos[s], axis=1)], points[s, np.argmax(neg[s], axis=1)]
                cand_box.append(s)
                cand_pts.append(self._bisect(a, b, sign_ii))
        if "I" in self.types and any_ok.any():
            safe = np.where(ok[..., None, None], axes, 0.0)
            w = output_velocities(self.mech, safe)  # (B, P, 3, m)
            ref = w[rows, first_ok]  # the first assembled sample of each box
            with np.errstate(invalid="ignore"):
                g = np.where(ok, type_i_crossing(ref[:, None], w), np.nan)
            neg = g < 0
            s = np.flatnonzero(any_ok & neg.any(axis=1))
            if len(s):
                ref_s = ref[s]

                def sign_i(p: FloatArray) -> NDArray[np.bool_]:
                    with np.errstate(invalid="ignore"):
                        wp = output_velocities(self.mech, self.axes(p))
                        return np.asarray(type_i_crossing(ref_s[:, None], wp) > 0)
                a, b = points[s, first_ok[s]], points[s, np.argmax(neg[s], axis=1)]
                cand_box.append(s)
                cand_pts.append(self._bisect(a, b, sign_i))
        out: list[FloatArray | None] = [None] * len(boxes)
        if not cand_box:
            return out
        which = np.concatenate(cand_box)
        pts = np.concatenate(cand_pts)
        good = self.confirmed(pts)
        for k in np.flatnonzero(good):  # candidates in order: the first confirmed one wins
            if out[which[k]] is None:
                out[which[k]] = pts[k]
        return out


__all__ = ["CODES", "Searcher"]
