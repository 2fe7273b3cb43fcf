"""`spherikin modes`: each mode's singularity type and `--write N FILE`.

The type of each mode is checked against geometry (a four-bar built at its rocker's dead
centre, where crank and coupler are aligned: type I in exactly the mode whose axes A, B,
C lie on one great circle) and against `spherikin analyze` of the file `--write` wrote
for that mode; the written file's pose is checked against the mode's axes.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from spherikin import families
from spherikin.cli import main
from spherikin.errors import InputError
from spherikin.position import find_assembly_modes
from spherikin.position.modes import mode_mechanism
from spherikin.spec import builtin_names, load_file, load_mechanism

deg = math.radians
DOCS = Path(__file__).resolve().parent.parent / "docs"
TYPES = {"none", "I", "II", "III"}
# ground A-D, crank A-B, coupler B-C, rocker C-D (degrees)
GROUND, CRANK, COUPLER, ROCKER = 60.0, 20.0, 50.0, 45.0


@pytest.fixture(autouse=True)
def _wide_console(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "250")


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    capsys.readouterr()
    status = main(list(args))
    captured = capsys.readouterr()
    assert "Traceback" not in captured.out + captured.err
    return status, captured.out, captured.err


def modes_json(capsys: pytest.CaptureFixture[str], *args: str) -> dict[str, Any]:
    status, out, err = run(capsys, "modes", *args, "--json")
    assert status == 0, err
    data = json.loads(out)
    assert isinstance(data, dict)
    return data


def table_types(out: str) -> dict[int, str]:
    """Mode number -> singularity type, from the summary table of `modes`."""
    rows = re.findall(r"^│\s+(\d+) │ (\S+)\s+│", out, flags=re.MULTILINE)
    return {int(n): kind for n, kind in rows}


def pose_of(mode: dict[str, Any], names: list[str]) -> np.ndarray:
    return np.array([mode["pose"][n] for n in names])


def rocker_dead_centre_file(tmp_path: Path) -> Path:
    """A crank-rocker posed where crank and coupler are aligned (arc A-C = AB + BC).

    The input angle at A (between arcs A-D and A-B, which here runs on to C) is the angle
    of the spherical triangle A, D, C with sides AD, AC = AB + BC and CD, by the law of
    cosines: cos CD = cos AD cos AC + sin AD sin AC cos A.
    """
    ad, ac, cd = deg(GROUND), deg(CRANK + COUPLER), deg(ROCKER)
    angle = math.acos((math.cos(cd) - math.cos(ad) * math.cos(ac)) / (math.sin(ad) * math.sin(ac)))
    data = families.four_bar(ad, deg(CRANK), deg(COUPLER), cd, angle)
    path = tmp_path / "dead-centre.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


# ---------------------------------------------------------------------- types
def test_the_type_of_each_mode_follows_the_geometry(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = rocker_dead_centre_file(tmp_path)
    mech = load_file(path)
    names = [j.name for j in mech.joints]
    data = modes_json(capsys, str(path))
    assert data["count"] == 2
    aligned = []
    for mode in data["modes"]:
        a, b, c, _ = pose_of(mode, names)
        aligned.append(abs(float(np.linalg.det(np.array([a, b, c])))) < 1e-9)
        # crank and coupler aligned, the output (rocker) locked still lets the input move
        assert mode["type"] == ("I" if aligned[-1] else "none"), mode
        assert mode["error"] is None
    assert aligned.count(True) == 1
    status, out, _ = run(capsys, "modes", str(path))
    assert status == 0
    assert table_types(out) == {m["mode"]: m["type"] for m in data["modes"]}


def test_json_numbers_modes_from_1_and_indexes_from_0(capsys: pytest.CaptureFixture[str]) -> None:
    data = modes_json(capsys, "5r", "--input", "A1=10")
    assert [m["mode"] for m in data["modes"]] == list(range(1, data["count"] + 1))
    assert [m["index"] for m in data["modes"]] == list(range(data["count"]))
    assert [m["branch"] for m in data["modes"]] == [m["index"] == data["branch"] for m in data["modes"]]


@pytest.mark.parametrize("name", builtin_names())
def test_every_builtin_writes_each_mode_and_analyze_agrees(name: str, tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    mech = load_mechanism(name)
    inputs = [arg for inp in mech.inputs for arg in ("--input", f"{inp}=4")]
    names = [j.name for j in mech.joints]
    data = modes_json(capsys, name, *inputs)
    assert data["count"] >= 1 and data["branch"] is not None
    status, table, _ = run(capsys, "modes", name, *inputs)
    assert status == 0
    shown = table_types(table)
    assert set(shown) == set(range(1, data["count"] + 1))
    for mode in data["modes"]:
        n = mode["mode"]
        assert mode["type"] in TYPES and mode["type"] == shown[n]
        out = tmp_path / f"mode-{n}.{'json' if n % 2 else 'yaml'}"
        status, text, err = run(capsys, "modes", name, *inputs, "--write", str(n), str(out))
        assert status == 0, err
        assert f"wrote mode {n} (singularity {mode['type']})" in text
        written = load_file(out)
        assert [j.name for j in written.joints] == names and written.inputs == mech.inputs
        np.testing.assert_allclose(written.axes, pose_of(mode, names), rtol=0, atol=1e-12)
        status, text, err = run(capsys, "analyze", str(out), "--json")
        assert status == 0, err
        analysed = json.loads(text)
        np.testing.assert_allclose(pose_of(analysed, names), pose_of(mode, names), rtol=0, atol=1e-12)
        assert analysed["singularity"]["type"] == mode["type"] == shown[n]


def test_written_file_says_which_mode_it_is(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "m.yaml"
    status, _, err = run(capsys, "modes", "four-bar", "--input", "A=40", "--write", "2", str(out))
    assert status == 0, err
    description = load_file(out).description
    assert description.startswith(load_mechanism("four-bar").description.rstrip())
    words = " ".join(description.split())  # the description is wrapped
    assert "assembly mode 2 of 2 (closed form)" in words and "with A = 40 deg from the pose" in words


# ---------------------------------------------------------------------- --write errors
def test_write_refuses_to_overwrite_without_force(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "m.yaml"
    out.write_text("keep me\n", encoding="utf-8")
    status, _, err = run(capsys, "modes", "four-bar", "--write", "1", str(out))
    assert status == 2 and "the file exists; give --force" in err
    assert out.read_text(encoding="utf-8") == "keep me\n"
    status, _, err = run(capsys, "modes", "four-bar", "--write", "1", str(out), "--force")
    assert status == 0, err
    np.testing.assert_allclose(load_file(out).axes, load_mechanism("four-bar").axes, rtol=0, atol=1e-12)


@pytest.mark.parametrize("n, message", [
    ("0", "modes are numbered from 1"),
    ("-1", "modes are numbered from 1"),
    ("3", "expected a mode from 1 to 2"),
])
def test_write_mode_out_of_range_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str], n: str,
                                         message: str) -> None:
    out = tmp_path / "m.yaml"
    status, stdout, err = run(capsys, "modes", "four-bar", "--input", "A=40", "--write", n, str(out))
    assert status == 2 and message in err and err.startswith("error:")
    assert not out.exists() and stdout == ""


@pytest.mark.parametrize("target, message", [
    ("m.txt", "expected a .yaml, .yml or .json file, got '.txt'"),
    ("m", "got 'no suffix'"),
    ("missing/m.yaml", "does not exist"),
    ("plain-file/m.yaml", "is not a directory"),
    ("a-dir.yaml", "is a directory"),
])
def test_write_bad_target_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str], target: str,
                                  message: str) -> None:
    (tmp_path / "plain-file").write_text("", encoding="utf-8")
    (tmp_path / "a-dir.yaml").mkdir()
    status, _, err = run(capsys, "modes", "four-bar", "--write", "1", str(tmp_path / target))
    assert status == 2 and message in err, err
    assert len([line for line in err.splitlines() if line.startswith("error:")]) == 1


def test_write_unwritable_path_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                       monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(self: Path, *args: Any, **kwargs: Any) -> int:
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(Path, "write_text", refuse)
    out = tmp_path / "m.yaml"
    status, _, err = run(capsys, "modes", "four-bar", "--write", "1", str(out))
    assert status == 2 and "cannot write: Permission denied" in err and str(out) in err


def test_write_into_a_read_only_directory_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        probe = locked / "probe"
        try:
            probe.write_text("", encoding="utf-8")
        except PermissionError:
            pass
        else:
            probe.unlink()
            pytest.skip("this user can write into a read-only directory (root)")
        status, _, err = run(capsys, "modes", "four-bar", "--write", "1", str(locked / "m.yaml"))
        assert status == 2 and "cannot write" in err
    finally:
        locked.chmod(0o700)


def test_help_says_modes_count_from_1(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(capsys, "modes", "--help")
    assert status == 0
    text = " ".join(out.replace("│", " ").split())
    assert "--write" in text and "1-based" in text and "--force" in text


# ---------------------------------------------------------------------- library
def test_mode_mechanism_takes_the_mode_as_its_pose() -> None:
    mech = load_mechanism("four-bar")
    modes = find_assembly_modes(mech, {"A": 0.4})
    for k in range(len(modes)):
        moved = mode_mechanism(mech, modes, k)
        np.testing.assert_allclose(moved.axes, modes.axes[k], rtol=0, atol=1e-15)
        assert moved.inputs == mech.inputs and moved.output == mech.output
    for bad in (-1, len(modes), 1.0, True):
        with pytest.raises(InputError, match="expected a mode from 0 to 1"):
            mode_mechanism(mech, modes, bad)  # type: ignore[arg-type]


# ---------------------------------------------------------------------- docs
def test_every_modes_json_field_is_documented(capsys: pytest.CaptureFixture[str]) -> None:
    text = (DOCS / "json.md").read_text(encoding="utf-8")
    section = text.split("## `modes --json`", 1)[1].split("\n## ", 1)[0]
    spans = set(re.findall(r"`([^`\n]+)`", section))
    for name in builtin_names():
        data = modes_json(capsys, name)
        fields = set(data) | set().union(*(set(m) for m in data["modes"]))
        assert not fields - spans, (name, sorted(fields - spans))
