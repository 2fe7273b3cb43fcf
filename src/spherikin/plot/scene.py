"""What a figure shows, independent of the drawing library: links, joints, guides, poles.

A :class:`Scene` is built from a mechanism at a pose and the analysis of that pose; the
sphere view, the reference-plane view and the interactive report all draw one. Nothing
here imports matplotlib or plotly.

Drawing conventions (the paper's figures):

* a link is drawn as the great-circle arcs between the points of its joints, in the
  order of the file (a link with three or more joints as a closed spherical polygon);
* a revolute joint is drawn at its axis point (the axis as written);
* a slider is drawn as its guide circle (around the guide's axis, through the block's
  point ``at``) and the block's point on it; the links it joins meet at that point;
* poles are labelled with the paper's numbers, the indices of the links in the file:
  ``P10`` is the pole of link 1 relative to link 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations

import numpy as np
from numpy.typing import NDArray

from .. import geometry
from ..analysis import PoseAnalysis, analyze_pose
from ..kinematics.poles import Pole
from ..kinematics.singularity import Singularity
from ..model import Mechanism

FloatArray = NDArray[np.float64]

#: Sine below which two great circles count as the same (Kennedy circles are deduplicated).
SAME_CIRCLE_TOL = 1e-6


@dataclass(frozen=True)
class JointMark:
    """A joint as drawn: its name, type, the two link numbers and its point on the sphere.

    Attributes
    ----------
    point : ndarray, shape (3,)
        The axis as written (revolute) or the block's point on the guide (slider).
    axis : ndarray, shape (3,)
        The joint axis as written.
    """

    name: str
    type: str
    links: tuple[int, int]
    point: FloatArray
    axis: FloatArray


@dataclass(frozen=True)
class LinkPath:
    """A link as drawn: the points it joins, in order.

    Attributes
    ----------
    name : str
    number : int
        Index of the link in the file (the paper's link number).
    vertices : ndarray, shape (k, 3)
        Unit points joined by great-circle arcs; ``closed`` joins the last to the first.
    closed : bool
    frame : bool
        The fixed link (drawn dashed).
    """

    name: str
    number: int
    vertices: FloatArray
    closed: bool
    frame: bool


@dataclass(frozen=True)
class Guide:
    """A slider's guide: the circle of angular radius `radius` about `axis`.

    Attributes
    ----------
    joint : str
    axis : ndarray, shape (3,)
    at : ndarray, shape (3,)
        The block's point on the guide.
    radius : float
        Angular radius in radians (pi/2 for a great-circle guide).
    links : (int, int)
        Numbers of the guide's link and the block's link.
    """

    joint: str
    axis: FloatArray
    at: FloatArray
    radius: float
    links: tuple[int, int] = (0, 0)


@dataclass(frozen=True)
class PoleMark:
    """An instant pole as drawn.

    Attributes
    ----------
    label : str
        ``P`` and the two link numbers, the later link first (``P31``).
    links : (str, str)
        The link names, the later link first.
    numbers : (int, int)
    point : ndarray, shape (3,), or None
        On the positive shell; None where the pose does not determine the pole.
    primary : bool
    determined : bool
    """

    label: str
    links: tuple[str, str]
    numbers: tuple[int, int]
    point: FloatArray | None
    primary: bool
    determined: bool


@dataclass(frozen=True)
class KennedyCircle:
    """A great circle through the poles of three links (spherical Aronhold-Kennedy).

    Attributes
    ----------
    normal : ndarray, shape (3,)
    triples : tuple of (int, int, int)
        Link-number triples whose poles lie on this circle.
    """

    normal: FloatArray
    triples: tuple[tuple[int, int, int], ...]


@dataclass(frozen=True)
class Scene:
    """Everything a figure of one pose shows.

    Attributes
    ----------
    title : str
    link_names : tuple of str
        Link names by number.
    links : tuple of LinkPath
    joints : tuple of JointMark
    guides : tuple of Guide
    poles : tuple of PoleMark
    kennedy : tuple of KennedyCircle
    singularity : Singularity or None
        As the analysis reports it (type, conditions, measures, paper_type, note); None
        where the pose was not analysed.
    ratio : float or None
    inputs : dict of str to float
        Input turns from the file's pose, degrees.
    view : ndarray, shape (3,)
        Unit direction from the centre towards the viewer.
    """

    title: str
    link_names: tuple[str, ...]
    links: tuple[LinkPath, ...]
    joints: tuple[JointMark, ...]
    guides: tuple[Guide, ...]
    poles: tuple[PoleMark, ...]
    kennedy: tuple[KennedyCircle, ...]
    singularity: Singularity | None
    ratio: float | None
    inputs: dict[str, float] = field(default_factory=dict)
    view: FloatArray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))

    @property
    def type(self) -> str:
        """Singularity type: "none", "I", "II", "III", or "n/a" where not analysed."""
        return "n/a" if self.singularity is None else self.singularity.type

    @property
    def conditions(self) -> list[str]:
        """The paper's conditions that hold (empty where not analysed)."""
        return [] if self.singularity is None else list(self.singularity.conditions)

    @property
    def measures(self) -> dict[str, float]:
        """The condition measures (empty where not analysed)."""
        return {} if self.singularity is None else dict(self.singularity.measures)

    def legend_lines(self) -> list[str]:
        """``0 ground``, ``1 crank``...: the paper's link numbers and the file's names."""
        return [f"{k} {name}" for k, name in enumerate(self.link_names)]

    def badge_text(self) -> str:
        """The line under the badge: the type and the paper's conditions in the words of
        ``spherikin analyze`` (:func:`~spherikin.kinematics.singularity.type_summary`: where
        they differ it says which one the type is), the conditions that hold, the ratio."""
        if self.singularity is None:
            return ""
        parts = [self.singularity.summary()]
        conds = self.conditions
        if conds:
            parts.append("conditions " + ", ".join(str(c) for c in conds))
        if self.ratio is not None:
            parts.append(f"ratio {self.ratio:.4g}")
        return " · ".join(parts)

    def status_text(self) -> str:
        """One line: singularity type, conditions and ratio."""
        kind = self.type
        text = "singularity: " + ("none" if kind == "none" else ("not analysed" if kind == "n/a" else f"type {kind}"))
        conds = self.conditions
        if conds:
            text += " (" + ", ".join(str(c) for c in conds) + ")"
        if self.ratio is not None:
            text += f"   ratio {self.ratio:.4g}"
        return text


# ---------------------------------------------------------------------- geometry kernels
def arc_points(p: FloatArray, q: FloatArray, n: int = 48) -> FloatArray:
    """Points of the minor great-circle arc from p to q (slerp).

    Parameters
    ----------
    p, q : ndarray, shape (3,)
        Unit vectors.
    n : int
        Number of points.

    Returns
    -------
    ndarray, shape (n, 3)
        Unit points; a straight interpolation, normalised, where p and q are antipodal
        (the arc is not determined there).
    """
    omega = float(geometry.arc_length(p, q))
    t = np.linspace(0.0, 1.0, n)[:, None]
    if omega < 1e-12:
        return np.repeat(p[None, :], n, axis=0)
    if np.pi - omega < 1e-9:
        # antipodal: go through any perpendicular
        perp = np.cross(p, [1.0, 0.0, 0.0])
        if np.linalg.norm(perp) < 0.1:
            perp = np.cross(p, [0.0, 1.0, 0.0])
        perp /= np.linalg.norm(perp)
        ang = t * np.pi
        return np.cos(ang) * p + np.sin(ang) * perp
    s = np.sin(omega)
    return (np.sin((1.0 - t) * omega) * p + np.sin(t * omega) * q) / s


def circle_points(axis: FloatArray, radius: float, n: int = 181, start: FloatArray | None = None,
                  span: float = 2 * np.pi) -> FloatArray:
    """Points of the circle of angular radius `radius` about unit `axis`.

    Parameters
    ----------
    axis : ndarray, shape (3,)
    radius : float
        Radians (pi/2: the great circle whose pole is `axis`).
    n : int
    start : ndarray, shape (3,), optional
        A point whose direction about the axis is the middle of the drawn span.
    span : float
        Angle about the axis covered, radians, centred on `start`.

    Returns
    -------
    ndarray, shape (n, 3)
    """
    axis = axis / np.linalg.norm(axis)
    ref = np.array([1.0, 0.0, 0.0]) if start is None else np.asarray(start, dtype=float)
    u = ref - np.dot(ref, axis) * axis
    if np.linalg.norm(u) < 1e-9:
        u = np.cross(axis, [1.0, 0.0, 0.0])
        if np.linalg.norm(u) < 1e-9:
            u = np.cross(axis, [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    w = np.cross(axis, u)
    phi = np.linspace(-span / 2, span / 2, n)[:, None]
    return np.cos(radius) * axis + np.sin(radius) * (np.cos(phi) * u + np.sin(phi) * w)


def link_rotations(before: FloatArray, after: FloatArray, members: list[list[int]]) -> FloatArray:
    """Rotation of each link between two poses, from the joint axes it carries (Kabsch).

    Parameters
    ----------
    before, after : ndarray, shape (J, 3)
        Joint axes at the two poses.
    members : list of list of int
        For each link, the indices of its joints.

    Returns
    -------
    ndarray, shape (L, 3, 3)
        ``after[j] ~= R[l] @ before[j]`` for the joints j of link l; the rotation of least
        angle where the axes of a link are parallel (the fit leaves a free spin).
    """
    out = np.empty((len(members), 3, 3))
    for k, idx in enumerate(members):
        out[k] = geometry.fit_rotation(before[idx], after[idx])
    return out


def _sign_towards(p: FloatArray, view: FloatArray) -> FloatArray:
    """p or -p, whichever faces `view` (a pole is an axis: either end may be drawn)."""
    return p if float(np.dot(p, view)) >= 0.0 else -p


def pole_label(numbers: tuple[int, int]) -> str:
    """``P31`` for links 3 and 1; ``P12,3`` where a number has two digits."""
    a, b = numbers
    return f"P{a}{b}" if a < 10 and b < 10 else f"P{a},{b}"


# ---------------------------------------------------------------------- building a scene
def build_scene(
    mech: Mechanism,
    axes: FloatArray | None = None,
    analysis: PoseAnalysis | None = None,
    inputs: dict[str, float] | None = None,
    view: FloatArray | None = None,
    *,
    analysed: bool = True,
    submechanism: str | None = None,
) -> Scene:
    """The scene of a mechanism at a pose.

    Parameters
    ----------
    mech : Mechanism
        The mechanism as loaded (its own pose places the sliders' ``at`` points).
    axes : array_like, shape (J, 3), optional
        The pose to draw; the file's pose by default.
    analysis : PoseAnalysis, optional
        ``analyze_pose(mech, axes)``; computed when omitted (unless `analysed` is False).
    inputs : dict of str to float, optional
        Input turns from the file's pose in degrees (shown in titles).
    view : array_like, shape (3,), optional
        Direction towards the viewer; by default the mean of the joints' points.
    analysed : bool
        False: draw the mechanism only (no poles, no singularity).
    submechanism : str, optional
        An input of an n-dof mechanism: show the poles, ratio and singularity of its
        single-dof sub-mechanism (the other inputs locked).

    Returns
    -------
    Scene
    """
    base_axes = mech.axes
    axes = base_axes if axes is None else np.asarray(axes, dtype=float)
    if analysis is None and analysed:
        analysis = analyze_pose(mech, axes)
    pole_list: tuple[Pole, ...] = ()
    singularity: Singularity | None = None
    ratio: float | None = None
    if analysis is not None:
        pole_list, singularity, ratio = analysis.poles.poles, analysis.singularity, analysis.ratio
        if submechanism is not None:
            sub = next(s for s in analysis.submechanisms or () if s.sub.input == submechanism)
            pole_list, singularity, ratio = sub.poles.poles, sub.sub.result.singularity, sub.sub.result.ratio
    index = mech.link_index
    members: list[list[int]] = [[] for _ in mech.links]
    for k, j in enumerate(mech.joints):
        for name in j.links:
            members[index[name]].append(k)
    rotations = link_rotations(base_axes, axes, members)

    joints: list[JointMark] = []
    guides: list[Guide] = []
    for k, j in enumerate(mech.joints):
        axis = axes[k] / np.linalg.norm(axes[k])
        numbers = (index[j.links[0]], index[j.links[1]])
        if j.type == "slider":
            block = numbers[1]
            if j.at is not None:
                at = rotations[block] @ np.asarray(j.at, dtype=float)
            else:
                others = [axes[m] for m in members[block] if m != k]
                ref = np.mean(others, axis=0) if others else np.cross(axis, [0.3, 0.5, 0.8])
                at = ref - np.dot(ref, axis) * axis
                if np.linalg.norm(at) < 1e-9:
                    at = np.cross(axis, [0.3, 0.5, 0.8])
            at = at / np.linalg.norm(at)
            guides.append(Guide(j.name, axis, at, float(geometry.arc_length(axis, at)), numbers))
            point = at
        else:
            point = axis
        joints.append(JointMark(j.name, j.type, numbers, point, axis))

    links: list[LinkPath] = []
    frame = index[mech.frame]
    for number, name in enumerate(mech.links):
        idx = members[number]
        if number == frame:
            # the frame is drawn through its pivots; its guides are drawn as guides
            idx = [m for m in idx if mech.joints[m].type != "slider"]
        verts = np.array([joints[m].point for m in idx]) if idx else np.zeros((0, 3))
        links.append(LinkPath(name, number, verts, len(idx) >= 3, number == frame))

    poles: list[PoleMark] = []
    for p in pole_list:
        a, b = p.links
        numbers = (index[a], index[b])
        point = None if p.point is None else np.asarray(p.point, dtype=float)
        poles.append(PoleMark(pole_label(numbers), (a, b), numbers, point, p.primary, p.determined and point is not None))

    if view is None:
        pts = np.array([jm.point for jm in joints])
        mean = pts.mean(axis=0)
        if np.linalg.norm(mean) < 0.2:
            mean = geometry.to_positive_shell(pts).mean(axis=0)
        if np.linalg.norm(mean) < 0.2:
            mean = np.array([1.0, 0.6, 0.4])
        view = mean
    view = np.asarray(view, dtype=float)
    view = view / np.linalg.norm(view)

    return Scene(
        title=mech.name or "mechanism",
        link_names=mech.links,
        links=tuple(links),
        joints=tuple(joints),
        guides=tuple(guides),
        poles=tuple(poles),
        kennedy=kennedy_circles(poles),
        singularity=singularity,
        ratio=None if ratio is None or not np.isfinite(ratio) else float(ratio),
        inputs=dict(inputs or {}),
        view=view,
    )


def kennedy_circles(poles: list[PoleMark] | tuple[PoleMark, ...]) -> tuple[KennedyCircle, ...]:
    """The distinct great circles through the poles of every triple of links.

    A triple whose three poles are determined and not all coincident gives one circle
    (the normal of its two most separated poles); circles closer than
    :data:`SAME_CIRCLE_TOL` are merged.

    Returns
    -------
    tuple of KennedyCircle
    """
    by_pair = {frozenset(p.numbers): p for p in poles if p.determined and p.point is not None}
    numbers = sorted({n for p in poles for n in p.numbers})
    found: list[tuple[FloatArray, list[tuple[int, int, int]]]] = []
    for tri in combinations(numbers, 3):
        pts = [by_pair.get(frozenset(pair)) for pair in combinations(tri, 2)]
        if any(p is None for p in pts):
            continue
        vecs: list[FloatArray] = [p.point for p in pts if p is not None and p.point is not None]
        best, best_norm = None, 1e-6
        for u, v in combinations(vecs, 2):
            c = np.cross(u, v)
            nc = float(np.linalg.norm(c))
            if nc > best_norm:
                best, best_norm = c / nc, nc
        if best is None:
            continue
        for normal, triples in found:
            if np.linalg.norm(np.cross(normal, best)) < SAME_CIRCLE_TOL:
                triples.append(tri)
                break
        else:
            found.append((best, [tri]))
    return tuple(KennedyCircle(n, tuple(t)) for n, t in found)


def visible_end(p: FloatArray, view: FloatArray) -> FloatArray:
    """The end of the axis through p that faces the viewer.

    Returns
    -------
    ndarray, shape (3,)
    """
    return _sign_towards(np.asarray(p, dtype=float), view)


def joint_labels(joints: tuple[JointMark, ...] | list[JointMark], within: float = np.radians(1.5)) -> list[tuple[FloatArray, str]]:
    """One label per place: names of joints drawn within `within` radians of each other join.

    Returns
    -------
    list of (ndarray (3,), str)
        The point of the first joint of each group and the names, comma-separated.
    """
    groups: list[tuple[FloatArray, list[str]]] = []
    for jm in joints:
        for point, names in groups:
            if float(geometry.arc_length(point, jm.point)) < within:
                names.append(jm.name)
                break
        else:
            groups.append((jm.point, [jm.name]))
    return [(p, ", ".join(n)) for p, n in groups]


def pole_labels(poles: tuple[PoleMark, ...] | list[PoleMark], within: float = np.radians(0.5)) -> list[tuple[FloatArray, str]]:
    """One label per place: coincident poles (the paper's singularity conditions) read ``P10 = P31``.

    Poles are axes: two poles within `within` radians of each other or of each other's
    antipode share a label.

    Returns
    -------
    list of (ndarray (3,), str)
        The point (positive shell) of the first pole of each group and the joined labels.
    """
    groups: list[tuple[FloatArray, list[str]]] = []
    for pm in poles:
        if pm.point is None or not pm.determined:
            continue
        for point, names in groups:
            if float(geometry.axis_angle(point, pm.point)) < within:
                names.append(pm.label)
                break
        else:
            groups.append((pm.point, [pm.label]))
    return [(p, " = ".join(n)) for p, n in groups]
