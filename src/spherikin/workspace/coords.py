"""Output coordinates: the output's orientation as a matrix, tilt-and-torsion angles or a
rotation vector; a point output's direction as azimuth and elevation.

The output of a mechanism with an output link is the rotation R of the output link o
relative to its reference k, taken from the file's pose (the file's pose is R = I) and
acting in frame coordinates: a direction fixed in o that is u at the file's pose is R u.

**Tilt and torsion** (Bonev and Gosselin) are taken in the *output frame* Q = [x', y', z']
(orthonormal columns, frame coordinates; :func:`output_frame`)::

    Q^T R Q = Rz(phi) Ry(theta) Rz(sigma - phi)

phi is the azimuth, theta the tilt (the angle between z' and R z', in [0, 180] degrees),
sigma the torsion, so that R z' = Q (sin theta cos phi, sin theta sin phi, cos theta). At
theta = 0 the azimuth is undetermined; it is reported as 0 and sigma is the turn about z'.
The conversions are :class:`scipy.spatial.transform.Rotation`'s, the intrinsic "ZYZ" Euler
angles (phi, theta, sigma - phi).

A **rotation vector** is R's axis times its angle, frame coordinates, in degrees.

A **point output** (``output.point``: a joint's axis point p, such as a 5R's C) has as output
the direction p, in the point frame P = [p0, y'', z''] of its file position p0::

    p = P (cos el cos az, cos el sin az, sin el)

so that the file's position is az = el = 0, azimuth turns about z'' and elevation tilts
towards z''.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from ..errors import InputError
from ..model import Mechanism

FloatArray = NDArray[np.float64]

#: Sums of axes shorter than this do not define a direction (the next choice is used).
AXIS_TOL = 1e-9
#: Tilts below this (radians) count as zero: the azimuth is then reported as 0.
TILT_ZERO = 1e-12


@dataclass(frozen=True)
class OutputFrame:
    """The frame in which a mechanism's output coordinates are read.

    Attributes
    ----------
    kind : {"orientation", "point"}
    basis : ndarray, shape (3, 3)
        Orthonormal columns, frame coordinates: (x', y', z') of the output frame Q, or
        (p0, y'', z'') of the point frame P.
    """

    kind: str
    basis: FloatArray

    @property
    def axis(self) -> FloatArray:
        """z' (the tilt axis) or z'' (the point frame's pole)."""
        return np.asarray(self.basis[:, 2])


def _unit(v: FloatArray) -> FloatArray | None:
    n = float(np.linalg.norm(v))
    return None if not n > AXIS_TOL or not math.isfinite(n) else v / n


def complete_frame(z: FloatArray) -> FloatArray:
    """An orthonormal right-handed basis (x', y', z) about the unit vector z.

    x' is the frame axis (x, then y, then z) least aligned with z (the first of those
    within 1e-12 of the smallest |e . z|), projected onto the plane normal to z and
    scaled to unit length; y' = z x x'.

    Returns
    -------
    ndarray, shape (3, 3)
        Columns x', y', z.
    """
    z = np.asarray(z, dtype=float)
    z = np.where(np.abs(z) < 1e-14, 0.0, z)  # rounding noise of a sum of axes: keep the frame exact
    z = z / np.linalg.norm(z)
    dots = np.abs(z)
    k = int(np.flatnonzero(dots <= dots.min() + 1e-12)[0])
    e = np.eye(3)[k]
    x = e - float(e @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def output_frame(mech: Mechanism, axis: ArrayLike | None = None) -> OutputFrame:
    """The output frame (tilt-and-torsion) or point frame (azimuth-elevation) of `mech`.

    Parameters
    ----------
    mech : Mechanism
    axis : array_like, shape (3,), optional
        Output link: the tilt axis z' (frame coordinates, any length). Default: the sum of
        the output link's joint axes at the file's pose (as written) scaled to unit length;
        where that sum vanishes, the sum of the frame's joint axes; where that vanishes
        too, the frame's z axis. Point output: the pole z'' is `axis` projected normal to
        p0; default: the frame axis least aligned with p0, projected likewise.

    Returns
    -------
    OutputFrame

    Raises
    ------
    InputError
        ``argument`` "axis": not three finite numbers, zero, or (point output) parallel to p0.
    """
    given = None
    if axis is not None:
        try:
            given = np.asarray(axis, dtype=float).reshape(3)
        except (TypeError, ValueError):
            raise InputError("expected three numbers X, Y, Z", "axis", value=axis) from None
        if not np.all(np.isfinite(given)) or _unit(given) is None:
            raise InputError("expected a finite, non-zero direction", "axis", value=[float(c) for c in given])
    if mech.output.point is not None:
        p0 = mech.axes[mech.joint_index[mech.output.point]]
        if given is None:
            pole = complete_frame(p0)[:, 0]
        else:
            pole = _unit(given - float(given @ p0) * p0)  # type: ignore[assignment]
            if pole is None:
                raise InputError(f"the pole must not be parallel to the point {mech.output.point}'s direction",
                                 "axis", value=[float(c) for c in given])
        return OutputFrame("point", np.column_stack([p0, np.cross(pole, p0), pole]))
    if given is not None:
        z = _unit(given)
    else:
        on_output = [j for j, jt in enumerate(mech.joints) if mech.output.link in jt.links]
        on_frame = [j for j, jt in enumerate(mech.joints) if mech.frame in jt.links]
        z = _unit(mech.axes[on_output].sum(axis=0)) if on_output else None
        if z is None and on_frame:
            z = _unit(mech.axes[on_frame].sum(axis=0))
        if z is None:
            z = np.array([0.0, 0.0, 1.0])
    assert z is not None
    return OutputFrame("orientation", complete_frame(z))


# ---------------------------------------------------------------------- orientations
def tt_matrix(frame: OutputFrame, phi: ArrayLike, theta: ArrayLike, sigma: ArrayLike) -> FloatArray:
    """R (frame coordinates) of tilt-and-torsion angles (radians), any batch shape.

    Returns
    -------
    ndarray, shape (..., 3, 3)
        ``Q Rz(phi) Ry(theta) Rz(sigma - phi) Q^T``.
    """
    phi, theta, sigma = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (phi, theta, sigma)))
    angles = np.stack([phi, theta, sigma - phi], axis=-1).reshape(-1, 3)
    local = Rotation.from_euler("ZYZ", angles).as_matrix()
    q = frame.basis
    out = np.einsum("ab,nbc,dc->nad", q, local, q)
    return np.asarray(out.reshape(*phi.shape, 3, 3))


def matrix_tt(frame: OutputFrame, r: ArrayLike) -> FloatArray:
    """Tilt-and-torsion angles (phi, theta, sigma), radians, of rotation matrices.

    phi and sigma are in (-pi, pi], theta in [0, pi]; phi is 0 where theta is 0.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    r = np.asarray(r, dtype=float)
    q = frame.basis
    local = np.einsum("ba,...bc,cd->...ad", q, r, q).reshape(-1, 3, 3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # gimbal lock at theta = 0: handled below
        euler = Rotation.from_matrix(local).as_euler("ZYZ")
    phi, theta, rest = euler[:, 0], euler[:, 1], euler[:, 2]
    sigma = phi + rest
    flat = theta <= TILT_ZERO
    # at theta = 0 only phi + (sigma - phi) = sigma is determined
    sigma = np.where(flat, np.arctan2(local[:, 1, 0] - local[:, 0, 1], local[:, 0, 0] + local[:, 1, 1]), sigma)
    phi = np.where(flat, 0.0, phi)
    out = np.stack([_wrap(phi), theta, _wrap(sigma)], axis=-1)
    return np.asarray(out.reshape(*r.shape[:-2], 3))


def _wrap(a: FloatArray) -> FloatArray:
    return np.asarray(np.pi - np.mod(np.pi - a, 2 * np.pi))


def rotvec_matrix(v: ArrayLike) -> FloatArray:
    """R of a rotation vector (radians), frame coordinates."""
    return np.asarray(Rotation.from_rotvec(np.asarray(v, dtype=float)).as_matrix())


def matrix_rotvec(r: ArrayLike) -> FloatArray:
    """The rotation vector (radians) of R."""
    return np.asarray(Rotation.from_matrix(np.asarray(r, dtype=float)).as_rotvec())


def direction_point(frame: OutputFrame, az: ArrayLike, el: ArrayLike) -> FloatArray:
    """The unit direction p of azimuth and elevation (radians), any batch shape.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    az, el = np.broadcast_arrays(np.asarray(az, dtype=float), np.asarray(el, dtype=float))
    local = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=-1)
    return np.asarray(local @ frame.basis.T)


def point_direction(frame: OutputFrame, p: ArrayLike) -> FloatArray:
    """Azimuth and elevation (radians) of unit directions p.

    Returns
    -------
    ndarray, shape (..., 2)
    """
    local = np.asarray(p, dtype=float) @ frame.basis
    return np.stack([np.arctan2(local[..., 1], local[..., 0]), np.arcsin(np.clip(local[..., 2], -1.0, 1.0))], axis=-1)


# ---------------------------------------------------------------------- the requested output
@dataclass(frozen=True)
class Orientation:
    """One output, in every form (``orientation`` of ``spherikin ik --json``).

    Attributes
    ----------
    frame : OutputFrame
    matrix : ndarray, shape (3, 3) or None
        R (an output link).
    point : ndarray, shape (3,) or None
        p (a point output).
    """

    frame: OutputFrame
    matrix: FloatArray | None = None
    point: FloatArray | None = None

    @property
    def tt(self) -> FloatArray | None:
        """(phi, theta, sigma), radians."""
        return None if self.matrix is None else matrix_tt(self.frame, self.matrix)

    @property
    def rotvec(self) -> FloatArray | None:
        """The rotation vector, radians."""
        return None if self.matrix is None else matrix_rotvec(self.matrix)

    @property
    def direction(self) -> FloatArray | None:
        """(az, el) of a point output, radians."""
        return None if self.point is None else point_direction(self.frame, self.point)

    def as_dict(self) -> dict[str, Any]:
        """Degrees: ``matrix``, ``tt`` {phi, theta, sigma}, ``rotvec``, or ``point`` and
        ``direction`` {azimuth, elevation}; ``frame``: the output frame's columns."""
        out: dict[str, Any] = {"frame": [[float(c) for c in col] for col in self.frame.basis.T]}
        if self.matrix is not None:
            tt = np.degrees(self.tt)  # type: ignore[arg-type]
            out.update(matrix=[[float(c) for c in row] for row in self.matrix],
                       tt={"phi": float(tt[0]), "theta": float(tt[1]), "sigma": float(tt[2])},
                       rotvec=[float(c) for c in np.degrees(self.rotvec)])  # type: ignore[arg-type]
        else:
            d = np.degrees(self.direction)  # type: ignore[arg-type]
            out.update(point=[float(c) for c in self.point],  # type: ignore[union-attr]
                       direction={"azimuth": float(d[0]), "elevation": float(d[1])})
        return out


def _three(value: Any, argument: str, count: int = 3) -> FloatArray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"expected {count} numbers", argument, value=value) from None
    if arr.shape != (count,) or not np.all(np.isfinite(arr)):
        raise InputError(f"expected {count} finite numbers", argument, value=value)
    return arr


