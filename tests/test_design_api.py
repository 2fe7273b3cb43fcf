"""The Python API's wrist options (``spherikin.design(..., wrist=True, wrist_grid=...)``,
``spherikin.optimize(..., objective="gci" or "free_tilt", wrist_grid=...)``) against the
command line's ``--wrist``, ``--wrist-grid`` and ``--objective``: the same designs, the same
values, the same optimum and history; radians by default, degrees with ``degrees=True``.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("xarray")
pytest.importorskip("distributed")

import xarray as xr

import spherikin
from spherikin.cli import main

NO_SWEEP = {"A1": (0, 0, 1), "A2": (0, 0, 1), "A3": (0, 0, 1)}
GRID = (60.0, 5.0, 20.0)
WRIST_VARS = ("free_tilt", "free_tilt_lower_bound", "gci", "valid", "inverse_condition")


def _cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_design_with_wrist_is_the_command_line(tmp_path, capsys):
    nc = tmp_path / "w.nc"
    argv = ["design", "3-rrr", "--dim", "platform-twist=-130:-110:10", "--set", "branch=-1", "--wrist", "--wrist-grid",
            "60:5:20", "--scheduler", "inline", "--out", str(nc), "--json", "--no-progress"]
    for name, (a, b, c) in NO_SWEEP.items():
        argv += ["--input", f"{name}={a}:{b}:{c}"]
    _cli(argv, capsys)
    ds = spherikin.design("3-rrr", dims={"platform_twist": (-130, -110, 10)}, fixed={"branch": -1}, inputs=NO_SWEEP,
                          degrees=True, wrist=True, wrist_grid=GRID)
    rad = spherikin.design("3-rrr", dims={"platform_twist": tuple(math.radians(v) for v in (-130, -110, 10))},
                           fixed={"branch": -1}, inputs={k: (0.0, 0.0, 0.01) for k in NO_SWEEP}, wrist=True,
                           wrist_grid=tuple(math.radians(v) for v in GRID))
    with xr.open_dataset(nc) as cli:
        assert cli.attrs["wrist_grid"] == ds.attrs["wrist_grid"] == rad.attrs["wrist_grid"] == "60:5:20"
        assert np.allclose(cli["platform_twist"].values, [-130.0, -120.0, -110.0])
        for var in WRIST_VARS:
            np.testing.assert_array_equal(ds[var].values, cli[var].values)
            np.testing.assert_allclose(rad[var].values.astype(float), cli[var].values.astype(float), rtol=1e-9)
        assert np.isfinite(cli["gci"].values).all()
    # the default grid is the command line's default (90:3:10)
    one = spherikin.design("3-rrr", dims={"platform_twist": (-120, -120, 1)}, fixed={"branch": -1}, inputs=NO_SWEEP,
                           degrees=True, wrist=True)
    assert one.attrs["wrist_grid"] == "90:3:10"


def test_optimize_gci_is_the_command_line(tmp_path, capsys):
    hist = tmp_path / "h.nc"
    argv = ["optimize", "3-rrr", "--dim", "platform-twist=-130:-100", "--set", "branch=-1", "--objective", "gci",
            "--wrist-grid", "60:5:20", "--seed", "3", "--maxiter", "1", "--popsize", "3", "--scheduler", "inline",
            "--out", str(tmp_path / "cli.yaml"), "--history", str(hist), "--json", "--no-progress"]
    cli = _cli(argv, capsys)
    out = tmp_path / "api.yaml"
    result = spherikin.optimize("3-rrr", {"platform_twist": (-130, -100)}, fixed={"branch": -1}, objective="gci",
                                wrist_grid=GRID, degrees=True, seed=3, maxiter=1, popsize=3, out=out)
    s = result.summary()
    assert s["best"] == cli["best"] and s["objective"] == cli["objective"]
    assert s["evaluations"] == cli["evaluations"] and s["objective"] is not None
    assert out.read_text() == (tmp_path / "cli.yaml").read_text()
    with xr.open_dataset(hist) as h:
        np.testing.assert_array_equal(h["platform_twist"].values, [p[0] for p in result.points])
        np.testing.assert_array_equal(h["gci"].values, [r["gci"] for r in result.rows])
        np.testing.assert_array_equal(h["free_tilt"].values, [r["free_tilt"] for r in result.rows])
    # radians: the same search (the bounds and grid converted)
    rad = spherikin.optimize("3-rrr", {"platform_twist": tuple(math.radians(v) for v in (-130, -100))},
                             fixed={"branch": -1}, objective="gci", wrist_grid=tuple(math.radians(v) for v in GRID),
                             seed=3, maxiter=1, popsize=3)
    assert rad.best["platform_twist"] == pytest.approx(cli["best"]["platform_twist"], rel=1e-9)
    assert rad.summary()["objective"] == pytest.approx(cli["objective"], rel=1e-9)


def test_optimize_free_tilt_is_the_command_line(tmp_path, capsys):
    argv = ["optimize", "3-rrr", "--dim", "proximal=60:90", "--set", "branch=-1", "--set", "platform-twist=-120",
            "--objective", "free_tilt", "--wrist-grid", "90:10:30", "--seed", "0", "--maxiter", "1", "--popsize", "2",
            "--scheduler", "inline", "--out", str(tmp_path / "cli.yaml"), "--json", "--no-progress"]
    cli = _cli(argv, capsys)
    result = spherikin.optimize("3-rrr", {"proximal": (60, 90)}, fixed={"branch": -1, "platform_twist": -120},
                                objective="free_tilt", wrist_grid=(90, 10, 30), degrees=True, seed=0, maxiter=1,
                                popsize=2)
    assert result.summary()["best"] == cli["best"] and result.summary()["objective"] == cli["objective"]
    assert 0.0 < cli["objective"] <= 90.0


def test_wrist_arguments_are_checked():
    with pytest.raises(spherikin.InputError, match="wrist_grid"):
        spherikin.design("3-rrr", dims={"proximal": (60, 90, 30)}, degrees=True, wrist_grid=GRID)
    with pytest.raises(spherikin.InputError, match="^wrist: .*dims"):
        spherikin.design(spherikin.load_mechanism("3-rrr"), {"B1.polar": (0, 1, 1)}, wrist=True)
    with pytest.raises(spherikin.InputError, match="not a wrist"):
        spherikin.design("four-bar", dims={"crank": (10, 20, 10)}, degrees=True, wrist=True)
    for bad in ((90, 3), (0, 3, 10), (90, -3, 10), "90:3:10", (90, "a", 10)):
        with pytest.raises(spherikin.InputError, match="wrist_grid"):
            spherikin.design("3-rrr", dims={"proximal": (60, 90, 30)}, degrees=True, wrist=True, wrist_grid=bad)
    with pytest.raises(spherikin.InputError, match="wrist_grid"):
        spherikin.optimize("3-rrr", {"proximal": (60, 90)}, objective="conditioning", wrist_grid=GRID, degrees=True)
    with pytest.raises(spherikin.InputError, match="not a wrist"):
        spherikin.optimize("four-bar", {"crank": (10, 40)}, objective="gci", degrees=True)
