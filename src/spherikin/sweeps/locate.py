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

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from ..backends import analyze_poses, measure_names
from ..kinematics.singularity import TYPE_NAMES
from ..kinematics.velocity import is_square, output_velocities, type_ii_measure
from ..model import Mechanism
from ..position import solve_pose
from ..tolerances import CONDITION_TOL, LOCATE_XTOL, TOL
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
    found: list[tuple[float, str]] = []
    square = is_square(mech)
    if square and n:
        if w is None or f2 is None:
            w = np.full((n, 3, len(mech.inputs)), np.nan)
            f2 = np.full(n, np.nan)
            if ok.any():
                w[ok] = output_velocities(mech, axes[ok])
                f2[ok] = type_ii_measure(mech, axes[ok])
        pair = ok[:-1] & ok[1:]
        g_right = np.full(n - 1, np.nan)
        if pair.any():
            g_right[pair] = type_i_crossing(w[:-1][pair], w[1:][pair])
        g_left = np.full(n - 1, np.nan)
        if pair.any():
            g_left[pair] = type_i_crossing(w[:-1][pair], w[:-1][pair])
        # only the brackets reach Brent: type I where det(W_p^T W) turns non-positive from
        # a non-zero left value, type II where det([C; E]) changes sign
        bracket_i = pair & (g_right <= 0.0) & (g_left != 0.0)
        bracket_ii = pair & (np.sign(f2[:-1]) != np.sign(f2[1:]))
        for k in np.nonzero(bracket_i | bracket_ii)[0]:
            wp = w[k]

            def g1(t: float, wp: FloatArray = wp) -> float:
                ax = poser.pose(_along(base, index, t))
                if ax is None:
                    raise Unassembled
                return float(type_i_crossing(wp, output_velocities(mech, ax)))

            if bracket_i[k]:
                r = brent(g1, theta[k], theta[k + 1], g_left[k], g_right[k])
                if r is not None:
                    found.append((r, "I"))

            def g2(t: float) -> float:
                ax = poser.pose(_along(base, index, t))
                if ax is None:
                    raise Unassembled
                return float(type_ii_measure(mech, ax))

            if bracket_ii[k]:
                r = brent(g2, theta[k], theta[k + 1], f2[k], f2[k + 1])
                if r is not None:
                    found.append((r, "II"))
        # the ends of assembled intervals: dead centres (folds)
        for e in np.nonzero(ok[:-1] != ok[1:])[0]:
            r = _fold_between(mech, poser, base, index, theta[e], theta[e + 1], bool(ok[e]))
            if r is not None:
                found.append((r, "II"))
    found.sort()
    merged: list[tuple[float, set[str]]] = []
    for value, kind in found:
        if merged and abs(value - merged[-1][0]) <= 1e-9:
            merged[-1][1].add(kind)
        else:
            merged.append((value, {kind}))
    return [describe_singular(mech, poser, _along(base, index, v), kinds, tol) for v, kinds in merged]


def _fold_between(mech: Mechanism, poser: Poser, base: FloatArray, index: int, a: float, b: float,
                  a_assembled: bool) -> float | None:
    """The input dead centre (radians) between an assembled and an unassembled sample."""
    if poser.closed:
        da, db = poser.discriminants(_along(base, index, a)), poser.discriminants(_along(base, index, b))
        inside, outside = (da, db) if a_assembled else (db, da)
        for d in range(len(inside)):
            if np.isfinite(outside[d]) and outside[d] < -1e-12 and inside[d] >= -1e-12:

                def disc(t: float, d: int = d) -> float:
                    return finite(float(poser.discriminants(_along(base, index, t))[d]))

                return brent(disc, a, b, float(da[d]), float(db[d]))
        return None
    target = b if a_assembled else a
    sol = solve_pose(mech, {n: float(_along(base, index, target)[i]) for i, n in enumerate(mech.inputs)})
    if sol.dead_centre is None:
        return None
    v = sol.dead_centre.values[mech.inputs[index]]
    return float(v) if min(a, b) - 1e-9 <= v <= max(a, b) + 1e-9 else None


def describe_singular(mech: Mechanism, poser: Poser, values: FloatArray, kinds: set[str], tol: float) -> SingularPose:
    """The located pose at input vector `values` (radians), typed by the analysis there.

    Parameters
    ----------
    kinds : set of str
        The sign changes that located it ("I", "II"; both: "III").

    Returns
    -------
    SingularPose
        ``type`` is "III" where the analysis finds type I and II together.
    """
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


__all__ = ["CONDITION_TOL", "LOCATE_XTOL", "SingularPose", "describe_singular", "locate_1d"]
