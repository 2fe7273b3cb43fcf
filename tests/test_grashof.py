"""The spherical Grashof class of a four-bar, against full-turn sweeps of its position analysis.

The class comes from the arcs alone (:mod:`spherikin.kinematics.grashof`). The independent
check builds each four-bar of a grid of arcs with :func:`spherikin.families.four_bar`,
turns its input through 360 degrees with the closed-form position analysis
(:func:`spherikin.position.closed_form_modes`), and calls the joint revolving where some
assembly mode closes at every sampled input angle. The joints B, C, D are the input joint
of the same loop with another link as the ground (the arcs rotated), so one sweep per arc
combination gives all four joints.
"""

from __future__ import annotations

import itertools
import json
import math
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from spherikin import families
from spherikin.cli import main
from spherikin.errors import InputError
from spherikin.kinematics.grashof import (
    ROLES,
    four_bar_arcs,
    four_bar_grashof,
    four_bar_roles,
    grashof_class,
    reduce_arcs,
)
from spherikin.position import closed_form_modes
from spherikin.spec import load_file, load_mechanism, mechanism_as_dict, mechanism_from_dict

GRID = range(10, 171, 20)
#: Absolute input angles of the sweep, degrees: every degree, 0 and 180 included
#: (where the diagonal B-D is shortest and longest).
SWEEP = np.arange(0.0, 360.0, 1.0)
TIE = 1e-6
#: The revolving joints (0 = A: ground-crank, 1 = B, 2 = C, 3 = D) -> the class.
CLASS_OF = {(): "triple-rocker", (0, 1): "crank-rocker", (0, 3): "double-crank", (1, 2): "double-rocker",
            (2, 3): "rocker-crank"}


def rad(*deg: float) -> list[float]:
    return [math.radians(d) for d in deg]


def closes_at(arcs: tuple[float, ...], step: float) -> tuple[float, dict[str, Any]] | None:
    """The first input angle (degrees, in steps of `step`) where the four-bar with these
    arcs (degrees) closes, and its file; None where it closes at none."""
    g, c, k, r = rad(*arcs)
    for start in np.arange(0.0, 360.0, step):
        try:
            return float(start), families.four_bar(g, c, k, r, math.radians(start))
        except InputError:
            continue
    return None


@cache
def input_revolves(arcs: tuple[float, ...]) -> bool | None:
    """Whether the input joint A of the four-bar with these arcs (degrees) turns fully:
    None where it closes at no input angle of a 1-degree grid."""
    found = closes_at(arcs, 10.0) or closes_at(arcs, 1.0)
    if found is None:
        return None
    start, data = found
    mech = mechanism_from_dict(data)
    modes = closed_form_modes(mech, {"A": np.radians(SWEEP - start)})
    assert modes is not None
    return bool(modes.valid.any(axis=-1).all())


def boundary_distance(arcs: tuple[int, ...]) -> tuple[float, float]:
    """|s + l - p - q| and |l - s - p - q| of the reduced arcs, radians."""
    s, p, q, lo = sorted(reduce_arcs(rad(*arcs)))
    return abs(s + lo - p - q), abs(lo - s - p - q)


def expected_full_turn(joints: tuple[int, ...]) -> tuple[str, ...]:
    """The rule of `full_turn`, from the revolving joints."""
    out = []
    if 0 in joints:
        out.append("crank")
    if 1 in joints and 2 in joints:
        out.append("coupler")
    if 3 in joints:
        out.append("rocker")
    return tuple(out)


