"""`spherikin new` and the mechanism families: arcs, angles, validation, round trips.

Every check measures the written file independently (arcs by arccos of dot products of
the loaded axes, angles from tangent vectors), never against stored outputs.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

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
        (["--ground", "60", "--crank", "20", "--rocker", "50", "--input-angle", "0"], "missing --coupler"),
        (["--ground", "60", "--crank", "20", "--coupler", "70", "--rocker", "50", "--input-angle", "0",
          "--proximal", "30"], "unexpected option"),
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
    assert "3-rrr preset" in " ".join(capsys.readouterr().err.split())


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
        t1, t2 = rng.uniform(30, 150, 2)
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
        assert abs(-angle_at(ax["A2"], ax["A1"], ax["B2"]) - math.radians(t2)) < 1e-11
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
    assert main(["new", "3-rrr", "--agile-eye", "--proximal", "30", "--out", str(out)]) == 2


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
