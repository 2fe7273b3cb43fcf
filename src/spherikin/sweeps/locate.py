"""Exact singular poses of a 1-D sweep: Brent's method on the signed measures.

Between consecutive samples, a sign change of ``det(W_p^T W)`` brackets a type I
singularity and a sign change of ``det([C; E])`` a type II one
(:mod:`spherikin.sweeps.measures`); at the ends of the assembled intervals the dead
centre (a fold of a dyad, type II) is located from the dyad's discriminant (closed
form) or by the position analysis. Each root is found to :data:`LOCATE_XTOL` radians
and described by the one-pose analysis (:func:`spherikin.backends.analyze_poses`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..backends import analyze_poses, measure_names
from ..kinematics.singularity import TYPE_NAMES
from ..kinematics.velocity import is_square, output_velocities, type_ii_measure
from ..model import Mechanism
from ..position import solve_pose
from ..position.closed_form import closed_form_links, discriminant_slopes, dyad_plan
from ..tolerances import BRANCH_TOL, CONDITION_TOL, DOUBLE_ROOT_TOL, LOCATE_XTOL, TOL
from .measures import type_i_crossing
from .poser import Poser

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class SingularPose:
    """A located singular pose.

    Attributes
    ----------
    values : tuple of float
        Every input's offset from the file's pose, radians, in ``mech.inputs`` order.
    type : str
        "I", "II" or "III", as the analysis at the pose confirms it.
    conditions : str
        Comma-separated conditions whose measure is below :data:`CONDITION_TOL`.
    kind : str
        The type of the sign change that located it.
    """

    values: tuple[float, ...]
    type: str
    conditions: str
    kind: str


class Unassembled(Exception):
    """A Brent evaluation left the assembled region."""


def finite(v: float) -> float:
    """`v`, or :class:`Unassembled` raised where it is NaN or infinite."""
    if not np.isfinite(v):
        raise Unassembled
    return v


def brent(fun: Callable[[float], float], a: float, b: float, fa: float, fb: float) -> float | None:
    """The root of `fun` in [a, b] from its values at the ends, or None.

    None where the ends have the same sign, a value is not finite, or an evaluation
    leaves the assembled region (:class:`Unassembled`).
    """
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    if not (np.isfinite(fa) and np.isfinite(fb)) or np.sign(fa) == np.sign(fb):
        return None
    from scipy.optimize import brentq  # (here: scipy.optimize takes long to import)

    try:
        return float(brentq(fun, a, b, xtol=LOCATE_XTOL, rtol=4 * np.finfo(float).eps, maxiter=200))
    except (ValueError, RuntimeError, Unassembled):
        return None


def _along(vec: FloatArray, index: int, value: float) -> FloatArray:
    v = np.array(vec, dtype=float)
    v[index] = value
    return v


def locate_1d(
    mech: Mechanism, poser: Poser, base: FloatArray, index: int, theta: FloatArray, axes: FloatArray,
    tol: float = TOL, w: FloatArray | None = None, f2: FloatArray | None = None,
) -> list[SingularPose]:
    """Every singularity crossed between consecutive samples of a 1-D sweep, to 1e-12 rad.

    Parameters
    ----------
    mech : Mechanism
    poser : Poser
        The branch the samples are on.
    base : ndarray, shape (n_inputs,)
        The inputs held (radians); entry `index` is swept.
    index : int
        Position of the swept input in ``mech.inputs``.
    theta : ndarray, shape (n,)
        The swept input's samples, radians, increasing.
    axes : ndarray, shape (n, J, 3)
        The poses of the samples (NaN where not assembled).
    tol : float
        Tolerance of the singularity conditions.
    w, f2 : ndarray, optional
        :func:`~spherikin.kinematics.velocity.output_velocities` (n, 3, n_inputs) and
        :func:`~spherikin.kinematics.velocity.type_ii_measure` (n,) of the samples,
        where already computed.

    Returns
    -------
    list of SingularPose
        In increasing input order; type I from sign changes of det(W_p^T W), type II
        from sign changes of det([C; E]) and, at the ends of assembled intervals, from
        the dyad discriminant (closed form) or the dead centre the position analysis
        locates. Empty where [C; E] is not square.
    """
    n = len(theta)
    ok = np.all(np.isfinite(axes), axis=(-1, -2))
    found: list[Root] = []
    square = is_square(mech)
    if square and n:
        if w is None or f2 is None:
            w = np.full((n, 3, len(mech.inputs)), np.nan)
            f2 = np.full(n, np.nan)
            if ok.any():
                w[ok] = output_velocities(mech, axes[ok])
                f2[ok] = type_ii_measure(mech, axes[ok])
        g_self = np.full(n, np.nan)
        g_step = np.full(n, np.nan)
        if ok.any():
            g_self[ok] = type_i_crossing(w[ok], w[ok])
        pair = ok[:-1] & ok[1:]
        if pair.any():
            g_step[1:][pair] = type_i_crossing(w[:-1][pair], w[1:][pair])
        found = locate_brackets(mech, poser, base, index, brackets_1d(ok, g_self, g_step, f2),
                                lambda k: float(theta[k]), (float(theta[0]), float(theta[-1])))
    return merge_located(mech, poser, base, index, found, tol)


@dataclass(frozen=True)
class Brackets:
    """Sample pairs (k, k + 1) of a 1-D sweep that bracket a singularity.

    Attributes
    ----------
    type_i : ndarray of int
        Left samples k where det(W_k^T W_k+1) <= 0 from a non-zero det(W_k^T W_k).
    type_i_values : ndarray, shape (m, 2)
        Those two values (Brent's starting values).
    type_ii : ndarray of int
        Where det([C; E]) changes sign.
    type_ii_values : ndarray, shape (m, 2)
    folds : ndarray of int
        Where one sample is assembled and the next is not (or the other way).
    folds_left_assembled : ndarray of bool
    """

    type_i: NDArray[np.int_]
    type_i_values: FloatArray
    type_ii: NDArray[np.int_]
    type_ii_values: FloatArray
    folds: NDArray[np.int_]
    folds_left_assembled: NDArray[np.bool_]

    def shifted(self, offset: int) -> Brackets:
        """The same brackets with sample numbers shifted by `offset`."""
        return Brackets(self.type_i + offset, self.type_i_values, self.type_ii + offset, self.type_ii_values,
                        self.folds + offset, self.folds_left_assembled)

    @staticmethod
    def join(parts: list[Brackets]) -> Brackets:
        """The brackets of consecutive blocks, in order."""
        if not parts:
            z = np.zeros(0, dtype=np.int_)
            return Brackets(z, np.zeros((0, 2)), z, np.zeros((0, 2)), z, np.zeros(0, dtype=bool))
        return Brackets(*(np.concatenate([getattr(p, f) for p in parts]) for f in (
            "type_i", "type_i_values", "type_ii", "type_ii_values", "folds", "folds_left_assembled")))


def brackets_1d(ok: NDArray[np.bool_], g_self: FloatArray, g_step: FloatArray, f2: FloatArray) -> Brackets:
    """The bracketing sample pairs of consecutive samples, by array operations.

    Parameters
    ----------
    ok : ndarray of bool, shape (n,)
        Assembled samples.
    g_self : ndarray, shape (n,)
        det(W_k^T W_k) (the ``signed_I`` variable).
    g_step : ndarray, shape (n,)
        det(W_k-1^T W_k) (``signed_I_step_<input>``; entry 0 unused).
    f2 : ndarray, shape (n,)
        det([C; E]) (``signed_II``).

    Returns
    -------
    Brackets
        Left sample numbers k, 0 <= k < n - 1.
    """
    pair = ok[:-1] & ok[1:]
    with np.errstate(invalid="ignore"):
        b1 = pair & (g_step[1:] <= 0.0) & (g_self[:-1] != 0.0)
        b2 = pair & (np.sign(f2[:-1]) != np.sign(f2[1:]))
    k1, k2 = np.nonzero(b1)[0], np.nonzero(b2)[0]
    kf = np.nonzero(ok[:-1] != ok[1:])[0]
    return Brackets(k1, np.stack([g_self[k1], g_step[k1 + 1]], axis=-1), k2,
                    np.stack([f2[k2], f2[k2 + 1]], axis=-1), kf, ok[kf].astype(bool))


def locate_brackets(mech: Mechanism, poser: Poser, base: FloatArray, index: int, brackets: Brackets,
                    theta: Callable[[int], float], span: tuple[float, float] | None = None) -> list[Root]:
    """The root in each bracket by Brent's method (radians of the swept input).

    Parameters
    ----------
    theta : callable (sample number) -> float
        The swept input's value (radians) at a sample.
    span : (float, float), optional
        The swept range (radians). Where given and the closed form applies, the change
        points in it (:func:`change_points`: a dyad's discriminant touching zero, where
        two assembly modes meet with no dead centre) are roots too, and the brackets
        that contain one are dropped: the mode has a corner there, and the measures'
        sign changes about it are the corner's, located as the change point.

    Returns
    -------
    list of Root
        The roots and the kind of sign change ("I", "II"; "II@d" a fold and "III@d" a
        change point of dyad d, closed form), unsorted.
    """
    found: list[Root] = []
    corners: list[float] = []
    if span is not None and poser.closed:
        for t, d, kind in _stationary(mech, poser, base, index, *span):
            found.append(Root(t, f"{kind}@{d}"))
            if kind == "III":
                corners.append(t)

    def cornered(k: int) -> bool:
        lo, hi = theta(k), theta(k + 1)
        return any(min(lo, hi) - BRANCH_TOL <= t <= max(lo, hi) + BRANCH_TOL for t in corners)

    for k, (fa, fb) in zip(brackets.type_i, brackets.type_i_values):
        if cornered(int(k)):
            continue
        ta, tb = theta(int(k)), theta(int(k) + 1)
        ax0 = poser.pose(_along(base, index, ta))
        if ax0 is None:
            continue
        wp = output_velocities(mech, ax0)

        def g1(t: float, wp: FloatArray = wp) -> float:
            ax = poser.pose(_along(base, index, t))
            if ax is None:
                raise Unassembled
            return float(type_i_crossing(wp, output_velocities(mech, ax)))

        r = brent(g1, ta, tb, float(fa), float(fb))
        if r is not None:
            found.append(Root(r, "I"))

    def g2(t: float) -> float:
        ax = poser.pose(_along(base, index, t))
        if ax is None:
            raise Unassembled
        return float(type_ii_measure(mech, ax))

    for k, (fa, fb) in zip(brackets.type_ii, brackets.type_ii_values):
        if cornered(int(k)):
            continue
        r = brent(g2, theta(int(k)), theta(int(k) + 1), float(fa), float(fb))
        if r is not None:
            found.append(Root(r, "II"))
    for k, left in zip(brackets.folds, brackets.folds_left_assembled):
        if cornered(int(k)):
            continue
        fold = _fold_between(mech, poser, base, index, theta(int(k)), theta(int(k) + 1), bool(left))
        if fold is not None:
            found.append(fold)
    return found


def merge_located(mech: Mechanism, poser: Poser, base: FloatArray, index: int, found: list[Root],
                  tol: float) -> list[SingularPose]:
    """Sort the roots, merge those within 1e-9 rad (type I and II together: III) and
    describe each by the analysis at the pose."""
    found = sorted((Root(*r) for r in found), key=lambda r: (r.value, r.kind))
    merged: list[tuple[float, set[str], FloatArray | None]] = []
    for value, kind, axes in found:
        if merged and abs(value - merged[-1][0]) <= 1e-9:
            merged[-1][1].add(kind)
            if merged[-1][2] is None:
                merged[-1] = (merged[-1][0], merged[-1][1], axes)
        else:
            merged.append((value, {kind}, axes))
    return [describe_singular(mech, poser, _along(base, index, v), kinds, tol, axes) for v, kinds, axes in merged]


class Root(NamedTuple):
    """A located root on the swept input.

    Attributes
    ----------
    value : float
        The swept input, radians.
    kind : str
        "I", "II" (sign changes); "II@d": a fold of closed-form dyad d (its discriminant's
        simple root), "III@d": a change point of dyad d (a double root).
    axes : ndarray, shape (J, 3), or None
        The pose there where the locating step solved it (a dead centre of the
        continuation).
    """

    value: float
    kind: str
    axes: FloatArray | None = None


#: The scan of :func:`change_points`: the discriminants at the multiples of this
#: (radians), whatever the sweep's samples.
CHANGE_SCAN = np.radians(1.0)
#: A scanned local minimum of a discriminant is refined where the parabola through it
#: and its two neighbours comes within this of 0 (the parabola's error over two scan
#: steps is below 1e-6 for the discriminants' trigonometric polynomials).
NEAR_ZERO = 1e-4


def change_points(mech: Mechanism, poser: Poser, base: FloatArray, index: int, lo: float,
                  hi: float) -> list[tuple[float, int]]:
    """The change points of the poser's closed-form mode along the swept input in [lo, hi].

    A change point is a double root of a dyad's discriminant D(t): D touches zero without
    changing sign (two assembly modes meet, as at the flat pose of a four-bar on the
    Grashof equality s + l = p + q, where the mode's poses have a corner and the
    measures' sign changes about it mean nothing). D itself is known only to about
    1e-16 near zero (its double root to 1e-8), so the double root is found as the simple
    root of the slope dD/dt (exact to rounding: complex-step,
    :func:`spherikin.position.closed_form.discriminant_slopes`) where the slope changes
    from negative to positive (a local minimum) and D there is within
    :data:`~spherikin.tolerances.DOUBLE_ROOT_TOL` of 0. The discriminants are scanned at
    the multiples of :data:`CHANGE_SCAN` covering [lo, hi] (not at the sweep's samples,
    so that the result does not depend on them); each local minimum that comes near zero
    is refined by Brent's method on the slope, to :data:`LOCATE_XTOL`.

    Returns
    -------
    list of (float, int)
        The change points (radians) and their dyads, increasing.
    """
    return [(t, d) for t, d, kind in _stationary(mech, poser, base, index, lo, hi) if kind == "III"]


def _stationary(mech: Mechanism, poser: Poser, base: FloatArray, index: int, lo: float,
                hi: float) -> list[tuple[float, int, str]]:
    """The change points (kind "III") of :func:`change_points`, and the folds (kind "II")
    on either side of a local minimum of a discriminant that dips below
    -DOUBLE_ROOT_TOL between two scan points where it is positive: two dead centres so
    close together that samples may all miss the unassembled gap between them (a
    four-bar just short of the Grashof equality).

    The discriminants are scanned in the compiled closed form; only a local minimum whose
    parabola through the three scan points about it comes within :data:`NEAR_ZERO` of 0
    is refined, by Brent's method on the complex-step slope."""
    plan = dyad_plan(mech)
    if plan is None or not poser.closed or not hi >= lo:
        return []
    signs = tuple(poser.signs)
    first = np.floor(lo / CHANGE_SCAN) - 1
    grid = (first + np.arange(int(np.ceil(hi / CHANGE_SCAN) + 1 - first) + 1)) * CHANGE_SCAN
    vec = np.repeat(np.asarray(base, dtype=float)[None], len(grid), axis=0)
    vec[:, index] = grid
    disc = poser.poses(vec)[1]
    if disc is None or disc.shape[0] < 3:
        return []

    def slope_at(t: float, d: int) -> float:
        return finite(float(discriminant_slopes(mech, plan, _along(base, index, t)[None], signs, index)[1][0, d]))

    def disc_at(t: float, d: int) -> float:
        return finite(float(poser.discriminants(_along(base, index, t))[d]))

    out: list[tuple[float, int, str]] = []
    for d in range(disc.shape[-1]):
        y = disc[:, d]
        with np.errstate(invalid="ignore"):
            curv = y[:-2] - 2.0 * y[1:-1] + y[2:]
            lowest = y[1:-1] - (y[2:] - y[:-2]) ** 2 / (8.0 * np.where(curv > 0, curv, np.nan))
            near = np.nonzero((y[1:-1] <= y[:-2]) & (y[1:-1] <= y[2:]) & (curv > 0) & (lowest <= NEAR_ZERO)
                              & (np.minimum(y[:-2], y[2:]) > -DOUBLE_ROOT_TOL))[0] + 1
        for k in near:
            a, b = float(grid[k - 1]), float(grid[k + 1])
            sl = discriminant_slopes(mech, plan, vec[[k - 1, k, k + 1]], signs, index)[1][:, d]
            j = 0 if sl[1] >= 0.0 else 1  # the half of [a, b] where the slope turns
            t = brent(partial(slope_at, d=d), float(grid[k - 1 + j]), float(grid[k + j]), float(sl[j]),
                      float(sl[j + 1]))
            if t is None:
                continue
            value = float(discriminant_slopes(mech, plan, _along(base, index, t)[None], signs, index)[0][0, d])
            if abs(value) <= DOUBLE_ROOT_TOL:
                if lo - BRANCH_TOL <= t <= hi + BRANCH_TOL and not any(abs(t - u) <= BRANCH_TOL for u, *_ in out):
                    out.append((t, d, "III"))
            elif value < 0.0 and min(y[k - 1], y[k + 1]) > 0.0:
                for u, v, fu, fv in ((a, t, float(y[k - 1]), value), (t, b, value, float(y[k + 1]))):
                    fold = brent(partial(disc_at, d=d), u, v, fu, fv)
                    if fold is not None and lo <= fold <= hi:
                        out.append((fold, d, "II"))
    return sorted(out)


def _fold_between(mech: Mechanism, poser: Poser, base: FloatArray, index: int, a: float, b: float,
                  a_assembled: bool) -> Root | None:
    """The input dead centre between an assembled and an unassembled sample (kind "II@d"
    for a fold of closed-form dyad d, "II" with the pose the continuation located)."""
    if poser.closed:
        da, db = poser.discriminants(_along(base, index, a)), poser.discriminants(_along(base, index, b))
        inside, outside = (da, db) if a_assembled else (db, da)
        for d in range(len(inside)):
            if np.isfinite(outside[d]) and outside[d] < -1e-12 and inside[d] >= -1e-12:

                def disc(t: float, d: int = d) -> float:
                    return finite(float(poser.discriminants(_along(base, index, t))[d]))

                r = brent(disc, a, b, float(da[d]), float(db[d]))
                return None if r is None else Root(r, f"II@{d}")
        return None
    target = b if a_assembled else a
    sol = solve_pose(mech, {n: float(_along(base, index, target)[i]) for i, n in enumerate(mech.inputs)})
    if sol.dead_centre is None:
        return None
    v = sol.dead_centre.values[mech.inputs[index]]
    return Root(float(v), "II", sol.dead_centre.axes) if min(a, b) - 1e-9 <= v <= max(a, b) + 1e-9 else None


def describe_singular(mech: Mechanism, poser: Poser, values: FloatArray, kinds: set[str], tol: float,
                      axes: FloatArray | None = None) -> SingularPose:
    """The located pose at input vector `values` (radians), typed by the analysis there.

    Parameters
    ----------
    kinds : set of str
        The sign changes that located it ("I", "II"; both: "III"); "II@d" or "III@d"
        (a fold or change point of closed-form dyad d): the pose is then the closed form
        with that dyad's discriminant taken as 0 (exactly singular; the square root of a
        discriminant of rounding size would leave the pose about 1e-8 from the fold,
        where the measures, which grow like its square root, are above the tolerance).
    axes : ndarray, shape (J, 3), optional
        The pose, where the locating step solved it.

    Returns
    -------
    SingularPose
        ``type`` is "III" where the analysis finds type I and II together.
    """
    flat = sorted(int(k.split("@")[1]) for k in kinds if "@" in k)
    kinds = {k.split("@")[0] for k in kinds}
    if "III" in kinds:
        kinds = {"I", "II"}
    plan = dyad_plan(mech) if flat and poser.closed else None
    if axes is not None:
        ax: FloatArray | None = axes
    elif plan is not None:
        ax = closed_form_links(mech, plan, np.asarray(values, dtype=float), tuple(poser.signs), flat[0])[0]
        ax = ax if np.all(np.isfinite(ax)) else None
    else:
        ax = poser.pose(values)
    conditions = ""
    kind = "III" if kinds == {"I", "II"} else next(iter(kinds))
    truth = kind
    if ax is None and poser.closed:
        # a fold located from the discriminant side just outside: the closed form clips it
        ax = poser.poses(values)[0]
        ax = None if not np.all(np.isfinite(ax)) else ax
    if ax is not None:
        with np.errstate(invalid="ignore", divide="ignore"):
            k = analyze_poses(mech, ax[None], tol, engine="numpy")
        held = [m for m in measure_names(mech) if not m.startswith("rank") and float(k[f"measure_{m}"][0]) <= CONDITION_TOL]
        conditions = ",".join(held)
        code = int(k["type"][0])
        if code > 0 and TYPE_NAMES[code] != kind:
            truth = "III" if {TYPE_NAMES[code], kind} >= {"I", "II"} or TYPE_NAMES[code] == "III" else kind
    return SingularPose(tuple(float(v) for v in values), truth, conditions, kind)


__all__ = ["CONDITION_TOL", "LOCATE_XTOL", "Brackets", "Root", "SingularPose", "brackets_1d", "change_points",
           "describe_singular", "locate_1d", "locate_brackets", "merge_located"]
