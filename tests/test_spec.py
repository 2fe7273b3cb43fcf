"""The mechanism file format (spherikin.spec): the invalid-file catalogue, round trips, safe loading.

Every invalid file must raise one SpecError whose message is ``FILE: FIELD.PATH: REASON``
(``FILE: REASON`` for the whole file), and through the CLI give exit status 2 with that
one message on stderr and no traceback.
"""

from __future__ import annotations

import copy
import json
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from randmech import TOPOLOGIES, four_bar_file, mechanism_dict, mechanisms, random_unit_vectors
from spherikin import families
from spherikin.cli import main
from spherikin.errors import SpecError, SpherikinError
from spherikin.model import Mechanism
from spherikin.spec import (
    builtin_names,
    builtin_text,
    load_file,
    load_mechanism,
    load_text,
    mechanism_as_dict,
    mechanism_from_dict,
)

BASE: dict[str, Any] = four_bar_file("test four-bar")


def _edit(fn: Callable[[dict[str, Any]], Any]) -> dict[str, Any]:
    data = copy.deepcopy(BASE)
    fn(data)
    return data


def _set(path: str, value: Any) -> Callable[[dict[str, Any]], None]:
    """Set a dotted/indexed field (``joints[1].axis``) to `value`."""
    parts = [int(p) if p.isdigit() else p for p in re.findall(r"[^.\[\]]+", path)]

    def fn(data: dict[str, Any]) -> None:
        target: Any = data
        for part in parts[:-1]:
            target = target[part]
        target[parts[-1]] = value

    return fn


def _delete(path: str) -> Callable[[dict[str, Any]], None]:
    parts = [int(p) if p.isdigit() else p for p in re.findall(r"[^.\[\]]+", path)]

    def fn(data: dict[str, Any]) -> None:
        target: Any = data
        for part in parts[:-1]:
            target = target[part]
        del target[parts[-1]]

    return fn


@dataclass(frozen=True)
class Case:
    """One invalid file: its content, the field path and the reason the error must name."""

    id: str
    content: dict[str, Any] | str | bytes
    path: str
    reason: str  # a regular expression
    suffix: str = ".yaml"


def _yaml(data: dict[str, Any]) -> str:
    return yaml.safe_dump(data, sort_keys=False)


def _five_links_two_parallel_inputs() -> dict[str, Any]:
    data = copy.deepcopy(BASE)
    data["links"] = ["ground", "a", "b", "c", "d"]
    data["joints"] = [
        {"name": "J1", "type": "revolute", "links": ["ground", "a"], "axis": [0, 0, 1]},
        {"name": "J2", "type": "revolute", "links": ["ground", "a"], "axis": [0, 1, 0]},
        {"name": "J3", "type": "revolute", "links": ["a", "b"], "axis": [1, 0, 0]},
        {"name": "J4", "type": "revolute", "links": ["b", "c"], "axis": [1, 1, 0]},
        {"name": "J5", "type": "revolute", "links": ["c", "d"], "axis": [1, 0, 1]},
    ]
    data["inputs"] = [{"joint": "J1"}, {"joint": "J2"}]
    data["output"] = {"link": "d", "reference": "ground"}
    return data


def _triangle() -> dict[str, Any]:
    data = copy.deepcopy(BASE)
    data["links"] = ["ground", "a", "b"]
    data["joints"] = [
        {"name": "J1", "type": "revolute", "links": ["ground", "a"], "axis": [0, 0, 1]},
        {"name": "J2", "type": "revolute", "links": ["a", "b"], "axis": [0, 1, 0]},
        {"name": "J3", "type": "revolute", "links": ["b", "ground"], "axis": [1, 0, 0]},
    ]
    data["inputs"] = [{"joint": "J1"}]
    data["output"] = {"link": "b", "reference": "ground"}
    return data


BASE_YAML = _yaml(BASE)

