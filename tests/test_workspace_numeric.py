"""The workspace grid of mechanisms whose legs are solved numerically, an output relative to
a moving reference, resumed runs, the ill-conditioned fraction and the free tilt's bound.

Each check is against a computation of its own: the numeric grid against the closed-form
grid and against single-orientation IK; an output relative to a moving reference against
the forward position analysis and the rotations fitted to the links' axes; a resumed file
against one run straight through; the ill-conditioned fraction and the GCI against an
area-uniform quadrature of condition numbers computed from the poses of the test's own
per-leg root search; the free tilt's bound against the Agile Eye's self-motion tilt
arccos(-1/5).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

pytest.importorskip("xarray")
pytest.importorskip("netCDF4")

import spherikin
from spherikin import families
from spherikin.cli import main
from spherikin.spec import mechanism_as_dict, mechanism_from_dict
from spherikin.sweeps.runner import ResumeError
from spherikin.workspace import (
    condition_numbers,
    leg_plan,
    output_frame,
    output_jacobian,
    run_workspace,
    summarize_workspace,
    workspace_spec,
)

EYE = mechanism_from_dict(families.agile_eye())
WRIST = mechanism_from_dict(families.three_rrr(*np.radians((50, 70, 40, 30, 60))))


def inputs_of(ds, mech) -> np.ndarray:
    return np.stack([ds[f"input_{n}"].values for n in mech.inputs], axis=-1)


def wrapped_deg(x: np.ndarray) -> np.ndarray:
    return (x + 180.0) % 360.0 - 180.0


def test_the_numeric_grid_equals_the_closed_form_grid(tmp_path):
    spec_c = workspace_spec(WRIST, tilt=(0, 60, 15), azimuth=(-180, 180, 60), torsion=10)
    spec_n = workspace_spec(WRIST, tilt=(0, 60, 15), azimuth=(-180, 180, 60), torsion=10, method="numeric")
    assert len(spec_n.modes) == 8 and spec_n.home is not None
    closed = run_workspace(WRIST, spec_c, tmp_path / "c.nc", curves=False)
    numeric = run_workspace(WRIST, spec_n, tmp_path / "n.nc", curves=False)
    assert numeric.attrs["curve_method"] == "none" and numeric.attrs["free_method"] == "rays"
    ic, inn = inputs_of(closed, WRIST), inputs_of(numeric, WRIST)
    kc, kn = closed["condition_number"].values, numeric["condition_number"].values
    assert closed["reachable"].values.any() and (~closed["reachable"].values).any()
    for i, j in np.ndindex(ic.shape[:2]):
        a = np.all(np.isfinite(ic[i, j]), axis=-1)
        b = np.all(np.isfinite(inn[i, j]), axis=-1)
        assert a.sum() == b.sum()  # the same number of working modes reach
        for k in np.flatnonzero(a):  # each closed-form mode is one of the numeric modes
            gap = np.max(np.abs(wrapped_deg(inn[i, j][b] - ic[i, j, k])), axis=-1)
            best = int(np.argmin(gap))
            assert gap[best] < 1e-9
            assert kn[i, j][b][best] == pytest.approx(kc[i, j, k], rel=1e-9)
    # the file's mode: the numeric labels of the mode whose inputs are all zero at R = I
    file_mode = [m for m in spherikin.ik(WRIST, rotvec=(0, 0, 0), method="numeric").working_modes
                 if all(abs(v) < 1e-9 for v in m.inputs.values())]
    assert len(file_mode) == 1 and file_mode[0].branch == spec_n.home
    home = int(numeric.attrs["home_mode"])
    assert spec_n.modes[home] == spec_n.home and summarize_workspace(numeric)["modes"][home]["home"]


def test_a_numeric_leg_is_mapped_as_ik_solves_it(tmp_path):
    watt = spherikin.load_mechanism("watt")
    plan = leg_plan(watt)
    assert [leg.kind for leg in plan.legs] == ["numeric"] and plan.direct
    axis = watt.axes[plan.direct[0]]  # the output turns about its joint with the frame
    spec = workspace_spec(watt, tilt=(0, 10, 5), azimuth=(-180, 180, 90), torsion=25, axis=axis)
    ds = run_workspace(watt, spec, tmp_path / "watt.nc")
    reach = ds["reachable"].values
    assert not reach[1:].any()  # tilted: the joint with the frame cannot keep its axis
    for j, az in enumerate(ds["azimuth"].values):
        modes = spherikin.ik(watt, tt=(az, 0.0, 25.0), degrees=True, axis=axis).working_modes
        assert len(modes) == int(reach[0, j].sum()) >= 1
        for k, mode in enumerate(modes):
            assert mode.label == str(ds["mode_label"].values[k])
            assert ds["input_A"].values[0, j, k] == pytest.approx(math.degrees(mode.inputs["A"]), abs=1e-9)
            assert ds["condition_number"].values[0, j, k] == pytest.approx(mode.condition_number, rel=1e-9)


# ---------------------------------------------------------------------- a moving reference
def relative_to_coupler() -> spherikin.Mechanism:
    data = mechanism_as_dict(spherikin.load_mechanism("four-bar"))
    data["output"]["reference"] = "coupler"
    return mechanism_from_dict(data)


def link_rotation(mech, axes: np.ndarray, link: str) -> np.ndarray:
    idx = [j for j, jt in enumerate(mech.joints) if link in jt.links]
    rot, _ = Rotation.align_vectors(axes[idx], mech.axes[idx])
    return rot.as_matrix()


def test_the_output_relative_to_a_moving_reference():
    mech = relative_to_coupler()
    for x in (0.3, -0.7, 1.2):
        forward = spherikin.solve_pose(mech, {"A": x}).axes
        # independently: R = R_k^T R_o, the rotations fitted to the links' axes
        r = link_rotation(mech, forward, "coupler").T @ link_rotation(mech, forward, "rocker")
        result = spherikin.ik(mech, r)
        gaps = [np.abs(m.axes - forward).max() for m in result.working_modes]
        best = int(np.argmin(gaps))
        assert gaps[best] < 1e-12  # the pose in frame coordinates: the ground where the file has it
        assert result.working_modes[best].inputs["A"] == pytest.approx(x, abs=1e-12)
        for mode in result.working_modes:  # every mode puts the output at R relative to the coupler
            got = link_rotation(mech, mode.axes, "coupler").T @ link_rotation(mech, mode.axes, "rocker")
            assert np.abs(got - r).max() < 1e-12
            np.testing.assert_allclose(mode.axes[[0, 3]], mech.axes[[0, 3]], atol=1e-12)  # A, D on the ground


def test_the_grid_of_an_output_relative_to_a_moving_reference(tmp_path):
    mech = relative_to_coupler()
    axis = mech.axes[mech.joint_index["C"]]
    spec = workspace_spec(mech, tilt=(0, 4, 4), azimuth=(0, 90, 90), torsion=-12, axis=axis)
    ds = run_workspace(mech, spec, tmp_path / "fb.nc")
    assert ds["reachable"].values[0].all() and not ds["reachable"].values[1].any()
    modes = spherikin.ik(mech, rotvec=tuple(-12.0 * axis), degrees=True).working_modes
    for k, mode in enumerate(modes):
        assert ds["input_A"].values[0, 0, k] == pytest.approx(math.degrees(mode.inputs["A"]), abs=1e-9)
        # and the forward analysis of that input turns the rocker by -12 degrees about C on the coupler
        pose = spherikin.solve_pose(mech, {"A": mode.inputs["A"]}).axes
        if np.abs(pose - mode.axes).max() < 1e-9:
            rel = link_rotation(mech, pose, "coupler").T @ link_rotation(mech, pose, "rocker")
            assert Rotation.from_matrix(rel).as_rotvec() == pytest.approx(math.radians(-12) * axis, abs=1e-10)


# ---------------------------------------------------------------------- resume
def test_resume_completes_an_interrupted_file(tmp_path):
    spec = workspace_spec(WRIST, tilt=(0, 40, 5), azimuth=(-180, 180, 20), torsion=-5)
    whole = run_workspace(WRIST, spec, tmp_path / "whole.nc", rows_per_block=2)
    out = tmp_path / "part.nc"
    calls = []

    def stop(stage: str, done: int, total: int) -> None:
        calls.append(done)
        if stage == "poses" and len(calls) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_workspace(WRIST, spec, out, rows_per_block=2, progress=stop)
    import xarray as xr

    with xr.open_dataset(out) as part:
        assert int(part.attrs["complete"]) == 0
        rows = np.asarray(part["computed"].values).all(axis=(1, 2))
        assert rows[:4].all() and not rows[4:].any()
    resumed = run_workspace(WRIST, spec, out, rows_per_block=2, resume=True)
    assert int(resumed.attrs["complete"]) == 1
    for name in whole.data_vars:
        if whole[name].dims and whole[name].dims[0] == "tilt":
            np.testing.assert_array_equal(whole[name].values, resumed[name].values, err_msg=name)
    a, b = summarize_workspace(whole), summarize_workspace(resumed)
    assert a["modes"] == b["modes"]
    other = workspace_spec(WRIST, tilt=(0, 40, 5), azimuth=(-180, 180, 20), torsion=0)
    with pytest.raises(ResumeError):
        run_workspace(WRIST, other, out, resume=True)


# ---------------------------------------------------------------------- the summary's measures
def own_leg_middles(mech, rotation: np.ndarray, k: int) -> list[np.ndarray]:
    """Leg k's middle axes B_k, by a root search over its input angle (as test_ik.py)."""
    a, b0, c0 = (mech.axes[mech.joint_index[f"{n}{k}"]] for n in "ABC")
    c = rotation @ c0

    def b(alpha: float) -> np.ndarray:
        return Rotation.from_rotvec(alpha * a).apply(b0)

    def f(alpha: float) -> float:
        return float(b(alpha) @ c - b0 @ c0)

    grid = np.linspace(-math.pi, math.pi, 181)
    vals = [f(x) for x in grid]
    return [b(brentq(f, grid[i], grid[i + 1], xtol=1e-15)) for i in range(len(grid) - 1)
            if np.sign(vals[i]) != np.sign(vals[i + 1])]


