"""Joint angles, the output angle ψ, transmission angles and points carried by links.

The **absolute angle** of a joint j with links (L0, L1) and axis u is the angle, right-handed
about u, from the arc j-r0 to the arc j-r1, where r0 is the axis of the first other joint of
L0 (in the file's joint order) whose axis is not parallel to u, and r1 likewise for L1. For a
four-bar A, B, C, D (ground A-D, crank A-B) the absolute angle at A is the angle from the arc
A-D to the arc A-B: the input angle of ``spherikin new four-bar``. A link without such a
joint has no arc at j; the frame then uses the first of the frame's x, y, z axes that is not
parallel to u, and the angle of a moving link is undefined (NaN). Absolute angles are in
(-pi, pi].

The **offset** of a joint is its absolute angle minus the absolute angle at the file's pose,
in (-pi, pi]: the turn of L1 relative to L0 from the file's pose (so the offset of an input
joint is the ``--input`` value, modulo a full turn).

The **output angle** ψ of a 1-dof mechanism is the absolute angle of the joint between the
output link o and its reference k, as the turn of o relative to k (the four-bar's ψ at D,
from the arc D-A to the arc D-C when the joint is written [ground, rocker]); it is undefined
where no joint joins o and k.

The **transmission angle** at a revolute joint j that is not an input and not on the frame,
both of whose links are binary (each carries exactly one other joint, not parallel to u), is
the unsigned angle between the two arcs at j, in [0, pi]: the angle between coupler and
rocker at C of a four-bar. It is 0 or pi where the two arcs lie on one great circle (a dead
centre); 90 degrees transmits best.

All functions take poses as arrays (..., J, 3) and work on any batch shape.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..model import Mechanism

FloatArray = NDArray[np.float64]

#: Axes whose cross product is shorter than this count as parallel when choosing the arcs.
PARALLEL_TOL = 1e-9


def wrap(angle: Any) -> Any:
    """An angle (radians, array or scalar) wrapped to (-pi, pi]."""
    a = np.asarray(angle, dtype=float)
    w = np.pi - np.mod(np.pi - a, 2 * np.pi)
    return w if w.ndim else float(w)


@dataclass(frozen=True)
class AnglePlan:
    """Which joints define the arcs of every joint angle of a mechanism.

    Attributes
    ----------
    ref0, ref1 : tuple of int
        Per joint, the joint whose axis gives the arc on ``links[0]`` / ``links[1]``; -1
        where the link has none (then `fixed0` is used on the frame, else NaN).
    fixed0 : tuple of (tuple of 3 float or None)
        Per joint whose ``links[0]`` is the frame and has no other joint: the frame axis used.
    output_joint : int
        The joint between the output link and its reference (-1: none, or a point output).
    output_sign : float
        +1 where that joint's links are [reference, output], -1 where reversed.
    transmission : tuple of int
        The joints with a transmission angle.
    at_file : ndarray, shape (J,)
        The absolute angles at the file's pose (radians).
    """

    ref0: tuple[int, ...]
    ref1: tuple[int, ...]
    fixed0: tuple[tuple[float, float, float] | None, ...]
    output_joint: int
    output_sign: float
    transmission: tuple[int, ...]
    at_file: FloatArray


def _not_parallel(u: FloatArray, v: FloatArray) -> bool:
    return bool(np.linalg.norm(np.cross(u, v)) > PARALLEL_TOL)


@lru_cache(maxsize=256)
def angle_plan(mech: Mechanism) -> AnglePlan:
    """The :class:`AnglePlan` of a mechanism (cached; a Mechanism is hashable).

    Returns
    -------
    AnglePlan
    """
    axes = mech.axes
    joints = mech.joints
    carried: dict[str, list[int]] = {name: [] for name in mech.links}
    for j, joint in enumerate(joints):
        for link in joint.links:
            carried[link].append(j)

    def others(link: str, j: int) -> list[int]:
        return [i for i in carried[link] if i != j and _not_parallel(axes[i], axes[j])]

    ref0, ref1, fixed0 = [], [], []
    for j, joint in enumerate(joints):
        o0, o1 = others(joint.links[0], j), others(joint.links[1], j)
        ref0.append(o0[0] if o0 else -1)
        ref1.append(o1[0] if o1 else -1)
        fixed: tuple[float, float, float] | None = None
        if not o0 and joint.links[0] == mech.frame:
            for e in np.eye(3):
                if _not_parallel(e, axes[j]):
                    fixed = (float(e[0]), float(e[1]), float(e[2]))
                    break
        fixed0.append(fixed)
    out_j, sign = -1, 1.0
    if mech.output.point is None:
        o, k = mech.output.link, mech.output.reference
        for j, joint in enumerate(joints):
            if set(joint.links) == {o, k}:
                out_j, sign = j, (1.0 if joint.links == (k, o) else -1.0)
                break
    inputs = set(mech.inputs)
    trans = []
    for j, joint in enumerate(joints):
        if joint.type != "revolute" or joint.name in inputs or mech.frame in joint.links:
            continue
        if all(len([i for i in carried[link] if i != j]) == 1 for link in joint.links) and ref0[j] >= 0 and ref1[j] >= 0:
            trans.append(j)
    plan = AnglePlan(tuple(ref0), tuple(ref1), tuple(fixed0), out_j, sign, tuple(trans), np.zeros(len(joints)))
    at_file = _absolute(plan, axes)
    return AnglePlan(plan.ref0, plan.ref1, plan.fixed0, out_j, sign, plan.transmission, at_file)


def _absolute(plan: AnglePlan, axes: FloatArray) -> FloatArray:
    """Absolute angles (..., J) of poses (..., J, 3)."""
    axes = np.asarray(axes, dtype=float)
    n_j = axes.shape[-2]
    out = np.full(axes.shape[:-1], np.nan)
    for j in range(n_j):
        u = axes[..., j, :]
        if plan.ref0[j] >= 0:
            r0 = axes[..., plan.ref0[j], :]
        elif plan.fixed0[j] is not None:
            r0 = np.broadcast_to(np.asarray(plan.fixed0[j]), u.shape)
        else:
            continue
        if plan.ref1[j] < 0:
            continue
        r1 = axes[..., plan.ref1[j], :]
        # angle from r0 to r1 about u: atan2(u . (r0 x r1), r0 . r1 - (u . r0)(u . r1))
        s = np.einsum("...i,...i->...", u, np.cross(r0, r1))
        c = np.einsum("...i,...i->...", r0, r1) - np.einsum("...i,...i->...", u, r0) * np.einsum("...i,...i->...", u, r1)
        out[..., j] = np.arctan2(s, c)
    return out


@dataclass(frozen=True)
class PoseAngles:
    """The angles of poses (radians), arrays of the poses' batch shape.

    Attributes
    ----------
    joints : tuple of str
    absolute, offset : ndarray, shape (..., J)
        Absolute angle and offset from the file's pose of every joint (NaN: undefined or
        not assembled).
    output_angle : ndarray, shape (...) or None
        ψ; None where the mechanism has no joint between output and reference.
    transmission : dict of str to ndarray, shape (...)
        Per joint with a transmission angle.
    """

    joints: tuple[str, ...]
    absolute: FloatArray
    offset: FloatArray
    output_angle: FloatArray | None
    transmission: dict[str, FloatArray]

    def as_dict(self) -> dict[str, Any]:
        """The fields ``angles``, ``output_angle`` and ``transmission`` of ``analyze --json``
        for one pose (degrees; null where undefined)."""
        def deg(x: Any) -> float | None:
            x = float(x)
            return float(np.degrees(x)) if np.isfinite(x) else None

        return {
            "angles": {name: {"absolute": deg(self.absolute[j]), "offset": deg(self.offset[j])}
                       for j, name in enumerate(self.joints)},
            "output_angle": None if self.output_angle is None else deg(self.output_angle),
            "transmission": {name: deg(v) for name, v in self.transmission.items()},
        }


def pose_angles(mech: Mechanism, axes: FloatArray | None = None) -> PoseAngles:
    """Joint angles, ψ and transmission angles of poses of `mech`.

    Parameters
    ----------
    mech : Mechanism
        Its own axes are the file's pose, the origin of the offsets.
    axes : array_like, shape (..., J, 3), optional
        The poses; the file's pose by default. NaN poses give NaN angles.

    Returns
    -------
    PoseAngles

    Examples
    --------
    >>> import math
    >>> from spherikin.spec import load_mechanism
    >>> mech = load_mechanism("four-bar")
    >>> a = pose_angles(mech)
    >>> round(math.degrees(a.absolute[0]), 6), float(a.offset[0])
    (30.0, 0.0)
    """
    plan = angle_plan(mech)
    axes = mech.axes if axes is None else np.asarray(axes, dtype=float)
    absolute = _absolute(plan, axes)
    offset = wrap(absolute - plan.at_file)
    psi = None
    if plan.output_joint >= 0:
        psi = plan.output_sign * absolute[..., plan.output_joint]
        psi = wrap(psi) if np.ndim(psi) else np.asarray(wrap(psi))
    trans = {mech.joints[j].name: np.abs(absolute[..., j]) for j in plan.transmission}
    return PoseAngles(tuple(j.name for j in mech.joints), np.asarray(absolute), np.asarray(offset), psi, trans)


def absolute_inputs(mech: Mechanism, values: Mapping[str, float]) -> dict[str, float]:
    """Offsets (radians, in (-pi, pi]) that put input joints at absolute angles.

    Parameters
    ----------
    mech : Mechanism
    values : mapping of str to float
        Input joint -> absolute angle, radians.

    Returns
    -------
    dict of str to float
        Input joint -> offset from the file's pose.

    Raises
    ------
    InputError
        For a joint that is not an input, or whose absolute angle is undefined.
    """
    plan = angle_plan(mech)
    out = {}
    for name, value in values.items():
        if name not in mech.inputs:
            raise InputError(f"{name!r} is not an input; inputs are {', '.join(mech.inputs)}", "inputs", key=name)
        a0 = plan.at_file[mech.joint_index[name]]
        if not np.isfinite(a0):
            raise InputError(f"joint {name!r} has no absolute angle (a link of it carries no other joint)", "inputs",
                             key=name)
        out[name] = float(wrap(float(value) - a0))
    return out


def absolute_at_file(mech: Mechanism, joint: str) -> float:
    """The absolute angle of `joint` at the file's pose (radians; NaN where undefined)."""
    return float(angle_plan(mech).at_file[mech.joint_index[joint]])


