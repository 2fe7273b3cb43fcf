"""The single-loop families: four-bar, slider-crank and 5R.

The input angles are the absolute joint angles of the inputs (:mod:`spherikin.assembly`):
at A the angle from the arc A-D to the arc A-B, right-handed about A.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..geometry import arc_length, swing
from ._common import (
    check_angle,
    check_arc,
    check_branch,
    closure_error,
    deg,
    joint,
    meet_open,
    pivots,
)


def _four_bar_points(ground: float, crank: float, coupler: float, rocker: float, input_angle: float,
                     branch: int, kind: str, names: tuple[str, str]) -> tuple[np.ndarray, ...]:
    for label, value in (("ground", ground), ("crank", crank), ("coupler", coupler)):
        check_arc(label, value)
    check_arc("rocker", rocker)
    check_angle("input_angle", input_angle)
    check_branch(branch)
    a, d = pivots(ground)
    b = swing(a, d, crank, input_angle)
    c = meet_open(b, coupler, d, rocker, a, branch)
    if c is None:
        span = float(arc_length(b, d))
        dims = (f"ground {deg(ground)}, crank {deg(crank)}, coupler {deg(coupler)} and "
                f"{names[1]} {deg(rocker)} degrees")
        raise closure_error(kind, dims, f"input angle {deg(input_angle)} degrees", span, coupler, rocker,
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
            f"the ground). Arcs (degrees): ground AD {deg(ground)}, crank AB {deg(crank)}, coupler BC "
            f"{deg(coupler)}, rocker CD {deg(rocker)}; input angle {deg(input_angle)}, branch {branch:+d}.\n"
        ),
        "frame": "ground",
        "links": ["ground", "crank", "coupler", "rocker"],
        "joints": [
            joint("A", ("ground", "crank"), a),
            joint("B", ("crank", "coupler"), b),
            joint("C", ("coupler", "rocker"), c),
            joint("D", ("rocker", "ground"), d),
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
            f"(degrees): ground AD {deg(ground)}, crank AB {deg(crank)}, coupler BC {deg(coupler)}, "
            f"guide radius CD {deg(rocker)}; input angle {deg(input_angle)}, branch {branch:+d}.\n"
        ),
        "frame": "ground",
        "links": ["ground", "crank", "coupler", "slider"],
        "joints": [
            joint("A", ("ground", "crank"), a),
            joint("B", ("crank", "coupler"), b),
            joint("C", ("coupler", "slider"), c),
            joint("D", ("ground", "slider"), d, kind="slider", at=c),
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
        Angle at A2 from the arc A2-A1 to the arc A2-B2, right-handed about A2 (so that
        angles of opposite signs give a mechanism symmetric about the great circle
        through the midpoint of A1-A2 normal to it).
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
        check_arc(label, value)
    check_angle("input_angle1", input_angle1)
    check_angle("input_angle2", input_angle2)
    check_branch(branch)
    a1, a2 = pivots(ground)
    b1 = swing(a1, a2, proximal1, input_angle1)
    b2 = swing(a2, a1, proximal2, input_angle2)
    c = meet_open(b1, distal1, b2, distal2, a1 + a2, branch)
    if c is None:
        span = float(arc_length(b1, b2))
        dims = (f"ground {deg(ground)}, proximal arcs {deg(proximal1)} and {deg(proximal2)}, "
                f"distal arcs {deg(distal1)} and {deg(distal2)} degrees")
        raise closure_error("5R", dims, f"input angles {deg(input_angle1)} and {deg(input_angle2)} degrees",
                             span, distal1, distal2, ("distal1", "distal2"))
    return {
        "spherikin": 1,
        "name": name or "spherical 5R",
        "description": (
            "Spherical 5R (two dof) made by `spherikin new 5r`. Paper link numbers (Fig. 10): ground = 0, "
            "proximal1 = 1 (input A1), proximal2 = 2 (input A2), distal1 = 3 (joint B1 with 1), distal2 = 4 "
            "(output; joint C with 3, joint B2 with 2). Arcs (degrees): ground A1A2 "
            f"{deg(ground)}, A1B1 {deg(proximal1)}, B1C {deg(distal1)}, CB2 {deg(distal2)}, "
            f"B2A2 {deg(proximal2)}; input angles {deg(input_angle1)}, {deg(input_angle2)}, branch "
            f"{branch:+d}.\n"
        ),
        "frame": "ground",
        "links": ["ground", "proximal1", "proximal2", "distal1", "distal2"],
        "joints": [
            joint("A1", ("ground", "proximal1"), a1),
            joint("A2", ("ground", "proximal2"), a2),
            joint("B1", ("proximal1", "distal1"), b1),
            joint("C", ("distal1", "distal2"), c),
            joint("B2", ("distal2", "proximal2"), b2),
        ],
        "inputs": [{"joint": "A1"}, {"joint": "A2"}],
        "output": {"link": "distal2", "reference": "ground"},
    }


