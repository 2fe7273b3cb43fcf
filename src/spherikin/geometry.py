"""Geometry on the unit sphere: unit vectors, great circles, the positive shell, the reference plane.

Every function takes and returns arrays of shape ``(..., 3)`` (points, axes, great-circle
normals) and broadcasts over the leading axes. Angles are in radians.

The *positive shell* of the paper (Section 3) is the set of unit vectors with x > 0, or
x = 0 and y > 0, or x = y = 0 and z > 0: one representative of every axis through O.
The *reference plane* is the plane x = 1, tangent to the sphere at C = (1, 0, 0); the
positive hemisphere maps onto it one-to-one by central projection, and points of the
infinity great circle (IGC, x = 0) are its points at infinity, known by direction.
"""

from __future__ import annotations

from enum import Enum

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import GeometryError

FloatArray = NDArray[np.float64]

#: Default absolute tolerance of the geometric predicates (dimensionless).
ATOL = 1e-12


def _as_vectors(v: ArrayLike, name: str = "v", width: int = 3) -> FloatArray:
    try:
        arr = np.asarray(v, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f"Expected {name} as an array of numbers of shape (..., {width}), got {exc}") from None
    if arr.ndim == 0 or arr.shape[-1] != width:
        raise GeometryError(f"Expected {name} of shape (..., {width}), got {arr.shape}")
    return arr


