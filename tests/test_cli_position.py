"""The position commands: `trace`, `modes` and `analyze --input`.

Tables are checked for what they must say; numbers are checked through `--json` and
`--out` CSV against the library and against closed-form dead centres.
"""

from __future__ import annotations

import csv
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from spherikin import families
from spherikin.analysis import analyze_pose
from spherikin.cli import main
from spherikin.model import Mechanism
from spherikin.position import closed_form_modes, solve_inputs
from spherikin.spec import builtin_names, load_mechanism, mechanism_from_dict

deg = math.radians
ARCS = {"ground": deg(60), "crank": deg(20), "coupler": deg(50), "rocker": deg(45)}


@pytest.fixture(autouse=True)
def _wide_console(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "250")


def write(tmp_path: Path, data: dict, name: str) -> str:
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return str(path)


def crank_rocker(tmp_path: Path) -> str:
    return write(tmp_path, families.four_bar(**ARCS, input_angle=deg(30)), "crank-rocker")


def rocker_driven(tmp_path: Path) -> tuple[str, Mechanism]:
    data = families.four_bar(**ARCS, input_angle=deg(30))
    data["inputs"] = [{"joint": "D"}]
    return write(tmp_path, data, "rocker-driven"), mechanism_from_dict(data)


def rocker_limit(mech: Mechanism) -> float:
    """First dead centre of input D upwards: arc A-C = AB + BC or |AB - BC| (closed form)."""
    a, b, c0, d = mech.axes
    ab, bc = math.acos(a @ b), math.acos(b @ c0)
    k0 = (a @ d) * (c0 @ d)
    k1, k2 = a @ c0 - k0, a @ np.cross(d, c0)
    roots = []
    for target in (math.cos(ab + bc), math.cos(abs(ab - bc))):
        amp = math.hypot(k1, k2)
        if abs(target - k0) <= amp:
            base, width = math.atan2(-k2, k1), math.acos((target - k0) / amp)
            roots += [base + width, base - width]
    return min(r % (2 * math.pi) for r in roots)


# ---------------------------------------------------------------------- trace
def test_trace_table_over_a_full_turn(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = crank_rocker(tmp_path)
    assert main(["trace", path, "--input", "A=0:360:30"]) == 0
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if re.match(r"^│\s+\d+ │", line)]
    assert len(rows) == 13
    assert all(" yes " in row for row in rows)
    assert "dead centre" not in out and "not assembled" not in out


