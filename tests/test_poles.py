"""Instant poles (spherikin.kinematics.poles) against Kennedy's theorem and an independent velocity analysis.

The truth used here is :func:`randmech.reference_velocities`: the joint equations
``omega[links[1]] - omega[links[0]] = thetadot_j u_j`` solved for every link velocity at
once, without the library's spanning tree, loop matrix or Kennedy construction.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from randmech import (
    TOPOLOGIES,
    Topology,
    mechanism_dict,
    mechanisms,
    random_five_bar,
    random_mechanism,
    random_unit_vectors,
    reference_velocities,
)
from spherikin import geometry
from spherikin.kinematics.poles import instant_poles, kennedy_poles, mechanism_kennedy_plan
from spherikin.model import Mechanism
from spherikin.spec import mechanism_from_dict

ONE_DOF = ("four-bar", "watt", "stephenson")
SEED = 2011
#: Poses closer than this to a rank change of the constraints, or to two links at relative
#: rest, are not "generic" (there a pole's direction is ill-conditioned for any method).
MIN_CONDITION = 1e-3
TOL = 1e-9


def _direction(w: np.ndarray) -> np.ndarray | None:
    """Unit direction of a relative angular velocity over a 1-dim motion basis, or None."""
    w = w[:, 0]
    n = np.linalg.norm(w)
    return None if n < 1e-9 else w / n


def _check_kennedy_triples(mech: Mechanism, poles) -> int:  # type: ignore[no-untyped-def]
    """Kennedy: P_ab, P_bc, P_ca on one great circle for every triple; returns the count checked."""
    checked = 0
    for a, b, c in itertools.combinations(mech.links, 3):
        pts = [poles.point(a, b), poles.point(b, c), poles.point(c, a)]
        if any(p is None for p in pts):
            continue
        det = float(geometry.triple_product(*pts))
        assert abs(det) < TOL, f"Kennedy fails for {a}, {b}, {c}: det = {det:.3g}"
        checked += 1
    return checked


def _check_against_reference(mech: Mechanism, locked: tuple[str, ...] = ()) -> dict[str, int]:
    """Every pole against the reference velocity analysis (with `locked` rows)."""
    ref = reference_velocities(mech, locked)
    poles = instant_poles(mech, locked=locked)
    idx = mech.link_index
    counts = {"compared": 0, "discrepancy": 0}
    for pole in poles.poles:
        a, b = idx[pole.links[0]], idx[pole.links[1]]
        if ref.dof == 1:
            direction = _direction(ref.relative(a, b))
        else:
            direction = None
        if direction is None:
            continue
        assert pole.determined, f"{pole.links}: the motion fixes the pole but it is reported undetermined"
        assert pole.point is not None
        angle = float(geometry.axis_angle(pole.point, direction))
        assert angle < TOL, f"{pole.links} ({pole.source}): {angle:.3g} rad from omega_a - omega_b"
        counts["compared"] += 1
        if pole.discrepancy is not None:
            assert pole.discrepancy < TOL, f"{pole.links}: Kennedy and velocity poles differ by {pole.discrepancy:.3g}"
            counts["discrepancy"] += 1
    return counts


def _check_form(mech: Mechanism, poles) -> None:  # type: ignore[no-untyped-def]
    """Every unordered pair once; points unit on the positive shell; primary iff joined."""
    pairs = [frozenset(p.links) for p in poles.poles]
    assert all(len(p) == 2 for p in pairs)
    assert len(pairs) == len(set(pairs)) == len(mech.links) * (len(mech.links) - 1) // 2
    assert set(pairs) == {frozenset(c) for c in itertools.combinations(mech.links, 2)}
    joined = {frozenset(j.links) for j in mech.joints}
    for p in poles.poles:
        assert p.primary == (frozenset(p.links) in joined)
        if p.point is None:
            assert not p.determined
            continue
        assert p.point.shape == (3,)
        assert abs(np.linalg.norm(p.point) - 1.0) < 1e-12
        assert geometry.on_positive_shell(p.point), f"{p.links}: {p.point} is not on the positive shell"
        assert np.all(np.isfinite(p.point))


# ---------------------------------------------------------------------- random 1-dof mechanisms
@pytest.mark.parametrize("kind", ONE_DOF)
def test_random_one_dof_poses_seeded(kind: str) -> None:
    rng = np.random.default_rng(SEED)
    used = 0
    for _ in range(60):
        mech = random_mechanism(rng, kinds=(kind,))
        ref = reference_velocities(mech)
        assert ref.dof == 1
        if not ref.is_generic(MIN_CONDITION):
            continue
        poles = instant_poles(mech)
        _check_form(mech, poles)
        assert _check_kennedy_triples(mech, poles) == len(list(itertools.combinations(mech.links, 3)))
        counts = _check_against_reference(mech)
        n_pairs = len(poles.poles)
        assert counts["compared"] == n_pairs  # at a generic pose every pole is determined
        n_secondary = sum(not p.primary for p in poles.poles)
        assert counts["discrepancy"] >= n_secondary  # the cross-check really ran
        assert all(p.source in ("joint", "kennedy") for p in poles.poles)  # a determinate linkage
        assert poles.max_discrepancy < TOL
        used += 1
    assert used >= 50


@given(mechanisms(kinds=ONE_DOF))
@settings(max_examples=150)
def test_random_one_dof_poses_hypothesis(mech: Mechanism) -> None:
    ref = reference_velocities(mech)
    assume(ref.dof == 1 and ref.is_generic(MIN_CONDITION))
    poles = instant_poles(mech)
    _check_form(mech, poles)
    _check_kennedy_triples(mech, poles)
    counts = _check_against_reference(mech)
    assert counts["compared"] == len(poles.poles)


def _check_consistent_at_any_pose(mech: Mechanism, locked: tuple[str, ...] = ()) -> None:
    """At any pose, degenerate ones included: a pole whose relative axis the motion leaves
    free (rank 2) is undetermined; a determined secondary pole of a moving pair lies on
    the relative axis."""
    ref = reference_velocities(mech, locked)
    poles = instant_poles(mech, locked=locked)
    _check_form(mech, poles)
    idx = mech.link_index
    for pole in poles.poles:
        w = ref.relative(idx[pole.links[0]], idx[pole.links[1]])
        rank = np.linalg.matrix_rank(w, tol=1e-9) if w.shape[1] else 0
        if rank >= 2:
            assert not pole.determined, f"{pole.links}: the relative axis is free but reported determined"
        elif rank == 1 and pole.point is not None:
            direction = np.linalg.svd(w)[0][:, 0]
            angle = float(geometry.axis_angle(pole.point, direction))
            assert angle < 1e-7, f"{pole.links} ({pole.source}): {angle:.3g} rad from the relative axis"


#: Exact axes to draw degenerate poses from: coincident, antipodal, coplanar, IGC.
PALETTE = [
    [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, -0.6, 0.8],
    [0.6, 0.8, 0.0], [0.36, 0.48, 0.8], [-0.48, 0.6, 0.64], [0.8, 0.0, -0.6],
]


@given(st.sampled_from(ONE_DOF + ("5r",)), st.data())
@settings(max_examples=200)
def test_poles_consistent_at_degenerate_poses(kind: str, data: st.DataObject) -> None:
    topology = TOPOLOGIES[kind]
    axes = np.array([data.draw(st.sampled_from(PALETTE)) for _ in topology.joints])
    mech = mechanism_from_dict(mechanism_dict(topology, axes))
    _check_consistent_at_any_pose(mech)
    if kind == "5r":
        _check_consistent_at_any_pose(mech, (data.draw(st.sampled_from([j[0] for j in topology.joints])),))


@pytest.mark.parametrize("kind", [*ONE_DOF, "5r"])
def test_primary_poles_are_the_joint_axes(kind: str) -> None:
    rng = np.random.default_rng(SEED + 1)
    for _ in range(10):
        mech = random_mechanism(rng, kinds=(kind,))
        poles = instant_poles(mech)
        for joint in mech.joints:
            pole = poles.get(*joint.links)
            assert pole.primary and pole.determined and pole.source == "joint"
            assert pole.point is not None
            np.testing.assert_allclose(pole.point, geometry.to_positive_shell(np.array(joint.axis)), atol=1e-15)
            assert float(geometry.axis_angle(pole.point, joint.axis)) < 1e-15


def test_get_either_order_and_unknown_pair() -> None:
    mech = random_mechanism(np.random.default_rng(SEED), kinds=("four-bar",), shuffle=False)
    poles = instant_poles(mech)
    assert poles.get("coupler", "ground") is poles.get("ground", "coupler")
    np.testing.assert_array_equal(poles.point("rocker", "crank"), poles.get("crank", "rocker").point)
    with pytest.raises(KeyError, match="no pole of links 'ground' and 'ground'"):
        poles.get("ground", "ground")
    with pytest.raises(KeyError, match="no pole of links 'ground' and 'nope'"):
        poles.get("ground", "nope")


# ---------------------------------------------------------------------- frame and file order do not matter
@given(st.sampled_from(ONE_DOF + ("5r",)), st.data())
@settings(max_examples=60)
def test_poles_do_not_depend_on_frame_file_order_or_joint_types(kind: str, data: st.DataObject) -> None:
    """Relative motions, hence poles, are the same whichever link is fixed and however the file is ordered."""
    topology = TOPOLOGIES[kind]
    seed = data.draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    axes = random_unit_vectors(rng, len(topology.joints))
    plain = mechanism_from_dict(mechanism_dict(topology, axes))
    assume(reference_velocities(plain).is_generic(MIN_CONDITION))
    n_joints = len(topology.joints)
    choices = {
        "frame": data.draw(st.sampled_from(topology.links)),
        "link_order": data.draw(st.permutations(range(len(topology.links)))),
        "joint_order": data.draw(st.permutations(range(n_joints))),
        "flipped": data.draw(st.lists(st.booleans(), min_size=n_joints, max_size=n_joints)),
        "sliders": data.draw(st.lists(st.booleans(), min_size=n_joints, max_size=n_joints)),
        # in these single-loop or 1-dof topologies no set of dof joints closes a loop
        "inputs": data.draw(
            st.lists(st.sampled_from([j[0] for j in topology.joints]), min_size=topology.dof,
                     max_size=topology.dof, unique=True)
        ),
    }
    other = mechanism_from_dict(mechanism_dict(topology, axes, **choices))
    p1, p2 = instant_poles(plain), instant_poles(other)
    for pole in p1.poles:
        twin = p2.get(*pole.links)
        assert twin.primary == pole.primary and twin.determined == pole.determined
        if pole.point is not None:
            assert twin.point is not None
            assert float(geometry.axis_angle(pole.point, twin.point)) < TOL


# ---------------------------------------------------------------------- batched Kennedy construction
@pytest.mark.parametrize("kind", ONE_DOF)
def test_kennedy_poles_batched_equals_looped(kind: str) -> None:
    rng = np.random.default_rng(SEED + 2)
    mech = random_mechanism(rng, kinds=(kind,))
    plan, classes = mechanism_kennedy_plan(mech)
    axes = np.stack([random_unit_vectors(rng, len(mech.joints)) for _ in range(12)]).reshape(3, 4, -1, 3)
    batched = kennedy_poles(plan, axes)
    assert batched.shape == (3, 4, plan.n_nodes, plan.n_nodes, 3)
    for i, j in itertools.product(range(3), range(4)):
        np.testing.assert_array_equal(batched[i, j], kennedy_poles(plan, axes[i, j]))
        poles = instant_poles(mech, axes[i, j])
        for pole in poles.poles:
            a, b = (classes[mech.link_index[n]] for n in pole.links)
            if pole.source == "kennedy":
                np.testing.assert_array_equal(batched[i, j, a, b], pole.point)


# ---------------------------------------------------------------------- degenerate poses
def _four_bar(axes: np.ndarray) -> Mechanism:
    return mechanism_from_dict(mechanism_dict(TOPOLOGIES["four-bar"], axes))


@pytest.mark.parametrize("seed", range(8))
def test_four_bar_with_all_axes_on_one_great_circle(seed: int) -> None:
    rng = np.random.default_rng(seed)
    normal = random_unit_vectors(rng, 1)[0]
    u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    t = np.sort(rng.uniform(0, 2 * np.pi, 4))
    axes = np.cos(t)[:, None] * u + np.sin(t)[:, None] * v
    mech = _four_bar(axes)
    ref = reference_velocities(mech)
    assert ref.dof == 2  # instantaneously a 2-dof: the pole is not fixed by the pose
    for pair in (("coupler", "ground"), ("rocker", "crank")):
        w = ref.relative(*(mech.link_index[n] for n in pair))
        assert np.linalg.matrix_rank(w, tol=1e-9) == 2  # the truth: the relative axis is free
        pole = instant_poles(mech).get(*pair)
        assert pole.determined is False
        assert pole.point is None
        assert not pole.primary
    poles = instant_poles(mech)
    _check_form(mech, poles)
    for joint in mech.joints:
        assert poles.get(*joint.links).determined


def test_four_bar_with_coincident_coupler_axes_b_and_c() -> None:
    """B = C (a zero-arc coupler): every pole the motion fixes agrees with the truth, and a
    pole whose relative axis the motion leaves free is reported undetermined."""
    rng = np.random.default_rng(SEED)
    axes = random_unit_vectors(rng, 4)
    axes[2] = axes[1]
    _check_consistent_at_any_pose(_four_bar(axes))


# ---------------------------------------------------------------------- n-dof and locked joints
def test_five_bar_top_level_poles() -> None:
    """2 dof: poles of links not joined to each other depend on the input rates (docs/json.md)."""
    rng = np.random.default_rng(SEED)
    for _ in range(20):
        mech = random_five_bar(rng)
        ref = reference_velocities(mech)
        assert ref.dof == 2
        poles = instant_poles(mech)
        _check_form(mech, poles)
        idx = mech.link_index
        for pole in poles.poles:
            rank = np.linalg.matrix_rank(ref.relative(idx[pole.links[0]], idx[pole.links[1]]), tol=1e-9)
            if pole.primary:
                assert pole.determined and rank == 1
            else:
                assert rank == 2
                assert pole.determined is False and pole.point is None


@pytest.mark.parametrize("locked_joint", ["A1", "A2", "B1", "C", "B2"])
def test_five_bar_with_a_locked_joint_is_a_four_bar(locked_joint: str) -> None:
    rng = np.random.default_rng(SEED + 3)
    used = 0
    for _ in range(25):
        mech = random_five_bar(rng)
        ref = reference_velocities(mech, locked=(locked_joint,))
        assert ref.dof == 1
        welded = frozenset(mech.joints[mech.joint_index[locked_joint]].links)
        if not ref.is_generic(MIN_CONDITION, welded=[tuple(mech.link_index[n] for n in welded)]):
            continue
        poles = instant_poles(mech, locked=(locked_joint,))
        _check_form(mech, poles)
        for pole in poles.poles:
            if frozenset(pole.links) == welded:
                assert pole.determined is False and pole.point is None and pole.source == "locked"
        counts = _check_against_reference(mech, (locked_joint,))
        assert counts["compared"] == len(poles.poles) - 1  # all but the welded pair
        _check_kennedy_triples(mech, poles)
        used += 1
    assert used >= 20


def test_five_bar_locked_poles_of_the_paper() -> None:
    """Section 6.2: locking theta_20 leaves the four-bar 0-1-3-4 in which P40 is the joint 4-2
    and P41 is the intersection of the circles (P43, P31) and (P42, P21) (the paper's H)."""
    rng = np.random.default_rng(SEED + 4)
    mech = random_five_bar(rng, shuffle=False)  # base 0, arm1 1, arm2 2, distal1 3, distal2 4
    poles = instant_poles(mech, locked=("A2",))
    axis = dict(zip([j.name for j in mech.joints], mech.axes, strict=True))
    p40 = poles.point("distal2", "base")
    np.testing.assert_allclose(p40, geometry.to_positive_shell(axis["B2"]), atol=1e-15)
    h, kind = geometry.great_circle_intersection(axis["C"], axis["B1"], axis["B2"], axis["A1"])
    assert kind[()] is geometry.IntersectionKind.POINT
    assert float(geometry.axis_angle(poles.point("distal2", "arm1"), h)) < TOL
    assert poles.get("arm2", "base").source == "locked"


def test_locked_rigid_structure_reports_no_motion_as_welded_only() -> None:
    """Locking the input of a four-bar leaves no motion; the welded pair is undetermined."""
    mech = random_mechanism(np.random.default_rng(SEED), kinds=("four-bar",), shuffle=False)
    assert reference_velocities(mech, locked=("A",)).dof == 0
    poles = instant_poles(mech, locked=("A",))
    _check_form(mech, poles)
    assert poles.get("crank", "ground").determined is False


# ---------------------------------------------------------------------- an indeterminate linkage
#: An eight-bar (four ternary, four binary links, 1 dof) where repeated Kennedy leaves 16 poles unknown.
EIGHT_BAR_EDGES = [(0, 3), (0, 7), (1, 3), (1, 4), (2, 3), (2, 5), (4, 5), (4, 6), (5, 7), (6, 7)]


def _kennedy_closure(n: int, edges: list[tuple[int, int]]) -> set[tuple[int, int]]:
    """Pairs reachable by repeated Kennedy (two known third links), computed here."""
    known = {tuple(sorted(e)) for e in edges}
    while True:
        new = {
            (a, b)
            for a, b in itertools.combinations(range(n), 2)
            if (a, b) not in known
            and sum(tuple(sorted((a, c))) in known and tuple(sorted((c, b))) in known for c in range(n)) >= 2
        }
        if not new:
            return known  # type: ignore[return-value]
        known |= new


def test_indeterminate_eight_bar_poles_come_from_the_velocity_analysis() -> None:
    links = tuple(f"L{k}" for k in range(8))
    joints = tuple((f"J{m}", f"L{a}", f"L{b}") for m, (a, b) in enumerate(EIGHT_BAR_EDGES))
    topology = Topology("eight-bar", links, joints, 1, "L0", ("J0",), ("L1", "L0"))
    reachable = _kennedy_closure(8, EIGHT_BAR_EDGES)
    assert len(reachable) == 12  # 10 primary + 2 by Kennedy: an indeterminate linkage
    rng = np.random.default_rng(SEED)
    used = 0
    for _ in range(20):
        mech = mechanism_from_dict(mechanism_dict(topology, random_unit_vectors(rng, 10)))
        ref = reference_velocities(mech)
        assert ref.dof == 1
        if not ref.is_generic(MIN_CONDITION):
            continue
        poles = instant_poles(mech)
        _check_form(mech, poles)
        for pole in poles.poles:
            a, b = sorted(int(n[1:]) for n in pole.links)
            expected = "joint" if pole.primary else ("kennedy" if (a, b) in reachable else "velocity")
            assert pole.source == expected, pole.links
            assert pole.determined
        counts = _check_against_reference(mech)
        assert counts["compared"] == 28
        assert _check_kennedy_triples(mech, poles) == 56
        used += 1
    assert used >= 15
