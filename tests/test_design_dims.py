"""Designs in a family's dimensions (spherikin.design_dims) and their optimisation (spherikin.design_opt).

The recorded Grashof class is checked against a classification written here from the
spherical Grashof inequalities, and ``full_turn`` against the closed-form reach of the
four-bar's dyad (the crank turns fully exactly where the rocker's and coupler's circles
meet at every crank angle).
"""

from __future__ import annotations

import json
import math
from itertools import combinations, product
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("xarray")
pytest.importorskip("distributed")

from spherikin import design_dims as dd
from spherikin import design_opt as do
from spherikin.cli import main
from spherikin.kinematics.grashof import four_bar_arcs
from spherikin.spec import load_file

GROUND = dd.DEFAULTS["four-bar"]["ground"]
SWEEP = {"A": (-180.0, 180.0, 4.0)}
CLASS_OF_SHORTEST = ("double-crank", "crank-rocker", "double-rocker", "rocker-crank")


def independent_class(arcs: tuple[float, float, float, float]) -> tuple[str, float]:
    """The Grashof class (degrees in: ground, crank, coupler, rocker) and s + l - p - q
    ("no closure" where l > s + p + q: the loop closes in no pose).

    Complementing the two arcs at one joint (its axis reversed) changes no rotatability;
    of the even complementings that leave at most one arc above 90, the most compact
    one (smallest longest arc) is compared: s + l < p + q is Grashof and the shortest
    link names the class, s + l > p + q a triple-rocker.
    """
    best: list[float] | None = None
    for k in (0, 2, 4):
        for flip in combinations(range(4), k):
            red = [180.0 - a if i in flip else a for i, a in enumerate(arcs)]
            if sum(a > 90.0 for a in red) <= 1 and (best is None or max(red) < max(best)):
                best = red
    assert best is not None
    s, p, q, lo = sorted(best)
    margin = s + lo - p - q
    if lo > s + p + q:
        return "no closure", margin
    if margin > 0:
        return "triple-rocker", margin
    return CLASS_OF_SHORTEST[best.index(s)], margin


def crank_turns(arcs: tuple[float, float, float, float]) -> bool:
    """The crank turns fully with no dead centre: B-D, which runs over
    [|g - c|, min(g + c, 360 - g - c)] as the crank turns, stays strictly inside the
    reach (|k - r|, min(k + r, 360 - k - r)) of the coupler and rocker."""
    g, c, k, r = arcs
    lo, hi = abs(g - c), min(g + c, 360.0 - g - c)
    return abs(k - r) < lo and hi < min(k + r, 360.0 - k - r)


@pytest.fixture(scope="module")
def cluster():
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as lc, Client(lc) as client:
        yield client


@pytest.fixture(scope="module")
def grashof_grid():
    spec, mech = dd.family_spec("four-bar", ["crank=15:125:37", "coupler=17:125:37", "rocker=27:125:37"],
                                inputs=SWEEP)
    return dd.run_family_design(spec, mech, None, scheduler="inline", chunk=16)


def test_grashof_class_and_full_turn_agree_with_the_inequalities(grashof_grid) -> None:
    ds = grashof_grid
    seen = set()
    checked = 0
    for i, j, k in product(*(range(n) for n in ds["valid"].shape)):
        arcs = (GROUND, float(ds.crank[i]), float(ds.coupler[j]), float(ds.rocker[k]))
        kind, margin = independent_class(arcs)
        assert abs(margin) > 1.0  # the grid has no change point
        assert bool(ds["valid"].values[i, j, k]) == (kind != "no closure"), arcs
        if kind == "no closure":
            continue
        got = str(ds["grashof_class"].values[i, j, k])
        assert got == kind, (arcs, got, kind)
        full = bool(ds["full_turn"].values[i, j, k, 0])
        assert full == crank_turns(arcs), (arcs, full)
        assert full == (kind in ("crank-rocker", "double-crank")), (arcs, kind)
        assert (ds["widest_free_ii"].values[i, j, k, 0] == 360.0) == full
        seen.add(kind)
        checked += 1
    assert checked == ds["valid"].values.sum() > 0.8 * ds["valid"].size
    assert seen == {*CLASS_OF_SHORTEST, "triple-rocker"}


