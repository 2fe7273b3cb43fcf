"""Single-dof relation and singularities against the velocity analysis and the rank truth.

The truth used here is computed in the tests themselves: the null space of the loop
equations (scipy.linalg.null_space), the output angular velocity of that motion, and
determinants of the square Gosselin-Angeles systems [M; E_in] (type II) and [M; e_out]
(type I). Singular poses are constructed by moving one joint axis along a one-parameter
family and locating a sign change of such a determinant with Brent's method: any set of
axes is a pose, so this constructs singular poses of any mechanism.
"""

from __future__ import annotations

import zlib

import numpy as np
import pytest
from scipy.linalg import null_space
from scipy.optimize import brentq

from randmech import null_space_type
from spherikin import geometry
from spherikin.analysis import analyze_single_dof
from spherikin.backends.reference import SubArrays, single_dof_kernel
from spherikin.kinematics.velocity import loop_equations, relative_velocity_map, selector
from spherikin.model import Mechanism
from spherikin.spec import builtin_names, load_mechanism, mechanism_from_dict

# ---------------------------------------------------------------------- test mechanisms


def _mech(links, joints, output, inputs=("J0",)) -> Mechanism:
    return mechanism_from_dict(
        {
            "spherikin": 1,
            "frame": links[0],
            "links": list(links),
            "joints": [
                {"name": f"J{k}", "type": "revolute", "links": list(pair), "axis": [0.0, 0.0, 1.0]}
                for k, pair in enumerate(joints)
            ],
            "inputs": [{"joint": j} for j in inputs],
            "output": {"link": output[0], "reference": output[1]},
        }
    )


FOUR_BAR = (("0", "1", "2", "3"), (("0", "1"), ("1", "2"), ("2", "3"), ("3", "0")))
WATT = (
    ("0", "1", "2", "3", "4", "5"),
    (("0", "1"), ("1", "2"), ("2", "3"), ("3", "0"), ("2", "4"), ("4", "5"), ("5", "3")),
)
STEPHENSON = (
    ("0", "1", "2", "3", "4", "5"),
    (("0", "1"), ("1", "2"), ("2", "3"), ("3", "0"), ("0", "4"), ("4", "5"), ("5", "2")),
)

#: (topology, output link, reference): f = k and f != k cases, primary and secondary output poles.
CASES = [
    (FOUR_BAR, ("3", "0")),
    (FOUR_BAR, ("2", "0")),
    (FOUR_BAR, ("3", "2")),
    (FOUR_BAR, ("2", "3")),
    (WATT, ("5", "0")),
    (WATT, ("4", "0")),
    (WATT, ("5", "1")),
    (WATT, ("4", "3")),
    (STEPHENSON, ("5", "0")),
    (STEPHENSON, ("4", "1")),
    (STEPHENSON, ("3", "5")),
]


def random_axes(rng: np.random.Generator, n: int, batch: tuple[int, ...] = ()) -> np.ndarray:
    return geometry.normalize(rng.normal(size=(*batch, n, 3)))


def velocity_truth(mech: Mechanism, axes: np.ndarray, input_joint: str, locked=()) -> tuple[float, np.ndarray, float]:
    """Ratio (output rate about P_ok / input rate), omega_ok and input rate of the 1-dof motion."""
    m = loop_equations(mech, axes)
    if locked:
        m = np.vstack([m, selector(mech, list(locked))])
    ns = null_space(m)
    assert ns.shape[1] == 1
    x = ns[:, 0]
    omega = relative_velocity_map(mech, mech.output.link, mech.output.reference, axes) @ x
    thetadot = x[mech.joint_index[input_joint]]
    return float(np.linalg.norm(omega)), omega, float(thetadot)


def all_measures(k: SubArrays, idx=()) -> np.ndarray:
    return np.array([k.measures[c][idx] for c in ("8a", "8b", "9a", "9b")] + [k.rank_I[idx], k.rank_II[idx]])


def builtin_single_dof_cases():
    """Every built-in as 1-dof mechanisms: itself, or each sub-mechanism (others locked)."""
    out = []
    for name in builtin_names():
        mech = load_mechanism(name)
        for inp in mech.inputs:
            out.append((name, mech, inp, tuple(o for o in mech.inputs if o != inp)))
    return out


