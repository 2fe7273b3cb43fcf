"""Mechanism files that give dimensions instead of axes (docs/file-format.md).

The truth is measured here, never taken from the assembly: arcs by numpy arccos of the
axes' dot products, absolute angles by arctan2 from the rule of the file format, poses
compared after the best-fit rotation (scipy's Rotation.align_vectors). Every built-in
is rebuilt from its own arcs and angles, and so are random mechanisms of every topology
with a random frame, joint order and inputs.
"""

from __future__ import annotations

import copy
import math
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from measure import absolute_angle, arc, axes_of, carried, dimensioned, dimensions_of, fit_error
from randmech import KINDS, mechanism_dict, random_mechanism
from spherikin.assembly import assemble
from spherikin.assembly.shapes import link_shape
from spherikin.cli import main
from spherikin.errors import SpecError
from spherikin.model import Mechanism
from spherikin.spec import (
    builtin_names,
    builtin_text,
    load_file,
    mechanism_as_dict,
    mechanism_from_dict,
    parse_text,
)

ROOT = Path(__file__).resolve().parents[1]
TOL = 1e-9


def builtin(name: str) -> tuple[dict[str, Any], Mechanism]:
    data = parse_text(builtin_text(name), name)
    return data, mechanism_from_dict(data)


def file_of(mech: Mechanism) -> dict[str, Any]:
    return mechanism_as_dict(mech)


# ---------------------------------------------------------------------- the built-ins
@pytest.mark.parametrize("name", builtin_names())
def test_every_builtin_is_rebuilt_from_its_arcs_and_angles(name: str) -> None:
    data, mech = builtin(name)
    rebuilt = mechanism_from_dict(dimensioned(data, dimensions_of(mech)))
    assert [j.name for j in rebuilt.joints] == [j.name for j in mech.joints]
    assert fit_error(mech.axes, rebuilt.axes) < TOL
    # every arc of every link and every input angle, measured on the rebuilt pose
    got, want = axes_of(rebuilt), axes_of(mech)
    for link in mech.links:
        js = carried(mech, link)
        for k, a in enumerate(js):
            for b in js[k + 1:]:
                assert abs(arc(got[a], got[b]) - arc(want[a], want[b])) < 1e-7
    for joint in mech.inputs:
        assert abs(absolute_angle(rebuilt, joint) - absolute_angle(mech, joint)) < 1e-7
    # a slider's block pin is its first other joint brought onto the guide, as in the built-ins
    for j, original in zip(rebuilt.joints, mech.joints):
        if j.type == "slider":
            rotation = np.linalg.lstsq(rebuilt.axes, mech.axes, rcond=None)[0].T
            assert np.allclose(rotation @ np.array(j.at), original.at, atol=1e-7)


def test_a_parallel_mechanism_is_solved_numerically_and_a_six_bar_is_not() -> None:
    for name, numeric in (("3-rrr", True), ("watt", False), ("stephenson", False), ("shaper", False)):
        _, mech = builtin(name)
        dims = dimensions_of(mech)
        done = assemble(mech.frame, mech.links, [(j.name, j.type, j.links) for j in mech.joints], mech.inputs, dims)
        assert bool(done.numeric) is numeric, name
        assert fit_error(mech.axes, done.axes) < TOL


def test_the_branch_of_a_dyad_picks_its_side() -> None:
    """Flipping the branch of the four-bar's C gives the other assembly: the angle at C
    changes sign, every arc stays."""
    data, mech = builtin("four-bar")
    dims = dimensions_of(mech, branches=False)
    for sign in (1, -1):
        d = copy.deepcopy(dims)
        d["branches"] = {"C": sign}
        got = mechanism_from_dict(dimensioned(data, d))
        assert math.copysign(1, absolute_angle(got, "C")) == sign
        ax = axes_of(got)
        assert abs(arc(ax["B"], ax["C"]) - dims["arcs"]["coupler"]["B-C"]) < 1e-9
        assert abs(arc(ax["C"], ax["D"]) - dims["arcs"]["rocker"]["C-D"]) < 1e-9
        assert abs(absolute_angle(got, "A") - dims["angles"]["A"]) < 1e-9


def test_a_side_picks_the_mirror_image_of_a_ternary_link() -> None:
    data, mech = builtin("watt")
    dims = dimensions_of(mech)
    for side in (1, -1):
        d = copy.deepcopy(dims)
        d["sides"] = {"ground": side, "rocker": dims["sides"]["rocker"]}
        d["branches"] = {}
        try:
            got = mechanism_from_dict(dimensioned(data, d))
        except SpecError as exc:  # the mirrored ground may not close the second loop
            assert "do not close" in str(exc)
            continue
        ax = axes_of(got)
        assert np.sign(np.linalg.det(np.array([ax["A"], ax["D"], ax["G"]]))) == side


