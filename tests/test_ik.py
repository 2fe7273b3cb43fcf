"""Inverse kinematics with every working mode (spherikin.workspace, `spherikin ik`).

The working modes are checked against computations that share nothing with the closed
form: an independent per-leg solve (a root search over the input angle of each leg),
the forward position analysis (the multi-start assembly modes of the inputs found), the
output orientation fitted to the platform's axes, and a finite-difference Jacobian from
the continuation of the position analysis.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

import spherikin
from spherikin import families
from spherikin.cli import main
from spherikin.spec import mechanism_as_dict, mechanism_from_dict
from spherikin.workspace import UnreachableOrientationError, leg_plan, output_frame

EYE = mechanism_from_dict(families.agile_eye())
#: 3-RRR wrists with other arcs: (proximal, distal, base cone, platform cone, twist), degrees.
WRISTS = [(50, 70, 40, 30, 60), (60, 80, 50, 20, 45), (75, 45, 35, 35, 90)]


def wrist(dims: tuple[float, ...]) -> spherikin.Mechanism:
    return mechanism_from_dict(families.three_rrr(*np.radians(dims)))


def rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def tt_rotation(mech: spherikin.Mechanism, phi: float, theta: float, sigma: float) -> np.ndarray:
    """Bonev-Gosselin R = Rz(phi) Ry(theta) Rz(sigma - phi), in the output frame, written out."""
    q = output_frame(mech).basis
    return q @ rz(phi) @ ry(theta) @ rz(sigma - phi) @ q.T


def platform_rotation(mech: spherikin.Mechanism, axes: np.ndarray) -> np.ndarray:
    """The output link's rotation from the file's pose, fitted to its joints' axes."""
    idx = [j for j, jt in enumerate(mech.joints) if mech.output.link in jt.links and mech.frame not in jt.links]
    rot, _ = Rotation.align_vectors(axes[idx], mech.axes[idx])
    return rot.as_matrix()


def angle_between(r1: np.ndarray, r2: np.ndarray) -> float:
    return float(np.linalg.norm(Rotation.from_matrix(r1.T @ r2).as_rotvec()))


def leg_roots(mech: spherikin.Mechanism, rotation: np.ndarray, k: int) -> list[float]:
    """Independently: the input offsets of leg k of a 3-RRR, the roots alpha of
    (Rot(A, alpha) B0) . (R C0) = cos(distal), by a scan and Brent's method."""
    a, b0, c0 = (mech.axes[mech.joint_index[f"{n}{k}"]] for n in "ABC")
    c = rotation @ c0
    cos_distal = float(b0 @ c0)

    def f(alpha: float) -> float:
        return float(Rotation.from_rotvec(alpha * a).apply(b0) @ c - cos_distal)

    grid = np.linspace(-math.pi, math.pi, 2001)
    vals = [f(x) for x in grid]
    return [brentq(f, grid[i], grid[i + 1], xtol=1e-15) for i in range(len(grid) - 1)
            if np.sign(vals[i]) != np.sign(vals[i + 1])]


def wrapped(a: float) -> float:
    return math.pi - (math.pi - a) % (2 * math.pi)


def random_orientations(n: int, seed: int, max_tilt: float = 60.0) -> list[tuple[float, float, float]]:
    rng = np.random.default_rng(seed)
    return [tuple(float(v) for v in (rng.uniform(-180, 180), rng.uniform(5, max_tilt), rng.uniform(-40, 40)))
            for _ in range(n)]


@pytest.mark.parametrize("seed, mech", list(enumerate([EYE, *(wrist(d) for d in WRISTS)])),
                         ids=["agile-eye", *map(str, WRISTS)])
def test_every_mode_matches_an_independent_leg_solve_and_the_forward_solution(seed, mech):
    for tt in random_orientations(3, seed=seed, max_tilt=35):
        rotation = tt_rotation(mech, *np.radians(tt))
        try:
            result = spherikin.ik(mech, tt=tt, degrees=True)
        except UnreachableOrientationError:
            assert any(not leg_roots(mech, rotation, k) for k in (1, 2, 3))
            continue
        np.testing.assert_allclose(result.orientation.matrix, rotation, atol=1e-13)
        roots = [leg_roots(mech, rotation, k) for k in (1, 2, 3)]
        assert len(result.working_modes) == math.prod(len(r) for r in roots) == 8
        for k, name in enumerate(("A1", "A2", "A3")):
            got: list[float] = []
            for m in result.working_modes:
                if all(abs(wrapped(m.inputs[name] - g)) > 1e-7 for g in got):
                    got.append(m.inputs[name])
            assert len(got) == len(roots[k])
            for root in roots[k]:
                assert min(abs(wrapped(root - g)) for g in got) < 1e-9
        for mode in result.working_modes:
            # the pose's platform turns by the requested R; the forward position analysis of
            # the mode's inputs finds an assembly mode with that very pose
            assert angle_between(platform_rotation(mech, mode.axes), rotation) < 1e-10
            forward = spherikin.modes(mech, mode.inputs)
            gaps = [np.abs(ax - mode.axes).max() for ax in forward.axes]
            best = int(np.argmin(gaps))
            assert gaps[best] < 1e-8
            assert angle_between(platform_rotation(mech, forward.axes[best]), rotation) < 1e-10


