"""`spherikin analyze`, `list` and `show`: the JSON of docs/json.md, the tables, bad `--input`.

Pole points printed by the CLI are checked against the independent velocity analysis of
:func:`randmech.reference_velocities`, not against the library's own pole code.
"""

from __future__ import annotations

import itertools
import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from randmech import random_mechanism, reference_velocities
from spherikin import geometry
from spherikin.cli import main
from spherikin.model import Mechanism
from spherikin.spec import builtin_names, builtin_text, load_mechanism, mechanism_as_dict


def _no_constants(name: str) -> Any:
    raise AssertionError(f"JSON contains {name}")


def _run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    status = main(list(args))
    out, err = capsys.readouterr()
    return status, out, err


def _analyze_json(capsys: pytest.CaptureFixture[str], *args: str) -> dict[str, Any]:
    status, out, err = _run(capsys, "analyze", *args, "--json")
    assert status == 0, err
    decoder = json.JSONDecoder(parse_constant=_no_constants)
    obj, end = decoder.raw_decode(out)
    assert out[end:].strip() == "", "more than one JSON value on stdout"
    assert isinstance(obj, dict)
    return obj


def _check_json(data: dict[str, Any], mech: Mechanism) -> None:
    """The fields of docs/json.md, checked against the file and an independent velocity analysis."""
    assert {"name", "dof", "instantaneous_dof", "pose", "poles"} <= set(data)
    assert data["name"] == mech.name
    ref = reference_velocities(mech)
    # dof is the mobility (spherical Gruebler), counted here from the file
    assert data["dof"] == 3 * (len(mech.links) - 1) - 2 * len(mech.joints)
    assert data["instantaneous_dof"] == ref.dof  # J minus the rank of the constraints
    # pose: every joint, unit, the sense as written in the file
    assert list(data["pose"]) == [j.name for j in mech.joints]
    for joint in mech.joints:
        axis = np.array(data["pose"][joint.name])
        assert axis.shape == (3,)
        assert abs(np.linalg.norm(axis) - 1.0) < 1e-12
        np.testing.assert_allclose(axis, joint.axis, atol=1e-15)
    # poles: every unordered pair of links once
    poles = data["poles"]
    pairs = [frozenset(p["links"]) for p in poles]
    assert all(len(p["links"]) == 2 and len(set(p["links"])) == 2 for p in poles)
    assert all(set(p["links"]) <= set(mech.links) for p in poles)
    assert len(pairs) == len(set(pairs)) == len(list(itertools.combinations(mech.links, 2)))
    joined = {frozenset(j.links) for j in mech.joints}
    axes = {frozenset(j.links): np.array(j.axis) for j in mech.joints}
    idx = mech.link_index
    for p in poles:
        assert set(p) >= {"links", "point", "primary", "determined"}
        assert isinstance(p["primary"], bool) and isinstance(p["determined"], bool)
        pair = frozenset(p["links"])
        assert p["primary"] == (pair in joined)
        if p["point"] is None:
            assert p["determined"] is False
            continue
        point = np.array(p["point"], dtype=float)
        assert point.shape == (3,)
        assert abs(np.linalg.norm(point) - 1.0) < 1e-12
        assert geometry.on_positive_shell(point)
        if p["primary"]:
            assert float(geometry.axis_angle(point, axes[pair])) < 1e-15
        w = ref.relative(idx[p["links"][0]], idx[p["links"][1]])
        rank = np.linalg.matrix_rank(w, tol=1e-9) if w.shape[1] else 0
        if rank >= 2:
            assert not p["determined"], f"{p['links']}: the relative axis depends on the input rates"
        elif rank == 1:
            direction = np.linalg.svd(w)[0][:, 0]
            assert float(geometry.axis_angle(point, direction)) < 1e-9, p["links"]


