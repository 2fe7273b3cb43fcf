"""The mechanism file format (``spherikin: 1``): load, validate, dump; built-in mechanisms.

Files are YAML or JSON with one schema (described in the repository's
``docs/file-format.md``). YAML is read with safe loading only: nothing in a file is
executed. Every invalid file raises one :class:`~spherikin.errors.SpecError` naming the
file, the field path and the reason.

Examples
--------
>>> mech = load_mechanism("four-bar")
>>> mech.links
('ground', 'crank', 'coupler', 'rocker')
"""

from __future__ import annotations

import difflib
import json
import math
import re
import types
import typing
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, Strict, ValidationError, field_validator
from pydantic.functional_validators import AfterValidator

from .assembly import assemble
from .checks import (
    MAX_FILE_BYTES,
    AliasBudget,
    check_counts,
    check_values,
    field_path,
    kind_of,
    listing,
    name_problem,
    warn_degenerate,
)
from .errors import SpecError
from .model import Joint, Mechanism, Output, build_topology, unit_tuple

FORMAT_VERSION = 1
#: Largest accepted magnitude of an axis component (guards against overflow).
MAX_COMPONENT = 1e100
#: Shortest accepted axis (relative to nothing: axes are directions, but a zero vector is not).
MIN_AXIS_NORM = 1e-12

#: A number: an int or a float, never a bool or a string (pydantic's strict float).
Number = Annotated[float, Strict()]
Vector3 = Annotated[list[Number], Field(min_length=3, max_length=3)]


def _direction(v: list[float]) -> list[float]:
    if not all(math.isfinite(c) for c in v):
        raise ValueError(f"expected finite numbers, got {v}")
    if any(abs(c) > MAX_COMPONENT for c in v):
        raise ValueError(f"expected components of magnitude <= {MAX_COMPONENT:g}, got {v}")
    if math.sqrt(sum(c * c for c in v)) <= MIN_AXIS_NORM:
        raise ValueError(f"expected a non-zero vector, got {v}")
    return v


def _check(ok: Callable[[Any], bool], expected: str) -> AfterValidator:
    def check(v: Any) -> Any:
        if not ok(v):  # NaN fails every comparison
            raise ValueError(f"expected {expected}, got {v}")
        return v

    return AfterValidator(check)


#: A sign (+1 or -1), an angle and an arc in degrees, a direction (a finite non-zero vector).
Sign = Annotated[int, Strict(), _check(lambda v: v in (1, -1), "+1 or -1")]
Degrees = Annotated[float, Strict(), _check(math.isfinite, "a finite number of degrees")]
Arc = Annotated[float, Strict(), _check(lambda v: 0 <= v <= 180, "an arc from 0 to 180 degrees")]
Direction = Annotated[Vector3, AfterValidator(_direction)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=False)


class JointSpec(_Strict):
    name: str = Field(min_length=1)
    type: Literal["revolute", "slider"]
    links: Annotated[list[str], Field(min_length=2, max_length=2)]
    axis: Vector3 | None = None  # required unless the file gives dimensions
    at: Vector3 | None = None

    @field_validator("axis", "at")
    @classmethod
    def _finite_nonzero(cls, v: list[float] | None) -> list[float] | None:
        return v if v is None else _direction(v)


class InputSpec(_Strict):
    joint: str = Field(min_length=1)


class OutputSpec(_Strict):
    link: str = Field(min_length=1)
    reference: str = Field(min_length=1)
    point: str | None = Field(default=None, min_length=1)


class DimensionsSpec(_Strict):
    """Dimensions instead of axes (:mod:`spherikin.assembly`); degrees."""

    arcs: dict[str, dict[str, Arc]]
    angles: dict[str, Degrees] = Field(default_factory=dict)
    branches: dict[str, Sign] = Field(default_factory=dict)
    sides: dict[str, Sign | list[Sign]] = Field(default_factory=dict)
    guesses: dict[str, Degrees] = Field(default_factory=dict)
    placement: dict[str, Direction] = Field(default_factory=dict)


class MechanismSpec(_Strict):
    spherikin: int
    name: str = ""
    description: str = ""
    frame: str = Field(min_length=1)
    links: Annotated[list[Annotated[str, Field(min_length=1)]], Field(min_length=2)]
    joints: Annotated[list[JointSpec], Field(min_length=1)]
    inputs: list[InputSpec]
    output: OutputSpec
    dimensions: DimensionsSpec | None = None


