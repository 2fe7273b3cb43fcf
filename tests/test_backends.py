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
from spherikin.backends import analyze_poses, use_compiled
from spherikin.backends import compiled as compiled_backend
from spherikin.backends.plan import analysis_plan
from spherikin.backends.reference import single_dof_kernel
from spherikin.errors import InputError
from spherikin.kinematics.poles import instant_poles
from spherikin.spec import builtin_names, load_mechanism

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
    for axis, angle in zip(points[:50], rng.uniform(-4, 4, 50)):
        out = np.empty((3, 3))
        _rodrigues(*axis, angle, out)
        np.testing.assert_allclose(out, geometry.rotation_matrix(axis, angle), atol=1e-14)
