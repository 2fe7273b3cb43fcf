"""One analysis plan, two executors: the compiled kernel runs the plan the reference runs.

The plan (Kennedy order, candidate circles, retries, the relation's links, applicability)
is built once per structure and shared by every pose; the compiled kernel reads its
tables. Where the construction has a choice to make (several candidate circles, a retry
with third links known later), both executors must make the same one.
"""

from __future__ import annotations

import numpy as np
import pytest

from spherikin import geometry
from spherikin import sweeps as sw
from spherikin.backends import analyze_poses, use_compiled
from spherikin.backends import compiled as compiled_backend
from spherikin.backends.plan import analysis_plan
from spherikin.backends.reference import single_dof_kernel
from spherikin.errors import InputError
from spherikin.families import five_r, four_bar
from spherikin.kinematics.poles import instant_poles
from spherikin.kinematics.velocity import output_velocities, type_ii_measure
from spherikin.model import Mechanism
from spherikin.spec import builtin_names, load_mechanism, mechanism_from_dict
from spherikin.tolerances import TOL

pytestmark = pytest.mark.skipif(not compiled_backend.HAVE_NUMBA, reason="numba not installed")


def test_the_plan_is_built_once_per_structure() -> None:
    mech = load_mechanism("shaper")
    rng = np.random.default_rng(1)
    other = mech.with_axes(mech.axes + 0.01 * rng.normal(size=mech.axes.shape))
    assert analysis_plan(other) is analysis_plan(mech)
    assert compiled_backend.plan_tables(analysis_plan(other)) is compiled_backend.plan_tables(analysis_plan(mech))


@pytest.mark.parametrize("name", builtin_names())
def test_plan_tables_are_the_plan(name: str) -> None:
    """The compiled kernel's tables hold the plan's steps, candidates and retries."""
    mech = load_mechanism(name)
    plan = analysis_plan(mech)
    tables = compiled_backend.plan_tables(plan)
    if tables is None:
        assert plan.output_point is not None or not plan.square
        return
    _classes, n_nodes, _prim, n_prim, steps, n_steps, cand, n_cand, *_ = tables
    for s, sub in enumerate(plan.subs):
        assert n_nodes[s] == sub.kennedy.n_nodes and n_prim[s] == len(sub.kennedy.primary)
        assert n_steps[s] == len(sub.kennedy.steps)
        for t, step in enumerate(sub.kennedy.steps):
            assert tuple(steps[s, t]) == (*step.pair, int(step.retry))
            assert tuple(cand[s, t, : n_cand[s, t]]) == step.candidates


def _special_shaper_poses(n: int, spread: float) -> tuple[object, np.ndarray]:
    """Shaper poses with the ram guide's pole on (or near) the great circle of A and D:
    the circles first planned for P_51 coincide, and the retry decides."""
    mech = load_mechanism("shaper")
    j = mech.joint_index
    rng = np.random.default_rng(5)
    out = []
    for k in range(n):
        axes = mech.axes + (0.0 if k == 0 else 0.05) * rng.normal(size=mech.axes.shape)
        axes = geometry.normalize(axes)
        normal = geometry.normalize(np.cross(axes[j["A"]], axes[j["D"]]))
        guide = axes[j["guide"]]
        guide = guide - (guide @ normal) * normal + spread * rng.normal() * normal
        axes[j["guide"]] = geometry.normalize(guide)
        out.append(axes)
    return mech, np.array(out)


@pytest.mark.parametrize("spread", [0.0, 1e-12, 1e-8, 1e-4])
def test_compiled_and_reference_choose_the_same_kennedy_circles(spread: float) -> None:
    mech, axes = _special_shaper_poses(64, spread)
    # the reference itself: the retry finds the pole and agrees with the velocity analysis
    pole = instant_poles(mech, axes[0]).get("ram", "crank")
    assert pole.source == "kennedy" and pole.discrepancy is not None and pole.discrepancy < 1e-9
    fast = analyze_poses(mech, axes, engine="compiled")
    ref = analyze_poses(mech, axes, engine="numpy")
    for key in ref:
        np.testing.assert_allclose(fast[key], ref[key], rtol=1e-9, atol=1e-12, equal_nan=True, err_msg=key)
    # and the relation's poles of the reference equal the velocity analysis's
    k = single_dof_kernel(mech, axes)
    assert np.all(np.isfinite(k.ratio_poles[np.isfinite(k.ratio_velocity)]) | (np.abs(k.b) <= 1e-9))


def test_the_engine_is_chosen_in_one_place() -> None:
    mech = load_mechanism("four-bar")
    assert use_compiled(mech, 1, "compiled") and not use_compiled(mech, 10**6, "numpy")
    assert use_compiled(mech, compiled_backend.MIN_BATCH) and not use_compiled(mech, compiled_backend.MIN_BATCH - 1)
    with pytest.raises(InputError, match="engine: expected 'auto', 'compiled' or 'numpy', got 'gpu'"):
        use_compiled(mech, 1, "gpu")


