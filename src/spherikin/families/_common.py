"""Helpers of the mechanism families: argument checks, placements, dyads, joints, errors."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import InputError
from ..geometry import circle_intersection, triple_product

#: Arcs closer than this to 0 or 180 degrees (radians) are rejected: the link degenerates.
ARC_MARGIN = 1e-6

def deg(x: float) -> str:
    return f"{math.degrees(x):.6g}"


def check_arc(name: str, value: float, upper: float = math.pi) -> None:
    if not math.isfinite(value) or not (ARC_MARGIN < value < upper - ARC_MARGIN):
        raise InputError(
            f"expected an arc strictly between 0 and {math.degrees(upper):g} degrees, "
            f"got {math.degrees(value) if math.isfinite(value) else value:g}", name
        )


def check_angle(name: str, value: float) -> None:
    if not math.isfinite(value):
        raise InputError(f"expected a finite angle, got {value}", name)


def check_branch(branch: int, name: str = "branch") -> None:
    if branch not in (1, -1):
        raise InputError(f"expected +1 or -1, got {branch}", name)


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def meet(p: np.ndarray, arc_p: float, q: np.ndarray, arc_q: float, branch: int) -> np.ndarray | None:
    """A unit point at `arc_p` from p and `arc_q` from q, on the side `branch` (+1 / -1) of
    p x q (:func:`spherikin.geometry.circle_intersection`); None where the circles do not meet.

    Returns
    -------
    ndarray, shape (3,), or None
    """
    m, _ = circle_intersection(p, q, math.cos(arc_p), math.cos(arc_q), float(branch), atol=1e-14)
    return None if np.isnan(m[0]) else m


def meet_open(p: np.ndarray, arc_p: float, q: np.ndarray, arc_q: float, far_from: np.ndarray,
               branch: int) -> np.ndarray | None:
    """Like :func:`meet`; branch +1 takes the solution on the other side of the great
    circle p-q from `far_from` (the open, convex assembly), -1 the same side (crossed)."""
    side = float(triple_product(p, q, far_from))
    return meet(p, arc_p, q, arc_q, branch * (-1 if side > 0 else 1))


def joint(name: str, links: tuple[str, str], axis: np.ndarray, kind: str = "revolute",
           at: np.ndarray | None = None) -> dict[str, Any]:
    out: dict[str, Any] = {"name": name, "type": kind, "links": list(links), "axis": [float(c) for c in axis]}
    if at is not None:
        out["at"] = [float(c) for c in at]
    return out


def pivots(arc: float) -> tuple[np.ndarray, np.ndarray]:
    """The frame's first two joints `arc` apart, symmetric about (1, 0, 0) in the plane z = 0."""
    return (np.array([math.cos(arc / 2), -math.sin(arc / 2), 0.0]),
            np.array([math.cos(arc / 2), math.sin(arc / 2), 0.0]))


def closure_error(kind: str, dims: str, where: str, span: float, arc_p: float, arc_q: float,
                   names: tuple[str, str]) -> InputError:
    return InputError(
        f"a {kind} with {dims} cannot close at {where}: the {names[0]} ({deg(arc_p)}) and the {names[1]} "
        f"({deg(arc_q)}) cannot reach across the {deg(span)} degrees between their other joints "
        f"(they close only where |{names[0]} - {names[1]}| <= span <= {names[0]} + {names[1]}, "
        f"and {names[0]} + {names[1]} + span <= 360); try another input angle or the other arcs"
    )


