"""The compiled single-pose path (spherikin.backends.single, single_solve) against the NumPy reference.

``analyze_pose(engine="auto")`` runs the compiled kernels, ``engine="numpy"`` the NumPy
reference of :mod:`spherikin.kinematics` and :mod:`spherikin.backends.reference`, a
different implementation (batched NumPy, LAPACK's SVD); every field of the result must
agree, numbers to 1e-12 and everything else exactly, over the built-ins at their file
poses and along full turns, random mechanisms at random poses, and degenerate poses
(coincident and antipodal axes, where the instantaneous dof jumps and the compiled path
hands the pose to the reference). The fast pose of ``analyze(mech, inputs)`` is checked
against :func:`spherikin.position.solve_inputs` (the continuation), the Jacobi SVD
against ``numpy.linalg.svd``, and the direct posing against ``Mechanism.with_axes``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

import spherikin
from randmech import TOPOLOGIES, mechanism_dict, random_mechanism, random_pose
from spherikin.analysis import analyze, analyze_pose, analyze_single_dof, single_dof_result
from spherikin.backends import single, single_kernels, single_solve
from spherikin.backends.reference import single_dof_kernel
from spherikin.errors import SpecError
from spherikin.position import UnreachableInputError, solve_inputs, solve_inputs_batch
from spherikin.spec import builtin_names, load_mechanism, mechanism_from_dict

pytestmark = pytest.mark.skipif(not single.available(), reason="numba is not installed")

TOL = 1e-12
DATA = __import__("pathlib").Path(__file__).parent / "data"


def _compare(new: Any, old: Any, where: str) -> None:
    if isinstance(old, dict):
        assert isinstance(new, dict) and sorted(new) == sorted(old), f"{where}: {sorted(new)} != {sorted(old)}"
        for key in old:
            _compare(new[key], old[key], f"{where}.{key}")
    elif isinstance(old, (list, tuple)):
        assert isinstance(new, (list, tuple)) and len(new) == len(old), f"{where}: {new!r} != {old!r}"
        for k, (a, b) in enumerate(zip(new, old)):
            _compare(a, b, f"{where}[{k}]")
    elif isinstance(old, float) and not isinstance(old, bool):
        assert isinstance(new, float), f"{where}: {new!r} is not a float like {old!r}"
        if math.isnan(old):
            assert math.isnan(new), f"{where}: {new!r} != nan"
        else:
            assert abs(new - old) <= TOL * max(1.0, abs(old)), f"{where}: {new!r} != {old!r}"
    else:
        assert type(new) is type(old) and new == old, f"{where}: {new!r} != {old!r}"


def _arr(x: Any) -> Any:
    return None if x is None else [float(c) for c in np.ravel(x)]


def _poles(poles: Any) -> list[Any]:
    return [(list(p.links), _arr(p.point), p.primary, p.determined, p.source, _arr(p.kennedy), _arr(p.velocity),
             p.discrepancy) for p in poles.poles]


def _everything(r: Any) -> dict[str, Any]:
    """Every field of a PoseAnalysis, the JSON and beyond."""
    d = r.as_dict()
    d["_poles"] = _poles(r.poles)
    d["_mech_axes"] = [list(j.axis) for j in r.mechanism.joints]
    if r.angles is not None:
        a = r.angles
        d["_angles"] = [_arr(a.absolute), _arr(a.offset), _arr(a.output_angle),
                        {k: float(v) for k, v in a.transmission.items()}, list(a.joints)]
    if r.grashof is not None:
        g = r.grashof
        d["_grashof"] = [g.kind, g.code, g.grashof, list(g.full_turn), [list(p) for p in g.revolving],
                         list(g.reduced), g.margin]
    if r.relation is not None:
        d["_relation"] = [r.relation.input, {k: _arr(v) for k, v in r.relation.poles.items()}]
    if r.submechanisms:
        d["_subs"] = [_poles(s.poles) for s in r.submechanisms]
    return d


def _same(mech: spherikin.Mechanism, axes: Any = None, tol: float = 1e-9) -> Any:
    fast = analyze_pose(mech, axes, tol)
    ref = analyze_pose(mech, axes, tol, engine="numpy")
    _compare(_everything(fast), _everything(ref), mech.name)
    assert type(fast.ratio) is type(ref.ratio)
    return fast


def _flagged(mech: spherikin.Mechanism, axes: Any = None, tol: float = 1e-9) -> bool:
    """Whether the compiled kernels hand this pose to the reference."""
    sp = single.single_plan(mech)
    posed = mech if axes is None else mech.with_axes(axes)
    ax = np.ascontiguousarray(posed.axes)
    return any(single.run(t, ax, tol)[5][single.FALLBACK] == 1.0 for t in (sp.whole, *sp.subs))


@pytest.mark.parametrize("name", builtin_names())
def test_builtins_along_their_inputs_equal_the_reference(name: str) -> None:
    mech = load_mechanism(name)
    _same(mech)
    rng = np.random.default_rng(1)
    values = {k: rng.uniform(-math.pi, math.pi, 24) for k in mech.inputs}
    sol = solve_inputs_batch(mech, values)
    assert sol.success.sum() >= 4
    for k in np.nonzero(sol.success)[0]:
        _same(mech, sol.axes[k])
    for tol in (1e-15, 1e-3):
        _same(mech, tol=tol)


def test_data_files_and_arbitrary_axes_equal_the_reference() -> None:
    rng = np.random.default_rng(2)
    for path in sorted(DATA.glob("*.yaml")):
        mech = load_mechanism(str(path))
        _same(mech)
        for _ in range(5):
            _same(mech, rng.normal(size=mech.axes.shape) * 3.0)  # any non-zero axes are a pose


def test_random_mechanisms_at_random_poses_equal_the_reference() -> None:
    rng = np.random.default_rng(3)
    for _ in range(120):
        mech = random_mechanism(rng)
        _same(mech)
        _same(mech, random_pose(rng, mech).axes)


DIRECTIONS = [np.array(v, dtype=float) / np.linalg.norm(v) for v in (
    [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1], [0, 0.6, 0.8], [1, 1, 0], [1, 0, 1],
    [0, 1, 1], [1, 1, 1], [-1, 1, 1], [0.5, 0.0, 0.866])]


@pytest.mark.parametrize("kind", ["four-bar", "watt", "stephenson", "5r"])
def test_degenerate_poses_equal_the_reference_and_jumps_fall_back(kind: str) -> None:
    """Axes drawn from a few directions: coincident, antipodal, on one great circle."""
    rng = np.random.default_rng(4)
    topology = TOPOLOGIES[kind]
    flagged = 0
    for _ in range(150):
        axes = np.array([DIRECTIONS[rng.integers(len(DIRECTIONS))] for _ in topology.joints])
        mech = mechanism_from_dict(mechanism_dict(topology, axes), source=f"degenerate {kind}")
        _same(mech)
        flagged += _flagged(mech)
    assert flagged > 0  # the hand-over to the reference is exercised


def test_poses_near_a_singularity_equal_the_reference() -> None:
    """Within 1e-6 .. 1e-13 rad of the dead centres of a four-bar driven at its rocker."""
    from spherikin import families

    data = families.four_bar(*(math.radians(d) for d in (60, 20, 50, 45, 30)))
    data["inputs"] = [{"joint": "D"}]
    mech = mechanism_from_dict(data)
    dead = spherikin.solve_pose(mech, {"D": math.radians(20)}).dead_centre
    assert dead is not None
    d0 = dead.values["D"]
    for eps in (1e-6, 1e-9, 1e-11, 1e-13):
        r = _same(mech, solve_inputs(mech, {"D": d0 - eps}))
        assert r.singularity.measures["rank_II"] < 1e-3
    _same(mech, dead.axes)


# ---------------------------------------------------------------------- inputs: the fast solve
@pytest.mark.parametrize("name", ["four-bar", "slider-crank", "5r", "shaper"])
def test_analyze_with_inputs_equals_the_continuation(name: str) -> None:
    mech = load_mechanism(name)
    rng = np.random.default_rng(5)
    solved = 0
    for _ in range(30):
        values = {k: float(rng.uniform(-4.0, 4.0)) for k in mech.inputs}
        try:
            want = solve_inputs(mech, values)
        except UnreachableInputError as exc:
            with pytest.raises(UnreachableInputError) as got:
                analyze(mech, values)
            assert str(got.value) == str(exc)
            assert single_solve.solve(mech, values) is None
            continue
        fast = single_solve.solve(mech, values)
        if fast is not None:
            solved += 1
            assert np.max(np.abs(fast - want)) <= TOL
        new = analyze(mech, values)
        ref = analyze_pose(mech, want, engine="numpy")
        _compare(_everything(new), _everything(ref), f"{name} {values}")
    assert solved > 0 or name == "shaper"  # the shaper is two dyads: always the continuation


def test_engine_is_checked() -> None:
    with pytest.raises(spherikin.InputError, match="engine"):
        analyze_pose(load_mechanism("four-bar"), engine="fortran")
    _compare(_everything(analyze_pose(load_mechanism("5r"), engine="compiled")),
             _everything(analyze_pose(load_mechanism("5r"), engine="numpy")), "5r")


def test_fast_solve_refuses_what_it_cannot_prove() -> None:
    mech = load_mechanism("four-bar")
    assert single_solve.solve(mech, {"A": 0.3}) is not None
    assert single_solve.solve(mech, {"X": 0.3}) is None  # not an input: the solver's error
    assert single_solve.solve(mech, {"A": [0.1, 0.2]}) is None  # arrays: the solver's error
    assert single_solve.solve(mech, {"A": math.inf}) is None
    assert single_solve.solve(load_mechanism("3-rrr"), {"A1": 0.1}) is None  # no dyad plan
    with pytest.raises(spherikin.InputError):
        analyze(mech, {"X": 0.3})


# ---------------------------------------------------------------------- the pieces
def test_analyze_single_dof_equals_the_reference() -> None:
    rng = np.random.default_rng(6)
    for name in builtin_names():
        mech = load_mechanism(name)
        plan_inputs = [(i, tuple(o for o in mech.inputs if o != i)) for i in mech.inputs] + [(mech.inputs[0], ())]
        for axes in (mech.axes, random_pose(rng, mech).axes):
            for input_joint, locked in plan_inputs:
                new = analyze_single_dof(mech, axes, input_joint, locked)
                ref = single_dof_result(single_dof_kernel(mech, axes, input_joint, locked), input_joint)
                _compare(new.relation_dict() | {"s": new.singularity.as_dict(), "r": new.ratio},
                         ref.relation_dict() | {"s": ref.singularity.as_dict(), "r": ref.ratio}, name)
    mech = load_mechanism("four-bar")
    nan = np.full((4, 3), np.nan)  # not a pose: the reference decides (its SVD refuses it)
    with pytest.raises(np.linalg.LinAlgError):
        single_dof_kernel(mech, nan)
    with pytest.raises(np.linalg.LinAlgError):
        analyze_single_dof(mech, nan)


@pytest.mark.parametrize("shape", [(3, 1), (3, 4), (4, 4), (7, 4), (3, 5), (6, 9), (12, 9), (9, 9)])
def test_jacobi_svd_against_lapack(shape: tuple[int, int]) -> None:
    rng = np.random.default_rng(7)
    m, n = shape
    for rank in range(min(m, n) + 1):
        a = rng.normal(size=(m, rank)) @ rng.normal(size=(rank, n)) if rank else np.zeros((m, n))
        s, v, ok = single_kernels._svd(np.ascontiguousarray(a), True)
        assert ok
        want = np.zeros(n)
        want[:min(m, n)] = np.linalg.svd(a, compute_uv=False)
        assert np.allclose(s, want, rtol=0, atol=1e-13 * max(1.0, want[0]))
        assert np.allclose(v.T @ v, np.eye(n), atol=1e-13)
        assert np.allclose(np.linalg.norm(a @ v, axis=0), s, atol=1e-13 * max(1.0, want[0]))
        assert np.array_equal(s, np.sort(s)[::-1])
        if rank < n:  # the last columns span the null space
            assert np.max(np.abs(a @ v[:, rank:])) <= 1e-13 * max(1.0, want[0])


def test_posing_directly_equals_with_axes() -> None:
    from dataclasses import fields

    from spherikin.model import Joint, Mechanism

    # posed() rebuilds these fields one by one: a new field must be added there too
    assert [f.name for f in fields(Mechanism)] == ["name", "frame", "links", "joints", "inputs", "output",
                                                   "description"]
    assert [f.name for f in fields(Joint)] == ["name", "type", "links", "axis", "at"]
    rng = np.random.default_rng(8)
    for name in builtin_names():
        mech = load_mechanism(name)
        for scale in (1.0, 1.0 + 1e-16, 3.7):
            axes = random_pose(rng, mech).axes * scale
            assert single.posed(mech, axes) == mech.with_axes(axes)
        for value in (0.0, np.nan, np.inf):
            bad = mech.axes.copy()
            bad[1, 1:] = value
            bad[1, 0] = 0.0
            with pytest.raises(SpecError, match=r"axes\[1\]"):
                single.posed(mech, bad)
        huge = mech.axes * 1e308  # finite: with_axes takes it
        assert single.posed(mech, huge) == mech.with_axes(huge)
        with pytest.raises(SpecError):
            single.posed(mech, mech.axes[:-1])


def test_grashof_of_the_posed_arcs_is_that_of_grashof_class() -> None:
    from spherikin.kinematics.grashof import four_bar_arcs, four_bar_roles, grashof_class

    mech = load_mechanism("four-bar")
    for value in (0.0, 0.7, 2.5):
        r = analyze(mech, {"A": value})
        g = grashof_class(four_bar_arcs(r.mechanism), four_bar_roles(mech).links)
        assert r.grashof is not None and r.grashof.kind == g.kind and r.grashof.full_turn == g.full_turn
        assert r.grashof.reduced == pytest.approx(g.reduced, abs=1e-13)