def test_the_agile_eye_has_eight_distinct_modes_at_generic_orientations():
    for tt in random_orientations(6, seed=7, max_tilt=80):
        modes = spherikin.ik(EYE, tt=tt, degrees=True).working_modes
        assert len(modes) == 8
        assert len({m.label for m in modes}) == 8
        inputs = {tuple(round(wrapped(v), 7) for v in m.inputs.values()) for m in modes}
        assert len(inputs) == 8
        assert sum(m.home for m in modes) == 1


def test_the_agile_eye_is_isotropic_at_home_in_its_home_mode():
    result = spherikin.ik(EYE, tt=(0, 0, 0))
    home = [m for m in result.working_modes if m.home]
    assert len(home) == 1
    assert home[0].branch == tuple(leg.file_branch for leg in leg_plan(EYE).legs)
    assert all(abs(v) < 1e-12 for v in home[0].inputs.values())  # the file's pose itself
    assert abs(home[0].condition_number - 1.0) < 1e-9
    assert home[0].type == "none"


def fd_condition(mech: spherikin.Mechanism, axes: np.ndarray, h: float = 1e-6) -> float:
    """The condition number of the output Jacobian by central differences of the position
    analysis (continuation) from the pose, turning one input at a time."""
    at = mech.with_axes(axes)
    cols = []
    for name in mech.inputs:
        ends = []
        for s in (1.0, -1.0):
            pose = spherikin.solve_pose(at, {name: s * h}).axes
            if mech.output.point is None:
                ends.append(Rotation.from_matrix(platform_rotation(at, pose)).as_rotvec())
            else:
                ends.append(pose[mech.joint_index[mech.output.point]])
        cols.append((ends[0] - ends[1]) / (2 * h))
    s = np.linalg.svd(np.column_stack(cols), compute_uv=False)
    return float(s[0] / s[-1])


@pytest.mark.parametrize("mech", [EYE, wrist(WRISTS[0]), wrist(WRISTS[1])], ids=["agile-eye", "w0", "w1"])
def test_the_condition_number_equals_a_finite_difference_jacobian(mech):
    result = spherikin.ik(mech, tt=(25, 20, 5), degrees=True)
    for mode in result.working_modes:
        expected = fd_condition(mech, mode.axes)
        assert mode.condition_number == pytest.approx(expected, rel=1e-6)


def five_r_point() -> spherikin.Mechanism:
    data = mechanism_as_dict(spherikin.load_mechanism("5r"))
    data["output"]["point"] = "C"
    return mechanism_from_dict(data)


def test_the_5r_with_a_point_output_has_four_working_modes():
    five = five_r_point()
    frame = output_frame(five)
    for az, el in ((20, 5), (30, -10), (12, 20)):
        result = spherikin.ik(five, direction=(az, el), degrees=True)
        p = frame.basis @ np.array([math.cos(math.radians(el)) * math.cos(math.radians(az)),
                                    math.cos(math.radians(el)) * math.sin(math.radians(az)), math.sin(math.radians(el))])
        assert len(result.working_modes) == 4
        assert {m.label for m in result.working_modes} == {"++", "+-", "-+", "--"}
        for mode in result.working_modes:
            np.testing.assert_allclose(mode.axes[five.joint_index["C"]], p, atol=1e-13)
            forward = spherikin.modes(five, mode.inputs)
            gaps = [np.abs(ax - mode.axes).max() for ax in forward.axes]
            assert min(gaps) < 1e-9
            assert mode.condition_number == pytest.approx(fd_condition(five, mode.axes), rel=1e-6)
    # the file's own point: the home mode has zero inputs
    home = [m for m in spherikin.ik(five, direction=(0, 0)).working_modes if m.home]
    assert len(home) == 1 and all(abs(v) < 1e-12 for v in home[0].inputs.values())


def test_the_numeric_legs_find_the_closed_forms_modes():
    for mech in (wrist(WRISTS[0]), spherikin.load_mechanism("3-rrp")):
        closed = spherikin.ik(mech, rotvec=(4, -6, 9), degrees=True)
        numeric = spherikin.ik(mech, rotvec=(4, -6, 9), degrees=True, method="numeric")
        assert len(numeric.working_modes) == len(closed.working_modes) == 8
        for mode in closed.working_modes:
            gaps = [np.abs(other.axes - mode.axes).max() for other in numeric.working_modes]
            assert min(gaps) < 1e-9


