"""Certified boxes: three inputs, the process pool, the paving's cover, the figure with a map's curves."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("flint")

import spherikin
from spherikin.backends.batch import analyze_poses
from spherikin.certify import certify, check_certifiable, enclose
from spherikin.certify.enclose import _last_row_cofactors
from spherikin.certify.pave import _Pruner
from spherikin.cli import main
from spherikin.kinematics.velocity import output_velocities, type_ii_measure
from spherikin.position import dyad_plan
from spherikin.spec import mechanism_as_dict, mechanism_from_dict
from spherikin.sweeps import Poser


def _unit(v: list[float]) -> list[float]:
    a = np.asarray(v, dtype=float)
    return (a / np.linalg.norm(a)).tolist()


@pytest.fixture(scope="module")
def seven_bar() -> spherikin.Mechanism:
    """Three inputs, closed one dyad at a time: the built-in 5R, and on its coupler a third
    input A3 that drives the dyad L-N-M back to the ground (8 links, 9 joints)."""
    d = mechanism_as_dict(spherikin.load_mechanism("5r"))
    d.pop("description", None)
    d["name"] = "seven-bar of three inputs"
    d["links"] += ["L", "N", "M"]
    d["joints"] += [
        {"name": "A3", "type": "revolute", "links": ["coupler", "L"], "axis": _unit([0.55, -0.45, 0.7])},
        {"name": "E", "type": "revolute", "links": ["L", "N"], "axis": _unit([0.3, -0.1, 0.95])},
        {"name": "F", "type": "revolute", "links": ["N", "M"], "axis": _unit([0.2, 0.6, 0.75])},
        {"name": "G", "type": "revolute", "links": ["M", "ground"], "axis": _unit([0.85, 0.35, 0.4])},
    ]
    d["inputs"].append({"joint": "A3"})
    mech = mechanism_from_dict(d)
    assert mech.gruebler_dof == 3 and len(mech.inputs) == 3
    plan = dyad_plan(mech)
    assert plan is not None and len(plan.dyads) == 2
    return mech


def _rank_types(mech: spherikin.Mechanism, points: np.ndarray, names: tuple[str, ...]) -> np.ndarray:
    """Rank-truth type codes at points (degrees of `names`, the other inputs at 0); -1 unassembled."""
    vec = np.zeros((len(points), len(mech.inputs)))
    for k, n in enumerate(names):
        vec[:, mech.inputs.index(n)] = points[:, k]
    axes = Poser(mech).poses(np.radians(vec))[0]
    ok = np.all(np.isfinite(axes), axis=(-1, -2))
    out = np.full(len(points), -1)
    if ok.any():
        out[ok] = analyze_poses(mech, axes[ok], engine="numpy")["type"]
    return out


def _share(cert: object) -> float:
    """The volume share of all the boxes of a paving (free, singular, undecided, unassembled)."""
    boxes = [*cert.free, *(b for b, _ in cert.singular), *cert.undecided, *cert.unassembled]  # type: ignore[attr-defined]
    whole = np.prod([hi - lo for lo, hi in cert.box])  # type: ignore[attr-defined]
    return float(sum(np.prod([hi - lo for lo, hi in b]) for b in boxes) / whole)


# ------------------------------------------------------------------ three inputs
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_three_input_enclosures_hold_the_float_poses(seven_bar: spherikin.Mechanism, data: st.DataObject) -> None:
    mech = seven_bar
    poser = Poser(mech)
    lo = [data.draw(st.floats(-20, 20)) for _ in mech.inputs]
    width = data.draw(st.floats(0.0, 1.0))
    enc = enclose(mech, check_certifiable(mech), [(x, x + width) for x in lo], poser.signs, ("I", "II"))
    u = np.array([[data.draw(st.floats(0, 1)) for _ in mech.inputs] for _ in range(4)])
    axes = poser.poses(np.radians(np.array(lo) + u * width))[0]
    ok = np.all(np.isfinite(axes), axis=(-1, -2))
    if enc.assembled == "yes":
        assert ok.all()
        f_ii = type_ii_measure(mech, axes)  # the float twin, by NumPy's determinant
        w = output_velocities(mech, axes)
        f_i = np.linalg.det(np.swapaxes(w, -1, -2) @ w)  # det(W^T W), enclosed from det(W) for 3 inputs
        for s in range(len(u)):
            assert abs(float(enc.type_ii.mid()) - f_ii[s]) <= float(enc.type_ii.rad()) + 1e-12
            assert abs(float(enc.type_i.mid()) - f_i[s]) <= float(enc.type_i.rad()) + 1e-12 * max(1.0, f_i[s])
            for j in range(len(mech.joints)):
                for c in range(3):
                    ball = enc.axes[j][c]
                    assert abs(float(ball.mid()) - axes[s, j, c]) <= float(ball.rad()) + 1e-12
    elif enc.assembled == "no":
        assert not ok.any()


def test_three_input_box_about_the_file_pose_is_free(seven_bar: spherikin.Mechanism) -> None:
    box = {"A1": (-2.0, 2.0), "A2": (-2.0, 2.0), "A3": (-2.0, 2.0)}
    cert = certify(seven_bar, box)
    assert cert.verdict == "free" and cert.free_fraction == pytest.approx(1.0)
    assert all(len(b) == 3 for b in cert.free)
    grid = np.stack(np.meshgrid(*[np.linspace(-2, 2, 5)] * 3), -1).reshape(-1, 3)
    assert not np.isin(_rank_types(seven_bar, grid, cert.names), (2, 3)).any()
    # the sampled signed measure keeps one sign over the box, as a proof says it must
    f = type_ii_measure(seven_bar, Poser(seven_bar).poses(np.radians(grid))[0])
    assert (f > 0).all() or (f < 0).all()


def test_three_input_box_across_the_fold_has_rank_truth_witnesses(seven_bar: spherikin.Mechanism) -> None:
    box = {"A1": (45.0, 47.0), "A2": (-54.5, -52.5), "A3": (-1.0, 1.0)}
    cert = certify(seven_bar, box)
    assert cert.verdict == "singular" and cert.free and cert.unassembled
    assert _share(cert) == pytest.approx(1.0)
    wit = np.array([[w[n] for n in cert.names] for _, w in cert.singular])
    assert set(_rank_types(seven_bar, wit, cert.names).tolist()) <= {2, 3}
    for b, w in cert.singular:
        assert all(lo <= w[n] <= hi for n, (lo, hi) in zip(cert.names, b))
    # soundness: samples inside the free boxes are not type II by the rank truth
    rng = np.random.default_rng(7)
    pts = np.array([[rng.uniform(lo, hi) for lo, hi in b] for b in cert.free for _ in range(3)])
    assert not np.isin(_rank_types(seven_bar, pts, cert.names), (2, 3)).any()
    # and samples inside the unassembled boxes do not close
    pts = np.array([[rng.uniform(lo, hi) for lo, hi in b] for b in cert.unassembled for _ in range(3)])
    assert (_rank_types(seven_bar, pts, cert.names) == -1).all()


# ------------------------------------------------------------------ the paving itself
def test_the_boxes_cover_the_box_once_and_do_not_depend_on_the_processes() -> None:
    mech = spherikin.load_mechanism("5r")
    box = {"A1": (40.0, 52.0), "A2": (-60.0, -48.0)}  # across the 5R's fold
    one = certify(mech, box, jobs=1)
    two = certify(mech, box, jobs=2)
    assert one.verdict == "singular"
    assert _share(one) == pytest.approx(1.0)
    # no two boxes overlap in volume
    boxes = [*one.free, *(b for b, _ in one.singular), *one.undecided, *one.unassembled]
    lo = np.array([[iv[0] for iv in b] for b in boxes])
    hi = np.array([[iv[1] for iv in b] for b in boxes])
    inter = np.prod(np.clip(np.minimum(hi[:, None], hi[None]) - np.maximum(lo[:, None], lo[None]), 0, None), -1)
    np.fill_diagonal(inter, 0.0)
    assert inter.max() == 0.0
    assert one.as_dict() | {"seconds": 0} == two.as_dict() | {"seconds": 0}


def test_batched_witnesses_are_those_of_each_box() -> None:
    mech = spherikin.load_mechanism("5r")
    cert = certify(mech, {"A1": (40.0, 52.0), "A2": (-60.0, -48.0)})
    pr = _Pruner(mech, cert.names, {}, ("II",), None)
    boxes = [b for b, _ in cert.singular[:5]] + cert.undecided[:3]
    assert pr.witnesses(boxes) == [pr.witness(b) for b in boxes]


def test_last_row_cofactors_against_numpy() -> None:
    rng = np.random.default_rng(3)
    for n in (2, 3, 5, 7):
        a = rng.normal(size=(n - 1, n))
        a[0, 1] = 0.0
        rows = [[0 if x == 0 else float(x) for x in r] for r in a]
        want = [np.linalg.det(np.vstack([a, np.eye(n)[j]])) for j in range(n)]
        assert np.allclose(_last_row_cofactors(rows), want, atol=1e-12)


def test_jobs_must_be_a_count() -> None:
    mech = spherikin.load_mechanism("four-bar")
    with pytest.raises(spherikin.InputError, match="processes"):
        certify(mech, {"A": (0, 1)}, jobs=-1)
    assert main(["certify", "four-bar", "--input", "A=0:1", "--jobs", "-1"]) == 2


# ------------------------------------------------------------------ the figure with a map's curves
def test_plot_with_a_maps_curves(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("matplotlib")
    import matplotlib.image as mpimg

    from spherikin.plot.paving import CURVES, WITNESS

    mech = spherikin.load_mechanism("5r")
    nc = tmp_path / "m.nc"
    spherikin.map(mech, {"A1": (30, 60, 2), "A2": (-70, -40, 2)}, degrees=True).to_netcdf(nc)
    png, cert_json = tmp_path / "p.png", tmp_path / "c.json"
    args = ["certify", "5r", "--input", "A1=40:52", "--input", "A2=-60:-48", "--out", str(cert_json)]
    assert main([*args, "--plot", str(png), "--curves", str(nc)]) == 0
    assert f"wrote {png}" in capsys.readouterr().out
    img = mpimg.imread(png)[..., :3]

    def count(colour: str) -> int:
        rgb = np.array([int(colour[k:k + 2], 16) for k in (1, 3, 5)]) / 255
        return int(np.all(np.abs(img - rgb) < 0.03, axis=-1).sum())
    assert count(CURVES["II"]) > 50 and count(WITNESS) > 0
    # the same paving without --curves has none of the curve's colour
    assert main([*args, "--plot", str(tmp_path / "q.png")]) == 0
    img = mpimg.imread(tmp_path / "q.png")[..., :3]
    assert count(CURVES["II"]) == 0
    data = json.loads(cert_json.read_text())
    assert data["verdict"] == "singular"
    capsys.readouterr()
    # refused: curves without a figure, a map of another mechanism, a one-input paving, a bad suffix
    other = tmp_path / "o.nc"
    spherikin.map(_other_5r(), {"A1": (30, 60, 5), "A2": (-70, -40, 5)}, degrees=True).to_netcdf(other)
    for bad in ([*args, "--curves", str(nc)],
                [*args, "--plot", str(png), "--curves", str(other)],
                [*args, "--plot", str(png), "--curves", str(cert_json)],
                ["certify", "four-bar", "--input", "A=0:10", "--plot", str(png), "--curves", str(nc)],
                [*args, "--plot", str(tmp_path / "p.txt")],
                ["certify", "5r", "--around", "A1=0,A2=0", "--plot", str(png)]):
        assert main(bad) == 2, bad
    err = capsys.readouterr().err
    assert "another mechanism" in err and "--curves" in err and "--plot" in err
    # `spherikin plot CERT.json --map MAP.nc`: the same figure from the written certificate
    assert main(["plot", str(cert_json), "--map", str(nc), "--out", str(tmp_path / "r.png")]) == 0
    img = mpimg.imread(tmp_path / "r.png")[..., :3]
    assert count(CURVES["II"]) > 50 and count(WITNESS) > 0
    capsys.readouterr()
    # refused: a missing map, --map without a certificate
    for bad in (["plot", str(cert_json), "--map", str(tmp_path / "none.nc"), "--out", str(tmp_path / "s.png")],
                ["plot", "5r", "--map", str(nc), "--out", str(tmp_path / "s.png")]):
        assert main(bad) == 2, bad
    err = capsys.readouterr().err
    assert "no such file" in err and "certificate" in err


def test_plot_map_must_hold_what_the_certificate_holds(seven_bar: spherikin.Mechanism, tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from spherikin.errors import InputError
    from spherikin.plot.paving import write_paving_figure

    nc = tmp_path / "m.nc"
    spherikin.map(seven_bar, {"A1": (-4, 4, 4), "A2": (-4, 4, 4)}, held={"A3": 0.0}, degrees=True,
                  curves=False).to_netcdf(nc)  # the held inputs are what is checked: no curves needed
    for a3, ok in ((0.0, True), (10.0, False)):
        cert = certify(seven_bar, {"A1": (-2, 2), "A2": (-2, 2)}, held={"A3": a3}, min_width=1.0)
        path = tmp_path / f"c{a3:g}.json"
        path.write_text(json.dumps(cert.as_dict()))
        assert cert.as_dict()["held"] == {"A3": a3}
        if ok:
            assert write_paving_figure(path, tmp_path / "ok.png", nc).is_file()
        else:
            with pytest.raises(InputError, match="holding"):
                write_paving_figure(path, tmp_path / "no.png", nc)


def _other_5r() -> spherikin.Mechanism:
    """The built-in 5R with one joint axis moved: another mechanism."""
    d = mechanism_as_dict(spherikin.load_mechanism("5r"))
    d["joints"][0]["axis"] = _unit([0.92, -0.29, -0.27])
    return mechanism_from_dict(d)


# ------------------------------------------------------------------ a wrist's tilt, in output coordinates
def test_around_orientation_against_the_workspace_free_tilt(tmp_path: Path) -> None:
    """The certified tilt of the 3-RRP (file mode) is at most the workspace's float free tilt
    (rays located by bisection) and at least 99 % of it; the witness is type II by the rank truth."""
    from spherikin.certify.orient import certify_orientation
    from spherikin.workspace import run_workspace, summarize_workspace, workspace_spec

    mech = spherikin.load_mechanism("3-rrp")
    res = certify_orientation(mech, min_width=0.2)
    spec = workspace_spec(mech, tilt=(0, 60, 2), azimuth=(-180, 180, 4))
    summary = summarize_workspace(run_workspace(mech, spec, tmp_path / "w.nc"))
    label = "".join("+" if m == 1 else "-" for m in res.mode)
    free_tilt = next(m for m in summary["modes"] if m["label"] == label)["largest_free_tilt"]
    assert res.radius <= free_tilt + 1e-9
    assert res.radius >= 0.99 * free_tilt
    assert res.witness is not None and res.witness["tilt"] >= res.radius
    axes = _chart_poses(mech, res)
    assert int(analyze_poses(mech, axes, engine="numpy")["type"][0]) in (2, 3)
    # soundness: orientations inside the certified tilt are reachable in the mode and not type II
    from spherikin.certify.orient import _Chart

    rng = np.random.default_rng(11)
    pts = np.column_stack([res.radius * np.sqrt(rng.uniform(0, 1, 300)), rng.uniform(-180, 180, 300)])
    inside = _Chart(mech, res.torsion, res.mode, ("II",)).poses(pts)
    assert np.all(np.isfinite(inside))
    assert not np.isin(analyze_poses(mech, inside, engine="numpy")["type"], (2, 3)).any()


def test_around_orientation_of_types_i_and_ii(tmp_path: Path) -> None:
    """Against types I and II together the 3-RRP's tilt is proved free to 15 degrees (the
    type I measure from the signed det(W) of its three inputs; det(W^T W) itself left it
    undecided from 14 degrees), and the float det(W) changes sign nowhere below it; the
    orientations inside are neither type I nor II by the rank truth."""
    from spherikin.certify.orient import _Chart, certify_orientation
    from spherikin.kinematics.velocity import output_velocities

    mech = spherikin.load_mechanism("3-rrp")
    res = certify_orientation(mech, types=("I", "II"), min_width=1.0, max_tilt=15.0)
    assert res.radius == 15.0 and res.limit == "search"
    chart = _Chart(mech, res.torsion, res.mode, ("I", "II"))
    rng = np.random.default_rng(5)
    pts = np.column_stack([res.radius * np.sqrt(rng.uniform(0, 1, 400)), rng.uniform(-180, 180, 400)])
    inside = chart.poses(pts)
    assert np.all(np.isfinite(inside))
    assert not np.isin(analyze_poses(mech, inside, engine="numpy")["type"], (1, 2, 3)).any()
    det_w = np.linalg.det(output_velocities(mech, inside))
    assert np.all(det_w < 0) or np.all(det_w > 0)


def _chart_poses(mech: spherikin.Mechanism, res: object) -> np.ndarray:
    from spherikin.certify.orient import _Chart

    chart = _Chart(mech, res.torsion, res.mode, ("II",))  # type: ignore[attr-defined]
    w = res.witness  # type: ignore[attr-defined]
    return chart.poses(np.array([[w["tilt"], w["azimuth"]]]))


def test_around_orientation_is_refused_where_it_cannot_be_proved(capsys: pytest.CaptureFixture[str]) -> None:
    for name, words in (("5r", "rigid"), ("four-bar", "between the frame and the output")):
        assert main(["certify", name, "--around-orientation", "0"]) == 2
        assert words in capsys.readouterr().err
    assert main(["certify", "3-rrp", "--around-orientation", "0", "--mode", "++"]) == 2
    assert main(["certify", "3-rrp", "--input", "A1=0:1", "--mode", "+++"]) == 2
