"""Mechanism families: files from the dimensions designers use (arc lengths, cone angles).

Each function returns the file form (``spherikin: 1`` dict) of a mechanism of the family
at the requested pose; :func:`spherikin.spec.mechanism_from_dict` validates it. Angles
are radians here (the command line ``spherikin new`` takes degrees).

The mechanisms are placed around C = (1, 0, 0), the point of tangency of the reference
plane x = 1, so that they are drawn well on the plane.

Arc lengths are the angles between the joint axes a link carries: a four-bar's *ground*
arc is the angle between its pivots A and D, its *crank* the angle A-B, its *coupler*
B-C and its *rocker* C-D. The input angle at A is the angle from the arc A-D to the arc
A-B, right-handed about A (the joint angle convention of the file format).

Examples
--------
>>> import math
>>> from spherikin.spec import mechanism_from_dict
>>> mech = mechanism_from_dict(four_bar(*(math.radians(d) for d in (60, 20, 70, 50, 90))))
>>> mech.links
('ground', 'crank', 'coupler', 'rocker')
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import InputError
from .geometry import arc_length, circle_intersection, swing, triple_product

FAMILIES = ("four-bar", "slider-crank", "5r", "3-rrr")

#: Arcs closer than this to 0 or 180 degrees (radians) are rejected: the link degenerates.
ARC_MARGIN = 1e-6
#: Agile Eye cone angle: the angle between each of three orthogonal axes and their mean.
AGILE_EYE_CONE = math.acos(1.0 / math.sqrt(3.0))


def _deg(x: float) -> str:
    return f"{math.degrees(x):.6g}"


def _check_arc(name: str, value: float, upper: float = math.pi) -> None:
    if not math.isfinite(value) or not (ARC_MARGIN < value < upper - ARC_MARGIN):
        raise InputError(
            f"expected an arc strictly between 0 and {math.degrees(upper):g} degrees, "
            f"got {math.degrees(value) if math.isfinite(value) else value:g}", name
        )


def _check_angle(name: str, value: float) -> None:
    if not math.isfinite(value):
        raise InputError(f"expected a finite angle, got {value}", name)


def _check_branch(branch: int) -> None:
    if branch not in (1, -1):
        raise InputError(f"expected +1 or -1, got {branch}", "branch")


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _meet(p: np.ndarray, arc_p: float, q: np.ndarray, arc_q: float, branch: int) -> np.ndarray | None:
    """A unit point at `arc_p` from p and `arc_q` from q, on the side `branch` (+1 / -1) of
    p x q (:func:`spherikin.geometry.circle_intersection`); None where the circles do not meet.

    Returns
    -------
    ndarray, shape (3,), or None
    """
    m, _ = circle_intersection(p, q, math.cos(arc_p), math.cos(arc_q), float(branch), atol=1e-14)
    return None if np.isnan(m[0]) else m


def _meet_open(p: np.ndarray, arc_p: float, q: np.ndarray, arc_q: float, far_from: np.ndarray,
               branch: int) -> np.ndarray | None:
    """Like :func:`_meet`; branch +1 takes the solution on the other side of the great
    circle p-q from `far_from` (the open, convex assembly), -1 the same side (crossed)."""
    side = float(triple_product(p, q, far_from))
    return _meet(p, arc_p, q, arc_q, branch * (-1 if side > 0 else 1))


def _joint(name: str, links: tuple[str, str], axis: np.ndarray, kind: str = "revolute",
           at: np.ndarray | None = None) -> dict[str, Any]:
    out: dict[str, Any] = {"name": name, "type": kind, "links": list(links), "axis": [float(c) for c in axis]}
    if at is not None:
        out["at"] = [float(c) for c in at]
    return out


def _closure_error(kind: str, dims: str, where: str, span: float, arc_p: float, arc_q: float,
                   names: tuple[str, str]) -> InputError:
    return InputError(
        f"a {kind} with {dims} cannot close at {where}: the {names[0]} ({_deg(arc_p)}) and the {names[1]} "
        f"({_deg(arc_q)}) cannot reach across the {_deg(span)} degrees between their other joints "
        f"(they close only where |{names[0]} - {names[1]}| <= span <= {names[0]} + {names[1]}, "
        f"and {names[0]} + {names[1]} + span <= 360); try another input angle or the other arcs"
    )


# ---------------------------------------------------------------------- four-bar, slider-crank
def _four_bar_points(ground: float, crank: float, coupler: float, rocker: float, input_angle: float,
                     branch: int, kind: str, names: tuple[str, str]) -> tuple[np.ndarray, ...]:
    for label, value in (("ground", ground), ("crank", crank), ("coupler", coupler)):
        _check_arc(label, value)
    _check_arc("rocker", rocker)
    _check_angle("input_angle", input_angle)
    _check_branch(branch)
    a = np.array([math.cos(ground / 2), -math.sin(ground / 2), 0.0])
    d = np.array([math.cos(ground / 2), math.sin(ground / 2), 0.0])
    b = swing(a, d, crank, input_angle)
    c = _meet_open(b, coupler, d, rocker, a, branch)
    if c is None:
        span = float(arc_length(b, d))
        dims = (f"ground {_deg(ground)}, crank {_deg(crank)}, coupler {_deg(coupler)} and "
                f"{names[1]} {_deg(rocker)} degrees")
        raise _closure_error(kind, dims, f"input angle {_deg(input_angle)} degrees", span, coupler, rocker,
                             ("coupler", names[1]))
    return a, b, c, d


def four_bar(ground: float, crank: float, coupler: float, rocker: float, input_angle: float,
             branch: int = 1, name: str | None = None) -> dict[str, Any]:
    """A spherical four-bar (RRRR) from its arc lengths and input angle.

    Parameters
    ----------
    ground, crank, coupler, rocker : float
        Arcs A-D, A-B, B-C, C-D in radians, each in (0, pi).
    input_angle : float
        Angle at A from the arc A-D to the arc A-B, right-handed about A, radians.
    branch : {1, -1}
        Assembly branch: +1 the open assembly (C on the other side of the great circle
        B-D from A: a convex spherical quadrilateral), -1 the crossed one.
    name : str, optional

    Returns
    -------
    dict
        The file form; links ground (0), crank (1, input joint A), coupler (2), rocker
        (3, output, joint D with the ground).

    Raises
    ------
    InputError
        For an arc outside (0, pi) or dimensions that cannot close at the input angle.
    """
    a, b, c, d = _four_bar_points(ground, crank, coupler, rocker, input_angle, branch, "four-bar",
                                  ("coupler", "rocker"))
    return {
        "spherikin": 1,
        "name": name or "spherical four-bar",
        "description": (
            "Spherical four-bar (RRRR) made by `spherikin new four-bar`. Paper link numbers: ground = 0, "
            "crank = 1 (input, joint A with the ground), coupler = 2, rocker = 3 (output, joint D with "
            f"the ground). Arcs (degrees): ground AD {_deg(ground)}, crank AB {_deg(crank)}, coupler BC "
            f"{_deg(coupler)}, rocker CD {_deg(rocker)}; input angle {_deg(input_angle)}, branch {branch:+d}.\n"
        ),
        "frame": "ground",
        "links": ["ground", "crank", "coupler", "rocker"],
        "joints": [
            _joint("A", ("ground", "crank"), a),
            _joint("B", ("crank", "coupler"), b),
            _joint("C", ("coupler", "rocker"), c),
            _joint("D", ("rocker", "ground"), d),
        ],
        "inputs": [{"joint": "A"}],
        "output": {"link": "rocker", "reference": "ground"},
    }


def slider_crank(ground: float, crank: float, coupler: float, input_angle: float,
                 rocker: float = math.pi / 2, branch: int = 1, name: str | None = None) -> dict[str, Any]:
    """A spherical slider-crank (RRRP) from its arc lengths and input angle.

    The slider's block moves along a circular guide fixed to the ground; kinematically
    the slider is a revolute about the guide circle's axis D, and C (the block's pin)
    stays at the guide's angular radius from D: the *rocker* arc, pi/2 for a
    great-circle guide.

    Parameters
    ----------
    ground : float
        Arc from the crank pivot A to the guide's axis D, radians.
    crank, coupler : float
        Arcs A-B and B-C, radians.
    input_angle : float
        Angle at A from the arc A-D to the arc A-B, right-handed about A, radians.
    rocker : float
        Angular radius of the guide (arc C-D), radians; pi/2 by default.
    branch : {1, -1}
        As for :func:`four_bar`: +1 open, -1 crossed.
    name : str, optional

    Returns
    -------
    dict
        The file form; links ground (0), crank (1, input A), coupler (2), slider (3,
        output: the block, slider joint D along the ground's guide, ``at`` = C).

    Raises
    ------
    InputError
    """
    a, b, c, d = _four_bar_points(ground, crank, coupler, rocker, input_angle, branch, "slider-crank",
                                  ("coupler", "guide radius"))
    return {
        "spherikin": 1,
        "name": name or "spherical slider-crank",
        "description": (
            "Spherical slider-crank (RRRP) made by `spherikin new slider-crank`. Paper link numbers: "
            "ground = 0, crank = 1 (input, joint A), coupler = 2, slider = 3 (output: a block sliding "
            "along a circular guide fixed to the ground, joint D, whose axis is the guide's axis). Arcs "
            f"(degrees): ground AD {_deg(ground)}, crank AB {_deg(crank)}, coupler BC {_deg(coupler)}, "
            f"guide radius CD {_deg(rocker)}; input angle {_deg(input_angle)}, branch {branch:+d}.\n"
        ),
        "frame": "ground",
        "links": ["ground", "crank", "coupler", "slider"],
        "joints": [
            _joint("A", ("ground", "crank"), a),
            _joint("B", ("crank", "coupler"), b),
            _joint("C", ("coupler", "slider"), c),
            _joint("D", ("ground", "slider"), d, kind="slider", at=c),
        ],
        "inputs": [{"joint": "A"}],
        "output": {"link": "slider", "reference": "ground"},
    }


# ---------------------------------------------------------------------- 5R
def five_r(ground: float, proximal1: float, distal1: float, distal2: float, proximal2: float,
           input_angle1: float, input_angle2: float, branch: int = 1, name: str | None = None) -> dict[str, Any]:
    """A spherical 5R (two dof) from its five arcs and two input angles.

    Loop ground (0) - proximal1 (1) - distal1 (3) - distal2 (4) - proximal2 (2) - ground,
    as in the paper's Fig. 10: inputs A1 (0-1) and A2 (0-2), output link 4 (distal2).

    Parameters
    ----------
    ground : float
        Arc A1-A2 between the two base pivots, radians.
    proximal1, distal1, distal2, proximal2 : float
        Arcs A1-B1, B1-C, C-B2, B2-A2, radians.
    input_angle1 : float
        Angle at A1 from the arc A1-A2 to the arc A1-B1, right-handed about A1.
    input_angle2 : float
        Angle at A2 from the arc A2-A1 to the arc A2-B2, left-handed about A2 (the mirror
        image of the first: equal angles give a symmetric mechanism).
    branch : {1, -1}
        +1: C on the other side of the great circle B1-B2 from the base (open), -1: the
        same side.
    name : str, optional

    Returns
    -------
    dict

    Raises
    ------
    InputError
    """
    for label, value in (("ground", ground), ("proximal1", proximal1), ("distal1", distal1),
                         ("distal2", distal2), ("proximal2", proximal2)):
        _check_arc(label, value)
    _check_angle("input_angle1", input_angle1)
    _check_angle("input_angle2", input_angle2)
    _check_branch(branch)
    a1 = np.array([math.cos(ground / 2), -math.sin(ground / 2), 0.0])
    a2 = np.array([math.cos(ground / 2), math.sin(ground / 2), 0.0])
    b1 = swing(a1, a2, proximal1, input_angle1)
    b2 = swing(a2, a1, proximal2, -input_angle2)
    c = _meet_open(b1, distal1, b2, distal2, a1 + a2, branch)
    if c is None:
        span = float(arc_length(b1, b2))
        dims = (f"ground {_deg(ground)}, proximal arcs {_deg(proximal1)} and {_deg(proximal2)}, "
                f"distal arcs {_deg(distal1)} and {_deg(distal2)} degrees")
        raise _closure_error("5R", dims, f"input angles {_deg(input_angle1)} and {_deg(input_angle2)} degrees",
                             span, distal1, distal2, ("distal1", "distal2"))
    return {
        "spherikin": 1,
        "name": name or "spherical 5R",
        "description": (
            "Spherical 5R (two dof) made by `spherikin new 5r`. Paper link numbers (Fig. 10): ground = 0, "
            "proximal1 = 1 (input A1), proximal2 = 2 (input A2), distal1 = 3 (joint B1 with 1), distal2 = 4 "
            "(output; joint C with 3, joint B2 with 2). Arcs (degrees): ground A1A2 "
            f"{_deg(ground)}, A1B1 {_deg(proximal1)}, B1C {_deg(distal1)}, CB2 {_deg(distal2)}, "
            f"B2A2 {_deg(proximal2)}; input angles {_deg(input_angle1)}, {_deg(input_angle2)}, branch "
            f"{branch:+d}.\n"
        ),
        "frame": "ground",
        "links": ["ground", "proximal1", "proximal2", "distal1", "distal2"],
        "joints": [
            _joint("A1", ("ground", "proximal1"), a1),
            _joint("A2", ("ground", "proximal2"), a2),
            _joint("B1", ("proximal1", "distal1"), b1),
            _joint("C", ("distal1", "distal2"), c),
            _joint("B2", ("distal2", "proximal2"), b2),
        ],
        "inputs": [{"joint": "A1"}, {"joint": "A2"}],
        "output": {"link": "distal2", "reference": "ground"},
    }


# ---------------------------------------------------------------------- 3-RRR
def three_rrr(proximal: float, distal: float, base_cone: float, platform_cone: float,
              platform_twist: float = math.pi / 3, branch: int = 1, name: str | None = None) -> dict[str, Any]:
    """A spherical 3-RRR parallel mechanism (three dof) at its home pose.

    The base pivots A_i lie on a cone of half-angle `base_cone` about the x axis, 120
    degrees apart; at the home pose the platform's axes C_i lie on a cone of half-angle
    `platform_cone` about the x axis, turned by `platform_twist` from the A_i. Each leg's
    middle axis B_i is at `proximal` from A_i and `distal` from C_i.

    Parameters
    ----------
    proximal, distal : float
        Arcs A_i-B_i and B_i-C_i (the same in every leg), radians.
    base_cone, platform_cone : float
        Half-angles of the cones of the base and platform axes, radians, in (0, pi).
    platform_twist : float
        Turn of the platform axes about x from the base axes at the home pose, radians.
    branch : {1, -1}
        Working mode of every leg: the side of A_i x C_i on which B_i lies.
    name : str, optional

    Returns
    -------
    dict
        Links ground (0), proximal1-3 (1-3, inputs A1-A3), distal1-3 (4-6), platform (7,
        the output).

    Raises
    ------
    InputError
        For arcs out of range or a leg that cannot close.
    """
    for label, value in (("proximal", proximal), ("distal", distal), ("base_cone", base_cone),
                         ("platform_cone", platform_cone)):
        _check_arc(label, value)
    _check_angle("platform_twist", platform_twist)
    _check_branch(branch)
    etas = [math.pi / 2 + 2 * math.pi * k / 3 for k in range(3)]

    def cone(half: float, eta: float) -> np.ndarray:
        return _unit(np.array([math.cos(half), math.sin(half) * math.cos(eta), math.sin(half) * math.sin(eta)]))

    base = [cone(base_cone, e) for e in etas]
    plat = [cone(platform_cone, e + platform_twist) for e in etas]
    mids = []
    for k in range(3):
        b = _meet(base[k], proximal, plat[k], distal, branch)
        if b is None:
            span = float(arc_length(base[k], plat[k]))
            raise InputError(
                f"leg {k + 1} of a 3-RRR with proximal {_deg(proximal)}, distal {_deg(distal)}, base cone "
                f"{_deg(base_cone)}, platform cone {_deg(platform_cone)} and twist {_deg(platform_twist)} degrees "
                f"cannot close: its proximal and distal arcs cannot span the {_deg(span)} degrees from A{k + 1} to "
                f"C{k + 1}; change the cones, the twist or the arcs"
            )
        mids.append(b)
    links = ["ground", "proximal1", "proximal2", "proximal3", "distal1", "distal2", "distal3", "platform"]
    joints = []
    for k in range(3):
        joints.append(_joint(f"A{k + 1}", ("ground", f"proximal{k + 1}"), base[k]))
    for k in range(3):
        joints.append(_joint(f"B{k + 1}", (f"proximal{k + 1}", f"distal{k + 1}"), mids[k]))
    for k in range(3):
        joints.append(_joint(f"C{k + 1}", (f"distal{k + 1}", "platform"), plat[k]))
    return {
        "spherikin": 1,
        "name": name or "spherical 3-RRR",
        "description": (
            "Spherical 3-RRR parallel mechanism made by `spherikin new 3-rrr`. Paper link numbers: ground = 0, "
            "proximal1-3 = 1-3 (inputs A1-A3), distal1-3 = 4-6, platform = 7 (output). Arcs (degrees): "
            f"proximal {_deg(proximal)}, distal {_deg(distal)}; base cone {_deg(base_cone)}, platform cone "
            f"{_deg(platform_cone)}, platform twist {_deg(platform_twist)}, branch {branch:+d}.\n"
        ),
        "frame": "ground",
        "links": links,
        "joints": joints,
        "inputs": [{"joint": f"A{k + 1}"} for k in range(3)],
        "output": {"link": "platform", "reference": "ground"},
    }


def agile_eye(name: str | None = None) -> dict[str, Any]:
    """The Agile Eye: a 3-RRR with every arc 90 degrees and orthogonal axes.

    At the home pose the three base axes are orthogonal, and so are the three platform
    axes and the three axes of each leg.

    Returns
    -------
    dict
    """
    data = three_rrr(math.pi / 2, math.pi / 2, AGILE_EYE_CONE, AGILE_EYE_CONE, -2 * math.pi / 3, branch=-1,
                     name=name or "Agile Eye (3-RRR)")
    data["description"] = data["description"].replace("made by `spherikin new 3-rrr`",
                                                      "(the Agile Eye) made by `spherikin new 3-rrr --agile-eye`")
    return data


# ---------------------------------------------------------------------- writing
def dump_text(data: dict[str, Any], suffix: str = ".yaml") -> str:
    """The text of a mechanism file: JSON for ``.json``, else YAML in the built-ins' layout.

    Floats are written with ``repr`` (the shortest text that reads back to the same
    float), so a file written and loaded again gives the same axes.

    Returns
    -------
    str
    """
    import json

    if suffix.lower() == ".json":
        return json.dumps(data, indent=2) + "\n"

    def scalar(v: Any) -> str:
        if isinstance(v, float):
            return repr(v)
        if isinstance(v, int):
            return str(v)
        return json.dumps(v)  # a quoted string is valid YAML

    def flow(v: Any) -> str:
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k}: {flow(x)}" for k, x in v.items()) + "}"
        if isinstance(v, list):
            return "[" + ", ".join(flow(x) for x in v) + "]"
        return scalar(v)

    lines = [f"spherikin: {data['spherikin']}"]
    if data.get("name"):
        lines.append(f"name: {scalar(data['name'])}")
    if data.get("description"):
        lines.append("description: |")
        lines.extend("  " + line for line in _wrap(data["description"].strip()))
    lines.append(f"frame: {scalar(data['frame'])}")
    lines.append(f"links: {flow(data['links'])}")
    lines.append("joints:")
    lines.extend(f"  - {flow(j)}" for j in data["joints"])
    lines.append("inputs:")
    lines.extend(f"  - {flow(i)}" for i in data["inputs"])
    lines.append(f"output: {flow(data['output'])}")
    return "\n".join(lines) + "\n"


def _wrap(text: str, width: int = 90) -> list[str]:
    """Lines of `text`, its own line breaks (and blank lines) kept; only lines longer than
    `width` are wrapped, so a description read from a file is written back unchanged."""
    import textwrap

    return [part for line in text.split("\n") for part in (textwrap.wrap(line, width) or [""])]
