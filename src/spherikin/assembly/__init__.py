"""Assembly from dimensions: the pose of a mechanism from its links' arcs and its inputs' angles.

A mechanism file may give a ``dimensions`` block instead of the joints' axes (the
repository's ``docs/file-format.md``, "Dimensions instead of axes"): for each link the
arcs (degrees) between the joints it carries, for each input its absolute joint angle,
and optionally branches, sides and a placement. :func:`assemble` turns them into axes:

1. **Shapes** (:mod:`.shapes`). Each link's joints are laid out in a frame of the link's
   own from its arcs, triangle by triangle; where that leaves a mirror image, the link's
   *side* picks it: the sign of det[J1, J2, Jm], J1 and J2 the link's first two joints
   in the file's joint order.
2. **The frame** is placed: by ``placement`` where given, else with its first two joints
   at (cos g/2, -sin g/2, 0) and (cos g/2, sin g/2, 0), g their arc, about (1, 0, 0).
3. **Constructive steps** (:mod:`.steps`), the first that applies, again and again: a link
   with two placed, non-parallel joints is placed (a rotation of its shape); a joint
   coaxial with a placed joint of one of its links is placed; an input with one of its
   links placed places the other by its absolute angle (:func:`spherikin.geometry.swing`);
   a joint whose two links each have a placed joint (a dyad) is placed by circle
   intersection (:func:`spherikin.geometry.circle_intersection`) on the side its *branch*
   gives.
4. **Numerically** (:mod:`.numeric`), where links are left but no constructive step (the
   platform of a parallel mechanism): seeds are built by the same steps with the joint
   angles they lack guessed, and :func:`scipy.optimize.least_squares` closes every joint
   and input from the best seeds.

The **absolute angle** of a joint j with links (L0, L1) and axis u is the angle, right-handed
about u, from the arc j-r0 to the arc j-r1, r0 the first other joint of L0 in the file's
joint order that is not parallel to u (the frame, without one: the first of its x, y, z
axes not parallel to u), r1 likewise on L1. A joint's **branch** is the sign of its
absolute angle: +1 in (0, 180) degrees, -1 in (-180, 0). A dyad's joint is placed with its
branch (+1 where not given); a numerical solution is kept that has every branch given and,
among several, the most other joints of branch +1. Nothing depends on names, only on the
order of the links and joints.

Examples
--------
>>> a = assemble("ground", ["ground", "crank", "coupler", "rocker"],
...              [("A", "revolute", ("ground", "crank")), ("B", "revolute", ("crank", "coupler")),
...               ("C", "revolute", ("coupler", "rocker")), ("D", "revolute", ("rocker", "ground"))],
...              ["A"], {"arcs": {"ground": {"A-D": 60}, "crank": {"A-B": 20}, "coupler": {"B-C": 55},
...                               "rocker": {"C-D": 45}}, "angles": {"A": 30}})
>>> round(float(np.degrees(np.arccos(a.axes[0] @ a.axes[1]))), 9)
20.0
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import SpecError
from .numeric import solve
from .steps import Pose, Problem, construct, place_frame

FloatArray = NDArray[np.float64]

__all__ = ["Assembly", "assemble"]


@dataclass(frozen=True)
class Assembly:
    """Axes assembled from dimensions.

    Attributes
    ----------
    axes : ndarray, shape (J, 3)
        Unit joint axes in frame coordinates, in the joints' order.
    at : tuple of (ndarray or None)
        Per joint: for a slider, the block's first other joint (``links[1]``'s) brought
        onto the guide circle (the block's pin), else None.
    numeric : tuple of str
        The links placed by the numerical solution (empty where every step was constructive).
    """

    axes: FloatArray
    at: tuple[FloatArray | None, ...]
    numeric: tuple[str, ...]


def assemble(frame: str, links: Sequence[str], joints: Sequence[tuple[str, str, tuple[str, str]]],
             inputs: Sequence[str], dimensions: Mapping[str, Any]) -> Assembly:
    """The pose of a mechanism from its dimensions.

    Parameters
    ----------
    frame : str
    links : sequence of str
    joints : sequence of (name, type, (links[0], links[1]))
        In the file's order (it fixes the absolute angles and the sides).
    inputs : sequence of str
        The input joints.
    dimensions : mapping
        The file's ``dimensions`` block: ``arcs`` {link: {"J1-J2": degrees}}, ``angles``
        {input: degrees}, and optionally ``branches`` {joint: +1 | -1}, ``sides``
        {link: +1 | -1 | [signs]}, ``placement`` {frame joint: [x, y, z]} (one or two).
        Degrees, as in the file.

    Returns
    -------
    Assembly

    Raises
    ------
    SpecError
        With a path under ``dimensions`` naming the link, joints or arcs at fault.
    """
    prob = Problem(frame, links, joints, inputs, dimensions)
    pose = Pose(prob)
    place_frame(prob, pose)
    construct(prob, pose, exact=True)
    left = tuple(link for link in prob.links if not pose.placed(link))
    if left:
        pose = solve(prob, pose)
    _check_branches(prob, pose)
    axes = np.array([pose.pos[j] for j in range(len(prob.names))], dtype=float)
    at = tuple(_pin(prob, axes, j) if prob.types[j] == "slider" else None for j in range(len(prob.names)))
    return Assembly(axes, at, left)


def _check_branches(prob: Problem, pose: Pose) -> None:
    for j, want in prob.branches.items():
        got = pose.sign(j)
        if got not in (0, want):
            name = prob.names[j]
            raise SpecError(
                f"joint {name!r} is placed by {pose.how[j]}, where its absolute angle is "
                f"{math.degrees(pose.angle(j)):.6g} degrees (branch {got:+d}), not on branch {want:+d}; its branch is "
                "not a choice there: remove it, or change the dimensions", f"dimensions.branches.{name}")


def _pin(prob: Problem, axes: FloatArray, j: int) -> FloatArray | None:
    """A slider's block pin: the block's first other joint, brought onto the guide circle."""
    u = axes[j]
    block = prob.jlinks[j][1]
    for i in prob.carried[block]:
        if i == j:
            continue
        p = axes[i] - np.dot(axes[i], u) * u
        if np.linalg.norm(p) > 1e-9:
            return np.asarray(p / np.linalg.norm(p), dtype=float)
    return None