# ---------------------------------------------------------------------- points carried by links
def link_pair(mech: Mechanism, link: str) -> tuple[int, int] | None:
    """The two joints whose axes fix a link's rotation in :func:`link_rotations`: the
    first pair, in the file's joint order, with non-parallel axes.

    Returns
    -------
    (int, int) or None
        Joint indices; None for the frame (it does not turn).

    Raises
    ------
    InputError
        For an unknown link, or one that carries no two joints with non-parallel axes.
    """
    if link not in mech.link_index:
        raise InputError(f"no link {link!r}; links are {', '.join(mech.links)}", "trace_point", key=link)
    if link == mech.frame:
        return None
    carried = [j for j, joint in enumerate(mech.joints) if link in joint.links]
    pair = next(((a, b) for i, a in enumerate(carried) for b in carried[i + 1:]
                 if _not_parallel(mech.axes[a], mech.axes[b])), None)
    if pair is None:
        raise InputError(f"link {link!r} carries no two joints with non-parallel axes; its rotation is not "
                         "fixed by the joint axes", "trace_point", key=link)
    return pair


def unit_point(point: FloatArray, link: str) -> FloatArray:
    """A point of :func:`point_paths` scaled to the unit sphere.

    Raises
    ------
    InputError
        For a zero or non-finite point (argument ``trace_point``, key `link`).
    """
    p = np.asarray(point, dtype=float)
    n = float(np.linalg.norm(p)) if p.shape == (3,) and np.all(np.isfinite(p)) else 0.0
    if n < 1e-12:
        raise InputError(f"expected a finite, non-zero 3-vector, got {list(np.ravel(p))}", "trace_point", key=link)
    return p / n