def test_class_over_a_grid_of_arcs_agrees_with_full_turn_sweeps() -> None:
    compared = ties = closed_nowhere = 0
    seen: set[str] = set()
    for arcs in itertools.product(GRID, repeat=4):
        tie, fold = boundary_distance(arcs)
        if fold < TIE:
            continue  # closes only folded flat: a single pose
        try:
            result = grashof_class(rad(*arcs))
        except InputError:
            assert closes_at(arcs, 30.0) is None, arcs  # (a coarse check: it is the slow part)
            closed_nowhere += 1
            continue
        if tie < TIE:
            assert tie < 1e-9 and result.kind == "change point", (arcs, result)
            ties += 1
            continue
        revolving = [input_revolves(arcs[k:] + arcs[:k]) for k in range(4)]
        assert None not in revolving, arcs
        joints = tuple(k for k in range(4) if revolving[k])
        assert joints in CLASS_OF, (arcs, joints)
        assert result.kind == CLASS_OF[joints], (arcs, joints, result)
        assert result.grashof == bool(joints)
        assert result.full_turn == expected_full_turn(joints), (arcs, result)
        assert result.revolving == tuple((ROLES[k], ROLES[(k + 1) % 4]) for k in joints)
        compared += 1
        seen.add(result.kind)
    assert seen == set(CLASS_OF.values())
    assert compared > 2000 and ties > 1000 and closed_nowhere > 1000, (compared, ties, closed_nowhere)


def test_class_at_random_arcs_agrees_with_full_turn_sweeps() -> None:
    rng = np.random.default_rng(12)
    compared = 0
    while compared < 60:
        arcs = tuple(float(a) for a in rng.uniform(5, 175, 4))
        s, p, q, lo = sorted(reduce_arcs(rad(*arcs)))
        if min(abs(s + lo - p - q), abs(lo - s - p - q)) < math.radians(2):
            continue
        try:
            result = grashof_class(rad(*arcs))
        except InputError:
            continue
        revolving = [input_revolves(arcs[n:] + arcs[:n]) for n in range(4)]
        assert None not in revolving, arcs
        joints = tuple(n for n in range(4) if revolving[n])
        assert result.kind == CLASS_OF[joints], (arcs, joints, result)
        compared += 1


@pytest.mark.parametrize(("arcs", "reduced", "code"), [
    # the cases of four-bar-rs's test of its spherical reduction (degrees)
    ((80, 20, 60, 75), (80, 20, 60, 75), "GCRR"),
    ((30, 60, 60, 75), (30, 60, 60, 75), "GCCC"),
    ((80, 75, 25, 70), (80, 75, 25, 70), "GRCR"),
    ((85, 75, 65, 70), (85, 75, 65, 70), "RRR1"),
    ((100, 160, 120, 105), (80, 20, 60, 75), "GCRR"),
    ((120, 25, 110, 100), (60, 25, 70, 100), "GCRR"),
    ((155, 60, 70, 80), (25, 60, 70, 100), "GCCC"),
    ((155, 50, 65, 80), (25, 50, 65, 100), "RRR4"),
    ((60, 80, 25, 110), (60, 100, 25, 70), "GRCR"),
    ((100, 40, 90, 60), (80, 40, 90, 60), "GCRR"),
])
def test_the_reduction_of_four_bar_rs(arcs: tuple[int, ...], reduced: tuple[int, ...], code: str) -> None:
    result = grashof_class(rad(*arcs))
    assert [math.degrees(a) for a in result.reduced] == pytest.approx(reduced, abs=1e-12)
    assert result.code == code


def test_a_change_point_and_the_closing_check() -> None:
    parallelogram = grashof_class(rad(40, 70, 40, 70))
    assert parallelogram.kind == "change point" and not parallelogram.grashof
    assert parallelogram.full_turn == ("crank", "coupler", "rocker")  # every joint turns fully
    with pytest.raises(InputError, match="close the loop in no pose") as info:
        grashof_class(rad(10, 20, 30, 80))
    assert info.value.argument == "arcs"
    with pytest.raises(InputError):
        grashof_class([1.0, 2.0, 3.0])


def test_four_bar_arcs_of_the_builtin() -> None:
    mech = load_mechanism("four-bar")
    assert [math.degrees(a) for a in four_bar_arcs(mech)] == pytest.approx([60, 20, 55, 45], abs=1e-8)
    result = four_bar_grashof(mech)
    assert result is not None and result.kind == "crank-rocker" and result.full_turn == ("crank",)