def test_transmission_recorded_is_that_of_the_swept_poses(grashof_grid) -> None:
    # the transmission angle at C recomputed from the design's arcs and the sweep: the
    # angle at C of the spherical triangle B-C-D, by the spherical law of cosines
    ds = grashof_grid
    i, j, k = 0, 1, 1
    arcs = (GROUND, float(ds.crank[i]), float(ds.coupler[j]), float(ds.rocker[k]))
    assert ds["full_turn"].values[i, j, k, 0]
    g, c, kk, r = (math.radians(a) for a in arcs)
    theta = np.radians(np.arange(-180.0, 180.0 + 1e-9, 4.0)) + math.radians(float(ds["pose_input_angle"][i, j, k]))
    bd = np.arccos(np.cos(g) * np.cos(c) + np.sin(g) * np.sin(c) * np.cos(theta))
    mu = np.degrees(np.arccos((np.cos(bd) - np.cos(kk) * np.cos(r)) / (np.sin(kk) * np.sin(r))))
    assert float(ds["transmission_C_min"][i, j, k]) == pytest.approx(mu.min(), abs=1e-7)
    assert float(ds["transmission_C_max"][i, j, k]) == pytest.approx(mu.max(), abs=1e-7)
    assert float(ds["transmission_C_mean"][i, j, k]) == pytest.approx(mu.mean(), abs=1e-7)
    assert float(ds["min_transmission"][i, j, k]) == pytest.approx(np.minimum(mu, 180 - mu).min(), abs=1e-7)


def test_designs_that_cannot_be_assembled_are_recorded_not_errors() -> None:
    # crank 0 is no link; coupler 10 with rocker 150 cannot reach across B-D at any angle
    spec, mech = dd.family_spec("four-bar", ["crank=0:40:20", "coupler=10:70:60"], ["rocker=150"], inputs=SWEEP)
    ds = dd.run_family_design(spec, mech, None, scheduler="inline")
    assert ds["computed"].values.all()
    valid = ds["valid"].values
    for i, j in product(range(3), range(2)):
        g, c, k, r = GROUND, float(ds.crank[i]), float(ds.coupler[j]), 150.0
        closes = c > 0 and max(abs(g - c), abs(k - r)) <= min(g + c, 360 - g - c, k + r, 360 - k - r)
        assert valid[i, j] == closes, (c, k)
        if not closes:
            assert np.isnan(ds["widest_free_ii"].values[i, j]).all() and ds["grashof_class"].values[i, j] == ""
    assert valid.any() and not valid.all()


def test_a_two_worker_cluster_gives_the_same_dataset(cluster) -> None:
    spec, mech = dd.family_spec("four-bar", ["crank=15:75:30", "rocker=20:100:40"], ["coupler=55"], inputs=SWEEP)
    here = dd.run_family_design(spec, mech, None, scheduler="inline")
    there = dd.run_family_design(spec, mech, None, scheduler=cluster, chunk=2)
    import xarray as xr

    xr.testing.assert_identical(here, there)


def _box(objective: str, constraints: tuple[str, ...] = ()) -> do.Problem:
    return do.problem("four-bar", ["crank=10:80", "coupler=20:120", "rocker=20:120"], None, objective, constraints,
                      {"A": (-180.0, 180.0, 6.0)})


