"""Near-degenerate mechanism files: valid, but close to meaningless, and said so.

A file can pass validation and still describe a mechanism that is degenerate, or
nearly so, or that is not quite what its author wrote. :func:`degeneracy_warnings` finds:

- **coincident axes** on one link: two joints of one link whose axes are within
  :data:`ANGLE_TOL` (1e-6 rad) of each other. The link's arc between them is zero: both
  joints turn about one line, so the link spins about it freely (an idle motion) and
  the great circle of the arc, which the poles and conditions use, is not determined;
- **antipodal axes** on one link: two joints of one link whose axes are within
  :data:`ANGLE_TOL` of opposite (an arc of 180 degrees). An axis is a line through the
  centre, so they too turn about one line, with the same consequences;
- **non-unit axes**: an ``axis`` written in the file whose length is more than
  :data:`LENGTH_TOL` (1e-6) off 1. Axes are normalised on loading, so the mechanism uses
  the direction only; a length far from 1 usually means a mistyped component. This is
  computed from the numbers as written, before normalisation.

Axes of joints on different links may coincide (the Agile Eye's home pose has each
platform axis on a base axis): that is not a degeneracy and is not reported.

:func:`warn_degenerate` issues each message as a :class:`spherikin.errors.SpecWarning`;
:func:`spherikin.spec.mechanism_from_dict` calls it for every mechanism it builds, and the
command line prints each warning once on stderr as ``warning: ...``.
"""

from __future__ import annotations

import math
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from .errors import SpecWarning
from .model import Mechanism

__all__ = ["ANGLE_TOL", "LENGTH_TOL", "degeneracy_warnings", "warn_degenerate"]

#: Two axes of one link closer than this (radians) to each other or to opposite are one line.
ANGLE_TOL = 1e-6

#: An axis in the file whose length differs from 1 by more than this is reported.
LENGTH_TOL = 1e-6

_PACKAGE = str(Path(__file__).resolve().parent)


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _non_unit(data: Any) -> list[str]:
    """Axes written in the file more than LENGTH_TOL off unit length."""
    joints = data.get("joints") if isinstance(data, dict) else None
    if not isinstance(joints, list):
        return []
    out = []
    for k, entry in enumerate(joints):
        axis = entry.get("axis") if isinstance(entry, dict) else None
        if not (isinstance(axis, list) and len(axis) == 3 and all(_is_number(c) for c in axis)):
            continue
        length = math.sqrt(math.fsum(float(c) * float(c) for c in axis))
        if not math.isfinite(length) or abs(length - 1.0) <= LENGTH_TOL:
            continue
        name = entry.get("name")
        who = f"joint {name!r}" if isinstance(name, str) else f"joint {k}"
        out.append(f"joints[{k}].axis: the axis of {who} has length {length:.9g}, {abs(length - 1.0):.2g} off "
                   f"unit length; it is normalised on loading (only its direction counts)")
    return out


def _angle(a: tuple[float, float, float], b: tuple[float, float, float]) -> float:
    """The angle between two unit vectors, accurate near 0 and near pi."""
    u, v = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return math.atan2(float(np.linalg.norm(np.cross(u, v))), float(u @ v))


def _coaxial(mech: Mechanism) -> list[str]:
    """Pairs of joints of one link whose axes are one line (coincident or antipodal)."""
    shared: dict[tuple[int, int], list[str]] = {}
    for link in mech.links:
        on = [k for k, j in enumerate(mech.joints) if link in j.links]
        for x, i in enumerate(on):
            for j in on[x + 1:]:
                shared.setdefault((i, j), []).append(link)
    out = []
    for (i, j), links in sorted(shared.items()):
        a, b = mech.joints[i], mech.joints[j]
        angle = _angle(a.axis, b.axis)
        of = f"link {links[0]!r}" if len(links) == 1 else "links " + " and ".join(repr(n) for n in links)
        where = f"joints[{i}] and joints[{j}]: joints {a.name!r} and {b.name!r} of {of}"
        if angle <= ANGLE_TOL:
            out.append(f"{where} have coincident axes ({angle:.2g} rad apart): the arc between them is zero, "
                       f"both turn about one line")
        elif math.pi - angle <= ANGLE_TOL:
            out.append(f"{where} have antipodal axes ({math.pi - angle:.2g} rad from opposite): the arc between "
                       f"them is a half turn, both turn about one line")
    return out


def degeneracy_warnings(data: Any, mech: Mechanism) -> list[str]:
    """What is nearly degenerate in a mechanism file, one message per problem.

    Parameters
    ----------
    data : object
        The file's data as parsed (before validation and normalisation), e.g. the
        mapping given to :func:`spherikin.spec.mechanism_from_dict`; only its
        ``joints[k].axis`` lists are read, and anything else in it is ignored.
    mech : Mechanism
        The mechanism built from it.

    Returns
    -------
    list of str
        Non-unit axes first, in file order, then coincident or antipodal axes of joints
        of one link, by joint index; each names the joints and where they are in the file
        (``joints[k]``). Empty for a clean file.

    Examples
    --------
    >>> from spherikin.spec import builtin_text, load_mechanism, parse_text
    >>> degeneracy_warnings(parse_text(builtin_text("four-bar"), "four-bar"), load_mechanism("four-bar"))
    []
    """
    return _non_unit(data) + _coaxial(mech)


def _caller_level() -> int:
    """The ``stacklevel`` that points a warning at the first caller outside spherikin."""
    level, frame = 1, sys._getframe(1)
    while frame is not None and frame.f_code.co_filename.startswith(_PACKAGE):
        frame = frame.f_back  # type: ignore[assignment]
        level += 1
    return level


def warn_degenerate(data: Any, mech: Mechanism, source: str | None = None) -> Mechanism:
    """Issue :func:`degeneracy_warnings` as :class:`~spherikin.errors.SpecWarning`\\ s.

    Parameters
    ----------
    data, mech
        As for :func:`degeneracy_warnings`.
    source : str, optional
        The file (or built-in) read; it starts each message, as in a
        :class:`~spherikin.errors.SpecError`.

    Returns
    -------
    Mechanism
        `mech`, unchanged.
    """
    for text in degeneracy_warnings(data, mech):
        warnings.warn(f"{source}: {text}" if source else text, SpecWarning, stacklevel=_caller_level())
    return mech
