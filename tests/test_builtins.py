"""The built-in mechanisms (and the double-butterfly test linkage): files, topology, poles.

Every pole is checked against an independent computation: the Kennedy construction
against the velocity analysis of the loop equations (``Pole.discrepancy``), and every
triple of determined poles against the spherical Aronhold-Kennedy theorem.
"""

from __future__ import annotations

import itertools
import json
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import yaml

from spherikin.cli import main
from spherikin.kinematics.poles import InstantPoles, instant_poles, mechanism_kennedy_plan
from spherikin.kinematics.velocity import (
    loop_equations,
    relative_velocity_map,
    selector,
    velocity_analysis,
)
from spherikin.model import Mechanism
from spherikin.spec import (
    builtin_names,
    builtin_text,
    load_file,
    load_mechanism,
    load_text,
    mechanism_as_dict,
    mechanism_from_dict,
)

DATA = Path(__file__).parent / "data"

# name: (links, joints, Gruebler dof, revolutes, sliders)
EXPECTED = {
    "four-bar": (4, 4, 1, 4, 0),
    "slider-crank": (4, 4, 1, 3, 1),
    "shaper": (6, 7, 1, 5, 2),
    "watt": (6, 7, 1, 7, 0),
    "stephenson": (6, 7, 1, 7, 0),
    "5r": (5, 5, 2, 5, 0),
    "3-rrp": (8, 9, 3, 6, 3),
    "3-rrr": (8, 9, 3, 9, 0),
}

#: Genericity margins of the built-in poses (the brief's checks).
MIN_SINGULAR_VALUE = 0.05
MIN_AXIS_SEPARATION_DEG = 10.0
MIN_POLE_X = 0.05
TOL = 1e-9


def submechanism_locks(mech: Mechanism) -> list[tuple[str, ...]]:
    """One set of locked inputs per single-dof submechanism (all inputs but one)."""
    return [tuple(other for other in mech.inputs if other != i) for i in mech.inputs]


def kennedy_determinants(
    mech: Mechanism, poles: InstantPoles
) -> list[tuple[tuple[str, str, str], float]]:
    """|det[P_ab, P_bc, P_ca]| for every triple of links whose three poles are determined."""
    out = []
    for a, b, c in itertools.combinations(mech.links, 3):
        points = [poles.get(a, b), poles.get(b, c), poles.get(c, a)]
        if all(p.determined for p in points):
            det = abs(float(np.linalg.det(np.stack([p.point for p in points]))))
            out.append(((a, b, c), det))
    return out


@pytest.fixture(scope="module")
def butterfly() -> Mechanism:
    return load_file(DATA / "double-butterfly.yaml")


# ---------------------------------------------------------------------- the files
def test_the_built_ins_are_the_expected_ones():
    assert set(EXPECTED) <= set(builtin_names())


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_loads_validates_and_round_trips(name):
    mech = load_mechanism(name)
    assert mechanism_from_dict(mechanism_as_dict(mech)) == mech
    assert load_text(yaml.safe_dump(mechanism_as_dict(mech)), f"{name}.yaml", ".yaml") == mech
    assert load_text(json.dumps(mechanism_as_dict(mech)), f"{name}.json", ".json") == mech
    # the text of the file itself parses to the same mechanism
    assert load_text(builtin_text(name), name, ".yaml") == mech


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_description_and_readable_names(name):
    mech = load_mechanism(name)
    assert mech.name.startswith("spherical")
    assert len(mech.description.splitlines()) >= 3
    assert "degrees" in mech.description.lower()
    for link in mech.links:
        assert (
            link in mech.description
            or link == mech.frame
            or link.rstrip("_123") in mech.description
        )


def test_paper_link_numbers_are_given_for_the_papers_mechanisms():
    for name, fig in (("shaper", "Fig. 6"), ("5r", "Fig. 10"), ("3-rrp", "Fig. 15")):
        text = load_mechanism(name).description
        assert fig in text
        assert "= 0" in text


