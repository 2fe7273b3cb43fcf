"""The compiled angle kernel (backends/angles.py), the compiled closed form
(backends/closed_form.py) and the compiled signed type I measures (backends/crossing.py)
against their NumPy references.

The angle kernel must give the absolute angles, ψ, the transmission angles and the
points fixed to links of :mod:`spherikin.kinematics.angles` (the reference, itself checked
against closed forms in ``tests/test_angles.py``) to 1e-12 rad, on random poses, on poses
of the built-ins and on unassembled (NaN) poses. The closed form must give the poses of
:func:`spherikin.position.closed_form_modes` (NumPy, another order of the products) to
1e-12 on random inputs, and the same poses bit for bit however the batch is cut into
blocks and threads. The signed measures must be those of
:func:`spherikin.sweeps.measures.type_i_crossing` to rounding.
"""

from __future__ import annotations

import itertools
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import randmech
from spherikin import sweeps as sw
from spherikin.backends import closed_form
from spherikin.backends.jit import HAVE_NUMBA, SERIAL_BELOW
from spherikin.errors import InputError
from spherikin.kinematics.angles import angle_plan, point_paths, pose_angles, wrap
from spherikin.position import closed_form_modes, dyad_plan
from spherikin.spec import builtin_names, load_mechanism
from spherikin.sweeps.measures import type_i_crossing

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed")

if HAVE_NUMBA:
    from spherikin.backends.angles import _wrap, angles_compiled, atan2_lane
    from spherikin.backends.crossing import type_i_crossings

BUILTINS = sorted(builtin_names())


def _random_poses(rng: np.random.Generator, mech, n: int, spread: float) -> np.ndarray:
    """Unit axes around the file's pose (spread ~ radians; large: any axes), every 9th NaN."""
    axes = mech.axes + spread * rng.normal(size=(n, *mech.axes.shape))
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    axes[::9] = np.nan
    axes[4, 1, 2] = np.nan  # one NaN component is an unassembled pose too
    return axes


def _points(mech):
    return [(link, (1.0, 0.2 - 0.1 * k, 0.3 + 0.05 * k)) for k, link in enumerate(mech.links)]


def _same_angle(got: np.ndarray, ref: np.ndarray, atol: float) -> None:
    """Equal modulo a full turn (at +-pi the two may sit on either side of the cut), NaN
    where the reference is NaN."""
    assert np.array_equal(np.isnan(got), np.isnan(ref))
    ok = ~np.isnan(ref)
    assert np.max(np.abs(wrap(got[ok] - ref[ok])), initial=0.0) <= atol


def _check_against_reference(mech, axes: np.ndarray) -> None:
    points = _points(mech)
    k = angles_compiled(mech, axes, points)
    ref = pose_angles(mech, axes)
    _same_angle(np.moveaxis(k.absolute, 0, -1), ref.absolute, 1e-12)
    if ref.output_angle is None:
        assert k.output_angle is None
    else:
        _same_angle(k.output_angle, ref.output_angle, 1e-12)
    plan = angle_plan(mech)
    assert len(k.transmission) == len(plan.transmission) == len(ref.transmission)
    for row, (name, value) in zip(k.transmission, ref.transmission.items()):
        assert np.array_equal(np.isnan(row), np.isnan(value)), name
        # unsigned, in [0, pi]: no cut
        np.testing.assert_allclose(row, value, rtol=0, atol=1e-12, err_msg=name)
    for got, (link, p) in zip(k.points, points):
        want = point_paths(mech, axes, link, np.asarray(p))
        assert np.array_equal(np.isnan(got), np.isnan(want)), link
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12, err_msg=link)


@pytest.mark.parametrize("name", BUILTINS)
def test_kernel_equals_the_reference_on_random_poses(name: str) -> None:
    mech = load_mechanism(name)
    rng = np.random.default_rng(sum(map(ord, name)))
    for spread, n in ((0.05, 300), (0.4, 3000), (10.0, 9000)):  # one block of poses, several
        _check_against_reference(mech, _random_poses(rng, mech, n, spread))


def test_kernel_equals_the_reference_on_random_mechanisms() -> None:
    rng = np.random.default_rng(17)
    for _ in range(12):
        mech = randmech.random_mechanism(rng)
        _check_against_reference(mech, _random_poses(rng, mech, 700, 0.5))


