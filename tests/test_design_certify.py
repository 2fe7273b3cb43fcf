"""Certified design ranges (``spherikin design --certify``, ``optimize --certify``) and the
tie break of the widest-interval objectives.

Independent truths: a four-bar's closed-form type II poses (coupler and rocker aligned,
spherical law of cosines: ``test_sweep.four_bar_dead_centres``) turned into arcs of the
circle of the crank angle (``test_design_widest._circular_widest``), and the closed-form
reach of the dyad (``test_design_dims.crank_turns``). A proof can only be short of the
truth, never beyond it; and it is short only by the boxes next to each singular pose that
the paving could not prove (a few ``--min-width``).
"""

from __future__ import annotations

import json
import math
from itertools import product
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("xarray")
pytest.importorskip("flint")

from spherikin import design_dims as dd
from spherikin import design_opt as do
from spherikin import designs as dz
from spherikin.cli import main
from spherikin.spec import load_mechanism
from spherikin.sweeps import Axis
from test_design_dims import GROUND, crank_turns, independent_class
from test_design_widest import _circular_widest
from test_sweep import four_bar_dead_centres

WIDTH = 0.5
SWEEP = {"A": (-180.0, 180.0, 4.0)}


@pytest.fixture(scope="module")
def certified_grid():
    spec, mech = dd.family_spec("four-bar", ["crank=20:50:15", "coupler=35:75:20"], ["rocker=45"], inputs=SWEEP,
                                certify=WIDTH)
    return dd.run_family_design(spec, mech, None, scheduler="inline", chunk=4)


def test_the_certified_widest_interval_is_the_closed_form_truth_less_at_most_the_unproved_boxes(certified_grid):
    ds = certified_grid
    assert ds.attrs["certify_min_width"] == WIDTH
    kinds = set()
    for i, j in product(range(ds.sizes["crank"]), range(ds.sizes["coupler"])):
        if not ds["valid"].values[i, j]:
            continue
        arcs = (GROUND, float(ds.crank[i]), float(ds.coupler[j]), 45.0)
        kind, margin = independent_class(arcs)
        mech, _ = dd.build("four-bar", {"crank": arcs[1], "coupler": arcs[2], "rocker": 45.0})
        truth = _circular_widest(mech, [math.degrees(t) for t in four_bar_dead_centres(mech)["II"]])
        proved = float(ds["certified_widest_free_ii"].values[i, j, 0])
        sampled = float(ds["widest_free_ii"].values[i, j, 0])
        assert proved <= truth + 1e-9 and proved <= sampled + 1e-9, arcs
        full = bool(ds["certified_full_turn"].values[i, j, 0])
        if abs(margin) > 1e-6:  # away from a change point: short by the boxes about two poses at most
            assert proved >= truth - 4 * WIDTH, (arcs, proved, truth)
            assert full == crank_turns(arcs) == bool(ds["full_turn"].values[i, j, 0]), arcs
        else:  # the folded pose cannot be proved free: no full turn proved
            kind = "change point"
            assert not full and proved < 360.0
        assert str(ds["grashof_class"].values[i, j]) == kind
        assert full == (proved == 360.0)
        kinds.add((kind, full))
    assert {k for k, _ in kinds} >= {"crank-rocker", "change point", "triple-rocker"}, kinds


def test_the_periodic_join_counts_free_boxes_through_the_ends() -> None:
    # crank 50, coupler 40, rocker 45 from its file pose (input angle 90): the type II poses
    # at offsets of about 21 and 159 degrees bound the unassembled stretch between them, so
    # the type II-free arc runs from 159 through the sweep's ends (+-180) to 21
    mech, _ = dd.build("four-bar", {"crank": 50.0, "coupler": 40.0, "rocker": 45.0})
    poses = sorted(math.degrees(t) % 360.0 for t in four_bar_dead_centres(mech)["II"])
    assert len(poses) == 2 and 0.0 < poses[0] < 180.0 < poses[1] + 180.0
    truth = _circular_widest(mech, poses)
    assert truth == pytest.approx(360.0 - (poses[1] - poses[0]))
    got = dz.certified_widest(mech, Axis("A", -180.0, 180.0, 4.0), WIDTH)
    assert truth - 4 * WIDTH <= got["certified_widest_free_ii"] <= truth + 1e-9
    # the same range a degree short of a turn: its ends are not one pose, nothing joins
    # through them, and the longer piece alone is shorter than the joined arc
    short = dz.certified_widest(mech, Axis("A", -180.0, 179.0, 1.0), WIDTH)
    longer_piece = max(poses[0] + 180.0, 179.0 - poses[1])
    assert short["certified_widest_free_ii"] <= longer_piece + 1e-9 < truth - 4 * WIDTH
    assert not short["certified_full_turn"] and not got["certified_full_turn"]


