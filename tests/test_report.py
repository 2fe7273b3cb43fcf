"""The report without a browser: its size and structure, and the poses and statuses it
stores, decoded here and checked against the one-pose analysis (``spherikin analyze``:
each pose solved again by continuation from the file's pose and analysed on its own).
"""

from __future__ import annotations

import base64
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("plotly")
pytest.importorskip("xarray")

from spherikin.analysis import analyze, analyze_pose
from spherikin.cli import main
from spherikin.errors import InputError
from spherikin.plot import report as report_module
from spherikin.plot.frames import (
    FrameSet,
    conditions_hold,
    path_frames,
    report_frames,
    samples,
)
from spherikin.plot.report_data import (
    MISSING,
    QUANT,
    block_points,
    dequantize,
    quantize,
    run_lengths,
    secondary_poles,
    shade,
    stored,
)
from spherikin.plot.report_figures import UNASSEMBLED
from spherikin.plot.scene import build_scene
from spherikin.position import UnreachableInputError, find_assembly_modes
from spherikin.spec import builtin_names, load_mechanism

BUILTINS = builtin_names()
MB2 = 2_000_000


# ---------------------------------------------------------------------- the pages, read back
def _json(text: str, element_id: str) -> dict:
    m = re.search(rf'<script type="application/json" id="{element_id}">(.*?)</script>', text, re.DOTALL)
    assert m, element_id
    return json.loads(m.group(1))


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    """name -> (html file, its text, its pose data), each built-in's page written once by the CLI."""
    root = tmp_path_factory.mktemp("pages")
    cache: dict[str, tuple[Path, str, dict]] = {}

    def get(name: str) -> tuple[Path, str, dict]:
        if name not in cache:
            out = root / f"{name}.html"
            assert main(["report", name, "--out", str(out), "--plotly", "directory", "--no-progress"]) == 0
            text = out.read_text(encoding="utf-8")
            cache[name] = (out, text, _json(text, "spherikin-data"))
        return cache[name]

    return get


def _vec(q: dict, shape: list[int], idx: tuple[int, ...]) -> np.ndarray | None:
    """A stored vector at a pose, decoded independently of the page's script."""
    data = np.frombuffer(base64.b64decode(q["q"]), dtype="<i2").reshape(-1, 3)
    o = 0
    for d, n in enumerate(shape):
        if q["vary"][d]:
            o = o * n + idx[d]
    v = data[o]
    return None if v[0] == MISSING else v / QUANT


def _codes(s: dict) -> np.ndarray:
    rle = np.asarray(s["code"], dtype=np.int64).reshape(-1, 2)
    return np.repeat(rle[:, 0], rle[:, 1]).reshape(s["shape"])


TYPES = ("none", "I", "II", "III")


def _status(s: dict, idx: tuple[int, ...]) -> tuple[str, list[str]]:
    code = int(_codes(s)[idx])
    kind = "not assembled" if code & 7 == 0 else TYPES[(code & 7) - 1]
    return kind, [c for k, c in enumerate(s["conditions"]) if code & (1 << (3 + k))]


def _sample(s: dict, rng: np.random.Generator, k: int = 8) -> list[tuple[int, ...]]:
    """The file's pose, the located poses, and `k` assembled poses at random."""
    codes = _codes(s)
    picks = [tuple(s["home"])] + [(m[0],) for m in s["located"]]
    ok = np.argwhere(codes & 7 > 0)
    picks += [tuple(int(i) for i in ok[j]) for j in rng.choice(len(ok), size=min(k, len(ok)), replace=False)]
    return picks


# ---------------------------------------------------------------------- size and structure
@pytest.mark.parametrize("name", BUILTINS)
def test_every_builtin_page_is_under_2_mb_besides_plotly_js(page, name):
    out, text, _ = page(name)
    assert len(text.encode("utf-8")) < MB2, f"{name}: {len(text.encode('utf-8'))} bytes"
    assert '<script type="text/javascript" src="plotly.min.js"></script>' in text
    assert (out.parent / "plotly.min.js").stat().st_size > 1_000_000
    assert "Plotly.newPlot" in text and 'id="sphere-view"' in text and "Instant poles of this pose" in text


