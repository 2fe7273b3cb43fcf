"""Numerical edge cases: degenerate poses are answered right or flagged, never with NaN.

Cases: coincident and antipodal joint axes, zero-arc links, all joints on one great
circle, poses within 1e-12 of a singularity, inputs exactly at a dead centre, great
circles that meet on the infinity great circle (IGC, x = 0), axes with x exactly 0.

The independent truth is a velocity analysis written here from the joint equations
``omega[links[1]] - omega[links[0]] = thetadot_j u_j`` (frame at rest) by an SVD null
space, without the library's spanning tree, loop matrix or rank measures: type II where
the inputs locked still let the output move, type I where the output locked still lets
an input move, and the ratio of the output rate about P_ok to the input rate.

Every ``analyze --json`` output is parsed with a strict parser (NaN or Infinity raise),
and the library's result dictionary is checked for non-finite floats before the command
line's cleaning could hide them.
"""

from __future__ import annotations

import copy
import csv
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from randmech import TOPOLOGIES, four_bar_file, mechanism_dict, nonfinite_paths, strict_json
from spherikin import families
from spherikin.analysis import analyze_pose
from spherikin.cli import main
from spherikin.model import Mechanism
from spherikin.position import solve_pose
from spherikin.spec import mechanism_as_dict, mechanism_from_dict

FOUR_BAR: dict[str, Any] = four_bar_file("edge four-bar")
GENERIC = {name: np.array(j["axis"]) / np.linalg.norm(j["axis"]) for name, j in
           zip("ABCD", FOUR_BAR["joints"])}


def four_bar(**axes: Sequence[float]) -> Mechanism:
    """FOUR_BAR with some joint axes replaced (unnormalised axes are fine)."""
    data = copy.deepcopy(FOUR_BAR)
    for joint in data["joints"]:
        if joint["name"] in axes:
            joint["axis"] = [float(c) for c in axes[joint["name"]]]
    return mechanism_from_dict(data, source="edge case")


# ---------------------------------------------------------------------- independent truth
def _null(a: np.ndarray, tol: float) -> np.ndarray:
    """Orthonormal basis of the null space of a (columns), singular values <= tol count as 0."""
    if a.shape[0] == 0:
        return np.eye(a.shape[1])
    _, s, vt = np.linalg.svd(a)
    rank = int(np.sum(s > tol))
    return vt[rank:].T


@dataclass(frozen=True)
class Truth:
    type: str
    ratio: float | None  # single-dof only: output rate about P_ok / input rate about the axis as written
    margin: float  # how clearly the singular values decide (0: ambiguous)


def positive_shell(p: np.ndarray, atol: float = 1e-12) -> np.ndarray:
    for c in p:
        if abs(c) > atol:
            return p if c > 0 else -p
    return p


def independent_truth(mech: Mechanism, tol: float = 1e-9) -> Truth:
    """Types I/II and the ratio from the joint equations, computed here."""
    n_l, n_j = len(mech.links), len(mech.joints)
    index = {name: k for k, name in enumerate(mech.links)}
    rows = []
    for j, joint in enumerate(mech.joints):
        a, b = index[joint.links[0]], index[joint.links[1]]
        block = np.zeros((3, 3 * n_l + n_j))
        block[:, 3 * b:3 * b + 3] += np.eye(3)
        block[:, 3 * a:3 * a + 3] -= np.eye(3)
        block[:, 3 * n_l + j] = -np.asarray(joint.axis)
        rows.append(block)
    fixed = np.zeros((3, 3 * n_l + n_j))
    fixed[:, 3 * index[mech.frame]:3 * index[mech.frame] + 3] = np.eye(3)
    rows.append(fixed)
    system = np.concatenate(rows)
    motions = _null(system, tol)  # (unknowns, d)
    joint_names = [j.name for j in mech.joints]
    inputs = np.zeros((len(mech.inputs), 3 * n_l + n_j))
    for k, name in enumerate(mech.inputs):
        inputs[k, 3 * n_l + joint_names.index(name)] = 1.0
    o, k_ = index[mech.output.link], index[mech.output.reference]
    output = np.zeros((3, 3 * n_l + n_j))
    output[:, 3 * o:3 * o + 3] = np.eye(3)
    output[:, 3 * k_:3 * k_ + 3] -= np.eye(3)

    singular: list[float] = list(np.linalg.svd(system, compute_uv=False))
    locked_inputs = motions @ _null(inputs @ motions, tol)
    locked_output = motions @ _null(output @ motions, tol)
    moves_output = np.linalg.svd(output @ locked_inputs, compute_uv=False) if locked_inputs.shape[1] else np.zeros(1)
    moves_input = np.linalg.svd(inputs @ locked_output, compute_uv=False) if locked_output.shape[1] else np.zeros(1)
    type_ii = bool(moves_output.max() > tol)
    type_i = bool(moves_input.max() > tol)
    values = np.concatenate([singular, moves_output, moves_input])
    # distance of every deciding value from the tolerance, in decades
    margin = float(np.min(np.abs(np.log10(np.maximum(np.abs(values), 1e-300)) - math.log10(tol))))
    kind = {(False, False): "none", (True, False): "I", (False, True): "II", (True, True): "III"}[(type_i, type_ii)]
    ratio = None
    if len(mech.inputs) == 1 and not type_ii and motions.shape[1]:
        # the motion that moves the input most (idle motions, which move neither the input
        # nor the output, do not change the ratio)
        x = motions @ np.linalg.svd(inputs @ motions)[2][0]
        rate_in = float(inputs[0] @ x)
        omega = output @ x
        if abs(rate_in) > tol:
            speed = np.linalg.norm(omega)
            ratio = 0.0 if speed <= tol else float(omega @ positive_shell(omega / speed)) / rate_in
    return Truth(kind, ratio, margin)


