"""Fuzzing the loader and the command line.

Generated files (random values in the schema's shape and outside it, random YAML and
JSON text, random bytes) go to the loader, and generated argument lists (commands x
options x values) to ``spherikin.cli.main``. Only clean outcomes are allowed:

- the loader returns a valid :class:`Mechanism` (which round-trips through its file
  form, with finite unit axes, and whose analysis has no NaN or infinity anywhere) or
  raises a :class:`SpherikinError` subclass with a one-line message;
- the command line exits with status 0, 2 or 3, never with a traceback; a failure
  says one ``error:`` line; a ``--json`` success prints exactly one JSON object that
  parses strictly (no NaN, no Infinity) and has the fields of docs/json.md.

About 2,700 examples in all, within a minute.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from randmech import nonfinite_paths, strict_json
from spherikin.analysis import analyze_pose
from spherikin.cli import main
from spherikin.errors import SpherikinError
from spherikin.model import Mechanism
from spherikin.spec import builtin_names, load_text, mechanism_as_dict, mechanism_from_dict

FUZZ = settings(deadline=None, suppress_health_check=list(HealthCheck), database=None)

BASE: dict[str, Any] = {
    "spherikin": 1,
    "name": "fuzz four-bar",
    "frame": "ground",
    "links": ["ground", "crank", "coupler", "rocker"],
    "joints": [
        {"name": "A", "type": "revolute", "links": ["ground", "crank"], "axis": [0.0, 0.0, 1.0]},
        {"name": "B", "type": "revolute", "links": ["crank", "coupler"], "axis": [0.5, 0.0, 0.866]},
        {"name": "C", "type": "slider", "links": ["coupler", "rocker"], "axis": [0.7, 0.5, 0.5], "at": [0, 1, 0]},
        {"name": "D", "type": "revolute", "links": ["rocker", "ground"], "axis": [0.5, 0.7, 0.5]},
    ],
    "inputs": [{"joint": "A"}],
    "output": {"link": "rocker", "reference": "ground"},
}

MARKUP = copy.deepcopy(BASE)  # names that rich would read as markup or emoji codes
MARKUP["name"] = "[/bold] :smile: [red]"
MARKUP["links"][2] = "[/i]"
for _joint in MARKUP["joints"]:
    _joint["links"] = ["[/i]" if n == "coupler" else n for n in _joint["links"]]

NAMES = ["ground", "crank", "coupler", "rocker", "A", "B", "C", "D", "", "x", "revolute", "slider", "[/b]", "é"]
KEYS = ["spherikin", "name", "frame", "links", "joints", "inputs", "output", "type", "axis", "at", "joint", "link",
        "reference", "point", "description", "extra"]
SPECIAL_FLOATS = [0.0, -0.0, 1.0, -1.0, 1e-12, 1.1e-12, 9e-13, 1e-300, 5e-324, 1e100, 1.0000001e100, 1e300,
                  math.nan, math.inf, -math.inf, 2.0**53, 0.866]

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(SPECIAL_FLOATS),
    st.text(max_size=12),
    st.sampled_from(NAMES),
)
values = st.recursive(
    scalars,
    lambda children: st.one_of(
        st.lists(children, max_size=5),
        st.dictionaries(st.one_of(st.sampled_from(KEYS), st.text(max_size=6)), children, max_size=5),
    ),
    max_leaves=25,
)


def assert_clean_error(exc: SpherikinError) -> None:
    message = str(exc)
    assert message and "\n" not in message, message
    assert "Traceback" not in message


def check_valid_mechanism(mech: Mechanism, analyse: bool = True) -> None:
    """A loaded mechanism: unit finite axes, a lossless round trip, a finite analysis."""
    axes = mech.axes
    assert np.all(np.isfinite(axes))
    np.testing.assert_allclose(np.linalg.norm(axes, axis=-1), 1.0, atol=1e-14)
    assert mechanism_from_dict(copy.deepcopy(mechanism_as_dict(mech))) == mech
    if analyse:
        try:
            data = analyze_pose(mech).as_dict()
        except SpherikinError as exc:  # a clean refusal is allowed
            assert_clean_error(exc)
            return
        assert nonfinite_paths(data) == []
        json.dumps(data, allow_nan=False)


def load_outcome(raw: bytes | str, suffix: str, analyse: bool = True) -> Mechanism | None:
    try:
        mech = load_text(raw, f"fuzz{suffix}", suffix)
    except SpherikinError as exc:
        assert_clean_error(exc)
        assert str(exc).startswith(f"fuzz{suffix}: ")  # names the file
        return None
    check_valid_mechanism(mech, analyse)
    return mech


# ---------------------------------------------------------------------- loader: values
@settings(FUZZ, max_examples=500)
@given(values)
def test_loader_on_random_values(data: Any) -> None:
    try:
        mech = mechanism_from_dict(data, source="fuzz")
    except SpherikinError as exc:
        assert_clean_error(exc)
        return
    check_valid_mechanism(mech)


# ---------------------------------------------------------------------- loader: schema-shaped files
def _paths(obj: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(obj, list):
        for k, v in enumerate(obj):
            out += _paths(v, (*prefix, k))
    return out


def _parent(data: Any, path: tuple[Any, ...]) -> Any:
    for part in path[:-1]:
        data = data[part]
    return data


axis_values = st.lists(st.one_of(st.floats(-2.0, 2.0), st.sampled_from(SPECIAL_FLOATS), st.integers(-3, 3)),
                       min_size=3, max_size=3)


@st.composite
def schema_shaped(draw: st.DrawFn) -> dict[str, Any]:
    """BASE with a few random edits: replaced, deleted, duplicated or added fields."""
    data = copy.deepcopy(BASE)
    for _ in range(draw(st.integers(1, 4))):
        paths = _paths(data)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = _parent(data, path)
        key = path[-1]
        action = draw(st.sampled_from(["axis", "axis", "name", "value", "delete", "duplicate", "add"]))
        if action == "axis":
            joint = draw(st.sampled_from(data.get("joints") or [{}])) if isinstance(data.get("joints"), list) else {}
            if isinstance(joint, dict):
                joint[draw(st.sampled_from(["axis", "at"]))] = draw(axis_values)
        elif action == "name":
            parent[key] = draw(st.sampled_from(NAMES))
        elif action == "value":
            parent[key] = draw(values)
        elif action == "delete":
            del parent[key]
        elif action == "duplicate" and isinstance(parent, list):
            parent.append(copy.deepcopy(parent[key]))
        elif action == "add" and isinstance(parent, dict):
            parent[draw(st.sampled_from(KEYS))] = draw(values)
    return data


def _dump(data: Any, fmt: str) -> str:
    if fmt == "json":
        return json.dumps(data)  # NaN and Infinity are written as JSON's extensions
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


@settings(FUZZ, max_examples=700)
@given(schema_shaped(), st.sampled_from(["json", "yaml", "yaml-as-json"]))
def test_loader_on_schema_shaped_files(data: dict[str, Any], fmt: str) -> None:
    suffix = ".json" if fmt == "json" else ".yaml"
    text = _dump(data, "json" if fmt == "yaml-as-json" else fmt)
    load_outcome(text, suffix)


def test_the_schema_shaped_generator_reaches_valid_files() -> None:
    """The edits leave some files valid (so the valid branch is exercised), by construction:
    BASE itself and BASE with a new axis are valid."""
    load = load_outcome(_dump(BASE, "yaml"), ".yaml")
    assert isinstance(load, Mechanism)
    data = copy.deepcopy(BASE)
    data["joints"][1]["axis"] = [1e100, -1e100, 3]
    assert isinstance(load_outcome(_dump(data, "json"), ".json"), Mechanism)


# ---------------------------------------------------------------------- loader: text and bytes
YAML_TOKENS = ["spherikin: 1\n", "links: ", "joints:\n", "  - ", "- ", "{", "}", "[", "]", ",", ":", " ", "\n", "\t",
               "&a ", "*a", "!!python/object/apply:os.getcwd []", "!!str ", "!!float ", "!!int ", "!!bool ", "!!timestamp ", "!!binary ", "!!set ", "!!omap ", "? ", "|\n", ">\n", "'", '"',
               "\\", "#", "---\n", "...\n", "%YAML 1.2\n", ".nan", ".inf", "1e400", "0x1F", "~", "null", "yes", "é",
               "\ufeff", "<<: *a\n", "axis: [0, 0, 1]", "name: A", "ground", "\x85", "\u2028"]


@settings(FUZZ, max_examples=400)
@given(st.one_of(st.text(max_size=200), st.lists(st.sampled_from(YAML_TOKENS), max_size=30).map("".join)),
       st.sampled_from([".yaml", ".json", ".yml", ""]))
def test_loader_on_random_text(text: str, suffix: str) -> None:
    load_outcome(text, suffix)


@settings(FUZZ, max_examples=200)
@given(st.binary(max_size=300), st.sampled_from([".yaml", ".json"]))
def test_loader_on_random_bytes(raw: bytes, suffix: str) -> None:
    load_outcome(raw, suffix)


@settings(FUZZ, max_examples=200)
@given(values, st.sampled_from(["json", "yaml"]))
def test_loader_on_random_documents(data: Any, fmt: str) -> None:
    try:
        text = _dump(data, fmt)
    except (ValueError, TypeError, yaml.YAMLError):  # not representable in this format
        return
    load_outcome(text, ".json" if fmt == "json" else ".yaml")


# ---------------------------------------------------------------------- the command line
INPUT_NAMES = ["A", "A1", "A2", "A3", "B", "B1", "C", "Z", "", " A"]
DEGREES = ["0", "10", "-30", "45.5", "359", "1e300", "nan", "inf", "x", "", "1e-9", "-36001"]
RANGES = ["0:10:5", "-5:5:5", "0:10:0", "10:0:1", "0:3000:1e-4", "0:1:1", "2:2:1", "0:360:90", "-180:180:60", "0:x:1",
          "0:10", "1e300:1e300:1", "0:20:10"]
PARAMS = ["B.polar=0:2:1", "C.azimuth=5:5:1", "B.polar=0:10", "Z.polar=0:1:1", "A.tilt=0:1:1", "B.polar=nan:1:1",
          "B", "C.polar=0:1:0"]
NUMBERS = ["1e-9", "0", "-1", "nan", "inf", "1e-3", "0.5", "abc", "", "3", "7", "-0"]


def _option_values(tmp: Path) -> dict[str, list[str]]:
    return {
        "-i": ["A=10", "A1=0:10:5", "A=x"],
        "--tol": NUMBERS,
        "--out": [str(tmp / name) for name in ("o.nc", "o.png", "o.svg", "o.csv", "o.html", "o.yaml", "o.bmp", "o")]
        + [str(tmp), str(tmp / "missing" / "o.nc"), ""],
        "-o": [str(tmp / "p.nc"), str(tmp / "p.png")],
        "--branch": ["0", "1", "-1", "7", "x"],
        "--chunk": ["1", "0", "-5", "2", "x"],
        "--view": ["sphere", "plane", "top", ""],
        "--measure": ["8a", "rank_I", "bogus"],
        "--param": PARAMS,
        "-p": PARAMS[:2],
        "--scheduler": ["inline"],
        "--frames": ["2", "3", "1", "0", "x", "5000"],
        "--range": ["0:10", "-90:90", "1:1", "x", "nan:1"],
        "--data": [str(tmp / "o.nc"), str(tmp / "none.nc")],
        "--ground": ["60", "x", "nan"], "--crank": ["20", "0"], "--coupler": ["50"], "--rocker": ["45"],
        "--input-angle": ["30"],
        "--bogus": ["1"],
    }


FLAGS = {"--json", "--resume", "--progress", "--no-progress", "--curves", "--no-curves", "--kennedy", "--agile-eye",
         "--help", "--no-sweep"}
COMMAND_OPTIONS: dict[str, list[str]] = {
    "analyze": ["--input", "--input", "-i", "--tol", "--json", "--json"],
    "trace": ["--input", "--input", "-i", "--tol", "--out"],
    "modes": ["--input", "--input", "--json", "--json"],
    "sweep": ["--input", "--input", "--hold", "--out", "--out", "--resume", "--tol", "--branch", "--chunk", "--json",
              "--progress", "--no-progress"],
    "map": ["--input", "--input", "--input", "--hold", "--out", "--out", "--resume", "--tol", "--branch", "--json",
            "--no-curves", "--no-progress"],
    "design": ["--param", "--param", "-p", "--input", "--out", "--out", "--resume", "--tol", "--json", "--chunk",
               "--no-progress"],
    "plot": ["--out", "--out", "-o", "--input", "--view", "--kennedy", "--measure"],
    "report": ["--out", "--out", "--data", "--range", "--input"],
    "new": ["--out", "--ground", "--crank", "--coupler", "--rocker", "--input-angle", "--agile-eye", "--branch"],
    "show": [],
    "list": [],
}
# the heavier commands (figures, reports, designs) less often
COMMANDS = ["analyze"] * 6 + ["trace"] * 3 + ["modes"] * 3 + ["sweep"] * 3 + ["map"] * 2 + ["design", "plot", "report",
                                                                                              "new", "show", "list"]
EXTRA_OPTIONS = ["--bogus", "--help", "--json", "--tol", "--input"]


def _mechanism_arguments(tmp: Path) -> list[str]:
    return [*builtin_names(), *builtin_names(), "nosuch", "", "four_bar", str(tmp), str(tmp / "missing.yaml"),
            str(tmp / "o.nc"), str(tmp / "mech.yaml"), str(tmp / "mech.yaml"), str(tmp / "mech.yaml"),
            str(tmp / "mech.json"), str(tmp / "mech.json"), "four-bar.yaml", "--json"]


def _inputs_of(mech: str) -> list[str]:
    """The input joints of a mechanism argument (empty where it does not load)."""
    from spherikin.spec import load_mechanism

    try:
        return list(load_mechanism(mech).inputs)
    except SpherikinError:
        return []


@st.composite
def input_items(draw: st.DrawFn, inputs: list[str], ranges: bool) -> str:
    """NAME=DEG or NAME=START:STOP:STEP, mostly for an input of the mechanism, sometimes malformed."""
    kind = draw(st.integers(0, 9))
    if kind == 0:
        return draw(st.sampled_from(["A", "=10", "A==1", "A=1=2", "", "=", "A:0:1:1"]))
    name = draw(st.sampled_from(inputs if inputs and kind > 2 else INPUT_NAMES))
    pool = RANGES if (ranges and kind > 3) or kind == 1 else DEGREES
    return f"{name}={draw(st.sampled_from(pool))}"


@st.composite
def argument_lists(draw: st.DrawFn, tmp: Path) -> list[str]:
    command = draw(st.sampled_from(COMMANDS))
    args = [command]
    inputs: list[str] = []
    if command == "new":
        args.append(draw(st.sampled_from(["four-bar", "slider-crank", "5r", "3-rrr", "spiral"])))
    elif command != "list" or draw(st.booleans()):
        args.append(draw(st.sampled_from(_mechanism_arguments(tmp))))
        inputs = _inputs_of(args[-1])
    values = _option_values(tmp)
    ranges = command in ("trace", "sweep", "map", "design")
    pool = COMMAND_OPTIONS[command] + EXTRA_OPTIONS
    for option in draw(st.lists(st.sampled_from(pool), max_size=5)):
        args.append(option)
        if option in FLAGS or not draw(st.integers(0, 19)):  # now and then the value is missing
            continue
        if option == "--input":
            args.append(draw(input_items(inputs, ranges)))
        elif option == "--hold":
            args.append(draw(input_items(inputs, False)))
        else:
            args.append(draw(st.sampled_from(values.get(option, NUMBERS))))
    if command == "design" and "--scheduler" not in args:
        args += ["--scheduler", "inline"]  # never a LocalCluster in a fuzz example
    if command == "report" and "--frames" not in args:
        args += ["--frames", draw(st.sampled_from(values["--frames"]))]
    if command in ("sweep", "map", "design") and "--no-progress" not in args and draw(st.booleans()):
        args.append("--no-progress")
    return args


def run_main(args: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(args)
    return status, out.getvalue(), err.getvalue()


ANALYZE_FIELDS = {"name", "dof", "pose", "poles", "ratio", "singularity"}
SINGULARITY_FIELDS = {"type", "conditions", "measures", "paper_type", "note"}


def check_analyze_json(data: dict[str, Any]) -> None:
    assert ANALYZE_FIELDS <= set(data)
    sing = data["singularity"]
    assert SINGULARITY_FIELDS <= set(sing)
    assert sing["type"] in ("none", "I", "II", "III")
    assert all(isinstance(v, float | int) for v in sing["measures"].values()), sing["measures"]
    for name, axis in data["pose"].items():
        assert len(axis) == 3 and abs(math.hypot(*axis) - 1.0) < 1e-12, name
    for pole in data["poles"]:
        assert {"links", "point", "primary", "determined"} <= set(pole)
        if pole["point"] is None:
            assert not pole["determined"]
        else:
            x, y, z = pole["point"]
            assert abs(math.hypot(x, y, z) - 1.0) < 1e-9
            assert x > -1e-9 and (x > 1e-9 or y > -1e-9) and (x > 1e-9 or y > 1e-9 or z > 0), pole
    if data["dof"] and len(data.get("submechanisms", [])) > 1:
        for sub in data["submechanisms"]:
            assert {"input", "pole", "type", "conditions", "measures", "poles"} <= set(sub)


def check_cli_outcome(args: list[str], status: int, out: str, err: str) -> None:
    assert "Traceback" not in out + err, (args, err)
    assert status in (0, 2, 3), (args, status, err)
    if status:
        errors = [line for line in err.splitlines() if line.lower().startswith("error:")]
        assert len(errors) == 1, (args, err)
        return
    if "--json" in args and "--help" not in args and args[0] in ("analyze", "modes", "sweep", "map", "design"):
        data = strict_json(out)  # exactly one JSON object, nothing else on stdout
        assert isinstance(data, dict)
        if args[0] == "analyze":
            check_analyze_json(data)
        elif args[0] == "modes":
            assert {"name", "inputs_deg", "count", "modes"} <= set(data) and data["count"] == len(data["modes"])
        else:
            assert "out" in data and Path(data["out"]).is_file()


def _write_mechanism_files(tmp: Path, data: dict[str, Any]) -> None:
    (tmp / "mech.yaml").write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    (tmp / "mech.json").write_text(json.dumps(data), encoding="utf-8")


@settings(FUZZ, max_examples=600)
@given(st.data())
def test_cli_on_random_argument_lists(data: st.DataObject) -> None:
    with tempfile.TemporaryDirectory() as name:
        tmp = Path(name)
        file_data = data.draw(st.one_of(st.just(BASE), st.just(MARKUP), schema_shaped()), label="file")
        _write_mechanism_files(tmp, file_data)
        args = data.draw(argument_lists(tmp), label="args")
        with contextlib.chdir(tmp):  # default output files (sweep.nc, ...) go there
            status, out, err = run_main(args)
            check_cli_outcome(args, status, out, err)


@settings(FUZZ, max_examples=150)
@given(st.sampled_from(builtin_names()), st.lists(st.sampled_from(["0", "5", "-12.5", "30", "90", "180", "-170"]),
                                                   min_size=1, max_size=3))
def test_cli_analyze_json_of_builtins_at_random_inputs(name: str, degrees: list[str]) -> None:
    """Valid requests: exit 0 with strict, complete JSON, or 3 (cannot be assembled)."""
    from spherikin.spec import load_mechanism

    inputs = load_mechanism(name).inputs
    args = ["analyze", name, "--json"]
    for joint, deg in zip(inputs, degrees):
        args += ["--input", f"{joint}={deg}"]
    status, out, err = run_main(args)
    check_cli_outcome(args, status, out, err)
    assert status in (0, 3), err
    if status == 0:
        check_analyze_json(strict_json(out))
    else:
        assert out == ""