# ---------------------------------------------------------------------- relation vs velocity


def test_relation_matches_velocity_analysis_at_random_poses():
    """>= 1000 random poses: the pole relation's ratio equals the velocity analysis's."""
    rng = np.random.default_rng(20261213)
    compared = 0
    worst = 0.0
    jobs = [(_mech(top[0], top[1], out), "J0", ()) for top, out in CASES]
    jobs += [(mech, inp, locked) for _, mech, inp, locked in builtin_single_dof_cases()]
    per_job = 1400 // len(jobs) + 1
    for mech, inp, locked in jobs:
        axes = random_axes(rng, len(mech.joints), (per_job,))
        k = single_dof_kernel(mech, axes, inp, locked)
        for n in range(per_job):
            if np.min(all_measures(k, n)) <= 1e-3:
                continue
            _, omega, thetadot = velocity_truth(mech, axes[n], inp, locked)
            p_ok = k.P_ok[n]
            truth = float(omega @ p_ok) / thetadot
            got = k.ratio_poles[n]
            err = abs(got - truth) / max(1.0, abs(truth))
            worst = max(worst, err)
            assert err < 1e-9, (mech.name, n, got, truth)
            # the pole P_ok is the output's rotation axis
            assert np.linalg.norm(np.cross(omega, p_ok)) <= 1e-9 * max(1.0, np.linalg.norm(omega))
            compared += 1
    assert compared >= 1000, compared
    assert worst < 1e-9


def test_relation_sign_of_input_axis_as_written():
    """Reversing the input joint's axis (as written) reverses the ratio."""
    rng = np.random.default_rng(7)
    mech = _mech(*FOUR_BAR, ("3", "0"))
    axes = random_axes(rng, 4)
    flipped = axes.copy()
    flipped[0] *= -1.0
    r1 = analyze_single_dof(mech, axes).ratio
    r2 = analyze_single_dof(mech, flipped).ratio
    assert r1 is not None and r2 is not None
    assert r2 == pytest.approx(-r1, rel=1e-12)


def test_batched_equals_looped():
    rng = np.random.default_rng(3)
    mech = _mech(*WATT, ("5", "1"))
    axes = random_axes(rng, 7, (40,))
    batched = single_dof_kernel(mech, axes, "J0")
    for n in range(40):
        one = single_dof_kernel(mech, axes[n], "J0")
        for key in ("ratio", "ratio_poles", "a", "b", "rank_I", "rank_II", "P_oi"):
            np.testing.assert_allclose(getattr(batched, key)[n], getattr(one, key), rtol=1e-12, atol=1e-14,
                                       equal_nan=True)
        for cond in ("8a", "9b"):
            np.testing.assert_allclose(batched.measures[cond][n], one.measures[cond], rtol=1e-12, atol=1e-14)
        assert batched.type[n] == one.type


def test_erratum_equation_7_is_not_an_identity():
    """Eq. (7) as printed: a = b whenever f = k, and a x w_if != b x w_ok (docs/method.md)."""
    rng = np.random.default_rng(11)
    mech = _mech(*FOUR_BAR, ("3", "0"))
    axes = random_axes(rng, 4)
    k = single_dof_kernel(mech, axes, "J0")
    p10, p30, p31 = k.P_if, k.P_of, k.P_oi
    a = np.cross(p30 - p10, p31 - p10)
    b = np.cross(p30 - p10, p31 - p30)
    np.testing.assert_allclose(a, b, atol=1e-15)
    _, omega_30, thetadot = velocity_truth(mech, axes, "J0")
    omega_10 = thetadot * axes[0]
    assert np.linalg.norm(np.cross(a, omega_10) - np.cross(b, omega_30)) > 1e-3


# ---------------------------------------------------------------------- constructed singular poses


def det_type_ii(mech: Mechanism, axes: np.ndarray, inp: str, locked=()) -> float:
    """det [M; E_locked; E_in]: zero where the inputs locked still allow a motion."""
    rows = [loop_equations(mech, axes), selector(mech, list(locked) + [inp])]
    return float(np.linalg.det(np.vstack(rows)))