def own_condition(mech, rotation: np.ndarray, branch) -> float:
    pose = mech.axes.copy()
    for k, sign in zip((1, 2, 3), branch):
        a = mech.axes[mech.joint_index[f"A{k}"]]
        c = rotation @ mech.axes[mech.joint_index[f"C{k}"]]
        m = next(m for m in own_leg_middles(mech, rotation, k) if np.sign(np.linalg.det(np.stack([a, c, m]))) == sign)
        pose[mech.joint_index[f"B{k}"]] = m
        pose[mech.joint_index[f"C{k}"]] = c
    return float(condition_numbers(output_jacobian(mech, pose)))


def test_the_agile_eyes_gci_and_ill_conditioned_fraction_by_quadrature():
    spec = workspace_spec(EYE, tilt=(0, 90, 1), azimuth=(-180, 180, 2), mode="---", condition_limit=3.0)
    ds = run_workspace(EYE, spec, curves=False)
    gci, ill = float(ds["gci"].values[0]), float(ds["ill_conditioned_fraction"].values[0])
    # independently: midpoints equal in area (cos theta, phi) over the hemisphere, each pose
    # from a per-leg root search; the three legs are alike by symmetry, so phi covers a third
    q = output_frame(EYE).basis
    n_u, n_phi = 24, 12
    inv, above = [], []
    for u in (np.arange(n_u) + 0.5) / n_u:
        for phi in -math.pi / 3 + (np.arange(n_phi) + 0.5) * (2 * math.pi / 3) / n_phi:
            theta = math.acos(u)
            local = Rotation.from_euler("ZYZ", [phi, theta, -phi]).as_matrix()
            kappa = own_condition(EYE, q @ local @ q.T, (-1, -1, -1))
            inv.append(1.0 / kappa)
            above.append(kappa > 3.0)
    assert float(np.mean(inv)) == pytest.approx(0.4104, abs=2e-3)
    assert gci == pytest.approx(float(np.mean(inv)), abs=3e-3)
    assert 0.0 < ill < 1.0
    assert ill == pytest.approx(float(np.mean(above)), abs=0.03)
    assert summarize_workspace(ds)["condition_limit"] == 3.0


