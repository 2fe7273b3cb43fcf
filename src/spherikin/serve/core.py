"""What the workbench computes, without the web framework: mechanisms from requests, a pose
and its drawing, the map of two inputs, a small sweep.

Every function takes the decoded JSON of a request and returns a JSON-ready value, or
raises a :class:`~spherikin.errors.SpherikinError` whose message is the command line's
(:func:`message`). Nothing here reads a path from a request or writes a file.

* A mechanism is a built-in's name, the text of a file (parsed by the loader of
  ``spherikin analyze FILE``, :func:`spherikin.spec.load_text`, after :func:`check_aliases`)
  or a family of ``spherikin new`` with its dimensions (:func:`spherikin.design_dims.family_data`).
  Loaded mechanisms are kept by their text (:func:`mechanism`), so that a slider move parses
  nothing.
* The analysis JSON is that of ``spherikin analyze --json``: ``PoseAnalysis.as_dict()``
  made JSON-ready by :func:`spherikin.cli._app.json_ready`, the function ``--json`` prints.
* The drawing is the report's 3-D view (:func:`spherikin.plot.report_figures.sphere_figure`)
  whose per-pose traces are filled from :func:`spherikin.plot.scene.build_scene`.
* The map of a 2-dof mechanism is the report's (:func:`spherikin.plot.frames.plane_frames`,
  :func:`spherikin.plot.report_figures.map_figure`), computed in memory once per mechanism.
"""

from __future__ import annotations

import functools
import inspect
import math
import threading
from typing import Any

import numpy as np

from ..analysis import analyze, analyze_pose
from ..cli._app import flag_message, json_ready, parse_input_values
from ..design_dims import family_data
from ..design_space import DEFAULTS, SIGNS, dimensions, family_function, family_name
from ..errors import AssemblyError, InputError, SpecError, SpherikinError
from ..families import dump_text
from ..kinematics.singularity import type_summary
from ..model import Mechanism
from ..plot.frames import path_frames, plane_frames, samples
from ..plot.report_figures import map_figure, sphere_figure
from ..plot.scene import (
    arc_points,
    build_scene,
    circle_points,
    joint_labels,
    pole_labels,
    visible_end,
)
from ..plot.style import TYPE_CODES, TYPE_COLORS
from ..spec import builtin_names, builtin_text, load_text

#: Most characters of a mechanism's text in a request.
MAX_TEXT = 1_000_000
#: Largest request body, bytes (a mechanism file is a few kilobytes).
MAX_BODY = 2_000_000
#: Most nodes of a YAML document once its aliases are expanded (an "alias bomb" has
#: billions: it is refused before it is built).
MAX_NODES = 200_000
#: The map's grid spacing, degrees, and its range (offsets from the file's pose).
MAP_STEP = 1.0
MAP_SPAN = 180.0
#: Most poses of a sweep of ``/api/sweep``.
MAX_SWEEP = 721
#: One computation at a time: requests are served by threads, and the kernels and caches
#: below are shared.
LOCK = threading.Lock()


def message(exc: BaseException) -> str:
    """The command line's words for a library error (:func:`spherikin.cli._app.flag_message`)."""
    return flag_message(exc) if isinstance(exc, Exception) else str(exc)


# ---------------------------------------------------------------------- mechanisms
def check_aliases(text: str, source: str = "upload") -> None:
    """Refuse YAML whose aliases expand to more than :data:`MAX_NODES` nodes.

    The document is composed (not constructed) by PyYAML's safe composer; the expanded
    size of each node is counted once, so the check is linear in the text.

    Raises
    ------
    SpecError
    """
    import yaml

    if "*" not in text:
        return
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        return  # the loader reports the syntax error with its line
    sizes: dict[int, int] = {}

    def size(node: Any) -> int:
        key = id(node)
        if key in sizes:
            return sizes[key]
        sizes[key] = 1  # a recursive alias counts once
        if isinstance(node, yaml.SequenceNode):
            total = 1 + sum(size(n) for n in node.value)
        elif isinstance(node, yaml.MappingNode):
            total = 1 + sum(size(k) + size(v) for k, v in node.value)
        else:
            total = 1
        sizes[key] = total
        if total > MAX_NODES:
            raise SpecError(f"invalid YAML: its aliases expand to more than {MAX_NODES:,} nodes", source=source)
        return total

    if root is not None:
        try:
            size(root)
        except RecursionError:
            raise SpecError("invalid YAML: nested too deeply", source=source) from None