CASES: list[Case] = [
    # ---- links and joints
    Case("unknown link in a joint", _edit(_set("joints[2].links[1]", "nope")), "joints[2].links[1]",
         r"unknown link 'nope'; links are \['ground', 'crank', 'coupler', 'rocker'\]"),
    Case("unknown frame", _edit(_set("frame", "floor")), "frame", r"unknown link 'floor'"),
    Case("unknown output link", _edit(_set("output.link", "arm")), "output.link", r"unknown link 'arm'"),
    Case("unknown output reference", _edit(_set("output.reference", "x")), "output.reference", r"unknown link 'x'"),
    Case("joint joining a link to itself", _edit(_set("joints[1].links", ["crank", "crank"])), "joints[1].links",
         r"joint joins link 'crank' to itself"),
    Case("duplicate link name", _edit(_set("links", ["ground", "crank", "coupler", "crank"])), "links[3]",
         r"duplicate link name 'crank' \(also links\[1\]\)"),
    Case("duplicate joint name", _edit(_set("joints[2].name", "A")), "joints[2].name",
         r"duplicate joint name 'A' \(also joints\[0\]\)"),
    Case("disconnected link", _edit(lambda d: d["links"].append("loose")), "links[4]",
         r"link 'loose' is not connected to the frame 'ground' by joints"),
    Case("disconnected pair of links",
         _edit(lambda d: (d["links"].extend(["p", "q"]),
                          d["joints"].append({"name": "E", "type": "revolute", "links": ["p", "q"], "axis": [1, 0, 0]}))),
         "links[4]", r"link 'p' is not connected to the frame"),
    Case("empty link name", _edit(_set("links[0]", "")), "links[0]", r"at least 1 character"),
    Case("one link only", _edit(_set("links", ["ground"])), "links", r"at least 2 items"),
    Case("no joints", _edit(_set("joints", [])), "joints", r"at least 1 item"),
    Case("unknown joint type", _edit(_set("joints[0].type", "prismatic")), "joints[0].type",
         r"Input should be 'revolute' or 'slider' \(got 'prismatic'\)"),
    Case("'at' on a revolute", _edit(_set("joints[0].at", [1, 0, 0])), "joints[0].at", r"'at' is only for slider joints"),
    Case("zero 'at' of a slider",
         _edit(lambda d: (d["joints"][0].update(type="slider", at=[0, 0, 0]))), "joints[0].at", r"non-zero vector"),
    # ---- axes
    Case("zero axis", _edit(_set("joints[1].axis", [0, 0, 0])), "joints[1].axis",
         r"expected a non-zero vector, got \[0\.0, 0\.0, 0\.0\]$"),
    Case("nearly zero axis", _edit(_set("joints[1].axis", [1e-13, 0, 0])), "joints[1].axis", r"non-zero vector"),
    Case("NaN axis (YAML)", BASE_YAML.replace("- 0.866", "- .nan"), "joints[1].axis", r"expected finite numbers"),
    Case("inf axis (YAML)", BASE_YAML.replace("- 0.866", "- .inf"), "joints[1].axis", r"expected finite numbers"),
    Case("-inf axis (YAML)", BASE_YAML.replace("- 0.866", "- -.inf"), "joints[1].axis", r"expected finite numbers"),
    Case("overflowing axis (YAML)", BASE_YAML.replace("- 0.866", "- 1.0e+400"), "joints[1].axis",
         r"expected finite numbers"),
    Case("NaN axis (JSON)", json.dumps(BASE).replace("0.866", "NaN"), "joints[1].axis", r"expected finite numbers",
         ".json"),
    Case("inf axis (JSON)", json.dumps(BASE).replace("0.866", "-Infinity"), "joints[1].axis",
         r"expected finite numbers", ".json"),
    Case("huge axis", _edit(_set("joints[1].axis", [1e200, 0, 1])), "joints[1].axis", r"magnitude <= 1e\+100"),
    Case("axis too short", _edit(_set("joints[1].axis", [1, 0])), "joints[1].axis", r"at least 3 items"),
    Case("axis too long", _edit(_set("joints[1].axis", [1, 0, 0, 0])), "joints[1].axis", r"at most 3 items"),
    Case("axis not a list", _edit(_set("joints[1].axis", "up")), "joints[1].axis", r"valid list \(got 'up'\)"),
    Case("axis component a string", _edit(_set("joints[1].axis", ["1", 0, 0])), "joints[1].axis[0]",
         r"valid number \(got '1'\)"),
    Case("axis component a boolean", _edit(_set("joints[1].axis", [True, 0, 0])), "joints[1].axis[0]",
         r"valid number \(got True\)"),
    Case("axis component null", _edit(_set("joints[1].axis", [None, 0, 1])), "joints[1].axis[0]",
         r"valid number \(got None\)"),
    Case("integer too long for a float", json.dumps(BASE).replace("0.866", "1" + "0" * 400), "joints[1].axis[2]",
         r"valid number", ".json"),
    # ---- inputs and output
    Case("input that is not a joint", _edit(_set("inputs[0].joint", "Z")), "inputs[0].joint",
         r"input is not a joint: 'Z'; joints are \['A', 'B', 'C', 'D'\]"),
    Case("input given twice", _edit(_set("inputs", [{"joint": "A"}, {"joint": "A"}])), "inputs[1].joint",
         r"joint 'A' is an input twice"),
    Case("input as a bare name", _edit(_set("inputs", ["A"])), "inputs[0]", r"valid dictionary"),
    Case("no inputs for mobility 1", _edit(_set("inputs", [])), "inputs",
         r"expected 1 input\(s\) for a mechanism of mobility 1, got 0"),
    Case("two inputs for mobility 1", _edit(_set("inputs", [{"joint": "A"}, {"joint": "D"}])), "inputs",
         r"expected 1 input\(s\) for a mechanism of mobility 1, got 2"),
    Case("inputs closing a loop", _five_links_two_parallel_inputs(), "inputs[1]",
         r"input joints close a loop among themselves"),
    Case("a structure (mobility 0)", _triangle(), "joints", r"spherical Gruebler mobility 0"),
    Case("output link = its reference", _edit(_set("output.reference", "rocker")), "output.reference",
         r"the output link 'rocker' is its own reference"),
    Case("output point not a joint", _edit(_set("output.point", "Q")), "output.point", r"unknown joint 'Q'"),
    Case("output point off the output link", _edit(_set("output.point", "A")), "output.point",
         r"joint 'A' is not on the output link 'rocker'"),
    # ---- version, fields, types
    Case("wrong version", _edit(_set("spherikin", 2)), "spherikin", r"unsupported format version 2; expected 1"),
    Case("version as a string", _edit(_set("spherikin", "1")), "spherikin", r"unsupported format version '1'"),
    Case("version as a boolean", _edit(_set("spherikin", True)), "spherikin", r"unsupported format version True"),
    Case("missing version", _edit(_delete("spherikin")), "spherikin", r"required field is missing"),
    Case("missing frame", _edit(_delete("frame")), "frame", r"required field is missing$"),
    Case("missing links", _edit(_delete("links")), "links", r"required field is missing$"),
    Case("missing joints", _edit(_delete("joints")), "joints", r"required field is missing$"),
    Case("missing inputs", _edit(_delete("inputs")), "inputs", r"required field is missing$"),
    Case("missing output", _edit(_delete("output")), "output", r"required field is missing$"),
    Case("missing joint axis", _edit(_delete("joints[2].axis")), "joints[2].axis", r"required field is missing$"),
    Case("missing joint type", _edit(_delete("joints[0].type")), "joints[0].type", r"required field is missing$"),
    Case("missing output reference", _edit(_delete("output.reference")), "output.reference",
         r"required field is missing$"),
    Case("unknown top-level field", _edit(_set("colour", "red")), "colour", r"unknown field$"),
    Case("unknown joint field", _edit(_set("joints[3].limits", [0, 1])), "joints[3].limits", r"unknown field$"),
    Case("unknown input field", _edit(_set("inputs[0].angle", 30)), "inputs[0].angle", r"unknown field$"),
    Case("unknown output field", _edit(_set("output.rate", 1)), "output.rate", r"unknown field$"),
    Case("name not a string", _edit(_set("name", 5)), "name", r"valid string \(got 5\)"),
    Case("links not a list", _edit(_set("links", "ground crank")), "links", r"valid list"),
    Case("link name not a string", _edit(_set("links[1]", 7)), "links[1]", r"valid string \(got 7\)"),
    Case("joint not a mapping", _edit(_set("joints[0]", "A")), "joints[0]", r"valid dictionary"),
    Case("output not a mapping", _edit(_set("output", ["rocker", "ground"])), "output", r"valid dictionary"),
    # ---- whole-file problems
    Case("top level a list", "- spherikin: 1\n", "", r"expected a mapping at the top level, got a list$"),
    Case("top level a string", "just some text\n", "", r"expected a mapping at the top level, got a string"),
    Case("only a comment", "# a mechanism, some day\n", "", r"got nothing \(an empty document\)"),
    Case("YAML syntax error", BASE_YAML.replace("frame: ground", "frame: [ground"), "",
         r"invalid YAML: .* at line \d+, column \d+$"),
    Case("YAML bad indentation", "spherikin: 1\nlinks:\n  - a\n - b\n", "", r"invalid YAML: .* at line 4, column 2$"),
    Case("YAML tab indentation", "spherikin: 1\nlinks:\n\t- a\n", "", r"invalid YAML: .* at line 3, column 1$"),
    Case("YAML duplicate key", BASE_YAML + "frame: crank\n", "", r"invalid YAML: duplicate key 'frame' at line \d+"),
    Case("YAML two documents", BASE_YAML + "---\n" + BASE_YAML, "", r"invalid YAML: expected a single document in the stream, but found another document at line \d+, column 1$"),
    Case("YAML integer too long", "spherikin: " + "9" * 5000 + "\n", "",
         r"invalid YAML: Exceeds the limit \(4300 digits\) for integer string conversion[^;]*$"),
    Case("YAML nested too deeply", "a: " + "[" * 5000 + "]" * 5000 + "\n", "", r"invalid YAML: nested too deeply$"),
    Case("JSON syntax error", '{\n  "spherikin": 1,\n  "frame": "ground",\n}\n', "",
         r"invalid JSON: .* at line 4, column 1$", ".json"),
    Case("JSON truncated", json.dumps(BASE)[:-10], "", r"invalid JSON: .* at line 1, column \d+$", ".json"),
    Case("JSON duplicate key", '{"spherikin": 1, "spherikin": 1}', "", r"invalid JSON: duplicate key 'spherikin'$",
         ".json"),
    Case("JSON nested too deeply", "[" * 100_000, "", r"invalid JSON: nested too deeply$", ".json"),
    Case("JSON integer too long", "9" * 5000, "", r"invalid JSON: Exceeds the limit", ".json"),
    Case("empty file", "", "", r"the file is empty$"),
    Case("blank file", "  \n\n\t\n", "", r"the file is empty$"),
    Case("empty JSON file", "", "", r"the file is empty$", ".json"),
    Case("binary junk", bytes(range(256)) * 4, "", r"not a text file \(binary data\)$"),
    Case("not UTF-8", "spherikin: 1\nname: caf\xe9\n".encode("latin-1"), "", r"not UTF-8 text \(bad byte at offset 22\)$"),
    Case("control character", "spherikin: 1\nname: a\x1bb\n", "",
         r"invalid YAML: unacceptable character '\\x1b' \(#x001b\) at line 2, column 8: special characters are not allowed$"),
    Case("python tag", BASE_YAML + "extra: !!python/object/apply:os.getcwd []\n", "",
         r"invalid YAML: could not determine a constructor for the tag 'tag:yaml.org,2002:python/object/apply:os.getcwd'"),
]