def link_rotations(mech: Mechanism, axes: FloatArray, link: str) -> FloatArray:
    """The rotation of a link from the file's pose to poses: R with R u0 = u for each of
    the link's joint axes (u0 at the file's pose, u at the pose).

    Parameters
    ----------
    mech : Mechanism
    axes : array_like, shape (..., J, 3)
    link : str

    Returns
    -------
    ndarray, shape (..., 3, 3)
        NaN for poses with NaN axes.

    Raises
    ------
    InputError
        Where the link carries no two joints with non-parallel axes (its turn is then not
        fixed by the pose).
    """
    pair = link_pair(mech, link)
    axes = np.asarray(axes, dtype=float)
    if pair is None:
        return np.broadcast_to(np.eye(3), (*axes.shape[:-2], 3, 3)).copy()
    a, b = pair

    def frame_of(u: FloatArray, v: FloatArray) -> FloatArray:
        e3 = np.cross(u, v)
        e3 = e3 / np.linalg.norm(e3, axis=-1, keepdims=True)
        e2 = np.cross(e3, u)
        return np.stack([u, e2, e3], axis=-1)  # columns

    f0 = frame_of(mech.axes[a], mech.axes[b])
    f = frame_of(axes[..., a, :], axes[..., b, :])
    return np.einsum("...ij,kj->...ik", f, f0)


def point_paths(mech: Mechanism, axes: FloatArray, link: str, point: FloatArray) -> FloatArray:
    """Where a point fixed to a link is at poses: the spherical coupler curve.

    Parameters
    ----------
    mech : Mechanism
    axes : array_like, shape (..., J, 3)
    link : str
    point : array_like, shape (3,)
        The point at the file's pose, frame coordinates (any non-zero length; scaled to
        the unit sphere).

    Returns
    -------
    ndarray, shape (..., 3)
        Unit vectors; NaN where a pose is not assembled.

    Raises
    ------
    InputError
        For an unknown link, a zero or non-finite point, or a link whose rotation is not
        fixed by its joints.
    """
    unit = unit_point(point, link)
    rot = link_rotations(mech, axes, link)
    return np.einsum("...ij,j->...i", rot, unit)


__all__ = ["AnglePlan", "PoseAngles", "absolute_at_file", "absolute_inputs", "angle_plan", "link_pair",
           "link_rotations", "point_paths", "pose_angles", "unit_point", "wrap"]