@pytest.mark.parametrize("name", BUILTINS)
def test_sliders_step_one_degree_or_finer_and_one_per_input(page, name):
    mech = load_mechanism(name)
    _, text, data = page(name)
    for n in mech.inputs:
        assert re.search(rf'<input type="range" id="in-{re.escape(n)}" min="0" max="\d+" step="1"', text), n
    assert 'id="play"' in text and 'id="speed"' in text
    for s in data["sets"]:
        for values in s["values"]:
            assert max(np.diff(values)) <= 1.0 + 1e-9
            assert 0.0 in values  # the file's pose is a pose of the page
        assert s["step"] == pytest.approx(1.0)
    moving = [tuple(s["moving"]) for s in data["sets"]]
    if len(mech.inputs) == 2:
        assert moving == [tuple(mech.inputs)]  # the input plane: both inputs at once
        assert data["sets"][0]["shape"] == [361, 361]
        assert _json(text, "spherikin-figures")["map"]["data"][0]["type"] == "heatmap"
    else:
        assert moving == [(n,) for n in mech.inputs]  # one path per input, the others held
        assert [s["held"] for s in data["sets"]] == [[m for m in mech.inputs if m != n] for n in mech.inputs]


def test_inline_plotly_is_self_contained_and_the_directory_file_is_shared(tmp_path):
    inline = tmp_path / "inline.html"
    assert main(["report", "four-bar", "--out", str(inline), "--no-progress"]) == 0
    text = inline.read_text(encoding="utf-8")
    assert not re.findall(r"<script[^>]*\bsrc=", text) and len(text) > 3_000_000
    assert not (tmp_path / "plotly.min.js").exists()

    notes: list[str] = []
    mech = load_mechanism("four-bar")
    kw = {"frames": 5, "sweep": False, "plotly": "directory", "notify": notes.append}
    report_module.write_report(mech, tmp_path / "a.html", **kw)
    js = tmp_path / "plotly.min.js"
    first = js.read_bytes()
    stamp = js.stat().st_mtime_ns
    report_module.write_report(mech, tmp_path / "b.html", **kw)
    assert js.stat().st_mtime_ns == stamp and js.read_bytes() == first  # reused, not rewritten
    assert notes[0].startswith("wrote ") and notes[1].startswith("reused ")
    js.write_text("/**\n* plotly.js v1.0.0\n*/\n")
    report_module.write_report(mech, tmp_path / "c.html", **kw)
    assert js.read_bytes() == first and "replacing version 1.0.0" in notes[2]
    with pytest.raises(InputError) as err:
        report_module.write_report(mech, tmp_path / "d.html", frames=5, plotly="cdn")
    assert err.value.argument == "plotly"


def test_report_command_errors_name_the_flag(tmp_path, capsys):
    out = str(tmp_path / "r.html")
    for args, message in ((["--plotly", "cdn"], "--plotly 'cdn': expected one of inline, directory"),
                          (["--step", "0"], "--step 0.0: expected a positive number of degrees"),
                          (["--step", "0.01"], "at most 2000"),
                          (["--frames", "1"], "--frames 1: expected between 2 and 2000")):
        assert main(["report", "four-bar", "--out", out, *args]) == 2
        assert message in capsys.readouterr().err
    assert not Path(out).exists()


