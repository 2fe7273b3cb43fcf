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

It also holds the rules every file must satisfy beyond the schema, checked by
:mod:`spherikin.spec` before anything is built from the file (see "Limits" and "Names"
in ``docs/file-format.md``):

- **limits**: the file's size (:data:`MAX_FILE_BYTES`, checked before reading more),
  the YAML values after expanding aliases (:data:`MAX_NODES`, counted while parsing),
  the numbers of links and joints (:data:`MAX_LINKS`, :data:`MAX_JOINTS`, checked before
  validation, so before any matrix is allocated);
- **values**: only mappings, lists, strings, numbers, booleans and null
  (:func:`check_values`); a YAML set, timestamp or binary is refused where it stands,
  so that no result depends on the order of a set;
- **names**: what every output can hold (:func:`name_problem`): printable text of at
  most :data:`MAX_NAME_LENGTH` characters, joints named as NetCDF variables and not as a
  variable of the sweep and map files (:data:`RESERVED_NAMES`,
  :data:`RESERVED_PREFIXES`).
"""

from __future__ import annotations

import math
import re
import sys
import unicodedata
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from .errors import InputError, SpecWarning
from .model import Mechanism

__all__ = [
    "ANGLE_TOL",
    "LENGTH_TOL",
    "MAX_FILE_BYTES",
    "MAX_JOINTS",
    "MAX_LINKS",
    "MAX_NAME_LENGTH",
    "MAX_NODES",
    "RESERVED_NAMES",
    "RESERVED_PREFIXES",
    "check_arguments",
    "check_counts",
    "check_engine",
    "check_joint",
    "check_mechanism",
    "check_poses",
    "check_tol",
    "check_values",
    "degeneracy_warnings",
    "field_path",
    "kind_of",
    "listing",
    "name_problem",
    "warn_degenerate",
]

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


# ---------------------------------------------------------------------- limits
#: Largest mechanism file read, in bytes (1 MiB); at most one byte more is read to tell.
MAX_FILE_BYTES = 1 << 20
#: Most values (mappings, lists, scalars) in a YAML document once its aliases are expanded.
MAX_NODES = 200_000
#: Most links and joints of a mechanism (the loop equations are dense: 3 rows per loop,
#: a column per joint).
MAX_LINKS = 1000
MAX_JOINTS = 1500
#: Longest name (of a link, joint or the mechanism), in characters.
MAX_NAME_LENGTH = 64
#: Names of the variables and dimensions of the sweep, map and design files that no
#: joint may take (an input's name is a dimension of those files).
RESERVED_NAMES = frozenset({
    "ratio", "type", "paper_type", "assembled", "branch", "computed", "output_angle", "signed_I", "signed_II",
    "singular", "singular_type", "singular_conditions", "curve_point", "curve_id", "curve_type", "xyz", "input",
    "valid", "widest_free", "widest_free_ii", "samples",
})
#: Prefixes of the variables named after joints (``angle_B``, ``ratio_A1``, ...): a joint
#: named so could equal another joint's variable.
RESERVED_PREFIXES = ("ratio_", "measure_", "angle_", "transmission_", "signed_", "point_", "singular_", "curve_",
                     "type_")
#: A joint's name: a NetCDF variable name that the command line can also quote
#: (``--input NAME=...``, ``--param NAME.polar=...``).
JOINT_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*")

#: Listings in messages (``links are ...``) show at most this many names.
LISTED = 10


def listing(names: Any) -> str:
    """Names for a message as a list, the first :data:`LISTED` and how many more:
    ``['a', 'b']``, ``['a', ..., 'j', ... and 99,990 more]``."""
    names = [str(n) for n in names]
    shown = ", ".join(repr(n) for n in names[:LISTED])
    return f"[{shown}]" if len(names) <= LISTED else f"[{shown}, ... and {len(names) - LISTED:,} more]"


def kind_of(value: Any) -> str:
    """What a parsed value is, in the words of the file formats."""
    if value is None:
        return "nothing (an empty document)"
    if isinstance(value, bool):
        return f"a boolean ({value!r})"
    if isinstance(value, (int, float)):
        return f"a number ({value!r})"
    if isinstance(value, str):
        text = value if len(value) <= 40 else value[:37] + "..."
        return f"a string ({text!r})"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return _FOREIGN.get(type(value).__name__, type(value).__name__)


_FOREIGN = {"set": "a set (YAML !!set: it has no order)", "tuple": "a pair (YAML !!omap or !!pairs)",
            "bytes": "binary data (YAML !!binary)", "datetime": "a timestamp (YAML !!timestamp)",
            "date": "a date (YAML !!timestamp)"}


def field_path(loc: tuple[Any, ...]) -> str:
    """A field path: ``("joints", 2, "axis")`` is ``joints[2].axis``; a key that is not
    a plain name (empty, with a space, a control character, ``.`` or brackets) is
    written quoted in brackets, ``spherikin['\\n']``, so that the path is one line."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif isinstance(part, str) and _plain_key(part):
            out += ("." if out else "") + part
        else:
            out += f"[{part!r}]"
    return out


