"""Certified singularity-free boxes: the proofs against sweeps, maps, closed forms and the rank truth."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("flint")

import spherikin
from spherikin.backends.batch import analyze_poses
from spherikin.certify import certify, certify_around, check_certifiable, enclose
from spherikin.cli import main
from spherikin.errors import InputError
from spherikin.families import four_bar
from spherikin.kinematics.velocity import type_ii_measure
from spherikin.sweeps import Poser

NON_GRASHOF = (50.0, 80.0, 45.0, 70.0)  # ground, crank, coupler, rocker (degrees)


def _rank_type(mech: spherikin.Mechanism, point: dict[str, float]) -> int:
    """The rank truth's type code (0 none, 1 I, 2 II, 3 III, -1 not assembled) at offsets in degrees."""
    vec = np.radians([point.get(n, 0.0) for n in mech.inputs])
    axes = Poser(mech).poses(vec[None])[0]
    return int(analyze_poses(mech, axes, engine="numpy")["type"][0])


def _merged(boxes: list) -> list[tuple[float, float]]:
    """1-D boxes merged where they touch."""
    out: list[list[float]] = []
    for (lo, hi), in sorted(boxes):
        if out and abs(out[-1][1] - lo) < 1e-12:
            out[-1][1] = hi
        else:
            out.append([lo, hi])
    return [(a, b) for a, b in out]


@pytest.fixture(scope="module")
def five_r_map() -> tuple[spherikin.Mechanism, np.ndarray]:
    """The 5R and the points of its traced type II curves (degrees), from a map about the file's pose."""
    mech = spherikin.load_mechanism("5r")
    ds = spherikin.map(mech, {"A1": (-60, 60, 4), "A2": (-60, 60, 4)}, degrees=True)
    kind = ds["curve_type"].values
    pts = np.stack([ds["curve_A1"].values, ds["curve_A2"].values], axis=-1)[kind == "II"]
    assert len(pts) > 10
    return mech, pts


# ------------------------------------------------------------------ the four-bar
def test_crank_rocker_full_turn_is_type_ii_free() -> None:
    mech = spherikin.load_mechanism("four-bar")
    ds = spherikin.sweep(mech, {"A": (-180, 180, 1)}, degrees=True)
    assert bool(ds["assembled"].all())  # the crank turns fully (a crank-rocker)
    assert "II" not in set(ds["singular_type"].values.tolist())
    cert = certify(mech, {"A": (-180, 180)})
    assert cert.verdict == "free"
    assert _merged(cert.free) == [(-180.0, 180.0)]
    assert cert.free_fraction == pytest.approx(1.0)
    assert not cert.singular and not cert.undecided and not cert.unassembled


def test_crank_rocker_type_i_is_not_free_and_free_boxes_avoid_the_dead_centres() -> None:
    mech = spherikin.load_mechanism("four-bar")
    ds = spherikin.sweep(mech, {"A": (-180, 180, 2)}, degrees=True)
    dead = ds["singular_A"].values[ds["singular_type"].values == "I"]
    assert len(dead) == 2
    width = 0.5
    cert = certify(mech, {"A": (-180, 180)}, types=["I"], min_width=width)
    assert cert.verdict == "singular"
    for d in dead:
        assert not any(lo <= d <= hi for (lo, hi), in cert.free)
        # the paving resolves each dead centre to min_width: a free box ends within a few widths
        gap = min(min(abs(lo - d), abs(hi - d)) for (lo, hi), in cert.free)
        assert gap <= 3 * width
        near = [w["A"] for (((lo, hi),), w) in cert.singular if lo <= d <= hi]
        assert near and abs(near[0] - d) < 1e-6
    for _, w in cert.singular:
        assert _rank_type(mech, w) in (1, 3)


