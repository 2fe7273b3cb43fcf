"""Position analysis: solving poses, tracking branches, dead centres, assembly modes.

Independent truths used here:

- the pose constructions of :mod:`spherikin.families`, which give both assembly modes of
  the four-bar, slider-crank and 5R at any input (they share the circle intersection of
  :mod:`spherikin.geometry`, checked there against its defining equations, but not the
  dyad decomposition, the link frames or the input rotations of the closed form);
- the closed-form dead centres of a spherical four-bar (two links in line: the arc
  between their outer joints is the sum or difference of their arcs), solved here;
- the velocity analysis of :mod:`spherikin.kinematics.velocity` against finite differences;
- the Agile Eye's 8 real direct-kinematics solutions, each checked against the leg
  conditions written out here;
- the numeric multi-start search against the closed forms, and the continuation
  against the closed-form mode of the file's branch.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from scipy.optimize import brentq

import randmech
from spherikin import families
from spherikin.errors import AssemblyError, InputError
from spherikin.kinematics.velocity import velocity_analysis
from spherikin.model import Mechanism
from spherikin.position import (
    UnreachableInputError,
    assembly_modes,
    circle_intersection,
    closed_form_modes,
    dyad_plan,
    find_assembly_modes,
    solve_inputs,
    solve_inputs_batch,
    solve_pose,
    trace_path,
)
from spherikin.spec import builtin_names, load_mechanism, mechanism_from_dict

deg = math.radians

# A Grashof crank-rocker: shortest arc (crank 20) + longest (ground 60) <= the other two (95).
CRANK_ROCKER = {"ground": deg(60), "crank": deg(20), "coupler": deg(50), "rocker": deg(45)}
THETA0 = deg(30)
SLIDER = {"ground": deg(50), "crank": deg(20), "coupler": deg(60), "rocker": deg(80)}
FIVE_R = {"ground": deg(50), "proximal1": deg(40), "distal1": deg(60), "distal2": deg(60),
          "proximal2": deg(40)}
FIVE_R_INPUTS = (deg(80), deg(-80))


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues, written here (right-handed about a unit axis)."""
    k = np.asarray(axis, dtype=float)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def four_bar(branch: int = 1, theta: float = THETA0, input_joint: str = "A") -> Mechanism:
    data = families.four_bar(**CRANK_ROCKER, input_angle=theta, branch=branch)
    data["inputs"] = [{"joint": input_joint}]
    return mechanism_from_dict(data)


def family_poses(kind: str, values: dict[str, float]) -> list[np.ndarray]:
    """Both modes of a family pose at the inputs turned by `values` (where they close)."""
    out = []
    for branch in (1, -1):
        try:
            if kind == "four-bar":
                data = families.four_bar(**CRANK_ROCKER, input_angle=THETA0 + values["A"], branch=branch)
            elif kind == "slider-crank":
                data = families.slider_crank(**SLIDER, input_angle=THETA0 + values["A"], branch=branch)
            else:  # both input angles are absolute joint angles, right-handed about A1 and A2
                data = families.five_r(**FIVE_R, input_angle1=FIVE_R_INPUTS[0] + values["A1"],
                                       input_angle2=FIVE_R_INPUTS[1] + values["A2"], branch=branch)
        except InputError:
            continue
        out.append(mechanism_from_dict(data).axes)
    return out


def family_mechanism(kind: str, branch: int = 1) -> Mechanism:
    if kind == "four-bar":
        return four_bar(branch)
    if kind == "slider-crank":
        return mechanism_from_dict(families.slider_crank(**SLIDER, input_angle=THETA0, branch=branch))
    return mechanism_from_dict(families.five_r(**FIVE_R, input_angle1=FIVE_R_INPUTS[0],
                                               input_angle2=FIVE_R_INPUTS[1], branch=branch))


