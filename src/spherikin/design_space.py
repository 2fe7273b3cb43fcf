"""A family of ``spherikin new`` as a design space: its dimensions, their defaults, and the
texts that vary (``NAME=START:STOP:STEP``, ``NAME=LO:HI``) or hold them (``NAME=DEG``).

The dimensions are the float arguments of the family's function in
:mod:`spherikin.families` (the options of ``spherikin new FAMILY``; a dash may stand for an
underscore), the signs its ``branch``/``*_side`` arguments. Used by
:mod:`spherikin.design_dims`.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Sequence
from itertools import product
from typing import Any

from .errors import InputError
from .sweeps import Axis

#: The family functions of :mod:`spherikin.families`, by family name.
FUNCTIONS = {"four-bar": "four_bar", "slider-crank": "slider_crank", "5r": "five_r", "3-rrr": "three_rrr",
             "watt": "watt", "stephenson": "stephenson", "shaper": "shaper", "3-rrp": "three_rrp"}
#: The sign options of the families (given as +1 or -1, never varied).
SIGNS = ("branch", "branch2", "ground_side", "rocker_side", "coupler_side", "frame_side")
#: Defaults (degrees) of the dimensions a family's function requires; a family not
#: listed here needs every required dimension varied or given.
DEFAULTS: dict[str, dict[str, float]] = {
    "four-bar": {"ground": 60.0, "crank": 20.0, "coupler": 55.0, "rocker": 45.0},
    "slider-crank": {"ground": 60.0, "crank": 25.0, "coupler": 60.0},
    "5r": {"ground": 60.0, "proximal1": 45.0, "distal1": 60.0, "distal2": 60.0, "proximal2": 45.0},
    "3-rrr": {"proximal": 90.0, "distal": 90.0, "base_cone": math.degrees(math.acos(1 / math.sqrt(3))),
              "platform_cone": math.degrees(math.acos(1 / math.sqrt(3)))},
    "3-rrp": {"proximal": 45.0, "base_cone": 40.0, "platform_cone": 40.0},
}


def family_name(text: str) -> str | None:
    """The family `text` names (case-insensitive), or None."""
    key = text.strip().lower()
    return key if key in FUNCTIONS else None


def family_function(family: str) -> Callable[..., dict[str, Any]]:
    from . import families

    return getattr(families, FUNCTIONS[family])  # type: ignore[no-any-return]


def dimensions(family: str) -> tuple[str, ...]:
    """The dimensions of a family, in its function's order (the input angles included)."""
    sig = inspect.signature(family_function(family))
    return tuple(n for n in sig.parameters if n not in SIGNS and n != "name")


def pose_dimensions(family: str) -> tuple[str, ...]:
    """The dimensions that fix only the file pose: the input angles."""
    return tuple(n for n in dimensions(family) if n.startswith("input_angle"))


def _key(family: str, text: str, argument: str) -> str:
    name = text.strip().replace("-", "_")
    known = dimensions(family) + tuple(s for s in SIGNS if s in inspect.signature(family_function(family)).parameters)
    if name not in known:
        raise InputError(f"{family} has no dimension {text.strip()!r}; its dimensions are "
                         f"{', '.join(n.replace('_', '-') for n in dimensions(family))}", argument, value=text)
    return name


def _number(text: str, what: str, argument: str, value: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise InputError(f"{what} must be a number of degrees, got {text.strip()!r}", argument, value=value) from None
    if not math.isfinite(x):
        raise InputError(f"{what} must be finite", argument, value=value)
    return x


def parse_dim(family: str, text: str, bounds: bool = False) -> Axis | tuple[str, float, float]:
    """``NAME=START:STOP:STEP`` (a grid; `bounds`: ``NAME=LO:HI``), degrees.

    Returns
    -------
    Axis (named by the dimension) or, with `bounds`, (name, lo, hi)

    Raises
    ------
    InputError
        Argument ``"dim"``, the text as value.
    """
    name, sep, rng = text.partition("=")
    parts = rng.split(":")
    want = 2 if bounds else 3
    form = "NAME=LO:HI" if bounds else "NAME=START:STOP:STEP"
    if not sep or len(parts) != want:
        raise InputError(f"expected {form} in degrees", "dim", value=text)
    key = _key(family, name, "dim")
    if key in SIGNS:
        raise InputError(f"{key} is a sign (+1 or -1): give it with --set, not vary it", "dim", value=text)
    vals = [_number(p, "each bound", "dim", text) for p in parts]
    if vals[1] < vals[0] or (not bounds and vals[2] <= 0):
        raise InputError("expected START <= STOP and STEP > 0" if not bounds else "expected LO < HI", "dim",
                         value=text)
    if bounds:
        if vals[1] == vals[0]:
            raise InputError("expected LO < HI", "dim", value=text)
        return key, vals[0], vals[1]
    if (vals[1] - vals[0]) / vals[2] > 100_000:
        raise InputError("more than 100,000 values", "dim", value=text)
    return Axis(key, vals[0], vals[1], vals[2])


def parse_set(family: str, items: Sequence[str] | None) -> dict[str, float]:
    """``NAME=DEG`` for dimensions held at a value (signs: ``NAME=+1`` or ``-1``)."""
    out: dict[str, float] = {}
    for text in items or ():
        name, sep, value = text.partition("=")
        if not sep:
            raise InputError("expected NAME=DEG", "set", value=text)
        key = _key(family, name, "set")
        x = _number(value, "the value", "set", text)
        if key in SIGNS and x not in (1.0, -1.0):
            raise InputError(f"{key} is a sign: expected +1 or -1", "set", value=text)
        out[key] = x
    return out


def pose_candidates(count: int, start: Sequence[float] = ()) -> list[tuple[float, ...]]:
    """The input angles (degrees) tried in turn for a design's file pose: `start`
    first, then every multiple of 10 degrees (one input), 20 (two) or 45 (more)."""
    step = 10.0 if count == 1 else 20.0 if count == 2 else 45.0
    grid = [k * step for k in range(round(360.0 / step))]
    out = [tuple(start)] if len(start) == count and count else []
    return out + [c for c in product(grid, repeat=count) if c not in out]


__all__ = ["DEFAULTS", "FUNCTIONS", "SIGNS", "dimensions", "family_function", "family_name", "parse_dim",
           "parse_set", "pose_candidates", "pose_dimensions"]