@functools.lru_cache(maxsize=32)
def _from_text(text: str) -> Mechanism:
    check_aliases(text)
    return load_text(text, "upload", ".json" if text.lstrip().startswith("{") else ".yaml")


@functools.lru_cache(maxsize=16)
def _builtin(name: str) -> Mechanism:
    return load_text(builtin_text(name), f"built-in {name}", ".yaml")


def mechanism(value: Any) -> Mechanism:
    """The mechanism a request names: a built-in's name or the text of a file.

    A text of one line without ``:``, ``{`` or ``[`` is a name; a name that is no
    built-in gets the command line's message (paths are never opened).

    Raises
    ------
    SpecError, InputError
    """
    if not isinstance(value, str) or not value.strip():
        raise InputError("expected a built-in's name or the text of a mechanism file", "mechanism")
    if len(value) > MAX_TEXT:
        raise InputError(f"the mechanism's text is longer than {MAX_TEXT:,} characters", "mechanism")
    if "\n" not in value.strip() and not any(c in value for c in ":{["):
        name = value.strip()
        if name in builtin_names():
            return _builtin(name)
        builtin_text(name)  # raises the command line's SpecError for an unknown name
    return _from_text(value)


@functools.lru_cache(maxsize=1)
def families() -> dict[str, list[dict[str, Any]]]:
    """The families whose every dimension has a default and whose defaults close: their
    fields, in order.

    Each field: ``name``, ``value`` (degrees, or a sign), ``sign`` (a +1/-1 choice).
    """
    out: dict[str, list[dict[str, Any]]] = {}
    from ..families import FAMILIES

    for fam in FAMILIES:
        params = inspect.signature(family_function(fam)).parameters
        fields: list[dict[str, Any]] = []
        for n in dimensions(fam):
            default = params[n].default
            if n in DEFAULTS.get(fam, {}):
                value = DEFAULTS[fam][n]
            elif n.startswith("input_angle"):
                value = 90.0
            elif default is not inspect.Parameter.empty:
                value = math.degrees(default)
            else:
                break
            fields.append({"name": n, "value": round(float(value), 9), "sign": False})
        else:
            fields += [{"name": s, "value": int(params[s].default), "sign": True} for s in SIGNS if s in params]
            try:
                family_data(fam, {f["name"]: f["value"] for f in fields})
            except SpherikinError:
                continue  # its defaults do not close: a file of one's own is the way in
            out[fam] = fields
    return out


def family_text(family: Any, values: Any) -> str:
    """The file text (YAML, as ``spherikin new`` writes it) of a family at its dimensions.

    Raises
    ------
    InputError
        For an unknown family, a dimension it does not have, and the family's own
        explanation of dimensions that do not close.
    """
    fam = family_name(family) if isinstance(family, str) else None
    if fam is None or fam not in families():
        raise InputError(f"expected one of {', '.join(families())}", "family", value=family)
    if not isinstance(values, dict):
        raise InputError("expected an object of dimensions in degrees", "dimensions")
    known = {f["name"] for f in families()[fam]}
    dims: dict[str, float] = {}
    for k, v in values.items():
        if k not in known:
            raise InputError(f"{fam} has no dimension {k!r}; its dimensions are {', '.join(sorted(known))}",
                             "dimensions")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError("expected a finite number of degrees", "dimensions", key=k, value=v)
        dims[k] = float(v)
    return dump_text(family_data(fam, dims), ".yaml")


def describe(mech: Mechanism, text: str) -> dict[str, Any]:
    """What the page needs of a mechanism: its text, inputs, the 3-D figure (with the
    indices of the traces drawn per pose) and, for two inputs, that a map exists."""
    view = build_scene(mech, analysed=False).view
    fig, dynamic = sphere_figure(mech, view)
    return {
        "name": mech.name or "mechanism", "text": text, "inputs": list(mech.inputs), "dof": mech.gruebler_dof,
        "links": list(mech.links), "view": [float(c) for c in view], "figure": json_ready(fig.to_plotly_json()),
        "dynamic": dynamic, "map": len(mech.inputs) == 2,
    }