def _write(tmp_path: Path, case: Case) -> Path:
    path = tmp_path / f"mech{case.suffix}"
    content = case.content
    if isinstance(content, dict):
        content = json.dumps(content) if case.suffix == ".json" else _yaml(content)
    if isinstance(content, str):
        path.write_text(content, encoding="utf-8")
    else:
        path.write_bytes(content)
    return path


def _expected_message(source: str, field: str, reason: str) -> str:
    where = re.escape(source) + (": " + re.escape(field) if field else "")
    return f"^{where}: .*?{reason}"


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_invalid_file_raises_spec_error_naming_file_field_and_reason(tmp_path: Path, case: Case) -> None:
    path = _write(tmp_path, case)
    with pytest.raises(SpecError, match=_expected_message(str(path), case.path, case.reason)) as info:
        load_mechanism(path)
    err = info.value
    assert err.source == str(path)
    assert err.path == case.path
    assert re.search(case.reason, err.reason)
    assert isinstance(err, ValueError) and isinstance(err, SpherikinError)
    assert "\n" not in str(err)  # one line


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_invalid_file_through_the_cli(tmp_path: Path, case: Case, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path, case)
    for extra in ([], ["--json"]):
        status = main(["analyze", str(path), *extra])
        out, err = capsys.readouterr()
        assert status == 2
        assert out == ""  # no partial output, no JSON
        assert "Traceback" not in err
        lines = [line for line in err.splitlines() if line.strip()]
        assert len(lines) == 1, err
        assert re.match("error: " + _expected_message(str(path), case.path, case.reason)[1:], lines[0]), lines[0]


