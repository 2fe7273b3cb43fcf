"""Figures: every built-in in both views, valid non-blank images, geometry of what is drawn.

Warnings are errors here: a figure must be produced without any.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

pytest.importorskip("matplotlib")
pytest.importorskip("plotly")
xr = pytest.importorskip("xarray")

import matplotlib.image as mpimg

from spherikin import geometry
from spherikin.analysis import analyze_pose
from spherikin.cli import main
from spherikin.errors import InputError
from spherikin.plot import dataset_figure, plane_figure, sphere_figure, write_figure
from spherikin.plot._mpl import DPI, FIGSIZE, save
from spherikin.plot.scene import arc_points, build_scene, circle_points, kennedy_circles
from spherikin.spec import builtin_names, load_mechanism, mechanism_from_dict

EXPECTED_SHAPE = (round(FIGSIZE[1] * DPI), round(FIGSIZE[0] * DPI))


@pytest.fixture(autouse=True)
def _warnings_are_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def check_png(path, shape=EXPECTED_SHAPE, min_ink=0.03):
    """A valid PNG of the expected size, not blank: variance > 0, enough non-white pixels."""
    img = mpimg.imread(path)
    assert img.shape[:2] == shape, f"{path}: {img.shape}"
    rgb = img[..., :3]
    assert float(rgb.var()) > 0.0
    ink = np.mean(np.any(rgb < 0.97, axis=-1))
    assert ink > min_ink, f"{path}: only {ink:.1%} non-background pixels"
    return img


@pytest.mark.parametrize("name", builtin_names())
@pytest.mark.parametrize("view", ["sphere", "plane"])
def test_every_builtin_in_both_views(tmp_path, name, view):
    out = tmp_path / f"{name}-{view}.png"
    assert main(["plot", name, "--view", view, "--kennedy", "--out", str(out)]) == 0
    check_png(out)
    plain = tmp_path / f"{name}-{view}-plain.png"
    write_figure(load_mechanism(name), plain, view=view)
    check_png(plain)


@pytest.mark.parametrize("suffix, magic", [(".svg", b"<?xml"), (".pdf", b"%PDF")])
def test_vector_formats_by_suffix(tmp_path, suffix, magic):
    out = tmp_path / f"f{suffix}"
    assert main(["plot", "four-bar", "--out", str(out)]) == 0
    assert out.read_bytes().startswith(magic)
    assert out.stat().st_size > 5000


def err_text(capsys) -> str:
    """Stderr with the console's line wrapping undone."""
    return " ".join(capsys.readouterr().err.split())


def test_bad_arguments_exit_2(tmp_path, capsys):
    assert main(["plot", "four-bar", "--out", str(tmp_path / "x.bmp")]) == 2
    assert ".png, .svg or .pdf" in err_text(capsys)
    assert main(["plot", "four-bar", "--view", "side", "--out", str(tmp_path / "x.png")]) == 2
    assert "--view" in err_text(capsys)
    assert main(["plot", "four-bar", "--out", str(tmp_path / "no" / "x.png")]) == 2
    assert "does not exist" in err_text(capsys)
    assert main(["plot", "four-bar", "--input", "Z=3", "--out", str(tmp_path / "x.png")]) == 2


# ---------------------------------------------------------------------- scene geometry
def test_arc_points_lie_on_the_great_circle():
    rng = np.random.default_rng(3)
    for _ in range(50):
        p, q = geometry.normalize(rng.normal(size=(2, 3)))
        pts = arc_points(p, q, 33)
        np.testing.assert_allclose(np.linalg.norm(pts, axis=1), 1.0, atol=1e-12)
        np.testing.assert_allclose(pts[0], p, atol=1e-12)
        np.testing.assert_allclose(pts[-1], q, atol=1e-12)
        normal = np.cross(p, q) / np.linalg.norm(np.cross(p, q))
        assert np.max(np.abs(pts @ normal)) < 1e-12
        # a minor arc: consecutive steps are equal and add up to the arc length
        steps = np.arccos(np.clip(np.sum(pts[1:] * pts[:-1], axis=1), -1, 1))
        assert abs(steps.sum() - math.acos(float(np.clip(p @ q, -1, 1)))) < 1e-9