# ---------------------------------------------------------------------- checks
def on_positive_shell(p: Sequence[float], atol: float = 1e-12) -> bool:
    x, y, z = p
    if abs(x) > atol:
        return x > 0
    if abs(y) > atol:
        return y > 0
    return z > 0


def check_result(data: dict[str, Any]) -> None:
    """No NaN or infinity; poles on the positive shell; undetermined poles flagged; a note
    wherever the paper's conditions and the rank truth disagree."""
    assert nonfinite_paths(data) == [], nonfinite_paths(data)
    for pole in data["poles"]:
        if pole["point"] is None:
            assert pole["determined"] is False, pole
        else:
            assert abs(math.hypot(*pole["point"]) - 1.0) < 1e-12
            assert on_positive_shell(pole["point"]), pole
    sing = data["singularity"]
    assert all(math.isfinite(v) and v >= 0 for v in sing["measures"].values()), sing
    if sing["paper_type"] is not None and sing["paper_type"] != sing["type"]:
        assert sing["note"], sing
    for sub in data.get("submechanisms", []):
        assert all(math.isfinite(v) for v in sub["measures"].values())


def analyze_cli(mech_or_path: str | Path, capsys: pytest.CaptureFixture[str], *extra: str) -> tuple[int, Any, str]:
    capsys.readouterr()
    status = main(["analyze", str(mech_or_path), "--json", *extra])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return status, (strict_json(out) if status == 0 else None), err


def write(mech: Mechanism, path: Path) -> Path:
    path.write_text(yaml.safe_dump(mechanism_as_dict(mech), sort_keys=False), encoding="utf-8")
    return path


def check_against_truth(mech: Mechanism, data: dict[str, Any], ratio_rtol: float = 1e-9) -> Truth:
    truth = independent_truth(mech)
    assert data["singularity"]["type"] == truth.type, (data["singularity"], truth)
    if truth.ratio is None:
        assert data["ratio"] is None, data["ratio"]
    elif data["ratio"] is None:
        # flagged: an instantaneous dof above the mobility (idle motions), no ratio given
        assert data["instantaneous_dof"] > data["dof"], (data["ratio"], truth)
    else:
        assert data["ratio"] == pytest.approx(truth.ratio, rel=ratio_rtol, abs=1e-12)
    return truth


