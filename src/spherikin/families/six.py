"""The six-link families: Watt and Stephenson six-bars, the shaper.

Each is a four-bar loop driven at A (the input angle is the absolute angle at A: from
the arc A-D to the arc A-B, right-handed about A) and a second dyad. Arcs are named by
their joints (``ad`` is the arc A-D). A ternary link's three arcs fix its shape up to a
mirror image, which its *side* picks: the sign of det[J1, J2, J3] of its joints in the
file's joint order (+1: J1, J2, J3 counterclockwise seen from outside the sphere), as
``sides`` of a dimensioned file (:mod:`spherikin.assembly`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import InputError
from ..geometry import arc_length, swing
from ._common import (
    check_angle,
    check_arc,
    check_branch,
    closure_error,
    deg,
    joint,
    meet,
    meet_open,
    pivots,
    unit,
)


def _triangle(kind: str, link: str, p: np.ndarray, q: np.ndarray, names: tuple[str, str, str], arcs: tuple[float, ...],
              side: int) -> np.ndarray:
    """The third joint of a ternary link from the first two and its arcs to them."""
    m = meet(p, arcs[1], q, arcs[2], side)
    if m is None:
        a, b, c = names
        raise InputError(
            f"the {link} of a {kind} cannot have the arcs {a}-{b} {deg(arcs[0])}, {a}-{c} {deg(arcs[1])} and {b}-{c} "
            f"{deg(arcs[2])} degrees: the three arcs of a triangle satisfy |x - y| <= z <= x + y and "
            "x + y + z <= 360")
    return m


def _dyad(kind: str, dims: str, where: str, p: np.ndarray, arc_p: float, q: np.ndarray, arc_q: float,
          far_from: np.ndarray, branch: int, names: tuple[str, str]) -> np.ndarray:
    m = meet_open(p, arc_p, q, arc_q, far_from, branch)
    if m is None:
        raise closure_error(kind, dims, where, float(arc_length(p, q)), arc_p, arc_q, names)
    return m


def _check(arcs: dict[str, float], angle: float, signs: dict[str, int]) -> None:
    for label, value in arcs.items():
        check_arc(label, value)
    check_angle("input_angle", angle)
    for label, value in signs.items():
        check_branch(value, label)


def _file(name: str, description: str, frame: str, links: list[str], joints: list[dict[str, Any]],
          output: str) -> dict[str, Any]:
    return {"spherikin": 1, "name": name, "description": description, "frame": frame, "links": links,
            "joints": joints, "inputs": [{"joint": "A"}], "output": {"link": output, "reference": frame}}


def _arcs_text(arcs: dict[str, float]) -> str:
    return ", ".join(f"{k.upper()} {deg(v)}" for k, v in arcs.items())


def watt(ad: float, ag: float, dg: float, ab: float, bc: float, cd: float, de: float, ce: float, ef: float,
         fg: float, input_angle: float, branch: int = 1, branch2: int = 1, ground_side: int = 1,
         rocker_side: int = 1, name: str | None = None) -> dict[str, Any]:
    """A spherical Watt six-bar (Watt I): the ternary ground (A, D, G) and rocker (C, D, E)
    joined at D; the four-bar A-B-C-D drives the four-bar D-E-F-G.

    Parameters
    ----------
    ad, ag, dg : float
        The ground's arcs, radians.
    ab, bc : float
        Crank A-B and coupler B-C.
    cd, de, ce : float
        The rocker's arcs.
    ef, fg : float
        Rod E-F and output F-G.
    input_angle : float
        The absolute angle at A (from the arc A-D to the arc A-B, right-handed about A).
    branch, branch2 : {1, -1}
        +1: C on the other side of the great circle B-D from A (the driving four-bar open),
        and F on the other side of E-G from D (the driven four-bar open); -1 crossed.
    ground_side, rocker_side : {1, -1}
        The signs of det[A, D, G] and det[C, D, E].
    name : str, optional

    Returns
    -------
    dict
        Links ground (0), crank (1, input A), coupler (2), rocker (3), rod (4), output (5,
        joint G with the ground).

    Raises
    ------
    InputError
    """
    arcs = {"ad": ad, "ag": ag, "dg": dg, "ab": ab, "bc": bc, "cd": cd, "de": de, "ce": ce, "ef": ef, "fg": fg}
    _check(arcs, input_angle, {"branch": branch, "branch2": branch2, "ground_side": ground_side,
                               "rocker_side": rocker_side})
    kind, dims, at = "Watt six-bar", "arcs " + _arcs_text(arcs), f"input angle {deg(input_angle)} degrees"
    a, d = pivots(ad)
    g = _triangle(kind, "ground", a, d, ("A", "D", "G"), (ad, ag, dg), ground_side)
    b = swing(a, d, ab, input_angle)
    c = _dyad(kind, dims, at, b, bc, d, cd, a, branch, ("coupler", "rocker"))
    e = _triangle(kind, "rocker", c, d, ("C", "D", "E"), (cd, ce, de), rocker_side)
    f = _dyad(kind, dims, at, e, ef, g, fg, d, branch2, ("rod", "output"))
    links = ["ground", "crank", "coupler", "rocker", "rod", "output"]
    joints = [joint("A", ("ground", "crank"), a), joint("B", ("crank", "coupler"), b),
              joint("C", ("coupler", "rocker"), c), joint("D", ("rocker", "ground"), d),
              joint("E", ("rocker", "rod"), e), joint("F", ("rod", "output"), f), joint("G", ("output", "ground"), g)]
    text = ("Spherical Watt six-bar made by `spherikin new watt`: the ternary ground (A, D, G) and rocker (C, D, E) "
            "are joined at D. Paper link numbers: ground = 0, crank = 1 (input, joint A), coupler = 2, rocker = 3, "
            f"rod = 4, output = 5 (joint G with the ground). Arcs (degrees): {_arcs_text(arcs)}; input angle "
            f"{deg(input_angle)}, branches {branch:+d} {branch2:+d}, sides {ground_side:+d} {rocker_side:+d}.\n")
    return _file(name or "spherical Watt six-bar", text, "ground", links, joints, "output")


def stephenson(ad: float, ag: float, dg: float, ab: float, bc: float, be: float, ce: float, cd: float, ef: float,
               fg: float, input_angle: float, branch: int = 1, branch2: int = 1, ground_side: int = 1,
               coupler_side: int = 1, name: str | None = None) -> dict[str, Any]:
    """A spherical Stephenson six-bar (Stephenson III): the ternary ground (A, D, G) and
    coupler (B, C, E) are not joined; the four-bar A-B-C-D drives the dyad E-F-G from the
    coupler pin E to the third ground pivot G.

    Parameters
    ----------
    ad, ag, dg : float
        The ground's arcs, radians.
    ab : float
        Crank A-B.
    bc, be, ce : float
        The coupler's arcs.
    cd, ef, fg : float
        Rocker C-D, rod E-F and output F-G.
    input_angle : float
        The absolute angle at A (from the arc A-D to the arc A-B, right-handed about A).
    branch, branch2 : {1, -1}
        +1: C on the other side of the great circle B-D from A (the four-bar open), and F
        on the other side of E-G from the midpoint of A and D (away from the ground); -1
        the other sides.
    ground_side, coupler_side : {1, -1}
        The signs of det[A, D, G] and det[B, C, E].
    name : str, optional

    Returns
    -------
    dict
        Links ground (0), crank (1, input A), coupler (2), rocker (3), rod (4), output (5,
        joint G with the ground).

    Raises
    ------
    InputError
    """
    arcs = {"ad": ad, "ag": ag, "dg": dg, "ab": ab, "bc": bc, "be": be, "ce": ce, "cd": cd, "ef": ef, "fg": fg}
    _check(arcs, input_angle, {"branch": branch, "branch2": branch2, "ground_side": ground_side,
                               "coupler_side": coupler_side})
    kind, dims, at = "Stephenson six-bar", "arcs " + _arcs_text(arcs), f"input angle {deg(input_angle)} degrees"
    a, d = pivots(ad)
    g = _triangle(kind, "ground", a, d, ("A", "D", "G"), (ad, ag, dg), ground_side)
    b = swing(a, d, ab, input_angle)
    c = _dyad(kind, dims, at, b, bc, d, cd, a, branch, ("coupler", "rocker"))
    e = _triangle(kind, "coupler", b, c, ("B", "C", "E"), (bc, be, ce), coupler_side)
    f = _dyad(kind, dims, at, e, ef, g, fg, unit(a + d), branch2, ("rod", "output"))
    links = ["ground", "crank", "coupler", "rocker", "rod", "output"]
    joints = [joint("A", ("ground", "crank"), a), joint("B", ("crank", "coupler"), b),
              joint("C", ("coupler", "rocker"), c), joint("D", ("rocker", "ground"), d),
              joint("E", ("coupler", "rod"), e), joint("F", ("rod", "output"), f), joint("G", ("output", "ground"), g)]
    text = ("Spherical Stephenson six-bar made by `spherikin new stephenson`: the ternary ground (A, D, G) and "
            "coupler (B, C, E) are not joined. Paper link numbers: ground = 0, crank = 1 (input, joint A), "
            "coupler = 2, rocker = 3, rod = 4, output = 5 (joint G with the ground). Arcs (degrees): "
            f"{_arcs_text(arcs)}; input angle {deg(input_angle)}, branches {branch:+d} {branch2:+d}, sides "
            f"{ground_side:+d} {coupler_side:+d}.\n")
    return _file(name or "spherical Stephenson six-bar", text, "ground", links, joints, "output")


def shaper(ad: float, ab: float, de: float, ef: float, a_guide: float, d_guide: float, input_angle: float,
           b_slot: float = math.pi / 2, d_slot: float = math.pi / 2, e_slot: float = math.pi / 2,
           f_guide: float = math.pi / 2, branch: int = 1, branch2: int = 1, frame_side: int = 1,
           rocker_side: int = 1, name: str | None = None) -> dict[str, Any]:
    """A spherical shaper (the paper's Fig. 6): a crank drives a slotted rocker through a
    block, and the rocker a ram along a guide on the frame through a rod.

    Joints: A (frame-crank, the input), B (crank-block), the slider ``slot`` (the slot on
    the rocker, the block sliding in it; axis = the slot circle's pole), D (rocker-frame),
    E (rocker-rod), F (rod-ram) and the slider ``guide`` (the guide on the frame, the ram
    sliding along it; axis = the guide's pole). The 90-degree defaults make the slot a
    great circle through D with E on it, and put the pins B and F on their guides.

    Parameters
    ----------
    ad, ab, de, ef : float
        Frame A-D, crank A-B, rocker D-E, rod E-F, radians.
    a_guide, d_guide : float
        Arcs from A and from D to the guide's pole (they place the guide on the frame).
    input_angle : float
        The absolute angle at A (from the arc A-D to the arc A-B, right-handed about A).
    b_slot, d_slot, e_slot, f_guide : float
        Arcs from B, D and E to the slot's pole and from F to the guide's pole.
    branch : {1, -1}
        The sign of det[B, D, slot]: which pole (of two) the slot has.
    branch2 : {1, -1}
        The sign of det[E, guide, F]: which of the two points of the guide at `ef` from E
        the ram's pin F is.
    frame_side, rocker_side : {1, -1}
        The signs of det[A, D, guide] and det[slot, D, E].
    name : str, optional

    Returns
    -------
    dict
        Links frame (0), crank (1, input A), block (2), rocker (3), rod (4), ram (5, output).

    Raises
    ------
    InputError
    """
    arcs = {"ad": ad, "ab": ab, "de": de, "ef": ef, "a_guide": a_guide, "d_guide": d_guide, "b_slot": b_slot,
            "d_slot": d_slot, "e_slot": e_slot, "f_guide": f_guide}
    _check(arcs, input_angle, {"branch": branch, "branch2": branch2, "frame_side": frame_side,
                               "rocker_side": rocker_side})
    kind, dims, at = "shaper", "arcs " + _arcs_text(arcs), f"input angle {deg(input_angle)} degrees"
    a, d = pivots(ad)
    guide = _triangle(kind, "frame", a, d, ("A", "D", "guide"), (ad, a_guide, d_guide), frame_side)
    b = swing(a, d, ab, input_angle)
    slot = meet(b, b_slot, d, d_slot, branch)
    if slot is None:
        raise closure_error(kind, dims, at, float(arc_length(b, d)), b_slot, d_slot, ("B-slot arc", "D-slot arc"))
    e = _triangle(kind, "rocker", slot, d, ("slot", "D", "E"), (d_slot, e_slot, de), rocker_side)
    f = meet(e, ef, guide, f_guide, branch2)
    if f is None:
        raise closure_error(kind, dims, at, float(arc_length(e, guide)), ef, f_guide, ("rod", "F-guide arc"))

    def pin(p: np.ndarray, pole: np.ndarray) -> np.ndarray:
        return unit(p - float(p @ pole) * pole)

    links = ["frame", "crank", "block", "rocker", "rod", "ram"]
    joints = [joint("A", ("frame", "crank"), a), joint("B", ("crank", "block"), b),
              joint("slot", ("rocker", "block"), slot, kind="slider", at=pin(b, slot)),
              joint("D", ("rocker", "frame"), d), joint("E", ("rocker", "rod"), e), joint("F", ("rod", "ram"), f),
              joint("guide", ("frame", "ram"), guide, kind="slider", at=pin(f, guide))]
    text = ("Spherical shaper made by `spherikin new shaper`. Paper link numbers (Fig. 6): frame = 0, crank = 1 "
            "(input, joint A), block = 2, rocker = 3 (the slotted rocker: joint D with the frame, slider 'slot' "
            "with the block), rod = 4, ram = 5 (output: slider 'guide' along a guide on the frame). Arcs (degrees): "
            f"{_arcs_text(arcs)}; input angle {deg(input_angle)}, branches {branch:+d} {branch2:+d}, sides "
            f"{frame_side:+d} {rocker_side:+d}.\n")
    return _file(name or "spherical shaper", text, "frame", links, joints, "ram")