# ---------------------------------------------------------------------- topology
@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_topology(name):
    n_links, n_joints, dof, revolutes, sliders = EXPECTED[name]
    mech = load_mechanism(name)
    assert len(mech.links) == n_links
    assert len(mech.joints) == n_joints
    assert mech.gruebler_dof == dof == 3 * (n_links - 1) - 2 * n_joints
    assert len(mech.inputs) == dof
    assert velocity_analysis(mech).dof == dof
    types = Counter(j.type for j in mech.joints)
    assert types["revolute"] == revolutes
    assert types["slider"] == sliders
    for inp in mech.inputs:
        assert mech.frame in mech.joints[mech.joint_index[inp]].links
    assert mech.output.reference == mech.frame


def test_watt_and_stephenson_chains():
    """Watt: the two ternary links are joined; Stephenson: they are not."""
    for name, joined in (("watt", True), ("stephenson", False)):
        mech = load_mechanism(name)
        degree = Counter(link for j in mech.joints for link in j.links)
        ternary = sorted(link for link, d in degree.items() if d == 3)
        assert len(ternary) == 2 and all(degree[link] in (2, 3) for link in mech.links)
        assert any(set(j.links) == set(ternary) for j in mech.joints) is joined
        # the output is not the input link and not joined to the crank
        crank = mech.joints[mech.joint_index[mech.inputs[0]]].links[1]
        assert mech.output.link != crank
        assert not any(set(j.links) == {crank, mech.output.link} for j in mech.joints)


def test_paper_topologies():
    shaper = load_mechanism("shaper")
    pairs = {frozenset(j.links): j.type for j in shaper.joints}
    assert pairs == {
        frozenset({"frame", "crank"}): "revolute",
        frozenset({"crank", "block"}): "revolute",
        frozenset({"rocker", "block"}): "slider",
        frozenset({"rocker", "frame"}): "revolute",
        frozenset({"rocker", "rod"}): "revolute",
        frozenset({"rod", "ram"}): "revolute",
        frozenset({"frame", "ram"}): "slider",
    }
    slot = shaper.joints[shaper.joint_index["slot"]]
    assert slot.links == ("rocker", "block")  # the slot (guide) is on the rocker
    assert shaper.joints[shaper.joint_index["guide"]].links == ("frame", "ram")

    fiver = load_mechanism("5r")
    assert fiver.inputs == ("A1", "A2")
    assert (fiver.output.link, fiver.output.reference) == ("output", "ground")

    rrp = load_mechanism("3-rrp")
    assert rrp.inputs == ("A1", "A2", "A3")
    for i in (1, 2, 3):
        assert rrp.joints[rrp.joint_index[f"S{i}"]].links == ("platform", f"block_{i}")
        assert rrp.joints[rrp.joint_index[f"S{i}"]].type == "slider"


def test_agile_eye_geometry():
    mech = load_mechanism("3-rrr")
    ax = {j.name: np.array(j.axis) for j in mech.joints}
    for i, k in itertools.combinations((1, 2, 3), 2):
        assert abs(ax[f"A{i}"] @ ax[f"A{k}"]) < TOL
        assert abs(ax[f"C{i}"] @ ax[f"C{k}"]) < TOL
    for i in (1, 2, 3):
        assert abs(ax[f"A{i}"] @ ax[f"B{i}"]) < TOL
        assert abs(ax[f"B{i}"] @ ax[f"C{i}"]) < TOL


# ---------------------------------------------------------------------- sliders
@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_slider_points_lie_on_their_guides(name):
    mech = load_mechanism(name)
    for j in mech.joints:
        if j.type == "slider":
            assert j.at is not None
            assert abs(float(np.dot(j.at, j.axis))) < TOL
            assert np.linalg.norm(j.at) == pytest.approx(1.0, abs=1e-12)