def test_non_grashof_free_intervals_end_at_the_closed_form_dead_centres() -> None:
    g, c, k, r = NON_GRASHOF
    arcs = sorted(NON_GRASHOF)
    assert arcs[0] + arcs[3] > arcs[1] + arcs[2]  # s + l > p + q: non-Grashof
    mech = spherikin.mechanism_from_dict(four_bar(*(math.radians(x) for x in NON_GRASHOF), math.radians(90.0)))
    # closed form: the dyad B-C-D folds where arc BD = coupler + rocker (or |coupler - rocker|);
    # cos BD = cos(ground) cos(crank) + sin(ground) sin(crank) cos(theta), theta = 90 + offset at A
    dead = []
    for target in (k + r, abs(k - r)):
        cos_t = (math.cos(math.radians(target)) - math.cos(math.radians(g)) * math.cos(math.radians(c))) / (
            math.sin(math.radians(g)) * math.sin(math.radians(c)))
        if abs(cos_t) <= 1:
            theta = math.degrees(math.acos(cos_t))
            dead += [(t - 90.0 + 180.0) % 360.0 - 180.0 for t in (theta, -theta)]
    assert len(dead) == 2
    located = spherikin.sweep(mech, {"A": (-180, 180, 2)}, degrees=True)
    ii = located["singular_A"].values[located["singular_type"].values == "II"]
    assert np.allclose(sorted(ii), sorted(dead), atol=1e-6)
    width = 0.1
    cert = certify(mech, {"A": (-180, 180)}, min_width=width)
    assert cert.verdict == "singular" and cert.unassembled
    merged = _merged(cert.free)
    for lo, hi in merged:
        assert not any(lo <= d <= hi for d in dead)
        for end in (lo, hi):
            if abs(abs(end) - 180.0) > 1e-9:  # an end inside the box: at a dead centre
                assert min(abs(end - d) for d in dead) <= width
    for _, w in cert.singular:
        assert min(abs(w["A"] - d) for d in dead) < 1e-6
        assert _rank_type(mech, w) in (2, 3)
    for (lo, hi), in cert.unassembled:  # the gap between the dead centres does not close
        assert _rank_type(mech, {"A": 0.5 * (lo + hi)}) == -1


# ------------------------------------------------------------------ the 5R
def test_five_r_box_about_the_file_pose_is_free() -> None:
    mech = spherikin.load_mechanism("5r")
    cert = certify(mech, {"A1": (-5, 5), "A2": (-5, 5)})
    assert cert.verdict == "free" and cert.free_fraction == pytest.approx(1.0)
    grid = np.radians(np.stack(np.meshgrid(np.linspace(-5, 5, 9), np.linspace(-5, 5, 9)), -1).reshape(-1, 2))
    types = analyze_poses(mech, Poser(mech).poses(grid)[0], engine="numpy")["type"]
    assert not np.isin(types, (2, 3)).any()


def test_five_r_box_crossed_by_a_type_ii_curve_is_not_free(five_r_map: tuple) -> None:
    mech, pts = five_r_map
    inner = pts[np.max(np.abs(pts), axis=1) < 56]
    p = inner[len(inner) // 2]
    box = {"A1": (p[0] - 2, p[0] + 2), "A2": (p[1] - 2, p[1] + 2)}
    cert = certify(mech, box)
    assert cert.verdict == "singular"
    for b, w in cert.singular:
        assert all(lo <= w[n] <= hi for n, (lo, hi) in zip(cert.names, b))
        assert _rank_type(mech, w) in (2, 3)
    # the curve point itself lies in no free box
    assert not any(all(lo <= x <= hi for x, (lo, hi) in zip(p, b)) for b in cert.free)


def test_around_radius_is_the_distance_to_the_nearest_curve_point(five_r_map: tuple) -> None:
    mech, pts = five_r_map
    res = certify_around(mech, {"A1": 0.0, "A2": 0.0}, min_width=0.05)
    nearest = float(np.min(np.max(np.abs(pts), axis=1)))
    assert res.radius <= nearest
    assert res.radius >= 0.99 * nearest
    assert res.witness is not None
    assert max(abs(v) for v in res.witness.values()) >= res.radius
    assert _rank_type(mech, res.witness) in (2, 3)


@pytest.fixture(scope="module")
def pavings(five_r_map: tuple) -> list[tuple]:
    """(mechanism, certificate, the forbidden rank-truth codes): a 5R box about a type II
    curve against type II, and the four-bar's full turn against type I."""
    mech, pts = five_r_map
    p = pts[len(pts) // 3]
    cert = certify(mech, {"A1": (p[0] - 4, p[0] + 4), "A2": (p[1] - 4, p[1] + 4)}, min_width=0.25)
    assert cert.free and cert.verdict != "free"
    bar = spherikin.load_mechanism("four-bar")
    cert_i = certify(bar, {"A": (-180, 180)}, types=["I"], min_width=0.5)
    assert cert_i.free and cert_i.verdict != "free"
    return [(mech, cert, (2, 3)), (bar, cert_i, (1, 3))]


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_no_pose_in_a_free_box_is_singular(pavings: list[tuple], data: st.DataObject) -> None:
    mech, cert, forbidden = pavings[data.draw(st.integers(0, len(pavings) - 1))]
    b = cert.free[data.draw(st.integers(0, len(cert.free) - 1))]
    point = {n: lo + data.draw(st.floats(0, 1)) * (hi - lo) for n, (lo, hi) in zip(cert.names, b)}
    assert _rank_type(mech, point) not in forbidden


# ------------------------------------------------------------------ the enclosures themselves
@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["four-bar", "5r", "slider-crank", "watt", "shaper"]), st.data())
def test_enclosures_hold_the_float_poses_and_measures(name: str, data: st.DataObject) -> None:
    mech = spherikin.load_mechanism(name)
    plan = check_certifiable(mech)
    poser = Poser(mech)
    lo = [data.draw(st.floats(-40, 40)) for _ in mech.inputs]
    width = data.draw(st.floats(0.0, 1.5))
    box = [(x, x + width) for x in lo]
    enc = enclose(mech, plan, box, poser.signs, ("I", "II"))
    u = np.array([[data.draw(st.floats(0, 1)) for _ in mech.inputs] for _ in range(4)])
    vals = np.radians(np.array(lo) + u * width)
    axes = poser.poses(vals)[0]
    ok = np.all(np.isfinite(axes), axis=(-1, -2))
    if enc.assembled == "yes":
        assert ok.all()
        f_ii = type_ii_measure(mech, axes)
        for s in range(len(vals)):
            for j in range(len(mech.joints)):
                for c in range(3):
                    ball = enc.axes[j][c]
                    assert abs(float(ball.mid()) - axes[s, j, c]) <= float(ball.rad()) + 1e-12
            assert abs(float(enc.type_ii.mid()) - f_ii[s]) <= float(enc.type_ii.rad()) + 1e-12
    elif enc.assembled == "no":
        assert not ok.any()