def det_type_i(mech: Mechanism, axes: np.ndarray, locked=(), direction=None) -> float:
    """det [M; E_locked; d . Omega_ok]: zero where the output (rate about d) locked allows a motion."""
    om = relative_velocity_map(mech, mech.output.link, mech.output.reference, axes)
    rows = [loop_equations(mech, axes), selector(mech, list(locked)), (direction @ om)[None, :]]
    return float(np.linalg.det(np.vstack([r for r in rows if r.size])))


def family(axes: np.ndarray, joint: int, turn_axis: np.ndarray):
    def at(t: float) -> np.ndarray:
        out = axes.copy()
        out[joint] = geometry.rotation_matrix(turn_axis, t) @ axes[joint]
        return out

    return at


def locate(g, at, rng) -> float | None:
    ts = np.linspace(-np.pi, np.pi, 181)
    vals = np.array([g(at(t)) for t in ts])
    for t0, t1, v0, v1 in zip(ts[:-1], ts[1:], vals[:-1], vals[1:]):
        if np.sign(v0) != np.sign(v1) and np.isfinite(v0) and np.isfinite(v1):
            return brentq(lambda t: g(at(t)), t0, t1, xtol=1e-15, rtol=1e-15, maxiter=200)
    return None


def constructed(mech: Mechanism, inp: str, locked, kind: str, rng, tries: int = 40):
    """A pose where the determinant of the type `kind` changes sign, by moving one axis."""
    locked_idx = {mech.joint_index[j] for j in locked}
    movable = [j for j in range(len(mech.joints)) if j not in locked_idx]
    for _ in range(tries):
        axes = mech.axes + 0.0
        joint = int(rng.choice(movable))
        at = family(axes, joint, geometry.normalize(rng.normal(size=3)))
        base = analyze_single_dof(mech, axes, inp, locked)
        if kind == "II":

            def g(x):
                return det_type_ii(mech, x, inp, locked)

        else:
            d = base.poles["P_ok"]
            if d is None:
                continue

            def g(x, d=d):
                return det_type_i(mech, x, locked, d)

        t = locate(g, at, rng)
        if t is None:
            continue
        pose = at(t)
        res = analyze_single_dof(mech, pose, inp, locked)
        if res.singularity.type in (kind, "III"):
            return pose, at, t
    return None


def _joined(mech: Mechanism, a: str, b: str) -> bool:
    return any(set(j.links) == {a, b} for j in mech.joints)


def truth_type(mech: Mechanism, axes: np.ndarray, inp: str, locked=()) -> str:
    """The Gosselin-Angeles type of the single-dof (sub-)mechanism, from null spaces."""
    return null_space_type(mech, axes, [inp], locked)


@pytest.mark.parametrize("kind", ["I", "II"])
@pytest.mark.parametrize("name,inp,locked", [(n, i, lk) for n, _, i, lk in builtin_single_dof_cases()])
def test_constructed_singular_poses_of_builtins(name, inp, locked, kind):
    """At constructed singular poses the paper's conditions and the rank truth agree with the
    null-space truth; 1e-6 away both say none."""
    mech = load_mechanism(name)
    rng = np.random.default_rng(zlib.crc32(f"{name}/{inp}/{kind}".encode()))
    if kind == "I" and _joined(mech, mech.output.link, mech.joints[mech.joint_index[inp]].links[1]):
        # (8b) P_oi = P_ik would make two joint axes coincide: two conditions, which a
        # one-parameter family of poses does not meet (e.g. the 5R with A1 locked: the output
        # is pinned to the input link by a joint). Section 6.1 finds no type I there either.
        pytest.skip("type I needs two joint axes to coincide in this sub-mechanism")
    found = constructed(mech, inp, locked, kind, rng)
    assert found is not None, f"no {kind} singular pose found for {name}"
    pose, at, t = found
    res = analyze_single_dof(mech, pose, inp, locked)
    truth = truth_type(mech, pose, inp, locked)
    assert res.singularity.type == truth
    assert truth in (kind, "III")
    # the pole conditions see it too (paper_type), or the disagreement is explained
    if res.singularity.paper_type != res.singularity.type:
        assert res.singularity.note
    else:
        assert res.singularity.conditions
    # near-singular: find an offset with measure about 1e-6, both say none
    checked = 0
    for sign in (+1, -1):
        for dt in (1e-6, 3e-6, 1e-5, 3e-5):
            near = analyze_single_dof(mech, at(t + sign * dt), inp, locked)
            ms = near.singularity.measures
            if 1e-7 < min(ms.values()) < 1e-4:
                assert near.singularity.type == "none"
                assert near.singularity.paper_type == "none"
                assert truth_type(mech, at(t + sign * dt), inp, locked) == "none"
                checked += 1
                break
    assert checked == 2