# ---------------------------------------------------------------------- generic poses
def smallest_singular_value(rows: np.ndarray) -> float:
    """Smallest singular value of a constraint matrix that must lock every joint rate."""
    s = np.linalg.svd(rows, compute_uv=False)
    return float(s[rows.shape[1] - 1]) if len(s) >= rows.shape[1] else 0.0


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_pose_is_generic(name):
    mech = load_mechanism(name)
    m = loop_equations(mech)
    locked_inputs = np.concatenate([m, selector(mech, mech.inputs)])
    held_output = np.concatenate(
        [m, relative_velocity_map(mech, mech.output.link, mech.output.reference)]
    )
    assert smallest_singular_value(locked_inputs) > MIN_SINGULAR_VALUE  # away from type II
    assert smallest_singular_value(held_output) > MIN_SINGULAR_VALUE  # away from type I
    for locked in submechanism_locks(mech):
        assert velocity_analysis(mech, locked=locked).dof == 1
    u = mech.axes
    for a, b in itertools.combinations(range(len(u)), 2):
        angle = np.degrees(np.arccos(min(1.0, abs(float(u[a] @ u[b])))))
        assert angle > MIN_AXIS_SEPARATION_DEG, (mech.joints[a].name, mech.joints[b].name)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_submechanism_pole_is_determined_and_off_the_infinity_circle(name):
    mech = load_mechanism(name)
    for locked in submechanism_locks(mech):
        for p in instant_poles(mech, locked=locked).poles:
            if p.source == "locked":  # two links welded by a locked input
                continue
            assert p.determined, (locked, p.links)
            assert abs(p.point[0]) > MIN_POLE_X, (locked, p.links)
            # a determinate linkage: Kennedy's construction reaches every pole
            assert p.source in ("joint", "kennedy"), (locked, p.links, p.source)


# ---------------------------------------------------------------------- poles
@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_kennedy_poles_equal_velocity_poles(name):
    mech = load_mechanism(name)
    cases = [()] + ([] if len(mech.inputs) == 1 else submechanism_locks(mech))
    compared = 0
    for locked in cases:
        for p in instant_poles(mech, locked=locked).poles:
            if p.source == "kennedy":
                assert p.velocity is not None, (locked, p.links)
                assert p.discrepancy is not None and p.discrepancy < TOL, (
                    locked,
                    p.links,
                    p.discrepancy,
                )
                compared += 1
            if p.source == "joint":
                axis = np.array(
                    mech.joints[[set(j.links) for j in mech.joints].index(set(p.links))].axis
                )
                assert abs(abs(float(p.point @ axis)) - 1.0) < TOL
    assert compared > 0


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_kennedy_theorem_for_every_triple(name):
    mech = load_mechanism(name)
    cases = [()] + ([] if len(mech.inputs) == 1 else submechanism_locks(mech))
    checked = 0
    for locked in cases:
        for triple, det in kennedy_determinants(mech, instant_poles(mech, locked=locked)):
            assert det < TOL, (locked, triple, det)
            checked += 1
    assert checked > 0


def test_velocity_poles_are_the_relative_rotation_axes():
    """An independent check of the velocity poles: the relative angular velocity of the
    two links (from the null space of the loop equations) is parallel to the pole."""
    for name in EXPECTED:
        mech = load_mechanism(name)
        for locked in [()] if len(mech.inputs) == 1 else submechanism_locks(mech):
            m = loop_equations(mech)
            if locked:
                m = np.concatenate([m, selector(mech, locked)])
            rates = np.linalg.svd(m)[2][-1]  # the one-dimensional null space
            assert np.linalg.norm(m @ rates) < TOL
            for p in instant_poles(mech, locked=locked).poles:
                if not p.determined:
                    continue
                a, b = p.links
                omega = relative_velocity_map(mech, a, b) @ rates
                if np.linalg.norm(omega) > 1e-6:
                    assert (
                        np.linalg.norm(np.cross(omega / np.linalg.norm(omega), p.point)) < 1e-8
                    ), (name, p.links)


# ---------------------------------------------------------------------- double butterfly
def test_double_butterfly_topology(butterfly):
    assert len(butterfly.links) == 8
    assert len(butterfly.joints) == 10
    assert all(j.type == "revolute" for j in butterfly.joints)
    assert butterfly.gruebler_dof == 1
    assert velocity_analysis(butterfly).dof == 1
    degree = Counter(link for j in butterfly.joints for link in j.links)
    assert sorted(degree.values()) == [2, 2, 2, 2, 3, 3, 3, 3]


