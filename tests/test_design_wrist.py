"""A wrist's workspace measures per design (``free_tilt``, ``gci``) and the objectives of them.

Each design's values are checked against ``spherikin.workspace_map`` run separately on the
mechanism made by the family's own function at the same grid, and the Agile Eye's against
its known values: the GCI by quadrature of the workspace tests (0.4104 over the hemisphere)
and the first singularity at torsion 0, a tilt of acos(-1/5).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("xarray")
pytest.importorskip("distributed")

import spherikin
from spherikin import design_dims as dd
from spherikin import design_opt as do
from spherikin import families
from spherikin.cli import main
from spherikin.design_range import is_wrist, wrist_grid
from spherikin.spec import load_file, mechanism_from_dict
from spherikin.workspace import summarize_workspace

GRID = (90.0, 3.0, 10.0)
CONE = math.degrees(math.acos(1 / math.sqrt(3)))
NO_SWEEP = ["A1=0:0:1", "A2=0:0:1", "A3=0:0:1"]


def separately(data, grid=GRID) -> dict:
    """The file mode's largest free tilt and GCI by spherikin.workspace_map over every mode
    (`data`: a mechanism or its file form)."""
    mech = data if isinstance(data, spherikin.Mechanism) else mechanism_from_dict(data)
    ds = spherikin.workspace_map(mech, tilt=(0.0, grid[0], grid[1]), azimuth=(-180.0, 180.0, grid[2]),
                                 torsion=0.0, degrees=True)
    (home,) = [m for m in summarize_workspace(ds)["modes"] if m["home"]]
    return home


def spec(grid=GRID, **fixed: float) -> dd.FamilySpec:
    return dd.FamilySpec("3-rrr", (), dict(fixed), (), wrist=grid)


@pytest.mark.parametrize(("twist", "branch", "proximal"), [(60.0, 1, 90.0), (-120.0, -1, 90.0), (-100.0, -1, 75.0)])
def test_the_design_values_are_the_workspace_maps(twist, branch, proximal):
    row = dd.evaluate(spec(platform_twist=twist, branch=branch, proximal=proximal), ())
    assert row["valid"]
    own = separately(families.three_rrr(math.radians(proximal), math.pi / 2, math.radians(CONE),
                                        math.radians(CONE), math.radians(twist), branch=branch))
    assert row["gci"] == pytest.approx(own["gci"], rel=1e-12)
    assert row["free_tilt"] == pytest.approx(own["largest_free_tilt"], rel=1e-12)
    assert row["free_tilt_lower_bound"] is own["largest_free_tilt_lower_bound"]
    assert 0.0 < row["gci"] < 1.0


def test_the_agile_eye_gci_and_free_tilt():
    values = {"platform_twist": -120.0, "branch": -1}
    mech, _ = dd.build("3-rrr", values)
    eye = mechanism_from_dict(families.agile_eye())
    assert np.allclose(mech.axes, eye.axes, atol=1e-12)
    row = dd.evaluate(spec(**values), ())
    # the area-weighted quadrature of the workspace tests over the hemisphere: 0.4104
    assert row["gci"] == pytest.approx(0.4104, abs=3e-3)
    assert row["free_tilt"] == pytest.approx(90.0) and row["free_tilt_lower_bound"] is True
    longer = dd.evaluate(spec((120.0, 3.0, 10.0), **values), ())
    assert longer["free_tilt"] == pytest.approx(math.degrees(math.acos(-1 / 5)), abs=1e-6)
    assert longer["free_tilt_lower_bound"] is False


def test_a_wrist_by_its_structure():
    assert is_wrist(dd.build("3-rrr", {})[0]) and is_wrist(spherikin.load_mechanism("3-rrp"))
    assert not is_wrist(dd.build("four-bar", {})[0]) and not is_wrist(dd.build("5r", {})[0])
    assert wrist_grid(None) == GRID and wrist_grid("60:5:20") == (60.0, 5.0, 20.0)
    for bad in ("90:3", "0:3:10", "90:-3:10", "a:b:c"):
        with pytest.raises(spherikin.InputError, match="wrist_grid"):
            wrist_grid(bad)
    with pytest.raises(spherikin.InputError, match="not a wrist"):
        do.problem("four-bar", {"crank": (10, 40)}, objective="gci")
    with pytest.raises(spherikin.InputError, match="not a wrist"):
        dd.family_spec("four-bar", ["crank=10:20:10"], wrist=GRID)


def test_optimising_the_gci_beats_the_default(tmp_path, capsys):
    best, hist = tmp_path / "best.yaml", tmp_path / "h.nc"
    argv = ["optimize", "3-rrr", "--dim", "platform-twist=-180:180", "--set", "branch=-1", "--objective", "gci",
            "--maxiter", "2", "--popsize", "4", "--seed", "1", "--scheduler", "inline", "--out", str(best),
            "--history", str(hist), "--json", "--no-progress"]
    assert main(argv) == 0
    result = json.loads(capsys.readouterr().out)
    default = dd.evaluate(spec(branch=-1), ())["gci"]
    assert result["objective"] > default + 0.05
    # the best file, mapped on its own, has the reported GCI
    own = separately(load_file(best))
    assert own["gci"] == pytest.approx(result["objective"], rel=1e-9)
    import xarray as xr

    with xr.open_dataset(hist) as h:
        assert float(np.nanmax(h["gci"].values)) == pytest.approx(result["objective"])
        assert h.attrs["wrist_grid"] == "90:3:10"
    assert main(["optimize", "four-bar", "--dim", "crank=10:40", "--objective", "gci", "--scheduler", "inline",
                 "--out", str(tmp_path / "x.yaml"), "--no-progress"]) == 2
    assert main(["optimize", "3-rrr", "--dim", "proximal=60:90", "--objective", "gci", "--wrist-grid", "9:3",
                 "--out", str(tmp_path / "y.yaml"), "--no-progress"]) == 2


def test_the_design_file_records_them(tmp_path, capsys):
    nc = tmp_path / "w.nc"
    argv = ["design", "3-rrr", "--dim", "platform-twist=-120:60:180", "--set", "branch=-1", "--wrist",
            "--wrist-grid", "60:5:20", "--scheduler", "inline", "--out", str(nc), "--json", "--no-progress"]
    for i in NO_SWEEP:
        argv += ["--input", i]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    import xarray as xr

    with xr.open_dataset(nc) as ds:
        assert ds.attrs["wrist_grid"] == "60:5:20"
        for k, twist in enumerate((-120.0, 60.0)):
            own = separately(families.three_rrr(math.pi / 2, math.pi / 2, math.radians(CONE), math.radians(CONE),
                                                math.radians(twist), branch=-1), (60.0, 5.0, 20.0))
            assert float(ds["gci"].values[k]) == pytest.approx(own["gci"], rel=1e-12)
            assert float(ds["free_tilt"].values[k]) == pytest.approx(own["largest_free_tilt"], rel=1e-12)
            assert bool(ds["free_tilt_lower_bound"].values[k]) is own["largest_free_tilt_lower_bound"]
        assert summary["gci"]["value"] == pytest.approx(float(np.nanmax(ds["gci"].values)))
    four = ["design", "four-bar", "--dim", "crank=10:20:10", "--wrist", "--scheduler", "inline",
            "--out", str(tmp_path / "f.nc"), "--no-progress"]
    assert main(four) == 2
    assert main(["design", "3-rrr", "--dim", "proximal=60:90:30", "--wrist-grid", "60:5:20", "--scheduler",
                 "inline", "--out", str(tmp_path / "g.nc"), "--no-progress"]) == 2


def test_the_twist_of_a_90_degree_3rrr_is_a_torsion_of_the_agile_eye():
    """With equal cones and 90-degree arcs the platform twist moves only the home pose: the
    design of twist t is the Agile Eye (twist -120) and its torsion-0 slice about home is
    the Agile Eye's slice at torsion t + 120. Its GCI there is larger than at torsion 0 on
    the default grid and on one fifteen times finer (tilt in 1, azimuth in 2 degrees), so the
    GCI optimum is not at -120."""
    eye = mechanism_from_dict(families.agile_eye())
    for twist in (-114.0, -126.0):
        row = dd.evaluate(spec(platform_twist=twist, branch=-1), ())
        ds = spherikin.workspace_map(eye, tilt=(0.0, GRID[0], GRID[1]), azimuth=(-180.0, 180.0, GRID[2]),
                                     torsion=twist + 120.0, degrees=True)
        (home,) = [m for m in summarize_workspace(ds)["modes"] if m["home"]]
        assert row["gci"] == pytest.approx(home["gci"], rel=1e-9)
    fine = (90.0, 1.0, 2.0)
    gci = {t: separately_at(eye, fine, t)["gci"] for t in (0.0, 6.0, -6.0)}
    assert gci[6.0] > gci[0.0] + 2e-3 and gci[-6.0] < gci[0.0]  # no symmetry in torsion: the legs have a hand
    assert dd.evaluate(spec(platform_twist=-114.0, branch=-1), ())["gci"] > dd.evaluate(
        spec(platform_twist=-120.0, branch=-1), ())["gci"] + 2e-3


def separately_at(mech, grid, torsion: float) -> dict:
    ds = spherikin.workspace_map(mech, tilt=(0.0, grid[0], grid[1]), azimuth=(-180.0, 180.0, grid[2]),
                                 torsion=torsion, degrees=True)
    (home,) = [m for m in summarize_workspace(ds)["modes"] if m["home"]]
    return home


def test_the_gci_optimum_of_the_twist_is_that_of_a_bounded_scalar_search():
    from scipy.optimize import minimize_scalar

    grid = (90.0, 6.0, 20.0)
    prob = do.problem("3-rrr", ["platform_twist=-130:-100"], ["branch=-1"], "gci", wrist_grid=grid)
    result = do.optimize(prob, seed=0, maxiter=5, popsize=4, scheduler="inline")
    other = minimize_scalar(lambda t: -dd.evaluate(spec(grid, platform_twist=float(t), branch=-1), ())["gci"],
                            bounds=(-130.0, -100.0), method="bounded", options={"xatol": 0.05})
    s = result.summary()
    assert abs(s["best"]["platform_twist"] - other.x) < 1.0
    assert s["objective"] == pytest.approx(-other.fun, abs=2e-4)
    assert s["objective"] > dd.evaluate(spec(grid, platform_twist=-120.0, branch=-1), ())["gci"]