def test_compiled_scalar_helpers_equal_their_numpy_twins() -> None:
    """numba cannot call :mod:`spherikin.geometry`; its scalar copies must agree with it."""
    from spherikin.backends import jit
    from spherikin.backends.closed_form import _rodrigues
    from spherikin.kinematics.singularity import _signed_sine, _sine, _triple_normal

    rng = np.random.default_rng(8)
    points = geometry.normalize(rng.normal(size=(201, 3)))
    special = np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1e-13, -1.0, 0.0], [-1e-11, 0.5, 0.0]])
    for p in np.concatenate([points, special]):
        assert jit.shell_sign(*p) == geometry.positive_shell_sign(p)
        out = np.empty(3)
        jit.set_shell(out, *p)
        np.testing.assert_array_equal(out, geometry.to_positive_shell(p) + 0.0)
    for p, q, r in points.reshape(-1, 3, 3):
        near = geometry.normalize(p + 1e-15 * q)  # a nearly coincident pair
        for a, b, c in ((p, q, r), (p, near, r), (p, p, p)):
            out = np.empty(3)
            jit.triple_normal(a, b, c, out)
            np.testing.assert_allclose(out, _triple_normal(a, b, c), rtol=0, atol=1e-15)
        n = _triple_normal(p, q, r)
        assert jit.sine3(p, q) == pytest.approx(float(_sine(p, q)), abs=1e-15)
        assert jit.ssine(p, q, n) == pytest.approx(float(_signed_sine(p, q, n)), abs=1e-15)
    # the select forms of the same formulas that the kernel's pose loops use
    from spherikin.backends import lanes

    for p in np.concatenate([points, special]):
        assert lanes.lane_sign(*p) == geometry.positive_shell_sign(p)
    for p, q, r in points.reshape(-1, 3, 3):
        near = geometry.normalize(p + 1e-15 * q)
        for a, b, c in ((p, q, r), (p, near, r), (p, p, p)):
            np.testing.assert_allclose(lanes.lane_normal(*a, *b, *c), _triple_normal(a, b, c), rtol=0, atol=1e-15)
        n = _triple_normal(p, q, r)
        assert lanes.lane_sine(*p, *q) == pytest.approx(float(_sine(p, q)), abs=1e-15)
        assert lanes.lane_ssine(*p, *q, *n) == pytest.approx(float(_signed_sine(p, q, n)), abs=1e-15)
    assert lanes.lane_sine(np.nan, 0.0, 1.0, 1.0, 0.0, 0.0) == 0.0
    for axis, angle in zip(points[:50], rng.uniform(-4, 4, 50)):
        out = np.empty((3, 3))
        _rodrigues(*axis, angle, out)
        np.testing.assert_allclose(out, geometry.rotation_matrix(axis, angle), atol=1e-14)


# ---------------------------------------------------------------------- compiled = reference
#: Agreement of the compiled kernel with the reference, "to rounding": the measures are
#: sines and singular values of matrices of unit vectors (of order 1), which LAPACK
#: itself gives to an absolute accuracy of a few eps: |d| <= 1e-13 + 1e-12 |m|. The ratio
#: a / b grows without bound near type II, where b, a product of sines of arcs, is
#: small and known to a few eps absolute: its rounding is about 10 eps r^2 there, so
#: |d| <= 1e-13 + 1e-11 |r| + 1e-14 r^2. Type codes and the assembled flags are equal.
MEASURE_ATOL, MEASURE_RTOL = 1e-13, 1e-12
RATIO_ATOL, RATIO_RTOL, RATIO_QUAD = 1e-13, 1e-11, 1e-14

COMPILED = [n for n in builtin_names() if compiled_backend.available(load_mechanism(n))]


def _assert_equal_to_reference(mech: Mechanism, axes: np.ndarray, label: str) -> dict[str, np.ndarray]:
    """analyze_poses(engine="compiled", signed=True) equals the reference in every variable."""
    fast = analyze_poses(mech, axes, engine="compiled", signed=True)
    ref = analyze_poses(mech, axes, engine="numpy", signed=True)
    assert list(fast) == list(ref)
    for key, want in ref.items():
        got = fast[key]
        assert got.shape == want.shape and got.dtype == want.dtype, (label, key)
        if want.dtype.kind in "bi":
            np.testing.assert_array_equal(got, want, err_msg=f"{label}: {key}")
            continue
        np.testing.assert_array_equal(np.isnan(got), np.isnan(want), err_msg=f"{label}: {key} (NaN)")
        both = ~np.isnan(want)
        g, r = got[both], want[both]
        if key.startswith("ratio"):
            allowed = RATIO_ATOL + RATIO_RTOL * np.abs(r) + RATIO_QUAD * r**2
        else:
            allowed = MEASURE_ATOL + MEASURE_RTOL * np.abs(r)
        excess = np.abs(g - r) / allowed
        assert not excess.size or excess.max() <= 1.0, (label, key, float(excess.max()))
    return fast


