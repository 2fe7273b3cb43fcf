"""The legs of a mechanism: the chains from the frame to the output, and each one's poses.

Removing the frame and the output link (a point output: the frame and the point's joint)
from the graph of links leaves connected groups of links, the **legs**. The output fixes
the axes of the joints between a leg and the output link (R u0), or the point's axis p;
the frame fixes those of the joints on the frame. What is left of a leg is solved alone:

* a **dyad**: two links, l1 on the frame by its base joint a, l2 carrying the tip joint t
  (on the output link, or the point), joined by the middle joint m, and no other joint.
  m lies at the arc (a, m) of the file's pose from a and at the arc (m, t) from t: the
  intersection of two circles (:func:`spherikin.geometry.circle_intersection`), none,
  one or two points; the leg's **branch** is the sign of det[a, t, m] (+1 or -1);
* a **rigid** leg: one link joining the base joint a and the tip t; it closes where the
  arc (a, t) keeps its file value;
* otherwise the leg is solved **numerically** (:mod:`spherikin.workspace.numeric`): its
  tree joint angles (a spanning tree from the frame and the output link) by
  Levenberg-Marquardt from many starts, its solutions numbered 1, 2, ... in the order of
  their angles.

The output is the output link's rotation relative to its reference k. Where k is not the
frame, the legs are those of the **kinematic inversion** with k fixed
(:func:`solving_mechanism`: the same links, joints and relative motions, k as the frame):
its poses have k at its file pose, and :func:`to_frame` turns them back into the
mechanism's frame coordinates (the frame at its file pose), where they are analysed.

Nothing here depends on a mechanism's name: the legs are read from its links and joints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..geometry import arc_length, circle_intersection
from ..model import Mechanism

FloatArray = NDArray[np.float64]

#: Discriminants down to -TOUCH count as touching circles (a folded or stretched dyad).
TOUCH = 1e-12


@dataclass(frozen=True)
class Leg:
    """One leg: the links between the frame and the output, and how it is solved.

    Attributes
    ----------
    number : int
        1, 2, ... in the order of the mechanism's links.
    links : tuple of str
    joints : tuple of int
        Every joint with a link in the leg (its base and tip joints included).
    kind : {"dyad", "rigid", "numeric"}
    base, middle, tip : int
        Dyad: joint indices of a, m, t; rigid: a and t (middle -1); numeric: -1.
    cos_base, cos_tip : float
        Dyad: cosines of the arcs (a, m) and (m, t) at the file's pose; rigid: cos_base is
        that of the arc (a, t).
    file_branch : int
        Dyad: the sign of det[a, t, m] at the file's pose (0: on the fold); else 0.
    signs : dict of int to float
        Dyad: per joint a, m, t, +1 where the walk frame -> l1 -> l2 -> output crosses it
        from ``links[0]`` to ``links[1]``, else -1 (the sign of its rate in the output's
        angular velocity).
    inputs : tuple of str
        The mechanism's inputs among the leg's joints.
    """

    number: int
    links: tuple[str, ...]
    joints: tuple[int, ...]
    kind: str
    base: int = -1
    middle: int = -1
    tip: int = -1
    cos_base: float = math.nan
    cos_tip: float = math.nan
    file_branch: int = 0
    signs: dict[int, float] = field(default_factory=dict, compare=False, hash=False)
    inputs: tuple[str, ...] = ()

    def describe(self, mech: Mechanism) -> str:
        """``leg 2 (proximal_2, distal_2; joints A2, B2, C2)``."""
        names = ", ".join(mech.joints[j].name for j in self.joints)
        return f"leg {self.number} ({', '.join(self.links)}; joints {names})"

    @property
    def labels(self) -> tuple[int, ...]:
        """The branch labels a dyad can take, +1 first; () for a numeric leg (found per
        orientation); (0,) for a rigid one."""
        return (1, -1) if self.kind == "dyad" else ((0,) if self.kind == "rigid" else ())


@dataclass(frozen=True)
class LegPlan:
    """The legs of a mechanism and the joints the output fixes.

    Attributes
    ----------
    kind : {"orientation", "point"}
    legs : tuple of Leg
    tips : tuple of int
        Joints whose axes the output fixes: those on the output link (R u0), or the point.
    direct : tuple of int
        Joints between the frame and the output link (the output must keep their axes).
    """

    kind: str
    legs: tuple[Leg, ...]
    tips: tuple[int, ...]
    direct: tuple[int, ...]

    @property
    def closed_form(self) -> bool:
        """Whether every leg is a dyad or rigid (the batched closed forms apply)."""
        return all(leg.kind != "numeric" for leg in self.legs)


def _path_sign(mech: Mechanism, joint: int, near: str) -> float:
    """+1 where `joint` is crossed from links[0] = `near` to links[1]."""
    return 1.0 if mech.joints[joint].links[0] == near else -1.0


def solving_mechanism(mech: Mechanism) -> Mechanism:
    """`mech` with its output's reference k as the frame (itself where k is the frame)."""
    return mech if mech.output.reference == mech.frame else replace(mech, frame=mech.output.reference)