# ---------------------------------------------------------------------- files that are not files
def test_directory(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SpecError, match=_expected_message(str(tmp_path), "", r"is a directory, expected a mechanism file$")):
        load_mechanism(tmp_path)
    assert main(["analyze", str(tmp_path)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and "Traceback" not in err and f"error: {tmp_path}: is a directory" in err


@pytest.mark.parametrize("name", ["missing.yaml", "missing.json", "sub/missing", "missing.yml"])
def test_missing_file(tmp_path: Path, name: str, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / name
    with pytest.raises(SpecError, match=_expected_message(str(path), "", r"no such file$")):
        load_mechanism(path)
    assert main(["analyze", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and "Traceback" not in err
    assert err.strip() == f"error: {path}: no such file"


def test_missing_file_with_a_long_path_is_not_wrapped(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / ("d" * 70) / ("f" * 70 + ".yaml")
    assert main(["analyze", str(path)]) == 2
    _, err = capsys.readouterr()
    assert err.strip() == f"error: {path}: no such file"


@pytest.mark.parametrize("name", ["nosuch", "four_bar", "Four-Bar", "../four-bar"])
def test_unknown_builtin(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    match = _expected_message(name, "", r"no such file") if "/" in name else \
        _expected_message(name, "", r"no such file or built-in mechanism; built-ins are .*four-bar")
    with pytest.raises(SpecError, match=match):
        load_mechanism(name)
    assert main(["analyze", name]) == 2
    out, err = capsys.readouterr()
    assert out == "" and "Traceback" not in err and err.startswith(f"error: {name}: no such file")
    if "/" not in name:
        with pytest.raises(SpecError, match="built-ins are"):
            builtin_text(name)


def test_empty_name() -> None:
    with pytest.raises(SpecError, match=r"expected a mechanism file or the name of a built-in, got an empty name"):
        load_mechanism("")


def test_markup_in_names_is_printed_verbatim(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """File contents are quoted in messages; rich must not read them as markup."""
    path = tmp_path / "m.yaml"
    path.write_text(_yaml(_edit(_set("joints[2].links[1]", "[/red][bold]x"))), encoding="utf-8")
    assert main(["analyze", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and "Traceback" not in err
    assert "unknown link '[/red][bold]x'" in err


# ---------------------------------------------------------------------- safe loading
@pytest.mark.parametrize(
    "tag",
    [
        "!!python/object/apply:os.system",
        "!!python/object/apply:subprocess.call",
        "!!python/object/new:os.system",
    ],
)
def test_yaml_python_tags_are_rejected_and_nothing_runs(tmp_path: Path, tag: str,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    marker = tmp_path / "executed"
    payload = f'{tag} ["touch {marker}"]' if "system" in tag else f"{tag} [[touch, {marker}]]"
    path = tmp_path / "evil.yaml"
    path.write_text(BASE_YAML.replace("name: test four-bar", f"name: {payload}"), encoding="utf-8")
    with pytest.raises(SpecError, match=re.escape(str(path)) + r": invalid YAML: could not determine a constructor"):
        load_mechanism(path)
    assert main(["analyze", str(path), "--json"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and "Traceback" not in err
    assert not marker.exists()


def test_python_name_tag_is_rejected(tmp_path: Path) -> None:
    path = tmp_path / "evil.yaml"
    path.write_text(BASE_YAML.replace("name: test four-bar", "name: !!python/name:os.system"), encoding="utf-8")
    with pytest.raises(SpecError, match="could not determine a constructor for the tag 'tag:yaml.org,2002:python/name"):
        load_mechanism(path)


# ---------------------------------------------------------------------- valid variants
def test_yaml_exponent_floats_without_a_dot_are_numbers(tmp_path: Path) -> None:
    """YAML 1.2 reads 1e-3 as a number (PyYAML's YAML 1.1 rules would read a string)."""
    path = tmp_path / "m.yaml"
    path.write_text(BASE_YAML.replace("- 0.866", "- 866e-3").replace("- 0.5\n", "- 5E-1\n", 1), encoding="utf-8")
    mech = load_mechanism(path)
    expected = load_mechanism_from(BASE)
    np.testing.assert_allclose(mech.axes, expected.axes, atol=1e-15)


def load_mechanism_from(data: dict[str, Any]) -> Mechanism:
    return mechanism_from_dict(copy.deepcopy(data), source="test")


def test_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    for suffix, text in ((".yaml", BASE_YAML), (".json", json.dumps(BASE))):
        path = tmp_path / f"m{suffix}"
        path.write_bytes(b"\xef\xbb\xbf" + text.encode("utf-8"))
        assert load_mechanism(path) == load_mechanism_from(BASE)


def test_axes_are_normalised_and_keep_their_sense() -> None:
    data = _edit(_set("joints[1].axis", [0.0, -3.0, 4.0]))
    mech = load_mechanism_from(data)
    assert mech.joints[1].axis == (0.0, -0.6, 0.8)
    np.testing.assert_allclose(np.linalg.norm(mech.axes, axis=1), 1.0, atol=1e-15)


def test_integer_axis_components_are_accepted() -> None:
    mech = load_mechanism_from(_edit(_set("joints[0].axis", [0, 0, 2])))
    assert mech.joints[0].axis == (0.0, 0.0, 1.0)


def test_json_and_yaml_give_the_same_mechanism(tmp_path: Path) -> None:
    (tmp_path / "m.yaml").write_text(BASE_YAML, encoding="utf-8")
    (tmp_path / "m.json").write_text(json.dumps(BASE, indent=1), encoding="utf-8")
    assert load_mechanism(tmp_path / "m.yaml") == load_mechanism(tmp_path / "m.json") == load_mechanism_from(BASE)


def test_source_defaults_when_not_given() -> None:
    with pytest.raises(SpecError, match=r"^<mechanism>: frame: unknown link 'x'"):
        mechanism_from_dict(_edit(_set("frame", "x")))
    with pytest.raises(SpecError, match=r"^<mechanism>: expected a mapping at the top level, got a list$"):
        mechanism_from_dict([1, 2])  # type: ignore[arg-type]


def test_spec_error_message_attributes_and_pickling() -> None:
    import pickle

    err = SpecError("expected a non-zero vector", "joints[1].axis", "m.yaml")
    assert str(err) == "m.yaml: joints[1].axis: expected a non-zero vector"
    assert str(SpecError("the file is empty", source="m.yaml")) == "m.yaml: the file is empty"
    assert str(SpecError("bad", "frame")) == "<mechanism>: frame: bad"
    moved = SpecError("bad", "frame").with_source("other.json")
    assert str(moved) == "other.json: frame: bad" and moved.path == "frame" and moved.reason == "bad"
    back = pickle.loads(pickle.dumps(err))  # e.g. raised in a worker process
    assert type(back) is SpecError
    assert (str(back), back.reason, back.path, back.source) == (str(err), err.reason, err.path, err.source)


def test_with_axes_validates() -> None:
    mech = load_mechanism_from(BASE)
    with pytest.raises(SpecError, match=r"axes: expected axes of shape \(4, 3\), got \(3, 3\)"):
        mech.with_axes(np.eye(3))
    bad = mech.axes.copy()
    bad[2] = 0.0
    with pytest.raises(SpecError, match=r"axes\[2\]: expected a finite non-zero axis, got \[0\.0, 0\.0, 0\.0\]"):
        mech.with_axes(bad)
    bad[2] = [np.nan, 0.0, 1.0]
    with pytest.raises(SpecError, match=r"axes\[2\]: expected a finite non-zero axis"):
        mech.with_axes(bad)
    moved = mech.with_axes(2.0 * mech.axes)
    np.testing.assert_allclose(moved.axes, mech.axes, atol=1e-15)  # normalised, sense kept
    assert moved.with_axes(moved.axes) == moved  # unit axes are kept exactly
    assert mech.with_axes(mech.axes) == mech


# ---------------------------------------------------------------------- round trips
def _round_trips(mech: Mechanism) -> None:
    data = mechanism_as_dict(mech)
    assert mechanism_from_dict(copy.deepcopy(data)) == mech
    assert mechanism_as_dict(mechanism_from_dict(copy.deepcopy(data))) == data
    via_yaml = load_text(yaml.safe_dump(data, sort_keys=False), "rt.yaml", ".yaml")
    via_json = load_text(json.dumps(data), "rt.json", ".json")
    assert via_yaml == mech and via_json == mech
    assert mechanism_as_dict(via_yaml) == data and mechanism_as_dict(via_json) == data
    assert via_yaml.description == mech.description and via_yaml.name == mech.name
    for suffix in (".yaml", ".json"):  # the layout `spherikin new` writes
        assert load_text(families.dump_text(data, suffix), f"rt{suffix}", suffix) == mech


@pytest.mark.parametrize("name", builtin_names())
def test_round_trip_of_every_builtin(name: str, tmp_path: Path) -> None:
    mech = load_mechanism(name)
    _round_trips(mech)
    path = tmp_path / f"{name}.yaml"
    path.write_text(builtin_text(name), encoding="utf-8")
    assert load_file(path) == mech  # the shipped text, read from a file


def test_builtins_exist() -> None:
    expected = {"four-bar", "slider-crank", "shaper", "watt", "stephenson", "5r", "3-rrp", "3-rrr"}
    assert expected <= set(builtin_names())


@given(mechanisms())
@settings(max_examples=100)
def test_round_trip_of_random_mechanisms(mech: Mechanism) -> None:
    _round_trips(mech)


@given(st.integers(0, 2**32 - 1))
@settings(max_examples=50)
def test_round_trip_with_non_unit_axes(seed: int) -> None:
    """Axes written with any length are normalised once; from then on the file is a fixed point."""
    rng = np.random.default_rng(seed)
    topology = TOPOLOGIES["watt"]
    axes = random_unit_vectors(rng, 7) * rng.uniform(1e-6, 1e6, size=(7, 1))
    mech = mechanism_from_dict(mechanism_dict(topology, axes))
    np.testing.assert_allclose(np.linalg.norm(mech.axes, axis=1), 1.0, atol=1e-15)
    np.testing.assert_allclose(np.cross(mech.axes, axes), 0.0, atol=1e-9 * np.abs(axes).max())
    _round_trips(mech)


# ---------------------------------------------------------------------- fuzzing
_LEAF = st.one_of(
    st.none(), st.booleans(), st.integers(-(10**30), 10**30), st.floats(), st.text(max_size=8)
)
_VALUE = st.recursive(
    _LEAF, lambda c: st.one_of(st.lists(c, max_size=4), st.dictionaries(st.text(max_size=6), c, max_size=4)),
    max_leaves=10,
)


def _field_paths(value: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix] if prefix else []
    if isinstance(value, dict):
        for k, v in value.items():
            out += _field_paths(v, (*prefix, k))
    elif isinstance(value, list):
        for k, v in enumerate(value):
            out += _field_paths(v, (*prefix, k))
    return out


@given(st.sampled_from(_field_paths(BASE)), _VALUE, st.booleans())
@settings(max_examples=300)
def test_fuzz_mutated_fields_give_a_mechanism_or_one_clean_error(field: tuple, value: Any, delete: bool) -> None:
    data = copy.deepcopy(BASE)
    target: Any = data
    for part in field[:-1]:
        target = target[part]
    if delete and isinstance(target, dict):
        del target[field[-1]]
    else:
        target[field[-1]] = value
    try:
        mech = mechanism_from_dict(data, source="fuzz.yaml")
    except SpecError as err:
        assert str(err).startswith("fuzz.yaml: ") and "\n" not in str(err)
        return
    assert mechanism_from_dict(mechanism_as_dict(mech)) == mech


@given(st.integers(0, len(BASE_YAML)), st.text(max_size=6), st.sampled_from([".yaml", ".json"]))
@settings(max_examples=300)
def test_fuzz_corrupted_text_gives_a_mechanism_or_one_clean_error(at: int, insert: str, suffix: str) -> None:
    text = BASE_YAML if suffix == ".yaml" else json.dumps(BASE, indent=1)
    text = text[:at] + insert + text[at:]
    try:
        load_text(text, f"fuzz{suffix}", suffix)
    except SpecError as err:
        assert str(err).startswith(f"fuzz{suffix}: ") and "\n" not in str(err)


@pytest.mark.parametrize("key", ["\n", "a b", "x.y", "", "[0]"])
def test_an_odd_key_is_named_on_one_line(key: str) -> None:
    # the field path quotes a key that is not a plain name, so that the message stays one line
    data = {"spherikin": 1, "name": "n", "frame": "ground", "links": ["ground"], "joints": [], "inputs": [],
            "output": {"link": "ground", "reference": "ground"}, "extra": {key: ["\ud800"]}}
    with pytest.raises(SpecError) as info:
        mechanism_from_dict(data)
    message = str(info.value)
    assert "\n" not in message and f"extra[{key!r}][0]" in message, message
