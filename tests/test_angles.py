"""Joint angles, ψ, transmission angles and coupler points against independent computations."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import spherikin
from spherikin import families
from spherikin.cli import main
from spherikin.kinematics.angles import (
    absolute_inputs,
    link_rotations,
    point_paths,
    pose_angles,
    wrap,
)
from spherikin.spec import load_mechanism, mechanism_from_dict


def _closed_form_psi(a: np.ndarray, d: np.ndarray, arcs: tuple[float, float, float, float],
                     theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Both roots of the spherical four-bar input-output equation (Chiang's form).

    With a1 = arc A-D, a2 = A-B, a3 = B-C, a4 = C-D (between the axes as written), θ at A
    from arc A-D to arc A-B right-handed about A, ψ at D from arc D-A to arc D-C right-handed
    about D, the loop closes where

        cos a4 (cos a1 cos a2 + sin a1 sin a2 cos θ)
        + sin a4 cos ψ (sin a1 cos a2 - cos a1 sin a2 cos θ) - sin a4 sin ψ sin a2 sin θ = cos a3

    (from b and c written in the frame x' = the direction of A from D, y' = d x x', d).
    """
    a1, a2, a3, a4 = arcs
    big_a = np.sin(a4) * (np.sin(a1) * np.cos(a2) - np.cos(a1) * np.sin(a2) * np.cos(theta))
    big_b = -np.sin(a4) * np.sin(a2) * np.sin(theta)
    k = np.cos(a3) - np.cos(a4) * (np.cos(a1) * np.cos(a2) + np.sin(a1) * np.sin(a2) * np.cos(theta))
    r = np.hypot(big_a, big_b)
    base = np.arctan2(big_b, big_a)
    spread = np.arccos(np.clip(k / r, -1, 1))
    return wrap(base + spread), wrap(base - spread)


def _four_bar_arcs(mech: spherikin.Mechanism) -> tuple[float, float, float, float]:
    ax = {j.name: np.asarray(j.axis) for j in mech.joints}

    def arc(p: str, q: str) -> float:
        return float(np.arccos(np.clip(ax[p] @ ax[q], -1, 1)))

    return arc("A", "D"), arc("A", "B"), arc("B", "C"), arc("C", "D")


FOUR_BARS = [
    (60, 20, 55, 45, 30, 1), (70, 25, 80, 60, 110, 1), (50, 30, 40, 70, -60, -1), (95, 40, 70, 80, 200, 1),
    (120, 35, 100, 75, 10, -1),
]


@pytest.mark.parametrize("dims", FOUR_BARS)
def test_psi_equals_the_closed_form_input_output_equation(dims: tuple[float, ...]) -> None:
    *arcs_deg, theta0, branch = dims
    rad = [math.radians(x) for x in (*arcs_deg, theta0)]
    mech = mechanism_from_dict(families.four_bar(*rad, branch=int(branch)))
    ds = spherikin.sweep(mech, {"A": (-180, 180, 1)}, degrees=True)
    ok = ds["assembled"].values
    assert ok.sum() > 20
    theta = np.radians(ds["angle_A"].values[ok])
    psi = np.radians(ds["output_angle"].values[ok])
    a = np.asarray(mech.joints[mech.joint_index["A"]].axis)
    d = np.asarray(mech.joints[mech.joint_index["D"]].axis)
    r1, r2 = _closed_form_psi(a, d, _four_bar_arcs(mech), theta)
    err = np.minimum(np.abs(wrap(psi - r1)), np.abs(wrap(psi - r2)))
    assert np.max(err) < 1e-10
    # the absolute input angle is the family's input angle plus the sweep's offset
    offsets = ds["A"].values[ok]
    assert np.max(np.abs(wrap(theta - np.radians(theta0 + offsets)))) < 1e-10