def match(a: np.ndarray, b: np.ndarray, atol: float) -> bool:
    """Whether two sets of poses (m, J, 3) are the same up to order."""
    if len(a) != len(b):
        return False
    return all(np.min(np.max(np.abs(b - pose), axis=(-1, -2))) <= atol for pose in a)


def rocker_dead_centres(mech: Mechanism) -> tuple[float, float]:
    """First dead centre of input D (links [rocker, ground]) in each direction, closed form.

    Crank and coupler in line: the arc from A to C is AB + BC or |AB - BC|. Turning
    input D by phi turns the rocker by -phi about D relative to the ground, so
    C(phi) = Rot(D, -phi) C0 and A . C(phi) = k0 + k1 cos(phi) - k2 sin(phi).
    """
    a, b, c0, d = mech.axes
    ab, bc = math.acos(a @ b), math.acos(b @ c0)
    k0 = (a @ d) * (c0 @ d)
    k1 = a @ c0 - k0
    k2 = a @ np.cross(d, c0)
    roots = []
    for target in (math.cos(ab + bc), math.cos(abs(ab - bc))):
        amp = math.hypot(k1, k2)
        if abs(target - k0) <= amp:
            base, width = math.atan2(-k2, k1), math.acos((target - k0) / amp)
            roots += [base + width, base - width]
    up = min(r % (2 * math.pi) for r in roots)
    down = -min((-r) % (2 * math.pi) for r in roots)
    return up, down


# ---------------------------------------------------------------------- closed forms vs numeric
@pytest.mark.parametrize("kind", ["four-bar", "slider-crank", "5r"])
def test_closed_form_equals_numeric_and_family_construction(kind: str) -> None:
    mech = family_mechanism(kind)
    assert dyad_plan(mech) is not None
    rng = np.random.default_rng(11)
    n_both = 0
    for k in range(24):
        if kind == "5r":
            values = {"A1": float(rng.uniform(-1.5, 1.5)), "A2": float(rng.uniform(-1.5, 1.5))}
        else:
            values = {"A": 2 * math.pi * k / 24 + float(rng.uniform(0, 0.2))}
        cf = closed_form_modes(mech, values)
        modes = cf.axes[cf.valid]
        expected = family_poses(kind, values)
        assert match(modes, np.array(expected).reshape(-1, len(mech.joints), 3), 1e-9), values
        numeric = assembly_modes(mech, values, method="numeric", seed=k)
        assert match(modes, numeric, 1e-9), values
        n_both += len(modes) == 2
    assert n_both >= 12  # both modes were compared at many inputs


@pytest.mark.parametrize("kind", ["four-bar", "slider-crank", "5r"])
@pytest.mark.parametrize("branch", [1, -1])
def test_continuation_follows_the_closed_form_branch(kind: str, branch: int) -> None:
    """Numeric continuation on each assembly mode equals that mode's closed form."""
    mech = family_mechanism(kind, branch)
    rng = np.random.default_rng(3)
    if kind == "5r":
        walk = np.cumsum(rng.uniform(-0.08, 0.08, (30, 2)), axis=0)
        path = {"A1": walk[:, 0], "A2": walk[:, 1]}
    else:
        path = {"A": np.linspace(0.0, 2 * math.pi, 40)}
    result = trace_path(mech, path)
    cf = closed_form_modes(mech, path)
    same = cf.axes[:, cf.file_mode]
    reached = result.reached
    assert reached.sum() >= 20
    assert np.max(np.abs(result.axes[reached] - same[reached])) <= 1e-10
    for k in np.nonzero(reached)[0]:
        assert any(np.max(np.abs(result.axes[k] - p)) <= 1e-9 for p in family_poses(kind, {
            name: float(v[k]) for name, v in path.items()}))