# ---------------------------------------------------------------------- four-bar, by geometry


def _on_circle(p, q, angle):
    n = geometry.normalize(np.cross(p, q))
    return np.cos(angle) * p + np.sin(angle) * np.cross(n, p)


@pytest.mark.parametrize("seed", range(10))
def test_four_bar_types_by_geometry(seed):
    """Type I: crank and coupler aligned; II: coupler and rocker aligned; III: all four joints
    on one great circle. Conditions 8b, 9b, both; rank truth the same."""
    rng = np.random.default_rng(seed)
    mech = _mech(*FOUR_BAR, ("3", "0"))
    a, b, d = geometry.normalize(rng.normal(size=(3, 3)))
    type_i = np.array([a, b, _on_circle(a, b, rng.uniform(0.3, 2.8)), d])
    type_ii = np.array([a, b, _on_circle(d, b, rng.uniform(0.3, 2.8)), d])
    type_iii = np.array([a, _on_circle(a, d, 0.7), _on_circle(a, d, 2.1), d])
    for axes, kind, conditions in ((type_i, "I", ["8b"]), (type_ii, "II", ["9b"]), (type_iii, "III", ["8b", "9b"])):
        res = analyze_single_dof(mech, axes)
        assert res.singularity.type == kind == truth_type(mech, axes, "J0")
        assert res.singularity.paper_type == kind
        assert res.singularity.conditions == conditions
    res_i = analyze_single_dof(mech, type_i)
    assert res_i.ratio == 0.0
    assert analyze_single_dof(mech, type_ii).ratio is None
    # (8b) is P_31 = P_10 at type I, (9b) P_31 = P_30 at type II
    assert geometry.axis_angle(res_i.poles["P_oi"], res_i.poles["P_if"]) < 1e-9
    res_ii = analyze_single_dof(mech, type_ii)
    assert geometry.axis_angle(res_ii.poles["P_oi"], res_ii.poles["P_of"]) < 1e-9
    # type III: P_31 is not determined
    assert analyze_single_dof(mech, type_iii).poles["P_oi"] is None


def test_common_factor_is_discarded_and_explained():
    """f = k with P_of = P_if (the paper's common factor): no singularity by the truth; the
    conditions 8a = 9a are shown and the note says why."""
    rng = np.random.default_rng(5)
    mech = _mech(*FOUR_BAR, ("3", "0"))
    a, b, c = geometry.normalize(rng.normal(size=(3, 3)))
    axes = np.array([a, b, c, a])  # rocker pivot on the crank pivot: P_30 = P_10
    res = analyze_single_dof(mech, axes)
    assert truth_type(mech, axes, "J0") == "none" == res.singularity.type
    assert "8a" in res.singularity.conditions and "9a" in res.singularity.conditions
    assert res.singularity.note
    _, omega, thetadot = velocity_truth(mech, axes, "J0")
    assert res.ratio == pytest.approx(float(omega @ geometry.to_positive_shell(a)) / thetadot, rel=1e-9)