@pytest.mark.parametrize("name", [n for n in BUILTINS if dyad_plan(load_mechanism(n)) is not None])
def test_kernel_equals_the_reference_on_the_builtins_poses(name: str) -> None:
    """Poses of every assembly mode over random inputs (NaN where a mode does not close,
    and every 11th), in a (modes, inputs) batch."""
    mech = load_mechanism(name)
    rng = np.random.default_rng(5)
    values = rng.uniform(-math.pi, math.pi, size=(900, len(mech.inputs)))
    modes = closed_form_modes(mech, {n: values[:, i] for i, n in enumerate(mech.inputs)})
    axes = np.moveaxis(modes.axes, 1, 0).copy()  # (modes, 900, J, 3)
    axes[:, ::11] = np.nan
    assert np.isnan(axes).any() and np.isfinite(axes).any()
    _check_against_reference(mech, axes)


def test_degrees_are_numpys_degrees_of_the_radians() -> None:
    mech = load_mechanism("four-bar")
    axes = _random_poses(np.random.default_rng(2), mech, 1000, 0.3)
    rad = angles_compiled(mech, axes, _points(mech))
    deg = angles_compiled(mech, axes, _points(mech), degrees=True)
    assert np.array_equal(deg.absolute, np.degrees(rad.absolute), equal_nan=True)
    assert np.array_equal(deg.output_angle, np.degrees(rad.output_angle), equal_nan=True)
    assert np.array_equal(deg.transmission, np.degrees(rad.transmission), equal_nan=True)
    assert np.array_equal(deg.points, rad.points, equal_nan=True)
    assert angles_compiled(mech, axes, output_angle=False).output_angle is None