def test_psi_of_analyze_json_matches_the_closed_form() -> None:
    mech = load_mechanism("four-bar")
    r = spherikin.analyze(mech, {"A": math.radians(47.0)})
    data = r.as_dict()
    theta = math.radians(data["angles"]["A"]["absolute"])
    a, d = (np.asarray(mech.joints[mech.joint_index[n]].axis) for n in "AD")
    r1, r2 = _closed_form_psi(a, d, _four_bar_arcs(mech), np.array(theta))
    psi = math.radians(data["output_angle"])
    assert min(abs(wrap(psi - r1)), abs(wrap(psi - r2))) < 1e-10
    assert data["angles"]["A"]["offset"] == pytest.approx(47.0, abs=1e-9)


def _spherical_angle(at: np.ndarray, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The angle at vertex `at` of the spherical triangle (at, p, q), by the law of cosines."""
    c = np.arccos(np.clip(np.einsum("...i,...i", p, q), -1, 1))
    a = np.arccos(np.clip(np.einsum("...i,...i", at, p), -1, 1))
    b = np.arccos(np.clip(np.einsum("...i,...i", at, q), -1, 1))
    return np.arccos(np.clip((np.cos(c) - np.cos(a) * np.cos(b)) / (np.sin(a) * np.sin(b)), -1, 1))


@pytest.mark.parametrize("name", ["four-bar", "watt", "stephenson", "5r", "slider-crank"])
def test_transmission_angle_is_the_spherical_triangle_angle(name: str) -> None:
    mech = load_mechanism(name)
    ranges = {n: (-90, 90, 3) for n in mech.inputs[:1]}
    ds = spherikin.sweep(mech, ranges, degrees=True)
    traced = spherikin.trace(mech, {mech.inputs[0]: np.radians(ds[mech.inputs[0]].values)})
    axes = traced.path.axes
    ok = traced.path.reached
    names = [v[len("transmission_"):] for v in ds.data_vars if str(v).startswith("transmission_")]
    assert names, "a transmission angle is defined at some joint"
    for joint in names:
        j = mech.joint_index[joint]
        others = [next(i for i, jj in enumerate(mech.joints) if link in jj.links and i != j)
                  for link in mech.joints[j].links]
        expected = np.degrees(_spherical_angle(axes[ok, j], axes[ok, others[0]], axes[ok, others[1]]))
        got = ds[f"transmission_{joint}"].values[ok]
        assert np.max(np.abs(got - expected)) < 1e-7  # arccos near 0/180 loses digits; the sweep is far from it


def test_four_bar_transmission_at_c_is_a_dead_centre_at_type_ii() -> None:
    # a crank-rocker driven from the rocker meets type II where crank and coupler align;
    # here: the four-bar's located type II poses of a sweep driven at A have mu_C = 0 or 180.
    mech = mechanism_from_dict(families.four_bar(*(math.radians(x) for x in (60, 40, 50, 45, 30))))
    ds = spherikin.sweep(mech, {"A": (-180, 180, 0.5)}, degrees=True)
    kinds = ds["singular_type"].values
    values = ds["singular_A"].values
    assert "II" in set(kinds)
    for kind, value in zip(kinds, values):
        if kind == "II":
            r = spherikin.analyze(mech, {"A": math.radians(float(value))})
            mu = r.as_dict()["transmission"]["C"]
            assert min(mu, 180 - mu) < 1e-4


def test_offsets_follow_the_inputs_and_absolute_inputs_invert() -> None:
    mech = load_mechanism("5r")
    values = {"A1": math.radians(20.0), "A2": math.radians(-15.0)}
    r = spherikin.analyze(mech, values)
    a = r.angles
    assert a is not None
    for name, v in values.items():
        assert a.offset[mech.joint_index[name]] == pytest.approx(v, abs=1e-9)
    absolute = {n: float(a.absolute[mech.joint_index[n]]) for n in values}
    back = absolute_inputs(mech, absolute)
    for name, v in values.items():
        assert back[name] == pytest.approx(v, abs=1e-9)


def test_absolute_angle_is_measured_from_the_axes_independently() -> None:
    mech = load_mechanism("watt")
    r = spherikin.analyze(mech, {"A": math.radians(33.0)})
    ax = r.mechanism.axes
    a = pose_angles(mech, ax)
    for j, joint in enumerate(mech.joints):
        u = ax[j]
        refs = []
        for link in joint.links:
            other = next(i for i, jj in enumerate(mech.joints) if link in jj.links and i != j
                     and np.linalg.norm(np.cross(ax[i], u)) > 1e-9)
            p = ax[other] - (ax[other] @ u) * u
            refs.append(p / np.linalg.norm(p))
        # the angle from refs[0] to refs[1] about u, by rotating refs[0] about u (Rodrigues)
        grid = np.radians(np.arange(-180, 180, 0.001))
        rot = (np.outer(np.cos(grid), refs[0]) + np.outer(np.sin(grid), np.cross(u, refs[0])))
        best = grid[np.argmax(rot @ refs[1])]
        assert abs(wrap(a.absolute[j] - best)) < math.radians(0.002)


def test_cli_input_absolute_and_at_syntax_agree() -> None:
    import contextlib
    import io

    outs = []
    for argv in (["analyze", "four-bar", "--input", "A@75", "--json"],
                 ["analyze", "four-bar", "--input-absolute", "A=75", "--json"],
                 ["analyze", "four-bar", "--input", "A=45", "--json"]):
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            assert main(argv) == 0
        outs.append(json.loads(buf.getvalue()))
    for d in outs:
        assert d["angles"]["A"]["absolute"] == pytest.approx(75.0, abs=1e-9)  # the file has A at 30
    assert outs[0]["pose"] == outs[1]["pose"]
    np.testing.assert_allclose(np.array(list(outs[0]["pose"].values())), np.array(list(outs[2]["pose"].values())),
                               atol=1e-12)


def test_coupler_point_keeps_its_arcs_to_the_coupler_joints() -> None:
    mech = load_mechanism("four-bar")
    p0 = np.array([0.9, 0.3, 0.2])
    p0 /= np.linalg.norm(p0)
    traced = spherikin.trace(mech, {"A": np.radians(np.arange(0, 360, 5.0))}, points=[("coupler", p0)])
    axes = traced.path.axes
    path = traced.points[0]
    b, c = mech.joint_index["B"], mech.joint_index["C"]
    ok = traced.path.reached
    assert ok.all()
    np.testing.assert_allclose(np.einsum("ni,ni->n", path[ok], axes[ok, b]), p0 @ mech.axes[b],
                               atol=1e-12)
    np.testing.assert_allclose(np.einsum("ni,ni->n", path[ok], axes[ok, c]), p0 @ mech.axes[c], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(path, axis=1), 1.0, atol=1e-12)
    # the curve moves (the point is not on an axis) and starts at the point
    np.testing.assert_allclose(path[0], p0, atol=1e-12)
    assert np.ptp(path[:, 1]) > 0.05


def test_link_rotations_are_rotations_that_carry_the_link() -> None:
    mech = load_mechanism("stephenson")
    r = spherikin.analyze(mech, {"A": math.radians(80.0)})
    for link in mech.links:
        rot = link_rotations(mech, r.mechanism.axes, link)
        np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(rot) == pytest.approx(1.0, abs=1e-12)
        for j, joint in enumerate(mech.joints):
            if link in joint.links:
                np.testing.assert_allclose(rot @ mech.axes[j], r.mechanism.axes[j], atol=1e-12)


def test_bad_points_are_refused() -> None:
    mech = load_mechanism("four-bar")
    with pytest.raises(spherikin.InputError, match="coupling"):
        point_paths(mech, mech.axes, "coupling", np.array([1.0, 0, 0]))
    with pytest.raises(spherikin.InputError, match="non-zero"):
        point_paths(mech, mech.axes, "coupler", np.zeros(3))


def test_cli_sweep_follows_points_and_plots_the_coupler_curves(tmp_path, capsys) -> None:
    out = tmp_path / "s.nc"
    assert main(["sweep", "four-bar", "--input", "A@0:360:2", "--trace-point", "coupler:1,0.2,0.3",
                 "--out", str(out), "--no-progress"]) == 0
    ds = spherikin.open_dataset(out)
    mech = load_mechanism("four-bar")
    p0 = np.array([1, 0.2, 0.3]) / np.linalg.norm([1, 0.2, 0.3])
    np.testing.assert_allclose(ds["point_1"].attrs["at_file"], p0, atol=1e-15)
    # the absolute range starts at the absolute angle 0: the offsets are shifted by the file's 30 degrees
    assert ds["A"].values[0] == pytest.approx(-ds["angle_A"].attrs["at_file"], abs=1e-9)
    np.testing.assert_allclose(ds["angle_A"].values, np.degrees(wrap(np.radians(ds["A"].values + 30.0))), atol=1e-7)
    traced = spherikin.trace(mech, {"A": np.radians(ds["A"].values)}, points=[("coupler", p0)])
    np.testing.assert_allclose(ds["point_1"].values, traced.points[0], atol=1e-9)
    png = tmp_path / "c.png"
    assert main(["plot", str(out), "--view", "coupler", "--out", str(png)]) == 0
    assert png.stat().st_size > 10_000
    capsys.readouterr()
    assert main(["plot", str(out), "--view", "plane", "--out", str(png)]) == 2
    assert "--view coupler" in capsys.readouterr().err


@pytest.mark.parametrize("item,words", [("coupling:1,0,0", "no link 'coupling'"), ("coupler:1,0", "LINK:X,Y,Z"),
                                        ("coupler:0,0,0", "non-zero"), ("coupler:a,b,c", "numbers")])
def test_cli_bad_trace_points_exit_2(item: str, words: str, tmp_path, capsys) -> None:
    for argv in (["trace", "four-bar", "--input", "A=0:90:30"],
                 ["sweep", "four-bar", "--input", "A=0:90:30", "--out", str(tmp_path / "x.nc"), "--no-progress"]):
        assert main([*argv, "--trace-point", item]) == 2
        err = capsys.readouterr().err
        assert words in err and "Traceback" not in err
    assert not (tmp_path / "x.nc").exists()


def test_cli_trace_json_has_angles_and_points(capsys) -> None:
    assert main(["trace", "four-bar", "--input", "A@40:100:30", "--trace-point", "rocker:1,0.5,0", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    absolute = [s["angles"]["A"]["absolute"] for s in data["steps"]]
    np.testing.assert_allclose(absolute, [40, 70, 100], atol=1e-7)
    mech = load_mechanism("four-bar")
    d = np.asarray(mech.joints[mech.joint_index["D"]].axis)
    p0 = np.array([1, 0.5, 0]) / np.linalg.norm([1, 0.5, 0])
    for s in data["steps"]:
        # a point of the rocker turns about D: its arc to D stays
        assert np.asarray(s["points"][0]) @ d == pytest.approx(p0 @ d, abs=1e-12)
        assert s["output_angle"] is not None and set(s["transmission"]) == {"B", "C"}


def test_sweep_and_map_figures_show_the_absolute_angle_beside_the_offset(tmp_path) -> None:
    pytest.importorskip("matplotlib")
    from spherikin.plot.maps import map_figure, sweep_figure

    mech = load_mechanism("four-bar")
    ds = spherikin.sweep(mech, {"A": (-90, 90, 5)}, degrees=True)
    fig = sweep_figure(ds)
    fig.canvas.draw()
    a0 = ds["angle_A"].attrs["at_file"]
    found = []
    for ax in fig.axes:
        for child in ax.child_axes:
            if "absolute" in child.get_xlabel():
                lo, hi = child.get_xlim()
                plo, phi = ax.get_xlim()
                found.append((lo - plo, hi - phi))
    assert found and all(abs(d0 - a0) < 1e-9 and abs(d1 - a0) < 1e-9 for d0, d1 in found)
    m5 = load_mechanism("5r")
    ds2 = spherikin.map(m5, {"A1": (-20, 20, 5), "A2": (-20, 20, 5)}, degrees=True)
    fig2 = map_figure(ds2)
    fig2.canvas.draw()
    labels = [c.get_xlabel() + c.get_ylabel() for ax in fig2.axes for c in ax.child_axes]
    assert any("A1: absolute" in t for t in labels) and any("A2: absolute" in t for t in labels)