# ---------------------------------------------------------------------- what a page stores, decoded
@pytest.mark.parametrize("name", BUILTINS)
def test_stored_status_and_pose_agree_with_analyze(page, name):
    """Type and conditions (and the ratio) of the file's pose, of every located pose and of
    poses at random agree with ``analyze`` at those inputs; so do the stored joint axes."""
    mech = load_mechanism(name)
    _, _, data = page(name)
    rng = np.random.default_rng(7)
    checked = 0
    for s in data["sets"]:
        for idx in _sample(s, rng):
            inputs = {n: math.radians(s["values"][d][idx[d]]) for d, n in enumerate(s["moving"])}
            kind, conds = _status(s, idx)
            try:
                result = analyze(mech, inputs)
            except UnreachableInputError as exc:
                located = {m[0]: m[1] for m in s["located"]}
                if len(idx) == 1 and idx[0] in located:
                    # a located dead centre: the position analysis stops there (type II)
                    assert located[idx[0]] == "II" and exc.dead_centre is not None, (name, inputs)
                    (moved,) = inputs
                    assert exc.dead_centre.values[moved] == pytest.approx(inputs[moved], abs=1e-7)
                elif kind != "not assembled":
                    # on the branch of the map, not reached by a straight path from the
                    # file's pose: the assembly mode that is the stored pose, analysed
                    modes = find_assembly_modes(mech, inputs, method="numeric", mark_branch=False)
                    pose = np.array([_vec(q, s["shape"], idx) for q in s["joints"]])
                    gap = [float(np.max(np.abs(m - pose))) for m in modes.axes]
                    assert min(gap) < 1e-3, (name, inputs, min(gap))
                    one = analyze_pose(mech, modes.axes[int(np.argmin(gap))])
                    assert (kind, conds) == (one.singularity.type, list(one.singularity.conditions))
                    checked += 1
                continue
            located = {m[0]: m[1] for m in s["located"]}
            if len(idx) == 1 and located.get(idx[0]) == "II" and (kind, result.singularity.type) == ("II", "none"):
                # a dead centre, type II only at the exact fold: from the rounded input the
                # position analysis lands beside it, where the rank measure is of the root
                # of the distance
                assert result.singularity.measures["rank_II"] < 1e-4, (name, inputs)
                continue
            assert kind == result.singularity.type, (name, inputs)
            assert conds == list(result.singularity.conditions), (name, inputs)
            for k, q in enumerate(s["joints"]):
                v = _vec(q, s["shape"], idx)
                assert v is not None and np.allclose(v, result.mechanism.axes[k], atol=1e-4), (name, inputs, k)
            if s["ratio"] is not None:
                r = s["ratio"][int(np.ravel_multi_index(idx, s["shape"]))]
                assert (r is None) == (result.ratio is None)
                if r is not None:
                    assert r == pytest.approx(result.ratio, rel=1e-5, abs=1e-9)
            checked += 1
    assert checked >= 8


def test_the_file_pose_and_a_located_type_i_pose_of_the_four_bar(page):
    _, _, data = page("four-bar")
    (s,) = data["sets"]
    assert _status(s, tuple(s["home"])) == ("none", [])
    located = {m[1] for m in s["located"]}
    assert located == {"I"}  # the rocker's two dead centres
    for k, kind, conds in s["located"]:
        assert _status(s, (k,)) == ("I", ["8b"]) and conds == "8b"
        assert s["ratio"][k] == pytest.approx(0.0, abs=1e-6)


# ---------------------------------------------------------------------- the pieces, against the analysis
@pytest.fixture(scope="module")
def paths():
    """name -> the report's FrameSets at a 6-degree step (every built-in)."""
    cache: dict[str, list[FrameSet]] = {}

    def get(name: str) -> list[FrameSet]:
        if name not in cache:
            cache[name] = report_frames(load_mechanism(name), step=math.radians(6))
        return cache[name]

    return get


def _poses(fs: FrameSet, rng: np.random.Generator, k: int = 6) -> list[tuple[int, ...]]:
    ok = np.argwhere(fs.assembled)
    picks = [tuple(int(i) for i in ok[j]) for j in rng.choice(len(ok), size=min(k, len(ok)), replace=False)]
    return picks + [(i,) for i, _ in fs.marks()]


@pytest.mark.parametrize("name", BUILTINS)
def test_conditions_and_secondary_poles_are_those_of_the_one_pose_analysis(paths, name):
    mech = load_mechanism(name)
    rng = np.random.default_rng(3)
    for fs in paths(name):
        second = secondary_poles(mech, fs.axes, fs.located)
        holds = conditions_hold(mech, fs.variables)
        for idx in _poses(fs, rng):
            one = analyze_pose(mech, fs.axes[idx])
            assert [c for c, h in zip(fs.conditions, holds[idx]) if h] == list(one.singularity.conditions)
            assert fs.variables["type"][idx] == ("none", "I", "II", "III").index(one.singularity.type)
            for p, pole in enumerate(one.poles.poles):
                if pole.primary:
                    continue
                got = second[idx + (p,)]
                assert np.isfinite(got[0]) == (pole.determined and pole.point is not None), (name, idx, pole.links)
                if pole.determined and pole.point is not None:
                    assert np.allclose(got, pole.point, atol=1e-9), (name, idx, pole.links)


