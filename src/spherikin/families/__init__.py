"""Mechanism families: files from the dimensions designers use (arc lengths, cone angles).

Each function returns the file form (``spherikin: 1`` dict) of a mechanism of the family
at the requested pose; :func:`spherikin.spec.mechanism_from_dict` validates it. Angles
are radians here (the command line ``spherikin new FAMILY`` takes degrees).

The mechanisms are placed around C = (1, 0, 0), the point of tangency of the reference
plane x = 1, so that they are drawn well on the plane.

Arc lengths are the angles between the joint axes a link carries: a four-bar's *ground*
arc is the angle between its pivots A and D, its *crank* the angle A-B, its *coupler*
B-C and its *rocker* C-D. Input angles are the absolute joint angles of the inputs
(:mod:`spherikin.assembly`): the input angle at A is the angle from the arc A-D to the
arc A-B, right-handed about A. The joints are written in an order that makes the
absolute-angle rule pick those arcs.

- :mod:`.single`: :func:`four_bar`, :func:`slider_crank`, :func:`five_r`;
- :mod:`.six`: :func:`watt`, :func:`stephenson`, :func:`shaper`;
- :mod:`.parallel`: :func:`three_rrr`, :func:`agile_eye`, :func:`three_rrp` (home poses);
- :mod:`.text`: :func:`dump_text`.

Examples
--------
>>> import math
>>> from spherikin.spec import mechanism_from_dict
>>> mech = mechanism_from_dict(four_bar(*(math.radians(d) for d in (60, 20, 70, 50, 90))))
>>> mech.links
('ground', 'crank', 'coupler', 'rocker')
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ._common import ARC_MARGIN
    from .parallel import AGILE_EYE_CONE, agile_eye, three_rrp, three_rrr
    from .single import five_r, four_bar, slider_crank
    from .six import shaper, stephenson, watt
    from .text import dump_text

#: Where each name lives; the modules are imported at the first use of one of their
#: names, so that ``spherikin new --help`` lists the families without the numerics.
_WHERE = {
    "ARC_MARGIN": "_common", "AGILE_EYE_CONE": "parallel", "agile_eye": "parallel", "three_rrp": "parallel",
    "three_rrr": "parallel", "five_r": "single", "four_bar": "single", "slider_crank": "single",
    "shaper": "six", "stephenson": "six", "watt": "six", "dump_text": "text",
}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        import importlib

        value = getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = [
    "AGILE_EYE_CONE",
    "ARC_MARGIN",
    "FAMILIES",
    "agile_eye",
    "dump_text",
    "five_r",
    "four_bar",
    "shaper",
    "slider_crank",
    "stephenson",
    "three_rrp",
    "three_rrr",
    "watt",
]

#: The families of ``spherikin new``, one per topology of the built-ins.
FAMILIES = ("four-bar", "slider-crank", "5r", "3-rrr", "watt", "stephenson", "shaper", "3-rrp")
