"""Warnings on near-degenerate mechanism files (spherikin.checks, errors.SpecWarning).

Each degeneracy is made by hand from a clean four-bar: an axis moved to within a known
angle of another (v cos t + w sin t with w a unit vector normal to v: exactly t away), or
an axis written with a known length. Just inside the 1e-6 limits there is a warning that
names the joints; just outside there is none.
"""

from __future__ import annotations

import copy
import json
import math
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from spherikin import families
from spherikin.checks import ANGLE_TOL, LENGTH_TOL, degeneracy_warnings
from spherikin.cli import main
from spherikin.errors import SpecWarning
from spherikin.spec import (
    builtin_names,
    builtin_text,
    load_mechanism,
    mechanism_from_dict,
    parse_text,
)

deg = math.radians


def clean() -> dict[str, Any]:
    return families.four_bar(deg(60), deg(20), deg(50), deg(45), deg(30))


def index(data: dict[str, Any], name: str) -> int:
    return next(k for k, j in enumerate(data["joints"]) if j["name"] == name)


def near(v: list[float], angle: float, sign: float = 1.0) -> list[float]:
    """A unit vector exactly `angle` from sign * v (v unit)."""
    u = sign * np.asarray(v, dtype=float)
    w = np.cross(u, [0.0, 0.0, 1.0])
    w /= np.linalg.norm(w)
    return list(np.cos(angle) * u + np.sin(angle) * w)


def with_axis(data: dict[str, Any], name: str, axis: list[float]) -> dict[str, Any]:
    out = copy.deepcopy(data)
    out["joints"][index(out, name)]["axis"] = [float(c) for c in axis]
    return out


def spec_warnings(data: dict[str, Any], source: str | None = "test.yaml") -> list[str]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mechanism_from_dict(data, source)
    assert all(issubclass(w.category, SpecWarning) for w in caught)
    return [str(w.message) for w in caught]


# ---------------------------------------------------------------------- each kind
@pytest.mark.parametrize("angle", [0.0, 1e-9, 0.5 * ANGLE_TOL])
def test_coincident_axes_of_one_link(angle: float) -> None:
    data = clean()
    b = data["joints"][index(data, "B")]["axis"]
    found = spec_warnings(with_axis(data, "C", near(b, angle)))
    assert len(found) == 1, found
    text = found[0]
    assert text.startswith(f"test.yaml: joints[{index(data, 'B')}] and joints[{index(data, 'C')}]: ")
    assert "'B' and 'C' of link 'coupler'" in text and "coincident axes" in text and "arc between them is zero" in text
    shown = float(text.split("(")[1].split(" rad")[0])
    assert shown == pytest.approx(angle, abs=1e-15, rel=0.05)


@pytest.mark.parametrize("angle", [0.0, 3e-8, 0.5 * ANGLE_TOL])
def test_antipodal_axes_of_one_link(angle: float) -> None:
    data = clean()
    a = data["joints"][index(data, "A")]["axis"]
    found = spec_warnings(with_axis(data, "D", near(a, angle, sign=-1.0)))
    assert len(found) == 1, found
    assert "joints 'A' and 'D' of link 'ground' have antipodal axes" in found[0]
    assert "half turn" in found[0]


def test_axes_just_beyond_the_limit_are_not_reported() -> None:
    data = clean()
    b = data["joints"][index(data, "B")]["axis"]
    a = data["joints"][index(data, "A")]["axis"]
    assert spec_warnings(with_axis(data, "C", near(b, 2 * ANGLE_TOL))) == []
    assert spec_warnings(with_axis(data, "D", near(a, 2 * ANGLE_TOL, sign=-1.0))) == []


def test_coincident_axes_on_different_links_are_not_reported() -> None:
    data = clean()
    a = data["joints"][index(data, "A")]["axis"]  # C (coupler-rocker) onto A (ground-crank)
    assert spec_warnings(with_axis(data, "C", a)) == []
    # the Agile Eye's home pose: each platform axis on a base axis
    home = mechanism_from_dict(families.agile_eye())
    axes = home.axes
    cosines = np.abs(axes @ axes.T)[np.triu_indices(len(axes), 1)]
    assert (cosines > 1 - 1e-12).sum() >= 3
    assert spec_warnings(families.agile_eye()) == []


@pytest.mark.parametrize("scale", [2.0, 0.5, 1 + 2 * LENGTH_TOL, 1 - 2 * LENGTH_TOL, 1e3])
def test_non_unit_axis_in_the_file(scale: float) -> None:
    data = clean()
    k = index(data, "B")
    axis = [scale * c for c in data["joints"][k]["axis"]]
    found = spec_warnings(with_axis(data, "B", axis))
    assert len(found) == 1, found
    assert found[0].startswith(f"test.yaml: joints[{k}].axis: the axis of joint 'B' has length ")
    length = float(found[0].split("has length ")[1].split(",")[0])
    assert length == pytest.approx(float(np.linalg.norm(axis)), rel=1e-8)
    assert "normalised" in found[0]