# ---------------------------------------------------------------------- full turn
@pytest.mark.parametrize("branch", [1, -1])
def test_full_crank_turn_of_a_grashof_crank_rocker_returns_to_the_start(branch: int) -> None:
    mech = four_bar(branch)
    for turns in (1, -1, 3):
        sol = solve_pose(mech, {"A": 2 * math.pi * turns})
        assert sol.success and sol.residual < 1e-12
        np.testing.assert_allclose(sol.axes, mech.axes, atol=1e-10)
        assert sol.joint_angles[0] == pytest.approx(2 * math.pi * turns, abs=1e-12)
    result = trace_path(mech, {"A": np.linspace(0.0, 2 * math.pi, 73)})
    assert result.reached.all() and not result.dead_centres
    jumps = np.max(np.linalg.norm(np.diff(result.axes, axis=0), axis=-1))
    assert jumps < 2 * math.sin(deg(10) / 2)  # every axis moves continuously (5-degree input steps)
    np.testing.assert_allclose(result.axes[-1], mech.axes, atol=1e-10)
    # the rocker's angle (joint D) returns too: the motion is a closed loop
    assert abs(result.joint_angles[-1, 3] - result.joint_angles[0, 3]) < 1e-9


# ---------------------------------------------------------------------- finite differences
def _fd_mechanisms() -> list[Mechanism]:
    rng = np.random.default_rng(21)
    out = [four_bar(), family_mechanism("5r"), family_mechanism("slider-crank"),
           randmech.random_watt(rng), randmech.random_stephenson(rng)]
    out += [load_mechanism(name) for name in builtin_names()]
    return out


@pytest.mark.parametrize("mech", _fd_mechanisms(), ids=lambda m: m.name or "mechanism")
def test_finite_differences_of_solved_poses_equal_the_velocity_analysis(mech: Mechanism) -> None:
    base = {name: 0.05 * (k + 1) for k, name in enumerate(mech.inputs)}
    sol = solve_pose(mech, base)
    if not sol.success:  # a random pose may sit near a dead centre: go the other way
        base = {name: -v for name, v in base.items()}
        sol = solve_pose(mech, base)
    assert sol.success, sol.reason
    at = mech.with_axes(sol.axes)
    h = 1e-5
    jl = mech.topology.joint_links
    for name in mech.inputs:
        plus = solve_inputs(mech, {**base, name: base[name] + h})
        minus = solve_inputs(mech, {**base, name: base[name] - h})
        fd = (plus - minus) / (2 * h)
        others = [n for n in mech.inputs if n != name]
        va = velocity_analysis(at, locked=others)
        assert va.dof == 1
        rates = va.motions[:, 0] / va.motions[mech.joint_index[name], 0]
        omega = va.link_map @ rates  # (L, 3)
        expected = np.cross(omega[jl[:, 0]], sol.axes)
        assert np.linalg.norm(fd - expected) <= 1e-6 * np.linalg.norm(expected), name


# ---------------------------------------------------------------------- dead centres
def test_rocker_driven_past_its_limit_stops_at_the_located_dead_centre() -> None:
    mech = four_bar(input_joint="D")
    up, down = rocker_dead_centres(mech)
    assert 0 < up < math.pi and -math.pi < down < 0
    a_idx, c_idx = 0, 2
    for limit, sign in ((up, 1.0), (down, -1.0)):
        path = sign * np.linspace(0.0, abs(limit) + deg(10), 41)
        result = trace_path(mech, {"D": path})
        before = np.abs(path) < abs(limit)
        assert np.array_equal(result.reached, before)
        dc = result.dead_centre
        assert dc is not None and len(result.dead_centres) == 1
        assert dc.values["D"] == pytest.approx(limit, abs=1e-10)
        # crank and coupler are in line there, and the loop equations with D locked lose rank
        ab = math.acos(mech.axes[0] @ mech.axes[1])
        bc = math.acos(mech.axes[1] @ mech.axes[2])
        arc = math.acos(np.clip(dc.axes[a_idx] @ dc.axes[c_idx], -1, 1))
        assert min(abs(arc - (ab + bc)), abs(arc - abs(ab - bc))) < 1e-6
        assert dc.sigma_min < 1e-8
        assert velocity_analysis(mech.with_axes(dc.axes), locked=["D"], tol=1e-7).dof == 1
        # no branch jump: every reached pose is the closed-form mode of the file's pose
        cf = closed_form_modes(mech, {"D": path})
        mode = cf.axes[:, cf.file_mode]
        assert np.max(np.abs(result.axes[before] - mode[before])) < 1e-10
        assert "beyond the dead centre" in result.reasons[-1]