@pytest.mark.parametrize("name", COMPILED)
def test_compiled_equals_reference_on_random_poses(name: str) -> None:
    """Any set of joint axes is a pose to the analysis: random ones, near the file's and
    far from it, with a few that do not assemble (NaN, inf) among them, in a batch of
    two dimensions; more than one block of the kernel and a partial last block."""
    mech = load_mechanism(name)
    rng = np.random.default_rng(11)
    near = mech.axes + 0.05 * rng.normal(size=(700, *mech.axes.shape))
    far = rng.normal(size=(700, *mech.axes.shape))
    axes = geometry.normalize(np.concatenate([near, far]).reshape(2, 700, *mech.axes.shape))
    axes[0, 3, 1, 2] = np.nan
    axes[1, 9] = np.inf
    out = _assert_equal_to_reference(mech, axes, name)
    assert not out["assembled"][0, 3] and not out["assembled"][1, 9] and out["assembled"].sum() == 1398


def _located(mech: Mechanism, ranges: dict[str, tuple[float, float, float]]) -> tuple[np.ndarray, list[str]]:
    """The singular poses a 1-D sweep locates (Brent), as input vectors (radians)."""
    ds = sw.run(mech, sw.spec_from_ranges(ranges), curves=False)
    swept = mech.inputs.index(next(iter(ranges)))
    values = np.zeros((ds.sizes["singular"], len(mech.inputs)))
    values[:, swept] = np.radians(ds[f"singular_{mech.inputs[swept]}"].values)
    return values, [str(t) for t in ds["singular_type"].values]


#: Offsets from a located singular pose (radians): the pose itself, then down to 1e-8
#: and on to 1e-14 (where [C; e_in] is too near rank loss for the compiled kernel to
#: certify a type II pose), and out to 1e-2.
OFFSETS = np.concatenate([[0.0], np.logspace(-14, -2, 25)])


def _near(mech: Mechanism, values: np.ndarray, swept: int) -> np.ndarray:
    """Poses on the sweep's branch at the offsets OFFSETS on both sides of each value."""
    shifted = np.repeat(values[:, None, :], 2 * len(OFFSETS), axis=1)
    shifted[:, :, swept] += np.concatenate([OFFSETS, -OFFSETS])
    axes, _ = sw.Poser(mech).poses(shifted.reshape(-1, len(mech.inputs)))
    return axes


def _near_singular_cases() -> list[tuple[str, Mechanism, dict[str, tuple[float, float, float]]]]:
    deg = np.pi / 180
    return [
        ("four-bar", load_mechanism("four-bar"), {"A": (0, 360, 3)}),
        ("non-Grashof four-bar", mechanism_from_dict(four_bar(40 * deg, 60 * deg, 35 * deg, 50 * deg, 10 * deg)),
         {"A": (-180, 180, 2)}),
        ("5r", load_mechanism("5r"), {"A1": (-180, 180, 2)}),
        ("5r (other)", mechanism_from_dict(five_r(35 * deg, 45 * deg, 60 * deg, 60 * deg, 45 * deg, 30 * deg,
                                                  -150 * deg)), {"A2": (-180, 180, 2)}),
        ("slider-crank", load_mechanism("slider-crank"), {next(iter(load_mechanism("slider-crank").inputs)):
                                                          (-180, 180, 2)}),
    ]


@pytest.mark.parametrize("case", _near_singular_cases(), ids=lambda c: c[0])
def test_compiled_equals_reference_near_singular_poses(case: tuple[str, Mechanism, dict]) -> None:
    """At the located singular poses of sweeps and at offsets from 1e-14 to 1e-2 rad on
    both sides, every variable (W and f_II included) equals the reference's."""
    label, mech, ranges = case
    values, _types = _located(mech, ranges)
    assert len(values), f"{label}: the sweep locates singular poses"
    swept = mech.inputs.index(next(iter(ranges)))
    axes = _near(mech, values, swept)
    _assert_equal_to_reference(mech, axes, label)


