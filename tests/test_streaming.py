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


@pytest.mark.parametrize(("name", "ranges"), [
    ("four-bar", {"A": (0, 360, 0.5)}),
    ("5r", {"A1": (-60, 60, 2), "A2": (-60, 60, 2)}),
    ("3-rrr", {"A1": (-20, 20, 4)}),
])
def test_the_summary_kept_while_writing_equals_the_one_computed_from_the_file(tmp_path, name, ranges):
    from spherikin.sweeps.compute import run_file

    mech = load_mechanism(name)
    spec = sw.spec_from_ranges(ranges)
    kept = run_file(mech, spec, tmp_path / "s.nc", chunk_points=97)
    kept.pop("branch_method")
    ds = sw.open_dataset(tmp_path / "s.nc")
    assert "summary" in ds.attrs
    assert sw.summarize(ds) == kept
    assert sw.summarize(ds, stored=False) == kept  # every count and extreme from the variables


def test_an_interrupted_file_summarises_what_it_computed(tmp_path):
    mech = load_mechanism("5r")
    spec = sw.spec_from_ranges({"A1": (-50, 50, 2), "A2": (-50, 50, 2)})

    def stop(stage: str, done: int, total: int) -> None:
        if stage == "poses" and done >= total // 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sw.run(mech, spec, tmp_path / "p.nc", chunk_points=51 * 4, progress=stop)
    ds = sw.open_dataset(tmp_path / "p.nc")
    stored = sw.summarize(ds)
    assert 0 < stored["computed"] < stored["samples"]
    assert stored == sw.summarize(ds, stored=False)