def test_four_bar_arcs_of_a_file_made_by_new(tmp_path: Path) -> None:
    out = tmp_path / "fb.yaml"
    assert main(["new", "four-bar", "-o", str(out), "--ground", "30", "--crank", "60", "--coupler", "60",
                 "--rocker", "75", "--input-angle", "40"]) == 0
    mech = load_file(out)
    assert [math.degrees(a) for a in four_bar_arcs(mech)] == pytest.approx([30, 60, 60, 75], abs=1e-8)
    result = four_bar_grashof(mech)
    assert result is not None and result.kind == "double-crank" and result.full_turn == ("crank", "rocker")


def test_four_bar_arcs_of_a_renamed_reordered_hand_written_four_bar() -> None:
    data = mechanism_as_dict(load_mechanism("four-bar"))
    names = {"ground": "base", "crank": "arm", "coupler": "link", "rocker": "lever"}
    joints = {"A": "J1", "B": "J2", "C": "J3", "D": "J4"}
    data["frame"] = "base"
    data["links"] = ["lever", "link", "base", "arm"]
    data["joints"] = [
        {**j, "name": joints[j["name"]], "links": [names[n] for n in reversed(j["links"])]}
        for j in reversed(data["joints"])
    ]
    data["joints"][1]["axis"] = [-c for c in data["joints"][1]["axis"]]  # J3 (C) reversed
    data["inputs"] = [{"joint": "J1"}]
    data["output"] = {"link": "lever", "reference": "base"}
    mech = mechanism_from_dict(data)
    roles = four_bar_roles(mech)
    assert roles is not None and roles.links == ("base", "arm", "link", "lever")
    # the reversed axis at C complements the coupler and rocker arcs
    assert [math.degrees(a) for a in four_bar_arcs(mech)] == pytest.approx([60, 20, 125, 135], abs=1e-8)
    result = four_bar_grashof(mech)
    assert result is not None and result.kind == "crank-rocker" and result.full_turn == ("arm",)
    assert result.revolving == (("base", "arm"), ("arm", "link"))


@pytest.mark.parametrize("name", ["slider-crank", "5r", "shaper", "watt", "3-rrr"])
def test_four_bar_arcs_of_other_mechanisms_is_none(name: str) -> None:
    mech = load_mechanism(name)
    assert four_bar_arcs(mech) is None and four_bar_grashof(mech) is None


def test_analyze_json_has_grashof_only_for_a_four_bar(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", "four-bar", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["grashof"] == {"class": "crank-rocker", "full_turn": ["crank"]}
    assert main(["analyze", "four-bar", "--json", "--input", "A=40"]) == 0
    assert json.loads(capsys.readouterr().out)["grashof"] == data["grashof"]
    for name in ("slider-crank", "5r"):
        assert main(["analyze", name, "--json"]) == 0
        assert "grashof" not in json.loads(capsys.readouterr().out)


def test_analyze_text_prints_the_class(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", "four-bar"]) == 0
    assert "spherical Grashof class: crank-rocker (GCRR); turns fully: crank" in capsys.readouterr().out


def test_new_prints_the_class_and_refuses_to_overwrite(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "fb.yaml"
    dims = ["--ground", "60", "--crank", "20", "--coupler", "55", "--rocker", "45", "--input-angle", "30"]
    assert main(["new", "four-bar", "-o", str(out), *dims]) == 0
    printed = capsys.readouterr().out
    assert f"wrote {out}" in printed and "crank-rocker" in printed and "turns fully: crank" in printed
    before = out.read_text()
    other = ["--ground", "30", "--crank", "60", "--coupler", "60", "--rocker", "75", "--input-angle", "30"]
    assert main(["new", "four-bar", "-o", str(out), *other]) == 2
    captured = capsys.readouterr()
    assert str(out) in captured.err and "--force" in captured.err and "exists" in captured.err
    assert out.read_text() == before
    assert main(["new", "four-bar", "-o", str(out), *other, "--force"]) == 0
    assert "double-crank" in capsys.readouterr().out
    assert out.read_text() != before