@pytest.mark.parametrize("name", [n for n in BUILTINS if any(j.type == "slider" for j in load_mechanism(n).joints)])
def test_block_points_are_where_the_scene_draws_the_blocks(paths, name):
    mech = load_mechanism(name)
    sliders = [k for k, j in enumerate(mech.joints) if j.type == "slider"]
    for fs in paths(name):
        blocks = block_points(mech, fs.axes)
        for idx in _poses(fs, np.random.default_rng(1)):
            scene = build_scene(mech, fs.axes[idx], analysed=False)
            for s, k in enumerate(sliders):
                guide = next(g for g in scene.guides if g.joint == mech.joints[k].name)
                assert np.allclose(blocks[idx + (s,)], guide.at, atol=1e-9), (name, idx, k)


def test_a_path_without_a_closed_form_is_the_position_analysis_path(paths):
    """3-RRR: poses by continuation (trace_path) where the closed form does not apply."""
    from spherikin.position import trace_path

    mech = load_mechanism("3-rrr")
    fs = paths("3-rrr")[1]
    assert fs.moving == ("A2",) and "continuation" in fs.note
    grid = ~fs.located
    turns = fs.values[0][grid]
    zero = int(np.argmin(np.abs(turns)))
    up = trace_path(mech, {"A2": turns[zero:]})
    got = fs.axes[grid][zero:]
    assert np.array_equal(up.reached, fs.assembled[grid][zero:])
    assert np.allclose(got[up.reached], up.axes[up.reached], atol=1e-12)


