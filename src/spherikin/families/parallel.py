"""The parallel families: 3-RRR (and the Agile Eye) and 3-RRP, at their home pose.

The base pivots A_i lie on a cone about the x axis, 120 degrees apart; at the home pose
the platform's axes (3-RRR: its joints C_i; 3-RRP: the poles S_i of its guides) lie on a
cone about the x axis, turned by a twist from the A_i; each leg's middle axis B_i is
placed from A_i and the platform axis by circle intersection.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import InputError
from ..geometry import arc_length
from ._common import check_angle, check_arc, check_branch, deg, joint, meet, unit

#: Agile Eye cone angle: the angle between each of three orthogonal axes and their mean.
AGILE_EYE_CONE = math.acos(1.0 / math.sqrt(3.0))


def _cone(half: float, eta: float) -> np.ndarray:
    return unit(np.array([math.cos(half), math.sin(half) * math.cos(eta), math.sin(half) * math.sin(eta)]))


def _legs(kind: str, platform_axis: str, proximal: float, distal: float, base_cone: float, platform_cone: float,
          platform_twist: float, branch: int) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]]:
    """Base axes, middle axes and platform axes of the three legs (checked arguments)."""
    for label, value in (("proximal", proximal), ("distal", distal), ("base_cone", base_cone),
                         ("platform_cone", platform_cone)):
        check_arc(label, value)
    check_angle("platform_twist", platform_twist)
    check_branch(branch)
    etas = [math.pi / 2 + 2 * math.pi * k / 3 for k in range(3)]
    base = [_cone(base_cone, e) for e in etas]
    plat = [_cone(platform_cone, e + platform_twist) for e in etas]
    mids = []
    for k in range(3):
        b = meet(base[k], proximal, plat[k], distal, branch)
        if b is None:
            span = float(arc_length(base[k], plat[k]))
            raise InputError(
                f"leg {k + 1} of a {kind} with proximal {deg(proximal)}, distal {deg(distal)}, base cone "
                f"{deg(base_cone)}, platform cone {deg(platform_cone)} and twist {deg(platform_twist)} degrees "
                f"cannot close: its proximal and distal arcs cannot span the {deg(span)} degrees from A{k + 1} to "
                f"{platform_axis}{k + 1}; change the cones, the twist or the arcs"
            )
        mids.append(b)
    return base, mids, plat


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
    base, mids, plat = _legs("3-RRR", "C", proximal, distal, base_cone, platform_cone, platform_twist, branch)
    links = ["ground", "proximal1", "proximal2", "proximal3", "distal1", "distal2", "distal3", "platform"]
    joints = [joint(f"A{k + 1}", ("ground", f"proximal{k + 1}"), base[k]) for k in range(3)]
    joints += [joint(f"B{k + 1}", (f"proximal{k + 1}", f"distal{k + 1}"), mids[k]) for k in range(3)]
    joints += [joint(f"C{k + 1}", (f"distal{k + 1}", "platform"), plat[k]) for k in range(3)]
    return {
        "spherikin": 1,
        "name": name or "spherical 3-RRR",
        "description": (
            "Spherical 3-RRR parallel mechanism made by `spherikin new 3-rrr`. Paper link numbers: ground = 0, "
            "proximal1-3 = 1-3 (inputs A1-A3), distal1-3 = 4-6, platform = 7 (output). Arcs (degrees): "
            f"proximal {deg(proximal)}, distal {deg(distal)}; base cone {deg(base_cone)}, platform cone "
            f"{deg(platform_cone)}, platform twist {deg(platform_twist)}, branch {branch:+d}.\n"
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


def three_rrp(proximal: float, base_cone: float, platform_cone: float, distal: float = math.pi / 2,
              platform_twist: float = math.pi / 3, branch: int = 1, name: str | None = None) -> dict[str, Any]:
    """A spherical 3-RRP parallel mechanism (three dof, the paper's Fig. 15) at its home pose.

    Leg i: the crank i turns about A_i on the base and carries the block i (joint B_i);
    the block slides along a circular guide on the platform, the slider S_i whose axis is
    the guide's pole. The base pivots A_i lie on a cone of half-angle `base_cone` about
    the x axis, 120 degrees apart; at the home pose the guides' poles S_i lie on a cone of
    half-angle `platform_cone` about x, turned by `platform_twist`. B_i is at `proximal`
    from A_i and at `distal` from S_i (90 degrees: the block's pin on a great-circle guide;
    the guides then pass 90 - `platform_cone` from the platform's centre).

    Parameters
    ----------
    proximal : float
        Arc A_i-B_i (every leg), radians.
    base_cone, platform_cone : float
        Half-angles of the cones of the base axes and of the guides' poles, radians.
    distal : float
        Arc B_i-S_i: the guide's angular radius about its pole, radians; pi/2 by default.
    platform_twist : float
        Turn of the guides' poles about x from the base axes at the home pose, radians.
    branch : {1, -1}
        Working mode of every leg: the side of A_i x S_i on which B_i lies.
    name : str, optional

    Returns
    -------
    dict
        Links ground (0), crank1-3 (1-3, inputs A1-A3), block1-3 (4-6), platform (7, the
        output); the sliders S1-S3 are written [platform, block_i], ``at`` the pin B_i
        brought onto the guide.

    Raises
    ------
    InputError
        For arcs out of range or a leg that cannot close.
    """
    base, mids, poles = _legs("3-RRP", "S", proximal, distal, base_cone, platform_cone, platform_twist, branch)
    links = ["ground", "crank1", "crank2", "crank3", "block1", "block2", "block3", "platform"]
    joints = [joint(f"A{k + 1}", ("ground", f"crank{k + 1}"), base[k]) for k in range(3)]
    joints += [joint(f"B{k + 1}", (f"crank{k + 1}", f"block{k + 1}"), mids[k]) for k in range(3)]
    for k in range(3):
        pin = mids[k] - float(mids[k] @ poles[k]) * poles[k]
        joints.append(joint(f"S{k + 1}", ("platform", f"block{k + 1}"), poles[k], kind="slider", at=unit(pin)))
    return {
        "spherikin": 1,
        "name": name or "spherical 3-RRP",
        "description": (
            "Spherical 3-RRP parallel mechanism made by `spherikin new 3-rrp`. Paper link numbers (Fig. 15): "
            "ground = 0, crank1-3 = 1-3 (inputs A1-A3), block1-3 = 4-6 (joint Bi with crank i), platform = 7 "
            "(output). Leg i ends in the slider Si: block i slides along a circular guide on the platform (axis = "
            f"the guide's pole, 'at' = the pin Bi on the guide). Arcs (degrees): proximal AiBi {deg(proximal)}, "
            f"distal Bi to Si {deg(distal)}; base cone {deg(base_cone)}, cone of the guides' poles "
            f"{deg(platform_cone)}, platform twist {deg(platform_twist)}, branch {branch:+d}.\n"
        ),
        "frame": "ground",
        "links": links,
        "joints": joints,
        "inputs": [{"joint": f"A{k + 1}"} for k in range(3)],
        "output": {"link": "platform", "reference": "ground"},
    }
