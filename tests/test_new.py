"""`spherikin new FAMILY` and the mechanism families: arcs, angles, validation, round trips.

Every check measures the written file independently (arcs by arccos of dot products of
the loaded axes, angles from tangent vectors, absolute angles by the file format's rule
in tests/measure.py), never against stored outputs.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from measure import absolute_angle, fit_error
from spherikin import families
from spherikin.cli import main
from spherikin.errors import InputError
from spherikin.model import Mechanism
from spherikin.spec import load_file, mechanism_as_dict, mechanism_from_dict

TOL = 1e-12


def arc(mech: Mechanism, a: str, b: str) -> float:
    """Angle between two joint axes of a mechanism, radians (independent of the family code)."""
    u = np.array(mech.joints[mech.joint_index[a]].axis)
    v = np.array(mech.joints[mech.joint_index[b]].axis)
    return math.acos(float(np.clip(u @ v, -1.0, 1.0)))


def arc_deg(mech: Mechanism, a: str, b: str) -> float:
    return math.degrees(arc(mech, a, b))


def angle_at(centre: np.ndarray, frm: np.ndarray, to: np.ndarray) -> float:
    """Signed angle at `centre` from the arc towards `frm` to the arc towards `to`, right-handed."""
    t1 = frm - (frm @ centre) * centre
    t2 = to - (to @ centre) * centre
    return math.atan2(float(np.cross(t1, t2) @ centre), float(t1 @ t2))


def run(tmp_path, *args: str) -> int:
    return main(list(args))


def closing_four_bars(rng: np.random.Generator, n: int) -> list[tuple[float, ...]]:
    """Random four-bar dimensions (degrees) that close at their input angle."""
    out = []
    while len(out) < n:
        g, c, k, r = rng.uniform(10, 170, 4)
        theta = rng.uniform(-180, 180)
        try:
            families.four_bar(*(math.radians(v) for v in (g, c, k, r, theta)))
        except InputError:
            continue
        out.append((g, c, k, r, theta))
    return out


@pytest.mark.parametrize("suffix", [".yaml", ".json"])
def test_four_bar_file_has_the_requested_arcs_and_input_angle(tmp_path, suffix):
    rng = np.random.default_rng(7)
    for k, (g, c, cp, r, theta) in enumerate(closing_four_bars(rng, 12)):
        for branch in (1, -1):
            out = tmp_path / f"fb{k}{branch}{suffix}"
            code = main(["new", "four-bar", "--ground", repr(float(g)), "--crank", repr(float(c)), "--coupler", repr(float(cp)),
                         "--rocker", repr(float(r)), "--input-angle", repr(float(theta)), "--branch", str(branch),
                         "--out", str(out)])
            assert code == 0
            mech = load_file(out)
            assert abs(arc_deg(mech, "A", "D") - g) < 1e-10
            assert abs(arc(mech, "A", "D") - math.radians(g)) < TOL
            assert abs(arc(mech, "A", "B") - math.radians(c)) < TOL
            assert abs(arc(mech, "B", "C") - math.radians(cp)) < TOL
            assert abs(arc(mech, "C", "D") - math.radians(r)) < TOL
            axes = {j.name: np.array(j.axis) for j in mech.joints}
            measured = angle_at(axes["A"], axes["D"], axes["B"])
            diff = (measured - math.radians(theta) + math.pi) % (2 * math.pi) - math.pi
            assert abs(diff) < 1e-11
            # the branch: +1 open (C and A on opposite sides of the great circle B-D)
            side_c = np.cross(axes["B"], axes["D"]) @ axes["C"]
            side_a = np.cross(axes["B"], axes["D"]) @ axes["A"]
            assert np.sign(side_c * side_a) == -branch or abs(side_c) < 1e-9
            assert mech.inputs == ("A",) and mech.output.link == "rocker"


def test_written_file_round_trips(tmp_path):
    out = tmp_path / "fb.yaml"
    assert main(["new", "four-bar", "--ground", "60", "--crank", "20", "--coupler", "70", "--rocker", "50",
                 "--input-angle", "90", "--out", str(out)]) == 0
    mech = load_file(out)
    again = mechanism_from_dict(mechanism_as_dict(mech))
    assert again == mech
    data = families.four_bar(*(math.radians(v) for v in (60, 20, 70, 50, 90)))
    # the text form keeps every float exactly
    direct = mechanism_from_dict(data)
    np.testing.assert_array_equal(direct.axes, mech.axes)
    js = tmp_path / "fb.json"
    js.write_text(families.dump_text(data, ".json"))
    np.testing.assert_array_equal(load_file(js).axes, mech.axes)
    assert json.loads(js.read_text())["spherikin"] == 1


def test_four_bar_that_cannot_close_is_a_clear_error(tmp_path, capsys):
    out = tmp_path / "bad.yaml"
    # B-D is at least 70 - 10 = 60 degrees apart, coupler + rocker = 40: cannot close
    code = main(["new", "four-bar", "--ground", "70", "--crank", "10", "--coupler", "20", "--rocker", "20",
                 "--input-angle", "0", "--out", str(out)])
    assert code == 2
    err = " ".join(capsys.readouterr().err.split())
    assert "cannot close" in err and "input angle 0" in err
    assert not out.exists()
    with pytest.raises(InputError, match="cannot close"):
        families.four_bar(*(math.radians(v) for v in (70, 10, 20, 20, 0)))


@pytest.mark.parametrize(
    "args, message",
    [
        (["--ground", "0", "--crank", "20", "--coupler", "70", "--rocker", "50", "--input-angle", "0"], "--ground"),
        (["--ground", "60", "--crank", "180", "--coupler", "70", "--rocker", "50", "--input-angle", "0"], "--crank"),
        (["--ground", "60", "--crank", "-5", "--coupler", "70", "--rocker", "50", "--input-angle", "0"], "--crank"),
        (["--ground", "60", "--crank", "20", "--rocker", "50", "--input-angle", "0"], "four-bar: missing --coupler;"),
        (["--ground", "60", "--crank", "20", "--coupler", "70", "--rocker", "50", "--input-angle", "0",
          "--proximal", "30"], "No such option: --proximal"),
        (["--ground", "60", "--crank", "20", "--coupler", "70", "--rocker", "50", "--input-angle", "0",
          "--branch", "2"], "--branch"),
        (["--ground", "60", "--crank", "20", "--coupler", "70", "--rocker", "50", "--input-angle", "nan"], "finite"),
    ],
)
def test_bad_dimensions_exit_2(tmp_path, capsys, args, message):
    code = main(["new", "four-bar", *args, "--out", str(tmp_path / "x.yaml")])
    assert code == 2
    assert message in " ".join(capsys.readouterr().err.split())


def test_unknown_family_and_bad_suffix(tmp_path, capsys):
    assert main(["new", "six-bar", "--out", str(tmp_path / "x.yaml")]) == 2
    assert "unknown family" in " ".join(capsys.readouterr().err.split())
    assert main(["new", "3-rrr", "--agile-eye", "--out", str(tmp_path / "x.txt")]) == 2
    assert ".yaml" in " ".join(capsys.readouterr().err.split())
    assert main(["new", "four-bar", "--agile-eye", "--out", str(tmp_path / "x.yaml")]) == 2
    assert "No such option: --agile-eye" in " ".join(capsys.readouterr().err.split())
    assert main(["new", "FOUR-BAR", "--ground", "60", "--crank", "20", "--coupler", "70", "--rocker", "50",
                 "--input-angle", "90", "--out", str(tmp_path / "y.yaml")]) == 0  # the family's name in any case


def test_slider_crank_arcs_and_guide(tmp_path):
    rng = np.random.default_rng(11)
    done = 0
    while done < 8:
        g, c, k = rng.uniform(15, 165, 3)
        radius = rng.choice([90.0, rng.uniform(20, 160)])
        theta = rng.uniform(-180, 180)
        out = tmp_path / f"sc{done}.yaml"
        args = ["new", "slider-crank", "--ground", repr(float(g)), "--crank", repr(float(c)), "--coupler", repr(float(k)),
                "--input-angle", repr(float(theta)), "--out", str(out)]
        if radius != 90.0:
            args += ["--rocker", repr(float(radius))]
        code = main(args)
        if code == 2:
            continue
        assert code == 0
        mech = load_file(out)
        d = mech.joints[mech.joint_index["D"]]
        assert d.type == "slider" and d.links == ("ground", "slider")
        assert abs(arc(mech, "A", "D") - math.radians(g)) < TOL
        assert abs(arc(mech, "A", "B") - math.radians(c)) < TOL
        assert abs(arc(mech, "B", "C") - math.radians(k)) < TOL
        assert abs(arc(mech, "C", "D") - math.radians(radius)) < TOL
        # the block's drawing point is the pin C, on the guide circle
        np.testing.assert_allclose(d.at, mech.joints[mech.joint_index["C"]].axis, atol=1e-15)
        assert mechanism_from_dict(mechanism_as_dict(mech)) == mech
        done += 1


def test_five_r_arcs_and_angles(tmp_path):
    rng = np.random.default_rng(5)
    done = 0
    while done < 8:
        g, p1, d1, d2, p2 = rng.uniform(20, 120, 5)
        t1, t2 = rng.uniform(30, 150), rng.uniform(-150, -30)
        out = tmp_path / f"r{done}.yaml"
        code = main(["new", "5r", "--ground", repr(float(g)), "--proximal1", repr(float(p1)), "--distal1", repr(float(d1)),
                     "--distal2", repr(float(d2)), "--proximal2", repr(float(p2)), "--input-angle1", repr(float(t1)),
                     "--input-angle2", repr(float(t2)), "--out", str(out)])
        if code == 2:
            continue
        assert code == 0
        mech = load_file(out)
        assert mech.gruebler_dof == 2 and mech.inputs == ("A1", "A2")
        for (a, b), want in zip([("A1", "A2"), ("A1", "B1"), ("B1", "C"), ("C", "B2"), ("B2", "A2")],
                                (g, p1, d1, d2, p2)):
            assert abs(arc(mech, a, b) - math.radians(want)) < TOL
        ax = {j.name: np.array(j.axis) for j in mech.joints}
        assert abs(angle_at(ax["A1"], ax["A2"], ax["B1"]) - math.radians(t1)) < 1e-11
        assert abs(angle_at(ax["A2"], ax["A1"], ax["B2"]) - math.radians(t2)) < 1e-11  # right-handed too
        done += 1


def test_three_rrr_arcs_and_cones(tmp_path):
    out = tmp_path / "w.yaml"
    code = main(["new", "3-rrr", "--proximal", "50", "--distal", "70", "--base-cone", "60", "--platform-cone", "35",
                 "--platform-twist", "60", "--out", str(out)])
    assert code == 0
    mech = load_file(out)
    assert mech.gruebler_dof == 3 and len(mech.links) == 8
    x = np.array([1.0, 0.0, 0.0])
    for k in (1, 2, 3):
        assert abs(arc(mech, f"A{k}", f"B{k}") - math.radians(50)) < TOL
        assert abs(arc(mech, f"B{k}", f"C{k}") - math.radians(70)) < TOL
        a = np.array(mech.joints[mech.joint_index[f"A{k}"]].axis)
        c = np.array(mech.joints[mech.joint_index[f"C{k}"]].axis)
        assert abs(math.acos(a @ x) - math.radians(60)) < TOL
        assert abs(math.acos(c @ x) - math.radians(35)) < TOL
    # the platform triangle is equilateral, the base one too
    for kind, cone in (("A", 60), ("C", 35)):
        expected = math.acos(math.cos(math.radians(cone)) ** 2 + math.sin(math.radians(cone)) ** 2 * math.cos(2 * math.pi / 3))
        for i, j in ((1, 2), (2, 3), (3, 1)):
            assert abs(arc(mech, f"{kind}{i}", f"{kind}{j}") - expected) < TOL


def test_agile_eye_preset_is_orthogonal(tmp_path):
    out = tmp_path / "eye.yaml"
    assert main(["new", "3-rrr", "--agile-eye", "--out", str(out)]) == 0
    mech = load_file(out)
    ax = {j.name: np.array(j.axis) for j in mech.joints}
    for k in (1, 2, 3):
        assert abs(ax[f"A{k}"] @ ax[f"B{k}"]) < TOL and abs(ax[f"B{k}"] @ ax[f"C{k}"]) < TOL
        assert abs(ax[f"A{k}"] @ ax[f"C{k}"]) < TOL  # each leg's axes orthonormal
    for kind in "AC":
        m = np.array([ax[f"{kind}{k}"] for k in (1, 2, 3)])
        np.testing.assert_allclose(m @ m.T, np.eye(3), atol=TOL)


def test_the_agile_eye_takes_no_dimensions(tmp_path, capsys):
    assert main(["new", "3-rrr", "--agile-eye", "--proximal", "30", "--out", str(tmp_path / "e.yaml")]) == 2
    assert "--agile-eye takes no dimensions; got --proximal" in " ".join(capsys.readouterr().err.split())
    assert not (tmp_path / "e.yaml").exists()


def test_three_rrr_leg_that_cannot_close(tmp_path, capsys):
    code = main(["new", "3-rrr", "--proximal", "10", "--distal", "10", "--base-cone", "80", "--platform-cone", "10",
                 "--out", str(tmp_path / "x.yaml")])
    assert code == 2
    assert "cannot close" in " ".join(capsys.readouterr().err.split())


@pytest.mark.parametrize(
    ("call", "argument", "shown"),
    [
        (lambda: families.four_bar(1.0, 0.0, 1.0, 1.0, 0.0), "crank",
         "--crank: expected an arc strictly between 0 and 180 degrees, got 0"),
        (lambda: families.slider_crank(1.0, 0.3, 1.0, 0.0, rocker=math.pi), "rocker",
         "--rocker: expected an arc strictly between 0 and 180 degrees, got 180"),
        (lambda: families.four_bar(1.0, 0.3, 1.0, 1.0, math.inf), "input_angle",
         "--input-angle: expected a finite angle, got inf"),
        (lambda: families.five_r(1.0, 0.5, 1.0, 1.0, 0.5, 0.1, math.nan), "input_angle2",
         "--input-angle2: expected a finite angle, got nan"),
        (lambda: families.three_rrr(0.5, 0.5, 0.0, 0.5), "base_cone",
         "--base-cone: expected an arc strictly between 0 and 180 degrees, got 0"),
        (lambda: families.four_bar(1.0, 0.3, 1.0, 1.0, 0.0, branch=2), "branch", "--branch: expected +1 or -1, got 2"),
    ],
)
def test_family_errors_name_the_argument_not_the_flag(call, argument, shown) -> None:
    from spherikin.cli._app import flag_message

    with pytest.raises(InputError) as info:
        call()
    assert info.value.argument == argument
    assert "--" not in info.value.reason
    assert flag_message(info.value) == shown


# ---------------------------------------------------------------------- six-bars, shaper, 3-RRP
def _close(family, rng, draw, tries=4000):
    """Random dimensions (degrees) that `family` closes, as (degrees, the file dict)."""
    for _ in range(tries):
        dims = draw(rng)
        try:
            return dims, family(*(math.radians(v) for v in dims[0]), **dims[1])
        except InputError:
            continue
    raise AssertionError("no closing dimensions drawn")


def _signs(rng, *names):
    return {n: int(rng.choice([1, -1])) for n in names}


def _dims(data):
    mech = mechanism_from_dict(data)
    return mech, {j.name: np.array(j.axis) for j in mech.joints}


def det(a, b, c):
    return float(np.linalg.det(np.array([a, b, c])))


def measured_arc(ax, pair):
    a, b = pair
    return math.degrees(float(np.arccos(np.clip(ax[a] @ ax[b], -1, 1))))


WATT = ("AD", "AG", "DG", "AB", "BC", "CD", "DE", "CE", "EF", "FG")
STEPHENSON = ("AD", "AG", "DG", "AB", "BC", "BE", "CE", "CD", "EF", "FG")


@pytest.mark.parametrize("kind", ["watt", "stephenson"])
def test_six_bars_have_their_arcs_angle_sides_and_branches(kind):
    rng = np.random.default_rng(21)
    family, pairs = (families.watt, WATT) if kind == "watt" else (families.stephenson, STEPHENSON)
    third = "rocker_side" if kind == "watt" else "coupler_side"
    for _ in range(10):
        (values, signs), data = _close(family, rng, lambda r: (
            [*r.uniform(15, 120, 10), r.uniform(-180, 180)], _signs(r, "branch", "branch2", "ground_side", third)))
        mech, ax = _dims(data)
        assert mech.gruebler_dof == 1 and mech.inputs == ("A",) and len(mech.links) == 6
        for pair, want in zip(pairs, values):
            assert abs(measured_arc(ax, pair) - want) < 1e-9, pair
        assert abs(absolute_angle(mech, "A") - values[10]) < 1e-9  # the file format's rule, written in the tests
        assert np.sign(det(ax["A"], ax["D"], ax["G"])) == signs["ground_side"]
        tri = ("C", "D", "E") if kind == "watt" else ("B", "C", "E")
        assert np.sign(det(*(ax[n] for n in tri))) == signs[third]
        # branch: C and A on opposite sides of B-D where open
        assert np.sign(det(ax["B"], ax["D"], ax["C"]) * det(ax["B"], ax["D"], ax["A"])) == -signs["branch"]
        far = ax["D"] if kind == "watt" else (ax["A"] + ax["D"])
        assert np.sign(det(ax["E"], ax["G"], ax["F"]) * det(ax["E"], ax["G"], far)) == -signs["branch2"]


def test_shaper_has_its_arcs_angle_and_signs():
    rng = np.random.default_rng(22)
    names = ("ad", "ab", "de", "ef", "a_guide", "d_guide")
    for _ in range(10):
        def draw(r):
            extra = {k: math.radians(v) for k, v in zip(("b_slot", "d_slot", "e_slot", "f_guide"),
                                                         r.choice([90.0, r.uniform(40, 140)], 4))}
            return [*r.uniform(10, 80, 6), r.uniform(-180, 180)], {
                **extra, **_signs(r, "branch", "branch2", "frame_side", "rocker_side")}
        (values, options), data = _close(families.shaper, rng, draw)
        mech, ax = _dims(data)
        want = dict(zip(names, values))
        for pair, key in ((("A", "D"), "ad"), (("A", "B"), "ab"), (("D", "E"), "de"), (("E", "F"), "ef"),
                          (("A", "guide"), "a_guide"), (("D", "guide"), "d_guide")):
            assert abs(measured_arc(ax, pair) - want[key]) < 1e-9, key
        for pair, key in ((("B", "slot"), "b_slot"), (("D", "slot"), "d_slot"), (("E", "slot"), "e_slot"),
                          (("F", "guide"), "f_guide")):
            assert abs(measured_arc(ax, pair) - math.degrees(options[key])) < 1e-9, key
        assert abs(absolute_angle(mech, "A") - values[6]) < 1e-9
        assert np.sign(det(ax["B"], ax["D"], ax["slot"])) == options["branch"]
        assert np.sign(det(ax["E"], ax["guide"], ax["F"])) == options["branch2"]
        assert np.sign(det(ax["A"], ax["D"], ax["guide"])) == options["frame_side"]
        assert np.sign(det(ax["slot"], ax["D"], ax["E"])) == options["rocker_side"]
        slot, guide = (mech.joints[mech.joint_index[n]] for n in ("slot", "guide"))
        assert slot.type == guide.type == "slider" and slot.links == ("rocker", "block")
        for joint, pin in ((slot, "B"), (guide, "F")):  # 'at': the pin brought onto the guide circle
            assert abs(np.dot(joint.at, joint.axis)) < 1e-12
            assert np.linalg.norm(np.cross(np.cross(joint.axis, ax[pin]), np.cross(joint.axis, joint.at))) < 1e-12


def test_three_rrp_has_its_arcs_and_cones(tmp_path):
    out = tmp_path / "p.yaml"
    assert main(["new", "3-rrp", "--proximal", "45", "--base-cone", "35", "--platform-cone", "70",
                 "--distal", "80", "--platform-twist", "50", "--out", str(out)]) == 0
    mech = load_file(out)
    ax = {j.name: np.array(j.axis) for j in mech.joints}
    x = np.array([1.0, 0.0, 0.0])
    assert mech.gruebler_dof == 3 and mech.inputs == ("A1", "A2", "A3")
    for k in "123":
        assert abs(measured_arc(ax, ("A" + k, "B" + k)) - 45) < 1e-9
        assert abs(measured_arc(ax, ("B" + k, "S" + k)) - 80) < 1e-9
        assert abs(math.degrees(math.acos(ax["A" + k] @ x)) - 35) < 1e-9
        assert abs(math.degrees(math.acos(ax["S" + k] @ x)) - 70) < 1e-9
        s = mech.joints[mech.joint_index["S" + k]]
        assert s.type == "slider" and s.links == ("platform", "block" + k) and abs(np.dot(s.at, s.axis)) < 1e-12
    # the poles are turned by the twist from the base axes about x
    for k in "123":
        a, p = ax["A" + k], ax["S" + k]
        turn = math.degrees(math.atan2(a[1] * p[2] - a[2] * p[1], a[1] * p[1] + a[2] * p[2]))
        assert abs(turn - 50) < 1e-9


@pytest.mark.parametrize("name", ["watt", "stephenson", "shaper"])
def test_a_family_with_a_builtins_arcs_and_signs_is_that_builtin(name):
    """The built-in files were written independently of the families."""
    from spherikin.spec import load_mechanism

    ref = load_mechanism(name)
    ax = {j.name: np.array(j.axis) for j in ref.joints}
    angle = math.radians(absolute_angle(ref, "A"))

    def a(p, q):
        return math.acos(float(np.clip(ax[p] @ ax[q], -1, 1)))

    def opposite(p, q, x, far):
        return -int(np.sign(det(ax[p], ax[q], ax[x]) * det(ax[p], ax[q], far)))

    def sign(*n):
        return int(np.sign(det(*(ax[k] for k in n))))

    if name == "watt":
        data = families.watt(*(a(*p) for p in WATT), angle, branch=opposite("B", "D", "C", ax["A"]),
                             branch2=opposite("E", "G", "F", ax["D"]), ground_side=sign("A", "D", "G"),
                             rocker_side=sign("C", "D", "E"))
    elif name == "stephenson":
        data = families.stephenson(*(a(*p) for p in STEPHENSON), angle, branch=opposite("B", "D", "C", ax["A"]),
                                   branch2=opposite("E", "G", "F", ax["A"] + ax["D"]),
                                   ground_side=sign("A", "D", "G"), coupler_side=sign("B", "C", "E"))
    else:
        data = families.shaper(a("A", "D"), a("A", "B"), a("D", "E"), a("E", "F"), a("A", "guide"), a("D", "guide"),
                               angle, a("B", "slot"), a("D", "slot"), a("E", "slot"), a("F", "guide"),
                               branch=sign("B", "D", "slot"), branch2=sign("E", "guide", "F"),
                               frame_side=sign("A", "D", "guide"), rocker_side=sign("slot", "D", "E"))
    made = mechanism_from_dict(data)
    assert [j.name for j in made.joints] == [j.name for j in ref.joints]
    assert [j.links for j in made.joints] == [j.links for j in ref.joints]
    assert fit_error(ref.axes, made.axes) < 1e-9


def test_every_family_gives_its_input_angles_by_the_absolute_angle_rule():
    """The joints are written in an order that makes the rule pick the family's arcs."""
    rad = math.radians
    cases = [
        (families.four_bar(rad(60), rad(20), rad(70), rad(50), rad(-130)), {"A": -130}),
        (families.slider_crank(rad(50), rad(20), rad(60), rad(110)), {"A": 110}),
        (families.five_r(rad(60), rad(45), rad(70), rad(70), rad(45), rad(100), rad(-100)), {"A1": 100, "A2": -100}),
        (families.watt(*map(rad, (50, 34.2, 32, 22, 52, 43, 47, 82.3, 57, 30, 150)), branch=-1, ground_side=-1),
         {"A": 150}),
        (families.shaper(*map(rad, (31, 15, 57, 26, 64.9, 37.4, -60)), branch2=-1, rocker_side=-1), {"A": -60}),
    ]
    for data, angles in cases:
        mech = mechanism_from_dict(data)
        for joint, want in angles.items():
            assert abs(absolute_angle(mech, joint) - want) < 1e-9, (mech.name, joint)