def to_frame(mech: Mechanism, poses: FloatArray) -> FloatArray:
    """Poses (..., J, 3) of :func:`solving_mechanism` in `mech`'s frame coordinates.

    Each pose is turned by the inverse of the rotation that takes the frame's joints from
    their file axes to their axes in the pose (Kabsch, by the SVD), so that the frame's
    joints are at their file axes again. NaN poses stay NaN.
    """
    poses = np.asarray(poses, dtype=float)
    if mech.output.reference == mech.frame:
        return poses
    idx = [j for j, jt in enumerate(mech.joints) if mech.frame in jt.links]
    before = mech.axes[idx]
    after = poses[..., idx, :]
    m = np.einsum("...ka,kb->...ab", np.nan_to_num(after), before)
    u, _s, vt = np.linalg.svd(m)
    d = np.sign(np.linalg.det(u @ vt))
    u = u.copy()
    u[..., :, 2] *= d[..., None]
    rot = u @ vt  # after ~ rot @ before
    out = np.einsum("...ba,...jb->...ja", rot, poses)
    return np.where(np.all(np.isfinite(poses), axis=(-1, -2), keepdims=True), out, np.nan)


def leg_plan(mech: Mechanism) -> LegPlan:
    """The legs of `mech`, those of :func:`solving_mechanism` (cached: a Mechanism is a value).

    Raises
    ------
    InputError
        Some links are not on a chain from the output's reference to the output (the output
        does not fix them).
    """
    return _leg_plan(solving_mechanism(mech))


@lru_cache(maxsize=128)
def _leg_plan(mech: Mechanism) -> LegPlan:
    frame, out = mech.frame, mech.output
    point = None if out.point is None else mech.joint_index[out.point]
    kind = "orientation" if point is None else "point"
    removed = {frame} if point is not None else {frame, out.link}
    rest = [name for name in mech.links if name not in removed]
    parent = {name: name for name in rest}

    def find(x: str) -> str:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for j, jt in enumerate(mech.joints):
        a, b = jt.links
        if j != point and a in parent and b in parent:
            parent[find(a)] = find(b)
    groups: dict[str, list[str]] = {}
    for name in rest:
        groups.setdefault(find(name), []).append(name)
    tips = tuple(j for j, jt in enumerate(mech.joints) if (point is None and out.link in jt.links
                                                           and frame not in jt.links) or j == point)
    direct = tuple(j for j, jt in enumerate(mech.joints) if point is None and set(jt.links) == {frame, out.link})
    legs = []
    for number, links in enumerate(groups.values(), start=1):
        legs.append(_leg(mech, number, tuple(links), point))
    return LegPlan(kind, tuple(legs), tips, direct)


def _leg(mech: Mechanism, number: int, links: tuple[str, ...], point: int | None) -> Leg:
    frame, output = mech.frame, mech.output.link
    members = set(links)
    joints = tuple(j for j, jt in enumerate(mech.joints) if members & set(jt.links))
    on_frame = [j for j in joints if frame in mech.joints[j].links]
    if point is None:
        at_tip = [j for j in joints if output in mech.joints[j].links]
    else:
        at_tip = [j for j in joints if j == point]
    if not on_frame or not at_tip:
        what = f"the reference {frame}" if not on_frame else "the output"
        raise InputError(f"the links {', '.join(links)} are not on a chain from the output's reference to the output (they do "
                         f"not reach {what}): the output does not fix their pose")
    inputs = tuple(n for n in mech.inputs if mech.joint_index[n] in joints)
    axes = mech.axes
    if len(links) == 1 and len(joints) == 2 and len(on_frame) == 1 and len(at_tip) == 1:
        a, t = on_frame[0], at_tip[0]
        return Leg(number, links, joints, "rigid", base=a, tip=t, cos_base=float(axes[a] @ axes[t]), inputs=inputs)
    if len(links) == 2 and len(joints) == 3 and len(on_frame) == 1 and len(at_tip) == 1:
        a, t = on_frame[0], at_tip[0]
        l1 = next(name for name in mech.joints[a].links if name != frame)
        l2 = next(name for name in links if name != l1)
        middles = [j for j in joints if set(mech.joints[j].links) == {l1, l2}]
        if len(middles) == 1 and l2 in mech.joints[t].links and l1 not in mech.joints[t].links:
            m = middles[0]
            side = float(np.linalg.det(np.stack([axes[a], axes[t], axes[m]])))
            signs = {a: _path_sign(mech, a, frame), m: _path_sign(mech, m, l1)}
            signs[t] = _path_sign(mech, t, l2)
            return Leg(number, links, joints, "dyad", base=a, middle=m, tip=t, cos_base=float(axes[a] @ axes[m]),
                       cos_tip=float(axes[m] @ axes[t]), file_branch=int(np.sign(side)), signs=signs, inputs=inputs)
    return Leg(number, links, joints, "numeric", inputs=inputs)