# ---------------------------------------------------------------------- coincident, antipodal, zero arcs
A, B, C, D = (GENERIC[n] for n in "ABCD")
EDGE_POSES: dict[str, dict[str, Any]] = {
    # both frame pivots on one axis: crank, coupler and rocker turn as one body (ratio 1)
    "frame pivots coincident (D = A)": {"D": A},
    "frame pivots antipodal (D = -A)": {"D": -A},
    # the coupler's joint with the rocker on the input axis: the rocker is locked (type I)
    "C on the input axis (C = A)": {"C": A},
    "C antipodal to the input axis (C = -A)": {"C": -A},
    # the crank's joint with the coupler on the rocker's pivot: the input is locked (type II)
    "B on the rocker pivot (B = D)": {"B": D},
    "B antipodal to the rocker pivot (B = -D)": {"B": -D},
    "zero-arc crank (B = A)": {"B": A},
    "zero-arc coupler (C = B)": {"C": B},
    "zero-arc coupler, antipodal (C = -B)": {"C": -B},
    "zero-arc rocker (D = C)": {"D": C},
    # both: the rocker turns with the crank about A while the coupler spins idly about B
    "zero-arc ground": {"D": A, "C": B},
    "every axis the same": {"B": A, "C": A, "D": A},
    "every axis the same, mixed senses": {"B": -A, "C": A, "D": -A},
}
EXPECTED_TYPE = {
    "frame pivots coincident (D = A)": "none", "frame pivots antipodal (D = -A)": "none",
    "C on the input axis (C = A)": "I", "C antipodal to the input axis (C = -A)": "I",
    "B on the rocker pivot (B = D)": "II", "B antipodal to the rocker pivot (B = -D)": "II",
    "zero-arc crank (B = A)": "I", "zero-arc coupler (C = B)": "none", "zero-arc coupler, antipodal (C = -B)": "none",
    "zero-arc rocker (D = C)": "II", "zero-arc ground": "none", "every axis the same": "III",
    "every axis the same, mixed senses": "III",
}