# ---------------------------------------------------------------------- help
FAMILY_OPTIONS = {
    "four-bar": {"--ground", "--crank", "--coupler", "--rocker", "--input-angle"},
    "slider-crank": {"--ground", "--crank", "--coupler", "--input-angle", "--rocker"},
    "5r": {"--ground", "--proximal1", "--distal1", "--distal2", "--proximal2", "--input-angle1", "--input-angle2"},
    "3-rrr": {"--proximal", "--distal", "--base-cone", "--platform-cone", "--platform-twist", "--agile-eye"},
    "watt": {"--ad", "--ag", "--dg", "--ab", "--bc", "--cd", "--de", "--ce", "--ef", "--fg", "--input-angle",
             "--branch2", "--ground-side", "--rocker-side"},
    "stephenson": {"--ad", "--ag", "--dg", "--ab", "--bc", "--be", "--ce", "--cd", "--ef", "--fg", "--input-angle",
                   "--branch2", "--ground-side", "--coupler-side"},
    "shaper": {"--ad", "--ab", "--de", "--ef", "--a-guide", "--d-guide", "--input-angle", "--b-slot", "--d-slot",
               "--e-slot", "--f-guide", "--branch2", "--frame-side", "--rocker-side"},
    "3-rrp": {"--proximal", "--base-cone", "--platform-cone", "--distal", "--platform-twist"},
}
COMMON = {"--out", "--branch", "--name", "--force", "--help"}


@pytest.mark.parametrize("family", list(FAMILY_OPTIONS))
def test_the_help_of_a_family_lists_its_options_only(family, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")
    assert main(["new", family, "--help"]) == 0
    listed = set(re.findall(r"(?<![\w-])--[a-z][\w-]*", capsys.readouterr().out))
    assert listed == FAMILY_OPTIONS[family] | COMMON


def test_new_without_a_family_lists_the_families(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")
    assert main(["new"]) == 2
    out = capsys.readouterr()
    text = out.out + out.err
    assert all(re.search(rf"│ {re.escape(f)}\s", text) for f in families.FAMILIES), text
    assert set(families.FAMILIES) == set(FAMILY_OPTIONS)