def test_path_past_the_dead_centre_and_back_stays_on_its_branch() -> None:
    mech = four_bar(input_joint="D")
    up, _ = rocker_dead_centres(mech)
    out = np.linspace(0.0, up + deg(8), 30)
    path = np.concatenate([out, out[::-1], -out[1:10]])
    result = trace_path(mech, {"D": path})
    assert np.array_equal(result.reached, path < up)
    assert len(result.dead_centres) == 1
    cf = closed_form_modes(mech, {"D": path})
    mode = cf.axes[:, cf.file_mode]
    ok = result.reached
    assert np.max(np.abs(result.axes[ok] - mode[ok])) < 1e-10
    first_back = len(out)
    np.testing.assert_allclose(result.axes[2 * len(out) - 1], mech.axes, atol=1e-10)
    assert result.reached[first_back:].sum() > 0


def test_crank_of_a_non_grashof_four_bar_stops_where_coupler_and_rocker_align() -> None:
    data = families.four_bar(ground=deg(60), crank=deg(40), coupler=deg(30), rocker=deg(35),
                             input_angle=deg(20), branch=1)
    mech = mechanism_from_dict(data)
    sol = solve_pose(mech, {"A": deg(300)})
    assert not sol.success and sol.dead_centre is not None
    dc = sol.dead_centre
    b, d = dc.axes[1], dc.axes[3]
    bc, cd = math.acos(mech.axes[1] @ mech.axes[2]), math.acos(mech.axes[2] @ mech.axes[3])
    arc = math.acos(np.clip(b @ d, -1, 1))
    assert min(abs(arc - (bc + cd)), abs(arc - abs(bc - cd))) < 1e-6
    # independent: B(theta) = Rot(A, theta) B0 meets the arc condition at the located value
    a_axis, b0, d0 = mech.axes[0], mech.axes[1], mech.axes[3]
    theta = dc.values["A"]
    arc_theta = math.acos(np.clip((rotation(a_axis, theta) @ b0) @ d0, -1, 1))
    assert min(abs(arc_theta - (bc + cd)), abs(arc_theta - abs(bc - cd))) < 1e-9
    with pytest.raises(UnreachableInputError, match=r"input A = 300 deg is beyond the dead centre at") as info:
        solve_inputs(mech, {"A": deg(300)})
    err = info.value
    assert isinstance(err, AssemblyError)
    assert err.input == "A" and err.value == pytest.approx(deg(300))
    assert err.dead_centre is not None and err.dead_centre.values["A"] == pytest.approx(theta)
    shown = float(re.search(r"dead centre at ([-0-9.e+]+) deg", str(err)).group(1))
    assert shown == pytest.approx(math.degrees(theta), abs=1e-6)


def test_unreachable_input_error_names_input_value_and_dead_centre() -> None:
    mech = four_bar(input_joint="D")
    up, _ = rocker_dead_centres(mech)
    with pytest.raises(UnreachableInputError) as info:
        solve_inputs(mech, {"D": deg(120)})
    err = info.value
    assert err.input == "D" and err.value == pytest.approx(deg(120)) and err.reason == str(err)
    assert "input D = 120 deg is beyond the dead centre at " in str(err)
    shown = float(re.search(r"dead centre at ([-0-9.e+]+) deg", str(err)).group(1))
    assert shown == pytest.approx(math.degrees(up), abs=1e-6)
    assert "reached from the file's pose" in str(err)