def test_the_joint_axis_form_certifies_too(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import xarray as xr

    out = tmp_path / "d.nc"
    argv = ["design", "four-bar", "--param", "D.polar=20:120:50", "--input", "A=-180:180:4", "--certify",
            "--min-width", "1", "--scheduler", "inline", "--out", str(out), "--json", "--no-progress"]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    mech = load_mechanism("four-bar")
    params = (dz.parse_parameter("D.polar=20:120:50", mech),)
    with xr.open_dataset(out) as ds:
        assert ds.attrs["certify_min_width"] == 1.0
        for k, values in enumerate(dz.design_grid(dz.DesignSpec(params, ()))):
            design = mech.with_axes(dz.design_axes(mech, params, values))
            truth = _circular_widest(design, [math.degrees(t) for t in four_bar_dead_centres(design)["II"]])
            proved = float(ds["certified_widest_free_ii"].values[k, 0])
            assert truth - 4.0 <= proved <= truth + 1e-9, values
        best = summary["best"]["A"]["certified_widest_free_ii"]
        assert best["value"] == float(np.nanmax(ds["certified_widest_free_ii"].values))
        assert summary["best"]["A"]["certified_full_turns"] == int(ds["certified_full_turn"].values.sum())


def test_certify_refuses_what_it_cannot_prove(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = str(tmp_path / "d.nc")
    # a 3-RRR closes no dyad at a time: no closed form to certify
    assert main(["design", "3-rrr", "--dim", "proximal=80:90:10", "--certify", "--scheduler", "inline",
                 "--out", out]) == 2
    err = " ".join(capsys.readouterr().err.split())
    assert "--certify" in err and "closed-form" in err
    assert main(["design", "four-bar", "--dim", "crank=20:30:10", "--certify", "--min-width", "0",
                 "--scheduler", "inline", "--out", out]) == 2
    assert "--certify" in " ".join(capsys.readouterr().err.split())
    prob = do.problem("3-rrr", ["proximal=60:120"], ["platform_twist=-120", "branch=-1"], "conditioning")
    with pytest.raises(Exception, match="certify|input"):
        do.optimize(prob, maxiter=1, popsize=1, scheduler="inline", certify=0.5)


# ---------------------------------------------------------------------- the tie break
def _prob(objective: str = "widest_free_ii", constraints: tuple[str, ...] = ("full_turn",)) -> do.Problem:
    return do.problem("four-bar", ["crank=10:40", "coupler=30:90", "rocker=30:90"], None, objective, constraints,
                      {"A": (-180.0, 180.0, 6.0)})


def test_the_tie_break_orders_whole_ranges_by_their_transmission_margin() -> None:
    prob = _prob()
    base = {"valid": True, "full_turn_A": True, "widest_free_A": 100.0}
    a = {**base, "widest_free_ii_A": 360.0, "min_transmission": 30.0}
    b = {**base, "widest_free_ii_A": 360.0, "min_transmission": 50.0}
    c = {**base, "widest_free_ii_A": 359.9, "min_transmission": 89.0, "full_turn_A": False}
    d = {**c, "full_turn_A": True}  # not the whole range: no tie break, whatever its margin
    assert do.score(prob, b) < do.score(prob, a) < do.score(prob, d)
    assert do.tie_break(prob, a) == 30.0 and math.isnan(do.tie_break(prob, d))
    assert do.score(prob, d) == -359.9
    assert do.score(prob, c) > do.score(prob, d)  # misses full_turn
    # min_transmission as the objective, or a widest_free short of the range: no tie break
    assert math.isnan(do.tie_break(_prob("min_transmission"), a))
    assert math.isnan(do.tie_break(_prob("widest_free"), a))


def test_the_full_turn_optimum_is_the_crank_of_the_largest_transmission_margin() -> None:
    prob = _prob()
    result = do.optimize(prob, seed=1, maxiter=4, popsize=4, scheduler="inline", certify=WIDTH)
    feasible = [(s, r) for s, r in zip(result.scores, result.rows) if r["valid"] and r["full_turn_A"]]
    assert len(feasible) > 3
    # every feasible design has the same objective, yet the scores tell them apart
    assert {r["widest_free_ii_A"] for _, r in feasible} == {360.0}
    margins = [r["min_transmission"] for _, r in feasible]
    assert len(set(margins)) == len(margins)
    for s, r in feasible:
        assert s == -(360.0 + r["min_transmission"])
    s = result.summary()
    assert s["objective"] == 360.0 and s["tie_break"] == max(margins)
    # the margin recomputed from the arcs: the angle at C of the triangle B-C-D over the sweep
    arcs = (GROUND, s["best"]["crank"], s["best"]["coupler"], s["best"]["rocker"])
    g, c, k, r = (math.radians(x) for x in arcs)
    theta = np.radians(np.arange(-180.0, 180.0 + 1e-9, 6.0) + s["pose"]["input_angle"])
    bd = np.arccos(np.cos(g) * np.cos(c) + np.sin(g) * np.sin(c) * np.cos(theta))
    mu = np.degrees(np.arccos((np.cos(bd) - np.cos(k) * np.cos(r)) / (np.sin(k) * np.sin(r))))
    assert s["tie_break"] == pytest.approx(float(np.minimum(mu, 180 - mu).min()), abs=1e-7)
    # the best design's turn is proved, as the closed-form reach says
    assert crank_turns(arcs)
    assert s["certified"]["A"] == {"certified_widest_free_ii": 360.0, "certified_full_turn": True}
    ds = do.history_dataset(prob, result)
    ok = ds["feasible"].values
    np.testing.assert_array_equal(ds["tie_break"].values[ok], ds["min_transmission"].values[ok])
    assert json.loads(ds.attrs["best"])["certified"]["A"]["certified_full_turn"]