def test_double_butterfly_is_indeterminate(butterfly):
    plan, _ = mechanism_kennedy_plan(butterfly)
    assert plan.unknown  # the repeated construction cannot reach every pair
    poles = instant_poles(butterfly)
    names = butterfly.links
    unknown = {frozenset((names[a], names[b])) for a, b in plan.unknown}
    by_source = Counter(p.source for p in poles.poles)
    assert by_source["velocity"] == len(unknown) > 0
    for p in poles.poles:
        assert p.determined, p.links
        assert (p.source == "velocity") == (frozenset(p.links) in unknown)
        if p.source == "velocity":
            assert p.kennedy is None


def test_double_butterfly_kennedy_theorem(butterfly):
    dets = kennedy_determinants(butterfly, instant_poles(butterfly))
    assert len(dets) == 56  # every triple of the 8 links
    assert max(det for _, det in dets) < TOL


def test_double_butterfly_pose_is_generic(butterfly):
    m = loop_equations(butterfly)
    assert (
        smallest_singular_value(np.concatenate([m, selector(butterfly, butterfly.inputs)]))
        > MIN_SINGULAR_VALUE
    )
    held = relative_velocity_map(butterfly, butterfly.output.link, butterfly.output.reference)
    assert smallest_singular_value(np.concatenate([m, held])) > MIN_SINGULAR_VALUE


# ---------------------------------------------------------------------- command line
def test_cli_list_names_every_built_in(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in EXPECTED:
        assert name in out


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_cli_show_prints_the_file(name, capsys):
    assert main(["show", name]) == 0
    out = capsys.readouterr().out
    assert out == builtin_text(name)
    assert load_text(out, name, ".yaml") == load_mechanism(name)


def test_cli_show_unknown_name(capsys):
    assert main(["show", "no-such-mechanism"]) == 2
    err = capsys.readouterr().err
    assert "built-in" in err and "Traceback" not in err


def test_kennedy_retries_with_later_third_links():
    """The shaper with the ram guide's pole on the great circle through A and D: the circles
    first planned for P_51 (through the frame and the rocker) coincide at every pose; the
    construction retries with third links known later and still finds P_51 geometrically."""
    from spherikin import geometry
    from spherikin.kinematics.poles import instant_poles

    mech = load_mechanism("shaper")
    axes = mech.axes.copy()
    j = mech.joint_index
    normal = geometry.normalize(np.cross(axes[j["A"]], axes[j["D"]]))
    guide = axes[j["guide"]]
    axes[j["guide"]] = geometry.normalize(guide - (guide @ normal) * normal)
    pole = instant_poles(mech, axes).get("ram", "crank")
    assert pole.source == "kennedy"
    assert pole.discrepancy is not None and pole.discrepancy < 1e-9


@pytest.mark.parametrize("name", ["slider-crank", "shaper", "3-rrp"])
def test_with_axes_carries_slider_points(name):
    """A rigid turn of the whole pose turns every slider's `at` with it; any new pose keeps
    `at` on its guide (perpendicular to the slider axis)."""
    from spherikin import geometry
    from spherikin.position import solve_inputs

    mech = load_mechanism(name)
    turn = geometry.rotation_matrix(geometry.normalize([0.3, -0.5, 0.8]), 0.7)
    turned = mech.with_axes(mech.axes @ turn.T)
    for old, new in zip(mech.joints, turned.joints):
        if old.at is not None:
            np.testing.assert_allclose(new.at, turn @ np.asarray(old.at), atol=1e-12)
    moved = mech.with_axes(solve_inputs(mech, {mech.inputs[0]: 0.3}))
    for j in moved.joints:
        if j.at is not None:
            assert abs(np.dot(j.at, j.axis)) < 1e-12
    assert mechanism_from_dict(mechanism_as_dict(moved)) == moved
