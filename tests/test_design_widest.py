"""The design file's widest_free_ii and widest_free: the widest type II-free and
singularity-free intervals of each input's swept range.

Independent truths: hand-computed intervals of made-up sweeps; for four-bars, the
closed-form singular poses (spherical law of cosines, ``test_sweep``) and, separately,
the poses a plain ``spherikin sweep`` of one design locates, each turned into arcs of the
circle of the crank angle, an arc counted where the mechanism assembles at its middle
(the arc B-D against the coupler and rocker arcs, B turned about A by Rodrigues' formula
written here).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from spherikin import designs as dz
from spherikin.cli import main
from spherikin.spec import load_mechanism, mechanism_as_dict
from spherikin.sweeps import ResumeError
from test_sweep import four_bar_dead_centres

DEG = math.pi / 180


# ---------------------------------------------------------------------- made-up sweeps
def _grid(step: float = 10.0) -> np.ndarray:
    return np.arange(-180.0, 180.0 + step / 2, step) * DEG


def _widest(assembled: np.ndarray, singular: list[tuple[float, str]], periodic: bool) -> tuple[float, float]:
    out = dz.widest_free(_grid(), assembled, [(v * DEG, t) for v, t in singular], periodic)
    return out["widest_free"] / DEG, out["widest_free_ii"] / DEG


ALL = np.ones(37, bool)


@pytest.mark.parametrize(("singular", "periodic", "free", "free_ii"), [
    ([], True, 360, 360),
    ([], False, 360, 360),
    # two type I poses: the output stops there, the input goes on
    ([(-90, "I"), (90, "I")], True, 180, 360),
    ([(-60, "I"), (60, "I")], True, 240, 360),   # 120 through the ends, +60 .. +180 .. -60
    ([(-60, "I"), (60, "I")], False, 120, 360),  # the ends are not the same pose: 3 x 120
    # a type II pose in an assembled turn cuts it once: the rest of the turn is one interval
    ([(30, "II")], True, 360, 360),
    ([(30, "II")], False, 210, 210),
    ([(-100, "II"), (20, "III"), (50, "I")], False, 130, 160),
])
def test_widest_intervals_of_an_assembled_sweep(singular: list[tuple[float, str]], periodic: bool, free: float,
                                                free_ii: float) -> None:
    got = _widest(ALL, singular, periodic)
    assert got == pytest.approx((free, free_ii), abs=1e-9)


def test_widest_intervals_end_at_the_dead_centres_of_an_unassembled_stretch() -> None:
    """Samples at 20..60 degrees do not assemble; the folds at 15 and 65 end the intervals."""
    theta = _grid() / DEG
    assembled = ~((theta >= 20 - 1e-9) & (theta <= 60 + 1e-9))
    folds = [(15.0, "II"), (65.0, "II")]
    # type II-free: 65 .. 180 .. -180 .. 15 through the ends, 360 - 50
    assert _widest(assembled, folds, True) == pytest.approx((310, 310), abs=1e-9)
    # not one turn: -180 .. 15 (195) and 65 .. 180 (115)
    assert _widest(assembled, folds, False) == pytest.approx((195, 195), abs=1e-9)
    # a type I pose at -100 splits -180 .. 15 into 80 and 115; through the ends 80 + 115
    assert _widest(assembled, [*folds, (-100.0, "I")], True) == pytest.approx((195, 310), abs=1e-9)
    # without a located fold the interval stops at the last assembled sample (10 and 70)
    assert _widest(assembled, [], True) == pytest.approx((300, 300), abs=1e-9)
    # nothing assembles
    assert _widest(np.zeros(37, bool), [], True) == (0.0, 0.0)


# ---------------------------------------------------------------------- four-bar designs
def _rotate(axis: np.ndarray, angle: float, v: np.ndarray) -> np.ndarray:
    """Rodrigues' rotation of v about the unit axis."""
    return (v * math.cos(angle) + np.cross(axis, v) * math.sin(angle)
            + axis * float(np.dot(axis, v)) * (1 - math.cos(angle)))


def _arc(p: np.ndarray, q: np.ndarray) -> float:
    return math.atan2(float(np.linalg.norm(np.cross(p, q))), float(np.dot(p, q)))


def _assembles(mech, offset_deg: float) -> bool:  # type: ignore[no-untyped-def]
    """The four-bar closes with the crank turned by `offset_deg`: |BC - CD| <= BD <= BC + CD."""
    ax = {j.name: np.array(j.axis) for j in mech.joints}
    a, b, c, d = ax["A"], ax["B"], ax["C"], ax["D"]
    coupler, rocker = _arc(b, c), _arc(c, d)
    bd = _arc(_rotate(a, offset_deg * DEG, b), d)
    return abs(coupler - rocker) - 1e-12 <= bd <= coupler + rocker + 1e-12


def _circular_widest(mech, cuts_deg: list[float]) -> float:  # type: ignore[no-untyped-def]
    """The longest arc of the circle between consecutive cuts where the four-bar assembles."""
    cuts = sorted(c % 360.0 for c in cuts_deg)
    if not cuts:
        return 360.0 if _assembles(mech, 0.0) else 0.0
    arcs = [(c, cuts[i + 1] if i + 1 < len(cuts) else cuts[0] + 360.0) for i, c in enumerate(cuts)]
    return max((hi - lo for lo, hi in arcs if _assembles(mech, (lo + hi) / 2)), default=0.0)