def test_circle_points_radius():
    rng = np.random.default_rng(4)
    for _ in range(20):
        axis = geometry.normalize(rng.normal(size=3))
        radius = rng.uniform(0.1, 3.0)
        pts = circle_points(axis, radius, 50)
        np.testing.assert_allclose(np.arccos(np.clip(pts @ axis, -1, 1)), radius, atol=1e-12)


@pytest.mark.parametrize("name", builtin_names())
def test_scene_matches_the_mechanism(name):
    mech = load_mechanism(name)
    analysis = analyze_pose(mech)
    scene = build_scene(mech, analysis=analysis)
    # revolute joints are drawn at their axes; every link through its joints' points
    for joint, mark in zip(mech.joints, scene.joints):
        if joint.type == "revolute":
            np.testing.assert_allclose(mark.point, joint.axis, atol=1e-15)
        elif joint.at is not None:
            np.testing.assert_allclose(mark.point, np.array(joint.at) / np.linalg.norm(joint.at), atol=1e-12)
    for link in scene.links:
        assert link.name == mech.links[link.number]
    # pole labels carry the link numbers of the file, the later link first
    for pole, data in zip(scene.poles, analysis.as_dict()["poles"]):
        a, b = (mech.link_index[n] for n in data["links"])
        assert pole.label in (f"P{a}{b}", f"P{a},{b}") and a > b
    # every determined triple of poles lies on one of the Kennedy circles drawn
    for circle in scene.kennedy:
        for tri in circle.triples:
            for pair in ((tri[0], tri[1]), (tri[0], tri[2]), (tri[1], tri[2])):
                pole = next(p for p in scene.poles if set(p.numbers) == set(pair))
                assert abs(float(pole.point @ circle.normal)) < 1e-7


def test_slider_block_point_follows_its_link():
    """Turn the whole mechanism rigidly: the drawn block point turns with it."""
    mech = load_mechanism("four-bar")
    sliders = [n for n in builtin_names() if any(j.type == "slider" for j in load_mechanism(n).joints)]
    if not sliders:
        from spherikin.families import slider_crank

        mech = mechanism_from_dict(slider_crank(*(math.radians(v) for v in (60, 30, 75, 40))))
    else:
        mech = load_mechanism(sliders[0])
    rng = np.random.default_rng(9)
    rot = geometry.rotation_matrix(geometry.normalize(rng.normal(size=3)), 0.7)
    axes = mech.axes @ rot.T
    scene = build_scene(mech, axes)
    for joint, mark in zip(mech.joints, scene.joints):
        if joint.type == "slider":
            base = build_scene(mech).joints[mech.joint_index[joint.name]].point
            np.testing.assert_allclose(mark.point, rot @ base, atol=1e-9)
            guide = next(g for g in scene.guides if g.joint == joint.name)
            np.testing.assert_allclose(guide.axis, rot @ np.array(joint.axis), atol=1e-12)


def test_kennedy_circles_deduplicate():
    mech = load_mechanism("four-bar")
    scene = build_scene(mech)
    normals = np.array([k.normal for k in scene.kennedy])
    # four links: four triples, each its own circle at a generic pose
    assert len(scene.kennedy) == 4
    for i in range(len(normals)):
        for j in range(i + 1, len(normals)):
            assert np.linalg.norm(np.cross(normals[i], normals[j])) > 1e-6
    # poles all on one great circle (the equator): every triple gives that one circle
    from itertools import combinations

    from spherikin.plot.scene import PoleMark

    rng = np.random.default_rng(2)
    marks = []
    for a, b in combinations(range(4), 2):
        t = rng.uniform(0, np.pi)
        marks.append(PoleMark(f"P{b}{a}", (str(b), str(a)), (b, a), np.array([np.cos(t), np.sin(t), 0.0]), False, True))
    merged = kennedy_circles(marks)
    assert len(merged) == 1 and len(merged[0].triples) == 4
    assert abs(abs(merged[0].normal[2]) - 1.0) < 1e-12