def test_unreachable_input_error_keeps_structured_fields_and_pickles() -> None:
    import pickle

    mech = four_bar(input_joint="D")
    with pytest.raises(UnreachableInputError) as info:
        solve_inputs(mech, {"D": deg(120)})
    err = info.value
    assert err.values == {"D": pytest.approx(deg(120))}
    assert err.cause.startswith("beyond the dead centre at ") and err.reason.endswith(err.cause)
    assert "120" not in err.cause and "--" not in err.reason
    again = pickle.loads(pickle.dumps(err))
    assert isinstance(again, UnreachableInputError)
    assert (again.input, again.value, again.reason, again.cause) == (err.input, err.value, err.reason, err.cause)


def test_path_failures_group_by_cause_without_their_own_values() -> None:
    mech = four_bar(input_joint="D")
    up, down = rocker_dead_centres(mech)
    path = np.concatenate([np.linspace(0.0, up + deg(10), 12), np.linspace(0.0, down - deg(10), 12)])
    result = trace_path(mech, {"D": path})
    assert len(result.causes) == len(result) == len(result.reasons)
    for reached, reason, cause in zip(result.reached, result.reasons, result.causes):
        assert (cause is None) == bool(reached) == (reason == "")
        if cause is not None:
            assert reason.endswith(cause) and reason.startswith("input D = ")
            assert cause.startswith("beyond the dead centre at ")
    failed = {c for c in result.causes if c is not None}
    assert len(failed) == 2  # one cause per dead centre, whatever the step's own value
    assert len(result.dead_centres) == 2
    for dc in result.dead_centres:
        assert sum(f"at {math.degrees(dc.values['D']):.9g} deg" in c for c in failed) == 1


def test_position_errors_name_arguments_not_flags() -> None:
    mech = four_bar()
    for call in (lambda: solve_pose(mech, {"Z": 0.1}), lambda: trace_path(mech, {"A": [[0.0, 1.0]]}),
                 lambda: solve_pose(mech, {"A": math.nan}), lambda: find_assembly_modes(mech, {}, method="x"),
                 lambda: solve_inputs_batch(mech, {"A": "x"})):
        with pytest.raises(InputError) as info:
            call()
        assert "--" not in str(info.value) and info.value.argument in ("values", "path", "method")


def test_symmetric_5r_stops_at_the_branch_point_where_b1_meets_b2() -> None:
    """Equal arcs: driven symmetrically, B1 and B2 meet on the symmetry plane; there the
    dyad's circles coincide (a circle of poses), branches cross, and the path stops."""
    mech = family_mechanism("5r")
    a1, a2, b1 = mech.axes[0], mech.axes[1], mech.axes[2]
    normal = (a1 - a2) / np.linalg.norm(a1 - a2)  # of the plane of symmetry

    def side(t: float) -> float:  # B1 turned by -t about A1 (A2 turns by +t)
        return float(normal @ (rotation(a1, -t) @ b1))

    expected = brentq(side, 0.0, 2.0)
    sol = solve_pose(mech, {"A1": -1.2, "A2": 1.2})
    assert not sol.success
    dc = sol.dead_centre
    assert dc is not None and dc.kind == "branch point"
    assert dc.values["A2"] == pytest.approx(expected, abs=1e-8)
    assert dc.values["A1"] == pytest.approx(-expected, abs=1e-8)
    np.testing.assert_allclose(dc.axes[2], dc.axes[4], atol=1e-7)  # B1 = B2
    assert dc.sigma_min < 1e-7
    assert "branch point" in sol.reason
    batch = solve_inputs_batch(mech, {"A1": [-1.2, -0.3], "A2": [1.2, 0.3]})
    assert expected > 0.3
    assert batch.success.tolist() == [False, True]