def test_optimize_is_deterministic_here_and_on_a_cluster_and_improves(cluster) -> None:
    prob = _box("min_transmission")
    here = do.optimize(prob, seed=3, maxiter=3, popsize=3, scheduler="inline")
    there = do.optimize(prob, seed=3, maxiter=3, popsize=3, scheduler=cluster, chunk=3)
    assert here.points == there.points and here.scores == there.scores
    assert here.best == there.best
    first = min(s for s, g in zip(here.scores, here.generation) if g == 0)
    assert min(here.scores) < first  # better than the starting population's best
    # the history's objective is the one recomputed from the recorded transmission
    ds = do.history_dataset(prob, here)
    assert ds.sizes["evaluation"] == len(here.points)
    ok = ds["valid"].values
    np.testing.assert_array_equal(ds["objective"].values[ok], ds["min_transmission"].values[ok])
    assert float(ds["objective"].max()) == pytest.approx(-min(here.scores))


def test_the_widest_free_ii_full_turn_optimum_is_a_crank(tmp_path: Path) -> None:
    prob = _box("widest_free_ii", ("full_turn",))
    result = do.optimize(prob, seed=1, maxiter=3, popsize=4, scheduler="inline")
    s = result.summary()
    assert s["feasible"] and s["objective"] == 360.0
    arcs = (GROUND, s["best"]["crank"], s["best"]["coupler"], s["best"]["rocker"])
    kind, _ = independent_class(arcs)
    assert kind in ("crank-rocker", "double-crank") and s["grashof_class"] == kind
    assert crank_turns(arcs)
    # the mechanism file has those arcs
    out = tmp_path / "best.yaml"
    out.write_text(do.best_file(prob, result), encoding="utf-8")
    measured = four_bar_arcs(load_file(out))
    assert measured is not None
    np.testing.assert_allclose(np.degrees(measured), arcs, atol=1e-9)


def test_command_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    nc = tmp_path / "d.nc"
    argv = ["design", "four-bar", "--dim", "crank=15:50:35", "--set", "coupler=55", "--input", "A=-180:180:10",
            "--scheduler", "inline", "--out", str(nc), "--json", "--no-progress"]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["designs"] == 2 and summary["valid"] == 2
    assert main(["design", "four-bar", "--dim", "crank=1:2", "--scheduler", "inline", "--out", str(nc)]) == 2
    assert "--dim" in capsys.readouterr().err
    assert main(["design", "four-bar", "--dim", "wheel=1:2:1", "--scheduler", "inline", "--out", str(nc)]) == 2
    best = tmp_path / "best.yaml"
    hist = tmp_path / "h.nc"
    argv = ["optimize", "four-bar", "--dim", "crank=10:40", "--dim", "coupler=30:90", "--objective",
            "min_transmission", "--maxiter", "1", "--popsize", "2", "--input", "A=-180:180:10", "--scheduler",
            "inline", "--out", str(best), "--history", str(hist), "--json", "--no-progress"]
    assert main(argv) == 0
    result = json.loads(capsys.readouterr().out)
    measured = four_bar_arcs(load_file(best))
    assert measured is not None
    assert math.degrees(measured[1]) == pytest.approx(result["best"]["crank"], abs=1e-9)
    import xarray as xr

    with xr.open_dataset(hist) as h:
        assert float(h["objective"].max()) == pytest.approx(result["objective"])
    assert main([*argv[:-3], "--json"]) == 2  # the file exists: --force to overwrite
    assert main(["optimize", "four-bar", "--dim", "crank=10:40", "--objective", "speed", "--out",
                 str(tmp_path / "x.yaml")]) == 2


def gosselin_angeles_condition(path: Path) -> float:
    """The condition number of a 3-RRR's J = A^-1 B at the file's pose, from the axes:
    A omega = B thetadot with rows (w_i x v_i) of A and B = diag((u_i x w_i) . v_i), u_i the
    base axis, w_i the middle axis and v_i the platform axis of leg i."""
    mech = load_file(path)
    ax = {j.name: np.array(j.axis) for j in mech.joints}
    a = np.array([np.cross(ax[f"B{i}"], ax[f"C{i}"]) for i in (1, 2, 3)])
    b = np.diag([np.dot(np.cross(ax[f"A{i}"], ax[f"B{i}"]), ax[f"C{i}"]) for i in (1, 2, 3)])
    return float(np.linalg.cond(np.linalg.solve(a, b)))


