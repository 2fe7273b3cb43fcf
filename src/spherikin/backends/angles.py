"""The compiled joint angles: absolute angles, ψ, transmission angles and points carried
by links, pose by pose in one pass over the poses (numba).

The definitions are those of :mod:`spherikin.kinematics.angles`, the reference (NumPy):
the arcs of each joint from :func:`~spherikin.kinematics.angles.angle_plan` (``ref0``,
``ref1``, ``fixed0``), ψ from its ``output_joint`` and ``output_sign`` wrapped to
(-pi, pi], the transmission angles at its ``transmission`` joints, and a point fixed to a
link turned by the rotation of :func:`~spherikin.kinematics.angles.link_rotations` (the
frame of the link's two joints of :func:`~spherikin.kinematics.angles.link_pair`, from
the file's pose to the pose). ``tests/test_angle_kernel.py`` checks the kernel against
the reference.

:func:`angles_compiled` writes each quantity as one contiguous row over the poses, in
radians or in degrees (multiplied by 180/pi as :func:`numpy.degrees` does), so that a
sweep stores the rows as they are. The poses run in contiguous blocks over the threads,
:data:`ANGLE_LANES` at a time with one pose per SIMD lane; the arctangent is
:func:`atan2_lane` (Cephes' polynomial, within an ulp of :func:`math.atan2`, with no
library call, so that the loops vectorise).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..kinematics.angles import angle_plan, link_pair, unit_point
from ..model import Mechanism
from .jit import HAVE_NUMBA, njit, prange

FloatArray = NDArray[np.float64]

#: Poses per block of the parallel kernel (contiguous, so that threads write apart).
ANGLE_BLOCK = 2048
#: 180 / pi, the factor of :func:`numpy.degrees`.
DEGREES = 180.0 / math.pi


@dataclass(frozen=True)
class AngleTables:
    """The angle plan of a mechanism as the arrays the kernel reads.

    Attributes
    ----------
    ref0, ref1 : ndarray of int64, shape (J,)
        The joints of the arcs (-1: none).
    fixed0 : ndarray, shape (J, 3)
        The frame axis of the arc on ``links[0]`` where ``ref0`` is -1; NaN where none
        (the angle is then undefined).
    output_joint : int
        -1 where ψ is undefined.
    output_sign : float
    transmission : ndarray of int64, shape (T,)
    """

    ref0: NDArray[np.int64]
    ref1: NDArray[np.int64]
    fixed0: FloatArray
    output_joint: int
    output_sign: float
    transmission: NDArray[np.int64]


@lru_cache(maxsize=256)
def angle_tables(mech: Mechanism) -> AngleTables:
    """The :class:`AngleTables` of a mechanism (cached)."""
    plan = angle_plan(mech)
    fixed = np.full((len(mech.joints), 3), np.nan)
    for j, f in enumerate(plan.fixed0):
        if f is not None:
            fixed[j] = f
    return AngleTables(np.array(plan.ref0, dtype=np.int64), np.array(plan.ref1, dtype=np.int64), fixed,
                       int(plan.output_joint), float(plan.output_sign),
                       np.array(plan.transmission, dtype=np.int64).reshape(-1))


def point_tables(mech: Mechanism, points: Sequence[tuple[str, Any]]) -> tuple[NDArray[np.int64], FloatArray]:
    """The points fixed to links as the kernel reads them.

    Parameters
    ----------
    points : sequence of (link, point)
        As :func:`~spherikin.kinematics.angles.point_paths` takes them.

    Returns
    -------
    pairs : ndarray of int64, shape (P, 2)
        The link's two joints (-1, -1 for the frame).
    coords : ndarray, shape (P, 3)
        The unit point in the frame of those joints at the file's pose (columns u, e2 =
        e3 x u, e3 = unit(u x v)); the unit point itself for the frame.

    Raises
    ------
    InputError
        As :func:`~spherikin.kinematics.angles.point_paths` does.
    """
    pairs = np.full((len(points), 2), -1, dtype=np.int64)
    coords = np.empty((len(points), 3))
    for k, (link, point) in enumerate(points):
        unit = unit_point(np.asarray(point), link)
        pair = link_pair(mech, link)
        if pair is None:
            coords[k] = unit
            continue
        a, b = pair
        u = mech.axes[a]
        e3 = np.cross(u, mech.axes[b])
        e3 = e3 / np.linalg.norm(e3)
        e2 = np.cross(e3, u)
        pairs[k] = (a, b)
        coords[k] = np.stack([u, e2, e3], axis=-1).T @ unit
    return pairs, coords


@njit(inline="always")
def _wrap(a: float) -> float:  # pragma: no cover
    """kinematics.angles.wrap (pi - mod(pi - a, 2 pi), NumPy's floating mod) of an angle
    in [-pi, pi] or NaN, as a select: there pi - a is in [0, 2 pi] and its mod is itself
    but at 2 pi."""
    t = math.pi - a
    return math.pi - (0.0 if t >= 2.0 * math.pi else t)


#: Poses per lane block of :func:`_angle_block` (the innermost loops, vectorised).
ANGLE_LANES = 64

# atan on [0, 1] as in Cephes (S. L. Moshier): atan(x) = x + x z P(z) / Q(z), z = x^2,
# after x -> (x - 1) / (x + 1) above 0.66; relative error below 2.2e-16.
_P0, _P1, _P2, _P3, _P4 = (-8.750608600031904122785e-1, -1.615753718733365076637e1, -7.500855792314704667340e1,
                           -1.228866684490136173410e2, -6.485021904942025371773e1)
_Q0, _Q1, _Q2, _Q3, _Q4 = (2.485846490142306297962e1, 1.650270098316988542046e2, 4.328810604912902668951e2,
                           4.853903996359136964868e2, 1.945506571482613964425e2)
_PIO4 = 7.85398163397448309616e-1
_PIO2 = 1.57079632679489661923e0
_PI = 3.14159265358979323846e0
#: pi / 2 - _PIO2: the bits of pi / 2 below a double's.
_MOREBITS = 6.123233995736765886130e-17


@njit(inline="always")
def atan2_lane(y: float, x: float) -> float:  # pragma: no cover
    """atan2(y, x) for finite y and x (NaN gives NaN), in (-pi, pi], with selects and
    no library call, so that a loop of them vectorises; within a few units in the last
    place of :func:`math.atan2` (``tests/test_angle_kernel.py``), signed zeros included.
    """
    ax, ay = abs(x), abs(y)
    swap = ay > ax
    big_side = ay if swap else ax
    small_side = ax if swap else ay
    t = small_side / big_side if big_side != 0.0 else 0.0  # in [0, 1]
    upper = t > 0.66
    u = (t - 1.0) / (t + 1.0) if upper else t
    z = u * u
    p = (((_P0 * z + _P1) * z + _P2) * z + _P3) * z + _P4
    q = ((((z + _Q0) * z + _Q1) * z + _Q2) * z + _Q3) * z + _Q4
    r = u * (z * p / q) + u
    r = _PIO4 + (r + 0.5 * _MOREBITS) if upper else r  # atan(t)
    neg = math.copysign(1.0, x) < 0.0
    if swap:  # pi/2 -+ atan(|x| / |y|)
        r = ((_PIO2 + r) if neg else (_PIO2 - r)) + _MOREBITS
    else:
        r = (_PI - r) + 2.0 * _MOREBITS if neg else r
    return np.nan if (math.isnan(x) or math.isnan(y)) else math.copysign(r, y)


@njit(inline="always")
def _arc_angle(u0: float, u1: float, u2: float, a0: float, a1: float, a2: float, b0: float, b1: float,
               b2: float) -> float:  # pragma: no cover
    """The angle from r0 = a to r1 = b about u: atan2(u . (r0 x r1), r0 . r1 - (u . r0)(u . r1))."""
    x0 = a1 * b2 - a2 * b1
    x1 = a2 * b0 - a0 * b2
    x2 = a0 * b1 - a1 * b0
    s = u0 * x0 + u1 * x1 + u2 * x2
    c = (a0 * b0 + a1 * b1 + a2 * b2) - (u0 * a0 + u1 * a1 + u2 * a2) * (u0 * b0 + u1 * b1 + u2 * b2)
    return atan2_lane(s, c)


@njit
def _angle_block(lo: int, hi: int, axes: Any, ref0: Any, ref1: Any, fixed0: Any, out_joint: int, out_sign: float,
                 trans: Any, pairs: Any, coords: Any, scale: float, rows: Any, pts: Any) -> None:  # pragma: no cover
    """Poses lo to hi, :data:`ANGLE_LANES` at a time (one pose per SIMD lane): rows[0:J]
    the absolute angles, rows[J] ψ (where out_joint >= 0), then the transmission
    angles; pts[k] the points; all times `scale`."""
    n_j = axes.shape[1]
    n_t = trans.shape[0]
    n_p = pairs.shape[0]
    t0 = n_j + (1 if out_joint >= 0 else 0)
    L = ANGLE_LANES
    a = np.empty((n_j, 3, L))  # the block's axes, structure of arrays
    rad = np.empty(L)
    for start in range(lo, hi, L):
        nl = min(L, hi - start)
        for e in range(nl):
            for j in range(n_j):
                for i in range(3):
                    a[j, i, e] = axes[start + e, j, i]
        for j in range(n_j):
            k0, k1 = ref0[j], ref1[j]
            row = rows[j, start:start + nl]
            u = a[j]
            if k1 < 0:
                for e in range(nl):
                    rad[e] = np.nan
            elif k0 >= 0:
                r, b = a[k0], a[k1]
                for e in range(nl):
                    rad[e] = _arc_angle(u[0, e], u[1, e], u[2, e], r[0, e], r[1, e], r[2, e], b[0, e], b[1, e],
                                        b[2, e])
            else:
                f0, f1, f2 = fixed0[j, 0], fixed0[j, 1], fixed0[j, 2]
                b = a[k1]
                for e in range(nl):
                    rad[e] = _arc_angle(u[0, e], u[1, e], u[2, e], f0, f1, f2, b[0, e], b[1, e], b[2, e])
            for e in range(nl):
                row[e] = rad[e] * scale
            if j == out_joint:
                psi = rows[n_j, start:start + nl]
                for e in range(nl):
                    psi[e] = _wrap(out_sign * rad[e]) * scale
        for t in range(n_t):
            src, dst = rows[trans[t], start:start + nl], rows[t0 + t, start:start + nl]
            for e in range(nl):
                dst[e] = abs(src[e])
        for k in range(n_p):
            c0, c1, c2 = coords[k, 0], coords[k, 1], coords[k, 2]
            ia = pairs[k, 0]
            if ia < 0:
                for e in range(nl):
                    pts[k, start + e, 0], pts[k, start + e, 1], pts[k, start + e, 2] = c0, c1, c2
                continue
            u, v = a[ia], a[pairs[k, 1]]
            for e in range(nl):
                u0, u1, u2 = u[0, e], u[1, e], u[2, e]
                v0, v1, v2 = v[0, e], v[1, e], v[2, e]
                w0 = u1 * v2 - u2 * v1
                w1 = u2 * v0 - u0 * v2
                w2 = u0 * v1 - u1 * v0
                nw = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
                w0, w1, w2 = w0 / nw, w1 / nw, w2 / nw
                e0 = w1 * u2 - w2 * u1
                e1 = w2 * u0 - w0 * u2
                e2 = w0 * u1 - w1 * u0
                pts[k, start + e, 0] = u0 * c0 + e0 * c1 + w0 * c2
                pts[k, start + e, 1] = u1 * c0 + e1 * c1 + w1 * c2
                pts[k, start + e, 2] = u2 * c0 + e2 * c1 + w2 * c2


@njit(parallel=True)
def angle_kernel(axes: Any, ref0: Any, ref1: Any, fixed0: Any, out_joint: int, out_sign: float, trans: Any,
                 pairs: Any, coords: Any, scale: float, rows: Any, pts: Any) -> None:  # pragma: no cover
    """Every pose of `axes` (N, J, 3), in contiguous blocks over the threads (see
    :func:`_angle_block`)."""
    n = axes.shape[0]
    n_blocks = max(1, min(256, n // ANGLE_BLOCK))
    for blk in prange(n_blocks):
        _angle_block((n * blk) // n_blocks, (n * (blk + 1)) // n_blocks, axes, ref0, ref1, fixed0, out_joint,
                     out_sign, trans, pairs, coords, scale, rows, pts)


@dataclass(frozen=True)
class CompiledAngles:
    """The kernel's results, each quantity a contiguous row over the poses.

    Attributes
    ----------
    absolute : ndarray, shape (J, ...)
        The absolute angle of every joint (NaN: undefined or not assembled).
    output_angle : ndarray, shape (...), or None
        ψ; None where not asked for or undefined.
    transmission : ndarray, shape (T, ...)
        At the joints of the plan's ``transmission``, in that order.
    points : ndarray, shape (P, ..., 3)
        The points fixed to links.
    """

    absolute: FloatArray
    output_angle: FloatArray | None
    transmission: FloatArray
    points: FloatArray


def angles_compiled(mech: Mechanism, axes: FloatArray, points: Sequence[tuple[str, Any]] = (), *,
                    degrees: bool = False, output_angle: bool = True) -> CompiledAngles:
    """The joint angles, ψ, transmission angles and points of poses, by the kernel.

    Parameters
    ----------
    mech : Mechanism
    axes : array_like, shape (..., J, 3)
        The poses (NaN poses give NaN, but for points on the frame, which do not move).
    points : sequence of (link, point)
        Points fixed to links, as :func:`~spherikin.kinematics.angles.point_paths` takes them.
    degrees : bool
        Angles in degrees (else radians).
    output_angle : bool
        Compute ψ (where the mechanism has it).

    Returns
    -------
    CompiledAngles

    Raises
    ------
    RuntimeError
        Without numba (use :mod:`spherikin.kinematics.angles`).
    InputError
        For a bad point, as :func:`~spherikin.kinematics.angles.point_paths`.
    """
    if not HAVE_NUMBA:  # pragma: no cover - exercised where numba is missing
        raise RuntimeError("angles_compiled needs numba")
    tables = angle_tables(mech)
    pairs, coords = point_tables(mech, points)
    arr = np.asarray(axes, dtype=float)
    batch = arr.shape[:-2]
    flat = np.ascontiguousarray(arr.reshape(-1, *arr.shape[-2:]))
    n, n_j = flat.shape[0], flat.shape[1]
    out_j = tables.output_joint if output_angle else -1
    n_rows = n_j + (1 if out_j >= 0 else 0) + len(tables.transmission)
    rows = np.empty((n_rows, n))
    pts = np.empty((len(points), n, 3))
    if n:
        args = (flat, tables.ref0, tables.ref1, tables.fixed0, out_j, tables.output_sign, tables.transmission,
                pairs, coords, DEGREES if degrees else 1.0, rows, pts)
        # one entry point for every batch (the one `spherikin warm` compiles); a small
        # batch is one block
        angle_kernel(*args)
    rows = rows.reshape(n_rows, *batch)
    return CompiledAngles(rows[:n_j], rows[n_j] if out_j >= 0 else None, rows[n_rows - len(tables.transmission):],
                          pts.reshape(len(points), *batch, 3))


__all__ = ["ANGLE_BLOCK", "ANGLE_LANES", "AngleTables", "CompiledAngles", "angle_kernel", "angle_tables",
           "angles_compiled", "atan2_lane", "point_tables"]
