"""Sweeps and maps streamed to NetCDF chunk by chunk equal the unchunked computation."""

from __future__ import annotations

import math

import numpy as np
import pytest

xr = pytest.importorskip("xarray")

from spherikin import sweeps as sw
from spherikin.backends import analyze_poses
from spherikin.kinematics.angles import pose_angles
from spherikin.spec import load_mechanism


@pytest.mark.parametrize(("name", "ranges"), [
    ("four-bar", {"A": (0, 360, 0.5)}),
    ("shaper", {"A": (-180, 180, 1)}),
    ("5r", {"A1": (-40, 40, 2), "A2": (-40, 40, 2)}),
])
def test_chunked_streamed_results_equal_one_chunk(tmp_path, name, ranges):
    mech = load_mechanism(name)
    spec = sw.spec_from_ranges(ranges, points=[(mech.links[-1], (1.0, 0.2, 0.1))])
    one = sw.run(mech, spec, tmp_path / "one.nc", chunk_points=10**9).load()
    many = sw.run(mech, spec, tmp_path / "many.nc", chunk_points=37).load()
    # the whole Dataset: every variable, coordinate and attribute
    xr.testing.assert_identical(one, many)


def test_streamed_grid_equals_the_batched_analysis_of_the_same_poses(tmp_path):
    mech = load_mechanism("four-bar")
    spec = sw.spec_from_ranges({"A": (-90, 90, 3)})
    ds = sw.run(mech, spec, tmp_path / "s.nc", chunk_points=7).load()
    poser = sw.Poser(mech)
    axes, _ = poser.poses(np.radians(ds["A"].values)[:, None])
    ref = analyze_poses(mech, axes, spec.tol)
    np.testing.assert_array_equal(ds["type"].values, ref["type"])
    np.testing.assert_allclose(ds["ratio"].values, ref["ratio"], rtol=0, atol=1e-13)
    ang = pose_angles(mech, axes)
    np.testing.assert_allclose(ds["angle_C"].values, np.degrees(ang.absolute[:, 2]), atol=1e-11)


def test_streamed_sweep_locates_the_closed_form_dead_centres(tmp_path):
    # the crank of the four-bar turns fully; its input dead centres (type I) are where
    # crank and coupler align: the arc A-C equals crank + coupler or |crank - coupler|
    mech = load_mechanism("four-bar")
    ds = sw.run(mech, sw.spec_from_ranges({"A": (0, 360, 0.25)}), tmp_path / "s.nc", chunk_points=101)
    found = ds["singular_A"].values
    assert len(found) == 2
    ax = {j.name: np.asarray(j.axis) for j in mech.joints}
    crank = math.acos(ax["A"] @ ax["B"])
    coupler = math.acos(ax["B"] @ ax["C"])
    for deg in found:
        r = sw.Poser(mech).pose(np.array([math.radians(float(deg))]))
        assert r is not None
        j = {n: r[i] for i, n in enumerate(mech.joint_index)}
        ac = math.acos(float(np.clip(j["A"] @ j["C"], -1, 1)))
        assert min(abs(ac - (crank + coupler)), abs(ac - abs(crank - coupler))) < 1e-10


def test_interrupted_streamed_map_resumes_to_an_identical_file(tmp_path):
    mech = load_mechanism("5r")
    spec = sw.spec_from_ranges({"A1": (-50, 50, 2), "A2": (-50, 50, 2)})
    full, part = tmp_path / "full.nc", tmp_path / "part.nc"
    sw.run(mech, spec, full, chunk_points=51 * 5)
    calls = {"n": 0}

    def stop(stage: str, done: int, total: int) -> None:
        if stage == "poses" and done >= total // 2:
            calls["n"] += 1
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sw.run(mech, spec, part, chunk_points=51 * 5, progress=stop)
    with xr.open_dataset(part) as ds:
        assert int(ds.attrs["complete"]) == 0
        assert 0 < int(ds["computed"].values.sum()) < ds["computed"].size
        assert int(ds["type"].values[~ds["computed"].values].max()) == -1  # not computed: filled
    sw.run(mech, spec, part, chunk_points=51 * 5, resume=True)
    with xr.open_dataset(part) as a, xr.open_dataset(full) as b:
        xr.testing.assert_identical(a.load(), b.load())


def test_open_dataset_is_lazy(tmp_path):
    mech = load_mechanism("four-bar")
    sw.run(mech, sw.spec_from_ranges({"A": (0, 360, 1)}), tmp_path / "s.nc", chunk_points=64)
    ds = sw.open_dataset(tmp_path / "s.nc", lazy=True)
    assert ds["ratio"].chunks is not None  # dask, in the file's chunks
    assert ds["ratio"].chunks[0][0] == 64
    eager = sw.open_dataset(tmp_path / "s.nc")
    assert sw.summarize(ds) == sw.summarize(eager)


@pytest.mark.parametrize(("name", "ranges"), [("four-bar", {"A": (0, 360, 2)}),
                                              ("5r", {"A1": (-40, 40, 4), "A2": (-40, 40, 4)})])
def test_local_cluster_equals_in_process(tmp_path, name, ranges):
    distributed = pytest.importorskip("distributed")
    mech = load_mechanism(name)
    spec = sw.spec_from_ranges(ranges)
    here = sw.run(mech, spec, tmp_path / "here.nc", chunk_points=40).load()
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None,
                                  processes=True) as cluster, distributed.Client(cluster) as client:
        there = sw.run(mech, spec, tmp_path / "there.nc", chunk_points=40, scheduler=client).load()
    xr.testing.assert_identical(here, there)