# ---------------------------------------------------------------------- encodings
def test_quantize_is_within_half_a_step_and_marks_missing_vectors():
    rng = np.random.default_rng(0)
    v = rng.normal(size=(500, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    v[7] = np.nan
    back = dequantize(quantize(v))
    assert np.all(np.isnan(back[7])) and quantize(v)[7, 0] == MISSING
    ok = np.arange(500) != 7
    assert np.max(np.abs(back[ok] - v[ok])) <= 0.5 / QUANT + 1e-15


def test_stored_keeps_only_the_dimensions_a_vector_changes_along():
    a0 = np.linspace(0, 1, 5)[:, None, None]
    a1 = np.linspace(0, 2, 4)[None, :, None]
    base = np.zeros((5, 4, 3))
    only0 = base + np.concatenate([np.cos(a0), np.sin(a0), 0 * a0], -1)
    both = base + np.concatenate([np.cos(a0 + a1), np.sin(a0 + a1), 0 * (a0 + a1)], -1)
    fixed = base + np.array([0.0, 0.0, 1.0])
    assert stored(only0)["vary"] == [True, False] and stored(both)["vary"] == [True, True]
    assert stored(fixed)["vary"] == [False, False]
    # where it exists at some assembled poses of a line and not at others it changes along it
    gap = fixed.copy()
    gap[2, 1] = np.nan
    assert stored(gap)["vary"] == [True, True]
    # poses that do not assemble do not count
    ok = np.ones((5, 4), dtype=bool)
    ok[2, 1] = False
    assert stored(gap, ok)["vary"] == [False, False]
    for values, q in ((only0, stored(only0)), (both, stored(both))):
        for idx in ((0, 0), (3, 2), (4, 3)):
            assert np.allclose(_vec(q, [5, 4], idx), values[idx], atol=1e-4)


def test_run_lengths_decode_to_the_codes():
    rng = np.random.default_rng(5)
    codes = np.repeat(rng.integers(0, 40, 60), rng.integers(1, 9, 60)).astype(np.uint8)
    rle = np.asarray(run_lengths(codes)).reshape(-1, 2)
    assert np.array_equal(np.repeat(rle[:, 0], rle[:, 1]), codes)
    assert np.all(rle[1:, 0] != rle[:-1, 0])  # maximal runs
    assert run_lengths(np.zeros(0, dtype=np.uint8)) == []


def test_samples_are_multiples_of_the_step_from_the_file_pose():
    got = np.degrees(samples((math.radians(-95), math.radians(52.5)), math.radians(10)))
    assert np.allclose(got, [-95, *range(-90, 51, 10), 52.5])
    got = np.degrees(samples((math.radians(10), math.radians(30)), count=3))
    assert np.allclose(got, [10, 20, 30])  # the file's pose is outside
    got = np.degrees(samples((math.radians(-10), math.radians(20)), count=4))
    assert np.allclose(got, [-10, 0, 10, 20])
    with pytest.raises(InputError) as err:
        samples((-math.pi, math.pi), math.radians(0.1))
    assert err.value.argument == "step"


def test_the_plane_is_thinned_to_the_budget_keeping_the_file_pose(tmp_path, monkeypatch):
    monkeypatch.setattr(report_module, "DATA_BUDGET", 300_000)
    out = tmp_path / "5r.html"
    report_module.write_report(load_mechanism("5r"), out, step=math.radians(2), sweep=False, plotly="directory")
    text = out.read_text(encoding="utf-8")
    (s,) = _json(text, "spherikin-data")["sets"]
    assert s["step"] >= 4.0 - 1e-9 and 0.0 in s["values"][0] and 0.0 in s["values"][1]
    assert np.allclose(np.diff(s["values"][0]), s["step"])
    assert "so that the page stays small" in text


def test_every_keeps_the_file_pose_and_widens_the_step():
    mech = load_mechanism("5r")
    (fs,) = report_frames(mech, span=(math.radians(-30), math.radians(40)), step=math.radians(5), locate=False)
    thin = fs.every(3)
    assert thin.step == pytest.approx(3 * fs.step)
    assert [v[h] for v, h in zip(thin.values, thin.home())] == [0.0, 0.0]
    assert np.allclose(np.diff(thin.values[0]), 3 * fs.step)
    i, j = np.searchsorted(fs.values[0], thin.values[0][1]), np.searchsorted(fs.values[1], thin.values[1][2])
    assert np.array_equal(thin.axes[1, 2], fs.axes[i, j], equal_nan=True)
    assert thin.variables["type"][1, 2] == fs.variables["type"][i, j]


def test_the_map_shading_orders_the_smallest_measure_and_greys_the_unassembled():
    mech = load_mechanism("5r")
    (fs,) = report_frames(mech, step=math.radians(10), locate=False)
    levels, lo, hi = shade(fs)
    assert np.all(levels[~fs.assembled] == 255) and np.all(levels[fs.assembled] < 255)
    smallest = np.min(np.stack([fs.variables[k] for k in fs.variables if k.startswith("measure_")]), axis=0)
    ok = fs.assembled & (smallest > 10 ** lo) & (smallest < 10 ** hi)
    a, b = np.argsort(smallest[ok])[[0, -1]]
    assert levels[ok][a] < levels[ok][b]
    from spherikin.plot.maps import UNASSEMBLED_GREY

    assert UNASSEMBLED == UNASSEMBLED_GREY


def test_a_path_locates_the_singular_poses_as_poses_of_its_own():
    mech = load_mechanism("four-bar")
    turns = samples((-math.pi, math.pi), math.radians(5))
    fs = path_frames(mech, 0, turns)
    marks = fs.marks()
    assert len(marks) == 2 and all(s.type == "I" for _, s in marks)
    for k, s in marks:
        assert fs.located[k] and fs.values[0][k] == pytest.approx(s.values[0], abs=1e-12)
        assert fs.variables["type"][k] == 1
    assert len(fs.values[0]) == len(turns) + 2


def test_the_map_draws_one_trace_per_curve_type_within_its_point_budget():
    from dataclasses import replace

    from spherikin.plot.report_figures import MAX_CURVE_POINTS, map_figure

    (fs,) = report_frames(load_mechanism("5r"), step=math.radians(10), locate=False)
    t = np.linspace(0, 1, 900)[:, None]
    curves = tuple((kind, np.hstack([t + k, -t])) for k in range(40) for kind in ("I", "II"))
    fig, marker = map_figure(replace(fs, curves=curves))
    lines = [tr for tr in fig.data if tr.type == "scatter" and tr.mode == "lines"]
    assert [tr.name for tr in lines] == ["type I curve", "type II curve"]
    assert marker == len(fig.data) - 1 and fig.data[marker].name == "this pose"
    for tr in lines:
        pts = np.array([(x, y) for x, y in zip(tr.x, tr.y) if x is not None], dtype=float)
        assert len(pts) <= MAX_CURVE_POINTS // 2 + 2 * 40
        assert sum(x is None for x in tr.x) == 40  # every curve kept, apart
        # the points drawn are points of the curves (degrees: x + y = k rad on curve k), their ends included
        k = np.round(np.radians(pts[:, 0] + pts[:, 1]))
        assert np.all((k >= 0) & (k < 40)) and np.allclose(pts[:, 0] + pts[:, 1], np.degrees(k), atol=2e-3)
        ends = {(round(float(np.degrees(k)), 3), 0.0) for k in range(40)}
        assert ends <= {(round(float(x), 3), round(float(y), 3)) for x, y in pts}