def _robust_norm(arr: FloatArray) -> FloatArray:
    """Norm over the last axis, keepdims, without overflow or underflow for huge or tiny
    finite components (NaN where a component is NaN, inf where one is infinite)."""
    scale = np.max(np.abs(arr), axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        safe = np.where((scale > 0) & np.isfinite(scale), scale, 1.0)
        n = safe * np.linalg.norm(arr / safe, axis=-1, keepdims=True)
    return np.where(np.isfinite(scale), n, scale)


def norm(v: ArrayLike) -> FloatArray:
    """Euclidean norm over the last axis.

    Returns
    -------
    ndarray, shape (...)
    """
    return np.linalg.norm(_as_vectors(v), axis=-1)


def normalize(v: ArrayLike, atol: float = ATOL) -> FloatArray:
    """Scale vectors to unit length.

    Parameters
    ----------
    v : array_like, shape (..., 3)
    atol : float
        Vectors shorter than this are rejected.

    Returns
    -------
    ndarray, shape (..., 3)

    Raises
    ------
    GeometryError
        If any vector is shorter than `atol` or not finite.

    Examples
    --------
    >>> normalize([0.0, 3.0, 4.0])
    array([0. , 0.6, 0.8])
    """
    arr = _as_vectors(v)
    if not np.all(np.isfinite(arr)):
        raise GeometryError("Expected finite vectors, got a NaN or infinite component")
    n = _robust_norm(arr)
    if np.any(n <= atol):
        raise GeometryError(f"Expected non-zero vectors, got a vector of length {float(n.min()):.3g}")
    return arr / n


def normalize_or_nan(v: ArrayLike, atol: float = ATOL) -> FloatArray:
    """Like :func:`normalize`, but vectors shorter than `atol` become NaN instead of raising.

    For batched kernels where degenerate entries are flagged, not fatal.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    arr = _as_vectors(v)
    n = _robust_norm(arr)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = arr / n
    return np.where((n > atol) & np.isfinite(n), out, np.nan)


def on_positive_shell(p: ArrayLike, atol: float = ATOL) -> NDArray[np.bool_]:
    """Whether unit vectors lie on the positive shell (within `atol` on each test).

    Returns
    -------
    ndarray of bool, shape (...)

    Examples
    --------
    >>> on_positive_shell([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [1e-13, -1.0, 0.0]])
    array([False,  True, False])
    """
    p = _as_vectors(p)
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    return (x > atol) | ((np.abs(x) <= atol) & ((y > atol) | ((np.abs(y) <= atol) & (z > 0))))


def to_positive_shell(p: ArrayLike, atol: float = ATOL) -> FloatArray:
    """The representative on the positive shell of each axis: p or -p.

    Components within `atol` of zero count as zero when choosing the sign, so an axis on
    the infinity great circle (IGC) keeps a stable representative.

    Returns
    -------
    ndarray, shape (..., 3)

    Examples
    --------
    >>> to_positive_shell([-1.0, 0.0, 0.0])
    array([1., 0., 0.])
    """
    p = _as_vectors(p)
    # "+ 0.0" turns the -0.0 that a sign flip of a zero component gives into +0.0.
    return p * positive_shell_sign(p, atol)[..., None] + 0.0


def positive_shell_sign(p: ArrayLike, atol: float = ATOL) -> FloatArray:
    """+1 where p is on the positive shell, -1 where -p is (0 for a zero vector).

    Returns
    -------
    ndarray, shape (...)
    """
    p = _as_vectors(p)
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    sign = np.where(
        np.abs(x) > atol,
        np.sign(x),
        np.where(np.abs(y) > atol, np.sign(y), np.sign(z)),
    )
    return sign.astype(float)


def arc_length(p: ArrayLike, q: ArrayLike) -> FloatArray:
    """Great-circle distance between unit vectors, in radians, in [0, pi].

    Uses atan2 of sine and cosine, accurate at 0 and pi.

    Returns
    -------
    ndarray, shape (...)

    Examples
    --------
    >>> float(arc_length([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]))  # pi / 2
    1.5707963267948966
    """
    p, q = _as_vectors(p, "p"), _as_vectors(q, "q")
    return np.arctan2(np.linalg.norm(np.cross(p, q), axis=-1), np.sum(p * q, axis=-1))


def axis_angle(p: ArrayLike, q: ArrayLike) -> FloatArray:
    """Angle between the axes through p and q (p and -p are one axis), in [0, pi/2].

    This is the distance between two poles on the positive shell.

    Returns
    -------
    ndarray, shape (...)
    """
    p, q = _as_vectors(p, "p"), _as_vectors(q, "q")
    return np.arctan2(np.linalg.norm(np.cross(p, q), axis=-1), np.abs(np.sum(p * q, axis=-1)))


def great_circle_normal(p: ArrayLike, q: ArrayLike, atol: float = ATOL) -> FloatArray:
    """Unit normal of the great circle through p and q: (p x q) / |p x q|.

    Returns NaN where p and q are coincident or antipodal (|p x q| <= `atol`), because
    the circle is not determined there.

    Returns
    -------
    ndarray, shape (..., 3)

    Examples
    --------
    >>> great_circle_normal([1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    array([0., 0., 1.])
    """
    return normalize_or_nan(np.cross(_as_vectors(p, "p"), _as_vectors(q, "q")), atol)


class IntersectionKind(str, Enum):
    """Outcome of intersecting two great circles."""

    POINT = "point"
    """The circles meet in one axis."""
    SAME_CIRCLE = "same circle"
    """The two circles coincide: every point of it is common."""
    UNDETERMINED_CIRCLE = "undetermined circle"
    """A circle's two defining points coincide or are antipodal."""


def great_circle_intersection(
    p1: ArrayLike, q1: ArrayLike, p2: ArrayLike, q2: ArrayLike, atol: float = 1e-9
) -> tuple[FloatArray, NDArray[np.object_]]:
    """Intersection on the positive shell of the great circles (p1, q1) and (p2, q2).

    This is the construction of the spherical Aronhold-Kennedy theorem (Section 3): a
    secondary pole is the meeting point of two great circles through known poles.

    Parameters
    ----------
    p1, q1, p2, q2 : array_like, shape (..., 3)
        Unit vectors; circle 1 passes through p1 and q1, circle 2 through p2 and q2.
    atol : float
        Sine below which two points count as coincident or antipodal, or two circles as
        the same.

    Returns
    -------
    point : ndarray, shape (..., 3)
        The intersection on the positive shell; NaN where it is not a single axis.
    kind : ndarray of IntersectionKind, shape (...)
        What was found, naming the degenerate cases.

    Examples
    --------
    >>> point, kind = great_circle_intersection([0, 1, 0], [0, 0, 1], [1, 0, 0], [0, 0, 1])
    >>> point, kind[()]
    (array([0., 0., 1.]), <IntersectionKind.POINT: 'point'>)
    """
    n1 = great_circle_normal(p1, q1, atol)
    n2 = great_circle_normal(p2, q2, atol)
    point = to_positive_shell(np.nan_to_num(normalize_or_nan(np.cross(n1, n2), atol), nan=0.0))
    circle_bad = np.isnan(n1[..., 0]) | np.isnan(n2[..., 0])
    same = ~circle_bad & (np.linalg.norm(np.cross(n1, n2), axis=-1) <= atol)
    good = ~circle_bad & ~same
    # Fill an object array element-wise: np.where on Enum members would turn them into strings.
    kind = np.empty(good.shape, dtype=object)
    kind.fill(IntersectionKind.POINT)
    kind[same] = IntersectionKind.SAME_CIRCLE
    kind[circle_bad] = IntersectionKind.UNDETERMINED_CIRCLE
    point = np.where(good[..., None], point, np.nan)
    return point, kind


def lies_on_great_circle(point: ArrayLike, normal: ArrayLike, atol: float = 1e-9) -> NDArray[np.bool_]:
    """Whether unit vectors lie on the great circle of unit normal `normal`.

    Returns
    -------
    ndarray of bool, shape (...)
    """
    point, normal = _as_vectors(point, "point"), _as_vectors(normal, "normal")
    return np.abs(np.sum(point * normal, axis=-1)) <= atol


def triple_product(a: ArrayLike, b: ArrayLike, c: ArrayLike) -> FloatArray:
    """det[a, b, c]: zero exactly where three unit vectors lie on one great circle.

    Returns
    -------
    ndarray, shape (...)
    """
    return np.sum(np.cross(_as_vectors(a, "a"), _as_vectors(b, "b")) * _as_vectors(c, "c"), axis=-1)


def to_reference_plane(p: ArrayLike, atol: float = ATOL) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Central projection onto the reference plane x = 1.

    Parameters
    ----------
    p : array_like, shape (..., 3)
        Unit vectors; each axis is first taken to the positive shell.

    Returns
    -------
    yz : ndarray, shape (..., 2)
        Plane coordinates (y/x, z/x) for points of the positive hemisphere; for points of
        the IGC (|x| <= atol), the unit direction (y, z) of the point at infinity.
    at_infinity : ndarray of bool, shape (...)
        True for IGC points, whose `yz` is a direction.

    Examples
    --------
    >>> yz, at_infinity = to_reference_plane([[-2.0, 2.0, 1.0], [0.0, -0.6, 0.8]])
    >>> yz
    array([[-1. , -0.5],
           [ 0.6, -0.8]])
    >>> at_infinity
    array([False,  True])
    """
    p = to_positive_shell(p, atol)
    x = p[..., 0]
    at_inf = np.abs(x) <= atol
    safe_x = np.where(at_inf, 1.0, x)
    finite = p[..., 1:] / safe_x[..., None]
    direction = normalize_or_nan(np.concatenate([np.zeros_like(x)[..., None], p[..., 1:]], axis=-1))[..., 1:]
    return np.where(at_inf[..., None], direction, finite), at_inf


def from_reference_plane(yz: ArrayLike, at_infinity: ArrayLike = False) -> FloatArray:
    """Inverse of :func:`to_reference_plane`.

    Parameters
    ----------
    yz : array_like, shape (..., 2)
    at_infinity : array_like of bool, shape (...)
        Where True, `yz` is the direction of an IGC point.

    Returns
    -------
    ndarray, shape (..., 3)
        Unit vectors on the positive shell.

    Examples
    --------
    >>> from_reference_plane([0.0, 0.0])
    array([1., 0., 0.])
    >>> from_reference_plane([-0.6, 0.8], at_infinity=True)  # the IGC point, as an axis
    array([ 0. ,  0.6, -0.8])
    """
    yz = _as_vectors(yz, "yz", 2)
    try:
        inf = np.broadcast_to(np.asarray(at_infinity, dtype=bool), yz.shape[:-1])
    except ValueError:
        raise GeometryError(
            f"Expected at_infinity of shape {yz.shape[:-1]} (or broadcastable), got {np.shape(at_infinity)}"
        ) from None
    x = np.where(inf, 0.0, 1.0)
    return to_positive_shell(normalize(np.concatenate([x[..., None], yz], axis=-1)))


def rotation_matrix(axis: ArrayLike, angle: ArrayLike) -> FloatArray:
    """Rotation by `angle` (radians, right-handed) about `axis` (Rodrigues).

    Parameters
    ----------
    axis : array_like, shape (..., 3)
        Rotation axes; normalised here, so any non-zero length will do.
    angle : array_like, shape (...)
        Radians, right-handed about `axis`.

    Returns
    -------
    ndarray, shape (..., 3, 3)
        ``R @ v`` rotates v; R is orthonormal with determinant +1.

    Raises
    ------
    GeometryError
        If an axis is zero or not finite, or has the wrong shape.

    Examples
    --------
    >>> rotation_matrix([0.0, 0.0, 1.0], np.pi / 2) @ [1.0, 0.0, 0.0]
    array([6.123234e-17, 1.000000e+00, 0.000000e+00])
    """
    return rodrigues(rodrigues_terms(normalize(_as_vectors(axis, "axis"))), angle)


def rodrigues_terms(axis: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The angle-free terms of Rodrigues' formula for unit axes: ``skew(k)`` and ``k k^T``.

    Computed once per axis, they make :func:`rodrigues` cheap in a loop over angles.

    Parameters
    ----------
    axis : ndarray, shape (..., 3)
        Unit axes (not checked).

    Returns
    -------
    kx, outer : ndarray, shape (..., 3, 3)
    """
    k = np.asarray(axis, dtype=float)
    return skew(k), k[..., :, None] * k[..., None, :]


def rodrigues(terms: tuple[FloatArray, FloatArray], angle: ArrayLike) -> FloatArray:
    """``cos(t) I + sin(t) [k]x + (1 - cos(t)) k k^T``: the rotation by t about unit k.

    The one implementation of the formula (:func:`rotation_matrix` checks and
    normalises its axis, then calls this).

    Parameters
    ----------
    terms : (ndarray, ndarray), each shape (..., 3, 3)
        From :func:`rodrigues_terms`.
    angle : array_like, shape (...)
        Radians, right-handed; broadcasts with the terms' leading axes.

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    angle = np.asarray(angle, dtype=float)
    c, s = np.cos(angle)[..., None, None], np.sin(angle)[..., None, None]
    return c * _EYE + s * terms[0] + (1.0 - c) * terms[1]


_EYE = np.eye(3)
_EYE.flags.writeable = False


def skew(v: ArrayLike) -> FloatArray:
    """Cross-product matrix [v]x, so that skew(v) @ w == cross(v, w).

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    v = _as_vectors(v)
    z = np.zeros(v.shape[:-1])
    return np.stack(
        [
            np.stack([z, -v[..., 2], v[..., 1]], axis=-1),
            np.stack([v[..., 2], z, -v[..., 0]], axis=-1),
            np.stack([-v[..., 1], v[..., 0], z], axis=-1),
        ],
        axis=-2,
    )


def cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """Cross product over the last axis, broadcasting; unchecked and faster than ``np.cross``.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def orthonormal_pair(a: FloatArray) -> FloatArray:
    """Two unit vectors orthogonal to the unit vector a and to each other: a basis of its
    normal plane, as columns.

    Returns
    -------
    ndarray, shape (..., 3, 2)
        ``e1 = a x h / |a x h|`` (h the coordinate axis least along a), ``e2 = a x e1``.
    """
    a = np.asarray(a, dtype=float)
    e1 = cross(a, _EYE[np.argmin(np.abs(a), axis=-1)])
    e1 = e1 / np.linalg.norm(e1, axis=-1, keepdims=True)
    return np.stack([e1, cross(a, e1)], axis=-1)


def orthonormal_frame(p: FloatArray, m: FloatArray) -> FloatArray:
    """The right-handed frame of two unit vectors: p, the unit part of m orthogonal to p, and
    their cross product, as columns.

    Returns
    -------
    ndarray, shape (..., 3, 3)
        The second and third columns NaN where m is parallel to p.
    """
    e2 = m - np.sum(m * p, axis=-1, keepdims=True) * p
    with np.errstate(invalid="ignore", divide="ignore"):
        e2 = e2 / np.linalg.norm(e2, axis=-1, keepdims=True)
    return np.stack([p, e2, cross(p, e2)], axis=-1)


def swing(centre: ArrayLike, towards: ArrayLike, arc: ArrayLike, angle: ArrayLike) -> FloatArray:
    """The point at `arc` from `centre`, turned by `angle` right-handed about `centre` from
    the great circle through `centre` and `towards`.

    Parameters
    ----------
    centre, towards : array_like, shape (..., 3)
        Unit vectors, not parallel.
    arc, angle : array_like, shape (...)
        Radians.

    Returns
    -------
    ndarray, shape (..., 3)
        A unit vector.

    Examples
    --------
    >>> swing([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], np.pi / 2, np.pi / 2).round(12)
    array([0., 0., 1.])
    """
    frame = orthonormal_frame(np.asarray(centre, dtype=float), np.asarray(towards, dtype=float))
    arc, angle = np.asarray(arc, dtype=float)[..., None], np.asarray(angle, dtype=float)[..., None]
    out = np.cos(arc) * frame[..., 0] + np.sin(arc) * (np.cos(angle) * frame[..., 1] + np.sin(angle) * frame[..., 2])
    return np.asarray(out / np.linalg.norm(out, axis=-1, keepdims=True), dtype=float)


def circle_intersection(
    p: ArrayLike, q: ArrayLike, cos_p: ArrayLike, cos_q: ArrayLike, sign: ArrayLike, *, atol: float = 1e-12
) -> tuple[FloatArray, FloatArray]:
    """The unit vector m with m . p = cos_p and m . q = cos_q on the side `sign` of p x q.

    The small circles (cones) of angular radii arccos(cos_p) about p and arccos(cos_q)
    about q meet in 0, 1 or 2 points, m = a p + b q + c (p x q) with
    c = sign * sqrt(D / (1 - g^2)), g = p . q.

    Parameters
    ----------
    p, q : array_like, shape (..., 3)
        Unit vectors.
    cos_p, cos_q : array_like, shape (...)
    sign : array_like, shape (...)
        +1 or -1: the sign of det[p, q, m].
    atol : float
        Discriminants down to ``-atol`` count as touching circles.

    Returns
    -------
    m : ndarray, shape (..., 3)
        NaN where the circles do not meet (D < -atol) or p and q are parallel.
    discriminant : ndarray, shape (...)
        D = 1 - a^2 - b^2 - 2 a b g: positive where the circles cross, 0 where they touch
        (the fold of a dyad: an input dead centre); NaN where p and q are parallel.

    Examples
    --------
    >>> m, d = circle_intersection([1, 0, 0], [0, 1, 0], 0.0, 0.0, 1.0)
    >>> m
    array([0., 0., 1.])
    """
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    cp, cq = np.asarray(cos_p, dtype=float), np.asarray(cos_q, dtype=float)
    g = np.sum(p * q, axis=-1)
    den = 1.0 - g * g
    with np.errstate(invalid="ignore", divide="ignore"):
        a = (cp - cq * g) / den
        b = (cq - cp * g) / den
        disc = 1.0 - a * a - b * b - 2.0 * a * b * g
        c = np.asarray(sign, dtype=float) * np.sqrt(np.clip(disc, 0.0, None) / den)
        m = a[..., None] * p + b[..., None] * q + c[..., None] * cross(p, q)
        m = m / np.linalg.norm(m, axis=-1, keepdims=True)
    bad = ~(disc >= -atol) | ~(den > 1e-14)
    return np.where(bad[..., None], np.nan, m), np.where(den > 1e-14, disc, np.nan)


def fit_rotation(before: ArrayLike, after: ArrayLike) -> FloatArray:
    """The rotation that best takes the unit vectors `before` onto `after` (Kabsch, by
    :meth:`scipy.spatial.transform.Rotation.align_vectors`).

    Parameters
    ----------
    before, after : array_like, shape (n, 3)

    Returns
    -------
    ndarray, shape (3, 3)
        ``after[k] ~= R @ before[k]`` in the least-squares sense; proper (det +1). Where
        the vectors are all parallel the fit leaves a spin about them free, and the SVD's
        choice is returned.
    """
    import warnings

    from scipy.spatial.transform import Rotation

    a, b = _as_vectors(before, "before"), _as_vectors(after, "after")
    with warnings.catch_warnings():  # all parallel: the spin is free, as documented
        warnings.simplefilter("ignore", UserWarning)
        rotation, _ = Rotation.align_vectors(b.reshape(-1, 3), a.reshape(-1, 3))
    return np.asarray(rotation.as_matrix(), dtype=float)