@pytest.mark.parametrize("scale", [1 + 0.5 * LENGTH_TOL, 1 - 0.5 * LENGTH_TOL])
def test_axes_nearly_unit_are_not_reported(scale: float) -> None:
    data = clean()
    axis = [scale * c for c in data["joints"][index(data, "B")]["axis"]]
    assert spec_warnings(with_axis(data, "B", axis)) == []


def test_every_problem_is_reported_once_in_file_order() -> None:
    data = clean()
    a = data["joints"][index(data, "A")]["axis"]
    b = data["joints"][index(data, "B")]["axis"]
    data = with_axis(data, "C", near(b, 1e-9))
    data = with_axis(data, "D", [-3.0 * c for c in a])  # antipodal to A, length 3
    found = spec_warnings(data, source=None)
    assert len(found) == 3 and not found[0].startswith("test.yaml")
    assert found[0].startswith(f"joints[{index(data, 'D')}].axis:")
    assert "'A' and 'D'" in found[1] and "antipodal" in found[1]
    assert "'B' and 'C'" in found[2] and "coincident" in found[2]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        built = mechanism_from_dict(data)
    assert degeneracy_warnings(data, built) == found


def test_the_warning_points_at_the_caller() -> None:
    data = with_axis(clean(), "B", [2.0, 0.0, 0.0])
    with pytest.warns(SpecWarning, match="has length 2") as record:
        mechanism_from_dict(data, "x.yaml")
    assert record[0].filename == __file__


def test_data_without_joint_lists_is_read_for_the_pose_only() -> None:
    mech = load_mechanism("four-bar")
    for data in (None, {}, {"joints": "x"}, {"joints": [None, {"axis": "x"}, {"axis": [1, True, 0]}]}):
        assert degeneracy_warnings(data, mech) == []


# ---------------------------------------------------------------------- clean input
@pytest.mark.parametrize("name", builtin_names())
def test_builtins_give_no_warning(name: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        mech = load_mechanism(name)
    assert degeneracy_warnings(parse_text(builtin_text(name), name), mech) == []


def test_the_families_give_no_warning() -> None:
    made = [
        families.four_bar(deg(60), deg(20), deg(50), deg(45), deg(30)),
        families.slider_crank(deg(60), deg(20), deg(50), deg(30)),
        families.five_r(deg(50), deg(40), deg(60), deg(60), deg(40), deg(80), deg(-70)),
        families.three_rrr(deg(60), deg(60), deg(50), deg(40), deg(60)),
    ]
    for data in made:
        assert spec_warnings(data) == []


# ---------------------------------------------------------------------- command line
def degenerate_file(tmp_path: Path) -> tuple[Path, dict[str, Any]]:
    data = clean()
    b = data["joints"][index(data, "B")]["axis"]
    data = with_axis(data, "C", near(b, 1e-8))
    data = with_axis(data, "A", [2.0 * c for c in data["joints"][index(data, "A")]["axis"]])
    path = tmp_path / "near.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path, data


def test_cli_prints_each_warning_once_and_exits_0(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path, _ = degenerate_file(tmp_path)
    for _ in range(2):  # a second run in the same process says it again
        assert main(["modes", str(path), "--json"]) == 0
        captured = capsys.readouterr()
        json.loads(captured.out)  # stdout is still one JSON object
        lines = captured.err.splitlines()
        assert len(lines) == 2, captured.err
        assert all(line.startswith(f"warning: {path}: joints[") for line in lines)
        assert "joint 'A' has length 2" in lines[0]
        assert "joints 'B' and 'C' of link 'coupler' have coincident axes" in lines[1]
        assert "SpecWarning" not in captured.err and "warnings.warn" not in captured.err


def test_cli_clean_file_prints_no_warning(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "clean.json"
    path.write_text(json.dumps(clean()), encoding="utf-8")
    assert main(["analyze", str(path)]) == 0
    assert capsys.readouterr().err == ""
    for name in builtin_names():
        assert main(["analyze", name, "--json"]) == 0
        assert capsys.readouterr().err == ""


def test_cli_warnings_in_a_real_process(tmp_path: Path) -> None:
    path, _ = degenerate_file(tmp_path)
    code = "import sys; from spherikin.cli import main; sys.exit(main())"
    proc = subprocess.run([sys.executable, "-c", code, "analyze", str(path)],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 2 and all(line.startswith("warning: ") for line in lines), proc.stderr
    assert "Traceback" not in proc.stderr and "SpecWarning" not in proc.stderr
    assert "singularity" in proc.stdout