def test_ratio_defined_across_idle_motions():
    """A four-bar with C on B and D on A: the coupler spins idly about B (dof 2 > Gruebler 1),
    yet every motion turns the rocker with the crank: the ratio is defined and equals the
    one of every null-space motion."""
    rng = np.random.default_rng(21)
    mech = _mech(*FOUR_BAR, ("3", "0"))
    a, b = geometry.normalize(rng.normal(size=(2, 3)))
    axes = np.array([a, b, b, a])
    res = analyze_single_dof(mech, axes)
    ns = null_space(loop_equations(mech, axes))
    assert ns.shape[1] == 2
    om = relative_velocity_map(mech, "3", "0", axes) @ ns
    p_ok = geometry.to_positive_shell(a)
    ratios = (p_ok @ om) / ns[mech.joint_index["J0"]]
    assert np.ptp(ratios) < 1e-12
    assert res.singularity.type == "none" == truth_type(mech, axes, "J0")
    assert res.ratio == pytest.approx(float(ratios[0]), rel=1e-12)



# ---------------------------------------------------------------------- built-ins, by geometry


def _onto_circle(axes: np.ndarray, mech: Mechanism, moved: str, through: tuple[str, str]) -> np.ndarray:
    """Put joint `moved` on the great circle through joints `through` (the links aligned)."""
    j = mech.joint_index
    out = axes.copy()
    n = geometry.normalize(np.cross(axes[j[through[0]]], axes[j[through[1]]]))
    out[j[moved]] = geometry.normalize(axes[j[moved]] - (axes[j[moved]] @ n) * n)
    return out


#: (built-in, joint moved, the two joints whose great circle it is put on, expected type)
ALIGNED = [
    ("slider-crank", "C", ("A", "B"), "I"),  # crank and rod aligned: the block's dead centre
    ("slider-crank", "B", ("C", "S"), "II"),  # the rod's circle through the guide's pole: rod perpendicular to the guide
    ("watt", "C", ("A", "B"), "I"),  # crank and coupler aligned: the rocker, hence the output, stands still
    ("watt", "F", ("D", "E"), "I"),  # rocker and rod aligned: the output's dead centre
    ("watt", "C", ("B", "D"), "II"),  # coupler and rocker aligned: the crank's dead centre
    ("watt", "F", ("E", "G"), "II"),  # rod and output aligned: the output moves with the crank locked
    ("stephenson", "F", ("E", "G"), "II"),  # rod and output aligned
    ("stephenson", "C", ("B", "D"), "II"),  # coupler and rocker aligned
]


@pytest.mark.parametrize("name,moved,through,kind", ALIGNED)
def test_builtin_aligned_links(name, moved, through, kind):
    mech = load_mechanism(name)
    axes = _onto_circle(mech.axes, mech, moved, through)
    res = analyze_single_dof(mech, axes)
    assert res.singularity.type == kind == truth_type(mech, axes, mech.inputs[0])
    assert res.singularity.paper_type == kind
    assert res.singularity.conditions == (["8b"] if kind == "I" else ["9b"])


@pytest.mark.parametrize("name", ["four-bar", "slider-crank"])
def test_single_loop_builtins_type_iii_all_joints_on_one_circle(name):
    mech = load_mechanism(name)
    first, second = mech.joints[0].name, mech.joints[1].name
    axes = mech.axes
    for j in mech.joints[2:]:
        axes = _onto_circle(axes, mech, j.name, (first, second))
    res = analyze_single_dof(mech, axes)
    assert res.singularity.type == "III" == truth_type(mech, axes, mech.inputs[0]) == res.singularity.paper_type
    assert res.poles["P_oi"] is None


def test_note_of_the_discarded_common_factor_claims_no_singularity_only_where_there_is_none():
    """With f = k and P_of = P_if (8a = 9a), the note names the discarded factor; it says
    "no singularity" only where the rank truth finds none."""
    from dataclasses import replace

    from spherikin.analysis import _note_1dof

    k = single_dof_kernel(_mech(*FOUR_BAR, ("3", "0")), random_axes(np.random.default_rng(2), 4), "J0")
    assert k.same_reference
    none = _note_1dof(k, ["8a"], "none", "none")
    assert none is not None and "common factor" in none and "no singularity" in none
    for kind in ("I", "II", "III"):
        note = _note_1dof(k, ["8a"], kind, kind)
        assert note is not None and "common factor" in note and "no singularity" not in note
    assert _note_1dof(replace(k, same_reference=False), ["8a"], "III", "III") is None