def test_one_block_and_many_give_the_same_bits() -> None:
    """A small batch (one block) and a large one (contiguous blocks over the threads)
    compute each pose alike: a chunked sweep equals an unchunked one."""
    mech = load_mechanism("watt")
    axes = _random_poses(np.random.default_rng(3), mech, 20 * SERIAL_BELOW, 0.3)
    whole = angles_compiled(mech, axes, _points(mech))
    for lo in (0, 7 * SERIAL_BELOW + 3):
        part = angles_compiled(mech, axes[lo:lo + SERIAL_BELOW // 3], _points(mech))
        assert np.array_equal(part.absolute, whole.absolute[:, lo:lo + SERIAL_BELOW // 3], equal_nan=True)
        assert np.array_equal(part.points, whole.points[:, lo:lo + SERIAL_BELOW // 3], equal_nan=True)


def test_wrap_is_the_references_wrap_on_angles() -> None:
    """On [-pi, pi] (the kernel's ψ before wrapping) and NaN, bit for bit."""
    rng = np.random.default_rng(1)
    values = [0.0, -0.0, math.pi, -math.pi, math.nextafter(math.pi, 0), math.nextafter(-math.pi, 0), 1e-300,
              -1e-300, 1e-17, -1e-17, math.nan, *rng.uniform(-math.pi, math.pi, 2000)]
    for v in values:
        got, want = _wrap(v), wrap(v)
        assert (math.isnan(got) and math.isnan(want)) or got == want, v


def test_the_kernels_atan2_is_maths_to_an_ulp() -> None:
    rng = np.random.default_rng(6)
    n = 20000
    y = rng.normal(size=n) * np.exp(rng.uniform(-30, 30, n))
    x = rng.normal(size=n) * np.exp(rng.uniform(-30, 30, n))
    near = rng.choice([1.0, -1.0, 1 + 1e-15, 1 - 1e-15, 0.66, -0.66, 1 / 0.66, 0.0], n // 4)
    x[: n // 4] = y[: n // 4] * near  # on and around the branches of the reduction
    for a, b in zip(y, x):
        got, want = atan2_lane(float(a), float(b)), math.atan2(float(a), float(b))
        assert abs(got - want) <= math.ulp(want) + 1e-300, (a, b)
    special = [0.0, -0.0, 1.0, -1.0, 1e-300, -1e-300, 3.0, -3.0, math.nan]
    for a in special:
        for b in special:
            got, want = atan2_lane(a, b), math.atan2(a, b)
            if math.isnan(want):
                assert math.isnan(got), (a, b)
            else:
                assert abs(got - want) <= math.ulp(want) and math.copysign(1, got) == math.copysign(1, want), (a, b)


def test_sweep_stores_the_references_angles_and_points(tmp_path) -> None:
    mech = load_mechanism("four-bar")
    spec = sw.spec_from_ranges({"A": (0, 360, 0.1)}, points=[("coupler", (1.0, 0.2, 0.3)), (mech.frame, (0, 0, 1))])
    ds = sw.run(mech, spec, tmp_path / "s.nc", chunk_points=1000).load()
    axes, _ = sw.Poser(mech).poses(np.radians(ds["A"].values)[:, None])
    ref = pose_angles(mech, axes)
    for j, joint in enumerate(mech.joints):
        np.testing.assert_allclose(ds[f"angle_{joint.name}"].values, np.degrees(ref.absolute[:, j]), atol=1e-10)
    np.testing.assert_allclose(ds["output_angle"].values, np.degrees(ref.output_angle), atol=1e-10)
    for name, value in ref.transmission.items():
        np.testing.assert_allclose(ds[f"transmission_{name}"].values, np.degrees(value), atol=1e-10)
    for k, (link, p) in enumerate(spec.points, start=1):
        np.testing.assert_allclose(ds[f"point_{k}"].values, point_paths(mech, axes, link, np.asarray(p)), atol=1e-12)


def test_bad_points_are_refused_as_by_the_reference() -> None:
    mech = load_mechanism("four-bar")
    for points, match in (([("coupling", (1.0, 0, 0))], "coupling"), ([("coupler", (0.0, 0, 0))], "non-zero"),
                          ([("coupler", (np.nan, 0, 0))], "non-zero")):
        with pytest.raises(InputError, match=match):
            angles_compiled(mech, mech.axes[None], points)
        with pytest.raises(InputError, match=match):
            point_paths(mech, mech.axes[None], points[0][0], np.asarray(points[0][1]))


# ---------------------------------------------------------------------- the closed form
CLOSED = [n for n in BUILTINS if dyad_plan(load_mechanism(n)) is not None]


@pytest.mark.parametrize("name", CLOSED)
def test_closed_form_equals_the_position_closed_form(name: str) -> None:
    mech = load_mechanism(name)
    rng = np.random.default_rng(11)
    values = rng.uniform(-4.0, 4.0, size=(3000, len(mech.inputs)))
    modes = closed_form_modes(mech, {n: values[:, i] for i, n in enumerate(mech.inputs)})
    unknown = values.copy()
    unknown[::13, 0] = np.nan  # an unknown input: no pose
    assembled = 0
    for k in range(len(closed_form.mode_signs(mech))):
        axes, disc = closed_form.closed_form_poses(mech, unknown, k)
        assert np.isnan(axes[::13]).all()
        axes[::13], disc[::13] = closed_form.closed_form_poses(mech, values[::13], k)
        ref = modes.axes[:, k]
        # a pose is assembled or not (the reference may leave the joints before a failed
        # dyad finite; the kernel makes the whole pose NaN)
        ok = np.isfinite(ref).all(axis=(-1, -2))
        assert np.array_equal(np.isfinite(axes).all(axis=(-1, -2)), ok)
        assert np.isnan(axes[~ok]).all()
        assembled += int(ok.sum())
        np.testing.assert_allclose(axes[ok], ref[ok], rtol=0, atol=1e-12)
        ref_disc = modes.discriminants[:, k]
        ok = np.isfinite(ref_disc)
        assert np.array_equal(np.isfinite(disc), ok)
        np.testing.assert_allclose(disc[ok], ref_disc[ok], rtol=0, atol=1e-12)
    assert assembled > 1000


def test_closed_form_equals_the_position_closed_form_on_random_mechanisms() -> None:
    rng = np.random.default_rng(23)
    checked = 0
    for _ in range(30):
        mech = randmech.random_mechanism(rng)
        if dyad_plan(mech) is None:
            continue
        values = rng.uniform(-4.0, 4.0, size=(600, len(mech.inputs)))
        modes = closed_form_modes(mech, {n: values[:, i] for i, n in enumerate(mech.inputs)})
        for k in range(len(closed_form.mode_signs(mech))):
            axes, _ = closed_form.closed_form_poses(mech, values, k)
            ok = np.isfinite(modes.axes[:, k]).all(axis=(-1, -2))
            assert np.array_equal(np.isfinite(axes).all(axis=(-1, -2)), ok)
            np.testing.assert_allclose(axes[ok], modes.axes[ok, k], rtol=0, atol=1e-12)
        checked += 1
    assert checked >= 10


@pytest.mark.parametrize("name", ["four-bar", "watt", "5r"])
def test_closed_form_blocks_and_threads_give_the_same_bits(name: str) -> None:
    """One pose, a serial batch and a parallel batch (any cut into blocks) agree bit for
    bit, in any batch shape."""
    mech = load_mechanism(name)
    mode = closed_form.file_mode(mech) or 0
    rng = np.random.default_rng(4)
    values = rng.uniform(-3.0, 3.0, size=(40 * SERIAL_BELOW + 17, len(mech.inputs)))
    values[3::50, 0] = np.nan  # unknown inputs too
    axes, disc = closed_form.closed_form_poses(mech, values, mode)
    for lo, n in ((0, 1), (5, SERIAL_BELOW - 1), (9 * SERIAL_BELOW + 1, 3 * SERIAL_BELOW)):
        a, d = closed_form.closed_form_poses(mech, values[lo:lo + n], mode)
        assert np.array_equal(a, axes[lo:lo + n], equal_nan=True)
        assert np.array_equal(d, disc[lo:lo + n], equal_nan=True)
    a2, d2 = closed_form.closed_form_poses(mech, values[:-17].reshape(40, SERIAL_BELOW, -1), mode)
    assert np.array_equal(a2.reshape(axes[:-17].shape), axes[:-17], equal_nan=True)
    assert np.array_equal(d2.reshape(disc[:-17].shape), disc[:-17], equal_nan=True)
    # the pose-by-pose kernel (one pose at a time, no lanes) computes the same bits
    body, inner, inner_sign, dyads, carrier, n_bodies = closed_form._dyad_tables(mech)
    part = np.ascontiguousarray(values[:300])
    one, one_disc = np.empty((300, len(mech.joints), 3)), np.empty((300, len(dyads)))
    signs = np.array(closed_form.mode_signs(mech)[mode])
    closed_form._closed_form_block(0, 1, part, np.ascontiguousarray(mech.axes), body, inner, inner_sign, dyads,
                                   signs, carrier, n_bodies, one, one_disc)
    assert np.array_equal(one, axes[:300], equal_nan=True)
    assert np.array_equal(one_disc, disc[:300], equal_nan=True)


# ---------------------------------------------------------------------- the signed type I measures
@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")
@pytest.mark.parametrize("n", [1, 2, 3])
@pytest.mark.parametrize("grid", [(5,), (3000,), (7, 11), (40, 130)])
def test_crossings_equal_the_reference(n: int, grid: tuple[int, ...]) -> None:
    rng = np.random.default_rng(n + len(grid))
    w = rng.normal(size=(*grid, 3, n))
    w.reshape(-1, 3, n)[::17] = np.nan  # unassembled samples
    prev = rng.normal(size=(*grid[1:], 3, n))
    second = len(grid) == 2
    for before in (None, prev):
        g_self, step0, step1 = type_i_crossings(w, before, second)
        scale = 1.0 + np.abs(type_i_crossing(w, w))
        want0 = np.full(grid, np.nan)
        want0[1:] = type_i_crossing(w[:-1], w[1:])
        if before is not None:
            want0[0] = type_i_crossing(before, w[0])
        pairs = [(g_self, type_i_crossing(w, w)), (step0, want0)]
        if second:
            want1 = np.full(grid, np.nan)
            want1[:, 1:] = type_i_crossing(w[:, :-1], w[:, 1:])
            pairs.append((step1, want1))
        else:
            assert step1 is None
        for got, want in pairs:
            assert got.shape == grid
            assert np.array_equal(np.isnan(got), np.isnan(want))
            ok = ~np.isnan(want)
            assert np.max(np.abs(got - want)[ok] / scale[ok], initial=0.0) < 1e-13
    with pytest.raises(ValueError, match="1 to 3"):
        type_i_crossings(np.zeros((4, 3, 4)))


def test_the_kernels_threads_sleep_between_kernels() -> None:
    """Importing the compiled backends asks OpenMP for passive waiting (unless the
    environment already chose): spinning threads would take the cores from the work
    between a sweep's kernels."""
    code = "import os; import spherikin.backends.jit; print(os.environ.get('OMP_WAIT_POLICY'))"
    env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert out.stdout.strip() == "PASSIVE"
    env["OMP_WAIT_POLICY"] = "ACTIVE"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert out.stdout.strip() == "ACTIVE"


def test_the_unwritten_rows_of_a_file_are_the_complement_of_the_written() -> None:
    from spherikin.sweeps.stream import _gaps

    rng = np.random.default_rng(9)
    for _ in range(3000):
        n = int(rng.integers(1, 60))
        written = []
        for _ in range(int(rng.integers(0, 6))):
            lo = int(rng.integers(0, n))
            written.append((lo, int(rng.integers(lo, n + 1))))
        done = np.zeros(n, dtype=bool)
        for lo, hi in written:
            done[lo:hi] = True
        gaps = _gaps(written, n)
        covered = np.zeros(n, dtype=bool)
        for lo, hi in gaps:
            assert 0 <= lo < hi <= n and not covered[lo:hi].any()
            covered[lo:hi] = True
        assert np.array_equal(covered, ~done)
        assert all(b < c for (_, b), (c, _) in itertools.pairwise(gaps))  # apart and in order