def test_doubtful_poses_are_handed_to_the_reference() -> None:
    """Near a type II pose, sigma_min([C; e_in]) drops below CERTIFY: the compiled kernel
    does not certify those poses, and analyze_poses takes them from the reference
    (equal to it, not NaN); far from it every pose is certified."""
    deg = np.pi / 180
    mech = mechanism_from_dict(four_bar(40 * deg, 60 * deg, 35 * deg, 50 * deg, 10 * deg))
    values, types = _located(mech, {"A": (-180, 180, 2)})
    ii = values[[t == "II" for t in types]]
    assert len(ii) == 2
    axes = _near(mech, ii, 0)
    assembled = np.all(np.isfinite(axes), axis=(1, 2))
    vals, codes, _w, cert, ok = compiled_backend.run_kernel(mech, axes, TOL)
    np.testing.assert_array_equal(ok, assembled)
    doubtful = assembled & ~cert
    assert doubtful.sum() > 0
    # what the kernel leaves to the reference: NaN and -1 from the kernel itself
    assert np.all(np.isnan(vals[compiled_backend.ROW_RANK_II][doubtful])) and np.all(codes[:, doubtful] == -1)
    # ... where the rank measure is small, and nowhere else
    out = _assert_equal_to_reference(mech, axes, "hand-over")
    rank_ii = out["measure_rank_II"]
    assert np.all(rank_ii[doubtful] <= 1e-6 * (1 + 1e-9))
    assert np.all(cert[assembled & (rank_ii > 1e-5)])
    # the handed-over poses' type and signed data are the reference's (type II at the pose)
    assert np.all(out["type"][doubtful] >= 0)
    np.testing.assert_allclose(out["f_II"][doubtful], type_ii_measure(mech, axes[doubtful]), rtol=0, atol=0)
    np.testing.assert_allclose(out["W"][doubtful], output_velocities(mech, axes[doubtful]), rtol=0, atol=0)
    # away from them every pose is certified: all samples of the input range but the
    # nearest to its ends
    grid, _ = sw.Poser(mech).poses(np.linspace(-np.pi, np.pi, 721)[:, None])
    on = np.all(np.isfinite(grid), axis=(1, 2))
    rank = analyze_poses(mech, grid, engine="numpy")["measure_rank_II"]
    clear = on & (rank > 1e-5)
    assert clear.sum() > 100 and compiled_backend.run_kernel(mech, grid, TOL)[3][clear].all()


def test_compiled_outputs_of_the_kernel_and_of_analysis_kernel_agree() -> None:
    """analysis_kernel (the per-call API) and run_kernel (the in-place rows) are one kernel;
    one pose (the serial path) and a batch (the parallel path) give the same values."""
    mech = load_mechanism("3-rrr")
    rng = np.random.default_rng(4)
    axes = geometry.normalize(mech.axes + 0.05 * rng.normal(size=(2000, *mech.axes.shape)))
    res, w, f2, cert = compiled_backend.analysis_kernel(mech, axes, TOL)
    for e in (0, 777, 1999):
        one, w1, f1, c1 = compiled_backend.analysis_kernel(mech, axes[e:e + 1], TOL)
        assert bool(c1[0]) == bool(cert[e])
        for key in res:
            np.testing.assert_array_equal(one[key][0], res[key][e], err_msg=key)
        np.testing.assert_array_equal(w1[0], w[e])
        assert f1[0] == f2[e] or (np.isnan(f1[0]) and np.isnan(f2[e]))


def test_the_kernel_cache_key_follows_its_helpers() -> None:
    """numba keys its on-disk cache of a kernel on the kernel's own source file: the
    helpers compiled into the kernels (lanes.py, linalg.py) are fingerprinted in
    compiled.py, so that changing one of them changes compiled.py and its cache."""
    import hashlib
    from pathlib import Path

    here = Path(compiled_backend.__file__).parent
    digest = hashlib.sha256()
    for name in ("lanes.py", "linalg.py"):
        digest.update((here / name).read_bytes())
    assert compiled_backend.HELPER_SOURCES == digest.hexdigest(), (
        "lanes.py or linalg.py changed: set compiled.HELPER_SOURCES to their new sha256")


def test_auto_engine_counts_the_assembled_poses() -> None:
    """engine="auto" takes the compiled kernel for at least MIN_BATCH assembled poses; a
    batch as long but mostly unassembled goes to the reference alone (bit for bit)."""
    mech = load_mechanism("four-bar")
    rng = np.random.default_rng(2)
    n = compiled_backend.MIN_BATCH + 100
    axes = geometry.normalize(mech.axes + 0.05 * rng.normal(size=(n, *mech.axes.shape)))
    sparse = axes.copy()
    sparse[200:] = np.nan  # 200 assembled poses: the reference
    auto = analyze_poses(mech, sparse, engine="auto", signed=True)
    ref = analyze_poses(mech, sparse, engine="numpy", signed=True)
    for key in ref:
        np.testing.assert_array_equal(auto[key], ref[key], err_msg=key)
    assert int(auto["assembled"].sum()) == 200
    # all assembled: the compiled kernel (equal to the reference to rounding, not bit for bit)
    _assert_equal_to_reference(mech, axes, "auto")
    assert use_compiled(mech, n, "auto")
