"""The spherical Grashof class of a spherical four-bar, from its four arcs.

The criterion is the one of the four-bar-rs library (KmolYuan/four-bar-rs,
``SNormFourBar::planar_loop`` and ``FourBarTy::from_loop``), after Chiang, C. H. (1984), "On
the classification of spherical four-bar linkages", Mechanism and Machine Theory 19(3),
and Chiang, "Kinematics of spherical mechanisms" (1988):

1. **Reduce the arcs.** Each arc is taken modulo 2 pi into [0, pi]. Reversing the sense of
   one joint axis (the antipodal axis is the same joint) replaces the two arcs that meet at
   it by their complements pi - a and changes no joint's rotatability, so any even number of
   arcs may be complemented. Of the arcs above pi/2 ("longer"):

   * exactly one: it and the largest of the others are complemented, if the complement of
     that largest other is smaller than the longer arc;
   * exactly three (and the fourth is not exactly pi/2): the two largest are complemented;
   * none, two or four (or three with the fourth exactly pi/2): every one is complemented.

   At most one reduced arc exceeds pi/2.
2. **Compare** the reduced arcs, sorted s <= p <= q <= l. The loop closes in no pose where
   l > s + p + q. It is Grashof where s + l < p + q; then the shortest link s turns fully
   relative to both of its neighbours, and the class is named by where s is: the ground
   (double-crank), the crank (crank-rocker), the coupler (double-rocker, Grashof), the
   rocker (rocker-crank). Where s + l > p + q no joint turns fully (a non-Grashof
   triple-rocker; four-bar-rs names the four by the longest link, RRR1..RRR4).
   Where s + l = p + q (within `tol`) it is a change point: four-bar-rs counts it as
   non-Grashof; here it is its own class, whose shortest link(s) turn fully through the
   folded pose, where the assembly branch is not determined.

A test checks this against full-turn sweeps of the closed-form position analysis.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

from ..errors import InputError
from ..geometry import arc_length
from ..model import Mechanism

#: The links of a four-bar in the order of its arcs (a1 = A-D, a2 = A-B, a3 = B-C, a4 = C-D).
ROLES = ("ground", "crank", "coupler", "rocker")
#: four-bar-rs's code of each Grashof class, by the position of the shortest link.
_GRASHOF = (("double-crank", "GCCC"), ("crank-rocker", "GCRR"), ("double-rocker", "GRCR"),
            ("rocker-crank", "GRRC"))
#: Default tolerance (radians) on s + l = p + q (a change point) and on l = s + p + q.
GRASHOF_TOL = 1e-9


@dataclass(frozen=True)
class GrashofClass:
    """The spherical Grashof class of a four-bar.

    Attributes
    ----------
    kind : str
        "crank-rocker", "double-crank", "double-rocker" (Grashof: the coupler turns fully),
        "rocker-crank", "triple-rocker" (non-Grashof: no link turns fully) or
        "change point" (s + l = p + q).
    code : str
        four-bar-rs's code: GCCC, GCRR, GRCR, GRRC, RRR1..RRR4 (non-Grashof, by the
        position of the longest reduced arc), or "change point".
    grashof : bool
        s + l < p + q.
    full_turn : tuple of str
        The links, other than the ground, that turn fully (360 degrees): a link joined to
        the ground is listed where it turns fully relative to the ground (the crank of a
        crank-rocker, the crank and the rocker of a double-crank, the rocker of a
        rocker-crank); the coupler is listed where it turns fully relative to both of its
        neighbours, the crank and the rocker (a Grashof double-rocker). Empty for a
        triple-rocker.
    revolving : tuple of (str, str)
        The pairs of adjacent links whose relative angle (the angle at their joint) turns
        fully: the two joints at the ends of the shortest link (at a change point, of every
        shortest link).
    reduced : tuple of float
        The reduced arcs (radians), in the order ground, crank, coupler, rocker.
    margin : float
        s + l - p - q of the reduced arcs (radians): negative Grashof, 0 change point.
    """

    kind: str
    code: str
    grashof: bool
    full_turn: tuple[str, ...]
    revolving: tuple[tuple[str, str], ...]
    reduced: tuple[float, float, float, float]
    margin: float

    def as_dict(self) -> dict[str, object]:
        """The ``grashof`` object of ``analyze --json`` (docs/json.md)."""
        return {"class": self.kind, "full_turn": list(self.full_turn)}


def reduce_arcs(arcs: Sequence[float]) -> tuple[float, float, float, float]:
    """The arcs reduced by complementary pairs to at most one above pi/2 (step 1 above).

    Parameters
    ----------
    arcs : sequence of 4 float
        Radians, ground, crank, coupler, rocker.

    Returns
    -------
    tuple of 4 float

    Examples
    --------
    >>> [round(math.degrees(a), 6) for a in reduce_arcs([math.radians(d) for d in (100, 160, 120, 105)])]
    [80.0, 20.0, 60.0, 75.0]
    """
    ls = [float(a) % math.tau for a in arcs]
    ls = [math.tau - a if a > math.pi else a for a in ls]
    longer = [k for k, a in enumerate(ls) if a > math.pi / 2]
    shorter = [k for k, a in enumerate(ls) if a <= math.pi / 2]
    if len(longer) == 1:
        k, j = longer[0], max(shorter, key=lambda i: ls[i])
        if math.pi - ls[j] < ls[k]:
            ls[j], ls[k] = math.pi - ls[j], math.pi - ls[k]
    elif len(longer) == 3 and ls[shorter[0]] != math.pi / 2:
        for k in sorted(longer, key=lambda i: ls[i])[1:]:
            ls[k] = math.pi - ls[k]
    else:
        for k in longer:
            ls[k] = math.pi - ls[k]
    return ls[0], ls[1], ls[2], ls[3]


def grashof_class(arcs: Sequence[float], links: Sequence[str] = ROLES, tol: float = GRASHOF_TOL) -> GrashofClass:
    """The spherical Grashof class of a four-bar from its arcs.

    Parameters
    ----------
    arcs : sequence of 4 float
        Radians: ground a1 (A-D), crank a2 (A-B), coupler a3 (B-C), rocker a4 (C-D), as
        ``spherikin new four-bar`` defines them; each in (0, pi) (other values are taken
        modulo 2 pi, as the same great-circle distance).
    links : sequence of 4 str
        The links' names in that order (for `full_turn` and `revolving`).
    tol : float
        Radians: |s + l - p - q| <= tol is a change point.

    Returns
    -------
    GrashofClass

    Raises
    ------
    InputError
        If there are not four finite arcs, or if they close the loop in no pose
        (l > s + p + q + tol).

    Examples
    --------
    >>> r = grashof_class([math.radians(d) for d in (60, 20, 55, 45)])
    >>> r.kind, r.code, r.full_turn
    ('crank-rocker', 'GCRR', ('crank',))
    """
    values = [float(a) for a in arcs]
    if len(values) != 4 or not all(math.isfinite(a) for a in values):
        raise InputError(f"expected four finite arcs (radians), got {list(arcs)!r}", "arcs")
    names = tuple(links)
    red = reduce_arcs(values)
    s, p, q, lo = sorted(red)
    if lo > s + p + q + tol:
        raise InputError(
            "the arcs close the loop in no pose (the longest reduced arc exceeds the sum of the others)",
            "arcs", value=tuple(round(math.degrees(a), 9) for a in values))
    margin = s + lo - p - q
    shortest: list[int]
    if abs(margin) <= tol:
        kind, code, grashof = "change point", "change point", False
        shortest = [k for k, a in enumerate(red) if a <= s + tol]
    elif margin < 0:
        first = red.index(s)
        (kind, code), grashof = _GRASHOF[first], True
        shortest = [first]
    else:
        kind, code, grashof = "triple-rocker", f"RRR{red.index(lo) + 1}", False
        shortest = []
    joints = sorted({(k - 1) % 4 for k in shortest} | set(shortest))  # joint k joins link k and k + 1
    revolving = tuple((names[k], names[(k + 1) % 4]) for k in joints)
    full = []
    if 0 in joints:
        full.append(1)  # the crank, relative to the ground
    if 1 in joints and 2 in joints:
        full.append(2)  # the coupler, relative to the crank and the rocker
    if 3 in joints:
        full.append(3)  # the rocker, relative to the ground
    return GrashofClass(kind, code, grashof, tuple(names[k] for k in sorted(full)), revolving, red, margin)


@dataclass(frozen=True)
class FourBarRoles:
    """The links and joints of a spherical four-bar, in the order of its arcs.

    Attributes
    ----------
    links : tuple of 4 str
        Ground (the frame), crank (joined to the ground at the input joint), coupler,
        rocker (joined to the ground at the other frame joint).
    joints : tuple of 4 int
        Indices of A (ground-crank, the input), B (crank-coupler), C (coupler-rocker),
        D (rocker-ground).
    """

    links: tuple[str, str, str, str]
    joints: tuple[int, int, int, int]


Structure = tuple[str, tuple[str, ...], tuple[tuple[str, str], ...], tuple[int, ...]]


@lru_cache(maxsize=256)
def _roles(structure: Structure, types: tuple[str, ...]) -> FourBarRoles | None:
    frame, links, joint_links, inputs = structure
    if len(links) != 4 or len(joint_links) != 4 or len(inputs) != 1 or any(t != "revolute" for t in types):
        return None
    if any(a == b for a, b in joint_links) or any(sum(n in jl for jl in joint_links) != 2 for n in links):
        return None  # every link in exactly two joints: one loop of four (or two loops of two)
    a = int(inputs[0])
    if frame not in joint_links[a]:
        return None
    crank = joint_links[a][1] if joint_links[a][0] == frame else joint_links[a][0]

    def joint_of(x: str, not_j: int) -> int:
        return next(j for j, jl in enumerate(joint_links) if x in jl and j != not_j)

    b = joint_of(crank, a)
    coupler = joint_links[b][1] if joint_links[b][0] == crank else joint_links[b][0]
    if coupler == frame:
        return None  # a two-link loop
    c = joint_of(coupler, b)
    rocker = joint_links[c][1] if joint_links[c][0] == coupler else joint_links[c][0]
    d = joint_of(rocker, c)
    if rocker in (frame, crank) or frame not in joint_links[d]:
        return None
    return FourBarRoles((frame, crank, coupler, rocker), (a, b, c, d))


def four_bar_roles(mech: Mechanism) -> FourBarRoles | None:
    """The roles of the links and joints of a spherical four-bar, from its topology alone.

    A spherical four-bar is any mechanism of 4 links and 4 revolute joints in one loop with
    one input at a joint of the frame; the names do not matter.

    Returns
    -------
    FourBarRoles or None
        None for any other mechanism.
    """
    return _roles(mech.structure, tuple(str(j.type) for j in mech.joints))


def four_bar_arcs(mech: Mechanism) -> tuple[float, float, float, float] | None:
    """The four arcs of a spherical four-bar, measured from its axes.

    Parameters
    ----------
    mech : Mechanism

    Returns
    -------
    tuple of 4 float or None
        Radians, in (0, pi): ground a1 = arc(A, D), crank a2 = arc(A, B), coupler
        a3 = arc(B, C), rocker a4 = arc(C, D) between the joint axes as written in the file
        (reversing an axis in the file complements the two arcs at it, which changes no
        class). None where `mech` is not a spherical four-bar (:func:`four_bar_roles`).

    Examples
    --------
    >>> from spherikin.spec import load_mechanism
    >>> [round(math.degrees(a), 6) for a in four_bar_arcs(load_mechanism("four-bar"))]
    [60.0, 20.0, 55.0, 45.0]
    """
    roles = four_bar_roles(mech)
    if roles is None:
        return None
    ax = mech.axes
    a, b, c, d = roles.joints
    arcs = arc_length(ax[[a, a, b, c]], ax[[d, b, c, d]])
    return float(arcs[0]), float(arcs[1]), float(arcs[2]), float(arcs[3])


@lru_cache(maxsize=1024)
def grashof_of_arcs(arcs: tuple[float, float, float, float], links: tuple[str, str, str, str],
                    tol: float = GRASHOF_TOL) -> GrashofClass:
    """:func:`grashof_class`, memoised on its arguments (every pose of a four-bar has its
    file's arcs, so its class is computed once).

    Raises
    ------
    InputError
        As :func:`grashof_class`.
    """
    return grashof_class(arcs, links, tol)


def four_bar_grashof(mech: Mechanism, tol: float = GRASHOF_TOL) -> GrashofClass | None:
    """The Grashof class of a spherical four-bar, its links named as in the file.

    Returns
    -------
    GrashofClass or None
        None where `mech` is not a spherical four-bar.
    """
    roles = four_bar_roles(mech)
    arcs = four_bar_arcs(mech)
    if roles is None or arcs is None:
        return None
    return grashof_of_arcs(arcs, roles.links, tol)