def test_resume_reads_the_chunks_done_and_computes_only_the_rest(tmp_path, monkeypatch):
    from spherikin.sweeps import compute

    mech = load_mechanism("four-bar")
    spec = sw.spec_from_ranges({"A": (0, 360, 0.5)})
    full, part = tmp_path / "full.nc", tmp_path / "part.nc"
    sw.run(mech, spec, full, chunk_points=100)
    seen: list[int] = []
    real = compute.chunk_variables

    def counted(mech, spec, poser, rows):
        seen.append(rows.start)
        return real(mech, spec, poser, rows)

    monkeypatch.setattr(compute, "chunk_variables", counted)

    def stop(stage: str, done: int, total: int) -> None:
        if stage == "poses" and done >= total // 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sw.run(mech, spec, part, chunk_points=100, progress=stop)
    first = list(seen)
    seen.clear()
    sw.run(mech, spec, part, chunk_points=100, resume=True)
    n_chunks = -(-spec.shape[0] // 100)
    assert sorted(first + seen) == [100 * k for k in range(n_chunks)]  # each chunk computed once
    with xr.open_dataset(part) as a, xr.open_dataset(full) as b:
        xr.testing.assert_identical(a.load(), b.load())
    seen.clear()
    sw.run(mech, spec, part, chunk_points=100, resume=True)  # complete: nothing computed, nothing changed
    assert seen == []
    with xr.open_dataset(part) as a, xr.open_dataset(full) as b:
        xr.testing.assert_identical(a.load(), b.load())


def test_resuming_a_complete_file_costs_a_small_part_of_a_run(tmp_path):
    # through run_file, the command line's path (the Dataset is not opened)
    import time

    from spherikin.sweeps.compute import run_file

    mech = load_mechanism("5r")
    spec = sw.spec_from_ranges({"A1": (-60, 60, 0.25), "A2": (-60, 60, 0.25)})
    run_file(mech, sw.spec_from_ranges({"A1": (-6, 6, 1), "A2": (-6, 6, 1)}), tmp_path / "warm.nc")
    begin = time.perf_counter()
    whole = run_file(mech, spec, tmp_path / "m.nc")
    fresh = time.perf_counter() - begin
    begin = time.perf_counter()
    again = run_file(mech, spec, tmp_path / "m.nc", resume=True)
    resumed = time.perf_counter() - begin
    assert again == whole
    assert resumed < 0.1 * fresh, (resumed, fresh)


def test_a_checkpoint_is_a_whole_file_of_what_was_computed(tmp_path):
    mech = load_mechanism("four-bar")
    spec = sw.spec_from_ranges({"A": (0, 360, 0.5)})
    out = tmp_path / "s.nc"
    looked: list[int] = []

    def look(stage: str, done: int, total: int) -> None:
        if stage == "poses" and 0 < done < total and out.exists():
            with xr.open_dataset(out) as ds:  # the checkpoint, while the run goes on
                assert int(ds.attrs["complete"]) == 0
                n = int(ds["computed"].values.sum())
                assert sw.summarize(ds)["computed"] == n
                assert int(ds["type"].values[~ds["computed"].values.astype(bool)].max(initial=-1)) == -1
                looked.append(n)

    sw.run(mech, spec, out, chunk_points=100, checkpoint_seconds=0.0, progress=look)
    assert looked and looked == sorted(looked) and looked[-1] > 0


def test_two_runs_on_one_file_are_refused(tmp_path):
    from spherikin.errors import InputError
    from spherikin.sweeps.stream import OutLock

    out = tmp_path / "s.nc"
    mech = load_mechanism("four-bar")
    with OutLock(out), pytest.raises(InputError, match="another run"):
        sw.run(mech, sw.spec_from_ranges({"A": (0, 10, 1)}), out)
    sw.run(mech, sw.spec_from_ranges({"A": (0, 10, 1)}), out)  # released
    assert not (tmp_path / "s.nc.lock").exists()


def test_a_full_disk_is_one_message_naming_the_file(tmp_path, monkeypatch):
    import errno

    from spherikin.errors import InputError
    from spherikin.sweeps import stream

    mech = load_mechanism("four-bar")
    real = stream.GridFile.write
    calls = {"n": 0}

    def full(self, rows, values):
        calls["n"] += 1
        if calls["n"] == 3:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(self, rows, values)

    monkeypatch.setattr(stream.GridFile, "write", full)
    out = tmp_path / "s.nc"
    with pytest.raises(InputError, match="No space left"):
        sw.run(mech, sw.spec_from_ranges({"A": (0, 360, 1)}), out, chunk_points=50)
    assert not list(tmp_path.glob("s.nc.part-*"))


def test_a_range_may_have_as_many_steps_as_a_sweep_has_samples():
    from spherikin.cli._app import MAX_RANGE_STEPS
    from spherikin.sweeps.grid import MAX_SAMPLES

    assert MAX_RANGE_STEPS == MAX_SAMPLES


def test_netcdf_failing_on_a_full_disk_at_creation_is_one_message(tmp_path, monkeypatch):
    # netCDF says only "HDF error" when the disk fills: the message says why
    import os as _os
    from types import SimpleNamespace

    from spherikin.errors import InputError
    from spherikin.sweeps import stream

    def hdf_error(self):
        raise RuntimeError("NetCDF: HDF error")

    monkeypatch.setattr(stream.GridFile, "_fill_unwritten", hdf_error)
    monkeypatch.setattr(_os, "statvfs", lambda path: SimpleNamespace(f_bavail=0, f_frsize=4096))
    with pytest.raises(InputError, match="No space left on device"):
        sw.run(load_mechanism("four-bar"), sw.spec_from_ranges({"A": (0, 10, 1)}), tmp_path / "s.nc")
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_an_unreachable_scheduler_is_refused_before_the_file_is_touched(tmp_path, monkeypatch):
    from spherikin.errors import InputError
    from spherikin.sweeps import runner

    def unreachable(scheduler):
        raise InputError("cannot connect", "scheduler", value=scheduler)

    monkeypatch.setattr(runner, "dask_client", unreachable)
    out = tmp_path / "s.nc"
    out.write_bytes(b"an earlier file")
    with pytest.raises(InputError, match="cannot connect"):
        sw.run(load_mechanism("four-bar"), sw.spec_from_ranges({"A": (0, 10, 1)}), out, scheduler="tcp://x:1")
    assert out.read_bytes() == b"an earlier file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.nc"]


def test_a_sweep_range_takes_more_steps_than_a_path():
    from spherikin.cli._app import MAX_PATH_STEPS, MAX_RANGE_STEPS, parse_input_ranges
    from spherikin.errors import InputError

    mech = load_mechanism("four-bar")
    item = [f"A=0:360:{360 / (2 * MAX_PATH_STEPS)!r}"]
    got = parse_input_ranges(item, mech, in_degrees=True, ascending=True, max_steps=MAX_RANGE_STEPS)
    assert got["A"][1] == 360.0
    with pytest.raises(InputError, match="more than 10,000,000 steps"):
        parse_input_ranges(item, mech, in_degrees=True, ascending=True)