def test_the_free_tilt_at_the_grids_edge_is_a_lower_bound():
    self_motion = math.degrees(math.acos(-1 / 5))  # the Agile Eye's first singularity at torsion 0
    short = run_workspace(EYE, workspace_spec(EYE, tilt=(0, 60, 3), azimuth=(-180, 180, 6), mode="---"))
    long = run_workspace(EYE, workspace_spec(EYE, tilt=(0, 120, 3), azimuth=(-180, 180, 6), mode="---"))
    s, lg = summarize_workspace(short)["modes"][0], summarize_workspace(long)["modes"][0]
    assert s["largest_free_tilt"] == pytest.approx(60.0) and s["largest_free_tilt_lower_bound"] is True
    assert lg["largest_free_tilt"] == pytest.approx(self_motion, abs=1e-9)
    assert lg["largest_free_tilt_lower_bound"] is False


def test_the_command_line_resumes_and_solves_numerically(tmp_path, capsys):
    out = tmp_path / "ws.nc"
    args = ["workspace", "3-rrr", "--tilt", "0:30:10", "--azimuth", "-180:180:90", "--out", str(out), "--no-progress"]
    assert main([*args, "--numeric", "--condition-limit", "4", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["condition_limit"] == 4.0 and len(summary["modes"]) == 8
    assert all(0.0 <= m["ill_conditioned_fraction"] <= 1.0 for m in summary["modes"])
    assert main([*args, "--numeric", "--condition-limit", "4", "--resume", "--json"]) == 0  # a complete file: kept
    assert json.loads(capsys.readouterr().out)["modes"] == summary["modes"]
    assert main([*args, "--resume"]) == 2  # other arguments (not --numeric)
    assert "error:" in capsys.readouterr().err
    assert main([*args[:-3], "--out", str(tmp_path / "none.nc"), "--no-progress", "--resume"]) == 2
    assert main([*args, "--condition-limit", "1"]) == 2
    capsys.readouterr()
    assert main(["plot", "--help"]) == 0
    assert "workspace" in capsys.readouterr().out


def test_the_agile_eye_is_isotropic_at_home_by_finite_differences():
    """κ = 1 at home in the home mode, the Jacobian differenced from the forward position
    analysis (continuation), and the grid's value at tilt 0 agrees."""
    home = next(m for m in spherikin.ik(EYE, rotvec=(0, 0, 0)).working_modes if m.home)
    at = EYE.with_axes(home.axes)
    cols = []
    h = 1e-6
    idx = [j for j, jt in enumerate(EYE.joints) if EYE.output.link in jt.links]
    for name in EYE.inputs:
        ends = []
        for s in (1.0, -1.0):
            pose = spherikin.solve_pose(at, {name: s * h}).axes
            rot, _ = Rotation.align_vectors(pose[idx], home.axes[idx])
            ends.append(rot.as_rotvec())
        cols.append((ends[0] - ends[1]) / (2 * h))
    s = np.linalg.svd(np.column_stack(cols), compute_uv=False)
    assert s[0] / s[-1] == pytest.approx(1.0, abs=1e-6)
    assert home.condition_number == pytest.approx(1.0, abs=1e-9)
    ds = run_workspace(EYE, workspace_spec(EYE, tilt=(0, 10, 5), azimuth=(-180, 180, 90)), curves=False)
    k = int(ds.attrs["home_mode"])
    np.testing.assert_allclose(ds["condition_number"].values[0, :, k], 1.0, atol=1e-9)


def test_checkpoints_keep_the_blocks_done(tmp_path, monkeypatch):
    """While the run goes on, OUT is a whole file with the blocks done so far (a killed run
    keeps them), and resuming from it gives the file of one run."""
    import shutil

    import netCDF4

    from spherikin.workspace import dataset as wd

    monkeypatch.setattr(wd, "CHECKPOINT_SECONDS", 0.0)
    spec = workspace_spec(WRIST, tilt=(0, 30, 5), azimuth=(-180, 180, 30))
    out, kept = tmp_path / "ws.nc", tmp_path / "kept.nc"
    seen = []

    def look(stage: str, done: int, total: int) -> None:
        if stage == "poses" and done < total and not seen:
            shutil.copyfile(out, kept)  # what a kill now would leave
            with netCDF4.Dataset(kept) as nc:
                seen.append((int(nc.complete), np.asarray(nc["computed"][:]).all(axis=(1, 2))))

    whole = run_workspace(WRIST, spec, out, rows_per_block=2, progress=look)
    complete, rows = seen[0]
    assert complete == 0 and rows[:2].all() and not rows[2:].any()
    resumed = run_workspace(WRIST, spec, kept, rows_per_block=2, resume=True)
    for name in whole.data_vars:
        if whole[name].dims and whole[name].dims[0] == "tilt":
            np.testing.assert_array_equal(whole[name].values, resumed[name].values, err_msg=name)


def test_the_figure_is_a_palette_png_that_keeps_its_colours(tmp_path):
    """The workspace PNG has a palette; every pixel that Agg draws in one of the scale's or
    the marks' colours keeps it exactly, and the rest stay close; the tutorial's figure of
    eight modes is under 300 kB."""
    import io

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    from spherikin.plot import workspace_view as wv
    from spherikin.plot._mpl import DPI

    spec = workspace_spec(WRIST, tilt=(0, 60, 6), azimuth=(-180, 180, 12), torsion=10)
    ds = run_workspace(WRIST, spec, tmp_path / "w.nc")
    assert main(["plot", str(tmp_path / "w.nc"), "--out", str(tmp_path / "w.png")]) == 0
    png = Image.open(tmp_path / "w.png")
    assert png.mode == "P"
    fig = wv.workspace_figure(ds)
    FigureCanvasAgg(fig)  # the plain RGBA rendering, independently
    raw = io.BytesIO()
    fig.savefig(raw, format="png", dpi=DPI, facecolor="white")
    plain = np.asarray(Image.open(raw).convert("RGB"), dtype=int)
    got = np.asarray(png.convert("RGB"), dtype=int)
    assert plain.shape == got.shape
    fixed = np.array(wv._fixed_colors())
    exact = np.zeros(plain.shape[:2], dtype=bool)
    for c in fixed:
        exact |= np.all(plain == c, axis=-1)
    assert exact.mean() > 0.5  # most of the picture is drawn in those colours
    np.testing.assert_array_equal(got[exact], plain[exact])
    assert np.abs(got - plain).max(axis=-1).mean() < 2.0
    tutorial = Path(__file__).resolve().parents[1] / "docs" / "figures" / "tutorial" / "my-wrist-ws.png"
    assert tutorial.stat().st_size < 300_000 and Image.open(tutorial).mode == "P"


def test_a_self_motion_output_does_not_stop_a_numeric_grid():
    """At the Agile Eye's self-motion output (tilt arccos(-1/5), azimuth 0: leg 3's tip axis on
    its base axis) the numeric leg keeps a circle of poses; the grid keeps one of them, of
    type III by the rank truth (the closed form divides by the vanishing sine of the arc
    between the axes there and calls it out of reach; the self-motion points of the curves
    report it, type III), and the other outputs agree with the closed form."""
    t = math.degrees(math.acos(-1 / 5))
    kw = {"tilt": (t - 1, t + 1, 1), "azimuth": (-4, 4, 2)}
    numeric = run_workspace(EYE, workspace_spec(EYE, method="numeric", **kw), curves=False)
    closed = run_workspace(EYE, workspace_spec(EYE, **kw), curves=False)
    assert numeric.sizes["mode"] == 8
    types_n, types_c = numeric["type"].values, closed["type"].values
    assert set(types_n[1, 2][types_n[1, 2] >= 0]) == {3}
    rotation = Rotation.from_euler("ZYZ", [0.0, math.radians(float(numeric["tilt"].values[1])), 0.0]).as_matrix()
    q = output_frame(EYE).basis
    a, c = EYE.axes[EYE.joint_index["A3"]], q @ rotation @ q.T @ EYE.axes[EYE.joint_index["C3"]]
    assert np.linalg.norm(c + a) < 1e-9 or np.linalg.norm(c - a) < 1e-9  # the self-motion, independently
    off = np.ones(types_c.shape[:2], dtype=bool)
    off[1, 2] = False
    assert (types_n[off] == 0).all() and (types_c[off] == 0).all()