# ---------------------------------------------------------------------- closed forms
def tip_axes(mech: Mechanism, plan: LegPlan, rotation: FloatArray | None, point: FloatArray | None) -> FloatArray:
    """Axes (..., J, 3) with the frame's joints at their file axes and the tips where the
    output puts them (R u0, or p); the other joints NaN."""
    axes0 = mech.axes
    batch = (rotation.shape[:-2] if rotation is not None else point.shape[:-1])  # type: ignore[union-attr]
    out = np.full((*batch, len(mech.joints), 3), np.nan)
    for j, jt in enumerate(mech.joints):
        if mech.frame in jt.links:
            out[..., j, :] = axes0[j]
    for j in plan.tips:
        if rotation is not None:
            out[..., j, :] = rotation @ axes0[j]
        else:
            out[..., j, :] = point
    return out


def dyad_solutions(leg: Leg, axes: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Both middle axes of a dyad leg, batched.

    Parameters
    ----------
    axes : ndarray, shape (..., J, 3)
        With the leg's base and tip set (:func:`tip_axes`).

    Returns
    -------
    plus, minus : ndarray, shape (..., 3)
        m on the side +1 and -1 of a x t (NaN where the leg does not close).
    discriminant : ndarray, shape (...)
        Of the circle intersection: > 0 two points, 0 the fold, < 0 none.
    """
    a, t = axes[..., leg.base, :], axes[..., leg.tip, :]
    plus, disc = circle_intersection(a, t, leg.cos_base, leg.cos_tip, 1.0, atol=TOUCH)
    minus, _ = circle_intersection(a, t, leg.cos_base, leg.cos_tip, -1.0, atol=TOUCH)
    return plus, minus, disc


def rigid_residual(leg: Leg, axes: FloatArray) -> FloatArray:
    """Of a rigid leg: a . t minus its file value (0 where it closes)."""
    return np.asarray(np.sum(axes[..., leg.base, :] * axes[..., leg.tip, :], axis=-1) - leg.cos_base)


def closure_reason(mech: Mechanism, leg: Leg, axes: FloatArray) -> str:
    """Why a dyad or rigid leg does not close at one target (axes (J, 3) from :func:`tip_axes`)."""
    a, t = axes[leg.base], axes[leg.tip]
    span = math.degrees(float(arc_length(a, t)))
    na, nt = mech.joints[leg.base].name, mech.joints[leg.tip].name
    if leg.kind == "rigid":
        keep = math.degrees(math.acos(max(-1.0, min(1.0, leg.cos_base))))
        return f"{nt} would be {span:.6g} degrees from {na}, but the link {leg.links[0]} keeps them {keep:.6g} apart"
    nm = mech.joints[leg.middle].name
    if span < 1e-6 or span > 180.0 - 1e-6:
        where = "meets" if span < 1e-6 else "is antipodal to"
        return (f"{nt} {where} {na}: the circles of {nm} about them coincide or miss, so {nm} is nowhere or "
                f"anywhere on a circle (a self-motion of the leg: a singular output)")
    p = math.degrees(math.acos(max(-1.0, min(1.0, leg.cos_base))))
    d = math.degrees(math.acos(max(-1.0, min(1.0, leg.cos_tip))))
    lo, hi = abs(p - d), min(p + d, 360.0 - p - d)
    return (f"{nt} would be {span:.6g} degrees from {na}, but the arcs {na}-{nm} ({p:.6g}) and {nm}-{nt} "
            f"({d:.6g}) span only {lo:.6g} to {hi:.6g} degrees")