def test_trace_csv_matches_the_library(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = crank_rocker(tmp_path)
    out = tmp_path / "path.csv"
    assert main(["trace", path, "--input", "A=-90:90:15", "--out", str(out)]) == 0
    assert "wrote 13 steps" in capsys.readouterr().out
    mech = load_mechanism(path)
    with out.open(newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert [float(r["A_deg"]) for r in rows] == pytest.approx(list(range(-90, 91, 15)))
    for r in rows:
        assert r["assembled"] == "yes"
        axes = np.array([[float(r[f"{j.name}_{c}"]) for c in "xyz"] for j in mech.joints])
        expected = solve_inputs(mech, {"A": deg(float(r["A_deg"]))})
        np.testing.assert_allclose(axes, expected, atol=1e-12)
        data = analyze_pose(mech, expected).as_dict()
        if data.get("ratio") is not None:
            assert float(r["ratio"]) == pytest.approx(data["ratio"], rel=1e-9)
        sing = data.get("singularity")
        if isinstance(sing, dict):
            assert r["singularity"] == sing["type"]


def test_trace_reports_the_dead_centre_and_unreachable_steps(tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    path, mech = rocker_driven(tmp_path)
    limit = math.degrees(rocker_limit(mech))
    assert main(["trace", path, "--input", "D=0:10:1"]) == 0  # unreachable steps are not fatal
    out = capsys.readouterr().out
    found = re.search(r"dead centre at D = ([-0-9.e+]+) deg \(first met by step (\d+)\)", out)
    assert found, out
    assert float(found.group(1)) == pytest.approx(limit, abs=1e-6)
    assert int(found.group(2)) == math.floor(limit) + 1
    assert re.search(rf"not assembled.* at steps {math.floor(limit) + 1}-10: beyond the dead centre", out)
    csv_path = tmp_path / "out.csv"
    assert main(["trace", path, "--input", "D=0:10:1", "--out", str(csv_path)]) == 0
    capsys.readouterr()
    with csv_path.open(newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert [r["assembled"] == "yes" for r in rows] == [k < limit for k in range(11)]
    assert all("beyond the dead centre" in r["reason"] for r in rows if r["assembled"] == "no")


def test_trace_two_inputs_move_together_and_held_inputs(tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    data = families.five_r(deg(50), deg(40), deg(60), deg(60), deg(40), deg(80), deg(-70))
    path = write(tmp_path, data, "five")
    out = tmp_path / "five.csv"
    assert main(["trace", path, "--input", "A1=0:20:5", "--input", "A2=0:-20:-5", "--out", str(out)]) == 0
    assert main(["trace", path, "--input", "A1=0:20:5", "--input", "A2=7"]) == 0
    capsys.readouterr()
    with out.open(newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert [(float(r["A1_deg"]), float(r["A2_deg"])) for r in rows] == [(5.0 * k, -5.0 * k) for k in range(5)]


@pytest.mark.parametrize("args, message", [
    (["--input", "A=0:10"], "START:STOP:STEP"),
    (["--input", "Z=0:10:1"], "not an input joint"),
    (["--input", "A=0:10:-1"], "STEP"),
    (["--input", "A=5"], "at least one NAME=START:STOP:STEP"),
])
def test_trace_bad_input_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str],
                                 message: str) -> None:
    assert main(["trace", crank_rocker(tmp_path), *args]) == 2
    captured = capsys.readouterr()
    assert message in captured.err and "Traceback" not in captured.err + captured.out


def test_trace_ranges_of_different_lengths_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, families.five_r(deg(50), deg(40), deg(60), deg(60), deg(40), deg(80), deg(-70)), "f")
    assert main(["trace", path, "--input", "A1=0:20:5", "--input", "A2=0:20:10"]) == 2
    assert "same number of steps" in capsys.readouterr().err


# ---------------------------------------------------------------------- unreachable inputs
def test_unreachable_input_exits_3_with_a_message(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path, mech = rocker_driven(tmp_path)
    limit = math.degrees(rocker_limit(mech))
    assert main(["analyze", path, "--input", "D=120"]) == 3
    captured = capsys.readouterr()
    assert "input D = 120 deg is beyond the dead centre at" in captured.err
    shown = float(re.search(r"dead centre at ([-0-9.e+]+) deg", captured.err).group(1))
    assert shown == pytest.approx(limit, abs=1e-6)
    assert "Traceback" not in captured.err + captured.out
    # inputs where no assembly mode exists at all
    assert main(["modes", path, "--input", "D=120"]) == 3
    captured = capsys.readouterr()
    assert "cannot be assembled at D = 120 deg" in captured.err and "Traceback" not in captured.err


def test_unreachable_input_in_a_real_process(tmp_path: Path) -> None:
    path, _ = rocker_driven(tmp_path)
    code = "import sys; from spherikin.cli import main; sys.exit(main())"
    proc = subprocess.run([sys.executable, "-c", code, "analyze", path, "--input", "D=120"],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 3
    assert "beyond the dead centre" in proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout


# ---------------------------------------------------------------------- modes
def test_modes_json_lists_both_modes_and_marks_the_branch(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = crank_rocker(tmp_path)
    assert main(["modes", path, "--input", "A=40", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    mech = load_mechanism(path)
    assert data["count"] == 2 and data["method"] == "closed form"
    assert data["inputs_deg"] == {"A": 40.0}
    poses = np.array([[m["pose"][j.name] for j in mech.joints] for m in data["modes"]])
    cf = closed_form_modes(mech, {"A": deg(40)})
    for pose in cf.axes:
        assert np.min(np.max(np.abs(poses - pose), axis=(-1, -2))) < 1e-12
    branch = data["branch"]
    assert data["modes"][branch]["branch"] is True
    np.testing.assert_allclose(poses[branch], solve_inputs(mech, {"A": deg(40)}), atol=1e-12)
    assert main(["modes", path, "--input", "A=40"]) == 0
    out = capsys.readouterr().out
    assert "2 assembly mode(s)" in out and "the branch of the file's pose" in out


def test_modes_of_the_agile_eye_are_eight(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, families.agile_eye(), "agile-eye")
    assert main(["modes", path, "--input", "A1=10", "--input", "A2=-20", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["count"] == 8 and data["method"] == "multi-start"
    assert all(m["residual"] < 1e-12 for m in data["modes"])


# ---------------------------------------------------------------------- every built-in
@pytest.mark.parametrize("name", builtin_names())
def test_every_builtin_works_with_analyze_trace_and_modes(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    mech = load_mechanism(name)
    first = mech.inputs[0]
    inputs = [arg for inp in mech.inputs for arg in ("--input", f"{inp}=3")]
    assert main(["analyze", name, *inputs, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    expected = solve_inputs(mech, {inp: deg(3) for inp in mech.inputs})
    np.testing.assert_allclose([data["pose"][j.name] for j in mech.joints], expected, atol=1e-12)
    assert main(["trace", name, "--input", f"{first}=0:6:3"]) == 0
    out = capsys.readouterr().out
    assert len([line for line in out.splitlines() if re.match(r"^│\s+\d+ │", line)]) == 3
    assert main(["modes", name, *inputs, "--json"]) == 0
    modes = json.loads(capsys.readouterr().out)
    assert modes["count"] >= 1 and modes["branch"] is not None
    got = np.array([[m["pose"][j.name] for j in mech.joints] for m in modes["modes"]])[modes["branch"]]
    np.testing.assert_allclose(got, expected, atol=1e-10)