# ------------------------------------------------------------------ errors and the command line
def test_bad_arguments_are_clear_errors(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(InputError, match="branch"):  # without a closed form only the file's branch exists
        certify_around(spherikin.load_mechanism("3-rrr"), {"A1": 0.0}, branch=1)
    assert main(["certify", "3-rrr", "--around", "A1=0", "--branch", "1"]) == 2
    assert "file's branch" in capsys.readouterr().err
    for args in (["--input", "A=10:0"], ["--input", "X=0:1"], ["--input", "A=0:1", "--types", "III"], [],
                 ["--input", "A=0:1", "--min-width", "0"], ["--input", "A=0:1", "--around", "A=0"]):
        assert main(["certify", "four-bar", *args]) == 2, args


def test_json_of_the_command(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["certify", "four-bar", "--input", "A=0:90", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["verdict"] == "free" and data["free_fraction"] == 1.0
    assert {"free", "singular", "undecided", "unassembled", "seconds"} <= set(data)
    assert all(set(b) == {"A"} for b in data["free"])
    assert main(["certify", "four-bar", "--around", "A=0", "--types", "I", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data["witness"]) == {"A"} and data["limit"] in ("singular", "undecided")
    dead = spherikin.sweep(spherikin.load_mechanism("four-bar"), {"A": (-180, 180, 2)}, degrees=True)["singular_A"]
    nearest = float(np.min(np.abs(dead.values)))
    assert 0.99 * nearest <= data["radius"] <= nearest
    assert data["witness"]["A"] == pytest.approx(-nearest if -nearest in dead.values else nearest, abs=1e-6)
    assert spherikin.certify(spherikin.load_mechanism("four-bar"), {"A": (0.0, 1.0)}).verdict == "free"


def test_plot_of_a_certificate(tmp_path: object, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("matplotlib")
    from pathlib import Path

    import matplotlib.image as mpimg

    out = Path(str(tmp_path))
    assert main(["certify", "four-bar", "--input", "A=-180:180", "--types", "I", "--out", str(out / "c.json")]) == 0
    assert main(["plot", str(out / "c.json"), "--out", str(out / "c.png")]) == 0
    img = mpimg.imread(out / "c.png")[..., :3]
    green = np.all(np.abs(img - np.array([0x4C, 0xAF, 0x50]) / 255) < 0.02, axis=-1)
    red = np.all(np.abs(img - np.array([0x7F, 0x00, 0x00]) / 255) < 0.05, axis=-1)  # the witnesses
    assert green.sum() > 1000 and red.sum() > 0
