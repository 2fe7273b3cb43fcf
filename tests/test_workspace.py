"""The workspace grid, its curves and its summary (spherikin.workspace, `spherikin workspace`).

Every check is against a computation of its own: the curves' points against an
independent per-leg solve (a root search over each leg's input angle) and the test's own
A and B; the grid against the inverse kinematics of single orientations; the global
conditioning index against an area-uniform quadrature; the self-motion points against
the condition that a platform axis meets its base axis.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

pytest.importorskip("xarray")
pytest.importorskip("netCDF4")

import spherikin
from spherikin import families
from spherikin.analysis import analyze_pose
from spherikin.cli import main
from spherikin.spec import mechanism_as_dict, mechanism_from_dict
from spherikin.workspace import (
    condition_numbers,
    leg_matrices,
    leg_plan,
    output_frame,
    output_jacobian,
    run_workspace,
    summarize_workspace,
    workspace_spec,
)
from spherikin.workspace.grid import Evaluator
from spherikin.workspace.scalar import ScalarLegs

EYE = mechanism_from_dict(families.agile_eye())
WRIST = mechanism_from_dict(families.three_rrr(*np.radians((50, 70, 40, 30, 60))))
DOCS = Path(__file__).resolve().parents[1] / "docs"


def five_r_point() -> spherikin.Mechanism:
    data = mechanism_as_dict(spherikin.load_mechanism("5r"))
    data["output"]["point"] = "C"
    return mechanism_from_dict(data)


def rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def tt_rotation(mech, phi: float, theta: float, sigma: float) -> np.ndarray:
    q = output_frame(mech).basis
    return q @ rz(phi) @ ry(theta) @ rz(sigma - phi) @ q.T


def own_middle(mech, rotation: np.ndarray, k: int, sign: int) -> np.ndarray | None:
    """Independently: leg k's middle axis B_k with det[A, C, B] of the sign, by a root search
    over the input angle alpha of (Rot(A, alpha) B0) . (R C0) = cos(distal)."""
    a, b0, c0 = (mech.axes[mech.joint_index[f"{n}{k}"]] for n in "ABC")
    c = rotation @ c0

    def b(alpha: float) -> np.ndarray:
        return Rotation.from_rotvec(alpha * a).apply(b0)

    def f(alpha: float) -> float:
        return float(b(alpha) @ c - b0 @ c0)

    grid = np.linspace(-math.pi, math.pi, 721)
    vals = [f(x) for x in grid]
    for i in range(len(grid) - 1):
        if np.sign(vals[i]) != np.sign(vals[i + 1]):
            m = b(brentq(f, grid[i], grid[i + 1], xtol=1e-15))
            if np.sign(np.linalg.det(np.stack([a, c, m]))) == sign:
                return m
    return None


def own_det_a(mech, rotation: np.ndarray, branch) -> float:
    """det A with rows B_k x C_k (the inputs at A_k), from the independent leg solve."""
    rows = []
    for k, sign in zip((1, 2, 3), branch):
        m = own_middle(mech, rotation, k, sign)
        assert m is not None
        rows.append(np.cross(m, rotation @ mech.axes[mech.joint_index[f"C{k}"]]))
    return float(np.linalg.det(np.stack(rows)))


@pytest.fixture(scope="module")
def wrist_ws(tmp_path_factory):
    out = tmp_path_factory.mktemp("ws") / "wrist.nc"
    spec = workspace_spec(WRIST, tilt=(0, 80, 4), azimuth=(-180, 180, 6), torsion=10)
    return run_workspace(WRIST, spec, out), out


def curve_points(ds, kind: str):
    sel = np.asarray(ds["curve_type"].values).astype(str) == kind
    return (np.asarray(ds["curve_tilt"].values)[sel], np.asarray(ds["curve_azimuth"].values)[sel],
            np.asarray(ds["curve_mode"].values)[sel], np.asarray(ds["curve_leg"].values)[sel])


def test_type_ii_curve_points_have_det_a_zero(wrist_ws):
    ds, _ = wrist_ws
    tilt, az, modes, _ = curve_points(ds, "II")
    assert len(tilt) > 50
    branches = json.loads(ds.attrs["modes"])
    picks = np.linspace(0, len(tilt) - 1, 12).astype(int)
    for i in picks:
        rotation = tt_rotation(WRIST, math.radians(az[i]), math.radians(tilt[i]), math.radians(10))
        branch = branches[modes[i]]
        scale = own_det_a(WRIST, tt_rotation(WRIST, 0.3, 0.2, 0.1), branch)  # a typical size
        assert abs(own_det_a(WRIST, rotation, branch)) < 1e-9 * max(1.0, abs(scale))
        # the rank truth agrees: the inputs locked, the platform can still move
        mode = next(m for m in spherikin.ik(WRIST, rotation).working_modes if list(m.branch) == branch)
        assert analyze_pose(WRIST, mode.axes).singularity.type in ("II", "III")


def test_type_i_curve_points_have_det_b_zero(wrist_ws):
    ds, _ = wrist_ws
    tilt, az, _, legs = curve_points(ds, "I")
    assert len(tilt) > 50 and set(legs) == {1, 2, 3}
    proximal, distal = math.radians(50), math.radians(70)
    for i in np.linspace(0, len(tilt) - 1, 15).astype(int):
        k = int(legs[i])
        rotation = tt_rotation(WRIST, math.radians(az[i]), math.radians(tilt[i]), math.radians(10))
        a = WRIST.axes[WRIST.joint_index[f"A{k}"]]
        c = rotation @ WRIST.axes[WRIST.joint_index[f"C{k}"]]
        span = math.acos(float(np.clip(a @ c, -1, 1)))
        # the leg is stretched or folded: its arcs span exactly the distance A-C
        assert min(abs(span - (proximal + distal)), abs(span - abs(proximal - distal))) < 1e-9
        modes = spherikin.ik(WRIST, rotation).working_modes
        for mode in modes:  # det B (the diagonal det[A_k, B_k, C_k]) vanishes in every mode
            b = mode.axes[WRIST.joint_index[f"B{k}"]]
            assert abs(np.linalg.det(np.stack([a, b, c]))) < 1e-9
            assert abs(float(leg_matrices(WRIST, leg_plan(WRIST), mode.axes)[1])) < 1e-9


def test_the_grid_equals_the_inverse_kinematics(wrist_ws):
    ds, _ = wrist_ws
    rng = np.random.default_rng(3)
    tilts, azs = ds["tilt"].values, ds["azimuth"].values
    for _ in range(25):
        i, j = int(rng.integers(len(tilts))), int(rng.integers(len(azs)))
        reach = ds["reachable"].values[i, j]
        try:
            modes = spherikin.ik(WRIST, tt=(azs[j], tilts[i], 10), degrees=True).working_modes
        except spherikin.AssemblyError:
            assert not reach.any()
            continue
        assert reach.all()
        for k, mode in enumerate(modes):
            assert list(mode.branch) == json.loads(ds.attrs["modes"])[k]
            assert ds["condition_number"].values[i, j, k] == pytest.approx(mode.condition_number, rel=1e-9)
            for name, value in mode.inputs.items():
                assert ds[f"input_{name}"].values[i, j, k] == pytest.approx(math.degrees(value), abs=1e-9)
            assert ["none", "I", "II", "III"][int(ds["type"].values[i, j, k])] == mode.type


def test_the_plain_float_closed_forms_equal_the_batched_ones():
    for mech, kind in ((WRIST, "tilt"), (five_r_point(), "elevation")):
        spec = workspace_spec(mech, **({"tilt": (0, 60, 5)} if kind == "tilt" else {"elevation": (-30, 30, 5)}))
        ev = Evaluator.of(mech, spec)
        scalar = ScalarLegs(ev)
        rng = np.random.default_rng(1)
        for _ in range(40):
            r, a = float(rng.uniform(0, 1.0)), float(rng.uniform(-math.pi, math.pi))
            rotation, point = ev.targets(np.array(r), np.array(a))
            base, sols, ok = ev.legs(rotation, point)
            poses = ev.poses(base, sols, ok, spec.modes)
            det_a, _ = leg_matrices(mech, ev.plan, poses)
            plain = scalar.solve(scalar.target(r, a))
            for k, branch in enumerate(spec.modes):
                got = scalar.det_a(plain, branch)
                if np.isnan(det_a[k]):
                    assert math.isnan(got)
                else:
                    assert got == pytest.approx(float(det_a[k]), abs=1e-12)
            disc = ev.discriminants(base)
            for k, sol in enumerate(plain):
                assert sol[4] == pytest.approx(float(disc[k]), abs=1e-12)


def test_the_gci_is_the_area_mean_of_the_inverse_condition_number():
    spec = workspace_spec(EYE, tilt=(0, 90, 1), azimuth=(-180, 180, 2), mode="---")
    ds = run_workspace(EYE, spec, curves=False)
    gci = float(ds["gci"].values[0])
    # independently: an area-uniform rule, midpoints in cos(theta) and phi (equal areas)
    ev = Evaluator.of(EYE, spec)
    u = (np.arange(120) + 0.5) / 120
    phi = -math.pi + (np.arange(180) + 0.5) * 2 * math.pi / 180
    theta, ph = np.meshgrid(np.arccos(u), phi, indexing="ij")
    rotation, _ = ev.targets(theta, ph)
    base, sols, ok = ev.legs(rotation, None)
    poses = ev.poses(base, sols, ok, spec.modes)[..., 0, :, :]
    kappa = condition_numbers(output_jacobian(EYE, poses))
    inv = np.where(np.isfinite(kappa), 1.0 / kappa, 0.0)
    assert ok.all()
    assert gci == pytest.approx(float(inv.mean()), abs=2e-3)
    assert 0.0 < gci < 1.0


def test_the_largest_free_tilt_is_free_and_tight(wrist_ws):
    ds, _ = wrist_ws
    summary = summarize_workspace(ds)
    spec = workspace_spec(WRIST, tilt=(0, 80, 4), azimuth=(-180, 180, 6), torsion=10)
    ev = Evaluator.of(WRIST, spec)
    az = np.linspace(-math.pi, math.pi, 3600, endpoint=False)

    def state(theta: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        rotation, _ = ev.targets(np.full(az.shape, theta), az)
        base, sols, ok = ev.legs(rotation, None)
        det_a, _ = leg_matrices(WRIST, ev.plan, ev.poses(base, sols, ok, spec.modes))
        return det_a, ok, ev.discriminants(base)

    home_det, _, _ = state(0.0)
    for k, mode in enumerate(summary["modes"]):
        free = math.radians(mode["largest_free_tilt"])
        assert 0 < free < math.radians(80)
        inside = [state(t) for t in np.linspace(0.0, free - 1e-7, 30)]
        for det_a, ok, disc in inside:  # every orientation inside: reachable, det A of home's sign
            assert ok.all() and np.all(np.sign(det_a[:, k]) == np.sign(home_det[0, k]))
        # just beyond, some orientation is singular or out of reach (the bound is tight)
        det_a, ok, _ = state(free + 1e-4)
        assert (~ok).any() or np.any(np.sign(det_a[:, k]) != np.sign(home_det[0, k]))


def test_the_agile_eyes_self_motion_points():
    spec = workspace_spec(EYE, tilt=(0, 120, 2), azimuth=(-180, 180, 4), mode="---")
    ds = run_workspace(EYE, spec)
    n = ds.sizes["singular_point"]
    assert n == 3 and ds.sizes["curve_point"] == 0  # det A keeps its sign: no curve crosses the slice
    for k in range(n):
        leg = int(ds["point_leg"].values[k])
        rotation = tt_rotation(EYE, math.radians(float(ds["point_azimuth"].values[k])),
                               math.radians(float(ds["point_tilt"].values[k])), 0.0)
        a = EYE.axes[EYE.joint_index[f"A{leg}"]]
        c = rotation @ EYE.axes[EYE.joint_index[f"C{leg}"]]
        assert np.linalg.norm(c - int(ds["point_sign"].values[k]) * a) < 1e-10
        assert str(ds["point_type"].values[k]) == "III"
    # every other orientation of the slice is free of singularities up to the points' tilt
    free = float(ds["largest_free_tilt"].values[0])
    assert free == pytest.approx(float(np.min(ds["point_tilt"].values)), abs=1e-9)


def test_the_5r_point_workspace_has_four_modes(tmp_path):
    five = five_r_point()
    spec = workspace_spec(five, elevation=(-40, 40, 4), azimuth=(0, 100, 4))
    ds = run_workspace(five, spec, tmp_path / "five.nc")
    assert ds.sizes["mode"] == 4
    assert sorted(str(x) for x in ds["mode_label"].values) == ["++", "+-", "-+", "--"]
    branches = json.loads(ds.attrs["modes"])
    tilt, az = np.asarray(ds["curve_elevation"].values), np.asarray(ds["curve_azimuth"].values)
    kinds, modes = np.asarray(ds["curve_type"].values).astype(str), np.asarray(ds["curve_mode"].values)
    frame = output_frame(five).basis
    sel = np.flatnonzero(kinds == "II")
    assert len(sel)
    for i in sel[:: max(1, len(sel) // 8)]:
        el, a = math.radians(tilt[i]), math.radians(az[i])
        p = frame @ np.array([math.cos(el) * math.cos(a), math.cos(el) * math.sin(a), math.sin(el)])
        mode = next(m for m in spherikin.ik(five, direction=(az[i], tilt[i]), degrees=True).working_modes
                    if list(m.branch) == branches[modes[i]])
        # det A = det[B, D, p]: the middle axes and the point on one great circle
        b, d = mode.axes[five.joint_index["B"]], mode.axes[five.joint_index["D"]]
        assert abs(np.linalg.det(np.stack([b, d, p]))) < 1e-9


def test_chunks_give_the_same_file(tmp_path):
    spec = workspace_spec(WRIST, tilt=(0, 40, 5), azimuth=(-180, 180, 20), torsion=-5)
    one = run_workspace(WRIST, spec, tmp_path / "one.nc", rows_per_block=1000)
    many = run_workspace(WRIST, spec, tmp_path / "many.nc", rows_per_block=2)
    for name in one.data_vars:
        if one[name].dims and one[name].dims[0] == "tilt":  # the grid: the same, bit for bit
            np.testing.assert_array_equal(one[name].values, many[name].values, err_msg=name)
        elif one[name].dims == ("mode",) and one[name].dtype.kind == "f":  # sums in another order
            np.testing.assert_allclose(one[name].values, many[name].values, rtol=1e-12, err_msg=name)
    assert int(one.attrs["complete"]) == 1


def test_the_command_line_and_its_figure(tmp_path, capsys):
    wide = tmp_path / "wide.yaml"
    assert main(["new", "3-rrr", "--proximal", "50", "--distal", "70", "--base-cone", "40", "--platform-cone", "30",
                 "--out", str(wide)]) == 0
    capsys.readouterr()
    out = tmp_path / "ws.nc"
    assert main(["workspace", str(wide), "--tilt", "0:60:5", "--azimuth", "-180:180:10", "--torsion", "10",
                 "--out", str(out), "--json", "--no-progress"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert len(summary["modes"]) == 8 and summary["out"] == str(out)
    assert sum(m["home"] for m in summary["modes"]) == 1
    png = tmp_path / "ws.png"
    assert main(["plot", str(out), "--out", str(png)]) == 0
    import matplotlib.image as mpimg

    img = mpimg.imread(png)
    assert img.ndim == 3 and float(np.var(img[..., :3])) > 0
    assert main(["workspace", str(wide), "--mode", "+-+", "--tilt", "0:20:5", "--out", str(out), "--no-progress"]) == 0
    assert "+-+" in capsys.readouterr().out
    for bad in (["--tilt", "0:200:1"], ["--tilt", "5:1:1"], ["--mode", "+-"], ["--mode", "+x+"],
                ["--elevation", "0:10:1"], ["--azimuth", "a:b:c"]):
        assert main(["workspace", str(wide), "--out", str(out), "--no-progress", *bad]) == 2, bad
        assert "error:" in capsys.readouterr().err


def test_every_field_of_the_file_and_summary_is_documented(wrist_ws, capsys):
    ds, _ = wrist_ws
    text = (DOCS / "json.md").read_text(encoding="utf-8")
    spans = set(re.findall(r"`([^`\n]+)`", text))
    names = set(ds.variables) | set(ds.dims) | set(ds.attrs)
    names = {re.sub(r"^input_.*", "input_<input>", re.sub(r"^measure_.*", "measure_<cond>",
                                                          re.sub(r"^branch_leg\d+", "branch_leg<k>", n)))
             for n in names}
    summary = summarize_workspace(ds)
    names |= set(summary) | set(summary["modes"][0])
    assert not sorted(names - spans)