# ---------------------------------------------------------------------- --json
@pytest.mark.parametrize("name", builtin_names())
def test_analyze_json_of_every_builtin(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    data = _analyze_json(capsys, name)
    _check_json(data, load_mechanism(name))


def test_analyze_json_of_a_users_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rng = np.random.default_rng(7)
    for k in range(6):
        mech = random_mechanism(rng)
        suffix = ".json" if k % 2 else ".yaml"
        path = tmp_path / f"mine{k}{suffix}"
        data = mechanism_as_dict(mech)
        path.write_text(json.dumps(data) if suffix == ".json" else yaml.safe_dump(data), encoding="utf-8")
        out = _analyze_json(capsys, str(path))
        _check_json(out, mech)


def test_analyze_json_keeps_the_sense_of_each_axis(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`pose` keeps each axis's direction as written; poles go to the positive shell."""
    text = builtin_text("four-bar")
    mech = load_mechanism("four-bar")
    data = mechanism_as_dict(mech)
    for joint in data["joints"]:
        joint["axis"] = [-3.0 * c for c in joint["axis"]]  # flipped and scaled
    path = tmp_path / "flipped.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    flipped = _analyze_json(capsys, str(path))
    original = _analyze_json(capsys, "four-bar")
    for name in original["pose"]:
        np.testing.assert_allclose(flipped["pose"][name], -np.array(original["pose"][name]), atol=1e-15)
    for p, q in zip(original["poles"], flipped["poles"], strict=True):
        assert p["links"] == q["links"]
        if p["point"] is not None:
            np.testing.assert_allclose(q["point"], p["point"], atol=1e-12)
    assert text  # the built-in's text was there to start from


def test_analyze_json_is_deterministic(capsys: pytest.CaptureFixture[str]) -> None:
    for name in ("four-bar", "5r"):
        first = _run(capsys, "analyze", name, "--json")
        second = _run(capsys, "analyze", name, "--json")
        assert first == second
        assert first[0] == 0


def test_analyze_json_after_turning_the_input(capsys: pytest.CaptureFixture[str]) -> None:
    """--input A=30: the crank turns by +30 degrees about A (right-handed), so B does too."""
    mech = load_mechanism("four-bar")
    data = _analyze_json(capsys, "four-bar", "--input", "A=30")
    a, b = np.array(mech.joints[0].axis), np.array(mech.joints[1].axis)
    np.testing.assert_allclose(data["pose"]["A"], a, atol=1e-12)  # on the frame
    np.testing.assert_allclose(data["pose"]["B"], geometry.rotation_matrix(a, np.radians(30)) @ b, atol=1e-9)
    _check_json(data, mech.with_axes(np.array([data["pose"][j.name] for j in mech.joints])))


# ---------------------------------------------------------------------- tables
@pytest.mark.parametrize("name", ["four-bar", "5r", "shaper"])
def test_analyze_table(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    mech = load_mechanism(name)
    status, out, err = _run(capsys, "analyze", name)
    assert status == 0, err
    assert "Traceback" not in out + err
    assert mech.name in out
    assert "instant poles" in out
    for joint in mech.joints:
        assert joint.name in out
    with pytest.raises(json.JSONDecodeError):
        json.loads(out)  # tables, not JSON


def test_list_and_show(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = _run(capsys, "list")
    assert status == 0, err
    for name in builtin_names():
        assert name in out
    status, out, err = _run(capsys, "show", "four-bar")
    assert status == 0, err
    assert out == builtin_text("four-bar")
    status, out, err = _run(capsys, "show", "nosuch")
    assert status == 2 and out == "" and "Traceback" not in err
    assert "error: nosuch: no such file or built-in mechanism" in err


# ---------------------------------------------------------------------- bad --input
@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["A"], r"--input 'A': expected NAME=DEG .*, e\.g\. --input A=30"),
        (["=30"], r"--input '=30': expected NAME=DEG"),
        (["A:30"], r"--input 'A:30': expected NAME=DEG"),
        (["Z=30"], r"--input 'Z=30': 'Z' is not an input joint; inputs are A"),
        (["B=30"], r"--input 'B=30': 'B' is not an input joint; inputs are A"),
        (["A=abc"], r"--input 'A=abc': expected a number of degrees, got 'abc'"),
        (["A="], r"--input 'A=': expected a number of degrees, got ''"),
        (["A=nan"], r"--input 'A=nan': expected a finite number of degrees, got 'nan'"),
        (["A=inf"], r"--input 'A=inf': expected a finite number of degrees, got 'inf'"),
        (["A=-Infinity"], r"--input 'A=-Infinity': expected a finite number of degrees"),
        (["A=30", "A=40"], r"--input 'A=40': input 'A' given twice"),
    ],
)
@pytest.mark.parametrize("json_out", [False, True])
def test_bad_input_syntax_exit_2(args: list[str], message: str, json_out: bool,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["analyze", "four-bar"]
    for item in args:
        argv += ["--input", item]
    if json_out:
        argv.append("--json")
    status, out, err = _run(capsys, *argv)
    assert status == 2
    assert out == ""
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert re.match(r"^error: " + message, lines[0]), lines[0]


@pytest.mark.parametrize(
    "argv",
    [
        ["analyze"],  # missing MECH
        ["analyze", "four-bar", "--input"],  # option without a value
        ["analyze", "four-bar", "--bogus"],
        ["analyze", "four-bar", "--tol", "abc"],
        ["nosuchcommand"],
    ],
)
def test_usage_errors_exit_2_without_traceback(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = _run(capsys, *argv)
    assert status == 2
    assert "Traceback" not in out + err
    assert "Error" in err or "error" in err


@pytest.mark.parametrize("tol", [float("nan"), 0.0, -1e-9, float("inf")])
def test_analyze_pose_rejects_bad_tolerance(tol):
    from spherikin.analysis import analyze_pose
    from spherikin.errors import InputError
    from spherikin.spec import load_mechanism

    with pytest.raises(InputError, match="tol: expected a positive number"):
        analyze_pose(load_mechanism("four-bar"), tol=tol)