def test_agile_eye_paths_stop_where_the_platform_axes_meet_the_base_axes() -> None:
    """The Agile Eye's self-motion sheet (every C_i along A_i) crosses the branch: the
    located branch point has the platform axes on the base axes, and batch = loop."""
    mech = mechanism_from_dict(families.agile_eye())
    values = {"A1": -1.2158683728249804, "A2": -0.8115983363493793, "A3": 1.1950288291475673}
    sol = solve_pose(mech, values)
    dc = sol.dead_centre
    assert not sol.success and dc is not None and dc.kind == "branch point"
    names = [j.name for j in mech.joints]
    for i in (1, 2, 3):
        a, c = dc.axes[names.index(f"A{i}")], dc.axes[names.index(f"C{i}")]
        assert np.linalg.norm(np.cross(a, c)) < 1e-7
    assert dc.sigma_min < 1e-8
    fine = trace_path(mech, {k: np.linspace(0, 1, 401) * v for k, v in values.items()})
    assert fine.dead_centre is not None
    assert max(abs(fine.dead_centre.values[k] - dc.values[k]) for k in values) < 1e-8
    batch = solve_inputs_batch(mech, {k: np.array([v, 0.5 * v]) for k, v in values.items()})
    assert batch.success.tolist() == [False, True]


# ---------------------------------------------------------------------- batch
def test_batch_equals_looped_solves() -> None:
    mech = four_bar(input_joint="D")
    up, down = rocker_dead_centres(mech)
    values = np.linspace(down - 0.2, up + 0.2, 24).reshape(4, 6)
    batch = solve_inputs_batch(mech, {"D": values})
    assert batch.axes.shape == (4, 6, 4, 3) and batch.success.shape == (4, 6)
    for idx in np.ndindex(values.shape):
        sol = solve_pose(mech, {"D": float(values[idx])})
        assert batch.success[idx] == sol.success
        if sol.success:
            np.testing.assert_allclose(batch.axes[idx], sol.axes, atol=1e-10)
            assert batch.residual[idx] < 1e-12
        else:
            assert np.isnan(batch.axes[idx]).all()
    assert batch.success.any() and not batch.success.all()
    five = family_mechanism("5r")
    grid = np.meshgrid(np.linspace(-1.2, 1.2, 5), np.linspace(-1.2, 1.2, 5), indexing="ij")
    batch = solve_inputs_batch(five, {"A1": grid[0], "A2": grid[1]})
    for idx in np.ndindex(grid[0].shape):
        sol = solve_pose(five, {"A1": float(grid[0][idx]), "A2": float(grid[1][idx])})
        assert batch.success[idx] == sol.success
        if sol.success:
            np.testing.assert_allclose(batch.axes[idx], sol.axes, atol=1e-10)


def test_batch_equals_looped_solves_without_a_single_dyad() -> None:
    """The vectorised numeric continuation (no closed-form shortcut): six-bars, 3-RRR."""
    rng = np.random.default_rng(17)
    mechs = [randmech.random_watt(rng), randmech.random_stephenson(rng), mechanism_from_dict(families.agile_eye())]
    for mech in mechs:
        values = {name: rng.uniform(-1.5, 1.5, 10) for name in mech.inputs}
        batch = solve_inputs_batch(mech, values)
        for k in range(10):
            sol = solve_pose(mech, {name: float(v[k]) for name, v in values.items()})
            assert batch.success[k] == sol.success, (mech.name, k, sol.reason)
            if sol.success:
                np.testing.assert_allclose(batch.axes[k], sol.axes, atol=1e-10)
                wrapped = np.angle(np.exp(1j * (batch.joint_angles[k] - sol.joint_angles)))
                assert np.max(np.abs(wrapped)) < 1e-9  # the same joint angles up to whole turns