def test_plane_view_draws_the_projected_poles():
    """The pole markers of the plane view are the central projections of the poles."""
    mech = load_mechanism("four-bar")
    fig = plane_figure(mech)
    ax = fig.axes[0]
    drawn = [tuple(np.round(np.asarray(line.get_xydata())[0], 9)) for line in ax.lines
             if line.get_marker() == "o" and len(line.get_xydata()) == 1]
    for pole in analyze_pose(mech).poles.poles:
        yz, inf = geometry.to_reference_plane(pole.point)
        if not inf and np.linalg.norm(yz) < 3:
            assert tuple(np.round(yz, 9)) in drawn


def test_sphere_view_looks_along_the_mean_axis():
    mech = load_mechanism("four-bar")
    fig = sphere_figure(mech)
    ax = next(a for a in fig.axes if a.name == "3d")
    view = mech.axes.mean(axis=0)
    view /= np.linalg.norm(view)
    assert abs(ax.elev - math.degrees(math.asin(view[2]))) < 1e-9
    assert abs(ax.azim - math.degrees(math.atan2(view[1], view[0]))) < 1e-9


# ---------------------------------------------------------------------- map and sweep figures
def synthetic_map(n1: int = 61, n2: int = 41) -> xr.Dataset:
    """A 2-D dataset in the layout of `spherikin map`, with known curves and a hole."""
    a1 = np.linspace(-90, 90, n1)
    a2 = np.linspace(-60, 60, n2)
    g1, g2 = np.meshgrid(a1, a2, indexing="ij")
    m8 = np.abs(np.sin(np.radians(g1 - 0.5 * g2)))  # zero on the line a1 = a2 / 2
    m9 = np.abs(np.cos(np.radians(g1 + g2)))
    assembled = g1**2 + g2**2 < 95**2
    kind = np.zeros(g1.shape, dtype=np.int8)
    kind[m8 < 0.02] = 1
    kind[m9 < 0.02] = 2
    kind[~assembled] = -1
    t = np.linspace(-60, 60, 50)
    t2 = np.linspace(0, 60, 50)
    ds = xr.Dataset(
        {
            "ratio": (("A1", "A2"), np.where(assembled, m8 / (m9 + 0.1), np.nan)),
            "type": (("A1", "A2"), kind),
            "assembled": (("A1", "A2"), assembled),
            "branch": (("A1", "A2"), np.ones(g1.shape, dtype=int)),
            "measure_1a": (("A1", "A2"), m8),
            "measure_2": (("A1", "A2"), m9),
            "singular_A1": ("singular", np.array([0.0, 30.0])),
            "singular_A2": ("singular", np.array([0.0, 60.0])),
            "singular_type": ("singular", np.array(["I", "II"])),
            "singular_conditions": ("singular", np.array(["1a", "2"])),
            "curve_id": ("curve_point", np.repeat([0, 1], 50)),
            "curve_A1": ("curve_point", np.concatenate([t / 2, 90 - t2])),
            "curve_A2": ("curve_point", np.concatenate([t, t2])),
            "curve_type": ("curve_point", np.array(["I"] * 50 + ["II"] * 50)),
        },
        coords={"A1": a1, "A2": a2},
        attrs={"mechanism": "synthetic 5R"},
    )
    return ds


