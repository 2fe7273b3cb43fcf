"""Design sweeps on dask.distributed, and resume."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr

from spherikin import designs as dz
from spherikin.cli import main
from spherikin.spec import builtin_names, load_mechanism
from test_sweep import four_bar_dead_centres


def _spec(mech, step: float = 4.0) -> dz.DesignSpec:
    return dz.DesignSpec(
        (dz.parse_parameter("D.polar=50:66:8", mech), dz.parse_parameter("C.azimuth=30:40:10", mech)),
        dz.default_inputs(mech, step=step),
    )


def test_local_cluster_equals_in_process():
    from distributed import Client, LocalCluster

    mech = load_mechanism("four-bar")
    spec = _spec(mech)
    inline = dz.run_design(mech, spec, scheduler="inline")
    with LocalCluster(n_workers=2, processes=False, threads_per_worker=1, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        distributed = dz.run_design(mech, spec, scheduler=client, chunk=2)
    xr.testing.assert_identical(inline, distributed)
    assert bool(inline["computed"].values.all())


def test_free_ranges_equal_closed_form_dead_centres():
    """Each design's singularity-free interval of the crank is bounded by its nearest
    singular poses, which the spherical law of cosines gives (test_sweep)."""
    mech = load_mechanism("four-bar")
    spec = _spec(mech)
    ds = dz.run_design(mech, spec, scheduler="inline")
    for values in dz.design_grid(spec):
        design = mech.with_axes(dz.design_axes(mech, spec.parameters, values))
        truth = four_bar_dead_centres(design)
        singular = [((t + math.pi) % (2 * math.pi)) - math.pi for kind in ("I", "II") for t in truth[kind]]
        where = {p.name: v for p, v in zip(spec.parameters, values)}
        row = ds.sel(where)
        lower, upper = math.radians(float(row["free_lower_A"])), math.radians(float(row["free_upper_A"]))
        below = [s for s in singular if s <= 0]
        above = [s for s in singular if s >= 0]
        expect_lower = max(below) if below else -math.pi
        expect_upper = min(above) if above else math.pi
        assert abs(lower - expect_lower) < 1e-10, where
        assert abs(upper - expect_upper) < 1e-10, where
        assert bool(row["full_turn_A"]) == (not singular)
        assert abs(float(row["free_range_A"]) - math.degrees(upper - lower)) < 1e-9


def test_design_axes_change_only_the_parameters():
    mech = load_mechanism("four-bar")
    params = (dz.parse_parameter("B.polar=10:20:5", mech), dz.parse_parameter("B.azimuth=0:10:5", mech))
    axes = dz.design_axes(mech, params, (15.0, 5.0))
    k = mech.joint_index["B"]
    expected = [math.sin(math.radians(15)) * math.cos(math.radians(5)),
                math.sin(math.radians(15)) * math.sin(math.radians(5)), math.cos(math.radians(15))]
    np.testing.assert_allclose(axes[k], expected, atol=1e-15)
    others = [i for i in range(len(mech.joints)) if i != k]
    np.testing.assert_array_equal(axes[others], mech.axes[others])


def test_interrupted_design_sweep_resumes(tmp_path):
    mech = load_mechanism("four-bar")
    spec = _spec(mech, step=6.0)
    full, part = tmp_path / "full.nc", tmp_path / "part.nc"
    dz.run_design(mech, spec, full, scheduler="inline", chunk=1)

    def stop(done, total):
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        dz.run_design(mech, spec, part, scheduler="inline", chunk=1, progress=stop)
    with xr.open_dataset(part) as ds:
        assert int(ds.attrs["complete"]) == 0
        assert int(ds["computed"].values.sum()) == 2
    dz.run_design(mech, spec, part, scheduler="inline", chunk=1, resume=True)
    with xr.open_dataset(part) as a, xr.open_dataset(full) as b:
        xr.testing.assert_identical(a.load(), b.load())


def test_design_command(tmp_path, capsys):
    out = tmp_path / "d.nc"
    args = ["design", "four-bar", "--param", "D.polar=50:60:10", "--input", "A=-180:180:10",
            "--scheduler", "inline", "--out", str(out), "--json"]
    assert main(args) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["designs"] == 2 and summary["computed"] == 2
    with xr.open_dataset(out) as ds:
        assert ds["D.polar"].attrs["units"] == "deg"
        assert "free_range_A" in ds


@pytest.mark.parametrize("name", builtin_names())
def test_design_command_on_every_builtin(tmp_path, name, capsys):
    mech = load_mechanism(name)
    joint = mech.joints[2].name
    args = ["design", name, "--param", f"{joint}.polar=40:50:10", "--scheduler", "inline", "--out",
            str(tmp_path / "d.nc"), "--json"]
    for n in mech.inputs:
        args += ["--input", f"{n}=-40:40:20"]
    assert main(args) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["computed"] == 2 and summary["complete"]
    with xr.open_dataset(tmp_path / "d.nc") as ds:
        for n in mech.inputs:
            assert np.all(ds[f"free_lower_{n}"].values <= 0) and np.all(ds[f"free_upper_{n}"].values >= 0)


@pytest.mark.parametrize("param, match", [
    ("D=50:60:5", "JOINT.polar"),
    ("Q.polar=50:60:5", "not a joint"),
    ("D.tilt=50:60:5", ".polar or .azimuth"),
    ("D.polar=60:50:5", "START <= STOP"),
    ("D.polar=a:b:c", "numbers of degrees"),
])
def test_bad_design_parameters_exit_2(param, match, capsys):
    assert main(["design", "four-bar", "--param", param, "--scheduler", "inline"]) == 2
    assert match in capsys.readouterr().err


def test_design_needs_a_parameter_and_a_range_containing_zero(capsys):
    assert main(["design", "four-bar", "--scheduler", "inline"]) == 2
    assert "--param" in capsys.readouterr().err
    assert main(["design", "four-bar", "-p", "D.polar=50:60:10", "-i", "A=10:20:5", "--scheduler", "inline"]) == 2
    assert "contain 0" in capsys.readouterr().err


def test_parameter_angles_are_bounded():
    from spherikin.designs import parse_parameter
    from spherikin.errors import InputError
    from spherikin.spec import load_mechanism

    mech = load_mechanism("four-bar")
    with pytest.raises(InputError, match=r"'B\.polar=1e300:1e300:1': expected angles within \+-360 degrees") as err:
        parse_parameter("B.polar=1e300:1e300:1", mech)
    assert err.value.argument == "parameters"
    assert parse_parameter("B.polar=10:20:5", mech).axis.start == 10.0


def test_an_unreachable_scheduler_leaves_no_design_file(tmp_path, monkeypatch):
    from spherikin.errors import InputError
    from spherikin.sweeps import runner

    def unreachable(scheduler):
        raise InputError("cannot connect", "scheduler", value=scheduler)

    monkeypatch.setattr(runner, "dask_client", unreachable)
    mech = load_mechanism("four-bar")
    spec = _spec(mech, step=10.0)
    with pytest.raises(InputError, match="cannot connect"):
        dz.run_design(mech, spec, tmp_path / "d.nc", scheduler="tcp://nowhere:1")
    assert list(tmp_path.iterdir()) == []