def requested(mech: Mechanism, rotation: Any = None, *, tt: Sequence[float] | None = None,
              rotvec: Sequence[float] | None = None, direction: Sequence[float] | None = None,
              degrees: bool = False, axis: ArrayLike | None = None) -> Orientation:
    """The requested output of `mech` from exactly one of its forms.

    Parameters
    ----------
    mech : Mechanism
    rotation : array_like (3, 3) or scipy Rotation, optional
        R, frame coordinates (an output link).
    tt : (phi, theta, sigma), optional
        Tilt-and-torsion angles (an output link).
    rotvec : (x, y, z), optional
        A rotation vector (an output link).
    direction : (az, el), optional
        A point output's azimuth and elevation.
    degrees : bool
        `tt`, `rotvec` and `direction` are in degrees (default radians).
    axis : array_like, optional
        See :func:`output_frame`.

    Returns
    -------
    Orientation

    Raises
    ------
    InputError
        Unless exactly one form is given, and it fits the output (a rotation for an output
        link, a direction for a point), or for a matrix that is not a rotation.
    """
    given = [n for n, v in (("rotation", rotation), ("tt", tt), ("rotvec", rotvec), ("direction", direction))
             if v is not None]
    if len(given) != 1:
        raise InputError(f"expected exactly one of rotation, tt, rotvec, direction; got {', '.join(given) or 'none'}",
                         given[1] if len(given) > 1 else "rotation")
    frame = output_frame(mech, axis)
    scale = math.pi / 180 if degrees else 1.0
    if frame.kind == "point":
        if direction is None:
            raise InputError(f"the output is the point {mech.output.point}: give its direction (azimuth, "
                             "elevation), not an orientation", given[0])
        az, el = _three(direction, "direction", 2) * scale
        return Orientation(frame, point=direction_point(frame, az, el))
    if direction is not None:
        raise InputError(f"the output is the link {mech.output.link}: give an orientation (tt, rotvec or rotation), "
                         "not a direction", "direction")
    if tt is not None:
        phi, theta, sigma = _three(tt, "tt") * scale
        return Orientation(frame, matrix=tt_matrix(frame, phi, theta, sigma))
    if rotvec is not None:
        return Orientation(frame, matrix=rotvec_matrix(_three(rotvec, "rotvec") * scale))
    if isinstance(rotation, Rotation):
        m = rotation.as_matrix()
    else:
        try:
            m = np.asarray(rotation, dtype=float)
        except (TypeError, ValueError):
            raise InputError("expected a 3 x 3 rotation matrix or a scipy Rotation", "rotation") from None
    if m.shape != (3, 3) or not np.all(np.isfinite(m)):
        raise InputError(f"expected a 3 x 3 rotation matrix, got shape {m.shape}", "rotation")
    if np.max(np.abs(m @ m.T - np.eye(3))) > 1e-9 or np.linalg.det(m) <= 0:
        raise InputError("expected a rotation matrix (orthonormal, determinant +1)", "rotation")
    return Orientation(frame, matrix=Rotation.from_matrix(m).as_matrix())