def test_the_default_placement_and_a_given_one() -> None:
    data, mech = builtin("four-bar")
    dims = dimensions_of(mech)
    got = axes_of(mechanism_from_dict(dimensioned(data, dims)))
    g = math.radians(dims["arcs"]["ground"]["A-D"])
    np.testing.assert_allclose(got["A"], [math.cos(g / 2), -math.sin(g / 2), 0], atol=1e-15)
    np.testing.assert_allclose(got["D"], [math.cos(g / 2), math.sin(g / 2), 0], atol=1e-15)
    dims["placement"] = {"D": [0, 0, 2], "A": [0, 1, 1]}
    got = axes_of(mechanism_from_dict(dimensioned(data, dims)))
    np.testing.assert_allclose(got["D"], [0, 0, 1], atol=1e-15)
    assert abs(got["A"][0]) < 1e-15 and got["A"][1] > 0  # on the great circle from D toward (0, 1, 1)
    assert abs(arc(got["A"], got["D"]) - dims["arcs"]["ground"]["A-D"]) < 1e-9
    dims["placement"] = {"A": [0, 0, 1]}  # one joint: the default placement, turned
    got = axes_of(mechanism_from_dict(dimensioned(data, dims)))
    np.testing.assert_allclose(got["A"], [0, 0, 1], atol=1e-15)


def test_mechanism_as_dict_writes_the_assembled_axes() -> None:
    data, mech = builtin("stephenson")
    rebuilt = mechanism_from_dict(dimensioned(data, dimensions_of(mech)))
    out = mechanism_as_dict(rebuilt)
    assert "dimensions" not in out and all("axis" in j for j in out["joints"])
    assert mechanism_from_dict(out) == rebuilt


@pytest.mark.parametrize("seed", range(24))
def test_random_mechanisms_are_rebuilt(seed: int) -> None:
    """Any topology, frame, joint order, link order in joints and inputs; guesses (the
    absolute angles rounded to 5 degrees) tell apart the poses that branches cannot."""
    rng = np.random.default_rng(1000 + seed)
    mech = random_mechanism(rng, KINDS)
    dims = dimensions_of(mech)
    dims["guesses"] = {j.name: 5 * round(a / 5) for j in mech.joints if (a := absolute_angle(mech, j.name)) is not None}
    rebuilt = mechanism_from_dict(dimensioned(file_of(mech), dims))
    assert fit_error(mech.axes, rebuilt.axes) < TOL


def test_a_quaternary_link_needs_a_side_per_joint_where_its_arcs_leave_one() -> None:
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(4, 3))
    pts /= np.linalg.norm(pts, axis=1, keepdims=True)
    names = ["P", "Q", "R", "S"]
    arcs = {(i, j): math.acos(float(pts[i] @ pts[j])) for i in range(4) for j in range(i + 1, 4)}
    sides = [int(np.sign(np.linalg.det(pts[[0, 1, m]]))) for m in (2, 3)]
    five = {k: v for k, v in arcs.items() if k != (2, 3)}  # 2k - 3 = 5 arcs
    shape = link_shape("plate", range(4), five, names, sides, "dimensions.arcs.plate")
    got = np.array([shape[k] for k in range(4)])
    assert fit_error(pts, got) < 1e-12
    with pytest.raises(SpecError, match="leave the side of joint"):
        link_shape("plate", range(4), five, names, sides[0], "dimensions.arcs.plate")
    six = link_shape("plate", range(4), arcs, names, sides[0], "dimensions.arcs.plate")  # all pairs: one sign
    assert fit_error(pts, np.array([six[k] for k in range(4)])) < 1e-12


# ---------------------------------------------------------------------- bad files
def four_bar_dims(**change: Any) -> dict[str, Any]:
    data, mech = builtin("four-bar")
    dims = dimensions_of(mech, branches=False)
    for key, value in change.items():
        if value is None:
            dims.pop(key)
        else:
            dims[key] = value
    return dimensioned(data, dims)


def watt_dims(edit: Any) -> dict[str, Any]:
    data, mech = builtin("watt")
    dims = dimensions_of(mech)
    edit(dims)
    return dimensioned(data, dims)