def synthetic_sweep() -> xr.Dataset:
    a = np.linspace(-180, 180, 361)
    s = np.sin(np.radians(a))
    assembled = np.abs(a) < 150
    return xr.Dataset(
        {
            "ratio": ("A", np.where(assembled, s / (np.cos(np.radians(a)) + 1.2), np.nan)),
            "type": ("A", np.where(assembled, 0, -1).astype(np.int8)),
            "assembled": ("A", assembled),
            "branch": ("A", np.ones(a.shape, dtype=int)),
            "measure_8a": ("A", np.abs(s)),
            "measure_8b": ("A", np.abs(np.cos(np.radians(a)))),
            "measure_rank_II": ("A", np.abs(np.cos(np.radians(a))) * 0.5),
            "singular_A": ("singular", np.array([0.0, 90.0, -90.0])),
            "singular_type": ("singular", np.array(["I", "II", "II"])),
            "singular_conditions": ("singular", np.array(["8a", "9b", "9b"])),
        },
        coords={"A": a},
    )


def test_map_figure(tmp_path):
    ds = synthetic_map()
    out = tmp_path / "map.png"
    save(dataset_figure(ds), out)
    img = check_png(out, min_ink=0.2)
    # the unassembled corners are grey: some pixels have exactly the mask colour
    grey = np.array([0xBD, 0xBD, 0xBD]) / 255
    assert np.any(np.all(np.abs(img[..., :3] - grey) < 0.01, axis=-1))
    out2 = tmp_path / "map-8b.png"
    save(dataset_figure(ds, measure="measure_2"), out2)
    check_png(out2, min_ink=0.2)
    with pytest.raises(InputError, match="measure"):
        dataset_figure(ds, measure="9z")


def test_map_figure_from_netcdf(tmp_path):
    ds = synthetic_map(21, 17)
    path = tmp_path / "map.nc"
    ds.to_netcdf(path)
    back = xr.load_dataset(path)
    out = tmp_path / "map.png"
    save(dataset_figure(back), out)
    check_png(out, min_ink=0.2)


def test_sweep_figure(tmp_path):
    out = tmp_path / "sweep.png"
    fig = dataset_figure(synthetic_sweep())
    save(fig, out)
    check_png(out)
    axes = fig.axes
    assert axes[1].get_yscale() == "log"
    # the located singular poses are marked as vertical lines at their inputs
    xs = {round(float(line.get_xdata()[0]), 9) for line in axes[0].lines if len(line.get_xdata()) == 2
          and line.get_xdata()[0] == line.get_xdata()[1]}
    assert {0.0, 90.0, -90.0} <= xs


def test_dataset_with_wrong_dims():
    ds = xr.Dataset({"type": (("a", "b", "c"), np.zeros((2, 2, 2), dtype=np.int8))})
    with pytest.raises(InputError, match="one or two"):
        dataset_figure(ds)
    with pytest.raises(InputError, match="not written by"):
        dataset_figure(xr.Dataset({"x": ("a", np.zeros(3))}))


# ---------------------------------------------------------------------- report (without a browser)
@pytest.mark.parametrize("name", builtin_names())
def test_report_is_self_contained(tmp_path, name):
    out = tmp_path / f"{name}.html"
    assert main(["report", name, "--frames", "9", "--out", str(out)]) == 0
    text = out.read_text()
    import re

    assert not re.findall(r"<script[^>]*\bsrc=", text)  # nothing loaded from elsewhere
    assert not re.findall(r"<link[^>]*\bhref=", text)
    assert len(text) > 3_000_000  # the plotly.js bundle is inlined
    assert "Plotly.newPlot" in text or "Plotly.react" in text
    assert 'id="sphere-view"' in text
    assert "Instant poles of this pose" in text


def test_report_with_a_dataset(tmp_path):
    path = tmp_path / "sweep.nc"
    synthetic_sweep().to_netcdf(path)
    out = tmp_path / "r.html"
    assert main(["report", "four-bar", "--frames", "5", "--data", str(path), "--out", str(out)]) == 0
    text = out.read_text()
    assert "data:image/png;base64," in text
    assert "A = 90.000000°" in text  # the located singular poses of the dataset are listed
    assert main(["report", "four-bar", "--data", str(tmp_path / "none.nc"), "--out", str(out)]) == 2