def _plain_key(key: str) -> bool:
    return bool(key) and key.isprintable() and not any(c.isspace() or c in ".[]" for c in key)


def check_values(data: Any) -> tuple[str, str] | None:
    """The first value of parsed file data that is not a mapping, list, string, number,
    boolean or null, or a string that is not text (a lone surrogate): (path, reason).

    None where every value is one of those.
    """
    stack: list[tuple[tuple[Any, ...], Any]] = [((), data)]
    while stack:
        loc, value = stack.pop()
        if isinstance(value, dict):
            for key in reversed(list(value)):
                if not isinstance(key, str) or not _is_text(key):
                    return field_path(loc), f"expected names as keys, got {kind_of(key)}"
                stack.append(((*loc, key), value[key]))
        elif isinstance(value, list):
            stack.extend(((*loc, k), v) for k, v in reversed(list(enumerate(value))))
        elif isinstance(value, str):
            if not _is_text(value):
                return field_path(loc), "expected text, got a string with a lone surrogate (not Unicode text)"
        elif value is not None and not isinstance(value, (bool, int, float)):
            return field_path(loc), f"expected a list, mapping, string or number, got {kind_of(value)}"
    return None


def _is_text(s: str) -> bool:
    try:
        s.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def check_counts(data: Any) -> tuple[str, str] | None:
    """Too many links or joints in parsed file data (before validation): (path, reason)."""
    if not isinstance(data, dict):
        return None
    for key, limit in (("links", MAX_LINKS), ("joints", MAX_JOINTS)):
        given = data.get(key)
        if isinstance(given, list) and len(given) > limit:
            return key, f"{len(given):,} {key}; a mechanism has at most {limit:,}"
    return None


def name_problem(name: str, kind: str) -> str | None:
    """Which rule a name breaks, or None.

    Parameters
    ----------
    name : str
    kind : {"joint", "link", "mechanism"}
        Joints are NetCDF variable names (:data:`JOINT_NAME`) and not the sweep files'
        own variables (:data:`RESERVED_NAMES`, :data:`RESERVED_PREFIXES`); links hold no
        comma (files list link names separated by commas); every name is printable text
        of at most :data:`MAX_NAME_LENGTH` characters.
    """
    for ch in name:
        if not ch.isprintable() and ch != " ":
            what = "a lone surrogate" if unicodedata.category(ch) == "Cs" else "the control character"
            return f"contains {what} U+{ord(ch):04X}; names are printable text"
    if len(name) > MAX_NAME_LENGTH:
        return f"{len(name)} characters long; names have at most {MAX_NAME_LENGTH}"
    if name != name.strip():
        return "starts or ends with a space"
    if kind == "link" and "," in name:
        return "contains a comma (files list link names separated by commas)"
    if kind == "joint":
        if not JOINT_NAME.fullmatch(name):
            return ("expected a joint name of ASCII letters, digits, '_' and '-', starting with a letter or '_' "
                    "(it names variables of the NetCDF files)")
        if name in RESERVED_NAMES or name.startswith(RESERVED_PREFIXES):
            return "is the name of a variable of the sweep and map files (or begins like one); choose another name"
    return None


class AliasBudget:
    """A mixin of a PyYAML loader (before its ``yaml.SafeLoader``) that counts the values
    of a document as if its aliases were expanded, while composing it.

    An alias counts every value of its anchor's node. Past :data:`MAX_NODES`, or at an
    alias inside its own anchor (a recursive structure), composing stops with a YAML
    error at the alias: a "billion laughs" file is refused at its first lines.
    """

    _count: int
    _sizes: dict[int, int]
    _open: list[Any]

    def compose_node(self, parent: Any, index: Any) -> Any:
        if not hasattr(self, "_count"):
            self._count, self._sizes, self._open = 0, {}, []
        event = self.peek_event()  # type: ignore[attr-defined]
        if isinstance(event, yaml.AliasEvent):
            if event.anchor in self._open:
                raise yaml.composer.ComposerError(None, None, f"the alias *{event.anchor} is inside its own anchor "
                                                  "(a recursive structure)", event.start_mark)
            target = self.anchors.get(event.anchor)  # type: ignore[attr-defined]
            self._count += _expanded(target, self._sizes) if target is not None else 1
        else:
            self._count += 1
        if self._count > MAX_NODES:
            raise yaml.composer.ComposerError(None, None, f"the document holds more than {MAX_NODES:,} values once "
                                              "its aliases are expanded, the limit", event.start_mark)
        anchor = getattr(event, "anchor", None) if not isinstance(event, yaml.AliasEvent) else None
        self._open.append(anchor)
        try:
            return super().compose_node(parent, index)  # type: ignore[misc]
        finally:
            self._open.pop()