def _drop(link: str, pair: str) -> Any:
    return lambda d: d["arcs"][link].pop(pair)


def _set(link: str, pair: str, value: float) -> Any:
    return lambda d: d["arcs"][link].__setitem__(pair, value)


BAD = [
    ("arcs that cannot close", four_bar_dims(arcs={"ground": {"A-D": 70}, "crank": {"A-B": 10},
                                                   "coupler": {"B-C": 20}, "rocker": {"C-D": 20}}),
     "dimensions", r"do not close at joint 'C': it is 20 degrees from 'B' on link 'coupler' and 20 from 'D'"),
    ("a triangle that cannot close", watt_dims(_set("rocker", "C-E", 100.0)), "dimensions.arcs.rocker",
     r"the arcs of link 'rocker' do not close: joint 'E' cannot be"),
    ("a missing arc of a ternary link", watt_dims(_drop("rocker", "C-E")), "dimensions.arcs.rocker",
     r"do not make it rigid: joint 'E' has an arc to only E-D"),
    ("a link without arcs", watt_dims(lambda d: d["arcs"].pop("coupler")), "dimensions.arcs",
     r"no arcs for link 'coupler' \(joints B, C\)"),
    ("an unknown joint", watt_dims(lambda d: d["arcs"]["rod"].update({"E-Z": 30})), "dimensions.arcs.rod.E-Z",
     r"'Z' is not a joint of the mechanism, nor of link 'rod'; its joints are E, F"),
    ("a joint of another link", watt_dims(lambda d: d["arcs"]["rod"].update({"E-A": 30})),
     "dimensions.arcs.rod.E-A", r"'A' is a joint, but not one of link 'rod'"),
    ("no '-' in a pair", watt_dims(lambda d: d["arcs"]["rod"].update({"EF": 30})), "dimensions.arcs.rod.EF",
     r"expected two joints of link 'rod' joined by '-'"),
    ("an arc given twice", watt_dims(lambda d: d["arcs"]["rod"].update({"F-E": 57})), "dimensions.arcs.rod.F-E",
     r"the arc E-F is given twice"),
    ("an unknown link", watt_dims(lambda d: d["arcs"].update({"moon": {"A-B": 1}})), "dimensions.arcs.moon",
     r"unknown link 'moon'"),
    ("a ternary link of coaxial joints", watt_dims(lambda d: d["arcs"].__setitem__("rocker", {"C-D": 0, "D-E": 180,
                                                                                              "C-E": 180})),
     "dimensions.arcs.rocker", r"do not make it rigid: it needs an arc between two of its joints"),
    ("a binary link of coaxial joints", watt_dims(_set("rod", "E-F", 0.0)), "dimensions",
     r"do not close at link 'output': its arc F-G is 30 degrees, but link 'rod' and link 'ground' put 'F' and 'G'"),
    ("an arc out of range", watt_dims(_set("rod", "E-F", 200.0)), "dimensions.arcs.rod.E-F",
     r"expected an arc from 0 to 180 degrees, got 200"),
    ("a missing input angle", watt_dims(lambda d: d.__setitem__("angles", {})), "dimensions.angles",
     r"missing the absolute angle \(degrees\) of input 'A'"),
    ("an angle of a joint that is no input", watt_dims(lambda d: d["angles"].update({"C": 3})),
     "dimensions.angles.C", r"joint 'C' is not an input"),
    ("a branch of 2", watt_dims(lambda d: d["branches"].update({"C": 2})), "dimensions.branches.C",
     r"expected \+1 or -1, got 2"),
    ("a branch that is no choice", watt_dims(lambda d: d["branches"].update({"B": -d["branches"]["B"]})),
     "dimensions.branches.B", r"joint 'B' is placed by .*its branch is not a choice there"),
    ("sides of a binary link", watt_dims(lambda d: d["sides"].update({"rod": 1})), "dimensions.sides.rod",
     r"link 'rod' carries 2 joint\(s\): sides are for links of three joints or more"),
    ("a placement off the frame", watt_dims(lambda d: d.__setitem__("placement", {"B": [1, 0, 0]})),
     "dimensions.placement.B", r"joint 'B' is not on the frame 'ground'"),
    ("a misspelt key", watt_dims(lambda d: d.__setitem__("arc", d.pop("arcs"))), "dimensions.arc",
     r"unknown field 'arc'; did you mean 'arcs'\?"),
]