def test_the_output_forms_agree():
    mech = wrist(WRISTS[1])
    rotation = tt_rotation(mech, *np.radians((40, 12, -10)))
    by_tt = spherikin.ik(mech, tt=(40, 12, -10), degrees=True)
    rotvec = Rotation.from_matrix(rotation).as_rotvec(degrees=True)
    by_rotvec = spherikin.ik(mech, rotvec=rotvec, degrees=True)
    by_matrix = spherikin.ik(mech, rotation)
    for other in (by_rotvec, by_matrix):
        np.testing.assert_allclose(other.orientation.matrix, by_tt.orientation.matrix, atol=1e-13)
    tt = np.degrees(by_matrix.orientation.tt)
    np.testing.assert_allclose(tt, (40, 12, -10), atol=1e-10)
    # the tilt is the angle between the tilt axis z' and where R takes it
    z = output_frame(mech).axis
    assert math.degrees(math.acos(float(z @ rotation @ z))) == pytest.approx(12, abs=1e-10)
    # at zero tilt only the torsion is defined, reported with azimuth 0
    flat = spherikin.ik(mech, tt=(70, 0, 5), degrees=True).orientation.tt
    np.testing.assert_allclose(np.degrees(flat), (0, 0, 5), atol=1e-10)


def test_an_unreachable_orientation_names_the_leg(capsys):
    mech = wrist(WRISTS[0])
    with pytest.raises(UnreachableOrientationError) as info:
        spherikin.ik(mech, tt=(0, 150, 0), degrees=True)
    leg = info.value.leg
    rotation = tt_rotation(mech, 0.0, math.radians(150), 0.0)
    assert not leg_roots(mech, rotation, leg)  # that leg indeed has no solution
    assert f"leg {leg} " in str(info.value) and "cannot close" in str(info.value)


def test_the_command_line(tmp_path, capsys):
    path = tmp_path / "eye.yaml"
    assert main(["new", "3-rrr", "--agile-eye", "--out", str(path)]) == 0
    capsys.readouterr()
    assert main(["ik", str(path), "--tt", "30,40,10", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data["orientation"]) >= {"matrix", "tt", "rotvec"}
    assert data["orientation"]["tt"] == pytest.approx({"phi": 30, "theta": 40, "sigma": 10})
    modes = data["working_modes"]
    assert len(modes) == 8
    api = spherikin.ik(EYE, tt=(30, 40, 10), degrees=True)
    for entry, mode in zip(modes, api.working_modes):
        assert set(entry) >= {"branch", "inputs", "type", "condition_number"}
        assert entry["branch"] == list(mode.branch)
        assert entry["inputs"] == pytest.approx({k: math.degrees(v) for k, v in mode.inputs.items()})
        assert entry["condition_number"] == pytest.approx(mode.condition_number)
    # the inputs shown are --input offsets: analyze there, on the file's branch, is the
    # home mode's pose
    entry = next(e for e in modes if e["home"])
    argv = ["analyze", str(path), "--json"] + [f"--input={k}={v!r}" for k, v in entry["inputs"].items()]
    assert main(argv) == 0
    pose = json.loads(capsys.readouterr().out)["pose"]
    home = next(m for m in api.working_modes if m.home)
    for j, joint in enumerate(EYE.joints):
        np.testing.assert_allclose(pose[joint.name], home.axes[j], atol=1e-9)
    wide = tmp_path / "wide.yaml"
    assert main(["new", "3-rrr", "--proximal", "50", "--distal", "70", "--base-cone", "40", "--platform-cone",
                 "30", "--out", str(wide)]) == 0
    capsys.readouterr()
    assert main(["ik", str(wide), "--tt", "0,150,0"]) == 3
    err = capsys.readouterr().err
    assert "cannot close" in err and "leg " in err
    for bad in (["--tt", "1,2"], ["--direction", "1,2"], ["--tt", "1,2,3", "--rotvec", "1,2,3"], []):
        assert main(["ik", str(path), *bad]) == 2
        assert "error:" in capsys.readouterr().err


def test_every_field_of_ik_json_is_documented(capsys):
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "json.md").read_text(encoding="utf-8")
    spans = set(re.findall(r"`([^`\n]+)`", text))
    for argv in (["ik", "3-rrr", "--tt", "10,20,5", "--json"], ["ik", "3-rrr", "--rotvec", "1,2,3", "--json"]):
        assert main(argv) == 0
        data = json.loads(capsys.readouterr().out)
        names = set(data) | set(data["orientation"]) | set(data["orientation"]["tt"]) | set(data["legs"][0])
        names |= set(data["working_modes"][0]) | set(data["working_modes"][0]["measures"])
        assert not sorted(names - spans)
    data = five_r_point_json(capsys)
    names = set(data["orientation"]) | set(data["orientation"]["direction"])
    assert not sorted(names - spans)


def five_r_point_json(capsys):
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "five.json"
        path.write_text(json.dumps(mechanism_as_dict(five_r_point())), encoding="utf-8")
        assert main(["ik", str(path), "--direction", "20,5", "--json"]) == 0
        return json.loads(capsys.readouterr().out)
