"""Change-point linkages and branch points, checked against the geometry.

A spherical four-bar (or slider-crank) on the Grashof equality s + l = p + q has a flat
pose: at an input angle of 0 or 180 degrees all four axes lie on one great circle, and
the open and crossed branches meet there (a type III pose). Its input angle is computed
here from the arcs alone (the law of cosines for the arc B-D), independently of the
position analysis, and `sweep`, `trace`, `analyze` and the continuation must find it as
one pose, of type III, on any grid and from any file pose. Dead centres (a dyad's
discriminant crossing zero) are checked against their closed form too.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from spherikin import families
from spherikin.analysis import analyze_pose
from spherikin.cli import main
from spherikin.position import solve_pose
from spherikin.position.closed_form import (
    closed_form_links,
    discriminant_slopes,
    dyad_plan,
    file_signs,
)
from spherikin.spec import load_mechanism, mechanism_from_dict
from spherikin.sweeps.locate import locate_1d
from spherikin.sweeps.poser import Poser
from spherikin.tolerances import BRANCH_TOL

R = math.radians

#: (family, arcs in degrees): ground A-D, crank A-B, coupler B-C, rocker (guide radius) C-D.
DESIGNS = [
    ("four-bar", (60.0, 30.0, 50.0, 40.0)),      # flat at 180: B-D = ground + crank = coupler + rocker
    ("four-bar", (60.0, 20.0, 80.0, 40.0)),      # flat at 0: B-D = ground - crank = coupler - rocker
    ("slider-crank", (60.0, 30.0, 60.0, 90.0)),  # flat at 0, on a great-circle guide
]
#: File poses: the input angle of the file, degrees.
POSES = (100.0, 230.0, 17.3)


def flat_angle(arcs: tuple[float, ...]) -> float:
    """The absolute input angle (degrees, 0 or 180) at which A, B, C, D lie on one great
    circle, from the arcs: B is then on the great circle A-D, at the arc B-D of the law of
    cosines, and C lies on it too only where B-D is coupler + rocker or their difference."""
    g, a, b, c = (R(x) for x in arcs)
    hits = []
    for theta in (0.0, 180.0):
        bd = math.acos(math.cos(g) * math.cos(a) + math.sin(g) * math.sin(a) * math.cos(R(theta)))
        if any(abs(bd - t) < 1e-12 for t in (b + c, abs(b - c), 2 * math.pi - b - c)):
            hits.append(theta)
    assert len(hits) == 1, hits
    return hits[0]


def test_designs_are_change_points() -> None:
    for _, arcs in DESIGNS:
        s = sorted(arcs)
        assert s[0] + s[3] == pytest.approx(s[1] + s[2], abs=1e-12)


def write_design(tmp_path: Path, family: str, arcs: tuple[float, ...], pose: float) -> Path:
    path = tmp_path / f"{family}-{pose}.yaml"
    g, a, b, c = arcs
    args = ["new", family, "--ground", repr(g), "--crank", repr(a), "--coupler", repr(b)]
    args += ["--rocker", repr(c)]
    assert main([*args, "--input-angle", repr(pose), "--out", str(path), "--force"]) == 0
    return path


def wrap(deg: float) -> float:
    """Degrees into (-180, 180]."""
    out = math.remainder(deg, 360.0)
    return 180.0 if out == -180.0 else out


def run_json(args: list[str], capsys: pytest.CaptureFixture[str]) -> dict[str, Any]:
    capsys.readouterr()
    status = main(args)
    out, err = capsys.readouterr()
    assert status == 0, err
    return json.loads(out)


@pytest.mark.parametrize("design", range(len(DESIGNS)))
@pytest.mark.parametrize("pose", POSES)
def test_sweep_finds_one_type_iii_pose_at_the_flat_pose(design: int, pose: float, tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    family, arcs = DESIGNS[design]
    flat = flat_angle(arcs)
    path = write_design(tmp_path, family, arcs, pose)
    # three grids (absolute angles): a sample on the flat pose, one next to it by rounding
    # (start + 128 steps of 0.7), and one whose samples fall about it differently per case
    grids = [(flat - 45.0, flat + 45.0, 0.5), (flat - 89.6, flat + 90.0, 0.7),
             (flat - 33.3 - 0.1 * design, flat + 47.0, 1.3 + 0.01 * POSES.index(pose))]
    for k, (start, stop, step) in enumerate(grids):
        out = tmp_path / f"s{k}.nc"
        data = run_json(["sweep", str(path), "--input", f"A@{start!r}:{stop!r}:{step!r}", "--out", str(out),
                         "--json"], capsys)
        near = [s for s in data["singular"] if abs(wrap(s["absolute"]["A"] - flat)) < 5.0]
        assert len(near) == 1, (grids[k], data["singular"])
        assert near[0]["type"] == "III"
        assert abs(wrap(near[0]["absolute"]["A"] - flat)) <= 1e-10
        assert abs(wrap(near[0]["A"] - (flat - pose))) <= 1e-10


@pytest.mark.parametrize("design", range(len(DESIGNS)))
@pytest.mark.parametrize("pose", POSES)
def test_analyze_and_continuation_at_the_flat_pose(design: int, pose: float, tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    family, arcs = DESIGNS[design]
    flat = flat_angle(arcs)
    path = write_design(tmp_path, family, arcs, pose)
    offset = wrap(flat - pose)
    data = run_json(["analyze", str(path), "--input", f"A={offset!r}", "--json"], capsys)
    assert data["singularity"]["type"] == "III"
    mech = load_mechanism(str(path))
    # the continuation from the file's pose stops at the branch point, located to 1e-12 rad
    direction = 1.0 if offset > 0 else -1.0
    beyond = solve_pose(mech, {"A": R(offset) + direction * 1e-3})
    assert not beyond.success
    assert beyond.dead_centre is not None and beyond.dead_centre.kind == "branch point"
    assert abs(beyond.dead_centre.values["A"] - R(offset)) <= 1e-12
    assert "beyond a branch point" in beyond.reason
    # at the branch point: reached, to full precision, with all four axes on one great circle
    for target in (R(offset), R(offset) + direction * 0.5 * BRANCH_TOL, R(offset) - direction * 0.5 * BRANCH_TOL):
        at = solve_pose(mech, {"A": target})
        assert at.success, at.reason
        assert at.residual <= 1e-14
        assert "at a branch point" in at.method
        normal = np.cross(at.axes[0], at.axes[3])
        normal /= np.linalg.norm(normal)
        assert np.max(np.abs(at.axes @ normal)) <= 1e-12
        assert analyze_pose(mech, at.axes).singularity.type == "III"


@pytest.mark.parametrize("design", range(len(DESIGNS)))
def test_trace_meets_one_branch_point_at_the_flat_pose(design: int, tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    family, arcs = DESIGNS[design]
    flat = flat_angle(arcs)
    pose = POSES[design]
    path = write_design(tmp_path, family, arcs, pose)
    offset = wrap(flat - pose)
    for start, stop, step in ((offset - 10.0, offset + 10.0, 1.0), (offset - 10.3, offset + 10.0, 0.7)):
        if offset < 0:  # from the file's pose towards the flat pose
            start, stop, step = stop, start, -step
        data = run_json(["trace", str(path), "--input", f"A={start!r}:{stop!r}:{step!r}", "--json"], capsys)
        dead = data["dead_centres"]
        assert len(dead) == 1 and dead[0]["kind"] == "branch point"
        assert abs(dead[0]["inputs_deg"]["A"] - offset) <= 1e-10
        for s in data["steps"]:
            passed = (s["inputs_deg"]["A"] - offset) * math.copysign(1.0, offset)
            assert s["assembled"] == (passed <= 1e-9)
            if abs(passed) <= 1e-9:
                assert s["type"] == "III"


def fold_angles(arcs: tuple[float, ...]) -> list[float]:
    """The crank's dead centres (absolute, degrees, both signs): where the arc B-D (law of
    cosines) is coupler + rocker or their difference, so that C is on the great circle B-D."""
    g, a, b, c = (R(x) for x in arcs)
    out = []
    for t in (b + c, abs(b - c)):
        v = (math.cos(t) - math.cos(g) * math.cos(a)) / (math.sin(g) * math.sin(a))
        if abs(v) <= 1:
            out += [math.degrees(math.acos(v)), -math.degrees(math.acos(v))]
    return out


def test_dead_centres_located_and_typed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    arcs = (60.0, 50.0, 40.0, 45.0)  # non-Grashof: the crank stops at two dead centres
    folds = fold_angles(arcs)
    assert len(folds) == 2
    path = write_design(tmp_path, "four-bar", arcs, 60.0)
    data = run_json(["sweep", str(path), "--input", "A@-180:180:0.7", "--out", str(tmp_path / "s.nc"), "--json"],
                    capsys)
    for fold in folds:
        near = [s for s in data["singular"] if abs(s["absolute"]["A"] - fold) < 1.0]
        assert len(near) == 1
        assert near[0]["type"] == "II"  # analysed at the fold itself, not ~1e-7 rad from it
        assert abs(R(near[0]["absolute"]["A"] - fold)) <= 1e-12
    mech = load_mechanism(str(path))
    for fold in folds:
        offset = R(fold - 60.0)
        sol = solve_pose(mech, {"A": offset * 1.01})
        assert sol.dead_centre is not None and sol.dead_centre.kind == "fold"
        assert abs(sol.dead_centre.values["A"] - offset) <= 1e-12
        assert "beyond the dead centre" in sol.reason
        # at the dead centre (to rounding of the closed form): reached there, analysed as type II
        for target in (offset, offset + math.copysign(1e-16, offset)):
            at = solve_pose(mech, {"A": target})
            assert at.success and "at a dead centre" in at.method, at.reason
            assert at.residual <= 1e-14
            assert analyze_pose(mech, at.axes).singularity.type == "II"
        data = run_json(["analyze", str(path), "--input", f"A={math.degrees(offset)!r}", "--json"], capsys)
        assert data["singularity"]["type"] == "II"


@pytest.mark.parametrize(("defect", "xtol"), [(-1e-9, 1e-10), (-1e-6, 1e-12)])
def test_fold_pairs_just_short_of_a_change_point(defect: float, xtol: float) -> None:
    """Coupler shortened by `defect` (radians): the flat pose opens into an unassembled
    gap far narrower than the samples, whose two dead centres are found all the same.
    (Each is conditioned like 1 / the gap, about 1e-4 rad wide at a defect of 1e-9: a
    discriminant known to 1e-16 fixes its root to about 1e-12 there, and so does the
    arccos of the closed form near 180 degrees.)"""
    arcs = (60.0, 30.0, 50.0 + math.degrees(defect), 40.0)
    g, a, b, c = (R(x) for x in arcs)
    mech = mechanism_from_dict(families.four_bar(g, a, b, c, R(100.0)))
    poser = Poser(mech)
    theta = np.radians(np.arange(-179.65, 180.0, 0.7))
    axes = poser.poses(theta[:, None])[0]
    if defect > -1e-8:
        assert np.all(np.isfinite(axes))  # no sample falls into the gap
    found = locate_1d(mech, poser, np.zeros(1), 0, theta, axes)
    near = [s for s in found if abs(s.values[0] - R(80.0)) < 0.01]
    expected = sorted(R(wrap(f - 100.0)) for f in fold_angles(arcs) if abs(abs(f) - 180.0) < 1.0)
    assert len(near) == 2 and len(expected) == 2
    for s, e in zip(near, expected):
        assert s.type == "II"
        assert abs(s.values[0] - e) <= xtol


@pytest.mark.parametrize("name", ["four-bar", "slider-crank", "shaper", "watt", "5r"])
def test_discriminant_slopes_match_finite_differences(name: str) -> None:
    mech = load_mechanism(name)
    plan = dyad_plan(mech)
    assert plan is not None
    signs = file_signs(mech, plan)
    assert signs is not None
    vec = np.random.default_rng(7).uniform(-0.3, 0.3, (6, len(mech.inputs)))
    for index in range(len(mech.inputs)):
        disc, slope = discriminant_slopes(mech, plan, vec, signs, index)
        assert np.allclose(disc, closed_form_links(mech, plan, vec, signs)[1], atol=1e-15, rtol=0)
        h = 1e-5
        step = np.zeros(len(mech.inputs))
        step[index] = h
        d = [closed_form_links(mech, plan, vec + k * step, signs)[1] for k in (-2, -1, 1, 2)]
        fd = (d[0] - 8 * d[1] + 8 * d[2] - d[3]) / (12 * h)  # fourth order
        assert np.allclose(slope, fd, atol=1e-9, rtol=0)