def _model_at(loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The schema model of the mapping at a field path (``("joints", 3)`` -> JointSpec)."""
    model: type[BaseModel] = MechanismSpec
    annotation: Any = None
    for part in loc:
        if isinstance(part, int):
            if annotation is None:
                return None
            continue
        field = model.model_fields.get(str(part))
        if field is None:
            return None
        annotation = field.annotation
        found = _model_in(annotation)
        if found is None:
            return None
        model = found
    return model


def _model_in(annotation: Any) -> type[BaseModel] | None:
    """The model a field's annotation holds, through lists, optionals and Annotated."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    origin = typing.get_origin(annotation)
    if origin is None:
        return None
    args = typing.get_args(annotation)
    if origin is typing.Annotated:
        args = args[:1]
    elif origin not in (list, typing.Union, types.UnionType):
        return None
    for arg in args:
        found = _model_in(arg)
        if found is not None:
            return found
    return None


def _meant(loc: tuple[Any, ...]) -> str | None:
    """The known field that an unknown one at `loc` is spelt like, if any."""
    key = loc[-1] if loc else None
    model = _model_at(loc[:-1])
    if not isinstance(key, str) or model is None:
        return None
    close = difflib.get_close_matches(key, list(model.model_fields), n=1)
    return close[0] if close else None


def _unknown_field(loc: tuple[Any, ...]) -> str:
    """``unknown field``, and where a known field is spelt alike, which one was meant."""
    meant = _meant(loc)
    return "unknown field" if meant is None else f"unknown field {loc[-1]!r}; did you mean {meant!r}?"


def _loc(err: Any) -> tuple[Any, ...]:
    return tuple(p for p in err["loc"] if not (isinstance(p, str) and p in {"function-after"}))


def _first_error(exc: ValidationError) -> SpecError:
    errors = exc.errors(include_url=False)
    err = errors[0]
    loc = _loc(err)
    if err["type"] == "missing":
        # A misspelt key makes the field it meant missing (reported first): name the
        # misspelling instead, with the field it is spelt like.
        for other in errors:
            where = _loc(other)
            if other["type"] == "extra_forbidden" and where[:-1] == loc[:-1] and _meant(where) == loc[-1]:
                err, loc = other, where
                break
    msg = err["msg"]
    if err["type"] == "value_error":
        # Our own validators: the message already says what was got.
        msg = msg.removeprefix("Value error, ")
    elif err["type"] == "extra_forbidden":
        msg = _unknown_field(loc)
    elif err["type"] == "missing":
        msg = "required field is missing"
    else:
        got = err.get("input")
        text = repr(got)
        if len(text) > 60:
            text = text[:57] + "..."
        # in the words of the file: "a valid dictionary", not "or instance of InputSpec"
        msg = f"{re.sub(r' or instance of [A-Za-z]+', '', msg)} (got {text})"
    return SpecError(msg, field_path(loc))


def mechanism_from_dict(data: Any, source: str | None = None) -> Mechanism:
    """Validate parsed file data and build a :class:`Mechanism`; a file that gives
    ``dimensions`` instead of axes is assembled (:func:`spherikin.assembly.assemble`).

    Raises
    ------
    SpecError
        The first problem found, with its field path.
    """
    try:
        mech = _build(data)
    except SpecError as exc:
        raise exc.with_source(source) if source else exc
    return warn_degenerate(data, mech, source)  # SpecWarnings: near-degenerate input


def _build(data: Any) -> Mechanism:
    if not isinstance(data, dict):
        raise SpecError(f"expected a mapping at the top level, got {kind_of(data)}")
    for problem in (check_values(data), check_counts(data)):  # before validation: no set, no huge list
        if problem is not None:
            raise SpecError(problem[1], problem[0])
    if "spherikin" not in data:
        raise SpecError("required field is missing (the format version, 1)", "spherikin")
    version = data["spherikin"]
    if isinstance(version, bool) or version != FORMAT_VERSION:
        raise SpecError(f"unsupported format version {version!r}; expected {FORMAT_VERSION}", "spherikin")
    try:
        spec = MechanismSpec.model_validate(data)
    except ValidationError as exc:
        raise _first_error(exc) from None
    _check_axes_given(spec)

    links = spec.links
    _check_names(spec)
    seen: dict[str, int] = {}
    for k, name in enumerate(links):
        if name in seen:
            raise SpecError(f"duplicate link name {name!r} (also links[{seen[name]}])", f"links[{k}]")
        seen[name] = k
    if spec.frame not in seen:
        raise SpecError(f"unknown link {spec.frame!r}; links are {listing(links)}", "frame")
    joint_names: dict[str, int] = {}
    pairs: list[tuple[str, str]] = []
    for k, js in enumerate(spec.joints):
        where = f"joints[{k}]"
        if js.name in joint_names:
            raise SpecError(f"duplicate joint name {js.name!r} (also joints[{joint_names[js.name]}])", f"{where}.name")
        joint_names[js.name] = k
        for m, ln in enumerate(js.links):
            if ln not in seen:
                raise SpecError(f"unknown link {ln!r}; links are {listing(links)}", f"{where}.links[{m}]")
        if js.links[0] == js.links[1]:
            raise SpecError(f"joint joins link {js.links[0]!r} to itself", f"{where}.links")
        if js.at is not None and js.type != "slider":
            raise SpecError("'at' is only for slider joints", f"{where}.at")
        pairs.append((js.links[0], js.links[1]))

    # connectivity
    adjacency: dict[str, set[str]] = {name: set() for name in links}
    for a, b in pairs:
        adjacency[a].add(b)
        adjacency[b].add(a)
    reached = {spec.frame}
    stack = [spec.frame]
    while stack:
        for nxt in adjacency[stack.pop()]:
            if nxt not in reached:
                reached.add(nxt)
                stack.append(nxt)
    missing = [name for name in links if name not in reached]
    if missing:
        k = links.index(missing[0])
        raise SpecError(
            f"link {missing[0]!r} is not connected to the frame {spec.frame!r} by joints", f"links[{k}]"
        )

    inputs: list[str] = []
    for k, inp in enumerate(spec.inputs):
        if inp.joint not in joint_names:
            raise SpecError(f"input is not a joint: {inp.joint!r}; joints are {listing(joint_names)}", f"inputs[{k}].joint")
        if inp.joint in inputs:
            raise SpecError(f"joint {inp.joint!r} is an input twice", f"inputs[{k}].joint")
        inputs.append(inp.joint)

    for key in ("link", "reference"):
        name = getattr(spec.output, key)
        if name not in seen:
            raise SpecError(f"unknown link {name!r}; links are {listing(links)}", f"output.{key}")
    if spec.output.link == spec.output.reference:
        raise SpecError(
            f"the output link {spec.output.link!r} is its own reference; choose another reference link",
            "output.reference",
        )

    point = spec.output.point
    if point is not None:
        if point not in joint_names:
            raise SpecError(f"unknown joint {point!r}; joints are {listing(joint_names)}", "output.point")
        if spec.output.link not in pairs[joint_names[point]]:
            raise SpecError(
                f"joint {point!r} is not on the output link {spec.output.link!r}", "output.point"
            )

    tree = set(build_topology(spec.frame, tuple(links), tuple(pairs), tuple(joint_names[n] for n in inputs)).tree)
    for k, name in enumerate(inputs):
        if joint_names[name] not in tree:
            raise SpecError("the input joints close a loop among themselves; they cannot all be driven", f"inputs[{k}]")
    dof = 3 * (len(links) - 1) - 2 * len(pairs)
    if dof < 1:
        raise SpecError(
            f"the mechanism has spherical Gruebler mobility {dof} (3 (L - 1) - 2 J with L = {len(links)}, "
            f"J = {len(pairs)}); a mechanism needs at least 1",
            "joints",
        )
    if len(inputs) != dof:
        raise SpecError(f"expected {dof} input(s) for a mechanism of mobility {dof}, got {len(inputs)}", "inputs")

    axes, ats = _pose(spec, inputs)
    joints = tuple(Joint(js.name, js.type, pair, axis, at)  # type: ignore[arg-type]
                   for js, pair, axis, at in zip(spec.joints, pairs, axes, ats))
    return Mechanism(name=spec.name, description=spec.description, frame=spec.frame, links=tuple(links),
                     joints=joints, inputs=tuple(inputs), output=Output(spec.output.link, spec.output.reference, point))


def _check_names(spec: MechanismSpec) -> None:
    """Every name is one that every output can hold (:func:`spherikin.checks.name_problem`)."""
    named = [("name", spec.name, "mechanism"), ("frame", spec.frame, "link")]
    named += [(f"links[{k}]", n, "link") for k, n in enumerate(spec.links)]
    named += [(f"joints[{k}].name", js.name, "joint") for k, js in enumerate(spec.joints)]
    for where, name, kind in named:
        problem = name_problem(name, kind) if name else None
        if problem is not None:
            raise SpecError(f"{kind} name {name if len(name) <= 40 else name[:37] + '...'!r}: {problem}", where)


def _check_axes_given(spec: MechanismSpec) -> None:
    """Every joint has an axis, or the file has dimensions and no joint has one."""
    for k, js in enumerate(spec.joints):
        if spec.dimensions is None and js.axis is None:
            raise SpecError("required field is missing", f"joints[{k}].axis")
        if spec.dimensions is not None and js.axis is not None:
            raise SpecError("a file with dimensions gives no axes (they are assembled from the dimensions); remove "
                            "the axis, or the dimensions", f"joints[{k}].axis")
        if spec.dimensions is not None and js.at is not None:
            raise SpecError("a file with dimensions gives no 'at' (a slider's block pin is assembled: the block's "
                            "first other joint, brought onto the guide)", f"joints[{k}].at")


Vec = tuple[float, float, float]


def _pose(spec: MechanismSpec, inputs: list[str]) -> tuple[list[Vec], list[Vec | None]]:
    """The joints' axes and slider points: as written, or assembled from the dimensions."""
    if spec.dimensions is None:
        return ([unit_tuple(js.axis) for js in spec.joints if js.axis is not None],
                [None if js.at is None else unit_tuple(js.at) for js in spec.joints])
    done = assemble(spec.frame, spec.links, [(js.name, js.type, (js.links[0], js.links[1])) for js in spec.joints],
                    inputs, spec.dimensions.model_dump())
    return ([unit_tuple(a.tolist()) for a in done.axes], [None if p is None else unit_tuple(p.tolist()) for p in done.at])


def mechanism_as_dict(mech: Mechanism) -> dict[str, Any]:
    """The file form of a mechanism; :func:`mechanism_from_dict` of it gives it back."""
    out: dict[str, Any] = {"spherikin": FORMAT_VERSION}
    if mech.name:
        out["name"] = mech.name
    if mech.description:
        out["description"] = mech.description
    out["frame"] = mech.frame
    out["links"] = list(mech.links)
    joints = []
    for j in mech.joints:
        d: dict[str, Any] = {"name": j.name, "type": j.type, "links": list(j.links), "axis": list(j.axis)}
        if j.at is not None:
            d["at"] = list(j.at)
        joints.append(d)
    out["joints"] = joints
    out["inputs"] = [{"joint": name} for name in mech.inputs]
    out["output"] = {"link": mech.output.link, "reference": mech.output.reference}
    if mech.output.point is not None:
        out["output"]["point"] = mech.output.point
    return out


# ---------------------------------------------------------------------- files
class _SafeLoader(AliasBudget, yaml.SafeLoader):
    """PyYAML's safe loader (no tags that construct Python objects), made stricter:

    - a mapping with the same key twice is an error (the YAML spec forbids it; PyYAML
      would silently keep the last value);
    - floats in exponent form without a dot (``1e-3``, ``2E5``), which YAML 1.2 reads as
      numbers but PyYAML's YAML 1.1 rules read as strings, are numbers;
    - aliases are counted as if expanded (:class:`~spherikin.checks.AliasBudget`);
    - a value that its explicit tag cannot construct (``!!float ''``, ``!!bool x``,
      ``!!timestamp x``, where PyYAML's constructors fail with IndexError, KeyError or
      AttributeError) is a YAML error at the value's line.
    """

    def construct_object(self, node: yaml.Node, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep)  # type: ignore[arg-type]
        except (IndexError, KeyError, AttributeError, TypeError):
            value = node.value if isinstance(node, yaml.ScalarNode) else node.id
            raise yaml.constructor.ConstructorError(
                None, None, f"cannot read {value!r} as the tag {node.tag!r}", node.start_mark
            ) from None

    def construct_mapping(self, node: yaml.Node, deep: bool = False) -> dict[Any, Any]:
        if isinstance(node, yaml.MappingNode):
            seen: set[Any] = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge" or not isinstance(key_node, yaml.ScalarNode):
                    continue
                key = self.construct_object(key_node)
                try:
                    hash(key)
                except TypeError:  # an unhashable key: the base class reports it with its line
                    continue
                if key in seen:
                    raise yaml.constructor.ConstructorError(
                        "while constructing a mapping", node.start_mark, f"duplicate key {key!r}", key_node.start_mark
                    )
                seen.add(key)
        return super().construct_mapping(node, deep)  # type: ignore[arg-type]


_SafeLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


class _DuplicateKey(ValueError):
    pass


def _no_duplicate_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(key)
        out[key] = value
    return out


def parse_text(text: str, source: str, suffix: str = "") -> Any:
    """Parse YAML or JSON text (safe loading only: nothing in the text is executed).

    A ``.json`` suffix selects JSON; anything else is read as YAML (a superset of JSON).
    A mapping with the same key twice is an error in both.

    Raises
    ------
    SpecError
        On a syntax error, with the line where it was found.
    """
    if suffix.lower() == ".json":
        try:
            return json.loads(text, object_pairs_hook=_no_duplicate_keys)
        except json.JSONDecodeError as exc:
            raise SpecError(f"invalid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}", source=source) from None
        except _DuplicateKey as exc:
            raise SpecError(f"invalid JSON: duplicate key {exc.args[0]!r}", source=source) from None
        except RecursionError:
            raise SpecError("invalid JSON: nested too deeply", source=source) from None
        except ValueError as exc:  # e.g. an integer with more digits than Python converts
            raise SpecError(f"invalid JSON: {str(exc).split(';')[0]}", source=source) from None
    try:
        return yaml.load(text, Loader=_SafeLoader)  # a safe loader: no Python tags
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = exc.problem or str(exc)
        if exc.context and problem.startswith("but "):  # "expected ..., but found ..."
            problem = f"{exc.context}, {problem}"
        raise SpecError(f"invalid YAML: {problem}{where}", source=source) from None
    except yaml.reader.ReaderError as exc:  # a character YAML does not allow
        char = exc.character if isinstance(exc.character, str) else chr(exc.character)
        line = text.count("\n", 0, exc.position) + 1
        column = exc.position - (text.rfind("\n", 0, exc.position) + 1) + 1
        raise SpecError(
            f"invalid YAML: unacceptable character {char!r} (#x{ord(char):04x}) at line {line}, column {column}: "
            f"{exc.reason}",
            source=source,
        ) from None
    except yaml.YAMLError as exc:
        raise SpecError(f"invalid YAML: {' '.join(str(exc).split())}", source=source) from None
    except RecursionError:
        raise SpecError("invalid YAML: nested too deeply", source=source) from None
    except (ValueError, OverflowError) as exc:  # e.g. an integer with more digits than Python converts
        raise SpecError(f"invalid YAML: {str(exc).split(';')[0]}", source=source) from None


def load_file(path: str | Path) -> Mechanism:
    """Load and validate a mechanism file (YAML or JSON).

    Raises
    ------
    SpecError
        If the file is missing, unreadable, not text, or invalid.
    """
    p = Path(path)
    source = str(path)
    if p.is_dir():
        raise SpecError("is a directory, expected a mechanism file", source=source)
    if not p.exists():
        raise SpecError("no such file", source=source)
    try:
        with p.open("rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)  # no more: /dev/zero or a huge file is refused unread
    except OSError as exc:
        raise SpecError(f"cannot read: {exc.strerror}", source=source) from None
    return load_text(raw, source, p.suffix)


def load_text(raw: bytes | str, source: str, suffix: str = "") -> Mechanism:
    """Validate a mechanism from the bytes or text of a file."""
    if len(raw) > MAX_FILE_BYTES:
        raise SpecError(f"larger than {MAX_FILE_BYTES:,} bytes, the limit of a mechanism file", source=source)
    if isinstance(raw, bytes):
        if b"\x00" in raw:
            raise SpecError("not a text file (binary data)", source=source)
        try:
            text = raw.decode("utf-8-sig")  # a leading byte-order mark is dropped
        except UnicodeDecodeError as exc:
            raise SpecError(f"not UTF-8 text (bad byte at offset {exc.start})", source=source) from None
    else:
        text = raw.removeprefix("\ufeff")
    if not text.strip():
        raise SpecError("the file is empty", source=source)
    data = parse_text(text, source, suffix)
    return mechanism_from_dict(data, source)


def builtin_names() -> list[str]:
    """Names of the built-in mechanisms, sorted."""
    root = resources.files("spherikin") / "mechanisms"
    return sorted(p.name[: -len(".yaml")] for p in root.iterdir() if p.name.endswith(".yaml"))


def builtin_text(name: str) -> str:
    """The file text of a built-in mechanism.

    Raises
    ------
    SpecError
        If there is no built-in of that name.
    """
    if name not in builtin_names():
        raise SpecError(f"no such file or built-in mechanism; built-ins are {', '.join(builtin_names())}", source=name)
    return (resources.files("spherikin") / "mechanisms" / f"{name}.yaml").read_text(encoding="utf-8")


def load_mechanism(name_or_path: str | Path) -> Mechanism:
    """A mechanism from a file path or the name of a built-in.

    A path that exists is read as a file; otherwise the name is looked up among the
    built-ins (:func:`builtin_names`).

    Raises
    ------
    SpecError
    """
    if not str(name_or_path).strip():
        raise SpecError("expected a mechanism file or the name of a built-in, got an empty name")
    p = Path(name_or_path)
    if p.exists() or p.suffix.lower() in {".yaml", ".yml", ".json"} or "/" in str(name_or_path):
        return load_file(p)
    return load_text(builtin_text(str(name_or_path)), f"built-in {name_or_path}", ".yaml")