def mechanism_text(value: Any) -> str:
    """A request's mechanism as file text: a built-in's file for its name, else the text."""
    mechanism(value)  # validates
    name = value.strip()
    return builtin_text(name) if name in builtin_names() else str(value)


# ---------------------------------------------------------------------- one pose
def input_values(mech: Mechanism, inputs: Any, absolute: Any = None) -> dict[str, float]:
    """``{NAME: deg}`` offsets (and ``absolute`` ``{NAME: deg}`` joint angles) as
    ``analyze --input NAME=DEG`` (``NAME@DEG``) reads them: radians.

    Raises
    ------
    InputError
        The command line's message (``--input 'A=nan': expected a finite number ...``).
    """
    items: list[str] = []
    for group, sep in ((inputs, "="), (absolute, "@")):
        if group is None:
            continue
        if not isinstance(group, dict):
            raise InputError("expected an object {NAME: degrees}", "inputs")
        for name, value in group.items():
            if isinstance(value, bool) or not isinstance(value, (int, float, str)):
                raise InputError(f"--input {name!r}: expected a number of degrees, got {value!r}")
            items.append(f"{name}{sep}{value!r}" if isinstance(value, float) else f"{name}{sep}{value}")
    return parse_input_values(items, mech)


def analysis_json(mech: Mechanism, values: dict[str, float], tol: float = 1e-9) -> tuple[Any, dict[str, Any]]:
    """``analyze(mech, values)`` and its JSON, that of ``spherikin analyze --json``."""
    result = analyze(mech, values, tol=tol)
    return result, json_ready(result.as_dict())


def branch_pose(mech: Mechanism, values: dict[str, float], exc: AssemblyError) -> tuple[Any, dict[str, Any]]:
    """The pose of the file's closed-form assembly branch at `values` (radians), analysed,
    where the straight path from the file's pose stops at a dead centre (`exc`); the
    map of the input plane and the report show that branch.

    Raises
    ------
    AssemblyError
        `exc`, where there is no closed form or the branch does not assemble there.
    """
    from ..sweeps import Poser

    poser = Poser(mech)
    axes = poser.pose(np.array([values.get(n, 0.0) for n in mech.inputs])) if poser.closed else None
    if axes is None:
        raise exc
    result = analyze_pose(mech, axes)
    return result, json_ready(result.as_dict())


def _polyline(chunks: list[np.ndarray]) -> list[list[float | None]]:
    xyz: list[list[float | None]] = [[], [], []]
    for c in chunks:
        for d in range(3):
            xyz[d].extend(np.round(c[:, d], 5).tolist() + [None])
    return xyz


#: Where a pole's label goes beside its mark, and its direction on the screen (right, up).
SIDES = {"top right": (1.0, 1.0), "bottom right": (1.0, -1.0), "top left": (-1.0, 1.0), "bottom left": (-1.0, -1.0),
         "middle right": (1.0, 0.0), "middle left": (-1.0, 0.0), "top center": (0.0, 1.0), "bottom center": (0.0, -1.0)}
#: Marks closer than this (radians) share no side of their labels.
NEAR = math.radians(8.0)


def label_sides(joints: list[np.ndarray], poles: list[np.ndarray], view: np.ndarray) -> list[str]:
    """A side for each pole's label, in turn: top right where nothing is near; else, of the
    sides no mark within :data:`NEAR` has taken (joints are labelled bottom left), the one
    pointing most away from those marks on the screen of the first view (z up)."""
    v = np.asarray(view, dtype=float) / np.linalg.norm(view)
    right = np.cross(-v, [0.0, 0.0, 1.0])
    right = right / np.linalg.norm(right) if np.linalg.norm(right) > 1e-9 else np.array([0.0, 1.0, 0.0])
    up = np.cross(right, -v)
    taken: list[tuple[np.ndarray, str]] = [(j / np.linalg.norm(j), "bottom left") for j in joints]
    out = []
    for p in poles:
        u = p / np.linalg.norm(p)
        near = [(q, side) for q, side in taken if float(np.dot(u, q)) > math.cos(NEAR)]
        side = "top right"
        if near:
            away = np.zeros(2)
            for q, _ in near:  # a mark on this one (a primary pole's joint) gives no direction
                d = np.array([np.dot(q - u, right), np.dot(q - u, up)])
                if float(np.hypot(*d)) > 1e-3:
                    away -= d / float(np.hypot(*d))
            used = {s for _, s in near}
            free = [s for s in SIDES if s not in used] or list(SIDES)
            # the side most away; among equals, the first (top right where nothing pulls)
            side = max(free, key=lambda s: (round(float(np.dot(SIDES[s], away)) / math.hypot(*SIDES[s]), 6),
                                            -list(SIDES).index(s)))
        taken.append((u, side))
        out.append(side)
    return out