@pytest.mark.parametrize("case", sorted(EDGE_POSES))
def test_coincident_antipodal_and_zero_arc_axes(case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mech = four_bar(**EDGE_POSES[case])
    data = analyze_pose(mech).as_dict()
    check_result(data)
    truth = check_against_truth(mech, data)
    assert truth.type == EXPECTED_TYPE[case]  # the independent truth agrees with the hand analysis
    status, cli, _ = analyze_cli(write(mech, tmp_path / "m.yaml"), capsys)
    assert status == 0
    # the CLI prints the same (its NumPy reference: both engines checked), strictly valid
    assert cli == strict_json(json.dumps(analyze_pose(mech, engine="numpy").as_dict()))
    check_against_truth(mech, cli)
    assert cli["singularity"]["type"] == data["singularity"]["type"]


def test_frame_pivots_coincident_ratio_is_one_and_flagged() -> None:
    """D = A: the loop is a rigid triangle turning about A, ratio +1 (the rocker turns with
    the crank); the paper's conditions all hold (P_of = P_if: the common factor), and the note
    says why the rank truth gives none."""
    for d in (A, -A):
        data = analyze_pose(four_bar(D=d)).as_dict()
        assert data["ratio"] == pytest.approx(1.0, abs=1e-12)
        sing = data["singularity"]
        assert sing["type"] == "none" and "8a" in sing["conditions"] and sing["note"]


def test_zero_arc_coupler_has_no_ratio_and_says_why() -> None:
    """C = B: the input cannot move (the coupler only spins about B); the ratio is null,
    the pole conditions give III and the note names the disagreement with the rank truth."""
    data = analyze_pose(four_bar(C=B)).as_dict()
    assert data["ratio"] is None
    assert data["instantaneous_dof"] == 1 and data["dof"] == 1
    sing = data["singularity"]
    assert sing["type"] == "none" and sing["paper_type"] == "III" and sing["note"]


# ---------------------------------------------------------------------- one great circle
def _on_circle(normal: Sequence[float], angles: Sequence[float]) -> list[np.ndarray]:
    n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    return [math.cos(t) * e1 + math.sin(t) * e2 for t in angles]


@pytest.mark.parametrize("normal", [[0, 0, 1], [1, 0, 0], [1, 2, 3], [0, 1, 1]], ids=["z=0", "IGC", "oblique", "x-axis in it"])
def test_all_joints_on_one_great_circle(normal: list[float], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The four axes coplanar: two instantaneous dof, type III; the coupler-ground and
    rocker-crank poles are not determined (their Kennedy circles coincide) and are flagged."""
    axes = _on_circle(normal, [0.1, 0.9, 1.7, 2.6])
    mech = four_bar(**dict(zip("ABCD", axes)))
    data = analyze_pose(mech).as_dict()
    check_result(data)
    check_against_truth(mech, data)
    assert data["instantaneous_dof"] == 2 and data["dof"] == 1
    assert data["ratio"] is None
    assert data["singularity"]["type"] == "III"
    secondary = {tuple(sorted(p["links"])): p for p in data["poles"] if not p["primary"]}
    for pair in (("coupler", "ground"), ("crank", "rocker")):
        assert secondary[pair]["determined"] is False and secondary[pair]["point"] is None
    status, cli, _ = analyze_cli(write(mech, tmp_path / "m.yaml"), capsys)
    assert status == 0 and cli["singularity"]["type"] == "III"


# ---------------------------------------------------------------------- near and at singularities
def _type_i_pose() -> Mechanism:
    """Crank and coupler folded onto one great circle (A, B, C coplanar): the rocker's dead
    centre, type I, built exactly: C on the great circle through A and B."""
    normal = np.cross(A, B)
    c = np.cross(normal, A)  # in the plane of A and B, 90 degrees from A
    c = (A * 0.3 + c) / np.linalg.norm(A * 0.3 + c)
    return four_bar(C=c)


def _type_ii_pose() -> Mechanism:
    """Coupler and rocker on one great circle (B, C, D coplanar): type II, built exactly."""
    normal = np.cross(B, D)
    c = np.cross(normal, D)
    c = (D * 0.5 + c) / np.linalg.norm(D * 0.5 + c)
    return four_bar(C=c)


def _perturbed(mech: Mechanism, joint: str, eps: float, seed: int) -> Mechanism:
    rng = np.random.default_rng(seed)
    axes = mech.axes.copy()
    k = mech.joint_index[joint]
    axes[k] = axes[k] + eps * rng.normal(size=3)
    return mech.with_axes(axes / np.linalg.norm(axes, axis=1, keepdims=True))


@pytest.mark.parametrize("kind", ["I", "II"])
@pytest.mark.parametrize("eps", [0.0, 1e-13, 1e-12])
def test_poses_within_1e_12_of_a_singularity(kind: str, eps: float, tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    base = _type_i_pose() if kind == "I" else _type_ii_pose()
    for seed in range(3):
        mech = _perturbed(base, "C", eps, seed)
        data = analyze_pose(mech).as_dict()
        check_result(data)
        sing = data["singularity"]
        assert sing["type"] == kind  # at the default tol (1e-9) a pose 1e-12 away is singular
        assert sing["measures"]["rank_I" if kind == "I" else "rank_II"] <= 1e-10
        assert sing["conditions"] == (["8b"] if kind == "I" else ["9b"])
        if kind == "I":
            assert data["ratio"] == 0.0
        else:
            assert data["ratio"] is None
        # with a tolerance below the distance the pose is regular, and its (huge or tiny)
        # ratio is finite and agrees with the independent velocity analysis
        tight = analyze_pose(mech, tol=1e-15).as_dict()
        check_result(tight)
        if eps:
            truth = independent_truth(mech, tol=1e-15)
            if tight["singularity"]["type"] == "none" and truth.ratio is not None:
                # near type II the ratio is ~1/eps and conditioned as badly: a few per cent
                assert tight["ratio"] == pytest.approx(truth.ratio, rel=0.05, abs=1e-9)
                if kind == "II":
                    assert abs(tight["ratio"]) > 1e9
        status, cli, _ = analyze_cli(write(mech, tmp_path / "m.yaml"), capsys)
        assert status == 0 and cli["singularity"]["type"] == kind
        status, cli, _ = analyze_cli(write(mech, tmp_path / "m.yaml"), capsys, "--tol", "1e-15")
        assert status == 0  # strictly valid JSON however large the ratio


def _rocker_driven() -> Mechanism:
    """A Grashof crank-rocker driven at the rocker (joint D, ground -> rocker), output the
    crank: the rocker's swing ends at input dead centres (type II)."""
    data = families.four_bar(*(math.radians(d) for d in (60, 20, 50, 45, 30)))
    for joint in data["joints"]:
        if joint["name"] == "D":
            joint["links"] = ["ground", "rocker"]
    data["inputs"] = [{"joint": "D"}]
    data["output"] = {"link": "crank", "reference": "ground"}
    return mechanism_from_dict(data, source="rocker-driven four-bar")


def _dead_centre(mech: Mechanism) -> tuple[float, np.ndarray]:
    for target in (math.radians(20), math.radians(-20)):
        sol = solve_pose(mech, {"D": target})
        if sol.dead_centre is not None:
            return sol.dead_centre.values["D"], sol.dead_centre.axes
    raise AssertionError("no dead centre within 20 degrees")


def test_inputs_exactly_at_a_dead_centre(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mech = _rocker_driven()
    value, axes = _dead_centre(mech)
    at_dc = mech.with_axes(axes)
    # the located pose is type II, by the library and by the independent truth
    data = analyze_pose(at_dc).as_dict()
    check_result(data)
    assert data["singularity"]["type"] == "II" and data["ratio"] is None
    assert independent_truth(at_dc).type == "II"
    # the input exactly at the dead centre: right (type II), or flagged by a small rank_II
    # (a fold: an input error of 1e-16 rad moves the pose by 1e-8), or unreachable (exit 3)
    path = write(mech, tmp_path / "rocker.yaml")
    degrees = math.degrees(value)
    status, cli, err = analyze_cli(path, capsys, "--input", f"D={degrees!r}")
    assert status in (0, 3), err
    if status == 0:
        check_result(cli)
        sing = cli["singularity"]
        assert sing["type"] in ("II", "III") or sing["measures"]["rank_II"] < 1e-6, sing
        if sing["type"] == "none":  # the ratio is then huge but finite, and agrees with the truth
            assert abs(cli["ratio"]) > 1e5
    else:
        assert "dead centre" in err
    # just beyond it: unreachable on this branch, a clean message naming the dead centre
    beyond = degrees + math.copysign(1e-6, degrees)
    status, cli, err = analyze_cli(path, capsys, "--input", f"D={beyond!r}")
    assert status == 3 and cli is None
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: input D = ") and "dead centre" in lines[0]
    # just before it: regular, with a large ratio that the independent analysis confirms
    before = value - math.copysign(math.radians(1e-6), value)
    sol = solve_pose(mech, {"D": before})
    assert sol.success
    near = mech.with_axes(sol.axes)
    data = analyze_pose(near).as_dict()
    check_result(data)
    check_against_truth(near, data, ratio_rtol=1e-6)


def test_trace_through_a_dead_centre(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mech = _rocker_driven()
    value, _ = _dead_centre(mech)
    stop = math.copysign(10.0, value)
    path = write(mech, tmp_path / "rocker.yaml")
    out = tmp_path / "trace.csv"
    capsys.readouterr()
    status = main(["trace", str(path), "--input", f"D=0:{stop}:{math.copysign(0.5, value)}", "--out", str(out)])
    text, err = capsys.readouterr()
    assert status == 0 and "Traceback" not in text + err
    with out.open(encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    for row in rows:
        deg = float(row["D_deg"])
        assert (row["assembled"] == "yes") == (abs(deg) <= abs(math.degrees(value)))
        for cell in row.values():
            assert cell.lower() not in ("nan", "inf", "-inf")
    assert "dead centre" in text


def test_trace_uses_its_tolerance(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`trace --tol` classifies each step as `analyze --tol` does at the same input."""
    out = tmp_path / "trace.csv"
    for tol in ("1e-9", "0.5"):
        capsys.readouterr()
        assert main(["trace", "four-bar", "--input", "A=0:90:45", "--tol", tol, "--out", str(out)]) == 0
        with out.open(encoding="utf-8") as handle:
            rows = list(csv.DictReader(handle))
        for row in rows:
            status, data, _ = analyze_cli("four-bar", capsys, "--input", f"A={row['A_deg']}", "--tol", tol)
            assert status == 0 and row["singularity"] == data["singularity"]["type"]
    assert {r["singularity"] for r in rows} != {"none"}  # with --tol 0.5 some step is flagged


# ---------------------------------------------------------------------- the IGC and x = 0
@pytest.mark.parametrize("meet", [[0, 0.6, 0.8], [0, -0.6, 0.8], [0, 0, 1], [0, 0, -1], [0, 1, 0], [0, -1, 0]])
def test_kennedy_circles_meeting_on_the_igc(meet: list[float], capsys: pytest.CaptureFixture[str],
                                            tmp_path: Path) -> None:
    """Choose the pose so that the coupler-ground pole P_20 (the circles through A, B and
    through D, C) lies on x = 0: it must be the representative on the positive shell
    (y > 0, or y = 0 and z > 0), equal to the independent velocity pole."""
    line = np.asarray(meet, dtype=float)
    rng = np.random.default_rng(7)
    for _ in range(5):
        e1, e2 = np.array([1.0, *rng.normal(size=2)]), np.array([1.0, *rng.normal(size=2)])
        a, b = line * rng.normal() + e1, line * rng.normal() + e1 * rng.normal()
        d, c = line * rng.normal() + e2, line * rng.normal() + e2 * rng.normal()
        mech = four_bar(A=a, B=b, C=c, D=d)
        data = analyze_pose(mech).as_dict()
        check_result(data)
        check_against_truth(mech, data, ratio_rtol=1e-8)
        pole = next(p for p in data["poles"] if set(p["links"]) == {"coupler", "ground"})
        expected = positive_shell(line)
        np.testing.assert_allclose(pole["point"], expected, atol=1e-12)
        x, y, z = pole["point"]
        assert abs(x) <= 1e-12 and (y > 1e-12 or (abs(y) <= 1e-12 and z > 0))
    status, cli, _ = analyze_cli(write(mech, tmp_path / "m.yaml"), capsys)
    assert status == 0
    np.testing.assert_allclose(next(p for p in cli["poles"] if set(p["links"]) == {"coupler", "ground"})["point"],
                               expected, atol=1e-12)


def test_axes_with_x_exactly_zero(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Primary poles of axes on the IGC: the positive-shell representative, exactly, with
    no negative zero; the pose keeps each axis's sense as written."""
    axes = {"A": [0.0, 0.0, -1.0], "B": [-0.0, -0.6, 0.8], "C": [0.7, 0.5, 0.5], "D": [0.0, -1.0, 0.0]}
    mech = four_bar(**axes)
    data = analyze_pose(mech).as_dict()
    check_result(data)
    check_against_truth(mech, data)
    primary = {tuple(sorted(p["links"])): p["point"] for p in data["poles"] if p["primary"]}
    assert primary[("crank", "ground")] == [0.0, 0.0, 1.0]
    assert primary[("coupler", "crank")] == [0.0, 0.6, -0.8]
    assert primary[("ground", "rocker")] == [0.0, 1.0, 0.0]
    for point in primary.values():
        assert all(math.copysign(1.0, c) > 0 for c in point if c == 0.0)  # +0.0, never -0.0
    assert data["pose"]["A"] == [0.0, 0.0, -1.0] and data["pose"]["D"] == [0.0, -1.0, 0.0]
    path = tmp_path / "x0.json"
    path.write_text(json.dumps(mechanism_as_dict(mech)), encoding="utf-8")
    status, cli, _ = analyze_cli(path, capsys)
    assert status == 0
    assert {tuple(sorted(p["links"])): p["point"] for p in cli["poles"] if p["primary"]} == primary


def test_every_axis_on_the_igc(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    axes = {"A": [0, 0, 1], "B": [0, -1, 0], "C": [0, -1, -1], "D": [0, 1, -1]}
    mech = four_bar(**axes)
    data = analyze_pose(mech).as_dict()
    check_result(data)
    check_against_truth(mech, data)
    for pole in data["poles"]:
        if pole["point"] is not None:
            assert pole["point"][0] == 0.0
    status, cli, _ = analyze_cli(write(mech, tmp_path / "m.yaml"), capsys)
    assert status == 0 and cli["singularity"]["type"] == "III"


# ---------------------------------------------------------------------- degenerate poses, generated
#: Directions that coincide, oppose, lie on common great circles and on the IGC.
DIRECTIONS = [np.array(v, dtype=float) / np.linalg.norm(v) for v in (
    [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1], [0, 0.6, 0.8], [0, -0.6, 0.8],
    [1, 1, 0], [1, 0, 1], [0, 1, 1], [1, 1, 1], [-1, 1, 1], [0.5, 0.0, 0.866], [0.7, 0.5, 0.5], [0.5, 0.7, 0.5],
)]


@settings(deadline=None, max_examples=150, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(["four-bar", "watt", "stephenson", "5r"]), st.data())
def test_degenerate_poses_are_right_or_flagged(kind: str, data: st.DataObject) -> None:
    topology = TOPOLOGIES[kind]
    axes = np.array([data.draw(st.sampled_from(DIRECTIONS)) for _ in topology.joints])
    mech = mechanism_from_dict(mechanism_dict(topology, axes), source=f"degenerate {kind}")
    result = analyze_pose(mech).as_dict()
    check_result(result)
    truth = independent_truth(mech)
    if truth.margin < 2.0:  # a deciding singular value within two decades of the tolerance
        return
    assert result["singularity"]["type"] == truth.type, (axes, result["singularity"], truth)
    if truth.ratio is not None and result["ratio"] is not None:
        assert result["ratio"] == pytest.approx(truth.ratio, rel=1e-7, abs=1e-9)
    json.dumps(result, allow_nan=False)