def test_continuation_keeps_the_closed_form_branch_on_random_mechanisms() -> None:
    """On random four-bars, six-bars and 5Rs: a reached pose is the closed-form mode with
    the file's dyad signs; a path stopped by a dead centre stops where a dyad folds."""
    rng = np.random.default_rng(8)
    checked = stopped = 0
    for _ in range(40):
        mech = randmech.random_mechanism(rng)
        if dyad_plan(mech) is None:
            continue
        values = {name: float(rng.uniform(-2, 2)) for name in mech.inputs}
        sol = solve_pose(mech, values)
        cf = closed_form_modes(mech, values)
        if cf.file_mode is None:
            continue
        if sol.success:
            assert np.max(np.abs(sol.axes - cf.axes[cf.file_mode])) < 1e-10
            checked += 1
        else:
            dc = sol.dead_centre
            assert dc is not None, sol.reason
            at = closed_form_modes(mech, dc.values)
            assert np.nanmin(np.abs(at.discriminants[at.file_mode])) < 1e-7
            assert dc.sigma_min < 1e-7
            stopped += 1
    assert checked >= 10 and stopped >= 3


# ---------------------------------------------------------------------- assembly modes
def _agile_eye_conditions(mech: Mechanism, values: dict[str, float], pose: np.ndarray) -> float:
    """Largest violation of the Agile Eye's leg conditions, written out independently."""
    names = [j.name for j in mech.joints]
    a0 = {n: mech.axes[names.index(n)] for n in names}
    worst = 0.0
    c = [pose[names.index(f"C{i}")] for i in (1, 2, 3)]
    for i in (1, 2, 3):
        a, b = a0[f"A{i}"], rotation(a0[f"A{i}"], values[f"A{i}"]) @ a0[f"B{i}"]
        worst = max(worst, np.max(np.abs(pose[names.index(f"A{i}")] - a)), np.max(np.abs(pose[names.index(f"B{i}")] - b)))
        worst = max(worst, abs(c[i - 1] @ b))  # distal arc 90 degrees
    gram = np.array(c) @ np.array(c).T
    return max(worst, float(np.max(np.abs(gram - np.eye(3)))))


def test_agile_eye_has_eight_real_assembly_modes() -> None:
    mech = mechanism_from_dict(families.agile_eye())
    assert dyad_plan(mech) is None
    rng = np.random.default_rng(5)
    for _ in range(3):
        values = {f"A{i}": float(rng.uniform(-0.8, 0.8)) for i in (1, 2, 3)}
        modes = find_assembly_modes(mech, values)
        assert modes.method == "multi-start" and len(modes) == 8
        assert np.all(modes.residual < 1e-12)
        for pose in modes.axes:
            assert _agile_eye_conditions(mech, values, pose) < 1e-10
        assert modes.branch is not None
        np.testing.assert_allclose(modes.axes[modes.branch], solve_inputs(mech, values), atol=1e-10)


def test_builtin_3rrr_has_eight_modes_where_it_is_agile_eye_like() -> None:
    if "3-rrr" not in builtin_names():
        pytest.skip("no built-in 3-rrr")
    mech = load_mechanism("3-rrr")
    names = [j.name for j in mech.joints]
    ax = {n: mech.axes[i] for i, n in enumerate(names)}
    arcs = [ax[f"A{i}"] @ ax[f"B{i}"] for i in (1, 2, 3)] + [ax[f"B{i}"] @ ax[f"C{i}"] for i in (1, 2, 3)]
    platform = np.array([ax[f"C{i}"] for i in (1, 2, 3)])
    if max(abs(a) for a in arcs) > 1e-9 or np.max(np.abs(platform @ platform.T - np.eye(3))) > 1e-9:
        pytest.skip("the built-in 3-rrr is not Agile-Eye-like")
    values = {"A1": 0.2, "A2": -0.1, "A3": 0.3}
    modes = find_assembly_modes(mech, values)
    assert len(modes) == 8
    for pose in modes.axes:
        assert _agile_eye_conditions(mech, values, pose) < 1e-10