def scene_traces(mech: Mechanism, result: Any, view: np.ndarray) -> list[dict[str, Any]]:
    """The per-pose traces of the 3-D view, in :func:`sphere_figure`'s order: each link,
    the guides, the joints, the primary and the secondary poles, the Kennedy circles."""
    scene = build_scene(mech, result.mechanism.axes, result, view=view)
    out: list[dict[str, Any]] = []
    for link in scene.links:
        v = link.vertices
        pairs = [(v[k], v[(k + 1) % len(v)]) for k in range(len(v) if link.closed else len(v) - 1)]
        x, y, z = _polyline([arc_points(p, q, 32) for p, q in pairs])
        out.append({"x": x, "y": y, "z": z})
    x, y, z = _polyline([circle_points(g.axis, g.radius, 121, g.at) for g in scene.guides])
    out.append({"x": x, "y": y, "z": z})
    labels = {id(p): t for p, t in joint_labels(scene.joints)}
    pts = [j.point for j in scene.joints]
    out.append({"x": [round(float(p[0]), 5) for p in pts], "y": [round(float(p[1]), 5) for p in pts],
                "z": [round(float(p[2]), 5) for p in pts], "text": [labels.get(id(j.point), "") for j in scene.joints],
                "hovertext": [f"joint {j.name} ({j.type})" for j in scene.joints]})
    # one label per place (coincident poles read P10 = P31), in the primary trace where one is primary
    out[-1]["textposition"] = ["bottom left"] * len(pts)
    primaries = {q.label for q in scene.poles if q.primary}
    groups = [(visible_end(p, view), t, any(n in primaries for n in t.split(" = "))) for p, t in pole_labels(scene.poles)]
    sides = label_sides([np.asarray(p) for p in pts], [p for p, _, _ in groups], view)
    for primary in (True, False):
        marks = [(p, t, side) for (p, t, kind), side in zip(groups, sides) if kind == primary]
        out.append({"x": [round(float(p[0]), 5) for p, _, _ in marks], "y": [round(float(p[1]), 5) for p, _, _ in marks],
                    "z": [round(float(p[2]), 5) for p, _, _ in marks], "text": [t for _, t, _ in marks],
                    "hovertext": [t for _, t, _ in marks], "textposition": [side for _, _, side in marks]})
    x, y, z = _polyline([circle_points(k.normal, math.pi / 2, 73) for k in scene.kennedy])
    out.append({"x": x, "y": y, "z": z})
    return out


def pose(mech: Mechanism, inputs: Any, absolute: Any = None, view: Any = None) -> dict[str, Any]:
    """One pose for the page: the analysis JSON, the drawing, the badge and the table.

    Raises
    ------
    InputError, AssemblyError
    """
    values = input_values(mech, inputs, absolute)
    via = ""
    try:
        result, data = analysis_json(mech, values)
    except AssemblyError as exc:
        result, data = branch_pose(mech, values, exc)
        via = (f"the closed form of the file's assembly branch (the map's and the report's); "
               f"spherikin analyze says: {message(exc)}")
    if view is None:
        v = build_scene(mech, analysed=False).view
    else:
        v = np.asarray(view, dtype=float)
        if v.shape != (3,) or not np.all(np.isfinite(v)) or not np.linalg.norm(v) > 0:
            raise InputError("expected three finite numbers, not all zero", "view")
        v = v / np.linalg.norm(v)
    sing = data["singularity"]
    index = mech.link_index
    poles = []
    for p in data["poles"]:
        a, b = (index[n] for n in p["links"])
        poles.append({"label": f"P{a}{b}" if max(a, b) < 10 else f"P{a},{b}", "links": p["links"],
                      "point": p["point"], "determined": p["determined"], "source": p.get("source", "")})
    angles = data.get("angles") or {}
    offsets = {n: math.degrees(values.get(n, 0.0)) for n in mech.inputs}
    return {
        "analysis": data,
        "traces": scene_traces(mech, result, v),
        "inputs": offsets,
        "absolute": {n: (angles.get(n) or {}).get("absolute") for n in mech.inputs},
        "type": sing["type"],
        "color": TYPE_COLORS.get(sing["type"], "#333333"),
        "summary": type_summary(sing["type"], sing.get("paper_type")),
        "conditions": sing["conditions"],
        "measures": sing["measures"],
        "ratio": data.get("ratio"),
        "ratios": {sub["input"]: sub.get("ratio") for sub in data.get("submechanisms", [])},
        "note": sing.get("note") or "",
        "via": via,
        "poles": poles,
    }