def test_report_bad_arguments(tmp_path):
    out = tmp_path / "r.html"
    assert main(["report", "four-bar", "--frames", "1", "--out", str(out)]) == 2
    assert main(["report", "four-bar", "--range", "10", "--out", str(out)]) == 2
    assert main(["report", "four-bar", "--range", "5:5", "--out", str(out)]) == 2


# ---------------------------------------------------------------------- datasets of the sweep and map commands
def test_plot_of_real_sweep_and_map_datasets(tmp_path, capsys):
    pytest.importorskip("spherikin.sweeps")
    sweep_nc, map_nc = tmp_path / "s.nc", tmp_path / "m.nc"
    assert main(["sweep", "four-bar", "--input", "A=-180:180:2", "--out", str(sweep_nc), "--no-progress"]) == 0
    assert main(["map", "5r", "--input", "A1=-180:180:10", "--input", "A2=-180:180:10", "--out", str(map_nc),
                 "--no-progress"]) == 0
    capsys.readouterr()
    for nc, name in ((sweep_nc, "s.png"), (map_nc, "m.png")):
        out = tmp_path / name
        assert main(["plot", str(nc), "--out", str(out)]) == 0
        check_png(out)
    # the located singular poses of the sweep are the vertical marks of the figure
    ds = xr.load_dataset(sweep_nc)
    fig = dataset_figure(ds)
    marks = sorted(float(line.get_xdata()[0]) for line in fig.axes[0].lines
                   if len(line.get_xdata()) == 2 and line.get_xdata()[0] == line.get_xdata()[1])
    np.testing.assert_allclose(marks, sorted(ds["singular_A"].values), atol=1e-12)
    assert len(marks) >= 2  # a crank-rocker's two rocker dead centres (type I)
    assert main(["plot", str(sweep_nc), "--input", "A=3", "--out", str(tmp_path / "x.png")]) == 2
    assert main(["plot", "four-bar", "--measure", "8a", "--out", str(tmp_path / "x.png")]) == 2
    assert main(["plot", str(tmp_path / "missing.nc"), "--out", str(tmp_path / "x.png")]) == 2


def test_plotting_libraries_are_imported_only_by_the_figures():
    import subprocess
    import sys

    code = ("import sys, spherikin, spherikin.cli, spherikin.families; "
            "bad = [m for m in ('matplotlib', 'plotly') if m in sys.modules]; "
            "assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_submechanism_figure_shows_its_poles(tmp_path):
    """`plot --submechanism A1` of the 5R draws the four-bar of Fig. 11(a): its poles are those of
    the velocity analysis with A2 locked (P40 on joint D, H = P41 a determined secondary pole)."""
    from spherikin.kinematics.poles import instant_poles
    from spherikin.plot import _scene

    mech = load_mechanism("5r")
    out = tmp_path / "sub.png"
    assert main(["plot", "5r", "--view", "plane", "--submechanism", "A1", "--out", str(out)]) == 0
    check_png(out)
    scene = _scene(mech, submechanism="A1")
    expected = instant_poles(mech, locked=["A2"])
    drawn = {frozenset(p.links): p for p in scene.poles}
    p40 = drawn[frozenset({"output", "ground"})]
    assert p40.determined
    assert np.allclose(p40.point, expected.point("output", "ground"), atol=1e-12)
    assert geometry.axis_angle(p40.point, mech.axes[mech.joint_index["D"]]) < 1e-12
    assert drawn[frozenset({"output", "crank_1"})].determined
    assert "A2 locked" in scene.title
    assert main(["plot", "four-bar", "--submechanism", "A", "--out", str(out)]) == 2
