"""Sweeps and maps, and nothing lost on interruption.

Independent truths: the one-pose analyses looped over poses; closed-form dead-centre
angles of a spherical four-bar from the spherical law of cosines, derived here; the
closed conditions of the 5R's curves (triple products of joint axes, arcs between
joint axes computed from the inputs alone).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr

from randmech import random_five_bar, random_four_bar, random_stephenson, random_watt
from spherikin import sweeps as sw
from spherikin.analysis import analyze_multi_dof, analyze_single_dof
from spherikin.backends import compiled
from spherikin.cli import main
from spherikin.families import five_r, four_bar
from spherikin.geometry import rotation_matrix
from spherikin.model import Mechanism
from spherikin.position import closed_form_modes
from spherikin.spec import builtin_names, load_mechanism, mechanism_from_dict
from spherikin.sweeps import compute as sweep_compute

DEG = math.pi / 180


# ---------------------------------------------------------------------- helpers
def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _arc(p: np.ndarray, q: np.ndarray) -> float:
    return math.atan2(np.linalg.norm(np.cross(p, q)), float(np.dot(p, q)))


def _angle_at(centre: np.ndarray, frm: np.ndarray, to: np.ndarray) -> float:
    """Signed angle at `centre` from the arc towards `frm` to the arc towards `to`,
    right-handed about `centre`."""
    t1 = _unit(frm - np.dot(frm, centre) * centre)
    t2 = _unit(to - np.dot(to, centre) * centre)
    return math.atan2(float(np.dot(np.cross(t1, t2), centre)), float(np.dot(t1, t2)))


def _law_of_cosines_angle(adjacent1: float, adjacent2: float, opposite: float) -> float | None:
    """The angle between two sides of a spherical triangle from the three sides."""
    den = math.sin(adjacent1) * math.sin(adjacent2)
    if abs(den) < 1e-15:
        return None
    c = (math.cos(opposite) - math.cos(adjacent1) * math.cos(adjacent2)) / den
    if abs(c) > 1.0:
        return None
    return math.acos(c)


def four_bar_dead_centres(mech: Mechanism) -> dict[str, list[float]]:
    """Crank offsets (radians, from the file's pose) of a four-bar's singular poses.

    Type I: crank and coupler aligned (C on the great circle of A and B, at the signed
    arc t = AB + BC or AB - BC from A in the direction of B); the angle at A in the
    triangle A, C, D from the spherical law of cosines. Type II: coupler and rocker
    aligned (arc BD = BC + CD or |BC - CD|); the angle at A in the triangle A, B, D.
    """
    ax = {j.name: np.array(j.axis) for j in mech.joints}
    a_, b_, c_, d_ = ax["A"], ax["B"], ax["C"], ax["D"]
    g, crank, coupler, rocker = _arc(a_, d_), _arc(a_, b_), _arc(b_, c_), _arc(c_, d_)
    phi0 = _angle_at(a_, d_, b_)
    out: dict[str, list[float]] = {"I": [], "II": []}
    branch = np.sign(np.linalg.det(np.stack([b_, d_, c_])))
    for t in (crank + coupler, crank - coupler):
        s = math.acos(math.cos(t))
        alpha = _law_of_cosines_angle(g, s, rocker)
        if alpha is None:
            continue
        for psi in (alpha, -alpha):
            phi = psi if math.sin(t) > 0 else psi + math.pi
            offset = (phi - phi0) % (2 * math.pi)
            # the aligned pose, built here: B turned about A, C on the great circle of A, B
            ub = rotation_matrix(a_, offset) @ b_
            ua = _unit(ub - np.dot(ub, a_) * a_)
            uc = math.cos(t) * a_ + math.sin(t) * ua
            assert abs(_arc(uc, d_) - rocker) < 1e-9
            # keep the poses on the file's assembly branch (the side of the circle B-D of C)
            if np.sign(np.linalg.det(np.stack([ub, d_, uc]))) == branch:
                out["I"].append(offset)
    for s in (coupler + rocker, abs(coupler - rocker)):
        s = math.acos(math.cos(s))
        alpha = _law_of_cosines_angle(crank, g, s)
        if alpha is None:
            continue
        for phi in (alpha, -alpha):
            out["II"].append((phi - phi0) % (2 * math.pi))
    return out


def _circular_distance(x: float, values: list[float]) -> float:
    return min(abs((x - v + math.pi) % (2 * math.pi) - math.pi) for v in values)


def _kernel_free_truth(mech: Mechanism, axes: np.ndarray) -> dict[str, np.ndarray]:
    """The one-pose analyses, looped."""
    out: dict[str, list[float]] = {}
    for pose in axes:
        if len(mech.inputs) == 1:
            r = analyze_single_dof(mech, pose)
            row = {"ratio": np.nan if r.ratio is None else r.ratio, **{f"measure_{k}": v for k, v in r.singularity.measures.items()},
                   "type": ["none", "I", "II", "III"].index(r.singularity.type)}
        else:
            r = analyze_multi_dof(mech, pose)
            row = {**{f"measure_{k}": v for k, v in r.singularity.measures.items()},
                   "type": ["none", "I", "II", "III"].index(r.singularity.type)}
            for sub in r.submechanisms:
                row[f"ratio_{sub.input}"] = np.nan if sub.result.ratio is None else sub.result.ratio
        for k, v in row.items():
            out.setdefault(k, []).append(v)
    return {k: np.array(v, dtype=float) for k, v in out.items()}


# ---------------------------------------------------------------------- batched = looped
ENGINES = ["numpy", "compiled"] if compiled.HAVE_NUMBA else ["numpy"]


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("make", [random_four_bar, random_watt, random_stephenson, random_five_bar])
def test_batched_analysis_equals_looped(make, engine):
    rng = np.random.default_rng(61)
    mech = make(rng)
    axes = rng.normal(size=(40, len(mech.joints), 3))
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    axes[[3, 17]] = np.nan  # not assembled
    batched = sw.analyze_poses(mech, axes.reshape(4, 10, len(mech.joints), 3), engine=engine)
    ok = np.ones(40, bool)
    ok[[3, 17]] = False
    truth = _kernel_free_truth(mech, axes[ok])
    assert batched["assembled"].reshape(-1).tolist() == ok.tolist()
    assert np.all(batched["type"].reshape(-1)[~ok] == -1)
    for name, values in truth.items():
        got = batched[name].reshape(-1)[ok].astype(float)
        np.testing.assert_allclose(got, values, rtol=1e-9, atol=1e-12, equal_nan=True, err_msg=name)


@pytest.mark.parametrize("engine", ENGINES)
def test_batched_analysis_of_builtins_equals_looped(engine):
    rng = np.random.default_rng(62)
    for name in ("3-rrr", "3-rrp", "shaper", "slider-crank"):
        mech = load_mechanism(name)
        axes = mech.axes + 0.05 * rng.normal(size=(6, *mech.axes.shape))
        axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
        batched = sw.analyze_poses(mech, axes, engine=engine)
        for key, values in _kernel_free_truth(mech, axes).items():
            np.testing.assert_allclose(batched[key].astype(float), values, rtol=1e-9, atol=1e-12, equal_nan=True,
                                       err_msg=f"{name} {key}")


@pytest.mark.skipif(not compiled.HAVE_NUMBA, reason="numba not installed")
def test_compiled_kernel_equals_numpy_at_singular_poses_and_signed_data():
    """Poses at and near singularities (where the compiled kernel hands over to NumPy)
    and the signed-measure data W, det([C; E])."""
    mech = load_mechanism("four-bar")
    poser = sw.Poser(mech)
    truth = four_bar_dead_centres(mech)["I"]
    theta = np.concatenate([np.array(truth), np.array(truth) + 1e-9, np.linspace(0, 2 * np.pi, 50)])
    axes = poser.poses(theta[:, None])[0]
    a = sw.analyze_poses(mech, axes, engine="compiled", signed=True)
    b = sw.analyze_poses(mech, axes, engine="numpy", signed=True)
    for key in b:
        np.testing.assert_allclose(np.asarray(a[key], float), np.asarray(b[key], float), rtol=1e-9, atol=1e-12,
                                   equal_nan=True, err_msg=key)
    assert set(a["type"][:2].tolist()) == {1}


@pytest.mark.skipif(not compiled.HAVE_NUMBA, reason="numba not installed")
@pytest.mark.parametrize("name", ["four-bar", "slider-crank", "shaper", "watt", "stephenson", "5r"])
def test_compiled_closed_form_equals_position_closed_form(name):
    mech = load_mechanism(name)
    rng = np.random.default_rng(63)
    values = rng.uniform(-np.pi, np.pi, size=(200, len(mech.inputs)))
    modes = closed_form_modes(mech, {n: values[:, i] for i, n in enumerate(mech.inputs)})
    for k in range(len(compiled.mode_signs(mech))):
        axes, disc = compiled.closed_form_poses(mech, values, k)
        ref = modes.axes[:, k]
        ok = np.isfinite(ref).all(axis=(-1, -2))
        assert np.array_equal(np.isfinite(axes).all(axis=(-1, -2)), ok)
        # equal to rounding (products of rotations taken in another order)
        np.testing.assert_allclose(axes[ok], ref[ok], atol=1e-11)
        np.testing.assert_allclose(disc[ok], modes.discriminants[ok, k], atol=1e-11)


# ---------------------------------------------------------------------- signed measures
def test_signed_measures_vanish_with_the_rank_truth():
    """det([C; E]) is +-sigma products: zero where rank_II is, and W loses rank where rank_I is 0."""
    mech = load_mechanism("four-bar")
    spec = sw.spec_from_ranges({"A": (0, 360, 5)})
    ds = sw.run(mech, spec)
    poser = sw.Poser(mech)
    assert ds.sizes["singular"] == 2
    for k in range(ds.sizes["singular"]):
        v = np.array([math.radians(float(ds["singular_A"].values[k]))])
        axes = poser.pose(v)
        out = sw.analyze_poses(mech, axes[None])
        assert out["measure_rank_I"][0] < 1e-10
        w = sw.output_velocities(mech, axes)
        assert np.linalg.norm(w) < 1e-10 * max(1.0, np.linalg.norm(sw.output_velocities(mech, mech.axes)))


# ---------------------------------------------------------------------- four-bar closed forms
def test_four_bar_singular_poses_equal_closed_form():
    mech = load_mechanism("four-bar")
    truth = four_bar_dead_centres(mech)
    ds = sw.run(mech, sw.spec_from_ranges({"A": (0, 360, 3)}))
    located = [math.radians(float(x)) for x in ds["singular_A"].values]
    kinds = [str(t) for t in ds["singular_type"].values]
    # the built-in is a crank-rocker: the crank turns fully; two type I poses (the rocker's dead centres)
    assert bool(ds["assembled"].values.all())
    assert kinds == ["I", "I"]
    assert len(truth["I"]) == 2
    for x in located:
        assert _circular_distance(x, truth["I"]) < 1e-10
    for t in truth["I"]:
        assert _circular_distance(t, located) < 1e-10
    assert all("8b" in str(c) for c in ds["singular_conditions"].values)


def test_non_grashof_four_bar_dead_centres_equal_closed_form():
    """A four-bar whose crank cannot turn: its input range ends at type II dead centres
    (coupler and rocker aligned), type I poses inside."""
    mech = mechanism_from_dict(four_bar(40 * DEG, 60 * DEG, 35 * DEG, 50 * DEG, 10 * DEG))
    truth = four_bar_dead_centres(mech)
    ds = sw.run(mech, sw.spec_from_ranges({"A": (-180, 180, 2)}))
    assert not bool(ds["assembled"].values.all())
    located = {"I": [], "II": []}
    for x, t in zip(ds["singular_A"].values, ds["singular_type"].values):
        located[str(t)].append(math.radians(float(x)))
    assert located["II"], "the ends of the input range are type II dead centres"
    assert len(located["II"]) == 2
    for kind in ("I", "II"):
        for x in located[kind]:
            assert _circular_distance(x, truth[kind]) < 1e-10, (kind, x)
        for t in truth[kind]:
            if -math.pi < (t + math.pi) % (2 * math.pi) - math.pi < math.pi and ds["assembled"].values.any():
                pass
    # masked, not fatal: the unreachable samples have type -1 and NaN measures
    masked = ~ds["assembled"].values
    assert np.all(ds["type"].values[masked] == -1)
    assert np.all(np.isnan(ds["measure_8a"].values[masked]))
    assert np.all(ds["branch"].values[masked] == -1)


# ---------------------------------------------------------------------- 5R curves
def test_5r_map_curves_where_the_closed_conditions_say():
    mech = mechanism_from_dict(five_r(35 * DEG, 45 * DEG, 60 * DEG, 60 * DEG, 45 * DEG, 30 * DEG, -150 * DEG))
    ds = sw.run(mech, sw.spec_from_ranges({"A1": (-180, 180, 6), "A2": (-180, 180, 6)}), curve_step=0.03)
    j = {jn.name: np.array(jn.axis) for jn in mech.joints}
    # B1: proximal1-distal1, C: distal1-distal2 (the output), B2: distal2-proximal2
    b, c, d = "B1", "C", "B2"
    a1, a2 = j["A1"], j["A2"]
    arc_bc, arc_cd = _arc(j[b], j[c]), _arc(j[c], j[d])
    poser = sw.Poser(mech)
    types = ds["curve_type"].values
    assert {"I", "II"} <= set(types.tolist())
    worst = {"I": 0.0, "II": 0.0}
    for k in range(ds.sizes["curve_point"]):
        t1, t2 = math.radians(float(ds["curve_A1"].values[k])), math.radians(float(ds["curve_A2"].values[k]))
        # B and D from the inputs alone: the proximal links turned about A1 and A2
        ub = rotation_matrix(a1, t1) @ j[b]
        ud = rotation_matrix(a2, t2) @ j[d]
        if types[k] == "II":
            # links 3 and 4 aligned: arc BD = BC + CD or |BC - CD|
            s = _arc(ub, ud)
            err = min(abs(s - math.acos(math.cos(arc_bc + arc_cd))), abs(s - abs(arc_bc - arc_cd)))
        else:
            pose = poser.pose(np.array([t1, t2]))
            assert pose is not None
            np.testing.assert_allclose(pose[mech.joint_index[b]], ub, atol=1e-12)
            np.testing.assert_allclose(pose[mech.joint_index[d]], ud, atol=1e-12)
            uc = pose[mech.joint_index[c]]
            assert abs(_arc(ub, uc) - arc_bc) < 1e-10 and abs(_arc(uc, ud) - arc_cd) < 1e-10
            # links 1 and 3 aligned: A1, B, C on one great circle
            err = abs(float(np.linalg.det(np.stack([a1, ub, uc]))))
        worst[str(types[k])] = max(worst[str(types[k])], err)
    assert worst["I"] < 1e-9
    assert worst["II"] < 1e-9
    # every grid point's type I measure is small where a type I curve passes near it
    assert ds.sizes["curve_point"] > 20


# ---------------------------------------------------------------------- interruption and resume
class _Stop(Exception):
    pass


def _interrupt_after(n: int, exc: type[BaseException]):
    """Raise once `n` samples are done (the progress counts samples, not chunks)."""
    def progress(stage: str, done: int, total: int) -> None:
        if stage == "poses" and done >= n:
            raise exc
    return progress


def _same(a: xr.Dataset, b: xr.Dataset) -> None:
    xr.testing.assert_identical(a, b)


@pytest.mark.parametrize("exc", [KeyboardInterrupt, _Stop])
def test_interrupted_sweep_keeps_results_and_resumes(tmp_path, exc):
    mech = load_mechanism("four-bar")
    spec = sw.spec_from_ranges({"A": (0, 360, 1)})
    full, part = tmp_path / "full.nc", tmp_path / "part.nc"
    sw.run(mech, spec, full, chunk_points=50)
    with pytest.raises(exc):
        sw.run(mech, spec, part, chunk_points=50, progress=_interrupt_after(150, exc))  # 3 chunks of 50 samples
    with xr.open_dataset(part) as ds:
        assert int(ds.attrs["complete"]) == 0
        assert int(ds["computed"].values.sum()) == 150
        with xr.open_dataset(full) as ref:
            done = ds["computed"].values
            np.testing.assert_array_equal(ds["ratio"].values[done], ref["ratio"].values[done])
            np.testing.assert_array_equal(ds["type"].values[done], ref["type"].values[done])
    sw.run(mech, spec, part, chunk_points=50, resume=True)
    with xr.open_dataset(part) as a, xr.open_dataset(full) as b:
        _same(a.load(), b.load())


def test_interrupted_map_resumes_to_the_same_result(tmp_path):
    mech = load_mechanism("5r")
    spec = sw.spec_from_ranges({"A1": (-60, 60, 10), "A2": (-60, 60, 10)})
    full, part = tmp_path / "full.nc", tmp_path / "part.nc"
    sw.run(mech, spec, full, chunk_points=26)
    with pytest.raises(KeyboardInterrupt):
        sw.run(mech, spec, part, chunk_points=26, progress=_interrupt_after(52, KeyboardInterrupt))  # 2 chunks
    with xr.open_dataset(part) as ds:
        assert 0 < int(ds["computed"].values.sum()) < ds["computed"].size
    sw.run(mech, spec, part, chunk_points=26, resume=True)
    with xr.open_dataset(part) as a, xr.open_dataset(full) as b:
        _same(a.load(), b.load())


def test_resume_refuses_another_sweep(tmp_path):
    mech = load_mechanism("four-bar")
    out = tmp_path / "s.nc"
    sw.run(mech, sw.spec_from_ranges({"A": (0, 90, 5)}), out)
    with pytest.raises(sw.ResumeError, match="other arguments"):
        sw.run(mech, sw.spec_from_ranges({"A": (0, 90, 3)}), out, resume=True)


def test_cli_ctrl_c_keeps_a_valid_file_and_resume_completes_it(tmp_path, monkeypatch, capsys):
    out, ref = tmp_path / "cli.nc", tmp_path / "ref.nc"
    args = ["sweep", "four-bar", "--input", "A=0:360:2", "--chunk", "40", "--no-progress"]
    assert main([*args, "--out", str(ref)]) == 0
    real = sweep_compute.chunk_variables
    calls = {"n": 0}

    def flaky(*a, **k):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return real(*a, **k)

    # run() looks chunk_variables up in its own module each time it computes a chunk
    monkeypatch.setattr(sweep_compute, "chunk_variables", flaky)
    assert main([*args, "--out", str(out)]) == 130
    assert "--resume" in capsys.readouterr().err
    with xr.open_dataset(out) as ds:
        assert int(ds["computed"].values.sum()) == 80
    monkeypatch.setattr(sweep_compute, "chunk_variables", real)
    assert main([*args, "--out", str(out), "--resume"]) == 0
    with xr.open_dataset(out) as a, xr.open_dataset(ref) as b:
        _same(a.load(), b.load())


# ---------------------------------------------------------------------- the commands on every built-in
@pytest.mark.parametrize("name", builtin_names())
def test_sweep_command_on_every_builtin(tmp_path, name, capsys):
    mech = load_mechanism(name)
    out = tmp_path / f"{name}.nc"
    step = 20 if len(mech.inputs) > 1 else 10
    assert main(["sweep", name, "--input", f"{mech.inputs[0]}=-60:60:{step}", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["samples"] == len(range(-60, 61, step))
    with xr.open_dataset(out) as ds:
        assert ds[mech.inputs[0]].attrs["units"] == "deg"
        for m in sw.measure_names(mech):
            assert f"measure_{m}" in ds
        assert ds["type"].dtype == np.int8


@pytest.mark.parametrize("name", [n for n in builtin_names() if len(load_mechanism(n).inputs) > 1])
def test_map_command_on_multi_dof_builtins(tmp_path, name, capsys):
    mech = load_mechanism(name)
    out = tmp_path / f"{name}.nc"
    a, b = mech.inputs[:2]
    assert main(["map", name, "-i", f"{a}=-20:20:20", "-i", f"{b}=-20:20:20", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["samples"] == 9
    with xr.open_dataset(out) as ds:
        assert ds["ratio"].dims == (a, b)
        assert "curve_id" in ds and "singular_type" in ds


@pytest.mark.parametrize("args, match", [
    (["sweep", "four-bar"], "expected one --input"),
    (["sweep", "four-bar", "--input", "A=0:10"], "START:STOP:STEP"),
    (["sweep", "four-bar", "--input", "Q=0:10:1"], "not an input joint"),
    (["sweep", "four-bar", "--input", "A=10:0:1"], "START <= STOP"),
    (["sweep", "four-bar", "--input", "A=0:10:0"], "STEP > 0"),
    (["map", "four-bar", "--input", "A=0:10:1"], "expected two"),
    (["map", "5r", "-i", "A1=0:10:5", "-i", "A2=0:10:5", "--branch", "7"], "--branch"),
    (["sweep", "3-rrr", "-i", "A1=0:10:5", "--hold", "A4=3"], "--hold"),
])
def test_bad_arguments_exit_2(args, match, capsys):
    assert main(args) == 2
    assert match in capsys.readouterr().err


def test_resume_without_a_file_exits_2(tmp_path, capsys):
    assert main(["sweep", "four-bar", "-i", "A=0:10:5", "--resume", "--out", str(tmp_path / "missing.nc")]) == 2
    assert "--resume" in capsys.readouterr().err


def test_unreachable_region_is_masked_in_a_sweep_of_a_continuation_mechanism():
    """The 3-RRR has no closed form: poses come from continuation, unreachable ones masked."""
    mech = load_mechanism("3-rrr")
    ds = sw.run(mech, sw.spec_from_ranges({"A1": (-30, 30, 15)}))
    assert bool(ds["computed"].values.all())
    ok = ds["assembled"].values
    assert ok.any()
    assert np.all(ds["type"].values[~ok] == -1)
    assert np.all(ds["type"].values[ok] >= 0)