PARAMS = ("D.polar=20:120:50", "C.azimuth=0:60:60")  # Grashof cranks and non-Grashof ones


@pytest.fixture(scope="module")
def design_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[object, Path]:
    out = tmp_path_factory.mktemp("design") / "d.nc"
    args = ["design", "four-bar", "--scheduler", "inline", "--input", "A=-180:180:2", "--out", str(out), "--json"]
    for p in PARAMS:
        args += ["--param", p]
    assert main(args) == 0
    with xr.open_dataset(out) as ds:
        return ds.load(), out


def test_widest_equals_the_closed_form_singular_poses(design_run: tuple[object, Path]) -> None:
    ds, _ = design_run
    mech = load_mechanism("four-bar")
    params = tuple(dz.parse_parameter(p, mech) for p in PARAMS)
    kinds = set()
    for values in dz.design_grid(dz.DesignSpec(params, ())):
        design = mech.with_axes(dz.design_axes(mech, params, values))
        truth = {k: [math.degrees(t) for t in v] for k, v in four_bar_dead_centres(design).items()}
        row = ds.sel({**{p.name: v for p, v in zip(params, values)}, "input": "A"})  # type: ignore[attr-defined]
        free_ii = _circular_widest(design, truth["II"])
        free = _circular_widest(design, truth["I"] + truth["II"])
        assert float(row["widest_free_ii"]) == pytest.approx(free_ii, abs=1e-8), values
        assert float(row["widest_free"]) == pytest.approx(free, abs=1e-8), values
        kinds.add((free_ii == 360.0, bool(truth["I"])))
    assert (True, True) in kinds and (False, True) in kinds, "cranks that turn fully and ones that do not"


def test_widest_equals_a_plain_sweep_of_one_design(design_run: tuple[object, Path], tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    ds, _ = design_run
    mech = load_mechanism("four-bar")
    params = tuple(dz.parse_parameter(p, mech) for p in PARAMS)
    capsys.readouterr()
    for values in [(20.0, 0.0), (120.0, 60.0), (70.0, 60.0)]:
        design = mech.with_axes(dz.design_axes(mech, params, values))
        file = tmp_path / "design.json"
        file.write_text(json.dumps(mechanism_as_dict(design)), encoding="utf-8")
        assert main(["sweep", str(file), "--input", "A=-180:180:2", "--out", str(tmp_path / "s.nc"), "--json"]) == 0
        located = json.loads(capsys.readouterr().out)["singular"]
        row = ds.sel({**{p.name: v for p, v in zip(params, values)}, "input": "A"})  # type: ignore[attr-defined]
        free_ii = _circular_widest(design, [s["A"] for s in located if s["type"] in ("II", "III")])
        free = _circular_widest(design, [s["A"] for s in located])
        assert float(row["widest_free_ii"]) == pytest.approx(free_ii, abs=1e-8), values
        assert float(row["widest_free"]) == pytest.approx(free, abs=1e-8), values
        assert float(row["widest_free"]) <= float(row["widest_free_ii"])
        assert float(row["free_range_A"]) <= float(row["widest_free"]) + 1e-9


def test_the_design_summary_gives_both_widest_intervals(design_run: tuple[object, Path],
                                                        capsys: pytest.CaptureFixture[str],
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    ds, out = design_run
    summary = dz.summarize_design(ds)
    for field in ("widest_free_ii", "widest_free"):
        values = ds[field].sel(input="A").values  # type: ignore[attr-defined]
        best = summary["best"]["A"][field]
        assert best["value"] == float(np.nanmax(values))
        where = {k: v for k, v in best["design"].items()}
        assert float(ds[field].sel({**where, "input": "A"})) == best["value"]  # type: ignore[attr-defined]
    assert ds["widest_free"].attrs["units"] == "deg"  # type: ignore[index]
    monkeypatch.setenv("COLUMNS", "80")
    args = ["design", "four-bar", "--scheduler", "inline", "--input", "A=-180:180:2", "--out", str(out), "--resume",
            "--no-progress"]
    for p in PARAMS:
        args += ["--param", p]
    assert main(args) == 0
    text = " ".join(capsys.readouterr().out.split())
    for field, what in (("widest_free_ii", "type II-free"), ("widest_free", "singularity-free")):
        value = summary["best"]["A"][field]["value"]
        assert f"widest {what} interval of A ({field}) │ {value:.6g} deg at" in text


def test_resume_refuses_a_file_without_the_widest_intervals(tmp_path: Path) -> None:
    mech = load_mechanism("four-bar")
    spec = dz.DesignSpec((dz.parse_parameter("D.polar=50:60:10", mech),), dz.default_inputs(mech, step=30.0))
    out = tmp_path / "d.nc"
    ds = dz.run_design(mech, spec, out, scheduler="inline", chunk=1)
    ds.drop_vars(["widest_free", "widest_free_ii"]).to_netcdf(out)
    with pytest.raises(ResumeError, match="widest_free"):
        dz.run_design(mech, spec, out, scheduler="inline", resume=True)