def test_conditioning_reaches_the_agile_eye(tmp_path: Path) -> None:
    # the Agile Eye's cones, twist and working mode held; its 90-degree arcs inside the box
    prob = do.problem("3-rrr", ["proximal=60:120", "distal=60:120"], ["platform_twist=-120", "branch=-1"],
                      "conditioning")
    result = do.optimize(prob, seed=0, maxiter=40, popsize=8, scheduler="inline")
    s = result.summary()
    out = tmp_path / "eye.yaml"
    out.write_text(do.best_file(prob, result), encoding="utf-8")
    kappa = gosselin_angeles_condition(out)
    assert kappa == pytest.approx(1.0 / s["objective"], rel=1e-9)
    # the Agile Eye itself is isotropic at home (orthogonal axes), and the optimum as well
    from spherikin import families

    eye = tmp_path / "agile.yaml"
    eye.write_text(families.dump_text(families.agile_eye()), encoding="utf-8")
    assert gosselin_angeles_condition(eye) == pytest.approx(1.0, abs=1e-12)
    assert kappa == pytest.approx(1.0, abs=1e-6)
    assert abs(s["best"]["proximal"] - 90.0) < 0.5


def test_the_history_figure_draws_the_best_so_far(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from spherikin.plot import dataset_figure

    prob = _box("min_transmission", ("full_turn",))
    result = do.optimize(prob, seed=2, maxiter=2, popsize=3, scheduler="inline")
    ds = do.history_dataset(prob, result)
    fig = dataset_figure(ds)
    ax = fig.axes[0]
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == "best so far"]
    y = np.asarray(line.get_ydata(), float)
    assert np.all(np.diff(y) >= 0)
    assert y[-1] == pytest.approx(-min(result.scores))  # the optimum, feasible: minus its score
    assert ax.get_ylabel() == "min_transmission (degrees)"


def test_a_change_point_has_no_full_turn() -> None:
    # ground 60, crank 40, coupler 55, rocker 45: s + l = 100 = p + q; at the folded pose
    # (crank angle 180: B-D = 100 = coupler + rocker) the four axes lie on one great circle
    spec, mech = dd.family_spec("four-bar", ["crank=35:40:5"], None, inputs=SWEEP)
    ds = dd.run_family_design(spec, mech, None, scheduler="inline")
    assert independent_class((GROUND, 40.0, 55.0, 45.0))[1] == 0.0  # s + l - p - q
    assert independent_class((GROUND, 35.0, 55.0, 45.0))[0] == str(ds["grashof_class"].values[0])
    assert str(ds["grashof_class"].values[1]) == "change point"
    assert not ds["full_turn"].values[1, 0]
    assert ds["full_turn"].values[0, 0] == crank_turns((GROUND, 35.0, 55.0, 45.0))


def test_one_located_type_ii_pose_is_no_full_turn(monkeypatch: pytest.MonkeyPatch) -> None:
    # a single type II pose in a turn leaves an open interval of 360 degrees: widest_free_ii
    # is 360, yet the input does not turn through it (as at a change point located as one
    # type III pose); the sweep is the real one with that pose added to what it located
    spec, _ = dd.family_spec("four-bar", ["crank=20:20:1"], None, inputs=SWEEP)
    real = dd.swept_range

    def with_one_more(mech, axis, tol):  # type: ignore[no-untyped-def]
        r, axes = real(mech, axis, tol)
        return {**r, "singular_ii_count": r["singular_ii_count"] + 1}, axes

    before = dd.evaluate(spec, (20.0,))
    assert before["full_turn_A"] and before["widest_free_ii_A"] == 360.0
    monkeypatch.setattr(dd, "swept_range", with_one_more)
    after = dd.evaluate(spec, (20.0,))
    assert after["widest_free_ii_A"] == 360.0 and not after["full_turn_A"]