# ---------------------------------------------------------------------- map and sweep
@functools.lru_cache(maxsize=8)
def _map(mech: Mechanism) -> dict[str, Any]:
    fs = plane_frames(mech, (0, 1), (-math.radians(MAP_SPAN), math.radians(MAP_SPAN)), math.radians(MAP_STEP))
    fig, marker = map_figure(fs)
    return {"figure": json_ready(fig.to_plotly_json()), "marker": marker, "inputs": list(fs.moving), "note": fs.note}


def input_map(mech: Mechanism) -> dict[str, Any]:
    """The map of a 2-dof mechanism's input plane with its singularity curves (kept per mechanism).

    Raises
    ------
    InputError
        Unless the mechanism has two inputs.
    """
    if len(mech.inputs) != 2:
        raise InputError(f"a map needs a mechanism with two inputs; this one has {len(mech.inputs)}", "mechanism")
    return _map(mech)


def sweep(mech: Mechanism, name: Any, span: Any) -> dict[str, Any]:
    """One input over ``[start, stop, step]`` degrees (the others at the file's pose): per
    pose the type, the ratio and the measures; the located singular poses.

    Raises
    ------
    InputError
    """
    if not isinstance(name, str) or name not in mech.inputs:
        raise InputError(f"{name!r} is not an input joint; inputs are {', '.join(mech.inputs)}", "input")
    if not (isinstance(span, list) and len(span) == 3 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in span)):
        raise InputError("expected [START, STOP, STEP] in degrees, finite", "range")
    start, stop, step = (float(v) for v in span)
    if not step > 0 or stop < start:
        raise InputError("expected START <= STOP and STEP > 0", "range", value=span)
    if (stop - start) / step + 1 > MAX_SWEEP:
        raise InputError(f"more than {MAX_SWEEP} poses; a wider step", "range", value=span)
    if max(abs(start), abs(stop)) > 360.0:
        raise InputError("expected offsets within one turn (-360 to 360 degrees)", "range", value=span)
    index = mech.inputs.index(name)
    turns = samples((math.radians(start), math.radians(stop)), math.radians(step), ends=True)
    fs = path_frames(mech, index, turns)
    v = fs.variables
    ok = fs.assembled

    def column(key: str) -> list[float | None]:
        return [float(x) if o and math.isfinite(float(x)) else None for x, o in zip(np.asarray(v[key], dtype=float), ok)]

    return json_ready({
        "input": name,
        "turns": np.round(np.degrees(fs.values[0]), 9).tolist(),
        "type": [TYPE_CODES.get(int(c), "not assembled") for c in v["type"]],
        "ratio": column("ratio") if "ratio" in v else None,
        "measures": {k.removeprefix("measure_"): column(k) for k in v if k.startswith("measure_")},
        "singular": [{"turn": math.degrees(s.values[index]), "type": s.type, "conditions": s.conditions}
                     for s in fs.singular],
        "note": fs.note,
    })


__all__ = ["LOCK", "MAX_BODY", "MAX_NODES", "MAX_TEXT", "AssemblyError", "SpherikinError", "analysis_json", "check_aliases",
           "describe", "families", "family_text", "input_map", "input_values", "mechanism", "mechanism_text", "message",
           "pose", "scene_traces", "sweep"]