def _expanded(node: yaml.Node, sizes: dict[int, int]) -> int:
    """The number of values of a composed node with its aliases expanded (memoised by node)."""
    if id(node) not in sizes:
        children: list[Any] = []
        if isinstance(node, yaml.SequenceNode):
            children = node.value
        elif isinstance(node, yaml.MappingNode):
            children = [n for pair in node.value for n in pair]
        sizes[id(node)] = 1 + sum(_expanded(c, sizes) for c in children)
    return sizes[id(node)]


# ---------------------------------------------------------------------- the public calls
def check_engine(engine: str) -> str:
    """`engine` if it is one of the analysis engines ("auto", "compiled", "numpy").

    Raises
    ------
    InputError
    """
    if engine not in ("auto", "compiled", "numpy"):
        raise InputError(f"expected 'auto', 'compiled' or 'numpy', got {engine!r}", "engine")
    return engine


def check_tol(tol: float) -> float:
    """`tol` if it is a positive finite number.

    Raises
    ------
    InputError
    """
    try:
        good = isinstance(tol, (int, float)) and not isinstance(tol, bool) and math.isfinite(tol) and tol > 0
    except OverflowError:  # an int beyond the floats
        good = False
    if not good:
        raise InputError(f"expected a positive number, got {tol!r}", "tol")
    return float(tol)


def check_mechanism(mech: Any, argument: str = "mech") -> Mechanism:
    """`mech` if it is a :class:`~spherikin.model.Mechanism`.

    Raises
    ------
    InputError
        Naming what was given instead (a file name: load it first).
    """
    if isinstance(mech, Mechanism):
        return mech
    hint = "; load it first: spherikin.load_mechanism(...)" if isinstance(mech, (str, Path)) else ""
    got = "None" if mech is None else kind_of(mech) if isinstance(mech, (str, int, float, list, dict)) \
        else f"an instance of {type(mech).__name__}"
    raise InputError(f"expected a Mechanism, got {got}{hint}", argument)


def check_joint(mech: Mechanism, name: Any, argument: str) -> str:
    """`name` if it is a joint of `mech`.

    Raises
    ------
    InputError
    """
    if not isinstance(name, str) or name not in mech.joint_index:
        raise InputError(f"not a joint of {mech.name or 'the mechanism'}; joints are "
                         f"{listing(j.name for j in mech.joints)}", argument, value=name)
    return name


def check_poses(mech: Mechanism, axes: Any, argument: str = "axes") -> NDArray[np.float64]:
    """Poses as a float array of shape (..., J, 3) (J the joints of `mech`).

    Raises
    ------
    InputError
        For values that are not numbers or another shape, saying the shape expected.
    """
    expected = f"(..., {len(mech.joints)}, 3)"
    try:
        out = np.asarray(axes, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"expected numbers of shape {expected}, got {str(exc).split(';')[0]}", argument) from None
    if out.ndim < 2 or out.shape[-2:] != (len(mech.joints), 3):
        raise InputError(f"expected poses of shape {expected} (a pose per row of {len(mech.joints)} axes), got shape "
                         f"{out.shape}", argument)
    return out


def check_arguments(mech: Any, tol: float, input_joint: Any = None, locked: Any = ()) -> Mechanism:
    """The checks of the analyses' entry points: :func:`check_mechanism`,
    :func:`check_tol`, and `input_joint` and `locked` (where given) joints of `mech`."""
    check_mechanism(mech)
    check_tol(tol)
    if input_joint is not None:
        check_joint(mech, input_joint, "input_joint")
    if isinstance(locked, str):
        raise InputError(f"expected a sequence of joint names, got {kind_of(locked)}", "locked")
    for name in locked:
        check_joint(mech, name, "locked")
    return mech