@pytest.mark.parametrize(("data", "path", "message"), [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_dimensions_are_one_clear_error(data: dict[str, Any], path: str, message: str) -> None:
    with pytest.raises(SpecError) as info:
        mechanism_from_dict(data, source="bad.yaml")
    assert info.value.path == path
    assert re.search(message, info.value.reason), info.value.reason


def test_axes_and_dimensions_do_not_mix() -> None:
    data, mech = builtin("four-bar")
    both = dimensioned(data, dimensions_of(mech))
    both["joints"][1]["axis"] = [1, 0, 0]
    with pytest.raises(SpecError, match=r"joints\[1\].axis: a file with dimensions gives no axes"):
        mechanism_from_dict(both)
    neither = copy.deepcopy(data)
    del neither["joints"][2]["axis"]
    with pytest.raises(SpecError, match=r"joints\[2\].axis: required field is missing$"):
        mechanism_from_dict(neither)


def test_a_numerical_solution_that_finds_no_pose_says_so() -> None:
    data, mech = builtin("3-rrr")
    dims = dimensions_of(mech)
    dims["arcs"]["platform"] = {"C1-C2": 170.0, "C1-C3": 170.0, "C2-C3": 20.0}  # legs cannot reach
    with pytest.raises(SpecError, match=r"no constructive order places link\(s\) 'distal_1'.*solving their arcs "
                                        r"numerically .* closed no pose"):
        mechanism_from_dict(dimensioned(data, dims))


def test_poses_that_the_branches_cannot_tell_apart_ask_for_guesses() -> None:
    """A 5R driven at the distal joints, framed on a crank: two closed poses share every
    branch; the error names a joint where they differ, and a guess there picks one."""
    from randmech import TOPOLOGIES

    rng = np.random.default_rng(1)
    for _ in range(400):
        axes = rng.normal(size=(5, 3))
        axes /= np.linalg.norm(axes, axis=1, keepdims=True)
        data = mechanism_dict(TOPOLOGIES["5r"], axes, frame="arm2", inputs=("B1", "B2"))
        mech = mechanism_from_dict(data)
        try:
            mechanism_from_dict(dimensioned(data, dimensions_of(mech)))
        except SpecError as exc:
            found = re.search(r"joint '(\w+)' is at (-?[\d.]+) degrees in one, (-?[\d.]+) in another", exc.reason)
            assert found and "give guesses" in exc.reason
            break
    else:
        pytest.fail("no tie found")
    joint = found.group(1)
    dims = dimensions_of(mech)
    dims["guesses"] = {joint: absolute_angle(mech, joint)}
    assert fit_error(mech.axes, mechanism_from_dict(dimensioned(data, dims)).axes) < TOL


def test_the_command_line_exits_2_without_a_traceback(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(BAD[0][1], sort_keys=False), encoding="utf-8")
    assert main(["analyze", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {bad}: dimensions: the dimensions do not close at joint 'C'") and "Traceback" not in err
    run = subprocess.run([str(Path(sys.executable).parent / "spherikin"), "analyze", str(bad)], capture_output=True,
                         text=True, check=False)
    assert run.returncode == 2 and "Traceback" not in run.stderr and "do not close at joint 'C'" in run.stderr


# ---------------------------------------------------------------------- the documented example
def _doc_blocks(doc: str) -> list[str]:
    text = (ROOT / "docs" / doc).read_text(encoding="utf-8")
    return [b for b in re.findall(r"```yaml\n(.*?)```", text, flags=re.DOTALL) if "dimensions:" in b]


def test_the_file_format_example_assembles_to_its_dimensions(tmp_path: Path) -> None:
    blocks = _doc_blocks("file-format.md")
    assert blocks, "docs/file-format.md has a dimensioned example"
    for block in blocks:
        data = yaml.safe_load(block)
        path = tmp_path / "example.yaml"
        path.write_text(block, encoding="utf-8")
        mech = load_file(path)
        ax = axes_of(mech)
        for link, pairs in data["dimensions"]["arcs"].items():
            for pair, deg in pairs.items():
                a, b = pair.split("-")
                assert abs(arc(ax[a], ax[b]) - deg) < 1e-9, (link, pair)
        for joint, deg in data["dimensions"]["angles"].items():
            assert abs(absolute_angle(mech, joint) - deg) < 1e-9
        for joint, sign in data["dimensions"].get("branches", {}).items():
            assert math.copysign(1, absolute_angle(mech, joint)) == sign
        for link, side in data["dimensions"].get("sides", {}).items():
            js = carried(mech, link)
            assert np.sign(np.linalg.det(np.array([ax[js[0]], ax[js[1]], ax[js[2]]]))) == side
