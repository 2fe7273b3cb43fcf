"""Command-line details: `--version`, flags in `--help`, misspelt keys, `trace --json`."""

from __future__ import annotations

import copy
import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import spherikin
from spherikin import families
from spherikin.cli import main
from spherikin.spec import builtin_text, parse_text

deg = math.radians


@pytest.fixture(autouse=True)
def _wide_console(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "200")


def _run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    status = main(list(args))
    out, err = capsys.readouterr()
    return status, out, err


def _no_constants(name: str) -> Any:
    raise AssertionError(f"JSON contains {name}")


def _strict_json(text: str) -> Any:
    """Exactly one JSON object and nothing else (no NaN or Infinity)."""
    decoder = json.JSONDecoder(parse_constant=_no_constants)
    obj, end = decoder.raw_decode(text)
    assert text[end:].strip() == "", f"more than one JSON object: {text[end:][:200]!r}"
    assert isinstance(obj, dict)
    return obj


# ---------------------------------------------------------------------- --version
def test_version_prints_the_package_version_and_exits_0(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = _run(capsys, "--version")
    assert status == 0, err
    assert out.strip() == f"spherikin {spherikin.__version__}"
    assert re.fullmatch(r"spherikin \d+\.\d+\.\d+\S*", out.strip())


# ---------------------------------------------------------------------- flags in --help
@pytest.mark.parametrize(("command", "flags"), [
    ("sweep", ["--resume", "--json", "--no-progress", "--help"]),
    ("trace", ["--json"]),
    ("modes", ["--json"]),
])
def test_help_shows_flags_without_a_type(capsys: pytest.CaptureFixture[str], command: str, flags: list[str]) -> None:
    status, out, err = _run(capsys, command, "--help")
    assert status == 0, err
    assert "<bool>" not in out
    for flag in flags:
        line = next((ln for ln in out.splitlines() if flag in ln), None)
        assert line is not None, f"{flag} not in {command} --help"
        assert "<bool>" not in line
    assert "<float>" in _run(capsys, "sweep", "--help")[1]  # options with values keep their type


def test_help_of_every_command_has_no_bool_type(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = _run(capsys, "--help")
    assert status == 0
    assert "--version" in out and "<bool>" not in out
    commands = re.findall(r"^│ (\w+)\s{2,}", out.split("Commands")[1], flags=re.MULTILINE)
    assert "sweep" in commands and "trace" in commands
    for command in commands:
        status, text, err = _run(capsys, command, "--help")
        assert status == 0, err
        assert "<bool>" not in text, command


# ---------------------------------------------------------------------- misspelt keys
FOUR_BAR = parse_text(builtin_text("four-bar"), "four-bar")


def _rename(where: list[Any], old: str, new: str) -> Any:
    data = copy.deepcopy(FOUR_BAR)
    target = data
    for part in where:
        target = target[part]
    target[new] = target.pop(old)
    return data


@pytest.mark.parametrize(("where", "old", "new", "path"), [
    ([], "links", "lnks", "lnks"),
    ([], "joints", "joint", "joint"),
    (["joints", 1], "axis", "axs", "joints[1].axs"),
    (["inputs", 0], "joint", "joints", "inputs[0].joints"),
    (["output"], "reference", "refrence", "output.refrence"),
])
def test_a_misspelt_key_is_named_with_a_suggestion(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                   where: list[Any], old: str, new: str, path: str) -> None:
    file = tmp_path / "mech.json"
    file.write_text(json.dumps(_rename(where, old, new)), encoding="utf-8")
    status, _, err = _run(capsys, "analyze", str(file))
    assert status == 2
    assert "Traceback" not in err
    assert f"{file}: {path}: unknown field {new!r}; did you mean {old!r}?" in " ".join(err.split())


def test_an_unknown_key_like_no_field_gets_no_suggestion(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = copy.deepcopy(FOUR_BAR)
    data["colour"] = "red"
    file = tmp_path / "mech.json"
    file.write_text(json.dumps(data), encoding="utf-8")
    status, _, err = _run(capsys, "analyze", str(file))
    assert status == 2
    assert re.search(r"colour: unknown field\s*$", err)


# ---------------------------------------------------------------------- trace --json
def _rocker_driven(tmp_path: Path) -> str:
    data = families.four_bar(ground=deg(60), crank=deg(20), coupler=deg(50), rocker=deg(45), input_angle=deg(30))
    data["inputs"] = [{"joint": "D"}]
    path = tmp_path / "rocker-driven.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return str(path)


def _check_against_the_library(obj: dict[str, Any], mech_ref: str, path_deg: dict[str, np.ndarray]) -> None:
    mech = spherikin.load_mechanism(mech_ref)
    expected = spherikin.trace(mech, {k: np.radians(v) for k, v in path_deg.items()})
    result = expected.path
    assert set(obj) == {"name", "inputs", "count", "assembled", "steps", "dead_centres", "failures"}
    assert obj["name"] == mech.name
    assert obj["inputs"] == list(mech.inputs)
    assert obj["count"] == len(result) == len(obj["steps"])
    assert obj["assembled"] == int(result.reached.sum())
    for k, step in enumerate(obj["steps"]):
        extra = {"output_angle"} if len(mech.inputs) == 1 and mech.output.point is None else set()
        assert set(step) == {"step", "inputs_deg", "assembled", "ratio", "type", "error", "angles",
                             "transmission"} | extra
        assert expected.angles is not None
        for j, name in enumerate(expected.angles.joints):
            value = float(expected.angles.absolute[k, j])
            got = step["angles"][name]["absolute"]
            assert (got is None) if not math.isfinite(value) else got == pytest.approx(math.degrees(value), abs=1e-9)
        assert step["step"] == k
        assert set(step["inputs_deg"]) == set(mech.inputs)
        for name in mech.inputs:
            assert step["inputs_deg"][name] == pytest.approx(math.degrees(result.values[name][k]), abs=1e-12)
        assert step["assembled"] is bool(result.reached[k])
        if expected.ratio[k] is None or not math.isfinite(expected.ratio[k]):
            assert step["ratio"] is None
        else:
            assert step["ratio"] == pytest.approx(expected.ratio[k], rel=1e-12, abs=1e-15)
        assert step["type"] == expected.type[k]
        assert step["error"] == expected.error[k]
    assert len(obj["dead_centres"]) == len(result.dead_centres)
    for got, dc, first in zip(obj["dead_centres"], result.dead_centres, result.dead_centre_steps):
        assert got["kind"] == dc.kind
        assert got["first_step"] == first
        assert got["sigma_min"] == pytest.approx(dc.sigma_min, abs=1e-15)
        for name, value in dc.values.items():
            assert got["inputs_deg"][name] == pytest.approx(math.degrees(value), abs=1e-9)
    missing = [k for k in range(len(result)) if not result.reached[k]]
    assert sorted(k for group in obj["failures"] for k in group["steps"]) == missing
    for group in obj["failures"]:
        assert set(group) == {"cause", "steps"}
        for k in group["steps"]:
            assert group["cause"] == (result.causes[k] or result.reasons[k])
    assert len({g["cause"] for g in obj["failures"]}) == len(obj["failures"])


def test_trace_json_matches_the_library_over_a_full_turn(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = _run(capsys, "trace", "four-bar", "--input", "A=0:360:30", "--json")
    assert status == 0, err
    obj = _strict_json(out)
    _check_against_the_library(obj, "four-bar", {"A": np.arange(0.0, 361.0, 30.0)})
    assert obj["failures"] == [] and obj["dead_centres"] == []


def test_trace_json_reports_dead_centres_and_failures_by_cause(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    path = _rocker_driven(tmp_path)
    status, out, err = _run(capsys, "trace", path, "--input", "D=0:10:1", "--json")
    assert status == 0, err
    obj = _strict_json(out)
    _check_against_the_library(obj, path, {"D": np.arange(0.0, 11.0, 1.0)})
    assert len(obj["dead_centres"]) == 1 and obj["dead_centres"][0]["kind"] == "fold"
    assert len(obj["failures"]) == 1
    first = obj["dead_centres"][0]["first_step"]
    assert obj["failures"][0]["steps"] == list(range(first, 11))
    assert "beyond the dead centre" in obj["failures"][0]["cause"]


def test_trace_json_with_two_inputs_and_a_csv(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    csv_path = tmp_path / "path.csv"
    status, out, err = _run(capsys, "trace", "5r", "--input", "A1=0:20:5", "--input", "A2=10",
                            "--json", "--out", str(csv_path))
    assert status == 0, err
    obj = _strict_json(out)
    mech = spherikin.load_mechanism("5r")
    path = {"A1": np.arange(0.0, 21.0, 5.0), "A2": np.full(5, 10.0)}
    path.update({name: np.zeros(5) for name in mech.inputs if name not in path})
    _check_against_the_library(obj, "5r", path)
    assert csv_path.exists() and len(csv_path.read_text(encoding="utf-8").splitlines()) == 6


def test_trace_help_lists_the_json_fields(capsys: pytest.CaptureFixture[str]) -> None:
    text = " ".join(_run(capsys, "trace", "--help")[1].replace("│", " ").split())
    for field in ("inputs_deg", "assembled", "ratio", "type", "error", "dead_centres", "failures", "cause"):
        assert field in text