def test_numeric_search_finds_exactly_the_closed_form_modes() -> None:
    rng = np.random.default_rng(13)
    mechs = [load_mechanism(n) for n in builtin_names()]
    mechs += [randmech.random_mechanism(rng) for _ in range(12)]
    compared = 0
    for mech in mechs:
        if dyad_plan(mech) is None:
            continue
        values = {name: float(rng.uniform(-1, 1)) for name in mech.inputs}
        exact = find_assembly_modes(mech, values, mark_branch=False)
        numeric = find_assembly_modes(mech, values, method="numeric", mark_branch=False, seed=1)
        assert exact.method == "closed form" and numeric.method == "multi-start"
        assert match(exact.axes, numeric.axes, 1e-9), mech.name
        compared += len(exact) > 0
    assert compared >= 6


def test_dyad_plan_is_decided_by_topology_not_by_name() -> None:
    rng = np.random.default_rng(2)
    for _ in range(6):  # shuffled frames, link orders, joint orders, inputs
        assert dyad_plan(randmech.random_four_bar(rng)) is not None
        assert dyad_plan(randmech.random_five_bar(rng)) is not None
        assert dyad_plan(randmech.random_watt(rng)) is not None
    data = families.four_bar(**CRANK_ROCKER, input_angle=THETA0)
    data["name"] = "3-rrr"  # a misleading name changes nothing
    assert dyad_plan(mechanism_from_dict(data)) is not None
    assert dyad_plan(mechanism_from_dict(families.agile_eye(name="four-bar"))) is None


def test_circle_intersection_is_at_the_arcs_on_the_requested_side() -> None:
    rng = np.random.default_rng(4)
    p, q = randmech.random_unit_vectors(rng, 2)
    for sign in (1.0, -1.0):
        m, disc = circle_intersection(p, q, math.cos(0.9), math.cos(1.1), sign)
        if disc < 0:
            assert np.isnan(m).all()
            continue
        assert m @ p == pytest.approx(math.cos(0.9), abs=1e-14)
        assert m @ q == pytest.approx(math.cos(1.1), abs=1e-14)
        assert np.sign(np.linalg.det(np.stack([p, q, m]))) == sign
    m, _ = circle_intersection(p, q, 1.0, -1.0, 1.0)  # circles cannot meet: a point and its antipode
    assert np.isnan(m).all()


# ---------------------------------------------------------------------- validation
def test_bad_inputs_raise_input_errors() -> None:
    mech = four_bar()
    with pytest.raises(InputError, match="'Z' is not an input joint"):
        solve_pose(mech, {"Z": 0.1})
    with pytest.raises(InputError, match="finite"):
        solve_inputs(mech, {"A": float("nan")})
    with pytest.raises(InputError, match="solve_inputs_batch"):
        solve_pose(mech, {"A": [0.1, 0.2]})
    with pytest.raises(InputError, match="one-dimensional"):
        trace_path(mech, {"A": np.zeros((2, 2))})
    with pytest.raises(InputError, match="closed form does not apply"):
        find_assembly_modes(mechanism_from_dict(families.agile_eye()), {}, method="closed form")


def test_no_motion_returns_the_file_pose_and_modes_include_it() -> None:
    mech = four_bar(-1)
    np.testing.assert_allclose(solve_inputs(mech, {}), mech.axes, atol=1e-15)
    modes = find_assembly_modes(mech, {"A": 0.0})
    assert modes.branch == 0
    np.testing.assert_allclose(modes.axes[0], mech.axes, atol=1e-12)


def test_docstring_examples_run() -> None:
    import doctest
    import importlib
    import pkgutil

    import spherikin.position

    attempted = failed = 0
    for module in [spherikin.position, *(importlib.import_module(f"spherikin.position.{m.name}")
                                         for m in pkgutil.iter_modules(spherikin.position.__path__))]:
        result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
        attempted += result.attempted
        failed += result.failed
    assert attempted > 10 and failed == 0
